//! The arm's geometry on the wire: what of a controller's model is known rather than
//! adapted, so that one firmware build serves every arm of its model's shape.
//!
//! The two-link model (28) knows only gravity (its seven parameters absorb the link
//! lengths); the planar chain knows gravity and its link lengths; a spatial chain (a
//! URDF arm) knows each joint's kind, origin and axis, the gravity vector, and which
//! columns of its full parameter set its slots estimate ([`SpatialGeometry`], for
//! [`Spatial`] and a [`BaseModel`] on one). The host sends the geometry of its own
//! `f32` model after the handshake ([`WireModel::wire_geometry`]), and the node's
//! controller takes it bit for bit, so that a firmware runs exactly the model the
//! host's `f32` simulation runs.
//!
//! ```
//! use tsmc_core::Planar;
//! use tsmc_proto::WireModel;
//! let arm = Planar { lengths: [0.6f32, 0.5, 0.3], g: 9.81 };
//! let built_in = Planar { lengths: [f32::NAN; 3], g: f32::NAN };
//! assert_eq!(built_in.with_geometry(&arm.geometry().unwrap()), Some(arm));
//! let mut bad = arm.geometry().unwrap();
//! bad.lengths[1] = -0.5;
//! assert_eq!(built_in.with_geometry(&bad), None); // a length must be finite and positive
//! ```

use nalgebra::{Matrix3, Vector3};
use tsmc_core::base::BaseModel;
use tsmc_core::spatial::{Joint, JointKind, Pose};
use tsmc_core::{Planar, Real, Spatial, TwoLink};

use crate::message::{joint_kind, Geometry, Message, SpatialGeometry, SpatialJoint};

/// A model whose known constants travel in a [`Geometry`] message.
///
/// Both methods have defaults for a model that carries nothing over the wire (a model
/// of a user's own arm, whose constants are compiled in): it sends no Geometry and
/// refuses one. `impl WireModel<N> for MyModel {}` is all such a model needs.
///
/// ```
/// use tsmc_proto::{Geometry, WireModel};
/// #[derive(Clone)]
/// struct MyArm;
/// impl WireModel<1> for MyArm {}
/// assert!(MyArm.geometry().is_none());
/// assert!(MyArm.with_geometry(&Geometry { g: 9.81, lengths: [1.0] }).is_none());
/// ```
pub trait WireModel<const N: usize>: Sized {
    /// This model's constants as the wire carries them (`f32`), or `None` if it has
    /// none to send.
    fn geometry(&self) -> Option<Geometry<N>> {
        None
    }

    /// The model of this shape with the constants of `g`, or `None` if they break its
    /// rules (gravity finite, non-negative and at most [`MAX_GRAVITY`]; planar lengths
    /// finite, positive and at most [`MAX_LENGTH`]; the two-link model's lengths zero,
    /// as it has none) or it takes none.
    fn with_geometry(&self, g: &Geometry<N>) -> Option<Self> {
        let _ = g;
        None
    }

    /// Whether this model is a spatial chain, which takes a [`SpatialGeometry`]. A node
    /// whose model is not decodes none: it refuses the frame unread (`HelloReject` 9, as
    /// [`WireModel::with_spatial_geometry`]'s `None` is refused), and its build holds no
    /// decoder for one. A model that takes one sets it `true`.
    const SPATIAL: bool = false;

    /// This model's constants as a spatial chain's wire form, for a controller of `Q`
    /// parameters, or `None` if it is not a spatial chain with `Q` slots.
    fn spatial_geometry<const Q: usize>(&self) -> Option<SpatialGeometry<N, Q>> {
        None
    }

    /// The model of this shape with the spatial chain `g`, or `None` if it is not a
    /// spatial chain, `g`'s parameter set is not its own (the full set's size, the
    /// slots) or a value breaks [`SpatialGeometry`]'s rules.
    fn with_spatial_geometry<const Q: usize>(&self, g: &SpatialGeometry<N, Q>) -> Option<Self> {
        let _ = g;
        None
    }

    /// The frame a host sends after the handshake for this model: its [`Geometry`],
    /// else its [`SpatialGeometry`], else none.
    fn wire_geometry<const Q: usize>(&self) -> Option<ModelGeometry<N, Q>> {
        self.geometry()
            .map(ModelGeometry::Planar)
            .or_else(|| self.spatial_geometry::<Q>().map(ModelGeometry::Spatial))
    }
}

