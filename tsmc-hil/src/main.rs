//! `tsmc-hil`: the paper's experiment from the command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use tsmc_hil::link::qemu::Board;
use tsmc_hil::report::figures::{compare_figures, paper_figures};
use tsmc_hil::report::{table, write_json, write_trace};
use tsmc_hil::run::{Experiment, LinkKind, RunResult, Target};
use tsmc_hil::scenario::{Law, Precision, Scenario};
use tsmc_hil::study::compare::{compare, table as compare_table};

/// Runs the adaptive terminal sliding-mode controller of the paper on the simulated
/// two-link arm (the paper's Section 4 by default) and writes the trace, a summary and
/// the paper's Figures 2–4.
#[derive(Parser, Debug)]
#[command(version, about, allow_negative_numbers = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args, Debug, Clone)]
struct Common {
    /// Scenario file (TOML); default: the shipped Section 4 scenario
    /// (scenarios/section4.toml).
    #[arg(long, global = true)]
    scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, global = true, default_value = "out")]
    out: PathBuf,
    /// Override any scenario field, e.g. `--set plant.coulomb=[0.2,0.2]` or
    /// `--set sensor.seed=7` (repeatable; applied before the flags below).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Simulated time (s) [scenario: duration].
    #[arg(long, global = true)]
    duration: Option<f64>,
    /// Control period (s) [scenario: period].
    #[arg(long, global = true)]
    period: Option<f64>,
    /// Controller scalar type [scenario: precision].
    #[arg(long, global = true, value_enum)]
    precision: Option<Precision>,
    /// Control law [scenario: controller.law].
    #[arg(long, global = true, value_enum)]
    law: Option<Law>,
    /// Keep one trace row in N periods [scenario: decimate].
    #[arg(long, global = true)]
    decimate: Option<u32>,
    /// Switching gain on both joints [scenario: controller.rho].
    #[arg(long, global = true)]
    rho: Option<f64>,
    /// Weight of the prediction error γ [scenario: controller.gamma].
    #[arg(long, global = true)]
    gamma: Option<f64>,
    /// Sinusoidal disturbance amplitude on both joints (N m), at 2 and 3 rad/s
    /// [scenario: plant.disturbance].
    #[arg(long, global = true)]
    disturbance: Option<f64>,
    /// Sensor noise seed [scenario: sensor.seed].
    #[arg(long, global = true)]
    seed: Option<u64>,
    /// The path between sensor and controller: `uart` (the controller node behind the
    /// emulated serial link of the scenario's `[link]` table) or `ideal`.
    #[arg(long, global = true, value_enum, default_value = "uart")]
    link: LinkKind,
    /// Baud rate of the emulated UART [scenario: link.baud], or of the real port.
    #[arg(long, global = true)]
    baud: Option<u32>,
    /// Where the controller runs: `host` (the node in this process, behind `--link`) or
    /// `qemu` (the real firmware, tsmc-fw, under qemu-system-arm, in lock step).
    #[arg(long, global = true, value_enum, default_value = "host")]
    controller: ControllerKind,
    /// The board the firmware is built for with `--controller qemu`: `mps2` (QEMU's
    /// mps2-an386) or `f405` (the STM32F405 of ODrive v3, as QEMU's netduinoplus2)
    /// [default: mps2].
    #[arg(long, global = true, value_parser = parse_board)]
    board: Option<Board>,
    /// Serial port or pty for `--link serial` (and for `node`).
    #[arg(long, global = true)]
    port: Option<String>,
    /// Do not draw the figures.
    #[arg(long, global = true)]
    no_plots: bool,
    /// Keep only a bounded copy of the trace in memory (trace.csv is written as the run
    /// goes either way; with --arrow, trace.arrow then is too): memory stays bounded
    /// for a run of any length; the figures are drawn from at most 200,000 evenly
    /// spaced rows.
    #[arg(long, global = true)]
    stream_trace: bool,
    /// Also write trace.arrow: the same columns as an Apache Arrow IPC file (Feather
    /// v2), typed, each value in its own precision, for pandas/polars/pyarrow.
    #[arg(long, global = true)]
    arrow: bool,
    /// No progress bar.
    #[arg(long, global = true)]
    quiet: bool,
    /// Pace the plant to the wall clock (`--link serial`, or `--controller qemu` with QEMU
    /// free-running: the firmware on its own clock, its watchdog active): one period of
    /// wall time a period, the measurement sent at each deadline, the command applied
    /// when it arrives within the period (or later, with `link.late_policy = "apply"`)
    /// and the arm moving on without it; the summary reports
    /// the latency and period-jitter histograms, misses and the host's own overruns,
    /// and the run writes realtime.png.
    #[arg(long, global = true)]
    realtime: bool,
    /// Record every frame of the link, both directions, with its time, decoded content
    /// and raw bytes, into this MCAP file (Foxglove Studio, the `mcap` Python package;
    /// replay it with `tsmc-hil replay FILE`). The run command only.
    #[arg(long, global = true, value_name = "FILE.mcap")]
    record: Option<PathBuf>,
}

fn parse_board(name: &str) -> Result<Board, String> {
    Board::from_name(name).map_err(|e| e.to_string())
}

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum ControllerKind {
    /// In this process.
    Host,
    /// The firmware under QEMU (processor in the loop).
    Qemu,
}

