//! The command line as a user meets it: exit codes, diagnostics on stderr,
//! and traces that stay readable when a run is interrupted or killed.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn fprog() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fprog"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Writes `source` to `NAME.fprog` and runs it with `--trace NAME.mcap`;
/// the output and the trace's path.
fn run_traced(name: &str, source: &str) -> (std::process::Output, PathBuf) {
    let program = temp(&format!("{name}.fprog"));
    std::fs::write(&program, source).unwrap();
    let trace = temp(&format!("{name}.mcap"));
    let out = fprog()
        .args([
            "run",
            program.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    (out, trace)
}

/// Starts `fprog run PROGRAM --trace TRACE` in the background.
/// Waits until the trace a run writes holds `bytes`: some chunks are
/// complete, and the run (an hour of simulated time, stopped at the trace
/// size bound after about 2860 s) is far from its end. A fixed sleep
/// instead raced the simulation, which records faster than 2000× real
/// time.
fn wait_for_trace(trace: &std::path::Path, bytes: u64) {
    let start = Instant::now();
    while std::fs::metadata(trace).map_or(0, |m| m.len()) < bytes {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no trace written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn spawn_long_run(
    program: &std::path::Path,
    trace: &std::path::Path,
    stderr: Stdio,
) -> std::process::Child {
    fprog()
        .args([
            "run",
            program.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap()
}

const LONG: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
world {
    spring(axis: z, at: 0 mm, stiffness: 1000 N/m)
}
task press in base {
    z: force(1 N, stiffness: 1000 N/m)
}
with press {
    wait 3600 s
}
";

#[test]
fn exit_codes() {
    let status = |args: &[&str]| fprog().args(args).output().unwrap().status.code();
    assert_eq!(
        status(&["check", "programs/fig08_second_order.fprog"]),
        Some(0)
    );
    assert_eq!(
        status(&["run", "programs/fig08_second_order.fprog"]),
        Some(0)
    );
    assert_eq!(
        status(&["check", "tests/fixtures/bad_units.fprog"]),
        Some(1)
    );
    assert_eq!(status(&["run", "tests/fixtures/bad_units.fprog"]), Some(1));
    // a device takes a trace too (it cannot be truncated, and need not be)
    assert_eq!(
        status(&[
            "run",
            "programs/fig08_second_order.fprog",
            "--trace",
            "/dev/null"
        ]),
        Some(0)
    );
    assert_eq!(status(&["run", "no/such/file.fprog"]), Some(4));
    assert_eq!(status(&["check", "no/such/file.fprog"]), Some(4));
    assert_eq!(status(&["frobnicate"]), Some(2));
    assert_eq!(status(&["trace", "no/such/trace.mcap"]), Some(4));
    let failing = temp("failing.fprog");
    std::fs::write(&failing, "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 10 ms\nassert(time > 1 s, \"too early\")\n").unwrap();
    let out = fprog()
        .args(["run", failing.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("assertion failed: too early (at t = 0.010 s)"),
        "{stderr}"
    );
}

#[test]
fn a_rejected_program_names_the_place() {
    let out = fprog()
        .args(["check", "tests/fixtures/bad_units.fprog"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bad_units.fprog:5:14"), "{stderr}");
    assert!(
        stderr.contains("expects a force (N), found a length (m)"),
        "{stderr}"
    );
}

#[test]
fn ctrl_c_halts_the_robot_and_finishes_the_trace() {
    // SIGTERM and SIGHUP (`timeout`, `kill`, a closed terminal) as Ctrl-C.
    for signal in ["INT", "TERM", "HUP"] {
        let program = temp(&format!("long-{signal}.fprog"));
        std::fs::write(&program, LONG).unwrap();
        let trace = temp(&format!("interrupted-{signal}.mcap"));
        let child = spawn_long_run(&program, &trace, Stdio::piped());
        wait_for_trace(&trace, 200_000);
        let kill = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let start = Instant::now();
        let out = child.wait_with_output().unwrap();
        assert!(start.elapsed() < Duration::from_secs(20));
        assert_eq!(
            out.status.code(),
            Some(130),
            "SIG{signal}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let t = fprog::trace::read(&trace).expect("the trace is readable");
        assert!(t.truncated.is_none(), "SIG{signal}: {:?}", t.truncated);
        assert_eq!(
            t.meta(fprog::trace::meta::FINAL, "outcome"),
            Some("interrupted")
        );
        assert!(t.axes.len() > 100, "{} cycles", t.axes.len());
        assert!(t.axes.last().unwrap().t < 3600.0, "it did not stop early");
        let _ = std::fs::remove_file(&trace);
    }
}

#[test]
fn a_killed_run_leaves_every_completed_chunk_readable() {
    let program = temp("long2.fprog");
    std::fs::write(&program, LONG).unwrap();
    let trace = temp("killed.mcap");
    let mut child = spawn_long_run(&program, &trace, Stdio::null());
    wait_for_trace(&trace, 200_000);
    child.kill().unwrap(); // SIGKILL: no chance to finish the file
    child.wait().unwrap();
    let t = fprog::trace::read(&trace).expect("readable up to the last complete chunk");
    assert!(
        t.truncated.is_some(),
        "a killed run cannot have finished its file"
    );
    assert!(t.axes.len() > 100, "{} cycles recovered", t.axes.len());
    for w in t.axes.windows(2) {
        assert!(
            (w[1].t - w[0].t - 0.002).abs() < 1e-9,
            "a gap at {}",
            w[0].t
        );
    }
    let _ = std::fs::remove_file(&trace);
}

#[test]
fn a_fault_halts_the_robot_to_rest_within_its_limits() {
    // the spring is out of reach: the force axis runs after its set point
    // until max_correction, faults, and must then come to rest bumplessly
    let (out, trace) = run_traced(
        "runaway",
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
world {
    spring(axis: z, at: 500 mm, stiffness: 1000 N/m)
}
task press in base {
    z: force(5 N, stiffness: 1000 N/m, a_max: 0.5 m/s^2, max_correction: 20 mm)
}
with press {
    wait 10 s
}
",
    );
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("axis z of task `press` faulted"),
        "{stderr}"
    );
    assert!(stderr.contains("max_correction 20 mm"), "{stderr}");
    assert!(
        stderr.contains("a force-controlled axis that loses contact"),
        "{stderr}"
    );
    let t = fprog::trace::read(&trace).unwrap();
    let last = t.axes.last().unwrap();
    let before = &t.axes[t.axes.len() - 2];
    // the last cycle is the one in which the corrective velocity reached 0:
    // its increment is half the last one, at most a_max T^2 / 2
    let last_step = (last.p_cor[2] - before.p_cor[2]).abs();
    assert!(
        last_step <= 0.5 * 0.5 * 0.002 * 0.002 + 1e-12,
        "still moving: {last_step}"
    );
    for w in t.axes.windows(3) {
        let a = (w[2].p_cor[2] - 2.0 * w[1].p_cor[2] + w[0].p_cor[2]) / (0.002 * 0.002);
        assert!(
            a.abs() <= 0.5 * 1.0001 + 1e-6,
            "acceleration {a} at {}",
            w[1].t
        );
    }
    let stop = last.p_cor[2];
    assert!(stop > 0.020 && stop < 0.022, "stopped at {stop}");
}

#[test]
fn a_computed_overflow_is_a_runtime_error_at_its_expression() {
    // 1e308 N/m * 6 is infinite: it must stop the program where it is
    // computed, not reach the world and turn the measured force into NaN
    let (out, trace) = run_traced(
        "overflow",
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
world {
    spring(axis: z, at: 0 mm, stiffness: 2260 N/m)
}
task press in base { z: force(5 N, stiffness: 2260 N/m) }
with press {
    wait 300 ms
    world.spring.stiffness = 1e308 N/m * (1 + force.z / 1 N)
    wait 100 ms
}
",
    );
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("not a finite number"), "{stderr}");
    assert!(stderr.contains("overflow.fprog:8:30"), "{stderr}");
    assert!(!stderr.contains("trace failed"), "{stderr}");
    let t = fprog::trace::read(&trace).unwrap();
    // the run stopped at the assignment, not after the second wait; the
    // trace is whole and finite
    let last = t.axes.last().unwrap();
    assert!(last.t > 0.299 && last.t < 0.35, "last cycle at {}", last.t);
    assert!(t
        .axes
        .iter()
        .all(|a| a.f_act.iter().chain(&a.p_des).all(|x| x.is_finite())));
}

#[test]
fn an_infinite_contact_force_stops_the_run_with_the_trace_finite() {
    // every value is finite, but 1e10 N/m pressed 1e300 m deep is not: the
    // reading must not reach the trace (it lost the run to "the trace failed")
    let (out, trace) = run_traced(
        "infinite_force",
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
world { spring(axis: z, at: 0 mm, stiffness: 1e10 N/m) }
task t in base { z: velocity(0 m/s) }
with t {
    wait 10 ms
    let k = 1 + force.z / 1 N
    world.spring.at = -1e300 m * k
    wait 100 ms
}
",
    );
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("the simulation diverged"), "{stderr}");
    assert!(!stderr.contains("trace failed"), "{stderr}");
    let t = fprog::trace::read(&trace).unwrap();
    assert!(t.axes.len() >= 5, "{} cycles", t.axes.len());
    assert!(t.axes.iter().all(|a| a.f_act.iter().all(|x| x.is_finite())));
}

#[test]
fn trace_and_plot_refuse_bad_output_and_options_clearly() {
    let trace = temp("bad-output.mcap");
    let status = fprog()
        .args(["run", "programs/fig08_second_order.fprog", "--trace"])
        .arg(&trace)
        .output()
        .unwrap()
        .status;
    assert!(status.success());
    let run = |args: &[&str]| {
        let out = fprog().args(args).output().unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let path = trace.to_str().unwrap();
    // A full disk under the summary is an error that says so, not a panic.
    let out = fprog()
        .args(["trace", path])
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(
        stderr.contains("error: writing output: No space left on device")
            && !stderr.contains("panicked"),
        "{stderr}"
    );
    // A channel name not in the contract is a wrong command line.
    let (code, stderr) = run(&["trace", path, "--csv", "/fprog/nope"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("unknown channel `/fprog/nope`"), "{stderr}");
    // A plot into a missing directory names the cause, once.
    let missing = temp("no/such/dir/plot.png");
    let (code, stderr) = run(&["plot", path, "-o", missing.to_str().unwrap()]);
    assert_eq!(code, Some(4), "{stderr}");
    assert!(
        stderr.contains("plot.png: cannot write it: No such file or directory")
            && !stderr.contains("backend error")
            && !stderr.contains("plot: plot:"),
        "{stderr}"
    );
    for last in ["--last=-1", "--last=0", "--last=NaN", "--last=inf"] {
        let (code, stderr) = run(&["plot", path, "-o", temp("last.png").to_str().unwrap(), last]);
        assert_eq!(code, Some(2), "{last}: {stderr}");
        assert!(
            stderr.contains("--last takes a positive number of seconds"),
            "{stderr}"
        );
    }
}

#[test]
fn a_trace_over_the_program_itself_is_refused() {
    let program = temp("self.fprog");
    let source = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 10 ms\n";
    std::fs::write(&program, source).unwrap();
    // The same file under another name, as a typo or tab completion makes it.
    let other_name = program.parent().unwrap().join(".").join("self.fprog");
    let out = fprog()
        .arg("run")
        .arg(&program)
        .arg("--trace")
        .arg(&other_name)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is the program itself"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&program).unwrap(), source);
}

/// Runs `fprog ARGS` in `dir`: its exit code and standard error.
fn fprog_in(dir: &std::path::Path, args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A fresh directory `NAME` with a program `main.fprog` that uses the
/// module `m1.fprog`; their texts.
fn program_with_module(name: &str) -> (PathBuf, String, String) {
    let dir = temp(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let main = "use m1\nrobot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 10 ms\n";
    let module = "let k = 2260 N/m\n";
    std::fs::write(dir.join("main.fprog"), main).unwrap();
    std::fs::write(dir.join("m1.fprog"), module).unwrap();
    (dir, main.into(), module.into())
}

#[test]
fn a_trace_over_a_module_or_a_link_to_the_program_is_refused() {
    let (dir, main, module) = program_with_module("sources");
    let (code, stderr) = fprog_in(&dir, &["run", "main.fprog", "--trace", "m1.fprog"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("a source file of the program"), "{stderr}");
    assert!(stderr.contains("no trace was written"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("m1.fprog")).unwrap(),
        module
    );
    // The module by another name, through a symbolic link to its folder.
    std::os::unix::fs::symlink(&dir, dir.join("again")).unwrap();
    let (code, stderr) = fprog_in(&dir, &["run", "main.fprog", "--trace", "again/m1.fprog"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("m1.fprog")).unwrap(),
        module
    );
    // A hard link to the program: the same file under another name.
    std::fs::hard_link(dir.join("main.fprog"), dir.join("hard.fprog")).unwrap();
    let (code, stderr) = fprog_in(&dir, &["run", "hard.fprog", "--trace", "main.fprog"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("is the program itself"), "{stderr}");
    let (code, stderr) = fprog_in(&dir, &["run", "main.fprog", "--trace", "hard.fprog"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("main.fprog")).unwrap(),
        main
    );
    // A file of its own is written.
    let (code, stderr) = fprog_in(&dir, &["run", "main.fprog", "--trace", "out.mcap"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(fprog::trace::read(&dir.join("out.mcap")).is_ok());
}

#[test]
fn a_plot_or_a_report_over_its_own_input_is_refused() {
    let (dir, main, _) = program_with_module("outputs");
    let (code, stderr) = fprog_in(&dir, &["run", "main.fprog", "--trace", "t.mcap"]);
    assert_eq!(code, Some(0), "{stderr}");
    let trace = std::fs::read(dir.join("t.mcap")).unwrap();
    std::fs::hard_link(dir.join("t.mcap"), dir.join("t.svg")).unwrap();
    for out in ["t.mcap", "t.svg"] {
        let (code, stderr) = fprog_in(&dir, &["plot", "t.mcap", "-o", out]);
        assert_eq!(code, Some(2), "{out}: {stderr}");
        assert!(stderr.contains("is the trace"), "{stderr}");
        assert_eq!(std::fs::read(dir.join("t.mcap")).unwrap(), trace);
    }
    let (code, stderr) = fprog_in(&dir, &["test", "main.fprog", "--junit", "main.fprog"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("is the program"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("main.fprog")).unwrap(),
        main
    );
}

#[test]
fn a_golden_trace_over_a_module_is_not_blessed() {
    let (dir, _, module) = program_with_module("bless");
    // `--golden .` makes the golden trace of m1.fprog ./m1.mcap; make that
    // the module under another name.
    std::fs::hard_link(dir.join("m1.fprog"), dir.join("main.mcap")).unwrap();
    let (code, stderr) = fprog_in(&dir, &["test", "--bless", "--golden", ".", "main.fprog"]);
    assert_ne!(code, Some(0), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(dir.join("m1.fprog")).unwrap(),
        module
    );
}

#[test]
fn a_refused_run_writes_no_trace_and_says_the_file_there_is_older() {
    let dir = temp("refused");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let good = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 10 ms\n";
    let bad = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 10 mm\n";
    std::fs::write(dir.join("good.fprog"), good).unwrap();
    std::fs::write(dir.join("bad.fprog"), bad).unwrap();
    // No file there: none is made.
    let (code, stderr) = fprog_in(&dir, &["run", "bad.fprog", "--trace", "t.mcap"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("no trace was written (t.mcap was not created)"),
        "{stderr}"
    );
    assert!(
        !dir.join("t.mcap").exists(),
        "a trace of a run that never started"
    );
    // An older trace there: left as it was, and named as not this run's.
    let (code, stderr) = fprog_in(&dir, &["run", "good.fprog", "--trace", "t.mcap"]);
    assert_eq!(code, Some(0), "{stderr}");
    let older = std::fs::read(dir.join("t.mcap")).unwrap();
    let (code, stderr) = fprog_in(&dir, &["run", "bad.fprog", "--trace", "t.mcap"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "no trace was written: t.mcap is left as it was, from before this run (not a trace of it)"
        ),
        "{stderr}"
    );
    assert_eq!(std::fs::read(dir.join("t.mcap")).unwrap(), older);
    // A usage error before the check says the same.
    let (code, stderr) = fprog_in(&dir, &["run", "good.fprog", "--trace", "good.fprog"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("no trace was written: good.fprog is left as it was"),
        "{stderr}"
    );
}

/// The help of a `max_correction` fault names the likely cause for the
/// axis's controller: a velocity axis has no contact to lose.
#[test]
fn a_velocity_axis_beyond_max_correction_is_not_told_it_lost_contact() {
    let (out, _) = run_traced(
        "velocity-runaway",
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
task slide in base {
    x: velocity(100 mm/s, a_max: 1 m/s^2)
}
with slide {
    wait 1 s
}
",
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("axis x of task `slide` faulted"),
        "{stderr}"
    );
    assert!(
        stderr.contains("a velocity-controlled axis corrects the path"),
        "{stderr}"
    );
    assert!(!stderr.contains("loses contact"), "{stderr}");
}

/// A program (or a module) that is not UTF-8 text is rejected as such,
/// at its first bad byte, with exit 1: it was read, so it is no read error.
#[test]
fn a_program_that_is_not_utf8_is_rejected_at_its_first_bad_byte() {
    let program = temp("latin1.fprog");
    std::fs::write(
        &program,
        b"robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n// \xe9t\xe9\nwait 1 s\n",
    )
    .unwrap();
    for command in ["check", "run"] {
        let out = fprog().arg(command).arg(&program).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{command}: {stderr}");
        assert!(
            stderr.contains("latin1.fprog is not UTF-8 text: byte 0xe9 at line 2")
                && stderr.contains("latin1.fprog:2:4"),
            "{command}: {stderr}"
        );
    }
    let dir = temp("latin1-module");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("m.fprog"), b"// \xe9\n").unwrap();
    std::fs::write(dir.join("main.fprog"), "use m\n").unwrap();
    let out = fprog()
        .arg("check")
        .arg(dir.join("main.fprog"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("module `m` (")
            && stderr.contains("is not UTF-8 text: byte 0xe9 at line 1"),
        "{stderr}"
    );
}

/// `fprog check n.fprog` (a bare file name) lists the modules beside it
/// when one is missing, as `./n.fprog` does; it said "there are no modules
/// beside this file" (the folder of a bare name is empty, and reading it
/// failed).
#[test]
fn a_missing_module_of_a_bare_file_name_lists_those_beside_it() {
    let dir = std::env::temp_dir().join(format!("fprog-bare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mymod.fprog"), "let m = 1\n").unwrap();
    std::fs::write(dir.join("n.fprog"), "use mymodd\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args(["check", "n.fprog"])
        .current_dir(&dir)
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("did you mean `mymod`? modules beside this file: mymod, n"),
        "{stderr}"
    );
}
