//! The integration tests, in one binary: one link of the library and its
//! dependencies instead of one per file keeps a clean build small (CI
//! machines have little disk) and lets all the tests share two cores.
//! `tests/alloc.rs` stays a binary of its own: it installs a counting
//! global allocator.

mod common;

mod check;
mod check_props;
mod checked_joints;
mod cli;
mod cli_runtime;
mod core_crate;
mod docs;
mod editors;
mod faults;
mod fmt;
mod function_length;
mod fuzz_smoke;
mod golden;
mod grinding;
mod identification;
mod kinematics;
mod layers;
mod link;
mod link_faults;
mod link_pty;
mod lsp;
mod manutec_arm;
mod paper;
mod parse;
mod r2_correction;
mod r2_force_step;
mod r2_limits;
mod r2_rotational;
mod r2_world;
mod repl;
mod run_props;
mod runtime_bounds;
mod scoping;
mod self_contained;
mod semantics_loops;
mod soak;
mod supervision;
mod switching;
mod tasks;
mod tool_load;
mod trace_damage;
mod trace_export;
mod trace_golden;
mod trace_plot;
mod trace_python;
mod trace_roundtrip;
mod tuning;
mod user_tests;
