//! A model on its base parameters: the columns of another model's regressors that
//! motion identifies, so that the controller estimates fewer parameters.
//!
//! A spatial arm's ten parameters a body are not all identifiable: some enter the
//! dynamics only in combinations, some not at all (the mass of the first body of an arm
//! whose first axis is vertical). Numerically (Gautier, "Numerical calculation of the
//! base inertial parameters of robots", ICRA 1990), the columns of the stacked regressor
//! `W` split into independent ones and dependent ones with `W_dep = W_ind β`, so that
//!
//! ```text
//! Y A = Y_ind (A_ind + β A_dep) = Y_b A_b
//! ```
//!
//! at every state: the base regressor `Y_b` is a *selection* of `Y`'s columns, and the
//! base parameters `A_b = A_ind + β A_dep` are what the controller estimates. The host
//! finds the independent columns and `β` (the repository's `tsmc_hil::dynamic::BaseSet`);
//! this crate needs only the selection, [`BaseModel`].
//!
//! The energy and friction-power regressors take the same selection. Two parameter
//! vectors with the same `Y` at every state have the same `M(q)` and `G(q)`, so the
//! same kinetic energy and a potential energy that differs by a constant: `H_b A_b = HᵀA
//! + c`. The controller's `W` filter starts at `−H(0)` ([`Controller`](crate::Controller)),
//! which cancels a constant in `H` exactly (`W = H + z`, and `z` stays at `−c` for a
//! constant input), so `W_bᵀ A_b = Wᵀ A` and the composite law is unchanged. Friction
//! columns are never dependent (no rigid-body column is a multiple of `q̇` or `sgn q̇`).
//!
//! A build for firmware fixes the size `QB` at compile time; an arm with fewer base
//! parameters than `QB` leaves the remaining slots *inert*: their columns are zero, so
//! their estimates never move from `Â(0)`. One build then takes every arm of its shape.
//!
//! ```
//! use nalgebra::{SMatrix, SVector};
//! use tsmc_core::base::BaseModel;
//! use tsmc_core::{ArmModel, Real};
//!
//! /// A rotor whose inertia is given twice, `J₁ + J₂` (so column 1 is column 0 again),
//! /// with viscous friction `v`: `A = [J₁, J₂, v]`.
//! struct Rotor;
//! impl<T: Real> ArmModel<T, 1, 3> for Rotor {
//!     fn torque_regressor(&self, _q: &SVector<T, 1>, qd: &SVector<T, 1>,
//!                         _qd_r: &SVector<T, 1>, qdd_r: &SVector<T, 1>) -> SMatrix<T, 1, 3> {
//!         SMatrix::<T, 1, 3>::new(qdd_r.x, qdd_r.x, qd.x)
//!     }
//!     fn energy_regressor(&self, _q: &SVector<T, 1>, qd: &SVector<T, 1>) -> SVector<T, 3> {
//!         let k = T::of(0.5) * qd.x * qd.x;
//!         SVector::<T, 3>::new(k, k, T::zero())
//!     }
//!     fn dissipation_regressor(&self, _q: &SVector<T, 1>, qd: &SVector<T, 1>) -> SVector<T, 3> {
//!         SVector::<T, 3>::new(T::zero(), T::zero(), qd.x * qd.x)
//!     }
//! }
//! // base set: J₁ (standing for J₁ + J₂) and v, in a build of three slots (one inert)
//! let base = BaseModel::<Rotor, 3, 3>::new(Rotor, &[0, 2])?;
//! let v = |x: f64| SVector::<f64, 1>::new(x);
//! let (a, a_b) = (SVector::<f64, 3>::new(0.2, 0.3, 0.1), SVector::<f64, 3>::new(0.5, 0.1, 0.0));
//! let (y, y_b) = (Rotor.torque_regressor(&v(0.0), &v(2.0), &v(0.0), &v(3.0)),
//!                 base.torque_regressor(&v(0.0), &v(2.0), &v(0.0), &v(3.0)));
//! assert_eq!(y * a, y_b * a_b);
//! assert_eq!(y_b[(0, 2)], 0.0); // the inert slot
//! assert_eq!(base.columns(), &[0, 2]);
//! # Ok::<(), tsmc_core::Error>(())
//! ```

use nalgebra::{SMatrix, SVector};

use crate::model::{select_matrix, select_vector};
use crate::{ArmModel, Error, Real, Regressors};

/// `model`'s regressors restricted to the base parameters: column `j < used` of each is
/// column `columns[j]` of the full one, the others are zero (inert slots). `QF` is the
/// full model's parameter count, `QB` this model's (at most `QF`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseModel<M, const QF: usize, const QB: usize> {
    model: M,
    columns: [usize; QB],
    used: usize,
}

impl<M, const QF: usize, const QB: usize> BaseModel<M, QF, QB> {
    /// `model` on the parameters `columns` (indices into its `QF`, strictly increasing,
    /// at most `QB` of them; the slots beyond them are inert).
    ///
    /// Refused with [`Error::InvalidConfig`] (field `base.columns`): more than `QB`
    /// columns, or an index not below `QF` or not above the one before it.
    pub fn new(model: M, columns: &[usize]) -> Result<Self, Error> {
        const { assert!(QB <= QF, "a base set has at most the full set's parameters") };
        if columns.len() > QB {
            return Err(Error::InvalidConfig {
                field: "base.columns",
                index: None,
                expected: "at most as many entries as the build's base parameters (QB)",
            });
        }
        let mut slots = [QF; QB];
        let mut previous: Option<usize> = None;
        for (i, (slot, &c)) in slots.iter_mut().zip(columns).enumerate() {
            if c >= QF || previous.is_some_and(|p| c <= p) {
                return Err(Error::InvalidConfig {
                    field: "base.columns",
                    index: Some(i),
                    expected: "below the full set's size (QF) and above the entry before it",
                });
            }
            *slot = c;
            previous = Some(c);
        }
        Ok(BaseModel {
            model,
            columns: slots,
            used: columns.len(),
        })
    }

