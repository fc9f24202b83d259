//! What the wall-clock watchdog tests share: the host's node server over a pty
//! (`pty.rs`) and the firmware under free-running QEMU (`pil.rs`) are measured the same
//! way.

use std::time::Instant;

use tsmc_proto::Message;

/// One watchdog trip as the host saw it, from `got` (every message with its arrival,
/// after the one measurement sent at `sent`): the time from `sent` to the Fault, and
/// the spacings of the latched Commands after it. Panics, naming `what`, without a
/// Fault or with fewer than 10 latched Commands (too few to give a spacing).
pub fn watchdog_trip(
    got: &[(Instant, Message<2, 7>)],
    sent: Instant,
    what: &str,
) -> (f64, Vec<f64>) {
    let fault = got
        .iter()
        .find(|(_, m)| matches!(m, Message::Fault(_)))
        .unwrap_or_else(|| panic!("{what}: no Fault"))
        .0;
    let latched: Vec<Instant> = got
        .iter()
        .filter(|(at, m)| *at >= fault && matches!(m, Message::Command(_)))
        .map(|(at, _)| *at)
        .collect();
    assert!(
        latched.len() >= 10,
        "{what}: {} latched commands",
        latched.len()
    );
    let spacings = latched.windows(2).map(|w| (w[1] - w[0]).as_secs_f64());
    ((fault - sent).as_secs_f64(), spacings.collect())
}

/// The median (the upper one of an even count).
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
