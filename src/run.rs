//! Running a program on the target the caller chooses: here, the
//! simulation (the serial target plugs in beside it, see
//! docs/architecture.md). The interpreter itself is given a
//! [`crate::target::Builder`] and never knows which target it drives.

use std::io::Write;
use std::path::Path;

use crate::check;
use crate::interp::{run_with, Failure, Limits, Observer, Outcome};
use crate::sim::fault::Injection;
use crate::sim::target::Simulator;

/// Where the standard library is and how to run.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Checker options (standard library directory).
    pub check: check::Options,
    /// Seed of the simulation's noise generators (default 1).
    pub seed: Option<u64>,
    /// Faults injected into the simulation (`fprog run --inject`).
    pub inject: Vec<Injection>,
    /// Bounds on the run (the fuzzer's interpreter runs), if any.
    pub limits: Option<Limits>,
}

/// Checks and runs the program in `path` on the simulated target, reporting
/// cycles to `observer` and printing to `out`.
pub fn run_path(
    path: &Path,
    options: &RunOptions,
    observer: &mut dyn Observer,
    out: &mut dyn Write,
) -> Result<Outcome, Failure> {
    let checked =
        check::check_path(path, &options.check).map_err(|r| Failure::Rejected(Box::new(r)))?;
    run_checked(&checked, options, observer, out)
}

/// Runs a checked program on the simulated target.
pub fn run_checked(
    checked: &check::Checked,
    options: &RunOptions,
    observer: &mut dyn Observer,
    out: &mut dyn Write,
) -> Result<Outcome, Failure> {
    let simulator = Simulator {
        inject: options.inject.clone(),
        pacing: None,
    };
    run_with(
        checked,
        Box::new(simulator),
        options.seed,
        options.limits,
        observer,
        out,
    )
}
