//! f32-native `sin`/`cos`, `log2`, `exp2` and `pow` for MCUs with a single-precision FPU.
//!
//! `libm`'s `sincosf`, `expf` and `logf` compute in `f64`, which a Cortex-M4F emulates in
//! software (the firmware's instruction counts are in the README's performance table). These
//! use only `f32` arithmetic and bit operations, so they run on the FPU. Accuracy, tested
//! against `f64` over the ranges below (`tests` in this file):
//!
//! | function | range | max error |
//! | --- | --- | --- |
//! | [`sincos`] | `|x| ≤ 8192` | 2e-7 absolute (about 2 ulp of 1) |
//! | [`log2`] | every positive normal or subnormal `f32` | 2 ulp of the result, 1.2e-7 absolute near 1 |
//! | [`exp2`] | `−149 < x < 128` | 3 ulp |
//! | [`pow`] | `x > 0`, `|y log2 x| < 126` | `(4 + 2|y log2 x|)` ulp |
//!
//! Outside `|x| ≤ 8192` [`sincos`] first reduces the argument by whole turns in integer
//! arithmetic (to 3e-12 rad, then one `f32` rounding, up to `|x| = 2²⁴`; the controller's
//! input limit is 1e6), so it is never far wrong, only slower, and needs no `f64`; non-finite arguments give NaN (the controller rejects them before). Polynomials: Cephes' single-precision minimax coefficients for `sin`
//! and `cos` on `[−π/4, π/4]`; the atanh series `ln m = 2(s + s³/3 + …)` for `log2`;
//! a degree-7 Taylor polynomial of `2^f` on `[−½, ½]` for `exp2`.

/// `π/2` split in three `f32` parts for Cody–Waite range reduction (Cephes' split of
/// `π/4`, doubled): the first two have few enough significant bits that `k·part` is
/// exact for `|k| < 2¹³`, which is what bounds the range to `|x| ≤ 8192`.
const PIO2_HI: f32 = 1.570_312_5;
const PIO2_MID: f32 = 4.837_513e-4;
const PIO2_LO: f32 = 7.549_79e-8;
const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;

/// Round to nearest (ties to even) for `|x| < 2²²`: adding and subtracting 1.5·2²³
/// pushes the fraction out of the significand. Two FPU instructions instead of a call
/// to `roundf`; both callers stay far inside the range (|x| ≤ 5216 and ≤ 150).
#[inline]
fn round_small(x: f32) -> f32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5 · 2²³
    (x + SHIFT) - SHIFT
}

#[inline]
fn sin_poly(r: f32) -> f32 {
    let z = r * r;
    ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * r + r
}

#[inline]
fn cos_poly(r: f32) -> f32 {
    let z = r * r;
    ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0
}

/// `(sin x, cos x)` in `f32` arithmetic.
///
/// ```
/// let (s, c) = tsmc_core::f32math::sincos(1.0);
/// assert!((s - 1.0f32.sin()).abs() < 2e-7 && (c - 1.0f32.cos()).abs() < 2e-7);
/// ```
#[inline]
pub fn sincos(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    if x.abs() > 8192.0 {
        // rare (a joint angle of over 1300 turns): reduce exactly in integers, then the
        // fast path; no f64 and no 6 KB `rem_pio2f` table in the firmware
        return sincos(reduce_turns(x));
    }
    // k = nearest integer to x·2/π (|k| ≤ 5216: exact in f32)
    let kf = round_small(x * TWO_OVER_PI);
    let r = ((x - kf * PIO2_HI) - kf * PIO2_MID) - kf * PIO2_LO;
    let (s, c) = (sin_poly(r), cos_poly(r));
    match (kf as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// 2⁶⁴/(2π) rounded to an integer (2935890503282001226.496…): radians to turns in units
/// of 2⁻⁶⁴ turn.
const TURNS_PER_RAD_Q64: u64 = 2_935_890_503_282_001_226;
/// 2π/2³²: radians per unit of the top 32 bits of a turn.
const RAD_PER_TURN_HI: f32 = core::f32::consts::TAU / 4_294_967_296.0;

/// `x` reduced to `[−π, π)` by whole turns, in integer arithmetic: `x = m·2^e` exactly
/// (its significand and exponent), `m·2^e/(2π)` in 2⁻⁶⁴-turn fixed point (a 128-bit
/// product), the fraction of a turn back to radians. For `|x| < 2²⁴` the error is at
/// most `2²³·2^e` units (3e-12 rad) plus the final `f32` rounding (1.2e-7 rad); beyond,
/// where an `f32`'s spacing exceeds 2 rad and no angle is meaningful, the result is
/// deterministic but not accurate (the controller refuses inputs above 1e6 anyway).
fn reduce_turns(x: f32) -> f32 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xFF) as i32 - 150; // x = m · 2^e
    let m = u128::from((bits & 0x007F_FFFF) | 0x0080_0000);
    let p = m * u128::from(TURNS_PER_RAD_Q64);
    let turns = if e >= 0 {
        p.wrapping_shl(e as u32) as u64
    } else {
        p.wrapping_shr(e.unsigned_abs()) as u64
    };
    let turns = if bits >> 31 != 0 {
        turns.wrapping_neg()
    } else {
        turns
    };
    ((turns >> 32) as u32 as i32) as f32 * RAD_PER_TURN_HI
}

