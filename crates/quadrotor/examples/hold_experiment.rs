//! The hold experiment on the fleet: for a few settle times, sup U_low (the upper value of |E_t,s|
//! on [0, ω_max]) per pair and axis, or why there is none:
//! `cargo run --release -p shareguard-quadrotor --example hold_experiment [-- OMEGA_MAX]`.

use shareguard::low_frequency::HoldPlan;
use shareguard_quadrotor::hold::{fly_hold, low_frequency_bound};
use shareguard_quadrotor::{fleet, Axis};

fn main() {
    let omega_max: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.3);
    let specs = fleet::fleet();
    for settle in [3.0, 5.0, 8.0, 12.0, 20.0] {
        let plan = HoldPlan::new(0.25, settle, omega_max, 0.01).unwrap();
        println!(
            "settle {settle} s: ramp {:.2} s, flight {:.2} s",
            plan.ramp_s, plan.duration_s
        );
        let flights: Vec<_> = specs
            .iter()
            .enumerate()
            .map(|(i, s)| fly_hold(s, &plan, 77 + i as u64).unwrap())
            .collect();
        for (spec, source) in specs.iter().zip(&flights).skip(1) {
            let sups: Vec<String> = Axis::ALL
                .iter()
                .map(|&axis| {
                    low_frequency_bound(&flights[0], source, axis, omega_max, 32)
                        .map(|b| format!("{:.4}", b.supremum()))
                        .unwrap_or_else(|e| e.to_string())
                })
                .collect();
            println!("  t vs {}: sup U_low x/y/z {}", spec.name, sups.join(" / "));
        }
    }
}
