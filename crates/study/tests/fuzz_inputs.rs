//! Fuzzing the study crate's inputs in-process: flight logs (`FlightLog::parse` + `fit`,
//! `tracking_errors`), study configurations (`StudyConfig::parse`, then a study created from an
//! accepted one planned and replayed) and study stores opened from random or damaged bytes
//! (`Study::open`). The contract: a value or a typed error, never a panic, work within the
//! documented limits, and a refused store file left byte for byte as it was. Seeded
//! (deterministic) and bounded: `SHAREGUARD_FUZZ_CASES` cases per test (defaults below); each case
//! runs under a generous wall-clock guard that only detects hangs.

#[path = "../../cli/tests/fuzz_corpus/in_process.rs"]
mod in_process;
#[path = "../../cli/tests/fuzz_corpus/mutate.rs"]
mod mutate;

#[path = "../src/temporary_store.rs"]
mod temporary_store;
use temporary_store::TemporaryStore;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use shareguard::experiment::{DurationPolicy, ExperimentPlan};
use shareguard::limits::MAX_SIGNAL_SAMPLES;
use shareguard_study::{tracking_errors, Columns, FlightLog, Study, StudyConfig};

use in_process::{cases, within};
use mutate::{mutated, Op, OP_KINDS};

/// The README's study (target t, source s1, axis x, band [0.3, 3]).
const CONFIG: &str = include_str!("../../../examples/study.toml");

/// Every optional table written out, two sources and two axes.
const FULL_CONFIG: &str = include_str!("../../../examples/study_full.toml");

fn config(seed: u64, default_cases: u32) -> Config {
    Config {
        cases: cases(default_cases),
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 500,
        ..Config::default()
    }
}

fn ops() -> impl Strategy<Value = Vec<Op>> {
    prop::collection::vec(
        (0..OP_KINDS, any::<u64>(), any::<u64>()).prop_map(|(k, a, b)| Op::from_parts(k, a, b)),
        1..5,
    )
}

/// A short input for messages: its length and its head.
fn show(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes);
    let head: String = text.chars().take(300).collect();
    format!("{} bytes: {head:?}", bytes.len())
}

/// The plan the logs are flown for: ω = 2 rad/s, 0.25 m, at 0.02 s (a short log).
fn plan() -> ExperimentPlan {
    DurationPolicy {
        sample_period_s: 0.02,
        ..DurationPolicy::default()
    }
    .plan(2.0, 0.25)
}

/// A valid log of `plan` on G = 0.8 e^{−0.3j}, with the default columns and an extra one.
fn study_log(plan: &ExperimentPlan) -> String {
    let mut text = String::from("t,reference,output,extra\n");
    let dt = plan.sample_period_s;
    let n = (plan.duration_s() / dt).ceil() as usize + 1;
    for k in 0..n {
        let t = k as f64 * dt;
        let r = plan.amplitude * (plan.omega_rad_s * t).sin();
        let y = 0.8 * plan.amplitude * (plan.omega_rad_s * t - 0.3).sin();
        text.push_str(&format!("{t},{r},{y},0\n"));
    }
    text
}

/// A valid log as `shareguard fly --out` writes it: `t` and y_d, y_r, y_a per axis.
fn fly_log() -> String {
    let mut text = String::from("t,x_d,x_r,x_a,y_d,y_r,y_a,z_d,z_r,z_a\n");
    for k in 0..400 {
        let t = k as f64 * 0.05;
        let d = [0.25 * (1.1 * t).sin(), 0.0, 0.1 * (0.5 * t).sin()];
        text.push_str(&format!("{t}"));
        for v in d {
            text.push_str(&format!(",{v},{v},{}", 0.9 * v));
        }
        text.push('\n');
    }
    text
}

proptest! {
    #![proptest_config(config(21, 256))]

    /// A mutated log is parsed and fitted against its plan or refused with a `LogError`; an
    /// accepted fit is finite.
    #[test]
    fn flight_logs_fit_or_are_refused(ops in ops(), rename in any::<bool>()) {
        let p = plan();
        let bytes = mutated(study_log(&p).as_bytes(), &ops);
        let shown = show(&bytes);
        within(shown.clone(), move || {
            let text = String::from_utf8_lossy(&bytes);
            let columns = if rename {
                Columns { time: "t".into(), reference: "output".into(), output: "reference".into() }
            } else {
                Columns::default()
            };
            let Ok(log) = FlightLog::parse(&text, &columns) else { return };
            if let Ok((sample, report)) = log.fit(&p) {
                assert!(
                    sample.response.iter().all(|v| v.is_finite())
                        && sample.standard_error.is_finite()
                        && sample.harmonic_ratio.is_finite()
                        && report.offset_s.is_finite(),
                    "{shown}: {sample:?}"
                );
            }
        });
    }

    /// `tracking_errors` on a mutated `fly` log: finite norms or a `LogError`.
    #[test]
    fn tracking_errors_are_finite_or_refused(ops in ops(), axes in 1usize..4) {
        let bytes = mutated(fly_log().as_bytes(), &ops);
        let shown = show(&bytes);
        within(shown.clone(), move || {
            let text = String::from_utf8_lossy(&bytes);
            let axes: Vec<String> = ["x", "y", "z"][..axes].iter().map(|a| a.to_string()).collect();
            if let Ok((errors, norms)) = tracking_errors(&text, &axes) {
                assert_eq!((errors.len(), norms.len()), (axes.len(), axes.len()));
                assert!(
                    errors.iter().chain(&norms).all(|v| v.is_finite() && *v >= 0.0),
                    "{shown}: {errors:?} {norms:?}"
                );
            }
        });
    }

    /// A mutated configuration parses or is refused; `StudyConfig::parse` is the study's only
    /// gate, so what it accepts must give a study that can plan and replay within the limits.
    #[test]
    fn study_configs_parse_or_are_refused(ops in ops(), full in any::<bool>()) {
        let seed = if full { FULL_CONFIG } else { CONFIG };
        let bytes = mutated(seed.as_bytes(), &ops);
        let shown = show(&bytes);
        within(shown.clone(), move || {
            let text = String::from_utf8_lossy(&bytes);
            let _ = StudyConfig::parse("study.toml", &text);
        });
    }
}

