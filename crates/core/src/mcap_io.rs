//! MCAP files of trajectories, marker sets, label sequences and caller-defined messages.
//!
//! [`McapWriter`] writes [`Trajectory`], [`MarkerSet`] and [`LabelSequence`] streams into
//! one MCAP file, one topic per stream; [`McapReader`] reads them back bit-exactly. A
//! fourth, generic kind holds time-stamped messages of any serde type that serializes to
//! a JSON object, with a JSON Schema the caller provides
//! ([`McapWriter::write_messages`], [`McapReader::read_messages`]; see
//! [*Caller-defined messages*](#caller-defined-messages)). The files are plain MCAP with
//! JSON messages and JSON Schemas, so MCAP tools (`mcap info`, `mcap cat --json`) and
//! viewers (Foxglove, Lichtblick) open them as they are.
//!
//! ```no_run
//! use oac_core::{LabelSequence, McapReader, McapWriter, Trajectory};
//! # fn main() -> oac_core::Result<()> {
//! let arm = Trajectory::uniform(0.0, 0.01, 2, vec![0.0, 1.0, 0.1, 1.1, 0.2, 1.2])?;
//! let labels = LabelSequence::new(vec![0.0, 0.01], vec!["reach".into(), "grasp".into()])?;
//!
//! let mut w = McapWriter::create("take1.mcap")?; // writes `.take1.mcap.tmp-*` beside it
//! w.write_trajectory("/joint_states", &arm, Some(&["shoulder", "elbow"]))?;
//! w.write_labels("/labels", &labels)?;
//! w.finish()?; // renames the finished file onto take1.mcap
//!
//! let r = McapReader::open("take1.mcap")?;
//! assert_eq!(r.read_trajectory("/joint_states")?, arm);
//! assert_eq!(r.read_labels("/labels")?, labels);
//! # Ok(()) }
//! ```
//!
//! # File layout
//!
//! * MCAP with an empty profile, library `oac-core/<version> (mcap-rust/<version>)`,
//!   uncompressed chunks with message indexes, chunk indexes, statistics, schemas and
//!   channels repeated in the summary, summary offsets, and CRCs over every chunk, the data
//!   section and the summary section.
//! * One channel per topic (a topic is written once per file). Message encoding `json`,
//!   schema encoding `jsonschema` (JSON Schema draft 2020-12, one schema per built-in
//!   kind; the caller's schema for `messages`).
//! * Every channel's metadata holds `oac_kind` (`trajectory`, `markers`, `labels` or
//!   `messages`), `oac_format` (`1`) and `log_time_origin_s` (see *Time* below), plus per
//!   kind:
//!
//! | kind | schema name | one message per | message JSON | more channel metadata |
//! |------|-------------|-----------------|--------------|-----------------------|
//! | `trajectory` | `oac.TrajectorySample` | sample | `{"t": 0.25, "values": [0.1, -2.0]}` | `dim` (`"2"`), optional `channel_names` (JSON array, `["shoulder","elbow"]`) |
//! | `markers` | `oac.MarkerFrame` | frame | `{"t": 0.25, "markers": [{"name": "hand", "position": [0.1, 0.2, 1.3]}]}` | `marker_names` (JSON array, storage order) |
//! | `labels` | `oac.Label` | label | `{"t": 0.25, "label": "reach"}` | — |
//! | `messages` | the caller's (not starting with `oac.`) | item | `{"t": 0.25, ...}`: the caller's object, `t` added first | — |
//!
//! Values are in SI units (positions in metres). A marker missing in a frame is
//! **omitted** from that frame's `markers` list (so every message matches its schema);
//! present markers are listed in `marker_names` order. Floating-point numbers are written
//! in their shortest round-trip form and read back exactly (serde_json with its
//! `float_roundtrip` feature), so a round trip is bit-identical.
//! A message's `sequence` is its index within its topic, from 0.
//!
//! # Caller-defined messages
//!
//! [`McapWriter::write_messages`] writes a stream of `(t, T)` items, `T` any
//! [`Serialize`] type whose JSON is an object without a field `t` (a struct, a map).
//! Each message is that object with the time stamp added as its first field, e.g.
//! `{"t": 0.25, "left": [[12.5, 3.0]], "right": []}`, and the channel's schema is the
//! caller's schema name and JSON Schema text. [`McapReader::read_messages`] takes `t` out
//! again and deserializes the rest into `T`; `f64` fields round-trip bit-exactly like the
//! built-in kinds. Use it for streams of variable shape (e.g. per-frame contours):
//!
//! ```
//! use oac_core::{McapReader, McapWriter};
//! use serde::{Deserialize, Serialize};
//! use std::io::Cursor;
//!
//! /// One frame of stereo hand contours (pixels), of any length per camera.
//! #[derive(Debug, PartialEq, Serialize, Deserialize)]
//! struct HandContours {
//!     left: Vec<[f64; 2]>,
//!     right: Vec<[f64; 2]>,
//! }
//!
//! const SCHEMA: &str = r#"{
//!   "$schema": "https://json-schema.org/draft/2020-12/schema",
//!   "title": "demo.HandContours",
//!   "type": "object",
//!   "properties": {
//!     "t": { "type": "number" },
//!     "left": { "type": "array", "items": { "type": "array", "items": { "type": "number" } } },
//!     "right": { "type": "array", "items": { "type": "array", "items": { "type": "number" } } }
//!   },
//!   "required": ["t", "left", "right"]
//! }"#;
//!
//! # fn main() -> oac_core::Result<()> {
//! let frames = vec![
//!     (0.0, HandContours { left: vec![[12.5, 3.0], [13.0, 4.25]], right: vec![] }),
//!     (0.04, HandContours { left: vec![[12.0, 3.5]], right: vec![[40.0, 3.5]] }),
//! ];
//! let mut w = McapWriter::new(Cursor::new(Vec::new()))?;
//! w.write_messages("/hand_contours", "demo.HandContours", SCHEMA, &frames)?;
//! let bytes = w.finish()?.into_inner();
//!
//! let r = McapReader::from_bytes(bytes)?;
//! assert_eq!(r.kind("/hand_contours")?, Some("messages"));
//! let read: Vec<(f64, HandContours)> = r.read_messages("/hand_contours", "demo.HandContours")?;
//! assert_eq!(read, frames);
//! # Ok(()) }
//! ```
//!
//! oac does not validate messages against the caller's schema (it is stored for viewers
//! and tools). serde_json writes a non-finite `f64` inside `T` as `null`, which does not
//! read back as a number: keep fields finite, or make them `Option<f64>`. Integers
//! round-trip exactly within `i64`/`u64`.
//!
//! # Time
//!
//! The JSON field `t` holds the exact time stamp in seconds (any finite `f64`, negative and
//! fractional included) and is the only time the reader uses. The MCAP `log_time` and
//! `publish_time` (unsigned nanoseconds, which viewers show as time since 1970-01-01) are
//! `round((t - origin) * 1e9)`, clamped to `0..=u64::MAX`, where `origin` is
//! [`McapWriter::set_time_origin`] (default 0 s) and stored as `log_time_origin_s`. Time
//! stamps before the origin all map to `log_time` 0; pick an origin at or before the
//! earliest time stamp to keep playback order in a viewer.
//!
//! # In Foxglove and Lichtblick
//!
//! Plot a trajectory channel with the message path `/joint_states.values[1]`, a marker
//! coordinate with `/markers.markers[:]{name=="hand"}.position[2]`, and labels with a
//! *State Transitions* panel on `/labels.label`. The *Raw Messages* panel shows every
//! message as JSON.
//!
//! # Reading checks
//!
//! [`McapReader`] reads the whole file and accepts it only complete and intact, so nothing
//! half-written is ever returned as valid. Before the `mcap` crate parses a single record
//! it checks both magics, the footer, a nonzero summary CRC and data section CRC that
//! match (so a truncation, or a flipped byte anywhere, is detected), and the record
//! framing (records tile the data section, each chunk and the summary section exactly;
//! chunks are uncompressed). Then it reads every record in order with chunk CRCs
//! checked, requires schemas and channels repeated in the summary to match, and requires
//! the statistics found through the footer to count exactly the messages read, per
//! channel. Each `read_*` checks the channel's `oac_kind`, `oac_format`, schema name and
//! encodings ([`Error::MalformedContent`] otherwise), parses every message with
//! serde_json (one JSON object, no repeated keys, the fields above with the right types,
//! numbers in `f64` range; other fields are ignored; errors name the topic and the message
//! index), and validates the result through the type's constructor (finite, strictly
//! increasing time stamps; dimensions). [`McapReader::read_messages`] checks the time
//! stamps itself and leaves the rest of each message to `T`'s `Deserialize` (which
//! decides whether unknown fields are ignored).
//!
//! # Limitations
//!
//! * Reading loads the whole file into memory (suits the recordings and fixtures here).
//! * Compressed chunks (zstd, lz4) are not supported: `mcap` is built without codecs, and
//!   such a file is rejected with [`Error::Mcap`] (`UnsupportedCompression`).
//! * Only files with data and summary CRCs and a summary with statistics are accepted
//!   (the `mcap` writers' defaults).
//! * CRC-32 detects every corruption confined to 32 consecutive bits, and misses scattered
//!   damage with probability about 2⁻³². A deliberately crafted file with valid CRCs and
//!   framing still reaches the `mcap` record parser; its string and map length fields are
//!   bounded by the record but may make it reserve up to 4 GiB before failing.
//! * [`McapWriter::create`]'s temporary file gets default permissions, and the finished
//!   file replaces the old one (and its permissions) by rename. A process killed while
//!   writing leaves a `.<name>.tmp-<pid>-<n>` file behind (never a damaged destination).

