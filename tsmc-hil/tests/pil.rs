//! Processor in the loop: the firmware under QEMU. These tests need the
//! `thumbv7em-none-eabihf` target and QEMU (`scripts/install-qemu.sh`), which a plain
//! `cargo test --workspace` does not install; they are `#[ignore]`d there and `.ci/run`
//! runs them by name after installing both. Without QEMU they fail, never pass silently.

use std::time::Duration;

use indicatif::ProgressBar;
use tsmc_hil::emulated::hello_of;
use tsmc_hil::qemu::{build_firmware, Qemu, INSTRUCTIONS_PER_TICK};
use tsmc_hil::runner::{run, run_with, LinkKind};
use tsmc_hil::scenario::Scenario;
use tsmc_hil::serial::SerialLink;
use tsmc_plant::TwoLinkArm;

/// A 3 s run of the paper's scenario through the firmware: it tracks, reports its step
/// time, and — fed the same measurements — returns exactly the torques of the host's
/// f32 node (the same Rust code and the same `libm` on both sides, IEEE arithmetic on
/// both FPUs, no fused multiply-add contraction), so the lock-step trace equals the
/// ideal link's bit for bit.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn firmware_in_the_loop_tracks_and_matches_the_host() {
    let mut scenario = Scenario::section4();
    scenario.duration = 3.0;
    let elf = build_firmware().expect("firmware build");
    let qemu = Qemu::start(&elf).expect("QEMU");
    let mut lc = scenario.link.clone();
    lc.watchdog_periods = u16::MAX;
    lc.telemetry_every = 1;
    let hello = hello_of(
        &scenario.config::<f32, 2, 7>().unwrap(),
        scenario.period,
        &lc,
    );
    let stream = qemu.stream.try_clone().unwrap();
    let mut link = SerialLink::new(stream, hello, Duration::from_secs(10))
        .expect("handshake with the firmware")
        .with_step_profile(INSTRUCTIONS_PER_TICK);
    let pil = run(
        &scenario,
        TwoLinkArm::section4(),
        &mut link,
        &ProgressBar::hidden(),
    )
    .expect("PIL run");
    drop(qemu);
    let l = pil.summary.link_stats.clone().unwrap();
    assert_eq!(l.periods_without_command, 0, "{l:?}");
    let p = l.firmware_profile.unwrap();
    // each step's telemetry follows its command: the last one is still on the wire
    assert_eq!(p.steps, 2999);
    // a real count: between the cheapest possible step and a runaway
    assert!(p.median > 500 && p.max < 100_000, "{p:?}");
    for j in &pil.summary.joints {
        assert!(j.max_abs_error_after_1s < 0.02, "{j:?}");
    }
    let (sil, _) = run_with(&scenario, LinkKind::Ideal, &ProgressBar::hidden()).unwrap();
    for (a, b) in sil.rows.iter().zip(&pil.rows) {
        assert_eq!(
            a.tau(),
            b.tau(),
            "SIL and PIL torques differ at t = {}",
            a.t()
        );
    }
}
