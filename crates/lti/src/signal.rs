//! Norms of sampled signals.

/// ‖x‖₂ = √(Σ x_k² Δt), the sampled estimate of the continuous ℓ₂ norm (units of x times √s).
pub fn two_norm(samples: &[f64], sample_period: f64) -> f64 {
    (samples.iter().map(|x| x * x).sum::<f64>() * sample_period).sqrt()
}

/// (Σ_axes ‖x_axis‖₂²)^½, the combined norm of several axes.
pub fn combined_norm(axis_norms: &[f64]) -> f64 {
    axis_norms.iter().map(|n| n * n).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_energy() {
        // ∫₀^T sin²(ωt) dt = T/2 for T a whole number of periods.
        let dt = 1e-4;
        let x: Vec<f64> = (0..100_000)
            .map(|k| (2.0 * std::f64::consts::PI * k as f64 * dt).sin())
            .collect();
        assert!((two_norm(&x, dt) - 5f64.sqrt()).abs() < 1e-9);
        assert_eq!(combined_norm(&[3.0, 4.0]), 5.0);
    }
}
