//! The trace contract as the official Python `mcap` reader sees it: runs
//! `tests/mcap_contract.py` on a synthetic trace when FPROG_PYTHON names a
//! python with the `mcap` and `mcap-ros2-support` packages (skipped with a note otherwise).

use fprog::trace::{self, synthetic, RecorderOptions};

fn python() -> Option<String> {
    match std::env::var("FPROG_PYTHON") {
        Ok(p) if !p.is_empty() => Some(p),
        _ => {
            // Written past the test harness's capture (which only takes
            // `print!`/`eprint!`), so that the note shows in `cargo test`'s
            // output although the test passes.
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "note: FPROG_PYTHON not set: the Python mcap contract check did not run \
                 (needs Python's `mcap`, `mcap-ros2-support` and `lz4`: bash .ci/run installs them, or \
                 python3 -m venv /tmp/mcapvenv && /tmp/mcapvenv/bin/pip install mcap mcap-ros2-support lz4; \
                 FPROG_PYTHON=/tmp/mcapvenv/bin/python cargo test)"
            );
            None
        }
    }
}

fn run_contract(python: &str, path: &std::path::Path) -> std::process::Output {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/mcap_contract.py");
    std::process::Command::new(python)
        .arg(script)
        .arg(path)
        .output()
        .expect("run python")
}

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-trace-python-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

#[test]
fn python_mcap_reads_a_trace_with_stock_decoding() {
    let Some(python) = python() else { return };
    let path = temp("contract.mcap");
    trace::write_trace(&synthetic::trace(1200), &path, RecorderOptions::default()).expect("write");
    let out = run_contract(&python, &path);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "contract check failed:\n{stdout}{stderr}"
    );
    assert!(stdout.contains("/fprog/axes 1200"), "{stdout}");
}

/// zstd chunks (the recorder's alternative to its lz4 default, and the
/// golden files' compression) as the official reader decompresses them.
#[test]
fn python_mcap_reads_zstd_chunks() {
    let Some(python) = python() else { return };
    let path = temp("contract-zstd.mcap");
    let options = RecorderOptions {
        compression: trace::Compression::Zstd(-3),
        ..RecorderOptions::default()
    };
    trace::write_trace(&synthetic::trace(1200), &path, options).expect("write");
    let out = run_contract(&python, &path);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "contract check failed:\n{stdout}{stderr}"
    );
    assert!(stdout.contains("/fprog/axes 1200"), "{stdout}");
}

#[test]
fn python_contract_check_can_fail() {
    let Some(python) = python() else { return };
    // A trace lacking the final-state metadata violates the contract.
    let mut partial = synthetic::trace(50);
    partial.metadata.remove("fprog.run");
    let path = temp("no-run.mcap");
    trace::write_trace(&partial, &path, RecorderOptions::default()).expect("write");
    let out = run_contract(&python, &path);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("fprog.run is missing"), "{stderr}");
}
