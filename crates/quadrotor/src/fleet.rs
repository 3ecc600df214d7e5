//! The paper's fleet (Sec. V-A): target R_t, a Crazyflie 2.0, and sources R_s1 … R_s5. Every number
//! carries its source; "estimate" marks a value no source in `shared/reference/platforms.md` gives.
//!
//! Sizes follow the paper's ratios to the target (mass / rotor distance): s1 0.86/1, s2 1/1,
//! s3 13.7/3.9, s4 13.7/3.9, s5 14.5/3.1. The simulators s2 and s4 are exactly t and s3 with drag
//! and delays set to zero ([`RobotSpec::without_drag_and_delays`]).

use serde::Serialize;

use crate::controllers::flatness::FirmwareMellingerGains;
use crate::controllers::{BaselineController, FeedbackLinearizationGains, FlatnessGains};
use crate::dynamics::{Airframe, BodyParams, GRAVITY};
use crate::motors::MotorParams;

/// Transport delays, s. Crazyflie class: `command` delays the setpoint sent over the radio to the
/// onboard controller. Parrot class: it delays the attitude command sent over WiFi to the onboard
/// loop. `measurement` delays the motion-capture position (and the velocity estimated from it).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Delays {
    pub command_s: f64,
    pub measurement_s: f64,
}

/// What references a robot accepts, per axis x, y, z: half the peak-to-peak excursion (m), the
/// largest speed (m/s) and acceleration (m/s²) of the sampled reference (finite differences).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Envelope {
    pub max_amplitude_m: [f64; 3],
    pub max_velocity_m_s: [f64; 3],
    pub max_acceleration_m_s2: [f64; 3],
}

/// One robot: airframe, baseline controller, delays, sensing, limits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotSpec {
    /// `t`, `s1` … `s5`.
    pub name: String,
    pub description: String,
    pub airframe: Airframe,
    pub controller: BaselineController,
    pub delays: Delays,
    /// Standard deviation of the Gaussian noise on each measured position coordinate, m.
    pub position_noise_std_m: f64,
    pub envelope: Envelope,
    /// RK4 rate, Hz; the controllers' rates must divide it.
    pub physics_rate_hz: f64,
    /// Tilt beyond which a flight is reported as diverged, rad.
    pub divergence_tilt_rad: f64,
    /// Distance from the reference beyond which a flight is reported as diverged, m.
    pub divergence_distance_m: f64,
}

impl RobotSpec {
    /// The same robot with D = 0 and no delays: how the paper's simulators R_s2, R_s4 differ from
    /// R_t, R_s3.
    pub fn without_drag_and_delays(&self, name: &str, description: &str) -> Self {
        let mut s = self.clone();
        s.name = name.into();
        s.description = description.into();
        s.airframe.body.drag_n_s_per_m = [0.0; 3];
        s.delays = Delays {
            command_s: 0.0,
            measurement_s: 0.0,
        };
        s
    }

    /// True for the Crazyflie class (flatness-based baseline).
    pub fn is_crazyflie_class(&self) -> bool {
        matches!(self.controller, BaselineController::Flatness(_))
    }
}

/// The robot names, target first.
pub const ROBOT_NAMES: [&str; 6] = ["t", "s1", "s2", "s3", "s4", "s5"];

/// Paper Sec. V-A: the target's mass with markers, kg.
const TARGET_MASS_KG: f64 = 0.036;
/// Bitcraze firmware `platform_defaults` arm, m (the paper's 14 cm rotor-to-rotor distance sets
/// only the ratios below).
const CRAZYFLIE_ARM_M: f64 = 0.046;
/// Motion-capture position noise, m (estimate: sub-millimetre motion capture).
const MOCAP_NOISE_M: f64 = 0.0005;
/// Arena limits for references, m and m/s (estimate: a few-metre indoor flight space).
const MAX_AMPLITUDE_M: f64 = 1.0;
const MAX_SPEED_M_S: f64 = 2.0;

fn crazyflie_motors() -> MotorParams {
    MotorParams {
        // RotorPy `crazyflie_params.py` (from Förster 2015, "System identification of the
        // Crazyflie 2.0"): k_η, k_m, τ_m, speed range.
        thrust_coefficient: 2.3e-8,
        torque_coefficient: 7.8e-10,
        time_constant_s: 0.072,
        min_speed_rad_s: 0.0,
        max_speed_rad_s: 2500.0,
        arm_length_m: CRAZYFLIE_ARM_M,
    }
}

/// Linear drag D = c Σϖᵢ at hover (rotor drag, RotorPy/Förster 2015: c_xy = k_d = 10.2506e-7,
/// c_z = k_z = 7.553e-7 kg/rad).
fn crazyflie_drag(mass_kg: f64, motors: &MotorParams) -> [f64; 3] {
    let sum_speeds = 4.0 * (mass_kg * GRAVITY / (4.0 * motors.thrust_coefficient)).sqrt();
    [
        10.2506e-7 * sum_speeds,
        10.2506e-7 * sum_speeds,
        7.553e-7 * sum_speeds,
    ]
}

