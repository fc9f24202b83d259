//! A run set up once: a validated [`Scenario`] and the [`Target`] its controller runs
//! on, checked together before anything starts, so that every client (the CLI, the
//! sweep, the Python package, the tests) runs the same value the same way.

use std::time::Duration;

use crate::run::Progress;
use serde::Serialize;
use tsmc_core::Real;

use super::{run_watched, RunResult, Watch};
use crate::link::qemu::Board;
use crate::link::{EmulatedLink, IdealLink, SerialLink};
use crate::scenario::arm::Arm;
use crate::scenario::{Precision, Scenario};
use crate::Error;

/// Which path the runner uses between sensor and controller (the CLI's `--link`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinkKind {
    /// The controller stepped in place: no delay, no loss.
    Ideal,
    /// The controller node behind the emulated UART of the scenario's `[link]`.
    Uart,
    /// A real serial port or pty (`--port`), in lock step.
    Serial,
}

impl LinkKind {
    /// Every kind, as the CLI lists them.
    pub const ALL: [LinkKind; 3] = [LinkKind::Ideal, LinkKind::Uart, LinkKind::Serial];

    /// The name as the CLI and a study file spell it: `ideal`, `uart`, `serial`.
    pub fn name(self) -> &'static str {
        match self {
            LinkKind::Ideal => "ideal",
            LinkKind::Uart => "uart",
            LinkKind::Serial => "serial",
        }
    }
}

impl std::str::FromStr for LinkKind {
    type Err = Error;

    /// `ideal`, `uart` (or its alias `emulated`), `serial`.
    fn from_str(name: &str) -> Result<LinkKind, Error> {
        match name {
            "ideal" => Ok(LinkKind::Ideal),
            "uart" | "emulated" => Ok(LinkKind::Uart),
            "serial" => Ok(LinkKind::Serial),
            other => Err(Error::Input {
                field: "link".into(),
                message: format!("`{other}` given, must be one of ideal, emulated (uart), serial"),
            }),
        }
    }
}

/// Where the controller runs, and the path to it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// In this process, stepped in place (no delay, no loss).
    Ideal,
    /// In this process, the node behind the emulated UART of the scenario's `[link]`.
    Uart,
    /// The node (a board, or `tsmc-hil node`) at the far end of a serial port or pty,
    /// in lock step, or paced to the wall clock ([`crate::link::Pace`]).
    Serial {
        /// The port's path.
        port: String,
        /// Its baud rate.
        baud: u32,
        /// Paced to the wall clock (`--realtime`) instead of lock step.
        realtime: bool,
    },
    /// The real firmware (`tsmc-fw`), built for a board, under `qemu-system-arm`: in
    /// lock step (`-icount shift=0`), or free-running and paced to the wall clock.
    Qemu {
        /// The board the firmware is built for.
        board: Board,
        /// Free-running QEMU (no instruction counting: the guest's clock is the host's)
        /// with the plant paced to the wall clock (`--realtime`) instead of lock step.
        realtime: bool,
    },
}

impl Target {
    /// The target of a [`LinkKind`] that needs no port; `Serial` needs one.
    pub fn of(kind: LinkKind) -> Result<Target, Error> {
        match kind {
            LinkKind::Ideal => Ok(Target::Ideal),
            LinkKind::Uart => Ok(Target::Uart),
            LinkKind::Serial => Err(Error::Link(
                "the serial link needs a port: use --port PATH".into(),
            )),
        }
    }
}

/// A scenario and its target, checked together: the one value every client runs.
#[derive(Debug, Clone)]
pub struct Experiment {
    scenario: Scenario,
    target: Target,
}

/// How long a lock-step host waits for a serial node's answer.
const SERIAL_TIMEOUT: Duration = Duration::from_secs(2);