/// A model's geometry frame, of either form ([`WireModel::wire_geometry`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelGeometry<const N: usize, const Q: usize> {
    /// The two-link model's and the planar chains' (kind 9).
    Planar(Geometry<N>),
    /// A spatial chain's (kind 10).
    Spatial(SpatialGeometry<N, Q>),
}

impl<const N: usize, const Q: usize> ModelGeometry<N, Q> {
    /// The message that carries it.
    pub fn message(&self) -> Message<N, Q> {
        match *self {
            ModelGeometry::Planar(g) => Message::Geometry(g),
            ModelGeometry::Spatial(g) => Message::SpatialGeometry(g),
        }
    }
}

/// The largest gravity a Geometry may carry (m/s²): a hundred times the Earth's,
/// beyond any arm's, and the scenario key `arm.g`'s bound. Bounded so that a finite but
/// absurd value is refused at its frame, not accepted and then every step refused.
pub const MAX_GRAVITY: f32 = 1e3;

/// The longest planar link a Geometry may carry (m); the scenario key
/// `arm.links.length`'s bound. With it and the input limit (10⁶) the regressor's
/// entries stay far inside `f32`'s range.
pub const MAX_LENGTH: f32 = 1e3;

/// Gravity the node accepts: finite, non-negative (`0` for an arm in a horizontal
/// plane) and at most [`MAX_GRAVITY`].
fn gravity_ok(g: f32) -> bool {
    g.is_finite() && (0.0..=MAX_GRAVITY).contains(&g)
}

/// `x` in the wire's `f32` (the host's side; on an `f32` node this is the identity).
fn wire<T: Real>(x: T) -> f32 {
    x.to_f64() as f32
}

impl<T: Real> WireModel<2> for TwoLink<T> {
    fn geometry(&self) -> Option<Geometry<2>> {
        Some(Geometry {
            g: wire(self.g),
            lengths: [0.0; 2],
        })
    }

    fn with_geometry(&self, g: &Geometry<2>) -> Option<Self> {
        (gravity_ok(g.g) && g.lengths.iter().all(|&l| l == 0.0)).then(|| TwoLink {
            g: T::of(f64::from(g.g)),
        })
    }
}

impl<T: Real, const N: usize> WireModel<N> for Planar<T, N> {
    fn geometry(&self) -> Option<Geometry<N>> {
        Some(Geometry {
            g: wire(self.g),
            lengths: self.lengths.map(wire),
        })
    }

    fn with_geometry(&self, g: &Geometry<N>) -> Option<Self> {
        let length_ok = |l: f32| l.is_finite() && l > 0.0 && l <= MAX_LENGTH;
        (gravity_ok(g.g) && g.lengths.iter().all(|&l| length_ok(l))).then(|| Planar {
            lengths: g.lengths.map(|l| T::of(f64::from(l))),
            g: T::of(f64::from(g.g)),
        })
    }
}

/// Whether `j`'s values obey [`SpatialJoint`]'s rules, checked in `f32` (the wire's
/// precision, whatever the node's scalar): a node of either precision takes exactly
/// what an `f32` host model sends.
fn joint_ok(j: &SpatialJoint) -> bool {
    let tol = 100.0 * f32::EPSILON;
    let r = |i: usize, k: usize| j.rotation.get(3 * i + k).copied().unwrap_or(f32::NAN);
    let finite = j
        .rotation
        .iter()
        .chain(j.translation.iter())
        .chain(j.axis.iter())
        .all(|x| x.is_finite());
    // RᵀR = 1: the columns are orthonormal
    let orthonormal = (0..3).all(|a| {
        (0..3).all(|b| {
            let dot = (0..3).fold(0.0f32, |s, i| s + r(i, a) * r(i, b));
            let want = if a == b { 1.0 } else { 0.0 };
            (dot - want).abs() <= tol
        })
    });
    let det = r(0, 0) * (r(1, 1) * r(2, 2) - r(1, 2) * r(2, 1))
        - r(0, 1) * (r(1, 0) * r(2, 2) - r(1, 2) * r(2, 0))
        + r(0, 2) * (r(1, 0) * r(2, 1) - r(1, 1) * r(2, 0));
    let unit = (j.axis.iter().fold(0.0f32, |s, a| s + a * a) - 1.0).abs() <= tol;
    let near = j.translation.iter().all(|x| x.abs() <= MAX_LENGTH);
    let kind_ok = matches!(j.kind, joint_kind::REVOLUTE | joint_kind::PRISMATIC);
    finite && orthonormal && (det - 1.0).abs() <= tol && unit && near && kind_ok
}

