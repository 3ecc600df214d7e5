//! The hold experiment of `shareguard::low_frequency`, checked by simulation: on random stable
//! systems of order 2–4 with DC gain 1, bandwidths 1–10 rad/s and delays of whole samples,
//! noiseless fits match the exact G(jω); with white output noise the bound U_low lies above the
//! true |E| on a dense grid; slow tails (a slow pole of 1–3 % of the gain) are accepted with
//! an extrapolated remainder that covers y(∞) − ȳ; unsettled flights, drifts that do not decay
//! and bad inputs are refused.
//!
//! Figures: `cargo test -p shareguard --test low_frequency -- --nocapture`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use shareguard::limits::MAX_GRID_POINTS;
use shareguard::low_frequency::{
    fit_hold, ramp_spectrum, usable_nu, HoldError, HoldPlan, LowFrequencyBound,
    LowFrequencyResponse, USABLE_FRACTION,
};
use shareguard_lti::{simulate, Complex64, Polynomial, TransferFunction};

const SAMPLE_PERIOD_S: f64 = 0.01;

/// A random stable all-pole system of order 2–4 with DC gain 1, poles at 0.5–2 times a bandwidth
/// in [1, 10] rad/s (complex pairs with damping 0.3–1), an optional left-half-plane zero, and a
/// delay of 0–5 whole samples. Returns it with its slowest decay rate, 1/s.
fn random_system(rng: &mut ChaCha8Rng) -> (TransferFunction, f64) {
    let order = rng.random_range(2..=4);
    let bandwidth: f64 = rng.random_range(1.0..10.0);
    let mut poles = Vec::new();
    while poles.len() < order {
        let magnitude = bandwidth * rng.random_range(0.5..2.0);
        if order - poles.len() >= 2 && rng.random_bool(0.5) {
            let damping: f64 = rng.random_range(0.3..1.0);
            let imaginary = magnitude * (1.0 - damping * damping).sqrt();
            poles.push(Complex64::new(-damping * magnitude, imaginary));
            poles.push(Complex64::new(-damping * magnitude, -imaginary));
        } else {
            poles.push(Complex64::new(-magnitude, 0.0));
        }
    }
    let den = Polynomial::from_roots(&poles);
    let constant = den.constant_term();
    let num = if rng.random_bool(0.3) {
        let zero = bandwidth * rng.random_range(0.5..3.0);
        vec![constant / zero, constant]
    } else {
        vec![constant]
    };
    let delay = rng.random_range(0..=5) as f64 * SAMPLE_PERIOD_S;
    let slowest = poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
    let system = TransferFunction::new(&num, den.coefficients(), delay).unwrap();
    (system, slowest)
}

/// The plan's flight through G, plus white noise of `noise` standard deviation.
fn fly(system: &TransferFunction, plan: &HoldPlan, noise: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let reference = plan.reference().unwrap();
    let output = simulate(system, &reference, plan.sample_period_s).unwrap();
    if noise == 0.0 {
        return output;
    }
    let normal = Normal::new(0.0, noise).unwrap();
    output.iter().map(|y| y + normal.sample(rng)).collect()
}

fn exact(system: &TransferFunction, omega: f64) -> Complex64 {
    system.evaluate(Complex64::new(0.0, omega))
}

fn true_error(target: &TransferFunction, source: &TransferFunction, omega: f64) -> f64 {
    (exact(target, omega) / exact(source, omega) - 1.0).norm()
}

#[test]
fn ramp_spectrum_matches_quadrature_and_is_continuous() {
    // Simpson's rule with 20 000 intervals on ∫₀¹ 30u²(1−u)² e^{−jνu} du.
    let simpson = |nu: f64| {
        let n = 20_000;
        let h = 1.0 / n as f64;
        (0..=n)
            .map(|i| {
                let u = i as f64 * h;
                let weight = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                Complex64::from_polar(weight * 30.0 * u * u * (1.0 - u) * (1.0 - u), -nu * u)
            })
            .sum::<Complex64>()
            * (h / 3.0)
    };
    let mut rng = ChaCha8Rng::seed_from_u64(1301);
    for _ in 0..50 {
        let nu: f64 = rng.random_range(0.0..30.0);
        let difference = (ramp_spectrum(nu) - simpson(nu)).norm();
        assert!(difference < 1e-12, "ν = {nu}: {difference}");
    }
    assert!((ramp_spectrum(4.0 - 1e-12) - ramp_spectrum(4.0)).norm() < 1e-12);
    assert!((ramp_spectrum(0.0) - 1.0).norm() < 1e-15);
    let nu = usable_nu();
    assert!((ramp_spectrum(nu).norm() - USABLE_FRACTION).abs() < 1e-12);
    // |F| stays above the fraction below ν½.
    assert!((0..1000).all(|i| ramp_spectrum(nu * i as f64 / 1000.0).norm() >= USABLE_FRACTION));
    println!("ν½ = {nu:.4} rad");
}

