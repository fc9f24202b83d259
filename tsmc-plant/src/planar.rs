//! A planar serial chain of `N` revolute joints, from the links' masses, lengths and
//! inertias by the link Jacobians — independently of the controller's regressor.
//!
//! For each link `b` the Jacobian `J_b` (2×N) of its centre of mass `p_b` gives
//!
//! - `M = Σ_b m_b J_bᵀ J_b + I_b 1_b 1_bᵀ` (`1_b`: ones at joints `0..=b`, the angular
//!   Jacobian of a planar link);
//! - `C = Σ_b m_b J_bᵀ J̇_b`. Its entries `C_ij = Σ_n c_ijn θ̇_n` have
//!   `c_ijn = Σ_b m_b (∂p_b/∂θ_i)·(∂²p_b/∂θ_j∂θ_n)`, symmetric in `j, n`, and
//!   `Ṁ = C + Cᵀ`; together these make `c_ijn` the Christoffel symbols of `M`, so
//!   `Ṁ − 2C` is skew-symmetric and `C` is the matrix a Slotine–Li regressor uses;
//! - `G = g Σ_b m_b (∂y_b/∂Θ)ᵀ`, the gradient of `P = g Σ_b m_b y_b`.
//!
//! Angles are relative, the first from the base's x axis; gravity along −y.

use nalgebra::{SMatrix, SVector, Vector2};

use tsmc_core::{PlanarLink, PlanarParams, Real};

use crate::arm::{Dynamics, Terms};

/// One link's physical data (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Mass (kg).
    pub mass: f64,
    /// Length, joint to the next joint or the tip (m).
    pub length: f64,
    /// Distance from the link's joint to its centre of mass, along the link (m).
    pub com: f64,
    /// Inertia about the centre of mass (kg m²).
    pub inertia: f64,
    /// Viscous friction at the link's joint (N m s).
    pub friction: f64,
}

impl Body {
    /// The same link as the controller's model describes it, in scalar type `T`.
    pub fn link<T: Real>(&self) -> PlanarLink<T> {
        PlanarLink {
            mass: T::of(self.mass),
            length: T::of(self.length),
            com: T::of(self.com),
            inertia: T::of(self.inertia),
            friction: T::of(self.friction),
        }
    }
}

/// A planar chain of `N` rigid links.
///
/// ```
/// use nalgebra::SVector;
/// use tsmc_plant::{Body, Dynamics, PlanarArm};
/// let b = Body { mass: 1.0, length: 0.5, com: 0.25, inertia: 0.02, friction: 0.1 };
/// let arm = PlanarArm { links: [b; 3], g: 9.81 };
/// let q = SVector::<f64, 3>::zeros();
/// // stretched out: the last joint sees its own link, I + m lc²
/// assert!((arm.mass_matrix(&q)[(2, 2)] - (0.02 + 0.0625)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarArm<const N: usize> {
    /// The links, from the base out.
    pub links: [Body; N],
    /// Gravity (m/s²), along the base's −y.
    pub g: f64,
}

/// `∂p/∂θ` and its time derivative for every link's centre of mass, and the absolute
/// link directions.
struct Jacobians<const N: usize> {
    /// `j[b]` is `J_b`: column `i` is `∂p_b/∂θ_i` (zero for `i > b`).
    j: [SMatrix<f64, 2, N>; N],
    /// `J̇_b`.
    jd: [SMatrix<f64, 2, N>; N],
}

impl<const N: usize> PlanarArm<N> {
    /// A chain of `N` copies of `body`.
    pub fn uniform(body: Body, g: f64) -> Self {
        PlanarArm {
            links: [body; N],
            g,
        }
    }

    /// The same chain as the controller's model describes it (its `parameters()` are the
    /// true `A`, its `model()` the controller's model), in scalar type `T`.
    pub fn params<T: Real>(&self) -> PlanarParams<T, N> {
        PlanarParams {
            links: self.links.map(|b| b.link()),
            g: T::of(self.g),
        }
    }

