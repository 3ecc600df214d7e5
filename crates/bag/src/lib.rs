//! ROS 2 bags (MCAP storage, CDR messages) to the CSV flight log the study ingests.
//!
//! A lab flies a reference and records it and the robot's measured position as two topics of a
//! ROS 2 bag. [`read_bag`] turns the bag's bytes into the CSV text the study's flight-log ingest
//! reads: a header `t,x_r,x_a,y_r,y_a,...` for the axes asked for (in that order) and one row per
//! reference message.
//!
//! # Mapping
//!
//! * **Storage**: MCAP, as rosbag2 writes it by default (the `.mcap` file inside the bag
//!   directory, not `metadata.yaml`). Chunks may be uncompressed, zstd or lz4. The older SQLite
//!   (`.db3`) storage and ROS 1 bags are recognised and refused with the conversion to run.
//! * **Messages**: the channel's `message_encoding` must be `cdr`; the type is the channel's
//!   schema name. Plain CDR only (encapsulation `0x00 0x01` little endian, `0x00 0x00` big
//!   endian; alignment counted from the byte after the 4-byte header), as every ROS 2 rmw writes.
//!   Supported types and the position taken from each ([`SUPPORTED_TYPES`]):
//!
//!   | type                                | position                  |
//!   |-------------------------------------|---------------------------|
//!   | `geometry_msgs/msg/PoseStamped`     | `pose.position`           |
//!   | `geometry_msgs/msg/PointStamped`    | `point`                   |
//!   | `geometry_msgs/msg/TransformStamped`| `transform.translation`   |
//!   | `nav_msgs/msg/Odometry`             | `pose.pose.position`      |
//!
//!   Every field of the message is read (and bounds-checked), so a payload that is cut short or
//!   is some other type is refused rather than half-read; up to 7 bytes of padding may follow it.
//! * **Time**: a message's time is its `header.stamp` (`sec + nanosec·10⁻⁹`, s). Some publishers
//!   do not stamp: a stamp of exactly zero falls back to the MCAP record's `log_time` (ns since the
//!   epoch, the time the recorder received it). Messages of a topic are sorted by time if the bag
//!   holds them out of order; two with the same time are refused. Times are kept in integer
//!   nanoseconds and subtracted before they become f64, so `t` carries no epoch rounding.
//! * **Rows**: `t` is a reference message's time minus the first reference message's time (s).
//!   `AXIS_r` is the reference position on that axis, `AXIS_a` the output position linearly
//!   interpolated onto the reference message's time between the two output messages around it.
//!   Reference messages before the first or after the last output message are dropped, never
//!   extrapolated. Values are printed with Rust's `{}` for f64, the shortest text that reads back
//!   to the same number. Units are those of the messages (m for ROS positions).
//!
//! # Limits
//!
//! * At most [`MAX_MESSAGES_PER_TOPIC`] messages per topic are read.
//! * A record (or a chunk, compressed or uncompressed) longer than both the file and
//!   [`MAX_RECORD_BYTES`] is refused, so a damaged length field cannot make the reader allocate
//!   beyond that.
//! * The whole bag is in memory (the caller reads the file); the crate does no IO. The bag is read
//!   once from start to end: its summary and index are not needed, so a bag whose recorder died
//!   before writing them still reads up to the point where it was cut, and then is refused as
//!   truncated (`mcap recover` repairs it).
//! * Only positions are read: orientations, covariances and twists are checked for length and
//!   ignored.
//! * CRCs are not checked (rosbag2 writes them, but a damaged byte in a position is not caught).
//!   Before reading, a quick pass checks that each uncompressed chunk holds whole records: the
//!   `mcap` crate's reader (0.26) overflows on one whose record runs past the chunk.
//! * Channels and schemas are taken from the records as they are read (rosbag2 writes them
//!   before their messages); a message on a channel not yet declared is skipped.

mod cdr;

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

use cdr::{CdrError, CdrReader};
use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

/// The most messages read from one topic (about 5.5 h at 100 Hz); a topic with more is refused
/// before anything more is allocated.
pub const MAX_MESSAGES_PER_TOPIC: usize = 2_000_000;

