//! `shareguard certify`: Algorithm 1 on simulated robots (the file's systems plus measurement
//! noise), then a certificate per desired trajectory and source.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde_json::{json, Value};
use shareguard::certify::{baseline_error, certificates, run_algorithm1, TrajectoryCertificate};
use shareguard::estimator::{ConvergenceOptions, Estimator, EstimatorConfig, SourceEstimate};
use shareguard::experiment::DurationPolicy;
use shareguard::robot::{LtiRobot, Robot};
use shareguard_lti::{ErrorSystem, FrequencyResponse, TransferFunction};

use crate::config::{CertifySpec, SystemsFile};
use crate::error::{input, CliError, CliResult};
use crate::format::significant;
use crate::report::plots::{write_svg, Chart, Scale, Series};

#[derive(clap::Args)]
pub struct CertifyArgs {
    /// TOML file with `[systems.*]`, a `[certify]` table and optional `[[trajectories]]`.
    pub config: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write an SVG of each source's GP posterior (mean ± 3σ, samples, true |E|) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// The estimator's configuration from `[certify]`, every key checked.
fn estimator_config(spec: &CertifySpec, path: &str) -> CliResult<EstimatorConfig> {
    let at = |key: &str| format!("{path}: [certify] {key}");
    let [low, high] = spec.band;
    if !(low.is_finite() && high.is_finite() && low > 0.0 && low < high) {
        return input(format!(
            "{} = [{low}, {high}]: need 0 < ω_min < ω_max in rad/s, e.g. band = [0.1, 20.0]",
            at("band")
        ));
    }
    if !(spec.noise_std.is_finite() && spec.noise_std >= 0.0) {
        return input(format!(
            "{} = {}: give a standard deviation ≥ 0",
            at("noise_std"),
            spec.noise_std
        ));
    }
    if !(spec.amplitude.is_finite() && spec.amplitude > 0.0) {
        return input(format!(
            "{} = {}: give a positive amplitude",
            at("amplitude"),
            spec.amplitude
        ));
    }
    let defaults = EstimatorConfig::default();
    let mut convergence = ConvergenceOptions::default();
    if let Some(v) = spec.relative_tolerance {
        if !(v.is_finite() && v > 0.0) {
            return input(format!(
                "{} = {v}: give a positive fraction, e.g. 0.005",
                at("relative_tolerance")
            ));
        }
        convergence.relative_tolerance = v;
    }
    for (key, value, target) in [
        (
            "consecutive",
            spec.consecutive,
            &mut convergence.consecutive,
        ),
        (
            "min_iterations",
            spec.min_iterations,
            &mut convergence.min_iterations,
        ),
        (
            "max_iterations",
            spec.max_iterations,
            &mut convergence.max_iterations,
        ),
    ] {
        if let Some(v) = value {
            if v == 0 {
                return input(format!("{} = 0: give at least 1", at(key)));
            }
            *target = v;
        }
    }
    let mut duration = DurationPolicy::default();
    for (key, value, target) in [
        ("min_settle", spec.min_settle, &mut duration.min_settle_s),
        (
            "settle_periods",
            spec.settle_periods,
            &mut duration.settle_periods,
        ),
        ("periods", spec.periods, &mut duration.periods),
        ("min_window", spec.min_window, &mut duration.min_window_s),
        (
            "sample_period",
            spec.sample_period,
            &mut duration.sample_period_s,
        ),
    ] {
        if let Some(v) = value {
            let ok = v.is_finite()
                && (v > 0.0 || (v == 0.0 && key != "periods" && key != "sample_period"));
            if !ok {
                return input(format!(
                    "{} = {v}: give a positive number of seconds or periods",
                    at(key)
                ));
            }
            *target = v;
        }
    }
    if duration.sample_period_s * high > std::f64::consts::PI / 4.0 {
        return input(format!(
            "{} = {} s is too coarse for ω_max = {high} rad/s: keep at least 8 samples per period (≤ {:.4} s)",
            at("sample_period"),
            duration.sample_period_s,
            std::f64::consts::PI / 4.0 / high
        ));
    }
    let grid_points = spec.grid_points.unwrap_or(defaults.grid_points);
    if grid_points < 8 {
        return input(format!(
            "{} = {grid_points}: use at least 8",
            at("grid_points")
        ));
    }
    Ok(EstimatorConfig {
        band: (low, high),
        kernel: spec.kernel.unwrap_or(defaults.kernel),
        transform: spec.input.unwrap_or(defaults.transform),
        convergence,
        duration,
        amplitude: spec.amplitude,
        fit: defaults.fit,
        grid_points,
        seed: spec.seed,
    })
}

/// The seed of robot `index` (0 the target) in a run seeded `seed`.
fn robot_seed(seed: u64, index: u64) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (index + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9)
}

