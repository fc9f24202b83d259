//! Optimised exciting references: the coefficients of a scenario's Fourier-series
//! reference chosen so that the trajectory excites every parameter of the arm's model,
//! within the scenario's motion limits.
//!
//! **Criterion** (E-optimal design): maximise `λ_min(M)`, the smallest eigenvalue of the
//! information matrix `M = (1/T) ∫₀ᵀ Yᵀ Y dt` of the torque regressor `Y(θd, θ̇d, θ̇d,
//! θ̈d)` of the scenario's model over one period `T` of the reference. With `Γ = g·I`
//! the adaptation's slowest direction moves at a rate proportional to `g λ_min(M)`, so
//! this is the criterion that sets how long `Â → A` takes; the condition number and the
//! log-determinant are reported beside it.
//!
//! **Limits** (the scenario's `[limits]`): `q_min ≤ θd ≤ q_max`, `|θ̇d| ≤ qd_max`,
//! `|θ̈d| ≤ qdd_max`, and the inverse-dynamics torque with the true parameters
//! `|Y(θd, θ̇d, θ̇d, θ̈d) A| ≤ torque_max`. The optimiser samples them on `samples`
//! points a period and keeps the sampled peaks below the limit by the most a smooth
//! function can exceed its samples, `h² sup|f''| / 8` for grid spacing `h` (at an
//! interior maximum `f' = 0`, and the nearest sample is within `h/2`), with `sup|f''|`
//! bounded analytically from the coefficients (`Σ|C| ω²` for `θd`, `Σ|C| ω³` for
//! `θ̇d`, `Σ|C| ω⁴` for `θ̈d`). The torque has no such closed bound: its limit is kept
//! with a 1 % margin and the result is checked on a grid 16 times finer
//! (its peaks in [`Design::peaks`]); a result outside any limit there is an error, not a
//! reference.
//!
//! **Search**: CMA-ES (the `cmaes` crate, seeded: the same inputs give the same
//! reference) over the offset and the two sine and cosine coefficients of every joint,
//! in coordinates scaled to the limits; an infeasible candidate scores its summed
//! relative violation (positive), a feasible one `−λ_min(M)` (at most zero), so every
//! feasible candidate beats every infeasible one. The harmonic numbers and the period
//! are the user's choice.

use nalgebra::{DMatrix, SMatrix, SVector, SymmetricEigen};
use serde::Serialize;
use tsmc_core::{ArmModel, SumOfSines};

use crate::scenario::arm::Arm;
use crate::scenario::{
    Each, Initial, Limits, ReferenceKind, ReferenceSpec, Scenario, ScenarioError,
};

/// What to optimise.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOptions {
    /// The series' period `T` (s).
    pub base_period: f64,
    /// Harmonic numbers: one pair for every joint, or one pair a joint.
    pub harmonics: Vec<[u32; 2]>,
    /// Grid points a period for the criterion and the limits.
    pub samples: usize,
    /// Objective evaluations CMA-ES may spend.
    pub evaluations: usize,
    /// CMA-ES's seed.
    pub seed: u64,
}

impl DesignOptions {
    /// The `tsmc-hil optimise-reference` command that runs these options on the
    /// scenario in `scenario_file` (the shipped Section 4 scenario if `None`).
    pub fn command_line(&self, scenario_file: Option<&std::path::Path>) -> String {
        let scenario =
            scenario_file.map_or(String::new(), |p| format!(" --scenario {}", p.display()));
        let harmonics: String = self
            .harmonics
            .iter()
            .map(|h| format!(" --harmonics {},{}", h[0], h[1]))
            .collect();
        format!(
            "tsmc-hil optimise-reference{scenario}{harmonics} --base-period {} --samples {} \
             --evaluations {} --seed {}",
            self.base_period, self.samples, self.evaluations, self.seed
        )
    }
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            base_period: 10.0,
            harmonics: Vec::new(),
            samples: 1000,
            evaluations: 30_000,
            seed: 1,
        }
    }
}

