//! The arm's geometry over the wire: checked, taken bit for bit, required where the
//! platform says so, and forgotten at every Hello.

use tsmc_core::{Config, PhasedSines, Planar, SumOfSines, TwoLink, TwoLinkParams};
use tsmc_proto::*;

/// A planar chain of three links, the size of `scenarios/three_link.toml`.
const N: usize = 3;
const Q: usize = 9;
type M3 = Message<N, Q>;
type Chain = Node<f32, Planar<f32, N>, PhasedSines<N, 2>, N, Q>;

fn arm() -> Planar<f32, N> {
    Planar {
        lengths: [0.6, 0.5, 0.3],
        g: 9.81,
    }
}

/// A reference that moves every joint (two sines a joint).
fn reference() -> PhasedSines<N, 2> {
    let h = -core::f64::consts::FRAC_PI_2;
    PhasedSines::new(
        [0.5, 0.8, -0.4],
        [[0.3, 0.2], [0.4, 0.2], [0.5, 0.2]],
        [[0.7, 0.1], [0.9, 0.13], [1.1, 0.17]],
        [[h, h], [h, h], [h, h]],
    )
    .unwrap()
}

/// A node built as the `planar3` firmware is: no arm and no reference to assume.
fn firmware_like() -> Chain {
    let mut n = Node::new(
        Planar {
            lengths: [f32::NAN; N],
            g: f32::NAN,
        },
        PhasedSines::new([0.0; N], [[0.0; 2]; N], [[0.0; 2]; N], [[0.0; 2]; N]).unwrap(),
    );
    n.require_setup();
    n
}

/// A node that knows the arm and the reference from the start.
fn built_with_both() -> Chain {
    Node::new(arm(), reference())
}

fn hello(watchdog: u16) -> M3 {
    let mut a = [0.0f64; Q];
    a[..N].copy_from_slice(&[0.06, 0.03, 0.005]);
    let cfg = Config::<f32, N, Q>::with_paper_gains(nalgebra::SVector::from_iterator(
        a.iter().map(|&x| x as f32),
    ));
    M3::Hello(node::hello_of(&cfg, 1000, watchdog, 0))
}

