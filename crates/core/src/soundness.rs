//! The soundness rules of a certificate, in one place: `certify` and `study certify` turn their
//! evidence into a verdict here and nowhere else.
//!
//! Rules (issue 12):
//! 1. every axis of the trajectory with non-zero content must have an estimate of ‖E‖∞, or there
//!    is no certificate at all ([`Refusal::NoEstimate`]: the front ends exit 2 naming the axis);
//! 2. an estimate that has not converged certifies nothing: verdict `not_certified`;
//! 3. a maximiser ω* within [`BAND_EDGE_FRACTION`] of the band's width from ω_min or ω_max is
//!    flagged (`peak_on_band_edge`): the bound then depends on the choice of W;
//! 4. a baseline or residual log must have flown the trajectory: [`check_logged_trajectory`]
//!    compares its y_d column with the trajectory sample by sample;
//! 5. the trajectory must lie in W: the fraction of ‖y_d‖₂² outside W (its spectrum as flown,
//!    with its onset, on [0, T]: [`energy_outside_band`]) above [`MAX_ENERGY_OUTSIDE_BAND`] gives
//!    `not_certified` ("y_d has X % of its energy outside W = [..]"): Ê* says nothing there;
//! 6. … and where it was measured: U follows its samples flat beyond the outermost measured
//!    frequency and assumes no peak between two of them, so the energy of y_d farther than a
//!    factor [`MEASURED_REACH`] from every measured frequency ([`measured_support`]) counts as
//!    outside W in rule 5 ("… of its energy where no measurement supports Ê* …");
//! 7. a sample that a transient the settle time did not outlast made read low counts at its
//!    value without that transient (`experiment::pair_objective_without_transient`, from its
//!    fit's earlier windows): the front ends pass Ê* and U that cover it
//!    (`Estimator::certified_e_hat`, `Estimator::upper_band`), and a reason names the samples
//!    read low beyond their own 3 standard errors ("… read low …"); a transient too large to
//!    correct (more than `experiment::GROSS_TRANSIENT_FRACTION` of f beyond 3σ_f) on an axis
//!    the trajectory moves along gives `not_certified` ("… too much to correct …").
//!
//! The verdict is `guaranteed_positive` only when every rule holds, a baseline error is known
//! and the bound is below it (Remark 1).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::spectral::{BandSpectrum, SpectralOptions};
use crate::text::number;

/// The largest fraction f of ‖y_d,axis‖₂² outside W (upper bound, [`energy_outside_band`]) a
/// certificate accepts: 5 %. Ê* bounds |E| on W only; the part of y_d outside W meets a gain S
/// nobody measured and adds up to √f·S‖y_d‖₂ to ‖e‖₂ (in quadrature with the in-band part), so
/// the bound Ê*‖y_d‖₂ still holds when S ≤ Ê*, and with S = 2Ê* it is exceeded by at most
/// √(0.95 + 0.2) − 1 = 7 % at f = 5 %. Lower is not usable: a trajectory ends at T, and that cut
/// alone puts energy just outside W (measured: 0.25 sin(1.087 t) with the default onset on
/// W = [0.3, 3] rad/s has 1.28 % outside for T = 20 s, 0.99 % for 30 s, 0.40 % for 60 s), where
/// |E| is close to its value on W's edge. Far outside, e.g. 0.25 sin(0.25 t) on the same W
/// (more than half of it outside), it is refused: never a silent extrapolation.
pub const MAX_ENERGY_OUTSIDE_BAND: f64 = 0.05;

/// A frequency counts as measured (rule 6) within this factor of a measured one: everywhere
/// between two measured frequencies up to 16× apart, and up to 4× beyond the outermost. U's
/// sample envelope (`Estimator::upper_band`) assumes that |E| does not peak between two measured
/// frequencies and stays flat beyond them. A pair damped at ζ ≥ 1/√2 never peaks; a lighter one
/// peaks within a factor 1 ± ζ of its frequency. So no finite spacing excludes every peak, and
/// this refuses only what sampling cannot have resolved at all.
///
/// Measured (BENCHMARKS.md, "Certificates where it was measured"), both negative transfers
/// that were guaranteed before and are refused now:
/// - a ζ = 0.3 target sampled at 0.1 and 14.2 rad/s only (the paper's design, stopped after four
///   experiments) guaranteed sin(3t);
/// - a target with a bump at 0.15 rad/s, sampled from 0.77 rad/s up (the multi-frequency design),
///   guaranteed sin(0.15t).
///
/// A factor 2 would also refuse `reproduce`'s round: its lines start at 0.625 rad/s on
/// W = [0.3, 2.5] rad/s, and the hold experiment covers [0, 0.3].
pub const MEASURED_REACH: f64 = 4.0;

/// The frequencies where U rests on measurements (rule 6), as disjoint closed intervals in rad/s,
/// sorted:
/// - the union of [ω/k, ω·k] over the `measured` frequencies ω, with k = [`MEASURED_REACH`];
/// - [0, c] when a hold experiment covers the band below `covered_below` = c, joined to the lowest
///   measured frequency ω₁ when ω₁/c ≤ k².
pub fn measured_support(measured: &[f64], covered_below: Option<f64>) -> Vec<(f64, f64)> {
    let mut intervals: Vec<(f64, f64)> = measured
        .iter()
        .copied()
        .filter(|w| w.is_finite() && *w > 0.0)
        .map(|w| (w / MEASURED_REACH, w * MEASURED_REACH))
        .collect();
    if let Some(c) = covered_below.filter(|c| c.is_finite() && *c > 0.0) {
        let lowest = measured
            .iter()
            .copied()
            .filter(|w| w.is_finite() && *w > c)
            .fold(f64::INFINITY, f64::min);
        let joined = if lowest / c <= MEASURED_REACH * MEASURED_REACH {
            lowest
        } else {
            c
        };
        intervals.push((0.0, joined));
    }
    intervals.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut union: Vec<(f64, f64)> = Vec::with_capacity(intervals.len());
    for (low, high) in intervals {
        match union.last_mut() {
            Some(last) if low <= last.1 => last.1 = last.1.max(high),
            _ => union.push((low, high)),
        }
    }
    union
}

/// Whether `support` ([`measured_support`]) covers the whole of [`low`, `high`] (rad/s).
pub fn covers(support: &[(f64, f64)], low: f64, high: f64) -> bool {
    support.iter().any(|&(a, b)| a <= low && high <= b)
}

