//! Time on the wire: whole microseconds of the session clock, converted from seconds
//! once, with a check, instead of `as` casts that saturate silently.

use crate::Error;

/// A time of the session clock, or a span, in whole microseconds (what the wire's
/// `time_us` and the `Hello`'s period carry).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Micros(u64);

impl Micros {
    /// The largest time: 2⁵³ µs (about 285 years), below which every whole microsecond
    /// is an exact `f64` and the conversion back to seconds
    /// ([`tsmc_proto::node::micros_to_seconds`]) is exact to the rounding of one division.
    pub const MAX: Micros = Micros(1 << 53);

    /// `t` seconds, rounded to the nearest microsecond; `None` when `t` is not finite,
    /// is negative, or is beyond [`Micros::MAX`].
    pub fn from_seconds(t: f64) -> Option<Micros> {
        let us = (t * 1e6).round();
        (us.is_finite() && us >= 0.0 && us <= Self::MAX.0 as f64).then_some(Micros(us as u64))
    }

    /// [`Micros::from_seconds`], or an [`Error::Input`] naming `field`.
    pub fn checked(field: &str, t: f64) -> Result<Micros, Error> {
        Self::from_seconds(t).ok_or_else(|| Error::Input {
            field: field.to_owned(),
            message: format!(
                "{t} s given, must be finite, ≥ 0 and at most {} s",
                Self::MAX.0 / 1_000_000
            ),
        })
    }

    /// The count.
    pub fn get(self) -> u64 {
        self.0
    }

    /// Back to seconds, as the node converts them.
    pub fn seconds(self) -> f64 {
        tsmc_proto::node::micros_to_seconds(self.0)
    }

    /// A control period as the `Hello` carries it (a `u32` of µs); `None` unless
    /// `0 < period ≤ 4294 s` (the scenario refuses periods over 1 s).
    pub fn period(period: f64) -> Option<u32> {
        let us = Self::from_seconds(period)?.0;
        (us > 0).then_some(u32::try_from(us).ok()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_refuse_what_does_not_fit() {
        assert_eq!(Micros::from_seconds(1.5e-3), Some(Micros(1500)));
        assert_eq!(Micros::from_seconds(0.0), Some(Micros(0)));
        for bad in [f64::NAN, f64::INFINITY, -1e-3, 1e13] {
            assert_eq!(Micros::from_seconds(bad), None, "{bad}");
        }
        assert_eq!(Micros::checked("t", -1.0).unwrap_err().field(), Some("t"));
        assert_eq!(Micros::period(1e-3), Some(1000));
        assert_eq!(Micros::period(0.0), None);
        assert_eq!(Micros::period(5000.0), None); // beyond u32 µs
                                                  // exact round trip at the largest time
        assert_eq!(
            Micros::from_seconds(Micros::MAX.seconds()),
            Some(Micros::MAX)
        );
    }
}
