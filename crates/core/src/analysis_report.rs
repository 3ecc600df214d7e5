//! `shareguard analyze` as one library call, the same for every front end (the CLI, Python): the
//! request's settings checked against their documented ranges, every source analysed against the
//! target ([`analyze_pair`]), and the report as the JSON object `analyze --json` prints.
//!
//! Errors name the request field at fault ([`AnalyzeField`]) and say what is valid; a front end
//! puts its own name of the field (a flag, a file key, a keyword argument) before
//! [`AnalyzeError::detail`].

use std::fmt;

use serde_json::{json, Value};
use shareguard_lti::{LtiError, NormOptions, PeakFrequency, TransferFunction, MAX_PADE_ORDER};

use crate::analysis::{analyze_pair, Direction, NormOutcome, PairAnalysis, PairOptions};
use crate::example1::{example1, time_constant, Example1};
use crate::limits::{MAX_FREQUENCY_RAD_S, MIN_FREQUENCY_RAD_S, MIN_SAMPLE_PERIOD_S};
use crate::names::MAX_NAME_LENGTH;
use crate::settings::MAX_RUN_SAMPLES;
use crate::text::{clip, number, quote};
use crate::{SumOfSinusoids, Trajectory, TrajectoryError};

/// Padé order of net delays when a request does not choose one.
pub const DEFAULT_PADE_ORDER: usize = 3;
/// Sample period of the trajectory simulations when a request does not choose one, seconds.
pub const DEFAULT_SAMPLE_PERIOD_S: f64 = 1e-3;
/// The signal norm every ‖x‖₂ of the report uses, as the report states it.
pub const SIGNAL_NORM: &str = "sqrt(sum_k x_k^2 * dt)";

/// What `analyze` is asked: one target, its candidate sources, and the settings of the analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzeRequest {
    /// A label of the input, reported as `"file"` (the CLI passes the TOML file's path; `None`
    /// reports `null`).
    pub file: Option<String>,
    pub target_name: String,
    /// The target's baseline model G_t (whose tracking a transferred module should improve).
    pub target: TransferFunction,
    /// Each source's name and baseline model G_s, in the order of the report.
    pub sources: Vec<(String, TransferFunction)>,
    /// Desired trajectories y_d on which the bound is checked and the errors simulated.
    pub trajectories: Vec<Trajectory>,
    /// W = [ω_min, ω_max] in rad/s for the exact-delay supremum of |E_{t,s}(jω)|, if wanted.
    pub band: Option<(f64, f64)>,
    /// Padé order (1 to [`MAX_PADE_ORDER`]) of net delays in the Hamiltonian norm and the ν-gap.
    pub pade_order: usize,
    /// Δt of the trajectory simulations, seconds.
    pub sample_period: f64,
}

impl AnalyzeRequest {
    /// The request for `sources` against `target` with the default settings: no file label, no
    /// trajectory, no band, Padé order [`DEFAULT_PADE_ORDER`], Δt = [`DEFAULT_SAMPLE_PERIOD_S`].
    pub fn new(
        target_name: impl Into<String>,
        target: TransferFunction,
        sources: Vec<(String, TransferFunction)>,
    ) -> Self {
        Self {
            file: None,
            target_name: target_name.into(),
            target,
            sources,
            trajectories: Vec::new(),
            band: None,
            pade_order: DEFAULT_PADE_ORDER,
            sample_period: DEFAULT_SAMPLE_PERIOD_S,
        }
    }

    /// Every check of the request, in this order: the source names, the Padé order, the band,
    /// the sample period, each trajectory's sample count, and no identically zero source.
    pub fn validate(&self) -> Result<(), AnalyzeError> {
        let names: Vec<&str> = self.sources.iter().map(|(name, _)| name.as_str()).collect();
        check_source_names(&self.target_name, &names)?;
        check_pade_order(self.pade_order)?;
        if let Some((low, high)) = self.band {
            check_band(low, high)?;
        }
        check_sample_period(self.sample_period)?;
        check_trajectory_samples(&self.trajectories, self.sample_period)?;
        check_run_samples(&self.trajectories, self.sample_period, self.sources.len())?;
        match self.sources.iter().find(|(_, system)| system.is_zero()) {
            Some((name, _)) => Err(AnalyzeError::ZeroSource { name: name.clone() }),
            None => Ok(()),
        }
    }

