//! The REPL driven as a person would, through a pseudo-terminal: declare a
//! robot, a world and a task, run a step, read `:state`, make an error and
//! see the diagnostic, go on with the state kept, interrupt a long `wait`
//! with Ctrl-C, quit; and the history file written.

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rexpect::session::{spawn_command, PtySession};

const TIMEOUT_MS: u64 = 30_000;

const ROBOT: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)";
const WORLD: &str = "world { spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }";
const TASK: &str = "task press in base { z: force(2 N, stiffness: 2260 N/m) }";

/// A fresh directory for one test's history file.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-repl-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    dir
}

fn command(history: &PathBuf, args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fprog"));
    cmd.arg("repl")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("FPROG_HISTORY", history)
        .env("NO_COLOR", "1")
        .env("TERM", "xterm");
    cmd
}

fn spawn(history: &PathBuf, args: &[&str]) -> PtySession {
    let mut p = spawn_command(command(history, args), Some(TIMEOUT_MS)).expect("fprog repl starts");
    p.exp_string("fprog> ").expect("the first prompt");
    p
}

/// Sends one line and waits for `prompt` after it; returns what came
/// between. (While a line is typed, the editor redraws it after a carriage
/// return, prompt included; the first line feed is the line's end.)
fn enter_until(p: &mut PtySession, line: &str, prompt: &str) -> String {
    p.send_line(line).expect("the line is sent");
    p.exp_string("\n")
        .unwrap_or_else(|e| panic!("`{line}` was not taken: {e}"));
    p.exp_string(prompt)
        .unwrap_or_else(|e| panic!("no prompt after `{line}`: {e}"))
}

/// Sends one line and waits for the next prompt; returns what came between.
fn enter(p: &mut PtySession, line: &str) -> String {
    enter_until(p, line, "fprog> ")
}

