//! The model of a spatial serial chain: joints (kind, fixed origin, axis) and gravity;
//! and the physical side, each body's mass, centre of mass and inertia.

use nalgebra::{Matrix3, Vector3};

use super::pose::axis_angle;
use super::vec3 as v3;
use super::{Motion, Pose};
use crate::{Error, Real};

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JointKind {
    /// Rotation by `q` (rad) about the axis (URDF `revolute`, and `continuous`).
    Revolute,
    /// Translation by `q` (m) along the axis (URDF `prismatic`).
    Prismatic,
}

/// One joint: its kind, the fixed pose of the joint frame in the parent link's frame
/// (URDF `<origin>`), and the unit axis in the joint frame (URDF `<axis>`). At `q = 0`
/// the child link's frame is the joint frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint<T: Real> {
    kind: JointKind,
    origin: Pose<T>,
    axis: Vector3<T>,
}

impl<T: Real> Joint<T> {
    /// A joint, checked: `origin`'s rotation orthonormal with determinant +1 (to
    /// `100 ε` an entry, what rounding a rotation built in `f64` to `f32` leaves), its
    /// translation finite, `axis` finite and non-zero (it is normalised here, as URDF
    /// readers do).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use tsmc_core::spatial::{Joint, JointKind, Pose};
    /// let j = Joint::new(JointKind::Revolute, Pose::<f64>::identity(), Vector3::new(0.0, 0.0, 2.0))?;
    /// assert_eq!(j.axis(), Vector3::z());
    /// assert!(Joint::new(JointKind::Revolute, Pose::<f64>::identity(), Vector3::zeros()).is_err());
    /// # Ok::<(), tsmc_core::Error>(())
    /// ```
    pub fn new(kind: JointKind, origin: Pose<T>, axis: Vector3<T>) -> Result<Self, Error> {
        let r = origin.rotation;
        let tol = T::EPSILON * T::of(100.0);
        let finite = r
            .iter()
            .chain(origin.translation.iter())
            .all(|x| x.finite());
        let orthonormal = (r.transpose() * r - Matrix3::identity()).amax() <= tol
            && (r.determinant() - T::one()).abs() <= tol;
        if !finite || !orthonormal {
            return Err(Error::InvalidConfig {
                field: "joint.origin",
                index: None,
                expected: "a finite rotation (orthonormal, determinant 1) and translation",
            });
        }
        let norm = axis.norm();
        if !axis.iter().all(|x| x.finite()) || !norm.finite() || norm <= T::MIN_POSITIVE {
            return Err(Error::InvalidConfig {
                field: "joint.axis",
                index: None,
                expected: "a finite, non-zero vector",
            });
        }
        Ok(Joint {
            kind,
            origin,
            axis: axis / norm,
        })
    }

    /// A joint from values taken as they are: no check, the axis not normalised. For
    /// callers that checked them by their own rules and need the exact values kept (a
    /// node taking a host's rounded kinematics bit for bit: `tsmc_proto`'s spatial
    /// Geometry checks them in `f32`); [`Joint::new`] checks and normalises.
    pub fn from_parts(kind: JointKind, origin: Pose<T>, axis: Vector3<T>) -> Self {
        Joint { kind, origin, axis }
    }

    /// The same joint in another scalar type, each entry rounded to nearest. A joint
    /// checked in `f64` stays within the checks in `f32` (a rounded rotation is
    /// orthonormal to a few `ε_f32`, inside the `100 ε` of [`Joint::new`]), so this is
    /// not checked again.
    pub fn cast<U: Real>(&self) -> Joint<U> {
        let r = |x: &T| U::of(x.to_f64());
        Joint {
            kind: self.kind,
            origin: Pose {
                rotation: self.origin.rotation.map(|x| r(&x)),
                translation: self.origin.translation.map(|x| r(&x)),
            },
            axis: self.axis.map(|x| r(&x)),
        }
    }

    /// The joint's kind.
    pub fn kind(&self) -> JointKind {
        self.kind
    }

    /// The joint frame in the parent link's frame.
    pub fn origin(&self) -> Pose<T> {
        self.origin
    }

    /// The unit axis, in the joint frame (and so in the child link's frame).
    pub fn axis(&self) -> Vector3<T> {
        self.axis
    }

    /// The child link's frame in the parent link's frame at joint position `q`.
    #[inline]
    pub fn pose(&self, q: T) -> Pose<T> {
        match self.kind {
            JointKind::Revolute => Pose {
                rotation: v3::mat_mul(&self.origin.rotation, &axis_angle(&self.axis, q)),
                translation: self.origin.translation,
            },
            JointKind::Prismatic => Pose {
                rotation: self.origin.rotation,
                translation: v3::add(
                    &self.origin.translation,
                    &v3::mul(&self.origin.rotation, &v3::scale(&self.axis, q)),
                ),
            },
        }
    }

    /// The motion subspace `S` in the child frame: `[a; 0]` revolute, `[0; a]` prismatic.
    #[inline]
    pub fn subspace(&self) -> Motion<T> {
        match self.kind {
            JointKind::Revolute => Motion {
                ang: self.axis,
                lin: Vector3::zeros(),
            },
            JointKind::Prismatic => Motion {
                ang: Vector3::zeros(),
                lin: self.axis,
            },
        }
    }
}

/// A serial chain of `N` joints with a base gravity vector: the kinematics the
/// controller knows. What it estimates are the bodies' inertial parameters (and, if `Q =
/// 12N`, the joints' friction): see the [module documentation](super).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spatial<T: Real, const N: usize> {
    joints: [Joint<T>; N],
    gravity: Vector3<T>,
}

