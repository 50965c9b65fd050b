//! The arm's set point realises the correction the core keeps: over strokes
//! back and forth on the r2 with a force axis in contact, the pose of the
//! joint set points, fk(q_des), stays at the plan plus the core's p_cor
//! (`runtime::joint` sums the correction in task space and closes the loop
//! on the pose), instead of drifting away from it stroke by stroke as a sum
//! of joint increments J⁻¹(q) Δp does (docs/reliability.md, the soak).

use crate::common;

use fprog::control::ModeKind;
use fprog::robot::manutec::Kinematics;
use fprog::robot::pose_of;
use nalgebra::Vector6;

/// Strokes of 100 mm at 50 mm/s back and forth on a stiff table, pressing
/// with 30 N and 10 N in turn, the task in base (its coordinates are the
/// plan's and the set point's in base, without a change of frame).
const STROKES: &str = r#"
use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)
world {
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m)
}
frame surface = base * trans(600 mm, -100 mm, 400 mm) * rot_x(180 deg)
task grind in base {
    z: force(-10 N, stiffness: 12000 N/m, c: 20/s, a_max: 1 m/s^2)
}
move ptp to surface * trans(0 mm, 0 mm, -5 mm)
move lin to surface * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s until force.z < -2 N
with grind {
    wait 500 ms
    repeat 8 {
        grind.z.setpoint = -30 N
        move lin to surface * trans(0 mm, 100 mm, 0 mm) speed 50 mm/s
        grind.z.setpoint = -10 N
        move lin to surface speed 50 mm/s
    }
}
"#;

const Z: usize = 2;

#[test]
fn the_set_point_pose_stays_at_the_plan_plus_the_correction() {
    let (trace, _) = common::run_ok(STROKES);
    assert_eq!(trace.axes.len(), trace.joints.len());
    let kin = Kinematics::manutec_r2();
    let (mut worst, mut worst_turn, mut at) = (0.0f64, 0.0f64, 0.0);
    let mut cycles = 0;
    for (axes, joints) in trace.axes.iter().zip(&trace.joints) {
        assert_eq!(axes.t, joints.t);
        if axes.mode[Z] != ModeKind::Force {
            continue;
        }
        cycles += 1;
        let set = kin.fk(&Vector6::from_column_slice(&joints.q_des));
        let p_des: [f64; 6] = core::array::from_fn(|i| axes.p_pln[i] + axes.p_cor[i]);
        let wanted = pose_of(&p_des);
        let gap = (set.translation.vector - wanted.translation.vector).norm();
        let turn = set.rotation.angle_to(&wanted.rotation);
        if gap > worst {
            (worst, at) = (gap, axes.t);
        }
        worst_turn = worst_turn.max(turn);
    }
    println!("{cycles} cycles in force control: |fk(q_des) - (p_pln + p_cor)| up to {worst:e} m (t = {at} s), {worst_turn:e} rad");
    assert!(cycles > 15_000, "{cycles} cycles in force control");
    assert!(
        worst < 1e-7,
        "fk(q_des) is {worst:e} m from p_pln + p_cor at t = {at} s"
    );
    assert!(
        worst_turn < 1e-7,
        "fk(q_des) is turned by {worst_turn:e} rad from the plan"
    );
}

/// The core's correction is bounded by the physics: at the end of every
/// stroke back (10 N on the same flat table, a noise-free sensor) p_cor.z is
/// where it was at the end of the first, within 1 µm; summed in joint space
/// it crept by about 60 µm a stroke.
#[test]
fn the_correction_does_not_creep_from_stroke_to_stroke() {
    let (trace, _) = common::run_ok(STROKES);
    // the first switch to 30 N ends the press before the first stroke
    let ends: Vec<f64> = trace
        .axes
        .windows(2)
        .filter(|w| {
            w[0].mode[Z] == ModeKind::Force && w[0].f_des[Z] == -10.0 && w[1].f_des[Z] == -30.0
        })
        .map(|w| w[0].p_cor[Z])
        .skip(1)
        .collect();
    println!(
        "p_cor.z at the ends of the strokes back (mm): {:?}",
        ends.iter().map(|v| v * 1e3).collect::<Vec<_>>()
    );
    assert_eq!(ends.len(), 7, "{ends:?}");
    for (k, end) in ends.iter().enumerate() {
        assert!(
            (end - ends[0]).abs() < 1e-6,
            "stroke {}: p_cor.z {end} m, after the first {} m",
            k + 1,
            ends[0]
        );
    }
}
