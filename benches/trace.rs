//! Costs of recording: the push on the calling (control) thread per cycle
//! (one AxesRecord and one JointsRecord), the CDR encoding, and the writer
//! thread's throughput end to end (encode, compress, write), per compression,
//! and the file writers alone: the `mcap` crate's against fprog's chunk writer.
//! `compression/` compares the chunk compressions on axes + joints + wrench
//! cycles and prints the file's bytes per cycle for each; `program/` records
//! whole programs with each of them too.
//!
//! Run: `cargo bench --bench trace` (the comparison of the default's choice:
//! `cargo bench --bench trace -- 'compression/|program/'`).

use std::sync::mpsc::sync_channel;
use std::time::{Duration, Instant};

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use fprog::trace::channels::{encode_axes, encode_joints, AxesEncoder};
use fprog::trace::writer::ChunkedWriter;
use fprog::trace::{synthetic, Compression, OnFull, Recorder, RecorderOptions};

/// The compressions compared for the recorder's default: zstd around its
/// former default -3, lz4 at its default fast mode and its accelerations.
const COMPRESSIONS: [(&str, Compression); 7] = [
    ("zstd -3", Compression::Zstd(-3)),
    ("zstd 1", Compression::Zstd(1)),
    ("zstd 3", Compression::Zstd(3)),
    ("lz4 0", Compression::Lz4(0)),
    ("lz4 -1", Compression::Lz4(-1)),
    ("lz4 -4", Compression::Lz4(-4)),
    ("lz4 -8", Compression::Lz4(-8)),
];

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("fprog-bench-{}-{name}", std::process::id()))
}

/// Pushes only: the writer is held at its start gate, so it never competes.
fn push(c: &mut Criterion) {
    let block = 2000u64; // one entry per cycle: fits the default 2048 queue
    let records: Vec<_> = (0..block)
        .map(|k| (synthetic::axes_at(k), synthetic::joints_at(k)))
        .collect();
    let mut group = c.benchmark_group("push");
    group.throughput(Throughput::Elements(1));
    group.bench_function("cycle (axes+joints)", |b| {
        b.iter_custom(|iters| {
            let mut spent = Duration::ZERO;
            let mut left = iters;
            while left > 0 {
                let n = left.min(block);
                let (open, gate) = sync_channel(1);
                let options = RecorderOptions {
                    start_gate: Some(gate),
                    ..RecorderOptions::default()
                };
                let mut recorder =
                    Recorder::create_with(&temp("push.mcap"), &synthetic::metadata(), options)
                        .expect("create");
                let start = Instant::now();
                for (a, j) in &records[..n as usize] {
                    recorder
                        .cycle(black_box(a), black_box(j), None)
                        .expect("cycle");
                }
                spent += start.elapsed();
                let _ = open.send(());
                drop(recorder);
                left -= n;
            }
            spent
        })
    });
    group.finish();
}

fn encode(c: &mut Criterion) {
    let a = synthetic::axes_at(1234);
    let j = synthetic::joints_at(1234);
    let mut buffer = Vec::with_capacity(2048);
    let mut group = c.benchmark_group("encode");
    group.throughput(Throughput::Elements(1));
    group.bench_function("axes cdr", |b| {
        b.iter(|| encode_axes(black_box(&a), &mut buffer))
    });
    group.bench_function("joints cdr", |b| {
        b.iter(|| encode_joints(black_box(&j), &mut buffer))
    });
    // What the writer thread runs: the mode strings encoded once.
    let mut encoder = AxesEncoder::default();
    group.bench_function("axes cdr, writer's encoder", |b| {
        b.iter(|| {
            buffer.clear();
            encoder.append(black_box(&a), &mut buffer)
        })
    });
    group.finish();
}

