//! Rotational task axes on the simulated Manutec r2 (issue 4): torque
//! control in Nm against a rotational spring in Nm/rad, rotational velocity
//! control in rad/s, and hybrid tasks mixing translational force control
//! with rotational velocity or position control. Every figure is checked
//! against its closed form; the tool's orientation is taken from the
//! measured joints through the forward kinematics.

use fprog::control::ModeKind;
use fprog::sim::manutec::ArmParams;
use fprog::trace::Trace;
use nalgebra::{Isometry3, UnitQuaternion, Vector3, Vector6};

const Z: usize = 2;
const RX: usize = 3;
const RZ: usize = 5;

fn run(program: &str) -> Trace {
    crate::common::run_ok(program).0
}

/// The tool pose of every cycle from the measured joints: (t, pose).
fn tool_poses(trace: &Trace) -> Vec<(f64, Isometry3<f64>)> {
    let kinematics = ArmParams::r3().kinematics;
    trace
        .joints
        .iter()
        .map(|j| (j.t, kinematics.fk(&Vector6::from_column_slice(&j.q_act))))
        .collect()
}

/// The rotation (rotation vector, base) from orientation `from` to `to`.
fn rotation_between(from: &UnitQuaternion<f64>, to: &UnitQuaternion<f64>) -> Vector3<f64> {
    (to * from.inverse()).scaled_axis()
}

/// The cycles of the trace where axis `axis` is in `mode`: indices.
fn stretch(trace: &Trace, axis: usize, mode: ModeKind) -> Vec<usize> {
    (0..trace.axes.len())
        .filter(|&k| trace.axes[k].mode[axis] == mode)
        .collect()
}

const SENSOR: &str = "sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)\n";

/// Torque control about base z against a rotational spring of 5 Nm/rad:
/// the torque settles at the set point of 0.5 Nm, and the tool turns by
/// 0.5 Nm / 5 Nm/rad = 0.1 rad about base z.
#[test]
fn torque_control_about_base_z_against_a_rotational_spring() {
    let trace = run(&format!(
        "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
{SENSOR}world {{
    spring(axis: rz, at: 0 rad, stiffness: 5 Nm/rad)
}}
task twist in base {{ rz: force(0.5 Nm, stiffness: 5 Nm/rad) }}
move ptp to home
with twist {{
    wait 3 s
}}
"
    ));
    let cycles = stretch(&trace, RZ, ModeKind::Force);
    assert!(cycles.len() > 1400, "{} cycles", cycles.len());
    let torque: Vec<f64> = cycles.iter().map(|&k| trace.axes[k].f_act[RZ]).collect();
    let peak = torque.iter().cloned().fold(f64::MIN, f64::max);
    let last = *torque.last().unwrap();
    let reached = torque
        .iter()
        .position(|&t| t >= 0.95 * 0.5)
        .expect("95 % reached") as f64
        * 0.002;
    let poses = tool_poses(&trace);
    let start = poses[cycles[0]].1.rotation;
    let end = poses[*cycles.last().unwrap()].1;
    let turned = rotation_between(&start, &end.rotation);
    let moved = (end.translation.vector - poses[cycles[0]].1.translation.vector).norm();
    println!(
        "torque: peak {peak:.4} Nm, final {last:.5} Nm, 95 % after {reached:.3} s; \
         turned {:.5} rad about z (closed form 0.1), ({:.1e}, {:.1e}) about x, y; tip moved {:.2e} m",
        turned[2], turned[0], turned[1], moved
    );
    assert!(peak < 0.5 * 1.02, "overshoot above 2 %: peak {peak} Nm");
    assert!((last - 0.5).abs() < 0.005, "final torque {last} Nm");
    // the turn is limited by the default v_max = e a_max / c = 2.718 * 5
    // rad/s^2 / 50/s = 0.272 rad/s (eq. 18): 0.095 rad take at least 0.35 s
    assert!(reached < 0.5, "95 % after {reached} s");
    assert!((turned[2] - 0.1).abs() < 0.002, "turned {turned}");
    assert!(
        turned[0].abs().max(turned[1].abs()) < 1e-3,
        "turned {turned}"
    );
    assert!(moved < 1e-3, "the tool tip moved {moved} m");
}

