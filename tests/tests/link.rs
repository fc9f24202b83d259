//! The emulated serial link: it adds only what it models.

use tsmc_hil::link::{EmulatedLink, LinkConfig};
use tsmc_hil::run::{run, run_with, LinkKind};
use tsmc_hil::scenario::Arm;
use tsmc_hil::scenario::{Each, Scenario};
use tsmc_hil::Status;
use tsmc_plant::TwoLinkArm;

fn short(duration: f64) -> Scenario {
    let mut s = Scenario::section4();
    s.duration = duration;
    s
}

/// Runs `s` through the ideal link and through an instantaneous emulated link, asserts
/// the same torques and positions bit for bit, returns the ideal run.
fn assert_zero_delay_bit_exact(mut s: Scenario) -> tsmc_hil::run::RunResult {
    s.link = LinkConfig {
        baud: 0,
        latency: 0.0,
        compute: 0.0,
        ..LinkConfig::default()
    };
    let (ideal, _) = run_with(&s, LinkKind::Ideal, &tsmc_hil::NoProgress).unwrap();
    let (uart, warn) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    assert!(warn.is_none());
    assert_eq!(ideal.rows.len(), uart.rows.len());
    for (a, b) in ideal.rows.iter().zip(&uart.rows) {
        assert_eq!(a.tau(), b.tau(), "torques differ at t = {}", a.t());
        assert_eq!(a.q(), b.q());
    }
    ideal
}

/// With an instantaneous wire (baud 0), no latency, no compute time and no faults, the
/// run through the node and the framing gives the ideal link's torques bit for bit.
/// The wire carries f32: the f32 controller rounds its f64 measurement to f32 on either
/// path (f64 → f32 once, or f64 → f32 → f64 → f32, the same value), and its f32 torque
/// widens to f64 exactly; both paths take time in whole microseconds and the reference
/// from the same rule (tsmc-proto's `Reference`).
#[test]
fn zero_delay_link_is_bit_exact() {
    let ideal = assert_zero_delay_bit_exact(short(5.0));
    assert_eq!(ideal.rows.len(), 5000);
}

/// At the default 921,600 baud the paper run tracks through the link with no deadline
/// miss; the latency is the wire time of both frames plus latency and compute.
#[test]
fn default_uart_tracks() {
    let s = short(10.0);
    let (r, warn) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    assert!(warn.is_none());
    let l = r.summary.link_stats.clone().unwrap();
    assert_eq!(l.deadline_misses, 0);
    assert_eq!(l.frames_up, 10_001); // one Hello and one Measurement a period
                                     // measurement (26–29 bytes) + command (17–19 bytes) at 10 bits / 921600 baud,
                                     // 2 × 50 µs latency, 20 µs compute: 600–640 µs
    assert!(
        (600e-6..700e-6).contains(&l.latency_p50),
        "{}",
        l.latency_p50
    );
    for j in &r.summary.joints {
        assert!(j.rms_error_after_5s.unwrap() < 5e-4);
    }
}

/// 1 kHz at 115,200 baud: the wire cannot carry a period's frames (the rate
/// `required_baud` gives, between 115,200 and 921,600 for the two-link arm): refused
/// before the run, naming `link.baud` and the rate it needs; at a rate that carries the frames but
/// with a latency that makes the round trip longer than the period, the run goes, the
/// warning says so and every command misses its deadline.
#[test]
fn infeasible_baud_is_refused_and_a_late_round_trip_warns_and_misses() {
    let mut s = short(0.2);
    s.link.baud = 115_200;
    let e = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap_err();
    assert_eq!(e.field(), Some("link.baud"), "{e}");
    assert!(e.to_string().contains("needs at least"), "{e}");
    let need = tsmc_hil::link::required_baud::<2, 7>(&s.link, s.period);
    assert!((115_200.0..921_600.0).contains(&need), "{need}");
    // just enough baud is accepted (the rule is the rate, not a margin)
    s.link.baud = need.ceil() as u32;
    assert!(run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).is_ok());
    let mut s = short(0.2);
    s.link.latency = 0.6e-3; // each way: the round trip is over 1.2 ms
    let (r, warn) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    assert!(warn.unwrap().contains("exceeds the period"));
    let l = r.summary.link_stats.unwrap();
    assert!(l.deadline_misses > 50, "{l:?}");
    assert_eq!(l.periods_without_command, 200, "{l:?}");
    // and the run says it failed: the controller was never in the loop
    assert_eq!(r.summary.outcome.status, Status::LinkFailed);
    let why = r.summary.outcome.reason.unwrap();
    assert!(why.contains("200 of 200 periods"), "{why}");
}

