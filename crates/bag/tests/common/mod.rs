//! Test-only writers: a small CDR encoder for the four message types and bags written with the
//! `mcap` crate's own `Writer` (schema encoding `ros2msg`, message encoding `cdr`).

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Cursor;

use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};

/// The message types the reader supports, as the test writes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    PoseStamped,
    PointStamped,
    TransformStamped,
    Odometry,
}

pub const KINDS: [Kind; 4] = [
    Kind::PoseStamped,
    Kind::PointStamped,
    Kind::TransformStamped,
    Kind::Odometry,
];

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::PoseStamped => "geometry_msgs/msg/PoseStamped",
            Kind::PointStamped => "geometry_msgs/msg/PointStamped",
            Kind::TransformStamped => "geometry_msgs/msg/TransformStamped",
            Kind::Odometry => "nav_msgs/msg/Odometry",
        }
    }

    /// The top-level .msg definition (the dependencies are not needed by the reader).
    pub fn definition(self) -> &'static str {
        match self {
            Kind::PoseStamped => "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
            Kind::PointStamped => "std_msgs/Header header\ngeometry_msgs/Point point\n",
            Kind::TransformStamped => {
                "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"
            }
            Kind::Odometry => {
                "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n"
            }
        }
    }
}

/// A CDR stream: the 4-byte encapsulation header, then the body (alignment counted from it).
pub struct Cdr {
    bytes: Vec<u8>,
    little_endian: bool,
}

impl Cdr {
    pub fn new(little_endian: bool) -> Self {
        Self {
            bytes: vec![0x00, u8::from(little_endian), 0x00, 0x00],
            little_endian,
        }
    }

    fn align(&mut self, size: usize) {
        while (self.bytes.len() - 4) % size != 0 {
            self.bytes.push(0);
        }
    }

    pub fn u32(&mut self, value: u32) -> &mut Self {
        self.align(4);
        let b = if self.little_endian {
            value.to_le_bytes()
        } else {
            value.to_be_bytes()
        };
        self.bytes.extend_from_slice(&b);
        self
    }

    pub fn i32(&mut self, value: i32) -> &mut Self {
        self.u32(value as u32)
    }

    pub fn f64(&mut self, value: f64) -> &mut Self {
        self.align(8);
        let b = if self.little_endian {
            value.to_le_bytes()
        } else {
            value.to_be_bytes()
        };
        self.bytes.extend_from_slice(&b);
        self
    }

    pub fn f64s(&mut self, values: &[f64]) -> &mut Self {
        for &v in values {
            self.f64(v);
        }
        self
    }

    pub fn string(&mut self, text: &str) -> &mut Self {
        self.u32(text.len() as u32 + 1);
        self.bytes.extend_from_slice(text.as_bytes());
        self.bytes.push(0);
        self
    }

    pub fn finish(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.bytes)
    }
}

/// One message of `kind`: stamp `(sec, nanosec)`, frame ids `frame`, position `p`; the other
/// fields hold distinct nonzero values so that a reader taking the wrong field would notice.
pub fn encode(
    kind: Kind,
    little_endian: bool,
    stamp: (i32, u32),
    frame: &str,
    p: [f64; 3],
) -> Vec<u8> {
    let mut c = Cdr::new(little_endian);
    c.i32(stamp.0).u32(stamp.1).string(frame);
    match kind {
        Kind::PoseStamped => {
            c.f64s(&p).f64s(&[0.1, 0.2, 0.3, 0.9]);
        }
        Kind::PointStamped => {
            c.f64s(&p);
        }
        Kind::TransformStamped => {
            c.string(&format!("{frame}_child"))
                .f64s(&p)
                .f64s(&[0.1, 0.2, 0.3, 0.9]);
        }
        Kind::Odometry => {
            let covariance: Vec<f64> = (0..36).map(|i| 100.0 + i as f64).collect();
            c.string(&format!("{frame}/base"))
                .f64s(&p)
                .f64s(&[0.1, 0.2, 0.3, 0.9])
                .f64s(&covariance)
                .f64s(&[7.0, 8.0, 9.0, 10.0, 11.0, 12.0])
                .f64s(&covariance);
        }
    }
    c.finish()
}

/// A channel of a test bag.
pub struct Channel<'a> {
    pub topic: &'a str,
    pub message_type: &'a str,
    pub definition: &'a str,
    pub message_encoding: &'a str,
}

impl<'a> Channel<'a> {
    pub fn of(topic: &'a str, kind: Kind) -> Self {
        Self {
            topic,
            message_type: kind.name(),
            definition: kind.definition(),
            message_encoding: "cdr",
        }
    }
}

/// A message of a test bag: the channel's index in the list, the log time (ns) and the payload.
pub struct Message {
    pub channel: usize,
    pub log_time: u64,
    pub payload: Vec<u8>,
}

/// A bag written by the `mcap` crate's `Writer` with `options`, messages in the order given.
pub fn write_bag(options: WriteOptions, channels: &[Channel], messages: &[Message]) -> Vec<u8> {
    let mut writer = Writer::with_options(Cursor::new(Vec::new()), options).unwrap();
    let mut ids = Vec::new();
    for channel in channels {
        let schema = writer
            .add_schema(
                channel.message_type,
                "ros2msg",
                channel.definition.as_bytes(),
            )
            .unwrap();
        let id = writer
            .add_channel(
                schema,
                channel.topic,
                channel.message_encoding,
                &BTreeMap::new(),
            )
            .unwrap();
        ids.push(id);
    }
    for (sequence, message) in messages.iter().enumerate() {
        writer
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: ids[message.channel],
                    sequence: sequence as u32,
                    log_time: message.log_time,
                    publish_time: message.log_time,
                },
                &message.payload,
            )
            .unwrap();
    }
    writer.finish().unwrap();
    writer.into_inner().into_inner()
}

/// Default options, uncompressed chunks.
pub fn plain() -> WriteOptions {
    WriteOptions::new().compression(None)
}

/// An epoch time like a real bag's, s.
pub const EPOCH_S: i32 = 1_765_000_000;

/// `(sec, nanosec)` of `EPOCH_S` plus `ns`.
pub fn stamp_after(ns: u64) -> (i32, u32) {
    let total = EPOCH_S as u64 * 1_000_000_000 + ns;
    (
        (total / 1_000_000_000) as i32,
        (total % 1_000_000_000) as u32,
    )
}

/// Ns since the epoch of `EPOCH_S` plus `ns`.
pub fn log_time_after(ns: u64) -> u64 {
    EPOCH_S as u64 * 1_000_000_000 + ns
}

/// A bag with a reference and an output topic sampled at `reference_ns` and `output_ns` (ns
/// after `EPOCH_S`), positions from the two functions of t = ns / 1e9.
pub fn flight_bag(
    options: WriteOptions,
    reference: (Kind, &[u64], &dyn Fn(f64) -> [f64; 3]),
    output: (Kind, &[u64], &dyn Fn(f64) -> [f64; 3]),
) -> Vec<u8> {
    let channels = [
        Channel::of("/cf/setpoint", reference.0),
        Channel::of("/cf/pose", output.0),
    ];
    let mut messages = Vec::new();
    for (channel, (kind, stamps, f)) in [reference, output].into_iter().enumerate() {
        for &ns in stamps {
            messages.push(Message {
                channel,
                log_time: log_time_after(ns),
                payload: encode(kind, true, stamp_after(ns), "world", f(ns as f64 / 1e9)),
            });
        }
    }
    messages.sort_by_key(|m| m.log_time);
    write_bag(options, &channels, &messages)
}

/// Parses CSV text into its header and rows of numbers.
pub fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}
