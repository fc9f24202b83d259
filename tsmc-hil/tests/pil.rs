//! Processor in the loop: the firmware under QEMU. These tests need the
//! `thumbv7em-none-eabihf` target and QEMU (`scripts/install-qemu.sh`), which a plain
//! `cargo test --workspace` does not install; they are `#[ignore]`d there and `.ci/run`
//! runs them by name after installing both. Without QEMU they fail, never pass silently.

mod common;

use tsmc_hil::link::qemu::Board;
use tsmc_hil::run::{pil, Watch};
use tsmc_hil::run::{run_with, LinkKind, RunResult};
use tsmc_hil::scenario::Scenario;

/// Runs `scenario` (3 s) through the firmware and through the host's ideal link and
/// checks: it tracks, the firmware reports its step time, and — fed the same
/// measurements — it returns exactly the torques of the host's f32 controller (the same
/// Rust code and the same math on both sides, IEEE arithmetic on both FPUs, no fused
/// multiply-add contraction), so the lock-step trace equals the ideal link's bit for
/// bit.
fn pil_matches_sil(scenario: Scenario, board: Board) -> RunResult {
    pil_matches_sil_within(scenario, board, 0.05, STACK_BUDGET)
}

/// The two-link firmware's stack budget (bytes).
const STACK_BUDGET: u32 = 4096;

/// As [`pil_matches_sil`], the tracking error after the first second within `bound`
/// (rad) on every joint and the stack high-water within `stack` bytes.
fn pil_matches_sil_within(
    mut scenario: Scenario,
    board: Board,
    bound: f64,
    stack: u32,
) -> RunResult {
    // a Telemetry every period: every period profiled (the checks below count them)
    scenario.link.telemetry_every = 1;
    scenario.duration = 3.0;
    let pil =
        pil::run(&scenario, board, false, &Watch::new(&tsmc_hil::NoProgress)).expect("PIL run");
    let l = pil.summary.link_stats.clone().unwrap();
    assert_eq!(l.periods_without_command, 0, "{l:?}");
    let p = l.firmware_profile.unwrap();
    // each step's telemetry follows its command: the last one is still on the wire
    assert_eq!(p.steps, 2999);
    // a real count: between the cheapest possible step and a runaway
    assert!(p.median > 500.0 && p.max < 100_000.0, "{p:?}");
    assert!(p.min <= p.mean && p.mean <= p.max, "{p:?}");
    // the whole period: each Telemetry reports the period before it, so the first has
    // none and the last period's is still on the wire
    let d = p.period;
    assert_eq!(d.periods, 2998, "{d:?}");
    // the step part is read between the same two clock reads as the step's own count,
    // period by period; the period profile holds one step fewer (the last period's
    // Telemetry is still on the wire), so the two sums differ by exactly one step's count.
    // Medians are not compared: over 2,998 and 2,999 samples they differ by up to the gap
    // between two middle order statistics (one SysTick tick, 5.95 instructions, seen in
    // CI on the six-link chain). Tolerance: the sums are ~6e7, each mean a sum over a
    // count, so f64 rounding is ~1e-8; 1e-9 of the sum is far above that and far below a
    // tick.
    let missing = p.mean * p.steps as f64 - d.step.mean * d.periods as f64;
    let tol = 1e-9 * p.mean * p.steps as f64;
    assert!(
        missing >= p.min - tol && missing <= p.max + tol,
        "one step's count {missing} outside [{}, {}]: {d:?} {p:?}",
        p.min,
        p.max
    );
    // the total is the parts' sum period by period, so its mean is their means' sum
    let sum = d.receive_decode.mean + d.reference.mean + d.step.mean + d.encode_send.mean;
    assert!((d.total.mean - sum).abs() < 1e-6 * sum, "{d:?}");
    // every part is real work: decoding, a reference, encoding cost something
    assert!(
        d.receive_decode.min > 0.0 && d.reference.min > 0.0 && d.encode_send.min > 0.0,
        "{d:?}"
    );
    // a 1 ms period is tens of thousands of instructions' worth: no overrun
    assert_eq!(d.overruns, 0, "{d:?}");
    // the stack budget, measured by painting: a real count, within it
    assert!(p.stack_bytes > 256 && p.stack_bytes <= stack, "{p:?}");
    for j in &pil.summary.joints {
        assert!(j.max_abs_error_after_1s.unwrap() < bound, "{j:?}");
    }
    // the ideal link has no node: the same scenario with the event-triggered one
    let mut event = scenario.clone();
    event.link.node_step = tsmc_hil::link::NodeStep::Event;
    let (sil, _) = run_with(&event, LinkKind::Ideal, &tsmc_hil::NoProgress).unwrap();
    assert_eq!(sil.rows.len(), pil.rows.len());
    for (a, b) in sil.rows.iter().zip(&pil.rows) {
        assert_eq!(
            a.tau(),
            b.tau(),
            "SIL and PIL torques differ at t = {}",
            a.t()
        );
    }
    pil
}

