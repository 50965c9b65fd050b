//! The REPL without its terminal: one [`Engine`] holds a checking
//! [`Session`] and an [`Interpreter`] on the simulated robot, and takes
//! complete inputs (statements or `:commands`) one at a time.
//!
//! Invariants: each input is checked in the context of every input accepted
//! before it and runs at once; a rejected input changes nothing, and a
//! runtime error or an interrupt halts the robot (bumplessly, by the
//! interpreter) but keeps its pose, the active tasks and the variables.
//! Simulated time advances only while an input runs. The checker's context
//! after an input that failed at run time includes that input's
//! declarations, also those after the failing statement (they were checked,
//! not run).

use std::cell::RefCell;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::complete::{Vocabulary, COMMANDS};
use super::observe::{Recent, ReplObserver, Shared};
use crate::check::{self, Session};
use crate::diag::{self, Diag, Style};
use crate::interp::{Interpreter, Stop};
use crate::sim::target::Simulator;
use crate::syntax::span::{FileId, SourceMap};
use crate::target::Pacing;
use crate::trace;

/// How many seconds of motion `:plot` shows.
pub const PLOT_WINDOW: f64 = 10.0;

/// Where the REPL writes: a standard stream, or a buffer (tests).
#[derive(Clone, Debug)]
pub enum Sink {
    /// Standard output.
    Stdout,
    /// Standard error.
    Stderr,
    /// A shared buffer.
    Buffer(Rc<RefCell<Vec<u8>>>),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Sink::Stdout => std::io::stdout().write(buf),
            Sink::Stderr => std::io::stderr().write(buf),
            Sink::Buffer(b) => b.borrow_mut().write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Sink::Stdout => std::io::stdout().flush(),
            Sink::Stderr => std::io::stderr().flush(),
            Sink::Buffer(_) => Ok(()),
        }
    }
}

/// What the REPL does after an input.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Flow {
    /// Read the next input.
    Continue,
    /// Leave (`:quit`).
    Quit,
}

/// The interrupt flag of the interpreter currently running, for a Ctrl-C
/// handler installed once per process (`:reset` makes a new interpreter
/// with a new flag).
pub type InterruptSlot = Arc<Mutex<Arc<AtomicBool>>>;

/// The trace being recorded by `:trace start`.
#[derive(Debug)]
struct Tracing {
    path: PathBuf,
}

/// The REPL's state: checker session, interpreter, recent motion, trace.
pub struct Engine {
    options: check::Options,
    style: Style,
    out: Sink,
    err: Sink,
    session: Session,
    interp: Interpreter<'static>,
    recent: Shared,
    /// Whether the simulated robot keeps to the wall clock.
    pacing: Arc<Pacing>,
    slot: InterruptSlot,
    inputs: usize,
    tracing: Option<Tracing>,
    /// The files loaded (`fprog repl FILE`, `:load`): a trace or a plot
    /// must not overwrite one, nor a module they use.
    loaded: Vec<PathBuf>,
}

impl Engine {
    /// A REPL with nothing declared, writing values to `out` and
    /// diagnostics to `err`, rendered in `style`.
    pub fn new(options: check::Options, style: Style, out: Sink, err: Sink) -> Engine {
        let recent: Shared = Rc::new(RefCell::new(Recent::new(PLOT_WINDOW)));
        let pacing = Arc::new(Pacing::default());
        let simulator = Simulator {
            inject: Vec::new(),
            pacing: Some(pacing.clone()),
        };
        let interp = Interpreter::new(
            SourceMap::new(),
            Box::new(simulator),
            Box::new(ReplObserver(recent.clone())),
            Box::new(out.clone()),
        );
        let slot = Arc::new(Mutex::new(interp.interrupt_flag()));
        Engine {
            session: Session::new(options.clone()),
            options,
            style,
            out,
            err,
            interp,
            recent,
            pacing,
            slot,
            inputs: 0,
            tracing: None,
            loaded: Vec::new(),
        }
    }

    /// Runs the simulation no faster than the wall clock (interactive use)
    /// or as fast as it goes (scripts, tests).
    pub fn set_real_time(&mut self, on: bool) {
        self.pacing.real_time.store(on, Ordering::Relaxed);
    }

