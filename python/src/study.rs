//! `shareguard.Study`: the study store of `shareguard study` (plans, logs, estimates,
//! certificates in one SQLite file), driven from Python. The store is the only state: every call
//! opens the file as the CLI's command of the same name does, so Python and the CLI can take
//! turns on one study. The dicts are the CLI's `--json` objects (the study crate builds both).

use shareguard::csv::columns_text;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use serde_json::Value;
use shareguard::estimator::Design;
use shareguard_study::flight_log::TrackingLog;
use shareguard_study::study::{DesiredAxis, SourceResidual};
use shareguard_study::{
    certify_json, next_json, BaselineError, ErrorKind, LogColumns, ReadOptions, Study, StudyConfig,
    StudyError, TimeUnit, FLIGHT_TEMPLATES,
};

use crate::convert::{
    array, dict, dict_key, finite_floats, to_json, to_python, type_name, uniform_period,
};
use crate::errors::{input, io, log_rejected, runtime};

/// A study's failure as the exception of its kind, with the library's message.
fn study_error(error: StudyError) -> PyErr {
    let message = error.to_string();
    match error.kind() {
        ErrorKind::Input => input(message),
        ErrorKind::BadLog => log_rejected(message),
        ErrorKind::Numerics => runtime(message),
        ErrorKind::Io => io(message),
    }
}

/// The name the arrays handed to `ingest` go by in the library's messages.
const INGESTED_LOG: &str = "the log given to Study.ingest";

/// The reference and output columns of a sinusoid's log, as `study ingest` reads them by default.
const SINUSOID_COLUMNS: (&str, &str) = ("reference", "output");

/// A log built from arrays: its CSV text, the (reference, output) columns to read (`{axis}`
/// templates for a flight) and, for a sinusoid's log given as a dict, the axis it names.
struct LogText {
    content: String,
    columns: (&'static str, &'static str),
    axis: Option<String>,
}

/// A study of Algorithm 1 on robots the caller flies: `next()` plans what to fly, `ingest()`
/// takes each log back, `status()` and `certify()` report, as `shareguard study` does on the
/// same file.
#[pyclass(name = "Study", module = "shareguard", frozen)]
pub struct PyStudy {
    path: PathBuf,
    config: StudyConfig,
}

/// One reference to fly: a single sinusoid's, or one per axis of a multisine flight.
enum Reference {
    Single(Vec<f64>),
    Axes(Vec<(String, Vec<f64>)>),
}

/// A planned item of `study next --json` and the reference to fly for it, every
/// `sample_period_s` s from t = 0.
struct Planned {
    item: Value,
    sample_period_s: f64,
    reference: Reference,
}

#[pymethods]
impl PyStudy {
    /// A new study at `path` (a file that must not exist yet) from `config`: a dict of the
    /// study's TOML keys (target, sources, axes, band, amplitude, min_amplitude, envelope, …,
    /// as in examples/study.toml) or a str of TOML text.
    #[staticmethod]
    fn create(py: Python<'_>, path: PathBuf, config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (name, text) = config_text(config)?;
        let created = py
            .detach(|| Study::create(&path, &name, &text))
            .map_err(study_error)?;
        Ok(Self {
            config: created.config.clone(),
            path,
        })
    }

    /// The study at `path` (read, not changed).
    #[staticmethod]
    fn open(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let opened = py
            .detach(|| Study::open_read_only(&path))
            .map_err(study_error)?;
        Ok(Self {
            config: opened.config.clone(),
            path,
        })
    }

    /// The study's file.
    #[getter]
    fn path(&self) -> &Path {
        &self.path
    }

    /// The target robot's name (whose tracking a shared module should improve).
    #[getter]
    fn target(&self) -> &str {
        &self.config.target
    }

    /// The source robots' names, in the study's order.
    #[getter]
    fn sources(&self) -> Vec<String> {
        self.config.sources.clone()
    }

    /// The axes studied, each with its own estimator.
    #[getter]
    fn axes(&self) -> Vec<String> {
        self.config.axes.clone()
    }

