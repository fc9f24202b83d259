//! The composite adaptation law (8) and the integration of `Â`.

use nalgebra::{SMatrix, SVector};

use crate::{signed_pow, ParamBox, Real};

/// `dÂ/dt = −Γ [ Yᵀ S + γ W e_f^r ]`, (8), with `Γ = diag(adaptation)`.
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use tsmc_core::adaptation_rate;
/// let y = SMatrix::<f64, 1, 2>::new(1.0, 2.0);
/// let s = SVector::<f64, 1>::new(0.5);
/// let w = SVector::<f64, 2>::new(1.0, 0.0);
/// let rate = adaptation_rate(&y, &s, &w, 0.0, &SVector::repeat(2.0), 0.1, 9.0 / 11.0);
/// assert_eq!(rate, SVector::<f64, 2>::new(-1.0, -2.0)); // −Γ Yᵀ S with e_f = 0
/// ```
#[inline]
pub fn adaptation_rate<T: Real, const N: usize, const Q: usize>(
    y: &SMatrix<T, N, Q>,
    s: &SVector<T, N>,
    w: &SVector<T, Q>,
    e_f: T,
    adaptation: &SVector<T, Q>,
    gamma: T,
    r: T,
) -> SVector<T, Q> {
    let composite = gamma * signed_pow(e_f, r);
    let mut rate = y.tr_mul(s);
    // −Γ (YᵀS + W c) entry by entry over contiguous storage, the same operations on
    // each entry as nalgebra's `-adaptation.component_mul(&(ys + w * c))` (so the same
    // bits), without its strided iterators (5,500 instructions a step for the Panda's
    // 49 slots on the Cortex-M4, about a tenth of that this way)
    let entries = rate
        .as_mut_slice()
        .iter_mut()
        .zip(w.as_slice())
        .zip(adaptation.as_slice());
    for ((x, &wi), &gi) in entries {
        *x = -(gi * (*x + wi * composite));
    }
    rate
}

/// The estimate `Â` with the compensation term of Kahan summation.
///
/// At `Ts = 1 ms` the composite term adds about 1e-7 a step, comparable with the spacing
/// of `f32` values near `Â` (correction 13). The compensation carries what each
/// addition rounded away into the next, so that the sum of increments is kept to about
/// one rounding of the running value instead of one a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Estimate<T: Real, const Q: usize> {
    pub value: SVector<T, Q>,
    pub compensation: SVector<T, Q>,
}

impl<T: Real, const Q: usize> Estimate<T, Q> {
    pub fn new(value: SVector<T, Q>) -> Self {
        Estimate {
            value,
            compensation: SVector::<T, Q>::zeros(),
        }
    }

