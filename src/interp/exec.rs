//! Statement execution: declarations, variables, control flow, tasks and
//! switch-overs, parameter and world assignments. Motion and waiting are in
//! `motion`.

use super::declare::within;
use super::setup::set_param;
use super::value::{Anchor, Frame, Value};
use super::{Exec, Interpreter, Jump, Stop};
use crate::check::builtins::{Param, Range};
use crate::check::typed::{CtrlParam, Place, ShapeParam, Var};
use crate::control::{ControllerSpec, AXES};
use crate::diag::code;
use crate::diag::{Diag, Kind};
use crate::spec::world::Shape;
use crate::syntax::ast::{Block, Expr, Ident, Stmt, StmtKind};
use crate::syntax::span::Span;

impl Interpreter<'_> {
    /// Runs statements in the current scope. On a runtime error the robot
    /// is halted before the error is returned.
    pub fn exec_stmts(&mut self, stmts: &[Stmt]) -> Result<(), Stop> {
        for s in stmts {
            if let Err(stop) = self.exec(s) {
                return Err(match stop {
                    Stop::Return(v) => Stop::Return(v),
                    Stop::Jump(j) => Stop::Jump(j),
                    other => self.fail(other),
                });
            }
        }
        Ok(())
    }

    /// Runs a block in a new scope.
    fn block(&mut self, block: &Block) -> Exec<()> {
        self.in_scope(|s| s.exec_block_in_scope(&block.stmts))
    }

    /// Runs `body` in a new scope: the locals it declares end with it.
    pub(super) fn in_scope<T>(&mut self, body: impl FnOnce(&mut Self) -> Exec<T>) -> Exec<T> {
        let mark = self.locals.len();
        self.depth += 1;
        let r = body(self);
        self.depth -= 1;
        self.locals.truncate(mark);
        r
    }

    /// Runs statements without opening a scope (function bodies).
    pub(super) fn exec_block_in_scope(&mut self, stmts: &[Stmt]) -> Exec<()> {
        for s in stmts {
            self.exec(s)?;
        }
        Ok(())
    }

    /// Gives the variable `name` declares its value, where the checker
    /// resolved it to live.
    fn define(&mut self, name: &Ident, value: Value) -> Exec<()> {
        let var = *self
            .typed
            .vars
            .get(&name.span)
            .ok_or_else(|| Stop::unresolved(name.span, "variable"))?;
        match var {
            Var::Global(i) => {
                if self.globals.len() <= i {
                    self.globals.resize(i + 1, None);
                }
                self.globals[i] = Some(value);
            }
            Var::Local(i) => {
                let at = self.frame_base + i;
                if self.locals.len() <= at {
                    self.locals.resize(at + 1, Value::Unit);
                }
                self.locals[at] = value;
            }
        }
        Ok(())
    }

    pub(super) fn statement_text(&self, span: Span) -> String {
        if (span.file.0 as usize) >= self.sources.len() {
            return String::new();
        }
        let text = self.sources.snippet(span);
        let first = text.lines().next().unwrap_or("").trim();
        first.trim_end_matches('{').trim().to_string()
    }

    /// Runs one statement.
    pub(super) fn exec(&mut self, stmt: &Stmt) -> Exec<()> {
        let span = stmt.span;
        self.current = span;
        self.count_statement(span)?;
        if is_motion(&stmt.kind) {
            let text = self.statement_text(span);
            self.statement_event(span, &text);
        }
        match &stmt.kind {
            StmtKind::Use { .. } => Ok(()),
            StmtKind::Robot { .. } => self.declare_robot(span),
            StmtKind::Sensor { name, .. } => self.declare_sensor(name, span),
            StmtKind::World { .. } => self.declare_world(span),
            StmtKind::Frame { name, value } | StmtKind::Let { name, value } => {
                self.bind(name, value)
            }
            StmtKind::Task { name, .. } => self.declare_task(name, span),
            StmtKind::Fn { name, body, .. } => self.declare_fn(name, body),
            StmtKind::Assign { target, value } => self.assign(target, value, span),
            StmtKind::If {
                cond,
                then,
                otherwise,
            } => self.if_else(cond, then, otherwise.as_ref()),
            StmtKind::While { cond, body } => self.while_loop(cond, body, span),
            StmtKind::Repeat { count, body } => self.repeat_loop(count, body, span),
            StmtKind::For {
                var,
                start,
                end,
                body,
            } => self.for_loop(var, start, end, body, span),
            StmtKind::With { task, body } => self.with_task(task, body, span),
            StmtKind::Switch {
                task,
                axis,
                controller,
            } => self.switch(task, axis, controller, span),
            StmtKind::Move {
                kind,
                target,
                speed,
                accel,
                until,
                ..
            } => self.move_to(
                *kind,
                target,
                speed.as_ref(),
                accel.as_ref(),
                until.as_ref(),
                span,
            ),
            StmtKind::Wait { duration } => self.wait_for(duration, span),
            StmtKind::WaitUntil {
                cond,
                timeout,
                otherwise,
            } => self.wait_until(cond, timeout.as_ref(), otherwise.as_ref(), span),
            StmtKind::Break => Err(Stop::Jump(Jump::Break)),
            StmtKind::Continue => Err(Stop::Jump(Jump::Continue)),
            StmtKind::Return { value } => self.return_value(value.as_ref()),
            StmtKind::Zero {
                sensor,
                window,
                forced,
            } => self.zero(sensor, window.as_ref(), *forced, span),
            StmtKind::Expr { expr } => {
                self.eval(expr)?;
                Ok(())
            }
        }
    }

    /// Counts a statement against the run's bound, if it has one.
    fn count_statement(&mut self, span: Span) -> Exec<()> {
        let Some(limits) = self.limits else {
            return Ok(());
        };
        self.statements += 1;
        if self.statements > limits.statements {
            return Err(Stop::error(
                span,
                format!(
                    "the run's bound of {} statements is spent",
                    limits.statements
                ),
            ));
        }
        Ok(())
    }

    /// `let NAME = VALUE` and `frame NAME = VALUE`.
    fn bind(&mut self, name: &Ident, value: &Expr) -> Exec<()> {
        let v = self.eval(value)?;
        self.define(name, v)
    }

    /// `fn NAME(PARAMS) { BODY }`.
    fn declare_fn(&mut self, name: &Ident, body: &Block) -> Exec<()> {
        self.bind_slot(name, self.fns.len())?;
        self.fns.push(std::rc::Rc::new(body.clone()));
        Ok(())
    }

    /// `if COND { ... } [else { ... }]`.
    fn if_else(&mut self, cond: &Expr, then: &Block, otherwise: Option<&Block>) -> Exec<()> {
        if self.truth(cond)? {
            self.block(then)
        } else if let Some(b) = otherwise {
            self.block(b)
        } else {
            Ok(())
        }
    }

    /// `while COND { ... }`.
    fn while_loop(&mut self, cond: &Expr, body: &Block, span: Span) -> Exec<()> {
        let mut pacer = self.pacer();
        while self.truth(cond)? {
            if !self.loop_pass(&mut pacer, span, |s| s.block(body))? {
                break;
            }
        }
        Ok(())
    }

    /// `repeat N { ... }`.
    fn repeat_loop(&mut self, count: &Expr, body: &Block, span: Span) -> Exec<()> {
        let n = self.quantity(count)?.value;
        if !(n >= 0.0 && n.fract() == 0.0) {
            return Err(Stop::error(
                count.span,
                format!("`repeat` needs a whole number of passes, not {n}"),
            ));
        }
        let mut pacer = self.pacer();
        for _ in 0..n as u64 {
            if !self.loop_pass(&mut pacer, span, |s| s.block(body))? {
                break;
            }
        }
        Ok(())
    }

    /// `for VAR in START..END { ... }`.
    fn for_loop(
        &mut self,
        var: &Ident,
        start: &Expr,
        end: &Expr,
        body: &Block,
        span: Span,
    ) -> Exec<()> {
        let a = self.quantity(start)?;
        let b = self.quantity(end)?;
        if !a.dim.is_none() || !b.dim.is_none() {
            // the checker refuses this where it knows the kinds
            return Err(Stop::error(
                start.span,
                format!("a `for` range counts in steps of 1: its bounds are plain numbers, not {a} and {b}"),
            )
            .with_help("count the passes and scale them: `for i in 0..4 { let x = i * 1 mm }`"));
        }
        for (q, e) in [(a, start), (b, end)] {
            // beyond 2^53, `i + 1 == i`: the range would never end
            if !Range::Count.contains(q.value) {
                return Err(Stop::error(
                    e.span,
                    format!(
                        "a bound of a `for` range must be {}, not {}",
                        Range::Count.describe(),
                        crate::units::format_exact(q.value)
                    ),
                )
                .with_help(
                    "count the passes from 0 and offset them: `for k in 0..2 { let i = N + k }`",
                ));
            }
        }
        let mut pacer = self.pacer();
        let mut i = a.value;
        while i < b.value {
            let pass = |s: &mut Self| {
                s.in_scope(|s| {
                    s.define(var, Value::num(i, a.dim))?;
                    s.exec_block_in_scope(&body.stmts)
                })
            };
            if !self.loop_pass(&mut pacer, span, pass)? {
                break;
            }
            i += 1.0;
        }
        Ok(())
    }

    /// One pass of a loop: the interrupt checked, `pass` run (the body)
    /// and paced (see [`super::pacing`]). False when the loop ends
    /// (`break`).
    fn loop_pass(
        &mut self,
        pacer: &mut super::pacing::Pacer,
        span: Span,
        pass: impl FnOnce(&mut Self) -> Exec<()>,
    ) -> Exec<bool> {
        self.check_interrupt()?;
        self.pass_begins(pacer);
        if !next_pass(pass(self))? {
            return Ok(false);
        }
        self.pass_ends(pacer, span)?;
        Ok(true)
    }

    /// `wait D`.
    fn wait_for(&mut self, duration: &Expr, span: Span) -> Exec<()> {
        let d = self.quantity(duration)?.value;
        self.check_duration("a `wait`", Range::Duration, d, duration.span)?;
        self.wait(d, span)
    }

    /// `return [VALUE]`: leaves the function with the value.
    fn return_value(&mut self, value: Option<&Expr>) -> Exec<()> {
        let v = match value {
            Some(e) => self.eval(e)?,
            None => Value::Unit,
        };
        Err(Stop::Return(v))
    }

    /// An interrupt (Ctrl-C, SIGTERM, SIGHUP) as the stop that halts the
    /// robot: looked at on every loop pass, every call of a function and
    /// every sample of a path check, so that computing ends on it as a
    /// motion does (one relaxed load).
    pub(super) fn check_interrupt(&self) -> Exec<()> {
        if super::interrupted(&self.interrupt) {
            return Err(Stop::Interrupted {
                span: self.current,
                t: self.time(),
            });
        }
        Ok(())
    }

    /// The task `task` names, by value: a parameter or variable holding a
    /// task, or a declared task.
    fn task_index(&self, task: &Ident) -> Exec<usize> {
        self.task_value(task)?
            .ok_or_else(|| Stop::internal(task.span, format!("`{}` is no task", task.name)))
    }

    /// The rotation and origin of a task frame now.
    pub(super) fn frame_now(&self, frame: &Frame) -> (nalgebra::Matrix3<f64>, [f64; 6]) {
        match frame.anchor {
            Anchor::Base => {
                let r = frame.iso.rotation.to_rotation_matrix().into_inner();
                (r, frame.to_six())
            }
            Anchor::Tool => {
                // The decoupled robot's tool frame is parallel to base and at
                // the planned position.
                let plan = self.machine.as_ref().map_or([0.0; 6], |m| m.plan);
                let tool = Frame::from_six(&plan).compose(frame);
                let r = tool.iso.rotation.to_rotation_matrix().into_inner();
                let mut origin = tool.to_six();
                // orientation offsets stay those of the plan's coordinates
                origin[3..].copy_from_slice(&plan[3..]);
                (r, origin)
            }
        }
    }

    fn with_task(&mut self, task: &Ident, body: &Block, span: Span) -> Exec<()> {
        let t = self.task_index(task)?;
        self.activate(t, span)?;
        let result = self.block(body);
        match result {
            // `return`, `break` and `continue` leave the block as its end does
            Ok(()) | Err(Stop::Return(_) | Stop::Jump(_)) => {
                let left = self.leave_task(span);
                self.active = None;
                left.and(result)
            }
            // an error: [`Interpreter::fail`] halts the robot, then drops the task
            Err(stop) => Err(stop),
        }
    }

    /// Makes task `t` the active one: its frame, and every axis switched to
    /// its controller, bumplessly.
    fn activate(&mut self, t: usize, span: Span) -> Exec<()> {
        if let Some(active) = self.active {
            return Err(Stop::error(
                span,
                format!("task `{}` is already active", self.decls.tasks[active].name),
            ));
        }
        self.ensure_machine(span)?;
        // let the motion so far come to rest so the frame can change
        self.settle(span)?;
        let decl = self.decls.tasks[t].clone();
        let (rotation, origin) = self.frame_now(&decl.frame);
        {
            let m = self.machine.as_mut().expect("machine built");
            m.enter_frame(rotation, &origin);
            m.distance_sensor = decl.distance_sensor;
            for (i, spec) in decl.specs.iter().enumerate() {
                self.live[i] = *spec;
                // A parameter the declaration set: the error points there,
                // with the `with` that activated it.
                m.core.switch(i, spec).map_err(|e| {
                    let message = format!("axis {}: {}", AXES[i], crate::units::ParamMessage(&e));
                    match decl.controller_spans[i] {
                        Some(at) => Stop::Error(Box::new(
                            Diag::error(Kind::Runtime, code::RUNTIME, at, message)
                                .with_related(span, format!("task `{}` activated here", decl.name)),
                        )),
                        None => Stop::error(span, message),
                    }
                })?;
            }
        }
        self.active = Some(t);
        Ok(())
    }

    /// Activates the task called `name` until [`Interpreter::end_task`]: what
    /// a `with` block does on entry, for the REPL, where a task stays active
    /// across inputs.
    pub fn begin_task(&mut self, name: &str) -> Result<(), Stop> {
        let span = self.current;
        let Some(t) = self.decls.tasks.iter().position(|d| d.name == name) else {
            return Err(Stop::error(span, format!("there is no task `{name}`")));
        };
        self.activate(t, span).map_err(|e| self.fail(e))?;
        self.event(span, &format!("task {name} active"));
        Ok(())
    }

    /// Leaves the active task as a `with` block does on exit: every axis
    /// switches to position, bumplessly, and the correction is taken into
    /// the plan.
    pub fn end_task(&mut self) -> Result<(), Stop> {
        let span = self.current;
        if self.active.is_none() {
            return Err(Stop::error(span, "no task is active"));
        }
        let result = self.leave_task(span).map_err(|e| self.fail(e));
        self.active = None;
        result
    }

    /// Leaving `with`: every axis switches to position, bumplessly; once at
    /// rest the correction is taken into the plan and the frame is base.
    fn leave_task(&mut self, span: Span) -> Exec<()> {
        {
            let m = self.machine.as_mut().expect("machine built");
            for i in 0..6 {
                let keep = ControllerSpec::new(crate::control::Mode::Position);
                m.core.switch(i, &keep).map_err(|e| {
                    Stop::internal(span, crate::units::ParamMessage(&e).to_string())
                })?;
            }
        }
        self.settle(span)?;
        self.fold_into_plan();
        self.event(span, "task ended; correction taken into the plan");
        Ok(())
    }

    /// Takes the correction into the plan and goes back to the base frame
    /// (the robot at rest, every axis under position control).
    fn fold_into_plan(&mut self) {
        let Some(m) = self.machine.as_mut() else {
            return;
        };
        m.core.rebase();
        let folded = m.fold_correction();
        m.plan = folded.plan;
        m.plan_joints = folded.joints;
        m.rotation = nalgebra::Matrix3::identity();
        m.origin = [0.0; 6];
        m.distance_sensor = [None; 6];
    }

    /// After an error or an interrupt, once the robot is halted (every axis
    /// under position control): the active task is no longer active, so no
    /// later change can bring its force control back.
    pub(super) fn drop_task(&mut self) {
        if self.active.take().is_none() {
            return;
        }
        let at_rest =
            self.motion.is_none() && self.machine.as_ref().is_some_and(|m| m.core.at_rest());
        if at_rest {
            self.fold_into_plan();
        }
    }

    /// Refuses a change of task `t` unless it is the active one (what the
    /// checker refuses where it knows the task; a task passed through an
    /// unknown path is checked here).
    fn require_active(&self, t: usize, span: Span) -> Exec<()> {
        if self.active == Some(t) {
            return Ok(());
        }
        let name = &self.decls.tasks[t].name;
        let now = match self.active_task() {
            Some(a) => format!("task `{a}` is active"),
            None => "no task is active".to_string(),
        };
        Err(
            Stop::error(span, format!("task `{name}` cannot be changed here: {now}")).with_help(
                &format!(
            "only the active task can be changed; write the change inside `with {name} {{ ... }}`"
        ),
            ),
        )
    }

    fn switch(&mut self, task: &Ident, axis: &Ident, controller: &Expr, span: Span) -> Exec<()> {
        let t = self.task_index(task)?;
        self.require_active(t, task.span)?;
        let i = *self
            .typed
            .switches
            .get(&span)
            .ok_or_else(|| unresolved(axis.span))?;
        let (spec, sensor) = self.controller_at(controller.span, i)?;
        self.live[i] = spec;
        let m = self.machine.as_mut().expect("an active task has a machine");
        m.distance_sensor[i] = sensor;
        m.core.switch(i, &spec).map_err(|e| {
            Stop::error(
                controller.span,
                format!("axis {}: {}", AXES[i], crate::units::ParamMessage(&e)),
            )
        })
    }

    fn assign(&mut self, target: &[Ident], value: &Expr, span: Span) -> Exec<()> {
        let place = *self
            .typed
            .places
            .get(&span)
            .ok_or_else(|| unresolved(span))?;
        let v = self.eval(value)?;
        match (place, target) {
            (Place::Var, [name]) => match self.var_mut(name)? {
                Some(slot) => {
                    *slot = v;
                    Ok(())
                }
                None => Err(super::eval::not_run(name)),
            },
            (Place::Sensor(p, rule), [sensor, param]) => {
                self.assign_sensor([sensor, param], (p, rule), &v, span)
            }
            (Place::World(p, rule), [_, object, param]) => {
                self.assign_world([object, param], (p, rule), &v, span)
            }
            (Place::Axis { axis, param }, [task, ..]) => {
                self.assign_controller(task, (axis, param), target, &v, (value.span, span))
            }
            _ => Err(unresolved(span)),
        }
    }

    /// `TASK.AXIS.PARAM = V` (`target` as written; the value written at
    /// `at`, in the statement `span`): the active task's controller
    /// retuned, bumplessly.
    fn assign_controller(
        &mut self,
        task: &Ident,
        (i, param): (usize, CtrlParam),
        target: &[Ident],
        v: &Value,
        (at, span): (Span, Span),
    ) -> Exec<()> {
        let t = self.task_index(task)?;
        self.require_active(t, span)?;
        let mut spec = self.live[i];
        // the checker gave the value the parameter's unit: a value of
        // another unit would be taken as a number of this one
        let given = match v {
            Value::Num(q) => Some(q.dim),
            _ => None,
        };
        if let (Some(want), Some(dim)) = (super::eval::param_dim(&spec, i, param), given) {
            if want != dim {
                return Err(Stop::internal(
                    at,
                    format!(
                        "`{}` takes {}, not {}",
                        param.name(),
                        crate::check::types::describe_dim(want),
                        crate::check::types::describe_dim(dim)
                    ),
                ));
            }
        }
        set_param(&mut spec, param, v, at)?;
        let cycle = self.decls.robot.map_or(0.002, |r| r.cycle);
        let message = |e| format!("axis {}: {}", AXES[i], crate::units::ParamMessage(&e));
        spec.validate(cycle)
            .map_err(|e| Stop::error(at, message(e)))?;
        self.live[i] = spec;
        let m = self.machine.as_mut().expect("an active task has a machine");
        m.core
            .retune(i, &spec)
            .map_err(|e| Stop::error(at, message(e)))?;
        let names: Vec<&str> = target.iter().map(|n| n.name.as_str()).collect();
        let text = format!("{} = {v}", names.join("."));
        self.event(span, &text);
        Ok(())
    }

    /// `world.OBJECT.PARAM = V`.
    fn assign_world(
        &mut self,
        [object, param]: [&Ident; 2],
        which: (ShapeParam, &Param),
        v: &Value,
        span: Span,
    ) -> Exec<()> {
        let world = match self.machine.as_mut() {
            Some(m) => m.target.simulation().map(|s| s.world_mut()),
            None => Some(&mut self.decls.world),
        }
        .ok_or_else(|| Stop::error(span, "the world can only be changed in simulation"))?;
        let obj = world.find_mut(&object.name).ok_or_else(|| {
            Stop::error(object.span, format!("no world object `{}`", object.name))
        })?;
        set_shape_param(&mut obj.shape, which, param, v, span)?;
        let text = format!("world.{}.{} = {v}", object.name, param.name);
        self.event(span, &text);
        Ok(())
    }
}

