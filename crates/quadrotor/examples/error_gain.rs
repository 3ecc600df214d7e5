//! |E_t,s(jω)| = |Ĝ_t/Ĝ_s − 1| on x, y and z from long sinusoid experiments (40 s settle, 40 s fitted)
//! and from Algorithm 1's short ones (as `reproduce` runs them), at the test trajectories' and the
//! band edges' frequencies (2 rad/s, the paper's; 2.5 rad/s, `reproduce`'s W):
//! `cargo run --release -p shareguard-quadrotor --example error_gain [-- s1 s2]`.

use shareguard::experiment::DurationPolicy;
use shareguard_quadrotor::identification::{measure_point, LONG_EXPERIMENT, REPRODUCE_EXPERIMENT};
use shareguard_quadrotor::{fleet, Axis};

fn main() {
    let sources: Vec<String> = std::env::args().skip(1).collect();
    let sources = if sources.is_empty() {
        vec!["s1".to_string(), "s2".to_string()]
    } else {
        sources
    };
    let target = fleet::target();
    let long = LONG_EXPERIMENT;
    let short = REPRODUCE_EXPERIMENT;
    for name in &sources {
        let Some(source) = fleet::robot(name) else {
            eprintln!("unknown robot {name}");
            std::process::exit(2);
        };
        for axis in Axis::ALL {
            for omega in [0.557, 1.087, 1.342, 1.652, 1.69, 1.783, 1.957, 2.0, 2.5] {
                let gain = |policy: &DurationPolicy| {
                    let plan = policy.plan(omega, 0.25);
                    let t = measure_point(&target, axis, &plan, 1).unwrap().response();
                    let s = measure_point(&source, axis, &plan, 2).unwrap().response();
                    (t / s - 1.0).norm()
                };
                println!(
                    "{name} {} ω = {omega}: |E| long {:.4}, short {:.4}",
                    axis.name(),
                    gain(&long),
                    gain(&short)
                );
            }
        }
    }
}
