//! A module pre-cascaded to a robot's baseline: y_r = y_d + f(window of y_d), flown on the robot;
//! the tracking error e = y_a − y_d per axis and in 3-D, with and without the module.

use serde::Serialize;
use shareguard::trajectory::{Onset, SinusoidTerm, SumOfSinusoids};
use shareguard_lti::signal::{combined_norm, two_norm};
use shareguard_quadrotor::{Axis, Flight3, Quadrotor, Reference3};

use crate::dataset::Window;
use crate::training::predict;
use crate::{AxisModule, InverseError, InverseModule};

impl InverseModule {
    pub fn axis(&self, axis: Axis) -> &AxisModule {
        &self.axes[axis.index()]
    }

    /// The window in samples of a reference sampled every `sample_period_s`, or an error if the
    /// module's spacing is not a whole number of those samples.
    fn window_for(&self, sample_period_s: f64) -> Result<Window, InverseError> {
        let spacing = self.header.sample_period_s();
        let ratio = spacing / sample_period_s;
        let step = ratio.round();
        if !(sample_period_s > 0.0 && step >= 1.0 && (ratio - step).abs() < 1e-6) {
            return Err(InverseError::Transfer(format!(
                "the module samples y_d every {spacing} s; a reference sampled every {sample_period_s} s does not divide it"
            )));
        }
        Ok(Window {
            step: step as usize,
            ..self.header.window
        })
    }

    /// y_r(t_k) for one axis of a desired trajectory sampled every `sample_period_s`.
    pub fn reference(
        &self,
        axis: Axis,
        desired: &[f64],
        sample_period_s: f64,
    ) -> Result<Vec<f64>, InverseError> {
        let window = self.window_for(sample_period_s)?;
        let a = self.axis(axis);
        let (before, after) = (window.past * window.step, window.future * window.step);
        let padded = pad(desired, window.step, before, after);
        let mut row = Vec::with_capacity(window.inputs());
        let mut scratch = Default::default();
        Ok((0..desired.len())
            .map(|k| {
                window.features(&padded, k + before, &mut row);
                desired[k] + predict(&a.weights, &a.normalisation, &row, &mut scratch)
            })
            .collect())
    }

    /// y_r on every axis.
    pub fn references(&self, desired: &Reference3) -> Result<Reference3, InverseError> {
        let dt = desired.sample_period_s;
        let [x, y, z] = &desired.axes;
        Ok(Reference3 {
            sample_period_s: dt,
            axes: [
                self.reference(Axis::X, x, dt)?,
                self.reference(Axis::Y, y, dt)?,
                self.reference(Axis::Z, z, dt)?,
            ],
        })
    }
}

/// `count` samples continuing `signal` past its end: the cubic through its last four samples
/// `spacing` apart (Newton backward differences), or the end tangent if it is too short.
fn extrapolate(signal: &[f64], spacing: usize, count: usize) -> Vec<f64> {
    let n = signal.len();
    let s = spacing.max(1);
    if n > 3 * s {
        let p = [0, 1, 2, 3].map(|j| signal[n - 1 - j * s]);
        let d1 = p[0] - p[1];
        let d2 = p[0] - 2.0 * p[1] + p[2];
        let d3 = p[0] - 3.0 * p[1] + 3.0 * p[2] - p[3];
        (1..=count)
            .map(|i| {
                let u = i as f64 / s as f64;
                p[0] + u * d1 + u * (u + 1.0) / 2.0 * d2 + u * (u + 1.0) * (u + 2.0) / 6.0 * d3
            })
            .collect()
    } else if n >= 2 {
        let d = signal[n - 1] - signal[n - 2];
        (1..=count).map(|i| signal[n - 1] + i as f64 * d).collect()
    } else {
        vec![signal.first().copied().unwrap_or(0.0); count]
    }
}

/// `signal` with `before` and `after` extrapolated samples. The module's window reaches 1 s back
/// and 0.5 s ahead; beyond y_d's ends it sees the trajectory continued smoothly (a cubic), not a
/// stop: a held or linearly continued end is a kink in y_d or its slope, whose inverse is a
/// spike in the reference (measured: up to 7 m/s² at the last sample of paper-5 with the linear
/// continuation, beyond the AR.Drone's 5.6 m/s² envelope).
pub fn pad(signal: &[f64], spacing: usize, before: usize, after: usize) -> Vec<f64> {
    let reversed: Vec<f64> = signal.iter().rev().copied().collect();
    let mut out: Vec<f64> = extrapolate(&reversed, spacing, before)
        .into_iter()
        .rev()
        .collect();
    out.extend_from_slice(signal);
    out.extend(extrapolate(signal, spacing, after));
    out
}

