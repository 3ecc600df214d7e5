//! The spectral bound against the paper's ‖E‖∞‖y_d‖₂ and the exact-inverse error, on one pair
//! (G_t = 1/(0.3s + 1), G_s = 1/(0.15s + 1): E = −0.15s/(0.3s + 1), ‖E‖∞ = 0.5 at ω → ∞),
//! W = [0, 2] rad/s, trajectories started from hover, for several durations; then the time the
//! spectrum takes at the work caps.
//!
//! cargo run --release -p shareguard --example spectral_tightness

use std::time::Instant;

use shareguard::spectral::{BandSpectrum, SpectralOptions};
use shareguard::trajectory::{Onset, SumOfSinusoids};
use shareguard_lti::{two_norm, ErrorSystem, FrequencyResponse, TransferFunction};

fn main() {
    let target = TransferFunction::new(&[1.0], &[0.3, 1.0], 0.0).unwrap();
    let source = TransferFunction::new(&[1.0], &[0.15, 1.0], 0.0).unwrap();
    let e = ErrorSystem::new(&target, &source).unwrap();
    let (low, high, dt) = (0.0, 2.0, 0.01);
    // |E| increases with ω, so its sup outside [0, 2] is the limit at ∞.
    let outside = 0.5;
    println!(
        "| trajectory | T s | out of band | ‖e‖₂ | spectral | paper | ‖e‖/spectral | ‖e‖/paper |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for expression in [
        "0.25*sin(1*t)",
        "0.25*sin(0.3*t) + 0.1*cos(1.5*t)",
        "0.2*sin(0.1*t) + 0.05*sin(1.9*t)",
    ] {
        for duration in [30.0, 120.0, 600.0] {
            let y = SumOfSinusoids::parse(expression, duration)
                .unwrap()
                .with_onset(Onset::FROM_HOVER)
                .sample(dt)
                .unwrap();
            let fine: Vec<f64> = y.iter().flat_map(|&v| [v; 16]).collect();
            let actual = two_norm(&e.simulate_error(&fine, dt / 16.0).unwrap(), dt / 16.0);
            let spectrum =
                BandSpectrum::new(&y, dt, low, high, SpectralOptions::default()).unwrap();
            let bound = spectrum
                .spectral_bound(|w| e.magnitude(w), Some(outside))
                .unwrap();
            let combined = bound.combined.unwrap();
            let paper = 0.5 * bound.norm;
            println!(
                "| {expression} | {duration} | {:.2e} | {actual:.4} | {combined:.4} | {paper:.4} | {:.3} | {:.3} |",
                bound.out_of_band.fraction_upper,
                actual / combined,
                actual / paper
            );
        }
    }
    for (samples, band) in [(70_000, 2.0), (2_000_000, 2.0), (2_000_000, 3000.0)] {
        let y: Vec<f64> = (0..samples).map(|k| (k as f64 * 1e-3).sin()).collect();
        let start = Instant::now();
        let spectrum = BandSpectrum::new(&y, 1e-3, 0.0, band, SpectralOptions::default()).unwrap();
        let outside = spectrum.energy_outside();
        println!(
            "{samples} samples, W = [0, {band}]: {} cells in {:.2} s (out of band {:.3e})",
            spectrum.cell_energies.len(),
            start.elapsed().as_secs_f64(),
            outside.fraction_upper
        );
    }
}
