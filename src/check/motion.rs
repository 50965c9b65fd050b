//! Motions and waits: `move ptp|lin` with its target and its `speed`,
//! `accel` and `until` clauses, `wait`, `wait until` and `zero`. Whether
//! such a statement may stand where it does is decided in `stmts`.

use super::builtins::{self, Range};
use super::context::{Active, Ctx, Item};
use super::decls::{example_of, show};
use super::exprs::Val;
use super::types::{describe_dim, Ty};
use crate::diag::code;
use crate::diag::suggest;
use crate::syntax::ast::{Block, Expr, ExprKind, Ident, MoveKind};
use crate::syntax::span::Span;
use crate::units::Dim;

impl Ctx {
    /// `move ptp|lin to TARGET [speed S] [accel A] [until C]`.
    pub(super) fn motion(
        &mut self,
        span: Span,
        kind: MoveKind,
        target: &Expr,
        [speed, accel]: [Option<&Expr>; 2],
        until: Option<&Expr>,
    ) {
        if kind == MoveKind::Ptp {
            self.ptp_in_task(target.span);
        }
        self.move_target(kind, target);
        let limits = [
            (speed, "speed", Dim::VELOCITY, Dim::ANGULAR_VELOCITY),
            (accel, "accel", Dim::ACCELERATION, Dim::ANGULAR_ACCELERATION),
        ];
        let mut units = [None; 2];
        for (k, (e, what, lin, joint)) in limits.into_iter().enumerate() {
            if let Some(e) = e {
                units[k] = Some(self.move_limit(kind, e, what, lin, joint));
            }
        }
        let decl = super::typed::MoveDecl {
            speed: units[0],
            accel: units[1],
        };
        let merged = match self.typed.moves.get(&span) {
            Some(before) => before.merge(decl),
            None => decl,
        };
        self.typed.moves.insert(span, merged);
        if let Some(c) = until {
            let v = self.expr(c);
            self.want_bool(&v, c.span, "the condition of `until`");
        }
    }

    /// The target of a move: a frame, or for `move ptp` also a joint vector.
    fn move_target(&mut self, kind: MoveKind, target: &Expr) {
        let t = self.expr(target);
        match (kind, &t.ty) {
            (MoveKind::Ptp, Ty::Joints) => self.joints_in_range(target),
            (_, Ty::Unknown | Ty::Frame) => {}
            (MoveKind::Lin, Ty::Joints) => {
                let d = self.error(
                    code::KIND,
                    target.span,
                    "`move lin` needs a frame, found a joint vector",
                );
                d.label = "a joint vector".into();
                d.help = Some("use `move ptp to` for a joint vector".into());
            }
            (_, other) => {
                let want = if kind == MoveKind::Ptp {
                    "a frame or a joint vector"
                } else {
                    "a frame"
                };
                let d = self.error(
                    code::KIND,
                    target.span,
                    format!("a move target must be {want}, found {other}"),
                );
                d.label = format!("this is {other}");
            }
        }
    }

    /// One `speed` or `accel` clause `e` (`what`): of dimension `lin` for
    /// `move lin`; for `move ptp` of dimension `joint` or a plain fraction
    /// of the joints' maximum.
    fn move_limit(
        &mut self,
        kind: MoveKind,
        e: &Expr,
        what: &str,
        lin: Dim,
        joint: Dim,
    ) -> super::typed::LimitUnit {
        let v = self.expr(e);
        let unit = super::typed::LimitUnit::of(&v.ty);
        let Ty::Quantity(d) = v.ty else {
            if !v.ty.is_unknown() {
                self.error(code::KIND, e.span, format!("`{what}` takes a quantity"))
                    .label = format!("this is {}", v.ty);
            }
            return unit;
        };
        match kind {
            MoveKind::Lin if d != lin => {
                let err = self.error(
                    code::UNIT,
                    e.span,
                    format!(
                        "`{what}` of `move lin` expects {}, found {}",
                        describe_dim(lin),
                        describe_dim(d)
                    ),
                );
                err.label = format!("this is {}", describe_dim(d));
                err.help = Some(format!("write it in {lin}, e.g. `{}`", example_of(lin)));
            }
            MoveKind::Ptp if d != joint && !d.is_none() => {
                let err = self.error(
                    code::UNIT,
                    e.span,
                    format!("`{what}` of `move ptp` expects a fraction of the joints' maximum (a number in (0, 1]) or {}, found {}", describe_dim(joint), describe_dim(d)),
                );
                err.label = format!("this is {}", describe_dim(d));
                err.help = Some(format!("write e.g. `0.5` or `{}`", example_of(joint)));
            }
            MoveKind::Ptp if d == joint => self.ptp_joint_limit(&v, e, what, d),
            MoveKind::Ptp if d.is_none() => self.ptp_fraction(&v, e, what),
            _ => {
                self.range(&format!("`{what}`"), pace(what), &v, e.span);
                if kind == MoveKind::Lin {
                    let what = format!("the `{what}` of `move lin`");
                    self.within_robot_limit(&what, v.konst, false, what.contains("accel"), e.span);
                }
            }
        }
        unit
    }

