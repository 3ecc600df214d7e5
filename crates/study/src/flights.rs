//! The multi-frequency design in a study (`design = "multisine"`): each iteration is one flight
//! per robot carrying every axis of the study at its own frequencies (`shareguard::joint`), planned
//! once for all robots and stored per robot (each robot's amplitudes scaled into its envelope),
//! flown from a CSV of the axes' references (`t` and one column per axis) and ingested from a log
//! of every axis' reference and output. Flight k counts once every robot's log of it is in; the
//! axes' estimators are rebuilt from the stored flights in order, as the single-sinusoid design
//! rebuilds them from its samples.

use serde::{Deserialize, Serialize};
use shareguard::estimator::{Estimator, FlightPlan};
use shareguard::experiment::FrequencyResponseSample;
use shareguard::joint::{
    fit_joint_with_content, observe_joint, plan_joint_flight, AxisContent, JointFlight,
};
use shareguard::multisine::{fit_multisine, MultisinePlan};

use crate::alignment::{align, Planned};
use crate::envelope::{Envelope, EnvelopeError};
use crate::flight_log::{
    against_flown, read_log, LogError, LogReport, ReadOptions, MAX_REFERENCE_ERROR,
};
use crate::store::{FlightSamples, StoreError, StoredFlight};
use crate::study::{report_text, IngestOutcome, Study, StudyError};
use crate::text::{number, quote, shorten_numbers};

/// The axes' estimators rebuilt from the complete flights, their count, and each robot's samples
/// of the flight after them (where its log is in).
pub(crate) type Replayed = (Vec<Estimator>, usize, Vec<Option<FlightSamples>>);

/// A robot's share of one flight, as stored: the joint flight's plan with this robot's
/// amplitudes, and per axis of the study its share as that axis' flight plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotFlight {
    pub plan: MultisinePlan,
    pub axes: Vec<Option<FlightPlan>>,
}

impl RobotFlight {
    fn joint(&self) -> JointFlight {
        JointFlight {
            plan: self.plan.clone(),
            axes: self.axes.clone(),
        }
    }

    /// Seconds flown: settle plus window.
    pub fn duration_s(&self) -> f64 {
        self.plan.duration_s()
    }
}

/// The flight a robot should fly next (see the module's doc).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NextFlight {
    pub plan_id: String,
    pub robot: String,
    pub flight: usize,
    /// Per axis of the study, in its order: its frequencies (rad/s), amplitudes and phases (rad).
    pub axes: Vec<AxisLines>,
    pub settle_s: f64,
    /// The reference fades in over this first part of the settle time (10u³ − 15u⁴ + 6u⁵).
    pub fade_s: f64,
    pub window_s: f64,
    pub duration_s: f64,
    pub sample_period_s: f64,
    /// The references as `shareguard fly --trajectory` takes them (with `--hold 0 --ramp fade_s`).
    pub trajectory: String,
}

/// One axis' sinusoids in a flight.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisLines {
    pub axis: String,
    pub frequencies_rad_s: Vec<f64>,
    pub amplitudes: Vec<f64>,
    pub phases_rad: Vec<f64>,
}

impl NextFlight {
    fn new(study: &Study, id: &str, robot: &str, flight: usize, stored: &RobotFlight) -> Self {
        let plan = &stored.plan;
        let axes: Vec<AxisLines> = study
            .config
            .axes
            .iter()
            .zip(&plan.axes)
            .map(|(axis, e)| AxisLines {
                axis: axis.clone(),
                frequencies_rad_s: e.frequencies_rad_s.clone(),
                amplitudes: e.amplitudes.clone(),
                phases_rad: e.phases_rad.clone(),
            })
            .collect();
        let trajectory = axes
            .iter()
            .filter(|a| !a.frequencies_rad_s.is_empty())
            .map(|a| {
                let terms: Vec<String> = (0..a.frequencies_rad_s.len())
                    .map(|i| {
                        let phase = a.phases_rad[i].rem_euclid(std::f64::consts::TAU);
                        format!(
                            "{}*sin({}*t + {})",
                            a.amplitudes[i], a.frequencies_rad_s[i], phase
                        )
                    })
                    .collect();
                format!("{}={}", a.axis, terms.join(" + "))
            })
            .collect::<Vec<_>>()
            .join("; ");
        Self {
            plan_id: id.into(),
            robot: robot.into(),
            flight,
            axes,
            settle_s: plan.settle_s,
            fade_s: plan.fade(),
            window_s: plan.window_s,
            duration_s: plan.duration_s(),
            sample_period_s: plan.sample_period_s,
            trajectory,
        }
    }
}