/// The chain of `g`'s joints and gravity in `T`, if every rule holds (see
/// [`SpatialGeometry`]); the values are taken as they are.
fn chain_of<T: Real, const N: usize, const Q: usize>(
    g: &SpatialGeometry<N, Q>,
) -> Option<Spatial<T, N>> {
    let gravity_ok = g.gravity.iter().all(|x| x.is_finite())
        && g.gravity.iter().fold(0.0f32, |s, x| s + x * x) <= MAX_GRAVITY * MAX_GRAVITY;
    if !gravity_ok || !g.joints.iter().all(joint_ok) {
        return None;
    }
    let t = |x: f32| T::of(f64::from(x));
    let joints = g.joints.map(|j| {
        let kind = if j.kind == joint_kind::PRISMATIC {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        };
        // entry by entry: nalgebra's slice constructors carry a length check's panic
        let [r00, r01, r02, r10, r11, r12, r20, r21, r22] = j.rotation.map(t);
        let origin = Pose {
            rotation: Matrix3::new(r00, r01, r02, r10, r11, r12, r20, r21, r22),
            translation: Vector3::from(j.translation.map(t)),
        };
        Joint::from_parts(kind, origin, Vector3::from(j.axis.map(t)))
    });
    Some(Spatial::from_parts(joints, Vector3::from(g.gravity.map(t))))
}

/// `chain`'s joints and gravity on the wire, with the columns still to fill; `None` if
/// `full` does not fit the wire's byte.
fn wire_chain<T: Real, const N: usize, const Q: usize>(
    chain: &Spatial<T, N>,
    full: usize,
) -> Option<SpatialGeometry<N, Q>> {
    let joints = chain.joints().each_ref().map(|j| {
        let o = j.origin();
        SpatialJoint {
            kind: match j.kind() {
                JointKind::Revolute => joint_kind::REVOLUTE,
                JointKind::Prismatic => joint_kind::PRISMATIC,
            },
            rotation: core::array::from_fn(|k| {
                o.rotation
                    .get((k / 3, k % 3))
                    .map_or(f32::NAN, |&x| wire(x))
            }),
            translation: core::array::from_fn(|k| {
                o.translation.get(k).map_or(f32::NAN, |&x| wire(x))
            }),
            axis: core::array::from_fn(|k| j.axis().get(k).map_or(f32::NAN, |&x| wire(x))),
        }
    });
    let gravity = chain.gravity();
    Some(SpatialGeometry {
        gravity: core::array::from_fn(|k| gravity.get(k).map_or(f32::NAN, |&x| wire(x))),
        joints,
        full: u8::try_from(full).ok()?,
        used: 0,
        columns: [0; Q],
    })
}

/// The full set of a spatial chain: `Q` is `10N` or `12N` (friction), every column
/// estimated in order.
impl<T: Real, const N: usize> WireModel<N> for Spatial<T, N> {
    const SPATIAL: bool = true;

    fn spatial_geometry<const Q: usize>(&self) -> Option<SpatialGeometry<N, Q>> {
        if Q != 10 * N && Q != 12 * N {
            return None;
        }
        let mut g = wire_chain::<T, N, Q>(self, Q)?;
        g.used = u8::try_from(Q).ok()?;
        for (j, c) in g.columns.iter_mut().enumerate() {
            *c = u8::try_from(j).ok()?;
        }
        Some(g)
    }

    fn with_spatial_geometry<const Q: usize>(&self, g: &SpatialGeometry<N, Q>) -> Option<Self> {
        let full_set = (Q == 10 * N || Q == 12 * N)
            && usize::from(g.full) == Q
            && usize::from(g.used) == Q
            && g.columns
                .iter()
                .enumerate()
                .all(|(j, &c)| usize::from(c) == j);
        if !full_set {
            return None;
        }
        chain_of(g)
    }
}

