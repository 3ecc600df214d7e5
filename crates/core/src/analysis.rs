//! Exact analysis of a source/target pair with known models: Theorem 1's preconditions, ‖E_{t,s}‖∞
//! and ‖E_{s,t}‖∞ (the asymmetry), the band supremum, the ν-gap, and, given a desired trajectory,
//! the bound, the baseline error, the error with the exact inverse and Remark 1's verdict.

use serde::Serialize;
use shareguard_lti::{
    band_sup, nu_gap, simulate, two_norm, BandSupremum, ErrorSystem, LinfNorm, LtiError,
    NormOptions, NuGap, Theorem1Check, TransferFunction,
};

use crate::limits::{MAX_DELAY_S, MAX_POLYNOMIAL_DEGREE};
use crate::{Certificate, Trajectory};

/// The smallest |c| of a non-zero coefficient of a system as written.
pub const MIN_COEFFICIENT_MAGNITUDE: f64 = 1e-150;
/// The largest |c| of a coefficient of a system as written.
pub const MAX_COEFFICIENT_MAGNITUDE: f64 = 1e150;
/// The largest ratio of the largest to the smallest non-zero |c| over a system's numerator and
/// denominator together: it bounds the gain and the root magnitudes, and the products the analysis
/// forms (E, the Padé models, the ν-gap's 1 + G₂~G₁) then stay far from overflow and underflow.
pub const MAX_COEFFICIENT_SPREAD: f64 = 1e60;
/// Estimated relative accuracy of computed poles or zeros above which a system is reported as
/// ill-conditioned (its roots print with six digits).
pub const ROOT_ACCURACY_WARNING: f64 = 1e-6;

/// A system refused at the boundary: `key` is `num`, `den` or `delay`, `message` says why and
/// what is valid.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct InvalidSystem {
    pub key: &'static str,
    pub message: String,
}

fn invalid_system<T>(key: &'static str, message: impl Into<String>) -> Result<T, InvalidSystem> {
    Err(InvalidSystem {
        key,
        message: message.into(),
    })
}

/// A baseline system as a user writes it (coefficients highest power first, delay in s), checked
/// against the documented ranges before any analysis: at most MAX_POLYNOMIAL_DEGREE + 1
/// coefficients each; every coefficient finite and 0 or of magnitude in
/// [MIN_COEFFICIENT_MAGNITUDE, MAX_COEFFICIENT_MAGNITUDE]; the non-zero ones of num and den
/// together within MAX_COEFFICIENT_SPREAD of each other; num not identically zero (the source's
/// module is its inverse); den's leading coefficient non-zero; proper; 0 ≤ delay ≤ MAX_DELAY_S.
pub fn check_system(
    num: &[f64],
    den: &[f64],
    delay: f64,
) -> Result<TransferFunction, InvalidSystem> {
    let mut smallest = f64::INFINITY;
    let mut largest = 0.0f64;
    for (key, coefficients) in [("num", num), ("den", den)] {
        if coefficients.is_empty() {
            return invalid_system(
                key,
                "no coefficients: give at least one, highest power first",
            );
        }
        if coefficients.len() > MAX_POLYNOMIAL_DEGREE + 1 {
            return invalid_system(
                key,
                format!(
                    "{} coefficients: the degree may be at most {MAX_POLYNOMIAL_DEGREE} ({} coefficients)",
                    coefficients.len(),
                    MAX_POLYNOMIAL_DEGREE + 1
                ),
            );
        }
        for (i, &c) in coefficients.iter().enumerate() {
            let magnitude = c.abs();
            let valid = c.is_finite()
                && (c == 0.0
                    || (MIN_COEFFICIENT_MAGNITUDE..=MAX_COEFFICIENT_MAGNITUDE)
                        .contains(&magnitude));
            if !valid {
                let problem = if c.is_finite() {
                    "is out of range"
                } else {
                    "is not finite"
                };
                return invalid_system(
                    key,
                    format!(
                        "coefficient {} ({}) {problem}: give 0 or a finite number of magnitude {MIN_COEFFICIENT_MAGNITUDE:e} to {MAX_COEFFICIENT_MAGNITUDE:e}",
                        i + 1,
                        crate::settings::number(c)
                    ),
                );
            }
            if c != 0.0 {
                smallest = smallest.min(magnitude);
                largest = largest.max(magnitude);
            }
        }
    }
    if num.iter().all(|&c| c == 0.0) {
        return invalid_system(
            "num",
            "the system is identically zero: it has no inverse and no output; give a non-zero numerator",
        );
    }
    if den[0] == 0.0 {
        return invalid_system(
            "den",
            "the leading coefficient is zero: remove it or give the intended highest-power coefficient",
        );
    }
    if largest / smallest > MAX_COEFFICIENT_SPREAD {
        return invalid_system(
            "den",
            format!(
                "the non-zero coefficients of num and den span {:.1e} (largest/smallest), beyond {MAX_COEFFICIENT_SPREAD:e}: rescale the time unit or the gain",
                largest / smallest
            ),
        );
    }
    if !(delay.is_finite() && (0.0..=MAX_DELAY_S).contains(&delay)) {
        return invalid_system(
            "delay",
            format!(
                "{} s is not a valid delay: give a finite delay from 0 to {MAX_DELAY_S} s",
                crate::settings::number(delay)
            ),
        );
    }
    TransferFunction::new(num, den, delay).map_err(|e| {
        let key = match e {
            LtiError::Improper { .. } => "num",
            _ => "den",
        };
        InvalidSystem {
            key,
            message: e.to_string(),
        }
    })
}

