//! Multisine flights (`shareguard::multisine`), checked on exact LTI responses: the joint fit
//! against G(jω) and against the single-sine `fit_response`, the standard error's coverage under
//! white noise, harmonic, intermodulation and cross-axis content, the separability rules and the
//! work limits, and a proptest that bad input gives a typed error.
//!
//! The responses are exact continuous-time responses to the sum of sinusoids (the realisation
//! augmented with one generator per sinusoid, started at its phase), not `simulate`'s
//! zero-order hold: the hold delays a sinusoid by Δt/2, a relative error ωΔt/2 ≫ 1e-6.
//!
//! Figures: `cargo test -p shareguard --test multisine -- --nocapture`.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use shareguard::estimator::objective;
use shareguard::experiment::{
    fit_response, paired_standard_error, transient_bias, DurationPolicy, FrequencyResponseSample,
};
use shareguard::multisine::{
    fit_multisine, fit_multisine_with, schroeder_phases, AxisExcitation, MultisineFitError,
    MultisineFitOptions, MultisinePlan, PlanError, Product, ResponseCheckError, MAX_CONTENT_RATIO,
    MAX_FREQUENCIES_PER_AXIS,
};
use shareguard_lti::{sinusoid_response, FrequencyResponse, StateSpace, TransferFunction};

/// The exact response of G (no delay), from rest, to the excitation switched on at t = 0,
/// sampled at t_k = kΔt: ẋ = Ax + B u, u = Σ A_i z_i with ż_i = [[0, ω_i], [−ω_i, 0]] z_i and
/// z_i(0) = (sin φ_i, cos φ_i), propagated by the matrix exponential of the augmented system.
fn exact_response(
    g: &TransferFunction,
    excitation: &AxisExcitation,
    dt: f64,
    count: usize,
) -> Vec<f64> {
    let ss = StateSpace::from_transfer_function(g).unwrap();
    let n = ss.order();
    let m = excitation.frequencies_rad_s.len();
    let size = n + 2 * m;
    let mut a = DMatrix::<f64>::zeros(size, size);
    a.view_mut((0, 0), (n, n)).copy_from(&ss.a);
    let mut input = DVector::<f64>::zeros(size);
    let mut state = DVector::<f64>::zeros(size);
    for i in 0..m {
        let s = n + 2 * i;
        let (w, amplitude, phase) = (
            excitation.frequencies_rad_s[i],
            excitation.amplitudes[i],
            excitation.phases_rad[i],
        );
        a[(s, s + 1)] = w;
        a[(s + 1, s)] = -w;
        for r in 0..n {
            a[(r, s)] = ss.b[r] * amplitude;
        }
        input[s] = amplitude;
        state[s] = phase.sin();
        state[s + 1] = phase.cos();
    }
    let step = (a * dt).exp();
    let mut output = Vec::with_capacity(count);
    for _ in 0..count {
        output.push(ss.c.dot(&state.rows(0, n).into_owned()) + ss.d * input.dot(&state));
        state = &step * &state;
    }
    output
}

fn second_order() -> TransferFunction {
    TransferFunction::new(&[16.0], &[1.0, 2.4, 16.0], 0.0).unwrap()
}

fn plan_of(axes: Vec<AxisExcitation>, settle_s: f64, window_s: f64) -> MultisinePlan {
    MultisinePlan {
        axes,
        settle_s,
        window_s,
        sample_period_s: 0.01,
    }
}

/// A random valid plan: `per_axis` frequencies per axis in [lowest, highest] with random
/// amplitudes and Schroeder phases, added one at a time (round robin over the axes), each drawn
/// again until the separability rules accept it.
fn random_plan(
    rng: &mut ChaCha8Rng,
    axes: usize,
    per_axis: usize,
    (lowest, highest): (f64, f64),
    (settle_s, window_s): (f64, f64),
) -> MultisinePlan {
    'restart: loop {
        let mut frequencies: Vec<Vec<f64>> = vec![Vec::new(); axes];
        for _ in 0..per_axis {
            for axis in 0..axes {
                let accepted = (0..500).find_map(|_| {
                    let mut trial = frequencies.clone();
                    trial[axis].push(rng.random_range(lowest..highest));
                    let partial: Vec<AxisExcitation> = trial
                        .iter()
                        .filter(|w| !w.is_empty())
                        .map(|w| AxisExcitation::schroeder(w.clone(), vec![0.3; w.len()]))
                        .collect();
                    plan_of(partial, settle_s, window_s)
                        .validate()
                        .is_ok()
                        .then_some(trial)
                });
                match accepted {
                    Some(trial) => frequencies = trial,
                    None => continue 'restart,
                }
            }
        }
        let excitations = frequencies
            .into_iter()
            .map(|mut w| {
                w.sort_by(f64::total_cmp);
                let amplitudes = (0..w.len()).map(|_| rng.random_range(0.2..0.6)).collect();
                AxisExcitation::schroeder(w, amplitudes)
            })
            .collect();
        return plan_of(excitations, settle_s, window_s);
    }
}

fn relative_error(estimate: [f64; 2], truth: shareguard_lti::Complex64) -> f64 {
    (shareguard_lti::Complex64::new(estimate[0], estimate[1]) - truth).norm() / truth.norm()
}

#[test]
fn noiseless_fit_matches_the_exact_response_and_the_single_sine_fit() {
    let g = second_order();
    let mut rng = ChaCha8Rng::seed_from_u64(2001);
    // The transient decays as e^{−1.2 t}: 15 s of settling leaves it below 2e-8.
    let single = DurationPolicy {
        min_settle_s: 15.0,
        ..DurationPolicy::default()
    };
    let (mut worst, mut worst_single, mut worst_agreement, mut worst_ratio) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..12 {
        let plan = random_plan(&mut rng, 2, 5, (0.3, 20.0), (15.0, 20.0));
        let count = plan.sample_count().unwrap();
        let outputs: Vec<Vec<f64>> = plan
            .axes
            .iter()
            .map(|a| exact_response(&g, a, plan.sample_period_s, count))
            .collect();
        let fit = fit_multisine(&plan, &outputs).unwrap();
        for axis in &fit.axes {
            worst_ratio = worst_ratio
                .max(axis.intermodulation_ratio)
                .max(axis.cross_axis_ratio);
            for sample in &axis.samples {
                let truth = g.frequency_response(sample.omega_rad_s);
                let error = relative_error(sample.response, truth);
                worst = worst.max(error);
                worst_ratio = worst_ratio.max(sample.harmonic_ratio);
                let single_plan = single.plan(sample.omega_rad_s, 0.5);
                let y = sinusoid_response(
                    &g,
                    0.5,
                    sample.omega_rad_s,
                    single_plan.sample_period_s,
                    single_plan.sample_count(),
                )
                .unwrap();
                let reference = fit_response(&single_plan, &y).unwrap();
                worst_single = worst_single.max(relative_error(reference.response, truth));
                worst_agreement =
                    worst_agreement.max(relative_error(sample.response, reference.response()));
            }
        }
    }
    println!(
        "noiseless: max |Ĝ − G|/|G| = {worst:.2e} (fit_response: {worst_single:.2e}, \
         multisine vs fit_response {worst_agreement:.2e}); largest ratio {worst_ratio:.2e}"
    );
    assert!(worst < 1e-6, "{worst:e}");
    assert!(worst_agreement < 2e-6, "{worst_agreement:e}");
    assert!(worst_ratio < 1e-5, "{worst_ratio:e}");
}

