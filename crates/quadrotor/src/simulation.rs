//! Flying a robot: a sampled 3-D reference y_r in, the measured 3-D output y_a out at the same
//! instants t_k = kΔt.
//!
//! Each RK4 step (at the spec's physics rate) the true position and velocity enter the measurement
//! delay line; at the position-loop rate the delayed position plus seeded Gaussian noise is the
//! motion-capture sample the controller uses and the output logs (held between samples); the
//! reference is held over each Δt (zero-order hold). The flight starts in hover at y_r(0).

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use shareguard::trajectory::SumOfSinusoids;

use crate::controllers::feedback_linearization::AttitudeCommand;
use crate::controllers::{BaselineController, FeedbackLinearizationController, FlatnessController};
use crate::delay::DelayLine;
use crate::dynamics::State;
use crate::fleet::RobotSpec;
use crate::motors::Mixer;

/// A position axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

/// A sampled reference y_r(t_k) on x, y, z (m), t_k = kΔt.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reference3 {
    pub sample_period_s: f64,
    pub axes: [Vec<f64>; 3],
}

impl Reference3 {
    /// One axis moves along `samples`; the others hold `hold` (m).
    pub fn single_axis(
        axis: Axis,
        samples: Vec<f64>,
        sample_period_s: f64,
        hold: [f64; 3],
    ) -> Self {
        let n = samples.len();
        let mut axes = [vec![hold[0]; n], vec![hold[1]; n], vec![hold[2]; n]];
        axes[axis.index()] = samples;
        Self {
            sample_period_s,
            axes,
        }
    }

    /// The desired trajectories of x, y, z sampled at t_k = kΔt for k < round(T/Δt), T the first
    /// axis's duration.
    pub fn sample(trajectories: &[SumOfSinusoids; 3], sample_period_s: f64) -> Self {
        let n = (trajectories[0].duration_s / sample_period_s).round() as usize;
        Self {
            sample_period_s,
            axes: trajectories.each_ref().map(|y| {
                (0..n)
                    .map(|k| y.value(k as f64 * sample_period_s))
                    .collect()
            }),
        }
    }

    pub fn len(&self) -> usize {
        self.axes[0].len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A flight log at the reference's instants.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Flight3 {
    pub sample_period_s: f64,
    pub reference: [Vec<f64>; 3],
    /// y_a: the measured (delayed, noisy) position, m.
    pub output: [Vec<f64>; 3],
    /// Largest tilt of the flight, rad.
    pub max_tilt_rad: f64,
    /// Fraction of controller updates in which some rotor command hit a speed limit.
    pub saturated_fraction: f64,
}

/// Why a flight was refused or failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FlightError {
    #[error("robot `{robot}`: invalid reference: {message}")]
    InvalidReference { robot: String, message: String },
    #[error("robot `{robot}`: the reference's {quantity} on {axis} is {value:.4} {unit}, beyond the robot's envelope of {limit:.4} {unit}")]
    Envelope {
        robot: String,
        axis: &'static str,
        quantity: &'static str,
        unit: &'static str,
        value: f64,
        limit: f64,
    },
    #[error("robot `{robot}` diverged at t = {time_s:.3} s: {reason}")]
    Diverged {
        robot: String,
        time_s: f64,
        reason: String,
    },
    #[error("robot `{robot}`: invalid specification: {message}")]
    InvalidSpec { robot: String, message: String },
}

/// Integer ratio `rate / sub_rate`, if it is one.
fn divisor(rate: f64, sub_rate: f64) -> Option<usize> {
    let r = rate / sub_rate;
    let k = r.round();
    (sub_rate > 0.0 && k >= 1.0 && (r - k).abs() < 1e-9 * r.max(1.0)).then_some(k as usize)
}

/// Delay in physics steps (rounded), if finite and ≥ 0.
fn delay_steps(delay_s: f64, rate: f64) -> Option<usize> {
    (delay_s.is_finite() && delay_s >= 0.0).then(|| (delay_s * rate).round() as usize)
}

/// A robot that flies references, with its noise stream and flight time.
#[derive(Clone, Debug)]
pub struct Quadrotor {
    spec: RobotSpec,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    seconds: f64,
    position_every: usize,
    inner_every: usize,
    command_delay: usize,
    measurement_delay: usize,
    mixer: Mixer,
}

