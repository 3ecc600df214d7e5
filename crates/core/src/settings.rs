//! The valid range of every setting of Algorithm 1, checked in one place before any work.
//!
//! Front ends (the `certify` configuration, the study's TOML, Python) name their keys differently;
//! an [`InvalidSetting`] names the field as it is spelled in [`EstimatorConfig`]
//! (`duration.min_settle_s`, `convergence.max_iterations`, …) and the front end maps it to its key.

use crate::estimator::{ConvergenceOptions, EstimatorConfig};
use crate::experiment::DurationPolicy;
use crate::limits::{
    MAX_FREQUENCY_RAD_S, MAX_GRID_POINTS, MAX_ITERATIONS, MAX_SIGNAL_SAMPLES, MAX_SIGNAL_SECONDS,
    MIN_FREQUENCY_RAD_S, MIN_SAMPLE_PERIOD_S,
};

/// Samples per period at ω_max that the sinusoid fit needs at least.
pub const MIN_SAMPLES_PER_PERIOD: f64 = 8.0;
/// The largest excitation amplitude (in the axis' unit, m for a quadrotor).
pub const MAX_AMPLITUDE: f64 = 1e6;
/// The smallest excitation amplitude.
pub const MIN_AMPLITUDE: f64 = 1e-9;
/// The largest `settle_periods` and `periods`.
pub const MAX_PERIODS: f64 = 1_000.0;
/// The fewest grid points over W (the estimator's grid never has fewer).
pub const MIN_GRID_POINTS: usize = 8;
/// Sources of one estimator run: the paper's fleet has five; every iteration refits one Gaussian
/// process per source and flies every source once.
pub const MAX_SOURCES: usize = 64;

/// A setting outside its documented range: `field` as in [`EstimatorConfig`], and what is valid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {expected}")]
pub struct InvalidSetting {
    pub field: &'static str,
    pub value: String,
    pub expected: String,
}

fn invalid(
    field: &'static str,
    value: impl ToString,
    expected: impl Into<String>,
) -> InvalidSetting {
    InvalidSetting {
        field,
        value: value.to_string(),
        expected: expected.into(),
    }
}

pub use crate::text::number;

fn check_range(
    field: &'static str,
    value: f64,
    low: f64,
    high: f64,
    low_inclusive: bool,
) -> Result<(), InvalidSetting> {
    let above_low = if low_inclusive {
        value >= low
    } else {
        value > low
    };
    if value.is_finite() && above_low && value <= high {
        return Ok(());
    }
    let bracket = if low_inclusive { '[' } else { '(' };
    Err(invalid(
        field,
        number(value),
        format!(
            "give a finite number in {bracket}{}, {}]",
            number(low),
            number(high)
        ),
    ))
}

fn check_count(
    field: &'static str,
    value: usize,
    low: usize,
    high: usize,
) -> Result<(), InvalidSetting> {
    if (low..=high).contains(&value) {
        Ok(())
    } else {
        Err(invalid(
            field,
            value,
            format!("give a whole number from {low} to {high}"),
        ))
    }
}

/// W = [ω_min, ω_max] with MIN_FREQUENCY_RAD_S ≤ ω_min < ω_max ≤ MAX_FREQUENCY_RAD_S.
pub fn check_band(band: (f64, f64)) -> Result<(), InvalidSetting> {
    let (low, high) = band;
    let valid = low.is_finite()
        && high.is_finite()
        && low >= MIN_FREQUENCY_RAD_S
        && high <= MAX_FREQUENCY_RAD_S
        && low < high;
    if valid {
        Ok(())
    } else {
        Err(invalid(
            "band",
            format!("[{}, {}]", number(low), number(high)),
            format!(
                "give {} ≤ ω_min < ω_max ≤ {} rad/s",
                number(MIN_FREQUENCY_RAD_S),
                number(MAX_FREQUENCY_RAD_S)
            ),
        ))
    }
}

