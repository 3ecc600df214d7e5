//! `shareguard analyze`: exact analysis of known baseline models.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use shareguard::analysis::{Direction, NormOutcome};
use shareguard::example1::{example1, time_constant};
use shareguard::limits::{MAX_FREQUENCY_RAD_S, MIN_FREQUENCY_RAD_S, MIN_SAMPLE_PERIOD_S};
use shareguard::settings::number;
use shareguard::{analyze_pair, PairAnalysis, PairOptions, SumOfSinusoids, Trajectory};
use shareguard_lti::nu_gap::{chordal_distance, decompose_error};
use shareguard_lti::{
    log_space, ErrorSystem, FrequencyResponse, NormOptions, TransferFunction, MAX_PADE_ORDER,
};

use crate::config::SystemsFile;
use crate::error::{input, CliError, CliResult};
use crate::format::{peak, roots, significant};
use crate::report::plots::{write_svg, Chart, Scale, Series};

#[derive(clap::Args)]
pub struct AnalyzeArgs {
    /// TOML file with `[systems.NAME]` tables (num, den, optional delay in s).
    pub file: PathBuf,
    /// The target system (whose tracking is to be improved).
    #[arg(long)]
    pub target: Option<String>,
    /// A source system (whose inverse module would be transferred); repeat for several.
    /// Default: every other system in the file.
    #[arg(long = "source", value_name = "NAME")]
    pub sources: Vec<String>,
    /// Frequency band W for the exact-delay supremum of |E(jω)|, rad/s, as LO:HI.
    #[arg(long, value_name = "LO:HI")]
    pub band: Option<String>,
    /// Padé order (1–10) of net delays in the Hamiltonian norm and the ν-gap. Default 3.
    #[arg(long)]
    pub pade_order: Option<usize>,
    /// A desired trajectory, e.g. "0.25*sin(1.087*t) + 0.1*cos(3*t)" (adds to the file's).
    #[arg(long)]
    pub trajectory: Option<String>,
    /// Duration of --trajectory, seconds, in (0, 3600]. Default 20; only with --trajectory.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sample period of the trajectory simulations, seconds (at least 1e-6, shorter than every
    /// trajectory, at most 2e6 samples each). Default 0.001.
    #[arg(long)]
    pub sample_period: Option<f64>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write SVG plots (|E| both ways, chordal distance, decomposition) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// W = [LO, HI]: LO = 0 or MIN_FREQUENCY_RAD_S ≤ LO, LO < HI ≤ MAX_FREQUENCY_RAD_S.
fn valid_band(low: f64, high: f64) -> bool {
    low.is_finite()
        && high.is_finite()
        && (low == 0.0 || low >= MIN_FREQUENCY_RAD_S)
        && low < high
        && high <= MAX_FREQUENCY_RAD_S
}

fn band_range() -> String {
    format!("0 or {MIN_FREQUENCY_RAD_S:e} ≤ LO < HI ≤ {MAX_FREQUENCY_RAD_S:e} rad/s")
}

/// `LO:HI` in rad/s.
fn parse_band(text: &str) -> CliResult<(f64, f64)> {
    let parsed = text
        .split_once(':')
        .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((low, high)) if valid_band(low, high) => Ok((low, high)),
        _ => input(format!(
            "--band {text}: give LO:HI in rad/s with {}, e.g. --band 0.1:20",
            band_range()
        )),
    }
}

/// The settings of one run, after the command line and the file's `[analyze]` table.
struct Settings {
    target: String,
    sources: Vec<String>,
    options: PairOptions,
    trajectories: Vec<Trajectory>,
}

/// Where a setting came from, for messages: a flag, or the file's key.
fn origin(file: &SystemsFile, from_flag: bool, flag: &str, key: &str) -> String {
    if from_flag {
        flag.to_string()
    } else {
        format!("{}: [analyze] {key}", file.path)
    }
}

