//! The recorder: records handed in by the control loop go through a bounded
//! queue to a writer thread that encodes them as ROS 2 CDR and writes a chunked,
//! compressed MCAP file.
//!
//! Invariants:
//! - [`Recorder::cycle`], [`Recorder::axes`] and the other per-cycle pushes
//!   do no I/O and no allocation on the calling thread: they check the
//!   record is finite and copy it into the next slot of the open batch, one
//!   of a fixed set of batches allocated (and touched) at
//!   [`Recorder::create`]. A cycle is written into a slot that holds a
//!   cycle already field by field: one copy of the records, no entry built
//!   on the stack and moved.
//!   A full batch goes to the writer thread whole, which sends it back
//!   emptied: one hand-off per batch of up to [`BATCH`] entries instead of
//!   one per message. The channel that carries them has room for every
//!   batch, so handing one off never waits.
//! - The writer thread polls for batches (parked for [`POLL`] when there is
//!   none) instead of blocking, so a hand-off never has to wake a parked
//!   thread (a system call); only `finish` wakes it.
//! - The writer thread encodes each message straight into the open chunk
//!   ([`ChunkedWriter::message_with`]), in the order the entries were
//!   pushed, closing a chunk after the message that fills it.
//! - The queue holds [`RecorderOptions::queue_capacity`] entries in all (the
//!   open batch's count). A full queue (no batch left to fill) is
//!   [`TraceError::QueueFull`] with [`OnFull::Error`] (a real robot, where
//!   the cycle must not wait), or waits with [`OnFull::Wait`] (a simulated
//!   target, which has no deadline); a record is never dropped.
//! - Chunks are built in memory, compressed in one call and written whole
//!   ([`super::writer`]), and are small (128 KiB by default, under half a
//!   second of cycles), so a writer killed at any byte leaves every completed
//!   chunk readable ([`super::read`] recovers them), and `finish` has little
//!   left to compress.
//! - [`Recorder::finish`] writes the final state and the summary; dropping a
//!   recorder without it (a runtime error, a panic unwinding, an interrupt)
//!   still finishes the file, with `outcome = aborted`.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TryRecvError, TrySendError};
use std::thread::JoinHandle;
use std::time::Duration;

use super::channels::{self, AxesEncoder, ALL};
use super::meta::{FinalState, Metadata, FINAL};
use super::reader::Trace;
use super::record::{AxesRecord, EventRecord, JointsRecord, LinkRecord, WrenchRecord};
use super::writer::ChunkedWriter;
pub use super::writer::Compression;
use super::TraceError;

/// How long the writer thread sleeps when the queue is empty: short enough
/// that `finish` of a short run does not wait on it, long enough to cost no
/// measurable CPU when idle.
pub const POLL: Duration = Duration::from_micros(250);

/// The most entries of a batch handed to the writer thread at once (64
/// cycles: 128 ms of 2 ms cycles); a queue of fewer than 8 × `BATCH`
/// entries has batches of an eighth of it, so that there are eight.
pub const BATCH: usize = 64;

/// What a push does when the queue to the writer is full.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub enum OnFull {
    /// Return [`TraceError::QueueFull`] (a real-time target).
    #[default]
    Error,
    /// Wait for the writer (a simulated target: the run only gets slower).
    Wait,
}

