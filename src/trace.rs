//! Traces: MCAP recording and reading of runs (LANGUAGE.md, "Trace (MCAP)
//! contract").
//!
//! The interpreter hands the recorder `Copy` records; the recorder never does
//! I/O or allocates on the calling thread for per-cycle records (a bounded
//! queue to a writer thread), and a full queue is an error, never a silent
//! drop.

pub mod record;

pub use record::{AxesRecord, EventRecord, JointsRecord, WrenchRecord, AXIS_NAMES};
