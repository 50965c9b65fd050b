//! Injected faults (`fprog run --inject SPEC`): each kind's documented
//! outcome (docs/reliability.md), tolerated and reported or a bumpless halt
//! whose diagnostic names the fault, the axis or joint, the value and the
//! simulated time; the trace stays finite and records the fault.

use fprog::interp::Failure;
use fprog::run::RunOptions;
use fprog::sim::fault::parse;
use fprog::trace::Trace;

/// A run with faults injected: its trace, what it printed, its error.
pub struct Run {
    pub trace: Trace,
    pub printed: String,
    pub error: Option<String>,
}

/// Checks and runs `program` with the faults `specs` injected.
pub fn run(program: &str, specs: &[&str]) -> Run {
    let checked = fprog::check::check_source("test.fprog", program, &Default::default())
        .unwrap_or_else(|r| panic!("rejected: {:?}", r.diags));
    let options = RunOptions {
        inject: specs
            .iter()
            .map(|s| parse(s).expect("a valid spec"))
            .collect(),
        ..Default::default()
    };
    let mut trace = Trace::default();
    let mut out = Vec::new();
    let error = match fprog::run::run_checked(&checked, &options, &mut trace, &mut out) {
        Ok(_) => None,
        Err(Failure::Runtime { diag, .. }) => Some(format!(
            "{} | {}",
            diag.message,
            diag.help.unwrap_or_default()
        )),
        Err(other) => panic!("{other:?}"),
    };
    assert_finite(&trace);
    Run {
        trace,
        printed: String::from_utf8(out).expect("utf-8"),
        error,
    }
}

/// No NaN or infinity anywhere in a trace.
pub fn assert_finite(trace: &Trace) {
    for a in &trace.axes {
        let all = [a.f_des, a.f_act, a.p_pln, a.p_cor, a.p_des, a.p_act];
        assert!(
            all.iter().flatten().all(|v| v.is_finite()),
            "non-finite at t = {}: {a:?}",
            a.t
        );
    }
    for w in &trace.wrench {
        assert!(
            w.force.iter().chain(&w.torque).all(|v| v.is_finite()),
            "{w:?}"
        );
    }
}

/// The time of the first event whose text contains `text`.
pub fn event(trace: &Trace, text: &str) -> Option<f64> {
    trace
        .events
        .iter()
        .find(|e| e.text.contains(text))
        .map(|e| e.t)
}

/// A force step on the decoupled robot against a spring: 5 N, held 1 s.
fn press(sensor_extra: &str, wait: &str) -> String {
    format!(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s{sensor_extra})
world {{ spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }}
task press in base {{ z: force(5 N, stiffness: 2260 N/m, c: 50/s, a_max: 1 m/s^2) }}
with press {{ wait {wait} }}
print(\"f\", force.z / 1 N, \"z\", pos.z / 1 mm)
"
    )
}

/// The last value printed after `key`.
fn printed(run: &Run, key: &str) -> f64 {
    let words: Vec<&str> = run.printed.split_whitespace().collect();
    let at = words.iter().rposition(|w| *w == key).expect("printed");
    words[at + 1].parse().expect("a number")
}

#[test]
fn a_dropout_shorter_than_the_timeout_is_tolerated_and_reported() {
    let r = run(&press("", "1 s"), &["ft-dropout@0.5s+20ms"]);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!((printed(&r, "f") - 5.0).abs() < 0.05, "{}", r.printed);
    let injected = event(&r.trace, "injected fault: ft-dropout").expect("recorded");
    assert!((injected - 0.5).abs() < 0.003, "{injected}");
    let resumed = event(&r.trace, "samples resumed after").expect("reported");
    assert!(resumed > 0.52 && resumed < 0.54, "{resumed}");
}