use crate::error::{Error, Result};
use crate::trajectory::{LabelSequence, MarkerSet, Trajectory};
use mcap::read::ChannelAccumulator;
use mcap::records::{self, op, MessageHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{Channel, McapError, WriteOptions, MAGIC};
use nalgebra::Point3;
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Number, Value};
use std::borrow::Cow;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::ffi::OsString;
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Message encoding of every channel.
const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every schema.
const SCHEMA_ENCODING: &str = "jsonschema";
/// Version of the layout described in the module documentation.
const FORMAT_VERSION: &str = "1";

/// Channel metadata keys.
const KEY_KIND: &str = "oac_kind";
const KEY_FORMAT: &str = "oac_format";
const KEY_ORIGIN: &str = "log_time_origin_s";
const KEY_DIM: &str = "dim";
const KEY_CHANNEL_NAMES: &str = "channel_names";
const KEY_MARKER_NAMES: &str = "marker_names";

/// `oac_kind` of the streams of caller-defined messages.
const KIND_MESSAGES: &str = "messages";
/// Schema names starting with this are reserved for the built-in kinds.
const RESERVED_SCHEMA_PREFIX: &str = "oac.";
/// The time stamp field of every message.
const TIME_FIELD: &str = "t";

const TRAJECTORY_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "oac.TrajectorySample",
  "description": "One sample of an oac trajectory. The channel metadata gives the number of values ('dim') and optionally their names ('channel_names').",
  "type": "object",
  "properties": {
    "t": {
      "type": "number",
      "description": "Time stamp (s); exact, log_time is derived from it"
    },
    "values": {
      "type": "array",
      "items": { "type": "number" },
      "description": "One value per channel, SI units"
    }
  },
  "required": ["t", "values"]
}"#;

const MARKERS_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "oac.MarkerFrame",
  "description": "One frame of named 3-D markers. Markers not seen in the frame are omitted; the channel metadata 'marker_names' lists all markers.",
  "type": "object",
  "properties": {
    "t": {
      "type": "number",
      "description": "Time stamp (s); exact, log_time is derived from it"
    },
    "markers": {
      "type": "array",
      "items": {
        "type": "object",
        "properties": {
          "name": { "type": "string", "description": "Marker name" },
          "position": {
            "type": "array",
            "items": { "type": "number" },
            "minItems": 3,
            "maxItems": 3,
            "description": "x, y, z (m)"
          }
        },
        "required": ["name", "position"]
      }
    }
  },
  "required": ["t", "markers"]
}"#;

const LABELS_SCHEMA: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "oac.Label",
  "description": "One label (a primitive or action name) at a time stamp.",
  "type": "object",
  "properties": {
    "t": {
      "type": "number",
      "description": "Time stamp (s); exact, log_time is derived from it"
    },
    "label": { "type": "string", "description": "The label" }
  },
  "required": ["t", "label"]
}"#;

/// The kinds of stream this module writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Trajectory,
    Markers,
    Labels,
}

impl Kind {
    /// Value of the `oac_kind` channel metadata.
    fn name(self) -> &'static str {
        match self {
            Kind::Trajectory => "trajectory",
            Kind::Markers => "markers",
            Kind::Labels => "labels",
        }
    }

    /// MCAP schema name.
    fn schema_name(self) -> &'static str {
        match self {
            Kind::Trajectory => "oac.TrajectorySample",
            Kind::Markers => "oac.MarkerFrame",
            Kind::Labels => "oac.Label",
        }
    }

    /// JSON Schema text.
    fn schema(self) -> &'static str {
        match self {
            Kind::Trajectory => TRAJECTORY_SCHEMA,
            Kind::Markers => MARKERS_SCHEMA,
            Kind::Labels => LABELS_SCHEMA,
        }
    }
}

#[derive(Serialize)]
struct TrajectoryMessage<'a> {
    t: f64,
    values: &'a [f64],
}

#[derive(Serialize)]
struct MarkerEntry<'a> {
    name: &'a str,
    position: [f64; 3],
}

#[derive(Serialize)]
struct MarkersMessage<'a> {
    t: f64,
    markers: Vec<MarkerEntry<'a>>,
}

#[derive(Serialize)]
struct LabelMessage<'a> {
    t: f64,
    label: &'a str,
}

/// `round((t_s - origin_s) * 1e9)` nanoseconds, clamped to `0..=u64::MAX`.
fn log_time_ns(t_s: f64, origin_s: f64) -> u64 {
    let ns = ((t_s - origin_s) * 1e9).round();
    if ns.is_nan() || ns <= 0.0 {
        0
    } else {
        // Float-to-integer `as` saturates at u64::MAX.
        ns as u64
    }
}

// ---------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------

/// Counter that makes temporary file names unique within the process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary file of [`McapWriter::create`] and where it goes on success.
///
/// Dropping it before [`AtomicTarget::commit`] succeeded removes the temporary file.
struct AtomicTarget {
    temp: PathBuf,
    dest: PathBuf,
    /// A second handle of the temporary file, to `sync_all` it before the rename.
    sync: Option<File>,
    committed: bool,
}

