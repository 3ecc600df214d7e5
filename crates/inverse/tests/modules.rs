//! A module on its own robot and on another, and determinism.

use shareguard::trajectory::Onset;
use shareguard_inverse::transfer::{paper_trajectory, relative_change, track};
use shareguard_inverse::{module_file, train_robot, TrainingPlan};
use shareguard_quadrotor::{fleet, Quadrotor};

fn mean_change(robot: &str, module: &shareguard_inverse::InverseModule) -> f64 {
    let spec = fleet::robot(robot).unwrap();
    let changes: Vec<f64> = (0..5)
        .map(|k| {
            let desired = paper_trajectory(k, 30.0, 0.01, Onset::FROM_HOVER);
            let mut q = Quadrotor::new(spec.clone(), 10 + k as u64).unwrap();
            let base = track(&mut q, None, &desired).unwrap();
            let with = track(&mut q, Some(module), &desired).unwrap();
            relative_change(with.error, base.error)
        })
        .collect();
    changes.iter().sum::<f64>() / 5.0
}

#[test]
fn a_module_improves_its_own_robot_by_more_than_forty_percent() {
    // The reduced plan (120 s, 16 hidden units); the full one measures −96 % (t) and −97 % (s5)
    // in `shareguard reproduce` (seed 0).
    let plan = TrainingPlan::quick();
    for robot in ["t", "s5"] {
        let module = train_robot(&fleet::robot(robot).unwrap(), &plan, 2, &|_| {}).unwrap();
        let change = mean_change(robot, &module);
        assert!(change < -0.4, "{robot}: {change}");
    }
}

#[test]
fn training_is_deterministic_in_the_seed() {
    let mut plan = TrainingPlan::quick();
    plan.excitation.seconds = 60.0;
    plan.config.max_epochs = 5;
    let spec = fleet::robot("s2").unwrap();
    let a = train_robot(&spec, &plan, 4, &|_| {}).unwrap();
    let b = train_robot(&spec, &plan, 4, &|_| {}).unwrap();
    assert_eq!(module_file::to_bytes(&a), module_file::to_bytes(&b));
    let c = train_robot(&spec, &plan, 5, &|_| {}).unwrap();
    assert_ne!(a.axes[0].weights, c.axes[0].weights);
}

#[test]
fn a_slow_robots_module_amplifies_the_reference() {
    // Fig. 3's mechanism: R_s5's inverse asks for more than y_d; R_t's for a little more.
    let plan = TrainingPlan::quick();
    let s5 = train_robot(&fleet::robot("s5").unwrap(), &plan, 3, &|_| {}).unwrap();
    let t = train_robot(&fleet::robot("t").unwrap(), &plan, 3, &|_| {}).unwrap();
    let desired = paper_trajectory(2, 30.0, 0.01, Onset::FROM_HOVER);
    let peak = |v: &[f64]| v[500..].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let y = shareguard_quadrotor::Axis::Y;
    let from_s5 = s5.reference(y, &desired.axes[1], 0.01).unwrap();
    let from_t = t.reference(y, &desired.axes[1], 0.01).unwrap();
    let (d, a5, at) = (peak(&desired.axes[1]), peak(&from_s5), peak(&from_t));
    assert!(a5 > 1.5 * d, "s5: {a5} vs {d}");
    assert!(at > d && at < a5, "t: {at}, s5: {a5}, y_d: {d}");
}
