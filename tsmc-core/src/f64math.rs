//! `x^y` for `f64` in two short, branch-light kernels: `ln x` and `e^t` on reduced
//! arguments, with polynomials evaluated in Estrin's scheme (pairs of terms combined by
//! powers of the argument), so that their dependency chains are short.
//!
//! `libm`'s `log` and `exp` are accurate to under one ulp but are calls with range and
//! special-case branches, on the controller's critical path five times a step (the
//! powers `|e|^p`, `|s|^r`, `|e_f|^r`, in two dependent rounds); this is the cost that
//! bounds a step (the README's performance table has the figures). These kernels serve
//! only arguments the controller passes: `x` positive, normal and finite, `|y ln x| <
//! 700`; anything else goes to `libm`, so every input still gets `libm`'s answer to
//! within the bound below.
//!
//! Accuracy (tested in this file against `f64::powf` over `x` from 1e-300 to 1e300 and
//! the controller's exponents): the relative error of [`pow`] is at most `(2 + 2|y ln
//! x|)` ulps, the bound [`crate::Real::m_pow`] states, and the same as measured for
//! `libm::exp(y * libm::log(x))`: the rounding of `ln x` and of `t = y ln x` (about an ulp
//! of `t` together) becomes a relative error of `e^t` of `|t|` times the unit roundoff;
//! `e^r` itself adds about one ulp. At the controller's `|e| ≥ 1e-8`, `|t| ≤ 16`.
//!
//! Method: `ln x = k ln 2 + ln m` with `m ∈ [√½, √2)` taken from the bits (the integer
//! offset trick of fdlibm/musl, no comparison), `ln m = 2 atanh(s)`, `s = (m − 1)/(m +
//! 1)`, `|s| ≤ 0.1716`, by its series to `s¹⁹` (the first omitted term is 2e-17 of the
//! result); `e^t = 2^n e^r` with `n` the nearest integer to `t/ln 2` and `r = t − n ln
//! 2` in two parts (Cody–Waite), `|r| ≤ 0.347`, by its Taylor polynomial of degree 13
//! (first omitted term 4e-18).

