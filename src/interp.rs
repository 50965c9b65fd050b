//! The interpreter: runs a [`Checked`] program on a [`Target`], statement by
//! statement, advancing the controller core and the target cycle by cycle in
//! lockstep (so a simulated run is deterministic).
//!
//! Stages: a `Checked` program (known free of name, kind and dimension
//! errors) becomes a running [`Interpreter`], which owns the environment, the
//! declared tasks, sensors and world and, once the robot is needed, the
//! [`Lockstep`] of core and target. Any statement can be run on its own
//! ([`Interpreter::exec_stmts`]), which is what the REPL builds on. A runtime
//! error halts the robot bumplessly (plan and corrections decelerate within
//! their limits) before it is reported.

mod checked_joints;
mod declare;
mod eval;
mod exec;
mod motion;
mod output;
pub mod pacing;
mod planner;
mod setup;
pub mod supervise;
pub mod value;
mod zero;

use crate::diag::code;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::check::{self, Checked};
use crate::diag::{Diag, Kind};
use crate::syntax::ast::Block;
use crate::syntax::span::{SourceMap, Span};
use crate::target::{Builder, Target};
use crate::trace::{AxesRecord, JointsRecord, WrenchRecord};
use crate::units::{format_number, Dim, Quantity};

pub use crate::runtime::Lockstep;
pub use checked_joints::DEFAULT_BOUND as CHECKED_JOINTS_BOUND;
pub use value::Value;

/// Receives what a run produces, cycle by cycle: a trace recorder, an
/// in-memory recording for tests, a progress display.
pub trait Observer {
    /// One control cycle. Called inside the loop: must not block or allocate.
    fn cycle(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), String>;
    /// Whether [`Observer::cycle`] reads the records this cycle. An observer
    /// that reads none (a run without a trace) answers false; the
    /// interpreter then builds no records and calls [`Observer::skipped`]
    /// with the time instead. Called inside the loop, once a cycle.
    fn wants_records(&self) -> bool {
        true
    }
    /// A cycle whose records were not built (see
    /// [`Observer::wants_records`]), at simulated time `t` (s).
    fn skipped(&mut self, _t: f64) {}
    /// A program event: a statement started, a switch-over, a print, an error.
    fn event(&mut self, t: f64, line: u32, text: &str);
    /// One cycle's statistics of the link to a robot behind one (after
    /// [`Observer::cycle`]). Called inside the loop: must not block or
    /// allocate.
    fn link(&mut self, _record: &crate::trace::LinkRecord) -> Result<(), String> {
        Ok(())
    }
}

/// An observer that keeps nothing.
#[derive(Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    fn cycle(
        &mut self,
        _: &AxesRecord,
        _: &JointsRecord,
        _: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        Ok(())
    }
    fn wants_records(&self) -> bool {
        false
    }
    fn event(&mut self, _: f64, _: u32, _: &str) {}
}

/// A trace in memory is an observer that keeps every record: what tests
/// and golden comparisons run against.
impl Observer for crate::trace::Trace {
    fn cycle(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        self.axes.push(*axes);
        self.joints.push(*joints);
        if let Some(w) = wrench {
            self.wrench.push(*w);
        }
        Ok(())
    }
    fn event(&mut self, t: f64, line: u32, text: &str) {
        self.events.push(crate::trace::EventRecord {
            t,
            line,
            text: text.to_string(),
        });
    }
}

/// A trace recorder is an observer that queues every record for its writer
/// thread (no I/O, no allocation per cycle).
impl Observer for crate::trace::Recorder {
    // Inlined into the observer that holds the recorder (the cli's): one
    // call a cycle fewer.
    #[inline]
    fn cycle(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        crate::trace::Recorder::cycle(self, axes, joints, wrench).map_err(|e| e.to_string())
    }
    fn event(&mut self, t: f64, line: u32, text: &str) {
        // An event that cannot be queued shows up as a trace error at the next cycle.
        let _ = crate::trace::Recorder::event(self, t, line, text);
    }
    fn link(&mut self, record: &crate::trace::LinkRecord) -> Result<(), String> {
        crate::trace::Recorder::link(self, record).map_err(|e| e.to_string())
    }
}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn cycle(
        &mut self,
        a: &AxesRecord,
        j: &JointsRecord,
        w: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        (**self).cycle(a, j, w)
    }
    fn wants_records(&self) -> bool {
        (**self).wants_records()
    }
    fn skipped(&mut self, t: f64) {
        (**self).skipped(t)
    }
    fn event(&mut self, t: f64, line: u32, text: &str) {
        (**self).event(t, line, text)
    }
    fn link(&mut self, record: &crate::trace::LinkRecord) -> Result<(), String> {
        (**self).link(record)
    }
}

