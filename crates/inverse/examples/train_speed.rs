//! Training time of one axis against three axes in parallel:
//! `cargo run --release -p shareguard-inverse --example train_speed`.

use std::time::Instant;

use rayon::prelude::*;
use shareguard_inverse::{dataset, train_axis, TrainingPlan};
use shareguard_quadrotor::{fleet, Axis};

fn main() {
    let plan = TrainingPlan::default();
    let spec = fleet::robot("t").unwrap();
    let start = Instant::now();
    let data = dataset::collect(&spec, &plan.excitation, 1).unwrap();
    println!(
        "flight of {} s: {:.3} s",
        data.seconds(),
        start.elapsed().as_secs_f64()
    );
    let start = Instant::now();
    let m = train_axis(&data, Axis::X, &plan, 1).unwrap();
    println!(
        "x alone: {:.3} s ({} epochs)",
        start.elapsed().as_secs_f64(),
        m.epochs
    );
    let start = Instant::now();
    let ms: Vec<_> = Axis::ALL
        .par_iter()
        .map(|&a| train_axis(&data, a, &plan, 1).unwrap())
        .collect();
    let epochs: Vec<usize> = ms.iter().map(|m| m.epochs).collect();
    println!(
        "x, y, z on {} threads: {:.3} s ({epochs:?} epochs)",
        rayon::current_num_threads(),
        start.elapsed().as_secs_f64()
    );
}
