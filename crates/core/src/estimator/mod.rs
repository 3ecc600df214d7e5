//! Algorithm 1, ask/tell: estimate ‖E_{t,s_n}‖∞ = sup_{ω∈W} |G_{s_n}(jω)⁻¹ G_t(jω) − 1| for N sources
//! from sinusoid experiments on the baseline systems, one Gaussian process per source over
//! frequency and the acquisition α(ω) = maxₙ EIₙ(ω).
//!
//! The estimator never runs a robot: `suggest` gives the next experiment, `observe` takes the
//! target's and every source's fitted response at that frequency. Its state is a deterministic
//! function of the configuration and the sequence of observations, so replaying them
//! (`Estimator::replay`) rebuilds it exactly.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use shareguard_gp::{
    expected_improvement, fit_hyperparameters_weighted, Bounds, FitOptions, GaussianProcess,
    GpError, Hyperparameters, Kernel, NoisePrior,
};

use shareguard_lti::hinf_norm::golden_section_maximum;

use crate::experiment::{
    pair_objective_without_transient, pair_transient_gross, paired_standard_error, DurationPolicy,
    ExperimentPlan, FrequencyResponseSample,
};
use crate::soundness::AxisEstimate;

mod flight;
mod options;
pub use flight::{
    Design, FlightAssessment, FlightAssessor, FlightObservation, FlightOptions, FlightPlan,
    PICK_FRACTION,
};
pub use options::{option_key, EstimatorOptions, OptionError};

/// Samples per source up to which every refit is a full hyperparameter search.
const FULL_SEARCH_SAMPLES: usize = 6;
/// Screened points and L-BFGS runs of the lighter, warm-started refits after that.
const WARM_CANDIDATES: usize = 8;
const WARM_STARTS: usize = 2;
/// Likelihood evaluations per run of a warm refit (it starts next to its optimum).
const WARM_EVALUATIONS: usize = 20;
/// A warm refit climbs its second start only when that start is within this many nats of the
/// first run's optimum.
const WARM_CLIMB_MARGIN: f64 = 5.0;
/// A warm run stops once an iteration gains less than this in ln p.
const WARM_COST_TOLERANCE: f64 = 1e-3;

/// The GP's input coordinate u(ω).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InputTransform {
    /// u = ln ω: equal resolution per decade.
    Log,
    /// u = ω.
    Linear,
}

impl InputTransform {
    pub fn forward(&self, omega: f64) -> f64 {
        match self {
            Self::Log => omega.ln(),
            Self::Linear => omega,
        }
    }

    pub fn inverse(&self, u: f64) -> f64 {
        match self {
            Self::Log => u.exp(),
            Self::Linear => u,
        }
    }
}

/// When the estimate counts as converged.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceOptions {
    /// The maximum of every posterior mean may move by at most this fraction between iterations…
    pub relative_tolerance: f64,
    /// … for this many consecutive iterations.
    pub consecutive: usize,
    /// Iterations (experiments) before convergence may be declared.
    pub min_iterations: usize,
    /// A run that reaches this many iterations stops, not converged.
    pub max_iterations: usize,
}

impl Default for ConvergenceOptions {
    fn default() -> Self {
        Self {
            relative_tolerance: 0.005,
            consecutive: 3,
            min_iterations: 4,
            max_iterations: 25,
        }
    }
}

/// p, the steepest log-log slope |d ln|E| / d ln ω| that [`Estimator::upper_band`] allows
/// between two measured frequencies.
pub const ENVELOPE_SLOPE: f64 = 3.0;

/// Everything the estimator needs to know besides the observations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimatorConfig {
    /// W = [ω_min, ω_max], rad/s, 0 < ω_min < ω_max.
    pub band: (f64, f64),
    pub kernel: Kernel,
    pub transform: InputTransform,
    pub convergence: ConvergenceOptions,
    pub duration: DurationPolicy,
    /// Amplitude of the excitation sinusoid.
    pub amplitude: f64,
    pub fit: FitOptions,
    /// Grid points over W for the acquisition and the posterior maxima (then refined).
    pub grid_points: usize,
    pub seed: u64,
    /// One sinusoid per experiment (`paper`) or several per flight (`multisine`, [`flight`]).
    #[serde(default)]
    pub design: Design,
    #[serde(default)]
    pub flight: FlightOptions,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        Self {
            band: (0.1, 20.0),
            kernel: Kernel::Matern52,
            transform: InputTransform::Linear,
            convergence: ConvergenceOptions::default(),
            duration: DurationPolicy::default(),
            amplitude: 1.0,
            fit: FitOptions::default(),
            grid_points: 128,
            seed: 0,
            design: Design::default(),
            flight: FlightOptions::default(),
        }
    }
}

