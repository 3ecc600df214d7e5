//! One iteration of Algorithm 1 (`Estimator::observe`) with N = 5 and N = 1000 sources, each with
//! 19 samples already (the timed call adds the 20th), the loop `sklearn_iteration.py` times with
//! scikit-learn. One `observe` refits every source's GP (hyperparameter search; at 20 samples the
//! estimator's warm refit: two L-BFGS runs, from the previous optimum and from the best of 8
//! screened points and the previous runner-up) and evaluates each posterior once on the grid
//! (`grid_points` = 256) for its maximum and for maxₙ EIₙ, both refined by golden section. The configuration is `EstimatorConfig::default()` (GP input
//! u = ω, Matérn 5/2) with `max_iterations` raised to 100 so that nothing stops.
//!
//! ```text
//! cargo bench -p shareguard --bench iteration
//! python3 crates/gp/benches/sklearn_iteration.py
//! ```
//!
//! Synthetic data as in the python script (same construction, not the same random draws: numpy's
//! PCG64 is not reproduced, ChaCha8 seeded 20261216 is used instead): 20 frequencies ωₖ
//! log-uniform in [0.1, 20] rad/s (sorted), τₙ ~ U[0.05, 1], Gₙ = 1/(τₙ s + 1), G_t = 1/(0.3 s + 1).
//! Each `FrequencyResponseSample` is the exact G(jω) plus a complex Gaussian perturbation with
//! E|Ĝ − G|² = 0.001² (0.001/√2 per component) and `standard_error = 0.001`, so the estimator's
//! objective fₙ = |Ĝₙ⁻¹ Ĝ_t − 1| carries noise with delta-method std ≈ 0.0014 at low ω, up to
//! ≈ 0.07 near 20 rad/s for τ = 1. The python script instead adds N(0, 0.01²) to fₙ directly, and
//! its GP input is u = ln ω.
//!
//! Everything but the 20th `observe` (data, replay of the first 19 observations, the clone of the
//! estimator) happens outside the timed region.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use shareguard::certify::{next_experiment, observe_outputs, Experiment};
use shareguard::estimator::{ConvergenceOptions, Design, Estimator, EstimatorConfig, Observation};
use shareguard::experiment::{DurationPolicy, FrequencyResponseSample};
use shareguard_gp::GaussianProcess;
use shareguard_lti::{simulate, Complex64, FrequencyResponse, TransferFunction};

const SEED: u64 = 20261216;
const SAMPLES: usize = 20;
const TAU_TARGET: f64 = 0.3;
const STANDARD_ERROR: f64 = 1e-3;

fn first_order(tau: f64) -> TransferFunction {
    TransferFunction::new(&[1.0], &[tau, 1.0], 0.0).expect("valid first-order system")
}

