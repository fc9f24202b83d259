//! `tsmc-hil`: the paper's experiment from the command line. This binary parses its
//! flags ([`args`]) into calls of the library's [`tsmc_hil::command`]s and prints what
//! they return; the work, the files and the exit statuses are the library's.

mod args;
mod bar;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches};
use tsmc_hil::command::{self, Done, NodeOptions, ReplayAgainst, RunOptions, SweepPlan};
use tsmc_hil::scenario::exciting::DesignOptions;
use tsmc_hil::study::sweep::{Axis, Shard};
use tsmc_hil::study::{Durable, Study};
use tsmc_hil::{Experiment, LinkKind, Scenario, Target};

use args::{parse_pair, warnings, Cli, Command, Common, ControllerKind, SweepCommand};
use bar::Bar;

type Failure = Box<dyn std::error::Error>;

/// Prints to stdout; a closed pipe (`| head`) ends the output quietly instead of
/// panicking.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

fn main() -> ExitCode {
    // Ctrl-C and SIGTERM ask every run and sweep to stop at its next check; what has
    // finished is written, marked `interrupted`
    let _ = ctrlc::set_handler(tsmc_hil::run::request_interrupt);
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
    match dispatch(cli) {
        Ok(done) => {
            if let Some(h) = &done.headline {
                // first, on both streams: a failed run must not read as a success
                eprintln!("{h}");
                say!("{h}\n");
            }
            say!("{}", done.text);
            ExitCode::from(done.exit)
        }
        Err(e) => {
            eprintln!("error: {e}");
            // say so when an earlier run's files stay in the output folder, so that
            // they are not read as this run's
            let left = tsmc_hil::report::RUN_FILES
                .iter()
                .any(|f| out.join(f).exists());
            if left && !e.to_string().contains("untouched") {
                eprintln!("{}", tsmc_hil::report::untouched(&out));
            }
            ExitCode::from(command::EXIT_FAILED)
        }
    }
}

/// `tsmc-hil keys`: the key table.
fn keys() -> Done {
    Done {
        headline: None,
        text: tsmc_hil::scenario::keys::table(),
        exit: 0,
    }
}

/// The command the flags name, run.
fn dispatch(cli: Cli) -> Result<Done, Failure> {
    let c = &cli.common;
    let command = cli.command.unwrap_or(Command::Run);
    // the key table needs no scenario (a broken one must not hide it)
    if let Command::Keys = command {
        return Ok(keys());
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
    let bar = Bar::new(c.quiet);
    let plots = !c.no_plots;
    let done = match command {
        Command::Keys => Ok(keys()),
        Command::Run => {
            let experiment = Experiment::new(scenario, target(c)?)?;
            command::run(&experiment, &c.out, &run_options(c), &bar)
        }
        Command::Compare => command::compare(&scenario, &c.out, &run_options(c), &bar),
        Command::Excitation => command::excitation(&scenario, &c.out, plots, &bar),
        Command::Replay { file } => {
            let against = match c.controller {
                ControllerKind::Host => ReplayAgainst::Host,
                ControllerKind::Qemu => ReplayAgainst::Firmware(c.board.unwrap_or_default()),
            };
            command::replay(&file, against, &c.out)
        }
        Command::Convergence { scenarios } => {
            let inputs = command::convergence_inputs(&scenarios, &c.overrides())?;
            command::convergence(&inputs, &c.out, plots)
        }
        Command::OptimiseReference {
            base_period,
            harmonics,
            samples,
            evaluations,
            seed,
            name,
        } => {
            let harmonics = harmonics
                .iter()
                .map(|h| parse_pair(h))
                .collect::<Result<_, _>>()?;
            let options = DesignOptions {
                base_period,
                harmonics,
                samples,
                evaluations,
                seed,
            };
            let file = c.scenario.as_deref();
            command::optimise_reference(&scenario, file, &options, name.as_deref(), &c.out)
        }
        Command::Node { max_idle } => {
            let baud = c.baud.unwrap_or(tsmc_hil::link::DEFAULT_BAUD);
            let options = NodeOptions {
                port: c.port.clone(),
                baud,
                max_idle,
            };
            command::node(&scenario, &options, &mut |line| say!("{line}\n"))
        }
        Command::Sweep {
            merge: Some(SweepCommand::Merge { dir, stem }),
            ..
        } => command::merge(&dir, &stem, plots),
        Command::Sweep {
            merge: None,
            vary,
            study,
            sample,
            runs,
            sample_seed,
            shard,
            shards,
            laws,
            resume,
            cell_limit,
        } => {
            // one study value, whichever way it is given (a file, --vary, --sample)
            let study = match study {
                Some(file) => Study::load(&file)?.with_overrides(&c.overrides())?,
                None if sample.is_empty() => {
                    let axes = vary
                        .iter()
                        .map(|v| Axis::parse(v))
                        .collect::<Result<_, _>>()?;
                    Study::grid(&scenario, axes, c.link)?
                }
                None => {
                    let runs = runs.unwrap_or(0);
                    Study::monte_carlo(&scenario, &sample, runs, sample_seed, c.link)?
                }
            };
            let shard = Shard::resolve(shard.as_deref(), shards, &|k| std::env::var(k).ok())?;
            let limit = tsmc_hil::study::sweep::cell_limit(cell_limit, "--cell-limit")?;
            let how = Durable {
                shard,
                resume,
                limit,
            };
            command::sweep(
                &SweepPlan {
                    study,
                    laws,
                    how,
                    plots,
                },
                &c.out,
                &bar,
            )
        }
    };
    bar.clear();
    Ok(done?)
}

/// Where `run` puts the controller: `--controller`, `--link`, `--port`, `--realtime`.
fn target(c: &Common) -> Result<Target, Failure> {
    let target = match (c.controller, c.link) {
        (ControllerKind::Qemu, _) => Target::Qemu {
            board: c.board.unwrap_or_default(),
            realtime: c.realtime,
        },
        (ControllerKind::Host, LinkKind::Serial) => Target::Serial {
            port: c.port.clone().ok_or("--link serial needs --port PATH")?,
            baud: c.baud.unwrap_or(tsmc_hil::link::DEFAULT_BAUD),
            realtime: c.realtime,
        },
        (ControllerKind::Host, kind) => Target::of(kind)?,
    };
    if c.realtime && !matches!(target, Target::Serial { .. } | Target::Qemu { .. }) {
        return Err(
            "--realtime needs --link serial --port PATH (a board, or `tsmc-hil node` \
                    on a pty) or --controller qemu (free-running); the ideal and emulated \
                    links run in virtual time"
                .into(),
        );
    }
    Ok(target)
}

/// What `run` and `compare` write besides the trace and the summary.
fn run_options(c: &Common) -> RunOptions {
    RunOptions {
        plots: !c.no_plots,
        arrow: c.arrow,
        stream_trace: c.stream_trace,
        record: c.record.clone(),
    }
}