/// A time-triggered node behind the emulated link ticks at the period's start, in phase
/// with the host's sampling: each measurement is stepped at the next tick, so its
/// command arrives one period late. Dropped (`late_policy = "drop"`) no command ever
/// reaches the arm and the run fails as such; applied on arrival the loop runs with one
/// period of delay and tracks.
#[test]
fn a_time_triggered_node_answers_a_period_late() {
    let mut s = short(2.0);
    s.link.node_step = tsmc_hil::link::NodeStep::Timer;
    let (r, _) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    let l = r.summary.link_stats.clone().unwrap();
    assert_eq!(l.periods_without_command, 2000, "{l:?}");
    assert_eq!(r.summary.outcome.status, Status::LinkFailed);
    s.link.late_policy = tsmc_hil::link::LatePolicy::Apply;
    let (r, _) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    let l = r.summary.link_stats.clone().unwrap();
    // every command but the last (still on the wire at the end) applied a period late
    assert_eq!((l.late_applied, l.deadline_misses), (1999, 1999), "{l:?}");
    assert_eq!(r.summary.outcome.status, Status::Ok);
    for j in &r.summary.joints {
        // measured 5.3e-3 / 7.8e-3 rad: a period of delay costs little at 1 kHz
        assert!(j.max_abs_error_after_1s.unwrap() < 2e-2, "{j:?}");
    }
}

/// A 100 ms cut at 1 kHz: the node's watchdog trips within its k periods, the host
/// re-handshakes when the link returns, and the run goes on tracking.
#[test]
fn outage_trips_watchdog_and_recovers() {
    let mut s = short(10.0);
    s.link.outage_start = 3.0;
    s.link.outage_length = 0.1;
    let arm = TwoLinkArm::section4();
    let cfg = s.config::<f32, 2, 7>().unwrap();
    let mut link = EmulatedLink::new(
        arm.model::<f32>(),
        &cfg,
        s.reference::<2>().unwrap(),
        s.period,
        s.duration,
        s.link.clone(),
    )
    .unwrap();
    let r = run(&s, arm, &mut link, &tsmc_hil::NoProgress).unwrap();
    let l = r.summary.link_stats.unwrap();
    assert_eq!(l.watchdog_trips, 1);
    assert_eq!(l.handshakes, 2);
    assert!(l.lost_in_outage >= 190, "{l:?}");
    // The drive holds the torque for its 20-period timeout, then applies zero: the arm
    // falls for ~80 ms (|e| up to 0.09 rad). After the new handshake (Â kept, filters
    // restarted) the law reaches the surface again within the paper's gains' pace
    // (K = 1.5, ρ = 0.1: a decaying swing of ~1.5 s period, measured |e| 1.2e-3 at
    // 8.1 s, 2e-4 at 8.7 s); the last second is back near the uninterrupted level.
    let tail: f64 = r
        .rows
        .iter()
        .filter(|x| x.t() > 9.0)
        .map(|x| x.e()[0].abs().max(x.e()[1].abs()))
        .fold(0.0, f64::max);
    assert!(tail < 2e-3, "tail error {tail}");
}

/// Seeded faults (2 % drops, 2 % corruptions, 1 % duplicates): everything is counted,
/// no corrupted frame gets through, the loop keeps tracking.
#[test]
fn injected_faults_are_counted_and_survived() {
    let mut s = short(10.0);
    s.link.drop = 0.02;
    s.link.corrupt = 0.02;
    s.link.duplicate = 0.01;
    let (r, _) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    let l = r.summary.link_stats.clone().unwrap();
    assert!(
        l.dropped > 100 && l.corrupted > 100 && l.duplicated > 50,
        "{l:?}"
    );
    // no corrupted frame was accepted, in either direction (the node's and the host's
    // decoders both count into corrupted_accepted)
    assert_eq!(l.corrupted_accepted, 0, "{l:?}");
    // every corrupted frame is rejected by one side or the other
    assert!(
        l.node_decode_errors + l.host_decode_errors >= l.corrupted - l.dropped.min(l.corrupted),
        "{l:?}"
    );
    assert!(l.node_duplicates > 0);
    assert_eq!(r.summary.non_finite_samples, 0);
    for j in &r.summary.joints {
        assert!(j.max_abs_error_after_1s.unwrap() < 0.05, "{j:?}");
    }
    // same seed, same run
    let (again, _) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    assert_eq!(
        again.rows.last().unwrap().tau(),
        r.rows.last().unwrap().tau()
    );
}

/// The sweep: a grid runs in parallel, the same inputs give the same rows, and the
/// axis values reach the scenario.
#[test]
fn sweep_is_deterministic_and_applies_the_axes() {
    use tsmc_hil::study::sweep::{grid, sweep, Axis};
    let axes = [
        Axis::parse("link.drop=0:0.2:3").unwrap(),
        Axis::parse("link.corrupt=0,0.1").unwrap(),
    ];
    assert_eq!(grid(&axes).len(), 6);
    let o = vec!["duration=3".to_owned()];
    let text = tsmc_hil::scenario::SECTION4;
    let a = sweep(text, &o, &axes, LinkKind::Uart, &tsmc_hil::NoProgress);
    let b = sweep(text, &o, &axes, LinkKind::Uart, &tsmc_hil::NoProgress);
    assert_eq!(a, b);
    assert_eq!(a[0].values, vec![0.0, 0.0]);
    assert_eq!((a[0].dropped, a[0].corrupted), (0, 0));
    let last = a.last().unwrap();
    assert_eq!(last.values, vec![0.2, 0.1]);
    assert!(last.dropped > 0 && last.corrupted > 0 && last.corrupted_accepted == 0);
    assert!(Axis::parse("link.drop=1:2").is_err());
}

