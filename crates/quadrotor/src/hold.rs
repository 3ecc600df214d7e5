//! The hold experiment (`shareguard::low_frequency`) flown on a quadrotor: the three axes step to
//! the plan's amplitude together, from hover, and each axis' low-frequency response is fitted.
//! In the linear regime near hover the axes are decoupled, so one flight serves all three; the
//! flight is kept too, as baseline data for identifying the robot's loop.

use shareguard::low_frequency::{fit_hold, HoldPlan, LowFrequencyResponse};

use crate::fleet::RobotSpec;
use crate::simulation::{Axis, Flight3, FlightError, Quadrotor, Reference3};

/// One hold flight and its three fits (x, y, z).
#[derive(Clone, Debug, PartialEq)]
pub struct HoldFlight {
    pub responses: [LowFrequencyResponse; 3],
    pub flight: Flight3,
    /// Seconds flown.
    pub seconds: f64,
}

/// Flies `plan` on every axis of `spec` at once (noise from `seed`) and fits Ĝ(jω) on `points`
/// frequencies of [0, `omega_max`] rad/s per axis.
pub fn fly_hold(
    spec: &RobotSpec,
    plan: &HoldPlan,
    omega_max: f64,
    points: usize,
    seed: u64,
) -> Result<HoldFlight, FlightError> {
    let invalid = |message: String| FlightError::InvalidReference {
        robot: spec.name.clone(),
        message,
    };
    let reference = plan.reference().map_err(|e| invalid(e.to_string()))?;
    let mut quadrotor = Quadrotor::new(spec.clone(), seed)?;
    let flight = quadrotor.fly(&Reference3 {
        sample_period_s: plan.sample_period_s,
        axes: [reference.clone(), reference.clone(), reference],
    })?;
    let fit = |axis: Axis| {
        fit_hold(plan, &flight.output[axis.index()], omega_max, points)
            .map_err(|e| invalid(format!("hold experiment on {}: {e}", axis.name())))
    };
    Ok(HoldFlight {
        responses: [fit(Axis::X)?, fit(Axis::Y)?, fit(Axis::Z)?],
        seconds: quadrotor.seconds_flown(),
        flight,
    })
}
