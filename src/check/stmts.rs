//! Statements and declarations: scopes, the robot, sensors, world and tasks,
//! motions, waits, `with`, `switch`, and user functions (checked at each
//! call with the arguments' kinds, memoised). Assignments are in `places`.

use crate::diag::code;
use std::mem;

use super::builtins::{self, Signature};
use super::context::{
    Active, AxisChange, AxisInfo, Ctx, FnInfo, Item, RobotInfo, SensorInfo, TaskInfo, TaskRef,
    WorldInfo, WorldObjectInfo, MAX_CALL_DEPTH, MAX_INSTANTIATIONS,
};
use super::decls::{show, Given};
use super::exprs::Val;
use super::types::Ty;
use crate::diag::suggest;
use crate::spec::RobotKind;
use crate::syntax::ast::{AxisDecl, Block, Call, Expr, Ident, Stmt, StmtKind, WorldObject};
use crate::syntax::span::Span;
use crate::units::Dim;

impl Ctx {
    /// Checks the top-level statements of one file; returns those to run.
    pub fn file_stmts(&mut self, mut stmts: Vec<Stmt>) -> Vec<Stmt> {
        self.check_stmts(&stmts);
        stmts.retain(|s| !matches!(s.kind, StmtKind::Use { .. }));
        stmts
    }

    /// Checks the top-level statements of one file.
    pub fn check_stmts(&mut self, stmts: &[Stmt]) {
        for s in stmts {
            collect_decls(s, &mut self.later);
            collect_assigned(s, &mut self.reassigned);
        }
        for s in stmts {
            self.stmt(s, true);
        }
    }

    /// Checks the statements of a block in a new scope.
    pub fn block(&mut self, b: &Block) {
        self.locals.push(Vec::new());
        for s in &b.stmts {
            self.stmt(s, false);
        }
        self.locals.pop();
    }

    /// Checks the body of a loop, where `break` and `continue` may stand.
    /// A loop's body, which may run no times or many: checked from the
    /// axes' controllers before the loop widened by those it was found to
    /// end with (an earlier pass's, `Ctx::loop_ends`), and leaving them
    /// widened by those before it.
    pub(super) fn loop_body(&mut self, b: &Block) {
        let mark = self.axes_log.len();
        if let Some(ends) = self.loop_ends.get(&b.span).cloned() {
            self.widen_axes(&ends);
        }
        let start = self.changes_since(mark);
        self.loops += 1;
        self.loop_exits.push((mark, Vec::new()));
        self.block(b);
        let (_, exits) = self.loop_exits.pop().unwrap_or_default();
        self.loops -= 1;
        // the body ends at its end, or at a `break` or a `continue`
        self.widen_axes(&exits);
        let end = self.changes_since(mark);
        let before = self.values_before(mark);
        // a second pass of the body starts from its end: a controller its
        // start was not checked with is checked in another pass (the start
        // of an axis the ends did not widen is what it was before)
        let at_start = |c: &AxisChange| {
            start
                .iter()
                .chain(&before)
                .find(|s| (s.task, s.axis) == (c.task, c.axis))
        };
        let widened = end.iter().any(|c| match at_start(c) {
            Some(s) => c
                .info
                .possible()
                .any(|sig| !s.info.possible().any(|k| std::ptr::eq(k, sig))),
            None => true,
        });
        if widened {
            let mut ends = self.loop_ends.get(&b.span).cloned().unwrap_or_default();
            merge_changes(&mut ends, &end);
            self.loop_ends.insert(b.span, ends);
            self.task_vars_widened = true;
        }
        // and the loop may not run at all
        self.widen_axes(&before);
    }

    /// Sets axis `a` of task `t` to `info`, logging what it was.
    pub(super) fn set_axis(&mut self, t: usize, a: usize, info: AxisInfo) {
        if self.tasks[t].axes[a].same_as(&info) {
            return;
        }
        self.axes_hash = self
            .axes_hash
            .wrapping_sub(axis_hash(t, a, &self.tasks[t].axes[a]))
            .wrapping_add(axis_hash(t, a, &info));
        let old = std::mem::replace(&mut self.tasks[t].axes[a], info);
        self.axes_log.push(AxisChange {
            task: t,
            axis: a,
            info: old,
        });
    }

    /// The axes changed since `mark` (a length of `axes_log`), as they are.
    pub(super) fn changes_since(&self, mark: usize) -> Vec<AxisChange> {
        let mut changed = self.values_before(mark);
        for c in &mut changed {
            c.info = self.tasks[c.task].axes[c.axis].clone();
        }
        changed
    }

    /// The axes changed since `mark`, as they were at `mark`.
    pub(super) fn values_before(&self, mark: usize) -> Vec<AxisChange> {
        let mut before: Vec<AxisChange> = Vec::new();
        for c in &self.axes_log[mark.min(self.axes_log.len())..] {
            if !before.iter().any(|k| (k.task, k.axis) == (c.task, c.axis)) {
                before.push(c.clone());
            }
        }
        before
    }

    /// Puts the axes back as they were at `mark`.
    pub(super) fn undo_to(&mut self, mark: usize) {
        while self.axes_log.len() > mark {
            let Some(c) = self.axes_log.pop() else {
                break;
            };
            let now = &self.tasks[c.task].axes[c.axis];
            self.axes_hash = self
                .axes_hash
                .wrapping_sub(axis_hash(c.task, c.axis, now))
                .wrapping_add(axis_hash(c.task, c.axis, &c.info));
            self.tasks[c.task].axes[c.axis] = c.info;
        }
    }

