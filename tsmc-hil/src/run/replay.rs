//! Replaying a recording (`tsmc-hil replay FILE.mcap`): the frames the node received,
//! in their recorded order (and the emulated node's timer ticks where they were), fed
//! into a node — the host's node, built from the recording's scenario, or the firmware
//! under QEMU — and every command it sends compared with the recorded one bit for bit.
//! The first difference is reported with its sequence number, field and both values.
//! A recording of the firmware replayed against the host node is SIL = PIL; a recording
//! replayed against a changed firmware or controller is its regression test.

use std::collections::BTreeMap;
use std::io::{ErrorKind, Read, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use serde::Serialize;
use tsmc_proto::node::SineReference;
use tsmc_proto::{Decoder, Hello, Message, Node, Outbox};

use crate::link::qemu::{build, Board, Firmware, Qemu};
use crate::link::record::Direction;
use crate::scenario::Scenario;
use crate::Error;

/// One recorded event.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Its channel.
    pub direction: Direction,
    /// Its `log_time` (ns).
    pub log_time: u64,
    /// The frame's bytes (empty for a tick).
    pub raw: Vec<u8>,
}

/// A recording, read back.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The scenario it was recorded with (its attachment).
    pub scenario: Scenario,
    /// The `tsmc` metadata (`clock`, `link`, `scenario`, `joints`, `parameters`,
    /// `protocol_version`).
    pub metadata: BTreeMap<String, String>,
    /// Every event in recorded order.
    pub events: Vec<Event>,
}

fn bad(path: &Path, what: impl std::fmt::Display) -> Error {
    Error::Output(format!("{}: {what}", path.display()))
}

/// The recording's attached URDF as a file a scenario can name (in the temporary
/// directory, named by its contents' hash so that recordings replayed at once do not
/// share one; written through a temporary name), as the TOML string of its path.
fn attached_urdf(recording: &Path, urdf: &[u8]) -> Result<String, Error> {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    urdf.hash(&mut h);
    let file = std::env::temp_dir().join(format!("tsmc-replay-{:016x}.urdf", h.finish()));
    let part = file.with_extension(format!("part-{}", std::process::id()));
    let write = |e: std::io::Error| {
        bad(
            recording,
            format!("its robot.urdf into {}: {e}", file.display()),
        )
    };
    std::fs::write(&part, urdf).map_err(write)?;
    std::fs::rename(&part, &file).map_err(write)?;
    let text = file.to_str().ok_or_else(|| {
        bad(
            recording,
            format!("the temporary path {} is not UTF-8", file.display()),
        )
    })?;
    Ok(toml::Value::String(text.to_owned()).to_string())
}

impl Recording {
    /// Reads `path` (an MCAP file written by `--record`).
    pub fn read(path: &Path) -> Result<Recording, Error> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let mut topics: BTreeMap<u16, Direction> = BTreeMap::new();
        let mut scenario_text = None;
        let mut robot = None;
        let mut metadata = BTreeMap::new();
        let mut events = Vec::new();
        let records = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| bad(path, e))?;
        for r in records {
            match r.map_err(|e| bad(path, e))? {
                mcap::records::Record::Channel(c) => {
                    if let Some(d) = Direction::ALL.into_iter().find(|d| d.topic() == c.topic) {
                        topics.insert(c.id, d);
                    }
                }
                mcap::records::Record::Metadata(m) if m.name == "tsmc" => metadata = m.metadata,
                mcap::records::Record::Attachment { header, data, .. }
                    if header.name == "scenario.toml" =>
                {
                    scenario_text = Some(String::from_utf8_lossy(&data).into_owned());
                }
                mcap::records::Record::Attachment { header, data, .. }
                    if header.name == "robot.urdf" =>
                {
                    robot = Some(data.into_owned());
                }
                mcap::records::Record::Message { header, data } => {
                    let Some(&direction) = topics.get(&header.channel_id) else {
                        continue;
                    };
                    events.push(Event {
                        direction,
                        log_time: header.log_time,
                        raw: raw_of(&data).map_err(|e| bad(path, e))?,
                    });
                }
                _ => {}
            }
        }
        let text = scenario_text.ok_or_else(|| {
            bad(
                path,
                "no scenario.toml attachment (not a tsmc-hil recording?)",
            )
        })?;
        // a URDF arm's scenario names its file by the path it had where it was recorded;
        // the recording carries the file itself (`robot.urdf`), which is what replays
        let overrides = match &robot {
            Some(urdf) => vec![format!("arm.urdf={}", attached_urdf(path, urdf)?)],
            None => Vec::new(),
        };
        let scenario = Scenario::parse(&text, &overrides)
            .map_err(|e| bad(path, format!("its scenario.toml: {e}")))?;
        Ok(Recording {
            scenario,
            metadata,
            events,
        })
    }

    /// The commands the node sent, in order: `(seq, raw frame)`.
    fn commands<const N: usize, const Q: usize>(&self) -> Vec<(u32, Vec<u8>)> {
        self.events
            .iter()
            .filter(|e| e.direction == Direction::ToHost)
            .filter_map(|e| command_seq::<N, Q>(&e.raw).map(|s| (s, e.raw.clone())))
            .collect()
    }
}

