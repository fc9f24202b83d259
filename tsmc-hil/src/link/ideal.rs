//! The ideal link: the controller stepped in place, no delay, no loss; and the one
//! rule by which a sample becomes a controller step (shared with the emulated node's
//! arithmetic, so the two are bit-identical on an instantaneous wire).

use nalgebra::SVector;
use tsmc_core::{
    ArmModel, Config, Controller, Measurement, Output, Real, ReferencePoint, SumOfSines,
};
use tsmc_proto::node::{Reference, SineReference};

use super::{time_us, Diagnostics, Link, Reply, Sample};
use crate::Error;

/// The controller stepped in place: the command arrives at the sample instant.
#[derive(Debug, Clone)]
pub struct IdealLink<T: Real, M, const N: usize, const Q: usize> {
    controller: Controller<T, M, N, Q>,
    reference: SineReference<N, 2>,
    last_us: Option<u64>,
    period_us: u64,
    last_refusal: Option<tsmc_core::Error>,
    recorder: Option<std::sync::Arc<crate::link::record::Recorder>>,
}

impl<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize> IdealLink<T, M, N, Q> {
    /// A link around a new controller for `model`.
    pub fn new(
        model: M,
        config: Config<T, N, Q>,
        reference: SumOfSines<f64, N, 2>,
        period: f64,
    ) -> Result<Self, Error> {
        let controller = Controller::new(model, config).map_err(|e| Error::Link(e.to_string()))?;
        Ok(IdealLink {
            controller,
            reference: SineReference::new(reference),
            last_us: None,
            period_us: time_us(period),
            last_refusal: None,
            recorder: None,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<T, M, N, Q> {
        &self.controller
    }
}

/// Steps `controller` on a sample exactly as the node does (tsmc-proto): time in whole
/// microseconds, `dt` from their difference, the reference evaluated by the node's
/// [`Reference`] rule; converts the output to a reply arriving at `arrival`.
pub fn step_controller<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize>(
    controller: &mut Controller<T, M, N, Q>,
    reference: &SineReference<N, 2>,
    sample: &Sample<N>,
    dt_us: u64,
    arrival: f64,
) -> Result<Reply<N, Q>, tsmc_core::Error> {
    let rt: ReferencePoint<T, N> = reference.at(time_us(sample.t));
    let to_t = |v: &SVector<f64, N>| v.map(T::of);
    let to_f = |v: &SVector<T, N>| v.map(|x| x.to_f64());
    let m = Measurement {
        q: to_t(&sample.q),
        qd: to_t(&sample.qd),
    };
    let dt = tsmc_proto::node::dt_seconds::<T>(u32::try_from(dt_us).unwrap_or(u32::MAX));
    let out = controller.step(&m, &rt, dt)?;
    Ok(Reply {
        seq: sample.seq,
        arrival,
        torque: to_f(&out.torque),
        diagnostics: Some(diagnostics_of(&out, &controller.a_hat())),
        telemetry: None,
        status: 0,
    })
}

/// The diagnostics of a controller output, in `f64`.
pub fn diagnostics_of<T: Real, const N: usize, const Q: usize>(
    out: &Output<T, N, Q>,
    a_hat: &SVector<T, Q>,
) -> Diagnostics<N, Q> {
    let to_f = |v: &SVector<T, N>| v.map(|x| x.to_f64());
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

impl<T: Real, M: ArmModel<T, N, Q>, const N: usize, const Q: usize> Link<N, Q>
    for IdealLink<T, M, N, Q>
{
    fn exchange(
        &mut self,
        sample: &Sample<N>,
        _next_t: f64,
        replies: &mut Vec<Reply<N, Q>>,
    ) -> Result<(), Error> {
        let first = replies.len();
        let now = time_us(sample.t);
        let dt_us = self
            .last_us
            .map_or(self.period_us, |t0| now.saturating_sub(t0));
        match step_controller(
            &mut self.controller,
            &self.reference,
            sample,
            dt_us,
            sample.t,
        ) {
            Ok(reply) => {
                self.last_us = Some(now);
                replies.push(reply);
            }
            // as the node does: the safe torque, flagged REJECTED, the controller's
            // state unchanged; the runner counts it and reports the reason
            Err(e) => {
                self.last_refusal = Some(e);
                replies.push(Reply::zero_torque(sample, tsmc_proto::status::REJECTED));
            }
        }
        if let Some(r) = &self.recorder {
            // the wire's form of the exchange: the measurement and the command
            use crate::link::record::Direction;
            let m = tsmc_proto::Message::<N, Q>::Measurement(sample.to_wire());
            r.frame(
                Direction::ToNode,
                sample.t,
                &crate::link::frame_bytes(sample.seq, &m),
            );
            for reply in &replies[first..] {
                let c = tsmc_proto::Message::<N, Q>::Command(tsmc_proto::Command {
                    torque: reply.torque.map(|x| x as f32).into(),
                    status: reply.status,
                });
                r.frame(
                    Direction::ToHost,
                    reply.arrival,
                    &crate::link::frame_bytes(reply.seq, &c),
                );
            }
        }
        Ok(())
    }

    fn record(&mut self, recorder: Option<std::sync::Arc<crate::link::record::Recorder>>) {
        if let Some(r) = &recorder {
            // the handshake a node would need to run this controller (its watchdog
            // parked: the ideal link has no timer), so that the recording replays
            use crate::link::record::Direction;
            let hello = tsmc_proto::node::hello_of(
                self.controller.config(),
                u32::try_from(self.period_us).unwrap_or(u32::MAX),
                u16::MAX,
                0,
            );
            let t = 0.0; // before the first sample, as the serial links' handshakes
            r.frame(
                Direction::ToNode,
                t,
                &crate::link::frame_bytes(0, &tsmc_proto::Message::Hello(hello)),
            );
            r.frame(
                Direction::ToHost,
                t,
                &crate::link::frame_bytes(0, &tsmc_proto::Message::<N, Q>::HelloAck),
            );
        }
        self.recorder = recorder;
    }

    fn name(&self) -> &'static str {
        "ideal"
    }

    fn refusal(&self) -> Option<String> {
        self.last_refusal.map(|e| e.to_string())
    }
}
