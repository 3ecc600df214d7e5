//! `shareguard certify`: Algorithm 1 on simulated robots (the file's systems plus measurement
//! noise), then a certificate per desired trajectory and source.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use shareguard::certify::{
    baseline_error, certificates, run_design, DriverError, TrajectoryCertificate,
};
use shareguard::estimator::{
    ConvergenceOptions, Design, Estimator, EstimatorConfig, EstimatorError, FlightOptions,
    SourceEstimate,
};
use shareguard::experiment::DurationPolicy;
use shareguard::limits::MAX_SIGNAL_SECONDS;
use shareguard::names::check_name;
use shareguard::robot::{LtiRobot, Robot, RobotError};
use shareguard::settings::{check_noise_std, number, InvalidSetting, MAX_RUN_SAMPLES, MAX_SOURCES};
use shareguard::soundness::{
    self, AxisEstimate, AxisEvidence, CertifiedVerdict, Evidence, Verdict,
};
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

/// `[certify]`'s key for a field of [`EstimatorConfig`] as [`InvalidSetting`] names it: the one
/// place that maps them.
fn certify_key(field: &str) -> &str {
    match field {
        "convergence.relative_tolerance" => "relative_tolerance",
        "convergence.consecutive" => "consecutive",
        "convergence.min_iterations" => "min_iterations",
        "convergence.max_iterations" => "max_iterations",
        "duration.min_settle_s" => "min_settle",
        "duration.settle_periods" => "settle_periods",
        "duration.periods" => "periods",
        "duration.min_window_s" => "min_window",
        "duration.sample_period_s" => "sample_period",
        // The longest experiment, at ω_min: the band's lower end and the duration keys set it.
        "duration" => "band",
        // band, amplitude, grid_points, noise_std: the same name.
        other => other,
    }
}

/// `FILE: [certify] KEY = VALUE: range` for a setting out of its range.
fn setting_error(path: &str, config: &EstimatorConfig, error: InvalidSetting) -> CliError {
    let key = certify_key(error.field);
    if error.field == "duration" {
        let (low, high) = config.band;
        return CliError::Input(format!(
            "{path}: [certify] {key} = [{}, {}]: the longest experiment (settle time plus fit window at ω_min = {} rad/s) would last {:.4e} s, beyond {MAX_SIGNAL_SECONDS} s: raise ω_min or lower min_settle, settle_periods, periods or min_window",
            number(low),
            number(high),
            number(low),
            config.duration.longest_duration_s(low)
        ));
    }
    CliError::Input(format!(
        "{path}: [certify] {key} = {}: {}",
        error.value, error.expected
    ))
}

/// The estimator's configuration from `[certify]`, every key checked by
/// [`EstimatorConfig::validate`] (and the noise against the amplitude) before any work.
fn estimator_config(spec: &CertifySpec, path: &str) -> CliResult<EstimatorConfig> {
    let [low, high] = spec.band[..] else {
        return input(format!(
            "{path}: [certify] band = [{}]: give exactly two numbers [ω_min, ω_max] in rad/s, e.g. band = [0.1, 20.0]",
            spec.band.iter().map(|&v| number(v)).collect::<Vec<_>>().join(", ")
        ));
    };
    let defaults = EstimatorConfig::default();
    let convergence = ConvergenceOptions {
        relative_tolerance: spec
            .relative_tolerance
            .unwrap_or(defaults.convergence.relative_tolerance),
        consecutive: spec.consecutive.unwrap_or(defaults.convergence.consecutive),
        min_iterations: spec
            .min_iterations
            .unwrap_or(defaults.convergence.min_iterations),
        max_iterations: spec
            .max_iterations
            .unwrap_or(defaults.convergence.max_iterations),
    };
    let duration = DurationPolicy {
        min_settle_s: spec.min_settle.unwrap_or(defaults.duration.min_settle_s),
        settle_periods: spec
            .settle_periods
            .unwrap_or(defaults.duration.settle_periods),
        periods: spec.periods.unwrap_or(defaults.duration.periods),
        min_window_s: spec.min_window.unwrap_or(defaults.duration.min_window_s),
        sample_period_s: spec
            .sample_period
            .unwrap_or(defaults.duration.sample_period_s),
    };
    let config = EstimatorConfig {
        band: (low, high),
        kernel: spec.kernel.unwrap_or(defaults.kernel),
        transform: spec.input.unwrap_or(defaults.transform),
        convergence,
        duration,
        amplitude: spec.amplitude,
        fit: defaults.fit,
        grid_points: spec.grid_points.unwrap_or(defaults.grid_points),
        seed: spec.seed,
        design: spec.design.unwrap_or(Design::Multisine),
        flight: FlightOptions {
            settle_s: duration.min_settle_s,
            ..defaults.flight
        },
    };
    config
        .validate()
        .and_then(|()| check_noise_std(spec.noise_std, spec.amplitude))
        .map_err(|e| setting_error(path, &config, e))?;
    Ok(config)
}

