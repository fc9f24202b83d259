//! The arm's geometry on the wire: what of a controller's model is known rather than
//! adapted, so that one firmware build serves every arm of its model's shape.
//!
//! The two-link model (28) knows only gravity (its seven parameters absorb the link
//! lengths); the planar chain knows gravity and its link lengths. The host sends the
//! [`Geometry`] of its own `f32` model after the handshake, and the node's controller
//! takes it bit for bit, so that a firmware runs exactly the model the host's `f32`
//! simulation runs.
//!
//! ```
//! use tsmc_core::Planar;
//! use tsmc_proto::WireModel;
//! let arm = Planar { lengths: [0.6f32, 0.5, 0.3], g: 9.81 };
//! let built_in = Planar { lengths: [f32::NAN; 3], g: f32::NAN };
//! assert_eq!(built_in.with_geometry(&arm.geometry().unwrap()), Some(arm));
//! let mut bad = arm.geometry().unwrap();
//! bad.lengths[1] = -0.5;
//! assert_eq!(built_in.with_geometry(&bad), None); // a length must be finite and positive
//! ```

use tsmc_core::{Planar, Real, TwoLink};

use crate::message::Geometry;

/// A model whose known constants travel in a [`Geometry`] message.
///
/// Both methods have defaults for a model that carries nothing over the wire (a model
/// of a user's own arm, whose constants are compiled in): it sends no Geometry and
/// refuses one. `impl WireModel<N> for MyModel {}` is all such a model needs.
///
/// ```
/// use tsmc_proto::{Geometry, WireModel};
/// #[derive(Clone)]
/// struct MyArm;
/// impl WireModel<1> for MyArm {}
/// assert!(MyArm.geometry().is_none());
/// assert!(MyArm.with_geometry(&Geometry { g: 9.81, lengths: [1.0] }).is_none());
/// ```
pub trait WireModel<const N: usize>: Sized {
    /// This model's constants as the wire carries them (`f32`), or `None` if it has
    /// none to send.
    fn geometry(&self) -> Option<Geometry<N>> {
        None
    }

    /// The model of this shape with the constants of `g`, or `None` if they break its
    /// rules (gravity finite, non-negative and at most [`MAX_GRAVITY`]; planar lengths
    /// finite, positive and at most [`MAX_LENGTH`]; the two-link model's lengths zero,
    /// as it has none) or it takes none.
    fn with_geometry(&self, g: &Geometry<N>) -> Option<Self> {
        let _ = g;
        None
    }
}

/// The largest gravity a Geometry may carry (m/s²): a hundred times the Earth's,
/// beyond any arm's, and the scenario key `arm.g`'s bound. Bounded so that a finite but
/// absurd value is refused at its frame, not accepted and then every step refused.
pub const MAX_GRAVITY: f32 = 1e3;

/// The longest planar link a Geometry may carry (m); the scenario key
/// `arm.links.length`'s bound. With it and the input limit (10⁶) the regressor's
/// entries stay far inside `f32`'s range.
pub const MAX_LENGTH: f32 = 1e3;

/// Gravity the node accepts: finite, non-negative (`0` for an arm in a horizontal
/// plane) and at most [`MAX_GRAVITY`].
fn gravity_ok(g: f32) -> bool {
    g.is_finite() && (0.0..=MAX_GRAVITY).contains(&g)
}

/// `x` in the wire's `f32` (the host's side; on an `f32` node this is the identity).
fn wire<T: Real>(x: T) -> f32 {
    x.to_f64() as f32
}

impl<T: Real> WireModel<2> for TwoLink<T> {
    fn geometry(&self) -> Option<Geometry<2>> {
        Some(Geometry {
            g: wire(self.g),
            lengths: [0.0; 2],
        })
    }

    fn with_geometry(&self, g: &Geometry<2>) -> Option<Self> {
        (gravity_ok(g.g) && g.lengths.iter().all(|&l| l == 0.0)).then(|| TwoLink {
            g: T::of(f64::from(g.g)),
        })
    }
}

