//! Training data for an inverse module: the robot's *baseline* flown on a rich, smooth random
//! reference r within its envelope, logging the output y_a. The inverse learns the map from a
//! window of y_a around t to r(t) (the input that produced that output); at use time it maps a
//! window of y_d to y_r.
//!
//! **Excitation.** Flights of `segment_s` seconds (8 × 50 s for 400 s). On each axis and segment
//! the reference is a sum of `sinusoids` sines with frequencies drawn uniformly in
//! [`omega_min`, `omega_max`] = [0.05, 3] rad/s (the band W = [0.05, 2] rad/s of the analysis and
//! the test trajectories, and 50 % beyond it so that the window's edges are not extrapolation),
//! random phases, and amplitudes ∝ 1/(1 + ω/ω_c), ω_c = 1 rad/s, so that position, speed and
//! acceleration are all exercised at the level of the test trajectories (0.25 m at ≤ 2 rad/s:
//! 0.5 m/s, 1 m/s²). Each segment's peak amplitude is drawn in [0.1, 0.45] m, so the data covers
//! small and large motions; a raised-cosine ramp over the first and last `ramp_s` seconds makes
//! every flight start and end at rest at the origin (flights start in hover at r(0)). A segment
//! that breaks the envelope (amplitude, speed, acceleration) is scaled down by 0.8 until it fits.
//! The spectrum is continuous over the band in distribution (every segment draws new
//! frequencies), and 8 × 14 lines per axis put on average a line every 0.03 rad/s.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use shareguard_quadrotor::{Axis, Quadrotor, Reference3, RobotSpec};

use crate::InverseError;

/// The excitation of the training flights.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Excitation {
    /// Total seconds of baseline flight.
    pub seconds: f64,
    /// Seconds per flight (the last one is shorter if `seconds` is not a multiple).
    pub segment_s: f64,
    /// Sines per axis and flight.
    pub sinusoids: usize,
    /// Frequency range of the sines, rad/s.
    pub omega_min: f64,
    pub omega_max: f64,
    /// Range of each flight's peak amplitude per axis, m.
    pub peak_min_m: f64,
    pub peak_max_m: f64,
    /// Raised-cosine ramp at both ends of a flight, s.
    pub ramp_s: f64,
    /// Reference sample period, s (the robot's reference rate).
    pub sample_period_s: f64,
}

impl Default for Excitation {
    fn default() -> Self {
        Self {
            seconds: 400.0,
            segment_s: 50.0,
            sinusoids: 14,
            omega_min: 0.05,
            omega_max: 3.0,
            peak_min_m: 0.1,
            peak_max_m: 0.45,
            ramp_s: 3.0,
            sample_period_s: 0.01,
        }
    }
}

/// One baseline flight: per axis the reference r and the measured output y_a.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub reference: [Vec<f64>; 3],
    pub output: [Vec<f64>; 3],
}

/// The baseline flights of one robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    pub robot: String,
    pub sample_period_s: f64,
    pub segments: Vec<Segment>,
}

impl Dataset {
    /// Seconds of flight in the dataset.
    pub fn seconds(&self) -> f64 {
        self.segments
            .iter()
            .map(|s| s.reference[0].len() as f64 * self.sample_period_s)
            .sum()
    }
}

/// Smooth ramp 0 → 1 → 0 over `ramp` samples at both ends.
fn taper(k: usize, n: usize, ramp: usize) -> f64 {
    let edge = k.min(n - 1 - k);
    if edge >= ramp || ramp == 0 {
        1.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * edge as f64 / ramp as f64).cos()
    }
}

/// One axis of one flight: the random sum of sines, tapered, with peak |r| = `peak`.
fn random_axis(e: &Excitation, n: usize, peak: f64, rng: &mut ChaCha8Rng) -> Vec<f64> {
    let dt = e.sample_period_s;
    let terms: Vec<(f64, f64, f64)> = (0..e.sinusoids)
        .map(|_| {
            let omega = rng.random_range(e.omega_min..e.omega_max);
            let phase = rng.random_range(0.0..std::f64::consts::TAU);
            (1.0 / (1.0 + omega), omega, phase)
        })
        .collect();
    let ramp = (e.ramp_s / dt).round() as usize;
    let mut r: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let v: f64 = terms.iter().map(|(a, w, p)| a * (w * t + p).sin()).sum();
            v * taper(k, n, ramp)
        })
        .collect();
    let max = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max > 0.0 {
        r.iter_mut().for_each(|v| *v *= peak / max);
    }
    r
}