/// Every axis' reference of `flight` (the study's axes in order, zeros where an axis carries
/// nothing), faded in, sampled at its Δt from t = 0.
pub fn references(flight: &RobotFlight) -> Result<Vec<Vec<f64>>, StudyError> {
    flight.plan.flown_references().map_err(plan_error)
}

fn plan_error(error: impl std::fmt::Display) -> StudyError {
    StudyError::Usage(format!("the flight's plan: {error}"))
}

/// The factor (≤ 1) that brings one axis' excitation within `envelope`, or why none can.
fn envelope_scale(
    plan: &MultisinePlan,
    axis: usize,
    envelope: &Envelope,
    minimum: f64,
) -> Result<f64, EnvelopeError> {
    envelope.validate()?;
    let single = MultisinePlan {
        axes: vec![plan.axes[axis].clone()],
        ..plan.clone()
    };
    let highest = plan.axes[axis]
        .frequencies_rad_s
        .iter()
        .copied()
        .fold(0.0, f64::max);
    if plan.duration_s() > envelope.max_duration_s {
        return Err(EnvelopeError::TooLong {
            omega: highest,
            duration: plan.duration_s(),
            max: envelope.max_duration_s,
        });
    }
    let mut scale: f64 = 1.0;
    let mut limit = "max_amplitude";
    for (peak, allowed, name) in [
        (single.peak(0), envelope.max_amplitude, "max_amplitude"),
        (single.peak_rate(0), envelope.max_velocity, "max_velocity"),
        (
            single.peak_acceleration(0),
            envelope.max_acceleration,
            "max_acceleration",
        ),
    ] {
        if let Some(peak) = peak.ok().filter(|p| *p > 0.0) {
            if allowed / peak < scale {
                scale = allowed / peak;
                limit = name;
            }
        }
    }
    let largest = plan.axes[axis]
        .amplitudes
        .iter()
        .copied()
        .fold(0.0, f64::max);
    if scale * largest < minimum {
        return Err(EnvelopeError::AmplitudeTooSmall {
            omega: highest,
            allowed: scale * largest,
            minimum,
            limit,
        });
    }
    Ok(scale)
}

impl Study {
    /// `ID-flight-K-ROBOT` (`flight-K-ROBOT` in a study made before ids).
    fn flight_id(&self, flight: usize, robot: &str) -> String {
        Self::id_of(self.id(), &format!("flight-{flight}-{robot}"))
    }

    /// The flight stored under `plan_id`, or the error that names it.
    fn stored_flight(&self, plan_id: &str) -> Result<StoredFlight, StudyError> {
        self.store().flight(plan_id)?.ok_or_else(|| {
            StudyError::Usage(format!(
                "{}: no flight `{}`; `shareguard study next` lists the planned flights",
                self.file_name(),
                quote(plan_id)
            ))
        })
    }

    /// The stored share under flight id `plan_id`.
    pub fn robot_flight_of(&self, plan_id: &str) -> Result<RobotFlight, StudyError> {
        let stored = self.stored_flight(plan_id)?;
        self.robot_flight(stored.flight, &stored.robot)?
            .ok_or_else(|| plan_error("the flight's plan is missing"))
    }

    /// Every axis' reference of the flight stored under `plan_id` (the study's axes in order),
    /// as [`references`] samples them: what the robot flies, every `sample_period_s` from t = 0.
    pub fn flight_references(&self, plan_id: &str) -> Result<Vec<Vec<f64>>, StudyError> {
        references(&self.robot_flight_of(plan_id)?)
    }