    /// The slot a Ctrl-C handler sets the running interpreter's flag through.
    pub fn interrupt_slot(&self) -> InterruptSlot {
        self.slot.clone()
    }

    /// The names the checker knows now, for completion.
    pub fn vocabulary(&self) -> Vocabulary {
        Vocabulary::of(self.session.context())
    }

    /// The interpreter (for its state in tests and reports).
    pub fn interpreter(&self) -> &Interpreter<'static> {
        &self.interp
    }

    /// Takes one complete input: a `:command` or statements.
    pub fn input(&mut self, text: &str) -> Flow {
        let trimmed = text.trim();
        if trimmed.is_empty() {
            return Flow::Continue;
        }
        if let Some(command) = trimmed.strip_prefix(':') {
            return self.command(command);
        }
        self.inputs += 1;
        let name = format!("<input {}>", self.inputs);
        self.run_text(&name, text);
        Flow::Continue
    }

    /// Checks and runs the program in `path` here, in the current context.
    pub fn load(&mut self, path: &Path) {
        match std::fs::read_to_string(path) {
            Ok(text) => {
                self.loaded.push(path.to_path_buf());
                self.run_text(&path.display().to_string(), &text);
            }
            Err(e) => self.say_err(&format!("error: cannot read {}: {e}", path.display())),
        }
    }

    /// Finishes a trace being recorded (before leaving).
    pub fn finish(&mut self) {
        if self.tracing.is_some() {
            self.trace_stop();
        }
    }

    fn say(&mut self, text: &str) {
        let _ = writeln!(self.out, "{text}");
        let _ = self.out.flush();
    }

    fn say_err(&mut self, text: &str) {
        let _ = writeln!(self.err, "{text}");
        let _ = self.err.flush();
    }

    fn report(&mut self, diags: &[Diag], sources: &SourceMap) {
        if !diags.is_empty() {
            let text = diag::render(diags, sources, self.style);
            let _ = write!(self.err, "{text}");
            let _ = self.err.flush();
        }
    }

    fn run_text(&mut self, name: &str, text: &str) {
        // the checker knows the task `:with` made active, or that an error
        // or `:end` left none
        self.session.set_active_task(self.interp.active_task());
        let stmts = match self.session.check_more(name, text) {
            Ok(stmts) => stmts,
            Err(rejected) => {
                self.report(&rejected.diags, &rejected.sources);
                return;
            }
        };
        let warnings = self.session.take_warnings();
        self.interp.add_decls(self.session.take_decls());
        let sources = self.session.sources().clone();
        self.report(&warnings, &sources);
        self.interp.set_sources(sources);
        self.pacing.restart.store(true, Ordering::Relaxed);
        let result = self.interp.exec_input(&stmts);
        if let Some(modes) = self.interp.active_modes() {
            self.session.narrow_active_axes(modes);
        }
        let _ = self.out.flush();
        match result {
            Ok(Some(value)) => self.say(&value.to_string()),
            Ok(None) => {}
            Err(Stop::Error(d)) => {
                let sources = self.interp.sources().clone();
                self.report(std::slice::from_ref(&d), &sources);
            }
            Err(Stop::Interrupted { t, .. }) => self.say_err(&format!(
                "interrupted at t = {t:.3} s; the robot was halted"
            )),
            Err(Stop::Return(_)) => self.say_err("error: `return` outside a function"),
            Err(Stop::Jump(_)) => self.say_err("error: `break` or `continue` outside a loop"),
        }
        let lost = self.recent.borrow_mut().trace_error.take();
        if let Some(e) = lost {
            let path = self.tracing.take().map(|t| t.path.display().to_string());
            self.say_err(&format!(
                "error: the trace {} stopped recording: {e}",
                path.unwrap_or_default()
            ));
        }
    }

    /// Reports what a task command ended with.
    fn report_stop(&mut self, result: Result<(), Stop>) {
        match result {
            Ok(()) => {}
            Err(Stop::Error(d)) => self.say_err(&format!("error: {}", d.message)),
            Err(Stop::Interrupted { t, .. }) => self.say_err(&format!(
                "interrupted at t = {t:.3} s; the robot was halted"
            )),
            Err(Stop::Return(_) | Stop::Jump(_)) => {}
        }
    }

    fn command(&mut self, command: &str) -> Flow {
        let mut words = command.split_whitespace();
        let name = words.next().unwrap_or("");
        let args: Vec<&str> = words.collect();
        match (name, args.as_slice()) {
            ("quit" | "q" | "exit", []) => return Flow::Quit,
            ("help" | "h", []) => {
                let text = help();
                self.say(&text);
            }
            ("state", []) => {
                let mut text = self.interp.state_report();
                if let Some(t) = &self.tracing {
                    let _ = writeln!(text, "tracing to {}", t.path.display());
                }
                self.say(text.trim_end());
            }
            ("trace", ["start", path]) => self.trace_start(Path::new(path)),
            ("trace", ["stop"]) => {
                if self.tracing.is_some() {
                    self.trace_stop();
                } else {
                    self.say_err("error: no trace is being recorded");
                }
            }
            ("plot", [path]) => self.plot(Path::new(path)),
            ("with", [task]) => {
                let result = self.interp.begin_task(task);
                self.report_stop(result);
            }
            ("end", []) => {
                let result = self.interp.end_task();
                self.session.set_active_task(None);
                self.report_stop(result);
            }
            ("reset", []) => self.reset(),
            ("load", [path]) => self.load(Path::new(path)),
            _ => {
                let usage = COMMANDS
                    .iter()
                    .find(|(c, _, _)| c[1..] == *name)
                    .map(|(c, args, _)| format!("usage: {c}{args}"));
                let text = usage.unwrap_or_else(|| {
                    format!("error: unknown command `:{name}`; `:help` lists the commands")
                });
                self.say_err(&text);
            }
        }
        Flow::Continue
    }

    fn all_source(&self) -> String {
        let sources = self.session.sources();
        let mut text = String::new();
        for i in 0..sources.len() {
            let file = sources.file(FileId(i as u16));
            let _ = writeln!(text, "// {}\n{}", file.name, file.text.trim_end());
        }
        text
    }

    /// The source file (loaded, or a module of one) that `output` is, if
    /// any: the REPL writes none of them.
    fn source_at(&self, output: &Path) -> Option<PathBuf> {
        let loaded = self.loaded.iter().cloned();
        crate::cli::source_among(output, loaded.chain(self.session.module_files()))
    }

    /// Says so and returns false when `output` is a source file.
    fn writable(&mut self, what: &str, output: &Path) -> bool {
        match self.source_at(output) {
            Some(source) => {
                let text = format!(
                    "error: {what} {} is {}, a source file; give it a file of its own",
                    output.display(),
                    source.display()
                );
                self.say_err(&text);
                false
            }
            None => true,
        }
    }

    fn trace_start(&mut self, path: &Path) {
        if !self.writable("the trace", path) {
            return;
        }
        if let Some(t) = &self.tracing {
            let text = format!(
                "error: already tracing to {}; `:trace stop` first",
                t.path.display()
            );
            self.say_err(&text);
            return;
        }
        let mut meta = trace::Metadata::new("<repl>", &self.all_source(), 1);
        meta.parameters.insert("target".into(), "sim".into());
        let options = trace::RecorderOptions {
            on_full: trace::OnFull::Wait,
            ..Default::default()
        };
        match trace::Recorder::create_with(path, &meta, options) {
            Ok(r) => {
                self.recent.borrow_mut().recorder = Some(r);
                self.tracing = Some(Tracing {
                    path: path.to_path_buf(),
                });
                self.say(&format!("tracing to {}", path.display()));
            }
            Err(e) => self.say_err(&format!(
                "error: cannot record the trace {}: {e}",
                path.display()
            )),
        }
    }

    fn trace_stop(&mut self) {
        let Some(tracing) = self.tracing.take() else {
            return;
        };
        let Some(recorder) = self.recent.borrow_mut().recorder.take() else {
            return;
        };
        let state = trace::FinalState {
            t: self.interp.outcome().time,
            p_act: self.interp.machine().map_or([0.0; 6], |m| m.record().p_act),
            outcome: trace::Outcome::Ok,
        };
        match recorder.finish(&state) {
            Ok(stats) => self.say(&format!(
                "wrote {} ({} cycles)",
                tracing.path.display(),
                stats.axes
            )),
            Err(e) => self.say_err(&format!(
                "error: the trace {} could not be finished: {e}",
                tracing.path.display()
            )),
        }
    }

    fn plot(&mut self, path: &Path) {
        if !self.writable("the plot", path) {
            return;
        }
        let Some(recent) = self.recent.borrow().snapshot() else {
            self.say_err("error: nothing has moved yet; there is nothing to plot");
            return;
        };
        let options = trace::PlotOptions {
            title: Some(format!("fprog repl: the last {PLOT_WINDOW} s")),
            ..Default::default()
        };
        match trace::plot(&recent, path, &options) {
            Ok(()) => self.say(&format!("wrote {}", path.display())),
            Err(e) => self.say_err(&format!("error: cannot plot: {e}")),
        }
    }

    fn reset(&mut self) {
        self.finish();
        let fresh = Engine::new(
            self.options.clone(),
            self.style,
            self.out.clone(),
            self.err.clone(),
        );
        let slot = self.slot.clone();
        let real_time = self.pacing.real_time.load(Ordering::Relaxed);
        *self = Engine { slot, ..fresh };
        self.set_real_time(real_time);
        let flag = self.interp.interrupt_flag();
        if let Ok(mut current) = self.slot.lock() {
            *current = flag;
        }
        self.say("reset: nothing declared, the robot is new");
    }
}

