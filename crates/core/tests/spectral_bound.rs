//! The spectral bound of `shareguard::spectral`, checked against simulation: Parseval, the energy
//! outside W of sinusoids (closed form), the bound above the exact-inverse error e = E y_d on random
//! stable minimum-phase pairs and random multisines inside W started from hover, never above the
//! paper's ‖E‖∞‖y_d‖₂ beyond the grid's slack, and sharp on one long sinusoid.
//!
//! Figures: `cargo test -p shareguard --test spectral_bound -- --nocapture`.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shareguard::spectral::{
    sampling_margin, transform, BandSpectrum, Interpolant, SpectralOptions,
};
use shareguard::trajectory::{Onset, SumOfSinusoids};
use shareguard_lti::TransferFunction;
use shareguard_lti::{
    band_supremum, two_norm, Complex64, ErrorSystem, FrequencyResponse, NormOptions,
};

#[path = "common/systems.rs"]
mod systems;
use systems::{first_order, second_order};

#[test]
fn parseval_holds_to_rounding() {
    let mut rng = ChaCha8Rng::seed_from_u64(1201);
    for _ in 0..40 {
        let n = rng.random_range(10..3000);
        let dt: f64 = rng.random_range(1e-3..0.1);
        let y: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
        let energy: f64 = y.iter().map(|v| v * v).sum::<f64>() * dt;
        // |Y_d|² is a trigonometric polynomial of degree N − 1 in ωΔt: the rectangle rule with
        // M ≥ N points over one period [−π/Δt, π/Δt) is exact.
        let m = n + rng.random_range(0..n);
        let omegas: Vec<f64> = (0..m)
            .map(|i| -PI / dt + 2.0 * PI / dt * i as f64 / m as f64)
            .collect();
        let spectrum = transform(&y, dt, &omegas, Interpolant::Samples).unwrap();
        let integral: f64 = spectrum.iter().map(|v| v.norm_sqr()).sum::<f64>()
            * (2.0 * PI / (dt * m as f64))
            / (2.0 * PI);
        assert!(
            (integral - energy).abs() <= 1e-11 * energy,
            "Parseval: {integral} vs {energy}"
        );
        // The zero-order hold's spectrum is the same times |sinc(ωΔt/2)| ≤ 1, so over the
        // Nyquist band it holds at most all the energy, and its band energy brackets that.
        let band = BandSpectrum::new(&y, dt, 0.0, PI / dt, SpectralOptions::default()).unwrap();
        let inside = band.in_band();
        assert!(inside.lower <= inside.estimate && inside.estimate <= inside.upper);
        assert!(inside.lower <= energy * (1.0 + 1e-12));
        let out = band.energy_outside();
        assert!(out.fraction <= out.fraction_upper && out.fraction_upper <= 1.0);
    }
}

#[test]
fn band_energies_add_up_to_parseval() {
    // F(π/Δt) − F(0), summed over the cells of [0, π/Δt], is Σ y_k² Δt exactly (the primitive of
    // |Y_d|²); the hold's energy in that band is below it, by the staircase's energy above Nyquist.
    let mut rng = ChaCha8Rng::seed_from_u64(1204);
    for _ in 0..20 {
        let n = rng.random_range(10..20_000);
        let dt: f64 = rng.random_range(1e-3..0.1);
        let y: Vec<f64> = (0..n)
            .map(|k| (k as f64 * 0.01).sin() + rng.random_range(-0.1..0.1))
            .collect();
        let energy: f64 = y.iter().map(|v| v * v).sum::<f64>() * dt;
        let band = BandSpectrum::new(&y, dt, 0.0, PI / dt, SpectralOptions::default()).unwrap();
        let total: f64 = band.cell_energies.iter().sum();
        assert!(
            (total - energy).abs() < 1e-10 * energy,
            "{total} vs {energy}"
        );
        let inside = band.in_band();
        assert!(inside.lower <= inside.estimate && inside.estimate <= inside.upper);
        assert!(inside.upper <= energy * (1.0 + 1e-10));
        // Split W anywhere: the two parts' energies add up.
        let cut: f64 = rng.random_range(0.01..0.99) * PI / dt;
        let a = BandSpectrum::new(&y, dt, 0.0, cut, SpectralOptions::default()).unwrap();
        let b = BandSpectrum::new(&y, dt, cut, PI / dt, SpectralOptions::default()).unwrap();
        let sum: f64 = a.cell_energies.iter().chain(&b.cell_energies).sum();
        assert!((sum - energy).abs() < 1e-10 * energy);
    }
}

