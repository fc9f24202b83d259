//! Processor in the loop: the real firmware (`tsmc-fw`) under `qemu-system-arm`
//! ([`crate::link::qemu`]), run in lock step like Embedded Coder's PIL: plant step,
//! measurement out, command back.

use std::time::Duration;

use super::{run_watched, RunResult, Watch};
use crate::link::emulated::hello_of;
use crate::link::qemu::{build, Board, Firmware, Qemu};
use crate::link::SerialLink;
use crate::scenario::arm::Arm;
use crate::scenario::{ArmSpec, Precision, Scenario};
use crate::Error;

/// Whether the firmware can run `scenario`: it is built for `f32` and the two-link
/// model (28) (or, in its `planar` build, a planar chain of two links); the reference
/// trajectory goes over the wire (any sum of two sines a joint).
pub fn check(scenario: &Scenario) -> Result<(), Error> {
    if scenario.precision != Precision::F32 {
        return Err(Error::Link(
            "the firmware runs f32: use --precision f32".into(),
        ));
    }
    crate::link::serial::trajectory_of::<2>(scenario)?;
    if let ArmSpec::Planar(p) = &scenario.arm {
        if p.links.len() != 2 {
            return Err(Error::Link(
                "the planar firmware is built for two links".into(),
            ));
        }
    }
    Ok(())
}

/// Runs `scenario` with its controller in the firmware for `board` under QEMU, in lock
/// step: the two-link arm on the default build, a planar two-link arm on the `planar`
/// build (other scenarios are refused by [`check`], with the reason).
pub fn run(scenario: &Scenario, board: Board, watch: &Watch<'_>) -> Result<RunResult, Error> {
    check(scenario)?;
    match &scenario.arm {
        ArmSpec::TwoLink(a) => lock_step::<_, 7>(scenario, *a, board, Firmware::TwoLink, watch),
        ArmSpec::Planar(p) => {
            let arm = p
                .chain::<2>()
                .ok_or_else(|| Error::Link("the planar firmware is built for two links".into()))?;
            lock_step::<_, 6>(scenario, arm, board, Firmware::Planar, watch)
        }
    }
}

fn lock_step<A: Arm<2, Q>, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    board: Board,
    which: Firmware,
    watch: &Watch<'_>,
) -> Result<RunResult, Error> {
    let progress = watch.progress;
    progress.set_message("building the firmware");
    let elf = build(board, which)?;
    let qemu = Qemu::start(board, &elf)?;
    let mut lc = scenario.link.clone();
    // lock step: the firmware's virtual clock runs with its instruction count, not with
    // the plant's time, so its watchdog is parked
    lc.watchdog_periods = u16::MAX;
    lc.telemetry_every = 1;
    let config = scenario.config::<f32, 2, Q>()?;
    let hello = hello_of(&config, scenario.period, &lc);
    let stream = qemu
        .stream
        .try_clone()
        .map_err(|e| Error::Firmware(e.to_string()))?;
    let trajectory = crate::link::serial::trajectory_of::<2>(scenario)?;
    let mut link =
        SerialLink::<_, 2, Q>::new(stream, hello, Some(trajectory), Duration::from_secs(10))?
            .with_step_profile(board.instructions_per_tick(), unit(board));
    progress.set_message("processor in the loop");
    let r = run_watched(scenario, arm, &mut link, watch)?;
    drop(qemu);
    Ok(r)
}

/// How the firmware's counts were made on `board`.
fn unit(board: Board) -> &'static str {
    match board {
        Board::Mps2 => "instructions: SysTick ticks x 40 under -icount shift=0 (mps2-an386)",
        Board::F405 => {
            "instructions: SysTick ticks x 1000/168 under -icount shift=0 (netduinoplus2, STM32F405)"
        }
    }
}
