//! Several axes' estimators, one flight: the multi-frequency design with every axis excited at
//! once (its own lines, no line on two axes: the fit separates the axes by frequency), planned for
//! all axes together ([`plan_joint_flight`]): a first round that deals the first window's lines
//! to the axes in rotation, then flights whose lines are assigned where they close most of the
//! axes' stopping gaps per second. Each axis' lines are placed into one multisine ([`place`]: the
//! axes in turn from a rotating first one, each frequency moved to the nearest free harmonic of the
//! window within two resolutions 2π/T inside W if it collides, and kept only if the whole flight
//! stays separable and free of harmonic and intermodulation collisions). The drivers
//! (`shareguard_quadrotor::design` in simulation, `shareguard_study` on real robots) fly it on
//! every robot, fit each axis at its own frequencies ([`JointFlight::fitted`]) and tell each axis'
//! estimator ([`observe_joint`]).

use crate::estimator::{Estimator, EstimatorError, FlightAssessor, FlightObservation, FlightPlan};
use crate::experiment::FrequencyResponseSample;
use crate::multisine::{
    fit_multisine, AxisExcitation, MultisineFitError, MultisinePlan, ResponseCheckError,
};
use serde::{Deserialize, Serialize};

/// One flight of several axes: the plan (one excitation per estimator, in their order, empty for
/// an axis that carries nothing) and, per axis, its share as that axis' flight plan.
#[derive(Clone, Debug, PartialEq)]
pub struct JointFlight {
    pub plan: MultisinePlan,
    pub axes: Vec<Option<FlightPlan>>,
}

impl JointFlight {
    /// The plan as flown and fitted: its axes that carry frequencies, with their indices.
    pub fn fitted(&self) -> (MultisinePlan, Vec<usize>) {
        let flown: Vec<usize> = (0..self.plan.axes.len())
            .filter(|&a| !self.plan.axes[a].frequencies_rad_s.is_empty())
            .collect();
        let mut plan = self.plan.clone();
        plan.axes.retain(|a| !a.frequencies_rad_s.is_empty());
        (plan, flown)
    }
}

/// Why one robot's outputs of a joint flight gave no samples.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum JointFitError {
    #[error("{0} logged outputs for a flight of {1} axes")]
    AxisCount(usize, usize),
    #[error(transparent)]
    Fit(#[from] MultisineFitError),
    #[error(transparent)]
    Response(#[from] ResponseCheckError),
}

/// One robot's samples of `flight`: `outputs[a]` the output of axis a (every axis of the plan, in
/// its order, sampled at its Δt from t = 0), fitted at every frequency of the flight
/// ([`fit_multisine`], the axes that carry nothing left out) and checked to be the response of a
/// linear, decoupled robot (`MultisineFit::check_linear`); per axis its own frequencies' samples,
/// empty for an axis that carries none.
pub fn fit_joint(
    flight: &JointFlight,
    outputs: &[Vec<f64>],
) -> Result<Vec<Vec<FrequencyResponseSample>>, JointFitError> {
    fit_joint_with_content(flight, outputs).map(|(samples, _)| samples)
}

/// What a linear, decoupled response leaves in one axis' output beside its own lines (see
/// `multisine::AxisFit`): the content at the axis' sums and differences of frequencies and at the
/// other axes' frequencies, each against its fundamentals, and whether its fit still moved with
/// the window's start (`AxisFit::unsettled`: the settle time did not outlast a transient).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisContent {
    pub intermodulation_ratio: f64,
    pub cross_axis_ratio: f64,
    #[serde(default)]
    pub unsettled: bool,
}

/// Per axis, its own lines' samples (empty for an axis that carries nothing).
pub type JointSamples = Vec<Vec<FrequencyResponseSample>>;

