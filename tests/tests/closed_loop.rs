//! Theorem checks in closed loop: the controller around the independent plant.

use nalgebra::{SVector, Vector2};
use tsmc_core::{Config, Real, SumOfSines, TwoLinkParams};
use tsmc_plant::PlantConfig;
use tsmc_tests::{run, to_f64};

fn reference() -> SumOfSines<f64, 2, 2> {
    SumOfSines::section4()
}

/// With `Â = A` (and `Γ = 0`, so it stays there) the filtered prediction error
/// `e_f = WᵀÂ − y` is zero up to the filters' discretisation, from the first sample.
///
/// The arm starts away from `Θ = 0` so that its initial energy (`HᵀA ≈ 10 J`) is large:
/// with the `W` filter started at zero instead of `−H(0)` (correction 7), `e_f` would
/// start at that energy and decay as `e^(−λf t)`.
fn prediction_error_vanishes<T: Real>(dt: f64) -> f64 {
    let a = TwoLinkParams::<T>::section4().parameters();
    let mut cfg = Config::<T, 2, 7>::paper();
    cfg.a_hat0 = a;
    cfg.gains.adaptation = SVector::zeros();
    let mut pc = PlantConfig::section4();
    pc.q0 = Vector2::new(0.5, 0.3);
    let e0 = TwoLinkParams::<f64>::section4()
        .model()
        .energy_regressor_at(&pc.q0);
    assert!(
        e0 > 5.0,
        "initial energy {e0} J too small to test the filter start"
    );
    let mut worst: f64 = 0.0;
    let mut first = None;
    run(cfg, pc, &reference(), dt, (5.0 / dt) as usize, |s| {
        first.get_or_insert(s.out.e_f.to_f64());
        worst = worst.max(s.out.e_f.to_f64().abs());
    });
    assert_eq!(
        first,
        Some(0.0),
        "W(0)ᵀA = y(0) = 0 exactly at the first sample"
    );
    worst
}

/// Helper: the energy `HᵀA` at rest.
trait EnergyAt {
    fn energy_regressor_at(&self, q: &Vector2<f64>) -> f64;
}

impl EnergyAt for tsmc_core::TwoLink<f64> {
    fn energy_regressor_at(&self, q: &Vector2<f64>) -> f64 {
        use tsmc_core::ArmModel;
        let a = TwoLinkParams::<f64>::section4().parameters();
        self.energy_regressor(q, &Vector2::zeros()).dot(&a)
    }
}

#[test]
fn prediction_error_is_numerical_zero_f64() {
    let coarse = prediction_error_vanishes::<f64>(1e-3);
    let fine = prediction_error_vanishes::<f64>(5e-4);
    // The trapezoidal input of both filters makes the mismatch O(dt²): measured 2.1e-6
    // at dt = 1 ms against a filtered power of up to 0.25 W. Halving dt must divide it
    // by about four (3 allows for the higher-order terms); a zero-started filter or a
    // wrong H would leave an O(1) error that does not scale at all.
    assert!(coarse < 1e-5, "max |e_f| = {coarse}");
    assert!(
        coarse / fine > 3.0,
        "e_f does not scale as dt²: {coarse} → {fine}"
    );
}

#[test]
fn prediction_error_is_numerical_zero_f32() {
    // f32 adds the rounding of y and WᵀÂ (values up to ~10 with ulp 1e-6, accumulated
    // through the filter's ~λf·5 s = 50 time constants): measured 1.6e-5; 1e-4 is a
    // hundredth of the smallest e_f a 1 % parameter error gives here.
    let worst = prediction_error_vanishes::<f32>(1e-3);
    assert!(worst < 1e-4, "max |e_f| = {worst}");
}