    /// The settings of every pair analysis of this request (the norm at its default tolerance).
    pub fn pair_options(&self) -> PairOptions {
        PairOptions {
            pade_order: self.pade_order,
            norm: NormOptions::default(),
            band: self.band,
            sample_period: self.sample_period,
        }
    }
}

/// The field of an [`AnalyzeRequest`] an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnalyzeField {
    Sources,
    PadeOrder,
    Band,
    SamplePeriod,
}

impl AnalyzeField {
    /// The field's name: `sources`, `pade_order`, `band` or `sample_period` (also the keys of a
    /// systems file's `[analyze]` table).
    pub fn name(self) -> &'static str {
        match self {
            Self::Sources => "sources",
            Self::PadeOrder => "pade_order",
            Self::Band => "band",
            Self::SamplePeriod => "sample_period",
        }
    }
}

/// Why a request was refused or a pair could not be analysed.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalyzeError {
    /// No source to analyse.
    NoSource,
    /// A source has the target's name.
    SourceIsTarget { name: String },
    /// A source is listed more than once.
    RepeatedSource { name: String },
    /// A source's numerator is identically zero: it has no inverse module.
    ZeroSource { name: String },
    /// A Padé order outside 1 to [`MAX_PADE_ORDER`].
    PadeOrder { order: usize },
    /// A band outside [`band_range`], rad/s.
    Band { low: f64, high: f64 },
    /// A sample period below [`MIN_SAMPLE_PERIOD_S`] or not finite, seconds.
    SamplePeriod { sample_period: f64 },
    /// A trajectory that cannot be sampled at the sample period within the limits.
    TrajectorySamples {
        sample_period: f64,
        duration_s: f64,
        trajectory: String,
        reason: TrajectoryError,
    },
    /// Every trajectory simulated on every pair would exceed [`MAX_RUN_SAMPLES`] samples.
    Work { sample_period: f64, samples: f64 },
    /// The analysis of a valid pair failed.
    Analysis {
        source: String,
        target: String,
        reason: LtiError,
    },
}

impl AnalyzeError {
    /// The request field at fault; `None` for an [`AnalyzeError::Analysis`].
    pub fn field(&self) -> Option<AnalyzeField> {
        match self {
            Self::NoSource
            | Self::SourceIsTarget { .. }
            | Self::RepeatedSource { .. }
            | Self::ZeroSource { .. } => Some(AnalyzeField::Sources),
            Self::PadeOrder { .. } => Some(AnalyzeField::PadeOrder),
            Self::Band { .. } => Some(AnalyzeField::Band),
            Self::SamplePeriod { .. } | Self::TrajectorySamples { .. } | Self::Work { .. } => {
                Some(AnalyzeField::SamplePeriod)
            }
            Self::Analysis { .. } => None,
        }
    }

    /// The message after the field's name: ` = VALUE: what is valid` or `: what is wrong and
    /// what fixes it`; for an [`AnalyzeError::Analysis`], `: ` and the failure.
    pub fn detail(&self) -> String {
        let name = |name: &str| clip(name, MAX_NAME_LENGTH);
        match self {
            Self::NoSource => ": no source: give at least one source system".into(),
            Self::SourceIsTarget { name: source } => format!(
                ": `{}` is the target: a source's module is analysed on another system; list the other systems",
                name(source)
            ),
            Self::RepeatedSource { name: source } => format!(
                ": `{}` is listed twice: list each source once",
                name(source)
            ),
            Self::ZeroSource { name: source } => format!(
                ": `{}` is identically zero: a source must have an inverse",
                name(source)
            ),
            Self::PadeOrder { order } => {
                format!(" = {order}: use an order from 1 to {MAX_PADE_ORDER}")
            }
            Self::Band { low, high } => format!(
                " = [{}, {}]: give [LO, HI] in rad/s with {}",
                number(*low),
                number(*high),
                band_range()
            ),
            Self::SamplePeriod { sample_period } => format!(
                " = {}: give a period of at least {MIN_SAMPLE_PERIOD_S:e} s, e.g. 0.001",
                number(*sample_period)
            ),
            Self::TrajectorySamples {
                sample_period,
                duration_s,
                trajectory,
                reason,
            } => format!(
                " = {}: the {} s trajectory `{}`: {reason}",
                number(*sample_period),
                number(*duration_s),
                quote(trajectory)
            ),
            Self::Work {
                sample_period,
                samples,
            } => format!(
                " = {}: the trajectories on every source would simulate {samples:.3e} samples, beyond the limit of {MAX_RUN_SAMPLES:e}: raise the sample period, shorten or drop trajectories, or list fewer sources",
                number(*sample_period)
            ),
            Self::Analysis { reason, .. } => format!(": {reason}"),
        }
    }
}