#[test]
fn the_phase_convention_is_fit_responses_on_a_pure_delay_of_phase() {
    // r = A sin(ωt + φ) through G = 1/(τs + 1) in closed form: y = A|G| sin(ωt + φ + ∠G).
    let (tau, w, amplitude, phase) = (0.2, 3.0, 0.7, 1.1);
    let g = shareguard_lti::Complex64::new(1.0, -w * tau) / (1.0 + (w * tau).powi(2));
    let plan = plan_of(
        vec![AxisExcitation {
            frequencies_rad_s: vec![w],
            amplitudes: vec![amplitude],
            phases_rad: vec![phase],
        }],
        0.0,
        10.0,
    );
    let y: Vec<f64> = (0..plan.sample_count().unwrap())
        .map(|k| {
            let t = k as f64 * plan.sample_period_s;
            amplitude * g.norm() * (w * t + phase + g.arg()).sin()
        })
        .collect();
    let fit = fit_multisine(&plan, &[y]).unwrap();
    let error = relative_error(fit.axes[0].samples[0].response, g);
    assert!(error < 1e-12, "{error:e}");
}

#[test]
fn standard_error_covers_the_truth_at_the_expected_rate() {
    // |Ĝ − G|²/se² is (nearly) χ²₂/2: P(|Ĝ − G| ≤ k·se) = 1 − e^{−k²}, 63.2 % at 1, 98.2 % at 2;
    // the cross-axis responses, whose truth is 0 on decoupled axes, likewise.
    let g = TransferFunction::new(&[1.0], &[0.2, 1.0], 0.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2002);
    let noise = Normal::new(0.0, 0.05).unwrap();
    let (mut own, mut cross) = ([0usize; 3], [0usize; 3]);
    for _ in 0..80 {
        let plan = random_plan(&mut rng, 2, 3, (0.5, 30.0), (5.0, 10.0));
        let count = plan.sample_count().unwrap();
        let outputs: Vec<Vec<f64>> = plan
            .axes
            .iter()
            .map(|a| {
                exact_response(&g, a, plan.sample_period_s, count)
                    .into_iter()
                    .map(|y| y + noise.sample(&mut rng))
                    .collect()
            })
            .collect();
        let fit = fit_multisine(&plan, &outputs).unwrap();
        for axis in &fit.axes {
            for s in &axis.samples {
                let error = relative_error(s.response, g.frequency_response(s.omega_rad_s))
                    * g.frequency_response(s.omega_rad_s).norm();
                tally(&mut own, error, s.standard_error);
            }
            for c in &axis.cross_axis {
                tally(
                    &mut cross,
                    c.response[0].hypot(c.response[1]),
                    c.standard_error,
                );
            }
        }
    }
    for (name, counts) in [("own", own), ("cross-axis", cross)] {
        let (one, two) = (
            counts[1] as f64 / counts[0] as f64,
            counts[2] as f64 / counts[0] as f64,
        );
        println!(
            "coverage ({name}, {} responses): {one:.3} within 1 se, {two:.3} within 2 se",
            counts[0]
        );
        // Binomial standard deviation at n = 480: 2.2 % at p = 0.632, 0.6 % at p = 0.982.
        assert!((0.56..=0.71).contains(&one), "{name} within 1 se: {one}");
        assert!((0.95..=1.0).contains(&two), "{name} within 2 se: {two}");
    }
}

fn tally(counts: &mut [usize; 3], error: f64, standard_error: f64) {
    counts[0] += 1;
    counts[1] += usize::from(error <= standard_error);
    counts[2] += usize::from(error <= 2.0 * standard_error);
}

#[test]
fn a_static_nonlinearity_raises_harmonic_and_intermodulation_ratios() {
    let g = second_order();
    let mut rng = ChaCha8Rng::seed_from_u64(2003);
    let plan = random_plan(&mut rng, 1, 4, (0.5, 8.0), (15.0, 20.0));
    let count = plan.sample_count().unwrap();
    let linear = exact_response(&g, &plan.axes[0], plan.sample_period_s, count);
    let peak = linear.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    let cases = [
        ("linear", linear.clone()),
        (
            "y + 0.3 y²",
            linear.iter().map(|y| y + 0.3 * y * y).collect(),
        ),
        (
            "clipped at 70 % of the peak",
            linear
                .iter()
                .map(|y| y.clamp(-0.7 * peak, 0.7 * peak))
                .collect(),
        ),
    ];
    let mut ratios = Vec::new();
    let mut checks = Vec::new();
    for (name, y) in cases {
        let fit = fit_multisine(&plan, &[y]).unwrap();
        checks.push(fit.check_linear(&plan));
        let axis = &fit.axes[0];
        let harmonic = axis
            .samples
            .iter()
            .fold(0.0f64, |m, s| m.max(s.harmonic_ratio));
        let bias = axis.samples.iter().fold(0.0f64, |m, s| {
            m.max(relative_error(
                s.response,
                g.frequency_response(s.omega_rad_s),
            ))
        });
        println!(
            "{name}: max harmonic_ratio {harmonic:.2e}, intermodulation_ratio {:.2e}, \
             max |Ĝ − G|/|G| {bias:.2e}",
            axis.intermodulation_ratio
        );
        ratios.push((harmonic, axis.intermodulation_ratio));
    }
    let (linear_harmonic, linear_intermodulation) = ratios[0];
    assert!(linear_harmonic < 1e-5 && linear_intermodulation < 1e-5);
    // Quadratic: the output's 2ω and ω_i ± ω_j amplitudes are 0.3·A_iA_j|G||G| (halved for 2ω).
    let (harmonic, intermodulation) = ratios[1];
    assert!(harmonic > 0.02 && intermodulation > 0.05, "{:?}", ratios[1]);
    // Clipping is odd: 3ω and third-order products, which show as 3ω content.
    let (harmonic, _) = ratios[2];
    assert!(harmonic > 0.01, "{:?}", ratios[2]);
    // The flight's check accepts the linear response and refuses the quadratic one.
    assert_eq!(checks[0], Ok(()));
    assert!(
        matches!(
            checks[1],
            Err(ResponseCheckError::Intermodulation { axis: 0, .. })
                | Err(ResponseCheckError::Harmonic { axis: 0, .. })
        ),
        "{:?}",
        checks[1]
    );
}

