//! A sum of sines evaluated at whole microseconds with an exact fixed-point phase, for
//! targets without double precision: no `f64` is computed when it is evaluated, and its
//! accuracy does not decay over a long session.
//!
//! Each term's phase is kept in turns as a `u64` fixed-point number (2⁶⁴ = one turn):
//! at `t` µs it is `φ₀ + t·Δ (mod 2⁶⁴)`, integer arithmetic that wraps exactly as the
//! angle does. `Δ` is the term's phase increment per microsecond,
//! `round(ω / (2π·10⁶) · 2⁶⁴)`, and `φ₀` its initial phase, both computed once from the
//! `f64` coefficients (at compile time for a `const`). The angle is the top 32 bits read
//! as a signed turn fraction, in `[−π, π)`, converted to `f32` with one rounding; sine and
//! cosine are [`crate::f32math::sincos`].
//!
//! **Error bound** against the exact trajectory at time `t` (s): the rounding of `Δ` (at
//! most half a unit, 2⁻⁶⁵ turn, per microsecond) gives `2π·2⁻⁶⁵·10⁶ t` rad, 1.7e-7 rad at
//! 10⁶ s (11.6 days); the top-32-bit truncation 1.5e-9 rad; the `f32` angle half an ulp
//! of π, 1.2e-7 rad; `sincos` about 1e-7. Each term is therefore within
//! `|A|·(4e-7 + 1.7e-13·t)` of exact (`|Aω|·…` and `|Aω²|·…` for the derivatives), plus
//! the `f32` rounding of the sums; `tests` check 2e-6 for Section 4 out to 10⁶ s.
//!
//! ```
//! use tsmc_core::{PhasedSines, SumOfSines};
//! let exact = SumOfSines::<f64, 2, 2>::section4();
//! let fixed = PhasedSines::<2, 2>::section4();
//! let t_us = 864_000_000_000; // ten days
//! let (a, b) = (exact.evaluate(t_us as f64 * 1e-6), fixed.at(t_us));
//! assert!((a.q[1] - f64::from(b.q[1])).abs() < 2e-6);
//! ```

use nalgebra::SVector;

use crate::reference::{ReferencePoint, SumOfSines};

/// 2⁶⁴ / (2π · 10⁶): phase increment units (2⁻⁶⁴ turn) per microsecond per rad/s.
const UNITS_PER_RAD_PER_US: f64 = 18_446_744_073_709_551_616.0 / (core::f64::consts::TAU * 1e6);
/// 2⁶⁴: units a turn.
const UNITS_PER_TURN: f64 = 18_446_744_073_709_551_616.0;
/// 2π / 2³²: radians per unit of the top 32 bits of the phase.
const RAD_PER_HI_UNIT: f32 = core::f32::consts::TAU / 4_294_967_296.0;

/// The largest `|ω|` (rad/s) whose increment fits: `|Δ| < 2⁶³`.
pub const MAX_OMEGA: f64 = 3.0e6;

/// `θd_i(t) = c_i + Σ_j A_ij sin(ω_ij t + φ_ij)` at whole microseconds `t`, in `f32`,
/// with an exact integer phase (see the module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PhasedSines<const N: usize, const K: usize> {
    /// `c_i` (as `f32` bits, so that the type is `Eq`).
    offset: [u32; N],
    /// `A_ij`, `A_ij ω_ij`, `A_ij ω_ij²` in `f32` (bits).
    gains: [[[u32; 3]; K]; N],
    /// `Δ_ij`: 2⁻⁶⁴ turn a microsecond.
    increment: [[u64; K]; N],
    /// `φ_ij` in 2⁻⁶⁴ turn.
    phase0: [[u64; K]; N],
}

/// `x` rounded to the nearest integer (ties away from zero), for `|x| < 2⁶³`, as `i64`
/// (a `const fn`: `f64::round` is not one).
const fn round_i64(x: f64) -> i64 {
    if x >= 0.0 {
        (x + 0.5) as i64
    } else {
        -((-x + 0.5) as i64)
    }
}

/// `x − floor(x)`, in `[0, 1)`, for `|x| < 2⁶³`.
const fn fract_turn(x: f64) -> f64 {
    let mut k = x as i64; // toward zero
    if (k as f64) > x {
        k -= 1;
    }
    x - k as f64
}

