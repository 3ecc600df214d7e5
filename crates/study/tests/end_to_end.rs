//! A whole study driven through its API with logs of simulated robots, against `run_algorithm1` on
//! the same robots and seeds: the same samples, so the same estimates (the paper's design; the
//! multi-frequency study is driven through the CLI in `crates/cli/tests/study.rs`).

#[path = "../src/temporary_store.rs"]
mod temporary_store;
use temporary_store::TemporaryStore;

use shareguard::certify::run_algorithm1;
use shareguard::estimator::{Estimator, EstimatorConfig};
use shareguard::robot::{LtiRobot, Robot};
use shareguard_lti::TransferFunction;
use shareguard_study::{Columns, Ingested, ReadOptions, Study};

const CONFIG: &str = r#"
target = "t"
sources = ["a", "b"]
axes = ["x"]
band = [0.1, 20.0]
amplitude = 1.0
min_amplitude = 0.1
seed = 3
design = "paper"   # one sinusoid per experiment, as `run_algorithm1` flies them

[envelope.t.x]
max_amplitude = 2.0
max_velocity = 50.0
max_acceleration = 500.0
max_duration_s = 300.0

[envelope.a.x]
max_amplitude = 2.0
max_velocity = 50.0
max_acceleration = 500.0
max_duration_s = 300.0

[envelope.b.x]
max_amplitude = 2.0
max_velocity = 50.0
max_acceleration = 500.0
max_duration_s = 300.0
"#;

fn systems() -> Vec<(&'static str, TransferFunction)> {
    vec![
        (
            "t",
            TransferFunction::new(&[1.0], &[0.3, 1.0], 0.0).unwrap(),
        ),
        (
            "a",
            TransferFunction::new(&[1.0], &[0.25, 1.0], 0.0).unwrap(),
        ),
        (
            "b",
            TransferFunction::new(&[1.0], &[1.0, 1.0], 0.02).unwrap(),
        ),
    ]
}

fn fleet() -> Vec<LtiRobot> {
    systems()
        .into_iter()
        .enumerate()
        .map(|(i, (name, g))| LtiRobot::new(name, g, 0.01, 100 + i as u64).unwrap())
        .collect()
}

fn temporary(name: &str) -> TemporaryStore {
    TemporaryStore::new(name)
}