fn settings(args: &AnalyzeArgs, file: &SystemsFile) -> CliResult<Settings> {
    let defaults = &file.analyze;
    let Some(target) = args.target.clone().or(defaults.target.clone()) else {
        return input(format!(
            "{}: no target: give --target NAME (systems: {})",
            file.path,
            file.systems.keys().cloned().collect::<Vec<_>>().join(", ")
        ));
    };
    file.system(&target)?;
    let sources = sources(args, file, &target)?;
    let pade_order = args.pade_order.or(defaults.pade_order).unwrap_or(3);
    if !(1..=MAX_PADE_ORDER).contains(&pade_order) {
        let at = origin(
            file,
            args.pade_order.is_some(),
            "--pade-order",
            "pade_order",
        );
        return input(format!(
            "{at} = {pade_order}: use an order from 1 to {MAX_PADE_ORDER}"
        ));
    }
    let sample_period = args
        .sample_period
        .or(defaults.sample_period)
        .unwrap_or(1e-3);
    Ok(Settings {
        target,
        sources,
        options: PairOptions {
            pade_order,
            norm: NormOptions::default(),
            band: band(args, file)?,
            sample_period,
        },
        trajectories: trajectories(args, file, sample_period)?,
    })
}

/// The sources from `--source`, `[analyze] sources` or every other system: each defined, listed
/// once, and not the target.
fn sources(args: &AnalyzeArgs, file: &SystemsFile, target: &str) -> CliResult<Vec<String>> {
    let from_flags = !args.sources.is_empty();
    let sources: Vec<String> = if from_flags {
        args.sources.clone()
    } else if let Some(sources) = &file.analyze.sources {
        sources.clone()
    } else {
        file.systems
            .keys()
            .filter(|k| *k != target)
            .cloned()
            .collect()
    };
    let at = origin(file, from_flags, "--source", "sources");
    if sources.is_empty() {
        return input(format!(
            "{at}: no source: give --source NAME or add another system"
        ));
    }
    for source in &sources {
        file.system(source)?;
    }
    if sources.iter().any(|s| s == target) {
        return input(format!(
            "{at}: `{target}` is the target: a source's module is analysed on another system; list the other systems"
        ));
    }
    if let Some(twice) = shareguard::names::first_repeated(&sources) {
        return input(format!(
            "{at}: `{twice}` is listed twice: list each source once"
        ));
    }
    Ok(sources)
}

/// W from `--band LO:HI` or `[analyze] band` (exactly two numbers), if given.
fn band(args: &AnalyzeArgs, file: &SystemsFile) -> CliResult<Option<(f64, f64)>> {
    let Some(values) = &file.analyze.band else {
        return args.band.as_deref().map(parse_band).transpose();
    };
    if let Some(text) = &args.band {
        return parse_band(text).map(Some);
    }
    match values.as_slice() {
        &[low, high] if valid_band(low, high) => Ok(Some((low, high))),
        &[low, high] => input(format!(
            "{}: [analyze] band = [{}, {}]: give [LO, HI] in rad/s with {}",
            file.path,
            number(low),
            number(high),
            band_range()
        )),
        other => input(format!(
            "{}: [analyze] band has {} number(s): give exactly two, [LO, HI] in rad/s",
            file.path,
            other.len()
        )),
    }
}