/// `log2 x` for `x > 0` (finite); `−∞` at `0`, NaN below.
///
/// ```
/// assert_eq!(tsmc_core::f32math::log2(8.0), 3.0);
/// ```
#[inline]
pub fn log2(x: f32) -> f32 {
    if x.is_nan() || x <= 0.0 || x.is_infinite() {
        return libm::log2f(x); // 0, negative, NaN, +∞: libm's special values
    }
    let mut bits = x.to_bits();
    let mut e: i32 = 0;
    if bits < 0x0080_0000 {
        // subnormal: scale into the normal range by 2^25
        bits = (x * 33_554_432.0).to_bits();
        e = -25;
    }
    // x = 2^e · m with m in (√½, √2], from the bits without a comparison: adding
    // 0x3F80_0000 − T (T = 0x3F35_04F4, the bits of the smallest m above √½) carries
    // into the exponent exactly when the significand 1.f exceeds the f32 √2, which is
    // when m is to be halved; the same m and e as `if m > √2 { m /= 2; e += 1 }` on
    // m in [1, 2), bit for bit, without the data-dependent branch
    const T: u32 = 0x3F35_04F4;
    let ix = bits.wrapping_add(0x3F80_0000 - T);
    e += (ix >> 23) as i32 - 127;
    let m = f32::from_bits((ix & 0x007F_FFFF) + T);
    // m in (√½, √2]: ln m = 2 atanh(s), s = (m − 1)/(m + 1), |s| < 0.1716
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    let ln_m = 2.0 * s * (1.0 + z * (1.0 / 3.0 + z * (0.2 + z * (1.0 / 7.0 + z * (1.0 / 9.0)))));
    e as f32 + ln_m * core::f32::consts::LOG2_E
}

/// `2^x` in `f32` arithmetic; `0` below the subnormal range, `+∞` above `128`.
///
/// ```
/// assert_eq!(tsmc_core::f32math::exp2(-3.0), 0.125);
/// ```
#[inline]
pub fn exp2(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x >= 128.0 {
        return f32::INFINITY;
    }
    if x <= -150.0 {
        return 0.0;
    }
    let n = round_small(x);
    let f = x - n; // [−½, ½], exact
    let t = f * core::f32::consts::LN_2;
    let p = 1.0
        + t * (1.0
            + t * (0.5
                + t * (1.0 / 6.0
                    + t * (1.0 / 24.0
                        + t * (1.0 / 120.0 + t * (1.0 / 720.0 + t * (1.0 / 5040.0)))))));
    let n = n as i32;
    if n > 127 {
        // 2^128 · p overflows only if p ≥ 1: scale in two steps
        p * f32::from_bits(((n - 1 + 127) as u32) << 23) * 2.0
    } else if n >= -126 {
        p * f32::from_bits(((n + 127) as u32) << 23)
    } else {
        // into the subnormals in two exact steps
        p * f32::from_bits(((n + 127 + 64) as u32) << 23)
            * f32::from_bits(((127 - 64) as u32) << 23)
    }
}