/// Bitcraze firmware `controller_mellinger.c` gains (platforms.md; i_range_xy 2.0 and i_range_z 0.4
/// from the same file), massThrust 132000.
const MELLINGER_FIRMWARE: FirmwareMellingerGains = FirmwareMellingerGains {
    kp_xy: 0.4,
    kd_xy: 0.2,
    ki_xy: 0.05,
    kp_z: 1.25,
    kd_z: 0.4,
    ki_z: 0.05,
    i_range_xy: 2.0,
    i_range_z: 0.4,
    kr_xy: 70000.0,
    kw_xy: 20000.0,
    kd_omega_rp: 200.0,
    kr_z: 60000.0,
    kw_z: 12000.0,
    mass_thrust: 132000.0,
};

/// Envelope from the airframe: speed and amplitude from the arena, acceleration at most what the
/// thrust can give laterally (g√((T/W)² − 1)) or a tilt limit allows (g tan θ_max), and vertically
/// at most min(g, (T/W − 1)g).
fn envelope(airframe: &Airframe, max_tilt_rad: Option<f64>) -> Envelope {
    let tw = airframe.thrust_to_weight();
    let mut lateral = GRAVITY * (tw * tw - 1.0).max(0.0).sqrt();
    if let Some(tilt) = max_tilt_rad {
        lateral = lateral.min(GRAVITY * tilt.tan());
    }
    let vertical = GRAVITY.min((tw - 1.0).max(0.0) * GRAVITY);
    Envelope {
        max_amplitude_m: [MAX_AMPLITUDE_M; 3],
        max_velocity_m_s: [MAX_SPEED_M_S; 3],
        max_acceleration_m_s2: [lateral, lateral, vertical],
    }
}

fn crazyflie(name: &str, description: &str, mass_ratio: f64) -> RobotSpec {
    let motors = crazyflie_motors();
    let mass_kg = mass_ratio * TARGET_MASS_KG;
    // crazyswarm2 `crazyflie_sim/backend/np.py` inertia (0.034 kg airframe), scaled with the mass
    // ratio for the light Crazyflie (estimate: same geometry, lighter).
    let inertia = [16.57e-6, 16.66e-6, 29.26e-6].map(|j| j * mass_ratio);
    let drag = crazyflie_drag(mass_kg, &motors);
    // Firmware: position loop 100 Hz, attitude 500 Hz.
    let gains = FlatnessGains::from_firmware(&MELLINGER_FIRMWARE, &motors, 100.0, 500.0);
    let airframe = Airframe {
        body: BodyParams {
            mass_kg,
            inertia_kg_m2: inertia,
            drag_n_s_per_m: drag,
        },
        motors,
    };
    RobotSpec {
        name: name.into(),
        description: description.into(),
        envelope: envelope(&airframe, None),
        airframe,
        controller: BaselineController::Flatness(gains),
        // Estimates from platforms.md ("a few tens of ms of latency over the radio"): 20 ms on the
        // motion-capture position, 10 ms (one 100 Hz radio frame) on the setpoint.
        delays: Delays {
            command_s: 0.01,
            measurement_s: 0.02,
        },
        position_noise_std_m: MOCAP_NOISE_M,
        physics_rate_hz: 500.0,
        divergence_tilt_rad: 60f64.to_radians(),
        divergence_distance_m: 2.0,
    }
}

/// BebopS `urdf/bebop_base.urdf.xacro`: motor constant 8.54858e-6 N/(rad/s)², moment constant
/// 0.016 m, time constant 0.0125 s, max 1475 rad/s. Used for both Parrots (the reference gives no
/// identified AR.Drone rotor model).
fn parrot_motors(arm_length_m: f64) -> MotorParams {
    MotorParams {
        thrust_coefficient: 8.54858e-6,
        torque_coefficient: 0.016 * 8.54858e-6,
        time_constant_s: 0.0125,
        min_speed_rad_s: 0.0,
        max_speed_rad_s: 1475.0,
        arm_length_m,
    }
}

/// Rotor drag D_xy = c Σϖᵢ at hover with BebopS's rotor_drag_coefficient c = 8.06428e-5; RotorS's
/// rotor drag has no axial term, so D_z = 0.
fn parrot_drag(mass_kg: f64, motors: &MotorParams) -> [f64; 3] {
    let sum_speeds = 4.0 * (mass_kg * GRAVITY / (4.0 * motors.thrust_coefficient)).sqrt();
    [8.06428e-5 * sum_speeds, 8.06428e-5 * sum_speeds, 0.0]
}

