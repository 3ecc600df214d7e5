//! No input makes the reader panic: arbitrary bytes, and valid bags cut short or corrupted.

mod common;

use common::*;
use mcap::{Compression, WriteOptions};
use proptest::prelude::*;
use shareguard_bag::{read_bag, read_topic};

fn read_all(bytes: &[u8]) {
    let _ = read_bag(bytes, "/cf/setpoint", "/cf/pose", &["x", "y", "z"]);
    let _ = read_topic(bytes, "/cf/pose");
}

/// A small valid bag of every type, so that corruptions reach every decoder.
fn valid_bag(compression: Option<Compression>) -> Vec<u8> {
    let topics = [
        ("/cf/setpoint", Kind::PoseStamped),
        ("/cf/pose", Kind::Odometry),
        ("/point", Kind::PointStamped),
        ("/tf", Kind::TransformStamped),
    ];
    let channels: Vec<Channel> = topics
        .iter()
        .map(|&(topic, kind)| Channel::of(topic, kind))
        .collect();
    let mut messages = Vec::new();
    for i in 0..6u64 {
        for (channel, &(_, kind)) in topics.iter().enumerate() {
            messages.push(Message {
                channel,
                log_time: log_time_after(i * 10_000_000),
                payload: encode(
                    kind,
                    i % 2 == 0,
                    stamp_after(i * 10_000_000),
                    "frame",
                    [i as f64, 1.0, 2.0],
                ),
            });
        }
    }
    write_bag(
        WriteOptions::new()
            .compression(compression)
            .chunk_size(Some(512)),
        &channels,
        &messages,
    )
}

#[test]
fn the_valid_bag_reads() {
    for compression in [None, Some(Compression::Zstd), Some(Compression::Lz4)] {
        let bag = valid_bag(compression);
        assert!(read_bag(&bag, "/cf/setpoint", "/cf/pose", &["x"]).is_ok());
        for topic in ["/point", "/tf"] {
            assert_eq!(read_topic(&bag, topic).unwrap().position.len(), 6);
        }
    }
}

fn compression() -> impl Strategy<Value = Option<Compression>> {
    prop_oneof![
        Just(None),
        Just(Some(Compression::Zstd)),
        Just(Some(Compression::Lz4))
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        read_all(&bytes);
    }

    #[test]
    fn arbitrary_bytes_after_the_magic_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let mut with_magic = mcap::MAGIC.to_vec();
        with_magic.extend_from_slice(&bytes);
        read_all(&with_magic);
    }

    #[test]
    fn truncated_bags_never_panic(compression in compression(), cut in 0.0f64..1.0) {
        let bag = valid_bag(compression);
        let cut = (bag.len() as f64 * cut) as usize;
        read_all(&bag[..cut]);
    }

    #[test]
    fn corrupted_bags_never_panic(
        compression in compression(),
        flips in proptest::collection::vec((0.0f64..1.0, any::<u8>()), 1..8),
    ) {
        let mut bag = valid_bag(compression);
        for (at, byte) in flips {
            let at = ((bag.len() as f64 * at) as usize).min(bag.len() - 1);
            bag[at] = byte;
        }
        read_all(&bag);
    }

    #[test]
    fn arbitrary_payloads_never_panic(
        payloads in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..400), 1..6),
        kind in 0usize..4,
    ) {
        // A valid header byte pair makes the decoder read on into the arbitrary fields.
        let channels = [Channel::of("/cf/pose", KINDS[kind])];
        let messages: Vec<Message> = payloads
            .into_iter()
            .map(|mut payload| {
                if payload.len() >= 2 {
                    payload[0] = 0;
                    payload[1] &= 1;
                }
                Message { channel: 0, log_time: 1, payload }
            })
            .collect();
        let bag = write_bag(plain(), &channels, &messages);
        let _ = read_topic(&bag, "/cf/pose");
    }
}
