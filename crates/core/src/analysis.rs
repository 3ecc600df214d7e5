//! Exact analysis of a source/target pair with known models: Theorem 1's preconditions, ‖E_{t,s}‖∞
//! and ‖E_{s,t}‖∞ (the asymmetry), the band supremum, the ν-gap, and, given a desired trajectory,
//! the bound, the baseline error, the error with the exact inverse and Remark 1's verdict.

use serde::Serialize;
use shareguard_lti::{
    band_sup, nu_gap, simulate, two_norm, BandSupremum, ErrorSystem, LinfNorm, LtiError,
    NormOptions, NuGap, Theorem1Check, TransferFunction,
};

use crate::{Certificate, SumOfSinusoids};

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
}

impl SystemSummary {
    pub fn new(name: &str, g: &TransferFunction) -> Self {
        let pairs =
            |roots: Vec<shareguard_lti::Complex64>| roots.iter().map(|z| [z.re, z.im]).collect();
        Self {
            name: name.to_string(),
            poles: pairs(g.poles()),
            zeros: pairs(g.zeros()),
            relative_degree: g.relative_degree(),
            stable: g.is_stable(),
            minimum_phase: g.is_minimum_phase(),
            delay_s: g.delay(),
            dc_gain: g.dc_gain(),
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
            Ok(norm) => Self::Finite { norm },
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
    pub expression: String,
    pub duration_s: f64,
    pub sample_period_s: f64,
    /// ‖y_d‖₂ = √(Σ y_d,k² Δt).
    pub desired_norm: f64,
    /// The ‖E‖∞ used in the bound: exact when there is no net delay; with one, the larger of the
    /// Padé model's norm and the exact-delay supremum over a wide band.
    pub error_norm: Option<f64>,
    /// ‖e_{t,b}‖₂ = ‖(G_t − 1) y_d‖₂ on [0, T], simulated.
    pub baseline_error: f64,
    /// ‖e_{t,s}‖₂ with the exact source inverse, simulated (needs r_t ≥ r_s).
    pub exact_inverse_error: Option<f64>,
    /// Bound e* = ‖E‖∞ ‖y_d‖₂ against the baseline (none when ‖E‖∞ is infinite).
    pub certificate: Option<Certificate>,
    /// Whether Theorem 1's preconditions hold, so the certificate is a guarantee.
    pub theorem_applies: bool,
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
    /// δ_ν(G_t, G_s), or why it could not be computed.
    pub nu_gap: Result<NuGap, String>,
    pub trajectories: Vec<TrajectoryCheck>,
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
    trajectories: &[SumOfSinusoids],
    options: &PairOptions,
) -> Result<PairAnalysis, LtiError> {
    let forward_system = ErrorSystem::new(target, source)?;
    let reverse_system = ErrorSystem::new(source, target)?;
    let forward = direction(&forward_system, options);
    let reverse = direction(&reverse_system, options);
    let band_sup = match options.band {
        Some((low, high))
            if forward.theorem1.reasons.iter().all(|r| {
                !matches!(r, shareguard_lti::Theorem1Violation::RelativeDegree { .. })
            }) =>
        {
            Some(forward_system.band_supremum(low, high)?)
        }
        Some((low, high)) => {
            band_sup::check_band(low, high)?;
            None
        }
        None => None,
    };
    let nu_gap = nu_gap(target, source, options.pade_order).map_err(|e| e.to_string());
    let error_norm = match forward.hinf_norm.value() {
        Some(value) => Some(exact_delay_norm(&forward_system, value)?),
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
        let baseline: Vec<f64> = simulate(target, &desired, dt)?
            .iter()
            .zip(&desired)
            .map(|(y, d)| y - d)
            .collect();
        let baseline_error = two_norm(&baseline, dt);
        let exact_inverse_error = if proper {
            Some(two_norm(&forward_system.simulate_error(&desired, dt)?, dt))
        } else {
            None
        };
        checks.push(TrajectoryCheck {
            expression: trajectory.expression.clone(),
            duration_s: trajectory.duration_s,
            sample_period_s: dt,
            desired_norm,
            error_norm,
            baseline_error,
            exact_inverse_error,
            certificate: error_norm.map(|n| Certificate::new(n * desired_norm, baseline_error)),
            theorem_applies: forward.theorem1.applies,
        });
    }
    Ok(PairAnalysis {
        target: SystemSummary::new(target_name, target),
        source: SystemSummary::new(source_name, source),
        forward,
        reverse,
        band_sup,
        nu_gap,
        trajectories: checks,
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
        let y = SumOfSinusoids::parse("0.25*sin(4*t)", 10.0).unwrap();
        let options = PairOptions {
            band: Some((0.1, 20.0)),
            ..PairOptions::default()
        };
        let a = analyze_pair("slow", &target, "fast", &source, &[y], &options).unwrap();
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
            0.6 * check.baseline_error,
            max_relative = 1e-9
        );
        assert_eq!(certificate.verdict, crate::Verdict::GuaranteedPositive);
        assert!(a.band_sup.unwrap().value < 0.6);
    }

    #[test]
    fn delayed_pair_uses_the_exact_delay_in_the_bound() {
        let target = TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.02).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.25, 1.0], 0.0).unwrap();
        let y = SumOfSinusoids::parse("0.25*sin(1.087*t) + 0.1*sin(3*t)", 20.0).unwrap();
        let a = analyze_pair("t", &target, "s", &source, &[y], &PairOptions::default()).unwrap();
        assert!(a.forward.theorem1.applies);
        assert!(!a.reverse.theorem1.applies);
        assert_eq!(a.forward.pade_order, Some(3));
        let check = &a.trajectories[0];
        assert!(check.error_norm.unwrap() >= a.forward.hinf_norm.value().unwrap());
        assert!(check.exact_inverse_error.unwrap() <= check.certificate.unwrap().bound);
    }
}
