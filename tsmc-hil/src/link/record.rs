//! Recording every frame of a link to an MCAP file (`--record FILE.mcap`): what the
//! node received and what it sent, each with its time, its decoded content and its raw
//! bytes, readable by Foxglove Studio, the `mcap` CLI and the `mcap` Python package, and
//! replayable ([`crate::run::replay`]).
//!
//! Layout (`profile` empty, no compression, chunked and indexed):
//! - channel `/tsmc/to_node` — the frames the node received, in order; on the emulated
//!   link after the wire's faults (what reached the node), on a serial link or QEMU what
//!   the host wrote, on the ideal link the measurement as the wire would carry it;
//! - channel `/tsmc/to_host` — the frames the node sent (the ideal link: the command as
//!   the wire would carry it, its torque rounded to `f32`);
//! - channel `/tsmc/node_tick` — the emulated link's node timer (no bytes; `kind` is
//!   `Tick`), so that a replay ticks its node where the run did;
//! - all JSON (`message_encoding = "json"`) with the JSON schema [`SCHEMA`] (schema
//!   `tsmc.Frame`): `t` (s: the virtual time of the event, or the plant's time of the
//!   period on a wall-clock link), `seq`, `kind` (`Measurement`, `Command`, …), `body`
//!   (the decoded message, `null` when the frame did not decode), `error` (why it did
//!   not), `raw` (the frame's bytes, base64, delimiter included);
//! - `log_time`: nanoseconds of virtual time on the ideal and emulated links, of wall
//!   time since the Unix epoch on a serial port and under QEMU (metadata `clock`
//!   says which);
//! - metadata `tsmc`: `clock`, `link`, `scenario`, `joints`, `parameters`,
//!   `protocol_version`; attachment `scenario.toml`: the scenario as run, so a replay
//!   can rebuild the node;
//! - the arm's motion for Foxglove's panels: `/joint_states` every period, and for a
//!   URDF arm `/tf` (`foxglove.FrameTransforms`) and `/robot_description` with the
//!   URDF, attached as `robot.urdf` too ([`super::scene`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

use base64::Engine;
use serde_json::{json, Value};
use tsmc_proto::Decoder;

use super::scene::{self, Frames};
use crate::Error;

/// The JSON schema of every recorded frame (schema name `tsmc.Frame`).
pub const SCHEMA: &str = r#"{
  "title": "tsmc.Frame",
  "description": "One frame of the tsmc serial protocol, decoded, with its raw bytes",
  "type": "object",
  "properties": {
    "t": {"type": "number", "description": "time of the event (s): virtual, or the plant's time of the period"},
    "seq": {"type": ["integer", "null"], "description": "the frame's sequence number"},
    "kind": {"type": ["string", "null"], "description": "Hello, HelloAck, HelloReject, Measurement, Command, Telemetry, Fault, Heartbeat, Trajectory, Geometry, SpatialGeometry"},
    "body": {"type": ["object", "string", "null"], "description": "the decoded message"},
    "error": {"type": ["string", "null"], "description": "why the frame did not decode"},
    "raw": {"type": "string", "contentEncoding": "base64", "description": "the frame as sent, delimiter included"}
  },
  "required": ["t", "seq", "kind", "body", "error", "raw"]
}"#;

/// The channel a frame goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// What the node received.
    ToNode,
    /// What the node sent.
    ToHost,
    /// The node's period timer fired (the emulated link ticks its node at each
    /// period's start; no bytes): a replay ticks its node at the same place.
    Tick,
}

impl Direction {
    /// Every channel, in channel order.
    pub const ALL: [Direction; 3] = [Direction::ToNode, Direction::ToHost, Direction::Tick];

    /// The channel's topic.
    pub fn topic(self) -> &'static str {
        match self {
            Direction::ToNode => "/tsmc/to_node",
            Direction::ToHost => "/tsmc/to_host",
            Direction::Tick => "/tsmc/node_tick",
        }
    }
}

/// Which clock the recording's `log_time` counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clock {
    /// The simulation's virtual time (ideal and emulated links).
    Virtual,
    /// Wall time since the Unix epoch (a serial port, QEMU).
    Wall,
}

impl Clock {
    /// Its name in the metadata.
    pub fn name(self) -> &'static str {
        match self {
            Clock::Virtual => "virtual",
            Clock::Wall => "wall",
        }
    }
}

