//! The conformance suite: `conformance/node.json`, frames in and frames out, that another
//! implementation of the node (or of a host's expectations of one) can run; its format
//! is in `docs/PROTOCOL.md` ("Conformance suite"). Each case pins a rule of the spec:
//! the test states the rule's answer in decoded terms (kind, `seq`, reason, status bits)
//! and checks it, then checks the node's exact bytes against the file.
//!
//! The node is the two-link firmware's (`tsmc-fw`'s default build): `N = 2`, `Q = 7`,
//! an `f32` controller on the model (28) of Section 4's arm, the Section 4 reference as
//! `PhasedSines`, event-triggered (one case time-triggered). `TSMC_BLESS=1 cargo test -p tsmc-proto --test
//! conformance` rewrites the file from the node (after a deliberate change of the
//! protocol; the decoded checks still have to pass).

use std::fmt::Write as _;

use serde_json::{json, Value};
use tsmc_core::{PhasedSines, TwoLink, TwoLinkParams};
use tsmc_proto::*;

type M = Message<2, 7>;
type FwNode = Node<f32, TwoLink<f32>, PhasedSines<2, 2>, 2, 7>;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/conformance/node.json");

fn node() -> FwNode {
    Node::new(
        TwoLinkParams::<f32>::section4().model(),
        PhasedSines::section4(),
    )
}

fn hello_with(f: impl FnOnce(&mut Hello<2, 7>)) -> Hello<2, 7> {
    let mut h = node::hello_of(&tsmc_core::Config::<f32, 2, 7>::paper(), 1000, 3, 2);
    f(&mut h);
    h
}

fn hello() -> M {
    M::Hello(hello_with(|_| {}))
}

fn meas(time_us: u64, q: [f32; 2]) -> M {
    M::Measurement(Measurement {
        time_us,
        q,
        qd: [0.0, 0.0],
    })
}

fn frame(seq: u32, m: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(seq, m, &mut buf).expect("a frame that fits");
    buf[..n].to_vec()
}

fn hex(b: &[u8]) -> String {
    b.iter().fold(String::new(), |mut s, x| {
        let _ = write!(s, "{x:02x}");
        s
    })
}

/// What goes in at a step.
enum In {
    Frame(u32, M),
    Bytes(Vec<u8>),
    Ticks(u32),
}

/// A decoded frame the rule expects, in order: kind and seq, and what the rule pins.
#[derive(Debug, Clone, PartialEq)]
enum Out {
    Ack(u32),
    Reject(u32, u8),
    /// A Command: seq, status bits, whether the torque is all zero.
    Command(u32, u8, bool),
    Telemetry(u32),
    Fault(u32, u8),
    Heartbeat(u32),
}

struct Case {
    name: &'static str,
    rule: &'static str,
    steps: Vec<(In, Vec<Out>)>,
}

fn decoded(bytes: &[u8]) -> Vec<(Vec<u8>, Out)> {
    let mut d = Decoder::<2, 7>::new();
    let mut start = 0;
    let mut out = Vec::new();
    for (i, &b) in bytes.iter().enumerate() {
        if let Some(r) = d.feed(b) {
            let (h, m) = r.expect("the node sends valid frames");
            let o = match m {
                M::HelloAck => Out::Ack(h.seq),
                M::HelloReject(r) => Out::Reject(h.seq, r.reason as u8),
                M::Command(c) => Out::Command(h.seq, c.status, c.torque.iter().all(|t| *t == 0.0)),
                M::Telemetry(_) => Out::Telemetry(h.seq),
                M::Fault(f) => Out::Fault(h.seq, f.code as u8),
                M::Heartbeat => Out::Heartbeat(h.seq),
                other => panic!("the node sent {other:?}"),
            };
            out.push((bytes[start..=i].to_vec(), o));
            start = i + 1;
        }
    }
    out
}

