//! The documented caps on the work one request may ask for, checked before any allocation.
//!
//! Every front end (CLI, study store) refuses a request beyond these with an error naming the key
//! or flag, so that no input can exhaust the machine. The README's "Limits" section lists them.

/// Samples in one sampled signal (a trajectory, a reference, a log): 2·10⁶ f64 are 16 MB.
pub const MAX_SIGNAL_SAMPLES: usize = 2_000_000;

/// Points of a frequency grid that a configuration may ask for (`grid_points`).
pub const MAX_GRID_POINTS: usize = 10_000;

/// Terms of one sum-of-sinusoids expression.
pub const MAX_TRAJECTORY_TERMS: usize = 1_000;

/// Terms × samples of one sampled trajectory: each sample evaluates every term once.
pub const MAX_TRAJECTORY_EVALUATIONS: usize = 200_000_000;

/// Seconds of one signal: a trajectory, an experiment (settle plus window), a flight.
pub const MAX_SIGNAL_SECONDS: f64 = 3_600.0;

/// The smallest sample period any input may set, s (1 MHz is beyond every logger).
pub const MIN_SAMPLE_PERIOD_S: f64 = 1e-6;

/// Polynomial degree of a numerator or denominator; beyond it roots lose all their digits.
pub const MAX_POLYNOMIAL_DEGREE: usize = 40;

/// Frequencies of a band W, rad/s: [`MIN_FREQUENCY_RAD_S`, `MAX_FREQUENCY_RAD_S`].
pub const MIN_FREQUENCY_RAD_S: f64 = 1e-6;
/// See [`MIN_FREQUENCY_RAD_S`].
pub const MAX_FREQUENCY_RAD_S: f64 = 1e9;

/// Iterations of Algorithm 1 (`max_iterations`).
pub const MAX_ITERATIONS: usize = 500;

/// Seconds of delay in a system.
pub const MAX_DELAY_S: f64 = 1e3;

/// Samples of a trajectory sampled on [0, T) at Δt, or an error saying which cap it breaks.
pub fn checked_sample_count(duration_s: f64, sample_period_s: f64) -> Result<usize, LimitError> {
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_SIGNAL_SECONDS) {
        return Err(LimitError::Duration(duration_s));
    }
    if !(sample_period_s.is_finite() && sample_period_s >= MIN_SAMPLE_PERIOD_S) {
        return Err(LimitError::SamplePeriod(sample_period_s));
    }
    let samples = (duration_s / sample_period_s).ceil();
    if samples > MAX_SIGNAL_SAMPLES as f64 {
        return Err(LimitError::Samples(samples));
    }
    Ok(samples as usize)
}

/// A request beyond one of the caps above.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("duration {0} s is outside (0, {MAX_SIGNAL_SECONDS}] s")]
    Duration(f64),
    #[error("sample period {0} s is below {MIN_SAMPLE_PERIOD_S} s or not finite")]
    SamplePeriod(f64),
    #[error("{0:.3e} samples exceed the limit of {MAX_SIGNAL_SAMPLES} per signal: shorten the signal or lengthen the sample period")]
    Samples(f64),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_counts_are_bounded_before_allocation() {
        assert_eq!(checked_sample_count(10.0, 0.001), Ok(10_000));
        assert!(matches!(
            checked_sample_count(1e9, 1.0),
            Err(LimitError::Duration(_))
        ));
        assert!(matches!(
            checked_sample_count(10.0, 1e-12),
            Err(LimitError::SamplePeriod(_))
        ));
        assert!(matches!(
            checked_sample_count(3000.0, 1e-3),
            Err(LimitError::Samples(_))
        ));
        assert!(checked_sample_count(f64::NAN, 0.01).is_err());
        assert!(checked_sample_count(10.0, f64::INFINITY).is_err());
    }
}