impl AtomicTarget {
    /// Syncs the temporary file and renames it onto the destination.
    fn commit(&mut self) -> Result<()> {
        if let Some(file) = &self.sync {
            file.sync_all().map_err(|source| Error::Io {
                path: self.temp.clone(),
                source,
            })?;
        }
        fs::rename(&self.temp, &self.dest).map_err(|source| Error::Io {
            path: self.dest.clone(),
            source,
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for AtomicTarget {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: the file may already be gone, and Drop cannot report errors.
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// Creates `.<name>.tmp-<pid>-<n>` in `dir` that did not exist before.
fn create_temp_file(dir: &Path, name: &std::ffi::OsStr) -> io::Result<(PathBuf, File)> {
    for _ in 0..1000 {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut temp_name = OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".tmp-{}-{n}", std::process::id()));
        let temp = dir.join(temp_name);
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((temp, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        "no free temporary file name found",
    ))
}

/// Writes trajectories, marker sets, label sequences and caller-defined messages into one
/// MCAP file (layout in the [module documentation](self)).
///
/// [`McapWriter::create`] writes a file atomically: everything goes to a temporary file
/// beside the destination, and only [`McapWriter::finish`] renames the complete file onto
/// it. If writing fails or the writer is dropped without `finish`, the temporary file is
/// removed and an existing file at the destination is left untouched.
/// [`McapWriter::new`] writes into any `Write + Seek` sink instead (a
/// `Cursor<Vec<u8>>` for an in-memory file).
///
/// Each topic can be written once. Write errors from the sink leave the writer failed:
/// later calls return errors too.
pub struct McapWriter<W: Write + Seek = BufWriter<File>> {
    /// `Some` until `finish` or drop (both consume the writer).
    mcap: Option<mcap::Writer<W>>,
    topics: BTreeSet<String>,
    time_origin_s: f64,
    /// Declared after `mcap`, so the file handle is closed before the temp file is removed.
    target: Option<AtomicTarget>,
}

impl McapWriter<BufWriter<File>> {
    /// Starts an MCAP file that [`finish`](McapWriter::finish) atomically moves to `path`.
    ///
    /// The data goes to a new temporary file `.<file name>.tmp-<pid>-<n>` in the same
    /// directory (so the final rename stays on one file system). `path` must name a file
    /// in an existing directory.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let dest = path.as_ref().to_path_buf();
        let name = dest.file_name().ok_or_else(|| Error::Io {
            path: dest.clone(),
            source: io::Error::new(io::ErrorKind::InvalidInput, "the path does not name a file"),
        })?;
        let dir = dest.parent().unwrap_or_else(|| Path::new(""));
        let (temp, file) = create_temp_file(dir, name).map_err(|source| Error::Io {
            path: dest.clone(),
            source,
        })?;
        let mut target = AtomicTarget {
            temp,
            dest,
            sync: None,
            committed: false,
        };
        // On error `target` is dropped here, which removes the temporary file.
        target.sync = Some(file.try_clone().map_err(|source| Error::Io {
            path: target.temp.clone(),
            source,
        })?);
        McapWriter::start(BufWriter::new(file), Some(target))
    }
}

impl<W: Write + Seek> McapWriter<W> {
    /// Starts an MCAP file in `writer` (written from its current position).
    ///
    /// [`finish`](McapWriter::finish) returns the writer, e.g. the `Cursor<Vec<u8>>` holding
    /// the file.
    pub fn new(writer: W) -> Result<Self> {
        McapWriter::start(writer, None)
    }

    fn start(writer: W, target: Option<AtomicTarget>) -> Result<Self> {
        let options = WriteOptions::new()
            .compression(None)
            .profile("")
            .library(format!(
                "oac-core/{} ({})",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .use_chunks(true)
            .calculate_chunk_crcs(true)
            .calculate_data_section_crc(true)
            .calculate_summary_section_crc(true);
        let mcap = match options.create(writer) {
            Ok(mcap) => mcap,
            Err(e) => return Err(mcap_error(target.as_ref(), e)),
        };
        Ok(McapWriter {
            mcap: Some(mcap),
            topics: BTreeSet::new(),
            time_origin_s: 0.0,
            target,
        })
    }

    /// Sets the time that maps to MCAP `log_time` 0 (default 0 s); see the module
    /// documentation. Must be finite and set before the first topic is written; on
    /// error the writer and everything written so far are unchanged.
    pub fn set_time_origin(&mut self, origin_s: f64) -> Result<()> {
        if !origin_s.is_finite() {
            return Err(Error::InvalidParameter {
                name: "origin_s",
                value: origin_s,
                reason: "the time origin must be finite",
            });
        }
        if !self.topics.is_empty() {
            return Err(Error::InvalidParameter {
                name: "origin_s",
                value: origin_s,
                reason: "the time origin must be set before any topic is written",
            });
        }
        self.time_origin_s = origin_s;
        Ok(())
    }

    /// The time (s) that maps to MCAP `log_time` 0.
    pub fn time_origin(&self) -> f64 {
        self.time_origin_s
    }

    /// The topics written so far, sorted.
    pub fn topics(&self) -> impl Iterator<Item = &str> {
        self.topics.iter().map(String::as_str)
    }

    /// Writes `trajectory` to `topic`: one `oac.TrajectorySample` message per sample.
    ///
    /// `channel_names`, if given, names the `dim()` channels (unique names) and is stored
    /// in the channel metadata; [`McapReader::channel_names`] returns it.
    pub fn write_trajectory(
        &mut self,
        topic: &str,
        trajectory: &Trajectory,
        channel_names: Option<&[&str]>,
    ) -> Result<()> {
        self.check_topic(topic)?;
        let dim = trajectory.dim();
        let mut metadata = self.base_metadata(Kind::Trajectory.name());
        metadata.insert(KEY_DIM.into(), dim.to_string());
        if let Some(names) = channel_names {
            if names.len() != dim {
                return Err(Error::DimensionMismatch {
                    what: "trajectory channel names vs. dim",
                    expected: dim,
                    got: names.len(),
                });
            }
            if let Some(name) = first_duplicate(names) {
                return Err(Error::DuplicateName {
                    what: "trajectory channel names",
                    name: name.to_owned(),
                });
            }
            metadata.insert(KEY_CHANNEL_NAMES.into(), serde_json::to_string(names)?);
        }
        let channel_id = self.add_kind_channel(topic, Kind::Trajectory, &metadata)?;
        let mut buf = Vec::new();
        for (index, (&t, values)) in trajectory
            .times()
            .iter()
            .zip(trajectory.samples())
            .enumerate()
        {
            buf.clear();
            serde_json::to_writer(&mut buf, &TrajectoryMessage { t, values })?;
            self.write_message(channel_id, index, t, &buf)?;
        }
        Ok(())
    }

    /// Writes `markers` to `topic`: one `oac.MarkerFrame` message per frame (a frame may
    /// be empty; missing markers are omitted from their frame).
    pub fn write_markers(&mut self, topic: &str, markers: &MarkerSet) -> Result<()> {
        self.check_topic(topic)?;
        let mut metadata = self.base_metadata(Kind::Markers.name());
        metadata.insert(
            KEY_MARKER_NAMES.into(),
            serde_json::to_string(markers.names())?,
        );
        let channel_id = self.add_kind_channel(topic, Kind::Markers, &metadata)?;
        let mut buf = Vec::new();
        for (index, &t) in markers.times().iter().enumerate() {
            let frame = markers.frame(index).unwrap_or(&[]);
            let entries = markers
                .names()
                .iter()
                .zip(frame)
                .filter_map(|(name, p)| {
                    p.map(|p| MarkerEntry {
                        name,
                        position: [p.x, p.y, p.z],
                    })
                })
                .collect();
            buf.clear();
            serde_json::to_writer(
                &mut buf,
                &MarkersMessage {
                    t,
                    markers: entries,
                },
            )?;
            self.write_message(channel_id, index, t, &buf)?;
        }
        Ok(())
    }

    /// Writes `labels` to `topic`: one `oac.Label` message per label (an empty sequence
    /// gives a channel without messages).
    pub fn write_labels(&mut self, topic: &str, labels: &LabelSequence) -> Result<()> {
        self.check_topic(topic)?;
        let metadata = self.base_metadata(Kind::Labels.name());
        let channel_id = self.add_kind_channel(topic, Kind::Labels, &metadata)?;
        let mut buf = Vec::new();
        for (index, (&t, label)) in labels.times().iter().zip(labels.labels()).enumerate() {
            buf.clear();
            serde_json::to_writer(&mut buf, &LabelMessage { t, label })?;
            self.write_message(channel_id, index, t, &buf)?;
        }
        Ok(())
    }

    /// Writes `messages` to `topic`: one message per `(t, item)`, of a caller-defined type
    /// (see [*Caller-defined messages*](self#caller-defined-messages)).
    ///
    /// Each message is `item`'s JSON object with the time stamp `t` (s) added as its first
    /// field: `{"t": <t>, ...fields of item}`. The channel's schema is `schema_name` with
    /// the JSON Schema text `schema` (encoding `jsonschema`; stored as given, messages are
    /// not validated against it); [`McapReader::read_messages`] reads the stream back. An
    /// empty slice gives a channel without messages.
    ///
    /// Everything is checked before anything is written, so on these errors the file is
    /// unchanged and `topic` is still free:
    ///
    /// * [`Error::Empty`] for an empty topic or schema name, [`Error::DuplicateName`] for a
    ///   topic written before;
    /// * [`Error::MalformedContent`] (naming the topic) for a schema name starting with
    ///   `oac.` (reserved for the built-in kinds), a `schema` that is not a JSON object,
    ///   and an item that fails to serialize, does not serialize to a JSON object, has a
    ///   field `t` of its own or a repeated key (the message index is named);
    /// * [`Error::NonFinite`] and [`Error::NonMonotonicTime`] unless the time stamps are
    ///   finite and strictly increasing.
    pub fn write_messages<T: Serialize>(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
        messages: &[(f64, T)],
    ) -> Result<()> {
        self.check_topic(topic)?;
        check_message_schema(topic, schema_name, schema)?;
        let mut previous = None;
        for (index, &(t, _)) in messages.iter().enumerate() {
            if !t.is_finite() {
                return Err(Error::NonFinite {
                    what: "time stamps",
                    index,
                    value: t,
                });
            }
            if let Some(previous) = previous.filter(|&p| t <= p) {
                return Err(Error::NonMonotonicTime {
                    index,
                    previous,
                    value: t,
                });
            }
            previous = Some(t);
        }
        // Encode every message once to check it, so a bad one leaves no partial topic; the
        // second pass encodes it again to write it (no buffering of the whole topic).
        let mut buf = Vec::new();
        for (index, (t, item)) in messages.iter().enumerate() {
            encode_message(&mut buf, *t, item)
                .map_err(|reason| malformed(topic, format!("message {index}: {reason}")))?;
        }
        let metadata = self.base_metadata(KIND_MESSAGES);
        let channel_id = self.add_channel(topic, schema_name, schema, &metadata)?;
        for (index, (t, item)) in messages.iter().enumerate() {
            encode_message(&mut buf, *t, item)
                .map_err(|reason| malformed(topic, format!("message {index}: {reason}")))?;
            self.write_message(channel_id, index, *t, &buf)?;
        }
        Ok(())
    }

    /// Writes the summary, footer and end magic, and returns the sink.
    ///
    /// For a writer from [`McapWriter::create`] the file is then synced and renamed onto
    /// the destination; the returned `BufWriter` refers to the renamed file and can simply
    /// be dropped. On error nothing is renamed and the temporary file is removed.
    pub fn finish(mut self) -> Result<W> {
        let mut mcap = self
            .mcap
            .take()
            .expect("present until finish or drop, which both consume the writer");
        let finished = mcap.finish();
        let mut inner = mcap.into_inner();
        if let Err(e) = finished {
            return Err(mcap_error(self.target.as_ref(), e));
        }
        inner.flush().map_err(|source| self.io_error(source))?;
        if let Some(target) = self.target.as_mut() {
            target.commit()?;
        }
        Ok(inner)
    }

    fn check_topic(&self, topic: &str) -> Result<()> {
        if topic.is_empty() {
            return Err(Error::Empty {
                what: "MCAP topic name",
            });
        }
        if self.topics.contains(topic) {
            return Err(Error::DuplicateName {
                what: "MCAP topics (each topic is written once per file)",
                name: topic.to_owned(),
            });
        }
        Ok(())
    }

    fn base_metadata(&self, kind: &str) -> BTreeMap<String, String> {
        BTreeMap::from([
            (KEY_KIND.to_owned(), kind.to_owned()),
            (KEY_FORMAT.to_owned(), FORMAT_VERSION.to_owned()),
            // `{}` of an f64 prints the shortest string that parses back to it.
            (KEY_ORIGIN.to_owned(), format!("{}", self.time_origin_s)),
        ])
    }

    fn add_kind_channel(
        &mut self,
        topic: &str,
        kind: Kind,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16> {
        self.add_channel(topic, kind.schema_name(), kind.schema(), metadata)
    }

    fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16> {
        let mcap = self.mcap_mut();
        let added = mcap
            .add_schema(schema_name, SCHEMA_ENCODING, schema.as_bytes())
            .and_then(|schema_id| mcap.add_channel(schema_id, topic, MESSAGE_ENCODING, metadata));
        let channel_id = added.map_err(|e| mcap_error(self.target.as_ref(), e))?;
        self.topics.insert(topic.to_owned());
        Ok(channel_id)
    }

    fn write_message(
        &mut self,
        channel_id: u16,
        index: usize,
        t_s: f64,
        data: &[u8],
    ) -> Result<()> {
        let ns = log_time_ns(t_s, self.time_origin_s);
        let header = MessageHeader {
            channel_id,
            sequence: u32::try_from(index).unwrap_or(u32::MAX),
            log_time: ns,
            publish_time: ns,
        };
        let written = self.mcap_mut().write_to_known_channel(&header, data);
        written.map_err(|e| mcap_error(self.target.as_ref(), e))
    }

    fn mcap_mut(&mut self) -> &mut mcap::Writer<W> {
        self.mcap
            .as_mut()
            .expect("present until finish or drop, which both consume the writer")
    }

    fn io_error(&self, source: io::Error) -> Error {
        mcap_error(self.target.as_ref(), McapError::Io(source))
    }
}

/// An MCAP error as ours: I/O errors of a file writer name the destination file.
fn mcap_error(target: Option<&AtomicTarget>, e: McapError) -> Error {
    match (target, e) {
        (Some(target), McapError::Io(source)) => Error::Io {
            path: target.dest.clone(),
            source,
        },
        (_, e) => Error::Mcap(e),
    }
}

impl<W: Write + Seek> Drop for McapWriter<W> {
    fn drop(&mut self) {
        if let Some(mcap) = self.mcap.take() {
            // Not finished: release the sink without writing a summary (mcap's own Drop
            // would finish the file). A temporary file is removed by `target`'s Drop.
            drop(mcap.into_inner());
        }
    }
}

impl<W: Write + Seek> fmt::Debug for McapWriter<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("McapWriter")
            .field("topics", &self.topics)
            .field("time_origin_s", &self.time_origin_s)
            .field("temp_file", &self.target.as_ref().map(|t| &t.temp))
            .field("destination", &self.target.as_ref().map(|t| &t.dest))
            .finish_non_exhaustive()
    }
}

/// The first name that occurs a second time in `names`.
fn first_duplicate<'a>(names: &[&'a str]) -> Option<&'a str> {
    let mut seen = BTreeSet::new();
    names.iter().copied().find(|&n| !seen.insert(n))
}

/// Checks the schema name and JSON Schema text of a stream of caller-defined messages.
fn check_message_schema(topic: &str, schema_name: &str, schema: &str) -> Result<()> {
    if schema_name.is_empty() {
        return Err(Error::Empty {
            what: "MCAP schema name",
        });
    }
    if schema_name.starts_with(RESERVED_SCHEMA_PREFIX) {
        return Err(malformed(
            topic,
            format!(
                "schema name {schema_name:?}: names starting with {RESERVED_SCHEMA_PREFIX:?} \
                 are reserved for oac's built-in kinds"
            ),
        ));
    }
    parse_object(schema.as_bytes()).map_err(|reason| {
        malformed(
            topic,
            format!("the JSON Schema of {schema_name:?}: {reason}"),
        )
    })?;
    Ok(())
}

/// Encodes `{"t": <t>, ...fields of item}` into `buf` (cleared first), checking that
/// `item` serializes to a JSON object without a field `t` and without repeated keys (so
/// the reader accepts the message). The error is the reason, without topic or index.
fn encode_message<T: Serialize>(
    buf: &mut Vec<u8>,
    t: f64,
    item: &T,
) -> std::result::Result<(), String> {
    buf.clear();
    buf.extend_from_slice(b"{\"t\":");
    serde_json::to_writer(&mut *buf, &t).map_err(|e| e.to_string())?;
    let start = buf.len();
    serde_json::to_writer(&mut *buf, item).map_err(|e| format!("cannot serialize it: {e}"))?;
    let body = buf.get(start..).unwrap_or_default();
    if body.first() != Some(&b'{') {
        return Err(format!(
            "it serializes to `{}`, not to a JSON object",
            json_excerpt(body)
        ));
    }
    let mut de = serde_json::Deserializer::from_slice(body);
    de.deserialize_any(CheckVisitor { top: true })
        .and_then(|()| de.end())
        .map_err(|e| format!("its JSON {e}"))?;
    if body == b"{}" {
        buf.truncate(start);
        buf.push(b'}');
    } else if let Some(open) = buf.get_mut(start) {
        // `{"t":<t>` + `{...}` becomes `{"t":<t>,...}`.
        *open = b',';
    }
    Ok(())
}

/// The start of a JSON text, for error messages.
fn json_excerpt(json: &[u8]) -> String {
    const MAX: usize = 60;
    let mut text = String::from_utf8_lossy(json.get(..MAX).unwrap_or(json)).into_owned();
    if json.len() > MAX {
        text.push('…');
    }
    text
}

/// Walks a JSON value without building it, failing on a repeated key in any object and,
/// at the top level (`top`), on a field `t`.
struct CheckVisitor {
    top: bool,
}

/// A value below the top level, walked by [`CheckVisitor`].
struct Checked;

impl<'de> Deserialize<'de> for Checked {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(CheckVisitor { top: false })
            .map(|()| Checked)
    }
}