/// The peaks of a reference over a period, per joint, against the limits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peaks {
    /// Lowest `θd` (rad).
    pub q_min: Vec<f64>,
    /// Highest `θd` (rad).
    pub q_max: Vec<f64>,
    /// Largest `|θ̇d|` (rad/s).
    pub qd: Vec<f64>,
    /// Largest `|θ̈d|` (rad/s²).
    pub qdd: Vec<f64>,
    /// Largest `|τ|` of the inverse dynamics with the true parameters (N m).
    pub torque: Vec<f64>,
}

/// The optimised reference and what it achieves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// The reference (`kind = "fourier"`).
    #[serde(skip)]
    pub reference: ReferenceSpec,
    /// `λ_min(M)` of the optimised reference, `M = (1/T)∫YᵀY dt` over a period.
    pub lambda_min: f64,
    /// `λ_max/λ_min` of the same `M`.
    pub condition: f64,
    /// `ln det M`.
    pub log_det: f64,
    /// `M`'s eigenvalues, ascending.
    pub eigenvalues: Vec<f64>,
    /// `λ_min` of the scenario's own reference over its run (`t0` to `t0 + duration`),
    /// for comparison.
    pub scenario_lambda_min: f64,
    /// See `scenario_lambda_min`.
    pub scenario_condition: f64,
    /// Peaks of the optimised reference sampled on the check grid (16 × `samples` a
    /// period). The optimiser kept the peaks on its own grid plus the `h²/8` bound
    /// within the limits, so position, speed and acceleration are within them at
    /// every instant; the torque is checked here, on the finer grid, without margin.
    pub peaks: Peaks,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// `θd(t₀)`, `θ̇d(t₀)` at the scenario's start time: the optimised scenario starts on
    /// its reference.
    #[serde(skip)]
    pub initial: Initial,
}

impl Design {
    /// The scenario `s` with this reference and initial state, named `name` and
    /// described by `description` (the rest unchanged), validated as a new scenario.
    pub fn apply(
        &self,
        s: &Scenario,
        name: &str,
        description: &str,
    ) -> Result<Scenario, ScenarioError> {
        let mut out = s.clone();
        out.reference = self.reference.clone();
        out.initial = self.initial.clone();
        out.name = name.to_owned();
        out.description = description.to_owned();
        out.with::<&str>(&[])
    }
}

/// Optimises the Fourier coefficients of `s`'s reference (see the module's doc) for
/// `s`'s arm and model, within `s`'s limits.
pub fn optimise(s: &Scenario, o: &DesignOptions) -> Result<Design, ScenarioError> {
    on_arm!(s, { o: &'v DesignOptions = o }, |s, arm: A, N, Q| -> Result<Design, ScenarioError> {
        Problem::<A::Model<f64>, N, Q>::new(s, &arm, o)?.solve()
    })?
}

/// The peaks of `s`'s own reference over `[t0, t0 + duration]` on `points` points, with
/// the `h²/8` bound added (see the module's doc).
pub fn reference_peaks(s: &Scenario, points: usize) -> Result<Peaks, ScenarioError> {
    on_arm!(s, { points: usize = points }, |s, arm: A, N, Q| -> Result<Peaks, ScenarioError> {
        let r = s.reference::<N>()?;
        let (model, a) = (arm.model::<f64>(), arm.parameters());
        Ok(sweep(&r, &model, &a, s.start_time, s.duration, points.max(2), true).0)
    })?
}

/// The scenario's reference against its limits, over its run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LimitCheck {
    /// The peaks (sampled at a tenth of the control period, with the `h²/8` bound).
    pub peaks: Peaks,
    /// Each limit the reference exceeds: `limits.qd_max[0]: 2.31 > 2`; empty when it
    /// keeps them all.
    pub exceeded: Vec<String>,
}

