//! A spatial serial chain (a URDF arm) from its bodies' masses, centres of mass and
//! inertias, by the textbook algorithms on 6×6 Plücker matrices (Featherstone, *Rigid
//! Body Dynamics Algorithms*, 2008): the mass matrix by the composite-rigid-body
//! algorithm (CRBA, §6.2), the bias `C q̇ + G` and the inverse dynamics by recursive
//! Newton–Euler (RNEA, §5.3), the forward dynamics by a Cholesky solve of `M`.
//!
//! None of this shares code with the controller's regressor
//! (`tsmc_core::spatial`, which works on rotation–translation pairs and on the
//! parameters linearly) beyond the joint description itself, so the two check each
//! other. The Coriolis matrix `C` (for checks; the integrator uses the RNEA bias) is
//! built from the Christoffel symbols of `M`,
//! `C_ij = Σ_k ½ (∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k`, with each `∂_k M` exact: the
//! CRBA run on forward-mode dual numbers (`num_dual`).

use nalgebra::{Matrix3, Matrix6, RealField, SMatrix, SVector, Vector3, Vector6};
use num_dual::Dual64;

use tsmc_core::spatial::{Inertial, Joint, JointKind, Spatial, SpatialParams};
use tsmc_core::Real;

use crate::arm::{Dynamics, Terms};

/// A spatial chain of `N` joints with its true inertial data (SI units).
///
/// ```
/// use nalgebra::{Matrix3, SVector, Vector3};
/// use tsmc_core::spatial::{Inertial, Joint, JointKind, Pose};
/// use tsmc_plant::{Dynamics, SpatialArm};
/// let j = Joint::new(JointKind::Revolute, Pose::identity(), Vector3::y()).unwrap();
/// let body = Inertial { mass: 2.0, com: Vector3::new(0.5, 0.0, 0.0), inertia: Matrix3::identity() * 0.01 };
/// let arm = SpatialArm { joints: [j], gravity: Vector3::new(0.0, 0.0, -9.81), bodies: [body],
///                        viscous: [0.0], tip: Vector3::zeros() };
/// // a pendulum about y: M = I_yy + m l²
/// let m = arm.mass_matrix(&SVector::<f64, 1>::zeros());
/// assert!((m[(0, 0)] - (0.01 + 2.0 * 0.25)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialArm<const N: usize> {
    /// The joints, base outwards.
    pub joints: [Joint<f64>; N],
    /// Gravity in base coordinates (m/s²).
    pub gravity: Vector3<f64>,
    /// Body `i` is joint `i`'s child (fixed links merged into it).
    pub bodies: [Inertial<f64>; N],
    /// Viscous friction a joint.
    pub viscous: [f64; N],
    /// Where a payload attaches, in the last body's frame (the tool point).
    pub tip: Vector3<f64>,
}

/// `[a]×`.
fn skew<S: RealField + Copy>(a: &Vector3<S>) -> Matrix3<S> {
    Matrix3::new(
        S::zero(),
        -a.z,
        a.y,
        a.z,
        S::zero(),
        -a.x,
        -a.y,
        a.x,
        S::zero(),
    )
}

/// The 6×6 motion cross product `crm(v)`.
fn crm<S: RealField + Copy>(v: &Vector6<S>) -> Matrix6<S> {
    let w = skew(&v.fixed_rows::<3>(0).into_owned());
    let u = skew(&v.fixed_rows::<3>(3).into_owned());
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&u);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// `crf(v) = −crm(v)ᵀ`.
fn crf<S: RealField + Copy>(v: &Vector6<S>) -> Matrix6<S> {
    -crm(v).transpose()
}

/// Plücker transform `ⁱX_p` from a child pose `(R, p)` in its parent:
/// `[[E, 0], [−E [p]×, E]]`, `E = Rᵀ`.
fn plucker<S: RealField + Copy>(r: &Matrix3<S>, p: &Vector3<S>) -> Matrix6<S> {
    let e = r.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-(e * skew(p))));
    x
}

