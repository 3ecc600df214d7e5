//! The module file: safetensors (an 8-byte little-endian header length, a JSON header naming each
//! tensor's dtype, shape and byte range, then the raw little-endian data) with the readable
//! header in `__metadata__`: robot, window, sample periods, normalisation, seconds of training
//! data, validation error and seed. Written and read here with serde_json; no IO (the CLI reads
//! and writes the bytes).
//!
//! Reading checks the whole header before copying any tensor, every key against its documented
//! range (the constants below): `format` = [`FORMAT`]; `robot` one of the fleet's names;
//! `description` at most [`MAX_DESCRIPTION_CHARS`] characters; `axes` = `x,y,z`; `window_past`,
//! `window_future` with 1 … [`MAX_WINDOW_INPUTS`] inputs in all; `window_step_samples` 1 …
//! [`MAX_WINDOW_STEP`]; `reference_sample_period_s` in [`REFERENCE_SAMPLE_PERIOD_S`];
//! `sample_period_s` = step × reference period; `training_seconds` in (0, 3600]; `seed` a u64;
//! `hidden` 1 … [`MAX_HIDDEN`]; per axis `normalisation` (see [`MAX_NORMALISATION_M`]),
//! `validation_rmse_m` and `train_rmse_m` in [0, [`MAX_RMSE_M`]], `epochs` ≤ [`MAX_EPOCHS`],
//! `best_epoch` ≤ `epochs`; no other key. The header is at most [`MAX_HEADER_BYTES`]; the tensors
//! are exactly the 21 a module has, F32, shaped by the window and width, finite, and their
//! `data_offsets` tile the data with no overlap or gap.

use std::ops::Range;

use serde_json::{Map, Value};
use shareguard_quadrotor::{Axis, ROBOT_NAMES};

use crate::dataset::Window;
use crate::mlp::{Dense, MlpWeights};
use crate::training::Normalisation;
use crate::{AxisModule, InverseError, InverseModule, ModuleHeader};

/// The `format` metadata value this version writes and reads.
pub const FORMAT: &str = "shareguard-inverse/1";

fn tensors(axis: &AxisModule) -> Vec<(String, Vec<usize>, &[f32])> {
    let a = axis.axis.name();
    let w = &axis.weights;
    let mut out = Vec::new();
    for (name, d) in [
        ("hidden1", &w.hidden1),
        ("hidden2", &w.hidden2),
        ("output", &w.output),
    ] {
        out.push((
            format!("{a}.{name}.weight"),
            vec![d.inputs, d.outputs],
            d.weight.as_slice(),
        ));
        out.push((
            format!("{a}.{name}.bias"),
            vec![d.outputs],
            d.bias.as_slice(),
        ));
    }
    out.push((
        format!("{a}.skip.weight"),
        vec![w.skip.len()],
        w.skip.as_slice(),
    ));
    out
}

fn metadata(module: &InverseModule) -> Map<String, Value> {
    let h = &module.header;
    let mut m = Map::new();
    let mut put = |k: &str, v: String| {
        m.insert(k.to_string(), Value::String(v));
    };
    put("format", FORMAT.into());
    put("robot", h.robot.clone());
    put("description", h.description.clone());
    put("axes", "x,y,z".into());
    put("window_past", h.window.past.to_string());
    put("window_future", h.window.future.to_string());
    put("window_step_samples", h.window.step.to_string());
    put(
        "sample_period_s",
        (h.window.step as f64 * h.reference_sample_period_s).to_string(),
    );
    put(
        "reference_sample_period_s",
        h.reference_sample_period_s.to_string(),
    );
    put("training_seconds", h.training_seconds.to_string());
    put("seed", h.seed.to_string());
    put("hidden", h.hidden.to_string());
    put("output", "y_r(t) - y_d(t), m".into());
    put(
        "input",
        "y_d(t + j*sample_period_s) - y_d(t), j = -window_past..window_future, j != 0, m".into(),
    );
    for a in &module.axes {
        let n = a.axis.name();
        put(
            &format!("{n}.normalisation"),
            serde_json::to_string(&a.normalisation).expect("normalisation is JSON"),
        );
        put(
            &format!("{n}.validation_rmse_m"),
            a.validation_rmse_m.to_string(),
        );
        put(&format!("{n}.train_rmse_m"), a.train_rmse_m.to_string());
        put(&format!("{n}.epochs"), a.epochs.to_string());
        put(&format!("{n}.best_epoch"), a.best_epoch.to_string());
    }
    m
}