fn cases() -> Vec<Case> {
    use Out::*;
    let h = || In::Frame(7, hello());
    let m = |seq: u32, t: u64| In::Frame(seq, meas(t, [0.6, 1.1]));
    let bad_hello = |f: fn(&mut Hello<2, 7>)| In::Frame(5, M::Hello(hello_with(f)));
    vec![
        Case {
            name: "heartbeat_before_any_hello",
            rule: "A Heartbeat is echoed with its seq at any time, before any Hello too",
            steps: vec![(In::Frame(42, M::Heartbeat), vec![Heartbeat(42)])],
        },
        Case {
            name: "measurement_before_any_hello",
            rule: "A Measurement before an accepted Hello is answered with zero torque, \
                   UNCONFIGURED, its own seq",
            steps: vec![(m(3, 0), vec![Command(3, status::UNCONFIGURED, true)])],
        },
        Case {
            name: "hello_reject_order",
            rule: "Hello checks run in the order version, joints, params, scalar, period, \
                   options, watchdog_periods, then the gains: the first that fails is the \
                   reason; the reject echoes the Hello's seq",
            steps: vec![
                (
                    bad_hello(|h| {
                        h.version = 1;
                        h.scalar = 1;
                        h.watchdog_periods = 0;
                    }),
                    vec![Reject(5, 0)],
                ),
                (
                    bad_hello(|h| {
                        h.scalar = 1;
                        h.period_us = 0;
                    }),
                    vec![Reject(5, 3)],
                ),
                (
                    bad_hello(|h| {
                        h.period_us = 0;
                        h.options = 0x80;
                    }),
                    vec![Reject(5, 5)],
                ),
                (
                    bad_hello(|h| {
                        h.options = 0x80;
                        h.watchdog_periods = 0;
                    }),
                    vec![Reject(5, 6)],
                ),
                (
                    bad_hello(|h| {
                        h.watchdog_periods = 0;
                        h.k[0] = -1.0;
                    }),
                    vec![Reject(5, 7)],
                ),
                (bad_hello(|h| h.k[0] = -1.0), vec![Reject(5, 4)]),
            ],
        },
        Case {
            name: "telemetry_counts_stepped_measurements_from_the_hello",
            rule: "With telemetry_every = n the Telemetry follows the Command of the n-th, \
                   2n-th, … measurement the controller steps after the Hello, with its seq",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(0, 0), vec![Command(0, 0, false)]),
                (m(1, 1000), vec![Command(1, 0, false), Telemetry(1)]),
                (m(2, 2000), vec![Command(2, 0, false)]),
                (m(3, 3000), vec![Command(3, 0, false), Telemetry(3)]),
            ],
        },
        Case {
            name: "time_jump_boundary",
            rule: "dt = time_us − the last stepped measurement's: exactly 1,000,000 µs is \
                   stepped; one more latches Fault 1 (the Fault, with the measurement's \
                   seq, before its Command of zero torque and FAULT)",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(0, 0), vec![Command(0, 0, false)]),
                (m(1, 1_000_000), vec![Command(1, 0, false), Telemetry(1)]),
                (
                    m(2, 2_000_001),
                    vec![Fault(2, 1), Command(2, status::FAULT, true)],
                ),
                (m(3, 2_001_001), vec![Command(3, status::FAULT, true)]),
            ],
        },
        Case {
            name: "time_reversed_and_equal",
            rule: "A newer measurement whose time is not after the last stepped one \
                   (equal included) latches Fault 2",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(0, 5000), vec![Command(0, 0, false)]),
                (
                    m(1, 5000),
                    vec![Fault(1, 2), Command(1, status::FAULT, true)],
                ),
            ],
        },
        Case {
            name: "acks_echo_their_frames_seq",
            rule: "A Trajectory or a Geometry is answered with HelloAck (or HelloReject \
                   8 / 9) carrying that frame's seq; before a Hello they are refused",
            steps: vec![
                (
                    In::Frame(
                        11,
                        M::Trajectory(Trajectory::of(&PhasedSines::<2, 2>::section4())),
                    ),
                    vec![Reject(11, 8)],
                ),
                (h(), vec![Ack(7)]),
                (
                    In::Frame(
                        12,
                        M::Trajectory(Trajectory::of(&PhasedSines::<2, 2>::section4())),
                    ),
                    vec![Ack(12)],
                ),
                (
                    In::Frame(
                        13,
                        M::Geometry(Geometry {
                            g: 9.81,
                            lengths: [0.0; 2],
                        }),
                    ),
                    vec![Ack(13)],
                ),
                (
                    In::Frame(
                        14,
                        M::Geometry(Geometry {
                            g: 2e3,
                            lengths: [0.0; 2],
                        }),
                    ),
                    vec![Reject(14, 9)],
                ),
            ],
        },
        Case {
            name: "watchdog_arming_trip_and_latched_ticks",
            rule: "Ticks before the session's first measurement count nothing; after it, \
                   the tick that makes watchdog_periods + 1 without a measurement trips \
                   (Fault 0, then a Command of zero torque and WATCHDOG with the last \
                   seq), and every later tick sends such a Command",
            steps: vec![
                (h(), vec![Ack(7)]),
                (In::Ticks(10), vec![]),
                (m(0, 0), vec![Command(0, 0, false)]),
                (In::Ticks(3), vec![]),
                (
                    In::Ticks(1),
                    vec![Fault(0, 0), Command(0, status::WATCHDOG, true)],
                ),
                (In::Ticks(1), vec![Command(0, status::WATCHDOG, true)]),
                (m(1, 1000), vec![Command(1, status::WATCHDOG, true)]),
                (h(), vec![Ack(7)]),
                (In::Ticks(5), vec![]),
            ],
        },
        Case {
            name: "a_latched_fault_on_ticks",
            rule: "A fault other than the watchdog (here Fault 1) is answered on every \
                   measurement; once watchdog_periods ticks pass without one, every tick \
                   sends a Command of zero torque and FAULT (no second Fault frame)",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(0, 0), vec![Command(0, 0, false)]),
                (
                    m(1, 5_000_000),
                    vec![Fault(1, 1), Command(1, status::FAULT, true)],
                ),
                (In::Ticks(3), vec![]),
                (In::Ticks(1), vec![Command(1, status::FAULT, true)]),
            ],
        },
        Case {
            name: "refused_measurements_latch_fault_3",
            rule: "A measurement beyond the input limit (10⁶) is answered REJECTED with \
                   zero torque; watchdog_periods of them in a row latch Fault 3 on the last",
            steps: vec![
                (h(), vec![Ack(7)]),
                (
                    In::Frame(0, meas(0, [2e6, 0.0])),
                    vec![Command(0, status::REJECTED, true)],
                ),
                (
                    In::Frame(1, meas(1000, [2e6, 0.0])),
                    vec![Command(1, status::REJECTED, true)],
                ),
                (
                    In::Frame(2, meas(2000, [2e6, 0.0])),
                    vec![Fault(2, 3), Command(2, status::FAULT, true)],
                ),
            ],
        },
        Case {
            name: "duplicates_and_old_seq_are_dropped",
            rule: "A measurement whose seq equals the last accepted one, is older, or is \
                   exactly 2³¹ ahead (serial-number order) gets no answer; up to 2³¹ − 1 \
                   ahead is newer",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(5, 0), vec![Command(5, 0, false)]),
                (m(5, 1000), vec![]),
                (m(4, 1000), vec![]),
                // exactly 2³¹ ahead is not newer (RFC 1982 leaves it undefined): dropped
                (m(5 + (1 << 31), 1000), vec![]),
                // 2³¹ − 1 ahead is newer (a jump: counted as gaps, stepped)
                (
                    m(5 + (1 << 31) - 1, 1000),
                    vec![
                        Command(5 + (1 << 31) - 1, 0, false),
                        Telemetry(5 + (1 << 31) - 1),
                    ],
                ),
            ],
        },
        Case {
            name: "a_recovery_hello_is_answered_by_its_ack_alone",
            rule: "After a watchdog trip a Hello with the same configuration is answered by \
                   the HelloAck alone; the ticks until the next measurement send nothing \
                   (the watchdog is disarmed until it), and that measurement is stepped \
                   (any seq, dt the Hello's period) with the estimate kept",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(0, 0), vec![Command(0, 0, false)]),
                (
                    In::Ticks(4),
                    vec![Fault(0, 0), Command(0, status::WATCHDOG, true)],
                ),
                (h(), vec![Ack(7)]),
                (In::Ticks(20), vec![]),
                (m(100, 7_000_000), vec![Command(100, 0, false)]),
                (
                    m(101, 7_001_000),
                    vec![Command(101, 0, false), Telemetry(101)],
                ),
            ],
        },
        Case {
            name: "time_triggered_steps_the_newest_at_the_tick",
            rule: "With option bit 3 (sampled) a measurement is answered at the node's next \
                   tick, not on arrival; of two between ticks only the newer is stepped (the \
                   other overwritten, never answered); a tick with none sends nothing",
            steps: vec![
                (
                    In::Frame(7, M::Hello(hello_with(|h| h.options |= options::SAMPLED))),
                    vec![Ack(7)],
                ),
                (m(0, 0), vec![]),
                (In::Ticks(1), vec![Command(0, 0, false)]),
                (m(1, 1000), vec![]),
                (m(2, 2000), vec![]),
                (In::Ticks(1), vec![Command(2, 0, false), Telemetry(2)]),
                (In::Ticks(1), vec![]),
                (m(3, 3000), vec![]),
                (In::Ticks(1), vec![Command(3, 0, false)]),
            ],
        },
        Case {
            name: "a_trajectory_beyond_the_input_limit_is_refused_at_its_frame",
            rule: "A Trajectory whose amplitude (or velocity or acceleration term) exceeds \
                   the input limit 10⁶ is refused with reason 8 at its frame; the session \
                   goes on with the reference it had",
            steps: vec![
                (h(), vec![Ack(7)]),
                (
                    In::Frame(
                        12,
                        M::Trajectory({
                            let mut t = Trajectory::of(&PhasedSines::<2, 2>::section4());
                            t.a0[0] = 3e38;
                            t
                        }),
                    ),
                    vec![Reject(12, 8)],
                ),
                (m(0, 0), vec![Command(0, 0, false)]),
            ],
        },
        Case {
            name: "seq_wraps_without_lockout",
            rule: "seq compares as a serial number: 0 after 2³² − 1 is newer, stepped",
            steps: vec![
                (h(), vec![Ack(7)]),
                (m(u32::MAX, 0), vec![Command(u32::MAX, 0, false)]),
                (m(0, 1000), vec![Command(0, 0, false), Telemetry(0)]),
            ],
        },
        Case {
            name: "garbage_then_resynchronisation",
            rule: "Bytes up to a 0x00 that do not decode are one bad frame, dropped \
                   silently; the next frame is handled",
            steps: vec![
                (In::Bytes(vec![0x13, 0x37, 0xff, 0x00]), vec![]),
                (In::Frame(1, M::Heartbeat), vec![Heartbeat(1)]),
            ],
        },
    ]
}