/// ω* counts as on W's edge when it lies within this fraction of the band's width (ω_max − ω_min)
/// of ω_min or ω_max: 1 %, so the end points of the estimator's grid (≤ 100 points per band by
/// default) and their neighbours closer than 1 % of W.
pub const BAND_EDGE_FRACTION: f64 = 0.01;

/// A logged y_d matches the trajectory when max_k |y_d,log(t_k) − y_d(t_k)| ≤
/// `LOG_RELATIVE_TOLERANCE` × max_k |y_d(t_k)| + [`LOG_ABSOLUTE_TOLERANCE_M`], the log
/// interpolated linearly onto the trajectory's grid t_k = kΔt.
pub const LOG_RELATIVE_TOLERANCE: f64 = 0.01;
/// See [`LOG_RELATIVE_TOLERANCE`]: 1 µm, the resolution of `fly`'s logs (6 decimals, m).
pub const LOG_ABSOLUTE_TOLERANCE_M: f64 = 1e-6;

/// The state of one axis' estimate of ‖E‖∞ on W.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisEstimate {
    /// Ê*.
    pub e_hat: f64,
    /// The maximiser ω* of the estimate, rad/s.
    pub omega_star_rad_s: f64,
    /// Algorithm 1 stopped by its convergence test (not by its iteration limit, not yet running).
    pub converged: bool,
    /// The frequencies (rad/s) of the samples that a transient made read low beyond their own 3
    /// standard errors (rule 7: `Estimator::read_low`); Ê* and U already cover them.
    pub read_low_rad_s: Vec<f64>,
    /// The frequencies (rad/s) of the samples whose transient is too large to correct (rule 7:
    /// `Estimator::transient_gross`): no certificate rests on them.
    pub transient_gross_rad_s: Vec<f64>,
}

/// What the spectrum of one signal x (y_d, or the source's output z) brings, against an upper
/// curve U(ω) ≥ |E(jω)| on the band it covers: [`signal_spectrum`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SignalSpectrum {
    /// The band U covers, rad/s: the estimate's W, or [0, ω_max] when a hold experiment covers
    /// the frequencies below W.
    pub band: (f64, f64),
    /// ‖x‖₂ = (Σ x_k² Δt)^½.
    pub norm: f64,
    /// ((1/2π) ∫_{±band} U² |X_h|² dω)^½, an upper bound of the exact integral
    /// ([`crate::spectral::BandSpectrum::spectral_bound`]).
    pub in_band_bound: f64,
    /// The fraction of ‖x‖₂² outside the band or, with a measured support (rule 6), outside it
    /// (an upper bound): what the spectral bound counts at the gain S.
    pub energy_outside: f64,
    /// The fraction of ‖x‖₂² outside the band alone (an upper bound; rule 5).
    pub energy_outside_band: f64,
    /// The largest U at the points the bound evaluated it.
    pub upper_supremum: f64,
}

/// Where a module's residual comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModuleOrigin {
    /// The source flew y_d with its module: z and e_s,s = z − y_d are measured.
    Measured,
    /// ẑ = Ĝ_s y_r from a model identified on the source's own baseline data, y_r = M y_d
    /// computed offline: nothing flown.
    Predicted,
}

/// One axis of the source's module on y_d ([`crate::bound::module_bound`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ModuleEvidence {
    pub origin: ModuleOrigin,
    /// ‖e_s,s‖₂ measured, or ‖ẑ − y_d‖₂ predicted.
    pub residual: f64,
    /// δ ≥ ‖z − ẑ‖₂, the identified model's error on this y_r; 0 when measured.
    pub model_error: f64,
    /// The spectrum of z (measured) or ẑ (predicted) against U, when its samples are known.
    pub output: Option<SignalSpectrum>,
}

/// What one axis of the trajectory brings to a certificate.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisEvidence {
    /// The axis' name as the front end shows it (`x`, `y`, `z`, or the trajectory's).
    pub axis: String,
    /// ‖y_d,axis‖₂ as flown (with the onset).
    pub desired_norm: f64,
    /// y_d,axis is not identically zero.
    pub has_content: bool,
    pub estimate: Option<AxisEstimate>,
    /// W = (ω_min, ω_max) of the estimate, rad/s.
    pub band: (f64, f64),
    /// The source's module on this axis, when it is known; `None` for the exact inverse.
    pub module: Option<ModuleEvidence>,
    /// The spectrum of y_d,axis as flown (with its onset, on [0, T]) against U; `None` when only
    /// the norm of y_d is known (rule 5 then cannot be applied, and a reason says so).
    pub spectrum: Option<SignalSpectrum>,
}

/// The evidence of one source's certificate.
#[derive(Clone, Debug, PartialEq)]
pub struct Evidence {
    pub axes: Vec<AxisEvidence>,
    /// ‖e_{t,b}‖₂, when known.
    pub baseline_error: Option<f64>,
}

/// Which bound a certificate uses (every one per axis, combined in 3-D as the 2-norm of the
/// axes' bounds).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// The paper's Ê*‖y_d‖₂: the exact inverse.
    Paper,
    /// (B² + S²f‖y_d‖₂²)^½ from y_d's spectrum against U ([`crate::bound::spectral_term`]):
    /// the exact inverse.
    Spectral,
    /// Ê*‖y_d‖₂ + (1 + Ê*)‖e_s,s‖₂ ([`crate::bound::residual_bound`]): any module.
    Residual,
    /// ‖E z‖₂ + ‖e_s,s‖₂ from z's spectrum against U ([`crate::bound::module_bound`]): any
    /// module.
    Module,
}

impl BoundKind {
    /// The JSON name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Spectral => "spectral",
            Self::Residual => "residual",
            Self::Module => "module",
        }
    }
}

pub use crate::bound::Verdict;

/// The certified bound and verdict with every reason for it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CertifiedVerdict {
    /// The tightest valid bound ([`BoundKind`]): the smallest of the candidates that hold for the
    /// module shared (the exact inverse when no module evidence is given).
    pub bound: f64,
    pub kind: BoundKind,
    pub verdict: Verdict,
    /// Sentences: why this verdict, and every caveat (a peak on W's edge).
    pub reasons: Vec<String>,
    /// The paper's Ê*‖y_d‖₂ (combined in 3-D), always alongside.
    pub paper_bound: f64,
    /// Every candidate bound that could be computed, by kind name.
    pub bounds: BTreeMap<String, f64>,
    /// Where the module's residual came from, when one was given.
    pub module_origin: Option<ModuleOrigin>,
    /// ω* of an axis that carries the trajectory lies on W's edge ([`BAND_EDGE_FRACTION`]).
    pub peak_on_band_edge: bool,
    /// Every estimate the bound uses has converged.
    pub converged: bool,
    /// Per axis the certificate uses: the fraction of ‖y_d,axis‖₂² outside the band its upper
    /// curve covers (upper bound).
    pub energy_outside_band: BTreeMap<String, f64>,
    /// Per axis: the fraction of ‖y_d,axis‖₂² where no measurement supports U, outside W
    /// included (rule 6; upper bound; equal to the above for an exact |E|).
    pub energy_unmeasured: BTreeMap<String, f64>,
}

