//! The two-link arm from its physical parameters, eq. (27).

use nalgebra::{Matrix2, SMatrix, SVector, Vector2};
use serde::{Deserialize, Serialize};

/// Rigid-body dynamics `M(Θ)Θ̈ + C(Θ,Θ̇)Θ̇ + G(Θ) + F(Θ̇) = τ` of an `N`-joint arm.
pub trait Dynamics<const N: usize> {
    /// The mass matrix `M(Θ)` (symmetric positive definite).
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// The Coriolis/centrifugal matrix, chosen so that `Ṁ − 2C` is skew-symmetric.
    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    /// The gravity torques `G(Θ)`.
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N>;
    /// The modelled (viscous) friction torques `F(Θ̇)`.
    fn friction(&self, qd: &SVector<f64, N>) -> SVector<f64, N>;
    /// The potential energy, whose gradient is `G`.
    fn potential(&self, q: &SVector<f64, N>) -> f64;
    /// `τ − C(Θ,Θ̇)Θ̇ − G(Θ)`, what the integrator needs (in this order of rounding); an
    /// arm with a cheaper way than forming `C` (a Newton–Euler pass) overrides it.
    fn remove_bias(
        &self,
        tau: &SVector<f64, N>,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        tau - self.coriolis(q, qd) * qd - self.gravity(q)
    }
    /// Kinetic energy `½ Θ̇ᵀ M Θ̇`.
    fn kinetic(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> f64 {
        0.5 * qd.dot(&(self.mass_matrix(q) * qd))
    }
    /// Total mechanical energy.
    fn energy(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> f64 {
        self.kinetic(q, qd) + self.potential(q)
    }
    /// `M(Θ)`, `C(Θ,Θ̇)` and `G(Θ)` together; the default calls the methods above, an
    /// arm overrides it to share trigonometry (the integrator calls it four times a step).
    fn terms(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Terms<N> {
        Terms {
            m: self.mass_matrix(q),
            c: self.coriolis(q, qd),
            g: self.gravity(q),
        }
    }
    /// The same arm carrying a point mass `mass` at the tip of the last link.
    fn with_tip_payload(&self, mass: f64) -> Self
    where
        Self: Sized;
}

/// The rigid-body terms of the equation of motion at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terms<const N: usize> {
    /// Mass matrix `M(Θ)`.
    pub m: SMatrix<f64, N, N>,
    /// Coriolis/centrifugal matrix `C(Θ, Θ̇)`.
    pub c: SMatrix<f64, N, N>,
    /// Gravity torques `G(Θ)`.
    pub g: SVector<f64, N>,
}

/// The planar two-link arm of Section 4, angles from the horizontal (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoLinkArm {
    /// Mass of link 1.
    pub m1: f64,
    /// Mass of link 2.
    pub m2: f64,
    /// Length of link 1.
    pub l1: f64,
    /// Length of link 2.
    pub l2: f64,
    /// Joint 1 to centre of mass of link 1.
    pub lc1: f64,
    /// Joint 2 to centre of mass of link 2.
    pub lc2: f64,
    /// Inertia of link 1 about its centre of mass.
    pub i1: f64,
    /// Inertia of link 2 about its centre of mass.
    pub i2: f64,
    /// Viscous friction of joint 1.
    pub v1: f64,
    /// Viscous friction of joint 2.
    pub v2: f64,
    /// Gravity.
    pub g: f64,
}

impl TwoLinkArm {
    /// The arm of Section 4 with `g = 9.81` (correction 6).
    pub fn section4() -> Self {
        TwoLinkArm {
            m1: 2.0,
            m2: 1.2,
            l1: 1.0,
            l2: 0.7,
            lc1: 0.4,
            lc2: 0.3,
            i1: 0.25,
            i2: 0.15,
            v1: 0.1,
            v2: 0.1,
            g: 9.81,
        }
    }
}

impl Dynamics<2> for TwoLinkArm {
    fn mass_matrix(&self, q: &Vector2<f64>) -> Matrix2<f64> {
        let c2 = q.y.cos();
        let d22 = self.m2 * self.lc2 * self.lc2 + self.i2;
        let d12 = self.m2 * self.l1 * self.lc2 * c2 + d22;
        let d11 = self.m1 * self.lc1 * self.lc1
            + self.i1
            + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2 + 2.0 * self.l1 * self.lc2 * c2)
            + self.i2;
        Matrix2::new(d11, d12, d12, d22)
    }

    fn coriolis(&self, q: &Vector2<f64>, qd: &Vector2<f64>) -> Matrix2<f64> {
        let c = -self.m2 * self.l1 * self.lc2 * q.y.sin();
        Matrix2::new(c * qd.y, c * qd.x + c * qd.y, -c * qd.x, 0.0)
    }

    fn gravity(&self, q: &Vector2<f64>) -> Vector2<f64> {
        let c1 = q.x.cos();
        let c12 = (q.x + q.y).cos();
        Vector2::new(
            self.m1 * self.lc1 * self.g * c1 + self.m2 * self.g * (self.lc2 * c12 + self.l1 * c1),
            self.m2 * self.lc2 * self.g * c12,
        )
    }

    fn friction(&self, qd: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(self.v1 * qd.x, self.v2 * qd.y)
    }

    fn potential(&self, q: &Vector2<f64>) -> f64 {
        // heights of the centres of mass times their weights
        let h1 = self.lc1 * q.x.sin();
        let h2 = self.l1 * q.x.sin() + self.lc2 * (q.x + q.y).sin();
        self.g * (self.m1 * h1 + self.m2 * h2)
    }

    fn terms(&self, q: &Vector2<f64>, qd: &Vector2<f64>) -> Terms<2> {
        let (s1, c1) = q.x.sin_cos();
        let (s2, c2) = q.y.sin_cos();
        let c12 = c1 * c2 - s1 * s2;
        let d22 = self.m2 * self.lc2 * self.lc2 + self.i2;
        let h = self.m2 * self.l1 * self.lc2;
        let d12 = h * c2 + d22;
        let d11 = self.m1 * self.lc1 * self.lc1
            + self.i1
            + self.m2 * (self.l1 * self.l1 + self.lc2 * self.lc2)
            + 2.0 * h * c2
            + self.i2;
        let c = -h * s2;
        Terms {
            m: Matrix2::new(d11, d12, d12, d22),
            c: Matrix2::new(c * qd.y, c * qd.x + c * qd.y, -c * qd.x, 0.0),
            g: Vector2::new(
                self.m1 * self.lc1 * self.g * c1
                    + self.m2 * self.g * (self.lc2 * c12 + self.l1 * c1),
                self.m2 * self.lc2 * self.g * c12,
            ),
        }
    }

    fn with_tip_payload(&self, mass: f64) -> Self {
        let m2 = self.m2 + mass;
        let lc2 = (self.m2 * self.lc2 + mass * self.l2) / m2;
        // parallel-axis theorem about the new centre of mass
        let i2 = self.i2 + self.m2 * (lc2 - self.lc2).powi(2) + mass * (self.l2 - lc2).powi(2);
        TwoLinkArm {
            m2,
            lc2,
            i2,
            ..*self
        }
    }
}
