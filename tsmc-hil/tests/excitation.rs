//! The excitation report: a trajectory built to excite only some directions has exactly
//! the expected null space; a trajectory that moves both joints has none; the time
//! constants follow their formula; the CLI's `excitation` command.

use nalgebra::SVector;
use tsmc_core::{ArmModel, TwoLink};
use tsmc_hil::run::excitation::{Excitation, RANK_TOLERANCE};

/// `∫ Yᵀ Y dt` of the two-link model (28) along `q(t)` (on the reference: `Θ̇r = Θ̇`,
/// `Θ̈r = Θ̈`), sampled every `dt` over `t ∈ [0, 10)`, column-major.
fn information(q: impl Fn(f64) -> [f64; 6], dt: f64) -> Vec<f64> {
    let model = TwoLink { g: 9.81_f64 };
    let mut m = vec![0.0; 49];
    let mut t = 0.0;
    while t < 10.0 {
        let [q1, q2, qd1, qd2, qdd1, qdd2] = q(t);
        let (q, qd, qdd) = (
            SVector::from([q1, q2]),
            SVector::from([qd1, qd2]),
            SVector::from([qdd1, qdd2]),
        );
        let y = model.torque_regressor(&q, &qd, &qd, &qdd);
        let yty = y.transpose() * y * dt;
        for (a, b) in m.iter_mut().zip(yty.as_slice()) {
            *a += b;
        }
        t += dt;
    }
    m
}