    /// The full model.
    pub fn full(&self) -> &M {
        &self.model
    }

    /// The selected columns (the base parameters' indices in the full set), without the
    /// inert slots.
    pub fn columns(&self) -> &[usize] {
        self.columns.get(..self.used).unwrap_or(&[])
    }

    /// How many slots carry a base parameter (the rest are inert).
    pub fn used(&self) -> usize {
        self.used
    }

    /// The selection of a full-length vector: entry `j` is `full[columns[j]]`, zero in
    /// the inert slots (a full-set regressor row, or `A` itself for its independent part).
    pub fn select<T: Real>(&self, full: &SVector<T, QF>) -> SVector<T, QB> {
        select_vector(full, &self.columns)
    }
}

impl<T: Real, M: ArmModel<T, N, QF>, const N: usize, const QF: usize, const QB: usize>
    ArmModel<T, N, QB> for BaseModel<M, QF, QB>
{
    fn torque_regressor(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> SMatrix<T, N, QB> {
        select_matrix(
            &self.model.torque_regressor(q, qd, qd_r, qdd_r),
            &self.columns,
        )
    }

    fn energy_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, QB> {
        self.select(&self.model.energy_regressor(q, qd))
    }

    fn dissipation_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, QB> {
        self.select(&self.model.dissipation_regressor(q, qd))
    }

    fn regressors(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> Regressors<T, N, QB> {
        self.model
            .selected_regressors(q, qd, qd_r, qdd_r, &self.columns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Config, Controller, Measurement, ReferencePoint, TwoLinkParams};

    #[test]
    fn bad_selections_are_refused_naming_the_entry() {
        let arm = TwoLinkParams::<f64>::section4().model();
        let err = |c: &[usize]| BaseModel::<_, 7, 4>::new(arm, c).err();
        assert_eq!(
            err(&[0, 1, 2, 3, 4]),
            Some(Error::InvalidConfig {
                field: "base.columns",
                index: None,
                expected: "at most as many entries as the build's base parameters (QB)",
            })
        );
        for (bad, at) in [(&[0usize, 7][..], 1), (&[3, 3], 1), (&[4, 2], 1), (&[9], 0)] {
            assert!(
                matches!(err(bad), Some(Error::InvalidConfig { index: Some(i), .. }) if i == at),
                "{bad:?}"
            );
        }
        assert!(err(&[]).is_none() && err(&[0, 6]).is_none());
    }

    /// Every column of the two-link model is independent: the base model on all seven
    /// columns is the model itself, bit for bit, and a controller on it steps exactly as
    /// one on the model (the selection adds no arithmetic).
    #[test]
    fn the_whole_selection_is_the_model_bit_for_bit() {
        let arm = TwoLinkParams::<f64>::section4().model();
        let base = BaseModel::<_, 7, 7>::new(arm, &[0, 1, 2, 3, 4, 5, 6]).unwrap();
        let mut a = Controller::new(arm, Config::paper()).unwrap();
        let mut b = Controller::new(base, Config::paper()).unwrap();
        for k in 0..50 {
            let t = k as f64 * 1e-3;
            let m = Measurement {
                q: SVector::from([0.1 * t.sin(), -0.2]),
                qd: SVector::from([0.3, 0.1 * t.cos()]),
            };
            let r = ReferencePoint {
                q: SVector::from([t.sin(), 0.5]),
                qd: SVector::from([t.cos(), 0.0]),
                qdd: SVector::from([-t.sin(), 0.0]),
            };
            assert_eq!(a.step(&m, &r, 1e-3).unwrap(), b.step(&m, &r, 1e-3).unwrap());
        }
    }

    /// Inert slots: zero columns in all three regressors, wherever the selection leaves
    /// them, and the selected ones are the model's columns.
    #[test]
    fn inert_slots_are_zero_and_the_rest_are_the_models_columns() {
        let arm = TwoLinkParams::<f64>::section4().model();
        let base = BaseModel::<_, 7, 5>::new(arm, &[1, 4, 6]).unwrap();
        let v = |a: f64, b: f64| SVector::<f64, 2>::new(a, b);
        let (q, qd, qdr, qddr) = (v(0.3, -1.1), v(0.7, 0.2), v(-0.4, 0.9), v(1.3, -0.6));
        let full = arm.regressors(&q, &qd, &qdr, &qddr);
        let sel = base.regressors(&q, &qd, &qdr, &qddr);
        for (j, &c) in [1usize, 4, 6].iter().enumerate() {
            assert_eq!(sel.y.column(j), full.y.column(c));
            assert_eq!((sel.h[j], sel.phi[j]), (full.h[c], full.phi[c]));
        }
        for j in 3..5 {
            assert!(sel.y.column(j).iter().all(|x| *x == 0.0));
            assert_eq!((sel.h[j], sel.phi[j]), (0.0, 0.0));
        }
        assert_eq!(base.used(), 3);
    }
}
