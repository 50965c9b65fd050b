//! Functions stay under about 80 lines: every function with a body in the
//! `.rs` files under `src/` (and `crates/`, where it exists) is measured
//! from the line of its `fn` to the line of its closing brace, and one over
//! [`LIMIT`] fails the test with its file, line and length.
//!
//! The measure is a brace counter, not a Rust parser: it skips comments
//! (nested block comments too), string, byte-string and raw-string literals
//! and character literals, tells a character literal from a lifetime, and
//! takes `fn NAME` up to the first `{` (a body) or a `;` outside brackets
//! (no body). Its own test below holds it to a sample with a `"{"` string.
//!
//! [`ALLOWED`] names the functions over the limit in files under
//! restructuring elsewhere. It may only shrink: an entry whose function is
//! no longer over the limit, or no longer there, fails the test too.

use std::path::{Path, PathBuf};

/// The most lines a function may have, from `fn` to its closing brace.
const LIMIT: usize = 80;

/// Functions known to be over [`LIMIT`], as (file, function name); to be
/// split and removed from here. An entry covers every function of that
/// name in that file.
const ALLOWED: &[(&str, &str)] = &[];

/// A function with a body found in a source text.
#[derive(Debug, PartialEq)]
struct Function {
    name: String,
    /// The line of its `fn`, from 1.
    line: usize,
    /// Lines from its `fn` to its closing brace, both counted.
    lines: usize,
}

/// What the measure needs of a source text: words and the punctuation
/// that opens or ends a body or a signature, each with its line.
#[derive(Debug, PartialEq)]
enum Token {
    Word(String),
    Punct(char),
}

/// The words and the punctuation `{ } ; ( ) [ ]` of `source` with their
/// lines; comments and the contents of literals are skipped.
fn tokens(source: &str) -> Vec<(Token, usize)> {
    let chars: Vec<char> = source.chars().collect();
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    // Moves past `chars[from..to]`, counting its line breaks.
    let skip = |from: usize, to: usize, line: &mut usize| {
        *line += chars[from..to.min(chars.len())]
            .iter()
            .filter(|&&c| c == '\n')
            .count();
        to.min(chars.len())
    };
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            let end = (i..chars.len()).find(|&k| chars[k] == '\n');
            i = end.unwrap_or(chars.len());
        } else if c == '/' && next == Some('*') {
            i = skip(i, block_comment_end(&chars, i), &mut line);
        } else if c == '"' {
            i = skip(i, string_end(&chars, i + 1), &mut line);
        } else if c == '\'' {
            i = char_literal_end(&chars, i);
        } else if c.is_alphabetic() || c == '_' {
            let end = (i..chars.len())
                .find(|&k| !(chars[k].is_alphanumeric() || chars[k] == '_'))
                .unwrap_or(chars.len());
            let word: String = chars[i..end].iter().collect();
            match literal_after_prefix(&chars, &word, end) {
                Some(literal_end) => i = skip(i, literal_end, &mut line),
                None => {
                    out.push((Token::Word(word), line));
                    i = end;
                }
            }
        } else {
            if "{};()[]".contains(c) {
                out.push((Token::Punct(c), line));
            }
            if c == '\n' {
                line += 1;
            }
            i += 1;
        }
    }
    out
}

/// The end of the block comment that starts at `start` (comments nest).
fn block_comment_end(chars: &[char], start: usize) -> usize {
    let mut depth = 0;
    let mut i = start;
    while i < chars.len() {
        match (chars[i], chars.get(i + 1)) {
            ('/', Some('*')) => {
                depth += 1;
                i += 2;
            }
            ('*', Some('/')) => {
                depth -= 1;
                i += 2;
                if depth == 0 {
                    return i;
                }
            }
            _ => i += 1,
        }
    }
    chars.len()
}

/// The end of a string whose contents start at `from` (after its `"`).
fn string_end(chars: &[char], from: usize) -> usize {
    let mut i = from;
    while i < chars.len() {
        match chars[i] {
            '\\' => i += 2,
            '"' => return i + 1,
            _ => i += 1,
        }
    }
    chars.len()
}

/// Past the `'` at `start`: the end of a character literal (`'{'`,
/// `'\n'`, `'\u{7b}'`), or just past the `'` of a lifetime (`'a`).
fn char_literal_end(chars: &[char], start: usize) -> usize {
    match chars.get(start + 1) {
        Some('\\') => (start + 3..chars.len())
            .find(|&k| chars[k] == '\'')
            .map_or(chars.len(), |k| k + 1),
        Some(_) if chars.get(start + 2) == Some(&'\'') => start + 3,
        _ => start + 1,
    }
}

