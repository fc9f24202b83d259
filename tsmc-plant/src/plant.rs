//! The arm in time: integration with substeps, the held torque, and the imperfections.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::integrator::Axpy;
use crate::{rk4_step, Dynamics, Sensor, SensorConfig, Terms, TwoLinkArm};

/// A bounded disturbance torque `D_i(t) = amplitude_i sin(omega_i t + phase_i)`, entering
/// (1) as `T = MΘ̈ + CΘ̇ + G + F + D`; `‖D‖∞ ≤ max amplitude`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance<const N: usize> {
    /// Amplitudes (N m).
    pub amplitude: SVector<f64, N>,
    /// Angular frequencies (rad/s).
    pub omega: SVector<f64, N>,
    /// Phases (rad).
    pub phase: SVector<f64, N>,
}

impl<const N: usize> Disturbance<N> {
    /// `D(t)`.
    pub fn at(&self, t: f64) -> SVector<f64, N> {
        self.amplitude
            .zip_zip_map(&self.omega, &self.phase, |a, w, p| a * (w * t + p).sin())
    }
}

/// A point mass added at the tip of the last link at a given time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadChange {
    /// When (s).
    pub time: f64,
    /// Mass (kg).
    pub mass: f64,
}

/// Everything the plant is built from. Every imperfection is off in
/// [`PlantConfig::section4`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig<A, const N: usize> {
    /// The arm.
    pub arm: A,
    /// Initial positions.
    pub q0: SVector<f64, N>,
    /// Initial velocities.
    pub qd0: SVector<f64, N>,
    /// The longest RK4 step; intervals are split into equal substeps no longer than it.
    pub max_substep: f64,
    /// Bounded disturbance torque.
    pub disturbance: Option<Disturbance<N>>,
    /// Coulomb friction levels (N m), unmodelled by the controller; smoothed as
    /// `f_c tanh(θ̇/coulomb_velocity)` so the integrator sees a Lipschitz right-hand side.
    pub coulomb: SVector<f64, N>,
    /// Velocity scale of the Coulomb smoothing (rad/s).
    pub coulomb_velocity: f64,
    /// A payload added at a given time.
    pub payload: Option<PayloadChange>,
    /// Actuator limits `|τ_i| ≤ limit_i`.
    pub torque_limit: Option<SVector<f64, N>>,
    /// The sensor.
    pub sensor: SensorConfig,
}

impl PlantConfig<TwoLinkArm, 2> {
    /// The arm of Section 4 at rest at `Θ = 0`, no imperfection, substeps of 0.1 ms.
    pub fn section4() -> Self {
        PlantConfig {
            arm: TwoLinkArm::section4(),
            q0: SVector::<f64, 2>::zeros(),
            qd0: SVector::<f64, 2>::zeros(),
            max_substep: 1e-4,
            disturbance: None,
            coulomb: SVector::<f64, 2>::zeros(),
            coulomb_velocity: 1e-2,
            payload: None,
            torque_limit: None,
            sensor: SensorConfig::default(),
        }
    }
}

/// Work done on the arm since the start (J).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Work {
    /// `∫ τᵀΘ̇ dt`, by the motors.
    pub motor: f64,
    /// `∫ F_totalᵀΘ̇ dt`, lost to friction (viscous and Coulomb).
    pub friction: f64,
    /// `∫ Dᵀ Θ̇ dt`, absorbed by the disturbance.
    pub disturbance: f64,
}

/// The true state of an `N`-joint arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State<const N: usize> {
    /// Joint positions (rad).
    pub q: SVector<f64, N>,
    /// Joint velocities (rad/s).
    pub qd: SVector<f64, N>,
}

/// The integrated state: positions, velocities and the three work integrals.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Full<const N: usize> {
    q: SVector<f64, N>,
    qd: SVector<f64, N>,
    work: SVector<f64, 3>,
}

impl<const N: usize> Axpy for Full<N> {
    fn axpy(&self, a: f64, d: &Self) -> Self {
        Full {
            q: self.q + d.q * a,
            qd: self.qd + d.qd * a,
            work: self.work + d.work * a,
        }
    }
}

/// The simulated arm.
#[derive(Debug, Clone)]
pub struct Plant<A, const N: usize> {
    config: PlantConfig<A, N>,
    arm: A,
    t: f64,
    x: Full<N>,
    torque: SVector<f64, N>,
    sensor: Sensor,
    payload_done: bool,
}