/// The paper's scenario with the two-link model (28).
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn firmware_in_the_loop_tracks_and_matches_the_host() {
    let pil = pil_matches_sil(Scenario::section4(), Board::Mps2);
    for j in &pil.summary.joints {
        assert!(j.max_abs_error_after_1s.unwrap() < 0.02, "{j:?}");
    }
}

/// The same arm and experiment with the generic planar model, on the `planar` build of
/// the firmware for each board: the generic code path runs on the target and matches
/// the host too.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn planar_firmware_in_the_loop_matches_the_host() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/section4_planar.toml"
    ))
    .unwrap();
    for board in Board::ALL {
        let pil = pil_matches_sil(Scenario::parse(&text, &[]).unwrap(), board);
        assert_eq!(pil.summary.true_parameters.len(), 6);
    }
}

/// The shipped three-link scenario on the `planar3` firmware (built at opt-level "s";
/// its geometry and reference sent over the wire, which it requires), on both boards:
/// bit-exact with the host.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn three_link_firmware_in_the_loop_matches_the_host() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/three_link.toml"
    ))
    .unwrap();
    for board in Board::ALL {
        let s = Scenario::parse(&text, &[]).unwrap();
        let pil = pil_matches_sil_within(s, board, THREE_LINK_BOUND, CHAIN_STACK_BUDGET);
        assert_eq!(pil.summary.true_parameters.len(), 9);
    }
}

/// The three-link scenario's error bound after the first second of its 3 s: its host
/// run (`--link ideal --duration 3`, which PIL must equal bit for bit) reaches 0.010
/// rad at most; five times that fails a run that stops tracking.
const THREE_LINK_BOUND: f64 = 0.05;

/// The shipped six-link chain (`scenarios/six_link.toml`: the largest a scenario
/// describes, every link of another length and mass so that a length taken from the
/// wrong index shows, with the boundary layer, the projection and the torque limit
/// on): the `planar6` firmware on the STM32F405 equals the host bit for bit.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn six_link_firmware_in_the_loop_matches_the_host() {
    let pil = pil_matches_sil_within(six_link(), Board::F405, SIX_LINK_BOUND, CHAIN_STACK_BUDGET);
    assert_eq!(pil.summary.true_parameters.len(), 18);
}

/// The stack budget of the chains' firmware (bytes): their matrices are up to
/// 6 × 18 and 18 × 18 `f32`s, and the `small` profile inlines less (deeper frames).
const CHAIN_STACK_BUDGET: u32 = 16 * 1024;

/// As [`THREE_LINK_BOUND`], for [`six_link`]: its host run reaches 0.015 rad at most
/// after the first second of 3 s; three times that fails a run that stops tracking.
const SIX_LINK_BOUND: f64 = 0.05;

fn six_link() -> Scenario {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/six_link.toml"
    ))
    .unwrap();
    Scenario::parse(&text, &[]).unwrap()
}