/// The check refuses a response clipped hard enough to exceed the single-sine fit's 5 % limit,
/// and a quadratic whose intermodulation alone exceeds it, with a message naming the fix.
#[test]
fn the_linearity_check_refuses_clipping_and_intermodulation() {
    let g = second_order();
    let mut rng = ChaCha8Rng::seed_from_u64(2005);
    let plan = random_plan(&mut rng, 1, 4, (0.5, 8.0), (15.0, 20.0));
    let count = plan.sample_count().unwrap();
    let linear = exact_response(&g, &plan.axes[0], plan.sample_period_s, count);
    let peak = linear.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    let clipped: Vec<f64> = linear
        .iter()
        .map(|y| y.clamp(-0.4 * peak, 0.4 * peak))
        .collect();
    let error = fit_multisine(&plan, &[clipped])
        .unwrap()
        .check_linear(&plan)
        .unwrap_err();
    assert!(
        matches!(error, ResponseCheckError::Harmonic { axis: 0, .. }),
        "{error:?}"
    );
    assert!(error.to_string().contains("lower the amplitude"), "{error}");
    let quadratic: Vec<f64> = linear.iter().map(|y| y + 0.5 * y * y).collect();
    let fit = fit_multisine(&plan, &[quadratic]).unwrap();
    assert!(fit.axes[0].intermodulation_ratio > MAX_CONTENT_RATIO);
    assert!(fit.check_linear(&plan).is_err());
    // Noise alone is not content: white noise of 1 % of the peak passes.
    let normal = Normal::new(0.0, 0.01 * peak).unwrap();
    let noisy: Vec<f64> = linear.iter().map(|y| y + normal.sample(&mut rng)).collect();
    assert_eq!(
        fit_multisine(&plan, &[noisy]).unwrap().check_linear(&plan),
        Ok(())
    );
}

#[test]
fn on_the_lines_without_drift_a_quadratic_nonlinearity_leaves_the_fit_unbiased() {
    // Lines k·2π/T with T/Δt = 2000 samples: every product is orthogonal to every fundamental.
    let g = second_order();
    let window_s = 20.0;
    let lines = [3.0, 7.0, 11.0, 19.0];
    let line_plan = plan_of(
        vec![AxisExcitation::schroeder(
            lines.iter().map(|k| k * 2.0 * PI / window_s).collect(),
            vec![0.4; 4],
        )],
        15.0,
        window_s,
    );
    // The same frequencies 4 % higher: every distance grows, so they are still separable, but
    // they are off the lines and no longer orthogonal.
    let mut off_plan = line_plan.clone();
    for w in &mut off_plan.axes[0].frequencies_rad_s {
        *w *= 1.04;
    }
    let mut bias = Vec::new();
    for plan in [&line_plan, &off_plan] {
        let count = plan.sample_count().unwrap();
        let y: Vec<f64> = exact_response(&g, &plan.axes[0], plan.sample_period_s, count)
            .iter()
            .map(|y| y + 0.3 * y * y)
            .collect();
        for drift in [false, true] {
            let fit = fit_multisine_with(
                plan,
                std::slice::from_ref(&y),
                MultisineFitOptions { drift },
            )
            .unwrap();
            let axis = &fit.axes[0];
            let worst = axis.samples.iter().fold(0.0f64, |m, s| {
                m.max(relative_error(
                    s.response,
                    g.frequency_response(s.omega_rad_s),
                ))
            });
            println!(
                "y + 0.3 y², ω {:?}, drift {drift}: max |Ĝ − G|/|G| {worst:.2e}, \
                 intermodulation_ratio {:.2e}",
                plan.axes[0].frequencies_rad_s, axis.intermodulation_ratio
            );
            bias.push(worst);
        }
    }
    // [lines, lines with drift, off the lines, off the lines with drift].
    assert!(bias[0] < 1e-6, "{bias:?}");
    assert!(
        bias[1] > 100.0 * bias[0] && bias[2] > 100.0 * bias[0],
        "{bias:?}"
    );
}

#[test]
fn coupled_axes_show_cross_axis_content_and_decoupled_axes_none() {
    let g = second_order();
    let mut rng = ChaCha8Rng::seed_from_u64(2004);
    let plan = random_plan(&mut rng, 2, 4, (0.5, 10.0), (15.0, 20.0));
    let count = plan.sample_count().unwrap();
    let dt = plan.sample_period_s;
    let (x, y) = (
        exact_response(&g, &plan.axes[0], dt, count),
        exact_response(&g, &plan.axes[1], dt, count),
    );
    let coupled: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a + 0.2 * b).collect();
    let decoupled = fit_multisine(&plan, &[x.clone(), y.clone()]).unwrap();
    let fit = fit_multisine(&plan, &[coupled, y]).unwrap();
    println!(
        "cross_axis_ratio: coupled x {:.3e}, y {:.3e}; decoupled x {:.3e}, y {:.3e}",
        fit.axes[0].cross_axis_ratio,
        fit.axes[1].cross_axis_ratio,
        decoupled.axes[0].cross_axis_ratio,
        decoupled.axes[1].cross_axis_ratio
    );
    assert!(fit.axes[0].cross_axis_ratio > 0.1);
    assert!(fit.axes[1].cross_axis_ratio < 1e-6);
    assert!(decoupled.axes.iter().all(|a| a.cross_axis_ratio < 1e-6));
    // The flight's check refuses the coupled robot, naming the axis, and accepts the decoupled one.
    let refused = fit.check_linear(&plan).unwrap_err();
    assert!(
        matches!(refused, ResponseCheckError::CrossAxis { axis: 0, .. }),
        "{refused:?}"
    );
    assert!(
        refused.to_string().contains("separate flights"),
        "{refused}"
    );
    assert_eq!(decoupled.check_linear(&plan), Ok(()));
    // The coupling path itself is measured: 0.2·G(jω) at y's frequencies, and x's own Ĝ is kept.
    for c in &fit.axes[0].cross_axis {
        assert_eq!(c.from_axis, 1);
        let truth = g.frequency_response(c.omega_rad_s) * 0.2;
        assert!(relative_error(c.response, truth) < 1e-6);
    }
    for s in &fit.axes[0].samples {
        assert!(relative_error(s.response, g.frequency_response(s.omega_rad_s)) < 1e-6);
    }
}

