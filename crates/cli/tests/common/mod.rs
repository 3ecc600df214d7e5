//! Helpers shared by the CLI's end-to-end tests.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

/// The `shareguard` binary under test.
pub fn shareguard() -> Command {
    Command::cargo_bin("shareguard").expect("binary built")
}

/// A fresh directory per call (tests run in parallel threads of one process), removed with all it
/// holds when the guard is dropped, so a test run leaves nothing behind in the system's temp dir.
pub fn temp_dir(name: &str) -> TempDir {
    static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("shareguard-test-{name}-{}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

/// A test's scratch directory; see [`temp_dir`].
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TempDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // Read-only files or folders (some tests make them) would stop the removal.
        make_writable(&self.0);
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn make_writable(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return;
    };
    if meta.file_type().is_symlink() {
        return;
    }
    let mode = meta.permissions().mode() | 0o700;
    let _ = std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode));
    if meta.is_dir() {
        for entry in std::fs::read_dir(path).into_iter().flatten().flatten() {
            make_writable(&entry.path());
        }
    }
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
    refused_with(command, 2, needles);
}

/// [`refused`] for a flight log refused as a flight fault: exit code 3, fly again.
#[allow(dead_code)]
pub fn refused_log(command: &mut Command, needles: &[&str]) {
    refused_with(command, 3, needles);
}

