//! Hostile input to `shareguard study` (issue 11): every refusal exits with 2 (bad input) or 1
//! (I/O), on one line naming the file, key, line or flag, within the memory budget, and leaves every
//! file — the store with its journal, `-wal` and `-shm` files included — as it was.

mod common;

use common::{folder_digest, refused_cleanly, shareguard, temp_dir, TempDir};
use std::path::Path;

use serde_json::Value;
use shareguard_study::rusqlite::Connection;

/// The README's study: target t, source s1, axis x, band [0.3, 3].
const CONFIG: &str = include_str!("../../../examples/study.toml");

/// A full `[duration]` table (the defaults) whose `key` is set to `value`.
fn with_duration(key: &str, value: &str) -> String {
    let mut table = String::from("\n[duration]\n");
    for (k, v) in [
        ("min_settle_s", "5.0"),
        ("settle_periods", "1.0"),
        ("periods", "3.0"),
        ("min_window_s", "5.0"),
        ("sample_period_s", "0.01"),
    ] {
        table.push_str(&format!("{k} = {}\n", if k == key { value } else { v }));
    }
    insert_table(&table)
}

/// A full `[convergence]` table (the defaults) with `key` set to `value`.
fn with_convergence(key: &str, value: &str) -> String {
    let mut table = String::from("\n[convergence]\n");
    for (k, v) in [
        ("relative_tolerance", "0.005"),
        ("consecutive", "3"),
        ("min_iterations", "4"),
        ("max_iterations", "25"),
    ] {
        table.push_str(&format!("{k} = {}\n", if k == key { value } else { v }));
    }
    insert_table(&table)
}

/// CONFIG with `table` before the envelopes.
fn insert_table(table: &str) -> String {
    CONFIG.replacen("\n[envelope.t.x]", &format!("{table}\n[envelope.t.x]"), 1)
}

/// A directory with `study.toml` holding `config`.
fn with_config(name: &str, config: &str) -> TempDir {
    with_config_as(name, config, "study.toml")
}

/// A directory with `file` holding `config`. (Tests running at once give their configurations
/// names of different lengths: `refused_cleanly` names its timing file after the arguments'
/// lengths.)
fn with_config_as(name: &str, config: &str, file: &str) -> TempDir {
    let dir = temp_dir(name);
    std::fs::write(dir.join(file), config).unwrap();
    dir
}

/// `study new study.db --config FILE`.
fn new_args(file: &str) -> [&str; 5] {
    ["study", "new", "study.db", "--config", file]
}

/// A directory with `study.toml` and `study.db` made from CONFIG, its first plans stored; returns
/// the directory and `study next --json`'s experiments.
fn new_study(name: &str) -> (TempDir, Vec<Value>) {
    let dir = with_config(name, CONFIG);
    common::stdout_of(shareguard().current_dir(&dir).args([
        "study",
        "new",
        "study.db",
        "--config",
        "study.toml",
    ]));
    let next = common::json_of(
        shareguard()
            .current_dir(&dir)
            .args(["study", "next", "study.db", "--json"]),
    );
    (dir, next["experiments"].as_array().unwrap().clone())
}

/// A log of experiment `e` flown on G = 0.8 e^{−0.3j} at `rate` Hz: columns t, reference, output
/// (the output given by `output(reference-phase-shifted)`), header `header`.
fn log_of(e: &Value, rate: f64, header: &str, output: impl Fn(f64) -> f64) -> String {
    let amplitude = e["amplitude"].as_f64().unwrap();
    let omega = e["omega_rad_s"].as_f64().unwrap();
    let duration = e["duration_s"].as_f64().unwrap();
    let dt = 1.0 / rate;
    let count = (duration / dt).ceil() as usize + 2;
    let mut text = format!("{header}\n");
    for k in 0..count {
        let t = k as f64 * dt;
        let r = amplitude * (omega * t).sin();
        let y = output(0.8 * amplitude * (omega * t - 0.3).sin());
        text.push_str(&format!("{t},{r},{y}\n"));
    }
    text
}

