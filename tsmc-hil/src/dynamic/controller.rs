//! [`Controller`]: the scenario's controller (law, gains, model, precision), stepped
//! by the caller.

use nalgebra::{DMatrix, SVector};
use tsmc_core::{ArmModel, Flags, Measurement, Output, Real, ReferencePoint};
use tsmc_proto::node::{Reference, SineReference};

use super::vector;
use crate::link::Micros;
use crate::scenario::arm::Arm;
use crate::scenario::{Precision, Scenario};
use crate::Error;

/// What one step gave, in `f64`: the parts of `tsmc_core::Output`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// The torque to apply, `T` of (5) (N m).
    pub torque: Vec<f64>,
    /// `T̂ = Y Â`, the equivalent (model) torque.
    pub equivalent: Vec<f64>,
    /// `−K S^r`.
    pub sliding: Vec<f64>,
    /// `−P sgn(S)` (or `−P sat(S/φ)`).
    pub switching: Vec<f64>,
    /// Tracking error `E = Θ − Θd`.
    pub error: Vec<f64>,
    /// Sliding variable `S`.
    pub s: Vec<f64>,
    /// Reference acceleration `Θ̈r` (after the guard).
    pub qdd_r: Vec<f64>,
    /// Filtered prediction error `e_f`.
    pub e_f: f64,
    /// Filtered power `y`.
    pub y: f64,
    /// The step's flags.
    pub flags: Flags,
}

/// The sized controller behind [`Controller`].
trait Erased: Send + Sync {
    fn step_ref(&mut self, r: [&[f64]; 5], dt: f64) -> Result<StepOutput, Error>;
    fn step_at(&mut self, q: &[f64], qd: &[f64], t: f64, dt: f64) -> Result<StepOutput, Error>;
    fn reference(&self, t: Micros) -> [Vec<f64>; 3];
    fn a_hat(&self) -> Vec<f64>;
    fn reset(&mut self);
    fn regressor(&self, x: [&[f64]; 4]) -> Result<DMatrix<f64>, Error>;
}

struct Sized<T: Real, M, const N: usize, const Q: usize> {
    controller: tsmc_core::Controller<T, M, N, Q>,
    reference: SineReference<N, 2>,
    /// Slots that carry a parameter (a base-set build's inert ones are left out).
    used: usize,
}

fn to_f<T: Real, const N: usize>(v: &SVector<T, N>) -> Vec<f64> {
    v.iter().map(|x| x.to_f64()).collect()
}

fn output<T: Real, const N: usize, const Q: usize>(o: &Output<T, N, Q>) -> StepOutput {
    StepOutput {
        torque: to_f(&o.torque),
        equivalent: to_f(&o.equivalent),
        sliding: to_f(&o.sliding),
        switching: to_f(&o.switching),
        error: to_f(&o.error),
        s: to_f(&o.s),
        qdd_r: to_f(&o.qdd_r),
        e_f: o.e_f.to_f64(),
        y: o.y.to_f64(),
        flags: o.flags,
    }
}

/// A refusal of the core, naming the argument.
fn refused(e: tsmc_core::Error) -> Error {
    let field = match e {
        tsmc_core::Error::NonFiniteInput { field, index }
        | tsmc_core::Error::InputOutOfRange { field, index } => format!("{field}[{index}]"),
        tsmc_core::Error::InvalidTimeStep => "dt".to_owned(),
        _ => String::new(),
    };
    Error::Input {
        field,
        message: e.to_string(),
    }
}

impl<T: Real, M: ArmModel<T, N, Q> + Clone + Send + Sync, const N: usize, const Q: usize> Erased
    for Sized<T, M, N, Q>
{
    fn step_ref(&mut self, r: [&[f64]; 5], dt: f64) -> Result<StepOutput, Error> {
        let names = ["q", "qd", "q_des", "qd_des", "qdd_des"];
        let mut v = [SVector::<T, N>::zeros(); 5];
        for ((slot, x), name) in v.iter_mut().zip(r).zip(names) {
            *slot = vector::<N>(name, x)?.map(T::of);
        }
        let m = Measurement { q: v[0], qd: v[1] };
        let rp = ReferencePoint {
            q: v[2],
            qd: v[3],
            qdd: v[4],
        };
        let out = self.controller.step(&m, &rp, T::of(dt)).map_err(refused)?;
        Ok(output(&out))
    }

    fn step_at(&mut self, q: &[f64], qd: &[f64], t: f64, dt: f64) -> Result<StepOutput, Error> {
        let at = Micros::checked("t", t)?;
        let m = Measurement {
            q: vector::<N>("q", q)?.map(T::of),
            qd: vector::<N>("qd", qd)?.map(T::of),
        };
        // the node's rule: the reference at the sample time in whole microseconds
        let rp: ReferencePoint<T, N> = self.reference.at(at.get());
        let out = self.controller.step(&m, &rp, T::of(dt)).map_err(refused)?;
        Ok(output(&out))
    }

    fn reference(&self, t: Micros) -> [Vec<f64>; 3] {
        let rp: ReferencePoint<T, N> = self.reference.at(t.get());
        [to_f(&rp.q), to_f(&rp.qd), to_f(&rp.qdd)]
    }

    fn a_hat(&self) -> Vec<f64> {
        let mut a = to_f(&self.controller.a_hat());
        a.truncate(self.used);
        a
    }

    fn reset(&mut self) {
        self.controller.reset();
    }

    fn regressor(&self, x: [&[f64]; 4]) -> Result<DMatrix<f64>, Error> {
        let names = ["q", "qd", "qd_r", "qdd_r"];
        let mut v = [SVector::<T, N>::zeros(); 4];
        for ((slot, x), name) in v.iter_mut().zip(x).zip(names) {
            *slot = vector::<N>(name, x)?.map(T::of);
        }
        let y = self
            .controller
            .model()
            .torque_regressor(&v[0], &v[1], &v[2], &v[3]);
        Ok(DMatrix::from_fn(N, self.used, |i, j| y[(i, j)].to_f64()))
    }
}

