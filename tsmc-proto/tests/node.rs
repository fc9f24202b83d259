//! The controller node: handshake, sequence rules, watchdog.

use tsmc_core::{SumOfSines, TwoLink, TwoLinkParams};
use tsmc_proto::*;

type M = Message<2, 7>;
type TestNode = Node<f32, TwoLink<f32>, node::SineReference<2, 2>, 2, 7>;

fn node() -> TestNode {
    Node::new(
        TwoLinkParams::<f32>::section4().model(),
        node::SineReference::new(SumOfSines::section4()),
    )
}

fn hello(watchdog: u16) -> M {
    M::Hello(tsmc_proto::node::hello_of(
        &tsmc_core::Config::<f32, 2, 7>::paper(),
        1000,
        watchdog,
        0,
    ))
}

fn bytes(seq: u32, m: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(seq, m, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn meas(k: u32) -> M {
    M::Measurement(Measurement {
        time_us: 1000 * u64::from(k),
        q: [0.0, 0.0],
        qd: [0.0, 0.0],
    })
}

/// Feeds `input`, returns the decoded replies.
fn exchange(n: &mut TestNode, input: &[u8]) -> Vec<(u32, M)> {
    let mut out = Outbox::new();
    n.receive(input, &mut out);
    replies(&out)
}

fn replies(out: &[u8]) -> Vec<(u32, M)> {
    let mut d = Decoder::<2, 7>::new();
    out.iter()
        .filter_map(|&b| d.feed(b))
        .map(|r| r.map(|(h, m)| (h.seq, m)).unwrap())
        .collect()
}

fn tick(n: &mut TestNode) -> Vec<(u32, M)> {
    let mut out = Outbox::new();
    n.tick(&mut out);
    replies(&out)
}

fn command(r: &[(u32, M)]) -> Option<(u32, Command<2>)> {
    r.iter().find_map(|(s, m)| match m {
        M::Command(c) => Some((*s, *c)),
        _ => None,
    })
}

#[test]
fn handshake_then_control() {
    let mut n = node();
    // before the handshake: safe torque, flagged
    let (_, c) = command(&exchange(&mut n, &bytes(0, &meas(0)))).unwrap();
    assert_eq!((c.torque, c.status), ([0.0, 0.0], status::UNCONFIGURED));
    assert_eq!(exchange(&mut n, &bytes(9, &hello(5))), [(9, M::HelloAck)]);
    let (seq, c) = command(&exchange(&mut n, &bytes(1, &meas(1)))).unwrap();
    assert_eq!(
        seq, 1,
        "the command echoes the measurement's sequence number"
    );
    assert!(c.torque[0] != 0.0 && c.status & status::WATCHDOG == 0);
    assert_eq!(n.stats().steps, 1);
}

#[test]
fn refused_handshakes_say_why() {
    let mut n = node();
    let mut cases = Vec::new();
    let M::Hello(base) = hello(5) else {
        unreachable!()
    };
    cases.push((Hello { joints: 3, ..base }, RejectReason::Joints));
    cases.push((Hello { params: 5, ..base }, RejectReason::Params));
    cases.push((Hello { scalar: 1, ..base }, RejectReason::Scalar));
    cases.push((Hello { version: 9, ..base }, RejectReason::Version));
    cases.push((
        Hello {
            period_us: 0,
            ..base
        },
        RejectReason::Period,
    ));
    cases.push((
        Hello {
            k: [1.5, -1.0],
            ..base
        },
        RejectReason::Config,
    ));
    cases.push((Hello { p: (2, 3), ..base }, RejectReason::Config));
    for (h, why) in cases {
        assert_eq!(
            exchange(&mut n, &bytes(1, &M::Hello(h))),
            [(1, M::HelloReject(HelloReject { reason: why }))]
        );
    }
    assert_eq!(n.stats().hello_rejected, 7);
}

#[test]
fn duplicates_and_out_of_order_are_dropped() {
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(5)));
    assert!(command(&exchange(&mut n, &bytes(5, &meas(5)))).is_some());
    assert!(exchange(&mut n, &bytes(5, &meas(5))).is_empty());
    assert!(exchange(&mut n, &bytes(4, &meas(4))).is_empty());
    assert!(command(&exchange(&mut n, &bytes(8, &meas(8)))).is_some());
    let s = n.stats();
    assert_eq!(
        (s.duplicates, s.out_of_order, s.gaps, s.steps),
        (1, 1, 2, 2)
    );
}

