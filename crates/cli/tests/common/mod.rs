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