/// Checks `s`'s reference against `s`'s limits over the run; `None` without limits.
pub fn check_limits(s: &Scenario) -> Result<Option<LimitCheck>, ScenarioError> {
    on_arm!(s, {}, |s,
                    _arm: A,
                    N,
                    Q|
     -> Result<Option<LimitCheck>, ScenarioError> {
        let Some(l) = s.limits::<N>()? else {
            return Ok(None);
        };
        let points = ((s.duration / s.period) * 10.0).ceil().clamp(2.0, 1e8) as usize;
        let p = reference_peaks(s, points)?;
        let mut exceeded = Vec::new();
        let mut over = |name: &str, i: usize, peak: f64, limit: f64, above: bool| {
            if (above && peak > limit) || (!above && peak < limit) {
                exceeded.push(format!("limits.{name}[{i}]: {peak:.4} beyond {limit}"));
            }
        };
        for i in 0..N {
            over("q_min", i, p.q_min[i], l.q_min[i], false);
            over("q_max", i, p.q_max[i], l.q_max[i], true);
            over("qd_max", i, p.qd[i], l.qd_max[i], true);
            over("qdd_max", i, p.qdd[i], l.qdd_max[i], true);
            over("torque_max", i, p.torque[i], l.torque_max[i], true);
        }
        Ok(Some(LimitCheck { peaks: p, exceeded }))
    })?
}

/// The design problem for an `N`-joint arm with model `M` of `Q` parameters.
struct Problem<M, const N: usize, const Q: usize> {
    model: M,
    truth: SVector<f64, Q>,
    limits: Limits<N>,
    harmonics: SMatrix<f64, N, 2>,
    omega_f: f64,
    o: DesignOptions,
    t0: f64,
    duration: f64,
    own: SumOfSines<f64, N, 2>,
    /// Parameters among the `Q` slots (a base-set build's inert ones carry none).
    used: usize,
}

/// Coefficients a joint in the search vector: offset, then sine and cosine of each
/// harmonic.
const PER_JOINT: usize = 5;

impl<M: ArmModel<f64, N, Q>, const N: usize, const Q: usize> Problem<M, N, Q> {
    fn new<A: Arm<N, Q, Model<f64> = M>>(
        s: &Scenario,
        arm: &A,
        o: &DesignOptions,
    ) -> Result<Self, ScenarioError> {
        if let crate::scenario::ArmSpec::Urdf(u) = &s.arm {
            if u.parameter_set == crate::scenario::ParameterSet::Full {
                return Err(ScenarioError::field(
                    "arm.parameter_set",
                    "\"full\": ten parameters a body include combinations no motion \
                     identifies, so λ_min(∫YᵀY) is 0 for every reference; optimise on \
                     the base set (arm.parameter_set = \"base\")",
                ));
            }
        }
        let limits = s.limits::<N>()?.ok_or_else(|| {
            ScenarioError::field(
                "limits",
                "optimise-reference needs the scenario's [limits] (q_min, q_max, qd_max, \
                 qdd_max, torque_max)",
            )
        })?;
        if !(o.base_period.is_finite() && o.base_period >= 1e-3 && o.base_period <= 1e6) {
            return Err(ScenarioError::value(
                "base_period",
                o.base_period,
                "s",
                "must be in [0.001, 1e6]",
            ));
        }
        if o.samples < 16 || o.samples > 1_000_000 {
            return Err(ScenarioError::value(
                "samples",
                o.samples as f64,
                "-",
                "must be a whole number in [16, 1e6]",
            ));
        }
        if o.evaluations < 100 {
            return Err(ScenarioError::value(
                "evaluations",
                o.evaluations as f64,
                "-",
                "must be a whole number ≥ 100",
            ));
        }
        let harmonics: SMatrix<f64, N, 2> = match o.harmonics.len() {
            0 => SMatrix::from_fn(|i, j| (1 + i + 2 * j) as f64),
            1 => SMatrix::from_fn(|_, j| f64::from(o.harmonics[0][j])),
            n if n == N => SMatrix::from_fn(|i, j| f64::from(o.harmonics[i][j])),
            n => {
                return Err(ScenarioError::field(
                    "harmonics",
                    format!("one pair for every joint or one a joint ({N}), {n} given"),
                ))
            }
        };
        if let Some((i, n)) = harmonics
            .iter()
            .enumerate()
            .find(|(_, n): &(usize, &f64)| !(1.0..=1e4).contains(*n))
        {
            return Err(ScenarioError::value(
                &format!("harmonics[{}]", i % N),
                *n,
                "-",
                "must be a whole number in [1, 10000]",
            ));
        }
        Ok(Problem {
            model: arm.model::<f64>(),
            truth: arm.parameters(),
            limits,
            harmonics,
            omega_f: 2.0 * core::f64::consts::PI / o.base_period,
            o: o.clone(),
            t0: s.start_time,
            duration: s.duration,
            own: s.reference::<N>()?,
            used: arm.used_parameters(),
        })
    }