/// Runs every case on a fresh node: the decoded frames against the rule, and the
/// whole run as the file's JSON.
fn run() -> Value {
    let mut out_cases = Vec::new();
    for case in cases() {
        let mut n = node();
        let mut steps = Vec::new();
        for (k, (input, want)) in case.steps.iter().enumerate() {
            let mut out = Outbox::new();
            let step = match input {
                In::Frame(seq, msg) => {
                    let b = frame(*seq, msg);
                    n.receive(&b, &mut out);
                    json!({ "in": hex(&b) })
                }
                In::Bytes(b) => {
                    n.receive(b, &mut out);
                    json!({ "in": hex(b) })
                }
                In::Ticks(t) => {
                    for _ in 0..*t {
                        n.tick(&mut out);
                    }
                    json!({ "ticks": t })
                }
            };
            let got = decoded(&out);
            let kinds: Vec<Out> = got.iter().map(|(_, o)| o.clone()).collect();
            // the rule in decoded terms; the bytes (the controller's torque bits, which
            // only the paper's law in f32 gives) are the file's
            assert_eq!(&kinds, want, "{}: step {k}", case.name);
            let mut step = step;
            step["out"] = json!(got.iter().map(|(b, _)| hex(b)).collect::<Vec<_>>());
            steps.push(step);
        }
        out_cases.push(json!({ "name": case.name, "rule": case.rule, "steps": steps }));
    }
    json!({
        "format": "tsmc-conformance 1",
        "node": "the two-link firmware node: N = 2, Q = 7, f32 controller on the model (28) of \
                 Section 4's arm (tsmc_core::TwoLinkParams::section4), the Section 4 reference \
                 as PhasedSines; the Hello of every case is the paper's gains at period_us = \
                 1000, watchdog_periods = 3, telemetry_every = 2 (seq 7), event-triggered but \
                 in the case time_triggered_steps_the_newest_at_the_tick (option bit 3)",
        "how": "for each case start a fresh node; for each step feed `in` (hex bytes) or tick \
                the node's period timer `ticks` times, and compare what the node sends with \
                `out` (hex frames, in order, each ending in its 0x00)",
        "cases": out_cases,
    })
}

