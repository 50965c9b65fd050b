//! Parse errors as diagnostics a robot programmer reads.
//!
//! pest reports a failure as a byte offset and the grammar rules it tried
//! there; [`from_pest`] turns the rules into words ("expected `{` to open the
//! task's axes"), points at the whole offending token, and adds what the text
//! around it makes obvious: a misspelt statement keyword, an unclosed `{` or
//! `(`, a word that is a keyword. No pest rule name reaches a message. The
//! other constructors here build the token-level diagnostics shared by the
//! lexical pass and the lowering, so both report a problem identically.

use crate::diag::code;
use pest::error::{Error, ErrorVariant, InputLocation};

use super::grammar::Rule;
use super::scan::{Scan, MAX_NESTING};
use crate::diag::{edit_distance, Diag, Kind};
use crate::syntax::span::{FileId, Span};
use crate::units::unit_names;

/// The code of every parse diagnostic.
pub(super) const CODE: crate::diag::Code = code::PARSE;

/// Words that begin a statement, for "did you mean" on a misspelt one.
const STATEMENT_WORDS: &[&str] = &[
    "use", "robot", "sensor", "world", "frame", "task", "fn", "let", "if", "while", "repeat",
    "for", "with", "switch", "move", "wait", "return", "zero", "break", "continue",
];

/// Reserved words (the grammar's `keyword`).
pub(super) const KEYWORDS: &[&str] = &[
    "use", "let", "fn", "frame", "task", "if", "else", "while", "repeat", "for", "in", "with",
    "switch", "to", "move", "wait", "until", "return", "and", "or", "not", "true", "false",
    "break", "continue",
];

/// Words that are keywords only after an expression in `move`, `wait` and `zero`.
const CLAUSE_WORDS: &[&str] = &["speed", "accel", "timeout", "forced"];

fn error(span: Span, message: impl Into<String>) -> Diag {
    Diag::error(Kind::Parse, CODE, span, message)
}

/// True for a reserved word.
pub(super) fn is_keyword(word: &str) -> bool {
    KEYWORDS.contains(&word)
}

/// The candidate a misspelt `word` most likely stands for: the closest by edit
/// distance (a swap of two neighbouring letters counts as one edit), within
/// the same limit as [`crate::diag::suggest`]; among equally close ones, a
/// slip to a neighbouring key (`nm` for `mm`) first, then list order.
pub(super) fn best_match<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| **c != word)
        .map(|(i, c)| {
            let d = if is_swap(word, c) {
                1
            } else {
                edit_distance(word, c)
            };
            (d, !is_key_slip(word, c), i, *c)
        })
        .filter(|(d, ..)| *d <= limit)
        .min()
        .map(|(.., c)| c)
}

/// True when `b` is `a` with two neighbouring characters swapped.
fn is_swap(a: &str, b: &str) -> bool {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    if a.len() != b.len() {
        return false;
    }
    let diff: Vec<usize> = (0..a.len()).filter(|&i| a[i] != b[i]).collect();
    diff.len() == 2
        && diff[1] == diff[0] + 1
        && a[diff[0]] == b[diff[1]]
        && a[diff[1]] == b[diff[0]]
}

/// True when `b` is `a` with one character replaced by a neighbouring key.
fn is_key_slip(a: &str, b: &str) -> bool {
    const ROWS: [&str; 3] = ["qwertyuiop", "asdfghjkl", "zxcvbnm"];
    let near = |x: char, y: char| {
        let find = |c: char| {
            ROWS.iter()
                .enumerate()
                .find_map(|(r, row)| row.find(c).map(|k| (r as i32, k as i32)))
        };
        match (find(x), find(y)) {
            (Some((r1, k1)), Some((r2, k2))) => (r1 - r2).abs() <= 1 && (k1 - k2).abs() <= 1,
            _ => false,
        }
    };
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    if a.len() != b.len() {
        return false;
    }
    let diff: Vec<usize> = (0..a.len()).filter(|&i| a[i] != b[i]).collect();
    diff.len() == 1 && near(a[diff[0]], b[diff[0]])
}

