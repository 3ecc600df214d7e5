//! The error system of Theorem 1, E_{t,s}(s) = G_s(s)⁻¹ G_t(s) − 1, from the desired output y_d to
//! the target's tracking error when the source's exact inverse is pre-cascaded to the target.

use num_complex::Complex64;
use serde::Serialize;

use crate::band_sup::{self, BandSupremum};
use crate::{
    linf_norm, simulate, FrequencyResponse, LinfNorm, LtiError, NormOptions, TransferFunction,
};

/// E_{t,s} = R − 1 with R = G_s⁻¹ G_t = (N_t D_s)/(D_t N_s) · e^{−s(τ_t − τ_s)}.
///
/// The net delay τ_t − τ_s may be negative: a preview, the inverse module reading y_d ahead.
/// Frequency responses use it exactly; the Hamiltonian norm uses a Padé approximant of it.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorSystem {
    target: TransferFunction,
    source: TransferFunction,
    ratio: TransferFunction,
}

/// Why Theorem 1 does not apply to a pair.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Theorem1Violation {
    /// (A1): the target baseline system has poles outside the open left half-plane.
    TargetUnstable { poles: Vec<[f64; 2]> },
    /// (A1): the target's inverse is unstable (zeros outside the open left half-plane).
    TargetNonMinimumPhase { zeros: Vec<[f64; 2]> },
    /// (A1): the source baseline system is unstable.
    SourceUnstable { poles: Vec<[f64; 2]> },
    /// (A1): the source's inverse, the transferred module, is unstable.
    SourceNonMinimumPhase { zeros: Vec<[f64; 2]> },
    /// r_t < r_s: E is improper and the bound is infinite.
    RelativeDegree { target: isize, source: isize },
}

impl std::fmt::Display for Theorem1Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let list = |roots: &[[f64; 2]]| {
            roots
                .iter()
                .map(|[re, im]| format_complex(Complex64::new(*re, *im)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            Self::TargetUnstable { poles } => {
                write!(f, "(A1) the target is unstable: poles {}", list(poles))
            }
            Self::TargetNonMinimumPhase { zeros } => write!(
                f,
                "(A1) the target is non-minimum-phase (its inverse is unstable): zeros {}",
                list(zeros)
            ),
            Self::SourceUnstable { poles } => {
                write!(f, "(A1) the source is unstable: poles {}", list(poles))
            }
            Self::SourceNonMinimumPhase { zeros } => write!(
                f,
                "(A1) the source is non-minimum-phase (its inverse module is unstable): zeros {}",
                list(zeros)
            ),
            Self::RelativeDegree { target, source } => write!(
                f,
                "relative degree of the target ({target}) is below the source's ({source}): E is improper, the bound infinite"
            ),
        }
    }
}

/// Whether Theorem 1 applies, and every reason it does not.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Theorem1Check {
    pub applies: bool,
    pub reasons: Vec<Theorem1Violation>,
}

/// `a ± bj` with six significant digits.
pub fn format_complex(z: Complex64) -> String {
    if z.im == 0.0 {
        format!("{:.6}", z.re)
    } else if z.im > 0.0 {
        format!("{:.6}+{:.6}j", z.re, z.im)
    } else {
        format!("{:.6}-{:.6}j", z.re, -z.im)
    }
}

fn pairs(roots: impl IntoIterator<Item = Complex64>) -> Vec<[f64; 2]> {
    roots.into_iter().map(|z| [z.re, z.im]).collect()
}

fn outside_left_half_plane(roots: Vec<Complex64>) -> Vec<Complex64> {
    roots
        .into_iter()
        .filter(|z| z.re >= 0.0 || z.re.is_nan() || crate::transfer_function::on_imaginary_axis(*z))
        .collect()
}

impl ErrorSystem {
    /// E_{t,s} for a target and a source; the source must not be identically zero. R is formed
    /// from both systems scaled by powers of two ([`TransferFunction::normalized`]): the same R,
    /// exactly, with coefficients far from overflow.
    pub fn new(target: &TransferFunction, source: &TransferFunction) -> Result<Self, LtiError> {
        let ratio = source
            .normalized()
            .inverse()?
            .series(&target.normalized())
            .normalized();
        Ok(Self {
            target: target.clone(),
            source: source.clone(),
            ratio,
        })
    }

    pub fn target(&self) -> &TransferFunction {
        &self.target
    }

    pub fn source(&self) -> &TransferFunction {
        &self.source
    }

    /// R = G_s⁻¹ G_t, the map y_d → y_a with the exact source inverse pre-cascaded.
    pub fn ratio(&self) -> &TransferFunction {
        &self.ratio
    }

    /// τ_t − τ_s in seconds (negative: a preview).
    pub fn net_delay(&self) -> f64 {
        self.ratio.delay()
    }

    /// (A1) for both systems and r_t ≥ r_s.
    pub fn theorem1(&self) -> Theorem1Check {
        let mut reasons = Vec::new();
        let checks = [
            (&self.target, true, true),
            (&self.target, false, true),
            (&self.source, true, false),
            (&self.source, false, false),
        ];
        for (system, poles, is_target) in checks {
            let bad = if poles {
                outside_left_half_plane(system.poles())
            } else if system.is_zero() {
                Vec::new()
            } else {
                outside_left_half_plane(system.zeros())
            };
            if bad.is_empty() {
                continue;
            }
            let roots = pairs(bad);
            reasons.push(match (poles, is_target) {
                (true, true) => Theorem1Violation::TargetUnstable { poles: roots },
                (false, true) => Theorem1Violation::TargetNonMinimumPhase { zeros: roots },
                (true, false) => Theorem1Violation::SourceUnstable { poles: roots },
                (false, false) => Theorem1Violation::SourceNonMinimumPhase { zeros: roots },
            });
        }
        let (r_t, r_s) = (self.target.relative_degree(), self.source.relative_degree());
        if r_t < r_s {
            reasons.push(Theorem1Violation::RelativeDegree {
                target: r_t,
                source: r_s,
            });
        }
        Theorem1Check {
            applies: reasons.is_empty(),
            reasons,
        }
    }

