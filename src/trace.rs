//! Traces: MCAP recording and reading of runs (LANGUAGE.md, "Trace (MCAP)
//! contract").
//!
//! The interpreter hands the [`Recorder`] `Copy` records; the recorder never
//! does I/O or allocates on the calling thread for per-cycle records (a bounded
//! queue to a writer thread), and a full queue is an error, never a silent
//! drop. [`read`] reads a trace back (also a truncated one); [`summary`],
//! [`write_csv`] and [`plot()`] serve `fprog trace`; [`golden`] compares runs
//! against stored golden traces.

pub mod cdr;
pub mod channels;
mod chunk;
pub mod diff;
pub mod error;
pub mod export;
pub mod golden;
mod lz4frame;
pub mod meta;
pub mod plot;
pub mod reader;
pub mod record;
pub mod recorder;
pub mod synthetic;
pub mod writer;

pub use error::TraceError;
pub use export::{summary, write_csv};
pub use meta::{FinalState, Metadata, Outcome};
pub use plot::{plot, PlotOptions};
pub use reader::{read, Trace};
pub use record::{AxesRecord, EventRecord, JointsRecord, LinkRecord, WrenchRecord, AXIS_NAMES};
pub use recorder::{write_trace, Compression, OnFull, Recorder, RecorderOptions, TraceStats};