/// The raw bytes of a recorded message (the JSON's base64 `raw`).
fn raw_of(data: &[u8]) -> Result<Vec<u8>, String> {
    use base64::Engine;
    let v: serde_json::Value =
        serde_json::from_slice(data).map_err(|e| format!("a message is not JSON: {e}"))?;
    let raw = v
        .get("raw")
        .and_then(|r| r.as_str())
        .ok_or("a message without `raw`")?;
    base64::engine::general_purpose::STANDARD
        .decode(raw)
        .map_err(|e| format!("a message's `raw` is not base64: {e}"))
}

/// `(kind, seq)` of a frame of the `N`-joint, `Q`-parameter protocol; `None` when it
/// does not decode (a frame corrupted on the wire, as the node received it).
fn header_of<const N: usize, const Q: usize>(raw: &[u8]) -> Option<(tsmc_proto::Kind, u32)> {
    let mut d = Decoder::<N, Q>::new();
    let mut out = None;
    d.feed_slice(raw, |r| {
        if let (Ok((h, _)), None) = (r, &out) {
            out = Some((h.kind, h.seq));
        }
    });
    out
}

/// The sequence number of a Command frame (`None` for any other frame).
fn command_seq<const N: usize, const Q: usize>(raw: &[u8]) -> Option<u32> {
    header_of::<N, Q>(raw)
        .filter(|h| h.0 == tsmc_proto::Kind::Command)
        .map(|h| h.1)
}

/// The first command that differs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    /// Position among the commands (0 = the first).
    pub index: usize,
    /// The recorded command's sequence number.
    pub seq: u32,
    /// `torque[i]`, `status`, `seq`, or `frame` (it did not decode).
    pub field: String,
    /// The recorded value.
    pub recorded: String,
    /// The replayed value.
    pub replayed: String,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    /// What was replayed against: `host node` or `firmware (board)`.
    pub against: String,
    /// Frames fed to the node.
    pub inputs: usize,
    /// Commands in the recording.
    pub recorded_commands: usize,
    /// Commands the replaying node sent.
    pub replayed_commands: usize,
    /// Commands compared equal, bit for bit, before the first mismatch (all of them
    /// when there is none).
    pub identical: usize,
    /// The first difference; `None`: every command identical and as many of them.
    pub mismatch: Option<Mismatch>,
}

impl ReplayReport {
    /// Every command identical, none missing or extra.
    pub fn passed(&self) -> bool {
        self.mismatch.is_none() && self.recorded_commands == self.replayed_commands
    }

    fn compare<const N: usize, const Q: usize>(
        against: String,
        inputs: usize,
        recorded: &[(u32, Vec<u8>)],
        got: &[(u32, Vec<u8>)],
    ) -> Self {
        let mut mismatch = None;
        let mut identical = 0;
        for (i, (r, g)) in recorded.iter().zip(got).enumerate() {
            if r.1 == g.1 {
                identical += 1;
                continue;
            }
            mismatch = Some(difference::<N, Q>(i, r, g));
            break;
        }
        if mismatch.is_none() && recorded.len() != got.len() {
            let i = recorded.len().min(got.len());
            let seq = recorded.get(i).or(got.get(i)).map_or(0, |c| c.0);
            mismatch = Some(Mismatch {
                index: i,
                seq,
                field: "count".into(),
                recorded: format!("{} commands", recorded.len()),
                replayed: format!("{} commands", got.len()),
            });
        }
        ReplayReport {
            against,
            inputs,
            recorded_commands: recorded.len(),
            replayed_commands: got.len(),
            identical,
            mismatch,
        }
    }
}

