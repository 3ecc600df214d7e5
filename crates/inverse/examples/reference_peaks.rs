//! Where a module's reference accelerates most (finite differences at 0.01 s), per trajectory:
//! `cargo run --release -p shareguard-inverse --example reference_peaks -- ROBOT SEED [quick]`.

use shareguard::trajectory::Onset;
use shareguard_inverse::transfer::paper_trajectory;
use shareguard_inverse::{train_robot, TrainingPlan};
use shareguard_quadrotor::{fleet, Axis};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let robot = args.get(1).map_or("s3", String::as_str);
    let seed: u64 = args.get(2).map_or(1, |s| s.parse().unwrap());
    let plan = if args.iter().any(|a| a == "quick") {
        TrainingPlan::quick()
    } else {
        TrainingPlan::default()
    };
    let module = train_robot(&fleet::robot(robot).unwrap(), &plan, seed, &|_| {}).unwrap();
    for k in 0..5 {
        let desired = paper_trajectory(k, 30.0, 0.01, Onset::FROM_HOVER);
        for axis in Axis::ALL {
            let r = module
                .reference(axis, &desired.axes[axis.index()], 0.01)
                .unwrap();
            let (i, a) = r
                .windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs() / 1e-4)
                .enumerate()
                .fold((0, 0.0), |m, (i, a)| if a > m.1 { (i, a) } else { m });
            let interior = r[300..r.len() - 300]
                .windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs() / 1e-4)
                .fold(0.0f64, f64::max);
            println!(
                "paper-{} {}: max |r''| {a:.2} m/s² at t = {:.2} s; interior {interior:.2}",
                k + 1,
                axis.name(),
                i as f64 * 0.01
            );
        }
    }
}
