//! The Parrot-class baseline: an offboard feedback-linearising PD position controller (after Helwa
//! et al. 2018) commanding the vehicle's onboard loops over a delayed link.
//!
//! Offboard (at `position_rate_hz`): a = K_p (y_r − p) − K_d v per axis; the thrust direction
//! a + g e₃ is inverted into roll and pitch commands φ_c = atan2(−a_y, √(a_x² + (g + a_z)²)),
//! θ_c = atan2(a_x, g + a_z) (heading 0, clamped to the tilt limit), and the vertical-speed command
//! v_c = v_z + τ_v a_z inverts the onboard vertical-speed loop, so that p̈ ≈ a.
//! Onboard (at `onboard_rate_hz`): the commanded attitude passes a first-order lag τ_att (the
//! attitude response of the closed onboard loop) and is tracked on the rigid body by a fast
//! geometric PD, M = J(−ω_n² e_R − 2ζω_n ω); the collective thrust is
//! T = m (g + (v_c − v_z)/τ_v)/R₃₃ from the onboard vertical-speed estimate.

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Serialize;

use super::attitude_error;
use crate::dynamics::GRAVITY;

/// Gains. Position: s⁻², s⁻¹. Onboard: s (lags), rad/s (ω_n), 1 (ζ), rad (tilt limit), Hz.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FeedbackLinearizationGains {
    pub kp_xy: f64,
    pub kd_xy: f64,
    pub kp_z: f64,
    pub kd_z: f64,
    pub max_tilt_rad: f64,
    pub attitude_lag_s: f64,
    pub vertical_speed_lag_s: f64,
    pub inner_natural_frequency_rad_s: f64,
    pub inner_damping: f64,
    pub yaw_natural_frequency_rad_s: f64,
    pub position_rate_hz: f64,
    pub onboard_rate_hz: f64,
}

/// What the offboard controller sends: roll, pitch (rad), vertical speed (m/s).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AttitudeCommand {
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub vertical_speed_m_s: f64,
}

#[derive(Clone, Debug)]
pub struct FeedbackLinearizationController {
    gains: FeedbackLinearizationGains,
    mass_kg: f64,
    inertia: Vector3<f64>,
    max_thrust_n: f64,
    roll_lagged: f64,
    pitch_lagged: f64,
}

impl FeedbackLinearizationController {
    pub fn new(
        gains: FeedbackLinearizationGains,
        mass_kg: f64,
        inertia_kg_m2: [f64; 3],
        max_thrust_n: f64,
    ) -> Self {
        Self {
            gains,
            mass_kg,
            inertia: Vector3::from(inertia_kg_m2),
            max_thrust_n,
            roll_lagged: 0.0,
            pitch_lagged: 0.0,
        }
    }

    /// The offboard position loop.
    pub fn position_update(
        &self,
        reference: &Vector3<f64>,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) -> AttitudeCommand {
        let g = &self.gains;
        let e = reference - position;
        let a = Vector3::new(
            g.kp_xy * e.x - g.kd_xy * velocity.x,
            g.kp_xy * e.y - g.kd_xy * velocity.y,
            g.kp_z * e.z - g.kd_z * velocity.z,
        );
        let vertical = (GRAVITY + a.z).max(0.1 * GRAVITY);
        let pitch = a.x.atan2(vertical);
        let roll = (-a.y).atan2(a.x.hypot(vertical));
        AttitudeCommand {
            roll_rad: roll.clamp(-g.max_tilt_rad, g.max_tilt_rad),
            pitch_rad: pitch.clamp(-g.max_tilt_rad, g.max_tilt_rad),
            vertical_speed_m_s: velocity.z + g.vertical_speed_lag_s * a.z,
        }
    }

    /// The onboard loops: collective thrust (N) and body moments (N·m).
    pub fn onboard_update(
        &mut self,
        command: &AttitudeCommand,
        rotation: &Matrix3<f64>,
        body_rate: &Vector3<f64>,
        vertical_speed_m_s: f64,
    ) -> (f64, Vector3<f64>) {
        let g = &self.gains;
        let dt = 1.0 / g.onboard_rate_hz;
        let alpha = 1.0 - (-dt / g.attitude_lag_s).exp();
        self.roll_lagged += alpha * (command.roll_rad - self.roll_lagged);
        self.pitch_lagged += alpha * (command.pitch_rad - self.pitch_lagged);
        let desired: Matrix3<f64> =
            Rotation3::from_euler_angles(self.roll_lagged, self.pitch_lagged, 0.0).into_inner();
        let e_r = attitude_error(&desired, rotation);
        let wn = g.inner_natural_frequency_rad_s;
        let wz = g.yaw_natural_frequency_rad_s;
        let zeta = g.inner_damping;
        let angular = Vector3::new(
            -wn * wn * e_r.x - 2.0 * zeta * wn * body_rate.x,
            -wn * wn * e_r.y - 2.0 * zeta * wn * body_rate.y,
            -wz * wz * e_r.z - 2.0 * zeta * wz * body_rate.z,
        );
        let moment = self.inertia.component_mul(&angular);
        let vertical_acceleration =
            (command.vertical_speed_m_s - vertical_speed_m_s) / g.vertical_speed_lag_s;
        let cos_tilt = rotation[(2, 2)].max(0.5);
        let thrust = (self.mass_kg * (GRAVITY + vertical_acceleration) / cos_tilt)
            .clamp(0.0, self.max_thrust_n);
        (thrust, moment)
    }
}