impl ConvergenceOptions {
    /// 0 < relative_tolerance ≤ 1; 2 ≤ max_iterations ≤ MAX_ITERATIONS; min_iterations from 1 to
    /// max_iterations; consecutive from 1 to max_iterations − 1 (so that convergence, which needs
    /// consecutive + 1 iterations, can be reached).
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        check_range(
            "convergence.relative_tolerance",
            self.relative_tolerance,
            0.0,
            1.0,
            false,
        )?;
        check_count(
            "convergence.max_iterations",
            self.max_iterations,
            2,
            MAX_ITERATIONS,
        )?;
        check_count(
            "convergence.min_iterations",
            self.min_iterations,
            1,
            self.max_iterations,
        )?;
        // Convergence compares consecutive + 1 iterations: fewer than max_iterations could never
        // converge.
        check_count(
            "convergence.consecutive",
            self.consecutive,
            1,
            self.max_iterations - 1,
        )
    }
}

impl DurationPolicy {
    /// Each field in its range, and the longest experiment over W (at ω_min) within
    /// MAX_SIGNAL_SECONDS and MAX_SIGNAL_SAMPLES; at least MIN_SAMPLES_PER_PERIOD samples per
    /// period at ω_max.
    pub fn validate(&self, band: (f64, f64)) -> Result<(), InvalidSetting> {
        check_range(
            "duration.min_settle_s",
            self.min_settle_s,
            0.0,
            MAX_SIGNAL_SECONDS,
            true,
        )?;
        check_range(
            "duration.settle_periods",
            self.settle_periods,
            0.0,
            MAX_PERIODS,
            true,
        )?;
        check_range("duration.periods", self.periods, 1.0, MAX_PERIODS, true)?;
        check_range(
            "duration.min_window_s",
            self.min_window_s,
            0.0,
            MAX_SIGNAL_SECONDS,
            true,
        )?;
        let (low, high) = band;
        let finest_period = 2.0 * std::f64::consts::PI / high / MIN_SAMPLES_PER_PERIOD;
        if !(self.sample_period_s.is_finite()
            && self.sample_period_s >= MIN_SAMPLE_PERIOD_S
            && self.sample_period_s <= finest_period)
        {
            return Err(invalid(
                "duration.sample_period_s",
                number(self.sample_period_s),
                format!(
                    "give a period from {} s to {finest_period:.4e} s (at least {MIN_SAMPLES_PER_PERIOD} samples per period at ω_max = {} rad/s)",
                    number(MIN_SAMPLE_PERIOD_S),
                    number(high)
                ),
            ));
        }
        let longest = self.longest_duration_s(low);
        if longest > MAX_SIGNAL_SECONDS {
            return Err(invalid(
                "duration",
                format!("{longest:.4e} s at ω_min = {} rad/s", number(low)),
                format!(
                    "one experiment may last at most {MAX_SIGNAL_SECONDS} s: raise ω_min or lower \
                     min_settle_s, settle_periods, periods or min_window_s"
                ),
            ));
        }
        let samples = longest / self.sample_period_s;
        if samples > MAX_SIGNAL_SAMPLES as f64 {
            return Err(invalid(
                "duration.sample_period_s",
                number(self.sample_period_s),
                format!(
                    "the longest experiment ({longest:.4} s) would have {samples:.3e} samples, \
                     beyond the limit of {MAX_SIGNAL_SAMPLES}: lengthen the sample period"
                ),
            ));
        }
        Ok(())
    }

    /// An upper bound on the duration of a plan at any ω ≥ `omega` (s): the settle time and the
    /// window both shrink with ω, but for the rounding of the window up to whole periods.
    pub fn longest_duration_s(&self, omega: f64) -> f64 {
        let period = 2.0 * std::f64::consts::PI / omega;
        let settle = (self.settle_periods * period).max(self.min_settle_s);
        let window = (self.periods * period).max(self.min_window_s + period);
        settle + window
    }
}

impl EstimatorConfig {
    /// Every setting in its range (see the other `validate`s and the constants of this module).
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        check_band(self.band)?;
        check_range(
            "amplitude",
            self.amplitude,
            MIN_AMPLITUDE,
            MAX_AMPLITUDE,
            true,
        )?;
        check_count(
            "grid_points",
            self.grid_points,
            MIN_GRID_POINTS,
            MAX_GRID_POINTS,
        )?;
        self.convergence.validate()?;
        self.duration.validate(self.band)?;
        self.flight.validate()
    }
}

