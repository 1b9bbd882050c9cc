#![allow(clippy::unwrap_used)]
//! Public API tests of the caller-defined `messages` kind of `oac_core::mcap_io`
//! (`McapWriter::write_messages`, `McapReader::read_messages`): bit-exact round trips, the
//! message layout, mixing with the built-in kinds, and the errors of writer and reader.

use std::collections::BTreeMap;
use std::io::Cursor;

use oac_core::{Error, LabelSequence, McapReader, McapWriter, Trajectory};
use serde::{Deserialize, Serialize};

// ---------------------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------------------

/// One frame of stereo contours with awkward floats.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Frame {
    left: Vec<[f64; 2]>,
    right: Vec<[f64; 2]>,
    score: f64,
    id: u64,
    note: Option<String>,
}

const SCHEMA_NAME: &str = "test.Frame";

const SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "test.Frame",
  "type": "object",
  "properties": {
    "t": { "type": "number" },
    "left": { "type": "array", "items": { "type": "array", "items": { "type": "number" } } },
    "right": { "type": "array", "items": { "type": "array", "items": { "type": "number" } } },
    "score": { "type": "number" },
    "id": { "type": "integer" },
    "note": { "type": ["string", "null"] }
  },
  "required": ["t", "left", "right", "score", "id"]
}"#;

fn frames() -> Vec<(f64, Frame)> {
    let awkward = [
        0.1 + 0.2,
        1e-300,
        -0.0,
        5e-324,
        f64::MAX,
        -f64::MIN_POSITIVE,
        1.0 / 3.0,
        -123_456_789.987_654_33,
    ];
    (0..9u32)
        .map(|i| {
            let k = f64::from(i);
            let n = i as usize;
            let t = -1.25 + k / 7.0;
            // Variable lengths, including empty contours.
            let left = (0..n % 4)
                .map(|j| [awkward[j] * (k + 1.0), awkward[(j + n) % 8]])
                .collect();
            let right = (0..(n * 3) % 5)
                .map(|j| [awkward[(j + 3) % 8], -(k + j as f64) / 3.0])
                .collect();
            let frame = Frame {
                left,
                right,
                score: awkward[n % 8],
                id: u64::MAX - u64::from(i),
                note: (i % 2 == 0).then(|| format!("frame \"{i}\" é\n")),
            };
            (t, frame)
        })
        .collect()
}

fn arm() -> Trajectory {
    Trajectory::new(
        vec![-0.5, 0.1 + 0.2, 1.0],
        2,
        vec![0.1, -0.0, 1e-300, 2.0, 3.0, 4.0],
    )
    .unwrap()
}

fn new_writer() -> McapWriter<Cursor<Vec<u8>>> {
    McapWriter::new(Cursor::new(Vec::new())).unwrap()
}

fn finish(w: McapWriter<Cursor<Vec<u8>>>) -> Vec<u8> {
    w.finish().unwrap().into_inner()
}

/// Every float of a frame as bits, for bit-exact comparison (`-0.0 == 0.0` otherwise).
fn frame_bits(f: &Frame) -> Vec<u64> {
    f.left
        .iter()
        .chain(&f.right)
        .flatten()
        .chain([&f.score])
        .map(|x| x.to_bits())
        .collect()
}

fn assert_frames_identical(a: &[(f64, Frame)], b: &[(f64, Frame)]) {
    assert_eq!(a, b);
    for ((ta, fa), (tb, fb)) in a.iter().zip(b) {
        assert_eq!(ta.to_bits(), tb.to_bits());
        assert_eq!(frame_bits(fa), frame_bits(fb));
    }
}

/// A file holding `/frames` (the fixture) and `/arm` (a trajectory).
fn mixed_file() -> Vec<u8> {
    let mut w = new_writer();
    w.write_messages("/frames", SCHEMA_NAME, SCHEMA, &frames())
        .unwrap();
    w.write_trajectory("/arm", &arm(), Some(&["x", "y"]))
        .unwrap();
    finish(w)
}

