//! What a checked program means when it loops, waits, moves by velocity
//! and steps a set point (issue 11, sections 2, 3 and 5; the rules are in
//! `docs/language.md`): loops take time or are stopped, waits are
//! bounded, long velocity moves run within a declared bound, speeds beyond
//! the robot's limits are refused before anything moves, and the figures of
//! the paper's programs are those of an independent implementation.

use std::path::PathBuf;
use std::process::Command;

use crate::common::{self, run_failing, run_ok};
use fprog::check::{check_source, Options};

const D: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n";

use crate::common::rejected_codes;

fn assert_rejected(program: &str, code: &str) {
    let codes = rejected_codes(program);
    assert!(
        codes.iter().any(|c| c == code),
        "expected {code}, got {codes:?} for\n{program}"
    );
}

fn assert_accepted(program: &str) {
    let codes = rejected_codes(program);
    assert!(codes.is_empty(), "rejected with {codes:?}:\n{program}");
}

// ---- 2. Loops take time, or are refused ----

#[test]
fn a_guarded_loop_waits_for_its_readings_to_change() {
    let program = format!(
        "{D}world {{ spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }}
task p in base {{ z: force(2 N, stiffness: 2000 N/m) }}
with p {{
    while force.z < 1 N {{ }}
    print(time, force.z)
}}
"
    );
    let (trace, printed) = run_ok(&program);
    let last = trace.axes.last().expect("cycles");
    // the loop ended when the force first reached 1 N, some tens of ms in
    let crossing = trace
        .axes
        .iter()
        .find(|r| r.f_act[2] >= 1.0)
        .expect("the force reaches 1 N");
    assert!(
        crossing.t > 0.02 && crossing.t < 0.2,
        "crossed at {}",
        crossing.t
    );
    assert!(last.t > crossing.t, "{printed}");
    let words: Vec<&str> = printed.split_whitespace().collect();
    let t: f64 = words[0].parse().unwrap();
    assert_eq!(words[1], "ms", "{printed}");
    assert!(
        (t * 1e-3 - crossing.t).abs() < 1e-9,
        "left the loop at {t} ms, the force crossed at {} s",
        crossing.t
    );
}

#[test]
fn a_loop_on_time_ends_when_the_time_has_passed() {
    let (trace, printed) = run_ok(&format!(
        "{D}while time < 1 s {{ let x = 1 }}\nprint(time)\n"
    ));
    assert_eq!(printed.trim(), "1000 ms");
    assert_eq!(trace.axes.len(), 500);
}

#[test]
fn a_loop_that_only_polls_is_bounded_by_max_wait_and_named() {
    let program = format!("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, max_wait: 1 s)\nlet n = 0\nwhile true {{ n = n + 1 }}\n");
    let (trace, message, line) = run_failing(&program);
    assert_eq!(line, 3);
    assert!(message.contains("`while true"), "{message}");
    assert!(message.contains("max_wait"), "{message}");
    let t = trace.axes.last().unwrap().t;
    assert!((t - 1.0).abs() < 0.01, "stopped at {t} s");
    // a pass that lets time pass resets the bound
    let (_, printed) = run_ok(&format!("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, max_wait: 1 s)\nwhile time < 3 s {{ wait 0.5 s }}\nprint(time)\n"));
    assert_eq!(printed.trim(), "3000 ms");
}

#[test]
fn repeat_and_for_passes_take_a_cycle_each() {
    let (trace, printed) = run_ok(&format!(
        "{D}let s = 0\nfor i in 0..10 {{ s = s + i }}\nrepeat 5 {{ s = s + 1 }}\nprint(s, time)\n"
    ));
    assert_eq!(printed.trim(), "50 30 ms");
    assert_eq!(trace.axes.len(), 15);
}

#[test]
fn without_a_robot_a_loop_has_a_bounded_number_of_passes() {
    let (_, message, line) = run_failing("let n = 0\nwhile n >= 0 { n = n + 1 }\n");
    assert_eq!(line, 2);
    assert!(message.contains("1000000 passes"), "{message}");
}

#[test]
fn wait_until_without_timeout_stops_at_max_wait() {
    // the default, 60 s
    let (trace, message, line) = run_failing(&format!("{D}wait until force.z > 1 N\n"));
    assert_eq!(line, 2);
    assert!(message.contains("max_wait"), "{message}");
    let t = trace.axes.last().unwrap().t;
    assert!((t - 60.0).abs() < 0.01, "stopped at {t} s");
    // set by the robot
    let (trace, message, _) = run_failing(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, max_wait: 2 s)\nwait until force.z > 1 N\n",
    );
    assert!(message.contains("2000 ms"), "{message}");
    assert!((trace.axes.last().unwrap().t - 2.0).abs() < 0.01);
    // a timeout is the program's own bound, beyond max_wait
    let (_, printed) = run_ok(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, max_wait: 1 s)\nwait until force.z > 1 N timeout 3 s else { print(time) }\n",
    );
    assert_eq!(printed.trim(), "3000 ms");
}

