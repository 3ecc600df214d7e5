//! `shareguard train`: module files, their header, and bad input.

mod common;

use common::{json_of, refused, shareguard, temp_dir};

#[test]
fn trains_and_writes_a_readable_module_file() {
    let dir = temp_dir("train");
    let file = dir.join("s1.safetensors");
    let v = json_of(
        shareguard()
            .args(["train", "s1", "--seconds", "120", "--quick", "--json"])
            .args(["--seed", "3", "--out"])
            .arg(&file),
    );
    assert_eq!(v["robot"], "s1");
    assert_eq!(v["training_seconds"], 120.0);
    for axis in ["x", "y", "z"] {
        let rmse = v["axes"][axis]["validation_rmse_m"].as_f64().unwrap();
        // The offsets r − y_a are centimetres; a trained module predicts them to millimetres.
        assert!(rmse > 0.0 && rmse < 0.01, "{axis}: {rmse}");
    }
    let bytes = std::fs::read(&file).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let meta = &header["__metadata__"];
    assert_eq!(meta["robot"], "s1");
    assert_eq!(meta["seed"], "3");
    assert_eq!(meta["training_seconds"], "120");
    assert_eq!(meta["sample_period_s"], "0.05");
    assert!(meta["x.normalisation"]
        .as_str()
        .unwrap()
        .contains("input_std"));
    assert_eq!(header["x.hidden1.weight"]["dtype"], "F32");
}

#[test]
fn bad_input_exits_with_2() {
    refused(
        shareguard().args(["train", "s9"]),
        &["unknown robot `s9`", "t, s1"],
    );
    refused(
        shareguard().args(["train", "t", "--seconds", "5"]),
        &["--seconds 5"],
    );
}
