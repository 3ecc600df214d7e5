//! Issue 11 ("Hostile input"), the `analyze` items: each reproducing input is refused with exit 2
//! and one line naming the file and key (or the flag), within the memory budget, changing no file.

mod common;

use common::{json_of, refused_cleanly, shareguard, temp_dir, TempDir};

/// The F: a delayed first-order target and a faster source.
const F: &str = "[systems.t]\nnum = [1.0]\nden = [0.5, 1.0]\ndelay = 0.05\n\
                 [systems.s]\nnum = [1.0]\nden = [0.2, 1.0]\n";

/// A fresh folder holding `F.toml` = F followed by `extra`.
fn folder(name: &str, extra: &str) -> TempDir {
    let dir = temp_dir(name);
    std::fs::write(dir.join("F.toml"), format!("{F}{extra}")).unwrap();
    dir
}

fn with_target(extra: &str) -> String {
    format!("[analyze]\ntarget = \"t\"\n{extra}")
}

/// (x + 1)^n, highest power first, as TOML floats.
fn binomial(n: usize) -> String {
    let mut c = vec![1.0f64];
    for _ in 0..n {
        let mut next = vec![1.0; c.len() + 1];
        for k in 1..c.len() {
            next[k] = c[k - 1] + c[k];
        }
        c = next;
    }
    let items: Vec<String> = c.iter().map(|x| format!("{x:.1}")).collect();
    format!("[{}]", items.join(", "))
}

#[test]
fn item_1_bands_beyond_the_frequency_limits_are_refused_not_a_panic() {
    let dir = folder("h1", &with_target(""));
    for band in ["1e200:1e201", "1e300:1e301", "1e307:1.7e308"] {
        refused_cleanly(
            &dir,
            &["analyze", "F.toml", "--band", band],
            2,
            &["--band", band, "1e9"],
        );
    }
    let dir = folder("h1toml", &with_target("band = [1e200, 1e201]\n"));
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [analyze] band", "1e200", "1e9"],
    );
    // The widest valid band still gives a finite supremum.
    let dir = folder("h1wide", &with_target(""));
    let v = json_of(
        shareguard()
            .current_dir(&dir)
            .args(["analyze", "F.toml", "--band", "1e-6:1e9", "--json"]),
    );
    assert!(v["pairs"][0]["band_sup"]["value"]
        .as_f64()
        .unwrap()
        .is_finite());
}

#[test]
fn items_2_and_4_trajectory_durations_and_sample_periods_are_bounded() {
    let dir = folder(
        "h2",
        &with_target("[[trajectories]]\nexpression = \"sin(t)\"\nduration = 1e9\n"),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [[trajectories]] entry 1 duration", "1e9", "3600"],
    );
    let dir = folder(
        "h4",
        &with_target("[[trajectories]]\nexpression = \"sin(t)\"\nduration = 1e5\n"),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["entry 1 duration", "3600"],
    );
    let dir = folder("h2flags", &with_target(""));
    let cases: [(&[&str], &[&str]); 4] = [
        (
            &[
                "--trajectory",
                "sin(t)",
                "--duration",
                "10",
                "--sample-period",
                "1e-12",
            ],
            &["--sample-period", "1e-12", "1e-6"],
        ),
        (
            &["--trajectory", "sin(t)", "--duration", "1e6"],
            &["--duration", "3600"],
        ),
        (
            &["--trajectory", "sin(t)", "--sample-period", "1e-8"],
            &["--sample-period", "1e-8"],
        ),
        // 3000 s at 1 ms: 3e6 samples, beyond the 2e6 of one signal.
        (
            &[
                "--trajectory",
                "sin(t)",
                "--duration",
                "3000",
                "--sample-period",
                "0.001",
            ],
            &["--sample-period", "samples", "2000000"],
        ),
    ];
    for (flags, needles) in cases {
        let mut args = vec!["analyze", "F.toml"];
        args.extend_from_slice(flags);
        refused_cleanly(&dir, &args, 2, needles);
    }
    // The file's key, not the flag, when the value comes from the file (item 24).
    let dir = folder(
        "h2key",
        &with_target(
            "sample_period = 1e-9\n[[trajectories]]\nexpression = \"sin(t)\"\nduration = 10\n",
        ),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [analyze] sample_period", "1e-9"],
    );
}

