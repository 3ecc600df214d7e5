//! `shareguard study run STUDY.db --fly 'COMMAND'`: a whole study in one command. For every
//! planned flight it writes the reference, runs COMMAND with the flight in its environment,
//! ingests the log COMMAND wrote and goes on until every axis has finished. The store is the only
//! state: a run stopped anywhere (Ctrl-C, a kill, a crash of the flyer) is resumed by running it
//! again, and a log left by a stopped run is ingested before anything is flown again.
//!
//! COMMAND runs under `sh -c` with (see the README's "Running on your robot"):
//! - `SHAREGUARD_STUDY`, `SHAREGUARD_ROBOT`, `SHAREGUARD_PLAN`: the study file, the robot, the plan
//!   id;
//! - `SHAREGUARD_REFERENCE`: a CSV to fly, `t` and one column per axis (m, faded in);
//! - `SHAREGUARD_LOG`: where COMMAND writes the log, `t` and per axis `{axis}_r` (the reference
//!   flown) and `{axis}_a` (the measured output);
//! - `SHAREGUARD_TRAJECTORY`, `SHAREGUARD_DURATION_S`, `SHAREGUARD_FADE_S`,
//!   `SHAREGUARD_SAMPLE_PERIOD_S`: the same flight as `shareguard fly` takes it;
//! - `SHAREGUARD_ATTEMPT` (1, 2, …), `SHAREGUARD_SEED` (a number derived from the plan id, for
//!   simulators) and `SHAREGUARD_BIN` (this shareguard).
//!
//! COMMAND's exit status: 0 flown and logged; 3 fly again (the flight went wrong); 2 its input is
//! wrong (the run stops); anything else stops the run. A log that `ingest` refuses as a flight
//! fault (exit 3 of `study ingest`) is flown again too, up to `--retries` times; the refused log
//! is kept beside it.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::json;
use shareguard::estimator::Design;
use shareguard_study::{LogColumns, ReadOptions, Study, FLIGHT_TEMPLATES};

use crate::commands::study::{experiment_csv, flight_csv, study_error};
use crate::error::{CliError, CliResult, EXIT_BAD_INPUT, EXIT_BAD_LOG};
use crate::files;
use crate::format::significant;

#[derive(clap::Args)]
pub struct RunArgs {
    pub study: PathBuf,
    /// The command that flies one flight (run by `sh -c`; see the environment it gets in
    /// `shareguard study run --help` and the README).
    #[arg(long, value_name = "COMMAND")]
    pub fly: String,
    /// Folder for the references and logs (default: STUDY.db.flights beside the study).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How many times a flight is flown again after its log was refused or COMMAND exited 3
    /// (0 … 100).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(0..=100))]
    pub retries: u32,
    /// Unit of the logs' time column.
    #[arg(long, default_value = "s", value_parser = ["s", "ms", "us", "ns"])]
    pub time_unit: String,
    #[arg(long)]
    pub json: bool,
}

/// One flight to fly: the plan, its robot, its reference and the columns its log is read from.
struct Pending {
    plan_id: String,
    /// The seed a simulator flies the plan with ([`seed_of`] its id without the study's).
    seed: u64,
    robot: String,
    reference_csv: String,
    trajectory: String,
    duration_s: f64,
    fade_s: f64,
    sample_period_s: f64,
    /// (reference, output) column names, `{axis}` templates for a multi-axis flight.
    columns: (String, String),
}

/// Every flight the study plans next (stored, so that a resumed run flies the same ones).
fn pending(opened: &Study) -> CliResult<Vec<Pending>> {
    let seed = |plan_id: &str| {
        let prefix = opened.id().map(|id| format!("{id}-")).unwrap_or_default();
        seed_of(plan_id.strip_prefix(&prefix).unwrap_or(plan_id))
    };
    if opened.config.design == Design::Multisine {
        let flights = opened.next_flights().map_err(study_error)?;
        return flights
            .iter()
            .map(|f| {
                Ok(Pending {
                    plan_id: f.plan_id.clone(),
                    seed: seed(&f.plan_id),
                    robot: f.robot.clone(),
                    reference_csv: flight_csv(opened, f)?,
                    trajectory: f.trajectory.clone(),
                    duration_s: f.duration_s,
                    fade_s: f.fade_s,
                    sample_period_s: f.sample_period_s,
                    columns: (FLIGHT_TEMPLATES.0.into(), FLIGHT_TEMPLATES.1.into()),
                })
            })
            .collect();
    }
    let experiments = opened.planned().map_err(study_error)?;
    opened.store_plans(&experiments).map_err(study_error)?;
    experiments
        .iter()
        .map(|e| {
            Ok(Pending {
                plan_id: e.plan_id.clone(),
                seed: seed(&e.plan_id),
                robot: e.robot.clone(),
                reference_csv: experiment_csv(e, e.sample_period_s)?,
                trajectory: format!("{}={}*sin({}*t)", e.axis, e.amplitude, e.omega_rad_s),
                duration_s: e.duration_s,
                fade_s: 0.0,
                sample_period_s: e.sample_period_s,
                columns: (format!("{}_r", e.axis), format!("{}_a", e.axis)),
            })
        })
        .collect()
}