#[test]
fn non_finite_measurement_is_rejected_safely() {
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(5)));
    let bad = M::Measurement(Measurement {
        time_us: 1000,
        q: [f32::NAN, 0.0],
        qd: [0.0, 0.0],
    });
    let (_, c) = command(&exchange(&mut n, &bytes(1, &bad))).unwrap();
    assert_eq!((c.torque, c.status), ([0.0, 0.0], status::REJECTED));
    assert_eq!(n.stats().rejected, 1);
}

/// Link cut: safe torque after `k` missed measurements, latched through the link's
/// return, cleared by a new handshake that keeps `Â`; bad frames never feed it.
#[test]
fn watchdog_trips_latches_and_clears() {
    let k = 5;
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(k)));
    for s in 1..=10 {
        assert!(tick(&mut n).is_empty());
        exchange(&mut n, &bytes(s, &meas(s)));
    }
    let a_hat = n.controller().unwrap().a_hat();
    // cut: ticks without measurements; a stream of corrupted frames does not help
    let mut garbage = bytes(11, &meas(11));
    garbage[3] ^= 0x40;
    let mut tripped_at = None;
    for i in 1..=20u32 {
        exchange(&mut n, &garbage);
        let r = tick(&mut n);
        if let Some((_, c)) = command(&r) {
            assert_eq!(
                (c.torque, c.status & status::WATCHDOG),
                ([0.0, 0.0], status::WATCHDOG)
            );
            tripped_at.get_or_insert(i);
        }
    }
    // ticks 1..=k are the k periods whose measurements went missing (the first tick
    // after a measurement is counted as 1): the safe torque comes at tick k + 1
    assert_eq!(tripped_at, Some(u32::from(k) + 1));
    assert!(n.faulted());
    assert_eq!(n.stats().watchdog_trips, 1);
    assert!(n.stats().crc + n.stats().cobs >= 20);
    // the link returns: still latched
    let (_, c) = command(&exchange(&mut n, &bytes(40, &meas(40)))).unwrap();
    assert_eq!(c.status & status::WATCHDOG, status::WATCHDOG);
    // a new handshake clears it and keeps the estimate
    assert_eq!(exchange(&mut n, &bytes(41, &hello(k))), [(41, M::HelloAck)]);
    assert!(!n.faulted());
    assert_eq!(n.controller().unwrap().a_hat(), a_hat);
    let (_, c) = command(&exchange(&mut n, &bytes(1, &meas(42)))).unwrap();
    assert_eq!(c.status & status::WATCHDOG, 0);
}

/// The watchdog's rule at a Hello, at every `watchdog_periods` from 1 to 20: armed by
/// the session's first measurement, not by the Hello. However many ticks pass between a
/// HelloAck and the first measurement, nothing is sent (no Fault, no WATCHDOG); from the
/// first measurement it trips at exactly tick `k + 1`; and the recovery Hello is
/// answered by a HelloAck alone, after which the same holds again — a host following
/// the spec recovers on its first Hello, however slow its next measurement.
#[test]
fn watchdog_is_armed_by_the_first_measurement_and_a_hello_recovers_at_once() {
    for k in 1..=20u16 {
        let mut n = node();
        let mut s = 0;
        for round in 0..3 {
            s += 1;
            assert_eq!(
                exchange(&mut n, &bytes(s, &hello(k))),
                [(s, M::HelloAck)],
                "k = {k}, round {round}: the Hello's answer is the HelloAck alone"
            );
            assert!(!n.faulted());
            for _ in 0..(3 * u32::from(k) + 50) {
                assert!(tick(&mut n).is_empty(), "k = {k}: disarmed until measured");
            }
            s += 1;
            let (_, c) = command(&exchange(&mut n, &bytes(s, &meas(s)))).unwrap();
            assert_eq!(c.status & (status::WATCHDOG | status::FAULT), 0, "k = {k}");
            let mut tripped_at = None;
            for i in 1..=u32::from(k) + 3 {
                let r = tick(&mut n);
                if fault(&r).is_some() {
                    assert_eq!(fault(&r), Some(FaultCode::Watchdog));
                    tripped_at.get_or_insert(i);
                }
                // once latched, one WATCHDOG command a tick, none before
                assert_eq!(command(&r).is_some(), i > u32::from(k), "k = {k}, tick {i}");
            }
            assert_eq!(tripped_at, Some(u32::from(k) + 1), "k = {k}");
        }
        assert_eq!(n.stats().watchdog_trips, 3);
    }
}

