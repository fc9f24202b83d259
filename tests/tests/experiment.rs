//! The paper's Section 4 experiment and the baselines, end to end through the runner.

use tsmc_hil::report::figures::paper_figures;
use tsmc_hil::report::{write_json, write_trace};
use tsmc_hil::run::Row;
use tsmc_hil::scenario::{Law, Scenario};
use tsmc_hil::study::compare::compare;
use tsmc_hil::{simulate, LinkKind};

/// The 60 s paper run (f32 controller, as on an MCU).
///
/// Thresholds, with the measured values (development machine) they guard:
/// - max |e| over t ≥ 1 s below 0.02 rad (measured 5.4e-3, 7.6e-3): the first second
///   is the reaching phase from e(0) = [−0.01, −0.1];
/// - RMS e over t ≥ 5 s below 5e-4 rad (measured 1.1e-4, 6.4e-5);
/// - the error at numerical zero (|e| < 1e-5) more than half the time after 5 s
///   (measured 70 %, 81 %), the finite-time claim;
/// - ‖Â − A‖ smaller at 60 s than at 0 s (measured 0.765 → 0.689);
/// - no non-finite value anywhere in the trace.
#[test]
fn paper_run_tracks() {
    let run = simulate(&Scenario::section4(), LinkKind::Ideal).unwrap();
    let s = &run.summary;
    assert_eq!(s.steps, 60_000);
    for j in &s.joints {
        assert!(j.max_abs_error_after_1s.unwrap() < 0.02, "{j:?}");
        assert!(j.rms_error_after_5s.unwrap() < 5e-4, "{j:?}");
        assert!(j.near_zero_fraction_after_5s.unwrap() > 0.5, "{j:?}");
    }
    assert!(s.parameter_error_final < s.parameter_error_initial);
    assert_eq!(s.non_finite_samples, 0);
    assert!(run
        .rows
        .iter()
        .all(|r| r.values().iter().all(|x| x.is_finite())));
}

/// The baselines in the order the paper claims, where they are:
/// - a linear surface (p = r = 1) converges only asymptotically: its error is at
///   numerical zero a smaller share of the time and its RMS error is larger;
/// - without adaptation the switching gain must grow (compare raises it) and the
///   torque chatters: total variation more than 10× the paper law's (measured ~180×).
///
/// Where the paper's claim does not show, the test says so instead of asserting it:
/// at Section 4's gains the composite (energy) term changes almost nothing against
/// tracking-error adaptation alone (γ = 0): RMS errors within 5 % of each other.
#[test]
fn baselines_ordered_as_claimed() {
    let mut scenario = Scenario::section4();
    scenario.duration = 30.0;
    let (cmp, _) = compare(&scenario, &tsmc_hil::NoProgress).unwrap();
    let by = |law: Law| cmp.runs.iter().find(|r| r.law == law).unwrap();
    let (paper, linear, tracking, none) = (
        by(Law::Paper),
        by(Law::Linear),
        by(Law::TrackingOnly),
        by(Law::NoAdaptation),
    );
    for j in 0..2 {
        let (p, l) = (&paper.joints[j], &linear.joints[j]);
        assert!(
            p.rms_error_after_5s.unwrap() < l.rms_error_after_5s.unwrap(),
            "joint {j}: paper {p:?} linear {l:?}"
        );
        assert!(
            p.near_zero_fraction_after_5s.unwrap() > l.near_zero_fraction_after_5s.unwrap(),
            "joint {j}"
        );
        assert!(
            none.joints[j].torque_total_variation.unwrap()
                > 10.0 * p.torque_total_variation.unwrap(),
            "joint {j}"
        );
        assert!(
            none.controller.rho.first() > paper.controller.rho.first(),
            "no-adaptation gain not raised"
        );
        let ratio = tracking.joints[j].rms_error_after_5s.unwrap() / p.rms_error_after_5s.unwrap();
        assert!(
            (0.95..1.05).contains(&ratio),
            "composite term now matters: ratio {ratio}"
        );
    }
}

