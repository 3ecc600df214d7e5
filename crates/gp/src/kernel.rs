//! Stationary kernels on a 1-D input, k(u, u') = a · ρ(|u − u'|/ℓ), with a the signal variance.

use serde::{Deserialize, Serialize};

/// The correlation function ρ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// ρ(d) = (1 + √5 d + 5d²/3) e^{−√5 d}: twice differentiable sample paths.
    Matern52,
    /// ρ(d) = e^{−d²/2}: infinitely differentiable sample paths.
    SquaredExponential,
}

/// Kernel hyperparameters and the Gaussian noise variance of the observations.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hyperparameters {
    /// a, the prior variance of f (units of y²).
    pub amplitude: f64,
    /// ℓ, in units of the input u.
    pub length_scale: f64,
    /// σ_n², the observation noise variance (units of y²).
    pub noise_variance: f64,
}

impl Hyperparameters {
    pub fn is_valid(&self) -> bool {
        [self.amplitude, self.length_scale, self.noise_variance]
            .iter()
            .all(|v| v.is_finite() && *v > 0.0)
    }

    /// (ln a, ln ℓ, ln σ_n²), the coordinates of the fit.
    pub fn to_log(&self) -> [f64; 3] {
        [
            self.amplitude.ln(),
            self.length_scale.ln(),
            self.noise_variance.ln(),
        ]
    }

    pub fn from_log(theta: [f64; 3]) -> Self {
        Self {
            amplitude: theta[0].exp(),
            length_scale: theta[1].exp(),
            noise_variance: theta[2].exp(),
        }
    }
}

pub(crate) const SQRT5: f64 = 2.236_067_977_499_79;

impl Kernel {
    /// k(u, v).
    pub fn covariance(&self, hp: &Hyperparameters, u: f64, v: f64) -> f64 {
        hp.amplitude * self.correlation((u - v).abs() / hp.length_scale)
    }

    /// ρ(d), d = r/ℓ ≥ 0.
    pub fn correlation(&self, d: f64) -> f64 {
        match self {
            Self::Matern52 => {
                let q = SQRT5 * d;
                (1.0 + q + q * q / 3.0) * (-q).exp()
            }
            Self::SquaredExponential => (-0.5 * d * d).exp(),
        }
    }

    /// (k(u, v), ∂k/∂ln ℓ at u, v), sharing one exponential.
    pub fn covariance_and_d_log_length(&self, hp: &Hyperparameters, u: f64, v: f64) -> (f64, f64) {
        let d = (u - v).abs() / hp.length_scale;
        match self {
            Self::Matern52 => {
                let q = SQRT5 * d;
                matern52_terms(hp.amplitude, q, (-q).exp())
            }
            Self::SquaredExponential => {
                let e = hp.amplitude * (-0.5 * d * d).exp();
                (e, d * d * e)
            }
        }
    }

    /// ∂k/∂ln ℓ at u, v.
    pub fn covariance_d_log_length(&self, hp: &Hyperparameters, u: f64, v: f64) -> f64 {
        let d = (u - v).abs() / hp.length_scale;
        match self {
            Self::Matern52 => {
                let q = SQRT5 * d;
                hp.amplitude * q * q * (1.0 + q) / 3.0 * (-q).exp()
            }
            Self::SquaredExponential => hp.amplitude * d * d * (-0.5 * d * d).exp(),
        }
    }
}

/// Matérn 5/2 at q = √5 r/ℓ from e = e^{−q}: (a(1 + q + q²/3)e, ∂/∂ln ℓ = a q²(1 + q)e/3).
pub(crate) fn matern52_terms(amplitude: f64, q: f64, e: f64) -> (f64, f64) {
    let e = amplitude * e;
    ((1.0 + q + q * q / 3.0) * e, q * q * (1.0 + q) / 3.0 * e)
}

/// Largest c·(span of the points) for which e^{−c|u − v|} is taken from per-point factors: the
/// factors' exponents carry a rounding error of about that many ulps.
const MAX_SPLIT_EXPONENT: f64 = 40.0;

/// e^{−c|u − v|} = e^{−c(u − o)} · e^{c(v − o)} for u ≥ v: two exponentials per point instead of
/// one per pair (Matérn 5/2's e^{−√5 r/ℓ}).
pub(crate) struct SplitExponential {
    /// Per point: (u, e^{−c(u − o)}, e^{c(u − o)}).
    factors: Vec<(f64, f64, f64)>,
}

impl SplitExponential {
    /// `None` when c·|u − o| is too large for the factors to be accurate (then exponentiate pairs).
    pub(crate) fn new(rate: f64, points: &[f64], origin: f64) -> Option<Self> {
        let span = points
            .iter()
            .fold(0.0f64, |m, &u| m.max((u - origin).abs()));
        (rate * span <= MAX_SPLIT_EXPONENT).then(|| Self {
            factors: points
                .iter()
                .map(|&u| {
                    let e = (-rate * (u - origin)).exp();
                    (u, e, 1.0 / e)
                })
                .collect(),
        })
    }

    /// e^{−c|uᵢ − vⱼ|}, uᵢ point i of `self` and vⱼ point j of `other` (same c and origin).
    pub(crate) fn between(&self, i: usize, other: &Self, j: usize) -> f64 {
        let (u, u_down, u_up) = self.factors[i];
        let (v, v_down, v_up) = other.factors[j];
        if u >= v {
            u_down * v_up
        } else {
            v_down * u_up
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_exponential_equals_the_direct_one_and_refuses_large_spans() {
        let points = [0.1, 3.7, 20.0, 7.25, 7.25, 12.0];
        let grid = [0.1, 5.0, 19.9, 20.0];
        let rate = SQRT5 / 2.0;
        let a = SplitExponential::new(rate, &points, points[0]).unwrap();
        let b = SplitExponential::new(rate, &grid, points[0]).unwrap();
        for (i, u) in points.iter().enumerate() {
            for (j, v) in grid.iter().enumerate() {
                let direct = (-rate * (u - v).abs()).exp();
                let split = a.between(i, &b, j);
                assert!((split - direct).abs() <= 1e-13 * direct, "{u} {v}");
            }
        }
        assert!(SplitExponential::new(SQRT5 / 0.5, &points, points[0]).is_none());
    }

    #[test]
    fn derivative_matches_finite_difference() {
        for kernel in [Kernel::Matern52, Kernel::SquaredExponential] {
            let hp = Hyperparameters {
                amplitude: 1.7,
                length_scale: 0.8,
                noise_variance: 1e-4,
            };
            let h: f64 = 1e-6;
            let mut up = hp;
            up.length_scale *= h.exp();
            let mut down = hp;
            down.length_scale *= (-h).exp();
            let numeric =
                (kernel.covariance(&up, 0.3, 1.1) - kernel.covariance(&down, 0.3, 1.1)) / (2.0 * h);
            let analytic = kernel.covariance_d_log_length(&hp, 0.3, 1.1);
            let (k, dk) = kernel.covariance_and_d_log_length(&hp, 0.3, 1.1);
            assert!(
                (k - kernel.covariance(&hp, 0.3, 1.1)).abs() < 1e-15
                    && (dk - analytic).abs() < 1e-15
            );
            assert!(
                (numeric - analytic).abs() < 1e-8,
                "{kernel:?}: {numeric} vs {analytic}"
            );
            assert_eq!(kernel.covariance(&hp, 2.0, 2.0), 1.7);
        }
    }
}
