//! Costs of recording: the push on the calling (control) thread per cycle
//! (one AxesRecord and one JointsRecord), the JSON encoding, and the writer
//! thread's throughput end to end (encode, compress, write), per compression.
//!
//! Run: `cargo bench --bench trace`.

use std::sync::mpsc::sync_channel;
use std::time::{Duration, Instant};

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use fprog::trace::channels::{encode_axes, encode_joints};
use fprog::trace::{synthetic, Compression, OnFull, Recorder, RecorderOptions};

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("fprog-bench-{}-{name}", std::process::id()))
}

/// Pushes only: the writer is held at its start gate, so it never competes.
fn push(c: &mut Criterion) {
    let block = 4000u64; // 8000 messages: fits the default 8192 queue
    let records: Vec<_> = (0..block)
        .map(|k| (synthetic::axes_at(k), synthetic::joints_at(k)))
        .collect();
    let mut group = c.benchmark_group("push");
    group.throughput(Throughput::Elements(1));
    group.bench_function("axes+joints per cycle", |b| {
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
                    recorder.axes(black_box(a)).expect("axes");
                    recorder.joints(black_box(j)).expect("joints");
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
    group.bench_function("axes json", |b| {
        b.iter(|| encode_axes(black_box(&a), &mut buffer))
    });
    group.bench_function("joints json", |b| {
        b.iter(|| encode_joints(black_box(&j), &mut buffer))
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
        ("zstd", Compression::Zstd),
        ("lz4", Compression::Lz4),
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
                        recorder.axes(a).expect("axes");
                        recorder.joints(j).expect("joints");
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

/// The MCAP library alone, on this thread: encode and write `cycles` cycles.
fn mcap_only(c: &mut Criterion) {
    let cycles = 20_000u64;
    let records: Vec<_> = (0..cycles)
        .map(|k| (synthetic::axes_at(k), synthetic::joints_at(k)))
        .collect();
    let mut group = c.benchmark_group("mcap-only");
    group.sample_size(10);
    group.throughput(Throughput::Elements(cycles));
    let variants = [
        ("zstd", Some(mcap::Compression::Zstd), true),
        ("none", None, true),
        ("none-no-crc", None, false),
    ];
    for (name, compression, crcs) in variants {
        group.bench_function(name, |b| {
            b.iter(|| {
                let file = std::fs::File::create(temp("mcap-only.mcap")).expect("file");
                let mut w = mcap::WriteOptions::new()
                    .compression(compression)
                    .compression_level(1)
                    .compression_threads(0)
                    .chunk_size(Some(256 * 1024))
                    .disable_seeking(true)
                    .calculate_chunk_crcs(crcs)
                    .calculate_data_section_crc(crcs)
                    .create(file)
                    .expect("writer");
                let schema = w.add_schema("s", "jsonschema", b"{}").expect("schema");
                let ids = [
                    w.add_channel(schema, "/a", "json", &Default::default())
                        .expect("a"),
                    w.add_channel(schema, "/j", "json", &Default::default())
                        .expect("j"),
                ];
                let mut buffer = Vec::with_capacity(2048);
                for (k, (a, j)) in records.iter().enumerate() {
                    for (i, id) in ids.iter().enumerate() {
                        if i == 0 {
                            encode_axes(a, &mut buffer)
                        } else {
                            encode_joints(j, &mut buffer)
                        }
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
    group.finish();
}

criterion_group!(benches, push, encode, writer, mcap_only);
criterion_main!(benches);