/// A URDF scenario in `f32` (the firmware's precision; the shipped files run `f64` on
/// the host), on the parameter set `set`.
fn urdf_scenario(name: &str, set: &str) -> Scenario {
    let path = format!("{}/../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    let overrides = [
        "precision=\"f32\"".to_string(),
        format!("arm.parameter_set=\"{set}\""),
    ];
    Scenario::load(Some(std::path::Path::new(&path)), &overrides).unwrap()
}

/// The stack budget of the spatial chains' firmware (bytes): the issue's 16 KiB. The
/// Panda's base-set build measured 11.8 KB (its `7 × 70` full regressor and the `7 × 49`
/// selection, at opt-level "s").
const SPATIAL_STACK_BUDGET: u32 = 16 * 1024;

/// The UR5 (`scenarios/ur5.toml`, six joints, its full set of 60 parameters) on the
/// `spatial6-full` firmware of the STM32F405, 3,000 steps in lock step: its torques
/// are the host's `f32` controller's bit for bit (the chain, gravity and parameter map
/// sent as a SpatialGeometry, taken by the node as they are).
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn ur5_firmware_in_the_loop_matches_the_host() {
    let s = urdf_scenario("ur5", "full");
    let pil = pil_matches_sil_within(s, Board::F405, URDF_BOUND, SPATIAL_STACK_BUDGET);
    assert_eq!(pil.summary.true_parameters.len(), 60);
}

/// The Panda (`scenarios/panda.toml`, seven joints) on the STM32F405: on its base set
/// (43 parameters in the `spatial7` build's 49 slots, the build the 1 kHz budget is
/// for) and on its full set of 70 (`spatial7-full`), each 3,000 steps bit-exact with the
/// host. The period profiles are printed (the README's table comes from them).
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn panda_firmware_in_the_loop_matches_the_host() {
    for (set, count) in [("base", 43), ("full", 70)] {
        let s = urdf_scenario("panda", set);
        let pil = pil_matches_sil_within(s, Board::F405, URDF_BOUND, SPATIAL_STACK_BUDGET);
        assert_eq!(pil.summary.true_parameters.len(), count);
        let p = pil.summary.link_stats.unwrap().firmware_profile.unwrap();
        println!("panda {set} set on the f405: {p:?}");
    }
}

/// The URDF arms' error bound after the first second of their 3 s in `f32`: their runs
/// (`--controller qemu --board f405 --precision f32 --duration 3`, equal to the host's
/// bit for bit) reach at most 1.4e-3 rad (the Panda, either set) and 9.9e-4 (the UR5,
/// either set); 0.01, seven times that, fails a run that stops tracking.
const URDF_BOUND: f64 = 0.01;

/// Every scenario the repository ships (`scenarios/*.toml`: the two-link and planar
/// Section 4 runs with either reference, the soak run's noise, quantisation and
/// projection, the three-link arm, the URDF arms in `f32` on their spatial builds)
/// runs on the STM32F405 firmware built for its arm, 1 s of it, and its torques are
/// the host's bit for bit.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn every_shipped_scenario_runs_on_the_firmware() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios");
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 6, "{names:?}");
    for path in names {
        let mut s = Scenario::load(Some(&path), &[]).unwrap();
        s.duration = 1.0;
        s.link.node_step = tsmc_hil::link::NodeStep::Event;
        if matches!(s.arm, tsmc_hil::scenario::ArmSpec::Urdf(_)) {
            // the firmware runs f32; the shipped URDF scenarios run f64 on the host
            s.precision = tsmc_hil::scenario::Precision::F32;
        }
        let bar = tsmc_hil::NoProgress;
        let pil = pil::run(&s, Board::F405, false, &Watch::new(&bar))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            pil.summary.outcome.status,
            tsmc_hil::run::Status::Ok,
            "{}",
            path.display()
        );
        let (sil, _) = run_with(&s, LinkKind::Ideal, &tsmc_hil::NoProgress).unwrap();
        assert_eq!(sil.rows.len(), pil.rows.len(), "{}", path.display());
        for (a, b) in sil.rows.iter().zip(&pil.rows) {
            assert_eq!(a.tau(), b.tau(), "{} at t = {}", path.display(), a.t());
        }
    }
}