/// `ln 2` in two parts: the high part has 32 significant bits, so `k · LN2_HI` is exact
/// for every exponent `k` of an `f64` (fdlibm's split).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // 6.93147180369123816490e-1
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // 1.90821492927058770002e-10
/// 1.5 · 2⁵²: adding and subtracting it rounds to the nearest integer (|x| < 2⁵¹).
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// `ln x` for positive, normal, finite `x` (the caller checks).
#[inline]
fn ln_normal(x: f64) -> f64 {
    let bits = x.to_bits();
    // the high word offset so that the exponent field counts from √½: m ∈ [√½, √2)
    let hi = ((bits >> 32) as u32).wrapping_add(0x3ff0_0000 - 0x3fe6_a09e);
    let k = (hi >> 20) as i32 - 0x3ff;
    let hi = (hi & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits((u64::from(hi) << 32) | (bits & 0xffff_ffff));
    let f = m - 1.0; // exact (Sterbenz: m ∈ [½, 2])
    let s = f / (2.0 + f);
    let z = s * s;
    // 1 + z/3 + z²/5 + … + z⁹/19 in Estrin's scheme
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let p01 = 1.0 + z * (1.0 / 3.0);
    let p23 = 1.0 / 5.0 + z * (1.0 / 7.0);
    let p45 = 1.0 / 9.0 + z * (1.0 / 11.0);
    let p67 = 1.0 / 13.0 + z * (1.0 / 15.0);
    let p89 = 1.0 / 17.0 + z * (1.0 / 19.0);
    let p03 = p01 + z2 * p23;
    let p47 = p45 + z2 * p67;
    let p07 = p03 + z4 * p47;
    let p = p07 + z8 * p89;
    let ln_m = 2.0 * s * p;
    let kf = f64::from(k);
    kf * LN2_HI + (kf * LN2_LO + ln_m)
}

/// `e^t` for `|t| < 700` (the caller checks): a normal result.
#[inline]
fn exp_reduced(t: f64) -> f64 {
    let n = (t * core::f64::consts::LOG2_E + SHIFT) - SHIFT;
    let r = (t - n * LN2_HI) - n * LN2_LO;
    // Σ r^k/k!, k = 0..13, in Estrin's scheme
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    const C: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let q01 = C[0] + r * C[1];
    let q23 = C[2] + r * C[3];
    let q45 = C[4] + r * C[5];
    let q67 = C[6] + r * C[7];
    let q89 = C[8] + r * C[9];
    let q1011 = C[10] + r * C[11];
    let q1213 = C[12] + r * C[13];
    let q03 = q01 + r2 * q23;
    let q47 = q45 + r2 * q67;
    let q811 = q89 + r2 * q1011;
    let q07 = q03 + r4 * q47;
    let q813 = q811 + r4 * q1213;
    let p = q07 + r8 * q813;
    // |n| ≤ 1010: 2ⁿ is a normal f64
    let scale = f64::from_bits(((n as i64 + 1023) as u64) << 52);
    p * scale
}

/// `x^y` for `x > 0` as `e^(y ln x)`; `0` at `x = 0` for `y > 0`. Outside the kernels'
/// range (`x` zero, subnormal, infinite or NaN; `|y ln x| ≥ 700`) the answer is `libm`'s
/// `exp(y · log(x))`.
///
/// ```
/// let p = tsmc_core::f64math::pow(0.5, 13.0 / 15.0);
/// assert!((p - 0.5f64.powf(13.0 / 15.0)).abs() < 1e-15);
/// assert_eq!(tsmc_core::f64math::pow(0.0, 0.8), 0.0);
/// ```
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    if y == 1.0 {
        return x; // x¹ = x exactly (the linear surface of the baselines)
    }
    // false for NaN as well
    if !(f64::MIN_POSITIVE..=f64::MAX).contains(&x) {
        return libm::exp(y * libm::log(x));
    }
    let t = y * ln_normal(x);
    // negated, so that a NaN `t` (from y = NaN) takes libm's path too
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(t.abs() < 700.0) {
        return libm::exp(y * libm::log(x));
    }
    exp_reduced(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulp(x: f64) -> f64 {
        let a = x.abs();
        f64::from_bits(a.to_bits() + 1) - a
    }

    /// Within the stated bound over the whole normal range, for the controller's
    /// exponents and both signs of `y`; at the special points, `libm`'s answer.
    #[test]
    fn pow_accuracy() {
        let mut worst: f64 = 0.0;
        for &y in &[
            13.0 / 15.0,
            9.0 / 11.0,
            2.0 / 15.0,
            -2.0 / 15.0,
            0.5,
            1.0 / 3.0,
        ] {
            let mut x = 1e-300_f64;
            while x < 1e300 {
                for x in [x, x * (1.0 + 1e-9), x * 0.999_999_7] {
                    let got = pow(x, y);
                    let want = x.powf(y);
                    let t = (y * x.ln()).abs();
                    let err = (got - want).abs() / ulp(want);
                    worst = worst.max((err - 2.0) / t.max(1e-3));
                    assert!(
                        err <= 2.0 + 2.0 * t,
                        "{x}^{y} = {got:e}, want {want:e}: {err} ulps"
                    );
                }
                x *= 1.013;
            }
        }
        // measured: (err − 2)/|y ln x| at most 1.77 on this sweep, the same as
        // `libm::exp(y * libm::log(x))` (1.77): both round `y ln x` to an f64 first
        assert!(worst <= 2.0, "{worst}");
        // √½ and √2 neighbourhoods, where the reduction switches
        for x in [
            core::f64::consts::FRAC_1_SQRT_2,
            core::f64::consts::SQRT_2,
            1.0,
            2.0,
            0.5,
        ] {
            for d in [-2e-16, 0.0, 2e-16] {
                let x = x * (1.0 + d);
                let (got, want) = (pow(x, 13.0 / 15.0), x.powf(13.0 / 15.0));
                assert!(
                    (got - want).abs() <= 3.0 * ulp(want),
                    "{x}: {got} vs {want}"
                );
            }
        }
        assert_eq!(pow(1.0, 0.8), 1.0);
        assert_eq!(pow(0.0, 0.8), 0.0);
        assert!(pow(f64::NAN, 0.8).is_nan());
        assert_eq!(pow(f64::INFINITY, 0.8), f64::INFINITY);
        // subnormal base, and |y ln x| beyond the kernel: libm's path
        assert_eq!(pow(1e-310, 0.5), libm::exp(0.5 * libm::log(1e-310)));
        assert_eq!(pow(1e300, 3.0), libm::exp(3.0 * libm::log(1e300)));
    }
}
