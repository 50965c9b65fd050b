//! The command line front end (clap).

use std::process::ExitCode;

/// Runs the `fprog` command line.
pub fn main() -> ExitCode {
    ExitCode::SUCCESS
}
