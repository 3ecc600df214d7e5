//! Fuzzing the module-file reader in-process: `module_file::from_bytes` on mutated bytes of a
//! valid module (bit flips, inserts, deletes, truncation, spliced numbers) and on valid files
//! whose JSON header values are rewritten (metadata strings, shapes, dtypes, data offsets, the
//! header length). The contract: a module or a typed error, never a panic; a module it accepts
//! computes a finite reference (or refuses the sample period). Seeded (deterministic) and bounded:
//! `SHAREGUARD_FUZZ_CASES` cases per test (default 256); each case runs under a generous
//! wall-clock guard that only detects hangs.

#[path = "../../cli/tests/fuzz_corpus/in_process.rs"]
mod in_process;
#[path = "../../cli/tests/fuzz_corpus/mutate.rs"]
mod mutate;

use std::sync::Arc;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use serde_json::Value;
use shareguard_inverse::mlp::MlpWeights;
use shareguard_inverse::{
    module_file, AxisModule, InverseModule, ModuleHeader, Normalisation, Window,
};
use shareguard_quadrotor::Axis;

use in_process::{cases, within};
use mutate::{mutated, Op, EXTREMES, OP_KINDS};

fn config(seed: u64) -> Config {
    Config {
        cases: cases(256),
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 500,
        ..Config::default()
    }
}

/// A small valid module (window 3 + 4 inputs, step 2, 5 hidden units), as `train` would write.
fn seed_module() -> Vec<u8> {
    let window = Window {
        past: 3,
        future: 4,
        step: 2,
    };
    let m = window.inputs();
    let axes = Axis::ALL.map(|axis| AxisModule {
        axis,
        weights: MlpWeights::init(m, 5, axis.index() as u64),
        normalisation: Normalisation {
            input_mean: vec![0.001; m],
            input_std: vec![0.02; m],
            target_mean: 0.0,
            target_std: 0.01,
        },
        validation_rmse_m: 0.003,
        train_rmse_m: 0.002,
        epochs: 40,
        best_epoch: 31,
    });
    let module = InverseModule {
        header: ModuleHeader {
            robot: "t".into(),
            description: "fuzz seed".into(),
            window,
            reference_sample_period_s: 0.01,
            training_seconds: 120.0,
            seed: 7,
            hidden: 5,
        },
        axes,
    };
    let bytes = module_file::to_bytes(&module);
    assert_eq!(
        module_file::from_bytes(&bytes).unwrap(),
        module,
        "the seed reads back"
    );
    bytes
}

/// The reader's contract on `bytes`; an accepted module is also used once, at its own period.
fn check(bytes: &[u8], shown: &str) {
    let Ok(module) = module_file::from_bytes(bytes) else {
        return;
    };
    let dt = module.header.reference_sample_period_s;
    let desired: Vec<f64> = (0..200)
        .map(|k| 0.2 * (0.7 * k as f64 * dt).sin())
        .collect();
    for axis in Axis::ALL {
        if let Ok(reference) = module.reference(axis, &desired, dt) {
            assert_eq!(reference.len(), desired.len(), "{shown}");
            assert!(
                reference.iter().all(|v| v.is_finite()),
                "{shown}: accepted, but its reference on axis {axis:?} is not finite"
            );
        }
    }
}

fn show(bytes: &[u8]) -> String {
    format!(
        "{} bytes: {:?}",
        bytes.len(),
        String::from_utf8_lossy(&bytes[..bytes.len().min(200)])
    )
}

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(
        (0..OP_KINDS, any::<u64>(), any::<u64>()).prop_map(|(k, a, b)| Op::from_parts(k, a, b)),
        1..5,
    )
}

/// One rewrite of the JSON header of a valid file.
#[derive(Clone, Debug)]
enum Rewrite {
    /// A metadata value (by index in key order) becomes an extreme number, a long string or a
    /// JSON value of another type.
    Metadata { key: usize, value: usize },
    /// A tensor's field (`dtype`, `shape`, `data_offsets`, or an element of them) gets a new value.
    Tensor {
        tensor: usize,
        field: usize,
        value: usize,
    },
    /// A key is removed.
    Remove { key: usize },
    /// The 8-byte header length is replaced.
    Length { value: u64 },
}

/// The replacement values of a rewrite: every extreme as a string and as a JSON number where it
/// is one, and values of other types.
fn values() -> Vec<Value> {
    let mut out: Vec<Value> = EXTREMES
        .iter()
        .map(|e| Value::String(e.to_string()))
        .collect();
    out.extend(
        EXTREMES
            .iter()
            .filter_map(|e| serde_json::from_str::<Value>(e).ok()),
    );
    out.extend([
        Value::Null,
        Value::Bool(true),
        serde_json::json!([]),
        serde_json::json!({}),
        serde_json::json!([0, 18446744073709551615u64]),
        serde_json::json!([18446744073709551615u64, 0]),
        serde_json::json!([0, 4]),
        serde_json::json!([4, 0]),
        serde_json::json!([1, 2, 3]),
        serde_json::json!(-1),
        serde_json::json!(1.5),
        serde_json::json!("F64"),
        serde_json::json!("x,y,w"),
        serde_json::json!("s9"),
        serde_json::json!("../../escape"),
        Value::String("9".repeat(5000)),
        Value::String(
            "{\"input_mean\":[],\"input_std\":[],\"target_mean\":0,\"target_std\":0}".into(),
        ),
    ]);
    out
}