/// Evidence that cannot give a certificate at all: the front ends exit 2.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("axis {axis}: the trajectory moves along it (‖y_d‖₂ = {norm}) but there is no estimate of ‖E‖∞ for it: measure that axis too, or leave it out of the trajectory")]
    NoEstimate { axis: String, norm: String },
    #[error("axis {axis}: {what} is not a finite number ≥ 0 ({value})")]
    NotFinite {
        axis: String,
        what: &'static str,
        value: String,
    },
    #[error("axis {axis}: the spectrum of y_d on W cannot be computed: {reason}")]
    Spectrum { axis: String, reason: String },
    #[error("axis {axis}: the module's residual is given on other axes but not on this one: give it for every axis the trajectory moves along")]
    PartialModule { axis: String },
}

/// Rule 5's measure: the fraction of ‖y_d‖₂² outside W = `band` (an upper bound:
/// [`crate::spectral::OutOfBand::fraction_upper`]) of `samples` (y_d as flown, with its onset,
/// every `sample_period` s from t = 0, zero-order hold), default [`SpectralOptions`]. Its work
/// is bounded by [`crate::spectral::MAX_SPECTRUM_EVALUATIONS`] (the samples are capped by the
/// caller); 0 for a zero signal.
pub fn energy_outside_band(
    axis: &str,
    samples: &[f64],
    sample_period: f64,
    band: (f64, f64),
) -> Result<f64, Refusal> {
    band_spectrum(axis, samples, sample_period, band)
        .map(|spectrum| spectrum.energy_outside().fraction_upper)
}

/// The spectrum of `samples` on `band` ([`BandSpectrum::new`], default options), its errors as a
/// [`Refusal`] naming the axis.
pub fn band_spectrum(
    axis: &str,
    samples: &[f64],
    sample_period: f64,
    band: (f64, f64),
) -> Result<BandSpectrum, Refusal> {
    BandSpectrum::new(
        samples,
        sample_period,
        band.0,
        band.1,
        SpectralOptions::default(),
    )
    .map_err(|e| Refusal::Spectrum {
        axis: axis.to_string(),
        reason: e.to_string(),
    })
}

/// The spectrum of `samples` (a signal as flown, every `sample_period` s from t = 0, zero-order
/// hold) on `band` against `upper` = U(ω) ≥ |E(jω)| there (rad/s in, a gain out): its in-band
/// bound, its energy outside the band, and the largest U evaluated. Bounded like
/// [`energy_outside_band`].
pub fn signal_spectrum(
    axis: &str,
    samples: &[f64],
    sample_period: f64,
    band: (f64, f64),
    upper: impl Fn(f64) -> f64 + Sync,
    support: Option<&[(f64, f64)]>,
) -> Result<SignalSpectrum, Refusal> {
    spectrum_against(
        axis,
        &band_spectrum(axis, samples, sample_period, band)?,
        upper,
        support,
    )
}

/// [`signal_spectrum`] for a spectrum already computed (one per signal, a U per source), with
/// `support` the frequencies where U rests on measurements ([`measured_support`]; `None`: all of
/// the band, as for an exact |E|).
pub fn spectrum_against(
    axis: &str,
    spectrum: &BandSpectrum,
    upper: impl Fn(f64) -> f64 + Sync,
    support: Option<&[(f64, f64)]>,
) -> Result<SignalSpectrum, Refusal> {
    let bound = spectrum
        .spectral_bound(&upper, None)
        .map_err(|e| Refusal::Spectrum {
            axis: axis.to_string(),
            reason: e.to_string(),
        })?;
    let upper_supremum = spectrum
        .omegas
        .windows(2)
        .flat_map(|w| [w[0], (w[0] + w[1]) / 2.0, w[1]])
        .map(&upper)
        .fold(0.0f64, f64::max);
    let energy_outside_band = bound.out_of_band.fraction_upper;
    let energy_outside = support.map_or(energy_outside_band, |intervals| {
        spectrum
            .fraction_outside(intervals)
            .max(energy_outside_band)
    });
    Ok(SignalSpectrum {
        band: spectrum.band,
        norm: bound.norm,
        in_band_bound: bound.in_band,
        energy_outside,
        energy_outside_band,
        upper_supremum,
    })
}

/// ω* on W's edge: within [`BAND_EDGE_FRACTION`] × (ω_max − ω_min) of either end.
pub fn on_band_edge(omega_star: f64, band: (f64, f64)) -> bool {
    let (low, high) = band;
    let margin = BAND_EDGE_FRACTION * (high - low);
    omega_star <= low + margin || omega_star >= high - margin
}

/// One axis' candidate bounds (units of y times √s); `None` where the evidence lacks a part.
#[derive(Clone, Copy, Debug, Default)]
struct AxisBounds {
    paper: f64,
    spectral: Option<f64>,
    residual: Option<f64>,
    module: Option<f64>,
}

fn axis_bounds(e_hat: f64, axis: &AxisEvidence) -> AxisBounds {
    let gain = |s: &SignalSpectrum| e_hat.max(s.upper_supremum);
    let term = |s: &SignalSpectrum| {
        crate::bound::spectral_term(s.in_band_bound, gain(s), s.energy_outside, s.norm)
    };
    let module = axis.module.as_ref();
    AxisBounds {
        paper: e_hat * axis.desired_norm,
        spectral: axis.spectrum.as_ref().map(term),
        residual: module.map(|m| {
            crate::bound::residual_bound(
                &[e_hat],
                &[axis.desired_norm],
                &[m.residual + m.model_error],
            )
        }),
        module: module.and_then(|m| {
            m.output
                .as_ref()
                .map(|o| crate::bound::module_bound(term(o), m.residual, m.model_error, gain(o)))
        }),
    }
}

