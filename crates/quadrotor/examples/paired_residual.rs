//! The local residual behind a fitted line's standard error, per robot and for a pair: on the
//! second flight of `reproduce`'s first round (x at 2Δ; y at Δ and 4Δ; z at 3Δ; Δ ≈ 2.5/4 rad/s,
//! 3 s settle), the y output's residual at the four free lines nearest y's top line (5Δ … 8Δ)
//! against white noise (lines 25Δ … 40Δ), for the target alone, a source alone, both as the
//! separate delta method adds them, and their combination D_t − R·D_s (R = Y_t/Y_s at the line),
//! the error of Ĝ_s⁻¹Ĝ_t − 1 (`shareguard::experiment::paired_standard_error`). Six noise seeds:
//! `cargo run --release -p shareguard-quadrotor --example paired_residual`.

use shareguard_lti::Complex64;
use shareguard_quadrotor::fleet;
use shareguard_quadrotor::simulation::{Quadrotor, Reference3};

#[path = "common/round.rs"]
mod round;
use round::SAMPLE_PERIOD_S;

const SETTLE_S: f64 = 3.0;

/// The residual's sinusoid at lines 0 … 40 of the window (whole periods of every line, so the
/// excited lines hold the response and the others what the linear fit leaves).
fn lines(output: &[f64], first: usize, delta: f64) -> Vec<Complex64> {
    (0..=40)
        .map(|j| {
            let w = j as f64 * delta;
            let sum: Complex64 = output
                .iter()
                .enumerate()
                .map(|(k, v)| {
                    let t = (first + k) as f64 * SAMPLE_PERIOD_S;
                    Complex64::new((w * t).sin(), (w * t).cos()) * *v
                })
                .sum();
            sum * 2.0 / output.len() as f64
        })
        .collect()
}

fn main() {
    let plan = round::flight([&[2.0], &[1.0, 4.0], &[3.0]], SETTLE_S);
    let references: [Vec<f64>; 3] =
        std::array::from_fn(|a| plan.faded_reference(a, 0.5 * SETTLE_S).unwrap());
    let first = (SETTLE_S / SAMPLE_PERIOD_S).round() as usize;
    let count = plan.sample_count().unwrap();
    let resolution = plan.resolution_rad_s();
    let specs = fleet::fleet();
    let local = |f: &dyn Fn(usize) -> f64| (5..=8).map(f).sum::<f64>() / 4.0;
    let white = |v: &[Complex64]| (25..=40).map(|j| v[j].norm_sqr()).sum::<f64>() / 16.0;
    println!("local content / white noise at y's top line (4Δ):");
    for seed in 0..6u64 {
        let y_lines = |robot: usize| {
            let mut quadrotor =
                Quadrotor::new(specs[robot].clone(), seed * 10 + robot as u64).unwrap();
            let flight = quadrotor
                .fly(&Reference3 {
                    sample_period_s: SAMPLE_PERIOD_S,
                    axes: references.clone(),
                })
                .unwrap();
            lines(&flight.output[1][first..count], first, resolution)
        };
        let target = y_lines(0);
        for source in 1..=3 {
            let s = y_lines(source);
            let r = target[4] / s[4];
            let (wt, ws) = (white(&target), white(&s));
            let paired_white = wt + r.norm_sqr() * ws;
            let (lt, ls) = (
                local(&|j| target[j].norm_sqr()),
                local(&|j| s[j].norm_sqr()),
            );
            let combined = local(&|j| (target[j] - r * s[j]).norm_sqr());
            println!(
                "seed {seed} t/s{source}: |E| {:.4}; target {:.1}, source {:.1}, separate {:.1}, pair {:.1}",
                (r - 1.0).norm(),
                lt / wt,
                ls / ws,
                (lt + r.norm_sqr() * ls) / paired_white,
                combined / paired_white
            );
        }
    }
}
