//! The process-level fuzz harness: valid inputs of every top-level command (analyze and certify
//! TOML, study configurations, flight logs for `study ingest` and `study certify`, trajectory
//! flags of `analyze` and `fly`), mutated by a seeded generator (`fuzz_corpus/mutate.rs`) and run
//! through the `shareguard` binary in a fresh folder under GNU time and a 60 s kill.
//!
//! The contract on every case: exit 0, 1, 2 or 3 (never 70, 101, 134 or a signal), no "panicked" or
//! "internal error" on stderr, a refusal's message under 1 kB, below the 2000-character cut in `main` (a hostile field is not echoed
//! whole), peak resident memory under 500 MB, finished before the kill.
//!
//! `SHAREGUARD_FUZZ_CASES` cases per target (default 40); `SHAREGUARD_FUZZ_SEED` shifts every
//! target's generator. Each test prints the cases run and the exit-code histogram; a failing case
//! is written to `target/fuzz-failures/TARGET-CASE/` (the input files, `command.txt` with the
//! arguments, exit status and stderr) and can be rerun from there with the command shown.

mod common;
#[path = "fuzz_corpus/mutate.rs"]
mod mutate;

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::{Path, PathBuf};

use common::{temp_dir, TempDir, REFUSAL_MEMORY_KB};
use mutate::{mutated, Rng};

