//! Hostile input to `shareguard certify` (issue 11): every key of `[certify]` out of its range, and
//! every flight it implies beyond the limits, is refused before any robot flies: exit 2, one line
//! naming the file and the key, bounded memory, no file written. A run that does not converge
//! gives no certificate and exits 1.

mod common;

use common::{refused_cleanly, shareguard, temp_dir, TempDir};
use std::path::{Path, PathBuf};

fn example() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/certify.toml");
    std::fs::read_to_string(path).unwrap()
}

/// A folder with `h.toml`: the example with the first `replace` replaced by `with`.
fn config(name: &str, replace: &str, with: &str) -> TempDir {
    let dir = temp_dir(name);
    let text = example();
    assert!(text.contains(replace), "{replace}");
    std::fs::write(dir.join("h.toml"), text.replacen(replace, with, 1)).unwrap();
    dir
}

/// The example with `lines` added to `[certify]`.
fn with_keys(name: &str, lines: &str) -> TempDir {
    config(name, "seed = 0", &format!("seed = 0\n{lines}"))
}

/// `certify h.toml` in `dir` is refused with exit 2, naming the file and `[certify] KEY`.
fn refused_key(dir: &Path, key: &str) -> String {
    let needle = format!("[certify] {key}");
    let err = refused_cleanly(dir, &["certify", "h.toml"], 2, &["h.toml", &needle]);
    assert!(!err.contains("source 0"), "{err}");
    err
}

#[test]
fn item3_huge_settle_times_and_sample_rates_are_refused_before_allocating() {
    let e = refused_key(&with_keys("settle", "min_settle = 1e9"), "min_settle = 1e9");
    assert!(e.contains("3600"), "{e}");
    let e = refused_key(
        &with_keys("period", "sample_period = 1e-9"),
        "sample_period = 1e-9",
    );
    assert!(e.contains("1e-6"), "{e}");
    refused_key(
        &with_keys("zero-period", "sample_period = 0.0"),
        "sample_period",
    );
    refused_key(&with_keys("window", "min_window = 1e300"), "min_window");
    refused_key(&with_keys("periods", "periods = 0.0"), "periods");
    refused_key(
        &with_keys("settle-periods", "settle_periods = nan"),
        "settle_periods",
    );
}

#[test]
fn item5_grid_points_are_bounded() {
    let e = refused_key(
        &with_keys("grid", "grid_points = 1000000000"),
        "grid_points = 1000000000",
    );
    assert!(e.contains("10000"), "{e}");
    refused_key(
        &with_keys("grid-million", "grid_points = 1000000"),
        "grid_points",
    );
    refused_key(&with_keys("grid-small", "grid_points = 7"), "grid_points");
}

#[test]
fn item6_experiments_and_baseline_flights_are_bounded_before_flying() {
    // At 1e-6 rad/s one period lasts 73 days.
    let e = refused_key(
        &config("band-low", "band = [0.1, 20.0]", "band = [1e-6, 2e-6]"),
        "band = [1e-6, 2e-6]",
    );
    assert!(
        e.contains("longest experiment") && e.contains("3600"),
        "{e}"
    );
    // Several valid keys that together make experiments too long.
    refused_key(
        &with_keys("long-sum", "min_settle = 3000.0\nmin_window = 3000.0"),
        "band",
    );
    // A trajectory of a million seconds.
    let dir = config("trajectory", "duration = 20.0", "duration = 1e6");
    refused_cleanly(
        &dir,
        &["certify", "h.toml"],
        2,
        &["h.toml", "[[trajectories]] entry 1", "duration"],
    );
    // A trajectory within the time limit but with too many samples at certify's sample period
    // (the experiments themselves, at 10 rad/s and up, stay within the limits).
    let dir = config(
        "trajectory-samples",
        "band = [0.1, 20.0]",
        "band = [10.0, 20.0]\nsample_period = 1e-5",
    );
    let text = std::fs::read_to_string(dir.join("h.toml"))
        .unwrap()
        .replacen("duration = 20.0", "duration = 3000.0", 1);
    std::fs::write(dir.join("h.toml"), text).unwrap();
    refused_cleanly(
        &dir,
        &["certify", "h.toml"],
        2,
        &[
            "h.toml",
            "[[trajectories]] entry 1",
            "sample_period",
            "samples",
        ],
    );
    // The worst case of the whole run: 500 iterations of 20-minute experiments on six robots.
    refused_key(
        &with_keys(
            "budget",
            "max_iterations = 500\nsample_period = 0.001\nmin_settle = 1000.0",
        ),
        "max_iterations = 500",
    );
}

