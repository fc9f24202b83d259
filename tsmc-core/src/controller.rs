//! The controller: torque law (5), (7) with the composite adaptation (8).

use nalgebra::{SMatrix, SVector};

use crate::adaptation::Estimate;
use crate::scalar::all_finite;
use crate::surface::SurfaceLaw;
use crate::{adaptation_rate, sgn, signed_pow, ArmModel, Config, Error, LowPass, Real, ReferencePoint};

/// What the controller measures each period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Measurement<T: Real, const N: usize> {
    /// Joint positions `Θ` (rad).
    pub q: SVector<T, N>,
    /// Joint velocities `Θ̇` (rad/s).
    pub qd: SVector<T, N>,
}

/// What happened on a step, besides the torque.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Flags {
    /// The first step since construction or [`Controller::reset`]: it started the
    /// filters (`W = 0`, `y = 0`) and did not integrate the adaptation law.
    pub first: bool,
    /// The singularity guard acted on `Θ̈r` (NOTES item 8).
    pub guarded: bool,
    /// The torque was limited (option); the adaptation was frozen on this step.
    pub saturated: bool,
    /// The projection of `Â` onto its box acted (option).
    pub projected: bool,
}

/// The result of one step: the torque and its parts, as `pid`'s `ControlOutput` does.
///
/// Before limiting, `torque = equivalent + sliding + switching`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Output<T: Real, const N: usize, const Q: usize> {
    /// The torque to apply, `T` of (5).
    pub torque: SVector<T, N>,
    /// `T̂ = Y(Θ, Θ̇, Θ̇r, Θ̈r) Â` of (7).
    pub equivalent: SVector<T, N>,
    /// `−K S^r`.
    pub sliding: SVector<T, N>,
    /// `−P sgn(S)` (or `−P sat(S/φ)` with a boundary layer).
    pub switching: SVector<T, N>,
    /// Tracking error `E = Θ − Θd`.
    pub error: SVector<T, N>,
    /// Sliding variable `S = Ė + Λ E^p`.
    pub s: SVector<T, N>,
    /// Filtered prediction error `e_f = Wᵀ Â − y`.
    pub e_f: T,
    /// Filtered power `y`.
    pub y: T,
    /// The filtered regressor `W` of (4).
    pub w: SVector<T, Q>,
    /// The torque regressor `Y` of this step.
    pub regressor: SMatrix<T, N, Q>,
    /// Flags.
    pub flags: Flags,
}

/// What the filters need of the previous sample.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Previous<T: Real, const N: usize, const Q: usize> {
    qd: SVector<T, N>,
    torque: SVector<T, N>,
    /// `Φ − λf H` at the previous sample, the input of the `W` filter.
    v: SVector<T, Q>,
}

/// The adaptive terminal sliding-mode controller with energy-based composite adaptation.
///
/// One [`step`](Controller::step) a control period, given the measurement, the
/// reference at the same instant and the time `dt` since the previous step.
///
/// ## Discretisation
/// - The power filter `y = 1/(s+λf)[TᵀΘ̇]` and the regressor filter
///   `W = H + 1/(s+λf)[Φ − λf H]` (NOTES item 7) are stepped with [`LowPass`], exact for
///   an input held over the step; the input is the step's trapezoidal mean (for the
///   power: the torque commanded at the previous step, which was held over the
///   interval, times the mean velocity). Both filters see the same rule, so
///   `y = WᵀA` holds to `O(dt²)`.
/// - At the first step the filters start at `W = 0`, `y = 0`, so that `y = WᵀA` holds
///   from `t = 0` (NOTES item 7).
/// - `Â` is integrated by explicit Euler: the rate (8) computed at step `k` is applied
///   with step `k+1`'s `dt`, with compensated summation (NOTES item 13).
///
/// ## Faults
/// A step with a non-finite input, a bad `dt`, or an arithmetic result that is not
/// finite returns an [`Error`] and leaves the state exactly as it was.
///
/// ```
/// use tsmc_core::{Config, Controller, Measurement, SumOfSines, TwoLinkParams};
/// let arm = TwoLinkParams::<f32>::section4().model();
/// let mut ctl = Controller::new(arm, Config::paper())?;
/// let reference = SumOfSines::<f32, 2, 2>::section4();
/// let m = Measurement { q: nalgebra::zero(), qd: nalgebra::zero() };
/// let out = ctl.step(&m, &reference.evaluate(0.0), 1e-3)?;
/// assert!(out.torque.iter().all(|t| t.is_finite()));
/// assert!(ctl.step(&m, &reference.evaluate(1e-3), -1.0).is_err()); // bad dt: rejected
/// # Ok::<(), tsmc_core::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Controller<T: Real, M, const N: usize, const Q: usize> {
    model: M,
    config: Config<T, N, Q>,
    law: SurfaceLaw<T, N>,
    r: T,
    filter: LowPass<T>,
    estimate: Estimate<T, Q>,
    /// `dÂ/dt` from the previous step, applied at the next.
    rate: SVector<T, Q>,
    /// State of the `W` filter: `W = H + z`.
    z: SVector<T, Q>,
    /// State of the power filter.
    y: T,
    prev: Option<Previous<T, N, Q>>,
}

impl<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize> Controller<T, M, N, Q> {
    /// Validates `config` and builds the controller at its initial state.
    pub fn new(model: M, config: Config<T, N, Q>) -> Result<Self, Error> {
        const { assert!(N > 0 && Q > 0) };
        config.validate()?;
        let g = &config.gains;
        let law = SurfaceLaw::new(g.lambda, g.p.value(), config.options.error_floor);
        // A placeholder period: the coefficients are remade at the first step's dt.
        let filter = LowPass::new(g.lambda_f, T::of(1e-3));
        Ok(Controller {
            model,
            law,
            r: g.r.value(),
            filter,
            estimate: Estimate::new(config.a_hat0),
            rate: SVector::<T, Q>::zeros(),
            z: SVector::<T, Q>::zeros(),
            y: T::zero(),
            prev: None,
            config,
        })
    }