    /// "paper" (a sinusoid per axis and robot per iteration) or "multisine" (one flight per
    /// robot per iteration carrying every axis).
    #[getter]
    fn design(&self) -> &'static str {
        self.config.design.name()
    }

    /// The study as `shareguard study new --json` describes it (file, target, sources, axes,
    /// band_rad_s, schema_version).
    fn describe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let description = py
            .detach(|| Study::open_read_only(&self.path).and_then(|s| s.description()))
            .map_err(study_error)?;
        to_python(py, &description)
    }

    /// What every robot that needs one flies next, planned and stored (as `study next`): the
    /// items of `study next --json` as dicts, each with `time` (s, from 0 every
    /// `sample_period_s`) and `reference` to fly, an array for a sinusoid's experiment, a dict
    /// axis → array (faded in) for a multisine flight. An empty list: every axis has finished.
    fn next<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let planned = py.detach(|| plan_next(&self.path))?;
        let list = PyList::empty(py);
        for planned in planned {
            list.append(planned_dict(py, planned)?)?;
        }
        Ok(list)
    }

    /// Checks, fits and stores the log of `plan_id` flown by `robot`: `t` (as the robot logged
    /// it) and the reference flown and output measured at those times, arrays for a
    /// sinusoid's plan, dicts axis → array for a multisine flight (plain arrays in a one-axis
    /// study). The log is kept like any `study ingest` log (a CSV of `t,reference,output` or
    /// `t,{axis}_r,{axis}_a`). `time_unit` is t's unit, `"s"`, `"ms"`, `"us"` or `"ns"` (as
    /// `--time-unit`; stamps from any origin, a robot's clock or the epoch, are read from their
    /// first). Returns the dict of `study ingest --json`. A refused log changes nothing:
    /// `LogRejected` to fly it again, `InputError` for a log that is not of this plan.
    #[pyo3(signature = (robot, plan_id, t, reference, output, time_unit = "s"))]
    #[allow(clippy::too_many_arguments)]
    fn ingest<'py>(
        &self,
        py: Python<'py>,
        robot: &str,
        plan_id: &str,
        t: &Bound<'py, PyAny>,
        reference: &Bound<'py, PyAny>,
        output: &Bound<'py, PyAny>,
        time_unit: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let time_unit: TimeUnit = time_unit
            .parse()
            .map_err(|e: String| input(format!("time_unit: {e}")))?;
        let time = finite_floats(t, "t")?;
        let log = self.log_of(&time, reference, output)?;
        let outcome = py.detach(|| {
            let mut opened = Study::open(&self.path).map_err(study_error)?;
            if let Some(axis) = &log.axis {
                check_plan_axis(&opened, plan_id, axis)?;
            }
            let roles = LogColumns {
                time: "t",
                reference: Some(log.columns.0),
                output: Some(log.columns.1),
            };
            let options = ReadOptions {
                time_unit,
                bridge_gaps: true,
            };
            opened
                .ingest_log(robot, plan_id, INGESTED_LOG, &log.content, &roles, options)
                .map(|outcome| outcome.json(plan_id, robot))
                .map_err(study_error)
        })?;
        to_python(py, &outcome)
    }

    /// The dict of `study status --json`: per axis its iterations, convergence and each
    /// source's estimate, the robot seconds, the stored and imported sample counts.
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let status = py
            .detach(|| {
                let opened = Study::open_read_only(&self.path)?;
                let status = opened.status()?;
                Ok(status.json(&opened.config.sources))
            })
            .map_err(study_error)?;
        to_python(py, &status)
    }

    /// Every source's certificate for the desired trajectory `y_d` sampled at `t` (s, uniform
    /// from 0), as `study certify --json` gives them: `y_d` a dict axis → array (every axis of
    /// the study; another axis that moves is refused, as it has no estimate), a plain array in
    /// a one-axis study. `baseline_output` is the target's output logged flying `y_d` on its
    /// baseline (the same shape, the study's axes): ‖e_t,b‖₂ is computed from it less the
    /// target's measurement noise, and gives the verdict; without it, bounds only.
    /// `source_outputs` maps a source to its output logged flying `y_d` with its own module (the
    /// same shape; `study certify --source-residual`): that source gets the bound of the
    /// learned module, from ‖e_s,s‖₂ per axis and the output's spectrum.
    #[pyo3(signature = (t, y_d, baseline_output = None, source_outputs = None))]
    fn certify<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        y_d: &Bound<'py, PyAny>,
        baseline_output: Option<&Bound<'py, PyAny>>,
        source_outputs: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let time = finite_floats(t, "t")?;
        let sample_period = uniform_period(&time, "t")?;
        let desired = self.desired_axes(y_d, time.len())?;
        let outputs = baseline_output
            .map(|output| self.per_axis(output, "baseline_output", time.len()))
            .transpose()?;
        let residuals = match source_outputs {
            Some(value) => self.source_residuals(value, &time, &desired)?,
            None => BTreeMap::new(),
        };
        let report = py.detach(|| {
            let opened = Study::open_read_only(&self.path).map_err(study_error)?;
            let noise_std = opened.target_noise_std().map_err(study_error)?;
            let axes: Vec<DesiredAxis> = desired
                .iter()
                .map(|(axis, values)| DesiredAxis::sampled(axis, values, sample_period))
                .collect();
            let baseline = match outputs {
                Some(outputs) => {
                    let errors =
                        self.tracking_errors(&time, &desired, outputs, "baseline_output")?;
                    let seconds = time.len() as f64 * sample_period;
                    Some(BaselineError::new(&errors, &noise_std, seconds))
                }
                None => None,
            };
            let certificates = opened
                .certify_trajectory(&axes, baseline.map(|b| b.without_noise), &residuals)
                .map_err(study_error)?;
            Ok::<_, PyErr>(certify_json(&certificates, baseline, &noise_std))
        })?;
        to_python(py, &report)
    }

    /// Imports every sample the source `robot` has in the study at `path` (its target then
    /// flies alone at those frequencies first), as `study import`. Returns how many were new.
    fn import_from(&self, py: Python<'_>, path: PathBuf, robot: &str) -> PyResult<usize> {
        py.detach(|| Study::open(&self.path)?.import(&path, robot))
            .map_err(study_error)
    }

    fn __repr__(&self) -> String {
        format!(
            "Study(path={:?}, target={:?}, sources={:?}, axes={:?}, design={:?})",
            self.path.display().to_string(),
            self.config.target,
            self.config.sources,
            self.config.axes,
            self.design()
        )
    }
}

