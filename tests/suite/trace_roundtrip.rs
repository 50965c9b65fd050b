//! Recording and reading back traces: exact round trip, files cut or killed
//! midway, the full-queue error, NaN refused, drop without finish.

use std::path::PathBuf;
use std::sync::mpsc::sync_channel;

use fprog::trace::{self, golden, synthetic, Recorder, RecorderOptions, Trace, TraceError};

use crate::common;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-trace-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// Records `cycles` synthetic cycles through the public per-cycle API.
fn record(recorder: &mut Recorder, cycles: u64) {
    let events = synthetic::events(cycles);
    let mut next_event = 0;
    for k in 0..cycles {
        let a = synthetic::axes_at(k);
        while next_event < events.len() && events[next_event].t <= a.t {
            let e = &events[next_event];
            recorder.event(e.t, e.line, &e.text).expect("event");
            next_event += 1;
        }
        recorder.axes(&a).expect("axes");
        recorder.joints(&synthetic::joints_at(k)).expect("joints");
        recorder.wrench(&synthetic::wrench_at(k)).expect("wrench");
    }
}

fn waiting(chunk_size: u64) -> RecorderOptions {
    RecorderOptions {
        on_full: trace::OnFull::Wait,
        chunk_size,
        ..RecorderOptions::default()
    }
}

#[test]
fn three_seconds_read_back_exactly() {
    let cycles = 1500;
    let path = temp("roundtrip.mcap");
    let mut recorder =
        Recorder::create_with(&path, &synthetic::metadata(), waiting(256 * 1024)).expect("create");
    record(&mut recorder, cycles);
    let stats = recorder
        .finish(&synthetic::final_state(cycles))
        .expect("finish");
    assert_eq!(
        (stats.axes, stats.joints, stats.wrench),
        (cycles, cycles, cycles)
    );
    assert_eq!(stats.events, 3);
    assert!(stats.chunks > 1, "{} chunks", stats.chunks);
    let back = trace::read(&path).expect("read");
    assert_eq!(back.truncated, None);
    let expected = synthetic::trace(cycles);
    assert_eq!(back.metadata, expected.metadata);
    assert_eq!(back.events, expected.events);
    assert_eq!(back.axes, expected.axes);
    assert_eq!(back.joints, expected.joints);
    assert_eq!(back.wrench, expected.wrench);
    // Bit-exact, not only ==: -0.0 and 0.0 would compare equal.
    for (a, b) in back.axes.iter().zip(&expected.axes) {
        assert_eq!(a.p_act.map(f64::to_bits), b.p_act.map(f64::to_bits));
    }
}

