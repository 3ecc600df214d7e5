//! The driver of Algorithm 1 against robots, and the certificates it yields (Theorem 1, Remark 1).
//!
//! Ask/tell: [`next_experiment`] is what the estimator asks to be flown by its design (one
//! sinusoid, or one multi-frequency flight), [`observe_outputs`] fits the outputs logged on its
//! samples and tells the estimator. [`run_design`] is that loop against simulated robots; a front
//! end that flies real ones (Python, a study) makes the same two calls.

use serde::Serialize;
use shareguard_lti::{two_norm, ErrorSystem, TransferFunction};

use crate::estimator::{
    Design, Estimator, EstimatorError, FlightObservation, FlightPlan, Observation, SourceEstimate,
};
use crate::experiment::{fit_response, ExperimentPlan, FitError, FrequencyResponseSample};
use crate::multisine::{fit_multisine, ResponseCheckError};
use crate::robot::{LtiRobot, Robot, RobotError};
use crate::soundness::{self, AxisEvidence, CertifiedVerdict, Evidence, Refusal};
use crate::{Certificate, Trajectory, Verdict};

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
    /// The flight's fit is not the response of a linear robot ([`ResponseCheckError`]).
    #[error("robot `{robot}`, multi-frequency flight: {error}")]
    Response {
        robot: String,
        error: ResponseCheckError,
    },
    #[error(transparent)]
    Estimator(#[from] EstimatorError),
    #[error("trajectory: {0}")]
    Trajectory(#[from] crate::TrajectoryError),
    #[error("robot `{robot}`: {got} output samples, the experiment has {expected} (one per sample of its reference)")]
    OutputLength {
        robot: String,
        expected: usize,
        got: usize,
    },
    #[error("{expected} source output(s) expected (one per source), got {got}")]
    SourceCount { expected: usize, got: usize },
}

/// One experiment the estimator asks for: a sinusoid (the paper's Algorithm 1) or a
/// multi-frequency flight, by [`crate::estimator::EstimatorConfig::design`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum Experiment {
    Sinusoid(ExperimentPlan),
    Flight(FlightPlan),
}

impl Experiment {
    /// The reference to fly, sampled every [`Self::sample_period_s`] from t = 0 (a flight's is faded
    /// in over half its settle time).
    pub fn reference(&self) -> Result<Vec<f64>, DriverError> {
        match self {
            Self::Sinusoid(plan) => Ok(plan.reference()),
            Self::Flight(plan) => plan.multisine().flown_reference(0).map_err(plan_error),
        }
    }

    /// Δt of the reference and of the outputs to log, s.
    pub fn sample_period_s(&self) -> f64 {
        match self {
            Self::Sinusoid(plan) => plan.sample_period_s,
            Self::Flight(plan) => plan.sample_period_s,
        }
    }

    /// The frequencies excited, rad/s (ascending).
    pub fn frequencies_rad_s(&self) -> Vec<f64> {
        match self {
            Self::Sinusoid(plan) => vec![plan.omega_rad_s],
            Self::Flight(plan) => plan.frequencies_rad_s().to_vec(),
        }
    }

    /// Seconds each robot flies: settle + fit window.
    pub fn duration_s(&self) -> f64 {
        match self {
            Self::Sinusoid(plan) => plan.duration_s(),
            Self::Flight(plan) => plan.duration_s(),
        }
    }

    /// Samples of the reference, and so of every output.
    pub fn sample_count(&self) -> Result<usize, DriverError> {
        match self {
            Self::Sinusoid(plan) => Ok(plan.sample_count()),
            Self::Flight(plan) => plan.multisine().sample_count().map_err(plan_error),
        }
    }

    /// The fitted responses of one robot's `output` (logged on the reference's samples), one per
    /// frequency of the experiment; `robot` names it in errors.
    pub fn fit(
        &self,
        robot: &str,
        output: &[f64],
    ) -> Result<Vec<FrequencyResponseSample>, DriverError> {
        let expected = self.sample_count()?;
        if output.len() != expected {
            return Err(DriverError::OutputLength {
                robot: robot.to_string(),
                expected,
                got: output.len(),
            });
        }
        match self {
            Self::Sinusoid(plan) => fit_response(plan, output)
                .map(|sample| vec![sample])
                .map_err(|error| DriverError::Fit {
                    robot: robot.to_string(),
                    omega: plan.omega_rad_s,
                    error,
                }),
            Self::Flight(plan) => fit_flight(robot, plan, output),
        }
    }
}

