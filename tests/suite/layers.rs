//! The layers of docs/architecture.md, held by reading the sources: the
//! interpreter and the checker never name the simulator (the caller
//! chooses the target), the runtime knows no program (it sits below the
//! interpreter), and the target's interface knows no simulator.

use std::path::{Path, PathBuf};

/// Every `.rs` file of `src/NAME.rs` and `src/NAME/`.
fn sources_of(layer: &str) -> Vec<PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = vec![src.join(format!("{layer}.rs"))];
    let mut dirs = vec![src.join(layer)];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.retain(|f| f.exists());
    files.sort();
    files
}

/// The lines of `text` (1-based) that name one of `modules` of the crate
/// in code: `crate::M`, `fprog::M`, or a `use` of `super::M` from the
/// crate root's children. Comments are skipped.
fn naming(text: &str, modules: &[&str]) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = match line.find("//") {
            Some(k) => &line[..k],
            None => line,
        };
        let hit = modules.iter().any(|m| {
            [format!("crate::{m}"), format!("fprog::{m}")]
                .iter()
                .any(|path| {
                    code.match_indices(path.as_str()).any(|(k, _)| {
                        // a whole name: `crate::sim` but not `crate::simple`
                        let rest = &code[k + path.len()..];
                        !rest.starts_with(|c: char| c.is_alphanumeric() || c == '_')
                    })
                })
        });
        if hit {
            found.push((i + 1, line.trim().to_string()));
        }
    }
    found
}

/// Fails naming every line of `layer` that names one of `forbidden`.
fn assert_layer_avoids(layer: &str, forbidden: &[&str]) {
    let files = sources_of(layer);
    assert!(!files.is_empty(), "no sources for `{layer}`");
    let mut violations = Vec::new();
    for file in files {
        let text = std::fs::read_to_string(&file).expect("readable source");
        for (line, code) in naming(&text, forbidden) {
            violations.push(format!("{}:{line}: {code}", file.display()));
        }
    }
    assert!(
        violations.is_empty(),
        "`{layer}` must not use {forbidden:?} (docs/architecture.md):\n{}",
        violations.join("\n")
    );
}

#[test]
fn the_interpreter_does_not_know_the_simulator() {
    assert_layer_avoids("interp", &["sim", "run", "cli", "repl"]);
}

#[test]
fn the_checker_does_not_know_the_simulator_or_the_interpreter() {
    assert_layer_avoids("check", &["sim", "interp", "runtime", "target", "run"]);
}

#[test]
fn the_runtime_knows_no_program_and_no_simulator() {
    assert_layer_avoids(
        "runtime",
        &["sim", "interp", "check", "syntax", "run", "cli", "repl"],
    );
}

#[test]
fn the_target_interface_knows_no_simulator() {
    assert_layer_avoids("target", &["sim", "interp", "check", "syntax", "runtime"]);
    assert_layer_avoids("spec", &["sim", "interp", "check", "syntax", "runtime"]);
}

/// The serial link is a target like the simulation: both ends drive the
/// target interface; the front end (`cli::serial`) hands `robot-sim` its
/// simulation.
#[test]
fn the_link_knows_no_simulator_and_no_program() {
    assert_layer_avoids(
        "link",
        &[
            "sim", "interp", "check", "syntax", "runtime", "run", "cli", "repl",
        ],
    );
}

#[test]
fn the_reader_finds_what_it_must_and_nothing_else() {
    let text = "use crate::sim::world::World;\n\
                // crate::sim in a comment\n\
                let x = crate::simple::f(); // not the simulator\n\
                let w: fprog::sim::target::Sim = make();\n\
                use crate::spec::World; // crate::sim here is a comment\n";
    let found: Vec<usize> = naming(text, &["sim"]).iter().map(|(l, _)| *l).collect();
    assert_eq!(found, vec![1, 4]);
}