fn meas_at(time_us: u64) -> M {
    M::Measurement(Measurement {
        time_us,
        q: [0.0, 0.0],
        qd: [0.0, 0.0],
    })
}

fn fault(r: &[(u32, M)]) -> Option<FaultCode> {
    r.iter().find_map(|(_, m)| match m {
        M::Fault(f) => Some(f.code),
        _ => None,
    })
}

fn reject(r: &[(u32, M)]) -> Option<RejectReason> {
    r.iter().find_map(|(_, m)| match m {
        M::HelloReject(h) => Some(h.reason),
        _ => None,
    })
}

/// Sequence numbers compare modulo 2³²: the measurement after seq 2³² − 1 is seq 0, and
/// the node keeps controlling across the wrap (it used to drop every later one).
#[test]
fn seq_wraps_without_lockout() {
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(5)));
    let mut t = 1000;
    for seq in [u32::MAX - 2, u32::MAX - 1, u32::MAX, 0, 1, 2] {
        let (s, c) = command(&exchange(&mut n, &bytes(seq, &meas_at(t)))).unwrap();
        assert_eq!((s, c.status & (status::REJECTED | status::FAULT)), (seq, 0));
        t += 1000;
    }
    assert_eq!(n.stats().steps, 6);
    assert_eq!((n.stats().out_of_order, n.stats().gaps), (0, 0));
    // half the sequence space behind is out of order, not newer
    let r = exchange(&mut n, &bytes(2u32.wrapping_sub(1 << 31), &meas_at(t)));
    assert!(command(&r).is_none());
    assert_eq!(n.stats().out_of_order, 1);
    // a duplicate of the last is dropped
    assert!(command(&exchange(&mut n, &bytes(2, &meas_at(t)))).is_none());
    assert_eq!(n.stats().duplicates, 1);
}

/// Times beyond 2³² µs (71.6 minutes) cross the wire and drive the reference: the
/// node's torque at t = 4,296 s equals the one of a node that sees the same state at
/// the same time (the `u32` field used to wrap to 1.03 s there).
#[test]
fn time_past_u32_microseconds() {
    let t0 = (1u64 << 32) + 5_000_000; // 4,299.97 s
    let mut a = node();
    exchange(&mut a, &bytes(0, &hello(5)));
    let (_, ca) = command(&exchange(&mut a, &bytes(1, &meas_at(t0)))).unwrap();
    // the same first step computed from the reference at t0 directly
    let r = SumOfSines::<f64, 2, 2>::section4();
    let mut ctl = tsmc_core::Controller::new(
        TwoLinkParams::<f32>::section4().model(),
        tsmc_core::Config::<f32, 2, 7>::paper(),
    )
    .unwrap();
    let rp = r.evaluate_reduced(t0 as f64 * 1e-6);
    let m = tsmc_core::Measurement {
        q: nalgebra::SVector::zeros(),
        qd: nalgebra::SVector::zeros(),
    };
    let want = ctl.step(&m, &rp, 1e-3).unwrap().torque;
    assert_eq!(ca.torque, [want[0], want[1]]);
    // and the wrapped time would have given another torque
    let mut b = node();
    exchange(&mut b, &bytes(0, &hello(5)));
    let (_, cb) = command(&exchange(&mut b, &bytes(1, &meas_at(t0 & 0xFFFF_FFFF)))).unwrap();
    assert_ne!(ca.torque, cb.torque);
}

