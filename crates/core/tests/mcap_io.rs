//! Public API tests of `oac_core::mcap_io`: round trips, integrity checks (truncation,
//! corruption, crafted files), type and topic errors, atomic file replacement, and
//! compatibility with the plain `mcap` reader.

// This whole crate is test code; `allow-unwrap-in-tests` only covers `#[test]` functions,
// not the fixtures and helpers they share.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::io::{self, Cursor, Seek, SeekFrom, Write};

use nalgebra::Point3;
use oac_core::{Error, LabelSequence, MarkerSet, McapReader, McapWriter, Trajectory};
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------------------

/// Three channels, negative and fractional times with no short decimal form.
fn arm() -> Trajectory {
    let times: Vec<f64> = (0..40).map(|i| -1.25 + f64::from(i) / 7.0).collect();
    let values = times
        .iter()
        .flat_map(|&t| [t.sin(), 1e-300 * t, -(t * t) / 3.0])
        .collect();
    Trajectory::new(times, 3, values).unwrap()
}

/// Seven channels with awkward values (subnormal, huge, negative zero, 0.1 + 0.2).
fn wide() -> Trajectory {
    let times = vec![-3.0e-7, 0.1 + 0.2, 1.0 / 3.0, 12.5];
    let mut values = Vec::new();
    for k in 0..4 {
        let k = f64::from(k);
        values.extend_from_slice(&[
            5e-324,
            -0.0,
            1.7976931348623157e308 / (k + 1.0),
            0.1 + 0.2 * k,
            std::f64::consts::PI * k,
            -123_456_789.987_654_33,
            2.0_f64.powi(-1074 + 60),
        ]);
    }
    Trajectory::new(times, 7, values).unwrap()
}

fn single() -> Trajectory {
    Trajectory::new(vec![-42.000_000_001], 1, vec![9.75]).unwrap()
}

fn markers() -> MarkerSet {
    let mut m = MarkerSet::new(vec!["hand".into(), "elbow".into(), "shoulder".into()]).unwrap();
    for i in 0..12 {
        let t = -0.5 + f64::from(i) * 0.011;
        let p = |a: f64| Some(Point3::new(a, a * 0.1 - 0.3, 1.0 / (a + 3.0)));
        let frame = match i % 4 {
            0 => [p(t), p(t + 1.0), p(t + 2.0)],
            1 => [None, p(t + 1.0), p(t + 2.0)],
            2 => [p(t), None, None],
            _ => [None, None, None],
        };
        m.push_frame(t, &frame).unwrap();
    }
    m
}

fn labels() -> LabelSequence {
    LabelSequence::new(
        vec![-1.0, -0.25, 0.0, 0.125, 7.0 / 3.0],
        vec![
            "reach".into(),
            "grasp \"firmly\"".into(),
            "ünïcödé ✓".into(),
            "line\nbreak\ttab\\".into(),
            String::new(),
        ],
    )
    .unwrap()
}

fn write_all<W: Write + Seek>(w: &mut McapWriter<W>) {
    w.write_trajectory("/arm", &arm(), Some(&["x", "y", "z"]))
        .unwrap();
    w.write_markers("/markers", &markers()).unwrap();
    w.write_labels("/labels", &labels()).unwrap();
    w.write_trajectory("/wide", &wide(), None).unwrap();
    w.write_trajectory("/single", &single(), None).unwrap();
    w.write_labels("/no_labels", &LabelSequence::new(vec![], vec![]).unwrap())
        .unwrap();
    w.write_markers("/no_frames", &MarkerSet::new(vec!["a".into()]).unwrap())
        .unwrap();
}

/// The standard test file, in memory.
fn file_bytes() -> Vec<u8> {
    let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
    write_all(&mut w);
    w.finish().unwrap().into_inner()
}

/// Same bits, not just `==` (which would equate -0.0 and 0.0).
fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

fn assert_traj_identical(a: &Trajectory, b: &Trajectory) {
    assert_eq!(a.dim(), b.dim());
    assert_eq!(bits(a.times()), bits(b.times()));
    assert_eq!(bits(a.values()), bits(b.values()));
}

fn assert_markers_identical(a: &MarkerSet, b: &MarkerSet) {
    assert_eq!(a.names(), b.names());
    assert_eq!(bits(a.times()), bits(b.times()));
    for i in 0..a.len() {
        let fa = a.frame(i).unwrap();
        let fb = b.frame(i).unwrap();
        let flat = |f: &[Option<Point3<f64>>]| -> Vec<Option<Vec<u64>>> {
            f.iter()
                .map(|p| p.map(|p| bits(p.coords.as_slice())))
                .collect()
        };
        assert_eq!(flat(fa), flat(fb), "frame {i}");
    }
    assert_eq!(a, b);
}