/// How a [`Recorder`] is set up; [`RecorderOptions::default`] suits most runs.
#[derive(Debug)]
pub struct RecorderOptions {
    /// Capacity of the queue to the writer thread, in entries (default 2048,
    /// 4 s of 2 ms cycles, about 1 MB allocated and touched at creation): a
    /// cycle pushed with [`Recorder::cycle`] is one entry, so is an event.
    pub queue_capacity: usize,
    /// Target size of a chunk before compression, in bytes (default 128 KiB:
    /// zstd and lz4 compress it as well as a larger one);
    /// the writer thread closes a chunk and flushes it to the file when it is
    /// full.
    pub chunk_size: u64,
    /// Chunk compression and its level. The default, lz4 with acceleration
    /// 8 (`lz4 --fast=8`), costs the writer thread a fifth less than zstd's
    /// fast mode -3 for files 30 % larger (5.5 MB against 4.2 MB for 120 s
    /// of a six-axis task): measured on the traced run as a whole, where
    /// the writer, once its encoding was made cheap, is what sets the pace
    /// (docs/performance.md, "Trace compression, again"). Golden files use
    /// zstd 19.
    pub compression: Compression,
    /// What a push does on a full queue (default [`OnFull::Error`]).
    pub on_full: OnFull,
    /// The most message bytes (CDR, before compression: the file is
    /// smaller) the trace may take; `None`: no limit. The first cycle that
    /// reaches it is refused with [`TraceError::SizeLimit`], so that the run
    /// stops there; it is recorded, and so is what follows (the halt).
    pub max_bytes: Option<u64>,
    /// When set, the writer thread writes nothing until it receives a message
    /// (or the sender is dropped) on this: a stalled writer, for tests and
    /// benchmarks of the push side.
    pub start_gate: Option<Receiver<()>>,
    /// Whether the trace has the serial link's channel `/fprog/link`.
    pub link: bool,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions {
            queue_capacity: 2048,
            chunk_size: 128 * 1024,
            compression: Compression::Lz4(-8),
            on_full: OnFull::Error,
            max_bytes: None,
            start_gate: None,
            link: false,
        }
    }
}

/// What a finished recording holds.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct TraceStats {
    /// The trace file.
    pub path: PathBuf,
    /// Messages on `/fprog/axes`.
    pub axes: u64,
    /// Messages on `/fprog/joints`.
    pub joints: u64,
    /// Messages on `/fprog/wrench`.
    pub wrench: u64,
    /// Messages on `/fprog/events`.
    pub events: u64,
    /// Chunks in the file.
    pub chunks: u32,
    /// Size of the file in bytes.
    pub bytes: u64,
}

/// One queued entry.
enum Entry {
    /// One control cycle: one entry instead of two or three.
    Cycle(AxesRecord, JointsRecord, Option<WrenchRecord>),
    Axes(AxesRecord),
    Joints(JointsRecord),
    Wrench(WrenchRecord),
    Link(LinkRecord),
    Event(EventRecord),
}

/// Entries handed to the writer thread together: the first `len` of
/// `slots` (the batch length, allocated once). The slots past `len` hold
/// entries already written, to be overwritten in place; the writer thread
/// replaces an event's by a cycle, so that overwriting a slot never frees
/// a string on the control thread.
struct Batch {
    slots: Box<[Entry]>,
    len: usize,
}

impl Batch {
    /// True if every slot is taken.
    fn is_full(&self) -> bool {
        self.len >= self.slots.len()
    }

    /// The next free slot, counted as taken; `None` if the batch is full.
    fn next_slot(&mut self) -> Option<&mut Entry> {
        let slot = self.slots.get_mut(self.len)?;
        self.len += 1;
        Some(slot)
    }
}

/// What the writer thread receives.
enum Item {
    /// Entries to write, in order; the batch goes back emptied.
    Batch(Batch),
    /// Write the final-state metadata (`None`: aborted) and the summary, then stop.
    Finish(Option<BTreeMap<String, String>>),
}

/// The batches of a queue of `capacity` entries: (entries per batch,
/// batches). A run against a robot in real time (`paced`: a serial link)
/// hands every entry over at once: the writer then works a little each
/// cycle, never in a burst of a whole batch that can hold up, on a core
/// shared with it, the kernel worker that flushes the line's bytes.
fn batches(capacity: usize, paced: bool) -> (usize, usize) {
    let most = if paced { 1 } else { BATCH };
    let length = (capacity / 8).clamp(1, most);
    (length, capacity.div_ceil(length))
}

/// Records a run into an MCAP file from a writer thread; see the module doc.
pub struct Recorder {
    sender: Option<SyncSender<Item>>,
    /// Batches the writer thread has emptied.
    returned: Receiver<Batch>,
    /// The batch being filled, if one was taken.
    open: Option<Batch>,
    /// Entries per batch.
    batch_len: usize,
    writer: Option<JoinHandle<Result<TraceStats, TraceError>>>,
    capacity: usize,
    on_full: OnFull,
    size: SizeLimit,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("capacity", &self.capacity)
            .field("batch_len", &self.batch_len)
            .field("open", &self.open.as_ref().map(|b| b.len))
            .field("on_full", &self.on_full)
            .field("size", &self.size)
            .finish_non_exhaustive()
    }
}