/// Records and chunks (compressed or not) up to this many bytes, or up to the file's length if
/// that is larger, are read; MCAP writers' default chunks are about 1 MiB uncompressed.
pub const MAX_RECORD_BYTES: usize = 64 << 20;

/// The message types (schema names) whose position can be read.
pub const SUPPORTED_TYPES: [&str; 4] = [
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/PointStamped",
    "geometry_msgs/msg/TransformStamped",
    "nav_msgs/msg/Odometry",
];

/// At most this many topics are listed when a topic is missing.
const LISTED_TOPICS: usize = 20;

/// Why a bag could not be read. Every message is one line that names the topic being read and
/// says what would fix it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BagError {
    #[error("cannot read topic {topic}: the bytes are not an MCAP file, they look like {looks_like}; pass the .mcap file of a ROS 2 bag")]
    NotMcap { topic: String, looks_like: String },
    #[error("cannot read topic {topic}: the MCAP file is damaged ({detail}); re-record it, or repair it with `mcap recover`")]
    Damaged { topic: String, detail: String },
    #[error("the bag has no topic {topic}; its topics are: {available}; name one of them")]
    TopicMissing { topic: String, available: String },
    #[error("topic {topic} holds {message_type}, which cannot be read; record the position as one of {}", SUPPORTED_TYPES.join(", "))]
    UnsupportedType { topic: String, message_type: String },
    #[error("topic {topic} is encoded as {encoding:?}, not \"cdr\"; record the bag with a ROS 2 rmw that writes CDR (any of the standard ones)")]
    WrongEncoding { topic: String, encoding: String },
    #[error(
        "topic {topic} holds two message types, {first} and {second}; record one type per topic"
    )]
    MixedTypes {
        topic: String,
        first: String,
        second: String,
    },
    #[error("topic {topic}: message {index} (counting from 0 in the bag's order) cannot be decoded as {message_type}: {detail}; re-record it or check the publisher")]
    BadMessage {
        topic: String,
        index: usize,
        message_type: String,
        detail: String,
    },
    #[error("topic {topic}: message {index} (counting from 0 in the bag's order) has a non-finite {axis} position; fix the publisher or cut the bag before it")]
    NonFinite {
        topic: String,
        index: usize,
        axis: &'static str,
    },
    #[error("topic {topic} has more than {limit} messages; split the bag (`ros2 bag convert` or `mcap filter` with a time range)")]
    TooManyMessages { topic: String, limit: usize },
    #[error(
        "topic {topic} is in the bag but has no messages; record while the topic is published"
    )]
    EmptyTopic { topic: String },
    #[error("topic {topic}: messages {first} and {second} (counting from 0 in the bag's order) have the same time, {time_s} s; stamp each message with its own time")]
    DuplicateTime {
        topic: String,
        first: usize,
        second: usize,
        time_s: f64,
    },
    #[error("reference topic {topic} has {count} message(s), at least 2 are needed; record a longer flight")]
    TooFewReference { topic: String, count: usize },
    #[error("no reference message on {reference_topic} ({reference_from_s} s to {reference_to_s} s) lies within the output topic {output_topic}'s time span ({output_from_s} s to {output_to_s} s); record both topics during the same flight")]
    NoOverlap {
        reference_topic: String,
        reference_from_s: f64,
        reference_to_s: f64,
        output_topic: String,
        output_from_s: f64,
        output_to_s: f64,
    },
    #[error("cannot read topics {reference_topic} and {output_topic} for axes {axes:?}: {detail}")]
    BadAxes {
        reference_topic: String,
        output_topic: String,
        axes: Vec<String>,
        detail: String,
    },
}

/// One topic's positions over time, in the bag's units.
#[derive(Clone, Debug, PartialEq)]
pub struct TopicSeries {
    /// The topic's name, as in the bag.
    pub topic: String,
    /// The message type (schema name), one of [`SUPPORTED_TYPES`].
    pub message_type: String,
    /// Each message's time, s since the epoch (the header stamp, or the record's `log_time` if the
    /// stamp is zero), strictly increasing. As f64 seconds an epoch time resolves to about
    /// 0.24 µs; [`read_bag`] subtracts in integer nanoseconds instead.
    pub time_s: Vec<f64>,
    /// Each message's position `[x, y, z]` (m for ROS positions), finite.
    pub position: Vec<[f64; 3]>,
}