impl<const N: usize, const K: usize> PhasedSines<N, K> {
    /// From `f64` coefficients (row: joint, column: term). `None` if any is not finite
    /// or an `|ω|` is above [`MAX_OMEGA`]. A `const fn`, so that a firmware can hold its
    /// reference as a constant and never compute in `f64` on the target.
    // `get` is not a `const fn`: the indices are bounded by the loops (`i < N`, `j < K`
    // over `[_; N]` and `[_; K]`), so no check can fail and the compiler removes them
    #[allow(clippy::indexing_slicing)]
    pub const fn new(
        offset: [f64; N],
        amplitude: [[f64; K]; N],
        omega: [[f64; K]; N],
        phase: [[f64; K]; N],
    ) -> Option<Self> {
        let mut i = 0;
        while i < N {
            if !offset[i].is_finite() {
                return None;
            }
            let mut j = 0;
            while j < K {
                let (a, w, ph) = (amplitude[i][j], omega[i][j], phase[i][j]);
                if !(a.is_finite() && w.is_finite() && ph.is_finite()) || w.abs() > MAX_OMEGA {
                    return None;
                }
                j += 1;
            }
            i += 1;
        }
        Some(Self::build(offset, amplitude, omega, phase))
    }

    /// [`PhasedSines::new`] for coefficients already checked.
    #[allow(clippy::indexing_slicing)] // as in `new`
    const fn build(
        offset: [f64; N],
        amplitude: [[f64; K]; N],
        omega: [[f64; K]; N],
        phase: [[f64; K]; N],
    ) -> Self {
        let mut out = PhasedSines {
            offset: [0; N],
            gains: [[[0; 3]; K]; N],
            increment: [[0; K]; N],
            phase0: [[0; K]; N],
        };
        let mut i = 0;
        while i < N {
            out.offset[i] = (offset[i] as f32).to_bits();
            let mut j = 0;
            while j < K {
                let (a, w, ph) = (amplitude[i][j], omega[i][j], phase[i][j]);
                // the products in f32, as the f64 path forms them in the scalar
                let (a32, w32) = (a as f32, w as f32);
                let aw = a32 * w32;
                out.gains[i][j] = [a32.to_bits(), aw.to_bits(), (aw * w32).to_bits()];
                out.increment[i][j] = round_i64(w * UNITS_PER_RAD_PER_US) as u64;
                let turns = fract_turn(ph / core::f64::consts::TAU);
                // [0, 1) turn in units (the cast saturates one unit short of a turn for
                // a value that would round up to it: 3e-19 rad)
                out.phase0[i][j] = (turns * UNITS_PER_TURN) as u64;
                j += 1;
            }
            i += 1;
        }
        out
    }

    /// The same trajectory as `s`, or `None` as for [`PhasedSines::new`].
    pub fn from_sines(s: &SumOfSines<f64, N, K>) -> Option<Self> {
        let rows = |m: &nalgebra::SMatrix<f64, N, K>| {
            let mut r = [[0.0; K]; N];
            for (i, row) in r.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x = m[(i, j)];
                }
            }
            r
        };
        let mut offset = [0.0; N];
        for (o, &c) in offset.iter_mut().zip(s.offset.iter()) {
            *o = c;
        }
        Self::new(offset, rows(&s.amplitude), rows(&s.omega), rows(&s.phase))
    }

    /// The raw form, what a wire carries: the offsets, each term's `A`, `Aω`, `Aω²` in
    /// `f32`, its increment `Δ` and initial phase `φ₀` (2⁻⁶⁴ turn).
    #[allow(clippy::type_complexity)]
    pub fn to_raw(&self) -> ([f32; N], [[[f32; 3]; K]; N], [[u64; K]; N], [[u64; K]; N]) {
        (
            self.offset.map(f32::from_bits),
            self.gains.map(|row| row.map(|g| g.map(f32::from_bits))),
            self.increment,
            self.phase0,
        )
    }

    /// From the raw form ([`PhasedSines::to_raw`]), bit for bit; `None` if an offset or
    /// a gain is not finite (every increment and phase is valid: they are angles).
    pub fn from_raw(
        offset: [f32; N],
        gains: [[[f32; 3]; K]; N],
        increment: [[u64; K]; N],
        phase0: [[u64; K]; N],
    ) -> Option<Self> {
        let finite = offset.iter().all(|x| x.is_finite())
            && gains.iter().flatten().flatten().all(|x| x.is_finite());
        finite.then(|| PhasedSines {
            offset: offset.map(f32::to_bits),
            gains: gains.map(|row| row.map(|g| g.map(f32::to_bits))),
            increment,
            phase0,
        })
    }

    /// Position, velocity and acceleration at `time_us` microseconds: `N·K` integer
    /// phases and `f32` `sincos` calls, no `f64`.
    pub fn at(&self, time_us: u64) -> ReferencePoint<f32, N> {
        let mut q = SVector::<f32, N>::zeros();
        let mut qd = SVector::<f32, N>::zeros();
        let mut qdd = SVector::<f32, N>::zeros();
        let rows = self
            .gains
            .iter()
            .zip(self.increment.iter())
            .zip(self.phase0.iter());
        let outs = q.iter_mut().zip(qd.iter_mut()).zip(qdd.iter_mut());
        for (((q_i, qd_i), qdd_i), ((g_row, inc_row), ph_row)) in outs.zip(rows) {
            for ((g, &inc), &ph0) in g_row.iter().zip(inc_row.iter()).zip(ph_row.iter()) {
                let phase = inc.wrapping_mul(time_us).wrapping_add(ph0);
                // the top 32 bits as a signed fraction of a turn: [−π, π)
                let angle = ((phase >> 32) as u32 as i32) as f32 * RAD_PER_HI_UNIT;
                let (s, c) = crate::f32math::sincos(angle);
                let [a, aw, aww] = g.map(f32::from_bits);
                *q_i += a * s;
                *qd_i += aw * c;
                *qdd_i -= aww * s;
            }
        }
        for (q_i, &c) in q.iter_mut().zip(self.offset.iter()) {
            *q_i += f32::from_bits(c);
        }
        ReferencePoint { q, qd, qdd }
    }
}