// parsed once a process: the size of the largest variant does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
enum Command {
    /// Run one scenario (the default).
    Run,
    /// Run the paper's law and the baselines (linear surface, tracking-error
    /// adaptation only, no adaptation with a raised switching gain) and compare.
    Compare,
    /// Run a grid of scenario overrides in parallel on all cores: `--vary
    /// key=start:stop:count` (or `key=v1,v2,...`), one or two axes, any scenario field;
    /// writes sweep.csv and sweep.png (line plots for one axis, heat maps for two).
    #[command(subcommand_negates_reqs = true, args_conflicts_with_subcommands = true)]
    Sweep {
        /// Merge the part files of a sharded sweep.
        #[command(subcommand)]
        merge: Option<SweepCommand>,
        /// An axis (repeat for a second one).
        #[arg(
            long = "vary",
            required_unless_present_any = ["sample", "study"],
            conflicts_with_all = ["sample", "study"],
            value_name = "KEY=START:STOP:COUNT"
        )]
        vary: Vec<String>,
        /// A study file (TOML: scenario, link, set, [[vary]] or [monte_carlo]; see the
        /// README) instead of --vary/--sample; its scenario, overrides and link are used
        /// (the flags' overrides are applied after its `set`).
        #[arg(long, value_name = "FILE", conflicts_with = "sample")]
        study: Option<PathBuf>,
        /// A Monte-Carlo study instead of a grid: KEY=uniform:A:B, KEY=normal:MEAN:STD or
        /// KEY=relative:±P% (of the scenario's value); repeatable. Each run's values
        /// depend only on --sample-seed and the run's index.
        #[arg(long = "sample", value_name = "KEY=DIST", requires = "runs")]
        sample: Vec<String>,
        /// Runs of a Monte-Carlo study.
        #[arg(long)]
        runs: Option<usize>,
        /// Seed of a Monte-Carlo study.
        #[arg(long, default_value_t = 1)]
        sample_seed: u64,
        /// Run only the share K of N of the runs (index mod N = K) into
        /// sweep.part-K-of-N.csv; merge the parts with `sweep merge DIR`. Default: from
        /// SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT inside a Slurm array task.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// N shares, K from the environment: JOB_COMPLETION_INDEX (a Kubernetes
        /// Indexed Job) or SLURM_ARRAY_TASK_ID.
        #[arg(long, value_name = "N", conflicts_with = "shard")]
        shards: Option<usize>,
        /// Run the sweep for each of these laws (comma-separated); default: the
        /// scenario's law.
        #[arg(long, value_delimiter = ',', value_enum)]
        laws: Vec<Law>,
        /// Finish an interrupted sweep in the same --out: keep its rows, run the rest
        /// (the sidecar sweep.json must name the same scenario, flags and axes).
        #[arg(long)]
        resume: bool,
        /// Wall-clock limit of each run (s); a run past it is recorded `timed_out`.
        #[arg(long, value_name = "SECONDS")]
        cell_limit: Option<f64>,
    },
    /// Serve the controller node (the firmware's code, f32) on `--port`, as a board
    /// would (without `--port`: on a pty of its own, whose path it prints, for
    /// `--link serial --port PATH [--realtime]` in another shell); ends when the other
    /// side closes the port or after `--max-idle` seconds without a byte.
    Node {
        /// Seconds without a byte before giving up (0 < s ≤ 86400).
        #[arg(long, default_value_t = 5.0)]
        max_idle: f64,
    },
    /// List every scenario key with its unit, default and allowed range.
    Keys,
    /// Which parameters the scenario's trajectory excites: runs it through the ideal
    /// link (the regressors need the controller's diagnostics) and prints the ranks,
    /// conditioning, weakest and unidentifiable parameter combinations of ∫YᵀY and
    /// ∫WWᵀ and the prediction-error term's time constants; writes excitation.json
    /// (with the eigenvalues' growth over the run) and excitation.png.
    Excitation,
    /// Replay a recording (`--record FILE.mcap`): feed the frames the node received,
    /// in order, into a node — the host's (default) or the firmware under QEMU
    /// (`--controller qemu [--board f405]`) — and compare every command it sends with
    /// the recorded one bit for bit; prints the first mismatch (seq, field, both
    /// values) and writes OUT/replay.json. Exit status 0 when every command is
    /// identical, 7 at a mismatch.
    Replay {
        /// The recording.
        #[arg(value_name = "FILE.mcap")]
        file: PathBuf,
    },
    /// How fast the estimates converge: runs each scenario (default: Section 4's
    /// reference and the optimised Fourier reference, for the model (28) and the planar
    /// model) on the ideal link and reports ‖Â − A‖ over time, the times it stays below
    /// 10 % and 1 % of its initial value, and the tracking error; writes
    /// convergence.json and convergence.png. --set, --duration and --precision apply
    /// to every scenario.
    Convergence {
        /// Scenario files (TOML); default: the four shipped ones.
        #[arg(value_name = "SCENARIO")]
        scenarios: Vec<PathBuf>,
    },
    /// Choose the coefficients of a Fourier-series reference that excites every
    /// parameter of the scenario's model within the scenario's [limits]: CMA-ES
    /// maximising λ_min of M = (1/T)∫YᵀY dt over a period (the slowest adaptation
    /// direction), position, speed, acceleration and torque kept within the limits.
    /// Writes OUT/scenario.toml (the scenario with the optimised reference, its initial
    /// state on the reference) and OUT/design.json.
    OptimiseReference {
        /// The series' period T (s).
        #[arg(long, default_value_t = 10.0)]
        base_period: f64,
        /// Harmonic numbers `N,N`: once for every joint, or once a joint in order
        /// (default: joint i gets 1+i and 3+i).
        #[arg(long = "harmonics", value_name = "N,N")]
        harmonics: Vec<String>,
        /// Grid points a period for the criterion and the limits.
        #[arg(long, default_value_t = 1000)]
        samples: usize,
        /// Objective evaluations CMA-ES may spend.
        #[arg(long, default_value_t = 30_000)]
        evaluations: usize,
        /// CMA-ES's seed (the same inputs and seed give the same reference).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The optimised scenario's name (default: the scenario's, with `_fourier`).
        #[arg(long)]
        name: Option<String>,
    },
}

