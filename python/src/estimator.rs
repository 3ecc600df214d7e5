//! `shareguard.Estimator`, Algorithm 1 ask/tell for one axis, and `shareguard.Experiment`, what
//! it asks to be flown. The same calls as `shareguard certify`'s loop
//! ([`shareguard::certify::next_experiment`], [`shareguard::certify::observe_outputs`]), with the
//! robots flown by the caller.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use shareguard::certify::{
    certify_trajectory, next_experiment, observe_outputs, CertifyError, DriverError, Experiment,
};
use shareguard::estimator::{Estimator, EstimatorError, EstimatorOptions};
use shareguard::names::{check_name, first_repeated};
use shareguard::settings::MAX_SOURCES;
use shareguard::{SampledTrajectory, Trajectory};

use crate::convert::{
    array, dict, finite_floats, serialised, to_json, to_python, type_name, uniform_period,
};
use crate::errors::{input, log_rejected, runtime};

/// One experiment to fly on the target and on every source: `reference` sampled at `time`
/// (s, from 0 every `sample_period_s`), exciting `frequencies_rad_s`.
#[pyclass(name = "Experiment", module = "shareguard", frozen)]
pub struct PyExperiment {
    experiment: Experiment,
    /// The estimator's iteration it was asked at: observed once, by that estimator state.
    iteration: usize,
    reference: Vec<f64>,
}

#[pymethods]
impl PyExperiment {
    /// t_k = k Δt, s.
    #[getter]
    fn time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let dt = self.experiment.sample_period_s();
        array(
            py,
            (0..self.reference.len()).map(|k| k as f64 * dt).collect(),
        )
    }

    /// The reference r(t_k) to fly (the same unit as the outputs, m for a quadrotor axis).
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.reference.clone())
    }

    /// The frequencies the reference excites, rad/s (ascending).
    #[getter]
    fn frequencies_rad_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.experiment.frequencies_rad_s())
    }

    /// Seconds each robot flies (settle time and fit window).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.experiment.duration_s()
    }

    /// Δt of the reference and of the outputs to log, s.
    #[getter]
    fn sample_period_s(&self) -> f64 {
        self.experiment.sample_period_s()
    }

    /// The estimator iteration this experiment belongs to (0 for the first).
    #[getter]
    fn iteration(&self) -> usize {
        self.iteration
    }

    /// The plan as a dict (the JSON of the library's plan).
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialised(py, &self.experiment)
    }

    fn __repr__(&self) -> String {
        let frequencies: Vec<String> = self
            .experiment
            .frequencies_rad_s()
            .iter()
            .map(|w| format!("{w:.4}"))
            .collect();
        format!(
            "Experiment(iteration={}, frequencies_rad_s=[{}], duration_s={:.3})",
            self.iteration,
            frequencies.join(", "),
            self.experiment.duration_s()
        )
    }
}

/// Algorithm 1 for one axis: N sources against one target, ask/tell.
#[pyclass(name = "Estimator", module = "shareguard")]
#[derive(Clone)]
pub struct PyEstimator {
    estimator: Estimator,
    names: Vec<String>,
    target_seconds: f64,
}

/// The source names of `sources`: a list of names, or a dict whose keys are.
fn source_names(sources: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let names: Vec<String> = if let Ok(dict) = sources.cast::<PyDict>() {
        dict.keys().extract()
    } else {
        sources.extract()
    }
    .map_err(|_| {
        input(format!(
            "sources: expected a list of names (or a dict name → system), got {}",
            type_name(sources)
        ))
    })?;
    if names.is_empty() {
        return Err(input("sources: give at least one source name"));
    }
    if names.len() > MAX_SOURCES {
        return Err(input(format!(
            "sources: {} names; give at most {MAX_SOURCES} (each iteration refits one Gaussian process per source)",
            names.len()
        )));
    }
    for name in &names {
        check_name(name).map_err(|e| input(format!("sources: {e}")))?;
    }
    if let Some(repeated) = first_repeated(&names) {
        return Err(input(format!("sources: `{repeated}` is given twice")));
    }
    Ok(names)
}