impl PyStudy {
    /// One array per axis of the study, in its order, from a dict axis → array (a plain array
    /// in a one-axis study); every array of `count` samples.
    fn per_axis(
        &self,
        value: &Bound<'_, PyAny>,
        name: &str,
        count: usize,
    ) -> PyResult<Vec<Vec<f64>>> {
        let axes = &self.config.axes;
        let Ok(dict) = value.cast::<PyDict>() else {
            if axes.len() == 1 {
                return Ok(vec![samples(value, name, count)?]);
            }
            return Err(input(format!(
                "{name}: expected a dict axis → array for the axes {}, got {}",
                axes.join(", "),
                type_name(value)
            )));
        };
        for key in dict.keys() {
            let key = dict_key(&key, name, "an axis name")?;
            if !axes.contains(&key) {
                return Err(input(format!(
                    "{name}: `{key}` is not an axis of this study ({})",
                    axes.join(", ")
                )));
            }
        }
        axes.iter()
            .map(|axis| match dict.get_item(axis)? {
                Some(values) => samples(&values, &format!("{name}[{axis:?}]"), count),
                None => Err(input(format!(
                    "{name}: no `{axis}`: give every axis of the study ({})",
                    axes.join(", ")
                ))),
            })
            .collect()
    }

    /// The CSV text of a robot's log of `reference` and `output` flown at `time`, as the
    /// study's design reads it.
    fn log_of(
        &self,
        time: &[f64],
        reference: &Bound<'_, PyAny>,
        output: &Bound<'_, PyAny>,
    ) -> PyResult<LogText> {
        if self.config.design == Design::Multisine {
            let references = self.per_axis(reference, "reference", time.len())?;
            let outputs = self.per_axis(output, "output", time.len())?;
            let mut header = vec!["t".to_string()];
            let mut columns = vec![time];
            for ((axis, reference), output) in
                self.config.axes.iter().zip(&references).zip(&outputs)
            {
                header.push(FLIGHT_TEMPLATES.0.replace("{axis}", axis));
                header.push(FLIGHT_TEMPLATES.1.replace("{axis}", axis));
                columns.push(reference);
                columns.push(output);
            }
            return Ok(LogText {
                content: columns_text(&header, &columns),
                columns: FLIGHT_TEMPLATES,
                axis: None,
            });
        }
        let (reference_axis, reference) = single_axis(reference, "reference", time.len())?;
        let (output_axis, output) = single_axis(output, "output", time.len())?;
        if let (Some(r), Some(o)) = (&reference_axis, &output_axis) {
            if r != o {
                return Err(input(format!(
                    "reference and output: axes `{r}` and `{o}`; give both on the plan's axis"
                )));
            }
        }
        let header = ["t", SINUSOID_COLUMNS.0, SINUSOID_COLUMNS.1].map(String::from);
        Ok(LogText {
            content: columns_text(&header, &[time, reference.as_slice(), output.as_slice()]),
            columns: SINUSOID_COLUMNS,
            axis: reference_axis.or(output_axis),
        })
    }