/// A forward time jump beyond the controller's longest step (1 s) latches a
/// TimeJump fault with a Fault frame; every later measurement gets the safe torque
/// and the FAULT bit; a new Hello clears it and control resumes.
#[test]
fn time_jump_is_a_fault_and_a_hello_recovers() {
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(5)));
    command(&exchange(&mut n, &bytes(1, &meas_at(1000)))).unwrap();
    let r = exchange(&mut n, &bytes(2, &meas_at(1000 + 1_000_001)));
    assert_eq!(fault(&r), Some(FaultCode::TimeJump));
    let (_, c) = command(&r).unwrap();
    assert_eq!((c.torque, c.status), ([0.0, 0.0], status::FAULT));
    // latched: an ordinary next measurement is answered safely too
    let (_, c) = command(&exchange(&mut n, &bytes(3, &meas_at(1_002_001)))).unwrap();
    assert_eq!(c.status, status::FAULT);
    assert!(n.faulted());
    assert_eq!(exchange(&mut n, &bytes(1, &hello(5))), [(1, M::HelloAck)]);
    let (_, c) = command(&exchange(&mut n, &bytes(4, &meas_at(1_003_001)))).unwrap();
    assert_eq!(c.status & (status::FAULT | status::REJECTED), 0);
    assert!(c.torque[0] != 0.0);
    // exactly 1 s is still a step
    let r = exchange(&mut n, &bytes(5, &meas_at(2_003_001)));
    assert_eq!(fault(&r), None);
}

/// A newer measurement whose time is not after the last accepted one latches
/// TimeReversed.
#[test]
fn time_reversed_is_a_fault() {
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(5)));
    command(&exchange(&mut n, &bytes(1, &meas_at(5000)))).unwrap();
    let r = exchange(&mut n, &bytes(2, &meas_at(5000)));
    assert_eq!(fault(&r), Some(FaultCode::TimeReversed));
    assert_eq!(command(&r).unwrap().1.status, status::FAULT);
}

/// `watchdog_periods` measurements in a row refused by the controller (non-finite
/// input) latch the Refused fault; a Hello clears it.
#[test]
fn persistent_refusal_is_a_fault() {
    let mut n = node();
    exchange(&mut n, &bytes(0, &hello(3)));
    let bad = |t: u64| {
        M::Measurement(Measurement {
            time_us: t,
            q: [f32::NAN, 0.0],
            qd: [0.0, 0.0],
        })
    };
    for k in 1..3u32 {
        let r = exchange(&mut n, &bytes(k, &bad(u64::from(k) * 1000)));
        assert_eq!(command(&r).unwrap().1.status, status::REJECTED);
        assert_eq!(fault(&r), None);
    }
    let r = exchange(&mut n, &bytes(3, &bad(3000)));
    assert_eq!(fault(&r), Some(FaultCode::Refused));
    assert_eq!(command(&r).unwrap().1.status, status::FAULT);
    // a good one in between resets the count
    let mut m = node();
    exchange(&mut m, &bytes(0, &hello(3)));
    for k in 1..20u32 {
        let msg = if k % 3 == 0 {
            meas(k)
        } else {
            bad(u64::from(k) * 1000)
        };
        let r = exchange(&mut m, &bytes(k, &msg));
        assert_eq!(fault(&r), None, "measurement {k}");
    }
    assert_eq!(exchange(&mut n, &bytes(7, &hello(3))), [(7, M::HelloAck)]);
    assert!(!n.faulted());
}