impl PhasedSines<2, 2> {
    /// [`SumOfSines::section4`] (the same constants). Evaluate it as a `const` on a
    /// target (`const R: PhasedSines<2, 2> = PhasedSines::section4();`), so that its
    /// `f64` arithmetic is done by the compiler.
    pub const fn section4() -> Self {
        let h = -core::f64::consts::FRAC_PI_2;
        // finite and slow: what `new` would check (the test below compares the two)
        Self::build(
            [0.61, 1.1],
            [[0.3, 0.3], [0.5, 0.5]],
            [[0.7, 0.1], [0.9, 0.1]],
            [[h, h], [h, h]],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The constant and the conversion of `SumOfSines::section4` are the same value.
    #[test]
    fn section4_constant_is_the_papers_trajectory() {
        const S4: PhasedSines<2, 2> = PhasedSines::section4();
        assert_eq!(
            Some(S4),
            PhasedSines::from_sines(&SumOfSines::<f64, 2, 2>::section4())
        );
    }

    /// Against the exact `f64` trajectory from the start to 10⁶ s, at times that are
    /// not round (primes of microseconds) and near the end: within the module's bound.
    /// Tolerances: 2e-6 on q, 2e-6 on q̇ and q̈ (|A|, |Aω|, |Aω²| ≤ 1 here; the bound is
    /// 4e-7 + 1.7e-7 at 10⁶ s per term, two terms, plus the f32 sums' rounding of
    /// values up to 2.1: 2.4e-7).
    #[test]
    fn matches_the_exact_trajectory_for_a_million_seconds() {
        let exact = SumOfSines::<f64, 2, 2>::section4();
        let fixed = PhasedSines::<2, 2>::section4();
        let mut worst = [0.0f64; 3];
        let mut t_us: u64 = 0;
        while t_us < 1_000_000_000_000 {
            let (a, b) = (exact.evaluate(t_us as f64 * 1e-6), fixed.at(t_us));
            for i in 0..2 {
                worst[0] = worst[0].max((a.q[i] - f64::from(b.q[i])).abs());
                worst[1] = worst[1].max((a.qd[i] - f64::from(b.qd[i])).abs());
                worst[2] = worst[2].max((a.qdd[i] - f64::from(b.qdd[i])).abs());
            }
            t_us = t_us * 3 / 2 + 999_983;
        }
        assert!(worst.iter().all(|&w| w < 2e-6), "{worst:?}");
    }

    /// The phase wraps exactly: one period of a term later (when the period is a whole
    /// number of microseconds, here ω = 2π rad/s, 10⁶ µs) the point is the same, bit
    /// for bit, at any time.
    #[test]
    fn a_whole_period_later_is_the_same_point() {
        let tau = core::f64::consts::TAU;
        let s = PhasedSines::<1, 1>::new([0.2], [[1.0]], [[tau]], [[0.3]]).unwrap();
        for t in [0u64, 17, 123_456_789, 987_654_321_012] {
            assert_eq!(s.at(t), s.at(t + 1_000_000));
        }
    }

    /// The raw form round-trips bit for bit; a non-finite gain is refused.
    #[test]
    fn raw_form_round_trips() {
        let s = PhasedSines::<2, 2>::section4();
        let (o, g, i, p) = s.to_raw();
        assert_eq!(PhasedSines::from_raw(o, g, i, p), Some(s));
        let mut bad = g;
        bad[1][0][2] = f32::NAN;
        assert_eq!(PhasedSines::from_raw(o, bad, i, p), None);
    }

    /// Coefficients that cannot be represented are refused.
    #[test]
    fn bad_coefficients_are_refused() {
        assert!(PhasedSines::<1, 1>::new([f64::NAN], [[1.0]], [[1.0]], [[0.0]]).is_none());
        assert!(PhasedSines::<1, 1>::new([0.0], [[1.0]], [[4e6]], [[0.0]]).is_none());
        assert!(PhasedSines::<1, 1>::new([0.0], [[1.0]], [[1.0]], [[f64::INFINITY]]).is_none());
        assert!(PhasedSines::<1, 1>::new([0.0], [[1.0]], [[-3.0]], [[-7.0]]).is_some());
    }
}