/// An object key, borrowed from the JSON text unless it has escapes.
struct Key<'de>(Cow<'de, str>);

impl<'de> Deserialize<'de> for Key<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_str(KeyVisitor)
    }
}

/// Builds a [`Key`].
struct KeyVisitor;

impl<'de> Visitor<'de> for KeyVisitor {
    type Value = Key<'de>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an object key")
    }

    fn visit_borrowed_str<E>(self, s: &'de str) -> std::result::Result<Key<'de>, E> {
        Ok(Key(Cow::Borrowed(s)))
    }

    fn visit_str<E>(self, s: &str) -> std::result::Result<Key<'de>, E> {
        Ok(Key(Cow::Owned(s.to_owned())))
    }

    fn visit_string<E>(self, s: String) -> std::result::Result<Key<'de>, E> {
        Ok(Key(Cow::Owned(s)))
    }
}

impl<'de> Visitor<'de> for CheckVisitor {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_unit<E>(self) -> std::result::Result<(), E> {
        Ok(())
    }

    fn visit_bool<E>(self, _: bool) -> std::result::Result<(), E> {
        Ok(())
    }

    fn visit_i64<E>(self, _: i64) -> std::result::Result<(), E> {
        Ok(())
    }

    fn visit_u64<E>(self, _: u64) -> std::result::Result<(), E> {
        Ok(())
    }

    fn visit_f64<E>(self, _: f64) -> std::result::Result<(), E> {
        Ok(())
    }

