//! The terminal's progress bar behind the library's [`Progress`]: indicatif stays in
//! the binary.

use indicatif::{ProgressBar, ProgressStyle};
use tsmc_hil::Progress;

/// A progress bar on standard error, or none (`--quiet`).
pub(crate) struct Bar(ProgressBar);

impl Bar {
    /// A bar with the elapsed time, the fraction done and the message; hidden if
    /// `quiet`.
    pub fn new(quiet: bool) -> Bar {
        if quiet {
            return Bar(ProgressBar::hidden());
        }
        let bar = ProgressBar::new(0);
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {percent:>3}% {msg}",
        ) {
            bar.set_style(style);
        }
        Bar(bar)
    }

    /// Removes the bar from the terminal.
    pub fn clear(&self) {
        self.0.finish_and_clear();
    }
}

impl Progress for Bar {
    fn set_length(&self, total: u64) {
        self.0.set_length(total);
    }

    fn set_position(&self, done: u64) {
        self.0.set_position(done);
    }

    fn set_message(&self, message: &str) {
        self.0.set_message(message.to_owned());
    }

    fn note(&self, line: &str) {
        // above the bar, which is drawn again below it
        self.0.suspend(|| eprintln!("{line}"));
    }
}