/// Misuse of the estimator or unusable data.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EstimatorError {
    #[error("band [{0}, {1}] rad/s is invalid: need 0 < ω_min < ω_max, both finite")]
    Band(f64, f64),
    #[error(transparent)]
    Setting(#[from] crate::settings::InvalidSetting),
    #[error("no sources: give at least one")]
    NoSources,
    #[error("expected {expected} source samples, got {got}")]
    SourceCount { expected: usize, got: usize },
    #[error("a sample is at ω = {got} rad/s but the experiment was planned at {planned} rad/s")]
    Frequency { planned: f64, got: f64 },
    #[error("source {source_index}: the measured response is zero at ω = {omega} rad/s; its inverse does not exist")]
    ZeroResponse { source_index: usize, omega: f64 },
    #[error("source {source_index}: the measured |Ĝ_s⁻¹ Ĝ_t − 1| or its deviation is not finite at ω = {omega} rad/s")]
    NonFiniteObjective { source_index: usize, omega: f64 },
    #[error("source {source_index}: Gaussian process: {error}")]
    Gp { source_index: usize, error: GpError },
}

impl EstimatorError {
    /// The source (its index among the estimator's sources) the error is about, if any.
    pub fn source_index(&self) -> Option<usize> {
        match self {
            Self::ZeroResponse { source_index, .. }
            | Self::NonFiniteObjective { source_index, .. }
            | Self::Gp { source_index, .. } => Some(*source_index),
            _ => None,
        }
    }
}

/// One iteration's measurements: the plan and the fitted responses of the target and the sources.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    pub plan: ExperimentPlan,
    pub target: FrequencyResponseSample,
    pub sources: Vec<FrequencyResponseSample>,
}

/// The multi-frequency design's prior on the GP's noise scale c (σᵢ² = c·sᵢ², sᵢ each sample's
/// measured standard deviation): ln c ~ N(0, (ln 10 / 2)²), the decade around 1 that bounds c
/// (`fit_source`) at two standard deviations. With one sample per frequency the likelihood is
/// nearly flat in c (four samples cannot tell noise from a smooth curve: on `reproduce --seed 0`'s
/// y pair with s1, ln p varies by 0.02 over the decade) and its maximum lands anywhere in the
/// box — at 0.1, which trusts the samples three times beyond their measured error, or at 4, which
/// flies a flight more; the prior keeps c at the measured scale there, and replicates or a scatter
/// the sᵢ do not explain still move it.
pub const NOISE_SCALE_PRIOR: NoisePrior = NoisePrior {
    median: 1.0,
    log_std: std::f64::consts::LN_10 / 2.0,
};

/// f_n(ω) = |Ĝ_s(jω)⁻¹ Ĝ_t(jω) − 1| and its delta-method standard deviation
/// σ(Ĝ_t − R·Ĝ_s)/|Ĝ_s| with R = Ĝ_t/Ĝ_s ([`paired_standard_error`]: from the two fits' shared
/// local lines where both have them, else √(σ_t² + |R|²σ_s²)).
pub fn objective(target: &FrequencyResponseSample, source: &FrequencyResponseSample) -> (f64, f64) {
    let (gt, gs) = (target.response(), source.response());
    let ratio = gt / gs;
    let value = (ratio - 1.0).norm();
    let std = paired_standard_error(target, source, ratio) / gs.norm();
    (value, std)
}

/// The current estimate for one source: Ê* = μ(ω*) + 3σ(ω*), ω* = argmax_W μ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SourceEstimate {
    pub e_hat: f64,
    pub omega_star_rad_s: f64,
    pub mean: f64,
    pub sigma: f64,
}

/// α = maxₙ EIₙ at every grid point, with the source attaining it.
type Acquisition = Vec<(f64, usize)>;

/// A source's refit: its GP and the runner-up optimum in another basin.
struct SourceFit {
    gp: GaussianProcess,
    alternative: Option<Hyperparameters>,
    evaluations: usize,
}

/// One source's posterior evaluated on the grid over W.
struct SourceGrid {
    /// (u*, μ(u*)), u* = argmax_W μ.
    maximum: (f64, f64),
    /// EIₙ at every grid point.
    expected_improvement: Vec<f64>,
}

/// Algorithm 1's state.
#[derive(Clone, Debug)]
pub struct Estimator {
    config: EstimatorConfig,
    source_count: usize,
    observations: Vec<Observation>,
    /// Per source: samples (u, f, std of f).
    samples: Vec<Vec<(f64, f64, f64)>>,
    /// Per sample (the same for every source): the excitation's energy on its line, a²·T (m²·s,
    /// amplitude a of the line's sinusoid, T the fitted seconds). A fitted response's standard
    /// error scales as 1/(a√T), which is how a flight not yet flown is weighed.
    exposures: Vec<f64>,
    gps: Vec<Option<GaussianProcess>>,
    /// Per source: (u*, μ(u*)), the maximum of the posterior mean over W.
    maxima: Vec<(f64, f64)>,
    /// Per source: the last fit's best optimum in another basin, the next refit's second start.
    alternatives: Vec<Option<Hyperparameters>>,
    /// Per source: likelihood evaluations of the last refit.
    evaluations: Vec<usize>,
    /// Per iteration, per source: max over W of the posterior mean.
    history: Vec<Vec<f64>>,
    next_omega: f64,
    /// The multi-frequency design's flights, its next plan and its stopping test's verdict.
    flights: Vec<FlightObservation>,
    next_flight_plan: Option<FlightPlan>,
    stopped: bool,
}