/// [`fit_joint`], and per axis the content its check accepted (`None` for an axis that carries
/// nothing).
pub fn fit_joint_with_content(
    flight: &JointFlight,
    outputs: &[Vec<f64>],
) -> Result<(JointSamples, Vec<Option<AxisContent>>), JointFitError> {
    if outputs.len() != flight.plan.axes.len() {
        return Err(JointFitError::AxisCount(
            outputs.len(),
            flight.plan.axes.len(),
        ));
    }
    let (plan, flown) = flight.fitted();
    let fitted: Vec<Vec<f64>> = flown.iter().map(|&a| outputs[a].clone()).collect();
    let fit = fit_multisine(&plan, &fitted)?;
    fit.check_linear(&plan)?;
    let mut samples = vec![Vec::new(); outputs.len()];
    let mut content = vec![None; outputs.len()];
    for (axis_fit, &a) in fit.axes.into_iter().zip(&flown) {
        content[a] = Some(AxisContent {
            intermodulation_ratio: axis_fit.intermodulation_ratio,
            cross_axis_ratio: axis_fit.cross_axis_ratio,
            unsettled: axis_fit.unsettled,
        });
        samples[a] = axis_fit.samples;
    }
    Ok((samples, content))
}

/// Tells each axis' estimator what its frequencies gave: `target[a]` and `sources[n][a]` the
/// samples of axis a (in its plan's order) on the target and on source n.
pub fn observe_joint(
    estimators: &mut [Estimator],
    flight: &JointFlight,
    target: &[Vec<FrequencyResponseSample>],
    sources: &[Vec<Vec<FrequencyResponseSample>>],
) -> Result<(), EstimatorError> {
    for (a, estimator) in estimators.iter_mut().enumerate() {
        let Some(plan) = flight.axes[a].clone() else {
            continue;
        };
        estimator.observe_flight(FlightObservation {
            plan,
            target: target[a].clone(),
            sources: sources.iter().map(|s| s[a].clone()).collect(),
        })?;
    }
    Ok(())
}