/// Checks one axis' numbers and returns its estimate when the axis matters (the trajectory moves
/// along it or the module errs on it).
fn checked_estimate(axis: &AxisEvidence) -> Result<Option<AxisEstimate>, Refusal> {
    let finite = |what: &'static str, value: f64| {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(Refusal::NotFinite {
                axis: axis.axis.clone(),
                what,
                value: number(value),
            })
        }
    };
    finite("‖y_d‖₂", axis.desired_norm)?;
    if let Some(m) = &axis.module {
        finite("‖e_s,s‖₂", m.residual)?;
        finite("the model error δ", m.model_error)?;
    }
    for s in axis
        .spectrum
        .iter()
        .chain(axis.module.iter().filter_map(|m| m.output.as_ref()))
    {
        finite("a spectral bound", s.in_band_bound)?;
        finite("the largest U", s.upper_supremum)?;
        finite("‖x‖₂", s.norm)?;
        for fraction in [s.energy_outside, s.energy_outside_band] {
            if !(0.0..=1.0).contains(&fraction) {
                return Err(Refusal::NotFinite {
                    axis: axis.axis.clone(),
                    what: "the fraction of ‖y_d‖₂² outside W",
                    value: number(fraction),
                });
            }
        }
    }
    let own = axis.module.map_or(0.0, |m| m.residual + m.model_error);
    if !axis.has_content && own == 0.0 {
        return Ok(None);
    }
    let Some(estimate) = axis.estimate.clone() else {
        return Err(Refusal::NoEstimate {
            axis: axis.axis.clone(),
            norm: number(axis.desired_norm),
        });
    };
    finite("Ê*", estimate.e_hat)?;
    Ok(Some(estimate))
}

/// The rules' findings over the axes.
#[derive(Default)]
struct Findings {
    reasons: Vec<String>,
    converged: bool,
    edge: bool,
    outside: bool,
    transient: bool,
    energy_outside: BTreeMap<String, f64>,
    energy_unmeasured: BTreeMap<String, f64>,
}

impl Findings {
    fn examine(&mut self, axis: &AxisEvidence, estimate: &AxisEstimate) {
        if !estimate.converged {
            self.converged = false;
            self.reasons.push(format!(
                "not converged: the estimate of ‖E‖∞ on axis {} has not converged, so it certifies nothing",
                axis.axis
            ));
        }
        match &axis.spectrum {
            Some(s) => {
                self.energy_outside
                    .insert(axis.axis.clone(), s.energy_outside_band);
                self.energy_unmeasured
                    .insert(axis.axis.clone(), s.energy_outside);
                if axis.has_content && s.energy_outside_band > MAX_ENERGY_OUTSIDE_BAND {
                    self.outside = true;
                    self.reasons.push(format!(
                        "not certified: y_d has {} % of its energy outside W = [{}, {}] rad/s on axis {} (at most {} % is accepted): Ê* says nothing there",
                        significant_percent(s.energy_outside_band),
                        number(s.band.0),
                        number(s.band.1),
                        axis.axis,
                        number(MAX_ENERGY_OUTSIDE_BAND * 100.0)
                    ));
                } else if axis.has_content && s.energy_outside > MAX_ENERGY_OUTSIDE_BAND {
                    self.outside = true;
                    self.reasons.push(format!(
                        "not certified: y_d has {} % of its energy on axis {} where no measurement supports Ê* (farther than {}× from every measured frequency; at most {} % is accepted): measure the band where y_d lies",
                        significant_percent(s.energy_outside),
                        axis.axis,
                        number(MEASURED_REACH),
                        number(MAX_ENERGY_OUTSIDE_BAND * 100.0)
                    ));
                }
            }
            None if axis.has_content => {
                // Missing evidence is a refusal, never a guarantee.
                self.outside = true;
                self.reasons.push(format!(
                    "not certified: the spectrum of y_d on axis {} was not given, so its energy outside W cannot be checked",
                    axis.axis
                ));
            }
            None => {}
        }
        if let (true, Some(&first)) = (axis.has_content, estimate.transient_gross_rad_s.first()) {
            self.transient = true;
            self.reasons.push(format!(
                "not certified: on axis {} the fit at {} moved with the window's start by more than {} % of |E| (a transient the settle time did not outlast), too much to correct, so Ê* cannot rest on it: lengthen the settle time (`min_settle`) and estimate again",
                axis.axis,
                first_and_more(first, &estimate.transient_gross_rad_s),
                number(crate::experiment::GROSS_TRANSIENT_FRACTION * 100.0)
            ));
        }
        if let (true, Some(&first)) = (axis.has_content, estimate.read_low_rad_s.first()) {
            self.reasons.push(format!(
                "on axis {} the sample at {} read low: its fit moved with the window's start (a transient the settle time did not outlast), so Ê* and U count it without that transient; a longer settle time (`min_settle`) measures it directly",
                axis.axis,
                first_and_more(first, &estimate.read_low_rad_s)
            ));
        }
        if on_band_edge(estimate.omega_star_rad_s, axis.band) {
            self.edge = true;
            self.reasons.push(format!(
                "the peak of |E| on axis {} is on W's edge (ω* = {} rad/s, W = [{}, {}] rad/s): the bound depends on the choice of W",
                axis.axis,
                number(estimate.omega_star_rad_s),
                number(axis.band.0),
                number(axis.band.1)
            ));
        }
    }
}

/// The 2-norm over the axes of one kind's per-axis bounds, `None` if an axis lacks it.
fn combined(per_axis: &[AxisBounds], pick: impl Fn(&AxisBounds) -> Option<f64>) -> Option<f64> {
    per_axis
        .iter()
        .map(pick)
        .try_fold(0.0, |sum, b| b.map(|b| sum + b * b))
        .map(f64::sqrt)
}

