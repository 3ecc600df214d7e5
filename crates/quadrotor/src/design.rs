//! The multi-frequency design on quadrotors with the three axes in one flight: each axis' estimator
//! proposes its next flight (`Estimator::suggest_flight`), the proposals are merged into one
//! three-axis multisine on the longest proposed window (round robin: every axis' first frequency,
//! then every axis' second, …, the first axis rotating from flight to flight; each frequency moved
//! to the nearest free harmonic of the window within two resolutions 2π/T inside W if it
//! collides, and kept only if the whole flight stays separable and free of harmonic and
//! intermodulation collisions), the window doubled (which keeps every harmonic) while an axis
//! that proposed a flight would carry nothing; every robot flies it once, and each axis' output
//! is fitted at its own frequencies and its estimator told. Robot seconds count every second
//! flown, settle included.

use shareguard::certify::DriverError;
use shareguard::estimator::{Estimator, FlightObservation, FlightPlan};
use shareguard::experiment::FrequencyResponseSample;
use shareguard::multisine::{fit_multisine, AxisExcitation, MultisinePlan};

use crate::simulation::{Axis, Quadrotor, Reference3};

/// Seconds each of the fleet's joint flights holds before its fit window (the first half fading
/// in): with 2 s the Parrots' slow tails read |E| up to 0.9 % low against the long experiments, with
/// 3 s at most 0.1 % (their own noise), 3 s more in all (`--example designs -- 5`, seeds 0–4:
/// Ê*/truth 0.991–1.028 in 56.3 s, 0.999–1.033 in 59.3 s).
pub const FLIGHT_SETTLE_S: f64 = 3.0;

/// One merged flight: the three-axis plan and, per axis, its share as that axis' flight plan.
pub struct JointFlight {
    pub plan: MultisinePlan,
    pub axes: [Option<FlightPlan>; 3],
}

/// The largest part of each axis' proposal that flies together (see the module's doc), the axes
/// taken from `first` on in turn so that none is starved, frequencies kept within `band` (rad/s);
/// the window is doubled, up to `max_window_s`, while an axis that proposed a flight would carry
/// nothing. `None` when no axis proposes a flight.
pub fn merge(
    proposals: &[Option<FlightPlan>; 3],
    first: usize,
    band: (f64, f64),
    max_window_s: f64,
) -> Option<JointFlight> {
    let proposed: Vec<&FlightPlan> = proposals.iter().flatten().collect();
    let mut window_s = proposed.iter().map(|p| p.window_s).fold(0.0, f64::max);
    loop {
        let joint = place(proposals, first, band, window_s)?;
        let starved = (0..3).any(|a| proposals[a].is_some() && joint.axes[a].is_none());
        // Doubling keeps every harmonic of the window a harmonic of the longer one.
        if !starved || 2.0 * window_s > max_window_s * (1.0 + 1e-12) {
            return Some(joint);
        }
        window_s *= 2.0;
    }
}

/// One attempt of [`merge`] on a window of `window_s`.
fn place(
    proposals: &[Option<FlightPlan>; 3],
    first: usize,
    band: (f64, f64),
    window_s: f64,
) -> Option<JointFlight> {
    let proposed: Vec<&FlightPlan> = proposals.iter().flatten().collect();
    let template = *proposed.first()?;
    let settle_s = proposed.iter().map(|p| p.settle_s).fold(0.0, f64::max);
    let sample_period_s = template.sample_period_s;
    let empty = AxisExcitation {
        frequencies_rad_s: Vec::new(),
        amplitudes: Vec::new(),
        phases_rad: Vec::new(),
    };
    let mut plan = MultisinePlan {
        axes: vec![empty; 3],
        settle_s,
        window_s,
        sample_period_s,
    };
    let mut kept: [Vec<usize>; 3] = Default::default();
    let resolution = std::f64::consts::TAU / window_s;
    let longest = proposed
        .iter()
        .map(|p| p.frequencies_rad_s().len())
        .max()
        .unwrap_or(0);
    // Round robin: each axis' first frequency, then each one's second, …, so that none is
    // starved by another's proposal.
    for i in 0..longest {
        for a in (0..3).map(|k| (first + k) % 3) {
            let Some(p) = &proposals[a] else { continue };
            let e = &p.excitation;
            if i >= e.frequencies_rad_s.len() {
                continue;
            }
            // The proposed frequency, or the nearest flyable harmonic of the window within two
            // resolutions of it inside W (the axes' estimators often propose the same ones).
            for step in [0.0, 1.0, -1.0, 2.0, -2.0] {
                let omega = e.frequencies_rad_s[i] + step * resolution;
                if !(band.0..=band.1).contains(&omega) {
                    continue;
                }
                let axis = &mut plan.axes[a];
                axis.frequencies_rad_s.push(omega);
                axis.amplitudes.push(e.amplitudes[i]);
                axis.phases_rad.push(e.phases_rad[i]);
                if flyable(&plan) {
                    kept[a].push(i);
                    break;
                }
                let axis = &mut plan.axes[a];
                axis.frequencies_rad_s.pop();
                axis.amplitudes.pop();
                axis.phases_rad.pop();
            }
        }
    }
    let axes = std::array::from_fn(|a| {
        let p = proposals[a].as_ref()?;
        (!kept[a].is_empty()).then(|| FlightPlan {
            excitation: plan.axes[a].clone(),
            settle_s,
            window_s,
            sample_period_s: p.sample_period_s,
            refinement: p.refinement,
        })
    });
    Some(JointFlight { plan, axes })
}

