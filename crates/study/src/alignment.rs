//! Aligning a flight log to its plan from the logged reference.
//!
//! A lab's log rarely starts at the plan's t = 0: the logger is started by hand before the flight,
//! a radio link adds a few milliseconds, a clock runs slightly fast. The logged reference says
//! when the plan was flown. With t the log's time (s, from its first row) and u the plan's time,
//! the plan was flown at t = τ + ρu: τ the offset (positive for a log started early) and ρ the
//! rate (log seconds per plan second, 1 for a clock that keeps time).
//!
//! 1. Coarse offset: the log is read at the plan's grid, t = kΔt, and for every shift k in
//!    [−late, early] (Δt steps) the squared misfit Σ_a Σ_j (r_a(t_{k+j}) − p_a(u_j))² over the
//!    **whole** plan is taken, a plan sample the log does not cover counting as p_a(u_j)²: the
//!    log must show the plan, so a shift by whole periods of a sinusoid (which would fit as well
//!    where both overlap) loses what it leaves out.
//! 2. Gauss–Newton on (τ, ρ) from there, on the log's own rows: r_a(t_i) ≈ p_a((t_i − τ)/ρ),
//!    with the planned reference's derivative by central differences.
//! 3. Every column is then read at t = τ + ρ·jΔt, j = 0 … count − 1 (linear interpolation), so
//!    the fit sees the flight on the plan's clock whatever the log's start, rate or jitter.
//!
//! The fit that follows divides the output's response by the logged reference's (the reference
//! as flown), so a residual misalignment shifts both alike and does not bias the phase.

use serde::{Deserialize, Serialize};
use shareguard::soundness;

use crate::flight_log::{median_step, LogError};

/// The longest a log may run before its plan starts (s): a logger started by hand.
pub const MAX_EARLY_START_S: f64 = 60.0;
/// The largest part of the settle time a log may miss at its start (the fit window must be
/// whole).
pub const MAX_LATE_START_FRACTION: f64 = 0.5;
/// The largest clock-rate error |ρ − 1| searched (1000 ppm): a log whose reference runs faster
/// or slower than that is of another plan (or in another time unit).
pub const MAX_RATE_ERROR: f64 = 1e-3;
/// Multiply-adds the coarse search may take (shifts × plan samples × axes); beyond it the shifts
/// are searched on a coarser grid first.
const MAX_SEARCH_WORK: f64 = 5e7;
/// Gauss–Newton iterations of the refinement.
const REFINE_ITERATIONS: usize = 12;

/// When and how fast the plan was flown on the log's clock (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Alignment {
    /// τ: the log time (s, from the log's first row) at which the plan's t = 0 was flown.
    pub offset_s: f64,
    /// ρ: log seconds per plan second.
    pub rate: f64,
}

impl Alignment {
    /// The plan as the log holds it, read at the plan's grid: `count` samples of `values` at
    /// t = t₀ + τ + ρ·jΔt (t₀ the log's first time).
    pub fn resample(&self, time: &[f64], values: &[f64], dt: f64, count: usize) -> Vec<f64> {
        let start = time.first().copied().unwrap_or(0.0) + self.offset_s;
        soundness::resample(time, values, start, self.rate * dt, count)
    }
}

/// The planned references: `value(axis, u)` at plan time u (s), 0 before the plan starts;
/// `axes` of them, over `count` samples of Δt = `sample_period_s`, of which the first
/// `settle_s` seconds are not fitted.
pub struct Planned<'a> {
    pub axes: usize,
    pub count: usize,
    pub sample_period_s: f64,
    pub settle_s: f64,
    pub value: &'a dyn Fn(usize, f64) -> f64,
}

impl Planned<'_> {
    fn duration_s(&self) -> f64 {
        self.count.saturating_sub(1) as f64 * self.sample_period_s
    }
}

/// Finds the [`Alignment`] of a log (`time` increasing, s, and its logged references, one per
/// planned axis) to `planned`; refuses a log that does not hold the whole fit window.
pub fn align(
    time: &[f64],
    references: &[&[f64]],
    planned: &Planned,
) -> Result<Alignment, LogError> {
    let dt = planned.sample_period_s;
    let span = time.last().copied().unwrap_or(0.0) - time.first().copied().unwrap_or(0.0);
    let needed = planned.duration_s();
    check_time_unit(span, needed, median_step(time), dt)?;
    let coarse = coarse_offset(time, references, planned);
    let alignment = refine(time, references, planned, coarse);
    let start = alignment.offset_s;
    let end = start + alignment.rate * needed;
    // As before the alignment, the log may end up to a sample and a half before the plan's last
    // sample (read as the log's last value).
    if start < -MAX_LATE_START_FRACTION * planned.settle_s - 0.5 * dt || end > span + 1.5 * dt {
        return Err(LogError::NotCovered { start, end, span });
    }
    Ok(alignment)
}