/// Why execution stopped early.
#[derive(Debug)]
pub enum Stop {
    /// A runtime error, already a diagnostic; the robot has been halted.
    Error(Box<Diag>),
    /// `return` from a function (internal to the interpreter).
    Return(Value),
    /// `break` or `continue` on its way to its loop (internal to the
    /// interpreter; the checker keeps them inside loops).
    Jump(Jump),
    /// Interrupted from outside (Ctrl-C); the robot has been halted.
    Interrupted {
        /// Where the program was.
        span: Span,
        /// Simulated time (s).
        t: f64,
    },
}

/// Where `break` and `continue` go.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Jump {
    /// Leave the innermost loop.
    Break,
    /// Go on with the next pass of the innermost loop.
    Continue,
}

impl Stop {
    fn error(span: Span, message: impl Into<String>) -> Stop {
        Stop::Error(Box::new(Diag::error(
            Kind::Runtime,
            code::RUNTIME,
            span,
            message,
        )))
    }

    /// What the checker should have resolved and did not (a bug of the
    /// checker): `what` names it, for the message.
    fn unresolved(span: Span, what: &str) -> Stop {
        Stop::internal(span, format!("the checker resolved no {what} here"))
    }

    fn internal(span: Span, message: impl Into<String>) -> Stop {
        Stop::Error(Box::new(Diag::error(
            Kind::Internal,
            code::INTERNAL,
            span,
            format!("internal error: {}", message.into()),
        )))
    }
}

type Exec<T> = Result<T, Stop>;

/// Bounds on a run: simulated time and statements executed. Beyond either,
/// the run stops with a runtime error (the robot halted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Simulated time (s).
    pub time: f64,
    /// Statements executed (loop bodies count each time).
    pub statements: u64,
}

/// What a completed run did.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Control cycles run.
    pub cycles: u64,
    /// Simulated time at the end (s).
    pub time: f64,
}

/// The interpreter of one program.
pub struct Interpreter<'o> {
    sources: SourceMap,
    /// The global variables, by the checker's index of their declarations
    /// (`check::typed::Var::Global`); `None` for one whose declaration did
    /// not run (a REPL input stopped by an error before it).
    globals: Vec<Option<Value>>,
    /// The local variables of every running function and of the top
    /// level's blocks, each frame's after its caller's.
    locals: Vec<Value>,
    /// Where the running function's locals begin (0 at the top level): a
    /// function body sees its own locals and the globals, never its
    /// caller's variables.
    frame_base: usize,
    /// Blocks, loop passes and calls running, plus one for the top level:
    /// the bound on nested calls counts them.
    depth: usize,
    /// The declared functions' bodies: a call's arguments are the first
    /// locals of its frame.
    fns: Vec<std::rc::Rc<Block>>,
    decls: setup::Declarations,
    /// The typed declarations the checker resolved, by their statements'
    /// spans.
    typed: std::rc::Rc<check::typed::Decls>,
    machine: Option<Lockstep<Box<dyn Target>>>,
    motion: Option<planner::Motion>,
    /// The rest of the running line's check, on a target whose clock runs
    /// on its own (see `Target::paced`): checked ahead a few samples a
    /// cycle instead of all before the move.
    path_check: Option<motion::PathCheck>,
    /// The joints the running line's check solved, for the joint
    /// interface's plan.
    checked_joints: checked_joints::CheckedJoints,
    active: Option<usize>,
    /// The active task's controllers as changed inside its `with` (its
    /// declaration stays as declared: the next `with` starts from it).
    live: [crate::control::ControllerSpec; 6],
    observer: Box<dyn Observer + 'o>,
    out: output::Output<'o>,
    interrupt: Arc<AtomicBool>,
    current: Span,
    seed: u64,
    /// The condition that ended the last motion, if an `until` fired.
    last_until: Option<String>,
    last_statement_event: Option<Span>,
    /// True while the robot is brought to rest after an error.
    halting: bool,
    /// Builds the target when the robot is first needed: the caller's
    /// choice (a simulation, a robot over a serial line).
    builder: Box<dyn Builder + 'o>,
    /// Argument lists of built-in calls, reused (see `eval::call`).
    arg_pool: Vec<Vec<Value>>,
    /// Bounds on the run, and the statements executed so far.
    limits: Option<Limits>,
    statements: u64,
}