/// The 6×6 spatial inertia about the body frame's origin.
fn spatial_inertia<S: RealField + Copy>(b: &Inertial<f64>) -> Matrix6<S> {
    let c = b.com.map(S::from_f64_lossless);
    let m = S::from_f64_lossless(b.mass);
    let ic = b.inertia.map(S::from_f64_lossless);
    let cx = skew(&c);
    let mut i = Matrix6::zeros();
    i.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + cx * cx.transpose() * m));
    i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
    i.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(cx.transpose() * m));
    i.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * m));
    i
}

/// `f64` into any real field (exact for `f64` and the real part of a dual number).
trait FromF64 {
    fn from_f64_lossless(x: f64) -> Self;
}
impl<S: RealField> FromF64 for S {
    fn from_f64_lossless(x: f64) -> Self {
        S::from_subset(&x)
    }
}

impl<const N: usize> SpatialArm<N> {
    /// The arm from the controller's chain and the true parameters' physical side.
    pub fn new(chain: &Spatial<f64, N>, params: &SpatialParams<f64, N>, tip: Vector3<f64>) -> Self {
        SpatialArm {
            joints: *chain.joints(),
            gravity: chain.gravity(),
            bodies: params.bodies,
            viscous: params.viscous,
            tip,
        }
    }

    /// The chain the controller knows (kinematics and gravity), in scalar type `T`.
    pub fn chain<T: Real>(&self) -> Spatial<T, N> {
        Spatial::from_parts(self.joints, self.gravity).cast()
    }

    /// The true parameter vector `A` (`Q = 10N`, or `12N` with the viscous
    /// coefficients and zero Coulomb ones: the plant's Coulomb friction is its own
    /// smooth model, `PlantConfig::coulomb`).
    pub fn parameters<const Q: usize>(&self) -> SVector<f64, Q> {
        SpatialParams {
            bodies: self.bodies,
            viscous: self.viscous,
            coulomb: [0.0; N],
        }
        .parameters::<Q>()
    }

    /// Each joint's Plücker transform `ⁱX_{i−1}` at `q`, in any real field.
    fn transforms<S: RealField + Copy>(&self, q: &[S; N]) -> [Matrix6<S>; N] {
        core::array::from_fn(|i| {
            let j = &self.joints[i];
            let o = j.origin();
            let ro = o.rotation.map(S::from_f64_lossless);
            let po = o.translation.map(S::from_f64_lossless);
            let a = j.axis().map(S::from_f64_lossless);
            match j.kind() {
                JointKind::Revolute => {
                    // Rodrigues on the joint variable in S
                    let (s, c) = (q[i].sin(), q[i].cos());
                    let rj =
                        Matrix3::identity() * c + skew(&a) * s + a * a.transpose() * (S::one() - c);
                    plucker(&(ro * rj), &po)
                }
                JointKind::Prismatic => plucker(&ro, &(po + ro * a * q[i])),
            }
        })
    }

    /// Each joint's motion subspace `S` in its child frame.
    fn subspaces<S: RealField + Copy>(&self) -> [Vector6<S>; N] {
        self.joints.map(|j| {
            let a = j.axis().map(S::from_f64_lossless);
            let z = Vector3::zeros();
            let (top, bottom) = match j.kind() {
                JointKind::Revolute => (a, z),
                JointKind::Prismatic => (z, a),
            };
            Vector6::new(top.x, top.y, top.z, bottom.x, bottom.y, bottom.z)
        })
    }

    /// `M(q)` by the CRBA, in any real field.
    fn crba<S: RealField + Copy>(&self, q: &[S; N]) -> SMatrix<S, N, N> {
        let x = self.transforms(q);
        let s = self.subspaces::<S>();
        let mut ic: [Matrix6<S>; N] = core::array::from_fn(|i| spatial_inertia(&self.bodies[i]));
        let mut m = SMatrix::<S, N, N>::zeros();
        for i in (0..N).rev() {
            if i > 0 {
                let add = x[i].transpose() * ic[i] * x[i];
                ic[i - 1] += add;
            }
            let mut f = ic[i] * s[i];
            m[(i, i)] = s[i].dot(&f);
            let mut j = i;
            while j > 0 {
                f = x[j].transpose() * f;
                j -= 1;
                m[(i, j)] = f.dot(&s[j]);
                m[(j, i)] = m[(i, j)];
            }
        }
        m
    }