#[test]
fn the_drift_term_absorbs_an_unsettled_slow_mode() {
    // A slow pole-zero pair (time constant 4 s) under a short settle: its tail is a slow trend.
    let g = TransferFunction::new(&[16.0, 4.8], &[1.0, 2.65, 16.6, 4.0], 0.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2005);
    let (mut with, mut without) = (0.0f64, 0.0f64);
    for _ in 0..10 {
        let plan = random_plan(&mut rng, 1, 6, (0.4, 10.0), (4.0, 20.0));
        let count = plan.sample_count().unwrap();
        let y = exact_response(&g, &plan.axes[0], plan.sample_period_s, count);
        for (drift, worst) in [(true, &mut with), (false, &mut without)] {
            let fit = fit_multisine_with(
                &plan,
                std::slice::from_ref(&y),
                MultisineFitOptions { drift },
            )
            .unwrap();
            for s in &fit.axes[0].samples {
                let truth = g.frequency_response(s.omega_rad_s);
                *worst = worst.max(relative_error(s.response, truth));
            }
        }
    }
    println!("slow mode, 4 s settle: max |Ĝ − G|/|G| {with:.2e} with drift, {without:.2e} without");
    assert!(with < without, "{with:e} vs {without:e}");
}

#[test]
fn schroeder_phases_lower_the_crest_factor_and_peaks_bound_the_derivatives() {
    let frequencies: Vec<f64> = (1..=16).map(|k| 0.5 * k as f64).collect();
    let amplitudes = vec![0.1; 16];
    let make = |phases_rad: Vec<f64>| {
        plan_of(
            vec![AxisExcitation {
                frequencies_rad_s: frequencies.clone(),
                amplitudes: amplitudes.clone(),
                phases_rad,
            }],
            0.0,
            4.0 * PI,
        )
    };
    // 16 harmonics of 0.5 rad/s collide with their own sums: the crest factor is measured on
    // the signal only, so the plan is checked for its separability elsewhere.
    let zero = make(vec![0.0; 16]);
    let schroeder = make(schroeder_phases(&amplitudes));
    let crest = |plan: &MultisinePlan| {
        let a = &plan.axes[0];
        let peak = (0..20_000)
            .map(|k| a.derivative(0, k as f64 * 1e-3 * 4.0 * PI / 20.0))
            .fold(0.0f64, |m, v| m.max(v.abs()));
        peak / a.rms()
    };
    let (c_zero, c_schroeder) = (crest(&zero), crest(&schroeder));
    println!(
        "crest factor, 16 equal harmonics: zero phases {c_zero:.3}, Schroeder {c_schroeder:.3}"
    );
    assert!(c_schroeder < 0.5 * c_zero);

    let mut rng = ChaCha8Rng::seed_from_u64(2006);
    for _ in 0..10 {
        let plan = random_plan(&mut rng, 1, 5, (0.3, 15.0), (2.0, 20.0));
        let r = plan.reference(0).unwrap();
        let dt = plan.sample_period_s;
        // Mean-value theorem: a difference quotient is ṙ (or r̈) somewhere in between.
        let first = r
            .windows(2)
            .fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs() / dt));
        let second = r.windows(3).fold(0.0f64, |m, w| {
            m.max((w[2] - 2.0 * w[1] + w[0]).abs() / (dt * dt))
        });
        let (rate, acceleration) = (
            plan.peak_rate(0).unwrap(),
            plan.peak_acceleration(0).unwrap(),
        );
        assert!(first <= rate && rate <= 1.02 * first, "{first} {rate}");
        assert!(second <= acceleration && acceleration <= 1.05 * second);
        let peak = plan.peak(0).unwrap();
        let sum: f64 = plan.axes[0].amplitudes.iter().map(|a| a.abs()).sum();
        assert!(peak <= sum);
        let crest = plan.crest_factor(0).unwrap();
        assert!((crest - peak / plan.axes[0].rms()).abs() < 1e-12);
    }
}

#[test]
fn separability_rules_refuse_close_and_colliding_frequencies() {
    let one_axis = |w: Vec<f64>| {
        let n = w.len();
        plan_of(vec![AxisExcitation::schroeder(w, vec![0.3; n])], 5.0, 20.0)
    };
    let resolution = 2.0 * PI / 20.0;
    // Sharp at the resolution.
    assert!(one_axis(vec![2.0, 2.0 + resolution * 1.0001])
        .validate()
        .is_ok());
    let error = one_axis(vec![2.0, 2.0 + resolution * 0.9999])
        .validate()
        .unwrap_err();
    assert!(matches!(error, PlanError::TooClose { .. }), "{error}");
    assert!(
        error.to_string().contains("2 rad/s (axis 0, frequency 0)"),
        "{error}"
    );
    // Across axes.
    let two_axes = plan_of(
        vec![
            AxisExcitation::schroeder(vec![1.0, 4.0], vec![0.3, 0.3]),
            AxisExcitation::schroeder(vec![4.1], vec![0.3]),
        ],
        5.0,
        20.0,
    );
    let error = two_axes.validate().unwrap_err();
    let message = error.to_string();
    assert!(matches!(error, PlanError::TooClose { .. }), "{message}");
    assert!(
        message.contains("axis 1") && message.contains("4.1 rad/s"),
        "{message}"
    );
    // Harmonics, sums and differences, on any axis.
    for (w, product) in [
        (vec![1.0, 2.05], "2×"),
        (vec![1.0, 3.1], "3×"),
        (vec![1.0, 1.5, 2.55], "+"),
    ] {
        let error = one_axis(w.clone()).validate().unwrap_err();
        let message = error.to_string();
        assert!(
            matches!(error, PlanError::Collision { .. }),
            "{w:?}: {message}"
        );
        assert!(message.contains(product), "{message}");
    }
    let cross = plan_of(
        vec![
            AxisExcitation::schroeder(vec![1.3], vec![0.3]),
            AxisExcitation::schroeder(vec![2.6], vec![0.3]),
        ],
        5.0,
        20.0,
    );
    // Another axis' harmonic reaches this one only through a nonlinear coupling between the
    // axes: not excluded (the linear coupling is fitted and reported as cross-axis content).
    assert!(cross.validate().is_ok());
    let same_axis = plan_of(
        vec![AxisExcitation::schroeder(vec![1.3, 2.6], vec![0.3, 0.3])],
        5.0,
        20.0,
    );
    assert!(matches!(
        same_axis.validate(),
        Err(PlanError::Collision {
            product: Product::Harmonic { order: 2, .. },
            ..
        })
    ));
    // Aliased: at Δt = 0.01 s sampling is at 628.3 rad/s, so 3 × 150 = 450 folds onto 178.3 rad/s.
    let aliased = one_axis(vec![150.0, 2.0 * PI / 0.01 - 450.0]);
    assert!(
        matches!(aliased.validate(), Err(PlanError::Collision { .. })),
        "{:?}",
        aliased.validate()
    );
    // Band: at least one period in the window, and clear of the Nyquist frequency.
    for w in [0.9 * resolution, PI / 0.01 - 0.4 * resolution] {
        assert!(matches!(
            one_axis(vec![w]).validate(),
            Err(PlanError::OutOfBand { .. })
        ));
    }
}