    /// The fitted lines of the flights whose logs are in, and the seconds each robot flew in them
    /// (what its log spans, `logged`; the flight's duration for a log ingested before reports).
    pub(crate) fn flight_totals(
        &self,
        logged: &std::collections::BTreeMap<String, f64>,
    ) -> Result<(usize, Vec<(String, f64)>), StudyError> {
        let (mut lines, mut seconds) = (0, Vec::new());
        for (id, samples) in self.store().flight_samples()? {
            lines += samples.iter().map(Vec::len).sum::<usize>();
            let stored = self.stored_flight(&id)?;
            if let Some(share) = self.robot_flight(stored.flight, &stored.robot)? {
                let flown = logged
                    .get(&id)
                    .copied()
                    .unwrap_or_else(|| share.duration_s());
                seconds.push((stored.robot, flown));
            }
        }
        Ok((lines, seconds))
    }

    /// The stored share of flight `flight` for `robot`, read back and checked to be a flight
    /// that could have been planned (one excitation per axis, a valid plan: its samples and fit
    /// work bounded), so that a damaged record is refused, never flown or fitted.
    fn robot_flight(&self, flight: usize, robot: &str) -> Result<Option<RobotFlight>, StudyError> {
        let id = self.flight_id(flight, robot);
        let corrupt = |message: String| {
            StudyError::from(StoreError::Corrupt {
                path: self.file_name().into(),
                record: id.clone(),
                message,
            })
        };
        let Some(stored) = self.store().flight(&id)? else {
            return Ok(None);
        };
        let share: RobotFlight =
            serde_json::from_str(&stored.plan).map_err(|e| corrupt(e.to_string()))?;
        let axes = self.config.axes.len();
        if share.plan.axes.len() != axes || share.axes.len() != axes {
            return Err(corrupt(format!("a flight of {axes} axes expected")));
        }
        share
            .joint()
            .fitted()
            .0
            .validate()
            .map_err(|e| corrupt(e.to_string()))?;
        Ok(Some(share))
    }

