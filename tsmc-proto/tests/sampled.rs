//! The time-triggered node (`options::SAMPLED`): measurements are taken as they arrive
//! and stepped at the node's own tick, the newest one winning, as a motor controller
//! samples its sensors in its control interrupt.

use tsmc_core::{SumOfSines, TwoLinkParams};
use tsmc_proto::*;

type M = Message<2, 7>;
type TestNode = Node<f32, tsmc_core::TwoLink<f32>, node::SineReference<2, 2>, 2, 7>;

fn node() -> TestNode {
    Node::new(
        TwoLinkParams::<f32>::section4().model(),
        node::SineReference::new(SumOfSines::section4()),
    )
}

fn hello(sampled: bool, watchdog: u16, telemetry_every: u16) -> M {
    let mut h = node::hello_of(
        &tsmc_core::Config::<f32, 2, 7>::paper(),
        1000,
        watchdog,
        telemetry_every,
    );
    if sampled {
        h.options |= options::SAMPLED;
    }
    M::Hello(h)
}

fn bytes(seq: u32, m: &M) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(seq, m, &mut buf).unwrap();
    buf[..n].to_vec()
}

/// Measurement `k`: at `k` ms, a state that moves with `k` (so that every step differs).
fn meas(k: u32) -> M {
    let x = k as f32 * 1e-3;
    M::Measurement(Measurement {
        time_us: 1000 * u64::from(k),
        q: [0.1 * x, -0.2 * x],
        qd: [0.05, -0.1],
    })
}

fn replies(out: &[u8]) -> Vec<(u32, M)> {
    let mut d = Decoder::<2, 7>::new();
    out.iter()
        .filter_map(|&b| d.feed(b))
        .map(|r| r.map(|(h, m)| (h.seq, m)).unwrap())
        .collect()
}

fn receive(n: &mut TestNode, input: &[u8]) -> Vec<(u32, M)> {
    let mut out = Outbox::new();
    n.receive(input, &mut out);
    replies(&out)
}

fn tick(n: &mut TestNode) -> Vec<(u32, M)> {
    let mut out = Outbox::new();
    n.tick(&mut out);
    replies(&out)
}

fn commands(r: &[(u32, M)]) -> Vec<(u32, Command<2>)> {
    r.iter()
        .filter_map(|(s, m)| match m {
            M::Command(c) => Some((*s, *c)),
            _ => None,
        })
        .collect()
}

/// One measurement a period: the time-triggered node answers at the tick, with the same
/// sequence numbers and the same torque bits as the event-triggered node answering on
/// arrival (the step sees the measurement's own time, not the tick's), Telemetry
/// included.
#[test]
fn one_sample_a_tick_equals_event_triggered_bit_for_bit() {
    let (mut ev, mut tt) = (node(), node());
    assert_eq!(
        receive(&mut ev, &bytes(0, &hello(false, 5, 3))),
        [(0, M::HelloAck)]
    );
    assert_eq!(
        receive(&mut tt, &bytes(0, &hello(true, 5, 3))),
        [(0, M::HelloAck)]
    );
    assert!(!ev.sampled() && tt.sampled());
    for k in 1..=50 {
        let frame = bytes(k, &meas(k));
        let want = receive(&mut ev, &frame);
        assert!(tick(&mut ev).is_empty());
        assert!(
            receive(&mut tt, &frame).is_empty(),
            "a time-triggered node answers at its tick, not on arrival"
        );
        assert_eq!(tick(&mut tt), want, "period {k}");
    }
    assert_eq!(tt.stats().steps, 50);
    assert_eq!((tt.stats().stale_ticks, tt.stats().overwritten), (0, 0));
    assert_eq!(
        ev.controller().unwrap().a_hat(),
        tt.controller().unwrap().a_hat()
    );
}