#[test]
fn a_study_reaches_the_estimates_of_algorithm_1() {
    let path = temporary("study-e2e");
    drop(Study::create(&path, "study.toml", CONFIG).unwrap());
    let mut robots = fleet();
    let (study, rounds) = drive(&path, &mut robots);
    let status = study.status().unwrap();
    assert_eq!(status.axes[0].iterations, rounds);
    assert!(status.axes[0].finished);

    let config = EstimatorConfig {
        band: (0.1, 20.0),
        seed: 3,
        ..EstimatorConfig::default()
    };
    let mut reference_robots = fleet();
    let (target, sources) = reference_robots.split_first_mut().unwrap();
    let mut sources: Vec<&mut dyn Robot> =
        sources.iter_mut().map(|r| r as &mut dyn Robot).collect();
    let mut estimator = Estimator::new(config, 2).unwrap();
    run_algorithm1(&mut estimator, target, &mut sources, &mut |_| {}).unwrap();
    assert_eq!(estimator.iterations(), rounds);
    // The study divides each line by the logged reference's fitted line (1 to rounding), so its
    // estimates agree with the in-process run's to far below their σ, not bit for bit.
    for (study_estimate, in_process) in status.axes[0].estimates.iter().zip(estimator.estimates()) {
        let (a, b) = (study_estimate.unwrap(), in_process.unwrap());
        assert!(
            (a.e_hat - b.e_hat).abs() <= 1e-3 * b.sigma
                && (a.mean - b.mean).abs() <= 1e-3 * b.sigma,
            "{a:?} against {b:?}"
        );
    }
    assert_eq!(status.axes[0].converged, estimator.converged());
    // Certificates as `certify` makes them from the same estimates (ē = Ê* ‖y_d‖₂ per source).
    // y_d = 0.25 sin(2t) for 20 s, inside W, sampled every 0.01 s.
    let dt = 0.01;
    let y_d: Vec<f64> = (0..2000)
        .map(|k| 0.25 * (2.0 * k as f64 * dt).sin())
        .collect();
    let norm = shareguard_lti::signal::two_norm(&y_d, dt);
    let desired = [y_d.clone()];
    let none = std::collections::BTreeMap::new();
    let certificates = study.certify(&desired, dt, Some(0.3), &none).unwrap();
    // The certified bound is the tighter of the paper's and the spectral one (U = μ + 3σ
    // integrated against y_d's spectrum), the paper's alongside.
    for (n, (c, e)) in certificates
        .iter()
        .zip(&status.axes[0].estimates)
        .enumerate()
    {
        let e_hat = e.unwrap().e_hat;
        let paper = e_hat * norm;
        let spectrum = shareguard::soundness::signal_spectrum(
            "x",
            &y_d,
            dt,
            (0.1, 20.0),
            |w| estimator.upper_band(n, w).unwrap(),
            Some(&estimator.measured_support(n, None)),
        )
        .unwrap();
        let spectral = shareguard::bound::spectral_term(
            spectrum.in_band_bound,
            e_hat.max(spectrum.upper_supremum),
            spectrum.energy_outside,
            spectrum.norm,
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs();
        assert!(close(c.certified.paper_bound, paper), "{c:?}");
        assert!(close(c.bound, paper.min(spectral)), "{c:?}");
        // Where too much of y_d lies farther than the reach of every measured frequency (rule 6)
        // nothing is certified, whatever the bound.
        let mut expected = shareguard::Certificate::new(c.bound, 0.3);
        if spectrum.energy_outside > shareguard::soundness::MAX_ENERGY_OUTSIDE_BAND {
            expected.verdict = shareguard::Verdict::NotCertified;
        }
        assert_eq!(c.certificate, Some(expected));
        assert_eq!(c.axes[0].source_residual, None);
    }
    assert!(study
        .certify(&[y_d.clone(), y_d.clone()], dt, None, &none)
        .is_err());
    // A learned module's own residual on y_d: Ê*‖y_d‖₂ + (1 + Ê*)‖e_s,s‖₂ for that source only.
    let first = study.config.sources[0].clone();
    let residuals = std::collections::BTreeMap::from([(first.clone(), vec![0.05].into())]);
    let with = study.certify(&desired, dt, Some(0.3), &residuals).unwrap();
    let e_hat = status.axes[0].estimates[0].unwrap().e_hat;
    assert_eq!(with[0].bound, e_hat * norm + (1.0 + e_hat) * 0.05);
    assert_eq!(with[0].axes[0].source_residual, Some(0.05));
    assert_eq!(with[1], certificates[1]);
    let unknown = std::collections::BTreeMap::from([("t".to_string(), vec![0.05].into())]);
    let e = study
        .certify(&desired, dt, None, &unknown)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`t` is not a source"), "{e}");
    let short = std::collections::BTreeMap::from([(first, Vec::new().into())]);
    assert!(study.certify(&desired, dt, None, &short).is_err());
    // Robot seconds are what the logs span: each log here holds the plan's samples, so it spans
    // one sample period less than the robot flew.
    let target_seconds = status.robot_seconds["t"];
    let short_by = target.seconds_flown() - target_seconds;
    assert!(
        (short_by - rounds as f64 * 0.01).abs() < 1e-6,
        "{target_seconds} against {}",
        target.seconds_flown()
    );
    study.store().integrity_check().unwrap();
}

#[test]
fn bad_configurations_and_logs_are_refused_and_change_nothing() {
    let error = |text: &str| match shareguard_study::StudyConfig::parse("s.toml", text) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    };
    assert!(error(&CONFIG.replace("[envelope.b.x]", "[envelope.c.x]")).contains("envelope.b.x"));
    assert!(error(&CONFIG.replace("band = [0.1, 20.0]", "band = [2.0, 1.0]")).contains("band"));
    assert!(error(&CONFIG.replace("seed = 3", "seed = 3\nsede = 4")).starts_with("s.toml:"));
    let e = error(&CONFIG.replacen("max_duration_s = 300.0", "max_duration_s = 200.0", 1));
    assert!(
        e.contains("[envelope.t.x] does not allow the whole band"),
        "{e}"
    );
    let path = temporary("study-bad-log");
    let mut study = Study::create(&path, "study.toml", CONFIG).unwrap();
    let next = study.next().unwrap();
    let first = &next[0];
    let bad = "t,reference,output\n0,0,0\n0.01,0.1,NaN\n";
    let e = study
        .ingest(
            &first.robot,
            &first.plan_id,
            "bad.csv",
            bad,
            &Columns::default(),
            ReadOptions::default(),
        )
        .unwrap_err();
    assert!(e.to_string().starts_with("bad.csv: line 3"), "{e}");
    let e = study
        .ingest(
            "b",
            &first.plan_id,
            "bad.csv",
            bad,
            &Columns::default(),
            ReadOptions::default(),
        )
        .unwrap_err();
    assert!(e.to_string().contains("is for robot"), "{e}");
    assert_eq!(study.status().unwrap().samples, 0);
}

