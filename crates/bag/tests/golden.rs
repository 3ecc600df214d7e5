//! Bags written by an independent writer, Python's `mcap_ros2.writer.Writer` (which CDR-encodes
//! from the .msg definitions itself): see `fixtures/make_bags.py`, which wrote the bags and the
//! CSV `read_bag` must return beside each.

mod common;

use std::f64::consts::PI;

use common::parse_csv;
use shareguard_bag::{read_bag, read_topic};

/// `reference()` of make_bags.py.
fn reference(t: f64) -> [f64; 3] {
    [
        0.5 * (2.0 * PI * 1.0 * t).sin(),
        0.3 * (2.0 * PI * 0.5 * t).cos(),
        1.0 + 0.1 * (2.0 * PI * 2.0 * t).sin(),
    ]
}

/// `output()` of make_bags.py.
fn output(t: f64) -> [f64; 3] {
    [
        0.45 * (2.0 * PI * 1.0 * t - 0.3).sin(),
        0.28 * (2.0 * PI * 0.5 * t - 0.2).cos(),
        1.0 + 0.08 * (2.0 * PI * 2.0 * t - 0.6).sin(),
    ]
}

const BASE_S: f64 = 1_765_000_000.0;

fn check(bag: &[u8], expected_csv: &str, output_step_s: f64, first_output_s: f64) {
    let csv = read_bag(bag, "/cf/setpoint", "/cf/pose", &["x", "y", "z"]).unwrap();
    let (header, rows) = parse_csv(&csv);
    let (expected_header, expected_rows) = parse_csv(expected_csv);
    assert_eq!(header, expected_header);
    assert_eq!(rows.len(), expected_rows.len());
    // Reference rows before the first output message are dropped.
    let dropped = (first_output_s * 100.0).ceil() as usize;
    assert_eq!(rows.len(), 200 - dropped);
    for (i, (row, expected)) in rows.iter().zip(&expected_rows).enumerate() {
        for (column, (a, b)) in row.iter().zip(expected).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12,
                "row {i} column {column}: {a} vs {b}"
            );
        }
        let t = row[0];
        assert_eq!(
            t,
            ((i + dropped) as u64 * 10_000_000) as f64 / 1e9,
            "row {i}"
        );
        let (r, a) = (reference(t), output(t));
        // Linear interpolation of a sinusoid: within h²/8 of its largest second derivative.
        let tolerance = [0.45, 0.28 * 0.25, 0.08 * 4.0]
            .map(|s| s * (2.0 * PI).powi(2) * output_step_s.powi(2) / 8.0 + 1e-12);
        for axis in 0..3 {
            assert!((row[1 + 2 * axis] - r[axis]).abs() <= 1e-12, "row {i}");
            assert!(
                (row[2 + 2 * axis] - a[axis]).abs() <= tolerance[axis],
                "row {i} axis {axis}: {} vs {}",
                row[2 + 2 * axis],
                a[axis]
            );
        }
    }
}

#[test]
fn pose_stamped_reference_and_odometry_output_in_zstd_chunks() {
    let bag = include_bytes!("fixtures/pose_odometry.mcap");
    check(
        bag,
        include_str!("fixtures/pose_odometry.csv"),
        1.0 / 30.0,
        0.013,
    );
    let setpoint = read_topic(bag, "/cf/setpoint").unwrap();
    assert_eq!(setpoint.message_type, "geometry_msgs/msg/PoseStamped");
    let pose = read_topic(bag, "/cf/pose").unwrap();
    assert_eq!(pose.message_type, "nav_msgs/msg/Odometry");
    assert_eq!(pose.time_s.len(), 64);
    // Stamped: the header stamps, not the log times 1.5 ms later.
    assert!((pose.time_s[0] - (BASE_S + 0.013)).abs() < 1e-6);
    let expected = output(0.013);
    for (got, want) in pose.position[0].iter().zip(expected) {
        assert!((got - want).abs() <= 1e-12, "{got} vs {want}");
    }
}

#[test]
fn point_stamped_reference_and_unstamped_transform_output_in_lz4_chunks() {
    let bag = include_bytes!("fixtures/point_transform.mcap");
    check(
        bag,
        include_str!("fixtures/point_transform.csv"),
        0.025,
        0.007,
    );
    let pose = read_topic(bag, "/cf/pose").unwrap();
    assert_eq!(pose.message_type, "geometry_msgs/msg/TransformStamped");
    // Header stamps of zero: the log times.
    for (i, t) in pose.time_s.iter().enumerate() {
        let expected = BASE_S + 0.007 + 0.025 * i as f64;
        assert!((t - expected).abs() < 1e-6, "{i}: {t} vs {expected}");
    }
}