/// `trace.csv`, `summary.json` and the figures exist and parse, with the columns the
/// issue names.
#[test]
fn outputs_parse() {
    let mut scenario = Scenario::section4();
    scenario.duration = 2.0;
    scenario.decimate = 10;
    let run = simulate(&scenario, LinkKind::Ideal).unwrap();
    let dir = tempfile::tempdir().unwrap();
    write_trace(
        &dir.path().join("trace.csv"),
        &run.rows,
        run.summary.precision,
    )
    .unwrap();
    write_json(&dir.path().join("summary.json"), &run.summary).unwrap();
    let figs = paper_figures(dir.path(), &run.rows, &run.summary.true_parameters).unwrap();
    for f in figs {
        let bytes = std::fs::read(&f).unwrap();
        assert_eq!(
            &bytes[..8],
            b"\x89PNG\r\n\x1a\n",
            "{} is not a PNG",
            f.display()
        );
    }
    let mut rdr = csv::Reader::from_path(dir.path().join("trace.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    let want = "t,q1,q2,qd1,qd2,qd_des1,qd_des2,e1,e2,tau1,tau2,s1,s2,ef,a1,a2,a3,a4,a5,a6,a7,q_des1,q_des2";
    for col in want.split(',') {
        assert!(header.iter().any(|h| h == col), "missing column {col}");
    }
    assert_eq!(header, Row::header(2, 7));
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 200);
    // values read back exactly
    let t1: f64 = rows[1][0].parse().unwrap();
    assert_eq!(t1, run.rows[1].t());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    for key in [
        "joints",
        "true_parameters",
        "a_hat_final",
        "excitation",
        "controller",
        "scenario",
    ] {
        assert!(json.get(key).is_some(), "summary.json lacks {key}");
    }
    for key in [
        "max_abs_error_after_1s",
        "rms_error_after_5s",
        "settle_time_1e3",
        "settle_time_1e4",
        "max_abs_torque",
        "torque_total_variation",
        "sliding_condition_fraction",
    ] {
        assert!(
            json["joints"][0].get(key).is_some(),
            "joint metrics lack {key}"
        );
    }
    assert_eq!(
        json["excitation"]["ww_eigenvalues"]
            .as_array()
            .unwrap()
            .len(),
        7
    );
}

/// `trace.csv` holds every value of the run in its own precision: the plant's columns
/// read back as the same `f64`, the f32 controller's as the same `f32` (its values,
/// widened, are what the run holds); and the text is the short form (`0.15`, `1.5e-17`).
#[test]
fn trace_values_read_back_exactly_in_their_own_precision() {
    use tsmc_hil::Precision;
    for precision in [Precision::F32, Precision::F64] {
        let mut scenario = Scenario::section4();
        scenario.duration = 1.0;
        scenario.precision = precision;
        let run = simulate(&scenario, LinkKind::Ideal).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        write_trace(&path, &run.rows, precision).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let header = Row::header(2, 7);
        let narrow_from = header.iter().position(|h| h == "tau1").unwrap();
        for (line, row) in text.lines().skip(1).zip(&run.rows) {
            for (i, (field, &x)) in line.split(',').zip(row.values()).enumerate() {
                if precision == Precision::F32 && i >= narrow_from {
                    let v: f32 = field.parse().unwrap();
                    assert_eq!(
                        f64::from(v).to_bits(),
                        x.to_bits(),
                        "{} = {field}",
                        header[i]
                    );
                } else {
                    let v: f64 = field.parse().unwrap();
                    assert!(
                        v.to_bits() == x.to_bits() || (v.is_nan() && x.is_nan()),
                        "{} = {field}",
                        header[i]
                    );
                }
            }
        }
        if precision == Precision::F32 {
            // Â(0)'s 0.15 is written as the f32 it is, not as 0.15000000596046448
            assert!(
                text.lines().nth(1).unwrap().contains(",0.15,"),
                "{}",
                text.lines().nth(1).unwrap()
            );
        }
        assert!(
            !text.contains("0.0000000000"),
            "fixed notation where scientific is shorter"
        );
    }
}
