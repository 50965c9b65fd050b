//! The entry functions of the fuzz targets in `fuzz/` (cargo-fuzz), kept in
//! the library so that the suite's smoke test runs the same code over the
//! seed corpus where cargo-fuzz is not installed.
//!
//! Each function takes arbitrary bytes and panics on a finding: a panic of
//! fprog itself, an internal error, a NaN or an infinity in a trace, or a
//! program the checker accepted failing with an internal error. Anything
//! else (a rejected program, a runtime error) is a correct answer.

use crate::check::{check_source, Options};
use crate::diag::{Diag, Kind};
use crate::interp::{Failure, Limits};
use crate::run::{run_checked, RunOptions};
use crate::syntax::span::FileId;
use crate::trace::Trace;

/// The bounds of an interpreter run under the fuzzer: short, so that a
/// run takes milliseconds whatever the program waits for.
pub const RUN_LIMITS: Limits = Limits {
    time: 0.5,
    statements: 20_000,
};

fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

fn no_internal(diags: &[Diag], source: &str) {
    if let Some(d) = diags.iter().find(|d| d.kind == Kind::Internal) {
        panic!("internal error: {}\n--- input ---\n{source}", d.message);
    }
}

/// The parser: any text parses or is rejected with diagnostics.
pub fn parse(data: &[u8]) {
    let Some(source) = text(data) else { return };
    if let Err(diags) = crate::syntax::parse(FileId(0), source) {
        no_internal(&diags, source);
    }
}

/// The checker (parser included): any text is accepted or rejected with
/// diagnostics, never an internal error.
pub fn check(data: &[u8]) {
    let Some(source) = text(data) else { return };
    if let Err(rejected) = check_source("fuzz.fprog", source, &Options::default()) {
        no_internal(&rejected.diags, source);
    }
}

/// The interpreter on the simulation, within [`RUN_LIMITS`]: a checked
/// program completes or stops with a runtime error, its trace finite.
pub fn run(data: &[u8]) {
    let Some(source) = text(data) else { return };
    let Ok(checked) = check_source("fuzz.fprog", source, &Options::default()) else {
        return;
    };
    let options = RunOptions {
        limits: Some(RUN_LIMITS),
        ..Default::default()
    };
    let mut trace = Trace::default();
    match run_checked(&checked, &options, &mut trace, &mut std::io::sink()) {
        Ok(_) => {}
        Err(Failure::Runtime { diag, .. }) => no_internal(std::slice::from_ref(&diag), source),
        Err(Failure::Rejected(r)) => no_internal(&r.diags, source),
    }
    if let Some(bad) = non_finite(&trace) {
        panic!("non-finite value in the trace at t = {bad}\n--- input ---\n{source}");
    }
}

/// The time of the first record holding a NaN or an infinity, if any.
pub fn non_finite(trace: &Trace) -> Option<f64> {
    let axes = trace.axes.iter().find(|a| {
        let all = [a.f_des, a.f_act, a.p_pln, a.p_cor, a.p_des, a.p_act];
        !(a.t.is_finite() && all.iter().flatten().all(|v| v.is_finite()))
    });
    let joints = trace
        .joints
        .iter()
        .find(|j| !j.q_des.iter().chain(&j.q_act).all(|v| v.is_finite()));
    let wrench = trace
        .wrench
        .iter()
        .find(|w| !w.force.iter().chain(&w.torque).all(|v| v.is_finite()));
    axes.map(|a| a.t)
        .or(joints.map(|j| j.t))
        .or(wrench.map(|w| w.t))
}
