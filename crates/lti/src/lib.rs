//! Exact analysis of SISO LTI systems with delay, for the bound of Theorem 1 (Sorocky, Zhou and
//! Schoellig): ‖e‖₂ ≤ ‖G_s⁻¹G_t − 1‖∞ ‖y_d‖₂.
//!
//! Pure mathematics: no IO, no global state, no randomness. Frequencies are in rad/s, delays and
//! sample periods in seconds.

pub mod band_sup;
pub mod delay;
mod eigen;
pub mod error_system;
pub mod frequency_response;
pub mod hinf_norm;
pub mod nu_gap;
pub mod polynomial;
pub mod signal;
pub mod simulate;
pub mod state_space;
pub mod transfer_function;

pub use band_sup::{band_supremum, BandSupremum};
pub use delay::{pade, MAX_PADE_ORDER};
pub use error_system::{ErrorSystem, Theorem1Check, Theorem1Violation};
pub use frequency_response::{log_space, FrequencyResponse};
pub use hinf_norm::{linf_norm, LinfNorm, NormOptions, PeakFrequency};
pub use nu_gap::{chordal_distance, nu_gap, NuGap};
pub use polynomial::Polynomial;
pub use signal::two_norm;
pub use simulate::{simulate, sinusoid_response};
pub use state_space::StateSpace;
pub use transfer_function::TransferFunction;

pub use num_complex::Complex64;

/// Everything that can go wrong in this crate; each message says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LtiError {
    #[error("{what} is empty: give at least one coefficient")]
    EmptyCoefficients { what: String },
    #[error("{what} is not finite: every coefficient and the delay must be finite numbers")]
    NonFinite { what: String },
    #[error("the leading denominator coefficient is zero: remove it or give the intended highest-power coefficient")]
    ZeroLeadingDenominator,
    #[error("improper: numerator degree {numerator_degree} exceeds denominator degree {denominator_degree}; a baseline system must be proper")]
    Improper {
        numerator_degree: usize,
        denominator_degree: usize,
    },
    #[error("Padé order {order} is out of range: use 1 to 10")]
    PadeOrder { order: usize },
    #[error("the system is identically zero and has no inverse")]
    ZeroSystemInverse,
    #[error("delays differ ({left} s and {right} s): a difference of transfer functions needs one common delay")]
    DelayMismatch { left: f64, right: f64 },
    #[error("the system has a delay of {delay} s: replace it by a Padé approximant before a state-space realisation")]
    DelayNotRational { delay: f64 },
    #[error("pole on the imaginary axis at {pole}: the L∞ norm is infinite")]
    PoleOnImaginaryAxis { pole: Complex64 },
    #[error("frequency band [{low}, {high}] rad/s is invalid: need 0 ≤ low < high, both finite")]
    InvalidBand { low: f64, high: f64 },
    #[error("sample period {sample_period} s is invalid: it must be finite and positive")]
    InvalidSamplePeriod { sample_period: f64 },
    #[error("the input signal contains a non-finite value at sample {index}")]
    NonFiniteSignal { index: usize },
    #[error("eigenvalue computation failed to converge on a {size}×{size} matrix")]
    EigenvalueFailure { size: usize },
    #[error("|G(jω)| is infinite at ω = {omega} rad/s (a pole on the imaginary axis): the supremum is infinite")]
    UnboundedResponse { omega: f64 },
    #[error("|G(jω)| is not a finite number anywhere on [{low}, {high}] rad/s: the coefficients are beyond double precision there")]
    NonFiniteResponse { low: f64, high: f64 },
    #[error("{what} is not a finite number: the system's coefficients span more than double precision can carry")]
    NonFiniteResult { what: String },
    #[error("the ν-gap's winding number could not be decided (the phase of 1 + G₂(−jω)G₁(jω) changes too fast to follow: {detail})")]
    WindingUndecided { detail: String },
}
