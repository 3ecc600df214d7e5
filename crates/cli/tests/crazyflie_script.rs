//! The Crazyflie example script's own tests (`examples/crazyflie/test_fly_plan.py`, standard
//! library `unittest`, no cflib, radio or hardware), run with the Rust tests so that CI runs them.

#[test]
fn the_crazyflie_script_passes_its_tests_without_cflib() {
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/crazyflie");
    let out = std::process::Command::new("python3")
        .args(["-m", "unittest", "-q", "test_fly_plan"])
        .current_dir(&folder)
        .output()
        .expect("python3 runs (the CI machine has it)");
    let report = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{report}");
    assert!(report.contains("OK"), "{report}");
}