impl<'o> Interpreter<'o> {
    /// An interpreter with no program state, running on the target that
    /// `builder` builds, printing to `out` and reporting cycles to
    /// `observer`.
    pub fn new(
        sources: SourceMap,
        builder: Box<dyn Builder + 'o>,
        observer: Box<dyn Observer + 'o>,
        out: Box<dyn Write + 'o>,
    ) -> Interpreter<'o> {
        Interpreter {
            sources,
            globals: Vec::new(),
            locals: Vec::new(),
            frame_base: 0,
            depth: 1,
            fns: Vec::new(),
            decls: setup::Declarations::default(),
            typed: Default::default(),
            machine: None,
            motion: None,
            path_check: None,
            checked_joints: Default::default(),
            active: None,
            live: [crate::control::ControllerSpec::new(crate::control::Mode::Position); 6],
            observer,
            out: output::Output::new(out),
            interrupt: Arc::new(AtomicBool::new(false)),
            current: Span::default(),
            seed: 1,
            last_until: None,
            last_statement_event: None,
            halting: false,
            builder,
            arg_pool: Vec::new(),
            limits: None,
            statements: 0,
        }
    }

    /// Keeps at most `bound` samples of a `move lin`'s joints, as its path
    /// check solved them, for the joint interface's plan (default
    /// [`CHECKED_JOINTS_BOUND`]); 0: the joint interface solves
    /// every sample itself. The set points are the same either way, bit for
    /// bit; this is for comparing the two.
    pub fn set_checked_joints_bound(&mut self, bound: usize) {
        self.checked_joints.set_bound(bound);
    }

    /// How many plan poses the joint interface solved by inverse
    /// kinematics so far (0 before the robot is built).
    pub fn ik_solves(&self) -> u64 {
        self.machine.as_ref().map_or(0, |m| m.joints.ik_solves())
    }

    /// Bounds the run's simulated time and statements.
    pub fn set_limits(&mut self, limits: Option<Limits>) {
        self.limits = limits;
    }

    /// Sets the seed of the simulation's noise (before the robot is built).
    pub fn set_seed(&mut self, seed: u64) {
        self.seed = seed;
    }

    /// The flag that interrupts a running statement when set (Ctrl-C).
    pub fn interrupt_flag(&self) -> Arc<AtomicBool> {
        self.interrupt.clone()
    }

    /// Adds the typed declarations of more checked input (the REPL's, from
    /// [`check::Session::take_decls`]).
    pub fn add_decls(&mut self, decls: check::typed::Decls) {
        std::rc::Rc::make_mut(&mut self.typed).extend(decls);
    }

    /// Replaces the sources (the REPL adds a file per input).
    pub fn set_sources(&mut self, sources: SourceMap) {
        self.sources = sources;
    }

    /// Runs a checked program from its first statement to its last.
    pub fn run(&mut self, program: &Checked) -> Result<Outcome, Stop> {
        self.sources = program.sources.clone();
        self.add_decls(program.decls.clone());
        self.exec_stmts(&program.stmts)?;
        self.finish()
    }

    /// Brings the robot to rest at the end of a program.
    pub fn finish(&mut self) -> Result<Outcome, Stop> {
        if self.machine.is_some() {
            self.settle(self.current)?;
        }
        self.out.flush();
        Ok(self.outcome())
    }

    /// The first failure to write the output of `print` (a full disk), if
    /// any; from then on the output was discarded. A reader that went away
    /// (a closed pipe) is no failure: its output is discarded silently.
    pub fn output_error(&self) -> Option<&std::io::Error> {
        self.out.error()
    }

    /// Cycles and time so far.
    pub fn outcome(&self) -> Outcome {
        let (cycles, time) = self
            .machine
            .as_ref()
            .map_or((0, 0.0), |m| (m.cycles(), m.time()));
        Outcome { cycles, time }
    }

    /// The sources the interpreter renders diagnostics with.
    pub fn sources(&self) -> &SourceMap {
        &self.sources
    }

    /// The lockstep machine, once the robot has been built.
    pub fn machine(&self) -> Option<&Lockstep<Box<dyn Target>>> {
        self.machine.as_ref()
    }

    /// The name of the active task, if any.
    pub fn active_task(&self) -> Option<&str> {
        self.active.map(|i| self.decls.tasks[i].name.as_str())
    }

    /// The controllers the active task's six axes are under now, as the
    /// run switched them (`None` when no task is active).
    pub fn active_modes(&self) -> Option<[crate::control::ModeKind; 6]> {
        self.active?;
        Some(self.live.map(|spec| spec.mode.kind()))
    }

    /// 1-based line of a span.
    fn line(&self, span: Span) -> u32 {
        line_of(&self.sources, span)
    }

    fn time(&self) -> f64 {
        self.machine.as_ref().map_or(0.0, |m| m.time())
    }

    fn event(&mut self, span: Span, text: &str) {
        let (t, line) = (self.time(), self.line(span));
        self.observer.event(t, line, text);
    }

    /// The event of a statement starting, once per run of repetitions (a
    /// `wait` in a loop is reported when the loop first reaches it).
    fn statement_event(&mut self, span: Span, text: &str) {
        if self.last_statement_event != Some(span) {
            self.last_statement_event = Some(span);
            self.event(span, text);
        }
    }

    /// Halts the robot after an error or an interrupt: the plan decelerates,
    /// every axis halts within its limits; the correction stays in place.
    fn halt_robot(&mut self) {
        if let Some(m) = &mut self.motion {
            m.stop();
        }
        if let Some(machine) = &mut self.machine {
            machine.core.halt();
        }
        let limit = self
            .machine
            .as_ref()
            .map_or(0, |m| (10.0 / m.target.cycle()) as u64);
        // faults and interrupts are being handled: only the target itself
        // failing ends the halt early
        self.halting = true;
        for _ in 0..limit {
            let moving =
                self.motion.is_some() || self.machine.as_ref().is_some_and(|m| !m.core.at_rest());
            if !moving || self.cycle_once().is_err() {
                break;
            }
        }
        self.halting = false;
    }

    /// Turns a stop into a diagnostic after halting the robot.
    fn fail(&mut self, stop: Stop) -> Stop {
        match &stop {
            Stop::Error(d) => {
                let text = format!("error: {}", d.message);
                let span = d.span;
                self.halt_robot();
                self.drop_task();
                self.event(span, &text);
            }
            Stop::Interrupted { span, .. } => {
                let span = *span;
                self.halt_robot();
                self.drop_task();
                self.event(span, "interrupted");
            }
            Stop::Return(_) | Stop::Jump(_) => {}
        }
        stop
    }
}

