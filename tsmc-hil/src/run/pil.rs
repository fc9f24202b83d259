//! Processor in the loop: the real firmware (`tsmc-fw`) under `qemu-system-arm`
//! ([`crate::link::qemu`]), run in lock step like Embedded Coder's PIL (plant step,
//! measurement out, command back), or free-running against the plant paced to the wall
//! clock (`--realtime`), the firmware on its own clock with its watchdog active.

use std::time::Duration;

use super::{run_watched, RunResult, Watch};
use crate::link::qemu::{build, Board, Firmware, Qemu, SPATIAL_JOINTS};
use crate::link::SerialLink;
use crate::scenario::arm::Arm;
use crate::scenario::{ArmSpec, ParameterSet, Precision, Scenario};
use crate::Error;

/// Whether the firmware can run `scenario`: it runs `f32`, and has a build for the
/// two-link model (28), for each planar chain of 1 to 6 links and for the spatial
/// chains of 6 and 7 joints (either parameter set, with or without friction columns);
/// the arm's geometry
/// and the reference trajectory (any sum of two sines a joint: the `sines` and
/// `fourier` kinds) go over the wire.
pub fn check(scenario: &Scenario) -> Result<(), Error> {
    firmware_of(scenario)?;
    if scenario.precision != Precision::F32 {
        return Err(Error::Link(
            "the firmware runs f32: use --precision f32".into(),
        ));
    }
    on_arm!(scenario, {}, |s, _arm: A, N, Q| -> Result<(), Error> {
        crate::link::serial::trajectory_of::<N>(s).map(|_| ())
    })?
}

/// The firmware build for `scenario`'s arm: the two-link build, the planar chain's of
/// its links, or a URDF (spatial) chain's of its joints (6 or 7), parameter set and
/// friction columns.
pub fn firmware_of(scenario: &Scenario) -> Result<Firmware, Error> {
    match &scenario.arm {
        ArmSpec::TwoLink(_) => Ok(Firmware::TwoLink),
        ArmSpec::Planar(p) => Ok(Firmware::Planar(p.links.len())),
        ArmSpec::Urdf(u) => {
            let joints = u.chain()?.joints.len();
            if !SPATIAL_JOINTS.contains(&joints) {
                return Err(Error::Link(format!(
                    "the firmware has spatial builds for chains of {SPATIAL_JOINTS:?} joints, \
                     none for this arm's {joints}: run it on the emulated or ideal link \
                     (--link uart or ideal)"
                )));
            }
            Ok(Firmware::Spatial {
                joints,
                full: u.parameter_set == ParameterSet::Full,
                friction: u.friction,
            })
        }
    }
}

/// Runs `scenario` with its controller in the firmware for `board` under QEMU, in lock
/// step or (`realtime`) free-running against the plant paced to the wall clock: the
/// two-link arm on the default build, a planar chain of `N` links on the `planarN`
/// build (what the firmware cannot run is refused by [`check`], with the reason).
pub fn run(
    scenario: &Scenario,
    board: Board,
    realtime: bool,
    watch: &Watch<'_>,
) -> Result<RunResult, Error> {
    scenario.check()?;
    check(scenario)?;
    on_arm!(scenario, { board: Board = board, realtime: bool = realtime, watch: &'v Watch<'v> = watch }, |s, arm: A, N, Q| -> Result<RunResult, Error> {
        in_the_loop(
            s,
            arm,
            board,
            firmware_of(s)?,
            realtime,
            watch,
        )
    })?
}

/// The shortest period at which free-running QEMU carries a measurement and its
/// command on time most of the time (s), measured on this project's machine: QEMU's
/// UART models (mps2's CMSDK UART, the STM32's USART) hold one received byte, and QEMU
/// hands the next one over once an iteration of its I/O loop, about 55 µs a byte here:
/// a 29-byte measurement takes 1.6 ms to arrive. An event-triggered node answered 92 %
/// of its periods on time at 5 ms, all at 10 ms; a time-triggered one, whose command
/// waits for its tick, 82 % at 10 ms and none at 5 ms.
pub const FREE_RUNNING_MIN_PERIOD: f64 = 5e-3;

