//! A planar serial chain of `N` revolute joints: the regressors for any `N`, computed
//! by one algorithm.
//!
//! ## Parameterisation
//!
//! Link `i` (joint `i` at its base) has mass `mᵢ`, length `lᵢ`, centre of mass at
//! `lcᵢ` along the link, inertia `Iᵢ` about its centre of mass and viscous friction
//! `vᵢ` at its joint. Angles `θᵢ` are relative (`θ1` from the base's x axis, `θᵢ` from
//! link `i−1`); the absolute angle of link `i` is `φᵢ = θ1 + … + θᵢ`; gravity `g` acts
//! along the base's −y (so `g cos θ1` enters as in Section 4; `g = 0` for a horizontal
//! arm).
//!
//! The link lengths are kinematics, known to the controller; what it estimates is
//! `Q = 3N` parameters, `A = [J₁ … J_N, μ₁ … μ_N, v₁ … v_N]`, with `Mᵢ = Σ_{k>i} m_k`
//! the mass carried beyond link `i`:
//!
//! - `Jᵢ = Iᵢ + mᵢ lcᵢ² + Mᵢ lᵢ²`, the inertia about joint `i` of link `i` with the
//!   links beyond it lumped at its tip;
//! - `μᵢ = mᵢ lcᵢ + Mᵢ lᵢ`, its first moment of mass likewise;
//! - `vᵢ`, the viscous friction.
//!
//! In these, kinetic and potential energy are
//!
//! ```text
//! K = Σᵢ ½ Jᵢ φ̇ᵢ² + Σ_{k<j} μⱼ l_k φ̇_k φ̇ⱼ cos(φⱼ − φ_k),     P = g Σᵢ μᵢ sin φᵢ,
//! ```
//!
//! so the mass matrix in absolute angles is `M_φ[k][j] = a_kj cos(φⱼ − φ_k)` with
//! `a_kk = J_k` and `a_kj = μ_max(k,j) l_min(k,j)`, its Christoffel Coriolis matrix is
//! `C_φ[k][j] = a_kj sin(φ_k − φⱼ) φ̇ⱼ`, and the joint-space terms are
//! `M = Lᵀ M_φ L`, `C = Lᵀ C_φ L`, `G = Lᵀ G_φ` with `L` the lower-triangular matrix of
//! ones (`φ = LΘ`). `Y` is assembled from these in absolute angles and summed back to
//! the joints (`Lᵀ` is a suffix sum): `O(N²)` multiplications, `N` `sincos` calls (the
//! absolute angles come from the angle-sum identities), no per-`N` code.
//!
//! For `N = 2` this is the arm of Section 4: [`two_link_map`] carries `A` into the
//! seven parameters of (28), and the regressors agree through it.
//!
//! The centre of mass lies on the line through the joints; an offset across the link
//! would add one first-moment parameter a link (not modelled here).

use nalgebra::{SMatrix, SVector};

use crate::{ArmModel, Real, Regressors, TwoLinkParams};

/// Physical data of one link of a planar chain (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlanarLink<T> {
    /// Mass (kg).
    pub mass: T,
    /// Length, joint to the next joint or the tip (m).
    pub length: T,
    /// Distance from the link's joint to its centre of mass, along the link (m).
    pub com: T,
    /// Inertia about the centre of mass (kg m²).
    pub inertia: T,
    /// Viscous friction at the link's joint (N m s).
    pub friction: T,
}

/// A planar chain of `N` links with gravity `g`: the physical side of [`Planar`].
///
/// ```
/// use tsmc_core::{PlanarLink, PlanarParams};
/// let link = PlanarLink { mass: 1.0, length: 0.5, com: 0.25, inertia: 0.02, friction: 0.1 };
/// let arm = PlanarParams::<f64, 3> { links: [link; 3], g: 9.81 };
/// let a = arm.parameters::<9>();
/// // J₁ = I + m lc² + (m₂ + m₃) l²
/// assert!((a[0] - (0.02 + 0.0625 + 2.0 * 0.25)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarParams<T, const N: usize> {
    /// The links, from the base out.
    pub links: [PlanarLink<T>; N],
    /// Gravity (m/s²), acting along the base's −y.
    pub g: T,
}

