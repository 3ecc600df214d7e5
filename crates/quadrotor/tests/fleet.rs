//! The fleet: the paper's ratios, the simulators' differences, and the measured behaviour
//! (linearity, bandwidths, band suprema of |E_{t,s}|) on a coarse frequency grid.

use shareguard::robot::Robot;
use shareguard_quadrotor::fleet::{self, RobotSpec};
use shareguard_quadrotor::identification::{
    band_supremum, fit_axis_model, frequencies, measure_fleet, AxisModel, AxisResponse,
};
use shareguard_quadrotor::{Axis, AxisRobot};

#[test]
fn paper_ratios_hold() {
    let f = fleet::fleet();
    let names: Vec<&str> = f.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, fleet::ROBOT_NAMES);
    let t = &f[0].airframe;
    assert!((t.body.mass_kg - 0.036).abs() < 1e-15);
    for (spec, mass, size) in [
        (&f[1], 0.86, 1.0),
        (&f[2], 1.0, 1.0),
        (&f[3], 13.7, 3.9),
        (&f[4], 13.7, 3.9),
        (&f[5], 14.5, 3.1),
    ] {
        let a = &spec.airframe;
        assert!(
            (a.body.mass_kg / t.body.mass_kg - mass).abs() < 1e-12,
            "{}",
            spec.name
        );
        assert!((a.motors.arm_length_m / t.motors.arm_length_m - size).abs() < 1e-12);
    }
}

#[test]
fn simulators_differ_only_by_drag_and_delays() {
    let f = fleet::fleet();
    for (real, sim) in [(&f[0], &f[2]), (&f[3], &f[4])] {
        let mut restored: RobotSpec = sim.clone();
        restored.name = real.name.clone();
        restored.description = real.description.clone();
        restored.airframe.body.drag_n_s_per_m = real.airframe.body.drag_n_s_per_m;
        restored.delays = real.delays.clone();
        assert_eq!(&restored, real);
        assert_eq!(sim.airframe.body.drag_n_s_per_m, [0.0; 3]);
        assert_eq!((sim.delays.command_s, sim.delays.measurement_s), (0.0, 0.0));
        assert!(real.airframe.body.drag_n_s_per_m[0] > 0.0 && real.delays.command_s > 0.0);
    }
    assert!(f[..3].iter().all(RobotSpec::is_crazyflie_class));
    assert!(!f[3..].iter().any(RobotSpec::is_crazyflie_class));
}

#[test]
fn axis_robot_flies_one_axis_and_counts_seconds() {
    let mut r = AxisRobot::new(fleet::target(), Axis::Z, 1).unwrap();
    assert_eq!(r.name(), "t/z");
    let reference: Vec<f64> = (0..1000).map(|k| 0.25 * (k as f64 * 0.01).sin()).collect();
    let y = r.run(&reference, 0.01).unwrap();
    assert_eq!(y.len(), reference.len());
    assert!((r.seconds_flown() - 10.0).abs() < 1e-9);
    let ramp: Vec<f64> = (0..10).map(|k| k as f64).collect();
    let err = r.run(&ramp, 0.01).unwrap_err();
    assert!(err.to_string().contains("t/z"), "{err}");
}

fn measured() -> (Vec<AxisResponse>, Vec<AxisModel>) {
    let responses = measure_fleet(
        &fleet::fleet(),
        &frequencies(0.05, 5.0, 12),
        0.25,
        11,
        &|| {},
    );
    let models = responses
        .iter()
        .map(|r| fit_axis_model(&r.samples().cloned().collect::<Vec<_>>()).unwrap())
        .collect();
    (responses, models)
}

#[test]
fn fleet_is_linear_crazyflies_faster_and_table_one_ordering() {
    let (responses, models) = measured();
    for (r, m) in responses.iter().zip(&models) {
        let h = r.max_harmonic_ratio(0.05, 2.0);
        assert!(
            h < 0.03,
            "{} {}: harmonic ratio {h}",
            r.robot,
            r.axis.name()
        );
        assert!(
            m.max_relative_error < 0.05,
            "{} {}: fit {}",
            r.robot,
            r.axis.name(),
            m.max_relative_error
        );
    }
    let bandwidth = |robot: usize, axis: usize| models[robot * 3 + axis].bandwidth_rad_s.unwrap();
    for cf in 0..3 {
        for parrot in 3..6 {
            for axis in 0..2 {
                assert!(bandwidth(cf, axis) > 2.0 * bandwidth(parrot, axis));
            }
        }
    }
    for axis in 0..3 {
        let sup = |s: usize| {
            band_supremum(
                (&responses[axis], &models[axis]),
                (&responses[s * 3 + axis], &models[s * 3 + axis]),
                0.05,
                2.0,
            )
            .unwrap()
        };
        let close = sup(1).fitted.max(sup(2).fitted);
        let far = (3..6).map(|s| sup(s).fitted).fold(f64::INFINITY, f64::min);
        assert!(close < 0.15, "axis {axis}: {close}");
        if axis < 2 {
            assert!(
                far > 1.0 && far > 10.0 * close,
                "axis {axis}: {far} vs {close}"
            );
        } else {
            assert!(far > 3.0 * close, "z: {far} vs {close}");
        }
        for s in 1..6 {
            let e = sup(s);
            assert!(
                (e.fitted - e.measured).abs() < 0.1 + 0.3 * e.fitted,
                "{e:?}"
            );
        }
    }
}