#[test]
fn the_node_passes_the_conformance_suite() {
    let got = run();
    let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
    if std::env::var_os("TSMC_BLESS").is_some() {
        std::fs::write(FILE, &text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(FILE)
        .unwrap_or_else(|e| panic!("{FILE}: {e} (TSMC_BLESS=1 writes it)"));
    let want: Value = serde_json::from_str(&want).unwrap();
    for (g, w) in got["cases"]
        .as_array()
        .unwrap()
        .iter()
        .zip(want["cases"].as_array().unwrap())
    {
        assert_eq!(g, w, "case {}", g["name"]);
    }
    assert_eq!(got, want);
}

/// The file is runnable as data: replaying its bytes (not this file's cases) into a
/// fresh node gives its `out`, case by case, as another implementation would run it.
#[test]
fn the_file_replays_as_data() {
    let text = std::fs::read_to_string(FILE).unwrap();
    let suite: Value = serde_json::from_str(&text).unwrap();
    let unhex = |s: &str| {
        (0..s.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
            .collect::<Vec<u8>>()
    };
    let mut count = 0;
    for case in suite["cases"].as_array().unwrap() {
        let mut n = node();
        for step in case["steps"].as_array().unwrap() {
            let mut out = Outbox::new();
            if let Some(b) = step["in"].as_str() {
                n.receive(&unhex(b), &mut out);
            }
            for _ in 0..step["ticks"].as_u64().unwrap_or(0) {
                n.tick(&mut out);
            }
            let want: Vec<u8> = step["out"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(|f| unhex(f.as_str().unwrap()))
                .collect();
            assert_eq!(hex(&out), hex(&want), "{}", case["name"]);
            count += 1;
        }
    }
    assert!(count >= 30, "{count} steps");
}
