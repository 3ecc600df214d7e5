//! The hold experiment on the fleet: for a few settle times, whether each robot's flight passes
//! the settle check (with, per axis, the offset allowance a — the tail's extrapolated remainder
//! where the drift was read as a decaying tail) and the supremum of U_low (the upper value of
//! |E_t,s| on [0, ω_max]) of the target against each source:
//! `cargo run --release -p shareguard-quadrotor --example hold_experiment [-- OMEGA_MAX]`.

use shareguard::low_frequency::{HoldPlan, LowFrequencyBound};
use shareguard_quadrotor::fleet;
use shareguard_quadrotor::hold::fly_hold;

fn main() {
    let omega_max: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(0.3);
    let specs = fleet::fleet();
    for settle in [3.0, 5.0, 8.0, 12.0, 20.0, 30.0] {
        let plan = HoldPlan::new(0.25, settle, omega_max, 0.01).unwrap();
        println!(
            "settle {settle} s: ramp {:.2} s, flight {:.2} s",
            plan.ramp_s, plan.duration_s
        );
        let flights: Vec<_> = specs
            .iter()
            .enumerate()
            .map(|(i, s)| fly_hold(s, &plan, omega_max, 32, 77 + i as u64))
            .collect();
        for (spec, f) in specs.iter().zip(&flights) {
            match f {
                Err(e) => println!("  {}: {e}", spec.name),
                Ok(flight) => {
                    let allowances: Vec<String> = flight
                        .responses
                        .iter()
                        .map(|r| {
                            let kind = if r.settled.tail.is_some() {
                                "tail"
                            } else {
                                "flat"
                            };
                            format!("{:.2e} m ({kind})", r.settled.offset_allowance)
                        })
                        .collect();
                    println!(
                        "  {}: passes; a x/y/z {}",
                        spec.name,
                        allowances.join(" / ")
                    );
                }
            }
        }
        let Ok(target) = &flights[0] else { continue };
        for (spec, f) in specs.iter().zip(&flights).skip(1) {
            let Ok(source) = f else { continue };
            let sups: Vec<String> = (0..3)
                .map(|a| {
                    LowFrequencyBound::new(&target.responses[a], &source.responses[a])
                        .map(|b| format!("{:.4}", b.supremum()))
                        .unwrap_or_else(|e| e.to_string())
                })
                .collect();
            println!("  t vs {}: sup U_low x/y/z {}", spec.name, sups.join(" / "));
        }
    }
}