/// Flies every experiment the study at `path` plans until it is done, with `robots`, reopening the
/// study every round as separate commands would; every log is ingested twice (the second time a
/// no-op). Returns the study and the rounds it took.
fn drive(path: &std::path::Path, robots: &mut [LtiRobot]) -> (Study, usize) {
    let mut rounds = 0;
    loop {
        let mut study = Study::open(path).unwrap();
        let next = study.next().unwrap();
        if next.is_empty() {
            return (study, rounds);
        }
        rounds += 1;
        for experiment in next {
            let robot = robots
                .iter_mut()
                .find(|r| r.name() == experiment.robot)
                .unwrap();
            let plan = study
                .store()
                .plan(&experiment.plan_id)
                .unwrap()
                .unwrap()
                .plan;
            let reference = plan.reference();
            let output = robot.run(&reference, plan.sample_period_s).unwrap();
            let mut log = String::from("t,reference,output\n");
            for (k, (r, y)) in reference.iter().zip(&output).enumerate() {
                log.push_str(&format!("{},{r},{y}\n", k as f64 * plan.sample_period_s));
            }
            for expected in [Ingested::Stored, Ingested::AlreadyStored] {
                let outcome = study
                    .ingest(
                        &experiment.robot,
                        &experiment.plan_id,
                        "log.csv",
                        &log,
                        &Columns::default(),
                        ReadOptions::default(),
                    )
                    .unwrap();
                assert_eq!(outcome.ingested, expected);
            }
        }
    }
}

#[test]
fn sources_measured_once_serve_another_study() {
    let first = temporary("study-first");
    drop(Study::create(&first, "study.toml", CONFIG).unwrap());
    let (study, _) = drive(&first, &mut fleet());
    let expected = study.status().unwrap();

    let second = temporary("study-second");
    let mut other = Study::create(&second, "study.toml", CONFIG).unwrap();
    assert!(other.import(&first, "t").is_err());
    let imported = other.import(&first, "a").unwrap() + other.import(&first, "b").unwrap();
    assert_eq!(imported, 2 * expected.axes[0].iterations);
    assert_eq!(other.import(&first, "a").unwrap(), 0);
    // The same target again: only it flies, and the study ends where the first did.
    let mut robots = fleet();
    let (study, _) = drive(&second, &mut robots);
    let status = study.status().unwrap();
    assert_eq!(status.axes[0].estimates, expected.axes[0].estimates);
    assert_eq!(status.axes[0].iterations, expected.axes[0].iterations);
    assert_eq!(robots[1].seconds_flown() + robots[2].seconds_flown(), 0.0);
    assert_eq!(status.robot_seconds["t"], expected.robot_seconds["t"]);
    assert_eq!(status.imported, imported);

    // One source imported, the other not: at the imported frequencies the target and `b` fly,
    // `a` does not, and the study still ends where the first did.
    let third = temporary("study-third");
    let mut partial = Study::create(&third, "study.toml", CONFIG).unwrap();
    let from_a = partial.import(&first, "a").unwrap();
    assert_eq!(from_a, expected.axes[0].iterations);
    let mut robots = fleet();
    let (study, _) = drive(&third, &mut robots);
    let status = study.status().unwrap();
    assert_eq!(robots[1].seconds_flown(), 0.0, "`a` flew although imported");
    assert!(robots[2].seconds_flown() > 0.0);
    assert_eq!(status.axes[0].iterations, expected.axes[0].iterations);
    assert_eq!(status.imported, from_a);
    for (got, want) in status.axes[0]
        .estimates
        .iter()
        .zip(&expected.axes[0].estimates)
    {
        let (got, want) = (got.unwrap(), want.unwrap());
        assert!(
            (got.e_hat - want.e_hat).abs() <= 1e-3 * want.sigma,
            "{got:?} against {want:?}"
        );
    }
}