/// ∫_0^T a sin(ω₀t) e^{−jωt} dt.
fn sinusoid_transform(a: f64, w0: f64, t: f64, w: f64) -> Complex64 {
    let j = Complex64::new(0.0, 1.0);
    let part = |nu: f64| {
        if nu.abs() < 1e-9 {
            Complex64::new(t, 0.0)
        } else {
            (1.0 - (-j * nu * t).exp()) / (j * nu)
        }
    };
    a / (2.0 * j) * (part(w - w0) - part(w + w0))
}

/// The exact fraction of a sin(ω₀t) on [0, T] outside [low, high] (both signs), by Simpson's rule
/// on the closed-form transform.
fn exact_fraction_outside(a: f64, w0: f64, t: f64, low: f64, high: f64) -> f64 {
    let n = 200_000;
    let h = (high - low) / n as f64;
    let mut sum = 0.0;
    for i in 0..=n {
        let weight = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += weight * sinusoid_transform(a, w0, t, low + i as f64 * h).norm_sqr();
    }
    let inside = sum * h / 3.0 / PI;
    let energy = a * a * (t / 2.0 - (2.0 * w0 * t).sin() / (4.0 * w0));
    1.0 - inside / energy
}

/// 0.2 sin(ω₀t) sampled every `dt` for T ∈ [20, 80) s, ω₀ ∈ [0.8, 2.5) rad/s, with a half-width
/// d ∈ [0.3, 0.7) rad/s around it: (samples, T as sampled, ω₀, d).
fn random_sinusoid(rng: &mut ChaCha8Rng, dt: f64) -> (Vec<f64>, f64, f64, f64) {
    let t: f64 = rng.random_range(20.0..80.0);
    let w0: f64 = rng.random_range(0.8..2.5);
    let d: f64 = rng.random_range(0.3..0.7);
    let y: Vec<f64> = (0..(t / dt) as usize)
        .map(|k| 0.2 * (w0 * k as f64 * dt).sin())
        .collect();
    let t = y.len() as f64 * dt;
    (y, t, w0, d)
}

#[test]
fn sinusoid_leakage_matches_its_duration() {
    let dt = 0.01;
    let mut rng = ChaCha8Rng::seed_from_u64(1202);
    for _ in 0..10 {
        let (y, t, w0, d) = random_sinusoid(&mut rng, dt);
        let band = BandSpectrum::new(&y, dt, w0 - d, w0 + d, SpectralOptions::default()).unwrap();
        let out = band.energy_outside();
        let exact = exact_fraction_outside(0.2, w0, t, w0 - d, w0 + d);
        // The hold's staircase adds ≈ (ω₀Δt)²/12 ≤ 6e-5 of the energy outside.
        assert!(
            (out.fraction - exact).abs() < 0.03 * exact + 1e-4,
            "T {t} ω₀ {w0} d {d}: {} vs exact {exact}",
            out.fraction
        );
        assert!(out.fraction_upper >= exact - 1e-4);
        // The rectangular window's tails: ≈ 2/(πTd) of the energy beyond ±d.
        let asymptotic = 2.0 / (PI * t * d);
        assert!(
            (exact / asymptotic - 1.0).abs() < 0.35,
            "{exact} vs {asymptotic}"
        );
    }
    // Far outside W: everything is out of band.
    let y: Vec<f64> = (0..4000).map(|k| (10.0 * k as f64 * dt).sin()).collect();
    let band = BandSpectrum::new(&y, dt, 0.3, 3.0, SpectralOptions::default()).unwrap();
    let out = band.energy_outside();
    assert!(out.fraction > 0.99 && out.fraction_upper >= out.fraction);
}

