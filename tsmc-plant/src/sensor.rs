//! Encoder quantisation and seeded measurement noise.

use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// What the sensor does to the true state; everything off by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Encoder resolution in counts a revolution (`0`: no quantisation).
    pub encoder_counts: u32,
    /// Standard deviation of white noise on positions (rad).
    pub position_noise: f64,
    /// Standard deviation of white noise on velocities (rad/s).
    pub velocity_noise: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

/// The sensor model: quantise positions to the encoder's step, add seeded Gaussian
/// noise. Velocities are not quantised (a tachometer or an observer is assumed).
#[derive(Debug, Clone)]
pub struct Sensor {
    config: SensorConfig,
    rng: ChaCha8Rng,
}

impl Sensor {
    /// A sensor seeded from `config.seed`.
    pub fn new(config: SensorConfig) -> Self {
        Sensor {
            config,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
        }
    }

    /// The measured `(Θ, Θ̇)` of the true state.
    pub fn measure<const N: usize>(
        &mut self,
        q: &SVector<f64, N>,
        qd: &SVector<f64, N>,
    ) -> (SVector<f64, N>, SVector<f64, N>) {
        let c = self.config;
        let mut qm = *q;
        if c.encoder_counts > 0 {
            let step = core::f64::consts::TAU / f64::from(c.encoder_counts);
            qm = qm.map(|x| (x / step).round() * step);
        }
        let mut qdm = *qd;
        if c.position_noise > 0.0 {
            if let Ok(n) = Normal::new(0.0, c.position_noise) {
                qm = qm.map(|x| x + n.sample(&mut self.rng));
            }
        }
        if c.velocity_noise > 0.0 {
            if let Ok(n) = Normal::new(0.0, c.velocity_noise) {
                qdm = qdm.map(|x| x + n.sample(&mut self.rng));
            }
        }
        (qm, qdm)
    }
}
