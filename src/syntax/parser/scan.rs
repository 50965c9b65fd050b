//! A quick lexical pass over the whole file, run before pest.
//!
//! It finds what a PEG parse cannot report well or at all: how brackets pair
//! up (for "unclosed `{`" and for resynchronising after an error), strings and
//! block comments that never end, nesting deeper than [`MAX_NESTING`] (which
//! would otherwise cost stack), and the token-level errors that do not stop
//! the grammar (an unknown unit after a number, a number too large). It never
//! fails: on odd input it reports what it can and the parser decides.
//!
//! Its idea of tokens agrees with `grammar/fprog.pest`: comments, strings,
//! identifiers `[A-Za-z_][A-Za-z0-9_]*` and numbers are lexed the same way.

use super::errors;
use crate::diag::Diag;
use crate::syntax::span::FileId;

/// Deepest allowed nesting of `(` and `{`.
pub(super) const MAX_NESTING: usize = 64;

/// Which statement a `{` opens, as far as the line's first word tells.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Owner {
    /// `task NAME in F {`: the block holds axes, not statements.
    Task,
    /// `world {`: the block holds objects, not statements.
    World,
    /// Any other block, or a `(`.
    Other,
}

/// An opening bracket and where it closes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Open {
    /// Byte offset of the bracket.
    pub pos: usize,
    /// `(` or `{`.
    pub ch: u8,
    /// Byte offset of the matching closing bracket, if there is one.
    pub close: Option<usize>,
    /// The statement the bracket belongs to.
    pub owner: Owner,
}

/// What the lexical pass found.
#[derive(Debug, Default)]
pub(super) struct Scan {
    /// Opening brackets in source order.
    pub opens: Vec<Open>,
    /// Lexical problems, in source order.
    pub diags: Vec<Diag>,
    /// Line starts outside any `( )`, comment or string, where a statement
    /// may begin: the places the parser resumes at after an error.
    pub resume_points: Vec<usize>,
    /// For each resume point, whether its line begins with `task` or `world`.
    pub first_word: Vec<Owner>,
    /// The first bracket nested deeper than [`MAX_NESTING`].
    pub too_deep: Option<usize>,
    /// Closing brackets that match no opening one.
    pub stray: Vec<usize>,
    /// A `/*` that never ends: the rest of the file is that comment.
    pub unclosed_comment: Option<usize>,
}

/// Statement words that decide what a `{` holds.
fn owner_of(word: &str) -> Owner {
    match word {
        "task" => Owner::Task,
        "world" => Owner::World,
        _ => Owner::Other,
    }
}

fn is_ident_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

