//! Diagnostics: the one error type every stage reports to the user.
//!
//! Parser, checker and interpreter all produce [`Diag`] values that point at a
//! [`Span`]; [`render`] turns them into miette reports over the whole source
//! file (line and column are computed only here). A [`Kind::Internal`]
//! diagnostic is a bug in fprog, never the user's fault: fuzzers look for it.

use std::fmt;
use std::sync::Arc;

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource};

use crate::syntax::span::{SourceMap, Span};

/// How bad a diagnostic is.
#[derive(Clone, Copy, PartialEq, Eq, Debug, PartialOrd, Ord)]
pub enum Severity {
    /// Something that has no effect or looks unintended; the program still runs.
    Warning,
    /// The program is rejected (before it runs) or stopped (while it runs).
    Error,
}

/// Which stage found the problem.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Kind {
    /// The text is not grammatical.
    Parse,
    /// A name, kind, dimension, range or module problem found before running.
    Check,
    /// A failure while the program runs (assert, timeout, fault).
    Runtime,
    /// A bug in fprog itself.
    Internal,
}

/// A diagnostic's stable code, such as `fprog::unit`: one constant per
/// code in [`code`], so that a misspelt code does not compile (it would
/// otherwise be a new code that no documentation or test knows).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Code(&'static str);

impl Code {
    /// The code as users see it.
    pub fn as_str(self) -> &'static str {
        self.0
    }
}

/// Every diagnostic code fprog reports.
pub mod code {
    use super::Code;

    /// `fprog::arg`.
    pub const ARG: Code = Code("fprog::arg");
    /// `fprog::arity`.
    pub const ARITY: Code = Code("fprog::arity");
    /// `fprog::assert`.
    pub const ASSERT: Code = Code("fprog::assert");
    /// `fprog::assign`.
    pub const ASSIGN: Code = Code("fprog::assign");
    /// `fprog::axis`.
    pub const AXIS: Code = Code("fprog::axis");
    /// `fprog::choice`.
    pub const CHOICE: Code = Code("fprog::choice");
    /// `fprog::controller`.
    pub const CONTROLLER: Code = Code("fprog::controller");
    /// `fprog::fault`.
    pub const FAULT: Code = Code("fprog::fault");
    /// `fprog::field`.
    pub const FIELD: Code = Code("fprog::field");
    /// `fprog::inactive`.
    pub const INACTIVE: Code = Code("fprog::inactive");
    /// `fprog::internal`.
    pub const INTERNAL: Code = Code("fprog::internal");
    /// `fprog::interrupted`.
    pub const INTERRUPTED: Code = Code("fprog::interrupted");
    /// `fprog::io`.
    pub const IO: Code = Code("fprog::io");
    /// `fprog::kind`.
    pub const KIND: Code = Code("fprog::kind");
    /// `fprog::limit`.
    pub const LIMIT: Code = Code("fprog::limit");
    /// `fprog::max_wait`.
    pub const MAX_WAIT: Code = Code("fprog::max_wait");
    /// `fprog::missing`.
    pub const MISSING: Code = Code("fprog::missing");
    /// `fprog::module`.
    pub const MODULE: Code = Code("fprog::module");
    /// `fprog::move`.
    pub const MOVE: Code = Code("fprog::move");
    /// `fprog::name`.
    pub const NAME: Code = Code("fprog::name");
    /// `fprog::no_effect`.
    pub const NO_EFFECT: Code = Code("fprog::no_effect");
    /// `fprog::param`.
    pub const PARAM: Code = Code("fprog::param");
    /// `fprog::parse`.
    pub const PARSE: Code = Code("fprog::parse");
    /// `fprog::place`.
    pub const PLACE: Code = Code("fprog::place");
    /// `fprog::range`.
    pub const RANGE: Code = Code("fprog::range");
    /// `fprog::redeclared`.
    pub const REDECLARED: Code = Code("fprog::redeclared");
    /// `fprog::robot`.
    pub const ROBOT: Code = Code("fprog::robot");
    /// `fprog::runtime`.
    pub const RUNTIME: Code = Code("fprog::runtime");
    /// `fprog::sensor`.
    pub const SENSOR: Code = Code("fprog::sensor");
    /// `fprog::setpoint`.
    pub const SETPOINT: Code = Code("fprog::setpoint");
    /// `fprog::timeout`.
    pub const TIMEOUT: Code = Code("fprog::timeout");
    /// `fprog::unit`.
    pub const UNIT: Code = Code("fprog::unit");
    /// `fprog::with`.
    pub const WITH: Code = Code("fprog::with");
    /// `fprog::world`.
    pub const WORLD: Code = Code("fprog::world");
    /// `fprog::zero`.
    pub const ZERO: Code = Code("fprog::zero");
}

