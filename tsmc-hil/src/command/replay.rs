//! `tsmc-hil replay`: a recording's frames into a node, every command compared.

use std::path::Path;

use crate::link::qemu::Board;
use crate::report::{Done, EXIT_MISMATCH};
use crate::run::replay::{against_firmware, against_host, Recording};
use crate::Error;

/// Which node a recording is replayed against.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReplayAgainst {
    /// The host's node (the firmware's code, in this process).
    Host,
    /// The firmware under QEMU on this board.
    Firmware(Board),
}

/// Feeds the frames the node received in the recording `file`, in order, into a node
/// and compares every command it sends with the recorded one bit for bit; the text
/// names the first mismatch (seq, field, both values); writes `replay.json` into
/// `out`. The exit status is 0 when every command is identical, [`EXIT_MISMATCH`]
/// otherwise.
pub fn replay(file: &Path, against: ReplayAgainst, out: &Path) -> Result<Done, Error> {
    let rec = Recording::read(file)?;
    let report = match against {
        ReplayAgainst::Host => against_host(&rec, &|_| {})?,
        ReplayAgainst::Firmware(board) => against_firmware(&rec, board)?,
    };
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    crate::report::write_json(&out.join("replay.json"), &report)?;
    Ok(Done {
        headline: None,
        text: crate::report::replay_lines(file, &rec, &report),
        exit: if report.passed() { 0 } else { EXIT_MISMATCH },
    })
}