    /// Widens each axis of `changes` by the controllers it has there.
    pub(super) fn widen_axes(&mut self, changes: &[AxisChange]) {
        for c in changes {
            let mut axis = self.tasks[c.task].axes[c.axis].clone();
            if axis.widen(&c.info) {
                self.set_axis(c.task, c.axis, axis);
            }
        }
    }

    /// Sets each axis of `changes` to what it has there.
    pub(super) fn apply_axes(&mut self, changes: &[AxisChange]) {
        for c in changes {
            self.set_axis(c.task, c.axis, c.info.clone());
        }
    }

    fn top_only(&mut self, s: &Stmt, top: bool, what: &str) -> bool {
        if !top || !self.locals.is_empty() {
            let d = self.error(
                code::PLACE,
                s.span,
                format!("{what} is declared at the top level of a file only"),
            );
            d.label = "inside a block".into();
            d.help = Some("move it out of the block".into());
            return false;
        }
        true
    }

    fn module_forbids(&mut self, s: &Stmt, what: &str) -> bool {
        if self.file.in_module && self.returns.is_empty() && self.locals.is_empty() {
            let d = self.error(
                code::MODULE,
                s.span,
                format!("a module cannot contain {what}"),
            );
            d.label = "not allowed in a module".into();
            d.help = Some(
                "modules hold `let`, `fn`, `frame`, `task` and `use`; move this into the program"
                    .into(),
            );
            return true;
        }
        false
    }

    /// Notes a statement that needs the robot declared first.
    fn needs_robot(&mut self, span: Span, motion: bool) {
        if self.returns.is_empty() && self.robot.is_none() {
            if motion && self.robotless.is_none() {
                self.robotless = Some(span);
            }
            if !self.file.in_module && self.first_robot_user.is_none() {
                self.first_robot_user = Some(span);
            }
        }
    }

    /// Checks one statement (`top`: at the top level of a file), one
    /// function per kind.
    fn stmt(&mut self, s: &Stmt, top: bool) {
        match &s.kind {
            StmtKind::Use { path } => self.use_stmt(s, top, path),
            StmtKind::Robot { call } => self.robot_stmt(s, top, call),
            StmtKind::Sensor { name, call } => self.sensor_stmt(s, top, name, call),
            StmtKind::World { objects } => self.world_stmt(s, top, objects),
            StmtKind::Frame { name, value } => self.frame_stmt(s, top, name, value),
            StmtKind::Task { name, frame, axes } => self.task_stmt(s, top, name, frame, axes),
            StmtKind::Fn { name, params, body } => self.fn_stmt(s, top, name, params, body),
            StmtKind::Let { name, value } => self.let_stmt(name, value),
            StmtKind::Assign { target, value } => self.assign(target, value, s.span),
            StmtKind::If {
                cond,
                then,
                otherwise,
            } => self.if_stmt(cond, then, otherwise.as_ref()),
            StmtKind::While { cond, body } => self.while_stmt(cond, body),
            StmtKind::Repeat { count, body } => self.repeat_stmt(count, body),
            StmtKind::For {
                var,
                start,
                end,
                body,
            } => self.for_stmt(var, start, end, body),
            StmtKind::With { task, body } => self.with(task, body, s.span),
            StmtKind::Switch {
                task,
                axis,
                controller,
            } => self.switch(s.span, task, axis, controller),
            StmtKind::Move {
                kind,
                target,
                speed,
                accel,
                until,
                ..
            } => {
                if self.robot_action(s, "a motion") {
                    self.motion(
                        s.span,
                        *kind,
                        target,
                        [speed.as_ref(), accel.as_ref()],
                        until.as_ref(),
                    );
                }
            }
            StmtKind::Wait { duration } => {
                if self.robot_action(s, "a wait") {
                    self.wait(duration);
                }
            }
            StmtKind::WaitUntil {
                cond,
                timeout,
                otherwise,
            } => {
                if self.robot_action(s, "a wait") {
                    self.wait_until(cond, timeout.as_ref(), otherwise.as_ref());
                }
            }
            StmtKind::Break | StmtKind::Continue => self.break_or_continue(s),
            StmtKind::Return { value } => self.return_stmt(s.span, value.as_ref()),
            StmtKind::Zero { sensor, window, .. } => {
                if self.robot_action(s, "`zero`") {
                    self.zero(sensor, window.as_ref());
                }
            }
            StmtKind::Expr { expr } => self.expr_stmt(expr, top),
        }
    }

    /// A statement that moves or waits for the robot: not in a module, and
    /// after the robot's declaration. Whether to check it further.
    fn robot_action(&mut self, s: &Stmt, what: &str) -> bool {
        if self.module_forbids(s, what) {
            return false;
        }
        self.needs_robot(s.span, true);
        true
    }

    /// `use a.b`, at the top level.
    fn use_stmt(&mut self, s: &Stmt, top: bool, path: &[Ident]) {
        if self.top_only(s, top, "`use`") {
            self.use_module(path);
        }
    }

    /// `robot = ...`, at the top level of a program.
    fn robot_stmt(&mut self, s: &Stmt, top: bool, call: &Call) {
        if self.top_only(s, top, "the robot") && !self.module_forbids(s, "a robot declaration") {
            self.robot_decl(call, s.span);
        }
    }

    /// `sensor NAME = ...`, at the top level of a program.
    fn sensor_stmt(&mut self, s: &Stmt, top: bool, name: &Ident, call: &Call) {
        if self.top_only(s, top, "a sensor") && !self.module_forbids(s, "a sensor declaration") {
            self.needs_robot(s.span, false);
            self.sensor_decl(name, call, s.span);
        }
    }

