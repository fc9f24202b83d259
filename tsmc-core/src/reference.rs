//! The desired trajectory: sums of sines with analytic derivatives.

use nalgebra::{SMatrix, SVector};

use crate::Real;

/// The desired joint position, velocity and acceleration at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferencePoint<T: Real, const N: usize> {
    /// `Θd` (rad).
    pub q: SVector<T, N>,
    /// `Θ̇d` (rad/s).
    pub qd: SVector<T, N>,
    /// `Θ̈d` (rad/s²).
    pub qdd: SVector<T, N>,
}

/// `θd_i(t) = c_i + Σ_j A_ij sin(ω_ij t + φ_ij)` for each joint `i`, with `K` terms a
/// joint; first and second derivatives exact.
///
/// ```
/// use tsmc_core::SumOfSines;
/// let r = SumOfSines::<f64, 2, 2>::section4();
/// let p = r.evaluate(0.0);
/// // θd(0) = 0.3 sin(−π/2) + 0.3 sin(−π/2) + 0.61 = 0.01, and 0.1 for joint 2
/// assert!((p.q[0] - 0.01).abs() < 1e-12 && (p.q[1] - 0.1).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SumOfSines<T: Real, const N: usize, const K: usize> {
    /// Constant offsets `c_i`.
    pub offset: SVector<T, N>,
    /// Amplitudes `A_ij` (row: joint, column: term).
    pub amplitude: SMatrix<T, N, K>,
    /// Angular frequencies `ω_ij` (rad/s).
    pub omega: SMatrix<T, N, K>,
    /// Phases `φ_ij` (rad).
    pub phase: SMatrix<T, N, K>,
}

impl<T: Real> SumOfSines<T, 2, 2> {
    /// The trajectory of Section 4:
    /// `θd1 = 0.3 sin(0.7t − π/2) + 0.3 sin(0.1t − π/2) + 0.61`,
    /// `θd2 = 0.5 sin(0.9t − π/2) + 0.5 sin(0.1t − π/2) + 1.1`.
    pub fn section4() -> Self {
        let h = T::of(-core::f64::consts::FRAC_PI_2);
        SumOfSines {
            offset: SVector::<T, 2>::new(T::of(0.61), T::of(1.1)),
            amplitude: SMatrix::<T, 2, 2>::new(T::of(0.3), T::of(0.3), T::of(0.5), T::of(0.5)),
            omega: SMatrix::<T, 2, 2>::new(T::of(0.7), T::of(0.1), T::of(0.9), T::of(0.1)),
            phase: SMatrix::<T, 2, 2>::new(h, h, h, h),
        }
    }
}

impl<T: Real, const N: usize, const K: usize> SumOfSines<T, N, K> {
    /// `true` when every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        crate::scalar::all_finite(&self.offset)
            && crate::scalar::all_finite(&self.amplitude)
            && crate::scalar::all_finite(&self.omega)
            && crate::scalar::all_finite(&self.phase)
    }

    /// Position, velocity and acceleration at time `t` (`N·K` `sincos` calls).
    pub fn evaluate(&self, t: T) -> ReferencePoint<T, N> {
        self.sum(|w, ph| T::m_sincos(w * t + ph))
    }

    /// The sums in scalar `U`, with `sincos(ω, φ)` giving each term's sine and cosine;
    /// coefficients are converted to `U` (exactly, when `U` is `T`).
    fn sum<U: Real>(&self, mut sincos: impl FnMut(T, T) -> (U, U)) -> ReferencePoint<U, N> {
        let to_u = |x: T| U::of(x.to_f64());
        let mut q = self.offset.map(to_u);
        let mut qd = SVector::<U, N>::zeros();
        let mut qdd = SVector::<U, N>::zeros();
        let rows = self
            .amplitude
            .row_iter()
            .zip(self.omega.row_iter())
            .zip(self.phase.row_iter());
        let outs = q.iter_mut().zip(qd.iter_mut()).zip(qdd.iter_mut());
        for (((q_i, qd_i), qdd_i), ((a_row, w_row), ph_row)) in outs.zip(rows) {
            for ((&a, &w), &ph) in a_row.iter().zip(w_row.iter()).zip(ph_row.iter()) {
                let (s, c) = sincos(w, ph);
                let (a, w) = (to_u(a), to_u(w));
                *q_i += a * s;
                *qd_i += a * w * c;
                *qdd_i -= a * w * w * s;
            }
        }
        ReferencePoint { q, qd, qdd }
    }
}

impl<const N: usize, const K: usize> SumOfSines<f64, N, K> {
    /// The reference in scalar `U` at time `t`: each argument `ω t + φ` is formed and
    /// reduced to `[0, 2π)` in `f64` (a multiply, a `floor` and a subtract, cheap even in
    /// software), and its sine and cosine taken in `U` — on an M4F with the FPU-only
    /// [`crate::f32math`]. For `f32` the values are within about 2e-7 (relative to
    /// each term's amplitude) of [`SumOfSines::evaluate`]'s.
    ///
    /// ```
    /// use tsmc_core::SumOfSines;
    /// let r = SumOfSines::<f64, 2, 2>::section4();
    /// let (a, b) = (r.evaluate(40.0), r.evaluate_reduced::<f32>(40.0));
    /// assert!((a.q[1] - f64::from(b.q[1])).abs() < 1e-6);
    /// ```
    pub fn evaluate_reduced<U: Real>(&self, t: f64) -> ReferencePoint<U, N> {
        let tau = core::f64::consts::TAU;
        self.sum(|w, ph| {
            let arg = w * t + ph;
            U::m_sincos(U::of(arg - tau * libm::floor(arg / tau)))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic derivatives against central differences of the position.
    #[test]
    fn derivatives_match_differences() {
        let r = SumOfSines::<f64, 2, 2>::section4();
        let h = 1e-4;
        for k in 0..50 {
            let t = 0.37 * f64::from(k);
            let (m, p, c) = (r.evaluate(t - h), r.evaluate(t + h), r.evaluate(t));
            // central differences: truncation h²|θ'''|/6 ≈ 1e-9, rounding eps/h ≈ 1e-12
            assert!(((p.q - m.q) / (2.0 * h) - c.qd).amax() < 1e-8);
            assert!(((p.qd - m.qd) / (2.0 * h) - c.qdd).amax() < 1e-8);
        }
        // θd2(0) = 0.5 sin(−π/2) + 0.5 sin(−π/2) + 1.1 = 0.1, θ̇d(0) = 0 (cos(−π/2) = 0)
        let z = r.evaluate(0.0);
        assert!((z.q[1] - 0.1).abs() < 1e-15 && z.qd.amax() < 1e-15);
    }
}