impl Estimator {
    pub fn new(config: EstimatorConfig, source_count: usize) -> Result<Self, EstimatorError> {
        let (low, high) = config.band;
        if !(low.is_finite() && high.is_finite() && low > 0.0 && low < high) {
            return Err(EstimatorError::Band(low, high));
        }
        config.validate()?;
        if source_count == 0 {
            return Err(EstimatorError::NoSources);
        }
        // Algorithm 1, line 1: ω_sample ~ U(ω_min, ω_max).
        let next_omega = ChaCha8Rng::seed_from_u64(config.seed).random_range(low..high);
        Ok(Self {
            config,
            source_count,
            observations: Vec::new(),
            samples: vec![Vec::new(); source_count],
            exposures: Vec::new(),
            gps: vec![None; source_count],
            maxima: vec![(f64::NAN, f64::NAN); source_count],
            alternatives: vec![None; source_count],
            evaluations: vec![0; source_count],
            history: Vec::new(),
            next_omega,
            flights: Vec::new(),
            next_flight_plan: None,
            stopped: false,
        })
    }

    /// Rebuilds the estimator from its observations, in order.
    pub fn replay(
        config: EstimatorConfig,
        source_count: usize,
        observations: &[Observation],
    ) -> Result<Self, EstimatorError> {
        let mut estimator = Self::new(config, source_count)?;
        for o in observations {
            estimator.observe(o.clone())?;
        }
        Ok(estimator)
    }

    pub fn config(&self) -> &EstimatorConfig {
        &self.config
    }

    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// N, the number of sources estimated.
    pub fn source_count(&self) -> usize {
        self.source_count
    }

    /// Experiments observed: sinusoids of the paper's design and flights of the multi-frequency one.
    pub fn iterations(&self) -> usize {
        self.observations.len() + self.flights.len()
    }

    pub fn flights(&self) -> &[FlightObservation] {
        &self.flights
    }

    /// Source `n`'s fitted pairs (target, source) in the order observed, both designs.
    fn pairs(
        &self,
        n: usize,
    ) -> impl Iterator<Item = (&FrequencyResponseSample, &FrequencyResponseSample)> {
        let paper = self
            .observations
            .iter()
            .filter_map(move |o| Some((&o.target, o.sources.get(n)?)));
        let flights = self.flights.iter().flat_map(move |f| {
            f.sources
                .get(n)
                .into_iter()
                .flat_map(move |sources| f.target.iter().zip(sources))
        });
        paper.chain(flights)
    }

    /// Source `n`'s samples that a transient the settle time did not outlast made read low: per
    /// such sample (ω, F_c = f_c + 3s), f_c the sample with the transient's bias taken out
    /// ([`pair_objective_without_transient`]) where it is above the sample's f, s its standard
    /// deviation. U and the certified Ê* cover them ([`Estimator::upper_band`],
    /// [`Estimator::certified_e_hat`]).
    fn read_low_points(&self, n: usize) -> Vec<(f64, f64)> {
        self.pairs(n)
            .filter_map(|(target, source)| {
                let corrected = pair_objective_without_transient(target, source)?;
                let (f, std) = objective(target, source);
                (corrected > f).then_some((target.omega_rad_s, corrected + 3.0 * std))
            })
            .collect()
    }

    /// The frequencies (rad/s, ascending, each once) of source `n`'s samples read low by a
    /// transient beyond their own 3s: where F_c is above the sample's f + 3s, the correction
    /// raises U there (rule 7 of [`crate::soundness`] names them).
    pub fn read_low(&self, n: usize) -> Vec<f64> {
        self.frequencies_where(n, |target, source| {
            let (f, std) = objective(target, source);
            pair_objective_without_transient(target, source)
                .is_some_and(|corrected| corrected > f + 3.0 * std)
        })
    }

    /// The frequencies (rad/s, ascending, each once) of source `n`'s samples whose transient is
    /// too large to correct ([`pair_transient_gross`]): a certificate must not rest on them
    /// (rule 7 of [`crate::soundness`]).
    pub fn transient_gross(&self, n: usize) -> Vec<f64> {
        self.frequencies_where(n, pair_transient_gross)
    }

    /// The frequencies (rad/s, ascending, each once) of source `n`'s pairs that satisfy `test`.
    fn frequencies_where(
        &self,
        n: usize,
        test: impl Fn(&FrequencyResponseSample, &FrequencyResponseSample) -> bool,
    ) -> Vec<f64> {
        let mut omegas: Vec<f64> = self
            .pairs(n)
            .filter(|(target, source)| test(target, source))
            .map(|(target, _)| target.omega_rad_s)
            .collect();
        omegas.sort_by(f64::total_cmp);
        omegas.dedup();
        omegas
    }

    /// Ê* as a certificate takes it: the estimate's μ(ω*) + 3σ(ω*), or the largest F_c of a
    /// sample a transient made read low where that is higher ([`Estimator::read_low_points`]);
    /// `None` before an estimate.
    pub fn certified_e_hat(&self, n: usize) -> Option<f64> {
        let e_hat = self.estimates().get(n).copied()??.e_hat;
        Some(
            self.read_low_points(n)
                .iter()
                .map(|&(_, upper)| upper)
                .fold(e_hat, f64::max),
        )
    }