impl<A: Dynamics<N> + Clone, const N: usize> Plant<A, N> {
    /// The plant at its initial state, `t = 0`, zero torque.
    pub fn new(config: PlantConfig<A, N>) -> Self {
        Plant {
            arm: config.arm.clone(),
            t: 0.0,
            x: Full {
                q: config.q0,
                qd: config.qd0,
                work: SVector::<f64, 3>::zeros(),
            },
            torque: SVector::<f64, N>::zeros(),
            sensor: Sensor::new(config.sensor),
            payload_done: false,
            config,
        }
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The true state.
    pub fn state(&self) -> State<N> {
        State {
            q: self.x.q,
            qd: self.x.qd,
        }
    }

    /// The arm as it is now (after a payload change, with the payload).
    pub fn arm(&self) -> &A {
        &self.arm
    }

    /// The torque being applied (after the actuator limits).
    pub fn torque(&self) -> SVector<f64, N> {
        self.torque
    }

    /// The work integrals since `t = 0`.
    pub fn work(&self) -> Work {
        Work {
            motor: self.x.work[0],
            friction: self.x.work[1],
            disturbance: self.x.work[2],
        }
    }

    /// Mechanical energy of the arm now.
    pub fn energy(&self) -> f64 {
        self.arm.energy(&self.x.q, &self.x.qd)
    }

    /// The disturbance torque now (zero when none is configured).
    pub fn disturbance(&self) -> SVector<f64, N> {
        self.config
            .disturbance
            .map_or(SVector::<f64, N>::zeros(), |d| d.at(self.t))
    }

    /// The sensor's reading of the current state.
    pub fn measure(&mut self) -> (SVector<f64, N>, SVector<f64, N>) {
        self.sensor.measure(&self.x.q, &self.x.qd)
    }

    /// Applies `torque` from now on (zero-order hold), clipped to the actuator limits;
    /// non-finite entries are treated as zero (a motor driver ignores them).
    pub fn set_torque(&mut self, torque: SVector<f64, N>) {
        let mut t = torque.map(|x| if x.is_finite() { x } else { 0.0 });
        if let Some(l) = &self.config.torque_limit {
            t = t.zip_map(l, |x, l| x.clamp(-l, l));
        }
        self.torque = t;
    }

    /// The accelerations `Θ̈ = M⁻¹(τ − CΘ̇ − G − F − D)` at a state.
    pub fn acceleration(
        &self,
        t: f64,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.derivative(
            t,
            &Full {
                q: *q,
                qd: *qd,
                work: SVector::<f64, 3>::zeros(),
            },
        )
        .qd
    }

    /// The torque the arm needs now to follow the reference signals `(Θ̇r, Θ̈r)` of a
    /// Slotine–Li controller: `M Θ̈r + C Θ̇r + G + F + D`, with everything a controller's
    /// model lacks (Coulomb friction, the payload, the disturbance). With `Y A` the
    /// modelled part, `Y Â − required = Y Ã − D` is the mismatch the switching gain must
    /// dominate for the sliding condition to hold.
    pub fn required_torque(
        &self,
        qd_r: &SVector<f64, N>,
        qdd_r: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let Terms { m, c, g } = self.arm.terms(&self.x.q, &self.x.qd);
        m * qdd_r + c * qd_r + g + self.friction_total(&self.x.qd) + self.disturbance()
    }

    fn friction_total(&self, qd: &SVector<f64, N>) -> SVector<f64, N> {
        let viscous = self.arm.friction(qd);
        if self.config.coulomb.iter().all(|&c| c == 0.0) {
            return viscous; // skip the tanh calls when there is no Coulomb friction
        }
        let v = self.config.coulomb_velocity;
        viscous + self.config.coulomb.zip_map(qd, |fc, w| fc * (w / v).tanh())
    }

    fn derivative(&self, t: f64, x: &Full<N>) -> Full<N> {
        let m = self.arm.mass_matrix(&x.q);
        let f = self.friction_total(&x.qd);
        let d = self
            .config
            .disturbance
            .map_or(SVector::<f64, N>::zeros(), |d| d.at(t));
        let rhs = self.arm.remove_bias(&self.torque, &x.q, &x.qd) - f - d;
        // M is symmetric positive definite (property (i)), so Cholesky cannot fail for a
        // physical arm; a model that breaks (i) makes the state NaN, which the runner
        // reports, rather than a silently wrong motion.
        let qdd = match m.cholesky() {
            Some(c) => c.solve(&rhs),
            None => SVector::<f64, N>::repeat(f64::NAN),
        };
        Full {
            q: x.qd,
            qd: qdd,
            work: SVector::<f64, 3>::new(self.torque.dot(&x.qd), f.dot(&x.qd), d.dot(&x.qd)),
        }
    }

    fn integrate(&mut self, t_end: f64) {
        let span = t_end - self.t;
        if span <= 0.0 {
            return;
        }
        let n = (span / self.config.max_substep).ceil().max(1.0);
        let h = span / n;
        let t0 = self.t;
        for i in 0..(n as u64) {
            let t = t0 + h * i as f64;
            self.x = rk4_step(t, &self.x, h, |t, x| self.derivative(t, x));
        }
        self.t = t_end;
    }

    /// Integrates with the current torque up to `t_end` (no-op if not later than now),
    /// splitting at the payload change if one falls inside.
    pub fn advance_to(&mut self, t_end: f64) {
        if let Some(p) = self.config.payload {
            if !self.payload_done && p.time <= t_end {
                self.integrate(p.time);
                self.arm = self.arm.with_tip_payload(p.mass);
                self.payload_done = true;
            }
        }
        self.integrate(t_end);
    }
}