/// The bytes a recording has queued, against its limit.
#[derive(Clone, Copy, Debug, Default)]
struct SizeLimit {
    max: Option<u64>,
    queued: u64,
    reported: bool,
    /// Bytes of one axes, joints and wrench message with its record header.
    per_message: [u64; 3],
}

/// The bytes of an MCAP message record besides its data: opcode, length,
/// channel, sequence and two times.
const MESSAGE_OVERHEAD: u64 = 1 + 8 + 2 + 4 + 8 + 8;

impl SizeLimit {
    fn new(max: Option<u64>) -> SizeLimit {
        let mut buffer = Vec::new();
        let mut size = |encode: &dyn Fn(&mut Vec<u8>)| {
            buffer.clear();
            encode(&mut buffer);
            buffer.len() as u64 + MESSAGE_OVERHEAD
        };
        let per_message = [
            size(&|b| channels::encode_axes(&AxesRecord::default(), b)),
            size(&|b| channels::encode_joints(&JointsRecord::default(), b)),
            size(&|b| channels::encode_wrench(&WrenchRecord::default(), b)),
        ];
        SizeLimit {
            max,
            queued: 0,
            reported: false,
            per_message,
        }
    }

    /// Counts `bytes` more; true the first time the total reaches the limit.
    fn add(&mut self, bytes: u64) -> bool {
        self.queued += bytes;
        match self.max {
            Some(max) if self.queued >= max && !self.reported => {
                self.reported = true;
                true
            }
            _ => false,
        }
    }
}

impl Recorder {
    /// Creates the trace file, writes its header, schemas, channels and start
    /// metadata, and starts the writer thread, with default options.
    pub fn create(path: &Path, meta: &Metadata) -> Result<Recorder, TraceError> {
        Recorder::create_with(path, meta, RecorderOptions::default())
    }

    /// Like [`Recorder::create`], with options.
    pub fn create_with(
        path: &Path,
        meta: &Metadata,
        options: RecorderOptions,
    ) -> Result<Recorder, TraceError> {
        let records = meta
            .records()
            .into_iter()
            .map(|(n, m)| (n.to_owned(), m))
            .collect();
        Recorder::create_raw(path, records, options)
    }

    /// Like [`Recorder::create_with`], with the start metadata records given
    /// as they are stored (name, map).
    pub fn create_raw(
        path: &Path,
        metadata: Vec<(String, BTreeMap<String, String>)>,
        options: RecorderOptions,
    ) -> Result<Recorder, TraceError> {
        let io = |source| TraceError::Io {
            path: path.to_owned(),
            source,
        };
        // Opened here, so that an unwritable path is refused before the run;
        // emptied and written by the writer thread: truncating a file that is
        // still being written back (the previous run's) can take milliseconds.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(io)?;
        let compression = options.compression;
        let capacity = options.queue_capacity.max(1);
        let (batch_len, count) = batches(capacity, options.link);
        // Room for every batch and the finish: a hand-off never waits.
        let (sender, receiver) = sync_channel(count + 1);
        let (give_back, returned) = sync_channel(count);
        for _ in 0..count {
            let _ = give_back.try_send(touched_batch(batch_len));
        }
        let path_buf = path.to_owned();
        let chunk_size = options.chunk_size;
        let gate = options.start_gate;
        let link = options.link;
        let writer = std::thread::Builder::new()
            .name("fprog-trace".to_owned())
            .spawn(move || {
                if let Some(gate) = gate {
                    let _ = gate.recv();
                }
                let layout = (compression, chunk_size, link);
                WriterState::start(file, path_buf, metadata, layout)?.run(receiver, give_back)
            })
            .map_err(io)?;
        Ok(Recorder {
            sender: Some(sender),
            returned,
            open: None,
            batch_len,
            writer: Some(writer),
            capacity,
            on_full: options.on_full,
            size: SizeLimit::new(options.max_bytes),
        })
    }