impl crate::estimator::FlightOptions {
    /// Each field of the multi-frequency design in its range: 1 to MAX_FREQUENCIES_PER_AXIS
    /// frequencies, a settle in [0, MAX_SIGNAL_SECONDS] s, windows 0 < min ≤ max ≤
    /// MAX_SIGNAL_SECONDS s, periods in [1, MAX_PERIODS], spacing in [1, 10] resolutions and a
    /// stopping tolerance in (0, 1]. The longest flight is then bounded before it is planned.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        check_count(
            "flight.max_frequencies",
            self.max_frequencies,
            1,
            crate::multisine::MAX_FREQUENCIES_PER_AXIS,
        )?;
        check_range(
            "flight.settle_s",
            self.settle_s,
            0.0,
            MAX_SIGNAL_SECONDS,
            true,
        )?;
        check_range(
            "flight.min_window_s",
            self.min_window_s,
            0.0,
            MAX_SIGNAL_SECONDS,
            false,
        )?;
        check_range(
            "flight.max_window_s",
            self.max_window_s,
            self.min_window_s,
            MAX_SIGNAL_SECONDS,
            true,
        )?;
        check_range("flight.periods", self.periods, 1.0, MAX_PERIODS, true)?;
        check_range(
            "flight.spacing_resolutions",
            self.spacing_resolutions,
            1.0,
            10.0,
            true,
        )?;
        check_range(
            "flight.stop_tolerance",
            self.stop_tolerance,
            0.0,
            1.0,
            false,
        )
    }
}

/// Simulated samples one run may fly at most, counted for the worst case before it starts (every
/// iteration at the longest experiment on the target and every source, plus any other flights):
/// about four minutes of simulation at the 220 ns per sample measured (fly, fit, noise).
pub const MAX_RUN_SAMPLES: f64 = 1e9;

impl EstimatorConfig {
    /// The longest experiment of the design, s: `longest_duration_s(ω_min)` (the paper's) or
    /// settle + the longest window (the multi-frequency one).
    pub fn longest_experiment_s(&self) -> f64 {
        match self.design {
            crate::estimator::Design::Paper => self.duration.longest_duration_s(self.band.0),
            crate::estimator::Design::Multisine => self.flight.settle_s + self.flight.max_window_s,
        }
    }

    /// An upper bound on the samples Algorithm 1 flies with `sources` sources: `max_iterations`
    /// experiments on the target and every source, each at most [`Self::longest_experiment_s`].
    pub fn worst_case_samples(&self, sources: usize) -> f64 {
        let longest = self.longest_experiment_s();
        let per_experiment = (longest / self.duration.sample_period_s).ceil() + 1.0;
        self.convergence.max_iterations as f64 * (sources as f64 + 1.0) * per_experiment
    }
}

