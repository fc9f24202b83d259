//! Exciting references: the Fourier kind is the series it says (values, derivatives,
//! period), refuses what does not belong to it by name; the optimiser keeps every limit
//! at every instant (checked far finer than it sampled), is deterministic, says so when
//! the limits leave no room; the shipped optimised scenarios are within their limits and
//! share one reference; with that reference the estimates converge where Section 4's do
//! not, in f32 and f64; the CLI's optimise-reference and convergence commands.

use tsmc_core::{ArmModel, SumOfSines, TwoLink};
use tsmc_hil::run::convergence::{study, Convergence};
use tsmc_hil::scenario::exciting::{optimise, DesignOptions};
use tsmc_hil::scenario::{Scenario, SECTION4, SECTION4_FOURIER, SECTION4_PLANAR_FOURIER};

const FOURIER: &str = r#"
[reference]
kind = "fourier"
offset = [0.5, 1.0]
base_period = 4.0
harmonics = [[1, 3], [2, 5]]
sine = [[0.2, -0.05], [0.1, 0.02]]
cosine = [[-0.1, 0.03], [0.15, -0.01]]
"#;

/// Section 4 with `reference` in place of its own.
fn with_reference(reference: &str) -> Result<Scenario, tsmc_hil::ScenarioError> {
    let start = SECTION4.find("[reference]").unwrap();
    let end = SECTION4[start..].find("\n[").unwrap() + start;
    let text = format!(
        "{}{}{}",
        &SECTION4[..start],
        reference.trim(),
        &SECTION4[end..]
    );
    Scenario::parse(&text, &[])
}

/// `θd`, `θ̇d`, `θ̈d` of the series written out term by term (the definition).
fn series(t: f64) -> [[f64; 3]; 2] {
    let w = 2.0 * std::f64::consts::PI / 4.0;
    let rows = [
        (0.5, [(1.0, 0.2, -0.1), (3.0, -0.05, 0.03)]),
        (1.0, [(2.0, 0.1, 0.15), (5.0, 0.02, -0.01)]),
    ];
    rows.map(|(c, terms)| {
        let mut out = [c, 0.0, 0.0];
        for (n, a, b) in terms {
            let (s, co) = (n * w * t).sin_cos();
            let v = n * w;
            out[0] += a * s + b * co;
            out[1] += v * (a * co - b * s);
            out[2] += -v * v * (a * s + b * co);
        }
        out
    })
}

/// The Fourier kind compiles to sines that are the series: values and both derivatives
/// at 200 times, to 1e-12 (a few roundings of terms of order 1 rad/s²); periodic with
/// the base period to 1e-12 (the phase `ω t` is formed in f64: its rounding at
/// t ≈ 400 s is ≈ 1e-13 rad, times the acceleration's ω² ≈ 62).
#[test]
fn the_fourier_kind_is_its_series_and_periodic() {
    let s = with_reference(FOURIER).unwrap();
    let r: SumOfSines<f64, 2, 2> = s.reference::<2>().unwrap();
    for k in 0..200 {
        let t = 0.37 * k as f64;
        let p = r.evaluate(t);
        let want = series(t);
        for (i, want) in want.iter().enumerate() {
            let got = [p.q[i], p.qd[i], p.qdd[i]];
            for (d, (g, w)) in got.iter().zip(want).enumerate() {
                assert!(
                    (g - w).abs() < 1e-12,
                    "t {t}, joint {i}, derivative {d}: {g} vs {w}"
                );
            }
        }
        let later = r.evaluate(t + 100.0 * 4.0);
        assert!((later.q - p.q).abs().max() < 1e-12, "t {t}");
        assert!((later.qdd - p.qdd).abs().max() < 1e-10, "t {t}");
    }
    // it round-trips through TOML as a Fourier reference
    let again = Scenario::parse(&toml::to_string(&s).unwrap(), &[]).unwrap();
    assert_eq!(again.reference, s.reference);
}

