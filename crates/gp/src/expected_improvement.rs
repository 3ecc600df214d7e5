//! Expected improvement for maximisation, eq. (5) of the paper.

use statrs::function::erf::erfc;

/// EI = (μ − f_max) Φ(z) + σ φ(z), z = (μ − f_max)/σ, for a posterior N(μ, σ²) and the best
/// sample f_max. As σ → 0 it tends to max(μ − f_max, 0), returned directly when σ is negligible
/// against |μ − f_max| (or zero), so it never divides by zero.
pub fn expected_improvement(mean: f64, std_dev: f64, best: f64) -> f64 {
    let gap = mean - best;
    if std_dev.is_nan() || std_dev <= 1e-300 || std_dev < 1e-12 * gap.abs() {
        return gap.max(0.0);
    }
    let z = gap / std_dev;
    let cdf = 0.5 * erfc(-z / std::f64::consts::SQRT_2);
    let pdf = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    (gap * cdf + std_dev * pdf).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn known_values_and_limits() {
        // At μ = f_max, EI = σ φ(0) = σ/√(2π).
        assert_relative_eq!(
            expected_improvement(1.0, 0.5, 1.0),
            0.5 / (2.0 * std::f64::consts::PI).sqrt(),
            max_relative = 1e-14
        );
        assert_eq!(expected_improvement(2.0, 0.0, 1.0), 1.0);
        assert_eq!(expected_improvement(0.0, 0.0, 1.0), 0.0);
        assert_eq!(expected_improvement(2.0, 1e-20, 1.0), 1.0);
        // Continuous as σ shrinks.
        assert_relative_eq!(
            expected_improvement(2.0, 1e-9, 1.0),
            1.0,
            max_relative = 1e-12
        );
        // Far below the best, EI is tiny but never negative.
        let ei = expected_improvement(-10.0, 1.0, 1.0);
        assert!((0.0..1e-20).contains(&ei));
    }

    #[test]
    fn increases_with_mean_and_uncertainty() {
        assert!(expected_improvement(1.1, 0.3, 1.0) > expected_improvement(1.0, 0.3, 1.0));
        assert!(expected_improvement(0.9, 0.4, 1.0) > expected_improvement(0.9, 0.3, 1.0));
    }
}