fn refused_with(command: &mut Command, code: i32, needles: &[&str]) {
    let out = command.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// A digest of every file under `dir` (relative path, length and FNV-1a of the bytes), sorted: equal
/// digests before and after a command mean that it changed no file there.
#[allow(dead_code)]
pub fn folder_digest(dir: &std::path::Path) -> Vec<(String, usize, u64)> {
    fn walk(root: &std::path::Path, dir: &std::path::Path, out: &mut Vec<(String, usize, u64)>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let bytes = std::fs::read(&path).unwrap_or_default();
                let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
                    (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3)
                });
                let name = path.strip_prefix(root).unwrap().display().to_string();
                out.push((name, bytes.len(), hash));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Peak resident memory allowed to a refused command, kB (the hostile-input contract: 500 MB).
#[allow(dead_code)]
pub const REFUSAL_MEMORY_KB: u64 = 500_000;

/// Runs `shareguard ARGS` in `dir` under GNU time and a 60 s kill (a hang guard, not a timing
/// check) and requires: exit `code`, a one-line stderr containing every needle and no panic, a
/// peak resident memory below [`REFUSAL_MEMORY_KB`], and no file under `dir` changed. Returns stderr.
#[allow(dead_code)]
pub fn refused_cleanly(
    dir: &std::path::Path,
    args: &[&str],
    code: i32,
    needles: &[&str],
) -> String {
    let before = folder_digest(dir);
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let time_file =
        std::env::temp_dir().join(format!("shareguard-time-{}-{call}", std::process::id()));
    let binary = assert_cmd::cargo::cargo_bin("shareguard");
    // GNU time reports the peak of its waited-for descendants: timeout, then shareguard.
    let out = std::process::Command::new("/usr/bin/time")
        .args(["-f", "%M", "-o"])
        .arg(&time_file)
        .args(["timeout", "-s", "KILL", "60"])
        .arg(&binary)
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let peak_kb: u64 = std::fs::read_to_string(&time_file)
        .ok()
        .and_then(|t| t.lines().last().and_then(|l| l.trim().parse().ok()))
        .unwrap_or(u64::MAX);
    let _ = std::fs::remove_file(&time_file);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{args:?}: {err}"
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    for needle in needles {
        assert!(err.contains(needle), "{args:?}: `{needle}` not in: {err}");
    }
    assert!(
        peak_kb < REFUSAL_MEMORY_KB,
        "{args:?}: peak memory {peak_kb} kB"
    );
    assert_eq!(
        folder_digest(dir),
        before,
        "{args:?} changed files in {}",
        dir.display()
    );
    err
}

/// The seed `fly` is given for a study's experiment (any fixed rule will do).
#[allow(dead_code)]
pub fn seed_of(iteration: u64, robot: &str) -> u64 {
    1000 * iteration + u64::from(robot == "s1")
}

/// Flies experiment `e` of `study next --json` with `shareguard fly` on its axis, with
/// [`seed_of`]; returns the log's path (`DIR/PLAN_ID.csv`).
#[allow(dead_code)]
pub fn fly_experiment(dir: &std::path::Path, e: &serde_json::Value) -> PathBuf {
    let robot = e["robot"].as_str().unwrap();
    let dt = e["sample_period_s"].as_f64().unwrap();
    let count = (e["duration_s"].as_f64().unwrap() / dt).ceil() + 1.0;
    let log = dir.join(format!("{}.csv", e["plan_id"].as_str().unwrap()));
    let trajectory = format!(
        "{}={}*sin({}*t)",
        e["axis"].as_str().unwrap(),
        e["amplitude"].as_f64().unwrap(),
        e["omega_rad_s"].as_f64().unwrap()
    );
    let seed = seed_of(e["iteration"].as_u64().unwrap(), robot).to_string();
    shareguard()
        .args(["fly", robot, "--trajectory", &trajectory])
        .args(["--duration", &format!("{}", count * dt), "--seed", &seed])
        .args(["--hold", "0", "--ramp", "0", "--out", log.to_str().unwrap()])
        .assert()
        .success();
    log
}

/// The configuration of a three-axis study of the multi-frequency design (the default: `design`
/// is left out), t against `sources` on W = [0.3, 2.5] rad/s with a 3 s settle, every robot in
/// the same envelope.
#[allow(dead_code)]
pub fn multisine_config(sources: &[&str]) -> String {
    let quoted: Vec<String> = sources.iter().map(|s| format!("\"{s}\"")).collect();
    let mut config = format!(
        "target = \"t\"\nsources = [{}]\naxes = [\"x\", \"y\", \"z\"]\nband = [0.3, 2.5]\n\
         amplitude = 0.25\nmin_amplitude = 0.02\nseed = 5\n\n\
         [duration]\nmin_settle_s = 3.0\nsettle_periods = 0.5\nperiods = 1.0\n\
         min_window_s = 4.0\nsample_period_s = 0.01\n",
        quoted.join(", ")
    );
    for robot in std::iter::once("t").chain(sources.iter().copied()) {
        for axis in ["x", "y", "z"] {
            config.push_str(&format!(
                "\n[envelope.{robot}.{axis}]\nmax_amplitude = 1.0\nmax_velocity = 2.0\n\
                 max_acceleration = 8.0\nmax_duration_s = 120.0\n"
            ));
        }
    }
    config
}

/// A new study from `config` in a fresh directory: (directory, study file).
#[allow(dead_code)]
pub fn new_study(name: &str, config: &str) -> (TempDir, PathBuf) {
    let dir = temp_dir(name);
    let toml = dir.join("study.toml");
    std::fs::write(&toml, config).unwrap();
    let db = dir.join("study.db");
    shareguard()
        .args(["study", "new", db.to_str().unwrap(), "--config"])
        .arg(&toml)
        .assert()
        .success();
    (dir, db)
}

/// Flies the multi-frequency flight `e` (an entry of `study next --json`) with `shareguard fly`
/// as the JSON says (its `trajectory`, `--hold 0 --ramp FADE_S`, 0.02 s past its duration) and
/// writes the log to `log`.
#[allow(dead_code)]
pub fn fly_flight(e: &serde_json::Value, seed: u64, log: &std::path::Path) {
    let duration = e["duration_s"].as_f64().unwrap() + 0.02;
    shareguard()
        .args(["fly", e["robot"].as_str().unwrap()])
        .args(["--trajectory", e["trajectory"].as_str().unwrap()])
        .args(["--duration", &duration.to_string(), "--hold", "0"])
        .args(["--ramp", &e["fade_s"].as_f64().unwrap().to_string()])
        .args(["--seed", &seed.to_string(), "--out", log.to_str().unwrap()])
        .assert()
        .success();
}

/// `study ingest DB` of experiment `e`'s log, its axis' `fly` columns mapped, with `--json`.
#[allow(dead_code)]
pub fn ingest_arguments(db: &str, e: &serde_json::Value, log: &std::path::Path) -> Vec<String> {
    let axis = e["axis"].as_str().unwrap();
    [
        "study",
        "ingest",
        db,
        "--robot",
        e["robot"].as_str().unwrap(),
        "--plan",
        e["plan_id"].as_str().unwrap(),
        log.to_str().unwrap(),
        "--reference-column",
        &format!("{axis}_r"),
        "--output-column",
        &format!("{axis}_a"),
        "--json",
    ]
    .map(String::from)
    .to_vec()
}
