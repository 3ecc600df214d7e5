//! The settle's transient in a joint flight's fit, per robot: the first flight of `reproduce`'s
//! round (x at Δ and 4Δ, y at 3Δ, z at 2Δ; Δ ≈ 2.5/4 rad/s) flown without sensor noise after
//! settles of 0.5 … 4 s (the first half fading in), each line's |Ĝ − Ĝ_20|/|Ĝ_20| against the
//! same flight after a 20 s settle: `cargo run --release -p shareguard-quadrotor --example
//! settle_bias`.

use shareguard::multisine::fit_multisine;
use shareguard_lti::Complex64;
use shareguard_quadrotor::fleet;
use shareguard_quadrotor::simulation::{Quadrotor, Reference3};
use shareguard_quadrotor::RobotSpec;

#[path = "common/round.rs"]
mod round;
use round::SAMPLE_PERIOD_S;

/// Every fitted line (x, y, z in turn) after `settle_s`, or `None` if the robot refused the
/// reference.
fn fitted(spec: &RobotSpec, settle_s: f64) -> Option<Vec<Complex64>> {
    let plan = round::flight([&[1.0, 4.0], &[3.0], &[2.0]], settle_s);
    let axes: [Vec<f64>; 3] =
        std::array::from_fn(|a| plan.faded_reference(a, 0.5 * settle_s).unwrap());
    let mut quadrotor = Quadrotor::new(spec.clone(), 3).unwrap();
    let flight = quadrotor
        .fly(&Reference3 {
            sample_period_s: SAMPLE_PERIOD_S,
            axes,
        })
        .ok()?;
    let fit = fit_multisine(&plan, &flight.output).unwrap();
    Some(
        fit.axes
            .iter()
            .flat_map(|a| a.samples.iter().map(|s| s.response()))
            .collect(),
    )
}

fn main() {
    println!("relative change of each line (x Δ, x 4Δ, y 3Δ, z 2Δ) against a 20 s settle, %:");
    for mut spec in fleet::fleet() {
        spec.position_noise_std_m = 0.0;
        let settled = fitted(&spec, 20.0).expect("the fleet flies the round's first flight");
        let row: Vec<String> = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0]
            .iter()
            .map(|&settle| match fitted(&spec, settle) {
                None => format!("{settle} s: refused"),
                Some(lines) => {
                    let changes: Vec<String> = lines
                        .iter()
                        .zip(&settled)
                        .map(|(g, h)| format!("{:.3}", 100.0 * ((g - h) / h).norm()))
                        .collect();
                    format!("{settle} s: {}", changes.join(" "))
                }
            })
            .collect();
        println!("{}: {}", spec.name, row.join(" | "));
    }
}