/// 1-based line of a span in `sources`, 0 for a span of no file there.
fn line_of(sources: &SourceMap, span: Span) -> u32 {
    if (span.file.0 as usize) < sources.len() {
        sources.line_col(span).0 as u32
    } else {
        0
    }
}

/// Runs a checked program on the target `builder` builds, with the noise
/// seed `seed` (default 1) and within `limits`, reporting cycles to
/// `observer` and printing to `out`.
pub fn run_with(
    checked: &Checked,
    builder: Box<dyn Builder + '_>,
    seed: Option<u64>,
    limits: Option<Limits>,
    observer: &mut dyn Observer,
    out: &mut dyn Write,
) -> Result<Outcome, Failure> {
    let mut interp = Interpreter::new(
        checked.sources.clone(),
        builder,
        Box::new(observer),
        Box::new(out),
    );
    if let Some(seed) = seed {
        interp.set_seed(seed);
    }
    interp.set_limits(limits);
    match interp.run(checked) {
        Ok(outcome) => Ok(outcome),
        Err(stop) => {
            let diag = match stop {
                Stop::Error(d) => *d,
                Stop::Interrupted { span, t } => Diag::error(
                    Kind::Runtime,
                    code::INTERRUPTED,
                    span,
                    format!("interrupted at t = {t:.3} s; the robot was halted"),
                ),
                Stop::Return(_) => Diag::error(
                    Kind::Internal,
                    code::INTERNAL,
                    Span::default(),
                    "`return` outside a function",
                ),
                Stop::Jump(_) => Diag::error(
                    Kind::Internal,
                    code::INTERNAL,
                    Span::default(),
                    "`break` or `continue` outside a loop",
                ),
            };
            Err(Failure::Runtime {
                sources: interp.sources.clone(),
                diag: Box::new(diag),
                outcome: interp.outcome(),
            })
        }
    }
}