    fn visit_str<E>(self, _: &str) -> std::result::Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<(), A::Error> {
        while seq.next_element::<Checked>()?.is_some() {}
        Ok(())
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<(), A::Error> {
        let mut keys = BTreeSet::new();
        while let Some(Key(key)) = map.next_key::<Key<'de>>()? {
            if self.top && key == TIME_FIELD {
                return Err(de::Error::custom(format_args!(
                    "has a field {TIME_FIELD:?} of its own (the time stamp goes there)"
                )));
            }
            if keys.contains(&key) {
                return Err(de::Error::custom(format_args!("repeats the key {key:?}")));
            }
            keys.insert(key);
            map.next_value::<Checked>()?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------

/// One message as stored in the file.
struct StoredMessage {
    sequence: u32,
    log_time: u64,
    data: Vec<u8>,
}

/// A channel with all its messages, in file order.
struct StoredChannel {
    channel: Arc<Channel<'static>>,
    messages: Vec<StoredMessage>,
}

/// Reads the streams of an MCAP file written by [`McapWriter`] (layout and checks in the
/// [module documentation](self)).
///
/// Opening reads and verifies the whole file; a truncated or corrupted file is rejected
/// there, so every `read_*` works on complete data.
pub struct McapReader {
    /// In channel-id order (the order the writer added them).
    channels: Vec<StoredChannel>,
}

impl fmt::Debug for McapReader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut list = f.debug_list();
        for c in &self.channels {
            list.entry(&format_args!(
                "{:?} ({} messages, {:?})",
                c.channel.topic,
                c.messages.len(),
                c.channel.metadata.get(KEY_KIND)
            ));
        }
        list.finish()
    }
}

impl McapReader {
    /// Reads and verifies the MCAP file at `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        McapReader::from_bytes(bytes)
    }

    /// Verifies an MCAP file held in memory.
    pub fn from_bytes(bytes: impl AsRef<[u8]>) -> Result<Self> {
        let bytes = bytes.as_ref();
        check_crcs(bytes)?;
        let scan = scan_records(bytes)?;
        scan.check_summary(bytes)
    }

    /// The topics in the file, in the order they were written.
    pub fn topics(&self) -> Vec<String> {
        let mut seen = BTreeSet::new();
        self.channels
            .iter()
            .map(|c| c.channel.topic.as_str())
            .filter(|t| seen.insert(*t))
            .map(str::to_owned)
            .collect()
    }

    /// The `oac_kind` of `topic` (`"trajectory"`, `"markers"`, `"labels"`, `"messages"`), or
    /// `None` for a channel that oac did not write.
    pub fn kind(&self, topic: &str) -> Result<Option<&str>> {
        Ok(self
            .channel(topic)?
            .channel
            .metadata
            .get(KEY_KIND)
            .map(String::as_str))
    }

    /// Number of messages on `topic`.
    pub fn message_count(&self, topic: &str) -> Result<usize> {
        Ok(self.channel(topic)?.messages.len())
    }

    /// The channel names stored with the trajectory on `topic`, if any were written.
    pub fn channel_names(&self, topic: &str) -> Result<Option<Vec<String>>> {
        let c = self.typed_channel(topic, Kind::Trajectory)?;
        let dim = trajectory_dim(topic, &c.channel)?;
        let Some(text) = c.channel.metadata.get(KEY_CHANNEL_NAMES) else {
            return Ok(None);
        };
        let names = parse_name_list(text).map_err(|reason| {
            malformed(topic, format!("metadata {KEY_CHANNEL_NAMES:?}: {reason}"))
        })?;
        if names.len() != dim {
            return Err(malformed(
                topic,
                format!(
                    "metadata {KEY_CHANNEL_NAMES:?} holds {} names for dim {dim}",
                    names.len()
                ),
            ));
        }
        Ok(Some(names))
    }

    /// The trajectory on `topic`.
    pub fn read_trajectory(&self, topic: &str) -> Result<Trajectory> {
        let c = self.typed_channel(topic, Kind::Trajectory)?;
        let dim = trajectory_dim(topic, &c.channel)?;
        let mut times = Vec::with_capacity(c.messages.len());
        let mut values = Vec::new();
        for (index, m) in c.messages.iter().enumerate() {
            decode_sample(&m.data, dim, &mut times, &mut values)
                .map_err(|reason| message_error(topic, index, m, &reason))?;
        }
        Trajectory::new(times, dim, values).map_err(|e| {
            malformed(
                topic,
                format!("the messages do not form a valid trajectory: {e}"),
            )
        })
    }

    /// The marker set on `topic`.
    pub fn read_markers(&self, topic: &str) -> Result<MarkerSet> {
        let c = self.typed_channel(topic, Kind::Markers)?;
        let text = c.channel.metadata.get(KEY_MARKER_NAMES).ok_or_else(|| {
            malformed(
                topic,
                format!("channel metadata lacks {KEY_MARKER_NAMES:?}"),
            )
        })?;
        let names = parse_name_list(text).map_err(|reason| {
            malformed(topic, format!("metadata {KEY_MARKER_NAMES:?}: {reason}"))
        })?;
        let index_of: HashMap<&str, usize> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let mut set = MarkerSet::new(names.clone()).map_err(|e| {
            malformed(
                topic,
                format!("metadata {KEY_MARKER_NAMES:?} is not a valid marker list: {e}"),
            )
        })?;
        let mut frame: Vec<Option<Point3<f64>>> = vec![None; names.len()];
        for (index, m) in c.messages.iter().enumerate() {
            decode_frame(&m.data, &index_of, &mut frame)
                .and_then(|t| set.push_frame(t, &frame).map_err(|e| e.to_string()))
                .map_err(|reason| message_error(topic, index, m, &reason))?;
        }
        Ok(set)
    }

    /// The label sequence on `topic`.
    pub fn read_labels(&self, topic: &str) -> Result<LabelSequence> {
        let c = self.typed_channel(topic, Kind::Labels)?;
        let mut times = Vec::with_capacity(c.messages.len());
        let mut labels = Vec::with_capacity(c.messages.len());
        for (index, m) in c.messages.iter().enumerate() {
            let (t, label) =
                decode_label(&m.data).map_err(|reason| message_error(topic, index, m, &reason))?;
            times.push(t);
            labels.push(label);
        }
        LabelSequence::new(times, labels).map_err(|e| {
            malformed(
                topic,
                format!("the messages do not form a valid label sequence: {e}"),
            )
        })
    }

    /// The caller-defined messages on `topic` (written by [`McapWriter::write_messages`]),
    /// in file order, with their time stamps (s).
    ///
    /// The channel must have `oac_kind` `messages` and the schema name `schema_name`. Each
    /// message's field `t` (a number; strictly increasing over the topic) is taken out and
    /// the rest of the object deserialized into `T`. Errors are
    /// [`Error::MissingTopic`], or [`Error::MalformedContent`] naming the topic (and the
    /// message index for a bad message).
    pub fn read_messages<T: DeserializeOwned>(
        &self,
        topic: &str,
        schema_name: &str,
    ) -> Result<Vec<(f64, T)>> {
        let c = self.checked_channel(topic, KIND_MESSAGES, schema_name)?;
        let mut out = Vec::with_capacity(c.messages.len());
        let mut previous = None;
        for (index, m) in c.messages.iter().enumerate() {
            let (t, item) = decode_stamped(&m.data, previous)
                .map_err(|reason| message_error(topic, index, m, &reason))?;
            previous = Some(t);
            out.push((t, item));
        }
        Ok(out)
    }

    /// The only channel on `topic`.
    fn channel(&self, topic: &str) -> Result<&StoredChannel> {
        let mut matching = self.channels.iter().filter(|c| c.channel.topic == topic);
        let first = matching.next().ok_or_else(|| Error::MissingTopic {
            topic: topic.to_owned(),
            present: self.topics(),
        })?;
        let more = matching.count();
        if more > 0 {
            return Err(malformed(
                topic,
                format!("the topic has {} channels; oac writes one", more + 1),
            ));
        }
        Ok(first)
    }

    /// The channel on `topic`, checked to hold `kind`.
    fn typed_channel(&self, topic: &str, kind: Kind) -> Result<&StoredChannel> {
        self.checked_channel(topic, kind.name(), kind.schema_name())
    }

    /// The channel on `topic`, checked to have `oac_kind` `kind`, the supported
    /// `oac_format`, JSON messages and the `jsonschema` schema `schema_name`.
    fn checked_channel(
        &self,
        topic: &str,
        kind: &str,
        schema_name: &str,
    ) -> Result<&StoredChannel> {
        let c = self.channel(topic)?;
        let ch = &c.channel;
        let found_kind = ch.metadata.get(KEY_KIND).map(String::as_str);
        if found_kind != Some(kind) {
            return Err(malformed(
                topic,
                format!(
                    "expected {kind} data (oac_kind {kind:?}), the channel has oac_kind {found_kind:?}"
                ),
            ));
        }
        let format = ch.metadata.get(KEY_FORMAT).map(String::as_str);
        if format != Some(FORMAT_VERSION) {
            return Err(malformed(
                topic,
                format!("unsupported oac_format {format:?} (this reader knows {FORMAT_VERSION:?})"),
            ));
        }
        if ch.message_encoding != MESSAGE_ENCODING {
            return Err(malformed(
                topic,
                format!(
                    "message encoding {:?}, expected {MESSAGE_ENCODING:?}",
                    ch.message_encoding
                ),
            ));
        }
        match &ch.schema {
            Some(s) if s.name == schema_name && s.encoding == SCHEMA_ENCODING => Ok(c),
            Some(s) => Err(malformed(
                topic,
                format!(
                    "schema {:?} ({:?}), expected {schema_name:?} ({SCHEMA_ENCODING:?})",
                    s.name, s.encoding,
                ),
            )),
            None => Err(malformed(
                topic,
                format!("the channel has no schema, expected {schema_name:?}"),
            )),
        }
    }
}

