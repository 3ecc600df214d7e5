//! Theorem 1 with an imperfect module, simulated: G_t = 1/(τ_t s + 1), G_s = 1/(τ_s s + 1) and
//! the module M = G_s⁻¹(1 + Δ), Δ = δ/(c s + 1). On the target e_t,s = (G_t M − 1) y_d; on its own
//! robot e_s,s = (G_s M − 1) y_d = Δ y_d; ‖E_t,s‖∞ = |τ_s − τ_t|/τ_t (at ω → ∞).

use proptest::prelude::*;
use shareguard::bound::residual_bound;
use shareguard_lti::{simulate, two_norm, TransferFunction};

const DT: f64 = 1e-3;

/// A smooth multisine started from rest: 1 − cos onset over 2 s, 20 s long.
fn desired(w1: f64, w2: f64, a2: f64) -> Vec<f64> {
    (0..20_000)
        .map(|k| {
            let t = k as f64 * DT;
            let onset = if t < 2.0 {
                0.5 - 0.5 * (std::f64::consts::PI * t / 2.0).cos()
            } else {
                1.0
            };
            onset * (0.25 * (w1 * t).sin() + 0.25 * a2 * (w2 * t + 0.3).sin())
        })
        .collect()
}

/// (‖e_t,s‖₂, ‖E‖∞, ‖y_d‖₂, ‖e_s,s‖₂) for y_d sampled every `dt`.
fn errors(tau_t: f64, tau_s: f64, delta: f64, c: f64, yd: &[f64], dt: f64) -> (f64, f64, f64, f64) {
    let on_target = TransferFunction::new(
        &[tau_s * c, tau_s * (1.0 + delta) + c, 1.0 + delta],
        &[tau_t * c, tau_t + c, 1.0],
        0.0,
    )
    .unwrap();
    let on_source = TransferFunction::new(&[c, 1.0 + delta], &[c, 1.0], 0.0).unwrap();
    let error = |tf: &TransferFunction| {
        let y = simulate(tf, yd, dt).unwrap();
        let e: Vec<f64> = y.iter().zip(yd).map(|(y, d)| y - d).collect();
        two_norm(&e, dt)
    };
    (
        error(&on_target),
        (tau_s - tau_t).abs() / tau_t,
        two_norm(yd, dt),
        error(&on_source),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// ‖e_t,s‖₂ ≤ ‖E‖∞‖y_d‖₂ + (1 + ‖E‖∞)‖e_s,s‖₂ for every imperfect module (0.1 % for the
    /// sampled norms).
    #[test]
    fn an_imperfect_module_stays_within_the_bound_with_its_residual(
        tau_t in 0.1..1.0f64,
        tau_s in 0.1..1.0f64,
        delta in -0.3..0.3f64,
        c in 0.05..2.0f64,
        w1 in 0.2..6.0f64,
        w2 in 0.2..6.0f64,
        a2 in -1.0..1.0f64,
    ) {
        let yd = desired(w1, w2, a2);
        let (actual, e_star, yd_norm, residual) = errors(tau_t, tau_s, delta, c, &yd, DT);
        let bound = residual_bound(&[e_star], &[yd_norm], &[residual]);
        prop_assert!(actual <= bound * 1.001 + 1e-9, "{actual} > {bound}");
    }
}

/// The residual term is needed: a near-exact pair whose module is 20 % off breaks the paper's
/// bound, while the bound with the residual holds.
#[test]
fn the_papers_bound_alone_fails_for_an_imperfect_module() {
    let yd = desired(1.0, 2.0, 0.5);
    let (actual, e_star, yd_norm, residual) = errors(0.5, 0.48, 0.2, 0.3, &yd, DT);
    assert!(
        actual > e_star * yd_norm,
        "{actual} vs {}",
        e_star * yd_norm
    );
    assert!(actual <= residual_bound(&[e_star], &[yd_norm], &[residual]));
    // And with the exact inverse (δ = 0) the residual vanishes and the paper's bound holds.
    let (actual, e_star, yd_norm, residual) = errors(0.5, 0.48, 0.0, 0.3, &yd, DT);
    assert!(residual < 1e-9 && actual <= e_star * yd_norm * 1.001);
}

/// The bound is sharp, and its factor 1 + ‖E‖∞ is needed. At ω = 200 rad/s, E ≈ 4 (τ_s = 5τ_t)
/// and Δ ≈ δ = 0.2 are nearly real and positive, so e_t,s ≈ (E + (1 + E)Δ) y_d. The bound is then
/// almost attained, and E*‖y_d‖₂ + ‖e_s,s‖₂, without the factor, is exceeded.
#[test]
fn the_residual_bound_is_attained_when_e_and_delta_align() {
    let dt = 1e-4;
    let yd: Vec<f64> = (0..50_000)
        .map(|k| {
            let t = k as f64 * dt;
            let onset = if t < 0.5 {
                0.5 - 0.5 * (2.0 * std::f64::consts::PI * t).cos()
            } else {
                1.0
            };
            onset * 0.01 * (200.0 * t).sin()
        })
        .collect();
    let (actual, e_star, yd_norm, residual) = errors(0.1, 0.5, 0.2, 0.001, &yd, dt);
    let bound = residual_bound(&[e_star], &[yd_norm], &[residual]);
    assert!(actual <= bound * 1.001, "{actual} > {bound}");
    assert!(actual >= 0.97 * bound, "{actual} ≪ {bound}");
    assert!(actual > 1.1 * (e_star * yd_norm + residual), "{actual}");
}