/// The trapezoid rule's leading error on a relative-degree-1 output: ẏ jumps by h₁Δr_k at every
/// sample (h₁ = lim sG(s)), which adds ωΔt²|h₁|/12 to |Ĝ − G|; 0 for relative degree ≥ 2.
fn kink_error(system: &TransferFunction, omega: f64) -> f64 {
    if system.relative_degree() != 1 {
        return 0.0;
    }
    let first_markov = system.num().leading() / system.den().leading();
    omega * SAMPLE_PERIOD_S.powi(2) * first_markov.abs() / 12.0
}

#[test]
fn noiseless_fits_match_the_exact_response() {
    let mut rng = ChaCha8Rng::seed_from_u64(1302);
    let omega_max = 2.0;
    let (mut worst, mut worst_smooth, mut worst_excess): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for _ in 0..60 {
        let (system, slowest) = random_system(&mut rng);
        let plan = HoldPlan::new(1.0, 40.0 / slowest, omega_max, SAMPLE_PERIOD_S).unwrap();
        let output = fly(&system, &plan, 0.0, &mut rng);
        let fit = fit_hold(&plan, &output, omega_max, 81).unwrap();
        for (omega, estimate) in fit.omegas.iter().zip(&fit.response) {
            let error = (estimate - exact(&system, *omega)).norm();
            worst = worst.max(error);
            if system.relative_degree() >= 2 {
                worst_smooth = worst_smooth.max(error);
            }
            worst_excess = worst_excess.max(error - kink_error(&system, *omega));
        }
    }
    println!(
        "noiseless: max |Ĝ − G| on [0, 2] rad/s over 60 systems = {worst:.2e}; relative degree ≥ 2: \
         {worst_smooth:.2e}; beyond ωΔt²|h₁|/12: {worst_excess:.2e}"
    );
    // Relative degree ≥ 2: the next Euler–Maclaurin term, O(Δt⁴) (it fell 16-fold at Δt/2).
    assert!(worst_excess < 1e-6, "{worst_excess}");
    assert!(worst_smooth < 1e-6, "{worst_smooth}");
}

/// Target and source fits at one noise level, on [0, ω_max].
fn fit_pair(
    systems: [&TransferFunction; 2],
    plan: &HoldPlan,
    noise: f64,
    omega_max: f64,
    rng: &mut ChaCha8Rng,
) -> Result<[LowFrequencyResponse; 2], HoldError> {
    let target = fit_hold(plan, &fly(systems[0], plan, noise, rng), omega_max, 61)?;
    let source = fit_hold(plan, &fly(systems[1], plan, noise, rng), omega_max, 61)?;
    Ok([target, source])
}

