//! The planar two-link arm of Section 4: regressors (28), (corrections 2, 3) and parameters.

use nalgebra::{ArrayStorage, SMatrix, SVector};

use crate::{ArmModel, Real, Regressors};

/// Physical parameters of the two-link arm of Section 4 (SI units).
///
/// Angles are measured from the horizontal, so gravity enters as `g cos θ1`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TwoLinkParams<T> {
    /// Mass of link 1 (kg).
    pub m1: T,
    /// Mass of link 2 (kg).
    pub m2: T,
    /// Length of link 1 (m).
    pub l1: T,
    /// Length of link 2 (m); it does not enter the joint dynamics.
    pub l2: T,
    /// Distance from joint 1 to the centre of mass of link 1 (m).
    pub lc1: T,
    /// Distance from joint 2 to the centre of mass of link 2 (m).
    pub lc2: T,
    /// Inertia of link 1 about its centre of mass (kg m²).
    pub i1: T,
    /// Inertia of link 2 about its centre of mass (kg m²).
    pub i2: T,
    /// Viscous friction of joint 1 (N m s).
    pub v1: T,
    /// Viscous friction of joint 2 (N m s).
    pub v2: T,
    /// Gravity (m/s²); the paper gives none, 9.81 is used (correction 6).
    pub g: T,
}

impl<T: Real> TwoLinkParams<T> {
    /// The arm of Section 4.
    ///
    /// ```
    /// use tsmc_core::TwoLinkParams;
    /// let a = TwoLinkParams::<f64>::section4().parameters();
    /// assert!((a[0] - 2.028).abs() < 1e-12); // not the 2.00 printed in (31): correction 5
    /// ```
    pub fn section4() -> Self {
        TwoLinkParams {
            m1: T::of(2.0),
            m2: T::of(1.2),
            l1: T::of(1.0),
            l2: T::of(0.7),
            lc1: T::of(0.4),
            lc2: T::of(0.3),
            i1: T::of(0.25),
            i2: T::of(0.15),
            v1: T::of(0.1),
            v2: T::of(0.1),
            g: T::of(9.81),
        }
    }

    /// The parameter vector `A = [a1 … a7]` of (28), computed from the physical values.
    pub fn parameters(&self) -> SVector<T, 7> {
        let m2lc2sq = self.m2 * self.lc2 * self.lc2;
        SVector::<T, 7>::from([
            self.i1
                + self.m1 * self.lc1 * self.lc1
                + self.m2 * self.l1 * self.l1
                + self.i2
                + m2lc2sq,
            m2lc2sq + self.i2,
            self.m2 * self.l1 * self.lc2,
            self.m1 * self.lc1 + self.m2 * self.l1,
            self.m2 * self.lc2,
            self.v1,
            self.v2,
        ])
    }

    /// The model the controller uses for this arm (it needs only `g`).
    pub fn model(&self) -> TwoLink<T> {
        TwoLink { g: self.g }
    }
}

/// The regressors of the Section 4 arm, `N = 2` joints, `Q = 7` parameters
/// `A = [a1 … a7]` of (28).
///
/// - `Y` is (28) as printed;
/// - `H = [½θ̇1², ½(θ̇2 + 2θ̇1)θ̇2, θ̇1(θ̇1 + θ̇2)cos θ2, g sin θ1, g sin(θ1+θ2), 0, 0]`:
///   the printed `h1..h3` are twice the kinetic energy (correction 2);
/// - `Φ = [0, 0, 0, 0, 0, θ̇1², θ̇2²]`: the friction *power*, not the matrix (29)
///   (correction 3).
///
/// [`ArmModel::regressors`] costs two `sincos` calls: `θ1 + θ2` comes from the
/// angle-sum identities.
///
/// ```
/// use nalgebra::SVector;
/// use tsmc_core::{ArmModel, TwoLink};
/// let arm = TwoLink { g: 9.81_f64 };
/// let z = SVector::<f64, 2>::zeros();
/// // at rest at Θ = 0 the torque is the gravity torque: [ (a4 + a5) g, a5 g ]
/// let y = arm.torque_regressor(&z, &z, &z, &z);
/// assert_eq!(y[(0, 3)], 9.81);
/// assert_eq!(y[(1, 4)], 9.81);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TwoLink<T> {
    /// Gravity (m/s²).
    pub g: T,
}

