//! The numbers a reader needs to judge a run, accumulated while it runs.

use nalgebra::{SMatrix, SVector};
use serde::Serialize;

use crate::link::Diagnostics;

/// Where the per-joint metrics start and what they count: one definition, used by the
/// metrics, the tables' labels ([`label`]) and the sweep. The JSON names of the fields
/// (`max_abs_error_after_1s`, `rms_error_after_5s`, `settle_time_1e3`, ...) spell these
/// values (a test keeps them in step).
pub const PEAK_FROM: f64 = 1.0;
/// RMS error and the near-zero share are over `t ≥` this (s): past the transient.
pub const STEADY_FROM: f64 = 5.0;
/// `|e|` below this counts as at zero (rad).
pub const NEAR_ZERO: f64 = 1e-5;
/// The settle times: `|e|` below each for good after (rad).
pub const SETTLE: [f64; 2] = [1e-3, 1e-4];

/// The labels of the per-joint metrics in the tables, from the constants above.
pub mod label {
    use super::{NEAR_ZERO, PEAK_FROM, SETTLE, STEADY_FROM};

    /// `max |e|, t ≥ 1 s`.
    pub fn peak() -> String {
        format!("max |e|, t ≥ {PEAK_FROM} s")
    }
    /// `RMS e, t ≥ 5 s`.
    pub fn rms() -> String {
        format!("RMS e, t ≥ {STEADY_FROM} s")
    }
    /// `share of t ≥ 5 s with |e| < 1e-5`.
    pub fn near_zero() -> String {
        format!("share of t ≥ {STEADY_FROM} s with |e| < {NEAR_ZERO:e}")
    }
    /// `|e| < 1e-3 for good after` (`which` 0) or `1e-4` (1).
    pub fn settle(which: usize) -> String {
        format!("|e| < {:e} for good after", SETTLE[which])
    }
}

/// Tracking and effort figures of one joint. A figure over a window that holds no
/// sample (a run shorter than 5 s has no "RMS after 5 s"), or over a window in which a
/// value was not finite (a diverged run), is `None` (`null` in `summary.json`, "n/a" in
/// the table): never a 0 that reads as perfect tracking.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct JointMetrics {
    /// `max |e|` over `t ≥ 1 s` (rad) ([`PEAK_FROM`]).
    pub max_abs_error_after_1s: Option<f64>,
    /// RMS of `e` over `t ≥ 5 s` (rad).
    pub rms_error_after_5s: Option<f64>,
    /// Fraction of samples with `t ≥ 5 s` at which `|e| < 1e-5` rad: how much of the time
    /// the error sits at (numerical) zero, which finite-time convergence predicts and
    /// an asymptotic law does not.
    pub near_zero_fraction_after_5s: Option<f64>,
    /// The time after which `|e| < 1e-3` for good (s); `null` if it never settles.
    pub settle_time_1e3: Option<f64>,
    /// The time after which `|e| < 1e-4` for good (s); `null` if it never settles.
    pub settle_time_1e4: Option<f64>,
    /// `max |τ|` (N m).
    pub max_abs_torque: Option<f64>,
    /// `Σ |τ_k − τ_(k−1)|` (N m), a chattering index.
    pub torque_total_variation: Option<f64>,
    /// Fraction of samples at which the sliding condition `|(YÃ − D)_i| ≤ ρ_i` held;
    /// `null` where the link carried no diagnostics (serial links).
    pub sliding_condition_fraction: Option<f64>,
    /// Fraction of samples at which the singularity guard acted (`null` without
    /// diagnostics).
    pub guard_fraction: Option<f64>,
}

pub use super::excitation::{Excitation, Snapshot};

/// Streaming accumulator of [`JointMetrics`] and [`Excitation`].
#[derive(Debug, Clone)]
pub struct Metrics<const N: usize, const Q: usize> {
    period: f64,
    rho: SVector<f64, N>,
    samples: usize,
    n1: usize,
    bad_e1: [bool; N],
    bad_e5: [bool; N],
    bad_tau: [bool; N],
    max_e1: SVector<f64, N>,
    sq_e5: SVector<f64, N>,
    n5: usize,
    near_zero5: [usize; N],
    last_above_1e3: [Option<f64>; N],
    last_above_1e4: [Option<f64>; N],
    last_e: SVector<f64, N>,
    max_tau: SVector<f64, N>,
    tv_tau: SVector<f64, N>,
    prev_tau: Option<SVector<f64, N>>,
    sliding_ok: [usize; N],
    diag_samples: usize,
    guarded: usize,
    ww: SMatrix<f64, Q, Q>,
    yy: SMatrix<f64, Q, Q>,
    /// Samples whose regressors are in `ww` and `yy`.
    regressor_samples: usize,
    /// A [`Snapshot`] of the eigenvalues every this many regressor samples (0: none).
    snapshot_every: usize,
    growth: Vec<Snapshot>,
    max_abs_ef: f64,
    non_finite: usize,
}