struct State {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: [u16; 3],
    sequence: u32,
    frames: [u64; 3],
    error: Option<String>,
    arm: ArmChannels,
}

/// The arm's channels ([`super::scene`]).
struct ArmChannels {
    joint_states: u16,
    names: Vec<String>,
    /// `/tf` and the arm's frames, for a URDF arm.
    tf: Option<(u16, Frames)>,
    /// The time from which the next `/tf` is due.
    next_tf: f64,
}

/// An MCAP recording being written; shared by the run and its link (`Arc`), written
/// from whichever calls [`Recorder::frame`]. A write error is kept and returned by
/// [`Recorder::finish`] (the run goes on; the recording is reported as failed).
pub struct Recorder {
    state: Mutex<State>,
    decode: fn(&[u8]) -> Value,
    clock: Clock,
    path: PathBuf,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("path", &self.path)
            .field("clock", &self.clock)
            .finish()
    }
}

/// What a finished recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Recorded {
    /// Frames on `/tsmc/to_node`.
    pub to_node: u64,
    /// Frames on `/tsmc/to_host`.
    pub to_host: u64,
    /// Ticks on `/tsmc/node_tick`.
    pub ticks: u64,
}

fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

fn err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output(format!("{}: {e}", path.display()))
}

/// The decoded fields of one frame (`seq`, `kind`, `body`, `error`) for an `N`-joint,
/// `Q`-parameter protocol.
pub fn decode_frame<const N: usize, const Q: usize>(bytes: &[u8]) -> Value {
    let mut decoder = Decoder::<N, Q>::new();
    let mut out = None;
    decoder.feed_slice(bytes, |r| {
        if out.is_none() {
            out = Some(r);
        }
    });
    match out {
        Some(Ok((h, m))) => {
            use tsmc_proto::Message as M;
            let body = match m {
                M::Hello(x) => serde_json::to_value(x),
                M::HelloReject(x) => serde_json::to_value(x),
                M::Measurement(x) => serde_json::to_value(x),
                M::Command(x) => serde_json::to_value(x),
                M::Telemetry(x) => serde_json::to_value(x),
                M::Fault(x) => serde_json::to_value(x),
                M::Trajectory(x) => serde_json::to_value(x),
                M::Geometry(x) => serde_json::to_value(x),
                M::SpatialGeometry(x) => serde_json::to_value(x),
                M::HelloAck | M::Heartbeat => Ok(Value::Object(Default::default())),
            }
            .unwrap_or(Value::Null);
            json!({"seq": h.seq, "kind": format!("{:?}", h.kind), "body": body, "error": null})
        }
        Some(Err(e)) => json!({"seq": null, "kind": null, "body": null, "error": e.to_string()}),
        None => json!({"seq": null, "kind": null, "body": null, "error": "no delimiter"}),
    }
}