/// A flight plan that cannot be sampled (the estimator's own plans always can).
fn plan_error(error: crate::multisine::PlanError) -> DriverError {
    DriverError::Flight {
        robot: "the plan".into(),
        error: error.to_string(),
    }
}

/// Every frequency of a one-axis flight fitted from its output, checked for linearity.
fn fit_flight(
    robot: &str,
    plan: &FlightPlan,
    output: &[f64],
) -> Result<Vec<FrequencyResponseSample>, DriverError> {
    let multisine = plan.multisine();
    let flight_error = |error: String| DriverError::Flight {
        robot: robot.to_string(),
        error,
    };
    let fit =
        fit_multisine(&multisine, &[output.to_vec()]).map_err(|e| flight_error(e.to_string()))?;
    fit.check_linear(&multisine)
        .map_err(|error| DriverError::Response {
            robot: robot.to_string(),
            error,
        })?;
    Ok(fit
        .axes
        .into_iter()
        .next()
        .map(|a| a.samples)
        .unwrap_or_default())
}

/// What the estimator asks to be flown next by its design, `None` once it has stopped.
pub fn next_experiment(estimator: &Estimator) -> Option<Experiment> {
    match estimator.config().design {
        Design::Paper => estimator.suggest().map(Experiment::Sinusoid),
        Design::Multisine => estimator.suggest_flight().map(Experiment::Flight),
    }
}

/// Fits the target's and every source's output of `experiment` (each logged on its reference's
/// samples; `names` = the target's then the sources' names, for errors) and tells the estimator.
/// Nothing is changed when any output is refused.
pub fn observe_outputs(
    estimator: &mut Estimator,
    experiment: Experiment,
    names: &[&str],
    target: &[f64],
    sources: &[&[f64]],
) -> Result<(), DriverError> {
    let expected = estimator.source_count();
    if sources.len() != expected {
        return Err(DriverError::SourceCount {
            expected,
            got: sources.len(),
        });
    }
    let name = |i: usize| names.get(i).copied().unwrap_or("robot");
    let target_samples = experiment.fit(name(0), target)?;
    let mut source_samples = Vec::with_capacity(sources.len());
    for (i, output) in sources.iter().enumerate() {
        source_samples.push(experiment.fit(name(i + 1), output)?);
    }
    match experiment {
        Experiment::Sinusoid(plan) => estimator.observe(Observation {
            plan,
            target: first(target_samples),
            sources: source_samples.into_iter().map(first).collect(),
        })?,
        Experiment::Flight(plan) => estimator.observe_flight(FlightObservation {
            plan,
            target: target_samples,
            sources: source_samples,
        })?,
    }
    Ok(())
}

/// The one sample of a sinusoid experiment's fit.
fn first(samples: Vec<FrequencyResponseSample>) -> FrequencyResponseSample {
    samples
        .into_iter()
        .next()
        .expect("a sinusoid's fit has one sample")
}

/// Runs the estimator's design to the end: while it asks for an experiment, fly it on the target
/// and every source and tell it the outputs. `progress` is called after each iteration.
pub fn run_design(
    estimator: &mut Estimator,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    run_asking(estimator, &next_experiment, target, sources, progress)
}

/// [`run_design`] with the paper's Algorithm 1 whatever the configured design: one sinusoid per
/// iteration.
pub fn run_algorithm1(
    estimator: &mut Estimator,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    let ask = |e: &Estimator| e.suggest().map(Experiment::Sinusoid);
    run_asking(estimator, &ask, target, sources, progress)
}

/// [`run_design`] with the multi-frequency design whatever the configured one.
pub fn run_flights(
    estimator: &mut Estimator,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    let ask = |e: &Estimator| e.suggest_flight().map(Experiment::Flight);
    run_asking(estimator, &ask, target, sources, progress)
}