/// The same in the tool frame: at home the tool points along base +x, so
/// a torque about tool z is a torque about base x, against a spring on rx.
#[test]
fn torque_control_about_tool_z_against_a_rotational_spring() {
    let trace = run(&format!(
        "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
{SENSOR}world {{
    spring(axis: rx, at: 0 rad, stiffness: 2 Nm/rad)
}}
task twist in tool {{ rz: force(0.3 Nm, stiffness: 2 Nm/rad) }}
move ptp to home
with twist {{
    wait 3 s
}}
"
    ));
    let cycles = stretch(&trace, RZ, ModeKind::Force);
    let torque: Vec<f64> = cycles.iter().map(|&k| trace.axes[k].f_act[RZ]).collect();
    let peak = torque.iter().cloned().fold(f64::MIN, f64::max);
    let last = *torque.last().unwrap();
    let poses = tool_poses(&trace);
    let turned = rotation_between(
        &poses[cycles[0]].1.rotation,
        &poses[*cycles.last().unwrap()].1.rotation,
    );
    println!(
        "tool z torque: peak {peak:.4} Nm, final {last:.5} Nm; turned {:.5} rad about base x (closed form 0.15)",
        turned[0]
    );
    assert!(peak < 0.3 * 1.02, "overshoot above 2 %: peak {peak} Nm");
    assert!((last - 0.3).abs() < 0.003, "final torque {last} Nm");
    assert!((turned[0] - 0.15).abs() < 0.003, "turned {turned}");
}

/// Velocity control about base z at 0.2 rad/s turns the tool at that rate
/// about its tip.
#[test]
fn rotational_velocity_control_turns_at_the_commanded_rate() {
    let trace = run("use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
task spin in base { rz: velocity(0.2 rad/s) }
move ptp to home
with spin {
    wait 1 s
}
");
    let cycles = stretch(&trace, RZ, ModeKind::Velocity);
    let poses = tool_poses(&trace);
    // after the ramp (0.2 rad/s at 5 rad/s^2: 40 ms) and the servo lag
    let (a, b) = (cycles[250], *cycles.last().unwrap());
    let dt = poses[b].0 - poses[a].0;
    let turned = rotation_between(&poses[a].1.rotation, &poses[b].1.rotation);
    let rate = turned[2] / dt;
    let moved = (poses[b].1.translation.vector - poses[cycles[0]].1.translation.vector).norm();
    println!(
        "spin: {rate:.5} rad/s about z over {dt:.3} s (commanded 0.2), tip moved {moved:.2e} m"
    );
    assert!((rate - 0.2).abs() < 0.002, "rate {rate} rad/s");
    assert!(
        turned[0].abs().max(turned[1].abs()) < 1e-3,
        "turned {turned}"
    );
    assert!(moved < 1e-3, "the tool tip moved {moved} m");
}

/// The grinding press (tool down on a 12000 N/m table) with the tool also
/// turning about its own axis at 0.3 rad/s: hybrid control of a
/// translational force and a rotational velocity in the tool frame. The
/// force holds 10 N, the tool turns at 0.3 rad/s, and its axis (rx, ry in
/// position control) stays perpendicular to the table. (1.2 s only: the
/// turn of 0.36 rad stays inside the default max_correction of 0.5 rad.)
#[test]
fn hybrid_force_and_rotational_velocity_in_the_tool_frame() {
    let trace = run(
        "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)
world {
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m, friction: 0.3)
}
frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)
task drill in tool {
    z: force(10 N, stiffness: 12000 N/m, c: 20/s, a_max: 1 m/s^2)
    rz: velocity(0.3 rad/s)
}
move ptp to home
move ptp to surface * trans(0 mm, 0 mm, -5 mm)
move lin to surface * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s until force.z < -2 N
with drill {
    wait 1.2 s
}
",
    );
    let cycles = stretch(&trace, RZ, ModeKind::Velocity);
    let poses = tool_poses(&trace);
    let (a, b) = (cycles[250], *cycles.last().unwrap());
    let dt = poses[b].0 - poses[a].0;
    let turned = rotation_between(&poses[a].1.rotation, &poses[b].1.rotation);
    // about tool z, which points down: base -z
    let rate = -turned[2] / dt;
    let tilt = cycles
        .iter()
        .map(|&k| {
            let axis = poses[k].1.rotation * Vector3::z();
            axis.angle(&-Vector3::z())
        })
        .fold(0.0, f64::max);
    let force: Vec<f64> = cycles[250..]
        .iter()
        .map(|&k| trace.axes[k].f_act[Z])
        .collect();
    let mean = force.iter().sum::<f64>() / force.len() as f64;
    println!("drill: {rate:.5} rad/s about tool z (commanded 0.3), largest tilt {tilt:.2e} rad, force {mean:.3} N");
    assert!((rate - 0.3).abs() < 0.003, "rate {rate} rad/s");
    assert!(tilt < 2e-3, "tilt {tilt} rad");
    assert!((mean - 10.0).abs() < 0.1, "force {mean} N");
}

