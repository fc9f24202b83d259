//! The commands of `tsmc-hil` as library calls, for the CLI and the Python package
//! alike: each takes a validated scenario (or study), writes its files into a folder
//! and returns [`Done`] — the report, the headline of a run that failed, the exit
//! status. The binary parses its flags into these calls and prints what they return;
//! it holds no work of its own.
//!
//! ```no_run
//! use tsmc_hil::command::{run, RunOptions};
//! use tsmc_hil::{Experiment, NoProgress, Scenario, Target};
//!
//! let scenario = Scenario::section4().with(&["duration = 2"])?;
//! let experiment = Experiment::new(scenario, Target::Uart)?;
//! let options = RunOptions { plots: false, ..RunOptions::default() };
//! let done = run(&experiment, "out".as_ref(), &options, &NoProgress)?;
//! print!("{}", done.text); // the summary table and the files written
//! std::process::exit(done.exit.into()); // 0: ok; 3: diverged; …
//! # Ok::<(), tsmc_hil::Error>(())
//! ```

mod convergence;
mod excitation;
mod node;
mod optimise;
mod replay;
mod run;
mod sweep;

pub use crate::report::{Done, EXIT_FAILED, EXIT_MISMATCH};
pub use convergence::{convergence, convergence_inputs};
pub use excitation::excitation;
pub use node::{node, NodeOptions};
pub use optimise::optimise_reference;
pub use replay::{replay, ReplayAgainst};
pub use run::{compare, run, RunOptions};
pub use sweep::{merge, sweep, SweepPlan};