#[test]
fn bad_inputs_give_typed_errors() {
    let good = || {
        plan_of(
            vec![AxisExcitation::schroeder(vec![1.0], vec![0.5])],
            5.0,
            10.0,
        )
    };
    let mut plan = good();
    plan.axes.clear();
    assert_eq!(plan.validate(), Err(PlanError::AxisCount(0)));
    let mut plan = good();
    plan.axes[0].amplitudes[0] = 0.0;
    assert!(matches!(plan.validate(), Err(PlanError::Amplitude { .. })));
    let mut plan = good();
    plan.axes[0].phases_rad.push(0.0);
    assert!(matches!(
        plan.validate(),
        Err(PlanError::LengthMismatch { .. })
    ));
    let mut plan = good();
    plan.axes[0].frequencies_rad_s[0] = f64::NAN;
    assert!(matches!(plan.validate(), Err(PlanError::Frequency { .. })));
    let w: Vec<f64> = (0..=MAX_FREQUENCIES_PER_AXIS).map(|k| k as f64).collect();
    let plan = plan_of(
        vec![AxisExcitation::schroeder(w.clone(), vec![1.0; w.len()])],
        5.0,
        10.0,
    );
    assert!(matches!(
        plan.validate(),
        Err(PlanError::FrequencyCount { .. })
    ));
    let mut plan = good();
    plan.window_s = 3000.0;
    plan.sample_period_s = 1e-3;
    assert!(matches!(plan.validate(), Err(PlanError::Limit(_))));
    assert!(matches!(plan.reference(0), Err(PlanError::Limit(_))));
    let mut plan = good();
    plan.settle_s = -1.0;
    assert!(matches!(plan.sample_count(), Err(PlanError::Settle(_))));
    assert!(matches!(
        good().reference(3),
        Err(PlanError::NoSuchAxis { .. })
    ));
    // Many frequencies over a long window: refused before anything is computed.
    let w: Vec<f64> = (0..MAX_FREQUENCIES_PER_AXIS)
        .map(|k| 1.0 + 1.7f64.powf(k as f64 / 3.0))
        .collect();
    let heavy = MultisinePlan {
        axes: (0..3)
            .map(|a| {
                AxisExcitation::schroeder(
                    w.iter().map(|x| x * (1.0 + 0.01 * a as f64)).collect(),
                    vec![0.1; w.len()],
                )
            })
            .collect(),
        settle_s: 0.0,
        window_s: 3000.0,
        sample_period_s: 0.002,
    };
    assert!(
        matches!(heavy.validate(), Err(PlanError::FitTooLarge { .. })),
        "{:?}",
        heavy.validate()
    );

    let plan = good();
    let n = plan.sample_count().unwrap();
    assert!(matches!(
        fit_multisine(&plan, &[]),
        Err(MultisineFitError::AxisCount { .. })
    ));
    assert!(matches!(
        fit_multisine(&plan, &[vec![0.0; n - 1]]),
        Err(MultisineFitError::TooShort { .. })
    ));
    let mut y = plan.reference(0).unwrap();
    y[7] = f64::INFINITY;
    assert_eq!(
        fit_multisine(&plan, &[y]),
        Err(MultisineFitError::NonFinite { axis: 0, index: 7 })
    );
    // Ten samples in the window for three regressors.
    let short = plan_of(
        vec![AxisExcitation::schroeder(vec![100.0], vec![0.5])],
        1.0,
        0.1,
    );
    assert!(short.validate().is_ok());
    let y = short.reference(0).unwrap();
    assert_eq!(
        fit_multisine(&short, &[y]),
        Err(MultisineFitError::WindowTooShort {
            got: 10,
            regressors: 3
        })
    );
    // A longer log is cut at the plan's end.
    let mut y = plan.reference(0).unwrap();
    y.extend([1e6; 50]);
    let fit = fit_multisine(&plan, &[y]).unwrap();
    assert!((fit.axes[0].samples[0].response[0] - 1.0).abs() < 1e-12);
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0..40.0f64,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(1e300),
    ]
}