    /// `world { ... }`, at the top level of a program.
    fn world_stmt(&mut self, s: &Stmt, top: bool, objects: &[WorldObject]) {
        if self.top_only(s, top, "the world") && !self.module_forbids(s, "a world block") {
            self.needs_robot(s.span, false);
            self.world_decl(objects, s.span);
        }
    }

    /// `frame NAME = VALUE`: the value is checked anywhere, declared at the
    /// top level only.
    fn frame_stmt(&mut self, s: &Stmt, top: bool, name: &Ident, value: &Expr) {
        let v = self.expr(value);
        self.want_kind(&v, value.span, Ty::Frame, "a frame declaration");
        if self.top_only(s, top, "a frame") {
            self.declare(name, Item::Frame, None);
        }
    }

    /// `task NAME in FRAME { ... }`, at the top level.
    fn task_stmt(&mut self, s: &Stmt, top: bool, name: &Ident, frame: &Expr, axes: &[AxisDecl]) {
        if self.top_only(s, top, "a task") {
            self.needs_robot(s.span, false);
            self.task_decl(name, frame, axes, s.span);
        }
    }

    /// `fn NAME(PARAMS) { BODY }`, at the top level.
    fn fn_stmt(&mut self, s: &Stmt, top: bool, name: &Ident, params: &[Ident], body: &Block) {
        if self.top_only(s, top, "a function") {
            self.fn_decl(name, params, body);
        }
    }

    /// `switch T.AXIS to CONTROLLER`: the axis's controller from here on.
    fn switch(&mut self, span: Span, task: &Ident, axis: &Ident, controller: &Expr) {
        if let Some(a) = builtins::axis_index(&axis.name) {
            self.typed.switches.insert(span, a);
        }
        if let Some((tasks, a)) = self.task_axis(task, axis) {
            let whole = Span {
                end: axis.span.end,
                ..span
            };
            if let [t] = tasks[..] {
                self.only_active(t, whole, "`switch` of an axis of task");
            }
            if let Some(sig) = self.controller(controller, a, axis.span) {
                if let [t] = tasks[..] {
                    let axis = AxisInfo {
                        controller: sig,
                        alternatives: Vec::new(),
                        ..self.tasks[t].axes[a].clone()
                    };
                    self.set_axis(t, a, axis);
                } else {
                    // a variable holding one of several tasks: each may be
                    // the one switched, or not
                    let switched = AxisInfo {
                        controller: sig,
                        alternatives: Vec::new(),
                        declared: None,
                    };
                    for t in tasks {
                        let mut axis = self.tasks[t].axes[a].clone();
                        if axis.widen(&switched) {
                            self.set_axis(t, a, axis);
                        }
                    }
                }
            }
        } else {
            // the controller's units still follow the axis: `rx` is rotational
            let a = builtins::axis_index(&axis.name).unwrap_or(0);
            self.controller(controller, a, axis.span);
        }
    }

    fn want_kind(&mut self, v: &Val, span: Span, want: Ty, what: &str) {
        if v.ty != want && !v.ty.is_unknown() {
            let d = self.error(
                code::KIND,
                span,
                format!("{what} needs {want}, found {}", v.ty),
            );
            d.label = format!("this is {}", v.ty);
            if want == Ty::Frame {
                d.help = Some("build a frame from `base`, `tool`, `trans(x, y, z)`, `rot_x(a)`, ... composed with `*`".into());
            }
        }
    }

    fn robot_decl(&mut self, call: &Call, span: Span) {
        if let Some(first) = &self.robot {
            let first = first.span;
            let d = self.error(code::ROBOT, span, "a program declares exactly one robot");
            d.label = "second robot".into();
            d.related.push((first, "first robot declared here".into()));
            return;
        }
        if let Some(user) = self.first_robot_user {
            let d = self.error(
                code::ROBOT,
                span,
                "the robot must be declared before sensors, the world, tasks and motions",
            );
            d.label = "declared too late".into();
            d.related.push((user, "needs the robot".into()));
            d.help = Some("move `robot = ...` to the top of the program".into());
        }
        self.robotless = None;
        let Some(sig) = self.constructor(builtins::robots(), &call.callee, "robot") else {
            self.robot = Some(RobotInfo {
                model: None,
                span,
                cycle: None,
                limits: [[None; 2]; 2],
                servo: None,
            });
            return;
        };
        let given = self.signature_call(sig, &call.callee, &call.args, false);
        let decl = super::typed::robot(sig, &given, call.span).map(super::typed::Decl::Robot);
        self.record(span, decl);
        let cycle = given
            .iter()
            .find(|g| g.param.name == "cycle")
            .and_then(|g| g.val.konst);
        // a constant given, or the table's default
        let konst = |name: &str| match given.iter().find(|g| g.param.name == name) {
            Some(g) => g.val.konst,
            None => match sig.param(name).map(|p| p.default) {
                Some(builtins::Fallback::Num(x)) => Some(x),
                _ => None,
            },
        };
        let servo = match sig.name {
            "manutec_r2" => Some(crate::spec::MANUTEC_R2.servo),
            _ => konst("omega").zip(konst("zeta")),
        };
        if sig.name == "decoupled" {
            self.plant_discretises(servo, &given);
        }
        let limits = match sig.name {
            "manutec_r2" => [
                [Some(builtins::ARM_V_MAX), Some(builtins::ARM_ROT_V_MAX)],
                [Some(builtins::ARM_A_MAX), Some(builtins::ARM_ROT_A_MAX)],
            ],
            _ => {
                let (v, a) = (konst("v_max"), konst("a_max"));
                [[v, v], [a, a]]
            }
        };
        self.robot = Some(RobotInfo {
            model: crate::spec::RobotKind::from_name(sig.name),
            span,
            cycle,
            limits,
            servo,
        });
    }

