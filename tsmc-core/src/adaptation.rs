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
    let drive = y.tr_mul(s) + w * (gamma * signed_pow(e_f, r));
    -adaptation.component_mul(&drive)
}

/// The estimate `Â` with the compensation term of Kahan summation.
///
/// At `Ts = 1 ms` the composite term adds about 1e-7 a step, comparable with the spacing
/// of `f32` values near `Â` (NOTES item 13). The compensation carries what each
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

    /// `Â + increment` (compensated), then projected onto `bounds` if given; returns
    /// the new estimate and whether the projection acted.
    pub fn advanced(&self, increment: &SVector<T, Q>, bounds: Option<&ParamBox<T, Q>>) -> (Self, bool) {
        let mut next = *self;
        let mut projected = false;
        let parts = next
            .value
            .iter_mut()
            .zip(next.compensation.iter_mut())
            .zip(increment.iter());
        for ((a, c), &inc) in parts {
            let y = inc - *c;
            let t = *a + y;
            *c = (t - *a) - y;
            *a = t;
        }
        if let Some(b) = bounds {
            let lim = b.lower.iter().zip(b.upper.iter());
            let parts = next.value.iter_mut().zip(next.compensation.iter_mut());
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
        (next, projected)
    }
}
