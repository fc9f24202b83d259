//! The controller: torque law (5), (7) with the composite adaptation (8).

use nalgebra::{SMatrix, SVector};

use crate::adaptation::Estimate;
use crate::scalar::all_finite;
use crate::surface::SurfaceLaw;
use crate::{
    adaptation_rate, sgn, signed_pow, ArmModel, Config, Error, LowPass, Real, ReferencePoint,
};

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
    /// The singularity guard acted on `Θ̈r` (correction 8).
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
    /// Reference acceleration `Θ̈r` (after the guard).
    pub qdd_r: SVector<T, N>,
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
///   `W = H + 1/(s+λf)[Φ − λf H]` (correction 7) are stepped with [`LowPass`], exact for
///   an input held over the step; the input is the step's trapezoidal mean (for the
///   power: the torque commanded at the previous step, which was held over the
///   interval, times the mean velocity). Both filters see the same rule, so
///   `y = WᵀA` holds to `O(dt²)`.
/// - At the first step the filters start at `W = 0`, `y = 0`, so that `y = WᵀA` holds
///   from `t = 0` (correction 7).
/// - `Â` is integrated by explicit Euler: the rate (8) computed at step `k` is applied
///   with step `k+1`'s `dt`, with compensated summation (correction 13).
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
#[derive(Debug, Clone, PartialEq)]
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
    // inlined for the reason of `Config::validate`'s
    #[inline(always)]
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
    ///
    /// ```
    /// use tsmc_core::{Config, Controller, Measurement, SumOfSines, TwoLinkParams};
    /// let cfg = Config::<f64, 2, 7>::paper();
    /// let mut ctl = Controller::new(TwoLinkParams::section4().model(), cfg)?;
    /// let r = SumOfSines::<f64, 2, 2>::section4();
    /// let m = Measurement { q: nalgebra::zero(), qd: nalgebra::zero() };
    /// for k in 0..3 {
    ///     ctl.step(&m, &r.evaluate(k as f64 * 1e-3), 1e-3)?;
    /// }
    /// assert_ne!(ctl.a_hat(), cfg.a_hat0); // adapted
    /// let a = ctl.a_hat();
    /// ctl.restart(); // keeps Â
    /// assert_eq!(ctl.a_hat(), a);
    /// assert!(ctl.step(&m, &r.evaluate(0.0), 1e-3)?.flags.first);
    /// ctl.reset(); // back to Â(0)
    /// assert_eq!(ctl.a_hat(), cfg.a_hat0);
    /// # Ok::<(), tsmc_core::Error>(())
    /// ```
    pub fn reset(&mut self) {
        self.estimate = Estimate::new(self.config.a_hat0);
        self.rate = SVector::<T, Q>::zeros();
        self.z = SVector::<T, Q>::zeros();
        self.y = T::zero();
        self.prev = None;
    }

    /// Keeps `Â` but restarts the filters at the next step, as after a gap in the
    /// measurements (a link loss): the first step after it is flagged `first`.
    pub fn restart(&mut self) {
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

    /// Replaces the arm model (its known constants, e.g. a geometry received over the
    /// wire) and restarts the filters as [`Controller::restart`] does (`Â` kept): the
    /// next step is flagged `first`, so no filter carries values of the old model into
    /// the new one.
    ///
    /// ```
    /// use tsmc_core::{Config, Controller, Planar, PlanarParams, TwoLinkParams};
    /// let arm = PlanarParams::from_two_link(&TwoLinkParams::<f64>::section4()).model();
    /// let cfg = Config::<f64, 2, 6>::with_paper_gains(nalgebra::SVector::zeros());
    /// let mut ctl = Controller::new(arm, cfg)?;
    /// ctl.set_model(Planar { lengths: [0.5, 0.4], g: 0.0 });
    /// assert_eq!(ctl.model().lengths, [0.5, 0.4]);
    /// # Ok::<(), tsmc_core::Error>(())
    /// ```
    pub fn set_model(&mut self, model: M) {
        self.model = model;
        self.restart();
    }

    /// One control step at a sample `dt` after the previous one (`dt` is ignored
    /// but still validated at the first step).
    pub fn step(
        &mut self,
        m: &Measurement<T, N>,
        reference: &ReferencePoint<T, N>,
        dt: T,
    ) -> Result<Output<T, N, Q>, Error> {
        if !(dt.finite() && dt > T::zero() && dt <= self.config.options.max_dt) {
            return Err(Error::InvalidTimeStep);
        }
        let limit = self.config.options.input_limit;
        check_input(&m.q, "q", limit)?;
        check_input(&m.qd, "qd", limit)?;
        check_input(&reference.q, "q_des", limit)?;
        check_input(&reference.qd, "qd_des", limit)?;
        check_input(&reference.qdd, "qdd_des", limit)?;

        let g = &self.config.gains;
        let opts = &self.config.options;
        let mut flags = Flags {
            first: self.prev.is_none(),
            ..Flags::default()
        };

        // Adaptation (8) over the interval just ended: explicit Euler.
        let (estimate, projected) = match self.prev {
            Some(_) => self.estimate.advanced(
                &(self.rate * dt),
                opts.projection.as_ref(),
                opts.estimate_limit,
            ),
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
            // W(0) = 0 and y(0) = 0: y = WᵀA holds from the start (correction 7).
            None => (-reg.h, T::zero()),
            Some(prev) => {
                let power = prev.torque.dot(&((prev.qd + m.qd) * half));
                let v_mean = (prev.v + v) * half;
                (
                    self.z * filter.a + v_mean * filter.b,
                    filter.step(self.y, power),
                )
            }
        };
        let w = reg.h + z;
        let e_f = w.dot(&a_hat) - y;

        // Torque (5): T = Y Â − K S^r − P sgn(S).
        let equivalent = reg.y * a_hat;
        let sliding = -g.k.zip_map(&sf.s, |k, s| k * signed_pow(s, self.r));
        let switching = match &opts.boundary_layer {
            None => -g.rho.zip_map(&sf.s, |rho, s| rho * sgn(s)),
            Some(phi) => -g
                .rho
                .zip_zip_map(&sf.s, phi, |rho, s, phi| rho * saturate(s / phi)),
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

        // One test on the sum in the common case: a NaN or an infinity anywhere makes
        // it non-finite. Only then (or on an overflow of the sum of huge finite values)
        // are the parts checked one by one, which decides, so the result is the same as
        // checking every value.
        let sum = total(&torque) + total(&rate) + total(&a_hat) + total(&z) + y + e_f;
        if !sum.finite() {
            if !all_finite(&torque) {
                return Err(Error::NonFiniteResult { quantity: "torque" });
            }
            // (the Kahan compensation needs no check of its own: it is (Â' − Â) − y of
            // finite values whenever the new Â is finite)
            if !(all_finite(&rate) && all_finite(&a_hat)) {
                return Err(Error::NonFiniteResult {
                    quantity: "parameter estimate",
                });
            }
            if !(all_finite(&z) && y.finite() && e_f.finite()) {
                return Err(Error::NonFiniteResult {
                    quantity: "filter state",
                });
            }
        }

        // Commit.
        self.estimate = estimate;
        self.rate = rate;
        self.z = z;
        self.y = y;
        self.filter = filter;
        self.prev = Some(Previous {
            qd: m.qd,
            torque,
            v,
        });
        Ok(Output {
            torque,
            equivalent,
            sliding,
            switching,
            error: sf.e,
            s: sf.s,
            qdd_r: sf.qdd_r,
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

/// The sum of `v`'s entries, in order, over its contiguous storage: nalgebra's `sum()`
/// walks a generic strided iterator, about 100 instructions an entry on the Cortex-M4
/// at opt-level "s" (measured: 15,700 a step for the Panda's 49 slots), this loop about
/// five. Used only for the finiteness test above, where the order does not matter.
#[inline]
fn total<T: Real, const R: usize>(v: &SVector<T, R>) -> T {
    v.as_slice().iter().fold(T::zero(), |s, &x| s + x)
}

#[inline]
fn check_input<T: Real, const N: usize>(
    v: &SVector<T, N>,
    field: &'static str,
    limit: T,
) -> Result<(), Error> {
    for (index, x) in v.iter().enumerate() {
        // one comparison in the common case: false for NaN and for |x| above the limit
        // (infinities included); which of the two is decided only then (the negated
        // comparison is the point: it is what makes NaN fail it)
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(x.abs() <= limit) {
            return Err(if x.finite() {
                Error::InputOutOfRange { field, index }
            } else {
                Error::NonFiniteInput { field, index }
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{OddRatio, Options, SumOfSines, TwoLink, TwoLinkParams};

    fn paper<T: Real>() -> Controller<T, TwoLink<T>, 2, 7> {
        Controller::new(TwoLinkParams::<T>::section4().model(), Config::paper()).unwrap()
    }

    fn meas<T: Real>(q: [f64; 2], qd: [f64; 2]) -> Measurement<T, 2> {
        Measurement {
            q: SVector::<T, 2>::new(T::of(q[0]), T::of(q[1])),
            qd: SVector::<T, 2>::new(T::of(qd[0]), T::of(qd[1])),
        }
    }

    /// Bad input of every kind is rejected and leaves the state exactly as it was; a
    /// good step after it gives the same output as if the bad one never happened.
    fn bad_input<T: Real>() {
        let reference = SumOfSines::<T, 2, 2>::section4();
        let mut ctl = paper::<T>();
        let dt = T::of(1e-3);
        ctl.step(
            &meas([0.0, 0.0], [0.0, 0.0]),
            &reference.evaluate(T::zero()),
            dt,
        )
        .unwrap();
        ctl.step(
            &meas([0.001, 0.0], [0.1, -0.1]),
            &reference.evaluate(dt),
            dt,
        )
        .unwrap();
        let good_m = meas([0.002, 0.0], [0.2, -0.1]);
        let good_r = reference.evaluate(T::of(2e-3));
        let mut twin = ctl.clone();
        let want = twin.step(&good_m, &good_r, dt).unwrap();
        let bad_values = [
            T::of(f64::NAN),
            T::of(f64::INFINITY),
            T::of(f64::NEG_INFINITY),
        ];
        for bad in bad_values {
            for j in 0..2 {
                let before = ctl.clone();
                let mut m = good_m;
                m.q[j] = bad;
                assert_eq!(
                    ctl.step(&m, &good_r, dt),
                    Err(Error::NonFiniteInput {
                        field: "q",
                        index: j
                    })
                );
                let mut m = good_m;
                m.qd[j] = bad;
                assert_eq!(
                    ctl.step(&m, &good_r, dt),
                    Err(Error::NonFiniteInput {
                        field: "qd",
                        index: j
                    })
                );
                let mut r = good_r;
                r.q[j] = bad;
                assert_eq!(
                    ctl.step(&good_m, &r, dt),
                    Err(Error::NonFiniteInput {
                        field: "q_des",
                        index: j
                    })
                );
                let mut r = good_r;
                r.qd[j] = bad;
                assert_eq!(
                    ctl.step(&good_m, &r, dt),
                    Err(Error::NonFiniteInput {
                        field: "qd_des",
                        index: j
                    })
                );
                let mut r = good_r;
                r.qdd[j] = bad;
                assert_eq!(
                    ctl.step(&good_m, &r, dt),
                    Err(Error::NonFiniteInput {
                        field: "qdd_des",
                        index: j
                    })
                );
                assert_eq!(ctl, before, "state changed by a rejected step");
            }
            assert_eq!(ctl.step(&good_m, &good_r, bad), Err(Error::InvalidTimeStep));
        }
        for dt_bad in [T::zero(), -T::zero(), T::of(-1e-3)] {
            assert_eq!(
                ctl.step(&good_m, &good_r, dt_bad),
                Err(Error::InvalidTimeStep)
            );
        }
        // absurd but finite inputs are refused by the input limit (1e6)
        let before = ctl.clone();
        let absurd = meas([2e6, 0.0], [0.0, 0.0]);
        assert_eq!(
            ctl.step(&absurd, &good_r, dt),
            Err(Error::InputOutOfRange {
                field: "q",
                index: 0
            })
        );
        let mut r = good_r;
        r.qdd[1] = T::of(-3e6);
        assert_eq!(
            ctl.step(&good_m, &r, dt),
            Err(Error::InputOutOfRange {
                field: "qdd_des",
                index: 1
            })
        );
        // a step longer than max_dt (1 s)
        assert_eq!(
            ctl.step(&good_m, &good_r, T::of(1.5)),
            Err(Error::InvalidTimeStep)
        );
        assert_eq!(ctl, before);
        // with the limit lifted, a value whose square overflows the scalar type is caught
        // after the arithmetic, and nothing is committed
        let big = if T::EPSILON.to_f64() > 1e-10 {
            1e30
        } else {
            1e200
        };
        let mut wide = ctl.clone();
        wide.config.options.input_limit = T::of(f64::MAX);
        let before_wide = wide.clone();
        let huge = meas([big, 0.0], [big, big]);
        assert!(matches!(
            wide.step(&huge, &good_r, dt),
            Err(Error::NonFiniteResult { .. })
        ));
        assert_eq!(wide, before_wide);
        assert_eq!(ctl.step(&good_m, &good_r, dt).unwrap(), want);
    }

    #[test]
    fn bad_input_f32() {
        bad_input::<f32>();
    }

    #[test]
    fn bad_input_f64() {
        bad_input::<f64>();
    }

    /// `e = 0` with `ė ≠ 0`, where `|e|^(p−1)` is infinite: the guard keeps everything
    /// finite and says so; the guarded factor is `ε^(p−1)` exactly.
    fn guard<T: Real>() {
        let reference = SumOfSines::<T, 2, 2>::section4();
        let mut ctl = paper::<T>();
        let r = reference.evaluate(T::zero());
        let m = Measurement {
            q: r.q,
            qd: r.qd + SVector::<T, 2>::new(T::of(0.5), T::of(-0.3)),
        };
        let out = ctl.step(&m, &r, T::of(1e-3)).unwrap();
        assert!(out.flags.guarded);
        assert!(out.torque.iter().all(|t| t.finite()));
        assert_eq!(out.error, SVector::<T, 2>::zeros());
        // S = ė exactly when e = 0
        assert_eq!(out.s, m.qd - r.qd);
        // Θ̈r = Θ̈d − pλ ε^(p−1) ė: check through the regressor's first column (θ̈r1)
        let p = 13.0 / 15.0;
        let want = r.qdd[0].to_f64() - p * 10.0 * 1e-6_f64.powf(p - 1.0) * 0.5;
        let got = out.regressor[(0, 0)].to_f64();
        assert!((got - want).abs() < 1e-4 * want.abs(), "{got} vs {want}");
        // away from zero the guard stays silent
        let m2 = Measurement {
            q: r.q + SVector::<T, 2>::repeat(T::of(1e-3)),
            qd: m.qd,
        };
        assert!(!ctl.step(&m2, &r, T::of(1e-3)).unwrap().flags.guarded);
    }

    #[test]
    fn guard_f32() {
        guard::<f32>();
    }

    #[test]
    fn guard_f64() {
        guard::<f64>();
    }

    /// The parts of (5), computed by hand for one step.
    #[test]
    fn torque_terms() {
        let reference = SumOfSines::<f64, 2, 2>::section4();
        let mut ctl = paper::<f64>();
        let r = reference.evaluate(0.0);
        let m = meas::<f64>([0.0, 0.0], [0.2, -0.1]);
        let out = ctl.step(&m, &r, 1e-3).unwrap();
        let (p, rr) = (13.0_f64 / 15.0, 9.0_f64 / 11.0);
        for i in 0..2 {
            let e: f64 = m.q[i] - r.q[i];
            let s = (m.qd[i] - r.qd[i]) + 10.0 * e.signum() * e.abs().powf(p);
            assert!((out.s[i] - s).abs() < 1e-14);
            assert!((out.sliding[i] + 1.5 * s.signum() * s.abs().powf(rr)).abs() < 1e-14);
            assert_eq!(out.switching[i], -0.1 * s.signum());
        }
        assert_eq!(out.torque, out.equivalent + out.sliding + out.switching);
        assert_eq!(
            out.equivalent,
            out.regressor * Config::<f64, 2, 7>::paper().a_hat0
        );
        assert!(out.flags.first);
        assert_eq!(out.e_f, 0.0);
        assert!(!ctl.step(&m, &r, 1e-3).unwrap().flags.first);
        ctl.reset();
        assert!(ctl.step(&m, &r, 1e-3).unwrap().flags.first);
    }

    /// With a torque limit the torque is clipped and the adaptation frozen.
    #[test]
    fn torque_limit_freezes_adaptation() {
        let mut cfg = Config::<f64, 2, 7>::paper();
        cfg.options.torque_limit = Some(SVector::<f64, 2>::repeat(1.0));
        let mut ctl = Controller::new(TwoLinkParams::<f64>::section4().model(), cfg).unwrap();
        let r = SumOfSines::<f64, 2, 2>::section4().evaluate(0.0);
        let m = meas::<f64>([0.0, 0.0], [0.0, 0.0]);
        let out = ctl.step(&m, &r, 1e-3).unwrap();
        assert!(out.flags.saturated && out.torque.amax() <= 1.0);
        let a0 = ctl.a_hat();
        ctl.step(&m, &r, 1e-3).unwrap();
        assert_eq!(
            ctl.a_hat(),
            a0,
            "adaptation must be frozen after a limited step"
        );
    }

    #[test]
    fn config_errors_name_the_field() {
        let base = Config::<f64, 2, 7>::paper();
        type Case = (fn(&mut Config<f64, 2, 7>), &'static str, Option<usize>);
        let cases: [Case; 19] = [
            (
                |c| c.options.input_limit = f64::NAN,
                "options.input_limit",
                None,
            ),
            (|c| c.options.input_limit = 0.0, "options.input_limit", None),
            (
                |c| c.options.input_limit = -1.0,
                "options.input_limit",
                None,
            ),
            (|c| c.options.max_dt = f64::NAN, "options.max_dt", None),
            (|c| c.options.max_dt = 0.0, "options.max_dt", None),
            (|c| c.options.max_dt = f64::INFINITY, "options.max_dt", None),
            (
                |c| c.options.estimate_limit = -1.0,
                "options.estimate_limit",
                None,
            ),
            (
                |c| c.options.estimate_limit = f64::NAN,
                "options.estimate_limit",
                None,
            ),
            (|c| c.a_hat0[1] = 2e6, "a_hat0", Some(1)),
            (|c| c.gains.lambda[0] = 0.0, "gains.lambda", Some(0)),
            (|c| c.gains.k[1] = f64::NAN, "gains.k", Some(1)),
            (|c| c.gains.rho[1] = -0.1, "gains.rho", Some(1)),
            (
                |c| c.gains.adaptation[6] = -1.0,
                "gains.adaptation",
                Some(6),
            ),
            (|c| c.gains.gamma = f64::INFINITY, "gains.gamma", None),
            (|c| c.gains.lambda_f = 0.0, "gains.lambda_f", None),
            (
                |c| c.gains.p = OddRatio::new(1, 3).unwrap(),
                "gains.p",
                None,
            ),
            (|c| c.options.error_floor = 0.0, "options.error_floor", None),
            (
                |c| c.options.boundary_layer = Some(SVector::<f64, 2>::new(1.0, -1.0)),
                "options.boundary_layer",
                Some(1),
            ),
            (|c| c.a_hat0[2] = f64::NAN, "a_hat0", Some(2)),
        ];
        for (break_it, field, index) in cases {
            let mut c = base;
            break_it(&mut c);
            match Controller::new(TwoLinkParams::<f64>::section4().model(), c) {
                Err(Error::InvalidConfig {
                    field: f, index: i, ..
                }) => assert_eq!((f, i), (field, index)),
                other => panic!("{field}: expected a config error, got {other:?}"),
            }
        }
        let mut c = base;
        c.options.projection = Some(crate::ParamBox {
            lower: SVector::<f64, 7>::zeros(),
            upper: SVector::<f64, 7>::repeat(3.0),
        });
        assert!(c.validate().is_ok());
        c.a_hat0[0] = 4.0;
        assert_eq!(
            c.validate(),
            Err(Error::InvalidConfig {
                field: "a_hat0",
                index: Some(0),
                expected: "inside options.projection"
            })
        );
    }

    /// After any accepted input within the documented input range, ordinary steps
    /// succeed again: one absurd step (up to `input_limit` in any input) must not leave
    /// a state from which the ordinary steps that follow overflow. Each case is one
    /// absurd step, then 1,000 ordinary steps along the Section 4 reference at 1 ms.
    fn recovers_after_any_accepted_input<T: Real>() {
        let reference = SumOfSines::<T, 2, 2>::section4();
        let dt = T::of(1e-3);
        let limit = Options::<T, 2, 7>::paper().input_limit.to_f64();
        // magnitudes from ordinary to the limit itself
        let magnitudes = [1e2, 1e3, 1e4, 1e5, 3e5, limit];
        for &mag in &magnitudes {
            for field in 0..5 {
                for sign in [1.0, -1.0] {
                    let mut ctl = paper::<T>();
                    // a few ordinary steps first, so that the filters are running
                    for k in 0..5 {
                        let r = reference.evaluate(T::of(k as f64 * 1e-3));
                        let m = Measurement { q: r.q, qd: r.qd };
                        ctl.step(&m, &r, dt).unwrap();
                    }
                    let t = T::of(5e-3);
                    let mut r = reference.evaluate(t);
                    let mut m = Measurement { q: r.q, qd: r.qd };
                    let x = T::of(sign * mag);
                    match field {
                        0 => m.q[0] = x,
                        1 => m.qd[0] = x,
                        2 => r.q[1] = x,
                        3 => r.qd[1] = x,
                        _ => r.qdd[0] = x,
                    }
                    // the absurd step itself may be refused (state unchanged) or taken
                    let _ = ctl.step(&m, &r, dt);
                    for k in 6..1006 {
                        let r = reference.evaluate(T::of(k as f64 * 1e-3));
                        let m = Measurement { q: r.q, qd: r.qd };
                        let out = ctl.step(&m, &r, dt);
                        assert!(
                            out.is_ok(),
                            "field {field}, value {}: ordinary step {k} refused: {:?}",
                            sign * mag,
                            out.err()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn recovers_after_any_accepted_input_f32() {
        recovers_after_any_accepted_input::<f32>();
    }

    #[test]
    fn recovers_after_any_accepted_input_f64() {
        recovers_after_any_accepted_input::<f64>();
    }
}