/// The file's bytes.
pub fn to_bytes(module: &InverseModule) -> Vec<u8> {
    let mut header = Map::new();
    header.insert("__metadata__".into(), Value::Object(metadata(module)));
    let mut data = Vec::new();
    for axis in &module.axes {
        for (name, shape, values) in tensors(axis) {
            let begin = data.len();
            for v in values {
                data.extend_from_slice(&v.to_le_bytes());
            }
            header.insert(
                name,
                serde_json::json!({"dtype": "F32", "shape": shape, "data_offsets": [begin, data.len()]}),
            );
        }
    }
    let mut json = serde_json::to_vec_pretty(&Value::Object(header)).expect("header is JSON");
    while json.len() % 8 != 0 {
        json.push(b' ');
    }
    let mut out = Vec::with_capacity(8 + json.len() + data.len());
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.extend_from_slice(&data);
    out
}

/// The largest JSON header read, bytes: a module at the largest window and width below needs
/// about 40 kB.
pub const MAX_HEADER_BYTES: u64 = 1 << 20;
/// Window inputs (`window_past` + `window_future`) and hidden width (`hidden`) of a module: at
/// most 256 each, so that one evaluation costs at most 256 × 256 + 256² multiply-adds and the
/// tensors hold at most 3 × 132 097 floats (1.6 MB).
pub const MAX_WINDOW_INPUTS: usize = 256;
/// See [`MAX_WINDOW_INPUTS`].
pub const MAX_HIDDEN: usize = 256;
/// Reference samples per module sample (`window_step_samples`).
pub const MAX_WINDOW_STEP: usize = 1_000;
/// `reference_sample_period_s`, s: from the smallest sample period of any input to 1 s.
pub const REFERENCE_SAMPLE_PERIOD_S: (f64, f64) = (shareguard::limits::MIN_SAMPLE_PERIOD_S, 1.0);
/// Normalisation means (absolute value) and standard deviations, m: [`NORMALISATION_STD_M`] and
/// |mean| ≤ [`MAX_NORMALISATION_M`] (the offsets and differences are centimetres).
pub const MAX_NORMALISATION_M: f64 = 1e3;
/// See [`MAX_NORMALISATION_M`]; training floors a standard deviation at 10⁻⁶.
pub const NORMALISATION_STD_M: (f64, f64) = (1e-7, 1e3);
/// `training_seconds`: (0, the longest signal] s.
pub const MAX_TRAINING_SECONDS: f64 = shareguard::limits::MAX_SIGNAL_SECONDS;
/// `x.epochs` (and `best_epoch` ≤ `epochs`).
pub const MAX_EPOCHS: usize = 100_000;
/// `x.validation_rmse_m`, `x.train_rmse_m`: [0, this] m.
pub const MAX_RMSE_M: f64 = 1e3;
/// Characters of `description` (no control characters).
pub const MAX_DESCRIPTION_CHARS: usize = 200;

fn bad(message: impl Into<String>) -> InverseError {
    InverseError::ModuleFile(message.into())
}

/// A value as quoted in an error, in backticks and cut short (a hostile file's huge field is
/// not echoed).
fn quoted(text: &str) -> String {
    format!("`{}`", shareguard::text::quote(text))
}

/// The metadata keys besides the per-axis ones; `output` and `input` describe the tensors'
/// meaning and are not read.
const HEADER_KEYS: [&str; 14] = [
    "format",
    "robot",
    "description",
    "axes",
    "window_past",
    "window_future",
    "window_step_samples",
    "sample_period_s",
    "reference_sample_period_s",
    "training_seconds",
    "seed",
    "hidden",
    "output",
    "input",
];
/// The per-axis metadata keys, after `x.`, `y.` or `z.`.
const AXIS_KEYS: [&str; 5] = [
    "normalisation",
    "validation_rmse_m",
    "train_rmse_m",
    "epochs",
    "best_epoch",
];