/// Settings of a pair analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairOptions {
    /// Padé order for net delays in the Hamiltonian norm and the ν-gap (1 to 10).
    pub pade_order: usize,
    pub norm: NormOptions,
    /// W = [ω_min, ω_max] in rad/s, for the band supremum with the exact delay.
    pub band: Option<(f64, f64)>,
    /// Δt of the trajectory simulations, in seconds.
    pub sample_period: f64,
}

impl Default for PairOptions {
    fn default() -> Self {
        Self {
            pade_order: 3,
            norm: NormOptions::default(),
            band: None,
            sample_period: 1e-3,
        }
    }
}

/// What the analysis says about one system.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SystemSummary {
    pub name: String,
    /// Poles and zeros as [re, im].
    pub poles: Vec<[f64; 2]>,
    pub zeros: Vec<[f64; 2]>,
    pub relative_degree: isize,
    pub stable: bool,
    pub minimum_phase: bool,
    pub delay_s: f64,
    /// G(0), `None` with a pole at the origin.
    pub dc_gain: Option<f64>,
    /// Ill-conditioned poles or zeros (repeated or clustered roots), one sentence each.
    pub warnings: Vec<String>,
}

impl SystemSummary {
    pub fn new(name: &str, g: &TransferFunction) -> Self {
        let pairs =
            |roots: Vec<shareguard_lti::Complex64>| roots.iter().map(|z| [z.re, z.im]).collect();
        let mut warnings = Vec::new();
        for (what, accuracy) in [("poles", g.pole_accuracy()), ("zeros", g.zero_accuracy())] {
            if accuracy.is_nan() || accuracy > ROOT_ACCURACY_WARNING {
                warnings.push(format!(
                    "the {what} of `{name}` are ill-conditioned (repeated or clustered roots): computed to about {} relative only, so their printed digits, stability and phase properties may be wrong; a root of multiplicity m is known only to about ε^(1/m)",
                    if accuracy.is_finite() { format!("{accuracy:.0e}") } else { "no digit".into() }
                ));
            }
        }
        Self {
            name: name.to_string(),
            poles: pairs(g.poles()),
            zeros: pairs(g.zeros()),
            relative_degree: g.relative_degree(),
            stable: g.is_stable(),
            minimum_phase: g.is_minimum_phase(),
            delay_s: g.delay(),
            dc_gain: g.dc_gain().filter(|v| v.is_finite()),
            warnings,
        }
    }
}

