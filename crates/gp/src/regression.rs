//! Gaussian-process regression with a constant prior mean, eq. (4) of the paper:
//! μ(u*) = m + k*ᵀ (K + σ_n² I)⁻¹ (y − m),  σ²(u*) = k(u*, u*) − k*ᵀ (K + σ_n² I)⁻¹ k*.
//!
//! With [`GaussianProcess::with_mean_uncertainty`], σ² also carries the uncertainty of the mean
//! level, which the data estimate (ordinary kriging, the limit of a constant kernel term of
//! unbounded variance): σ²(u*) + (1 − 1ᵀK_y⁻¹k*)² / (1ᵀK_y⁻¹1). Far from the data, or when the
//! fit calls the data's variation noise (a tiny amplitude), σ² is then at least the variance of
//! the data's weighted mean instead of the amplitude alone.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use crate::kernel::{matern52_terms, SplitExponential, SQRT5};
use crate::likelihood::{dot, next_jitter, Likelihood, MIN_RELATIVE_PIVOT};
use crate::{GpError, Hyperparameters, Kernel};

/// A Gaussian process conditioned on data.
#[derive(Clone, Debug)]
pub struct GaussianProcess {
    kernel: Kernel,
    hyperparameters: Hyperparameters,
    mean: f64,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    noise_weights: Vec<f64>,
    /// The Cholesky factor L of K + σ_n² diag(w) + jitter·I, row-major (lower triangle).
    factor_rows: Vec<f64>,
    /// (K + σ_n² diag(w) + jitter·I)⁻¹ (y − m).
    alpha: Vec<f64>,
    jitter: f64,
    /// L⁻¹1 and 1ᵀK_y⁻¹1, for the mean level's uncertainty.
    ones_solved: Vec<f64>,
    ones_precision: f64,
    /// Whether σ² carries the mean level's uncertainty (see the module doc).
    mean_uncertainty: bool,
}

impl GaussianProcess {
    /// Conditions the prior GP(m, k) on (uᵢ, yᵢ) with noise σ_n². When K + σ_n² I is numerically not
    /// positive definite (coincident inputs, tiny noise), jitter growing tenfold from 1e-12·a is added
    /// to its diagonal.
    pub fn new(
        kernel: Kernel,
        hyperparameters: Hyperparameters,
        mean: f64,
        inputs: &[f64],
        outputs: &[f64],
    ) -> Result<Self, GpError> {
        Self::with_noise_weights(
            kernel,
            hyperparameters,
            mean,
            inputs,
            outputs,
            &vec![1.0; inputs.len()],
        )
    }