    /// Refuses the decoupled robot's constant `omega` and `zeta` (`servo`)
    /// if the position loop's discretisation overflows even on the finest
    /// tick the simulation may run on (a coarser one overflows sooner).
    fn plant_discretises(&mut self, servo: Option<(f64, f64)>, given: &[Given]) {
        let Some((omega, zeta)) = servo else {
            return;
        };
        let finest = crate::spec::MIN_TICK_NS as f64 * 1e-9;
        if crate::control::model::SecondOrder::new(omega, zeta, finest).is_finite() {
            return;
        }
        let at = |name: &str| {
            given
                .iter()
                .find(|g| g.param.name == name)
                .map(|g| g.value_span)
        };
        let (Some(omega_at), Some(zeta_at)) = (at("omega"), at("zeta")) else {
            return;
        };
        let d = self.error(
            code::RANGE,
            omega_at,
            format!(
                "the robot's omega of {} and zeta of {} overflow the position loop's discretisation",
                show(omega, Dim::RATE),
                crate::units::format_number(zeta)
            ),
        );
        d.label = format!("this is {}", show(omega, Dim::RATE));
        d.related.push((zeta_at, "with this zeta".into()));
        d.help = Some("the paper's position loop has omega = 50/s and zeta = 0.75".into());
    }