/// The text of `:help`.
pub fn help() -> String {
    let mut s = String::from(
        "fprog REPL: each input is checked against everything declared before and runs at once.\n\
         An input goes on over several lines while a `{` or `(` is open.\n\
         \n\
         Declarations:\n\
         \x20 robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n\
         \x20 sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)\n\
         \x20 world { spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }\n\
         \x20 task press in base { z: force(2 N, stiffness: 2260 N/m) }\n\
         \x20 frame work = base * trans(600 mm, 0 mm, 400 mm)    let k = 1000 N/m    fn f(a) { ... }\n\
         Controllers per axis (x y z rx ry rz): position, velocity, force, impedance, distance.\n\
         Statements:\n\
         \x20 with press { ... }              activate a task for the block\n\
         \x20 press.z.setpoint = 6 N          change a set point on line\n\
         \x20 switch press.z to impedance(k_rel: 1, bias: 6 N, stiffness: 2260 N/m)\n\
         \x20 move lin to base * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s until force.z > 1 N\n\
         \x20 wait 300 ms    wait until force.z > 5.9 N timeout 1 s\n\
         \x20 if / while / repeat / for i in 0..3, print(...), assert(...)\n\
         Readings: force.z, pos.x, S.value, time. An expression alone prints its value.\n\
         Time advances only while a statement runs. Ctrl-C halts a running motion;\n\
         Tab completes, Ctrl-D leaves.\n\
         \n\
         Commands:\n",
    );
    for (c, args, what) in COMMANDS {
        let _ = writeln!(s, "  {:<30} {what}", format!("{c}{args}"));
    }
    s.trim_end().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    type Buffer = Rc<RefCell<Vec<u8>>>;

    fn engine() -> (Engine, Buffer, Buffer) {
        let out = Rc::new(RefCell::new(Vec::new()));
        let err = Rc::new(RefCell::new(Vec::new()));
        let style = Style {
            color: false,
            width: 100,
        };
        let e = Engine::new(
            check::Options::default(),
            style,
            Sink::Buffer(out.clone()),
            Sink::Buffer(err.clone()),
        );
        (e, out, err)
    }

    /// An engine with task `press` kept active by `:with`, 300 ms into a
    /// 2 N press on a spring.
    fn pressing() -> (Engine, Buffer, Buffer) {
        let (mut e, out, err) = engine();
        for line in [
            "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)",
            "world { spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }",
            "task press in base { z: force(2 N, stiffness: 2260 N/m, a_max: 1 m/s^2) }",
            ":with press",
            "wait 300 ms",
        ] {
            e.input(line);
        }
        assert_eq!(take(&err), "");
        (e, out, err)
    }

    fn take(buf: &Buffer) -> String {
        String::from_utf8_lossy(&std::mem::take(&mut *buf.borrow_mut())).into_owned()
    }

    #[test]
    fn state_survives_an_error() {
        let (mut e, out, err) = engine();
        e.input("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)");
        e.input("world { spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }");
        e.input("task press in base { z: force(2 N, stiffness: 2260 N/m) }");
        e.input("let k = 3 N");
        e.input("with press { wait 500 ms }");
        assert_eq!(take(&err), "");
        let t = e.interpreter().outcome().time;
        assert!((t - 0.5).abs() < 0.01, "t = {t}");
        e.input("k + 2 mm");
        let diag = take(&err);
        assert!(diag.contains("<input 6>"), "{diag}");
        assert_eq!(e.interpreter().outcome().time, t, "a rejected input ran");
        e.input("k * 2");
        assert_eq!(take(&out).trim(), "6 N");
        e.input("force.z");
        let f: f64 = take(&out)
            .trim()
            .trim_end_matches(" N")
            .parse()
            .expect("a force in N");
        assert!(f > 1.0 && f < 3.0, "force {f}");
    }

    #[test]
    fn a_runtime_error_halts_and_keeps_the_state() {
        let (mut e, out, err) = engine();
        e.input("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)");
        e.input("world { spring(axis: z, at: 0 mm, stiffness: 2260 N/m) }");
        e.input("task press in base { z: force(2 N, stiffness: 2260 N/m) }");
        e.input("let before = 5 mm");
        e.input("with press { wait until force.z > 50 N timeout 200 ms }");
        let diag = take(&err);
        assert!(diag.contains("<input 5>"), "{diag}");
        let t = e.interpreter().outcome().time;
        assert!(t >= 0.2, "t = {t}");
        e.input("before");
        assert_eq!(take(&out).trim(), "5 mm");
        e.input("with press { wait 100 ms }");
        assert_eq!(take(&err), "");
        assert!(e.interpreter().outcome().time > t + 0.09);
    }

    #[test]
    fn commands() {
        let (mut e, out, err) = engine();
        assert_eq!(e.input(":help"), Flow::Continue);
        assert!(take(&out).contains(":trace start FILE.mcap | stop"));
        e.input(":state");
        assert_eq!(take(&out).trim(), "no robot declared");
        e.input(":nonsense");
        assert!(take(&err).contains("unknown command `:nonsense`"));
        e.input(":plot /nonexistent/x.png");
        assert!(take(&err).contains("nothing has moved yet"));
        e.input("let a = 1");
        e.input(":reset");
        take(&out);
        e.input("a");
        assert!(take(&err).contains('a'), "a survived :reset");
        assert_eq!(e.input(":quit"), Flow::Quit);
    }

    #[test]
    fn a_task_stays_active_across_inputs_until_end() {
        let (mut e, out, err) = pressing();
        e.input(":state");
        assert!(take(&out).contains("active task:   press"));
        e.input("press.z.setpoint = 6 N");
        e.input("wait 500 ms");
        e.input("force.z");
        let f: f64 = take(&out).trim().trim_end_matches(" N").parse().unwrap();
        assert!((f - 6.0).abs() < 0.01, "{f}");
        e.input(":with press");
        assert!(take(&err).contains("already active"));
        e.input(":end");
        e.input(":state");
        assert!(take(&out).contains("active task:   none"));
        e.input(":end");
        assert!(take(&err).contains("no task is active"));
    }

    #[test]
    fn an_error_leaves_no_task_active_and_nothing_revives_it() {
        let (mut e, out, err) = pressing();
        e.input("wait until force.z > 50 N timeout 100 ms");
        assert!(take(&err).contains("timed out"));
        e.input(":state");
        let state = take(&out);
        assert!(state.contains("active task:   none"), "{state}");
        // the set point change is refused: it would revive force control
        e.input("press.z.setpoint = 6 N");
        let diag = take(&err);
        assert!(diag.contains("outside its `with`"), "{diag}");
        e.input("wait 300 ms");
        e.input(":state");
        let state = take(&out);
        assert!(state.contains("z  position"), "{state}");
        // a new `:with` starts from the declaration
        e.input(":with press");
        e.input("wait 500 ms");
        e.input("force.z");
        let f: f64 = take(&out).trim().trim_end_matches(" N").parse().unwrap();
        assert!((f - 2.0).abs() < 0.02, "{f}");
        e.input(":end");
        assert_eq!(take(&err), "");
    }
}
