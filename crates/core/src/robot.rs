//! Robots as the estimator's drivers see them: something that flies a sampled reference and returns
//! the sampled output, counting the seconds it flew.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use shareguard_lti::{simulate, LtiError, TransferFunction};

/// Why a robot could not fly a reference.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotError {
    #[error("robot `{robot}`: {message}")]
    Refused { robot: String, message: String },
    #[error("robot `{robot}`: {source}")]
    Simulation { robot: String, source: LtiError },
}

/// A baseline system that can be flown: reference in, output out, both sampled at Δt from t = 0,
/// starting at rest.
pub trait Robot {
    fn name(&self) -> &str;

    /// Flies `reference` (sampled every `sample_period` s) and returns the output at the same
    /// instants.
    fn run(&mut self, reference: &[f64], sample_period: f64) -> Result<Vec<f64>, RobotError>;

    /// Seconds of flight so far.
    fn seconds_flown(&self) -> f64;
}

/// A linear baseline system G(s) (delay included) under a zero-order-held reference, with seeded
/// Gaussian noise of standard deviation `noise_std` on every output sample.
pub struct LtiRobot {
    name: String,
    system: TransferFunction,
    noise: Normal<f64>,
    rng: ChaCha8Rng,
    seconds: f64,
}

impl LtiRobot {
    /// `noise_std` ≥ 0 in the output's units; the noise stream is fixed by `seed`.
    pub fn new(
        name: &str,
        system: TransferFunction,
        noise_std: f64,
        seed: u64,
    ) -> Result<Self, RobotError> {
        let refused = || RobotError::Refused {
            robot: name.into(),
            message: format!("noise standard deviation {noise_std} must be finite and ≥ 0"),
        };
        if !(noise_std.is_finite() && noise_std >= 0.0) {
            return Err(refused());
        }
        let noise = Normal::new(0.0, noise_std).map_err(|_| refused())?;
        Ok(Self {
            name: name.into(),
            system,
            noise,
            rng: ChaCha8Rng::seed_from_u64(seed),
            seconds: 0.0,
        })
    }

    pub fn system(&self) -> &TransferFunction {
        &self.system
    }
}

impl Robot for LtiRobot {
    fn name(&self) -> &str {
        &self.name
    }

    fn run(&mut self, reference: &[f64], sample_period: f64) -> Result<Vec<f64>, RobotError> {
        let mut output = simulate(&self.system, reference, sample_period).map_err(|source| {
            RobotError::Simulation {
                robot: self.name.clone(),
                source,
            }
        })?;
        for y in &mut output {
            *y += self.noise.sample(&mut self.rng);
        }
        self.seconds += reference.len() as f64 * sample_period;
        Ok(output)
    }

    fn seconds_flown(&self) -> f64 {
        self.seconds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeded_noise_and_flight_time() {
        let g = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let reference = vec![1.0; 500];
        let mut a = LtiRobot::new("a", g.clone(), 0.01, 7).unwrap();
        let mut b = LtiRobot::new("b", g.clone(), 0.01, 7).unwrap();
        let ya = a.run(&reference, 0.01).unwrap();
        assert_eq!(ya, b.run(&reference, 0.01).unwrap());
        assert!((a.seconds_flown() - 5.0).abs() < 1e-12);
        let clean = simulate(&g, &reference, 0.01).unwrap();
        let residual: Vec<f64> = ya.iter().zip(&clean).map(|(y, c)| y - c).collect();
        let std = (residual.iter().map(|r| r * r).sum::<f64>() / residual.len() as f64).sqrt();
        assert!((std - 0.01).abs() < 0.002, "{std}");
        assert!(LtiRobot::new("c", g, -1.0, 0).is_err());
    }
}