    /// Half the position range, the largest coefficient a single term may have there,
    /// and the position range's middle, joint `i`.
    fn scales(&self, i: usize) -> (f64, f64, f64) {
        let l = &self.limits;
        let half = 0.5 * (l.q_max[i] - l.q_min[i]);
        let mid = 0.5 * (l.q_max[i] + l.q_min[i]);
        let w = self.harmonics.row(i).max() * self.omega_f;
        let c = half.min(l.qd_max[i] / w).min(l.qdd_max[i] / (w * w));
        (half, c, mid)
    }

    /// The reference of search vector `x` (scaled coordinates) as sines.
    fn sines(&self, x: &[f64]) -> (SVector<f64, N>, SMatrix<f64, N, 2>, SMatrix<f64, N, 2>) {
        let mut offset = SVector::<f64, N>::zeros();
        let mut a = SMatrix::<f64, N, 2>::zeros();
        let mut b = SMatrix::<f64, N, 2>::zeros();
        for i in 0..N {
            let (half, c, mid) = self.scales(i);
            let v = |k: usize| x.get(PER_JOINT * i + k).copied().unwrap_or(0.0);
            offset[i] = mid + half * v(0);
            for j in 0..2 {
                a[(i, j)] = c * v(1 + 2 * j);
                b[(i, j)] = c * v(2 + 2 * j);
            }
        }
        (offset, a, b)
    }

    fn to_reference(
        &self,
        offset: &SVector<f64, N>,
        a: &SMatrix<f64, N, 2>,
        b: &SMatrix<f64, N, 2>,
    ) -> SumOfSines<f64, N, 2> {
        crate::scenario::fourier_sines(*offset, &self.harmonics, a, b, self.omega_f)
    }

    /// The objective of `x` (see the module's doc).
    fn objective(&self, x: &[f64]) -> f64 {
        let (offset, a, b) = self.sines(x);
        let r = self.to_reference(&offset, &a, &b);
        let (p, m) = sweep(
            &r,
            &self.model,
            &self.truth,
            0.0,
            self.o.base_period,
            self.o.samples,
            true,
        );
        let violation = self.violation(&p, 0.01);
        if violation > 0.0 {
            return violation;
        }
        let lambda = sorted_eigenvalues(m, self.used)
            .first()
            .copied()
            .unwrap_or(f64::NAN);
        if lambda.is_finite() {
            -lambda
        } else {
            f64::MAX
        }
    }

    /// Summed relative violation of the limits (0 when within); the torque limit is
    /// shrunk by `torque_margin` (relative).
    fn violation(&self, p: &Peaks, torque_margin: f64) -> f64 {
        let l = &self.limits;
        let mut v = 0.0;
        for i in 0..N {
            let range = l.q_max[i] - l.q_min[i];
            v += (l.q_min[i] - p.q_min[i]).max(0.0) / range;
            v += (p.q_max[i] - l.q_max[i]).max(0.0) / range;
            v += (p.qd[i] / l.qd_max[i] - 1.0).max(0.0);
            v += (p.qdd[i] / l.qdd_max[i] - 1.0).max(0.0);
            v += (p.torque[i] / (l.torque_max[i] * (1.0 - torque_margin)) - 1.0).max(0.0);
        }
        if v.is_nan() {
            f64::MAX
        } else {
            v
        }
    }