    /// A `move ptp` `speed` or `accel` `v` of the joints' dimension `d`:
    /// positive, and on the arm within the fastest joint's limit.
    fn ptp_joint_limit(&mut self, v: &Val, e: &Expr, what: &str, d: Dim) {
        let fastest = if what == "speed" {
            builtins::JOINT_SPEED
        } else {
            builtins::JOINT_ACCEL
        }
        .iter()
        .cloned()
        .fold(0.0, f64::max);
        self.range(&format!("`{what}`"), pace(what), v, e.span);
        let arm = self
            .robot
            .as_ref()
            .is_some_and(|r| r.model == Some(crate::spec::RobotKind::ManutecR2));
        if let (true, Some(x)) = (arm, v.konst) {
            if x > fastest {
                let err = self.error(
                    code::LIMIT,
                    e.span,
                    format!(
                        "a `{what}` of {} is beyond the fastest joint's limit, {}",
                        show(x, d),
                        show(fastest, d)
                    ),
                );
                err.label = format!("this is {}", show(x, d));
                err.help = Some("each joint moves at most at its own limit (docs/language.md); give a fraction of the joints' maximum, e.g. `speed 0.5`".into());
            }
        }
    }

    /// A `move ptp` `speed` or `accel` `v` given as a fraction of the
    /// joints' maximum: in (0, 1].
    fn ptp_fraction(&mut self, v: &Val, e: &Expr, what: &str) {
        if let Some(x) = v.konst {
            if !(x > 0.0 && x <= 1.0) {
                let err = self.error(
                    code::RANGE,
                    e.span,
                    format!("a `{what}` fraction must be greater than 0 and at most 1"),
                );
                err.label = format!("this is {}", crate::units::format_number(x));
                err.help =
                    Some("allowed: greater than 0 and at most 1 (1 is the joints' maximum)".into());
            } else {
                self.ptp_fraction_pace(x, e, what);
            }
        }
    }

    /// A `move ptp` fraction `x` of the limits so small that the slowest
    /// joint (or the decoupled robot's axis) would take longer than an
    /// hour to move 1 urad (1 um): refused, as a `speed` or `accel` so slow.
    fn ptp_fraction_pace(&mut self, x: f64, e: &Expr, what: &str) {
        let accel = what != "speed";
        let Some(robot) = self.robot.as_ref() else {
            return;
        };
        let slowest = if robot.model == Some(crate::spec::RobotKind::ManutecR2) {
            let limits = if accel {
                builtins::JOINT_ACCEL
            } else {
                builtins::JOINT_SPEED
            };
            Some(limits.iter().cloned().fold(f64::INFINITY, f64::min))
        } else {
            robot.limits[accel as usize][0]
        };
        let Some(slowest) = slowest else {
            return;
        };
        let range = pace(what);
        if range.contains(x * slowest) {
            return;
        }
        let err = self.error(
            code::RANGE,
            e.span,
            format!(
                "a `{what}` fraction of {} is too slow: the robot's slowest limit times it must be {}",
                crate::units::format_number_short(x),
                range.describe()
            ),
        );
        err.label = format!("this is {}", crate::units::format_number_short(x));
        err.help = Some("a move may take at most 1 h: give a larger fraction".into());
    }

    /// `wait T`: T a time that a wait can last.
    pub(super) fn wait(&mut self, duration: &Expr) {
        let v = self.expr(duration);
        self.want(&(&v, duration.span), Dim::TIME, "`wait` takes a time");
        if v.ty == Ty::Quantity(Dim::TIME) {
            self.range("the time of `wait`", Range::Duration, &v, duration.span);
        }
    }

    /// `wait until C [timeout T [{ otherwise }]]`: C a condition, T a
    /// positive time.
    pub(super) fn wait_until(
        &mut self,
        cond: &Expr,
        timeout: Option<&Expr>,
        otherwise: Option<&Block>,
    ) {
        let c = self.expr(cond);
        self.want_bool(&c, cond.span, "the condition of `wait until`");
        if let Some(t) = timeout {
            let v = self.expr(t);
            self.want(&(&v, t.span), Dim::TIME, "`timeout` takes a time");
            if v.ty == Ty::Quantity(Dim::TIME) {
                self.range("`timeout`", Range::PositiveDuration, &v, t.span);
            }
        }
        // the `else` runs only on a timeout: a switch in it leaves its
        // axis under either controller after the `wait`
        if let Some(b) = otherwise {
            self.may_run(b);
        }
    }