    /// Back to the initial state: `Â = Â(0)`, filters to be restarted at the next step.
    pub fn reset(&mut self) {
        self.estimate = Estimate::new(self.config.a_hat0);
        self.rate = SVector::<T, Q>::zeros();
        self.z = SVector::<T, Q>::zeros();
        self.y = T::zero();
        self.prev = None;
    }

    /// The current estimate `Â`.
    pub fn a_hat(&self) -> SVector<T, Q> {
        self.estimate.value
    }

    /// The configuration the controller was built with.
    pub fn config(&self) -> &Config<T, N, Q> {
        &self.config
    }

    /// The arm model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// One control step at a sample `dt` after the previous one (`dt` is ignored
    /// but still validated at the first step).
    pub fn step(
        &mut self,
        m: &Measurement<T, N>,
        reference: &ReferencePoint<T, N>,
        dt: T,
    ) -> Result<Output<T, N, Q>, Error> {
        if !(dt.finite() && dt > T::zero()) {
            return Err(Error::InvalidTimeStep);
        }
        check_input(&m.q, "q")?;
        check_input(&m.qd, "qd")?;
        check_input(&reference.q, "q_des")?;
        check_input(&reference.qd, "qd_des")?;
        check_input(&reference.qdd, "qdd_des")?;

        let g = &self.config.gains;
        let opts = &self.config.options;
        let mut flags = Flags {
            first: self.prev.is_none(),
            ..Flags::default()
        };

        // Adaptation (8) over the interval just ended: explicit Euler.
        let (estimate, projected) = match self.prev {
            Some(_) => self.estimate.advanced(&(self.rate * dt), opts.projection.as_ref()),
            None => (self.estimate, false),
        };
        flags.projected = projected;
        let a_hat = estimate.value;

        let sf = self.law.evaluate(m, reference);
        flags.guarded = sf.guarded;
        let reg = self.model.regressors(&m.q, &m.qd, &sf.qd_r, &sf.qdd_r);

        // Filters (3), (4): W = H + z with z = 1/(s+λf)[Φ − λf H], y = 1/(s+λf)[TᵀΘ̇].
        let v = reg.phi - reg.h * g.lambda_f;
        let filter = self.filter.for_step(dt);
        let half = T::of(0.5);
        let (z, y) = match &self.prev {
            // W(0) = 0 and y(0) = 0: y = WᵀA holds from the start (NOTES item 7).
            None => (-reg.h, T::zero()),
            Some(prev) => {
                let power = prev.torque.dot(&((prev.qd + m.qd) * half));
                let v_mean = (prev.v + v) * half;
                (self.z * filter.a + v_mean * filter.b, filter.step(self.y, power))
            }
        };
        let w = reg.h + z;
        let e_f = w.dot(&a_hat) - y;

        // Torque (5): T = Y Â − K S^r − P sgn(S).
        let equivalent = reg.y * a_hat;
        let sliding = -g.k.zip_map(&sf.s, |k, s| k * signed_pow(s, self.r));
        let switching = match &opts.boundary_layer {
            None => -g.rho.zip_map(&sf.s, |rho, s| rho * sgn(s)),
            Some(phi) => -g.rho.zip_zip_map(&sf.s, phi, |rho, s, phi| rho * saturate(s / phi)),
        };
        let mut torque = equivalent + sliding + switching;
        if let Some(limit) = &opts.torque_limit {
            for (t, &l) in torque.iter_mut().zip(limit.iter()) {
                if t.abs() > l {
                    *t = if *t < T::zero() { -l } else { l };
                    flags.saturated = true;
                }
            }
        }

        // Rate (8) for the next interval; frozen while the torque is limited, so that
        // Â does not wind up on an error the actuator could not act on.
        let rate = if flags.saturated {
            SVector::<T, Q>::zeros()
        } else {
            adaptation_rate(&reg.y, &sf.s, &w, e_f, &g.adaptation, g.gamma, self.r)
        };

        if !all_finite(&torque) {
            return Err(Error::NonFiniteResult { quantity: "torque" });
        }
        if !(all_finite(&rate) && all_finite(&a_hat) && all_finite(&estimate.compensation)) {
            return Err(Error::NonFiniteResult { quantity: "parameter estimate" });
        }
        if !(all_finite(&z) && y.finite() && e_f.finite()) {
            return Err(Error::NonFiniteResult { quantity: "filter state" });
        }

        // Commit.
        self.estimate = estimate;
        self.rate = rate;
        self.z = z;
        self.y = y;
        self.filter = filter;
        self.prev = Some(Previous { qd: m.qd, torque, v });
        Ok(Output {
            torque,
            equivalent,
            sliding,
            switching,
            error: sf.e,
            s: sf.s,
            e_f,
            y,
            w,
            regressor: reg.y,
            flags,
        })
    }
}

#[inline]
fn saturate<T: Real>(x: T) -> T {
    if x > T::one() {
        T::one()
    } else if x < -T::one() {
        -T::one()
    } else {
        x
    }
}

#[inline]
fn check_input<T: Real, const N: usize>(v: &SVector<T, N>, field: &'static str) -> Result<(), Error> {
    match v.iter().position(|x| !x.finite()) {
        Some(index) => Err(Error::NonFiniteInput { field, index }),
        None => Ok(()),
    }
}