/// ‖E‖∞ of one direction, or why it is infinite.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum NormOutcome {
    Finite {
        #[serde(flatten)]
        norm: LinfNorm,
    },
    Infinite {
        reason: String,
    },
}

impl NormOutcome {
    fn from_result(result: Result<LinfNorm, LtiError>) -> Self {
        match result {
            Ok(norm) if norm.value.is_finite() => Self::Finite { norm },
            Ok(norm) => Self::Infinite {
                reason: format!("the computed value ({}) is not a finite number", norm.value),
            },
            Err(error) => Self::Infinite {
                reason: error.to_string(),
            },
        }
    }

    pub fn value(&self) -> Option<f64> {
        match self {
            Self::Finite { norm } => Some(norm.value),
            Self::Infinite { .. } => None,
        }
    }
}

/// One direction of transfer: E_{t,s} (the source's module on the target) or its reverse.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Direction {
    pub theorem1: Theorem1Check,
    /// ‖E‖∞ of the rational model (the net delay Padé-approximated when there is one).
    pub hinf_norm: NormOutcome,
    /// τ_t − τ_s of this direction, seconds (negative: the module previews y_d).
    pub net_delay_s: f64,
    /// Padé order used for the net delay in `hinf_norm`; `None` when there is no net delay.
    pub pade_order: Option<usize>,
}

/// The bound checked on one desired trajectory.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrajectoryCheck {
    /// The trajectory's name: its expression, or the file of its samples ([`Trajectory::name`]).
    pub expression: String,
    pub duration_s: f64,
    pub sample_period_s: f64,
    /// ‖y_d‖₂ = √(Σ y_d,k² Δt).
    pub desired_norm: f64,
    /// The ‖E‖∞ used in the bound: exact when there is no net delay; with one, the larger of the
    /// Padé model's norm and the exact-delay supremum over a wide band.
    pub error_norm: Option<f64>,
    /// ‖e_{t,b}‖₂ = ‖(G_t − 1) y_d‖₂ on [0, T], simulated; `None` when the simulated error is
    /// not a finite number (see `unrepresentable`).
    pub baseline_error: Option<f64>,
    /// ‖e_{t,s}‖₂ with the exact source inverse, simulated (needs r_t ≥ r_s).
    pub exact_inverse_error: Option<f64>,
    /// Bound e* = ‖E‖∞ ‖y_d‖₂ against the baseline (none when ‖E‖∞ is infinite).
    pub certificate: Option<Certificate>,
    /// Whether Theorem 1's preconditions hold, so the certificate is a guarantee.
    pub theorem_applies: bool,
    /// Why a value above is missing although it was asked for (a simulation that overflowed).
    pub unrepresentable: Vec<String>,
}

/// Everything `shareguard analyze` reports for a source against the target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairAnalysis {
    pub target: SystemSummary,
    pub source: SystemSummary,
    /// E_{t,s} = G_s⁻¹G_t − 1, the source's module on the target.
    pub forward: Direction,
    /// E_{s,t} = G_t⁻¹G_s − 1, the target's module on the source (the asymmetry).
    pub reverse: Direction,
    /// sup over the band of |E_{t,s}(jω)| with the exact delay.
    pub band_sup: Option<BandSupremum>,
    /// Why the band supremum asked for is missing (infinite, or not representable).
    pub band_sup_error: Option<String>,
    /// δ_ν(G_t, G_s), or why it could not be computed.
    pub nu_gap: Result<NuGap, String>,
    pub trajectories: Vec<TrajectoryCheck>,
    /// Everything the reader should know before trusting the numbers (ill-conditioned systems,
    /// an exact-delay norm that could not be formed), one sentence each.
    pub warnings: Vec<String>,
}