/// The paper's scenario on the STM32F405 build (USART2 by interrupt into a ring, SysTick
/// at 168 MHz), under QEMU's netduinoplus2: bit-exact with the host.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn f405_firmware_in_the_loop_matches_the_host() {
    let pil = pil_matches_sil(Scenario::section4(), Board::F405);
    let p = pil.summary.link_stats.unwrap().firmware_profile.unwrap();
    assert!(p.unit.contains("STM32F405"), "{p:?}");
}

/// A session that crosses 2³² µs (4,294.967 s) on the firmware: started at 4,293.5 s
/// on the arm's reference state, 3 s long. The firmware's wire time, sequence checks
/// and reference evaluation cross the point where the 32-bit time used to wrap, and
/// still match the host bit for bit.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn firmware_session_crosses_the_32_bit_microsecond_point() {
    let mut s = Scenario::section4();
    s.start_time = 4293.5;
    let r = s.reference::<2>().unwrap().evaluate(s.start_time);
    s.initial.q = r.q.iter().copied().collect::<Vec<f64>>().into();
    s.initial.qd = r.qd.iter().copied().collect::<Vec<f64>>().into();
    let pil = pil_matches_sil(s, Board::F405);
    assert_eq!(pil.summary.outcome.status, tsmc_hil::run::Status::Ok);
    let last = pil.rows.last().unwrap();
    assert!(last.t() > 4296.4, "{}", last.t());
}

/// Another reference than the one the firmware is built with (Section 4's offsets,
/// amplitudes, frequencies and phases all changed), sent over the wire as a Trajectory:
/// the firmware follows it, bit-exact with the host, on both boards.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn firmware_follows_a_reference_sent_over_the_wire() {
    let overrides = [
        "reference.offset=[0.7, 1.2]".to_string(),
        "reference.amplitude=[[0.25, 0.3], [0.45, 0.5]]".to_string(),
        "reference.omega=[[0.8, 0.15], [1.0, 0.12]]".to_string(),
        "reference.phase=[[-1.4, -1.6], [-1.5, -1.7]]".to_string(),
    ];
    let s = Scenario::load(None, &overrides).unwrap();
    assert_ne!(
        s.reference::<2>().unwrap(),
        tsmc_core::SumOfSines::section4()
    );
    for board in Board::ALL {
        pil_matches_sil(s.clone(), board);
    }
}

/// The shipped golden recordings (tests/data/section4_pil.mcap, recorded from the
/// mps2-an386 firmware; tests/data/panda_pil.mcap, the Panda from the F405's spatial
/// build) replay against the firmware on both boards with every command identical bit
/// for bit: the regression test a firmware change must pass.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn golden_recording_replays_against_the_firmware() {
    // Section 4 from mps2's two-link build, and the Panda on its base set from the
    // F405's `spatial7` build (`tests/record.rs` says how each was recorded)
    for (name, commands) in [("section4_pil.mcap", 300), ("panda_pil.mcap", 100)] {
        let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
        let rec = tsmc_hil::run::replay::Recording::read(std::path::Path::new(&path)).unwrap();
        for board in [Board::Mps2, Board::F405] {
            let report = tsmc_hil::run::replay::against_firmware(&rec, board).unwrap();
            assert!(report.passed(), "{name} on {board:?}: {report:?}");
            assert_eq!(report.recorded_commands, commands, "{name}");
        }
    }
}

