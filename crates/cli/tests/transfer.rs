//! `shareguard transfer`: a module on its own robot and on another, plots, and bad input.

mod common;

use common::{json_of, refused, shareguard, stdout_of, temp_dir};

fn module(dir: &std::path::Path, robot: &str) -> std::path::PathBuf {
    let file = dir.join(format!("{robot}.safetensors"));
    stdout_of(
        shareguard()
            .args(["train", robot, "--seconds", "120", "--quick", "--out"])
            .arg(&file),
    );
    file
}

#[test]
fn a_module_improves_its_own_robot_and_plots() {
    let dir = temp_dir("transfer");
    let file = module(&dir, "t");
    let plots = dir.join("plots");
    let v = json_of(
        shareguard()
            .args([
                "transfer",
                "--robot",
                "t",
                "--trajectory",
                "paper-3",
                "--json",
            ])
            .arg("--module")
            .arg(&file)
            .arg("--plot")
            .arg(&plots),
    );
    let (with, without) = (v["with"].as_f64().unwrap(), v["without"].as_f64().unwrap());
    // The baseline lags a 1.3–1.7 rad/s trajectory by about a metre·s^½; its own module removes
    // most of that.
    assert!(without > 0.5, "{without}");
    assert!(with < 0.5 * without, "{with} vs {without}");
    assert!((v["change"].as_f64().unwrap() - (with - without) / without).abs() < 1e-12);
    for axis in ["x", "y", "z"] {
        assert!(plots.join(format!("transfer_t_on_t_{axis}.svg")).exists());
    }
    // Text output.
    let text = stdout_of(
        shareguard()
            .args([
                "transfer",
                "--robot",
                "s5",
                "--trajectory",
                "y=0.25*sin(1.5*t)",
            ])
            .arg("--module")
            .arg(&file),
    );
    assert!(
        text.contains("module of t") && text.contains("3-D:"),
        "{text}"
    );
}

#[test]
fn bad_input_exits_with_2() {
    let dir = temp_dir("transfer-bad");
    let junk = dir.join("junk.safetensors");
    std::fs::write(&junk, b"\x10\x00\x00\x00\x00\x00\x00\x00{not json}      ").unwrap();
    for (file, needles) in [
        (
            dir.join("none.safetensors"),
            ["none.safetensors", "shareguard train"],
        ),
        (junk, ["junk.safetensors", "JSON header"]),
    ] {
        refused(
            shareguard()
                .args([
                    "transfer",
                    "--robot",
                    "t",
                    "--trajectory",
                    "paper-1",
                    "--module",
                ])
                .arg(&file),
            &needles,
        );
    }

    let file = module(&dir, "s2");
    for (args, needle) in [
        (
            vec!["--robot", "s7", "--trajectory", "paper-1"],
            "unknown robot",
        ),
        (
            vec!["--robot", "t", "--trajectory", "paper-9"],
            "paper-1 … paper-5",
        ),
        (
            vec!["--robot", "t", "--trajectory", "x=0.25*sin(1.1*"],
            "--trajectory",
        ),
    ] {
        refused(
            shareguard()
                .arg("transfer")
                .args(&args)
                .arg("--module")
                .arg(&file),
            &[needle],
        );
    }
}

#[test]
fn a_module_that_is_a_device_is_refused_without_reading_it() {
    let dir = common::temp_dir("transfer-device");
    common::refused_cleanly(
        &dir,
        &[
            "transfer",
            "--module",
            "/dev/zero",
            "--robot",
            "t",
            "--trajectory",
            "paper-1",
        ],
        2,
        &["/dev/zero", "regular file"],
    );
}

/// `file` with `edit` applied to its JSON header, written as `name` beside it.
fn mutated(
    file: &std::path::Path,
    name: &str,
    edit: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>),
) -> std::path::PathBuf {
    let bytes = std::fs::read(file).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let serde_json::Value::Object(mut header) = serde_json::from_slice(&bytes[8..8 + n]).unwrap()
    else {
        panic!("a module's header is an object")
    };
    edit(&mut header);
    let json = serde_json::to_vec(&header).unwrap();
    let mut out = (json.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&json);
    out.extend_from_slice(&bytes[8 + n..]);
    let path = file.with_file_name(name);
    std::fs::write(&path, out).unwrap();
    path
}