/// The excitation references for `spec`, every flight within its envelope; deterministic in
/// `seed`.
pub fn excitation_references(
    spec: &RobotSpec,
    excitation: &Excitation,
    seed: u64,
) -> Result<Vec<Reference3>, InverseError> {
    let e = excitation;
    let invalid = |message: String| Err(InverseError::Config(message));
    if !(e.seconds.is_finite() && e.seconds >= 2.0 * e.ramp_s + 1.0) {
        return invalid(format!(
            "training seconds {} must be at least {} s",
            e.seconds,
            2.0 * e.ramp_s + 1.0
        ));
    }
    if !(e.segment_s.is_finite() && e.segment_s > 2.0 * e.ramp_s) {
        return invalid(format!(
            "segment {} s is shorter than its ramps",
            e.segment_s
        ));
    }
    if !(e.omega_min > 0.0 && e.omega_min < e.omega_max && e.omega_max.is_finite()) {
        return invalid(format!(
            "frequency range [{}, {}] rad/s is invalid",
            e.omega_min, e.omega_max
        ));
    }
    if !(e.peak_min_m > 0.0 && e.peak_min_m <= e.peak_max_m && e.peak_max_m.is_finite())
        || e.sinusoids == 0
        || !(e.sample_period_s.is_finite() && e.sample_period_s > 0.0)
    {
        return invalid("excitation amplitudes, sines and sample period must be positive".into());
    }
    let quadrotor = Quadrotor::new(spec.clone(), 0).map_err(InverseError::Flight)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut references = Vec::new();
    let mut remaining = e.seconds;
    while remaining > 1e-9 {
        let seconds = if remaining < e.segment_s + 2.0 * e.ramp_s + 1.0 {
            remaining
        } else {
            e.segment_s
        };
        remaining -= seconds;
        let n = (seconds / e.sample_period_s).round() as usize;
        let axes = [0, 1, 2].map(|_| {
            let peak = rng.random_range(e.peak_min_m..=e.peak_max_m);
            random_axis(e, n, peak, &mut rng)
        });
        let mut reference = Reference3 {
            sample_period_s: e.sample_period_s,
            axes,
        };
        let mut tries = 0;
        while quadrotor.check_reference(&reference).is_err() {
            tries += 1;
            if tries > 40 {
                return Err(InverseError::Flight(
                    quadrotor.check_reference(&reference).unwrap_err(),
                ));
            }
            reference
                .axes
                .iter_mut()
                .for_each(|a| a.iter_mut().for_each(|v| *v *= 0.8));
        }
        references.push(reference);
    }
    Ok(references)
}

/// Flies the excitation on `spec`'s baseline (noise from `seed`) and logs r and y_a.
pub fn collect(
    spec: &RobotSpec,
    excitation: &Excitation,
    seed: u64,
) -> Result<Dataset, InverseError> {
    let references = excitation_references(spec, excitation, seed)?;
    let mut quadrotor =
        Quadrotor::new(spec.clone(), seed ^ 0x9e37_79b9_7f4a_7c15).map_err(InverseError::Flight)?;
    let mut segments = Vec::with_capacity(references.len());
    for reference in &references {
        let flight = quadrotor.fly(reference).map_err(InverseError::Flight)?;
        segments.push(Segment {
            reference: flight.reference,
            output: flight.output,
        });
    }
    Ok(Dataset {
        robot: spec.name.clone(),
        sample_period_s: excitation.sample_period_s,
        segments,
    })
}

/// The module's input: samples of a signal at t + jΔ, j = −`past` … `future` (Δ = `step`
/// reference samples), as differences from the sample at t. The offset y_r(t) − y_d(t) is the
/// output. Beyond either end the signal is continued along its end tangent (linear extrapolation
/// from the last two samples), so the module sees no artificial stop or start: a held end would
/// look like a kink, whose inverse is an impulse-like reference no robot's envelope accepts.
/// Training uses interior windows only.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Window {
    pub past: usize,
    pub future: usize,
    /// Reference samples per module sample.
    pub step: usize,
}

