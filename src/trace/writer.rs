//! A streaming MCAP writer that compresses each chunk in one call.
//!
//! The `mcap` crate's writer feeds every field of every message separately
//! through CRC and streaming-compression layers; with about ten small writes
//! per message that costs 2 µs per control cycle (`cargo bench --bench
//! trace`, `mcap-crate`), four times the whole simulated cycle. This writer
//! appends message records to a plain buffer and compresses and checksums the
//! finished chunk at once. It writes what the crate's reader and the official
//! readers expect; the records it writes are the crate's own
//! ([`mcap::records`]) serialized by the crate's `binrw` definitions, except
//! the per-message record and the message index, which are laid out here
//! (MCAP specification, "Message": opcode, length, channel, sequence, times,
//! data; "Message Index": channel, the entries' byte length, then each
//! entry's time and offset), the bytes `binrw` would write.
//!
//! Invariants:
//! - The file is a valid MCAP prefix after every [`ChunkedWriter::close_chunk`]:
//!   each chunk record is written whole, followed by its message indexes, and
//!   the output is flushed, so a writer killed at any byte leaves every
//!   completed chunk readable.
//! - [`ChunkedWriter::finish`] writes the data end, the summary (schemas,
//!   channels, statistics, chunk and metadata indexes), the summary offsets and
//!   the footer, so readers can seek by index.
//! - CRCs: every chunk's uncompressed CRC-32 is written; the data-section and
//!   summary CRCs are 0, which the specification defines as "not computed".
//! - An lz4 chunk is one frame of independent blocks, a block per chunk up
//!   to 4 MiB ([`super::lz4frame`]), compressed from the chunk in place.
//! - The chunk and compression buffers grow to a chunk's size once and are
//!   reused, and so are the per-channel message index lists; a message is
//!   encoded straight into the open chunk ([`ChunkedWriter::message_with`]).

use std::collections::BTreeMap;
use std::io::{self, Cursor, Write};

use binrw::BinWrite;
use mcap::records::{self, op};

/// The chunk compression of a trace file, with its level.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Compression {
    /// zstd at a level (negative levels are zstd's fast modes).
    Zstd(i32),
    /// lz4 frames at a level: 0 (as 1 and 2) is lz4's default fast mode,
    /// a negative level -N its acceleration (`lz4 --fast=N`), 3 and above
    /// its slow high-compression modes.
    Lz4(i32),
    /// Stored uncompressed.
    None,
}

impl Compression {
    fn name(self) -> &'static str {
        match self {
            Compression::Zstd(_) => "zstd",
            Compression::Lz4(_) => "lz4",
            Compression::None => "",
        }
    }
}

/// What [`ChunkedWriter::finish`] reports.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct WriterSummary {
    /// Messages per channel id.
    pub channel_message_counts: BTreeMap<u16, u64>,
    /// Chunks written.
    pub chunks: u32,
    /// Bytes written in all.
    pub bytes: u64,
}

/// The open chunk: its uncompressed records and message indexes.
#[derive(Default)]
struct Chunk {
    records: Vec<u8>,
    /// (first, last) log time of its messages.
    times: Option<(u64, u64)>,
    /// Message index entries (log time, offset in `records`) of channel id
    /// `i + 1` at `i` (ids are given out from 1 in order).
    indexes: Vec<Vec<(u64, u64)>>,
}

/// The bytes of a message record before its data: channel, sequence, two times.
const MESSAGE_HEADER: u64 = 2 + 4 + 8 + 8;

/// Writes an MCAP file; see the module doc.
pub struct ChunkedWriter<W: Write> {
    out: W,
    /// Bytes written to `out` so far.
    position: u64,
    compression: Compression,
    zstd: Option<zstd::bulk::Compressor<'static>>,
    chunk: Chunk,
    compressed: Vec<u8>,
    scratch: Vec<u8>,
    schemas: Vec<(records::SchemaHeader, Vec<u8>)>,
    channels: Vec<records::Channel>,
    chunk_indexes: Vec<records::ChunkIndex>,
    metadata_indexes: Vec<records::MetadataIndex>,
    statistics: records::Statistics,
    /// Messages of channel id `i + 1` at `i`, moved into `statistics` at the end.
    message_counts: Vec<u64>,
}

fn binrw_error(e: binrw::Error) -> io::Error {
    io::Error::other(e.to_string())
}