#[test]
fn the_bound_covers_the_true_error_under_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(1303);
    let (omega_max, noise, amplitude) = (0.3, 1e-3, 0.25);
    let (mut covered, mut total) = (0usize, 0usize);
    let (mut complex_misses, mut noise_misses, mut grid_points) = (0usize, 0usize, 0usize);
    let mut widest: f64 = 0.0;
    for _ in 0..150 {
        let (target, target_rate) = random_system(&mut rng);
        let (source, source_rate) = random_system(&mut rng);
        let settle = 15.0 / target_rate.min(source_rate);
        let plan = HoldPlan::new(amplitude, settle, omega_max, SAMPLE_PERIOD_S).unwrap();
        let [fit_t, fit_s] = fit_pair([&target, &source], &plan, noise, omega_max, &mut rng)
            .expect("a flight of 15 time constants settles");
        let bound = LowFrequencyBound::new(&fit_t, &fit_s).unwrap();
        complex_misses += beyond_three_sigma(&fit_t, &fit_s, &target, &source, true).len();
        noise_misses += beyond_three_sigma(&fit_t, &fit_s, &target, &source, false).len();
        grid_points += fit_t.omegas.len();
        for i in 0..=1000 {
            let omega = omega_max * i as f64 / 1000.0;
            let truth = true_error(&target, &source, omega);
            let upper = bound.upper_at(omega);
            covered += usize::from(truth <= upper);
            total += 1;
            widest = widest.max(upper - truth);
        }
    }
    let share = covered as f64 / total as f64;
    let complex_share = 1.0 - complex_misses as f64 / grid_points as f64;
    // These flights last 15 time constants: settled, so the noise alone must explain the error.
    let noise_share = 1.0 - noise_misses as f64 / grid_points as f64;
    println!(
        "noisy: U_low ≥ |E| on {share:.4} of {total} points; widest gap {widest:.2e}; \
         |Ê − E| ≤ 3σ_E + b_E on {complex_share:.4}, ≤ 3σ_E on {noise_share:.4} of {grid_points} \
         grid points"
    );
    assert!(noise_share >= 0.99, "{noise_share}");
    assert!(share >= 0.99, "{share}");
    assert!(complex_share >= 0.99, "{complex_share}");
    assert!(widest < 0.05, "{widest}");
}

/// The grid points where the complex error |Ĝ_t/Ĝ_s − G_t/G_s| exceeds 3σ_E + b_E, the part of
/// U_low that is not |Ê|: the claim the bound rests on (without b_E: the noise's part alone).
fn beyond_three_sigma(
    fit_t: &LowFrequencyResponse,
    fit_s: &LowFrequencyResponse,
    target: &TransferFunction,
    source: &TransferFunction,
    with_bias: bool,
) -> Vec<usize> {
    (0..fit_t.omegas.len())
        .filter(|&i| {
            let omega = fit_t.omegas[i];
            let (gt, gs) = (fit_t.response[i], fit_s.response[i]);
            let error = gt / gs - exact(target, omega) / exact(source, omega);
            let source_gain = gs.norm();
            let sigma = ((fit_t.standard_error[i] / source_gain).powi(2)
                + (gt.norm() * fit_s.standard_error[i] / source_gain.powi(2)).powi(2))
            .sqrt();
            let bias = fit_t.settle_bias[i] / source_gain
                + gt.norm() * fit_s.settle_bias[i] / source_gain.powi(2);
            error.norm() > 3.0 * sigma + if with_bias { bias } else { 0.0 }
        })
        .collect()
}

#[test]
fn the_bound_is_sharp_without_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(1304);
    let omega_max = 1.0;
    for _ in 0..20 {
        let (target, target_rate) = random_system(&mut rng);
        let (source, source_rate) = random_system(&mut rng);
        let settle = 40.0 / target_rate.min(source_rate);
        let plan = HoldPlan::new(1.0, settle, omega_max, SAMPLE_PERIOD_S).unwrap();
        let [fit_t, fit_s] = fit_pair([&target, &source], &plan, 0.0, omega_max, &mut rng).unwrap();
        let bound = LowFrequencyBound::new(&fit_t, &fit_s).unwrap();
        let (mut exact_sup, mut largest_slack): (f64, f64) = (0.0, 0.0);
        for i in 0..=2000 {
            let omega = omega_max * i as f64 / 2000.0;
            let truth = true_error(&target, &source, omega);
            exact_sup = exact_sup.max(truth);
            let upper = bound.upper_at(omega);
            // The only error left is the trapezoid rule's (see `kink_error`), propagated to E.
            let (gt, gs) = (exact(&target, omega).norm(), exact(&source, omega).norm());
            let slack = 1.1 * (kink_error(&target, omega) + kink_error(&source, omega) * gt / gs)
                / gs
                + 1e-6;
            largest_slack = largest_slack.max(slack);
            assert!(
                truth <= upper + slack,
                "ω = {omega}: {truth} > {upper} + {slack}"
            );
            // Sharp up to the envelope's step: the rise to the larger neighbour plus the allowance.
            let interval = ((omega / omega_max * 60.0) as usize).min(59);
            let step = (bound.upper[interval + 1] - bound.upper[interval]).abs()
                + bound.allowance[interval];
            assert!(
                upper - truth <= step + slack,
                "ω = {omega}: {upper} vs {truth}"
            );
        }
        let supremum = bound.supremum();
        let widest_allowance = bound.allowance.iter().cloned().fold(0.0, f64::max);
        assert!(
            supremum >= exact_sup - largest_slack
                && supremum <= exact_sup + widest_allowance + largest_slack,
            "{supremum} vs {exact_sup} ± {largest_slack}"
        );
    }
}

