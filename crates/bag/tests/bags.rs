//! Bags written with the `mcap` crate's `Writer` and the test-only CDR encoder.

mod common;

use common::*;
use mcap::{Compression, WriteOptions};
use shareguard_bag::{read_bag, read_topic, BagError, SUPPORTED_TYPES};

const AXES: [&str; 3] = ["x", "y", "z"];

fn assert_close(actual: f64, expected: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= 1e-12,
        "{what}: {actual} vs {expected}"
    );
}

/// Frame ids of every length modulo 8, so the fields after them land at every alignment.
const FRAMES: [&str; 8] = ["", "a", "ab", "abc", "abcd", "abcde", "abcdef", "abcdefg"];

#[test]
fn every_type_in_both_endiannesses_reads_back_exactly() {
    for kind in KINDS {
        for little_endian in [true, false] {
            let channels = [Channel::of("/robot", kind)];
            let positions: Vec<[f64; 3]> = (0..8)
                .map(|i| [1.0 + i as f64, -0.25 * i as f64, 1e-3 / (1.0 + i as f64)])
                .collect();
            let messages: Vec<Message> = (0..8)
                .map(|i| Message {
                    channel: 0,
                    log_time: log_time_after(i * 10_000_000 + 777),
                    payload: encode(
                        kind,
                        little_endian,
                        stamp_after(i * 10_000_000),
                        FRAMES[i as usize],
                        positions[i as usize],
                    ),
                })
                .collect();
            let bag = write_bag(plain(), &channels, &messages);
            let series = read_topic(&bag, "/robot").unwrap();
            assert_eq!(series.topic, "/robot");
            assert_eq!(series.message_type, kind.name());
            assert_eq!(series.position, positions, "{kind:?} le={little_endian}");
            for (i, &t) in series.time_s.iter().enumerate() {
                let expected = EPOCH_S as f64 + i as f64 * 0.01;
                assert!((t - expected).abs() < 1e-6, "{kind:?}: {t} vs {expected}");
            }
        }
    }
}

fn linear(t: f64) -> [f64; 3] {
    [2.0 + 3.0 * t, -1.0 + 0.5 * t, 0.25 - 2.0 * t]
}

fn reference_signal(t: f64) -> [f64; 3] {
    [t.sin(), (2.0 * t).cos(), 1.0 + 0.1 * t]
}

fn stamps(count: u64, step_ns: u64, offset_ns: u64) -> Vec<u64> {
    (0..count).map(|i| offset_ns + i * step_ns).collect()
}

#[test]
fn a_50_hz_linear_output_interpolates_exactly_onto_a_100_hz_reference() {
    let reference = stamps(101, 10_000_000, 0);
    let output = stamps(51, 20_000_000, 0);
    let bag = flight_bag(
        plain(),
        (Kind::PoseStamped, &reference, &reference_signal),
        (Kind::Odometry, &output, &linear),
    );
    let csv = read_bag(&bag, "/cf/setpoint", "/cf/pose", &AXES).unwrap();
    let (header, rows) = parse_csv(&csv);
    assert_eq!(header, ["t", "x_r", "x_a", "y_r", "y_a", "z_r", "z_a"]);
    assert_eq!(rows.len(), 101);
    for (i, row) in rows.iter().enumerate() {
        let t = i as f64 / 100.0;
        assert_eq!(row[0], (i as u64 * 10_000_000) as f64 / 1e9);
        let (r, a) = (reference_signal(t), linear(t));
        for axis in 0..3 {
            assert_eq!(row[1 + 2 * axis], r[axis], "reference row {i}");
            assert_close(row[2 + 2 * axis], a[axis], "output");
        }
    }
    assert!(csv.ends_with('\n'));
}

#[test]
fn reference_rows_outside_the_output_span_are_dropped_not_extrapolated() {
    let reference = stamps(101, 10_000_000, 0);
    // Output from 0.105 s to 0.905 s.
    let output = stamps(41, 20_000_000, 105_000_000);
    let bag = flight_bag(
        plain(),
        (Kind::PointStamped, &reference, &reference_signal),
        (Kind::PointStamped, &output, &linear),
    );
    let csv = read_bag(&bag, "/cf/setpoint", "/cf/pose", &["z", "x"]).unwrap();
    let (header, rows) = parse_csv(&csv);
    assert_eq!(header, ["t", "z_r", "z_a", "x_r", "x_a"]);
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    // t counts from the first reference message even though its row is dropped.
    assert_eq!(times.first(), Some(&0.11));
    assert_eq!(times.last(), Some(&0.9));
    assert_eq!(rows.len(), 80);
    for row in &rows {
        let a = linear(row[0]);
        assert_close(row[2], a[2], "z_a");
        assert_close(row[4], a[0], "x_a");
    }
}