/// A spatial chain on its base parameters: the chain, and the full set's columns its
/// slots estimate.
impl<T: Real, const N: usize, const QF: usize, const QB: usize> WireModel<N>
    for BaseModel<Spatial<T, N>, QF, QB>
{
    const SPATIAL: bool = true;

    fn spatial_geometry<const Q: usize>(&self) -> Option<SpatialGeometry<N, Q>> {
        if Q != QB {
            return None;
        }
        let mut g = wire_chain::<T, N, Q>(self.full(), QF)?;
        g.used = u8::try_from(self.used()).ok()?;
        for (slot, &c) in g.columns.iter_mut().zip(self.columns()) {
            *slot = u8::try_from(c).ok()?;
        }
        Some(g)
    }

    fn with_spatial_geometry<const Q: usize>(&self, g: &SpatialGeometry<N, Q>) -> Option<Self> {
        let used = usize::from(g.used);
        let tail_zero = g
            .columns
            .get(used..)
            .is_some_and(|t| t.iter().all(|&c| c == 0));
        if Q != QB || usize::from(g.full) != QF || used > Q || !tail_zero {
            return None;
        }
        let mut columns = [0usize; QB];
        for (c, &w) in columns.iter_mut().zip(g.columns.iter()) {
            *c = usize::from(w);
        }
        // strictly increasing below QF: BaseModel::new checks
        BaseModel::new(chain_of(g)?, columns.get(..used)?).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_survives_its_own_geometry_bit_for_bit() {
        let two = TwoLink { g: 9.81f32 };
        assert_eq!(
            TwoLink { g: 0.0f32 }.with_geometry(&two.geometry().unwrap()),
            Some(two)
        );
        let planar = Planar {
            lengths: [1.0f32, 0.7, 0.123_456_79, 2.5e-3, 3.0, 0.25],
            g: 0.0,
        };
        assert_eq!(
            planar.with_geometry(&planar.geometry().unwrap()),
            Some(planar)
        );
        // an f64 model takes the wire's f32 values exactly
        let p64: Planar<f64, 2> = Planar {
            lengths: [0.0; 2],
            g: 0.0,
        }
        .with_geometry(&Geometry {
            g: 9.81,
            lengths: [0.1, 0.7],
        })
        .unwrap();
        assert_eq!(p64.lengths, [f64::from(0.1f32), f64::from(0.7f32)]);
    }

    #[test]
    fn every_rule_is_enforced() {
        let base = Planar {
            lengths: [1.0f32, 1.0],
            g: 9.81,
        };
        let ok = base.geometry().unwrap();
        // the bounds themselves are accepted, the next f32 above them is not
        let mut edge = ok;
        edge.g = MAX_GRAVITY;
        edge.lengths = [MAX_LENGTH; 2];
        assert!(base.with_geometry(&edge).is_some());
        let above = |x: f32| f32::from_bits(x.to_bits() + 1);
        for bad_len in [
            0.0,
            -1.0,
            f32::NAN,
            f32::INFINITY,
            -0.0,
            above(MAX_LENGTH),
            3e38,
        ] {
            for i in 0..2 {
                let mut g = ok;
                g.lengths[i] = bad_len;
                assert_eq!(base.with_geometry(&g), None, "length {bad_len} at {i}");
            }
        }
        for bad_g in [
            -9.81,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            above(MAX_GRAVITY),
            3e38,
        ] {
            let mut g = ok;
            g.g = bad_g;
            assert_eq!(base.with_geometry(&g), None, "g {bad_g}");
            let two = TwoLink { g: 9.81f32 };
            assert_eq!(
                two.with_geometry(&Geometry {
                    g: bad_g,
                    lengths: [0.0; 2]
                }),
                None
            );
        }
        // the two-link model has no lengths to take
        let two = TwoLink { g: 9.81f32 };
        assert_eq!(
            two.with_geometry(&Geometry {
                g: 9.81,
                lengths: [1.0, 0.0]
            }),
            None
        );
        assert_eq!(
            two.with_geometry(&Geometry {
                g: 9.81,
                lengths: [0.0, 0.7]
            }),
            None
        );
        assert_eq!(
            two.with_geometry(&Geometry {
                g: 0.0,
                lengths: [0.0; 2]
            }),
            Some(TwoLink { g: 0.0 })
        );
    }
}