/// Everything the standard file holds, read back; `Err` if any part fails.
fn read_everything(bytes: &[u8]) -> oac_core::Result<Vec<String>> {
    let r = McapReader::from_bytes(bytes)?;
    let mut out = Vec::new();
    for topic in ["/arm", "/wide", "/single"] {
        out.push(format!("{:?}", bits(r.read_trajectory(topic)?.values())));
        out.push(format!("{:?}", bits(r.read_trajectory(topic)?.times())));
    }
    out.push(format!("{:?}", r.read_markers("/markers")?));
    out.push(format!("{:?}", r.read_labels("/labels")?));
    out.push(format!("{:?}", r.read_labels("/no_labels")?));
    out.push(format!("{:?}", r.read_markers("/no_frames")?));
    out.push(format!("{:?}", r.channel_names("/arm")?));
    Ok(out)
}

/// Minimal bitwise CRC-32 (IEEE) for crafting files; independent of the module's.
fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

// ---------------------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------------------

#[test]
fn round_trip_of_several_topics_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("take.mcap");
    let mut w = McapWriter::create(&path).unwrap();
    write_all(&mut w);
    assert_eq!(w.topics().count(), 7);
    w.finish().unwrap();

    let r = McapReader::open(&path).unwrap();
    assert_eq!(
        r.topics(),
        [
            "/arm",
            "/markers",
            "/labels",
            "/wide",
            "/single",
            "/no_labels",
            "/no_frames"
        ]
    );
    assert_traj_identical(&r.read_trajectory("/arm").unwrap(), &arm());
    assert_traj_identical(&r.read_trajectory("/wide").unwrap(), &wide());
    assert_traj_identical(&r.read_trajectory("/single").unwrap(), &single());
    assert_eq!(r.read_trajectory("/arm").unwrap(), arm());
    assert_markers_identical(&r.read_markers("/markers").unwrap(), &markers());
    let l = r.read_labels("/labels").unwrap();
    assert_eq!(l, labels());
    assert_eq!(bits(l.times()), bits(labels().times()));
    assert!(r.read_labels("/no_labels").unwrap().is_empty());
    let empty = r.read_markers("/no_frames").unwrap();
    assert!(empty.is_empty());
    assert_eq!(empty.names(), ["a"]);

    assert_eq!(
        r.channel_names("/arm").unwrap(),
        Some(vec!["x".to_owned(), "y".to_owned(), "z".to_owned()])
    );
    assert_eq!(r.channel_names("/wide").unwrap(), None);
    assert_eq!(r.kind("/arm").unwrap(), Some("trajectory"));
    assert_eq!(r.kind("/markers").unwrap(), Some("markers"));
    assert_eq!(r.kind("/labels").unwrap(), Some("labels"));
    assert_eq!(r.message_count("/arm").unwrap(), 40);
    assert_eq!(r.message_count("/markers").unwrap(), 12);
    assert_eq!(r.message_count("/no_labels").unwrap(), 0);
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["take.mcap"]);
}

#[test]
fn file_and_memory_writers_produce_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("same.mcap");
    let mut w = McapWriter::create(&path).unwrap();
    write_all(&mut w);
    w.finish().unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), file_bytes());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_trajectories_round_trip_bit_exactly(
        start in -1e6f64..1e6,
        steps in prop::collection::vec(1e-9f64..10.0, 1..30),
        dim in 1usize..6,
        seed_values in prop::collection::vec(any::<f64>(), 200),
    ) {
        let mut times = vec![start];
        for s in &steps {
            let next = times[times.len() - 1] + s;
            prop_assume!(next > times[times.len() - 1]);
            times.push(next);
        }
        let n = times.len();
        let values: Vec<f64> = (0..n * dim)
            .map(|i| {
                let v = seed_values[i % seed_values.len()];
                if v.is_finite() { v } else { i as f64 }
            })
            .collect();
        let tr = Trajectory::new(times, dim, values).unwrap();
        let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
        w.write_trajectory("/t", &tr, None).unwrap();
        let bytes = w.finish().unwrap().into_inner();
        let back = McapReader::from_bytes(&bytes).unwrap().read_trajectory("/t").unwrap();
        prop_assert_eq!(bits(back.times()), bits(tr.times()));
        prop_assert_eq!(bits(back.values()), bits(tr.values()));
    }
}

// ---------------------------------------------------------------------------------------
// Compatibility with the plain mcap reader
// ---------------------------------------------------------------------------------------