/// The summary section and its indexes, as the `mcap` crate's indexed
/// reader uses them (Foxglove seeks the same way): statistics, the chunk
/// indexes with each chunk's messages, and every metadata index pointing at
/// its record; for zstd, lz4 and uncompressed chunks.
#[test]
fn summary_and_indexes_agree_with_the_data() {
    let cycles = 1500;
    for compression in [
        trace::Compression::Zstd(-3),
        trace::Compression::Lz4(0),
        trace::Compression::Lz4(-4),
        trace::Compression::None,
    ] {
        let path = temp(&format!("indexed-{compression:?}.mcap"));
        let options = RecorderOptions {
            compression,
            ..waiting(64 * 1024)
        };
        let mut recorder =
            Recorder::create_with(&path, &synthetic::metadata(), options).expect("create");
        record(&mut recorder, cycles);
        let stats = recorder
            .finish(&synthetic::final_state(cycles))
            .expect("finish");
        let bytes = std::fs::read(&path).expect("read file");
        assert_eq!(stats.bytes, bytes.len() as u64);
        let summary = mcap::Summary::read(&bytes)
            .expect("summary")
            .expect("a summary section");
        let st = summary.stats.as_ref().expect("statistics");
        assert_eq!(st.message_count, 3 * cycles + 3, "{compression:?}");
        assert_eq!(st.chunk_count as usize, summary.chunk_indexes.len());
        assert_eq!(st.chunk_count, stats.chunks);
        assert!(stats.chunks > 3, "{} chunks", stats.chunks);
        assert_eq!(summary.channels.len(), 4);
        assert_eq!(summary.schemas.len(), 4);
        let mut through_index = 0;
        let mut last_end = 0;
        for index in &summary.chunk_indexes {
            assert!(index.message_start_time >= last_end, "chunks in time order");
            last_end = index.message_end_time;
            for message in summary.stream_chunk(&bytes, index).expect("chunk") {
                let m = message.expect("message");
                assert!(m.log_time >= index.message_start_time);
                assert!(m.log_time <= index.message_end_time);
                through_index += 1;
            }
        }
        assert_eq!(through_index, st.message_count);
        let read = trace::read(&path).expect("fprog's reader reads it");
        assert_eq!(read.axes.len() as u64, cycles, "{compression:?}");
        let names: Vec<&str> = summary
            .metadata_indexes
            .iter()
            .map(|m| m.name.as_str())
            .collect();
        assert_eq!(
            names,
            [
                "fprog.program",
                "fprog.parameters",
                "fprog.run",
                "fprog.final"
            ]
        );
        for index in &summary.metadata_indexes {
            let start = index.offset as usize;
            let record = &bytes[start..start + index.length as usize];
            assert_eq!(record[0], mcap::records::op::METADATA);
        }
    }
}

#[test]
fn write_trace_then_read_is_identity() {
    let expected = synthetic::trace(700);
    let path = temp("write_trace.mcap");
    trace::write_trace(&expected, &path, RecorderOptions::default()).expect("write");
    assert_eq!(trace::read(&path).expect("read"), expected);
}

fn is_prefix<T: PartialEq + std::fmt::Debug>(part: &[T], whole: &[T], what: &str) {
    assert!(
        part.len() <= whole.len(),
        "{what}: more records than written"
    );
    assert_eq!(
        part,
        &whole[..part.len()],
        "{what}: not a prefix of what was written"
    );
}

fn assert_prefix_of(part: &Trace, whole: &Trace) {
    is_prefix(&part.axes, &whole.axes, "axes");
    is_prefix(&part.joints, &whole.joints, "joints");
    is_prefix(&part.wrench, &whole.wrench, "wrench");
    is_prefix(&part.events, &whole.events, "events");
}

fn total(t: &Trace) -> usize {
    t.axes.len() + t.joints.len() + t.wrench.len() + t.events.len()
}

#[test]
fn a_file_cut_anywhere_keeps_every_completed_chunk() {
    let cycles = 2000;
    let whole = synthetic::trace(cycles);
    let path = temp("cut-source.mcap");
    trace::write_trace(&whole, &path, waiting(16 * 1024)).expect("write");
    let bytes = std::fs::read(&path).expect("bytes");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("has summary");
    let chunk_ends: Vec<usize> = summary
        .chunk_indexes
        .iter()
        .map(|c| (c.chunk_start_offset + c.chunk_length) as usize)
        .collect();
    assert!(chunk_ends.len() >= 10, "{} chunks", chunk_ends.len());
    let cut_path = temp("cut.mcap");
    let mut previous = 0;
    let mut growing = 0;
    for (k, end) in chunk_ends.iter().enumerate() {
        // Cut exactly after chunk k (its message index records are lost) ...
        std::fs::write(&cut_path, &bytes[..*end]).expect("write cut");
        let at_end = trace::read(&cut_path).expect("read cut at chunk end");
        assert!(
            at_end.truncated.is_some(),
            "cut after chunk {k} not reported"
        );
        assert_prefix_of(&at_end, &whole);
        assert!(total(&at_end) >= previous, "chunk {k} lost records");
        growing += usize::from(total(&at_end) > previous);
        previous = total(&at_end);
        // ... and in the middle of the next one, which then contributes nothing.
        if let Some(next_end) = chunk_ends.get(k + 1) {
            let middle = end + (next_end - end) / 2 + 7;
            std::fs::write(&cut_path, &bytes[..middle]).expect("write cut");
            let inside = trace::read(&cut_path).expect("read cut inside a chunk");
            assert!(inside.truncated.is_some());
            assert_eq!(total(&inside), total(&at_end), "cut inside chunk {}", k + 1);
        }
    }
    // Schemas and channels precede the chunks: every chunk adds messages.
    assert_eq!(growing, chunk_ends.len());
    assert_eq!(previous, total(&whole));
}