/// Cases per target.
fn cases() -> usize {
    std::env::var("SHAREGUARD_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40)
}

fn base_seed() -> u64 {
    std::env::var("SHAREGUARD_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0)
}

/// The seconds after which a case is killed: a hang detector, not a performance check.
const KILL_AFTER_S: u32 = 60;
/// The longest refusal message accepted, bytes.
const MAX_MESSAGE_BYTES: usize = 1024;

/// What one run of the binary did.
struct Run {
    args: Vec<OsString>,
    code: Option<i32>,
    stderr: String,
    peak_kb: u64,
}

impl Run {
    /// The exit code as text, or `signal` (GNU time and timeout report a kill as 128 + SIGNAL).
    fn label(&self) -> String {
        match self.code {
            Some(c) => c.to_string(),
            None => "signal".into(),
        }
    }

    /// Why this run breaks the contract, if it does.
    fn violation(&self) -> Option<String> {
        let err = &self.stderr;
        match self.code {
            Some(0..=3) => {}
            Some(124 | 137) => {
                return Some(format!(
                    "killed after {KILL_AFTER_S} s (a hang or runaway work)"
                ))
            }
            Some(c) => return Some(format!("exit code {c}")),
            None => return Some("terminated by a signal".into()),
        }
        if err.contains("panicked") || err.contains("internal error") {
            return Some("a panic reached the user".into());
        }
        if self.peak_kb >= REFUSAL_MEMORY_KB {
            return Some(format!("peak memory {} kB", self.peak_kb));
        }
        if self.code != Some(0) && err.len() > MAX_MESSAGE_BYTES {
            return Some(format!("a {} byte error message", err.len()));
        }
        if matches!(self.code, Some(2 | 3)) && err.trim().is_empty() {
            return Some("refused without a message".into());
        }
        None
    }
}

/// Runs `shareguard ARGS` in `dir` under GNU time and the kill.
fn run(dir: &Path, args: &[OsString]) -> Run {
    let time_file = dir.join(".fuzz-time");
    let out = std::process::Command::new("/usr/bin/time")
        .args(["-f", "%M", "-o"])
        .arg(&time_file)
        .args(["timeout", "-s", "KILL", &KILL_AFTER_S.to_string()])
        .arg(assert_cmd::cargo::cargo_bin("shareguard"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("GNU time at /usr/bin/time and coreutils timeout");
    let peak_kb = std::fs::read_to_string(&time_file)
        .ok()
        .and_then(|t| t.lines().last().and_then(|l| l.trim().parse().ok()))
        .unwrap_or(u64::MAX);
    let _ = std::fs::remove_file(&time_file);
    Run {
        args: args.to_vec(),
        code: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        peak_kb,
    }
}

/// Arguments from strings.
fn args(list: &[&str]) -> Vec<OsString> {
    list.iter().map(OsString::from).collect()
}

/// A flag's value from mutated bytes (NUL bytes cannot be passed to a process; anything else,
/// invalid UTF-8 included, is).
fn arg_bytes(bytes: Vec<u8>) -> OsString {
    OsString::from_vec(bytes.into_iter().filter(|&b| b != 0).collect())
}

/// The cases of one target: counts, the exit-code histogram and the failures.
struct Fuzz {
    target: &'static str,
    rng: Rng,
    cases: usize,
    runs: usize,
    histogram: BTreeMap<String, usize>,
    failures: Vec<String>,
}

impl Fuzz {
    fn new(target: &'static str, stream: u64) -> Self {
        Self {
            target,
            rng: Rng(base_seed() ^ (stream << 32) ^ 0x5eed),
            cases: 0,
            runs: 0,
            histogram: BTreeMap::new(),
            failures: Vec::new(),
        }
    }

    /// Runs one command of case `case` in `dir`: records it and, if it breaks the contract, keeps
    /// the folder's inputs under `target/fuzz-failures/`. Returns the run (for follow-up commands).
    fn check(&mut self, case: usize, dir: &Path, args: &[OsString]) -> Run {
        let run = run(dir, args);
        self.runs += 1;
        *self.histogram.entry(run.label()).or_default() += 1;
        if let Some(why) = run.violation() {
            let kept = self.keep(case, dir, &run, &why);
            let first_line = run
                .stderr
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            let shown: String = first_line.chars().take(300).collect();
            self.failures.push(format!(
                "{why}: shareguard {} (exit {}): {shown}\n    input kept in {}",
                shown_args(&run.args),
                run.label(),
                kept.display()
            ));
        }
        run
    }

    /// Copies `dir`'s files to `target/fuzz-failures/TARGET-CASE/` with `command.txt`.
    fn keep(&self, case: usize, dir: &Path, run: &Run, why: &str) -> PathBuf {
        let root = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .parent()
            .expect("target/tmp has a parent")
            .join("fuzz-failures")
            .join(format!("{}-{}-{case}", self.target, base_seed()));
        let _ = std::fs::remove_dir_all(&root);
        copy_tree(dir, &root);
        let command = format!(
            "# {why}\n# rerun in this folder:\ncd {} && {} {}\n# exit {}, peak {} kB\n# stderr:\n{}\n",
            root.display(),
            assert_cmd::cargo::cargo_bin("shareguard").display(),
            shown_args(&run.args),
            run.label(),
            run.peak_kb,
            run.stderr.chars().take(20_000).collect::<String>()
        );
        std::fs::write(root.join("command.txt"), command).unwrap();
        root
    }

    /// Prints the summary; fails listing every violation.
    fn finish(self) {
        println!(
            "fuzz {}: {} cases, {} runs, exit codes {:?}, {} failure(s)",
            self.target,
            self.cases,
            self.runs,
            self.histogram,
            self.failures.len()
        );
        assert!(
            self.failures.is_empty(),
            "fuzz {}: {} of {} runs broke the contract:\n  {}",
            self.target,
            self.failures.len(),
            self.runs,
            self.failures.join("\n  ")
        );
    }
}

/// Arguments as a shell line (quoted, long ones cut).
fn shown_args(args: &[OsString]) -> String {
    args.iter()
        .map(|a| {
            let s = a.to_string_lossy();
            let s: String = if s.chars().count() > 200 {
                format!("{}…", s.chars().take(200).collect::<String>())
            } else {
                s.into_owned()
            };
            format!("'{}'", s.replace('\'', "'\\''"))
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap().flatten() {
        let path = entry.path();
        let dest = to.join(entry.file_name());
        if path.is_dir() {
            copy_tree(&path, &dest);
        } else if path.is_file() {
            let _ = std::fs::copy(&path, &dest);
        }
    }
}

fn example(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples")
            .join(name),
    )
    .unwrap()
}

/// **F** of the issue: the delayed first-order pair.
const PAIR: &str = r#"[systems.t]
num = [1.0]
den = [0.5, 1.0]
delay = 0.05

[systems.s]
num = [1.0]
den = [0.2, 1.0]

[[trajectories]]
expression = "0.25*sin(2*t)"
duration = 10.0

[analyze]
target = "t"
band = [0.3, 3.0]
pade_order = 3
sample_period = 0.002
"#;

/// Flags appended to some cases: output forms that exercise more of the command.
fn extra_flags(rng: &mut Rng, command: &str) -> Vec<&'static str> {
    match (command, rng.below(4)) {
        (_, 0) => vec!["--json"],
        ("analyze" | "certify", 1) => vec!["--plot", "plots"],
        _ => vec![],
    }
}

#[test]
fn analyze_toml() {
    let seeds = [
        example("first_order.toml"),
        example("quadrotor_like.toml"),
        PAIR.as_bytes().to_vec(),
    ];
    let mut fuzz = Fuzz::new("analyze", 1);
    for case in 0..cases() {
        let seed = &seeds[fuzz.rng.below(seeds.len() as u64) as usize];
        let ops = fuzz.rng.ops(3);
        let dir = temp_dir("fuzz-analyze");
        std::fs::write(dir.join("in.toml"), mutated(seed, &ops)).unwrap();
        let mut list = vec!["analyze", "in.toml"];
        list.extend(extra_flags(&mut fuzz.rng, "analyze"));
        fuzz.check(case, &dir, &args(&list));
        fuzz.cases += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    fuzz.finish();
}

/// `examples/certify.toml` made cheap: two sources, at most 6 iterations.
fn certify_seed() -> Vec<u8> {
    String::from_utf8(example("certify.toml"))
        .unwrap()
        .replace(
            r#"sources = ["light", "simulator", "parrot", "parrot_simulator", "bebop"]"#,
            r#"sources = ["light", "parrot"]"#,
        )
        .replace(
            "seed = 0",
            "seed = 0\nmin_iterations = 3\nmax_iterations = 6",
        )
        .into_bytes()
}

/// Every optional key of `[certify]`, at cheap values.
const CERTIFY_FULL: &str = r#"[systems.t]
num = [16.0]
den = [1.0, 2.4, 16.0]
delay = 0.02

[systems.s]
num = [4.0]
den = [1.0, 3.2, 4.0]
delay = 0.1

[certify]
target = "t"
sources = ["s"]
band = [0.5, 10.0]
noise_std = 0.01
amplitude = 0.5
seed = 3
kernel = "squared_exponential"
input = "log"
relative_tolerance = 0.05
consecutive = 2
min_iterations = 3
max_iterations = 5
min_settle = 1.0
settle_periods = 1.0
periods = 3.0
min_window = 2.0
sample_period = 0.01
grid_points = 200

[[trajectories]]
expression = "0.25*sin(1.5*t)"
duration = 10.0
"#;

/// Keeps a mutated certify run cheap where the mutation left `max_iterations` valid: values above
/// 8 become 8 (a refused value is left for the command to refuse).
fn cheap_iterations(bytes: Vec<u8>) -> Vec<u8> {
    let Ok(text) = String::from_utf8(bytes.clone()) else {
        return bytes;
    };
    text.split_inclusive('\n')
        .map(|line| {
            let trimmed = line.trim_start();
            if let Some(rest) = trimmed.strip_prefix("max_iterations") {
                let value = rest.trim_start().strip_prefix('=').map(str::trim);
                if let Some(n) = value.and_then(|v| v.parse::<u64>().ok()) {
                    if (9..=500).contains(&n) {
                        let end = if line.ends_with("\r\n") {
                            "\r\n"
                        } else if line.ends_with('\n') {
                            "\n"
                        } else {
                            ""
                        };
                        return format!("max_iterations = 8{end}");
                    }
                }
            }
            line.to_string()
        })
        .collect::<String>()
        .into_bytes()
}

#[test]
fn certify_toml() {
    let seeds = [certify_seed(), CERTIFY_FULL.as_bytes().to_vec()];
    let mut fuzz = Fuzz::new("certify", 2);
    for case in 0..cases() {
        let seed = &seeds[fuzz.rng.below(seeds.len() as u64) as usize];
        let ops = fuzz.rng.ops(3);
        let dir = temp_dir("fuzz-certify");
        std::fs::write(dir.join("in.toml"), cheap_iterations(mutated(seed, &ops))).unwrap();
        let mut list = vec!["certify", "in.toml"];
        list.extend(extra_flags(&mut fuzz.rng, "certify"));
        fuzz.check(case, &dir, &args(&list));
        fuzz.cases += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    fuzz.finish();
}

/// **S** of the issue: the README's study.
const STUDY: &str = include_str!("../../../examples/study.toml");

/// Every optional table of a study configuration.
const STUDY_FULL: &str = include_str!("../../../examples/study_full.toml");

/// Sample rates for `study next --rate`, Hz.
const RATES: &[&str] = &[
    "100", "50", "1", "0", "-1", "1e9", "1e-9", "nan", "inf", "1e308", "3",
];

#[test]
fn study_config() {
    let seeds = [STUDY.as_bytes().to_vec(), STUDY_FULL.as_bytes().to_vec()];
    let mut fuzz = Fuzz::new("study-config", 3);
    for case in 0..cases() {
        let seed = &seeds[fuzz.rng.below(seeds.len() as u64) as usize];
        let ops = fuzz.rng.ops(3);
        let dir = temp_dir("fuzz-study");
        std::fs::write(dir.join("s.toml"), mutated(seed, &ops)).unwrap();
        let created = fuzz.check(
            case,
            &dir,
            &args(&["study", "new", "s.db", "--config", "s.toml"]),
        );
        if created.code == Some(0) {
            let mut next = vec!["study", "next", "s.db", "--out", "plans"];
            if fuzz.rng.below(2) == 0 {
                next.extend(["--rate", RATES[fuzz.rng.below(RATES.len() as u64) as usize]]);
            }
            fuzz.check(case, &dir, &args(&next));
            fuzz.check(case, &dir, &args(&["study", "status", "s.db", "--json"]));
        }
        fuzz.cases += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    fuzz.finish();
}

/// Runs a setup command, which must succeed; returns its stdout.
fn setup(dir: &Path, list: &[&str]) -> String {
    let out = common::shareguard()
        .current_dir(dir)
        .args(list)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "setup {list:?}: {err}");
    String::from_utf8(out.stdout).unwrap()
}

/// Flies plan `e` (from `study next --json`) on its robot with `fly` and writes the log to `out`.
fn fly_plan(dir: &Path, e: &serde_json::Value, out: &str) {
    let trajectory = format!(
        "x={}*sin({}*t)",
        e["amplitude"].as_f64().unwrap(),
        e["omega_rad_s"].as_f64().unwrap()
    );
    let duration = format!(
        "{}",
        e["duration_s"].as_f64().unwrap() + 2.0 * e["sample_period_s"].as_f64().unwrap()
    );
    setup(
        dir,
        &[
            "fly",
            e["robot"].as_str().unwrap(),
            "--trajectory",
            &trajectory,
            "--duration",
            &duration,
            "--hold",
            "0",
            "--ramp",
            "0",
            "--out",
            out,
        ],
    );
}

fn next_plans(dir: &Path) -> Vec<serde_json::Value> {
    let next: serde_json::Value =
        serde_json::from_str(&setup(dir, &["study", "next", "study.db", "--json"])).unwrap();
    next["experiments"].as_array().unwrap().clone()
}

/// A study with one complete iteration (so that it has estimates), the plans of the next stored,
/// a valid log of the target's next plan and a valid baseline log of `paper-1`.
fn study_with_logs() -> (TempDir, String, Vec<u8>, Vec<u8>) {
    let dir = temp_dir("fuzz-logs-setup");
    std::fs::write(dir.join("s.toml"), STUDY).unwrap();
    setup(&dir, &["study", "new", "study.db", "--config", "s.toml"]);
    for e in next_plans(&dir) {
        let id = e["plan_id"].as_str().unwrap().to_string();
        fly_plan(&dir, &e, "flown.csv");
        setup(
            &dir,
            &[
                "study",
                "ingest",
                "study.db",
                "--robot",
                e["robot"].as_str().unwrap(),
                "--plan",
                &id,
                "flown.csv",
                "--reference-column",
                "x_r",
                "--output-column",
                "x_a",
            ],
        );
    }
    let plans = next_plans(&dir);
    let target = plans.iter().find(|e| e["robot"] == "t").unwrap();
    fly_plan(&dir, target, "plan.csv");
    setup(
        &dir,
        &[
            "fly",
            "t",
            "--trajectory",
            "paper-1",
            "--duration",
            "12",
            "--out",
            "base.csv",
        ],
    );
    let plan_log = std::fs::read(dir.join("plan.csv")).unwrap();
    let base_log = std::fs::read(dir.join("base.csv")).unwrap();
    for f in ["flown.csv", "plan.csv", "base.csv", "s.toml"] {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    let id = target["plan_id"].as_str().unwrap().to_string();
    (dir, id, plan_log, base_log)
}

#[test]
fn csv_logs() {
    let (study, plan_id, plan_log, base_log) = study_with_logs();
    let mut fuzz = Fuzz::new("csv-log", 4);
    for case in 0..cases() {
        let dir = temp_dir("fuzz-log");
        copy_tree(&study, &dir);
        let ops = fuzz.rng.ops(3);
        if fuzz.rng.below(3) == 0 {
            std::fs::write(dir.join("base.csv"), mutated(&base_log, &ops)).unwrap();
            let list = [
                "study",
                "certify",
                "study.db",
                "--trajectory",
                "paper-1",
                "--duration",
                "12",
                "--baseline-log",
                "base.csv",
            ];
            fuzz.check(case, &dir, &args(&list));
        } else {
            std::fs::write(dir.join("log.csv"), mutated(&plan_log, &ops)).unwrap();
            let mut list = vec![
                "study",
                "ingest",
                "study.db",
                "--robot",
                "t",
                "--plan",
                &plan_id,
                "log.csv",
                "--reference-column",
                "x_r",
                "--output-column",
                "x_a",
            ];
            if fuzz.rng.below(4) == 0 {
                list.push("--json");
            }
            fuzz.check(case, &dir, &args(&list));
            fuzz.check(case, &dir, &args(&["study", "status", "study.db"]));
        }
        fuzz.cases += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&study);
    fuzz.finish();
}

/// Expressions for `analyze --trajectory`.
const EXPRESSIONS: &[&str] = &[
    "0.25*sin(1.087*t) + 0.1*cos(3*t)",
    "0.1*cos(2*t + 0.3) - 0.05*sin(0.5*t - 1.2)",
    "sin(t)",
];
/// Per-axis trajectories for `fly --trajectory`.
const AXIS_TRAJECTORIES: &[&str] = &[
    "x=0.25*sin(1.1*t); z=0.1*sin(0.5*t)",
    "y=0.2*cos(2*t)",
    "paper-1",
    "paper-5",
];
/// Durations and sample periods, s, as flag values.
const TIMES: &[&str] = &[
    "10", "5", "1", "0.001", "1e-6", "1e-9", "0", "-1", "nan", "inf", "1e5", "1e9", "1e308",
    "3600", "0.01", "0.5",
];

#[test]
fn trajectory_flags() {
    let mut fuzz = Fuzz::new("trajectory", 5);
    for case in 0..cases() {
        let dir = temp_dir("fuzz-trajectory");
        let ops = fuzz.rng.ops(3);
        let time = |rng: &mut Rng| OsString::from(TIMES[rng.below(TIMES.len() as u64) as usize]);
        let list = if fuzz.rng.below(2) == 0 {
            std::fs::write(dir.join("pair.toml"), example("first_order.toml")).unwrap();
            let e = EXPRESSIONS[fuzz.rng.below(EXPRESSIONS.len() as u64) as usize];
            let mut list = args(&["analyze", "pair.toml", "--trajectory"]);
            list.push(arg_bytes(mutated(e.as_bytes(), &ops)));
            if fuzz.rng.below(2) == 0 {
                list.push("--duration".into());
                list.push(time(&mut fuzz.rng));
            }
            if fuzz.rng.below(2) == 0 {
                list.push("--sample-period".into());
                list.push(time(&mut fuzz.rng));
            }
            list
        } else {
            let robot = ["t", "s1", "s5"][fuzz.rng.below(3) as usize];
            let e = AXIS_TRAJECTORIES[fuzz.rng.below(AXIS_TRAJECTORIES.len() as u64) as usize];
            let mut list = args(&["fly", robot, "--trajectory"]);
            list.push(arg_bytes(mutated(e.as_bytes(), &ops)));
            // Flights are simulated at 500 Hz: keep valid ones short.
            let duration = if fuzz.rng.below(3) == 0 {
                time(&mut fuzz.rng)
            } else {
                OsString::from("8")
            };
            list.extend([OsString::from("--duration"), duration]);
            if fuzz.rng.below(3) == 0 {
                list.extend([OsString::from("--hold"), time(&mut fuzz.rng)]);
                list.extend([OsString::from("--ramp"), time(&mut fuzz.rng)]);
            }
            list
        };
        fuzz.check(case, &dir, &list);
        fuzz.cases += 1;
        let _ = std::fs::remove_dir_all(&dir);
    }
    fuzz.finish();
}
