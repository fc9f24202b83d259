//! The computable bounds of Theorem 1 (correction 10).

use nalgebra::{SMatrix, SVector};

use crate::{ArmModel, OddRatio, Real};

/// Time for one joint on the surface `ė = −λ e^p` to go from `e0` to zero:
/// `|e0|^(1−p) / (λ(1−p))`, exact for the surface dynamics. `None` for `p = 1`
/// (the linear surface converges only asymptotically) or `λ ≤ 0`.
///
/// ```
/// use tsmc_core::{sliding_time, OddRatio};
/// let p = OddRatio::new(13, 15)?;
/// let t = sliding_time(0.1_f64, 10.0, p).unwrap();
/// assert!((t - 0.1_f64.powf(2.0 / 15.0) / (10.0 * 2.0 / 15.0)).abs() < 1e-12);
/// # Ok::<(), tsmc_core::Error>(())
/// ```
pub fn sliding_time<T: Real>(e0: T, lambda: T, p: OddRatio) -> Option<T> {
    let one_minus_p = T::one() - p.value::<T>();
    if one_minus_p <= T::zero() || lambda <= T::zero() {
        return None;
    }
    Some(T::m_pow(e0.abs(), one_minus_p) / (lambda * one_minus_p))
}

/// The sliding-phase bound of (25): with `V_s = ½ EᵀE` at the time the surface is
/// reached, `E = 0` after at most `V_s^(1−η_s) / (2^η_s λ_min (1−η_s))`,
/// `η_s = (1+p)/2`. `None` for `p = 1` or `λ_min ≤ 0`.
///
/// ```
/// use nalgebra::SVector;
/// use tsmc_core::{sliding_phase_bound, sliding_time, OddRatio};
/// let p = OddRatio::new(13, 15)?;
/// let e = SVector::<f64, 2>::new(0.1, -0.05);
/// // (25) bounds the slowest joint's exact time
/// assert!(sliding_phase_bound(&e, 10.0, p).unwrap() >= sliding_time(0.1, 10.0, p).unwrap());
/// # Ok::<(), tsmc_core::Error>(())
/// ```
pub fn sliding_phase_bound<T: Real, const N: usize>(
    e: &SVector<T, N>,
    lambda_min: T,
    p: OddRatio,
) -> Option<T> {
    let eta = (T::one() + p.value::<T>()) * T::of(0.5);
    let one_minus = T::one() - eta;
    if one_minus <= T::zero() || lambda_min <= T::zero() {
        return None;
    }
    let vs = e.dot(e) * T::of(0.5);
    Some(T::m_pow(vs, one_minus) / (T::m_pow(T::of(2.0), eta) * lambda_min * one_minus))
}

/// The reaching-time bound (21) in the case it can be evaluated (correction 10): exact
/// parameters (`Ã = 0`, so `V = V1 = ½ SᵀMS`) and `α_m = α1 = k_min (2/m̄)^η`,
/// `η = (1+r)/2`: `t_r ≤ V(0)^(1−η) / (α1 (1−η))`. `None` for `r = 1` or bad inputs.
///
/// ```
/// use tsmc_core::{reaching_time_bound, OddRatio};
/// let r = OddRatio::new(9, 11)?;
/// let t = reaching_time_bound(0.01_f64, 1.5, 2.893, r).unwrap();
/// assert!(t > 0.0 && t.is_finite());
/// # Ok::<(), tsmc_core::Error>(())
/// ```
pub fn reaching_time_bound<T: Real>(v0: T, k_min: T, m_bar: T, r: OddRatio) -> Option<T> {
    let eta = (T::one() + r.value::<T>()) * T::of(0.5);
    let one_minus = T::one() - eta;
    if one_minus <= T::zero() || k_min <= T::zero() || m_bar <= T::zero() || v0 < T::zero() {
        return None;
    }
    let alpha1 = k_min * T::m_pow(T::of(2.0) / m_bar, eta);
    Some(T::m_pow(v0, one_minus) / (alpha1 * one_minus))
}

/// The mass matrix `M(Θ)` of a model, recovered from its regressor and parameters:
/// column `j` is `Y(Θ, 0, 0, e_j)·A − Y(Θ, 0, 0, 0)·A` (gravity cancels; friction and
/// Coriolis vanish at rest). Used for `m̄` and for `V = ½ SᵀMS`.
///
/// ```
/// use nalgebra::Vector2;
/// use tsmc_core::{mass_matrix, TwoLinkParams};
/// let arm = TwoLinkParams::<f64>::section4();
/// let m = mass_matrix(&arm.model(), &Vector2::new(0.0, 0.0), &arm.parameters());
/// assert!((m[(0, 0)] - (2.028 + 2.0 * 0.36)).abs() < 1e-12); // d11 = a1 + 2 a3 cos θ2
/// ```
pub fn mass_matrix<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize>(
    model: &M,
    q: &SVector<T, N>,
    a: &SVector<T, Q>,
) -> SMatrix<T, N, N> {
    let z = SVector::<T, N>::zeros();
    matrix_of(|qdd_r| model.torque_regressor(q, &z, &z, qdd_r) * a)
}

/// The matrix of an affine map `x ↦ Bx + b` of `N`-vectors: column `j` is
/// `f(e_j) − f(0)`. Reads `M` (and `C`) off a regressor, which is affine in `Θ̈r`
/// (and `Θ̇r`).
pub(crate) fn matrix_of<T: Real, const N: usize>(
    f: impl Fn(&SVector<T, N>) -> SVector<T, N>,
) -> SMatrix<T, N, N> {
    let bias = f(&SVector::zeros());
    let mut m = SMatrix::<T, N, N>::zeros();
    for (j, mut col) in m.column_iter_mut().enumerate() {
        let mut unit = SVector::<T, N>::zeros();
        if let Some(u) = unit.get_mut(j) {
            *u = T::one();
        }
        col.copy_from(&(f(&unit) - bias));
    }
    m
}