/// The metadata and tensor entries of a safetensors header, and its data.
struct Parsed<'a> {
    metadata: Map<String, Value>,
    tensors: Map<String, Value>,
    data: &'a [u8],
}

impl Parsed<'_> {
    fn meta(&self, key: &str) -> Result<&str, InverseError> {
        match self.metadata.get(key) {
            Some(Value::String(text)) => Ok(text),
            Some(_) => Err(bad(format!("metadata `{key}` must be a string"))),
            None => Err(bad(format!("metadata `{key}` is missing"))),
        }
    }

    /// An integer metadata value in `[min, max]`.
    fn integer(&self, key: &str, min: usize, max: usize) -> Result<usize, InverseError> {
        let text = self.meta(key)?;
        match text.parse::<usize>() {
            Ok(v) if (min..=max).contains(&v) => Ok(v),
            _ => Err(bad(format!(
                "metadata `{key}` = {}: need an integer in [{min}, {max}]",
                quoted(text)
            ))),
        }
    }

    /// A finite metadata value that `valid` accepts; `range` says which in the message.
    fn real(
        &self,
        key: &str,
        valid: impl Fn(f64) -> bool,
        range: &str,
    ) -> Result<f64, InverseError> {
        let text = self.meta(key)?;
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() && valid(v) => Ok(v),
            _ => Err(bad(format!(
                "metadata `{key}` = {}: need {range}",
                quoted(text)
            ))),
        }
    }

    /// The byte range of tensor `name` after checking its dtype, shape and offsets against the
    /// data (nothing allocated).
    fn tensor_range(&self, name: &str, shape: &[usize]) -> Result<Range<usize>, InverseError> {
        let t = self
            .tensors
            .get(name)
            .ok_or_else(|| bad(format!("tensor `{name}` is missing")))?
            .as_object()
            .ok_or_else(|| bad(format!("tensor `{name}` must be a JSON object")))?;
        if t.get("dtype").and_then(Value::as_str) != Some("F32") {
            return Err(bad(format!("tensor `{name}`: dtype must be F32")));
        }
        let got: Option<Vec<u64>> = t
            .get("shape")
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(Value::as_u64).collect());
        let expected: Vec<u64> = shape.iter().map(|&d| d as u64).collect();
        if got.as_deref() != Some(&expected[..]) {
            let shown = t
                .get("shape")
                .map_or_else(|| "`none`".to_string(), |s| quoted(&s.to_string()));
            return Err(bad(format!(
                "tensor `{name}`: shape {shown} does not match the metadata's window and width (expected {expected:?})"
            )));
        }
        let offsets = t
            .get("data_offsets")
            .and_then(Value::as_array)
            .and_then(|a| match a.as_slice() {
                [b, e] => Some((b.as_u64()?, e.as_u64()?)),
                _ => None,
            });
        let Some((b, e)) = offsets else {
            return Err(bad(format!(
                "tensor `{name}`: data_offsets must be [begin, end], byte offsets into the data"
            )));
        };
        // The shape is bounded by the metadata's limits: no overflow.
        let bytes = 4 * expected.iter().product::<u64>();
        if b > e || e > self.data.len() as u64 {
            return Err(bad(format!(
                "tensor `{name}`: data_offsets [{b}, {e}] are outside the {} data bytes",
                self.data.len()
            )));
        }
        if e - b != bytes {
            return Err(bad(format!(
                "tensor `{name}`: data_offsets [{b}, {e}] hold {} bytes; its shape {shape:?} needs {bytes}",
                e - b
            )));
        }
        Ok(b as usize..e as usize)
    }

    /// The values in `range` of tensor `name`, all finite.
    fn values(&self, name: &str, range: Range<usize>) -> Result<Vec<f32>, InverseError> {
        let values: Vec<f32> = self.data[range]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!("tensor `{name}` holds non-finite values")));
        }
        Ok(values)
    }
}