    /// The rational model of E with the net delay replaced by its Padé approximant of `pade_order`
    /// (exact when there is no net delay).
    pub fn rational(&self, pade_order: usize) -> Result<TransferFunction, LtiError> {
        self.ratio
            .with_pade(pade_order)?
            .normalized()
            .difference(&TransferFunction::gain(1.0))
    }

    /// ‖E‖∞ (L∞ when E's rational model is unstable) of the Padé-rational model.
    pub fn linf_norm(&self, pade_order: usize, options: NormOptions) -> Result<LinfNorm, LtiError> {
        linf_norm(&self.rational(pade_order)?, options)
    }

    /// Frequencies worth a grid point: the magnitudes of the poles and zeros of R.
    pub fn characteristic_frequencies(&self) -> Vec<f64> {
        let mut roots = self.ratio.poles();
        roots.extend(self.ratio.zeros());
        roots
            .iter()
            .flat_map(|z| [z.norm(), z.im.abs()])
            .filter(|w| w.is_finite() && *w > 0.0)
            .collect()
    }

    /// sup_{ω∈[low, high]} |E(jω)| with the exact net delay; the grid is made dense enough to
    /// follow the delay's phase rotation (at least 40 points per 2π/|τ| at the top of the band).
    pub fn band_supremum(&self, low: f64, high: f64) -> Result<BandSupremum, LtiError> {
        band_sup::check_band(low, high)?;
        let decades = (high / low.max(high * 1e-6)).ln();
        let per_rotation =
            40.0 * high * self.net_delay().abs() * decades / (2.0 * std::f64::consts::PI);
        let points = (per_rotation.ceil() as usize).clamp(band_sup::DEFAULT_GRID_POINTS, 2_000_000);
        band_sup::band_supremum(self, low, high, points, &self.characteristic_frequencies())
    }

    /// The tracking error e = (R − 1) y_d sampled every `sample_period` seconds, by simulation
    /// (requires r_t ≥ r_s so that R is proper).
    pub fn simulate_error(
        &self,
        desired: &[f64],
        sample_period: f64,
    ) -> Result<Vec<f64>, LtiError> {
        let output = simulate(&self.ratio, desired, sample_period)?;
        Ok(output.iter().zip(desired).map(|(y, d)| y - d).collect())
    }
}

impl FrequencyResponse for ErrorSystem {
    fn frequency_response(&self, omega: f64) -> Complex64 {
        self.ratio.frequency_response(omega) - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn first_order_pair_closed_form() {
        // E_{t,s} = (τ_s − τ_t)/τ_t · (1 − G_t): ‖E‖∞ = |τ_s − τ_t|/τ_t at ω = ∞.
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let forward = ErrorSystem::new(&target, &source).unwrap();
        assert!(forward.theorem1().applies);
        let norm = forward.linf_norm(3, NormOptions::default()).unwrap();
        assert_relative_eq!(norm.value, 0.6, max_relative = 1e-12);
        let reverse = ErrorSystem::new(&source, &target).unwrap();
        assert_relative_eq!(
            reverse.linf_norm(3, NormOptions::default()).unwrap().value,
            1.5,
            max_relative = 1e-12
        );
        for w in [0.1, 1.0, 7.0] {
            let closed = (0.2 - 0.5) / 0.5 * (1.0 - target.frequency_response(w));
            assert_relative_eq!(
                (forward.frequency_response(w) - closed).norm(),
                0.0,
                epsilon = 1e-14
            );
        }
    }

    #[test]
    fn preconditions_are_reported() {
        let target = TransferFunction::new(&[-1.0, 1.0], &[1.0, 3.0, 2.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[1.0, 1.0, 1.0], 0.0).unwrap();
        let check = ErrorSystem::new(&target, &source).unwrap().theorem1();
        assert!(!check.applies);
        assert!(matches!(
            check.reasons[0],
            Theorem1Violation::TargetNonMinimumPhase { .. }
        ));
        assert!(matches!(
            check.reasons[1],
            Theorem1Violation::RelativeDegree {
                target: 1,
                source: 2
            }
        ));
    }

    #[test]
    fn preview_net_delay_and_exact_band_supremum() {
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.05).unwrap();
        let e = ErrorSystem::new(&target, &source).unwrap();
        assert_eq!(e.net_delay(), -0.05);
        let rational = e.rational(3).unwrap();
        assert!(!rational.is_stable());
        let norm = e.linf_norm(3, NormOptions::default()).unwrap();
        assert!(!norm.stable);
        let band = e.band_supremum(0.1, 20.0).unwrap();
        let grid = crate::log_space(0.1, 20.0, 200_001);
        let (_, grid_max) = crate::hinf_norm::grid_maximum(&e, &grid);
        assert!(band.value >= grid_max * (1.0 - 1e-12));
        assert!(band.value <= grid_max * (1.0 + 1e-6));
    }
}
