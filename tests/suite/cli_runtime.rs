//! The command line and the runtime as issue 11 found them: every failure to
//! write or read has its documented exit status (never a panic's 101), a
//! closed pipe ends quietly, runtime messages carry units, the unit syntax
//! fprog prints is read back, a byte order mark and CR-only line ends are
//! read, and `break`, `continue` and `%`.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use crate::common::{run_failing, run_ok};

fn fprog() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fprog"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-cli-runtime-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

const ROBOT: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n";

/// A program that prints `lines` numbered lines, waiting a cycle between.
fn printer(lines: usize) -> PathBuf {
    let path = temp(&format!("print{lines}.fprog"));
    let text = format!(
        "{ROBOT}let i = 0\nwhile i < {lines} {{\n    print(\"line\", i)\n    wait 2 ms\n    i = i + 1\n}}\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn full() -> std::fs::File {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap()
}

fn rejected_program() -> PathBuf {
    let path = temp("bad.fprog");
    std::fs::write(&path, format!("{ROBOT}let x = 1 mm + 1 N\n")).unwrap();
    path
}

#[test]
fn diagnostics_on_a_full_disk_keep_the_status() {
    let out = fprog()
        .arg("check")
        .arg(rejected_program())
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "rejected, not a panic");
    // An accepted program whose "ok" cannot be written: a failed write.
    let out = fprog()
        .args(["check", "programs/fig08_second_order.fprog"])
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(4));
}

#[test]
fn printed_output_on_a_full_disk_is_a_failed_write() {
    let out = fprog()
        .arg("run")
        .arg(printer(5))
        .stdout(full())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains("writing output: No space left on device") && !stderr.contains("panicked"),
        "{stderr}"
    );
}

#[test]
fn a_reader_that_goes_away_ends_the_output_quietly() {
    let mut child = fprog()
        .arg("run")
        .arg(printer(3000))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    for i in 0..3 {
        assert_eq!(lines.next().unwrap().unwrap(), format!("line {i}"));
    }
    drop(lines); // `| head -3`
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn a_directory_is_a_file_that_cannot_be_read() {
    for command in ["run", "check"] {
        let out = fprog().args([command, "programs"]).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(4), "{command}: {stderr}");
        assert!(
            stderr.contains("cannot read programs: it is a directory"),
            "{stderr}"
        );
    }
}

// ---------------------------------------------------------------- sources

/// The line and column of the first diagnostic of a rejected text.
fn first_error_at(text: &str) -> (String, usize, usize) {
    let r = fprog::check::check_source("t.fprog", text, &Default::default())
        .err()
        .expect("rejected");
    let d = &r.diags[0];
    let (line, col) = r.sources.line_col(d.span);
    (d.message.clone(), line, col)
}

#[test]
fn a_byte_order_mark_and_cr_line_ends_are_read() {
    let lf = format!("{ROBOT}let a = 1 mm\nlet b = a + 1 N\n");
    let (message, line, col) = first_error_at(&lf);
    assert_eq!((line, col), (3, 11), "{message}");
    for text in [
        format!("\u{feff}{lf}"),
        lf.replace('\n', "\r"),
        format!("\u{feff}{}", lf.replace('\n', "\r\n")),
    ] {
        assert_eq!(
            first_error_at(&text),
            (message.clone(), line, col),
            "{text:?}"
        );
    }
    // and a program with both runs
    let (_, printed) = run_ok(&format!(
        "\u{feff}{}",
        format!("{ROBOT}let a = 1 mm\nprint(a + 2 mm)\n").replace('\n', "\r")
    ));
    assert_eq!(printed, "3 mm\n");
}