/// The first differing field of two command frames.
fn difference<const N: usize, const Q: usize>(
    index: usize,
    r: &(u32, Vec<u8>),
    g: &(u32, Vec<u8>),
) -> Mismatch {
    let decode = |raw: &[u8]| -> Option<(u32, tsmc_proto::Command<N>)> {
        let mut d = Decoder::<N, Q>::new();
        let mut out = None;
        d.feed_slice(raw, |r| {
            if let Ok((h, Message::Command(c))) = r {
                out = Some((h.seq, c));
            }
        });
        out
    };
    let m = |field: String, a: String, b: String| Mismatch {
        index,
        seq: r.0,
        field,
        recorded: a,
        replayed: b,
    };
    let hex = |b: &[u8]| b.iter().map(|x| format!("{x:02x}")).collect::<String>();
    match (decode(&r.1), decode(&g.1)) {
        (Some(a), Some(b)) => {
            if a.0 != b.0 {
                return m("seq".into(), a.0.to_string(), b.0.to_string());
            }
            for (i, (x, y)) in a.1.torque.iter().zip(&b.1.torque).enumerate() {
                if x.to_bits() != y.to_bits() {
                    return m(format!("torque[{i}]"), format!("{x:e}"), format!("{y:e}"));
                }
            }
            if a.1.status != b.1.status {
                return m(
                    "status".into(),
                    format!("{:#04x}", a.1.status),
                    format!("{:#04x}", b.1.status),
                );
            }
            m("frame".into(), hex(&r.1), hex(&g.1))
        }
        _ => m("frame".into(), hex(&r.1), hex(&g.1)),
    }
}

/// Replays `rec` against the host's node (the firmware's code, f32, built for the
/// recording's arm and reference), with `tamper` applied to every Hello it is fed (the
/// identity for a plain replay; a changed gain for a test that the comparison sees it).
pub fn against_host(rec: &Recording, tamper: &dyn Fn(&mut [f32])) -> Result<ReplayReport, Error> {
    if rec.scenario.precision != crate::Precision::F32 {
        return Err(Error::Link(
            "the node runs f32 (as the firmware): this recording is of an f64 controller, \
             whose commands no node can reproduce"
                .into(),
        ));
    }
    on_arm!(&rec.scenario, { rec: &'v Recording = rec, tamper: &'v dyn Fn(&mut [f32]) = tamper }, |s, arm: A, N, Q| -> Result<ReplayReport, Error> {
        let mut node: Node<f32, A::Model<f32>, SineReference<N, 2>, N, Q> =
            Node::new(arm.model::<f32>(), SineReference::new(s.reference::<N>()?));
        let mut got = Vec::new();
        let mut inputs = 0;
        for e in &rec.events {
            let mut out = Outbox::new();
            match e.direction {
                Direction::ToHost => continue,
                Direction::Tick => node.tick(&mut out),
                Direction::ToNode => {
                    inputs += 1;
                    let frame = tampered::<N, Q>(&e.raw, tamper);
                    node.receive(&frame, &mut out);
                }
            }
            for chunk in out.split_inclusive(|&b| b == 0) {
                if let Some(seq) = command_seq::<N, Q>(chunk) {
                    got.push((seq, chunk.to_vec()));
                }
            }
        }
        Ok(ReplayReport::compare::<N, Q>(
            "host node".into(),
            inputs,
            &rec.commands::<N, Q>(),
            &got,
        ))
    })?
}

/// `raw` with `tamper` applied to the gains `k` of a Hello (other frames unchanged).
fn tampered<const N: usize, const Q: usize>(raw: &[u8], tamper: &dyn Fn(&mut [f32])) -> Vec<u8> {
    let mut d = Decoder::<N, Q>::new();
    let mut hello: Option<(u32, Hello<N, Q>)> = None;
    d.feed_slice(raw, |r| {
        if let Ok((h, Message::Hello(x))) = r {
            hello = Some((h.seq, x));
        }
    });
    match hello {
        Some((seq, mut h)) => {
            let before = h.k;
            tamper(&mut h.k);
            if h.k == before {
                return raw.to_vec();
            }
            crate::link::frame_bytes(seq, &Message::Hello(h))
        }
        None => raw.to_vec(),
    }
}

/// How long the firmware may take to answer one frame.
const FIRMWARE_TIMEOUT: Duration = Duration::from_secs(10);
/// How often an unanswered Hello is sent again while QEMU's UART comes up.
const HELLO_RETRY: Duration = Duration::from_millis(200);

/// Replays `rec` against the firmware for `board` under QEMU, in lock step: each
/// recorded input frame is written to its UART and, for a Hello, a Geometry or a
/// Trajectory, its answer awaited (the Hello resent while the board starts), for a
/// Measurement its command. A recording of an arm the firmware has a build for (the
/// two-link model, a planar chain of 1 to 6 links) in f32; the emulated node's ticks
/// are not replayed (the firmware keeps its own timer; under lock step its watchdog is
/// parked, as in PIL).
pub fn against_firmware(rec: &Recording, board: Board) -> Result<ReplayReport, Error> {
    crate::run::pil::check(&rec.scenario)?;
    on_arm!(&rec.scenario, { rec: &'v Recording = rec, board: Board = board }, |s, _arm: A, N, Q| -> Result<ReplayReport, Error> {
        firmware::<N, Q>(rec, board, crate::run::pil::firmware_of(s)?)
    })?
}

