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
