//! `shareguard::identification`: exact recovery of discrete systems without noise; on random
//! stable continuous systems with delay and measurement noise, the identified model's simulated
//! error on a NEW input against the reported held-out ε; typed errors on bad input.
//!
//! Figures: `cargo test --release -p shareguard --test identification -- --nocapture`.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use shareguard::identification::{
    identify, DiscreteModel, IdentificationError, IdentificationOptions, Segment,
};
use shareguard_lti::{Complex64, Polynomial, TransferFunction};

const DT: f64 = 0.01;

fn white(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    (0..n)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect()
}

/// Σ a_i sin(ω_i t + φ_i), ω_i uniform in [0.05, 5] rad/s, a_i = 1/(1 + ω_i), raised-cosine
/// ramps of 2 s at both ends (a flight starts and ends at hover, as the training flights do).
fn multisine(rng: &mut ChaCha8Rng, n: usize, terms: usize) -> Vec<f64> {
    let sines: Vec<(f64, f64, f64)> = (0..terms)
        .map(|_| {
            let omega = rng.random_range(0.05..5.0);
            (
                1.0 / (1.0 + omega),
                omega,
                rng.random_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect();
    (0..n)
        .map(|k| {
            let t = k as f64 * DT;
            let edge = (k.min(n - 1 - k) as f64 * DT / 2.0).min(1.0);
            let ramp = 0.5 - 0.5 * (std::f64::consts::PI * edge).cos();
            ramp * sines
                .iter()
                .map(|(a, w, p)| a * (w * t + p).sin())
                .sum::<f64>()
        })
        .collect()
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn relative_error(y: &[f64], simulated: &[f64], u: &[f64]) -> f64 {
    let difference: Vec<f64> = y.iter().zip(simulated).map(|(a, b)| a - b).collect();
    norm(&difference) / norm(u)
}

/// A random stable discrete system of order 1–4 with real poles and complex pairs.
fn random_discrete(rng: &mut ChaCha8Rng) -> DiscreteModel {
    let order = rng.random_range(1..=4);
    let mut poles = Vec::new();
    while poles.len() < order {
        let radius = rng.random_range(0.3..0.97);
        if order - poles.len() >= 2 && rng.random_bool(0.5) {
            let angle: f64 = rng.random_range(0.05..1.0);
            poles.push(Complex64::from_polar(radius, angle));
            poles.push(Complex64::from_polar(radius, -angle));
        } else {
            poles.push(Complex64::new(
                radius * if rng.random_bool(0.8) { 1.0 } else { -1.0 },
                0.0,
            ));
        }
    }
    let a = Polynomial::from_roots(&poles).coefficients()[1..].to_vec();
    let numerator_terms = rng.random_range(1..=order);
    let b = (0..numerator_terms)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    DiscreteModel {
        a,
        b,
        delay: rng.random_range(0..=10),
        sample_period_s: DT,
    }
}

/// q^{−delay} B(q⁻¹) as coefficients of q⁰, q⁻¹, …, trailing zeros removed.
fn padded_numerator(model: &DiscreteModel, tolerance: f64) -> Vec<f64> {
    let mut padded = vec![0.0; model.delay];
    padded.extend(&model.b);
    while padded.last().is_some_and(|c| c.abs() <= tolerance) {
        padded.pop();
    }
    padded
}

#[test]
fn recovers_discrete_systems_exactly_without_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(4101);
    for case in 0..30 {
        let truth = random_discrete(&mut rng);
        let inputs: Vec<Vec<f64>> = (0..3).map(|_| white(&mut rng, 1500)).collect();
        let outputs: Vec<Vec<f64>> = inputs.iter().map(|u| truth.simulate(u)).collect();
        let segments: Vec<Segment> = inputs
            .iter()
            .zip(&outputs)
            .map(|(input, output)| Segment { input, output })
            .collect();
        let found = identify(&segments, DT, &IdentificationOptions::default()).unwrap();
        let shown = format!("case {case}: truth {truth:?}, found {:?}", found.model);
        assert_eq!(found.order, truth.a.len(), "{shown}");
        for (x, y) in found.model.a.iter().zip(&truth.a) {
            assert!((x - y).abs() < 1e-8, "{shown}");
        }
        let (x, y) = (
            padded_numerator(&found.model, 1e-9),
            padded_numerator(&truth, 0.0),
        );
        assert_eq!(x.len(), y.len(), "{shown}");
        for (x, y) in x.iter().zip(&y) {
            assert!((x - y).abs() < 1e-8, "{shown}");
        }
        assert!(
            found.validation_error < 1e-9 && found.training_error < 1e-9,
            "{shown}"
        );
        let new_input = white(&mut rng, 2000);
        let error = relative_error(
            &truth.simulate(&new_input),
            &found.model.simulate(&new_input),
            &new_input,
        );
        assert!(error < 1e-9, "{shown}: new-input error {error:e}");
    }
}

/// A random stable continuous loop of order 2–4, unit DC gain, maybe one left-half-plane zero,
/// delay 0–0.1 s.
fn random_continuous(rng: &mut ChaCha8Rng) -> TransferFunction {
    let order = rng.random_range(2..=4);
    let mut poles = Vec::new();
    while poles.len() < order {
        if order - poles.len() >= 2 && rng.random_bool(0.6) {
            let omega = rng.random_range(1.0..15.0);
            let zeta: f64 = rng.random_range(0.3..1.0);
            let real = -zeta * omega;
            let imaginary = omega * (1.0 - zeta * zeta).sqrt();
            poles.push(Complex64::new(real, imaginary));
            poles.push(Complex64::new(real, -imaginary));
        } else {
            poles.push(Complex64::new(-rng.random_range(0.5..15.0), 0.0));
        }
    }
    let den = Polynomial::from_roots(&poles);
    let num = if rng.random_bool(0.5) {
        let zero: f64 = rng.random_range(1.0..20.0);
        Polynomial::new(&[1.0 / zero, 1.0])
    } else {
        Polynomial::constant(1.0)
    };
    let gain = den.constant_term() / num.constant_term();
    let num: Vec<f64> = num.coefficients().iter().map(|c| c * gain).collect();
    TransferFunction::new(&num, den.coefficients(), rng.random_range(0.0..0.1)).unwrap()
}

fn with_noise(rng: &mut ChaCha8Rng, y: &[f64], relative_level: f64) -> Vec<f64> {
    let sigma = relative_level * norm(y) / (y.len() as f64).sqrt();
    y.iter()
        .map(|v| v + sigma * rng.sample::<f64, _>(StandardNormal))
        .collect()
}

/// The property callers rely on: ‖y − ŷ‖₂ ≤ c·ε‖u‖₂ on a new input of the same kind.
#[test]
fn held_out_error_predicts_the_error_on_a_new_input() {
    let mut rng = ChaCha8Rng::seed_from_u64(4102);
    let mut noisy_ratios = Vec::new();
    let mut clean_ratios = Vec::new();
    for case in 0..50 {
        let system = random_continuous(&mut rng);
        let noise = rng.random_range(0.002..0.05);
        let inputs: Vec<Vec<f64>> = (0..4).map(|_| multisine(&mut rng, 3000, 12)).collect();
        let outputs: Vec<Vec<f64>> = inputs
            .iter()
            .map(|u| {
                let clean = shareguard_lti::simulate(&system, u, DT).unwrap();
                with_noise(&mut rng, &clean, noise)
            })
            .collect();
        let segments: Vec<Segment> = inputs
            .iter()
            .zip(&outputs)
            .map(|(input, output)| Segment { input, output })
            .collect();
        let found = identify(&segments, DT, &IdentificationOptions::default()).unwrap();
        let new_input = multisine(&mut rng, 3000, 12);
        let clean = shareguard_lti::simulate(&system, &new_input, DT).unwrap();
        let noisy = with_noise(&mut rng, &clean, noise);
        let predicted = found.model.simulate(&new_input);
        let clean_ratio = relative_error(&clean, &predicted, &new_input) / found.validation_error;
        let noisy_ratio = relative_error(&noisy, &predicted, &new_input) / found.validation_error;
        println!(
            "case {case:2}: order {} delay {:2} (true {:.3} s, {} poles) noise {noise:.3} ε {:.2e} train {:.2e} clean/ε {clean_ratio:.2} noisy/ε {noisy_ratio:.2}",
            found.order,
            found.model.delay,
            system.delay(),
            system.den().degree(),
            found.validation_error,
            found.training_error,
        );
        assert!(
            noisy_ratio <= 2.0 && clean_ratio <= 1.0,
            "case {case}: {system:?}"
        );
        noisy_ratios.push(noisy_ratio);
        clean_ratios.push(clean_ratio);
    }
    let summary = |name: &str, mut r: Vec<f64>| {
        r.sort_by(f64::total_cmp);
        println!(
            "{name}: median {:.2}, max {:.2}",
            r[r.len() / 2],
            r[r.len() - 1]
        );
    };
    summary("‖y_noisy − ŷ‖/‖u‖ / ε", noisy_ratios);
    summary("‖y_clean − ŷ‖/‖u‖ / ε", clean_ratios);
}

/// Sharpness: with white measurement noise e on a system inside the model class, ε is the noise
/// floor ‖e‖₂/‖u‖₂ over the held-out tails, neither inflated nor below it.
#[test]
fn held_out_error_is_the_noise_floor_for_a_system_in_the_class() {
    let mut rng = ChaCha8Rng::seed_from_u64(4104);
    let options = IdentificationOptions::default();
    let mut ratios = Vec::new();
    for case in 0..20 {
        let truth = random_discrete(&mut rng);
        let inputs: Vec<Vec<f64>> = (0..3).map(|_| white(&mut rng, 2000)).collect();
        let clean: Vec<Vec<f64>> = inputs.iter().map(|u| truth.simulate(u)).collect();
        let noisy: Vec<Vec<f64>> = clean
            .iter()
            .map(|y| with_noise(&mut rng, y, 0.05))
            .collect();
        let segments: Vec<Segment> = inputs
            .iter()
            .zip(&noisy)
            .map(|(input, output)| Segment { input, output })
            .collect();
        let found = identify(&segments, DT, &options).unwrap();
        let (mut noise, mut input) = (0.0, 0.0);
        for ((u, y), c) in inputs.iter().zip(&noisy).zip(&clean) {
            let start = u.len() - (u.len() as f64 * options.validation_fraction).ceil() as usize;
            noise += y[start..]
                .iter()
                .zip(&c[start..])
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>();
            input += u[start..].iter().map(|v| v * v).sum::<f64>();
        }
        let ratio = found.validation_error / (noise / input).sqrt();
        assert!(
            (0.97..=1.05).contains(&ratio),
            "case {case}: ε / floor = {ratio}, {truth:?}"
        );
        ratios.push(ratio);
    }
    let (low, high) = ratios
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), r| (l.min(*r), h.max(*r)));
    println!("ε / noise floor over 20 systems: {low:.4} … {high:.4}");
}

#[test]
fn identification_is_deterministic() {
    let mut rng = ChaCha8Rng::seed_from_u64(4103);
    let system = random_continuous(&mut rng);
    let u = multisine(&mut rng, 4000, 10);
    let y = with_noise(
        &mut rng,
        &shareguard_lti::simulate(&system, &u, DT).unwrap(),
        0.01,
    );
    let segments = [Segment {
        input: &u,
        output: &y,
    }];
    let first = identify(&segments, DT, &IdentificationOptions::default()).unwrap();
    let second = identify(&segments, DT, &IdentificationOptions::default()).unwrap();
    assert_eq!(first, second);
}

#[test]
fn bad_inputs_give_typed_errors() {
    let options = IdentificationOptions::default();
    let u: Vec<f64> = (0..1000).map(|k| (k as f64 * 0.1).sin()).collect();
    let good = Segment {
        input: &u,
        output: &u,
    };
    assert_eq!(
        identify(&[], DT, &options),
        Err(IdentificationError::NoSegments)
    );
    let short = &u[..999];
    assert!(matches!(
        identify(
            &[Segment {
                input: &u,
                output: short
            }],
            DT,
            &options
        ),
        Err(IdentificationError::LengthMismatch {
            segment: 0,
            input: 1000,
            output: 999
        })
    ));
    let mut nan = u.clone();
    nan[17] = f64::NAN;
    assert!(matches!(
        identify(
            &[
                good,
                Segment {
                    input: &u,
                    output: &nan
                }
            ],
            DT,
            &options
        ),
        Err(IdentificationError::NonFinite {
            segment: 1,
            signal: "output",
            index: 17
        })
    ));
    assert!(matches!(
        identify(&[good], 0.0, &options),
        Err(IdentificationError::SamplePeriod(_))
    ));
    assert!(matches!(
        identify(
            &[Segment {
                input: &u[..60],
                output: &u[..60]
            }],
            DT,
            &options
        ),
        Err(IdentificationError::TooShort { .. })
    ));
    let zeros = vec![0.0; 1000];
    assert!(matches!(
        identify(
            &[Segment {
                input: &zeros,
                output: &u
            }],
            DT,
            &options
        ),
        Err(IdentificationError::ZeroInput { part: "training" })
    ));
    for bad in [
        IdentificationOptions {
            max_order: 0,
            ..options.clone()
        },
        IdentificationOptions {
            max_order: 13,
            ..options.clone()
        },
        IdentificationOptions {
            max_delay: 1001,
            ..options.clone()
        },
        IdentificationOptions {
            validation_fraction: 0.0,
            ..options.clone()
        },
        IdentificationOptions {
            validation_fraction: f64::NAN,
            ..options.clone()
        },
        IdentificationOptions {
            validation_fraction: 0.95,
            ..options.clone()
        },
    ] {
        assert!(
            matches!(
                identify(&[good], DT, &bad),
                Err(IdentificationError::Option { .. })
            ),
            "{bad:?}"
        );
    }
    let wide = IdentificationOptions {
        max_order: 12,
        max_delay: 1000,
        validation_fraction: 0.2,
    };
    let long = vec![1.0; 100_000];
    assert!(matches!(
        identify(
            &[Segment {
                input: &long,
                output: &long
            }],
            DT,
            &wide
        ),
        Err(IdentificationError::TooMuchWork { .. })
    ));
    let huge = vec![0.0; shareguard::limits::MAX_SIGNAL_SAMPLES + 1];
    assert!(matches!(
        identify(
            &[Segment {
                input: &huge,
                output: &huge
            }],
            DT,
            &options
        ),
        Err(IdentificationError::TooManySamples { .. })
    ));
    // Zero output with a nonzero input: the zero model is exact.
    let found = identify(
        &[Segment {
            input: &u,
            output: &zeros,
        }],
        DT,
        &options,
    );
    assert!(found.is_ok_and(|f| f.validation_error == 0.0));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random lengths, orders, delays and poisoned samples: an error or finite errors, no panic.
    #[test]
    fn random_inputs_never_panic(
        seed in any::<u64>(),
        lengths in prop::collection::vec(0usize..400, 1..4),
        max_order in 0usize..8,
        max_delay in 0usize..30,
        fraction in -0.2f64..1.2,
        poison in prop::option::of((0usize..400, prop::sample::select(vec![f64::NAN, f64::INFINITY, -f64::INFINITY]))),
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut signals: Vec<(Vec<f64>, Vec<f64>)> = lengths
            .iter()
            .map(|&n| {
                let output_length = if rng.random_bool(0.1) { n + 1 } else { n };
                (white(&mut rng, n), white(&mut rng, output_length))
            })
            .collect();
        if let Some((index, value)) = poison {
            if let Some(sample) = signals[0].1.get_mut(index) {
                *sample = value;
            }
        }
        let segments: Vec<Segment> = signals
            .iter()
            .map(|(input, output)| Segment { input, output })
            .collect();
        let options = IdentificationOptions { max_order, max_delay, validation_fraction: fraction };
        if let Ok(found) = identify(&segments, DT, &options) {
            prop_assert!(found.validation_error.is_finite() && found.training_error.is_finite());
            prop_assert!(found.model.is_stable());
        }
    }
}