fn is_ident_char(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// Length of the number at the start of `s` (the grammar's `number`).
pub(crate) fn number_len(s: &[u8]) -> usize {
    let digits = |from: usize| s[from..].iter().take_while(|b| b.is_ascii_digit()).count();
    let mut n = digits(0);
    if n == 0 {
        return 0;
    }
    if s.get(n) == Some(&b'.') && s.get(n + 1).is_some_and(u8::is_ascii_digit) {
        n += 1 + digits(n + 1);
    }
    if matches!(s.get(n), Some(b'e' | b'E')) {
        let sign = usize::from(matches!(s.get(n + 1), Some(b'+' | b'-')));
        let exp = digits(n + 1 + sign);
        if exp > 0 {
            n += 1 + sign + exp;
        }
    }
    n
}

impl Scan {
    /// Lexes `text` (a file with id `file`).
    pub(super) fn new(file: FileId, text: &str) -> Scan {
        let bytes = text.as_bytes();
        let mut scan = Scan {
            resume_points: vec![0],
            ..Scan::default()
        };
        // Indices into `opens` of brackets not yet closed.
        let mut stack: Vec<usize> = Vec::new();
        // First word of the current statement, if seen.
        let mut stmt_word: Option<(usize, usize)> = None;
        let mut i = 0;
        while i < bytes.len() {
            let b = bytes[i];
            match b {
                b'\n' => {
                    i += 1;
                    let in_paren = stack.iter().any(|&k| scan.opens[k].ch == b'(');
                    if !in_paren {
                        scan.resume_points.push(i);
                        stmt_word = None;
                    }
                    continue;
                }
                b'/' if bytes.get(i + 1) == Some(&b'/') => {
                    while i < bytes.len() && bytes[i] != b'\n' {
                        i += 1;
                    }
                    continue;
                }
                b'/' if bytes.get(i + 1) == Some(&b'*') => {
                    match text[i + 2..].find("*/") {
                        Some(k) => i += 2 + k + 2,
                        None => {
                            scan.diags.push(errors::unclosed_comment(file, i));
                            scan.unclosed_comment = Some(i);
                            return scan;
                        }
                    }
                    continue;
                }
                b'"' => {
                    i = scan.string(file, text, i);
                    continue;
                }
                b';' => {
                    stmt_word = None;
                }
                b'(' | b'{' => {
                    let owner = match (b, stmt_word) {
                        (b'{', Some((s, e))) => owner_of(&text[s..e]),
                        _ => Owner::Other,
                    };
                    scan.open(&mut stack, i, b, owner);
                    if b == b'{' {
                        stmt_word = None;
                    }
                }
                b')' | b'}' => {
                    scan.close(&mut stack, i, b);
                    if b == b'}' {
                        stmt_word = None;
                    }
                }
                _ if is_ident_start(b) => {
                    i = scan.word(text, i, &mut stmt_word);
                    continue;
                }
                _ if b.is_ascii_digit() => {
                    i = scan.number(file, text, i);
                    continue;
                }
                _ => {}
            }
            i += 1;
        }
        scan
    }

    /// Records the bracket `ch` (`(` or `{`) opened at `pos`, of `owner`;
    /// `stack` holds the indices into `opens` of the brackets not yet closed.
    fn open(&mut self, stack: &mut Vec<usize>, pos: usize, ch: u8, owner: Owner) {
        stack.push(self.opens.len());
        self.opens.push(Open {
            pos,
            ch,
            close: None,
            owner,
        });
        if stack.len() > MAX_NESTING && self.too_deep.is_none() {
            self.too_deep = Some(pos);
        }
    }

    /// Closes the innermost open bracket that the `ch` (`)` or `}`) at
    /// `pos` matches, closing those inside it; with none, `ch` is stray.
    fn close(&mut self, stack: &mut Vec<usize>, pos: usize, ch: u8) {
        let want = if ch == b')' { b'(' } else { b'{' };
        if let Some(depth) = stack.iter().rposition(|&k| self.opens[k].ch == want) {
            self.opens[stack[depth]].close = Some(pos);
            stack.truncate(depth);
        } else {
            self.stray.push(pos);
        }
    }

    /// Lexes a word starting at `start`, which is the first of its statement
    /// if `stmt_word` is `None` (then recorded there, and as the first word
    /// after a resume point); returns its end.
    fn word(&mut self, text: &str, start: usize, stmt_word: &mut Option<(usize, usize)>) -> usize {
        let bytes = text.as_bytes();
        let end = start
            + bytes[start..]
                .iter()
                .take_while(|&&c| is_ident_char(c))
                .count();
        if stmt_word.is_none() {
            *stmt_word = Some((start, end));
            if self.resume_points.last().is_some_and(|&p| p <= start)
                && self.first_word.len() < self.resume_points.len()
            {
                self.first_word
                    .resize(self.resume_points.len() - 1, Owner::Other);
                self.first_word.push(owner_of(&text[start..end]));
            }
        }
        end
    }

    /// Lexes a string starting at the `"` at `start`; returns where lexing goes on.
    fn string(&mut self, file: FileId, text: &str, start: usize) -> usize {
        let bytes = text.as_bytes();
        let mut i = start + 1;
        while i < bytes.len() {
            match bytes[i] {
                b'"' => return i + 1,
                b'\n' => break,
                b'\\' => {
                    let next = text[i + 1..].chars().next();
                    match next {
                        Some('n' | 't' | '"' | '\\') => i += 2,
                        Some('\n') | None => break,
                        Some(c) => {
                            self.diags.push(errors::bad_escape(file, i, c));
                            i += 1 + c.len_utf8();
                        }
                    }
                }
                _ => i += 1,
            }
        }
        self.diags.push(errors::unclosed_string(file, start, i));
        i
    }

    /// Lexes a number at `start` and the word after it; returns where lexing goes on.
    fn number(&mut self, file: FileId, text: &str, start: usize) -> usize {
        let bytes = text.as_bytes();
        let end = start + number_len(&bytes[start..]);
        if let Some(d) = errors::check_number(file, &text[start..end], start) {
            self.diags.push(d);
        }
        let mut j = end;
        while j < bytes.len() && matches!(bytes[j], b' ' | b'\t' | b'\r') {
            j += 1;
        }
        if j < bytes.len() && is_ident_start(bytes[j]) {
            let word_end = j + bytes[j..].iter().take_while(|&&c| is_ident_char(c)).count();
            if let Some(d) = errors::check_unit_word(file, &text[j..word_end], j) {
                self.diags.push(d);
            }
        }
        end
    }

    /// Where to resume parsing after an error at `pos`: after the task or
    /// world block that holds it, else at the next line that begins a
    /// statement. `None` when nothing is left to parse.
    pub(super) fn resume_after(&self, pos: usize) -> Option<usize> {
        let holder = self.opens.iter().find(|o| {
            o.ch == b'{'
                && o.owner != Owner::Other
                && o.pos < pos
                && o.close.is_none_or(|c| c >= pos)
        });
        if let Some(block) = holder {
            return block.close.map(|c| c + 1);
        }
        // A `task` or `world` line without its `{`: skip to its stray `}`.
        let k = self.resume_points.partition_point(|&p| p <= pos);
        if let Some(&line) = k.checked_sub(1).and_then(|k| self.resume_points.get(k)) {
            let word = self.first_word.get(k - 1).copied().unwrap_or(Owner::Other);
            let opened = self
                .opens
                .iter()
                .any(|o| o.ch == b'{' && o.pos >= line && o.pos < pos);
            if word != Owner::Other && !opened {
                if let Some(&close) = self.stray.iter().find(|&&c| c > pos) {
                    return Some(close + 1);
                }
            }
        }
        let k = self.resume_points.partition_point(|&p| p <= pos);
        self.resume_points.get(k).copied()
    }

    /// The innermost `(` or `{` before `pos` that is never closed.
    pub(super) fn unclosed_before(&self, pos: usize, ch: u8) -> Option<usize> {
        self.opens
            .iter()
            .rev()
            .find(|o| o.ch == ch && o.pos < pos && o.close.is_none())
            .map(|o| o.pos)
    }
}