impl<T: Real, const N: usize> PlanarParams<T, N> {
    /// The parameter vector `A = [J₁ … J_N, μ₁ … μ_N, v₁ … v_N]`; `Q` must be `3N`
    /// (checked when compiled).
    pub fn parameters<const Q: usize>(&self) -> SVector<T, Q> {
        const {
            assert!(
                Q == 3 * N,
                "a planar chain of N links has Q = 3N parameters"
            )
        };
        let mut a = SVector::<T, Q>::zeros();
        // mass beyond link i, accumulated from the tip inwards
        let mut beyond = T::zero();
        let mut cols = [(T::zero(), T::zero(), T::zero()); N];
        for (link, c) in self.links.iter().zip(cols.iter_mut()).rev() {
            let j =
                link.inertia + link.mass * link.com * link.com + beyond * link.length * link.length;
            let mu = link.mass * link.com + beyond * link.length;
            *c = (j, mu, link.friction);
            beyond += link.mass;
        }
        let (js, rest) = a.as_mut_slice().split_at_mut(N);
        let (mus, vs) = rest.split_at_mut(N);
        for (((c, j), mu), v) in cols.iter().zip(js).zip(mus).zip(vs) {
            (*j, *mu, *v) = *c;
        }
        a
    }

    /// The model the controller uses: the link lengths and `g` (the rest it estimates).
    pub fn model(&self) -> Planar<T, N> {
        Planar {
            lengths: self.links.map(|l| l.length),
            g: self.g,
        }
    }
}

impl<T: Real> PlanarParams<T, 2> {
    /// The arm of Section 4 as a planar chain.
    pub fn from_two_link(p: &TwoLinkParams<T>) -> Self {
        PlanarParams {
            links: [
                PlanarLink {
                    mass: p.m1,
                    length: p.l1,
                    com: p.lc1,
                    inertia: p.i1,
                    friction: p.v1,
                },
                PlanarLink {
                    mass: p.m2,
                    length: p.l2,
                    com: p.lc2,
                    inertia: p.i2,
                    friction: p.v2,
                },
            ],
            g: p.g,
        }
    }
}

/// The map `T` from the planar parameters of a two-link chain to the seven of (28):
/// `A₂₈ = T A` with `a1 = J₁ + J₂`, `a2 = J₂`, `a3 = l₁ μ₂`, `a4 = μ₁`, `a5 = μ₂`,
/// `a6 = v₁`, `a7 = v₂`. Through it the regressors agree:
/// `Y_planar = Y₂₈ T`, `H_planar = Tᵀ H₂₈`, `Φ_planar = Tᵀ Φ₂₈`.
///
/// (28) has one parameter more because [`TwoLink`](crate::TwoLink) does not know `l₁`:
/// it estimates `a3 = l₁ a5` as a separate parameter.
///
/// ```
/// use tsmc_core::{two_link_map, PlanarParams, TwoLinkParams};
/// let p = TwoLinkParams::<f64>::section4();
/// let planar = PlanarParams::from_two_link(&p).parameters::<6>();
/// let a = two_link_map(p.l1) * planar;
/// assert!((a - p.parameters()).amax() < 1e-15);
/// ```
pub fn two_link_map<T: Real>(l1: T) -> SMatrix<T, 7, 6> {
    let (o, z) = (T::one(), T::zero());
    SMatrix::<T, 7, 6>::from_row_slice(&[
        o, o, z, z, z, z, //
        z, o, z, z, z, z, //
        z, z, z, l1, z, z, //
        z, z, o, z, z, z, //
        z, z, z, o, z, z, //
        z, z, z, z, o, z, //
        z, z, z, z, z, o, //
    ])
}

