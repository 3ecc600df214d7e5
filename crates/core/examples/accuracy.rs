//! Accuracy of Algorithm 1 on three synthetic fleets (N = 5 sources each): the ratio Ê*/(true band
//! supremum of |E|, exact delays) over 20 seeds, W = [0.1, 20] rad/s, noise std 0.01 at amplitude 1.
//!
//! cargo run --release -p shareguard --example accuracy [-- SEEDS [log|linear] [multisine]]
//! (`multisine`: the multi-frequency design instead of the paper's).

use shareguard::certify::run_design;
use shareguard::estimator::{Design, Estimator, EstimatorConfig, InputTransform};
use shareguard::robot::Robot;
use shareguard_lti::ErrorSystem;

#[path = "../tests/common/fleets.rs"]
mod fleets;
use fleets::{config, fleets, robots};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let transform = if args.iter().any(|a| a == "log") {
        InputTransform::Log
    } else if args.iter().any(|a| a == "linear") {
        InputTransform::Linear
    } else {
        EstimatorConfig::default().transform
    };
    let design = if args.iter().any(|a| a == "multisine") {
        Design::Multisine
    } else {
        Design::Paper
    };
    let band = (0.1, 20.0);
    let mut all = Vec::new();
    for (name, target, sources) in fleets() {
        let truths: Vec<f64> = sources
            .iter()
            .map(|s| {
                ErrorSystem::new(&target, s)
                    .unwrap()
                    .band_supremum(band.0, band.1)
                    .unwrap()
                    .value
            })
            .collect();
        let start = std::time::Instant::now();
        let results: Vec<(Vec<f64>, usize, bool, f64)> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..2u64)
                .map(|worker| {
                    let (target, sources, truths) = (&target, &sources, &truths);
                    scope.spawn(move || {
                        (0..seeds)
                            .filter(|seed| seed % 2 == worker)
                            .map(|seed| {
                                let mut convergence =
                                    shareguard::estimator::ConvergenceOptions::default();
                                if let Some(v) =
                                    std::env::var("TOL").ok().and_then(|v| v.parse().ok())
                                {
                                    convergence.relative_tolerance = v;
                                }
                                if let Some(v) = std::env::var("CONSECUTIVE")
                                    .ok()
                                    .and_then(|v| v.parse().ok())
                                {
                                    convergence.consecutive = v;
                                }
                                let mut config = EstimatorConfig {
                                    band,
                                    transform,
                                    convergence,
                                    ..config(design, seed)
                                };
                                if let Some(v) =
                                    std::env::var("SETTLE").ok().and_then(|v| v.parse().ok())
                                {
                                    config.flight.settle_s = v;
                                }
                                if let Some(v) = std::env::var("FREQUENCIES")
                                    .ok()
                                    .and_then(|v| v.parse().ok())
                                {
                                    config.flight.max_frequencies = v;
                                }
                                let (mut t, mut robots) = robots(target, sources, seed);
                                let mut refs: Vec<&mut dyn Robot> =
                                    robots.iter_mut().map(|r| r as &mut dyn Robot).collect();
                                let mut estimator = Estimator::new(config, sources.len()).unwrap();
                                let trace = std::env::var("TRACE").is_ok();
                                let clock = std::time::Instant::now();
                                run_design(&mut estimator, &mut t, &mut refs, &mut |e| {
                                    if trace {
                                        trace_flight(name, seed, e);
                                    }
                                    if let (true, Some(o)) = (trace, e.observations().last()) {
                                        eprintln!(
                                            "seed {seed} it {} ω {:.4} t {:.2}s",
                                            e.iterations(),
                                            o.plan.omega_rad_s,
                                            clock.elapsed().as_secs_f64()
                                        );
                                    }
                                })
                                .unwrap();
                                let estimates: Vec<f64> = estimator
                                    .estimates()
                                    .iter()
                                    .map(|e| e.unwrap().e_hat)
                                    .collect();
                                if std::env::var("OUTLIERS").is_ok() {
                                    for (n, e) in estimator.estimates().iter().enumerate() {
                                        let e = e.unwrap();
                                        let ratio = e.e_hat / truths[n];
                                        if !(1.0..=1.1).contains(&ratio) {
                                            eprintln!(
                                                "{name}: seed {seed} source {n}: ratio {ratio:.4} \
                                                 after {} iterations, {e:?}, {:?}",
                                                estimator.iterations(),
                                                estimator.hyperparameters(n).unwrap()
                                            );
                                            if std::env::var("SAMPLES").is_ok() {
                                                eprintln!(
                                                    "   samples {:?}",
                                                    estimator
                                                        .samples(n)
                                                        .iter()
                                                        .map(|p| format!(
                                                            "{:.2}:{:.4}±{:.4}",
                                                            p.0, p.1, p.2
                                                        ))
                                                        .collect::<Vec<_>>()
                                                );
                                            }
                                        }
                                    }
                                }
                                (
                                    estimates,
                                    estimator.iterations(),
                                    estimator.converged(),
                                    t.seconds_flown(),
                                )
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap())
                .collect()
        });
        let mut ratios = Vec::new();
        let mut iterations = Vec::new();
        let mut seconds = Vec::new();
        let mut not_converged = 0;
        for (estimates, its, converged, secs) in &results {
            for (e, truth) in estimates.iter().zip(&truths) {
                ratios.push(e / truth);
            }
            iterations.push(*its as f64);
            seconds.push(*secs);
            not_converged += usize::from(!converged);
        }
        if std::env::var("DETAIL").is_ok() {
            for (i, truth) in truths.iter().enumerate() {
                let mut r: Vec<f64> = ratios
                    .iter()
                    .skip(i)
                    .step_by(truths.len())
                    .copied()
                    .collect();
                r.sort_by(f64::total_cmp);
                println!(
                    "    source {i} (truth {truth:.4}): min {:.4} median {:.4} max {:.4}",
                    r[0],
                    r[r.len() / 2],
                    r[r.len() - 1]
                );
            }
        }
        summarise(
            name,
            &truths,
            &ratios,
            &iterations,
            &seconds,
            not_converged,
            start.elapsed().as_secs_f64(),
        );
        all.extend(ratios);
    }
    let inside = all.iter().filter(|r| (1.0..=1.10).contains(*r)).count();
    let minimum = all.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "\nall fleets ({transform:?}): {} source-runs, {:.1} % in [1.00, 1.10], minimum ratio {:.4}",
        all.len(),
        100.0 * inside as f64 / all.len() as f64,
        minimum
    );
}

