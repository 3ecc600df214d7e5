//! The multi-frequency design on quadrotors with the three axes in one flight
//! (`shareguard::joint`): every robot flies each joint flight once, and each axis' output is
//! fitted at its own frequencies and its estimator told. Robot seconds count every second flown,
//! settle included.

use shareguard::certify::DriverError;
use shareguard::estimator::Estimator;
use shareguard::experiment::FrequencyResponseSample;
use shareguard::joint::{fit_joint, observe_joint, plan_joint_flight, JointFlight};
use shareguard::multisine::MultisinePlan;

use crate::simulation::{Quadrotor, Reference3};

/// Seconds each of the fleet's joint flights holds before its fit window (the first half fading
/// in): with 2 s the Parrots' slow tails read |E| up to 0.9 % low against the long experiments, with
/// 3 s at most 0.1 % (their own noise), 3 s more in all (`--example designs -- 5`, seeds 0–4:
/// Ê*/truth 0.991–1.028 in 56.3 s, 0.999–1.033 in 59.3 s).
pub const FLIGHT_SETTLE_S: f64 = 3.0;

/// The reference of every axis as flown (`MultisinePlan::flown_references`; zero where an axis
/// carries nothing).
fn references(plan: &MultisinePlan) -> Result<Reference3, String> {
    let mut flown = plan
        .flown_references()
        .map_err(|e| e.to_string())?
        .into_iter();
    let axes: [Vec<f64>; 3] = std::array::from_fn(|_| flown.next().unwrap_or_default());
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
) -> Result<Vec<Vec<FrequencyResponseSample>>, DriverError> {
    let robot = quadrotor.spec().name.clone();
    let error = |error: String| DriverError::Flight {
        robot: robot.clone(),
        error,
    };
    let reference = references(&flight.plan).map_err(&error)?;
    let output = quadrotor
        .fly(&reference)
        .map_err(|e| error(e.to_string()))?;
    fit_joint(flight, &output.output).map_err(|e| error(e.to_string()))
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
    Ok(observe_joint(
        estimators,
        flight,
        &target_samples,
        &source_samples,
    )?)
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