/// `**options` (and `design`) as the library's [`EstimatorOptions`]: the keys of `[certify]`.
fn estimator_options(
    design: Option<&str>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<EstimatorOptions> {
    let mut json = match options {
        Some(options) => to_json(options.as_any(), "options")?,
        None => serde_json::Value::Object(Default::default()),
    };
    if let Some(design) = design {
        json["design"] = serde_json::Value::String(design.to_string());
    }
    serde_json::from_value(json).map_err(|e| input(format!("Estimator: {e}")))
}

/// A refused observation: a log to fly again, or bad input.
fn driver_error(error: DriverError) -> PyErr {
    match error {
        DriverError::Fit { .. } | DriverError::Flight { .. } => log_rejected(error.to_string()),
        DriverError::Estimator(EstimatorError::Gp { .. }) => runtime(error.to_string()),
        other => input(other.to_string()),
    }
}

#[pymethods]
impl PyEstimator {
    #[new]
    #[pyo3(signature = (sources, band, amplitude = 1.0, seed = 0, design = None, **options))]
    fn new(
        sources: &Bound<'_, PyAny>,
        band: (f64, f64),
        amplitude: f64,
        seed: u64,
        design: Option<&str>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let names = source_names(sources)?;
        let config = estimator_options(design, options)?
            .config(band, amplitude, seed, 0.0)
            .map_err(|e| input(format!("Estimator: {e}")))?;
        let estimator =
            Estimator::new(config, names.len()).map_err(|e| input(format!("Estimator: {e}")))?;
        Ok(Self {
            estimator,
            names,
            target_seconds: 0.0,
        })
    }

    /// The next experiment to fly, or `None` once the estimate has converged (or stopped at
    /// `max_iterations`).
    fn suggest(&self) -> PyResult<Option<PyExperiment>> {
        let Some(experiment) = next_experiment(&self.estimator) else {
            return Ok(None);
        };
        let reference = experiment.reference().map_err(driver_error)?;
        Ok(Some(PyExperiment {
            experiment,
            iteration: self.estimator.iterations(),
            reference,
        }))
    }

    /// Tells the estimator the outputs logged while flying `experiment`: the target's and each
    /// source's (a dict name → array), every array sampled on `experiment.time`. A refused
    /// observation changes nothing.
    fn observe(
        &mut self,
        py: Python<'_>,
        experiment: &PyExperiment,
        target_output: &Bound<'_, PyAny>,
        source_outputs: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let current = next_experiment(&self.estimator);
        if experiment.iteration != self.estimator.iterations()
            || current.as_ref() != Some(&experiment.experiment)
        {
            return Err(input(format!(
                "observe: this experiment (iteration {}) is not the one the estimator asks for now (iteration {}): fly the one `suggest()` returns",
                experiment.iteration,
                self.estimator.iterations()
            )));
        }
        let target = finite_floats(target_output, "target_output")?;
        let sources = self.source_outputs(source_outputs)?;
        let mut names = vec!["target".to_string()];
        names.extend(self.names.iter().cloned());
        let plan = experiment.experiment.clone();
        let estimator = &mut self.estimator;
        py.detach(move || {
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let outputs: Vec<&[f64]> = sources.iter().map(Vec::as_slice).collect();
            observe_outputs(estimator, plan, &names, &target, &outputs)
        })
        .map_err(driver_error)?;
        // As a robot counts it: every sample of the reference flown for Δt.
        self.target_seconds +=
            experiment.reference.len() as f64 * experiment.experiment.sample_period_s();
        Ok(())
    }

    /// The estimate has converged: the stopping rule held.
    #[getter]
    fn converged(&self) -> bool {
        self.estimator.converged()
    }

    /// Experiments observed so far.
    #[getter]
    fn iterations(&self) -> usize {
        self.estimator.iterations()
    }

    /// Seconds the target has flown for the observed experiments (samples × Δt).
    #[getter]
    fn target_seconds(&self) -> f64 {
        self.target_seconds
    }

    /// The source names, in order.
    #[getter]
    fn sources(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The design: "multisine" or "paper".
    #[getter]
    fn design(&self) -> &'static str {
        self.estimator.config().design.name()
    }

    /// Per source with an estimate: `{e_hat, omega_star_rad_s, mean, sigma}` (Ê* = μ + 3σ at ω*).
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (name, estimate) in self.names.iter().zip(self.estimator.estimates()) {
            if let Some(estimate) = estimate {
                let value = serde_json::json!({
                    "e_hat": estimate.e_hat,
                    "omega_star_rad_s": estimate.omega_star_rad_s,
                    "mean": estimate.mean,
                    "sigma": estimate.sigma,
                });
                dict.set_item(name, to_python(py, &value)?)?;
            }
        }
        Ok(dict)
    }

    /// Per source, the certificate of its module on the desired trajectory `y_d` sampled at `t`
    /// (s, uniform from 0): the keys of `certify --json`'s `certificates[]`. `baseline_error` is
    /// ‖e_t,b‖₂ measured on the target's baseline (reference = y_d); without it no transfer is
    /// guaranteed.
    #[pyo3(signature = (t, y_d, baseline_error = None))]
    fn certify<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        y_d: &Bound<'py, PyAny>,
        baseline_error: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (trajectory, sample_period) = desired_trajectory(t, y_d)?;
        let estimator = &self.estimator;
        let names = &self.names;
        let certificates = py
            .detach(|| {
                certify_trajectory(estimator, names, &trajectory, sample_period, baseline_error)
            })
            .map_err(|e| match e {
                CertifyError::NotFinite { .. } => runtime(format!("certify: {e}")),
                other => input(format!("certify: {other}")),
            })?;
        let dict = PyDict::new(py);
        for certificate in &certificates {
            dict.set_item(&certificate.source, serialised(py, certificate)?)?;
        }
        Ok(dict)
    }

    /// A copy of the estimator in its current state (ask/tell from here on is independent).
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Estimator(sources={:?}, iterations={}, converged={}, design={:?})",
            self.names,
            self.estimator.iterations(),
            self.estimator.converged(),
            self.design()
        )
    }
}

