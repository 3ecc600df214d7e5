//! Helpers shared by the CLI's end-to-end tests.

use assert_cmd::Command;
use std::path::PathBuf;

/// The `shareguard` binary under test.
pub fn shareguard() -> Command {
    Command::cargo_bin("shareguard").expect("binary built")
}

/// A fresh directory per call: tests run in parallel threads of one process.
pub fn temp_dir(name: &str) -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("shareguard-test-{name}-{}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `command` and requires success (its stderr is the failure message); returns its stdout.
#[allow(dead_code)]
pub fn stdout_of(command: &mut Command) -> String {
    let out = command.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs `command`, requires success and parses its stdout as JSON.
#[allow(dead_code)]
pub fn json_of(command: &mut Command) -> serde_json::Value {
    serde_json::from_str(&stdout_of(command)).unwrap()
}

/// Runs `command` and requires exit code 2 with every `needle` in its stderr and no panic (bad
/// input).
#[allow(dead_code)]
pub fn refused(command: &mut Command, needles: &[&str]) {
    let out = command.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}
