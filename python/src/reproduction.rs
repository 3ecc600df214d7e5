//! `shareguard.reproduce()`: the paper's Sec. V in simulation, the same call as
//! `shareguard reproduce`.

use std::path::PathBuf;

use pyo3::prelude::*;
use shareguard_reproduce::{reproduce as run, Options, ReproduceError, Silent};

use crate::convert::to_python;
use crate::errors::{input, runtime};

fn error(e: ReproduceError) -> PyErr {
    match e {
        ReproduceError::Input(m) => input(m),
        ReproduceError::Runtime(m) => runtime(m),
    }
}

/// Runs the reproduction (minutes; `quick=True`: a reduced run) and returns the dict
/// `reproduce --json` prints; with `out`, its files (report.md, tables, plots) are written there
/// all at once, as the CLI writes them.
#[pyfunction]
#[pyo3(signature = (out = None, seed = 0, quick = false))]
pub fn reproduce(
    py: Python<'_>,
    out: Option<PathBuf>,
    seed: u64,
    quick: bool,
) -> PyResult<Bound<'_, PyAny>> {
    let options = Options {
        out: out.clone().unwrap_or_else(|| PathBuf::from("reproduction")),
        quick,
        seed,
    };
    let reproduction = py.detach(|| run(&options, &Silent)).map_err(error)?;
    if let Some(dir) = &out {
        py.detach(|| reproduction.publish(dir)).map_err(error)?;
    }
    to_python(py, &reproduction.result)
}
