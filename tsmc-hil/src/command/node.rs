//! `tsmc-hil node`: the controller node served on a port, as a board would.

use std::time::Duration;

use crate::link::serial::{node_summary, open_port, serve};
use crate::report::Done;
use crate::scenario::{ArmSpec, Scenario};
use crate::Error;

/// Where and how long the node serves.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeOptions {
    /// The serial port or pty; `None`: a pty of its own (Unix), whose path is handed
    /// to `serving` before the node starts.
    pub port: Option<String>,
    /// The port's baud rate.
    pub baud: u32,
    /// Seconds without a byte before the node gives up: 0 < s ≤ 86,400.
    pub max_idle: f64,
}

/// Serves the controller node (the firmware's code, `f32`, the two-link model (28)
/// of `scenario`) until the other side closes the port or `max_idle` passes without a
/// byte; `serving` gets the line that names the port once it is open
/// ("node: serving on /dev/pts/3 (until 5 s without a byte)"). The text is the node's
/// counters in words.
pub fn node(
    scenario: &Scenario,
    options: &NodeOptions,
    serving: &mut dyn FnMut(&str),
) -> Result<Done, Error> {
    let max_idle = options.max_idle;
    if !(max_idle.is_finite() && max_idle > 0.0 && max_idle <= 86_400.0) {
        return Err(Error::Input {
            field: "--max-idle".into(),
            message: format!(
                "{} s given, must be > 0 and ≤ 86400 s",
                crate::scenario::keys::number(max_idle)
            ),
        });
    }
    let g = match &scenario.arm {
        ArmSpec::TwoLink(a) => a.g,
        other => {
            return Err(Error::Input {
                field: "arm.model".into(),
                message: format!(
                    "`tsmc-hil node` serves the two-link model of Section 4 only, and this \
                     scenario's arm is {}: a planar chain runs on the firmware (--controller qemu), \
                     any arm on the host (--link ideal or --link uart)",
                    match other {
                        ArmSpec::Urdf(_) => "a URDF arm",
                        _ => "a planar chain",
                    }
                ),
            })
        }
    };
    let idle = Duration::from_secs_f64(max_idle);
    let reference = scenario.reference::<2>()?;
    let stats = match options.port.as_deref() {
        Some(path) => {
            let mut port = open_port(path, options.baud)?;
            serving(&format!(
                "node: serving on {path} (until {max_idle} s without a byte)"
            ));
            serve(&mut port, reference, g, idle)?
        }
        #[cfg(not(unix))]
        None => {
            return Err(Error::Link(
                "node needs --port PATH (a pty of its own: Unix only)".into(),
            ))
        }
        #[cfg(unix)]
        None => {
            // a pty pair of its own: the host connects to the slave's path
            let (mut master, slave) = serialport::TTYPort::pair()
                .map_err(|e| Error::Link(format!("node: no pty pair: {e}")))?;
            let name = serialport::SerialPort::name(&slave)
                .ok_or_else(|| Error::Link("node: the pty has no path".into()))?;
            serving(&format!(
                "node: serving on {name} (until {max_idle} s without a byte)"
            ));
            let _keep = slave; // with no slave open, reads on the master fail
            serve(&mut master, reference, g, idle)?
        }
    };
    Ok(Done {
        headline: None,
        text: format!("node: {}\n", node_summary(&stats)),
        exit: 0,
    })
}
