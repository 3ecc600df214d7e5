//! Hyperparameters by maximum marginal likelihood (or, with a [`NoisePrior`], maximum a posteriori):
//! L-BFGS (argmin) on ln θ mapped into the bounds by a logistic function, from a data-driven start
//! and seeded random starts; the best evaluated point wins.

use std::cell::RefCell;

use argmin::core::{CostFunction, Executor, Gradient};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::likelihood::Likelihood;
use crate::regression::check_training_data;
use crate::{GpError, Hyperparameters, Kernel};

/// Box bounds on a, ℓ and σ_n² (each `(low, high)`, 0 < low ≤ high).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub amplitude: (f64, f64),
    pub length_scale: (f64, f64),
    pub noise_variance: (f64, f64),
}

impl Bounds {
    fn log_ranges(&self) -> [(f64, f64); 3] {
        [self.amplitude, self.length_scale, self.noise_variance].map(|(lo, hi)| (lo.ln(), hi.ln()))
    }

    fn is_valid(&self) -> bool {
        [self.amplitude, self.length_scale, self.noise_variance]
            .iter()
            .all(|(lo, hi)| lo.is_finite() && hi.is_finite() && *lo > 0.0 && lo <= hi)
    }
}

/// Settings of the search: `candidates` points are screened by their likelihood (the data-driven
/// start and seeded uniform draws in the log-bounds), and L-BFGS runs from the best `starts` of them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// Screened points (at least 1: the data-driven start).
    pub candidates: usize,
    /// L-BFGS runs, from the best screened points.
    pub starts: usize,
    /// L-BFGS iterations per start.
    pub max_iterations: u64,
    pub seed: u64,
    /// A previous optimum (e.g. from one sample fewer): screened, and always one of the runs' starts.
    pub warm_start: Option<Hyperparameters>,
    /// A previous runner-up (`Fit::alternative`): screened with the candidates, so that it starts
    /// the second run unless a new point screens better.
    pub alternative_start: Option<Hyperparameters>,
    /// A run after the first is made only when its start's ln p is within this margin of the best
    /// point so far (∞: always).
    pub climb_margin: f64,
    /// Likelihood evaluations allowed per L-BFGS run (a stalled line search is cut off).
    pub evaluations_per_run: usize,
    /// L-BFGS stops when −ln p changes by less than this between iterations…
    pub cost_tolerance: f64,
    /// … or the gradient norm (in the logistic coordinates) falls below this.
    pub gradient_tolerance: f64,
    /// A log-normal prior on σ_n²; `None`: the likelihood alone.
    #[serde(default)]
    pub noise_prior: Option<NoisePrior>,
}

/// ln σ_n² ~ N(ln `median`, `log_std`²): the search maximises ln p(y | θ) + ln p(σ_n²) (up to a
/// constant). Where each sample's noise is measured and σ_n² scales those measurements, the data
/// alone often leave σ_n² undetermined (a flat likelihood over a decade with a few samples); the
/// prior then keeps it at the measurements' own scale, and data that call for another scale
/// outweigh it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoisePrior {
    pub median: f64,
    pub log_std: f64,
}

impl NoisePrior {
    /// ln p(σ_n²) + const and its derivative in ln σ_n².
    fn log_density(&self, log_noise: f64) -> (f64, f64) {
        let z = (log_noise - self.median.ln()) / self.log_std;
        (-0.5 * z * z, -z / self.log_std)
    }

    fn is_valid(&self) -> bool {
        self.median.is_finite()
            && self.median > 0.0
            && self.log_std.is_finite()
            && self.log_std > 0.0
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            candidates: 64,
            starts: 3,
            max_iterations: 60,
            seed: 0,
            warm_start: None,
            alternative_start: None,
            climb_margin: f64::INFINITY,
            evaluations_per_run: 150,
            cost_tolerance: 1e-12,
            gradient_tolerance: 1.5e-8,
            noise_prior: None,
        }
    }
}

/// The fitted hyperparameters and their log marginal likelihood.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Fit {
    pub hyperparameters: Hyperparameters,
    /// ln p(y | θ), plus ln p(σ_n²) (up to a constant) with a [`NoisePrior`].
    pub log_marginal_likelihood: f64,
    /// Likelihood evaluations the search made (screening and climbs).
    pub evaluations: usize,
    /// The best end of a run in another basin (a quarter of the log-box away from the optimum),
    /// if any: the next refit's `alternative_start`.
    pub alternative: Option<Hyperparameters>,
}

