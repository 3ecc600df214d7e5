//! Gaussian-process regression over a 1-D input, with expected improvement: the surrogate of
//! Algorithm 1. It knows nothing of robots: inputs u (e.g. ln ω) and outputs y are plain numbers.
//!
//! No IO and no global state; randomness (the starts of the hyperparameter search) only from an
//! explicit seed.

pub mod expected_improvement;
pub mod hyperparameters;
pub mod kernel;
mod likelihood;
pub mod regression;

pub use expected_improvement::expected_improvement;
pub use hyperparameters::{
    fit_hyperparameters, fit_hyperparameters_weighted, Bounds, Fit, FitOptions, NoisePrior,
};
pub use kernel::{Hyperparameters, Kernel};
pub use regression::GaussianProcess;

/// What can go wrong building a Gaussian process.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    #[error("no training data: give at least one sample")]
    Empty,
    #[error("inputs and outputs differ in length ({inputs} vs {outputs})")]
    LengthMismatch { inputs: usize, outputs: usize },
    #[error("training sample {index} is not finite")]
    NonFinite { index: usize },
    #[error("hyperparameters must be finite and positive (amplitude {amplitude}, length scale {length_scale}, noise variance {noise_variance})")]
    InvalidHyperparameters {
        amplitude: f64,
        length_scale: f64,
        noise_variance: f64,
    },
    #[error("the covariance matrix is not positive definite even with jitter {jitter:e}")]
    NotPositiveDefinite { jitter: f64 },
}
