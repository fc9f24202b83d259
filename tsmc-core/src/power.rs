//! Signed odd-ratio powers `x^(z1/z2)` (Remark 1) and the sign function with `sgn(0) = 0`.

use crate::{Error, Real};

/// An exponent `z1/z2` with `z1`, `z2` positive odd integers, as required by (6).
///
/// For such a ratio the real root of a negative number exists, so `x^(z1/z2)` is odd in
/// `x` and keeps its sign: `x^p = sign(x)|x|^p`. The paper's condition `z1 < z2` is
/// enforced by [`OddRatio::new`]; the linear surface of the baselines (`p = r = 1`) is
/// [`OddRatio::ONE`].
///
/// ```
/// use tsmc_core::OddRatio;
/// let p = OddRatio::new(13, 15)?;
/// assert!((p.value::<f64>() - 13.0 / 15.0).abs() < 1e-15);
/// assert!(OddRatio::new(2, 3).is_err()); // 2 is even
/// assert!(OddRatio::new(15, 13).is_err()); // z1 > z2
/// # Ok::<(), tsmc_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OddRatio {
    z1: u32,
    z2: u32,
}

impl OddRatio {
    /// `1/1`: the linear (non-terminal) case, outside (6) but useful as a baseline.
    pub const ONE: OddRatio = OddRatio { z1: 1, z2: 1 };

    /// Validates `z1/z2` against (6): both odd and positive, `z1 < z2`.
    pub const fn new(z1: u32, z2: u32) -> Result<Self, Error> {
        if z1 == 0 || z2 == 0 {
            return Err(Error::InvalidRatio {
                z1,
                z2,
                reason: "z1 and z2 must be positive",
            });
        }
        if z1.is_multiple_of(2) || z2.is_multiple_of(2) {
            return Err(Error::InvalidRatio {
                z1,
                z2,
                reason: "z1 and z2 must both be odd",
            });
        }
        if z1 >= z2 {
            return Err(Error::InvalidRatio {
                z1,
                z2,
                reason: "z1 must be smaller than z2",
            });
        }
        if z2 >= 1 << 24 {
            return Err(Error::InvalidRatio {
                z1,
                z2,
                reason: "z2 must be below 2^24 (exact in f32)",
            });
        }
        Ok(OddRatio { z1, z2 })
    }

    /// Numerator.
    pub const fn numerator(self) -> u32 {
        self.z1
    }

    /// Denominator.
    pub const fn denominator(self) -> u32 {
        self.z2
    }

    /// `true` when `z1/z2 > 1/2`, the extra condition (6) puts on the surface exponent `p`.
    pub const fn exceeds_half(self) -> bool {
        2 * (self.z1 as u64) > self.z2 as u64
    }

    /// The ratio as a scalar, correctly rounded. In `f32` it is divided in `f32`: both
    /// terms are exact there (below 2²⁴, [`OddRatio::new`] checks) and the quotient of a
    /// non-dyadic ratio is never within 2⁻⁴⁹ of an `f32` rounding midpoint, so it is the
    /// same value as the `f64` quotient rounded to `f32`, without `f64` on the target.
    pub fn value<T: Real>(self) -> T {
        if T::EPSILON.to_f64() >= f64::from(f32::EPSILON) {
            T::of(f64::from(self.z1 as f32 / self.z2 as f32))
        } else {
            T::of(f64::from(self.z1) / f64::from(self.z2))
        }
    }
}

/// The sign function with `sgn(0) = 0` (unlike `f32::signum`, which returns 1 at +0).
///
/// ```
/// use tsmc_core::sgn;
/// assert_eq!(sgn(0.0_f64), 0.0);
/// assert_eq!(sgn(-0.0_f32), 0.0);
/// assert_eq!(sgn(-3.0_f32), -1.0);
/// ```
#[inline]
pub fn sgn<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

