//! Checks that an [`ArmModel`]'s three regressors describe one arm, for testing a model
//! of your own (or a new parameter set) before it drives a motor.
//!
//! A hand-derived regressor is where a wrong sign, a dropped factor of two or a swapped
//! index hides: the controller still runs, the estimates drift, and nothing says why.
//! [`check`] evaluates, at one state, the properties the paper's proof rests on, using
//! the model alone (no second derivation of the arm needed):
//!
//! | field | identity | catches |
//! |---|---|---|
//! | [`power`](Residuals::power) | `d(HᵀA)/dt = (Y(Θ,Θ̇,Θ̇,Θ̈)A)ᵀΘ̇ − ΦᵀA` | `H` not the energy of `Y`'s arm (a kinetic term ×2), `G` not the gradient of the potential, `Φ` not the friction power |
//! | [`skew`](Residuals::skew) | `Ṁ − 2C` skew-symmetric, `M`, `C` read off `Y` | a Coriolis term with the wrong sign or factor |
//! | [`symmetry`](Residuals::symmetry) | `M = Mᵀ` and positive definite | an index swapped in an inertia term |
//! | [`linearity`](Residuals::linearity) | `Y(Θ,Θ̇,Θ̇r,Θ̈r)A = MΘ̈r + CΘ̇r + Y(Θ,Θ̇,0,0)A` | `Θ̇` and `Θ̇r` mixed up, `M` depending on `Θ̇` |
//!
//! Together these are what the stability argument uses: any `C` with `Ṁ − 2C` skew and
//! `CΘ̇` fixed by the energy will do. `tsmc_plant::check_model` adds the comparisons with
//! an independent simulation of the arm (`torque`, `energy`, `dissipation`).
//!
//! Every residual is relative (divided by `1 +` the size of the terms it compares), so
//! one tolerance fits any arm. Derivatives are central differences with step
//! [`STEP`]: truncation `~STEP²·|third derivative|` and rounding `~ε/STEP` put an exact
//! model's residuals near `1e-9` for states of order one; [`TOLERANCE`] = `1e-6` sits
//! far below the effect of any wrong entry (a parameter times a state, relative
//! `≳ 1e-3`).
//!
//! ```
//! use nalgebra::SVector;
//! use tsmc_core::identities::{check, State, TOLERANCE};
//! use tsmc_core::TwoLinkParams;
//! let p = TwoLinkParams::<f64>::section4();
//! let v = |a: f64, b: f64| SVector::<f64, 2>::new(a, b);
//! let state = State { q: v(0.3, -1.2), qd: v(1.1, 0.4), qdd: v(-2.0, 0.7),
//!                     qd_r: v(0.9, -0.3), qdd_r: v(0.2, 1.5) };
//! let r = check(&p.model(), &p.parameters(), &state);
//! r.within(TOLERANCE).expect("the section 4 model is consistent");
//! ```

use nalgebra::{SMatrix, SVector};

use crate::{mass_matrix, ArmModel};

/// The finite-difference step (relative to the state's size).
pub const STEP: f64 = 1e-5;

/// A relative tolerance that an exact model passes and a wrong entry fails (see the
/// module documentation).
pub const TOLERANCE: f64 = 1e-6;

/// One state of the arm and of the reference: `Θ`, `Θ̇`, `Θ̈` (for the power identity)
/// and `Θ̇r`, `Θ̈r` (for the Slotine–Li form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    /// Positions.
    pub q: SVector<f64, N>,
    /// Velocities.
    pub qd: SVector<f64, N>,
    /// Accelerations.
    pub qdd: SVector<f64, N>,
    /// Reference velocities `Θ̇r`.
    pub qd_r: SVector<f64, N>,
    /// Reference accelerations `Θ̈r`.
    pub qdd_r: SVector<f64, N>,
}

/// The relative residual of each identity at one state (zero for an exact model, up to
/// rounding and the finite-difference error).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residuals {
    /// `d(HᵀA)/dt − (YA)ᵀΘ̇ + ΦᵀA`.
    pub power: f64,
    /// `(Ṁ − 2C) + (Ṁ − 2C)ᵀ`, largest entry.
    pub skew: f64,
    /// `M − Mᵀ`, largest entry; infinite when `M` is not positive definite.
    pub symmetry: f64,
    /// `Y(Θ,Θ̇,Θ̇r,Θ̈r)A − MΘ̈r − CΘ̇r − Y(Θ,Θ̇,0,0)A`, largest entry.
    pub linearity: f64,
    /// `YA − (MΘ̈r + CΘ̇r + G + F)` against an independent model of the arm, where one
    /// was given.
    pub torque: Option<f64>,
    /// `HᵀA − E` against an independent model of the arm.
    pub energy: Option<f64>,
    /// `ΦᵀA − FᵀΘ̇` against an independent model of the arm.
    pub dissipation: Option<f64>,
}