/// While `ask` gives an experiment: fly it on every robot and [`observe_outputs`].
fn run_asking(
    estimator: &mut Estimator,
    ask: &dyn Fn(&Estimator) -> Option<Experiment>,
    target: &mut dyn Robot,
    sources: &mut [&mut dyn Robot],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<(), DriverError> {
    while let Some(experiment) = ask(estimator) {
        let reference = experiment.reference()?;
        let period = experiment.sample_period_s();
        let target_output = target.run(&reference, period)?;
        let mut outputs = Vec::with_capacity(sources.len());
        for source in sources.iter_mut() {
            outputs.push(source.run(&reference, period)?);
        }
        let mut names = vec![target.name().to_string()];
        names.extend(sources.iter().map(|s| s.name().to_string()));
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let outputs: Vec<&[f64]> = outputs.iter().map(Vec::as_slice).collect();
        observe_outputs(estimator, experiment, &names, &target_output, &outputs)?;
        progress(estimator);
    }
    Ok(())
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

/// One source's certificate on one desired trajectory of a SISO axis `y`: the paper's
/// ē = Ê*‖y_d‖₂ against the target's baseline error ‖e_{t,b}‖₂ (when measured), and the verdict
/// of [`soundness::certify`] with its every rule (convergence, y_d's energy outside W, the peak
/// on W's edge, the spectral bound).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SourceCertificate {
    pub trajectory: String,
    pub source: String,
    /// ‖y_d‖₂ = √(Σ y_d,k² Δt).
    pub desired_norm: f64,
    /// ē = Ê* ‖y_d‖₂, the paper's bound.
    pub bound: f64,
    pub baseline_error: Option<f64>,
    /// ‖e_{t,b}‖₂ − ē, when the baseline is given.
    pub margin: Option<f64>,
    /// The certified verdict ([`CertifiedVerdict::verdict`]).
    pub verdict: Verdict,
    pub certified: CertifiedVerdict,
}

/// Why no certificate can be given on a trajectory.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CertifyError {
    #[error("no estimate of ‖E‖∞ yet: fly the estimator's experiments first")]
    NoEstimate,
    #[error("source `{source_name}`: the estimate of ‖E‖∞ is not finite (Ê* = {e_hat}): no certificate can be given")]
    NotFinite { source_name: String, e_hat: String },
    #[error("{0}")]
    Trajectory(#[from] crate::TrajectoryError),
    #[error("‖y_d‖₂ = {desired} or the baseline error {baseline} is not a finite number ≥ 0")]
    Norms { desired: String, baseline: String },
    /// y_d's spectrum on W cannot be computed (too short a sample period for W, …).
    #[error("{0}")]
    Spectrum(Refusal),
    #[error("source `{source_name}`: {refusal}")]
    Refused {
        source_name: String,
        refusal: Refusal,
    },
}

/// Every source's estimate, named, each finite: the evidence of [`certify_trajectory`].
pub fn finite_estimates(
    estimator: &Estimator,
    names: &[String],
) -> Result<Vec<(usize, String, SourceEstimate)>, CertifyError> {
    let mut estimates = Vec::new();
    for (n, (name, estimate)) in names.iter().zip(estimator.estimates()).enumerate() {
        let Some(estimate) = estimate else { continue };
        let values = [
            estimate.e_hat,
            estimate.mean,
            estimate.sigma,
            estimate.omega_star_rad_s,
        ];
        if !values.iter().all(|v| v.is_finite()) {
            return Err(CertifyError::NotFinite {
                source_name: name.clone(),
                e_hat: crate::settings::number(estimate.e_hat),
            });
        }
        estimates.push((n, name.clone(), estimate));
    }
    if estimates.is_empty() {
        return Err(CertifyError::NoEstimate);
    }
    Ok(estimates)
}

/// Every source's [`SourceCertificate`] on `trajectory` sampled every `sample_period` s, against
/// `baseline_error` = ‖e_{t,b}‖₂ (`None`: not measured, nothing is guaranteed). The upper curve of
/// each source's GP bounds |E(jω)| on W for the spectral rule; Ê* outside the GP's reach.
pub fn certify_trajectory(
    estimator: &Estimator,
    names: &[String],
    trajectory: &Trajectory,
    sample_period: f64,
    baseline_error: Option<f64>,
) -> Result<Vec<SourceCertificate>, CertifyError> {
    let estimates = finite_estimates(estimator, names)?;
    let desired = trajectory.sample(sample_period)?;
    let desired_norm = two_norm(&desired, sample_period);
    let baseline_ok = baseline_error.is_none_or(|b| b.is_finite() && b >= 0.0);
    if !(desired_norm.is_finite() && baseline_ok) {
        return Err(CertifyError::Norms {
            desired: crate::settings::number(desired_norm),
            baseline: baseline_error.map_or("–".into(), crate::settings::number),
        });
    }
    let band = estimator.config().band;
    // y_d's spectrum once; each source's upper curve is applied to it.
    let desired_spectrum = soundness::band_spectrum("y", &desired, sample_period, band)
        .map_err(CertifyError::Spectrum)?;
    let mut certified = Vec::with_capacity(estimates.len());
    for (n, name, estimate) in estimates {
        let axis_estimate = estimator.axis_estimate(n);
        let e_hat = axis_estimate.as_ref().map_or(estimate.e_hat, |e| e.e_hat);
        let support = estimator.measured_support(n, None);
        let spectrum = soundness::spectrum_against(
            "y",
            &desired_spectrum,
            |omega| estimator.upper_band(n, omega).unwrap_or(estimate.e_hat),
            Some(&support),
        )
        .map_err(CertifyError::Spectrum)?;
        let evidence = Evidence {
            axes: vec![AxisEvidence {
                // SISO: the one output is y, y_d its desired value.
                axis: "y".into(),
                desired_norm,
                has_content: trajectory.has_content() && desired_norm > 0.0,
                estimate: axis_estimate,
                band,
                module: None,
                spectrum: Some(spectrum),
            }],
            baseline_error,
        };
        let verdict = soundness::certify(&evidence).map_err(|refusal| CertifyError::Refused {
            source_name: name.clone(),
            refusal,
        })?;
        let bound = e_hat * desired_norm;
        certified.push(SourceCertificate {
            trajectory: trajectory.name().to_string(),
            source: name,
            desired_norm,
            bound,
            baseline_error,
            margin: baseline_error.map(|b| b - bound),
            verdict: verdict.verdict,
            certified: verdict,
        });
    }
    Ok(certified)
}

/// The seed of simulated robot `index` (0 the target, n the n-th source) in a run seeded `seed`.
pub fn robot_seed(seed: u64, index: u64) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (index + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9)
}

