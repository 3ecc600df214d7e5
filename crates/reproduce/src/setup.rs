//! The reproduction's fixed setup (the band, the amplitude, the trajectories' length, the onset),
//! the paper's own numbers, and the options of a run: what both the run and its report read.

use std::path::PathBuf;

use shareguard::trajectory::Onset;

/// Algorithm 1's band W, rad/s. The paper's W is "0 to 2 rad/s" (Sec. V-B), but its test
/// trajectories do not lie in it: paper-5's 1.957 rad/s sinusoid over 30 s has 33 % of its energy
/// above 2 rad/s and 2.0 % above 2.5 (`soundness::energy_outside_band`). Below 0.3 rad/s a
/// sinusoid experiment costs over 30 s: the hold experiment covers [0, 0.3] instead.
pub const BAND: (f64, f64) = (0.3, 2.5);
/// Amplitude of the sinusoid experiments, m (the test trajectories' amplitude).
pub const AMPLITUDE_M: f64 = 0.25;
/// Test-trajectory length and sample period, s.
pub const TRAJECTORY_S: f64 = 30.0;
pub const SAMPLE_PERIOD_S: f64 = 0.01;
/// Every test flight starts in hover: 1 s at rest, then a 6 s ramp onto the paper's sinusoids
/// (zero initial conditions, as Theorem 1 assumes). Table II is also flown as written, from
/// t = 0, for comparison.
pub const ONSET: Onset = Onset::FROM_HOVER;
/// The trajectory of the asymmetry experiment (0-based) and its axis.
pub const ASYMMETRY_TRAJECTORY: usize = 0;

/// The paper's numbers (Tables I and II, Sec. V-C, V-D).
pub mod paper {
    /// Table I: Ê* per axis (x, y, z) and source s1 … s5.
    pub const TABLE1: [[f64; 5]; 3] = [
        [0.22, 0.25, 2.70, 2.19, 3.03],
        [0.23, 0.28, 3.20, 2.23, 3.25],
        [0.22, 0.24, 0.56, 1.55, 0.98],
    ];
    /// Table II: per trajectory, (e_{t,sn}, e*_{t,sn}) for s1 … s5, then e_{t,b}.
    pub const TABLE2: [([(f64, f64); 5], f64); 5] = [
        (
            [
                (0.144, 0.358),
                (0.161, 0.335),
                (0.775, 2.401),
                (0.542, 2.440),
                (0.610, 3.263),
            ],
            0.562,
        ),
        (
            [
                (0.174, 0.419),
                (0.162, 0.399),
                (0.834, 2.990),
                (0.557, 2.871),
                (0.822, 3.962),
            ],
            0.665,
        ),
        (
            [
                (0.224, 0.358),
                (0.210, 0.335),
                (0.926, 2.396),
                (1.041, 2.441),
                (0.923, 3.264),
            ],
            0.817,
        ),
        (
            [
                (0.215, 0.354),
                (0.215, 0.331),
                (0.890, 2.382),
                (1.076, 2.418),
                (0.903, 3.244),
            ],
            0.867,
        ),
        (
            [
                (0.252, 0.357),
                (0.258, 0.334),
                (0.945, 2.389),
                (1.110, 2.434),
                (1.081, 3.252),
            ],
            0.972,
        ),
    ];
    /// Asymmetry, y axis: R_s5's module on R_t +13 %, R_t's module on R_s5 −9 %.
    pub const ASYMMETRY: (f64, f64) = (0.13, -0.09);
    /// Seconds of target data for Table I and the iterations per axis.
    pub const TARGET_SECONDS: f64 = 209.0;
    pub const ITERATIONS: [usize; 3] = [6, 6, 5];
    /// Improvement of the target with the modules of s1 and s2 (average), and a module's
    /// improvement of its own robot in the prior work.
    pub const SIMILAR_IMPROVEMENT: f64 = 0.74;
    pub const SELF_IMPROVEMENT: f64 = 0.43;
}

/// What to reproduce.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Options {
    /// The folder the files will be written to (named in the report and the summary only).
    pub out: PathBuf,
    /// A reduced run (120 s of training data, smaller networks, at most 6 iterations per axis).
    pub quick: bool,
    /// Seed of every random draw (excitations, noise, initial weights, batches, Algorithm 1).
    pub seed: u64,
}
