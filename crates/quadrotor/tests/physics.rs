//! Physics sanity: hover, free fall, a torque-free spin, tracking, envelope and divergence.

use nalgebra::{Quaternion, Vector3};
use shareguard::experiment::fit_response;
use shareguard_quadrotor::controllers::BaselineController;
use shareguard_quadrotor::dynamics::{State, GRAVITY};
use shareguard_quadrotor::identification::experiment_policy;
use shareguard_quadrotor::{fleet, Axis, FlightError, Quadrotor, Reference3};

#[test]
fn hover_thrust_equals_weight_and_hover_holds() {
    for spec in fleet::fleet() {
        let a = &spec.airframe;
        let (thrust, moment) = a.motors.wrench(&[a.hover_speed(); 4]);
        let weight = a.body.mass_kg * GRAVITY;
        assert!((thrust - weight).abs() < 1e-12 * weight, "{}", spec.name);
        assert!(moment.norm() < 1e-15);
        let mut quiet = spec.clone();
        quiet.position_noise_std_m = 0.0;
        let mut q = Quadrotor::new(quiet, 0).unwrap();
        let start = [0.3, -0.2, 1.0];
        let r = Reference3 {
            sample_period_s: 0.01,
            axes: start.map(|p| vec![p; 500]),
        };
        let f = q.fly(&r).unwrap();
        for (i, (output, p)) in f.output.iter().zip(start).enumerate() {
            let drift = output.iter().map(|y| (y - p).abs()).fold(0.0, f64::max);
            assert!(drift < 1e-9, "{} axis {i}: drift {drift}", spec.name);
        }
    }
}

#[test]
fn free_fall_without_thrust() {
    // Rotors stopped: only gravity and drag act. Without drag z = z₀ − g t²/2; with drag
    // v_z = −(m g/d)(1 − e^{−d t/m}).
    for spec in [fleet::target(), fleet::robot("s2").unwrap()] {
        let a = &spec.airframe;
        let mut x = State::at_rest(Vector3::new(0.0, 0.0, 10.0), 0.0);
        let h = 0.002;
        for _ in 0..500 {
            x = a.step(&x, &[0.0; 4], h);
        }
        let t = 1.0;
        let (m, d) = (a.body.mass_kg, a.body.drag_n_s_per_m[2]);
        let (v, z) = if d == 0.0 {
            (-GRAVITY * t, 10.0 - 0.5 * GRAVITY * t * t)
        } else {
            let k = d / m;
            let v_inf = GRAVITY / k;
            (
                -v_inf * (1.0 - (-k * t).exp()),
                10.0 - v_inf * (t - (1.0 - (-k * t).exp()) / k),
            )
        };
        assert!(
            (x.velocity.z - v).abs() < 1e-9,
            "{}: {} vs {v}",
            spec.name,
            x.velocity.z
        );
        assert!((x.position.z - z).abs() < 1e-9, "{}", spec.name);
        assert!(x.velocity.xy().norm() < 1e-15 && x.body_rate.norm() < 1e-15);
    }
}

#[test]
fn torque_free_spin_conserves_momentum_and_energy() {
    let spec = fleet::ardrone();
    let a = &spec.airframe;
    let mut x = State::at_rest(Vector3::zeros(), 0.0);
    x.body_rate = Vector3::new(3.0, -2.0, 5.0);
    x.attitude = Quaternion::new(0.9, 0.1, -0.3, 0.2).normalize();
    let (l0, e0) = (a.angular_momentum(&x), a.kinetic_energy(&x));
    for _ in 0..5000 {
        x = a.step(&x, &[0.0; 4], 0.001);
    }
    // Kinetic energy also gains the translational part of the fall: subtract it.
    let rotational = a.kinetic_energy(&x) - 0.5 * a.body.mass_kg * x.velocity.norm_squared();
    assert!(
        (a.angular_momentum(&x) - l0).norm() < 1e-9 * l0.norm(),
        "{:?}",
        l0
    );
    assert!((rotational - e0).abs() < 1e-9 * e0);
    assert!((x.attitude.norm() - 1.0).abs() < 1e-12);
    // Energy of the fall: ½ m v² = m g |Δz| with D = 0.
    let mut s4 = fleet::robot("s4").unwrap().airframe;
    s4.body.drag_n_s_per_m = [0.0; 3];
    let mut y = State::at_rest(Vector3::zeros(), 0.0);
    for _ in 0..1000 {
        y = s4.step(&y, &[0.0; 4], 0.001);
    }
    let kinetic = 0.5 * y.velocity.norm_squared();
    assert!((kinetic - GRAVITY * -y.position.z).abs() < 1e-9);
}

/// A 0.25 m step as a 0.6 s minimum-jerk transition (an instantaneous step is refused by the
/// velocity limit, see below).
fn smooth_step(n: usize, dt: f64, t0: f64, amplitude: f64) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let s = ((k as f64 * dt - t0) / 0.6).clamp(0.0, 1.0);
            amplitude * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
        })
        .collect()
}

/// A 0.25 m step response `y`: peak below `overshoot` × 0.25 m, within 1 cm of 0.25 m from sample
/// `settled_from` (10 s after the step) on.
fn assert_step_tracked(label: &str, y: &[f64], settled_from: usize, overshoot: f64) {
    let peak = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let settled = y[settled_from..]
        .iter()
        .map(|v| (v - 0.25).abs())
        .fold(0.0, f64::max);
    assert!(peak < 0.25 * overshoot, "{label}: overshoot to {peak}");
    assert!(settled < 0.01, "{label}: {settled} from 0.25 after 10 s");
}

