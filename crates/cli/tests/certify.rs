//! End-to-end tests of `shareguard certify`: JSON keys, determinism, plots and bad configurations.

mod common;

use common::{shareguard, temp_dir};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn example() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/certify.toml")
}

fn json_of(path: &Path) -> (Vec<u8>, Value) {
    let output = shareguard()
        .arg("certify")
        .arg(path)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value = serde_json::from_slice(&output.stdout).unwrap();
    (output.stdout, value)
}

#[test]
fn example_estimates_cover_the_truth_and_are_deterministic() {
    let (bytes, v) = json_of(&example());
    let (again, _) = json_of(&example());
    assert_eq!(bytes, again, "same config and seed: byte-identical JSON");
    assert_eq!(v["converged"], true);
    assert!(v["iterations"].as_u64().unwrap() >= 4);
    let target_seconds = v["target_seconds"].as_f64().unwrap();
    assert!(
        target_seconds > 0.0 && target_seconds < 400.0,
        "{target_seconds}"
    );
    let sources = v["sources"].as_array().unwrap();
    assert_eq!(sources.len(), 5);
    for s in sources {
        let e_hat = s["e_hat"].as_f64().unwrap();
        let truth = s["true_band_sup"].as_f64().unwrap();
        assert!(
            e_hat / truth >= 0.97 && e_hat / truth <= 1.15,
            "{}: {e_hat} vs {truth}",
            s["name"]
        );
        for key in ["omega_star_rad_s", "mean", "sigma"] {
            assert!(s[key].as_f64().is_some(), "{key}");
        }
        // Every flight of the (default) multi-frequency design measures one or more lines.
        assert!(s["samples"].as_array().unwrap().len() as u64 >= v["iterations"].as_u64().unwrap());
    }
    let certificates = v["certificates"].as_array().unwrap();
    assert_eq!(certificates.len(), 10);
    for c in certificates {
        let guaranteed = c["verdict"] == "guaranteed_positive";
        let certified = &c["certified"];
        let bound = certified["bound"].as_f64().unwrap();
        assert_eq!(guaranteed, bound < c["baseline_error"].as_f64().unwrap());
        // The exact inverse: the tighter of the paper's and the spectral bound, the paper's
        // alongside.
        assert_eq!(certified["paper_bound"], c["bound"]);
        let paper = c["bound"].as_f64().unwrap();
        let spectral = certified["bounds"]["spectral"].as_f64().unwrap();
        assert_eq!(bound, paper.min(spectral));
        assert_eq!(
            certified["kind"],
            if spectral < paper {
                "spectral"
            } else {
                "paper"
            }
        );
    }
    // The agile near-copy is certified on both trajectories, the Parrot-like robots on neither.
    let verdict = |source: &str| {
        certificates
            .iter()
            .filter(|c| c["source"] == source)
            .map(|c| c["verdict"] == "guaranteed_positive")
            .collect::<Vec<_>>()
    };
    assert_eq!(verdict("light"), vec![true, true]);
    assert_eq!(verdict("parrot"), vec![false, false]);
}

/// The multi-frequency design is the default; `design = "paper"` is Algorithm 1 as published:
/// the same verdicts on the example's robots, Ê* still covering the truth, fewer target seconds
/// than the paper's design.
/// The text report names, with the value, every source whose certificates take a higher Ê* than
/// its estimate (a sample read low by the settle's transient), and no other.
#[test]
fn the_text_report_names_every_raised_certified_e_hat() {
    let (_, v) = json_of(&example());
    let output = shareguard().arg("certify").arg(example()).output().unwrap();
    assert!(output.status.success());
    let text = String::from_utf8(output.stdout).unwrap();
    let note = text
        .lines()
        .find(|l| l.starts_with("note: the certificates take Ê* = "))
        .unwrap_or("");
    let mut raised = 0;
    for source in v["sources"].as_array().unwrap() {
        let name = format!("`{}`", source["name"].as_str().unwrap());
        let (estimate, certified) = (
            source["e_hat"].as_f64().unwrap(),
            source["certified_e_hat"].as_f64().unwrap(),
        );
        assert!(certified >= estimate, "{source}");
        assert_eq!(note.contains(&name), certified > estimate, "{name}: {note}");
        if certified > estimate {
            raised += 1;
            let printed: f64 = note
                .split(&format!("{name} "))
                .nth(1)
                .and_then(|rest| rest.split([',', ':']).next())
                .and_then(|value| value.parse().ok())
                .unwrap_or(f64::NAN);
            assert!(
                (printed / certified - 1.0).abs() < 1e-4,
                "{name}: {printed} against {certified}"
            );
        }
    }
    assert!(raised > 0, "the example raises none: {text}");
}