/// A Hello for another arm size, with an unknown option bit, or with a watchdog of
/// zero periods is refused with its reason (the size used to get silence).
#[test]
fn hello_rejects_name_the_reason() {
    let cfg3 = tsmc_core::Config::<f32, 3, 9>::with_paper_gains(nalgebra::SVector::repeat(0.1));
    let h3 = Message::<3, 9>::Hello(tsmc_proto::node::hello_of(&cfg3, 1000, 10, 0));
    let mut buf = [0u8; MAX_FRAME];
    let k = encode(4, &h3, &mut buf).unwrap();
    let mut n = node();
    let r = exchange(&mut n, &buf[..k]);
    assert_eq!(
        r,
        [(
            4,
            M::HelloReject(HelloReject {
                reason: RejectReason::Joints
            })
        )]
    );
    // same N, another Q
    let cfg = tsmc_core::Config::<f32, 2, 6>::with_paper_gains(nalgebra::SVector::repeat(0.1));
    let h = Message::<2, 6>::Hello(tsmc_proto::node::hello_of(&cfg, 1000, 10, 0));
    let k = encode(5, &h, &mut buf).unwrap();
    assert_eq!(
        reject(&exchange(&mut n, &buf[..k])),
        Some(RejectReason::Params)
    );
    // unknown option bit
    let M::Hello(mut h) = hello(10) else {
        unreachable!()
    };
    h.options |= 1 << 7;
    assert_eq!(
        reject(&exchange(&mut n, &bytes(6, &M::Hello(h)))),
        Some(RejectReason::Options)
    );
    assert_eq!(
        reject(&exchange(&mut n, &bytes(7, &hello(0)))),
        Some(RejectReason::Watchdog)
    );
    assert_eq!(n.stats().hello_rejected, 4);
    assert!(n.controller().is_none(), "nothing was configured");
}

/// A trajectory over the wire: refused before a handshake and with a non-finite
/// coefficient; accepted after one, and then followed (a measurement on the built-in
/// reference gets another torque than the same measurement on a moved reference, and
/// exactly the torque of a node built with the moved one); forgotten at the next Hello.
#[test]
fn a_trajectory_over_the_wire_is_checked_followed_and_forgotten_at_a_hello() {
    let moved = SumOfSines::<f64, 2, 2> {
        offset: nalgebra::SVector::<f64, 2>::new(0.2, 0.9),
        ..SumOfSines::section4()
    };
    let wire = Trajectory::of(&tsmc_core::PhasedSines::from_sines(&moved).unwrap());
    let mut n = node();
    assert_eq!(
        reject(&exchange(&mut n, &bytes(1, &M::Trajectory(wire)))),
        Some(RejectReason::Trajectory)
    );
    exchange(&mut n, &bytes(2, &hello(5)));
    let mut bad = wire;
    bad.aw1[1] = f32::INFINITY;
    assert_eq!(
        reject(&exchange(&mut n, &bytes(3, &M::Trajectory(bad)))),
        Some(RejectReason::Trajectory)
    );
    let ack = exchange(&mut n, &bytes(4, &M::Trajectory(wire)));
    assert_eq!(ack, vec![(4, M::HelloAck)]);
    let on_wire = command(&exchange(&mut n, &bytes(5, &meas(1)))).unwrap().1;
    // a node built with the moved reference: the same torque, bit for bit
    let mut built: TestNode = Node::new(
        TwoLinkParams::<f32>::section4().model(),
        node::SineReference::new(moved),
    );
    exchange(&mut built, &bytes(2, &hello(5)));
    let want = command(&exchange(&mut built, &bytes(5, &meas(1))))
        .unwrap()
        .1;
    assert_eq!(on_wire.torque, want.torque);
    // the built-in reference gives another torque
    let mut plain = node();
    exchange(&mut plain, &bytes(2, &hello(5)));
    let other = command(&exchange(&mut plain, &bytes(5, &meas(1))))
        .unwrap()
        .1;
    assert_ne!(on_wire.torque, other.torque);
    // a new Hello: back to the built-in reference
    exchange(&mut n, &bytes(6, &hello(6)));
    let again = command(&exchange(&mut n, &bytes(7, &meas(1)))).unwrap().1;
    assert_eq!(again.torque, other.torque);
}

