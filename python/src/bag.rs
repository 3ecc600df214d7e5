//! `shareguard.read_bag()`: a ROS 2 bag's flight log as numpy arrays, for `Study.ingest`.

use std::io::Read;
use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use shareguard_bag::{read_log, MAX_BAG_BYTES};

use crate::convert::array;
use crate::errors::{input, io};

/// The flight log a ROS 2 bag (MCAP) holds on `reference_topic` (the setpoints flown) and
/// `output_topic` (the measured pose), as `study ingest LOG.mcap` reads it: a dict with `t` (s
/// from the first reference message), and `reference` and `output`, each a dict axis → array
/// (the output interpolated onto the reference's stamps), for `axes` (of "x", "y", "z").
#[pyfunction]
#[pyo3(signature = (path, reference_topic, output_topic, axes = vec!["x".to_string(), "y".to_string(), "z".to_string()]))]
pub fn read_bag<'py>(
    py: Python<'py>,
    path: PathBuf,
    reference_topic: &str,
    output_topic: &str,
    axes: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let name = path.display().to_string();
    let metadata = std::fs::metadata(&path).map_err(|e| io(format!("{name}: {e}")))?;
    if !metadata.is_file() {
        return Err(input(format!(
            "{name}: not a file: give the bag's .mcap file"
        )));
    }
    if metadata.len() > MAX_BAG_BYTES {
        return Err(too_large(&name, metadata.len()));
    }
    // Read through a bounded reader: the file may have grown since its size was checked.
    let mut bytes = Vec::new();
    std::fs::File::open(&path)
        .and_then(|file| file.take(MAX_BAG_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| io(format!("{name}: {e}")))?;
    if bytes.len() as u64 > MAX_BAG_BYTES {
        return Err(too_large(&name, bytes.len() as u64));
    }
    let axes: Vec<&str> = axes.iter().map(String::as_str).collect();
    let log = py
        .detach(|| read_log(&bytes, reference_topic, output_topic, &axes))
        .map_err(|e| input(format!("{name}: {e}")))?;
    let shareguard_bag::BagLog {
        axes,
        time_s,
        reference,
        output,
    } = log;
    let per_axis = |columns: Vec<Vec<f64>>| -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (axis, values) in axes.iter().zip(columns) {
            dict.set_item(axis, array(py, values))?;
        }
        Ok(dict)
    };
    let dict = PyDict::new(py);
    dict.set_item("t", array(py, time_s))?;
    dict.set_item("reference", per_axis(reference)?)?;
    dict.set_item("output", per_axis(output)?)?;
    Ok(dict)
}

/// A bag beyond [`MAX_BAG_BYTES`], named with its size.
fn too_large(name: &str, bytes: u64) -> PyErr {
    input(format!(
        "{name}: {bytes} bytes, beyond the {MAX_BAG_BYTES} a bag may have: record only the two topics"
    ))
}