    /// Source `n`'s estimate as a certificate takes it: the certified Ê*, ω*, whether the
    /// estimate converged and the samples rule 7 of [`crate::soundness`] names; `None` before an
    /// estimate.
    pub fn axis_estimate(&self, n: usize) -> Option<AxisEstimate> {
        let estimate = self.estimates().get(n).copied()??;
        Some(AxisEstimate {
            e_hat: self.certified_e_hat(n)?,
            omega_star_rad_s: estimate.omega_star_rad_s,
            converged: self.converged(),
            read_low_rad_s: self.read_low(n),
            transient_gross_rad_s: self.transient_gross(n),
        })
    }

    /// (ω, f, std f) of every sample of source `n`.
    pub fn samples(&self, n: usize) -> Vec<(f64, f64, f64)> {
        self.samples[n]
            .iter()
            .map(|&(u, f, s)| (self.config.transform.inverse(u), f, s))
            .collect()
    }

    /// Whether the maximum of every posterior mean has been stable for the configured number of
    /// consecutive iterations.
    pub fn converged(&self) -> bool {
        if self.config.design == Design::Multisine {
            return self.stopped;
        }
        let c = &self.config.convergence;
        if self.history.len() < c.min_iterations.max(c.consecutive + 1) {
            return false;
        }
        let recent = &self.history[self.history.len() - c.consecutive - 1..];
        (0..self.source_count).all(|n| {
            recent.windows(2).all(|w| {
                (w[1][n] - w[0][n]).abs() <= c.relative_tolerance * w[1][n].abs().max(1e-12)
            })
        })
    }

    /// The next experiment, or `None` when converged or out of iterations.
    pub fn suggest(&self) -> Option<ExperimentPlan> {
        if self.converged() || self.iterations() >= self.config.convergence.max_iterations {
            return None;
        }
        Some(
            self.config
                .duration
                .plan(self.next_omega, self.config.amplitude),
        )
    }

    /// Takes the target's and every source's fitted response at the planned frequency, refits every
    /// GP and chooses the next frequency.
    pub fn observe(&mut self, observation: Observation) -> Result<(), EstimatorError> {
        if observation.sources.len() != self.source_count {
            return Err(EstimatorError::SourceCount {
                expected: self.source_count,
                got: observation.sources.len(),
            });
        }
        let planned = observation.plan.omega_rad_s;
        let new_samples =
            self.checked_samples(planned, &observation.target, &observation.sources)?;
        for (samples, sample) in self.samples.iter_mut().zip(new_samples) {
            samples.push(sample);
        }
        let plan = &observation.plan;
        self.exposures
            .push(plan.amplitude * plan.amplitude * (plan.duration_s() - plan.settle_s));
        let (grid, acquisition) = self.refit_all()?;
        self.observations.push(observation);
        self.next_omega = self
            .config
            .transform
            .inverse(self.maximise_acquisition(&grid, &acquisition));
        Ok(())
    }

    /// (u, f, std f) of every source at `planned` from the target's and the sources' samples there,
    /// each checked before any is stored: a refused observation changes nothing.
    fn checked_samples(
        &self,
        planned: f64,
        target: &FrequencyResponseSample,
        sources: &[FrequencyResponseSample],
    ) -> Result<Vec<(f64, f64, f64)>, EstimatorError> {
        for sample in std::iter::once(target).chain(sources) {
            if (sample.omega_rad_s - planned).abs() > 1e-9 * planned {
                return Err(EstimatorError::Frequency {
                    planned,
                    got: sample.omega_rad_s,
                });
            }
        }
        let u = self.config.transform.forward(planned);
        let mut new_samples = Vec::with_capacity(self.source_count);
        for (n, source) in sources.iter().enumerate() {
            if source.response().norm() == 0.0 {
                return Err(EstimatorError::ZeroResponse {
                    source_index: n,
                    omega: planned,
                });
            }
            let (f, std) = objective(target, source);
            if !(f.is_finite() && std.is_finite()) {
                return Err(EstimatorError::NonFiniteObjective {
                    source_index: n,
                    omega: planned,
                });
            }
            new_samples.push((u, f, std));
        }
        Ok(new_samples)
    }

