//! Issue 12, "Why" (1): verdicts on evidence that does not cover the question. Each case is
//! refused or gets the verdict its evidence supports, in `study certify` (studies built from
//! `shareguard fly` logs as in `tests/study.rs`) and in `certify`.

mod common;

use common::{refused_cleanly, shareguard, temp_dir, TempDir};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The README's study: t against s1 on x, W = [0.3, 3] rad/s.
const CONFIG: &str = include_str!("../../../examples/study.toml");

/// The same study on x, y and z (the paper's trajectories move all three).
fn three_axes() -> String {
    let mut text = CONFIG.replace("axes = [\"x\"]", "axes = [\"x\", \"y\", \"z\"]");
    for robot in ["t", "s1"] {
        for axis in ["y", "z"] {
            text.push_str(&format!(
                "\n[envelope.{robot}.{axis}]\nmax_amplitude = 1.0\nmax_velocity = 2.0\nmax_acceleration = 8.0\nmax_duration_s = 120.0\n"
            ));
        }
    }
    text
}

/// `study certify study.db --trajectory TRAJECTORY` followed by `extra`.
fn study_certify<'a>(trajectory: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["study", "certify", "study.db", "--trajectory", trajectory];
    args.extend(extra);
    args
}

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    shareguard().current_dir(dir).args(args).output().unwrap()
}

