//! Anything with a frequency response G(jω), ω in rad/s.

use num_complex::Complex64;

/// A system known through its frequency response (delays exact).
pub trait FrequencyResponse {
    /// G(jω) at ω rad/s.
    fn frequency_response(&self, omega: f64) -> Complex64;

    /// |G(jω)|.
    fn magnitude(&self, omega: f64) -> f64 {
        self.frequency_response(omega).norm()
    }
}

impl<F: Fn(f64) -> Complex64> FrequencyResponse for F {
    fn frequency_response(&self, omega: f64) -> Complex64 {
        self(omega)
    }
}

/// `count` points spaced logarithmically from `low` to `high` inclusive (both positive).
pub fn log_space(low: f64, high: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![low],
        _ => {
            let (a, b) = (low.ln(), high.ln());
            (0..count)
                .map(|i| {
                    if i == count - 1 {
                        high
                    } else {
                        (a + (b - a) * i as f64 / (count - 1) as f64).exp()
                    }
                })
                .collect()
        }
    }
}
