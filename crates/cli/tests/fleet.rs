//! End-to-end test of `shareguard fleet --quick`.

mod common;

use common::{json_of, shareguard, temp_dir};

#[test]
fn quick_fleet_json_and_plots() {
    let plots = temp_dir("fleet");
    let v = json_of(
        shareguard()
            .args(["fleet", "--quick", "--json", "--seed", "2", "--plot"])
            .arg(&plots),
    );
    let responses = v["responses"].as_array().unwrap();
    assert_eq!(responses.len(), 18);
    for r in responses {
        for key in [
            "robot",
            "axis",
            "bandwidth_rad_s",
            "max_harmonic_ratio_0_05_to_2",
            "model",
            "samples",
        ] {
            assert!(r.get(key).is_some(), "missing {key}");
        }
        assert!(r["max_harmonic_ratio_0_05_to_2"].as_f64().unwrap() < 0.03);
    }
    let suprema = v["band_suprema"].as_array().unwrap();
    assert_eq!(suprema.len(), 15);
    let sup = |source: &str, axis: &str| {
        suprema
            .iter()
            .find(|e| e["source"] == source && e["axis"] == axis.to_uppercase())
            .unwrap()["fitted"]
            .as_f64()
            .unwrap()
    };
    for axis in ["x", "y"] {
        assert!(sup("s3", axis) > 10.0 * sup("s1", axis).max(sup("s2", axis)));
    }
    for axis in ["x", "y", "z"] {
        assert!(plots.join(format!("fleet_bode_{axis}.svg")).exists());
    }
}