#[test]
fn an_unsettled_flight_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(1305);
    for noise in [0.0, 1e-3] {
        for _ in 0..20 {
            let (system, slowest) = random_system(&mut rng);
            // A short ramp (the default's smooth 20 s ramp for 0.3 rad/s leaves fast systems
            // settled as it ends), then one time constant of the slowest mode.
            let settle = 1.0 / slowest;
            let plan = HoldPlan {
                amplitude: 0.25,
                hold_s: 1.0,
                ramp_s: 0.5,
                duration_s: 1.5 + settle,
                sample_period_s: (settle / 400.0).min(SAMPLE_PERIOD_S),
            };
            let output = fly(&system, &plan, noise, &mut rng);
            let error = fit_hold(&plan, &output, 0.3, 31).unwrap_err();
            // NotSettled, or (a drift read as a tail) TailNotDecaying or TailTooLarge.
            assert!(error.asks_to_hold_longer(), "{error}");
            assert!(error.to_string().contains("hold longer"));
        }
    }
}

#[test]
fn bad_plans_and_logs_are_refused() {
    let good = HoldPlan::new(0.25, 10.0, 0.3, SAMPLE_PERIOD_S).unwrap();
    let samples = good.sample_count().unwrap();
    let flat = vec![0.0; samples];
    let bad_plans = [
        HoldPlan {
            amplitude: 0.0,
            ..good
        },
        HoldPlan {
            amplitude: f64::NAN,
            ..good
        },
        HoldPlan {
            hold_s: -1.0,
            ..good
        },
        HoldPlan {
            ramp_s: 0.0,
            ..good
        },
        HoldPlan {
            ramp_s: good.duration_s,
            ..good
        },
        HoldPlan {
            duration_s: f64::INFINITY,
            ..good
        },
        HoldPlan {
            duration_s: good.hold_s + good.ramp_s + 0.01,
            ..good
        },
        HoldPlan {
            sample_period_s: 1e-5,
            duration_s: 3000.0,
            ..good
        },
        HoldPlan {
            sample_period_s: 0.0,
            ..good
        },
    ];
    for plan in bad_plans {
        assert!(plan.reference().is_err(), "{plan:?}");
        assert!(fit_hold(&plan, &flat, 0.3, 11).is_err(), "{plan:?}");
    }
    assert!(HoldPlan::new(0.25, -1.0, 0.3, 0.01).is_err());
    assert!(HoldPlan::new(0.25, 10.0, 0.0, 0.01).is_err());
    assert!(matches!(
        fit_hold(&good, &flat[1..], 0.3, 11),
        Err(HoldError::OutputLength { .. })
    ));
    let mut nan = flat.clone();
    nan[7] = f64::NAN;
    assert!(matches!(
        fit_hold(&good, &nan, 0.3, 11),
        Err(HoldError::NonFiniteOutput { index: 7 })
    ));
    for points in [0, 1, MAX_GRID_POINTS + 1] {
        assert!(matches!(
            fit_hold(&good, &flat, 0.3, points),
            Err(HoldError::GridPoints { .. })
        ));
    }
    assert!(matches!(
        fit_hold(&good, &flat, good.usable_up_to() * 1.01, 11),
        Err(HoldError::BeyondUsableRange { .. })
    ));
    assert!(matches!(
        fit_hold(&good, &flat, f64::NAN, 11),
        Err(HoldError::BeyondUsableRange { .. })
    ));
    let long = HoldPlan {
        duration_s: 3000.0,
        ..good
    };
    let many = vec![0.0; long.sample_count().unwrap()];
    assert!(matches!(
        fit_hold(&long, &many, 0.3, 1000),
        Err(HoldError::Evaluations { .. })
    ));
}

