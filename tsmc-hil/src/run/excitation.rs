//! How well a run excites the parameters: the information matrices `∫ W Wᵀ dt` (the
//! energy-based prediction error's regressor) and `∫ Yᵀ Y dt` (the torque regressor's),
//! their spectra and conditioning, the parameter combinations they do not see, and how
//! fast the composite term would adapt along each direction.
//!
//! The estimates can only converge along directions the trajectory excites: `Ã` in the
//! null space of `∫ Yᵀ Y dt` changes no torque along the whole run (unidentifiable from
//! this trajectory, whatever the law), and a small eigenvalue of `∫ W Wᵀ dt` is a slow
//! direction of the prediction-error adaptation.

use nalgebra::{DMatrix, SymmetricEigen};
use serde::Serialize;

/// Eigenvalues below `RANK_TOLERANCE · λ_max` count as zero. The matrices are sums of
/// one product a period, each rounded to about one unit in 2⁵³ of the largest entries;
/// over 10⁶ periods that bounds the accumulated rounding by about 1e-10 of `λ_max`
/// (10⁶ · 1.1e-16), so smaller eigenvalues cannot be told from zero. An f32
/// controller's regressors are rounded to 6e-8 before they are summed: a structurally
/// zero combination then leaves ≈ (6e-8)² ≈ 4e-15 of `λ_max`, also below. A trajectory
/// that excites a direction at all puts it far above (the paper's run: 4e-5).
pub const RANK_TOLERANCE: f64 = 1e-10;

/// One direction of the parameter space: an eigenvector of an information matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Direction {
    /// Its eigenvalue (the excitation along it, in the matrix's units).
    pub eigenvalue: f64,
    /// The unit vector, signed so that its largest component is positive.
    pub vector: Vec<f64>,
    /// The vector as a combination of the parameters (`a1`, `a2`, …), components below
    /// 1 % of the largest left out: `0.816 a1 + 0.408 a2 − 0.408 a3`.
    pub combination: String,
}

/// Excitation of the run. Empty (no eigenvalues, no ranks) where the link carried no
/// regressors (serial links, the firmware).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Excitation {
    /// Eigenvalues of `∫ W Wᵀ dt` (J² s), ascending.
    pub ww_eigenvalues: Vec<f64>,
    /// Eigenvalues of `∫ Yᵀ Y dt`, ascending.
    pub yy_eigenvalues: Vec<f64>,
    /// `λ_max/λ_min` of `∫ W Wᵀ dt`; `null` when it is rank deficient.
    pub ww_condition: Option<f64>,
    /// `λ_max/λ_min` of `∫ Yᵀ Y dt`; `null` when it is rank deficient.
    pub yy_condition: Option<f64>,
    /// Numerical rank of `∫ W Wᵀ dt` (eigenvalues above [`RANK_TOLERANCE`] · `λ_max`).
    pub ww_rank: Option<usize>,
    /// Numerical rank of `∫ Yᵀ Y dt`: the number of parameter combinations the
    /// trajectory identifies.
    pub yy_rank: Option<usize>,
    /// The least excited direction of `∫ W Wᵀ dt`.
    pub ww_weakest: Option<Direction>,
    /// The least excited direction of `∫ Yᵀ Y dt`.
    pub yy_weakest: Option<Direction>,
    /// A basis of the null space of `∫ Yᵀ Y dt`: combinations that change no torque
    /// anywhere along the run, so no law can identify them from this trajectory.
    pub unidentifiable: Vec<Direction>,
    /// Per parameter: `1/(γ Γ_ii M_ii)` with `M = ∫ W Wᵀ dt / T`, the time constant of
    /// the prediction-error term alone, linearised (`r = 1`) and with the other
    /// parameters at their true values (s); `null` where that term does not act.
    pub composite_time_constants_s: Vec<Option<f64>>,
    /// `1/μ_min` with `μ` the eigenvalues of `γ Γ^½ M Γ^½`: the slowest direction of
    /// the same linearised term (s); `null` when some direction is not adapted at all.
    pub slowest_composite_time_constant_s: Option<f64>,
    /// The matrices as they grew during the run (about 100 snapshots); not in
    /// `summary.json` (`tsmc-hil excitation` writes their eigenvalues to
    /// `excitation.json` and draws them in `excitation.png`).
    #[serde(skip)]
    pub growth: Vec<Snapshot>,
}

/// Both information matrices at one time of a run (their eigenvalues are worked out
/// only when asked: [`Snapshot::eigenvalues`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Snapshot {
    /// Time since the run's start (s).
    pub t: f64,
    /// `∫ W Wᵀ dt` up to `t`, column-major.
    pub ww: Vec<f64>,
    /// `∫ Yᵀ Y dt` up to `t`, column-major.
    pub yy: Vec<f64>,
}

/// A [`Snapshot`]'s eigenvalues.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Time since the run's start (s).
    pub t: f64,
    /// Eigenvalues of `∫ W Wᵀ dt` up to `t`, ascending.
    pub ww_eigenvalues: Vec<f64>,
    /// Eigenvalues of `∫ Yᵀ Y dt` up to `t`, ascending.
    pub yy_eigenvalues: Vec<f64>,
}

impl Snapshot {
    /// The eigenvalues of both matrices.
    pub fn eigenvalues(&self) -> Spectrum {
        let q = (self.yy.len() as f64).sqrt() as usize;
        let values = |m: &[f64]| eigen(q, m).into_iter().map(|p| p.0).collect();
        Spectrum {
            t: self.t,
            ww_eigenvalues: values(&self.ww),
            yy_eigenvalues: values(&self.yy),
        }
    }
}

