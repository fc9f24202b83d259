//! [`Plant`]: the scenario's simulated arm (its dynamics, friction, disturbance,
//! payload, actuator limits, sensor), stepped by the caller.

use nalgebra::DMatrix;

use super::{finite, vector};
use crate::scenario::arm::Arm;
use crate::scenario::Scenario;
use crate::Error;

/// The sized plant behind [`Plant`].
trait Erased: Send + Sync {
    fn apply(&mut self, tau: &[f64]) -> Result<(), Error>;
    fn advance_to(&mut self, t: f64) -> Result<(), Error>;
    fn time(&self) -> f64;
    fn state(&self) -> [Vec<f64>; 2];
    fn measure(&mut self) -> [Vec<f64>; 2];
    fn torque(&self) -> Vec<f64>;
    fn energy(&self) -> f64;
    fn terms(&self, q: &[f64], qd: &[f64]) -> Result<Terms, Error>;
    fn parameters(&self) -> Vec<f64>;
}

/// The rigid-body terms of the equation of motion at one state, `N × N` and `N`.
#[derive(Debug, Clone, PartialEq)]
pub struct Terms {
    /// `M(Θ)`.
    pub mass_matrix: DMatrix<f64>,
    /// `C(Θ, Θ̇)` (with `Ṁ − 2C` skew-symmetric).
    pub coriolis: DMatrix<f64>,
    /// `G(Θ)`.
    pub gravity: Vec<f64>,
    /// The modelled viscous friction `F(Θ̇)`.
    pub friction: Vec<f64>,
}

struct Sized<A, const N: usize, const Q: usize> {
    plant: tsmc_plant::Plant<A, N>,
    parameters: Vec<f64>,
}

impl<A: Arm<N, Q> + Send, const N: usize, const Q: usize> Erased for Sized<A, N, Q> {
    fn apply(&mut self, tau: &[f64]) -> Result<(), Error> {
        self.plant.set_torque(vector::<N>("tau", tau)?);
        Ok(())
    }

    fn advance_to(&mut self, t: f64) -> Result<(), Error> {
        let now = self.plant.time();
        let t = finite("t", t)?;
        // the same bound as a scenario's period: at most 1 s a call, so that a slip of
        // the caller cannot ask for an unbounded integration
        if !(t >= now && t - now <= 1.0) {
            return Err(Error::Input {
                field: "t".into(),
                message: format!(
                    "{t} s given, must be from the plant's time {now} s to 1 s past it"
                ),
            });
        }
        self.plant.advance_to(t);
        Ok(())
    }

    fn time(&self) -> f64 {
        self.plant.time()
    }

    fn state(&self) -> [Vec<f64>; 2] {
        let s = self.plant.state();
        [
            s.q.iter().copied().collect(),
            s.qd.iter().copied().collect(),
        ]
    }

    fn measure(&mut self) -> [Vec<f64>; 2] {
        let (q, qd) = self.plant.measure();
        [q.iter().copied().collect(), qd.iter().copied().collect()]
    }

    fn torque(&self) -> Vec<f64> {
        self.plant.torque().iter().copied().collect()
    }

    fn energy(&self) -> f64 {
        self.plant.energy()
    }

    fn terms(&self, q: &[f64], qd: &[f64]) -> Result<Terms, Error> {
        let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
        let arm = self.plant.arm();
        let m = arm.mass_matrix(&q);
        let c = arm.coriolis(&q, &qd);
        Ok(Terms {
            mass_matrix: DMatrix::from_fn(N, N, |i, j| m[(i, j)]),
            coriolis: DMatrix::from_fn(N, N, |i, j| c[(i, j)]),
            gravity: arm.gravity(&q).iter().copied().collect(),
            friction: arm.friction(&qd).iter().copied().collect(),
        })
    }

    fn parameters(&self) -> Vec<f64> {
        self.parameters.clone()
    }
}