/// Every wrong Fourier reference is refused with its field named.
#[test]
fn bad_fourier_references_name_their_field() {
    let cases: &[(&str, &str, &str)] = &[
        ("base_period = 4.0", "", "reference.base_period"),
        (
            "base_period = 4.0",
            "base_period = 0.0",
            "reference.base_period",
        ),
        (
            "base_period = 4.0",
            "base_period = -1.0",
            "reference.base_period",
        ),
        (
            "harmonics = [[1, 3], [2, 5]]",
            "harmonics = [[0, 3], [2, 5]]",
            "reference.harmonics[0][0]",
        ),
        (
            "harmonics = [[1, 3], [2, 5]]",
            "harmonics = [[1, 3], [2, -5]]",
            "reference.harmonics[1][1]",
        ),
        (
            "harmonics = [[1, 3], [2, 5]]",
            "harmonics = [[1, 3]]",
            "reference.harmonics",
        ),
        (
            "harmonics = [[1, 3], [2, 5]]",
            "harmonics = [[1, 3], [2, 5000]]",
            "reference.harmonics",
        ),
        ("sine = [[0.2, -0.05], [0.1, 0.02]]", "", "reference.sine"),
        (
            "cosine = [[-0.1, 0.03], [0.15, -0.01]]",
            "cosine = [[-0.1, 0.03], [0.15, nan]]",
            "reference.cosine[1][1]",
        ),
        (
            "kind = \"fourier\"",
            "kind = \"fourier\"\namplitude = [[1.0, 1.0], [1.0, 1.0]]",
            "reference.amplitude",
        ),
        (
            "kind = \"fourier\"",
            "kind = \"sines\"",
            "reference.base_period",
        ),
        (
            "kind = \"fourier\"",
            "kind = \"chebyshev\"",
            "reference.kind",
        ),
    ];
    for (from, to, field) in cases {
        let text = FOURIER.replace(from, to);
        let e = with_reference(&text).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(*field), "{from} → {to}: {e}");
    }
    // and a sines reference with a Fourier field
    let start = SECTION4.find("[reference]").unwrap() + "[reference]".len();
    let text = format!(
        "{}\nsine = [[0.1, 0.1], [0.1, 0.1]]{}",
        &SECTION4[..start],
        &SECTION4[start..]
    );
    let e = Scenario::parse(&text, &[]).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("reference.sine"), "{e}");
}

/// The limits of a scenario are checked by name too.
#[test]
fn bad_limits_name_their_field() {
    for (set, field) in [
        ("limits.qd_max=[2.0, 0.0]", "limits.qd_max[1]"),
        ("limits.qdd_max=-1.0", "limits.qdd_max"),
        ("limits.q_max=[1.7, -1.0]", "limits.q_max[1]"),
        ("limits.torque_max=[1.0, 1.0, 1.0]", "limits.torque_max"),
    ] {
        let e = Scenario::parse(SECTION4, &[set.to_owned()]).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(field), "{set}: {e}");
    }
}

/// The worst excursion of reference `r` beyond `s`'s limits over `[0, span)` on
/// `points` points (positive: outside), with the inverse-dynamics torque of the model
/// (28) and the true parameters.
fn worst_excursion(s: &Scenario, r: &SumOfSines<f64, 2, 2>, span: f64, points: usize) -> f64 {
    let l = s.limits::<2>().unwrap().unwrap();
    let model = TwoLink { g: 9.81 };
    let a = tsmc_core::Config::<f64, 2, 7>::section4_truth();
    let mut worst = f64::NEG_INFINITY;
    for k in 0..points {
        let p = r.evaluate(span * k as f64 / points as f64);
        let tau = model.torque_regressor(&p.q, &p.qd, &p.qd, &p.qdd) * a;
        for i in 0..2 {
            worst = worst
                .max(l.q_min[i] - p.q[i])
                .max(p.q[i] - l.q_max[i])
                .max(p.qd[i].abs() - l.qd_max[i])
                .max(p.qdd[i].abs() - l.qdd_max[i])
                .max(tau[i].abs() - l.torque_max[i]);
        }
    }
    worst
}