impl Recorder {
    /// Creates `path` for a run of `scenario` (its TOML attached) over `link`, with
    /// `N` joints and `Q` parameters.
    pub fn create<const N: usize, const Q: usize>(
        path: &Path,
        clock: Clock,
        link: &str,
        scenario: &crate::Scenario,
    ) -> Result<Arc<Recorder>, Error> {
        let file = File::create(path).map_err(|e| err(path, e))?;
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("tsmc-hil ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))
            .map_err(|e| err(path, e))?;
        let schema = w
            .add_schema("tsmc.Frame", "jsonschema", SCHEMA.as_bytes())
            .map_err(|e| err(path, e))?;
        let mut channels = [0u16; 3];
        for (k, d) in Direction::ALL.into_iter().enumerate() {
            channels[k] = w
                .add_channel(schema, d.topic(), "json", &BTreeMap::new())
                .map_err(|e| err(path, e))?;
        }
        let json_schema = |w: &mut mcap::Writer<BufWriter<File>>, name: &str, text: &str| {
            w.add_schema(name, "jsonschema", text.as_bytes())
                .map_err(|e| err(path, e))
        };
        let states = json_schema(&mut w, "tsmc.JointState", scene::JOINT_STATE_SCHEMA)?;
        let joint_states = w
            .add_channel(states, "/joint_states", "json", &BTreeMap::new())
            .map_err(|e| err(path, e))?;
        let urdf = match &scenario.arm {
            crate::scenario::ArmSpec::Urdf(u) => Some((u, u.chain().map_err(Error::Scenario)?)),
            _ => None,
        };
        let names = match &urdf {
            Some((_, c)) => c.joint_names.clone(),
            None => (1..=N).map(|i| format!("joint{i}")).collect(),
        };
        let mut tf = None;
        if let Some((u, c)) = &urdf {
            let text = std::fs::read_to_string(&u.urdf).map_err(|e| err(&u.urdf, e))?;
            let schema = json_schema(
                &mut w,
                "foxglove.FrameTransforms",
                scene::FRAME_TRANSFORMS_SCHEMA,
            )?;
            let tf_channel = w
                .add_channel(schema, "/tf", "json", &BTreeMap::new())
                .map_err(|e| err(path, e))?;
            let schema = json_schema(
                &mut w,
                "tsmc.RobotDescription",
                scene::ROBOT_DESCRIPTION_SCHEMA,
            )?;
            let description = w
                .add_channel(schema, "/robot_description", "json", &BTreeMap::new())
                .map_err(|e| err(path, e))?;
            let log_time = match clock {
                Clock::Virtual => 0,
                Clock::Wall => wall_ns(),
            };
            let header = mcap::records::MessageHeader {
                channel_id: description,
                sequence: 0,
                log_time,
                publish_time: log_time,
            };
            w.write_to_known_channel(&header, json!({ "data": text }).to_string().as_bytes())
                .map_err(|e| err(path, e))?;
            w.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: "robot.urdf".into(),
                media_type: "application/xml".into(),
                data: std::borrow::Cow::Owned(text.into_bytes()),
            })
            .map_err(|e| err(path, e))?;
            let frames = Frames {
                root: c.root_link.clone(),
                links: c
                    .links
                    .iter()
                    .map(|l| l.first().cloned().unwrap_or_default())
                    .collect(),
                joints: c.joints.clone(),
            };
            tf = Some((tf_channel, frames));
        }
        let metadata = BTreeMap::from([
            ("clock".to_owned(), clock.name().to_owned()),
            ("link".to_owned(), link.to_owned()),
            ("scenario".to_owned(), scenario.name.clone()),
            ("joints".to_owned(), N.to_string()),
            ("parameters".to_owned(), Q.to_string()),
            (
                "protocol_version".to_owned(),
                tsmc_proto::VERSION.to_string(),
            ),
        ]);
        w.write_metadata(&mcap::records::Metadata {
            name: "tsmc".into(),
            metadata,
        })
        .map_err(|e| err(path, e))?;
        let toml = toml::to_string(scenario).map_err(|e| err(path, e))?;
        w.attach(&mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: std::borrow::Cow::Owned(toml.into_bytes()),
        })
        .map_err(|e| err(path, e))?;
        Ok(Arc::new(Recorder {
            state: Mutex::new(State {
                writer: Some(w),
                channels,
                sequence: 0,
                frames: [0; 3],
                error: None,
                arm: ArmChannels {
                    joint_states,
                    names,
                    tf,
                    next_tf: f64::NEG_INFINITY,
                },
            }),
            decode: decode_frame::<N, Q>,
            clock,
            path: path.to_owned(),
        }))
    }

    /// The clock the recording counts.
    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// Records one frame (`bytes`, delimiter included) going `direction` at time `t`
    /// (s; see the module's doc).
    pub fn frame(&self, direction: Direction, t: f64, bytes: &[u8]) {
        let mut v = if direction == Direction::Tick {
            json!({"seq": null, "kind": "Tick", "body": null, "error": null})
        } else {
            (self.decode)(bytes)
        };
        if let Value::Object(m) = &mut v {
            m.insert("t".into(), json!(t));
            m.insert(
                "raw".into(),
                json!(base64::engine::general_purpose::STANDARD.encode(bytes)),
            );
        }
        let log_time = self.log_time(t);
        let data = v.to_string();
        let Ok(mut s) = self.state.lock() else {
            return;
        };
        let k = direction as usize;
        let header = mcap::records::MessageHeader {
            channel_id: s.channels[k],
            sequence: s.sequence,
            log_time,
            publish_time: log_time,
        };
        s.sequence = s.sequence.wrapping_add(1);
        s.frames[k] += 1;
        if s.error.is_some() {
            return;
        }
        let result = match s.writer.as_mut() {
            Some(w) => w.write_to_known_channel(&header, data.as_bytes()),
            None => return,
        };
        if let Err(e) = result {
            s.error = Some(e.to_string());
        }
    }

    fn log_time(&self, t: f64) -> u64 {
        match self.clock {
            Clock::Virtual => (t.max(0.0) * 1e9).round() as u64,
            Clock::Wall => wall_ns(),
        }
    }

    /// Records the arm at the plant's time `t` (s): its joint states on
    /// `/joint_states`, and for a URDF arm its frames on `/tf` (at most
    /// [`scene::TF_RATE_HZ`] a second); `tau` is the torque applied over the period.
    pub fn arm(&self, t: f64, q: &[f64], qd: &[f64], tau: &[f64]) {
        let log_time = self.log_time(t);
        let Ok(mut s) = self.state.lock() else {
            return;
        };
        if s.error.is_some() {
            return;
        }
        let mut messages = vec![(
            s.arm.joint_states,
            scene::joint_state(t, &s.arm.names, q, qd, tau),
        )];
        if let Some((channel, frames)) = &s.arm.tf {
            if t >= s.arm.next_tf {
                messages.push((*channel, frames.transforms(t, q)));
            }
        }
        if messages.len() > 1 {
            s.arm.next_tf = t + 1.0 / scene::TF_RATE_HZ - 1e-9;
        }
        for (channel_id, v) in messages {
            let header = mcap::records::MessageHeader {
                channel_id,
                sequence: s.sequence,
                log_time,
                publish_time: log_time,
            };
            s.sequence = s.sequence.wrapping_add(1);
            let result = match s.writer.as_mut() {
                Some(w) => w.write_to_known_channel(&header, v.to_string().as_bytes()),
                None => return,
            };
            if let Err(e) = result {
                s.error = Some(e.to_string());
                return;
            }
        }
    }

    /// Finishes the file (summary and index); the first write error, if any, naming the
    /// file.
    pub fn finish(&self) -> Result<Recorded, Error> {
        let mut s = self
            .state
            .lock()
            .map_err(|_| err(&self.path, "recorder poisoned"))?;
        if let Some(mut w) = s.writer.take() {
            let done = w.finish().map_err(|e| e.to_string()).and_then(|_| {
                use std::io::Write;
                w.into_inner().flush().map_err(|e| e.to_string())
            });
            if let (Err(e), None) = (done, &s.error) {
                s.error = Some(e);
            }
        }
        match &s.error {
            Some(e) => Err(err(&self.path, e)),
            None => Ok(Recorded {
                to_node: s.frames[0],
                to_host: s.frames[1],
                ticks: s.frames[2],
            }),
        }
    }
}

