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
