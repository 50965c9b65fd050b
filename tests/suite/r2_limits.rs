//! Moves of the simulated Manutec r2 that its joints cannot make are refused
//! before the robot moves, with a diagnostic that says why: a joint target
//! outside its range, a `move lin` whose line leaves the arm's reach or its
//! joint ranges on the way, or passes so close to a singularity that a joint
//! would have to turn faster than its reference speed. Values computed while
//! the program runs that overflow stop it at the expression. The checker
//! refuses a load beyond the rated 15 kg and a sphere tip larger than the tool.

use crate::common::run_failing;
use fprog::check::{check_source, Options};
use fprog::robot::manutec::{home, Kinematics};
use fprog::trace::Trace;
use nalgebra::Vector6;

/// The largest change of any joint set point over the trace from `q` (rad).
fn largest_departure(trace: &Trace, q: &Vector6<f64>) -> f64 {
    trace
        .joints
        .iter()
        .flat_map(|r| r.q_des.iter().zip(q.iter()).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

const HEADER: &str = "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\n";

/// Joint 1's range is ±170°: 200° (computed, so that the run, not the
/// checker, meets it) is refused, and the robot stays at home (before, it
/// drove into the limit at 3 rad/s and was stopped there).
#[test]
fn a_joint_target_outside_its_range_is_refused_before_moving() {
    let program = format!(
        "{HEADER}move ptp to joints(200 deg * (1 + time / 1 s), -30 deg, 60 deg, 0 deg, 60 deg, 0 deg)\n"
    );
    let (trace, message, line) = run_failing(&program);
    assert!(
        message.contains("joint 1 would go to 200.0 deg, outside its range -170 deg .. 170 deg"),
        "{message}"
    );
    assert_eq!(line, 3);
    assert_eq!(largest_departure(&trace, &home()), 0.0);
}

/// A line from home to a point 2 m out is refused before the robot moves:
/// near the end of its reach the elbow straightens and joint 2 would have
/// to exceed its 1.5 rad/s before the line leaves the reach (before, the
/// arm moved for 3.5 s and stopped at full speed where the inverse
/// kinematics failed).
#[test]
fn a_line_out_of_reach_is_refused_before_moving() {
    let program = format!(
        "{HEADER}move lin to base * trans(2 m, 0 m, 1.5 m) * rot_y(90 deg) speed 200 mm/s\n"
    );
    let (trace, message, line) = run_failing(&program);
    assert!(
        message.starts_with("cannot move along this line"),
        "{message}"
    );
    assert!(message.contains("elbow singularity"), "{message}");
    assert_eq!(line, 3);
    assert_eq!(largest_departure(&trace, &home()), 0.0);
}

/// The same line at a walking pace reaches the end of the arm's reach
/// without exceeding a joint speed: the line leaves the reach.
#[test]
fn a_slow_line_out_of_reach_names_the_reach() {
    let program =
        format!("{HEADER}move lin to base * trans(2 m, 0 m, 1.5 m) * rot_y(90 deg) speed 5 mm/s\n");
    let (trace, message, _) = run_failing(&program);
    assert!(message.contains("out of reach of the arm"), "{message}");
    assert_eq!(largest_departure(&trace, &home()), 0.0);
}

/// The tool pointing down, the line drawn over the shoulder: on the way,
/// q5 would have to exceed its 120°; refused before the move.
#[test]
fn a_line_leaving_the_joint_ranges_is_refused_before_moving() {
    let program = format!(
        "{HEADER}move ptp to base * trans(300 mm, 0 mm, 1000 mm) * rot_x(180 deg)
move lin to base * trans(-300 mm, 0 mm, 1000 mm) * rot_x(180 deg) speed 100 mm/s
"
    );
    let (trace, message, line) = run_failing(&program);
    assert!(
        message.contains("reachable only with a joint outside its range"),
        "{message}"
    );
    assert_eq!(line, 4);
    let last = trace.joints.last().expect("the ptp ran").q_des;
    let start = Kinematics::manutec_r2()
        .fk(&Vector6::from_column_slice(&last))
        .translation
        .vector;
    // the ptp's end, not a step of the line
    assert!((start.x - 0.3).abs() < 1e-9, "{start}");
}

/// From q5 = +20° to the pose of q5 = -20°, 5 mm off the plane of the arm:
/// the line passes 5 mm beside the wrist singularity, where joints 4 and 6
/// would swing by 90° within a fraction of a second (13 rad/s, four times
/// their reference speed, before): refused, naming the wrist.
#[test]
fn a_line_past_the_wrist_singularity_is_refused_before_moving() {
    let program = format!(
        "{HEADER}move ptp to joints(0 deg, -30 deg, 60 deg, 0 deg, 20 deg, 0 deg)
move lin to base * trans(167.1 mm, 5 mm, 2060.4 mm) * rot_y(10 deg) speed 100 mm/s
"
    );
    let (trace, message, line) = run_failing(&program);
    assert!(message.contains("joint 4 would turn at"), "{message}");
    assert!(message.contains("beyond its 3.1 rad/s"), "{message}");
    assert!(message.contains("near the wrist singularity"), "{message}");
    assert_eq!(line, 4);
    let start = Vector6::new(0.0, -30.0, 60.0, 0.0, 20.0, 0.0).map(f64::to_radians);
    let last = trace.joints.last().expect("the ptp ran").q_des;
    let moved = last
        .iter()
        .zip(start.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-12, "{last:?}");
}

/// The same line in the plane of the arm goes exactly through q5 = 0 with
/// joints 4 and 6 still: it is allowed, and ends at the pose.
#[test]
fn a_line_through_the_wrist_singularity_in_its_plane_runs() {
    let program = format!(
        "{HEADER}move ptp to joints(0 deg, -30 deg, 60 deg, 0 deg, 20 deg, 0 deg)
move lin to base * trans(167.1 mm, 0 mm, 2060.4 mm) * rot_y(10 deg) speed 100 mm/s
"
    );
    let (trace, _) = crate::common::run_ok(&program);
    let last = trace.joints.last().expect("ran").q_des;
    assert!(last[3].abs() < 1e-9 && last[5].abs() < 1e-9, "{last:?}");
    assert!((last[4] + 20f64.to_radians()).abs() < 1e-3, "{last:?}");
}

/// 1e200 m times a number above 1e200 overflows while running: stopped at
/// that expression (before, the infinity reached the world and the run
/// ended with "the simulation diverged" at the next wait).
#[test]
fn an_overflow_while_running_stops_at_the_expression() {
    let program = format!(
        "{HEADER}world {{ s = spring(axis: z, at: 3 m, stiffness: 1000 N/m) }}
let x = 1e200 m * (1e200 + time / 1 s)
world.s.at = 0 m - x
wait 100 ms
"
    );
    let (_, message, line) = run_failing(&program);
    assert!(message.contains("not a finite number"), "{message}");
    assert_eq!(line, 4);
}

fn rejected_with(program: &str, text: &str) {
    match check_source("test.fprog", program, &Options::default()) {
        Err(r) => assert!(
            r.diags.iter().any(|d| format!("{d:?}").contains(text)),
            "{:?}",
            r.diags
        ),
        Ok(_) => panic!("accepted: {program}"),
    }
}

/// 500 kg made the wrist fall into joint 5's limit at 7 rad/s; the r3 is
/// rated for 15 kg. A sphere larger than the tool (200 mm) would enclose
/// the flange.
#[test]
fn an_overload_and_an_oversized_tip_are_rejected() {
    rejected_with(
        "robot = manutec_r2(cycle: 2 ms, load: 15.5 kg)\n",
        "from 0 to 15 kg",
    );
    rejected_with(
        "robot = manutec_r2(cycle: 2 ms, tip_radius: 201 mm)\n",
        "from 0 to 200 mm",
    );
    for ok in ["load: 15 kg", "tip_radius: 200 mm"] {
        let program = format!("robot = manutec_r2(cycle: 2 ms, {ok})\n");
        check_source("test.fprog", &program, &Options::default())
            .unwrap_or_else(|r| panic!("{ok} rejected: {:?}", r.diags));
    }
    assert_eq!(
        fprog::check::builtins::MAX_TIP_RADIUS,
        Kinematics::manutec_r2().geometry.tool
    );
}

/// Rotational force control about the tool's y with nothing to push against
/// turns the wrist towards q5 = 0 at 0.3 rad/s: the fault names the wrist
/// singularity, and the halt that follows brings the joint set points to
/// rest along the correction's deceleration (before, the trace ended at the
/// fault with joint 5's set point still turning at 0.42 rad/s).
#[test]
fn a_correction_into_the_wrist_singularity_faults_and_halts_smoothly() {
    let program = format!(
        "{HEADER}task turn in tool {{ ry: force(-1 Nm, stiffness: 5 Nm/rad, c: 30/s, a_max: 1 rad/s^2, v_max: 0.3 rad/s, max_correction: 3 rad) }}
with turn {{ wait 6 s }}
"
    );
    let (trace, message, line) = run_failing(&program);
    assert!(message.contains("the arm is singular (wrist)"), "{message}");
    assert_eq!(line, 4);
    let q5: Vec<f64> = trace.joints.iter().map(|r| r.q_des[4]).collect();
    let t: Vec<f64> = trace.joints.iter().map(|r| r.t).collect();
    let n = q5.len();
    let speed = |i: usize| (q5[i] - q5[i - 1]) / (t[i] - t[i - 1]);
    // where the fault came: the set point was turning then
    let fault = (2..n)
        .find(|&i| q5[i].sin().abs() < 1e-3)
        .expect("reached the singularity");
    assert!(speed(fault).abs() > 0.3, "{}", speed(fault));
    // at rest at the end, reached with a bounded deceleration
    assert!(speed(n - 1).abs() < 1e-9, "{}", speed(n - 1));
    let largest = (fault + 1..n)
        .map(|i| (speed(i) - speed(i - 1)).abs() / (t[i] - t[i - 1]))
        .fold(0.0, f64::max);
    assert!(largest < 20.0, "{largest} rad/s^2");
}

/// A set point of 200 N against a sensor of 65 N range: the reading clips
/// at 65 N, and the force controller, seeing too little force, would press
/// on until its correction ran out (before: halted by `max_correction` with
/// "loses contact" as the likely cause). The saturation halts it.
#[test]
fn a_saturated_force_sensor_halts_force_control() {
    let program = format!(
        "{HEADER}sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, range: 65 N, torque_range: 5 Nm)
world {{ table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 5000 N/m) }}
frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)
task press in surface {{ z: force(10 N, stiffness: 5000 N/m, c: 50/s, a_max: 1 m/s^2) }}
move ptp to surface * trans(0 mm, 0 mm, -3 mm)
move lin to surface * trans(0 mm, 0 mm, 3 mm) speed 5 mm/s until force.z < -2 N
with press {{
    wait 500 ms
    press.z.setpoint = 200 N
    wait 2 s
}}
"
    );
    let (trace, message, line) = run_failing(&program);
    assert!(
        message.contains("the force sensor saturated") && message.contains("(65 N, 5 Nm)"),
        "{message}"
    );
    assert_eq!(line, 12);
    let largest = trace
        .axes
        .iter()
        .map(|r| r.f_act[2].abs())
        .fold(0.0, f64::max);
    assert!(largest <= 65.0 + 1e-3, "{largest}");
    // within 65 N, 10 N held: no fault before the set point change
    let change = trace
        .events
        .iter()
        .find(|e| e.text.contains("setpoint"))
        .expect("set point event")
        .t;
    let end = trace.axes.last().expect("ran").t;
    assert!(end > change && end < change + 0.5, "{change} {end}");
}