struct Run {
    estimator: Estimator,
    target_seconds: f64,
    source_seconds: Vec<f64>,
    baseline_seconds: f64,
    certificates: Vec<TrajectoryCertificate>,
    baselines: Vec<(String, f64, f64)>,
    truths: Vec<Option<f64>>,
}

pub fn run(args: &CertifyArgs) -> CliResult<()> {
    let file = SystemsFile::load(&args.config)?;
    let Some(spec) = file.certify.clone() else {
        return input(format!(
            "{}: no [certify] table: add one with target, sources, band, noise_std and amplitude",
            file.path
        ));
    };
    let config = estimator_config(&spec, &file.path)?;
    let target_system = file
        .system(&spec.target)
        .map_err(|e| CliError::Input(format!("[certify] target: {}", e.message())))?
        .clone();
    if spec.sources.is_empty() {
        return input(format!(
            "{}: [certify] sources is empty: list at least one system",
            file.path
        ));
    }
    let mut source_systems = Vec::new();
    for name in &spec.sources {
        let system = file
            .system(name)
            .map_err(|e| CliError::Input(format!("[certify] sources: {}", e.message())))?;
        let check = ErrorSystem::new(&target_system, system)
            .map_err(|e| CliError::Input(format!("{}: [systems.{name}]: {e}", file.path)))?
            .theorem1();
        if !check.applies {
            let reasons: Vec<String> = check.reasons.iter().map(|r| r.to_string()).collect();
            return input(format!(
                "{}: [certify] source `{name}` on target `{}`: Theorem 1 does not apply, so no certificate could hold: {}",
                file.path,
                spec.target,
                reasons.join("; ")
            ));
        }
        source_systems.push(system.clone());
    }
    let run = certify(&spec, config, &target_system, &source_systems, &file)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json_report(&spec, &file.path, &run)).expect("JSON")
        );
    } else {
        print!("{}", text_report(&spec, &file.path, &run));
    }
    if let Some(dir) = &args.plot {
        write_plots(dir, &spec, &run, &target_system, &source_systems)?;
    }
    Ok(())
}