/// End to end: record `cycles` cycles (axes + joints) waiting on a full queue,
/// then finish: the time is the writer thread's.
fn writer(c: &mut Criterion) {
    let cycles = 20_000u64;
    let records: Vec<_> = (0..cycles)
        .map(|k| (synthetic::axes_at(k), synthetic::joints_at(k)))
        .collect();
    let mut group = c.benchmark_group("writer");
    group.sample_size(10);
    group.throughput(Throughput::Elements(cycles));
    for (name, compression) in [
        ("zstd 1", Compression::Zstd(1)),
        ("zstd -3", Compression::Zstd(-3)),
        ("lz4", Compression::Lz4(0)),
        ("none", Compression::None),
    ] {
        group.bench_with_input(
            BenchmarkId::new("cycles", name),
            &compression,
            |b, &compression| {
                b.iter(|| {
                    let options = RecorderOptions {
                        on_full: OnFull::Wait,
                        compression,
                        ..RecorderOptions::default()
                    };
                    let path = temp("writer.mcap");
                    let mut recorder =
                        Recorder::create_with(&path, &synthetic::metadata(), options)
                            .expect("create");
                    for (a, j) in &records {
                        recorder.cycle(a, j, None).expect("cycle");
                    }
                    let stats = recorder
                        .finish(&synthetic::final_state(cycles))
                        .expect("finish");
                    black_box(stats.bytes)
                })
            },
        );
    }
    group.finish();
}

/// Records `records` (a cycle each, with its wrench) with `compression`
/// through a waiting queue and finishes: returns the file's bytes.
fn record_cycles(
    records: &[(
        fprog::trace::AxesRecord,
        fprog::trace::JointsRecord,
        fprog::trace::WrenchRecord,
    )],
    compression: Compression,
) -> u64 {
    let options = RecorderOptions {
        on_full: OnFull::Wait,
        compression,
        ..RecorderOptions::default()
    };
    let mut recorder =
        Recorder::create_with(&temp("compression.mcap"), &synthetic::metadata(), options)
            .expect("create");
    for (a, j, w) in records {
        recorder.cycle(a, j, Some(w)).expect("cycle");
    }
    let cycles = records.len() as u64;
    recorder
        .finish(&synthetic::final_state(cycles))
        .expect("finish")
        .bytes
}

/// The writer thread end to end per compression, on cycles of axes, joints
/// and a wrench each; prints each file's bytes per cycle once.
fn compression(c: &mut Criterion) {
    let cycles = 20_000u64;
    let records: Vec<_> = (0..cycles)
        .map(|k| {
            (
                synthetic::axes_at(k),
                synthetic::joints_at(k),
                synthetic::wrench_at(k),
            )
        })
        .collect();
    let mut group = c.benchmark_group("compression");
    group.sample_size(10);
    group.throughput(Throughput::Elements(cycles));
    for (name, compression) in COMPRESSIONS
        .into_iter()
        .chain([("none", Compression::None)])
    {
        let bytes = record_cycles(&records, compression);
        println!(
            "compression/{name}: {bytes} bytes, {:.1} bytes per cycle",
            bytes as f64 / cycles as f64
        );
        group.bench_with_input(BenchmarkId::new("cycles", name), &compression, |b, &c| {
            b.iter(|| black_box(record_cycles(&records, c)))
        });
    }
    group.finish();
}

/// Encoding and writing `cycles` cycles on this thread, without the queue:
/// the `mcap` crate's writer against fprog's chunk writer, same messages.
fn file_writers(c: &mut Criterion) {
    let cycles = 20_000u64;
    let records: Vec<_> = (0..cycles)
        .map(|k| (synthetic::axes_at(k), synthetic::joints_at(k)))
        .collect();
    let encode = |k: usize, i: usize, buffer: &mut Vec<u8>| {
        let (a, j) = &records[k];
        if i == 0 {
            encode_axes(a, buffer)
        } else {
            encode_joints(j, buffer)
        }
    };
    let mut group = c.benchmark_group("file-writer");
    group.sample_size(10);
    group.throughput(Throughput::Elements(cycles));
    for (name, compression) in [
        ("mcap-crate/zstd", Some(mcap::Compression::Zstd)),
        ("mcap-crate/none", None),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let file = std::fs::File::create(temp("mcap-crate.mcap")).expect("file");
                let mut w = mcap::WriteOptions::new()
                    .compression(compression)
                    .compression_level(1)
                    .compression_threads(0)
                    .chunk_size(Some(256 * 1024))
                    .disable_seeking(true)
                    .create(std::io::BufWriter::new(file))
                    .expect("writer");
                let schema = w.add_schema("s", "ros2msg", b"float64 t").expect("schema");
                let ids = [
                    w.add_channel(schema, "/a", "cdr", &Default::default())
                        .expect("a"),
                    w.add_channel(schema, "/j", "cdr", &Default::default())
                        .expect("j"),
                ];
                let mut buffer = Vec::with_capacity(2048);
                for k in 0..records.len() {
                    for (i, id) in ids.iter().enumerate() {
                        encode(k, i, &mut buffer);
                        let header = mcap::records::MessageHeader {
                            channel_id: *id,
                            sequence: k as u32,
                            log_time: k as u64 * 2_000_000,
                            publish_time: k as u64 * 2_000_000,
                        };
                        w.write_to_known_channel(&header, &buffer).expect("write");
                    }
                }
                w.finish().expect("finish");
            })
        });
    }
    for (name, compression) in [
        ("chunked/zstd", Compression::Zstd(1)),
        ("chunked/zstd-fast3", Compression::Zstd(-3)),
        ("chunked/lz4", Compression::Lz4(0)),
        ("chunked/none", Compression::None),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let file = std::fs::File::create(temp("chunked.mcap")).expect("file");
                let out = std::io::BufWriter::new(file);
                let mut w = ChunkedWriter::new(out, "", "bench", compression).expect("writer");
                let schema = w.add_schema("s", "ros2msg", b"float64 t").expect("schema");
                let ids = [
                    w.add_channel(schema, "/a", "cdr").expect("a"),
                    w.add_channel(schema, "/j", "cdr").expect("j"),
                ];
                let mut buffer = Vec::with_capacity(2048);
                for k in 0..records.len() {
                    for (i, id) in ids.iter().enumerate() {
                        encode(k, i, &mut buffer);
                        w.message(*id, k as u32, k as u64 * 2_000_000, &buffer);
                    }
                    if w.chunk_len() >= 256 * 1024 {
                        w.close_chunk().expect("chunk");
                    }
                }
                black_box(w.finish().expect("finish").1.bytes)
            })
        });
    }
    group.finish();
}

