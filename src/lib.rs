//! fprog: a robot-programming language for sensor-guided motion, and the
//! controller core it runs on.
//!
//! The modules depend one way only (docs/architecture.md):
//! `syntax` (grammar, AST with spans) <- `check` (names, kinds, dimensions,
//! modules) <- `interp` (runs checked programs) -> `runtime` (the lock-step
//! cycle: controller core, joint-space interface, supervision) ->
//! [`target::Target`]. `control` is the pure controller core of the paper
//! (no I/O, no clock, no allocation) and `robot` holds kinematics: both are
//! the `no_std` crate `fprog_core` of the workspace, re-exported here;
//! `spec` is what a program declares a target to be built from; `sim` the
//! simulator, one target, chosen by the caller (`run`); `trace` records and
//! reads MCAP traces; `link` frames the serial link to a robot controller;
//! `cli` and `repl` are front ends.

pub mod check;
pub mod cli;
pub mod diag;
pub mod fmt;
pub mod fuzzing;
pub mod ident;
pub mod interp;
pub mod link;
pub mod lsp;
pub mod repl;
pub mod run;
pub mod runtime;
pub mod sim;
pub mod spec;
pub mod syntax;
pub mod target;
pub mod trace;
pub mod tune;
pub mod units;

/// The controller core and the kinematics: the `no_std` workspace crate
/// `fprog-core` (crates/fprog-core), under their old paths.
pub use fprog_core::{control, robot};