#[test]
fn plain_mcap_reader_sees_json_channels_with_json_schemas() {
    let bytes = file_bytes();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, 40 + 12 + 5 + 4 + 1);
    assert_eq!(stats.channel_count, 7);
    assert_eq!(stats.schema_count, 3);
    assert!(!summary.chunk_indexes.is_empty());
    for idx in &summary.chunk_indexes {
        assert_eq!(idx.compression, "");
    }

    let mut per_topic: BTreeMap<String, Vec<serde_json::Value>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let ch = &m.channel;
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(ch.message_encoding, "json");
        assert_eq!(schema.encoding, "jsonschema");
        let schema_json: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(schema_json["type"], "object");
        let kind = ch.metadata["oac_kind"].as_str();
        let expected_name = match kind {
            "trajectory" => "oac.TrajectorySample",
            "markers" => "oac.MarkerFrame",
            "labels" => "oac.Label",
            other => panic!("kind {other}"),
        };
        assert_eq!(schema.name, expected_name);
        assert_eq!(schema_json["title"], expected_name);
        let msg: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        // Every field the message has is declared in the schema.
        for key in msg.as_object().unwrap().keys() {
            assert!(schema_json["properties"].get(key).is_some(), "{key}");
        }
        // log_time = t in ns, clamped at 0 (default origin 0 s).
        let t = msg["t"].as_f64().unwrap();
        let expected = if t <= 0.0 {
            0
        } else {
            (t * 1e9).round() as u64
        };
        assert_eq!(m.log_time, expected, "t = {t}");
        assert_eq!(m.publish_time, m.log_time);
        per_topic.entry(ch.topic.clone()).or_default().push(msg);
    }

    let arm_msgs = &per_topic["/arm"];
    assert_eq!(arm_msgs.len(), 40);
    assert_eq!(arm_msgs[0]["t"], -1.25);
    assert_eq!(arm_msgs[0]["values"].as_array().unwrap().len(), 3);
    // Missing markers are omitted; present ones are named.
    let frames = &per_topic["/markers"];
    let names = |i: usize| -> Vec<&str> {
        frames[i]["markers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["name"].as_str().unwrap())
            .collect()
    };
    assert_eq!(names(0), ["hand", "elbow", "shoulder"]);
    assert_eq!(names(1), ["elbow", "shoulder"]);
    assert_eq!(names(2), ["hand"]);
    assert!(names(3).is_empty());
    assert_eq!(
        frames[0]["markers"][1]["position"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    assert_eq!(per_topic["/labels"][1]["label"], "grasp \"firmly\"");
    assert!(!per_topic.contains_key("/no_labels"));

    let arm_channel = summary
        .channels
        .values()
        .find(|c| c.topic == "/arm")
        .unwrap();
    assert_eq!(arm_channel.metadata["dim"], "3");
    assert_eq!(arm_channel.metadata["channel_names"], r#"["x","y","z"]"#);
    assert_eq!(arm_channel.metadata["oac_format"], "1");
    assert_eq!(arm_channel.metadata["log_time_origin_s"], "0");
    let marker_channel = summary
        .channels
        .values()
        .find(|c| c.topic == "/markers")
        .unwrap();
    assert_eq!(
        marker_channel.metadata["marker_names"],
        r#"["hand","elbow","shoulder"]"#
    );
}

#[test]
fn time_origin_shifts_log_time_only() {
    let tr = Trajectory::new(vec![-2.0, -0.5, 0.25], 1, vec![1.0, 2.0, 3.0]).unwrap();
    let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
    w.set_time_origin(-2.0).unwrap();
    assert_eq!(w.time_origin(), -2.0);
    w.write_trajectory("/t", &tr, None).unwrap();
    // Too late: an error, and the writer keeps what it has.
    assert!(matches!(
        w.set_time_origin(0.0),
        Err(Error::InvalidParameter { .. })
    ));
    assert_eq!(w.time_origin(), -2.0);
    let bytes = w.finish().unwrap().into_inner();
    let log_times: Vec<u64> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap().log_time)
        .collect();
    assert_eq!(log_times, [0, 1_500_000_000, 2_250_000_000]);
    assert_eq!(
        McapReader::from_bytes(&bytes)
            .unwrap()
            .read_trajectory("/t")
            .unwrap(),
        tr
    );
    let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
    assert!(w.set_time_origin(f64::NAN).is_err());
    assert_eq!(w.time_origin(), 0.0);
}

// ---------------------------------------------------------------------------------------
// Integrity: truncation and corruption
// ---------------------------------------------------------------------------------------

#[test]
fn every_truncation_is_rejected() {
    let bytes = file_bytes();
    assert!(bytes.len() < 40_000, "{} bytes", bytes.len());
    let original = read_everything(&bytes).unwrap();
    assert!(!original.is_empty());
    for len in 0..bytes.len() {
        let r = read_everything(&bytes[..len]);
        assert!(
            r.is_err(),
            "truncation to {len} of {} bytes accepted",
            bytes.len()
        );
    }
    // Appended garbage is rejected too.
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(McapReader::from_bytes(&longer).is_err());
}

#[test]
fn truncating_a_multi_chunk_file_is_rejected() {
    // More than one 1 MiB chunk.
    let n = 30_000;
    let times: Vec<f64> = (0..n).map(|i| f64::from(i) * 1e-3 - 3.0).collect();
    let values: Vec<f64> = (0..n * 4).map(|i| (f64::from(i) * 0.37).sin()).collect();
    let big = Trajectory::new(times, 4, values).unwrap();
    let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
    w.write_trajectory("/big", &big, None).unwrap();
    w.write_labels("/labels", &labels()).unwrap();
    let bytes = w.finish().unwrap().into_inner();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() >= 2,
        "{:?}",
        summary.chunk_indexes.len()
    );
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(r.read_trajectory("/big").unwrap(), big);

    let len = bytes.len();
    let mut cuts: Vec<usize> = (0..200).map(|i| i * len / 200).collect();
    cuts.extend([
        1,
        7,
        8,
        9,
        16,
        40,
        len - 1,
        len - 8,
        len - 9,
        len - 29,
        len - 37,
    ]);
    for idx in &summary.chunk_indexes {
        let start = idx.chunk_start_offset as usize;
        let end = start + idx.chunk_length as usize;
        cuts.extend([start, start + 1, end - 1, end, end + 1]);
    }
    for cut in cuts {
        assert!(
            McapReader::from_bytes(&bytes[..cut]).is_err(),
            "truncation to {cut} of {len} accepted"
        );
    }
}

#[test]
fn every_single_byte_corruption_is_rejected() {
    let bytes = file_bytes();
    let mut damaged = bytes.clone();
    for at in 0..bytes.len() {
        for flip in [0x01u8, 0x80, 0xFF] {
            damaged[at] ^= flip;
            let r = read_everything(&damaged);
            assert!(r.is_err(), "flip {flip:#04x} at byte {at} accepted");
            damaged[at] ^= flip;
        }
    }
    assert_eq!(damaged, bytes);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Scattered damage: never a panic; anything accepted must equal the original.
    #[test]
    fn random_damage_never_panics_nor_changes_values(
        edits in prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let bytes = file_bytes();
        let original = read_everything(&bytes).unwrap();
        let mut damaged = bytes.clone();
        for (at, flip) in &edits {
            let i = at.index(damaged.len());
            damaged[i] ^= flip;
        }
        if truncate {
            damaged.truncate(cut.index(damaged.len()));
        }
        if let Ok(got) = read_everything(&damaged) {
            prop_assert_eq!(got, original);
        }
    }
}

// ---------------------------------------------------------------------------------------
// Wrong content
// ---------------------------------------------------------------------------------------

#[test]
fn wrong_type_missing_topic_and_garbage_are_errors() {
    let r = McapReader::from_bytes(file_bytes()).unwrap();
    for e in [
        r.read_markers("/arm").unwrap_err(),
        r.read_labels("/arm").unwrap_err(),
        r.read_trajectory("/markers").unwrap_err(),
        r.read_trajectory("/labels").unwrap_err(),
        r.channel_names("/labels").unwrap_err(),
    ] {
        match e {
            Error::MalformedContent { topic, reason } => {
                assert!(topic == "/arm" || topic == "/markers" || topic == "/labels");
                assert!(reason.contains("oac_kind"), "{reason}");
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    match r.read_trajectory("/nope") {
        Err(Error::MissingTopic { topic, present }) => {
            assert_eq!(topic, "/nope");
            assert_eq!(present, r.topics());
            assert_eq!(present.len(), 7);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(matches!(r.kind("/nope"), Err(Error::MissingTopic { .. })));

    assert!(matches!(
        McapReader::from_bytes(b"not an mcap file at all, just some text bytes here ...."),
        Err(Error::Mcap(_))
    ));
    assert!(McapReader::from_bytes([]).is_err());
    assert!(McapReader::from_bytes(mcap::MAGIC).is_err());
    let dir = tempfile::tempdir().unwrap();
    assert!(matches!(
        McapReader::open(dir.path().join("absent.mcap")),
        Err(Error::Io { .. })
    ));
    let text = dir.path().join("text.mcap");
    std::fs::write(&text, "hello").unwrap();
    assert!(McapReader::open(&text).is_err());
}

/// One channel for [`plain_file`]: topic, schema name, metadata, messages.
type PlainChannel<'a> = (&'a str, &'a str, &'a [(&'a str, &'a str)], &'a [&'a str]);

/// A file written with the plain mcap writer.
fn plain_file(channels: &[PlainChannel<'_>], options: mcap::WriteOptions) -> Vec<u8> {
    let mut w = options.create(Cursor::new(Vec::new())).unwrap();
    for (topic, schema_name, metadata, messages) in channels {
        let schema = w.add_schema(schema_name, "jsonschema", b"{}").unwrap();
        let metadata: BTreeMap<String, String> = metadata
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let ch = w.add_channel(schema, topic, "json", &metadata).unwrap();
        for (i, m) in messages.iter().enumerate() {
            let header = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: i as u32,
                log_time: i as u64,
                publish_time: i as u64,
            };
            w.write_to_known_channel(&header, m.as_bytes()).unwrap();
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

const TRAJ_META: &[(&str, &str)] = &[
    ("oac_kind", "trajectory"),
    ("oac_format", "1"),
    ("dim", "2"),
];

fn uncompressed() -> mcap::WriteOptions {
    mcap::WriteOptions::new().compression(None)
}

#[test]
fn malformed_messages_name_topic_and_message() {
    let ok = r#"{"t":0.0,"values":[1.0,2.0]}"#;
    let cases: &[(&str, &str)] = &[
        (r#"{"t":1.0,"values":[1.0]}"#, "holds 1 numbers"),
        (r#"{"t":1.0,"values":[1.0,"x"]}"#, "values[1]"),
        (r#"{"values":[1.0,2.0]}"#, "missing field \"t\""),
        (r#"{"t":"1","values":[1.0,2.0]}"#, "not a number"),
        (r#"{"t":1.0,"values":[1.0,2.0]"#, "invalid JSON"),
        (r#"[1.0]"#, "not an object"),
        (r#"{"t":1.0,"values":[1.0,1e999]}"#, "out of range"),
        (r#"{"t":1.0,"t":2.0,"values":[1.0,2.0]}"#, "duplicate key"),
    ];
    for (bad, expect) in cases {
        let bytes = plain_file(
            &[("/j", "oac.TrajectorySample", TRAJ_META, &[ok, bad])],
            uncompressed(),
        );
        let r = McapReader::from_bytes(&bytes).unwrap();
        match r.read_trajectory("/j") {
            Err(Error::MalformedContent { topic, reason }) => {
                assert_eq!(topic, "/j");
                assert!(reason.starts_with("message 1 "), "{reason}");
                assert!(reason.contains(expect), "{reason} lacks {expect}");
            }
            other => panic!("{bad}: unexpected {other:?}"),
        }
    }
    // Time order is validated by the constructor.
    let bytes = plain_file(
        &[(
            "/j",
            "oac.TrajectorySample",
            TRAJ_META,
            &[ok, r#"{"t":-1.0,"values":[1.0,2.0]}"#],
        )],
        uncompressed(),
    );
    match McapReader::from_bytes(&bytes)
        .unwrap()
        .read_trajectory("/j")
    {
        Err(Error::MalformedContent { reason, .. }) => {
            assert!(reason.contains("increase"), "{reason}")
        }
        other => panic!("unexpected {other:?}"),
    }
    // An extra field is tolerated; a valid plain-written file reads.
    let bytes = plain_file(
        &[(
            "/j",
            "oac.TrajectorySample",
            TRAJ_META,
            &[ok, r#"{"t":1.0,"values":[3.0,4.0],"note":"x"}"#],
        )],
        uncompressed(),
    );
    let tr = McapReader::from_bytes(&bytes)
        .unwrap()
        .read_trajectory("/j")
        .unwrap();
    assert_eq!(tr.values(), &[1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn malformed_marker_and_label_messages() {
    let meta: &[(&str, &str)] = &[
        ("oac_kind", "markers"),
        ("oac_format", "1"),
        ("marker_names", r#"["a","b"]"#),
    ];
    let cases: &[(&str, &str)] = &[
        (
            r#"{"t":0,"markers":[{"name":"c","position":[1,2,3]}]}"#,
            "not in",
        ),
        (
            r#"{"t":0,"markers":[{"name":"a","position":[1,2,3]},{"name":"a","position":[1,2,3]}]}"#,
            "twice",
        ),
        (
            r#"{"t":0,"markers":[{"name":"a","position":[1,2]}]}"#,
            "not 3",
        ),
        (
            r#"{"t":0,"markers":[{"name":"a","position":null}]}"#,
            "not an array",
        ),
        (r#"{"t":0,"markers":[7]}"#, "not an object"),
    ];
    for (bad, expect) in cases {
        let bytes = plain_file(&[("/m", "oac.MarkerFrame", meta, &[bad])], uncompressed());
        match McapReader::from_bytes(&bytes).unwrap().read_markers("/m") {
            Err(Error::MalformedContent { topic, reason }) => {
                assert_eq!(topic, "/m");
                assert!(reason.starts_with("message 0 "), "{reason}");
                assert!(reason.contains(expect), "{reason} lacks {expect}");
            }
            other => panic!("{bad}: unexpected {other:?}"),
        }
    }
    // Any order of markers is accepted; unlisted markers are missing.
    let bytes = plain_file(
        &[(
            "/m",
            "oac.MarkerFrame",
            meta,
            &[r#"{"t":0.5,"markers":[{"name":"b","position":[1,2,3]}]}"#],
        )],
        uncompressed(),
    );
    let m = McapReader::from_bytes(&bytes)
        .unwrap()
        .read_markers("/m")
        .unwrap();
    assert_eq!(
        m.frame(0).unwrap(),
        &[None, Some(Point3::new(1.0, 2.0, 3.0))]
    );

    let label_meta: &[(&str, &str)] = &[("oac_kind", "labels"), ("oac_format", "1")];
    let bytes = plain_file(
        &[("/l", "oac.Label", label_meta, &[r#"{"t":0,"label":3}"#])],
        uncompressed(),
    );
    match McapReader::from_bytes(&bytes).unwrap().read_labels("/l") {
        Err(Error::MalformedContent { reason, .. }) => {
            assert!(reason.contains("not a string"), "{reason}")
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn foreign_channels_and_metadata_are_rejected_by_kind() {
    let ok: &[&str] = &[r#"{"t":0.0,"values":[1.0,2.0]}"#];
    let no_kind: &[(&str, &str)] = &[("dim", "2")];
    let bad_dim: &[(&str, &str)] = &[
        ("oac_kind", "trajectory"),
        ("oac_format", "1"),
        ("dim", "zero"),
    ];
    let future: &[(&str, &str)] = &[
        ("oac_kind", "trajectory"),
        ("oac_format", "2"),
        ("dim", "2"),
    ];
    let bytes = plain_file(
        &[
            ("/foreign", "oac.TrajectorySample", no_kind, ok),
            ("/schema", "other.Schema", TRAJ_META, ok),
            ("/dim", "oac.TrajectorySample", bad_dim, ok),
            ("/future", "oac.TrajectorySample", future, ok),
        ],
        uncompressed(),
    );
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(r.kind("/foreign").unwrap(), None);
    for (topic, expect) in [
        ("/foreign", "oac_kind"),
        ("/schema", "schema"),
        ("/dim", "dim"),
        ("/future", "oac_format"),
    ] {
        match r.read_trajectory(topic) {
            Err(Error::MalformedContent { topic: t, reason }) => {
                assert_eq!(t, topic);
                assert!(reason.contains(expect), "{reason}");
            }
            other => panic!("{topic}: unexpected {other:?}"),
        }
    }
}

#[test]
fn files_without_crcs_or_summary_are_rejected() {
    let ok: &[&str] = &[r#"{"t":0.0,"values":[1.0,2.0]}"#];
    let channels = [("/j", "oac.TrajectorySample", TRAJ_META, ok)];
    assert!(McapReader::from_bytes(plain_file(&channels, uncompressed())).is_ok());
    for options in [
        uncompressed().calculate_data_section_crc(false),
        uncompressed().calculate_summary_section_crc(false),
        uncompressed().emit_statistics(false),
        uncompressed()
            .emit_statistics(false)
            .emit_summary_offsets(false)
            .emit_chunk_indexes(false)
            .emit_message_indexes(false)
            .repeat_channels(false)
            .repeat_schemas(false),
    ] {
        let bytes = plain_file(&channels, options.clone());
        assert!(
            matches!(
                McapReader::from_bytes(&bytes),
                Err(Error::MalformedContent { .. })
            ),
            "{options:?}"
        );
    }
    // Unchunked files are fine.
    let bytes = plain_file(&channels, uncompressed().use_chunks(false));
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(r.read_trajectory("/j").unwrap().values(), &[1.0, 2.0]);
}

/// Builds a complete MCAP byte by byte with valid data and summary CRCs around the given
/// data-section records.
fn crafted_file(data_records: &[u8]) -> Vec<u8> {
    crafted_file_with_summary(data_records, &[])
}

/// Like [`crafted_file`], with `summary_records` after the statistics record.
fn crafted_file_with_summary(data_records: &[u8], summary_records: &[u8]) -> Vec<u8> {
    fn record(op: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![op];
        r.extend_from_slice(&(body.len() as u64).to_le_bytes());
        r.extend_from_slice(body);
        r
    }
    let mut f = mcap::MAGIC.to_vec();
    let mut header = Vec::new();
    header.extend_from_slice(&0u32.to_le_bytes()); // profile ""
    header.extend_from_slice(&4u32.to_le_bytes());
    header.extend_from_slice(b"test");
    f.extend(record(0x01, &header));
    f.extend_from_slice(data_records);
    let crc = crc32(&f);
    f.extend(record(0x0F, &crc.to_le_bytes()));
    let summary_start = f.len() as u64;
    let mut stats = Vec::new();
    stats.extend_from_slice(&0u64.to_le_bytes()); // messages
    stats.extend_from_slice(&0u16.to_le_bytes()); // schemas
    stats.extend_from_slice(&0u32.to_le_bytes()); // channels
    stats.extend_from_slice(&0u32.to_le_bytes()); // attachments
    stats.extend_from_slice(&0u32.to_le_bytes()); // metadata
    stats.extend_from_slice(&1u32.to_le_bytes()); // chunks
    stats.extend_from_slice(&0u64.to_le_bytes()); // start
    stats.extend_from_slice(&0u64.to_le_bytes()); // end
    stats.extend_from_slice(&0u32.to_le_bytes()); // empty channel message counts
    f.extend(record(0x0B, &stats));
    f.extend_from_slice(summary_records);
    f.push(0x02);
    f.extend_from_slice(&20u64.to_le_bytes());
    f.extend_from_slice(&summary_start.to_le_bytes());
    f.extend_from_slice(&0u64.to_le_bytes());
    let crc = crc32(&f[summary_start as usize..]);
    f.extend_from_slice(&crc.to_le_bytes());
    f.extend_from_slice(mcap::MAGIC);
    f
}

fn chunk(compression: &str, records: &[u8], crc: u32) -> Vec<u8> {
    let mut body = Vec::new();
    body.extend_from_slice(&0u64.to_le_bytes()); // message start time
    body.extend_from_slice(&0u64.to_le_bytes()); // message end time
    body.extend_from_slice(&(records.len() as u64).to_le_bytes()); // uncompressed size
    body.extend_from_slice(&crc.to_le_bytes());
    body.extend_from_slice(&(compression.len() as u32).to_le_bytes());
    body.extend_from_slice(compression.as_bytes());
    body.extend_from_slice(&(records.len() as u64).to_le_bytes()); // compressed size
    body.extend_from_slice(records);
    let mut r = vec![0x06];
    r.extend_from_slice(&(body.len() as u64).to_le_bytes());
    r.extend(body);
    r
}

#[test]
fn crafted_files_are_errors_not_panics() {
    // The crafting is right: an empty data section reads as a file without topics.
    let empty = crafted_file(&[]);
    assert!(McapReader::from_bytes(&empty).unwrap().topics().is_empty());

    // A compressed chunk: mcap is built without codecs.
    let records = [0u8; 16];
    let zstd = crafted_file(&chunk("zstd", &records, crc32(&records)));
    match McapReader::from_bytes(&zstd) {
        Err(Error::Mcap(mcap::McapError::UnsupportedCompression(name))) => assert_eq!(name, "zstd"),
        other => panic!("unexpected {other:?}"),
    }

    // A record inside a chunk that claims to run past the chunk (valid CRCs throughout;
    // this makes mcap 0.26's linear reader underflow), with or without a chunk CRC.
    let mut inner = vec![0x05];
    inner.extend_from_slice(&100u64.to_le_bytes());
    inner.extend_from_slice(&[0u8; 4]);
    for crc in [crc32(&inner), 0] {
        let mut data = chunk("", &inner, crc);
        // A private record after the chunk, so the bogus length stays within the file.
        data.push(0x80);
        data.extend_from_slice(&200u64.to_le_bytes());
        data.extend_from_slice(&[0u8; 200]);
        match McapReader::from_bytes(crafted_file(&data)) {
            Err(Error::MalformedContent { reason, .. }) => {
                assert!(reason.contains("runs past"), "{reason}")
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    // An attachment in the summary section whose body is too short for its CRC (makes
    // mcap 0.26's record parser slice out of order).
    let mut attachment = vec![0x09];
    attachment.extend_from_slice(&32u64.to_le_bytes());
    attachment.extend_from_slice(&[0u8; 32]);
    match McapReader::from_bytes(crafted_file_with_summary(&[], &attachment)) {
        Err(Error::MalformedContent { reason, .. }) => {
            assert!(reason.contains("summary section"), "{reason}")
        }
        other => panic!("unexpected {other:?}"),
    }

    // A chunk whose compressed size exceeds the file.
    let mut huge = chunk("", &[], 0);
    let at = 1 + 8 + 8 + 8 + 8 + 4 + 4; // compressed size field
    huge[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(McapReader::from_bytes(crafted_file(&huge)).is_err());

    // A message before any channel.
    let mut msg = Vec::new();
    msg.extend_from_slice(&1u16.to_le_bytes());
    msg.extend_from_slice(&0u32.to_le_bytes());
    msg.extend_from_slice(&0u64.to_le_bytes());
    msg.extend_from_slice(&0u64.to_le_bytes());
    let mut rec = vec![0x05];
    rec.extend_from_slice(&(msg.len() as u64).to_le_bytes());
    rec.extend(msg);
    assert!(McapReader::from_bytes(crafted_file(&rec)).is_err());
}

// ---------------------------------------------------------------------------------------
// Writer errors and atomic replacement
// ---------------------------------------------------------------------------------------

#[test]
fn writer_rejects_repeated_topics_and_bad_channel_names() {
    let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
    w.write_trajectory("/a", &arm(), None).unwrap();
    match w.write_labels("/a", &labels()) {
        Err(Error::DuplicateName { name, .. }) => assert_eq!(name, "/a"),
        other => panic!("unexpected {other:?}"),
    }
    assert!(matches!(
        w.write_trajectory("/b", &arm(), Some(&["x", "y"])),
        Err(Error::DimensionMismatch {
            expected: 3,
            got: 2,
            ..
        })
    ));
    assert!(matches!(
        w.write_trajectory("/b", &arm(), Some(&["x", "y", "x"])),
        Err(Error::DuplicateName { .. })
    ));
    assert!(matches!(
        w.write_markers("", &markers()),
        Err(Error::Empty { .. })
    ));
    // The rejected calls wrote nothing: the writer still works.
    w.write_trajectory("/b", &arm(), Some(&["x", "y", "z"]))
        .unwrap();
    let bytes = w.finish().unwrap().into_inner();
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(r.topics(), ["/a", "/b"]);
    assert_eq!(r.read_trajectory("/b").unwrap(), arm());
}

/// A sink that fails once `limit` bytes have been written.
struct FailingSink {
    inner: Cursor<Vec<u8>>,
    limit: u64,
}

impl Write for FailingSink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.inner.position() + buf.len() as u64 > self.limit {
            return Err(io::Error::other("disk full"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl Seek for FailingSink {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn failing_sinks_give_errors_not_panics() {
    let full = file_bytes().len() as u64;
    let mut failures = 0;
    for limit in (0..full + 8).step_by(97).chain([full - 1, full]) {
        let attempt = (|| -> oac_core::Result<Vec<u8>> {
            let sink = FailingSink {
                inner: Cursor::new(Vec::new()),
                limit,
            };
            let mut w = McapWriter::new(sink)?;
            write_all_fallible(&mut w)?;
            Ok(w.finish()?.inner.into_inner())
        })();
        match attempt {
            Ok(bytes) => assert_eq!(
                read_everything(&bytes).unwrap(),
                read_everything(&file_bytes()).unwrap()
            ),
            Err(_) => failures += 1,
        }
    }
    assert!(failures > 10);
}

fn write_all_fallible<W: Write + Seek>(w: &mut McapWriter<W>) -> oac_core::Result<()> {
    w.write_trajectory("/arm", &arm(), Some(&["x", "y", "z"]))?;
    w.write_markers("/markers", &markers())?;
    w.write_labels("/labels", &labels())?;
    w.write_trajectory("/wide", &wide(), None)?;
    w.write_trajectory("/single", &single(), None)?;
    w.write_labels("/no_labels", &LabelSequence::new(vec![], vec![])?)?;
    w.write_markers("/no_frames", &MarkerSet::new(vec!["a".into()])?)?;
    Ok(())
}

fn dir_entries(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

#[test]
fn existing_file_survives_a_writer_dropped_without_finish() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.mcap");
    std::fs::write(&path, b"precious").unwrap();
    {
        let mut w = McapWriter::create(&path).unwrap();
        w.write_trajectory("/arm", &arm(), None).unwrap();
        // A temporary file exists beside the destination while writing.
        let names = dir_entries(dir.path());
        assert_eq!(names.len(), 2, "{names:?}");
        assert!(
            names.iter().any(|n| n.starts_with(".keep.mcap.tmp-")),
            "{names:?}"
        );
        assert!(format!("{w:?}").contains("/arm"));
    }
    assert_eq!(std::fs::read(&path).unwrap(), b"precious");
    assert_eq!(dir_entries(dir.path()), ["keep.mcap"]);

    // A finished writer replaces it.
    let mut w = McapWriter::create(&path).unwrap();
    w.write_labels("/labels", &labels()).unwrap();
    w.finish().unwrap();
    assert_eq!(
        McapReader::open(&path)
            .unwrap()
            .read_labels("/labels")
            .unwrap(),
        labels()
    );
    assert_eq!(dir_entries(dir.path()), ["keep.mcap"]);
}

#[test]
fn failed_finish_leaves_the_destination_and_no_temporary_file() {
    // The destination is a non-empty directory, so the final rename fails.
    let dir = tempfile::tempdir().unwrap();
    let dest = dir.path().join("taken");
    std::fs::create_dir(&dest).unwrap();
    std::fs::write(dest.join("inside.txt"), b"keep me").unwrap();
    let mut w = McapWriter::create(&dest).unwrap();
    w.write_trajectory("/arm", &arm(), None).unwrap();
    match w.finish() {
        Err(Error::Io { path, .. }) => assert_eq!(path, dest),
        other => panic!("unexpected {:?}", other.map(|_| ())),
    }
    assert_eq!(std::fs::read(dest.join("inside.txt")).unwrap(), b"keep me");
    assert_eq!(dir_entries(dir.path()), ["taken"]);
}

#[test]
fn create_reports_unusable_paths() {
    let dir = tempfile::tempdir().unwrap();
    assert!(matches!(
        McapWriter::create(dir.path().join("missing_dir").join("x.mcap")),
        Err(Error::Io { .. })
    ));
    assert!(matches!(
        McapWriter::create(dir.path().join("..")),
        Err(Error::Io { .. })
    ));
    // Two writers to the same destination do not share a temporary file.
    let path = dir.path().join("twice.mcap");
    let mut a = McapWriter::create(&path).unwrap();
    let mut b = McapWriter::create(&path).unwrap();
    a.write_labels("/a", &labels()).unwrap();
    b.write_labels("/b", &labels()).unwrap();
    a.finish().unwrap();
    b.finish().unwrap();
    assert_eq!(McapReader::open(&path).unwrap().topics(), ["/b"]);
    assert_eq!(dir_entries(dir.path()), ["twice.mcap"]);
}