/// The child half of `a_killed_writer_keeps_completed_chunks`: does nothing
/// unless that test started this binary with FPROG_TRACE_CHILD set.
#[test]
fn child_process_writer() {
    let Some(path) = std::env::var_os("FPROG_TRACE_CHILD") else {
        return;
    };
    let options = RecorderOptions {
        queue_capacity: 64,
        ..waiting(16 * 1024)
    };
    let mut recorder =
        Recorder::create_with(path.as_ref(), &synthetic::metadata(), options).expect("create");
    record(&mut recorder, 20_000);
    // Killed with the writer thread busy: no finish, no drop, no unwinding.
    std::process::abort();
}

#[test]
fn a_killed_writer_keeps_completed_chunks() {
    let path = temp("killed.mcap");
    let status = std::process::Command::new(std::env::current_exe().expect("test binary"))
        .args([
            "--exact",
            concat!(module_path!(), "::child_process_writer")
                .split_once("::")
                .expect("inside the suite")
                .1,
            "--test-threads=1",
        ])
        .env("FPROG_TRACE_CHILD", &path)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .expect("run child");
    assert!(!status.success(), "the child should have aborted");
    let part = trace::read(&path).expect("read killed trace");
    assert!(
        part.truncated.is_some(),
        "a killed writer's file must say it is truncated"
    );
    let whole = synthetic::trace(20_000);
    assert_prefix_of(&part, &whole);
    assert_eq!(part.metadata.get("fprog.final"), None);
    assert_eq!(part.metadata["fprog.run"]["seed"], "42");
    // 64 messages at most were queued when the last push returned; all but
    // the last unfinished chunk (16 KiB, about 20 cycles) must be there.
    assert!(
        part.axes.len() > 19_000,
        "only {} axes records survived",
        part.axes.len()
    );
}

#[test]
fn a_full_queue_is_an_error_not_a_drop() {
    let path = temp("full.mcap");
    let (open_gate, gate) = sync_channel(1);
    let options = RecorderOptions {
        queue_capacity: 4,
        start_gate: Some(gate),
        ..RecorderOptions::default()
    };
    let mut recorder =
        Recorder::create_with(&path, &synthetic::metadata(), options).expect("create");
    for k in 0..4 {
        recorder
            .axes(&synthetic::axes_at(k))
            .expect("room in the queue");
    }
    let err = recorder
        .axes(&synthetic::axes_at(4))
        .expect_err("queue is full");
    assert!(
        matches!(err, TraceError::QueueFull { channel: "/fprog/axes", capacity: 4, t } if t == 0.008),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains("fell behind") && text.contains("t = 0.008"),
        "{text}"
    );
    open_gate.send(()).expect("open gate");
    let stats = recorder.finish(&synthetic::final_state(4)).expect("finish");
    assert_eq!(stats.axes, 4);
    assert_eq!(trace::read(&path).expect("read").axes.len(), 4);
}