impl<T: Real, const N: usize> WireModel<N> for Planar<T, N> {
    fn geometry(&self) -> Option<Geometry<N>> {
        Some(Geometry {
            g: wire(self.g),
            lengths: self.lengths.map(wire),
        })
    }

    fn with_geometry(&self, g: &Geometry<N>) -> Option<Self> {
        let length_ok = |l: f32| l.is_finite() && l > 0.0 && l <= MAX_LENGTH;
        (gravity_ok(g.g) && g.lengths.iter().all(|&l| length_ok(l))).then(|| Planar {
            lengths: g.lengths.map(|l| T::of(f64::from(l))),
            g: T::of(f64::from(g.g)),
        })
    }
}

/// A spatial chain's geometry is compiled into the node or set up by the host in the
/// process (the emulated link): it sends none and takes none over the wire yet (a
/// spatial Geometry frame is future work, with the spatial firmware builds).
impl<T: Real, const N: usize> WireModel<N> for tsmc_core::Spatial<T, N> {}

/// A model on its base parameters sends what its full model sends: none yet for the
/// spatial chains it is used with.
impl<M, const N: usize, const QF: usize, const QB: usize> WireModel<N>
    for tsmc_core::base::BaseModel<M, QF, QB>
{
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_survives_its_own_geometry_bit_for_bit() {
        let two = TwoLink { g: 9.81f32 };
        assert_eq!(
            TwoLink { g: 0.0f32 }.with_geometry(&two.geometry().unwrap()),
            Some(two)
        );
        let planar = Planar {
            lengths: [1.0f32, 0.7, 0.123_456_79, 2.5e-3, 3.0, 0.25],
            g: 0.0,
        };
        assert_eq!(
            planar.with_geometry(&planar.geometry().unwrap()),
            Some(planar)
        );
        // an f64 model takes the wire's f32 values exactly
        let p64: Planar<f64, 2> = Planar {
            lengths: [0.0; 2],
            g: 0.0,
        }
        .with_geometry(&Geometry {
            g: 9.81,
            lengths: [0.1, 0.7],
        })
        .unwrap();
        assert_eq!(p64.lengths, [f64::from(0.1f32), f64::from(0.7f32)]);
    }

    #[test]
    fn every_rule_is_enforced() {
        let base = Planar {
            lengths: [1.0f32, 1.0],
            g: 9.81,
        };
        let ok = base.geometry().unwrap();
        // the bounds themselves are accepted, the next f32 above them is not
        let mut edge = ok;
        edge.g = MAX_GRAVITY;
        edge.lengths = [MAX_LENGTH; 2];
        assert!(base.with_geometry(&edge).is_some());
        let above = |x: f32| f32::from_bits(x.to_bits() + 1);
        for bad_len in [
            0.0,
            -1.0,
            f32::NAN,
            f32::INFINITY,
            -0.0,
            above(MAX_LENGTH),
            3e38,
        ] {
            for i in 0..2 {
                let mut g = ok;
                g.lengths[i] = bad_len;
                assert_eq!(base.with_geometry(&g), None, "length {bad_len} at {i}");
            }
        }
        for bad_g in [
            -9.81,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            above(MAX_GRAVITY),
            3e38,
        ] {
            let mut g = ok;
            g.g = bad_g;
            assert_eq!(base.with_geometry(&g), None, "g {bad_g}");
            let two = TwoLink { g: 9.81f32 };
            assert_eq!(
                two.with_geometry(&Geometry {
                    g: bad_g,
                    lengths: [0.0; 2]
                }),
                None
            );
        }
        // the two-link model has no lengths to take
        let two = TwoLink { g: 9.81f32 };
        assert_eq!(
            two.with_geometry(&Geometry {
                g: 9.81,
                lengths: [1.0, 0.0]
            }),
            None
        );
        assert_eq!(
            two.with_geometry(&Geometry {
                g: 9.81,
                lengths: [0.0, 0.7]
            }),
            None
        );
        assert_eq!(
            two.with_geometry(&Geometry {
                g: 0.0,
                lengths: [0.0; 2]
            }),
            Some(TwoLink { g: 0.0 })
        );
    }
}