/// Requires the tensors' byte ranges to tile the data exactly: no overlap, no gap, nothing after
/// (the safetensors rule that keeps a file from hiding other content).
fn check_layout(
    mut ranges: Vec<(Range<usize>, String)>,
    data_bytes: usize,
) -> Result<(), InverseError> {
    ranges.sort_by_key(|(r, _)| (r.start, r.end));
    let mut end = 0;
    let mut previous = "";
    for (range, name) in &ranges {
        if range.start < end {
            return Err(bad(format!(
                "tensors `{previous}` and `{name}`: data_offsets overlap"
            )));
        }
        if range.start > end {
            return Err(bad(format!(
                "data bytes {end} … {} belong to no tensor (data_offsets must tile the data)",
                range.start
            )));
        }
        end = range.end;
        previous = name;
    }
    if end != data_bytes {
        return Err(bad(format!(
            "data bytes {end} … {data_bytes} belong to no tensor (data_offsets must tile the data)"
        )));
    }
    Ok(())
}

/// The header's metadata, every key checked against its range.
fn read_header(p: &Parsed) -> Result<ModuleHeader, InverseError> {
    let format = p.meta("format")?;
    if format != FORMAT {
        return Err(bad(format!(
            "metadata `format` = {}: this build reads `{FORMAT}`",
            quoted(format)
        )));
    }
    let axes = p.meta("axes")?;
    if axes != "x,y,z" {
        return Err(bad(format!(
            "metadata `axes` = {}: need `x,y,z` (one network per axis)",
            quoted(axes)
        )));
    }
    let robot = p.meta("robot")?;
    if !ROBOT_NAMES.contains(&robot) {
        return Err(bad(format!(
            "metadata `robot` = {}: need one of {}",
            quoted(robot),
            ROBOT_NAMES.join(", ")
        )));
    }
    let description = p.meta("description")?;
    if description.chars().count() > MAX_DESCRIPTION_CHARS
        || description.chars().any(char::is_control)
    {
        return Err(bad(format!(
            "metadata `description`: need at most {MAX_DESCRIPTION_CHARS} characters and no control characters"
        )));
    }
    let past = p.integer("window_past", 0, MAX_WINDOW_INPUTS)?;
    let future = p.integer("window_future", 0, MAX_WINDOW_INPUTS)?;
    let window = Window {
        past,
        future,
        step: p.integer("window_step_samples", 1, MAX_WINDOW_STEP)?,
    };
    if !(1..=MAX_WINDOW_INPUTS).contains(&window.inputs()) {
        return Err(bad(format!(
            "metadata `window_past` + `window_future` = {}: need 1 … {MAX_WINDOW_INPUTS} inputs",
            window.inputs()
        )));
    }
    let hidden = p.integer("hidden", 1, MAX_HIDDEN)?;
    let (low, high) = REFERENCE_SAMPLE_PERIOD_S;
    let reference_sample_period_s = p.real(
        "reference_sample_period_s",
        |v| (low..=high).contains(&v),
        &format!("a number in [{low}, {high}] s"),
    )?;
    let spacing = window.step as f64 * reference_sample_period_s;
    p.real(
        "sample_period_s",
        |v| (v - spacing).abs() <= 1e-9 * spacing,
        &format!("window_step_samples × reference_sample_period_s = {spacing} s"),
    )?;
    let training_seconds = p.real(
        "training_seconds",
        |v| v > 0.0 && v <= MAX_TRAINING_SECONDS + 1e-6,
        &format!("a number in (0, {MAX_TRAINING_SECONDS}] s"),
    )?;
    let seed_text = p.meta("seed")?;
    let seed = seed_text.parse().map_err(|_| {
        bad(format!(
            "metadata `seed` = {}: need an integer in [0, {}]",
            quoted(seed_text),
            u64::MAX
        ))
    })?;
    // Checked last: a misspelt key is reported as the missing one above.
    for key in p.metadata.keys() {
        let per_axis = key
            .split_once('.')
            .is_some_and(|(a, k)| ["x", "y", "z"].contains(&a) && AXIS_KEYS.contains(&k));
        if !(per_axis || HEADER_KEYS.contains(&key.as_str())) {
            return Err(bad(format!(
                "metadata {} is not a key of `{FORMAT}`",
                quoted(key)
            )));
        }
    }
    Ok(ModuleHeader {
        robot: robot.to_string(),
        description: description.to_string(),
        window,
        reference_sample_period_s,
        training_seconds,
        seed,
        hidden,
    })
}