/// A name as messages quote it: at most 64 characters.
fn shown(name: &str) -> String {
    match name.char_indices().nth(64) {
        Some((end, _)) => format!("{}…", &name[..end]),
        None => name.to_string(),
    }
}

/// What `[certify]` asks for, checked before any robot flies: the configuration, the systems of
/// the target and of the sources in order.
struct Checked {
    config: EstimatorConfig,
    target: TransferFunction,
    sources: Vec<TransferFunction>,
}

/// Every key of `[certify]` and every flight it implies, within their ranges and the limits:
/// distinct sources other than the target, Theorem 1 applicable, delays shorter than the settle
/// time, every baseline trajectory samplable, the whole run within [`MAX_RUN_SAMPLES`].
fn check(spec: &CertifySpec, file: &SystemsFile, plot: bool) -> CliResult<Checked> {
    let path = &file.path;
    let config = estimator_config(spec, path)?;
    let target = file
        .system(&spec.target)
        .map_err(|e| CliError::Input(format!("[certify] target: {}", e.message())))?
        .clone();
    if spec.sources.is_empty() {
        return input(format!(
            "{path}: [certify] sources is empty: list at least one system"
        ));
    }
    if spec.sources.len() > MAX_SOURCES {
        return input(format!(
            "{path}: [certify] sources lists {} systems: give at most {MAX_SOURCES}",
            spec.sources.len()
        ));
    }
    if spec.sources.contains(&spec.target) {
        return input(format!(
            "{path}: [certify] sources: `{}` is the target: a robot is not its own source, remove it",
            shown(&spec.target)
        ));
    }
    if let Some(twice) = shareguard::names::first_repeated(&spec.sources) {
        return input(format!(
            "{path}: [certify] sources: `{}` is listed twice: list each source once",
            shown(twice)
        ));
    }
    if plot {
        // The plots are named posterior_TARGET_SOURCE.svg.
        for (key, name) in std::iter::once(("target", &spec.target))
            .chain(spec.sources.iter().map(|s| ("sources", s)))
        {
            check_name(name)
                .map_err(|e| CliError::Input(format!("{path}: [certify] {key}: {e}")))?;
        }
    }
    let mut sources = Vec::new();
    for name in &spec.sources {
        let system = file
            .system(name)
            .map_err(|e| CliError::Input(format!("[certify] sources: {}", e.message())))?;
        let check = ErrorSystem::new(&target, system)
            .map_err(|e| CliError::Input(format!("{path}: [systems.{name}]: {e}")))?
            .theorem1();
        if !check.applies {
            let reasons: Vec<String> = check.reasons.iter().map(|r| r.to_string()).collect();
            return input(format!(
                "{path}: [certify] source `{name}` on target `{}`: Theorem 1 does not apply, so no certificate could hold: {}",
                spec.target,
                reasons.join("; ")
            ));
        }
        sources.push(system.clone());
    }
    // The fit window must follow the delay: the shortest settle time is the one at ω_max (one
    // for every flight of the multi-frequency design).
    let settle = match config.design {
        Design::Paper => {
            config
                .duration
                .plan(config.band.1, config.amplitude)
                .settle_s
        }
        Design::Multisine => config.flight.settle_s,
    };
    for (name, system) in
        std::iter::once((&spec.target, &target)).chain(spec.sources.iter().zip(&sources))
    {
        if system.delay() >= settle {
            return input(format!(
                "{path}: [systems.{name}] delay = {} s is not shorter than the settle time of certify's experiments ({} s at ω_max): raise [certify] min_settle above the delay",
                number(system.delay()),
                number(settle)
            ));
        }
    }
    let sample_period = config.duration.sample_period_s;
    let mut baseline_samples = 0.0;
    for (i, trajectory) in file.trajectories.iter().enumerate() {
        let samples = trajectory.sample_count(sample_period).map_err(|e| {
            CliError::Input(format!(
                "{path}: [[trajectories]] entry {} (duration = {} s) at [certify] sample_period = {} s: {e}",
                i + 1,
                number(trajectory.duration_s()),
                number(sample_period)
            ))
        })?;
        baseline_samples += samples as f64;
    }
    let worst = config.worst_case_samples(sources.len()) + baseline_samples;
    if worst > MAX_RUN_SAMPLES {
        return input(format!(
            "{path}: [certify] max_iterations = {}: with {} source(s), experiments up to {:.4e} s and sample_period = {} s the run could fly {worst:.3e} samples, beyond the limit of {MAX_RUN_SAMPLES:e}: lower max_iterations, raise ω_min or sample_period, or list fewer sources or trajectories",
            config.convergence.max_iterations,
            sources.len(),
            config.longest_experiment_s(),
            number(sample_period)
        ));
    }
    Ok(Checked {
        config,
        target,
        sources,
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
    /// The verdict of every certificate, in the same order ([`soundness::certify`]).
    certified: Vec<CertifiedVerdict>,
    baselines: Vec<(String, f64, f64)>,
    truths: Vec<Option<f64>>,
}

/// The verdict of every certificate of a run that did not converge: no guarantee is given.
const NOT_CONVERGED_VERDICT: &str = "not certified (Algorithm 1 did not converge)";

pub fn run(args: &CertifyArgs) -> CliResult<()> {
    let file = SystemsFile::load(&args.config)?;
    let Some(spec) = file.certify.clone() else {
        return input(format!(
            "{}: no [certify] table: add one with target, sources, band, noise_std and amplitude",
            file.path
        ));
    };
    let checked = check(&spec, &file, args.plot.is_some())?;
    let run = certify(&spec, &checked, &file)?;
    if args.json {
        let text = serde_json::to_string_pretty(&json_report(&spec, &file.path, &run))
            .map_err(|e| CliError::Runtime(format!("cannot write the JSON report: {e}")))?;
        println!("{text}");
    } else {
        print!("{}", text_report(&spec, &file.path, &run));
    }
    if let Some(dir) = &args.plot {
        write_plots(dir, &spec, &run, &checked.target, &checked.sources)?;
    }
    let e = &run.estimator;
    if !e.converged() {
        return Err(CliError::Runtime(format!(
            "{}: Algorithm 1 did not converge in {} iterations ([certify] max_iterations), so no certificate is given: lower noise_std (now {}), raise amplitude or max_iterations",
            file.path,
            e.iterations(),
            number(spec.noise_std)
        )));
    }
    Ok(())
}

/// A failure while flying: every robot is one of the file's systems, every source one of
/// `[certify] sources`, so each error names the system or the source, not an index.
fn driver_error(error: DriverError, spec: &CertifySpec, path: &str) -> CliError {
    match error {
        DriverError::Robot(RobotError::Refused { robot, message }) => {
            CliError::Input(format!("{path}: [systems.{robot}]: {message}"))
        }
        DriverError::Robot(RobotError::Simulation { robot, source }) => CliError::Input(format!(
            "{path}: [systems.{robot}]: cannot be simulated: {source}"
        )),
        DriverError::Fit {
            robot,
            omega,
            error,
        } => CliError::Input(format!(
            "{path}: [systems.{robot}]: the experiment at ω = {} rad/s gave no usable response ({error}): check its gain, poles and delay",
            significant(omega, 5)
        )),
        DriverError::Trajectory(e) => CliError::Input(format!("{path}: [[trajectories]]: {e}")),
        DriverError::Flight { robot, error } => CliError::Input(format!(
            "{path}: [systems.{robot}]: the multi-frequency flight gave no usable response ({error})"
        )),
        DriverError::Estimator(e) => {
            let Some(name) = e.source_index().and_then(|i| spec.sources.get(i)) else {
                return CliError::Runtime(format!("{path}: Algorithm 1: {e}"));
            };
            match e {
                EstimatorError::ZeroResponse { omega, .. } => CliError::Input(format!(
                    "{path}: [certify] sources: `{name}` measured a zero response at ω = {} rad/s, which has no inverse: check [systems.{name}]",
                    significant(omega, 5)
                )),
                EstimatorError::NonFiniteObjective { omega, .. } => CliError::Input(format!(
                    "{path}: [certify] sources: `{name}`: |Ĝ_s⁻¹ Ĝ_t − 1| is not finite at ω = {} rad/s: the gains of [systems.{name}] and [systems.{}] are too far apart",
                    significant(omega, 5),
                    spec.target
                )),
                EstimatorError::Gp { error, .. } => CliError::Runtime(format!(
                    "{path}: [certify] source `{name}`: Gaussian process: {error}"
                )),
                other => CliError::Runtime(format!(
                    "{path}: [certify] source `{name}`: Algorithm 1: {other}"
                )),
            }
        }
    }
}

fn certify(spec: &CertifySpec, checked: &Checked, file: &SystemsFile) -> CliResult<Run> {
    let path = &file.path;
    let config = checked.config.clone();
    let robot = |name: &str, system: &TransferFunction, index: u64| {
        LtiRobot::new(
            name,
            system.clone(),
            spec.noise_std,
            robot_seed(spec.seed, index),
        )
        .map_err(|e| CliError::Input(format!("{path}: [certify] noise_std: {e}")))
    };
    let mut target = robot(&spec.target, &checked.target, 0)?;
    let mut sources = Vec::new();
    for (i, (name, system)) in spec.sources.iter().zip(&checked.sources).enumerate() {
        sources.push(robot(name, system, i as u64 + 1)?);
    }
    let (band_low, band_high) = config.band;
    let sample_period = config.duration.sample_period_s;
    let max_iterations = config.convergence.max_iterations;
    let mut estimator = Estimator::new(config, sources.len())
        .map_err(|e| CliError::Input(format!("{path}: [certify]: {e}")))?;
    let progress = indicatif::ProgressBar::new(max_iterations as u64);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("Algorithm 1 {bar:30} {pos}/{len} iterations {msg}")
    {
        progress.set_style(style);
    }
    {
        let mut refs: Vec<&mut dyn Robot> =
            sources.iter_mut().map(|r| r as &mut dyn Robot).collect();
        let result = run_design(&mut estimator, &mut target, &mut refs, &mut |e| {
            progress.set_position(e.iterations() as u64);
            let last = e
                .observations()
                .last()
                .map(|o| o.plan.omega_rad_s)
                .unwrap_or(0.0);
            progress.set_message(format!("(last ω = {last:.3} rad/s)"));
        });
        progress.finish_and_clear();
        result.map_err(|e| driver_error(e, spec, path))?;
    }
    let target_seconds = target.seconds_flown();
    let source_seconds: Vec<f64> = sources.iter().map(|s| s.seconds_flown()).collect();
    let estimates = named_estimates(spec, &estimator);
    for (name, estimate) in &estimates {
        let values = [
            estimate.e_hat,
            estimate.mean,
            estimate.sigma,
            estimate.omega_star_rad_s,
        ];
        if !values.iter().all(|v| v.is_finite()) {
            return Err(CliError::Runtime(format!(
                "{path}: [certify] source `{name}`: the estimate of ‖E‖∞ is not finite (Ê* = {}): no certificate can be given",
                number(estimate.e_hat)
            )));
        }
    }
    let mut certificates_all = Vec::new();
    let mut certified = Vec::new();
    let mut baselines = Vec::new();
    // Remark 1 with measurement noise on neither side: Ê* estimates |E| of the noiseless systems
    // (the noise only widens σ), so the baseline error it is compared with is that of the
    // noiseless target too. A baseline measured in noise would add ~noise_std·√T to it and make
    // a guarantee easier (noise_std = 0.3 on a 20 s trajectory: +1.3 m·√s).
    let mut noiseless = LtiRobot::new(&spec.target, checked.target.clone(), 0.0, 0)
        .map_err(|e| CliError::Input(format!("{path}: [systems.{}]: {e}", spec.target)))?;
    let converged = estimator.converged();
    for (i, trajectory) in file.trajectories.iter().enumerate() {
        let entry = i + 1;
        let (baseline, desired_norm) = baseline_error(&mut noiseless, trajectory, sample_period)
            .map_err(|e| match e {
                DriverError::Trajectory(e) => CliError::Input(format!(
                    "{path}: [[trajectories]] entry {entry} at [certify] sample_period = {} s: {e}",
                    number(sample_period)
                )),
                other => driver_error(other, spec, path),
            })?;
        if !(baseline.is_finite() && desired_norm.is_finite()) {
            return input(format!(
                "{path}: [[trajectories]] entry {entry}: flown on [systems.{}] its norms are not finite (‖y_d‖₂ = {}, ‖e_t,b‖₂ = {}): lower its amplitudes",
                spec.target,
                number(desired_norm),
                number(baseline)
            ));
        }
        baselines.push((trajectory.name().to_string(), desired_norm, baseline));
        // Rule 5: the share of y_d (as flown, the same samples) outside W.
        let flown = trajectory.sample(sample_period).map_err(|e| {
            CliError::Input(format!(
                "{path}: [[trajectories]] entry {entry} at [certify] sample_period = {} s: {e}",
                number(sample_period)
            ))
        })?;
        let spectrum_error = |e: soundness::Refusal| {
            CliError::Input(format!(
                "{path}: [[trajectories]] entry {entry}: {e}: lower [certify] band's ω_max or sample_period"
            ))
        };
        // y_d's spectrum once; each source's U is applied to it.
        let desired_spectrum =
            soundness::band_spectrum("y", &flown, sample_period, (band_low, band_high))
                .map_err(spectrum_error)?;
        for (name, estimate) in &estimates {
            let n = spec.sources.iter().position(|s| s == name).unwrap_or(0);
            let spectrum = soundness::spectrum_against("y", &desired_spectrum, |omega| {
                estimator.upper_band(n, omega).unwrap_or(estimate.e_hat)
            })
            .map_err(spectrum_error)?;
            let evidence = Evidence {
                axes: vec![AxisEvidence {
                    // The systems are SISO: their one output is y (y_d its desired value).
                    axis: "y".into(),
                    desired_norm,
                    has_content: trajectory.has_content() && desired_norm > 0.0,
                    estimate: Some(AxisEstimate {
                        e_hat: estimate.e_hat,
                        omega_star_rad_s: estimate.omega_star_rad_s,
                        converged,
                    }),
                    band: (band_low, band_high),
                    module: None,
                    spectrum: Some(spectrum),
                }],
                baseline_error: Some(baseline),
            };
            certified.push(soundness::certify(&evidence).map_err(|e| {
                CliError::Input(format!(
                    "{path}: [[trajectories]] entry {entry}, source `{name}`: {e}"
                ))
            })?);
        }
        certificates_all.extend(certificates(trajectory, desired_norm, baseline, &estimates));
    }
    let truths = checked
        .sources
        .iter()
        .map(|s| {
            ErrorSystem::new(&checked.target, s)
                .and_then(|e| e.band_supremum(band_low, band_high))
                .ok()
                .map(|b| b.value)
                .filter(|v| v.is_finite())
        })
        .collect();
    Ok(Run {
        baseline_seconds: noiseless.seconds_flown(),
        estimator,
        target_seconds,
        source_seconds,
        certificates: certificates_all,
        certified,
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
    let converged = run.estimator.converged();
    let mut report = json!({
        "config": path,
        "target": spec.target,
        "band_rad_s": spec.band,
        "noise_std": spec.noise_std,
        "amplitude": spec.amplitude,
        "seed": spec.seed,
        "signal_norm": "sqrt(sum_k x_k^2 * dt)",
        "design": run.estimator.config().design,
        "iterations": run.estimator.iterations(),
        "flights": run.estimator.flights().len(),
        "converged": run.estimator.converged(),
        "target_seconds": run.target_seconds,
        "target_baseline_seconds": run.baseline_seconds,
        "source_seconds": run.source_seconds.iter().sum::<f64>(),
        "sources": sources,
        "baseline_noise_std": 0.0,
        "certificates": run.certificates.iter().zip(&run.certified).map(|(c, certified)| json!({
            "trajectory": c.trajectory,
            "source": c.source,
            "desired_norm": c.desired_norm,
            "bound": c.certificate.bound,
            "baseline_error": c.certificate.baseline_error,
            "margin": c.certificate.margin,
            "verdict": certified.verdict,
            "certified": certified,
        })).collect::<Vec<_>>(),
    });
    if !converged {
        report["not_certified_because"] = json!(format!(
            "Algorithm 1 did not converge in {} iterations: no certificate is given",
            run.estimator.iterations()
        ));
    }
    report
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
        "Algorithm 1 ({} design): {} after {} {}; target flown {:.1} s (a module of its own needs ~400 s), each source {:.1} s",
        match e.config().design {
            Design::Paper => "paper",
            Design::Multisine => "multisine",
        },
        if e.converged() { "converged" } else { "NOT converged" },
        e.iterations(),
        match e.config().design {
            Design::Paper => "experiments",
            Design::Multisine => "flights",
        },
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
    // One certificate per source with an estimate, trajectory after trajectory.
    let per_trajectory = run.certificates.len() / run.baselines.len().max(1);
    for (i, (expression, desired_norm, baseline)) in run.baselines.iter().enumerate() {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "trajectory `{expression}`: ‖y_d‖₂ = {}, baseline ‖e_t,b‖₂ = {} (flown on the target without measurement noise)",
            significant(*desired_norm, 5),
            significant(*baseline, 5)
        );
        for (c, certified) in run
            .certificates
            .iter()
            .zip(&run.certified)
            .skip(i * per_trajectory)
            .take(per_trajectory)
        {
            let verdict = match certified.verdict {
                Verdict::NotCertified if !certified.converged => NOT_CONVERGED_VERDICT.to_string(),
                Verdict::NotCertified => certified.verdict.to_string(),
                verdict => format!(
                    "{verdict} (margin {})",
                    significant(c.certificate.baseline_error - certified.bound, 4)
                ),
            };
            let _ = writeln!(
                out,
                "  {:<18} bound {:<10} ({}; the paper's Ê*‖y_d‖₂ = {}) {verdict}: {}",
                c.source,
                significant(certified.bound, 5),
                certified.kind.name(),
                significant(c.certificate.bound, 5),
                // The verdict is already said: its reasons follow it without repeating it.
                certified
                    .reasons
                    .iter()
                    .map(|r| r.strip_prefix("not certified: ").unwrap_or(r))
                    .collect::<Vec<_>>()
                    .join("; ")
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
    crate::files::create_folder(dir)?;
    let (low, high) = run.estimator.config().band;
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