/// The controller of a scenario (its law, gains, `Â(0)`, the arm's model and the
/// scenario's precision), stepped by the caller.
///
/// ```
/// use tsmc_hil::dynamic::Controller;
/// use tsmc_hil::Scenario;
///
/// let mut c = Controller::new(&Scenario::section4())?;
/// assert_eq!((c.joints(), c.parameters()), (2, 7));
/// let out = c.step(&[0.1, -0.1], &[0.0, 0.0], 0.0, 0.002)?;
/// assert_eq!(out.torque.len(), 2);
/// // a bad value is refused, naming it; the state is unchanged
/// let before = c.a_hat();
/// let e = c.step(&[f64::NAN, 0.0], &[0.0, 0.0], 0.002, 0.002).unwrap_err();
/// assert_eq!(e.field(), Some("q[0]"));
/// assert_eq!(c.a_hat(), before);
/// # Ok::<(), tsmc_hil::Error>(())
/// ```
pub struct Controller {
    inner: Box<dyn Erased>,
    joints: usize,
    parameters: usize,
    precision: Precision,
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("joints", &self.joints)
            .field("parameters", &self.parameters)
            .field("precision", &self.precision)
            .finish_non_exhaustive()
    }
}

impl Controller {
    /// The controller of `scenario`, in the scenario's precision.
    pub fn new(scenario: &Scenario) -> Result<Controller, Error> {
        let inner = on_arm!(scenario, {}, |s,
                                           arm: A,
                                           N,
                                           Q|
         -> Result<Box<dyn Erased>, Error> {
            fn sized<T: Real, A: Arm<N, Q>, const N: usize, const Q: usize>(
                s: &Scenario,
                arm: &A,
            ) -> Result<Box<dyn Erased>, Error> {
                let controller = tsmc_core::Controller::new(arm.model::<T>(), s.config()?)
                    .map_err(|e| Error::Scenario(crate::ScenarioError::new(e.to_string())))?;
                Ok(Box::new(Sized {
                    controller,
                    reference: SineReference::new(s.reference::<N>()?),
                    used: arm.used_parameters(),
                }))
            }
            match s.precision {
                Precision::F32 => sized::<f32, A, N, Q>(s, &arm),
                Precision::F64 => sized::<f64, A, N, Q>(s, &arm),
            }
        })??;
        Ok(Controller {
            inner,
            joints: scenario.arm.joints(),
            parameters: scenario.arm.parameters(),
            precision: scenario.precision,
        })
    }

    /// Joints `N`.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Parameters `Q`.
    pub fn parameters(&self) -> usize {
        self.parameters
    }

    /// The scalar type it computes in.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// One step on the measurement `q`, `qd` at session time `t` (s), `dt` (s) after
    /// the previous step, the reference being the scenario's at `t` (in whole
    /// microseconds, as the node evaluates it: the same step as the ideal link's).
    pub fn step(&mut self, q: &[f64], qd: &[f64], t: f64, dt: f64) -> Result<StepOutput, Error> {
        self.inner.step_at(q, qd, t, dt)
    }

    /// One step with the reference given: `q_des`, `qd_des`, `qdd_des`.
    pub fn step_ref(
        &mut self,
        q: &[f64],
        qd: &[f64],
        q_des: &[f64],
        qd_des: &[f64],
        qdd_des: &[f64],
        dt: f64,
    ) -> Result<StepOutput, Error> {
        self.inner.step_ref([q, qd, q_des, qd_des, qdd_des], dt)
    }

    /// The scenario's reference `Θd`, `Θ̇d`, `Θ̈d` at `t` (as [`Controller::step`]
    /// uses it).
    pub fn reference(&self, t: f64) -> Result<[Vec<f64>; 3], Error> {
        Ok(self.inner.reference(Micros::checked("t", t)?))
    }

    /// The estimates `Â`.
    pub fn a_hat(&self) -> Vec<f64> {
        self.inner.a_hat()
    }

    /// Back to the state it was made in (`Â(0)`, filters empty).
    pub fn reset(&mut self) {
        self.inner.reset()
    }

    /// The model's torque regressor `Y(Θ, Θ̇, Θ̇r, Θ̈r)`, `N × Q`: `Y·A` is the
    /// arm's `M Θ̈r + C Θ̇r + G + F`.
    pub fn regressor(
        &self,
        q: &[f64],
        qd: &[f64],
        qd_r: &[f64],
        qdd_r: &[f64],
    ) -> Result<DMatrix<f64>, Error> {
        self.inner.regressor([q, qd, qd_r, qdd_r])
    }
}
