//! Logs of a multi-frequency flight as labs write them, through `study ingest`: a logger started
//! a second early, a clock 10 ms off, millisecond time stamps, a dropped packet and CRLF line ends
//! each give the clean log's fitted lines within their standard errors; a long gap is "fly again"
//! (exit 3).

mod common;

use common::{json_of, shareguard};
use serde_json::Value;

/// The target's first flight of a new study: the study's directory, the flight's `study next`
/// entry and the study file.
fn first_flight(name: &str) -> (common::TempDir, Value, String) {
    let (dir, db) = common::new_study(name, &common::multisine_config(&["s1"]));
    let db = db.display().to_string();
    let next = json_of(shareguard().args(["study", "next", &db, "--json"]));
    let flight = next["experiments"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["robot"] == "t")
        .unwrap()
        .clone();
    (dir, flight, db)
}

/// `study ingest` of `log` (text) for the target's first flight of a fresh study.
fn ingest(name: &str, log: &str, extra: &[&str]) -> std::process::Output {
    let (dir, flight, db) = first_flight(name);
    let path = dir.join("flight.csv");
    std::fs::write(&path, log).unwrap();
    shareguard()
        .args(["study", "ingest", &db, "--robot", "t", "--plan"])
        .arg(flight["plan_id"].as_str().unwrap())
        .arg(&path)
        .args(extra)
        .arg("--json")
        .output()
        .unwrap()
}

/// Every fitted line of an ingest's JSON: (ω, re, im, standard error).
fn lines(output: &std::process::Output) -> Vec<(f64, f64, f64, f64)> {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: Value = serde_json::from_slice(&output.stdout).unwrap();
    v["axes"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|a| a["samples"].as_array().unwrap().clone())
        .map(|s| {
            let f = |k: &str| s[k].as_f64().unwrap();
            (
                f("omega_rad_s"),
                s["response"][0].as_f64().unwrap(),
                s["response"][1].as_f64().unwrap(),
                f("standard_error"),
            )
        })
        .collect()
}

/// The log's rows, each `t` mapped by `time` and the values kept as written.
fn rewrite(log: &str, time: impl Fn(f64) -> String, newline: &str) -> String {
    let mut lines = log.lines();
    let mut text = format!("{}{newline}", lines.next().unwrap());
    for row in lines {
        let (t, rest) = row.split_once(',').unwrap();
        text.push_str(&format!("{},{rest}{newline}", time(t.parse().unwrap())));
    }
    text
}

#[test]
fn a_flight_log_as_labs_write_it_gives_the_clean_lines() {
    let (_dir, flight, _) = first_flight("tolerant-plan");
    let dir = common::temp_dir("tolerant-fly");
    let log_path = dir.join("clean.csv");
    common::fly_flight(&flight, 11, &log_path);
    let clean_log = std::fs::read_to_string(&log_path).unwrap();
    let clean = lines(&ingest("tolerant-clean", &clean_log, &[]));
    assert!(clean.len() >= 4, "{clean:?}");

    let header = clean_log.lines().next().unwrap();
    let columns = header.split(',').count();
    let rest_row = |t: f64| format!("{t},{}", vec!["0"; columns - 1].join(","));
    // A second of the robot at rest logged before the flight, the clock rebased.
    let mut early = format!("{header}\n");
    for k in 0..100 {
        early.push_str(&rest_row(k as f64 * 0.01));
        early.push('\n');
    }
    early.push_str(&rewrite(&clean_log, |t| format!("{}", t + 1.0), "\n")[header.len() + 1..]);
    let shifted = rewrite(&clean_log, |t| format!("{}", t + 0.01), "\n");
    let milliseconds = rewrite(&clean_log, |t| format!("{}", (t * 1000.0).round()), "\n");
    let crlf = rewrite(&clean_log, |t| format!("{t}"), "\r\n");
    let mut dropped: Vec<&str> = clean_log.lines().collect();
    dropped.remove(900); // t = 9 s, inside the window
    let dropped = dropped.join("\n");
    for (name, log, extra) in [
        ("tolerant-early", early.as_str(), &[][..]),
        ("tolerant-shifted", shifted.as_str(), &[][..]),
        (
            "tolerant-ms",
            milliseconds.as_str(),
            &["--time-unit", "ms"][..],
        ),
        ("tolerant-crlf", crlf.as_str(), &[][..]),
        ("tolerant-dropped", dropped.as_str(), &[][..]),
    ] {
        let got = lines(&ingest(name, log, extra));
        assert_eq!(got.len(), clean.len(), "{name}");
        for (g, c) in got.iter().zip(&clean) {
            assert_eq!(g.0, c.0, "{name}");
            let distance = (g.1 - c.1).hypot(g.2 - c.2);
            assert!(
                distance <= 4.0 * g.3.hypot(c.3),
                "{name} at {} rad/s: |ΔG| = {distance:e}, standard errors {} and {}",
                g.0,
                g.3,
                c.3
            );
        }
    }
    // A second missing from the middle: fly again, exit 3.
    let mut gap: Vec<&str> = clean_log.lines().collect();
    gap.drain(600..700);
    let out = ingest("tolerant-gap", &gap.join("\n"), &[]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let error: Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(error["error"]["kind"], "bad_log");
}