    /// Writes the next slot of the open batch with `fill`, and hands the
    /// batch to the writer thread once it is full. `wait`: wait for an
    /// empty batch rather than fail when there is none. Inlined into the
    /// per-cycle pushes.
    #[inline]
    fn push(
        &mut self,
        fill: impl FnOnce(&mut Entry),
        channel: &'static str,
        t: f64,
        wait: bool,
    ) -> Result<(), TraceError> {
        // The usual case, without a call: a writer, an open batch with room.
        if self.sender.is_some() {
            if let Some(batch) = &mut self.open {
                if let Some(slot) = batch.next_slot() {
                    fill(slot);
                    if batch.is_full() {
                        self.hand_off()?;
                    }
                    return Ok(());
                }
            }
        }
        let capacity = self.capacity;
        let batch = self.room(channel, t, wait)?;
        match batch.next_slot() {
            Some(slot) => fill(slot),
            // `room` leaves a free slot.
            None => {
                return Err(TraceError::QueueFull {
                    channel,
                    t,
                    capacity,
                })
            }
        }
        if batch.is_full() {
            self.hand_off()?;
        }
        Ok(())
    }

    /// The open batch, with room for one more entry: the one open, or an
    /// empty one from the writer thread.
    fn room(
        &mut self,
        channel: &'static str,
        t: f64,
        wait: bool,
    ) -> Result<&mut Batch, TraceError> {
        if self.sender.is_none() {
            return Err(TraceError::WriterStopped);
        }
        if self.open.as_ref().is_some_and(Batch::is_full) {
            // Only if its hand-off found no room, which cannot happen.
            self.hand_off()?;
        }
        if self.open.is_none() {
            self.open = self.take_batch(wait)?;
        }
        if self.open.as_ref().is_none_or(Batch::is_full) {
            return Err(self.full(channel, t));
        }
        self.open.as_mut().ok_or(TraceError::WriterStopped)
    }

    fn full(&self, channel: &'static str, t: f64) -> TraceError {
        TraceError::QueueFull {
            channel,
            t,
            capacity: self.capacity,
        }
    }

    /// An empty batch back from the writer thread; `None` when there is
    /// none and `wait` is false.
    fn take_batch(&mut self, wait: bool) -> Result<Option<Batch>, TraceError> {
        loop {
            match self.returned.try_recv() {
                Ok(batch) => return Ok(Some(batch)),
                // Retry after a pause rather than block in `recv`: a
                // receiver parked in the channel would make the writer's
                // every hand-back a wake-up system call.
                Err(TryRecvError::Empty) if wait => std::thread::sleep(Duration::from_micros(200)),
                Err(TryRecvError::Empty) => return Ok(None),
                Err(TryRecvError::Disconnected) => return Err(TraceError::WriterStopped),
            }
        }
    }

    /// Sends the open batch (if any) to the writer thread.
    fn hand_off(&mut self) -> Result<(), TraceError> {
        let Some(sender) = &self.sender else {
            return Err(TraceError::WriterStopped);
        };
        let Some(batch) = self.open.take() else {
            return Ok(());
        };
        match sender.try_send(Item::Batch(batch)) {
            Ok(()) => Ok(()),
            // The channel has room for every batch: kept open, retried.
            Err(TrySendError::Full(Item::Batch(batch))) => {
                self.open = Some(batch);
                Ok(())
            }
            Err(TrySendError::Full(Item::Finish(_))) => Ok(()),
            Err(TrySendError::Disconnected(_)) => Err(TraceError::WriterStopped),
        }
    }

    fn push_now(
        &mut self,
        fill: impl FnOnce(&mut Entry),
        channel: &'static str,
        t: f64,
    ) -> Result<(), TraceError> {
        let wait = self.on_full == OnFull::Wait;
        self.push(fill, channel, t, wait)
    }