    fn constructor(
        &mut self,
        table: &'static [Signature],
        callee: &Ident,
        what: &str,
    ) -> Option<&'static Signature> {
        if let Some(sig) = builtins::find(table, &callee.name) {
            return Some(sig);
        }
        let names: Vec<&str> = table.iter().map(|s| s.name).collect();
        let s = suggest(&callee.name, names.iter().copied());
        let d = self.error(
            code::NAME,
            callee.span,
            format!("unknown {what} `{}`", callee.name),
        );
        d.label = format!("not a {what}");
        d.help = Some(match s {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("{what}s are {}", names.join(", ")),
        });
        None
    }

    fn sensor_decl(&mut self, name: &Ident, call: &Call, span: Span) {
        let Some(sig) = self.constructor(builtins::sensors(), &call.callee, "sensor") else {
            for a in &call.args {
                self.expr(&a.value);
            }
            return;
        };
        let kind = if sig.name == "distance" {
            builtins::SensorKind::Distance
        } else {
            builtins::SensorKind::ForceTorque
        };
        let given = self.signature_call(sig, &call.callee, &call.args, false);
        let distance_index = self
            .sensors
            .iter()
            .filter(|s| s.kind == builtins::SensorKind::Distance)
            .count();
        let decl = super::typed::sensor(sig, &given, distance_index, call.span);
        self.record(span, decl.map(super::typed::Decl::Sensor));
        self.tool_load_without_gravity(&given);
        self.sensor_period(&given);
        self.sensor_timeout(&given);
        self.sensor_delay(&given);
        if kind == builtins::SensorKind::ForceTorque {
            self.one_force_torque(call);
        }
        let delay = given
            .iter()
            .find(|g| g.param.name == "delay")
            .and_then(|g| g.val.konst.map(|x| (x, g.value_span)));
        let index = self.sensors.len();
        self.typed
            .names
            .insert(name.span, super::typed::Slot::Sensor(index));
        self.sensors.push(SensorInfo {
            name: name.name.clone(),
            kind,
            span: name.span,
            delay,
        });
        self.declare(name, Item::Sensor(index), None);
    }

    /// Warns of a sensor's `tool_*` parameters on the decoupled robot: the
    /// paper's idealised plant, where no gravity reaches the sensor, so a
    /// declared tool load only leaves a residual.
    fn tool_load_without_gravity(&mut self, given: &[Given]) {
        if self
            .robot
            .as_ref()
            .is_some_and(|r| r.model == Some(RobotKind::Decoupled))
        {
            for g in given.iter().filter(|g| g.param.name.starts_with("tool_")) {
                self.push(
                    crate::diag::Diag::warning(
                        code::NO_EFFECT,
                        g.span,
                        format!(
                            "`{}`: no gravity acts on the decoupled robot's sensor",
                            g.param.name
                        ),
                    )
                    .with_label("compensates a weight that is not there")
                    .with_help("remove it, or declare `robot = manutec_r2(..., load: ...)`"),
                );
            }
        }
    }

    /// A sensor's `period`: at least the robot's control cycle.
    fn sensor_period(&mut self, given: &[Given]) {
        let cycle = self.robot.as_ref().and_then(|r| r.cycle);
        if let (Some(period), Some(cycle)) =
            (given.iter().find(|g| g.param.name == "period"), cycle)
        {
            if let Some(p) = period.val.konst {
                if p > 0.0 && p < cycle {
                    let robot_span = self.robot.as_ref().map(|r| r.span);
                    let d = self.error(
                        code::RANGE,
                        period.value_span,
                        "a sensor's period must be at least the control cycle",
                    );
                    d.label = format!("this is {}", show(p, Dim::TIME));
                    d.help = Some(format!("allowed: {} or more", show(cycle, Dim::TIME)));
                    if let Some(r) = robot_span {
                        d.related.push((r, "the cycle is set here".into()));
                    }
                }
            }
        }
    }

    /// A force-torque sensor's constant `timeout` against its constant
    /// `period` and the robot's constant cycle: the cycle sees a new sample
    /// at most every `ceil(period / cycle)` cycles, and the supervision
    /// counts the time since the last one at each cycle that has none, up
    /// to that gap less one cycle; a timeout below that faults in every run.
    fn sensor_timeout(&mut self, given: &[Given]) {
        let find = |name: &str| given.iter().find(|g| g.param.name == name);
        let (Some(timeout), Some(period)) = (find("timeout"), find("period")) else {
            return;
        };
        let robot = self.robot.as_ref().and_then(|r| Some((r.cycle?, r.span)));
        let (Some(t), Some(p), Some((cycle, robot_span))) =
            (timeout.val.konst, period.val.konst, robot)
        else {
            return;
        };
        let (p_ns, cycle_ns) = ((p * 1e9).round() as u64, (cycle * 1e9).round() as u64);
        if t.is_nan() || t <= 0.0 || p_ns < cycle_ns || cycle_ns == 0 {
            return;
        }
        let gap = p_ns.div_ceil(cycle_ns) as f64 * cycle;
        let bound = gap - cycle;
        if bound <= t + 1e-9 {
            return;
        }
        let d = self.error(
            code::RANGE,
            timeout.value_span,
            format!(
                "a sensor timeout of {} can never be met: the cycle sees a new sample only every {}",
                show(t, Dim::TIME),
                show(gap, Dim::TIME)
            ),
        );
        d.label = format!("this is {}", show(t, Dim::TIME));
        d.related
            .push((period.value_span, "the sample period".into()));
        d.related.push((robot_span, "the cycle is set here".into()));
        d.help = Some(format!(
            "allowed: at least {} (the period rounded up to whole cycles, less one cycle); leave it out for the default, four periods",
            show(bound, Dim::TIME)
        ));
    }

    /// A sensor's `delay`: at most the dead time a sensor can have.
    fn sensor_delay(&mut self, given: &[Given]) {
        if let Some(g) = given.iter().find(|g| g.param.name == "delay") {
            let max = crate::spec::MAX_SENSOR_DELAY;
            if let Some(x) = g.val.konst.filter(|x| *x > max) {
                let d = self.error(
                    code::RANGE,
                    g.value_span,
                    format!(
                        "a sensor's dead time must be at most {}",
                        show(max, Dim::TIME)
                    ),
                );
                d.label = format!("this is {}", show(x, Dim::TIME));
                d.help = Some(format!("allowed: up to {}", show(max, Dim::TIME)));
            }
        }
    }

    /// Refuses a second force-torque sensor (`call` declares one).
    fn one_force_torque(&mut self, call: &Call) {
        if let Some(first) = self
            .sensors
            .iter()
            .find(|s| s.kind == builtins::SensorKind::ForceTorque)
            .map(|s| s.span)
        {
            let d = self.error(
                code::SENSOR,
                call.callee.span,
                "only one force-torque sensor can be simulated",
            );
            d.label = "a second force-torque sensor".into();
            d.related.push((first, "the first is declared here".into()));
            d.help = Some("declare one wrist sensor".into());
        }
    }

    fn world_decl(&mut self, objects: &[WorldObject], stmt: Span) {
        // Point at the keyword `world`, not the whole block.
        let span = Span {
            end: (stmt.start + 5).min(stmt.end),
            ..stmt
        };
        if let Some(w) = &self.world {
            let first = w.span;
            let d = self.error(code::WORLD, span, "a program has at most one world block");
            d.label = "second world".into();
            d.related.push((first, "first world here".into()));
            d.help = Some("put every object into one `world { }`".into());
            return;
        }
        if self.robot.is_none() {
            let d = self.error(
                code::WORLD,
                span,
                "a world needs a robot declared before it",
            );
            d.label = "no robot yet".into();
            d.help = Some(
                "declare `robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)` first".into(),
            );
        }
        let mut infos: Vec<WorldObjectInfo> = Vec::new();
        let mut typed = Vec::new();
        for o in objects {
            if let Some((info, decl)) = self.world_object(o, &infos) {
                infos.push(info);
                typed.push(decl);
            }
        }
        let typed: Option<Vec<_>> = typed.into_iter().collect();
        self.record(stmt, typed.map(super::typed::Decl::World));
        self.world = Some(WorldInfo {
            span,
            objects: infos,
        });
    }

    /// One object of the world block, after the objects `before` it, with
    /// its typed declaration (`None` if it did not resolve); `None` for an
    /// unknown kind of object.
    fn world_object(
        &mut self,
        o: &WorldObject,
        before: &[WorldObjectInfo],
    ) -> Option<(WorldObjectInfo, Option<super::typed::WorldObjectDecl>)> {
        let Some(sig) = self.constructor(builtins::world_objects(), &o.call.callee, "world object")
        else {
            for a in &o.call.args {
                self.expr(&a.value);
            }
            return None;
        };
        // A spring's dimensions follow its axis.
        let axis = o
            .call
            .args
            .iter()
            .find_map(|a| match (&a.name, &a.value.kind) {
                (Some(n), crate::syntax::ast::ExprKind::Name(id)) if n.name == "axis" => {
                    builtins::axis_index(&id.name)
                }
                _ => None,
            });
        let rot = axis.is_some_and(builtins::is_rotational);
        let given = self.signature_call(sig, &o.call.callee, &o.call.args, rot);
        let name = o.name.as_ref().map(|n| n.name.clone());
        let decl = super::typed::world_object(sig, &given, name, o.call.span);
        self.needs_partner(&given, "vibration", "frequency", "frequency: 40 Hz");
        self.needs_partner(&given, "frequency", "vibration", "vibration: 2 N");
        if let Some(n) = &o.name {
            if let Some(first) = before
                .iter()
                .find(|i| i.name.as_deref() == Some(n.name.as_str()))
            {
                let first = first.span;
                let d = self.error(
                    code::REDECLARED,
                    n.span,
                    format!("world object `{}` is declared twice", n.name),
                );
                d.label = "declared again".into();
                d.related.push((first, "first declared here".into()));
            }
        }
        let info = WorldObjectInfo {
            name: o.name.as_ref().map(|n| n.name.clone()),
            signature: sig,
            axis,
            span: o.span,
        };
        Some((info, decl))
    }

    fn task_decl(&mut self, name: &Ident, frame: &Expr, axes: &[AxisDecl], span: Span) {
        let f = self.expr(frame);
        self.want_kind(&f, frame.span, Ty::Frame, "`task ... in`");
        let position =
            builtins::controller("position").expect("position is in the controller table");
        let mut info = TaskInfo {
            name: name.name.clone(),
            span: name.span,
            axes: (0..6)
                .map(|_| AxisInfo {
                    controller: position,
                    alternatives: Vec::new(),
                    declared: None,
                })
                .collect(),
        };
        for a in axes {
            let Some(i) = builtins::axis_index(&a.axis.name) else {
                self.bad_axis(&a.axis);
                self.controller(&a.controller, 0, a.axis.span);
                continue;
            };
            if let Some(first) = info.axes[i].declared {
                let d = self.error(
                    code::AXIS,
                    a.axis.span,
                    format!("axis `{}` is given two controllers", a.axis.name),
                );
                d.label = "second controller".into();
                d.related.push((first, "first given here".into()));
                d.help = Some(
                    "give each axis one controller; use `switch` to change it while running".into(),
                );
                continue;
            }
            info.axes[i].declared = Some(a.axis.span);
            if let Some(sig) = self.controller(&a.controller, i, a.axis.span) {
                info.axes[i].controller = sig;
            }
        }
        self.record_task(name, frame, axes, span);
        let index = self.tasks.len();
        let t = self.tasks.len();
        for (a, axis) in info.axes.iter().enumerate() {
            self.axes_hash = self.axes_hash.wrapping_add(axis_hash(t, a, axis));
        }
        self.tasks.push(info);
        self.declare(name, Item::Task(index), None);
        self.typed
            .names
            .insert(name.span, super::typed::Slot::Task(index));
    }

    /// The typed declaration of a task: each axis's controller, as
    /// [`Ctx::controller`] resolved it.
    fn record_task(&mut self, name: &Ident, frame: &Expr, axes: &[AxisDecl], span: Span) {
        let mut typed = Vec::with_capacity(axes.len());
        for a in axes {
            let Some(i) = builtins::axis_index(&a.axis.name) else {
                return self.unresolved(a.axis.span);
            };
            match self.typed.controllers.get(&a.controller.span) {
                Some(c) => typed.push((i, c.clone())),
                None => return self.unresolved(a.controller.span),
            }
        }
        let decl = super::typed::TaskDecl {
            name: name.name.clone(),
            frame: frame.clone(),
            axes: typed,
        };
        self.record(span, Some(super::typed::Decl::Task(decl)));
    }

    fn fn_decl(&mut self, name: &Ident, params: &[Ident], body: &Block) {
        for (i, p) in params.iter().enumerate() {
            if let Some(first) = params[..i].iter().find(|q| q.name == p.name) {
                let d = self.error(
                    code::REDECLARED,
                    p.span,
                    format!("parameter `{}` is named twice", p.name),
                );
                d.label = "again".into();
                d.related.push((first.span, "first here".into()));
            }
        }
        let index = self.fns.len();
        self.declare(name, Item::Function(index), None);
        self.typed
            .names
            .insert(name.span, super::typed::Slot::Function(index));
        self.fns.push(FnInfo {
            name: name.clone(),
            params: params.to_vec(),
            body: std::sync::Arc::new(body.clone()),
            visible: self.globals.len(),
        });
        // Check the body once with unknown arguments: finds names and errors
        // that do not depend on the arguments.
        let tys = vec![Ty::Unknown; params.len()];
        let saved = self.active_with.take();
        let saved_active = std::mem::replace(&mut self.active, Active::Unknown);
        let sites = std::mem::take(&mut self.call_sites);
        self.instantiate(index, tys);
        self.call_sites = sites;
        self.active_with = saved;
        self.active = saved_active;
    }

    /// Checks a call of a user function with its arguments.
    pub fn call_fn(&mut self, f: usize, call: &Call) -> Val {
        let mut tys = Vec::new();
        for arg in &call.args {
            if let Some(n) = &arg.name {
                let d = self.error(code::ARG, n.span, "functions take unnamed arguments only");
                d.label = "named".into();
            }
            let v = self.expr(&arg.value);
            if v.ty == Ty::Nothing {
                self.error(code::KIND, arg.value.span, "this gives no value")
                    .label = "no value".into();
            }
            tys.push(v.ty);
        }
        let info = &self.fns[f];
        if tys.len() != info.params.len() {
            let (n, decl, fname) = (info.params.len(), info.name.span, info.name.name.clone());
            let names: Vec<String> = info.params.iter().map(|p| p.name.clone()).collect();
            let d = self.error(
                code::ARITY,
                call.span,
                format!(
                    "`{fname}` takes {}, given {}",
                    plural(n, "argument"),
                    tys.len()
                ),
            );
            d.label = "wrong number of arguments".into();
            d.related.push((
                decl,
                format!("`{fname}({})` declared here", names.join(", ")),
            ));
            return Val::unknown();
        }
        self.call_sites.push(call.span);
        let v = self.instantiate(f, tys);
        self.call_sites.pop();
        v
    }

    fn instantiate(&mut self, f: usize, tys: Vec<Ty>) -> Val {
        let key = (f, tys, self.active, self.axes_hash);
        if let Some((t, effect)) = self.memo.get(&key).cloned() {
            if matches!(t, Ty::Unknown) && effect.is_empty() {
                self.recursion_hits += 1;
            }
            self.apply_axes(&effect);
            return Val::of(t);
        }
        let mark = self.axes_log.len();
        if self.returns.len() >= MAX_CALL_DEPTH || self.instantiations >= MAX_INSTANTIATIONS {
            return Val::unknown();
        }
        self.instantiations += 1;
        self.memo.insert(key.clone(), (Ty::Unknown, Vec::new()));
        let info = self.fns[f].clone();
        let hits = self.recursion_hits;
        let mut ty = self.check_body(&info, &key.1, mark);
        if self.recursion_hits > hits && !ty.is_unknown() {
            // a recursive call took the value as unknown: check the body
            // again with the kind it returns (`1 m + f(n - 1)` where f
            // returns a force passed), from the axes it started with
            let effect = self.changes_since(mark);
            self.undo_to(mark);
            self.memo.insert(key.clone(), (ty.clone(), effect));
            ty = self.check_body(&info, &key.1, mark);
        }
        let effect = self.changes_since(mark);
        self.memo.insert(key, (ty.clone(), effect));
        Val::of(ty)
    }

    /// Checks the body of function `info` called with arguments of kinds
    /// `tys`, its axes' changes logged from `mark`: the kind it returns.
    fn check_body(&mut self, info: &FnInfo, tys: &[Ty], mark: usize) -> Ty {
        let saved_locals = mem::take(&mut self.locals);
        let saved_visible = mem::replace(&mut self.visible_globals, info.visible);
        self.locals.push(Vec::new());
        for (p, t) in info.params.iter().zip(tys) {
            if !self.locals[0].iter().any(|b| b.name == p.name) {
                // a parameter assigned another task holds it from the start
                let t = match (t, self.task_vars.get(&p.span)) {
                    (Ty::Task(given), Some(all)) => Ty::Task(given.union(all)),
                    _ => t.clone(),
                };
                self.declare(p, Item::Var(t), None);
            }
        }
        self.returns.push(None);
        // a loop around the call is no loop for the body's `break`
        let saved_loops = std::mem::take(&mut self.loops);
        let saved_exits = std::mem::take(&mut self.loop_exits);
        self.fn_exits.push((mark, Vec::new()));
        for s in &info.body.stmts {
            self.stmt(s, false);
        }
        let (_, returns) = self.fn_exits.pop().unwrap_or_default();
        self.leave_at(mark, &returns);
        self.loops = saved_loops;
        self.loop_exits = saved_exits;
        let ret = self.returns.pop().flatten();
        if let Some((ty, at)) = &ret {
            self.returns_on_every_path(info, ty, *at);
        }
        self.locals = saved_locals;
        self.visible_globals = saved_visible;
        ret.map_or(Ty::Nothing, |(t, _)| t)
    }

    /// The axes after a function whose body changed them since `mark` and
    /// that may also have left at its `return`s, with the axes it had
    /// changed by then (`returns`): each axis under what it has at the end
    /// or at any `return`, an axis changed only after a `return` also under
    /// what it had before the call.
    fn leave_at(&mut self, mark: usize, returns: &[Vec<AxisChange>]) {
        let before = self.values_before(mark);
        for here in returns {
            self.widen_axes(here);
            let unchanged: Vec<AxisChange> = before
                .iter()
                .filter(|b| !here.iter().any(|h| (h.task, h.axis) == (b.task, b.axis)))
                .cloned()
                .collect();
            self.widen_axes(&unchanged);
        }
    }

    /// Refuses a function that returns `ty` (at `at`) but can also reach
    /// the end of its body, where it returns nothing: its value would be
    /// missing when the run takes that path.
    fn returns_on_every_path(&mut self, info: &FnInfo, ty: &Ty, at: Span) {
        if matches!(ty, Ty::Nothing | Ty::Unknown) || !super::flow::falls_through(&info.body.stmts)
        {
            return;
        }
        let end = Span {
            start: info
                .body
                .span
                .end
                .saturating_sub(1)
                .max(info.body.span.start),
            ..info.body.span
        };
        let d = self.error(
            code::KIND,
            end,
            format!(
                "`{}` can reach its end without `return`, but returns {ty} elsewhere",
                info.name.name
            ),
        );
        d.label = "ends here with no value".into();
        d.related.push((at, format!("returns {ty} here")));
        d.help = Some(
            "return a value on every path: an `else` with its own `return`, or a `return` before the end"
                .into(),
        );
    }

    fn with(&mut self, task: &Ident, body: &Block, span: Span) {
        let span = Span {
            end: task.span.end,
            ..span
        };
        if self.module_forbids_span(span) {
            return;
        }
        self.needs_robot(span, true);
        self.note_slot(task);
        let task_ref = self.task_ref(&task.name);
        let active = match &task_ref {
            TaskRef::Task(t) => Active::Task(*t),
            TaskRef::Several(_) | TaskRef::Unknown => Active::Unknown,
            TaskRef::Other(item, decl) => {
                let d = self.error(
                    code::KIND,
                    task.span,
                    format!("`{}` is a {}, not a task", task.name, item.word()),
                );
                d.label = "not a task".into();
                d.related.push((*decl, "declared here".into()));
                Active::Unknown
            }
            TaskRef::Missing => {
                self.unknown_task(task);
                Active::Unknown
            }
        };
        if let Some(outer) = self.active_with {
            let d = self.error(code::WITH, span, "a task is already active");
            d.label = "nested `with`".into();
            d.related.push((outer, "this `with` is active here".into()));
            d.help = Some("leave the outer `with` first; one task is active at a time".into());
            self.block(body);
            return;
        }
        // each `with` starts from the declaration: what the block switches
        // lasts until its end
        let entered: Vec<usize> = match task_ref {
            TaskRef::Task(t) => vec![t],
            TaskRef::Several(set) => set.tasks().to_vec(),
            _ => Vec::new(),
        };
        let declared: Vec<Vec<AxisInfo>> = entered
            .iter()
            .map(|&t| self.tasks[t].axes.clone())
            .collect();
        let outer_active = std::mem::replace(&mut self.active, active);
        self.active_with = Some(span);
        self.block(body);
        self.active_with = None;
        self.active = outer_active;
        for (t, axes) in entered.into_iter().zip(declared) {
            for (a, axis) in axes.into_iter().enumerate() {
                self.set_axis(t, a, axis);
            }
        }
    }

    fn module_forbids_span(&mut self, span: Span) -> bool {
        if self.file.in_module && self.returns.is_empty() && self.locals.is_empty() {
            let d = self.error(code::MODULE, span, "a module cannot contain `with`");
            d.label = "not allowed in a module".into();
            return true;
        }
        false
    }

    pub(super) fn unknown_task(&mut self, task: &Ident) {
        if self
            .later
            .get(&task.name)
            .is_some_and(|s| s.file == task.span.file && s.start > task.span.start)
        {
            self.unknown_name(task);
            return;
        }
        let names: Vec<String> = self.tasks.iter().map(|t| t.name.clone()).collect();
        let s = suggest(&task.name, names.iter().map(String::as_str)).map(str::to_string);
        let d = self.error(
            code::NAME,
            task.span,
            format!("unknown task `{}`", task.name),
        );
        d.label = "not declared".into();
        d.help = Some(match s {
            Some(s) => format!("did you mean `{s}`?"),
            None => "declare it: `task NAME in base { z: force(...) }`".into(),
        });
    }

    /// Resolves `T.AXIS` to the tasks `T` may be (one, or several for a
    /// variable assigned several) and an axis index, reporting errors.
    pub fn task_axis(&mut self, task: &Ident, axis: &Ident) -> Option<(Vec<usize>, usize)> {
        self.note_slot(task);
        let t = match self.task_ref(&task.name) {
            TaskRef::Task(t) => vec![t],
            TaskRef::Several(set) => set.tasks().to_vec(),
            TaskRef::Unknown => return None,
            TaskRef::Other(item, _) => {
                self.error(
                    code::KIND,
                    task.span,
                    format!("`{}` is a {}, not a task", task.name, item.word()),
                )
                .label = "not a task".into();
                return None;
            }
            TaskRef::Missing => {
                self.unknown_task(task);
                return None;
            }
        };
        match builtins::axis_index(&axis.name) {
            Some(a) => Some((t, a)),
            None => {
                self.bad_axis(axis);
                None
            }
        }
    }
}

