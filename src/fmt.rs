//! The formatter behind `fprog fmt`: one layout for every program.
//!
//! The style (documented for users in `docs/editors.md`):
//! - one statement, task axis or world object a line; four spaces of
//!   indentation per block; `{` on the line of its statement, `}` on a line
//!   of its own, `} else {` and `} else if c {` on one line;
//! - binary operators between spaces (`a + b`), `^` without (`x^2`);
//!   `name: value` in arguments, `, ` between them; units without spaces
//!   (`10 N/m`, `50/s`); numbers and strings as written;
//! - a line longer than [`print::WIDTH`] columns whose value is a call has
//!   that call broken, one argument a line, each with a trailing comma;
//! - at most one blank line between items, none at the start or end of a
//!   block; the file ends with one newline;
//! - every comment is kept: a comment on a line of its own stays before the
//!   item it preceded, a comment after an item stays on its line; a
//!   statement holding a comment anywhere else is copied as written;
//! - the file's own: a leading byte order mark is kept, and every line ends
//!   as the first does (LF, CR LF, or a lone CR).
//!
//! Invariants: [`format_source`] never returns a text whose AST differs from
//! the input's (spans aside) or whose comments differ; it refuses with
//! [`FmtError::Unsafe`] instead. Formatting a formatted text changes nothing.

pub mod command;
pub mod comments;
pub mod expr;
pub mod print;

use crate::diag::Diag;
use crate::syntax::ast::Program;
use crate::syntax::parse;
use crate::syntax::span::FileId;

/// Why a text was not formatted.
#[derive(Clone, Debug, thiserror::Error)]
pub enum FmtError {
    /// The text does not parse; nothing is formatted.
    #[error("the program has syntax errors")]
    Parse(Vec<Diag>),
    /// The layout would have changed the program or lost a comment: a bug in
    /// the formatter, reported instead of writing anything.
    #[error("formatting would change the program ({0}); the file is left as it is")]
    Unsafe(&'static str),
}

/// Formats a program's text. The result parses to the same tree (spans
/// aside) and holds the same comments in the same order. It keeps what is
/// the file's rather than its layout: a leading UTF-8 byte order mark stays,
/// and every line ends as the file's first line does (LF, CR LF or a lone
/// CR, as the parser accepts each).
pub fn format_source(text: &str) -> Result<String, FmtError> {
    let (bom, body) = match text.strip_prefix('\u{feff}') {
        Some(body) => ("\u{feff}", body),
        None => ("", text),
    };
    let eol = line_end(body);
    let text = source_text(text);
    let program = parse(FileId(0), &text).map_err(FmtError::Parse)?;
    let found = comments::comments(&text);
    let out = print::Printer::new(&text, &found).file(&program.stmts);
    verify(&text, &program, &found, &out)?;
    Ok(match eol {
        "\n" => format!("{bom}{out}"),
        eol => format!("{bom}{}", out.replace('\n', eol)),
    })
}

/// The text [`format_source`] lays out and reports syntax errors in: no
/// byte order mark, every line end (CR LF, a lone CR) a LF.
pub fn source_text(text: &str) -> String {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.replace("\r\n", "\n").replace('\r', "\n")
}

/// How the first line of `text` ends (LF when none does).
fn line_end(text: &str) -> &'static str {
    match text.find(['\r', '\n']).map(|i| &text.as_bytes()[i..]) {
        Some([b'\r', b'\n', ..]) => "\r\n",
        Some([b'\r', ..]) => "\r",
        _ => "\n",
    }
}

/// Checks that `out` is the same program as `text` with the same comments.
fn verify(
    text: &str,
    program: &Program,
    found: &[comments::Comment],
    out: &str,
) -> Result<(), FmtError> {
    let again = parse(FileId(0), out).map_err(|_| FmtError::Unsafe("the result does not parse"))?;
    if shape(program) != shape(&again) {
        return Err(FmtError::Unsafe("the result parses to a different program"));
    }
    let before = found.iter().map(|c| c.text(text).trim_end());
    let after = comments::comments(out);
    let after = after.iter().map(|c| c.text(out).trim_end());
    if !before.eq(after) {
        return Err(FmtError::Unsafe("a comment would be lost or changed"));
    }
    Ok(())
}

/// The tree of a program with every span left out, for comparison.
pub fn shape(program: &Program) -> String {
    let text = format!("{:?}", program.stmts);
    let mut out = String::with_capacity(text.len());
    let mut rest = text.as_str();
    while let Some(i) = rest.find("Span {") {
        out.push_str(&rest[..i]);
        out.push_str("Span");
        rest = &rest[i..];
        rest = rest.find('}').map_or("", |j| &rest[j + 1..]);
    }
    out.push_str(rest);
    out
}