/// The options beyond the paper cross the handshake: with projection, torque limits and
/// a boundary layer on, the zero-delay link still equals the ideal link bit for bit
/// (before the Hello carried them, the node silently ran without them).
#[test]
fn options_cross_the_handshake() {
    let mut s = short(5.0);
    s.controller.projection_lower = Some(Each::All(0.0));
    s.controller.projection_upper = Some(vec![4.0, 0.6, 0.8, 4.0, 0.8, 0.3, 0.3].into());
    s.controller.torque_limit = Some(vec![25.0, 8.0].into());
    s.controller.boundary_layer = Some(Each::All(1e-3));
    let ideal = assert_zero_delay_bit_exact(s);
    // the limit acted (the reaching phase asks for ~29 N m on joint 1)
    assert!(ideal.summary.joints[0].max_abs_torque.unwrap() <= 25.0 + 1e-6);
}

/// The soak scenario, one simulated minute (the hour is `scripts/soak.sh`): with
/// projection the estimates stay in their box, nothing is non-finite, and tracking
/// stays within the sweep's bound under disturbance, noise and quantisation.
#[test]
fn soak_minute_stays_in_the_box() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/soak.toml"
    ))
    .unwrap();
    let s = Scenario::parse(&text, &["duration=60".into()]).unwrap();
    let (r, _) = run_with(&s, LinkKind::Uart, &tsmc_hil::NoProgress).unwrap();
    let (lo, hi) = (
        s.controller
            .projection_lower
            .as_ref()
            .unwrap()
            .vector::<7>("lower")
            .unwrap(),
        s.controller
            .projection_upper
            .as_ref()
            .unwrap()
            .vector::<7>("upper")
            .unwrap(),
    );
    for i in 0..7 {
        assert!(
            r.summary.a_hat_min[i] >= lo[i] && r.summary.a_hat_max[i] <= hi[i],
            "a{} left the box",
            i + 1
        );
    }
    assert_eq!(r.summary.non_finite_samples, 0);
    for j in &r.summary.joints {
        assert!(
            j.max_abs_error_after_1s.unwrap() < tsmc_hil::study::sweep::TRACKING_BOUND,
            "{j:?}"
        );
    }
}

/// The rate a 7-joint session needs at 1 kHz (the Panda's base set: 49 slots), as the
/// book states it: without Telemetry a Measurement and a Command a period, with one
/// every period the Telemetry of 49 estimates too; the shipped Panda scenario's 2 Mbaud
/// carries the first and not the second (its `telemetry_every = 0` says why).
#[test]
fn the_baud_a_seven_joint_session_needs_at_1_khz() {
    let mut cfg = tsmc_hil::link::LinkConfig {
        telemetry_every: 0,
        ..Default::default()
    };
    let bare = tsmc_hil::link::required_baud::<7, 49>(&cfg, 1e-3);
    cfg.telemetry_every = 1;
    let with_telemetry = tsmc_hil::link::required_baud::<7, 49>(&cfg, 1e-3);
    println!(
        "7 joints at 1 kHz: {bare:.0} baud, {with_telemetry:.0} with a Telemetry every period"
    );
    assert!(
        bare < 2e6 && with_telemetry > 2e6,
        "{bare} {with_telemetry}"
    );
    // the measurement's 14 f32 and the command's 7 are most of it: at 10 bits a byte,
    // at least 14·4·10 bytes' worth of bits a millisecond
    assert!(bare >= 14.0 * 4.0 * 10.0 / 1e-3, "{bare}");
}

/// A real port paced to the wall clock (`--link serial --realtime`) whose baud cannot
/// carry a period's frames is refused before the port is opened, naming `--baud`; in
/// lock step the same rate is accepted (it only slows the run) and the run then fails
/// on the port itself.
#[test]
fn a_realtime_port_too_slow_for_its_period_is_refused_by_name() {
    use tsmc_hil::{Experiment, Target};
    let s = short(0.2);
    let run = |realtime| {
        let target = Target::Serial {
            port: "/nonexistent/tty".into(),
            baud: 115_200,
            realtime,
        };
        Experiment::new(s.clone(), target)
            .unwrap()
            .run(&tsmc_hil::Watch::new(&tsmc_hil::NoProgress))
            .unwrap_err()
    };
    let e = run(true);
    assert_eq!(e.field(), Some("--baud"), "{e}");
    assert!(e.to_string().contains("needs at least"), "{e}");
    let e = run(false);
    assert!(e.to_string().contains("/nonexistent/tty"), "{e}");
}