impl Experiment {
    /// Checks that `target` can run `scenario`: the node on a port and the firmware run
    /// `f32` (a node on a port refuses, by name, a Hello for another arm than its own;
    /// the firmware has a build for the two-link model and for each planar chain; the
    /// geometry and the reference go to either over the wire). The scenario is checked
    /// again ([`Scenario::check`]): one changed field by field after it was made is
    /// refused here, naming the field.
    pub fn new(scenario: Scenario, target: Target) -> Result<Experiment, Error> {
        scenario.check()?;
        if target == Target::Ideal && scenario.link.node_step == crate::link::NodeStep::Timer {
            return Err(Error::Input {
                field: "link.node_step".into(),
                message: "\"timer\" needs a node, and the ideal link has none (it steps the \
                          controller in place): use --link uart, serial or --controller qemu"
                    .into(),
            });
        }
        match &target {
            Target::Ideal | Target::Uart => {}
            Target::Serial { .. } => {
                if scenario.precision != Precision::F32 {
                    return Err(Error::Link(
                        "the node on the port runs f32: use --precision f32".into(),
                    ));
                }
            }
            Target::Qemu { .. } => super::pil::check(&scenario)?,
        }
        Ok(Experiment { scenario, target })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The target.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// Why the scenario's emulated link cannot carry a round trip in one period, if it
    /// cannot (see [`EmulatedLink::feasibility`]), or why free-running QEMU cannot at
    /// this period ([`super::pil::free_running_feasibility`]); `None` otherwise.
    pub fn feasibility(&self) -> Result<Option<String>, Error> {
        if let Target::Qemu { realtime: true, .. } = self.target {
            return Ok(super::pil::free_running_feasibility(&self.scenario));
        }
        if self.target != Target::Uart {
            return Ok(None);
        }
        on_arm!(
            &self.scenario,
            {},
            |s, arm: A, N, Q| -> Result<Option<String>, Error> {
                let link = EmulatedLink::new(
                    arm.model::<f32>(),
                    &s.config::<f32, N, Q>()?,
                    s.reference::<N>()?,
                    s.period,
                    s.duration,
                    s.link.clone(),
                )?;
                Ok(link.feasibility())
            }
        )?
    }

    /// Runs it. A run that starts and then fails returns `Ok` with its
    /// [`crate::Status`]; `Err` is what stops it before it starts.
    pub fn run(&self, watch: &Watch<'_>) -> Result<RunResult, Error> {
        let s = &self.scenario;
        match &self.target {
            Target::Qemu { board, realtime } => super::pil::run(s, *board, *realtime, watch),
            Target::Serial {
                port,
                baud,
                realtime,
            } => {
                on_arm!(s, { port: &'v str = port, baud: u32 = *baud, realtime: bool = *realtime, watch: &'v Watch<'v> = watch }, |s, arm: A, N, Q| -> Result<RunResult, Error> {
                    if realtime {
                        // paced to the wall clock, the port's rate must carry a period's
                        // frames (in lock step a slow port only slows the run)
                        crate::link::emulated::capacity::<N, Q>(&s.link, baud, s.period, "--baud")?;
                    }
                    let mut port = crate::link::serial::open_port(port, baud)?;
                    if realtime {
                        // reads poll the port for at most 1 ms (the Unix driver's
                        // poll granularity) so that a wait ends close to the period's
                        // end
                        port.set_timeout(Duration::from_millis(1)).map_err(|e| {
                            Error::Link(format!("setting the port's read timeout: {e}"))
                        })?;
                    }
                    let mut link = SerialLink::<_, N, Q>::for_scenario(
                        port,
                        s,
                        &arm,
                        &s.link,
                        SERIAL_TIMEOUT,
                    )?;
                    if realtime {
                        link = link.realtime(s.period, s.link.late_policy);
                    }
                    run_watched(s, arm, &mut link, watch)
                })?
            }
            Target::Ideal | Target::Uart => {
                on_arm!(s, { uart: bool = self.target == Target::Uart, watch: &'v Watch<'v> = watch }, |s, arm: A, N, Q| -> Result<RunResult, Error> {
                    match s.precision {
                        Precision::F32 => in_process::<f32, A, N, Q>(s, arm, uart, watch),
                        Precision::F64 => in_process::<f64, A, N, Q>(s, arm, uart, watch),
                    }
                })?
            }
        }
    }
}

/// Runs `scenario` on `arm` in this process, the controller in `T`: stepped in place,
/// or behind the emulated UART when `uart`.
fn in_process<T: Real, A: Arm<N, Q>, const N: usize, const Q: usize>(
    scenario: &Scenario,
    arm: A,
    uart: bool,
    watch: &Watch<'_>,
) -> Result<RunResult, Error> {
    let config = scenario.config::<T, N, Q>()?;
    let reference = scenario.reference::<N>()?;
    let model = arm.model::<T>();
    let (p, d) = (scenario.period, scenario.duration);
    if uart {
        let mut l = EmulatedLink::new(model, &config, reference, p, d, scenario.link.clone())?;
        run_watched(scenario, arm, &mut l, watch)
    } else {
        let mut l = IdealLink::new(model, config, reference, p)?;
        run_watched(scenario, arm, &mut l, watch)
    }
}

/// Runs `scenario` through `link` in this process, without a progress bar: the
/// library's one-call entry.
///
/// ```
/// use tsmc_hil::{simulate, LinkKind, Scenario, Status};
///
/// let scenario = Scenario::section4().with(&["duration = 0.5"])?;
/// let run = simulate(&scenario, LinkKind::Ideal)?;
/// assert_eq!(run.summary.outcome.status, Status::Ok);
/// assert_eq!(run.summary.steps, 500); // Ts = 1 ms
/// let trace = run.trace();
/// assert_eq!(trace.t.len(), trace.rows);
/// # Ok::<(), tsmc_hil::Error>(())
/// ```
pub fn simulate(scenario: &Scenario, link: LinkKind) -> Result<RunResult, Error> {
    Experiment::new(scenario.clone(), Target::of(link)?)?.run(&Watch::new(&super::NoProgress))
}

/// Runs `scenario` through `kind` of link, ticking `progress`; returns the run and the
/// emulated link's feasibility warning, if any.
pub fn run_with(
    scenario: &Scenario,
    kind: LinkKind,
    progress: &dyn Progress,
) -> Result<(RunResult, Option<String>), Error> {
    let x = Experiment::new(scenario.clone(), Target::of(kind)?)?;
    let warning = x.feasibility()?;
    Ok((x.run(&Watch::new(progress))?, warning))
}