fn any_axis() -> impl Strategy<Value = AxisExcitation> {
    (
        prop::collection::vec(any_f64(), 0..5),
        prop::collection::vec(any_f64(), 0..5),
        prop::collection::vec(any_f64(), 0..5),
    )
        .prop_map(
            |(frequencies_rad_s, amplitudes, phases_rad)| AxisExcitation {
                frequencies_rad_s,
                amplitudes,
                phases_rad,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_plans_and_logs_never_panic(
        axes in prop::collection::vec(any_axis(), 0..4),
        settle_s in any_f64(),
        window_s in any_f64(),
        sample_period_s in prop_oneof![Just(0.01), Just(0.05), Just(1e-9), Just(0.0), Just(-0.1), Just(f64::NAN)],
        log_length in 0usize..5000,
        log_value in any_f64(),
    ) {
        let plan = MultisinePlan { axes, settle_s, window_s, sample_period_s };
        let valid = plan.validate().is_ok();
        for axis in 0..plan.axes.len() + 1 {
            prop_assert_eq!(plan.reference(axis).is_ok(), valid && axis < plan.axes.len());
            let _ = plan.peak_rate(axis);
            let _ = plan.crest_factor(axis);
        }
        let outputs = vec![vec![log_value; log_length]; plan.axes.len()];
        let fit = fit_multisine(&plan, &outputs);
        prop_assert!(valid || fit.is_err());
        if let Ok(fit) = fit {
            for axis in &fit.axes {
                prop_assert!(axis.samples.iter().all(|s| s.response.iter().all(|v| v.is_finite())));
            }
        }
    }
}

/// The time of a fit near [`shareguard::multisine::MAX_FIT_WORK`]: run with
/// `cargo test -p shareguard --test multisine -- --ignored --nocapture`.
#[test]
#[ignore]
fn a_fit_near_the_work_limit_takes_seconds() {
    let mut rng = ChaCha8Rng::seed_from_u64(2007);
    let mut plan = random_plan(&mut rng, 3, 8, (0.5, 60.0), (5.0, 20.0));
    plan.window_s = 950.0;
    plan.sample_period_s = 0.005;
    let work_ok = plan.validate();
    let count = plan.sample_count().unwrap();
    let outputs: Vec<Vec<f64>> = (0..3)
        .map(|axis| plan.reference(axis).unwrap_or_else(|_| vec![0.0; count]))
        .collect();
    let start = std::time::Instant::now();
    let fit = fit_multisine(&plan, &outputs);
    println!(
        "{} samples, {:?}: fit {:?} in {:.2} s",
        count,
        work_ok,
        fit.as_ref().map(|f| f.regressors),
        start.elapsed().as_secs_f64()
    );
}

/// The fit of `g` flown from rest with lines 3, 5, 12 and 16 of a 10 s window (amplitude 0.5
/// each) after `settle_s`, its output under white noise of 1e-5 drawn from `seed`.
fn ringing_flight(
    g: &TransferFunction,
    settle_s: f64,
    seed: u64,
) -> shareguard::multisine::MultisineFit {
    let window = 1000.0 * 0.01;
    let delta = 2.0 * PI / window;
    let lines: Vec<f64> = [3.0, 5.0, 12.0, 16.0].iter().map(|m| m * delta).collect();
    let excitation = AxisExcitation::schroeder(lines.clone(), vec![0.5; lines.len()]);
    let plan = plan_of(vec![excitation], settle_s, window);
    let count = plan.sample_count().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 1e-5).unwrap();
    let y: Vec<f64> = exact_response(g, &plan.axes[0], plan.sample_period_s, count)
        .into_iter()
        .map(|v| v + noise.sample(&mut rng))
        .collect();
    fit_multisine(&plan, &[y]).unwrap()
}

/// A mode (3 rad/s, ζ = 0.1) still ringing after a 2 s settle biases the lines near it more than
/// white noise would; the local residual content (`multisine::LOCAL_LINES` unexcited lines around
/// each) makes every fitted response's standard error cover its error within 3 se, where the
/// white-noise standard error alone, σ̂·2/√n/A, would not on the worst line. (At ζ = 0.05 the
/// line next to the resonance is biased 3.8 se: the local estimate assumes the leakage varies
/// little between neighbouring lines, which a sharper resonance breaks.)
#[test]
fn the_standard_error_covers_an_unsettled_transient() {
    let g = TransferFunction::new(&[9.0], &[1.0, 0.6, 9.0], 0.0).unwrap();
    let fit = ringing_flight(&g, 2.0, 2011);
    let axis = &fit.axes[0];
    let white = axis.residual_std * 2.0 / (fit.fitted_samples as f64).sqrt() / 0.5;
    let mut worst: f64 = 0.0;
    for s in &axis.samples {
        let truth = g.frequency_response(s.omega_rad_s);
        let error = (shareguard_lti::Complex64::new(s.response[0], s.response[1]) - truth).norm();
        assert!(
            error <= 3.0 * s.standard_error,
            "{:.3} rad/s: error {error:.2e}, se {:.2e}",
            s.omega_rad_s,
            s.standard_error
        );
        worst = worst.max(error);
    }
    assert!(
        worst > 3.0 * white,
        "worst {worst:.2e}, white se {white:.2e}"
    );
}

/// Two robots fly one plan (G_t = 1.02·G_s, so E = 0.02 at every line; their own start settled)
/// with a slow disturbance d(t) in the fit window (a transient not settled). When both carry it in the ratio of their
/// responses (1.02·d on the target, d on the source) it cancels in Ĝ_s⁻¹Ĝ_t − 1, and the pair's
/// standard error (`estimator::objective`, from D_t,j − R·D_s,j at the shared local lines) stays
/// within twice white noise while each robot's own standard error (the local content of d) is
/// many times larger; when only the target carries it, the pair's standard error rises to the
/// separate one. In both cases the error of |Ê| lies within 3 of the pair's standard errors.
#[test]
fn a_transient_the_pair_shares_cancels_in_its_standard_error_and_a_lone_one_does_not() {
    let gs = TransferFunction::new(&[4.0], &[1.0, 2.0, 4.0], 0.0).unwrap();
    let ratio = 1.02;
    let window = 1000.0 * 0.01;
    let delta = 2.0 * PI / window;
    let lines: Vec<f64> = [3.0, 5.0, 12.0, 16.0].iter().map(|m| m * delta).collect();
    let excitation = AxisExcitation::schroeder(lines.clone(), vec![0.25; lines.len()]);
    let plan = plan_of(vec![excitation.clone()], 8.0, window);
    let count = plan.sample_count().unwrap();
    let disturbance: Vec<f64> = (0..count)
        .map(|k| {
            let t = k as f64 * 0.01;
            0.02 * (-0.3 * t).exp() * (1.3 * t + 0.4).sin()
        })
        .collect();
    let steady = exact_response(&gs, &excitation, 0.01, count);
    let noise = Normal::new(0.0, 1e-4).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut output = |gain: f64, carried: f64| -> Vec<f64> {
        (0..count)
            .map(|k| gain * steady[k] + carried * disturbance[k] + noise.sample(&mut rng))
            .collect()
    };
    for (target_carries, source_carries) in [(ratio, 1.0), (1.0, 0.0)] {
        let shared = source_carries > 0.0;
        let target = fit_multisine(&plan, &[output(ratio, target_carries)]).unwrap();
        let source = fit_multisine(&plan, &[output(1.0, source_carries)]).unwrap();
        for (t, s) in target.axes[0].samples.iter().zip(&source.axes[0].samples) {
            let (value, paired) = objective(t, s);
            let g = s.response().norm();
            let r = (t.response() / s.response()).norm();
            let separate = (t.standard_error.powi(2) + (r * s.standard_error).powi(2)).sqrt() / g;
            let local = t.local.unwrap();
            let white = (local.white_standard_error.powi(2)
                + (r * s.local.unwrap().white_standard_error).powi(2))
            .sqrt()
                / g;
            let error = (value - (ratio - 1.0)).abs();
            assert!(
                error <= 3.0 * paired,
                "{:.2}: error {error:.2e}, se {paired:.2e}",
                t.omega_rad_s
            );
            if shared {
                assert!(
                    paired <= 2.0 * white,
                    "{:.2}: {paired:.2e} vs white {white:.2e}",
                    t.omega_rad_s
                );
            } else {
                assert!(
                    paired >= 0.8 * separate,
                    "{:.2}: {paired:.2e} vs {separate:.2e}",
                    t.omega_rad_s
                );
            }
        }
        if shared {
            let inflated = target.axes[0]
                .samples
                .iter()
                .filter(|t| t.standard_error > 3.0 * t.local.unwrap().white_standard_error)
                .count();
            assert!(
                inflated >= 2,
                "the disturbance must show in the robots' own errors"
            );
        }
    }
}

/// Without local lines on both sides (a sinusoid's fit, or fits of different plans), the pair's
/// standard error is √(σ_t² + |R|²σ_s²)/|Ĝ_s| from each sample's own.
#[test]
fn the_pair_standard_error_falls_back_to_the_separate_one() {
    let sample = |re: f64, se: f64| FrequencyResponseSample {
        omega_rad_s: 1.0,
        response: [re, 0.0],
        standard_error: se,
        harmonic_ratio: 0.0,
        fitted_samples: 100,
        local: None,
    };
    let (t, s) = (sample(1.1, 0.002), sample(1.0, 0.001));
    let (value, std) = objective(&t, &s);
    assert!((value - 0.1).abs() < 1e-12);
    let expected = (0.002f64.powi(2) + (1.1 * 0.001f64).powi(2)).sqrt();
    assert!((std - expected).abs() < 1e-15, "{std} vs {expected}");
    let plan = |settle: f64| {
        let delta = 2.0 * PI / 5.0;
        plan_of(
            vec![AxisExcitation::schroeder(vec![2.0 * delta], vec![0.25])],
            settle,
            5.0,
        )
    };
    let fitted = |plan: &MultisinePlan, window_lines: f64| {
        let count = plan.sample_count().unwrap();
        let y: Vec<f64> = (0..count)
            .map(|k| (k as f64 * 0.01 * window_lines).sin() * 0.1 + 1e-3 * ((k * 7919) % 13) as f64)
            .collect();
        fit_multisine(plan, &[y]).unwrap().axes[0].samples[0]
    };
    let a = fitted(&plan(1.0), 2.0 * 2.0 * PI / 5.0);
    let mut b = a;
    b.local.as_mut().unwrap().omegas_rad_s[0] += 0.5;
    let ratio = a.response() / b.response();
    assert_eq!(
        paired_standard_error(&a, &b, ratio),
        (a.standard_error.powi(2) + ratio.norm_sqr() * b.standard_error.powi(2)).sqrt()
    );
}

/// Calibration of the pair's standard error under white noise: two random second-order robots
/// fly random plans (settled), and over all lines |Ê − E|/σ (σ = `objective`'s, E = G_t/G_s − 1
/// exactly) follows the law of |z| for a complex Gaussian z of variance 1: within 1 on 1 − e⁻¹ =
/// 63 % of lines, within 2 on 98 % (checked at [0.5, 0.76] and ≥ 0.95 over 160 lines), so the
/// pairing neither hides noise nor inflates it.
#[test]
fn the_pair_standard_error_is_calibrated_under_white_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let noise = Normal::new(0.0, 1e-3).unwrap();
    let mut scaled = Vec::new();
    for _ in 0..40 {
        let robot = |rng: &mut ChaCha8Rng| {
            let (wn, zeta): (f64, f64) = (rng.random_range(2.0..6.0), rng.random_range(0.4..0.9));
            TransferFunction::new(&[wn * wn], &[1.0, 2.0 * zeta * wn, wn * wn], 0.0).unwrap()
        };
        let (gt, gs) = (robot(&mut rng), robot(&mut rng));
        let plan = random_plan(&mut rng, 1, 4, (0.8, 8.0), (12.0, 10.0));
        let count = plan.sample_count().unwrap();
        let fitted = |g: &TransferFunction, rng: &mut ChaCha8Rng| {
            let y: Vec<f64> = exact_response(g, &plan.axes[0], plan.sample_period_s, count)
                .into_iter()
                .map(|v| v + noise.sample(rng))
                .collect();
            fit_multisine(&plan, &[y]).unwrap().axes.remove(0).samples
        };
        let (target, source) = (fitted(&gt, &mut rng), fitted(&gs, &mut rng));
        for (t, s) in target.iter().zip(&source) {
            let (_, std) = objective(t, s);
            let w = t.omega_rad_s;
            let truth = gt.frequency_response(w) / gs.frequency_response(w) - 1.0;
            let estimate = t.response() / s.response() - 1.0;
            scaled.push((estimate - truth).norm() / std);
        }
    }
    let share = |k: f64| scaled.iter().filter(|&&z| z <= k).count() as f64 / scaled.len() as f64;
    assert_eq!(scaled.len(), 160);
    assert!(
        (0.5..=0.76).contains(&share(1.0)),
        "within 1σ: {}",
        share(1.0)
    );
    assert!(share(2.0) >= 0.95, "within 2σ: {}", share(2.0));
}