/// A point z with ln p and its gradient there.
type Evaluation = (Vec<f64>, f64, [f64; 3]);

/// −ln p in the unconstrained coordinates z, θ = lo + (hi − lo)·σ(z) per ln-parameter.
struct Problem<'a> {
    likelihood: RefCell<Likelihood<'a>>,
    ranges: [(f64, f64); 3],
    best: RefCell<Option<Fit>>,
    /// Evaluations left in the current run: a line search that stalls is cut off.
    budget: std::cell::Cell<usize>,
    /// The best point of the current run.
    run_best: RefCell<Option<(Hyperparameters, f64)>>,
    /// Likelihood evaluations so far.
    evaluations: std::cell::Cell<usize>,
    /// The last point evaluated, with ln p and its gradient.
    last: RefCell<Option<Evaluation>>,
    noise_prior: Option<NoisePrior>,
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

impl Problem<'_> {
    fn theta(&self, z: &[f64]) -> [f64; 3] {
        let mut theta = [0.0; 3];
        for k in 0..3 {
            let (lo, hi) = self.ranges[k];
            theta[k] = lo + (hi - lo) * logistic(z[k]);
        }
        theta
    }

    fn z_of(&self, theta: [f64; 3]) -> Vec<f64> {
        (0..3)
            .map(|k| {
                let (lo, hi) = self.ranges[k];
                if hi == lo {
                    return 0.0;
                }
                let p = ((theta[k] - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6);
                (p / (1.0 - p)).ln()
            })
            .collect()
    }

    /// ln p at θ (no gradient), recording the best point seen; `None` when not positive definite.
    fn likelihood(&self, theta: [f64; 3]) -> Option<f64> {
        let hp = Hyperparameters::from_log(theta);
        self.evaluations.set(self.evaluations.get() + 1);
        let (lml, _) = self.likelihood.borrow_mut().evaluate(&hp, false).ok()?;
        let lml = lml + self.prior(theta).0;
        self.record(hp, lml);
        lml.is_finite().then_some(lml)
    }

    /// ln p(σ_n²) and its derivative in ln σ_n² (0 without a prior).
    fn prior(&self, theta: [f64; 3]) -> (f64, f64) {
        self.noise_prior
            .map_or((0.0, 0.0), |p| p.log_density(theta[2]))
    }

    fn record(&self, hp: Hyperparameters, lml: f64) {
        let mut best = self.best.borrow_mut();
        if lml.is_finite() && best.is_none_or(|b| lml > b.log_marginal_likelihood) {
            *best = Some(Fit {
                hyperparameters: hp,
                log_marginal_likelihood: lml,
                evaluations: 0,
                alternative: None,
            });
        }
        let mut run_best = self.run_best.borrow_mut();
        if lml.is_finite() && run_best.is_none_or(|b| lml > b.1) {
            *run_best = Some((hp, lml));
        }
    }

    /// `evaluate` within the run's budget (an error that ends the run once it is spent); `None`
    /// where the covariance is not positive definite or the likelihood is not finite.
    fn evaluate_within_budget(
        &self,
        z: &[f64],
    ) -> Result<Option<(f64, [f64; 3])>, argmin::core::Error> {
        // The line search asks for the cost and then the gradient at the same point: one
        // evaluation serves both.
        if let Some((at, lml, g)) = self.last.borrow().as_ref() {
            if at.as_slice() == z {
                return Ok(Some((*lml, *g)));
            }
        }
        let left = self.budget.get();
        if left == 0 {
            return Err(argmin::core::Error::msg("evaluation budget spent"));
        }
        self.budget.set(left - 1);
        match self.evaluate(z) {
            Ok((lml, g)) if lml.is_finite() && g.iter().all(|x| x.is_finite()) => {
                *self.last.borrow_mut() = Some((z.to_vec(), lml, g));
                Ok(Some((lml, g)))
            }
            _ => Ok(None),
        }
    }

    /// ln p and its gradient in z, recording the best point seen.
    fn evaluate(&self, z: &[f64]) -> Result<(f64, [f64; 3]), GpError> {
        let theta = self.theta(z);
        let hp = Hyperparameters::from_log(theta);
        self.evaluations.set(self.evaluations.get() + 1);
        let (lml, g) = self.likelihood.borrow_mut().evaluate(&hp, true)?;
        let mut g = g.expect("asked for the gradient");
        let (prior, slope) = self.prior(theta);
        let lml = lml + prior;
        g[2] += slope;
        self.record(hp, lml);
        let mut gz = [0.0; 3];
        for k in 0..3 {
            let (lo, hi) = self.ranges[k];
            let s = logistic(z[k]);
            gz[k] = g[k] * (hi - lo) * s * (1.0 - s);
        }
        Ok((lml, gz))
    }
}