    /// Queues one `/fprog/axes` message (per control cycle; no I/O, no allocation).
    pub fn axes(&mut self, r: &AxesRecord) -> Result<(), TraceError> {
        channels::check_axes(r)?;
        self.push_now(|e| *e = Entry::Axes(*r), channels::AXES, r.t)
    }

    /// Queues one `/fprog/joints` message (per control cycle; no I/O, no allocation).
    pub fn joints(&mut self, r: &JointsRecord) -> Result<(), TraceError> {
        channels::check_joints(r)?;
        self.push_now(|e| *e = Entry::Joints(*r), channels::JOINTS, r.t)
    }

    /// One control cycle's records: axes, joints and, when the sensor
    /// delivered one, a wrench sample. Like [`Recorder::axes`]: no I/O, no
    /// allocation on the calling thread. Inlined into the observer that
    /// calls it every cycle.
    #[inline]
    pub fn cycle(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), TraceError> {
        // One pass over all three records; the checks one by one (which
        // then fail) only to name the record and the field.
        if !channels::cycle_finite(axes, joints, wrench) {
            channels::check_axes(axes)?;
            channels::check_joints(joints)?;
            if let Some(w) = wrench {
                channels::check_wrench(w)?;
            }
        }
        // Into the slot's own records when it holds a cycle (it does but
        // for the first pass and after another entry): no entry on the
        // stack, one copy of the records.
        let fill = |slot: &mut Entry| match slot {
            Entry::Cycle(a, j, w) => {
                copy_axes(axes, a);
                *j = *joints;
                *w = wrench.copied();
            }
            other => *other = Entry::Cycle(*axes, *joints, wrench.copied()),
        };
        let [a, j, w] = self.size.per_message;
        let full = self.size.add(a + j + wrench.map_or(0, |_| w));
        self.push_now(fill, channels::AXES, axes.t)?;
        if full {
            return Err(TraceError::SizeLimit {
                limit: self.size.max.unwrap_or(0),
                t: axes.t,
            });
        }
        Ok(())
    }

    /// Queues one `/fprog/wrench` message (per sensor sample; no I/O, no allocation).
    pub fn wrench(&mut self, r: &WrenchRecord) -> Result<(), TraceError> {
        channels::check_wrench(r)?;
        self.push_now(|e| *e = Entry::Wrench(*r), channels::WRENCH, r.t)
    }

    /// Queues one `/fprog/link` message (per cycle of a serial target; no
    /// I/O, no allocation). Dropped when the trace has no such channel.
    pub fn link(&mut self, r: &LinkRecord) -> Result<(), TraceError> {
        channels::check_link(r)?;
        self.push_now(|e| *e = Entry::Link(*r), channels::LINK, r.t)
    }

    /// Queues one `/fprog/events` message (outside the cycle: allocates, and
    /// waits for room in the queue rather than failing).
    pub fn event(&mut self, t: f64, line: u32, text: &str) -> Result<(), TraceError> {
        if !t.is_finite() {
            return Err(TraceError::NotFinite {
                channel: channels::EVENTS,
                field: "t",
                t,
            });
        }
        let record = EventRecord {
            t,
            line,
            text: text.to_owned(),
        };
        self.push(|e| *e = Entry::Event(record), channels::EVENTS, t, true)
    }

    /// Writes everything queued, the final state and the summary, and closes
    /// the file. Reports the first error the writer thread met.
    pub fn finish(self, final_state: &FinalState) -> Result<TraceStats, TraceError> {
        self.finish_raw(final_state.record())
    }

    /// Like [`Recorder::finish`], with the `fprog.final` map as it is stored.
    pub fn finish_raw(
        mut self,
        final_record: BTreeMap<String, String>,
    ) -> Result<TraceStats, TraceError> {
        self.stop(Some(final_record))
    }

    fn stop(
        &mut self,
        final_state: Option<BTreeMap<String, String>>,
    ) -> Result<TraceStats, TraceError> {
        // A hand-off or a send fails only if the writer already stopped;
        // join tells why.
        let _ = self.hand_off();
        if let Some(sender) = self.sender.take() {
            let _ = sender.send(Item::Finish(final_state));
            if let Some(writer) = &self.writer {
                // No need to wait out the writer's poll interval.
                writer.thread().unpark();
            }
        }
        match self.writer.take() {
            Some(writer) => writer.join().map_err(|_| TraceError::WriterPanicked)?,
            None => Err(TraceError::WriterStopped),
        }
    }
}

