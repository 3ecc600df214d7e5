//! The hold experiment (`shareguard::low_frequency`) flown on a quadrotor: the three axes step to
//! the plan's amplitude together, from hover (decoupled in the linear regime near hover, so one
//! flight serves all three), and U_low of |E_t,s| below W per axis from the target's and a source's
//! flights. The flight is kept too, as baseline data for identifying the robot's loop.

use shareguard::low_frequency::{
    fit_hold, fit_hold_assuming, HoldError, HoldPlan, LowFrequencyBound, TAIL_FRACTION,
};

use crate::fleet::RobotSpec;
use crate::simulation::{Axis, Flight3, FlightError, Quadrotor, Reference3};

/// One hold flight of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldFlight {
    pub plan: HoldPlan,
    pub flight: Flight3,
    /// Seconds flown.
    pub seconds: f64,
}

/// Flies `plan` on every axis of `spec` at once (noise from `seed`).
pub fn fly_hold(spec: &RobotSpec, plan: &HoldPlan, seed: u64) -> Result<HoldFlight, FlightError> {
    let reference = plan
        .reference()
        .map_err(|e| FlightError::InvalidReference {
            robot: spec.name.clone(),
            message: e.to_string(),
        })?;
    let mut quadrotor = Quadrotor::new(spec.clone(), seed)?;
    let flight = quadrotor.fly(&Reference3 {
        sample_period_s: plan.sample_period_s,
        axes: [reference.clone(), reference.clone(), reference],
    })?;
    Ok(HoldFlight {
        plan: *plan,
        seconds: quadrotor.seconds_flown(),
        flight,
    })
}

/// U_low of |E_t,s(jω)| on `points` frequencies of [0, `omega_max`] for `axis`, from the target's
/// and the source's hold flights of one plan: from the ratio of their fits when both settle, and
/// from the fit of their difference (which settles when the robots share their slow modes) over
/// the source's fit (assuming, if it does not settle, a remainder of at most
/// [`TAIL_FRACTION`]·|A|); the one with the smaller supremum when both exist.
pub fn low_frequency_bound(
    target: &HoldFlight,
    source: &HoldFlight,
    axis: Axis,
    omega_max: f64,
    points: usize,
) -> Result<LowFrequencyBound, HoldError> {
    if target.plan != source.plan {
        return Err(HoldError::GridMismatch);
    }
    let plan = &target.plan;
    let (t, s) = (
        &target.flight.output[axis.index()],
        &source.flight.output[axis.index()],
    );
    let ratio = fit_hold(plan, t, omega_max, points)
        .and_then(|target| LowFrequencyBound::new(&target, &fit_hold(plan, s, omega_max, points)?));
    let difference: Vec<f64> = t.iter().zip(s).map(|(a, b)| a - b).collect();
    let from_difference = fit_hold(plan, &difference, omega_max, points).and_then(|d| {
        let source = fit_hold_assuming(plan, s, omega_max, points, TAIL_FRACTION)?;
        LowFrequencyBound::from_difference(&d, &source)
    });
    match (ratio, from_difference) {
        (Ok(a), Ok(b)) => Ok(if a.supremum() <= b.supremum() { a } else { b }),
        (Ok(a), Err(_)) | (Err(_), Ok(a)) => Ok(a),
        (Err(e), Err(_)) => Err(e),
    }
}