#[test]
fn units_are_read_as_fprog_prints_them() {
    let (_, printed) = run_ok(&format!(
        "{ROBOT}let kp = 0.5 * 50/s / (2000 N/m)
assert(1 m/(N*s) * 0.0125 == kp, \"kp\")
print(kp)
print(2 /(m*s^2) * 1 m)
task t in base {{ z: force(1 N, stiffness: 2000 N/m, law: p, kp: 0.0125 m/(N*s)) }}
"
    ));
    assert_eq!(printed, "0.0125 m/(N*s)\n2/s^2\n");
    // the printed text of a rate reads back as the same rate
    let (_, printed) = run_ok(&format!(
        "{ROBOT}print(5000/s)\nassert(5000/s == 5 / 1 ms, \"rate\")\n"
    ));
    assert_eq!(printed, "5000/s\n");
}

// ---------------------------------------------------------------- runtime messages

#[test]
fn parameter_errors_carry_units() {
    use fprog::control::ParamError;
    use fprog::units::ParamMessage;
    let v = ParamError::VelocityAboveLimit {
        value: 3.0,
        limit: 0.5,
        rotational: false,
    };
    assert_eq!(
        ParamMessage(&v).to_string(),
        "velocity 3000 mm/s exceeds the axis's limit of 500 mm/s"
    );
    let w = ParamError::VelocityAboveLimit {
        value: 3.0,
        limit: 0.5,
        rotational: true,
    };
    assert_eq!(
        ParamMessage(&w).to_string(),
        "velocity 3 rad/s exceeds the axis's limit of 0.5 rad/s"
    );
    let c = ParamError::PoleTooFast {
        c: 5000.0,
        cycle: 0.002,
    };
    assert_eq!(
        ParamMessage(&c).to_string(),
        "c = 5000/s is too fast for a cycle of 2 ms (c * cycle must be below 1)"
    );
    // the core reports values; every message is worded here, as before the
    // core became a crate of its own
    for (e, message) in [
        (
            ParamError::NotFinite { name: "c" },
            "parameter `c` is not a finite number",
        ),
        (
            ParamError::NotPositive {
                name: "c",
                value: -1.0,
            },
            "parameter `c` must be positive, but is -1.0",
        ),
        (
            ParamError::Negative {
                name: "kd",
                value: -0.5,
            },
            "parameter `kd` must not be negative, but is -0.5",
        ),
        (
            ParamError::DelayTooLong {
                cycles: 70,
                max: 64,
            },
            "the sensor dead time of 70 cycles exceeds the 64 cycles the predictor models",
        ),
        (
            ParamError::ModelOverflow {
                omega: 1e200,
                zeta: 0.7,
            },
            "the position-loop model with servo_omega = 1e200/s and servo_zeta = 0.7 \
             overflows when discretised",
        ),
    ] {
        assert_eq!(ParamMessage(&e).to_string(), message);
    }
}

#[test]
fn state_names_parameters_in_the_language_with_units() {
    let (mut e, out, err) = crate::common::buffered_engine();
    for input in [
        ROBOT.trim(),
        "world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }",
        "task p in base { z: force(1 N, stiffness: 2000 N/m, a_max: 1 m/s^2) }",
        ":with p",
        "wait 10 ms",
        ":state",
    ] {
        e.input(input);
    }
    let state = String::from_utf8_lossy(&out.borrow()).into_owned();
    let errors = String::from_utf8_lossy(&err.borrow()).into_owned();
    assert!(errors.is_empty(), "{errors}");
    let z = state
        .lines()
        .find(|l| l.trim_start().starts_with("z "))
        .unwrap_or_else(|| panic!("{state}"));
    for part in [
        "f_des 1 N",
        "k_s 2000 N/m",
        "c 50/s",
        "filter second",
        "feedback servo_error",
        "law predictive",
        "a_max 1 m/s^2",
        "v_max 54.3656 mm/s",
    ] {
        assert!(z.contains(part), "`{part}` missing: {z}");
    }
    for debug in ["Second", "ServoError", "Predictive"] {
        assert!(!state.contains(debug), "Rust name {debug}: {state}");
    }
}

// ---------------------------------------------------------------- break, continue, %

#[test]
fn break_and_continue_leave_or_go_on_with_the_innermost_loop() {
    let (_, printed) = run_ok(&format!(
        "{ROBOT}let n = 0
while true {{
    n = n + 1
    if n == 3 {{ break }}
}}
print(n)
let odd = 0
for i in 0..10 {{
    if i % 2 == 0 {{ continue }}
    odd = odd + 1
}}
print(odd)
let k = 0
repeat 4 {{
    repeat 100 {{ break }}
    k = k + 1
}}
print(k)
fn first_over(limit) {{
    for i in 0..100 {{
        if i * i > limit {{ return i }}
    }}
    return -1
}}
print(first_over(50))
"
    ));
    assert_eq!(printed, "3\n5\n4\n8\n");
}

#[test]
fn break_inside_with_leaves_the_task() {
    let (trace, printed) = run_ok(&format!(
        "{ROBOT}world {{ spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }}
task p in base {{ z: force(1 N, stiffness: 2000 N/m) }}
repeat 3 {{
    with p {{
        wait 20 ms
        break
    }}
}}
wait 20 ms
print(\"after\")
"
    ));
    assert_eq!(printed, "after\n");
    let last = trace.axes.last().expect("cycles");
    assert_eq!(last.mode[2].name(), "position", "the task was left");
}

#[test]
fn remainder_has_the_dimension_of_its_operands_and_the_sign_of_the_divisor() {
    let (_, printed) = run_ok(&format!(
        "{ROBOT}print(370 deg % 360 deg)
print(-30 deg % 360 deg)
print(7 mm % 2 mm)
print(7 % -2)
print(1 + 7 % 4 * 2)
"
    ));
    assert_eq!(printed, "10 deg\n330 deg\n1 mm\n-1\n7\n");
}

#[test]
fn wrong_break_continue_and_remainder_are_refused() {
    let refused = |body: &str, needle: &str| {
        let r =
            fprog::check::check_source("t.fprog", &format!("{ROBOT}{body}"), &Default::default())
                .err()
                .unwrap_or_else(|| panic!("accepted: {body}"));
        let text = fprog::diag::render(
            &r.diags,
            &r.sources,
            fprog::diag::Style {
                color: false,
                width: 100,
            },
        );
        assert!(text.contains(needle), "{body}: {text}");
    };
    refused("break\n", "`break` outside a loop");
    refused("if true { continue }\n", "`continue` outside a loop");
    refused(
        "fn f() { break }\nrepeat 2 { f() }\n",
        "`break` outside a loop",
    );
    refused(
        "let x = 1 mm % 1 s\n",
        "cannot take the remainder of a length (m) and a time (s)",
    );
    refused(
        "let x = 1 mm % 0 mm\n",
        "the remainder of a division by zero",
    );
    refused("let break = 1\n", "keyword");
    // A zero known only at run time is a runtime error at its statement.
    let (_, message, line) = run_failing(&format!(
        "{ROBOT}fn rem(a, b) {{ return a % b }}\nlet z = 0 mm\nz = z * 2\nprint(rem(1 mm, z))\n"
    ));
    assert!(message.contains("division by zero"), "{message}");
    assert_eq!(line, 2);
}

/// A parameter error found when a task is activated points at the
/// declaration that set the value, with the `with` that activated it as
/// related information (before, it pointed at the `with` alone).
#[test]
fn a_parameter_error_points_at_the_declaration_that_set_the_value() {
    use fprog::interp::Failure;
    let program = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
let v = 0.5 m/s * (3 + time / 1 s)
task go in base {
    x: velocity(v)
}
wait 10 ms
with go {
    wait 10 ms
}
";
    let checked = fprog::check::check_source("test.fprog", program, &Default::default())
        .unwrap_or_else(|r| panic!("rejected: {:?}", r.diags));
    let mut trace = fprog::trace::Trace::default();
    let result =
        fprog::run::run_checked(&checked, &Default::default(), &mut trace, &mut Vec::new());
    let Err(Failure::Runtime { diag, sources, .. }) = result else {
        panic!("a runtime error expected: {result:?}");
    };
    assert!(
        diag.message
            .contains("velocity 1500 mm/s exceeds the axis's limit of 1000 mm/s"),
        "{}",
        diag.message
    );
    assert_eq!(sources.snippet(diag.span), "velocity(v)");
    assert_eq!(diag.related.len(), 1, "{:?}", diag.related);
    assert!(sources.snippet(diag.related[0].0).starts_with("with go"));
    assert_eq!(diag.related[0].1, "task `go` activated here");
}