/// Force control on z while the tool is dragged 50 mm along a table with
/// friction 0.3 (3 N against the motion) and every rotational axis in
/// position control: the orientation is kept.
#[test]
fn hybrid_force_and_rotational_position_keeps_the_orientation() {
    let trace = run(
        "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)
world {
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m, friction: 0.3)
}
frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)
task press in tool {
    z: force(10 N, stiffness: 12000 N/m, c: 20/s, a_max: 1 m/s^2)
    rx: position
    ry: position
    rz: position
}
move ptp to home
move ptp to surface * trans(0 mm, 0 mm, -5 mm)
move lin to surface * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s until force.z < -2 N
with press {
    wait 500 ms
    move lin to surface * trans(0 mm, 50 mm, 0 mm) speed 50 mm/s
    wait 200 ms
}
",
    );
    let cycles = stretch(&trace, Z, ModeKind::Force);
    let poses = tool_poses(&trace);
    let start = poses[cycles[0]].1.rotation;
    let worst = cycles
        .iter()
        .map(|&k| rotation_between(&start, &poses[k].1.rotation).norm())
        .fold(0.0, f64::max);
    // the surface frame is turned about x: its +y is base -y
    let travelled = poses[cycles[0]].1.translation.vector[1]
        - poses[*cycles.last().unwrap()].1.translation.vector[1];
    let torque = cycles
        .iter()
        .map(|&k| {
            trace.axes[k].f_act[RX..]
                .iter()
                .fold(0.0f64, |m, t| m.max(t.abs()))
        })
        .fold(0.0, f64::max);
    println!(
        "drag: travelled {travelled:.4} m, largest rotation {worst:.2e} rad, largest torque read {torque:.2e} Nm"
    );
    assert!(travelled > 0.045, "travelled {travelled} m");
    assert!(worst < 2e-3, "rotation {worst} rad");
    // a point tip: the contact exerts no torque about the tool tip
    assert!(torque < 1e-9, "torque {torque} Nm");
}