/// The end of the literal that the word `word` (ending at `end`) opens as
/// a prefix: `b"..."`, `r"..."`, `r#"..."#`, `br#"..."#`, `c"..."`;
/// `None` for a word that is not one.
fn literal_after_prefix(chars: &[char], word: &str, end: usize) -> Option<usize> {
    let raw = match word {
        "b" | "c" => false,
        "r" | "br" | "cr" => true,
        _ => return None,
    };
    if !raw {
        return (chars.get(end) == Some(&'"')).then(|| string_end(chars, end + 1));
    }
    let hashes = chars[end..].iter().take_while(|&&c| c == '#').count();
    if chars.get(end + hashes) != Some(&'"') {
        return None; // a raw identifier such as `r#type`
    }
    let close: Vec<char> = std::iter::once('"')
        .chain(std::iter::repeat_n('#', hashes))
        .collect();
    let from = end + hashes + 1;
    (from..chars.len())
        .find(|&k| chars[k..].starts_with(&close))
        .map(|k| k + close.len())
        .or(Some(chars.len()))
}

/// The functions with a body in `source`, in order of their `fn`, nested
/// ones too.
fn functions(source: &str) -> Vec<Function> {
    let tokens = tokens(source);
    let mut found = Vec::new();
    for (k, (token, line)) in tokens.iter().enumerate() {
        let (Token::Word(fn_word), Some((Token::Word(name), _))) = (token, tokens.get(k + 1))
        else {
            continue;
        };
        if fn_word != "fn" {
            continue;
        }
        if let Some(end) = body_end(&tokens[k + 2..]) {
            found.push(Function {
                name: name.clone(),
                line: *line,
                lines: end - line + 1,
            });
        }
    }
    found
}

/// The line of the closing brace of the body that follows a signature
/// (`tokens` starts after `fn NAME`); `None` for a function without one.
fn body_end(tokens: &[(Token, usize)]) -> Option<usize> {
    let mut brackets = 0i32;
    let mut braces = 0i32;
    for (token, line) in tokens {
        let Token::Punct(c) = token else { continue };
        match c {
            '(' | '[' => brackets += 1,
            ')' | ']' => brackets -= 1,
            ';' if braces == 0 && brackets == 0 => return None,
            '{' => braces += 1,
            '}' => {
                braces -= 1;
                if braces == 0 {
                    return Some(*line);
                }
            }
            _ => {}
        }
    }
    None
}

/// The `.rs` files under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_counter_measures_a_sample() {
    let sample = r##"
/// A doc comment with a { brace.
fn brace_in_a_string() -> &'static str {
    let s = "{";
    let t = r#"{ "{" }"#;
    let c = '{';
    let e = '\'';
    /* a { block /* nested } */ comment { */
    // a { line comment
    s
}

trait T {
    fn declared(&self, a: [u8; 4]);
    fn with_default<'a>(&'a self) -> &'a str {
        "}"
    }
}

fn outer() {
    fn inner(x: [u8; 2]) -> u8 {
        x[0]
    }
    let b = b"{";
    let _ = inner([1, 2]);
}
"##;
    let found: Vec<(String, usize, usize)> = functions(sample)
        .into_iter()
        .map(|f| (f.name, f.line, f.lines))
        .collect();
    let want = [
        ("brace_in_a_string", 3, 9),
        ("with_default", 15, 3),
        ("outer", 20, 7),
        ("inner", 21, 3),
    ];
    let want: Vec<(String, usize, usize)> = want
        .iter()
        .map(|&(n, l, c)| (n.to_string(), l, c))
        .collect();
    assert_eq!(found, want);
}

#[test]
fn an_unclosed_literal_or_comment_ends_the_text() {
    assert_eq!(functions("fn f() { let s = \"{ }"), vec![]);
    assert_eq!(
        functions("fn f() { /* } */ }\nfn g() { /* }"),
        vec![Function {
            name: "f".into(),
            line: 1,
            lines: 1
        }]
    );
}

#[test]
fn functions_stay_under_the_limit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("crates"), &mut files);
    assert!(files.len() > 50, "found only {} source files", files.len());
    let mut over = Vec::new();
    let mut allowed_seen = vec![false; ALLOWED.len()];
    for path in &files {
        let file = path
            .strip_prefix(root)
            .expect("under the manifest directory")
            .to_string_lossy()
            .replace('\\', "/");
        let source = std::fs::read_to_string(path).expect("a readable source file");
        for f in functions(&source).into_iter().filter(|f| f.lines > LIMIT) {
            match ALLOWED.iter().position(|&(a, n)| a == file && n == f.name) {
                Some(k) => allowed_seen[k] = true,
                None => over.push(format!(
                    "{file}:{}: `{}` is {} lines",
                    f.line, f.name, f.lines
                )),
            }
        }
    }
    let stale: Vec<String> = ALLOWED
        .iter()
        .zip(&allowed_seen)
        .filter(|(_, seen)| !**seen)
        .map(|((file, name), _)| format!("{file}: `{name}`"))
        .collect();
    let mut report = String::new();
    if !over.is_empty() {
        report += &format!(
            "functions over {LIMIT} lines (split them):\n  {}\n",
            over.join("\n  ")
        );
    }
    if !stale.is_empty() {
        report += &format!(
            "allow-listed but no longer over {LIMIT} lines, or gone (remove them from ALLOWED):\n  {}\n",
            stale.join("\n  ")
        );
    }
    assert!(report.is_empty(), "{report}");
}