impl<T: Real, const N: usize> Spatial<T, N> {
    /// The chain from its joints (base outwards) and the gravity vector in base
    /// coordinates (`[0, 0, −9.81]` for an arm standing on a floor); gravity must be
    /// finite.
    pub fn new(joints: [Joint<T>; N], gravity: Vector3<T>) -> Result<Self, Error> {
        const { assert!(N > 0, "a chain has at least one joint") };
        if !gravity.iter().all(|x| x.finite()) {
            return Err(Error::InvalidConfig {
                field: "gravity",
                index: None,
                expected: "finite",
            });
        }
        Ok(Spatial { joints, gravity })
    }

    /// The same chain in another scalar type ([`Joint::cast`]).
    pub fn cast<U: Real>(&self) -> Spatial<U, N> {
        Spatial {
            joints: self.joints.map(|j| j.cast()),
            gravity: self.gravity.map(|x| U::of(x.to_f64())),
        }
    }

    /// The chain from joints already checked and a gravity vector taken as it is (a
    /// non-finite gravity makes every regressor non-finite, which the controller
    /// refuses); for callers that checked gravity themselves ([`Spatial::new`] checks).
    pub fn from_parts(joints: [Joint<T>; N], gravity: Vector3<T>) -> Self {
        Spatial { joints, gravity }
    }

    /// The joints, base outwards.
    pub fn joints(&self) -> &[Joint<T>; N] {
        &self.joints
    }

    /// Gravity in base coordinates (m/s²).
    pub fn gravity(&self) -> Vector3<T> {
        self.gravity
    }
}

/// One body's inertial data, in its link frame (SI units): URDF's `<inertial>` with the
/// inertia rotated into the link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Inertial<T: Real> {
    /// Mass (kg).
    pub mass: T,
    /// Centre of mass in the link frame (m).
    pub com: Vector3<T>,
    /// Rotational inertia about the centre of mass, link-frame axes (kg m²).
    pub inertia: Matrix3<T>,
}

impl<T: Real> Inertial<T> {
    /// Pinocchio's dynamic parameters `[m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz,
    /// Izz]`, the inertia about the link frame's origin: `I_o = I_c + m (|c|² 1 − c cᵀ)`.
    ///
    /// ```
    /// use nalgebra::{Matrix3, Vector3};
    /// use tsmc_core::spatial::Inertial;
    /// let b = Inertial { mass: 2.0, com: Vector3::new(0.0, 0.0, 0.5), inertia: Matrix3::identity() * 0.1 };
    /// let p = b.dynamic_parameters();
    /// // parallel axes: Ixx = 0.1 + 2 · 0.5²
    /// assert_eq!(p, [2.0, 0.0, 0.0, 1.0, 0.6, 0.0, 0.6, 0.0, 0.0, 0.1]);
    /// ```
    pub fn dynamic_parameters(&self) -> [T; 10] {
        let m = self.mass;
        let c = self.com;
        let i = self.inertia + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        let h = c * m;
        let e = |r: usize, col: usize| i.get((r, col)).copied().unwrap_or_else(T::zero);
        [
            m,
            h.x,
            h.y,
            h.z,
            e(0, 0),
            e(0, 1),
            e(1, 1),
            e(0, 2),
            e(1, 2),
            e(2, 2),
        ]
    }

    /// The same body with a point mass `mass` added at `at` (link frame), for a payload.
    pub fn with_point_mass(&self, mass: T, at: Vector3<T>) -> Self {
        let total = self.mass + mass;
        if total <= T::zero() {
            return *self;
        }
        let com = (self.com * self.mass + at * mass) / total;
        let shift =
            |m: T, d: Vector3<T>| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
        Inertial {
            mass: total,
            com,
            inertia: self.inertia + shift(self.mass, self.com - com) + shift(mass, at - com),
        }
    }
}

/// A chain's true parameters: each body's inertial data and each joint's friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialParams<T: Real, const N: usize> {
    /// The bodies, base outwards (body `i` is joint `i`'s child, fixed links merged).
    pub bodies: [Inertial<T>; N],
    /// Viscous friction a joint (N m s or N s/m).
    pub viscous: [T; N],
    /// Coulomb friction a joint (N m or N).
    pub coulomb: [T; N],
}

impl<T: Real, const N: usize> SpatialParams<T, N> {
    /// The parameter vector: the ten of each body ([`Inertial::dynamic_parameters`]),
    /// then, for `Q = 12N`, the viscous and the Coulomb coefficients; `Q` must be `10N`
    /// (no friction column) or `12N` (checked when compiled).
    pub fn parameters<const Q: usize>(&self) -> nalgebra::SVector<T, Q> {
        const {
            assert!(
                Q == 10 * N || Q == 12 * N,
                "a spatial chain of N bodies has Q = 10N or 12N parameters"
            )
        };
        let mut a = nalgebra::SVector::<T, Q>::zeros();
        let (inertial, friction) = a.as_mut_slice().split_at_mut(10 * N);
        for (chunk, b) in inertial.chunks_exact_mut(10).zip(self.bodies.iter()) {
            chunk.copy_from_slice(&b.dynamic_parameters());
        }
        let (v, c) = friction.split_at_mut(friction.len() / 2);
        for (x, y) in v.iter_mut().zip(self.viscous.iter()) {
            *x = *y;
        }
        for (x, y) in c.iter_mut().zip(self.coulomb.iter()) {
            *x = *y;
        }
        a
    }
}