#[derive(Subcommand, Debug)]
enum SweepCommand {
    /// Merge the part files (sweep.part-K-of-N.csv) in DIR into sweep.csv, checking
    /// that every run index is there exactly once; writes the statistics and the plot.
    Merge {
        /// The folder of the parts.
        dir: PathBuf,
        /// The parts' name before `.part-` (`sweep`, or `sweep_<law>` with --laws).
        #[arg(long, default_value = "sweep")]
        stem: String,
    },
}

/// The files a run writes into `--out`.
const RUN_FILES: [&str; 7] = [
    "trace.csv",
    "trace.arrow",
    "summary.json",
    "fig2_tracking_errors.png",
    "fig3_torques.png",
    "fig4_parameters.png",
    "realtime.png",
];

/// Prints to stdout; a closed pipe (`| head`) ends the output quietly instead of
/// panicking.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

// an `f64` flag as TOML (`nan`, `inf` as TOML spells them), so that the scenario's
// validation names the field instead of failing to parse a string
use tsmc_hil::scenario::keys::toml_f64;

impl Common {
    /// The overrides of `--set` and of the flags, in that order.
    fn overrides(&self) -> Vec<String> {
        let mut o = self.set.clone();
        let mut push = |k: &str, v: Option<String>| {
            if let Some(v) = v {
                o.push(format!("{k}={v}"));
            }
        };
        push("duration", self.duration.map(toml_f64));
        push("period", self.period.map(toml_f64));
        push(
            "precision",
            self.precision
                .map(|p| format!("\"{}\"", format!("{p:?}").to_lowercase())),
        );
        push(
            "controller.law",
            self.law.map(|l| format!("\"{}\"", l.name())),
        );
        push("decimate", self.decimate.map(|x| x.to_string()));
        push("controller.rho", self.rho.map(toml_f64));
        push("controller.gamma", self.gamma.map(toml_f64));
        push(
            "plant.disturbance",
            // joint i (from 0) at 2 + i rad/s: the table's default frequencies
            self.disturbance
                .map(|a| format!("{{ amplitude = {} }}", toml_f64(a))),
        );
        push("sensor.seed", self.seed.map(|x| x.to_string()));
        push("link.baud", self.baud.map(|x| x.to_string()));
        o
    }

    fn progress(&self) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(0);
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {msg}",
        ) {
            bar.set_style(style);
        }
        bar
    }
}

/// A run's outputs on their way into `out`: written into a fresh folder beside it
/// first, then the previous run's files are removed and the new ones renamed in, so the
/// folder never mixes two runs (a file this run does not write, such as the figures
/// under `--no-plots`, does not stay behind from an earlier run).
struct Staging {
    out: PathBuf,
    dir: PathBuf,
}

impl Staging {
    fn new(out: &Path) -> Result<Staging, Box<dyn std::error::Error>> {
        let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
        std::fs::create_dir_all(out).map_err(|e| io(out, e))?;
        let dir = out.join(format!(".tsmc-writing-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        Ok(Staging {
            out: out.to_owned(),
            dir,
        })
    }

    /// Writes the summary (and `trace.csv` if `csv`, `trace.arrow` if `arrow`, from the
    /// rows kept; and the figures) into the staging folder, then moves everything into
    /// `out`.
    fn finish(
        &self,
        run: &RunResult,
        plots: bool,
        csv: bool,
        arrow: bool,
    ) -> Result<(), Box<dyn std::error::Error>> {
        let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
        // the trace is written on its own thread while the figures are drawn
        let written = std::thread::scope(|scope| -> Result<(), Box<dyn std::error::Error>> {
            let csv = csv.then(|| {
                scope.spawn(|| {
                    write_trace(
                        &self.dir.join("trace.csv"),
                        &run.rows,
                        run.summary.precision,
                    )
                })
            });
            let arrow = arrow.then(|| {
                scope.spawn(|| {
                    tsmc_hil::report::arrow::write_trace_arrow(
                        &self.dir.join("trace.arrow"),
                        &run.rows,
                        run.summary.precision,
                    )
                })
            });
            write_json(&self.dir.join("summary.json"), &run.summary)?;
            if plots {
                paper_figures(&self.dir, &run.rows, &run.summary.true_parameters)?;
                if let Some(rt) = run
                    .summary
                    .link_stats
                    .as_ref()
                    .and_then(|l| l.realtime.as_ref())
                {
                    tsmc_hil::report::figures::realtime_figure(&self.dir.join("realtime.png"), rt)?;
                }
            }
            if let Some(h) = csv {
                h.join().map_err(|_| "the trace writer panicked")??;
            }
            if let Some(h) = arrow {
                h.join().map_err(|_| "the Arrow trace writer panicked")??;
            }
            Ok(())
        });
        if let Err(e) = written {
            return Err(format!("{e}; {}", untouched(&self.out)).into());
        }
        for name in RUN_FILES {
            let (new, old) = (self.dir.join(name), self.out.join(name));
            if old.exists() {
                std::fs::remove_file(&old).map_err(|e| io(&old, e))?;
            }
            if new.exists() {
                std::fs::rename(&new, &old).map_err(|e| io(&old, e))?;
            }
        }
        Ok(())
    }
}