/// Serializes a `binrw` record body into `out` (cleared first).
fn body<T>(value: &T, out: &mut Vec<u8>) -> io::Result<()>
where
    T: for<'a> BinWrite<Args<'a> = ()>,
{
    out.clear();
    value.write_le(&mut Cursor::new(out)).map_err(binrw_error)
}

impl<W: Write> ChunkedWriter<W> {
    /// Writes the magic and the header record.
    pub fn new(
        out: W,
        profile: &str,
        library: &str,
        compression: Compression,
    ) -> io::Result<ChunkedWriter<W>> {
        let zstd = match compression {
            Compression::Zstd(level) => Some(zstd::bulk::Compressor::new(level)?),
            _ => None,
        };
        let mut w = ChunkedWriter {
            out,
            position: 0,
            compression,
            zstd,
            chunk: Chunk::default(),
            compressed: Vec::new(),
            scratch: Vec::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            chunk_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            statistics: records::Statistics::default(),
            message_counts: Vec::new(),
        };
        w.put(mcap::MAGIC)?;
        let header = records::Header {
            profile: profile.to_owned(),
            library: library.to_owned(),
        };
        w.record(op::HEADER, &header)?;
        Ok(w)
    }

    fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Writes opcode, length and a body already in `scratch`.
    fn put_scratch(&mut self, opcode: u8) -> io::Result<()> {
        let scratch = std::mem::take(&mut self.scratch);
        let result = self
            .put(&[opcode])
            .and_then(|()| self.put(&(scratch.len() as u64).to_le_bytes()))
            .and_then(|()| self.put(&scratch));
        self.scratch = scratch;
        result
    }

    fn record<T>(&mut self, opcode: u8, value: &T) -> io::Result<()>
    where
        T: for<'a> BinWrite<Args<'a> = ()>,
    {
        body(value, &mut self.scratch)?;
        self.put_scratch(opcode)
    }

    fn schema_body(
        header: &records::SchemaHeader,
        data: &[u8],
        out: &mut Vec<u8>,
    ) -> io::Result<()> {
        body(header, out)?;
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(data);
        Ok(())
    }