/// Two measurements before a tick: the newer is stepped, the older counted as
/// overwritten, and the step spans the time since the last stepped one — the same
/// torques as an event-triggered node that never saw the overwritten measurement.
/// A tick with nothing new sends nothing and counts a stale tick.
#[test]
fn the_newest_sample_wins_and_a_stale_tick_sends_nothing() {
    let (mut ev, mut tt) = (node(), node());
    receive(&mut ev, &bytes(0, &hello(false, 5, 0)));
    receive(&mut tt, &bytes(0, &hello(true, 5, 0)));
    let mut want = Vec::new();
    let mut got = Vec::new();
    for k in [1, 2, 4, 7, 8] {
        want.extend(commands(&receive(&mut ev, &bytes(k, &meas(k)))));
    }
    // arrivals between ticks: 1 | 2 | 3 4 | (none) | 5 6 7 | 8
    for batch in [&[1u32][..], &[2], &[3, 4], &[], &[5, 6, 7], &[8]] {
        for &k in batch {
            assert!(receive(&mut tt, &bytes(k, &meas(k))).is_empty());
        }
        got.extend(commands(&tick(&mut tt)));
    }
    assert_eq!(got, want);
    let s = tt.stats();
    assert_eq!(
        (s.steps, s.overwritten, s.stale_ticks, s.gaps),
        (5, 3, 1, 0)
    );
}

/// The watchdog counts ticks as on an event-triggered node: the safe torque comes at
/// tick k + 1 after the last measurement, latched until a new Hello.
#[test]
fn the_watchdog_trips_at_the_same_tick() {
    let k = 4;
    let mut n = node();
    receive(&mut n, &bytes(0, &hello(true, k, 0)));
    receive(&mut n, &bytes(1, &meas(1)));
    assert_eq!(commands(&tick(&mut n)).len(), 1);
    let mut tripped_at = None;
    for i in 1..=10u32 {
        if let Some((_, c)) = commands(&tick(&mut n)).first() {
            assert_eq!((c.torque, c.status), ([0.0, 0.0], status::WATCHDOG));
            tripped_at.get_or_insert(i);
        }
    }
    // the tick that stepped measurement 1 counts as the first idle tick
    assert_eq!(tripped_at, Some(u32::from(k)));
    assert!(n.faulted());
    // a measurement while latched is answered safely, at the tick
    assert!(receive(&mut n, &bytes(2, &meas(20))).is_empty());
    let r = commands(&tick(&mut n));
    assert_eq!(r[0].0, 2);
    assert_eq!(r[0].1.status, status::WATCHDOG);
    assert_eq!(
        receive(&mut n, &bytes(3, &hello(true, k, 0))),
        [(3, M::HelloAck)]
    );
    assert!(!n.faulted());
}

/// Every other rule applies at the tick: a time that goes back latches its fault there.
#[test]
fn a_reversed_time_is_a_fault_at_the_tick() {
    let mut n = node();
    receive(&mut n, &bytes(0, &hello(true, 5, 0)));
    receive(&mut n, &bytes(1, &meas(5)));
    tick(&mut n);
    receive(&mut n, &bytes(2, &meas(3)));
    let r = tick(&mut n);
    assert!(r
        .iter()
        .any(|(_, m)| matches!(m, M::Fault(f) if f.code == FaultCode::TimeReversed)));
    assert_eq!(commands(&r)[0].1.status, status::FAULT);
}

/// A platform without a periodic timer withdraws the bit and the Hello is refused with
/// the reason; an event-triggered Hello after a time-triggered one steps on arrival
/// again and drops the measurement that was waiting for a tick.
#[test]
fn refused_where_withdrawn_and_switched_back_by_a_hello() {
    let mut n = node();
    n.withdraw_options(options::SAMPLED);
    assert_eq!(
        receive(&mut n, &bytes(0, &hello(true, 5, 0))),
        [(
            0,
            M::HelloReject(HelloReject {
                reason: RejectReason::Options
            })
        )]
    );
    // a period longer than the platform's timer can make: refused, an event-triggered
    // Hello with the same period is not
    let mut n = node();
    n.limit_sampled_period(999);
    assert_eq!(
        receive(&mut n, &bytes(0, &hello(true, 5, 0))),
        [(
            0,
            M::HelloReject(HelloReject {
                reason: RejectReason::Period
            })
        )]
    );
    assert_eq!(
        receive(&mut n, &bytes(1, &hello(false, 5, 0))),
        [(1, M::HelloAck)]
    );
    let mut n = node();
    n.limit_sampled_period(1000);
    receive(&mut n, &bytes(0, &hello(true, 5, 0)));
    assert!(n.sampled());
    assert!(receive(&mut n, &bytes(1, &meas(1))).is_empty());
    assert_eq!(
        receive(&mut n, &bytes(2, &hello(false, 5, 0))),
        [(2, M::HelloAck)]
    );
    assert!(!n.sampled());
    assert!(
        tick(&mut n).is_empty(),
        "the waiting measurement was dropped"
    );
    assert_eq!(commands(&receive(&mut n, &bytes(3, &meas(2)))).len(), 1);
}
