//! Each robot's module on its own baseline over the paper's five test trajectories (30 s, started
//! from hover, or with `as-written` from t = 0; `SPLIT=1` splits ‖e‖₂ into the first 3 s and the
//! rest):
//! `cargo run --release -p shareguard-inverse --example self_improvement [-- quick as-written ROBOT…]`.

use std::time::Instant;

use shareguard::trajectory::Onset;
use shareguard_inverse::transfer::{paper_trajectory, relative_change, track};
use shareguard_inverse::{train_robot, TrainingPlan};
use shareguard_quadrotor::{fleet, Quadrotor};

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let onset = if std::env::args().any(|a| a == "as-written") {
        Onset::NONE
    } else {
        Onset::FROM_HOVER
    };
    let plan = if quick {
        TrainingPlan::quick()
    } else {
        TrainingPlan::default()
    };
    let only: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "quick" && a != "as-written")
        .collect();
    let mut all = Vec::new();
    for spec in fleet::fleet() {
        if !only.is_empty() && !only.contains(&spec.name) {
            continue;
        }
        let start = Instant::now();
        let module = train_robot(&spec, &plan, 1, &|_| {}).unwrap();
        let trained = start.elapsed().as_secs_f64();
        let mut changes = Vec::new();
        for k in 0..5 {
            let desired = paper_trajectory(k, 30.0, 0.01, onset);
            let mut q = Quadrotor::new(spec.clone(), 100 + k as u64).unwrap();
            let base = track(&mut q, None, &desired).unwrap();
            let with = track(&mut q, Some(&module), &desired).unwrap();
            changes.push(relative_change(with.error, base.error));
            if std::env::var("SPLIT").is_ok() {
                for (name, tr) in [("base", &base), ("with", &with)] {
                    let split = |lo: usize, hi: usize| -> Vec<f64> {
                        (0..3)
                            .map(|i| {
                                let e: f64 = (lo..hi)
                                    .map(|k| (tr.flight.output[i][k] - desired.axes[i][k]).powi(2))
                                    .sum();
                                (e * 0.01).sqrt()
                            })
                            .collect()
                    };
                    println!(
                        "    {name}: first 3 s {:.4?}, rest {:.4?}",
                        split(0, 300),
                        split(300, 3000)
                    );
                }
            }
            println!(
                "  {} paper-{}: baseline {:.4} [{:.4} {:.4} {:.4}] with {:.4} [{:.4} {:.4} {:.4}] ({:+.1} %)",
                spec.name, k + 1, base.error, base.axis_errors[0], base.axis_errors[1], base.axis_errors[2],
                with.error, with.axis_errors[0], with.axis_errors[1], with.axis_errors[2],
                100.0 * changes[k]
            );
        }
        let mean = changes.iter().sum::<f64>() / 5.0;
        all.push(mean);
        let v: Vec<String> = module
            .axes
            .iter()
            .map(|a| format!("{:.2e}/{}ep", a.validation_rmse_m, a.best_epoch))
            .collect();
        println!(
            "{}: trained in {trained:.2} s, validation rmse {v:?}, mean change {:+.1} %",
            spec.name,
            100.0 * mean
        );
    }
    println!(
        "mean over robots {:+.1} %",
        100.0 * all.iter().sum::<f64>() / all.len() as f64
    );
}