    /// Refuses a constant `joints(...)` target of `move ptp` on the r2 with a
    /// joint outside its range, in the run's words: it was refused only at
    /// the move, after the statements before it had run.
    fn joints_in_range(&mut self, target: &Expr) {
        let ExprKind::Call(call) = &target.kind else {
            return;
        };
        let arm = self
            .robot
            .as_ref()
            .is_some_and(|r| r.model == Some(crate::spec::RobotKind::ManutecR2));
        let Some(qs) = self.tuple_konsts.get(&call.span).filter(|_| arm).cloned() else {
            return;
        };
        let limits = fprog_core::robot::manutec::Geometry::manutec_r2().limits;
        let mut outside = call.args.iter().zip(qs).zip(limits).enumerate();
        if let Some((j, ((arg, q), range))) = outside.find(|(_, ((_, q), r))| !r.contains(*q)) {
            let d = self.error(
                code::RANGE,
                arg.value.span,
                format!(
                    "joint {} would go to {:.1} deg, outside its range {:.0} deg .. {:.0} deg",
                    j + 1,
                    q.to_degrees(),
                    range.min.to_degrees(),
                    range.max.to_degrees()
                ),
            );
            d.label = "outside the joint's range".into();
        }
    }

    /// Refuses `move ptp` while a task with a force, impedance or distance
    /// axis is active: a joint-space path cannot leave those axes to their
    /// controllers (`move lin` holds them).
    fn ptp_in_task(&mut self, span: Span) {
        let Active::Task(t) = self.active else {
            return;
        };
        let held =
            |sig: &builtins::Signature| matches!(sig.name, "force" | "impedance" | "distance");
        // (an axis that may be under one of them: a switch that may have run)
        let held = self.tasks[t]
            .axes
            .iter()
            .enumerate()
            .find_map(|(i, a)| a.possible().find(|sig| held(sig)).map(|sig| (i, sig.name)));
        let Some((i, ctl)) = held else {
            return;
        };
        let (name, axis) = (self.tasks[t].name.clone(), builtins::AXES[i]);
        let decl = self.tasks[t].axes[i].declared.unwrap_or(self.tasks[t].span);
        let d = self.error(
            code::MOVE,
            span,
            format!("`move ptp` while task `{name}` holds axis {axis} under {ctl} control"),
        );
        d.label = "a joint-space path".into();
        d.related.push((decl, "declared here".into()));
        d.help = Some("use `move lin`: it moves along the task's position and velocity axes and leaves the others to their controllers; or move before the `with`".into());
    }

    /// `zero S [over T] [forced]`: S a force-torque sensor, T a positive time.
    pub(super) fn zero(&mut self, sensor: &Ident, window: Option<&Expr>) {
        if let Some(w) = window {
            let v = self.expr(w);
            self.want(&(&v, w.span), Dim::TIME, "`over` takes a time");
            if v.ty == Ty::Quantity(Dim::TIME) {
                self.range("the window of `zero`", Range::Positive, &v, w.span);
            }
        }
        let help = "declare the wrist sensor: `sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)`";
        match self.lookup(&sensor.name).map(|b| (b.item.clone(), b.span)) {
            Some((Item::Sensor(i), _))
                if self.sensors[i].kind == builtins::SensorKind::ForceTorque => {}
            // a sensor passed to a function or held by a variable
            Some((Item::Var(Ty::Sensor(builtins::SensorKind::ForceTorque) | Ty::Unknown), _)) => {}
            Some((Item::Sensor(i), decl)) => {
                let kind = self.sensors[i].kind.name();
                let d = self.error(
                    code::KIND,
                    sensor.span,
                    format!(
                        "`{}` is a {kind} sensor; `zero` tares a force-torque sensor",
                        sensor.name
                    ),
                );
                d.label = format!("a {kind} sensor");
                d.related.push((decl, "declared here".into()));
                d.help = Some(help.into());
            }
            Some((item, decl)) => {
                let d = self.error(
                    code::KIND,
                    sensor.span,
                    format!(
                        "`{}` is a {}, not a sensor; `zero` tares a force-torque sensor",
                        sensor.name,
                        item.word()
                    ),
                );
                d.label = "not a sensor".into();
                d.related.push((decl, "declared here".into()));
            }
            None if self
                .later
                .get(&sensor.name)
                .is_some_and(|s| s.file == sensor.span.file && s.start > sensor.span.start) =>
            {
                self.unknown_name(sensor);
            }
            None => {
                let ft: Vec<&str> = self
                    .sensors
                    .iter()
                    .filter(|s| s.kind == builtins::SensorKind::ForceTorque)
                    .map(|s| s.name.as_str())
                    .collect();
                let s = suggest(&sensor.name, ft.iter().copied()).map(str::to_string);
                let d = self.error(
                    code::NAME,
                    sensor.span,
                    format!("unknown sensor `{}`", sensor.name),
                );
                d.label = "not declared".into();
                d.help = Some(match s {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => help.into(),
                });
            }
        }
    }
}

/// The range of a move's `speed` or `accel` (`what`): fast enough that a
/// move of 1 um takes at most an hour (a slower one never ended).
fn pace(what: &str) -> Range {
    if what == "speed" {
        Range::Speed
    } else {
        Range::Acceleration
    }
}
