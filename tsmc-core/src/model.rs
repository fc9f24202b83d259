//! The arm model: the three regressors the controller needs.

use nalgebra::{SMatrix, SVector};

use crate::Real;

/// The regressors of one control step, evaluated together so that a model can share the
/// trigonometry between them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regressors<T: Real, const N: usize, const Q: usize> {
    /// Torque regressor `Y(Θ, Θ̇, Θ̇r, Θ̈r)`, `N×Q`: `Y·A = M Θ̈r + C Θ̇r + G + F`.
    pub y: SMatrix<T, N, Q>,
    /// Energy regressor `H(Θ, Θ̇)`, length `Q` (zeros at the friction parameters):
    /// `E = Hᵀ A`.
    pub h: SVector<T, Q>,
    /// Dissipation regressor `Φ(Θ, Θ̇)`, length `Q` (zeros at the energy parameters):
    /// the friction power `Fᵀ Θ̇ = Φᵀ A`.
    pub phi: SVector<T, Q>,
}

/// An `N`-joint arm whose dynamics are linear in `Q` parameters (property (ii)), whose
/// energy is linear in them (iii) and whose friction power is too (iv).
///
/// The parameter vector `A` is the same for all three regressors: `A = [B; χ]` in the
/// paper's notation, and each regressor is zero-padded to length `Q` (correction 7), so
/// that the filtered regressor is one vector `W = H + F(Φ − λf H)`.
///
/// Implementations must be pure functions of their arguments. The identities they must
/// satisfy (`Y·A = MΘ̈ + CΘ̇ + G + F`, `d(HᵀA)/dt = TᵀΘ̇ − ΦᵀA`, `Ṁ − 2C` skew) are
/// checked for [`TwoLink`](crate::TwoLink) by the workspace tests.
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use tsmc_core::{ArmModel, Real};
///
/// /// A single pendulum-free rotor: `J θ̈ + v θ̇ = τ`, parameters `A = [J, v]`.
/// struct Rotor;
/// impl<T: Real> ArmModel<T, 1, 2> for Rotor {
///     fn torque_regressor(&self, _q: &SVector<T, 1>, qd: &SVector<T, 1>,
///                         _qd_r: &SVector<T, 1>, qdd_r: &SVector<T, 1>) -> SMatrix<T, 1, 2> {
///         SMatrix::<T, 1, 2>::new(qdd_r.x, qd.x)
///     }
///     fn energy_regressor(&self, _q: &SVector<T, 1>, qd: &SVector<T, 1>) -> SVector<T, 2> {
///         SVector::<T, 2>::new(T::of(0.5) * qd.x * qd.x, T::zero())
///     }
///     fn dissipation_regressor(&self, _q: &SVector<T, 1>, qd: &SVector<T, 1>) -> SVector<T, 2> {
///         SVector::<T, 2>::new(T::zero(), qd.x * qd.x)
///     }
/// }
/// let v = |x: f64| SVector::<f64, 1>::new(x);
/// let y = Rotor.torque_regressor(&v(0.0), &v(2.0), &v(0.0), &v(3.0));
/// assert_eq!(y * SVector::<f64, 2>::new(0.5, 0.1), SVector::<f64, 1>::new(0.5 * 3.0 + 0.1 * 2.0));
/// ```
pub trait ArmModel<T: Real, const N: usize, const Q: usize> {
    /// `Y(Θ, Θ̇, Θ̇r, Θ̈r)`: `Y·A = M(Θ)Θ̈r + C(Θ, Θ̇)Θ̇r + G(Θ) + F(Θ, Θ̇)`.
    fn torque_regressor(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> SMatrix<T, N, Q>;

    /// `H(Θ, Θ̇)`: the arm's energy (kinetic plus potential) is `Hᵀ A`.
    fn energy_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q>;

    /// `Φ(Θ, Θ̇)`: the power lost to friction is `Fᵀ Θ̇ = Φᵀ A`.
    fn dissipation_regressor(&self, q: &SVector<T, N>, qd: &SVector<T, N>) -> SVector<T, Q>;

    /// All three at once. The default calls the three methods; a model overrides it to
    /// share work (trigonometry) between them.
    fn regressors(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
    ) -> Regressors<T, N, Q> {
        Regressors {
            y: self.torque_regressor(q, qd, qd_r, qdd_r),
            h: self.energy_regressor(q, qd),
            phi: self.dissipation_regressor(q, qd),
        }
    }

    /// The three regressors on a selection of the parameters, what a
    /// [`BaseModel`](crate::base::BaseModel) asks of its model: column `j` of each is
    /// column `columns[j]` of the full one, zero where `columns[j] ≥ Q` (an inert slot).
    /// The default forms the full regressors and selects; a model overrides it to write
    /// only the selected columns (the spatial chain does: no full `N × Q` matrix on the
    /// stack, none of its zeroing and copying — 2.5 KB of a seven-joint firmware's
    /// stack). Either way the values are the full regressors' to the bit.
    fn selected_regressors<const QB: usize>(
        &self,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        qd_r: &SVector<T, N>,
        qdd_r: &SVector<T, N>,
        columns: &[usize; QB],
    ) -> Regressors<T, N, QB>
    where
        Self: Sized,
    {
        let full = self.regressors(q, qd, qd_r, qdd_r);
        Regressors {
            y: select_matrix(&full.y, columns),
            h: select_vector(&full.h, columns),
            phi: select_vector(&full.phi, columns),
        }
    }
}

/// Entry `j` is `full[columns[j]]`, zero where `columns[j]` is beyond it (an inert slot).
pub(crate) fn select_vector<T: Real, const Q: usize, const QB: usize>(
    full: &SVector<T, Q>,
    columns: &[usize; QB],
) -> SVector<T, QB> {
    SVector::<T, QB>::from_iterator(
        columns
            .iter()
            .map(|&c| full.get(c).copied().unwrap_or_else(T::zero)),
    )
}

/// Column `j` is `full`'s column `columns[j]`, zero where that is beyond it.
pub(crate) fn select_matrix<T: Real, const N: usize, const Q: usize, const QB: usize>(
    full: &SMatrix<T, N, Q>,
    columns: &[usize; QB],
) -> SMatrix<T, N, QB> {
    let mut out = SMatrix::<T, N, QB>::zeros();
    for (mut col, &c) in out.column_iter_mut().zip(columns.iter()) {
        if c < Q {
            col.copy_from(&full.column(c));
        }
    }
    out
}
