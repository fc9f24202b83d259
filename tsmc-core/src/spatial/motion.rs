//! Spatial (6-D) motion and force vectors, Featherstone's Plücker form: angular part
//! first. A [`Motion`] is `[ω; v]` (angular velocity, and the velocity of the body-fixed
//! point at the frame's origin); a [`Force`] is `[n; f]` (moment about the origin, and
//! force). Their pairing `Motion · Force` is power, the same in every frame.

use nalgebra::Vector3;

use super::vec3 as v3;
use crate::Real;

/// A spatial motion vector `[ω; v]` (velocity, acceleration, a joint's motion axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion<T: Real> {
    /// Angular part `ω`.
    pub ang: Vector3<T>,
    /// Linear part `v`, at the frame's origin.
    pub lin: Vector3<T>,
}

/// A spatial force vector `[n; f]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force<T: Real> {
    /// Moment `n` about the frame's origin.
    pub ang: Vector3<T>,
    /// Force `f`.
    pub lin: Vector3<T>,
}

impl<T: Real> Motion<T> {
    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Motion {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }

    /// `self × m` (Featherstone's `crm`): `[ω × ω_m; ω × v_m + v × ω_m]`.
    #[inline]
    pub fn cross(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            ang: v3::cross(&self.ang, &m.ang),
            lin: v3::add(&v3::cross(&self.ang, &m.lin), &v3::cross(&self.lin, &m.ang)),
        }
    }

    /// `self ×* f` (Featherstone's `crf`): `[ω × n + v × f; ω × f]`.
    #[inline]
    pub fn cross_force(&self, f: &Force<T>) -> Force<T> {
        Force {
            ang: v3::add(&v3::cross(&self.ang, &f.ang), &v3::cross(&self.lin, &f.lin)),
            lin: v3::cross(&self.ang, &f.lin),
        }
    }

    /// The power `ωᵀ n + vᵀ f` of a force along this motion.
    #[inline]
    pub fn dot(&self, f: &Force<T>) -> T {
        v3::dot(&self.ang, &f.ang) + v3::dot(&self.lin, &f.lin)
    }

    /// `self · s` (a scalar multiple).
    #[inline]
    pub fn scale(&self, s: T) -> Motion<T> {
        Motion {
            ang: v3::scale(&self.ang, s),
            lin: v3::scale(&self.lin, s),
        }
    }

    /// `self + m`.
    #[inline]
    pub fn add(&self, m: &Motion<T>) -> Motion<T> {
        Motion {
            ang: v3::add(&self.ang, &m.ang),
            lin: v3::add(&self.lin, &m.lin),
        }
    }
}

impl<T: Real> Force<T> {
    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Force {
            ang: Vector3::zeros(),
            lin: Vector3::zeros(),
        }
    }

    /// `self + f`.
    #[inline]
    pub fn add(&self, f: &Force<T>) -> Force<T> {
        Force {
            ang: v3::add(&self.ang, &f.ang),
            lin: v3::add(&self.lin, &f.lin),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(a: [f64; 6]) -> Motion<f64> {
        Motion {
            ang: Vector3::new(a[0], a[1], a[2]),
            lin: Vector3::new(a[3], a[4], a[5]),
        }
    }

    /// `(x × y) · f = −y · (x ×* f)`: `crf` is minus the transpose of `crm`, the duality
    /// every Newton–Euler pass relies on.
    #[test]
    fn crf_is_minus_crm_transposed() {
        let x = m([0.3, -1.2, 0.7, 2.0, 0.1, -0.4]);
        let y = m([1.1, 0.5, -0.9, -0.3, 0.8, 1.7]);
        let f = Force {
            ang: Vector3::new(0.2, -0.6, 1.3),
            lin: Vector3::new(-1.0, 0.4, 0.25),
        };
        let lhs = x.cross(&y).dot(&f);
        let rhs = -y.dot(&x.cross_force(&f));
        // a handful of products of order one: a few ulps
        assert!((lhs - rhs).abs() < 1e-14, "{lhs} {rhs}");
        assert_eq!(x.cross(&x), Motion::zero());
    }
}
