//! Reading a trace file back into records.
//!
//! The reader scans the data section linearly (it needs no summary or index),
//! so it also reads a file whose writer was killed midway: it keeps every
//! record before the first damaged or missing one and says so in
//! [`Trace::truncated`]. A chunk is taken whole or not at all: it is
//! decompressed and its CRC checked before any of its records is used, and a
//! damaged chunk (whose frame is intact) is left out, named in
//! [`Trace::truncated`], and reading goes on after it. A message holding a
//! NaN or an infinity is an error: no fprog trace holds one.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::read::{LinearReader, Options};
use mcap::records::{ChunkHeader, Record};
use mcap::McapError;

use super::channels::{self, Encoding, AXES, EVENTS, JOINTS, LINK, WRENCH};
use super::chunk;
use super::record::{AxesRecord, EventRecord, JointsRecord, LinkRecord, WrenchRecord};
use super::TraceError;

/// A trace read back: its metadata records and the messages of each channel
/// in the order they were written.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Trace {
    /// MCAP Metadata records by name (see [`super::meta`]).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// `/fprog/axes`.
    pub axes: Vec<AxesRecord>,
    /// `/fprog/joints`.
    pub joints: Vec<JointsRecord>,
    /// `/fprog/wrench`.
    pub wrench: Vec<WrenchRecord>,
    /// `/fprog/events`.
    pub events: Vec<EventRecord>,
    /// `/fprog/link` (a serial target's runs only).
    pub link: Vec<LinkRecord>,
    /// `Some(why)` when the file ended early or was damaged: the records are
    /// those before that point.
    pub truncated: Option<String>,
}

impl Trace {
    /// The value of metadata entry `key` of record `name`, if present.
    pub fn meta(&self, name: &str, key: &str) -> Option<&str> {
        self.metadata.get(name)?.get(key).map(String::as_str)
    }

    /// The time span covered by the per-cycle channel (first, last), if any.
    pub fn time_span(&self) -> Option<(f64, f64)> {
        Some((self.axes.first()?.t, self.axes.last()?.t))
    }
}

/// Reads the trace at `path` (a complete or truncated fprog MCAP file).
pub fn read(path: &Path) -> Result<Trace, TraceError> {
    let bytes = std::fs::read(path).map_err(|source| TraceError::Io {
        path: path.to_owned(),
        source,
    })?;
    read_bytes(&bytes).map_err(|reason| match reason {
        ReadError::NotATrace(reason) => TraceError::NotATrace {
            path: path.to_owned(),
            reason,
        },
        ReadError::Trace(e) => e,
    })
}

enum ReadError {
    NotATrace(String),
    Trace(TraceError),
}

fn bad(channel: &str, index: usize, reason: String) -> ReadError {
    ReadError::Trace(TraceError::BadMessage {
        channel: channel.to_owned(),
        index,
        reason,
    })
}

fn read_bytes(bytes: &[u8]) -> Result<Trace, ReadError> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(ReadError::NotATrace(if bytes.is_empty() {
            "the file is empty".into()
        } else {
            "it does not start with the MCAP magic bytes".into()
        }));
    }
    // Chunks come whole, so that a chunk is checked (CRC, decompression)
    // before any of its records is taken: a damaged chunk contributes nothing.
    let records = LinearReader::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| ReadError::NotATrace(e.to_string()))?;
    let mut state = State::default();
    let mut data_end = false;
    let mut damaged: Vec<String> = Vec::new();
    let mut records = records.into_iter();
    for record in records.by_ref() {
        let record = match record {
            Ok(record) => record,
            Err(e) => {
                state.trace.truncated = Some(format!(
                    "damaged or incomplete after the last good record: {}",
                    record_error(e)
                ));
                break;
            }
        };
        match record {
            Record::Chunk { header, data } => {
                damaged.extend(state.take_chunk(header, &data)?);
            }
            Record::DataEnd(_) => {
                data_end = true;
                break;
            }
            record => state.take(record)?,
        }
    }
    damaged.append(&mut state.skipped);
    if data_end {
        // The summary's statistics count every message written: fewer read
        // is damage that nothing else showed (no data-section CRC is kept).
        // A chunk left out already says that its messages are missing.
        if let Some(counts) = summary_counts(records).filter(|_| damaged.is_empty()) {
            damaged.extend(state.missing(&counts));
        }
    }
    let mut trace = state.trace;
    note_truncation(&mut trace, data_end, bytes.ends_with(mcap::MAGIC), damaged);
    if state
        .topics
        .values()
        .all(|(t, _)| !channels::ALL.contains(&t.as_str()))
    {
        return Err(ReadError::NotATrace(match &trace.truncated {
            Some(why) => format!("it holds none of the /fprog channels: {why}"),
            None => "none of the /fprog channels is in it".into(),
        }));
    }
    Ok(trace)
}