    /// y_d per axis: the study's axes in order (each required), then any other axis given.
    fn desired_axes(
        &self,
        y_d: &Bound<'_, PyAny>,
        count: usize,
    ) -> PyResult<Vec<(String, Vec<f64>)>> {
        let axes = &self.config.axes;
        let Ok(dict) = y_d.cast::<PyDict>() else {
            let values = self.per_axis(y_d, "y_d", count)?;
            return Ok(axes.iter().cloned().zip(values).collect());
        };
        let mut desired = Vec::with_capacity(dict.len());
        for axis in axes {
            let values = dict.get_item(axis)?.ok_or_else(|| {
                input(format!(
                    "y_d: no `{axis}`: give every axis of the study ({})",
                    axes.join(", ")
                ))
            })?;
            desired.push((
                axis.clone(),
                samples(&values, &format!("y_d[{axis:?}]"), count)?,
            ));
        }
        for (key, values) in dict.iter() {
            let key = dict_key(&key, "y_d", "an axis name")?;
            if !axes.contains(&key) {
                let values = samples(&values, &format!("y_d[{key:?}]"), count)?;
                desired.push((key, values));
            }
        }
        Ok(desired)
    }

    /// Per source of `value` (a dict source → output as `per_axis` reads it), its module's own
    /// error ‖e_s,s‖₂ per axis on `desired` and its output, as `study certify --source-residual`
    /// reads them from a log.
    fn source_residuals(
        &self,
        value: &Bound<'_, PyAny>,
        time: &[f64],
        desired: &[(String, Vec<f64>)],
    ) -> PyResult<BTreeMap<String, SourceResidual>> {
        let dict = dict(value, "source_outputs", "source → output")?;
        let mut residuals = BTreeMap::new();
        for (key, output) in dict.iter() {
            let source = dict_key(&key, "source_outputs", "a source's name")?;
            if !self.config.sources.contains(&source) {
                return Err(input(format!(
                    "source_outputs: `{source}` is not a source of this study ({})",
                    self.config.sources.join(", ")
                )));
            }
            let name = format!("source_outputs[{source:?}]");
            let outputs = self.per_axis(&output, &name, time.len())?;
            let norms = self.tracking_errors(time, desired, outputs.clone(), &name)?;
            residuals.insert(
                source,
                SourceResidual {
                    norms,
                    outputs: Some(outputs),
                },
            );
        }
        Ok(residuals)
    }

    /// Per axis of the study ‖y_a − y_d‖₂ of `outputs` flown on `desired` at `time`, as `study
    /// certify` reads them from a log; `name` is the argument in messages.
    fn tracking_errors(
        &self,
        time: &[f64],
        desired: &[(String, Vec<f64>)],
        outputs: Vec<Vec<f64>>,
        name: &str,
    ) -> PyResult<Vec<f64>> {
        let desired: Vec<Vec<f64>> = self
            .config
            .axes
            .iter()
            .map(|axis| {
                desired
                    .iter()
                    .find(|(a, _)| a == axis)
                    .map(|(_, values)| values.clone())
                    .unwrap_or_default()
            })
            .collect();
        TrackingLog::new(&self.config.axes, time.to_vec(), desired, outputs)
            .map(|log| log.errors)
            .map_err(|e| input(format!("{name}: {e}")))
    }
}

/// The configuration's name in messages and its TOML text, from a dict or a str.
fn config_text(config: &Bound<'_, PyAny>) -> PyResult<(String, String)> {
    if let Ok(text) = config.cast::<PyString>() {
        return Ok(("config".into(), text.to_cow()?.into_owned()));
    }
    if !config.is_instance_of::<PyDict>() {
        return Err(input(format!(
            "config: expected a dict of the study's keys or a str of TOML, got {}",
            type_name(config)
        )));
    }
    let json = to_json(config, "config")?;
    let table = toml::Value::try_from(&json).map_err(|e| {
        input(format!(
            "config: not expressible as TOML ({e}); leave out any None"
        ))
    })?;
    let text = toml::to_string(&table)
        .map_err(|e| input(format!("config: not expressible as TOML ({e})")))?;
    Ok(("config (dict, as TOML)".into(), text))
}