/// A task activated and left with the tool at 180° about x leaves the
/// base-frame rotation where it was (it used to come back 2π away), and in
/// the task frame the rotation starts at 0.
#[test]
fn rotations_stay_on_their_branch_across_a_task() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
frame surface = base * trans(600 mm, 0 mm, 600 mm) * rot_x(180 deg)
task hold in surface { z: position }
move ptp to surface
wait 200 ms
let before = pos.rx
let inside = 0 rad
with hold {
    wait 100 ms
    inside = pos.rx
}
wait 100 ms
print(\"before\", before, \"inside\", inside, \"after\", pos.rx)
assert(abs(pos.rx - before) < 1 mrad, \"the rotation jumped across the task\")
assert(abs(inside) < 1 mrad, \"in the task frame the rotation starts at 0\")
";
    let trace = run(program);
    assert!(trace.axes.len() > 100);
}

/// In a task frame at 180° about x (the tool pointing down, the usual
/// case), a tool tilted by 2° about the frame's y axis reads 2° on ry and
/// nothing on rx and rz: the relative rotation, not a difference of rotation
/// vectors (which read 0° on ry and 3.1° on rz here).
#[test]
fn rotations_in_a_task_frame_are_relative_rotations() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
frame surface = base * trans(600 mm, 0 mm, 600 mm) * rot_x(180 deg)
task hold in surface { z: position }
move ptp to surface
with hold {
    move ptp to surface * rot_y(2 deg)
    wait 300 ms
    print(\"tilt\", pos.rx, pos.ry, pos.rz)
    assert(abs(pos.ry - 2 deg) < 0.1 deg, \"ry should read the tilt\")
    assert(abs(pos.rx) < 0.01 deg and abs(pos.rz) < 0.01 deg, \"rx and rz should read nothing\")
}
";
    let trace = run(program);
    let last = trace.axes.last().expect("cycles");
    // the wrist's friction leaves the servo about 0.05° short
    assert!(
        (last.p_act[4] - 2f64.to_radians()).abs() < 2e-3,
        "{:?}",
        last.p_act
    );
    assert!(
        (last.p_pln[4] - 2f64.to_radians()).abs() < 1e-9,
        "{:?}",
        last.p_pln
    );
}

/// The largest change of `signal(record)` from one cycle to the next over
/// the trace's axes records.
fn largest_step(trace: &Trace, signal: impl Fn(&fprog::trace::AxesRecord) -> f64) -> f64 {
    trace
        .axes
        .windows(2)
        .map(|w| (signal(&w[1]) - signal(&w[0])).abs())
        .fold(0.0, f64::max)
}

/// A rotational velocity axis turns the tool far from its plan: the actual
/// rotation follows its own branch, not the plan's, so that it reads the
/// turns it has made (it used to wrap to the plan's branch once it was
/// more than π from it: -75° after 5 rad), in `pos` and in the trace. On
/// the decoupled plant rx is a coordinate like x: a second task in base
/// goes on from where the first left it (it used to start 2π away).
#[test]
fn a_rotation_far_from_its_plan_stays_continuous_on_the_decoupled_plant() {
    let program = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
task p in base { rx: velocity(1 rad/s, max_correction: 100 rad) }
with p { wait 5 s; print(\"first\", pos.rx / 1 rad) }
wait 100 ms
print(\"between\", pos.rx / 1 rad)
with p { wait 2 s; print(\"second\", pos.rx / 1 rad) }
";
    let (trace, printed) = crate::common::run_ok(program);
    let read: Vec<f64> = printed
        .lines()
        .map(|l| {
            l.split_whitespace()
                .nth(1)
                .expect("a value")
                .parse()
                .expect("a number")
        })
        .collect();
    // 1 rad/s for 5 s less the servo's lag (about 2 zeta / omega = 30 ms),
    // then still, then 2 s more
    assert!((read[0] - 4.97).abs() < 0.01, "{printed}");
    assert!((read[1] - 5.0).abs() < 0.01, "{printed}");
    assert!((read[2] - 6.97).abs() < 0.01, "{printed}");
    // 1 rad/s is 2 mrad a cycle
    for (name, signal) in [
        (
            "p_act",
            (|r: &fprog::trace::AxesRecord| r.p_act[RX]) as fn(&_) -> f64,
        ),
        ("p_des", |r| r.p_des[RX]),
    ] {
        let step = largest_step(&trace, signal);
        assert!(step < 2.2e-3, "{name}.rx steps by {step} rad");
    }
}

/// The same on the arm, in a task frame (relative rotations): the tool
/// turned 4 rad about the frame's z by joint 6 reads 229°, and its
/// rotation in the trace never steps by more than a cycle's turn (it used
/// to jump by 2π at 180°).
#[test]
fn a_tool_turned_by_more_than_half_a_turn_in_a_task_frame_reads_its_turn() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
frame here = base * trans(600 mm, 0 mm, 600 mm) * rot_x(180 deg)
move ptp to here
task turn in here { rz: velocity(0.5 rad/s, max_correction: 100 rad) }
with turn {
    wait 8 s
    print(\"turned\", pos.rz / 1 rad)
    // the servo lags about 50 ms, 25 mrad at 0.5 rad/s
    assert(abs(pos.rz - 4 rad) < 50 mrad, \"the tool should read its turn\")
}
";
    let (trace, printed) = crate::common::run_ok(program);
    let turning = stretch(&trace, RZ, ModeKind::Velocity);
    let turn = |k: usize| trace.axes[k].p_act[RZ];
    let step = turning
        .windows(2)
        .map(|w| (turn(w[1]) - turn(w[0])).abs())
        .fold(0.0, f64::max);
    // 0.5 rad/s is 1 mrad a cycle
    assert!(step < 2e-3, "p_act.rz steps by {step} rad; {printed}");
    assert!(turn(*turning.last().expect("cycles")) > 3.9, "{printed}");
}

/// On the arm in base, the tool pointing down and turned about base z: its
/// rotation vector stays on the sphere of angle π, where the two branches
/// meet at every cycle; the actual rotation follows its own, so neither it
/// nor `pos` ever flips (it used to flip between the two, by 2π, wherever
/// the plan's branch was the other one).
#[test]
fn a_tool_turned_about_base_z_pointing_down_never_flips_in_base() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
move ptp to base * trans(600 mm, 0 mm, 600 mm) * rot_x(180 deg)
task turn in base { rz: velocity(-0.5 rad/s, max_correction: 100 rad) }
with turn { wait 8 s }
";
    let (trace, _) = crate::common::run_ok(program);
    for axis in RX..=RZ {
        let step = largest_step(&trace, |r| r.p_act[axis]);
        // the tool's axis of rotation turns at half the rate about z
        assert!(step < 0.02, "p_act[{axis}] steps by {step} rad");
    }
}
