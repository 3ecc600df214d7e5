//! The estimator's settings as the front ends spell them (`[certify]` in a systems file, keyword
//! arguments in Python): every key optional, each default that of [`EstimatorConfig::default`]
//! except the design (multi-frequency), and every value checked by [`EstimatorConfig::validate`].

use serde::Deserialize;
use shareguard_gp::Kernel;

use super::{ConvergenceOptions, Design, EstimatorConfig, FlightOptions, InputTransform};
use crate::experiment::DurationPolicy;
use crate::limits::MAX_SIGNAL_SECONDS;
use crate::settings::{check_noise_std, number, InvalidSetting};

/// The optional keys of an estimator run; units: s, rad/s, periods 2π/ω.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorOptions {
    /// "matern52" (default) or "squared_exponential".
    pub kernel: Option<Kernel>,
    /// GP input: "linear" ω (default) or "log" ω.
    pub input: Option<InputTransform>,
    pub relative_tolerance: Option<f64>,
    pub consecutive: Option<usize>,
    pub min_iterations: Option<usize>,
    pub max_iterations: Option<usize>,
    /// Seconds of settling before the fit window, at least (also `min_settle_s`).
    #[serde(alias = "min_settle_s")]
    pub min_settle: Option<f64>,
    /// Settling in periods 2π/ω, when longer than `min_settle`.
    pub settle_periods: Option<f64>,
    /// Whole periods in the fit window…
    pub periods: Option<f64>,
    /// … or more, to fill this many seconds (also `min_window_s`).
    #[serde(alias = "min_window_s")]
    pub min_window: Option<f64>,
    /// Sample period of references and logs, s (also `sample_period_s`).
    #[serde(alias = "sample_period_s")]
    pub sample_period: Option<f64>,
    /// Grid points of the acquisition over W.
    pub grid_points: Option<usize>,
    /// "multisine" (default: several frequencies per flight, chosen jointly) or "paper" (one
    /// sinusoid per experiment, the paper's Algorithm 1).
    pub design: Option<Design>,
}

/// The front ends' key for a field of [`EstimatorConfig`] as [`InvalidSetting`] names it: the one
/// place that maps them.
pub fn option_key(field: &str) -> &str {
    match field {
        "convergence.relative_tolerance" => "relative_tolerance",
        "convergence.consecutive" => "consecutive",
        "convergence.min_iterations" => "min_iterations",
        "convergence.max_iterations" => "max_iterations",
        "duration.min_settle_s" => "min_settle",
        "duration.settle_periods" => "settle_periods",
        "duration.periods" => "periods",
        "duration.min_window_s" => "min_window",
        "duration.sample_period_s" => "sample_period",
        // The longest experiment, at ω_min: the band's lower end and the duration keys set it.
        "duration" => "band",
        // band, amplitude, grid_points, noise_std: the same name.
        other => other,
    }
}

/// A setting out of its range, with the key the user wrote: `KEY = VALUE: what is valid`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key} = {value}: {expected}")]
pub struct OptionError {
    pub key: String,
    pub value: String,
    pub expected: String,
}

impl OptionError {
    fn new(config: &EstimatorConfig, error: InvalidSetting) -> Self {
        let key = option_key(error.field).to_string();
        if error.field != "duration" {
            return Self {
                key,
                value: error.value,
                expected: error.expected,
            };
        }
        let (low, high) = config.band;
        Self {
            key,
            value: format!("[{}, {}]", number(low), number(high)),
            expected: format!(
                "the longest experiment (settle time plus fit window at ω_min = {} rad/s) would last {:.4e} s, beyond {MAX_SIGNAL_SECONDS} s: raise ω_min or lower min_settle, settle_periods, periods or min_window",
                number(low),
                config.duration.longest_duration_s(low)
            ),
        }
    }
}

impl EstimatorOptions {
    /// The configuration over W = `band` (rad/s) with excitation `amplitude`, `seed`, every key
    /// checked (and the measurement noise `noise_std` against the amplitude, 0 for real robots)
    /// before any work.
    pub fn config(
        &self,
        band: (f64, f64),
        amplitude: f64,
        seed: u64,
        noise_std: f64,
    ) -> Result<EstimatorConfig, OptionError> {
        let defaults = EstimatorConfig::default();
        let convergence = ConvergenceOptions {
            relative_tolerance: self
                .relative_tolerance
                .unwrap_or(defaults.convergence.relative_tolerance),
            consecutive: self.consecutive.unwrap_or(defaults.convergence.consecutive),
            min_iterations: self
                .min_iterations
                .unwrap_or(defaults.convergence.min_iterations),
            max_iterations: self
                .max_iterations
                .unwrap_or(defaults.convergence.max_iterations),
        };
        let duration = DurationPolicy {
            min_settle_s: self.min_settle.unwrap_or(defaults.duration.min_settle_s),
            settle_periods: self
                .settle_periods
                .unwrap_or(defaults.duration.settle_periods),
            periods: self.periods.unwrap_or(defaults.duration.periods),
            min_window_s: self.min_window.unwrap_or(defaults.duration.min_window_s),
            sample_period_s: self
                .sample_period
                .unwrap_or(defaults.duration.sample_period_s),
        };
        let config = EstimatorConfig {
            band,
            kernel: self.kernel.unwrap_or(defaults.kernel),
            transform: self.input.unwrap_or(defaults.transform),
            convergence,
            duration,
            amplitude,
            fit: defaults.fit,
            grid_points: self.grid_points.unwrap_or(defaults.grid_points),
            seed,
            design: self.design.unwrap_or(Design::Multisine),
            flight: FlightOptions {
                settle_s: duration.min_settle_s,
                ..defaults.flight
            },
        };
        config
            .validate()
            .and_then(|()| check_noise_std(noise_std, amplitude))
            .map_err(|e| OptionError::new(&config, e))?;
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_estimators_with_the_multi_frequency_design() {
        let config = EstimatorOptions::default()
            .config((0.1, 20.0), 1.0, 7, 0.0)
            .unwrap();
        let defaults = EstimatorConfig::default();
        assert_eq!(config.design, Design::Multisine);
        assert_eq!(config.convergence, defaults.convergence);
        assert_eq!(config.duration, defaults.duration);
        assert_eq!(config.seed, 7);
    }

    #[test]
    fn an_out_of_range_key_is_named_as_the_user_wrote_it() {
        let options = EstimatorOptions {
            min_settle: Some(-1.0),
            ..Default::default()
        };
        let error = options.config((0.1, 20.0), 1.0, 0, 0.0).unwrap_err();
        assert_eq!(error.key, "min_settle");
        let too_long = EstimatorOptions {
            min_window: Some(3000.0),
            ..Default::default()
        };
        let error = too_long.config((1e-3, 20.0), 1.0, 0, 0.0).unwrap_err();
        assert_eq!(error.key, "band");
        assert!(error.to_string().contains("longest experiment"), "{error}");
    }
}
