//! The three synthetic fleets of the accuracy checks (N = 5 sources each), shared by
//! `tests/accuracy.rs` and `examples/accuracy.rs`.

use shareguard::estimator::{Design, EstimatorConfig};
use shareguard::experiment::DurationPolicy;
use shareguard::robot::LtiRobot;
use shareguard_lti::TransferFunction;

/// The measurement noise of every fleet robot's output (std, at excitation amplitude 1).
pub const NOISE_STD: f64 = 0.01;

/// The estimator of one run: `design`, `seed`, references and logs sampled at 5 ms, every other
/// setting the default (W = [0.1, 20] rad/s).
pub fn config(design: Design, seed: u64) -> EstimatorConfig {
    EstimatorConfig {
        duration: DurationPolicy {
            sample_period_s: 0.005,
            ..DurationPolicy::default()
        },
        seed,
        design,
        ..EstimatorConfig::default()
    }
}

/// A fleet's robots for one run: the target seeded 100·`seed`, source i 100·`seed` + 1 + i.
pub fn robots(
    target: &TransferFunction,
    sources: &[TransferFunction],
    seed: u64,
) -> (LtiRobot, Vec<LtiRobot>) {
    let robot = |name: &str, system: &TransferFunction, offset: u64| {
        LtiRobot::new(name, system.clone(), NOISE_STD, seed * 100 + offset).unwrap()
    };
    let sources = sources
        .iter()
        .zip(1..)
        .map(|(s, offset)| robot("s", s, offset))
        .collect();
    (robot("t", target, 0), sources)
}

fn first_order(tau: f64) -> TransferFunction {
    TransferFunction::new(&[1.0], &[tau, 1.0], 0.0).unwrap()
}

fn second_order(omega: f64, zeta: f64, delay: f64) -> TransferFunction {
    TransferFunction::new(
        &[omega * omega],
        &[1.0, 2.0 * zeta * omega, omega * omega],
        delay,
    )
    .unwrap()
}

pub fn fleets() -> Vec<(&'static str, TransferFunction, Vec<TransferFunction>)> {
    vec![
        (
            "first order",
            first_order(0.3),
            [0.2, 0.25, 0.4, 0.6, 1.0].map(first_order).to_vec(),
        ),
        (
            "second order with delay",
            second_order(4.0, 0.6, 0.02),
            vec![
                second_order(5.0, 0.7, 0.0),
                second_order(3.0, 0.5, 0.05),
                second_order(4.0, 0.3, 0.01),
                second_order(6.0, 0.9, 0.03),
                second_order(2.5, 0.7, 0.08),
            ],
        ),
        (
            "quadrotor-like",
            second_order(4.0, 0.3, 0.02),
            vec![
                second_order(4.2, 0.3, 0.02),
                second_order(4.0, 0.3, 0.0),
                second_order(2.0, 0.8, 0.1),
                second_order(2.0, 0.8, 0.0),
                second_order(2.2, 0.7, 0.08),
            ],
        ),
    ]
}
