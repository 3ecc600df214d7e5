//! Fuzzing the trajectory parser in-process: mutated valid expressions, sampled at random
//! durations and periods. The contract: `parse` and `sample` return a value or a typed error,
//! never panic, never ask for more than the documented limits, and a sampled trajectory holds only
//! finite numbers. Seeded (deterministic) and bounded: `SHAREGUARD_FUZZ_CASES` cases per test
//! (default 1000); each case runs under a generous wall-clock guard that only detects hangs.

#[path = "../../cli/tests/fuzz_corpus/in_process.rs"]
mod in_process;
#[path = "../../cli/tests/fuzz_corpus/mutate.rs"]
mod mutate;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use shareguard::limits::{checked_sample_count, MAX_SIGNAL_SAMPLES, MAX_TRAJECTORY_EVALUATIONS};
use shareguard::{SumOfSinusoids, TrajectoryError};

use in_process::{cases, within};
use mutate::{mutated, Op, OP_KINDS};

/// Valid expressions in the style of the README, the examples and the paper's trajectories.
const SEEDS: &[&str] = &[
    "0.25*sin(1.087*t)",
    "0.25*sin(4*t) + 0.1*sin(7*t)",
    "0.25*sin(1.957*t) + 0.1*sin(3*t)",
    "0.1*cos(2*t + 0.3) - 0.05*sin(0.5*t - 1.2)",
    "sin(t)",
    "-0.2*cos(t) + 0.3",
    "1e-2 * sin(2.5E+0 * t) + 2*cos(t-0.1)",
];

/// Durations and sample periods drawn by index: ordinary values and the edges.
const TIMES: &[f64] = &[
    10.0,
    20.0,
    1.0,
    0.5,
    0.01,
    0.001,
    1e-6,
    1e-9,
    1e-12,
    5e-324,
    0.0,
    -0.0,
    -1.0,
    3600.0,
    3600.000001,
    1e5,
    1e6,
    1e9,
    1e308,
    f64::MAX,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
];

fn config(seed: u64) -> Config {
    Config {
        cases: cases(1000),
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    }
}

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(
        (0..OP_KINDS, any::<u64>(), any::<u64>()).prop_map(|(k, a, b)| Op::from_parts(k, a, b)),
        1..5,
    )
}

fn time() -> impl Strategy<Value = f64> {
    prop_oneof![
        (0..TIMES.len()).prop_map(|i| TIMES[i]),
        (-7.0f64..7.0).prop_map(|e| 10f64.powf(e)),
    ]
}

/// The mutated expression (lossy UTF-8, as a TOML string or a flag would hand it over).
fn expression(seed: usize, ops: &[Op]) -> String {
    String::from_utf8_lossy(&mutated(SEEDS[seed].as_bytes(), ops)).into_owned()
}

proptest! {
    #![proptest_config(config(11))]

    /// Parsing and sampling as a front end does after checking the request against the limits.
    #[test]
    fn parse_then_sample_within_limits(
        seed in 0..SEEDS.len(), ops in ops(), duration in time(), dt in time()
    ) {
        let text = expression(seed, &ops);
        let shown = format!("{text:?}, duration {duration}, dt {dt}");
        within(shown.clone(), move || {
            let Ok(y) = SumOfSinusoids::parse(&text, duration) else { return };
            let Ok(count) = checked_sample_count(duration, dt) else { return };
            if count.saturating_mul(y.terms.len()) > MAX_TRAJECTORY_EVALUATIONS {
                return;
            }
            // A typed refusal (period, duration or a cap on the work) is within the contract.
            if let Ok(samples) = y.sample(dt) {
                assert!(samples.len() <= count, "{shown}: {} samples", samples.len());
            }
        });
    }

    /// A parsed trajectory's values are finite (or parsing refuses it): no inf/NaN reaches a
    /// norm or a report.
    #[test]
    fn a_parsed_trajectory_is_finite(seed in 0..SEEDS.len(), ops in ops()) {
        let text = expression(seed, &ops);
        let shown = format!("{text:?}");
        within(shown.clone(), move || {
            let Ok(y) = SumOfSinusoids::parse(&text, 10.0) else { return };
            let samples = y.sample(0.01).expect("a 10 s trajectory at 0.01 s");
            assert!(samples.iter().all(|v| v.is_finite()), "{shown}: non-finite samples");
        });
    }

    /// `sample` itself bounds its work: whatever duration and period reach it, it refuses rather
    /// than allocating beyond the signal limit.
    #[test]
    fn sample_bounds_its_own_work(seed in 0..SEEDS.len(), duration in time(), dt in time()) {
        let shown = format!("{:?}, duration {duration}, dt {dt}", SEEDS[seed]);
        within(shown.clone(), move || {
            let Ok(y) = SumOfSinusoids::parse(SEEDS[seed], duration) else { return };
            if let Ok(samples) = y.sample(dt) {
                assert!(samples.len() <= MAX_SIGNAL_SAMPLES, "{shown}: {} samples", samples.len());
            }
        });
    }
}

/// The errors carry the 1-based column of the fault, which lies inside the expression (or just
/// past its end).
#[test]
fn syntax_errors_point_into_the_expression() {
    let mut runner = proptest::test_runner::TestRunner::new(config(12));
    runner
        .run(&(0..SEEDS.len(), ops()), |(seed, ops)| {
            let text = expression(seed, &ops);
            if let Err(TrajectoryError::Syntax { position, .. }) =
                SumOfSinusoids::parse(&text, 10.0)
            {
                let chars = text.chars().count();
                prop_assert!(
                    position >= 1 && position <= chars + 1,
                    "{text:?}: column {position} of {chars}"
                );
            }
            Ok(())
        })
        .unwrap();
}