/// What the summary says was written: the messages per channel id that
/// its statistics count, and the topic of each channel id (if the summary
/// can be read as far as its statistics).
type Written = (BTreeMap<u16, u64>, HashMap<u16, String>);

fn summary_counts<'a>(
    records: impl Iterator<Item = Result<Record<'a>, McapError>>,
) -> Option<Written> {
    let mut topics = HashMap::new();
    for record in records {
        match record {
            Ok(Record::Channel(c)) => {
                topics.insert(c.id, c.topic);
            }
            Ok(Record::Statistics(s)) => return Some((s.channel_message_counts, topics)),
            Ok(_) => {}
            Err(_) => return None,
        }
    }
    None
}

/// Why a record could not be read, in words.
fn record_error(e: McapError) -> String {
    match e {
        // The reader's limit is the file's length.
        McapError::RecordTooLarge { len, .. } => {
            format!("a record claims {len} bytes, more than the file holds (cut short or damaged)")
        }
        e => e.to_string(),
    }
}

/// Sets `trace.truncated` to all that is missing from it: the chunks
/// `damaged` and left out, then a cut-short file (`data_end`: its data-end
/// record was read; `end_magic`: it ends in the MCAP magic bytes).
fn note_truncation(trace: &mut Trace, data_end: bool, end_magic: bool, mut damaged: Vec<String>) {
    if !data_end && trace.truncated.is_none() {
        trace.truncated =
            Some("the file ends before its data-end record (the writer was stopped)".into());
    }
    if data_end && !end_magic {
        trace.truncated = Some(
            "the summary after the data is cut short (every message is here; \
             viewers that seek by the index need the summary)"
                .into(),
        );
    }
    if let Some(why) = trace.truncated.take() {
        damaged.push(why);
    }
    if !damaged.is_empty() {
        trace.truncated = Some(damaged.join("; "));
    }
}

/// What the reader has gathered so far.
#[derive(Default)]
struct State {
    trace: Trace,
    topics: HashMap<u16, (String, Encoding)>,
    /// The messages read on a channel of a known topic, by channel id.
    counts: HashMap<u16, u64>,
    /// Records skipped as damaged, in words.
    skipped: Vec<String>,
}

impl State {
    /// The messages of fprog's channels that the summary counts (`written`)
    /// and that were not read, in words.
    fn missing(&self, (counts, topics): &Written) -> Option<String> {
        let mut total = 0;
        let mut each = Vec::new();
        for (id, &count) in counts {
            let Some(topic) = topics
                .get(id)
                .filter(|t| channels::ALL.contains(&t.as_str()))
            else {
                continue;
            };
            // Messages read on a channel of another name (a damaged channel
            // record) are not the summary's.
            let same = self.topics.get(id).is_some_and(|(t, _)| t == topic);
            let read = if same {
                self.counts.get(id).copied().unwrap_or(0)
            } else {
                0
            };
            if read < count {
                total += count - read;
                each.push(format!("{} of {topic}", count - read));
            }
        }
        (total > 0).then(|| {
            format!(
                "{total} messages that the summary counts are missing, damaged where no \
                 CRC shows it ({})",
                each.join(", ")
            )
        })
    }