/// The fraction outside a union of intervals inside the band (rule 6 of `soundness`) bounds the
/// exact fraction outside them from above, closely, and over the whole band is the band's own.
#[test]
fn the_fraction_outside_intervals_bounds_the_exact_one() {
    let dt = 0.01;
    let mut rng = ChaCha8Rng::seed_from_u64(1203);
    for _ in 0..10 {
        let (y, t, w0, d) = random_sinusoid(&mut rng, dt);
        let band = BandSpectrum::new(&y, dt, 0.1, 5.0, SpectralOptions::default()).unwrap();
        assert_eq!(
            band.fraction_outside(&[(0.1, 5.0)]),
            band.energy_outside().fraction_upper
        );
        let exact = exact_fraction_outside(0.2, w0, t, w0 - d, w0 + d);
        let around = [(0.0, 0.05), (w0 - d, w0 + d), (4.0, 4.5)];
        for intervals in [&around[1..2], &around[..]] {
            let fraction = band.fraction_outside(intervals);
            // `exact` is the continuous sinusoid's; its zero-order-held samples differ from it
            // by a few 10⁻⁴ of the energy.
            assert!(
                fraction >= exact - 5e-4 && fraction <= exact + 0.02,
                "T {t} ω₀ {w0} d {d}: {fraction} vs exact {exact}"
            );
        }
        // Intervals that miss the sinusoid leave nearly all of it outside.
        assert!(band.fraction_outside(&[(3.5, 5.0)]) > 0.95);
        assert!(band.fraction_outside(&[(0.0, w0 - d)]) > 0.95);
    }
}

/// S ≥ sup_{ω ≥ 0, ω ∉ [low, high]} |E(jω)| (the ‖E‖∞ search restricted to the complement, up to
/// 10⁷ rad/s and the limit at ∞).
fn sup_outside(e: &ErrorSystem, low: f64, high: f64) -> f64 {
    let mut s = e.band_supremum(high, 1e7).unwrap().value;
    if low > 0.0 {
        s = s.max(e.band_supremum(0.0, low).unwrap().value);
    }
    s.max(e.magnitude(1e9))
}

/// E(∞) = lim |ω|→∞ E(jω) (the ratio is proper).
fn e_infinity(e: &ErrorSystem) -> f64 {
    let (num, den) = (e.ratio().num(), e.ratio().den());
    if num.degree() == den.degree() {
        num.leading() / den.leading() - 1.0
    } else {
        -1.0
    }
}

/// ‖e_[0,T]‖₂ of e = E y_h in continuous time: y_h held exactly (each sample repeated 16 times)
/// and simulated at Δt/16, so that the sampled norm's step bias (see `spectral`) is 16 times
/// smaller; and √(Σ e_k² Δt) at Δt as `analyze` computes it.
fn error_norms(e: &ErrorSystem, y: &[f64], dt: f64) -> (f64, f64) {
    let fine: Vec<f64> = y.iter().flat_map(|&v| [v; 16]).collect();
    let continuous = two_norm(&e.simulate_error(&fine, dt / 16.0).unwrap(), dt / 16.0);
    let sampled = two_norm(&e.simulate_error(y, dt).unwrap(), dt);
    (continuous, sampled)
}

