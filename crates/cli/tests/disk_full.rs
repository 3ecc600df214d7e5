//! A full disk (simulated by a file-size limit, `ulimit -f`, with SIGXFSZ ignored so that writes
//! fail with EFBIG) during `fly --out`, `train --out` and `reproduce --out`: exit 1 with one line,
//! every earlier file intact, no partial file left.

mod common;

use common::{folder_digest, shareguard, stdout_of, temp_dir};
use std::path::Path;

/// Runs `shareguard ARGS` in `dir` with files limited to `kib` KiB.
fn with_file_limit(dir: &Path, kib: u32, args: &[&str]) -> std::process::Output {
    let binary = assert_cmd::cargo::cargo_bin("shareguard");
    std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "(trap '' XFSZ; ulimit -f {kib}; exec \"$0\" \"$@\")"
        ))
        .arg(binary)
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap()
}

/// Every path under `dir`, folders included (a leftover staging folder is empty).
fn entries(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            out.push(path.strip_prefix(root).unwrap().display().to_string());
            if path.is_dir() {
                walk(root, &path, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Runs `args` under the limit and requires exit 1, one line naming `file` and the cause, and
/// every file and folder under `dir` as before.
fn fails_leaving_everything_intact(dir: &Path, kib: u32, args: &[&str], file: &str) {
    let (files, paths) = (folder_digest(dir), entries(dir));
    let out = with_file_limit(dir, kib, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    for needle in ["cannot write", file, "File too large"] {
        assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
    }
    assert!(
        !err.contains("panicked") && !err.contains("internal error"),
        "{err}"
    );
    assert_eq!(folder_digest(dir), files, "{args:?} changed a file");
    assert_eq!(entries(dir), paths, "{args:?} left a file or folder");
}

#[test]
fn fly_out_on_a_full_disk_leaves_no_partial_csv() {
    let dir = temp_dir("disk-full-fly");
    let args = ["fly", "t", "--trajectory", "paper-1", "--out", "part.csv"];
    // No file before: none after (the CSV of 30 s is about 300 kB).
    fails_leaving_everything_intact(&dir, 8, &args, "part.csv");
    // An earlier flight's CSV survives whole.
    std::fs::write(dir.join("part.csv"), "t,x_d\n0.00,0.000000\n").unwrap();
    fails_leaving_everything_intact(&dir, 8, &args, "part.csv");
    // Plots likewise (an SVG is about 100 kB).
    std::fs::create_dir_all(dir.join("plots")).unwrap();
    fails_leaving_everything_intact(
        &dir,
        8,
        &["fly", "t", "--trajectory", "paper-1", "--plot", "plots"],
        "fly_t_x.svg",
    );
}

#[test]
fn train_out_on_a_full_disk_keeps_the_existing_module() {
    let dir = temp_dir("disk-full-train");
    stdout_of(
        shareguard()
            .args([
                "train",
                "t",
                "--quick",
                "--seconds",
                "60",
                "--out",
                "m.safetensors",
            ])
            .current_dir(&dir),
    );
    // A module is about 16 kB.
    fails_leaving_everything_intact(
        &dir,
        8,
        &[
            "train",
            "t",
            "--quick",
            "--seconds",
            "60",
            "--seed",
            "1",
            "--out",
            "m.safetensors",
        ],
        "m.safetensors",
    );
    // Still a readable module.
    stdout_of(
        shareguard()
            .args(["transfer", "--module", "m.safetensors", "--robot", "t"])
            .args(["--trajectory", "paper-1", "--duration", "10"])
            .current_dir(&dir),
    );
}

#[test]
fn reproduce_out_on_a_full_disk_changes_nothing_in_the_folder() {
    let dir = temp_dir("disk-full-reproduce");
    let out = dir.join("run");
    std::fs::create_dir_all(out.join("modules")).unwrap();
    for (name, text) in [
        ("report.md", "# an earlier run\n"),
        ("table1.csv", "source,axis\n"),
        ("timings.json", "{}\n"),
        ("notes.txt", "not shareguard's\n"),
        ("modules/t.safetensors", "an earlier module"),
    ] {
        std::fs::write(out.join(name), text).unwrap();
    }
    let args = ["reproduce", "--quick", "--out", "run"];
    // 8 KiB: the first module does not fit. 96 KiB: the modules and tables do (reproduce.json
    // is about 76 kB), Fig. 3 (about 113 kB) does not; written file by file, the modules and
    // tables would have replaced the earlier ones.
    fails_leaving_everything_intact(&dir, 8, &args, "run/modules/t.safetensors");
    fails_leaving_everything_intact(&dir, 96, &args, "run/fig3_asymmetry.svg");
}