fn config() -> EstimatorConfig {
    EstimatorConfig {
        convergence: ConvergenceOptions {
            max_iterations: 100,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The 20 observations of `sources` first-order sources, deterministic in `SEED`.
fn observations(sources: usize) -> Vec<Observation> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let (low, high) = (0.1f64.ln(), 20f64.ln());
    let mut omegas: Vec<f64> = (0..SAMPLES)
        .map(|_| rng.random_range(low..high).exp())
        .collect();
    omegas.sort_by(f64::total_cmp);
    let target = first_order(TAU_TARGET);
    let systems: Vec<TransferFunction> = (0..sources)
        .map(|_| first_order(rng.random_range(0.05..=1.0)))
        .collect();
    let noise = Normal::new(0.0, STANDARD_ERROR / 2f64.sqrt()).expect("valid normal");
    let policy = DurationPolicy::default();
    let mut sample = |omega: f64, g: Complex64, window: usize| {
        let g = g + Complex64::new(noise.sample(&mut rng), noise.sample(&mut rng));
        FrequencyResponseSample {
            omega_rad_s: omega,
            response: [g.re, g.im],
            standard_error: STANDARD_ERROR,
            harmonic_ratio: 0.0,
            fitted_samples: window,
            local: None,
        }
    };
    omegas
        .iter()
        .map(|&omega| {
            let plan = policy.plan(omega, 1.0);
            let window =
                plan.sample_count() - (plan.settle_s / plan.sample_period_s).ceil() as usize;
            Observation {
                plan,
                target: sample(omega, target.frequency_response(omega), window),
                sources: systems
                    .iter()
                    .map(|g| sample(omega, g.frequency_response(omega), window))
                    .collect(),
            }
        })
        .collect()
}

/// The estimator after 19 observations of `sources` sources, and the 20th observation.
fn setup(sources: usize) -> (Estimator, Observation) {
    let mut all = observations(sources);
    let last = all.pop().expect("20 observations");
    let before = Estimator::replay(config(), sources, &all).expect("replay of 19 observations");
    assert_eq!(before.iterations(), SAMPLES - 1);
    // Once, outside timing: the call works and leaves an estimator that goes on.
    let mut check = before.clone();
    check.observe(last.clone()).expect("20th observation");
    let next = check.suggest().expect("not stopped at 20 iterations");
    eprintln!(
        "N = {sources}: after 20 samples/source the next ω = {:.4} rad/s",
        next.omega_rad_s
    );
    (before, last)
}

fn bench_iteration(c: &mut Criterion) {
    let mut group = c.benchmark_group("observe_20th");
    for sources in [5usize, 1000] {
        if sources >= 1000 {
            group
                .sample_size(10)
                .warm_up_time(Duration::from_secs(1))
                .measurement_time(Duration::from_secs(20));
        } else {
            group
                .sample_size(50)
                .warm_up_time(Duration::from_secs(2))
                .measurement_time(Duration::from_secs(10));
        }
        // Built on first use, so that a filtered-out benchmark costs nothing.
        let mut state: Option<(Estimator, Observation)> = None;
        group.bench_function(format!("n{sources}"), |b| {
            let (before, last) = state.get_or_insert_with(|| setup(sources));
            b.iter_batched(
                || (before.clone(), last.clone()),
                |(mut estimator, observation)| {
                    estimator.observe(black_box(observation)).expect("observe");
                    estimator
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

/// Sub-steps of the N = 5 iteration, through the public API, for the profile in BENCHMARKS.md:
/// the likelihood evaluations each source's refit made in the 20th `observe`, one likelihood
/// evaluation with and without gradient, and the predictions of the acquisition.
fn bench_substeps(c: &mut Criterion) {
    let sources = 5;
    let mut all = observations(sources);
    let last = all.pop().expect("20 observations");
    let mut after = Estimator::replay(config(), sources, &all).expect("replay");
    after.observe(last).expect("20th observation");
    eprintln!(
        "likelihood evaluations per source in the 20th observe: {:?}",
        after.fit_evaluations()
    );
    let gp = after.gaussian_process(0).expect("fitted").clone();
    let rebuild = || {
        GaussianProcess::with_noise_weights(
            gp.kernel(),
            black_box(*gp.hyperparameters()),
            gp.prior_mean(),
            gp.inputs(),
            gp.outputs(),
            gp.noise_weights(),
        )
        .expect("gp")
    };
    let (u0, u1) = after.config().band;
    let points = after.config().grid_points;
    let grid: Vec<f64> = (0..points)
        .map(|i| u0 + (u1 - u0) * i as f64 / (points - 1) as f64)
        .collect();

    let mut group = c.benchmark_group("substeps_n5");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    group.bench_function("GP build (factorise + solve)", |b| b.iter(rebuild));
    group.bench_function("lml", |b| b.iter(|| gp.log_marginal_likelihood()));
    group.bench_function("lml + gradient", |b| {
        b.iter(|| gp.log_marginal_likelihood_gradient())
    });
    group.bench_function("predict (1 point)", |b| {
        b.iter(|| gp.predict(black_box(3.7)))
    });
    group.bench_function(format!("predict_many ({points} points)"), |b| {
        b.iter(|| gp.predict_many(black_box(&grid)))
    });
    group.finish();
}

/// The time constants of the ask/tell case's five first-order sources, s (the Python benchmark
/// `python/benches/observe.py` uses the same).
const ASK_TELL_TAUS: [f64; 5] = [0.05, 0.2, 0.4, 0.7, 1.0];

/// The ask/tell case: what Python's `Estimator.observe` calls ([`observe_outputs`]: the fit of
/// every output, then `Estimator::observe`), N = 5, the paper's design with 19 experiments already
/// observed, on noise-free outputs simulated by the library (`TransferFunction::simulate` from
/// Python gives the same samples). Returns the estimator, the 20th experiment and its outputs
/// (target first).
fn ask_tell_setup() -> (Estimator, Experiment, Vec<Vec<f64>>) {
    let config = EstimatorConfig {
        design: Design::Paper,
        convergence: ConvergenceOptions {
            min_iterations: 100,
            max_iterations: 100,
            ..Default::default()
        },
        ..Default::default()
    };
    let target = first_order(TAU_TARGET);
    let sources: Vec<TransferFunction> = ASK_TELL_TAUS.iter().map(|&t| first_order(t)).collect();
    let mut estimator = Estimator::new(config, sources.len()).expect("estimator");
    let names = ["target", "s1", "s2", "s3", "s4", "s5"];
    loop {
        let experiment = next_experiment(&estimator).expect("not stopped before 100");
        let reference = experiment.reference().expect("reference");
        let dt = experiment.sample_period_s();
        let outputs: Vec<Vec<f64>> = std::iter::once(&target)
            .chain(&sources)
            .map(|g| simulate(g, &reference, dt).expect("simulation"))
            .collect();
        if estimator.iterations() == SAMPLES - 1 {
            eprintln!(
                "ask/tell N = 5: the 20th experiment at ω = {:.6} rad/s",
                experiment.frequencies_rad_s()[0]
            );
            return (estimator, experiment, outputs);
        }
        let sources: Vec<&[f64]> = outputs[1..].iter().map(Vec::as_slice).collect();
        observe_outputs(&mut estimator, experiment, &names, &outputs[0], &sources)
            .expect("observe");
    }
}

fn bench_ask_tell(c: &mut Criterion) {
    let mut group = c.benchmark_group("ask_tell_20th");
    group
        .sample_size(50)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(10));
    let mut state: Option<(Estimator, Experiment, Vec<Vec<f64>>)> = None;
    let names = ["target", "s1", "s2", "s3", "s4", "s5"];
    group.bench_function("n5", |b| {
        let (before, experiment, outputs) = state.get_or_insert_with(ask_tell_setup);
        b.iter_batched(
            || (before.clone(), experiment.clone()),
            |(mut estimator, experiment)| {
                let sources: Vec<&[f64]> = outputs[1..].iter().map(Vec::as_slice).collect();
                observe_outputs(&mut estimator, experiment, &names, &outputs[0], &sources)
                    .expect("observe");
                estimator
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench_iteration, bench_substeps, bench_ask_tell);
criterion_main!(benches);