fn malformed(topic: &str, reason: String) -> Error {
    Error::MalformedContent {
        topic: topic.to_owned(),
        reason,
    }
}

fn message_error(topic: &str, index: usize, m: &StoredMessage, reason: &str) -> Error {
    malformed(
        topic,
        format!(
            "message {index} (sequence {}, log_time {} ns): {reason}",
            m.sequence, m.log_time
        ),
    )
}

/// The `dim` metadata of a trajectory channel.
fn trajectory_dim(topic: &str, ch: &Channel<'_>) -> Result<usize> {
    let text = ch
        .metadata
        .get(KEY_DIM)
        .ok_or_else(|| malformed(topic, format!("channel metadata lacks {KEY_DIM:?}")))?;
    match text.parse::<usize>() {
        Ok(dim) if dim >= 1 => Ok(dim),
        _ => Err(malformed(
            topic,
            format!("metadata {KEY_DIM:?} = {text:?} is not a positive integer"),
        )),
    }
}

/// Result of decoding one message; the error is the reason, without topic or index.
type Decoded<T> = std::result::Result<T, String>;

/// Decodes one `oac.TrajectorySample` message, appending to `times` and `values`.
///
/// On error `values` may hold part of the sample; the caller then gives up the topic.
fn decode_sample(
    data: &[u8],
    dim: usize,
    times: &mut Vec<f64>,
    values: &mut Vec<f64>,
) -> Decoded<()> {
    let obj = parse_object(data)?;
    let t = number_field(&obj, "t")?;
    let vals = array_field(&obj, "values")?;
    if vals.len() != dim {
        return Err(format!(
            "\"values\" holds {} numbers, the channel's dim is {dim}",
            vals.len()
        ));
    }
    for (i, v) in vals.iter().enumerate() {
        values.push(number(v, format_args!("values[{i}]"))?);
    }
    times.push(t);
    Ok(())
}

/// Decodes one `oac.MarkerFrame` message into `frame` (one slot per marker, `None` for
/// markers not listed) and returns its time stamp.
fn decode_frame(
    data: &[u8],
    index_of: &HashMap<&str, usize>,
    frame: &mut [Option<Point3<f64>>],
) -> Decoded<f64> {
    frame.fill(None);
    let obj = parse_object(data)?;
    let t = number_field(&obj, "t")?;
    for (k, entry) in array_field(&obj, "markers")?.iter().enumerate() {
        let entry = entry
            .as_object()
            .ok_or_else(|| format!("markers[{k}] is {}, not an object", type_name(entry)))?;
        let name = string_field(entry, "name").map_err(|e| format!("markers[{k}]: {e}"))?;
        let &slot = index_of.get(name).ok_or_else(|| {
            format!("markers[{k}] names {name:?}, which is not in {KEY_MARKER_NAMES:?}")
        })?;
        let position =
            array_field(entry, "position").map_err(|e| format!("markers[{k}] ({name:?}): {e}"))?;
        let [x, y, z] = position else {
            return Err(format!(
                "markers[{k}] ({name:?}): \"position\" holds {} numbers, not 3",
                position.len()
            ));
        };
        let coord = |v, i| number(v, format_args!("markers[{k}] ({name:?}): position[{i}]"));
        let p = Point3::new(coord(x, 0)?, coord(y, 1)?, coord(z, 2)?);
        let cell = frame
            .get_mut(slot)
            .ok_or_else(|| format!("marker index {slot} out of range"))?;
        if cell.replace(p).is_some() {
            return Err(format!("marker {name:?} appears twice"));
        }
    }
    Ok(t)
}

/// Decodes one `oac.Label` message.
fn decode_label(data: &[u8]) -> Decoded<(f64, String)> {
    let obj = parse_object(data)?;
    let t = number_field(&obj, "t")?;
    let label = string_field(&obj, "label")?.to_owned();
    Ok((t, label))
}

/// Decodes one caller-defined message: takes out its time stamp `t`, which must follow
/// `previous`, and deserializes the other fields into `T`.
fn decode_stamped<T: DeserializeOwned>(data: &[u8], previous: Option<f64>) -> Decoded<(f64, T)> {
    let mut obj = parse_object(data)?;
    let t = number_field(&obj, TIME_FIELD)?;
    if !t.is_finite() {
        return Err(format!("{TIME_FIELD:?} = {t} is not finite"));
    }
    if let Some(previous) = previous.filter(|&p| !(t > p)) {
        return Err(format!(
            "{TIME_FIELD:?} = {t} s does not follow {previous} s (time stamps must increase strictly)"
        ));
    }
    obj.remove(TIME_FIELD);
    let item = serde_json::from_value(Value::Object(obj)).map_err(|e| {
        format!("the fields besides {TIME_FIELD:?} do not match the message type: {e}")
    })?;
    Ok((t, item))
}

/// A JSON array of strings (metadata `channel_names`, `marker_names`).
fn parse_name_list(text: &str) -> Decoded<Vec<String>> {
    serde_json::from_str(text).map_err(|e| e.to_string())
}

/// Parses a message, which must be one JSON object (no duplicate keys at any level).
fn parse_object(data: &[u8]) -> Decoded<Map<String, Value>> {
    let StrictValue(value) =
        serde_json::from_slice(data).map_err(|e| format!("invalid JSON: {e}"))?;
    match value {
        Value::Object(members) => Ok(members),
        other => Err(format!(
            "the message is {}, not an object",
            type_name(&other)
        )),
    }
}

/// How an error message names the JSON type of `v`.
fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The member `key` of `obj`.
fn field<'a>(obj: &'a Map<String, Value>, key: &str) -> Decoded<&'a Value> {
    obj.get(key).ok_or_else(|| format!("missing field {key:?}"))
}

/// `v` as a number; `what` names it in the error.
fn number(v: &Value, what: fmt::Arguments<'_>) -> Decoded<f64> {
    v.as_f64()
        .ok_or_else(|| format!("{what} is {}, not a number", type_name(v)))
}

/// The member `key` of `obj`, which must be a number.
fn number_field(obj: &Map<String, Value>, key: &str) -> Decoded<f64> {
    number(field(obj, key)?, format_args!("{key:?}"))
}

/// The member `key` of `obj`, which must be a string.
fn string_field<'a>(obj: &'a Map<String, Value>, key: &str) -> Decoded<&'a str> {
    let v = field(obj, key)?;
    v.as_str()
        .ok_or_else(|| format!("{key:?} is {}, not a string", type_name(v)))
}

/// The member `key` of `obj`, which must be an array.
fn array_field<'a>(obj: &'a Map<String, Value>, key: &str) -> Decoded<&'a [Value]> {
    let v = field(obj, key)?;
    v.as_array()
        .map(Vec::as_slice)
        .ok_or_else(|| format!("{key:?} is {}, not an array", type_name(v)))
}

/// A [`Value`] deserialized like serde_json's own, except that an object with a repeated
/// key is an error (serde_json's `Value` silently keeps the last one).
struct StrictValue(Value);

impl<'de> Deserialize<'de> for StrictValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor)
    }
}

/// Builds a [`StrictValue`] from whatever serde_json parses.
struct StrictVisitor;

impl<'de> Visitor<'de> for StrictVisitor {
    type Value = StrictValue;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_unit<E>(self) -> std::result::Result<StrictValue, E> {
        Ok(StrictValue(Value::Null))
    }

    fn visit_bool<E>(self, b: bool) -> std::result::Result<StrictValue, E> {
        Ok(StrictValue(Value::Bool(b)))
    }

    fn visit_i64<E>(self, n: i64) -> std::result::Result<StrictValue, E> {
        Ok(StrictValue(n.into()))
    }

    fn visit_u64<E>(self, n: u64) -> std::result::Result<StrictValue, E> {
        Ok(StrictValue(n.into()))
    }

    fn visit_f64<E: de::Error>(self, x: f64) -> std::result::Result<StrictValue, E> {
        // serde_json rejects out-of-range numbers itself; this only guards the invariant.
        Number::from_f64(x)
            .map(|n| StrictValue(Value::Number(n)))
            .ok_or_else(|| E::custom(format_args!("non-finite number {x}")))
    }