/// What `study next` plans, each item with its reference: the flights of a multisine study, the
/// experiments of a sinusoid one (their plans stored).
fn plan_next(path: &Path) -> PyResult<Vec<Planned>> {
    let opened = Study::open(path).map_err(study_error)?;
    if opened.config.design == Design::Multisine {
        let flights = opened.next_flights().map_err(study_error)?;
        let items = listed_items(&flights);
        return flights
            .iter()
            .zip(items)
            .map(|(flight, item)| {
                let references = opened
                    .flight_references(&flight.plan_id)
                    .map_err(study_error)?;
                Ok(Planned {
                    item,
                    sample_period_s: flight.sample_period_s,
                    reference: Reference::Axes(
                        opened.config.axes.iter().cloned().zip(references).collect(),
                    ),
                })
            })
            .collect();
    }
    let experiments = opened.next().map_err(study_error)?;
    let items = listed_items(&experiments);
    experiments
        .iter()
        .zip(items)
        .map(|(experiment, item)| {
            let reference = experiment
                .reference(experiment.sample_period_s)
                .map_err(|e| input(format!("plan `{}`: {e}", experiment.plan_id)))?;
            Ok(Planned {
                item,
                sample_period_s: experiment.sample_period_s,
                reference: Reference::Single(reference),
            })
        })
        .collect()
}

/// The items of `study next --json` for `planned`.
fn listed_items<T: serde::Serialize>(planned: &[T]) -> Vec<Value> {
    match next_json(planned, &[]) {
        Value::Object(mut map) => match map.remove("experiments") {
            Some(Value::Array(items)) => items,
            _ => Vec::new(),
        },
        _ => Vec::new(),
    }
}

/// A planned item as a dict with its `time` and `reference` arrays.
fn planned_dict<'py>(py: Python<'py>, planned: Planned) -> PyResult<Bound<'py, PyAny>> {
    let item = to_python(py, &planned.item)?;
    let dict = item.cast::<PyDict>()?;
    let count = match &planned.reference {
        Reference::Single(values) => values.len(),
        Reference::Axes(axes) => axes.first().map_or(0, |(_, values)| values.len()),
    };
    let dt = planned.sample_period_s;
    dict.set_item("time", times(py, count, dt))?;
    match planned.reference {
        Reference::Single(values) => dict.set_item("reference", array(py, values))?,
        Reference::Axes(axes) => {
            let references = PyDict::new(py);
            for (axis, values) in axes {
                references.set_item(axis, array(py, values))?;
            }
            dict.set_item("reference", references)?;
        }
    }
    Ok(item)
}

/// t_k = k Δt for k < `count`, s.
fn times(py: Python<'_>, count: usize, dt: f64) -> Bound<'_, PyArray1<f64>> {
    array(py, (0..count).map(|k| k as f64 * dt).collect())
}

/// `value` as `count` finite samples.
fn samples(value: &Bound<'_, PyAny>, name: &str, count: usize) -> PyResult<Vec<f64>> {
    let values = finite_floats(value, name)?;
    if values.len() != count {
        return Err(input(format!(
            "{name}: {} samples, but t has {count}: give one sample per time",
            values.len()
        )));
    }
    Ok(values)
}

/// A sinusoid's log: a plain array, or a dict holding one axis' (that axis returned).
fn single_axis(
    value: &Bound<'_, PyAny>,
    name: &str,
    count: usize,
) -> PyResult<(Option<String>, Vec<f64>)> {
    let Ok(dict) = value.cast::<PyDict>() else {
        return Ok((None, samples(value, name, count)?));
    };
    let mut items = dict.iter();
    match (items.next(), items.next()) {
        (Some((axis, values)), None) => {
            let axis: String = axis.extract().map_err(|_| {
                input(format!("{name}: the key must be the plan's axis, got {}", type_name(&axis)))
            })?;
            let values = samples(&values, &format!("{name}[{axis:?}]"), count)?;
            Ok((Some(axis), values))
        }
        _ => Err(input(format!(
            "{name}: a sinusoid's plan flies one axis: give one array (or a dict of that axis alone)"
        ))),
    }
}

/// Refuses a sinusoid's log given for another axis than its plan's (an unknown plan is left to
/// the library's message).
fn check_plan_axis(opened: &Study, plan_id: &str, axis: &str) -> PyResult<()> {
    let plan = opened
        .store()
        .plan(plan_id)
        .map_err(|e| study_error(e.into()))?;
    match plan {
        Some(plan) if plan.axis != axis => Err(input(format!(
            "plan `{plan_id}` is on axis `{}`, not `{axis}`",
            plan.axis
        ))),
        _ => Ok(()),
    }
}
