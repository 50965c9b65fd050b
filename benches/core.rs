//! One control cycle of a six-axis task with the second-order predictive
//! force controller on every axis: the core alone, core plus decoupled
//! plant (with a 7 ms / 10 ms / 120/s sensor), and a whole simulated second.

#[path = "../tests/suite/common/mod.rs"]
mod common;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fprog::control::TaskInput;
use fprog::target::Target;
use fprog::trace;
use nalgebra::Matrix3;

fn cycle(c: &mut Criterion) {
    let mut ls = common::six_axis_force_task();
    for _ in 0..500 {
        ls.cycle().unwrap();
    }
    // the core alone, fed what it converges on in contact: each axis's
    // set point (1 N ... 6 N) and no servo error, so that it runs its
    // steady cycle (a measurement it cannot reach would drive every axis
    // into max_correction and time the halt instead)
    let mut core = ls.core.clone();
    let input = TaskInput {
        rotation: Matrix3::identity(),
        wrench: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        distance: [None; 6],
        servo_error: [0.0; 6],
    };
    for _ in 0..5000 {
        assert!(
            core.step(&input).fault.is_none(),
            "the core faults on its steady input"
        );
    }
    c.bench_function("core: one six-axis cycle", |b| {
        b.iter(|| black_box(core.step(black_box(&input))))
    });
    c.bench_function("core + decoupled plant: one six-axis cycle", |b| {
        b.iter(|| black_box(ls.cycle().unwrap().fault))
    });
    let mut group = c.benchmark_group("simulated second");
    group.sample_size(50);
    group.bench_function("core + decoupled plant: 500 cycles", |b| {
        b.iter(|| {
            for _ in 0..500 {
                black_box(ls.cycle().unwrap().fault);
            }
        })
    });
    // the same with every cycle recorded to an MCAP trace
    let dir = std::env::temp_dir().join(format!("fprog-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bench.mcap");
    let meta = trace::Metadata::new("bench", "", 1);
    let options = trace::RecorderOptions {
        on_full: trace::OnFull::Wait,
        ..Default::default()
    };
    let mut recorder = trace::Recorder::create_with(&path, &meta, options).unwrap();
    group.bench_function("core + decoupled plant + trace: 500 cycles", |b| {
        b.iter(|| {
            for _ in 0..500 {
                black_box(ls.cycle().unwrap().fault);
                let axes = ls.record();
                let m = ls.target.measurement();
                let joints = trace::JointsRecord {
                    t: axes.t,
                    q_des: m.q_des,
                    q_act: m.q_act,
                };
                recorder.cycle(&axes, &joints, None).unwrap();
            }
        })
    });
    let mut arm = common::r2_hybrid_task();
    group.bench_function("core + Manutec r2, six-axis hybrid task: 500 cycles", |b| {
        b.iter(|| {
            for _ in 0..500 {
                black_box(arm.cycle().unwrap().fault);
            }
        })
    });
    group.finish();
    let state = trace::FinalState {
        t: 0.0,
        p_act: [0.0; 6],
        outcome: trace::Outcome::Ok,
    };
    recorder.finish(&state).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, cycle);
criterion_main!(benches);
