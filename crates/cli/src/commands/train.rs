//! `shareguard train ROBOT`: fly the robot's baseline on the random excitation, train its inverse
//! module (one MLP per axis) and write the module file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use serde_json::json;
use shareguard::limits::MAX_SIGNAL_SECONDS;
use shareguard_inverse::{
    dataset, module_file, train_module, InverseError, InverseModule, TrainingPlan,
};
use shareguard_reproduce::module_json;

use crate::commands::fly::{flight_error, robot_spec};
use crate::error::{input, CliError, CliResult};
use crate::format::significant;

#[derive(clap::Args)]
pub struct TrainArgs {
    /// The robot: t (Crazyflie 2.0 target), s1 … s5.
    pub robot: String,
    /// Seconds of baseline flight in the training data.
    #[arg(long, default_value_t = 400.0)]
    pub seconds: f64,
    /// The module file to write (default: module_ROBOT.safetensors).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Seed of the excitation, the measurement noise, the initial weights and the batches.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A reduced network and fewer epochs (for tests).
    #[arg(long)]
    pub quick: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Library errors: flights refused or diverged keep their kind; the rest is a run-time failure.
pub fn inverse_error(e: InverseError) -> CliError {
    match e {
        InverseError::Flight(f) => flight_error(f),
        InverseError::Config(m) => CliError::Input(m),
        other => CliError::Runtime(other.to_string()),
    }
}

/// Writes a module file, naming the path on failure.
pub fn write_module(path: &Path, module: &InverseModule) -> CliResult<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::files::create_folder(dir)?;
    }
    crate::files::write_atomic(path, &module_file::to_bytes(module))
}

pub fn run(args: &TrainArgs) -> CliResult<()> {
    let spec = robot_spec(&args.robot)?;
    if !(args.seconds.is_finite() && (20.0..=MAX_SIGNAL_SECONDS).contains(&args.seconds)) {
        return input(format!(
            "--seconds {}: give between 20 and {MAX_SIGNAL_SECONDS} s of training flight",
            significant(args.seconds, 6)
        ));
    }
    let mut plan = if args.quick {
        TrainingPlan::quick()
    } else {
        TrainingPlan::default()
    };
    plan.excitation.seconds = args.seconds;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("module_{}.safetensors", spec.name)));
    if out.is_dir() {
        return input(format!(
            "--out {}: is a folder; give the module file's name",
            out.display()
        ));
    }
    let start = Instant::now();
    let progress = indicatif::ProgressBar::new(4);
    progress.set_style(
        indicatif::ProgressStyle::with_template("train {bar:30} {pos}/{len} {msg}")
            .expect("template"),
    );
    progress.set_message(format!("flying {} s of baseline", args.seconds));
    let data = dataset::collect(&spec, &plan.excitation, args.seed).map_err(inverse_error)?;
    progress.inc(1);
    progress.set_message("training x, y, z");
    let module = train_module(&spec, &data, &plan, args.seed, &|_| progress.inc(1))
        .map_err(inverse_error)?;
    progress.finish_and_clear();
    write_module(&out, &module)?;
    let seconds = start.elapsed().as_secs_f64();
    if args.json {
        let mut v = module_json(&module);
        v["file"] = json!(out.display().to_string());
        v["wall_s"] = json!(seconds);
        println!("{}", serde_json::to_string_pretty(&v).context("JSON")?);
        return Ok(());
    }
    let h = &module.header;
    let mut text = format!(
        "trained the inverse module of {} ({}) on {} s of baseline flight (seed {}) in {} s\n  window: {} past and {} future samples every {} s; MLP {}-{}-{}-1 (tanh) with a linear skip path\n",
        h.robot,
        h.description,
        significant(h.training_seconds, 4),
        h.seed,
        significant(seconds, 3),
        h.window.past,
        h.window.future,
        significant(h.sample_period_s(), 3),
        h.window.inputs(),
        h.hidden,
        h.hidden
    );
    for a in &module.axes {
        let _ = writeln!(
            text,
            "  {}: validation RMS error of y_r − y_d {} mm (training {} mm), best epoch {} of {}",
            a.axis.name(),
            significant(1e3 * a.validation_rmse_m, 3),
            significant(1e3 * a.train_rmse_m, 3),
            a.best_epoch,
            a.epochs
        );
    }
    let _ = writeln!(text, "  wrote {}", out.display());
    print!("{text}");
    Ok(())
}
