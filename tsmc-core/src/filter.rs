//! The first-order low-pass filter `1/(s + λ)`, discretised exactly.

use crate::Real;

/// Coefficients of `1/(s + λ)` over one step of length `dt`, exact for an input held
/// constant over the step (zero-order hold):
///
/// `x(t + dt) = a·x(t) + b·u`, with `a = e^(−λ dt)` and `b = (1 − a)/λ`.
///
/// `b` is computed as `−expm1(−λ dt)/λ`, which keeps its relative accuracy when
/// `λ dt` is small (at `λ dt = 0.01`, `1 − a` in f32 would lose five digits).
///
/// ```
/// use tsmc_core::LowPass;
/// let f = LowPass::new(10.0_f64, 1e-3);
/// // a constant input u settles at u/λ
/// let mut x = 0.0;
/// for _ in 0..10_000 { x = f.step(x, 2.0); }
/// assert!((x - 0.2).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass<T> {
    /// Cut-off `λ` (rad/s).
    pub lambda: T,
    /// The step the coefficients are for.
    pub dt: T,
    /// `e^(−λ dt)`.
    pub a: T,
    /// `(1 − e^(−λ dt))/λ`.
    pub b: T,
}

impl<T: Real> LowPass<T> {
    /// Coefficients for cut-off `lambda > 0` and step `dt > 0` (one `expm1` call).
    pub fn new(lambda: T, dt: T) -> Self {
        let m = T::m_expm1(-lambda * dt);
        LowPass {
            lambda,
            dt,
            a: T::one() + m,
            b: -m / lambda,
        }
    }

    /// The coefficients for step `dt`: `self` when `dt` is the step they were made for
    /// (no transcendental call at a fixed period), new ones otherwise.
    #[inline]
    pub fn for_step(&self, dt: T) -> Self {
        if dt == self.dt {
            *self
        } else {
            Self::new(self.lambda, dt)
        }
    }

    /// One step of a scalar state.
    #[inline]
    pub fn step(&self, x: T, u: T) -> T {
        self.a * x + self.b * u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact for a held input: stepping `n` times by `dt` equals the closed-form
    /// response `x(t) = e^(−λt) x0 + (1 − e^(−λt)) u/λ`.
    fn exact<T: Real>() {
        let f = LowPass::new(T::of(10.0), T::of(1e-3));
        let (mut x, u) = (T::of(0.7), T::of(-2.0));
        for _ in 0..500 {
            x = f.step(x, u);
        }
        let t = 0.5_f64;
        let want = (-10.0 * t).exp() * 0.7 + (1.0 - (-10.0 * t).exp()) * -2.0 / 10.0;
        // 500 steps, each a couple of roundings of values below 1
        assert!((x.to_f64() - want).abs() < 2000.0 * T::EPSILON.to_f64());
        // b keeps its relative accuracy at small λdt (expm1)
        let tiny = LowPass::new(T::of(10.0), T::of(1e-6));
        let b_want = -(-1e-5_f64).exp_m1() / 10.0;
        assert!((tiny.b.to_f64() - b_want).abs() < 4.0 * T::EPSILON.to_f64() * b_want);
        // same dt: the same coefficients, no recomputation
        assert_eq!(f.for_step(T::of(1e-3)), f);
        assert_ne!(f.for_step(T::of(2e-3)).a, f.a);
    }

    #[test]
    fn exact_f32() {
        exact::<f32>();
    }

    #[test]
    fn exact_f64() {
        exact::<f64>();
    }
}