fn firmware<const N: usize, const Q: usize>(
    rec: &Recording,
    board: Board,
    which: Firmware,
) -> Result<ReplayReport, Error> {
    let elf = build(board, which)?;
    let qemu = Qemu::start(board, &elf)?;
    let mut port = qemu
        .stream
        .try_clone()
        .map_err(|e| Error::Firmware(e.to_string()))?;
    port.set_read_timeout(Some(Duration::from_millis(20)))
        .map_err(|e| Error::Firmware(e.to_string()))?;
    let mut reader = FrameReader::default();
    let mut got = Vec::new();
    let mut inputs = 0;
    for e in rec
        .events
        .iter()
        .filter(|e| e.direction == Direction::ToNode)
    {
        inputs += 1;
        let Some((kind, seq)) = header_of::<N, Q>(&e.raw) else {
            // a corrupted frame as the node received it: feed it, expect nothing
            write(&mut port, &e.raw)?;
            continue;
        };
        let deadline = Instant::now() + FIRMWARE_TIMEOUT;
        match kind {
            tsmc_proto::Kind::Hello
            | tsmc_proto::Kind::Geometry
            | tsmc_proto::Kind::SpatialGeometry
            | tsmc_proto::Kind::Trajectory => {
                let mut resend = Instant::now();
                loop {
                    if Instant::now() >= resend {
                        write(&mut port, &[0])?;
                        write(&mut port, &e.raw)?;
                        resend = Instant::now() + HELLO_RETRY;
                    }
                    let f = reader.next(&mut port, resend.min(deadline))?;
                    if let Some(f) = f {
                        let k = header_of::<N, Q>(&f).map(|h| h.0);
                        if matches!(
                            k,
                            Some(tsmc_proto::Kind::HelloAck | tsmc_proto::Kind::HelloReject)
                        ) {
                            break;
                        }
                    }
                    if Instant::now() >= deadline {
                        return Err(Error::Firmware(format!(
                            "the firmware did not answer the recorded {kind:?} (seq {seq}) within {} s",
                            FIRMWARE_TIMEOUT.as_secs()
                        )));
                    }
                }
            }
            tsmc_proto::Kind::Measurement => {
                write(&mut port, &e.raw)?;
                loop {
                    match reader.next(&mut port, deadline)? {
                        Some(f) => {
                            if let Some(s) = command_seq::<N, Q>(&f) {
                                got.push((s, f));
                                if s == seq {
                                    break;
                                }
                            }
                        }
                        None => {
                            return Err(Error::Firmware(format!(
                                "the firmware sent no command for the recorded measurement {seq} within {} s",
                                FIRMWARE_TIMEOUT.as_secs()
                            )))
                        }
                    }
                }
            }
            _ => write(&mut port, &e.raw)?,
        }
    }
    drop(qemu);
    Ok(ReplayReport::compare::<N, Q>(
        format!("firmware ({})", board.name()),
        inputs,
        &rec.commands::<N, Q>(),
        &got,
    ))
}

fn write(port: &mut impl Write, bytes: &[u8]) -> Result<(), Error> {
    port.write_all(bytes)
        .and_then(|_| port.flush())
        .map_err(|e| Error::Firmware(format!("write to the firmware's UART: {e}")))
}

/// Splits a byte stream into frames (delimiter included).
#[derive(Default)]
struct FrameReader {
    partial: Vec<u8>,
    ready: std::collections::VecDeque<Vec<u8>>,
}

impl FrameReader {
    /// The next whole frame, or `None` at `deadline`.
    fn next(&mut self, port: &mut impl Read, deadline: Instant) -> Result<Option<Vec<u8>>, Error> {
        let mut buf = [0u8; 256];
        loop {
            if let Some(f) = self.ready.pop_front() {
                return Ok(Some(f));
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
            match port.read(&mut buf) {
                Ok(0) => return Err(Error::Firmware("QEMU closed the UART".into())),
                Ok(n) => {
                    for &b in &buf[..n] {
                        self.partial.push(b);
                        if b == 0 {
                            let f = std::mem::take(&mut self.partial);
                            if f.len() > 1 {
                                self.ready.push_back(f);
                            }
                        }
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                    ) => {}
                Err(e) => {
                    return Err(Error::Firmware(format!(
                        "read from the firmware's UART: {e}"
                    )))
                }
            }
        }
    }
}