/// A sharp mode (3 rad/s, ζ = 0.05) still ringing after a 2 s settle biases the line next to it
/// beyond 3 of the fit's standard error (white noise or the free lines' content, which assumes
/// the leakage varies little between neighbouring lines). The earlier windows see the transient
/// (`AxisFit::unsettled`), and the bias they extrapolate to the window (`transient_bias`)
/// explains every line's error: within 3 of the standard error and that bias together. After a
/// 120 s settle what is left is immaterial, and the fit counts as settled.
#[test]
fn the_earlier_windows_measure_the_bias_of_an_unsettled_transient() {
    let g = TransferFunction::new(&[9.0], &[1.0, 0.3, 9.0], 0.0).unwrap();
    for (settle, settled) in [(2.0, false), (120.0, true)] {
        let fit = ringing_flight(&g, settle, 77);
        let axis = &fit.axes[0];
        assert_eq!(axis.unsettled, !settled, "settle {settle} s");
        let mut worst: f64 = 0.0;
        for s in &axis.samples {
            let truth = g.frequency_response(s.omega_rad_s);
            let error = (s.response() - truth).norm();
            let early = s.local.unwrap().early.unwrap();
            let fitted = |i: usize| {
                shareguard_lti::Complex64::new(early.responses[i][0], early.responses[i][1])
                    - s.response()
            };
            let local = s.local.unwrap();
            let bias = transient_bias(
                fitted(1),
                fitted(0),
                local.white_standard_error.powi(2),
                early.shift_fraction,
            );
            let measured = (s.standard_error.powi(2) + bias).sqrt();
            assert!(
                error <= 3.0 * measured,
                "settle {settle} s, {:.2} rad/s: error {error:.2e}, se {:.2e}, bias {:.2e}",
                s.omega_rad_s,
                s.standard_error,
                bias.sqrt()
            );
            worst = worst.max(error / s.standard_error);
        }
        if !settled {
            assert!(worst > 3.0, "worst error / standard error {worst:.2}");
        }
    }
}