impl PyEstimator {
    /// One output per source, in the estimator's order, from a dict name → array.
    fn source_outputs(&self, value: &Bound<'_, PyAny>) -> PyResult<Vec<Vec<f64>>> {
        let dict = dict(value, "source_outputs", "source name → array")?;
        for key in dict.keys() {
            let key: String = key.extract().unwrap_or_default();
            if !self.names.contains(&key) {
                return Err(input(format!(
                    "source_outputs: `{key}` is not a source of this estimator ({})",
                    self.names.join(", ")
                )));
            }
        }
        self.names
            .iter()
            .map(|name| match dict.get_item(name)? {
                Some(output) => finite_floats(&output, &format!("source_outputs[{name:?}]")),
                None => Err(input(format!(
                    "source_outputs: no output of source `{name}`: give every source's"
                ))),
            })
            .collect()
    }
}

/// y_d sampled at `t` (uniform from 0) as a trajectory, and its sample period.
fn desired_trajectory(t: &Bound<'_, PyAny>, y_d: &Bound<'_, PyAny>) -> PyResult<(Trajectory, f64)> {
    let times = finite_floats(t, "t")?;
    let values = finite_floats(y_d, "y_d")?;
    if times.len() != values.len() {
        return Err(input(format!(
            "t and y_d: {} and {} samples; give one time per sample",
            times.len(),
            values.len()
        )));
    }
    let sample_period = uniform_period(&times, "t")?;
    let trajectory = SampledTrajectory::new("y_d", "y", times, values).ok_or_else(|| {
        input("t: the times must start at 0 and increase, with at least two samples")
    })?;
    Ok((Trajectory::Sampled(trajectory), sample_period))
}