    /// Takes the records of a chunk, all or none: `Some` says why a
    /// damaged one is left out.
    fn take_chunk(
        &mut self,
        header: ChunkHeader,
        data: &[u8],
    ) -> Result<Option<String>, ReadError> {
        let span = (header.message_start_time, header.message_end_time);
        let mut bytes = Vec::new();
        match chunk::records(&header, data, &mut bytes) {
            Ok(inner) => {
                for record in inner {
                    self.take(record)?;
                }
                Ok(None)
            }
            Err(e) => Ok(Some(format!(
                "the chunk of t = {} s to {} s is damaged and left out: {e}",
                span.0 as f64 * 1e-9,
                span.1 as f64 * 1e-9
            ))),
        }
    }

    /// Takes one record of the data section (outside or inside a chunk).
    fn take(&mut self, record: Record) -> Result<(), ReadError> {
        match record {
            Record::Channel(c) => {
                let Some(encoding) = Encoding::of(&c.message_encoding) else {
                    if channels::ALL.contains(&c.topic.as_str()) {
                        return Err(ReadError::NotATrace(format!(
                            "channel {} has message encoding `{}`, not cdr or json",
                            c.topic, c.message_encoding
                        )));
                    }
                    return Ok(());
                };
                self.topics.insert(c.id, (c.topic, encoding));
            }
            Record::Message { header, data } => {
                if let Some((topic, encoding)) = self.topics.get(&header.channel_id) {
                    *self.counts.entry(header.channel_id).or_insert(0) += 1;
                    add_message(&mut self.trace, topic, *encoding, &data)?;
                }
            }
            Record::Metadata(m) => {
                self.trace.metadata.insert(m.name, m.metadata);
            }
            // Opcodes below 0x80 are the specification's: an unknown one
            // is a damaged record (a chunk's opcode, say), not another
            // tool's own record.
            Record::Unknown { opcode, data } if opcode < 0x80 => {
                self.skipped.push(format!(
                    "a record of unknown opcode {opcode:#04x} ({} bytes) is damaged and left out",
                    data.len()
                ));
            }
            _ => {}
        }
        Ok(())
    }
}

/// Refuses what no fprog trace holds: a NaN or an infinity.
fn finite(channel: &str, index: usize, check: Result<(), TraceError>) -> Result<(), ReadError> {
    check.map_err(|e| bad(channel, index, e.to_string()))
}

fn add_message(
    trace: &mut Trace,
    topic: &str,
    encoding: Encoding,
    data: &[u8],
) -> Result<(), ReadError> {
    match topic {
        AXES => {
            let i = trace.axes.len();
            let r = channels::decode_axes(data, encoding).map_err(|e| bad(AXES, i, e))?;
            finite(AXES, i, channels::check_axes(&r))?;
            trace.axes.push(r);
        }
        JOINTS => {
            let i = trace.joints.len();
            let r = channels::decode_joints(data, encoding).map_err(|e| bad(JOINTS, i, e))?;
            finite(JOINTS, i, channels::check_joints(&r))?;
            trace.joints.push(r);
        }
        WRENCH => {
            let i = trace.wrench.len();
            let r = channels::decode_wrench(data, encoding).map_err(|e| bad(WRENCH, i, e))?;
            finite(WRENCH, i, channels::check_wrench(&r))?;
            trace.wrench.push(r);
        }
        LINK if encoding == Encoding::Cdr => {
            let i = trace.link.len();
            let r = channels::decode_link(data).map_err(|e| bad(LINK, i, e))?;
            finite(LINK, i, channels::check_link(&r))?;
            trace.link.push(r);
        }
        EVENTS => {
            let i = trace.events.len();
            let r = channels::decode_event(data, encoding).map_err(|e| bad(EVENTS, i, e))?;
            let check = match r.t.is_finite() {
                true => Ok(()),
                false => Err(TraceError::NotFinite {
                    channel: EVENTS,
                    field: "t",
                    t: r.t,
                }),
            };
            finite(EVENTS, i, check)?;
            trace.events.push(r);
        }
        _ => {}
    }
    Ok(())
}
