//! Gains, options beyond the paper, and their validation.

use nalgebra::SVector;

use crate::{Error, OddRatio, Real, TwoLinkParams};

/// The gains of the control law (5) and the adaptation law (8).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gains<T: Real, const N: usize, const Q: usize> {
    /// `Λ = diag(lambda)`, the surface slope; each entry `> 0`.
    pub lambda: SVector<T, N>,
    /// `K = diag(k)`, the gain of the `K S^r` term; each entry `> 0`.
    pub k: SVector<T, N>,
    /// `P = diag(rho)`, the switching gain (the disturbance bound); each entry `≥ 0`.
    pub rho: SVector<T, N>,
    /// `Γ = diag(adaptation)`, the adaptation gain; each entry `≥ 0` (the paper asks
    /// `> 0`; zero entries freeze those parameters, as the no-adaptation baseline does).
    pub adaptation: SVector<T, Q>,
    /// `γ`, the weight of the prediction error in (8); `≥ 0` (`0`: tracking-error
    /// adaptation only).
    pub gamma: T,
    /// `λf`, the cut-off of the power and regressor filters (rad/s); `> 0`.
    pub lambda_f: T,
    /// Surface exponent `p` of (6); must exceed 1/2 ([`OddRatio::ONE`] gives the
    /// linear surface).
    pub p: OddRatio,
    /// Exponent `r` of `K S^r` and of `e_f^r`.
    pub r: OddRatio,
}

/// A box `lower ≤ Â ≤ upper` the estimates are projected onto.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ParamBox<T: Real, const Q: usize> {
    /// Lower bounds.
    pub lower: SVector<T, Q>,
    /// Upper bounds.
    pub upper: SVector<T, Q>,
}

/// The largest magnitude of a measurement or reference value that [`Options::paper`]
/// accepts ([`Options::input_limit`]): 1e6, so that the squared velocities in `Y` stay
/// at 1e12, far inside `f32`. Hosts that bound their inputs by the controller's rule
/// use this constant rather than a copy of it.
pub const INPUT_LIMIT: f64 = 1e6;

/// Options beyond the paper. [`Options::paper`] turns every one off.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Options<T: Real, const N: usize, const Q: usize> {
    /// Replace `sgn(s_i)` by `sat(s_i/φ_i)` with these widths `φ_i > 0`.
    pub boundary_layer: Option<SVector<T, N>>,
    /// Project `Â` onto this box after every update (correction 9).
    pub projection: Option<ParamBox<T, Q>>,
    /// Saturate `|τ_i| ≤ limit_i`; the adaptation is frozen on a step whose torque was
    /// limited (so that `Â` does not wind up on an error the torque could not correct).
    pub torque_limit: Option<SVector<T, N>>,
    /// Floor `ε > 0` (rad) on `|e_i|` in `|e_i|^(p−1)` (correction 8). The paper's law
    /// is undefined at `e_i = 0`; any floor keeps the output finite, but the floor must
    /// not be below the resolution of `e`, or the factor jumps from `|e|^(p−1)` at the
    /// smallest nonzero `|e|` to `ε^(p−1)` when `e` rounds to zero. (In `f32`, `e` is
    /// `0` or at least one ulp of `Θ`, ~1e-7 rad; a floor at the smallest normal number
    /// would make that jump 1.2e5 and the torque spike by hundreds of N m.)
    pub error_floor: T,
    /// Inputs (positions, velocities, reference values and accelerations) larger than
    /// this in magnitude are rejected as absurd, like non-finite ones. The paper preset
    /// uses 1e6 (rad, rad/s, rad/s²): no arm is there, and the law's arithmetic stays far
    /// from overflow below it, in f32 too.
    pub input_limit: T,
    /// Steps longer than this (s) are rejected: after such a gap the filters and the
    /// Euler step of `Â` are meaningless. The paper preset uses 1 s; `restart` the
    /// controller after a longer pause.
    pub max_dt: T,
    /// Every estimate is kept within `|Â_i| ≤ estimate_limit` after each update, a
    /// safeguard that no run of the paper's arm comes near (its parameters are of
    /// order 1; the paper preset uses 1e6). Without it one accepted but absurd step
    /// (a velocity of 1e4 rad/s, say) drives `Â` so far that the products of the
    /// ordinary steps after it overflow `f32`, and every later step is refused; with it,
    /// every product of the law stays below about 1e30 for inputs within
    /// [`input_limit`](Self::input_limit) (1e6 inputs, squared velocities 1e12 in `Y`,
    /// times `Â` at 1e6), well inside `f32`'s 3.4e38, and ordinary steps succeed at
    /// once after such a step (tested for every input up to the limit).
    pub estimate_limit: T,
}

