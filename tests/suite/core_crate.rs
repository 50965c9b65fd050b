//! The controller core and the kinematics are the workspace crate
//! `crates/fprog-core`, `#![no_std]` without `alloc`: the compiler holds them
//! to no I/O, no clock and no heap (CI builds the crate without features,
//! `cargo build -p fprog-core`). This test reads the crate's source for what
//! the compiler would let through with the feature `std` on: `std` named
//! outside the one module of elementary functions (`math.rs`, where the
//! feature picks std's functions over the `libm` crate's), `alloc`, or a
//! `std` turned on by default.

use std::path::{Path, PathBuf};

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("crates/fprog-core")
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// A line without its comment (`//`, `//!`, `///`).
fn code(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}

/// What `text`, the source of the crate's file `name` (relative to `src/`),
/// does against the rules, one message per breach.
fn breaches(name: &str, text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = code(line);
        let at = format!("{name}:{}", n + 1);
        let words: Vec<&str> = code
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .collect();
        if words.contains(&"alloc") {
            found.push(format!("{at}: names `alloc`: {line}"));
        }
        if name != "math.rs" && words.contains(&"std") {
            found.push(format!("{at}: names `std` outside math.rs: {line}"));
        }
        if words.contains(&"no_std") && !(name == "lib.rs" && code.trim() == "#![no_std]") {
            found.push(format!("{at}: a `no_std` other than lib.rs's: {line}"));
        }
    }
    if name == "lib.rs" {
        let first = text
            .lines()
            .map(code)
            .map(str::trim)
            .find(|l| !l.is_empty());
        if first != Some("#![no_std]") {
            found.push(format!(
                "lib.rs: the first line of code is {first:?}, not `#![no_std]`"
            ));
        }
    }
    found
}

#[test]
fn the_core_is_no_std_without_alloc_and_names_std_only_in_math() {
    let src = crate_dir().join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let names: Vec<String> = files
        .iter()
        .map(|f| {
            f.strip_prefix(&src)
                .expect("under src")
                .display()
                .to_string()
        })
        .collect();
    for module in ["lib.rs", "math.rs", "control.rs", "robot.rs"] {
        assert!(
            names.iter().any(|n| n == module),
            "no {module} in {names:?}"
        );
    }
    let mut found = Vec::new();
    for (file, name) in files.iter().zip(&names) {
        let text = std::fs::read_to_string(file).expect("readable");
        found.extend(breaches(name, &text));
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
    // the interpreter's crate holds no second copy of the core
    let main_src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src");
    for gone in ["control.rs", "control", "robot.rs", "robot"] {
        assert!(!main_src.join(gone).exists(), "src/{gone} is back");
    }
}

#[test]
fn the_core_has_no_default_features_and_fprog_takes_std() {
    let manifest = std::fs::read_to_string(crate_dir().join("Cargo.toml")).expect("Cargo.toml");
    let lines: Vec<&str> = manifest.lines().map(code).map(str::trim).collect();
    assert!(
        !lines.iter().any(|l| l.starts_with("default")),
        "the core has default features:\n{manifest}"
    );
    let nalgebra = lines
        .iter()
        .find(|l| l.starts_with("nalgebra"))
        .expect("nalgebra");
    assert!(
        nalgebra.contains("default-features = false"),
        "nalgebra with its std: {nalgebra}"
    );
    // the interpreter takes std's elementary functions, which the traces were recorded with
    let top = std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml"))
        .expect("Cargo.toml");
    let core_dep = top
        .lines()
        .find(|l| l.starts_with("fprog-core"))
        .expect("fprog depends on fprog-core");
    assert!(core_dep.contains("features = [\"std\"]"), "{core_dep}");
}

#[test]
fn the_check_catches_what_it_looks_for() {
    let clean = "//! Docs that say `std` and `alloc` freely.\n\n#![no_std]\n\npub mod control;\n";
    assert_eq!(breaches("lib.rs", clean), Vec::<String>::new());
    let late = "//! Docs.\npub mod control;\n#![no_std]\n";
    assert_eq!(
        breaches("lib.rs", late).len(),
        1,
        "{:?}",
        breaches("lib.rs", late)
    );
    assert_eq!(breaches("lib.rs", "pub mod control;\n").len(), 1);
    assert_eq!(breaches("control/axis.rs", "use std::fmt;\n").len(), 1);
    assert_eq!(
        breaches(
            "robot/manutec/ik.rs",
            "        let r = x.atan2(y); extern crate std;\n"
        )
        .len(),
        1
    );
    assert_eq!(
        breaches("control/task.rs", "extern crate alloc;\n").len(),
        1
    );
    assert_eq!(breaches("math.rs", "use alloc::vec::Vec;\n").len(), 1);
    assert_eq!(breaches("control.rs", "#![no_std]\n").len(), 1);
    // math.rs may name std, and a comment anywhere may
    assert_eq!(
        breaches("math.rs", "extern crate std;\n"),
        Vec::<String>::new()
    );
    assert_eq!(
        breaches("control/axis.rs", "let x = 1; // as std::f64 would\n"),
        Vec::<String>::new()
    );
    // a word that only contains `std` is no breach
    assert_eq!(
        breaches("control/axis.rs", "let stddev = no_stdlib;\n"),
        Vec::<String>::new()
    );
}
