//! The module file: safetensors (an 8-byte little-endian header length, a JSON header naming each
//! tensor's dtype, shape and byte range, then the raw little-endian data) with the readable
//! header in `__metadata__`: robot, window, sample periods, normalisation, seconds of training
//! data, validation error and seed. Written and read here with serde_json; no IO (the CLI reads
//! and writes the bytes).

use serde_json::{Map, Value};
use shareguard_quadrotor::Axis;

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

fn bad(message: impl Into<String>) -> InverseError {
    InverseError::ModuleFile(message.into())
}

/// The metadata and tensors of a safetensors file.
struct Parsed<'a> {
    header: Map<String, Value>,
    data: &'a [u8],
}

impl Parsed<'_> {
    fn meta(&self, key: &str) -> Result<&str, InverseError> {
        self.header
            .get("__metadata__")
            .and_then(Value::as_object)
            .and_then(|m| m.get(key))
            .and_then(Value::as_str)
            .ok_or_else(|| {
                bad(format!(
                    "metadata `{key}` is missing (re-train the module with `shareguard train`)"
                ))
            })
    }

    fn number<T: std::str::FromStr>(&self, key: &str) -> Result<T, InverseError> {
        let text = self.meta(key)?;
        text.parse()
            .map_err(|_| bad(format!("metadata `{key}` = `{text}` is not a valid number")))
    }

    fn tensor(&self, name: &str, shape: &[usize]) -> Result<Vec<f32>, InverseError> {
        let t = self
            .header
            .get(name)
            .and_then(Value::as_object)
            .ok_or_else(|| bad(format!("tensor `{name}` is missing")))?;
        if t.get("dtype").and_then(Value::as_str) != Some("F32") {
            return Err(bad(format!("tensor `{name}`: dtype must be F32")));
        }
        let got: Option<Vec<usize>> = t.get("shape").and_then(Value::as_array).map(|a| {
            a.iter()
                .map(|v| v.as_u64().map_or(usize::MAX, |v| v as usize))
                .collect()
        });
        if got.as_deref() != Some(shape) {
            return Err(bad(format!(
                "tensor `{name}`: shape {:?} does not match the header's window and width (expected {shape:?})",
                got.unwrap_or_default()
            )));
        }
        let offsets: Vec<u64> = t
            .get("data_offsets")
            .and_then(Value::as_array)
            .map(|a| a.iter().filter_map(Value::as_u64).collect())
            .unwrap_or_default();
        let count: usize = shape.iter().product();
        let [b, e] = offsets[..] else {
            return Err(bad(format!(
                "tensor `{name}`: data_offsets must be [begin, end]"
            )));
        };
        let (b, e) = (b as usize, e as usize);
        if e < b || e > self.data.len() || e - b != 4 * count {
            return Err(bad(format!(
                "tensor `{name}`: data_offsets [{b}, {e}] do not fit the {} data bytes or its shape",
                self.data.len()
            )));
        }
        let values: Vec<f32> = self.data[b..e]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!("tensor `{name}` holds non-finite values")));
        }
        Ok(values)
    }
}

fn dense(p: &Parsed, name: &str, inputs: usize, outputs: usize) -> Result<Dense, InverseError> {
    Ok(Dense {
        inputs,
        outputs,
        weight: p.tensor(&format!("{name}.weight"), &[inputs, outputs])?,
        bias: p.tensor(&format!("{name}.bias"), &[outputs])?,
    })
}

/// Reads a module file's bytes; every error names the field at fault.
pub fn from_bytes(bytes: &[u8]) -> Result<InverseModule, InverseError> {
    if bytes.len() < 8 {
        return Err(bad(format!(
            "{} bytes: too short for a safetensors file (8-byte header length, JSON header, data)",
            bytes.len()
        )));
    }
    let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
    if n > (bytes.len() - 8) as u64 {
        return Err(bad(format!(
            "the header length {n} exceeds the file's {} bytes: not a safetensors file",
            bytes.len()
        )));
    }
    let n = n as usize;
    let header: Value = serde_json::from_slice(&bytes[8..8 + n])
        .map_err(|e| bad(format!("the JSON header is malformed: {e}")))?;
    let Value::Object(header) = header else {
        return Err(bad("the JSON header must be an object"));
    };
    let p = Parsed {
        header,
        data: &bytes[8 + n..],
    };
    let format = p.meta("format")?;
    if format != FORMAT {
        return Err(bad(format!(
            "metadata `format` = `{format}`: this build reads `{FORMAT}`"
        )));
    }
    let window = Window {
        past: p.number("window_past")?,
        future: p.number("window_future")?,
        step: p.number("window_step_samples")?,
    };
    if window.step == 0 || window.inputs() == 0 || window.inputs() > 4096 {
        return Err(bad(
            "metadata `window_*`: need a step ≥ 1 and between 1 and 4096 inputs",
        ));
    }
    let hidden: usize = p.number("hidden")?;
    if hidden == 0 || hidden > 4096 {
        return Err(bad(format!("metadata `hidden` = {hidden}: need 1 … 4096")));
    }
    let reference_sample_period_s: f64 = p.number("reference_sample_period_s")?;
    if !(reference_sample_period_s.is_finite() && reference_sample_period_s > 0.0) {
        return Err(bad("metadata `reference_sample_period_s` must be positive"));
    }
    let header = ModuleHeader {
        robot: p.meta("robot")?.to_string(),
        description: p.meta("description")?.to_string(),
        window,
        reference_sample_period_s,
        training_seconds: p.number("training_seconds")?,
        seed: p.number("seed")?,
        hidden,
    };
    let m = window.inputs();
    let mut axes = Vec::with_capacity(3);
    for axis in Axis::ALL {
        let a = axis.name();
        let normalisation: Normalisation =
            serde_json::from_str(p.meta(&format!("{a}.normalisation"))?)
                .map_err(|e| bad(format!("metadata `{a}.normalisation` is malformed: {e}")))?;
        if normalisation.input_mean.len() != m
            || normalisation.input_std.len() != m
            || !normalisation
                .input_std
                .iter()
                .all(|s| s.is_finite() && *s > 0.0)
            || !(normalisation.target_std.is_finite() && normalisation.target_std > 0.0)
        {
            return Err(bad(format!(
                "metadata `{a}.normalisation`: need {m} means and positive standard deviations"
            )));
        }
        let weights = MlpWeights {
            hidden1: dense(&p, &format!("{a}.hidden1"), m, hidden)?,
            hidden2: dense(&p, &format!("{a}.hidden2"), hidden, hidden)?,
            output: dense(&p, &format!("{a}.output"), hidden, 1)?,
            skip: p.tensor(&format!("{a}.skip.weight"), &[m])?,
        };
        axes.push(AxisModule {
            axis,
            weights,
            normalisation,
            validation_rmse_m: p.number(&format!("{a}.validation_rmse_m"))?,
            train_rmse_m: p.number(&format!("{a}.train_rmse_m"))?,
            epochs: p.number(&format!("{a}.epochs"))?,
            best_epoch: p.number(&format!("{a}.best_epoch"))?,
        });
    }
    let axes: [AxisModule; 3] = axes.try_into().expect("three axes");
    Ok(InverseModule { header, axes })
}