impl Quadrotor {
    /// Checks the spec's rates and delays; the noise stream is fixed by `seed`.
    pub fn new(spec: RobotSpec, seed: u64) -> Result<Self, FlightError> {
        let invalid = |message: String| FlightError::InvalidSpec {
            robot: spec.name.clone(),
            message,
        };
        let rate = spec.physics_rate_hz;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(invalid(format!("physics rate {rate} Hz must be positive")));
        }
        let (position_rate, inner_rate) = match &spec.controller {
            BaselineController::Flatness(g) => (g.position_rate_hz, g.attitude_rate_hz),
            BaselineController::FeedbackLinearization(g) => (g.position_rate_hz, g.onboard_rate_hz),
        };
        let position_every = divisor(rate, position_rate).ok_or_else(|| {
            invalid(format!(
                "position rate {position_rate} Hz must divide the physics rate {rate} Hz"
            ))
        })?;
        let inner_every = divisor(rate, inner_rate).ok_or_else(|| {
            invalid(format!(
                "inner-loop rate {inner_rate} Hz must divide the physics rate {rate} Hz"
            ))
        })?;
        let command_delay = delay_steps(spec.delays.command_s, rate)
            .ok_or_else(|| invalid("command delay must be finite and ≥ 0".into()))?;
        let measurement_delay = delay_steps(spec.delays.measurement_s, rate)
            .ok_or_else(|| invalid("measurement delay must be finite and ≥ 0".into()))?;
        let noise = Normal::new(0.0, spec.position_noise_std_m)
            .map_err(|_| invalid("position noise must be finite and ≥ 0".into()))?;
        let mixer = Mixer::new(&spec.airframe.motors);
        Ok(Self {
            spec,
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise,
            seconds: 0.0,
            position_every,
            inner_every,
            command_delay,
            measurement_delay,
            mixer,
        })
    }

    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Seconds flown so far.
    pub fn seconds_flown(&self) -> f64 {
        self.seconds
    }

    /// Refuses a reference outside the envelope (or malformed); amplitude is half the peak-to-peak
    /// excursion, speed and acceleration are finite differences of the samples.
    pub fn check_reference(&self, reference: &Reference3) -> Result<(), FlightError> {
        self.check_form(reference)?;
        let dt = reference.sample_period_s;
        let env = &self.spec.envelope;
        for axis in Axis::ALL {
            let r = &reference.axes[axis.index()];
            let (lo, hi) = r
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let amplitude = 0.5 * (hi - lo);
            let velocity = r
                .windows(2)
                .map(|w| (w[1] - w[0]).abs() / dt)
                .fold(0.0, f64::max);
            let acceleration = r
                .windows(3)
                .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs() / (dt * dt))
                .fold(0.0, f64::max);
            let i = axis.index();
            for (quantity, unit, value, limit) in [
                ("amplitude", "m", amplitude, env.max_amplitude_m[i]),
                ("velocity", "m/s", velocity, env.max_velocity_m_s[i]),
                (
                    "acceleration",
                    "m/s²",
                    acceleration,
                    env.max_acceleration_m_s2[i],
                ),
            ] {
                if value > limit {
                    return Err(FlightError::Envelope {
                        robot: self.spec.name.clone(),
                        axis: axis.name(),
                        quantity,
                        unit,
                        value,
                        limit,
                    });
                }
            }
        }
        Ok(())
    }

    /// Refuses a malformed reference: fewer than 2 samples, axes of unequal length, a sample period
    /// that is not a multiple of the physics step, a non-finite sample.
    fn check_form(&self, reference: &Reference3) -> Result<(), FlightError> {
        let invalid = |message: String| FlightError::InvalidReference {
            robot: self.spec.name.clone(),
            message,
        };
        let dt = reference.sample_period_s;
        let n = reference.len();
        if n < 2 || reference.axes.iter().any(|a| a.len() != n) {
            return Err(invalid(format!(
                "give at least 2 samples on every axis, all of the same length (got {}, {}, {})",
                reference.axes[0].len(),
                reference.axes[1].len(),
                reference.axes[2].len()
            )));
        }
        let steps = dt * self.spec.physics_rate_hz;
        if !(dt.is_finite() && dt > 0.0 && steps >= 0.5 && (steps - steps.round()).abs() < 1e-6) {
            return Err(invalid(format!(
                "sample period {dt} s must be a positive multiple of the physics step {} s",
                1.0 / self.spec.physics_rate_hz
            )));
        }
        for axis in Axis::ALL {
            if let Some(k) = reference.axes[axis.index()]
                .iter()
                .position(|v| !v.is_finite())
            {
                return Err(invalid(format!(
                    "sample {k} on {} is not finite",
                    axis.name()
                )));
            }
        }
        Ok(())
    }

    /// Flies `reference` from hover at its first point and returns y_a at the same instants; a
    /// reference outside the envelope is refused.
    pub fn fly(&mut self, reference: &Reference3) -> Result<Flight3, FlightError> {
        self.check_reference(reference)?;
        self.fly_unchecked(reference)
    }

    /// `fly` without the envelope check (a malformed reference is still refused), for step responses
    /// and for finding where the linear behaviour breaks; divergence is still an error.
    pub fn fly_unchecked(&mut self, reference: &Reference3) -> Result<Flight3, FlightError> {
        self.check_form(reference)?;
        let spec = &self.spec;
        let airframe = &spec.airframe;
        let rate = spec.physics_rate_hz;
        let h = 1.0 / rate;
        let n = reference.len();
        let per_sample = (reference.sample_period_s * rate).round() as usize;
        let start = Vector3::new(
            reference.axes[0][0],
            reference.axes[1][0],
            reference.axes[2][0],
        );
        let hover = airframe.hover_speed();
        let mut state = State::at_rest(start, hover);
        let mut measurement = DelayLine::new(self.measurement_delay, (start, Vector3::zeros()));
        let mut measured = start;
        let mut measured_velocity = Vector3::zeros();

        enum Loop {
            Flatness(FlatnessController, DelayLine<Vector3<f64>>),
            Parrot(
                FeedbackLinearizationController,
                DelayLine<AttitudeCommand>,
                AttitudeCommand,
            ),
        }
        let mut control = match &spec.controller {
            BaselineController::Flatness(g) => Loop::Flatness(
                FlatnessController::new(g.clone(), airframe.body.mass_kg),
                DelayLine::new(self.command_delay, start),
            ),
            BaselineController::FeedbackLinearization(g) => Loop::Parrot(
                FeedbackLinearizationController::new(
                    g.clone(),
                    airframe.body.mass_kg,
                    airframe.body.inertia_kg_m2,
                    4.0 * airframe.motors.max_thrust_per_rotor_n(),
                ),
                DelayLine::new(self.command_delay, AttitudeCommand::default()),
                AttitudeCommand::default(),
            ),
        };

        let mut output = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let mut speed_command = [hover; 4];
        let mut max_tilt: f64 = 0.0;
        let (mut inner_updates, mut saturated) = (0usize, 0usize);
        let last = (n - 1) * per_sample;
        for step in 0..=last {
            let k = step / per_sample;
            let r = Vector3::new(
                reference.axes[0][k],
                reference.axes[1][k],
                reference.axes[2][k],
            );
            let (delayed_position, delayed_velocity) =
                measurement.push((state.position, state.velocity));
            let position_tick = step % self.position_every == 0;
            if position_tick {
                let time_s = step as f64 * h;
                let diverged = |reason: String| FlightError::Diverged {
                    robot: spec.name.clone(),
                    time_s,
                    reason,
                };
                if !state.is_finite() {
                    return Err(diverged("the state is not finite".into()));
                }
                let tilt = state.tilt_rad();
                max_tilt = max_tilt.max(tilt);
                if tilt > spec.divergence_tilt_rad {
                    return Err(diverged(format!(
                        "tilt {:.1}° beyond {:.1}°",
                        tilt.to_degrees(),
                        spec.divergence_tilt_rad.to_degrees()
                    )));
                }
                let distance = (state.position - r).norm();
                if distance > spec.divergence_distance_m {
                    return Err(diverged(format!(
                        "{distance:.2} m from the reference (limit {} m)",
                        spec.divergence_distance_m
                    )));
                }
                measured = delayed_position
                    + Vector3::new(
                        self.noise.sample(&mut self.rng),
                        self.noise.sample(&mut self.rng),
                        self.noise.sample(&mut self.rng),
                    );
                measured_velocity = delayed_velocity;
            }
            if step % per_sample == 0 {
                for i in 0..3 {
                    output[i][k] = measured[i];
                }
            }
            if step == last {
                break;
            }
            let rotation = state.rotation();
            match &mut control {
                Loop::Flatness(c, setpoint) => {
                    let r_delayed = setpoint.push(r);
                    if position_tick {
                        c.position_update(&r_delayed, &measured, &measured_velocity);
                    }
                    if step % self.inner_every == 0 {
                        let (thrust, moment) = c.attitude_update(&rotation, &state.body_rate);
                        let f = self.mixer.rotor_thrusts(thrust, &moment);
                        speed_command = f.map(|f| airframe.motors.speed_for_thrust(f));
                    }
                }
                Loop::Parrot(c, link, latest) => {
                    if position_tick {
                        *latest = c.position_update(&r, &measured, &measured_velocity);
                    }
                    let command = link.push(*latest);
                    if step % self.inner_every == 0 {
                        let (thrust, moment) = c.onboard_update(
                            &command,
                            &rotation,
                            &state.body_rate,
                            state.velocity.z,
                        );
                        let f = self.mixer.rotor_thrusts(thrust, &moment);
                        speed_command = f.map(|f| airframe.motors.speed_for_thrust(f));
                    }
                }
            }
            if step % self.inner_every == 0 {
                inner_updates += 1;
                let m = &airframe.motors;
                if speed_command
                    .iter()
                    .any(|&w| w <= m.min_speed_rad_s || w >= m.max_speed_rad_s)
                {
                    saturated += 1;
                }
            }
            state = airframe.step(&state, &speed_command, h);
        }
        self.seconds += n as f64 * reference.sample_period_s;
        Ok(Flight3 {
            sample_period_s: reference.sample_period_s,
            reference: reference.axes.clone(),
            output,
            max_tilt_rad: max_tilt,
            saturated_fraction: saturated as f64 / inner_updates.max(1) as f64,
        })
    }
}
