//! The regressors of a spatial chain by one forward recursion: `Y` (Slotine–Li, with
//! the Christoffel Coriolis matrix), `H` (energy) and `Φ` (friction power).

use nalgebra::{SMatrix, SVector, Vector3};

use super::vec3 as v3;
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
    let alpha = v3::add(&a.lin, &v3::cross(&w, &vr.lin));
    let b_w = v3::add(&a.ang, &v3::scale(&v3::cross(&w, &wr), half));
    let w_wr = v3::dot(&w, &wr);
    // first moment: top −α × h, bottom b_ω × h + ½(ω_r (ω·h) + ω (ω_r·h)) − (ω·ω_r) h
    let h_col = |e: Vector3<T>, we: T, wre: T| Force {
        ang: v3::cross(&e, &alpha),
        lin: v3::sub(
            &v3::add(
                &v3::cross(&b_w, &e),
                &v3::scale(&v3::add(&v3::scale(&wr, we), &v3::scale(&w, wre)), half),
            ),
            &v3::scale(&e, w_wr),
        ),
    };
    // rotational inertia: top Ī b_ω + ½(ω × Ī ω_r + ω_r × Ī ω) for each basis matrix Ī
    let i_col = |ib: Vector3<T>, iwr: Vector3<T>, iw: Vector3<T>| Force {
        ang: v3::add(
            &ib,
            &v3::scale(&v3::add(&v3::cross(&w, &iwr), &v3::cross(&wr, &iw)), half),
        ),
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
    ///
    /// Column `c` of the full `N × Q` regressor goes to column `slot(c)` of the `N × QO`
    /// result, or nowhere (`None`): the identity for the full regressor, a base set's
    /// selection for [`ArmModel::selected_regressors`]. (`Q` is the full count, `10N` or
    /// `12N`; a column beyond it is never asked for.)
    fn y_into<const Q: usize, const QO: usize>(
        &self,
        poses: &[Pose<T>; N],
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
        slot: impl Fn(usize) -> Option<usize>,
    ) -> SMatrix<T, N, QO> {
        let mut y = SMatrix::<T, N, QO>::zeros();
        let mut v = Motion::zero();
        let mut vr = Motion::zero();
        let mut ar = Motion {
            ang: Vector3::zeros(),
            lin: -self.gravity(),
        };
        // S_j in the current body's frame, j ≤ i
        let mut axes = [Motion::zero(); N];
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
            for (k, f) in body_columns(&v, &vr, &ar).iter().enumerate() {
                if let Some(col) = column_mut(&mut y, slot(10 * i + k)) {
                    for (x, sj) in col.iter_mut().zip(axes.iter()).take(i + 1) {
                        *x = sj.dot(f);
                    }
                }
            }
        }
        if Q == 12 * N {
            // viscous q̇ᵢ, then Coulomb sgn(q̇ᵢ), at row i
            for (i, qdi) in qd.iter().enumerate() {
                if let Some(x) = column_mut(&mut y, slot(10 * N + i)).and_then(|c| c.get_mut(i)) {
                    *x = *qdi;
                }
                if let Some(x) = column_mut(&mut y, slot(11 * N + i)).and_then(|c| c.get_mut(i)) {
                    *x = sgn(*qdi);
                }
            }
        }
        y
    }

    /// `H`: kinetic `½ vᵀ I v = ½ m|v_v|² + h·(v_v × ω) + ½ ωᵀ Ī ω` and potential
    /// `−g·(m p + R h)` (zero at the base frame's origin) a body.
    /// (Columns placed as [`Spatial::y_into`] places them.)
    fn h_into<const QO: usize>(
        &self,
        poses: &[Pose<T>; N],
        qd: &SVector<T, N>,
        slot: impl Fn(usize) -> Option<usize>,
    ) -> SVector<T, QO> {
        let half = T::of(0.5);
        let g = self.gravity();
        let mut h = SVector::<T, QO>::zeros();
        let mut v = Motion::zero();
        let mut world = Pose::identity();
        for (i, ((pose, joint), qdi)) in poses
            .iter()
            .zip(self.joints().iter())
            .zip(qd.iter())
            .enumerate()
        {
            v = pose.motion_to_child(&v).add(&joint.subspace().scale(*qdi));
            world = world.then(pose);
            let w = v.ang;
            let gb = v3::mul_transposed(&world.rotation, &g);
            let hv = v3::sub(&v3::cross(&v.lin, &w), &gb);
            let vals = [
                half * v3::dot(&v.lin, &v.lin) - v3::dot(&g, &world.translation),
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
            for (k, x) in vals.iter().enumerate() {
                if let Some(e) = slot(10 * i + k).and_then(|j| h.get_mut(j)) {
                    *e = *x;
                }
            }
        }
        h
    }

    /// `Φ`: `q̇ᵢ²` at the viscous and `|q̇ᵢ|` at the Coulomb coefficients (`Q = 12N`;
    /// zero for `Q = 10N`), placed as [`Spatial::y_into`] places columns.
    fn phi_into<const Q: usize, const QO: usize>(
        qd: &SVector<T, N>,
        slot: impl Fn(usize) -> Option<usize>,
    ) -> SVector<T, QO> {
        let mut phi = SVector::<T, QO>::zeros();
        if Q == 12 * N {
            for (i, x) in qd.iter().enumerate() {
                if let Some(e) = slot(10 * N + i).and_then(|j| phi.get_mut(j)) {
                    *e = *x * *x;
                }
                if let Some(e) = slot(11 * N + i).and_then(|j| phi.get_mut(j)) {
                    *e = x.abs();
                }
            }
        }
        phi
    }
}

/// Column `j` of `y` as a slice (`None` for no column or one beyond it).
#[inline(always)]
fn column_mut<T: Real, const N: usize, const Q: usize>(
    y: &mut SMatrix<T, N, Q>,
    j: Option<usize>,
) -> Option<&mut [T]> {
    j.and_then(|j| y.as_mut_slice().get_mut(j * N..(j + 1) * N))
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
        self.y_into::<Q, Q>(&self.poses(q), qd, qd_r, qdd_r, Some)
    }

    fn energy_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q> {
        const { check_q(N, Q) };
        self.h_into(&self.poses(q), qd, Some)
    }

    fn dissipation_regressor(&self, _q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q> {
        const { check_q(N, Q) };
        Self::phi_into::<Q, Q>(qd, Some)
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
            y: self.y_into::<Q, Q>(&poses, qd, qd_r, qdd_r, Some),
            h: self.h_into(&poses, qd, Some),
            phi: Self::phi_into::<Q, Q>(qd, Some),
        }
    }

    /// Only the selected columns are written (see the trait's method): the base set's
    /// regressors with no full matrix formed.
    fn selected_regressors<const QB: usize>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
        columns: &[usize; QB],
    ) -> Regressors<T, N, QB> {
        const { check_q(N, Q) };
        // the slot of each full column (QB: none); a later duplicate wins, as a
        // column copied twice would leave the earlier slot too (BaseModel's columns are
        // strictly increasing: none)
        let mut slots = [QB; Q];
        for (j, &c) in columns.iter().enumerate() {
            if let Some(s) = slots.get_mut(c) {
                *s = j;
            }
        }
        let slot = |c: usize| slots.get(c).copied().filter(|&j| j < QB);
        let poses = self.poses(q);
        Regressors {
            y: self.y_into::<Q, QB>(&poses, qd, qd_r, qdd_r, slot),
            h: self.h_into(&poses, qd, slot),
            phi: Self::phi_into::<Q, QB>(qd, slot),
        }
    }
}