/// `V = ½SᵀMS + ½ÃᵀΓ⁻¹Ã` along the closed loop with the paper's gains and no
/// disturbance does not increase, to the resolution of a sampled controller.
///
/// In continuous time `V̇ ≤ −SᵀKS^r − ρᵀ|S| − γ e_f e_f^r ≤ 0` (16). Sampled, `V` can rise
/// where the held torque misses a fast change of the law: at a zero crossing of `e_i`
/// with `ė_i ≠ 0`, where `d/dt |e|^(p−1)` is unbounded. Measured maximum rises per step:
/// 4.3e-5 at dt = 1 ms, 1.6e-5 at 0.1 ms, 2.3e-6 at 0.01 ms, all at such crossings; the
/// sum of all rises is below 2e-5 at 0.1 ms while V falls by 0.5. A wrong sign in either
/// term of (8) makes `V2` grow at `2|ÃᵀYᵀS|` or `2γ|e_f|^(r+1)`, i.e. by 1e-2 to 1e-1
/// over these 3 s, which both bounds below reject.
fn lyapunov<T: Real>() {
    let dt = 1e-4;
    let a = TwoLinkParams::<f64>::section4().parameters();
    let cfg = Config::<T, 2, 7>::paper();
    let gamma_inv = to_f64(&cfg.gains.adaptation).map(|g| 1.0 / g);
    let mut prev: Option<f64> = None;
    let mut v0 = None;
    let mut rises = 0.0;
    let mut max_rise: f64 = 0.0;
    let mut last = 0.0;
    run(
        cfg,
        PlantConfig::section4(),
        &reference(),
        dt,
        (3.0 / dt) as usize,
        |s| {
            let at = s.a_hat - a;
            let ss = to_f64(&s.out.s);
            let v = 0.5 * ss.dot(&(s.m * ss)) + 0.5 * at.dot(&at.component_mul(&gamma_inv));
            v0.get_or_insert(v);
            if let Some(p) = prev {
                if v > p {
                    rises += v - p;
                    max_rise = max_rise.max(v - p);
                }
            }
            prev = Some(v);
            last = v;
        },
    );
    let v0 = v0.unwrap_or(0.0);
    assert!(last < 0.6 * v0, "V did not decrease: {v0} → {last}");
    // f32 adds its rounding of S (1e-7) and Â (1e-7 relative) to each sample of V.
    let slack = 4.0 * T::EPSILON.to_f64() * 10.0;
    assert!(max_rise < 3e-5 + slack, "V rose by {max_rise} in one step");
    assert!(rises < 1e-4 + 100.0 * slack, "V rose by {rises} in total");
}

#[test]
fn lyapunov_function_decreases_f64() {
    lyapunov::<f64>();
}

#[test]
fn lyapunov_function_decreases_f32() {
    lyapunov::<f32>();
}

/// Started on the surface (`ė = −λ e^p`) with exact parameters (`Γ = 0`), each joint
/// follows `ė = −λ e^p` and reaches zero at `|e(0)|^(1−p)/(λ(1−p))` (correction 10).
///
/// Tolerance from `dt`: the switching term held over a sample moves `S` by up to
/// `ρ dt / m_min` (m_min = λmin(M) ≥ 0.24 for this arm), and on `ė = −λe^p + S`
/// an `|S| ≤ δ` leaves `|e| ≤ (δ/λ)^(1/p)`: 8.5e-6 rad at dt = 1 ms, 5.8e-7 at 0.1 ms.
/// Two-sided: the error must not reach that band before the surface dynamics do
/// (which a wrong `λ` or `p` would change), and must stay in it after the bound.
fn finite_time<T: Real>(dt: f64) {
    let mut cfg = Config::<T, 2, 7>::paper();
    cfg.a_hat0 = TwoLinkParams::<T>::section4().parameters();
    cfg.gains.adaptation = SVector::zeros();
    let p = 13.0 / 15.0;
    let lambda = 10.0;
    let rho = 0.1;
    let m_min = 0.24;
    let tol = (rho * dt / m_min / lambda).powf(1.0 / p);
    let r0 = reference().evaluate(0.0);
    let e0 = Vector2::new(0.1, -0.05);
    let mut pc = PlantConfig::section4();
    pc.q0 = r0.q + e0;
    pc.qd0 = r0.qd - e0.map(|e: f64| lambda * e.signum() * e.abs().powf(p));
    let mut trace = Vec::new();
    run(cfg, pc, &reference(), dt, (1.0 / dt) as usize, |s| {
        trace.push((s.t, to_f64(&s.out.error)))
    });
    for j in 0..2 {
        let bound = e0[j].abs().powf(1.0 - p) / (lambda * (1.0 - p));
        let reach_tol = (e0[j].abs().powf(1.0 - p) - tol.powf(1.0 - p)) / (lambda * (1.0 - p));
        let first = trace
            .iter()
            .find(|(_, e)| e[j].abs() <= tol)
            .map(|(t, _)| *t);
        let first = first.unwrap_or(f64::INFINITY);
        // The residual |S| ≤ δ speeds up the last stretch, where λ|e|^p is comparable
        // with δ (measured: 4 % early); a wrong λ or p moves the time by 30 % or more.
        assert!(
            first >= 0.9 * reach_tol,
            "joint {j} in the band at {first}, surface says {reach_tol}"
        );
        assert!(
            first <= bound + dt,
            "joint {j} reached |e| ≤ {tol:e} at {first}, bound {bound}"
        );
        let after = trace
            .iter()
            .filter(|(t, _)| *t >= bound + dt)
            .map(|(_, e)| e[j].abs());
        let worst = after.fold(0.0, f64::max);
        // f32 cannot resolve e below the ulp of Θ (~2.4e-7 near 2 rad)
        let floor = 2.0 * T::EPSILON.to_f64() * 2.0;
        assert!(
            worst <= tol.max(floor),
            "joint {j} left the band: {worst:e} > {tol:e}"
        );
    }
}