fn bytes<const A: usize, const B: usize>(seq: u32, m: &Message<A, B>) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(seq, m, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn exchange<Mo, R, const A: usize, const B: usize>(
    n: &mut Node<f32, Mo, R, A, B>,
    input: &[u8],
) -> Vec<(u32, Message<A, B>)>
where
    Mo: tsmc_core::ArmModel<f32, A, B> + WireModel<A> + Clone,
    R: node::Reference<f32, A>,
{
    let mut out = Outbox::new();
    n.receive(input, &mut out);
    let mut d = Decoder::<A, B>::new();
    out.iter()
        .filter_map(|&b| d.feed(b))
        .map(|r| r.map(|(h, m)| (h.seq, m)).unwrap())
        .collect()
}

fn meas(k: u32) -> M3 {
    let t = f64::from(k) * 1e-3;
    M3::Measurement(Measurement {
        time_us: 1000 * u64::from(k),
        q: [0.4 + t as f32, 0.7, -0.3],
        qd: [0.1, -0.2, 0.3],
    })
}

fn command<const A: usize, const B: usize>(r: &[(u32, Message<A, B>)]) -> Command<A> {
    r.iter()
        .find_map(|(_, m)| match m {
            Message::Command(c) => Some(*c),
            _ => None,
        })
        .expect("a command")
}

fn reject<const A: usize, const B: usize>(r: &[(u32, Message<A, B>)]) -> Option<RejectReason> {
    r.iter().find_map(|(_, m)| match m {
        Message::HelloReject(x) => Some(x.reason),
        _ => None,
    })
}

fn geometry() -> M3 {
    M3::Geometry(arm().geometry().unwrap())
}

fn trajectory() -> M3 {
    M3::Trajectory(Trajectory::of(&reference()))
}

#[test]
fn a_node_that_requires_its_setup_steps_only_with_both() {
    let mut n = firmware_like();
    assert_eq!(exchange(&mut n, &bytes(1, &hello(5))), [(1, M3::HelloAck)]);
    // neither, then the geometry alone: the safe torque, flagged unconfigured
    for (k, frame) in [(2, None), (3, Some(geometry()))] {
        if let Some(f) = frame {
            assert_eq!(
                exchange(&mut n, &bytes(10 + k, &f)),
                [(10 + k, M3::HelloAck)]
            );
        }
        let c = command(&exchange(&mut n, &bytes(k, &meas(k))));
        assert_eq!((c.torque, c.status), ([0.0; N], status::UNCONFIGURED));
    }
    assert_eq!(n.stats().steps, 0);
    // the trajectory too: the node steps, bit for bit as one built with both
    assert_eq!(
        exchange(&mut n, &bytes(20, &trajectory())),
        [(20, M3::HelloAck)]
    );
    let mut want = built_with_both();
    exchange(&mut want, &bytes(1, &hello(5)));
    for k in 4..40 {
        let got = command(&exchange(&mut n, &bytes(k, &meas(k))));
        let exp = command(&exchange(&mut want, &bytes(k, &meas(k))));
        assert_eq!(got.status, 0);
        assert_eq!(
            got.torque.map(f32::to_bits),
            exp.torque.map(f32::to_bits),
            "step {k}"
        );
    }
    // a new session (the same Hello) forgets both: unconfigured again until resent
    exchange(&mut n, &bytes(50, &hello(5)));
    let c = command(&exchange(&mut n, &bytes(51, &meas(51))));
    assert_eq!(c.status, status::UNCONFIGURED);
    // in the other order this time
    exchange(&mut n, &bytes(52, &trajectory()));
    let c = command(&exchange(&mut n, &bytes(53, &meas(53))));
    assert_eq!(c.status, status::UNCONFIGURED);
    exchange(&mut n, &bytes(54, &geometry()));
    assert_eq!(command(&exchange(&mut n, &bytes(55, &meas(55)))).status, 0);
}

#[test]
fn a_geometry_the_model_cannot_take_is_refused_by_reason() {
    let mut n = firmware_like();
    // before a handshake
    assert_eq!(
        reject(&exchange(&mut n, &bytes(1, &geometry()))),
        Some(RejectReason::Geometry)
    );
    exchange(&mut n, &bytes(2, &hello(5)));
    let good = arm().geometry().unwrap();
    let mut bads = Vec::new();
    for (i, x) in [(0, 0.0), (1, -0.5), (2, f32::NAN), (0, f32::INFINITY)] {
        let mut g = good;
        g.lengths[i] = x;
        bads.push(g);
    }
    for x in [-9.81, f32::NAN, f32::INFINITY] {
        let mut g = good;
        g.g = x;
        bads.push(g);
    }
    for (k, g) in bads.into_iter().enumerate() {
        let seq = 10 + k as u32;
        assert_eq!(
            reject(&exchange(&mut n, &bytes(seq, &M3::Geometry(g)))),
            Some(RejectReason::Geometry),
            "{g:?}"
        );
    }
    assert_eq!(n.stats().hello_rejected, 8);
    // still waiting for a geometry it can take
    exchange(&mut n, &bytes(30, &trajectory()));
    let c = command(&exchange(&mut n, &bytes(31, &meas(31))));
    assert_eq!(c.status, status::UNCONFIGURED);
    exchange(&mut n, &bytes(32, &geometry()));
    assert_eq!(command(&exchange(&mut n, &bytes(33, &meas(33)))).status, 0);
}

#[test]
fn the_two_link_model_takes_gravity_only_and_falls_back_to_its_own() {
    type M2 = Message<2, 7>;
    type Two = Node<f32, TwoLink<f32>, node::SineReference<2, 2>, 2, 7>;
    let node = |g: f32| -> Two {
        Node::new(
            TwoLink { g },
            node::SineReference::new(SumOfSines::section4()),
        )
    };
    let h = M2::Hello(node::hello_of(&Config::<f32, 2, 7>::paper(), 1000, 5, 0));
    let m = |k: u32| {
        M2::Measurement(Measurement {
            time_us: 1000 * u64::from(k),
            q: [0.3, 0.9],
            qd: [0.0, 0.0],
        })
    };
    let section4 = TwoLinkParams::<f32>::section4().model();
    // the node built for Section 4's g, told the Moon's: as a node built for the Moon
    let moon = TwoLink { g: 1.62f32 };
    let mut n = node(section4.g);
    exchange(&mut n, &bytes(1, &h));
    let geo = M2::Geometry(moon.geometry().unwrap());
    assert_eq!(exchange(&mut n, &bytes(2, &geo)), [(2, M2::HelloAck)]);
    let mut on_moon = node(moon.g);
    exchange(&mut on_moon, &bytes(1, &h));
    let got = command(&exchange(&mut n, &bytes(3, &m(3))));
    let want = command(&exchange(&mut on_moon, &bytes(3, &m(3))));
    assert_eq!(got.torque.map(f32::to_bits), want.torque.map(f32::to_bits));
    // lengths mean nothing to the model (28): refused
    let mut with_lengths = moon.geometry().unwrap();
    with_lengths.lengths = [1.0, 0.7];
    assert_eq!(
        reject(&exchange(&mut n, &bytes(4, &M2::Geometry(with_lengths)))),
        Some(RejectReason::Geometry)
    );
    // a new session without a geometry: back to the node's own g (it does not require
    // one), as a fresh node answers
    exchange(&mut n, &bytes(5, &h));
    let mut fresh = node(section4.g);
    exchange(&mut fresh, &bytes(5, &h));
    let got = command(&exchange(&mut n, &bytes(6, &m(6))));
    let want = command(&exchange(&mut fresh, &bytes(6, &m(6))));
    assert_eq!(got.torque.map(f32::to_bits), want.torque.map(f32::to_bits));
}

#[test]
fn a_geometry_mid_session_keeps_the_estimate() {
    let mut n = firmware_like();
    exchange(&mut n, &bytes(1, &hello(5)));
    exchange(&mut n, &bytes(2, &geometry()));
    exchange(&mut n, &bytes(3, &trajectory()));
    for k in 4..30 {
        exchange(&mut n, &bytes(k, &meas(k)));
    }
    let a_before = n.controller().unwrap().a_hat();
    assert_ne!(
        a_before.as_slice(),
        &[0.06, 0.03, 0.005, 0., 0., 0., 0., 0., 0.]
    );
    exchange(&mut n, &bytes(30, &geometry()));
    let ctl = n.controller().unwrap();
    assert_eq!(ctl.a_hat(), a_before);
    let c = command(&exchange(&mut n, &bytes(31, &meas(31))));
    assert_eq!(c.status, 0);
    assert!(c.torque.iter().all(|t| t.is_finite() && *t != 0.0));
}