/// `sin`, `cos` of `θ1`, `θ2` and `θ1 + θ2` from two `sincos` calls.
struct Trig<T> {
    s1: T,
    c1: T,
    s2: T,
    c2: T,
    s12: T,
    c12: T,
}

impl<T: Real> Trig<T> {
    #[inline]
    fn new(q: &SVector<T, 2>) -> Self {
        let (s1, c1) = T::m_sincos(q.x);
        let (s2, c2) = T::m_sincos(q.y);
        Trig {
            s1,
            c1,
            s2,
            c2,
            s12: s1 * c2 + c1 * s2,
            c12: c1 * c2 - s1 * s2,
        }
    }
}

impl<T: Real> TwoLink<T> {
    #[inline]
    fn y_with(
        &self,
        t: &Trig<T>,
        qd: &SVector<T, 2>,
        qd_r: &SVector<T, 2>,
        qdd_r: &SVector<T, 2>,
    ) -> SMatrix<T, 2, 7> {
        let two = T::of(2.0);
        let zero = T::zero();
        let y13 =
            (two * qdd_r.x + qdd_r.y) * t.c2 - (qd.y * qd_r.x + (qd.x + qd.y) * qd_r.y) * t.s2;
        let y23 = t.c2 * qdd_r.x + t.s2 * qd.x * qd_r.x;
        let g1 = self.g * t.c1;
        let g12 = self.g * t.c12;
        // Column-major: one [row 1, row 2] pair a parameter.
        SMatrix::from_array_storage(ArrayStorage([
            [qdd_r.x, zero],
            [qdd_r.y, qdd_r.x + qdd_r.y],
            [y13, y23],
            [g1, zero],
            [g12, g12],
            [qd.x, zero],
            [zero, qd.y],
        ]))
    }

    #[inline]
    fn h_with(&self, t: &Trig<T>, qd: &SVector<T, 2>) -> SVector<T, 7> {
        let half = T::of(0.5);
        let zero = T::zero();
        SVector::<T, 7>::from([
            half * qd.x * qd.x,
            half * (qd.y + T::of(2.0) * qd.x) * qd.y,
            qd.x * (qd.x + qd.y) * t.c2,
            self.g * t.s1,
            self.g * t.s12,
            zero,
            zero,
        ])
    }

    #[inline]
    fn phi_of(qd: &SVector<T, 2>) -> SVector<T, 7> {
        let zero = T::zero();
        SVector::<T, 7>::from([zero, zero, zero, zero, zero, qd.x * qd.x, qd.y * qd.y])
    }
}

impl<T: Real> ArmModel<T, 2, 7> for TwoLink<T> {
    fn torque_regressor(
        &self,
        q: &SVector<T, 2>,
        qd: &SVector<T, 2>,
        qd_r: &SVector<T, 2>,
        qdd_r: &SVector<T, 2>,
    ) -> SMatrix<T, 2, 7> {
        self.y_with(&Trig::new(q), qd, qd_r, qdd_r)
    }

    fn energy_regressor(&self, q: &SVector<T, 2>, qd: &SVector<T, 2>) -> SVector<T, 7> {
        self.h_with(&Trig::new(q), qd)
    }

    fn dissipation_regressor(&self, _q: &SVector<T, 2>, qd: &SVector<T, 2>) -> SVector<T, 7> {
        Self::phi_of(qd)
    }

    fn regressors(
        &self,
        q: &SVector<T, 2>,
        qd: &SVector<T, 2>,
        qd_r: &SVector<T, 2>,
        qdd_r: &SVector<T, 2>,
    ) -> Regressors<T, 2, 7> {
        let t = Trig::new(q);
        Regressors {
            y: self.y_with(&t, qd, qd_r, qdd_r),
            h: self.h_with(&t, qd),
            phi: Self::phi_of(qd),
        }
    }
}