#[test]
fn finite_time_convergence_f64() {
    finite_time::<f64>(1e-3);
    finite_time::<f64>(1e-4);
}

#[test]
fn finite_time_convergence_f32() {
    finite_time::<f32>(1e-3);
}

/// f32 and f64 controllers on the same plant and reference for 20 s of the paper's run.
///
/// The states agree to 8e-6 rad and the estimates to 1e-4 (measured); the bounds are
/// ten times those. The torques differ by up to `2ρ` on the samples where `sgn(S)`
/// differs because `S` is within f32 rounding of zero (the switching term is
/// discontinuous there), so they are compared through their median difference, which
/// the estimates' difference bounds: `|ΔÂ| · |Y| ≤ 1e-3 · 20 N m = 0.02 N m`
/// (measured median: 6e-3).
#[test]
fn f32_and_f64_agree() {
    let steps = 20_000;
    let mut a = Vec::with_capacity(steps);
    let mut b = Vec::with_capacity(steps);
    run(
        Config::<f64, 2, 7>::paper(),
        PlantConfig::section4(),
        &reference(),
        1e-3,
        steps,
        |s| a.push((s.q, s.a_hat, to_f64(&s.out.torque))),
    );
    run(
        Config::<f32, 2, 7>::paper(),
        PlantConfig::section4(),
        &reference(),
        1e-3,
        steps,
        |s| b.push((s.q, s.a_hat, to_f64(&s.out.torque))),
    );
    let mut dtau: Vec<f64> = Vec::with_capacity(steps);
    for (x, y) in a.iter().zip(&b) {
        assert!((x.0 - y.0).amax() < 1e-4, "positions diverged");
        assert!((x.1 - y.1).amax() < 1e-3, "estimates diverged");
        let d = (x.2 - y.2).amax();
        assert!(d < 2.0 * 0.1 + 0.1, "torques differ by {d}");
        dtau.push(d);
    }
    dtau.sort_by(f64::total_cmp);
    let median = dtau[steps / 2];
    assert!(median < 0.02, "median torque difference {median}");
}

/// The reaching-time bound (21) in the case it can be evaluated (correction 10): exact
/// parameters, `V = ½SᵀMS`, `α_m = k_min (2/m̄)^η`. The surface is "reached" when `|S|`
/// enters the band the sampled switching term leaves it in, `ρ dt / m_min` per
/// component (see `finite_time`).
#[test]
fn reaching_time_within_bound() {
    use tsmc_core::{mass_matrix, reaching_time_bound, OddRatio};
    let params = TwoLinkParams::<f64>::section4();
    let a = params.parameters();
    // m̄ = max over θ2 of λmax(M) (M does not depend on θ1)
    let m_bar = (0..=3600)
        .map(|k| {
            let m = mass_matrix(
                &params.model(),
                &Vector2::new(0.0, f64::from(k) * 1e-3 * std::f64::consts::PI),
                &a,
            );
            let (tr, det) = (m.trace(), m.determinant());
            0.5 * (tr + (tr * tr - 4.0 * det).sqrt())
        })
        .fold(0.0, f64::max);
    assert!((m_bar - 2.893).abs() < 1e-3, "m̄ = {m_bar}");
    let mut cfg = Config::<f64, 2, 7>::paper();
    cfg.a_hat0 = a;
    cfg.gains.adaptation = SVector::zeros();
    let dt = 1e-3;
    let band = 0.1 * dt / 0.24;
    let mut v0 = None;
    let mut reached = None;
    let mut pc = PlantConfig::section4();
    pc.q0 = Vector2::new(0.1, 0.0); // e(0) ≈ [0.09, −0.1], S(0) = λ E^p ≈ [1.2, −1.3] rad/s
    run(cfg, pc, &reference(), dt, (20.0 / dt) as usize, |s| {
        let ss = s.out.s;
        v0.get_or_insert(0.5 * ss.dot(&(s.m * ss)));
        if reached.is_none() && ss.amax() <= band {
            reached = Some(s.t);
        }
    });
    let r = OddRatio::new(9, 11).unwrap();
    let bound = reaching_time_bound(v0.unwrap(), 1.5, m_bar, r).unwrap();
    let reached = reached.expect("never reached the surface");
    eprintln!("reached the surface at {reached} s, bound (21) {bound} s");
    assert!(reached <= bound, "reached at {reached}, bound {bound}");
    // and the bound is not vacuous here: the same order as the time taken
    assert!(bound < 20.0 * reached, "bound {bound} vs {reached}");
}
