//! `shareguard.TransferFunction`: G(s) = num(s)/den(s) · e^{−sτ}, coefficients highest power
//! first (python-control's order), τ the delay in seconds.

use numpy::{Complex64 as NumpyComplex, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyTuple, PyType};
use shareguard_lti::{simulate, FrequencyResponse, TransferFunction};

use crate::convert::{dict, dict_key, finite_floats, floats, type_name};
use crate::errors::input;

/// A continuous-time SISO transfer function with delay (the library's, the one `analyze` and
/// `certify` read from `[systems.NAME]`).
#[pyclass(
    name = "TransferFunction",
    module = "shareguard",
    frozen,
    from_py_object
)]
#[derive(Clone)]
pub struct PyTransferFunction {
    pub inner: TransferFunction,
}

fn built(num: &[f64], den: &[f64], delay: f64) -> PyResult<TransferFunction> {
    TransferFunction::new(num, den, delay).map_err(|e| input(format!("TransferFunction: {e}")))
}

#[pymethods]
impl PyTransferFunction {
    #[new]
    #[pyo3(signature = (num, den, delay = 0.0))]
    fn new(num: &Bound<'_, PyAny>, den: &Bound<'_, PyAny>, delay: f64) -> PyResult<Self> {
        let num = floats(num, "num")?;
        let den = floats(den, "den")?;
        Ok(Self {
            inner: built(&num, &den, delay)?,
        })
    }

    /// The system of a SISO python-control `TransferFunction` (or any LTI system
    /// `control.tfdata` accepts) with a delay of `delay` s, which python-control does not carry.
    #[classmethod]
    #[pyo3(signature = (sys, delay = 0.0))]
    fn from_control(
        _cls: &Bound<'_, PyType>,
        sys: &Bound<'_, PyAny>,
        delay: f64,
    ) -> PyResult<Self> {
        Ok(Self {
            inner: from_control(sys, delay, "sys")?,
        })
    }

    /// Numerator coefficients, highest power of s first.
    #[getter]
    fn num(&self) -> Vec<f64> {
        self.inner.num().coefficients().to_vec()
    }

    /// Denominator coefficients, highest power of s first.
    #[getter]
    fn den(&self) -> Vec<f64> {
        self.inner.den().coefficients().to_vec()
    }

    /// τ, seconds.
    #[getter]
    fn delay(&self) -> f64 {
        self.inner.delay()
    }

    /// G(jω) at every ω (rad/s), the delay exact.
    fn frequency_response<'py>(
        &self,
        py: Python<'py>,
        omega_rad_s: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<NumpyComplex>>> {
        let omegas = finite_floats(omega_rad_s, "omega_rad_s")?;
        let response: Vec<NumpyComplex> = omegas
            .iter()
            .map(|&w| {
                let g = self.inner.frequency_response(w);
                NumpyComplex::new(g.re, g.im)
            })
            .collect();
        Ok(PyArray1::from_vec(py, response))
    }

    /// The output from rest for `u` held over each sample period `sample_period` s (the exact
    /// zero-order-hold discretisation; the delay shifts the output, linearly interpolated).
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
        sample_period: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = finite_floats(u, "u")?;
        let system = self.inner.clone();
        let y = py
            .detach(move || simulate(&system, &u, sample_period))
            .map_err(|e| input(format!("simulate: {e}")))?;
        Ok(crate::convert::array(py, y))
    }

    /// The poles of the rational part (rad/s, complex).
    #[getter]
    fn poles<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<NumpyComplex>> {
        complex_array(py, self.inner.poles())
    }

    /// The zeros of the rational part (rad/s, complex).
    #[getter]
    fn zeros<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<NumpyComplex>> {
        complex_array(py, self.inner.zeros())
    }

    fn __repr__(&self) -> String {
        format!(
            "TransferFunction({:?}, {:?}, delay={})",
            self.num(),
            self.den(),
            self.inner.delay()
        )
    }

    fn __str__(&self) -> String {
        self.inner.to_string()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyTransferFunction>()
            .is_ok_and(|o| o.inner == self.inner)
    }
}

fn complex_array<'py>(
    py: Python<'py>,
    values: Vec<shareguard_lti::Complex64>,
) -> Bound<'py, PyArray1<NumpyComplex>> {
    PyArray1::from_vec(
        py,
        values
            .into_iter()
            .map(|z| NumpyComplex::new(z.re, z.im))
            .collect(),
    )
}

/// A python-control system's coefficients through `shareguard._control` (python-control's own
/// API, kept in Python), then the library's checks.
fn from_control(sys: &Bound<'_, PyAny>, delay: f64, name: &str) -> PyResult<TransferFunction> {
    let py = sys.py();
    let helper = py.import("shareguard._control")?;
    let (num, den): (Vec<f64>, Vec<f64>) = helper
        .call_method1("siso_coefficients", (sys, name))?
        .extract()?;
    built(&num, &den, delay).map_err(|e| input(format!("{name}: {e}")))
}

/// A system argument: a `shareguard.TransferFunction`, a python-control system, or a tuple
/// `(system, delay_s)`; `name` is the argument in errors.
pub fn system(value: &Bound<'_, PyAny>, name: &str) -> PyResult<TransferFunction> {
    if let Ok(tf) = value.extract::<PyTransferFunction>() {
        return Ok(tf.inner);
    }
    if let Ok(pair) = value.cast::<PyTuple>() {
        if pair.len() == 2 {
            let delay: f64 = pair.get_item(1)?.extract().map_err(|_| {
                input(format!(
                    "{name}: a (system, delay) pair needs the delay in seconds as a number"
                ))
            })?;
            let inner = pair.get_item(0)?;
            if let Ok(tf) = inner.extract::<PyTransferFunction>() {
                return built(
                    tf.inner.num().coefficients(),
                    tf.inner.den().coefficients(),
                    tf.inner.delay() + delay,
                )
                .map_err(|e| input(format!("{name}: {e}")));
            }
            return from_control(&inner, delay, name);
        }
    }
    let module = value
        .get_type()
        .module()
        .map(|m| m.to_string())
        .unwrap_or_default();
    if module.starts_with("control") {
        return from_control(value, 0.0, name);
    }
    Err(input(format!(
        "{name}: expected a shareguard.TransferFunction, a python-control system or a (system, delay) pair, got {}",
        type_name(value)
    )))
}

/// A dict name → system, in its order.
pub fn named_systems(
    value: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Vec<(String, TransferFunction)>> {
    let dict = dict(value, name, "name → system")?;
    let mut systems = Vec::new();
    for (key, item) in dict.iter() {
        let key = dict_key(&key, name, "a name (str)")?;
        let system = system(&item, &format!("{name}[{key:?}]"))?;
        systems.push((key, system));
    }
    Ok(systems)
}
