//! The controller's regressors against the plant's independent dynamics, for f32 and f64.
//!
//! The plant computes `M`, `C`, `G`, `F` and the energy from the physical parameters of
//! (27) (with correction 4's `g`), never from `Y`, `H` or `Φ`; these tests would fail if a
//! regressor entry, a sign, a factor of two (correction 2) or the friction regressor
//! (correction 3) were wrong.

use nalgebra::{Matrix2, SVector, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tsmc_core::{mass_matrix, ArmModel, Real, TwoLinkParams};
use tsmc_plant::{Dynamics, Plant, PlantConfig, TwoLinkArm};
use tsmc_tests::{to_f64, to_t};

fn random_state(rng: &mut ChaCha8Rng) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
    let mut v = || Vector2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
    (v(), v(), v())
}

/// `Y(Θ, Θ̇, Θ̇, Θ̈)·A = MΘ̈ + CΘ̇ + G + F`, and with `Θ̇r ≠ Θ̇`,
/// `Y(Θ, Θ̇, Θ̇r, Θ̈r)·A = MΘ̈r + CΘ̇r + G + F` (the Slotine–Li form).
fn regressor_identity<T: Real>() {
    let params = TwoLinkParams::<T>::section4();
    let model = params.model();
    let a = params.parameters();
    let arm = TwoLinkArm::section4();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..1000 {
        let (q, qd, qdd) = random_state(&mut rng);
        let (_, qd_r, qdd_r) = random_state(&mut rng);
        let expect = arm.mass_matrix(&q) * qdd
            + arm.coriolis(&q, &qd) * qd
            + arm.gravity(&q)
            + arm.friction(&qd);
        let got =
            to_f64(&(model.torque_regressor(&to_t(&q), &to_t(&qd), &to_t(&qd), &to_t(&qdd)) * a));
        let expect_r = arm.mass_matrix(&q) * qdd_r
            + arm.coriolis(&q, &qd) * qd_r
            + arm.gravity(&q)
            + arm.friction(&qd);
        let got_r = to_f64(
            &(model.torque_regressor(&to_t(&q), &to_t(&qd), &to_t(&qd_r), &to_t(&qdd_r)) * a),
        );
        // Tolerance: the inputs are rounded to T (relative eps), the sum has 7 products
        // of magnitude up to |a_i y_ij| ≤ ~30 N m, each carrying a few roundings; 256 eps
        // relative to (1 + the largest term) covers that with margin and is still 100×
        // below any wrong entry's effect (the smallest parameter, 0.1, times |θ̇| ~ 1).
        let tol = 256.0 * T::EPSILON.to_f64() * (1.0 + 30.0);
        assert!((got - expect).amax() < tol, "Y(Θ,Θ̇,Θ̇,Θ̈)A {got} vs {expect}");
        assert!(
            (got_r - expect_r).amax() < tol,
            "Y(Θ,Θ̇,Θ̇r,Θ̈r)A {got_r} vs {expect_r}"
        );
    }
}

#[test]
fn regressor_identity_f32() {
    regressor_identity::<f32>();
}

#[test]
fn regressor_identity_f64() {
    regressor_identity::<f64>();
}