/// The regressors of a planar chain of `N` revolute joints, `Q = 3N` parameters (see
/// the [module documentation](self) for the parameterisation and the algorithm).
///
/// It implements `ArmModel<T, N, Q>` for every `Q` and refuses at compile time any but
/// `3N`; inside a [`Controller`](crate::Controller) the configuration fixes `Q`, in a
/// direct call name it (`<Planar<f64, 3> as ArmModel<f64, 3, 9>>::…`, or a typed
/// binding as below).
///
/// ```compile_fail
/// use nalgebra::{SMatrix, SVector};
/// use tsmc_core::{ArmModel, Planar};
/// let arm = Planar { lengths: [1.0_f64, 0.8, 0.5], g: 9.81 };
/// let z = SVector::<f64, 3>::zeros();
/// // eight parameters for three links: refused when compiled
/// let y: SMatrix<f64, 3, 8> = arm.torque_regressor(&z, &z, &z, &z);
/// ```
///
/// ```
/// use nalgebra::SVector;
/// use tsmc_core::{ArmModel, Planar};
/// let arm = Planar { lengths: [1.0_f64, 0.8, 0.5], g: 9.81 };
/// let z = SVector::<f64, 3>::zeros();
/// // stretched out horizontally at rest: joint 1 holds the weight of all three
/// // first moments, joint 3 only its own
/// let y = <Planar<f64, 3> as ArmModel<f64, 3, 9>>::torque_regressor(&arm, &z, &z, &z, &z);
/// assert_eq!((y[(0, 3)], y[(0, 5)], y[(2, 5)], y[(2, 3)]), (9.81, 9.81, 9.81, 0.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar<T, const N: usize> {
    /// Link lengths (m); the last does not enter the dynamics.
    pub lengths: [T; N],
    /// Gravity (m/s²), along the base's −y.
    pub g: T,
}

/// `(cos, sin)` of an angle.
#[derive(Clone, Copy)]
struct Rot<T> {
    c: T,
    s: T,
}

impl<T: Real> Rot<T> {
    /// The rotation by the sum of the two angles.
    #[inline]
    fn then(self, o: Rot<T>) -> Rot<T> {
        Rot {
            c: self.c * o.c - self.s * o.s,
            s: self.s * o.c + self.c * o.s,
        }
    }
}

/// The kinematic quantities every regressor needs: joint rotations, absolute
/// rotations, absolute velocities.
struct Chain<T, const N: usize> {
    /// `(cos θᵢ, sin θᵢ)`.
    joint: [Rot<T>; N],
    /// `(cos φᵢ, sin φᵢ)`.
    absolute: [Rot<T>; N],
    /// `φ̇ᵢ`.
    phid: [T; N],
}

/// Prefix sums: `φ = LΘ`.
#[inline]
fn cumulative<T: Real, const N: usize>(v: &SVector<T, N>) -> [T; N] {
    let mut out = [T::zero(); N];
    let mut acc = T::zero();
    for (o, x) in out.iter_mut().zip(v.iter()) {
        acc += *x;
        *o = acc;
    }
    out
}

/// `v[i]`, or zero past the end (never happens for the indices used here; it keeps the
/// code free of panicking indexing).
#[inline]
fn at<T: Real>(v: &[T], i: usize) -> T {
    v.get(i).copied().unwrap_or_else(T::zero)
}

impl<T: Real, const N: usize> Chain<T, N> {
    #[inline]
    fn new(q: &SVector<T, N>, qd: &SVector<T, N>) -> Self {
        let one = Rot {
            c: T::one(),
            s: T::zero(),
        };
        let mut joint = [one; N];
        let mut absolute = [one; N];
        let mut acc = one;
        for ((j, a), th) in joint.iter_mut().zip(absolute.iter_mut()).zip(q.iter()) {
            let (s, c) = T::m_sincos(*th);
            *j = Rot { c, s };
            acc = acc.then(*j);
            *a = acc;
        }
        Chain {
            joint,
            absolute,
            phid: cumulative(qd),
        }
    }

    /// Calls `f(k, (cos, sin)(φⱼ − φ_k))` for `k = j−1` down to `0`.
    #[inline]
    fn inward(&self, j: usize, mut f: impl FnMut(usize, Rot<T>)) {
        let mut rel = match self.joint.get(j) {
            Some(r) => *r,
            None => return,
        };
        for k in (0..j).rev() {
            f(k, rel);
            // φⱼ − φ_{k−1} = (φⱼ − φ_k) + θ_k
            if let Some(r) = self.joint.get(k) {
                rel = rel.then(*r);
            }
        }
    }
}

