//! A spatial chain's geometry over the wire (kind 10): its bytes against a frame
//! computed independently, taken bit for bit by nodes of either precision, every rule
//! refused, and a node of a spatial build that steps only once it has it.

use nalgebra::{SVector, Vector3};
use tsmc_core::base::BaseModel;
use tsmc_core::spatial::{Joint, JointKind, Pose};
use tsmc_core::{ArmModel, Config, Controller, PhasedSines, Planar, ReferencePoint, Spatial};
use tsmc_proto::*;

/// A seven-joint chain as the host builds one from a URDF: `f64` from xyz and rpy
/// (every joint turned and offset differently, one prismatic), then rounded to `f32`.
fn chain() -> Spatial<f32, 7> {
    let joint = |i: usize| {
        let x = i as f64;
        let pose = Pose::from_xyz_rpy(
            [0.01 * x, -0.1 + 0.03 * x, 0.3 - 0.02 * x],
            [0.4 * x - 1.0, 0.2 - 0.1 * x, 1.3 * x],
        );
        let kind = if i == 3 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        Joint::new(kind, pose, Vector3::new(0.1 * x, 1.0 - 0.1 * x, 0.5)).unwrap()
    };
    Spatial::new(core::array::from_fn(joint), Vector3::new(0.1, -0.2, -9.81))
        .unwrap()
        .cast()
}

/// The placeholder a spatial firmware starts with: never stepped, replaced by the wire.
fn placeholder<const N: usize>() -> Spatial<f32, N> {
    let j = Joint::from_parts(JointKind::Revolute, Pose::identity(), Vector3::z());
    Spatial::from_parts([j; N], Vector3::repeat(f32::NAN))
}

/// The Panda-like base selection: 43 of the 70 columns in a 49-slot build.
fn columns() -> Vec<usize> {
    (0..70)
        .filter(|c| c % 10 != 0 || *c == 0)
        .take(43)
        .collect()
}

#[test]
fn the_frame_is_the_one_computed_independently() {
    // computed with Python's struct and zlib.crc32 and a COBS written from its
    // definition (not this crate's): a pendulum, one revolute joint about z, its frame
    // 0.333 m above the base, on the base slots 3, 5 and 9 of its ten, in a 7-slot build
    #[rustfmt::skip]
    let golden: [u8; 90] = [
        0x03, 0x2a, 0x03, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x05, 0xc3, 0xf5, 0x1c,
        0xc1, 0x01, 0x01, 0x03, 0x80, 0x3f, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01,
        0x01, 0x01, 0x01, 0x01, 0x01, 0x03, 0x80, 0x3f, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01,
        0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01, 0x03, 0x80, 0x3f, 0x01, 0x01, 0x01, 0x01,
        0x01, 0x01, 0x01, 0x05, 0xfa, 0x7e, 0xaa, 0x3e, 0x01, 0x01, 0x01, 0x01, 0x01, 0x01,
        0x01, 0x01, 0x01, 0x08, 0x80, 0x3f, 0x0a, 0x03, 0x03, 0x05, 0x09, 0x01, 0x01, 0x01,
        0x05, 0xb3, 0x42, 0xd0, 0x62, 0x00,
    ];
    // (the identity itself: `from_xyz_rpy` at zero angles gives a −0.0 at (2, 0),
    // `−sin 0`, which the wire carries as it is)
    let origin = Pose {
        rotation: nalgebra::Matrix3::identity(),
        translation: Vector3::new(0.0, 0.0, 0.333),
    };
    let joint = Joint::new(JointKind::Revolute, origin, Vector3::z()).unwrap();
    let arm = Spatial::new([joint], Vector3::new(0.0, 0.0, -9.81f32)).unwrap();
    let model = BaseModel::<_, 10, 7>::new(arm, &[3, 5, 9]).unwrap();
    let g = model.spatial_geometry::<7>().unwrap();
    assert_eq!((g.full, g.used, g.columns), (10, 3, [3, 5, 9, 0, 0, 0, 0]));
    let m = Message::<1, 7>::SpatialGeometry(g);
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(3, &m, &mut buf).unwrap();
    assert_eq!(&buf[..n], &golden[..]);
    let mut d = Decoder::<1, 7>::new();
    let got: Vec<_> = golden.iter().filter_map(|&b| d.feed(b)).collect();
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].unwrap().1, m);
    assert_eq!(got[0].unwrap().0.kind, Kind::SpatialGeometry);
}