fn certify(
    spec: &CertifySpec,
    config: EstimatorConfig,
    target_system: &TransferFunction,
    source_systems: &[TransferFunction],
    file: &SystemsFile,
) -> CliResult<Run> {
    let robot = |name: &str, system: &TransferFunction, index: u64| {
        LtiRobot::new(
            name,
            system.clone(),
            spec.noise_std,
            robot_seed(spec.seed, index),
        )
        .map_err(|e| CliError::Input(format!("{}: {e}", file.path)))
    };
    let mut target = robot(&spec.target, target_system, 0)?;
    let mut sources = Vec::new();
    for (i, (name, system)) in spec.sources.iter().zip(source_systems).enumerate() {
        sources.push(robot(name, system, i as u64 + 1)?);
    }
    let (band_low, band_high) = config.band;
    let sample_period = config.duration.sample_period_s;
    let max_iterations = config.convergence.max_iterations;
    let mut estimator = Estimator::new(config, sources.len())
        .map_err(|e| CliError::Input(format!("{}: [certify]: {e}", file.path)))?;
    let progress = indicatif::ProgressBar::new(max_iterations as u64);
    progress.set_style(
        indicatif::ProgressStyle::with_template(
            "Algorithm 1 {bar:30} {pos}/{len} iterations {msg}",
        )
        .expect("template"),
    );
    {
        let mut refs: Vec<&mut dyn Robot> =
            sources.iter_mut().map(|r| r as &mut dyn Robot).collect();
        run_algorithm1(&mut estimator, &mut target, &mut refs, &mut |e| {
            progress.set_position(e.iterations() as u64);
            let last = e
                .observations()
                .last()
                .map(|o| o.plan.omega_rad_s)
                .unwrap_or(0.0);
            progress.set_message(format!("(last ω = {last:.3} rad/s)"));
        })
        .map_err(|e| CliError::Runtime(format!("Algorithm 1: {e}")))?;
    }
    progress.finish_and_clear();
    let target_seconds = target.seconds_flown();
    let source_seconds: Vec<f64> = sources.iter().map(|s| s.seconds_flown()).collect();
    let estimates = named_estimates(spec, &estimator);
    let mut certificates_all = Vec::new();
    let mut baselines = Vec::new();
    for trajectory in &file.trajectories {
        let (baseline, desired_norm) = baseline_error(&mut target, trajectory, sample_period)
            .map_err(|e| {
                CliError::Input(format!(
                    "{}: trajectory `{}`: {e}",
                    file.path, trajectory.expression
                ))
            })?;
        baselines.push((trajectory.expression.clone(), desired_norm, baseline));
        certificates_all.extend(certificates(trajectory, desired_norm, baseline, &estimates));
    }
    let truths = source_systems
        .iter()
        .map(|s| {
            ErrorSystem::new(target_system, s)
                .and_then(|e| e.band_supremum(band_low, band_high))
                .ok()
                .map(|b| b.value)
        })
        .collect();
    Ok(Run {
        baseline_seconds: target.seconds_flown() - target_seconds,
        estimator,
        target_seconds,
        source_seconds,
        certificates: certificates_all,
        baselines,
        truths,
    })
}

fn named_estimates(spec: &CertifySpec, estimator: &Estimator) -> Vec<(String, SourceEstimate)> {
    spec.sources
        .iter()
        .zip(estimator.estimates())
        .filter_map(|(name, e)| Some((name.clone(), e?)))
        .collect()
}

