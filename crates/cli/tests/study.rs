//! `shareguard study` end to end: a whole study driven through the CLI with logs written by
//! `shareguard fly`, checked against Algorithm 1 run in-process on the same flights.

mod common;

use common::{new_study, shareguard, temp_dir};

use serde_json::Value;
use shareguard::estimator::{Estimator, EstimatorConfig, Observation};
use shareguard::experiment::{fit_response, ExperimentPlan};
use shareguard::trajectory::Onset;
use shareguard_quadrotor::{fleet, Axis, Quadrotor, Reference3};

/// The README's study.
const CONFIG: &str = include_str!("../../../examples/study.toml");

fn json_of(args: &[&str]) -> Value {
    common::json_of(shareguard().args(args))
}

/// A directory with `study.toml` (`config`) and a new study `study.db` made from it.
#[test]
fn a_study_of_fly_logs_reaches_algorithm_1_on_the_same_flights() {
    let (dir, db) = new_study("study", CONFIG);
    let db_arg = db.to_str().unwrap();
    let mut flown: Vec<(u64, String, ExperimentPlan)> = Vec::new();
    loop {
        let next = json_of(&["study", "next", db_arg, "--json"]);
        let experiments = next["experiments"].as_array().unwrap().clone();
        if experiments.is_empty() {
            assert_eq!(next["done"], true);
            break;
        }
        for e in experiments {
            let robot = e["robot"].as_str().unwrap().to_string();
            let iteration = e["iteration"].as_u64().unwrap();
            let plan = ExperimentPlan {
                omega_rad_s: e["omega_rad_s"].as_f64().unwrap(),
                amplitude: e["amplitude"].as_f64().unwrap(),
                settle_s: e["settle_s"].as_f64().unwrap(),
                periods: e["periods"].as_f64().unwrap(),
                sample_period_s: e["sample_period_s"].as_f64().unwrap(),
            };
            let log = dir.join(format!("{}.csv", e["plan_id"].as_str().unwrap()));
            let trajectory = format!("x={}*sin({}*t)", plan.amplitude, plan.omega_rad_s);
            let duration = format!("{}", plan.sample_count() as f64 * plan.sample_period_s);
            let seed = common::seed_of(iteration, &robot).to_string();
            shareguard()
                .args([
                    "fly",
                    &robot,
                    "--trajectory",
                    &trajectory,
                    "--duration",
                    &duration,
                    "--hold",
                    "0",
                    "--ramp",
                    "0",
                ])
                .args(["--seed", &seed, "--out", log.to_str().unwrap()])
                .assert()
                .success();
            let ingest = |extra: &[&str]| {
                shareguard()
                    .args(["study", "ingest", db_arg, "--robot", &robot])
                    .args([
                        "--plan",
                        e["plan_id"].as_str().unwrap(),
                        log.to_str().unwrap(),
                    ])
                    .args(["--reference-column", "x_r", "--output-column", "x_a"])
                    .args(extra)
                    .output()
                    .unwrap()
            };
            let first = ingest(&["--json"]);
            assert!(
                first.status.success(),
                "{}",
                String::from_utf8_lossy(&first.stderr)
            );
            let stored: Value = serde_json::from_slice(&first.stdout).unwrap();
            assert_eq!(stored["stored"], true);
            // Idempotent: the same log again changes nothing.
            let again: Value = serde_json::from_slice(&ingest(&["--json"]).stdout).unwrap();
            assert_eq!(again["stored"], false);
            flown.push((iteration, robot, plan));
        }
    }
    let status = json_of(&["study", "status", db_arg, "--json"]);
    let axis = &status["axes"][0];

    // Algorithm 1 in-process on the same flights (same robots, seeds and references).
    let mut estimator = Estimator::new(
        EstimatorConfig {
            band: (0.3, 3.0),
            amplitude: 0.25,
            seed: 5,
            ..EstimatorConfig::default()
        },
        1,
    )
    .unwrap();
    let fly = |robot: &str, iteration: u64, plan: &ExperimentPlan| {
        let spec = fleet::robot(robot).unwrap();
        let reference = Reference3::single_axis(Axis::X, plan.reference(), 0.01, [0.0; 3]);
        let flight = Quadrotor::new(spec, common::seed_of(iteration, robot))
            .unwrap()
            .fly(&reference)
            .unwrap();
        fit_response(plan, &flight.output[0]).unwrap()
    };
    for pair in flown.chunks(2) {
        let (iteration, _, plan) = &pair[0];
        assert!(pair.iter().all(|(k, _, _)| k == iteration));
        estimator
            .observe(Observation {
                plan: *plan,
                target: fly("t", *iteration, &pair[0].2),
                sources: vec![fly("s1", *iteration, &pair[1].2)],
            })
            .unwrap();
    }
    assert_eq!(
        axis["iterations"].as_u64().unwrap() as usize,
        estimator.iterations()
    );
    assert_eq!(axis["converged"].as_bool().unwrap(), estimator.converged());
    let expected = estimator.estimates()[0].unwrap();
    let got = &axis["sources"][0]["estimate"];
    // `fly` logs positions to 1 µm (6 decimals): the study fits rounded outputs, the in-process
    // run exact ones. A rounding of ±0.5 µm on 0.25 m sinusoids moves each fitted response by
    // ~1e-6 relative; the flat maximum's location and σ move more.
    for (key, value, tolerance) in [
        ("e_hat", expected.e_hat, 1e-4),
        ("mean", expected.mean, 1e-4),
        ("omega_star_rad_s", expected.omega_star_rad_s, 1e-2),
        ("sigma", expected.sigma, 1e-2),
    ] {
        let stored = got[key].as_f64().unwrap();
        assert!(
            (stored - value).abs() <= tolerance * value.abs(),
            "{key}: {stored} vs {value}"
        );
    }
    assert!(status["robot_seconds"]["t"].as_f64().unwrap() > 0.0);

    // The certificate from a baseline log of the target, against the same numbers in-process.
    let trajectory = "x=0.25*sin(1.087*t)";
    let base = dir.join("baseline.csv");
    shareguard()
        .args([
            "fly",
            "t",
            "--trajectory",
            trajectory,
            "--duration",
            "20",
            "--seed",
            "9",
        ])
        .args(["--out", base.to_str().unwrap()])
        .assert()
        .success();
    let certify = |extra: &[&str]| {
        let mut args = vec!["study", "certify", db_arg, "--trajectory", trajectory];
        args.extend(["--duration", "20", "--json", "--baseline-log"]);
        args.push(base.to_str().unwrap());
        args.extend(extra);
        json_of(&args)
    };
    let certified = certify(&[]);
    // Both commands start the trajectory from hover with the default onset.
    let desired: Vec<f64> = (0..2000)
        .map(|k| {
            let t = k as f64 * 0.01;
            Onset::FROM_HOVER.weight(t) * 0.25 * (1.087 * t).sin()
        })
        .collect();
    let flight = Quadrotor::new(fleet::target(), 9)
        .unwrap()
        .fly(&Reference3::single_axis(
            Axis::X,
            desired.clone(),
            0.01,
            [0.0; 3],
        ))
        .unwrap();
    let norm = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() * 0.01).sqrt();
    let error: Vec<f64> = flight.output[0]
        .iter()
        .zip(&desired)
        .map(|(a, d)| a - d)
        .collect();
    let measured = certified["baseline_error_measured"].as_f64().unwrap();
    assert!(
        (measured - norm(&error)).abs() < 1e-4 * norm(&error),
        "{measured}"
    );
    // Remark 1 with noise on neither side: the log's noise energy σ̂²T comes off.
    let sigma = certified["baseline_noise_std"][0].as_f64().unwrap();
    assert!(sigma > 0.0 && sigma < 0.01, "{sigma}");
    let baseline = certified["baseline_error"].as_f64().unwrap();
    let noiseless = (measured * measured - sigma * sigma * 20.0).max(0.0).sqrt();
    assert!(
        (baseline - noiseless).abs() < 1e-9 * noiseless,
        "{baseline} vs {noiseless}"
    );
    assert!(baseline < measured);
    let c = &certified["certificates"][0];
    // Ê* as a certificate takes it (a sample read low by a transient counts without it).
    let certified_e_hat = estimator.certified_e_hat(0).unwrap();
    let bound = certified_e_hat * norm(&desired);
    let paper = c["certified"]["paper_bound"].as_f64().unwrap();
    assert!((paper - bound).abs() < 1e-4 * bound);
    // The certified bound is the tighter of the paper's and the spectral one.
    let spectral = c["certified"]["bounds"]["spectral"].as_f64().unwrap();
    let certified_bound = c["bound"].as_f64().unwrap();
    assert_eq!(certified_bound, paper.min(spectral));
    let verdict = if certified_bound < baseline {
        "guaranteed_positive"
    } else {
        "not_guaranteed"
    };
    assert_eq!(c["certificate"]["verdict"], verdict);

    // s1's learned module flown on s1 along the same trajectory: the bound adds its residual.
    let module = dir.join("s1.safetensors");
    shareguard()
        .args(["train", "s1", "--seconds", "120", "--quick", "--out"])
        .arg(&module)
        .assert()
        .success();
    let own = dir.join("s1_with_module.csv");
    shareguard()
        .args(["transfer", "--robot", "s1", "--trajectory", trajectory])
        .args(["--duration", "20", "--seed", "4", "--module"])
        .arg(&module)
        .arg("--out")
        .arg(&own)
        .assert()
        .success();
    let residual_arg = format!("s1={}", own.display());
    let with_residual = certify(&["--source-residual", &residual_arg]);
    let log = std::fs::read_to_string(&own).unwrap();
    let residual = (log
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[3] - v[1]).powi(2)
        })
        .sum::<f64>()
        * 0.01)
        .sqrt();
    let axis = &with_residual["certificates"][0]["axes"][0];
    assert!((axis["source_residual"].as_f64().unwrap() - residual).abs() < 1e-9 * residual);
    // The learned module's candidates: Ê*‖y_d‖₂ + (1 + Ê*)‖e_s,s‖₂, and the module bound on the
    // logged output z's spectrum; the certified bound is the smaller.
    let certified = &with_residual["certificates"][0]["certified"];
    let expected = bound + (1.0 + certified_e_hat) * residual;
    let residual_bound = certified["bounds"]["residual"].as_f64().unwrap();
    assert!(
        (residual_bound - expected).abs() < 1e-4 * expected,
        "{residual_bound} vs {expected}"
    );
    let module = certified["bounds"]["module"].as_f64().unwrap();
    let got = with_residual["certificates"][0]["bound"].as_f64().unwrap();
    assert_eq!(got, residual_bound.min(module));
    assert_eq!(
        certified["kind"],
        if module < residual_bound {
            "module"
        } else {
            "residual"
        }
    );
    assert_eq!(certified["module_origin"], "measured");
    assert!(residual > 0.0 && module > residual);
    // Bad residual arguments exit with 2 and say what to write.
    let wrong = |residual: String, duration: &str, message: &str| {
        let out = shareguard()
            .args(["study", "certify", db_arg, "--trajectory", trajectory])
            .args(["--duration", duration, "--source-residual", &residual])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{residual}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(message), "{residual}: {stderr}");
    };
    wrong("s1".into(), "20", "write SOURCE=LOG.csv");
    wrong(format!("t={}", own.display()), "20", "`t` is not a source");
    wrong(residual_arg.clone(), "10", "log the same trajectory");
}

