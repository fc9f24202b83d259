//! The regressors of a spatial chain by one forward recursion: `Y` (Slotine–Li, with
//! the Christoffel Coriolis matrix), `H` (energy) and `Φ` (friction power).

use nalgebra::{SMatrix, SVector, Vector3};

use super::{Force, Motion, Pose, Spatial};
use crate::{sgn, ArmModel, Real, Regressors};

/// The ten columns of one body's spatial force `f = K π` for its inertial parameters
/// `π = [m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` (`h = m c`), in the body's frame:
///
/// `f = I (a_r + ½ v × v_r) + ½ [v ×* (I v_r) + v_r ×* (I v)]`,
///
/// which is `I a_r + C_B(I, v) v_r` with `C_B(I, v) = ½ [v×* I + (I v)×̄* + I v×]`, the
/// body-coordinate form of the Christoffel-consistent factorisation of Wensing &
/// Slotine (arXiv 2312.14425): `C_B` is skew (so `Ṁ = C + Cᵀ`), and its asymmetry
/// `C_B(v) v_r − C_B(v_r) v = I (v × v_r)` cancels that of `J̇(q̇) q̇r − J̇(q̇r) q̇ = −v × v_r`,
/// so `C(q, q̇) q̇r = C(q, q̇r) q̇`: together, the Christoffel symbols of `M` (see the
/// module documentation). The closed forms below are that expression expanded; in
/// particular the mass and first-moment columns share `α = a_v + ω × v_{r,v}`, the
/// acceleration of the point at the origin when `v_r = v`.
#[inline]
pub(crate) fn body_columns<T: Real>(
    v: &Motion<T>,
    vr: &Motion<T>,
    a: &Motion<T>,
) -> [Force<T>; 10] {
    let half = T::of(0.5);
    let (w, wr) = (v.ang, vr.ang);
    let alpha = a.lin + w.cross(&vr.lin);
    let b_w = a.ang + w.cross(&wr) * half;
    let w_wr = w.dot(&wr);
    // first moment: top −α × h, bottom b_ω × h + ½(ω_r (ω·h) + ω (ω_r·h)) − (ω·ω_r) h
    let h_col = |e: Vector3<T>, we: T, wre: T| Force {
        ang: e.cross(&alpha),
        lin: b_w.cross(&e) + (wr * we + w * wre) * half - e * w_wr,
    };
    // rotational inertia: top Ī b_ω + ½(ω × Ī ω_r + ω_r × Ī ω) for each basis matrix Ī
    let i_col = |ib: Vector3<T>, iwr: Vector3<T>, iw: Vector3<T>| Force {
        ang: ib + (w.cross(&iwr) + wr.cross(&iw)) * half,
        lin: Vector3::zeros(),
    };
    let z = T::zero();
    let basis = |u: &Vector3<T>| {
        [
            Vector3::new(u.x, z, z),
            Vector3::new(u.y, u.x, z),
            Vector3::new(z, u.y, z),
            Vector3::new(u.z, z, u.x),
            Vector3::new(z, u.z, u.y),
            Vector3::new(z, z, u.z),
        ]
    };
    let (bb, bwr, bw) = (basis(&b_w), basis(&wr), basis(&w));
    let [b0, b1, b2, b3, b4, b5] = bb;
    let [r0, r1, r2, r3, r4, r5] = bwr;
    let [q0, q1, q2, q3, q4, q5] = bw;
    [
        Force {
            ang: Vector3::zeros(),
            lin: alpha,
        },
        h_col(Vector3::x(), w.x, wr.x),
        h_col(Vector3::y(), w.y, wr.y),
        h_col(Vector3::z(), w.z, wr.z),
        i_col(b0, r0, q0),
        i_col(b1, r1, q1),
        i_col(b2, r2, q2),
        i_col(b3, r3, q3),
        i_col(b4, r4, q4),
        i_col(b5, r5, q5),
    ]
}

impl<T: Real, const N: usize> Spatial<T, N> {
    /// Each child frame in its parent's at `q`.
    #[inline]
    fn poses(&self, q: &SVector<T, N>) -> [Pose<T>; N] {
        let mut out = [Pose::identity(); N];
        for ((o, j), qi) in out.iter_mut().zip(self.joints().iter()).zip(q.iter()) {
            *o = j.pose(*qi);
        }
        out
    }