#[test]
fn a_dropout_beyond_the_timeout_halts() {
    let r = run(&press("", "1 s"), &["ft-dropout@0.5s+200ms"]);
    let e = r.error.expect("halted");
    assert!(e.contains("timed out at t = 0.52"), "{e}");
    assert!(e.contains("beyond its timeout of 28 ms"), "{e}");
    assert!(event(&r.trace, "error: the force-torque sensor timed out").is_some());
    // halted, bumplessly: the run ends at rest well before the dropout does
    let last = r.trace.axes.last().unwrap();
    assert!(last.t < 0.7 && last.mode.iter().all(|m| m.name() == "position"));
}

#[test]
fn a_declared_timeout_is_the_bound() {
    let dropout = ["ft-dropout@0.5s+50ms"];
    let r = run(&press("", "1 s"), &dropout);
    assert!(r.error.expect("default 28 ms").contains("timed out"));
    let r = run(&press(", timeout: 100 ms", "1 s"), &dropout);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(
        event(&r.trace, "timeout 100.0 ms").is_some(),
        "{:?}",
        r.trace.events
    );
}

#[test]
fn a_frozen_reading_of_a_noisy_sensor_halts() {
    let r = run(&press(", noise: 0.2 N", "1 s"), &["ft-stuck@0.5s+300ms"]);
    let e = r.error.expect("halted");
    assert!(e.contains("reading froze at t = 0.5"), "{e}");
    // a short freeze is within the timeout
    let r = run(&press(", noise: 0.2 N", "1 s"), &["ft-stuck@0.5s+15ms"]);
    assert!(r.error.is_none(), "{:?}", r.error);
}

#[test]
fn a_nan_sample_halts_at_once_and_never_reaches_the_controller() {
    let r = run(&press("", "1 s"), &["ft-nan@0.5s"]);
    let e = r.error.expect("halted");
    // the first sample at or after 0.5 s, out of the 10 ms dead time at once
    assert!(e.contains("at t = 0.50"), "{e}");
    assert!(e.contains("z force that is not a number"), "{e}");
    assert!(e.contains("never reached the controller"), "{e}");
    // not the controller's own fault on a NaN measurement
    assert!(!e.contains("a measurement is not a number"), "{e}");
    // the error's event comes once the robot is at rest, a few cycles on
    let halt = event(&r.trace, "error:").unwrap();
    assert!(halt - 0.5 < 0.02, "{halt}");
}

#[test]
fn a_spike_below_max_force_is_tolerated() {
    let r = run(&press("", "1 s"), &["ft-spike@0.5s=300N"]);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!((printed(&r, "f") - 5.0).abs() < 0.05, "{}", r.printed);
    assert!(event(&r.trace, "injected fault: ft-spike").is_some());
    // the spike was seen, for one sample
    let seen = r.trace.axes.iter().filter(|a| a.f_act[2] > 100.0).count();
    assert!((1..=4).contains(&seen), "{seen} cycles");
}

#[test]
fn a_spike_beyond_max_force_halts() {
    let r = run(&press("", "1 s"), &["ft-spike@0.5s=2000N"]);
    let e = r.error.expect("halted");
    assert!(
        e.contains("axis z of task `press` faulted at t = 0.5"),
        "{e}"
    );
    assert!(e.contains("beyond max_force 1000 N"), "{e}");
}

#[test]
fn a_bias_below_max_force_shifts_the_true_force() {
    let r = run(&press("", "2 s"), &["ft-bias@0.5s=3N"]);
    assert!(r.error.is_none(), "{:?}", r.error);
    // the controller holds the reading at 5 N: the spring feels 2 N
    assert!((printed(&r, "f") - 5.0).abs() < 0.05, "{}", r.printed);
    let true_force = printed(&r, "z") * 1e-3 * 2260.0;
    assert!((true_force - 2.0).abs() < 0.05, "{true_force}");
}

#[test]
fn a_bias_beyond_max_force_halts() {
    let r = run(&press("", "1 s"), &["ft-bias@0.5s=1500N"]);
    let e = r.error.expect("halted");
    assert!(
        e.contains("axis z of task `press` faulted at t = 0.5"),
        "{e}"
    );
    assert!(e.contains("the force reached 150"), "{e}");
}

