//! Rule 7 of `soundness`: a sinusoid fit that a transient the settle time did not outlast biases.
//! A lightly damped target (ζ = 0.05 at 3 rad/s) excited at its resonance 5 s after a standing
//! start reads tens of standard errors low; its earlier windows see it, the one-mode correction
//! recovers |E| on the resonance's line, and the bias is too large to count the sample at its
//! corrected value. The same fit after a settle that outlasts the ring-down sees nothing.

use shareguard::experiment::{
    fit_response, pair_objective_without_transient, pair_transient_gross, DurationPolicy,
    FrequencyResponseSample,
};
use shareguard::robot::{LtiRobot, Robot};
use shareguard_lti::{FrequencyResponse, TransferFunction};

const OMEGA: f64 = 3.06;

fn resonant() -> TransferFunction {
    TransferFunction::new(&[9.0], &[1.0, 0.3, 9.0], 0.0).unwrap()
}

fn source() -> TransferFunction {
    TransferFunction::new(&[1.0], &[0.1, 1.0], 0.0).unwrap()
}

/// The fit of `system` at [`OMEGA`] after `settle_s`, noise 0.01 at amplitude 1 (seeded).
fn fitted(system: TransferFunction, settle_s: f64, seed: u64) -> FrequencyResponseSample {
    let policy = DurationPolicy {
        min_settle_s: settle_s,
        ..DurationPolicy::default()
    };
    let plan = policy.plan(OMEGA, 1.0);
    let mut robot = LtiRobot::new("r", system, 0.01, seed).unwrap();
    let output = robot.run(&plan.reference(), plan.sample_period_s).unwrap();
    fit_response(&plan, &output).unwrap()
}

/// |E(jω)| = |G_s⁻¹G_t − 1| of the models.
fn true_error() -> f64 {
    let (t, s) = (resonant(), source());
    (t.frequency_response(OMEGA) / s.frequency_response(OMEGA) - 1.0).norm()
}

#[test]
fn a_resonance_fitted_before_its_ring_down_decayed_is_too_biased_to_certify() {
    let (target, source) = (fitted(resonant(), 5.0, 1), fitted(source(), 5.0, 2));
    let read = (target.response() / source.response() - 1.0).norm();
    let truth = true_error();
    assert!(read < 0.8 * truth, "read {read} against {truth}");
    let corrected = pair_objective_without_transient(&target, &source).unwrap();
    assert!(
        (corrected / truth - 1.0).abs() < 0.05,
        "corrected {corrected} against {truth}"
    );
    assert!(pair_transient_gross(&target, &source));
}

#[test]
fn the_same_fit_after_the_ring_down_sees_no_transient() {
    let (target, source) = (fitted(resonant(), 60.0, 1), fitted(source(), 60.0, 2));
    let read = (target.response() / source.response() - 1.0).norm();
    let truth = true_error();
    assert!(
        (read / truth - 1.0).abs() < 0.02,
        "read {read} against {truth}"
    );
    assert!(!pair_transient_gross(&target, &source));
    let corrected = pair_objective_without_transient(&target, &source);
    assert!(
        corrected.is_none_or(|c| (c / truth - 1.0).abs() < 0.02),
        "{corrected:?} against {truth}"
    );
}