/// A trajectory the controller could not follow is refused at its own frame, never
/// acknowledged and then refusing every measurement (a 3e38 amplitude used to be
/// acknowledged, and every measurement after it REJECTED until Fault 3): the bound is
/// the controller's input limit (1e6) on `|c| + |A0| + |A1|`, `|A0ω0| + |A1ω1|` and
/// `|A0ω0²| + |A1ω1²|`, each term refused alone and in sum; at the limit it is taken,
/// and the node then controls.
#[test]
fn a_trajectory_beyond_the_input_limit_is_refused_at_its_frame() {
    let wire = Trajectory::of(
        &tsmc_core::PhasedSines::from_sines(&SumOfSines::<f64, 2, 2>::section4()).unwrap(),
    );
    let limit = 1e6f32;
    type Field = fn(&mut Trajectory<2>) -> &mut [f32; 2];
    let fields: [(&str, Field); 7] = [
        ("offset", |t| &mut t.offset),
        ("a0", |t| &mut t.a0),
        ("a1", |t| &mut t.a1),
        ("aw0", |t| &mut t.aw0),
        ("aw1", |t| &mut t.aw1),
        ("aww0", |t| &mut t.aww0),
        ("aww1", |t| &mut t.aww1),
    ];
    for (name, field) in fields {
        for joint in 0..2 {
            for value in [3e38f32, -3e38, 2.0 * limit, f32::MAX] {
                let mut n = node();
                exchange(&mut n, &bytes(1, &hello(5)));
                let mut t = wire;
                field(&mut t)[joint] = value;
                assert_eq!(
                    reject(&exchange(&mut n, &bytes(2, &M::Trajectory(t)))),
                    Some(RejectReason::Trajectory),
                    "{name}[{joint}] = {value}"
                );
                // the session goes on with the built-in reference: controlled
                let (_, c) = command(&exchange(&mut n, &bytes(3, &meas(1)))).unwrap();
                assert_eq!(c.status & (status::REJECTED | status::FAULT), 0, "{name}");
            }
        }
    }
    // two terms each within the limit whose sum is beyond it: refused
    let mut n = node();
    exchange(&mut n, &bytes(1, &hello(5)));
    let mut t = wire;
    (t.a0[0], t.a1[0], t.offset[0]) = (0.6 * limit, 0.6 * limit, 0.0);
    assert_eq!(
        reject(&exchange(&mut n, &bytes(2, &M::Trajectory(t)))),
        Some(RejectReason::Trajectory)
    );
    // at the limit: taken, and followed without a refusal
    let mut t = wire;
    (t.a0[0], t.a1[0], t.offset[0]) = (0.5 * limit, 0.25 * limit, 0.25 * limit);
    assert!(t.bounded_by(limit));
    assert_eq!(
        exchange(&mut n, &bytes(3, &M::Trajectory(t))),
        [(3, M::HelloAck)]
    );
    let (_, c) = command(&exchange(&mut n, &bytes(4, &meas(1)))).unwrap();
    assert_eq!(c.status & status::REJECTED, 0);
}

