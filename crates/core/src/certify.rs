//! The driver of Algorithm 1 against robots, and the certificates it yields (Theorem 1, Remark 1).

use serde::Serialize;
use shareguard_lti::two_norm;

use crate::estimator::{
    Design, Estimator, EstimatorError, FlightObservation, FlightPlan, SourceEstimate,
};
use crate::experiment::{fit_response, ExperimentPlan, FitError};
use crate::multisine::fit_multisine;
use crate::robot::{Robot, RobotError};
use crate::{Certificate, Trajectory};

/// Why a certification run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DriverError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error("robot `{robot}`, experiment at {omega} rad/s: {error}")]
    Fit {
        robot: String,
        omega: f64,
        error: FitError,
    },
    #[error("robot `{robot}`, multi-frequency flight: {error}")]
    Flight { robot: String, error: String },
    #[error(transparent)]
    Estimator(#[from] EstimatorError),
    #[error("trajectory: {0}")]
    Trajectory(#[from] crate::TrajectoryError),
}

/// Flies `plan` on `robot` and fits its response.
fn measure(
    robot: &mut dyn Robot,
    plan: &ExperimentPlan,
) -> Result<crate::experiment::FrequencyResponseSample, DriverError> {
    let output = robot.run(&plan.reference(), plan.sample_period_s)?;
    fit_response(plan, &output).map_err(|error| DriverError::Fit {
        robot: robot.name().to_string(),
        omega: plan.omega_rad_s,
        error,
    })
}

/// Runs Algorithm 1 to the end: while the estimator suggests an experiment, fly it on the target
/// and every source and tell the estimator. `progress` is called after each iteration.
pub fn run_algorithm1(
    estimator: &mut Estimator,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    while let Some(plan) = estimator.suggest() {
        let target_sample = measure(target, &plan)?;
        let mut source_samples = Vec::with_capacity(sources.len());
        for source in sources.iter_mut() {
            source_samples.push(measure(&mut **source, &plan)?);
        }
        estimator.observe(crate::estimator::Observation {
            plan,
            target: target_sample,
            sources: source_samples,
        })?;
        progress(estimator);
    }
    Ok(())
}

/// Flies one flight's plan on `robot` and fits every frequency of it.
fn measure_flight(
    robot: &mut dyn Robot,
    plan: &FlightPlan,
) -> Result<Vec<crate::experiment::FrequencyResponseSample>, DriverError> {
    let multisine = plan.multisine();
    let name = robot.name().to_string();
    let flight_error = |error: String| DriverError::Flight {
        robot: name.clone(),
        error,
    };
    let reference = multisine
        .faded_reference(0, 0.5 * plan.settle_s)
        .map_err(|e| flight_error(e.to_string()))?;
    let output = robot.run(&reference, plan.sample_period_s)?;
    let fit = fit_multisine(&multisine, &[output]).map_err(|e| flight_error(e.to_string()))?;
    fit.check_linear(&multisine)
        .map_err(|e| flight_error(e.to_string()))?;
    Ok(fit
        .axes
        .into_iter()
        .next()
        .map(|a| a.samples)
        .unwrap_or_default())
}

/// Runs the multi-frequency design to the end: while the estimator suggests a flight, fly it on
/// the target and every source, fit every frequency and tell the estimator.
pub fn run_flights(
    estimator: &mut Estimator,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    while let Some(plan) = estimator.suggest_flight() {
        let target_samples = measure_flight(target, &plan)?;
        let mut source_samples = Vec::with_capacity(sources.len());
        for source in sources.iter_mut() {
            source_samples.push(measure_flight(&mut **source, &plan)?);
        }
        estimator.observe_flight(FlightObservation {
            plan,
            target: target_samples,
            sources: source_samples,
        })?;
        progress(estimator);
    }
    Ok(())
}

/// The estimate by the estimator's own design: [`run_algorithm1`] for the paper's, [`run_flights`]
/// for the multi-frequency one.
pub fn run_design(
    estimator: &mut Estimator,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    match estimator.config().design {
        Design::Paper => run_algorithm1(estimator, target, sources, progress),
        Design::Multisine => run_flights(estimator, target, sources, progress),
    }
}

/// The certificate of one source's module on one desired trajectory.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrajectoryCertificate {
    /// The trajectory's name ([`Trajectory::name`]: its expression, or the file of its samples).
    pub trajectory: String,
    pub source: String,
    /// ‖y_d‖₂.
    pub desired_norm: f64,
    #[serde(flatten)]
    pub certificate: Certificate,
}

