//! A small, CI-sized version of the accuracy study (`examples/accuracy.rs` runs 20 seeds): two
//! seeds on each of the three synthetic fleets, every Ê* within [0.97, 1.15] of the true band
//! supremum of |E| (exact delays).

mod common;

use common::fleets::fleets;
use shareguard::certify::run_algorithm1;
use shareguard::estimator::{Estimator, EstimatorConfig};
use shareguard::experiment::DurationPolicy;
use shareguard::robot::{LtiRobot, Robot};
use shareguard_lti::ErrorSystem;

#[test]
fn estimates_bracket_the_band_supremum() {
    for (name, target, sources) in fleets() {
        for seed in [3, 11] {
            let config = EstimatorConfig {
                duration: DurationPolicy {
                    sample_period_s: 0.005,
                    ..DurationPolicy::default()
                },
                seed,
                ..EstimatorConfig::default()
            };
            let (low, high) = config.band;
            let mut t = LtiRobot::new("t", target.clone(), 0.01, seed * 100).unwrap();
            let mut robots: Vec<LtiRobot> = sources
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    LtiRobot::new("s", s.clone(), 0.01, seed * 100 + 1 + i as u64).unwrap()
                })
                .collect();
            let mut refs: Vec<&mut dyn Robot> =
                robots.iter_mut().map(|r| r as &mut dyn Robot).collect();
            let mut estimator = Estimator::new(config, sources.len()).unwrap();
            run_algorithm1(&mut estimator, &mut t, &mut refs, &mut |_| {}).unwrap();
            for (source, estimate) in sources.iter().zip(estimator.estimates()) {
                let truth = ErrorSystem::new(&target, source)
                    .unwrap()
                    .band_supremum(low, high)
                    .unwrap()
                    .value;
                let ratio = estimate.unwrap().e_hat / truth;
                assert!(
                    (0.97..=1.15).contains(&ratio),
                    "{name}, seed {seed}: Ê*/truth = {ratio}"
                );
            }
        }
    }
}
