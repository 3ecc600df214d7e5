//! `shareguard.fit_response()`: frequency responses from a log of any excitation.

use numpy::{Complex64 as NumpyComplex, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use shareguard::experiment::fit_logged;

use crate::convert::{array, finite_floats};
use crate::errors::input;

/// Ĝ(jω) at each of `frequencies_rad_s` from `reference` and `output` logged at `t` (s, any
/// spacing; fit a stretch after the transients): a dict of numpy arrays `frequencies_rad_s`,
/// `response` (complex), `standard_error` (√E|Ĝ − G|²) and `reference_amplitude` (|R(ω)|).
#[pyfunction]
pub fn fit_response<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    output: &Bound<'py, PyAny>,
    frequencies_rad_s: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let time = finite_floats(t, "t")?;
    let reference = finite_floats(reference, "reference")?;
    let output = finite_floats(output, "output")?;
    let frequencies = finite_floats(frequencies_rad_s, "frequencies_rad_s")?;
    let fitted = py
        .detach(|| fit_logged(&time, &reference, &output, &frequencies))
        .map_err(|e| input(format!("fit_response: {e}")))?;
    let dict = PyDict::new(py);
    dict.set_item("frequencies_rad_s", array(py, frequencies))?;
    let response: Vec<NumpyComplex> = fitted
        .iter()
        .map(|f| NumpyComplex::new(f.response[0], f.response[1]))
        .collect();
    dict.set_item("response", PyArray1::from_vec(py, response))?;
    dict.set_item(
        "standard_error",
        array(py, fitted.iter().map(|f| f.standard_error).collect()),
    )?;
    dict.set_item(
        "reference_amplitude",
        array(py, fitted.iter().map(|f| f.reference_amplitude).collect()),
    )?;
    Ok(dict)
}