    /// Every axis' estimator rebuilt from the complete flights in order, the number of them, and
    /// each robot's samples of the flight after them (where its log is in).
    pub(crate) fn replay_flights(&self) -> Result<Replayed, StudyError> {
        let mut estimators = (0..self.config.axes.len())
            .map(|a| {
                Estimator::new(self.config.estimator_config(a), self.config.sources.len()).map_err(
                    |error| StudyError::Estimator {
                        axis: self.config.axes[a].clone(),
                        error,
                    },
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let stored: std::collections::BTreeMap<String, FlightSamples> =
            self.store().flight_samples()?.into_iter().collect();
        let robots = self.config.robots();
        for flight in 0.. {
            let found: Vec<Option<FlightSamples>> = robots
                .iter()
                .map(|r| stored.get(&self.flight_id(flight, r)).cloned())
                .collect();
            let Some(plan) = self.robot_flight(flight, robots[0])? else {
                return Ok((estimators, flight, found));
            };
            if found.iter().any(Option::is_none) {
                return Ok((estimators, flight, found));
            }
            let mut samples = found.into_iter().flatten();
            let target = samples.next().expect("every robot's samples are present");
            let sources: Vec<_> = samples.collect();
            observe_joint(&mut estimators, &plan.joint(), &target, &sources).map_err(|error| {
                StudyError::Usage(format!(
                    "{}: flight {flight}: the stored samples do not fit their plans: {error}",
                    self.file_name()
                ))
            })?;
        }
        unreachable!("the loop returns")
    }

    /// The flights still to fly in the current iteration: every robot's share of the next joint
    /// flight whose log is not in (planned and stored on the first call).
    pub fn next_flights(&self) -> Result<Vec<NextFlight>, StudyError> {
        let (estimators, flight, pending) = self.replay_flights()?;
        let robots = self.config.robots();
        if self.robot_flight(flight, robots[0])?.is_none() {
            let Some(joint) = plan_joint_flight(&estimators, flight) else {
                return Ok(Vec::new());
            };
            let mut stored = Vec::with_capacity(robots.len());
            for robot in &robots {
                let share = self.robot_share(&joint, robot)?;
                stored.push(StoredFlight {
                    id: self.flight_id(flight, robot),
                    flight,
                    robot: robot.to_string(),
                    plan: serde_json::to_string(&share).map_err(plan_error)?,
                });
            }
            self.store().ensure_flights(&stored)?;
        }
        let mut next = Vec::new();
        for (robot, samples) in robots.iter().zip(pending) {
            if samples.is_some() {
                continue;
            }
            let share = self
                .robot_flight(flight, robot)?
                .ok_or_else(|| plan_error("a robot's share is missing"))?;
            next.push(NextFlight::new(
                self,
                &self.flight_id(flight, robot),
                robot,
                flight,
                &share,
            ));
        }
        Ok(next)
    }

    /// `joint` with each axis' amplitudes scaled into `robot`'s envelope.
    fn robot_share(&self, joint: &JointFlight, robot: &str) -> Result<RobotFlight, StudyError> {
        let mut plan = joint.plan.clone();
        let mut axes = joint.axes.clone();
        for (a, axis) in self.config.axes.iter().enumerate() {
            if plan.axes[a].frequencies_rad_s.is_empty() {
                continue;
            }
            let envelope = &self.config.envelope[robot][axis];
            let scale =
                envelope_scale(&plan, a, envelope, self.config.min_amplitude).map_err(|error| {
                    StudyError::Envelope {
                        robot: robot.into(),
                        axis: axis.clone(),
                        error,
                    }
                })?;
            for amplitude in &mut plan.axes[a].amplitudes {
                *amplitude *= scale;
            }
            if let Some(share) = axes[a].as_mut() {
                share.excitation = plan.axes[a].clone();
            }
        }
        Ok(RobotFlight { plan, axes })
    }

    /// Checks the log `log_file` (text `content`) of flight `plan_id` flown by `robot` against
    /// its plan, fits every axis and stores log and samples together; `time` names the time
    /// column and `columns(axis)` each axis' (reference, output) columns. The store is unchanged
    /// when anything is wrong.
    pub fn ingest_flight(
        &mut self,
        robot: &str,
        plan_id: &str,
        log_file: &str,
        content: &str,
        format: &FlightLogFormat,
    ) -> Result<IngestOutcome, StudyError> {
        let stored = self.stored_flight(plan_id)?;
        if stored.robot != robot {
            return Err(StudyError::Usage(format!(
                "{}: flight `{plan_id}` is for robot `{}`, not `{}`",
                self.file_name(),
                stored.robot,
                quote(robot)
            )));
        }
        let share = self
            .robot_flight(stored.flight, robot)?
            .ok_or_else(|| plan_error("the flight's plan is missing"))?;
        let log_error = |error| StudyError::Log {
            path: log_file.into(),
            error,
        };
        let (samples, contents, report) =
            fit_flight_log(&self.config.axes, &share, content, format).map_err(log_error)?;
        let ingested = self.store_mut().ingest_flight(
            plan_id,
            content.as_bytes(),
            &samples,
            &report_text(&report),
        )?;
        Ok(IngestOutcome {
            ingested,
            report,
            axes: self.config.axes.iter().cloned().zip(samples).collect(),
            content: contents,
        })
    }
}

/// How a flight's log names its columns and writes its time.
pub struct FlightLogFormat<'a> {
    pub time: &'a str,
    /// Each axis' (reference, output) column names.
    pub columns: &'a dyn Fn(&str) -> (String, String),
    pub options: ReadOptions,
}

/// One robot's log of `flight`, checked and fitted: long enough, aligned to the plan from every
/// axis' logged reference ([`crate::alignment`]), each reference the planned one (its fitted
/// lines within [`MAX_REFERENCE_ERROR`] of 1), then the outputs through
/// `shareguard::joint::fit_joint` (linear and decoupled, or refused), each line against the
/// reference as flown.
fn fit_flight_log(
    axes: &[String],
    flight: &RobotFlight,
    content: &str,
    format: &FlightLogFormat,
) -> Result<FittedFlight, LogError> {
    let names: Vec<(String, String)> = axes.iter().map(|a| (format.columns)(a)).collect();
    let mut wanted: Vec<&str> = vec![format.time];
    for (reference, output) in &names {
        wanted.push(reference);
        wanted.push(output);
    }
    // Every role its own column: an output read from the reference's column would fit G = 1.
    let role = |k: usize| match k {
        0 => "time",
        k if k % 2 == 1 => "reference",
        _ => "output",
    };
    for (i, a) in wanted.iter().enumerate() {
        if let Some(j) = wanted[i + 1..].iter().position(|b| b == a) {
            return Err(LogError::SameColumn {
                column: a.to_string(),
                first: role(i),
                second: role(i + 1 + j),
            });
        }
    }
    let (read, repairs) = read_log(content, &wanted, format.options)?;
    let times = &read[0];
    let plan = &flight.plan;
    let needed = plan.duration_s();
    let got = times.last().copied().unwrap_or(0.0) - times.first().copied().unwrap_or(0.0);
    let too_short = || LogError::FlightTooShort {
        got,
        needed,
        settle: plan.settle_s,
        window: plan.window_s,
    };
    if times.len() < 2 || got + 0.5 * plan.sample_period_s < needed - plan.sample_period_s {
        return Err(too_short());
    }
    let count = plan
        .sample_count()
        .map_err(|e| LogError::Fit(shorten_numbers(&e.to_string())))?;
    let joint = flight.joint();
    let (fitted_plan, flown) = joint.fitted();
    let fade = plan.fade();
    let value = |k: usize, u: f64| plan.faded_value(flown[k], fade, u);
    let logged: Vec<&[f64]> = flown.iter().map(|&a| read[1 + 2 * a].as_slice()).collect();
    let planned = Planned {
        axes: flown.len(),
        count,
        sample_period_s: plan.sample_period_s,
        settle_s: plan.settle_s,
        value: &value,
    };
    let alignment = align(times, &logged, &planned)?;
    let resample = |values: &[f64]| alignment.resample(times, values, plan.sample_period_s, count);
    let references: Vec<Vec<f64>> = logged.iter().map(|r| resample(r)).collect();
    let reference_fit = fit_multisine(&fitted_plan, &references)
        .map_err(|e| LogError::Fit(shorten_numbers(&e.to_string())))?;
    for (axis_fit, &a) in reference_fit.axes.iter().zip(&flown) {
        for sample in &axis_fit.samples {
            let error = (sample.response() - 1.0).norm();
            if error > MAX_REFERENCE_ERROR || error.is_nan() {
                return Err(LogError::Fit(format!(
                    "axis {}: the logged reference `{}` is not the planned one at {} rad/s (off by {} %; is this the log of flight `{}`?)",
                    axes[a],
                    quote(&names[a].0),
                    number(sample.omega_rad_s),
                    number(100.0 * error),
                    flight_label(flight),
                )));
            }
        }
    }
    let outputs: Vec<Vec<f64>> = (0..axes.len())
        .map(|a| resample(&read[2 + 2 * a]))
        .collect();
    let (mut samples, contents) = fit_joint_with_content(&joint, &outputs)
        .map_err(|e| LogError::Fit(shorten_numbers(&e.to_string())))?;
    for (axis_fit, &a) in reference_fit.axes.iter().zip(&flown) {
        for (sample, reference) in samples[a].iter_mut().zip(&axis_fit.samples) {
            against_flown(sample, reference.response());
        }
    }
    Ok((samples, contents, LogReport::new(alignment, repairs, times)))
}

/// A flight's fitted lines per axis, what each axis' output held beside them, and how its log was
/// read.
type FittedFlight = (
    Vec<Vec<FrequencyResponseSample>>,
    Vec<Option<AxisContent>>,
    LogReport,
);

/// The flight's frequencies, for messages: `x 1.25, 2.5 rad/s; y …`.
fn flight_label(flight: &RobotFlight) -> String {
    let axes: Vec<String> = flight
        .plan
        .axes
        .iter()
        .filter(|e| !e.frequencies_rad_s.is_empty())
        .map(|e| {
            let lines: Vec<String> = e.frequencies_rad_s.iter().map(|w| number(*w)).collect();
            lines.join(", ")
        })
        .collect();
    format!("{} rad/s", axes.join("; "))
}