/// The simulated arm of a scenario, at its initial state, stepped by the caller.
///
/// ```
/// use tsmc_hil::dynamic::Plant;
/// use tsmc_hil::Scenario;
///
/// let mut p = Plant::new(&Scenario::section4())?;
/// let e0 = p.energy();
/// p.step(&[0.0, 0.0], 0.001)?; // free motion under gravity and friction
/// assert!(p.energy() <= e0 + 1e-9);
/// assert_eq!(p.step(&[0.0], 0.001).unwrap_err().field(), Some("tau"));
/// # Ok::<(), tsmc_hil::Error>(())
/// ```
pub struct Plant {
    inner: Box<dyn Erased>,
    joints: usize,
}

impl std::fmt::Debug for Plant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Plant")
            .field("joints", &self.joints)
            .field("time", &self.time())
            .finish_non_exhaustive()
    }
}

impl Plant {
    /// The plant of `scenario` at its initial state, time 0.
    pub fn new(scenario: &Scenario) -> Result<Plant, Error> {
        let inner = on_arm!(scenario, {}, |s,
                                           arm: A,
                                           N,
                                           Q|
         -> Result<Box<dyn Erased>, Error> {
            let used = arm.used_parameters();
            let parameters = arm.parameters().iter().take(used).copied().collect();
            let plant = tsmc_plant::Plant::new(s.plant_config(arm)?);
            Ok(Box::new(Sized::<A, N, Q> { plant, parameters }))
        })??;
        Ok(Plant {
            inner,
            joints: scenario.arm.joints(),
        })
    }

    /// Joints `N`.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// Applies `tau` (N m; clipped by the actuator limit, if any) for `dt` seconds
    /// (`0 < dt ≤ 1`); on an error nothing changed.
    pub fn step(&mut self, tau: &[f64], dt: f64) -> Result<(), Error> {
        let dt = finite("dt", dt)?;
        if !(dt > 0.0 && dt <= 1.0) {
            return Err(Error::Input {
                field: "dt".into(),
                message: format!("{dt} s given, must be > 0 and ≤ 1 s"),
            });
        }
        let torque = self.inner.torque();
        self.inner.apply(tau)?;
        let t = self.inner.time() + dt;
        self.inner.advance_to(t).inspect_err(|_| {
            let _ = self.inner.apply(&torque);
        })
    }

    /// Sets the torque held from now on (N m).
    pub fn apply(&mut self, tau: &[f64]) -> Result<(), Error> {
        self.inner.apply(tau)
    }

    /// Integrates to simulated time `t` (s; at most 1 s ahead) under the held torque:
    /// with [`Plant::apply`], the closed loop exactly as the runner drives it
    /// (`advance_to((k + 1)·Ts)`).
    pub fn advance_to(&mut self, t: f64) -> Result<(), Error> {
        self.inner.advance_to(t)
    }

    /// Simulated time since the start (s).
    pub fn time(&self) -> f64 {
        self.inner.time()
    }

    /// The true state `[Θ, Θ̇]`.
    pub fn state(&self) -> [Vec<f64>; 2] {
        self.inner.state()
    }

    /// A measurement `[Θ, Θ̇]` through the scenario's sensor (noise, quantisation;
    /// its random stream advances).
    pub fn measure(&mut self) -> [Vec<f64>; 2] {
        self.inner.measure()
    }

    /// The torque being applied.
    pub fn torque(&self) -> Vec<f64> {
        self.inner.torque()
    }

    /// Total mechanical energy (J).
    pub fn energy(&self) -> f64 {
        self.inner.energy()
    }

    /// `M`, `C`, `G` and `F` of the arm (without the payload schedule) at `q`, `qd`.
    pub fn terms(&self, q: &[f64], qd: &[f64]) -> Result<Terms, Error> {
        self.inner.terms(q, qd)
    }

    /// The true parameter vector `A` of the controller's model, from the physical
    /// parameters.
    pub fn parameters(&self) -> Vec<f64> {
        self.inner.parameters()
    }
}
