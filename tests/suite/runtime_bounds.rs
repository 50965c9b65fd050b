//! What an adversarial tester found hanging or silently wrong at run time:
//! a move slower than any statement may take, a path check or a
//! computation deaf to Ctrl-C and SIGTERM, a computed negative `wait`, a
//! `for` range that never ends near 2^53. Where a hang is the point, the
//! program runs as a child process with a bound on its time, killed and
//! failed beyond it.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{rejected_codes, run_failing, run_ok};

fn fprog() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fprog"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-runtime-bounds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

const ROBOT: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n";

/// Waits at most `bound` for `child` to end, killing it (SIGKILL) and
/// failing beyond: a hang is a failed test, never a stuck suite.
fn bounded(mut child: Child, bound: Duration, what: &str) -> Output {
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > bound {
            child.kill().unwrap();
            let out = child.wait_with_output().unwrap();
            panic!(
                "{what}: still running after {bound:?}, killed; stderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Runs `program` (written to `name`) with a trace, within `bound`.
fn run_bounded(name: &str, program: &str, bound: Duration) -> (Output, PathBuf) {
    let (child, trace) = spawn(name, program);
    (bounded(child, bound, name), trace)
}

/// A move whose computed speed or acceleration would make it last far
/// beyond an hour is refused at run time, at the move, before the robot
/// moves (it ran for ever, or planned for ever on the r2); constant ones
/// are refused by the checker.
#[test]
fn a_move_longer_than_an_hour_is_refused_before_it_moves() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let k = "let k = 1 + time / 1 s\n";
    let cases = [
        ("speed", format!("{ROBOT}{k}move lin to trans(1 mm, 0 mm, 0 mm) speed k * 1e-300 m/s\n")),
        ("accel", format!("{ROBOT}{k}move lin to trans(1 mm, 0 mm, 0 mm) accel k * 1e-300 m/s^2\n")),
        (
            "r2",
            format!("use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nmove ptp to home\n{k}move lin to tool * trans(0 mm, 0 mm, 10 mm) speed k * 1e-300 m/s\n"),
        ),
        // an hour and a bit: 1 mm at 1 mm per 3700 s
        ("just beyond", format!("{ROBOT}{k}move lin to trans(1 mm, 0 mm, 0 mm) speed k * 0.00000027027 m/s\n")),
        ("ptp", format!("use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\n{k}move ptp to joints(10 deg, -30 deg, 60 deg, 0 deg, 60 deg, 0 deg) speed k * 1e-300\n")),
    ];
    for (name, program) in cases {
        let (out, trace) = run_bounded(name, &program, Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(3), "{name}: {stderr}");
        assert!(
            stderr.contains("this move would take")
                && stderr.contains("beyond the longest a statement may take, 1 h (3600 s)"),
            "{name}: {stderr}"
        );
        let t = fprog::trace::read(&trace).expect("the trace is readable");
        assert_eq!(t.meta(fprog::trace::meta::FINAL, "outcome"), Some("error"));
        if !name.starts_with("r2") {
            // the robot had not moved before: nothing ran
            let moved = t.axes.iter().filter(|a| a.t > 0.0).count();
            assert_eq!(moved, 0, "{name}: {moved} cycles ran");
        }
        let _ = std::fs::remove_file(&trace);
    }
    // constant figures, the robot's limits among them: refused before the run
    for program in [
        format!("{ROBOT}move lin to trans(1 mm, 0 mm, 0 mm) speed 1e-300 m/s\n"),
        format!("{ROBOT}move lin to trans(1 mm, 0 mm, 0 mm) accel 1e-300 m/s^2\n"),
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, v_max: 1e-300 m/s)\nmove lin to trans(1 mm, 0 mm, 0 mm)\n".into(),
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, a_max: 1e-300 m/s^2)\nmove lin to trans(1 mm, 0 mm, 0 mm)\n".into(),
        "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nmove ptp to home\nmove lin to tool * trans(0 mm, 0 mm, 10 mm) speed 1e-300 m/s\n".into(),
        "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nmove ptp to home speed 1e-300 rad/s\n".into(),
        "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nmove ptp to home speed 1e-300\n".into(),
        "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nmove ptp to home accel 1e-20\n".into(),
        format!("{ROBOT}move ptp to trans(1 mm, 0 mm, 0 mm) speed 1e-12\n"),
    ] {
        assert_eq!(rejected_codes(&program), ["fprog::range"], "{program}");
    }
    // the slowest constants accepted: 1 um an hour
    assert!(rejected_codes("use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\nmove ptp to home speed 2e-10 accel 2.1e-14\n").is_empty());
    assert!(rejected_codes(&format!(
        "{ROBOT}move lin to trans(1 um, 0 mm, 0 mm) speed 2.8e-10 m/s accel 3.1e-13 m/s^2\n"
    ))
    .is_empty());
    // computed figures: the checker cannot know them
    let (_, message, line) = run_failing(&format!(
        "{ROBOT}let slow = 1e-300 * (1 + time / 1 s)\nmove lin to trans(1 mm, 0 mm, 0 mm) speed slow * 1 m/s\n"
    ));
    assert_eq!(line, 3);
    assert_eq!(
        message,
        "this move would take 1e297 s, beyond the longest a statement may take, 1 h (3600 s)"
    );
}