#[test]
fn nan_and_infinity_are_refused_before_the_queue() {
    let path = temp("nan.mcap");
    let mut recorder = Recorder::create(&path, &synthetic::metadata()).expect("create");
    let mut a = synthetic::axes_at(10);
    a.p_act[2] = f64::NAN;
    let err = recorder.axes(&a).expect_err("NaN");
    assert!(
        matches!(err, TraceError::NotFinite { channel: "/fprog/axes", field: "p_act.z", t } if t == 0.02),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("/fprog/axes p_act.z at t = 0.02 s"),
        "{err}"
    );
    let mut j = synthetic::joints_at(3);
    j.q_act[5] = f64::INFINITY;
    let err = recorder.joints(&j).expect_err("infinity");
    assert!(
        matches!(
            err,
            TraceError::NotFinite {
                field: "q_act.6",
                ..
            }
        ),
        "{err:?}"
    );
    let mut w = synthetic::wrench_at(3);
    w.t = f64::NAN;
    assert!(matches!(
        recorder.wrench(&w),
        Err(TraceError::NotFinite { field: "t", .. })
    ));
    assert!(recorder.event(f64::NEG_INFINITY, 1, "x").is_err());
    recorder
        .axes(&synthetic::axes_at(11))
        .expect("a finite record still goes");
    recorder
        .finish(&synthetic::final_state(12))
        .expect("finish");
    let back = trace::read(&path).expect("read");
    assert_eq!(back.axes, vec![synthetic::axes_at(11)]);
    assert!(back.joints.is_empty() && back.wrench.is_empty() && back.events.is_empty());
}

#[test]
fn dropping_without_finish_leaves_a_complete_aborted_file() {
    let path = temp("dropped.mcap");
    let result = std::panic::catch_unwind(|| {
        let mut recorder = Recorder::create_with(&path, &synthetic::metadata(), waiting(16 * 1024))
            .expect("create");
        record(&mut recorder, 300);
        panic!("a runtime error unwinds through the run");
    });
    assert!(result.is_err());
    let back = trace::read(&path).expect("read");
    assert_eq!(back.truncated, None, "drop must finish the file");
    assert_eq!(back.axes, synthetic::trace(300).axes);
    assert_eq!(back.meta("fprog.final", "outcome"), Some("aborted"));
}

#[test]
fn not_a_trace_is_a_clear_error() {
    let path = temp("garbage.mcap");
    std::fs::write(&path, b"hello, not mcap").expect("write");
    let err = trace::read(&path).expect_err("garbage");
    assert!(err.to_string().contains("is not an fprog trace"), "{err}");
    let missing = trace::read(&temp("missing.mcap")).expect_err("missing");
    assert!(matches!(missing, TraceError::Io { .. }), "{missing:?}");
}

#[test]
fn extreme_values_and_odd_text_read_back_exactly() {
    use fprog::control::ModeKind;
    use fprog::trace::{AxesRecord, EventRecord};
    let mut trace = synthetic::trace(3);
    let odd = [
        -0.0,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -f64::MAX,
        0.1 + 0.2,
        1e21,
        -123456789.000001,
    ];
    let mut a = AxesRecord {
        t: 1e-9,
        ..AxesRecord::default()
    };
    for (k, v) in odd.iter().enumerate() {
        a.p_act[k % 6] = *v;
        a.f_des[(k + 1) % 6] = -*v;
    }
    a.mode = [
        ModeKind::Position,
        ModeKind::Velocity,
        ModeKind::Force,
        ModeKind::Impedance,
        ModeKind::Distance,
        ModeKind::Force,
    ];
    trace.axes.push(a);
    trace.events.push(EventRecord {
        t: 0.004,
        line: u32::MAX,
        text: "print \"ü\\n\tß\" \u{1F916} \u{0001}".to_owned(),
    });
    let path = temp("extreme.mcap");
    trace::write_trace(&trace, &path, RecorderOptions::default()).expect("write");
    let back = trace::read(&path).expect("read");
    assert_eq!(back, trace);
    let last = back.axes.last().expect("axes");
    assert_eq!(last.p_act.map(f64::to_bits), a.p_act.map(f64::to_bits));
    assert_eq!(last.f_des.map(f64::to_bits), a.f_des.map(f64::to_bits));
}