fn options(samples: usize, evaluations: usize) -> DesignOptions {
    DesignOptions {
        harmonics: vec![[1, 4], [2, 3]],
        samples,
        evaluations,
        ..DesignOptions::default()
    }
}

/// The optimiser keeps every limit: checked on 100,000 points a period (the optimiser
/// sampled 200, so between its points the h²/8 bound is what holds the limits), for
/// the scenario's limits and for tighter ones where each kind of limit binds; it beats
/// the Section 4 reference's λ_min; it is deterministic in its seed.
#[test]
fn the_optimiser_respects_every_limit() {
    let sets: [&[&str]; 3] = [
        &[],
        // speed and acceleration bind
        &["limits.qd_max=[0.8, 0.6]", "limits.qdd_max=[2.0, 1.5]"],
        // position and torque bind
        &[
            "limits.q_max=[0.9, 1.6]",
            "limits.q_min=[0.2, 0.4]",
            "limits.torque_max=[25.0, 5.0]",
        ],
    ];
    for set in sets {
        let over: Vec<String> = set.iter().map(|s| (*s).to_owned()).collect();
        let s = Scenario::parse(SECTION4, &over).unwrap();
        let d = optimise(&s, &options(200, 3000)).unwrap();
        let r = d.apply(&s, "x", "y").unwrap().reference::<2>().unwrap();
        let worst = worst_excursion(&s, &r, 10.0, 100_000);
        assert!(worst <= 0.0, "{set:?}: {worst} beyond a limit");
        assert!(
            d.lambda_min > d.scenario_lambda_min,
            "{set:?}: {} vs {}",
            d.lambda_min,
            d.scenario_lambda_min
        );
        // it starts on its reference
        let p = r.evaluate(0.0);
        assert_eq!(
            d.apply(&s, "x", "y").unwrap().initial.q,
            tsmc_hil::scenario::Each::List(p.q.iter().copied().collect())
        );
    }
    let s = Scenario::section4();
    assert_eq!(
        optimise(&s, &options(200, 600)).unwrap(),
        optimise(&s, &options(200, 600)).unwrap()
    );
}

/// Limits no reference can keep (a torque limit of 10 N m at joint 1, whose gravity load
/// `(m1 lc1 + m2 l1) g cos θ1 + m2 lc2 g cos(θ1 + θ2)` is at least 21 N m with both
/// joints in [0, 0.3] rad, and a periodic reference's acceleration averages zero, so it
/// cannot cancel it), a scenario without limits, and bad options are each refused by
/// name.
#[test]
fn the_optimiser_refuses_what_it_cannot_do() {
    let s = Scenario::parse(
        SECTION4,
        &[
            "limits.q_min=[0.0, 0.0]".into(),
            "limits.q_max=[0.3, 0.3]".into(),
            "limits.torque_max=[10.0, 15.0]".into(),
        ],
    )
    .unwrap();
    let e = optimise(&s, &options(100, 500)).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("limits"), "{e}");
    assert!(e.to_string().contains("no reference"), "{e}");

    let mut bare = Scenario::section4();
    bare.limits = None;
    assert_eq!(
        optimise(&bare, &options(100, 500))
            .unwrap_err()
            .field
            .as_deref(),
        Some("limits")
    );

    let s = Scenario::section4();
    for (o, field) in [
        (
            DesignOptions {
                base_period: 0.0,
                ..options(100, 500)
            },
            "base_period",
        ),
        (
            DesignOptions {
                base_period: f64::NAN,
                ..options(100, 500)
            },
            "base_period",
        ),
        (options(3, 500), "samples"),
        (options(100, 5), "evaluations"),
        (
            DesignOptions {
                harmonics: vec![[1, 2]; 3],
                ..options(100, 500)
            },
            "harmonics",
        ),
        (
            DesignOptions {
                harmonics: vec![[0, 2]],
                ..options(100, 500)
            },
            "harmonics[0]",
        ),
    ] {
        let e = optimise(&s, &o).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(field), "{o:?}: {e}");
    }
}

