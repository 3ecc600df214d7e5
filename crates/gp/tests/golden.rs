//! Golden tests against scikit-learn's GaussianProcessRegressor. The values in `golden/gp.json`
//! were produced by `golden/generate_gp.py` (re-run it with `python3` to regenerate).

use serde_json::Value;
use shareguard_gp::{
    fit_hyperparameters, Bounds, FitOptions, GaussianProcess, Hyperparameters, Kernel,
};

fn golden() -> Value {
    serde_json::from_str(include_str!("golden/gp.json")).expect("golden JSON parses")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn kernel(v: &Value) -> Kernel {
    match v.as_str().unwrap() {
        "matern52" => Kernel::Matern52,
        "squared_exponential" => Kernel::SquaredExponential,
        other => panic!("unknown kernel {other}"),
    }
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(scale)
}

#[test]
fn posterior_matches_scikit_learn_with_fixed_hyperparameters() {
    let data = golden();
    let cases = data["posterior_cases"].as_array().unwrap();
    assert!(cases.len() >= 12);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let hp = Hyperparameters {
            amplitude: case["amplitude"].as_f64().unwrap(),
            length_scale: case["length_scale"].as_f64().unwrap(),
            noise_variance: case["noise_variance"].as_f64().unwrap(),
        };
        let gp = GaussianProcess::new(
            kernel(&case["kernel"]),
            hp,
            case["mean"].as_f64().unwrap(),
            &floats(&case["x"]),
            &floats(&case["y"]),
        )
        .unwrap();
        assert_eq!(
            gp.jitter(),
            0.0,
            "{name}: no jitter needed where scikit-learn needs none"
        );
        let expected_means = floats(&case["mean_test"]);
        let expected_variances = floats(&case["variance_test"]);
        let y_scale = floats(&case["y"])
            .iter()
            .fold(0.0f64, |m, y| m.max(y.abs()));
        for ((u, m), v) in floats(&case["x_test"])
            .iter()
            .zip(&expected_means)
            .zip(&expected_variances)
        {
            let (mean, variance) = gp.predict(*u);
            assert!(
                close(mean, *m, y_scale),
                "{name} at {u}: mean {mean} vs {m}"
            );
            // Variances are differences of O(a) terms: compare to 1e-9 of the amplitude.
            assert!(
                close(variance, *v, hp.amplitude),
                "{name} at {u}: variance {variance} vs {v}"
            );
        }
        let lml = case["log_marginal_likelihood"].as_f64().unwrap();
        assert!(
            close(gp.log_marginal_likelihood(), lml, 1.0),
            "{name}: LML {} vs {lml}",
            gp.log_marginal_likelihood()
        );
        let gradient = floats(&case["lml_gradient_log_params"]);
        for (k, (ours, theirs)) in gp
            .log_marginal_likelihood_gradient()
            .iter()
            .zip(&gradient)
            .enumerate()
        {
            assert!(
                (ours - theirs).abs() <= 1e-7 * theirs.abs().max(1.0),
                "{name} ∂θ{k}: {ours} vs {theirs}"
            );
        }
    }
}

#[test]
fn fitted_likelihood_reaches_scikit_learns_optimum() {
    let data = golden();
    let cases = data["fit_cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let b = &case["bounds"];
        let pair = |v: &Value| {
            let f = floats(v);
            (f[0], f[1])
        };
        let bounds = Bounds {
            amplitude: pair(&b["amplitude"]),
            length_scale: pair(&b["length_scale"]),
            noise_variance: pair(&b["noise_variance"]),
        };
        let fit = fit_hyperparameters(
            kernel(&case["kernel"]),
            case["mean"].as_f64().unwrap(),
            &floats(&case["x"]),
            &floats(&case["y"]),
            &bounds,
            &FitOptions::default(),
        )
        .unwrap();
        let theirs = case["sklearn_log_marginal_likelihood"].as_f64().unwrap();
        assert!(
            fit.log_marginal_likelihood >= theirs - 1e-3,
            "{name}: LML {} below scikit-learn's {theirs} ({:?})",
            fit.log_marginal_likelihood,
            fit.hyperparameters
        );
    }
}