/// The one verdict of a certificate from its evidence (the module's rules above). The bound is
/// the smallest candidate valid for the module shared: with module evidence (a learned module)
/// [`BoundKind::Residual`] or [`BoundKind::Module`], else (the exact inverse) [`BoundKind::Paper`]
/// or [`BoundKind::Spectral`]; the paper's bound is always reported alongside.
pub fn certify(evidence: &Evidence) -> Result<CertifiedVerdict, Refusal> {
    let mut findings = Findings {
        converged: true,
        ..Findings::default()
    };
    let mut per_axis = Vec::new();
    let learned = evidence.axes.iter().any(|a| a.module.is_some());
    for axis in &evidence.axes {
        let Some(estimate) = checked_estimate(axis)? else {
            continue;
        };
        if learned && axis.module.is_none() {
            return Err(Refusal::PartialModule {
                axis: axis.axis.clone(),
            });
        }
        findings.examine(axis, &estimate);
        per_axis.push(axis_bounds(estimate.e_hat, axis));
    }
    let paper_bound = combined(&per_axis, |b| Some(b.paper)).unwrap_or(0.0);
    let mut bounds = BTreeMap::new();
    let kinds: &[BoundKind] = if learned {
        &[BoundKind::Residual, BoundKind::Module]
    } else {
        &[BoundKind::Paper, BoundKind::Spectral]
    };
    let mut best: Option<(f64, BoundKind)> = None;
    for &kind in kinds {
        let value = combined(&per_axis, |b| match kind {
            BoundKind::Paper => Some(b.paper),
            BoundKind::Spectral => b.spectral,
            BoundKind::Residual => b.residual,
            BoundKind::Module => b.module,
        });
        if let Some(value) = value {
            bounds.insert(kind.name().to_string(), value);
            if best.is_none_or(|(b, _)| value < b) {
                best = Some((value, kind));
            }
        }
    }
    bounds.insert(BoundKind::Paper.name().to_string(), paper_bound);
    // A learned module always has its residual bound, the exact inverse its paper bound.
    let (bound, kind) = best.unwrap_or((paper_bound, BoundKind::Paper));
    let module_origin = evidence
        .axes
        .iter()
        .find_map(|a| a.module.map(|m| m.origin));
    if learned {
        findings.reasons.push(format!(
            "the shared module is a learned one ({} residual): the paper's bound {} assumes the exact inverse and is shown alongside only",
            match module_origin {
                Some(ModuleOrigin::Predicted) => "predicted",
                _ => "measured",
            },
            number(paper_bound)
        ));
    }
    let verdict = remark_one(
        bound,
        evidence.baseline_error,
        findings.converged && !findings.outside && !findings.transient,
        &mut findings.reasons,
    );
    Ok(CertifiedVerdict {
        bound,
        kind,
        verdict,
        reasons: findings.reasons,
        paper_bound,
        bounds,
        module_origin,
        peak_on_band_edge: findings.edge,
        converged: findings.converged,
        energy_outside_band: findings.energy_outside,
        energy_unmeasured: findings.energy_unmeasured,
    })
}

/// "ω₁ rad/s" or "ω₁ rad/s and k more" for the frequencies `all`, `first` among them.
fn first_and_more(first: f64, all: &[f64]) -> String {
    match all.len().saturating_sub(1) {
        0 => format!("{} rad/s", number(first)),
        more => format!("{} rad/s and {more} more", number(first)),
    }
}

/// Remark 1 on sound evidence (`sound`: every rule held), with its reason first.
fn remark_one(
    bound: f64,
    baseline_error: Option<f64>,
    sound: bool,
    reasons: &mut Vec<String>,
) -> Verdict {
    match baseline_error {
        _ if !sound => Verdict::NotCertified,
        None => {
            reasons.push("no baseline error ‖e_t,b‖₂: the bound alone decides nothing".into());
            Verdict::NotCertified
        }
        Some(baseline) if !(baseline.is_finite() && bound.is_finite()) => {
            reasons.push(format!(
                "the bound ({}) or the baseline error ({}) is not finite",
                number(bound),
                number(baseline)
            ));
            Verdict::NotCertified
        }
        Some(baseline) if bound < baseline => {
            reasons.insert(
                0,
                format!(
                    "bound {} < baseline error {} (Remark 1)",
                    number(bound),
                    number(baseline)
                ),
            );
            Verdict::GuaranteedPositive
        }
        Some(baseline) => {
            reasons.insert(
                0,
                format!(
                    "bound {} ≥ baseline error {}: Remark 1 does not decide",
                    number(bound),
                    number(baseline)
                ),
            );
            Verdict::NotGuaranteed
        }
    }
}

/// A fraction as a percentage with 3 significant digits (0.0123 → "1.23").
fn significant_percent(fraction: f64) -> String {
    let percent = fraction * 100.0;
    if percent == 0.0 {
        return "0".into();
    }
    let digits = (2 - percent.abs().log10().floor() as i32).max(0) as usize;
    format!("{percent:.digits$}")
}

/// Where a logged y_d first leaves the trajectory.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LogMismatch {
    #[error("it covers t = {first} … {last} s but the trajectory lasts {duration} s from t = 0: log the same trajectory, duration, hold and ramp")]
    Coverage {
        first: String,
        last: String,
        duration: String,
    },
    #[error("at t = {time} s it has {logged} m but the trajectory {wanted} m (tolerance {tolerance} m = 1 % of max |y_d| + 1 µm): log the same trajectory, duration, hold and ramp")]
    Differs {
        time: String,
        logged: String,
        wanted: String,
        tolerance: String,
    },
}

/// Rule 4: the log's y_d (`time`, `logged`, time increasing) equals the trajectory `wanted`
/// (sampled at t_k = k·`sample_period`) sample by sample: the log, interpolated linearly onto
/// the trajectory's grid, must cover it to within one log step and stay within
/// [`LOG_RELATIVE_TOLERANCE`] × max |y_d| + [`LOG_ABSOLUTE_TOLERANCE_M`] of it everywhere.
pub fn check_logged_trajectory(
    time: &[f64],
    logged: &[f64],
    wanted: &[f64],
    sample_period: f64,
) -> Result<(), LogMismatch> {
    let duration = wanted.len() as f64 * sample_period;
    let coverage = || LogMismatch::Coverage {
        first: number(time.first().copied().unwrap_or(f64::NAN)),
        last: number(time.last().copied().unwrap_or(f64::NAN)),
        duration: number(duration),
    };
    let (Some(&first), Some(&last)) = (time.first(), time.last()) else {
        return Err(coverage());
    };
    if time.len() != logged.len() || wanted.is_empty() {
        return Err(coverage());
    }
    let step = if time.len() > 1 {
        (last - first) / (time.len() - 1) as f64
    } else {
        sample_period
    };
    let slack = step.max(sample_period) * 0.5 + 1e-9;
    let end = (wanted.len() - 1) as f64 * sample_period;
    if first > slack || last < end - slack || last > duration + slack {
        return Err(coverage());
    }
    let largest = wanted.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let tolerance = LOG_RELATIVE_TOLERANCE * largest + LOG_ABSOLUTE_TOLERANCE_M;
    let resampled = resample(time, logged, 0.0, sample_period, wanted.len());
    for (k, (&value, &want)) in resampled.iter().zip(wanted).enumerate() {
        // A NaN sample differs too.
        let within = (value - want).abs() <= tolerance;
        if !within {
            return Err(LogMismatch::Differs {
                time: number(k as f64 * sample_period),
                logged: number(value),
                wanted: number(want),
                tolerance: number(tolerance),
            });
        }
    }
    Ok(())
}