/// The identity a model failed, and by how much.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// The field of [`Residuals`] that failed.
    pub identity: &'static str,
    /// Its residual.
    pub residual: f64,
    /// The tolerance it was held to.
    pub tolerance: f64,
}

impl core::fmt::Display for Failure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "identity `{}` fails: relative residual {:e} > {:e}",
            self.identity, self.residual, self.tolerance
        )
    }
}

impl Residuals {
    /// Each residual with its name; the independent comparisons only where present.
    pub fn named(&self) -> [(&'static str, Option<f64>); 7] {
        [
            ("power", Some(self.power)),
            ("skew", Some(self.skew)),
            ("symmetry", Some(self.symmetry)),
            ("linearity", Some(self.linearity)),
            ("torque", self.torque),
            ("energy", self.energy),
            ("dissipation", self.dissipation),
        ]
    }

    /// The largest residual and its name (NaN counts as the largest).
    pub fn worst(&self) -> (&'static str, f64) {
        let mut worst = ("power", self.power);
        for (name, r) in self.named() {
            if let Some(r) = r {
                if r.is_nan() || r > worst.1 {
                    worst = (name, r);
                    if r.is_nan() {
                        break;
                    }
                }
            }
        }
        worst
    }

    /// `Ok` when every residual is within `tolerance`, else the first that is not.
    pub fn within(&self, tolerance: f64) -> Result<(), Failure> {
        for (identity, r) in self.named() {
            if let Some(residual) = r {
                // NaN fails too
                if residual.is_nan() || residual > tolerance {
                    return Err(Failure {
                        identity,
                        residual,
                        tolerance,
                    });
                }
            }
        }
        Ok(())
    }
}

/// `YA` at a state.
fn torque<M: ArmModel<f64, N, Q>, const N: usize, const Q: usize>(
    model: &M,
    a: &SVector<f64, Q>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
    qd_r: &SVector<f64, N>,
    qdd_r: &SVector<f64, N>,
) -> SVector<f64, N> {
    model.torque_regressor(q, qd, qd_r, qdd_r) * a
}

/// The Coriolis matrix the model's `Y` implies: column `j` is
/// `Y(Θ, Θ̇, e_j, 0)A − Y(Θ, Θ̇, 0, 0)A`.
pub fn coriolis<M: ArmModel<f64, N, Q>, const N: usize, const Q: usize>(
    model: &M,
    a: &SVector<f64, Q>,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> SMatrix<f64, N, N> {
    let z = SVector::<f64, N>::zeros();
    crate::bounds::matrix_of(|qd_r| torque(model, a, q, qd, qd_r, &z))
}

/// `1 + ` the largest absolute entry of each argument, summed: the scale a relative
/// residual is taken against.
fn scale<const R: usize, const C: usize>(terms: &[&SMatrix<f64, R, C>]) -> f64 {
    1.0 + terms.iter().map(|t| t.amax()).sum::<f64>()
}

/// The model-only identities at `state` (see the [module documentation](self)).
pub fn check<M: ArmModel<f64, N, Q>, const N: usize, const Q: usize>(
    model: &M,
    a: &SVector<f64, Q>,
    state: &State<N>,
) -> Residuals {
    let State {
        q,
        qd,
        qdd,
        qd_r,
        qdd_r,
    } = state;
    let size = 1.0 + q.amax().max(qd.amax()).max(qdd.amax());
    let h = STEP / size;
    let energy = |q: &SVector<f64, N>, qd: &SVector<f64, N>| model.energy_regressor(q, qd).dot(a);

    // power: dE/dt along (Θ̇, Θ̈) against the model's own torque and friction power
    let e_rate = (energy(&(q + qd * h), &(qd + qdd * h)) - energy(&(q - qd * h), &(qd - qdd * h)))
        / (2.0 * h);
    let tau = torque(model, a, q, qd, qd, qdd);
    let loss = model.dissipation_regressor(q, qd).dot(a);
    let power_terms = tau.component_mul(qd).abs().sum() + loss.abs() + e_rate.abs();
    let power = (e_rate - (tau.dot(qd) - loss)).abs() / (1.0 + power_terms);

    // M and C read off Y; Ṁ by central differences along Θ̇
    let m = mass_matrix(model, q, a);
    let c = coriolis(model, a, q, qd);
    let m_dot =
        (mass_matrix(model, &(q + qd * h), a) - mass_matrix(model, &(q - qd * h), a)) / (2.0 * h);
    let n = m_dot - c * 2.0;
    let skew = (n + n.transpose()).amax() / scale(&[&m_dot, &c, &c]);
    let symmetric = (m - m.transpose()).amax() / scale(&[&m]);
    let symmetry = if m.cholesky().is_some() {
        symmetric
    } else {
        f64::INFINITY
    };

    // Slotine–Li: affine in (Θ̇r, Θ̈r) with the M at rest and the C above
    let z = SVector::<f64, N>::zeros();
    let bias = torque(model, a, q, qd, &z, &z);
    let full = torque(model, a, q, qd, qd_r, qdd_r);
    let (mq, cq) = (m * qdd_r, c * qd_r);
    let linearity = (full - mq - cq - bias).amax() / scale(&[&full, &mq, &cq, &bias]);

    Residuals {
        power,
        skew,
        symmetry,
        linearity,
        torque: None,
        energy: None,
        dissipation: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Planar, PlanarLink, PlanarParams, TwoLink, TwoLinkParams};

    fn state() -> State<2> {
        let v = |a: f64, b: f64| SVector::<f64, 2>::new(a, b);
        State {
            q: v(0.3, -1.2),
            qd: v(1.1, 0.4),
            qdd: v(-2.0, 0.7),
            qd_r: v(0.9, -0.3),
            qdd_r: v(0.2, 1.5),
        }
    }

    /// The section 4 model with one of two printing-style errors: the printed `H`
    /// (kinetic terms twice the energy, correction 2), or the `s2 θ̇1 θ̇r1` Coriolis term
    /// of `y23` with the wrong sign.
    struct Altered {
        model: TwoLink<f64>,
        doubled_h: bool,
        flipped_coriolis: bool,
    }
    impl ArmModel<f64, 2, 7> for Altered {
        fn torque_regressor(
            &self,
            q: &SVector<f64, 2>,
            qd: &SVector<f64, 2>,
            qd_r: &SVector<f64, 2>,
            qdd_r: &SVector<f64, 2>,
        ) -> SMatrix<f64, 2, 7> {
            let mut y = self.model.torque_regressor(q, qd, qd_r, qdd_r);
            if self.flipped_coriolis {
                y[(1, 2)] -= 2.0 * q.y.sin() * qd.x * qd_r.x;
            }
            y
        }
        fn energy_regressor(&self, q: &SVector<f64, 2>, qd: &SVector<f64, 2>) -> SVector<f64, 7> {
            let mut h = self.model.energy_regressor(q, qd);
            if self.doubled_h {
                for x in h.iter_mut().take(3) {
                    *x *= 2.0;
                }
            }
            h
        }
        fn dissipation_regressor(
            &self,
            q: &SVector<f64, 2>,
            qd: &SVector<f64, 2>,
        ) -> SVector<f64, 7> {
            self.model.dissipation_regressor(q, qd)
        }
    }

    #[test]
    fn exact_models_pass() {
        let p = TwoLinkParams::<f64>::section4();
        let r = check(&p.model(), &p.parameters(), &state());
        assert_eq!(r.within(TOLERANCE), Ok(()), "{r:?}");
        // the finite-difference error is far below the tolerance
        assert!(r.worst().1 < 1e-8, "{r:?}");
        let link = PlanarLink {
            mass: 1.0,
            length: 0.5,
            com: 0.2,
            inertia: 0.03,
            friction: 0.1,
        };
        let arm = PlanarParams::<f64, 4> {
            links: [link; 4],
            g: 9.81,
        };
        let v = |s: f64| SVector::<f64, 4>::from_fn(|i, _| (s * (i as f64 + 1.0)).sin());
        let st = State {
            q: v(0.7),
            qd: v(1.3),
            qdd: v(2.9),
            qd_r: v(0.4),
            qdd_r: v(1.9),
        };
        let model: Planar<f64, 4> = arm.model();
        let r = check(&model, &arm.parameters::<12>(), &st);
        assert_eq!(r.within(TOLERANCE), Ok(()), "{r:?}");
    }

    #[test]
    fn wrong_models_fail_the_identity_they_break() {
        let p = TwoLinkParams::<f64>::section4();
        let a = p.parameters();
        let altered = |doubled_h, flipped_coriolis| Altered {
            model: p.model(),
            doubled_h,
            flipped_coriolis,
        };
        let r = check(&altered(true, false), &a, &state());
        assert_eq!(r.within(TOLERANCE).map_err(|f| f.identity), Err("power"));
        let r = check(&altered(false, true), &a, &state());
        assert!(r.skew > 1e-3, "{r:?}");
        assert!(r.within(TOLERANCE).is_err());
    }
}