/// A Hello starts its session afresh, whatever the session before it left. The first
/// session sets a session's state — time-triggered, with a Trajectory of its own,
/// measurements stepped (the last seq and time, the Telemetry count), one refused (the
/// refusals in a row), idle ticks — and ends either with a time jump latching Fault 1
/// or with a measurement waiting for its tick; then a Hello of another configuration
/// (another watchdog: the estimate starts from its `a_hat0`, as on a fresh node). From
/// that Hello on the node sends, byte for byte, what a fresh node given the same Hello,
/// frames and ticks sends: from seq 0 again, three refused measurements (one short of
/// Fault 3 if the count starts afresh), measurements stepped at the tick, a Telemetry,
/// idle ticks, a watchdog trip and its latched Commands. The node keeps a session's
/// state in one struct reset whole at an accepted Hello; state kept outside it and not
/// reset shows here as a difference (checked, with the reset written field by field,
/// by deleting each line in turn: the Telemetry count, the Trajectory, the pending
/// measurement, the refusals in a row, the fault and the last seq each failed this
/// test; the last time and the idle ticks are not observable once the last seq is
/// reset and the watchdog disarmed).
#[test]
fn a_hello_starts_the_session_afresh() {
    let cfg = tsmc_core::Config::<f32, 2, 7>::paper();
    let mut sampled = tsmc_proto::node::hello_of(&cfg, 1000, 3, 2);
    sampled.options |= options::SAMPLED;
    let mut second = tsmc_proto::node::hello_of(&cfg, 1000, 4, 2);
    second.options |= options::SAMPLED;
    let mut trajectory = Trajectory::of(&tsmc_core::PhasedSines::<2, 2>::section4());
    trajectory.offset[0] += 0.25;
    let q = |k: u32, q: [f32; 2]| {
        M::Measurement(Measurement {
            time_us: 1000 * u64::from(k),
            q,
            qd: [0.1, -0.2],
        })
    };
    for ends_faulted in [true, false] {
        let mut old = node();
        let mut first = Vec::new();
        first.extend(exchange(&mut old, &bytes(1, &M::Hello(sampled))));
        first.extend(exchange(&mut old, &bytes(2, &M::Trajectory(trajectory))));
        for k in 1..=5 {
            first.extend(exchange(&mut old, &bytes(k, &q(k, [0.6, 1.1]))));
            first.extend(tick(&mut old));
        }
        first.extend(exchange(&mut old, &bytes(6, &q(6, [2e6, 0.0]))));
        first.extend(tick(&mut old));
        first.extend(tick(&mut old));
        if ends_faulted {
            first.extend(exchange(&mut old, &bytes(7, &q(7_000, [0.6, 1.1]))));
            first.extend(tick(&mut old));
            assert_eq!(fault(&first), Some(FaultCode::TimeJump), "{first:?}");
        } else {
            // left waiting for the next tick
            first.extend(exchange(&mut old, &bytes(7, &q(9, [0.6, 1.1]))));
        }
        // the first session did reach each state it is meant to leave behind
        assert!(
            first.iter().any(|(_, m)| matches!(m, M::Telemetry(_))),
            "{first:?}"
        );
        assert!(
            first
                .iter()
                .any(|(_, m)| matches!(m, M::Command(c) if c.status & status::REJECTED != 0)),
            "{first:?}"
        );
        let mut fresh = node();
        let hello = bytes(9, &M::Hello(second));
        // the raw bytes the node sends for the second session's frames and ticks
        let then = |n: &mut TestNode| {
            let mut all = Vec::new();
            let feed = |n: &mut TestNode, b: &[u8], all: &mut Vec<u8>| {
                let mut out = Outbox::new();
                n.receive(b, &mut out);
                all.extend_from_slice(&out);
            };
            let step = |n: &mut TestNode, all: &mut Vec<u8>| {
                let mut out = Outbox::new();
                n.tick(&mut out);
                all.extend_from_slice(&out);
            };
            feed(n, &hello, &mut all);
            step(n, &mut all);
            // three refused first (one short of Fault 3 at watchdog 4, if the count
            // starts afresh), then stepped ones
            for k in 0..=2 {
                feed(n, &bytes(k, &q(k, [2e6, 0.0])), &mut all);
                step(n, &mut all);
            }
            for k in 3..=8 {
                feed(n, &bytes(k, &q(k, [0.6, 1.1])), &mut all);
                step(n, &mut all);
            }
            for _ in 0..8 {
                step(n, &mut all);
            }
            feed(n, &bytes(9, &q(9, [0.6, 1.1])), &mut all);
            all
        };
        let (a, b) = (then(&mut old), then(&mut fresh));
        let (ra, rb) = (replies(&a), replies(&b));
        // the second session reached a Telemetry, refusals and a watchdog trip
        assert!(
            rb.iter().any(|(_, m)| matches!(m, M::Telemetry(_))),
            "{rb:?}"
        );
        assert_eq!(fault(&rb), Some(FaultCode::Watchdog), "{rb:?}");
        assert_eq!(ra, rb, "ends faulted: {ends_faulted}");
        assert_eq!(a, b, "the same bytes");
    }
}

