//! One 2 ms control cycle of the simulated Manutec r2 (eight 0.25 ms
//! sub-steps), and the kinematic functions the controller calls per cycle.

use criterion::{criterion_group, criterion_main, Criterion};
use fprog::robot::manutec::{home, Kinematics};
use fprog::sim::manutec::{Arm, ArmParams, JointCommand};
use nalgebra::Vector6;
use std::hint::black_box;

fn arm_cycle(c: &mut Criterion) {
    let mut arm = Arm::new(&ArmParams::r3().with_load(5.0));
    let mut target = home();
    target[1] += 0.01;
    let cmd = JointCommand {
        q_des: target,
        qd_des: Vector6::zeros(),
        qdd_des: Vector6::zeros(),
    };
    let wrench = Vector6::new(0.0, 0.0, -10.0, 0.0, 0.0, 0.0);
    c.bench_function("manutec arm: one 2 ms cycle", |b| {
        b.iter(|| {
            let _ = arm.step(black_box(&cmd), black_box(&wrench));
            black_box(arm.servo_error())
        })
    });
}

fn kinematics(c: &mut Criterion) {
    let kin = Kinematics::manutec_r2();
    let q = home();
    let pose = kin.fk(&q);
    let twist = Vector6::new(1e-4, 0.0, -1e-4, 0.0, 1e-4, 0.0);
    c.bench_function("kinematics: fk", |b| b.iter(|| kin.fk(black_box(&q))));
    c.bench_function("kinematics: jacobian", |b| {
        b.iter(|| kin.jacobian(black_box(&q)))
    });
    c.bench_function("kinematics: ik", |b| {
        b.iter(|| kin.ik(black_box(&pose), black_box(&q)))
    });
    c.bench_function("kinematics: twist_to_joint", |b| {
        b.iter(|| kin.twist_to_joint(black_box(&q), black_box(&twist)))
    });
}

criterion_group!(benches, arm_cycle, kinematics);
criterion_main!(benches);