/// The problem as argmin sees it (the executor takes ownership of its problem; the best point must
/// outlive every start).
struct Objective<'p, 'a>(&'p Problem<'a>);

impl CostFunction for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Self::Param) -> Result<f64, argmin::core::Error> {
        // An infeasible point is a very high cost, so that the line search backs off.
        Ok(self
            .0
            .evaluate_within_budget(z)?
            .map_or(f64::MAX, |(lml, _)| -lml))
    }
}

impl Gradient for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, z: &Self::Param) -> Result<Vec<f64>, argmin::core::Error> {
        let (_, g) = self.0.evaluate_within_budget(z)?.ok_or_else(|| {
            argmin::core::Error::msg("no gradient: covariance not positive definite")
        })?;
        Ok(g.iter().map(|x| -x).collect())
    }
}

/// Maximises ln p(y | u, θ) over θ within `bounds`, for the prior mean `mean`. The first start is
/// a = var(y), ℓ = (span of u)/4, σ_n² = the geometric mean of its bounds (each clamped into the
/// bounds); the other screened points are drawn from the seed. Deterministic in its arguments.
pub fn fit_hyperparameters(
    kernel: Kernel,
    mean: f64,
    inputs: &[f64],
    outputs: &[f64],
    bounds: &Bounds,
    options: &FitOptions,
) -> Result<Fit, GpError> {
    fit_hyperparameters_weighted(
        kernel,
        mean,
        inputs,
        outputs,
        &vec![1.0; inputs.len()],
        bounds,
        options,
    )
}

