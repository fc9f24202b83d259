//! Writing a run: `trace.csv`, `summary.json`, the terminal table, and the paper's
//! figures ([`figures`], drawn with [`plots`]).

pub mod arrow;
pub mod figures;
mod output;
pub mod plots;

pub use output::{untouched, write_run, Done, Staging, EXIT_FAILED, EXIT_MISMATCH, RUN_FILES};

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use crate::run::metrics::{label, or_na, JointMetrics};
use crate::run::{Row, Summary, TraceSink};
use crate::scenario::Precision;
use crate::Error;

/// An output error naming the file.
pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output(format!("{}: {e}", path.display()))
}

/// Writes `rows` as CSV with a header row, the controller's values in `precision` (see
/// [`TraceFile`]).
pub fn write_trace(path: &Path, rows: &[Row], precision: Precision) -> Result<(), Error> {
    let file = TraceFile::create(path, precision)?;
    for row in rows {
        file.write(row)?;
    }
    file.finish()
}

/// `trace.csv` written row by row as a run makes them (a [`TraceSink`]): rows are
/// gathered in batches of [`CSV_BATCH_ROWS`] and formatted and written on a thread of
/// their own (through a 1 MiB buffer), so that a run streaming its trace keeps one core
/// for the simulation; [`TraceFile::finish`] writes the last batch and reports any
/// error of the writer.
///
/// Each value is the shortest text that reads back to it in its own precision (`ryu`;
/// scientific notation where that is shorter): the plant's and the reference's columns
/// (`t`, `q`, `qd`, `q_des`, `qd_des`, `e`) as `f64`; the controller's (`tau`, `s`,
/// `ef`, `a`) as `f32` when the controller ran in `f32` (they are `f32` values, widened:
/// `0.15` rather than `0.15000000596046448`; parse them as `float32` to get the run's
/// values back exactly), as `f64` otherwise.
pub struct TraceFile {
    path: std::path::PathBuf,
    state: std::sync::Mutex<CsvState>,
}

/// Rows in one batch handed to the writer thread.
pub const CSV_BATCH_ROWS: usize = 4096;

/// The batch being filled and the writer thread (started by the first row, when the
/// columns are known).
struct CsvState {
    precision: Precision,
    file: Option<fs::File>,
    /// Values a row, fixed by the first row.
    width: usize,
    batch: Vec<f64>,
    to_writer: Option<std::sync::mpsc::SyncSender<Vec<f64>>>,
    writer: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl TraceFile {
    /// Creates (or truncates) `path`.
    pub fn create(path: &Path, precision: Precision) -> Result<TraceFile, Error> {
        let f = fs::File::create(path).map_err(|e| Error::io(path, e))?;
        Ok(TraceFile {
            path: path.to_owned(),
            state: std::sync::Mutex::new(CsvState {
                precision,
                file: Some(f),
                width: 0,
                batch: Vec::new(),
                to_writer: None,
                writer: None,
            }),
        })
    }

    fn lock(&self) -> Result<std::sync::MutexGuard<'_, CsvState>, Error> {
        self.state
            .lock()
            .map_err(|_| io_err(&self.path, "writer poisoned"))
    }

    fn write(&self, row: &Row) -> Result<(), Error> {
        let mut st = self.lock()?;
        let values = row.values();
        if st.writer.is_none() {
            let file = st
                .file
                .take()
                .ok_or_else(|| io_err(&self.path, "already finished"))?;
            let (n, q) = (row.q().len(), row.a().len());
            // at most two batches queued: the run waits rather than piling up memory
            let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(2);
            let precision = st.precision;
            let width = values.len();
            st.writer = Some(std::thread::spawn(move || {
                write_csv(file, n, q, width, precision, &rx).map_err(|e| e.to_string())
            }));
            st.to_writer = Some(tx);
            st.width = width;
            st.batch = Vec::with_capacity(width * CSV_BATCH_ROWS);
        }
        if values.len() != st.width {
            return Err(io_err(
                &self.path,
                format!(
                    "a row of {} values in a trace of {}",
                    values.len(),
                    st.width
                ),
            ));
        }
        st.batch.extend_from_slice(values);
        if st.batch.len() >= st.width * CSV_BATCH_ROWS {
            let fresh = Vec::with_capacity(st.width * CSV_BATCH_ROWS);
            let full = std::mem::replace(&mut st.batch, fresh);
            self.send(&mut st, full)?;
        }
        Ok(())
    }

    /// Hands a batch to the writer; if the writer has stopped, its error.
    fn send(&self, st: &mut CsvState, batch: Vec<f64>) -> Result<(), Error> {
        let sent = st.to_writer.as_ref().map(|tx| tx.send(batch));
        if let Some(Err(_)) = sent {
            // the writer ended early: its own error says why
            st.to_writer = None;
            return Err(self
                .join(st)
                .err()
                .unwrap_or_else(|| io_err(&self.path, "the trace writer stopped")));
        }
        Ok(())
    }

