//! `shareguard analyze`: exact analysis of known baseline models.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use shareguard::analysis::{Direction, NormOutcome};
use shareguard::analysis_report::{
    asymmetry_ratio, band_is_valid, band_range, check_band, check_pade_order, check_sample_period,
    check_source_names, check_trajectory_samples, delay_model, DEFAULT_PADE_ORDER,
    DEFAULT_SAMPLE_PERIOD_S,
};
use shareguard::settings::number;
use shareguard::{
    analyze_systems, AnalyzeError, AnalyzeField, AnalyzeReport, AnalyzeRequest, PairAnalysis,
    PairOptions, PairReport, SumOfSinusoids, Trajectory,
};
use shareguard_lti::nu_gap::{chordal_distance, decompose_error};
use shareguard_lti::{log_space, ErrorSystem, FrequencyResponse, TransferFunction};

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

/// `LO:HI` in rad/s.
fn parse_band(text: &str) -> CliResult<(f64, f64)> {
    let parsed = text
        .split_once(':')
        .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)));
    match parsed {
        Some((low, high)) if band_is_valid(low, high) => Ok((low, high)),
        _ => input(format!(
            "--band {text}: give LO:HI in rad/s with {}, e.g. --band 0.1:20",
            band_range()
        )),
    }
}

/// Where a setting came from, for messages: a flag, or the file's key.
fn origin(file: &SystemsFile, from_flag: bool, flag: &str, key: &str) -> String {
    if from_flag {
        flag.to_string()
    } else {
        format!("{}: [analyze] {key}", file.path)
    }
}

/// The library's refusal as this command's message: the flag or the file's key, then the
/// library's detail; a failed analysis is a runtime error.
fn analyze_error(args: &AnalyzeArgs, file: &SystemsFile, error: AnalyzeError) -> CliError {
    let Some(field) = error.field() else {
        return CliError::Runtime(error.to_string());
    };
    let (from_flag, flag) = match field {
        AnalyzeField::Sources => (!args.sources.is_empty(), "--source"),
        AnalyzeField::PadeOrder => (args.pade_order.is_some(), "--pade-order"),
        AnalyzeField::Band => (args.band.is_some(), "--band"),
        AnalyzeField::SamplePeriod => (args.sample_period.is_some(), "--sample-period"),
    };
    let at = origin(file, from_flag, flag, field.name());
    CliError::Input(match error {
        AnalyzeError::NoSource => {
            format!("{at}: no source: give --source NAME or add another system")
        }
        AnalyzeError::ZeroSource { name } => format!(
            "{}: [systems.{name}] is identically zero: a source must have an inverse",
            file.path
        ),
        _ => format!("{at}{}", error.detail()),
    })
}

/// The request of one run, after the command line and the file's `[analyze]` table, checked in
/// the order the settings are read (the library checks the whole request again).
fn request(args: &AnalyzeArgs, file: &SystemsFile) -> CliResult<AnalyzeRequest> {
    let refused = |error| analyze_error(args, file, error);
    let defaults = &file.analyze;
    let Some(target_name) = args.target.clone().or(defaults.target.clone()) else {
        return input(format!(
            "{}: no target: give --target NAME (systems: {})",
            file.path,
            file.systems.keys().cloned().collect::<Vec<_>>().join(", ")
        ));
    };
    let target = file.system(&target_name)?.clone();
    let sources = sources(args, file, &target_name)?;
    let pade_order = args
        .pade_order
        .or(defaults.pade_order)
        .unwrap_or(DEFAULT_PADE_ORDER);
    check_pade_order(pade_order).map_err(refused)?;
    let band = band(args, file)?;
    let sample_period = args
        .sample_period
        .or(defaults.sample_period)
        .unwrap_or(DEFAULT_SAMPLE_PERIOD_S);
    check_sample_period(sample_period).map_err(refused)?;
    let trajectories = trajectories(args, file)?;
    check_trajectory_samples(&trajectories, sample_period).map_err(refused)?;
    Ok(AnalyzeRequest {
        file: Some(file.path.clone()),
        target_name,
        target,
        sources,
        trajectories,
        band,
        pade_order,
        sample_period,
    })
}

/// The sources from `--source`, `[analyze] sources` or every other system, each with its model.
fn sources(
    args: &AnalyzeArgs,
    file: &SystemsFile,
    target: &str,
) -> CliResult<Vec<(String, TransferFunction)>> {
    let names: Vec<String> = if !args.sources.is_empty() {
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
    let mut sources = Vec::new();
    for name in &names {
        sources.push((name.clone(), file.system(name)?.clone()));
    }
    check_source_names(target, &names).map_err(|e| analyze_error(args, file, e))?;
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
        &[low, high] => check_band(low, high)
            .map(|()| Some((low, high)))
            .map_err(|e| analyze_error(args, file, e)),
        other => input(format!(
            "{}: [analyze] band has {} number(s): give exactly two, [LO, HI] in rad/s",
            file.path,
            other.len()
        )),
    }
}