#[test]
fn bad_study_input_exits_with_2_and_names_it() {
    let dir = temp_dir("study-bad");
    let config = dir.join("study.toml");
    std::fs::write(
        &config,
        CONFIG.replace("[envelope.s1.x]", "[envelope.s2.x]"),
    )
    .unwrap();
    let db = dir.join("study.db");
    let db_arg = db.to_str().unwrap();
    let assert = shareguard()
        .args(["study", "new", db_arg, "--config", config.to_str().unwrap()])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("envelope.s1.x"), "{stderr}");
    assert!(!db.exists());
    shareguard()
        .args(["study", "status", dir.join("missing.db").to_str().unwrap()])
        .assert()
        .code(2);
    std::fs::write(&config, CONFIG).unwrap();
    let created = json_of(&[
        "study",
        "new",
        db_arg,
        "--config",
        config.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(created["sources"][0], "s1");
    assert_eq!(created["schema_version"], 4);
    let next = json_of(&["study", "next", db_arg, "--json"]);
    let plan = next["experiments"][0]["plan_id"]
        .as_str()
        .unwrap()
        .to_string();
    // References at another rate: the CSV and the text say the same period.
    let refs = dir.join("refs");
    let text = shareguard()
        .args(["study", "next", db_arg, "--rate", "50", "--out"])
        .arg(&refs)
        .output()
        .unwrap();
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout).to_string();
    assert!(text.contains("sampled every 0.02 s"), "{text}");
    let csv = std::fs::read_to_string(refs.join(format!("{plan}.csv"))).unwrap();
    assert_eq!(csv.lines().nth(2).unwrap().split(',').next(), Some("0.02"));
    // Its column is the plan's axis: `fly` flies the file as it is (the README's workflow).
    assert_eq!(csv.lines().next(), Some("t,x"));
    let planned = dir.join("planned");
    shareguard()
        .args(["study", "next", db_arg, "--out"])
        .arg(&planned)
        .assert()
        .success();
    shareguard()
        .args(["fly", "t", "--trajectory"])
        .arg(planned.join(format!("{plan}.csv")))
        .args(["--hold", "0", "--ramp", "0", "--out"])
        .arg(dir.join("flown.csv"))
        .assert()
        .success();
    let log = dir.join("bad.csv");
    std::fs::write(&log, "t,reference,output\n0,0,0\n0.01,0.001,oops\n").unwrap();
    let assert = shareguard()
        .args(["study", "ingest", db_arg, "--robot", "t", "--plan", &plan])
        .arg(log.to_str().unwrap())
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("bad.csv: line 3"), "{stderr}");
    let status = json_of(&["study", "status", db_arg, "--json"]);
    assert_eq!(status["samples"], 0);
    let missing = dir.join("missing.db");
    let assert = shareguard()
        .args([
            "study",
            "import",
            db_arg,
            "--from",
            missing.to_str().unwrap(),
        ])
        .args(["--robot", "s1"])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("missing.db"), "{stderr}");
    shareguard()
        .args(["study", "import", db_arg, "--from", db_arg, "--robot", "t"])
        .assert()
        .code(2);
    // A study importing from itself is refused (it used to import 0 samples).
    common::refused(
        shareguard().args(["study", "import", db_arg, "--from", db_arg, "--robot", "s1"]),
        &["this study itself"],
    );
}