/// With TRACE: the last flight of the multi-frequency design and every source's Ê*@ω*±σ after it.
fn trace_flight(name: &str, seed: u64, e: &Estimator) {
    let Some(f) = e.flights().last() else { return };
    let estimates: Vec<String> = e
        .estimates()
        .iter()
        .flatten()
        .map(|x| format!("{:.3}@{:.2}±{:.4}", x.e_hat, x.omega_star_rad_s, x.sigma))
        .collect();
    let frequencies: Vec<String> = f
        .plan
        .frequencies_rad_s()
        .iter()
        .map(|w| format!("{w:.2}"))
        .collect();
    eprintln!(
        "{name} seed {seed} flight {} window {:.2} s refinement {}: ω {} | {}",
        e.flights().len(),
        f.plan.window_s,
        f.plan.refinement,
        frequencies.join(" "),
        estimates.join(" ")
    );
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn summarise(
    name: &str,
    truths: &[f64],
    ratios: &[f64],
    iterations: &[f64],
    seconds: &[f64],
    not_converged: usize,
    elapsed: f64,
) {
    let mut sorted = ratios.to_vec();
    sorted.sort_by(f64::total_cmp);
    let inside = ratios.iter().filter(|r| (1.0..=1.10).contains(*r)).count();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "{name}: true band suprema {:?}",
        truths.iter().map(|t| format!("{t:.4}")).collect::<Vec<_>>()
    );
    println!(
        "  Ê*/truth: min {:.4}, 5 % {:.4}, median {:.4}, 95 % {:.4}, max {:.4}; {:.1} % in [1.00, 1.10]",
        sorted[0],
        quantile(&sorted, 0.05),
        quantile(&sorted, 0.5),
        quantile(&sorted, 0.95),
        sorted[sorted.len() - 1],
        100.0 * inside as f64 / ratios.len() as f64
    );
    let mut its = iterations.to_vec();
    its.sort_by(f64::total_cmp);
    println!(
        "  iterations: min {}, median {}, max {}; not converged {not_converged}; target seconds mean {:.0}, median {:.0}; {elapsed:.1} s",
        its[0],
        quantile(&its, 0.5),
        its[its.len() - 1],
        mean(seconds),
        {
            let mut s = seconds.to_vec();
            s.sort_by(f64::total_cmp);
            quantile(&s, 0.5)
        }
    );
}