fn json_in(dir: &Path, args: &[&str]) -> Value {
    let out = run(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A new study `study.db` in a fresh directory, flown for `rounds` rounds of `study next`
/// (`None`: until it is done). Returns the directory.
fn study(name: &str, config: &str, rounds: Option<usize>) -> TempDir {
    let dir = temp_dir(name);
    std::fs::write(dir.join("study.toml"), config).unwrap();
    json_in(
        &dir,
        &[
            "study",
            "new",
            "study.db",
            "--config",
            "study.toml",
            "--json",
        ],
    );
    let mut round = 0;
    while rounds.is_none_or(|r| round < r) {
        let next = json_in(&dir, &["study", "next", "study.db", "--json"]);
        let experiments = next["experiments"].as_array().unwrap().clone();
        if experiments.is_empty() {
            break;
        }
        for e in &experiments {
            let log = common::fly_experiment(&dir, e);
            let arguments = common::ingest_arguments("study.db", e, &log);
            let arguments: Vec<&str> = arguments.iter().map(String::as_str).collect();
            json_in(&dir, &arguments);
        }
        round += 1;
    }
    dir
}

/// `fly ROBOT --trajectory TRAJECTORY --out LOG` in `dir` (30 s, the default onset).
fn fly_log(dir: &Path, robot: &str, trajectory: &str, log: &str) {
    json_in(
        dir,
        &[
            "fly",
            robot,
            "--trajectory",
            trajectory,
            "--seed",
            "9",
            "--out",
            log,
            "--json",
        ],
    );
}

#[test]
fn an_axis_the_study_did_not_measure_is_refused_not_certified_with_bound_0() {
    let dir = study("unmeasured", CONFIG, Some(1));
    fly_log(&dir, "t", "y=0.25*sin(1*t)", "y_baseline.csv");
    for extra in [&[][..], &["--baseline-log", "y_baseline.csv"][..]] {
        let mut args = vec![
            "study",
            "certify",
            "study.db",
            "--trajectory",
            "y=0.25*sin(1*t)",
        ];
        args.extend(extra);
        refused_cleanly(&dir, &args, 2, &["study.db", "axis y", "no estimate"]);
    }
    // The axis it did measure is certified (not converged after one round: not certified).
    let v = json_in(&dir, &study_certify("x=0.25*sin(1*t)", &["--json"]));
    assert!(v["certificates"][0]["bound"].as_f64().unwrap() > 0.0);
}

#[test]
fn an_unconverged_study_certifies_nothing() {
    let dir = study("unconverged", CONFIG, Some(1));
    let trajectory = "x=0.25*sin(1.087*t)";
    fly_log(&dir, "t", trajectory, "baseline.csv");
    let args = [
        "study",
        "certify",
        "study.db",
        "--trajectory",
        trajectory,
        "--baseline-log",
        "baseline.csv",
    ];
    let out = run(&dir, &args);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("guaranteed"), "{text}");
    assert!(
        text.contains("not certified") && text.contains("not converged"),
        "{text}"
    );
    let mut with_json = args.to_vec();
    with_json.push("--json");
    let v = json_in(&dir, &with_json);
    let c = &v["certificates"][0];
    assert_eq!(c["converged"], false);
    assert_eq!(c["certified"]["verdict"], "not_certified");
    // One axis: its Ê*‖y_d‖₂ is the paper's bound; the study's `bound` is the certified one.
    assert_exact_inverse_bound(&c["certified"], &c["axes"][0]["bound"]);
    assert_eq!(c["certified"]["bound"], c["bound"]);
    assert_eq!(c["certificate"]["verdict"], "not_certified");
    let reasons = c["certified"]["reasons"].as_array().unwrap();
    assert!(
        reasons
            .iter()
            .any(|r| r.as_str().unwrap().starts_with("not converged")),
        "{reasons:?}"
    );
}

#[test]
fn a_converged_study_decides_and_flags_a_peak_on_the_band_edge() {
    let dir = study("converged", CONFIG, None);
    let trajectory = "x=0.25*sin(1.087*t)";
    fly_log(&dir, "t", trajectory, "baseline.csv");
    let v = json_in(
        &dir,
        &study_certify(trajectory, &["--baseline-log", "baseline.csv", "--json"]),
    );
    let c = &v["certificates"][0];
    assert_eq!(c["converged"], true);
    let bound = c["bound"].as_f64().unwrap();
    let baseline = v["baseline_error"].as_f64().unwrap();
    let expected = if bound < baseline {
        "guaranteed_positive"
    } else {
        "not_guaranteed"
    };
    assert_eq!(c["certified"]["verdict"], expected);
    assert_eq!(c["certificate"]["verdict"], expected);
    // ω* of t against s1 sits at ω_max = 3 rad/s (|E| grows with ω on this band).
    let status = json_in(&dir, &["study", "status", "study.db", "--json"]);
    let omega_star = status["axes"][0]["sources"][0]["estimate"]["omega_star_rad_s"]
        .as_f64()
        .unwrap();
    let on_edge = omega_star >= 3.0 - 0.027 || omega_star <= 0.3 + 0.027;
    assert!(
        on_edge,
        "ω* = {omega_star}: the issue's case is a peak on the edge"
    );
    assert_eq!(c["certified"]["peak_on_band_edge"], true);
    let reasons = c["certified"]["reasons"].as_array().unwrap();
    assert!(reasons.iter().any(|r| r
        .as_str()
        .unwrap()
        .contains("the bound depends on the choice of W")));
    let out = run(
        &dir,
        &study_certify(trajectory, &["--baseline-log", "baseline.csv"]),
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("the bound depends on the choice of W"),
        "{text}"
    );
}

#[test]
fn a_log_of_another_trajectory_is_refused_sample_by_sample() {
    let dir = study("logs", &three_axes(), Some(1));
    fly_log(&dir, "t", "paper-1", "paper1.csv");
    fly_log(&dir, "s1", "paper-1", "s1_paper1.csv");
    // Accepted for its own trajectory.
    let v = json_in(
        &dir,
        &study_certify(
            "paper-1",
            &[
                "--baseline-log",
                "paper1.csv",
                "--source-residual",
                "s1=s1_paper1.csv",
                "--json",
            ],
        ),
    );
    assert!(v["baseline_error"].as_f64().unwrap() > 0.0);
    // A learned module's bound: the residual or the module kind, the smaller.
    let certified = &v["certificates"][0]["certified"];
    let kind = certified["kind"].as_str().unwrap();
    assert!(kind == "residual" || kind == "module", "{kind}");
    assert_eq!(certified["bound"], certified["bounds"][kind]);
    // paper-1 has ‖y_d‖₂ within 2 % of paper-2's and of x = 0.25 sin(0.25 t)'s: refused anyway,
    // naming the log, the column and the first time they part.
    for trajectory in ["paper-2", "x=0.25*sin(0.25*t)"] {
        refused_cleanly(
            &dir,
            &study_certify(trajectory, &["--baseline-log", "paper1.csv"]),
            2,
            &[
                "paper1.csv",
                "--baseline-log",
                "_d is not the trajectory",
                "at t = ",
            ],
        );
        refused_cleanly(
            &dir,
            &study_certify(trajectory, &["--source-residual", "s1=s1_paper1.csv"]),
            2,
            &[
                "s1_paper1.csv",
                "--source-residual",
                "_d is not the trajectory",
            ],
        );
    }
    // The same trajectory with another onset or duration is another y_d.
    refused_cleanly(
        &dir,
        &study_certify(
            "paper-1",
            &["--hold", "0", "--ramp", "0", "--baseline-log", "paper1.csv"],
        ),
        2,
        &["paper1.csv", "x_d is not the trajectory", "at t = "],
    );
    refused_cleanly(
        &dir,
        &study_certify(
            "paper-1",
            &["--duration", "20", "--baseline-log", "paper1.csv"],
        ),
        2,
        &["paper1.csv", "log the same trajectory"],
    );
}

fn certify_config(dir: &Path, noise: &str, max_iterations: Option<u32>) -> Value {
    let mut text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/certify.toml"),
    )
    .unwrap()
    .replace("noise_std = 0.01", &format!("noise_std = {noise}"));
    if let Some(n) = max_iterations {
        text = text.replace("seed = 0", &format!("seed = 0\nmax_iterations = {n}"));
    }
    let name = format!("n{}.toml", noise.replace('.', "_"));
    std::fs::write(dir.join(&name), text).unwrap();
    let out = run(dir, &["certify", &name, "--json"]);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn certify_measures_the_baseline_without_noise_and_never_guarantees_unconverged() {
    let dir = temp_dir("certify-noise");
    let quiet = certify_config(&dir, "0.01", None);
    let noisy = certify_config(&dir, "1.0", Some(12));
    assert_eq!(quiet["converged"], true);
    assert_eq!(noisy["converged"], false);
    let quiet_c = quiet["certificates"].as_array().unwrap();
    let noisy_c = noisy["certificates"].as_array().unwrap();
    assert_eq!(quiet_c.len(), noisy_c.len());
    for (q, n) in quiet_c.iter().zip(noisy_c) {
        // Noise on neither side: the baseline is the noiseless target's, whatever noise_std.
        assert_eq!(q["baseline_error"], n["baseline_error"]);
        assert_eq!(n["verdict"], "not_certified");
        assert_eq!(n["certified"]["verdict"], "not_certified");
        assert!(!q["certified"]["reasons"].as_array().unwrap().is_empty());
        assert_eq!(q["verdict"], q["certified"]["verdict"]);
        assert_exact_inverse_bound(&q["certified"], &q["bound"]);
    }
    assert_eq!(quiet["baseline_noise_std"], 0.0);
}

#[test]
fn a_trajectory_outside_the_band_is_not_certified() {
    let dir = study("outside", CONFIG, None);
    let certify = |trajectory: &str, log: &str| {
        fly_log(&dir, "t", trajectory, log);
        json_in(
            &dir,
            &study_certify(trajectory, &["--baseline-log", log, "--json"]),
        )
    };
    // Inside W = [0.3, 3] rad/s: Remark 1 decides, the share outside W is reported and small.
    let v = certify("x=0.25*sin(1.087*t)", "inside.csv");
    let baseline = v["baseline_error"].as_f64().unwrap();
    for c in v["certificates"].as_array().unwrap() {
        let bound = c["bound"].as_f64().unwrap();
        let expected = if bound < baseline {
            "guaranteed_positive"
        } else {
            "not_guaranteed"
        };
        assert_eq!(c["certified"]["verdict"], expected, "{c}");
        let fraction = c["axes"][0]["energy_outside_band"].as_f64().unwrap();
        assert!(fraction < 0.05, "{fraction}");
        assert_eq!(c["certified"]["energy_outside_band"]["x"], fraction);
    }
    // At 0.25 rad/s, below W: not certified, whatever the bound, the share named.
    let trajectory = "x=0.25*sin(0.25*t)";
    let v = certify(trajectory, "below.csv");
    for c in v["certificates"].as_array().unwrap() {
        assert_eq!(c["certified"]["verdict"], "not_certified", "{c}");
        assert_eq!(c["certificate"]["verdict"], "not_certified", "{c}");
        let fraction = c["axes"][0]["energy_outside_band"].as_f64().unwrap();
        assert!(fraction > 0.5, "{fraction}");
        let reasons = c["certified"]["reasons"].as_array().unwrap();
        assert!(
            reasons.iter().any(|r| {
                let r = r.as_str().unwrap();
                r.starts_with("not certified: y_d has ")
                    && r.contains("% of its energy outside W = [0.3, 3] rad/s")
            }),
            "{reasons:?}"
        );
    }
    let out = run(
        &dir,
        &study_certify(trajectory, &["--baseline-log", "below.csv"]),
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("of its energy outside W"), "{text}");
    assert!(!text.contains("guaranteed"), "{text}");
}

/// Without module evidence the certified bound is the tighter of the paper's (reported alongside
/// as `paper_bound`) and the spectral one.
fn assert_exact_inverse_bound(certified: &Value, paper: &Value) {
    assert_eq!(&certified["paper_bound"], paper);
    assert_eq!(&certified["bounds"]["paper"], paper);
    let bound = certified["bound"].as_f64().unwrap();
    let spectral = certified["bounds"]["spectral"].as_f64().unwrap();
    assert_eq!(bound, paper.as_f64().unwrap().min(spectral));
    let kind = certified["kind"].as_str().unwrap();
    assert!(kind == "paper" || kind == "spectral", "{kind}");
}

/// A ζ = 0.3 target against a first-order source on W = [0.1, 20] rad/s, flown by the paper's
/// design: seed 0 stops after four experiments, at 0.1, 14.2, 14.9 and 20 rad/s.
const UNMEASURED: &str = r#"
[systems.tgt]
num = [9.0]
den = [1.0, 1.8, 9.0]
[systems.src]
num = [1.0]
den = [0.5, 1.0]

[[trajectories]]
expression = "0.25*sin(3*t)"
duration = 60.0

[[trajectories]]
expression = "0.25*sin(2*t)"
duration = 60.0

[analyze]
target = "tgt"
sources = ["src"]
band = [0.1, 20.0]

[certify]
target = "tgt"
sources = ["src"]
band = [0.1, 20.0]
noise_std = 0.01
amplitude = 1.0
seed = 0
design = "paper"
"#;

/// Rule 6: a trajectory whose energy lies where no measurement reaches is never guaranteed. On
/// `UNMEASURED`, sin(3t) was guaranteed (bound 1.47 < baseline 2.65) while `analyze` finds the
/// exact inverse's error 3.02 above the baseline: a negative transfer.
#[test]
fn a_band_no_measurement_reached_is_never_guaranteed() {
    let dir = temp_dir("certify-unmeasured");
    std::fs::write(dir.join("c.toml"), UNMEASURED).unwrap();
    let analysis = json_in(&dir, &["analyze", "c.toml", "--json"]);
    let certified = json_in(&dir, &["certify", "c.toml", "--json"]);
    let exact = analysis["pairs"][0]["trajectories"].as_array().unwrap();
    let certificates = certified["certificates"].as_array().unwrap();
    assert_eq!(certificates.len(), exact.len());
    let mut negative = 0;
    for (a, c) in exact.iter().zip(certificates) {
        let worse =
            a["exact_inverse_error"].as_f64().unwrap() >= a["baseline_error"].as_f64().unwrap();
        if worse {
            negative += 1;
            assert_ne!(c["verdict"], "guaranteed_positive", "{c}");
        }
        let reasons = c["certified"]["reasons"].to_string();
        assert!(reasons.contains("no measurement supports"), "{reasons}");
        assert!(c["certified"]["energy_unmeasured"]["y"].as_f64().unwrap() > 0.05);
    }
    assert!(negative >= 1, "the case lost its negative transfer");
}

/// A target resonant at 3 rad/s (ζ = 0.05) against a first-order source, by the paper's design:
/// its samples near the resonance are fitted 5 s after each experiment's start, before the
/// ring-down has decayed (a hostile review's case).
const RINGING: &str = r#"
[systems.tgt]
num = [9.0]
den = [1.0, 0.3, 9.0]

[systems.src]
num = [1.0]
den = [0.1, 1.0]

[[trajectories]]
expression = "0.25*sin(3*t)"
duration = 60.0

[analyze]
target = "tgt"
sources = ["src"]
band = [0.1, 20.0]

[certify]
target = "tgt"
sources = ["src"]
band = [0.1, 20.0]
noise_std = 0.01
amplitude = 1.0
seed = 0
design = "paper"
"#;

/// Rule 7: on `RINGING`, sin(3t) was guaranteed (bound 9.58 < baseline 12.61) with Ê* 7.0
/// against a true 10.2, while `analyze` finds the exact inverse's error 12.76 above the
/// baseline. The samples near the resonance read tens of standard errors low, their transient
/// too large to correct: not certified, naming the settle time.
#[test]
fn a_sample_a_ring_down_biases_beyond_correction_is_never_guaranteed() {
    let dir = temp_dir("certify-ringing");
    std::fs::write(dir.join("c.toml"), RINGING).unwrap();
    let analysis = json_in(&dir, &["analyze", "c.toml", "--json"]);
    let certified = json_in(&dir, &["certify", "c.toml", "--json"]);
    let exact = &analysis["pairs"][0]["trajectories"][0];
    assert!(
        exact["exact_inverse_error"].as_f64().unwrap() >= exact["baseline_error"].as_f64().unwrap(),
        "the case lost its negative transfer: {exact}"
    );
    let c = &certified["certificates"][0];
    assert_eq!(c["verdict"], "not_certified", "{c}");
    let reasons = c["certified"]["reasons"].to_string();
    assert!(
        reasons.contains("too much to correct") && reasons.contains("min_settle"),
        "{reasons}"
    );
    let gross = certified["sources"][0]["transient_gross_rad_s"]
        .as_array()
        .unwrap();
    assert!(
        gross
            .iter()
            .any(|w| (w.as_f64().unwrap() - 3.0).abs() < 0.2),
        "{gross:?}"
    );
}