/// Expects `Error::MalformedContent` on `topic` whose reason contains `expect`.
fn assert_malformed<T: std::fmt::Debug>(result: oac_core::Result<T>, topic: &str, expect: &str) {
    match result {
        Err(Error::MalformedContent { topic: t, reason }) => {
            assert_eq!(t, topic, "{reason}");
            assert!(reason.contains(expect), "{reason:?} lacks {expect:?}");
        }
        other => panic!("expected MalformedContent ({expect}), got {other:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// Round trips and layout
// ---------------------------------------------------------------------------------------

#[test]
fn messages_round_trip_bit_exactly_beside_other_kinds() {
    let bytes = mixed_file();
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(r.topics(), ["/frames", "/arm"]);
    assert_eq!(r.kind("/frames").unwrap(), Some("messages"));
    assert_eq!(r.kind("/arm").unwrap(), Some("trajectory"));
    assert_eq!(r.message_count("/frames").unwrap(), 9);

    let read: Vec<(f64, Frame)> = r.read_messages("/frames", SCHEMA_NAME).unwrap();
    assert_frames_identical(&read, &frames());
    // -0.0 keeps its sign.
    assert!(read
        .iter()
        .any(|(_, f)| f.score.to_bits() == (-0.0f64).to_bits()));

    let tr = r.read_trajectory("/arm").unwrap();
    assert_eq!(tr, arm());
    assert_eq!(tr.values()[1].to_bits(), (-0.0f64).to_bits());
    assert_eq!(r.channel_names("/arm").unwrap().unwrap(), ["x", "y"]);
}

#[test]
fn message_layout_schema_and_metadata_as_documented() {
    let bytes = mixed_file();
    let mut seen = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic != "/frames" {
            continue;
        }
        let ch = &m.channel;
        assert_eq!(ch.message_encoding, "json");
        assert_eq!(ch.metadata["oac_kind"], "messages");
        assert_eq!(ch.metadata["oac_format"], "1");
        assert_eq!(ch.metadata["log_time_origin_s"], "0");
        assert_eq!(ch.metadata.len(), 3);
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(schema.name, SCHEMA_NAME);
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(&schema.data[..], SCHEMA.as_bytes());

        let (t, frame) = &frames()[seen];
        assert_eq!(m.sequence, seen as u32);
        let ns = ((t * 1e9).round().max(0.0)) as u64;
        assert_eq!((m.log_time, m.publish_time), (ns, ns));
        // `t` first, then the fields of `Frame` in their serialization order.
        let expected = format!(
            "{{\"t\":{},{}",
            serde_json::to_string(t).unwrap(),
            &serde_json::to_string(frame).unwrap()[1..]
        );
        assert_eq!(std::str::from_utf8(&m.data).unwrap(), expected);
        seen += 1;
    }
    assert_eq!(seen, 9);

    // The first message literally.
    let mut w = new_writer();
    let frame = Frame {
        left: vec![[0.1 + 0.2, 1e-300]],
        right: vec![],
        score: -0.0,
        id: 7,
        note: None,
    };
    w.write_messages("/f", SCHEMA_NAME, SCHEMA, &[(0.25, frame)])
        .unwrap();
    let bytes = finish(w);
    let m = mcap::MessageStream::new(&bytes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    assert_eq!(
        std::str::from_utf8(&m.data).unwrap(),
        r#"{"t":0.25,"left":[[0.30000000000000004,1e-300]],"right":[],"score":-0.0,"id":7,"note":null}"#
    );
}

#[test]
fn empty_objects_maps_and_empty_streams() {
    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Nothing {}

    let mut w = new_writer();
    w.set_time_origin(-10.0).unwrap();
    w.write_messages(
        "/nothing",
        "test.Nothing",
        "{}",
        &[(-1.0, Nothing {}), (2.0, Nothing {})],
    )
    .unwrap();
    let maps = vec![
        (
            0.5,
            BTreeMap::from([("a".to_owned(), 1.5), ("b".to_owned(), -0.0)]),
        ),
        (0.75, BTreeMap::new()),
    ];
    w.write_messages("/maps", "test.Map", r#"{"type":"object"}"#, &maps)
        .unwrap();
    w.write_messages::<Nothing>("/empty", "test.Nothing", "{}", &[])
        .unwrap();
    let bytes = finish(w);

    let data: Vec<String> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| String::from_utf8(m.unwrap().data.into_owned()).unwrap())
        .collect();
    assert_eq!(
        data,
        [
            r#"{"t":-1.0}"#,
            r#"{"t":2.0}"#,
            r#"{"t":0.5,"a":1.5,"b":-0.0}"#,
            r#"{"t":0.75}"#
        ]
    );

    let r = McapReader::from_bytes(&bytes).unwrap();
    let nothing: Vec<(f64, Nothing)> = r.read_messages("/nothing", "test.Nothing").unwrap();
    assert_eq!(nothing, [(-1.0, Nothing {}), (2.0, Nothing {})]);
    let read: Vec<(f64, BTreeMap<String, f64>)> = r.read_messages("/maps", "test.Map").unwrap();
    assert_eq!(read, maps);
    assert_eq!(read[0].1["b"].to_bits(), (-0.0f64).to_bits());
    assert_eq!(r.kind("/empty").unwrap(), Some("messages"));
    assert_eq!(r.message_count("/empty").unwrap(), 0);
    let empty: Vec<(f64, Nothing)> = r.read_messages("/empty", "test.Nothing").unwrap();
    assert!(empty.is_empty());
    // Another type can read the same messages (here: the maps as generic JSON values).
    let values: Vec<(f64, serde_json::Value)> = r.read_messages("/maps", "test.Map").unwrap();
    assert_eq!(values[1].1, serde_json::json!({}));
}

#[test]
fn random_floats_round_trip_bit_exactly() {
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        f64::from_bits(state.wrapping_mul(0x2545_F491_4F6C_DD1D))
    };
    let mut items = Vec::new();
    for i in 0..500 {
        let mut point = || loop {
            let x = next();
            if x.is_finite() {
                break x;
            }
        };
        let left = (0..i % 7).map(|_| [point(), point()]).collect();
        let frame = Frame {
            left,
            right: vec![[point(), point()]],
            score: point(),
            id: i,
            note: None,
        };
        items.push((f64::from(i as u32) * 0.1 - 3.0, frame));
    }
    let mut w = new_writer();
    w.write_messages("/r", SCHEMA_NAME, SCHEMA, &items).unwrap();
    let r = McapReader::from_bytes(finish(w)).unwrap();
    let read: Vec<(f64, Frame)> = r.read_messages("/r", SCHEMA_NAME).unwrap();
    assert_frames_identical(&read, &items);
}

// ---------------------------------------------------------------------------------------
// Writer errors
// ---------------------------------------------------------------------------------------

fn frame() -> Frame {
    Frame {
        left: vec![[1.0, 2.0]],
        right: vec![],
        score: 0.5,
        id: 1,
        note: None,
    }
}

#[test]
fn writer_rejects_bad_time_stamps() {
    let mut w = new_writer();
    let cases = [
        (vec![0.0, 1.0, 1.0], 2, "equal"),
        (vec![0.0, 1.0, 0.5], 2, "decreasing"),
        (vec![-0.0, 0.0], 1, "signed zeros"),
    ];
    for (times, at, what) in cases {
        let items: Vec<(f64, Frame)> = times.iter().map(|&t| (t, frame())).collect();
        match w.write_messages("/f", SCHEMA_NAME, SCHEMA, &items) {
            Err(Error::NonMonotonicTime {
                index,
                previous,
                value,
            }) => {
                assert_eq!(index, at, "{what}");
                assert_eq!(previous.to_bits(), times[at - 1].to_bits(), "{what}");
                assert_eq!(value.to_bits(), times[at].to_bits(), "{what}");
            }
            other => panic!("{what}: unexpected {other:?}"),
        }
    }
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let items = [(0.0, frame()), (bad, frame())];
        match w.write_messages("/f", SCHEMA_NAME, SCHEMA, &items) {
            Err(Error::NonFinite {
                what,
                index: 1,
                value,
            }) => {
                assert_eq!(what, "time stamps");
                assert_eq!(value.to_bits(), bad.to_bits());
            }
            other => panic!("{bad}: unexpected {other:?}"),
        }
    }
    // A NaN first time stamp too.
    assert!(matches!(
        w.write_messages("/f", SCHEMA_NAME, SCHEMA, &[(f64::NAN, frame())]),
        Err(Error::NonFinite { index: 0, .. })
    ));
    // Nothing was written: the topic is still free and the file holds no channel.
    assert_eq!(w.topics().count(), 0);
    w.write_messages("/f", SCHEMA_NAME, SCHEMA, &[(0.0, frame())])
        .unwrap();
    let r = McapReader::from_bytes(finish(w)).unwrap();
    assert_eq!(r.topics(), ["/f"]);
    assert_eq!(r.message_count("/f").unwrap(), 1);
}

#[test]
fn writer_rejects_items_that_are_not_objects_or_have_a_t_field() {
    #[derive(Serialize)]
    struct WithT {
        t: f64,
        x: f64,
    }
    #[derive(Serialize)]
    struct Renamed {
        #[serde(rename = "t")]
        time: f64,
    }
    #[derive(Serialize)]
    struct Flattened {
        a: f64,
        #[serde(flatten)]
        extra: BTreeMap<String, f64>,
    }
    #[derive(Serialize)]
    struct Nested {
        inner: Flattened,
    }
    #[derive(Serialize)]
    struct Unit;
    #[derive(Serialize)]
    enum Choice {
        A(f64),
        B,
    }

    let mut w = new_writer();
    // The first bad item is named by its index.
    let ok = BTreeMap::from([("x".to_owned(), 1.0)]);
    let with_t = BTreeMap::from([("t".to_owned(), 1.0)]);
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, ok.clone()), (1.0, with_t)]),
        "/m",
        "message 1: its JSON has a field \"t\"",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, WithT { t: 0.0, x: 1.0 })]),
        "/m",
        "message 0: its JSON has a field \"t\"",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, Renamed { time: 0.0 })]),
        "/m",
        "field \"t\"",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, 1.5f64)]),
        "/m",
        "message 0: it serializes to `1.5`, not to a JSON object",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, vec![1.0, 2.0])]),
        "/m",
        "serializes to `[1.0,2.0]`",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, "text")]),
        "/m",
        "not to a JSON object",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, None::<Frame>)]),
        "/m",
        "serializes to `null`",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, ())]),
        "/m",
        "not to a JSON object",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, Unit)]),
        "/m",
        "not to a JSON object",
    );
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, Choice::B)]),
        "/m",
        "serializes to `\"B\"`",
    );
    // A long non-object is shortened in the message.
    let long = vec![0.125f64; 100];
    match w.write_messages("/m", "test.M", "{}", &[(0.0, long)]) {
        Err(Error::MalformedContent { reason, .. }) => {
            assert!(reason.contains("…`, not to a JSON object"), "{reason}");
            assert!(reason.len() < 200, "{reason}");
        }
        other => panic!("unexpected {other:?}"),
    }
    // An externally tagged variant is an object; its key is not "t", so it is fine.
    w.write_messages("/choice", "test.Choice", "{}", &[(0.0, Choice::A(1.0))])
        .unwrap();
    // Repeated keys (at any level) would make the file unreadable.
    let dup = Flattened {
        a: 1.0,
        extra: BTreeMap::from([("a".to_owned(), 2.0)]),
    };
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, dup)]),
        "/m",
        "repeats the key \"a\"",
    );
    let nested = Nested {
        inner: Flattened {
            a: 1.0,
            extra: BTreeMap::from([("a".to_owned(), 2.0)]),
        },
    };
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, nested)]),
        "/m",
        "repeats the key \"a\"",
    );
    // A nested "t" is an ordinary field.
    let inner_t = Nested {
        inner: Flattened {
            a: 1.0,
            extra: BTreeMap::from([("t".to_owned(), 2.0)]),
        },
    };
    w.write_messages("/nested", "test.Nested", "{}", &[(0.0, inner_t)])
        .unwrap();
    // A map with keys serde_json cannot write.
    let bad_keys = BTreeMap::from([(vec![1u8], 1.0)]);
    assert_malformed(
        w.write_messages("/m", "test.M", "{}", &[(0.0, bad_keys)]),
        "/m",
        "message 0: cannot serialize it",
    );
    // None of the failures wrote anything.
    assert_eq!(w.topics().collect::<Vec<_>>(), ["/choice", "/nested"]);
    w.write_messages("/m", "test.M", "{}", &[(0.0, ok)])
        .unwrap();
    let r = McapReader::from_bytes(finish(w)).unwrap();
    assert_eq!(r.topics(), ["/choice", "/nested", "/m"]);
    let nested: Vec<(f64, serde_json::Value)> = r.read_messages("/nested", "test.Nested").unwrap();
    assert_eq!(
        nested,
        [(0.0, serde_json::json!({"inner": {"a": 1.0, "t": 2.0}}))]
    );
}