/// A log whose steps and length are a thousand (or a million, a billion) times the plan's is in
/// milliseconds (µs, ns): said before anything is searched.
fn check_time_unit(span: f64, needed: f64, step: f64, dt: f64) -> Result<(), LogError> {
    for (factor, unit) in [(1e3, "ms"), (1e6, "us"), (1e9, "ns")] {
        let long = span > 0.5 * factor * needed && needed > 0.0;
        let coarse = step > 0.2 * factor * dt;
        if long && coarse {
            return Err(LogError::TimeUnit { unit });
        }
    }
    Ok(())
}

/// The shift k (in Δt) of the coarse search, as an offset in seconds.
fn coarse_offset(time: &[f64], references: &[&[f64]], planned: &Planned) -> f64 {
    let dt = planned.sample_period_s;
    let span = time.last().copied().unwrap_or(0.0) - time.first().copied().unwrap_or(0.0);
    let late = (MAX_LATE_START_FRACTION * planned.settle_s / dt).floor() as i64;
    let excess = ((span - planned.duration_s()) / dt).floor() as i64;
    let early = excess.clamp(0, (MAX_EARLY_START_S / dt).floor() as i64);
    let count = planned.count;
    let cells = (count * planned.axes.max(1)) as f64;
    let stride = (((early + late + 1) as f64 * cells / MAX_SEARCH_WORK).ceil() as i64).max(1);
    // The log's own samples on the plan's grid: beyond its last row nothing is covered (the
    // resampling would hold its last value there).
    let available = (span / dt).floor().max(0.0) as usize + 1;
    let covered = (count + early.max(0) as usize).min(available);
    let logged: Vec<Vec<f64>> = references
        .iter()
        .map(|r| soundness::resample(time, r, time[0], dt, covered))
        .collect();
    let plan: Vec<Vec<f64>> = (0..planned.axes)
        .map(|a| {
            (0..count)
                .map(|j| (planned.value)(a, j as f64 * dt))
                .collect()
        })
        .collect();
    let misfit = |k: i64| -> f64 {
        let mut total = 0.0;
        for (p, r) in plan.iter().zip(&logged) {
            for (j, &pj) in p.iter().enumerate() {
                let i = k + j as i64;
                let e = if (0..covered as i64).contains(&i) {
                    r[i as usize] - pj
                } else {
                    pj
                };
                total += e * e;
            }
        }
        total
    };
    let best_of = |shifts: &mut dyn Iterator<Item = i64>| {
        shifts
            .map(|k| (k, misfit(k)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.abs().cmp(&b.0.abs())))
            .map_or(0, |(k, _)| k)
    };
    let mut best = best_of(&mut (-late..=early).step_by(stride as usize));
    if stride > 1 {
        let (low, high) = ((best - stride).max(-late), (best + stride).min(early));
        best = best_of(&mut (low..=high));
    }
    best as f64 * dt
}