/// As [`fit_hyperparameters`] with heteroscedastic noise σ_n² wᵢ on sample i.
pub fn fit_hyperparameters_weighted(
    kernel: Kernel,
    mean: f64,
    inputs: &[f64],
    outputs: &[f64],
    noise_weights: &[f64],
    bounds: &Bounds,
    options: &FitOptions,
) -> Result<Fit, GpError> {
    check_training_data(inputs, outputs, noise_weights)?;
    if !bounds.is_valid() || options.noise_prior.is_some_and(|p| !p.is_valid()) {
        return Err(GpError::InvalidHyperparameters {
            amplitude: bounds.amplitude.0,
            length_scale: bounds.length_scale.0,
            noise_variance: bounds.noise_variance.0,
        });
    }
    let centred: Vec<f64> = outputs.iter().map(|y| y - mean).collect();
    let problem = Problem {
        likelihood: RefCell::new(Likelihood::new(kernel, inputs, noise_weights, &centred)),
        ranges: bounds.log_ranges(),
        best: RefCell::new(None),
        budget: std::cell::Cell::new(0),
        run_best: RefCell::new(None),
        evaluations: std::cell::Cell::new(0),
        last: RefCell::new(None),
        noise_prior: options.noise_prior,
    };
    let n = outputs.len() as f64;
    let variance = centred.iter().map(|y| y * y).sum::<f64>() / n;
    let (low, high) = inputs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &u| {
            (a.min(u), b.max(u))
        });
    let clamp = |v: f64, (lo, hi): (f64, f64)| v.ln().clamp(lo, hi);
    let ranges = problem.ranges;
    let first = [
        clamp(variance.max(1e-300), ranges[0]),
        clamp(((high - low) / 4.0).max(1e-300), ranges[1]),
        0.5 * (ranges[2].0 + ranges[2].1),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut candidates = vec![first];
    for _ in 1..options.candidates.max(1) {
        candidates.push(ranges.map(|(lo, hi)| {
            if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                lo
            }
        }));
    }
    if let Some(alternative) = options.alternative_start {
        let theta = alternative.to_log();
        candidates.push([0, 1, 2].map(|k| theta[k].clamp(ranges[k].0, ranges[k].1)));
    }
    let mut screened: Vec<(f64, [f64; 3])> = candidates
        .into_iter()
        .filter_map(|theta| {
            let lml = problem.likelihood(theta)?;
            Some((lml, theta))
        })
        .collect();
    screened.sort_by(|a, b| b.0.total_cmp(&a.0));
    // The best screened points, each a quarter of the box away from those chosen before (in the
    // normalised log-box), so that the runs climb different basins.
    let spread = |a: &[f64; 3], b: &[f64; 3]| {
        (0..3)
            .map(|k| {
                let (lo, hi) = ranges[k];
                if hi > lo {
                    ((a[k] - b[k]) / (hi - lo)).powi(2)
                } else {
                    0.0
                }
            })
            .sum::<f64>()
            .sqrt()
    };
    let mut chosen: Vec<(f64, [f64; 3])> = Vec::new();
    if let Some(warm) = options.warm_start {
        let theta = warm.to_log();
        let theta = [0, 1, 2].map(|k| theta[k].clamp(ranges[k].0, ranges[k].1));
        chosen.push((
            problem.likelihood(theta).unwrap_or(f64::NEG_INFINITY),
            theta,
        ));
    }
    for &(lml, theta) in &screened {
        if chosen.len() >= options.starts.max(1) {
            break;
        }
        if chosen.iter().all(|(_, c)| spread(c, &theta) > 0.25) {
            chosen.push((lml, theta));
        }
    }
    let mut ends = Vec::new();
    for (index, &(lml, start)) in chosen.iter().enumerate() {
        let best = problem
            .best
            .borrow()
            .map_or(f64::NEG_INFINITY, |b| b.log_marginal_likelihood);
        if index > 0 && lml < best - options.climb_margin {
            // Not competitive now: kept, unclimbed, as a candidate for the next refit.
            ends.push((Hyperparameters::from_log(start), lml));
            continue;
        }
        problem.budget.set(options.evaluations_per_run);
        *problem.run_best.borrow_mut() = None;
        let z0 = problem.z_of(start);
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), 5);
        let solver = match solver
            .with_tolerance_cost(options.cost_tolerance)
            .and_then(|s| s.with_tolerance_grad(options.gradient_tolerance))
        {
            Ok(s) => s,
            Err(_) => continue,
        };
        // A failed line search ends this start; the best point it evaluated is kept.
        let _ = Executor::new(Objective(&problem), solver)
            .configure(|state| state.param(z0).max_iters(options.max_iterations))
            .run();
        ends.extend(problem.run_best.borrow_mut().take());
    }
    let evaluations = problem.evaluations.get();
    problem
        .best
        .into_inner()
        .map(|fit| {
            let optimum = fit.hyperparameters.to_log();
            let alternative = ends
                .iter()
                .filter(|(hp, _)| spread(&hp.to_log(), &optimum) > 0.25)
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(hp, _)| *hp);
            Fit {
                evaluations,
                alternative,
                ..fit
            }
        })
        .ok_or(GpError::NotPositiveDefinite { jitter: f64::NAN })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_smooth_function_and_is_deterministic() {
        let x: Vec<f64> = (0..12).map(|i| -2.0 + 4.0 * i as f64 / 11.0).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|u| (1.3 * u).sin() + 0.01 * (7.0 * u).cos())
            .collect();
        let bounds = Bounds {
            amplitude: (1e-4, 1e2),
            length_scale: (1e-2, 1e2),
            noise_variance: (1e-8, 1e-1),
        };
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let a = fit_hyperparameters(
            Kernel::Matern52,
            mean,
            &x,
            &y,
            &bounds,
            &FitOptions::default(),
        )
        .unwrap();
        let b = fit_hyperparameters(
            Kernel::Matern52,
            mean,
            &x,
            &y,
            &bounds,
            &FitOptions::default(),
        )
        .unwrap();
        assert_eq!(a, b);
        assert!(a.hyperparameters.length_scale > 0.3 && a.hyperparameters.length_scale < 10.0);
        assert!(a.hyperparameters.noise_variance < 1e-2);
    }

    /// Noise scale c (σᵢ² = c·wᵢ) and the GP's fit on `inputs`, with the measured variances
    /// `weights`, within c ∈ [0.1, 10], with or without the log-normal prior.
    fn noise_scale(inputs: &[f64], outputs: &[f64], weights: &[f64], prior: bool) -> Fit {
        let spread = outputs.iter().map(|y| y * y).sum::<f64>() / outputs.len() as f64;
        let bounds = Bounds {
            amplitude: (1e-3 * spread, 1e3 * spread),
            length_scale: (0.05, 30.0),
            noise_variance: (0.1, 10.0),
        };
        let options = FitOptions {
            noise_prior: prior.then_some(NoisePrior {
                median: 1.0,
                log_std: 0.5,
            }),
            ..FitOptions::default()
        };
        let mean = outputs.iter().sum::<f64>() / outputs.len() as f64;
        fit_hyperparameters_weighted(
            Kernel::Matern52,
            mean,
            inputs,
            outputs,
            weights,
            &bounds,
            &options,
        )
        .unwrap()
    }

    /// Four samples of a smooth curve with measured standard errors: the likelihood is nearly flat
    /// in c over its decade, so maximum likelihood puts c anywhere (here at an edge); with the
    /// prior c stays within a factor 1.5 of 1. Exact samples (c = 0 would be right) are the
    /// likelihood's extreme case: it goes to the lower bound, the prior keeps c near 1.
    #[test]
    fn the_noise_prior_holds_an_undetermined_scale_at_the_measured_one() {
        let x = [0.625, 1.249, 1.874, 2.498];
        let y = [0.0046, 0.0202, 0.0426, 0.0740];
        let w = [0.0008f64, 0.0002, 0.0005, 0.001].map(|s| s * s);
        let free = noise_scale(&x, &y, &w, false);
        let held = noise_scale(&x, &y, &w, true);
        let c = held.hyperparameters.noise_variance;
        assert!((1.0 / 1.5..=1.5).contains(&c), "c = {c}");
        let likelihood_gap = (free.log_marginal_likelihood
            - (held.log_marginal_likelihood + 0.5 * (c.ln() / 0.5).powi(2)))
        .abs();
        assert!(likelihood_gap < 0.5, "{likelihood_gap}");
        let exact: Vec<f64> = x.iter().map(|u| 0.012 * u * u).collect();
        assert!(
            noise_scale(&x, &exact, &w, false)
                .hyperparameters
                .noise_variance
                < 0.11
        );
        let c = noise_scale(&x, &exact, &w, true)
            .hyperparameters
            .noise_variance;
        assert!((0.5..=1.0).contains(&c), "c = {c}");
    }

    /// Data that call for another scale outweigh the prior: 40 samples of a constant whose scatter
    /// is 2.5× the stated standard error (c = 6.25) read c ≥ 3 (the posterior between the prior's
    /// 1 and the scatter's 6.25, nearer the data), and with the stated error right (c = 1) c
    /// within 1.5 of 1.
    #[test]
    fn the_noise_prior_yields_to_a_measured_scatter() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut normal = || {
            let (u, v): (f64, f64) = (rng.random(), rng.random());
            (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let x: Vec<f64> = (0..40).map(|i| 0.1 * i as f64).collect();
        for (factor, range) in [(2.5, 3.0..=10.0), (1.0, 1.0 / 1.5..=1.5)] {
            let y: Vec<f64> = x.iter().map(|_| 1.0 + factor * 0.01 * normal()).collect();
            let fit = noise_scale(&x, &y, &vec![1e-4; x.len()], true);
            let c = fit.hyperparameters.noise_variance;
            assert!(range.contains(&c), "scatter {factor}: c = {c}");
        }
    }

    #[test]
    fn the_noise_prior_slope_is_its_derivative() {
        let prior = NoisePrior {
            median: 2.0,
            log_std: 0.7,
        };
        for x in [-3.0, -0.2, 0.69, 2.5] {
            let h = 1e-6;
            let numeric = (prior.log_density(x + h).0 - prior.log_density(x - h).0) / (2.0 * h);
            assert!((numeric - prior.log_density(x).1).abs() < 1e-6, "{x}");
        }
        assert_eq!(prior.log_density(2.0f64.ln()).0, 0.0);
    }
}