#[test]
fn the_bound_refuses_mismatched_grids() {
    let mut rng = ChaCha8Rng::seed_from_u64(1306);
    let (system, slowest) = random_system(&mut rng);
    let plan = HoldPlan::new(0.25, 20.0 / slowest, 0.3, SAMPLE_PERIOD_S).unwrap();
    let output = fly(&system, &plan, 1e-3, &mut rng);
    let coarse = fit_hold(&plan, &output, 0.3, 11).unwrap();
    let fine = fit_hold(&plan, &output, 0.3, 21).unwrap();
    assert_eq!(
        LowFrequencyBound::new(&coarse, &fine),
        Err(HoldError::GridMismatch)
    );
    // The same log gives the same fit (no hidden state).
    assert_eq!(fit_hold(&plan, &output, 0.3, 11).unwrap(), coarse);
    let bound = LowFrequencyBound::new(&coarse, &coarse).unwrap();
    assert!(bound.upper_at(0.31).is_infinite() && bound.upper_at(-0.01).is_infinite());
}

/// rms over noise seeds of |Ĝ − G| against the reported standard error, per grid point.
#[test]
fn standard_errors_match_the_scatter() {
    let mut rng = ChaCha8Rng::seed_from_u64(1307);
    let (system, slowest) = random_system(&mut rng);
    let plan = HoldPlan::new(0.25, 15.0 / slowest, 0.5, SAMPLE_PERIOD_S).unwrap();
    let seeds = 400;
    let mut squares = [0.0; 11];
    let mut reported = [0.0; 11];
    for _ in 0..seeds {
        let fit = fit_hold(&plan, &fly(&system, &plan, 1e-3, &mut rng), 0.5, 11).unwrap();
        for i in 0..11 {
            squares[i] += (fit.response[i] - exact(&system, fit.omegas[i])).norm_sqr();
            reported[i] += fit.standard_error[i] / seeds as f64;
        }
    }
    let mut ratios = Vec::new();
    for i in 0..11 {
        let rms = (squares[i] / seeds as f64).sqrt();
        ratios.push(rms / reported[i]);
        // 400 draws: the rms of a two-component error is known to about ±5 % (1σ).
        assert!(
            (rms / reported[i] - 1.0).abs() < 0.2,
            "point {i}: rms {rms:.3e} vs reported {:.3e}",
            reported[i]
        );
    }
    let (low, high) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(*r), b.max(*r)));
    println!("rms |Ĝ − G| / reported standard error over 400 flights: {low:.3} … {high:.3}");
}

/// A Crazyflie-like pair (closed-loop position maps of about 1–2 rad/s bandwidth): how long the
/// hold must last after the default 0.3 rad/s ramp, and how wide U_low is on [0, 0.3] rad/s with
/// σ = 1 mm on A = 0.25 m.
#[test]
fn crazyflie_like_settle_time_and_width() {
    let second_order = |natural: f64, damping: f64, delay: f64| {
        TransferFunction::new(
            &[natural * natural],
            &[1.0, 2.0 * damping * natural, natural * natural],
            delay,
        )
        .unwrap()
    };
    let target = second_order(1.2, 0.7, 0.05);
    let source = second_order(2.0, 0.6, 0.03);
    let (omega_max, noise, amplitude) = (0.3, 1e-3, 0.25);
    let mut rng = ChaCha8Rng::seed_from_u64(1308);
    let exact_sup = (0..=600)
        .map(|i| true_error(&target, &source, omega_max * i as f64 / 600.0))
        .fold(0.0, f64::max);
    println!("sup |E| on [0, 0.3] = {exact_sup:.4}");
    println!(
        "design  settle_s  ramp_s  refused  covered  noiseless max|Ê−E|  max|mean(Ê−E)|  mean sup(U−|E|)  mean 3σ_E(0.3)  slope allowance  |Ê−E|>3σ+b"
    );
    for design in [omega_max, 2.0 * omega_max] {
        for settle in [1.0, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0] {
            let plan = HoldPlan::new(amplitude, settle, design, SAMPLE_PERIOD_S).unwrap();
            let row = width_statistics([&target, &source], &plan, noise, omega_max, &mut rng);
            println!(
                "{design:6.2}  {settle:8.1}  {:6.2}  {:7}  {:.4}  {:19.2e}  {:15.2e}  {:15.2e}  {:14.2e}  {:14.2e}  {:.4}",
                plan.ramp_s,
                row.refused,
                row.covered,
                row.noiseless_error,
                row.mean_error,
                row.gap,
                row.three_sigma,
                row.allowance,
                row.complex_miss
            );
            assert!(row.covered >= 0.99, "{}", row.covered);

            // Short holds that pass the check keep a bias (a tail that barely changes across a
            // short window): the settle bias b_E must cover it.
            assert!(row.complex_miss < 0.01, "{}", row.complex_miss);
            // Without a bias the holds from 5 s on are accepted and the bound's width falls with
            // the window's length; the 10 s ramp's tail needs 8 s.
            if settle >= 8.0 || (settle >= 5.0 && design == omega_max) {
                assert!(row.gap < 0.03, "{}", row.gap);
                assert_eq!(row.refused, 0);
                assert!(row.mean_error < 1e-3, "{}", row.mean_error);
            }
            // Noiseless flights pass the check only when they move by less than DRIFT_FLOOR·|A|.
            if settle >= 20.0 && design == omega_max {
                assert!(row.noiseless_error < 1e-5, "{}", row.noiseless_error);
            }
        }
    }
}