/// Robots simulated from known models: each an [`LtiRobot`] with Gaussian output noise of
/// `noise_std` seeded from `seed` ([`robot_seed`]).
pub struct SimulatedFleet<'a> {
    pub target: (&'a str, &'a TransferFunction),
    pub sources: Vec<(&'a str, &'a TransferFunction)>,
    pub noise_std: f64,
    pub seed: u64,
}

/// One trajectory's norms on the noiseless target: ‖y_d‖₂ and the baseline error ‖e_{t,b}‖₂.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrajectoryBaseline {
    pub trajectory: String,
    pub desired_norm: f64,
    pub baseline_error: f64,
}

/// A certification run on a [`SimulatedFleet`].
pub struct SimulatedCertification {
    pub estimator: Estimator,
    pub target_seconds: f64,
    pub source_seconds: Vec<f64>,
    /// Seconds the noiseless target flew for the baselines.
    pub baseline_seconds: f64,
    /// Every trajectory's certificates, source by source, trajectory after trajectory.
    pub certificates: Vec<SourceCertificate>,
    pub baselines: Vec<TrajectoryBaseline>,
    /// sup_W |E_{t,s}(jω)| of each source from the models (for comparison only: the estimate never
    /// sees them), `None` where it is not finite.
    pub truths: Vec<Option<f64>>,
}

/// Why a simulated certification stopped; `entry` counts trajectories from 1.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimulationError {
    #[error(transparent)]
    Driver(#[from] DriverError),
    #[error("{0}")]
    Estimate(CertifyError),
    #[error("trajectory {entry}: {error}")]
    Trajectory {
        entry: usize,
        error: crate::TrajectoryError,
    },
    #[error("trajectory {entry}: its norms on the target are not finite (‖y_d‖₂ = {desired}, ‖e_t,b‖₂ = {baseline}): lower its amplitudes")]
    Norms {
        entry: usize,
        desired: String,
        baseline: String,
    },
    #[error("trajectory {entry}: {error}")]
    Certificate { entry: usize, error: CertifyError },
}

