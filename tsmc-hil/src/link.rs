//! The path from the plant's sensors to the controller and back, as a trait.
//!
//! The runner does not know what stands between the measurement and the torque: the
//! [`IdealLink`] steps the controller in place (no delay, no loss); the serial links
//! put framing, a baud rate and faults in between. Each returns the commands that
//! reach the plant, with the instant they arrive.

use nalgebra::{SMatrix, SVector, Vector2};
use tsmc_core::{
    ArmModel, Config, Controller, Measurement, Output, Real, ReferencePoint, SumOfSines, TwoLink,
};
use tsmc_proto::node::Reference;

/// What the plant side sends each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Sequence number (the period index).
    pub seq: u32,
    /// Sample time (s).
    pub t: f64,
    /// Measured positions.
    pub q: Vector2<f64>,
    /// Measured velocities.
    pub qd: Vector2<f64>,
}

impl Sample {
    /// The Measurement frame's body for this sample: time in whole µs, f32 values.
    pub fn to_wire(&self) -> tsmc_proto::Measurement<2> {
        tsmc_proto::Measurement {
            time_us: time_us(self.t),
            q: [self.q[0] as f32, self.q[1] as f32],
            qd: [self.qd[0] as f32, self.qd[1] as f32],
        }
    }
}

/// What the controller reports besides the torque (the ideal link has it every period;
/// a serial link only what its telemetry carries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnostics {
    /// Sliding variable.
    pub s: Vector2<f64>,
    /// Filtered prediction error.
    pub e_f: f64,
    /// The estimate `Â` after the step.
    pub a_hat: SVector<f64, 7>,
    /// `Y Â`.
    pub equivalent: Vector2<f64>,
    /// `Θ̈r`.
    pub qdd_r: Vector2<f64>,
    /// Filtered regressor `W`.
    pub w: SVector<f64, 7>,
    /// Torque regressor `Y`.
    pub regressor: SMatrix<f64, 2, 7>,
    /// The guard acted.
    pub guarded: bool,
}

/// A command as it reaches the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reply {
    /// The sample it answers.
    pub seq: u32,
    /// When it reaches the plant (s).
    pub arrival: f64,
    /// The torque.
    pub torque: Vector2<f64>,
    /// Diagnostics, where the link carries them (the ideal link, every period).
    pub diagnostics: Option<Diagnostics>,
    /// Telemetry, where a serial link carried it this period: `S`, `e_f`, `Â`.
    pub telemetry: Option<Telemetry>,
}

impl From<&tsmc_proto::Telemetry<2, 7>> for Telemetry {
    fn from(t: &tsmc_proto::Telemetry<2, 7>) -> Self {
        Telemetry {
            s: Vector2::new(f64::from(t.s[0]), f64::from(t.s[1])),
            e_f: f64::from(t.e_f),
            a_hat: SVector::<f64, 7>::from(t.a_hat.map(f64::from)),
        }
    }
}

/// The value at quantile `p` (0–1) of `sorted` (nearest rank), or `T::default()` when
/// empty.
pub fn quantile<T: Copy + Default>(sorted: &[T], p: f64) -> T {
    if sorted.is_empty() {
        return T::default();
    }
    let i = ((sorted.len() as f64 - 1.0) * p.clamp(0.0, 1.0)).round() as usize;
    sorted.get(i).copied().unwrap_or_default()
}

/// The part of the diagnostics a serial link's telemetry frame carries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// Sliding variable.
    pub s: Vector2<f64>,
    /// Filtered prediction error.
    pub e_f: f64,
    /// `Â`.
    pub a_hat: SVector<f64, 7>,
}

/// An error that ends a run.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkError(pub String);

impl std::fmt::Display for LinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for LinkError {}

/// The path measurement → controller → torque.
pub trait Link {
    /// Sends `sample`; pushes onto `replies` every command that reaches the plant in
    /// `[sample.t, next_t)`, in order of arrival.
    fn exchange(
        &mut self,
        sample: &Sample,
        next_t: f64,
        replies: &mut Vec<Reply>,
    ) -> Result<(), LinkError>;