#[test]
fn an_interrupted_run_says_so() {
    let path = temp("interrupted.mcap");
    let mut recorder = Recorder::create(&path, &synthetic::metadata()).expect("create");
    recorder.axes(&synthetic::axes_at(0)).expect("axes");
    let mut state = synthetic::final_state(1);
    state.outcome = trace::Outcome::Interrupted;
    recorder.finish(&state).expect("finish");
    let back = trace::read(&path).expect("read");
    assert_eq!(back.meta("fprog.final", "outcome"), Some("interrupted"));
    assert!(trace::summary(&back).contains("final:      interrupted at t = 0.0 s"));
}

/// Traces recorded before the CDR encoding (JSON messages, `jsonschema`
/// schemas) still read: a golden trace of Fig. 8 stored that way holds the
/// same signals as the current recording of the program.
#[test]
fn json_traces_of_earlier_versions_still_read() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let old =
        trace::read(&root.join("tests/fixtures/fig08_json_v0.mcap")).expect("read json trace");
    assert!(old.truncated.is_none());
    assert_eq!(old.axes.len(), old.joints.len());
    assert!(old.axes.len() > 100, "{} axes messages", old.axes.len());
    let run = common::run_program(&root.join("programs/fig08_second_order.fprog"));
    let path = root.join("tests/fixtures/fig08_json_v0.mcap");
    golden::check_golden_with(&run, &path, &golden::Tolerance::default())
        .expect("the JSON trace holds what the program records today");
}

/// A trace written whole (golden files) is in log-time order across its
/// channels, as a live recording is: readers that merge by time see no
/// message out of order.
#[test]
fn write_trace_keeps_log_time_order() {
    let path = temp("ordered.mcap");
    let whole = synthetic::trace(600);
    trace::write_trace(&whole, &path, RecorderOptions::default()).expect("write");
    let bytes = std::fs::read(&path).expect("read");
    let mut last = 0;
    let mut n = 0;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let m = message.expect("message");
        assert!(
            m.log_time >= last,
            "{} at {} after {}",
            m.channel.topic,
            m.log_time,
            last
        );
        last = m.log_time;
        n += 1;
    }
    assert_eq!(n, total(&whole));
}

/// The records of `part` strictly inside `(t0, t1)` (s) on each channel.
fn inside(part: &Trace, t0: f64, t1: f64) -> usize {
    let within = |t: f64| t0 < t && t < t1;
    part.axes.iter().filter(|r| within(r.t)).count()
        + part.joints.iter().filter(|r| within(r.t)).count()
        + part.wrench.iter().filter(|r| within(r.t)).count()
}

#[test]
fn a_damaged_chunk_is_left_out_and_the_chunks_after_it_are_read() {
    let whole = synthetic::trace(2000);
    let path = temp("damaged-source.mcap");
    trace::write_trace(&whole, &path, waiting(16 * 1024)).expect("write");
    let bytes = std::fs::read(&path).expect("bytes");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("has summary");
    let chunk = &summary.chunk_indexes[3];
    let (t0, t1) = (
        chunk.message_start_time as f64 * 1e-9,
        chunk.message_end_time as f64 * 1e-9,
    );
    let damaged = temp("damaged.mcap");
    // Bytes well inside the chunk's compressed data: one bit of each flipped.
    for at in [0.3, 0.5, 0.9] {
        let mut copy = bytes.clone();
        let offset = chunk.chunk_start_offset as usize + (chunk.chunk_length as f64 * at) as usize;
        copy[offset] ^= 0x10;
        std::fs::write(&damaged, &copy).expect("write damaged");
        let back = trace::read(&damaged).expect("a damaged chunk still reads");
        let why = back.truncated.as_deref().expect("damage reported");
        assert!(why.contains("damaged and left out"), "{why}");
        assert!(inside(&whole, t0, t1) > 20);
        assert_eq!(
            inside(&back, t0, t1),
            0,
            "records of the damaged chunk kept"
        );
        // Everything outside the chunk's span is there, unchanged (a record
        // at either end time may sit in the neighbouring chunk).
        let outside = |r: &&fprog::trace::AxesRecord| r.t < t0 || r.t > t1;
        let expected: Vec<_> = whole.axes.iter().filter(outside).collect();
        let kept: Vec<_> = back.axes.iter().filter(outside).collect();
        assert_eq!(kept, expected, "flip at {at} of the chunk");
        assert_eq!(back.meta("fprog.final", "outcome"), Some("ok"));
    }
}

