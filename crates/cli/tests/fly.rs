//! End-to-end tests of `shareguard fly`.

mod common;

use common::{shareguard, temp_dir};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn paper_trajectory_json_csv_and_plots() {
    let dir = temp_dir("fly");
    let csv = dir.join("run.csv");
    let plots = dir.join("plots");
    let out = shareguard()
        .args([
            "fly",
            "t",
            "--trajectory",
            "paper-1",
            "--duration",
            "20",
            "--seed",
            "3",
            "--json",
        ])
        .arg("--out")
        .arg(&csv)
        .arg("--plot")
        .arg(&plots)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "robot",
        "trajectory",
        "axes",
        "error_2norm_3d",
        "max_tilt_deg",
        "seed",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let e: Vec<f64> = ["x", "y", "z"]
        .iter()
        .map(|a| v["axes"][a]["error_2norm"].as_f64().unwrap())
        .collect();
    let total = v["error_2norm_3d"].as_f64().unwrap();
    assert!((total - e.iter().map(|x| x * x).sum::<f64>().sqrt()).abs() < 1e-12);
    assert!(total > 0.0 && total < 2.0, "{total}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,x_d,x_r,x_a,y_d,y_r,y_a,z_d,z_r,z_a"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2000);
    for axis in ["x", "y", "z"] {
        assert!(plots.join(format!("fly_t_{axis}.svg")).exists());
    }
    // The default start: 1 s in hover, a 6 s ramp, then paper-1 exactly (to the CSV's 6 decimals).
    assert_eq!(
        (v["hold_s"].as_f64(), v["ramp_s"].as_f64()),
        (Some(1.0), Some(6.0))
    );
    for row in &rows {
        let t = row[0];
        let (x_d, y_d) = (row[1], row[4]);
        if t <= 1.0 {
            assert_eq!((x_d, y_d), (0.0, 0.0), "t = {t}");
        } else if t >= 7.0 {
            assert!((x_d - 0.25 * (1.087 * t).sin()).abs() < 1e-6, "t = {t}");
            assert!((y_d - 0.25 * (0.557 * t).cos()).abs() < 1e-6, "t = {t}");
        } else {
            let written = 0.25 * (0.557 * t).cos();
            assert!(
                y_d * written >= 0.0 && y_d.abs() <= written.abs() + 1e-6,
                "t = {t}"
            );
            if (t - 4.0).abs() < 1e-9 {
                assert!(
                    (y_d - 0.5 * written).abs() < 1e-6,
                    "half way up the ramp: {y_d}"
                );
            }
        }
    }
    // Without the onset y_d is the expression from t = 0: the cosine starts at 0.25 m.
    let raw = dir.join("raw.csv");
    shareguard()
        .args(["fly", "t", "--trajectory", "paper-1", "--duration", "5"])
        .args(["--hold", "0", "--ramp", "0", "--out"])
        .arg(&raw)
        .assert()
        .success();
    let first = std::fs::read_to_string(&raw).unwrap();
    assert!(
        first
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("0.00,0.000000,0.000000,"),
        "{first:.80}"
    );
    assert_eq!(
        first.lines().nth(1).unwrap().split(',').nth(4),
        Some("0.250000")
    );
}

#[test]
fn same_seed_same_output() {
    let run = |seed: &str| {
        shareguard()
            .args([
                "fly",
                "s3",
                "--trajectory",
                "x=0.2*sin(0.7*t); z=0.1*cos(1.3*t)",
            ])
            .args(["--duration", "10", "--json", "--seed", seed])
            .output()
            .unwrap()
    };
    let (a, b, c) = (run("5"), run("5"), run("6"));
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout);
    assert_ne!(a.stdout, c.stdout);
}

#[test]
fn bad_inputs_exit_2_with_a_message() {
    let cases: [(&[&str], &str); 8] = [
        (
            &["fly", "s9", "--trajectory", "paper-1"],
            "choose one of t, s1, s2, s3, s4, s5",
        ),
        (
            &["fly", "t", "--trajectory", "paper-6"],
            "paper-1 … paper-5",
        ),
        (&["fly", "t", "--trajectory", "x=0.25*sin(1.1*t"], "column"),
        (
            &["fly", "t", "--trajectory", "w=0.1*sin(t)"],
            "unknown axis `w`",
        ),
        (
            &["fly", "s3", "--trajectory", "x=0.9*sin(4*t)"],
            "velocity on x",
        ),
        (
            &["fly", "t", "--trajectory", "paper-1", "--duration", "0.5"],
            "--duration",
        ),
        (
            &["fly", "t", "--trajectory", "paper-1", "--ramp=-1"],
            "--ramp -1",
        ),
        (
            &[
                "fly",
                "t",
                "--trajectory",
                "paper-1",
                "--duration",
                "5",
                "--hold",
                "4",
            ],
            "the onset takes the whole 5 s flight",
        ),
    ];
    for (args, message) in cases {
        let out = shareguard().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(message), "{args:?}: {}", stderr(&out));
    }
    let out = shareguard()
        .args(["fly", "t", "--trajectory", "y=1.5*sin(0.3*t)"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("amplitude on y"), "{}", stderr(&out));
}

#[test]
fn flags_out_of_range_are_refused_before_any_work() {
    let dir = temp_dir("fly-ranges");
    std::fs::create_dir_all(dir.join("folder")).unwrap();
    let terms = vec!["0.0001*sin(1.01*t)"; 1000].join("+");
    let many = format!("x={terms}");
    let junk = format!("x=0.1*sin(t){}", "+".repeat(100_000));
    let cases: [(Vec<&str>, &[&str]); 7] = [
        (vec!["--duration", "1e9"], &["--duration 1e9", "3600 s"]),
        (vec!["--duration", "NaN"], &["--duration NaN"]),
        (
            vec!["--hold", "1e308", "--ramp", "1e308"],
            &["--hold 1e308 --ramp 1e308", "onset"],
        ),
        (vec!["--ramp", "inf"], &["--ramp inf"]),
        (
            vec!["--trajectory", &many, "--duration", "3600"],
            &["1000 terms × 360000 samples", "limit"],
        ),
        (
            vec!["--trajectory", &junk],
            &["--trajectory `x=0.1*sin(t)+++"],
        ),
        (vec!["--out", "folder"], &["--out folder", "is a folder"]),
    ];
    for (extra, needles) in cases {
        let mut args = vec!["fly", "t"];
        if !extra.contains(&"--trajectory") {
            args.extend(["--trajectory", "paper-1"]);
        }
        args.extend(extra);
        let err = common::refused_cleanly(&dir, &args, 2, needles);
        assert!(err.len() < 400, "{err}");
    }
}