/// The file's trajectories and `--trajectory` (with `--duration`, which needs it), each within
/// the sample limits at `sample_period`.
fn trajectories(
    args: &AnalyzeArgs,
    file: &SystemsFile,
    sample_period: f64,
) -> CliResult<Vec<Trajectory>> {
    let at_period = origin(
        file,
        args.sample_period.is_some(),
        "--sample-period",
        "sample_period",
    );
    if !(sample_period.is_finite() && sample_period >= MIN_SAMPLE_PERIOD_S) {
        return input(format!(
            "{at_period} = {}: give a period of at least {MIN_SAMPLE_PERIOD_S:e} s, e.g. 0.001",
            number(sample_period)
        ));
    }
    let mut trajectories = file.trajectories.clone();
    match (&args.trajectory, args.duration) {
        (Some(path), duration) if path.trim().to_ascii_lowercase().ends_with(".csv") => {
            if let Some(duration) = duration {
                return input(format!(
                    "--duration {}: a trajectory CSV's rows set its length; leave --duration out",
                    number(duration)
                ));
            }
            let path = path.trim();
            let mut axes = crate::files::read_trajectory(std::path::Path::new(path), path)?;
            if axes.len() != 1 {
                let names: Vec<&str> = axes.iter().map(|a| a.axis.as_str()).collect();
                return input(format!(
                    "--trajectory {path}: it has the axes {}; analyze takes one (a file with `t` and one axis column)",
                    names.join(", ")
                ));
            }
            trajectories.push(axes.remove(0).into());
        }
        (Some(expression), duration) => trajectories.push(
            SumOfSinusoids::parse(expression, duration.unwrap_or(DEFAULT_DURATION_S)).map_err(
                |e| {
                    let flag = if matches!(e, shareguard::TrajectoryError::Duration(_)) {
                        "--duration"
                    } else {
                        "--trajectory"
                    };
                    CliError::Input(format!("{flag}: {e}"))
                },
            )?
            .into(),
        ),
        (None, Some(duration)) => {
            return input(format!(
                "--duration {}: only with --trajectory (the file's trajectories carry their own duration)",
                number(duration)
            ))
        }
        (None, None) => {}
    }
    for t in &trajectories {
        t.sample_count(sample_period).map_err(|e| {
            CliError::Input(format!(
                "{at_period} = {}: the {} s trajectory `{}`: {e}",
                number(sample_period),
                number(t.duration_s()),
                shareguard::text::quote(t.name())
            ))
        })?;
    }
    Ok(trajectories)
}

/// Seconds of `--trajectory` when `--duration` is not given.
const DEFAULT_DURATION_S: f64 = 20.0;

pub fn run(args: &AnalyzeArgs) -> CliResult<()> {
    let file = SystemsFile::load(&args.file)?;
    let settings = settings(args, &file)?;
    let target = file.system(&settings.target)?;
    let mut pairs = Vec::new();
    for source_name in &settings.sources {
        let source = file.system(source_name)?;
        if source.is_zero() {
            return input(format!(
                "{}: [systems.{source_name}] is identically zero: a source must have an inverse",
                file.path
            ));
        }
        let analysis = analyze_pair(
            &settings.target,
            target,
            source_name,
            source,
            &settings.trajectories,
            &settings.options,
        )
        .map_err(|e| CliError::Runtime(format!("{source_name} on {}: {e}", settings.target)))?;
        pairs.push((analysis, source));
    }
    if args.json {
        let value = json!({
            "file": file.path,
            "target": settings.target,
            "pade_order": settings.options.pade_order,
            "norm_relative_tolerance": settings.options.norm.relative_tolerance,
            "signal_norm": "sqrt(sum_k x_k^2 * dt)",
            "pairs": pairs.iter().map(|(a, s)| pair_json(a, target, s, &settings)).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&value).expect("JSON"));
    } else {
        print!("{}", text_report(&file.path, &pairs, target, &settings));
    }
    if let Some(dir) = &args.plot {
        for (analysis, source) in &pairs {
            write_plots(dir, analysis, target, source, &settings.options)?;
        }
    }
    let violations: Vec<String> = pairs
        .iter()
        .filter(|(a, _)| !a.forward.theorem1.applies)
        .map(|(a, _)| {
            let reasons: Vec<String> = a
                .forward
                .theorem1
                .reasons
                .iter()
                .map(|r| r.to_string())
                .collect();
            format!("source `{}`: {}", a.source.name, reasons.join("; "))
        })
        .collect();
    if !violations.is_empty() {
        return input(format!(
            "{}: Theorem 1 does not apply on target `{}`: {}",
            file.path,
            settings.target,
            violations.join(" | ")
        ));
    }
    Ok(())
}

fn delay_model(direction: &Direction) -> String {
    match direction.pade_order {
        Some(order) => format!(
            "Padé order {order} of the net delay {} s",
            direction.net_delay_s
        ),
        None => "exact (no net delay)".into(),
    }
}

fn norm_json(direction: &Direction) -> Value {
    let delay = delay_model(direction);
    match &direction.hinf_norm {
        NormOutcome::Finite { norm } => json!({
            "status": "finite",
            "value": norm.value,
            "omega_rad_s": norm.peak.omega_rad_s(),
            "peak": match norm.peak {
                shareguard_lti::PeakFrequency::Zero => "zero",
                shareguard_lti::PeakFrequency::Finite(_) => "finite",
                shareguard_lti::PeakFrequency::Infinite => "infinite",
            },
            "stable": norm.stable,
            "delay_model": delay,
        }),
        NormOutcome::Infinite { reason } => json!({
            "status": "infinite",
            "value": null,
            "omega_rad_s": null,
            "reason": reason,
            "delay_model": delay,
        }),
    }
}

