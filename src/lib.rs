//! fprog: a robot-programming language for sensor-guided motion, and the
//! controller core it runs on.
//!
//! The modules depend one way only (docs/architecture.md):
//! `syntax` (grammar, AST with spans) <- `check` (names, kinds, dimensions,
//! modules) <- `interp` (runs checked programs) -> `runtime` (the lock-step
//! cycle: controller core, joint-space interface, supervision) ->
//! [`target::Target`]. `control` is the pure controller core of the paper
//! (no I/O, no clock, no allocation); `robot` holds kinematics; `spec` what
//! a program declares a target to be built from; `sim` the simulator, one
//! target, chosen by the caller (`run`); `trace` records and reads MCAP
//! traces; `link` frames the serial link to a robot controller; `cli` and
//! `repl` are front ends.

pub mod check;
pub mod cli;
pub mod control;
pub mod diag;
pub mod fmt;
pub mod fuzzing;
pub mod ident;
pub mod interp;
pub mod link;
pub mod lsp;
pub mod repl;
pub mod robot;
pub mod run;
pub mod runtime;
pub mod sim;
pub mod spec;
pub mod syntax;
pub mod target;
pub mod trace;
pub mod tune;
pub mod units;