/// Reads one topic's positions from an MCAP bag, sorted by time. See the crate documentation for
/// the message types and how their time is found.
///
/// # Errors
///
/// The bytes are not MCAP ([`BagError::NotMcap`]) or damaged ([`BagError::Damaged`]); the topic
/// is missing ([`BagError::TopicMissing`], with the bag's topics), holds another type, encoding or
/// two types ([`BagError::UnsupportedType`], [`BagError::WrongEncoding`],
/// [`BagError::MixedTypes`]) or no messages ([`BagError::EmptyTopic`]); a message cannot be
/// decoded ([`BagError::BadMessage`]) or has a non-finite position ([`BagError::NonFinite`]);
/// two messages have the same time ([`BagError::DuplicateTime`]); more than
/// [`MAX_MESSAGES_PER_TOPIC`] messages ([`BagError::TooManyMessages`]).
pub fn read_topic(bytes: &[u8], topic: &str) -> Result<TopicSeries, BagError> {
    let series = read_series(bytes, &[topic], MAX_MESSAGES_PER_TOPIC)?
        .pop()
        .expect("one series per topic asked for");
    Ok(TopicSeries {
        topic: series.topic,
        message_type: series.message_type,
        time_s: series.stamps_ns.iter().map(|&ns| seconds(ns)).collect(),
        position: series.position,
    })
}

/// A bag's flight log as columns ([`read_log`]): per reference message within the output's
/// span, its time and, per axis asked for, the reference and the interpolated output.
#[derive(Clone, Debug, PartialEq)]
pub struct BagLog {
    /// The axes, in the order asked for (`"x"`, `"y"`, `"z"`).
    pub axes: Vec<String>,
    /// s since the first reference message, strictly increasing.
    pub time_s: Vec<f64>,
    /// Per axis (in `axes`' order), the reference position at each time.
    pub reference: Vec<Vec<f64>>,
    /// Per axis, the output position linearly interpolated onto each time.
    pub output: Vec<Vec<f64>>,
}

/// The largest bag a front end reads, bytes: a bag holds every topic recorded, not just the two
/// read.
pub const MAX_BAG_BYTES: u64 = 1 << 30;

/// The CSV flight log of a bag ([`read_log`] as text): the header `t,AXIS_r,AXIS_a,...` for
/// `axes`, then one row per time, separated by `\n`, the text ending with one.
///
/// # Errors
///
/// Those of [`read_log`].
pub fn read_bag(
    bytes: &[u8],
    reference_topic: &str,
    output_topic: &str,
    axes: &[&str],
) -> Result<String, BagError> {
    let log = read_log(bytes, reference_topic, output_topic, axes)?;
    let mut text = String::from("t");
    for name in &log.axes {
        write!(text, ",{name}_r,{name}_a").expect("writing to a String");
    }
    text.push('\n');
    for (row, t) in log.time_s.iter().enumerate() {
        write!(text, "{t}").expect("writing to a String");
        for (reference, output) in log.reference.iter().zip(&log.output) {
            write!(text, ",{},{}", reference[row], output[row]).expect("writing to a String");
        }
        text.push('\n');
    }
    Ok(text)
}