/// The number before ` N` on a line of its own in `text`.
fn newtons(text: &str) -> f64 {
    text.lines()
        .filter_map(|l| l.trim().strip_suffix(" N"))
        .find_map(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no force in {text:?}"))
}

#[test]
fn a_session_step_state_error_and_on() {
    let dir = temp_dir("session");
    let history = dir.join("history");
    let mut p = spawn(&history, &[]);
    enter(&mut p, ROBOT);
    enter(&mut p, WORLD);
    enter(&mut p, TASK);
    enter(&mut p, "let k = 3 N");
    let out = enter(&mut p, "with press { wait 300 ms }");
    assert!(!out.contains("error"), "{out}");

    let out = enter(&mut p, "force.z");
    let f = newtons(&out);
    assert!((f - 2.0).abs() < 0.2, "force after 300 ms: {f} N");

    let out = enter(&mut p, ":state");
    assert!(out.contains("t = 0.30"), "{out}");
    assert!(
        out.contains("wrench (base): force (0.000, 0.000, "),
        "{out}"
    );
    assert!(out.contains("z  position"), "{out}");

    // a unit error: the diagnostic points into the input, nothing runs
    let out = enter(&mut p, "k + 2 mm");
    assert!(
        out.contains("cannot add a force (N) and a length (m)"),
        "{out}"
    );
    assert!(out.contains("<input 7>:1:"), "{out}");
    assert!(out.contains("k + 2 mm"), "{out}");

    // the state is kept: the variable, the time and the task
    let out = enter(&mut p, "k * 2");
    assert!((newtons(&out) - 6.0).abs() < 1e-9, "{out}");
    let out = enter(&mut p, ":state");
    assert!(out.contains("t = 0.30"), "the error moved the robot: {out}");

    // an input over several lines, then a set point change and a switch
    enter_until(&mut p, "with press {", "...> ");
    enter_until(&mut p, "press.z.setpoint = 4 N", "...> ");
    enter_until(&mut p, "wait 500 ms", "...> ");
    let out = enter(&mut p, "}");
    assert!(!out.contains("error"), "{out}");
    let f = newtons(&enter(&mut p, "force.z"));
    assert!(
        (f - 4.0).abs() < 0.3,
        "force after the set point change: {f} N"
    );
    let out = enter(
        &mut p,
        "switch press.z to impedance(k_rel: 1, bias: 4 N, stiffness: 2260 N/m)",
    );
    assert!(!out.contains("error"), "{out}");
    let out = enter(&mut p, "with press { wait 200 ms }");
    assert!(!out.contains("error"), "{out}");
    let out = enter(&mut p, ":state");
    assert!(out.contains("t = 1.00"), "{out}");

    p.send_line(":quit").expect("sent");
    p.exp_eof().expect("the REPL leaves");
    let written = std::fs::read_to_string(&history).expect("the history file is written");
    assert!(written.contains("k * 2"), "{written}");
    assert!(written.contains(":state"), "{written}");
    assert!(written.contains("press.z.setpoint = 4 N"), "{written}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ctrl_c_halts_a_long_wait_and_the_prompt_comes_back() {
    let dir = temp_dir("interrupt");
    let history = dir.join("history");
    let mut p = spawn(&history, &[]);
    enter(&mut p, ROBOT);
    enter(&mut p, WORLD);
    enter(&mut p, TASK);
    p.send_line("with press { wait 60 s }").expect("sent");
    std::thread::sleep(Duration::from_millis(500));
    let start = Instant::now();
    p.send_control('c').expect("Ctrl-C is sent");
    let (_, line) = p
        .exp_regex(r"interrupted at t = [0-9.]+ s; the robot was halted")
        .expect("the interrupt is reported");
    p.exp_string("fprog> ").expect("the prompt is back");
    let took = start.elapsed();
    assert!(took < Duration::from_secs(5), "took {took:?}");
    let t: f64 = line
        .trim_start_matches("interrupted at t = ")
        .split(' ')
        .next()
        .and_then(|n| n.parse().ok())
        .expect("a time");
    // simulated time follows the wall clock at a terminal
    assert!(t > 0.2 && t < 5.0, "interrupted at {t} s");

    // the REPL goes on, the robot at rest where it was
    let out = enter(&mut p, ":state");
    assert!(out.contains("wrench (base): force"), "{out}");
    let out = enter(&mut p, "time");
    assert!(out.contains(" ms\r") || out.contains(" s\r"), "{out}");

    // Ctrl-C at the prompt discards the line; Ctrl-D leaves
    p.send("let unfinished = (").expect("sent");
    p.flush().expect("sent");
    p.send_control('c').expect("sent");
    p.exp_string("\n").expect("the line is dropped");
    p.exp_string("fprog> ").expect("a fresh prompt");
    p.send_control('d').expect("sent");
    p.exp_eof().expect("Ctrl-D leaves");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_program_loaded_first() {
    let dir = temp_dir("load");
    let history = dir.join("history");
    let mut p = spawn(&history, &["programs/press_and_comply.fprog"]);
    let f = newtons(&enter(&mut p, "force.z"));
    assert!((f - 6.0).abs() < 0.1, "force after the program: {f} N");
    let out = enter(&mut p, ":state");
    assert!(out.contains("active task:   none"), "{out}");
    assert!(
        out.contains("wrench (base): force (0.000, 0.000, 6.0"),
        "{out}"
    );
    p.send_line(":quit").expect("sent");
    p.exp_eof().expect("the REPL leaves");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn works_without_a_terminal() {
    let dir = temp_dir("piped");
    let history = dir.join("history");
    let mut child = command(&history, &[])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fprog repl starts");
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        writeln!(stdin, ":state\nlet d = 2 mm\nd * 3\nd + 1 N").expect("written");
    }
    let out = child.wait_with_output().expect("it ends");
    assert!(out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stdout.contains("no robot declared"), "{stdout}");
    assert!(stdout.contains("6 mm"), "{stdout}");
    assert!(
        stderr.contains("cannot add a length (m) and a force (N)"),
        "{stderr}"
    );
    assert!(
        !stdout.contains("fprog> "),
        "prompts without a terminal: {stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tab_completes_declared_names_and_axes() {
    let dir = temp_dir("complete");
    let history = dir.join("history");
    let mut p = spawn(&history, &[]);
    enter(&mut p, ROBOT);
    enter(&mut p, TASK);
    enter(&mut p, "let depth_limit = 3 mm");
    // `dep` + Tab completes to the declared name
    p.send("dep\t").expect("sent");
    p.flush().expect("sent");
    p.exp_string("depth_limit").expect("the name completed");
    let out = enter(&mut p, "");
    assert!(out.contains("3 mm"), "{out}");
    // `press.r` + Tab lists the rotational axes
    p.send("press.r\t\t").expect("sent");
    p.flush().expect("sent");
    p.exp_regex(r"rx\s+ry\s+rz").expect("the axes listed");
    // the line is drawn again under the list; Ctrl-C then drops it
    p.exp_string("fprog> press.r").expect("the line again");
    p.send_control('c').expect("sent");
    p.exp_string("\n").expect("the line is dropped");
    p.exp_string("fprog> ").expect("a fresh prompt");
    p.send_line(":quit").expect("sent");
    p.exp_eof().expect("the REPL leaves");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trace_recorded_and_a_plot_drawn() {
    let dir = temp_dir("trace");
    let history = dir.join("history");
    let mcap = dir.join("run.mcap");
    let png = dir.join("last.png");
    let mut p = spawn(&history, &[]);
    enter(&mut p, ROBOT);
    enter(&mut p, WORLD);
    enter(&mut p, TASK);
    let out = enter(&mut p, &format!(":trace start {}", mcap.display()));
    assert!(out.contains("tracing to"), "{out}");
    enter(&mut p, "with press { wait 200 ms }");
    let out = enter(&mut p, ":trace stop");
    assert!(out.contains("cycles)"), "{out}");
    let out = enter(&mut p, &format!(":plot {}", png.display()));
    assert!(out.contains("wrote"), "{out}");
    p.send_line(":quit").expect("sent");
    p.exp_eof().expect("the REPL leaves");

    let summary = Command::new(env!("CARGO_BIN_EXE_fprog"))
        .arg("trace")
        .arg(&mcap)
        .output()
        .expect("fprog trace runs");
    assert!(summary.status.success(), "{summary:?}");
    let text = String::from_utf8_lossy(&summary.stdout);
    assert!(text.contains("/fprog/axes"), "{text}");
    let picture = std::fs::metadata(&png).expect("the plot is written");
    assert!(picture.len() > 1000, "a plot of {} bytes", picture.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn history_is_kept_across_sessions() {
    let dir = temp_dir("history");
    let history = dir.join("history");
    let mut p = spawn(&history, &[]);
    enter(&mut p, "let remembered = 42 mm");
    p.send_line(":quit").expect("sent");
    p.exp_eof().expect("the REPL leaves");

    let mut p = spawn(&history, &[]);
    // Up arrow twice: `:quit`, then the `let` of the last session
    p.send("\x1b[A\x1b[A").expect("sent");
    p.flush().expect("sent");
    p.exp_string("let remembered = 42 mm")
        .expect("the last session's input comes back");
    let out = enter(&mut p, "");
    assert!(!out.contains("error"), "{out}");
    let out = enter(&mut p, "remembered * 2");
    assert!(out.contains("84 mm"), "{out}");
    p.send_control('d').expect("sent");
    p.exp_eof().expect("Ctrl-D leaves");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lines_typed_ahead_all_run() {
    let dir = temp_dir("typeahead");
    let mut p = spawn(&dir.join("history"), &[]);
    // Three lines in one write, as a fast typist or a paste without
    // bracketed paste delivers them: the editor must keep what it read past
    // the first line.
    p.send("let a = 2 N\nlet b = a * 3\nb + 1 N\n")
        .expect("the lines are sent");
    p.exp_string("7 N")
        .expect("the third line ran, after the first two");
    p.send_line(":quit").expect(":quit is sent");
    p.exp_eof().expect("the REPL ends");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_pasted_block_shows_its_last_value() {
    let (mut e, out, err) = crate::common::buffered_engine();
    e.input("let d = 2 mm\nlet e = d * 3\ne + 1 mm");
    assert_eq!(String::from_utf8_lossy(&out.borrow()), "7 mm\n");
    assert!(err.borrow().is_empty());
}

/// A declaration the checker accepted but the input never reached (a
/// runtime error stopped it first) is not there in later inputs: a clear
/// error, not another task of the checker's numbering.
#[test]
fn a_declaration_an_input_did_not_reach_is_not_declared() {
    let (mut e, _out, err) = crate::common::buffered_engine();
    e.input("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)");
    e.input("task a in base { z: velocity(1 mm/s) }");
    e.input(
        "let s = 2 m/s + force.z * 0 m/(N*s)\nmove lin to trans(0 mm, 0 mm, 1 mm) speed s\ntask b in base { z: velocity(2 mm/s) }",
    );
    let first = String::from_utf8_lossy(&err.borrow()).to_string();
    assert!(first.contains("beyond the robot's limit"), "{first}");
    e.input("with b { wait 10 ms }");
    let second = String::from_utf8_lossy(&err.borrow()).to_string();
    assert!(
        second.contains("`b` is not declared: its declaration did not run"),
        "{second}"
    );
    e.input("with a { wait 10 ms }\nprint(a.z.setpoint)");
    let out = String::from_utf8_lossy(&_out.borrow()).to_string();
    assert!(out.contains("1 mm/s"), "{out}");
}

/// `:trace start` and `:plot` refuse to write over a file the session
/// loaded, or a module it uses (found as the same file by another name):
/// the file stays as it was, and another path still works.
#[test]
fn a_trace_or_a_plot_never_overwrites_a_loaded_source() {
    let dir = temp_dir("guard");
    let module = dir.join("moves.fprog");
    std::fs::write(
        &module,
        "fn nudge() { move lin to trans(0 mm, 0 mm, 1 mm) }\n",
    )
    .unwrap();
    let program = dir.join("cell.fprog");
    let text = "use moves\nrobot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nnudge()\n";
    std::fs::write(&program, text).unwrap();
    let (mut e, out, err) = crate::common::buffered_engine();
    e.load(&program);
    assert!(
        err.borrow().is_empty(),
        "{}",
        String::from_utf8_lossy(&err.borrow())
    );
    // the program under its own name and by another; the module
    let other_name = dir.join(".").join("cell.fprog");
    for (command, path) in [
        ("trace start", &program),
        ("plot", &other_name),
        ("trace start", &module),
        ("plot", &module),
    ] {
        err.borrow_mut().clear();
        e.input(&format!(":{command} {}", path.display()));
        let said = String::from_utf8_lossy(&err.borrow()).to_string();
        assert!(
            said.contains("a source file; give it a file of its own"),
            "{command}: {said}"
        );
    }
    assert_eq!(std::fs::read_to_string(&program).unwrap(), text);
    assert!(std::fs::read_to_string(&module)
        .unwrap()
        .starts_with("fn nudge()"));
    let trace = dir.join("out.mcap");
    e.input(&format!(":trace start {}", trace.display()));
    e.input("nudge()");
    e.input(":trace stop");
    let said = String::from_utf8_lossy(&out.borrow()).to_string();
    assert!(said.contains("wrote"), "{said}");
    assert!(std::fs::metadata(&trace).unwrap().len() > 0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Under `:with`, a switch in an `if` is one that may or may not have run
/// when the input is checked; once it ran (or did not), the next input
/// knows which: the axis has the one controller the run left it with.
/// Before, every later read or assignment of the axis's set point was
/// refused ("may be under force or velocity control") until `:end`.
#[test]
fn a_switch_that_ran_or_not_leaves_one_controller_for_the_next_input() {
    let (mut e, out, err) = crate::common::buffered_engine();
    e.input("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nworld { spring(axis: z, at: 0 mm, stiffness: 1000 N/m) }\ntask t in base { z: force(3 N, stiffness: 1000 N/m) }");
    e.input(":with t");
    e.input("if time > 1 s { switch t.z to velocity(1 mm/s) }");
    e.input("t.z.setpoint");
    e.input("t.z.setpoint = 2 N");
    e.input("t.z.setpoint");
    e.input("wait 1500 ms\nif time > 1 s { switch t.z to velocity(1 mm/s) }");
    e.input("t.z.setpoint + 1 mm/s");
    let errors = String::from_utf8_lossy(&err.borrow()).to_string();
    assert!(errors.is_empty(), "{errors}");
    assert_eq!(String::from_utf8_lossy(&out.borrow()), "3 N\n2 N\n2 mm/s\n");
    // within one input the switch may still not have run: refused
    e.input("if time > 5 s { switch t.z to force(2 N, stiffness: 1000 N/m) }\nprint(t.z.setpoint)");
    let errors = String::from_utf8_lossy(&err.borrow()).to_string();
    assert!(errors.contains("has no single unit here"), "{errors}");
}