fn set_meta(
    key: &'static str,
    value: &'static str,
) -> impl FnOnce(&mut serde_json::Map<String, serde_json::Value>) {
    move |h| {
        h["__metadata__"][key] = serde_json::Value::String(value.into());
    }
}

#[test]
fn module_metadata_out_of_range_is_refused_naming_the_file_and_key() {
    let dir = temp_dir("transfer-metadata");
    let file = module(&dir, "t");
    let transfer = |module: &str, needles: &[&str]| {
        let err = common::refused_cleanly(
            &dir,
            &[
                "transfer",
                "--robot",
                "s1",
                "--trajectory",
                "paper-1",
                "--plot",
                "plots",
                "--out",
                "flight.csv",
                "--module",
                module,
            ],
            2,
            needles,
        );
        // The fix is given once.
        assert!(err.matches("shareguard train").count() == 1, "{err}");
    };
    // Item 23: a sample period no logger has, named with its range (was: exit 1, no key).
    mutated(
        &file,
        "period.safetensors",
        set_meta("reference_sample_period_s", "1e-9"),
    );
    transfer(
        "period.safetensors",
        &[
            "period.safetensors",
            "`reference_sample_period_s` = `1e-9`",
            "[0.000001, 1] s",
        ],
    );
    // Item 27: a zero or NaN module sample period, foreign axes, an unknown robot; item 14: a
    // robot that would become a plot name outside the plot folder.
    for (name, key, value, needle) in [
        ("zero.safetensors", "sample_period_s", "0", "= 0.05 s"),
        ("nan.safetensors", "sample_period_s", "NaN", "= 0.05 s"),
        ("axes.safetensors", "axes", "x,y,w", "need `x,y,z`"),
        ("s9.safetensors", "robot", "s9", "t, s1, s2, s3, s4, s5"),
        (
            "escape.safetensors",
            "robot",
            "../../escape",
            "t, s1, s2, s3, s4, s5",
        ),
    ] {
        mutated(&file, name, set_meta(key, value));
        transfer(name, &[name, &format!("`{key}`"), needle]);
    }
    // Item 27: overlapping data_offsets, a shape that disagrees with the window.
    mutated(&file, "overlap.safetensors", |h| {
        let begin = h["y.hidden1.weight"]["data_offsets"][0].clone();
        let end = serde_json::json!(begin.as_u64().unwrap() + 64);
        h["y.hidden1.bias"]["data_offsets"] = serde_json::json!([begin, end]);
    });
    transfer("overlap.safetensors", &["overlap.safetensors", "overlap"]);
    mutated(&file, "shape.safetensors", set_meta("window_past", "19"));
    transfer(
        "shape.safetensors",
        &["shape.safetensors", "`x.hidden1.weight`: shape"],
    );
    // Item 25: a missing key says "re-train" once (checked in `transfer`).
    mutated(&file, "missing.safetensors", |h| {
        h["__metadata__"].as_object_mut().unwrap().remove("hidden");
    });
    transfer("missing.safetensors", &["`hidden` is missing", "re-train"]);
    // In range, but its window does not fit the flight's 10 ms samples: the file's key, exit 2.
    mutated(&file, "spacing.safetensors", |h| {
        h["__metadata__"]["reference_sample_period_s"] = "0.001".into();
        h["__metadata__"]["sample_period_s"] = "0.005".into();
    });
    common::refused_cleanly(
        &dir,
        &[
            "transfer",
            "--robot",
            "t",
            "--trajectory",
            "paper-1",
            "--module",
            "spacing.safetensors",
        ],
        2,
        &["spacing.safetensors", "`sample_period_s`", "0.005 s"],
    );
}