/// `FIELD DETAIL` ([`AnalyzeError::field`], [`AnalyzeError::detail`]), e.g. `pade_order = 0: use an
/// order from 1 to 10`; an analysis failure reads `SOURCE on TARGET: why`.
impl fmt::Display for AnalyzeError {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self, self.field()) {
            (Self::Analysis { source, target, .. }, _) => {
                write!(formatter, "{source} on {target}{}", self.detail())
            }
            (_, Some(field)) => write!(formatter, "{}{}", field.name(), self.detail()),
            (_, None) => write!(formatter, "{}", self.detail()),
        }
    }
}

impl std::error::Error for AnalyzeError {}

/// Whether W = [LO, HI] in rad/s is a valid band: LO = 0 or MIN_FREQUENCY_RAD_S ≤ LO, and
/// LO < HI ≤ MAX_FREQUENCY_RAD_S.
pub fn band_is_valid(low: f64, high: f64) -> bool {
    low.is_finite()
        && high.is_finite()
        && (low == 0.0 || low >= MIN_FREQUENCY_RAD_S)
        && low < high
        && high <= MAX_FREQUENCY_RAD_S
}

/// The valid bands in words, for messages: `0 or 1e-6 ≤ LO < HI ≤ 1e9 rad/s`.
pub fn band_range() -> String {
    format!("0 or {MIN_FREQUENCY_RAD_S:e} ≤ LO < HI ≤ {MAX_FREQUENCY_RAD_S:e} rad/s")
}

/// W = [low, high] in rad/s, refused unless [`band_is_valid`].
pub fn check_band(low: f64, high: f64) -> Result<(), AnalyzeError> {
    if band_is_valid(low, high) {
        Ok(())
    } else {
        Err(AnalyzeError::Band { low, high })
    }
}

/// A Padé order from 1 to [`MAX_PADE_ORDER`].
pub fn check_pade_order(order: usize) -> Result<(), AnalyzeError> {
    if (1..=MAX_PADE_ORDER).contains(&order) {
        Ok(())
    } else {
        Err(AnalyzeError::PadeOrder { order })
    }
}

/// A finite sample period of at least [`MIN_SAMPLE_PERIOD_S`], seconds.
pub fn check_sample_period(sample_period: f64) -> Result<(), AnalyzeError> {
    if sample_period.is_finite() && sample_period >= MIN_SAMPLE_PERIOD_S {
        Ok(())
    } else {
        Err(AnalyzeError::SamplePeriod { sample_period })
    }
}

/// Every trajectory sampled at `sample_period` (seconds) within the limits on samples and work.
pub fn check_trajectory_samples(
    trajectories: &[Trajectory],
    sample_period: f64,
) -> Result<(), AnalyzeError> {
    for trajectory in trajectories {
        trajectory.sample_count(sample_period).map_err(|reason| {
            AnalyzeError::TrajectorySamples {
                sample_period,
                duration_s: trajectory.duration_s(),
                trajectory: trajectory.name().to_string(),
                reason,
            }
        })?;
    }
    Ok(())
}

/// Σ samples of the trajectories × sources within [`MAX_RUN_SAMPLES`] (each trajectory's count
/// already checked by [`check_trajectory_samples`]).
pub fn check_run_samples(
    trajectories: &[Trajectory],
    sample_period: f64,
    sources: usize,
) -> Result<(), AnalyzeError> {
    let per_source: f64 = trajectories
        .iter()
        .map(|t| t.sample_count(sample_period).map_or(0.0, |n| n as f64))
        .sum();
    let samples = per_source * sources as f64;
    if samples > MAX_RUN_SAMPLES {
        return Err(AnalyzeError::Work {
            sample_period,
            samples,
        });
    }
    Ok(())
}