/// `1 argument`, `2 arguments`.
pub fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}

/// Records the top-level declarations of a file (first declaration of each name).
fn collect_decls(s: &Stmt, out: &mut std::collections::BTreeMap<String, Span>) {
    let name = match &s.kind {
        StmtKind::Sensor { name, .. }
        | StmtKind::Frame { name, .. }
        | StmtKind::Task { name, .. }
        | StmtKind::Fn { name, .. }
        | StmtKind::Let { name, .. } => name,
        _ => return,
    };
    out.entry(name.name.clone()).or_insert(name.span);
}

/// Records every variable name assigned anywhere in a statement.
fn collect_assigned(s: &Stmt, out: &mut std::collections::BTreeSet<String>) {
    let blocks: Vec<&Block> = match &s.kind {
        StmtKind::Assign { target, .. } => {
            if let [one] = target.as_slice() {
                out.insert(one.name.clone());
            }
            vec![]
        }
        StmtKind::Fn { body, .. }
        | StmtKind::While { body, .. }
        | StmtKind::Repeat { body, .. }
        | StmtKind::For { body, .. }
        | StmtKind::With { body, .. } => vec![body],
        StmtKind::If {
            then, otherwise, ..
        } => std::iter::once(then).chain(otherwise.as_ref()).collect(),
        StmtKind::WaitUntil { otherwise, .. } => otherwise.iter().collect(),
        _ => vec![],
    };
    for b in blocks {
        for s in &b.stmts {
            collect_assigned(s, out);
        }
    }
}

/// Widens `into` by `other`, axis by axis (adding the axes it lacks).
pub(super) fn merge_changes(into: &mut Vec<AxisChange>, other: &[AxisChange]) {
    for c in other {
        match into
            .iter_mut()
            .find(|k| (k.task, k.axis) == (c.task, c.axis))
        {
            Some(k) => {
                k.info.widen(&c.info);
            }
            None => into.push(c.clone()),
        }
    }
}

/// A hash of axis `a` of task `t` under the controllers of `info`.
fn axis_hash(t: usize, a: usize, info: &AxisInfo) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (t, a).hash(&mut h);
    for sig in info.possible() {
        (sig as *const builtins::Signature as usize).hash(&mut h);
    }
    h.finish()
}
