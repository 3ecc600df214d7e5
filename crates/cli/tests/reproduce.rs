//! `shareguard reproduce --quick`: the whole pipeline, its files, its JSON keys and determinism.

mod common;

use common::{shareguard, stdout_of, temp_dir};

#[test]
fn quick_reproduction_is_complete_and_deterministic() {
    let run = |name: &str| {
        let dir = temp_dir(name);
        let out = stdout_of(
            shareguard()
                .args(["reproduce", "--quick", "--json", "--seed", "1", "--out"])
                .arg(&dir),
        );
        (dir, out)
    };
    let (dir, first) = run("reproduce-a");
    let v: serde_json::Value = serde_json::from_str(&first).unwrap();
    let e = |s: &str, a: &str| v["table1"][s][a]["e_hat"].as_f64().unwrap();
    for s in ["s1", "s2", "s3", "s4", "s5"] {
        for a in ["x", "y", "z"] {
            assert!(e(s, a) > 0.0 && e(s, a).is_finite(), "{s} {a}");
        }
    }
    // The Parrots' modules are far from the Crazyflie's inverse on x and y, the Crazyflies' close.
    for a in ["x", "y"] {
        assert!(
            e("s3", a) > 5.0 * e("s1", a),
            "{a}: {} vs {}",
            e("s3", a),
            e("s1", a)
        );
    }
    let table2 = v["table2"].as_array().unwrap();
    assert_eq!(table2.len(), 5);
    for (k, row) in table2.iter().enumerate() {
        assert_eq!(row["trajectory"], format!("paper-{}", k + 1));
        for s in ["s1", "s2", "s3", "s4", "s5"] {
            let c = &row["sources"][s];
            let (actual, bound, baseline) = (
                c["actual"].as_f64().unwrap(),
                c["bound"].as_f64().unwrap(),
                c["baseline"].as_f64().unwrap(),
            );
            assert!(actual > 0.0 && bound > 0.0 && baseline > 0.0);
            assert_eq!(c["guaranteed"].as_bool().unwrap(), bound < baseline);
            // e* = (Σ_axes (Ê*_axis ‖y_d,axis‖₂)²)^½ on the flown y_d (with its onset).
            let expected = ["x", "y", "z"]
                .iter()
                .map(|a| (e(s, a) * row["desired_norm"][a].as_f64().unwrap()).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                (bound - expected).abs() < 1e-12 * expected,
                "{s}: {bound} vs {expected}"
            );
            // The start from hover only removes y_d's first seconds: the bound as written is larger.
            let written = &v["table2_as_written"][k]["sources"][s];
            assert_eq!(
                written["bound_holds"].as_bool(),
                Some(written["actual"].as_f64().unwrap() <= written["bound"].as_f64().unwrap())
            );
            assert!(written["bound"].as_f64().unwrap() > bound, "{s}");
        }
        // The similar robots' modules help the target; the Parrots' bounds exceed the baseline.
        let s1 = &row["sources"]["s1"];
        assert!(s1["actual"].as_f64().unwrap() < s1["baseline"].as_f64().unwrap());
        assert_eq!(row["sources"]["s3"]["guaranteed"], false);
    }
    let asym = &v["asymmetry"];
    assert!(asym["source_on_target_change"]
        .as_f64()
        .unwrap()
        .is_finite());
    assert!(asym["target_on_source_change"]
        .as_f64()
        .unwrap()
        .is_finite());
    let seconds = v["target_seconds"].as_f64().unwrap();
    assert!(seconds > 0.0 && seconds < 400.0, "{seconds}");
    for a in ["x", "y", "z"] {
        let n = v["iterations"][a].as_u64().unwrap();
        assert!((1..=6).contains(&n), "{a}: {n}");
    }
    let t = v["own_robot"]["t"]["mean_change"].as_f64().unwrap();
    assert!(t < -0.4, "t's own module: {t}");
    for f in [
        "report.md",
        "table1.csv",
        "table2.csv",
        "table1.json",
        "table2.json",
        "asymmetry.csv",
        "fig3_asymmetry.svg",
        "modules/s5.safetensors",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert_eq!(v["onset"]["hold_s"], 1.0);
    assert_eq!(v["onset"]["ramp_s"], 6.0);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("Table II") && report.contains("(0.144 / 0.358)"));
    assert!(
        report.contains("As written from t = 0") && report.contains("How the test flights start")
    );
    let csv = std::fs::read_to_string(dir.join("table2.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 25);

    // The library call, in this process, is the same run: the same JSON, the same files (the
    // report differing only in the folder it names and its timings).
    let options = shareguard_reproduce::Options {
        out: dir.to_path_buf(),
        quick: true,
        seed: 1,
    };
    let library = shareguard_reproduce::reproduce(&options, &shareguard_reproduce::Silent).unwrap();
    let second = serde_json::to_string_pretty(&library.result).unwrap();
    assert!(first.trim_end() == second, "the CLI and the library differ");
    for (name, bytes) in &library.files {
        let written = std::fs::read(dir.join(name)).unwrap();
        if name.ends_with("report.md") {
            let untimed = |text: &[u8]| -> String {
                let text = String::from_utf8_lossy(text);
                let end = text.find("## Wall time").unwrap_or(text.len());
                text[..end].to_string()
            };
            assert_eq!(untimed(&written), untimed(bytes), "report.md");
        } else if !name.ends_with("timings.json") {
            assert!(&written == bytes, "{} differs", name.display());
        }
    }
}