fn theorem_json(direction: &Direction) -> Value {
    json!({
        "applies": direction.theorem1.applies,
        "reasons": direction.theorem1.reasons.iter().map(|r| r.to_string()).collect::<Vec<_>>(),
        "violations": direction.theorem1.reasons,
    })
}

/// Example 1's closed form and simulation, when both systems are unit-gain first-order lags.
fn example1_for(
    target: &TransferFunction,
    source: &TransferFunction,
    settings: &Settings,
) -> Option<Vec<shareguard::example1::Example1>> {
    let (tau_t, tau_s) = (time_constant(target)?, time_constant(source)?);
    let dt = settings.options.sample_period;
    let mut results = Vec::new();
    for t in &settings.trajectories {
        let desired = t.sample(dt).ok()?;
        results.push(example1(tau_t, tau_s, &desired, dt).ok()?);
    }
    if results.is_empty() {
        // The closed form alone, checked on a unit-amplitude 1 rad/s sinusoid over 20 s.
        let probe = SumOfSinusoids::parse("sin(t)", 20.0).ok()?;
        results.push(example1(tau_t, tau_s, &probe.sample(dt).ok()?, dt).ok()?);
    }
    Some(results)
}

fn pair_json(
    a: &PairAnalysis,
    target: &TransferFunction,
    source: &TransferFunction,
    settings: &Settings,
) -> Value {
    let forward = a.forward.hinf_norm.value();
    let reverse = a.reverse.hinf_norm.value();
    json!({
        "source": a.source.name,
        "target_system": a.target,
        "source_system": a.source,
        "theorem1": theorem_json(&a.forward),
        "hinf_norm": norm_json(&a.forward),
        "band_sup": match (&a.band_sup, &a.band_sup_error, settings.options.band) {
            (Some(b), _, _) => json!({
                "value": b.value,
                "omega_rad_s": b.omega_rad_s,
                "band_rad_s": [b.band_low_rad_s, b.band_high_rad_s],
                "delay_model": "exact",
            }),
            (None, Some(reason), Some((low, high))) => json!({
                "value": null,
                "omega_rad_s": null,
                "band_rad_s": [low, high],
                "delay_model": "exact",
                "reason": reason,
            }),
            _ => Value::Null,
        },
        "reverse_theorem1": theorem_json(&a.reverse),
        "reverse_hinf_norm": norm_json(&a.reverse),
        "asymmetry_ratio": asymmetry(forward, reverse),
        "nu_gap": a.nu_gap.as_ref().ok().map(|g| g.value),
        "nu_gap_detail": match &a.nu_gap {
            Ok(g) => json!(g),
            Err(reason) => json!({ "error": reason }),
        },
        "example1": example1_for(target, source, settings),
        "trajectories": a.trajectories.iter().map(|t| json!({
            "expression": t.expression,
            "duration_s": t.duration_s,
            "sample_period_s": t.sample_period_s,
            "desired_norm": t.desired_norm,
            "error_norm": t.error_norm,
            "bound": t.certificate.map(|c| c.bound),
            "baseline_error": t.baseline_error,
            "exact_inverse_error": t.exact_inverse_error,
            "verdict": t.certificate.map(|c| c.verdict),
            "margin": t.certificate.map(|c| c.margin),
            "theorem_applies": t.theorem_applies,
            "unrepresentable": t.unrepresentable,
        })).collect::<Vec<_>>(),
        "warnings": a.warnings,
    })
}

/// ‖E_t,s‖∞ / ‖E_s,t‖∞ when both are finite and the ratio is a finite number.
fn asymmetry(forward: Option<f64>, reverse: Option<f64>) -> Option<f64> {
    match (forward, reverse) {
        (Some(f), Some(r)) if r > 0.0 && (f / r).is_finite() => Some(f / r),
        _ => None,
    }
}

