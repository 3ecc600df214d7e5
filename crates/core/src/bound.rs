//! Theorem 1's bound and Remark 1's verdict.

use serde::Serialize;

/// Remark 1: positive transfer is guaranteed when the bound is below the baseline error.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// e* < ‖e_{t,b}‖₂: the transferred module is guaranteed to reduce the target's error.
    GuaranteedPositive,
    /// e* ≥ ‖e_{t,b}‖₂: the bound does not decide (transfer may still turn out positive).
    NotGuaranteed,
    /// The evidence supports no verdict (an estimate not converged, no baseline error, …):
    /// given by `shareguard::soundness::certify`, never by [`Certificate::new`].
    NotCertified,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::GuaranteedPositive => "positive transfer guaranteed",
            Self::NotGuaranteed => "positive transfer not guaranteed",
            Self::NotCertified => "not certified",
        })
    }
}

/// A bound against a baseline error, both as ℓ₂ norms of sampled signals (m·√s for positions).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Certificate {
    /// e* = ‖E‖∞ ‖y_d‖₂ (or its per-axis combination).
    pub bound: f64,
    /// ‖e_{t,b}‖₂, the target's error without any module.
    pub baseline_error: f64,
    /// ‖e_{t,b}‖₂ − e*: positive when transfer is guaranteed positive.
    pub margin: f64,
    pub verdict: Verdict,
}

impl Certificate {
    pub fn new(bound: f64, baseline_error: f64) -> Self {
        let verdict = if bound < baseline_error {
            Verdict::GuaranteedPositive
        } else {
            Verdict::NotGuaranteed
        };
        Self {
            bound,
            baseline_error,
            margin: baseline_error - bound,
            verdict,
        }
    }
}

impl Certificate {
    /// [`Certificate::new`] when both norms are finite numbers, `None` otherwise: an infinite or
    /// NaN bound or baseline certifies nothing and must not be printed as a value.
    pub fn finite(bound: f64, baseline_error: f64) -> Option<Self> {
        (bound.is_finite() && baseline_error.is_finite()).then(|| Self::new(bound, baseline_error))
    }
}

/// e* = (Σ_axes (E*_axis ‖y_d,axis‖₂)²)^½, the bound on the combined 3-D error.
pub fn combined_bound(per_axis: &[(f64, f64)]) -> f64 {
    per_axis
        .iter()
        .map(|(norm, yd)| (norm * yd).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Theorem 1 for a module that is not an exact inverse. Write the module of R_s as
/// Ĝ_s⁻¹ = G_s⁻¹(1 + Δ_s), so that on its own robot it leaves e_s,s = Δ_s y_d. On the target,
/// e_t,s = G_t Ĝ_s⁻¹ y_d − y_d = E y_d + (1 + E) e_s,s, hence per axis
/// ‖e_t,s‖₂ ≤ E* ‖y_d‖₂ + (1 + E*) ‖e_s,s‖₂ (E* ≥ ‖E‖∞), and over the axes the 2-norm of those
/// terms. e_s,s is flown on the source with its own module (the source's lab knows it), so this
/// bound too is known before the module is flown on the target; it is the paper's for Δ_s = 0.
/// Slices per axis: E*, ‖y_d‖₂, ‖e_s,s‖₂.
pub fn residual_bound(e_star: &[f64], desired_norms: &[f64], residuals: &[f64]) -> f64 {
    e_star
        .iter()
        .zip(desired_norms)
        .zip(residuals)
        .map(|((e, yd), r)| (e * yd + (1.0 + e) * r).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The spectral form of one axis' bound on ‖E x‖₂ for a signal x (y_d, or the source's output z):
/// (B² + S² f ‖x‖₂²)^½, with B = ((1/2π) ∫_{±W} U² |X|² dω)^½ the in-band part
/// ([`crate::spectral::BandSpectrum::spectral_bound`], U ≥ |E| on W), f the fraction of ‖x‖₂²
/// outside W and S ≥ sup_{ω∉W} |E(jω)| (Parseval on the two parts of the axis). With U ≡ S ≡ ‖E‖∞
/// it is the paper's ‖E‖∞‖x‖₂; it is smaller whenever x's energy sits where U is below its peak.
pub fn spectral_term(in_band: f64, outside_gain: f64, fraction_outside: f64, norm: f64) -> f64 {
    (in_band * in_band + (outside_gain * norm).powi(2) * fraction_outside.clamp(0.0, 1.0)).sqrt()
}

/// The bound of a learned module from the source's side only, per axis (units of y times √s).
///
/// With z = G_s y_r the source's output under its own module (y_r = M y_d the module's reference)
/// and e_s,s = z − y_d its own residual, the target flies G_t y_r = G_t G_s⁻¹ z = (1 + E) z, so
///
/// e_t,s = (1 + E) z − y_d = E z + e_s,s,   ‖e_t,s‖₂ ≤ ‖E z‖₂ + ‖e_s,s‖₂.
///
/// Assumptions: E = G_s⁻¹G_t − 1 is stable and LTI on the signals flown (the robots' linear
/// regime), zero initial conditions (started from hover), and the module's output y_r does not
/// depend on which robot flies it (it reads y_d only). Nothing else about the module is assumed: it
/// need not be an inverse at all. When z is not flown but predicted, ẑ = Ĝ_s y_r from a model Ĝ_s
/// identified on the source's own baseline data, with δ ≥ ‖z − ẑ‖₂ (the model's error on this
/// y_r), then ‖E z‖₂ ≤ ‖E ẑ‖₂ + S δ and ‖e_s,s‖₂ ≤ ‖ẑ − y_d‖₂ + δ, S ≥ sup_ω |E(jω)|:
///
/// ‖e_t,s‖₂ ≤ `output_term` + S δ + `residual` + δ,
///
/// `output_term` ≥ ‖E ẑ‖₂ ([`spectral_term`] of ẑ), `residual` = ‖ẑ − y_d‖₂ (or the measured
/// ‖e_s,s‖₂ with δ = 0). Against [`residual_bound`], which is E*‖y_d‖₂ + (1 + E*)‖e_s,s‖₂: since
/// z = y_d + e_s,s, ‖E z‖₂ ≤ E*(‖y_d‖₂ + ‖e_s,s‖₂), so this bound is never larger for δ = 0, and it
/// follows the spectrum of z where that one takes the supremum. It is attained when E z and e_s,s
/// are aligned (a sinusoid at ω with E(jω) and the module's relative error real and positive).
pub fn module_bound(output_term: f64, residual: f64, model_error: f64, outside_gain: f64) -> f64 {
    output_term + outside_gain * model_error + residual + model_error
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdict_follows_remark_one() {
        let c = Certificate::new(0.3, 0.5);
        assert_eq!(c.verdict, Verdict::GuaranteedPositive);
        assert!((c.margin - 0.2).abs() < 1e-15);
        assert_eq!(Certificate::new(0.5, 0.5).verdict, Verdict::NotGuaranteed);
        assert_eq!(combined_bound(&[(1.0, 3.0), (2.0, 2.0)]), 5.0);
        assert_eq!(Certificate::finite(0.3, 0.5), Some(c));
        assert_eq!(Certificate::finite(f64::INFINITY, 0.5), None);
        assert_eq!(Certificate::finite(0.3, f64::NAN), None);
    }
}