    fn join(&self, st: &mut CsvState) -> Result<(), Error> {
        match st.writer.take().map(|h| h.join()) {
            None | Some(Ok(Ok(()))) => Ok(()),
            Some(Ok(Err(e))) => Err(io_err(&self.path, e)),
            Some(Err(_)) => Err(io_err(&self.path, "the trace writer panicked")),
        }
    }

    /// Writes what is left and waits for the writer (an empty trace gets an empty
    /// file).
    pub fn finish(&self) -> Result<(), Error> {
        let mut st = self.lock()?;
        let last = std::mem::take(&mut st.batch);
        if !last.is_empty() {
            self.send(&mut st, last)?;
        }
        st.to_writer = None; // the writer ends when the channel closes
        self.join(&mut st)
    }
}

/// The writer thread: the header, then each batch as it comes.
fn write_csv(
    file: fs::File,
    joints: usize,
    parameters: usize,
    width: usize,
    precision: Precision,
    rx: &std::sync::mpsc::Receiver<Vec<f64>>,
) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    let mut h = Row::header(joints, parameters).join(",");
    h.push('\n');
    w.write_all(h.as_bytes())?;
    let narrow_from = match precision {
        Precision::F32 => Row::controller_from(joints),
        Precision::F64 => usize::MAX,
    };
    let (mut b32, mut b64) = (ryu::Buffer::new(), ryu::Buffer::new());
    let mut line = String::with_capacity(1024);
    for batch in rx {
        for row in batch.chunks_exact(width.max(1)) {
            line.clear();
            for (i, &x) in row.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                if i >= narrow_from {
                    line.push_str(b32.format(x as f32));
                } else {
                    line.push_str(b64.format(x));
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
    }
    w.flush()
}

impl TraceSink for TraceFile {
    fn row(&self, row: &Row) -> Result<(), String> {
        self.write(row).map_err(|e| e.to_string())
    }
}

/// The excitation report's conclusions (empty where the link carried no regressors):
/// rank and conditioning of both matrices, their weakest directions, what the trajectory
/// cannot identify, the slowest time constant of the prediction-error term.
pub fn excitation_lines(x: &crate::run::excitation::Excitation) -> String {
    let mut o = String::new();
    let (Some(rw), Some(ry)) = (x.ww_rank, x.yy_rank) else {
        return o;
    };
    let q = x.yy_eigenvalues.len();
    let cond = |c: Option<f64>| c.map_or("∞ (rank deficient)".to_owned(), |c| format!("{c:.2e}"));
    let _ = writeln!(
        o,
        "excitation: rank ∫YᵀY {ry}/{q}, condition {} · rank ∫WWᵀ {rw}/{q}, condition {}",
        cond(x.yy_condition),
        cond(x.ww_condition)
    );
    if let Some(d) = &x.yy_weakest {
        let _ = writeln!(
            o,
            "excitation: weakest of ∫YᵀY ({:.2e}): {}",
            d.eigenvalue, d.combination
        );
    }
    if let Some(d) = &x.ww_weakest {
        let _ = writeln!(
            o,
            "excitation: weakest of ∫WWᵀ ({:.2e}): {}",
            d.eigenvalue, d.combination
        );
    }
    // a spatial arm has tens of such combinations, most of them structural (no motion
    // identifies them): the first few, then the count
    const SHOWN: usize = 6;
    for d in x.unidentifiable.iter().take(SHOWN) {
        let _ = writeln!(
            o,
            "excitation: NOT IDENTIFIABLE from this trajectory: {}",
            d.combination
        );
    }
    if x.unidentifiable.len() > SHOWN {
        let _ = writeln!(
            o,
            "excitation: … and {} more combinations not identifiable (all are in summary.json)",
            x.unidentifiable.len() - SHOWN
        );
    }
    let _ = writeln!(
        o,
        "excitation: slowest direction of the prediction-error term (linearised): {}",
        x.slowest_composite_time_constant_s
            .map_or("never adapts".to_owned(), |t| format!("τ = {t:.3e} s"))
    );
    o
}

/// The lines `tsmc-hil replay` prints.
pub fn replay_lines(
    file: &std::path::Path,
    rec: &crate::run::replay::Recording,
    r: &crate::run::replay::ReplayReport,
) -> String {
    let meta = |k: &str| rec.metadata.get(k).map_or("?", String::as_str);
    let mut out = format!(
        "replay of {} ({} over {}, {} clock) against the {}: {} frames fed, {} commands \
         recorded, {} replayed, {} identical bit for bit\n",
        file.display(),
        meta("scenario"),
        meta("link"),
        meta("clock"),
        r.against,
        r.inputs,
        r.recorded_commands,
        r.replayed_commands,
        r.identical,
    );
    match &r.mismatch {
        None => out.push_str("replay: every command identical\n"),
        Some(m) => out.push_str(&format!(
            "replay: MISMATCH at command {} (seq {}): {} recorded {}, replayed {}\n",
            m.index, m.seq, m.field, m.recorded, m.replayed
        )),
    }
    out
}

/// The lines `tsmc-hil optimise-reference` prints: the criterion against the
/// scenario's own reference, and the peaks against the limits.
pub fn design_lines(d: &crate::scenario::exciting::Design) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let p = &d.peaks;
    format!(
        "optimised reference: λ_min(M) {:.4e} (scenario's reference {:.4e}, ×{:.1}), \
         condition {:.3e} (scenario's {:.3e}), ln det M {:.3}, {} evaluations\n\
         peaks: θd in [{}] to [{}] rad, |θ̇d| [{}] rad/s, |θ̈d| [{}] rad/s², |τ| [{}] N m\n",
        d.lambda_min,
        d.scenario_lambda_min,
        d.lambda_min / d.scenario_lambda_min,
        d.condition,
        d.scenario_condition,
        d.log_det,
        d.evaluations,
        list(&p.q_min),
        list(&p.q_max),
        list(&p.qd),
        list(&p.qdd),
        list(&p.torque),
    )
}