/// The shipped optimised scenarios: within their limits on 200,000 points a period, the
/// same reference and start for the two models, and an information matrix that the
/// excitation analysis finds full rank with the optimised λ_min.
#[test]
fn the_shipped_optimised_scenarios_keep_their_limits() {
    let two = Scenario::parse(SECTION4_FOURIER, &[]).unwrap();
    let planar = Scenario::parse(SECTION4_PLANAR_FOURIER, &[]).unwrap();
    assert_eq!(two.reference, planar.reference);
    assert_eq!(two.initial, planar.initial);
    assert_eq!(two.limits, planar.limits);
    assert_eq!(two.limits, Scenario::section4().limits);
    let r = two.reference::<2>().unwrap();
    let worst = worst_excursion(&two, &r, 10.0, 200_000);
    assert!(worst <= 0.0, "{worst}");
    // its start is on the reference
    let p = r.evaluate(two.start_time);
    assert_eq!(
        two.initial.q,
        tsmc_hil::scenario::Each::List(p.q.iter().copied().collect())
    );
    assert_eq!(
        two.initial.qd,
        tsmc_hil::scenario::Each::List(p.qd.iter().copied().collect())
    );
    // λ_min of (1/T)∫YᵀY over a period: the speed limit bounds the friction
    // directions' excitation (column θ̇_i: M_ii = mean θ̇_i² ≤ qd_max² = 4, and 2 for a
    // sinusoidal speed of peak 2 rad/s), and the design reaches it
    let model = TwoLink { g: 9.81 };
    let mut m = nalgebra::SMatrix::<f64, 7, 7>::zeros();
    let n = 20_000;
    for k in 0..n {
        let p = r.evaluate(10.0 * k as f64 / n as f64);
        let y = model.torque_regressor(&p.q, &p.qd, &p.qd, &p.qdd);
        m += y.transpose() * y / n as f64;
    }
    let e = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_column_slice(7, 7, m.as_slice()));
    let lambda = e.eigenvalues.min();
    assert!(lambda > 1.9 && lambda <= 2.0 + 1e-9, "{lambda}");
}

/// The paper's claim under a stated change: with the optimised reference (and the
/// paper's law and gains) `‖Â − A‖` stays below 10 % of its initial value within 30 s
/// (three periods of the reference; measured 19.8 s for the model (28), 11.6 s for the
/// planar model, in f32 and f64 alike), while with Section 4's reference it is still
/// above 80 % at 30 s (measured 90–95 %). The bound is the issue's 10 %, the time three
/// periods: the first period is the transient, two more leave a margin of half the
/// measured time. f32 and f64 agree on the time to 0.5 s (the estimates differ by the
/// controller's rounding, far below the 10 % band's slope).
#[test]
fn the_estimates_converge_with_the_optimised_reference() {
    let over = vec!["duration=30".to_owned()];
    let mut inputs = Vec::new();
    for (name, text) in tsmc_hil::scenario::CONVERGENCE_SCENARIOS {
        for p in ["f32", "f64"] {
            let mut o = over.clone();
            o.push(format!("precision=\"{p}\""));
            inputs.push((name.to_owned(), Scenario::parse(text, &o).unwrap()));
        }
    }
    let runs: Vec<Convergence> = study(&inputs).unwrap();
    for pair in runs.chunks(2) {
        let (a, b) = (&pair[0], &pair[1]);
        assert_eq!(a.scenario, b.scenario);
        let fourier = a.scenario.ends_with("_fourier");
        for c in pair {
            assert_eq!(c.status, tsmc_hil::Status::Ok, "{}", c.scenario);
            if fourier {
                let t = c.time_to_10_percent.unwrap_or(f64::INFINITY);
                assert!(
                    t <= 30.0 && c.final_ratio < 0.1,
                    "{} {}: {t}",
                    c.scenario,
                    c.precision
                );
            } else {
                assert!(
                    c.final_ratio > 0.8 || !c.model.contains("two"),
                    "{}: {}",
                    c.scenario,
                    c.final_ratio
                );
                assert!(c.final_ratio > 0.35, "{}: {}", c.scenario, c.final_ratio);
                assert_eq!(c.time_to_10_percent, None);
            }
        }
        if fourier {
            let (ta, tb) = (a.time_to_10_percent.unwrap(), b.time_to_10_percent.unwrap());
            assert!((ta - tb).abs() <= 0.5, "{}: f32 {ta}, f64 {tb}", a.scenario);
        }
    }
}

