//! One iteration of Algorithm 1 (`Estimator::observe`) with N = 5 and N = 1000 sources, each with
//! 19 samples already (the timed call adds the 20th), the loop `sklearn_iteration.py` times with
//! scikit-learn. One `observe` refits every source's GP (hyperparameter search; at 20 samples the
//! estimator's warm refit: 16 screened candidates plus the previous optimum, 2 L-BFGS runs) and
//! maximises maxₙ EIₙ over the grid (`grid_points` = 256) plus golden-section refinement; it also
//! finds every posterior maximum. The configuration is `EstimatorConfig::default()` (GP input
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
use shareguard::estimator::{ConvergenceOptions, Estimator, EstimatorConfig, Observation};
use shareguard::experiment::{DurationPolicy, FrequencyResponseSample};
use shareguard_gp::{fit_hyperparameters_weighted, Bounds, FitOptions, GaussianProcess, Kernel};
use shareguard_lti::{Complex64, FrequencyResponse, TransferFunction};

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

/// Source n's fit problem as `Estimator::fit_source` builds it (copied: that function is private):
/// (prior mean, inputs u = ω, outputs f, noise weights, bounds).
struct SourceProblem {
    mean: f64,
    inputs: Vec<f64>,
    outputs: Vec<f64>,
    weights: Vec<f64>,
    bounds: Bounds,
}

fn source_problem(estimator: &Estimator, n: usize) -> SourceProblem {
    let data = estimator.samples(n);
    let k = data.len() as f64;
    let inputs: Vec<f64> = data.iter().map(|s| s.0).collect();
    let outputs: Vec<f64> = data.iter().map(|s| s.1).collect();
    let mean = outputs.iter().sum::<f64>() / k;
    let spread = outputs.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / k;
    let scale = spread.max((0.1 * mean).powi(2)).max(1e-12);
    let floor = 1e-10 * scale;
    let weights = data.iter().map(|s| (s.2 * s.2).max(floor)).collect();
    let (u0, u1) = estimator.config().band;
    let width = u1 - u0;
    SourceProblem {
        mean,
        inputs,
        outputs,
        weights,
        bounds: Bounds {
            amplitude: (1e-3 * scale, 1e3 * scale),
            length_scale: (0.02 * width, 10.0 * width),
            noise_variance: (0.1, 10.0),
        },
    }
}

/// The options `Estimator::fit_source` uses for source n at 20 samples (copied: a warm refit,
/// 16 candidates, 2 runs of at most 30 evaluations, gradient tolerance 1e-4, from the previous
/// optimum).
fn warm_options(before: &Estimator, n: usize) -> FitOptions {
    FitOptions {
        candidates: 8,
        starts: 2,
        warm_start: before.hyperparameters(n),
        evaluations_per_run: 20,
        gradient_tolerance: 1e-4,
        cost_tolerance: 1e-6,
        seed: (n as u64) << 20 | SAMPLES as u64,
        ..FitOptions::default()
    }
}

fn fit(p: &SourceProblem, options: &FitOptions) -> shareguard_gp::Fit {
    fit_hyperparameters_weighted(
        Kernel::Matern52,
        p.mean,
        &p.inputs,
        &p.outputs,
        &p.weights,
        &p.bounds,
        options,
    )
    .expect("fit")
}

