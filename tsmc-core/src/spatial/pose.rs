//! Rigid transforms between link frames, stored as a rotation and a translation (never
//! as a 6×6 matrix), applied to spatial vectors as Featherstone's `X` and `X*`.

use nalgebra::{Matrix3, Vector3};

use super::vec3 as v3;
use super::{Force, Motion};
use crate::Real;

/// The pose of a child frame in its parent frame: a point with child coordinates `x` has
/// parent coordinates `rotation · x + translation` (URDF's `<origin>` has this meaning).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose<T: Real> {
    /// The child's axes in parent coordinates (orthonormal, determinant +1).
    pub rotation: Matrix3<T>,
    /// The child's origin in parent coordinates.
    pub translation: Vector3<T>,
}

impl<T: Real> Pose<T> {
    /// The identity pose.
    pub fn identity() -> Self {
        Pose {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// URDF's `<origin xyz rpy>`: `rotation = Rz(yaw) · Ry(pitch) · Rx(roll)` (fixed axes
    /// x, y, z in that order), then the translation.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use tsmc_core::spatial::Pose;
    /// let p = Pose::<f64>::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, core::f64::consts::FRAC_PI_2]);
    /// // a quarter turn about z: the child's x axis is the parent's y
    /// let x = p.rotation * Vector3::x();
    /// assert!((x - Vector3::y()).amax() < 1e-15);
    /// ```
    pub fn from_xyz_rpy(xyz: [T; 3], rpy: [T; 3]) -> Self {
        let [roll, pitch, yaw] = rpy;
        let (sr, cr) = T::m_sincos(roll);
        let (sp, cp) = T::m_sincos(pitch);
        let (sy, cy) = T::m_sincos(yaw);
        #[rustfmt::skip]
        let rotation = Matrix3::new(
            cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp,     cp * sr,                cp * cr,
        );
        let [x, y, z] = xyz;
        Pose {
            rotation,
            translation: Vector3::new(x, y, z),
        }
    }

    /// `self ∘ child`: the pose of `child`'s frame (given in this pose's child frame) in
    /// this pose's parent frame.
    #[inline]
    pub fn then(&self, child: &Pose<T>) -> Pose<T> {
        Pose {
            rotation: v3::mat_mul(&self.rotation, &child.rotation),
            translation: v3::add(
                &self.translation,
                &v3::mul(&self.rotation, &child.translation),
            ),
        }
    }

    /// A parent-frame motion in child coordinates (Featherstone's `X m`):
    /// `[Rᵀω; Rᵀ(v + ω × p)]`.
    #[inline]
    pub fn motion_to_child(&self, m: &Motion<T>) -> Motion<T> {
        let r = &self.rotation;
        Motion {
            ang: v3::mul_transposed(r, &m.ang),
            lin: v3::mul_transposed(r, &v3::add(&m.lin, &v3::cross(&m.ang, &self.translation))),
        }
    }

    /// A child-frame force in parent coordinates (Featherstone's `Xᵀ f`):
    /// `[R n + p × R f; R f]`.
    #[inline]
    pub fn force_to_parent(&self, f: &Force<T>) -> Force<T> {
        let lin = v3::mul(&self.rotation, &f.lin);
        Force {
            ang: v3::add(
                &v3::mul(&self.rotation, &f.ang),
                &v3::cross(&self.translation, &lin),
            ),
            lin,
        }
    }
}

/// The rotation by `angle` about the unit vector `axis` (Rodrigues):
/// `c·1 + s·[a]× + (1 − c)·a aᵀ`.
#[inline]
pub(crate) fn axis_angle<T: Real>(axis: &Vector3<T>, angle: T) -> Matrix3<T> {
    let (s, c) = T::m_sincos(angle);
    let k = T::one() - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    #[rustfmt::skip]
    let r = Matrix3::new(
        c + k * x * x,     k * x * y - s * z, k * x * z + s * y,
        k * x * y + s * z, c + k * y * y,     k * y * z - s * x,
        k * x * z - s * y, k * y * z + s * x, c + k * z * z,
    );
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Power is frame-invariant: `(X m) · f_child = m · (Xᵀ f_child)`.
    #[test]
    fn motion_and_force_transforms_are_dual() {
        let pose = Pose::<f64>::from_xyz_rpy([0.3, -0.2, 0.9], [0.4, -1.1, 2.3]);
        let m = Motion {
            ang: Vector3::new(0.3, -1.2, 0.7),
            lin: Vector3::new(2.0, 0.1, -0.4),
        };
        let f = Force {
            ang: Vector3::new(0.2, -0.6, 1.3),
            lin: Vector3::new(-1.0, 0.4, 0.25),
        };
        let lhs = pose.motion_to_child(&m).dot(&f);
        let rhs = m.dot(&pose.force_to_parent(&f));
        // products of order one through two rotations: a few ulps
        assert!((lhs - rhs).abs() < 1e-14, "{lhs} {rhs}");
        // and the rotation is orthonormal with determinant 1
        let r = pose.rotation;
        assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-15);
        assert!((r.determinant() - 1.0).abs() < 1e-15);
    }

    /// rpy is Rz·Ry·Rx: each alone is the axis-angle rotation about its axis.
    #[test]
    fn rpy_matches_axis_angle() {
        let (r, p, y) = (0.4, -1.1, 2.3);
        let want = axis_angle(&Vector3::z(), y)
            * axis_angle(&Vector3::y(), p)
            * axis_angle(&Vector3::x(), r);
        let got = Pose::<f64>::from_xyz_rpy([0.0; 3], [r, p, y]).rotation;
        assert!((got - want).amax() < 1e-15);
    }
}
