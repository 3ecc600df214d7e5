//! Random stable minimum-phase systems for the bound tests (seeded by the caller's generator).
#![allow(dead_code)]

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use shareguard_lti::TransferFunction;

/// 1/(τs + 1), τ ∈ [0.05, 0.8) s.
pub fn first_order(rng: &mut ChaCha8Rng) -> TransferFunction {
    let tau: f64 = rng.random_range(0.05..0.8);
    TransferFunction::new(&[1.0], &[tau, 1.0], 0.0).unwrap()
}

/// ω_n²(z s + 1)/(s² + 2ζω_n s + ω_n²), ω_n ∈ [1.5, 15) rad/s, ζ ∈ [0.3, 1), z ∈ [0, 0.3) s:
/// stable, minimum phase.
pub fn second_order(rng: &mut ChaCha8Rng) -> TransferFunction {
    let wn: f64 = rng.random_range(1.5..15.0);
    let zeta: f64 = rng.random_range(0.3..1.0);
    let zero: f64 = rng.random_range(0.0..0.3);
    TransferFunction::new(
        &[zero * wn * wn, wn * wn],
        &[1.0, 2.0 * zeta * wn, wn * wn],
        0.0,
    )
    .unwrap()
}