#[test]
fn a_chain_survives_its_own_geometry_bit_for_bit() {
    let arm = chain();
    // the full set: every column, in order
    let g = arm.spatial_geometry::<70>().unwrap();
    assert_eq!((g.full, g.used), (70, 70));
    assert!(g
        .columns
        .iter()
        .enumerate()
        .all(|(j, &c)| usize::from(c) == j));
    assert_eq!(placeholder::<7>().with_spatial_geometry(&g), Some(arm));
    // with the friction columns: the full set is 84
    let g84 = arm.spatial_geometry::<84>().unwrap();
    assert_eq!(placeholder::<7>().with_spatial_geometry(&g84), Some(arm));
    // a parameter count that is no spatial chain's has no wire form
    assert!(arm.spatial_geometry::<49>().is_none());
    // the base set: the columns and their count travel
    let base = BaseModel::<_, 70, 49>::new(arm, &columns()).unwrap();
    let gb = base.spatial_geometry::<49>().unwrap();
    assert_eq!((gb.full, usize::from(gb.used)), (70, columns().len()));
    let empty = BaseModel::<_, 70, 49>::new(placeholder::<7>(), &[]).unwrap();
    let taken = empty.with_spatial_geometry(&gb).unwrap();
    assert_eq!(taken, base);
    // the same regressors to the bit, at a state that moves every joint
    let v = |s: f32| SVector::<f32, 7>::from_fn(|i, _| s * (i as f32 + 1.0).sin());
    let (q, qd, qr, qa) = (v(1.0), v(-0.7), v(0.4), v(2.0));
    assert_eq!(
        taken.regressors(&q, &qd, &qr, &qa),
        base.regressors(&q, &qd, &qr, &qa)
    );
    // an f64 node takes the wire's f32 values exactly
    let p64 = Spatial::<f64, 7>::from_parts(
        placeholder::<7>().cast::<f64>().joints().map(|j| j),
        Vector3::zeros(),
    );
    let t64 = p64.with_spatial_geometry(&g).unwrap();
    assert_eq!(t64, arm.cast::<f64>());
}

/// Each rule, broken alone, is refused; the rule's edge is accepted.
#[test]
fn every_rule_is_enforced() {
    let arm = chain();
    let base = BaseModel::<_, 70, 49>::new(arm, &columns()).unwrap();
    let ok = base.spatial_geometry::<49>().unwrap();
    let take = |g: &SpatialGeometry<7, 49>| base.with_spatial_geometry(g);
    assert!(take(&ok).is_some());
    type Breaks = Box<dyn Fn(&mut SpatialGeometry<7, 49>)>;
    let bad: Vec<(&str, Breaks)> = vec![
        ("kind 2", Box::new(|g| g.joints[2].kind = 2)),
        (
            "a NaN in a rotation",
            Box::new(|g| g.joints[0].rotation[4] = f32::NAN),
        ),
        (
            "a rotation scaled by 1.001",
            Box::new(|g| g.joints[1].rotation.iter_mut().for_each(|x| *x *= 1.001)),
        ),
        (
            "a reflection",
            Box::new(|g| g.joints[1].rotation.iter_mut().for_each(|x| *x = -*x)),
        ),
        (
            "rows swapped (determinant −1)",
            Box::new(|g| g.joints[5].rotation.swap(0, 3)),
        ),
        (
            "an axis of length 1.001",
            Box::new(|g| g.joints[6].axis.iter_mut().for_each(|x| *x *= 1.001)),
        ),
        ("a zero axis", Box::new(|g| g.joints[6].axis = [0.0; 3])),
        (
            "an infinite translation",
            Box::new(|g| g.joints[3].translation[2] = f32::INFINITY),
        ),
        (
            "a translation beyond MAX_LENGTH",
            Box::new(|g| g.joints[3].translation[0] = 1.001e3),
        ),
        ("a NaN gravity", Box::new(|g| g.gravity[1] = f32::NAN)),
        (
            "gravity beyond MAX_GRAVITY",
            Box::new(|g| g.gravity = [0.0, 0.0, -1.001e3]),
        ),
        ("another full set", Box::new(|g| g.full = 84)),
        ("more used than slots", Box::new(|g| g.used = 50)),
        ("columns not increasing", Box::new(|g| g.columns.swap(3, 4))),
        (
            "a column beyond the full set",
            Box::new(|g| g.columns[42] = 70),
        ),
        ("a non-zero inert slot", Box::new(|g| g.columns[45] = 1)),
    ];
    for (what, breaks) in &bad {
        let mut g = ok;
        breaks(&mut g);
        assert!(take(&g).is_none(), "{what} was taken");
    }
    // the edges themselves are inside the rules
    let mut edge = ok;
    edge.gravity = [0.0, 0.0, -geometry::MAX_GRAVITY];
    edge.joints[3].translation = [geometry::MAX_LENGTH, -geometry::MAX_LENGTH, 0.0];
    assert!(take(&edge).is_some());
    // a full-set node refuses a base set, and a base-set node the full set
    assert!(arm.with_spatial_geometry(&ok).is_none());
    let full = arm.spatial_geometry::<70>().unwrap();
    let mut as_base = full;
    as_base.used = 43;
    assert!(arm.with_spatial_geometry(&as_base).is_none());
}