/// The offboard feedback-linearising PD and the onboard loop model, shared by both Parrots.
/// Estimates (no source gives them): position PD ω_n = 1.5 rad/s (x, y) and 2.5 rad/s (z) at
/// ζ = 0.9 (K_p = ω_n², K_d = 2ζω_n), conservative for the ≈ 0.1 s of lag; onboard attitude lag
/// 0.06 s and WiFi command delay 0.04 s, about the "100 ms of lag" platforms.md gives for the
/// AR.Drone's onboard loop and link; vertical-speed loop 0.2 s; inner attitude PD ω_n = 25 rad/s,
/// ζ = 0.8 (fast against the lag it realises); offboard 100 Hz, onboard 500 Hz.
fn parrot_gains(max_tilt_rad: f64) -> FeedbackLinearizationGains {
    FeedbackLinearizationGains {
        kp_xy: 1.5 * 1.5,
        kd_xy: 2.0 * 0.9 * 1.5,
        kp_z: 2.5 * 2.5,
        kd_z: 2.0 * 0.9 * 2.5,
        max_tilt_rad,
        attitude_lag_s: 0.06,
        vertical_speed_lag_s: 0.2,
        inner_natural_frequency_rad_s: 25.0,
        inner_damping: 0.8,
        yaw_natural_frequency_rad_s: 8.0,
        position_rate_hz: 100.0,
        onboard_rate_hz: 500.0,
    }
}

fn parrot(
    name: &str,
    description: &str,
    mass_ratio: f64,
    size_ratio: f64,
    max_tilt_rad: f64,
) -> RobotSpec {
    let mass_kg = mass_ratio * TARGET_MASS_KG;
    let arm = size_ratio * CRAZYFLIE_ARM_M;
    // BebopS `resource/bebop.yaml`: 0.5 kg, J = 0.00389/0.00389/0.0078 kg·m², arm 0.12905 m; scaled
    // as J ∝ m L² to this airframe (estimate for the AR.Drone, ≈ exact for the Bebop).
    let scale = (mass_kg / 0.5) * (arm / 0.12905).powi(2);
    let inertia = [0.00389, 0.00389, 0.0078].map(|j| j * scale);
    let motors = parrot_motors(arm);
    let drag = parrot_drag(mass_kg, &motors);
    let airframe = Airframe {
        body: BodyParams {
            mass_kg,
            inertia_kg_m2: inertia,
            drag_n_s_per_m: drag,
        },
        motors,
    };
    RobotSpec {
        name: name.into(),
        description: description.into(),
        envelope: envelope(&airframe, Some(max_tilt_rad)),
        airframe,
        controller: BaselineController::FeedbackLinearization(parrot_gains(max_tilt_rad)),
        // WiFi command delay (see `parrot_gains`); motion capture to the offboard computer over a
        // wired link, 10 ms (estimate).
        delays: Delays {
            command_s: 0.04,
            measurement_s: 0.01,
        },
        position_noise_std_m: MOCAP_NOISE_M,
        physics_rate_hz: 500.0,
        divergence_tilt_rad: 60f64.to_radians(),
        divergence_distance_m: 2.0,
    }
}

/// R_t: Crazyflie 2.0 (paper: 36 g with markers).
pub fn target() -> RobotSpec {
    crazyflie("t", "Crazyflie 2.0 (target)", 1.0)
}

/// R_s3: Parrot AR.Drone 2.0, mass 13.7×, size 3.9× the target (paper). Tilt limit 0.52 rad, the
/// largest `euler_angle_max` the AR.Drone SDK accepts.
pub fn ardrone() -> RobotSpec {
    parrot("s3", "Parrot AR.Drone 2.0", 13.7, 3.9, 0.52)
}

/// The whole fleet in the order of [`ROBOT_NAMES`].
pub fn fleet() -> Vec<RobotSpec> {
    let t = target();
    // Paper: "Crazyflie 2.0 (light)", 0.86× the mass, same size.
    let s1 = crazyflie("s1", "Crazyflie 2.0, light", 0.86);
    let s2 = t.without_drag_and_delays("s2", "Crazyflie simulator (R_t without drag and delays)");
    let s3 = ardrone();
    let s4 = s3.without_drag_and_delays("s4", "AR.Drone simulator (R_s3 without drag and delays)");
    // Paper: Bebop 2, mass 14.5×, size 3.1× (BebopS: 0.5 kg, arm 0.129 m, close to 0.522 kg and
    // 0.143 m). Tilt limit 35° (estimate: the largest max-tilt setting of Parrot's piloting app).
    let s5 = parrot("s5", "Parrot Bebop 2", 14.5, 3.1, 35f64.to_radians());
    vec![t, s1, s2, s3, s4, s5]
}

/// The robot called `name` (`t`, `s1` … `s5`).
pub fn robot(name: &str) -> Option<RobotSpec> {
    fleet().into_iter().find(|r| r.name == name)
}