/// The time-triggered firmware (`link.node_step = "timer"`: the step in the SysTick-
/// driven control interrupt, replies through the non-blocking transmitter), in lock
/// step on the F405: each measurement is stepped at the tick after it arrived, with its
/// own time, so the torques are still the host's bit for bit. (On the F405 only: the
/// time-triggered mps2 firmware is run by the free-running test below.)
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn time_triggered_firmware_matches_the_host() {
    let mut s = Scenario::section4();
    s.link.node_step = tsmc_hil::link::NodeStep::Timer;
    let pil = pil_matches_sil(s, Board::F405);
    let d = pil
        .summary
        .link_stats
        .unwrap()
        .firmware_profile
        .unwrap()
        .period;
    println!("time-triggered f405 period: {d:?}");
}

/// Free-running QEMU (no instruction counting: the firmware keeps the host's time, its
/// watchdog active) against the plant paced to the wall clock, the firmware
/// time-triggered and the host applying a command when it arrives (`late_policy =
/// "apply"`), 3 s at a 10 ms period on each board (QEMU's UART carries about a byte
/// every 55 µs, too slow for 1 ms: `pil::FREE_RUNNING_MIN_PERIOD`). Checked: every
/// period accounted for (on time or missed), at most a tenth of the periods without a
/// command reaching the arm, the watchdog never tripped, the arm tracks. How many periods were on time depends on the phase
/// between the host's clock and the firmware's tick and on the machine's load; the
/// figures are printed.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn free_running_firmware_tracks_in_real_time() {
    for board in Board::ALL {
        // Up to three attempts a board, each printed; the board passes when one meets
        // every check. Why: whether a command makes its 10 ms period depends on how the
        // VM schedules QEMU and the host, not on the firmware alone — on this project's
        // idle 2-core VM the same firmware (the previous round's, rebuilt) passed three
        // runs in a row and then missed 116 of 300 periods and diverged in the next
        // three. A firmware that cannot keep real time fails all three.
        let mut failures = Vec::new();
        for attempt in 1..=3 {
            match free_running_attempt(board) {
                Ok(said) => {
                    println!("attempt {attempt}: {said}");
                    break;
                }
                Err(why) => {
                    println!("attempt {attempt} failed: {why}");
                    failures.push(why);
                }
            }
        }
        assert!(
            failures.len() < 3,
            "{board:?}: three attempts failed: {failures:#?}"
        );
    }
}

/// One free-running run on `board`: its figures, or which check failed.
fn free_running_attempt(board: Board) -> Result<String, String> {
    let mut s = Scenario::section4();
    s.duration = 3.0;
    s.period = 0.01;
    s.link.node_step = tsmc_hil::link::NodeStep::Timer;
    s.link.late_policy = tsmc_hil::link::LatePolicy::Apply;
    assert!(pil::free_running_feasibility(&s).is_none());
    let r =
        pil::run(&s, board, true, &Watch::new(&tsmc_hil::NoProgress)).expect("free-running run");
    let l = r.summary.link_stats.clone().unwrap();
    let rt = l.realtime.clone().expect("real-time statistics");
    let said = format!(
        "{board:?}: periods {}, on time {}, missed {}, late {} (applied {}), host overruns \
         {}, latency p50/p99/max {:.0}/{:.0}/{:.0} µs, watchdog trips {}, periods without \
         command {}, status {:?}",
        rt.periods,
        rt.on_time,
        rt.missed,
        rt.late_commands,
        l.late_applied,
        rt.host_overruns,
        rt.latency_p50 * 1e6,
        rt.latency_p99 * 1e6,
        rt.latency_max * 1e6,
        l.watchdog_trips,
        l.periods_without_command,
        r.summary.outcome.status
    );
    let check = |ok: bool, what: &str| {
        if ok {
            Ok(())
        } else {
            Err(format!("{what}: {said}"))
        }
    };
    check(rt.periods == 300, "every period run")?;
    check(
        rt.on_time + rt.missed == rt.periods,
        "every period accounted for",
    )?;
    // on-time latencies lie within their period
    check(
        rt.latency_max <= s.period,
        "on-time latencies within the period",
    )?;
    // commands reach the arm, on time or applied late: how many are on time depends
    // on the phase and the machine's load (with the other core busy compiling, one
    // run here had none on time on mps2 and 298 of 300 applied late)
    check(
        l.periods_without_command * 10 <= rt.periods,
        "at most a tenth of the periods without a command",
    )?;
    check(l.watchdog_trips == 0, "no watchdog trip")?;
    check(
        r.summary.outcome.status == tsmc_hil::Status::Ok,
        "the run ended ok",
    )?;
    for j in &r.summary.joints {
        // a period of delay and a 10 ms period: looser than lock step's 0.02 rad
        // (measured here: 1.7e-3 and 2.8e-3 rad)
        check(
            j.max_abs_error_after_1s.is_some_and(|e| e < 0.05),
            "tracking within 0.05 rad after 1 s",
        )?;
    }
    Ok(said)
}

