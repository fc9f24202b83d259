//! What a long call reports while it runs: how far it is, what it is doing, and notes
//! for the person watching. The library draws nothing itself; the CLI shows a
//! progress bar behind this trait, the Python package and the tests pass
//! [`NoProgress`].

/// Receives a call's progress. Every method has a default, so an implementation
/// takes only what it shows. Implementations are shared by the threads of a sweep
/// (hence `Sync`) and must not block for long.
///
/// ```
/// use std::sync::atomic::{AtomicU64, Ordering};
/// use tsmc_hil::{Experiment, Progress, Scenario, Target, Watch};
///
/// /// Counts the steps a run reports.
/// struct Steps(AtomicU64);
/// impl Progress for Steps {
///     fn set_position(&self, done: u64) {
///         self.0.store(done, Ordering::Relaxed);
///     }
/// }
///
/// let scenario = Scenario::section4().with(&["duration = 0.5"])?;
/// let steps = Steps(AtomicU64::new(0));
/// Experiment::new(scenario, Target::Ideal)?.run(&Watch::new(&steps))?;
/// assert_eq!(steps.0.load(Ordering::Relaxed), 500); // 0.5 s at 1 ms
/// # Ok::<(), tsmc_hil::Error>(())
/// ```
pub trait Progress: Sync {
    /// The work has `total` units (steps of a run, runs of a sweep).
    fn set_length(&self, total: u64) {
        let _ = total;
    }

    /// `done` units of the work are finished.
    fn set_position(&self, done: u64) {
        let _ = done;
    }

    /// What is being done now ("building the firmware", "sweep (paper)").
    fn set_message(&self, message: &str) {
        let _ = message;
    }

    /// A line for the person watching (a failed run of a sweep, a resume with nothing
    /// to resume), never lost: by default written to standard error.
    fn note(&self, line: &str) {
        eprintln!("{line}");
    }
}

/// No progress shown; notes still go to standard error.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}