/// How far `v` lies outside the span of the orthonormal `basis` (0: inside).
fn outside(v: &[f64], basis: &[Vec<f64>]) -> f64 {
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut r: Vec<f64> = v.iter().map(|x| x / norm).collect();
    for b in basis {
        let d: f64 = r.iter().zip(b).map(|(x, y)| x * y).sum();
        for (x, y) in r.iter_mut().zip(b) {
            *x -= d * y;
        }
    }
    r.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Joint 2 locked at `θ2 = 0`, joint 1 swinging: the arm is one rigid body about joint 1.
/// Then `Y` has rows `[θ̈1, 0, 2θ̈1, g c1, g c1, θ̇1, 0]` and `[0, θ̈1, θ̈1, 0, g c1, 0, 0]`,
/// and `Y v = 0` along the whole motion exactly for `v` in the span of `e7` (joint 2's
/// friction, never moved) and `(−2, −1, 1, 0, 0, 0, 0)` (the inertias `a1`, `a2`, `a3`
/// enter only as `a1 + 2a3` and `a2 + a3`): rank 5, that null space, nothing else.
#[test]
fn a_locked_joint_has_exactly_the_expected_null_space() {
    let swing = |t: f64| {
        let (a, w) = (0.8, 1.3);
        [
            a * (w * t).sin(),
            0.0,
            a * w * (w * t).cos(),
            0.0,
            -a * w * w * (w * t).sin(),
            0.0,
        ]
    };
    let yy = information(swing, 1e-3);
    let x = Excitation::analyse(&yy, &yy, 10.0, &[1.0; 7], 0.1);
    assert_eq!(x.yy_rank, Some(5));
    assert_eq!(
        x.yy_condition, None,
        "rank deficient: no finite condition number"
    );
    assert_eq!(x.unidentifiable.len(), 2);
    let basis: Vec<Vec<f64>> = x.unidentifiable.iter().map(|d| d.vector.clone()).collect();
    // each expected direction lies in the reported null space, to rounding (the
    // eigenvectors of a 7 × 7 matrix with a clear gap: 1e-9 is far above their error,
    // far below any real component)
    let e7 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let inertia = [-2.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    assert!(outside(&e7, &basis) < 1e-9, "{basis:?}");
    assert!(outside(&inertia, &basis) < 1e-9, "{basis:?}");
    // and the reported null directions are really null: Yv = 0 means vᵀ(∫YᵀY)v = 0
    let max = *x.yy_eigenvalues.last().unwrap();
    for d in &x.unidentifiable {
        assert!(d.eigenvalue.abs() <= RANK_TOLERANCE * max, "{d:?}");
        let quad: f64 = (0..7)
            .flat_map(|i| (0..7).map(move |j| (i, j)))
            .map(|(i, j)| d.vector[i] * yy[i + 7 * j] * d.vector[j])
            .sum();
        assert!(quad.abs() <= 1e-12 * max, "{quad}");
    }
    // the five others are excited well above the tolerance
    assert!(x.yy_eigenvalues[2] > 1e-6 * max, "{:?}", x.yy_eigenvalues);
    assert!(
        x.unidentifiable
            .iter()
            .any(|d| d.combination.contains("a7") || d.combination.contains("a3")),
        "{:?}",
        x.unidentifiable
    );
}

/// Both joints moving with incommensurate frequencies: every parameter combination
/// changes the torque somewhere, rank 7, a finite condition number, no null space.
#[test]
fn both_joints_moving_identify_everything() {
    let moving = |t: f64| {
        let (a1, w1, a2, w2) = (0.8, 1.3, 0.6, 2.9);
        [
            a1 * (w1 * t).sin(),
            a2 * (w2 * t).sin(),
            a1 * w1 * (w1 * t).cos(),
            a2 * w2 * (w2 * t).cos(),
            -a1 * w1 * w1 * (w1 * t).sin(),
            -a2 * w2 * w2 * (w2 * t).sin(),
        ]
    };
    let yy = information(moving, 1e-3);
    let x = Excitation::analyse(&yy, &yy, 10.0, &[1.0; 7], 0.1);
    assert_eq!(x.yy_rank, Some(7));
    assert!(x.unidentifiable.is_empty());
    let c = x.yy_condition.unwrap();
    assert!(c.is_finite() && c >= 1.0);
}

/// The time constants of the linearised prediction-error term: for a diagonal
/// `∫ W Wᵀ dt` they are `T/(γ Γᵢ wᵢ)` exactly and the slowest is their maximum; a
/// parameter with `Γᵢ = 0` or unexcited is never adapted, and then no direction has a
/// finite slowest time constant.
#[test]
fn time_constants_follow_their_formula() {
    let w = [4.0, 2.0, 1.0];
    let mut ww = vec![0.0; 9];
    for i in 0..3 {
        ww[i + 3 * i] = w[i];
    }
    let (time, gamma, adaptation) = (8.0, 0.5, [1.0, 3.0, 2.0]);
    let x = Excitation::analyse(&ww, &ww, time, &adaptation, gamma);
    let want: Vec<f64> = (0..3)
        .map(|i| time / (gamma * adaptation[i] * w[i]))
        .collect();
    for (got, want) in x.composite_time_constants_s.iter().zip(&want) {
        // one division each way: within a few ulps
        assert!(
            (got.unwrap() - want).abs() <= 4.0 * f64::EPSILON * want,
            "{got:?} {want}"
        );
    }
    let slowest = want.iter().copied().fold(0.0, f64::max);
    assert!((x.slowest_composite_time_constant_s.unwrap() - slowest).abs() <= 1e-12 * slowest);
    // the weakest direction of a diagonal matrix is its smallest axis: a3
    assert_eq!(x.ww_weakest.as_ref().unwrap().combination, "1.000 a3");
    // Γ₂ = 0: a2 is never adapted by the term, and neither is the slowest direction
    let x = Excitation::analyse(&ww, &ww, time, &[1.0, 0.0, 2.0], gamma);
    assert_eq!(x.composite_time_constants_s[1], None);
    assert_eq!(x.slowest_composite_time_constant_s, None);
    // no regressors carried (all zero): the empty report, not a rank of 0
    let x = Excitation::analyse(&[0.0; 9], &[0.0; 9], time, &adaptation, gamma);
    assert_eq!(x, Excitation::default());
}

/// `tsmc-hil excitation` on Section 4: full rank, the weakest directions named, the
/// slowest time constant far beyond the run (the reason the estimates do not converge
/// in 60 s, README), excitation.json written with the same figures.
#[test]
fn cli_excitation_report() {
    let dir = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args(["excitation", "--quiet", "--duration", "20", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("rank ∫YᵀY 7/7"), "{text}");
    assert!(text.contains("weakest of ∫WWᵀ"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("excitation.json")).unwrap())
            .unwrap();
    assert_eq!(json["yy_rank"], 7);
    let slowest = json["slowest_composite_time_constant_s"].as_f64().unwrap();
    assert!(slowest > 20.0 * 100.0, "{slowest}");
    assert_eq!(
        json["composite_time_constants_s"].as_array().unwrap().len(),
        7
    );
    // the growth: 100 spectra in time order, the last one the run's own; an
    // information matrix only grows (each eigenvalue of a sum of positive semidefinite
    // terms is non-decreasing: Weyl), to the rounding of a 7 × 7 eigen-decomposition
    // (1e-12 of the largest eigenvalue)
    let growth = json["growth"].as_array().unwrap();
    assert_eq!(growth.len(), 100);
    let last = growth.last().unwrap();
    assert_eq!(last["t"].as_f64().unwrap(), 20.0);
    assert_eq!(last["yy_eigenvalues"], json["yy_eigenvalues"]);
    for pair in growth.windows(2) {
        for key in ["yy_eigenvalues", "ww_eigenvalues"] {
            let (a, b) = (
                pair[0][key].as_array().unwrap(),
                pair[1][key].as_array().unwrap(),
            );
            let scale = b.last().unwrap().as_f64().unwrap();
            for (x, y) in a.iter().zip(b) {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!(y >= x - 1e-12 * scale, "{key}: {x} then {y}");
            }
        }
    }
    assert!(dir.path().join("excitation.png").exists());
    // a link or controller choice it does not use is warned about, never silent
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tsmc-hil"))
        .args(["excitation", "--quiet", "--no-plots", "--duration", "0.1"])
        .args(["--link", "serial", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("no effect with excitation"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