type Arm = BaseModel<Spatial<f32, 7>, 70, 49>;
type SpatialNode = Node<f32, Arm, PhasedSines<7, 2>, 7, 49>;

fn bytes<const A: usize, const B: usize>(seq: u32, m: &Message<A, B>) -> Vec<u8> {
    let mut buf = [0u8; MAX_FRAME];
    let n = encode(seq, m, &mut buf).unwrap();
    buf[..n].to_vec()
}

fn exchange<Mo, R, const A: usize, const B: usize>(
    n: &mut Node<f32, Mo, R, A, B>,
    input: &[u8],
) -> Vec<Message<A, B>>
where
    Mo: ArmModel<f32, A, B> + WireModel<A> + Clone,
    R: node::Reference<f32, A>,
{
    let mut out = Outbox::new();
    n.receive(input, &mut out);
    let mut d = Decoder::<A, B>::new();
    out.iter()
        .filter_map(|&b| d.feed(b))
        .map(|r| r.unwrap().1)
        .collect()
}

fn reference() -> PhasedSines<7, 2> {
    let h = -core::f64::consts::FRAC_PI_2;
    PhasedSines::new([0.1; 7], [[0.3, 0.1]; 7], [[0.9, 0.3]; 7], [[h, h]; 7]).unwrap()
}

/// A node built as the `spatial7` firmware is steps only once it has the chain and the
/// trajectory, and then returns exactly the torque of a controller on the host's model.
/// (Its 49-parameter Hello needs the `large-frames` feature, which the workspace's test
/// run has through tsmc-hil; `cargo test -p tsmc-proto` alone lists it as ignored.)
#[test]
#[cfg_attr(
    not(feature = "large-frames"),
    ignore = "a 49-parameter Hello needs --features large-frames"
)]
fn a_spatial_build_steps_with_the_hosts_model_once_it_has_it() {
    let arm = chain();
    let host_model = BaseModel::<_, 70, 49>::new(arm, &columns()).unwrap();
    let mut node: SpatialNode = Node::new(
        BaseModel::new(placeholder::<7>(), &[]).unwrap(),
        PhasedSines::new([0.0; 7], [[0.0; 2]; 7], [[0.0; 2]; 7], [[0.0; 2]; 7]).unwrap(),
    );
    node.require_setup();
    let a = SVector::<f32, 49>::from_fn(|i, _| if i < 43 { 0.1 + 0.01 * i as f32 } else { 0.0 });
    let cfg = Config::<f32, 7, 49>::with_paper_gains(a);
    let hello = Message::<7, 49>::Hello(node::hello_of(&cfg, 1000, 5, 0));
    let hb = bytes(1, &hello);
    assert!(
        hb.len() > 512,
        "a 49-parameter Hello needs the large frames: {}",
        hb.len()
    );
    assert_eq!(exchange(&mut node, &hb), vec![Message::HelloAck]);
    let meas = |k: u64| {
        Message::<7, 49>::Measurement(Measurement {
            time_us: 1000 * k,
            q: [0.05; 7],
            qd: [0.0; 7],
        })
    };
    // no geometry yet: the safe torque, UNCONFIGURED
    let r = exchange(&mut node, &bytes(2, &meas(1)));
    assert!(matches!(r[0], Message::Command(c) if c.status & status::UNCONFIGURED != 0));
    // a planar geometry is not a spatial chain's: refused by reason
    let planar = Planar {
        lengths: [1.0f32; 7],
        g: 9.81,
    };
    let pg = Message::<7, 49>::Geometry(planar.geometry().unwrap());
    assert_eq!(
        exchange(&mut node, &bytes(3, &pg)),
        vec![Message::HelloReject(HelloReject {
            reason: RejectReason::Geometry
        })]
    );
    let g = host_model.wire_geometry::<49>().unwrap().message();
    assert_eq!(exchange(&mut node, &bytes(4, &g)), vec![Message::HelloAck]);
    let t = Message::<7, 49>::Trajectory(Trajectory::of(&reference()));
    assert_eq!(exchange(&mut node, &bytes(5, &t)), vec![Message::HelloAck]);
    // stepped now, and the host's controller on the host's model agrees to the bit
    let mut host = Controller::new(host_model, cfg).unwrap();
    for k in 2..20u64 {
        let r = exchange(&mut node, &bytes(4 + k as u32, &meas(k)));
        let Message::Command(c) = r[0] else {
            panic!("{r:?}")
        };
        assert_eq!(c.status & (status::UNCONFIGURED | status::REJECTED), 0);
        let p: ReferencePoint<f32, 7> = node::Reference::at(&reference(), 1000 * k);
        let m = tsmc_core::Measurement {
            q: SVector::repeat(0.05),
            qd: SVector::zeros(),
        };
        let want = host.step(&m, &p, 1e-3).unwrap();
        let want: [f32; 7] = want.torque.into();
        assert_eq!(c.torque, want, "step {k}");
    }
}