/// Averages over 100 noisy flights of each robot (see the Crazyflie-like test).
struct WidthRow {
    refused: usize,
    covered: f64,
    noiseless_error: f64,
    /// Share of grid points × flights where |Ê − E| (complex) > 3σ_E + b_E.
    complex_miss: f64,
    /// max over the grid of |mean over flights of (Ê − E)| (complex): bias plus noise/√100.
    mean_error: f64,
    gap: f64,
    three_sigma: f64,
    allowance: f64,
}

fn width_statistics(
    systems: [&TransferFunction; 2],
    plan: &HoldPlan,
    noise: f64,
    omega_max: f64,
    rng: &mut ChaCha8Rng,
) -> WidthRow {
    let [target, source] = systems;
    // NaN: the noiseless flight was refused (it still moves by more than DRIFT_FLOOR·|A|).
    let noiseless_error = match fit_pair(systems, plan, 0.0, omega_max, rng) {
        Ok([clean_t, clean_s]) => clean_t
            .omegas
            .iter()
            .enumerate()
            .map(|(i, &omega)| {
                let estimate = (clean_t.response[i] / clean_s.response[i] - 1.0).norm();
                (estimate - true_error(target, source, omega)).abs()
            })
            .fold(0.0, f64::max),
        Err(_) => f64::NAN,
    };
    let (mut refused, mut covered, mut total) = (0, 0, 0);
    let (mut gap, mut three_sigma, mut allowance) = (0.0, 0.0, 0.0);
    let flights = 100;
    let mut error_sums = vec![Complex64::new(0.0, 0.0); 61];
    let (mut complex_misses, mut complex_total) = (0usize, 0usize);
    for _ in 0..flights {
        let Ok([fit_t, fit_s]) = fit_pair(systems, plan, noise, omega_max, rng) else {
            refused += 1;
            continue;
        };
        for (i, sum) in error_sums.iter_mut().enumerate() {
            let omega = fit_t.omegas[i];
            *sum +=
                fit_t.response[i] / fit_s.response[i] - exact(target, omega) / exact(source, omega);
        }
        complex_misses += beyond_three_sigma(&fit_t, &fit_s, target, source, true).len();
        complex_total += fit_t.omegas.len();
        let bound = LowFrequencyBound::new(&fit_t, &fit_s).unwrap();
        let last = fit_t.omegas.len() - 1;
        let ratio = (fit_t.response[last] / fit_s.response[last]).norm();
        let gs = fit_s.response[last].norm();
        three_sigma += 3.0
            * ((fit_t.standard_error[last] / gs).powi(2)
                + (ratio * fit_s.standard_error[last] / gs).powi(2))
            .sqrt();
        allowance += bound.allowance.iter().cloned().fold(0.0, f64::max);
        let mut widest: f64 = 0.0;
        for i in 0..=600 {
            let omega = omega_max * i as f64 / 600.0;
            let truth = true_error(target, source, omega);
            let upper = bound.upper_at(omega);
            covered += usize::from(truth <= upper);
            total += 1;
            widest = widest.max(upper - truth);
        }
        gap += widest;
    }
    let accepted = (flights - refused).max(1) as f64;
    WidthRow {
        refused,
        covered: covered as f64 / total.max(1) as f64,
        noiseless_error,
        complex_miss: complex_misses as f64 / complex_total.max(1) as f64,
        mean_error: error_sums
            .iter()
            .map(|sum| sum.norm() / accepted)
            .fold(0.0, f64::max),
        gap: gap / accepted,
        three_sigma: three_sigma / accepted,
        allowance: allowance / accepted,
    }
}