/// At least one source, none named `target_name`, none listed twice.
pub fn check_source_names<S: AsRef<str>>(
    target_name: &str,
    source_names: &[S],
) -> Result<(), AnalyzeError> {
    if source_names.is_empty() {
        return Err(AnalyzeError::NoSource);
    }
    if source_names.iter().any(|name| name.as_ref() == target_name) {
        return Err(AnalyzeError::SourceIsTarget {
            name: target_name.to_string(),
        });
    }
    match crate::names::first_repeated(source_names) {
        Some(name) => Err(AnalyzeError::RepeatedSource {
            name: name.to_string(),
        }),
        None => Ok(()),
    }
}

/// One source analysed against the target.
#[derive(Clone, Debug, PartialEq)]
pub struct PairReport {
    pub analysis: PairAnalysis,
    /// The source's baseline model G_s.
    pub source: TransferFunction,
    /// Example 1's closed form beside its simulation, when target and source are both unit-gain
    /// first-order lags: one per trajectory, or without trajectories one on sin(t) over 20 s.
    pub example1: Option<Vec<Example1>>,
}

/// Everything `analyze` found: the typed results, and the inputs a rendering (text, plots) needs.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzeReport {
    /// The request's label of its input, reported as `"file"`.
    pub file: Option<String>,
    pub target_name: String,
    /// The target's baseline model G_t.
    pub target: TransferFunction,
    /// The settings every pair was analysed with.
    pub options: PairOptions,
    /// One per source, in the request's order.
    pub pairs: Vec<PairReport>,
}

/// The request checked ([`AnalyzeRequest::validate`]), then every source analysed against the
/// target in order; the first pair that fails stops the analysis.
pub fn analyze_systems(request: &AnalyzeRequest) -> Result<AnalyzeReport, AnalyzeError> {
    request.validate()?;
    let options = request.pair_options();
    let pairs = request
        .sources
        .iter()
        .map(|(name, source)| analyze_source(request, &options, name, source))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(AnalyzeReport {
        file: request.file.clone(),
        target_name: request.target_name.clone(),
        target: request.target.clone(),
        options,
        pairs,
    })
}

fn analyze_source(
    request: &AnalyzeRequest,
    options: &PairOptions,
    source_name: &str,
    source: &TransferFunction,
) -> Result<PairReport, AnalyzeError> {
    let analysis = analyze_pair(
        &request.target_name,
        &request.target,
        source_name,
        source,
        &request.trajectories,
        options,
    )
    .map_err(|reason| AnalyzeError::Analysis {
        source: source_name.to_string(),
        target: request.target_name.clone(),
        reason,
    })?;
    Ok(PairReport {
        analysis,
        source: source.clone(),
        example1: example1_for(
            &request.target,
            source,
            &request.trajectories,
            options.sample_period,
        ),
    })
}

/// Example 1 on every trajectory (sampled at `sample_period`, seconds), or on sin(t) over 20 s
/// without trajectories; `None` unless both systems are unit-gain first-order lags or when a
/// simulation fails.
fn example1_for(
    target: &TransferFunction,
    source: &TransferFunction,
    trajectories: &[Trajectory],
    sample_period: f64,
) -> Option<Vec<Example1>> {
    let (tau_target, tau_source) = (time_constant(target)?, time_constant(source)?);
    let mut results = Vec::new();
    for trajectory in trajectories {
        let desired = trajectory.sample(sample_period).ok()?;
        results.push(example1(tau_target, tau_source, &desired, sample_period).ok()?);
    }
    if results.is_empty() {
        let probe = SumOfSinusoids::parse("sin(t)", 20.0).ok()?;
        let desired = probe.sample(sample_period).ok()?;
        results.push(example1(tau_target, tau_source, &desired, sample_period).ok()?);
    }
    Some(results)
}

/// ‖E_{t,s}‖∞ / ‖E_{s,t}‖∞ when both norms are known, the reverse one positive, and the ratio a
/// finite number.
pub fn asymmetry_ratio(forward: Option<f64>, reverse: Option<f64>) -> Option<f64> {
    match (forward, reverse) {
        (Some(f), Some(r)) if r > 0.0 && (f / r).is_finite() => Some(f / r),
        _ => None,
    }
}