/// Why a run did not complete.
#[derive(Debug)]
pub enum Failure {
    /// The checker rejected the program; nothing moved.
    Rejected(Box<check::Rejected>),
    /// A runtime error stopped it; the robot was halted.
    Runtime {
        /// Sources for rendering.
        sources: SourceMap,
        /// The diagnostic.
        diag: Box<Diag>,
        /// How far it got.
        outcome: Outcome,
    },
}

/// An interrupt flag shared with a signal handler.
pub fn interrupted(flag: &AtomicBool) -> bool {
    flag.load(Ordering::Relaxed)
}

impl<'o> Interpreter<'o> {
    /// Runs one REPL input: its statements in order; when the input ends
    /// with an expression (not a call of `print` or `assert`), returns that
    /// expression's value so that the REPL can show it with its unit.
    pub fn exec_input(
        &mut self,
        stmts: &[crate::syntax::ast::Stmt],
    ) -> Result<Option<Value>, Stop> {
        use crate::syntax::ast::{ExprKind, StmtKind};
        self.interrupt.store(false, Ordering::SeqCst);
        if let Some((stmt, before)) = stmts.split_last() {
            if let StmtKind::Expr { expr } = &stmt.kind {
                use crate::check::typed::Builtin;
                let effect = matches!(&expr.kind, ExprKind::Call(c)
                    if matches!(self.typed.builtins.get(&c.callee.span), Some(Builtin::Print | Builtin::Assert)));
                if !effect {
                    // a pasted block shows the value of its last expression
                    self.exec_stmts(before)?;
                    self.current = stmt.span;
                    return match self.eval(expr) {
                        Ok(Value::Unit) => Ok(None),
                        Ok(v) => Ok(Some(v)),
                        Err(stop) => Err(self.fail(stop)),
                    };
                }
            }
        }
        self.exec_stmts(stmts).map(|()| None)
    }