/// Writes any serialisable value as pretty JSON.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let text = serde_json::to_string_pretty(value).map_err(|e| io_err(path, e))?;
    fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
}

fn pct(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_owned(), |x| format!("{:.1} %", 100.0 * x))
}

fn opt(t: Option<f64>) -> String {
    t.map_or_else(|| "never".to_owned(), |t| format!("{t:.3} s"))
}

/// The summary as a terminal table.
pub fn table(s: &Summary) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "scenario {} · law {} · {} controller · link {} · {:.0} s at Ts = {} ms",
        s.scenario,
        s.law,
        format!("{:?}", s.precision).to_lowercase(),
        s.link,
        s.duration,
        s.period * 1e3
    );
    let _ = write!(o, "{:<40}", "");
    for i in 1..=s.joints.len() {
        let _ = write!(o, " {:>14}", format!("joint {i}"));
    }
    let _ = writeln!(o);
    type Cell = fn(&JointMetrics) -> String;
    let rows: [(String, Cell); 9] = [
        (label::peak() + " (rad)", |j| {
            or_na(j.max_abs_error_after_1s, |x| format!("{x:.3e}"))
        }),
        (label::rms() + " (rad)", |j| {
            or_na(j.rms_error_after_5s, |x| format!("{x:.3e}"))
        }),
        (label::near_zero(), |j| {
            or_na(j.near_zero_fraction_after_5s, |x| {
                format!("{:.1} %", 100.0 * x)
            })
        }),
        (label::settle(0), |j| opt(j.settle_time_1e3)),
        (label::settle(1), |j| opt(j.settle_time_1e4)),
        ("max |τ| (N m)".into(), |j| {
            or_na(j.max_abs_torque, |x| format!("{x:.3}"))
        }),
        ("total variation of τ (N m)".into(), |j| {
            or_na(j.torque_total_variation, |x| format!("{x:.1}"))
        }),
        (
            "sliding condition |(YÃ−D)_i| ≤ ρ_i held".into(),
            |j| pct(j.sliding_condition_fraction),
        ),
        ("singularity guard acted (any joint)".into(), |j| {
            pct(j.guard_fraction)
        }),
    ];
    for (k, (name, cell)) in rows.iter().enumerate() {
        let _ = write!(o, "{name:<40}");
        for (i, j) in s.joints.iter().enumerate() {
            // the guard share is one figure for the arm: shown once
            let text = if k + 1 == rows.len() && i > 0 {
                String::new()
            } else {
                cell(j)
            };
            let _ = write!(o, " {text:>14}");
        }
        let _ = writeln!(o);
    }
    let printed = s.printed_parameters.map(|p| p.to_vec());
    let width = s
        .parameter_names
        .iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(6);
    let _ = writeln!(
        o,
        "{:<width$} {:>9} {:>9} {:>9} {:>9}",
        "param",
        "true A",
        if printed.is_some() { "printed" } else { "" },
        "Â(0)",
        "Â(end)"
    );
    for i in 0..s.true_parameters.len() {
        let at = |v: &[f64]| v.get(i).copied().unwrap_or(f64::NAN);
        let p = printed
            .as_ref()
            .map_or(String::new(), |p| format!("{:.4}", at(p)));
        let name = s
            .parameter_names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("a{}", i + 1));
        let _ = writeln!(
            o,
            "{name:<width$} {:>9.4} {:>9} {:>9.4} {:>9.4}",
            at(&s.true_parameters),
            p,
            at(&s.a_hat_initial),
            at(&s.a_hat_final)
        );
    }
    let _ = writeln!(
        o,
        "‖Â − A‖: {:.4} at t = 0, {:.4} at the end",
        s.parameter_error_initial, s.parameter_error_final
    );
    let ev = |v: &[f64]| {
        if v.is_empty() {
            return "n/a (the link carried no regressors)".to_owned();
        }
        v.iter()
            .map(|x| format!("{x:.2e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let _ = writeln!(
        o,
        "excitation, eig ∫WWᵀdt: {}",
        ev(&s.excitation.ww_eigenvalues)
    );
    let _ = writeln!(
        o,
        "excitation, eig ∫YᵀYdt: {}",
        ev(&s.excitation.yy_eigenvalues)
    );
    o.push_str(&excitation_lines(&s.excitation));
    if let Some(l) = &s.link_stats {
        let _ = writeln!(
            o,
            "link: frames up/down {}/{} · bytes {}/{} · utilisation {:.1} %/{:.1} %",
            l.frames_up,
            l.frames_down,
            l.bytes_up,
            l.bytes_down,
            100.0 * l.utilisation_up,
            100.0 * l.utilisation_down
        );
        let _ = writeln!(
            o,
            "link: latency p50/p99/max {:.0}/{:.0}/{:.0} µs · deadline misses {} · periods without command {}",
            l.latency_p50 * 1e6,
            l.latency_p99 * 1e6,
            l.latency_max * 1e6,
            l.deadline_misses,
            l.periods_without_command
        );
        let _ = writeln!(
            o,
            "link: CRC errors {} · node decode errors {} · host decode errors {} · dropped {} · corrupted {} (accepted {}) · duplicated {} · delayed {} · lost in outage {}",
            l.node_crc_errors,
            l.node_decode_errors,
            l.host_decode_errors,
            l.dropped,
            l.corrupted,
            l.corrupted_accepted,
            l.duplicated,
            l.delayed,
            l.lost_in_outage
        );
        let _ = writeln!(
            o,
            "link: node dropped {} duplicates, {} out of order · watchdog trips {} · handshakes {} · drive timeouts {}",
            l.node_duplicates, l.node_out_of_order, l.watchdog_trips, l.handshakes, l.drive_timeouts
        );
    }
    if let Some(rt) = s.link_stats.as_ref().and_then(|l| l.realtime.as_ref()) {
        let _ = writeln!(
            o,
            "real time: {} periods · on time {} · missed {} (late commands {}) · host overruns {} · SCHED_FIFO {}",
            rt.periods,
            rt.on_time,
            rt.missed,
            rt.late_commands,
            rt.host_overruns,
            if rt.realtime_priority { "yes" } else { "no" }
        );
        let _ = writeln!(
            o,
            "real time: send lag after the deadline p50/p99/max {:.0}/{:.0}/{:.0} µs · latency of on-time commands p50/p99/max {:.0}/{:.0}/{:.0} µs",
            rt.send_lag_p50 * 1e6,
            rt.send_lag_p99 * 1e6,
            rt.send_lag_max * 1e6,
            rt.latency_p50 * 1e6,
            rt.latency_p99 * 1e6,
            rt.latency_max * 1e6
        );
        if rt.host_overruns > 0 {
            let _ = writeln!(
                o,
                "real time: THE HOST OVERRAN its deadline in {} of {} periods (began them more than a period late): the plant fell behind real time there",
                rt.host_overruns, rt.periods
            );
        }
        if let Some(note) = &rt.priority_note {
            let _ = writeln!(o, "real time: {note}");
        }
    }
    if let Some(p) = s.link_stats.as_ref().and_then(|l| l.firmware_profile) {
        let _ = writeln!(
            o,
            "firmware step: min/median/p99/max {:.0}/{:.0}/{:.0}/{:.0} instructions, mean {:.0}, over {} steps ({}); stack high-water {} bytes",
            p.min, p.median, p.p99, p.max, p.mean, p.steps, p.unit, p.stack_bytes
        );
        let d = &p.period;
        let _ = writeln!(
            o,
            "firmware period (mean, instructions): receive+decode {:.0} · reference {:.0} · step {:.0} · encode+send {:.0} · total {:.0} (median {:.0}, p99 {:.0}, max {:.0}) over {} periods; overruns {}",
            d.receive_decode.mean, d.reference.mean, d.step.mean, d.encode_send.mean,
            d.total.mean, d.total.median, d.total.p99, d.total.max, d.periods, d.overruns
        );
    }
    let _ = writeln!(
        o,
        "max |e_f| {:.3e} · non-finite samples {} · wall {:.3} s ({:.0}× real time)",
        s.max_abs_prediction_error, s.non_finite_samples, s.wall_time_s, s.realtime_factor
    );
    o
}