/// FNV-1a of a plan's id (without the study's) folded to 31 bits: a seed a simulator can fly the
/// plan with, the same on every attempt, every resumed run and every study of the same plans.
fn seed_of(plan_id: &str) -> u64 {
    let hash = plan_id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    hash & 0x7fff_ffff
}

/// What one attempt at a flight gave.
enum Attempt {
    Stored,
    /// Fly again, for this reason.
    Again(String),
}

struct Runner<'a> {
    args: &'a RunArgs,
    folder: PathBuf,
    options: ReadOptions,
    flights: usize,
    retried: usize,
}

impl Runner<'_> {
    /// Ingests the log at `log`; a flight fault keeps the log aside and asks for another flight.
    fn ingest(&self, flight: &Pending, log: &Path, attempt: u32) -> CliResult<Attempt> {
        let content = files::read_text(log, "log", files::MAX_LOG_BYTES)?;
        let mut opened = Study::open(&self.args.study).map_err(study_error)?;
        let roles = LogColumns {
            time: "t",
            reference: Some(&flight.columns.0),
            output: Some(&flight.columns.1),
        };
        let name = log.display().to_string();
        let outcome = opened
            .ingest_log(
                &flight.robot,
                &flight.plan_id,
                &name,
                &content,
                &roles,
                self.options,
            )
            .map_err(study_error);
        match outcome {
            Ok(_) => Ok(Attempt::Stored),
            Err(CliError::BadLog(reason)) => {
                // Never over an earlier refused log: nothing measured is lost.
                let kept = (attempt..)
                    .map(|n| {
                        self.folder
                            .join(format!("{}.refused-{n}.csv", flight.plan_id))
                    })
                    .find(|path| !path.exists())
                    .expect("a free name");
                std::fs::rename(log, &kept).map_err(|e| {
                    CliError::Runtime(format!("{}: keeping the refused log: {e}", kept.display()))
                })?;
                Ok(Attempt::Again(reason))
            }
            Err(other) => Err(other),
        }
    }

    /// Runs the fly command once for `flight`.
    fn fly(
        &self,
        flight: &Pending,
        reference: &Path,
        log: &Path,
        attempt: u32,
    ) -> CliResult<Attempt> {
        let binary = std::env::current_exe()
            .map_err(|e| CliError::Runtime(format!("this shareguard's path: {e}")))?;
        let stdout = if self.args.json {
            Stdio::from(std::io::stderr())
        } else {
            Stdio::inherit()
        };
        let status = Command::new("sh")
            .arg("-c")
            .arg(&self.args.fly)
            .env("SHAREGUARD_STUDY", &self.args.study)
            .env("SHAREGUARD_ROBOT", &flight.robot)
            .env("SHAREGUARD_PLAN", &flight.plan_id)
            .env("SHAREGUARD_REFERENCE", reference)
            .env("SHAREGUARD_LOG", log)
            .env("SHAREGUARD_TRAJECTORY", &flight.trajectory)
            .env("SHAREGUARD_DURATION_S", flight.duration_s.to_string())
            .env("SHAREGUARD_FADE_S", flight.fade_s.to_string())
            .env(
                "SHAREGUARD_SAMPLE_PERIOD_S",
                flight.sample_period_s.to_string(),
            )
            .env("SHAREGUARD_ATTEMPT", attempt.to_string())
            .env("SHAREGUARD_SEED", flight.seed.to_string())
            .env("SHAREGUARD_BIN", binary)
            .stdin(Stdio::null())
            .stdout(stdout)
            .status()
            .map_err(|e| CliError::Runtime(format!("running --fly through sh: {e}")))?;
        let command = shareguard::text::clip(&self.args.fly, 80);
        match status.code() {
            Some(0) if log.exists() => self.ingest(flight, log, attempt),
            Some(0) => Ok(Attempt::Again(format!(
                "`{command}` exited 0 but wrote no log at {}",
                log.display()
            ))),
            Some(EXIT_BAD_LOG) => Ok(Attempt::Again(format!("`{command}` exited 3 (fly again)"))),
            Some(EXIT_BAD_INPUT) => Err(CliError::Input(format!(
                "--fly `{command}` refused plan `{}` of `{}` (exit 2: its input is wrong); nothing was stored for it",
                flight.plan_id, flight.robot
            ))),
            code => Err(CliError::Runtime(format!(
                "--fly `{command}` failed on plan `{}` of `{}` ({}); nothing was stored for it: `shareguard study run` again resumes",
                flight.plan_id,
                flight.robot,
                code.map_or("killed by a signal".to_string(), |c| format!("exit {c}"))
            ))),
        }
    }

    /// Flies `flight` until its log is stored or the retries are spent; a log a stopped run left
    /// is ingested first.
    fn complete(&mut self, flight: &Pending) -> CliResult<()> {
        let reference = self
            .folder
            .join(format!("{}.reference.csv", flight.plan_id));
        let log = self.folder.join(format!("{}.log.csv", flight.plan_id));
        files::write_atomic(&reference, flight.reference_csv.as_bytes())?;
        let mut reason = String::new();
        if log.exists() {
            match self.ingest(flight, &log, 0)? {
                Attempt::Stored => return Ok(()),
                Attempt::Again(why) => reason = why,
            }
        }
        for attempt in 1..=self.args.retries + 1 {
            if attempt > 1 {
                self.retried += 1;
            }
            match self.fly(flight, &reference, &log, attempt)? {
                Attempt::Stored => {
                    self.flights += 1;
                    return Ok(());
                }
                Attempt::Again(why) => reason = why,
            }
        }
        Err(CliError::BadLog(format!(
            "plan `{}` of `{}`: no accepted log after {} attempt(s); the last: {reason}",
            flight.plan_id,
            flight.robot,
            self.args.retries + 1
        )))
    }
}

