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
    /// `x^y` for `x >= 0`.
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
    #[inline]
    fn m_sincos(x: Self) -> (Self, Self) {
        libm::sincosf(x)
    }
    #[inline]
    fn m_pow(x: Self, y: Self) -> Self {
        libm::powf(x, y)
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
    #[inline]
    fn m_pow(x: Self, y: Self) -> Self {
        libm::pow(x, y)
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