#[test]
fn writer_rejects_bad_schemas_and_topics() {
    let items = [(0.0, frame())];
    let mut w = new_writer();
    assert!(matches!(
        w.write_messages("/f", "", SCHEMA, &items),
        Err(Error::Empty {
            what: "MCAP schema name"
        })
    ));
    for reserved in ["oac.", "oac.Frame", "oac.Label"] {
        assert_malformed(
            w.write_messages("/f", reserved, SCHEMA, &items),
            "/f",
            "reserved",
        );
    }
    for bad in ["", "not json", "[1]", "1", "\"text\"", "null", "{", "{} {}"] {
        assert_malformed(
            w.write_messages("/f", SCHEMA_NAME, bad, &items),
            "/f",
            "the JSON Schema of \"test.Frame\"",
        );
    }
    assert_malformed(
        w.write_messages("/f", SCHEMA_NAME, r#"{"a":1,"a":2}"#, &items),
        "/f",
        "duplicate key",
    );
    assert!(matches!(
        w.write_messages("", SCHEMA_NAME, SCHEMA, &items),
        Err(Error::Empty {
            what: "MCAP topic name"
        })
    ));
    assert_eq!(w.topics().count(), 0);
    // Each topic is written once, whatever its kind.
    w.write_messages("/f", SCHEMA_NAME, SCHEMA, &items).unwrap();
    assert!(matches!(
        w.write_messages("/f", SCHEMA_NAME, SCHEMA, &items),
        Err(Error::DuplicateName { ref name, .. }) if name == "/f"
    ));
    assert!(matches!(
        w.write_trajectory("/f", &arm(), None),
        Err(Error::DuplicateName { .. })
    ));
    w.write_trajectory("/arm", &arm(), None).unwrap();
    assert!(matches!(
        w.write_messages("/arm", SCHEMA_NAME, SCHEMA, &items),
        Err(Error::DuplicateName { .. })
    ));
    // Two topics may share a schema.
    w.write_messages("/g", SCHEMA_NAME, SCHEMA, &items).unwrap();
    let r = McapReader::from_bytes(finish(w)).unwrap();
    assert_eq!(r.topics(), ["/f", "/arm", "/g"]);
    let g: Vec<(f64, Frame)> = r.read_messages("/g", SCHEMA_NAME).unwrap();
    assert_eq!(g, items);
}

// ---------------------------------------------------------------------------------------
// Reader errors
// ---------------------------------------------------------------------------------------

#[test]
fn reader_checks_kind_schema_name_and_topic() {
    let mut w = new_writer();
    w.write_messages("/frames", SCHEMA_NAME, SCHEMA, &frames())
        .unwrap();
    w.write_trajectory("/arm", &arm(), None).unwrap();
    w.write_labels(
        "/labels",
        &LabelSequence::new(vec![0.0], vec!["reach".into()]).unwrap(),
    )
    .unwrap();
    let r = McapReader::from_bytes(finish(w)).unwrap();

    assert_malformed(
        r.read_messages::<Frame>("/frames", "test.Other"),
        "/frames",
        "schema \"test.Frame\" (\"jsonschema\"), expected \"test.Other\"",
    );
    assert_malformed(
        r.read_messages::<Frame>("/frames", ""),
        "/frames",
        "expected \"\"",
    );
    assert_malformed(
        r.read_messages::<Frame>("/arm", SCHEMA_NAME),
        "/arm",
        "expected messages data",
    );
    assert_malformed(
        r.read_messages::<serde_json::Value>("/arm", "oac.TrajectorySample"),
        "/arm",
        "the channel has oac_kind Some(\"trajectory\")",
    );
    assert_malformed(
        r.read_messages::<serde_json::Value>("/labels", "oac.Label"),
        "/labels",
        "expected messages data",
    );
    assert_malformed(
        r.read_trajectory("/frames"),
        "/frames",
        "expected trajectory data (oac_kind \"trajectory\"), the channel has oac_kind Some(\"messages\")",
    );
    assert_malformed(
        r.channel_names("/frames"),
        "/frames",
        "expected trajectory data",
    );
    assert_malformed(
        r.read_markers("/frames"),
        "/frames",
        "expected markers data",
    );
    assert_malformed(r.read_labels("/frames"), "/frames", "expected labels data");
    match r.read_messages::<Frame>("/absent", SCHEMA_NAME) {
        Err(Error::MissingTopic { topic, present }) => {
            assert_eq!(topic, "/absent");
            assert_eq!(present, ["/frames", "/arm", "/labels"]);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert!(matches!(r.kind("/absent"), Err(Error::MissingTopic { .. })));
    // A type that does not match names the message.
    #[derive(Debug, Deserialize)]
    #[allow(dead_code)]
    struct Other {
        width: f64,
    }
    assert_malformed(
        r.read_messages::<Other>("/frames", SCHEMA_NAME),
        "/frames",
        "message 0 (sequence 0, log_time 0 ns): the fields besides \"t\" do not match the message type: missing field `width`",
    );
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Strict {
        left: Vec<[f64; 2]>,
    }
    assert_malformed(
        r.read_messages::<Strict>("/frames", SCHEMA_NAME),
        "/frames",
        "unknown field `id`, expected `left`",
    );
    // `t` is taken out before `T` sees the object, so a strict `T` without `t` reads.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct All {
        left: Vec<[f64; 2]>,
        right: Vec<[f64; 2]>,
        score: f64,
        id: u64,
        note: Option<String>,
    }
    assert_eq!(
        r.read_messages::<All>("/frames", SCHEMA_NAME)
            .unwrap()
            .len(),
        9
    );
}

/// A file with one `messages` channel written by the plain mcap writer.
fn plain_messages_file(metadata: &[(&str, &str)], schema_name: &str, messages: &[&str]) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let schema = w.add_schema(schema_name, "jsonschema", b"{}").unwrap();
    let metadata: BTreeMap<String, String> = metadata
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let ch = w.add_channel(schema, "/m", "json", &metadata).unwrap();
    for (i, m) in messages.iter().enumerate() {
        let header = mcap::records::MessageHeader {
            channel_id: ch,
            sequence: i as u32,
            log_time: i as u64,
            publish_time: i as u64,
        };
        w.write_to_known_channel(&header, m.as_bytes()).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

const META: &[(&str, &str)] = &[("oac_kind", "messages"), ("oac_format", "1")];

#[test]
fn reader_rejects_malformed_messages_naming_topic_and_index() {
    let ok = r#"{"t":0.0,"x":1.0}"#;
    let cases: &[(&str, &str)] = &[
        (r#"{"x":1.0}"#, "missing field \"t\""),
        (r#"{"t":"1","x":1.0}"#, "\"t\" is a string, not a number"),
        (r#"{"t":null,"x":1.0}"#, "not a number"),
        (r#"{"t":0.0,"x":1.0}"#, "does not follow 0 s"),
        (
            r#"{"t":-1.0,"x":1.0}"#,
            "time stamps must increase strictly",
        ),
        (r#"{"t":1e999,"x":1.0}"#, "out of range"),
        (r#"{"t":1.0,"t":2.0,"x":1.0}"#, "duplicate key"),
        (r#"{"t":1.0,"x":1.0,"x":2.0}"#, "duplicate key"),
        (r#"{"t":1.0,"x":"1"}"#, "do not match the message type"),
        (r#"{"t":1.0}"#, "missing field `x`"),
        (r#"[1.0]"#, "not an object"),
        (r#"{"t":1.0,"x":1.0"#, "invalid JSON"),
    ];
    #[derive(Debug, Deserialize, PartialEq)]
    struct X {
        x: f64,
    }
    for (bad, expect) in cases {
        let bytes = plain_messages_file(META, "test.X", &[ok, bad]);
        let r = McapReader::from_bytes(&bytes).unwrap();
        match r.read_messages::<X>("/m", "test.X") {
            Err(Error::MalformedContent { topic, reason }) => {
                assert_eq!(topic, "/m");
                assert!(reason.starts_with("message 1 "), "{reason}");
                assert!(reason.contains(expect), "{reason} lacks {expect}");
            }
            other => panic!("{bad}: unexpected {other:?}"),
        }
    }
    // Integer time stamps and extra fields are accepted (X ignores unknown fields).
    let bytes = plain_messages_file(META, "test.X", &[ok, r#"{"t":2,"x":3.0,"note":"n"}"#]);
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(
        r.read_messages::<X>("/m", "test.X").unwrap(),
        [(0.0, X { x: 1.0 }), (2.0, X { x: 3.0 })]
    );
    // The channel's format and encodings are checked.
    let bytes = plain_messages_file(
        &[("oac_kind", "messages"), ("oac_format", "2")],
        "test.X",
        &[ok],
    );
    assert_malformed(
        McapReader::from_bytes(&bytes)
            .unwrap()
            .read_messages::<X>("/m", "test.X"),
        "/m",
        "unsupported oac_format",
    );
    let bytes = plain_messages_file(&[("oac_format", "1")], "test.X", &[ok]);
    let r = McapReader::from_bytes(&bytes).unwrap();
    assert_eq!(r.kind("/m").unwrap(), None);
    assert_malformed(r.read_messages::<X>("/m", "test.X"), "/m", "oac_kind None");
}