    /// A short name for reports.
    fn name(&self) -> &'static str;

    /// Link statistics for the report, where the link has any.
    fn stats(&self) -> Option<crate::emulated::LinkStats> {
        None
    }
}

/// The controller stepped in place: the command arrives at the sample instant.
#[derive(Debug, Clone)]
pub struct IdealLink<T: Real> {
    controller: Controller<T, TwoLink<T>, 2, 7>,
    reference: SumOfSines<f64, 2, 2>,
    last_us: Option<u32>,
    period_us: u32,
}

impl<T: Real> IdealLink<T>
where
    TwoLink<T>: ArmModel<T, 2, 7>,
{
    /// A link around a new controller.
    pub fn new(
        config: Config<T, 2, 7>,
        g: f64,
        reference: SumOfSines<f64, 2, 2>,
        period: f64,
    ) -> Result<Self, LinkError> {
        let controller = Controller::new(TwoLink { g: T::of(g) }, config)
            .map_err(|e| LinkError(e.to_string()))?;
        Ok(IdealLink {
            controller,
            reference,
            last_us: None,
            period_us: time_us(period),
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<T, TwoLink<T>, 2, 7> {
        &self.controller
    }
}

/// A sample time in whole microseconds, as the wire carries it.
pub fn time_us(t: f64) -> u32 {
    (t * 1e6).round() as u32
}

/// Steps `controller` on a sample exactly as the node does (tsmc-proto): time in whole
/// microseconds, `dt` from their difference, the reference evaluated by the node's
/// [`Reference`] rule; converts the output to a reply arriving at `arrival`.
pub fn step_controller<T: Real>(
    controller: &mut Controller<T, TwoLink<T>, 2, 7>,
    reference: &SumOfSines<f64, 2, 2>,
    sample: &Sample,
    dt_us: u32,
    arrival: f64,
) -> Result<Reply, tsmc_core::Error>
where
    TwoLink<T>: ArmModel<T, 2, 7>,
{
    let rt: ReferencePoint<T, 2> = reference.at(time_us(sample.t));
    let to_t = |v: &Vector2<f64>| v.map(T::of);
    let to_f = |v: &Vector2<T>| v.map(|x| x.to_f64());
    let m = Measurement {
        q: to_t(&sample.q),
        qd: to_t(&sample.qd),
    };
    let out = controller.step(&m, &rt, T::of(f64::from(dt_us) * 1e-6))?;
    Ok(Reply {
        seq: sample.seq,
        arrival,
        torque: to_f(&out.torque),
        diagnostics: Some(diagnostics_of(&out, &controller.a_hat())),
        telemetry: None,
    })
}

/// The diagnostics of a controller output, in `f64`.
pub fn diagnostics_of<T: Real>(out: &Output<T, 2, 7>, a_hat: &SVector<T, 7>) -> Diagnostics {
    let to_f = |v: &Vector2<T>| v.map(|x| x.to_f64());
    Diagnostics {
        s: to_f(&out.s),
        e_f: out.e_f.to_f64(),
        a_hat: a_hat.map(|x| x.to_f64()),
        equivalent: to_f(&out.equivalent),
        qdd_r: to_f(&out.qdd_r),
        w: out.w.map(|x| x.to_f64()),
        regressor: out.regressor.map(|x| x.to_f64()),
        guarded: out.flags.guarded,
    }
}

impl<T: Real> Link for IdealLink<T>
where
    TwoLink<T>: ArmModel<T, 2, 7>,
{
    fn exchange(
        &mut self,
        sample: &Sample,
        _next_t: f64,
        replies: &mut Vec<Reply>,
    ) -> Result<(), LinkError> {
        let now = time_us(sample.t);
        let dt_us = self.last_us.map_or(self.period_us, |t0| now - t0);
        let reply = step_controller(
            &mut self.controller,
            &self.reference,
            sample,
            dt_us,
            sample.t,
        )
        .map_err(|e| LinkError(format!("controller rejected sample {}: {e}", sample.seq)))?;
        self.last_us = Some(now);
        replies.push(reply);
        Ok(())
    }

    fn name(&self) -> &'static str {
        "ideal"
    }
}