#[test]
fn item_8_devices_and_fifos_are_refused_without_reading() {
    let dir = temp_dir("h8");
    refused_cleanly(
        &dir,
        &["analyze", "/dev/zero"],
        2,
        &["/dev/zero", "regular file"],
    );
    // The FIFO lives outside the checked folder: reading it to hash the folder would block.
    let fifos = temp_dir("h8fifo");
    let fifo = fifos.join("config.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let path = fifo.to_str().unwrap();
    refused_cleanly(&dir, &["analyze", path], 2, &[path, "regular file"]);
}

#[test]
fn item_9_expressions_beyond_the_term_limit_are_refused() {
    // 200 000 terms (1.4 MB, under the file-size limit).
    let expression = vec!["sin(t)"; 200_000].join("+");
    let dir = folder(
        "h9",
        &with_target(&format!(
            "[[trajectories]]\nexpression = \"{expression}\"\nduration = 10\n"
        )),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [[trajectories]] entry 1 expression", "1000 terms"],
    );
}

#[test]
fn item_14_system_names_that_leave_the_plot_folder_are_refused() {
    let dir = folder(
        "h14",
        &format!(
            "[systems.\"x/../../../escape\"]\nnum = [1.0]\nden = [1.0, 1.0]\n{}",
            with_target("")
        ),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml", "--plot", "plots"],
        2,
        &["F.toml: [systems.\"x/../../../escape\"]", "not allowed"],
    );
    assert!(!dir.join("plots").exists());
    // certify loads systems through the same file type: refused the same way.
    refused_cleanly(
        &dir,
        &["certify", "F.toml"],
        2,
        &["F.toml: [systems.\"x/../../../escape\"]"],
    );
}

#[test]
fn item_18_unrepresentable_coefficients_delays_and_amplitudes_are_refused() {
    let cases = [
        (
            "[systems.u]\nnum = [1e300]\nden = [1e-300, 1.0]\n",
            "[systems.u] num",
            "1e300",
        ),
        (
            "[systems.u]\nnum = [1.0]\nden = [1e-300, 1.0]\n",
            "[systems.u] den",
            "1e-300",
        ),
        (
            "[systems.u]\nnum = [1e100]\nden = [1e-100, 1.0]\n",
            "[systems.u] den",
            "span",
        ),
        (
            "[systems.u]\nnum = [1.0]\nden = [1.0, 1.0]\ndelay = 1e300\n",
            "[systems.u] delay",
            "1000 s",
        ),
    ];
    for (k, (system, key, needle)) in cases.into_iter().enumerate() {
        let dir = folder(&format!("h18-{k}"), &format!("{system}{}", with_target("")));
        refused_cleanly(
            &dir,
            &["analyze", "F.toml"],
            2,
            &[&format!("F.toml: {key}"), needle],
        );
    }
    let dir = folder("h18traj", &with_target(""));
    refused_cleanly(
        &dir,
        &["analyze", "F.toml", "--trajectory", "1e200*sin(t)"],
        2,
        &["--trajectory", "amplitude 1e200", "1e6"],
    );
}

#[test]
fn item_18_no_infinity_or_nan_reaches_the_report() {
    // The largest systems the limits allow: every reported number is finite or null with a reason.
    let dir = folder(
        "h18big",
        &format!(
            "[systems.u]\nnum = [1e150]\nden = [1e120, 1e100]\n{}",
            with_target("band = [1e-6, 1e9]\nsources = [\"u\", \"s\"]\n")
        ),
    );
    let out = shareguard()
        .current_dir(&dir)
        .args([
            "analyze",
            "F.toml",
            "--trajectory",
            "1e6*sin(1e3*t)",
            "--duration",
            "1",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    for bad in ["inf", "NaN"] {
        assert!(!text.contains(bad), "`{bad}` in:\n{text}");
    }
    let v = json_of(shareguard().current_dir(&dir).args([
        "analyze",
        "F.toml",
        "--json",
        "--trajectory",
        "1e6*sin(1e3*t)",
        "--duration",
        "1",
    ]));
    // serde_json writes inf and NaN as null: every null value must come with its reason. A norm
    // that is not finite says why; a missing band supremum or baseline error too.
    for pair in v["pairs"].as_array().unwrap() {
        let band = &pair["band_sup"];
        assert!(
            band["value"].is_number() || band["reason"].is_string(),
            "{band}"
        );
        for t in pair["trajectories"].as_array().unwrap() {
            assert!(t["desired_norm"].is_number(), "{t}");
            assert!(
                t["baseline_error"].is_number()
                    || !t["unrepresentable"].as_array().unwrap().is_empty(),
                "{t}"
            );
        }
        for key in ["hinf_norm", "reverse_hinf_norm"] {
            let norm = &pair[key];
            assert!(
                norm["status"] == "finite" && norm["value"].is_number()
                    || norm["status"] == "infinite" && norm["reason"].is_string(),
                "{norm}"
            );
        }
    }
}

#[test]
fn item_19_degree_cap_and_ill_conditioned_systems() {
    let dir = folder(
        "h19",
        &format!(
            "[systems.u]\nnum = [1.0]\nden = {}\n{}",
            binomial(100),
            with_target("")
        ),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [systems.u] den", "101 coefficients", "40"],
    );
    // (s+1)^30 against itself: δ_ν = 0 with the winding condition, and a warning, not silence.
    let dir = temp_dir("h19same");
    let den = binomial(30);
    std::fs::write(
        dir.join("same.toml"),
        format!(
            "[systems.t]\nnum = [1.0]\nden = {den}\n[systems.s]\nnum = [1.0]\nden = {den}\n\
             [analyze]\ntarget = \"t\"\n"
        ),
    )
    .unwrap();
    let v = json_of(
        shareguard()
            .current_dir(&dir)
            .args(["analyze", "same.toml", "--json"]),
    );
    let pair = &v["pairs"][0];
    assert_eq!(
        pair["nu_gap"].as_f64(),
        Some(0.0),
        "{}",
        pair["nu_gap_detail"]
    );
    assert_eq!(pair["nu_gap_detail"]["winding_condition"], true);
    let warnings = pair["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("ill-conditioned")),
        "{warnings:?}"
    );
    let text = common::stdout_of(
        shareguard()
            .current_dir(&dir)
            .args(["analyze", "same.toml"]),
    );
    assert!(
        text.contains("warning: the poles of `t` are ill-conditioned"),
        "{text}"
    );
    assert!(!text.contains("winding-number condition fails"), "{text}");
}

#[test]
fn item_20_a_zero_system_names_its_key() {
    let dir = folder(
        "h20",
        &format!(
            "[systems.u]\nnum = [0.0]\nden = [1.0, 1.0]\n{}",
            with_target("")
        ),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [systems.u] num", "identically zero"],
    );
}

#[test]
fn item_22_a_trajectory_whose_samples_overflow_names_the_trajectory() {
    let dir = folder("h22", &with_target(""));
    refused_cleanly(
        &dir,
        &[
            "analyze",
            "F.toml",
            "--trajectory",
            "1e308*sin(t)+1e308*sin(t)",
        ],
        2,
        &["--trajectory", "column 1", "amplitude"],
    );
    let dir = folder(
        "h22toml",
        &with_target("[[trajectories]]\nexpression = \"sin(t) + 1e308*sin(t)\"\nduration = 10\n"),
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml"],
        2,
        &["F.toml: [[trajectories]] entry 1 expression", "column 10"],
    );
}

#[test]
fn item_24_file_values_name_the_files_key() {
    let cases = [
        ("pade_order = 0\n", "F.toml: [analyze] pade_order = 0"),
        (
            "sample_period = 0.0\n",
            "F.toml: [analyze] sample_period = 0:",
        ),
        (
            "sample_period = 20.0\n[[trajectories]]\nexpression = \"sin(t)\"\nduration = 10\n",
            "F.toml: [analyze] sample_period = 20",
        ),
    ];
    for (k, (extra, needle)) in cases.into_iter().enumerate() {
        let dir = folder(&format!("h24-{k}"), &with_target(extra));
        let err = refused_cleanly(&dir, &["analyze", "F.toml"], 2, &[needle]);
        assert!(!err.contains("--"), "names a flag: {err}");
    }
    let dir = folder("h24flag", &with_target(""));
    refused_cleanly(
        &dir,
        &["analyze", "F.toml", "--pade-order", "0"],
        2,
        &["--pade-order = 0"],
    );
}

#[test]
fn item_26_bands_of_three_numbers_and_repeated_sources_are_refused() {
    let cases = [
        (
            "band = [1, 2, 3]\n",
            &["F.toml: [analyze] band", "3 number(s)", "exactly two"][..],
        ),
        (
            "band = [1.0]\n",
            &["F.toml: [analyze] band", "exactly two"][..],
        ),
        (
            "sources = [\"t\", \"s\"]\n",
            &["F.toml: [analyze] sources", "`t` is the target"][..],
        ),
        (
            "sources = [\"s\", \"s\"]\n",
            &["F.toml: [analyze] sources", "`s` is listed twice"][..],
        ),
    ];
    for (k, (extra, needles)) in cases.into_iter().enumerate() {
        let dir = folder(&format!("h26-{k}"), &with_target(extra));
        refused_cleanly(&dir, &["analyze", "F.toml"], 2, needles);
    }
    let dir = folder("h26flags", &with_target(""));
    refused_cleanly(
        &dir,
        &["analyze", "F.toml", "--source", "t"],
        2,
        &["--source", "`t` is the target"],
    );
    refused_cleanly(
        &dir,
        &["analyze", "F.toml", "--source", "s", "--source", "s"],
        2,
        &["--source", "listed twice"],
    );
}

#[test]
fn item_27_duration_without_a_trajectory_is_refused_not_ignored() {
    let dir = folder("h27", &with_target(""));
    refused_cleanly(
        &dir,
        &["analyze", "F.toml", "--duration", "5"],
        2,
        &["--duration 5", "--trajectory"],
    );
}

#[test]
fn what_was_right_stays_right() {
    // F itself, with a trajectory at the defaults: exit 0, the first-order pair's known norms.
    let dir = folder("hok", &with_target(""));
    let v = json_of(shareguard().current_dir(&dir).args([
        "analyze",
        "F.toml",
        "--json",
        "--trajectory",
        "0.25*sin(1.1*t)",
    ]));
    let pair = &v["pairs"][0];
    assert!(pair["warnings"].as_array().unwrap().is_empty());
    assert!(pair["trajectories"][0]["bound"]
        .as_f64()
        .unwrap()
        .is_finite());
    assert_eq!(pair["trajectories"][0]["duration_s"].as_f64(), Some(20.0));
}