fn direction(e: &ErrorSystem, options: &PairOptions) -> Direction {
    let has_delay = e.net_delay() != 0.0;
    Direction {
        theorem1: e.theorem1(),
        hinf_norm: NormOutcome::from_result(e.linf_norm(options.pade_order, options.norm)),
        net_delay_s: e.net_delay(),
        pade_order: has_delay.then_some(options.pade_order),
    }
}

/// ‖E‖∞ with the exact net delay: the Padé model's norm, raised to the exact-delay supremum over
/// [0, 10³ × the fastest pole, zero or 1/|τ|] and, when R(∞) ≠ 0, to the limit |R(∞)| + 1 that the
/// spinning delay phase approaches.
pub fn exact_delay_norm(e: &ErrorSystem, pade_norm: f64) -> Result<f64, LtiError> {
    let tau = e.net_delay();
    if tau == 0.0 {
        return Ok(pade_norm);
    }
    let fastest = e
        .characteristic_frequencies()
        .into_iter()
        .fold(1.0 / tau.abs(), f64::max);
    let wide = e.band_supremum(0.0, 1e3 * fastest)?;
    let at_infinity = e
        .ratio()
        .high_frequency_gain()
        .map(|c| if c != 0.0 { c.abs() + 1.0 } else { 1.0 })
        .unwrap_or(f64::INFINITY);
    Ok(pade_norm.max(wide.value).max(at_infinity))
}