/// Algorithm 1 by `estimator`'s design on `fleet`, then every source's certificate on every
/// trajectory against the baseline of the noiseless target (Remark 1 with noise on neither side:
/// Ê* estimates |E| of the noiseless systems, so a baseline flown in noise, larger by about
/// noise_std·√T, would make a guarantee easier). `progress` is called after each iteration.
pub fn certify_simulated(
    mut estimator: Estimator,
    fleet: &SimulatedFleet<'_>,
    trajectories: &[Trajectory],
    progress: &mut dyn FnMut(&Estimator),
) -> Result<SimulatedCertification, SimulationError> {
    let robot = |(name, system): (&str, &TransferFunction), index: u64| {
        LtiRobot::new(
            name,
            system.clone(),
            fleet.noise_std,
            robot_seed(fleet.seed, index),
        )
        .map_err(|e| SimulationError::Driver(e.into()))
    };
    let mut target = robot(fleet.target, 0)?;
    let mut sources = Vec::with_capacity(fleet.sources.len());
    for (i, &source) in fleet.sources.iter().enumerate() {
        sources.push(robot(source, i as u64 + 1)?);
    }
    {
        let mut robots: Vec<&mut dyn Robot> =
            sources.iter_mut().map(|r| r as &mut dyn Robot).collect();
        run_design(&mut estimator, &mut target, &mut robots, progress)?;
    }
    let names: Vec<String> = fleet.sources.iter().map(|(n, _)| n.to_string()).collect();
    finite_estimates(&estimator, &names).map_err(SimulationError::Estimate)?;
    let sample_period = estimator.config().duration.sample_period_s;
    let mut noiseless = LtiRobot::new(fleet.target.0, fleet.target.1.clone(), 0.0, 0)
        .map_err(|e| SimulationError::Driver(e.into()))?;
    let mut certificates = Vec::new();
    let mut baselines = Vec::with_capacity(trajectories.len());
    for (i, trajectory) in trajectories.iter().enumerate() {
        let entry = i + 1;
        let (baseline, desired_norm) = baseline_error(&mut noiseless, trajectory, sample_period)
            .map_err(|e| match e {
                DriverError::Trajectory(error) => SimulationError::Trajectory { entry, error },
                other => other.into(),
            })?;
        if !(baseline.is_finite() && desired_norm.is_finite()) {
            return Err(SimulationError::Norms {
                entry,
                desired: crate::settings::number(desired_norm),
                baseline: crate::settings::number(baseline),
            });
        }
        baselines.push(TrajectoryBaseline {
            trajectory: trajectory.name().to_string(),
            desired_norm,
            baseline_error: baseline,
        });
        let certified = certify_trajectory(
            &estimator,
            &names,
            trajectory,
            sample_period,
            Some(baseline),
        )
        .map_err(|error| SimulationError::Certificate { entry, error })?;
        certificates.extend(certified);
    }
    let band = estimator.config().band;
    let truths = fleet
        .sources
        .iter()
        .map(|(_, source)| {
            ErrorSystem::new(fleet.target.1, source)
                .and_then(|e| e.band_supremum(band.0, band.1))
                .ok()
                .map(|b| b.value)
                .filter(|v| v.is_finite())
        })
        .collect();
    Ok(SimulatedCertification {
        baseline_seconds: noiseless.seconds_flown(),
        target_seconds: target.seconds_flown(),
        source_seconds: sources.iter().map(|s| s.seconds_flown()).collect(),
        estimator,
        certificates,
        baselines,
        truths,
    })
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

    #[test]
    fn a_simulated_certification_certifies_every_trajectory_against_the_noiseless_baseline() {
        let target = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let twin = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.0).unwrap();
        let lag = TransferFunction::new(&[4.0], &[1.0, 3.2, 4.0], 0.1).unwrap();
        let fleet = SimulatedFleet {
            target: ("t", &target),
            sources: vec![("twin", &twin), ("lag", &lag)],
            noise_std: 0.01,
            seed: 3,
        };
        let trajectories: Vec<Trajectory> = ["0.25*sin(1.087*t)", "0.1*sin(3*t)"]
            .iter()
            .map(|e| crate::SumOfSinusoids::parse(e, 20.0).unwrap().into())
            .collect();
        let config = EstimatorConfig {
            design: crate::estimator::Design::Multisine,
            ..EstimatorConfig::default()
        };
        let estimator = Estimator::new(config, 2).unwrap();
        let mut calls = 0;
        let run = certify_simulated(estimator, &fleet, &trajectories, &mut |_| calls += 1).unwrap();
        assert!(run.estimator.converged());
        assert_eq!(calls, run.estimator.iterations());
        assert_eq!(run.certificates.len(), 4);
        assert_eq!(run.baselines.len(), 2);
        // Each trajectory flown once on the noiseless target: 2 × 20 s.
        assert!(
            (run.baseline_seconds - 40.0).abs() < 0.1,
            "{}",
            run.baseline_seconds
        );
        for (k, c) in run.certificates.iter().enumerate() {
            let baseline = &run.baselines[k / 2];
            assert_eq!(c.trajectory, baseline.trajectory);
            assert_eq!(c.baseline_error, Some(baseline.baseline_error));
        }
        // The twin (the target less its latency) is certified, the lag is not.
        assert_eq!(
            run.certificates[0].verdict,
            Verdict::GuaranteedPositive,
            "{:?}",
            run.certificates[0].certified.reasons
        );
        assert_eq!(run.certificates[1].verdict, Verdict::NotGuaranteed);
        assert!(run.truths.iter().all(|t| t.is_some()));
    }
}