    /// `Y` by one forward pass: each body's velocity `v`, reference velocity `v_r` and
    /// reference acceleration `a_r = J q̈r + J̇ q̇r` (gravity entered as the base's
    /// acceleration `−g`), its force columns `K` ([`body_columns`]), and each earlier
    /// joint's axis carried into its frame, `Y[j, body i] = (X_{i←j} S_j)ᵀ K_i`.
    fn y_with<const Q: usize>(
        &self,
        poses: &[Pose<T>; N],
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> SMatrix<T, N, Q> {
        let mut y = SMatrix::<T, N, Q>::zeros();
        let mut v = Motion::zero();
        let mut vr = Motion::zero();
        let mut ar = Motion {
            ang: Vector3::zeros(),
            lin: -self.gravity(),
        };
        // S_j in the current body's frame, j ≤ i
        let mut axes = [Motion::zero(); N];
        let mut cols = y.as_mut_slice().chunks_exact_mut(N);
        let rates = qd.iter().zip(qd_r.iter()).zip(qdd_r.iter());
        for (i, ((pose, joint), ((qdi, qdri), qddri))) in poses
            .iter()
            .zip(self.joints().iter())
            .zip(rates)
            .enumerate()
        {
            let s = joint.subspace();
            v = pose.motion_to_child(&v).add(&s.scale(*qdi));
            vr = pose.motion_to_child(&vr).add(&s.scale(*qdri));
            // J̇ᵢ q̇r = X J̇ₚ q̇r + (X v_r,p) × S q̇ᵢ, and (X v_r,p) × S = v_r,i × S
            ar = pose
                .motion_to_child(&ar)
                .add(&s.scale(*qddri))
                .add(&vr.cross(&s.scale(*qdi)));
            for x in axes.iter_mut().take(i) {
                *x = pose.motion_to_child(x);
            }
            if let Some(x) = axes.get_mut(i) {
                *x = s;
            }
            for k in body_columns(&v, &vr, &ar).iter() {
                if let Some(col) = cols.next() {
                    for (x, sj) in col.iter_mut().zip(axes.iter()).take(i + 1) {
                        *x = sj.dot(k);
                    }
                }
            }
        }
        // Q = 12N: viscous q̇ᵢ, then Coulomb sgn(q̇ᵢ), at row i
        for (i, qdi) in qd.iter().enumerate() {
            if let Some(x) = cols.next().and_then(|c| c.get_mut(i)) {
                *x = *qdi;
            }
        }
        for (i, qdi) in qd.iter().enumerate() {
            if let Some(x) = cols.next().and_then(|c| c.get_mut(i)) {
                *x = sgn(*qdi);
            }
        }
        y
    }

    /// `H`: kinetic `½ vᵀ I v = ½ m|v_v|² + h·(v_v × ω) + ½ ωᵀ Ī ω` and potential
    /// `−g·(m p + R h)` (zero at the base frame's origin) a body.
    fn h_with<const Q: usize>(&self, poses: &[Pose<T>; N], qd: &SVector<T, N>) -> SVector<T, Q> {
        let half = T::of(0.5);
        let g = self.gravity();
        let mut h = SVector::<T, Q>::zeros();
        let mut v = Motion::zero();
        let mut world = Pose::identity();
        let chunks = h.as_mut_slice().chunks_exact_mut(10);
        for (((pose, joint), qdi), c) in poses
            .iter()
            .zip(self.joints().iter())
            .zip(qd.iter())
            .zip(chunks)
        {
            v = pose.motion_to_child(&v).add(&joint.subspace().scale(*qdi));
            world = world.then(pose);
            let w = v.ang;
            let gb = world.rotation.transpose() * g;
            let hv = v.lin.cross(&w) - gb;
            let vals = [
                half * v.lin.norm_squared() - g.dot(&world.translation),
                hv.x,
                hv.y,
                hv.z,
                half * w.x * w.x,
                w.x * w.y,
                half * w.y * w.y,
                w.x * w.z,
                w.y * w.z,
                half * w.z * w.z,
            ];
            c.copy_from_slice(&vals);
        }
        h
    }

    /// `Φ`: `q̇ᵢ²` at the viscous and `|q̇ᵢ|` at the Coulomb coefficients (`Q = 12N`).
    fn phi_of<const Q: usize>(qd: &SVector<T, N>) -> SVector<T, Q> {
        let mut phi = SVector::<T, Q>::zeros();
        let friction = phi.as_mut_slice().get_mut(10 * N..).unwrap_or_default();
        let (v, c) = friction.split_at_mut(friction.len() / 2);
        for ((pv, pc), x) in v.iter_mut().zip(c.iter_mut()).zip(qd.iter()) {
            *pv = *x * *x;
            *pc = x.abs();
        }
        phi
    }
}

/// `Q` must be `10N` or `12N`.
const fn check_q(n: usize, q: usize) {
    assert!(
        q == 10 * n || q == 12 * n,
        "a spatial chain of N bodies has Q = 10N (no friction) or 12N (viscous and Coulomb) parameters"
    );
}

impl<T: Real, const N: usize, const Q: usize> ArmModel<T, N, Q> for Spatial<T, N> {
    fn torque_regressor(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> SMatrix<T, N, Q> {
        const { check_q(N, Q) };
        self.y_with(&self.poses(q), qd, qd_r, qdd_r)
    }

    fn energy_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q> {
        const { check_q(N, Q) };
        self.h_with(&self.poses(q), qd)
    }

    fn dissipation_regressor(&self, _q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q> {
        const { check_q(N, Q) };
        Self::phi_of(qd)
    }

    fn regressors(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> Regressors<T, N, Q> {
        const { check_q(N, Q) };
        let poses = self.poses(q);
        Regressors {
            y: self.y_with(&poses, qd, qd_r, qdd_r),
            h: self.h_with(&poses, qd),
            phi: Self::phi_of(qd),
        }
    }
}