impl Drop for Staging {
    /// The staging folder goes whether the run was written or failed.
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Writes a run's outputs into `dir` through a [`Staging`] folder.
fn write_run(
    dir: &Path,
    run: &RunResult,
    plots: bool,
    arrow: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    Staging::new(dir)?.finish(run, plots, true, arrow)
}

/// Which earlier outputs a failed run left in `dir`, for its error message.
fn untouched(dir: &Path) -> String {
    let left: Vec<&str> = RUN_FILES
        .iter()
        .copied()
        .filter(|f| dir.join(f).exists())
        .collect();
    if left.is_empty() {
        format!("nothing was written to {}", dir.display())
    } else {
        format!(
            "nothing was written; the earlier files in {} are left untouched: {}",
            dir.display(),
            left.join(", ")
        )
    }
}

/// The exit status of a replay whose commands differ from the recording's.
const REPLAY_MISMATCH: u8 = 7;

/// `"N,N"` as two whole numbers.
fn parse_pair(text: &str) -> Result<[u32; 2], String> {
    let bad = || format!("--harmonics {text}: expected two whole numbers ≥ 1, `N,N`");
    let (a, b) = text.split_once(',').ok_or_else(bad)?;
    let n = |t: &str| {
        t.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| n >= 1)
            .ok_or_else(bad)
    };
    Ok([n(a)?, n(b)?])
}

/// Flags that have no effect on the chosen path: a warning each, never silence.
fn warnings(c: &Common, command: &Command) -> Vec<String> {
    let mut w = Vec::new();
    let serial = c.link == LinkKind::Serial || matches!(command, Command::Node { .. });
    if c.link == LinkKind::Ideal && c.controller == ControllerKind::Host {
        if c.baud.is_some() {
            w.push("warning: --baud has no effect on the ideal link (--link ideal)".into());
        }
        if c.set.iter().any(|s| s.trim_start().starts_with("link.")) {
            w.push(
                "warning: the link.* settings have no effect on the ideal link (--link ideal)"
                    .into(),
            );
        }
    }
    if c.port.is_some() && !serial {
        w.push("warning: --port has no effect without --link serial or the node command".into());
    }
    if c.board.is_some() && c.controller != ControllerKind::Qemu {
        w.push("warning: --board has no effect without --controller qemu".into());
    }
    if matches!(command, Command::Excitation)
        && (c.controller == ControllerKind::Qemu || c.link != LinkKind::Uart || c.stream_trace)
    {
        w.push("warning: --link, --controller and --stream-trace have no effect with excitation (it runs the ideal link, without a trace)".into());
    }
    if matches!(command, Command::OptimiseReference { .. })
        && (c.controller == ControllerKind::Qemu
            || c.link != LinkKind::Uart
            || c.stream_trace
            || c.precision.is_some())
    {
        w.push("warning: --link, --controller, --precision and --stream-trace have no effect with optimise-reference (it runs no closed loop)".into());
    }
    if matches!(command, Command::Convergence { .. }) {
        if c.scenario.is_some() {
            w.push("warning: --scenario has no effect with convergence (name the scenario files after it)".into());
        }
        if c.controller == ControllerKind::Qemu || c.link != LinkKind::Uart || c.stream_trace {
            w.push("warning: --link, --controller and --stream-trace have no effect with convergence (it runs the ideal link)".into());
        }
    }
    if matches!(command, Command::Replay { .. })
        && (c.scenario.is_some() || !c.set.is_empty() || c.link != LinkKind::Uart)
    {
        w.push("warning: --scenario, --set and --link have no effect with replay (the recording carries its scenario; --controller qemu replays against the firmware)".into());
    }
    if c.record.is_some() && !matches!(command, Command::Run) {
        w.push("warning: --record has no effect here (only run records its link)".into());
    }
    if c.arrow && !matches!(command, Command::Run | Command::Compare) {
        w.push("warning: --arrow has no effect here (only run and compare write a trace)".into());
    }
    if c.controller == ControllerKind::Qemu && c.link != LinkKind::Uart {
        w.push("warning: --link has no effect with --controller qemu (the firmware is in lock step over its UART)".into());
    }
    w
}

/// The two-link arm of a scenario, for `tsmc-hil node` (it serves the model (28)).
fn two_link(scenario: &Scenario) -> Result<tsmc_plant::TwoLinkArm, String> {
    match &scenario.arm {
        tsmc_hil::scenario::ArmSpec::TwoLink(a) => Ok(*a),
        other => Err(format!(
            "`tsmc-hil node` serves the two-link model of Section 4 only, and this \
             scenario's arm is {}: a planar chain runs on the firmware (--controller qemu), \
             any arm on the host (--link ideal or --link uart)",
            match other {
                tsmc_hil::scenario::ArmSpec::Urdf(_) => "a URDF arm",
                _ => "a planar chain",
            }
        )),
    }
}

