//! ROS 2 bags end to end: a three-axis study of t against s1 whose flights are ingested as MCAP
//! bags (written by the `mcap` crate's writer, PoseStamped setpoints and Odometry poses, CDR,
//! zstd chunks) reaches the same estimates as the same study ingesting the same flights as CSV.

#[path = "../../bag/tests/common/mod.rs"]
mod bag_writer;
mod common;

use bag_writer::{encode, log_time_after, stamp_after, write_bag, Channel, Kind, Message};
use common::{json_of, shareguard};
use serde_json::Value;

/// A three-axis study of t against s1: (directory, study file).
fn new_study(name: &str) -> (common::TempDir, String) {
    let (dir, db) = common::new_study(name, &common::multisine_config(&["s1"]));
    (dir, db.display().to_string())
}

/// The bag of a `fly` log: its `{axis}_r` as PoseStamped on `/cf/setpoint`, its `{axis}_a` as
/// Odometry on `/cf/odom`, both stamped at the log's times after an epoch.
fn bag_of(log: &str) -> Vec<u8> {
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (reference, output): (Vec<usize>, Vec<usize>) = (
        ["x_r", "y_r", "z_r"].map(column).to_vec(),
        ["x_a", "y_a", "z_a"].map(column).to_vec(),
    );
    let channels = [
        Channel::of("/cf/setpoint", Kind::PoseStamped),
        Channel::of("/cf/odom", Kind::Odometry),
    ];
    let mut messages = Vec::new();
    for row in lines {
        let values: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        let ns = (values[0] * 1e9).round() as u64;
        for (channel, (kind, columns)) in
            [(Kind::PoseStamped, &reference), (Kind::Odometry, &output)]
                .into_iter()
                .enumerate()
        {
            let position = [values[columns[0]], values[columns[1]], values[columns[2]]];
            messages.push(Message {
                channel,
                log_time: log_time_after(ns),
                payload: encode(kind, true, stamp_after(ns), "world", position),
            });
        }
    }
    write_bag(mcap::WriteOptions::new(), &channels, &messages)
}

#[test]
fn a_study_ingesting_ros2_bags_reaches_the_estimates_of_its_csv_logs() {
    let ((dir, csv_db), (_bag_dir, bag_db)) =
        (new_study("study-mcap-csv"), new_study("study-mcap-bag"));
    let mut flights = 0;
    loop {
        let next = json_of(shareguard().args(["study", "next", &csv_db, "--json"]));
        let bag_next = json_of(shareguard().args(["study", "next", &bag_db, "--json"]));
        let (experiments, bag_experiments) = (
            next["experiments"].as_array().unwrap().clone(),
            bag_next["experiments"].as_array().unwrap().clone(),
        );
        assert_eq!(experiments.len(), bag_experiments.len());
        if experiments.is_empty() {
            break;
        }
        for (e, b) in experiments.iter().zip(&bag_experiments) {
            assert_eq!(e["trajectory"], b["trajectory"]);
            let robot = e["robot"].as_str().unwrap();
            let log = dir.join(format!("{robot}-{flights}.csv"));
            common::fly_flight(e, 17 + flights as u64, &log);
            let text = std::fs::read_to_string(&log).unwrap();
            let bag = dir.join(format!("{robot}-{flights}.mcap"));
            std::fs::write(&bag, bag_of(&text)).unwrap();
            let plan = |x: &Value| x["plan_id"].as_str().unwrap().to_string();
            let csv = json_of(
                shareguard()
                    .args(["study", "ingest", &csv_db, "--robot", robot])
                    .args(["--plan", &plan(e), log.to_str().unwrap(), "--json"]),
            );
            let from_bag = json_of(
                shareguard()
                    .args([
                        "study",
                        "ingest",
                        &bag_db,
                        "--robot",
                        robot,
                        "--plan",
                        &plan(b),
                    ])
                    .arg(&bag)
                    .args([
                        "--reference-topic",
                        "/cf/setpoint",
                        "--output-topic",
                        "/cf/odom",
                        "--json",
                    ]),
            );
            assert_eq!(from_bag["stored"], true);
            assert_eq!(
                csv["axes"], from_bag["axes"],
                "the bag's lines are the CSV's"
            );
        }
        flights += 1;
        assert!(flights <= 10);
    }
    let csv = json_of(shareguard().args(["study", "status", &csv_db, "--json"]));
    let bag = json_of(shareguard().args(["study", "status", &bag_db, "--json"]));
    assert_eq!(csv["axes"], bag["axes"]);
    for axis in bag["axes"].as_array().unwrap() {
        assert_eq!(axis["finished"], true);
    }
    // A bag without the topics named lists the ones it has; one without topics named is refused.
    let bag_file = dir.join("t-0.mcap");
    common::refused(
        shareguard()
            .args(["study", "ingest", &bag_db, "--robot", "t", "--plan", "x"])
            .arg(&bag_file)
            .args(["--reference-topic", "/nope", "--output-topic", "/cf/odom"]),
        &["/cf/setpoint", "/nope"],
    );
    common::refused(
        shareguard()
            .args(["study", "ingest", &bag_db, "--robot", "t", "--plan", "x"])
            .arg(&bag_file),
        &["--reference-topic"],
    );
}