    /// Adds a schema (written at once and again in the summary); returns its id.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        let header = records::SchemaHeader {
            id: self.schemas.len() as u16 + 1,
            name: name.to_owned(),
            encoding: encoding.to_owned(),
        };
        let mut scratch = std::mem::take(&mut self.scratch);
        Self::schema_body(&header, data, &mut scratch)?;
        self.scratch = scratch;
        self.put_scratch(op::SCHEMA)?;
        let id = header.id;
        self.schemas.push((header, data.to_owned()));
        Ok(id)
    }

    /// Adds a channel (written at once and again in the summary); returns its id.
    pub fn add_channel(&mut self, schema_id: u16, topic: &str, encoding: &str) -> io::Result<u16> {
        let channel = records::Channel {
            id: self.channels.len() as u16 + 1,
            schema_id,
            topic: topic.to_owned(),
            message_encoding: encoding.to_owned(),
            metadata: BTreeMap::new(),
        };
        self.record(op::CHANNEL, &channel)?;
        let id = channel.id;
        self.statistics.channel_message_counts.insert(id, 0);
        let slots = usize::from(id).max(self.chunk.indexes.len());
        self.chunk.indexes.resize(slots, Vec::new());
        self.message_counts.resize(slots, 0);
        self.channels.push(channel);
        Ok(id)
    }

    /// Writes a metadata record between chunks (the open chunk is closed first).
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        self.close_chunk()?;
        let offset = self.position;
        let record = records::Metadata {
            name: name.to_owned(),
            metadata: metadata.clone(),
        };
        self.record(op::METADATA, &record)?;
        self.metadata_indexes.push(records::MetadataIndex {
            offset,
            length: self.position - offset,
            name: name.to_owned(),
        });
        self.statistics.metadata_count += 1;
        Ok(())
    }

    /// Appends a message record to the open chunk (no I/O).
    pub fn message(&mut self, channel_id: u16, sequence: u32, log_time: u64, data: &[u8]) {
        self.message_with(channel_id, sequence, log_time, |out| {
            out.extend_from_slice(data)
        });
    }

    /// Appends a message record to the open chunk, its data written by
    /// `encode` at the end of the buffer it is handed (which holds the
    /// chunk so far: `encode` only appends). No I/O, and no allocation
    /// once the chunk's buffer and index lists have grown.
    pub fn message_with(
        &mut self,
        channel_id: u16,
        sequence: u32,
        log_time: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) {
        debug_assert!(
            self.statistics
                .channel_message_counts
                .contains_key(&channel_id),
            "message on channel {channel_id}, which was never added"
        );
        let chunk = &mut self.chunk;
        let r = &mut chunk.records;
        let start = r.len();
        let mut head = [0u8; 31];
        head[0] = op::MESSAGE;
        // head[1..9]: the record's length, known once the data is written.
        head[9..11].copy_from_slice(&channel_id.to_le_bytes());
        head[11..15].copy_from_slice(&sequence.to_le_bytes());
        head[15..23].copy_from_slice(&log_time.to_le_bytes());
        head[23..31].copy_from_slice(&log_time.to_le_bytes()); // publish time
        r.extend_from_slice(&head);
        encode(r);
        let length = MESSAGE_HEADER + (r.len() - start - head.len()) as u64;
        r[start + 1..start + 9].copy_from_slice(&length.to_le_bytes());

        let slot = usize::from(channel_id).wrapping_sub(1);
        if slot >= chunk.indexes.len() {
            // Only for an id never added (see the assertion above).
            chunk.indexes.resize(slot.saturating_add(1), Vec::new());
            self.message_counts.resize(chunk.indexes.len(), 0);
        }
        chunk.indexes[slot].push((log_time, start as u64));
        self.message_counts[slot] += 1;
        chunk.times = Some(match chunk.times {
            None => (log_time, log_time),
            Some((first, last)) => (first.min(log_time), last.max(log_time)),
        });
        // (the statistics' first and last times are the chunks', taken
        // in when a chunk closes)
        self.statistics.message_count += 1;
    }

    /// Uncompressed bytes in the open chunk.
    pub fn chunk_len(&self) -> usize {
        self.chunk.records.len()
    }

    /// Compresses the open chunk and writes it with its message indexes,
    /// then flushes the output. Nothing happens when the chunk is empty.
    pub fn close_chunk(&mut self) -> io::Result<()> {
        let Some((start, end)) = self.chunk.times else {
            return Ok(());
        };
        let raw = &self.chunk.records;
        let data: &[u8] = match self.compression {
            Compression::None => raw,
            Compression::Zstd(_) => {
                self.compressed.clear();
                let bound = zstd::zstd_safe::compress_bound(raw.len());
                self.compressed.reserve(bound);
                let zstd = self.zstd.as_mut().expect("a zstd context with zstd");
                zstd.compress_to_buffer(raw, &mut self.compressed)?;
                &self.compressed
            }
            Compression::Lz4(level) => {
                let length = super::lz4frame::compress_frame(raw, level, &mut self.compressed)?;
                &self.compressed[..length]
            }
        };
        let header = records::ChunkHeader {
            message_start_time: start,
            message_end_time: end,
            uncompressed_size: raw.len() as u64,
            uncompressed_crc: crc32fast::hash(raw),
            compression: self.compression.name().to_owned(),
            compressed_size: data.len() as u64,
        };
        let mut head = std::mem::take(&mut self.scratch);
        body(&header, &mut head)?;
        let chunk_start = self.position;
        let length = head.len() as u64 + data.len() as u64;
        let mut frame = [0u8; 9];
        frame[0] = op::CHUNK;
        frame[1..].copy_from_slice(&length.to_le_bytes());
        // `data` borrows self's buffers: write through the fields directly.
        self.out.write_all(&frame)?;
        self.out.write_all(&head)?;
        self.out.write_all(data)?;
        self.position += 9 + length;
        self.scratch = head;

        let indexes_start = self.position;
        let offsets = self.write_message_indexes()?;
        self.chunk_indexes.push(records::ChunkIndex {
            message_start_time: start,
            message_end_time: end,
            chunk_start_offset: chunk_start,
            chunk_length: 9 + length,
            message_index_offsets: offsets,
            message_index_length: self.position - indexes_start,
            compression: self.compression.name().to_owned(),
            compressed_size: header.compressed_size,
            uncompressed_size: header.uncompressed_size,
        });
        let stats = &mut self.statistics;
        // every message is in a chunk: the first chunk's start is the first
        // message's time, the later ones only lower it
        stats.message_start_time = if stats.chunk_count == 0 {
            start
        } else {
            stats.message_start_time.min(start)
        };
        stats.message_end_time = stats.message_end_time.max(end);
        stats.chunk_count += 1;
        self.chunk.records.clear();
        self.chunk.times = None;
        self.out.flush()
    }

    /// Writes the open chunk's message index records, one per channel with
    /// messages in it, in the order of the channel ids, and empties the
    /// lists; returns where each was written.
    fn write_message_indexes(&mut self) -> io::Result<BTreeMap<u16, u64>> {
        let mut offsets = BTreeMap::new();
        let mut indexes = std::mem::take(&mut self.chunk.indexes);
        let mut result = Ok(());
        for (slot, entries) in indexes.iter_mut().enumerate() {
            if entries.is_empty() || result.is_err() {
                entries.clear();
                continue;
            }
            // `slot` < the number of channel ids, all u16.
            let channel_id = (slot + 1) as u16;
            offsets.insert(channel_id, self.position);
            let mut body = std::mem::take(&mut self.scratch);
            body.clear();
            body.extend_from_slice(&channel_id.to_le_bytes());
            body.extend_from_slice(&((16 * entries.len()) as u32).to_le_bytes());
            for (log_time, offset) in entries.iter() {
                body.extend_from_slice(&log_time.to_le_bytes());
                body.extend_from_slice(&offset.to_le_bytes());
            }
            self.scratch = body;
            result = self.put_scratch(op::MESSAGE_INDEX);
            entries.clear();
        }
        self.chunk.indexes = indexes;
        result.map(|()| offsets)
    }

    /// Moves the message counts by channel into the statistics record.
    fn count_messages(&mut self) {
        for (slot, &count) in self.message_counts.iter().enumerate() {
            if count > 0 {
                let channel_id = (slot + 1) as u16;
                self.statistics
                    .channel_message_counts
                    .insert(channel_id, count);
            }
        }
    }

    /// Writes a summary offset record for each non-empty group of the
    /// summary, given as (opcode, start), which ends where the next begins
    /// (the last one here).
    fn write_summary_offsets(&mut self, offsets: Vec<(u8, u64)>) -> io::Result<()> {
        let ends: Vec<u64> = offsets
            .iter()
            .skip(1)
            .map(|(_, start)| *start)
            .chain([self.position])
            .collect();
        for ((opcode, start), end) in offsets.into_iter().zip(ends) {
            if end > start {
                let offset = records::SummaryOffset {
                    group_opcode: opcode,
                    group_start: start,
                    group_length: end - start,
                };
                self.record(op::SUMMARY_OFFSET, &offset)?;
            }
        }
        Ok(())
    }

    /// Closes the open chunk, writes the data end, the summary and the
    /// footer, and returns the output and what was written.
    pub fn finish(mut self) -> io::Result<(W, WriterSummary)> {
        self.close_chunk()?;
        self.record(
            op::DATA_END,
            &records::DataEnd {
                data_section_crc: 0,
            },
        )?;
        let summary_start = self.position;
        let mut offsets = Vec::new();

        let group = self.position;
        let schemas = std::mem::take(&mut self.schemas);
        for (header, data) in &schemas {
            let mut scratch = std::mem::take(&mut self.scratch);
            Self::schema_body(header, data, &mut scratch)?;
            self.scratch = scratch;
            self.put_scratch(op::SCHEMA)?;
        }
        offsets.push((op::SCHEMA, group));

        let group = self.position;
        for channel in std::mem::take(&mut self.channels) {
            self.record(op::CHANNEL, &channel)?;
        }
        offsets.push((op::CHANNEL, group));

        let group = self.position;
        self.statistics.schema_count = schemas.len() as u16;
        self.count_messages();
        self.statistics.channel_count = self.statistics.channel_message_counts.len() as u32;
        let statistics = self.statistics.clone();
        self.record(op::STATISTICS, &statistics)?;
        offsets.push((op::STATISTICS, group));

        let group = self.position;
        for index in std::mem::take(&mut self.chunk_indexes) {
            self.record(op::CHUNK_INDEX, &index)?;
        }
        offsets.push((op::CHUNK_INDEX, group));

        let group = self.position;
        for index in std::mem::take(&mut self.metadata_indexes) {
            self.record(op::METADATA_INDEX, &index)?;
        }
        offsets.push((op::METADATA_INDEX, group));

        let summary_offset_start = self.position;
        self.write_summary_offsets(offsets)?;
        let footer = records::Footer {
            summary_start,
            summary_offset_start,
            summary_crc: 0,
        };
        self.record(op::FOOTER, &footer)?;
        self.put(mcap::MAGIC)?;
        self.out.flush()?;
        let summary = WriterSummary {
            channel_message_counts: statistics.channel_message_counts,
            chunks: statistics.chunk_count,
            bytes: self.position,
        };
        Ok((self.out, summary))
    }
}