/// The flight log of a bag for `axes` (each of `"x"`, `"y"`, `"z"`, at most once, in the order
/// given): one entry per reference message on `reference_topic` that lies within the time span of
/// `output_topic`'s messages.
///
/// The time (s) is the reference message's time minus the first reference message's time; the
/// reference is its position and the output the output's position linearly interpolated onto
/// that time (the messages' units, m for ROS positions). Reference messages outside the output's
/// span are dropped, not extrapolated.
///
/// # Errors
///
/// Every [`BagError`] of [`read_topic`] for either topic, and also: an axis that is unknown or
/// named twice, or none ([`BagError::BadAxes`]); fewer than 2 reference messages
/// ([`BagError::TooFewReference`]); no reference message within the output's span
/// ([`BagError::NoOverlap`]).
pub fn read_log(
    bytes: &[u8],
    reference_topic: &str,
    output_topic: &str,
    axes: &[&str],
) -> Result<BagLog, BagError> {
    let columns = axis_columns(axes).map_err(|detail| BagError::BadAxes {
        reference_topic: reference_topic.to_string(),
        output_topic: output_topic.to_string(),
        axes: axes.iter().map(|a| a.to_string()).collect(),
        detail,
    })?;
    let mut series = read_series(
        bytes,
        &[reference_topic, output_topic],
        MAX_MESSAGES_PER_TOPIC,
    )?;
    let output = series.pop().expect("two series");
    let reference = series.pop().expect("two series");
    let count = reference.stamps_ns.len();
    if count < 2 {
        return Err(BagError::TooFewReference {
            topic: reference.topic,
            count,
        });
    }
    let start = reference.stamps_ns[0];
    let mut log = BagLog {
        axes: columns.iter().map(|&(name, _)| name.to_string()).collect(),
        time_s: Vec::with_capacity(count),
        reference: vec![Vec::with_capacity(count); columns.len()],
        output: vec![Vec::with_capacity(count); columns.len()],
    };
    for (&stamp, reference_position) in reference.stamps_ns.iter().zip(&reference.position) {
        let Some(output_position) = interpolate(&output.stamps_ns, &output.position, stamp) else {
            continue;
        };
        log.time_s.push(seconds(stamp - start));
        for (k, &(_, axis)) in columns.iter().enumerate() {
            log.reference[k].push(reference_position[axis]);
            log.output[k].push(output_position[axis]);
        }
    }
    if log.time_s.is_empty() {
        let span = |stamps: &[i128]| {
            (
                seconds(stamps[0] - start),
                seconds(stamps[stamps.len() - 1] - start),
            )
        };
        let (reference_from_s, reference_to_s) = span(&reference.stamps_ns);
        let (output_from_s, output_to_s) = span(&output.stamps_ns);
        return Err(BagError::NoOverlap {
            reference_topic: reference.topic,
            reference_from_s,
            reference_to_s,
            output_topic: output.topic,
            output_from_s,
            output_to_s,
        });
    }
    Ok(log)
}

/// Each axis' name and index into a position, checked: known, not repeated, at least one.
fn axis_columns<'a>(axes: &[&'a str]) -> Result<Vec<(&'a str, usize)>, String> {
    if axes.is_empty() {
        return Err("no axis asked for; name at least one of x, y, z".into());
    }
    let mut columns: Vec<(&str, usize)> = Vec::with_capacity(axes.len());
    for &axis in axes {
        let index = match axis {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            other => return Err(format!("unknown axis {other:?}; use x, y or z")),
        };
        if columns.iter().any(|&(_, i)| i == index) {
            return Err(format!("axis {axis} is named twice; name each axis once"));
        }
        columns.push((axis, index));
    }
    Ok(columns)
}

/// Nanoseconds to seconds (division, correctly rounded, rather than multiplying by 1e-9).
fn seconds(ns: i128) -> f64 {
    ns as f64 / 1e9
}

/// The output linearly interpolated onto `stamp`, or `None` outside the output's span.
/// `stamps` is strictly increasing and not empty.
fn interpolate(stamps: &[i128], positions: &[[f64; 3]], stamp: i128) -> Option<[f64; 3]> {
    // The first output message after `stamp`.
    let after = stamps.partition_point(|&s| s <= stamp);
    if after == 0 {
        return None;
    }
    let before = after - 1;
    if stamps[before] == stamp {
        return Some(positions[before]);
    }
    if after == stamps.len() {
        return None;
    }
    let fraction = (stamp - stamps[before]) as f64 / (stamps[after] - stamps[before]) as f64;
    let (a, b) = (positions[before], positions[after]);
    Some(std::array::from_fn(|i| a[i] + (b[i] - a[i]) * fraction))
}

/// The supported message types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum MessageKind {
    PoseStamped,
    PointStamped,
    TransformStamped,
    Odometry,
}

