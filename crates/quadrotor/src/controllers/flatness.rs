//! The Mellinger–Kumar geometric tracking controller (Mellinger and Kumar, ICRA 2011), as in the
//! Bitcraze firmware's `controller_mellinger.c`, in SI units.
//!
//! Position loop (at `position_rate_hz`): F_d = m g e₃ + K_p e_p + K_d e_v + K_i ∫e_p, with
//! e_p = y_r − p, e_v = −v (the reference is a position setpoint: no velocity or acceleration
//! feed-forward, as in the paper's baseline y_r → y_a) and the integral clamped to ±i_range.
//! Attitude loop (at `attitude_rate_hz`): R_d has body z along F_d and heading 0, T = F_d · R e₃,
//! M = −K_R e_R − K_ω ω − K_dω dω/dt with e_R = ½ vee(R_dᵀR − RᵀR_d) (ω_d = 0: the firmware derives
//! ω_d from the setpoint's jerk, which a position setpoint does not have).

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use super::{attitude_error, attitude_from_thrust_direction};
use crate::dynamics::GRAVITY;
use crate::motors::MotorParams;

/// Gains in SI units. Position: N/m, N·s/m, N/(m·s), m·s. Attitude: N·m/rad, N·m·s/rad, N·m·s².
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlatnessGains {
    pub kp_xy: f64,
    pub kd_xy: f64,
    pub ki_xy: f64,
    pub kp_z: f64,
    pub kd_z: f64,
    pub ki_z: f64,
    pub i_range_xy: f64,
    pub i_range_z: f64,
    pub k_r_xy: f64,
    pub k_w_xy: f64,
    pub kd_omega_rp: f64,
    pub k_r_z: f64,
    pub k_w_z: f64,
    pub position_rate_hz: f64,
    pub attitude_rate_hz: f64,
}

/// The firmware's gains: position gains already in N/m (the firmware's target thrust is in newtons),
/// attitude gains in PWM units of moment per unit of its attitude error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FirmwareMellingerGains {
    pub kp_xy: f64,
    pub kd_xy: f64,
    pub ki_xy: f64,
    pub kp_z: f64,
    pub kd_z: f64,
    pub ki_z: f64,
    pub i_range_xy: f64,
    pub i_range_z: f64,
    pub kr_xy: f64,
    pub kw_xy: f64,
    pub kd_omega_rp: f64,
    pub kr_z: f64,
    pub kw_z: f64,
    /// PWM units per newton of collective thrust.
    pub mass_thrust: f64,
}

impl FlatnessGains {
    /// Converts the firmware's attitude gains to SI on `motors`' geometry. The firmware sends
    /// PWM_i = massThrust·T ∓ M_x/2 ± M_y/2 ± M_z to every motor, so one motor's thrust is
    /// PWM_i/(4 massThrust) N (linearised at the operating point) and a moment command M in PWM units
    /// yields d·M/(2 massThrust) N·m about x or y (d = L/√2) and κ M/massThrust about z (κ = k_m/k_f).
    /// Its attitude error is vee(R_dᵀR − RᵀR_d), twice ours, hence the factor 2 on K_R.
    pub fn from_firmware(
        fw: &FirmwareMellingerGains,
        motors: &MotorParams,
        position_rate_hz: f64,
        attitude_rate_hz: f64,
    ) -> Self {
        let xy = motors.moment_arm_m() / (2.0 * fw.mass_thrust);
        let z = motors.torque_to_thrust_m() / fw.mass_thrust;
        Self {
            kp_xy: fw.kp_xy,
            kd_xy: fw.kd_xy,
            ki_xy: fw.ki_xy,
            kp_z: fw.kp_z,
            kd_z: fw.kd_z,
            ki_z: fw.ki_z,
            i_range_xy: fw.i_range_xy,
            i_range_z: fw.i_range_z,
            k_r_xy: 2.0 * fw.kr_xy * xy,
            k_w_xy: fw.kw_xy * xy,
            kd_omega_rp: fw.kd_omega_rp * xy,
            k_r_z: 2.0 * fw.kr_z * z,
            k_w_z: fw.kw_z * z,
            position_rate_hz,
            attitude_rate_hz,
        }
    }
}

/// The controller's state: integrator, the desired force and attitude of the last position update,
/// and the previous body rate for the rate-derivative term.
#[derive(Clone, Debug)]
pub struct FlatnessController {
    gains: FlatnessGains,
    mass_kg: f64,
    integral: Vector3<f64>,
    force: Vector3<f64>,
    desired: Matrix3<f64>,
    previous_rate: Vector3<f64>,
}

impl FlatnessController {
    /// In hover: F_d = m g e₃, R_d = I.
    pub fn new(gains: FlatnessGains, mass_kg: f64) -> Self {
        Self {
            gains,
            mass_kg,
            integral: Vector3::zeros(),
            force: Vector3::new(0.0, 0.0, mass_kg * GRAVITY),
            desired: Matrix3::identity(),
            previous_rate: Vector3::zeros(),
        }
    }

    /// The position loop: reference and measured position (m), measured velocity (m/s).
    pub fn position_update(
        &mut self,
        reference: &Vector3<f64>,
        position: &Vector3<f64>,
        velocity: &Vector3<f64>,
    ) {
        let g = &self.gains;
        let dt = 1.0 / g.position_rate_hz;
        let e = reference - position;
        let kp = Vector3::new(g.kp_xy, g.kp_xy, g.kp_z);
        let kd = Vector3::new(g.kd_xy, g.kd_xy, g.kd_z);
        let ki = Vector3::new(g.ki_xy, g.ki_xy, g.ki_z);
        let range = Vector3::new(g.i_range_xy, g.i_range_xy, g.i_range_z);
        for i in 0..3 {
            self.integral[i] = (self.integral[i] + e[i] * dt).clamp(-range[i], range[i]);
        }
        self.force = Vector3::new(0.0, 0.0, self.mass_kg * GRAVITY) + kp.component_mul(&e)
            - kd.component_mul(velocity)
            + ki.component_mul(&self.integral);
        if self.force.z > 1e-6 * self.mass_kg {
            self.desired = attitude_from_thrust_direction(&self.force);
        }
    }

    /// The attitude loop: collective thrust (N) and body moments (N·m) for attitude R and body rate ω.
    pub fn attitude_update(
        &mut self,
        rotation: &Matrix3<f64>,
        body_rate: &Vector3<f64>,
    ) -> (f64, Vector3<f64>) {
        let g = &self.gains;
        let dt = 1.0 / g.attitude_rate_hz;
        let thrust = self.force.dot(&rotation.column(2).into_owned()).max(0.0);
        let e_r = attitude_error(&self.desired, rotation);
        let rate_derivative = (body_rate - self.previous_rate) / dt;
        self.previous_rate = *body_rate;
        let moment = Vector3::new(
            -g.k_r_xy * e_r.x - g.k_w_xy * body_rate.x - g.kd_omega_rp * rate_derivative.x,
            -g.k_r_xy * e_r.y - g.k_w_xy * body_rate.y - g.kd_omega_rp * rate_derivative.y,
            -g.k_r_z * e_r.z - g.k_w_z * body_rate.z,
        );
        (thrust, moment)
    }
}
