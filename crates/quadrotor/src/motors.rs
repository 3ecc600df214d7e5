//! Four rotors in an X configuration: first-order speed lag, quadratic thrust and drag-torque maps,
//! speed limits, and the mixer from (collective thrust, body moments) to per-rotor thrusts.
//!
//! Rotor i spins at ϖᵢ rad/s with ϖ̇ᵢ = (ϖ_cmd,i − ϖᵢ)/τ_m; its thrust is fᵢ = k_f ϖᵢ² along body z
//! and its reaction torque ±k_m ϖᵢ² about body z. Rotors sit at (±d, ±d, 0) with d = L/√2 for the
//! centre-to-rotor arm L: rotor 1 (+d, +d), 2 (−d, +d), 3 (−d, −d), 4 (+d, −d), spinning
//! alternately so that their reaction torques are +, −, +, −.

use nalgebra::{Matrix4, Vector3, Vector4};
use serde::Serialize;

/// Rotor and arm parameters. Units: N/(rad/s)², N·m/(rad/s)², s, rad/s, m.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MotorParams {
    /// k_f: thrust fᵢ = k_f ϖᵢ².
    pub thrust_coefficient: f64,
    /// k_m: reaction torque k_m ϖᵢ².
    pub torque_coefficient: f64,
    /// τ_m of the first-order speed lag.
    pub time_constant_s: f64,
    pub min_speed_rad_s: f64,
    pub max_speed_rad_s: f64,
    /// L, centre of mass to rotor axis.
    pub arm_length_m: f64,
}

const SPIN: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
const SIGN_X: [f64; 4] = [1.0, -1.0, -1.0, 1.0];
const SIGN_Y: [f64; 4] = [1.0, 1.0, -1.0, -1.0];

impl MotorParams {
    /// d = L/√2, the moment arm of each rotor about body x and y.
    pub fn moment_arm_m(&self) -> f64 {
        self.arm_length_m / std::f64::consts::SQRT_2
    }

    /// κ = k_m/k_f, reaction torque per newton of thrust, m.
    pub fn torque_to_thrust_m(&self) -> f64 {
        self.torque_coefficient / self.thrust_coefficient
    }

    pub fn max_thrust_per_rotor_n(&self) -> f64 {
        self.thrust_coefficient * self.max_speed_rad_s * self.max_speed_rad_s
    }

    pub fn min_thrust_per_rotor_n(&self) -> f64 {
        self.thrust_coefficient * self.min_speed_rad_s * self.min_speed_rad_s
    }

    /// The rotor speed that gives thrust f (clamped to the speed limits).
    pub fn speed_for_thrust(&self, thrust_n: f64) -> f64 {
        (thrust_n.max(0.0) / self.thrust_coefficient)
            .sqrt()
            .clamp(self.min_speed_rad_s, self.max_speed_rad_s)
    }

    /// Collective thrust (N) and body moments (N·m) produced by rotor speeds ϖ.
    pub fn wrench(&self, speeds: &[f64; 4]) -> (f64, Vector3<f64>) {
        let d = self.moment_arm_m();
        let mut thrust = 0.0;
        let mut moment = Vector3::zeros();
        for i in 0..4 {
            let f = self.thrust_coefficient * speeds[i] * speeds[i];
            thrust += f;
            moment.x += SIGN_Y[i] * d * f;
            moment.y -= SIGN_X[i] * d * f;
            moment.z += SPIN[i] * self.torque_coefficient * speeds[i] * speeds[i];
        }
        (thrust, moment)
    }
}

/// Inverts the allocation [T, M_x, M_y, M_z]ᵀ = A f, then clamps each rotor's thrust to its limits
/// (per-rotor saturation, as the Crazyflie firmware's power distribution does).
#[derive(Clone, Debug)]
pub struct Mixer {
    inverse: Matrix4<f64>,
    min_thrust: f64,
    max_thrust: f64,
}

impl Mixer {
    pub fn new(motors: &MotorParams) -> Self {
        let d = motors.moment_arm_m();
        let kappa = motors.torque_to_thrust_m();
        let a = Matrix4::from_fn(|row, i| match row {
            0 => 1.0,
            1 => SIGN_Y[i] * d,
            2 => -SIGN_X[i] * d,
            _ => SPIN[i] * kappa,
        });
        // A has orthogonal rows of non-zero norm for any d, κ > 0, so it is invertible.
        let inverse = a.try_inverse().unwrap_or_else(Matrix4::zeros);
        Self {
            inverse,
            min_thrust: motors.min_thrust_per_rotor_n(),
            max_thrust: motors.max_thrust_per_rotor_n(),
        }
    }

    /// Per-rotor thrusts (N) for a collective thrust (N) and body moments (N·m), saturated.
    pub fn rotor_thrusts(&self, thrust_n: f64, moment: &Vector3<f64>) -> [f64; 4] {
        let f = self.inverse * Vector4::new(thrust_n, moment.x, moment.y, moment.z);
        [0, 1, 2, 3].map(|i| f[i].clamp(self.min_thrust, self.max_thrust))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixer_inverts_the_wrench() {
        let m = MotorParams {
            thrust_coefficient: 2.3e-8,
            torque_coefficient: 7.8e-10,
            time_constant_s: 0.05,
            min_speed_rad_s: 0.0,
            max_speed_rad_s: 2500.0,
            arm_length_m: 0.046,
        };
        let mixer = Mixer::new(&m);
        let moment = Vector3::new(1e-4, -2e-4, 3e-6);
        let f = mixer.rotor_thrusts(0.3, &moment);
        let speeds = f.map(|f| m.speed_for_thrust(f));
        let (t, mm) = m.wrench(&speeds);
        assert!((t - 0.3).abs() < 1e-12);
        assert!((mm - moment).norm() < 1e-12);
    }
}