/// A frame of kind 10 (`SpatialGeometry`, CRC valid) as its raw bytes: `body` after the
/// tag and the seq, whatever it holds.
fn raw_spatial_frame(seq: u32, body: &[u8]) -> Vec<u8> {
    let mut raw = vec![(VERSION << 4) | Kind::SpatialGeometry as u8];
    // the seq as the wire carries it (postcard's varint)
    let mut varint = [0u8; 5];
    raw.extend_from_slice(postcard::to_slice(&seq, &mut varint).unwrap());
    raw.extend_from_slice(body);
    let crc = frame::CRC32.checksum(&raw);
    raw.extend_from_slice(&crc.to_le_bytes());
    let mut buf = vec![0u8; raw.len() + raw.len() / 254 + 2];
    let n = cobs::encode(&raw, &mut buf).unwrap();
    buf.truncate(n);
    buf.push(0);
    buf
}

/// A SpatialGeometry to a node whose model is not a spatial chain (the two-link one) is
/// refused by reason 9 with its seq, unread: a well-formed chain and bytes that are no
/// chain at all get the same answer, count as frames received whole, and leave the
/// session as it was (the next measurement is stepped). A node whose model is a spatial
/// chain reads the body, and counts the bytes that are no chain as a body error.
#[test]
fn a_spatial_geometry_to_another_model_is_refused_unread() {
    use tsmc_core::base::BaseModel;
    use tsmc_core::spatial::{Joint, JointKind, Pose};
    use tsmc_core::Spatial;
    let joint = |z: f32| {
        let origin = Pose {
            rotation: nalgebra::Matrix3::identity(),
            translation: nalgebra::Vector3::new(0.0, 0.0, z),
        };
        Joint::new(JointKind::Revolute, origin, nalgebra::Vector3::y()).unwrap()
    };
    let arm = Spatial::new(
        [joint(0.3), joint(0.4)],
        nalgebra::Vector3::new(0.0, 0.0, -9.81f32),
    )
    .unwrap();
    let chain = BaseModel::<_, 20, 7>::new(arm, &[0, 1, 2, 3, 4, 5, 6]).unwrap();
    let well_formed = bytes(
        11,
        &M::SpatialGeometry(chain.spatial_geometry::<7>().unwrap()),
    );
    let no_chain = raw_spatial_frame(12, &[0xFF; 5]);

    let mut n = node();
    assert_eq!(
        exchange(&mut n, &bytes(1, &hello(5))),
        vec![(1, M::HelloAck)]
    );
    let geometry = M::HelloReject(HelloReject {
        reason: RejectReason::Geometry,
    });
    assert_eq!(exchange(&mut n, &well_formed), vec![(11, geometry)]);
    assert_eq!(exchange(&mut n, &no_chain), vec![(12, geometry)]);
    let s = n.stats();
    assert_eq!((s.frames_ok, s.body, s.hello_rejected), (3, 0, 2), "{s:?}");
    let r = exchange(&mut n, &bytes(13, &meas(1)));
    assert!(
        command(&r).is_some_and(|(seq, c)| seq == 13 && c.status == 0),
        "{r:?}"
    );

    // a spatial chain's node reads the body: the bytes that are no chain are a body
    // error, counted, with no answer
    let mut sn: Node<f32, _, node::SineReference<2, 2>, 2, 7> =
        Node::new(chain, node::SineReference::new(SumOfSines::section4()));
    let mut out = Outbox::new();
    sn.receive(&no_chain, &mut out);
    assert!(out.is_empty());
    assert_eq!((sn.stats().frames_ok, sn.stats().body), (0, 1));
}

/// A node keeps each step's whole output (its regressor included) only when asked, as
/// an emulation that looks inside does: a firmware's node copies none every period. The
/// kept output is the step that answered the measurement, under its seq.
#[test]
fn a_node_keeps_its_outputs_only_when_asked() {
    for keep in [false, true] {
        let mut n = node();
        if keep {
            n.keep_outputs();
        }
        exchange(&mut n, &bytes(1, &hello(5)));
        let r = exchange(&mut n, &bytes(2, &meas(1)));
        let (_, c) = command(&r).expect("a command");
        match n.last_output() {
            None => assert!(!keep),
            Some((seq, o)) => {
                assert!(keep);
                assert_eq!(*seq, 2);
                let torque: [f32; 2] = o.torque.into();
                assert_eq!(torque, c.torque);
            }
        }
    }
}