    /// `Â + increment` (compensated), then projected onto `bounds` if given, then
    /// clamped to `|Â_i| ≤ limit`; returns the new estimate and whether the projection
    /// acted (the clamp to `limit` is a safeguard, not the projection option, and is
    /// not reported by it).
    pub fn advanced(
        &self,
        increment: &SVector<T, Q>,
        bounds: Option<&ParamBox<T, Q>>,
        limit: T,
    ) -> (Self, bool) {
        let mut next = *self;
        let mut projected = false;
        // over contiguous storage (nalgebra's matrix iterators are strided: several
        // times the instructions an entry on the Cortex-M4)
        let parts = next
            .value
            .as_mut_slice()
            .iter_mut()
            .zip(next.compensation.as_mut_slice().iter_mut())
            .zip(increment.as_slice());
        for ((a, c), &inc) in parts {
            let y = inc - *c;
            let t = *a + y;
            *c = (t - *a) - y;
            *a = t;
        }
        if let Some(b) = bounds {
            let lim = b.lower.as_slice().iter().zip(b.upper.as_slice());
            let parts = next
                .value
                .as_mut_slice()
                .iter_mut()
                .zip(next.compensation.as_mut_slice().iter_mut());
            for ((a, c), (&lo, &hi)) in parts.zip(lim) {
                // Projection: a clamped entry starts afresh, its carried rounding dropped.
                if *a < lo {
                    *a = lo;
                    *c = T::zero();
                    projected = true;
                } else if *a > hi {
                    *a = hi;
                    *c = T::zero();
                    projected = true;
                }
            }
        }
        // The safeguard of `Options::estimate_limit`: one absurd (but accepted) step
        // can drive the rate to ~1e12 and Â with it; unbounded, the products of the
        // following ordinary steps then overflow f32 and every step is refused from
        // then on. Bounded, every later step stays finite and the law pulls Â back.
        // (one comparison an entry on the common path; the clamp itself is rare)
        let parts = next
            .value
            .as_mut_slice()
            .iter_mut()
            .zip(next.compensation.as_mut_slice().iter_mut());
        for (a, c) in parts {
            if a.abs() > limit {
                *a = if *a > T::zero() { limit } else { -limit };
                *c = T::zero();
            }
        }
        (next, projected)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The composite term alone dissipates `½ÃᵀΓ⁻¹Ã` when `e_f = WᵀÃ`:
    /// `ÃᵀΓ⁻¹ (−Γγ W e_f^r) = −γ e_f e_f^r ≤ 0`; and the tracking term is `−ΓYᵀS`.
    #[test]
    fn signs_of_the_law() {
        let w = SVector::<f64, 3>::new(0.3, -1.2, 0.5);
        let a_tilde = SVector::<f64, 3>::new(0.2, 0.1, -0.4);
        let gamma_diag = SVector::<f64, 3>::new(0.5, 2.0, 1.0);
        let e_f = w.dot(&a_tilde);
        let r = 9.0 / 11.0;
        let rate = adaptation_rate(
            &SMatrix::<f64, 1, 3>::zeros(),
            &SVector::zeros(),
            &w,
            e_f,
            &gamma_diag,
            0.1,
            r,
        );
        let dv = a_tilde.dot(&rate.component_div(&gamma_diag));
        let want = -0.1 * e_f * signed_pow(e_f, r);
        assert!((dv - want).abs() < 1e-15 && dv < 0.0);
        let y = SMatrix::<f64, 1, 3>::new(1.0, 2.0, 3.0);
        let s = SVector::<f64, 1>::new(-0.5);
        let rate = adaptation_rate(&y, &s, &w, 0.0, &gamma_diag, 0.1, r);
        assert_eq!(rate, -gamma_diag.component_mul(&(y.transpose() * s)));
    }

    /// Compensated summation keeps increments that plain f32 addition rounds away.
    #[test]
    fn kahan_keeps_small_increments() {
        let mut est = Estimate::new(SVector::<f32, 1>::new(1.5));
        let mut plain = 1.5_f32;
        let inc = SVector::<f32, 1>::new(3e-8); // a quarter of the ulp of 1.5
        for _ in 0..100_000 {
            est = est.advanced(&inc, None, 1e6).0;
            plain += inc[0];
        }
        assert_eq!(plain, 1.5, "plain f32 loses every increment");
        // 1e5 × 3e-8 = 3e-3; compensated to within a couple of ulps (1.2e-7 each)
        assert!((est.value[0] - 1.503).abs() < 3e-7, "{}", est.value[0]);
    }

    #[test]
    fn projection_clamps() {
        let b = ParamBox {
            lower: SVector::<f64, 2>::new(0.0, -1.0),
            upper: SVector::<f64, 2>::new(1.0, 1.0),
        };
        let est = Estimate::new(SVector::<f64, 2>::new(0.9, 0.0));
        let (next, projected) = est.advanced(&SVector::<f64, 2>::new(0.5, 0.5), Some(&b), 1e6);
        assert!(projected);
        assert_eq!(next.value, SVector::<f64, 2>::new(1.0, 0.5));
    }
}