    fn visit_str<E>(self, s: &str) -> std::result::Result<StrictValue, E> {
        Ok(StrictValue(Value::String(s.to_owned())))
    }

    fn visit_string<E>(self, s: String) -> std::result::Result<StrictValue, E> {
        Ok(StrictValue(Value::String(s)))
    }

    fn visit_seq<A: SeqAccess<'de>>(
        self,
        mut seq: A,
    ) -> std::result::Result<StrictValue, A::Error> {
        let mut items = Vec::new();
        while let Some(StrictValue(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(StrictValue(Value::Array(items)))
    }

    fn visit_map<A: MapAccess<'de>>(
        self,
        mut map: A,
    ) -> std::result::Result<StrictValue, A::Error> {
        let mut members = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if members.contains_key(&key) {
                return Err(de::Error::custom(format_args!("duplicate key {key:?}")));
            }
            let StrictValue(v) = map.next_value()?;
            members.insert(key, v);
        }
        Ok(StrictValue(Value::Object(members)))
    }
}

// ---------------------------------------------------------------------------------------
// Container verification
// ---------------------------------------------------------------------------------------

/// opcode (1) + record length (8).
const RECORD_PREFIX_LEN: usize = 9;
/// Footer record: prefix + summary start (8) + summary offset start (8) + summary CRC (4).
const FOOTER_RECORD_LEN: usize = RECORD_PREFIX_LEN + 20;
/// Data end record: prefix + data section CRC (4).
const DATA_END_RECORD_LEN: usize = RECORD_PREFIX_LEN + 4;

/// CRC-32 (IEEE 802.3, reflected, as MCAP uses) lookup table.
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
};

/// CRC-32 of `data` (the checksum of MCAP's CRC fields).
fn crc32(data: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in data {
        c = CRC_TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(b.try_into().ok()?))
}

fn le_u64(bytes: &[u8], at: usize) -> Option<u64> {
    let b = bytes.get(at..at.checked_add(8)?)?;
    Some(u64::from_le_bytes(b.try_into().ok()?))
}

/// A problem of the file as a whole (not of one topic).
fn file_error(reason: impl Into<String>) -> Error {
    malformed("", reason.into())
}

/// Verifies both magics, the footer, the summary and data section CRCs and the record
/// framing, before any record is parsed: every byte of the file is then covered by a
/// checked CRC (or is a checked magic, opcode, length or CRC field).
fn check_crcs(bytes: &[u8]) -> Result<()> {
    // Checks the length and both magics.
    let footer = mcap::read::footer(bytes)?;
    let len = bytes.len();
    let footer_start = len
        .checked_sub(MAGIC.len() + FOOTER_RECORD_LEN)
        .ok_or(McapError::UnexpectedEof)?;
    if bytes.get(footer_start) != Some(&op::FOOTER)
        || le_u64(bytes, footer_start + 1) != Some((FOOTER_RECORD_LEN - RECORD_PREFIX_LEN) as u64)
    {
        return Err(McapError::BadFooter.into());
    }
    if footer.summary_start == 0 {
        return Err(file_error(
            "the file has no summary section (oac files always have one)",
        ));
    }
    let summary_start = usize::try_from(footer.summary_start)
        .ok()
        .filter(|&s| s >= MAGIC.len() + DATA_END_RECORD_LEN && s <= footer_start)
        .ok_or(McapError::BadFooter)?;
    if footer.summary_crc == 0 {
        return Err(file_error(
            "the summary section has no CRC (oac files always have one)",
        ));
    }
    let summary = bytes
        .get(summary_start..len - MAGIC.len() - 4)
        .ok_or(McapError::BadFooter)?;
    let calculated = crc32(summary);
    if calculated != footer.summary_crc {
        return Err(McapError::BadSummaryCrc {
            saved: footer.summary_crc,
            calculated,
        }
        .into());
    }
    // The data end record closes the data section right before the summary.
    let data_end = summary_start - DATA_END_RECORD_LEN;
    if bytes.get(data_end) != Some(&op::DATA_END)
        || le_u64(bytes, data_end + 1) != Some((DATA_END_RECORD_LEN - RECORD_PREFIX_LEN) as u64)
    {
        return Err(file_error(
            "no data end record right before the summary section",
        ));
    }
    let saved = le_u32(bytes, data_end + RECORD_PREFIX_LEN).ok_or(McapError::UnexpectedEof)?;
    if saved == 0 {
        return Err(file_error(
            "the data section has no CRC (oac files always have one)",
        ));
    }
    let calculated = crc32(bytes.get(..data_end).ok_or(McapError::UnexpectedEof)?);
    if calculated != saved {
        return Err(McapError::BadDataCrc { saved, calculated }.into());
    }
    check_framing(bytes, data_end, summary_start, footer_start)
}

/// Checks that the records tile the data section (header first, chunks uncompressed and
/// tiled by schema, channel and message records) and the summary section (summary
/// records only), so the `mcap` parser never meets a record that overruns its container
/// (which can make it panic).
fn check_framing(
    bytes: &[u8],
    data_end: usize,
    summary_start: usize,
    footer_start: usize,
) -> Result<()> {
    let data = bytes
        .get(MAGIC.len()..data_end)
        .ok_or(McapError::UnexpectedEof)?;
    let mut first = true;
    walk_records(data, "data section", |opcode, body| {
        match (first, opcode) {
            (true, op::HEADER) => {}
            (true, _) => return Err(file_error("the first record is not a header")),
            (false, op::HEADER | op::FOOTER | op::DATA_END) => {
                return Err(file_error(format!(
                    "a misplaced record (opcode {opcode:#04x}) in the data section"
                )))
            }
            (false, op::CHUNK) => check_chunk(body)?,
            (false, _) => {}
        }
        first = false;
        Ok(())
    })?;
    if first {
        return Err(file_error("the data section has no header record"));
    }
    let summary = bytes
        .get(summary_start..footer_start)
        .ok_or(McapError::BadFooter)?;
    walk_records(summary, "summary section", |opcode, _| match opcode {
        op::SCHEMA
        | op::CHANNEL
        | op::STATISTICS
        | op::CHUNK_INDEX
        | op::ATTACHMENT_INDEX
        | op::METADATA_INDEX
        | op::SUMMARY_OFFSET
        | 0x80..=0xFF => Ok(()),
        _ => Err(file_error(format!(
            "a record with opcode {opcode:#04x} in the summary section"
        ))),
    })
}

/// Checks one chunk record body: uncompressed, its records tile its data exactly.
fn check_chunk(body: &[u8]) -> Result<()> {
    // start time (8), end time (8), uncompressed size (8), CRC (4), compression (4 + n),
    // compressed size (8), records.
    let bad = || file_error("a chunk record with an inconsistent header");
    let name_len = le_u32(body, 28)
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(bad)?;
    let name_end = 32usize.checked_add(name_len).ok_or_else(bad)?;
    let name = body.get(32..name_end).ok_or_else(bad)?;
    if !name.is_empty() {
        return Err(
            McapError::UnsupportedCompression(String::from_utf8_lossy(name).into_owned()).into(),
        );
    }
    let uncompressed_size = le_u64(body, 16).ok_or_else(bad)?;
    let compressed_size = le_u64(body, name_end).ok_or_else(bad)?;
    if uncompressed_size != compressed_size {
        return Err(bad());
    }
    let records_start = name_end + 8;
    let records = usize::try_from(compressed_size)
        .ok()
        .and_then(|n| records_start.checked_add(n))
        .and_then(|end| body.get(records_start..end))
        .ok_or_else(bad)?;
    walk_records(records, "chunk", |opcode, _| match opcode {
        op::SCHEMA | op::CHANNEL | op::MESSAGE => Ok(()),
        _ => Err(file_error(format!(
            "a record with opcode {opcode:#04x} inside a chunk"
        ))),
    })
}

/// Calls `visit(opcode, body)` for each record of `region`, which the records must tile
/// exactly.
fn walk_records(
    region: &[u8],
    what: &str,
    mut visit: impl FnMut(u8, &[u8]) -> Result<()>,
) -> Result<()> {
    let mut pos = 0;
    while let Some(&opcode) = region.get(pos) {
        let body_start = pos + RECORD_PREFIX_LEN;
        let body = le_u64(region, pos + 1)
            .and_then(|len| usize::try_from(len).ok())
            .and_then(|len| body_start.checked_add(len))
            .and_then(|end| region.get(body_start..end))
            .ok_or_else(|| {
                file_error(format!(
                    "a record (opcode {opcode:#04x}) runs past the end of its {what}"
                ))
            })?;
        visit(opcode, body)?;
        pos = body_start + body.len();
    }
    Ok(())
}

/// Where in the file a record was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    BeforeHeader,
    Data,
    Summary,
    Done,
}

