//! Python values to and from the library's: 1-D float arrays (any sequence or numpy array of
//! numbers), JSON-like dicts, and the checks that name the argument a bad value came in.

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use crate::errors::input;

/// The most samples one array may carry (the library's signal limit, 2·10⁶).
const MAX_ARRAY_SAMPLES: usize = shareguard::limits::MAX_SIGNAL_SAMPLES;

/// `value` as a vector of floats: a 1-D numpy array or a sequence of numbers; `name` is the
/// argument's name in the error.
pub fn floats(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let array: PyArrayLike1<'_, f64, AllowTypeChange> = value.extract().map_err(|_| {
        input(format!(
            "{name}: expected a 1-D array of numbers (a numpy array or a list), got {}",
            type_name(value)
        ))
    })?;
    let view = array.as_array();
    if view.len() > MAX_ARRAY_SAMPLES {
        return Err(input(format!(
            "{name}: {} samples, beyond the limit of {MAX_ARRAY_SAMPLES}",
            view.len()
        )));
    }
    Ok(view.iter().copied().collect())
}

/// [`floats`], every value finite.
pub fn finite_floats(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let values = floats(value, name)?;
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(input(format!(
            "{name}[{index}] = {}: every sample must be a finite number",
            values[index]
        )));
    }
    Ok(values)
}

/// A numpy array of `values`.
pub fn array<'py>(py: Python<'py>, values: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, values)
}

/// `value` as a dict, or an [`input`] error "`name`: expected a dict `shape`, got T".
pub fn dict<'a, 'py>(
    value: &'a Bound<'py, PyAny>,
    name: &str,
    shape: &str,
) -> PyResult<&'a Bound<'py, PyDict>> {
    value.cast::<PyDict>().map_err(|_| {
        input(format!(
            "{name}: expected a dict {shape}, got {}",
            type_name(value)
        ))
    })
}

/// A dict's key as a string, or an [`input`] error "`name`: every key must be `what`, got T".
pub fn dict_key(key: &Bound<'_, PyAny>, name: &str, what: &str) -> PyResult<String> {
    key.extract().map_err(|_| {
        input(format!(
            "{name}: every key must be {what}, got {}",
            type_name(key)
        ))
    })
}

/// The Python type's name of `value`, for messages.
pub fn type_name(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an unknown type".into())
}

/// A JSON value as Python: objects as dicts, arrays as lists, null as None.
pub fn to_python<'py>(py: Python<'py>, value: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => PyInt::new(py, i).into_any(),
            (None, Some(u)) => PyInt::new(py, u).into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(to_python(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (key, item) in map {
                dict.set_item(key, to_python(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

/// A serialisable library value as Python (through its JSON form, the same as `--json`'s).
pub fn serialised<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value)
        .map_err(|e| crate::errors::runtime(format!("cannot convert the result: {e}")))?;
    to_python(py, &json)
}

/// A Python value of plain data (None, bool, int, float, str, list/tuple, dict with str keys) as
/// JSON; `name` is where it came from, in errors.
pub fn to_json(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Value> {
    if value.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        if let Ok(i) = value.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = value.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Err(input(format!(
            "{name}: the integer {value} is out of range"
        )));
    }
    if let Ok(f) = value.extract::<f64>() {
        if value.is_instance_of::<PyFloat>() || value.hasattr("__float__")? {
            return serde_json::Number::from_f64(f)
                .map(Value::Number)
                .ok_or_else(|| input(format!("{name} = {f}: give a finite number")));
        }
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (key, item) in dict.iter() {
            let key = dict_key(&key, name, "a string")?;
            let item = to_json(&item, &format!("{name}[{key:?}]"))?;
            map.insert(key, item);
        }
        return Ok(Value::Object(map));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in value.try_iter()?.enumerate() {
            items.push(to_json(&item?, &format!("{name}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    if let Ok(list) = value.call_method0("tolist") {
        // A numpy array or scalar.
        return to_json(&list, name);
    }
    Err(input(format!(
        "{name}: expected plain data (numbers, strings, lists, dicts), got {}",
        type_name(value)
    )))
}

/// Δt of uniformly sampled `times` (from 0, every step within 10⁻⁶ Δt of the mean).
pub fn uniform_period(times: &[f64], name: &str) -> PyResult<f64> {
    if times.len() < 2 || times[0] != 0.0 {
        return Err(input(format!(
            "{name}: give at least two times, starting at 0"
        )));
    }
    let dt = times[times.len() - 1] / (times.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(input(format!("{name}: the times must increase")));
    }
    for (k, &time) in times.iter().enumerate() {
        if (time - k as f64 * dt).abs() > 1e-6 * dt {
            return Err(input(format!(
                "{name}[{k}] = {time}: the times must be uniform (t_k = k·Δt, Δt = {dt}); resample first"
            )));
        }
    }
    Ok(dt)
}
