//! The log marginal likelihood of the fit, on reusable plain buffers:
//! ln p(y | u, θ) = −½ (y − m)ᵀ K_y⁻¹ (y − m) − ½ ln |K_y| − (n/2) ln 2π,  K_y = K + σ_n² diag(w),
//! and ∂ ln p/∂(ln a, ln ℓ, ln σ_n²) = ½ tr((ααᵀ − K_y⁻¹) ∂K_y/∂θ), α = K_y⁻¹ (y − m).
//!
//! The hyperparameter search evaluates it some hundred times per fit on the same data, so it is
//! written for that loop: one exponential per pair i ≤ j serves K and ∂K/∂ln ℓ, the buffers are
//! allocated once, and K_y⁻¹ = L⁻ᵀ L⁻¹ comes from the triangular inverse (n³/6 flops) rather than
//! from solving against the identity.

use crate::kernel::{matern52_terms, SplitExponential, SQRT5};
use crate::{GpError, Hyperparameters, Kernel};

/// Largest jitter added to the diagonal, relative to the amplitude, before giving up.
pub(crate) const MAX_RELATIVE_JITTER: f64 = 1e-4;

/// A pivot counts only when its square is above this fraction of the amplitude: smaller ones are
/// rounding.
pub(crate) const MIN_RELATIVE_PIVOT: f64 = 1e-13;

/// The jitter after `jitter` in the tenfold sequence 0, 1e-12·a, 1e-11·a, …; `None` past the limit.
pub(crate) fn next_jitter(jitter: f64, amplitude: f64) -> Option<f64> {
    let next = if jitter == 0.0 {
        1e-12 * amplitude
    } else {
        jitter * 10.0
    };
    (next <= MAX_RELATIVE_JITTER * amplitude).then_some(next)
}

/// The data of one fit and the buffers of its evaluations (row-major n × n, lower triangles).
pub(crate) struct Likelihood<'a> {
    kernel: Kernel,
    inputs: &'a [f64],
    noise_weights: &'a [f64],
    centred: &'a [f64],
    covariance: Vec<f64>,
    d_log_length: Vec<f64>,
    factor: Vec<f64>,
    inverse_factor: Vec<f64>,
    alpha: Vec<f64>,
}

impl<'a> Likelihood<'a> {
    /// `centred` = y − m; the three slices have one length (checked by the caller).
    pub(crate) fn new(
        kernel: Kernel,
        inputs: &'a [f64],
        noise_weights: &'a [f64],
        centred: &'a [f64],
    ) -> Self {
        let n = inputs.len();
        Self {
            kernel,
            inputs,
            noise_weights,
            centred,
            covariance: vec![0.0; n * n],
            d_log_length: vec![0.0; n * n],
            factor: vec![0.0; n * n],
            inverse_factor: vec![0.0; n * n],
            alpha: vec![0.0; n],
        }
    }