impl Window {
    /// Inputs per evaluation.
    pub fn inputs(&self) -> usize {
        self.past + self.future
    }

    /// Writes the features of `signal` at sample `k` into `out` (cleared first).
    pub fn features(&self, signal: &[f64], k: usize, out: &mut Vec<f32>) {
        out.clear();
        let n = signal.len() as isize;
        let at = |j: isize| {
            let i = k as isize + j * self.step as isize;
            if n < 2 {
                signal[0]
            } else if i < 0 {
                signal[0] + i as f64 * (signal[1] - signal[0])
            } else if i >= n {
                let last = signal[(n - 1) as usize];
                last + (i - n + 1) as f64 * (last - signal[(n - 2) as usize])
            } else {
                signal[i as usize]
            }
        };
        let centre = signal[k];
        for j in -(self.past as isize)..=(self.future as isize) {
            if j != 0 {
                out.push((at(j) - centre) as f32);
            }
        }
    }

    /// The samples whose window lies inside a signal of `n` samples.
    pub fn interior(&self, n: usize) -> std::ops::Range<usize> {
        let lo = self.past * self.step;
        let hi = n.saturating_sub(self.future * self.step);
        lo..hi.max(lo)
    }
}

/// Training pairs of one axis: features (row-major, `inputs` per row) and offsets r − y_a.
#[derive(Clone, Debug, PartialEq)]
pub struct Pairs {
    pub inputs: usize,
    pub features: Vec<f32>,
    pub targets: Vec<f32>,
}

impl Pairs {
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }
}

/// Training and validation pairs of `axis`: in every flight the last `validation_fraction` of the
/// interior samples (after a gap of one window, so no window is shared) are held out; every
/// `stride`-th sample is used.
pub fn pairs(
    dataset: &Dataset,
    axis: Axis,
    window: &Window,
    validation_fraction: f64,
    stride: usize,
) -> (Pairs, Pairs) {
    let inputs = window.inputs();
    let mut train = Pairs {
        inputs,
        features: Vec::new(),
        targets: Vec::new(),
    };
    let mut validation = train.clone();
    let gap = (window.past + window.future) * window.step;
    let mut row = Vec::with_capacity(inputs);
    for segment in &dataset.segments {
        let y = &segment.output[axis.index()];
        let r = &segment.reference[axis.index()];
        let range = window.interior(y.len());
        let split = range.end - ((range.len() as f64 * validation_fraction).round() as usize);
        for k in range.clone().step_by(stride.max(1)) {
            let set = if k + gap < split {
                &mut train
            } else if k >= split {
                &mut validation
            } else {
                continue;
            };
            window.features(y, k, &mut row);
            set.features.extend_from_slice(&row);
            set.targets.push((r[k] - y[k]) as f32);
        }
    }
    (train, validation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard_quadrotor::fleet;

    #[test]
    fn excitation_is_within_the_envelope_and_seeded() {
        let spec = fleet::robot("s5").unwrap();
        let e = Excitation {
            seconds: 100.0,
            ..Excitation::default()
        };
        let a = excitation_references(&spec, &e, 3).unwrap();
        assert_eq!(a, excitation_references(&spec, &e, 3).unwrap());
        assert_ne!(a, excitation_references(&spec, &e, 4).unwrap());
        assert_eq!(a.len(), 2);
        let q = Quadrotor::new(spec, 0).unwrap();
        for r in &a {
            q.check_reference(r).unwrap();
            for axis in &r.axes {
                assert!(axis[0].abs() < 1e-12 && axis[axis.len() - 1].abs() < 1e-3);
                let peak = axis.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!((0.05..=0.45 + 1e-9).contains(&peak), "{peak}");
            }
        }
    }

    #[test]
    fn window_features_extrapolate_the_ends() {
        let w = Window {
            past: 2,
            future: 1,
            step: 2,
        };
        let s: Vec<f64> = (0..6).map(|k| (k * k) as f64).collect();
        let mut out = Vec::new();
        w.features(&s, 0, &mut out);
        assert_eq!(out, vec![-4.0, -2.0, 4.0]);
        w.features(&s, 5, &mut out);
        assert_eq!(out, vec![-24.0, -16.0, 18.0]);
        assert_eq!(w.interior(6), 4..4);
        assert_eq!(w.interior(10), 4..8);
    }
}