/// Why free-running QEMU cannot keep `scenario`'s period, if it cannot.
pub fn free_running_feasibility(scenario: &Scenario) -> Option<String> {
    (scenario.period < FREE_RUNNING_MIN_PERIOD).then(|| {
        format!(
            "warning: free-running QEMU delivers about a byte every 55 µs to the firmware's \
             UART (one received byte a QEMU I/O-loop iteration), so a 29-byte measurement \
             needs about 1.6 ms: at a period of {:.1} ms most commands will be late; {:.0} ms \
             or more keeps most on time (--set period=0.01, link.late_policy=\"apply\" for a \
             time-triggered node)",
            scenario.period * 1e3,
            FREE_RUNNING_MIN_PERIOD * 1e3
        )
    })
}

fn in_the_loop<A: Arm<N, Q>, const N: usize, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    board: Board,
    which: Firmware,
    realtime: bool,
    watch: &Watch<'_>,
) -> Result<RunResult, Error> {
    let progress = watch.progress;
    progress.set_message("building the firmware");
    let elf = build(board, which)?;
    let mut lc = scenario.link.clone();
    let qemu = if realtime {
        // the firmware keeps wall time: its watchdog and telemetry rate are the
        // scenario's, as on a board (every byte counts on QEMU's slow UART)
        Qemu::start_free_running(board, &elf)?
    } else {
        // lock step: the firmware's virtual clock runs with its instruction count, not
        // with the plant's time, so its watchdog is parked. The Telemetry rate is the
        // scenario's, and the profile covers the periods a Telemetry reports: each
        // carries the previous period's parts, so `telemetry_every = 1` profiles every
        // period, each with its own Telemetry, and `k ≥ 2` one period in k, periods
        // that sent none (a real run's); a scenario that sends none (0) is profiled
        // every period
        lc.watchdog_periods = u16::MAX;
        if lc.telemetry_every == 0 {
            lc.telemetry_every = 1;
        }
        Qemu::start(board, &elf)?
    };
    let stream = qemu
        .stream
        .try_clone()
        .map_err(|e| Error::Firmware(e.to_string()))?;
    let mut link =
        SerialLink::<_, N, Q>::for_scenario(stream, scenario, &arm, &lc, Duration::from_secs(10))?;
    link = link.labelled(match (board, realtime) {
        (Board::Mps2, false) => "qemu-mps2",
        (Board::F405, false) => "qemu-f405",
        (Board::Mps2, true) => "qemu-mps2 free-running",
        (Board::F405, true) => "qemu-f405 free-running",
    });
    if realtime {
        // free-running, a SysTick tick is time, not instructions: report nanoseconds
        link = link
            .realtime(scenario.period, lc.late_policy)
            .with_step_profile(board.instructions_per_tick(), FREE_RUNNING);
        progress.set_message("processor in the loop, free-running in real time");
    } else {
        link = link.with_step_profile(board.instructions_per_tick(), unit(board));
        progress.set_message("processor in the loop");
    }
    let r = run_watched(scenario, arm, &mut link, watch)?;
    drop(qemu);
    Ok(r)
}

/// How the firmware's counts were made when QEMU runs free.
const FREE_RUNNING: &str =
    "nanoseconds of QEMU's virtual clock, free-running (the host's time under emulation, not instructions)";

/// How the firmware's counts were made on `board`.
fn unit(board: Board) -> &'static str {
    match board {
        Board::Mps2 => "instructions: SysTick ticks x 40 under -icount shift=0 (mps2-an386)",
        Board::F405 => {
            "instructions: SysTick ticks x 1000/168 under -icount shift=0 (netduinoplus2, STM32F405)"
        }
    }
}
