//! Reading a trace file back into records.
//!
//! The reader scans the data section linearly (it needs no summary or index),
//! so it also reads a file whose writer was killed midway: it keeps every
//! record before the first damaged or missing one (chunks are validated by
//! their CRC as a whole, so a half-written chunk contributes nothing) and says
//! so in [`Trace::truncated`].

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;

use super::channels::{self, Encoding, AXES, EVENTS, JOINTS, WRENCH};
use super::record::{AxesRecord, EventRecord, JointsRecord, WrenchRecord};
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
        return Err(ReadError::NotATrace(
            "it does not start with the MCAP magic bytes".into(),
        ));
    }
    let records = ChunkFlattener::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| ReadError::NotATrace(e.to_string()))?;
    let mut trace = Trace::default();
    let mut topics: HashMap<u16, (String, Encoding)> = HashMap::new();
    let mut data_end = false;
    for record in records {
        let record = match record {
            Ok(record) => record,
            Err(e) => {
                trace.truncated = Some(format!(
                    "damaged or incomplete after the last good record: {e}"
                ));
                break;
            }
        };
        match record {
            Record::Channel(c) => {
                let Some(encoding) = Encoding::of(&c.message_encoding) else {
                    if channels::ALL.contains(&c.topic.as_str()) {
                        return Err(ReadError::NotATrace(format!(
                            "channel {} has message encoding `{}`, not cdr or json",
                            c.topic, c.message_encoding
                        )));
                    }
                    continue;
                };
                topics.insert(c.id, (c.topic, encoding));
            }
            Record::Message { header, data } => {
                let Some((topic, encoding)) = topics.get(&header.channel_id) else {
                    continue;
                };
                add_message(&mut trace, topic, *encoding, &data)?;
            }
            Record::Metadata(m) => {
                trace.metadata.insert(m.name, m.metadata);
            }
            Record::DataEnd(_) => {
                data_end = true;
                break;
            }
            _ => {}
        }
    }
    if !data_end && trace.truncated.is_none() {
        trace.truncated =
            Some("the file ends before its data-end record (the writer was stopped)".into());
    }
    if topics
        .values()
        .all(|(t, _)| !channels::ALL.contains(&t.as_str()))
    {
        return Err(ReadError::NotATrace(
            "none of the /fprog channels is in it".into(),
        ));
    }
    Ok(trace)
}

fn add_message(
    trace: &mut Trace,
    topic: &str,
    encoding: Encoding,
    data: &[u8],
) -> Result<(), ReadError> {
    match topic {
        AXES => {
            let r = channels::decode_axes(data, encoding)
                .map_err(|e| bad(AXES, trace.axes.len(), e))?;
            trace.axes.push(r);
        }
        JOINTS => {
            let r = channels::decode_joints(data, encoding)
                .map_err(|e| bad(JOINTS, trace.joints.len(), e))?;
            trace.joints.push(r);
        }
        WRENCH => {
            let r = channels::decode_wrench(data, encoding)
                .map_err(|e| bad(WRENCH, trace.wrench.len(), e))?;
            trace.wrench.push(r);
        }
        EVENTS => {
            let r = channels::decode_event(data, encoding)
                .map_err(|e| bad(EVENTS, trace.events.len(), e))?;
            trace.events.push(r);
        }
        _ => {}
    }
    Ok(())
}