    /// As [`GaussianProcess::new`] with heteroscedastic noise: sample i has variance σ_n² wᵢ.
    pub fn with_noise_weights(
        kernel: Kernel,
        hyperparameters: Hyperparameters,
        mean: f64,
        inputs: &[f64],
        outputs: &[f64],
        noise_weights: &[f64],
    ) -> Result<Self, GpError> {
        check_training_data(inputs, outputs, noise_weights)?;
        if !hyperparameters.is_valid() || !mean.is_finite() {
            return Err(GpError::InvalidHyperparameters {
                amplitude: hyperparameters.amplitude,
                length_scale: hyperparameters.length_scale,
                noise_variance: hyperparameters.noise_variance,
            });
        }
        let n = inputs.len();
        let (cholesky, jitter) = factorise(kernel, &hyperparameters, inputs, noise_weights)?;
        let centred = DVector::from_iterator(n, outputs.iter().map(|y| y - mean));
        let alpha = cholesky.solve(&centred).as_slice().to_vec();
        let l = cholesky.l_dirty();
        let factor_rows: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| if j <= i { l[(i, j)] } else { 0.0 }))
            .collect();
        let mut ones_solved = vec![1.0; n];
        forward_substitute(&factor_rows, &mut ones_solved);
        let ones_precision = dot(&ones_solved, &ones_solved);
        Ok(Self {
            kernel,
            hyperparameters,
            mean,
            inputs: inputs.to_vec(),
            outputs: outputs.to_vec(),
            noise_weights: noise_weights.to_vec(),
            factor_rows,
            alpha,
            jitter,
            ones_solved,
            ones_precision,
            mean_uncertainty: false,
        })
    }

    /// The same posterior with σ² carrying the mean level's uncertainty, or not (see the module
    /// doc); the mean and the likelihood are unchanged.
    pub fn with_mean_uncertainty(mut self, on: bool) -> Self {
        self.mean_uncertainty = on;
        self
    }

    pub fn mean_uncertainty(&self) -> bool {
        self.mean_uncertainty
    }

    /// (1 − 1ᵀK_y⁻¹k*)² / (1ᵀK_y⁻¹1) from v = L⁻¹k* through its dot with L⁻¹1.
    fn mean_level_variance(&self, ones_dot_solved: f64) -> f64 {
        if !self.mean_uncertainty
            || self.ones_precision.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return 0.0;
        }
        (1.0 - ones_dot_solved).powi(2) / self.ones_precision
    }

    pub fn kernel(&self) -> Kernel {
        self.kernel
    }

    pub fn hyperparameters(&self) -> &Hyperparameters {
        &self.hyperparameters
    }

    /// The constant prior mean m.
    pub fn prior_mean(&self) -> f64 {
        self.mean
    }

    pub fn inputs(&self) -> &[f64] {
        &self.inputs
    }

    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }

    /// wᵢ: sample i has noise variance σ_n² wᵢ.
    pub fn noise_weights(&self) -> &[f64] {
        &self.noise_weights
    }

    /// Jitter that had to be added to the diagonal (0 when none).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Posterior mean and latent variance (without the observation noise) at u.
    pub fn predict(&self, u: f64) -> (f64, f64) {
        let mut k: Vec<f64> = self
            .inputs
            .iter()
            .map(|&x| self.kernel.covariance(&self.hyperparameters, u, x))
            .collect();
        self.posterior_from_covariances(&mut k)
    }

    /// `predict` at many points: k* for all points at once (Matérn 5/2: exponentials from
    /// per-point factors), then L⁻¹k* row by row of L, each step a pass over all points.
    pub fn predict_many(&self, points: &[f64]) -> Vec<(f64, f64)> {
        let (n, m) = (self.inputs.len(), points.len());
        let hp = &self.hyperparameters;
        let rate = SQRT5 / hp.length_scale;
        let origin = self.inputs[0];
        let split = match self.kernel {
            Kernel::Matern52 => SplitExponential::new(rate, &self.inputs, origin)
                .zip(SplitExponential::new(rate, points, origin)),
            Kernel::SquaredExponential => None,
        };
        // v (n × m, row-major): k(xᵢ, u_j), overwritten by L⁻¹k*.
        let mut v = vec![0.0; n * m];
        for (i, &x) in self.inputs.iter().enumerate() {
            let row = &mut v[i * m..(i + 1) * m];
            for (j, (vij, &u)) in row.iter_mut().zip(points).enumerate() {
                *vij = match &split {
                    Some((inputs, points_split)) => {
                        let q = rate * (x - u).abs();
                        matern52_terms(hp.amplitude, q, inputs.between(i, points_split, j)).0
                    }
                    None => self.kernel.covariance(hp, u, x),
                };
            }
        }
        let mut means = vec![self.mean; m];
        for (i, &alpha) in self.alpha.iter().enumerate() {
            for (mean, k) in means.iter_mut().zip(&v[i * m..(i + 1) * m]) {
                *mean += alpha * k;
            }
        }
        let l = &self.factor_rows;
        let mut variances = vec![hp.amplitude; m];
        let mut ones_dots = vec![0.0; m];
        for i in 0..n {
            let (solved, rest) = v.split_at_mut(i * m);
            let row = &mut rest[..m];
            for (r, &lir) in l[i * n..i * n + i].iter().enumerate() {
                for (x, y) in row.iter_mut().zip(&solved[r * m..(r + 1) * m]) {
                    *x -= lir * y;
                }
            }
            let pivot = l[i * n + i];
            let one = self.ones_solved[i];
            for ((x, variance), ones_dot) in row
                .iter_mut()
                .zip(variances.iter_mut())
                .zip(ones_dots.iter_mut())
            {
                *x /= pivot;
                *variance -= *x * *x;
                *ones_dot += one * *x;
            }
        }
        means
            .into_iter()
            .zip(variances)
            .zip(ones_dots)
            .map(|((mean, variance), ones_dot)| {
                (mean, variance.max(0.0) + self.mean_level_variance(ones_dot))
            })
            .collect()
    }

    /// (μ, σ²) from k* = (k(u, xᵢ))ᵢ: μ = m + k*ᵀα, σ² = a − ‖L⁻¹k*‖² (k* is overwritten by L⁻¹k*).
    fn posterior_from_covariances(&self, k: &mut [f64]) -> (f64, f64) {
        let mean = self.mean + dot(k, &self.alpha);
        forward_substitute(&self.factor_rows, k);
        let variance = (self.hyperparameters.amplitude - dot(k, k)).max(0.0);
        (
            mean,
            variance + self.mean_level_variance(dot(&self.ones_solved, k)),
        )
    }

    /// ln p(y | u, θ) = −½ (y − m)ᵀ α − ½ ln |K_y| − (n/2) ln 2π.
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.likelihood(false).0
    }

    /// ∂ ln p / ∂(ln a, ln ℓ, ln σ_n²) = ½ tr((ααᵀ − K_y⁻¹) ∂K_y/∂θ).
    pub fn log_marginal_likelihood_gradient(&self) -> [f64; 3] {
        self.likelihood(true).1.expect("asked for the gradient")
    }

    fn likelihood(&self, with_gradient: bool) -> (f64, Option<[f64; 3]>) {
        let centred: Vec<f64> = self.outputs.iter().map(|y| y - self.mean).collect();
        Likelihood::new(self.kernel, &self.inputs, &self.noise_weights, &centred)
            .evaluate(&self.hyperparameters, with_gradient)
            .expect("the training covariance factorised when the process was built")
    }
}