/// (2Δt/π) × the spectral bound of ‖s(E − E(∞)) y_h‖₂, the sampled norm's margin.
fn sampled_margin(e: &ErrorSystem, spectrum: &BandSpectrum, low: f64, high: f64) -> f64 {
    let e_inf = e_infinity(e);
    let d = |w: f64| Complex64::new(0.0, w) * (e.frequency_response(w) - e_inf);
    let mut s = band_supremum(&d, high, 1e7, 4000, &[]).unwrap().value;
    if low > 0.0 {
        s = s.max(band_supremum(&d, 0.0, low, 4000, &[]).unwrap().value);
    }
    let bound = spectrum
        .spectral_bound(|w| d(w).norm(), Some(s.max(d(1e7).norm())))
        .unwrap();
    sampling_margin(bound.combined.unwrap(), spectrum.sample_period_s)
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

#[test]
fn spectral_bound_covers_the_exact_inverse_error_and_beats_the_paper() {
    let dt = 0.01;
    let mut rng = ChaCha8Rng::seed_from_u64(1203);
    let cases = 200;
    let (mut held, mut tightness, mut paper_tightness, mut ratio) = (0, vec![], vec![], vec![]);
    let (mut held_sampled, mut held_sampled_bare, mut margins) = (0, 0, vec![]);
    let mut loosest = String::new();
    for case in 0..cases {
        let target_order = rng.random_range(1..=2);
        let target = if target_order == 1 {
            first_order(&mut rng)
        } else {
            second_order(&mut rng)
        };
        let source = if target_order == 1 || rng.random_bool(0.5) {
            first_order(&mut rng)
        } else {
            second_order(&mut rng)
        };
        let e = ErrorSystem::new(&target, &source).unwrap();
        let low = if rng.random_bool(0.5) {
            0.0
        } else {
            rng.random_range(0.1..0.5)
        };
        let high: f64 = rng.random_range(1.5..4.0);
        let edge = 0.15 * (high - low);
        let terms: Vec<String> = (0..rng.random_range(1..=4))
            .map(|_| {
                format!(
                    "{:.4}*sin({:.4}*t + {:.4})",
                    rng.random_range(0.02..0.3),
                    rng.random_range(low + edge..high - edge),
                    rng.random_range(0.0..std::f64::consts::TAU)
                )
            })
            .collect();
        let duration: f64 = rng.random_range(20.0..60.0);
        let trajectory = SumOfSinusoids::parse(&terms.join(" + "), duration)
            .unwrap()
            .with_onset(Onset::FROM_HOVER);
        let y = trajectory.sample(dt).unwrap();
        let (actual, sampled) = error_norms(&e, &y, dt);

        let spectrum = BandSpectrum::new(&y, dt, low, high, SpectralOptions::default()).unwrap();
        let outside = sup_outside(&e, low, high);
        let bound = spectrum
            .spectral_bound(|w| e.magnitude(w), Some(outside))
            .unwrap();
        let combined = bound.combined.unwrap();
        let hinf = e.linf_norm(1, NormOptions::default()).unwrap().value;
        let paper = hinf * bound.norm;
        if combined >= actual {
            held += 1;
        } else {
            eprintln!(
                "case {case}: ‖e‖₂ {actual} above the spectral bound {combined} ({})",
                trajectory.expression
            );
        }
        let with_margin = combined + sampled_margin(&e, &spectrum, low, high);
        held_sampled += usize::from(sampled <= with_margin);
        held_sampled_bare += usize::from(sampled <= combined);
        margins.push(with_margin / combined - 1.0);
        // Never above the paper's bound but for the grid's slack: the parts of the combined bound
        // are at most ‖E‖∞² times the in-band upper bound plus the out-of-band upper bound.
        let inside = spectrum.in_band();
        let slack = ((inside.upper - inside.lower) / spectrum.energy).max(0.0);
        assert!(
            combined <= paper * (1.0 + slack).sqrt() * (1.0 + 1e-9),
            "case {case}: spectral {combined} above the paper's {paper} (slack {slack})"
        );
        if tightness.iter().all(|&t| t > actual / combined) {
            loosest = format!(
                "case {case}: ‖e‖₂ {actual:.3e}, in band {:.3e}, out of band {:.2e} of ‖y_d‖₂² × S {outside:.3}, \
                 W [{low:.2}, {high:.2}], T {duration:.0} s, {}",
                bound.in_band, bound.out_of_band.fraction_upper, trajectory.expression
            );
        }
        tightness.push(actual / combined);
        paper_tightness.push(actual / paper);
        ratio.push(combined / paper);
    }
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let (t_min, t_max) = (min(&tightness), max(&tightness));
    let (p_min, p_max) = (min(&paper_tightness), max(&paper_tightness));
    let (r_min, r_max) = (min(&ratio), max(&ratio));
    let t_median = median(&mut tightness);
    let p_median = median(&mut paper_tightness);
    let r_median = median(&mut ratio);
    println!(
        "spectral bound held on {held}/{cases}; tightness ‖e‖₂/bound median {t_median:.3} (min {t_min:.3}, max {t_max:.3}); \
         paper ‖e‖₂/(‖E‖∞‖y_d‖₂) median {p_median:.3} (min {p_min:.3}, max {p_max:.3}); \
         spectral/paper median {r_median:.3} (min {r_min:.3}, max {r_max:.3})"
    );
    println!("loosest: {loosest}");
    let margin_median = median(&mut margins);
    println!(
        "sampled norm √(Σe_k²Δt) at Δt = {dt} s: below the bound on {held_sampled_bare}/{cases}, \
         below bound + (2Δt/π)‖s(E − E(∞))y_h‖₂ on {held_sampled}/{cases} (margin median {:.2} % of the bound)",
        100.0 * margin_median
    );
    assert!(held * 100 >= cases * 99, "held on {held}/{cases} only");
    assert!(
        held_sampled * 100 >= cases * 99,
        "sampled: held on {held_sampled}/{cases} only"
    );
    assert!(t_median > p_median, "the spectral bound is not tighter");
    assert!(t_max <= 1.0 + 1e-9 || held < cases);
}

#[test]
fn one_long_sinusoid_gives_a_sharp_bound() {
    // E = (0.15s + 1)/(0.3s + 1) − 1 = −0.15s/(0.3s + 1): |E(j1)| = 0.15/√1.09, ‖E‖∞ = 0.5 at ∞.
    let target = TransferFunction::new(&[1.0], &[0.3, 1.0], 0.0).unwrap();
    let source = TransferFunction::new(&[1.0], &[0.15, 1.0], 0.0).unwrap();
    let e = ErrorSystem::new(&target, &source).unwrap();
    let dt = 0.02;
    let w0 = 1.0;
    let y = SumOfSinusoids::parse("0.2*sin(1*t)", 200.0)
        .unwrap()
        .with_onset(Onset::FROM_HOVER)
        .sample(dt)
        .unwrap();
    let spectrum = BandSpectrum::new(
        &y,
        dt,
        0.3,
        3.0,
        SpectralOptions {
            cells_per_resolution: 64,
        },
    )
    .unwrap();
    let bound = spectrum
        .spectral_bound(|w| e.magnitude(w), Some(sup_outside(&e, 0.3, 3.0)))
        .unwrap();
    let ideal = e.magnitude(w0) * bound.norm;
    let combined = bound.combined.unwrap();
    let (actual, sampled) = error_norms(&e, &y, dt);
    let with_margin = combined + sampled_margin(&e, &spectrum, 0.3, 3.0);
    println!(
        "one sinusoid: bound/(|E(jω₀)|‖y_d‖₂) = {:.4} (in band {:.4}), ‖e‖₂/bound = {:.4}, \
         sampled ‖e‖₂/bound = {:.4}, /(bound + margin) = {:.4}, out of band {:.2e}",
        combined / ideal,
        bound.in_band / ideal,
        actual / combined,
        sampled / combined,
        sampled / with_margin,
        bound.out_of_band.fraction_upper
    );
    assert!((0.98..1.02).contains(&(bound.in_band / ideal)));
    assert!((1.0..1.03).contains(&(combined / ideal)));
    assert!(actual <= combined && actual / combined > 0.97);
    assert!(sampled <= with_margin && sampled / with_margin > 0.9);
    // Without an upper value outside W there is no combined bound: the caller must refuse.
    assert!(spectrum
        .spectral_bound(|w| e.magnitude(w), None)
        .unwrap()
        .combined
        .is_none());
}
