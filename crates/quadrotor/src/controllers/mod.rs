//! The baseline controllers: what the vehicle runs between the position reference y_r and the
//! rotors. Both see the same measurement (delayed, noisy motion-capture position and the delayed
//! velocity of an ideal state estimator) and write rotor speed commands.

pub mod feedback_linearization;
pub mod flatness;

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

pub use feedback_linearization::{FeedbackLinearizationController, FeedbackLinearizationGains};
pub use flatness::{FlatnessController, FlatnessGains};

/// Which baseline a robot flies, with its gains.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum BaselineController {
    /// Crazyflie class: Mellinger–Kumar geometric tracking controller, onboard.
    Flatness(FlatnessGains),
    /// Parrot class: offboard feedback-linearising PD over an onboard attitude loop.
    FeedbackLinearization(FeedbackLinearizationGains),
}

/// vee of a skew-symmetric matrix: vee([a]ₓ) = a.
pub(crate) fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// e_R = ½ vee(R_dᵀR − RᵀR_d), the geometric attitude error (Lee et al. 2010, Mellinger–Kumar 2011).
pub(crate) fn attitude_error(desired: &Matrix3<f64>, actual: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * vee(&(desired.transpose() * actual - actual.transpose() * desired))
}

/// R_d with body z along `thrust_direction` and the heading ψ = 0 (x_c = world x).
pub(crate) fn attitude_from_thrust_direction(thrust_direction: &Vector3<f64>) -> Matrix3<f64> {
    let z = thrust_direction.normalize();
    let y = z.cross(&Vector3::x()).normalize();
    let x = y.cross(&z);
    Matrix3::from_columns(&[x, y, z])
}