fn describe(
    out: &mut String,
    role: &str,
    summary: &shareguard::SystemSummary,
    g: &TransferFunction,
) {
    let _ = writeln!(out, "{role} `{}`: {g}", summary.name);
    let _ = writeln!(
        out,
        "  poles {}; zeros {}; relative degree {}; {}, {}; delay {} s; DC gain {}",
        roots(&summary.poles),
        roots(&summary.zeros),
        summary.relative_degree,
        if summary.stable { "stable" } else { "UNSTABLE" },
        if summary.minimum_phase {
            "minimum phase"
        } else {
            "NON-MINIMUM-PHASE"
        },
        summary.delay_s,
        summary
            .dc_gain
            .map(|g| significant(g, 6))
            .unwrap_or_else(|| "∞".into()),
    );
}

fn describe_norm(out: &mut String, label: &str, direction: &Direction) {
    match &direction.hinf_norm {
        NormOutcome::Finite { norm } => {
            let _ = writeln!(
                out,
                "  {label} = {} at ω = {}  [{}; {}]",
                significant(norm.value, 10),
                peak(&norm.peak),
                delay_model(direction),
                if norm.stable {
                    "stable, H∞"
                } else {
                    "unstable rational model, L∞"
                },
            );
        }
        NormOutcome::Infinite { reason } => {
            let _ = writeln!(out, "  {label} = ∞: {reason}");
        }
    }
}

fn text_report(
    path: &str,
    pairs: &[(PairAnalysis, &TransferFunction)],
    target: &TransferFunction,
    settings: &Settings,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "shareguard analyze {path}: target `{}`, {} source(s)",
        settings.target,
        pairs.len()
    );
    let _ = writeln!(
        out,
        "‖E‖∞ by the Hamiltonian method (relative tolerance {:e}); signal norms ‖x‖₂ = √(Σ x_k² Δt)",
        settings.options.norm.relative_tolerance
    );
    if let Some((first, _)) = pairs.first() {
        let _ = writeln!(out);
        describe(&mut out, "target", &first.target, target);
    }
    for (a, source) in pairs {
        let (t, s) = (&a.target.name, &a.source.name);
        let _ = writeln!(out);
        describe(&mut out, "source", &a.source, source);
        let _ = writeln!(
            out,
            "  E_{{{t},{s}}} = G_{s}⁻¹ G_{t} − 1 (the module of `{s}` on `{t}`):"
        );
        if a.forward.theorem1.applies {
            let _ = writeln!(out, "  Theorem 1 applies");
        } else {
            for reason in &a.forward.theorem1.reasons {
                let _ = writeln!(out, "  Theorem 1 does NOT apply: {reason}");
            }
        }
        describe_norm(&mut out, "‖E_t,s‖∞", &a.forward);
        for warning in &a.warnings {
            let _ = writeln!(out, "  warning: {warning}");
        }
        if let (Some(reason), Some((low, high))) = (&a.band_sup_error, settings.options.band) {
            let _ = writeln!(
                out,
                "  sup over W = [{low}, {high}] rad/s of |E_t,s(jω)|: none: {reason}"
            );
        }
        if let Some(b) = &a.band_sup {
            let _ = writeln!(
                out,
                "  sup over W = [{}, {}] rad/s of |E_t,s(jω)| = {} at ω = {} rad/s  [exact delay]",
                b.band_low_rad_s,
                b.band_high_rad_s,
                significant(b.value, 10),
                significant(b.omega_rad_s, 6)
            );
        }
        let _ = writeln!(
            out,
            "  reverse, E_{{{s},{t}}} (the module of `{t}` on `{s}`):"
        );
        if !a.reverse.theorem1.applies {
            for reason in &a.reverse.theorem1.reasons {
                let _ = writeln!(out, "  Theorem 1 does not apply in reverse: {reason}");
            }
        }
        describe_norm(&mut out, "‖E_s,t‖∞", &a.reverse);
        if let (Some(f), Some(r)) = (a.forward.hinf_norm.value(), a.reverse.hinf_norm.value()) {
            let Some(ratio) = asymmetry(Some(f), Some(r)) else {
                let _ = if f == r {
                    writeln!(
                        out,
                        "  asymmetry: none, both norms are {} (symmetric)",
                        significant(f, 6)
                    )
                } else {
                    writeln!(
                        out,
                        "  asymmetry: ‖E_t,s‖∞ / ‖E_s,t‖∞ is not a finite number (‖E_t,s‖∞ = {}, ‖E_s,t‖∞ = {})",
                        significant(f, 6),
                        significant(r, 6)
                    )
                };
                continue_after_asymmetry(&mut out, a, target, source, settings);
                continue;
            };
            let direction = if f < r {
                format!("sharing `{s}`'s module with `{t}` is the safer direction")
            } else if f > r {
                format!("sharing `{t}`'s module with `{s}` is the safer direction")
            } else {
                "symmetric".into()
            };
            let _ = writeln!(
                out,
                "  asymmetry: ‖E_t,s‖∞ / ‖E_s,t‖∞ = {} ({direction})",
                significant(ratio, 6)
            );
        }
        continue_after_asymmetry(&mut out, a, target, source, settings);
    }
    out
}

