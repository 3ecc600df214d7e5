//! 6-DOF rigid-body dynamics of a quadrotor with quaternion attitude, rotor-speed states and linear
//! translational drag, integrated by fixed-step RK4.
//!
//! World frame z up, body frame z along the thrust. With R(q) the body-to-world rotation:
//! ṗ = v, m v̇ = R e₃ T − D v − m g e₃, q̇ = ½ q ⊗ (0, ω), J ω̇ = M − ω × J ω, ϖ̇ = (ϖ_cmd − ϖ)/τ_m,
//! where (T, M) is the rotors' wrench (see `motors`) and D = diag(d_x, d_y, d_z) acts in the world
//! frame (the rotor-induced drag of small tilts).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::motors::MotorParams;

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.81;

/// Mass, principal inertia and translational drag. Units: kg, kg·m², N·s/m.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BodyParams {
    pub mass_kg: f64,
    /// J = diag(J_xx, J_yy, J_zz).
    pub inertia_kg_m2: [f64; 3],
    /// D = diag(d_x, d_y, d_z): drag force −D v.
    pub drag_n_s_per_m: [f64; 3],
}

/// The full state. Units: m, m/s, unit quaternion (w, x, y, z), rad/s (body), rad/s (rotors).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub attitude: Quaternion<f64>,
    pub body_rate: Vector3<f64>,
    pub rotor_speed: [f64; 4],
}

impl State {
    /// At rest at `position`, level, rotors at `rotor_speed`.
    pub fn at_rest(position: Vector3<f64>, rotor_speed: f64) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            attitude: Quaternion::identity(),
            body_rate: Vector3::zeros(),
            rotor_speed: [rotor_speed; 4],
        }
    }

    /// R(q), body to world (q normalised first).
    pub fn rotation(&self) -> Matrix3<f64> {
        UnitQuaternion::from_quaternion(self.attitude)
            .to_rotation_matrix()
            .into_inner()
    }

    /// Angle between body z and world z, rad.
    pub fn tilt_rad(&self) -> f64 {
        self.rotation()[(2, 2)].clamp(-1.0, 1.0).acos()
    }

    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|x| x.is_finite())
            && self.velocity.iter().all(|x| x.is_finite())
            && self.attitude.coords.iter().all(|x| x.is_finite())
            && self.body_rate.iter().all(|x| x.is_finite())
            && self.rotor_speed.iter().all(|x| x.is_finite())
    }

    fn axpy(&self, h: f64, k: &Self) -> Self {
        let mut rotor_speed = self.rotor_speed;
        for (r, kr) in rotor_speed.iter_mut().zip(&k.rotor_speed) {
            *r += h * kr;
        }
        Self {
            position: self.position + h * k.position,
            velocity: self.velocity + h * k.velocity,
            attitude: self.attitude + k.attitude * h,
            body_rate: self.body_rate + h * k.body_rate,
            rotor_speed,
        }
    }
}

/// The rigid body with its rotors.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Airframe {
    pub body: BodyParams,
    pub motors: MotorParams,
}

impl Airframe {
    /// ẋ for the state and rotor speed commands ϖ_cmd (held over the step).
    pub fn derivative(&self, x: &State, speed_command: &[f64; 4]) -> State {
        let b = &self.body;
        let (thrust, moment) = self.motors.wrench(&x.rotor_speed);
        let r = x.rotation();
        let drag = Vector3::new(
            b.drag_n_s_per_m[0] * x.velocity.x,
            b.drag_n_s_per_m[1] * x.velocity.y,
            b.drag_n_s_per_m[2] * x.velocity.z,
        );
        let acceleration =
            (r.column(2) * thrust - drag) / b.mass_kg - Vector3::new(0.0, 0.0, GRAVITY);
        let omega = x.body_rate;
        let attitude = x.attitude * Quaternion::from_parts(0.0, omega) * 0.5;
        let j = Vector3::from(b.inertia_kg_m2);
        let gyroscopic = omega.cross(&j.component_mul(&omega));
        let body_acceleration = (moment - gyroscopic).component_div(&j);
        let tau = self.motors.time_constant_s;
        let mut rotor = [0.0; 4];
        for i in 0..4 {
            rotor[i] = (speed_command[i] - x.rotor_speed[i]) / tau;
        }
        State {
            position: x.velocity,
            velocity: acceleration,
            attitude,
            body_rate: body_acceleration,
            rotor_speed: rotor,
        }
    }

    /// One classical RK4 step of `dt` seconds, then renormalises q and clamps rotor speeds to their
    /// limits (the motor driver's saturation).
    pub fn step(&self, x: &State, speed_command: &[f64; 4], dt: f64) -> State {
        let k1 = self.derivative(x, speed_command);
        let k2 = self.derivative(&x.axpy(0.5 * dt, &k1), speed_command);
        let k3 = self.derivative(&x.axpy(0.5 * dt, &k2), speed_command);
        let k4 = self.derivative(&x.axpy(dt, &k3), speed_command);
        let mut next = x.axpy(dt / 6.0, &k1);
        next = next.axpy(dt / 3.0, &k2);
        next = next.axpy(dt / 3.0, &k3);
        next = next.axpy(dt / 6.0, &k4);
        let norm = next.attitude.norm();
        if norm > 0.0 {
            next.attitude /= norm;
        }
        for r in &mut next.rotor_speed {
            *r = r.clamp(self.motors.min_speed_rad_s, self.motors.max_speed_rad_s);
        }
        next
    }

    /// The rotor speed at which the four rotors carry the weight, rad/s.
    pub fn hover_speed(&self) -> f64 {
        (self.body.mass_kg * GRAVITY / (4.0 * self.motors.thrust_coefficient)).sqrt()
    }

    /// Largest collective thrust over weight.
    pub fn thrust_to_weight(&self) -> f64 {
        4.0 * self.motors.max_thrust_per_rotor_n() / (self.body.mass_kg * GRAVITY)
    }

    /// Kinetic energy ½ m|v|² + ½ ωᵀJω, J.
    pub fn kinetic_energy(&self, x: &State) -> f64 {
        let j = Vector3::from(self.body.inertia_kg_m2);
        0.5 * self.body.mass_kg * x.velocity.norm_squared()
            + 0.5 * x.body_rate.dot(&j.component_mul(&x.body_rate))
    }

    /// Angular momentum in the world frame, R J ω, N·m·s.
    pub fn angular_momentum(&self, x: &State) -> Vector3<f64> {
        let j = Vector3::from(self.body.inertia_kg_m2);
        x.rotation() * j.component_mul(&x.body_rate)
    }
}