    /// Refits every source's GP to its samples and records the posterior maxima; returns the grid
    /// and α = maxₙ EIₙ on it (with the source attaining it).
    fn refit_all(&mut self) -> Result<(Vec<f64>, Acquisition), EstimatorError> {
        let count = self.iterations() + 1;
        let grid = self.grid();
        // Sources are independent: fit them, and evaluate each posterior on the grid once, in
        // parallel (the result does not depend on the threads).
        let fits: Vec<Result<(SourceFit, SourceGrid), GpError>> = (0..self.source_count)
            .into_par_iter()
            .map(|n| {
                let fit = self.fit_source(n, count)?;
                let grid_values = self.source_grid(n, &fit.gp, &grid);
                Ok((fit, grid_values))
            })
            .collect();
        let mut acquisition = vec![(0.0f64, 0usize); grid.len()];
        for (n, fit) in fits.into_iter().enumerate() {
            let (fit, source_grid) = fit.map_err(|error| EstimatorError::Gp {
                source_index: n,
                error,
            })?;
            for (slot, &ei) in acquisition
                .iter_mut()
                .zip(&source_grid.expected_improvement)
            {
                if ei > slot.0 {
                    *slot = (ei, n);
                }
            }
            self.gps[n] = Some(fit.gp);
            self.alternatives[n] = fit.alternative;
            self.evaluations[n] = fit.evaluations;
            self.maxima[n] = source_grid.maximum;
        }
        self.history
            .push(self.maxima.iter().map(|&(_, value)| value).collect());
        Ok((grid, acquisition))
    }

    /// Fits source n's GP to its samples: prior mean the sample mean; noise variance c·sᵢ² on
    /// sample i, sᵢ its delta-method standard deviation, with c fitted within a decade of 1 (in the
    /// multi-frequency design under [`NOISE_SCALE_PRIOR`]);
    /// amplitude within 10⁻³…10³ of the sample scale; length scale from 2 % of W to 10 × W (in u).
    fn fit_source(&self, n: usize, count: usize) -> Result<SourceFit, GpError> {
        let data = &self.samples[n];
        let inputs: Vec<f64> = data.iter().map(|s| s.0).collect();
        let outputs: Vec<f64> = data.iter().map(|s| s.1).collect();
        let k = outputs.len() as f64;
        let mean = outputs.iter().sum::<f64>() / k;
        let spread = outputs.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / k;
        let scale = spread.max((0.1 * mean).powi(2)).max(1e-12);
        // c multiplies each sample's own variance, so a previous optimum stays one for the samples
        // it was fitted to when a new one arrives.
        let floor = 1e-10 * scale;
        let weights: Vec<f64> = data.iter().map(|s| (s.2 * s.2).max(floor)).collect();
        let (u0, u1) = self.band_u();
        let width = u1 - u0;
        let bounds = Bounds {
            amplitude: (1e-3 * scale, 1e3 * scale),
            length_scale: (0.02 * width, 10.0 * width),
            noise_variance: (0.1, 10.0),
        };
        // Full searches while the data are few; then a lighter search that also starts from the
        // previous optimum (the state stays a function of the observations in order).
        let previous = self.gps[n].as_ref().map(|g| *g.hyperparameters());
        let warm = count > FULL_SEARCH_SAMPLES;
        let options = FitOptions {
            candidates: if warm {
                WARM_CANDIDATES
            } else {
                self.config.fit.candidates
            },
            starts: if warm {
                WARM_STARTS
            } else {
                self.config.fit.starts
            },
            warm_start: if warm { previous } else { None },
            alternative_start: if warm { self.alternatives[n] } else { None },
            climb_margin: if warm {
                WARM_CLIMB_MARGIN
            } else {
                self.config.fit.climb_margin
            },
            evaluations_per_run: if warm {
                WARM_EVALUATIONS
            } else {
                self.config.fit.evaluations_per_run
            },
            gradient_tolerance: if warm {
                1e-4
            } else {
                self.config.fit.gradient_tolerance
            },
            cost_tolerance: if warm {
                WARM_COST_TOLERANCE
            } else {
                self.config.fit.cost_tolerance
            },
            seed: self
                .config
                .seed
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add((n as u64) << 20 | count as u64),
            noise_prior: (self.config.design == Design::Multisine).then_some(NOISE_SCALE_PRIOR),
            ..self.config.fit
        };
        let fit = fit_hyperparameters_weighted(
            self.config.kernel,
            mean,
            &inputs,
            &outputs,
            &weights,
            &bounds,
            &options,
        )?;
        // The multi-frequency design stops on the posterior's own σ, so σ must carry the
        // uncertainty of the mean level too (see `GaussianProcess::with_mean_uncertainty`); the
        // paper's design keeps eq. (4) as it is.
        let gp = GaussianProcess::with_noise_weights(
            self.config.kernel,
            fit.hyperparameters,
            mean,
            &inputs,
            &outputs,
            &weights,
        )?
        .with_mean_uncertainty(self.config.design == Design::Multisine);
        Ok(SourceFit {
            gp,
            alternative: fit.alternative,
            evaluations: fit.evaluations,
        })
    }

    fn band_u(&self) -> (f64, f64) {
        let t = self.config.transform;
        (t.forward(self.config.band.0), t.forward(self.config.band.1))
    }

    fn grid(&self) -> Vec<f64> {
        let (u0, u1) = self.band_u();
        let count = self.config.grid_points.max(8);
        (0..count)
            .map(|i| u0 + (u1 - u0) * i as f64 / (count - 1) as f64)
            .collect()
    }