impl<const N: usize, const Q: usize> Metrics<N, Q> {
    /// An empty accumulator for a run at `period` with switching gains `rho`.
    pub fn new(period: f64, rho: SVector<f64, N>) -> Self {
        Metrics {
            period,
            rho,
            samples: 0,
            n1: 0,
            bad_e1: [false; N],
            bad_e5: [false; N],
            bad_tau: [false; N],
            max_e1: SVector::zeros(),
            sq_e5: SVector::zeros(),
            n5: 0,
            near_zero5: [0; N],
            last_above_1e3: [None; N],
            last_above_1e4: [None; N],
            last_e: SVector::zeros(),
            max_tau: SVector::zeros(),
            tv_tau: SVector::zeros(),
            prev_tau: None,
            sliding_ok: [0; N],
            diag_samples: 0,
            guarded: 0,
            ww: SMatrix::zeros(),
            yy: SMatrix::zeros(),
            regressor_samples: 0,
            snapshot_every: 0,
            growth: Vec::new(),
            max_abs_ef: 0.0,
            non_finite: 0,
        }
    }

    /// One period: time, tracking error, the torque commanded, the controller's
    /// diagnostics, and the torque the plant truly needed at `(Θ̇r, Θ̈r)`:
    /// `M Θ̈r + C Θ̇r + G + F + D` with everything the controller does not model.
    pub fn observe(
        &mut self,
        t: f64,
        e: &SVector<f64, N>,
        tau: &SVector<f64, N>,
        diag: Option<&Diagnostics<N, Q>>,
        required: Option<&SVector<f64, N>>,
    ) {
        self.samples += 1;
        if !(e.iter().chain(tau.iter()).all(|x| x.is_finite())) {
            self.non_finite += 1;
        }
        if t >= PEAK_FROM {
            self.n1 += 1;
        }
        for i in 0..N {
            let a = e[i].abs();
            // a non-finite error is above every threshold (`NaN >= x` is false)
            let above = |thr: f64| a >= thr || a.is_nan();
            if t >= PEAK_FROM {
                self.bad_e1[i] |= !a.is_finite();
                self.max_e1[i] = self.max_e1[i].max(a);
            }
            if above(SETTLE[0]) {
                self.last_above_1e3[i] = Some(t);
            }
            if above(SETTLE[1]) {
                self.last_above_1e4[i] = Some(t);
            }
            self.bad_tau[i] |= !tau[i].is_finite();
            self.max_tau[i] = self.max_tau[i].max(tau[i].abs());
        }
        if t >= STEADY_FROM {
            self.sq_e5 += e.component_mul(e);
            self.n5 += 1;
            for i in 0..N {
                self.bad_e5[i] |= !e[i].is_finite();
                if e[i].abs() < NEAR_ZERO {
                    self.near_zero5[i] += 1;
                }
            }
        }
        if let Some(p) = self.prev_tau {
            self.tv_tau += (tau - p).abs();
        }
        self.prev_tau = Some(*tau);
        self.last_e = *e;
        if let Some(d) = diag {
            if d.guarded {
                self.guarded += 1;
            }
            self.ww += d.w * d.w.transpose() * self.period;
            self.yy += d.regressor.transpose() * d.regressor * self.period;
            self.regressor_samples += 1;
            if self.snapshot_every > 0 && self.regressor_samples.is_multiple_of(self.snapshot_every)
            {
                let t = self.regressor_samples as f64 * self.period;
                self.growth.push(Snapshot {
                    t,
                    ww: self.ww.as_slice().to_vec(),
                    yy: self.yy.as_slice().to_vec(),
                });
            }
            self.max_abs_ef = self.max_abs_ef.max(d.e_f.abs());
            if let Some(req) = required {
                self.diag_samples += 1;
                // YÃ − D = YÂ − (YA + D) = equivalent − required
                let mismatch = d.equivalent - req;
                for i in 0..N {
                    if mismatch[i].abs() <= self.rho[i] {
                        self.sliding_ok[i] += 1;
                    }
                }
            }
        }
    }

    /// A prediction error reported by telemetry (a link without full diagnostics).
    pub fn observe_prediction_error(&mut self, e_f: f64) {
        self.max_abs_ef = self.max_abs_ef.max(e_f.abs());
    }

    /// Samples seen.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Samples with a non-finite error or torque.
    pub fn non_finite(&self) -> usize {
        self.non_finite
    }

    /// `max |e_f|` over the run.
    pub fn max_abs_ef(&self) -> f64 {
        self.max_abs_ef
    }

