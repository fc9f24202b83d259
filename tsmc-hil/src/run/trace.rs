//! A run's trace by column: one contiguous array a signal, for callers that want the
//! signals rather than the rows of `trace.csv` (numpy, plotting, the Python package).

use super::{Row, RunResult};

/// The trace of a run, one `Vec` a signal. Per-joint signals are `rows × joints`,
/// per-parameter ones `rows × parameters`, row-major (C order): the value of joint
/// `j` at row `i` is at `i * joints + j`. Values are those of [`Row`]: equal, bit for
/// bit, to the columns of `trace.csv`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Rows (samples kept).
    pub rows: usize,
    /// Joints `N`.
    pub joints: usize,
    /// Parameters `Q`.
    pub parameters: usize,
    /// Time (s), `rows`.
    pub t: Vec<f64>,
    /// True positions (rad).
    pub q: Vec<f64>,
    /// True velocities (rad/s).
    pub qd: Vec<f64>,
    /// Desired positions (rad).
    pub q_des: Vec<f64>,
    /// Desired velocities (rad/s).
    pub qd_des: Vec<f64>,
    /// Tracking error `Θ − Θd` (rad).
    pub e: Vec<f64>,
    /// Torque applied over the period after the sample (N m).
    pub tau: Vec<f64>,
    /// Sliding variable (NaN where the link carried no diagnostics).
    pub s: Vec<f64>,
    /// Filtered prediction error `e_f`, `rows`.
    pub e_f: Vec<f64>,
    /// Estimates `Â`, `rows × parameters`.
    pub a_hat: Vec<f64>,
}

impl Trace {
    /// The columns of `rows`, for an arm of `joints` joints and `parameters`
    /// parameters.
    pub fn from_rows(rows: &[Row], joints: usize, parameters: usize) -> Trace {
        let n = rows.len();
        let per_joint = || Vec::with_capacity(n * joints);
        let mut t = Trace {
            rows: n,
            joints,
            parameters,
            t: Vec::with_capacity(n),
            q: per_joint(),
            qd: per_joint(),
            q_des: per_joint(),
            qd_des: per_joint(),
            e: per_joint(),
            tau: per_joint(),
            s: per_joint(),
            e_f: Vec::with_capacity(n),
            a_hat: Vec::with_capacity(n * parameters),
        };
        for r in rows {
            t.t.push(r.t());
            t.q.extend_from_slice(r.q());
            t.qd.extend_from_slice(r.qd());
            t.q_des.extend_from_slice(r.q_des());
            t.qd_des.extend_from_slice(r.qd_des());
            t.e.extend_from_slice(r.e());
            t.tau.extend_from_slice(r.tau());
            t.s.extend_from_slice(r.s());
            t.e_f.push(r.ef());
            t.a_hat.extend_from_slice(r.a());
        }
        t
    }
}

impl RunResult {
    /// The trace by column.
    pub fn trace(&self) -> Trace {
        Trace::from_rows(
            &self.rows,
            self.summary.joints.len(),
            self.summary.true_parameters.len(),
        )
    }
}