#[test]
fn every_robot_tracks_a_step_on_every_axis() {
    for spec in fleet::fleet() {
        for axis in Axis::ALL {
            let mut q = Quadrotor::new(spec.clone(), 3).unwrap();
            let r = smooth_step(1200, 0.01, 1.0, 0.25);
            let f = q
                .fly(&Reference3::single_axis(axis, r, 0.01, [0.0; 3]))
                .unwrap();
            let label = format!("{} {}", spec.name, axis.name());
            assert_step_tracked(&label, &f.output[axis.index()], 1000, 1.3);
            for other in Axis::ALL.into_iter().filter(|&o| o != axis) {
                let cross = f.output[other.index()]
                    .iter()
                    .map(|v| v.abs())
                    .fold(0.0, f64::max);
                assert!(
                    cross < 0.01,
                    "{} {} → {}: {cross}",
                    spec.name,
                    axis.name(),
                    other.name()
                );
            }
        }
    }
}

/// A literal 0.25 m step (25 m/s between two samples: outside the envelope, so flown unchecked),
/// at 1 s of 12 s: no divergence, bounded overshoot, settled within 1 cm after 10 s.
#[test]
fn every_robot_tracks_a_literal_step_flown_unchecked() {
    for spec in fleet::fleet() {
        for axis in Axis::ALL {
            let mut q = Quadrotor::new(spec.clone(), 4).unwrap();
            let r: Vec<f64> = (0..1200)
                .map(|k| if k < 100 { 0.0 } else { 0.25 })
                .collect();
            let reference = Reference3::single_axis(axis, r, 0.01, [0.0; 3]);
            assert!(q.check_reference(&reference).is_err());
            let f = q.fly_unchecked(&reference).unwrap();
            let label = format!("{} {}", spec.name, axis.name());
            assert_step_tracked(&label, &f.output[axis.index()], 1100, 1.5);
        }
    }
}

#[test]
fn every_robot_tracks_sinusoids_up_to_2_rad_s() {
    for spec in fleet::fleet() {
        for axis in Axis::ALL {
            for omega in [0.5, 1.0, 2.0] {
                let plan = experiment_policy().plan(omega, 0.25);
                let mut q = Quadrotor::new(spec.clone(), 5).unwrap();
                let f = q
                    .fly(&Reference3::single_axis(
                        axis,
                        plan.reference(),
                        0.01,
                        [0.0; 3],
                    ))
                    .unwrap();
                let s = fit_response(&plan, &f.output[axis.index()]).unwrap();
                let gain = s.response().norm();
                assert!(
                    (0.3..1.2).contains(&gain),
                    "{} {} ω = {omega}: |G| = {gain}",
                    spec.name,
                    axis.name()
                );
                assert!(
                    s.harmonic_ratio < 0.03,
                    "{}: {}",
                    spec.name,
                    s.harmonic_ratio
                );
                assert!(f.max_tilt_rad < 0.3 && f.saturated_fraction == 0.0);
            }
        }
    }
}

#[test]
fn envelope_refuses_with_the_limit_and_the_value() {
    let mut q = Quadrotor::new(fleet::target(), 0).unwrap();
    let mut step = vec![0.0; 300];
    step[100..].fill(0.25);
    let err = q
        .fly(&Reference3::single_axis(Axis::X, step, 0.01, [0.0; 3]))
        .unwrap_err();
    assert!(matches!(
        err,
        FlightError::Envelope {
            quantity: "velocity",
            axis: "x",
            ..
        }
    ));
    assert!(err.to_string().contains("25.0000 m/s"), "{err}");
    let far: Vec<f64> = (0..2000)
        .map(|k| 1.5 * (0.2 * k as f64 * 0.01).sin())
        .collect();
    let err = q
        .fly(&Reference3::single_axis(Axis::Y, far, 0.01, [0.0; 3]))
        .unwrap_err();
    assert!(err.to_string().contains("amplitude on y"), "{err}");
    let bad = Reference3::single_axis(Axis::Z, vec![0.0; 10], 0.003, [0.0; 3]);
    assert!(matches!(
        q.fly(&bad),
        Err(FlightError::InvalidReference { .. })
    ));
    assert_eq!(q.seconds_flown(), 0.0);
}

#[test]
fn divergence_is_an_error() {
    let mut spec = fleet::target();
    if let BaselineController::Flatness(g) = &mut spec.controller {
        g.k_r_xy = -g.k_r_xy;
    }
    let mut q = Quadrotor::new(spec, 0).unwrap();
    let r = Reference3::single_axis(Axis::X, smooth_step(500, 0.01, 0.5, 0.25), 0.01, [0.0; 3]);
    let err = q.fly(&r).unwrap_err();
    assert!(matches!(err, FlightError::Diverged { .. }), "{err}");
}

#[test]
fn same_seed_same_flight() {
    let plan = experiment_policy().plan(1.0, 0.25);
    let r = Reference3::single_axis(Axis::Y, plan.reference(), 0.01, [0.0; 3]);
    let fly = |seed| {
        Quadrotor::new(fleet::ardrone(), seed)
            .unwrap()
            .fly(&r)
            .unwrap()
    };
    assert_eq!(fly(7), fly(7));
    assert_ne!(fly(7).output, fly(8).output);
}