fn good_log(e: &Value) -> String {
    log_of(e, 100.0, "t,reference,output", |y| y)
}

fn plan_of<'a>(experiments: &'a [Value], robot: &str) -> &'a Value {
    experiments.iter().find(|e| e["robot"] == robot).unwrap()
}

fn ingest_args<'a>(robot: &'a str, plan: &'a str, log: &'a str) -> Vec<&'a str> {
    vec![
        "study", "ingest", "study.db", "--robot", robot, "--plan", plan, log,
    ]
}

/// Samples stored in the study in `dir` (read-only).
fn samples(dir: &Path) -> u64 {
    let status = common::json_of(
        shareguard()
            .current_dir(dir)
            .args(["study", "status", "study.db", "--json"]),
    );
    status["samples"].as_u64().unwrap()
}

/// A SQLite file at `path` made by another program: one table `foo`, `journal` its journal mode
/// and `user_version` its schema version.
fn foreign_sqlite(path: &Path, journal: &str, user_version: i32) {
    let connection = Connection::open(path).unwrap();
    connection
        .pragma_update(None, "journal_mode", journal)
        .unwrap();
    connection
        .execute_batch("CREATE TABLE foo (x); INSERT INTO foo VALUES (1);")
        .unwrap();
    connection
        .pragma_update(None, "user_version", user_version)
        .unwrap();
    connection.close().unwrap();
}

/// Item 7: a sample period of 1e-9 s is refused at `study new`, and in a stored configuration at
/// `study next`; `--rate` is checked against every plan before anything is stored or written.
#[test]
fn sample_periods_and_rates_are_bounded_before_any_work() {
    let dir = with_config_as(
        "hostile-period",
        &with_duration("sample_period_s", "1e-9"),
        "period.toml",
    );
    refused_cleanly(
        &dir,
        &new_args("period.toml"),
        2,
        &["period.toml", "[duration] sample_period_s = 1e-9"],
    );

    // A store written before the check, holding that configuration: refused when opened.
    let (dir, _) = new_study("hostile-stored-period");
    let db = dir.join("study.db");
    let connection = Connection::open(&db).unwrap();
    connection
        .execute(
            "UPDATE study SET value = ?1 WHERE key = 'config'",
            [with_duration("sample_period_s", "1e-9")],
        )
        .unwrap();
    connection.close().unwrap();
    for command in ["next", "status"] {
        refused_cleanly(
            &dir,
            &["study", command, "study.db"],
            2,
            &[
                "study.db (stored configuration)",
                "[duration] sample_period_s",
            ],
        );
    }

    let (dir, _) = new_study("hostile-rate");
    for rate in ["1e9", "1", "inf", "0", "-5"] {
        refused_cleanly(
            &dir,
            &[
                "study",
                "next",
                "study.db",
                "--out",
                "refs",
                &format!("--rate={rate}"),
            ],
            2,
            &["--rate"],
        );
        assert!(!dir.join("refs").exists(), "--rate {rate} made the folder");
    }
    let error = refused_cleanly(
        &dir,
        &["study", "next", "study.db", "--rate", "1"],
        2,
        &["8 samples per period", "Hz"],
    );
    assert!(error.contains("x-0-t"), "{error}");
}

/// Item 10: a SQLite file of another program, an empty file, a WAL-mode file with a plausible
/// schema version, a folder: refused by status, next and ingest, and never touched (no tables
/// created, no journal mode switched, no -wal/-shm made).
#[test]
fn files_that_are_not_studies_are_refused_untouched() {
    let dir = temp_dir("hostile-foreign");
    foreign_sqlite(&dir.join("o.db"), "DELETE", 0);
    foreign_sqlite(&dir.join("w.db"), "WAL", 1);
    std::fs::write(dir.join("e.db"), b"").unwrap();
    std::fs::write(dir.join("t.db"), b"SQLite format 3\0 but truncated").unwrap();
    std::fs::create_dir(dir.join("d.db")).unwrap();
    std::fs::write(dir.join("log.csv"), "t,reference,output\n0,0,0\n0.01,0,0\n").unwrap();
    for file in ["o.db", "w.db", "e.db", "t.db", "d.db"] {
        for args in [
            vec!["study", "status", file],
            vec!["study", "next", file],
            vec!["study", "certify", file, "--trajectory", "paper-1"],
            vec![
                "study", "ingest", file, "--robot", "t", "--plan", "x-0-t", "log.csv",
            ],
        ] {
            refused_cleanly(&dir, &args, 2, &[file, "not a shareguard study"]);
        }
    }
    let header = std::fs::read(dir.join("o.db")).unwrap();
    assert_eq!(&header[68..72], &[0, 0, 0, 0], "application id set");
}