/// One axis's normalisation, `m` inputs, means and deviations in their documented ranges.
fn read_normalisation(p: &Parsed, a: &str, m: usize) -> Result<Normalisation, InverseError> {
    let key = format!("{a}.normalisation");
    let n: Normalisation = serde_json::from_str(p.meta(&key)?)
        .map_err(|e| bad(format!("metadata `{key}` is malformed: {e}")))?;
    let mean_ok = |v: f32| v.is_finite() && f64::from(v).abs() <= MAX_NORMALISATION_M;
    let (low, high) = NORMALISATION_STD_M;
    let std_ok = |v: f32| v.is_finite() && (low..=high).contains(&f64::from(v));
    if n.input_mean.len() != m
        || n.input_std.len() != m
        || !n.input_mean.iter().all(|v| mean_ok(*v))
        || !n.input_std.iter().all(|v| std_ok(*v))
        || !mean_ok(n.target_mean)
        || !std_ok(n.target_std)
    {
        return Err(bad(format!(
            "metadata `{key}`: need {m} input means and deviations (the window's inputs), means within ±{MAX_NORMALISATION_M} m and deviations in [{low}, {high}] m"
        )));
    }
    Ok(n)
}

/// Reads a module file's bytes; every error names the key or tensor at fault and its valid
/// range. The whole header is checked before any tensor is copied.
pub fn from_bytes(bytes: &[u8]) -> Result<InverseModule, InverseError> {
    if bytes.len() < 8 {
        return Err(bad(format!(
            "{} bytes: too short for a safetensors file (8-byte header length, JSON header, data)",
            bytes.len()
        )));
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
    if n > MAX_HEADER_BYTES {
        return Err(bad(format!(
            "the header length {n} exceeds the limit of {MAX_HEADER_BYTES} bytes: not a module file"
        )));
    }
    if n > (bytes.len() - 8) as u64 {
        return Err(bad(format!(
            "the header length {n} exceeds the file's {} bytes: not a safetensors file",
            bytes.len()
        )));
    }
    let n = n as usize;
    let header: Value = serde_json::from_slice(&bytes[8..8 + n])
        .map_err(|e| bad(format!("the JSON header is malformed: {e}")))?;
    let Value::Object(mut tensors) = header else {
        return Err(bad("the JSON header must be an object"));
    };
    let metadata = match tensors.remove("__metadata__") {
        Some(Value::Object(m)) => m,
        Some(_) => return Err(bad("`__metadata__` must be a JSON object")),
        None => return Err(bad("`__metadata__` is missing")),
    };
    let p = Parsed {
        metadata,
        tensors,
        data: &bytes[8 + n..],
    };
    let header = read_header(&p)?;
    let (m, hidden) = (header.window.inputs(), header.hidden);
    let layers = [
        ("hidden1", m, hidden),
        ("hidden2", hidden, hidden),
        ("output", hidden, 1),
    ];
    let mut expected: Vec<(String, Vec<usize>)> = Vec::new();
    for axis in Axis::ALL {
        let a = axis.name();
        for (layer, inputs, outputs) in layers {
            expected.push((format!("{a}.{layer}.weight"), vec![inputs, outputs]));
            expected.push((format!("{a}.{layer}.bias"), vec![outputs]));
        }
        expected.push((format!("{a}.skip.weight"), vec![m]));
    }
    if let Some(name) = p
        .tensors
        .keys()
        .find(|k| !expected.iter().any(|(e, _)| e == *k))
    {
        return Err(bad(format!(
            "tensor {} is not part of a `{FORMAT}` module",
            quoted(name)
        )));
    }
    let ranges: Vec<(Range<usize>, String)> = expected
        .iter()
        .map(|(name, shape)| Ok((p.tensor_range(name, shape)?, name.clone())))
        .collect::<Result<_, InverseError>>()?;
    let mut normalisations = Vec::with_capacity(3);
    let mut scores = Vec::with_capacity(3);
    for axis in Axis::ALL {
        let a = axis.name();
        normalisations.push(read_normalisation(&p, a, m)?);
        let rmse = |key: &str| {
            p.real(
                &format!("{a}.{key}"),
                |v| (0.0..=MAX_RMSE_M).contains(&v),
                &format!("a number in [0, {MAX_RMSE_M}] m"),
            )
        };
        let epochs = p.integer(&format!("{a}.epochs"), 0, MAX_EPOCHS)?;
        scores.push((
            rmse("validation_rmse_m")?,
            rmse("train_rmse_m")?,
            epochs,
            p.integer(&format!("{a}.best_epoch"), 0, epochs)?,
        ));
    }
    check_layout(ranges.clone(), p.data.len())?;
    let mut values = ranges
        .into_iter()
        .map(|(range, name)| p.values(&name, range))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter();
    let mut next = || values.next().expect("one range per expected tensor");
    let mut axes = Vec::with_capacity(3);
    for ((axis, normalisation), (validation_rmse_m, train_rmse_m, epochs, best_epoch)) in
        Axis::ALL.into_iter().zip(normalisations).zip(scores)
    {
        let mut dense = |inputs: usize, outputs: usize| Dense {
            inputs,
            outputs,
            weight: next(),
            bias: next(),
        };
        let (hidden1, hidden2, output) =
            (dense(m, hidden), dense(hidden, hidden), dense(hidden, 1));
        let weights = MlpWeights {
            hidden1,
            hidden2,
            output,
            skip: next(),
        };
        axes.push(AxisModule {
            axis,
            weights,
            normalisation,
            validation_rmse_m,
            train_rmse_m,
            epochs,
            best_epoch,
        });
    }
    let axes: [AxisModule; 3] = axes.try_into().expect("three axes");
    Ok(InverseModule { header, axes })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A module with the default window, built without training (instant).
    fn module() -> InverseModule {
        let window = Window {
            past: 20,
            future: 10,
            step: 5,
        };
        let m = window.inputs();
        let axes = Axis::ALL.map(|axis| AxisModule {
            axis,
            weights: MlpWeights::init(m, 16, axis.index() as u64),
            normalisation: Normalisation {
                input_mean: vec![0.001; m],
                input_std: vec![0.02; m],
                target_mean: 0.0,
                target_std: 0.01,
            },
            validation_rmse_m: 0.004,
            train_rmse_m: 0.003,
            epochs: 30,
            best_epoch: 28,
        });
        InverseModule {
            header: ModuleHeader {
                robot: "t".into(),
                description: "Crazyflie 2.0 (target)".into(),
                window,
                reference_sample_period_s: 0.01,
                training_seconds: 120.0,
                seed: 1,
                hidden: 16,
            },
            axes,
        }
    }

    /// The file's JSON header and data.
    fn split(bytes: &[u8]) -> (Map<String, Value>, Vec<u8>) {
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        let Value::Object(header) = serde_json::from_slice(&bytes[8..8 + n]).unwrap() else {
            panic!("header")
        };
        (header, bytes[8 + n..].to_vec())
    }

    fn join(header: &Map<String, Value>, data: &[u8]) -> Vec<u8> {
        let json = serde_json::to_vec(header).unwrap();
        let mut out = (json.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(&json);
        out.extend_from_slice(data);
        out
    }

    /// The error of reading the module after `edit` changed its header and data.
    fn error_after(edit: impl FnOnce(&mut Map<String, Value>, &mut Vec<u8>)) -> String {
        let (mut header, mut data) = split(&to_bytes(&module()));
        edit(&mut header, &mut data);
        from_bytes(&join(&header, &data))
            .expect_err("refused")
            .to_string()
    }

    fn with_meta(key: &str, value: Value) -> String {
        error_after(|h, _| {
            h["__metadata__"]
                .as_object_mut()
                .unwrap()
                .insert(key.into(), value);
        })
    }

    #[test]
    fn the_built_module_reads_back_and_survives_a_rewritten_header() {
        let module = module();
        assert_eq!(from_bytes(&to_bytes(&module)).unwrap(), module);
        let (header, data) = split(&to_bytes(&module));
        assert_eq!(from_bytes(&join(&header, &data)).unwrap(), module);
    }

    #[test]
    fn every_metadata_key_is_checked_against_its_range() {
        let s = |v: &str| Value::String(v.into());
        for (key, value, needles) in [
            (
                "reference_sample_period_s",
                s("1e-9"),
                vec!["[0.000001, 1] s"],
            ),
            (
                "reference_sample_period_s",
                s("NaN"),
                vec!["[0.000001, 1] s"],
            ),
            ("sample_period_s", s("0"), vec!["= 0.05 s"]),
            ("sample_period_s", s("NaN"), vec!["= 0.05 s"]),
            ("sample_period_s", s("0.5"), vec!["window_step_samples ×"]),
            ("axes", s("x,y,w"), vec!["need `x,y,z`"]),
            ("robot", s("s9"), vec!["t, s1, s2, s3, s4, s5"]),
            ("robot", s("../../escape"), vec!["t, s1"]),
            ("description", s("two\nlines"), vec!["control characters"]),
            ("description", s(&"d".repeat(300)), vec!["at most 200"]),
            ("window_past", s("18446744073709551615"), vec!["[0, 256]"]),
            ("window_past", s("-1"), vec!["[0, 256]"]),
            ("window_future", s("1e3"), vec!["[0, 256]"]),
            ("window_step_samples", s("0"), vec!["[1, 1000]"]),
            ("hidden", s("0"), vec!["[1, 256]"]),
            ("hidden", s("100000"), vec!["[1, 256]"]),
            ("training_seconds", s("inf"), vec!["(0, 3600] s"]),
            ("training_seconds", s("-1"), vec!["(0, 3600] s"]),
            ("training_seconds", s("1e9"), vec!["(0, 3600] s"]),
            ("seed", s("-1"), vec!["integer"]),
            ("x.epochs", s("1000000000"), vec!["[0, 100000]"]),
            ("y.best_epoch", s("31"), vec!["[0, 30]"]),
            ("z.validation_rmse_m", s("NaN"), vec!["[0, 1000] m"]),
            ("x.train_rmse_m", s("-0.1"), vec!["[0, 1000] m"]),
            (
                "format",
                s("shareguard-inverse/2"),
                vec!["shareguard-inverse/1"],
            ),
            ("hidden", Value::from(16), vec!["must be a string"]),
            ("x.window", s("1"), vec!["not a key"]),
            ("colour", s("red"), vec!["not a key"]),
        ] {
            let e = with_meta(key, value);
            assert!(e.contains(&format!("`{key}`")), "{key}: {e}");
            for needle in needles {
                assert!(e.contains(needle), "{key}: `{needle}` not in {e}");
            }
            assert!(!e.contains("re-train"), "{e}");
        }
        // A huge value is not echoed whole.
        let e = with_meta("hidden", Value::String("9".repeat(100_000)));
        assert!(e.len() < 200, "{e}");
    }

    #[test]
    fn normalisations_are_checked_against_the_window_and_their_ranges() {
        let normalisation = |mean: f32, std: f32, count: usize| {
            Value::String(
                serde_json::to_string(&Normalisation {
                    input_mean: vec![mean; count],
                    input_std: vec![std; count],
                    target_mean: 0.0,
                    target_std: 0.01,
                })
                .unwrap(),
            )
        };
        for value in [
            normalisation(0.0, 1e-30, 30),
            normalisation(0.0, 1e9, 30),
            normalisation(1e6, 0.01, 30),
            normalisation(0.0, 0.01, 29),
            Value::String("{\"input_mean\": [1e300]}".into()),
        ] {
            let e = with_meta("y.normalisation", value);
            assert!(e.contains("`y.normalisation`"), "{e}");
        }
    }

    #[test]
    fn tensors_must_match_the_metadata_and_tile_the_data() {
        let set = |name: &'static str, field: &'static str, value: Value| {
            move |h: &mut Map<String, Value>, _: &mut Vec<u8>| {
                h[name].as_object_mut().unwrap().insert(field.into(), value);
            }
        };
        let offsets = |h: &Map<String, Value>, name: &str| -> (u64, u64) {
            let o = h[name]["data_offsets"].as_array().unwrap();
            (o[0].as_u64().unwrap(), o[1].as_u64().unwrap())
        };
        // Shapes inconsistent with the metadata.
        let e = error_after(|h, _| {
            h["__metadata__"]["window_past"] = Value::String("21".into());
        });
        assert!(e.contains("`x.hidden1.weight`: shape `[30,16]`"), "{e}");
        let e = error_after(set(
            "y.hidden2.weight",
            "shape",
            serde_json::json!([u64::MAX, u64::MAX]),
        ));
        assert!(e.contains("`y.hidden2.weight`: shape"), "{e}");
        let e = error_after(set("z.output.bias", "dtype", "F64".into()));
        assert!(e.contains("`z.output.bias`: dtype"), "{e}");
        // Offsets outside the data, of the wrong length, malformed, overlapping, leaving a gap.
        let e = error_after(set(
            "x.skip.weight",
            "data_offsets",
            serde_json::json!([u64::MAX - 3, u64::MAX]),
        ));
        assert!(
            e.contains("`x.skip.weight`: data_offsets") && e.contains("outside"),
            "{e}"
        );
        let e = error_after(set(
            "x.skip.weight",
            "data_offsets",
            serde_json::json!([0, 4]),
        ));
        assert!(e.contains("needs 120"), "{e}");
        let e = error_after(set(
            "x.skip.weight",
            "data_offsets",
            serde_json::json!([-1, 119]),
        ));
        assert!(e.contains("[begin, end]"), "{e}");
        let e = error_after(|h, _| {
            let (b, _) = offsets(h, "x.hidden1.weight");
            h["x.hidden1.bias"]["data_offsets"] = serde_json::json!([b, b + 64]);
        });
        assert!(e.contains("overlap"), "{e}");
        let e = error_after(|_, data| data.extend_from_slice(&[0; 8]));
        assert!(e.contains("belong to no tensor"), "{e}");
        // Tensors not in a module; missing ones; non-finite values.
        let e = error_after(|h, _| {
            let t = h["x.skip.weight"].clone();
            h.insert("w.skip.weight".into(), t);
        });
        assert!(e.contains("`w.skip.weight` is not part"), "{e}");
        let e = error_after(|h, _| {
            h.remove("z.hidden1.bias");
        });
        assert!(e.contains("`z.hidden1.bias` is missing"), "{e}");
        let e = error_after(|h, data| {
            let (b, _) = offsets(h, "y.output.weight");
            data[b as usize..b as usize + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        });
        assert!(e.contains("`y.output.weight` holds non-finite"), "{e}");
    }

    #[test]
    fn the_header_length_is_checked_before_anything_is_read() {
        let bytes = to_bytes(&module());
        for n in [u64::MAX, MAX_HEADER_BYTES + 1] {
            let mut b = bytes.clone();
            b[..8].copy_from_slice(&n.to_le_bytes());
            let e = from_bytes(&b).unwrap_err().to_string();
            assert!(e.contains("limit of 1048576 bytes"), "{e}");
        }
        let mut b = bytes.clone();
        b[..8].copy_from_slice(&(bytes.len() as u64).to_le_bytes());
        let e = from_bytes(&b).unwrap_err().to_string();
        assert!(e.contains("exceeds the file's"), "{e}");
        let e = error_after(|h, _| {
            h.remove("__metadata__");
        });
        assert!(e.contains("`__metadata__` is missing"), "{e}");
    }
}