/// `sign(x)|x|^p`, the real odd power of Remark 1, with `p` the value of an [`OddRatio`].
///
/// One `pow` call; `0^p = 0`.
///
/// ```
/// use tsmc_core::signed_pow;
/// // (-8)^(1/3) = -2 as a real root
/// assert!((signed_pow(-8.0_f64, 1.0 / 3.0) + 2.0).abs() < 1e-12);
/// assert_eq!(signed_pow(0.0_f32, 0.8), 0.0);
/// ```
#[inline]
pub fn signed_pow<T: Real>(x: T, p: T) -> T {
    let a = x.abs();
    if a == T::zero() {
        return T::zero();
    }
    let m = T::m_pow(a, p);
    if x < T::zero() {
        -m
    } else {
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn powers<T: Real>() {
        let p = OddRatio::new(13, 15).unwrap().value::<T>();
        for x in [0.3, 1.0, 2.5, 1e-6] {
            let xt = T::of(x);
            // odd: (−x)^p = −(x^p), exactly (same pow call, sign flipped)
            assert_eq!(signed_pow(-xt, p), -signed_pow(xt, p));
            // against f64's powf, to the scalar's precision (pow is faithfully rounded)
            let xr = xt.to_f64();
            let want = xr.powf(p.to_f64());
            // the accuracy bound of Real::m_pow
            let ulps = (2.0 + (p.to_f64() * xr.ln()).abs()) * 1.5;
            assert!((signed_pow(xt, p).to_f64() - want).abs() <= ulps * T::EPSILON.to_f64() * want);
        }
        assert_eq!(signed_pow(T::zero(), p), T::zero());
        assert_eq!(signed_pow(-T::zero(), p), T::zero());
        // x^1 = x
        assert_eq!(signed_pow(T::of(-0.7), T::one()), T::of(-0.7));
        assert_eq!(sgn(T::zero()), T::zero());
        assert_eq!(sgn(-T::zero()), T::zero());
        assert_eq!(sgn(T::of(1e-30)), T::one());
        assert_eq!(sgn(T::of(-1e-30)), -T::one());
    }

    #[test]
    fn powers_f32() {
        powers::<f32>();
    }

    #[test]
    fn powers_f64() {
        powers::<f64>();
    }

    #[test]
    fn signum_is_not_sgn() {
        // the reason sgn exists
        assert_eq!(0.0_f32.signum(), 1.0);
        assert_eq!(sgn(0.0_f32), 0.0);
    }

    /// The `f32` value divided in `f32` is the `f64` quotient rounded to `f32`, for every
    /// odd ratio with a denominator up to 2001 and near the 2²⁴ limit.
    #[test]
    fn f32_value_is_the_f64_quotient_rounded() {
        let check = |z1: u32, z2: u32| {
            let r = OddRatio::new(z1, z2).unwrap();
            assert_eq!(
                r.value::<f32>(),
                (f64::from(z1) / f64::from(z2)) as f32,
                "{z1}/{z2}"
            );
        };
        for z2 in (3..=2001).step_by(2) {
            for z1 in (1..z2).step_by(2) {
                check(z1, z2);
            }
        }
        for z1 in (1..200_001).step_by(2) {
            check(z1, (1 << 24) - 1);
        }
    }

    #[test]
    fn ratio_validation() {
        assert!(OddRatio::new(9, 11).is_ok());
        assert!(OddRatio::new(1, 3).is_ok());
        let reasons = [
            (0, 3, "z1 and z2 must be positive"),
            (3, 0, "z1 and z2 must be positive"),
            (2, 3, "z1 and z2 must both be odd"),
            (3, 4, "z1 and z2 must both be odd"),
            (5, 5, "z1 must be smaller than z2"),
            (15, 13, "z1 must be smaller than z2"),
            (1, (1 << 24) + 1, "z2 must be below 2^24 (exact in f32)"),
        ];
        for (z1, z2, reason) in reasons {
            assert_eq!(
                OddRatio::new(z1, z2),
                Err(Error::InvalidRatio { z1, z2, reason })
            );
        }
        assert!(OddRatio::new(13, 15).unwrap().exceeds_half());
        assert!(!OddRatio::new(1, 3).unwrap().exceeds_half());
        assert!(!OddRatio::new(7, 15).unwrap().exceeds_half());
        assert!(OddRatio::ONE.exceeds_half());
    }
}
