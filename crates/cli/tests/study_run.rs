//! `shareguard study run --fly COMMAND`: a three-axis study of t against s1 and s3 on the
//! simulated fleet in one command (examples/fly_simulated.sh flying each planned flight), the same
//! study killed in the middle and resumed to the same estimates, a flyer that asks to fly again,
//! and one that refuses its input.

mod common;

use std::path::{Path, PathBuf};

use common::shareguard;
use serde_json::Value;

/// A new three-axis study: (its directory, removed when dropped; the study file).
fn new_study(name: &str) -> (common::TempDir, PathBuf) {
    common::new_study(name, &common::multisine_config(&["s1", "s3"]))
}

/// `sh examples/fly_simulated.sh`, the script named by its absolute path.
fn simulated() -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/fly_simulated.sh");
    format!("sh '{}'", script.display())
}

fn status(db: &Path) -> Value {
    let out = shareguard()
        .args(["study", "status", db.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    serde_json::from_slice(&out.stdout).unwrap()
}

fn run(db: &Path, fly: &str) -> std::process::Output {
    run_with(db, fly, &[])
}

fn run_with(db: &Path, fly: &str, extra: &[&str]) -> std::process::Output {
    shareguard()
        .args(["study", "run", db.to_str().unwrap(), "--fly", fly, "--json"])
        .args(extra)
        .output()
        .unwrap()
}

/// The JSON summary of a run that succeeded.
fn summary_of(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn one_command_runs_a_three_axis_study_and_a_killed_run_resumes_to_the_same_estimates() {
    let (_whole_dir, whole) = new_study("run-whole");
    let out = run(&whole, &simulated());
    let summary = summary_of(&out);
    assert_eq!(summary["done"], true);
    let finished = status(&whole);
    for axis in finished["axes"].as_array().unwrap() {
        assert_eq!(axis["finished"], true, "{axis}");
    }
    let flights = summary["flights"].as_u64().unwrap();
    assert!(
        flights >= 6 && flights % 3 == 0,
        "{flights} flights for 3 robots"
    );
    println!(
        "study run: {flights} flights, target {} s",
        finished["robot_seconds"]["t"]
    );

    // The same study, its run SIGKILLed once its first flights are in, then run again.
    let (_killed_dir, killed) = new_study("run-killed");
    let binary = assert_cmd::cargo::cargo_bin("shareguard");
    let mut child = std::process::Command::new(&binary)
        .args([
            "study",
            "run",
            killed.to_str().unwrap(),
            "--fly",
            &simulated(),
            "--json",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    loop {
        let samples = status(&killed)["samples"].as_u64().unwrap_or(0);
        if samples > 0 || started.elapsed() > std::time::Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let interrupted = status(&killed);
    assert!(
        interrupted["axes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a["finished"] != true),
        "the kill landed after the study ended: {interrupted}"
    );
    summary_of(&run(&killed, &simulated()));
    let resumed = status(&killed);
    assert_eq!(resumed["axes"], finished["axes"]);
    assert_eq!(resumed["robot_seconds"], finished["robot_seconds"]);
}

#[test]
fn a_flyer_asking_to_fly_again_is_retried_and_one_refusing_its_input_stops_the_run() {
    let (_db_dir, db) = new_study("run-retry");
    // Every flight's first attempt "fails" (exit 3), the second flies.
    let flaky = format!(
        "if [ \"$SHAREGUARD_ATTEMPT\" = 1 ]; then exit 3; fi; {}",
        simulated()
    );
    let out = run(&db, &flaky);
    let summary = summary_of(&out);
    assert_eq!(summary["retries"], summary["flights"]);

    // Every first attempt writes a log cut short: refused (fly again), kept beside the study, and
    // the flight flown again.
    let (_db_dir, db) = new_study("run-cut");
    let cut = format!(
        "if [ \"$SHAREGUARD_ATTEMPT\" = 1 ]; then {} && head -n 200 \"$SHAREGUARD_LOG\" > \"$SHAREGUARD_LOG.cut\" && mv \"$SHAREGUARD_LOG.cut\" \"$SHAREGUARD_LOG\"; exit 0; fi; {}",
        simulated(),
        simulated()
    );
    let out = run(&db, &cut);
    let summary = summary_of(&out);
    assert_eq!(summary["retries"], summary["flights"]);
    let folder = PathBuf::from(format!("{}.flights", db.display()));
    let kept = std::fs::read_dir(&folder)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains(".refused-1.")
        })
        .count();
    assert_eq!(kept as u64, summary["flights"].as_u64().unwrap());

    let (_db_dir, db) = new_study("run-refused");
    let out = run(&db, "exit 2");
    assert_eq!(out.status.code(), Some(2));
    let error: Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(error["error"]["kind"], "bad_input", "{error}");
    assert!(error["error"]["message"]
        .as_str()
        .unwrap()
        .contains("exit 2"));
    // A flyer that never writes an accepted log spends its retries and says "fly again" (3).
    let out = run_with(&db, "exit 3", &["--retries", "1"]);
    assert_eq!(out.status.code(), Some(3));
    let error: Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(error["error"]["kind"], "bad_log", "{error}");
    assert_eq!(status(&db)["samples"], 0);
}
