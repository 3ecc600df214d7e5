//! `shareguard study`: Algorithm 1 on real robots, one SQLite file per study. `new` stores the
//! configuration, `next` plans the experiments to fly (and writes their references as CSV),
//! `ingest` takes a flight log back, `status` shows the estimates. Every command rebuilds the
//! estimator from the stored samples.

use std::path::{Path, PathBuf};

use serde_json::json;
use shareguard::csv::columns_text;
use shareguard::estimator::Design;
use shareguard::limits::{checked_sample_count, MAX_SIGNAL_SAMPLES, MIN_SAMPLE_PERIOD_S};
use shareguard::settings::MIN_SAMPLES_PER_PERIOD;
use shareguard::soundness::{check_logged_trajectory, resample, BoundKind, Verdict};
use shareguard_bag::MAX_BAG_BYTES;
use shareguard_study::flight_log::tracking_log;
use shareguard_study::study::DesiredAxis;
use shareguard_study::text::{number, quote};
use shareguard_study::{
    certify_json, next_json, BaselineError, ErrorKind, IngestOutcome, Ingested, LogColumns,
    NextExperiment, NextFlight, ReadOptions, SourceResidual, Study, StudyError, TimeUnit,
    FLIGHT_TEMPLATES,
};

use crate::commands::fly;
use crate::error::{CliError, CliResult};
use crate::files;
use crate::format::significant;

#[derive(clap::Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: StudyCommand,
}