/// Non-empty, equal lengths, finite samples, finite positive noise weights.
/// x ← L⁻¹x for the lower-triangular L stored row-major in `factor_rows`.
fn forward_substitute(factor_rows: &[f64], x: &mut [f64]) {
    let n = x.len();
    for i in 0..n {
        let s = dot(&factor_rows[i * n..i * n + i], &x[..i]);
        x[i] = (x[i] - s) / factor_rows[i * n + i];
    }
}

pub(crate) fn check_training_data(
    inputs: &[f64],
    outputs: &[f64],
    noise_weights: &[f64],
) -> Result<(), GpError> {
    if inputs.is_empty() {
        return Err(GpError::Empty);
    }
    for other in [outputs.len(), noise_weights.len()] {
        if other != inputs.len() {
            return Err(GpError::LengthMismatch {
                inputs: inputs.len(),
                outputs: other,
            });
        }
    }
    match (0..inputs.len()).position(|i| {
        !(inputs[i].is_finite()
            && outputs[i].is_finite()
            && noise_weights[i].is_finite()
            && noise_weights[i] > 0.0)
    }) {
        Some(index) => Err(GpError::NonFinite { index }),
        None => Ok(()),
    }
}

/// Cholesky factor of K + σ_n² diag(w), with jitter growing tenfold from 1e-12·a when needed.
pub(crate) fn factorise(
    kernel: Kernel,
    hp: &Hyperparameters,
    inputs: &[f64],
    noise_weights: &[f64],
) -> Result<(Cholesky<f64, Dyn>, f64), GpError> {
    if !hp.is_valid() {
        return Err(GpError::InvalidHyperparameters {
            amplitude: hp.amplitude,
            length_scale: hp.length_scale,
            noise_variance: hp.noise_variance,
        });
    }
    let n = inputs.len();
    let covariance = DMatrix::from_fn(n, n, |i, j| {
        kernel.covariance(hp, inputs[i], inputs[j])
            + if i == j {
                hp.noise_variance * noise_weights[i]
            } else {
                0.0
            }
    });
    let mut jitter = 0.0;
    loop {
        let mut matrix = covariance.clone();
        for i in 0..n {
            matrix[(i, i)] += jitter;
        }
        // A factor counts only when no pivot² falls below 1e-13·a: smaller pivots are rounding.
        if let Some(c) = Cholesky::new(matrix) {
            if c.l_dirty()
                .diagonal()
                .iter()
                .all(|d| d * d > MIN_RELATIVE_PIVOT * hp.amplitude)
            {
                return Ok((c, jitter));
            }
        }
        jitter =
            next_jitter(jitter, hp.amplitude).ok_or(GpError::NotPositiveDefinite { jitter })?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hp() -> Hyperparameters {
        Hyperparameters {
            amplitude: 0.5,
            length_scale: 0.7,
            noise_variance: 1e-4,
        }
    }

    #[test]
    fn interpolates_with_small_noise_and_reverts_to_the_prior_far_away() {
        let x = [0.0, 0.5, 1.0, 1.7];
        let y = [0.2, 0.4, 0.1, -0.3];
        let gp = GaussianProcess::new(Kernel::Matern52, hp(), 0.1, &x, &y).unwrap();
        for (u, target) in x.iter().zip(y) {
            let (m, v) = gp.predict(*u);
            assert!((m - target).abs() < 1e-3 && v < 1e-3);
        }
        let (m, v) = gp.predict(50.0);
        assert!((m - 0.1).abs() < 1e-12 && (v - 0.5).abs() < 1e-12);
    }

    #[test]
    fn batch_prediction_equals_pointwise() {
        let x = [0.0, 0.5, 1.0, 1.7];
        let y = [0.2, 0.4, 0.1, -0.3];
        let gp = GaussianProcess::new(Kernel::Matern52, hp(), 0.1, &x, &y).unwrap();
        let points = [-1.0, 0.25, 0.9, 3.0];
        for (p, (m, v)) in points.iter().zip(gp.predict_many(&points)) {
            let (m1, v1) = gp.predict(*p);
            assert!((m - m1).abs() < 1e-14 && (v - v1).abs() < 1e-14);
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let x = [-1.0, -0.2, 0.3, 0.9, 2.0];
        let y = [0.1, 0.5, 0.45, 0.2, 0.9];
        for kernel in [Kernel::Matern52, Kernel::SquaredExponential] {
            let gp = GaussianProcess::new(kernel, hp(), 0.3, &x, &y).unwrap();
            let g = gp.log_marginal_likelihood_gradient();
            for k in 0..3 {
                let h = 1e-6;
                let mut theta = hp().to_log();
                theta[k] += h;
                let up =
                    GaussianProcess::new(kernel, Hyperparameters::from_log(theta), 0.3, &x, &y)
                        .unwrap()
                        .log_marginal_likelihood();
                theta[k] -= 2.0 * h;
                let down =
                    GaussianProcess::new(kernel, Hyperparameters::from_log(theta), 0.3, &x, &y)
                        .unwrap()
                        .log_marginal_likelihood();
                let numeric = (up - down) / (2.0 * h);
                assert!(
                    (numeric - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                    "{kernel:?} θ{k}: {numeric} vs {}",
                    g[k]
                );
            }
        }
    }

    /// The mean level's variance, against the dense ordinary-kriging formula
    /// a − kᵀK_y⁻¹k + (1 − 1ᵀK_y⁻¹k)²/(1ᵀK_y⁻¹1), and as the limit of a constant kernel term of
    /// variance v → ∞ (v = 10³·a: within 1 %), at the data and far from them, pointwise and in
    /// batch; it never lowers σ².
    #[test]
    fn mean_uncertainty_is_the_limit_of_an_unbounded_constant_term() {
        let inputs = [0.1, 0.35, 0.4, 0.9, 1.6];
        let outputs = [0.2, 0.5, 0.45, 0.1, -0.3];
        let weights = [0.5, 1.0, 2.0, 1.0, 0.3];
        let h = hp();
        let gp = GaussianProcess::with_noise_weights(
            Kernel::Matern52,
            h,
            0.1,
            &inputs,
            &outputs,
            &weights,
        )
        .unwrap();
        let with = gp.clone().with_mean_uncertainty(true);
        let n = inputs.len();
        let covariance = |constant: f64| {
            let mut k_y = DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    k_y[(i, j)] = Kernel::Matern52.covariance(&h, inputs[i], inputs[j]) + constant;
                }
                k_y[(i, i)] += h.noise_variance * weights[i];
            }
            k_y.try_inverse().unwrap()
        };
        let (plain_inverse, big) = (covariance(0.0), 1e3 * h.amplitude);
        let big_inverse = covariance(big);
        let ones = DVector::from_element(n, 1.0);
        for u in [0.1, 0.37, 1.0, 3.0, 10.0] {
            let k = DVector::from_iterator(
                n,
                inputs
                    .iter()
                    .map(|&x| Kernel::Matern52.covariance(&h, u, x)),
            );
            let quadratic =
                |a: &DVector<f64>, b: &DVector<f64>| (a.transpose() * &plain_inverse * b)[(0, 0)];
            let kriging = h.amplitude - quadratic(&k, &k)
                + (1.0 - quadratic(&ones, &k)).powi(2) / quadratic(&ones, &ones);
            let shifted = k.add_scalar(big);
            let limit = h.amplitude + big - (shifted.transpose() * &big_inverse * &shifted)[(0, 0)];
            let (_, plain) = gp.predict(u);
            let (_, var) = with.predict(u);
            let (_, batch) = with.predict_many(&[u])[0];
            assert!(var >= plain - 1e-15, "{u}: {var} < {plain}");
            assert!(
                (var - kriging).abs() <= 1e-9 * kriging,
                "{u}: {var} vs {kriging}"
            );
            assert!((var - limit).abs() <= 1e-2 * var, "{u}: {var} vs {limit}");
            assert!((var - batch).abs() <= 1e-9 * var, "{u}: {var} vs {batch}");
        }
    }

    #[test]
    fn coincident_inputs_need_jitter_not_a_panic() {
        let mut tiny = hp();
        tiny.noise_variance = 1e-300;
        let gp = GaussianProcess::new(
            Kernel::SquaredExponential,
            tiny,
            0.0,
            &[1.0, 1.0],
            &[0.5, 0.5],
        )
        .unwrap();
        assert!(gp.jitter() > 0.0);
        assert!(GaussianProcess::new(Kernel::Matern52, hp(), 0.0, &[], &[]).is_err());
        assert!(GaussianProcess::new(Kernel::Matern52, hp(), 0.0, &[f64::NAN], &[1.0]).is_err());
    }
}