/// The next flight of the N axes of `estimators` after `flown` of them, `None` when every axis
/// has stopped (or there are none).
///
/// **The first round** is N flights on the first window (`Estimator::first_window`): its
/// `max_frequencies` top lines, dealt from the top down to axis (j + flight) mod N, so that after
/// the round every axis has flown every line once and each flight gives a different axis the top
/// of W (with one axis the round is its first flight). **Every later flight** is planned for all
/// axes at once: on each window, lines are assigned greedily to the axes that go on, each step the
/// (axis, line) pair whose line closes most of that axis' stopping gap as believed
/// (`Estimator::assessor`: measured at the posterior mean, with the noise its exposure
/// predicts), every line to one axis and each axis' lines flyable together, until no pair closes
/// more. The cheapest window after which every axis is believed to stop is flown; failing one, the
/// window whose flight closes most of the axes' summed gaps per target second (settle included):
/// a flight's seconds are paid once for all axes. Measured in BENCHMARKS.md (issue 13) against
/// merging each axis' own proposal.
pub fn plan_joint_flight(estimators: &[Estimator], flown: usize) -> Option<JointFlight> {
    let count = estimators.len();
    let config = estimators.first()?.config();
    let first = flown % count;
    let band = config.band;
    let going: Vec<usize> = (0..count)
        .filter(|&a| estimators[a].suggest_flight().is_some())
        .collect();
    if going.is_empty() {
        return None;
    }
    if flown < count {
        // The first round: the first window's lines, top down, dealt to axis (j + flown) mod N.
        let window_s = estimators[0].first_window();
        let mut lines = estimators[0].planning_lines(window_s);
        lines.reverse();
        let mut assigned: Vec<Vec<f64>> = vec![Vec::new(); count];
        for (j, &line) in lines.iter().take(config.flight.max_frequencies).enumerate() {
            let a = (j + flown) % count;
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
    let assessors: Vec<Option<FlightAssessor<'_>>> =
        estimators.iter().map(Estimator::assessor).collect();
    let mut best: Option<(f64, JointFlight)> = None;
    for window_s in estimators[0].windows() {
        let (assigned, closed) = assign_lines(estimators, &assessors, &going, window_s);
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
                .zip(assessors[a].as_ref())
                .is_some_and(|(plan, assessor)| assessor.assess(plan).stops)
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
    estimators: &[Estimator],
    assigned: &[Vec<f64>],
    window_s: f64,
) -> Vec<Option<FlightPlan>> {
    estimators
        .iter()
        .zip(assigned)
        .map(|(e, lines)| (!lines.is_empty()).then(|| e.flight_of(lines.clone(), window_s)))
        .collect()
}

/// The greedy assignment of [`plan_joint_flight`] on one window: each axis' lines and the gap
/// they are believed to close, summed over the axes.
fn assign_lines(
    estimators: &[Estimator],
    assessors: &[Option<FlightAssessor<'_>>],
    going: &[usize],
    window_s: f64,
) -> (Vec<Vec<f64>>, f64) {
    let lines = estimators[0].planning_lines(window_s);
    let most = estimators[0].config().flight.max_frequencies.max(1);
    let mut assigned: Vec<Vec<f64>> = vec![Vec::new(); estimators.len()];
    let mut closed = vec![0.0f64; estimators.len()];
    let gap_closed = |a: usize, frequencies: &[f64]| {
        let plan = estimators[a].flight_of(frequencies.to_vec(), window_s);
        assessors[a]
            .as_ref()
            .map_or(frequencies.len() as f64, |x| x.assess(&plan).gap_closed)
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

/// The largest part of each axis' flight plan that flies together on a window of `window_s` (see
/// the module's doc), the axes taken from `first` on in turn so that none is starved, frequencies
/// kept within `band` (rad/s). `None` when no axis has a plan.
pub fn place(
    proposals: &[Option<FlightPlan>],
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
        axes: vec![empty; proposals.len()],
        settle_s,
        window_s,
        sample_period_s,
    };
    let count = proposals.len();
    let mut kept: Vec<Vec<usize>> = vec![Vec::new(); count];
    let resolution = std::f64::consts::TAU / window_s;
    let longest = proposed
        .iter()
        .map(|p| p.frequencies_rad_s().len())
        .max()
        .unwrap_or(0);
    // Round robin: each axis' first frequency, then each one's second, …, so that none is
    // starved by another's proposal.
    for i in 0..longest {
        for a in (0..count).map(|k| (first + k) % count) {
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
    let axes = (0..count)
        .map(|a| {
            let p = proposals[a].as_ref()?;
            (!kept[a].is_empty()).then(|| FlightPlan {
                excitation: plan.axes[a].clone(),
                settle_s,
                window_s,
                sample_period_s: p.sample_period_s,
                refinement: p.refinement,
            })
        })
        .collect();
    Some(JointFlight { plan, axes })
}

/// Whether a plan with possibly empty axes validates once its empty axes are left out.
fn flyable(plan: &MultisinePlan) -> bool {
    let mut flown = plan.clone();
    flown.axes.retain(|a| !a.frequencies_rad_s.is_empty());
    !flown.axes.is_empty() && flown.validate().is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::{Design, EstimatorConfig};

    use shareguard_lti::{FrequencyResponse, TransferFunction};

    fn estimators() -> Vec<Estimator> {
        let config = EstimatorConfig {
            band: (0.3, 2.5),
            design: Design::Multisine,
            amplitude: 0.25,
            ..EstimatorConfig::default()
        };
        (0..3)
            .map(|_| Estimator::new(config.clone(), 2).unwrap())
            .collect()
    }

    /// Every axis' lines in `joint`, checked: inside W, flyable as one flight, no line on two
    /// axes.
    fn lines_of(joint: &JointFlight) -> Vec<Vec<f64>> {
        assert!(flyable(&joint.plan));
        let lines: Vec<Vec<f64>> = joint
            .axes
            .iter()
            .map(|a| {
                a.as_ref()
                    .map_or(Vec::new(), |p| p.frequencies_rad_s().to_vec())
            })
            .collect();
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
        let mut flown: Vec<Vec<f64>> = vec![Vec::new(); 3];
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
        let robots: Vec<(TransferFunction, Vec<TransferFunction>)> = (0..3)
            .map(|a| {
                let tau = 0.2 + 0.1 * a as f64;
                (
                    first_order(tau),
                    vec![first_order(1.5 * tau), first_order(0.6 * tau)],
                )
            })
            .collect();
        let sample = |g: &TransferFunction, omega: f64| FrequencyResponseSample {
            omega_rad_s: omega,
            response: {
                let r = g.frequency_response(omega);
                [r.re, r.im]
            },
            standard_error: 1e-4,
            harmonic_ratio: 0.0,
            fitted_samples: 1000,
            local: None,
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