    fn solve(self) -> Result<Design, ScenarioError> {
        // start: mid-range, each coefficient a fifth of its single-term limit
        let x0: Vec<f64> = (0..N * PER_JOINT)
            .map(|k| if k % PER_JOINT == 0 { 0.0 } else { 0.2 })
            .collect();
        let mut cma = cmaes::CMAESOptions::new(x0, 0.3)
            .max_function_evals(self.o.evaluations)
            .seed(self.o.seed)
            .tol_fun(1e-12)
            .build(|x: &cmaes::DVector<f64>| self.objective(x.as_slice()))
            .map_err(|e| ScenarioError::new(format!("optimise-reference: {e:?}")))?;
        let result = cma.run();
        let spent = cma.function_evals();
        let best = result
            .overall_best
            .ok_or_else(|| ScenarioError::new("optimise-reference: CMA-ES found no point"))?;
        if best.value > 0.0 {
            return Err(ScenarioError::field(
                "limits",
                format!(
                    "no reference with harmonics {:?} of base period {} s found within the \
                     limits after {} evaluations (best summed relative violation {:.3e}): \
                     widen the limits, lower the harmonics or lengthen the period",
                    self.harmonics
                        .row_iter()
                        .map(|r| [r[0], r[1]])
                        .collect::<Vec<_>>(),
                    self.o.base_period,
                    spent,
                    best.value
                ),
            ));
        }
        let (offset, a, b) = self.sines(best.point.as_slice());
        let r = self.to_reference(&offset, &a, &b);
        let design = self.check(&r, &offset, &a, &b, spent)?;
        Ok(design)
    }

    /// The design of reference `r` (coefficients `offset`, `a`, `b`), its limits checked
    /// on a grid 16 times finer than the optimiser's (sampled values: the optimiser's
    /// grid with the `h²/8` bound is the guarantee between points), the torque without
    /// its margin.
    fn check(
        &self,
        r: &SumOfSines<f64, N, 2>,
        offset: &SVector<f64, N>,
        a: &SMatrix<f64, N, 2>,
        b: &SMatrix<f64, N, 2>,
        evaluations: usize,
    ) -> Result<Design, ScenarioError> {
        let t = self.o.base_period;
        let fine = 16 * self.o.samples;
        let (p, m) = sweep(r, &self.model, &self.truth, 0.0, t, fine, false);
        let v = self.violation(&p, 0.0);
        if v > 0.0 {
            return Err(ScenarioError::field(
                "limits",
                format!(
                    "the optimised reference leaves the limits on the check grid ({fine} \
                     points a period; summed relative violation {v:.3e}): raise samples"
                ),
            ));
        }
        let e = sorted_eigenvalues(m, self.used);
        // the scenario's own reference over its run (it need not be periodic), on the
        // same grid spacing
        let points = ((self.duration / t) * fine as f64).ceil().max(2.0) as usize;
        let (_, own) = sweep(
            &self.own,
            &self.model,
            &self.truth,
            self.t0,
            self.duration,
            points,
            false,
        );
        let own = sorted_eigenvalues(own, self.used);
        let lo = |e: &[f64]| e.first().copied().unwrap_or(0.0);
        let hi = |e: &[f64]| e.last().copied().unwrap_or(0.0);
        let start = r.evaluate(self.t0);
        let rows = |m: &SMatrix<f64, N, 2>| m.row_iter().map(|r| [r[0], r[1]]).collect();
        Ok(Design {
            reference: ReferenceSpec {
                kind: ReferenceKind::Fourier,
                offset: Each::List(offset.iter().copied().collect()),
                amplitude: Vec::new(),
                omega: Vec::new(),
                phase: Vec::new(),
                base_period: Some(t),
                harmonics: self
                    .harmonics
                    .row_iter()
                    .map(|r| [r[0] as u32, r[1] as u32])
                    .collect(),
                sine: rows(a),
                cosine: rows(b),
            },
            lambda_min: lo(&e),
            condition: hi(&e) / lo(&e),
            log_det: e.iter().map(|x| x.ln()).sum(),
            scenario_lambda_min: lo(&own),
            scenario_condition: hi(&own) / lo(&own),
            eigenvalues: e,
            peaks: p,
            evaluations,
            initial: Initial {
                q: Each::List(start.q.iter().copied().collect()),
                qd: Each::List(start.qd.iter().copied().collect()),
            },
        })
    }
}