impl MessageKind {
    /// The kind a schema name denotes, also without the `/msg/` part (`geometry_msgs/PoseStamped`).
    fn from_schema_name(name: &str) -> Option<Self> {
        let short = name.replacen("/msg/", "/", 1);
        match short.as_str() {
            "geometry_msgs/PoseStamped" => Some(Self::PoseStamped),
            "geometry_msgs/PointStamped" => Some(Self::PointStamped),
            "geometry_msgs/TransformStamped" => Some(Self::TransformStamped),
            "nav_msgs/Odometry" => Some(Self::Odometry),
            _ => None,
        }
    }

    /// The header stamp (`None` if zero) and the position of a CDR payload, every field read.
    fn decode(self, payload: &[u8]) -> Result<(Option<i128>, [f64; 3]), CdrError> {
        let mut reader = CdrReader::new(payload)?;
        let sec = reader.read_i32("header.stamp.sec")?;
        let nanosec = reader.read_u32("header.stamp.nanosec")?;
        reader.skip_string("header.frame_id")?;
        let position = match self {
            Self::PoseStamped => {
                let position = reader.read_f64s::<3>("pose.position")?;
                reader.read_f64s::<4>("pose.orientation")?;
                position
            }
            Self::PointStamped => reader.read_f64s::<3>("point")?,
            Self::TransformStamped => {
                reader.skip_string("child_frame_id")?;
                let position = reader.read_f64s::<3>("transform.translation")?;
                reader.read_f64s::<4>("transform.rotation")?;
                position
            }
            Self::Odometry => {
                reader.skip_string("child_frame_id")?;
                let position = reader.read_f64s::<3>("pose.pose.position")?;
                reader.read_f64s::<4>("pose.pose.orientation")?;
                reader.read_f64s::<36>("pose.covariance")?;
                reader.read_f64s::<6>("twist.twist")?;
                reader.read_f64s::<36>("twist.covariance")?;
                position
            }
        };
        reader.finish()?;
        let stamp = (sec != 0 || nanosec != 0)
            .then(|| i128::from(sec) * 1_000_000_000 + i128::from(nanosec));
        Ok((stamp, position))
    }
}

/// A topic's messages, sorted, with integer nanosecond times.
struct Series {
    topic: String,
    message_type: String,
    stamps_ns: Vec<i128>,
    position: Vec<[f64; 3]>,
}

/// A topic being collected.
struct Wanted<'t> {
    topic: &'t str,
    message_type: Option<String>,
    /// Messages seen on the topic, in the bag's order.
    seen: usize,
    stamps_ns: Vec<i128>,
    position: Vec<[f64; 3]>,
}

/// A channel as its record declares it.
struct ChannelInfo {
    topic: String,
    schema_id: u16,
    message_encoding: String,
    messages: usize,
}

/// Reads the topics in one pass over the bag, in the order asked for, at most `limit` messages
/// each.
fn read_series(bytes: &[u8], topics: &[&str], limit: usize) -> Result<Vec<Series>, BagError> {
    let topic_list = topics.join(" and ");
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(BagError::NotMcap {
            topic: topic_list,
            looks_like: looks_like(bytes),
        });
    }
    let mut bag = Collector {
        wanted: topics
            .iter()
            .map(|&topic| Wanted {
                topic,
                message_type: None,
                seen: 0,
                stamps_ns: Vec::new(),
                position: Vec::new(),
            })
            .collect(),
        schemas: HashMap::new(),
        channels: HashMap::new(),
        limit,
        record_limit: bytes.len().max(MAX_RECORD_BYTES),
        topic_list,
    };

    // mcap's reader subtracts with overflow on an uncompressed chunk whose record claims more
    // bytes than the chunk holds: a first pass checks those chunks' records, the second reads.
    check_uncompressed_chunks(bytes, bag.record_limit).map_err(|e| bag.damaged(e))?;
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default().with_record_length_limit(bag.record_limit),
    );
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| bag.damaged(e))? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                let record = mcap::parse_record(opcode, data).map_err(|e| bag.damaged(e))?;
                bag.record(record)?;
            }
        }
    }

    let Collector {
        wanted,
        schemas,
        channels,
        ..
    } = bag;
    wanted
        .into_iter()
        .map(|collecting| finish_series(collecting, &channels, &schemas))
        .collect()
}