    /// Source n's posterior on the grid: (u*, max μ) over W (grid, then golden-section
    /// refinement) and EIₙ at every grid point.
    fn source_grid(&self, n: usize, gp: &GaussianProcess, grid: &[f64]) -> SourceGrid {
        let f_max = self.samples[n]
            .iter()
            .map(|x| x.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let predictions = gp.predict_many(grid);
        let means: Vec<f64> = predictions.iter().map(|p| p.0).collect();
        SourceGrid {
            maximum: maximise(grid, &means, &|u| gp.predict(u).0),
            expected_improvement: predictions
                .iter()
                .map(|&(m, v)| expected_improvement(m, v.sqrt(), f_max))
                .collect(),
        }
    }

    /// argmax over W of α(u) = maxₙ EIₙ(u), from its grid values (with the source attaining each):
    /// the best grid point, refined by golden section on the EI of the source attaining it, kept
    /// when α there is higher.
    fn maximise_acquisition(&self, grid: &[f64], acquisition: &[(f64, usize)]) -> f64 {
        let best = |n: usize| {
            self.samples[n]
                .iter()
                .map(|x| x.1)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let expected_improvement_of = |n: usize, u: f64| {
            let (m, v) = self.gps[n].as_ref().expect("fitted").predict(u);
            expected_improvement(m, v.sqrt(), best(n))
        };
        let i = (0..grid.len())
            .max_by(|&a, &b| acquisition[a].0.total_cmp(&acquisition[b].0))
            .expect("non-empty grid");
        let leader = acquisition[i].1;
        let values: Vec<f64> = acquisition.iter().map(|a| a.0).collect();
        let (u, _) = maximise(grid, &values, &|u| expected_improvement_of(leader, u));
        if u == grid[i] {
            return u;
        }
        let alpha = (0..self.source_count)
            .map(|n| expected_improvement_of(n, u))
            .fold(0.0, f64::max);
        if alpha > acquisition[i].0 {
            u
        } else {
            grid[i]
        }
    }

    /// The estimate of every source now.
    pub fn estimates(&self) -> Vec<Option<SourceEstimate>> {
        (0..self.source_count)
            .map(|n| {
                let gp = self.gps[n].as_ref()?;
                let (u, _) = self.maxima[n];
                let (mean, variance) = gp.predict(u);
                let sigma = variance.sqrt();
                Some(SourceEstimate {
                    e_hat: mean + 3.0 * sigma,
                    omega_star_rad_s: self.config.transform.inverse(u),
                    mean,
                    sigma,
                })
            })
            .collect()
    }

    /// Posterior mean and standard deviation of source n at ω (for plots).
    pub fn posterior(&self, n: usize, omega: f64) -> Option<(f64, f64)> {
        let gp = self.gps[n].as_ref()?;
        let (m, v) = gp.predict(self.config.transform.forward(omega));
        Some((m, v.sqrt()))
    }

    /// U(ω), source n's upper value of |E(jω)| at ω (rad/s), the curve the spectral bound
    /// integrates ([`crate::soundness::signal_spectrum`]): the larger of the GP's μ(ω) + 3σ(ω)
    /// (whose value at ω* is Ê*) and the sample envelope of the two measured frequencies
    /// ω_a < ω < ω_b bracketing ω, with F = f + 3s at each,
    ///
    /// min( max(F_a, F_b), F_a (ω/ω_a)^p, F_b (ω_b/ω)^p ),  p = [`ENVELOPE_SLOPE`],
    ///
    /// and beyond the outermost sample the nearest one's F. Algorithm 1 samples where |E| is
    /// largest, so between distant samples the GP's band is an interpolation that is often too
    /// confident (measured: μ + 3σ 9 % below |E| between samples at 0.71 and 5.0 rad/s,
    /// `tests/certified_bound_lti.rs`). The envelope assumes that between two measured frequencies
    /// |E| does not peak above the larger of them and that its log-log slope
    /// |d ln|E| / d ln ω| is at most p there. The slope is the sum of each root's share: in
    /// [0, 1) for a real zero of E, in (−1, 0] for a real pole, within (−2, 2) for a pair damped
    /// at ζ ≥ 1/√2; so p = 3 fails only where more than three real roots' worth act together
    /// between two samples or a lightly damped pair sits there (the GP's band covers a peak it
    /// predicts). The envelope is sharp: for |E| = cω^{±p} and exact samples it equals |E| on the
    /// whole of [ω_a, ω_b]. A sample that a transient the settle time did not outlast made read
    /// low also counts without that transient ([`Estimator::read_low_points`]): U covers what
    /// its own fits' earlier windows say it should have read.
    pub fn upper_band(&self, n: usize, omega: f64) -> Option<f64> {
        let (m, s) = self.posterior(n, omega)?;
        let t = self.config.transform;
        let mut uppers: Vec<(f64, f64)> = self.samples[n]
            .iter()
            .map(|&(u, f, s)| (t.inverse(u), f + 3.0 * s))
            .collect();
        uppers.extend(self.read_low_points(n));
        Some((m + 3.0 * s).max(sample_envelope(&uppers, omega)).max(0.0))
    }

    /// Where source n's U ([`Estimator::upper_band`]) rests on its measurements, rad/s
    /// ([`crate::soundness::measured_support`] of its samples' frequencies, with a hold
    /// experiment's band [0, `covered_below`] when one covers it).
    pub fn measured_support(&self, n: usize, covered_below: Option<f64>) -> Vec<(f64, f64)> {
        crate::soundness::measured_support(&self.measured_frequencies(n), covered_below)
    }

    /// The frequencies of source n's samples, rad/s, in the order measured.
    pub fn measured_frequencies(&self, n: usize) -> Vec<f64> {
        let t = self.config.transform;
        self.samples[n].iter().map(|s| t.inverse(s.0)).collect()
    }

    /// The fitted hyperparameters of source n.
    pub fn hyperparameters(&self, n: usize) -> Option<Hyperparameters> {
        self.gps[n].as_ref().map(|g| *g.hyperparameters())
    }

    /// Source n's Gaussian process over u (see `config().transform`).
    pub fn gaussian_process(&self, n: usize) -> Option<&GaussianProcess> {
        self.gps[n].as_ref()
    }

    /// Likelihood evaluations of each source's last refit.
    pub fn fit_evaluations(&self) -> &[usize] {
        &self.evaluations
    }
}

/// argmax of f over a sorted grid (with its values already computed), refined by golden section
/// between the neighbours of the best grid point; returns (u, f(u)).
fn maximise(grid: &[f64], values: &[f64], f: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let i = (0..grid.len())
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .expect("non-empty grid");
    let (lo, hi) = (grid[i.saturating_sub(1)], grid[(i + 1).min(grid.len() - 1)]);
    let refined = golden_section_maximum(f, lo, hi, 1e-9 * (hi - lo).abs().max(1e-300));
    if refined.1 > values[i] {
        refined
    } else {
        (grid[i], values[i])
    }
}

/// The sample envelope of [`Estimator::upper_band`] at ω (rad/s) from `uppers`, the pairs
/// (ω_i, F_i = f_i + 3s_i): between the bracketing ω_a ≤ ω ≤ ω_b,
/// min(max(F_a, F_b), F_a (ω/ω_a)^p, F_b (ω_b/ω)^p) with p = [`ENVELOPE_SLOPE`]; beyond the
/// outermost sample its F; −∞ without samples. Of several samples at one frequency the largest F
/// counts.
pub fn sample_envelope(uppers: &[(f64, f64)], omega: f64) -> f64 {
    let below = uppers
        .iter()
        .filter(|p| p.0 <= omega)
        .map(|p| p.0)
        .max_by(f64::total_cmp);
    let above = uppers
        .iter()
        .filter(|p| p.0 >= omega)
        .map(|p| p.0)
        .min_by(f64::total_cmp);
    let at = |frequency: f64| {
        uppers
            .iter()
            .filter(|p| p.0 == frequency)
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    match (below, above) {
        (Some(a), Some(b)) => {
            let (lower, upper) = (at(a), at(b));
            let from_below = lower * (omega / a).powf(ENVELOPE_SLOPE);
            let from_above = upper * (b / omega).powf(ENVELOPE_SLOPE);
            lower.max(upper).min(from_below).min(from_above)
        }
        (Some(p), None) | (None, Some(p)) => at(p),
        (None, None) => f64::NEG_INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fitted sample of response g at ω (standard error 1e-3), for the estimator's tests.
    pub(super) fn sample(omega: f64, g: shareguard_lti::Complex64) -> FrequencyResponseSample {
        FrequencyResponseSample {
            omega_rad_s: omega,
            response: [g.re, g.im],
            standard_error: 1e-3,
            harmonic_ratio: 0.0,
            fitted_samples: 100,
            local: None,
        }
    }

    /// |E(jω)| of k·Π(s + z_i)/Π(s + p_j) with real roots: log-log slope in (−#poles, #zeros).
    fn real_root_gain(gain: f64, zeros: &[f64], poles: &[f64], omega: f64) -> f64 {
        let factor = |r: &f64| (omega * omega + r * r).sqrt();
        gain * zeros.iter().map(factor).product::<f64>() / poles.iter().map(factor).product::<f64>()
    }

    proptest::proptest! {
        /// Within both assumptions (|E| monotone, of up to three real zeros or three real poles,
        /// so |slope| < 3 and no peak between samples), the envelope of exact samples is above
        /// |E| everywhere between the outermost samples.
        #[test]
        fn the_envelope_covers_a_gain_within_its_assumptions(
            roots in proptest::collection::vec(0.05f64..20.0, 0..=3),
            rising in proptest::bool::ANY,
            frequencies in proptest::collection::vec(0.1f64..10.0, 2..8),
            gain in 0.01f64..10.0,
        ) {
            let (zeros, poles) = if rising { (roots, Vec::new()) } else { (Vec::new(), roots) };
            let uppers: Vec<(f64, f64)> = frequencies
                .iter()
                .map(|&w| (w, real_root_gain(gain, &zeros, &poles, w)))
                .collect();
            let low = frequencies.iter().copied().fold(f64::INFINITY, f64::min);
            let high = frequencies.iter().copied().fold(0.0, f64::max);
            for k in 0..=400 {
                let w = low * (high / low).powf(k as f64 / 400.0);
                let e = real_root_gain(gain, &zeros, &poles, w);
                proptest::prop_assert!(sample_envelope(&uppers, w) >= e * (1.0 - 1e-12), "{w}");
            }
        }
    }

    /// Sharp: on |E| = cω^p the envelope is |E| itself; a steeper |E| escapes it.
    #[test]
    fn the_envelope_is_exact_on_its_slope_and_escaped_beyond_it() {
        for slope in [ENVELOPE_SLOPE, -ENVELOPE_SLOPE] {
            let e = |w: f64| 0.2 * w.powf(slope);
            let uppers = [(0.5, e(0.5)), (2.0, e(2.0))];
            for k in 0..=50 {
                let w = 0.5 * 4f64.powf(k as f64 / 50.0);
                let relative = sample_envelope(&uppers, w) / e(w) - 1.0;
                assert!(relative.abs() < 1e-12, "{slope} at {w}: {relative}");
            }
        }
        let steeper = |w: f64| 0.2 * w.powf(ENVELOPE_SLOPE + 0.5);
        let uppers = [(0.5, steeper(0.5)), (2.0, steeper(2.0))];
        assert!(sample_envelope(&uppers, 1.0) < steeper(1.0));
        // A peak between two samples above both escapes too: the GP's band is what covers it.
        let peaked = |w: f64| real_root_gain(1.0, &[0.05], &[4.0, 12.5, 18.0], w);
        let uppers_peaked = [(0.1, peaked(0.1)), (40.0, peaked(40.0))];
        assert!(sample_envelope(&uppers_peaked, 2.0) < peaked(2.0));
        assert_eq!(sample_envelope(&[], 1.0), f64::NEG_INFINITY);
        assert_eq!(sample_envelope(&uppers, 3.0), steeper(2.0));
    }

    #[test]
    fn converges_on_a_first_order_pair_and_replays_exactly() {
        use shareguard_lti::{FrequencyResponse, TransferFunction};
        let target = TransferFunction::new(&[1.0], &[0.5, 1.0], 0.0).unwrap();
        let source = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
        let mut estimator = Estimator::new(EstimatorConfig::default(), 1).unwrap();
        while let Some(plan) = estimator.suggest() {
            let w = plan.omega_rad_s;
            estimator
                .observe(Observation {
                    plan,
                    target: sample(w, target.frequency_response(w)),
                    sources: vec![sample(w, source.frequency_response(w))],
                })
                .unwrap();
        }
        let estimate = estimator.estimates()[0].unwrap();
        // |E(j20)| = 0.6·|j10/(1 + j10)| = 0.597, the band supremum at ω_max.
        let truth = 0.6 * 10.0 / 101f64.sqrt();
        assert!(
            estimate.e_hat >= truth * 0.99 && estimate.e_hat <= truth * 1.1,
            "{estimate:?}"
        );
        let replayed =
            Estimator::replay(EstimatorConfig::default(), 1, estimator.observations()).unwrap();
        assert_eq!(replayed.estimates(), estimator.estimates());
        assert_eq!(replayed.converged(), estimator.converged());
    }

    #[test]
    fn misuse_is_refused() {
        assert!(Estimator::new(
            EstimatorConfig {
                band: (1.0, 1.0),
                ..Default::default()
            },
            1
        )
        .is_err());
        assert!(Estimator::new(EstimatorConfig::default(), 0).is_err());
        let mut e = Estimator::new(EstimatorConfig::default(), 2).unwrap();
        let plan = e.suggest().unwrap();
        let w = plan.omega_rad_s;
        let g = shareguard_lti::Complex64::new(1.0, 0.0);
        assert!(matches!(
            e.observe(Observation {
                plan,
                target: sample(w, g),
                sources: vec![sample(w, g)]
            }),
            Err(EstimatorError::SourceCount { .. })
        ));
        assert!(matches!(
            e.observe(Observation {
                plan,
                target: sample(w * 2.0, g),
                sources: vec![sample(w, g); 2]
            }),
            Err(EstimatorError::Frequency { .. })
        ));
    }

    #[test]
    fn unusable_responses_name_the_source_and_change_nothing() {
        let mut e = Estimator::new(EstimatorConfig::default(), 2).unwrap();
        let plan = e.suggest().unwrap();
        let w = plan.omega_rad_s;
        let one = shareguard_lti::Complex64::new(1.0, 0.0);
        let tiny = shareguard_lti::Complex64::new(1e-310, 0.0);
        let error = e
            .observe(Observation {
                plan,
                target: sample(w, one),
                sources: vec![sample(w, one), sample(w, tiny)],
            })
            .unwrap_err();
        assert!(
            matches!(
                error,
                EstimatorError::NonFiniteObjective {
                    source_index: 1,
                    ..
                }
            ),
            "{error:?}"
        );
        assert_eq!(error.source_index(), Some(1));
        let zero = shareguard_lti::Complex64::new(0.0, 0.0);
        let error = e
            .observe(Observation {
                plan,
                target: sample(w, one),
                sources: vec![sample(w, one), sample(w, zero)],
            })
            .unwrap_err();
        assert_eq!(error.source_index(), Some(1));
        assert!(e.samples(0).is_empty() && e.iterations() == 0);
    }
}