impl<T: Real, const N: usize> Planar<T, N> {
    /// `Y` from the chain's kinematics.
    #[inline]
    fn y_with<const Q: usize>(
        &self,
        ch: &Chain<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> SMatrix<T, N, Q> {
        let phid_r = cumulative(qd_r);
        let phidd_r = cumulative(qdd_r);
        let mut y = SMatrix::<T, N, Q>::zeros();
        // μⱼ column in absolute angles, then summed from row j inwards (Lᵀ); the Jⱼ
        // column is φ̈rⱼ in rows 0..=j (Lᵀ of φ̈rⱼ at row j); vᵢ is θ̇ᵢ at row i.
        // the μ columns are built in an array first: the suffix sums run from row j
        // inwards, which a matrix column view walks more slowly (measured, one run: 139 against 110 ns at N = 6)
        let mut mu_cols = [[T::zero(); N]; N];
        for (j, mu) in mu_cols.iter_mut().enumerate() {
            let (pd_j, pdr_j, pddr_j) = (at(&ch.phid, j), at(&phid_r, j), at(&phidd_r, j));
            // row j of column μⱼ: its own gravity and the terms of the links inside it
            let mut diag = self.g * ch.absolute.get(j).map_or(T::zero(), |r| r.c);
            // rows k < j, kept to sum afterwards
            let mut off = [T::zero(); N];
            ch.inward(j, |k, r| {
                let lk = at(&self.lengths, k);
                diag += lk * (r.c * at(&phidd_r, k) + r.s * at(&ch.phid, k) * at(&phid_r, k));
                if let Some(o) = off.get_mut(k) {
                    *o = lk * (r.c * pddr_j - r.s * pd_j * pdr_j);
                }
            });
            // Lᵀ: row i of the joint-space column is the sum of rows i..=j
            let mut acc = diag;
            if let Some(m) = mu.get_mut(j) {
                *m = acc;
            }
            for (m, o) in mu.iter_mut().zip(off.iter()).take(j).rev() {
                acc += *o;
                *m = acc;
            }
        }
        let mut cols = y.column_iter_mut();
        for (j, pddr_j) in phidd_r.iter().enumerate() {
            if let Some(mut col) = cols.next() {
                for x in col.iter_mut().take(j + 1) {
                    *x = *pddr_j;
                }
            }
        }
        for mu in mu_cols.iter() {
            if let Some(mut col) = cols.next() {
                for (x, m) in col.iter_mut().zip(mu.iter()) {
                    *x = *m;
                }
            }
        }
        for (i, v) in qd.iter().enumerate() {
            if let Some(mut col) = cols.next() {
                if let Some(x) = col.get_mut(i) {
                    *x = *v;
                }
            }
        }
        y
    }

    /// `H` from the chain's kinematics.
    #[inline]
    fn h_with<const Q: usize>(&self, ch: &Chain<T, N>) -> SVector<T, Q> {
        let half = T::of(0.5);
        let mut h = SVector::<T, Q>::zeros();
        let (js, rest) = h.as_mut_slice().split_at_mut(N.min(Q));
        let mus = rest.get_mut(..N).unwrap_or_default();
        for (j, (hj, hmu)) in js.iter_mut().zip(mus.iter_mut()).enumerate() {
            let pd_j = at(&ch.phid, j);
            *hj = half * pd_j * pd_j;
            let mut e = self.g * ch.absolute.get(j).map_or(T::zero(), |r| r.s);
            ch.inward(j, |k, r| {
                e += at(&self.lengths, k) * r.c * at(&ch.phid, k) * pd_j;
            });
            *hmu = e;
        }
        h
    }

    /// `Φ`: `θ̇ᵢ²` at `vᵢ`.
    #[inline]
    fn phi_of<const Q: usize>(qd: &SVector<T, N>) -> SVector<T, Q> {
        let mut phi = SVector::<T, Q>::zeros();
        let vs = phi.as_mut_slice().get_mut(2 * N..).unwrap_or_default();
        for (p, v) in vs.iter_mut().zip(qd.iter()) {
            *p = *v * *v;
        }
        phi
    }
}

impl<T: Real, const N: usize, const Q: usize> ArmModel<T, N, Q> for Planar<T, N> {
    fn torque_regressor(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> SMatrix<T, N, Q> {
        const {
            assert!(
                Q == 3 * N,
                "a planar chain of N links has Q = 3N parameters"
            )
        };
        self.y_with(&Chain::new(q, qd), qd, qd_r, qdd_r)
    }

    fn energy_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q> {
        const {
            assert!(
                Q == 3 * N,
                "a planar chain of N links has Q = 3N parameters"
            )
        };
        self.h_with(&Chain::new(q, qd))
    }

    fn dissipation_regressor(&self, _q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q> {
        const {
            assert!(
                Q == 3 * N,
                "a planar chain of N links has Q = 3N parameters"
            )
        };
        Self::phi_of(qd)
    }

    fn regressors(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> Regressors<T, N, Q> {
        const {
            assert!(
                Q == 3 * N,
                "a planar chain of N links has Q = 3N parameters"
            )
        };
        let ch = Chain::new(q, qd);
        Regressors {
            y: self.y_with(&ch, qd, qd_r, qdd_r),
            h: self.h_with(&ch),
            phi: Self::phi_of(qd),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TwoLink;

    /// A deterministic spread of states (no rand in this crate's dev-dependencies).
    fn states() -> impl Iterator<Item = [SVector<f64, 2>; 4]> {
        (0..200).map(|i| {
            let f = |a: f64, b: f64| {
                let x = i as f64;
                SVector::<f64, 2>::new(3.0 * (a * x).sin(), 2.5 * (b * x + 1.0).cos())
            };
            [f(0.37, 0.91), f(1.13, 0.29), f(0.71, 1.57), f(2.03, 0.53)]
        })
    }

    /// For `N = 2` the planar model is the two-link model through the map:
    /// `Y_planar = Y₂₈ T`, `H_planar = Tᵀ H₂₈`, `Φ_planar = Tᵀ Φ₂₈`, at the section 4 arm
    /// and at any `l₁`.
    #[test]
    fn two_links_reproduce_section4() {
        for l1 in [1.0, 0.37, 2.5] {
            let p = TwoLinkParams {
                l1,
                ..TwoLinkParams::<f64>::section4()
            };
            let planar = PlanarParams::from_two_link(&p).model();
            let two = TwoLink { g: p.g };
            let t = two_link_map(l1);
            for [q, qd, qd_r, qdd_r] in states() {
                let rp: Regressors<f64, 2, 6> = planar.regressors(&q, &qd, &qd_r, &qdd_r);
                let rt = two.regressors(&q, &qd, &qd_r, &qdd_r);
                // The same products in a different order: entries up to ~60, a few
                // roundings each; 1e-13 absolute is ~4 ulp of the largest.
                assert!((rp.y - rt.y * t).amax() < 1e-13, "Y at l1 = {l1}");
                assert!((rp.h - t.transpose() * rt.h).amax() < 1e-13, "H");
                assert!((rp.phi - t.transpose() * rt.phi).amax() < 1e-13, "Φ");
            }
        }
    }

    #[test]
    fn parameters_match_two_link() {
        let p = TwoLinkParams::<f64>::section4();
        let a = two_link_map(p.l1) * PlanarParams::from_two_link(&p).parameters::<6>();
        assert!((a - p.parameters()).amax() < 1e-15);
    }

    /// One link: a pendulum, `J θ̈ + μ g cos θ + v θ̇ = τ`, energy `½Jθ̇² + μ g sin θ`.
    #[test]
    fn one_link_is_a_pendulum() {
        let arm = Planar {
            lengths: [0.7],
            g: 9.81,
        };
        let v = |x: f64| SVector::<f64, 1>::new(x);
        let r: Regressors<f64, 1, 3> = arm.regressors(&v(0.4), &v(-1.5), &v(2.0), &v(3.0));
        let c = 0.4_f64.cos();
        assert_eq!(r.y, SMatrix::<f64, 1, 3>::new(3.0, 9.81 * c, -1.5));
        assert_eq!(
            r.h,
            SVector::<f64, 3>::new(0.5 * 2.25, 9.81 * 0.4_f64.sin(), 0.0)
        );
        assert_eq!(r.phi, SVector::<f64, 3>::new(0.0, 0.0, 2.25));
    }
}
