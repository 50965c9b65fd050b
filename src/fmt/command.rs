//! `fprog fmt FILE... [--check]`: formats files in place, or with `--check`
//! names those that are not formatted and writes nothing.

use std::path::PathBuf;

use super::{format_source, FmtError};
use crate::diag::{self, Style};
use crate::syntax::span::SourceMap;

/// How a run of `fprog fmt` went, worst first.
#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
pub enum Outcome {
    /// Every file is formatted (or now is).
    Clean,
    /// With `--check`: some file would change (its name was printed).
    WouldChange,
    /// Some file has syntax errors or could not be formatted safely.
    Refused,
    /// Some file could not be read or written.
    Io,
}

/// Formats `files` in place; with `check`, only names (on standard output)
/// those that would change.
pub fn run(files: &[PathBuf], check: bool, style: Style) -> Outcome {
    let mut outcome = Outcome::Clean;
    for file in files {
        outcome = outcome.max(one(file, check, style));
    }
    outcome
}

fn one(file: &PathBuf, check: bool, style: Style) -> Outcome {
    let name = file.display().to_string();
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {name}: {e}");
            return Outcome::Io;
        }
    };
    let formatted = match format_source(&text) {
        Ok(f) => f,
        Err(FmtError::Parse(diags)) => {
            let mut sources = SourceMap::new();
            // The diagnostics' offsets are those of the text laid out.
            sources.add(name.clone(), super::source_text(&text).as_str());
            eprint!("{}", diag::render(&diags, &sources, style));
            eprintln!("{name}: not formatted (syntax errors)");
            return Outcome::Refused;
        }
        Err(e) => {
            eprintln!("error: {name}: {e}");
            return Outcome::Refused;
        }
    };
    if formatted == text {
        return Outcome::Clean;
    }
    if check {
        println!("{name}");
        return Outcome::WouldChange;
    }
    match std::fs::write(file, formatted) {
        Ok(()) => Outcome::Clean,
        Err(e) => {
            eprintln!("error: cannot write {name}: {e}");
            Outcome::Io
        }
    }
}
