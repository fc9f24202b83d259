//! Property: any scenario the validation accepts runs to its end or ends with a
//! stated status — never a panic, never a hang; any it refuses is refused with a
//! message (and, for a value, the field).

use std::time::{Duration, Instant};

use proptest::prelude::*;
use tsmc_hil::run::Status;
use tsmc_hil::run::{Experiment, LinkKind, Target, Watch};
use tsmc_hil::scenario::{Scenario, SECTION4};

/// Numeric keys of the Section 4 scenario (one value for all joints where per-joint).
const KEYS: &[&str] = &[
    "period",
    "controller.lambda",
    "controller.k",
    "controller.rho",
    "controller.adaptation",
    "controller.gamma",
    "controller.lambda_f",
    "controller.error_floor",
    "arm.m1",
    "arm.m2",
    "arm.l1",
    "arm.lc2",
    "arm.i1",
    "arm.v2",
    "arm.g",
    "initial.q",
    "initial.qd",
    "reference.offset",
    "plant.max_substep",
    "plant.coulomb",
    "plant.coulomb_velocity",
    "sensor.position_noise",
    "sensor.velocity_noise",
    "link.latency",
    "link.jitter",
    "link.compute",
    "link.drop",
    "link.corrupt",
    "link.duplicate",
    "link.delay",
    "link.delay_time",
    "link.outage_start",
    "link.outage_length",
];

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        // ordinary magnitudes (weighted so that about half the scenarios are accepted
        // and run), then either sign and the edges
        8 => (1e-6f64..1e-2).prop_map(|x| format!("{x:?}")),
        8 => (0.0f64..3.0).prop_map(|x| format!("{x:?}")),
        2 => (-3.0f64..0.0).prop_map(|x| format!("{x:?}")),
        1 => Just("0.0".to_owned()),
        1 => Just("1e9".to_owned()),
        1 => Just("1e-300".to_owned()),
        1 => Just("nan".to_owned()),
        1 => Just("inf".to_owned()),
        1 => Just("-inf".to_owned()),
    ]
}

static ACCEPTED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, .. ProptestConfig::default() })]

    #[test]
    fn accepted_scenarios_end_with_a_status(
        picks in prop::collection::vec((0..KEYS.len(), value()), 1..5),
        uart in any::<bool>(),
    ) {
        let mut o = vec!["duration=0.3".to_owned()];
        o.extend(picks.iter().map(|(k, v)| format!("{}={v}", KEYS[*k])));
        match Scenario::parse(SECTION4, &o) {
            Err(e) => {
                // refused: with a message; a refused value names its field
                prop_assert!(!e.to_string().is_empty());
                if e.message.contains("given") {
                    prop_assert!(e.field.is_some(), "{e}");
                }
            }
            Ok(s) => {
                ACCEPTED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let bar = tsmc_hil::NoProgress;
                let watch = Watch { progress: &bar, deadline: Some(Instant::now() + Duration::from_secs(20)), trace: None, record: None };
                let link = if uart { LinkKind::Uart } else { LinkKind::Ideal };
                let t0 = Instant::now();
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Experiment::new(s.clone(), Target::of(link).unwrap()).and_then(|x| x.run(&watch))));
                prop_assert!(r.is_ok(), "panicked on {o:?}");
                // bounded: the deadline plus one check interval at the worst substep rate
                prop_assert!(t0.elapsed() < Duration::from_secs(60), "{o:?}");
                if let Ok(Ok(run)) = r {
                    let st = run.summary.outcome.status;
                    // (link_failed: on the emulated link a latency, delay or loss that keeps
                    // most commands from the arm leaves the controller out of the loop)
                    prop_assert!(matches!(st, Status::Ok | Status::Diverged | Status::ControllerRefused | Status::TimedOut)
                        || (uart && st == Status::LinkFailed), "{st:?}");
                    if st != Status::Ok {
                        prop_assert!(run.summary.outcome.reason.is_some());
                        prop_assert!(run.summary.outcome.time.is_some());
                    }
                    // every reported figure is finite or absent
                    for j in &run.summary.joints {
                        for x in [j.max_abs_error_after_1s, j.rms_error_after_5s, j.max_abs_torque, j.torque_total_variation].into_iter().flatten() {
                            prop_assert!(x.is_finite(), "{o:?}: {j:?}");
                        }
                    }
                }
            }
        }
    }
}

/// The property above must exercise runs, not only refusals: runs it again in this
/// test's thread and counts the accepted scenarios.
#[test]
fn the_property_runs_scenarios() {
    accepted_scenarios_end_with_a_status();
    let n = ACCEPTED.load(std::sync::atomic::Ordering::Relaxed);
    assert!(n >= 20, "only {n} of 128 generated scenarios were accepted");
}
