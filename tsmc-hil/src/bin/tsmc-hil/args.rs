//! The command line: flags, subcommands, and the overrides and warnings they imply.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use tsmc_hil::link::qemu::Board;
use tsmc_hil::scenario::keys::toml_f64;
use tsmc_hil::{Law, LinkKind, Precision};

/// Runs the adaptive terminal sliding-mode controller of the paper on the simulated
/// two-link arm (the paper's Section 4 by default) and writes the trace, a summary and
/// the paper's Figures 2–4.
#[derive(Parser, Debug)]
#[command(version, about, allow_negative_numbers = true)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub common: Common,
}

#[derive(clap::Args, Debug, Clone)]
pub(crate) struct Common {
    /// Scenario file (TOML); default: the shipped Section 4 scenario
    /// (scenarios/section4.toml).
    #[arg(long, global = true)]
    pub scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, global = true, default_value = "out")]
    pub out: PathBuf,
    /// Override any scenario field, e.g. `--set plant.coulomb=[0.2,0.2]` or
    /// `--set sensor.seed=7` (repeatable; applied before the flags below).
    #[arg(long = "set", global = true, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Simulated time (s) [scenario: duration].
    #[arg(long, global = true)]
    pub duration: Option<f64>,
    /// Control period (s) [scenario: period].
    #[arg(long, global = true)]
    pub period: Option<f64>,
    /// Controller scalar type [scenario: precision].
    #[arg(long, global = true, value_parser = choice(&Precision::ALL, Precision::name))]
    pub precision: Option<Precision>,
    /// Control law [scenario: controller.law].
    #[arg(long, global = true, value_parser = choice(&Law::ALL, Law::name))]
    pub law: Option<Law>,
    /// Keep one trace row in N periods [scenario: decimate].
    #[arg(long, global = true)]
    pub decimate: Option<u32>,
    /// Switching gain on both joints [scenario: controller.rho].
    #[arg(long, global = true)]
    pub rho: Option<f64>,
    /// Weight of the prediction error γ [scenario: controller.gamma].
    #[arg(long, global = true)]
    pub gamma: Option<f64>,
    /// Sinusoidal disturbance amplitude on both joints (N m), at 2 and 3 rad/s
    /// [scenario: plant.disturbance].
    #[arg(long, global = true)]
    pub disturbance: Option<f64>,
    /// Sensor noise seed [scenario: sensor.seed].
    #[arg(long, global = true)]
    pub seed: Option<u64>,
    /// The path between sensor and controller: `uart` (the controller node behind the
    /// emulated serial link of the scenario's `[link]` table) or `ideal`.
    #[arg(long, global = true, default_value = "uart", value_parser = choice(&LinkKind::ALL, LinkKind::name))]
    pub link: LinkKind,
    /// Baud rate of the emulated UART [scenario: link.baud], or of the real port.
    #[arg(long, global = true)]
    pub baud: Option<u32>,
    /// Where the controller runs: `host` (the node in this process, behind `--link`) or
    /// `qemu` (the real firmware, tsmc-fw, under qemu-system-arm, in lock step).
    #[arg(long, global = true, value_enum, default_value = "host")]
    pub controller: ControllerKind,
    /// The board the firmware is built for with `--controller qemu`: `mps2` (QEMU's
    /// mps2-an386) or `f405` (the STM32F405 of ODrive v3, as QEMU's netduinoplus2)
    /// [default: mps2].
    #[arg(long, global = true, value_parser = parse_board)]
    pub board: Option<Board>,
    /// Serial port or pty for `--link serial` (and for `node`).
    #[arg(long, global = true)]
    pub port: Option<String>,
    /// Do not draw the figures.
    #[arg(long, global = true)]
    pub no_plots: bool,
    /// Keep only a bounded copy of the trace in memory (trace.csv is written as the run
    /// goes either way; with --arrow, trace.arrow then is too): memory stays bounded
    /// for a run of any length; the figures are drawn from at most 200,000 evenly
    /// spaced rows.
    #[arg(long, global = true)]
    pub stream_trace: bool,
    /// Also write trace.arrow: the same columns as an Apache Arrow IPC file (Feather
    /// v2), typed, each value in its own precision, for pandas/polars/pyarrow.
    #[arg(long, global = true)]
    pub arrow: bool,
    /// No progress bar.
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Pace the plant to the wall clock (`--link serial`, or `--controller qemu` with QEMU
    /// free-running: the firmware on its own clock, its watchdog active): one period of
    /// wall time a period, the measurement sent at each deadline, the command applied
    /// when it arrives within the period (or later, with `link.late_policy = "apply"`)
    /// and the arm moving on without it; the summary reports
    /// the latency and period-jitter histograms, misses and the host's own overruns,
    /// and the run writes realtime.png.
    #[arg(long, global = true)]
    pub realtime: bool,
    /// Record every frame of the link, both directions, with its time, decoded content
    /// and raw bytes, into this MCAP file (Foxglove Studio, the `mcap` Python package;
    /// replay it with `tsmc-hil replay FILE`). The run command only.
    #[arg(long, global = true, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
}

fn parse_board(name: &str) -> Result<Board, String> {
    Board::from_name(name).map_err(|e| e.to_string())
}

#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ControllerKind {
    /// In this process.
    Host,
    /// The firmware under QEMU (processor in the loop).
    Qemu,
}

// parsed once a process: the size of the largest variant does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// Run one scenario (the default).
    Run,
    /// Run the paper's law and the baselines (linear surface, tracking-error
    /// adaptation only, no adaptation with a raised switching gain) and compare.
    Compare,
    /// Run a grid of scenario overrides in parallel on all cores: `--vary
    /// key=start:stop:count` (or `key=v1,v2,...`), an axis each, any scenario field;
    /// writes sweep.csv and sweep.png (line plots for one axis, heat maps for two).
    #[command(subcommand_negates_reqs = true, args_conflicts_with_subcommands = true)]
    Sweep {
        /// Merge the part files of a sharded sweep.
        #[command(subcommand)]
        merge: Option<SweepCommand>,
        /// An axis (repeat for more; a key once).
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
        #[arg(long, value_delimiter = ',', value_parser = choice(&Law::ALL, Law::name))]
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
pub(crate) enum SweepCommand {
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

impl Common {
    /// The overrides of `--set` and of the flags, in that order.
    pub fn overrides(&self) -> Vec<String> {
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
            self.precision.map(|p| format!("\"{}\"", p.name())),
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
}

/// `"N,N"` as two whole numbers.
pub(crate) fn parse_pair(text: &str) -> Result<[u32; 2], String> {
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
pub(crate) fn warnings(c: &Common, command: &Command) -> Vec<String> {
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

/// A flag's value, one of `all` by its name: clap lists the names in the help and
/// refuses any other (the library's types carry no clap derive).
fn choice<T: Copy + Send + Sync + 'static>(
    all: &'static [T],
    name: fn(T) -> &'static str,
) -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser as _;
    let names: Vec<&'static str> = all.iter().map(|x| name(*x)).collect();
    clap::builder::PossibleValuesParser::new(names).try_map(move |text: String| {
        all.iter()
            .copied()
            .find(|x| name(*x) == text)
            .ok_or_else(|| format!("`{text}` is not a choice"))
    })
}