#[test]
fn item15_noise_beyond_the_amplitude_is_refused() {
    let e = refused_key(
        &config("noise", "noise_std = 0.01", "noise_std = 100.0"),
        "noise_std = 100:",
    );
    assert!(e.contains("amplitude"), "{e}");
    refused_key(
        &config("noise-negative", "noise_std = 0.01", "noise_std = -1e-3"),
        "noise_std",
    );
    refused_key(
        &config("noise-inf", "noise_std = 0.01", "noise_std = inf"),
        "noise_std",
    );
}

#[test]
fn item15_a_run_that_does_not_converge_certifies_nothing_and_exits_1() {
    // Noise within the range, but too much for 25 iterations.
    let dir = config("unconverged", "noise_std = 0.01", "noise_std = 0.3");
    let err = refused_cleanly(
        &dir,
        &["certify", "h.toml"],
        1,
        &["h.toml", "did not converge", "no certificate"],
    );
    assert!(err.contains("max_iterations"), "{err}");
    let out = shareguard()
        .current_dir(&dir)
        .args(["certify", "h.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("NOT converged"), "{text}");
    assert!(!text.contains("guaranteed"), "{text}");
    assert_eq!(
        text.matches("not certified (Algorithm 1 did not converge)")
            .count(),
        10,
        "{text}"
    );
    let out = shareguard()
        .current_dir(&dir)
        .args(["certify", "h.toml", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let error: serde_json::Value = serde_json::from_slice(&out.stderr).unwrap();
    assert_eq!(error["error"]["kind"], "not_converged", "{error}");
    assert_eq!(error["error"]["exit_code"], 1, "{error}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], false);
    assert!(v["not_certified_because"]
        .as_str()
        .unwrap()
        .contains("did not converge"));
    let certificates = v["certificates"].as_array().unwrap();
    assert_eq!(certificates.len(), 10);
    assert!(certificates.iter().all(|c| c["verdict"] == "not_certified"));
}

#[test]
fn item21_unrepresentable_noise_and_amplitudes_name_the_key() {
    refused_key(
        &config("noise-huge", "noise_std = 0.01", "noise_std = 1e300"),
        "noise_std = 1e300",
    );
    refused_key(
        &config("amplitude-huge", "amplitude = 1.0", "amplitude = 1e300"),
        "amplitude = 1e300",
    );
    refused_key(
        &config("amplitude-tiny", "amplitude = 1.0", "amplitude = 1e-300"),
        "amplitude = 1e-300",
    );
    refused_key(
        &with_keys("tolerance", "relative_tolerance = -1.0"),
        "relative_tolerance",
    );
}

#[test]
fn item21_a_source_the_estimator_cannot_use_is_named() {
    // |G_b| is 1e-300 times |G_a|: refused at load (the coefficient range) or, were it loaded,
    // by the estimator when the ratio overflows at the first experiment; either way the system
    // is named, never "source 0" (the estimator's own naming is unit-tested in core).
    let dir = temp_dir("tiny-gain");
    std::fs::write(
        dir.join("h.toml"),
        "[systems.a]\nnum = [1.0]\nden = [0.5, 1.0]\n[systems.b]\nnum = [1e-300]\nden = [0.2, 1.0]\n\
         [certify]\ntarget = \"a\"\nsources = [\"b\"]\nband = [0.1, 20.0]\nnoise_std = 0.0\namplitude = 1.0\n",
    )
    .unwrap();
    let err = refused_cleanly(&dir, &["certify", "h.toml"], 2, &["h.toml", "[systems.b]"]);
    assert!(!err.contains("source 0"), "{err}");
}

#[test]
fn item26_sources_are_distinct_and_not_the_target() {
    let e = refused_key(
        &config("twice", "\"bebop\"]", "\"bebop\", \"light\"]"),
        "sources",
    );
    assert!(e.contains("`light`") && e.contains("twice"), "{e}");
    let e = refused_key(
        &config("itself", "\"bebop\"]", "\"bebop\", \"target\"]"),
        "sources",
    );
    assert!(e.contains("`target`") && e.contains("target"), "{e}");
    // A long name is quoted short.
    let long = "n".repeat(10_000);
    let e = refused_key(
        &config(
            "long-twice",
            "sources = [",
            &format!("sources = [\"{long}\", \"{long}\", "),
        ),
        "sources",
    );
    assert!(e.len() < 400, "{} bytes", e.len());
    // At most 64 sources.
    let many = vec!["\"light\""; 65].join(", ");
    let e = refused_key(
        &config("many", "sources = [", &format!("sources = [{many}, ")),
        "sources",
    );
    assert!(e.contains("64"), "{e}");
    // The band is exactly two numbers, not the first two of three.
    refused_key(
        &config(
            "band-three",
            "band = [0.1, 20.0]",
            "band = [0.1, 20.0, 3.0]",
        ),
        "band = [0.1, 20, 3]",
    );
    refused_key(
        &config("band-one", "band = [0.1, 20.0]", "band = [0.1]"),
        "band",
    );
}

#[test]
fn item27_iteration_counts_are_consistent() {
    let e = refused_key(
        &with_keys("min-max", "min_iterations = 30\nmax_iterations = 10"),
        "min_iterations = 30",
    );
    assert!(e.contains("10"), "{e}");
    refused_key(
        &with_keys("max-zero", "max_iterations = 0"),
        "max_iterations",
    );
    // Convergence compares consecutive + 1 iterations: one iteration, or 25 consecutive ones
    // within 25, could never converge.
    refused_key(
        &with_keys("max-one", "max_iterations = 1"),
        "max_iterations = 1",
    );
    refused_key(
        &with_keys("consecutive-all", "consecutive = 25"),
        "consecutive = 25",
    );
    refused_key(
        &with_keys("max-huge", "max_iterations = 1000000"),
        "max_iterations",
    );
    refused_key(&with_keys("consecutive", "consecutive = 26"), "consecutive");
}

#[test]
fn seeds_and_delays_and_plot_names_are_checked_before_flying() {
    // A seed is any u64 TOML can write: a negative one is refused at its line.
    let dir = config("seed", "seed = 0", "seed = -1");
    refused_cleanly(&dir, &["certify", "h.toml"], 2, &["h.toml:", "u64"]);
    // A delay longer than the settle time leaves nothing but the transient to fit.
    let dir = config("delay", "delay = 0.1", "delay = 10.0");
    refused_cleanly(
        &dir,
        &["certify", "h.toml"],
        2,
        &["h.toml", "[systems.parrot] delay", "[certify] min_settle"],
    );
    // A system whose name would leave the plot folder: refused, and the folder is not created.
    let dir = config("escape", "[systems.bebop]", "[systems.\"x/../../escape\"]");
    let text = std::fs::read_to_string(dir.join("h.toml"))
        .unwrap()
        .replacen("\"bebop\"]", "\"x/../../escape\"]", 1);
    std::fs::write(dir.join("h.toml"), text).unwrap();
    refused_cleanly(
        &dir,
        &["certify", "h.toml", "--plot", "plots"],
        2,
        &["h.toml", "escape"],
    );
    assert!(!dir.join("plots").exists());
}

/// A lightly damped linear target (ζ = 0.01 at 3 rad/s) rings through the default 5 s settle, and
/// its first flight's fit carries harmonic content. The refusal names the settle time as the
/// fix, not the amplitude, since the simulated robots are linear, and it names no axis index.
#[test]
fn a_linear_target_that_rings_through_the_settle_is_refused_naming_the_settle_time() {
    let dir = temp_dir("certify-ringing-linear");
    std::fs::write(
        dir.join("h.toml"),
        "[systems.tgt]\nnum = [9]\nden = [1, 0.06, 9]\n[systems.src]\nnum = [1]\nden = [0.1, 1]\n\
         [[trajectories]]\nexpression = \"0.25*sin(1*t)\"\nduration = 30\n\
         [certify]\ntarget = \"tgt\"\nsources = [\"src\"]\nband = [0.1, 20.0]\nnoise_std = 0.01\n\
         amplitude = 1.0\nseed = 0\n",
    )
    .unwrap();
    let err = refused_cleanly(
        &dir,
        &["certify", "h.toml"],
        2,
        &[
            "[systems.tgt]",
            "settle's transient",
            "[certify] min_settle",
            "now 5 s",
        ],
    );
    assert!(!err.contains("lower the amplitude"), "{err}");
    assert!(!err.contains("axis 0"), "{err}");
}
