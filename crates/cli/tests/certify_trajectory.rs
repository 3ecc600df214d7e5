//! Sampled trajectories end to end: `certify` with `[[trajectories]] file = "….csv"`, `fly` and
//! `study certify` with `--trajectory FILE.csv`, and bad CSV files refused with file and line.

mod common;

use common::{refused, shareguard, temp_dir};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The example's target and its agile near-copy (certified on sinusoids in `certify.rs`).
const SYSTEMS: &str = "\
[systems.target]
num = [16.0]
den = [1.0, 2.4, 16.0]
delay = 0.02

[systems.light]
num = [17.64]
den = [1.0, 2.52, 17.64]
delay = 0.02

[certify]
target = \"target\"
sources = [\"light\"]
band = [0.1, 20.0]
noise_std = 0.01
amplitude = 1.0
seed = 0
";

/// `certify`'s sample period (the default of `[certify] sample_period`), s.
const DT: f64 = 0.01;

/// CSV text `t,x` of `f` at the times `times`, to shortest round-trip precision.
fn csv_at(times: &[f64], f: impl Fn(f64) -> f64) -> String {
    let mut text = String::from("t,x\n");
    for &t in times {
        let _ = writeln!(text, "{t},{:?}", f(t));
    }
    text
}

/// k·step for k = 0 … ⌈T/step⌉ − 1: the grid `SumOfSinusoids::sample` uses.
fn grid(duration: f64, step: f64) -> Vec<f64> {
    let n = (duration / step - 1e-9).ceil() as usize;
    (0..n).map(|k| k as f64 * step).collect()
}

/// A minimum-snap-like spline: rest-to-rest 7th-order segments (s(u) = 35u⁴ − 84u⁵ + 70u⁶ −
/// 20u⁷, zero velocity, acceleration and jerk at both ends) through `WAYPOINTS`, `SEGMENT_S`
/// seconds each. |ÿ| ≤ 7.6·|Δ|/D² (max |s″| = 7.51 at u = 0.28).
const WAYPOINTS: [f64; 6] = [0.0, 0.2, -0.15, 0.25, -0.1, 0.0];
const SEGMENT_S: f64 = 3.0;

fn spline(t: f64) -> f64 {
    let segment = ((t / SEGMENT_S).floor() as usize).min(WAYPOINTS.len() - 2);
    let u = ((t - segment as f64 * SEGMENT_S) / SEGMENT_S).clamp(0.0, 1.0);
    let s = u.powi(4) * (35.0 + u * (-84.0 + u * (70.0 - 20.0 * u)));
    WAYPOINTS[segment] + s * (WAYPOINTS[segment + 1] - WAYPOINTS[segment])
}

fn norm(values: &[f64], dt: f64) -> f64 {
    (values.iter().map(|v| v * v).sum::<f64>() * dt).sqrt()
}

/// Runs `certify --json` on `SYSTEMS` plus `trajectories` (TOML) in `dir`.
fn certify(dir: &Path, trajectories: &str) -> Value {
    let path = dir.join("c.toml");
    std::fs::write(&path, format!("{SYSTEMS}\n{trajectories}")).unwrap();
    common::json_of(shareguard().arg("certify").arg(&path).arg("--json"))
}

fn number(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

/// The numbers a certificate of `certify --json` reports for one trajectory.
fn figures(c: &Value) -> [f64; 4] {
    [
        number(c, "desired_norm"),
        number(c, "baseline_error"),
        number(c, "bound"),
        number(&c["certified"], "bound"),
    ]
}

#[test]
fn certify_bounds_a_minimum_snap_spline_and_a_csv_of_an_expression_as_the_expression() {
    let dir = temp_dir("certify-csv");
    // The spline over 15 s plus 1 s at rest, at non-uniform times: steps 10 ms ± 4 ms.
    let duration = WAYPOINTS.len() as f64 * SEGMENT_S - SEGMENT_S + 1.0;
    let mut times = vec![0.0];
    while *times.last().unwrap() < duration {
        let k = times.len() as f64;
        times.push(times.last().unwrap() + 0.01 + 0.004 * (1.7 * k).sin());
    }
    std::fs::write(dir.join("spline.csv"), csv_at(&times, spline)).unwrap();
    // The same spline about 0.5 m: most of its energy lies below W.
    std::fs::write(dir.join("offset.csv"), csv_at(&times, |t| 0.5 + spline(t))).unwrap();
    // 0.25 sin(1.087 t) on 20 s, written every 10 ms (certify's grid) and every 50 ms.
    let sine = |t: f64| 0.25 * (1.087 * t).sin();
    std::fs::write(dir.join("exact.csv"), csv_at(&grid(20.0, DT), sine)).unwrap();
    std::fs::write(dir.join("coarse.csv"), csv_at(&grid(20.0, 0.05), sine)).unwrap();
    let v = certify(
        &dir,
        "[[trajectories]]\nfile = \"spline.csv\"\n\n\
         [[trajectories]]\nexpression = \"0.25*sin(1.087*t)\"\nduration = 20.0\n\n\
         [[trajectories]]\nfile = \"exact.csv\"\n\n\
         [[trajectories]]\nfile = \"coarse.csv\"\n\n\
         [[trajectories]]\nfile = \"offset.csv\"\n",
    );
    assert_eq!(v["converged"], true);
    let e_hat = number(&v["sources"][0], "certified_e_hat");
    let c = v["certificates"].as_array().unwrap();
    assert_eq!(c.len(), 5);
    let names: Vec<&str> = c
        .iter()
        .map(|c| c["trajectory"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "spline.csv",
            "0.25*sin(1.087*t)",
            "exact.csv",
            "coarse.csv",
            "offset.csv"
        ]
    );

    // The spline: ‖y_d‖₂ of its linear interpolant on certify's grid is the spline's to
    // δ = √T·h²/8·max|ÿ| (h ≤ 14 ms, max|ÿ| ≤ 7.6·0.4/3² = 0.34 m/s²): 3.3e-5 m·s^½.
    let exact: Vec<f64> = grid(
        times.last().unwrap() + (times[times.len() - 1] - times[times.len() - 2]),
        DT,
    )
    .iter()
    .map(|&t| spline(t))
    .collect();
    let delta = duration.sqrt() * 0.014f64.powi(2) / 8.0 * 0.34;
    let [desired, baseline, paper, certified] = figures(&c[0]);
    assert!(
        (desired - norm(&exact, DT)).abs() <= delta + 1e-9,
        "{desired} vs {}",
        norm(&exact, DT)
    );
    // A bound: the paper's Ê*‖y_d‖₂, the certified one the tighter of it and the spectral one.
    assert!((paper - e_hat * desired).abs() <= 1e-12 * paper);
    let spectral = number(&c[0]["certified"]["bounds"], "spectral");
    assert_eq!(certified, paper.min(spectral));
    assert!(certified > 0.0 && certified.is_finite());
    // A rest-to-rest spline with a non-zero mean puts energy below W's 0.1 rad/s: the rule on
    // the energy outside W decides exactly as for an expression.
    let outside = number(&c[0]["certified"]["energy_outside_band"], "y");
    let verdict = c[0]["certified"]["verdict"].as_str().unwrap();
    if outside > 0.05 {
        assert_eq!(verdict, "not_certified", "{outside}");
    } else {
        assert_eq!(
            verdict,
            if certified < baseline {
                "guaranteed_positive"
            } else {
                "not_guaranteed"
            }
        );
    }

    // About 0.5 m, 45 % of ‖y_d‖₂² lies below W: a bound, but no verdict, as for an expression
    // with a term outside W.
    let outside = number(&c[4]["certified"]["energy_outside_band"], "y");
    assert!(outside > 0.3, "{outside}");
    assert_eq!(c[4]["certified"]["verdict"], "not_certified");
    assert!(number(&c[4]["certified"], "bound") > 0.0);

    // The expression and its CSV on certify's grid: the same samples to an ulp of t times |ẏ|,
    // so every figure agrees to 1e-12 relative.
    let expression = figures(&c[1]);
    for (a, b) in expression.iter().zip(figures(&c[2])) {
        assert!((a - b).abs() <= 1e-12 * a, "{a} vs {b}");
    }
    assert_eq!(c[1]["certified"]["verdict"], c[2]["certified"]["verdict"]);
    assert_eq!(c[1]["certified"]["kind"], c[2]["certified"]["kind"]);
    // Every 50 ms: the interpolant is within δ = √T·h²/8·aω² = 4.1e-4 m·s^½ of the expression
    // in ‖·‖₂, so ‖y_d‖₂ moves by ≤ δ, the paper bound by ≤ Ê*δ, the baseline error
    // ‖(G_t − 1)y_d‖₂ by ≤ ‖G_t − 1‖∞δ < 3δ (ζ = 0.3: |G_t| peaks at 1.74).
    let delta = 20f64.sqrt() * 0.05f64.powi(2) / 8.0 * 0.25 * 1.087f64.powi(2);
    let coarse = figures(&c[3]);
    assert!((expression[0] - coarse[0]).abs() <= delta);
    assert!((expression[1] - coarse[1]).abs() <= 3.0 * delta);
    assert!((expression[2] - coarse[2]).abs() <= e_hat * delta);
    assert_eq!(c[1]["certified"]["verdict"], c[3]["certified"]["verdict"]);
}

/// `certify` on one `[[trajectories]]` entry `entry` (with a CSV `bad.csv` holding `csv`):
/// exit 2, every needle in the message.
fn certify_refuses(csv: &str, entry: &str, needles: &[&str]) {
    let dir = temp_dir("certify-bad-csv");
    std::fs::write(dir.join("bad.csv"), csv).unwrap();
    let path = dir.join("c.toml");
    std::fs::write(&path, format!("{SYSTEMS}\n[[trajectories]]\n{entry}\n")).unwrap();
    refused(shareguard().arg("certify").arg(&path), needles);
}

#[test]
fn bad_trajectory_files_and_entries_are_refused_with_file_and_line() {
    let file = "file = \"bad.csv\"";
    certify_refuses(
        "t,x\n0,0\n0.01,0\n0.005,1\n",
        file,
        &["bad.csv: line 4, column 1", "sort the rows"],
    );
    certify_refuses(
        "time,x\n0,0\n1,1\n",
        file,
        &["bad.csv: line 1, column 1", "no `t` column"],
    );
    certify_refuses(
        "t,x\n0,0\n1,inf\n",
        file,
        &["bad.csv: line 3, column 2", "finite"],
    );
    certify_refuses("t,x\n0,0\n", file, &["bad.csv: line 2", "at least two"]);
    certify_refuses(
        "\u{feff}\"t\",x\r\n0,0\r\n1,1\r\n2\r\n",
        file,
        &["bad.csv: line 4", "one value per column"],
    );
    certify_refuses(
        "t,x,y\n0,0,0\n1,1,1\n",
        file,
        &["entry 1 file", "axis = \"x\""],
    );
    certify_refuses(
        "t,x\n0,0\n1,1\n",
        &format!("{file}\naxis = \"z\""),
        &["entry 1 axis", "`z`"],
    );
    certify_refuses(
        "t,x\n0,0\n1,1\n",
        &format!("{file}\nduration = 2.0"),
        &["entry 1 duration", "remove"],
    );
    certify_refuses(
        "",
        &format!("{file}\nexpression = \"sin(t)\""),
        &["entry 1", "both `expression` and `file`"],
    );
    certify_refuses("", "duration = 2.0", &["entry 1", "neither"]);
    certify_refuses(
        "",
        "file = \"missing.csv\"",
        &["missing.csv", "cannot read"],
    );
    // More rows than one signal may have: refused while reading, before they are stored.
    let mut many = String::from("t,x\n");
    for k in 0..=shareguard::limits::MAX_SIGNAL_SAMPLES {
        let _ = writeln!(many, "{k},0");
    }
    certify_refuses(&many, file, &["bad.csv: line 2000002", "rows"]);
    // fly reads the same files.
    let dir = temp_dir("fly-bad-csv");
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,x\n0,0\n1,nan\n").unwrap();
    refused(
        shareguard().args(["fly", "t", "--trajectory", bad.to_str().unwrap()]),
        &["bad.csv: line 3, column 2"],
    );
    std::fs::write(&bad, "t,x\n0,0\n5,1\n").unwrap();
    refused(
        shareguard()
            .args(["fly", "t", "--trajectory", bad.to_str().unwrap()])
            .args(["--duration", "20"]),
        &["--duration 20", "leave --duration out"],
    );
}

/// A sinusoid written as CSV flies as the expression does: same samples, same JSON but its name.
#[test]
fn fly_flies_a_csv_as_the_expression() {
    let dir = temp_dir("fly-csv");
    let csv = dir.join("sine.csv");
    std::fs::write(&csv, csv_at(&grid(20.0, DT), |t| 0.25 * (1.087 * t).sin())).unwrap();
    let fly = |trajectory: &str, extra: &[&str]| -> Value {
        common::json_of(
            shareguard()
                .args(["fly", "t", "--trajectory", trajectory, "--json"])
                .args(extra),
        )
    };
    let expression = fly("x=0.25*sin(1.087*t)", &["--duration", "20"]);
    let file = fly(csv.to_str().unwrap(), &[]);
    assert_eq!(file["trajectory"], csv.to_str().unwrap());
    assert!((number(&file, "duration_s") - 20.0).abs() < 1e-12);
    for axis in ["x", "y", "z"] {
        for key in ["desired_2norm", "error_2norm"] {
            let (a, b) = (
                number(&expression["axes"][axis], key),
                number(&file["axes"][axis], key),
            );
            assert!(
                (a - b).abs() <= 1e-12 * a.max(1e-300),
                "{axis} {key}: {a} vs {b}"
            );
        }
    }
}

/// A small study (a few rounds of `study next`, flown with `fly`), certified for the same
/// trajectory as an expression and as a CSV: the same figures.
#[test]
fn study_certify_takes_a_csv_trajectory() {
    let dir = temp_dir("study-csv");
    let toml = dir.join("study.toml");
    std::fs::write(&toml, include_str!("../../../examples/study.toml")).unwrap();
    let db: PathBuf = dir.join("study.db");
    let db_arg = db.to_str().unwrap();
    shareguard()
        .args(["study", "new", db_arg, "--config"])
        .arg(&toml)
        .assert()
        .success();
    for _ in 0..3 {
        let next = common::json_of(shareguard().args(["study", "next", db_arg, "--json"]));
        for e in next["experiments"].as_array().unwrap() {
            let log = common::fly_experiment(&dir, e);
            let args = common::ingest_arguments(db_arg, e, &log);
            shareguard().args(&args).assert().success();
        }
    }
    let csv = dir.join("sine.csv");
    std::fs::write(&csv, csv_at(&grid(20.0, DT), |t| 0.25 * (1.087 * t).sin())).unwrap();
    let csv_arg = csv.to_str().unwrap();
    // The baseline flown with the CSV; both forms must accept it as their trajectory.
    let base = dir.join("baseline.csv");
    shareguard()
        .args(["fly", "t", "--trajectory", csv_arg, "--seed", "9", "--out"])
        .arg(&base)
        .assert()
        .success();
    let certify = |trajectory: &[&str]| -> Value {
        common::json_of(
            shareguard()
                .args(["study", "certify", db_arg, "--json", "--baseline-log"])
                .arg(&base)
                .arg("--trajectory")
                .args(trajectory),
        )
    };
    let expression = certify(&["x=0.25*sin(1.087*t)", "--duration", "20"]);
    let file = certify(&[csv_arg]);
    assert_eq!(file["trajectory"], csv_arg);
    let (a, b) = (&expression["certificates"], &file["certificates"]);
    assert_eq!(a.as_array().unwrap().len(), 1);
    same_figures(a, b, "certificates");
    same_figures(
        &expression["baseline_error"],
        &file["baseline_error"],
        "baseline_error",
    );
    assert!(number(&a[0], "bound") > 0.0);
    // A bad CSV is refused naming it and its line.
    std::fs::write(&csv, "t,x\n0,0\n0,1\n").unwrap();
    refused(
        shareguard().args(["study", "certify", db_arg, "--trajectory", csv_arg]),
        &["sine.csv: line 3, column 1"],
    );
}

/// `a` and `b` have the same structure and strings, and numbers within 1e-9 relative (the same
/// samples to an ulp, through the same arithmetic).
fn same_figures(a: &Value, b: &Value, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1e-12),
                "{at}: {x} vs {y}"
            );
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                same_figures(x, y, &format!("{at}[{i}]"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{at}"
            );
            for (key, x) in x {
                same_figures(x, &y[key], &format!("{at}.{key}"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}