    /// Inverse dynamics `M q̈ + C q̇ + G` by the RNEA (gravity as the base's upward
    /// acceleration), viscous friction not included.
    pub fn rnea(
        &self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
        qdd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let qa: [f64; N] = q.as_slice().try_into().unwrap_or([0.0; N]);
        let x = self.transforms(&qa);
        let s = self.subspaces::<f64>();
        let mut v = [Vector6::<f64>::zeros(); N];
        let mut a = [Vector6::<f64>::zeros(); N];
        let mut f = [Vector6::<f64>::zeros(); N];
        let g = self.gravity;
        let a0 = Vector6::new(0.0, 0.0, 0.0, -g.x, -g.y, -g.z);
        for i in 0..N {
            let (vp, ap) = if i == 0 {
                (Vector6::zeros(), a0)
            } else {
                (v[i - 1], a[i - 1])
            };
            let vj = s[i] * qd[i];
            v[i] = x[i] * vp + vj;
            a[i] = x[i] * ap + s[i] * qdd[i] + crm(&v[i]) * vj;
            let inertia = spatial_inertia::<f64>(&self.bodies[i]);
            f[i] = inertia * a[i] + crf(&v[i]) * (inertia * v[i]);
        }
        let mut tau = SVector::<f64, N>::zeros();
        for i in (0..N).rev() {
            tau[i] = s[i].dot(&f[i]);
            if i > 0 {
                let fp = x[i].transpose() * f[i];
                f[i - 1] += fp;
            }
        }
        tau
    }

    /// `∂M/∂q_k` for every `k`, exact (the CRBA on dual numbers).
    fn mass_matrix_partials(&self, q: &SVector<f64, N>) -> [SMatrix<f64, N, N>; N] {
        core::array::from_fn(|k| {
            let qd: [Dual64; N] = core::array::from_fn(|i| {
                let d = Dual64::from(q[i]);
                if i == k {
                    d.derivative()
                } else {
                    d
                }
            });
            self.crba(&qd).map(|x| x.eps)
        })
    }

    /// Each body frame's pose in the base frame at `q`.
    fn world_poses(&self, q: &SVector<f64, N>) -> [(Matrix3<f64>, Vector3<f64>); N] {
        let mut out = [(Matrix3::identity(), Vector3::zeros()); N];
        let (mut r, mut p) = (Matrix3::identity(), Vector3::zeros());
        for i in 0..N {
            let local = self.joints[i].pose(q[i]);
            p += r * local.translation;
            r *= local.rotation;
            out[i] = (r, p);
        }
        out
    }
}