proptest! {
    #![proptest_config(config(22, 64))]

    /// An accepted configuration gives a study whose plans are flyable within the signal limits
    /// and whose status replays without error or panic.
    #[test]
    fn accepted_configs_give_bounded_studies(ops in ops(), full in any::<bool>()) {
        let seed = if full { FULL_CONFIG } else { CONFIG };
        let bytes = mutated(seed.as_bytes(), &ops);
        let shown = show(&bytes);
        within(shown.clone(), move || {
            let text = String::from_utf8_lossy(&bytes).into_owned();
            if StudyConfig::parse("study.toml", &text).is_err() {
                return;
            }
            let path = TemporaryStore::new("config");
            let outcome = std::panic::catch_unwind(|| {
                let study = Study::create(&path, "study.toml", &text).expect("an accepted config");
                if let Ok(next) = study.next() {
                    for e in &next {
                        let samples = (e.duration_s / e.sample_period_s).ceil();
                        assert!(
                            samples.is_finite() && samples <= MAX_SIGNAL_SAMPLES as f64,
                            "{shown}: plan {} has {samples} samples", e.plan_id
                        );
                    }
                }
                let _ = study.status();
            });
            path.remove();
            if let Err(panic) = outcome {
                std::panic::resume_unwind(panic);
            }
        });
    }
}

/// The bytes of a real store: the README's study after one `next` (plans stored), closed.
fn real_store() -> Vec<u8> {
    let path = TemporaryStore::new("real");
    {
        let study = Study::create(&path, "study.toml", CONFIG).unwrap();
        study.next().unwrap();
    }
    let bytes = std::fs::read(&path).unwrap();
    path.remove();
    bytes
}

/// How a store file is damaged: random bytes (optionally behind SQLite's magic header), a real
/// store cut short, or a real store with bytes flipped and spliced.
#[derive(Clone, Debug)]
enum Damage {
    Random { len: usize, magic: bool, seed: u64 },
    Truncated { at: usize },
    Mutated { ops: Vec<Op> },
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (
            prop_oneof![0usize..16, 0usize..9000],
            any::<bool>(),
            any::<u64>()
        )
            .prop_map(|(len, magic, seed)| Damage::Random { len, magic, seed }),
        prop_oneof![0usize..200, any::<usize>()].prop_map(|at| Damage::Truncated { at }),
        prop::collection::vec(
            (0..5u64, any::<u64>(), any::<u64>()).prop_map(|(k, a, b)| Op::from_parts(k, a, b)),
            1..6,
        )
        .prop_map(|ops| Damage::Mutated { ops }),
    ]
}

fn damaged(real: &[u8], damage: &Damage) -> Vec<u8> {
    match damage {
        Damage::Random { len, magic, seed } => {
            let mut rng = mutate::Rng(*seed);
            let mut bytes: Vec<u8> = (0..*len).map(|_| rng.next() as u8).collect();
            if *magic {
                let head = b"SQLite format 3\0";
                let n = head.len().min(bytes.len());
                bytes[..n].copy_from_slice(&head[..n]);
            }
            bytes
        }
        Damage::Truncated { at } => real[..at % (real.len() + 1)].to_vec(),
        Damage::Mutated { ops } => mutated(real, ops),
    }
}

/// `Study::open` on a damaged file: a study or a typed error, and a refused file is left exactly
/// as it was (no tables created, no journal mode switched).
#[test]
fn damaged_stores_open_or_are_refused_untouched() {
    let real = std::sync::Arc::new(real_store());
    let mut runner = proptest::test_runner::TestRunner::new(config(23, 128));
    runner
        .run(&damage(), |damage| {
            let real = real.clone();
            let shown = format!("{damage:?}");
            within(shown.clone(), move || {
                let bytes = damaged(&real, &damage);
                let path = TemporaryStore::new("damaged");
                std::fs::write(&path, &bytes).unwrap();
                let outcome = std::panic::catch_unwind(|| match Study::open(&path) {
                    Ok(study) => {
                        let _ = study.status();
                        None
                    }
                    Err(error) => Some(error.to_string()),
                });
                let after = std::fs::read(&path).unwrap_or_default();
                path.remove();
                match outcome {
                    Err(panic) => std::panic::resume_unwind(panic),
                    Ok(Some(error)) => assert!(
                        after == bytes,
                        "{shown}: refused ({error}) but the file changed: {} → {} bytes",
                        bytes.len(),
                        after.len()
                    ),
                    Ok(None) => {}
                }
            });
            Ok(())
        })
        .unwrap();
}