#[test]
fn the_multi_frequency_design_is_the_default_and_agrees_with_the_paper() {
    let dir = temp_dir("multisine");
    let text = std::fs::read_to_string(example())
        .unwrap()
        .replace("seed = 0", "seed = 0\ndesign = \"paper\"");
    let path = dir.join("paper.toml");
    std::fs::write(&path, text).unwrap();
    let (bytes, v) = json_of(&example());
    let (again, _) = json_of(&example());
    assert_eq!(bytes, again, "byte-identical JSON");
    let (_, paper) = json_of(&path);
    assert_eq!(v["design"], "multisine");
    assert_eq!(paper["design"], "paper");
    assert_eq!(v["converged"], true);
    assert!(v["flights"].as_u64().unwrap() >= 2);
    let seconds = |r: &Value| r["target_seconds"].as_f64().unwrap();
    assert!(
        seconds(&v) < seconds(&paper),
        "{} vs {}",
        seconds(&v),
        seconds(&paper)
    );
    for s in v["sources"].as_array().unwrap() {
        let ratio = s["e_hat"].as_f64().unwrap() / s["true_band_sup"].as_f64().unwrap();
        assert!((0.99..=1.15).contains(&ratio), "{}: {ratio}", s["name"]);
    }
    let verdicts = |r: &Value| -> Vec<Value> {
        r["certificates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["certified"]["verdict"].clone())
            .collect()
    };
    assert_eq!(verdicts(&v), verdicts(&paper));
}

/// A settle time too short for the example's robots (3 s) leaves transients above the noise in
/// the target's pairs, and `certify` says which and when; after 20 s none is left.
#[test]
fn a_settle_too_short_for_the_robots_is_noted() {
    let dir = temp_dir("settle");
    let with_settle = |settle: &str| {
        let text = std::fs::read_to_string(example())
            .unwrap()
            .replace("seed = 0", &format!("seed = 0\nmin_settle = {settle}"));
        let path = dir.join(format!("settle-{settle}.toml"));
        std::fs::write(&path, text).unwrap();
        path
    };
    let (_, short) = json_of(&with_settle("3.0"));
    let noted = short["unsettled"].as_array().unwrap();
    assert!(!noted.is_empty());
    let names: Vec<&str> = short["sources"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    for entry in noted {
        assert!(entry["flight"].as_u64().unwrap() >= 1);
        for source in entry["sources"].as_array().unwrap() {
            assert!(names.contains(&source.as_str().unwrap()), "{source}");
        }
    }
    let text = shareguard()
        .arg("certify")
        .arg(with_settle("3.0"))
        .output()
        .unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(
        text.contains("note: the 3 s settle time did not bring a transient below the noise"),
        "{text}"
    );
    let (_, long) = json_of(&with_settle("20.0"));
    assert_eq!(long["unsettled"], serde_json::json!([]));
}

/// A W that starts below what the multi-frequency design's longest window measures is said, in
/// the text and as `measured_from_rad_s`; W from 0.1 rad/s is measured whole.
#[test]
fn a_band_below_the_longest_window_is_noted() {
    let dir = temp_dir("low-band");
    let path = dir.join("low.toml");
    let text = std::fs::read_to_string(example()).unwrap();
    assert!(text.contains("band = [0.1, 20.0]"));
    std::fs::write(
        &path,
        text.replace("band = [0.1, 20.0]", "band = [0.01, 20.0]"),
    )
    .unwrap();
    let (_, low) = json_of(&path);
    let from = low["measured_from_rad_s"].as_f64().unwrap();
    assert!(from > 0.01 && from < 0.1, "{from}");
    let printed = shareguard().arg("certify").arg(&path).output().unwrap();
    let printed = String::from_utf8(printed.stdout).unwrap();
    assert!(
        printed.contains("note: W starts at 0.01 rad/s, below what the multi-frequency design"),
        "{printed}"
    );
    let (_, whole) = json_of(&example());
    assert_eq!(whole["measured_from_rad_s"], Value::Null);
}

/// A source that is the target's twin (|E| = 0: every sample is noise) stops within a few
/// flights and is guaranteed on every trajectory, beside a source whose estimate is unchanged in
/// kind; the relative precision asked of σ(ω*) elsewhere would never be reached on noise.
#[test]
fn a_twin_of_the_target_converges_and_is_guaranteed() {
    let dir = temp_dir("twin");
    let text = std::fs::read_to_string(example())
        .unwrap()
        .replace(
            "sources = [\"light\", \"simulator\", \"parrot\", \"parrot_simulator\", \"bebop\"]",
            "sources = [\"light\", \"twin\"]",
        )
        .replace(
            "[certify]",
            "[systems.twin]\nnum = [16.0]\nden = [1.0, 2.4, 16.0]\ndelay = 0.02\n\n[certify]",
        );
    assert!(text.contains("\"twin\"]"));
    let path = dir.join("twin.toml");
    std::fs::write(&path, text).unwrap();
    let (_, v) = json_of(&path);
    assert_eq!(v["converged"], true);
    assert!(v["flights"].as_u64().unwrap() <= 15, "{}", v["flights"]);
    for c in v["certificates"].as_array().unwrap() {
        assert_eq!(c["certified"]["verdict"], "guaranteed_positive", "{c}");
    }
    let twin = &v["sources"][1];
    assert_eq!(twin["name"], "twin");
    assert!(twin["e_hat"].as_f64().unwrap() < 0.1, "{twin}");
}

#[test]
fn another_seed_changes_the_run_and_plots_are_written() {
    let dir = temp_dir("seed");
    let text = std::fs::read_to_string(example())
        .unwrap()
        .replace("seed = 0", "seed = 7");
    let path = dir.join("seeded.toml");
    std::fs::write(&path, text).unwrap();
    let (seven, _) = json_of(&path);
    let (zero, _) = json_of(&example());
    assert_ne!(seven, zero);
    let plots = dir.join("plots");
    let output = shareguard()
        .arg("certify")
        .arg(&path)
        .arg("--plot")
        .arg(&plots)
        .output()
        .unwrap();
    assert!(output.status.success());
    let svg = std::fs::read_to_string(plots.join("posterior_target_light.svg")).unwrap();
    assert!(svg.contains("<circle") && svg.contains("<polyline"));
}

fn bad(replace: &str, with: &str) -> String {
    let dir = temp_dir("bad");
    let text = std::fs::read_to_string(example()).unwrap();
    assert!(text.contains(replace), "{replace}");
    let path = dir.join("bad.toml");
    std::fs::write(&path, text.replacen(replace, with, 1)).unwrap();
    let output = shareguard().arg("certify").arg(&path).output().unwrap();
    assert_eq!(
        output.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert!(!stderr.contains("panicked"));
    stderr
}

#[test]
fn bad_configurations_name_the_key() {
    let e = bad("target = \"target\"", "target = \"nobody\"");
    assert!(
        e.contains("[certify] target") && e.contains("nobody"),
        "{e}"
    );
    let e = bad("sources = [\"light\",", "sources = [\"ghost\", \"light\",");
    assert!(
        e.contains("[certify] sources") && e.contains("ghost"),
        "{e}"
    );
    let e = bad("band = [0.1, 20.0]", "band = [20.0, 0.1]");
    assert!(e.contains("[certify] band"), "{e}");
    let e = bad("band = [0.1, 20.0]", "band = [0.0, 20.0]");
    assert!(e.contains("[certify] band"), "{e}");
    let e = bad("noise_std = 0.01", "noise_std = -0.01");
    assert!(e.contains("[certify] noise_std"), "{e}");
    let e = bad(
        "sources = [\"light\", \"simulator\", \"parrot\", \"parrot_simulator\", \"bebop\"]",
        "sources = []",
    );
    assert!(e.contains("[certify] sources"), "{e}");
    let e = bad("amplitude = 1.0", "amplitude = 1.0\nwindow = 3");
    assert!(e.contains("window"), "{e}");
    let e = bad("seed = 0", "seed = 0\nsample_period = 0.5");
    assert!(e.contains("[certify] sample_period"), "{e}");
    // A non-minimum-phase source: its inverse module is unstable, no certificate can hold.
    let e = bad("num = [4.84]", "num = [-4.84, 4.84]");
    assert!(
        e.contains("bebop") && e.contains("non-minimum-phase"),
        "{e}"
    );
    let e = bad("[certify]", "[certification]");
    assert!(e.contains("certification"), "{e}");
}