/// The most frames a link keeps from before a recorder is attached: its handshake
/// (Hello, Trajectory, their answers, and the Hello's resends while a board starts).
pub const OPENING_FRAMES: usize = 256;

/// A link's tap on its frames: writes them to the attached [`Recorder`], and keeps
/// those of the handshake a link does while it is built (before a recorder can be
/// attached, at most [`OPENING_FRAMES`]) to write them first once one is.
#[derive(Debug, Default)]
pub struct Tap {
    recorder: Option<Arc<Recorder>>,
    opening: Vec<(Direction, f64, Vec<u8>)>,
    closed: bool,
}

impl Tap {
    /// Whether frames are being recorded (or may still be: the opening).
    pub fn wants(&self) -> bool {
        self.recorder.is_some() || (!self.closed && self.opening.len() < OPENING_FRAMES)
    }

    /// One frame going `direction` at `t`.
    pub fn frame(&mut self, direction: Direction, t: f64, bytes: &[u8]) {
        match &self.recorder {
            Some(r) => r.frame(direction, t, bytes),
            None if self.wants() => self.opening.push((direction, t, bytes.to_vec())),
            None => {}
        }
    }

    /// Records from now on into `recorder`, the opening first.
    pub fn attach(&mut self, recorder: Arc<Recorder>) {
        for (d, t, b) in self.opening.drain(..) {
            recorder.frame(d, t, &b);
        }
        self.recorder = Some(recorder);
    }

    /// No recorder is coming (the run started without one): stop keeping frames.
    pub fn close(&mut self) {
        self.closed = true;
        self.opening = Vec::new();
    }
}