impl<T: Real, const N: usize, const Q: usize> Options<T, N, Q> {
    /// Everything off, and the guard's floor at `ε = 1e-6` rad: the law is the paper's
    /// wherever `|e_i| ≥ 1 µrad`, below the step of any encoder under 6 million counts a
    /// revolution (a 22-bit encoder's step is 1.5 µrad). On the surface the guard changes
    /// `Θ̈r` by at most `p λ² ε^(2p−1)` = 3.5e-3 rad/s² at Section 4's gains, i.e. 0.01 N m
    /// of torque, a tenth of the switching gain `ρ`.
    pub fn paper() -> Self {
        Options {
            boundary_layer: None,
            projection: None,
            torque_limit: None,
            error_floor: T::of(1e-6),
            input_limit: T::of(INPUT_LIMIT),
            max_dt: T::one(),
            estimate_limit: T::of(1e6),
        }
    }
}

impl<T: Real, const N: usize, const Q: usize> Default for Options<T, N, Q> {
    fn default() -> Self {
        Self::paper()
    }
}

/// Everything a [`Controller`](crate::Controller) is built from.
///
/// ```
/// use tsmc_core::Config;
/// let mut cfg = Config::<f64, 2, 7>::paper();
/// assert!(cfg.validate().is_ok());
/// cfg.gains.lambda[1] = -1.0;
/// let err = cfg.validate().unwrap_err();
/// assert_eq!(err.to_string(), "invalid config field `gains.lambda[1]`: must be positive and finite");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Config<T: Real, const N: usize, const Q: usize> {
    /// Gains.
    pub gains: Gains<T, N, Q>,
    /// Options beyond the paper.
    pub options: Options<T, N, Q>,
    /// The initial estimate `Â(0)`.
    pub a_hat0: SVector<T, Q>,
}

/// `p = 13/15` of Section 4 (checked at compile time).
const P_SECTION4: OddRatio = match OddRatio::new(13, 15) {
    Ok(p) => p,
    Err(_) => panic!("13/15 satisfies (6)"),
};

/// `r = 9/11` of Section 4 (checked at compile time).
const R_SECTION4: OddRatio = match OddRatio::new(9, 11) {
    Ok(r) => r,
    Err(_) => panic!("9/11 satisfies (6)"),
};

impl<T: Real> Config<T, 2, 7> {
    /// Section 4 exactly: `Λ = diag(10, 10)`, `K = diag(1.5, 1.5)`, `P = diag(0.1, 0.1)`,
    /// `r = 9/11`, `p = 13/15`, `γ = 0.1`, `λf = 10`, `Γ = 0.5 I₇` (correction 1: the
    /// paper prints five entries for seven parameters),
    /// `Â(0) = [1.5, 0.15, 0.25, 1.5, 0.25, 0, 0]`, every option off.
    pub fn paper() -> Self {
        let c = T::of;
        Config {
            gains: Gains {
                lambda: SVector::<T, 2>::new(c(10.0), c(10.0)),
                k: SVector::<T, 2>::new(c(1.5), c(1.5)),
                rho: SVector::<T, 2>::new(c(0.1), c(0.1)),
                adaptation: SVector::<T, 7>::repeat(c(0.5)),
                gamma: c(0.1),
                lambda_f: c(10.0),
                p: P_SECTION4,
                r: R_SECTION4,
            },
            options: Options::paper(),
            a_hat0: SVector::<T, 7>::from([
                c(1.5),
                c(0.15),
                c(0.25),
                c(1.5),
                c(0.25),
                c(0.0),
                c(0.0),
            ]),
        }
    }

    /// The true parameter vector of the Section 4 arm, for comparisons.
    pub fn section4_truth() -> nalgebra::SVector<T, 7> {
        TwoLinkParams::<T>::section4().parameters()
    }
}

impl<T: Real, const N: usize, const Q: usize> Config<T, N, Q> {
    /// The gains of Section 4 on every joint and every parameter (`Λ = 10 I`,
    /// `K = 1.5 I`, `P = 0.1 I`, `Γ = 0.5 I`, `γ = 0.1`, `λf = 10`, `p = 13/15`,
    /// `r = 9/11`), every option off, starting from `a_hat0`: a first configuration for
    /// an arm of your own (see the guide in `docs/BRING_YOUR_OWN_ARM.md` for tuning).
    ///
    /// ```
    /// use tsmc_core::Config;
    /// let cfg = Config::<f64, 3, 9>::with_paper_gains(nalgebra::SVector::repeat(0.1));
    /// assert!(cfg.validate().is_ok());
    /// assert_eq!(Config::<f64, 2, 7>::with_paper_gains(Config::paper().a_hat0), Config::paper());
    /// ```
    pub fn with_paper_gains(a_hat0: SVector<T, Q>) -> Self {
        let c = T::of;
        Config {
            gains: Gains {
                lambda: SVector::repeat(c(10.0)),
                k: SVector::repeat(c(1.5)),
                rho: SVector::repeat(c(0.1)),
                adaptation: SVector::repeat(c(0.5)),
                gamma: c(0.1),
                lambda_f: c(10.0),
                p: P_SECTION4,
                r: R_SECTION4,
            },
            options: Options::paper(),
            a_hat0,
        }
    }
}