/// What a pass over all records collected.
struct Scan {
    section: Section,
    accumulator: ChannelAccumulator<'static>,
    channel_ids: BTreeSet<u16>,
    messages: HashMap<u16, Vec<StoredMessage>>,
    stats: Option<records::Statistics>,
}

/// Reads every record from start to end (chunks unpacked) with the `mcap` crate's linear
/// reader, checking chunk, data and summary CRCs, the end magic and that nothing follows.
fn scan_records(bytes: &[u8]) -> Result<Scan> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_check_finishes_after_end_magic(true)
            .with_record_length_limit(bytes.len()),
    );
    let mut scan = Scan {
        section: Section::BeforeHeader,
        accumulator: ChannelAccumulator::default(),
        channel_ids: BTreeSet::new(),
        messages: HashMap::new(),
        stats: None,
    };
    let mut rest = bytes;
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(need) => {
                let (head, tail) = rest.split_at(need.min(rest.len()));
                reader.insert(head.len()).copy_from_slice(head);
                reader.notify_read(head.len());
                rest = tail;
            }
            LinearReadEvent::Record { opcode, data } => scan.record(opcode, data)?,
        }
    }
    if scan.section != Section::Done {
        return Err(McapError::BadFooter.into());
    }
    Ok(scan)
}

impl Scan {
    fn record(&mut self, opcode: u8, data: &[u8]) -> Result<()> {
        if self.section == Section::BeforeHeader && opcode != op::HEADER {
            return Err(file_error("the first record is not a header"));
        }
        match opcode {
            op::HEADER => {
                if self.section != Section::BeforeHeader {
                    return Err(file_error("a second header record"));
                }
                mcap::parse_record(opcode, data)?;
                self.section = Section::Data;
            }
            op::SCHEMA => {
                if let Record::Schema { header, data } = mcap::parse_record(opcode, data)? {
                    self.accumulator.add_schema_from_slice(header, &data)?;
                }
            }
            op::CHANNEL => {
                if let Record::Channel(channel) = mcap::parse_record(opcode, data)? {
                    self.channel_ids.insert(channel.id);
                    self.accumulator.add_channel(channel)?;
                }
            }
            op::MESSAGE => {
                if self.section != Section::Data {
                    return Err(file_error("a message record outside the data section"));
                }
                if let Record::Message { header, data } = mcap::parse_record(opcode, data)? {
                    if self.accumulator.get(header.channel_id).is_none() {
                        return Err(
                            McapError::UnknownChannel(header.sequence, header.channel_id).into(),
                        );
                    }
                    self.messages
                        .entry(header.channel_id)
                        .or_default()
                        .push(StoredMessage {
                            sequence: header.sequence,
                            log_time: header.log_time,
                            data: data.into_owned(),
                        });
                }
            }
            op::DATA_END => {
                if self.section != Section::Data {
                    return Err(file_error("a misplaced data end record"));
                }
                self.section = Section::Summary;
            }
            op::STATISTICS => {
                if self.section != Section::Summary || self.stats.is_some() {
                    return Err(file_error("a misplaced or repeated statistics record"));
                }
                if let Record::Statistics(stats) = mcap::parse_record(opcode, data)? {
                    self.stats = Some(stats);
                }
            }
            op::FOOTER => {
                if self.section != Section::Summary {
                    return Err(file_error("a footer before the data end record"));
                }
                self.section = Section::Done;
            }
            // Indexes, summary offsets, attachments, metadata and unknown records carry
            // nothing this reader needs; the CRCs already cover them.
            _ => {}
        }
        Ok(())
    }

    /// Checks the summary (read through the footer) against the records read, and builds
    /// the reader.
    fn check_summary(mut self, bytes: &[u8]) -> Result<McapReader> {
        let summary = mcap::Summary::read(bytes)?.ok_or_else(|| {
            file_error("the file has no summary section (oac files always have one)")
        })?;
        let stats = summary
            .stats
            .as_ref()
            .ok_or_else(|| file_error("the summary has no statistics record"))?;
        if self.stats.as_ref() != Some(stats) {
            return Err(file_error(
                "the statistics found by the footer differ from those read in order",
            ));
        }
        if summary.channels.len() != self.channel_ids.len()
            || usize::try_from(stats.channel_count).ok() != Some(self.channel_ids.len())
        {
            return Err(file_error(format!(
                "{} channels read, the summary lists {} and counts {}",
                self.channel_ids.len(),
                summary.channels.len(),
                stats.channel_count
            )));
        }
        let total: usize = self.messages.values().map(Vec::len).sum();
        if u64::try_from(total).ok() != Some(stats.message_count) {
            return Err(file_error(format!(
                "{total} messages read, the statistics count {}",
                stats.message_count
            )));
        }
        if let Some(id) = stats
            .channel_message_counts
            .keys()
            .find(|id| !self.channel_ids.contains(id))
        {
            return Err(file_error(format!(
                "the statistics count messages of unknown channel {id}"
            )));
        }
        let mut channels = Vec::with_capacity(self.channel_ids.len());
        for &id in &self.channel_ids {
            let channel = self
                .accumulator
                .get(id)
                .ok_or(McapError::UnknownChannel(0, id))?;
            if summary.channels.get(&id) != Some(&channel) {
                return Err(file_error(format!(
                    "channel {id} ({:?}) differs between data and summary",
                    channel.topic
                )));
            }
            let messages = self.messages.remove(&id).unwrap_or_default();
            let counted = stats.channel_message_counts.get(&id).copied().unwrap_or(0);
            if u64::try_from(messages.len()).ok() != Some(counted) {
                return Err(malformed(
                    &channel.topic,
                    format!(
                        "{} messages read, the statistics count {counted}",
                        messages.len()
                    ),
                ));
            }
            channels.push(StoredChannel { channel, messages });
        }
        Ok(McapReader { channels })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_known_answer() {
        // The CRC-32 check value of "123456789" (e.g. the catalogue of parametrised CRC
        // algorithms, CRC-32/ISO-HDLC).
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn log_time_mapping() {
        assert_eq!(log_time_ns(1.5, 0.0), 1_500_000_000);
        assert_eq!(log_time_ns(-1.0, 0.0), 0);
        assert_eq!(log_time_ns(-1.0, -2.0), 1_000_000_000);
        assert_eq!(log_time_ns(1e300, 0.0), u64::MAX);
        assert_eq!(log_time_ns(0.1e-9, 0.0), 0);
        assert_eq!(log_time_ns(0.6e-9, 0.0), 1);
    }

    #[test]
    fn messages_are_strict_json_objects() {
        let obj = parse_object(
            br#" {"t": -2.5e3, "a": [1, true, false, null, {}], "s": "x\"\u00e9\n"} "#,
        )
        .unwrap();
        assert_eq!(number_field(&obj, "t"), Ok(-2500.0));
        assert_eq!(string_field(&obj, "s"), Ok("x\"é\n"));
        assert_eq!(array_field(&obj, "a").unwrap().len(), 5);
        assert!(number_field(&obj, "s")
            .unwrap_err()
            .contains("not a number"));
        assert!(string_field(&obj, "missing")
            .unwrap_err()
            .contains("missing field"));
        let deep = format!("{{\"t\":{}1{}}}", "[".repeat(10_000), "]".repeat(10_000));
        for bad in [
            "",
            "[1]",
            "{\"t\":01}",
            "{\"t\":1.}",
            "{\"t\":+1}",
            "{\"t\":NaN}",
            "{\"t\":1e400}",
            "{\"a\":[1,]}",
            "{\"a\":1,}",
            "{\"a\":1 \"b\":2}",
            "{\"a\":1,\"a\":2}",
            "{\"a\":[{\"b\":1,\"b\":1}]}",
            "{\"a\":\"\\x\"}",
            "{\"a\":\"\\ud800\"}",
            "{\"a\":\"a\u{1}b\"}",
            "{} {}",
            &deep,
        ] {
            assert!(parse_object(bad.as_bytes()).is_err(), "accepted {bad:?}");
        }
        assert!(parse_object(&[b'{', b'"', 0xff, b'"', b':', b'1', b'}']).is_err());
    }

    #[test]
    fn json_numbers_round_trip_bit_exactly() {
        // Random bit patterns: serde_json writes them exactly, but reads about 30 % of
        // them back 1 ulp off unless its `float_roundtrip` feature is on.
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..20_000 {
            // xorshift64*: arbitrary bit patterns, all exponents.
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            let x = f64::from_bits(state.wrapping_mul(0x2545_F491_4F6C_DD1D));
            if !x.is_finite() {
                continue;
            }
            let text = serde_json::to_string(&LabelMessage { t: x, label: "" }).unwrap();
            let (y, _) = decode_label(text.as_bytes()).unwrap();
            assert_eq!(y.to_bits(), x.to_bits(), "{text}");
        }
    }
}