pub fn run(args: &RunArgs) -> CliResult<()> {
    let folder = args.out.clone().unwrap_or_else(|| {
        let mut name = args.study.as_os_str().to_owned();
        name.push(".flights");
        PathBuf::from(name)
    });
    files::create_folder(&folder)?;
    let mut runner = Runner {
        args,
        folder,
        options: ReadOptions {
            time_unit: args.time_unit.parse().map_err(CliError::Input)?,
            bridge_gaps: true,
        },
        flights: 0,
        retried: 0,
    };
    let progress = indicatif::ProgressBar::new_spinner();
    if args.json {
        progress.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    loop {
        let opened = Study::open(&args.study).map_err(study_error)?;
        let round = pending(&opened)?;
        if round.is_empty() {
            break;
        }
        let seconds = opened.robot_seconds().map_err(study_error)?;
        let remaining: f64 = round.iter().map(|f| f.duration_s).sum();
        drop(opened);
        for flight in &round {
            let flown: f64 = seconds.values().sum();
            progress.set_message(format!(
                "{} flight(s) flown, {} robot s; this round: {} s more; flying plan `{}` of `{}`",
                runner.flights,
                significant(flown, 4),
                significant(remaining, 4),
                flight.plan_id,
                flight.robot
            ));
            progress.tick();
            runner.complete(flight)?;
        }
    }
    progress.finish_and_clear();
    let status = Study::open(&args.study)
        .and_then(|s| s.status())
        .map_err(study_error)?;
    if args.json {
        println!(
            "{}",
            json!({
                "flights": runner.flights,
                "retries": runner.retried,
                "robot_seconds": status.robot_seconds,
                "done": true,
            })
        );
    } else {
        let seconds: Vec<String> = status
            .robot_seconds
            .iter()
            .map(|(robot, s)| format!("{robot} {} s", significant(*s, 4)))
            .collect();
        println!(
            "{}: every axis has finished after {} flight(s) in this run ({} flown again); robot seconds: {}; see `shareguard study status`",
            args.study.display(),
            runner.flights,
            runner.retried,
            seconds.join(", ")
        );
    }
    Ok(())
}
