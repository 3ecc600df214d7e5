//! `shareguard.analyze()`: exact analysis of known models, the dict of `analyze --json`
//! ([`shareguard::analysis_report::analyze_systems`], the function the CLI calls).

use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};
use shareguard::analysis_report::{analyze_systems, AnalyzeError, AnalyzeRequest};
use shareguard::{SampledTrajectory, SumOfSinusoids, Trajectory};

use crate::convert::{finite_floats, to_python, type_name};
use crate::errors::{input, runtime};
use crate::systems::{named_systems, system};

/// Seconds of a trajectory given as an expression alone.
const DEFAULT_DURATION_S: f64 = 20.0;

/// One trajectory argument: an expression (20 s), an (expression, duration_s) pair, or a
/// (t, y_d) pair of arrays (t uniform or not, from 0).
fn trajectory(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Trajectory> {
    let parse = |expression: &str, duration: f64| {
        SumOfSinusoids::parse(expression, duration)
            .map(Trajectory::from)
            .map_err(|e| input(format!("{name}: {e}")))
    };
    if let Ok(expression) = value.cast::<PyString>() {
        return parse(&expression.to_cow()?, DEFAULT_DURATION_S);
    }
    if let Ok(pair) = value.cast::<PyTuple>() {
        if pair.len() == 2 {
            let (first, second) = (pair.get_item(0)?, pair.get_item(1)?);
            if let Ok(expression) = first.cast::<PyString>() {
                let duration: f64 = second.extract().map_err(|_| {
                    input(format!(
                        "{name}: (expression, duration) needs the duration in s"
                    ))
                })?;
                return parse(&expression.to_cow()?, duration);
            }
            let times = finite_floats(&first, &format!("{name}[0] (t)"))?;
            let values = finite_floats(&second, &format!("{name}[1] (y_d)"))?;
            return SampledTrajectory::new(name, "y", times, values)
                .map(Trajectory::Sampled)
                .ok_or_else(|| {
                    input(format!(
                        "{name}: (t, y_d) needs as many times as samples, at least two, t increasing from 0"
                    ))
                });
        }
    }
    Err(input(format!(
        "{name}: expected an expression, (expression, duration_s) or (t, y_d), got {}",
        type_name(value)
    )))
}

/// Exact analysis of `target` against every source of `sources` (a dict name → system): the dict
/// of `shareguard analyze --json` (`file` is None).
#[pyfunction]
#[pyo3(signature = (target, sources, band = None, pade_order = 3, trajectories = None, sample_period = 0.001))]
pub fn analyze<'py>(
    py: Python<'py>,
    target: &Bound<'py, PyAny>,
    sources: &Bound<'py, PyAny>,
    band: Option<(f64, f64)>,
    pade_order: usize,
    trajectories: Option<&Bound<'py, PyAny>>,
    sample_period: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let mut request = AnalyzeRequest::new(
        "target",
        system(target, "target")?,
        named_systems(sources, "sources")?,
    );
    request.band = band;
    request.pade_order = pade_order;
    request.sample_period = sample_period;
    if let Some(trajectories) = trajectories {
        for (i, item) in trajectories.try_iter()?.enumerate() {
            request
                .trajectories
                .push(trajectory(&item?, &format!("trajectories[{i}]"))?);
        }
    }
    let report = py
        .detach(|| analyze_systems(&request))
        .map_err(|e| match e {
            AnalyzeError::Analysis { .. } => runtime(format!("analyze: {e}")),
            other => input(format!("analyze: {other}")),
        })?;
    to_python(py, &report.to_json())
}