    /// ln p at `hp`, with its gradient in (ln a, ln ℓ, ln σ_n²) when asked for. Jitter is added to
    /// the diagonal as `GaussianProcess` adds it; an error when even the largest does not help.
    pub(crate) fn evaluate(
        &mut self,
        hp: &Hyperparameters,
        with_gradient: bool,
    ) -> Result<(f64, Option<[f64; 3]>), GpError> {
        let n = self.inputs.len();
        let rate = SQRT5 / hp.length_scale;
        let split = match self.kernel {
            Kernel::Matern52 => SplitExponential::new(rate, self.inputs, self.inputs[0]),
            Kernel::SquaredExponential => None,
        };
        for i in 0..n {
            for j in 0..=i {
                let (k, dk) = match &split {
                    Some(split) => {
                        let q = rate * (self.inputs[i] - self.inputs[j]).abs();
                        matern52_terms(hp.amplitude, q, split.between(i, split, j))
                    }
                    None => {
                        self.kernel
                            .covariance_and_d_log_length(hp, self.inputs[i], self.inputs[j])
                    }
                };
                self.covariance[i * n + j] = k;
                self.d_log_length[i * n + j] = dk;
            }
        }
        let mut jitter = 0.0;
        while !self.factorise(hp, jitter) {
            jitter =
                next_jitter(jitter, hp.amplitude).ok_or(GpError::NotPositiveDefinite { jitter })?;
        }
        self.solve_alpha();
        let l = &self.factor;
        let fit: f64 = self
            .centred
            .iter()
            .zip(&self.alpha)
            .map(|(y, a)| y * a)
            .sum();
        let log_det: f64 = (0..n).map(|i| l[i * n + i].ln()).sum();
        let lml = -0.5 * fit - log_det - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
        if !with_gradient {
            return Ok((lml, None));
        }
        self.invert_factor();
        let t = &self.inverse_factor;
        let (mut g_a, mut g_l, mut g_n) = (0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..=i {
                // (K_y⁻¹)ᵢⱼ = Σ_{m ≥ i} (L⁻¹)ₘᵢ (L⁻¹)ₘⱼ for j ≤ i; row i of `t` is column i of L⁻¹.
                let k_inverse = dot(&t[i * n + i..(i + 1) * n], &t[j * n + i..(j + 1) * n]);
                let w = self.alpha[i] * self.alpha[j] - k_inverse;
                let weight = if i == j { w } else { 2.0 * w };
                g_a += weight * self.covariance[i * n + j];
                g_l += weight * self.d_log_length[i * n + j];
                if i == j {
                    g_n += w * hp.noise_variance * self.noise_weights[i];
                }
            }
        }
        Ok((lml, Some([0.5 * g_a, 0.5 * g_l, 0.5 * g_n])))
    }

    /// Cholesky factor L of K + σ_n² diag(w) + jitter·I into `factor` (row-major, lower);
    /// false when a pivot is not clearly positive.
    fn factorise(&mut self, hp: &Hyperparameters, jitter: f64) -> bool {
        let n = self.inputs.len();
        let c = &mut self.factor;
        let min_pivot = MIN_RELATIVE_PIVOT * hp.amplitude;
        for i in 0..n {
            for j in 0..i {
                let s =
                    self.covariance[i * n + j] - dot(&c[i * n..i * n + j], &c[j * n..j * n + j]);
                c[i * n + j] = s / c[j * n + j];
            }
            let s = self.covariance[i * n + i] + hp.noise_variance * self.noise_weights[i] + jitter
                - dot(&c[i * n..i * n + i], &c[i * n..i * n + i]);
            if s.is_nan() || s <= min_pivot {
                return false;
            }
            c[i * n + i] = s.sqrt();
        }
        true
    }

    /// α = L⁻ᵀ L⁻¹ (y − m).
    fn solve_alpha(&mut self) {
        let n = self.inputs.len();
        let (c, z) = (&self.factor, &mut self.alpha);
        for i in 0..n {
            z[i] = (self.centred[i] - dot(&c[i * n..i * n + i], &z[..i])) / c[i * n + i];
        }
        // Lᵀ α = z, by columns of Lᵀ (rows of L), so that every access is contiguous.
        for i in (0..n).rev() {
            z[i] /= c[i * n + i];
            let zi = z[i];
            for (zm, l) in z[..i].iter_mut().zip(&c[i * n..i * n + i]) {
                *zm -= l * zi;
            }
        }
    }

    /// (L⁻¹)ᵀ into `inverse_factor`: its row j is column j of L⁻¹, from L x = e_j.
    fn invert_factor(&mut self) {
        let n = self.inputs.len();
        let (c, t) = (&self.factor, &mut self.inverse_factor);
        for j in 0..n {
            let row = &mut t[j * n..(j + 1) * n];
            row[j] = 1.0 / c[j * n + j];
            for i in j + 1..n {
                row[i] = -dot(&c[i * n + j..i * n + i], &row[j..i]) / c[i * n + i];
            }
        }
    }
}

/// aᵀb over the shorter of the two.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
