//! `shareguard certify`: Algorithm 1 on simulated robots (the file's systems plus measurement
//! noise), then a certificate per desired trajectory and source.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use shareguard::certify::{
    certify_simulated, CertifyError, DriverError, SimulatedCertification, SimulatedFleet,
    SimulationError,
};
use shareguard::estimator::{Design, Estimator, EstimatorConfig, EstimatorError, EstimatorOptions};
use shareguard::experiment::DurationPolicy;
use shareguard::multisine::ResponseCheckError;
use shareguard::names::check_name;
use shareguard::robot::RobotError;
use shareguard::settings::{number, MAX_RUN_SAMPLES, MAX_SOURCES};
use shareguard::soundness::Verdict;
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

/// The estimator's configuration from `[certify]`, every key checked before any work
/// ([`EstimatorOptions::config`]).
fn estimator_config(spec: &CertifySpec, path: &str) -> CliResult<EstimatorConfig> {
    let [low, high] = spec.band[..] else {
        return input(format!(
            "{path}: [certify] band = [{}]: give exactly two numbers [ω_min, ω_max] in rad/s, e.g. band = [0.1, 20.0]",
            spec.band.iter().map(|&v| number(v)).collect::<Vec<_>>().join(", ")
        ));
    };
    let options = EstimatorOptions {
        kernel: spec.kernel,
        input: spec.input,
        relative_tolerance: spec.relative_tolerance,
        consecutive: spec.consecutive,
        min_iterations: spec.min_iterations,
        max_iterations: spec.max_iterations,
        min_settle: spec.min_settle,
        settle_periods: spec.settle_periods,
        periods: spec.periods,
        min_window: spec.min_window,
        sample_period: spec.sample_period,
        grid_points: spec.grid_points,
        design: spec.design,
    };
    options
        .config((low, high), spec.amplitude, spec.seed, spec.noise_std)
        .map_err(|e| CliError::Input(format!("{path}: [certify] {e}")))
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
        return Err(CliError::NotConverged(format!(
            "{}: Algorithm 1 did not converge in {} iterations ([certify] max_iterations), so no certificate is given: lower noise_std (now {}), raise amplitude or max_iterations",
            file.path,
            e.iterations(),
            number(spec.noise_std)
        )));
    }
    Ok(())
}