/// The CLI: optimise-reference writes a scenario that parses, is a Fourier reference
/// within its limits and reproduces its design.json; bad harmonics are refused; the
/// convergence command writes its table and JSON for the files it is given.
#[test]
fn cli_optimise_and_convergence() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_tsmc-hil");
    let o = std::process::Command::new(bin)
        .args([
            "optimise-reference",
            "--quiet",
            "--samples",
            "200",
            "--evaluations",
            "1000",
        ])
        .args(["--harmonics", "1,4", "--harmonics", "2,3", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("optimised reference: λ_min(M)"), "{text}");
    let file = dir.path().join("scenario.toml");
    let s = Scenario::load(Some(&file), &[]).unwrap();
    assert_eq!(s.name, "section4_fourier");
    assert_eq!(s.reference.kind, tsmc_hil::scenario::ReferenceKind::Fourier);
    let r = s.reference::<2>().unwrap();
    assert!(worst_excursion(&s, &r, 10.0, 50_000) <= 0.0);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("design.json")).unwrap())
            .unwrap();
    assert!(json["lambda_min"].as_f64().unwrap() > json["scenario_lambda_min"].as_f64().unwrap());
    assert_eq!(json["peaks"]["qd"].as_array().unwrap().len(), 2);

    for bad in ["1", "0,2", "a,b", "1,2,3"] {
        let o = std::process::Command::new(bin)
            .args(["optimise-reference", "--quiet", "--harmonics", bad, "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert!(!o.status.success(), "{bad}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--harmonics"),
            "{bad}"
        );
    }

    let o = std::process::Command::new(bin)
        .args([
            "convergence",
            "--quiet",
            "--no-plots",
            "--duration",
            "5",
            "--out",
        ])
        .arg(dir.path())
        .arg(&file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("| section4_fourier | two-link |"));
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("convergence.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json.as_array().unwrap().len(), 1);
    assert_eq!(json[0]["duration"].as_f64(), Some(5.0));
}

/// The excitation report's limit check: Section 4's reference keeps its limits; with a
/// speed limit of 0.3 rad/s only joint 2 exceeds it (its two speeds, 0.5·0.9 and
/// 0.5·0.1 rad/s, peak together within the 60 s: 0.5 rad/s; joint 1's are bounded by
/// 0.3·0.7 + 0.3·0.1 = 0.24 but do not align in 60 s: 0.237); without limits, none.
#[test]
fn the_reference_is_checked_against_the_limits() {
    use tsmc_hil::scenario::exciting::check_limits;
    let c = check_limits(&Scenario::section4()).unwrap().unwrap();
    assert!(c.exceeded.is_empty(), "{c:?}");
    // the peaks, to the h²/8 bound at a tenth of a period (≤ 1e-9 rad/s here)
    assert!((c.peaks.qd[1] - 0.5).abs() < 1e-6, "{c:?}");
    assert!(
        c.peaks.qd[0] > 0.23 && c.peaks.qd[0] <= 0.24 + 1e-9,
        "{c:?}"
    );
    let s = Scenario::parse(SECTION4, &["limits.qd_max=0.3".into()]).unwrap();
    let c = check_limits(&s).unwrap().unwrap();
    assert_eq!(c.exceeded.len(), 1, "{c:?}");
    assert!(
        c.exceeded[0].starts_with("limits.qd_max[1]: 0.5000"),
        "{c:?}"
    );
    let mut bare = Scenario::section4();
    bare.limits = None;
    assert_eq!(check_limits(&bare).unwrap(), None);
}