/// ‖y_a − y_d‖₂ per axis.
pub fn axis_errors(desired: &Reference3, output: &[Vec<f64>; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| {
        let e: Vec<f64> = output[i]
            .iter()
            .zip(&desired.axes[i])
            .map(|(a, d)| a - d)
            .collect();
        two_norm(&e, desired.sample_period_s)
    })
}

/// One flight on a desired trajectory, with or without a module.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Tracking {
    /// ‖e‖₂ per axis x, y, z, m·√s.
    pub axis_errors: [f64; 3],
    /// (Σ ‖e_axis‖₂²)^½.
    pub error: f64,
    #[serde(skip)]
    pub flight: Flight3,
}

/// Flies `desired` on `quadrotor`, through `module` if given (y_r from the module) or as the
/// baseline (y_r = y_d).
pub fn track(
    quadrotor: &mut Quadrotor,
    module: Option<&InverseModule>,
    desired: &Reference3,
) -> Result<Tracking, InverseError> {
    let reference = match module {
        Some(m) => m.references(desired)?,
        None => desired.clone(),
    };
    let flight = quadrotor.fly(&reference)?;
    let axis_errors = axis_errors(desired, &flight.output);
    Ok(Tracking {
        error: combined_norm(&axis_errors),
        axis_errors,
        flight,
    })
}

/// The relative change of an error, (with − without)/without: positive = worse.
pub fn relative_change(with: f64, without: f64) -> f64 {
    (with - without) / without
}

/// The paper's five test trajectories (Sec. V-B, Table II): (ω_x, ω_y, ω_z) in rad/s of
/// y_d = [0.25 sin(ω_x t), 0.25 cos(ω_y t), 0.25 sin(ω_z t)] m.
pub const PAPER_TRAJECTORIES: [[f64; 3]; 5] = [
    [1.087, 0.557, 0.849],
    [1.690, 0.009, 0.243],
    [1.342, 1.652, 0.273],
    [1.150, 1.783, 0.418],
    [1.957, 1.623, 0.344],
];

/// Test trajectory `k` (0-based) on [0, `duration_s`) per axis, started with `onset`.
pub fn paper_axes(k: usize, duration_s: f64, onset: Onset) -> [SumOfSinusoids; 3] {
    let w = PAPER_TRAJECTORIES[k];
    let quarter_turn = std::f64::consts::FRAC_PI_2;
    [(w[0], 0.0), (w[1], quarter_turn), (w[2], 0.0)].map(|(omega, phase)| SumOfSinusoids {
        terms: vec![SinusoidTerm {
            amplitude: 0.25,
            omega_rad_s: omega,
            phase_rad: phase,
        }],
        duration_s,
        expression: format!(
            "0.25*{}({omega}*t)",
            if phase == 0.0 { "sin" } else { "cos" }
        ),
        onset,
    })
}

/// Test trajectory `k` (0-based) sampled every `sample_period_s` on [0, `duration_s`), started
/// with `onset`.
pub fn paper_trajectory(
    k: usize,
    duration_s: f64,
    sample_period_s: f64,
    onset: Onset,
) -> Reference3 {
    Reference3::sample(&paper_axes(k, duration_s, onset), sample_period_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_continues_a_cubic_exactly() {
        let f = |k: f64| 0.5 + 0.1 * k - 0.02 * k * k + 0.001 * k * k * k;
        let s: Vec<f64> = (0..40).map(|k| f(k as f64)).collect();
        let p = pad(&s, 5, 7, 9);
        assert_eq!(p.len(), 56);
        for (i, v) in p.iter().enumerate() {
            let k = i as f64 - 7.0;
            assert!(
                (v - f(k)).abs() < 1e-9 * (1.0 + f(k).abs()),
                "{k}: {v} vs {}",
                f(k)
            );
        }
        assert_eq!(pad(&[1.0, 2.0], 5, 1, 2), vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    }
}
