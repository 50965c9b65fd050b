//! A real trace damaged at many places (seeded: a few hundred corruptions of
//! 1-5 bytes, and cuts): the library's reader and `fprog trace`, `trace
//! diff` and `plot` end with a clear message or a partial read, never a
//! panic (exit 101), an abort (134) or a hang. Before the chunk reader of
//! src/trace/chunk.rs, about one corruption in four crashed every reader.

use crate::common::SplitMix64;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use fprog::trace;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-trace-damage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// A run of 1.5 s with every channel, several chunks of lz4.
const PROGRAM: &str = "\
robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)
world { spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }
task press in base { z: force(2 N, stiffness: 2260 N/m, a_max: 1 m/s^2) }
with press { wait 1.5 s }
";

/// The trace of [`PROGRAM`], recorded by the binary (as `TAG.mcap`).
fn recorded(tag: &str) -> (PathBuf, Vec<u8>) {
    let program = temp(&format!("{tag}.fprog"));
    std::fs::write(&program, PROGRAM).expect("program");
    let path = temp(&format!("{tag}.mcap"));
    let out = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .arg("run")
        .arg(&program)
        .arg("--trace")
        .arg(&path)
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&path).expect("trace");
    (path, bytes)
}

/// `bytes` with 1-5 bytes from `at` on overwritten (at least one changed).
fn corrupt(bytes: &[u8], rng: &mut SplitMix64) -> (usize, Vec<u8>) {
    let n = 1 + rng.below(5);
    let at = rng.below(bytes.len() - n);
    let mut copy = bytes.to_vec();
    for b in &mut copy[at..at + n] {
        *b ^= 1 + rng.below(255) as u8;
    }
    (at, copy)
}

/// Runs `fprog ARGS` with a time bound: its exit code and what it wrote
/// (standard output, then standard error).
fn bounded(args: &[&std::ffi::OsStr], tag: &str) -> (Option<i32>, String, String) {
    let (out, err) = (temp(&format!("{tag}.out")), temp(&format!("{tag}.err")));
    let mut child = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).expect("stdout file"))
        .stderr(std::fs::File::create(&err).expect("stderr file"))
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > Duration::from_secs(30) {
            child.kill().expect("kill");
            panic!("fprog {args:?} still running after 30 s");
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let text = |path| std::fs::read_to_string(path).unwrap_or_default();
    (status.code(), text(out), text(err))
}

/// Every command on the damaged file `bad` (and `good` to compare with):
/// each ends by itself, with a message when it fails.
fn commands_end_cleanly(bad: &Path, good: &Path, what: &str, tag: &str) {
    let svg = temp(&format!("{tag}.svg"));
    let runs: [Vec<&std::ffi::OsStr>; 4] = [
        vec!["trace".as_ref(), bad.as_os_str()],
        vec![
            "trace".as_ref(),
            bad.as_os_str(),
            "--csv".as_ref(),
            "/fprog/axes".as_ref(),
        ],
        vec![
            "trace".as_ref(),
            "diff".as_ref(),
            bad.as_os_str(),
            good.as_os_str(),
        ],
        vec![
            "plot".as_ref(),
            bad.as_os_str(),
            "-o".as_ref(),
            svg.as_os_str(),
        ],
    ];
    for args in runs {
        let (code, stdout, stderr) = bounded(&args, tag);
        let code = code.unwrap_or_else(|| panic!("{what}: {args:?} killed by a signal: {stderr}"));
        assert!(
            !matches!(code, 101 | 134) && !stderr.contains("panicked"),
            "{what}: {args:?} crashed (exit {code}): {stderr}"
        );
        // `trace diff` says on standard output how two traces differ (exit 1).
        assert!(
            code == 0 || !stderr.trim().is_empty() || !stdout.trim().is_empty(),
            "{what}: {args:?} failed (exit {code}) without a word"
        );
    }
}

/// The library's reader on `bytes`: a partial read (damage reported, or
/// the damage was where no record is), or an error that says why.
fn read_ends_cleanly(bytes: &[u8], whole: &trace::Trace, what: &str, tag: &str) -> Outcome {
    let path = temp(&format!("{tag}-read.mcap"));
    std::fs::write(&path, bytes).expect("write");
    match trace::read(&path) {
        Ok(back) if back.truncated.is_some() => Outcome::Partial,
        Ok(back) => {
            // No damage seen: the damage was in bytes that carry no record
            // (an index, the summary), or it changed no value kept.
            assert_eq!(
                back.axes.len(),
                whole.axes.len(),
                "{what}: records lost unreported"
            );
            Outcome::Whole
        }
        Err(e) => {
            assert!(
                !e.to_string().trim().is_empty(),
                "{what}: an error without words"
            );
            Outcome::Refused
        }
    }
}

#[derive(PartialEq, Debug)]
enum Outcome {
    Whole,
    Partial,
    Refused,
}