/// A logged signal (`time` increasing, `values` beside it) at t_k = `start_s` + k·`sample_period`,
/// k = 0 … `count` − 1: linear between the log's samples (t in [t_j, t_{j+1}), so that a log on
/// the grid itself is read back exactly), its end values beyond them.
pub fn resample(
    time: &[f64],
    values: &[f64],
    start_s: f64,
    sample_period: f64,
    count: usize,
) -> Vec<f64> {
    let mut j = 0;
    (0..count)
        .map(|k| {
            let t = start_s + k as f64 * sample_period;
            while j + 1 < time.len() && time[j + 1] <= t {
                j += 1;
            }
            match (values.get(j), values.get(j + 1), time.get(j + 1)) {
                (Some(&a), Some(&b), Some(&next)) if next > time[j] && t > time[j] => {
                    let u = ((t - time[j]) / (next - time[j])).min(1.0);
                    a + u * (b - a)
                }
                (Some(&a), _, _) => a,
                _ => f64::NAN,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An axis whose U is flat at Ê* on W and whose y_d lies inside W.
    fn axis(name: &str, norm: f64, estimate: Option<AxisEstimate>) -> AxisEvidence {
        let e_hat = estimate.as_ref().map_or(0.0, |e| e.e_hat);
        AxisEvidence {
            axis: name.into(),
            desired_norm: norm,
            has_content: norm > 0.0,
            estimate,
            band: (0.3, 3.0),
            module: None,
            spectrum: Some(SignalSpectrum {
                band: (0.3, 3.0),
                norm,
                in_band_bound: e_hat * norm,
                energy_outside: 0.0,
                energy_outside_band: 0.0,
                upper_supremum: e_hat,
            }),
        }
    }

    fn estimate(e_hat: f64, omega: f64, converged: bool) -> Option<AxisEstimate> {
        Some(AxisEstimate {
            e_hat,
            omega_star_rad_s: omega,
            converged,
            read_low_rad_s: Vec::new(),
            transient_gross_rad_s: Vec::new(),
        })
    }

    #[test]
    fn a_transient_too_large_to_correct_is_never_a_guarantee_and_a_corrected_one_is_named() {
        let certify_with = |gross: Vec<f64>, low: Vec<f64>, norm: f64| {
            let mut estimate = estimate(0.01, 1.0, true);
            if let Some(e) = estimate.as_mut() {
                e.transient_gross_rad_s = gross;
                e.read_low_rad_s = low;
            }
            certify(&Evidence {
                axes: vec![axis("x", norm, estimate)],
                baseline_error: Some(10.0),
            })
            .unwrap()
        };
        let gross = certify_with(vec![3.06, 3.2], Vec::new(), 1.0);
        assert_eq!(gross.verdict, Verdict::NotCertified);
        assert!(
            gross
                .reasons
                .iter()
                .any(|r| r.contains("3.06 rad/s and 1 more")
                    && r.contains("too much to correct")
                    && r.contains("min_settle")),
            "{:?}",
            gross.reasons
        );
        let corrected = certify_with(Vec::new(), vec![1.9], 1.0);
        assert_eq!(corrected.verdict, Verdict::GuaranteedPositive);
        assert!(
            corrected
                .reasons
                .iter()
                .any(|r| r.contains("1.9 rad/s read low")),
            "{:?}",
            corrected.reasons
        );
        // An axis the trajectory does not move along does not matter.
        let still = certify_with(vec![3.06], Vec::new(), 0.0);
        assert!(!still
            .reasons
            .iter()
            .any(|r| r.contains("too much to correct")));
    }

    #[test]
    fn energy_where_nothing_was_measured_is_never_a_guarantee() {
        let mut unmeasured = axis("x", 1.0, estimate(0.01, 1.0, true));
        if let Some(s) = unmeasured.spectrum.as_mut() {
            s.energy_outside = 0.2;
            s.energy_outside_band = 0.01;
        }
        let c = certify(&Evidence {
            axes: vec![unmeasured.clone()],
            baseline_error: Some(10.0),
        })
        .unwrap();
        assert_eq!(c.verdict, Verdict::NotCertified);
        assert!(
            c.reasons
                .iter()
                .any(|r| r.contains("20.0 %") && r.contains("no measurement supports")),
            "{:?}",
            c.reasons
        );
        assert_eq!(c.energy_outside_band["x"], 0.01);
        assert_eq!(c.energy_unmeasured["x"], 0.2);
        // At the limit it still certifies.
        if let Some(s) = unmeasured.spectrum.as_mut() {
            s.energy_outside = MAX_ENERGY_OUTSIDE_BAND;
        }
        let at_limit = certify(&Evidence {
            axes: vec![unmeasured],
            baseline_error: Some(10.0),
        })
        .unwrap();
        assert_eq!(at_limit.verdict, Verdict::GuaranteedPositive);
    }

    proptest::proptest! {
        /// The support holds every frequency within [`MEASURED_REACH`] of a measured one and no
        /// other (below a hold experiment's band, all of it), as disjoint sorted intervals.
        #[test]
        fn the_measured_support_is_the_reach_of_the_measurements(
            measured in proptest::collection::vec(0.01f64..100.0, 1..12),
            probe in -5.0f64..5.0,
            hold in proptest::option::of(0.01f64..10.0),
        ) {
            let support = measured_support(&measured, hold);
            for pair in support.windows(2) {
                proptest::prop_assert!(pair[0].1 < pair[1].0);
            }
            let omega = probe.exp();
            let near = measured
                .iter()
                .any(|&m| omega >= m / MEASURED_REACH && omega <= m * MEASURED_REACH);
            let held = hold.is_some_and(|c| {
                let above = measured
                    .iter()
                    .copied()
                    .filter(|&m| m > c)
                    .fold(f64::INFINITY, f64::min);
                omega <= c || (above / c <= MEASURED_REACH * MEASURED_REACH && omega <= above)
            });
            let inside = support.iter().any(|&(a, b)| a <= omega && omega <= b);
            proptest::prop_assert_eq!(inside, near || held, "{:?} at {}", support, omega);
            // Sharp: the reach itself is in, just beyond it is out (one measurement, no hold).
            let one = measured_support(&measured[..1], None);
            let m = measured[0];
            proptest::prop_assert!(covers(&one, m / MEASURED_REACH, m * MEASURED_REACH));
            proptest::prop_assert!(!covers(&one, m / MEASURED_REACH, m * MEASURED_REACH * 1.001));
        }
    }

    #[test]
    fn a_moving_axis_without_estimate_is_refused() {
        let evidence = Evidence {
            axes: vec![
                axis("x", 0.0, estimate(0.1, 1.0, true)),
                axis("y", 0.8, None),
            ],
            baseline_error: Some(1.0),
        };
        let refusal = certify(&evidence).unwrap_err();
        assert!(matches!(&refusal, Refusal::NoEstimate { axis, .. } if axis == "y"));
        assert!(refusal.to_string().starts_with("axis y:"), "{refusal}");
        // A still axis needs no estimate and adds nothing.
        let still = Evidence {
            axes: vec![
                axis("x", 2.0, estimate(0.1, 1.0, true)),
                axis("y", 0.0, None),
            ],
            baseline_error: Some(1.0),
        };
        let c = certify(&still).unwrap();
        assert!((c.bound - 0.2).abs() < 1e-15);
        assert_eq!(c.verdict, Verdict::GuaranteedPositive);
        assert_eq!(c.kind, BoundKind::Paper);
        assert!(!c.peak_on_band_edge);
    }

    #[test]
    fn unconverged_evidence_is_never_a_guarantee() {
        let evidence = Evidence {
            axes: vec![axis("x", 1.0, estimate(0.01, 1.0, false))],
            baseline_error: Some(10.0),
        };
        let c = certify(&evidence).unwrap();
        assert_eq!(c.verdict, Verdict::NotCertified);
        assert!(!c.converged);
        assert!(c.reasons.iter().any(|r| r.starts_with("not converged")));
        // An unconverged axis the trajectory does not move along does not matter.
        let other = Evidence {
            axes: vec![
                axis("x", 1.0, estimate(0.01, 1.0, true)),
                axis("z", 0.0, estimate(5.0, 1.0, false)),
            ],
            baseline_error: Some(10.0),
        };
        assert_eq!(
            certify(&other).unwrap().verdict,
            Verdict::GuaranteedPositive
        );
    }

    #[test]
    fn verdicts_follow_remark_one_and_need_a_baseline() {
        let at = |baseline| Evidence {
            axes: vec![
                axis("x", 3.0, estimate(1.0, 1.0, true)),
                axis("y", 4.0, estimate(1.0, 1.0, true)),
            ],
            baseline_error: baseline,
        };
        assert_eq!(
            certify(&at(Some(5.1))).unwrap().verdict,
            Verdict::GuaranteedPositive
        );
        assert_eq!(
            certify(&at(Some(5.0))).unwrap().verdict,
            Verdict::NotGuaranteed
        );
        let none = certify(&at(None)).unwrap();
        assert_eq!(none.verdict, Verdict::NotCertified);
        assert_eq!(none.bound, 5.0);
        assert_eq!(
            certify(&at(Some(f64::INFINITY))).unwrap().verdict,
            Verdict::NotCertified
        );
        let mut nan = at(Some(1.0));
        nan.axes[0].desired_norm = f64::NAN;
        assert!(matches!(certify(&nan), Err(Refusal::NotFinite { .. })));
    }

    #[test]
    fn a_residual_changes_the_bound_and_its_kind() {
        let mut evidence = Evidence {
            axes: vec![axis("x", 2.0, estimate(0.5, 1.0, true))],
            baseline_error: Some(2.0),
        };
        evidence.axes[0].module = Some(ModuleEvidence {
            origin: ModuleOrigin::Measured,
            residual: 0.4,
            model_error: 0.0,
            output: None,
        });
        let c = certify(&evidence).unwrap();
        assert_eq!(c.kind, BoundKind::Residual);
        assert_eq!(c.paper_bound, 1.0);
        assert_eq!(c.module_origin, Some(ModuleOrigin::Measured));
        assert!((c.bound - (1.0 + 1.5 * 0.4)).abs() < 1e-12);
        assert_eq!(
            c.bound,
            crate::bound::residual_bound(&[0.5], &[2.0], &[0.4])
        );
    }

    #[test]
    fn the_tightest_valid_bound_is_certified() {
        // y_d's energy where U is a tenth of Ê*: the spectral bound wins for the exact inverse.
        let mut x = axis("x", 2.0, estimate(0.5, 1.0, true));
        if let Some(s) = x.spectrum.as_mut() {
            s.in_band_bound = 0.1;
        }
        let exact = Evidence {
            axes: vec![x.clone()],
            baseline_error: Some(0.5),
        };
        let c = certify(&exact).unwrap();
        assert_eq!(
            (c.kind, c.bound, c.paper_bound),
            (BoundKind::Spectral, 0.1, 1.0)
        );
        assert_eq!(c.verdict, Verdict::GuaranteedPositive);
        assert_eq!(c.bounds["paper"], 1.0);
        // A learned module: the paper's and the spectral bound no longer count.
        let output = x.spectrum.map(|s| SignalSpectrum { norm: 2.1, ..s });
        x.module = Some(ModuleEvidence {
            origin: ModuleOrigin::Predicted,
            residual: 0.1,
            model_error: 0.01,
            output,
        });
        let learned = Evidence {
            axes: vec![x.clone()],
            baseline_error: Some(0.5),
        };
        let c = certify(&learned).unwrap();
        assert_eq!(c.kind, BoundKind::Module);
        let module = crate::bound::module_bound(0.1, 0.1, 0.01, 0.5);
        assert!((c.bound - module).abs() < 1e-15, "{}", c.bound);
        let residual = crate::bound::residual_bound(&[0.5], &[2.0], &[0.11]);
        assert_eq!(c.bounds["residual"], residual);
        assert!(c
            .reasons
            .iter()
            .any(|r| r.contains("learned one (predicted residual)")));
        // Residual evidence on one moving axis only: refused, naming the other.
        let partial = Evidence {
            axes: vec![x, axis("y", 1.0, estimate(0.5, 1.0, true))],
            baseline_error: Some(0.5),
        };
        assert_eq!(
            certify(&partial),
            Err(Refusal::PartialModule { axis: "y".into() })
        );
    }

    #[test]
    fn a_peak_on_the_band_edge_is_flagged() {
        for (omega, flagged) in [
            (3.0, true),
            (2.98, true),
            (0.3, true),
            (0.32, true),
            (2.9, false),
            (1.0, false),
        ] {
            let evidence = Evidence {
                axes: vec![axis("x", 1.0, estimate(0.1, omega, true))],
                baseline_error: Some(1.0),
            };
            let c = certify(&evidence).unwrap();
            assert_eq!(c.peak_on_band_edge, flagged, "{omega}");
            assert_eq!(
                c.reasons
                    .iter()
                    .any(|r| r.contains("the bound depends on the choice of W")),
                flagged
            );
            assert_eq!(c.verdict, Verdict::GuaranteedPositive);
        }
    }

    #[test]
    fn logs_are_checked_sample_by_sample() {
        let dt = 0.01;
        let wanted: Vec<f64> = (0..1000).map(|k| 0.25 * (k as f64 * dt).sin()).collect();
        let time: Vec<f64> = (0..1000).map(|k| k as f64 * dt).collect();
        assert_eq!(check_logged_trajectory(&time, &wanted, &wanted, dt), Ok(()));
        // Same norm, different signal: refused where they part.
        let shifted: Vec<f64> = (0..1000)
            .map(|k| 0.25 * (k as f64 * dt + 0.5).sin())
            .collect();
        let error = check_logged_trajectory(&time, &shifted, &wanted, dt).unwrap_err();
        assert!(
            matches!(&error, LogMismatch::Differs { time, .. } if time == "0"),
            "{error}"
        );
        // Within tolerance: rounding to 1 µm and a small offset are accepted.
        let rounded: Vec<f64> = wanted
            .iter()
            .map(|v| (v * 1e6).round() / 1e6 + 0.002)
            .collect();
        assert_eq!(
            check_logged_trajectory(&time, &rounded, &wanted, dt),
            Ok(())
        );
        // At another rate, interpolated.
        let coarse_t: Vec<f64> = (0..500).map(|k| k as f64 * 0.02).collect();
        let coarse: Vec<f64> = coarse_t.iter().map(|t| 0.25 * t.sin()).collect();
        assert_eq!(
            check_logged_trajectory(&coarse_t, &coarse, &wanted, dt),
            Ok(())
        );
        // Too short or too long.
        assert!(matches!(
            check_logged_trajectory(&time[..500], &wanted[..500], &wanted, dt),
            Err(LogMismatch::Coverage { .. })
        ));
        let long: Vec<f64> = (0..2000).map(|k| k as f64 * dt).collect();
        let long_y: Vec<f64> = long.iter().map(|t| 0.25 * t.sin()).collect();
        assert!(matches!(
            check_logged_trajectory(&long, &long_y, &wanted, dt),
            Err(LogMismatch::Coverage { .. })
        ));
        assert!(check_logged_trajectory(&[], &[], &wanted, dt).is_err());
        let mut nan = wanted.clone();
        nan[10] = f64::NAN;
        assert!(check_logged_trajectory(&time, &nan, &wanted, dt).is_err());
    }

    #[test]
    fn a_trajectory_outside_the_band_is_not_certified() {
        let dt = 0.01;
        // 60 s of 0.25 sin(ωt), faded in and out over 5 s (a smooth onset and end).
        let flown = |omega: f64| -> Vec<f64> {
            (0..6000)
                .map(|k| {
                    let t = k as f64 * dt;
                    let fade = (t / 5.0).min((60.0 - t) / 5.0).clamp(0.0, 1.0);
                    let ramp = fade * fade * (3.0 - 2.0 * fade);
                    0.25 * ramp * (omega * t).sin()
                })
                .collect()
        };
        let band = (0.3, 3.0);
        let decide = |samples: &[f64]| {
            let fraction = energy_outside_band("x", samples, dt, band).unwrap();
            let mut x = axis("x", two(samples, dt), estimate(0.1, 1.0, true));
            x.spectrum = Some(signal_spectrum("x", samples, dt, band, |_| 0.1, None).unwrap());
            assert_eq!(x.spectrum.unwrap().energy_outside, fraction);
            (
                fraction,
                certify(&Evidence {
                    axes: vec![x],
                    baseline_error: Some(1.0),
                })
                .unwrap(),
            )
        };
        // Inside W: decided as before (Remark 1), its fraction reported.
        let (inside, c) = decide(&flown(1.0));
        assert!(inside < MAX_ENERGY_OUTSIDE_BAND, "{inside}");
        assert_eq!(c.verdict, Verdict::GuaranteedPositive);
        assert_eq!(c.energy_outside_band["x"], inside);
        assert!(!c.reasons.iter().any(|r| r.contains("outside W")));
        // At ω = 0.25 rad/s with W = [0.3, 3]: not certified, the share named.
        let (below, c) = decide(&flown(0.25));
        assert!(below > 0.5, "{below}");
        assert_eq!(c.verdict, Verdict::NotCertified);
        let reason = c
            .reasons
            .iter()
            .find(|r| r.starts_with("not certified: y_d has "))
            .unwrap();
        assert!(
            reason.contains(&format!(
                "{} % of its energy outside W = [0.3, 3] rad/s",
                significant_percent(below)
            )),
            "{reason}"
        );
        // Without a spectrum the rule cannot apply, and a reason says so.
        let mut unknown = axis("x", 1.0, estimate(0.1, 1.0, true));
        unknown.spectrum = None;
        let c = certify(&Evidence {
            axes: vec![unknown],
            baseline_error: Some(1.0),
        })
        .unwrap();
        assert!(c.reasons.iter().any(|r| r.contains("was not given")));
        assert_eq!(c.verdict, Verdict::NotCertified);
        // Out of range, and a band above Nyquist: refused.
        let mut bad = axis("x", 1.0, estimate(0.1, 1.0, true));
        if let Some(s) = bad.spectrum.as_mut() {
            s.energy_outside = f64::NAN;
        }
        assert!(certify(&Evidence {
            axes: vec![bad],
            baseline_error: Some(1.0),
        })
        .is_err());
        assert!(matches!(
            energy_outside_band("x", &[1.0; 10], 10.0, band),
            Err(Refusal::Spectrum { .. })
        ));
        assert_eq!(significant_percent(0.0123456), "1.23");
        assert_eq!(significant_percent(0.5), "50.0");
    }

    fn two(samples: &[f64], dt: f64) -> f64 {
        (samples.iter().map(|v| v * v).sum::<f64>() * dt).sqrt()
    }
}