fn check_each<T: Real, const D: usize>(
    v: &SVector<T, D>,
    field: &'static str,
    ok: impl Fn(T) -> bool,
    expected: &'static str,
) -> Result<(), Error> {
    match v.iter().position(|&x| !(x.finite() && ok(x))) {
        Some(i) => Err(Error::InvalidConfig {
            field,
            index: Some(i),
            expected,
        }),
        None => Ok(()),
    }
}

fn check_one<T: Real>(
    x: T,
    field: &'static str,
    ok: bool,
    expected: &'static str,
) -> Result<(), Error> {
    if x.finite() && ok {
        Ok(())
    } else {
        Err(Error::InvalidConfig {
            field,
            index: None,
            expected,
        })
    }
}

const POSITIVE: &str = "positive and finite";
const NON_NEGATIVE: &str = "non-negative and finite";

impl<T: Real, const N: usize, const Q: usize> Config<T, N, Q> {
    /// Checks every field; the error names the first bad one.
    // inlined, so that a caller that only asks whether it failed (the firmware's node
    // refusing a Hello) drops the messages: 336 bytes of flash there
    #[inline(always)]
    pub fn validate(&self) -> Result<(), Error> {
        let z = T::zero();
        let g = &self.gains;
        check_each(&g.lambda, "gains.lambda", |x| x > z, POSITIVE)?;
        check_each(&g.k, "gains.k", |x| x > z, POSITIVE)?;
        check_each(&g.rho, "gains.rho", |x| x >= z, NON_NEGATIVE)?;
        check_each(&g.adaptation, "gains.adaptation", |x| x >= z, NON_NEGATIVE)?;
        check_one(g.gamma, "gains.gamma", g.gamma >= z, NON_NEGATIVE)?;
        check_one(g.lambda_f, "gains.lambda_f", g.lambda_f > z, POSITIVE)?;
        if !(g.p.exceeds_half()) {
            return Err(Error::InvalidConfig {
                field: "gains.p",
                index: None,
                expected: "greater than 1/2 (6)",
            });
        }
        let o = &self.options;
        if let Some(bl) = &o.boundary_layer {
            check_each(bl, "options.boundary_layer", |x| x > z, POSITIVE)?;
        }
        if let Some(tl) = &o.torque_limit {
            check_each(tl, "options.torque_limit", |x| x > z, POSITIVE)?;
        }
        check_one(
            o.error_floor,
            "options.error_floor",
            o.error_floor >= T::MIN_POSITIVE,
            "a positive normal number",
        )?;
        check_one(
            o.input_limit,
            "options.input_limit",
            o.input_limit > z,
            POSITIVE,
        )?;
        check_one(o.max_dt, "options.max_dt", o.max_dt > z, POSITIVE)?;
        check_one(
            o.estimate_limit,
            "options.estimate_limit",
            o.estimate_limit > z,
            POSITIVE,
        )?;
        let lim = o.estimate_limit;
        check_each(
            &self.a_hat0,
            "a_hat0",
            |x| x.abs() <= lim,
            "finite and within options.estimate_limit",
        )?;
        if let Some(b) = &o.projection {
            check_each(&b.lower, "options.projection.lower", |_| true, "finite")?;
            check_each(&b.upper, "options.projection.upper", |_| true, "finite")?;
            let bad = b.lower.iter().zip(b.upper.iter()).position(|(l, u)| l > u);
            if let Some(i) = bad {
                return Err(Error::InvalidConfig {
                    field: "options.projection.upper",
                    index: Some(i),
                    expected: "at least options.projection.lower",
                });
            }
            let outside = self
                .a_hat0
                .iter()
                .zip(b.lower.iter().zip(b.upper.iter()))
                .position(|(a, (l, u))| a < l || a > u);
            if let Some(i) = outside {
                return Err(Error::InvalidConfig {
                    field: "a_hat0",
                    index: Some(i),
                    expected: "inside options.projection",
                });
            }
        }
        Ok(())
    }
}
