//! How the module's window changes its accuracy and the s1/s2 transfers: trains the modules of
//! t, s1, s2 and s3 with a window of PAST and FUTURE samples STEP reference samples (10 ms) apart,
//! prints their validation errors, each of t's and s3's own-robot error ratios, and the s1/s2
//! modules on t against the paper's bound with the Ê* of the seed-0 reproduction (Table I):
//! `cargo run --release -p shareguard-inverse --example window_choice -- [PAST FUTURE STEP [SEED]]`
//! (default 20 10 5 1, the modules' window).

use shareguard::trajectory::Onset;
use shareguard_inverse::transfer::{paper_trajectory, track};
use shareguard_inverse::{train_robot, TrainingPlan};
use shareguard_lti::signal::two_norm;
use shareguard_quadrotor::{fleet, Quadrotor};

/// Ê* per axis of s1 and s2 from `shareguard reproduce` (seed 0).
const E_HAT: [[f64; 3]; 2] = [[0.0485, 0.0485, 0.0153], [0.0433, 0.0434, 0.0243]];

fn main() {
    let args: Vec<u64> = std::env::args()
        .skip(1)
        .map(|a| {
            a.parse()
                .expect("PAST FUTURE STEP [SEED] are whole numbers")
        })
        .collect();
    let arg = |i: usize, default: u64| args.get(i).copied().unwrap_or(default);
    let mut plan = TrainingPlan::default();
    plan.window.past = arg(0, 20) as usize;
    plan.window.future = arg(1, 10) as usize;
    plan.window.step = arg(2, 5) as usize;
    let seed = arg(3, 1);
    let modules: Vec<_> = ["t", "s1", "s2", "s3"]
        .iter()
        .map(|name| {
            let m = train_robot(&fleet::robot(name).unwrap(), &plan, seed, &|_| {}).unwrap();
            let mm: Vec<String> = m
                .axes
                .iter()
                .map(|a| format!("{:.1}", 1e3 * a.validation_rmse_m))
                .collect();
            println!("{name}: validation RMS error x/y/z {} mm", mm.join("/"));
            m
        })
        .collect();
    let (mut holds, mut own_t, mut own_s3) = (0, 0.0, 0.0);
    for k in 0..5 {
        let desired = paper_trajectory(k, 30.0, 0.01, Onset::FROM_HOVER);
        let norms: Vec<f64> = desired.axes.iter().map(|a| two_norm(a, 0.01)).collect();
        let mut t = Quadrotor::new(fleet::target(), 100 + k as u64).unwrap();
        let base = track(&mut t, None, &desired).unwrap();
        own_t += track(&mut t, Some(&modules[0]), &desired).unwrap().error / base.error / 5.0;
        let mut s3 = Quadrotor::new(fleet::robot("s3").unwrap(), 200 + k as u64).unwrap();
        let base_s3 = track(&mut s3, None, &desired).unwrap();
        own_s3 += track(&mut s3, Some(&modules[3]), &desired).unwrap().error / base_s3.error / 5.0;
        let mut line = format!("paper-{}:", k + 1);
        for s in 0..2 {
            let actual = track(&mut t, Some(&modules[s + 1]), &desired)
                .unwrap()
                .error;
            let bound = (0..3)
                .map(|i| (E_HAT[s][i] * norms[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            holds += usize::from(actual <= bound);
            line += &format!("  s{} on t {actual:.4} / bound {bound:.4}", s + 1);
        }
        println!("{line}");
    }
    println!(
        "own error / baseline: t {own_t:.3}, s3 {own_s3:.3}; the bound holds on {holds} of 10 s1/s2 pairs"
    );
}