/// One diagnostic: a message, a primary span with a label, optional secondary
/// labels in the same file and a help line.
#[derive(Clone, PartialEq, Debug)]
pub struct Diag {
    /// Error or warning.
    pub severity: Severity,
    /// The stage that found it.
    pub kind: Kind,
    /// A stable code such as `fprog::unit` for documentation and tests.
    pub code: &'static str,
    /// The headline, in words a robot programmer reads.
    pub message: String,
    /// Where the problem is.
    pub span: Span,
    /// What to say at the span.
    pub label: String,
    /// More places worth showing (the earlier declaration, ...).
    pub related: Vec<(Span, String)>,
    /// How to fix it, where that is clear.
    pub help: Option<String>,
}

impl Diag {
    /// An error of `kind` at `span`.
    pub fn error(kind: Kind, code: Code, span: Span, message: impl Into<String>) -> Diag {
        Diag {
            severity: Severity::Error,
            kind,
            code: code.as_str(),
            message: message.into(),
            span,
            label: String::new(),
            related: Vec::new(),
            help: None,
        }
    }

    /// A warning at `span`.
    pub fn warning(code: Code, span: Span, message: impl Into<String>) -> Diag {
        Diag {
            severity: Severity::Warning,
            ..Diag::error(Kind::Check, code, span, message)
        }
    }

    /// Sets the label at the primary span.
    pub fn with_label(mut self, label: impl Into<String>) -> Diag {
        self.label = label.into();
        self
    }

    /// Adds a secondary label.
    pub fn with_related(mut self, span: Span, label: impl Into<String>) -> Diag {
        self.related.push((span, label.into()));
        self
    }

    /// Sets the help line.
    pub fn with_help(mut self, help: impl Into<String>) -> Diag {
        self.help = Some(help.into());
        self
    }

    /// True for an error (not a warning).
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// A [`Diag`] bound to its source file, as miette wants it.
struct Bound<'a> {
    diag: &'a Diag,
    source: NamedSource<Arc<str>>,
}

impl fmt::Debug for Bound<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.diag.fmt(f)
    }
}

impl fmt::Display for Bound<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diag.message)
    }
}

impl std::error::Error for Bound<'_> {}

impl Diagnostic for Bound<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(self.diag.code))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diag.severity {
            Severity::Warning => miette::Severity::Warning,
            Severity::Error => miette::Severity::Error,
        })
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.diag
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(&self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let primary = LabeledSpan::new_primary_with_span(
            (!self.diag.label.is_empty()).then(|| self.diag.label.clone()),
            self.diag.span.to_miette(),
        );
        let related = self
            .diag
            .related
            .iter()
            .filter(|(s, _)| s.file == self.diag.span.file)
            .map(|(s, l)| LabeledSpan::new_with_span(Some(l.clone()), s.to_miette()));
        Some(Box::new(std::iter::once(primary).chain(related)))
    }
}

/// How to draw diagnostics.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    /// ANSI colours and unicode art (a terminal) or plain unicode without colour.
    pub color: bool,
    /// Line width to wrap at.
    pub width: usize,
}

impl Style {
    /// Unicode, no colour, 100 columns: what snapshot tests compare.
    pub const PLAIN: Style = Style {
        color: false,
        width: 100,
    };
}

/// Renders diagnostics, each over its whole source file, one after the other.
pub fn render(diags: &[Diag], sources: &SourceMap, style: Style) -> String {
    let theme = if style.color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(style.width)
        .with_context_lines(1);
    let mut out = String::new();
    for diag in diags {
        let bound = Bound {
            diag,
            source: sources.named_source(diag.span.file),
        };
        if handler.render_report(&mut out, &bound).is_err() {
            out.push_str(&diag.message);
            out.push('\n');
        }
    }
    out
}

/// Sorts diagnostics by file and position, errors before warnings at one place.
pub fn sort(diags: &mut [Diag]) {
    diags.sort_by(|a, b| {
        (a.span.file, a.span.start, std::cmp::Reverse(a.severity)).cmp(&(
            b.span.file,
            b.span.start,
            std::cmp::Reverse(b.severity),
        ))
    });
}

/// The closest of `candidates` to `word` by edit distance, if it is close
/// enough to be a likely misspelling: for "did you mean `impedance`?".
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, c)| *d <= limit && *c != word)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// Levenshtein distance between two strings, by characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (up + 1).min(row[j] + 1).min(diag + usize::from(ca != *cb));
            diag = up;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_words_only() {
        let words = ["force", "impedance", "distance", "position", "velocity"];
        assert_eq!(suggest("impedence", words), Some("impedance"));
        assert_eq!(suggest("forse", words), Some("force"));
        assert_eq!(suggest("banana", words), None);
    }

    #[test]
    fn renders_label_and_help_without_colour() {
        let mut map = SourceMap::new();
        let f = map.add("t.fprog", "let x = 10 mm\n");
        let d = Diag::error(Kind::Check, code::UNIT, Span::new(f, 8, 13), "wrong unit")
            .with_label("this is a length")
            .with_help("write a force");
        let text = render(&[d], &map, Style::PLAIN);
        assert!(text.contains("wrong unit"), "{text}");
        assert!(text.contains("this is a length"), "{text}");
        assert!(text.contains("t.fprog:1:9"), "{text}");
        assert!(text.contains("write a force"), "{text}");
    }
}