/// The eigen-decomposition of a symmetric `q × q` matrix (column-major), eigenvalues
/// ascending with their eigenvectors.
fn eigen(q: usize, m: &[f64]) -> Vec<(f64, Vec<f64>)> {
    let d = DMatrix::from_column_slice(q, q, m);
    let e = SymmetricEigen::new(d);
    let mut pairs: Vec<(f64, Vec<f64>)> = (0..q)
        .map(|k| {
            (
                e.eigenvalues[k],
                e.eigenvectors.column(k).iter().copied().collect(),
            )
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs
}

impl Direction {
    /// The direction of `vector` (any norm and sign) with its eigenvalue.
    pub fn new(eigenvalue: f64, vector: &[f64]) -> Direction {
        Direction::named(eigenvalue, vector, &[])
    }

    /// [`Direction::new`] with the parameters' names (`panda_link2.mcx`) in the
    /// combination; `a1`, `a2`, … where `names` has none.
    pub fn named(eigenvalue: f64, vector: &[f64], names: &[String]) -> Direction {
        let norm = vector.iter().map(|x| x * x).sum::<f64>().sqrt();
        let big = vector
            .iter()
            .copied()
            .fold(0.0_f64, |m, x| if x.abs() > m.abs() { x } else { m });
        let scale = if norm > 0.0 { big.signum() / norm } else { 0.0 };
        let vector: Vec<f64> = vector.iter().map(|x| x * scale).collect();
        let largest = vector.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let mut combination = String::new();
        for (i, &c) in vector.iter().enumerate() {
            if c.abs() < 0.01 * largest {
                continue;
            }
            let sign = if c < 0.0 { "−" } else { "+" };
            if combination.is_empty() {
                if c < 0.0 {
                    combination.push('−');
                }
            } else {
                combination.push_str(&format!(" {sign} "));
            }
            match names.get(i) {
                Some(n) => combination.push_str(&format!("{:.3} {n}", c.abs())),
                None => combination.push_str(&format!("{:.3} a{}", c.abs(), i + 1)),
            }
        }
        Direction {
            eigenvalue,
            vector,
            combination,
        }
    }
}

impl Excitation {
    /// The combinations written with the parameters' names.
    pub fn rename(&mut self, names: &[String]) {
        let re = |d: &mut Direction| *d = Direction::named(d.eigenvalue, &d.vector, names);
        self.ww_weakest.iter_mut().for_each(re);
        self.yy_weakest.iter_mut().for_each(re);
        self.unidentifiable.iter_mut().for_each(re);
    }

    /// The analysis of `ww = ∫ W Wᵀ dt` and `yy = ∫ Yᵀ Y dt` (column-major, `q × q`)
    /// accumulated over `time` seconds, for adaptation gains `adaptation` (`Γ`'s
    /// diagonal) and `gamma` (`γ`). All-zero matrices (no regressors carried) give the
    /// empty report.
    pub fn analyse(
        ww: &[f64],
        yy: &[f64],
        time: f64,
        adaptation: &[f64],
        gamma: f64,
    ) -> Excitation {
        let q = adaptation.len();
        if ww.iter().chain(yy).all(|&x| x == 0.0) || ww.len() != q * q || yy.len() != q * q {
            return Excitation::default();
        }
        let (ew, ey) = (eigen(q, ww), eigen(q, yy));
        let values = |e: &[(f64, Vec<f64>)]| e.iter().map(|p| p.0).collect::<Vec<f64>>();
        let rank = |e: &[(f64, Vec<f64>)]| {
            let max = e.last().map_or(0.0, |p| p.0);
            e.iter().filter(|p| p.0 > RANK_TOLERANCE * max).count()
        };
        let (rw, ry) = (rank(&ew), rank(&ey));
        let condition =
            |e: &[(f64, Vec<f64>)], r: usize| (r == q && q > 0).then(|| e[q - 1].0 / e[0].0);
        let weakest = |e: &[(f64, Vec<f64>)]| e.first().map(|p| Direction::new(p.0, &p.1));
        let unidentifiable = ey[..q - ry]
            .iter()
            .map(|p| Direction::new(p.0, &p.1))
            .collect();
        // the prediction-error term, linearised: dÃ/dt = −γ Γ M Ã, M = ww / time
        let m = |i: usize, j: usize| ww[i + j * q] / time;
        let composite_time_constants_s = (0..q)
            .map(|i| {
                let rate = gamma * adaptation[i] * m(i, i);
                (rate > 0.0 && time > 0.0).then(|| 1.0 / rate)
            })
            .collect();
        let sym: Vec<f64> = (0..q * q)
            .map(|k| {
                let (i, j) = (k % q, k / q);
                gamma * (adaptation[i] * adaptation[j]).max(0.0).sqrt() * m(i, j)
            })
            .collect();
        let mu = eigen(q, &sym);
        let mu_max = mu.last().map_or(0.0, |p| p.0);
        let slowest = mu
            .first()
            .filter(|p| time > 0.0 && p.0 > RANK_TOLERANCE * mu_max && p.0 > 0.0)
            .map(|p| 1.0 / p.0);
        Excitation {
            ww_eigenvalues: values(&ew),
            yy_eigenvalues: values(&ey),
            ww_condition: condition(&ew, rw),
            yy_condition: condition(&ey, ry),
            ww_rank: Some(rw),
            yy_rank: Some(ry),
            ww_weakest: weakest(&ew),
            yy_weakest: weakest(&ey),
            unidentifiable,
            composite_time_constants_s,
            slowest_composite_time_constant_s: slowest,
            growth: Vec::new(),
        }
    }
}