#[derive(clap::Subcommand)]
pub enum StudyCommand {
    /// Create STUDY.db from a configuration (target, sources, axes, band, envelopes).
    New {
        study: PathBuf,
        #[arg(long, value_name = "CONFIG.toml")]
        config: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// The next experiment of every robot that needs one; `--out DIR` writes each reference as CSV.
    Next {
        study: PathBuf,
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Sample rate of the written references, Hz (default: the plan's own).
        #[arg(long, value_name = "HZ")]
        rate: Option<f64>,
        #[arg(long)]
        json: bool,
    },
    /// Fit a flight log of plan ID flown by ROBOT and store it (with the raw log).
    Ingest {
        study: PathBuf,
        #[arg(long)]
        robot: String,
        #[arg(long, value_name = "ID")]
        plan: String,
        log: PathBuf,
        /// Column of the time, s.
        #[arg(long, default_value = "t")]
        time_column: String,
        /// Column of the reference flown (default `reference`); for a flight of the multisine
        /// design a name with `{axis}` in it, one column per axis (default `{axis}_r`, as
        /// `shareguard fly --out` writes).
        #[arg(long)]
        reference_column: Option<String>,
        /// Column of the measured output (default `output`; for a flight `{axis}_a`).
        #[arg(long)]
        output_column: Option<String>,
        /// Unit of the time column (absolute time stamps are rebased to the log's first row).
        #[arg(long, default_value = "s", value_parser = ["s", "ms", "us", "ns"])]
        time_unit: String,
        /// For a ROS 2 bag (LOG.mcap): the topic of the setpoints flown (PoseStamped,
        /// PointStamped, TransformStamped or Odometry), time from the message headers.
        #[arg(long, value_name = "TOPIC", requires = "output_topic")]
        reference_topic: Option<String>,
        /// For a ROS 2 bag: the topic of the measured pose, merged onto the reference's clock.
        #[arg(long, value_name = "TOPIC", requires = "reference_topic")]
        output_topic: Option<String>,
        /// For a ROS 2 bag and a single-axis plan: the position component that carries the
        /// plan's axis (default: the axis' own name).
        #[arg(long, value_parser = ["x", "y", "z"])]
        field: Option<String>,
        #[arg(long)]
        json: bool,
    },
    /// The certificate of every source for a desired trajectory (axes x, y, z as in `fly`).
    Certify {
        study: PathBuf,
        #[command(flatten)]
        desired: fly::DesiredArgs,
        /// A log of the target flying the trajectory on its baseline (columns t, AXIS_d, AXIS_a as
        /// `shareguard fly` writes them): gives ‖e_t,b‖₂ and the verdict.
        #[arg(long, value_name = "LOG.csv")]
        baseline_log: Option<PathBuf>,
        /// SOURCE=LOG.csv, repeatable: a log of the source flying the trajectory through its own
        /// learned module (as `shareguard transfer --out` writes it). That source's bound then
        /// adds the module's residual, Ê*‖y_d‖₂ + (1 + Ê*)‖e_s,s‖₂ per axis (Theorem 1 bounds the
        /// exact inverse only).
        #[arg(long, value_name = "SOURCE=LOG.csv")]
        source_residual: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// Import every sample a source robot has in another study: this study's target then flies
    /// alone at those frequencies first.
    Import {
        study: PathBuf,
        #[arg(long, value_name = "OTHER.db")]
        from: PathBuf,
        #[arg(long)]
        robot: String,
        #[arg(long)]
        json: bool,
    },
    /// The whole study in one command: fly every planned flight with COMMAND, ingest its log,
    /// until every axis has finished (resumes where a stopped run left off).
    Run(crate::commands::study_run::RunArgs),
    /// Samples, estimates, convergence and robot seconds so far.
    Status {
        study: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

/// Exit 1 for a failure of the machine (disk full, I/O, a lock held too long) or of the
/// numerics, 3 for a refused flight log (fly again), 2 for bad input.
pub(crate) fn study_error(error: StudyError) -> CliError {
    match error.kind() {
        ErrorKind::Io | ErrorKind::Numerics => CliError::Runtime(error.to_string()),
        ErrorKind::BadLog => CliError::BadLog(error.to_string()),
        ErrorKind::Input => CliError::Input(error.to_string()),
    }
}

/// What an ingest did, the log's reading and every fitted line: |Ĝ|, phase (deg), standard error,
/// harmonic content.
fn print_ingest(study: &Path, plan: &str, robot: &str, outcome: &IngestOutcome, json: bool) {
    let stored = matches!(outcome.ingested, Ingested::Stored);
    let report = &outcome.report;
    if json {
        println!("{}", outcome.json(plan, robot));
        return;
    }
    if stored {
        println!("{}: stored plan `{plan}` of `{robot}`", study.display());
    } else {
        println!(
            "{}: plan `{plan}` of `{robot}` already holds this log; nothing changed",
            study.display()
        );
    }
    println!(
        "  log: {} s, plan started at {} s, clock {} ppm, {} gap(s) bridged ({} sample(s))",
        number(report.seconds_logged),
        number(report.offset_s),
        number((report.rate - 1.0) * 1e6),
        report.gaps_filled,
        report.samples_filled
    );
    for (a, (axis, samples)) in outcome.axes.iter().enumerate() {
        if let Some(c) = outcome.content.get(a).copied().flatten() {
            println!(
                "  {axis}: intermodulation {} %, cross-axis {} %",
                number(100.0 * c.intermodulation_ratio),
                number(100.0 * c.cross_axis_ratio)
            );
            if c.unsettled {
                println!(
                    "  {axis}: its fit still moves with the window's start: the settle time did not outlast the robot's transient; lengthen it (`[duration] min_settle_s`) for the next flights"
                );
            }
        }
        for s in samples {
            let g = s.response();
            println!(
                "  {axis} at {} rad/s: |G| = {}, phase {}°, standard error {}, harmonics {} %",
                number(s.omega_rad_s),
                number(g.norm()),
                number(g.arg().to_degrees()),
                number(s.standard_error),
                number(100.0 * s.harmonic_ratio)
            );
        }
    }
}

/// A `.mcap` file: a ROS 2 bag.
fn is_bag(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

/// The flight log a ROS 2 bag holds on `(reference, output)` topics, as CSV (`t`, `{axis}_r`,
/// `{axis}_a`: every axis of a multi-frequency study, or the plan's axis read from `field`), and
/// the reference and output columns to read from it.
fn read_bag(
    study: &Study,
    plan: &str,
    path: &Path,
    (reference, output): (&str, &str),
    field: Option<&str>,
) -> CliResult<(String, (String, String))> {
    let bytes = files::read_bytes(path, "ROS 2 bag", MAX_BAG_BYTES)?;
    let bag_error =
        |e: shareguard_bag::BagError| CliError::Input(format!("{}: {e}", path.display()));
    if study.config.design == Design::Multisine {
        if field.is_some() {
            return Err(CliError::Input(
                "--field: a flight of the multi-frequency design carries every axis, each read from its own component".into(),
            ));
        }
        let axes: Vec<&str> = study.config.axes.iter().map(String::as_str).collect();
        let text = shareguard_bag::read_bag(&bytes, reference, output, &axes).map_err(bag_error)?;
        return Ok((text, (FLIGHT_TEMPLATES.0.into(), FLIGHT_TEMPLATES.1.into())));
    }
    let axis = study
        .store()
        .plan(plan)
        .map_err(|e| study_error(e.into()))?
        .map(|p| p.axis)
        .unwrap_or_default();
    let component = field.unwrap_or(&axis);
    if !["x", "y", "z"].contains(&component) {
        return Err(CliError::Input(format!(
            "plan `{}` is on axis `{}`: name the position component that carries it with --field x|y|z",
            quote(plan),
            quote(&axis)
        )));
    }
    let text =
        shareguard_bag::read_bag(&bytes, reference, output, &[component]).map_err(bag_error)?;
    Ok((text, (format!("{component}_r"), format!("{component}_a"))))
}

/// A flight log (CSV).
fn read(path: &Path) -> CliResult<String> {
    files::read_text(path, "log", files::MAX_LOG_BYTES)
}

/// The highest `--rate`, Hz: the shortest sample period any input may set.
pub const MAX_RATE_HZ: f64 = 1.0 / MIN_SAMPLE_PERIOD_S;

/// Checks `--rate` against every experiment before anything is stored or written: at least
/// MIN_SAMPLES_PER_PERIOD samples per period at the plan's ω, at most [`MAX_RATE_HZ`] and
/// MAX_SIGNAL_SAMPLES samples per reference.
fn check_rate(rate: Option<f64>, experiments: &[NextExperiment]) -> CliResult<()> {
    for e in experiments {
        let dt = rate.map_or(e.sample_period_s, |r| 1.0 / r);
        let lowest = MIN_SAMPLES_PER_PERIOD * e.omega_rad_s / (2.0 * std::f64::consts::PI);
        let highest = MAX_RATE_HZ.min((MAX_SIGNAL_SAMPLES - 1) as f64 / e.duration_s);
        let fits = rate.is_none_or(|r| r.is_finite() && r >= lowest && r <= highest);
        if !fits || checked_sample_count(e.duration_s, dt).is_err() {
            return Err(CliError::Input(format!(
                "--rate {}: plan `{}` (ω = {} rad/s, {} s) needs a rate from {} to {} Hz \
                 ({MIN_SAMPLES_PER_PERIOD} samples per period at least; at most {} Hz and {MAX_SIGNAL_SAMPLES} samples per reference)",
                rate.map_or("(the plan's)".into(), |r| significant(r, 4)),
                e.plan_id,
                significant(e.omega_rad_s, 4),
                significant(e.duration_s, 4),
                significant(lowest, 4),
                significant(highest, 4),
                significant(MAX_RATE_HZ, 4)
            )));
        }
    }
    Ok(())
}

pub fn run(args: &StudyArgs) -> CliResult<()> {
    match &args.command {
        StudyCommand::New {
            study,
            config,
            json,
        } => {
            let text = files::read_text(config, "configuration", files::MAX_CONFIG_BYTES)?;
            let created =
                Study::create(study, &config.display().to_string(), &text).map_err(study_error)?;
            if *json {
                println!("{}", created.description().map_err(study_error)?);
                return Ok(());
            }
            println!(
                "created {}: target `{}`, {} source(s), axes {}, W = [{}, {}] rad/s",
                study.display(),
                created.config.target,
                created.config.sources.len(),
                created.config.axes.join(", "),
                significant(created.config.band.0, 6),
                significant(created.config.band.1, 6)
            );
            Ok(())
        }
        StudyCommand::Next {
            study,
            out,
            rate,
            json,
        } => next(study, out.as_ref(), *rate, *json),
        StudyCommand::Ingest {
            study,
            robot,
            plan,
            log,
            time_column,
            reference_column,
            output_column,
            time_unit,
            reference_topic,
            output_topic,
            field,
            json,
        } => {
            let mut opened = Study::open(study).map_err(study_error)?;
            let log_name = log.display().to_string();
            let mut options = ReadOptions {
                time_unit: time_unit.parse().map_err(CliError::Input)?,
                bridge_gaps: true,
            };
            let topics = reference_topic.as_deref().zip(output_topic.as_deref());
            let (content, bag_columns) = match topics {
                Some(topics) => {
                    let (text, columns) = read_bag(&opened, plan, log, topics, field.as_deref())?;
                    options.time_unit = TimeUnit::S;
                    (text, Some(columns))
                }
                None if is_bag(log) => {
                    return Err(CliError::Input(format!(
                        "{log_name}: a ROS 2 bag needs --reference-topic and --output-topic"
                    )))
                }
                None => (read(log)?, None),
            };
            let roles = match &bag_columns {
                Some((reference, output)) => LogColumns {
                    time: "t",
                    reference: Some(reference),
                    output: Some(output),
                },
                None => LogColumns {
                    time: time_column,
                    reference: reference_column.as_deref(),
                    output: output_column.as_deref(),
                },
            };
            let outcome = opened
                .ingest_log(robot, plan, &log_name, &content, &roles, options)
                .map_err(study_error)?;
            print_ingest(study, plan, robot, &outcome, *json);
            Ok(())
        }
        StudyCommand::Status { study, json } => status(study, *json),
        StudyCommand::Run(args) => crate::commands::study_run::run(args),
        StudyCommand::Import {
            study,
            from,
            robot,
            json,
        } => {
            let mut opened = Study::open(study).map_err(study_error)?;
            let added = opened.import(from, robot).map_err(study_error)?;
            if *json {
                println!(
                    "{}",
                    json!({ "robot": robot, "from": from, "imported": added })
                );
            } else {
                println!(
                    "{}: imported {added} sample(s) of `{robot}` from {}",
                    study.display(),
                    from.display()
                );
            }
            Ok(())
        }
        StudyCommand::Certify {
            study,
            desired,
            baseline_log,
            source_residual,
            json,
        } => certify(
            study,
            desired,
            baseline_log.as_deref(),
            source_residual,
            *json,
        ),
    }
}

fn next(study: &Path, out: Option<&PathBuf>, rate: Option<f64>, json: bool) -> CliResult<()> {
    if let Some(rate) = rate {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(CliError::Input(format!(
                "--rate {}: give a positive sample rate in Hz",
                significant(rate, 4)
            )));
        }
    }
    let opened = Study::open(study).map_err(study_error)?;
    if opened.config.design == Design::Multisine {
        return next_flights(study, &opened, out, rate, json);
    }
    // Checked before the plans are stored or a file written: a refused `--rate` changes nothing.
    let experiments = opened.planned().map_err(study_error)?;
    check_rate(rate, &experiments)?;
    opened.store_plans(&experiments).map_err(study_error)?;
    let mut files = Vec::new();
    if let Some(dir) = out {
        files::create_folder(dir)?;
        for e in &experiments {
            let csv = experiment_csv(e, rate.map_or(e.sample_period_s, |r| 1.0 / r))?;
            let path = dir.join(format!("{}.csv", e.plan_id));
            files::write_atomic(&path, csv.as_bytes())?;
            files.push(path.display().to_string());
        }
    }
    if json || experiments.is_empty() {
        print_nothing_or_json(study, &experiments, &files, json);
        return Ok(());
    }
    println!(
        "plan id          robot  axis  ω [rad/s]  amplitude  settle [s]  periods  duration [s]"
    );
    for e in &experiments {
        println!(
            "{:<16} {:<6} {:<5} {:<10} {:<10} {:<11} {:<8} {}",
            e.plan_id,
            e.robot,
            e.axis,
            significant(e.omega_rad_s, 5),
            significant(e.amplitude, 4),
            significant(e.settle_s, 4),
            e.periods,
            significant(e.duration_s, 4)
        );
    }
    println!(
        "fly each reference A sin(ωt) from t = 0 (sampled every {} s){}, then `shareguard study ingest`",
        significant(
            rate.map_or(experiments[0].sample_period_s, |r| 1.0 / r),
            6
        ),
        if out.is_some() { ", written as PLAN_ID.csv" } else { "" }
    );
    Ok(())
}

/// `study next`'s JSON (every planned item with the CSV written for it, and whether the study is
/// done), or its line for a study with nothing left to fly.
fn print_nothing_or_json<T: serde::Serialize>(
    study: &Path,
    planned: &[T],
    files: &[String],
    json: bool,
) {
    if json {
        println!("{}", next_json(planned, files));
    } else {
        println!(
            "{}: nothing to fly: every axis has finished (see `shareguard study status`)",
            study.display()
        );
    }
}

/// `study next` of a multisine study: one flight per robot carrying every axis; `--out DIR`
/// writes each as `PLAN_ID.csv` with `t` and one column per axis (the faded references).
fn next_flights(
    study: &Path,
    opened: &Study,
    out: Option<&PathBuf>,
    rate: Option<f64>,
    json: bool,
) -> CliResult<()> {
    if rate.is_some() {
        return Err(CliError::Input(
            "--rate: a flight of the multisine design is written at its own sample period; leave --rate out".into(),
        ));
    }
    let flights = opened.next_flights().map_err(study_error)?;
    let mut files = Vec::new();
    if let Some(dir) = out {
        files::create_folder(dir)?;
        for f in &flights {
            let csv = flight_csv(opened, f)?;
            let path = dir.join(format!("{}.csv", f.plan_id));
            files::write_atomic(&path, csv.as_bytes())?;
            files.push(path.display().to_string());
        }
    }
    if json || flights.is_empty() {
        print_nothing_or_json(study, &flights, &files, json);
        return Ok(());
    }
    println!("plan id          robot  flight  duration [s]  axes (frequencies, rad/s)");
    for f in &flights {
        let axes: Vec<String> = f
            .axes
            .iter()
            .filter(|a| !a.frequencies_rad_s.is_empty())
            .map(|a| {
                let w: Vec<String> = a
                    .frequencies_rad_s
                    .iter()
                    .map(|w| significant(*w, 4))
                    .collect();
                format!("{}: {}", a.axis, w.join(" "))
            })
            .collect();
        println!(
            "{:<16} {:<6} {:<7} {:<13} {}",
            f.plan_id,
            f.robot,
            f.flight,
            significant(f.duration_s, 4),
            axes.join("; ")
        );
    }
    println!(
        "fly each robot's flight from t = 0 (every axis at once, sampled every {} s{}; or `shareguard fly ROBOT --trajectory` with the JSON's `trajectory` and `--hold 0 --ramp` its `fade_s`), then `shareguard study ingest` its log with every axis' reference and output",
        significant(flights[0].sample_period_s, 6),
        if out.is_some() { ", written as PLAN_ID.csv" } else { "" }
    );
    Ok(())
}

/// The reference of a single-sinusoid experiment as CSV: `t` and the plan's axis, A sin(ωt) every
/// `dt` s (the trajectory CSV `fly` takes).
pub(crate) fn experiment_csv(e: &NextExperiment, dt: f64) -> CliResult<String> {
    let reference = e
        .reference(dt)
        .map_err(|error| CliError::Input(format!("--rate: plan `{}`: {error}", e.plan_id)))?;
    let time = sample_times(reference.len(), dt);
    Ok(columns_text(&["t", &e.axis], &[&time, &reference]))
}

/// A flight's references as CSV: `t` and one column per axis of the study (the faded
/// references, zeros for an axis the flight leaves out).
pub(crate) fn flight_csv(opened: &Study, flight: &NextFlight) -> CliResult<String> {
    let references = opened
        .flight_references(&flight.plan_id)
        .map_err(study_error)?;
    let time = sample_times(references[0].len(), flight.sample_period_s);
    let header: Vec<&str> = std::iter::once("t")
        .chain(opened.config.axes.iter().map(String::as_str))
        .collect();
    let columns: Vec<&[f64]> = std::iter::once(time.as_slice())
        .chain(references.iter().map(Vec::as_slice))
        .collect();
    Ok(columns_text(&header, &columns))
}

/// t_k = k·Δt for `count` samples, s.
fn sample_times(count: usize, dt: f64) -> Vec<f64> {
    (0..count).map(|k| k as f64 * dt).collect()
}

fn status(study: &Path, json: bool) -> CliResult<()> {
    let opened = Study::open_read_only(study).map_err(study_error)?;
    let status = opened.status().map_err(study_error)?;
    if json {
        println!("{}", status.json(&opened.config.sources));
        return Ok(());
    }
    println!(
        "{}: {} stored sample(s), {} imported",
        study.display(),
        status.samples,
        status.imported
    );
    for a in &status.axes {
        println!(
            "axis {}: {} complete iteration(s), {}",
            a.axis,
            a.iterations,
            match (a.converged, a.finished) {
                (true, _) => "converged",
                (false, true) => "stopped, NOT converged",
                (false, false) => "running",
            }
        );
        for (name, e) in opened.config.sources.iter().zip(&a.estimates) {
            match e {
                Some(e) => println!(
                    "  {name:<12} Ê* = {}  at ω* = {} rad/s  (μ {}, σ {})",
                    significant(e.e_hat, 5),
                    significant(e.omega_star_rad_s, 5),
                    significant(e.mean, 5),
                    significant(e.sigma, 3)
                ),
                None => println!("  {name:<12} no estimate yet"),
            }
        }
    }
    let seconds: Vec<String> = status
        .robot_seconds
        .iter()
        .map(|(r, s)| format!("{r} {} s", significant(*s, 4)))
        .collect();
    println!("robot seconds: {}", seconds.join(", "));
    Ok(())
}

fn certify(
    study: &Path,
    trajectory: &fly::DesiredArgs,
    baseline_log: Option<&Path>,
    source_residuals: &[String],
    json: bool,
) -> CliResult<()> {
    let opened = Study::open_read_only(study).map_err(study_error)?;
    let axes = &opened.config.axes;
    const NAMES: [&str; 3] = ["x", "y", "z"];
    let mut indices = Vec::new();
    for axis in axes {
        let index = NAMES.iter().position(|a| a == axis).ok_or_else(|| {
            CliError::Input(format!(
                "{}: axis `{axis}`: `study certify` takes trajectories on axes x, y, z",
                study.display()
            ))
        })?;
        indices.push(index);
    }
    let reference = trajectory.sample()?;
    let dt = reference.sample_period_s;
    // Every axis of the trajectory, the study's and the others: one that moves without an
    // estimate is refused by the soundness rules.
    let trajectory_axes: Vec<DesiredAxis> = NAMES
        .iter()
        .zip(&reference.axes)
        .map(|(name, values)| DesiredAxis::sampled(name, values, dt))
        .collect();
    let desired: Vec<f64> = indices.iter().map(|&i| trajectory_axes[i].norm).collect();
    let no_residuals = std::collections::BTreeMap::new();
    if baseline_log.is_some() || !source_residuals.is_empty() {
        // The axes first: a trajectory the study cannot certify is refused before any log.
        opened
            .certify_trajectory(&trajectory_axes, None, &no_residuals)
            .map_err(study_error)?;
    }
    // Per-axis ‖y_a − y_d‖₂ of a log that must have flown this trajectory, sample by sample,
    // and the seconds it covers.
    let log_errors = |path: &Path, flag: &str| -> CliResult<(Vec<f64>, f64, Vec<Vec<f64>>)> {
        let log = tracking_log(&read(path)?, axes)
            .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
        for ((axis, &i), logged) in axes.iter().zip(&indices).zip(&log.desired) {
            check_logged_trajectory(&log.time, logged, &reference.axes[i], dt).map_err(|e| {
                CliError::Input(format!(
                    "{} ({flag}): column {axis}_d is not the trajectory {}: {e}",
                    path.display(),
                    trajectory.describe()
                ))
            })?;
        }
        let seconds = log.time.len() as f64 * dt;
        // The outputs on the trajectory's grid (the log may have its own rate).
        let outputs = log
            .outputs
            .iter()
            .zip(&indices)
            .map(|(output, &i)| resample(&log.time, output, 0.0, dt, reference.axes[i].len()))
            .collect();
        Ok((log.errors, seconds, outputs))
    };
    // Remark 1 with noise on neither side: the baseline log's noise energy comes off.
    let noise_std = opened.target_noise_std().map_err(study_error)?;
    let baseline = match baseline_log {
        Some(path) => {
            let (errors, seconds, _) = log_errors(path, "--baseline-log")?;
            Some(BaselineError::new(&errors, &noise_std, seconds))
        }
        None => None,
    };
    let mut residuals = std::collections::BTreeMap::new();
    for spec in source_residuals {
        let (source, path) = spec.split_once('=').ok_or_else(|| {
            CliError::Input(format!(
                "--source-residual `{}`: write SOURCE=LOG.csv, e.g. s1=s1_with_module.csv",
                quote(spec)
            ))
        })?;
        let (norms, _, outputs) = log_errors(Path::new(path), "--source-residual")?;
        let residual = SourceResidual {
            norms,
            outputs: Some(outputs),
        };
        if residuals.insert(source.to_string(), residual).is_some() {
            return Err(CliError::Input(format!(
                "--source-residual: source `{}` given twice",
                quote(source)
            )));
        }
    }
    let certificates = opened
        .certify_trajectory(
            &trajectory_axes,
            baseline.map(|b| b.without_noise),
            &residuals,
        )
        .map_err(study_error)?;
    if json {
        let mut out = certify_json(&certificates, baseline, &noise_std);
        trajectory.add_to(&mut out);
        println!("{out}");
        return Ok(());
    }
    println!(
        "{}: trajectory {}, ‖y_d‖₂ per axis {}{}",
        study.display(),
        trajectory.describe(),
        desired
            .iter()
            .zip(axes)
            .map(|(d, a)| format!("{a} {}", significant(*d, 5)))
            .collect::<Vec<_>>()
            .join(", "),
        match baseline {
            Some(b) => format!(
                ", baseline ‖e_t,b‖₂ = {} ({} as logged, less its noise)",
                significant(b.without_noise, 5),
                significant(b.measured, 5)
            ),
            None => ", no baseline log (bounds only)".into(),
        }
    );
    for c in &certificates {
        let verdict = match (&c.certificate, c.certified.verdict) {
            (Some(certificate), Verdict::GuaranteedPositive | Verdict::NotGuaranteed) => format!(
                "{} (margin {})",
                c.certified.verdict,
                significant(certificate.margin, 4)
            ),
            (None, _) => "not certified: give --baseline-log for the verdict".into(),
            (Some(_), verdict) => verdict.to_string(),
        };
        println!(
            "  {:<12} bound e* = {:<10} {verdict}{}{}: {}",
            c.source,
            significant(c.bound, 5),
            match c.certified.kind {
                BoundKind::Residual => "  (with its module's residual)",
                BoundKind::Module => "  (with its module's output on y_d)",
                _ => "",
            },
            if c.converged {
                ""
            } else {
                "  [an axis did NOT converge]"
            },
            c.certified.reasons.join("; ")
        );
    }
    Ok(())
}