/// G·((1 − c) + c/(τ s + 1)): the fast system with a slow pole of share c and time constant τ, s.
fn with_slow_tail(fast: &TransferFunction, tau: f64, share: f64) -> TransferFunction {
    let slow_num = Polynomial::new(&[(1.0 - share) * tau, 1.0]);
    let slow_den = Polynomial::new(&[tau, 1.0]);
    TransferFunction::new(
        fast.num().multiply(&slow_num).coefficients(),
        fast.den().multiply(&slow_den).coefficients(),
        fast.delay(),
    )
    .unwrap()
}

/// A Crazyflie-like closed-loop axis: second order, ω_n in [1, 3] rad/s, damping 0.5–0.9 (its
/// decay rate ζω_n ≥ 0.5/s), a delay of 0–5 whole samples.
fn random_fast_part(rng: &mut ChaCha8Rng) -> TransferFunction {
    let natural: f64 = rng.random_range(1.0..3.0);
    let damping: f64 = rng.random_range(0.5..0.9);
    let delay = rng.random_range(0..=5) as f64 * SAMPLE_PERIOD_S;
    TransferFunction::new(
        &[natural * natural],
        &[1.0, 2.0 * damping * natural, natural * natural],
        delay,
    )
    .unwrap()
}

/// Acceptance and coverage of slow-tail pairs per (τ, hold): one table row.
struct TailRow {
    flights: usize,
    accepted: usize,
    covered: usize,
    points: usize,
    complex_misses: usize,
    grid_points: usize,
    /// Refusals: not settled (drift or bend), decay not evident, remainder too large.
    refusals: [usize; 3],
}

fn slow_tail_row(
    tau_range: (f64, f64),
    settle: f64,
    noise: f64,
    pairs: usize,
    rng: &mut ChaCha8Rng,
) -> TailRow {
    let omega_max = 0.3;
    let plan = HoldPlan::new(0.25, settle, omega_max, SAMPLE_PERIOD_S).unwrap();
    let mut row = TailRow {
        flights: 0,
        accepted: 0,
        covered: 0,
        points: 0,
        complex_misses: 0,
        grid_points: 0,
        refusals: [0; 3],
    };
    for _ in 0..pairs {
        let draw = |rng: &mut ChaCha8Rng| {
            let fast = random_fast_part(rng);
            let tau = rng.random_range(tau_range.0..=tau_range.1);
            let share = rng.random_range(0.01..=0.03);
            with_slow_tail(&fast, tau, share)
        };
        let target = draw(rng);
        let source = draw(rng);
        row.flights += 1;
        let fits = fit_pair([&target, &source], &plan, noise, omega_max, rng);
        let [fit_t, fit_s] = match fits {
            Ok(fits) => fits,
            Err(error) => {
                let kind = match error {
                    HoldError::NotSettled { .. } => 0,
                    HoldError::TailNotDecaying { .. } => 1,
                    HoldError::TailTooLarge { .. } => 2,
                    other => panic!("{other}"),
                };
                row.refusals[kind] += 1;
                continue;
            }
        };
        row.accepted += 1;
        row.complex_misses += beyond_three_sigma(&fit_t, &fit_s, &target, &source, true).len();
        row.grid_points += fit_t.omegas.len();
        let bound = LowFrequencyBound::new(&fit_t, &fit_s).unwrap();
        for i in 0..=1000 {
            let omega = omega_max * i as f64 / 1000.0;
            row.covered +=
                usize::from(true_error(&target, &source, omega) <= bound.upper_at(omega));
            row.points += 1;
        }
    }
    row
}

/// The share of accepted flights, of dense-grid points with U_low ≥ |E|, of grid points with
/// |Ê − E| ≤ 3σ_E + b_E, and the refusals by kind.
fn print_tail_row(label: &str, row: &TailRow) {
    println!(
        "{label}  {:3}/{:3}  {:.4}  {:.4}  {:?}",
        row.accepted,
        row.flights,
        row.covered as f64 / row.points.max(1) as f64,
        1.0 - row.complex_misses as f64 / row.grid_points.max(1) as f64,
        row.refusals
    );
}