/// Runs `checked` as `fprog run --trace` does (recorder start, every cycle,
/// finish) with `compression`; returns the file's bytes.
fn run_traced(checked: &fprog::check::Checked, file: &str, compression: Compression) -> u64 {
    let run = fprog::run::RunOptions::default();
    let meta = fprog::trace::Metadata::new(file, "", 1);
    let recorder_options = RecorderOptions {
        on_full: OnFull::Wait,
        compression,
        ..RecorderOptions::default()
    };
    let mut recorder =
        Recorder::create_with(&temp("program.mcap"), &meta, recorder_options).expect("recorder");
    let outcome =
        fprog::run::run_checked(checked, &run, &mut recorder, &mut std::io::sink()).expect("runs");
    let state = fprog::trace::FinalState {
        t: outcome.time,
        p_act: [0.0; 6],
        outcome: fprog::trace::Outcome::Ok,
    };
    recorder.finish(&state).expect("finish").bytes
}

/// Whole programs as `fprog run` runs them, once without a trace and once
/// recording one (recorder start, every cycle, finish) with the default
/// compression, then with each of [`COMPRESSIONS`]: the cost of recording
/// is the ratio to the untraced run.
fn programs(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let options = fprog::check::Options::default();
    let mut group = c.benchmark_group("program");
    group.sample_size(10);
    for (name, file) in [
        ("grinding (r2, 10.6 s)", "programs/examples/grinding.fprog"),
        (
            "switch_over (decoupled, 1.7 s)",
            "programs/examples/switch_over.fprog",
        ),
        (
            "six_axis (decoupled, 120 s)",
            "benches/peers/six_axis.fprog",
        ),
    ] {
        let checked = fprog::check::check_path(&root.join(file), &options).expect("checks");
        let run = fprog::run::RunOptions::default();
        group.bench_function(BenchmarkId::new(name, "no trace"), |b| {
            b.iter(|| {
                let mut observer = fprog::interp::NoObserver;
                fprog::run::run_checked(&checked, &run, &mut observer, &mut std::io::sink())
                    .expect("runs")
            })
        });
        let default = RecorderOptions::default().compression;
        group.bench_function(BenchmarkId::new(name, "trace"), |b| {
            b.iter(|| black_box(run_traced(&checked, file, default)))
        });
        for (label, compression) in COMPRESSIONS {
            let bytes = run_traced(&checked, file, compression);
            println!("program/{name}/trace {label}: {bytes} bytes");
            group.bench_function(BenchmarkId::new(name, format!("trace {label}")), |b| {
                b.iter(|| black_box(run_traced(&checked, file, compression)))
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    push,
    encode,
    writer,
    compression,
    file_writers,
    programs
);
criterion_main!(benches);