impl<const N: usize> Dynamics<N> for SpatialArm<N> {
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let qa: [f64; N] = q.as_slice().try_into().unwrap_or([0.0; N]);
        self.crba(&qa)
    }

    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let dm = self.mass_matrix_partials(q);
        SMatrix::from_fn(|i, j| {
            (0..N)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum()
        })
    }

    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        let z = SVector::<f64, N>::zeros();
        self.rnea(q, &z, &z)
    }

    fn friction(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::from_fn(|i, _| self.viscous[i] * qd[i])
    }

    fn potential(&self, q: &SVector<f64, N>) -> f64 {
        self.world_poses(q)
            .iter()
            .zip(self.bodies.iter())
            .map(|((r, p), b)| -b.mass * self.gravity.dot(&(p + r * b.com)))
            .sum()
    }

    fn remove_bias(
        &self,
        tau: &SVector<f64, N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        tau - self.rnea(q, qd, &SVector::zeros())
    }

    fn terms(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Terms<N> {
        Terms {
            m: self.mass_matrix(q),
            c: self.coriolis(q, qd),
            g: self.gravity(q),
        }
    }

    fn with_tip_payload(&self, mass: f64) -> Self {
        let mut out = *self;
        if let Some(last) = out.bodies.last_mut() {
            *last = last.with_point_mass(mass, self.tip);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tsmc_core::spatial::Pose;
    use tsmc_core::ArmModel;

    fn arm() -> SpatialArm<4> {
        let rpy = [
            [0.0, 0.0, 0.0],
            [-1.3, 0.0, 0.0],
            [1.4, 0.3, 0.0],
            [0.2, -0.7, 1.1],
        ];
        let xyz = [
            [0.0, 0.0, 0.33],
            [0.0, 0.0, 0.0],
            [0.0, -0.316, 0.05],
            [0.08, 0.0, 0.1],
        ];
        let kinds = [
            JointKind::Revolute,
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Revolute,
        ];
        let joints = core::array::from_fn(|i| {
            Joint::new(
                kinds[i],
                Pose::from_xyz_rpy(xyz[i], rpy[i]),
                Vector3::new(0.1 * i as f64, 0.0, 1.0),
            )
            .unwrap()
        });
        let bodies = core::array::from_fn(|i| {
            let f = i as f64;
            Inertial {
                mass: 1.0 + f,
                com: Vector3::new(0.05 * f, -0.02, 0.1),
                inertia: Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25)
                    * (1.0 + 0.1 * f),
            }
        });
        SpatialArm {
            joints,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            bodies,
            viscous: [0.1, 0.2, 0.3, 0.4],
            tip: Vector3::new(0.0, 0.0, 0.1),
        }
    }

    fn states() -> impl Iterator<Item = [SVector<f64, 4>; 3]> {
        (0..30).map(|i| {
            let x = i as f64;
            let f = |a: f64| SVector::<f64, 4>::from_fn(|k, _| 1.5 * (a * x + k as f64).sin());
            [f(0.37), f(1.13), f(0.71)]
        })
    }

    /// RNEA and CRBA agree: `RNEA(q, q̇, q̈) = M q̈ + RNEA(q, q̇, 0)`, and the Christoffel
    /// `C` gives the same bias as the RNEA.
    #[test]
    fn rnea_crba_and_christoffel_agree() {
        let arm = arm();
        for [q, qd, qdd] in states() {
            let full = arm.rnea(&q, &qd, &qdd);
            let m = arm.mass_matrix(&q);
            let bias = -arm.remove_bias(&SVector::zeros(), &q, &qd);
            // torques of order 10–100 from 6×6 products: 1e-11 is ~100 ulp
            assert!((full - (m * qdd + bias)).amax() < 1e-11);
            let c = arm.coriolis(&q, &qd);
            assert!((c * qd + arm.gravity(&q) - bias).amax() < 1e-11);
            // Ṁ = C + Cᵀ, with Ṁ = Σ_k ∂_k M q̇_k exact from the dual numbers
            let dm = arm.mass_matrix_partials(&q);
            let mdot: SMatrix<f64, 4, 4> = (0..4).map(|k| dm[k] * qd[k]).sum();
            assert!((mdot - c - c.transpose()).amax() < 1e-11);
            assert!(m.cholesky().is_some());
        }
    }

    /// The controller's recursion (`tsmc_core::spatial`) against this one:
    /// `Y(q, q̇, q̇r, q̈r) A = M q̈r + C q̇r + G + F` with the Christoffel `C`, and
    /// `Hᵀ A` the energy.
    #[test]
    fn the_core_regressor_matches_the_plant() {
        let arm = arm();
        let chain = arm.chain::<f64>();
        let a = arm.parameters::<48>();
        for [q, qd, qdd] in states() {
            let qd_r = qdd.map(|x| 0.7 * x - 0.2);
            let y: SMatrix<f64, 4, 48> = chain.torque_regressor(&q, &qd, &qd_r, &qdd);
            let Terms { m, c, g } = arm.terms(&q, &qd);
            let want = m * qdd + c * qd_r + g + arm.friction(&qd);
            assert!((y * a - want).amax() < 1e-11, "{} {}", y * a, want);
            let h: SVector<f64, 48> = chain.energy_regressor(&q, &qd);
            assert!((h.dot(&a) - arm.energy(&q, &qd)).abs() < 1e-11);
        }
    }

    /// A payload at the tip adds `m` to the last body and moves its centre of mass.
    #[test]
    fn payload_at_the_tip() {
        let arm = arm();
        let heavy = arm.with_tip_payload(0.5);
        let b = heavy.bodies[3];
        assert!((b.mass - 4.5).abs() < 1e-15);
        let want = (arm.bodies[3].com * 4.0 + arm.tip * 0.5) / 4.5;
        assert!((b.com - want).amax() < 1e-15);
        // the gravity torque at the last joint grows by the point mass's
        let q = SVector::<f64, 4>::new(0.3, -0.5, 0.1, 0.9);
        assert!((heavy.gravity(&q) - arm.gravity(&q)).amax() > 1e-3);
    }
}