#[test]
fn a_trace_damaged_anywhere_is_read_as_far_as_it_is_good() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let tag = "anywhere";
    let (good, bytes) = recorded(tag);
    let whole = trace::read(&good).expect("the undamaged trace");
    assert_eq!(whole.truncated, None);
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary");
    assert!(
        summary.chunk_indexes.len() >= 3,
        "{} chunks",
        summary.chunk_indexes.len()
    );
    let bad = temp(&format!("{tag}-damaged.mcap"));
    let mut rng = SplitMix64(0x7261_6365);
    let mut outcomes = Vec::new();
    for k in 0..300 {
        // Half of the corruptions inside a chunk, where the crashes were.
        let (at, copy) = if k % 2 == 0 {
            let c = &summary.chunk_indexes[rng.below(summary.chunk_indexes.len())];
            let (start, len) = (c.chunk_start_offset as usize, c.chunk_length as usize);
            let mut inside = corrupt(&bytes[start..start + len], &mut rng);
            let mut copy = bytes.clone();
            copy[start..start + len].copy_from_slice(&inside.1);
            inside.0 += start;
            (inside.0, copy)
        } else {
            corrupt(&bytes, &mut rng)
        };
        let what = format!("corruption {k} at byte {at}");
        let outcome = read_ends_cleanly(&copy, &whole, &what, tag);
        if k % 3 == 0 {
            std::fs::write(&bad, &copy).expect("write");
            commands_end_cleanly(&bad, &good, &what, tag);
        }
        outcomes.push(outcome);
    }
    let partial = outcomes.iter().filter(|o| **o == Outcome::Partial).count();
    // Most damage is inside chunks, and is found and reported.
    assert!(
        partial > 150,
        "{partial} of 300 reads reported damage: {outcomes:?}"
    );
}

#[test]
fn a_damaged_chunk_header_or_length_is_no_crash() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let tag = "header";
    let (good, bytes) = recorded(tag);
    let whole = trace::read(&good).expect("the undamaged trace");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary");
    let bad = temp(&format!("{tag}-damaged.mcap"));
    // Every byte of the first chunk's record header and chunk header (its
    // lengths, sizes, CRC, compression name) set to extremes.
    let start = summary.chunk_indexes[0].chunk_start_offset as usize;
    for at in start..start + 1 + 8 + 8 + 8 + 8 + 4 + 4 + 3 + 8 + 9 {
        for value in [0x00, 0x7f, 0xff] {
            let mut copy = bytes.clone();
            if copy[at] == value {
                continue;
            }
            copy[at] = value;
            let what = format!("byte {at} of the first chunk set to {value:#x}");
            read_ends_cleanly(&copy, &whole, &what, tag);
            if value == 0xff {
                std::fs::write(&bad, &copy).expect("write");
                commands_end_cleanly(&bad, &good, &what, tag);
            }
        }
    }
}

#[test]
fn a_cut_trace_is_read_up_to_the_cut() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let tag = "cut";
    let (good, bytes) = recorded(tag);
    let whole = trace::read(&good).expect("the undamaged trace");
    let bad = temp(&format!("{tag}-damaged.mcap"));
    let mut rng = SplitMix64(0x0063_7574);
    for k in 0..60 {
        let len = rng.below(bytes.len());
        let what = format!("cut {k} at {len} of {} bytes", bytes.len());
        let outcome = read_ends_cleanly(&bytes[..len], &whole, &what, tag);
        assert_ne!(outcome, Outcome::Whole, "{what}: the cut went unreported");
        if k % 4 == 0 {
            std::fs::write(&bad, &bytes[..len]).expect("write");
            commands_end_cleanly(&bad, &good, &what, tag);
        }
    }
}

#[test]
fn damage_no_crc_covers_is_reported_not_silent() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let tag = "silent";
    let (good, bytes) = recorded(tag);
    let whole_axes = trace::read(&good).expect("the undamaged trace").axes.len();
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary");
    let path = temp(&format!("{tag}-damaged.mcap"));
    let read = |copy: &[u8]| {
        std::fs::write(&path, copy).expect("write");
        trace::read(&path).expect("still a trace")
    };
    // A chunk's opcode: the record is skipped as an unknown one, and said to be.
    let mut copy = bytes.clone();
    copy[summary.chunk_indexes[1].chunk_start_offset as usize] = 0x00;
    let back = read(&copy);
    let why = back.truncated.expect("reported");
    assert!(why.contains("unknown opcode 0x00"), "{why}");
    // The name of a channel, in the data section before the chunks (no CRC
    // covers it): its messages are on no channel of fprog's, and the
    // summary's counts say they are missing.
    let at = bytes
        .windows(b"/fprog/axes".len())
        .position(|w| w == b"/fprog/axes")
        .expect("the channel's name");
    let mut copy = bytes.clone();
    copy[at + 7] = b'b';
    let back = read(&copy);
    assert!(back.axes.is_empty());
    let why = back.truncated.expect("reported");
    assert!(why.contains("that the summary counts are missing"), "{why}");
    assert!(
        why.contains(&format!("{} of /fprog/axes", whole_axes)),
        "{why}"
    );
}

/// `trace FILE --csv CHANNEL` of a trace cut short exports what is left
/// (exit 0) and says on standard error that it is cut short; it said
/// nothing, and the CSV passed for the whole run.
#[test]
fn a_csv_of_a_cut_trace_says_it_is_cut_short() {
    let whole = temp("csv-whole.mcap");
    let cut = temp("csv-cut.mcap");
    let run = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .arg("run")
        .arg(crate::common::source("programs/fig08_second_order.fprog"))
        .arg("--trace")
        .arg(&whole)
        .output()
        .unwrap();
    assert!(run.status.success(), "{run:?}");
    let bytes = std::fs::read(&whole).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .arg("trace")
        .arg(&cut)
        .args(["--csv", "/fprog/axes"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(String::from_utf8_lossy(&out.stdout).lines().count() > 10);
    assert!(
        stderr.starts_with("warning: ") && stderr.contains("is cut short"),
        "{stderr}"
    );
}