/// The ν-gap, Example 1 and the trajectory checks of one pair.
fn continue_after_asymmetry(
    out: &mut String,
    a: &PairAnalysis,
    target: &TransferFunction,
    source: &TransferFunction,
    settings: &Settings,
) {
    let (t, s) = (&a.target.name, &a.source.name);
    {
        match &a.nu_gap {
            Ok(g) => {
                let at = match g.omega_rad_s {
                    Some(w) => format!(" at ω = {} rad/s", significant(w, 6)),
                    None if g.winding_condition => " as ω → ∞".into(),
                    None => " (winding-number condition fails)".into(),
                };
                let pade = g
                    .pade_order
                    .map(|n| format!(" [delays by Padé order {n}]"))
                    .unwrap_or_default();
                let _ = writeln!(
                    out,
                    "  ν-gap δ_ν({t}, {s}) = {}{at}{pade}",
                    significant(g.value, 8)
                );
            }
            Err(reason) => {
                let _ = writeln!(out, "  ν-gap: {reason}");
            }
        }
        if let Some(results) = example1_for(target, source, settings) {
            let r = &results[0];
            let _ = writeln!(
                out,
                "  Example 1 (first-order pair, τ_t = {} s, τ_s = {} s): ‖e_t,s‖₂/‖e_t,b‖₂ = |τ_s − τ_t|/τ_t = {} for every y_d (simulated {}); positive transfer iff τ_s < 2τ_t: {}",
                r.tau_target_s,
                r.tau_source_s,
                significant(r.closed_form_ratio, 6),
                results.iter().map(|r| significant(r.simulated_ratio, 9)).collect::<Vec<_>>().join(", "),
                if r.closed_form_positive { "yes" } else { "no" },
            );
        }
        for c in &a.trajectories {
            let _ = writeln!(
                out,
                "  trajectory `{}` ({} s, Δt {} s): ‖y_d‖₂ = {}",
                c.expression,
                c.duration_s,
                c.sample_period_s,
                significant(c.desired_norm, 6)
            );
            let exact = c
                .exact_inverse_error
                .map(|e| significant(e, 6))
                .unwrap_or_else(|| {
                    if target.relative_degree() >= source.relative_degree() {
                        "— (not representable)".into()
                    } else {
                        "— (E improper)".into()
                    }
                });
            match c.certificate {
                Some(cert) => {
                    let _ = writeln!(
                        out,
                        "    bound e* = ‖E‖∞‖y_d‖₂ = {}, baseline ‖e_t,b‖₂ = {}, with the exact inverse ‖e_t,s‖₂ = {}",
                        significant(cert.bound, 6),
                        significant(cert.baseline_error, 6),
                        exact
                    );
                    let qualifier = if c.theorem_applies {
                        ""
                    } else {
                        " (but Theorem 1 does not apply: no guarantee)"
                    };
                    let _ = writeln!(
                        out,
                        "    Remark 1: {} (margin {}){qualifier}",
                        cert.verdict,
                        significant(cert.margin, 6)
                    );
                }
                None => {
                    let why = if c.error_norm.is_none() {
                        "‖E‖∞ infinite"
                    } else {
                        "the baseline error is not a finite number"
                    };
                    let _ = writeln!(
                        out,
                        "    no bound ({why}); baseline ‖e_t,b‖₂ = {}",
                        c.baseline_error
                            .map(|b| significant(b, 6))
                            .unwrap_or_else(|| "—".into())
                    );
                }
            }
            for note in &c.unrepresentable {
                let _ = writeln!(out, "    not representable: {note}");
            }
        }
    }
}