/// How a direction's norm treats its net delay: `Padé order N of the net delay τ s`, or
/// `exact (no net delay)`.
pub fn delay_model(direction: &Direction) -> String {
    match direction.pade_order {
        Some(order) => format!(
            "Padé order {order} of the net delay {} s",
            direction.net_delay_s
        ),
        None => "exact (no net delay)".into(),
    }
}

impl AnalyzeReport {
    /// The object `shareguard analyze --json` prints: `file`, `target`, `pade_order`,
    /// `norm_relative_tolerance`, `signal_norm` and one entry of `pairs` per source.
    pub fn to_json(&self) -> Value {
        json!({
            "file": self.file,
            "target": self.target_name,
            "pade_order": self.options.pade_order,
            "norm_relative_tolerance": self.options.norm.relative_tolerance,
            "signal_norm": SIGNAL_NORM,
            "pairs": self
                .pairs
                .iter()
                .map(|pair| pair.to_json(self.options.band))
                .collect::<Vec<_>>(),
        })
    }

    /// One line per source on which Theorem 1 does not apply: `source `NAME`: reason; reason`.
    pub fn theorem1_violations(&self) -> Vec<String> {
        self.pairs
            .iter()
            .map(|pair| &pair.analysis)
            .filter(|analysis| !analysis.forward.theorem1.applies)
            .map(|analysis| {
                let reasons: Vec<String> = analysis
                    .forward
                    .theorem1
                    .reasons
                    .iter()
                    .map(|reason| reason.to_string())
                    .collect();
                format!("source `{}`: {}", analysis.source.name, reasons.join("; "))
            })
            .collect()
    }
}

impl PairReport {
    /// ‖E_{t,s}‖∞ / ‖E_{s,t}‖∞ ([`asymmetry_ratio`]).
    pub fn asymmetry_ratio(&self) -> Option<f64> {
        asymmetry_ratio(
            self.analysis.forward.hinf_norm.value(),
            self.analysis.reverse.hinf_norm.value(),
        )
    }

    /// This pair's entry of the report's `pairs`; `band` (rad/s) is the one the pair was
    /// analysed with.
    pub fn to_json(&self, band: Option<(f64, f64)>) -> Value {
        let a = &self.analysis;
        json!({
            "source": a.source.name,
            "target_system": a.target,
            "source_system": a.source,
            "theorem1": theorem_json(&a.forward),
            "hinf_norm": norm_json(&a.forward),
            "band_sup": band_sup_json(a, band),
            "reverse_theorem1": theorem_json(&a.reverse),
            "reverse_hinf_norm": norm_json(&a.reverse),
            "asymmetry_ratio": self.asymmetry_ratio(),
            "nu_gap": a.nu_gap.as_ref().ok().map(|gap| gap.value),
            "nu_gap_detail": match &a.nu_gap {
                Ok(gap) => json!(gap),
                Err(reason) => json!({ "error": reason }),
            },
            "example1": self.example1,
            "trajectories": a.trajectories.iter().map(trajectory_json).collect::<Vec<_>>(),
            "warnings": a.warnings,
        })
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
                PeakFrequency::Zero => "zero",
                PeakFrequency::Finite(_) => "finite",
                PeakFrequency::Infinite => "infinite",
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
        "reasons": direction
            .theorem1
            .reasons
            .iter()
            .map(|reason| reason.to_string())
            .collect::<Vec<_>>(),
        "violations": direction.theorem1.reasons,
    })
}

/// The band supremum, or why it is missing when a band was asked for; `null` without a band.
fn band_sup_json(a: &PairAnalysis, band: Option<(f64, f64)>) -> Value {
    match (&a.band_sup, &a.band_sup_error, band) {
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
    }
}

