//! The safety envelope of a robot's axis, and experiments planned inside it.
//!
//! A sin(ωt) has peak speed Aω and peak acceleration Aω² (and so do its sampled finite differences,
//! since |sin a − sin b| ≤ |a − b|): the planned amplitude is the requested one, lowered until all
//! three limits hold.

use serde::{Deserialize, Serialize};
use shareguard::experiment::{DurationPolicy, ExperimentPlan};

use crate::text::number;

/// What one robot may be asked to fly on one axis. Units: the axis' (m), s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Envelope {
    /// Largest |r(t)|.
    pub max_amplitude: f64,
    /// Largest |ṙ(t)|, per second.
    pub max_velocity: f64,
    /// Largest |r̈(t)|, per second².
    pub max_acceleration: f64,
    /// Longest experiment (settle plus fit window), s.
    pub max_duration_s: f64,
}

/// Why no experiment can be planned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EnvelopeError {
    #[error("envelope field `{field}` = {} must be finite and > 0", number(*.value))]
    Invalid { field: &'static str, value: f64 },
    #[error("at {} rad/s the envelope allows an amplitude of {} only, below the minimum {} (limited by {limit}); raise the envelope, narrow the band or lower `min_amplitude`", number(*.omega), number(*.allowed), number(*.minimum))]
    AmplitudeTooSmall {
        omega: f64,
        allowed: f64,
        minimum: f64,
        limit: &'static str,
    },
    #[error("the experiment at {} rad/s lasts {} s, longer than the envelope's {} s (its settle time and periods are set by the duration policy)", number(*.omega), number(*.duration), number(*.max))]
    TooLong { omega: f64, duration: f64, max: f64 },
}

impl Envelope {
    pub fn validate(&self) -> Result<(), EnvelopeError> {
        for (field, value) in [
            ("max_amplitude", self.max_amplitude),
            ("max_velocity", self.max_velocity),
            ("max_acceleration", self.max_acceleration),
            ("max_duration_s", self.max_duration_s),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(EnvelopeError::Invalid { field, value });
            }
        }
        Ok(())
    }

    /// The largest amplitude allowed at ω, and the limit that sets it.
    pub fn amplitude_at(&self, omega: f64) -> (f64, &'static str) {
        [
            (self.max_amplitude, "max_amplitude"),
            (self.max_velocity / omega, "max_velocity"),
            (self.max_acceleration / (omega * omega), "max_acceleration"),
        ]
        .into_iter()
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("three limits")
    }

    /// The plan at ω from `policy`, its amplitude min(`requested`, what the envelope allows); refused
    /// when that is below `minimum` or the experiment outlasts `max_duration_s`.
    pub fn plan(
        &self,
        policy: &DurationPolicy,
        omega: f64,
        requested: f64,
        minimum: f64,
    ) -> Result<ExperimentPlan, EnvelopeError> {
        self.validate()?;
        let (allowed, limit) = self.amplitude_at(omega);
        if allowed < minimum {
            return Err(EnvelopeError::AmplitudeTooSmall {
                omega,
                allowed,
                minimum,
                limit,
            });
        }
        let plan = policy.plan(omega, requested.min(allowed));
        if plan.duration_s() > self.max_duration_s {
            return Err(EnvelopeError::TooLong {
                omega,
                duration: plan.duration_s(),
                max: self.max_duration_s,
            });
        }
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every plan it gives lies inside the envelope, sampled as it will be flown.
        #[test]
        fn planned_experiments_lie_inside_the_envelope(
            max_amplitude in 0.01f64..2.0,
            max_velocity in 0.01f64..5.0,
            max_acceleration in 0.01f64..20.0,
            max_duration_s in 130.0f64..600.0,
            low in 0.2f64..2.0,
            width in 0.1f64..20.0,
            fraction in 0.0f64..1.0,
            requested in 0.01f64..1.0,
        ) {
            let envelope = Envelope { max_amplitude, max_velocity, max_acceleration, max_duration_s };
            let omega = low + fraction * width;
            let policy = DurationPolicy::default();
            let plan = envelope.plan(&policy, omega, requested, 0.0);
            prop_assert!(plan.is_ok(), "{plan:?}");
            if let Ok(plan) = plan {
                let r = plan.reference();
                let dt = plan.sample_period_s;
                let slack = 1.0 + 1e-12;
                prop_assert!(r.iter().all(|v| v.abs() <= max_amplitude * slack));
                prop_assert!(r.windows(2).all(|w| (w[1] - w[0]).abs() / dt <= max_velocity * slack));
                prop_assert!(r
                    .windows(3)
                    .all(|w| (w[2] - 2.0 * w[1] + w[0]).abs() / (dt * dt) <= max_acceleration * slack));
                prop_assert!(plan.duration_s() <= max_duration_s);
                prop_assert!(plan.amplitude <= requested);
            }
        }
    }

    #[test]
    fn refusals_name_the_limit() {
        let envelope = Envelope {
            max_amplitude: 0.5,
            max_velocity: 1.0,
            max_acceleration: 2.0,
            max_duration_s: 30.0,
        };
        let policy = DurationPolicy::default();
        let plan = envelope.plan(&policy, 4.0, 0.25, 0.05).unwrap();
        assert!((plan.amplitude - 0.125).abs() < 1e-12);
        match envelope.plan(&policy, 10.0, 0.25, 0.05) {
            Err(EnvelopeError::AmplitudeTooSmall { limit, .. }) => {
                assert_eq!(limit, "max_acceleration")
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            envelope.plan(&policy, 0.1, 0.25, 0.05),
            Err(EnvelopeError::TooLong { .. })
        ));
        let bad = Envelope {
            max_velocity: f64::NAN,
            ..envelope
        };
        assert!(matches!(
            bad.plan(&policy, 1.0, 0.25, 0.05),
            Err(EnvelopeError::Invalid {
                field: "max_velocity",
                ..
            })
        ));
    }
}
