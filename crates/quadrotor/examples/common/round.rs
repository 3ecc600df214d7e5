//! One flight of `reproduce`'s first round, as the examples fly it again.

use shareguard::multisine::{AxisExcitation, MultisinePlan};

pub const SAMPLE_PERIOD_S: f64 = 0.01;

/// The round's window (four periods of W's top, 2.5 rad/s, in whole samples) and its line
/// spacing Δ = 2π/T, rad/s.
pub fn window_and_resolution() -> (f64, f64) {
    let tau = 2.0 * std::f64::consts::PI;
    let window = (4.0 * tau / 2.5 / SAMPLE_PERIOD_S).round() * SAMPLE_PERIOD_S;
    (window, tau / window)
}

/// The flight that gives axis a the lines `multiples[a]`·Δ (Schroeder phases, 0.25 m over
/// √(lines) each), after `settle_s`.
pub fn flight(multiples: [&[f64]; 3], settle_s: f64) -> MultisinePlan {
    let (window, delta) = window_and_resolution();
    MultisinePlan {
        axes: multiples
            .iter()
            .map(|m| {
                let k = m.len() as f64;
                let lines: Vec<f64> = m.iter().map(|j| j * delta).collect();
                AxisExcitation::schroeder(lines, vec![0.25 / k.sqrt(); m.len()])
            })
            .collect(),
        settle_s,
        window_s: window,
        sample_period_s: SAMPLE_PERIOD_S,
    }
}