/// A prototype of a cheaper likelihood evaluation, for the profile only (not used by the
/// estimator): ln p and ∂ ln p/∂(ln a, ln ℓ, ln σ_n²) for the Matérn 5/2 kernel on plain arrays,
/// with one exp per pair i ≤ j shared by K and ∂K/∂ln ℓ, and K⁻¹ = L⁻ᵀ L⁻¹ from the triangular
/// inverse instead of `Cholesky::inverse` (no jitter handling: the caller's K must factorise).
fn prototype_lml_gradient(
    hp: &shareguard_gp::Hyperparameters,
    inputs: &[f64],
    weights: &[f64],
    centred: &[f64],
) -> (f64, [f64; 3]) {
    let n = inputs.len();
    let (a, l) = (hp.amplitude, hp.length_scale);
    let mut k = vec![0.0; n * n];
    let mut dk = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let q = 5f64.sqrt() * (inputs[i] - inputs[j]).abs() / l;
            let e = (-q).exp();
            k[i * n + j] = a * (1.0 + q + q * q / 3.0) * e;
            dk[i * n + j] = a * q * q * (1.0 + q) / 3.0 * e;
        }
    }
    // Cholesky of K + σ_n² diag(w), lower triangle, row-major.
    let mut c = k.clone();
    for i in 0..n {
        c[i * n + i] += hp.noise_variance * weights[i];
        for j in 0..=i {
            let mut sum = c[i * n + j];
            for m in 0..j {
                sum -= c[i * n + m] * c[j * n + m];
            }
            c[i * n + j] = if i == j {
                sum.sqrt()
            } else {
                sum / c[j * n + j]
            };
        }
    }
    // α = K_y⁻¹ (y − m) and L⁻¹ by forward substitution.
    let mut z = centred.to_vec();
    for i in 0..n {
        for m in 0..i {
            z[i] -= c[i * n + m] * z[m];
        }
        z[i] /= c[i * n + i];
    }
    let mut alpha = z;
    for i in (0..n).rev() {
        for m in i + 1..n {
            alpha[i] -= c[m * n + i] * alpha[m];
        }
        alpha[i] /= c[i * n + i];
    }
    let mut inv = vec![0.0; n * n];
    for j in 0..n {
        inv[j * n + j] = 1.0 / c[j * n + j];
        for i in j + 1..n {
            let mut sum = 0.0;
            for m in j..i {
                sum -= c[i * n + m] * inv[m * n + j];
            }
            inv[i * n + j] = sum / c[i * n + i];
        }
    }
    let (mut g_a, mut g_l, mut g_n) = (0.0, 0.0, 0.0);
    for i in 0..n {
        for j in 0..=i {
            // (K_y⁻¹)ᵢⱼ = Σ_{m ≥ i} (L⁻¹)ₘᵢ (L⁻¹)ₘⱼ.
            let kinv: f64 = (i..n).map(|m| inv[m * n + i] * inv[m * n + j]).sum();
            let w = alpha[i] * alpha[j] - kinv;
            let twice = if i == j { 1.0 } else { 2.0 };
            g_a += twice * w * k[i * n + j];
            g_l += twice * w * dk[i * n + j];
            if i == j {
                g_n += w * hp.noise_variance * weights[i];
            }
        }
    }
    let fit: f64 = centred.iter().zip(&alpha).map(|(y, a)| y * a).sum();
    let log_det: f64 = (0..n).map(|i| c[i * n + i].ln()).sum();
    let lml = -0.5 * fit - log_det - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
    (lml, [0.5 * g_a, 0.5 * g_l, 0.5 * g_n])
}