/// A constant joint target of `move ptp` outside a joint's range is refused
/// before the run, in the words the run uses; it was refused only at the
/// move, after `print("start")` had run. A computed one is still refused
/// at the move, and a target within the ranges passes.
#[test]
fn a_constant_joint_target_out_of_range_is_refused_before_the_run() {
    let program = |target: &str| {
        format!("use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nprint(\"start\")\nmove ptp to joints({target})\n")
    };
    let out = program("0 deg, 200 deg, 0 deg, 0 deg, 0 deg, 0 deg");
    let Err(rejected) = fprog::check::check_source("test.fprog", &out, &Default::default()) else {
        panic!("accepted:\n{out}");
    };
    let messages: Vec<&str> = rejected.diags.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        ["joint 2 would go to 200.0 deg, outside its range -115 deg .. 115 deg"]
    );
    let within = program("10 deg, -20 deg, 30 deg, 0 deg, 45 deg, 0 deg");
    assert!(fprog::check::check_source("test.fprog", &within, &Default::default()).is_ok());
    let computed = program("0 deg, 200 deg * (1 + time / 1 s), 0 deg, 0 deg, 0 deg, 0 deg");
    let (_, message, line) = crate::common::run_failing(&computed);
    assert_eq!(line, 4, "{message}");
    assert!(
        message.contains("joint 2 would go to 200.0 deg"),
        "{message}"
    );
}
