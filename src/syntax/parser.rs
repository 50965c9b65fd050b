//! The parser: source text into the typed AST, or every syntax error found.
//!
//! Three steps, each in its own module:
//! 1. [`scan`]: a lexical pass that pairs brackets, finds unclosed strings and
//!    comments, unknown units and numbers too large, and refuses nesting
//!    deeper than [`scan::MAX_NESTING`] before pest could use much stack;
//! 2. pest (`grammar/fprog.pest`) parses the file; [`lower`] turns its pairs
//!    into [`Program`] with exact byte spans;
//! 3. on a pest error, [`errors`] says in words what was expected and found;
//!    parsing then resumes at the next statement (a fresh pest parse of the
//!    rest of the file as a `fragment`) to find further errors.
//!
//! Invariants: pest types do not leave this module; `parse` never panics;
//! an `Err` holds at least one diagnostic, each of kind [`Kind::Parse`],
//! sorted by position, with a span inside the text on character boundaries.
//!
//! [`Kind::Parse`]: crate::diag::Kind::Parse

mod errors;
mod lower;
mod scan;

use pest::Parser as _;

use super::ast::Program;
use super::span::{FileId, Span};
use crate::diag::{self, Diag, Kind};
use lower::Lower;
use scan::Scan;

/// The pest parser generated from the grammar; private to the syntax module.
mod grammar {
    #[derive(pest_derive::Parser)]
    #[grammar = "grammar/fprog.pest"]
    pub(super) struct FprogParser;
}

use grammar::{FprogParser, Rule};

/// Most syntax errors reported for one file; later ones are mostly echoes.
const MAX_ERRORS: usize = 20;

/// Parses one source file. On failure, every syntax error found, as
/// diagnostics pointing into the file, sorted by position.
pub fn parse(file: FileId, text: &str) -> Result<Program, Vec<Diag>> {
    if u32::try_from(text.len()).is_err() {
        let diag = Diag::error(
            Kind::Parse,
            errors::CODE,
            Span::new(file, 0, 0),
            "the file is too large to parse (4 GiB or more)",
        );
        return Err(vec![diag]);
    }
    let scan = Scan::new(file, text);
    if let Some(pos) = scan.too_deep {
        let mut diags = scan.diags;
        diags.push(errors::too_deep(file, pos));
        return Err(finish(diags, scan.unclosed_comment));
    }
    let mut diags = scan.diags.clone();
    match FprogParser::parse(Rule::program, text) {
        Ok(pairs) => {
            let lower = Lower::new(file, 0);
            let stmts = lower.statements(pairs);
            diags.extend(lower.finish());
            if diags.is_empty() {
                Ok(Program {
                    stmts,
                    span: Span::new(file, 0, text.len()),
                })
            } else {
                Err(finish(diags, scan.unclosed_comment))
            }
        }
        Err(err) => {
            let (diag, pos) = errors::from_pest(file, text, 0, &err, &scan);
            diags.push(diag);
            recover(file, text, pos, &scan, &mut diags);
            Err(finish(diags, scan.unclosed_comment))
        }
    }
}

/// Parses what follows an error at `pos`, one statement boundary at a time,
/// adding the errors found there.
fn recover(file: FileId, text: &str, mut pos: usize, scan: &Scan, diags: &mut Vec<Diag>) {
    let mut errors = 1;
    while errors < MAX_ERRORS {
        let Some(resume) = scan
            .resume_after(pos)
            .filter(|&r| r > pos && r <= text.len())
        else {
            return;
        };
        match FprogParser::parse(Rule::fragment, &text[resume..]) {
            Ok(pairs) => {
                let lower = Lower::new(file, resume);
                lower.statements(pairs);
                diags.extend(lower.finish());
                return;
            }
            Err(err) => {
                let (diag, at) = errors::from_pest(file, text, resume, &err, scan);
                diags.push(diag);
                errors += 1;
                pos = at;
            }
        }
    }
}

/// Sorts diagnostics and drops the ones that repeat an earlier one's place,
/// and those inside a comment that never ends (at `comment`).
fn finish(mut diags: Vec<Diag>, comment: Option<usize>) -> Vec<Diag> {
    if let Some(start) = comment {
        diags.retain(|d| d.span.start as usize <= start);
    }
    // The lexical pass and the lowering may report the same token; keep the
    // first report at each place (the stable sort keeps the lexical one).
    diag::sort(&mut diags);
    diags.dedup_by(|later, earlier| later.span.start == earlier.span.start);
    diags
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every unit of `crate::units` is a unit name in the grammar, and no other.
    #[test]
    fn grammar_knows_exactly_the_units_of_the_units_module() {
        for (name, _) in crate::units::UNITS {
            let parsed = FprogParser::parse(Rule::unit_name, name);
            assert!(
                parsed.is_ok_and(|p| p.as_str() == *name),
                "unit `{name}` is not in the grammar"
            );
        }
        let grammar = include_str!("../../grammar/fprog.pest");
        let line = grammar
            .lines()
            .skip_while(|l| !l.starts_with("unit_name"))
            .nth(1)
            .unwrap_or_default();
        let listed = line.matches('"').count() / 2;
        assert_eq!(
            listed,
            crate::units::UNITS.len(),
            "grammar lists other units"
        );
    }

    #[test]
    fn misspellings_are_matched_by_swaps_and_neighbouring_keys() {
        assert_eq!(errors::best_match("mvoe", &["move", "wait"]), Some("move"));
        assert_eq!(errors::best_match("wiat", &["move", "wait"]), Some("wait"));
        let units: Vec<&str> = crate::units::unit_names().collect();
        assert_eq!(errors::best_match("nm", &units), Some("mm"));
        assert_eq!(errors::best_match("banana", &units), None);
    }
}