/// Slow poles (τ 5–10 s, 1–3 % of the gain) under Crazyflie-like noise (σ = 0.5 mm on
/// A = 0.25 m): a 10 s hold is mostly accepted, U_low covers the true |E|, and the complex claim
/// holds on the accepted flights; the table shows where acceptance ends (τ up to 30 s).
#[test]
fn slow_tails_are_accepted_and_covered() {
    let mut rng = ChaCha8Rng::seed_from_u64(1309);
    let main = slow_tail_row((5.0, 7.0), 10.0, 5e-4, 60, &mut rng);
    println!(
        "tau_s      settle_s  noise   accepted  covered  complex  refused [settle, decay, size]"
    );
    print_tail_row("5–7       10  0.0005", &main);
    let (mut covered, mut points) = (0, 0);
    for tau in [5.0, 10.0, 20.0, 30.0] {
        for settle in [5.0, 10.0, 15.0, 20.0, 30.0] {
            for noise in [1e-4, 5e-4] {
                let row = slow_tail_row((tau, tau), settle, noise, 10, &mut rng);
                print_tail_row(&format!("{tau:4}  {settle:12}  {noise:6}"), &row);
                covered += row.covered;
                points += row.points;
            }
        }
    }
    assert!(
        covered as f64 >= 0.99 * points as f64,
        "{covered} of {points}"
    );
    assert!(
        main.accepted * 3 >= main.flights,
        "{} of {}",
        main.accepted,
        main.flights
    );
    assert!(main.covered as f64 >= 0.99 * main.points as f64);
    assert!(main.complex_misses as f64 <= 0.01 * main.grid_points as f64);
}

/// The remainder bounds the true |y(∞) − ȳ| = |G(0)A − ȳ| (the rest level is 0) on every
/// accepted flight that was read as a tail.
#[test]
fn the_tail_remainder_covers_the_final_value() {
    let mut rng = ChaCha8Rng::seed_from_u64(1310);
    let plan = HoldPlan::new(0.25, 10.0, 0.3, SAMPLE_PERIOD_S).unwrap();
    let (mut tails, mut covered, mut tightest) = (0, 0, f64::INFINITY);
    for _ in 0..100 {
        let tau = rng.random_range(5.0..=10.0);
        let share = rng.random_range(0.01..=0.03);
        let system = with_slow_tail(&random_fast_part(&mut rng), tau, share);
        let Ok(fit) = fit_hold(&plan, &fly(&system, &plan, 5e-4, &mut rng), 0.3, 11) else {
            continue;
        };
        let Some(tail) = fit.settled.tail else {
            continue;
        };
        let truth = (exact(&system, 0.0).re * plan.amplitude - fit.settled.final_value).abs();
        tails += 1;
        covered += usize::from(truth <= tail.remainder);
        tightest = tightest.min(tail.remainder / truth);
        assert!(fit.settled.offset_allowance >= tail.remainder);
    }
    println!("tail remainder ≥ |y(∞) − ȳ| on {covered} of {tails} tail flights; least ratio {tightest:.2}");
    assert!(tails >= 5, "{tails}");
    assert!(
        covered as f64 >= 0.99 * tails as f64,
        "{covered} of {tails}"
    );
}

/// A drift that does not decay (the output keeps ramping after the reference stopped) is refused,
/// whatever its speed.
#[test]
fn a_drift_that_does_not_decay_is_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(1311);
    let plan = HoldPlan::new(0.25, 10.0, 0.3, SAMPLE_PERIOD_S).unwrap();
    let ramp_end = plan.hold_s + plan.ramp_s;
    for _ in 0..40 {
        let system = random_fast_part(&mut rng);
        let rate = rng.random_range(1e-4..1e-3) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let output: Vec<f64> = fly(&system, &plan, 5e-4, &mut rng)
            .iter()
            .enumerate()
            .map(|(k, y)| y + rate * (k as f64 * SAMPLE_PERIOD_S - ramp_end).max(0.0))
            .collect();
        let error = fit_hold(&plan, &output, 0.3, 11).unwrap_err();
        assert!(
            matches!(
                error,
                HoldError::TailNotDecaying { .. } | HoldError::NotSettled { .. }
            ),
            "{error}"
        );
        assert!(error.asks_to_hold_longer());
    }
}
