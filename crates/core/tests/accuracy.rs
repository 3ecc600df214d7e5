//! A small, CI-sized version of the accuracy study (`examples/accuracy.rs` runs 20 seeds): two
//! seeds on each of the three synthetic fleets, every Ê* of the paper's design within
//! [0.97, 1.15] of the true band supremum of |E| (exact delays), every Ê* of the multi-frequency
//! design within [0.99, 1.15], and the multi-frequency design's target seconds, summed over the
//! runs, at most a quarter of the paper design's.

mod common;

use common::fleets::{config, fleets, robots};
use shareguard::certify::run_design;
use shareguard::estimator::{Design, Estimator};
use shareguard::robot::Robot;
use shareguard_lti::{ErrorSystem, TransferFunction};

/// One run of `design` on a fleet (noise 0.01, robot seeds from `seed`): every source's Ê*/truth
/// and the target's seconds flown.
fn run(
    design: Design,
    target: &TransferFunction,
    sources: &[TransferFunction],
    seed: u64,
) -> (Vec<f64>, f64) {
    let config = config(design, seed);
    let (low, high) = config.band;
    let (mut t, mut robots) = robots(target, sources, seed);
    let mut refs: Vec<&mut dyn Robot> = robots.iter_mut().map(|r| r as &mut dyn Robot).collect();
    let mut estimator = Estimator::new(config, sources.len()).unwrap();
    run_design(&mut estimator, &mut t, &mut refs, &mut |_| {}).unwrap();
    assert!(estimator.converged());
    let ratios = sources
        .iter()
        .zip(estimator.estimates())
        .map(|(source, estimate)| {
            let truth = ErrorSystem::new(target, source)
                .unwrap()
                .band_supremum(low, high)
                .unwrap()
                .value;
            estimate.unwrap().e_hat / truth
        })
        .collect();
    (ratios, t.seconds_flown())
}

#[test]
fn estimates_bracket_the_band_supremum() {
    let (mut paper_total, mut multisine_total) = (0.0, 0.0);
    for (name, target, sources) in fleets() {
        for seed in [3, 11] {
            let (paper, paper_seconds) = run(Design::Paper, &target, &sources, seed);
            for ratio in paper {
                assert!(
                    (0.97..=1.15).contains(&ratio),
                    "{name}, seed {seed}: Ê*/truth = {ratio}"
                );
            }
            let (multisine, seconds) = run(Design::Multisine, &target, &sources, seed);
            for ratio in multisine {
                assert!(
                    (0.99..=1.15).contains(&ratio),
                    "{name}, seed {seed}, multi-frequency: Ê*/truth = {ratio}"
                );
            }
            paper_total += paper_seconds;
            multisine_total += seconds;
        }
    }
    assert!(
        multisine_total <= paper_total / 4.0,
        "{multisine_total} s against the paper design's {paper_total} s"
    );
}