impl Drop for Recorder {
    /// Finishes the file (best effort) with `outcome = aborted` when
    /// [`Recorder::finish`] was not called.
    fn drop(&mut self) {
        if self.writer.is_some() {
            let _ = self.stop(None);
        }
    }
}

/// The writer thread's side.
struct WriterState {
    mcap: ChunkedWriter<BufWriter<File>>,
    path: PathBuf,
    /// The channels of [`channels::ALL`], then `/fprog/link` if it has one.
    ids: [u16; 5],
    sequence: [u32; 5],
    link: bool,
    /// The axes messages' encoder (with the last modes' strings).
    axes: AxesEncoder,
    /// Target uncompressed size of a chunk.
    chunk_size: u64,
}

impl WriterState {
    /// Empties the file and writes the header, schemas, channels and the
    /// start metadata.
    fn start(
        file: File,
        path: PathBuf,
        metadata: Vec<(String, BTreeMap<String, String>)>,
        (compression, chunk_size, link): (Compression, u64, bool),
    ) -> Result<WriterState, TraceError> {
        let io = |source| TraceError::Io {
            path: path.clone(),
            source,
        };
        // A device or a pipe (`--trace /dev/null`) cannot be truncated, and
        // need not be.
        let regular = file.metadata().map_err(io)?.is_file();
        if regular {
            file.set_len(0).map_err(|source| TraceError::Io {
                path: path.clone(),
                source: std::io::Error::new(
                    source.kind(),
                    format!("cannot empty the file of an earlier trace: {source}"),
                ),
            })?;
        }
        let file = BufWriter::with_capacity(64 * 1024, file);
        let library = format!("fprog-{}", env!("CARGO_PKG_VERSION"));
        let mut mcap = ChunkedWriter::new(file, "", &library, compression).map_err(io)?;
        let mut ids = [0u16; 5];
        let extra = link.then(|| (channels::LINK, channels::link_schema()));
        let all = ALL.iter().copied().zip(channels::schemas()).chain(extra);
        for ((topic, (name, schema)), id) in all.zip(&mut ids) {
            let schema_id = mcap
                .add_schema(name, channels::SCHEMA_ENCODING, schema.as_bytes())
                .map_err(io)?;
            *id = mcap
                .add_channel(schema_id, topic, channels::MESSAGE_ENCODING)
                .map_err(io)?;
        }
        for (name, metadata) in metadata {
            mcap.write_metadata(&name, &metadata).map_err(io)?;
        }
        Ok(WriterState {
            mcap,
            path,
            ids,
            sequence: [0; 5],
            link,
            axes: AxesEncoder::default(),
            chunk_size,
        })
    }

    fn run(
        mut self,
        receiver: Receiver<Item>,
        give_back: SyncSender<Batch>,
    ) -> Result<TraceStats, TraceError> {
        let mut final_state = None;
        loop {
            match receiver.try_recv() {
                Ok(Item::Finish(state)) => {
                    final_state = state;
                    break;
                }
                Ok(Item::Batch(mut batch)) => {
                    let entries = &mut batch.slots[..batch.len];
                    let written = entries.iter().try_for_each(|entry| self.write(entry));
                    for entry in entries {
                        if matches!(entry, Entry::Event(_)) {
                            // its string freed here, not on the control thread
                            *entry = empty_cycle();
                        }
                    }
                    batch.len = 0;
                    // Room for every batch: never full.
                    let _ = give_back.try_send(batch);
                    written?;
                }
                // Parked rather than asleep, so that `stop` can wake it.
                Err(TryRecvError::Empty) => std::thread::park_timeout(POLL),
                Err(TryRecvError::Disconnected) => break,
            }
        }
        self.finish(final_state)
    }

