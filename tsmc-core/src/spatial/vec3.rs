//! Three-vector and 3×3 arithmetic written out entry by entry, each function the same
//! IEEE operations in the same order as the nalgebra expression it replaces (so the same
//! bits, tested against nalgebra below), without nalgebra's generic strided loops.
//!
//! Why by hand: the spatial chain's recursion is made of hundreds of these small
//! products a step, and on the Cortex-M4 at opt-level "s" (what keeps a seven-joint
//! build within 64 KiB of flash) nalgebra's generic `gemv` and component-wise loops are
//! not unrolled: a motion transform took about 380 instructions (measured, the Panda's
//! step under QEMU), written out it takes about 40. On the host the optimiser unrolls
//! both alike.

use nalgebra::{Matrix3, Vector3};

use crate::Real;

/// `a + b` (nalgebra's `a + b`).
#[inline(always)]
pub(crate) fn add<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(a.x + b.x, a.y + b.y, a.z + b.z)
}

/// `a − b` (nalgebra's `a - b`).
#[inline(always)]
pub(crate) fn sub<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(a.x - b.x, a.y - b.y, a.z - b.z)
}

/// `a · s` (nalgebra's `a * s`).
#[inline(always)]
pub(crate) fn scale<T: Real>(a: &Vector3<T>, s: T) -> Vector3<T> {
    Vector3::new(a.x * s, a.y * s, a.z * s)
}

/// `a × b` (nalgebra's `a.cross(&b)`).
#[inline(always)]
pub(crate) fn cross<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// `a · b` (nalgebra's `a.dot(&b)`: `(a₀b₀ + a₁b₁) + a₂b₂`).
#[inline(always)]
pub(crate) fn dot<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> T {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// `R v` (nalgebra's `r * v`, a `gemv`: column by column, `((R₀v₀ + R₁v₁) + R₂v₂)`).
#[inline(always)]
pub(crate) fn mul<T: Real>(r: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        r.m11 * v.x + r.m12 * v.y + r.m13 * v.z,
        r.m21 * v.x + r.m22 * v.y + r.m23 * v.z,
        r.m31 * v.x + r.m32 * v.y + r.m33 * v.z,
    )
}

/// `Rᵀ v` (nalgebra's `r.transpose() * v`).
#[inline(always)]
pub(crate) fn mul_transposed<T: Real>(r: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        r.m11 * v.x + r.m21 * v.y + r.m31 * v.z,
        r.m12 * v.x + r.m22 * v.y + r.m32 * v.z,
        r.m13 * v.x + r.m23 * v.y + r.m33 * v.z,
    )
}

/// `A B` (nalgebra's `a * b`: each column of `B` through [`mul`]).
#[inline]
pub(crate) fn mat_mul<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let c0 = mul(a, &Vector3::new(b.m11, b.m21, b.m31));
    let c1 = mul(a, &Vector3::new(b.m12, b.m22, b.m32));
    let c2 = mul(a, &Vector3::new(b.m13, b.m23, b.m33));
    Matrix3::from_columns(&[c0, c1, c2])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every function against the nalgebra expression it replaces, bit for bit, over
    /// values of every sign and of magnitudes 1e-3 to 1e3 (so that the order of the
    /// additions shows in the last bits: a different order differs there in most
    /// cases), in `f32` and `f64`.
    fn same_bits<T: Real>(draw: &mut impl FnMut() -> T) {
        for _ in 0..2000 {
            let v = |d: &mut dyn FnMut() -> T| Vector3::new(d(), d(), d());
            let (a, b) = (v(draw), v(draw));
            let s = draw();
            let r = Matrix3::from_fn(|_, _| draw());
            let q = Matrix3::from_fn(|_, _| draw());
            let bits = |x: &Vector3<T>| x.map(|e| e.to_f64().to_bits());
            assert_eq!(bits(&add(&a, &b)), bits(&(a + b)));
            assert_eq!(bits(&sub(&a, &b)), bits(&(a - b)));
            assert_eq!(bits(&scale(&a, s)), bits(&(a * s)));
            assert_eq!(bits(&cross(&a, &b)), bits(&a.cross(&b)));
            assert_eq!(dot(&a, &b).to_f64().to_bits(), a.dot(&b).to_f64().to_bits());
            // and a vector with itself is nalgebra's squared norm
            let n2 = a.norm_squared().to_f64().to_bits();
            assert_eq!(dot(&a, &a).to_f64().to_bits(), n2);
            assert_eq!(bits(&mul(&r, &a)), bits(&(r * a)));
            assert_eq!(bits(&mul_transposed(&r, &a)), bits(&(r.transpose() * a)));
            let (mine, theirs) = (mat_mul(&r, &q), r * q);
            assert_eq!(
                mine.map(|e| e.to_f64().to_bits()),
                theirs.map(|e| e.to_f64().to_bits())
            );
        }
    }

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (x >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
            let sign = if x & 1 == 0 { 1.0 } else { -1.0 };
            sign * 10f64.powf(6.0 * u - 3.0)
        }
    }

    #[test]
    fn the_same_bits_as_nalgebra_in_f64() {
        let mut d = lcg(1);
        same_bits::<f64>(&mut d);
    }

    #[test]
    fn the_same_bits_as_nalgebra_in_f32() {
        let mut d = lcg(2);
        let mut d32 = move || d() as f32;
        same_bits::<f32>(&mut d32);
    }
}