/// `x^y` for `x > 0` as `2^(y log2 x)`; `0` at `x = 0` for `y > 0`.
///
/// ```
/// assert!((tsmc_core::f32math::pow(0.5, 13.0 / 15.0) - 0.5f32.powf(13.0 / 15.0)).abs() < 1e-6);
/// ```
#[inline]
pub fn pow(x: f32, y: f32) -> f32 {
    if x == 0.0 && y > 0.0 {
        return 0.0;
    }
    exp2(y * log2(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulp(x: f64) -> f64 {
        let f = x.abs() as f32;
        (f32::from_bits(f.to_bits() + 1) - f) as f64
    }

    #[test]
    fn sincos_accuracy() {
        let mut worst: f64 = 0.0;
        for k in -666_000..=666_000 {
            let x = k as f32 * 0.0123;
            let (s, c) = sincos(x);
            let xd = f64::from(x);
            worst = worst
                .max((f64::from(s) - xd.sin()).abs())
                .max((f64::from(c) - xd.cos()).abs());
        }
        // fine sweep near the quadrant boundaries and zero
        for k in -40..40 {
            for d in [-1e-3f32, -1e-6, 0.0, 1e-6, 1e-3] {
                let x = k as f32 * core::f32::consts::FRAC_PI_4 + d;
                let (s, c) = sincos(x);
                worst = worst
                    .max((f64::from(s) - f64::from(x).sin()).abs())
                    .max((f64::from(c) - f64::from(x).cos()).abs());
            }
        }
        assert!(worst < 2e-7, "sincos error {worst:e}");
        assert_eq!(sincos(0.0), (0.0, 1.0));
        // the integer reduction: 3e-12 rad, the f32 angle's rounding 1.2e-7 rad, the fast
        // path 2e-7: 4e-7 in all, on both signs and across the range to 2²⁴
        for x in [
            8192.5f32,
            -8193.0,
            12_345.678,
            1e5,
            -1e5,
            1e6,
            -1e6,
            9_999_999.0,
            16_777_215.0,
        ] {
            let (s, c) = sincos(x);
            let xd = f64::from(x);
            assert!(
                (f64::from(s) - xd.sin()).abs() < 4e-7 && (f64::from(c) - xd.cos()).abs() < 4e-7,
                "sincos({x}) = ({s}, {c})"
            );
        }
    }

    #[test]
    fn log2_and_exp2_accuracy() {
        // every 997th f32 bit pattern from the smallest subnormal to the largest finite
        let mut bits = 1u32;
        while bits < 0x7F80_0000 {
            let x = f32::from_bits(bits);
            let got = f64::from(log2(x));
            let want = f64::from(x).log2();
            assert!(
                (got - want).abs() <= 2.0 * ulp(want).max(ulp(1.0) / 2.0),
                "log2({x}) = {got}, want {want}"
            );
            bits += 997;
        }
        for k in -16_237..=13_947 {
            let t = k as f32 * 0.00917;
            let got = f64::from(exp2(t));
            let want = 2f64.powf(f64::from(t));
            let tol = if want < f64::from(f32::MIN_POSITIVE) {
                2.0 * 1.4e-45
            } else {
                3.0 * ulp(want)
            };
            assert!(
                (got - want).abs() <= tol,
                "exp2({t}) = {got:e}, want {want:e}"
            );
        }
    }

    #[test]
    fn pow_accuracy() {
        for &y in &[13.0f32 / 15.0, 9.0 / 11.0, 2.0 / 15.0, -2.0 / 15.0, 0.5] {
            let mut xd = 1e-30f64;
            while xd < 1e30 {
                let x = xd as f32;
                let got = f64::from(pow(x, y));
                let want = f64::from(x).powf(f64::from(y));
                let ulps = 4.0 + 2.0 * (f64::from(y) * f64::from(x).log2()).abs();
                assert!(
                    (got - want).abs() <= ulps * ulp(want),
                    "{x}^{y} = {got:e}, want {want:e}"
                );
                xd *= 1.1;
            }
        }
        assert_eq!(pow(0.0, 0.8), 0.0);
    }
}
