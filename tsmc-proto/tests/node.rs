//! The controller node: handshake, sequence rules, watchdog.

use tsmc_core::{SumOfSines, TwoLink, TwoLinkParams};
use tsmc_proto::*;

type M = Message<2, 7>;
type TestNode = Node<f32, TwoLink<f32>, SumOfSines<f64, 2, 2>, 2, 7>;

fn node() -> TestNode {
    Node::new(
        TwoLinkParams::<f32>::section4().model(),
        SumOfSines::section4(),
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
        time_us: 1000 * k,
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