/// A place the checker resolved nothing for: a bug of the checker.
fn unresolved(span: Span) -> Stop {
    Stop::unresolved(span, "place")
}

/// `world.OBJECT.PARAM = V`: one parameter of a world object's shape
/// (`param` as written), within its range of the table (`rule`).
fn set_shape_param(
    shape: &mut Shape,
    (which, rule): (ShapeParam, &Param),
    param: &Ident,
    v: &Value,
    span: Span,
) -> Exec<()> {
    let num = || within(rule, super::setup::quantity(v, span)?, span);
    let vector = || super::setup::vector3(v, span).map(nalgebra::Vector3::from);
    match (shape, which) {
        (Shape::Spring { at, .. }, ShapeParam::At) => *at = num()?,
        (
            Shape::Spring { stiffness, .. } | Shape::Plane { stiffness, .. },
            ShapeParam::Stiffness,
        ) => *stiffness = num()?,
        (Shape::Plane { friction, .. }, ShapeParam::Friction) => *friction = num()?,
        (shape, ShapeParam::Exponent) => shape.law_mut().exponent = num()?,
        (shape, ShapeParam::ReferenceDepth) => shape.law_mut().reference = num()?,
        (Shape::Plane { vibration, .. }, ShapeParam::Vibration) => vibration.amplitude = num()?,
        (Shape::Plane { vibration, .. }, ShapeParam::Frequency) => vibration.frequency = num()?,
        (Shape::Plane { point, .. }, ShapeParam::Point) => *point = vector()?,
        (Shape::Plane { normal, .. }, ShapeParam::Normal) => {
            let n = vector()?;
            let norm = n.norm();
            if !(norm > 0.0) {
                return Err(Stop::error(span, "the plane's normal must not be zero"));
            }
            *normal = n / norm
        }
        _ => {
            return Err(Stop::error(
                param.span,
                format!("this world object has no parameter `{}`", param.name),
            ))
        }
    }
    Ok(())
}

/// Whether a loop goes on after a pass that ended with `pass`: `break` ends
/// it, `continue` and the end of the body go on, anything else is passed on.
fn next_pass(pass: Exec<()>) -> Exec<bool> {
    match pass {
        Ok(()) | Err(Stop::Jump(Jump::Continue)) => Ok(true),
        Err(Stop::Jump(Jump::Break)) => Ok(false),
        Err(e) => Err(e),
    }
}

/// Whether a statement moves the robot or lets time pass: its text goes
/// into the trace as it starts.
fn is_motion(kind: &StmtKind) -> bool {
    matches!(
        kind,
        StmtKind::Move { .. }
            | StmtKind::Wait { .. }
            | StmtKind::WaitUntil { .. }
            | StmtKind::With { .. }
            | StmtKind::Switch { .. }
            | StmtKind::Zero { .. }
    )
}