/// Runs a whole study; with `kills`, every ingest is first attempted six times, each attempt
/// SIGKILLed after a seeded random delay, the store checked after each, then run to completion.
/// Returns `study status --json`.
fn run_study(name: &str, kills: bool) -> Value {
    let (dir, db) = new_study(name, CONFIG);
    let db_arg = db.to_str().unwrap();
    let binary = assert_cmd::cargo::cargo_bin("shareguard");
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut killed = 0;
    loop {
        let next = json_of(&["study", "next", db_arg, "--json"]);
        let experiments = next["experiments"].as_array().unwrap().clone();
        if experiments.is_empty() {
            break;
        }
        for e in &experiments {
            let log = common::fly_experiment(&dir, e);
            let arguments = common::ingest_arguments(db_arg, e, &log);
            // Several attempts per log, each SIGKILLed after a seeded delay of 0–10 ms (an ingest
            // takes a few ms: the kills land in start-up, parsing, fitting and the commit).
            for _ in 0..if kills { 6 } else { 0 } {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let delay = std::time::Duration::from_micros(state % 10_000);
                let mut child = std::process::Command::new(&binary)
                    .args(&arguments)
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                    .unwrap();
                std::thread::sleep(delay);
                if child.try_wait().unwrap().is_none() {
                    child.kill().unwrap();
                    killed += 1;
                }
                child.wait().unwrap();
                // Whatever the kill interrupted, the store is whole and readable.
                json_of(&["study", "status", db_arg, "--json"]);
            }
            let output = shareguard().args(&arguments).output().unwrap();
            assert!(
                output.status.success(),
                "{}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
    }
    if kills {
        eprintln!("{killed} ingests killed before they ended");
        assert!(killed >= 10, "only {killed} kills landed during an ingest");
    }
    let connection = rusqlite_check(&db);
    assert_eq!(connection, "ok");
    json_of(&["study", "status", db_arg, "--json"])
}

/// SQLite's integrity check of a study file, through a fresh connection of the CLI's own store.
fn rusqlite_check(db: &std::path::Path) -> String {
    let store = shareguard_study::Store::open(db).unwrap();
    store.integrity_check().map(|_| "ok".to_string()).unwrap()
}

#[test]
fn killed_ingests_lose_nothing_and_the_study_resumes_to_the_same_result() {
    let clean = run_study("study-clean", false);
    let killed = run_study("study-killed", true);
    assert_eq!(clean["axes"], killed["axes"]);
    assert_eq!(clean["samples"], killed["samples"]);
}

/// A three-axis study of the multi-frequency design (`design = "multisine"`), t against s1,
/// driven through `study next` / `fly` / `study ingest`: every iteration is one flight per robot
/// carrying all three axes, and the study reaches the estimates of the same flights planned,
/// flown and fitted in-process (`shareguard::joint`).
#[test]
fn a_multisine_study_flies_each_robot_once_per_iteration_and_matches_the_in_process_run() {
    use shareguard::estimator::{Design, FlightOptions};
    use shareguard::joint::{fit_joint, observe_joint, plan_joint_flight};
    let config = common::multisine_config(&["s1"]);
    let (dir, db) = new_study("multisine", &config);
    let db_arg = db.to_str().unwrap();
    let mut estimators: Vec<Estimator> = (0..3u64)
        .map(|a| {
            Estimator::new(
                EstimatorConfig {
                    band: (0.3, 2.5),
                    amplitude: 0.25,
                    seed: 5 + a,
                    design: Design::Multisine,
                    duration: shareguard::experiment::DurationPolicy {
                        min_settle_s: 3.0,
                        settle_periods: 0.5,
                        periods: 1.0,
                        min_window_s: 4.0,
                        sample_period_s: 0.01,
                    },
                    flight: FlightOptions {
                        settle_s: 3.0,
                        ..FlightOptions::default()
                    },
                    ..EstimatorConfig::default()
                },
                1,
            )
            .unwrap()
        })
        .collect();
    let (mut flights, mut target_seconds) = (0, 0.0);
    loop {
        let next = json_of(&["study", "next", db_arg, "--json"]);
        let experiments = next["experiments"].as_array().unwrap().clone();
        let planned = plan_joint_flight(&estimators, flights);
        if experiments.is_empty() {
            assert_eq!(next["done"], true);
            assert!(planned.is_none(), "the in-process run goes on");
            break;
        }
        let joint = planned.expect("the in-process run plans the same flight");
        // One flight per robot, carrying every axis the in-process plan carries.
        let robots: Vec<&str> = experiments
            .iter()
            .map(|e| e["robot"].as_str().unwrap())
            .collect();
        assert_eq!(robots, vec!["t", "s1"]);
        let mut samples = Vec::new();
        for e in &experiments {
            assert_eq!(e["flight"].as_u64().unwrap() as usize, flights);
            for (a, axis) in e["axes"].as_array().unwrap().iter().enumerate() {
                let frequencies: Vec<f64> = axis["frequencies_rad_s"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|w| w.as_f64().unwrap())
                    .collect();
                assert_eq!(frequencies, joint.plan.axes[a].frequencies_rad_s);
            }
            let robot = e["robot"].as_str().unwrap();
            let seed = common::seed_of(flights as u64, robot);
            let log = dir.join(format!("{}.csv", e["plan_id"].as_str().unwrap()));
            common::fly_flight(e, seed, &log);
            let plan_id = e["plan_id"].as_str().unwrap();
            if flights == 0 {
                // Refused with exit 2 and nothing stored: columns that cannot name every axis,
                // and a log cut short.
                common::refused(
                    shareguard()
                        .args([
                            "study", "ingest", db_arg, "--robot", robot, "--plan", plan_id,
                        ])
                        .args([log.to_str().unwrap(), "--reference-column", "reference"]),
                    &["--reference-column `reference`", "{axis}"],
                );
                common::refused(
                    shareguard()
                        .args([
                            "study", "ingest", db_arg, "--robot", robot, "--plan", plan_id,
                        ])
                        .args([log.to_str().unwrap(), "--reference-column", "{axis}_a"]),
                    &["`x_a` is named as both the reference and the output column"],
                );
                let text = std::fs::read_to_string(&log).unwrap();
                let short: String = text.lines().take(500).map(|l| format!("{l}\n")).collect();
                let cut = dir.join("short.csv");
                std::fs::write(&cut, short).unwrap();
                common::refused_log(
                    shareguard()
                        .args([
                            "study", "ingest", db_arg, "--robot", robot, "--plan", plan_id,
                        ])
                        .arg(&cut),
                    &["short.csv", "fly the whole plan"],
                );
            }
            let ingest = json_of(&[
                "study",
                "ingest",
                db_arg,
                "--robot",
                robot,
                "--plan",
                plan_id,
                log.to_str().unwrap(),
                "--json",
            ]);
            assert_eq!(ingest["stored"], true);
            for (a, axis) in ingest["axes"].as_array().unwrap().iter().enumerate() {
                let carries = !joint.plan.axes[a].frequencies_rad_s.is_empty();
                assert_eq!(axis["unsettled"].is_boolean(), carries, "{axis}");
            }
            // In-process: the same reference on the same robot and seed, fitted exactly.
            let references = joint.plan.flown_references().unwrap();
            let reference = Reference3 {
                sample_period_s: 0.01,
                axes: [
                    references[0].clone(),
                    references[1].clone(),
                    references[2].clone(),
                ],
            };
            let flown = Quadrotor::new(fleet::robot(robot).unwrap(), seed)
                .unwrap()
                .fly(&reference)
                .unwrap();
            samples.push(fit_joint(&joint, flown.output.as_ref()).unwrap());
        }
        observe_joint(&mut estimators, &joint, &samples[0], &samples[1..]).unwrap();
        target_seconds += joint.plan.duration_s();
        flights += 1;
        assert!(flights <= 10, "{flights} flights");
    }
    let status = json_of(&["study", "status", db_arg, "--json"]);
    for (a, estimator) in estimators.iter().enumerate() {
        let axis = &status["axes"][a];
        assert_eq!(axis["converged"].as_bool().unwrap(), estimator.converged());
        let expected = estimator.estimates()[0].unwrap();
        let got = axis["sources"][0]["estimate"]["e_hat"].as_f64().unwrap();
        // `fly` logs positions to 1 µm: the study fits rounded outputs.
        assert!(
            (got - expected.e_hat).abs() <= 1e-3 * expected.e_hat,
            "axis {a}: {got} vs {}",
            expected.e_hat
        );
    }
    // Imported single-sinusoid samples would serve nothing here: refused, exit 2.
    common::refused(
        shareguard().args(["study", "import", db_arg, "--from", db_arg, "--robot", "s1"]),
        &["multisine design"],
    );
    // Robot seconds count every second the logs span, settle included: each `fly` log above runs
    // 0.02 s past its flight.
    let seconds = status["robot_seconds"]["t"].as_f64().unwrap();
    println!("multisine study: {flights} flights per robot, {seconds} s of target flight");
    assert!(
        seconds >= target_seconds - 1e-9 && seconds <= target_seconds + 0.021 * flights as f64,
        "{seconds} vs {target_seconds}"
    );
    assert!(
        flights >= 2 && seconds <= 60.0,
        "{flights} flights, {seconds} s"
    );
}
