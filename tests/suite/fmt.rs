//! `fprog fmt`: idempotence over every program of the repository and over
//! mutated ones, the tree kept (spans aside), every comment kept, formatted
//! programs running to their golden traces, and `--check`.

use std::path::{Path, PathBuf};

use proptest::prelude::*;

use crate::common;
use fprog::fmt::{comments::comments, format_source, shape, FmtError};
use fprog::syntax::{parse, span::FileId};
use fprog::trace::golden::check_golden;

/// Programs whose formatting is held back: formatting them moves statements
/// to other lines (a long call broken, one argument a line) and so changes
/// the line numbers (and `with` texts) that their golden traces' events
/// record. The lead re-blesses those after review; until then the test
/// below asserts that they are exactly the files not yet formatted.
const HELD_BACK: &[&str] = &[];

/// Every `.fprog` of the repository: programs/, programs/examples/, stdlib/,
/// tests/fixtures/.
fn repository_programs() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["programs", "programs/examples", "stdlib", "tests/fixtures"] {
        let dir = common::source(dir);
        let mut here: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "fprog"))
            .collect();
        here.sort();
        files.extend(here);
    }
    assert!(files.len() >= 30, "only {} programs found", files.len());
    files
}

fn relative(path: &Path) -> String {
    path.strip_prefix(env!("CARGO_MANIFEST_DIR"))
        .unwrap()
        .display()
        .to_string()
}

fn comment_texts(text: &str) -> Vec<String> {
    comments(text)
        .iter()
        .map(|c| c.text(text).trim_end().to_string())
        .collect()
}

/// Formats `text` and checks what the formatter promises: the same tree,
/// the same comments, and nothing to change on a second pass.
fn assert_formats(text: &str, what: &str) -> String {
    let once = format_source(text).unwrap_or_else(|e| panic!("{what}: {e}\n{text}"));
    let twice = format_source(&once).unwrap_or_else(|e| panic!("{what}, again: {e}"));
    assert_eq!(once, twice, "{what}: formatting is not idempotent");
    let before = parse(FileId(0), text).unwrap();
    let after = parse(FileId(0), &once).unwrap();
    assert_eq!(shape(&before), shape(&after), "{what}: the tree changed");
    assert_eq!(
        comment_texts(text),
        comment_texts(&once),
        "{what}: comments"
    );
    once
}

#[test]
fn formatting_every_program_is_idempotent_and_keeps_tree_and_comments() {
    for path in repository_programs() {
        let text = std::fs::read_to_string(&path).unwrap();
        assert_formats(&text, &relative(&path));
    }
}

#[test]
fn every_program_in_the_repository_is_formatted() {
    let mut unformatted = Vec::new();
    for path in repository_programs() {
        let text = std::fs::read_to_string(&path).unwrap();
        if format_source(&text).unwrap() != text {
            unformatted.push(relative(&path));
        }
    }
    assert_eq!(
        unformatted, HELD_BACK,
        "run `fprog fmt` on the files not formatted (and remove those formatted from HELD_BACK)"
    );
}