/// Under white noise on settled robots the earlier windows see a transient on almost no axis:
/// 200 random flights of second-order robots, each axis flagged at most once.
#[test]
fn under_white_noise_the_transient_check_rarely_fires() {
    let mut rng = ChaCha8Rng::seed_from_u64(91);
    let noise = Normal::new(0.0, 1e-3).unwrap();
    let mut flagged = 0;
    for _ in 0..200 {
        let (wn, zeta): (f64, f64) = (rng.random_range(2.0..6.0), rng.random_range(0.5..0.9));
        let g = TransferFunction::new(&[wn * wn], &[1.0, 2.0 * zeta * wn, wn * wn], 0.0).unwrap();
        let plan = random_plan(&mut rng, 1, 3, (0.8, 8.0), (40.0, 6.0));
        let count = plan.sample_count().unwrap();
        let y: Vec<f64> = exact_response(&g, &plan.axes[0], plan.sample_period_s, count)
            .into_iter()
            .map(|v| v + noise.sample(&mut rng))
            .collect();
        flagged += usize::from(fit_multisine(&plan, &[y]).unwrap().axes[0].unsettled);
    }
    println!("{flagged} of 200 settled axes flagged unsettled");
    assert!(flagged <= 1, "{flagged} of 200 axes flagged");
}

/// A flight refused for content at its sums and differences while its fit moves with the
/// window's start (a large slow transient, 2 s settle) names the settle time as a fix; the
/// same content from a settled, quadratic robot names only the amplitude.
#[test]
fn a_refusal_names_the_settle_time_when_the_fit_moves_with_its_start() {
    let window = 1000.0 * 0.01;
    let delta = 2.0 * PI / window;
    let lines: Vec<f64> = [9.0, 11.0].iter().map(|m| m * delta).collect();
    let excitation = AxisExcitation::schroeder(lines.clone(), vec![0.25; lines.len()]);
    let g = second_order();
    let refusal = |settle: f64, disturbance: &dyn Fn(f64) -> f64, square: f64| {
        let plan = plan_of(vec![excitation.clone()], settle, window);
        let count = plan.sample_count().unwrap();
        let y: Vec<f64> = exact_response(&g, &plan.axes[0], plan.sample_period_s, count)
            .into_iter()
            .enumerate()
            .map(|(k, v)| v + square * v * v + disturbance(k as f64 * plan.sample_period_s))
            .collect();
        let fit = fit_multisine(&plan, &[y]).unwrap();
        fit.check_linear(&plan).unwrap_err().to_string()
    };
    let slow = |t: f64| 0.3 * (-0.25 * t).exp();
    let unsettled = refusal(2.0, &slow, 0.0);
    assert!(unsettled.contains("settle time"), "{unsettled}");
    let quadratic = refusal(20.0, &|_| 0.0, 2.0);
    assert!(
        quadratic.contains("lower the amplitude") && !quadratic.contains("settle time"),
        "{quadratic}"
    );
}

/// How near the earlier windows' estimate (`FrequencyResponseSample::transient_bias`, one decaying
/// mode assumed) comes to the transient's actual bias, |Ĝ − G| with noise of 1e-5: on the
/// example's target, 16/(s² + 2.4s + 16), after a 3 s settle within 25 % on every line. The other
/// cases are printed (`cargo test -p shareguard --test multisine -- --nocapture follows`): after
/// a 2 s settle the target's reads 1.2–2.6 times its actual bias, and on the line of a sharp
/// resonance (ζ = 0.1) the estimate is low, 0.40 of it at 2 s and 0.77 at 3 s: its two conjugate
/// modes are not one.
#[test]
fn the_estimated_transient_bias_follows_the_actual_one() {
    let robots: [(f64, [f64; 3]); 3] = [
        (16.0, [1.0, 2.4, 16.0]),
        (4.0, [1.0, 3.2, 4.0]),
        (9.0, [1.0, 0.6, 9.0]),
    ];
    for (num, den) in robots {
        let g = TransferFunction::new(&[num], &den, 0.0).unwrap();
        for settle in [2.0, 3.0, 5.0] {
            let fit = ringing_flight(&g, settle, 5);
            for s in &fit.axes[0].samples {
                let actual = (s.response() - g.frequency_response(s.omega_rad_s)).norm();
                let estimated = s.transient_bias().sqrt();
                println!(
                    "{num}/{den:?}, settle {settle} s, {:.2} rad/s: actual {actual:.2e}, estimated {estimated:.2e}, se {:.2e}",
                    s.omega_rad_s, s.standard_error
                );
                if num == 16.0 && settle == 3.0 {
                    assert!(
                        (0.8..=1.25).contains(&(estimated / actual)),
                        "{:.2} rad/s: {estimated:.2e} against {actual:.2e}",
                        s.omega_rad_s
                    );
                }
            }
        }
    }
}