fn main_inner(cli: Cli) -> Result<ExitCode, Box<dyn std::error::Error>> {
    let c = &cli.common;
    let command = cli.command.unwrap_or(Command::Run);
    if matches!(command, Command::Keys) {
        print!("{}", tsmc_hil::scenario::keys::table());
        return Ok(ExitCode::SUCCESS);
    }
    if let Command::Node { max_idle } = command {
        if !(max_idle.is_finite() && max_idle > 0.0 && max_idle <= 86_400.0) {
            return Err(format!("--max-idle = {max_idle}: must be > 0 and ≤ 86400 s").into());
        }
    }
    for w in warnings(c, &command) {
        eprintln!("{w}");
    }
    // the scenario, resolved and validated once, with every override
    let scenario = Scenario::load(c.scenario.as_deref(), &c.overrides())?;
    if matches!(
        command,
        Command::Run | Command::Compare | Command::Node { .. }
    ) {
        for w in scenario.warnings() {
            eprintln!("warning: {w}");
        }
    }
    let bar = c.progress();
    let mut code = ExitCode::SUCCESS;
    match command {
        Command::Keys => {}
        Command::Excitation => {
            let limits = tsmc_hil::scenario::exciting::check_limits(&scenario)?;
            let experiment = Experiment::new(scenario, Target::of(LinkKind::Ideal)?)?;
            let run = experiment.run(&tsmc_hil::run::Watch::new(&bar))?;
            bar.finish_and_clear();
            let x = &run.summary.excitation;
            let outcome = &run.summary.outcome;
            if let Some(h) = outcome.headline() {
                eprintln!("{h}");
                say!("{h}");
            }
            say!(
                "excitation of {} over {} s (ideal link, {} controller)",
                run.summary.scenario,
                run.summary.duration,
                run.summary.precision.name()
            );
            say!("{}", tsmc_hil::report::excitation_lines(x).trim_end());
            let ev = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.3e}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            say!("eig ∫YᵀYdt, ascending: {}", ev(&x.yy_eigenvalues));
            say!("eig ∫WWᵀdt, ascending: {}", ev(&x.ww_eigenvalues));
            say!("param   τ of the prediction-error term alone, 1/(γ Γᵢᵢ Mᵢᵢ), M = ∫WWᵀdt/T (s)");
            for (i, t) in x.composite_time_constants_s.iter().enumerate() {
                say!(
                    "{:<7} {}",
                    format!("a{}", i + 1),
                    t.map_or("never (not adapted by that term)".to_owned(), |t| format!(
                        "{t:.3e}"
                    ))
                );
            }
            std::fs::create_dir_all(&c.out).map_err(|e| format!("{}: {e}", c.out.display()))?;
            match &limits {
                None => say!("limits: none in the scenario (no [limits])"),
                Some(l) if l.exceeded.is_empty() => {
                    say!("limits: the reference keeps every one of the scenario's [limits]")
                }
                Some(l) => say!("limits: the reference EXCEEDS {}", l.exceeded.join("; ")),
            }
            let spectra: Vec<_> = x.growth.iter().map(|g| g.eigenvalues()).collect();
            let mut json = serde_json::to_value(x)?;
            if let Some(m) = json.as_object_mut() {
                m.insert("growth".into(), serde_json::to_value(&spectra)?);
                m.insert("limits".into(), serde_json::to_value(&limits)?);
            }
            tsmc_hil::report::write_json(&c.out.join("excitation.json"), &json)?;
            if !c.no_plots {
                tsmc_hil::report::figures::excitation_figure(
                    &c.out.join("excitation.png"),
                    &spectra,
                )?;
            }
            say!(
                "wrote {}/excitation.json{} (status {})",
                c.out.display(),
                if c.no_plots { "" } else { ", excitation.png" },
                outcome.status
            );
            code = ExitCode::from(outcome.status.exit_code());
        }
        Command::Replay { file } => {
            bar.finish_and_clear();
            let rec = tsmc_hil::run::replay::Recording::read(&file)?;
            let report = match c.controller {
                ControllerKind::Host => tsmc_hil::run::replay::against_host(&rec, &|_| {})?,
                ControllerKind::Qemu => {
                    tsmc_hil::run::replay::against_firmware(&rec, c.board.unwrap_or_default())?
                }
            };
            say!(
                "{}",
                tsmc_hil::report::replay_lines(&file, &rec, &report).trim_end()
            );
            std::fs::create_dir_all(&c.out).map_err(|e| format!("{}: {e}", c.out.display()))?;
            tsmc_hil::report::write_json(&c.out.join("replay.json"), &report)?;
            if !report.passed() {
                code = ExitCode::from(REPLAY_MISMATCH);
            }
        }
        Command::Convergence { scenarios } => {
            bar.finish_and_clear();
            let overrides = c.overrides();
            let inputs: Vec<(String, Scenario)> = if scenarios.is_empty() {
                tsmc_hil::scenario::CONVERGENCE_SCENARIOS
                    .iter()
                    .map(|(file, text)| {
                        Scenario::parse(text, &overrides)
                            .map(|s| ((*file).to_owned(), s))
                            .map_err(|e| format!("{file}: {e}"))
                    })
                    .collect::<Result<_, String>>()?
            } else {
                scenarios
                    .iter()
                    .map(|p| {
                        Scenario::load(Some(p), &overrides)
                            .map(|s| (p.display().to_string(), s))
                            .map_err(|e| format!("{}: {e}", p.display()))
                    })
                    .collect::<Result<_, String>>()?
            };
            let runs = tsmc_hil::run::convergence::study(&inputs)?;
            say!("{}", tsmc_hil::run::convergence::table(&runs).trim_end());
            std::fs::create_dir_all(&c.out).map_err(|e| format!("{}: {e}", c.out.display()))?;
            tsmc_hil::report::write_json(&c.out.join("convergence.json"), &runs)?;
            if !c.no_plots {
                tsmc_hil::report::figures::convergence_figure(
                    &c.out.join("convergence.png"),
                    &runs,
                )?;
            }
            let worst = runs.iter().map(|r| r.status.exit_code()).max().unwrap_or(0);
            say!(
                "wrote {}/convergence.json{}",
                c.out.display(),
                if c.no_plots { "" } else { ", convergence.png" }
            );
            code = ExitCode::from(worst);
        }
        Command::OptimiseReference {
            base_period,
            harmonics,
            samples,
            evaluations,
            seed,
            name,
        } => {
            bar.finish_and_clear();
            let harmonics = harmonics
                .iter()
                .map(|h| parse_pair(h))
                .collect::<Result<Vec<_>, _>>()?;
            let options = tsmc_hil::scenario::exciting::DesignOptions {
                base_period,
                harmonics,
                samples,
                evaluations,
                seed,
            };
            let design = tsmc_hil::scenario::exciting::optimise(&scenario, &options)?;
            let mut out = design.apply(&scenario);
            out.name = name.unwrap_or_else(|| format!("{}_fourier", scenario.name));
            out.description = format!(
                "{}: optimised Fourier reference (λ_min {:.4e}, condition {:.3e})",
                scenario.name, design.lambda_min, design.condition
            );
            say!("{}", tsmc_hil::report::design_lines(&design).trim_end());
            std::fs::create_dir_all(&c.out).map_err(|e| format!("{}: {e}", c.out.display()))?;
            let command = format!(
                "tsmc-hil optimise-reference{}{} --base-period {base_period} --samples {samples} \
                 --evaluations {evaluations} --seed {seed}",
                c.scenario
                    .as_ref()
                    .map_or(String::new(), |p| format!(" --scenario {}", p.display())),
                options
                    .harmonics
                    .iter()
                    .map(|h| format!(" --harmonics {},{}", h[0], h[1]))
                    .collect::<String>(),
            );
            let header = format!(
                "# Written by `{command}`\n# from scenario {} ({} evaluations spent). The \
                 criterion, the limits and their check:\n# tsmc-hil/src/scenario/exciting.rs.\n",
                scenario.name, design.evaluations
            );
            let text = header + &toml::to_string(&out)?;
            // what was written reads back as the same scenario
            Scenario::parse(&text, &[])?;
            let path = c.out.join("scenario.toml");
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
            tsmc_hil::report::write_json(&c.out.join("design.json"), &design)?;
            say!("wrote {}/scenario.toml, design.json", c.out.display());
        }
        Command::Run => {
            bar.set_message(format!("{} ({})", scenario.name, scenario.controller.law));
            let target = match (c.controller, c.link) {
                (ControllerKind::Qemu, _) => Target::Qemu {
                    board: c.board.unwrap_or_default(),
                    realtime: c.realtime,
                },
                (ControllerKind::Host, LinkKind::Serial) => Target::Serial {
                    port: c.port.clone().ok_or("--link serial needs --port PATH")?,
                    baud: c.baud.unwrap_or(921_600),
                    realtime: c.realtime,
                },
                (ControllerKind::Host, kind) => Target::of(kind)?,
            };
            if c.realtime && !matches!(target, Target::Serial { .. } | Target::Qemu { .. }) {
                return Err(
                    "--realtime needs --link serial --port PATH (a board, or `tsmc-hil \
                            node` on a pty) or --controller qemu (free-running); the ideal and \
                            emulated links run in virtual time"
                        .into(),
                );
            }
            let experiment = Experiment::new(scenario, target)?;
            // the warning before the run, from a link that is built only to check
            if let Some(w) = experiment.feasibility()? {
                eprintln!("{w}");
            }
            // trace.csv is written as the run goes, formatted on a thread of its own
            // (the simulation keeps its core), into the folder of the outputs being
            // written (renamed in with the rest at the end); with --stream-trace the run
            // keeps only a bounded copy of the rows (and writes trace.arrow as it goes)
            let staging = Staging::new(&c.out)?;
            let precision = experiment.scenario().precision;
            let file =
                tsmc_hil::report::TraceFile::create(&staging.dir.join("trace.csv"), precision)?;
            let arrow = if c.stream_trace && c.arrow {
                Some(tsmc_hil::report::arrow::ArrowFile::create(
                    &staging.dir.join("trace.arrow"),
                    precision,
                )?)
            } else {
                None
            };
            let both = arrow
                .as_ref()
                .map(|a| tsmc_hil::report::arrow::Both(&file, a));
            let streamed: &dyn tsmc_hil::run::TraceSink = match &both {
                Some(b) => b,
                None => &file,
            };
            let mirror = tsmc_hil::run::Mirror(streamed);
            let watch = tsmc_hil::run::Watch {
                progress: &bar,
                deadline: None,
                trace: Some(if c.stream_trace { streamed } else { &mirror }),
                record: c.record.as_deref(),
            };
            let run = experiment.run(&watch)?;
            file.finish()?;
            if let Some(a) = &arrow {
                a.finish()?;
            }
            bar.finish_and_clear();
            let outcome = &run.summary.outcome;
            if let Some(h) = outcome.headline() {
                // first, on both streams: a failed run must not read as a success
                eprintln!("{h}");
                say!("{h}");
            }
            staging.finish(&run, !c.no_plots, false, c.arrow && !c.stream_trace)?;
            say!("{}", table(&run.summary).trim_end());
            say!(
                "wrote {}/trace.csv{}, summary.json{} (status {})",
                c.out.display(),
                if c.arrow { ", trace.arrow" } else { "" },
                if c.no_plots { "" } else { ", fig2–fig4 PNGs" },
                outcome.status
            );
            code = ExitCode::from(outcome.status.exit_code());
        }
        Command::Node { max_idle } => {
            let g = two_link(&scenario)?.g;
            // validated above: finite, positive, at most a day
            let idle = std::time::Duration::from_secs_f64(max_idle);
            let stats = match c.port.as_deref() {
                Some(path) => {
                    let mut port =
                        tsmc_hil::link::serial::open_port(path, c.baud.unwrap_or(921_600))?;
                    tsmc_hil::link::serial::serve(&mut port, scenario.reference::<2>()?, g, idle)?
                }
                #[cfg(not(unix))]
                None => return Err("node needs --port PATH (a pty of its own: Unix only)".into()),
                #[cfg(unix)]
                None => {
                    // a pty pair of its own: the host connects to the printed path
                    let (mut master, slave) = serialport::TTYPort::pair()
                        .map_err(|e| format!("node: no pty pair: {e}"))?;
                    let name =
                        serialport::SerialPort::name(&slave).ok_or("node: the pty has no path")?;
                    say!("node: serving on {name} (until {max_idle} s without a byte)");
                    let _keep = slave; // with no slave open, reads on the master fail
                    tsmc_hil::link::serial::serve(&mut master, scenario.reference::<2>()?, g, idle)?
                }
            };
            eprintln!("node: {}", tsmc_hil::link::serial::node_summary(&stats));
        }
        Command::Sweep {
            merge: Some(SweepCommand::Merge { dir, stem }),
            ..
        } => {
            let m = tsmc_hil::study::merge::merge(&dir, &stem)?;
            say!(
                "merged {} parts, {} runs into {}",
                m.parts.len(),
                m.rows.len(),
                m.csv.display()
            );
            say!("{}", m.stats.table().trim_end());
            tsmc_hil::report::write_json(&dir.join(format!("{stem}_stats.json")), &m.stats)?;
            if !c.no_plots && m.design.axes().is_none_or(|a| a.len() <= 2) {
                let p = tsmc_hil::study::sweep::plot(&dir, &m.design, &m.rows)?;
                std::fs::rename(&p, dir.join(format!("{stem}.png"))).map_err(|e| e.to_string())?;
            }
            if m.rows.iter().any(|r| r.status != "ok") {
                code = ExitCode::from(1);
            }
        }
        Command::Sweep {
            merge: None,
            vary,
            study,
            sample,
            runs: mc_runs,
            sample_seed,
            shard,
            shards,
            laws,
            resume,
            cell_limit,
        } => {
            use tsmc_hil::study::design::Design;
            use tsmc_hil::study::stats::StudyStats;
            use tsmc_hil::study::sweep::{plot, sweep_to, Axis, Shard, MAX_RUNS, TRACKING_BOUND};
            let axes = vary
                .iter()
                .map(|v| Axis::parse(v))
                .collect::<Result<Vec<_>, _>>()?;
            if axes.len() > 2 {
                return Err("a sweep has one or two axes".into());
            }
            Design::check_axes(&axes)?;
            let shard = Shard::resolve(shard.as_deref(), shards, &|k| std::env::var(k).ok())?;
            if let Some(s) = shard {
                eprintln!(
                    "shard {}/{}: runs with index mod {} = {}",
                    s.k, s.n, s.n, s.k
                );
            }
            let runs: usize = if sample.is_empty() {
                axes.iter().map(|a| a.values.len()).product()
            } else {
                mc_runs.unwrap_or(0)
            };
            if runs > MAX_RUNS {
                return Err(format!(
                    "the grid has {runs} runs, at most {MAX_RUNS} supported: split it with fewer values an axis"
                )
                .into());
            }
            let limit = match cell_limit {
                None => None,
                Some(x) if x.is_finite() && x > 0.0 && x <= 86_400.0 => {
                    Some(std::time::Duration::from_secs_f64(x))
                }
                Some(x) => {
                    return Err(format!("--cell-limit = {x}: must be > 0 and ≤ 86400 s").into())
                }
            };
            let file_study = study
                .as_deref()
                .map(tsmc_hil::study::spec::Study::load)
                .transpose()?;
            let runs = file_study.as_ref().map_or(runs, |f| f.runs());
            let link = file_study.as_ref().map_or(c.link, |f| f.link);
            let text = match (&file_study, &c.scenario) {
                (Some(f), _) => f.scenario.clone(),
                (None, Some(p)) => {
                    std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?
                }
                (None, None) => tsmc_hil::scenario::SECTION4.to_owned(),
            };
            std::fs::create_dir_all(&c.out).map_err(|e| format!("{}: {e}", c.out.display()))?;
            let named = !laws.is_empty();
            // without --laws the study's own law (its scenario's, or the CLI scenario's),
            // as a study run from Python has it: no law is imposed
            let laws: Vec<Option<tsmc_hil::Law>> = if named {
                laws.into_iter().map(Some).collect()
            } else {
                vec![None]
            };
            let start = std::time::Instant::now();
            let mut all_complete = true;
            let mut any_failed = false;
            for law in &laws {
                let mut o = file_study
                    .as_ref()
                    .map_or(Vec::new(), |f| f.overrides.clone());
                o.extend(c.overrides());
                if let Some(law) = law {
                    o.push(format!("controller.law=\"{}\"", law.name()));
                }
                let law = match law {
                    Some(l) => *l,
                    None => Scenario::parse(&text, &o)?.controller.law,
                };
                bar.set_message(format!("sweep ({law})"));
                let suffix = if named {
                    format!("_{}", law.name())
                } else {
                    String::new()
                };
                let stem = format!("sweep{suffix}");
                let csv = c.out.join(match shard {
                    Some(s) => s.file_name(&stem),
                    None => format!("{stem}.csv"),
                });
                let design = if let Some(f) = &file_study {
                    f.design.clone()
                } else if sample.is_empty() {
                    Design::grid(axes.clone())
                } else {
                    let base = Scenario::parse(&text, &o)?.to_table()?;
                    Design::monte_carlo(&sample, runs, sample_seed, &base)?
                };
                // the reason of every cell that failed, as it finishes
                let report = |r: &tsmc_hil::study::sweep::SweepRow| {
                    if r.status != "ok" {
                        bar.suspend(|| {
                            eprintln!(
                                "run {} ({}): {}: {}",
                                r.index,
                                r.values
                                    .iter()
                                    .map(|x| tsmc_hil::study::sweep::short(*x))
                                    .collect::<Vec<_>>()
                                    .join(", "),
                                r.status,
                                r.error.as_deref().unwrap_or("")
                            )
                        });
                    }
                };
                let done = sweep_to(
                    &csv, &text, &o, &design, shard, link, resume, limit, &bar, &report,
                )?;
                let rows = &done.rows;
                if done.complete && shard.is_none() {
                    let stats = StudyStats::of(rows);
                    tsmc_hil::report::write_json(
                        &c.out.join(format!("{stem}_stats.json")),
                        &stats,
                    )?;
                    bar.suspend(|| say!("{}", stats.table().trim_end()));
                    if !c.no_plots {
                        let p = plot(&c.out, &design, rows)?;
                        std::fs::rename(&p, c.out.join(format!("{stem}.png")))
                            .map_err(|e| e.to_string())?;
                    }
                }
                let tracked = rows.iter().filter(|r| r.tracked).count();
                let failed = rows.iter().filter(|r| r.status != "ok").count();
                any_failed |= failed > 0;
                all_complete &= done.complete;
                if !done.complete {
                    say!(
                        "SWEEP INTERRUPTED: {} of {runs} runs finished and kept in {} (marked interrupted in its .json); run again with --resume to finish",
                        rows.len(),
                        csv.display()
                    );
                }
                say!(
                    "{law}: {} runs ({} resumed), tracking held (max |e| < {TRACKING_BOUND} rad) in {tracked}, not ok {failed}",
                    rows.len(),
                    done.resumed
                );
                for r in rows {
                    let v: Vec<String> = r
                        .values
                        .iter()
                        .map(|x| tsmc_hil::study::sweep::short(*x))
                        .collect();
                    let joints = |x: &[Option<f64>]| {
                        x.iter()
                            .map(|e| e.map_or("n/a".to_owned(), |e| format!("{e:.2e}")))
                            .collect::<Vec<_>>()
                            .join("/")
                    };
                    say!(
                        "  {:<24} rms {}  max {}  misses {:>6}  dropped {:>6}  corrupted {:>6}  rejected {:>6}  trips {:>3}  {}",
                        v.join(", "),
                        joints(&r.rms_error),
                        joints(&r.max_error),
                        r.deadline_misses,
                        r.dropped,
                        r.corrupted,
                        r.rejected,
                        r.watchdog_trips,
                        if r.status != "ok" {
                            r.status.to_uppercase()
                        } else if r.tracked {
                            "held".into()
                        } else if r.max_error.iter().all(Option::is_none) {
                            // a run that ends before the tracking window opens (1 s)
                            "n/a (ends before 1 s)".into()
                        } else {
                            "LOST".into()
                        }
                    );
                }
                if !done.complete {
                    break;
                }
            }
            bar.finish_and_clear();
            say!(
                "wall {:.1} s; wrote {}/sweep*.csv{}",
                start.elapsed().as_secs_f64(),
                c.out.display(),
                if c.no_plots || !all_complete {
                    ""
                } else {
                    " and sweep*.png"
                }
            );
            code = if !all_complete {
                ExitCode::from(tsmc_hil::run::status::Status::Interrupted.exit_code())
            } else if any_failed {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            };
        }
        Command::Compare => {
            bar.set_message("comparing laws");
            let (cmp, runs) = compare(&scenario, &bar)?;
            bar.finish_and_clear();
            std::fs::create_dir_all(&c.out).map_err(|e| format!("{}: {e}", c.out.display()))?;
            for r in &runs {
                write_run(&c.out.join(r.summary.law.name()), r, !c.no_plots, c.arrow)?;
            }
            write_json(&c.out.join("compare.json"), &cmp)?;
            if !c.no_plots {
                let named: Vec<(String, &[tsmc_hil::run::Row])> = runs
                    .iter()
                    .map(|r| (r.summary.law.name().to_owned(), r.rows.as_slice()))
                    .collect();
                compare_figures(&c.out, &named)?;
            }
            print!("{}", compare_table(&cmp));
            println!("{}", cmp.no_adaptation_rule);
            println!(
                "wrote {}/compare.json and one folder a law",
                c.out.display()
            );
        }
    }
    Ok(code)
}

fn main() -> ExitCode {
    // Ctrl-C and SIGTERM ask every run and sweep to stop at its next check; what has
    // finished is written, marked `interrupted`
    let _ = ctrlc::set_handler(tsmc_hil::run::status::request_interrupt);
    // a negative number is a value (`--duration -5` is refused by its rule, naming
    // the key), never taken for a flag, in every subcommand as at the top
    let matches = Cli::command()
        .mut_subcommands(|sub| sub.allow_negative_numbers(true))
        .get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let out = cli.common.out.clone();
    match main_inner(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            // say so when an earlier run's files stay in the output folder, so that
            // they are not read as this run's
            let text = e.to_string();
            if RUN_FILES.iter().any(|f| out.join(f).exists()) && !text.contains("untouched") {
                eprintln!("{}", untouched(&out));
            }
            ExitCode::FAILURE
        }
    }
}