/// Item 10, the other side: stores made before the application id (version 1 and 2, in WAL mode)
/// are still opened; a command that writes marks them and moves them to the rollback journal.
/// A read-only command on a current store changes no file.
#[test]
fn stores_made_before_the_application_id_still_open() {
    let (dir, _) = new_study("hostile-legacy");
    let before = folder_digest(&dir);
    common::stdout_of(
        shareguard()
            .current_dir(&dir)
            .args(["study", "status", "study.db"]),
    );
    assert_eq!(folder_digest(&dir), before, "status changed a file");

    let db = dir.join("study.db");
    for version in [2, 1] {
        let connection = Connection::open(&db).unwrap();
        // The tables of the later migrations go: a store as that version made it.
        connection
            .execute_batch(
                "DROP TABLE flight_samples; DROP TABLE flight_logs; DROP TABLE flights;
                 ALTER TABLE samples DROP COLUMN report;",
            )
            .unwrap();
        if version == 1 {
            connection.execute_batch("DROP TABLE imports").unwrap();
        }
        connection
            .pragma_update(None, "user_version", version)
            .unwrap();
        connection.pragma_update(None, "application_id", 0).unwrap();
        connection
            .pragma_update(None, "journal_mode", "WAL")
            .unwrap();
        connection.close().unwrap();
        assert_eq!(samples(&dir), 0);
        let next = common::json_of(
            shareguard()
                .current_dir(&dir)
                .args(["study", "next", "study.db", "--json"]),
        );
        assert_eq!(next["experiments"].as_array().unwrap().len(), 2);
        let header = std::fs::read(&db).unwrap();
        assert_eq!(
            i32::from_be_bytes(header[68..72].try_into().unwrap()),
            shareguard_study::APPLICATION_ID
        );
        assert_eq!(header[18], 1, "still in WAL mode");
        assert_eq!(i32::from_be_bytes(header[60..64].try_into().unwrap()), 4);
    }
}

/// Item 11 and 27: `import --from` a foreign file or the study's own file is refused, and neither
/// file changes.
#[test]
fn imports_from_foreign_files_or_the_study_itself_are_refused() {
    let (dir, _) = new_study("hostile-import");
    foreign_sqlite(&dir.join("o.db"), "DELETE", 0);
    std::fs::write(dir.join("e.db"), b"").unwrap();
    for from in ["o.db", "e.db"] {
        refused_cleanly(
            &dir,
            &[
                "study", "import", "study.db", "--from", from, "--robot", "s1",
            ],
            2,
            &[from, "not a shareguard study"],
        );
    }
    for from in ["study.db", "./study.db", "../hostile-import/study.db"] {
        let from = if from.starts_with("../") {
            format!("../{}/study.db", dir.file_name().unwrap().to_string_lossy())
        } else {
            from.to_string()
        };
        refused_cleanly(
            &dir,
            &[
                "study", "import", "study.db", "--from", &from, "--robot", "s1",
            ],
            2,
            &["this study itself"],
        );
    }
}