#[test]
fn compressed_and_chunked_bags_read_the_same_as_unchunked_ones() {
    let reference = stamps(200, 10_000_000, 0);
    let output = stamps(70, 30_000_000, 5_000_000);
    let write = |options: WriteOptions| {
        flight_bag(
            options,
            (Kind::TransformStamped, &reference, &reference_signal),
            (Kind::PoseStamped, &output, &linear),
        )
    };
    let unchunked = write(plain().use_chunks(false));
    let expected = read_bag(&unchunked, "/cf/setpoint", "/cf/pose", &AXES).unwrap();
    for compression in [None, Some(Compression::Zstd), Some(Compression::Lz4)] {
        let bag = write(
            WriteOptions::new()
                .compression(compression)
                .chunk_size(Some(2048)),
        );
        assert_ne!(bag, unchunked);
        assert_eq!(
            read_bag(&bag, "/cf/setpoint", "/cf/pose", &AXES).unwrap(),
            expected,
            "{compression:?}"
        );
    }
}

#[test]
fn an_out_of_order_bag_is_sorted_by_stamp() {
    let order = [3u64, 0, 4, 1, 2];
    let channels = [Channel::of("/cf/pose", Kind::PointStamped)];
    let messages: Vec<Message> = order
        .iter()
        .map(|&i| Message {
            channel: 0,
            log_time: log_time_after(1_000),
            payload: encode(
                Kind::PointStamped,
                true,
                stamp_after(i * 1_000_000),
                "w",
                [i as f64, 0.0, 0.0],
            ),
        })
        .collect();
    let bag = write_bag(plain(), &channels, &messages);
    let series = read_topic(&bag, "/cf/pose").unwrap();
    let xs: Vec<f64> = series.position.iter().map(|p| p[0]).collect();
    assert_eq!(xs, [0.0, 1.0, 2.0, 3.0, 4.0]);
    assert!(series.time_s.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn a_zero_header_stamp_falls_back_to_the_log_time() {
    let reference = stamps(11, 10_000_000, 0);
    let channels = [
        Channel::of("/cf/setpoint", Kind::PoseStamped),
        Channel::of("/cf/pose", Kind::TransformStamped),
    ];
    let mut messages = Vec::new();
    for &ns in &reference {
        let t = ns as f64 / 1e9;
        messages.push(Message {
            channel: 0,
            log_time: log_time_after(ns + 3_000_000),
            payload: encode(
                Kind::PoseStamped,
                true,
                stamp_after(ns),
                "w",
                reference_signal(t),
            ),
        });
        // Not stamped: the log time is the only time.
        messages.push(Message {
            channel: 1,
            log_time: log_time_after(ns),
            payload: encode(Kind::TransformStamped, false, (0, 0), "w", linear(t)),
        });
    }
    let bag = write_bag(plain(), &channels, &messages);
    let output = read_topic(&bag, "/cf/pose").unwrap();
    assert_eq!(
        output.time_s,
        reference
            .iter()
            .map(|&ns| log_time_after(ns) as f64 / 1e9)
            .collect::<Vec<_>>()
    );
    // The stamped reference keeps its stamps, not its log times 3 ms later.
    let reference_series = read_topic(&bag, "/cf/setpoint").unwrap();
    assert_eq!(reference_series.time_s, output.time_s);
    let (_, rows) = parse_csv(&read_bag(&bag, "/cf/setpoint", "/cf/pose", &AXES).unwrap());
    assert_eq!(rows.len(), 11);
    for row in rows {
        assert_eq!(row[2], linear(row[0])[0]);
    }
}

// Errors.

fn error_text(result: Result<impl std::fmt::Debug, BagError>) -> (BagError, String) {
    let error = result.unwrap_err();
    let text = error.to_string();
    assert!(!text.contains('\n'), "one line: {text}");
    (error, text)
}

fn small_flight() -> Vec<u8> {
    let reference = stamps(10, 10_000_000, 0);
    flight_bag(
        plain(),
        (Kind::PoseStamped, &reference, &reference_signal),
        (Kind::PoseStamped, &reference, &linear),
    )
}

#[test]
fn a_missing_topic_lists_the_topics_with_their_types() {
    let bag = small_flight();
    let (error, text) = error_text(read_bag(&bag, "/cf/setpoint", "/cf/odom", &AXES));
    assert!(matches!(error, BagError::TopicMissing { .. }), "{error:?}");
    assert!(text.contains("/cf/odom"), "{text}");
    assert!(
        text.contains("/cf/pose (geometry_msgs/msg/PoseStamped, 10 messages)"),
        "{text}"
    );
    assert!(
        text.contains("/cf/setpoint (geometry_msgs/msg/PoseStamped, 10 messages)"),
        "{text}"
    );
}

#[test]
fn a_long_topic_list_is_cut() {
    let names: Vec<String> = (0..30).map(|i| format!("/topic{i:02}")).collect();
    let channels: Vec<Channel> = names
        .iter()
        .map(|n| Channel::of(n, Kind::PointStamped))
        .collect();
    let bag = write_bag(plain(), &channels, &[]);
    let (_, text) = error_text(read_topic(&bag, "/nope"));
    assert!(text.contains("/topic19 ("), "{text}");
    assert!(!text.contains("/topic20 ("), "{text}");
    assert!(text.contains("and 10 more"), "{text}");
}

#[test]
fn an_unsupported_type_is_named_with_the_supported_ones() {
    let channels = [Channel {
        topic: "/imu",
        message_type: "sensor_msgs/msg/Imu",
        definition: "std_msgs/Header header\n",
        message_encoding: "cdr",
    }];
    let messages = [Message {
        channel: 0,
        log_time: 5,
        payload: encode(Kind::PointStamped, true, (1, 0), "", [0.0; 3]),
    }];
    let bag = write_bag(plain(), &channels, &messages);
    let (error, text) = error_text(read_topic(&bag, "/imu"));
    assert!(
        matches!(error, BagError::UnsupportedType { .. }),
        "{error:?}"
    );
    assert!(
        text.contains("/imu") && text.contains("sensor_msgs/msg/Imu"),
        "{text}"
    );
    for supported in SUPPORTED_TYPES {
        assert!(text.contains(supported), "{text}");
    }
    // Also with no messages: the type is the problem, not the emptiness.
    let bag = write_bag(plain(), &channels, &[]);
    let (error, _) = error_text(read_topic(&bag, "/imu"));
    assert!(
        matches!(error, BagError::UnsupportedType { .. }),
        "{error:?}"
    );
}

#[test]
fn a_message_encoding_other_than_cdr_is_refused() {
    let channels = [Channel {
        message_encoding: "json",
        ..Channel::of("/cf/pose", Kind::PoseStamped)
    }];
    let messages = [Message {
        channel: 0,
        log_time: 5,
        payload: b"{}".to_vec(),
    }];
    let bag = write_bag(plain(), &channels, &messages);
    let (error, text) = error_text(read_topic(&bag, "/cf/pose"));
    assert!(matches!(error, BagError::WrongEncoding { .. }), "{error:?}");
    assert!(text.contains("/cf/pose") && text.contains("json"), "{text}");
}

#[test]
fn a_truncated_message_names_the_topic_and_its_index() {
    for kind in KINDS {
        let channels = [Channel::of("/cf/pose", kind)];
        let full = encode(kind, true, (5, 0), "world", [1.0, 2.0, 3.0]);
        // Every cut of the payload short of padding is refused.
        for cut in 0..full.len() - 7 {
            let messages: Vec<Message> = (0..3)
                .map(|i| Message {
                    channel: 0,
                    log_time: 1,
                    payload: if i == 2 {
                        full[..cut].to_vec()
                    } else {
                        encode(kind, true, (i + 1, 0), "world", [1.0, 2.0, 3.0])
                    },
                })
                .collect();
            let bag = write_bag(plain(), &channels, &messages);
            let (error, text) = error_text(read_topic(&bag, "/cf/pose"));
            assert!(
                matches!(error, BagError::BadMessage { index: 2, .. }),
                "{kind:?} cut {cut}: {error:?}"
            );
            assert!(
                text.contains("/cf/pose") && text.contains("message 2"),
                "{text}"
            );
        }
    }
}

#[test]
fn a_payload_of_another_type_is_refused() {
    // An Odometry payload on a PointStamped channel: far too long.
    let channels = [Channel::of("/cf/pose", Kind::PointStamped)];
    let messages = [Message {
        channel: 0,
        log_time: 1,
        payload: encode(Kind::Odometry, true, (5, 0), "world", [1.0, 2.0, 3.0]),
    }];
    let bag = write_bag(plain(), &channels, &messages);
    let (error, _) = error_text(read_topic(&bag, "/cf/pose"));
    assert!(
        matches!(error, BagError::BadMessage { index: 0, .. }),
        "{error:?}"
    );
}

#[test]
fn a_string_length_beyond_the_payload_is_refused() {
    let channels = [Channel::of("/cf/pose", Kind::PointStamped)];
    let mut cdr = Cdr::new(true);
    cdr.i32(1).u32(0).u32(u32::MAX).f64s(&[1.0, 2.0, 3.0]);
    let messages = [Message {
        channel: 0,
        log_time: 1,
        payload: cdr.finish(),
    }];
    let bag = write_bag(plain(), &channels, &messages);
    let (error, text) = error_text(read_topic(&bag, "/cf/pose"));
    assert!(matches!(error, BagError::BadMessage { .. }), "{error:?}");
    assert!(text.contains("claims 4294967295 bytes"), "{text}");
}

#[test]
fn other_encapsulations_are_refused() {
    let channels = [Channel::of("/cf/pose", Kind::PointStamped)];
    let mut payload = encode(Kind::PointStamped, true, (5, 0), "w", [1.0, 2.0, 3.0]);
    payload[1] = 0x03; // PL_CDR_LE
    let messages = [Message {
        channel: 0,
        log_time: 1,
        payload,
    }];
    let bag = write_bag(plain(), &channels, &messages);
    let (_, text) = error_text(read_topic(&bag, "/cf/pose"));
    assert!(text.contains("encapsulation 0x00 0x03"), "{text}");
}

#[test]
fn bytes_that_are_not_mcap_say_what_they_look_like() {
    let cases: [(&[u8], &str); 5] = [
        (b"", "an empty file"),
        (b"SQLite format 3\0rest", "SQLite (.db3)"),
        (
            b"rosbag2_bagfile_information:\n  version: 5\n",
            "metadata.yaml",
        ),
        (b"t,x_r,x_a\n0,1,2\n", "text starting \"t,x_r,x_a 0,1,2 \""),
        (
            &[0xde, 0xad, 0xbe, 0xef],
            "binary data starting de ad be ef (4 bytes)",
        ),
    ];
    for (bytes, expected) in cases {
        let (error, text) = error_text(read_bag(bytes, "/cf/setpoint", "/cf/pose", &AXES));
        assert!(matches!(error, BagError::NotMcap { .. }), "{error:?}");
        assert!(text.contains(expected), "{text}");
        assert!(text.contains("/cf/setpoint"), "{text}");
    }
}

#[test]
fn a_truncated_file_is_damaged() {
    let bag = small_flight();
    for cut in [bag.len() - 1, bag.len() / 2, 9] {
        let (error, text) = error_text(read_topic(&bag[..cut], "/cf/pose"));
        assert!(
            matches!(error, BagError::Damaged { .. }),
            "cut {cut}: {error:?}"
        );
        assert!(text.contains("/cf/pose"), "{text}");
    }
}

#[test]
fn a_single_reference_message_is_too_few() {
    let reference = [0u64];
    let output = stamps(10, 10_000_000, 0);
    let bag = flight_bag(
        plain(),
        (Kind::PoseStamped, &reference, &reference_signal),
        (Kind::PoseStamped, &output, &linear),
    );
    let (error, text) = error_text(read_bag(&bag, "/cf/setpoint", "/cf/pose", &AXES));
    assert_eq!(
        error,
        BagError::TooFewReference {
            topic: "/cf/setpoint".into(),
            count: 1
        }
    );
    assert!(text.contains("at least 2"), "{text}");
}

#[test]
fn a_topic_without_messages_is_empty() {
    let channels = [
        Channel::of("/cf/setpoint", Kind::PoseStamped),
        Channel::of("/cf/pose", Kind::PoseStamped),
    ];
    let messages: Vec<Message> = (0..5)
        .map(|i| Message {
            channel: 0,
            log_time: 1,
            payload: encode(Kind::PoseStamped, true, (i + 1, 0), "w", [0.0; 3]),
        })
        .collect();
    let bag = write_bag(plain(), &channels, &messages);
    let (error, _) = error_text(read_bag(&bag, "/cf/setpoint", "/cf/pose", &AXES));
    assert_eq!(
        error,
        BagError::EmptyTopic {
            topic: "/cf/pose".into()
        }
    );
}

#[test]
fn two_messages_with_the_same_time_are_refused() {
    let channels = [Channel::of("/cf/pose", Kind::PointStamped)];
    let messages: Vec<Message> = [1, 2, 3, 2]
        .iter()
        .map(|&s| Message {
            channel: 0,
            log_time: 1,
            payload: encode(Kind::PointStamped, true, (s, 0), "w", [0.0; 3]),
        })
        .collect();
    let bag = write_bag(plain(), &channels, &messages);
    let (error, _) = error_text(read_topic(&bag, "/cf/pose"));
    assert_eq!(
        error,
        BagError::DuplicateTime {
            topic: "/cf/pose".into(),
            first: 1,
            second: 3,
            time_s: 2.0
        }
    );
}

#[test]
fn a_non_finite_position_is_refused() {
    let channels = [Channel::of("/cf/pose", Kind::PoseStamped)];
    let messages: Vec<Message> = [1.0, f64::NAN, f64::INFINITY]
        .iter()
        .enumerate()
        .map(|(i, &y)| Message {
            channel: 0,
            log_time: 1,
            payload: encode(
                Kind::PoseStamped,
                true,
                (i as i32 + 1, 0),
                "w",
                [0.0, y, 0.0],
            ),
        })
        .collect();
    let bag = write_bag(plain(), &channels, &messages);
    let (error, _) = error_text(read_topic(&bag, "/cf/pose"));
    assert_eq!(
        error,
        BagError::NonFinite {
            topic: "/cf/pose".into(),
            index: 1,
            axis: "y"
        }
    );
}

#[test]
fn disjoint_topics_have_no_rows() {
    let reference = stamps(10, 10_000_000, 0);
    let output = stamps(10, 10_000_000, 1_000_000_000);
    let bag = flight_bag(
        plain(),
        (Kind::PoseStamped, &reference, &reference_signal),
        (Kind::PoseStamped, &output, &linear),
    );
    let (error, _) = error_text(read_bag(&bag, "/cf/setpoint", "/cf/pose", &AXES));
    assert!(matches!(error, BagError::NoOverlap { .. }), "{error:?}");
}

#[test]
fn two_types_on_one_topic_are_refused() {
    let channels = [
        Channel::of("/cf/pose", Kind::PoseStamped),
        Channel::of("/cf/pose", Kind::PointStamped),
    ];
    let messages: Vec<Message> = [Kind::PoseStamped, Kind::PointStamped]
        .iter()
        .enumerate()
        .map(|(channel, &kind)| Message {
            channel,
            log_time: 1,
            payload: encode(kind, true, (channel as i32 + 1, 0), "w", [0.0; 3]),
        })
        .collect();
    let bag = write_bag(plain(), &channels, &messages);
    let (error, _) = error_text(read_topic(&bag, "/cf/pose"));
    assert!(matches!(error, BagError::MixedTypes { .. }), "{error:?}");
}

#[test]
fn unknown_repeated_or_no_axes_are_refused() {
    let bag = small_flight();
    for axes in [&["w"][..], &["x", "x"], &[]] {
        let (error, _) = error_text(read_bag(&bag, "/cf/setpoint", "/cf/pose", axes));
        assert!(
            matches!(error, BagError::BadAxes { .. }),
            "{axes:?}: {error:?}"
        );
    }
}

/// The first chunk of a bag: the offset of its records and their length.
fn first_chunk_records(bag: &[u8]) -> (usize, usize) {
    let mut at = 8;
    loop {
        let opcode = bag[at];
        let length = u64::from_le_bytes(bag[at + 1..at + 9].try_into().unwrap()) as usize;
        if opcode == 0x06 {
            let body = at + 9;
            let compression_length =
                u32::from_le_bytes(bag[body + 28..body + 32].try_into().unwrap()) as usize;
            let records_length_at = body + 32 + compression_length;
            let records_length = u64::from_le_bytes(
                bag[records_length_at..records_length_at + 8]
                    .try_into()
                    .unwrap(),
            ) as usize;
            return (records_length_at + 8, records_length);
        }
        at += 9 + length;
    }
}

#[test]
fn an_uncompressed_chunk_whose_record_overruns_it_is_damaged() {
    // The mcap crate's reader alone subtracts with overflow here (a panic in debug builds).
    let mut bag = small_flight();
    let (records, records_length) = first_chunk_records(&bag);
    bag[records + 1..records + 9].copy_from_slice(&(records_length as u64).to_le_bytes());
    let (error, text) = error_text(read_topic(&bag, "/cf/pose"));
    assert!(matches!(error, BagError::Damaged { .. }), "{error:?}");
    assert!(text.contains("/cf/pose"), "{text}");
}