/// The analysis of `source` against `target`, with the given trajectories.
pub fn analyze_pair(
    target_name: &str,
    target: &TransferFunction,
    source_name: &str,
    source: &TransferFunction,
    trajectories: &[Trajectory],
    options: &PairOptions,
) -> Result<PairAnalysis, LtiError> {
    let forward_system = ErrorSystem::new(target, source)?;
    let reverse_system = ErrorSystem::new(source, target)?;
    let forward = direction(&forward_system, options);
    let reverse = direction(&reverse_system, options);
    let target_summary = SystemSummary::new(target_name, target);
    let source_summary = SystemSummary::new(source_name, source);
    let mut warnings: Vec<String> = target_summary
        .warnings
        .iter()
        .chain(&source_summary.warnings)
        .cloned()
        .collect();
    let (band_sup, band_sup_error) = match options.band {
        Some((low, high))
            if forward.theorem1.reasons.iter().all(|r| {
                !matches!(r, shareguard_lti::Theorem1Violation::RelativeDegree { .. })
            }) =>
        {
            match forward_system.band_supremum(low, high) {
                Ok(b) => (Some(b), None),
                Err(e @ LtiError::InvalidBand { .. }) => return Err(e),
                Err(e) => (None, Some(e.to_string())),
            }
        }
        Some((low, high)) => {
            band_sup::check_band(low, high)?;
            (
                None,
                Some("E is improper (relative degree of the target below the source's): the supremum is infinite".into()),
            )
        }
        None => (None, None),
    };
    let nu_gap = nu_gap(target, source, options.pade_order).map_err(|e| e.to_string());
    let error_norm = match forward.hinf_norm.value() {
        Some(value) => match exact_delay_norm(&forward_system, value) {
            Ok(norm) if norm.is_finite() => Some(norm),
            Ok(_) => {
                warnings.push(
                    "the exact-delay ‖E_t,s‖∞ is infinite (|R(∞)| unbounded): no bound".into(),
                );
                None
            }
            Err(e) => {
                warnings.push(format!(
                    "the exact-delay ‖E_t,s‖∞ could not be formed: {e}; no bound"
                ));
                None
            }
        },
        None => None,
    };
    let proper = target.relative_degree() >= source.relative_degree();
    let mut checks = Vec::new();
    for trajectory in trajectories {
        let dt = options.sample_period;
        let desired = trajectory
            .sample(dt)
            .map_err(|_| LtiError::InvalidSamplePeriod { sample_period: dt })?;
        let desired_norm = two_norm(&desired, dt);
        let mut unrepresentable = Vec::new();
        let finite_norm = |signal: Result<Vec<f64>, LtiError>,
                           what: &str,
                           notes: &mut Vec<String>|
         -> Result<Option<f64>, LtiError> {
            match signal {
                Ok(values) => {
                    let norm = two_norm(&values, dt);
                    if norm.is_finite() {
                        Ok(Some(norm))
                    } else {
                        notes.push(format!(
                            "{what} exceeds the range of double precision (its ℓ₂ norm overflows)"
                        ));
                        Ok(None)
                    }
                }
                Err(LtiError::NonFiniteSignal { index }) => {
                    notes.push(format!(
                        "{what} exceeds the range of double precision at t = {} s (the response grows without bound)",
                        index as f64 * dt
                    ));
                    Ok(None)
                }
                Err(e) => Err(e),
            }
        };
        let baseline = simulate(target, &desired, dt).map(|y| {
            y.iter()
                .zip(&desired)
                .map(|(y, d)| y - d)
                .collect::<Vec<f64>>()
        });
        let baseline_error =
            finite_norm(baseline, "the baseline error e_t,b", &mut unrepresentable)?;
        let exact_inverse_error = if proper {
            finite_norm(
                forward_system.simulate_error(&desired, dt),
                "the error with the exact inverse e_t,s",
                &mut unrepresentable,
            )?
        } else {
            None
        };
        let certificate = match (error_norm, baseline_error) {
            (Some(n), Some(b)) => Certificate::finite(n * desired_norm, b),
            _ => None,
        };
        checks.push(TrajectoryCheck {
            expression: trajectory.name().to_string(),
            duration_s: trajectory.duration_s(),
            sample_period_s: dt,
            desired_norm,
            error_norm,
            baseline_error,
            exact_inverse_error,
            certificate,
            theorem_applies: forward.theorem1.applies,
            unrepresentable,
        });
    }
    Ok(PairAnalysis {
        target: target_summary,
        source: source_summary,
        forward,
        reverse,
        band_sup,
        band_sup_error,
        nu_gap,
        trajectories: checks,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn first_order_pair_bound_and_asymmetry() {
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let y = crate::SumOfSinusoids::parse("0.25*sin(4*t)", 10.0).unwrap();
        let options = PairOptions {
            band: Some((0.1, 20.0)),
            ..PairOptions::default()
        };
        let a = analyze_pair("slow", &target, "fast", &source, &[y.into()], &options).unwrap();
        assert_relative_eq!(
            a.forward.hinf_norm.value().unwrap(),
            0.6,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            a.reverse.hinf_norm.value().unwrap(),
            1.5,
            max_relative = 1e-12
        );
        let check = &a.trajectories[0];
        let certificate = check.certificate.unwrap();
        assert!(check.exact_inverse_error.unwrap() <= certificate.bound);
        assert_relative_eq!(
            check.exact_inverse_error.unwrap(),
            0.6 * check.baseline_error.unwrap(),
            max_relative = 1e-9
        );
        assert_eq!(certificate.verdict, crate::Verdict::GuaranteedPositive);
        assert!(a.band_sup.unwrap().value < 0.6);
    }

    #[test]
    fn delayed_pair_uses_the_exact_delay_in_the_bound() {
        let target = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.25, 1.0], 0.0).unwrap();
        let y = crate::SumOfSinusoids::parse("0.25*sin(1.087*t) + 0.1*sin(3*t)", 20.0).unwrap();
        let a = analyze_pair(
            "t",
            &target,
            "s",
            &source,
            &[y.into()],
            &PairOptions::default(),
        )
        .unwrap();
        assert!(a.forward.theorem1.applies);
        assert!(!a.reverse.theorem1.applies);
        assert_eq!(a.forward.pade_order, Some(3));
        let check = &a.trajectories[0];
        assert!(check.error_norm.unwrap() >= a.forward.hinf_norm.value().unwrap());
        assert!(check.exact_inverse_error.unwrap() <= check.certificate.unwrap().bound);
    }

    #[test]
    fn systems_beyond_the_documented_ranges_name_their_key() {
        // Issue 11, items 18, 19 and 20.
        let key = |num: &[f64], den: &[f64], delay: f64| {
            check_system(num, den, delay).map(|_| ()).map_err(|e| e.key)
        };
        assert_eq!(key(&[1.0], &[0.5, 1.0], 0.05), Ok(()));
        assert_eq!(key(&[1e300], &[1e-300, 1.0], 0.0), Err("num"));
        assert_eq!(key(&[1.0], &[1e-300, 1.0], 0.0), Err("den"));
        assert_eq!(
            key(&[1e100], &[1e-100, 1.0], 0.0),
            Err("den"),
            "spread 1e200"
        );
        assert_eq!(key(&[1.0], &[0.5, 1.0], 1e300), Err("delay"));
        assert_eq!(key(&[1.0], &[0.5, 1.0], -0.1), Err("delay"));
        assert_eq!(key(&[1.0], &[0.5, 1.0], f64::NAN), Err("delay"));
        assert_eq!(key(&[0.0], &[0.5, 1.0], 0.0), Err("num"));
        assert_eq!(key(&[0.0, 0.0], &[0.5, 1.0], 0.0), Err("num"));
        assert_eq!(key(&[1.0, 2.0, 3.0], &[0.5, 1.0], 0.0), Err("num"));
        assert_eq!(key(&[1.0], &[0.0, 1.0], 0.0), Err("den"));
        assert_eq!(key(&[], &[1.0], 0.0), Err("num"));
        assert_eq!(key(&[f64::INFINITY], &[1.0], 0.0), Err("num"));
        let degree = |n: usize| {
            let den = shareguard_lti::Polynomial::from_roots(&vec![
                shareguard_lti::Complex64::new(
                    -1.0, 0.0
                );
                n
            ]);
            key(&[1.0], den.coefficients(), 0.0)
        };
        assert_eq!(degree(MAX_POLYNOMIAL_DEGREE), Ok(()));
        assert_eq!(degree(MAX_POLYNOMIAL_DEGREE + 1), Err("den"));
    }

    #[test]
    fn identical_high_order_systems_warn_and_are_at_nu_gap_zero() {
        // Issue 11, item 19: (s+1)^30 against itself.
        let den =
            shareguard_lti::Polynomial::from_roots(&vec![
                shareguard_lti::Complex64::new(-1.0, 0.0);
                30
            ]);
        let g = check_system(&[1.0], den.coefficients(), 0.0).unwrap();
        let a = analyze_pair("t", &g, "s", &g, &[], &PairOptions::default()).unwrap();
        let gap = a.nu_gap.as_ref().unwrap();
        assert!(gap.winding_condition && gap.value == 0.0, "{gap:?}");
        assert!(
            a.warnings
                .iter()
                .any(|w| w.contains("poles of `t`") && w.contains("ill-conditioned")),
            "{:?}",
            a.warnings
        );
        assert_eq!(a.forward.hinf_norm.value(), Some(0.0));
        let simple = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        assert!(SystemSummary::new("a", &simple).warnings.is_empty());
    }

    #[test]
    fn an_unstable_target_over_a_long_trajectory_reports_why_values_are_missing() {
        // e^{3600 t} overflows: no inf reaches the check, a reason does.
        let target = TransferFunction::new(&[1.0], &[1.0, -1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[1.0, 1.0], 0.0).unwrap();
        let y = crate::SumOfSinusoids::parse("sin(t)", 3600.0).unwrap();
        let options = PairOptions {
            sample_period: 0.01,
            ..PairOptions::default()
        };
        let a = analyze_pair("t", &target, "s", &source, &[y.into()], &options).unwrap();
        let check = &a.trajectories[0];
        assert_eq!(check.baseline_error, None);
        assert!(check.certificate.is_none());
        assert!(!check.unrepresentable.is_empty(), "{check:?}");
        assert!(check.desired_norm.is_finite());
    }
}