    /// Replaces the observer (the REPL starts and stops traces).
    pub fn set_observer(&mut self, observer: Box<dyn Observer + 'o>) -> Box<dyn Observer + 'o> {
        std::mem::replace(&mut self.observer, observer)
    }

    /// A report of the robot's state: pose, joints, wrench, the active task
    /// and every axis's controller with its parameters.
    pub fn state_report(&self) -> String {
        use std::fmt::Write as _;
        let Some(m) = &self.machine else {
            return match self.decls.robot {
                Some(_) => "robot declared, not moved yet (t = 0 s)\n".to_string(),
                None => "no robot declared\n".to_string(),
            };
        };
        let meas = m.target.measurement();
        let mut s = String::new();
        let mm = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.3}", x * 1e3))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let deg = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.3}", x.to_degrees()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(s, "t = {:.3} s ({} cycles)", m.time(), m.cycles());
        let _ = writeln!(
            s,
            "pose (base):   x y z = ({}) mm, rx ry rz = ({}) deg",
            mm(&meas.p_act[..3]),
            deg(&meas.p_act[3..])
        );
        if m.model().has_joints() {
            let _ = writeln!(s, "joints:        ({}) deg", deg(&meas.q_act));
        } else {
            let _ = writeln!(
                s,
                "joints:        none (the decoupled plant has six coordinates, no joints)"
            );
        }
        let w = meas.wrench;
        let _ = writeln!(
            s,
            "wrench (base): force ({:.3}, {:.3}, {:.3}) N, torque ({:.4}, {:.4}, {:.4}) Nm",
            w[0], w[1], w[2], w[3], w[4], w[5]
        );
        match self.active_task() {
            Some(name) => {
                let _ = writeln!(s, "active task:   {name}");
            }
            None => {
                let _ = writeln!(s, "active task:   none (every axis in position control)");
            }
        }
        let rec = m.record();
        for (i, axis) in crate::control::AXES.iter().enumerate() {
            let st = m.core.settings(i);
            let u = AxisUnits::of(i);
            let _ = writeln!(
                s,
                "  {axis:<2} {:<9} {}  p_cor {}  v_max {}  a_max {}  f_act {}",
                st.mode.kind().name(),
                describe_mode(&st.mode, &u),
                Quantity::new(rec.p_cor[i], u.position),
                Quantity::new(st.v_max, u.position.div(Dim::TIME)),
                Quantity::new(st.a_max, u.position.div(Dim::TIME.powi(2))),
                Quantity::new(rec.f_act[i], u.force),
            );
        }
        s
    }
}

/// The dimensions of one axis's quantities: a translational axis (x y z)
/// in m and N, a rotational one (rx ry rz) in rad and Nm.
struct AxisUnits {
    position: Dim,
    force: Dim,
}

impl AxisUnits {
    fn of(axis: usize) -> AxisUnits {
        if axis < 3 {
            AxisUnits {
                position: Dim::LENGTH,
                force: Dim::FORCE,
            }
        } else {
            AxisUnits {
                position: Dim::ANGLE,
                force: Dim::TORQUE,
            }
        }
    }
}

/// A controller's set point and loop parameters, for `:state`, in the
/// language's words and units (`filter: second`, `c 50/s`).
fn describe_mode(mode: &crate::control::Mode, u: &AxisUnits) -> String {
    use crate::control::{Feedback, Filter, Law, Mode};
    let q = Quantity::new;
    let per_s = u.position.div(Dim::TIME);
    let lp = |p: &crate::control::LoopParams| {
        let law = match p.law {
            Law::Predictive => "predictive".to_string(),
            Law::P { kp } => format!("p, kp {}", q(kp, per_s.div(u.force))),
            Law::Pd { kp, kd } => format!(
                "pd, kp {}, kd {}",
                q(kp, per_s.div(u.force)),
                q(kd, u.position.div(u.force))
            ),
            Law::Lowpass { kp, pole } => format!(
                "lowpass, kp {}, pole {}",
                q(kp, per_s.div(u.force)),
                q(pole, Dim::RATE)
            ),
        };
        let filter = match p.filter {
            Filter::First => "first",
            Filter::Second => "second",
        };
        let feedback = match p.feedback {
            Feedback::ServoError => "servo_error",
            Feedback::Model => "model",
        };
        let stiffness = match p.contact.stiffness() {
            Some(k) => format!("k_s {}, ", q(k, u.force.div(u.position))),
            // distance control: no contact stiffness
            None => String::new(),
        };
        format!(
            "{stiffness}c {}, filter {filter}, feedback {feedback}, law {law}",
            q(p.c, Dim::RATE)
        )
    };
    match mode {
        Mode::Position => String::new(),
        Mode::Velocity { v } => format!("v {}", q(*v, per_s)),
        Mode::Force { f_des, params } => format!("f_des {}, {}", q(*f_des, u.force), lp(params)),
        Mode::Impedance {
            k_rel,
            f_des,
            params,
        } => format!(
            "k_rel {}, bias {}, {}",
            format_number(*k_rel),
            q(*f_des, u.force),
            lp(params)
        ),
        Mode::Distance { d_des, params } => {
            format!("d_des {}, {}", q(*d_des, u.position), lp(params))
        }
    }
}