#[test]
fn absurd_durations_are_refused_before_anything_moves() {
    assert_rejected(&format!("{D}wait 100000 s\n"), "fprog::range");
    assert_rejected(
        &format!("{D}wait until time > 1 s timeout 2 * 3600 s\n"),
        "fprog::range",
    );
    assert_rejected(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, max_wait: 61 min)\n",
        "fprog::range",
    );
    assert_accepted(&format!("{D}wait 60 min\n"));
    // a computed one at run time, before it waits
    let (trace, message, line) = run_failing(&format!(
        "{D}let d = (time + 1 ms) * 100000000\nwait 1 ms\nwait d\n"
    ));
    assert_eq!(line, 4);
    assert!(message.contains("beyond the longest"), "{message}");
    assert_eq!(trace.axes.len(), 1);
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-loops-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn a_trace_stops_the_run_at_its_size_limit_and_stays_readable() {
    let program = temp("long.fprog");
    std::fs::write(&program, format!("{D}wait 100 s\n")).unwrap();
    let trace = temp("long.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args(["run", program.to_str().unwrap(), "--trace"])
        .arg(&trace)
        .args(["--max-trace-size", "2MB"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("size limit"), "{stderr}");
    let size = std::fs::metadata(&trace).unwrap().len();
    assert!(size < 2_000_000, "{size} bytes");
    let read = fprog::trace::read(&trace).expect("a readable trace");
    let last = read.axes.last().unwrap().t;
    // about 2 MB of messages: several seconds of cycles, far from 100 s
    assert!(last > 2.0 && last < 20.0, "ended at {last} s");
    // a bad size is a usage error
    let out = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args(["run", program.to_str().unwrap(), "--max-trace-size", "lots"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

// ---- 3. Velocity control travels as far as the program asks ----

#[test]
fn a_long_velocity_move_runs_within_its_declared_travel() {
    let program = format!(
        "{D}task go in base {{ x: velocity(10 mm/s, max_correction: 1 m) }}\nwith go {{ wait 10 s }}\nprint(pos.x)\n"
    );
    let (trace, _) = run_ok(&program);
    let p = trace
        .axes
        .iter()
        .map(|r| r.p_act[0])
        .fold(f64::MIN, f64::max);
    assert!(p > 0.099 && p < 0.1005, "travelled {p} m");
    // assigned while the task is active
    let (trace, _) = run_ok(&format!(
        "{D}task go in base {{ x: velocity(10 mm/s) }}\nwith go {{\n    go.x.max_correction = 500 mm\n    wait 6 s\n}}\n"
    ));
    let p = trace
        .axes
        .iter()
        .map(|r| r.p_act[0])
        .fold(f64::MIN, f64::max);
    assert!(p > 0.059, "travelled {p} m");
}

#[test]
fn the_velocity_fault_names_the_bound_that_works() {
    let program =
        format!("{D}task go in base {{ x: velocity(10 mm/s) }}\nwith go {{ wait 10 s }}\n");
    let run = common::run_source(&program);
    let (message, _) = run.error.expect("a fault at 50 mm");
    assert!(message.contains("max_correction 50 mm"), "{message}");
    let checked = check_source("test.fprog", &program, &Options::default()).unwrap();
    let mut out = Vec::new();
    let mut trace = fprog::trace::Trace::default();
    let Err(fprog::interp::Failure::Runtime { diag, .. }) =
        fprog::run::run_checked(&checked, &Default::default(), &mut trace, &mut out)
    else {
        panic!("no fault");
    };
    let help = diag.help.clone().unwrap_or_default();
    assert!(
        help.contains("velocity(10 mm/s, max_correction: 1 m)"),
        "{help}"
    );
    // and the way it names is accepted
    assert_accepted(&format!(
        "{D}task go in base {{ x: velocity(10 mm/s, max_correction: 1 m) }}\n"
    ));
}

#[test]
fn the_r2_turns_its_tool_beyond_half_a_radian_under_velocity_control() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
move ptp to home
task screw in tool { rz: velocity(0.5 rad/s, max_correction: 4 rad) }
with screw { wait 3 s }
";
    let (trace, _) = run_ok(program);
    let turned = trace
        .axes
        .iter()
        .map(|r| r.p_cor[5].abs())
        .fold(0.0, f64::max);
    assert!(turned > 1.4, "turned {turned} rad");
}

#[test]
fn speeds_beyond_the_robot_limits_are_refused_at_check_time() {
    // the decoupled robot: its v_max (default 1 m/s) and a_max
    assert_rejected(
        &format!("{D}task v in base {{ x: velocity(3 m/s) }}\n"),
        "fprog::limit",
    );
    assert_rejected(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, v_max: 0.1 m/s)\ntask v in base { x: velocity(0.2 m/s) }\n",
        "fprog::limit",
    );
    assert_rejected(
        &format!("{D}task f in base {{ z: force(1 N, stiffness: 1000 N/m, v_max: 2 m/s) }}\n"),
        "fprog::limit",
    );
    assert_rejected(
        &format!("{D}move lin to trans(0 mm, 0 mm, 5 mm) speed 2 m/s\n"),
        "fprog::limit",
    );
    assert_rejected(
        &format!("{D}task v in base {{ x: velocity(1 mm/s) }}\nv.x.setpoint = 5 m/s\n"),
        "fprog::limit",
    );
    assert_accepted(&format!("{D}task v in base {{ x: velocity(1 m/s) }}\n"));
    // the Manutec r2: 0.25 m/s, 0.5 rad/s
    let r2 = "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\n";
    assert_rejected(
        &format!("{r2}task v in tool {{ x: velocity(0.3 m/s) }}\n"),
        "fprog::limit",
    );
    assert_rejected(
        &format!("{r2}task v in tool {{ rz: velocity(1 rad/s) }}\n"),
        "fprog::limit",
    );
    assert_rejected(
        &format!("{r2}task v in tool {{ rz: velocity(0.1 rad/s, a_max: 10 rad/s^2) }}\n"),
        "fprog::limit",
    );
    assert_rejected(
        &format!("{r2}move lin to home speed 0.5 m/s\n"),
        "fprog::limit",
    );
    // move ptp in rad/s: each joint at most its own, none beyond 5 rad/s
    assert_rejected(
        &format!("{r2}move ptp to home speed 6 rad/s\n"),
        "fprog::limit",
    );
    assert_accepted(&format!("{r2}move ptp to home speed 2 rad/s\n"));
    assert_accepted(&format!(
        "{r2}task v in tool {{ x: velocity(0.25 m/s)\n rz: velocity(0.5 rad/s) }}\n"
    ));
    // a computed speed is refused at run time, not capped
    let (_, message, line) = run_failing(&format!(
        "{D}let s = 2 m/s + time / 1 s * 1 m/s\nmove lin to trans(0 mm, 0 mm, 5 mm) speed s\n"
    ));
    assert_eq!(line, 3);
    assert!(message.contains("beyond the robot's limit"), "{message}");
}

// ---- 5. Exact figures ----

/// (overshoot %, 10-90 % rise in s, overshoot % of p_cor vs f / k_s) of the
/// response of `axis` to a 1 N step at t = 0 against 1000 N/m.
fn step_figures(trace: &fprog::trace::Trace, axis: usize) -> (f64, f64, f64) {
    let f: Vec<f64> = trace.axes.iter().map(|r| r.f_act[axis]).collect();
    let peak = f.iter().cloned().fold(f64::MIN, f64::max);
    let first = |level: f64| trace.axes[f.iter().position(|v| *v >= level).unwrap()].t;
    let cor = trace
        .axes
        .iter()
        .map(|r| r.p_cor[axis] * 1000.0)
        .fold(f64::MIN, f64::max);
    (
        100.0 * (peak - 1.0),
        first(0.9) - first(0.1),
        100.0 * (cor - 1.0),
    )
}

#[test]
fn fig03_program_shows_the_figures_of_the_independent_implementation() {
    let trace = common::run_program(&common::source("programs/fig03_baselines.fprog"));
    // (axis, overshoot %, rise s, p_cor overshoot %): P, PD, low-pass
    for (axis, name, os, rise, cor) in [
        (0, "P", 24.8, 0.048, 27.4),
        (1, "PD", 23.9, 0.026, 58.3),
        (2, "low-pass", 24.1, 0.070, 24.5),
    ] {
        let (o, r, c) = step_figures(&trace, axis);
        println!(
            "{name}: overshoot {o:.2} %, rise {:.0} ms, p_cor overshoot {c:.2} %",
            r * 1e3
        );
        assert!(
            (o - os).abs() < 0.5,
            "{name}: overshoot {o:.2} %, expected {os} %"
        );
        assert!(
            (r - rise).abs() <= 0.004 + 1e-9,
            "{name}: rise {:.0} ms, expected {:.0} ms",
            r * 1e3,
            rise * 1e3
        );
        assert!(
            (c - cor).abs() < 0.5,
            "{name}: p_cor overshoot {c:.2} %, expected {cor} %"
        );
    }
}

#[test]
fn a_switch_to_pd_is_bumpless_and_a_later_step_kicks() {
    // the set point in the declaration: switched to, no kick
    let task = |f: &str| {
        format!(
            "{D}world {{ spring(axis: y, at: 0 mm, stiffness: 1000 N/m) }}
let ks = 1000 N/m
task b in base {{ y: force({f}, stiffness: ks, law: pd, kp: 50/s / ks, kd: 1 / ks) }}
"
        )
    };
    let (trace, _) = run_ok(&format!("{}with b {{ wait 2 ms }}\n", task("1 N")));
    let first = trace.axes[0].p_cor[1];
    // T kp e = 2 ms * 0.05 m/(N s) * 1 N = 0.1 mm, halved by the increment's mean
    assert!(
        (first - 0.5 * 0.0001).abs() < 1e-9,
        "first correction {first} m"
    );
    // a step of 1 N right after the switch: kd * 1 N = 1 mm more
    let (trace, _) = run_ok(&format!(
        "{}with b {{ b.y.setpoint = 1 N\n wait 2 ms }}\n",
        task("0 N")
    ));
    let first = trace.axes[0].p_cor[1];
    assert!(
        (first - 0.5 * (0.0001 + 0.001)).abs() < 1e-9,
        "first correction {first} m"
    );
}

#[test]
fn a_for_range_with_units_is_refused() {
    assert_rejected(
        &format!("{D}for i in 0 mm..3 mm {{ print(i) }}\n"),
        "fprog::unit",
    );
    assert_rejected(
        &format!("{D}for i in 0..3 s {{ print(i) }}\n"),
        "fprog::unit",
    );
    assert_accepted(&format!("{D}for i in 0..3 {{ print(i * 1 mm) }}\n"));
}

#[test]
fn fig15_trace_shows_what_its_comment_says() {
    let trace = common::run_program(&common::source("programs/fig15_test_movement.fprog"));
    let events = &trace.events;
    let start = |text: &str| {
        events
            .iter()
            .find(|e| e.text.contains(text))
            .unwrap_or_else(|| panic!("no event {text}"))
            .t
    };
    let last_move = start("2.7 mm) speed 20 mm/s");
    let end_wait = trace.axes.last().unwrap().t;
    let z = |r: &fprog::trace::AxesRecord| (r.p_pln[2] - r.p_act[2]).abs();
    let after: Vec<&fprog::trace::AxesRecord> = trace
        .axes
        .iter()
        .filter(|r| r.t > last_move + 0.3 && r.t <= end_wait)
        .collect();
    // a steady lag of about 0.45 mm behind the plan, which does not creep
    let lags: Vec<f64> = after.iter().map(|r| z(r)).collect();
    let (lo, hi) = lags
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
    assert!(lo > 0.0004 && hi < 0.0005, "lag from {lo} to {hi} m");
    // the force follows the actual position, later: it starts to rise at
    // least 10 ms (the sensor's dead time) after the arm starts to press
    let f0 = trace.axes.iter().find(|r| r.t >= last_move).unwrap().f_act[2];
    let p0 = trace.axes.iter().find(|r| r.t >= last_move).unwrap().p_act[2];
    let moved = trace
        .axes
        .iter()
        .find(|r| r.t >= last_move && (r.p_act[2] - p0).abs() > 0.0001)
        .unwrap()
        .t;
    let felt = trace
        .axes
        .iter()
        .find(|r| r.t >= last_move && (r.f_act[2] - f0).abs() > 0.1)
        .unwrap()
        .t;
    assert!(
        felt - moved >= 0.010,
        "moved at {moved} s, felt at {felt} s"
    );
}

/// Powers run as the checker folds them: a whole exponent up to 64 of any
/// quantity, any exponent of a plain number, constant or computed (a
/// plain number to a fraction, or to 20, was an internal error at run
/// time: the interpreter took whole exponents up to 16 only).
#[test]
fn powers_the_checker_accepts_run() {
    let (_, printed) = crate::common::run_ok(
        "print(2^0.5)
print(2^20)
let k = 3
print(2^k)
let x = 0.5
print(4^x)
let n = 40
print(2^n)
print((2 mm)^20 / (1 mm)^20)
",
    );
    let values: Vec<f64> = printed
        .lines()
        .map(|l| l.trim().parse().expect("a number"))
        .collect();
    let expected = [
        2f64.sqrt(),
        1_048_576.0,
        8.0,
        2.0,
        1_099_511_627_776.0,
        1_048_576.0,
    ];
    assert_eq!(values.len(), expected.len(), "{printed}");
    for (v, e) in values.iter().zip(expected) {
        assert!((v - e).abs() <= 1e-5 * e, "{v} for {e}: {printed}");
    }
}