/// The frequency range of the plots: the band, or two decades around the systems' dynamics.
fn plot_range(e: &ErrorSystem, options: &PairOptions) -> (f64, f64) {
    if let Some((low, high)) = options.band {
        return (low.max(high * 1e-4), high);
    }
    let w = e.characteristic_frequencies();
    let low = w.iter().copied().fold(f64::INFINITY, f64::min);
    let high = w.iter().copied().fold(0.0, f64::max);
    if low.is_finite() && high > 0.0 {
        (low / 100.0, high * 100.0)
    } else {
        (1e-2, 1e2)
    }
}

fn write_plots(
    dir: &Path,
    a: &PairAnalysis,
    target: &TransferFunction,
    source: &TransferFunction,
    options: &PairOptions,
) -> CliResult<()> {
    crate::files::create_folder(dir)?;
    let (t, s) = (&a.target.name, &a.source.name);
    let forward = ErrorSystem::new(target, source).map_err(|e| CliError::Runtime(e.to_string()))?;
    let reverse = ErrorSystem::new(source, target).map_err(|e| CliError::Runtime(e.to_string()))?;
    let (low, high) = plot_range(&forward, options);
    let grid = log_space(low, high, 600);
    let curve = |label: String, f: &dyn Fn(f64) -> f64| {
        Series::line(label, grid.iter().map(|&w| (w, f(w))).collect())
    };
    let charts = [
        (
            format!("error_{t}_{s}.svg"),
            Chart {
                title: &format!("|E(jω)| both ways: {t} ← {s} and {s} ← {t}"),
                x_label: "ω [rad/s]",
                y_label: "|E(jω)|",
                x_scale: Scale::Log,
                y_scale: Scale::Log,
                series: vec![
                    curve(format!("|E_{t},{s}| ({s}'s module on {t})"), &|w| {
                        forward.magnitude(w)
                    }),
                    curve(format!("|E_{s},{t}| ({t}'s module on {s})"), &|w| {
                        reverse.magnitude(w)
                    }),
                    curve(format!("|G_{t} − 1| ({t}'s baseline)"), &|w| {
                        (target.frequency_response(w) - 1.0).norm()
                    }),
                    curve(format!("|G_{s} − 1| ({s}'s baseline)"), &|w| {
                        (source.frequency_response(w) - 1.0).norm()
                    }),
                ],
            },
        ),
        (
            format!("chordal_{t}_{s}.svg"),
            Chart {
                title: &format!("chordal distance ψ({t}, {s})"),
                x_label: "ω [rad/s]",
                y_label: "ψ",
                x_scale: Scale::Log,
                y_scale: Scale::Linear,
                series: vec![curve(format!("ψ(G_{t}(jω), G_{s}(jω))"), &|w| {
                    chordal_distance(target.frequency_response(w), source.frequency_response(w))
                })],
            },
        ),
        (
            format!("decomposition_{t}_{s}.svg"),
            Chart {
                title: &format!("|E_{t},{s}| = ψ · Ψ (symmetric × asymmetric)"),
                x_label: "ω [rad/s]",
                y_label: "magnitude",
                x_scale: Scale::Log,
                y_scale: Scale::Log,
                series: vec![
                    curve("|E| ".into(), &|w| {
                        decompose_error(target, source, w).error_magnitude
                    }),
                    curve("ψ (symmetric)".into(), &|w| {
                        decompose_error(target, source, w).chordal_distance
                    }),
                    curve("Ψ (asymmetric)".into(), &|w| {
                        decompose_error(target, source, w).asymmetric_factor
                    }),
                ],
            },
        ),
    ];
    for (name, chart) in &charts {
        write_svg(&dir.join(name), chart)?;
    }
    Ok(())
}