/// What a [`ResponseCheckError`] saw, in a single-output certify's words (no axis index).
fn response_content(error: &ResponseCheckError) -> String {
    match error {
        ResponseCheckError::Harmonic { omega, percent, .. } => format!(
            "at {} rad/s has {percent:.3} % of its fundamental at 2ω and 3ω (at most 5 %)",
            significant(*omega, 5)
        ),
        ResponseCheckError::Intermodulation { percent, .. } => format!(
            "has {percent:.3} % of its fundamentals at the sums and differences of its frequencies (at most 5 %)"
        ),
        ResponseCheckError::CrossAxis { percent, .. } => {
            format!("has {percent:.3} % of its content at another axis' frequencies (at most 5 %)")
        }
    }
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
        DriverError::Response { robot, error } => CliError::Input(format!(
            "{path}: [systems.{robot}]: the multi-frequency flight's fit {}. The simulated robots are linear, so that content is the settle's transient, not a nonlinearity: raise [certify] min_settle (the settle time before each fit window, now {} s) and run again",
            response_content(&error),
            number(spec.min_settle.unwrap_or(DurationPolicy::default().min_settle_s))
        )),
        DriverError::OutputLength { .. } | DriverError::SourceCount { .. } => {
            CliError::Runtime(format!("{path}: Algorithm 1: {error}"))
        }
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

fn certify(
    spec: &CertifySpec,
    checked: &Checked,
    file: &SystemsFile,
) -> CliResult<SimulatedCertification> {
    let path = &file.path;
    let config = checked.config.clone();
    let sample_period = config.duration.sample_period_s;
    let max_iterations = config.convergence.max_iterations;
    let estimator = Estimator::new(config, checked.sources.len())
        .map_err(|e| CliError::Input(format!("{path}: [certify]: {e}")))?;
    let fleet = SimulatedFleet {
        target: (&spec.target, &checked.target),
        sources: spec
            .sources
            .iter()
            .map(String::as_str)
            .zip(&checked.sources)
            .collect(),
        noise_std: spec.noise_std,
        seed: spec.seed,
    };
    let progress = indicatif::ProgressBar::new(max_iterations as u64);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("Algorithm 1 {bar:30} {pos}/{len} iterations {msg}")
    {
        progress.set_style(style);
    }
    let result = certify_simulated(estimator, &fleet, &file.trajectories, &mut |e| {
        progress.set_position(e.iterations() as u64);
        let last = e
            .observations()
            .last()
            .map(|o| o.plan.omega_rad_s)
            .unwrap_or(0.0);
        progress.set_message(format!("(last ω = {last:.3} rad/s)"));
    });
    progress.finish_and_clear();
    result.map_err(|e| simulation_error(e, spec, path, sample_period))
}

/// A simulated run's failure as the file's key or entry.
fn simulation_error(
    error: SimulationError,
    spec: &CertifySpec,
    path: &str,
    sample_period: f64,
) -> CliError {
    let at_entry = |entry: usize| {
        format!(
            "{path}: [[trajectories]] entry {entry} at [certify] sample_period = {} s",
            number(sample_period)
        )
    };
    match error {
        SimulationError::Driver(e) => driver_error(e, spec, path),
        SimulationError::Estimate(e) => CliError::Runtime(format!("{path}: [certify] {e}")),
        SimulationError::Trajectory { entry, error } => {
            CliError::Input(format!("{}: {error}", at_entry(entry)))
        }
        SimulationError::Norms {
            entry,
            desired,
            baseline,
        } => CliError::Input(format!(
            "{path}: [[trajectories]] entry {entry}: flown on [systems.{}] its norms are not finite (‖y_d‖₂ = {desired}, ‖e_t,b‖₂ = {baseline}): lower its amplitudes",
            spec.target
        )),
        SimulationError::Certificate { entry, error } => match error {
            CertifyError::NotFinite { .. } | CertifyError::NoEstimate => {
                CliError::Runtime(format!("{path}: [certify] {error}"))
            }
            CertifyError::Spectrum(e) => CliError::Input(format!(
                "{path}: [[trajectories]] entry {entry}: {e}: lower [certify] band's ω_max or sample_period"
            )),
            CertifyError::Trajectory(e) => CliError::Input(format!("{}: {e}", at_entry(entry))),
            other => CliError::Input(format!("{path}: [[trajectories]] entry {entry}, {other}")),
        },
    }
}

fn json_report(spec: &CertifySpec, path: &str, run: &SimulatedCertification) -> Value {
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
                "certified_e_hat": run.estimator.certified_e_hat(n),
                "read_low_rad_s": run.estimator.read_low(n),
                "transient_gross_rad_s": run.estimator.transient_gross(n),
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
        "certificates": run.certificates,
        "measured_from_rad_s": measured_from(&run.estimator),
        "unsettled": unsettled(spec, &run.estimator)
            .iter()
            .map(|(flight, sources)| json!({ "flight": flight, "sources": sources }))
            .collect::<Vec<_>>(),
    });
    if !converged {
        report["not_certified_because"] = json!(format!(
            "Algorithm 1 did not converge in {} iterations: no certificate is given",
            run.estimator.iterations()
        ));
    }
    report
}

/// Where the multi-frequency design's measurements start when W starts lower than its longest
/// window reaches (`Estimator::coverage_band`), rad/s; `None` when they cover W.
fn measured_from(e: &Estimator) -> Option<f64> {
    let (from, _) = e.coverage_band();
    (e.config().design == Design::Multisine && from > e.config().band.0).then_some(from)
}