/// The file's trajectories and `--trajectory` (with `--duration`, which needs it).
fn trajectories(args: &AnalyzeArgs, file: &SystemsFile) -> CliResult<Vec<Trajectory>> {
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
    Ok(trajectories)
}

/// Seconds of `--trajectory` when `--duration` is not given.
const DEFAULT_DURATION_S: f64 = 20.0;

pub fn run(args: &AnalyzeArgs) -> CliResult<()> {
    let file = SystemsFile::load(&args.file)?;
    let request = request(args, &file)?;
    let report = analyze_systems(&request).map_err(|e| analyze_error(args, &file, e))?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report.to_json()).expect("JSON")
        );
    } else {
        print!("{}", text_report(&file.path, &report));
    }
    if let Some(dir) = &args.plot {
        for pair in &report.pairs {
            write_plots(
                dir,
                &pair.analysis,
                &report.target,
                &pair.source,
                &report.options,
            )?;
        }
    }
    let violations = report.theorem1_violations();
    if !violations.is_empty() {
        return input(format!(
            "{}: Theorem 1 does not apply on target `{}`: {}",
            file.path,
            report.target_name,
            violations.join(" | ")
        ));
    }
    Ok(())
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

fn text_report(path: &str, report: &AnalyzeReport) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "shareguard analyze {path}: target `{}`, {} source(s)",
        report.target_name,
        report.pairs.len()
    );
    let _ = writeln!(
        out,
        "‖E‖∞ by the Hamiltonian method (relative tolerance {:e}); signal norms ‖x‖₂ = √(Σ x_k² Δt)",
        report.options.norm.relative_tolerance
    );
    if let Some(first) = report.pairs.first() {
        let _ = writeln!(out);
        describe(&mut out, "target", &first.analysis.target, &report.target);
    }
    for pair in &report.pairs {
        let _ = writeln!(out);
        forward_text(&mut out, pair, report.options.band);
        reverse_text(&mut out, &pair.analysis);
        nu_gap_text(&mut out, &pair.analysis);
        example1_text(&mut out, pair);
        trajectories_text(&mut out, pair, &report.target);
    }
    out
}

/// The source, Theorem 1, ‖E_t,s‖∞, the warnings and the band supremum of one pair.
fn forward_text(out: &mut String, pair: &PairReport, band: Option<(f64, f64)>) {
    let a = &pair.analysis;
    let (t, s) = (&a.target.name, &a.source.name);
    describe(out, "source", &a.source, &pair.source);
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
    describe_norm(out, "‖E_t,s‖∞", &a.forward);
    for warning in &a.warnings {
        let _ = writeln!(out, "  warning: {warning}");
    }
    if let (Some(reason), Some((low, high))) = (&a.band_sup_error, band) {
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
}

/// The reverse direction E_s,t and the asymmetry of one pair.
fn reverse_text(out: &mut String, a: &PairAnalysis) {
    let (t, s) = (&a.target.name, &a.source.name);
    let _ = writeln!(
        out,
        "  reverse, E_{{{s},{t}}} (the module of `{t}` on `{s}`):"
    );
    if !a.reverse.theorem1.applies {
        for reason in &a.reverse.theorem1.reasons {
            let _ = writeln!(out, "  Theorem 1 does not apply in reverse: {reason}");
        }
    }
    describe_norm(out, "‖E_s,t‖∞", &a.reverse);
    let (Some(f), Some(r)) = (a.forward.hinf_norm.value(), a.reverse.hinf_norm.value()) else {
        return;
    };
    let _ = match asymmetry_ratio(Some(f), Some(r)) {
        Some(ratio) => {
            let direction = if f < r {
                format!("sharing `{s}`'s module with `{t}` is the safer direction")
            } else if f > r {
                format!("sharing `{t}`'s module with `{s}` is the safer direction")
            } else {
                "symmetric".into()
            };
            writeln!(
                out,
                "  asymmetry: ‖E_t,s‖∞ / ‖E_s,t‖∞ = {} ({direction})",
                significant(ratio, 6)
            )
        }
        None if f == r => writeln!(
            out,
            "  asymmetry: none, both norms are {} (symmetric)",
            significant(f, 6)
        ),
        None => writeln!(
            out,
            "  asymmetry: ‖E_t,s‖∞ / ‖E_s,t‖∞ is not a finite number (‖E_t,s‖∞ = {}, ‖E_s,t‖∞ = {})",
            significant(f, 6),
            significant(r, 6)
        ),
    };
}

fn nu_gap_text(out: &mut String, a: &PairAnalysis) {
    let (t, s) = (&a.target.name, &a.source.name);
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
}

fn example1_text(out: &mut String, pair: &PairReport) {
    let Some(results) = &pair.example1 else {
        return;
    };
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

/// ‖y_d‖₂, the bound and Remark 1's verdict on each trajectory of one pair.
fn trajectories_text(out: &mut String, pair: &PairReport, target: &TransferFunction) {
    for c in &pair.analysis.trajectories {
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
                if target.relative_degree() >= pair.source.relative_degree() {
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