/// The state of a pass over a bag.
struct Collector<'t> {
    wanted: Vec<Wanted<'t>>,
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, ChannelInfo>,
    /// Messages kept per topic at most.
    limit: usize,
    /// Bytes of a record or an uncompressed chunk at most.
    record_limit: usize,
    topic_list: String,
}

impl Collector<'_> {
    fn damaged(&self, detail: impl std::fmt::Display) -> BagError {
        BagError::Damaged {
            topic: self.topic_list.clone(),
            detail: detail.to_string(),
        }
    }

    /// Takes one record (the reader unpacks chunks): schemas, channels and messages are kept.
    fn record(&mut self, record: Record<'_>) -> Result<(), BagError> {
        match record {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => {
                self.channels.entry(channel.id).or_insert(ChannelInfo {
                    topic: channel.topic,
                    schema_id: channel.schema_id,
                    message_encoding: channel.message_encoding,
                    messages: 0,
                });
            }
            Record::Message { header, data } => {
                let Some(channel) = self.channels.get_mut(&header.channel_id) else {
                    return Ok(());
                };
                channel.messages += 1;
                for collecting in self.wanted.iter_mut().filter(|w| w.topic == channel.topic) {
                    let kind = channel_kind(collecting, channel, &self.schemas)?;
                    take_message(collecting, kind, header.log_time, &data, self.limit)?;
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// Checks that each uncompressed chunk holds whole records, reading the file's records with
/// chunks whole.
fn check_uncompressed_chunks(bytes: &[u8], record_limit: usize) -> Result<(), mcap::McapError> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_record_length_limit(record_limit)
            .with_emit_chunks(true),
    );
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } if opcode == mcap::records::op::CHUNK => {
                let Record::Chunk { header, data } = mcap::parse_record(opcode, data)? else {
                    continue;
                };
                if !header.compression.is_empty() {
                    continue;
                }
                let mut records: &[u8] = &data;
                while !records.is_empty() {
                    let (_, length, body) =
                        split_record(records).ok_or(mcap::McapError::UnexpectedEoc)?;
                    records = &body[length..];
                }
            }
            LinearReadEvent::Record { .. } => {}
        }
    }
    Ok(())
}

/// A record's opcode, body length and the bytes from the body on, or `None` if `bytes` ends
/// before the record does.
fn split_record(bytes: &[u8]) -> Option<(u8, usize, &[u8])> {
    let (&opcode, rest) = bytes.split_first()?;
    let (length, rest) = rest.split_first_chunk::<8>()?;
    let length = usize::try_from(u64::from_le_bytes(*length)).ok()?;
    (length <= rest.len()).then_some((opcode, length, rest))
}

/// The channel's message type, checked: CDR, supported, the same as the topic's other channels.
fn channel_kind(
    collecting: &mut Wanted,
    channel: &ChannelInfo,
    schemas: &HashMap<u16, String>,
) -> Result<MessageKind, BagError> {
    let topic = collecting.topic;
    let message_type = schema_name(channel, schemas);
    let kind = check_channel(topic, channel, &message_type)?;
    match &collecting.message_type {
        Some(first) if *first != message_type => Err(BagError::MixedTypes {
            topic: topic.to_string(),
            first: first.clone(),
            second: message_type,
        }),
        Some(_) => Ok(kind),
        None => {
            collecting.message_type = Some(message_type);
            Ok(kind)
        }
    }
}

fn schema_name(channel: &ChannelInfo, schemas: &HashMap<u16, String>) -> String {
    schemas
        .get(&channel.schema_id)
        .cloned()
        .unwrap_or_else(|| "no schema".to_string())
}

fn check_channel(
    topic: &str,
    channel: &ChannelInfo,
    message_type: &str,
) -> Result<MessageKind, BagError> {
    if channel.message_encoding != "cdr" {
        return Err(BagError::WrongEncoding {
            topic: topic.to_string(),
            encoding: channel.message_encoding.clone(),
        });
    }
    MessageKind::from_schema_name(message_type).ok_or_else(|| BagError::UnsupportedType {
        topic: topic.to_string(),
        message_type: message_type.to_string(),
    })
}

