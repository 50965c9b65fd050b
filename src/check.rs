//! The checker: everything that can be known before the robot moves.
//!
//! It resolves `use` modules from the standard library directory, then checks
//! names, kinds of values, the physical dimension of every quantity, task
//! axes (each given one controller), required parameters and their ranges. It
//! reports every error of a program in one run, sorted by position, and warns
//! about parameters that have no effect. A [`Checked`] program is guaranteed
//! to be free of such errors: the interpreter may treat a violation of these
//! guarantees as an internal error.

use std::path::{Path, PathBuf};

use crate::diag::Diag;
use crate::syntax::ast::Stmt;
use crate::syntax::span::SourceMap;

/// Where to find modules and what to check against.
#[derive(Clone, Debug)]
pub struct Options {
    /// The directory `use std.NAME` loads `NAME.fprog` from.
    pub stdlib: PathBuf,
}

impl Default for Options {
    /// The `stdlib/` of this source tree, or `$FPROG_STDLIB` when set.
    fn default() -> Options {
        let stdlib = std::env::var_os("FPROG_STDLIB")
            .map(PathBuf::from)
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib"));
        Options { stdlib }
    }
}

/// A program that passed the checker: its statements, with those of the
/// modules it uses first (each module once, in the order first used), and
/// the warnings found.
#[derive(Clone, Debug)]
pub struct Checked {
    /// All source files: the program's and its modules'.
    pub sources: SourceMap,
    /// The statements to run, modules first.
    pub stmts: Vec<Stmt>,
    /// Warnings (the program runs despite them).
    pub warnings: Vec<Diag>,
}

/// A program that did not pass: the sources (for rendering) and every
/// diagnostic, errors and warnings, sorted by position.
#[derive(Clone, Debug)]
pub struct Rejected {
    /// All source files read.
    pub sources: SourceMap,
    /// The diagnostics.
    pub diags: Vec<Diag>,
}

/// Reads, parses and checks the program in `path`.
pub fn check_path(path: &Path, options: &Options) -> Result<Checked, Rejected> {
    let _ = (path, options);
    todo!("checker")
}

/// Parses and checks a program given as text, named `name` in diagnostics.
pub fn check_source(name: &str, text: &str, options: &Options) -> Result<Checked, Rejected> {
    let _ = (name, text, options);
    todo!("checker")
}
