//! Logs as robots really write them: shifted, started late or early, with a dropped packet, in
//! milliseconds or absolute time, with a BOM, quoted header or CRLF — each gives the clean log's
//! estimate to within the fit's standard error; a long gap and a log of another plan are refused.

use shareguard::experiment::{DurationPolicy, ExperimentPlan, FrequencyResponseSample};
use shareguard::robot::{LtiRobot, Robot};
use shareguard_lti::TransferFunction;
use shareguard_study::flight_log::{ReadOptions, TimeUnit};
use shareguard_study::{Columns, FlightLog, LogError};

const DT: f64 = 0.01;

/// One flight of `plan` on a noisy first-order robot, the reference delayed by `delay` samples
/// (the robot at rest before), logged for `extra` samples after the plan: rows (t, r, y).
fn flight(plan: &ExperimentPlan, delay: usize, extra: usize) -> Vec<(f64, f64, f64)> {
    let system = TransferFunction::new(&[1.0], &[0.3, 1.0], 0.0).unwrap();
    let mut robot = LtiRobot::new("t", system, 0.01, 7).unwrap();
    let mut reference = vec![0.0; delay];
    reference.extend(plan.reference());
    reference.extend(std::iter::repeat_n(0.0, extra));
    let output = robot.run(&reference, DT).unwrap();
    reference
        .iter()
        .zip(output)
        .enumerate()
        .map(|(k, (&r, y))| (k as f64 * DT, r, y))
        .collect()
}

fn csv(rows: &[(f64, f64, f64)], time: impl Fn(f64) -> String, newline: &str) -> String {
    let mut text = format!("t,reference,output{newline}");
    for (t, r, y) in rows {
        text.push_str(&format!("{},{r},{y}{newline}", time(*t)));
    }
    text
}

fn seconds(t: f64) -> String {
    format!("{t}")
}

fn fit(
    text: &str,
    plan: &ExperimentPlan,
    unit: TimeUnit,
) -> Result<FrequencyResponseSample, LogError> {
    let options = ReadOptions {
        time_unit: unit,
        bridge_gaps: true,
    };
    FlightLog::parse_with(text, &Columns::default(), options)
        .and_then(|log| log.fit(plan))
        .map(|(sample, _)| sample)
}

/// |Ĝ_a − Ĝ_b| within four of their combined standard errors.
fn assert_same(case: &str, a: &FrequencyResponseSample, b: &FrequencyResponseSample) {
    let distance = (a.response() - b.response()).norm();
    let tolerance = 4.0 * a.standard_error.hypot(b.standard_error);
    println!(
        "{case} at {} rad/s: |ΔG| = {distance:.2e}, {:.2} combined standard errors",
        a.omega_rad_s,
        distance / a.standard_error.hypot(b.standard_error)
    );
    assert!(
        distance <= tolerance,
        "{case}: |ΔG| = {distance:e} beyond {tolerance:e} ({a:?} against {b:?})"
    );
}

#[test]
fn shifted_late_and_early_logs_give_the_clean_estimate() {
    for omega in [3.0, 0.84] {
        let plan = DurationPolicy::default().plan(omega, 0.25);
        let clean = fit(
            &csv(&flight(&plan, 0, 20), seconds, "\n"),
            &plan,
            TimeUnit::S,
        )
        .unwrap();
        // The 10 ms shift: the log's clock one sample ahead of the plan's.
        let shifted = csv(&flight(&plan, 1, 20), seconds, "\n");
        assert_same(
            "10 ms shift",
            &fit(&shifted, &plan, TimeUnit::S).unwrap(),
            &clean,
        );
        // A 50 ms late start: the first five rows were never logged.
        let rows = flight(&plan, 0, 20);
        let late: Vec<_> = rows[5..]
            .iter()
            .map(|&(t, r, y)| (t - 0.05, r, y))
            .collect();
        let late = csv(&late, seconds, "\n");
        assert_same(
            "50 ms late",
            &fit(&late, &plan, TimeUnit::S).unwrap(),
            &clean,
        );
        // Logging started a second before the reference (the robot at rest meanwhile).
        let early = csv(&flight(&plan, 100, 20), seconds, "\n");
        assert_same(
            "1 s early",
            &fit(&early, &plan, TimeUnit::S).unwrap(),
            &clean,
        );
    }
}

#[test]
fn drop_outs_units_and_formats_give_the_clean_estimate() {
    let plan = DurationPolicy::default().plan(3.0, 0.25);
    let rows = flight(&plan, 0, 20);
    let clean = fit(&csv(&rows, seconds, "\n"), &plan, TimeUnit::S).unwrap();
    let mut dropped = rows.clone();
    dropped.remove(800); // t = 8 s, inside the fit window (5 … 11.3 s)
    let one_packet = csv(&dropped, seconds, "\n");
    assert_same(
        "one dropped packet",
        &fit(&one_packet, &plan, TimeUnit::S).unwrap(),
        &clean,
    );
    let milliseconds = csv(&rows, |t| format!("{}", (t * 1000.0).round()), "\n");
    assert_same(
        "ms",
        &fit(&milliseconds, &plan, TimeUnit::Ms).unwrap(),
        &clean,
    );
    let nanoseconds = csv(
        &rows,
        |t| {
            format!(
                "{}",
                1_734_000_000_000_000_000u64 + (t * 1e9).round() as u64
            )
        },
        "\n",
    );
    assert_same(
        "absolute ns",
        &fit(&nanoseconds, &plan, TimeUnit::Ns).unwrap(),
        &clean,
    );
    let absolute = csv(&rows, |t| format!("{}", 1_734_000_000.0 + t), "\n");
    assert_same(
        "absolute s",
        &fit(&absolute, &plan, TimeUnit::S).unwrap(),
        &clean,
    );
    let bom = csv(&rows, seconds, "\n").replacen(
        "t,reference,output",
        "\u{feff}\"t\",\"reference\",\"output\"",
        1,
    );
    assert_same(
        "BOM and quotes",
        &fit(&bom, &plan, TimeUnit::S).unwrap(),
        &clean,
    );
    let crlf = csv(&rows, seconds, "\r\n");
    assert_same("CRLF", &fit(&crlf, &plan, TimeUnit::S).unwrap(), &clean);
    // Without the unit, a millisecond log is named as one.
    let error = fit(&milliseconds, &plan, TimeUnit::S).unwrap_err();
    assert!(error.to_string().contains("--time-unit ms"), "{error}");
}

#[test]
fn a_long_gap_and_another_plan_are_refused() {
    let plan = DurationPolicy::default().plan(3.0, 0.25);
    let rows = flight(&plan, 0, 20);
    let mut gap = rows.clone();
    gap.drain(300..400);
    let error = fit(&csv(&gap, seconds, "\n"), &plan, TimeUnit::S).unwrap_err();
    assert!(matches!(error, LogError::Gap { .. }), "{error}");
    assert!(error.to_string().contains("fly again"), "{error}");
    let mut six = rows.clone();
    six.drain(300..306);
    assert!(matches!(
        fit(&csv(&six, seconds, "\n"), &plan, TimeUnit::S),
        Err(LogError::Gap { .. })
    ));
    let other = DurationPolicy::default().plan(2.5, 0.25);
    let log = csv(&flight(&other, 0, 20), seconds, "\n");
    let error = fit(&log, &plan, TimeUnit::S).unwrap_err();
    assert!(
        matches!(
            error,
            LogError::WrongReference { .. } | LogError::TooShort { .. }
        ),
        "{error}"
    );
}