/// Gauss–Newton on (τ, ρ) from the coarse offset (see the module doc); the start is kept where
/// a step would not lower the misfit.
fn refine(time: &[f64], references: &[&[f64]], planned: &Planned, offset: f64) -> Alignment {
    let t0 = time[0];
    let h = 0.1 * planned.sample_period_s;
    let duration = planned.duration_s();
    let misfit = |a: Alignment| -> (f64, [[f64; 2]; 2], [f64; 2]) {
        let (mut sum, mut normal, mut gradient) = (0.0, [[0.0; 2]; 2], [0.0; 2]);
        for (axis, r) in references.iter().enumerate() {
            for (&t, &value) in time.iter().zip(r.iter()) {
                let u = (t - t0 - a.offset_s) / a.rate;
                if !(0.0..=duration).contains(&u) {
                    continue;
                }
                let p = (planned.value)(axis, u);
                let slope =
                    ((planned.value)(axis, u + h) - (planned.value)(axis, u - h)) / (2.0 * h);
                let e = value - p;
                // D = ∂p/∂(τ, ρ) = (−p′/ρ, −p′u/ρ); a step is (DᵀD)⁻¹Dᵀe.
                let jacobian = [-slope / a.rate, -slope * u / a.rate];
                sum += e * e;
                for i in 0..2 {
                    gradient[i] += jacobian[i] * e;
                    for j in 0..2 {
                        normal[i][j] += jacobian[i] * jacobian[j];
                    }
                }
            }
        }
        (sum, normal, gradient)
    };
    let mut current = Alignment {
        offset_s: offset,
        rate: 1.0,
    };
    let (mut sum, mut normal, mut gradient) = misfit(current);
    for _ in 0..REFINE_ITERATIONS {
        let determinant = normal[0][0] * normal[1][1] - normal[0][1] * normal[1][0];
        if !(determinant.is_finite() && determinant > 0.0) {
            break;
        }
        let step = [
            (normal[1][1] * gradient[0] - normal[0][1] * gradient[1]) / determinant,
            (normal[0][0] * gradient[1] - normal[1][0] * gradient[0]) / determinant,
        ];
        // A clock is trusted within MAX_RATE_ERROR: a faster "rate" is another frequency, which
        // the reference check that follows refuses.
        let next = Alignment {
            offset_s: current.offset_s + step[0],
            rate: (current.rate + step[1]).clamp(1.0 - MAX_RATE_ERROR, 1.0 + MAX_RATE_ERROR),
        };
        if !(next.rate > 0.0 && next.offset_s.is_finite()) {
            break;
        }
        let (next_sum, next_normal, next_gradient) = misfit(next);
        if next_sum.is_nan() || next_sum > sum {
            break;
        }
        let moved = step[0].abs() + step[1].abs() * duration;
        (current, sum, normal, gradient) = (next, next_sum, next_normal, next_gradient);
        if moved < 1e-9 {
            break;
        }
    }
    current
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(u: f64) -> f64 {
        if u < 0.0 {
            0.0
        } else {
            0.25 * (3.0 * u).sin()
        }
    }

    /// A log at `step` s of the sine flown at t = τ + ρu.
    fn log(offset: f64, rate: f64, step: f64, span: f64) -> (Vec<f64>, Vec<f64>) {
        let n = (span / step).floor() as usize + 1;
        let time: Vec<f64> = (0..n).map(|i| i as f64 * step).collect();
        let values = time.iter().map(|t| sine((t - offset) / rate)).collect();
        (time, values)
    }

    fn planned(value: &dyn Fn(usize, f64) -> f64) -> Planned<'_> {
        Planned {
            axes: 1,
            count: 1001,
            sample_period_s: 0.01,
            settle_s: 2.0,
            value,
        }
    }

    #[test]
    fn finds_offsets_and_rates() {
        let value = |_: usize, u: f64| sine(u);
        for (offset, rate, step) in [
            (0.0, 1.0, 0.01),
            (0.01, 1.0, 0.01),
            (-0.05, 1.0, 0.01),
            (1.0, 1.0, 0.004),
            (0.37, 1.0 + 4e-4, 0.01),
        ] {
            let (time, values) = log(offset, rate, step, 12.0);
            let found = align(&time, &[&values], &planned(&value)).unwrap();
            assert!(
                (found.offset_s - offset).abs() < 1e-6 && (found.rate - rate).abs() < 1e-7,
                "{offset} {rate}: {found:?}"
            );
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]

        /// Any offset the search allows, any clock within 500 ppm and any steady log rate:
        /// recovered to a microsecond and 0.1 ppm.
        #[test]
        fn recovers_any_offset_and_rate(
            offset in -0.9f64..20.0,
            ppm in -500.0f64..500.0,
            step in 0.004f64..0.02,
        ) {
            let value = |_: usize, u: f64| sine(u);
            let rate = 1.0 + ppm * 1e-6;
            let (time, values) = log(offset, rate, step, offset.max(0.0) + 11.0);
            let found = align(&time, &[&values], &planned(&value)).unwrap();
            proptest::prop_assert!(
                (found.offset_s - offset).abs() < 1e-6 && (found.rate - rate).abs() < 1e-7,
                "{} {}: {:?}", offset, rate, found
            );
        }
    }

    #[test]
    fn refuses_what_cannot_be_the_plan() {
        let value = |_: usize, u: f64| sine(u);
        let (time, values) = log(0.0, 1.0, 0.01, 6.0);
        assert!(matches!(
            align(&time, &[&values], &planned(&value)),
            Err(LogError::NotCovered { .. })
        ));
        let (time, values) = log(0.0, 1.0, 10.0, 12_000.0);
        assert!(matches!(
            align(&time, &[&values], &planned(&value)),
            Err(LogError::TimeUnit { unit: "ms" })
        ));
    }
}