/// Sends `signal` to a child once it printed its first line, and holds it
/// to ending within `bound` with exit status 130.
fn interrupt_after_first_line(
    mut child: Child,
    signal: &str,
    bound: Duration,
    what: &str,
) -> Output {
    let stdout = child.stdout.take().unwrap();
    let mut first = String::new();
    BufReader::new(stdout).read_line(&mut first).unwrap();
    assert_eq!(first.trim(), "start", "{what}");
    let kill = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = bounded(child, bound, what);
    assert_eq!(
        out.status.code(),
        Some(130),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Spawns `program` (written to `name`) with a trace, its output piped.
fn spawn(name: &str, program: &str) -> (Child, PathBuf) {
    let path = temp(&format!("{name}.fprog"));
    std::fs::write(&path, program).unwrap();
    let trace = temp(&format!("{name}.mcap"));
    let child = fprog()
        .args([
            "run",
            path.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, trace)
}

fn assert_interrupted(trace: &std::path::Path, what: &str) {
    let t = fprog::trace::read(trace).expect("the trace is readable");
    assert!(t.truncated.is_none(), "{what}: {:?}", t.truncated);
    assert_eq!(
        t.meta(fprog::trace::meta::FINAL, "outcome"),
        Some("interrupted"),
        "{what}"
    );
    let _ = std::fs::remove_file(trace);
}

/// The path check of a long `move lin` (35 million samples, solved before
/// the robot moves: 15 s of an optimised build) stops on SIGTERM and
/// Ctrl-C at once; before, it went on to its end.
#[test]
fn sigterm_and_ctrl_c_stop_a_long_path_check() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let program = "use std.manutec_r2\nrobot = manutec_r2(cycle: 0.1 ms)\nmove ptp to home\nprint(\"start\")\nmove lin to tool * trans(0 mm, 0 mm, 10 mm) speed 0.00000286 m/s\n";
    for signal in ["TERM", "INT"] {
        let what = format!("path check, SIG{signal}");
        let (child, trace) = spawn(&format!("path-check-{signal}"), program);
        let out = interrupt_after_first_line(child, signal, Duration::from_secs(5), &what);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("the robot was halted"), "{stderr}");
        assert_interrupted(&trace, &what);
    }
}

/// A computation that lets no cycle pass (2^31 calls) stops on SIGTERM
/// and Ctrl-C, with a robot and without one; before, only SIGKILL ended it.
#[test]
fn sigterm_and_ctrl_c_stop_a_long_computation() {
    // busy for seconds: not beside the link's real-time cases
    let _one = crate::common::wall_clock();
    let compute =
        "fn f(n) { if n > 0 { f(n - 1); f(n - 1) } }\nprint(\"start\")\nf(30)\nprint(\"done\")\n";
    let with_robot = format!("{ROBOT}wait 2 ms\n{compute}");
    for (name, program) in [("robot", with_robot.as_str()), ("no robot", compute)] {
        for signal in ["TERM", "INT"] {
            let what = format!("computing, {name}, SIG{signal}");
            let (child, trace) = spawn(&format!("compute-{}-{signal}", name.len()), program);
            let out = interrupt_after_first_line(child, signal, Duration::from_secs(15), &what);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(stderr.contains("interrupted at t = "), "{what}: {stderr}");
            assert_interrupted(&trace, &what);
        }
    }
}

/// A computed negative `wait` or `timeout`, or a zero `timeout`, is a
/// runtime error at the statement that names its value; before, it was
/// taken as 0. A constant one is refused by the checker.
#[test]
fn a_computed_negative_wait_or_timeout_is_a_runtime_error() {
    let (trace, message, line) = run_failing(&format!(
        "{ROBOT}let z = time\nwait 10 ms\nwait z - 1 s\nprint(time)\n"
    ));
    assert_eq!(line, 4);
    assert_eq!(
        message,
        "a `wait` of -1 s is out of range: it must be from 0 to 1 h (3600 s)"
    );
    // halted at the statement: 10 ms of cycles, then the halt
    let last = trace.axes.last().expect("cycles ran").t;
    assert!((0.0099..0.0101).contains(&last), "ran to {last} s");
    let (_, message, line) = run_failing(&format!(
        "{ROBOT}let z = time\nwait until time > 1 s timeout z - 1 s else {{ print(\"else\") }}\n"
    ));
    assert_eq!(line, 3);
    assert_eq!(
        message,
        "a `timeout` of -1 s is out of range: it must be greater than 0 and at most 1 h (3600 s)"
    );
    let (_, message, _) = run_failing(&format!(
        "{ROBOT}let z = time\nwait until time > 1 s timeout z else {{ print(\"else\") }}\n"
    ));
    assert!(
        message.starts_with("a `timeout` of 0 s is out of range"),
        "{message}"
    );
    let (_, message, _) = run_failing(&format!("{ROBOT}let z = time + 7200 s\nwait z\n"));
    assert_eq!(
        message,
        "a `wait` of 7200 s is beyond the longest allowed, 1 h (3600 s)"
    );
    // a computed wait of 0 waits no time, as the constant one does
    let (_, printed) = run_ok(&format!(
        "{ROBOT}wait 4 ms\nlet z = time\nwait z - 4 ms\nprint(time)\n"
    ));
    assert_eq!(printed.trim(), "4 ms");
    assert_eq!(
        rejected_codes(&format!("{ROBOT}wait -1 s\n")),
        ["fprog::range"]
    );
}

/// A `for` range beyond 2^53, where `i + 1 == i`, is refused: by the
/// checker when its bounds are constants, at run time otherwise; one up
/// to 2^53 counts its passes.
#[test]
fn a_for_range_beyond_two_to_the_53_is_refused() {
    let constant = format!("{ROBOT}for i in 9007199254740992..9007199254740994 {{ wait 2 ms }}\n");
    assert_eq!(rejected_codes(&constant), ["fprog::range"]);
    let computed = format!(
        "{ROBOT}let n = 9007199254740992 + time / 1 s\nfor i in n..n + 2 {{ wait 2 ms }}\n"
    );
    let (out, trace) = run_bounded("for-2pow53", &computed, Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("a bound of a `for` range must be from -2^53 to 2^53")
            && stderr.contains("not 9007199254740994"),
        "{stderr}"
    );
    let _ = std::fs::remove_file(trace);
    let (_, printed) = run_ok(&format!(
        "{ROBOT}let n = 0\nfor i in 9007199254740990..9007199254740992 {{ wait 2 ms; n = n + 1 }}\nprint(n)\nfor i in -9007199254740992..-9007199254740991 {{ n = n + 1 }}\nprint(n)\n"
    ));
    assert_eq!(printed, "2\n3\n");
}

/// `clamp(x, lo, hi)` with computed bounds the wrong way round stops the
/// run where it is called (a constant pair is refused by the checker);
/// before, it gave hi whatever x was.
#[test]
fn clamp_with_its_bounds_reversed_stops_the_run() {
    let (_, message, line) =
        crate::common::run_failing("let k = 1 + time / 1 s\nprint(clamp(1 s, 2 s * k, 0 s))\n");
    assert_eq!(line, 2, "{message}");
    assert!(
        message.contains("`clamp(x, lo, hi)` with lo = 2000 ms above hi = 0 ms"),
        "{message}"
    );
}

/// What the checker accepts of strings and vectors, the run computes:
/// strings compared, vectors added, subtracted, divided by a quantity and
/// negated, element by element. Each was an internal error at run time
/// ("`==` of a string and a string", "`+` of a vector and a vector"),
/// after the statements before it had run.
#[test]
fn strings_and_vectors_compute_what_the_checker_accepts() {
    let (_, printed) = crate::common::run_ok(
        "print(\"x\" == \"x\", \"x\" != \"y\", \"a\" == \"b\")
print((1 N, 2 N, 3 N) + (1 N, 2 N, 3 N))
print((1 N, 2 N, 3 N) - (0.5 N, 2 N, 4 N))
print((1 m, 2 m, 3 m) / 2 s)
print(-(1 N, 2 N, 3 N))
",
    );
    let lines: Vec<&str> = printed.lines().map(str::trim).collect();
    assert_eq!(
        lines,
        [
            "true true false",
            "(2 N, 4 N, 6 N)",
            "(0.5 N, 0 N, -1 N)",
            "(500 mm/s, 1000 mm/s, 1500 mm/s)",
            "(-1 N, -2 N, -3 N)"
        ]
    );
    let (_, message, line) =
        crate::common::run_failing("let z = time * 1/s\nprint((1 N, 2 N, 3 N) / z)\n");
    assert_eq!((message.as_str(), line), ("division by zero", 2));
}

/// A composed frame that overflows stops the run at the product, as an
/// overflowing number does; it was printed with `inf mm` (and `NaN mm`
/// once turned), and a move to it was planned.
#[test]
fn a_frame_that_overflows_stops_at_the_product() {
    let (_, message, line) = crate::common::run_failing(
        "let t = trans(0 m, 0 m, 1e308 m) * trans(0 m, 0 m, 1e308 m)\nprint(rot_z(30 deg) * t)\n",
    );
    assert_eq!(line, 1, "{message}");
    assert!(
        message.starts_with("this value is not a finite number (base * trans(0 mm, 0 mm, inf mm)"),
        "{message}"
    );
}