    fn jacobians(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Jacobians<N> {
        // absolute angles and rates
        let mut phi = [0.0; N];
        let mut phid = [0.0; N];
        let (mut a, mut ad) = (0.0, 0.0);
        for k in 0..N {
            a += q[k];
            ad += qd[k];
            phi[k] = a;
            phid[k] = ad;
        }
        let dir: [Vector2<f64>; N] = std::array::from_fn(|k| {
            let (s, c) = phi[k].sin_cos();
            Vector2::new(c, s)
        });
        let mut j = [SMatrix::<f64, 2, N>::zeros(); N];
        let mut jd = [SMatrix::<f64, 2, N>::zeros(); N];
        for b in 0..N {
            // p_b = Σ_{k<b} l_k u(φ_k) + lc_b u(φ_b); ∂/∂θ_i moves every term k ≥ i:
            // ∂p_b/∂θ_i = Σ_{k=i..=b} r_bk u⊥(φ_k), r_bk = l_k (k < b), lc_b (k = b);
            // d/dt of u⊥(φ_k) is −φ̇_k u(φ_k).
            let mut col = Vector2::zeros();
            let mut cold = Vector2::zeros();
            for k in (0..=b).rev() {
                let r = if k == b {
                    self.links[b].com
                } else {
                    self.links[k].length
                };
                let u = dir[k];
                col += r * Vector2::new(-u.y, u.x);
                cold -= r * phid[k] * u;
                j[b].set_column(k, &col);
                jd[b].set_column(k, &cold);
            }
        }
        Jacobians { j, jd }
    }

    fn rigid_terms(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Terms<N> {
        let jac = self.jacobians(q, qd);
        let mut m = SMatrix::<f64, N, N>::zeros();
        let mut c = SMatrix::<f64, N, N>::zeros();
        let mut g = SVector::<f64, N>::zeros();
        for (b, link) in self.links.iter().enumerate() {
            let jb = &jac.j[b];
            m += link.mass * jb.transpose() * jb;
            for i in 0..=b {
                for k in 0..=b {
                    m[(i, k)] += link.inertia;
                }
            }
            c += link.mass * jb.transpose() * jac.jd[b];
            g += (link.mass * self.g) * jb.row(1).transpose();
        }
        Terms { m, c, g }
    }
}

impl<const N: usize> Dynamics<N> for PlanarArm<N> {
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.rigid_terms(q, &SVector::zeros()).m
    }

    fn coriolis(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        self.rigid_terms(q, qd).c
    }

    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        self.rigid_terms(q, &SVector::zeros()).g
    }

    fn friction(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::from_fn(|i, _| self.links[i].friction * qd[i])
    }

    fn potential(&self, q: &SVector<f64, N>) -> f64 {
        // heights of the joints and centres of mass, walked out from the base
        let (mut phi, mut joint_y, mut p) = (0.0, 0.0, 0.0);
        for (link, th) in self.links.iter().zip(q.iter()) {
            phi += th;
            let s = phi.sin();
            p += link.mass * (joint_y + link.com * s);
            joint_y += link.length * s;
        }
        self.g * p
    }

    fn terms(&self, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> Terms<N> {
        self.rigid_terms(q, qd)
    }

    fn with_tip_payload(&self, mass: f64) -> Self {
        let mut out = *self;
        if let Some(last) = out.links.last_mut() {
            let m = last.mass + mass;
            let com = (last.mass * last.com + mass * last.length) / m;
            // parallel-axis theorem about the new centre of mass
            last.inertia +=
                last.mass * (com - last.com).powi(2) + mass * (last.length - com).powi(2);
            last.mass = m;
            last.com = com;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TwoLinkArm;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The section 4 arm as a chain.
    fn section4() -> PlanarArm<2> {
        let a = TwoLinkArm::section4();
        PlanarArm {
            links: [
                Body {
                    mass: a.m1,
                    length: a.l1,
                    com: a.lc1,
                    inertia: a.i1,
                    friction: a.v1,
                },
                Body {
                    mass: a.m2,
                    length: a.l2,
                    com: a.lc2,
                    inertia: a.i2,
                    friction: a.v2,
                },
            ],
            g: a.g,
        }
    }

    /// Two links: the Jacobian construction gives the closed forms of (27).
    #[test]
    fn two_links_are_the_section4_arm() {
        let (p, a) = (section4(), TwoLinkArm::section4());
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let mut v = || Vector2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let (q, qd) = (v(), v());
            let (tp, ta) = (p.terms(&q, &qd), a.terms(&q, &qd));
            // different sums of the same products, entries ≤ ~30: a few ulps
            assert!((tp.m - ta.m).amax() < 1e-13);
            assert!((tp.c - ta.c).amax() < 1e-13);
            assert!((tp.g - ta.g).amax() < 1e-12);
            assert!((p.potential(&q) - a.potential(&q)).abs() < 1e-13);
            assert_eq!(p.friction(&qd), a.friction(&qd));
        }
        let (pp, ap) = (p.with_tip_payload(0.5), a.with_tip_payload(0.5));
        let q = Vector2::new(0.3, -1.1);
        assert!((pp.mass_matrix(&q) - ap.mass_matrix(&q)).amax() < 1e-13);
    }

    /// `G` is the gradient of the potential (central differences: error ~h² ≈ 1e-12).
    #[test]
    fn gravity_is_the_gradient_of_the_potential() {
        let b = Body {
            mass: 1.3,
            length: 0.6,
            com: 0.2,
            inertia: 0.04,
            friction: 0.05,
        };
        let arm = PlanarArm::<4>::uniform(b, 9.81);
        let q = SVector::<f64, 4>::new(0.3, -0.7, 1.9, 0.4);
        let h = 1e-6;
        let grad = SVector::<f64, 4>::from_fn(|i, _| {
            let mut e = SVector::<f64, 4>::zeros();
            e[i] = h;
            (arm.potential(&(q + e)) - arm.potential(&(q - e))) / (2.0 * h)
        });
        assert!((grad - arm.gravity(&q)).amax() < 1e-8);
    }
}