/// Item 12: a robot or an axis named twice is refused at `study new`.
#[test]
fn duplicate_robots_and_axes_are_refused() {
    for (config, needles) in [
        (
            CONFIG.replace(r#"axes = ["x"]"#, r#"axes = ["x", "x"]"#),
            vec!["axes", "`x` is listed twice"],
        ),
        (
            CONFIG.replace(r#"sources = ["s1"]"#, r#"sources = ["s1", "s1"]"#),
            vec!["`s1` is named twice"],
        ),
        (
            CONFIG.replace(r#"sources = ["s1"]"#, r#"sources = ["s1", "t"]"#),
            vec!["`t` is named twice"],
        ),
    ] {
        let dir = with_config_as("hostile-duplicates", &config, "duplicates.toml");
        let mut needles = needles;
        needles.push("duplicates.toml");
        refused_cleanly(&dir, &new_args("duplicates.toml"), 2, &needles);
    }
}

/// Item 14: robot and axis names become file names (`next --out DIR` writes DIR/PLAN_ID.csv): a
/// path, `..`, a separator or a name too long for a plan id is refused at `study new`.
#[test]
fn names_that_become_file_names_are_checked() {
    let long = "r".repeat(60);
    for (config, needle) in [
        (
            CONFIG
                .replace(r#"target = "t""#, r#"target = "../../escape2""#)
                .replace("[envelope.t.x]", "[envelope.\"../../escape2\".x]"),
            "target",
        ),
        (
            CONFIG
                .replace(r#"sources = ["s1"]"#, r#"sources = ["a/b"]"#)
                .replace("[envelope.s1.x]", "[envelope.\"a/b\".x]"),
            "sources",
        ),
        (
            CONFIG
                .replace(r#"axes = ["x"]"#, r#"axes = ["x-0"]"#)
                .replace(".x]", ".x-0]"),
            "axes",
        ),
        (
            CONFIG
                .replace(r#"axes = ["x"]"#, r#"axes = [".."]"#)
                .replace(".x]", ".\"..\"]"),
            "axes",
        ),
        (
            CONFIG
                .replace(r#"sources = ["s1"]"#, &format!(r#"sources = ["{long}"]"#))
                .replace("[envelope.s1.x]", &format!("[envelope.{long}.x]")),
            "exceed 64 characters",
        ),
    ] {
        let dir = with_config_as("hostile-names", &config, "names_checked.toml");
        refused_cleanly(
            &dir,
            &new_args("names_checked.toml"),
            2,
            &["names_checked.toml", needle],
        );
    }
}

/// Item 16: one log for two plans, one column for two roles, a header naming a column twice.
#[test]
fn a_log_serves_one_plan_and_each_column_one_role() {
    let (dir, experiments) = new_study("hostile-one-log");
    let target = plan_of(&experiments, "t");
    let source = plan_of(&experiments, "s1");
    std::fs::write(dir.join("log.csv"), good_log(target)).unwrap();
    let target_id = target["plan_id"].as_str().unwrap();
    let source_id = source["plan_id"].as_str().unwrap();
    common::stdout_of(
        shareguard()
            .current_dir(&dir)
            .args(ingest_args("t", target_id, "log.csv")),
    );
    refused_cleanly(
        &dir,
        &ingest_args("s1", source_id, "log.csv"),
        2,
        &["study.db", "already stored for plan `", "-x-0-t`"],
    );
    for (flag, value) in [
        ("--reference-column", "output"),
        ("--output-column", "reference"),
        ("--time-column", "output"),
    ] {
        let mut args = ingest_args("s1", source_id, "log.csv");
        args.extend([flag, value]);
        refused_cleanly(&dir, &args, 2, &[flag, "each needs its own"]);
    }
    std::fs::write(
        dir.join("twice.csv"),
        log_of(source, 100.0, "t,reference,output,output", |y| y)
            .replace('\n', ",0\n")
            .replacen("output,0\n", "output\n", 1),
    )
    .unwrap();
    refused_cleanly(
        &dir,
        &ingest_args("s1", source_id, "twice.csv"),
        2,
        &["twice.csv", "line 1", "`output` appears twice"],
    );
    assert_eq!(samples(&dir), 1);
}

/// Item 17: every `[convergence]` and `[duration]` setting is checked at `study new`, named by its
/// TOML key; an unknown key is named as such.
#[test]
fn convergence_and_duration_settings_are_checked_by_key() {
    let cases: Vec<(String, &str)> = vec![
        (
            with_convergence("max_iterations", "0"),
            "[convergence] max_iterations = 0",
        ),
        (
            with_convergence("relative_tolerance", "-1.0"),
            "[convergence] relative_tolerance = -1",
        ),
        (
            with_convergence("consecutive", "0"),
            "[convergence] consecutive = 0",
        ),
        (
            with_convergence("min_iterations", "30"),
            "[convergence] min_iterations = 30",
        ),
        (
            with_duration("sample_period_s", "0.0"),
            "[duration] sample_period_s = 0",
        ),
        (
            with_duration("sample_period_s", "1.0"),
            "[duration] sample_period_s = 1",
        ),
        (with_duration("periods", "0.0"), "[duration] periods = 0"),
        (
            with_duration("min_settle_s", "-5.0"),
            "[duration] min_settle_s = -5",
        ),
        (
            with_duration("settle_periods", "nan"),
            "[duration] settle_periods = NaN",
        ),
        (
            insert_table("\n[convergence]\nmax_iteration = 3\n"),
            "unknown key `max_iteration`",
        ),
        (
            insert_table("\n[duration]\nsample_rate = 100\n"),
            "unknown key `sample_rate`",
        ),
        (
            CONFIG.replace("seed = 5", "seed = 5\nsede = 4"),
            "unknown key `sede`",
        ),
        (
            CONFIG.replace("band = [0.3, 3.0]", "band = [1e200, 1e201]"),
            "band = [1e200, 1e201]",
        ),
    ];
    for (config, needle) in cases {
        let dir = with_config_as("hostile-settings", &config, "settings_by_key.toml");
        let error = refused_cleanly(
            &dir,
            &new_args("settings_by_key.toml"),
            2,
            &["settings_by_key.toml", needle],
        );
        assert!(!error.contains("missing"), "{error}");
    }
}

/// Item 25: inputs are quoted briefly, numbers with few digits, a constant output is no response
/// (not "inf %"), a BOM and quoted header are read, parallel `study new` give "already exists".
#[test]
fn messages_stay_short_and_logs_are_read_as_written() {
    let (dir, experiments) = new_study("hostile-messages");
    let target = plan_of(&experiments, "t");
    let id = target["plan_id"].as_str().unwrap();
    // A 4 MB field where a number should be, on line 3.
    let field = "9".repeat(4 << 20) + "x";
    let mut lines: Vec<String> = good_log(target).lines().map(String::from).collect();
    lines[2] = format!("0.01,{field},0");
    let huge = lines.join("\n");
    std::fs::write(dir.join("huge.csv"), &huge).unwrap();
    let error = refused_cleanly(
        &dir,
        &ingest_args("t", id, "huge.csv"),
        2,
        &["huge.csv", "line 3", "is not a finite number"],
    );
    assert!(error.len() < 400, "{} bytes: {error:.200}", error.len());
    // A log larger than the limit (sparse: nothing is written to disk).
    let big = std::fs::File::create(dir.join("big.csv")).unwrap();
    big.set_len(200 << 20).unwrap();
    drop(big);
    refused_cleanly(
        &dir,
        &ingest_args("t", id, "big.csv"),
        2,
        &["big.csv", "larger than the limit"],
    );
    // Huge and long numbers are shortened.
    let amplitude = with_config_as(
        "hostile-number",
        &CONFIG.replace("amplitude = 0.25", "amplitude = 1e300"),
        "number_shortened_x.toml",
    );
    let error = refused_cleanly(
        &amplitude,
        &new_args("number_shortened_x.toml"),
        2,
        &["number_shortened_x.toml", "amplitude = 1e300"],
    );
    assert!(!error.contains("0000000000"), "{error}");
    // A constant output.
    std::fs::write(
        dir.join("constant.csv"),
        log_of(target, 100.0, "t,reference,output", |_| 0.5),
    )
    .unwrap();
    let error = refused_cleanly(
        &dir,
        &ingest_args("t", id, "constant.csv"),
        2,
        &["constant.csv", "does not respond"],
    );
    assert!(!error.contains("inf"), "{error}");
    // A BOM and a quoted header are read as the columns they name.
    let quoted = log_of(
        target,
        100.0,
        "\u{feff}\"t\",\"reference\",\"output\"",
        |y| y,
    );
    std::fs::write(dir.join("quoted.csv"), quoted).unwrap();
    let stored = common::json_of(shareguard().current_dir(&dir).args({
        let mut args = ingest_args("t", id, "quoted.csv");
        args.push("--json");
        args
    }));
    assert_eq!(stored["stored"], true);

    // Two `study new` at once on the same path: one study, and "already exists" for the other.
    let dir = with_config("hostile-parallel", CONFIG);
    let binary = assert_cmd::cargo::cargo_bin("shareguard");
    for round in 0..6 {
        let db = format!("p{round}.db");
        let children: Vec<_> = (0..2)
            .map(|_| {
                std::process::Command::new(&binary)
                    .current_dir(&dir)
                    .args(["study", "new", &db, "--config", "study.toml"])
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let outputs: Vec<_> = children
            .into_iter()
            .map(|c| c.wait_with_output().unwrap())
            .collect();
        let codes: Vec<_> = outputs.iter().map(|o| o.status.code()).collect();
        assert!(
            codes.contains(&Some(0)) && codes.iter().all(|c| matches!(c, Some(0 | 2))),
            "{codes:?}"
        );
        for output in &outputs {
            let err = String::from_utf8_lossy(&output.stderr);
            assert!(!err.contains("table study"), "{err}");
            if output.status.code() == Some(2) {
                assert!(err.contains("already exists"), "{err}");
            }
        }
        let status = common::json_of(
            shareguard()
                .current_dir(&dir)
                .args(["study", "status", &db, "--json"]),
        );
        assert_eq!(status["samples"], 0);
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Item 27: an envelope for a robot or an axis the study does not have is refused.
#[test]
fn envelopes_for_unknown_robots_or_axes_are_refused() {
    let envelope =
        "max_amplitude = 1.0\nmax_velocity = 2.0\nmax_acceleration = 8.0\nmax_duration_s = 120.0\n";
    for (extra, needles) in [
        (
            format!("\n[envelope.s9.x]\n{envelope}"),
            ["[envelope.s9]", "neither the target nor a source"],
        ),
        (
            format!("\n[envelope.t.y]\n{envelope}"),
            ["[envelope.t.y]", "not one of the axes"],
        ),
    ] {
        let dir = with_config_as(
            "hostile-envelope",
            &format!("{CONFIG}{extra}"),
            "envelope_unknown_robot.toml",
        );
        refused_cleanly(&dir, &new_args("envelope_unknown_robot.toml"), 2, &needles);
    }
}

/// A full disk during `study ingest` (a file-size limit below what the log needs): exit 1 on one
/// line, the store unchanged and still usable.
#[test]
fn a_full_disk_during_ingest_leaves_the_store_as_it_was() {
    let (dir, experiments) = new_study("hostile-disk-full");
    let target = plan_of(&experiments, "t");
    let id = target["plan_id"].as_str().unwrap();
    // 1 kHz: a log of about 1.5 MB, far more than the limit leaves the store.
    std::fs::write(
        dir.join("log.csv"),
        log_of(target, 1000.0, "t,reference,output", |y| y),
    )
    .unwrap();
    let before = folder_digest(&dir);
    let size_kb = std::fs::metadata(dir.join("study.db")).unwrap().len() / 1024;
    let binary = assert_cmd::cargo::cargo_bin("shareguard");
    let script = format!(
        "trap '' XFSZ; ulimit -f {}; exec \"$0\" study ingest study.db --robot t --plan {id} log.csv",
        size_kb + 16
    );
    let out = std::process::Command::new("bash")
        .current_dir(&dir)
        .args(["-c", &script])
        .arg(&binary)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("study.db"), "{err}");
    assert_eq!(folder_digest(&dir), before, "the store changed");
    assert_eq!(samples(&dir), 0);
    // Room again: the same ingest succeeds.
    common::stdout_of(
        shareguard()
            .current_dir(&dir)
            .args(ingest_args("t", id, "log.csv")),
    );
    assert_eq!(samples(&dir), 1);
}