    /// Writes the final state and the summary; what the file holds.
    fn finish(
        mut self,
        final_state: Option<BTreeMap<String, String>>,
    ) -> Result<TraceStats, TraceError> {
        let record = final_state.unwrap_or_else(FinalState::aborted_record);
        let io = |source| TraceError::Io {
            path: self.path.clone(),
            source,
        };
        self.mcap.write_metadata(FINAL, &record).map_err(io)?;
        let (_file, summary) = self.mcap.finish().map_err(io)?;
        let count = |i: usize| {
            summary
                .channel_message_counts
                .get(&self.ids[i])
                .copied()
                .unwrap_or(0)
        };
        Ok(TraceStats {
            path: self.path.clone(),
            axes: count(0),
            joints: count(1),
            wrench: count(2),
            events: count(3),
            chunks: summary.chunks,
            bytes: summary.bytes,
        })
    }

    /// Writes an entry's messages, each encoded straight into the chunk.
    fn write(&mut self, entry: &Entry) -> Result<(), TraceError> {
        match entry {
            Entry::Cycle(axes, joints, wrench) => {
                // a cycle's records have one time (the log time computed once)
                let time = nanoseconds(axes.t);
                let same = |t: f64| if t == axes.t { time } else { nanoseconds(t) };
                self.message(0, time, |out, enc| enc.append(axes, out))?;
                let joints_time = same(joints.t);
                self.message(1, joints_time, |out, _| {
                    channels::append_joints(joints, out)
                })?;
                if let Some(w) = wrench {
                    let wrench_time = same(w.t);
                    self.message(2, wrench_time, |out, _| channels::append_wrench(w, out))?;
                }
                Ok(())
            }
            Entry::Axes(r) => self.message(0, nanoseconds(r.t), |out, enc| enc.append(r, out)),
            Entry::Joints(r) => self.message(1, nanoseconds(r.t), |out, _| {
                channels::append_joints(r, out)
            }),
            Entry::Wrench(r) => self.message(2, nanoseconds(r.t), |out, _| {
                channels::append_wrench(r, out)
            }),
            Entry::Event(e) => self.message(3, nanoseconds(e.t), |out, _| {
                channels::append_event(e.t, e.line, &e.text, out)
            }),
            Entry::Link(r) if self.link => {
                self.message(4, nanoseconds(r.t), |out, _| channels::append_link(r, out))
            }
            Entry::Link(_) => Ok(()),
        }
    }

    /// Appends one message of channel `index` (of `ids`) at `log_time`
    /// (ns, [`nanoseconds`]), its data written by `encode`, and closes the
    /// chunk when it is full.
    fn message(
        &mut self,
        index: usize,
        log_time: u64,
        encode: impl FnOnce(&mut Vec<u8>, &mut AxesEncoder),
    ) -> Result<(), TraceError> {
        let axes = &mut self.axes;
        self.mcap
            .message_with(self.ids[index], self.sequence[index], log_time, |out| {
                encode(out, axes)
            });
        self.sequence[index] = self.sequence[index].wrapping_add(1);
        if self.mcap.chunk_len() as u64 >= self.chunk_size {
            // Close the chunk and push it to the file, so that it survives a kill.
            self.mcap.close_chunk().map_err(|source| TraceError::Io {
                path: self.path.clone(),
                source,
            })?;
        }
        Ok(())
    }
}

/// `*to = *from`, field by field: a few moves each rather than a call
/// to `memcpy` for the whole record. The pattern names every field, so
/// that a field added to the record cannot be left out.
fn copy_axes(from: &AxesRecord, to: &mut AxesRecord) {
    let AxesRecord {
        t,
        mode,
        f_des,
        f_act,
        p_pln,
        p_cor,
        p_des,
        p_act,
    } = from;
    to.t = *t;
    to.mode = *mode;
    to.f_des = *f_des;
    to.f_act = *f_act;
    to.p_pln = *p_pln;
    to.p_cor = *p_cor;
    to.p_des = *p_des;
    to.p_act = *p_act;
}

/// A cycle entry of default records: what an unused slot holds.
fn empty_cycle() -> Entry {
    Entry::Cycle(AxesRecord::default(), JointsRecord::default(), None)
}

