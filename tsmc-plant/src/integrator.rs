//! The fixed-step integrator: classical fourth-order Runge–Kutta.

use nalgebra::SVector;

/// A state an ODE integrator can combine: `x + a·d`.
pub trait Axpy: Copy {
    /// `self + a·d`.
    fn axpy(&self, a: f64, d: &Self) -> Self;
}

impl<const D: usize> Axpy for SVector<f64, D> {
    fn axpy(&self, a: f64, d: &Self) -> Self {
        self + d * a
    }
}

/// One RK4 step of `ẋ = f(t, x)` (local error `O(h⁵)`, global `O(h⁴)`).
///
/// ```
/// use nalgebra::SVector;
/// use tsmc_plant::rk4_step;
/// // ẋ = −x from x = 1: one step of 0.1 against e^(−0.1)
/// let x = rk4_step(0.0, &SVector::<f64, 1>::new(1.0), 0.1, |_, x| -x);
/// assert!((x[0] - (-0.1f64).exp()).abs() < 1e-7);
/// ```
pub fn rk4_step<S: Axpy>(t: f64, x: &S, h: f64, f: impl Fn(f64, &S) -> S) -> S {
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &x.axpy(0.5 * h, &k1));
    let k3 = f(t + 0.5 * h, &x.axpy(0.5 * h, &k2));
    let k4 = f(t + h, &x.axpy(h, &k3));
    x.axpy(h / 6.0, &k1)
        .axpy(h / 3.0, &k2)
        .axpy(h / 3.0, &k3)
        .axpy(h / 6.0, &k4)
}

#[cfg(test)]
mod tests {
    use crate::{Plant, PlantConfig};
    use nalgebra::Vector2;

    /// Global error of the arm's motion under a held torque after 1 s, against a run at
    /// a 100× finer step.
    fn error_at(step: f64) -> f64 {
        let run = |h: f64| {
            let mut c = PlantConfig::section4();
            c.max_substep = h;
            c.q0 = Vector2::new(0.3, 0.5);
            let mut p = Plant::new(c);
            p.set_torque(Vector2::new(25.0, 4.0));
            p.advance_to(1.0);
            p.state()
        };
        let (a, b) = (run(step), run(step / 100.0));
        (a.q - b.q).amax().max((a.qd - b.qd).amax())
    }

    /// RK4 is fourth order: halving the step divides the error by 2⁴ = 16. The band
    /// 12–20 allows for the higher-order terms at these steps.
    #[test]
    fn rk4_is_fourth_order() {
        let (e1, e2, e3) = (error_at(0.04), error_at(0.02), error_at(0.01));
        for ratio in [e1 / e2, e2 / e3] {
            assert!(
                (12.0..20.0).contains(&ratio),
                "error ratio {ratio} ({e1:e}, {e2:e}, {e3:e})"
            );
        }
    }

    /// A torque change inside a period is integrated at the instant it arrives: two
    /// `advance_to` calls around a `set_torque` equal one run whose substeps fall on that
    /// instant, and differ from applying the torque at the period's start.
    #[test]
    fn torque_change_at_its_instant() {
        let mk = || Plant::new(PlantConfig::section4());
        let mut a = mk();
        a.advance_to(3.7e-4);
        a.set_torque(Vector2::new(30.0, 5.0));
        a.advance_to(1e-3);
        let mut b = mk();
        b.set_torque(Vector2::new(30.0, 5.0));
        b.advance_to(1e-3);
        let (sa, sb) = (a.state(), b.state());
        // the early torque acts 0.37 ms longer: Δθ̇ ≈ M⁻¹ Δτ Δt ≈ 1e-3 rad/s
        assert!((sa.qd - sb.qd).amax() > 1e-4);
        // integrated at the instant: the same split run at a 100× finer step agrees to
        // RK4 accuracy (1e-12), which a change applied at the nearest substep would not
        let mut c = Plant::new(PlantConfig {
            max_substep: 1e-6,
            ..PlantConfig::section4()
        });
        c.advance_to(3.7e-4);
        c.set_torque(Vector2::new(30.0, 5.0));
        c.advance_to(1e-3);
        assert!((c.state().qd - sa.qd).amax() < 1e-12);
    }
}
