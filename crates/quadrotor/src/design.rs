//! The multi-frequency design on quadrotors with the three axes in one flight, planned for all
//! three axes' estimators at once ([`plan_joint_flight`]): a first round that deals the first
//! window's lines to the axes in rotation, then flights whose lines are assigned where they close
//! most of the axes' stopping gaps per second. Each axis' lines are placed into one three-axis
//! multisine ([`place`]: the axes in turn from a rotating first one, each frequency moved to the
//! nearest free harmonic of the window within two resolutions 2π/T inside W if it collides, and
//! kept only if the whole flight stays separable and free of harmonic and intermodulation
//! collisions); every robot flies it once, and each axis' output is fitted at its own frequencies
//! and its estimator told. Robot seconds count every second flown, settle included.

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

/// The largest part of each axis' flight plan that flies together on a window of `window_s` (see
/// the module's doc), the axes taken from `first` on in turn so that none is starved, frequencies
/// kept within `band` (rad/s). `None` when no axis has a plan.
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

/// The next three-axis flight after `flown` of them, `None` when every axis has stopped.
///
/// **The first round** is three flights on the first window (`Estimator::first_window`): its
/// `max_frequencies` top lines, dealt from the top down to axis (j + flight) mod 3, so that after
/// the round every axis has flown every line once and each flight gives a different axis the top
/// of W (an axis line is flown by one axis per flight: the fit separates axes by frequency).
/// **Every later flight** is planned for all axes at once: on each window, lines are assigned
/// greedily to the axes that go on, each step the (axis, line) pair whose line closes most of
/// that axis' stopping gap as believed (`Estimator::assess_flight`: measured at the posterior
/// mean, with the noise its exposure predicts), every line to one axis and each axis' lines
/// flyable together, until no pair closes more. The cheapest window after which every axis is
/// believed to stop is flown; failing one, the window whose flight closes most of the axes'
/// summed gaps per target second (settle included): a flight's seconds are paid once for all
/// three axes. Measured in BENCHMARKS.md against merging each axis' own proposal.
pub fn plan_joint_flight(estimators: &[Estimator; 3], flown: usize) -> Option<JointFlight> {
    let first = flown % 3;
    let config = estimators[0].config();
    let band = config.band;
    let going: Vec<usize> = (0..3)
        .filter(|&a| estimators[a].suggest_flight().is_some())
        .collect();
    if going.is_empty() {
        return None;
    }
    if flown < 3 {
        // The first round: the first window's lines, top down, dealt to axis (j + flown) mod 3.
        let window_s = estimators[0].first_window();
        let mut lines = estimators[0].planning_lines(window_s);
        lines.reverse();
        let mut assigned: [Vec<f64>; 3] = Default::default();
        for (j, &line) in lines.iter().take(config.flight.max_frequencies).enumerate() {
            let a = (j + flown) % 3;
            if going.contains(&a) {
                assigned[a].push(line);
            }
        }
        return place(
            &plans(estimators, &assigned, window_s),
            first,
            band,
            window_s,
        );
    }
    let mut best: Option<(f64, JointFlight)> = None;
    for window_s in estimators[0].windows() {
        let (assigned, closed) = assign_lines(estimators, &going, window_s);
        let Some(joint) = place(
            &plans(estimators, &assigned, window_s),
            first,
            band,
            window_s,
        ) else {
            continue;
        };
        let stops = going.iter().all(|&a| {
            joint.axes[a]
                .as_ref()
                .and_then(|plan| estimators[a].assess_flight(plan))
                .is_some_and(|x| x.stops)
        });
        if stops {
            return Some(joint);
        }
        let score = closed / (joint.plan.settle_s + window_s);
        if best.as_ref().is_none_or(|(s, _)| score > *s) {
            best = Some((score, joint));
        }
    }
    best.map(|(_, joint)| joint)
}

/// Each axis' flight plan of its `assigned` lines on a window of `window_s` (none where it has
/// none).
fn plans(
    estimators: &[Estimator; 3],
    assigned: &[Vec<f64>; 3],
    window_s: f64,
) -> [Option<FlightPlan>; 3] {
    std::array::from_fn(|a| {
        (!assigned[a].is_empty()).then(|| estimators[a].flight_of(assigned[a].clone(), window_s))
    })
}