/// A URDF arm of a joint count the firmware has no build for (three of the Panda's
/// joints, the rest locked) is refused before anything is built, naming the counts
/// there are builds for and the arm's; so is an `f64` URDF run.
#[test]
fn a_spatial_chain_without_a_build_is_refused_by_reason() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/panda.toml");
    let three = [
        r#"arm.joints=["panda_joint1","panda_joint2","panda_joint3"]"#,
        "arm.locked={panda_joint4=-1.0}",
        "controller.k=[8.7,8.7,8.7]",
        "controller.rho=[3.0,8.0,3.0]",
        "controller.torque_limit=[87.0,87.0,87.0]",
        "plant.torque_limit=[87.0,87.0,87.0]",
        "initial.q=[0.0,0.0,0.0]",
        "reference.offset=[0.0,0.0,0.0]",
        "reference.amplitude=[[0.3,0.15],[0.3,0.15],[0.3,0.15]]",
        "reference.omega=[[0.8,2.1],[0.9,1.7],[1.0,1.3]]",
        "reference.phase=[[0.0,0.0],[0.0,0.0],[0.0,0.0]]",
        r#"precision="f32""#,
    ]
    .map(String::from);
    let s = Scenario::load(Some(std::path::Path::new(path)), &three).unwrap();
    let e = pil::check(&s).unwrap_err().to_string();
    assert!(e.contains("[6, 7]") && e.contains("this arm's 3"), "{e}");
    let f64_run = Scenario::load(Some(std::path::Path::new(path)), &[]).unwrap();
    let e = pil::check(&f64_run).unwrap_err().to_string();
    assert!(e.contains("f32"), "{e}");
}

/// The warning before a free-running run at a period QEMU's UART cannot keep.
#[test]
fn free_running_qemu_warns_below_its_period() {
    let mut s = Scenario::section4();
    let w = pil::free_running_feasibility(&s).expect("1 ms is too fast for QEMU's UART");
    assert!(w.contains("1.0 ms") && w.contains("period=0.01"), "{w}");
    s.period = pil::FREE_RUNNING_MIN_PERIOD;
    assert!(pil::free_running_feasibility(&s).is_none());
}