/// The eigenvalues of `m`'s leading `used × used` block (the parameters; a base-set
/// build's inert slots would add zeros), ascending.
fn sorted_eigenvalues<const Q: usize>(m: SMatrix<f64, Q, Q>, used: usize) -> Vec<f64> {
    let u = used.min(Q);
    let d = DMatrix::from_fn(u, u, |i, j| m[(i, j)]);
    let mut e: Vec<f64> = SymmetricEigen::new(d).eigenvalues.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    e
}

/// The peaks of `r` over `[t0, t0 + span)` on `points` points (with `bounded`, the
/// `h²/8` bound added to position, speed and acceleration: then no value between the
/// points exceeds them) and the information matrix `(1/span) ∫YᵀY dt`
/// over the same points (rectangle rule, exact to rounding for a periodic integrand over
/// whole periods).
fn sweep<M: ArmModel<f64, N, Q>, const N: usize, const Q: usize>(
    r: &SumOfSines<f64, N, 2>,
    model: &M,
    truth: &SVector<f64, Q>,
    t0: f64,
    span: f64,
    points: usize,
    bounded: bool,
) -> (Peaks, SMatrix<f64, Q, Q>) {
    let h = span / points as f64;
    let mut m = SMatrix::<f64, Q, Q>::zeros();
    let mut lo = SVector::<f64, N>::repeat(f64::INFINITY);
    let mut hi = SVector::<f64, N>::repeat(f64::NEG_INFINITY);
    let mut qd = SVector::<f64, N>::zeros();
    let mut qdd = SVector::<f64, N>::zeros();
    let mut torque = SVector::<f64, N>::zeros();
    for k in 0..points {
        let p = r.evaluate(t0 + k as f64 * h);
        let y = model.torque_regressor(&p.q, &p.qd, &p.qd, &p.qdd);
        m += y.transpose() * y;
        let tau = y * truth;
        lo = lo.inf(&p.q);
        hi = hi.sup(&p.q);
        qd = qd.sup(&p.qd.abs());
        qdd = qdd.sup(&p.qdd.abs());
        torque = torque.sup(&tau.abs());
    }
    // sup|f''| from the coefficients: Σ|C| ω^(2+d) for derivative d
    let bound = |i: usize, d: i32| -> f64 {
        (0..2)
            .map(|j| r.amplitude[(i, j)].abs() * r.omega[(i, j)].abs().powi(2 + d))
            .sum::<f64>()
            * h
            * h
            / 8.0
            * if bounded { 1.0 } else { 0.0 }
    };
    let list = |v: SVector<f64, N>| v.iter().copied().collect::<Vec<f64>>();
    let peaks = Peaks {
        q_min: (0..N).map(|i| lo[i] - bound(i, 0)).collect(),
        q_max: (0..N).map(|i| hi[i] + bound(i, 0)).collect(),
        qd: (0..N).map(|i| qd[i] + bound(i, 1)).collect(),
        qdd: (0..N).map(|i| qdd[i] + bound(i, 2)).collect(),
        torque: list(torque),
    };
    (peaks, m / points as f64)
}