/// An empty batch of `length` slots, its memory written once so that
/// filling it on the control thread does not fault pages in.
fn touched_batch(length: usize) -> Batch {
    Batch {
        slots: (0..length).map(|_| empty_cycle()).collect(),
        len: 0,
    }
}

/// A run time in s as MCAP log time in ns (negative times clamp to 0):
/// `(t * 1e9).round()`, without a call to `round`. Below 2^53 the cast
/// truncates exactly and the fraction `x - n` is exact; above, every `x` is
/// an integer (fraction 0), and the cast saturates as `round`'s would.
fn nanoseconds(t: f64) -> u64 {
    let x = t * 1e9;
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    let n = x as u64;
    if x - n as f64 >= 0.5 {
        n.saturating_add(1)
    } else {
        n
    }
}

/// Writes a whole [`Trace`] to `path` (its metadata, then its messages), as a
/// recording of it would have; used to store golden traces and in tests.
pub fn write_trace(
    trace: &Trace,
    path: &Path,
    mut options: RecorderOptions,
) -> Result<TraceStats, TraceError> {
    options.on_full = OnFull::Wait;
    let start = trace
        .metadata
        .iter()
        .filter(|(name, _)| name.as_str() != FINAL)
        .map(|(name, map)| (name.clone(), map.clone()))
        .collect();
    let mut recorder = Recorder::create_raw(path, start, options)?;
    // In time order across the channels, as a live recording writes them:
    // at equal times a cycle's axes, joints and wrench, then the events.
    let (mut a, mut j, mut w, mut e) = (0, 0, 0, 0);
    loop {
        let next = [
            trace.axes.get(a).map(|r| r.t),
            trace.joints.get(j).map(|r| r.t),
            trace.wrench.get(w).map(|r| r.t),
            trace.events.get(e).map(|r| r.t),
        ];
        let Some((channel, _)) = next
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (i, t)))
            .min_by(|x, y| x.1.total_cmp(&y.1).then(x.0.cmp(&y.0)))
        else {
            break;
        };
        match channel {
            0 => {
                recorder.axes(&trace.axes[a])?;
                a += 1;
            }
            1 => {
                recorder.joints(&trace.joints[j])?;
                j += 1;
            }
            2 => {
                recorder.wrench(&trace.wrench[w])?;
                w += 1;
            }
            _ => {
                let ev = &trace.events[e];
                recorder.event(ev.t, ev.line, &ev.text)?;
                e += 1;
            }
        }
    }
    match trace.metadata.get(FINAL) {
        Some(record) => recorder.finish_raw(record.clone()),
        None => recorder.finish_raw(FinalState::aborted_record()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nanoseconds_round_as_round_does() {
        let by_round = |t: f64| (t * 1e9).round().max(0.0) as u64;
        let mut times = vec![
            0.0,
            -0.0,
            -1.0,
            -4e-10,
            4e-10,
            5e-10,
            6e-10,
            4.999_999_999_999e-10,
            1.5e-9,
            2.5e-9,
            f64::MIN_POSITIVE,
            9007199.254740992,
            9007199.254740993,
            1e10,
            1.8446744073709552e10,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        // Every cycle time of an hour at 2 ms and at the r2's 1/3 ms.
        times.extend((0..1_800_000).map(|k| k as f64 * 0.002));
        times.extend((0..100_000).map(|k| k as f64 / 3000.0));
        for t in times {
            assert_eq!(nanoseconds(t), by_round(t), "t = {t:e}");
        }
    }

    #[test]
    fn batches_hold_the_queue_capacity() {
        assert_eq!(batches(1, false), (1, 1));
        assert_eq!(batches(4, false), (1, 4));
        assert_eq!(batches(64, false), (8, 8));
        assert_eq!(batches(2048, false), (BATCH, 32));
        assert_eq!(batches(100, false), (12, 9));
        // a run in real time hands over every entry
        assert_eq!(batches(2048, true), (1, 2048));
        for capacity in 1..5000 {
            let (length, count) = batches(capacity, false);
            assert!(length * count >= capacity && length * (count - 1) < capacity);
            assert!(count >= capacity.min(8), "{capacity}: {count} batches");
        }
    }
}