fn trajectory_json(check: &crate::TrajectoryCheck) -> Value {
    json!({
        "expression": check.expression,
        "duration_s": check.duration_s,
        "sample_period_s": check.sample_period_s,
        "desired_norm": check.desired_norm,
        "error_norm": check.error_norm,
        "bound": check.certificate.map(|c| c.bound),
        "baseline_error": check.baseline_error,
        "exact_inverse_error": check.exact_inverse_error,
        "verdict": check.certificate.map(|c| c.verdict),
        "margin": check.certificate.map(|c| c.margin),
        "theorem_applies": check.theorem_applies,
        "unrepresentable": check.unrepresentable,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard_lti::ErrorSystem;

    fn lag(time_constant: f64) -> TransferFunction {
        TransferFunction::new(&[1.0], &[time_constant, 1.0], 0.0).unwrap()
    }

    /// Example 1's pair: `slow` (τ = 0.5 s) the target, `fast` (τ = 0.2 s) the source.
    fn first_order_request() -> AnalyzeRequest {
        AnalyzeRequest::new("slow", lag(0.5), vec![("fast".into(), lag(0.2))])
    }

    fn refusal(request: &AnalyzeRequest) -> AnalyzeError {
        analyze_systems(request).expect_err("refused")
    }

    #[test]
    fn the_json_has_every_key_of_analyze_json() {
        let mut request = first_order_request();
        request.band = Some((0.1, 20.0));
        request.trajectories = vec![SumOfSinusoids::parse("0.25*sin(4*t)", 10.0).unwrap().into()];
        let value = analyze_systems(&request).unwrap().to_json();
        let keys: Vec<&str> = value
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        for key in [
            "file",
            "target",
            "pade_order",
            "norm_relative_tolerance",
            "signal_norm",
            "pairs",
        ] {
            assert!(keys.contains(&key), "{key} missing from {keys:?}");
        }
        assert_eq!(keys.len(), 6, "{keys:?}");
        assert_eq!(value["file"], Value::Null);
        assert_eq!(value["target"], "slow");
        assert_eq!(value["pade_order"], DEFAULT_PADE_ORDER);
        let pair = &value["pairs"][0];
        for key in [
            "source",
            "target_system",
            "source_system",
            "theorem1",
            "hinf_norm",
            "band_sup",
            "reverse_theorem1",
            "reverse_hinf_norm",
            "asymmetry_ratio",
            "nu_gap",
            "nu_gap_detail",
            "example1",
            "trajectories",
            "warnings",
        ] {
            assert!(pair.get(key).is_some(), "pair key {key} missing: {pair}");
        }
        assert_eq!(pair["source"], "fast");
        assert_eq!(pair["band_sup"]["band_rad_s"], json!([0.1, 20.0]));
        assert_eq!(pair["trajectories"][0]["verdict"], "guaranteed_positive");
        let asymmetry = pair["asymmetry_ratio"].as_f64().unwrap();
        assert!((asymmetry - 0.6 / 1.5).abs() < 1e-9, "{asymmetry}");
    }

    #[test]
    fn a_pairs_norm_is_the_error_systems_norm() {
        let target = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let source = lag(0.25);
        let request = AnalyzeRequest::new("t", target.clone(), vec![("s".into(), source.clone())]);
        let report = analyze_systems(&request).unwrap();
        let direct = ErrorSystem::new(&target, &source)
            .unwrap()
            .linf_norm(DEFAULT_PADE_ORDER, NormOptions::default())
            .unwrap();
        let pair = &report.pairs[0];
        assert_eq!(pair.analysis.forward.hinf_norm.value(), Some(direct.value));
        assert_eq!(
            report.to_json()["pairs"][0]["hinf_norm"]["value"].as_f64(),
            Some(direct.value)
        );
        assert!(pair.example1.is_none(), "a delayed second-order target");
        assert!(report.theorem1_violations().is_empty());
    }

    #[test]
    fn a_bad_band_names_the_field_and_the_valid_range() {
        let mut request = first_order_request();
        request.band = Some((5.0, 1.0));
        let error = refusal(&request);
        assert_eq!(
            error,
            AnalyzeError::Band {
                low: 5.0,
                high: 1.0
            }
        );
        assert_eq!(error.field(), Some(AnalyzeField::Band));
        assert_eq!(
            error.to_string(),
            "band = [5, 1]: give [LO, HI] in rad/s with 0 or 1e-6 ≤ LO < HI ≤ 1e9 rad/s"
        );
        for band in [(0.0, 20.0), (MIN_FREQUENCY_RAD_S, MAX_FREQUENCY_RAD_S)] {
            assert!(band_is_valid(band.0, band.1), "{band:?}");
        }
        for band in [(1e-7, 1.0), (1.0, 2e9), (f64::NAN, 1.0), (1.0, 1.0)] {
            assert!(!band_is_valid(band.0, band.1), "{band:?}");
        }
    }

    #[test]
    fn a_pade_order_of_zero_is_refused() {
        let mut request = first_order_request();
        request.pade_order = 0;
        let error = refusal(&request);
        assert_eq!(error.field(), Some(AnalyzeField::PadeOrder));
        assert_eq!(
            error.to_string(),
            format!("pade_order = 0: use an order from 1 to {MAX_PADE_ORDER}")
        );
        request.pade_order = MAX_PADE_ORDER + 1;
        assert_eq!(
            refusal(&request),
            AnalyzeError::PadeOrder {
                order: MAX_PADE_ORDER + 1
            }
        );
    }

    #[test]
    fn sample_periods_and_trajectory_lengths_are_bounded() {
        let mut request = first_order_request();
        request.sample_period = 1e-9;
        let error = refusal(&request);
        assert_eq!(error.field(), Some(AnalyzeField::SamplePeriod));
        assert!(
            error.to_string().starts_with("sample_period = 1e-9: "),
            "{error}"
        );
        request.sample_period = 1e-6;
        request.trajectories = vec![SumOfSinusoids::parse("sin(t)", 10.0).unwrap().into()];
        let error = refusal(&request);
        assert!(
            matches!(error, AnalyzeError::TrajectorySamples { .. }),
            "{error:?}"
        );
        assert!(
            error
                .to_string()
                .starts_with("sample_period = 1e-6: the 10 s trajectory `sin(t)`: "),
            "{error}"
        );
    }

    #[test]
    fn the_sources_must_be_listed_once_be_other_systems_and_have_an_inverse() {
        let mut request = first_order_request();
        request.sources.clear();
        assert_eq!(refusal(&request), AnalyzeError::NoSource);
        request.sources = vec![("slow".into(), lag(0.2))];
        assert!(refusal(&request)
            .to_string()
            .contains("`slow` is the target"));
        request.sources = vec![("fast".into(), lag(0.2)), ("fast".into(), lag(0.3))];
        assert!(refusal(&request)
            .to_string()
            .contains("`fast` is listed twice"));
        let zero = TransferFunction::new(&[0.0], &[1.0, 1.0], 0.0).unwrap();
        request.sources = vec![("fast".into(), lag(0.2)), ("zero".into(), zero)];
        let error = refusal(&request);
        assert_eq!(
            error,
            AnalyzeError::ZeroSource {
                name: "zero".into()
            }
        );
        assert_eq!(error.field(), Some(AnalyzeField::Sources));
    }

    #[test]
    fn theorem1_violations_name_the_source_and_the_reasons() {
        // The source's relative degree (2) exceeds the target's (1): E is improper.
        let target = lag(0.25);
        let source = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.0).unwrap();
        let mut request = AnalyzeRequest::new("t", target, vec![("s".into(), source)]);
        request.band = Some((0.1, 10.0));
        let report = analyze_systems(&request).unwrap();
        let violations = report.theorem1_violations();
        assert_eq!(violations.len(), 1, "{violations:?}");
        assert!(
            violations[0].starts_with("source `s`: ") && violations[0].contains("relative degree"),
            "{violations:?}"
        );
        let band_sup = &report.to_json()["pairs"][0]["band_sup"];
        assert_eq!(band_sup["value"], Value::Null);
        assert!(band_sup["reason"].as_str().unwrap().contains("improper"));
    }

    #[test]
    fn the_file_label_is_reported() {
        let mut request = first_order_request();
        request.file = Some("examples/first_order.toml".into());
        let report = analyze_systems(&request).unwrap();
        assert_eq!(report.to_json()["file"], "examples/first_order.toml");
        let example = report.pairs[0].example1.as_ref().unwrap();
        assert_eq!(example.len(), 1, "the sin(t) probe without trajectories");
        assert!((example[0].closed_form_ratio - 0.6).abs() < 1e-12);
    }

    #[test]
    fn the_whole_run_is_bounded_before_any_simulation() {
        let long: Vec<Trajectory> = (0..1100)
            .map(|_| SumOfSinusoids::parse("sin(t)", 1000.0).unwrap().into())
            .collect();
        let error = check_run_samples(&long, 1e-3, 1).unwrap_err();
        assert!(matches!(error, AnalyzeError::Work { .. }), "{error}");
        assert_eq!(error.field(), Some(AnalyzeField::SamplePeriod));
        assert!(check_run_samples(&long[..2], 1e-3, 64).is_ok());
    }
}