/// The flights (numbered from 1) whose pairs still carried a transient the settle time did not
/// outlast, with those pairs' sources (`Estimator::unsettled_sources`).
fn unsettled<'a>(spec: &'a CertifySpec, estimator: &Estimator) -> Vec<(usize, Vec<&'a str>)> {
    estimator
        .unsettled_sources()
        .into_iter()
        .enumerate()
        .filter(|(_, sources)| !sources.is_empty())
        .map(|(k, sources)| {
            let names = sources.iter().map(|&n| spec.sources[n].as_str()).collect();
            (k + 1, names)
        })
        .collect()
}

fn text_report(spec: &CertifySpec, path: &str, run: &SimulatedCertification) -> String {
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
        e.config().design.name(),
        if e.converged() { "converged" } else { "NOT converged" },
        e.iterations(),
        match e.config().design {
            Design::Paper => "experiments",
            Design::Multisine => "flights",
        },
        run.target_seconds,
        run.source_seconds.first().copied().unwrap_or(0.0)
    );
    let moved = unsettled(spec, e);
    if !moved.is_empty() {
        let listed: Vec<String> = moved
            .iter()
            .flat_map(|(flight, sources)| {
                sources
                    .iter()
                    .map(move |source| format!("`{source}` (flight {flight})"))
            })
            .collect();
        let _ = writeln!(
            out,
            "note: the {} s settle time did not bring a transient below the noise in the target's pair with {}; a longer `min_settle` removes it",
            number(e.config().flight.settle_s),
            listed.join(", ")
        );
    }
    if let Some(from) = measured_from(e) {
        let _ = writeln!(
            out,
            "note: W starts at {} rad/s, below what the multi-frequency design's longest window measures: Ê* and every certificate rest on measurements from {} rad/s up (`design = \"paper\"` measures down to ω_min)",
            number(e.config().band.0),
            number(from)
        );
    }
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
    let raised: Vec<String> = spec
        .sources
        .iter()
        .zip(e.estimates())
        .enumerate()
        .filter_map(|(n, (name, estimate))| {
            let (estimate, certified) = (estimate?.e_hat, e.certified_e_hat(n)?);
            (certified > estimate).then(|| format!("`{name}` {}", significant(certified, 5)))
        })
        .collect();
    if !raised.is_empty() {
        let _ = writeln!(
            out,
            "note: the certificates take Ê* = {}: a sample the settle's transient read low counts at its corrected value (`certified_e_hat` in --json)",
            raised.join(", ")
        );
    }
    // One certificate per source with an estimate, trajectory after trajectory.
    let per_trajectory = run.certificates.len() / run.baselines.len().max(1);
    for (i, b) in run.baselines.iter().enumerate() {
        let baseline = b.baseline_error;
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "trajectory `{}`: ‖y_d‖₂ = {}, baseline ‖e_t,b‖₂ = {} (flown on the target without measurement noise)",
            b.trajectory,
            significant(b.desired_norm, 5),
            significant(baseline, 5)
        );
        for c in run
            .certificates
            .iter()
            .skip(i * per_trajectory)
            .take(per_trajectory)
        {
            let certified = &c.certified;
            let verdict = match certified.verdict {
                Verdict::NotCertified if !certified.converged => NOT_CONVERGED_VERDICT.to_string(),
                Verdict::NotCertified => certified.verdict.to_string(),
                verdict => format!(
                    "{verdict} (margin {})",
                    significant(baseline - certified.bound, 4)
                ),
            };
            let _ = writeln!(
                out,
                "  {:<18} bound {:<10} ({}; the paper's Ê*‖y_d‖₂ = {}) {verdict}: {}",
                c.source,
                significant(certified.bound, 5),
                certified.kind.name(),
                significant(c.bound, 5),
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
    run: &SimulatedCertification,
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