/// Decodes one message of the topic and keeps it.
fn take_message(
    collecting: &mut Wanted,
    kind: MessageKind,
    log_time: u64,
    payload: &[u8],
    limit: usize,
) -> Result<(), BagError> {
    let index = collecting.seen;
    collecting.seen += 1;
    if collecting.position.len() >= limit {
        return Err(BagError::TooManyMessages {
            topic: collecting.topic.to_string(),
            limit,
        });
    }
    let (stamp, position) = kind.decode(payload).map_err(|error| BagError::BadMessage {
        topic: collecting.topic.to_string(),
        index,
        message_type: collecting.message_type.clone().unwrap_or_default(),
        detail: error.to_string(),
    })?;
    if let Some(axis) = position
        .iter()
        .zip(["x", "y", "z"])
        .find_map(|(value, axis)| (!value.is_finite()).then_some(axis))
    {
        return Err(BagError::NonFinite {
            topic: collecting.topic.to_string(),
            index,
            axis,
        });
    }
    collecting
        .stamps_ns
        .push(stamp.unwrap_or_else(|| i128::from(log_time)));
    collecting.position.push(position);
    Ok(())
}

/// Sorts a collected topic by time and checks it: present, not empty, no two messages at once.
fn finish_series(
    collecting: Wanted,
    channels: &HashMap<u16, ChannelInfo>,
    schemas: &HashMap<u16, String>,
) -> Result<Series, BagError> {
    let topic = collecting.topic;
    let Some(message_type) = collecting.message_type else {
        let mut on_topic = channels.values().filter(|c| c.topic == topic).peekable();
        let Some(channel) = on_topic.peek() else {
            return Err(BagError::TopicMissing {
                topic: topic.to_string(),
                available: topic_list(channels, schemas),
            });
        };
        check_channel(topic, channel, &schema_name(channel, schemas))?;
        return Err(BagError::EmptyTopic {
            topic: topic.to_string(),
        });
    };

    let mut order: Vec<usize> = (0..collecting.stamps_ns.len()).collect();
    order.sort_by_key(|&i| collecting.stamps_ns[i]);
    for pair in order.windows(2) {
        if collecting.stamps_ns[pair[0]] == collecting.stamps_ns[pair[1]] {
            return Err(BagError::DuplicateTime {
                topic: topic.to_string(),
                first: pair[0].min(pair[1]),
                second: pair[0].max(pair[1]),
                time_s: seconds(collecting.stamps_ns[pair[0]]),
            });
        }
    }
    Ok(Series {
        topic: topic.to_string(),
        message_type,
        stamps_ns: order.iter().map(|&i| collecting.stamps_ns[i]).collect(),
        position: order.iter().map(|&i| collecting.position[i]).collect(),
    })
}

/// The bag's topics with their types and message counts, sorted, at most [`LISTED_TOPICS`].
fn topic_list(channels: &HashMap<u16, ChannelInfo>, schemas: &HashMap<u16, String>) -> String {
    let mut topics: BTreeMap<(&str, String), usize> = BTreeMap::new();
    for channel in channels.values() {
        *topics
            .entry((channel.topic.as_str(), schema_name(channel, schemas)))
            .or_default() += channel.messages;
    }
    if topics.is_empty() {
        return "none (the bag holds no channels)".to_string();
    }
    let mut listed: Vec<String> = topics
        .iter()
        .take(LISTED_TOPICS)
        .map(|((topic, message_type), messages)| {
            format!("{topic} ({message_type}, {messages} messages)")
        })
        .collect();
    if topics.len() > LISTED_TOPICS {
        listed.push(format!("and {} more", topics.len() - LISTED_TOPICS));
    }
    listed.join(", ")
}