#[test]
fn a_cut_summary_is_reported_and_the_data_kept() {
    let whole = synthetic::trace(300);
    let path = temp("summary-source.mcap");
    trace::write_trace(&whole, &path, waiting(16 * 1024)).expect("write");
    let bytes = std::fs::read(&path).expect("bytes");
    let cut = temp("summary-cut.mcap");
    for lost in [1, 8, 9, 40] {
        std::fs::write(&cut, &bytes[..bytes.len() - lost]).expect("write cut");
        let back = trace::read(&cut).expect("read");
        let why = back.truncated.as_deref().expect("cut reported");
        assert!(why.contains("summary"), "{lost} bytes lost: {why}");
        assert_eq!(back.axes, whole.axes);
        assert_eq!(back.events, whole.events);
    }
}

/// Writes an MCAP with the fprog axes channel holding `records`, encoded
/// as fprog encodes them but without the recorder's checks (as another
/// tool might).
fn unchecked_axes_file(name: &str, records: &[fprog::trace::AxesRecord]) -> PathBuf {
    use fprog::trace::{channels, writer};
    let path = temp(name);
    let file = std::fs::File::create(&path).expect("create");
    let mut w =
        writer::ChunkedWriter::new(file, "", "test", writer::Compression::None).expect("writer");
    let (schema_name, schema) = &channels::schemas()[0];
    let schema = w
        .add_schema(schema_name, channels::SCHEMA_ENCODING, schema.as_bytes())
        .expect("schema");
    let channel = w
        .add_channel(schema, channels::AXES, channels::MESSAGE_ENCODING)
        .expect("channel");
    let mut buffer = Vec::new();
    for (k, r) in records.iter().enumerate() {
        channels::encode_axes(r, &mut buffer);
        w.message(channel, k as u32, k as u64, &buffer);
    }
    w.finish().expect("finish");
    path
}

#[test]
fn nan_in_a_foreign_file_is_refused() {
    let mut records: Vec<_> = (0..10).map(synthetic::axes_at).collect();
    let good = unchecked_axes_file("foreign-good.mcap", &records);
    assert_eq!(trace::read(&good).expect("good").axes, records);
    records[4].p_des[2] = f64::NAN;
    let err =
        trace::read(&unchecked_axes_file("foreign-nan.mcap", &records)).expect_err("NaN refused");
    let text = err.to_string();
    assert!(
        text.contains("/fprog/axes (#4)") && text.contains("p_des.z"),
        "{text}"
    );
}

#[test]
fn a_file_cut_before_its_channels_says_so() {
    let path = temp("early-source.mcap");
    trace::write_trace(&synthetic::trace(10), &path, waiting(16 * 1024)).expect("write");
    let bytes = std::fs::read(&path).expect("bytes");
    let cut = temp("early-cut.mcap");
    std::fs::write(&cut, &bytes[..40]).expect("write cut");
    let err = trace::read(&cut).expect_err("no channels yet");
    let text = err.to_string();
    assert!(
        text.contains("none of the /fprog channels") && text.contains("damaged or incomplete"),
        "{text}"
    );
    std::fs::write(&cut, b"").expect("write empty");
    let err = trace::read(&cut).expect_err("empty");
    assert!(err.to_string().contains("the file is empty"), "{err}");
}