/// Sub-steps of the N = 5 iteration, through the public API, for the profile in BENCHMARKS.md:
/// the hyperparameter searches of the 20th `observe` (all five sources, then source 0 under other
/// `FitOptions`), one likelihood evaluation with and without gradient, and the predictions of
/// the acquisition.
fn bench_substeps(c: &mut Criterion) {
    let sources = 5;
    let mut all = observations(sources);
    let last = all.pop().expect("20 observations");
    let before = Estimator::replay(config(), sources, &all).expect("replay");
    let mut after = before.clone();
    after.observe(last).expect("20th observation");
    let problems: Vec<SourceProblem> = (0..sources).map(|n| source_problem(&after, n)).collect();
    let options: Vec<FitOptions> = (0..sources).map(|n| warm_options(&before, n)).collect();
    for n in 0..sources {
        let reproduced = fit(&problems[n], &options[n]).hyperparameters;
        if Some(reproduced) != after.hyperparameters(n) {
            eprintln!(
                "warning: source {n}: the copy of fit_source no longer matches the estimator \
                 ({reproduced:?} vs {:?})",
                after.hyperparameters(n)
            );
        }
    }
    let p = &problems[0];
    let warm = options[0];
    let variants = [
        ("fit_warm_16c_2s (as observe)", warm),
        (
            "fit_warm_1c_1s",
            FitOptions {
                candidates: 1,
                starts: 1,
                ..warm
            },
        ),
        (
            "fit_warm_1c_1s_10ev",
            FitOptions {
                candidates: 1,
                starts: 1,
                evaluations_per_run: 10,
                ..warm
            },
        ),
        (
            "fit_full_64c_3s (FitOptions::default)",
            FitOptions {
                seed: warm.seed,
                ..FitOptions::default()
            },
        ),
    ];
    // How far each source's previous optimum is from the new one: ∇ ln p at the previous
    // hyperparameters with the 20th sample added, and ln p after warm runs of a few evaluations.
    for n in 0..sources {
        let q = &problems[n];
        let previous = before.hyperparameters(n).expect("fitted");
        let at_previous = GaussianProcess::with_noise_weights(
            Kernel::Matern52,
            previous,
            q.mean,
            &q.inputs,
            &q.outputs,
            &q.weights,
        )
        .expect("gp");
        let lml = |evaluations: usize| {
            fit(
                q,
                &FitOptions {
                    candidates: 1,
                    starts: 1,
                    evaluations_per_run: evaluations,
                    ..options[n]
                },
            )
            .log_marginal_likelihood
        };
        eprintln!(
            "source {n}: at the previous optimum ln p = {:.4}, d ln p/d ln θ = {:.3?}; \
             one warm run of 5/10/30 evaluations: {:.4}/{:.4}/{:.4}; as observe: {:.4} \
             ({} evaluations)",
            at_previous.log_marginal_likelihood(),
            at_previous.log_marginal_likelihood_gradient(),
            lml(5),
            lml(10),
            lml(30),
            fit(q, &options[n]).log_marginal_likelihood,
            fit(q, &options[n]).evaluations
        );
    }
    for (name, options) in &variants {
        let f = fit(p, options);
        eprintln!(
            "source 0, {name}: ln p = {:.6} after {} evaluations, {:?}",
            f.log_marginal_likelihood, f.evaluations, f.hyperparameters
        );
    }
    let hp = after.hyperparameters(0).expect("fitted");
    let build = || {
        GaussianProcess::with_noise_weights(
            Kernel::Matern52,
            black_box(hp),
            p.mean,
            &p.inputs,
            &p.outputs,
            &p.weights,
        )
        .expect("gp")
    };
    let gp = build();
    let centred: Vec<f64> = p.outputs.iter().map(|y| y - p.mean).collect();
    let (lml, gradient) = prototype_lml_gradient(&hp, &p.inputs, &p.weights, &centred);
    let (lml_gp, gradient_gp) = (
        gp.log_marginal_likelihood(),
        gp.log_marginal_likelihood_gradient(),
    );
    assert!(
        (lml - lml_gp).abs() <= 1e-9 * lml_gp.abs().max(1.0),
        "{lml} vs {lml_gp}"
    );
    for (x, y) in gradient.iter().zip(gradient_gp) {
        assert!(
            (x - y).abs() <= 1e-7 * (1.0 + y.abs()),
            "{gradient:?} vs {gradient_gp:?}"
        );
    }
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
    group.bench_function("fit all 5 sources (as observe)", |b| {
        b.iter(|| {
            for (p, o) in problems.iter().zip(&options) {
                black_box(fit(p, black_box(o)));
            }
        })
    });
    for (name, options) in &variants {
        group.bench_function(format!("source 0 {name}"), |b| {
            b.iter(|| fit(p, black_box(options)))
        });
    }
    group.bench_function("lml (GP build: factorise + solve)", |b| {
        b.iter(|| build().log_marginal_likelihood())
    });
    group.bench_function("lml + gradient", |b| {
        b.iter(|| build().log_marginal_likelihood_gradient())
    });
    group.bench_function(
        "prototype lml + gradient (not used by the estimator)",
        |b| b.iter(|| prototype_lml_gradient(black_box(&hp), &p.inputs, &p.weights, &centred)),
    );
    group.bench_function("predict (1 point)", |b| {
        b.iter(|| gp.predict(black_box(3.7)))
    });
    group.bench_function(format!("predict_many ({points} points)"), |b| {
        b.iter(|| gp.predict_many(black_box(&grid)))
    });
    group.finish();
}

criterion_group!(benches, bench_iteration, bench_substeps);
criterion_main!(benches);