/// The measurement noise of simulated robots against the excitation: a standard deviation
/// 0 ≤ `noise_std` ≤ `amplitude`, i.e. a per-sample signal-to-noise ratio of at least 1 before the
/// robot's gain. Beyond it the fits of Algorithm 1 see mostly noise; such a run cannot converge
/// within [`MAX_ITERATIONS`] and would only report the noise (`noise_std` is its field).
pub fn check_noise_std(noise_std: f64, amplitude: f64) -> Result<(), InvalidSetting> {
    if noise_std.is_finite() && noise_std >= 0.0 && noise_std <= amplitude {
        Ok(())
    } else {
        Err(invalid(
            "noise_std",
            number(noise_std),
            format!(
                "give a finite standard deviation in [0, amplitude = {}] (a signal-to-noise ratio of at least 1 per sample)",
                number(amplitude)
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flight_options_out_of_range_name_their_field() {
        use crate::estimator::{EstimatorConfig, FlightOptions};
        assert_eq!(EstimatorConfig::default().validate(), Ok(()));
        let cases: [(&str, FlightOptions); 6] = [
            (
                "flight.max_frequencies",
                FlightOptions {
                    max_frequencies: 0,
                    ..FlightOptions::default()
                },
            ),
            (
                "flight.max_frequencies",
                FlightOptions {
                    max_frequencies: 33,
                    ..FlightOptions::default()
                },
            ),
            (
                "flight.settle_s",
                FlightOptions {
                    settle_s: f64::NAN,
                    ..FlightOptions::default()
                },
            ),
            (
                "flight.min_window_s",
                FlightOptions {
                    min_window_s: 0.0,
                    ..FlightOptions::default()
                },
            ),
            (
                "flight.max_window_s",
                FlightOptions {
                    max_window_s: 1.0,
                    ..FlightOptions::default()
                },
            ),
            (
                "flight.stop_tolerance",
                FlightOptions {
                    stop_tolerance: 0.0,
                    ..FlightOptions::default()
                },
            ),
        ];
        for (field, flight) in cases {
            let config = EstimatorConfig {
                flight,
                ..EstimatorConfig::default()
            };
            assert_eq!(config.validate().unwrap_err().field, field);
        }
    }

    #[test]
    fn the_default_configuration_is_valid() {
        assert_eq!(EstimatorConfig::default().validate(), Ok(()));
    }

    #[test]
    fn every_out_of_range_field_is_named() {
        let base = EstimatorConfig::default();
        type Change = Box<dyn Fn(&mut EstimatorConfig)>;
        let cases: Vec<(&str, Change)> = vec![
            ("band", Box::new(|c| c.band = (1e200, 1e201))),
            ("band", Box::new(|c| c.band = (2.0, 1.0))),
            ("amplitude", Box::new(|c| c.amplitude = 1e300)),
            ("amplitude", Box::new(|c| c.amplitude = 1e-300)),
            ("grid_points", Box::new(|c| c.grid_points = 1_000_000_000)),
            ("grid_points", Box::new(|c| c.grid_points = 7)),
            (
                "convergence.max_iterations",
                Box::new(|c| c.convergence.max_iterations = 0),
            ),
            (
                "convergence.relative_tolerance",
                Box::new(|c| c.convergence.relative_tolerance = -1.0),
            ),
            (
                "convergence.consecutive",
                Box::new(|c| c.convergence.consecutive = 0),
            ),
            (
                "convergence.consecutive",
                Box::new(|c| c.convergence.consecutive = 25),
            ),
            (
                "convergence.max_iterations",
                Box::new(|c| c.convergence.max_iterations = 1),
            ),
            (
                "convergence.min_iterations",
                Box::new(|c| c.convergence.min_iterations = 26),
            ),
            (
                "duration.min_settle_s",
                Box::new(|c| c.duration.min_settle_s = -5.0),
            ),
            (
                "duration.min_settle_s",
                Box::new(|c| c.duration.min_settle_s = 1e9),
            ),
            (
                "duration.settle_periods",
                Box::new(|c| c.duration.settle_periods = f64::NAN),
            ),
            ("duration.periods", Box::new(|c| c.duration.periods = 0.0)),
            (
                "duration.sample_period_s",
                Box::new(|c| c.duration.sample_period_s = 0.0),
            ),
            (
                "duration.sample_period_s",
                Box::new(|c| c.duration.sample_period_s = 1e-9),
            ),
            (
                "duration.sample_period_s",
                Box::new(|c| c.duration.sample_period_s = 1.0),
            ),
            ("duration", Box::new(|c| c.band = (1e-6, 2e-6))),
            (
                "duration.sample_period_s",
                Box::new(|c| c.duration.sample_period_s = 2e-5),
            ),
        ];
        for (field, change) in cases {
            let mut config = base.clone();
            change(&mut config);
            assert_eq!(
                config.validate().map_err(|e| e.field),
                Err(field),
                "{config:?}"
            );
        }
    }

    #[test]
    fn noise_is_at_most_the_excitation_amplitude() {
        assert_eq!(check_noise_std(0.0, 1.0), Ok(()));
        assert_eq!(check_noise_std(1.0, 1.0), Ok(()));
        for (noise, amplitude) in [(-0.01, 1.0), (100.0, 1.0), (1e300, 1.0), (f64::NAN, 1.0)] {
            let error = check_noise_std(noise, amplitude).unwrap_err();
            assert_eq!(error.field, "noise_std");
        }
        assert_eq!(check_noise_std(1e300, 1.0).unwrap_err().value, "1e300");
        assert_eq!(number(1e9), "1e9");
        assert_eq!(number(0.01), "0.01");
        assert_eq!(number(5.0), "5");
        assert_eq!(number(f64::NAN), "NaN");
    }

    #[test]
    fn no_plan_of_a_valid_policy_outlasts_its_bound() {
        let policy = DurationPolicy::default();
        let bound = policy.longest_duration_s(0.1);
        for k in 0..2000 {
            let omega = 0.1 + k as f64 * 0.01;
            assert!(
                policy.plan(omega, 1.0).duration_s() <= bound + 1e-9,
                "ω = {omega}"
            );
        }
    }
}
