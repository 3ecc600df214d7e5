//! shareguard: to share or not to share an inverse-dynamics module between robots.
//!
//! Theorem 1 (Sorocky, Zhou and Schoellig): with the source's inverse G_s⁻¹ pre-cascaded to the
//! target G_t, the tracking error obeys ‖e‖₂ ≤ ‖G_s⁻¹G_t − 1‖∞ ‖y_d‖₂; Remark 1: transfer is
//! guaranteed positive when that bound is below the target's baseline error ‖(G_t − 1) y_d‖₂.

pub mod analysis;
pub mod analysis_report;
pub mod bound;
pub mod certify;
pub mod csv;
pub mod estimator;
pub mod example1;
pub mod experiment;
pub mod identification;
pub mod joint;
pub mod limits;
pub mod low_frequency;
pub mod multisine;
pub mod names;
pub mod robot;
pub mod sampled_trajectory;
pub mod settings;
pub mod soundness;
pub mod spectral;
pub mod text;
pub mod trajectory;

pub use analysis::{analyze_pair, PairAnalysis, PairOptions, SystemSummary, TrajectoryCheck};
pub use analysis_report::{
    analyze_systems, AnalyzeError, AnalyzeField, AnalyzeReport, AnalyzeRequest, PairReport,
};
pub use bound::{Certificate, Verdict};
pub use sampled_trajectory::SampledTrajectory;
pub use trajectory::{SinusoidTerm, SumOfSinusoids, Trajectory, TrajectoryError};