/// What bytes that are not MCAP look like, to say so.
fn looks_like(bytes: &[u8]) -> String {
    const SHOWN: usize = 16;
    let signatures: [(&[u8], &str); 8] = [
        (
            b"SQLite format 3\0",
            "a rosbag2 SQLite (.db3) bag; convert it with `ros2 bag convert` to MCAP storage",
        ),
        (
            b"#ROSBAG",
            "a ROS 1 bag; convert it with `rosbags-convert` or `mcap convert`",
        ),
        (
            b"rosbag2_bagfile_information",
            "a rosbag2 metadata.yaml; pass the .mcap file beside it",
        ),
        (
            &[0x28, 0xb5, 0x2f, 0xfd],
            "a zstd-compressed file; decompress it first (`zstd -d`)",
        ),
        (
            &[0x04, 0x22, 0x4d, 0x18],
            "an lz4-compressed file; decompress it first (`lz4 -d`)",
        ),
        (
            &[0x1f, 0x8b],
            "a gzip-compressed file; decompress it first (`gunzip`)",
        ),
        (
            b"PK\x03\x04",
            "a zip archive; extract the .mcap file from it",
        ),
        (&mcap::MAGIC[..5], "an MCAP file of another version"),
    ];
    if bytes.is_empty() {
        return "an empty file".to_string();
    }
    if let Some((_, what)) = signatures.iter().find(|(sig, _)| bytes.starts_with(sig)) {
        return what.to_string();
    }
    let text = String::from_utf8_lossy(&bytes[..bytes.len().min(200)]);
    if text.contains("rosbag2_bagfile_information") {
        return "a rosbag2 metadata.yaml; pass the .mcap file beside it".to_string();
    }
    let head = &bytes[..bytes.len().min(SHOWN)];
    if head
        .iter()
        .all(|b| b.is_ascii_graphic() || b.is_ascii_whitespace())
    {
        let shown: String = String::from_utf8_lossy(head)
            .chars()
            .map(|c| if c.is_ascii_whitespace() { ' ' } else { c })
            .collect();
        return format!("text starting {shown:?}");
    }
    let hex: Vec<String> = head.iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "binary data starting {} ({} bytes)",
        hex.join(" "),
        bytes.len()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;
    use std::io::Cursor;

    /// A PointStamped, CDR little endian, frame id "" (the fields need no padding).
    fn point(sec: i32) -> Vec<u8> {
        let mut payload = vec![0, 1, 0, 0];
        payload.extend_from_slice(&sec.to_le_bytes());
        payload.extend_from_slice(&0u32.to_le_bytes());
        payload.extend_from_slice(&1u32.to_le_bytes());
        payload.extend_from_slice(&[0, 0, 0, 0]); // the NUL, then padding to 8
        for v in [1.0f64, 2.0, 3.0] {
            payload.extend_from_slice(&v.to_le_bytes());
        }
        payload
    }

    fn bag(messages: i32) -> Vec<u8> {
        let mut writer = mcap::Writer::new(Cursor::new(Vec::new())).unwrap();
        let schema = writer
            .add_schema("geometry_msgs/msg/PointStamped", "ros2msg", b"")
            .unwrap();
        let channel = writer
            .add_channel(schema, "/p", "cdr", &BTreeMap::new())
            .unwrap();
        for sec in 1..=messages {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            };
            writer.write_to_known_channel(&header, &point(sec)).unwrap();
        }
        writer.finish().unwrap();
        writer.into_inner().into_inner()
    }

    #[test]
    fn the_message_bound_is_checked_before_a_message_is_kept() {
        let bytes = bag(11);
        assert_eq!(
            read_series(&bytes, &["/p"], 11).unwrap()[0].position.len(),
            11
        );
        let error = read_series(&bytes, &["/p"], 10).err().unwrap();
        assert_eq!(
            error,
            BagError::TooManyMessages {
                topic: "/p".into(),
                limit: 10
            }
        );
        assert!(error.to_string().contains("more than 10 messages"));
    }

    #[test]
    fn interpolation_hits_the_end_points_exactly_and_refuses_outside() {
        let stamps = [10, 20, 40];
        let positions = [[0.0; 3], [1.0, 2.0, 3.0], [3.0, 0.1, -3.0]];
        assert_eq!(interpolate(&stamps, &positions, 9), None);
        assert_eq!(interpolate(&stamps, &positions, 41), None);
        assert_eq!(interpolate(&stamps, &positions, 10), Some(positions[0]));
        assert_eq!(interpolate(&stamps, &positions, 40), Some(positions[2]));
        assert_eq!(interpolate(&stamps, &positions, 30), Some([2.0, 1.05, 0.0]));
        assert_eq!(interpolate(&[5], &[[1.0; 3]], 5), Some([1.0; 3]));
    }
}