/// Whether a plan with possibly empty axes validates once its empty axes are left out.
fn flyable(plan: &MultisinePlan) -> bool {
    let mut flown = plan.clone();
    flown.axes.retain(|a| !a.frequencies_rad_s.is_empty());
    !flown.axes.is_empty() && flown.validate().is_ok()
}

/// The reference of every axis, faded in over the settle time (zero where an axis carries
/// nothing).
fn references(plan: &MultisinePlan) -> Result<Reference3, String> {
    let count = plan.sample_count().map_err(|e| e.to_string())?;
    let mut axes: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; count]);
    for (a, excitation) in plan.axes.iter().enumerate() {
        if excitation.frequencies_rad_s.is_empty() {
            continue;
        }
        let single = MultisinePlan {
            axes: vec![excitation.clone()],
            ..plan.clone()
        };
        axes[a] = single
            .faded_reference(0, 0.5 * plan.settle_s)
            .map_err(|e| e.to_string())?;
    }
    Ok(Reference3 {
        sample_period_s: plan.sample_period_s,
        axes,
    })
}

/// Flies `flight` on `quadrotor` and fits each axis at its own frequencies (the axes that carry
/// some), in x, y, z order.
fn measure(
    quadrotor: &mut Quadrotor,
    flight: &JointFlight,
) -> Result<[Vec<FrequencyResponseSample>; 3], DriverError> {
    let robot = quadrotor.spec().name.clone();
    let error = |error: String| DriverError::Flight {
        robot: robot.clone(),
        error,
    };
    let reference = references(&flight.plan).map_err(&error)?;
    let output = quadrotor
        .fly(&reference)
        .map_err(|e| error(e.to_string()))?;
    let flown: Vec<usize> = (0..3)
        .filter(|&a| !flight.plan.axes[a].frequencies_rad_s.is_empty())
        .collect();
    let mut fitted_plan = flight.plan.clone();
    fitted_plan.axes.retain(|a| !a.frequencies_rad_s.is_empty());
    let outputs: Vec<Vec<f64>> = flown.iter().map(|&a| output.output[a].clone()).collect();
    let fit = fit_multisine(&fitted_plan, &outputs).map_err(|e| error(e.to_string()))?;
    fit.check_linear(&fitted_plan)
        .map_err(|e| error(e.to_string()))?;
    let mut samples: [Vec<FrequencyResponseSample>; 3] = Default::default();
    for (axis_fit, &a) in fit.axes.into_iter().zip(&flown) {
        samples[a] = axis_fit.samples;
    }
    Ok(samples)
}

/// Flies one merged flight on `target` and every source and tells each axis' estimator what its
/// frequencies gave.
pub fn fly_joint(
    estimators: &mut [Estimator; 3],
    flight: &JointFlight,
    target: &mut Quadrotor,
    sources: &mut [Quadrotor],
) -> Result<(), DriverError> {
    let target_samples = measure(target, flight)?;
    let source_samples = sources
        .iter_mut()
        .map(|s| measure(s, flight))
        .collect::<Result<Vec<_>, _>>()?;
    for axis in Axis::ALL {
        let a = axis.index();
        let Some(plan) = flight.axes[a].clone() else {
            continue;
        };
        estimators[a].observe_flight(FlightObservation {
            plan,
            target: target_samples[a].clone(),
            sources: source_samples.iter().map(|s| s[a].clone()).collect(),
        })?;
    }
    Ok(())
}

/// Runs the three axes' estimators (x, y, z) to the end on `target` and `sources` (each robot
/// flies every merged flight once). Returns the number of flights.
pub fn run_joint_flights(
    estimators: &mut [Estimator; 3],
    target: &mut Quadrotor,
    sources: &mut [Quadrotor],
    progress: &mut dyn FnMut(usize),
) -> Result<usize, DriverError> {
    let mut flights = 0;
    loop {
        let proposals: [Option<FlightPlan>; 3] =
            std::array::from_fn(|a| estimators[a].suggest_flight());
        let config = estimators[0].config();
        let (band, max_window) = (config.band, config.flight.max_window_s);
        let Some(flight) = merge(&proposals, flights % 3, band, max_window) else {
            return Ok(flights);
        };
        fly_joint(estimators, &flight, target, sources)?;
        flights += 1;
        progress(flights);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard::estimator::{Design, EstimatorConfig};

    /// The three axes' estimators propose the same first flight: merged, every axis carries some
    /// of it, inside W, and the whole flight validates.
    #[test]
    fn identical_proposals_share_one_flight() {
        let band = (0.3, 2.5);
        let config = EstimatorConfig {
            band,
            design: Design::Multisine,
            amplitude: 0.25,
            ..EstimatorConfig::default()
        };
        let proposal = Estimator::new(config.clone(), 5)
            .unwrap()
            .suggest_flight()
            .unwrap();
        let proposals = [
            Some(proposal.clone()),
            Some(proposal.clone()),
            Some(proposal),
        ];
        for first in 0..3 {
            let joint = merge(&proposals, first, band, config.flight.max_window_s).unwrap();
            assert!(flyable(&joint.plan));
            for (a, axis) in joint.axes.iter().enumerate() {
                let axis = axis.as_ref().unwrap_or_else(|| panic!("axis {a} starved"));
                assert!(axis
                    .frequencies_rad_s()
                    .iter()
                    .all(|w| (band.0..=band.1).contains(w)));
            }
            // The first axis keeps its whole proposal.
            assert_eq!(
                joint.axes[first].as_ref().unwrap().frequencies_rad_s(),
                proposals[first].as_ref().unwrap().frequencies_rad_s()
            );
        }
        assert!(merge(&[None, None, None], 0, band, 32.0).is_none());
    }
}