    /// The per-joint figures.
    pub fn joints(&self) -> Vec<JointMetrics> {
        let n = self.samples.max(1) as f64;
        let settle = |last: Option<f64>, i: usize, thr: f64| match last {
            _ if self.samples == 0 => None,
            None => Some(0.0),
            Some(_) if self.last_e[i].abs() >= thr || self.last_e[i].is_nan() => None,
            Some(t) => Some(t + self.period),
        };
        let n5 = self.n5 as f64;
        (0..N)
            .map(|i| JointMetrics {
                max_abs_error_after_1s: (self.n1 > 0 && !self.bad_e1[i]).then(|| self.max_e1[i]),
                rms_error_after_5s: (self.n5 > 0 && !self.bad_e5[i])
                    .then(|| (self.sq_e5[i] / n5).sqrt()),
                near_zero_fraction_after_5s: (self.n5 > 0 && !self.bad_e5[i])
                    .then(|| self.near_zero5[i] as f64 / n5),
                settle_time_1e3: settle(self.last_above_1e3[i], i, 1e-3),
                settle_time_1e4: settle(self.last_above_1e4[i], i, 1e-4),
                max_abs_torque: (self.samples > 0 && !self.bad_tau[i]).then(|| self.max_tau[i]),
                torque_total_variation: (self.samples > 0 && !self.bad_tau[i])
                    .then(|| self.tv_tau[i]),
                sliding_condition_fraction: (self.diag_samples > 0)
                    .then(|| self.sliding_ok[i] as f64 / self.diag_samples as f64),
                guard_fraction: (self.diag_samples > 0).then(|| self.guarded as f64 / n),
            })
            .collect()
    }

    /// Takes a [`Snapshot`] of the excitation eigenvalues about 100 times over a run of
    /// `steps` periods (for [`Excitation::growth`]).
    pub fn with_snapshots(mut self, steps: usize) -> Self {
        self.snapshot_every = steps.div_ceil(100).max(1);
        self
    }

    /// The excitation report ([`Excitation::analyse`]) for adaptation gains
    /// `adaptation` (`Γ`'s diagonal) and `gamma`; empty where the link carried no
    /// regressors.
    ///
    /// Only the first `used` parameters are analysed: a base-set build's inert slots
    /// (zero regressor columns, `tsmc_core::base`) would only add zero eigenvalues.
    pub fn excitation(&self, adaptation: &SVector<f64, Q>, gamma: f64, used: usize) -> Excitation {
        let u = used.min(Q);
        let block = |m: &nalgebra::SMatrix<f64, Q, Q>| {
            m.view((0, 0), (u, u)).iter().copied().collect::<Vec<f64>>()
        };
        let mut x = Excitation::analyse(
            &block(&self.ww),
            &block(&self.yy),
            self.regressor_samples as f64 * self.period,
            adaptation.as_slice().get(..u).unwrap_or(&[]),
            gamma,
        );
        if x.yy_rank.is_some() {
            x.growth.clone_from(&self.growth);
        }
        x
    }
}

/// `x` formatted by `f`, or `n/a` where there is no figure.
pub fn or_na(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map_or_else(|| "n/a".to_owned(), f)
}

/// The largest of per-joint figures; `NaN` when any is missing (a run that lost the
/// arm has no worst error, and NaN sorts it last, never first).
pub fn worst(v: impl IntoIterator<Item = Option<f64>>) -> f64 {
    let mut w = f64::NEG_INFINITY;
    let mut any = false;
    for x in v {
        match x {
            Some(x) if !x.is_nan() => w = w.max(x),
            _ => return f64::NAN,
        }
        any = true;
    }
    if any {
        w
    } else {
        f64::NAN
    }
}

/// `‖Â − A‖₂`.
pub fn parameter_error<const Q: usize>(a_hat: &SVector<f64, Q>, a: &SVector<f64, Q>) -> f64 {
    (a_hat - a).norm()
}

#[cfg(test)]
mod names {
    use super::*;

    /// The JSON field names spell the windows and thresholds: a change of a constant
    /// must rename its field.
    #[test]
    fn field_names_spell_the_constants() {
        let j = serde_json::to_value(JointMetrics::default()).unwrap_or_default();
        let keys: Vec<&str> = j
            .as_object()
            .map_or(vec![], |o| o.keys().map(String::as_str).collect());
        for name in [
            format!("max_abs_error_after_{PEAK_FROM}s"),
            format!("rms_error_after_{STEADY_FROM}s"),
            format!("near_zero_fraction_after_{STEADY_FROM}s"),
            format!("settle_time_{:e}", SETTLE[0]).replace("e-", "e"),
            format!("settle_time_{:e}", SETTLE[1]).replace("e-", "e"),
        ] {
            assert!(keys.contains(&name.as_str()), "{name} not in {keys:?}");
        }
        assert_eq!(label::peak(), "max |e|, t ≥ 1 s");
        assert_eq!(label::near_zero(), "share of t ≥ 5 s with |e| < 1e-5");
    }
}