/// The core's `C` (from its regressor: `C e_j = Y(Θ,Θ̇,e_j,0)A − Y(Θ,Θ̇,0,0)A`) equals the
/// plant's, and `Ṁ − 2C` is skew-symmetric (`Ṁ` by central differences along `Θ̇`).
fn skew_symmetry<T: Real>() {
    let params = TwoLinkParams::<T>::section4();
    let model = params.model();
    let a = params.parameters();
    let arm = TwoLinkArm::section4();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..500 {
        let (q, qd, _) = random_state(&mut rng);
        let (qt, qdt) = (to_t(&q), to_t(&qd));
        let z = SVector::<T, 2>::zeros();
        let base = model.torque_regressor(&qt, &qdt, &z, &z) * a;
        let mut c_core = Matrix2::zeros();
        for j in 0..2 {
            let mut e = SVector::<T, 2>::zeros();
            e[j] = T::one();
            let col = to_f64(&(model.torque_regressor(&qt, &qdt, &e, &z) * a - base));
            c_core.set_column(j, &col);
        }
        // Tolerance as in the identity test: a few roundings of terms of order 1.
        let tol = 256.0 * T::EPSILON.to_f64() * 10.0;
        assert!((c_core - arm.coriolis(&q, &qd)).amax() < tol);
        // Ṁ by central differences, truncation error O(h²|M'''|) ≈ 1e-10 at h = 1e-5,
        // rounding ≈ eps/h ≈ 1e-11: the tolerance 1e-8 is far below a wrong C's effect
        // (entries of order a3 |θ̇| ≈ 0.36).
        let h = 1e-5;
        let m_dot = (arm.mass_matrix(&(q + qd * h)) - arm.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let n = m_dot - 2.0 * arm.coriolis(&q, &qd);
        assert!((n + n.transpose()).amax() < 1e-8, "Ṁ − 2C not skew: {n}");
        let n_core = m_dot - 2.0 * c_core;
        assert!((n_core + n_core.transpose()).amax() < 1e-8 + 2.0 * tol);
    }
}

#[test]
fn skew_symmetry_f32() {
    skew_symmetry::<f32>();
}

#[test]
fn skew_symmetry_f64() {
    skew_symmetry::<f64>();
}

/// The mass matrix the core recovers from `Y` is the plant's.
#[test]
fn mass_matrix_from_regressor() {
    let params = TwoLinkParams::<f64>::section4();
    let arm = TwoLinkArm::section4();
    for q2 in [-2.0, 0.0, 0.7, 3.0] {
        let q = Vector2::new(0.3, q2);
        let m = mass_matrix(&params.model(), &q, &params.parameters());
        assert!((m - arm.mass_matrix(&q)).amax() < 1e-14);
    }
}

/// The energy identity (properties (iii), (iv)) along a driven trajectory:
/// `Hᵀ A (t) − Hᵀ A (0) = ∫ τᵀΘ̇ − ∫ FᵀΘ̇`, and `Φᵀ A = FᵀΘ̇`. The plant integrates the
/// two work terms with the state (RK4, substep 0.1 ms: error ~1e-12 J over 5 s), so the
/// check is to integration accuracy. With the printed `H` (twice the kinetic terms) the
/// left side would be off by the kinetic energy, about 1 J here.
fn energy_identity<T: Real>() {
    let params = TwoLinkParams::<T>::section4();
    let model = params.model();
    let a = params.parameters();
    let mut cfg = PlantConfig::section4();
    cfg.q0 = Vector2::new(0.5, -0.4);
    let mut plant = Plant::new(cfg);
    let energy = |p: &Plant<TwoLinkArm, 2>| {
        let s = p.state();
        model
            .energy_regressor(&to_t(&s.q), &to_t(&s.qd))
            .dot(&a)
            .to_f64()
    };
    let e0 = energy(&plant);
    let mut max_ke: f64 = 0.0;
    for k in 0..5000 {
        let t = k as f64 * 1e-3;
        // a torque rich enough to move both joints through large angles
        plant.set_torque(Vector2::new(
            20.0 * (1.3 * t).sin() + 15.0,
            8.0 * (2.1 * t).cos(),
        ));
        plant.advance_to(t + 1e-3);
        let s = plant.state();
        let w = plant.work();
        let lhs = energy(&plant) - e0;
        let rhs = w.motor - w.friction;
        max_ke = max_ke.max(plant.arm().kinetic(&s.q, &s.qd));
        // Tolerance: RK4 error (≤ 1e-9 J) plus T's rounding of an energy of ~30 J
        // (64 eps · 30 J).
        let tol = 1e-9 + 64.0 * T::EPSILON.to_f64() * 30.0;
        assert!((lhs - rhs).abs() < tol, "t = {t}: ΔE {lhs} vs work {rhs}");
        // the plant's own energy (from M and the potential, not from H) agrees too
        assert!((plant.energy() - (energy(&plant))).abs() < tol);
        // Φᵀ A is the friction power (correction 3)
        let phi = model
            .dissipation_regressor(&to_t(&s.q), &to_t(&s.qd))
            .dot(&a)
            .to_f64();
        let fp = plant.arm().friction(&s.qd).dot(&s.qd);
        assert!((phi - fp).abs() < 64.0 * T::EPSILON.to_f64() * (1.0 + fp));
    }
    assert!(
        max_ke > 1.0,
        "trajectory too gentle to test the kinetic terms: {max_ke} J"
    );
}

#[test]
fn energy_identity_f32() {
    energy_identity::<f32>();
}

#[test]
fn energy_identity_f64() {
    energy_identity::<f64>();
}

/// The fused `terms` of the two-link arm equal its parts.
#[test]
fn fused_dynamics_equal_parts() {
    let arm = TwoLinkArm::section4();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let (q, qd, _) = random_state(&mut rng);
        let t = arm.terms(&q, &qd);
        // the same arithmetic up to the angle-sum identity: a few ulps of values ≤ 30
        assert!((t.m - arm.mass_matrix(&q)).amax() < 1e-13);
        assert!((t.c - arm.coriolis(&q, &qd)).amax() < 1e-13);
        assert!((t.g - arm.gravity(&q)).amax() < 1e-12);
    }
}