/// The formatted program checks and runs to the trace of its golden file:
/// every per-cycle signal, event time and the outcome. (Event line numbers
/// and the source text of `with` events follow the layout; they are taken
/// from the run of the program as written, after checking that the events
/// happen at the same times.)
#[test]
fn formatted_programs_run_to_their_golden_traces() {
    let dir = std::env::temp_dir().join(format!("fprog-fmt-golden-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut ran = 0;
    for path in repository_programs() {
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let golden = common::source("tests/golden").join(format!("{stem}.mcap"));
        if !golden.exists() {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let formatted = dir.join(path.file_name().unwrap());
        std::fs::write(&formatted, format_source(&text).unwrap()).unwrap();
        let original = common::run_program(&path);
        let mut trace = common::run_program(&formatted);
        assert_eq!(trace.events.len(), original.events.len(), "{stem}: events");
        for (e, o) in trace.events.iter_mut().zip(&original.events) {
            assert_eq!(e.t, o.t, "{stem}: event time");
            e.line = o.line;
            e.text = o.text.clone();
        }
        if let Err(e) = check_golden(&trace, &golden) {
            panic!("{stem}, formatted: {e}");
        }
        ran += 1;
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(ran >= 23, "only {ran} programs ran");
}

#[test]
fn comments_stay_where_they_were() {
    let text = "\
// head

// before robot
robot = decoupled(omega: 50/s,zeta: 0.75, cycle: 2 ms)   // trailing
task t in base { // on the brace line
  // before the axis
  z: force(1 N, stiffness: 1000 N/m),  // after the axis
  x: position
  // last in the task
}
with t {
    wait 10 ms /* block */
    let a = f(1, // inside a call: the statement is kept as written
      2)


    wait 1 ms
}
// at the end
";
    let expected = "\
// head

// before robot
robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms) // trailing
task t in base { // on the brace line
    // before the axis
    z: force(1 N, stiffness: 1000 N/m) // after the axis
    x: position
    // last in the task
}
with t {
    wait 10 ms /* block */
    let a = f(1, // inside a call: the statement is kept as written
      2)

    wait 1 ms
}
// at the end
";
    assert_eq!(assert_formats(text, "comments"), expected);
}

#[test]
fn layout_of_expressions_and_blocks() {
    let text = "let a=-(2+3)*4^2/(1000 N/m)\nif a>1 N{wait 1 s}else{if a<0 N {wait 2 s}}\nlet b=(2)/s\nlet c=(10 N)^2\nmove lin to p speed 1 mm/s until force.z<1 N\nfor i in 0..3 {}\n";
    let expected = "let a = -(2 + 3) * 4^2 / (1000 N/m)\nif a > 1 N {\n    wait 1 s\n} else if a < 0 N {\n    wait 2 s\n}\nlet b = (2) / s\nlet c = (10 N)^2\nmove lin to p speed 1 mm/s until force.z < 1 N\nfor i in 0..3 { }\n";
    assert_eq!(assert_formats(text, "layout"), expected);
}

#[test]
fn a_program_with_syntax_errors_is_not_formatted() {
    assert!(matches!(
        format_source("let a = (1 +\n"),
        Err(FmtError::Parse(_))
    ));
}

/// A program with its layout shaken: spaces between tokens, indentation,
/// blank lines, trailing white space, and comments added at line ends and
/// between lines (also inside broken calls, where they force a statement to
/// be kept as written).
fn mutate(text: &str, seed: &[u8]) -> String {
    let mut out = String::new();
    let mut k = 0;
    let mut next = || {
        k += 1;
        seed[k % seed.len()]
    };
    for line in text.lines() {
        let pick = next();
        if pick % 7 == 0 {
            out.push('\n');
        }
        if pick % 11 == 0 {
            out.push_str("   // added between lines\n");
        }
        out.push_str(&" ".repeat((next() % 5) as usize));
        let mut in_string = false;
        let code_end = line.find("//").unwrap_or(line.len());
        for (i, c) in line.trim_start().char_indices() {
            if c == '"' {
                in_string = !in_string;
            }
            out.push(c);
            if c == ' ' && !in_string && i < code_end && next() % 3 == 0 {
                out.push_str(if next() % 2 == 0 { "\t" } else { "  " });
            }
        }
        if !line.contains("//") && next() % 5 == 0 {
            out.push_str("   // added");
        }
        if next() % 4 == 0 {
            out.push_str("  ");
        }
        out.push('\n');
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn mutated_programs_format_idempotently(index in 0usize..64, seed in proptest::collection::vec(any::<u8>(), 1..64)) {
        let files = repository_programs();
        let path = &files[index % files.len()];
        let text = std::fs::read_to_string(path).unwrap();
        let mutated = mutate(&text, &seed);
        prop_assume!(parse(FileId(0), &mutated).is_ok());
        assert_formats(&mutated, &relative(path));
    }
}

fn fprog(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn fmt_check_names_files_and_writes_nothing_then_fmt_writes() {
    let dir = std::env::temp_dir().join(format!("fprog-fmt-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let messy = dir.join("messy.fprog");
    let tidy = dir.join("tidy.fprog");
    let broken = dir.join("broken.fprog");
    std::fs::write(&messy, "let  a=1 N // c\n").unwrap();
    std::fs::write(&tidy, "let a = 1 N // c\n").unwrap();
    std::fs::write(&broken, "let a = (1\n").unwrap();
    let (m, t) = (messy.to_str().unwrap(), tidy.to_str().unwrap());
    let out = fprog(&["fmt", "--check", m, t]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(String::from_utf8_lossy(&out.stdout), format!("{m}\n"));
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        "let  a=1 N // c\n"
    );
    let out = fprog(&["fmt", m, t]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(&messy).unwrap(),
        "let a = 1 N // c\n"
    );
    assert_eq!(fprog(&["fmt", "--check", m, t]).status.code(), Some(0));
    let out = fprog(&["fmt", broken.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not formatted"));
    assert_eq!(std::fs::read_to_string(&broken).unwrap(), "let a = (1\n");
    std::fs::remove_dir_all(&dir).ok();
}

/// A program as an editor may save it: with a comment first, a statement to
/// lay out, a comment after one, a block.
const MESSY: &str = "// head\nrobot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nprint( 1+2 )  // after\nif 1 > 0 {\n  print(2)\n}\n";

#[test]
fn fmt_takes_a_byte_order_mark_and_any_line_end_and_keeps_them() {
    let tidy = assert_formats(MESSY, "LF");
    assert_ne!(tidy, MESSY);
    for (eol, bom) in [
        ("\r\n", ""),
        ("\r", ""),
        ("\n", "\u{feff}"),
        ("\r", "\u{feff}"),
        ("\r\n", "\u{feff}"),
    ] {
        let what = format!("{eol:?} {bom:?}");
        let text = format!("{bom}{}", MESSY.replace('\n', eol));
        let once = format_source(&text).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(once, format!("{bom}{}", tidy.replace('\n', eol)), "{what}");
        assert_eq!(
            format_source(&once).unwrap(),
            once,
            "{what}: not idempotent"
        );
    }
    // Mixed line ends: the first one, on every line.
    let mixed = "let a = 1\r\nlet  b = 2\nlet c = 3\r";
    assert_eq!(
        format_source(mixed).unwrap(),
        "let a = 1\r\nlet b = 2\r\nlet c = 3\r\n"
    );
}

#[test]
fn a_file_fmt_formats_with_a_mark_or_lone_crs_checks_and_runs_as_before() {
    let dir = std::env::temp_dir().join(format!("fprog-fmt-ends-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in [
        ("bom.fprog", format!("\u{feff}{MESSY}")),
        ("cr.fprog", MESSY.replace('\n', "\r")),
        ("crlf.fprog", MESSY.replace('\n', "\r\n")),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, &text).unwrap();
        let file = path.to_str().unwrap();
        let before = fprog(&["run", file]);
        assert_eq!(before.status.code(), Some(0), "{name}");
        let out = fprog(&["fmt", file]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{name}: {stderr}");
        let formatted = std::fs::read_to_string(&path).unwrap();
        assert_ne!(formatted, text, "{name}: nothing formatted");
        assert_eq!(
            formatted.starts_with('\u{feff}'),
            text.starts_with('\u{feff}'),
            "{name}"
        );
        assert_eq!(formatted.contains('\r'), text.contains('\r'), "{name}");
        assert_eq!(fprog(&["check", file]).status.code(), Some(0), "{name}");
        let after = fprog(&["run", file]);
        assert_eq!(after.status.code(), Some(0), "{name}");
        assert_eq!(after.stdout, before.stdout, "{name}: runs differently");
        assert_eq!(
            fprog(&["fmt", "--check", file]).status.code(),
            Some(0),
            "{name}"
        );
    }
    // A syntax error is shown at its line in a file of lone CRs.
    let broken = dir.join("broken.fprog");
    std::fs::write(&broken, "let a = 1\rlet b = (1\r").unwrap();
    let out = fprog(&["fmt", broken.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("broken.fprog:2:"), "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}
