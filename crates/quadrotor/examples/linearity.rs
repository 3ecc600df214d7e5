//! Where the per-axis linear behaviour (assumption A2) breaks: every robot flies A sin(ωt) on x and
//! on z for amplitudes A and frequencies ω beyond the envelope (flown unchecked), and the table gives
//! the harmonic content of the response (2ω and 3ω, relative to the fundamental), the gain |G(jω)|
//! relative to its value at A = 0.1 m, the largest tilt and the fraction of controller updates with a
//! saturated rotor. `*` marks references the envelope refuses.
//!
//! cargo run --release -p shareguard-quadrotor --example linearity

use rayon::prelude::*;
use shareguard::experiment::fit_response;
use shareguard_quadrotor::fleet;
use shareguard_quadrotor::identification::{derive_seed, experiment_policy};
use shareguard_quadrotor::simulation::{Axis, Quadrotor, Reference3};

const AMPLITUDES_M: [f64; 4] = [0.1, 0.25, 0.5, 1.0];
const OMEGAS_RAD_S: [f64; 5] = [1.0, 2.0, 3.0, 4.0, 5.0];

/// (harmonic ratio, |G|, max tilt rad, saturated fraction, refused by the envelope), or the error.
type Outcome = Result<(f64, f64, f64, f64, bool), String>;

fn fly(spec: &fleet::RobotSpec, axis: Axis, amplitude: f64, omega: f64, seed: u64) -> Outcome {
    let plan = experiment_policy().plan(omega, amplitude);
    let mut q = Quadrotor::new(spec.clone(), seed).map_err(|e| e.to_string())?;
    let reference = Reference3::single_axis(axis, plan.reference(), plan.sample_period_s, [0.0; 3]);
    let refused = q.check_reference(&reference).is_err();
    let flight = q.fly_unchecked(&reference).map_err(|e| e.to_string())?;
    let sample = fit_response(&plan, &flight.output[axis.index()]).map_err(|e| e.to_string())?;
    Ok((
        sample.harmonic_ratio,
        sample.response().norm(),
        flight.max_tilt_rad,
        flight.saturated_fraction,
        refused,
    ))
}

fn main() {
    let specs = fleet::fleet();
    for axis in [Axis::X, Axis::Z] {
        println!(
            "\naxis {}: harmonics % / gain relative to A = 0.1 m / max tilt ° / saturated %",
            axis.name()
        );
        for (r, spec) in specs.iter().enumerate() {
            let cells: Vec<Outcome> = AMPLITUDES_M
                .iter()
                .enumerate()
                .flat_map(|(a, &amplitude)| {
                    OMEGAS_RAD_S
                        .iter()
                        .enumerate()
                        .map(move |(w, &omega)| (a, amplitude, w, omega))
                })
                .collect::<Vec<_>>()
                .par_iter()
                .map(|&(a, amplitude, w, omega)| {
                    let seed = derive_seed(7, &[r as u64, axis.index() as u64, a as u64, w as u64]);
                    fly(spec, axis, amplitude, omega, seed)
                })
                .collect();
            println!("  {} ({})", spec.name, spec.description);
            for (a, amplitude) in AMPLITUDES_M.iter().enumerate() {
                let row: Vec<String> = OMEGAS_RAD_S
                    .iter()
                    .enumerate()
                    .map(|(w, omega)| {
                        let base = cells[w].as_ref().map(|c| c.1).unwrap_or(f64::NAN);
                        match &cells[a * OMEGAS_RAD_S.len() + w] {
                            Ok((harmonics, gain, tilt, saturated, refused)) => format!(
                                "ω{omega}: {:.2}/{:.3}/{:.0}/{:.0}{}",
                                100.0 * harmonics,
                                gain / base,
                                tilt.to_degrees(),
                                100.0 * saturated,
                                if *refused { "*" } else { "" }
                            ),
                            Err(e) if e.contains("diverged") => format!("ω{omega}: diverged"),
                            Err(_) => format!("ω{omega}: failed"),
                        }
                    })
                    .collect();
                println!("    A = {amplitude:<4} m  {}", row.join("  "));
            }
        }
    }
}