fn json_report(spec: &CertifySpec, path: &str, run: &Run) -> Value {
    let estimates = run.estimator.estimates();
    let sources: Vec<Value> = spec
        .sources
        .iter()
        .enumerate()
        .map(|(n, name)| {
            let e = estimates[n];
            json!({
                "name": name,
                "e_hat": e.map(|e| e.e_hat),
                "omega_star_rad_s": e.map(|e| e.omega_star_rad_s),
                "mean": e.map(|e| e.mean),
                "sigma": e.map(|e| e.sigma),
                "true_band_sup": run.truths[n],
                "seconds": run.source_seconds[n],
                "hyperparameters": run.estimator.hyperparameters(n),
                "samples": run.estimator.samples(n).iter().map(|(w, f, s)| json!({
                    "omega_rad_s": w, "value": f, "std": s,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "config": path,
        "target": spec.target,
        "band_rad_s": spec.band,
        "noise_std": spec.noise_std,
        "amplitude": spec.amplitude,
        "seed": spec.seed,
        "signal_norm": "sqrt(sum_k x_k^2 * dt)",
        "iterations": run.estimator.iterations(),
        "converged": run.estimator.converged(),
        "target_seconds": run.target_seconds,
        "target_baseline_seconds": run.baseline_seconds,
        "source_seconds": run.source_seconds.iter().sum::<f64>(),
        "sources": sources,
        "certificates": run.certificates.iter().map(|c| json!({
            "trajectory": c.trajectory,
            "source": c.source,
            "desired_norm": c.desired_norm,
            "bound": c.certificate.bound,
            "baseline_error": c.certificate.baseline_error,
            "margin": c.certificate.margin,
            "verdict": c.certificate.verdict,
        })).collect::<Vec<_>>(),
    })
}

fn text_report(spec: &CertifySpec, path: &str, run: &Run) -> String {
    let mut out = String::new();
    let e = &run.estimator;
    let _ = writeln!(
        out,
        "shareguard certify {path}: target `{}`, {} source(s), W = [{}, {}] rad/s, noise std {}, amplitude {}, seed {}",
        spec.target,
        spec.sources.len(),
        spec.band[0],
        spec.band[1],
        spec.noise_std,
        spec.amplitude,
        spec.seed
    );
    let _ = writeln!(
        out,
        "Algorithm 1: {} after {} iterations; target flown {:.1} s (a module of its own needs ~400 s), each source {:.1} s",
        if e.converged() { "converged" } else { "NOT converged" },
        e.iterations(),
        run.target_seconds,
        run.source_seconds.first().copied().unwrap_or(0.0)
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "{:<18} {:>10} {:>12} {:>10} {:>10} {:>8} {:>14} {:>9}",
        "source", "Ê*", "ω* [rad/s]", "μ(ω*)", "σ(ω*)", "samples", "true sup_W|E|", "Ê*/true"
    );
    for (n, (name, estimate)) in spec.sources.iter().zip(e.estimates()).enumerate() {
        let Some(est) = estimate else { continue };
        let truth = run.truths[n];
        let _ = writeln!(
            out,
            "{:<18} {:>10} {:>12} {:>10} {:>10} {:>8} {:>14} {:>9}",
            name,
            significant(est.e_hat, 5),
            significant(est.omega_star_rad_s, 5),
            significant(est.mean, 5),
            significant(est.sigma, 3),
            e.samples(n).len(),
            truth
                .map(|t| significant(t, 5))
                .unwrap_or_else(|| "—".into()),
            truth
                .map(|t| format!("{:.3}", est.e_hat / t))
                .unwrap_or_else(|| "—".into()),
        );
    }
    for (expression, desired_norm, baseline) in &run.baselines {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "trajectory `{expression}`: ‖y_d‖₂ = {}, baseline ‖e_t,b‖₂ = {} (flown on the target)",
            significant(*desired_norm, 5),
            significant(*baseline, 5)
        );
        for c in run
            .certificates
            .iter()
            .filter(|c| &c.trajectory == expression)
        {
            let _ = writeln!(
                out,
                "  {:<18} bound ē = Ê*‖y_d‖₂ = {:<10} {} (margin {})",
                c.source,
                significant(c.certificate.bound, 5),
                c.certificate.verdict,
                significant(c.certificate.margin, 4)
            );
        }
    }
    if run.baselines.is_empty() {
        let _ = writeln!(
            out,
            "\n(no [[trajectories]] in the file: add some for certificates)"
        );
    }
    out
}

fn write_plots(
    dir: &Path,
    spec: &CertifySpec,
    run: &Run,
    target: &TransferFunction,
    sources: &[TransferFunction],
) -> CliResult<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the plot directory {}", dir.display()))?;
    let [low, high] = spec.band;
    let grid: Vec<f64> = (0..400)
        .map(|i| low + (high - low) * i as f64 / 399.0)
        .collect();
    for (n, name) in spec.sources.iter().enumerate() {
        let posterior: Vec<(f64, f64, f64)> = grid
            .iter()
            .filter_map(|&w| run.estimator.posterior(n, w).map(|(m, s)| (w, m, s)))
            .collect();
        let truth = ErrorSystem::new(target, &sources[n]).ok();
        let mut series = vec![
            Series::line(
                "posterior mean μ",
                posterior.iter().map(|p| (p.0, p.1)).collect(),
            ),
            Series::line(
                "μ + 3σ",
                posterior.iter().map(|p| (p.0, p.1 + 3.0 * p.2)).collect(),
            ),
            Series::line(
                "μ − 3σ",
                posterior.iter().map(|p| (p.0, p.1 - 3.0 * p.2)).collect(),
            ),
            Series::points(
                "samples f(ω)",
                run.estimator
                    .samples(n)
                    .iter()
                    .map(|(w, f, _)| (*w, *f))
                    .collect(),
            ),
        ];
        if let Some(e) = truth {
            series.push(Series::line(
                "true |E(jω)|",
                grid.iter().map(|&w| (w, e.magnitude(w))).collect(),
            ));
        }
        let title = format!("GP posterior of |E_{},{}(jω)|", spec.target, name);
        write_svg(
            &dir.join(format!("posterior_{}_{name}.svg", spec.target)),
            &Chart {
                title: &title,
                x_label: "ω [rad/s]",
                y_label: "|G_s⁻¹ G_t − 1|",
                x_scale: Scale::Linear,
                y_scale: Scale::Linear,
                series,
            },
        )?;
    }
    Ok(())
}