/// "unclosed comment" for a `/*` at `pos` that never ends.
pub(super) fn unclosed_comment(file: FileId, pos: usize) -> Diag {
    error(Span::new(file, pos, pos + 2), "unclosed comment")
        .with_label("this comment is never closed")
        .with_help("end a block comment with `*/`")
}

/// "unclosed string" for a `"` at `start`; the string runs to `end`.
pub(super) fn unclosed_string(file: FileId, start: usize, end: usize) -> Diag {
    error(Span::new(file, start, end), "unclosed string")
        .with_label("this string has no closing `\"`")
        .with_help("a string ends on the line it starts on; close it with `\"`")
}

/// "unknown escape" for a `\c` at `pos`.
pub(super) fn bad_escape(file: FileId, pos: usize, c: char) -> Diag {
    error(
        Span::new(file, pos, pos + 1 + c.len_utf8()),
        format!("unknown escape `\\{c}` in a string"),
    )
    .with_label("not an escape fprog knows")
    .with_help("the escapes are `\\n`, `\\t`, `\\\"` and `\\\\`")
}

/// The value of a number as written, `None` if it is too large for an `f64`.
pub(super) fn number_value(text: &str) -> Option<f64> {
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

/// "number too large" for the number `text` written at `start`, if it is.
pub(super) fn check_number(file: FileId, text: &str, start: usize) -> Option<Diag> {
    number_value(text).is_none().then(|| {
        error(
            Span::new(file, start, start + text.len()),
            "number too large",
        )
        .with_label("this number does not fit in a 64-bit float")
        .with_help("write it with a smaller unit or exponent")
    })
}

/// The diagnostic for a word written right after a number, if the word is
/// neither a unit nor a keyword that may follow a number.
pub(super) fn check_unit_word(file: FileId, word: &str, start: usize) -> Option<Diag> {
    if unit_names().any(|u| u == word) || is_keyword(word) || CLAUSE_WORDS.contains(&word) {
        return None;
    }
    let span = Span::new(file, start, start + word.len());
    let units: Vec<&str> = unit_names().collect();
    Some(match best_match(word, &units) {
        Some(unit) => error(span, format!("unknown unit `{word}`"))
            .with_label("not a unit fprog knows")
            .with_help(format!("did you mean `{unit}`?")),
        None => error(span, format!("unexpected name `{word}` after a number"))
            .with_label("expected a unit or an operator here")
            .with_help(format!(
                "to multiply, write `* {word}`; the units are {}",
                units.join(" ")
            )),
    })
}

/// "unit power too large" for a `^k` that does not fit.
pub(super) fn bad_power(span: Span) -> Diag {
    error(span, "unit power too large").with_label("a unit power must lie between -128 and 127")
}

/// "nested too deeply" at the bracket at `pos`.
pub(super) fn too_deep(file: FileId, pos: usize) -> Diag {
    error(
        Span::new(file, pos, pos + 1),
        "the program is nested too deeply",
    )
    .with_label(format!("more than {MAX_NESTING} brackets are open here"))
    .with_help("split the expression or the blocks with `let` or a function")
}

/// A plain parse error at `span` with a label and an optional help line.
pub(super) fn at(span: Span, message: impl Into<String>, label: impl Into<String>) -> Diag {
    error(span, message).with_label(label)
}

/// What an expected value is called.
const VALUE: &str = "a value (a number, a name or `(`)";

/// Rules tried only where a statement may begin.
fn is_statement_start(rule: Rule) -> bool {
    use Rule::*;
    matches!(
        rule,
        kw_use
            | kw_robot
            | kw_sensor
            | kw_world
            | kw_frame
            | kw_task
            | kw_fn
            | kw_let
            | kw_while
            | kw_repeat
            | kw_for
            | kw_with
            | kw_switch
            | kw_move
            | kw_wait
            | kw_return
            | kw_zero
            | use_stmt
            | robot_decl
            | sensor_decl
            | world_decl
            | frame_decl
            | task_decl
            | fn_decl
            | let_stmt
            | while_stmt
            | repeat_stmt
            | for_stmt
            | with_stmt
            | switch_stmt
            | move_stmt
            | wait_until_stmt
            | wait_stmt
            | return_stmt
            | zero_stmt
            | assign_stmt
            | expr_stmt
            | a_statement
    )
}

/// Rules tried only where a value may begin.
fn is_value_start(rule: Rule) -> bool {
    use Rule::*;
    matches!(
        rule,
        number | quantity | string | bool_lit | expr | pos_arg | a_value
    )
}

/// Rules that may begin a value (a name and `(` among them).
fn is_value_part(rule: Rule) -> bool {
    use Rule::*;
    is_value_start(rule) || matches!(rule, ident | call | paren | lparen | op_neg | op_not)
}

/// How an expected rule reads, and how specific it is (higher wins).
fn expected(rule: Rule) -> Option<(u8, &'static str)> {
    use Rule::*;
    Some(match rule {
        axis_name => (5, "an axis name such as `z`"),
        task_lbrace => (5, "`{` to open the task's axes"),
        move_kind => (5, "`ptp` or `lin` after `move`"),
        switch_dot => (5, "`.` and an axis, as in `press.z`"),
        expr | pos_arg | number | quantity | string | bool_lit | a_value => (4, VALUE),
        ident => (4, "a name"),
        lbrace => (4, "`{`"),
        kw_if => (4, "`if`"),
        kw_in => (4, "`in`"),
        kw_to => (4, "`to`"),
        kw_until => (3, "`until`"),
        range_dots => (4, "`..` (as in `0..3`)"),
        assign_eq => (3, "`=`"),
        lparen => (3, "`(`"),
        comma => (2, "`,`"),
        rparen => (2, "`)`"),
        colon => (2, "`:`"),
        rbrace => (2, "`}`"),
        move_clause | kw_speed | kw_accel => (2, "`speed`, `accel`, `until`"),
        kw_timeout => (2, "`timeout`"),
        kw_over => (2, "`over`"),
        kw_forced => (2, "`forced`"),
        stmt_end => (2, "the end of the statement (a new line or `;`)"),
        use_stmt | robot_decl | sensor_decl | world_decl | frame_decl | task_decl | fn_decl
        | let_stmt | if_stmt | while_stmt | repeat_stmt | for_stmt | with_stmt | switch_stmt
        | move_stmt | wait_until_stmt | wait_stmt | return_stmt | zero_stmt | assign_stmt
        | break_stmt | continue_stmt | expr_stmt | world_obj | axis_decl | named_arg
        | a_statement => (1, "a statement"),
        EOI => (1, "the end of the file"),
        kw_else => (0, "`else`"),
        op_or | op_and | op_eq | op_ne | op_le | op_lt | op_ge | op_gt | op_add | op_sub
        | op_mul | op_div | op_rem | op_pow | field | dot => (0, "an operator"),
        _ => return None,
    })
}

/// Joins descriptions as "a, b or c".
fn join_or(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => (*one).to_string(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// The token at `pos`: its byte range and how to name it in a message.
fn token_at(text: &str, pos: usize) -> (usize, usize, String) {
    let bytes = text.as_bytes();
    let Some(c) = text[pos..].chars().next() else {
        return (pos, pos, "the end of the file".to_string());
    };
    let word_len = |from: usize| {
        bytes[from..]
            .iter()
            .take_while(|b| b.is_ascii_alphanumeric() || **b == b'_')
            .count()
    };
    if c == '\n' {
        return (pos, pos, "the end of the line".to_string());
    }
    if c.is_ascii_alphabetic() || c == '_' {
        let end = pos + word_len(pos);
        let word = &text[pos..end];
        let what = if is_keyword(word) {
            format!("the keyword `{word}`")
        } else {
            format!("`{word}`")
        };
        return (pos, end, what);
    }
    if c.is_ascii_digit() {
        let n = super::scan::number_len(&bytes[pos..]);
        return (
            pos,
            pos + n,
            format!("the number `{}`", &text[pos..pos + n]),
        );
    }
    if c == '"' {
        let end = text[pos + 1..]
            .find(['"', '\n'])
            .map_or(text.len(), |k| (pos + 1 + k + 1).min(text.len()));
        return (pos, end, "a string".to_string());
    }
    for two in ["==", "!=", "<=", ">=", ".."] {
        if text[pos..].starts_with(two) {
            return (pos, pos + 2, format!("`{two}`"));
        }
    }
    // a control character, a BOM out of place or a zero-width space is
    // invisible between backquotes: named by its code point instead
    let shown = if c == ' ' {
        "a space".to_string()
    } else if c == '\t' {
        "a tab".to_string()
    } else if c.is_control()
        || c.is_whitespace()
        || matches!(c, '\u{200b}'..='\u{200f}' | '\u{feff}')
    {
        format!("the character U+{:04X}", u32::from(c))
    } else {
        format!("`{c}`")
    };
    (pos, pos + c.len_utf8(), shown)
}

/// The word before `pos` (over spaces only) if it is the first word of a
/// statement: its byte range.
fn statement_word_before(text: &str, pos: usize) -> Option<(usize, usize)> {
    let bytes = text.as_bytes();
    let is_space = |b: u8| b == b' ' || b == b'\t' || b == b'\r';
    let mut end = pos;
    while end > 0 && is_space(bytes[end - 1]) {
        end -= 1;
    }
    let mut start = end;
    while start > 0 && (bytes[start - 1].is_ascii_alphanumeric() || bytes[start - 1] == b'_') {
        start -= 1;
    }
    if start == end || !(bytes[start].is_ascii_alphabetic() || bytes[start] == b'_') {
        return None;
    }
    let mut before = start;
    while before > 0 && is_space(bytes[before - 1]) {
        before -= 1;
    }
    let at_start = before == 0 || matches!(bytes[before - 1], b'\n' | b';' | b'{' | b'}');
    at_start.then_some((start, end))
}

/// Turns a pest error from parsing `text[base..]` into a diagnostic over
/// `text`; also returns the error's byte offset in `text`.
pub(super) fn from_pest(
    file: FileId,
    text: &str,
    base: usize,
    err: &Error<Rule>,
    scan: &Scan,
) -> (Diag, usize) {
    let rel = match err.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let pos = (base + rel).min(text.len());
    let positives: &[Rule] = match &err.variant {
        ErrorVariant::ParsingError { positives, .. } => positives,
        ErrorVariant::CustomError { .. } => {
            // The call or stack limit: only very deep nesting gets here.
            return (too_deep(file, pos), pos);
        }
    };
    (describe(file, text, pos, positives, scan), pos)
}

fn describe(file: FileId, text: &str, pos: usize, positives: &[Rule], scan: &Scan) -> Diag {
    let (start, end, found) = token_at(text, pos);
    let span = if start == text.len() {
        // Point just after the last token: the end of the file may be blank.
        let last = text.trim_end().len();
        Span::new(file, last, last)
    } else {
        Span::new(file, start, end)
    };
    if let Some(diag) = misspelt_statement(file, text, pos) {
        return diag;
    }
    let mut best = expected_words(positives);
    let wants = |r: Rule| positives.contains(&r);

    // The file ends inside a block.
    if start == text.len() && wants(Rule::rbrace) {
        if let Some(open) = scan.unclosed_before(pos, b'{') {
            return at(span, "unclosed `{`", "the file ends here")
                .with_related(Span::new(file, open, open + 1), "this `{` is never closed")
                .with_help("add a `}` where the block ends");
        }
    }

    let mut diag = if best.is_empty() {
        at(span, format!("unexpected {found}"), "not expected here")
    } else {
        // "the end of ..." reads best last.
        best.sort_by_key(|w| w.starts_with("the end"));
        let what = join_or(&best);
        let label = if what.len() <= 48 {
            format!("expected {what}")
        } else {
            "not expected here".to_string()
        };
        at(span, format!("expected {what}, found {found}"), label)
    };
    if wants(Rule::rparen) {
        if let Some(open) = scan.unclosed_before(pos, b'(') {
            diag = diag.with_related(Span::new(file, open, open + 1), "this `(` is never closed");
        }
    }
    match hint(text, start, end, positives, scan) {
        Some(help) => diag.with_help(help),
        None => diag,
    }
}

/// A misspelt keyword at the start of a statement: `wiat 1 s`.
fn misspelt_statement(file: FileId, text: &str, pos: usize) -> Option<Diag> {
    let (ws, we) = statement_word_before(text, pos)?;
    let word = &text[ws..we];
    if is_keyword(word) {
        return None;
    }
    let kw = best_match(word, STATEMENT_WORDS)?;
    Some(
        at(
            Span::new(file, ws, we),
            format!("unknown statement `{word}`"),
            "not a statement keyword",
        )
        .with_help(format!("did you mean `{kw}`?")),
    )
}

/// What the parser expected, in words: those of the highest rank among
/// the `positives` (a statement, a value, ...), each once.
fn expected_words(positives: &[Rule]) -> Vec<&'static str> {
    let mut best: Vec<&'static str> = Vec::new();
    let mut rank = 0;
    let value_start = positives.iter().any(|&r| is_value_start(r));
    let stmt_start = positives.iter().any(|&r| is_statement_start(r));
    for &rule in positives {
        let seen = if stmt_start
            && (is_statement_start(rule) || is_value_part(rule) || rule == Rule::kw_if)
        {
            Some((6, "a statement"))
        } else if value_start && is_value_part(rule) {
            Some((4, VALUE))
        } else {
            expected(rule)
        };
        if let Some((r, what)) = seen {
            if r > rank || best.is_empty() {
                if r > rank {
                    best.clear();
                }
                rank = rank.max(r);
            }
            if r == rank && !best.contains(&what) {
                best.push(what);
            }
        }
    }
    best
}

/// The help for the token `text[start..end]` where the parser expected
/// `positives`: a stray bracket, a likely misspelling, a keyword used as a
/// name, ...
fn hint(text: &str, start: usize, end: usize, positives: &[Rule], scan: &Scan) -> Option<String> {
    let wants = |r: Rule| positives.contains(&r);
    let word = &text[start..end];
    if scan.stray.contains(&start) {
        let open = if word == "}" { "{" } else { "(" };
        return Some(format!("this `{word}` has no matching `{open}`"));
    }
    if word == ":" && wants(Rule::assign_eq) {
        return Some(
            "axes such as `z: force(10 N)` are listed inside `task NAME in FRAME { ... }`".into(),
        );
    }
    if wants(Rule::move_kind) {
        if let Some(kind) = best_match(word, &["ptp", "lin"]) {
            return Some(format!("did you mean `{kind}`?"));
        }
        return Some("`move ptp` moves in joint space, `move lin` in a straight line".into());
    }
    if is_keyword(word) && (wants(Rule::ident) || wants(Rule::axis_name)) {
        return Some(format!(
            "`{word}` is a keyword and cannot be used as a name"
        ));
    }
    if wants(Rule::kw_to) {
        if let Some(kw) = best_match(word, &["to"]) {
            return Some(format!("did you mean `{kw}`?"));
        }
    }
    if wants(Rule::move_clause) {
        if let Some(kw) = best_match(word, &["speed", "accel", "until"]) {
            return Some(format!("did you mean `{kw}`?"));
        }
    }
    if text[start..].starts_with('=') && wants(Rule::stmt_end) && !wants(Rule::assign_eq) {
        return Some(
            "only a name or a dotted place such as `press.z.setpoint` can be assigned to".into(),
        );
    }
    None
}
