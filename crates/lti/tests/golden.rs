//! Golden tests against python-control 0.10 / slycot AB13DD. The values in `golden/linfnorm.json`
//! were produced by `golden/generate_linfnorm.py` (re-run it with `python3` to regenerate).

use serde_json::Value;
use shareguard_lti::{
    hinf_norm::grid_maximum, linf_norm, log_space, pade, ErrorSystem, NormOptions, PeakFrequency,
    TransferFunction,
};

fn golden() -> Value {
    let text = include_str!("golden/linfnorm.json");
    serde_json::from_str(text).expect("golden JSON parses")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn system(v: &Value) -> TransferFunction {
    TransferFunction::new(
        &floats(&v["num"]),
        &floats(&v["den"]),
        v["delay"].as_f64().unwrap_or(0.0),
    )
    .expect("golden system is valid")
}

fn check_peak(
    name: &str,
    peak: PeakFrequency,
    expected: &Value,
    value: f64,
    tf: &dyn Fn(f64) -> f64,
) {
    match (peak, expected.as_f64()) {
        (PeakFrequency::Infinite, None) => {}
        (PeakFrequency::Zero, Some(0.0)) => {}
        (PeakFrequency::Finite(w), Some(expected_w)) if expected_w > 0.0 => {
            // Peak frequencies of flat maxima are ill-determined; the value at ours must be the norm.
            assert!(
                (w - expected_w).abs() <= 1e-4 * expected_w
                    || (tf(w) - value).abs() <= 1e-9 * value,
                "{name}: peak {w} vs {expected_w}"
            );
        }
        (peak, expected) => {
            // A peak reported at 0 or ∞ by one tool and at a finite frequency by the other is
            // acceptable only when the magnitudes agree there (a flat maximum).
            let at = |w: Option<f64>| w.map(tf).unwrap_or_else(|| tf(1e12));
            let ours = at(peak.omega_rad_s());
            let theirs = at(expected);
            assert!(
                (ours - theirs).abs() <= 1e-9 * value,
                "{name}: peak {peak:?} vs {expected:?} ({ours} vs {theirs})"
            );
        }
    }
}

#[test]
fn linf_norm_matches_slycot_on_rational_cases() {
    let data = golden();
    let cases = data["cases"].as_array().unwrap();
    assert!(cases.len() >= 20);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let tf = system(case);
        let expected = case["norm"].as_f64().unwrap();
        let result =
            linf_norm(&tf, NormOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let relative = (result.value - expected).abs() / expected;
        assert!(
            relative <= 1e-9,
            "{name}: {} vs slycot {expected} ({relative:e})",
            result.value
        );
        let magnitude = |w: f64| tf.rational_response(w).norm();
        check_peak(
            name,
            result.peak,
            &case["peak_rad_s"],
            result.value,
            &magnitude,
        );
        assert_eq!(result.stable, tf.is_stable(), "{name}");
    }
}

#[test]
fn linf_norm_finds_the_flat_global_peak_that_ab13dd_misses_at_tight_tolerance() {
    let data = golden();
    for case in data["grid_cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let tf = system(case);
        let reference = case["norm_grid"].as_f64().unwrap();
        let result = linf_norm(&tf, NormOptions::default()).unwrap();
        assert!(
            (result.value - reference).abs() <= 1e-9 * reference,
            "{name}: {} vs grid {reference}",
            result.value
        );
    }
}

#[test]
fn pade_coefficients_match_python_control() {
    let data = golden();
    for entry in data["pade"].as_array().unwrap() {
        let tau = entry["delay"].as_f64().unwrap();
        let order = entry["order"].as_u64().unwrap() as usize;
        let (num, den) = pade(tau, order).unwrap();
        for (ours, theirs) in [(num, &entry["num"]), (den, &entry["den"])] {
            let theirs = floats(theirs);
            assert_eq!(ours.coefficients().len(), theirs.len(), "τ={tau} n={order}");
            for (a, b) in ours.coefficients().iter().zip(&theirs) {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs(),
                    "τ={tau} n={order}: {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn error_system_norms_match_slycot() {
    let data = golden();
    let cases = data["error_cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let (target, source) = (system(&case["target"]), system(&case["source"]));
        let order = case["pade_order"].as_u64().unwrap() as usize;
        let e = ErrorSystem::new(&target, &source).unwrap();
        assert!(e.theorem1().applies, "{name}");
        let rational = e.rational(order).unwrap();
        // Same polynomials as numpy's, up to the common scale of numerator and denominator.
        let (e_num, e_den) = (floats(&case["e_num"]), floats(&case["e_den"]));
        let scale = e_den[0] / rational.den().leading();
        for (ours, theirs) in [(rational.num(), &e_num), (rational.den(), &e_den)] {
            let theirs = shareguard_lti::Polynomial::new(theirs);
            let largest = theirs
                .coefficients()
                .iter()
                .fold(0.0f64, |m, c| m.max(c.abs()));
            assert_eq!(ours.degree(), theirs.degree(), "{name}");
            for (a, b) in ours.coefficients().iter().zip(theirs.coefficients()) {
                assert!(
                    (a * scale - b).abs() <= 1e-12 * largest,
                    "{name}: {a} vs {b}"
                );
            }
        }
        let expected = case["norm"].as_f64().unwrap();
        let result = e.linf_norm(order, NormOptions::default()).unwrap();
        let relative = (result.value - expected).abs() / expected;
        assert!(
            relative <= 1e-9,
            "{name}: {} vs slycot {expected} ({relative:e})",
            result.value
        );
        let magnitude = |w: f64| rational.rational_response(w).norm();
        check_peak(
            name,
            result.peak,
            &case["peak_rad_s"],
            result.value,
            &magnitude,
        );
    }
}

/// Band suprema against a 1e5-point grid followed by golden-section refinement of its best point.
#[test]
fn band_suprema_match_a_dense_grid() {
    let data = golden();
    for case in data["error_cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let e = ErrorSystem::new(&system(&case["target"]), &system(&case["source"])).unwrap();
        for (low, high) in [(0.1, 20.0), (0.05, 5.0), (1.0, 100.0)] {
            let ours = e.band_supremum(low, high).unwrap();
            let grid = log_space(low, high, 100_000);
            let (w, coarse) = grid_maximum(&e, &grid);
            let i = grid.iter().position(|g| *g == w).unwrap();
            let (a, b) = (grid[i.saturating_sub(1)], grid[(i + 1).min(grid.len() - 1)]);
            let refined = refine(
                &|w| shareguard_lti::FrequencyResponse::magnitude(&e, w),
                a,
                b,
            )
            .max(coarse);
            assert!(
                (ours.value - refined).abs() <= 1e-9 * refined,
                "{name} [{low}, {high}]: {} vs grid {refined}",
                ours.value
            );
        }
    }
}

/// Ternary search for the maximum of a unimodal function on [a, b].
fn refine(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let m1 = a + (b - a) / 3.0;
        let m2 = b - (b - a) / 3.0;
        if f(m1) < f(m2) {
            a = m1;
        } else {
            b = m2;
        }
    }
    f(0.5 * (a + b)).max(f(a)).max(f(b))
}
