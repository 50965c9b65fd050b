//! Benchmark: parsing and checking a 10,000-line program built from a
//! realistic block (frames, a task, a function, motions, a `with`) repeated
//! with fresh names. The contract is < 100 ms per run.
//!
//! Also: the fuzz targets' entry functions (`fprog::fuzzing::{parse,
//! check}`) over their seed corpus (`programs/`, `programs/examples/`,
//! `stdlib/`) and over mutants of it as libFuzzer makes them (bytes and
//! dictionary words inserted, deleted, copied, cuts), most of which fail
//! to parse: the error paths (recovery, diagnostics) with the rest.
//!
//! Also: running straight-line programs of 2,500, 5,000 and 10,000
//! `wait 2 ms` statements, whose time must grow linearly with their length
//! (each statement's trace event once searched its line from the start of
//! the file).

use criterion::{criterion_group, criterion_main, Criterion};
use fprog::check::{check_source, Options};

/// One block of a realistic program, its names suffixed with `i`.
fn block(i: usize) -> String {
    format!(
        "let k_{i} = 1000 N/m
let depth_{i} = 2 mm + {i} um
frame f_{i} = base * trans(600 mm, {i} mm, 400 mm) * rot_x(180 deg)
task t_{i} in tool {{
    z: force(10 N, stiffness: k_{i}, c: 20/s, a_max: 1 m/s^2)
    x: velocity(0 mm/s)
}}
fn step_{i}(f) {{
    t_{i}.z.setpoint = f
    wait 10 ms
}}
move ptp to f_{i} * trans(0 mm, 0 mm, -5 mm)
move lin to f_{i} * trans(0 mm, 0 mm, depth_{i}) speed 20 mm/s until force.z < -2 N
with t_{i} {{
    step_{i}(20 N)
    repeat 2 {{
        move lin to f_{i} * trans(0 mm, 10 mm, 0 mm) speed 50 mm/s
    }}
    switch t_{i}.z to impedance(k_rel: 1, stiffness: k_{i})
    assert(abs(force.z - 10 N) < 0.5 N, \"not reached\")
}}
"
    )
}

/// A program of at least `lines` lines.
pub fn program(lines: usize) -> String {
    let mut text = String::from("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n");
    let mut i = 0;
    while text.lines().count() < lines {
        text.push_str(&block(i));
        i += 1;
    }
    text
}

fn bench(c: &mut Criterion) {
    let text = program(10_000);
    let options = Options::default();
    assert!(
        check_source("bench.fprog", &text, &options).is_ok(),
        "the benchmark program passes"
    );
    c.bench_function("parse 10,000 lines", |b| {
        b.iter(|| fprog::syntax::parse(fprog::syntax::span::FileId(0), &text).is_ok())
    });
    let parsed = fprog::syntax::parse(fprog::syntax::span::FileId(0), &text).expect("parses");
    c.bench_function("check 10,000 lines (parsed once)", |b| {
        b.iter(|| {
            let mut ctx = fprog::check::Ctx::new(options.clone());
            ctx.sources.add("bench.fprog", text.as_str());
            ctx.check_stmts(&parsed.stmts);
            ctx.diags.len()
        })
    });
    c.bench_function("parse and check 10,000 lines", |b| {
        b.iter(|| check_source("bench.fprog", &text, &options).is_ok())
    });
}

/// A program of `n` statements `wait 2 ms` after the robot.
fn straight_line(n: usize) -> String {
    let mut text = String::from("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n");
    text.push_str(&"wait 2 ms\n".repeat(n));
    text
}

fn bench_run(c: &mut Criterion) {
    let options = Options::default();
    let mut group = c.benchmark_group("run straight-line");
    group.sample_size(10);
    for n in [2_500, 5_000, 10_000] {
        let checked = check_source("bench.fprog", &straight_line(n), &options).expect("checks");
        group.throughput(criterion::Throughput::Elements(n as u64));
        group.bench_function(format!("{n} statements"), |b| {
            b.iter(|| {
                let run_options = fprog::run::RunOptions::default();
                let mut observer = fprog::interp::NoObserver;
                fprog::run::run_checked(&checked, &run_options, &mut observer, &mut std::io::sink())
                    .is_ok()
            })
        });
    }
    group.finish();
}

/// The fuzz targets' seed corpus, as the fuzzer is started with it.
fn seeds() -> Vec<Vec<u8>> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["programs", "programs/examples", "stdlib"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(dir))
            .expect("the seed directory")
            .map(|e| e.expect("an entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "fprog"))
            .collect();
        files.sort();
        out.extend(files.iter().map(|f| std::fs::read(f).expect("a seed")));
    }
    out
}

/// Words a mutation inserts (a few of `fuzz/fprog.dict`, brackets, a
/// comment start).
const WORDS: &[&str] = &[
    "{", "}", "(", ")", "\n", "move", "task", "with", "=", ".", ",", ":", "mm", "N", "1", "\"",
    "/*", "//", "wait", "if", "else", "let", "fn", "world", "robot", "0.5e9", "*", "-",
];

/// `seed` after one to six random edits of the kinds libFuzzer makes; ASCII
/// only, so that the text stays UTF-8 as the targets require.
fn mutant(seed: &[u8], rng: &mut impl rand::Rng) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..rng.random_range(1..=6) {
        let at = rng.random_range(0..=v.len());
        let rest = v.len() - at;
        match rng.random_range(0..5) {
            0 => drop(v.drain(at..at + rng.random_range(0..=16).min(rest))),
            1 if rest > 0 => v[at] = rng.random_range(b' '..=b'~'),
            2 => drop(v.splice(at..at, WORDS[rng.random_range(0..WORDS.len())].bytes())),
            3 => {
                let from = rng.random_range(0..=v.len());
                let len = rng.random_range(0..=64).min(v.len() - from);
                let chunk = v[from..from + len].to_vec();
                drop(v.splice(at..at, chunk));
            }
            _ => v.truncate(at),
        }
    }
    v
}

fn bench_fuzz(c: &mut Criterion) {
    use rand::SeedableRng;
    let seeds = seeds();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(14);
    let mutants: Vec<Vec<u8>> = seeds
        .iter()
        .flat_map(|s| (0..20).map(|_| mutant(s, &mut rng)).collect::<Vec<_>>())
        .collect();
    let mut group = c.benchmark_group("fuzz targets");
    for (name, inputs) in [("seeds", &seeds), ("mutants", &mutants)] {
        group.throughput(criterion::Throughput::Elements(inputs.len() as u64));
        group.bench_function(format!("parse {name}"), |b| {
            b.iter(|| inputs.iter().for_each(|i| fprog::fuzzing::parse(i)))
        });
        group.bench_function(format!("check {name}"), |b| {
            b.iter(|| inputs.iter().for_each(|i| fprog::fuzzing::check(i)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench, bench_run, bench_fuzz);
criterion_main!(benches);