/// ‖e_{t,b}‖₂: flies y_d on the target's baseline (reference = y_d) and measures ‖y_a − y_d‖₂.
pub fn baseline_error(
    target: &mut dyn Robot,
    trajectory: &Trajectory,
    sample_period: f64,
) -> Result<(f64, f64), DriverError> {
    let desired = trajectory.sample(sample_period)?;
    let output = target.run(&desired, sample_period)?;
    let error: Vec<f64> = output.iter().zip(&desired).map(|(y, d)| y - d).collect();
    Ok((
        two_norm(&error, sample_period),
        two_norm(&desired, sample_period),
    ))
}

/// Certificates ē = Ê* ‖y_d‖₂ against ‖e_{t,b}‖₂ for every source.
pub fn certificates(
    trajectory: &Trajectory,
    desired_norm: f64,
    baseline: f64,
    sources: &[(String, SourceEstimate)],
) -> Vec<TrajectoryCertificate> {
    sources
        .iter()
        .map(|(name, estimate)| TrajectoryCertificate {
            trajectory: trajectory.name().to_string(),
            source: name.clone(),
            desired_norm,
            certificate: Certificate::new(estimate.e_hat * desired_norm, baseline),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::EstimatorConfig;
    use crate::robot::LtiRobot;
    use shareguard_lti::{ErrorSystem, TransferFunction};

    /// A robot whose output saturates at `limit`: the multi-frequency driver refuses its flight.
    struct Saturating {
        inner: LtiRobot,
        limit: f64,
    }

    impl Robot for Saturating {
        fn name(&self) -> &str {
            self.inner.name()
        }
        fn run(&mut self, reference: &[f64], sample_period: f64) -> Result<Vec<f64>, RobotError> {
            let output = self.inner.run(reference, sample_period)?;
            Ok(output
                .into_iter()
                .map(|y| y.clamp(-self.limit, self.limit))
                .collect())
        }
        fn seconds_flown(&self) -> f64 {
            self.inner.seconds_flown()
        }
    }

    #[test]
    fn the_multi_frequency_driver_refuses_a_saturating_robot() {
        let g = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let config = EstimatorConfig {
            design: crate::estimator::Design::Multisine,
            ..EstimatorConfig::default()
        };
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let robot = |g: &TransferFunction, limit: f64, seed: u64| Saturating {
            inner: LtiRobot::new("clipped", g.clone(), 0.001, seed).unwrap(),
            limit,
        };
        let mut estimator = Estimator::new(config.clone(), 1).unwrap();
        let (mut t, mut s) = (robot(&g, 0.3, 1), robot(&source, 10.0, 2));
        let error = run_flights(&mut estimator, &mut t, &mut [&mut s], &mut |_| {}).unwrap_err();
        let text = error.to_string();
        assert!(
            text.contains("clipped") && text.contains("not linear"),
            "{text}"
        );
        assert_eq!(estimator.iterations(), 0);
        // Unclipped, the same robots fly.
        let mut estimator = Estimator::new(config, 1).unwrap();
        let (mut t, mut s) = (robot(&g, 10.0, 1), robot(&source, 10.0, 2));
        run_flights(&mut estimator, &mut t, &mut [&mut s], &mut |_| {}).unwrap();
        assert!(estimator.converged());
    }

    #[test]
    fn estimate_covers_the_band_supremum_on_a_delayed_pair() {
        let target = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.25, 1.0], 0.0).unwrap();
        let truth = ErrorSystem::new(&target, &source)
            .unwrap()
            .band_supremum(0.1, 20.0)
            .unwrap()
            .value;
        let mut t = LtiRobot::new("t", target, 0.01, 1).unwrap();
        let mut s = LtiRobot::new("s", source, 0.01, 2).unwrap();
        let mut estimator = Estimator::new(EstimatorConfig::default(), 1).unwrap();
        run_algorithm1(&mut estimator, &mut t, &mut [&mut s], &mut |_| {}).unwrap();
        let estimate = estimator.estimates()[0].unwrap();
        let ratio = estimate.e_hat / truth;
        assert!(
            (0.97..=1.15).contains(&ratio),
            "Ê* {} vs {truth}: {ratio}",
            estimate.e_hat
        );
        assert!(t.seconds_flown() > 0.0);
        let trajectory: Trajectory = crate::SumOfSinusoids::parse("0.25*sin(1.087*t)", 20.0)
            .unwrap()
            .into();
        let (baseline, norm) = baseline_error(&mut t, &trajectory, 0.01).unwrap();
        let c = certificates(&trajectory, norm, baseline, &[("s".into(), estimate)]);
        assert_eq!(c.len(), 1);
        assert!((c[0].certificate.bound - estimate.e_hat * norm).abs() < 1e-12);
    }
}
