//! The scalar type of the controller: `f32` or `f64`.
//!
//! Every transcendental function the controller calls goes through [`Real`], which calls
//! the `libm` crate directly. nalgebra's own `sin`/`powf` switch to the platform's math
//! library when some crate in the build enables nalgebra's `std` feature; routing through
//! `libm` keeps the host build and the firmware build computing the same bits.

use nalgebra::RealField;

/// A floating-point scalar the controller can run in: implemented for `f32` and `f64`.
///
/// The methods are prefixed `m_` (for `libm`) so that they never collide with nalgebra's
/// `ComplexField` methods of similar names.
///
/// ```
/// use tsmc_core::Real;
/// let (s, c) = <f32 as Real>::m_sincos(0.0);
/// assert_eq!((s, c), (0.0, 1.0));
/// assert_eq!(<f64 as Real>::of(0.5), 0.5);
/// ```
pub trait Real: RealField + Copy {
    /// Machine epsilon (spacing of values near 1).
    const EPSILON: Self;
    /// Smallest positive normal value.
    const MIN_POSITIVE: Self;
    /// Converts an `f64` constant, rounding to nearest.
    fn of(x: f64) -> Self;
    /// Widens to `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
    /// `(sin x, cos x)` in one call.
    fn m_sincos(x: Self) -> (Self, Self);
    /// `x^y` for `x > 0`, as `exp(y ln x)`.
    ///
    /// Cheaper than `libm::pow` (the `pow` rows of `benches/math.rs`, quoted in the
    /// README's performance table), which handles every special case this controller never
    /// passes (negative bases, infinities, integer exponents): [`crate::f64math::pow`]
    /// and [`crate::f32math::pow`]. Accuracy: the rounding of `ln x` and of `y ln x`
    /// is scaled by `|y ln x|` in `exp`, so the relative error is at most about
    /// `(2 + 2|y ln x|)` ulps in `f64`, `(4 + 2|y log2 x|)` in `f32`: 34 ulps at `x =
    /// 1e-8`, `y = 13/15` (tested in both modules). `x = 0` gives `0` for `y > 0`.
    fn m_pow(x: Self, y: Self) -> Self;
    /// `e^x − 1`, accurate for small `x`.
    fn m_expm1(x: Self) -> Self;
    /// `true` unless NaN or infinite.
    fn finite(self) -> bool;
}

impl Real for f32 {
    const EPSILON: Self = f32::EPSILON;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    #[inline]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    /// f32-native ([`crate::f32math::sincos`]): no software `f64` on an M4F.
    #[inline]
    fn m_sincos(x: Self) -> (Self, Self) {
        crate::f32math::sincos(x)
    }
    /// f32-native ([`crate::f32math::pow`]).
    #[inline]
    fn m_pow(x: Self, y: Self) -> Self {
        crate::f32math::pow(x, y)
    }
    #[inline]
    fn m_expm1(x: Self) -> Self {
        libm::expm1f(x)
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f64 {
    const EPSILON: Self = f64::EPSILON;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    #[inline]
    fn of(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn m_sincos(x: Self) -> (Self, Self) {
        libm::sincos(x)
    }
    /// Branch-light kernels ([`crate::f64math::pow`]): the same bound, a shorter chain.
    #[inline]
    fn m_pow(x: Self, y: Self) -> Self {
        crate::f64math::pow(x, y)
    }
    #[inline]
    fn m_expm1(x: Self) -> Self {
        libm::expm1(x)
    }
    #[inline]
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// `true` when every entry of `m` is finite.
#[inline]
pub(crate) fn all_finite<T: Real, const R: usize, const C: usize>(
    m: &nalgebra::SMatrix<T, R, C>,
) -> bool {
    m.iter().all(|x| x.finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `m_pow` against f64's `powf` over the range the controller sees (errors and
    /// sliding variables from 1e-8 to 1e3), within the bound stated on `m_pow`.
    fn pow_accuracy<T: Real>() {
        for &y in &[13.0 / 15.0, 9.0 / 11.0, 2.0 / 15.0, -2.0 / 15.0] {
            let mut x = 1e-8_f64;
            while x < 1e3 {
                let xt = T::of(x);
                let xr = xt.to_f64(); // the base actually passed
                let want = xr.powf(T::of(y).to_f64());
                let got = T::m_pow(xt, T::of(y)).to_f64();
                let ulps = (2.0 + (y * xr.ln()).abs()) * 1.5;
                assert!(
                    (got - want).abs() <= ulps * T::EPSILON.to_f64() * want,
                    "{x}^{y}: {got} vs {want}"
                );
                x *= 1.37;
            }
        }
        assert_eq!(T::m_pow(T::zero(), T::of(0.8)), T::zero());
    }

    #[test]
    fn pow_accuracy_f32() {
        pow_accuracy::<f32>();
    }

    #[test]
    fn pow_accuracy_f64() {
        pow_accuracy::<f64>();
    }
}