fn rewrite() -> impl Strategy<Value = Rewrite> {
    prop_oneof![
        3 => (any::<usize>(), any::<usize>()).prop_map(|(key, value)| Rewrite::Metadata { key, value }),
        3 => (any::<usize>(), any::<usize>(), any::<usize>())
            .prop_map(|(tensor, field, value)| Rewrite::Tensor { tensor, field, value }),
        1 => any::<usize>().prop_map(|key| Rewrite::Remove { key }),
        1 => prop_oneof![Just(0u64), Just(u64::MAX), 0u64..100_000, any::<u64>()]
            .prop_map(|value| Rewrite::Length { value }),
    ]
}

/// `rewrites` applied to the header of the valid file `bytes`, rewritten with a correct length
/// (unless a [`Rewrite::Length`] says otherwise).
fn rewritten(bytes: &[u8], rewrites: &[Rewrite]) -> Vec<u8> {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: serde_json::Map<String, Value> =
        serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let data = &bytes[8 + n..];
    let values = values();
    let mut length = None;
    for r in rewrites {
        // An earlier rewrite may have removed what a later one edits: then it does nothing.
        match *r {
            Rewrite::Metadata { key, value } => {
                if let Some(meta) = header
                    .get_mut("__metadata__")
                    .and_then(Value::as_object_mut)
                {
                    let keys: Vec<String> = meta.keys().cloned().collect();
                    if !keys.is_empty() {
                        meta.insert(
                            keys[key % keys.len()].clone(),
                            values[value % values.len()].clone(),
                        );
                    }
                }
            }
            Rewrite::Tensor {
                tensor,
                field,
                value,
            } => {
                let names: Vec<String> = header
                    .keys()
                    .filter(|k| *k != "__metadata__")
                    .cloned()
                    .collect();
                if names.is_empty() {
                    continue;
                }
                let Some(t) = header
                    .get_mut(&names[tensor % names.len()])
                    .and_then(Value::as_object_mut)
                else {
                    continue;
                };
                let f = ["dtype", "shape", "data_offsets"][field % 3];
                let v = values[value % values.len()].clone();
                match t.get_mut(f).and_then(Value::as_array_mut) {
                    // An element of the array, where there is one.
                    Some(a) if (field / 3) % 2 == 1 && !a.is_empty() => {
                        let k = (field / 6) % a.len();
                        a[k] = v;
                    }
                    _ => {
                        t.insert(f.to_string(), v);
                    }
                }
            }
            Rewrite::Remove { key } => {
                if key % 2 == 0 {
                    let keys: Vec<String> = header.keys().cloned().collect();
                    if !keys.is_empty() {
                        header.remove(&keys[(key / 2) % keys.len()]);
                    }
                } else if let Some(meta) = header
                    .get_mut("__metadata__")
                    .and_then(Value::as_object_mut)
                {
                    let keys: Vec<String> = meta.keys().cloned().collect();
                    if !keys.is_empty() {
                        meta.remove(&keys[(key / 2) % keys.len()]);
                    }
                }
            }
            Rewrite::Length { value } => length = Some(value),
        }
    }
    let json = serde_json::to_vec(&Value::Object(header)).unwrap();
    let mut out = length.unwrap_or(json.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&json);
    out.extend_from_slice(data);
    out
}

proptest! {
    #![proptest_config(config(31))]

    /// Byte-level damage anywhere in the file.
    #[test]
    fn mutated_module_bytes_read_or_are_refused(ops in ops()) {
        let bytes = mutated(&seed_module(), &ops);
        let shown = show(&bytes);
        within(shown.clone(), move || check(&bytes, &shown));
    }

    /// Well-formed JSON with hostile values: the reader's range checks.
    #[test]
    fn rewritten_headers_read_or_are_refused(rewrites in prop::collection::vec(rewrite(), 1..4)) {
        let bytes = rewritten(&seed_module(), &rewrites);
        let shown = format!("{rewrites:?}");
        within(shown.clone(), move || check(&bytes, &shown));
    }
}

/// A valid file followed or preceded by garbage, and garbage alone of any length.
#[test]
fn random_bytes_are_refused() {
    let seed = Arc::new(seed_module());
    let mut runner = proptest::test_runner::TestRunner::new(config(32));
    runner
        .run(
            &(prop::collection::vec(any::<u8>(), 0..600), 0..3u8),
            |(garbage, how)| {
                let bytes = match how {
                    0 => garbage.clone(),
                    1 => [seed.as_slice(), &garbage].concat(),
                    _ => [&garbage[..garbage.len().min(8)], &seed[8.min(seed.len())..]].concat(),
                };
                let shown = show(&bytes);
                within(shown.clone(), move || check(&bytes, &shown));
                Ok(())
            },
        )
        .unwrap();
}