#[test]
fn a_force_axis_losing_contact_never_runs_away() {
    let r = run(&press("", "3 s"), &["contact-away@0.5s=200mm/s"]);
    let e = r.error.expect("halted");
    assert!(e.contains("axis z of task `press` faulted"), "{e}");
    assert!(e.contains("beyond max_correction 50 mm"), "{e}");
    assert!(e.contains("loses contact"), "{e}");
    let most = r
        .trace
        .axes
        .iter()
        .map(|a| a.p_cor[2].abs())
        .fold(0.0, f64::max);
    assert!(most < 0.052, "the correction ran to {most} m");
}

#[test]
fn a_stuck_joint_of_the_r2_halts_on_its_following_error() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
move ptp to joints(60 deg, -30 deg, 60 deg, 0 deg, 60 deg, 0 deg)
";
    let r = run(program, &["joint-stuck@0.2s+2s=1"]);
    let e = r.error.expect("halted");
    assert!(
        e.contains("the following error of joint 1 reached 2."),
        "{e}"
    );
    assert!(e.contains("beyond its bound of 2 deg"), "{e}");
    assert!(e.contains("at t = 0.2"), "{e}");
    // without the fault the move completes
    assert!(run(program, &[]).error.is_none());
}

#[test]
fn a_stuck_coordinate_of_the_decoupled_robot_halts() {
    let program = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
move lin to trans(200 mm, 0 mm, 0 mm) speed 100 mm/s
";
    let r = run(program, &["joint-stuck@0.5s+1s=1"]);
    let e = r.error.expect("halted");
    assert!(
        e.contains("the following error of the tool's position reached"),
        "{e}"
    );
    // 20 mm + 4 zeta v_max / omega = 20 mm + 4 * 0.75 * 1 m/s / 50/s
    assert!(e.contains("bound of 80 mm"), "{e}");
    assert!(run(program, &[]).error.is_none());
}

#[test]
fn a_sensor_fault_without_a_sensor_is_refused_before_motion() {
    let program = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
wait 100 ms
";
    let r = run(program, &["ft-nan@50ms"]);
    let e = r.error.expect("refused");
    assert!(
        e.contains("cannot inject `ft-nan`: the program declares no force-torque sensor"),
        "{e}"
    );
    assert!(r.trace.axes.is_empty());
}

#[test]
fn a_bad_spec_is_a_usage_error() {
    let program = std::env::temp_dir().join(format!("fprog-inject-{}.fprog", std::process::id()));
    std::fs::write(
        &program,
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 10 ms\n",
    )
    .unwrap();
    for (spec, says) in [
        ("ft-dropout@1.2s", "needs a duration"),
        ("ft-spike@1s=5mm", "must be in N"),
        ("bogus@1s", "unknown fault `bogus`"),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_fprog"))
            .args(["run", program.to_str().unwrap(), "--inject", spec])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{spec}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{spec}: {err}");
    }
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args([
            "run",
            program.to_str().unwrap(),
            "--inject",
            "joint-stuck@0s+1ms=1",
            "--inject",
            "contact-away@0s=1mm/s",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_file(program);
}

/// A rotational axis's `max_force` bounds a torque, and says so.
#[test]
fn a_torque_beyond_max_force_is_called_a_torque() {
    let program = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)
world { spring(axis: rx, at: 0 rad, stiffness: 100 Nm/rad) }
task t in base { rx: velocity(0.5 rad/s, max_force: 5 Nm) }
with t { wait 1 s }
";
    let (_, e, line) = crate::common::run_failing(program);
    assert_eq!(line, 5);
    // 100 Nm/rad reach 5 Nm at 0.05 rad, 0.1 s at 0.5 rad/s, plus the lags
    assert!(
        e.contains("axis rx of task `t` faulted at t = 0.1")
            && e.contains("the torque reached 5.0")
            && e.contains("beyond max_force 5 Nm"),
        "{e}"
    );
}
