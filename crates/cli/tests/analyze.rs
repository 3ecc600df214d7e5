//! End-to-end tests of `shareguard analyze`: the shipped examples, JSON keys, plots and bad input.

mod common;

use common::{shareguard, temp_dir};
use serde_json::Value;
use std::path::PathBuf;

fn examples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn first_order_example_shows_the_asymmetry() {
    let output = shareguard()
        .args(["analyze"])
        .arg(examples().join("first_order.toml"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: Value = serde_json::from_slice(&output.stdout).unwrap();
    let pair = &v["pairs"][0];
    assert_eq!(pair["source"], "fast");
    let forward = pair["hinf_norm"]["value"].as_f64().unwrap();
    let reverse = pair["reverse_hinf_norm"]["value"].as_f64().unwrap();
    assert!((forward - 0.6).abs() < 1e-10, "{forward}");
    assert!((reverse - 1.5).abs() < 1e-10, "{reverse}");
    assert!(pair["hinf_norm"]["omega_rad_s"].is_null(), "peak at ∞");
    assert_eq!(pair["theorem1"]["applies"], true);
    assert!(pair["theorem1"]["reasons"].as_array().unwrap().is_empty());
    let band = pair["band_sup"]["value"].as_f64().unwrap();
    // |E(j20)| = 0.6·|j10/(1 + j10)| for the band [0.1, 20].
    let expected = 0.6 * 10.0 / (101.0f64).sqrt();
    assert!(
        (band - expected).abs() < 1e-9 * expected,
        "{band} vs {expected}"
    );
    assert_eq!(pair["band_sup"]["omega_rad_s"].as_f64().unwrap(), 20.0);
    let nu = pair["nu_gap"].as_f64().unwrap();
    assert!(nu > 0.0 && nu < 1.0);
    let example = &pair["example1"][0];
    assert!((example["simulated_ratio"].as_f64().unwrap() - 0.6).abs() < 1e-9);
    let trajectory = &pair["trajectories"][0];
    assert_eq!(trajectory["verdict"], "guaranteed_positive");
    let bound = trajectory["bound"].as_f64().unwrap();
    let actual = trajectory["exact_inverse_error"].as_f64().unwrap();
    assert!(actual <= bound);
}

#[test]
fn text_report_and_plots() {
    let dir = temp_dir("plots");
    let output = shareguard()
        .arg("analyze")
        .arg(examples().join("quadrotor_like.toml"))
        .args(["--source", "lag", "--plot"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout).unwrap();
    assert!(text.contains("Theorem 1 applies"));
    assert!(
        text.contains("Theorem 1 does not apply in reverse"),
        "{text}"
    );
    assert!(text.contains("Padé order 3"));
    for name in [
        "error_target_lag.svg",
        "chordal_target_lag.svg",
        "decomposition_target_lag.svg",
    ] {
        let svg = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<polyline"),
            "{name}"
        );
    }
}

#[test]
fn command_line_trajectory_and_band() {
    let output = shareguard()
        .arg("analyze")
        .arg(examples().join("quadrotor_like.toml"))
        .args(["--target", "target", "--source", "copy", "--band", "0.05:5"])
        .args([
            "--trajectory",
            "0.25*sin(1.5*t)",
            "--duration",
            "10",
            "--pade-order",
            "5",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: Value = serde_json::from_slice(&output.stdout).unwrap();
    let pair = &v["pairs"][0];
    assert_eq!(v["pade_order"], 5);
    assert_eq!(pair["band_sup"]["band_rad_s"][1].as_f64().unwrap(), 5.0);
    assert_eq!(pair["trajectories"].as_array().unwrap().len(), 3);
    // Identical rational parts, 20 ms more delay on the target: |E(jω)| = |e^{−jωτ} − 1| = 2|sin(ωτ/2)|.
    let band = pair["band_sup"]["value"].as_f64().unwrap();
    let expected = 2.0 * (5.0f64 * 0.02 / 2.0).sin();
    assert!(
        (band - expected).abs() < 1e-9 * expected,
        "{band} vs {expected}"
    );
}

fn bad(args: &[&str], file: Option<(&str, &str)>) -> String {
    let dir = temp_dir("bad");
    let mut command = shareguard();
    command.arg("analyze");
    if let Some((name, text)) = file {
        command.arg(write(&dir, name, text));
    }
    let output = command.args(args).output().unwrap();
    assert_eq!(
        output.status.code(),
        Some(2),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

const PAIR: &str = "[systems.t]\nnum = [16.0]\nden = [1.0, 2.4, 16.0]\n[systems.s]\nnum = [1.0]\nden = [0.25, 1.0]\n";

#[test]
fn bad_input_exits_with_two_and_names_the_culprit() {
    let e = bad(
        &["--target", "t"],
        Some(("syntax.toml", "[systems.t]\nnum = [1.0,,]\n")),
    );
    assert!(e.contains("syntax.toml:2:"), "{e}");
    let e = bad(
        &["--target", "t"],
        Some((
            "nan.toml",
            "[systems.t]\nnum = [nan]\nden = [1.0, 1.0]\n[systems.s]\nnum=[1.0]\nden=[1.0,1.0]\n",
        )),
    );
    assert!(e.contains("[systems.t]") && e.contains("not finite"), "{e}");
    let e = bad(
        &["--target", "t"],
        Some((
            "improper.toml",
            "[systems.t]\nnum = [1.0, 0.0, 0.0]\nden = [1.0, 1.0]\n",
        )),
    );
    assert!(e.contains("[systems.t]") && e.contains("improper"), "{e}");
    let e = bad(&["--target", "x"], Some(("pair.toml", PAIR)));
    assert!(e.contains("no system `x`") && e.contains("s, t"), "{e}");
    let e = bad(
        &["--target", "t", "--band", "5:1"],
        Some(("pair.toml", PAIR)),
    );
    assert!(e.contains("--band"), "{e}");
    let e = bad(
        &["--target", "t", "--pade-order", "11"],
        Some(("pair.toml", PAIR)),
    );
    assert!(e.contains("--pade-order"), "{e}");
    let e = bad(
        &["--target", "t", "--trajectory", "0.25*sine(t)"],
        Some(("pair.toml", PAIR)),
    );
    assert!(e.contains("--trajectory") && e.contains("column"), "{e}");
    let e = bad(&["/nonexistent/file.toml", "--target", "t"], None);
    assert!(
        e.contains("/nonexistent/file.toml") && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn theorem_violations_are_reported_then_exit_with_two() {
    // Wrong relative degree: the source (r = 2) is inverted onto a target of r = 1.
    let e = bad(
        &["--target", "s", "--source", "t"],
        Some(("pair.toml", PAIR)),
    );
    assert!(
        e.contains("source `t`") && e.contains("relative degree"),
        "{e}"
    );
    // Unstable target.
    let unstable =
        "[systems.t]\nnum = [1.0]\nden = [1.0, -1.0]\n[systems.s]\nnum = [1.0]\nden = [1.0, 1.0]\n";
    let e = bad(&["--target", "t"], Some(("unstable.toml", unstable)));
    assert!(
        e.contains("target is unstable") && e.contains("1.000000"),
        "{e}"
    );
    // Non-minimum-phase source: its inverse module would be unstable.
    let nmp = "[systems.t]\nnum = [1.0]\nden = [1.0, 2.0, 1.0]\n[systems.s]\nnum = [-1.0, 1.0]\nden = [1.0, 2.0, 1.0]\n";
    let dir = temp_dir("nmp");
    let output = shareguard()
        .arg("analyze")
        .arg(write(&dir, "nmp.toml", nmp))
        .args(["--target", "t", "--json"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert!(
        stderr.contains("source `s`") && stderr.contains("non-minimum-phase"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
    // Nothing computed is lost: the report is still printed.
    let v: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(v["pairs"][0]["theorem1"]["applies"], false);
}

/// `analyze --trajectory FILE.csv`: a CSV sampled from an expression gives its ‖y_d‖₂ and bound
/// (to the linear interpolation of 10 ms samples); a file of two axes is refused, exit 2.
#[test]
fn a_trajectory_csv_analyzes_as_its_expression() {
    let dir = temp_dir("analyze-csv");
    let mut csv = String::from("t,x\n");
    for k in 0..2000 {
        let t = k as f64 * 0.01;
        csv.push_str(&format!("{t},{}\n", 0.25 * (1.087 * t).sin()));
    }
    let path = dir.join("sine.csv");
    std::fs::write(&path, csv).unwrap();
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/first_order.toml"
    );
    let last = |args: &[&str]| -> Value {
        let out = shareguard()
            .args(["analyze", example, "--json"])
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        v["pairs"][0]["trajectories"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()
            .clone()
    };
    let from_file = last(&["--trajectory", path.to_str().unwrap()]);
    let expression = last(&["--trajectory", "0.25*sin(1.087*t)", "--duration", "20"]);
    assert_eq!(from_file["expression"], path.to_str().unwrap());
    for key in ["desired_norm", "bound"] {
        let (a, b) = (
            from_file[key].as_f64().unwrap(),
            expression[key].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= 1e-4 * b, "{key}: {a} against {b}");
    }
    let two = dir.join("two.csv");
    std::fs::write(&two, "t,x,y\n0,0,0\n0.01,0.1,0.2\n0.02,0.2,0.1\n").unwrap();
    common::refused(
        shareguard().args(["analyze", example, "--trajectory", two.to_str().unwrap()]),
        &["two.csv", "axes x, y"],
    );
}