/// The greedy assignment of [`plan_joint_flight`] on one window: each axis' lines and the gap
/// they are believed to close, summed over the axes.
fn assign_lines(
    estimators: &[Estimator; 3],
    going: &[usize],
    window_s: f64,
) -> ([Vec<f64>; 3], f64) {
    let lines = estimators[0].planning_lines(window_s);
    let most = estimators[0].config().flight.max_frequencies.max(1);
    let mut assigned: [Vec<f64>; 3] = Default::default();
    let mut closed = [0.0f64; 3];
    let gap_closed = |a: usize, frequencies: &[f64]| {
        let plan = estimators[a].flight_of(frequencies.to_vec(), window_s);
        estimators[a]
            .assess_flight(&plan)
            .map_or(frequencies.len() as f64, |x| x.gap_closed)
    };
    loop {
        let mut step: Option<(f64, usize, f64, f64)> = None;
        for &a in going {
            if assigned[a].len() >= most {
                continue;
            }
            for &line in &lines {
                if assigned.iter().any(|l| l.contains(&line)) {
                    continue;
                }
                let mut with = assigned[a].clone();
                with.push(line);
                if !estimators[a].can_fly(&with, window_s) {
                    continue;
                }
                let after = gap_closed(a, &with);
                let gain = after - closed[a];
                if gain > 0.0 && step.is_none_or(|s| gain > s.0) {
                    step = Some((gain, a, line, after));
                }
            }
        }
        let Some((_, a, line, after)) = step else {
            break;
        };
        assigned[a].push(line);
        closed[a] = after;
    }
    (assigned, closed.iter().sum())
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
        let Some(flight) = plan_joint_flight(estimators, flights) else {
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

    use shareguard_lti::{FrequencyResponse, TransferFunction};

    fn estimators() -> [Estimator; 3] {
        let config = EstimatorConfig {
            band: (0.3, 2.5),
            design: Design::Multisine,
            amplitude: 0.25,
            ..EstimatorConfig::default()
        };
        std::array::from_fn(|_| Estimator::new(config.clone(), 2).unwrap())
    }

    /// Every axis' lines in `joint`, checked: inside W, flyable as one flight, no line on two
    /// axes.
    fn lines_of(joint: &JointFlight) -> [Vec<f64>; 3] {
        assert!(flyable(&joint.plan));
        let lines: [Vec<f64>; 3] = std::array::from_fn(|a| {
            joint.axes[a]
                .as_ref()
                .map_or(Vec::new(), |p| p.frequencies_rad_s().to_vec())
        });
        for (a, mine) in lines.iter().enumerate() {
            for w in mine {
                assert!((0.3..=2.5).contains(w), "{w}");
                for other in lines.iter().skip(a + 1) {
                    assert!(other.iter().all(|x| (x - w).abs() > 1e-9), "{w} twice");
                }
            }
        }
        lines
    }

    /// The first round deals the first window's lines so that each axis flies every one of them
    /// once and the top of W goes to a different axis in each flight.
    #[test]
    fn the_first_round_gives_every_axis_every_line() {
        let estimators = estimators();
        let window = estimators[0].first_window();
        let all = estimators[0].lines(window);
        let top = all[all.len() - 1];
        let mut flown: [Vec<f64>; 3] = Default::default();
        let mut tops = Vec::new();
        for flight in 0..3 {
            let joint = plan_joint_flight(&estimators, flight).unwrap();
            let lines = lines_of(&joint);
            tops.push((0..3).find(|&a| lines[a].contains(&top)).unwrap());
            for a in 0..3 {
                flown[a].extend(&lines[a]);
            }
        }
        tops.sort_unstable();
        assert_eq!(tops, vec![0, 1, 2]);
        for mut lines in flown {
            lines.sort_by(f64::total_cmp);
            assert_eq!(lines, all);
        }
    }

    /// On exact responses of first-order pairs (|E| rising to W's top, a different pair per
    /// axis), the joint flights stay flyable with every line on one axis, and every axis stops
    /// within a few flights.
    #[test]
    fn joint_flights_converge_on_exact_responses() {
        let first_order = |tau: f64| TransferFunction::new(&[1.0], &[tau, 1.0], 0.0).unwrap();
        let robots: [(TransferFunction, Vec<TransferFunction>); 3] = std::array::from_fn(|a| {
            let tau = 0.2 + 0.1 * a as f64;
            (
                first_order(tau),
                vec![first_order(1.5 * tau), first_order(0.6 * tau)],
            )
        });
        let sample = |g: &TransferFunction, omega: f64| FrequencyResponseSample {
            omega_rad_s: omega,
            response: {
                let r = g.frequency_response(omega);
                [r.re, r.im]
            },
            standard_error: 1e-4,
            harmonic_ratio: 0.0,
            fitted_samples: 1000,
        };
        let mut estimators = estimators();
        let mut flights = 0;
        while let Some(joint) = plan_joint_flight(&estimators, flights) {
            lines_of(&joint);
            for (a, (target, sources)) in robots.iter().enumerate() {
                let Some(plan) = joint.axes[a].clone() else {
                    continue;
                };
                let at = |g: &TransferFunction| -> Vec<FrequencyResponseSample> {
                    plan.frequencies_rad_s()
                        .iter()
                        .map(|&w| sample(g, w))
                        .collect()
                };
                estimators[a]
                    .observe_flight(FlightObservation {
                        target: at(target),
                        sources: sources.iter().map(at).collect(),
                        plan,
                    })
                    .unwrap();
            }
            flights += 1;
            assert!(flights <= 8, "{flights} flights");
        }
        assert!(estimators.iter().all(Estimator::converged));
    }
}