/// The firmware keeps its period when nothing arrives (free-running QEMU: the guest's
/// clock is the host's, so its SysTick ticks in wall time). The two-link build on each
/// board, at a 10 ms period (QEMU's UART carries a byte about every 55 µs; a 185-byte
/// Hello takes 10 ms), `watchdog_periods = 5`, five trips: one measurement arms the
/// watchdog; the Fault arrives 50–60 ms after it (it trips at the sixth tick after the
/// measurement, the first 0–10 ms after it) — the median within [50, 70] ms (one
/// period of slack: this VM is descheduled for about 10 ms at a time); the latched
/// WATCHDOG Commands come one a tick (median spacing within 3 ms of the period; a burst
/// gives about 0); the recovery Hello is answered by its HelloAck with nothing after it
/// (the ticks while the Hello is still on the wire may send latched Commands before
/// it), so the next measurement is accepted, not a re-trip.
#[test]
#[ignore = "needs QEMU and the thumbv7em target: run by .ci/run after scripts/install-qemu.sh"]
fn free_running_firmware_keeps_its_period_when_the_line_is_idle() {
    use std::io::{Read, Write};
    use std::time::{Duration, Instant};
    use tsmc_hil::link::qemu::{build, Firmware, Qemu};
    use tsmc_proto::{status, Decoder, Message};
    let mut s = Scenario::section4();
    s.period = 0.01;
    s.link.watchdog_periods = 5;
    let hello = tsmc_hil::link::hello_bytes(tsmc_hil::link::hello_of(
        &s.config::<f32, 2, 7>().unwrap(),
        s.period,
        &s.link,
    ))
    .unwrap();
    for board in Board::ALL {
        let elf = build(board, Firmware::TwoLink).expect("firmware build");
        let mut qemu = Qemu::start_free_running(board, &elf).expect("QEMU");
        let mut decoder = Decoder::<2, 7>::new();
        // every message that arrives within `for_`, with its arrival time
        let mut read_for = |stream: &mut std::net::TcpStream, for_: Duration| {
            let end = Instant::now() + for_;
            let (mut got, mut buf) = (Vec::new(), [0u8; 256]);
            loop {
                let left = end.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return got;
                }
                stream.set_read_timeout(Some(left)).unwrap();
                if let Ok(n) = stream.read(&mut buf) {
                    let at = Instant::now();
                    for &b in &buf[..n] {
                        if let Some(Ok((_, m))) = decoder.feed(b) {
                            got.push((at, m));
                        }
                    }
                }
            }
        };
        // the board boots first (the F405 build takes a while under QEMU): Hellos until
        // one is answered
        let booted = (0..50).any(|_| {
            qemu.stream.write_all(&hello).unwrap();
            read_for(&mut qemu.stream, Duration::from_millis(100))
                .iter()
                .any(|(_, m)| matches!(m, Message::HelloAck))
        });
        assert!(booted, "{board:?}: no HelloAck in 50 tries");
        let (mut trips, mut spacings) = (Vec::new(), Vec::new());
        for trial in 0..5u32 {
            qemu.stream.write_all(&hello).unwrap();
            let answer = read_for(&mut qemu.stream, Duration::from_millis(100));
            let messages: Vec<_> = answer.iter().map(|(_, m)| m).collect();
            assert!(
                matches!(messages.last(), Some(Message::HelloAck))
                    && messages[..messages.len() - 1].iter().all(
                        |m| matches!(m, Message::Command(c) if c.status & status::WATCHDOG != 0)
                    ),
                "{board:?} trial {trial}: the Hello's answer {messages:?}"
            );
            let seq = trial + 1;
            let m = Message::<2, 7>::Measurement(tsmc_proto::Measurement {
                time_us: 10_000 * u64::from(seq),
                q: [0.0, 0.0],
                qd: [0.0, 0.0],
            });
            qemu.stream
                .write_all(&tsmc_hil::link::frame_bytes(seq, &m))
                .unwrap();
            let sent = Instant::now();
            let got = read_for(&mut qemu.stream, Duration::from_millis(250));
            assert!(
                matches!(got.first(), Some((_, Message::Command(c))) if c.status & status::WATCHDOG == 0),
                "{board:?} trial {trial}: the measurement is answered, not a re-trip: {:?}",
                got.first()
            );
            let (trip, spacing) =
                common::watchdog_trip(&got, sent, &format!("{board:?} trial {trial}, in 250 ms"));
            trips.push(trip);
            spacings.extend(spacing);
        }
        let (trip, spacing) = (common::median(&mut trips), common::median(&mut spacings));
        println!("{board:?}: watchdog trip after {trip:.4} s (median of 5: {trips:?}), latched Commands every {spacing:.4} s (median)");
        assert!((0.050..=0.070).contains(&trip), "{board:?}: trip {trips:?}");
        assert!(
            (0.007..=0.013).contains(&spacing),
            "{board:?}: spacing {spacing} s"
        );
    }
}
