//! The terminal sliding surface `S = Ė + Λ E^p` and the reference signals `Θ̇r`, `Θ̈r`.

use nalgebra::SVector;

use crate::{Measurement, Real, ReferencePoint};

/// The tracking error, the sliding variable and the reference signals of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface<T: Real, const N: usize> {
    /// `E = Θ − Θd`.
    pub e: SVector<T, N>,
    /// `Ė = Θ̇ − Θ̇d`.
    pub e_dot: SVector<T, N>,
    /// `S = Ė + Λ E^p`.
    pub s: SVector<T, N>,
    /// `Θ̇r = Θ̇d − Λ E^p = Θ̇ − S`.
    pub qd_r: SVector<T, N>,
    /// `Θ̈r = Θ̈d − p Λ diag(|e_i|^(p−1)) Ė`, with the guard below.
    pub qdd_r: SVector<T, N>,
    /// `true` when the singularity guard acted on some joint this step.
    pub guarded: bool,
}

/// The constants of the surface, fixed at configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SurfaceLaw<T: Real, const N: usize> {
    pub lambda: SVector<T, N>,
    pub p: T,
    /// The guard's floor `ε` on `|e|` in `|e|^(p−1)`.
    pub floor: T,
    /// `ε^(p−1)`, computed once.
    pub floor_pow: T,
}

impl<T: Real, const N: usize> SurfaceLaw<T, N> {
    pub fn new(lambda: SVector<T, N>, p: T, floor: T) -> Self {
        SurfaceLaw {
            lambda,
            p,
            floor,
            floor_pow: T::m_pow(floor, p - T::one()),
        }
    }

    /// Evaluates the surface: one `pow` call a joint.
    ///
    /// `|e|^(p−1)` is taken as `|e|^p / |e|`, sharing the `pow` of `E^p`.
    ///
    /// **Singularity guard (correction 8).** For `p < 1`, `|e|^(p−1)` is unbounded as
    /// `e → 0` and infinite at `e = 0`, where `ė` need not vanish (off the surface).
    /// Below the floor `ε` the factor is held at `ε^(p−1)`; above it the law is the
    /// paper's exactly. On the surface `ė = −λ e^p`, so the term the guard changes is
    /// `p λ² |e|^(2p−1) ≤ p λ² ε^(2p−1)`, which vanishes with `ε` because `p > 1/2`.
    pub fn evaluate(&self, m: &Measurement<T, N>, r: &ReferencePoint<T, N>) -> Surface<T, N> {
        let e = m.q - r.q;
        let e_dot = m.qd - r.qd;
        let mut e_pow = SVector::<T, N>::zeros();
        let mut gain = SVector::<T, N>::zeros();
        let mut guarded = false;
        for ((&ei, ep), g) in e.iter().zip(e_pow.iter_mut()).zip(gain.iter_mut()) {
            // Both cases computed, one selected: the guard acts on about half the steps
            // of a converged run, a branch on it would be mispredicted as often.
            // `|e|^p` is `0` at `e = 0` (`p > 0`), so `E^p` needs no guard.
            let a = ei.abs();
            let m = T::m_pow(a, self.p);
            *ep = if ei < T::zero() { -m } else { m };
            let ratio = m / a; // NaN at a = 0, then not selected
                               // Guard: below ε, hold |e|^(p−1) at ε^(p−1).
            let guard = a < self.floor;
            *g = if guard { self.floor_pow } else { ratio };
            guarded |= guard;
        }
        let le = self.lambda.component_mul(&e_pow);
        let s = e_dot + le;
        let qd_r = r.qd - le;
        let qdd_r = r.qdd - self.lambda.component_mul(&gain).component_mul(&e_dot) * self.p;
        Surface {
            e,
            e_dot,
            s,
            qd_r,
            qdd_r,
            guarded,
        }
    }
}
