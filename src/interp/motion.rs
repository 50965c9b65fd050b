//! Motion and time: `move` (planned by [`super::planner`]), `wait`,
//! `wait until`, and the one place where a control cycle is run and
//! observed.

use crate::diag::code;
use nalgebra::{Isometry3, Translation3};

use super::checked_joints::CheckedJoints;
use super::pacing::{seconds, LONGEST, MAX_DURATION};
use super::planner::{Motion, Path, Profile, DEFAULT_ACCEL, DEFAULT_SPEED, ROT_ACCEL, ROT_SPEED};
use super::setup::{JOINT_ACCEL, JOINT_SPEED};
use super::value::{Anchor, Frame, Value};
use super::{Exec, Interpreter, Stop};
use crate::check::builtins::Range;
use crate::check::typed::LimitUnit;
use crate::control::{Fault, ModeKind, AXES};
use crate::diag::{Diag, Kind};
use crate::robot::{pose_of, six_of};
use crate::runtime::supervise::{Alarm, Note};
use crate::syntax::ast::{Block, Expr, MoveKind};
use crate::syntax::span::Span;
use crate::target::{singularity_name, TargetFault};
use crate::trace::{JointsRecord, LinkRecord, WrenchRecord};
use crate::units::{Dim, Quantity};

/// What one cycle left for its judgement, once observed.
struct Observed {
    /// The controllers before the cycle.
    modes: [ModeKind; 6],
    /// The first controller fault, with its axis.
    fault: Option<(usize, Fault)>,
    /// The force sensor clipped under force or impedance control.
    saturated: bool,
    /// The time the cycle ended at (s).
    time: f64,
    alarm: Option<Alarm>,
    note: Option<Note>,
}

impl Interpreter<'_> {
    /// Runs one control cycle and reports it to the observer.
    pub(super) fn cycle_once(&mut self) -> Exec<()> {
        let span = self.current;
        self.check_time_bound(span)?;
        self.advance_plan();
        let observed = self.run_and_observe(span)?;
        self.judge_cycle(observed, span)
    }

    /// Refuses a cycle beyond the run's bound of simulated time (not while
    /// the robot is brought to rest).
    fn check_time_bound(&self, span: Span) -> Exec<()> {
        let m = self
            .machine
            .as_ref()
            .ok_or_else(|| Stop::internal(span, "no robot"))?;
        if let Some(limit) = self.limits.filter(|l| !self.halting && m.time() >= l.time) {
            return Err(Stop::error(
                span,
                format!(
                    "the run's bound of {} s of simulated time is spent",
                    limit.time
                ),
            ));
        }
        Ok(())
    }

    /// The plan's next sample, and a task frame that moves with the tool
    /// turned with the plan.
    fn advance_plan(&mut self) {
        let Some(m) = self.machine.as_mut() else {
            return;
        };
        if let Some(motion) = &mut self.motion {
            let sample = motion.advance();
            if sample.pose.is_some() && sample.joints.is_none() && !motion.stopping() {
                if let Some(solved) = self.checked_joints.at(motion.steps()) {
                    m.joints.offer(solved);
                }
            }
            m.plan_joints = sample.joints;
            m.plan = match (sample.pose, sample.joints) {
                (Some(pose), _) => pose,
                (None, Some(q)) => m.model().joints_to_pose(&q).unwrap_or(m.plan),
                (None, None) => m.plan,
            };
            m.plan_velocity = sample.velocity;
            if sample.done {
                m.plan_velocity = [0.0; 6];
                self.motion = None;
            }
        }
        if let Some(frame) = self.active.map(|t| self.decls.tasks[t].frame) {
            if frame.anchor == Anchor::Tool {
                // the rotation of the plan composed with the frame
                let tool = pose_of(&m.plan).rotation * frame.iso.rotation;
                m.rotation = tool.to_rotation_matrix().into_inner();
            }
        }
    }

    /// Runs the cycle and hands its records to the observer.
    fn run_and_observe(&mut self, span: Span) -> Exec<Observed> {
        let m = self
            .machine
            .as_mut()
            .ok_or_else(|| Stop::internal(span, "no robot"))?;
        // the controllers before the cycle: a fault switches its axis to
        // position control, and its report names the controller that faulted
        let modes = m.core.modes();
        let fault = match m.cycle() {
            Ok(out) => out.fault,
            Err(fault @ TargetFault::ContactTooStiff { .. }) => {
                return Err(too_stiff_stop(m, fault, span));
            }
            Err(e) => {
                return Err(Stop::error(
                    span,
                    format!("the robot stopped at t = {:.3} s: {e}", m.time()),
                ))
            }
        };
        let time = m.time();
        let meas = m.target.measurement();
        let saturated = meas.wrench_saturated
            && m.core
                .modes()
                .iter()
                .any(|k| matches!(k, ModeKind::Force | ModeKind::Impedance));
        let trace_failed =
            |e| Stop::error(span, format!("the trace failed at t = {time:.3} s: {e}"));
        if self.observer.wants_records() {
            let axes = m.record();
            let joints = JointsRecord {
                t: axes.t,
                q_des: meas.q_des,
                q_act: meas.q_act,
            };
            let wrench = meas
                .wrench_sample
                .map(|_| m.wrench())
                .map(|w| WrenchRecord {
                    t: axes.t,
                    force: [w[0], w[1], w[2]],
                    torque: [w[3], w[4], w[5]],
                });
            self.observer
                .cycle(&axes, &joints, wrench.as_ref())
                .map_err(trace_failed)?;
        } else {
            self.observer.skipped(time);
        }
        let link = m.target.link_sample().map(|s| LinkRecord {
            t: time,
            round_trip: s.round_trip,
            compute: s.compute,
            interval: s.interval,
            late: counter(s.late),
            missed: counter(s.missed),
            crc_errors: counter(s.damaged),
            duplicates: counter(s.duplicates),
        });
        if let Some(link) = &link {
            self.observer.link(link).map_err(trace_failed)?;
        }
        Ok(Observed {
            modes,
            fault,
            saturated,
            time,
            alarm: m.alarm.take(),
            note: m.note.take(),
        })
    }

    /// What a cycle ends with: the target's notices, the supervision's
    /// note, then an alarm, a controller's fault, a saturated sensor or an
    /// interrupt, the first of them, as the error that halts the robot.
    fn judge_cycle(&mut self, observed: Observed, span: Span) -> Exec<()> {
        self.target_notices();
        if self.halting {
            // bringing the robot to rest after an error: faults and
            // interrupts are already being handled
            return Ok(());
        }
        if let Some(note) = observed.note {
            self.note_event(note);
        }
        if let Some(alarm) = observed.alarm {
            // a NaN sample first: the controller faults on what it never saw
            return Err(self.alarm_error(alarm, span));
        }
        if let Some((axis, fault)) = observed.fault {
            return Err(self.fault_error(axis, observed.modes[axis], fault, span));
        }
        if observed.saturated {
            return Err(self.saturation_error(span));
        }
        if super::interrupted(&self.interrupt) {
            return Err(Stop::Interrupted {
                span,
                t: observed.time,
            });
        }
        Ok(())
    }

    fn fault_error(&self, axis: usize, mode: ModeKind, fault: Fault, span: Span) -> Stop {
        let t = self.time();
        let task = self
            .active_task()
            .map_or(String::new(), |n| format!(" of task `{n}`"));
        let (rot, name) = (axis >= 3, AXES[axis]);
        let show = |v: f64, d: Dim| Quantity::new(v, d).to_string();
        let len = if rot { Dim::ANGLE } else { Dim::LENGTH };
        let force = if rot { Dim::TORQUE } else { Dim::FORCE };
        let (message, help) = match fault {
            Fault::MaxCorrection { value, limit } => (
                format!("axis {name}{task} faulted at t = {t:.3} s: the correction reached {}, beyond max_correction {}", show(value, len), show(limit, len)),
                match mode {
                    ModeKind::Force | ModeKind::Impedance => "a force-controlled axis that loses contact runs after its set point: check the contact, or raise `max_correction` if so large a correction is intended",
                    ModeKind::Distance => "a distance-controlled axis that loses its surface runs after its set point: check the distance sensor's reading, or raise `max_correction` if so large a correction is intended",
                    ModeKind::Velocity => "a velocity-controlled axis corrects the path for as long as it runs, and `max_correction` bounds its travel: end it sooner, or declare the travel it needs, e.g. `velocity(10 mm/s, max_correction: 1 m)` or, inside the task's `with`, `TASK.AXIS.max_correction = 1 m`",
                    ModeKind::Position => "the correction is held under position control: raise `max_correction` or lower the correction before the switch",
                },
            ),
            Fault::ForceLimit { value, limit } => (
                format!("axis {name}{task} faulted at t = {t:.3} s: the {} reached {}, beyond max_force {}", if rot { "torque" } else { "force" }, show(value, force), show(limit, force)),
                match mode {
                    ModeKind::Force | ModeKind::Impedance => "lower the set point or the approach speed, or raise `max_force`",
                    _ => "a position or velocity motion pressed into the world: stop it at contact with `until force... > F`, or control the force",
                },
            ),
            Fault::BadMeasurement => (format!("axis {name}{task} faulted at t = {t:.3} s: a measurement is not a number"), "the sensor failed"),
            Fault::BadIncrement => (format!("axis {name}{task} faulted at t = {t:.3} s: the control law computed no number"), "its gains overflow: lower `kp`, `kd`, `k_rel` or `stiffness`"),
        };
        Stop::Error(Box::new(
            Diag::error(Kind::Runtime, code::FAULT, span, message)
                .with_label("the robot was halted here")
                .with_help(help),
        ))
    }

    /// A force-controlled task with the force sensor's reading clipped at
    /// its range: the controller would regulate a wrong force and press on.
    fn saturation_error(&self, span: Span) -> Stop {
        let t = self.time();
        let range = self.decls.force_sensor().map_or(String::new(), |s| {
            format!(
                " ({}, {})",
                Quantity::new(s.range, Dim::FORCE),
                Quantity::new(s.torque_range, Dim::TORQUE)
            )
        });
        let task = self
            .active_task()
            .map_or(String::new(), |n| format!(" under task `{n}`"));
        Stop::Error(Box::new(
            Diag::error(
                Kind::Runtime,
                code::FAULT,
                span,
                format!("the force sensor saturated at t = {t:.3} s{task}: a reading reached its range{range}, so the force control no longer sees the force"),
            )
            .with_label("the robot was halted here")
            .with_help("keep the set point and the tool's weight within the sensor's range, or declare the sensor's true `range`"),
        ))
    }

    /// Runs cycles until the plan and every correction are at rest.
    pub(super) fn settle(&mut self, span: Span) -> Exec<()> {
        let Some(m) = &self.machine else {
            return Ok(());
        };
        let limit = (30.0 / m.target.cycle()) as u64;
        for _ in 0..limit {
            let m = self.machine.as_ref().expect("machine built");
            if self.motion.is_none() && m.core.at_rest() {
                return Ok(());
            }
            self.cycle_once()?;
        }
        Err(Stop::error(
            span,
            "the robot did not come to rest within 30 s",
        ))
    }

    /// `wait D`: D rounded up to whole cycles.
    pub(super) fn wait(&mut self, duration: f64, span: Span) -> Exec<()> {
        self.ensure_machine(span)?;
        let cycle = self.machine.as_ref().expect("machine built").target.cycle();
        let n = (duration / cycle - 1e-9).ceil().max(0.0) as u64;
        for _ in 0..n {
            self.cycle_once()?;
        }
        Ok(())
    }

    /// `wait until C [timeout T] [else { }]`.
    pub(super) fn wait_until(
        &mut self,
        cond: &Expr,
        timeout: Option<&Expr>,
        otherwise: Option<&Block>,
        span: Span,
    ) -> Exec<()> {
        self.ensure_machine(span)?;
        let timeout = match timeout {
            Some(e) => {
                let d = self.quantity(e)?.value;
                self.check_duration("a `timeout`", Range::PositiveDuration, d, e.span)?;
                Some(d)
            }
            None => None,
        };
        let start = self.time();
        let max_wait = self.max_wait();
        loop {
            if self.truth(cond)? {
                return Ok(());
            }
            if timeout.is_none() && self.time() - start >= max_wait - 1e-9 {
                return Err(self.max_wait_error(cond, max_wait, span));
            }
            if let Some(limit) = timeout {
                if self.time() - start >= limit - 1e-12 {
                    if let Some(block) = otherwise {
                        self.event(span, "wait until timed out: else");
                        return self.exec_block_in_scope(&block.stmts);
                    }
                    let detail = self.describe_condition(cond);
                    return Err(Stop::Error(Box::new(
                        Diag::error(
                            Kind::Runtime,
                            code::TIMEOUT,
                            span,
                            format!(
                                "timed out after {} at t = {:.3} s",
                                Quantity::new(limit, Dim::TIME),
                                self.time()
                            ),
                        )
                        .with_label(detail)
                        .with_help(
                            "add `else { ... }` to handle the timeout, or give it more time",
                        ),
                    )));
                }
            }
            self.cycle_once()?;
        }
    }

    /// A `wait until` without `timeout` that waited the robot's `max_wait`.
    fn max_wait_error(&mut self, cond: &Expr, max_wait: f64, span: Span) -> Stop {
        let detail = self.describe_condition(cond);
        Stop::Error(Box::new(
            Diag::error(
                Kind::Runtime,
                code::MAX_WAIT,
                span,
                format!(
                    "waited {} at t = {:.3} s without a `timeout`: the robot's `max_wait`",
                    Quantity::new(max_wait, Dim::TIME),
                    self.time()
                ),
            )
            .with_label(detail)
            .with_help("give the wait a `timeout D else { ... }`, or raise the robot's `max_wait` (`robot = ...(..., max_wait: 5 min)`)"),
        ))
    }

    /// `move ptp|lin to TARGET [speed] [accel] [until]`.
    pub(super) fn move_to(
        &mut self,
        kind: MoveKind,
        target: &Expr,
        speed: Option<&Expr>,
        accel: Option<&Expr>,
        until: Option<&Expr>,
        span: Span,
    ) -> Exec<()> {
        self.ensure_machine(span)?;
        let start = {
            let m = self.machine.as_ref().expect("machine built");
            let joints = m.plan_joints.or_else(|| m.joints.planned_joints());
            MoveStart {
                pose: m.plan,
                joints,
                arm: m.model().has_joints(),
            }
        };
        let target_value = self.eval(target)?;
        let robot = self.decls.robot.expect("robot declared");
        let speed = self.optional_quantity(speed)?;
        let accel = self.optional_quantity(accel)?;
        if kind == MoveKind::Lin {
            refuse_beyond(speed, robot.v_max, "speed", span)?;
            refuse_beyond(accel, robot.a_max, "acceleration", span)?;
        }
        let path = self.move_path(target_value, kind, &start, target.span)?;
        let path = self.hold_task_axes(path, kind, span)?;
        let units = self.typed.moves.get(&span).copied().unwrap_or_default();
        let limits = [Limit::of(speed, units.speed), Limit::of(accel, units.accel)];
        let Some(profile) = move_profile(&path, limits, robot.v_max, robot.a_max) else {
            // nothing to move
            return Ok(());
        };
        if !(profile.v > 0.0 && profile.a > 0.0) {
            return Err(Stop::error(span, "speed and acceleration must be positive"));
        }
        refuse_endless(&profile, span)?;
        let cycle = self.machine.as_ref().map_or(0.002, |m| m.target.cycle());
        let motion = Motion::new(path, profile, cycle);
        let kind = match (&motion.path, start.joints) {
            (Path::Cartesian { .. }, Some(near)) => Some(CheckKind::Line { previous: near }),
            (Path::Joints { .. }, _) => Some(CheckKind::Floor),
            _ => None,
        };
        match kind {
            Some(CheckKind::Line { previous }) => {
                // as many samples as the motion has, give or take one
                let samples =
                    ((motion.profile.duration() / cycle).ceil() as usize).saturating_add(1);
                self.checked_joints.begin(previous, samples);
            }
            _ => self.checked_joints.clear(),
        }
        if let Some(kind) = kind {
            let mut check = PathCheck {
                motion: motion.clone(),
                kind,
                span: target.span,
            };
            let paced = self.machine.as_ref().is_some_and(|m| m.target.paced());
            let done = self.check_ahead(&mut check, paced.then_some(CHECK_FIRST))?;
            self.path_check = (!done).then_some(check);
        }
        self.run_motion(motion, until, span)
    }

    /// The value of an optional quantity argument.
    fn optional_quantity(&mut self, e: Option<&Expr>) -> Exec<Option<Quantity>> {
        match e {
            Some(e) => Ok(Some(self.quantity(e)?)),
            None => Ok(None),
        }
    }

    /// The path of a move from `start` to the target's value (written at
    /// `at`): in the decoupled robot's coordinates, the arm's joints, or a
    /// Cartesian line.
    fn move_path(&self, target: Value, kind: MoveKind, start: &MoveStart, at: Span) -> Exec<Path> {
        let from = start.pose;
        let from_joints = start.joints;
        let to_pose = |f: Frame| match f.anchor {
            Anchor::Base => f.iso,
            Anchor::Tool => Frame::from_six(&from).compose(&f).iso,
        };
        Ok(match (target, kind, start.arm) {
            (Value::Frame(f), _, false) => Path::Coordinates {
                from,
                to: six_of(&to_pose(f)),
            },
            (Value::Joints(_), _, false) => {
                return Err(Stop::error(at, "the decoupled robot has no joints")
                    .with_help("move it to a frame: `move lin to trans(0 mm, 0 mm, 5 mm)`"))
            }
            (Value::Joints(q), MoveKind::Ptp, true) => {
                self.check_joint_ranges(&q, at)?;
                Path::Joints {
                    from: from_joints.unwrap_or(q),
                    to: q,
                }
            }
            (Value::Frame(f), MoveKind::Ptp, true) => {
                let near = from_joints.unwrap_or([0.0; 6]);
                let m = self.machine.as_ref().expect("machine built");
                let q = m
                    .model()
                    .pose_to_joints(&six_of(&to_pose(f)), &near)
                    .map_err(|e| Stop::error(at, format!("cannot move there: {e}")))?;
                Path::Joints { from: near, to: q }
            }
            (Value::Joints(q), MoveKind::Lin, true) => {
                self.check_joint_ranges(&q, at)?;
                let m = self.machine.as_ref().expect("machine built");
                let to = m
                    .model()
                    .joints_to_pose(&q)
                    .ok_or_else(|| Stop::internal(at, "no kinematics"))?;
                Path::Cartesian {
                    from: pose_of(&from),
                    to: pose_of(&to),
                }
            }
            (Value::Frame(f), MoveKind::Lin, true) => Path::Cartesian {
                from: pose_of(&from),
                to: to_pose(f),
            },
            (other, ..) => {
                return Err(Stop::internal(
                    at,
                    format!("cannot move to a {}", other.kind()),
                ))
            }
        })
    }

    /// Runs a planned motion to its end, stopping it once `until` holds.
    fn run_motion(&mut self, motion: Motion, until: Option<&Expr>, span: Span) -> Exec<()> {
        self.motion = Some(motion);
        self.last_until = None;
        while self.motion.is_some() {
            if let Some(mut check) = self.path_check.take() {
                if !self.check_ahead(&mut check, Some(CHECK_PER_CYCLE))? {
                    self.path_check = Some(check);
                }
            }
            self.cycle_once()?;
            if let (Some(cond), Some(m)) = (until, &self.motion) {
                if !m.stopping() && self.truth(cond)? {
                    let text = self.until_text(cond);
                    self.event(span, &format!("until fired: {text}"));
                    self.last_until = Some(text);
                    if let Some(m) = &mut self.motion {
                        m.stop();
                    }
                }
            }
        }
        self.path_check = None;
        self.checked_joints.clear();
        Ok(())
    }

    /// A move inside a `with` moves along the active task's position and
    /// velocity axes only: along its force, impedance and distance axes the
    /// target keeps the plan's present coordinate (in the task frame), so
    /// those axes stay with their controllers and no correction winds up
    /// against the plan. `move ptp` cannot hold an axis and is refused.
    fn hold_task_axes(&self, path: Path, kind: MoveKind, span: Span) -> Exec<Path> {
        let Some(m) = self.machine.as_ref().filter(|_| self.active.is_some()) else {
            return Ok(path);
        };
        let modes = m.core.modes();
        let held: [bool; 6] = core::array::from_fn(|i| {
            matches!(
                modes[i],
                ModeKind::Force | ModeKind::Impedance | ModeKind::Distance
            )
        });
        let Some(first) = held.iter().position(|h| *h) else {
            return Ok(path);
        };
        if kind == MoveKind::Ptp {
            let task = self.active_task().unwrap_or_default();
            return Err(Stop::error(
                span,
                format!(
                    "`move ptp` while task `{task}` holds axis {} under {} control",
                    AXES[first],
                    modes[first].name()
                ),
            )
            .with_help("use `move lin`: it leaves the task's force, impedance and distance axes to their controllers"));
        }
        let r = m.rotation;
        // a displacement in base with its held task components removed
        let keep = |d: nalgebra::Vector3<f64>, offset: usize| {
            let mut local = r.transpose() * d;
            for k in 0..3 {
                if held[offset + k] {
                    local[k] = 0.0;
                }
            }
            r * local
        };
        Ok(match path {
            Path::Coordinates { from, to } => {
                let v = |a: &[f64; 6], o: usize| nalgebra::Vector3::new(a[o], a[o + 1], a[o + 2]);
                let dt = keep(v(&to, 0) - v(&from, 0), 0);
                let dr = keep(v(&to, 3) - v(&from, 3), 3);
                let to = core::array::from_fn(|i| from[i] + if i < 3 { dt[i] } else { dr[i - 3] });
                Path::Coordinates { from, to }
            }
            Path::Cartesian { from, to } => {
                let dt = keep(to.translation.vector - from.translation.vector, 0);
                let dr = keep((to.rotation * from.rotation.inverse()).scaled_axis(), 3);
                let rotation = nalgebra::UnitQuaternion::from_scaled_axis(dr) * from.rotation;
                let to = Isometry3::from_parts(
                    Translation3::from(from.translation.vector + dt),
                    rotation,
                );
                Path::Cartesian { from, to }
            }
            joints @ Path::Joints { .. } => joints,
        })
    }

    /// Refuses a joint target outside the arm's joint ranges before anything moves.
    fn check_joint_ranges(&self, q: &[f64; 6], span: Span) -> Exec<()> {
        let m = self.machine.as_ref().expect("machine built");
        let Some(ranges) = m.model().joint_ranges() else {
            return Ok(());
        };
        for (i, (&value, &(min, max))) in q.iter().zip(ranges.iter()).enumerate() {
            if !(value >= min && value <= max) {
                let fault = TargetFault::JointOutOfRange {
                    joint: i + 1,
                    value,
                    min,
                    max,
                };
                return Err(Stop::error(span, format!("cannot move there: {fault}")));
            }
        }
        Ok(())
    }

    /// Follows a move through its cycles: refuses a Cartesian line that
    /// leaves the workspace floor, cannot be solved, or turns a joint
    /// faster than its limit, and a joint-space move whose tool tip passes
    /// below the floor, naming where. `budget`: at most so many
    /// samples now (on a paced target, whose clock does not wait: the
    /// first [`CHECK_FIRST`] before the move, [`CHECK_PER_CYCLE`] each
    /// cycle after, so that the check stays far ahead of the motion; a
    /// failure ahead halts it, within its limits, before it gets there);
    /// `None`: the whole path before anything moves. True once the path is
    /// checked to its end.
    /// The joints a line's check solves are kept in `kept`.
    fn check_path(
        &self,
        check: &mut PathCheck,
        budget: Option<usize>,
        kept: &mut CheckedJoints,
    ) -> Exec<bool> {
        match check.kind {
            CheckKind::Line { .. } => self.check_cartesian_path(check, budget, kept),
            CheckKind::Floor => self.check_joint_path_floor(check, budget),
        }
    }

    /// [`Interpreter::check_path`], keeping a line's joints in the
    /// interpreter's [`CheckedJoints`].
    fn check_ahead(&mut self, check: &mut PathCheck, budget: Option<usize>) -> Exec<bool> {
        let mut kept = std::mem::take(&mut self.checked_joints);
        let done = self.check_path(check, budget, &mut kept);
        self.checked_joints = kept;
        done
    }

    /// [`Interpreter::check_path`] of a Cartesian line.
    fn check_cartesian_path(
        &self,
        check: &mut PathCheck,
        budget: Option<usize>,
        kept: &mut CheckedJoints,
    ) -> Exec<bool> {
        let CheckKind::Line { mut previous } = check.kind else {
            return Ok(true);
        };
        let m = self.machine.as_ref().expect("machine built");
        let dt = m.target.cycle();
        let duration = check.motion.profile.duration();
        let span = check.span;
        let where_ = |t: f64| {
            format!(
                "{:.0} ms into the move ({:.0} ms in all)",
                t * 1e3,
                duration * 1e3
            )
        };
        for _ in 0..budget.unwrap_or(usize::MAX) {
            // a long path takes long to check: Ctrl-C and SIGTERM stop it
            self.check_interrupt()?;
            let sample = check.motion.advance();
            let Some(pose) = sample.pose else {
                return Ok(true);
            };
            if let Some(floor) = m.supervisor.bounds.floor.filter(|f| pose[2] < *f) {
                return Err(below_floor(pose[2], floor, &where_(check.motion.t()), span));
            }
            let q = m.model().pose_to_joints(&pose, &previous).map_err(|e| {
                Stop::error(
                    span,
                    format!(
                        "cannot move along this line: {}: {e}",
                        where_(check.motion.t())
                    ),
                )
            })?;
            for i in 0..6 {
                let speed = (q[i] - previous[i]).abs() / dt;
                if speed > JOINT_SPEED[i] {
                    let near = [0.05, 0.1, 0.2, 0.4]
                        .iter()
                        .find_map(|&tol| m.model().singularity_near(&q, tol))
                        .map_or(String::new(), |s| {
                            format!(", near the {} singularity", singularity_name(s))
                        });
                    return Err(Stop::error(
                        span,
                        format!(
                            "cannot move along this line: {}: joint {} would turn at {speed:.2} rad/s, beyond its {} rad/s{near}",
                            where_(check.motion.t()),
                            i + 1,
                            JOINT_SPEED[i]
                        ),
                    )
                    .with_help("pass farther from the singularity, move slower, or move ptp"));
                }
            }
            kept.push(check.motion.steps(), &pose, &q);
            previous = q;
            check.kind = CheckKind::Line { previous };
            if sample.done {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// [`Interpreter::check_path`] of a joint-space move: refuses one whose
    /// tool tip passes below the workspace floor.
    fn check_joint_path_floor(&self, check: &mut PathCheck, budget: Option<usize>) -> Exec<bool> {
        let m = self.machine.as_ref().expect("machine built");
        let Some(floor) = m.supervisor.bounds.floor else {
            return Ok(true);
        };
        let duration = check.motion.profile.duration();
        for _ in 0..budget.unwrap_or(usize::MAX) {
            self.check_interrupt()?;
            let sample = check.motion.advance();
            let pose = sample.joints.and_then(|q| m.model().joints_to_pose(&q));
            if let Some(z) = pose.map(|p| p[2]).filter(|z| *z < floor) {
                let at = format!(
                    "{:.0} ms into the move ({:.0} ms in all)",
                    check.motion.t() * 1e3,
                    duration * 1e3
                );
                return Err(below_floor(z, floor, &at, check.span));
            }
            if sample.done || pose.is_none() {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The condition of an `until` with the values it had when it fired.
    fn until_text(&mut self, cond: &Expr) -> String {
        let written = if (cond.span.file.0 as usize) < self.sources.len() {
            self.sources.snippet(cond.span).to_string()
        } else {
            String::new()
        };
        let values = self.describe_condition(cond).replace(" is false", "");
        format!("{written} ({values}) at t = {:.3} s", self.time())
    }
}

/// A move refused because its tool tip would pass below the floor.
fn below_floor(z: f64, floor: f64, at: &str, span: Span) -> Stop {
    Stop::error(
        span,
        format!(
            "cannot move there: {at}, the tool tip would be at z = {}, below the workspace floor at {}",
            Quantity::new(z, Dim::LENGTH),
            Quantity::new(floor, Dim::LENGTH)
        ),
    )
    .with_help("the floor is the robot's mounting surface unless `manutec_r2(floor: ...)` declares another")
}

/// Where a move starts: the plan's pose, the arm's planned joints, and
/// whether the robot has joints at all.
struct MoveStart {
    pose: [f64; 6],
    joints: Option<[f64; 6]>,
    arm: bool,
}

/// The profile of a move along `path`; `None` when there is nothing to
/// move.
fn move_profile(path: &Path, limits: [Limit; 2], v_max: f64, a_max: f64) -> Option<Profile> {
    let maxima = (v_max, a_max);
    match path {
        Path::Joints { from, to } => joint_profile(from, to, limits),
        Path::Coordinates { from, to } => cartesian_profile(from, to, limits, maxima),
        Path::Cartesian { from, to } => {
            cartesian_profile(&six_of(from), &six_of(to), limits, maxima)
        }
    }
}

/// The profile of a joint-space move: each moving joint at most its
/// reference speed and acceleration (or the fraction of them a plain
/// number gives), the slowest joint setting the pace. `None` when no joint
/// moves.
fn joint_profile(from: &[f64; 6], to: &[f64; 6], [speed, accel]: [Limit; 2]) -> Option<Profile> {
    let mut vn = f64::INFINITY;
    let mut an = f64::INFINITY;
    for i in 0..6 {
        let d = (to[i] - from[i]).abs();
        if d > 0.0 {
            let v = speed.at(JOINT_SPEED[i]);
            let a = accel.at(JOINT_ACCEL[i]);
            vn = vn.min(v / d);
            an = an.min(a / d);
        }
    }
    if !vn.is_finite() {
        return None;
    }
    Some(Profile::new(vn, an))
}

/// What a move asks of a speed or an acceleration.
#[derive(Clone, Copy)]
enum Limit {
    /// Nothing: a joint's reference limit, a Cartesian move's default.
    Default,
    /// A plain number: this fraction of the limit.
    Fraction(f64),
    /// A quantity: this, and at most the limit.
    At(f64),
}

impl Limit {
    /// The limit `q` asks for, of the unit the checker found (or, where it
    /// found either, as `q`'s unit says).
    fn of(q: Option<Quantity>, unit: Option<LimitUnit>) -> Limit {
        let fraction = match (q, unit) {
            (None, _) => return Limit::Default,
            (Some(_), Some(LimitUnit::Fraction)) => true,
            (Some(_), Some(LimitUnit::Absolute)) => false,
            (Some(q), Some(LimitUnit::ByValue) | None) => q.dim.is_none(),
        };
        match q {
            Some(q) if fraction => Limit::Fraction(q.value),
            Some(q) => Limit::At(q.value),
            None => Limit::Default,
        }
    }

    /// A joint's limit, whose reference limit is `reference`.
    fn at(self, reference: f64) -> f64 {
        match self {
            // 1 * reference, exactly
            Limit::Default => reference,
            Limit::Fraction(f) => f * reference,
            Limit::At(x) => x.min(reference),
        }
    }

    /// A Cartesian move's limit: `default` if none is asked, at most `max`.
    fn pick(self, default: f64, max: f64) -> f64 {
        match self {
            Limit::Default => default,
            Limit::Fraction(f) => f * max,
            Limit::At(x) => x,
        }
        .min(max)
    }
}

/// The profile of a Cartesian move: speed and acceleration (m/s, m/s², or a
/// fraction of the robot's limits), rotation at most ROT_SPEED and ROT_ACCEL.
/// `None` when there is nothing to move.
fn cartesian_profile(
    from: &[f64; 6],
    to: &[f64; 6],
    [speed, accel]: [Limit; 2],
    (v_max, a_max): (f64, f64),
) -> Option<Profile> {
    let v = speed.pick(DEFAULT_SPEED, v_max);
    let a = accel.pick(DEFAULT_ACCEL, a_max);
    let lt =
        ((to[0] - from[0]).powi(2) + (to[1] - from[1]).powi(2) + (to[2] - from[2]).powi(2)).sqrt();
    let rotation = pose_of(from).rotation.inverse() * pose_of(to).rotation;
    let lr = rotation.angle();
    if lt < 1e-12 && lr < 1e-12 {
        return None;
    }
    let ratio = |x: f64, l: f64| if l > 1e-12 { x / l } else { f64::INFINITY };
    Some(Profile::new(
        ratio(v, lt).min(ratio(ROT_SPEED, lr)),
        ratio(a, lt).min(ratio(ROT_ACCEL, lr)),
    ))
}

/// A move that would take longer than the longest a statement may take
/// ([`MAX_DURATION`], as a `wait`): refused before anything moves (and
/// before its path is checked, sample by sample).
fn refuse_endless(profile: &Profile, span: Span) -> Exec<()> {
    let duration = profile.duration();
    if duration <= MAX_DURATION {
        return Ok(());
    }
    Err(Stop::error(
        span,
        format!(
            "this move would take {}, beyond the longest a statement may take, {LONGEST}",
            seconds(duration),
        ),
    )
    .with_help("raise the move's `speed` and `accel` (or the robot's `v_max` and `a_max`), or split the move"))
}

/// A computed `speed` or `accel` of `move lin` (with its unit) beyond the
/// robot's limit: refused, as the checker refuses a constant one.
fn refuse_beyond(q: Option<Quantity>, limit: f64, what: &str, span: Span) -> Exec<()> {
    match q {
        Some(q) if !q.dim.is_none() && q.value > limit * (1.0 + 1e-12) => Err(Stop::error(
            span,
            format!(
                "the {what} of {q} is beyond the robot's limit of {}",
                Quantity::new(limit, q.dim)
            ),
        )),
        _ => Ok(()),
    }
}

impl Stop {
    /// Adds a help line to an error.
    pub(super) fn with_help(self, help: &str) -> Stop {
        match self {
            Stop::Error(d) => Stop::Error(Box::new(d.with_help(help))),
            other => other,
        }
    }
}

/// A link counter as the trace keeps it (saturating).
fn counter(n: u64) -> u32 {
    n.min(u64::from(u32::MAX)) as u32
}

/// The check of a move's path as far as it got: the motion's copy at the
/// sample checked last.
#[derive(Clone, Debug)]
pub(super) struct PathCheck {
    motion: Motion,
    kind: CheckKind,
    span: Span,
}

/// What a [`PathCheck`] checks.
#[derive(Clone, Copy, Debug)]
enum CheckKind {
    /// A Cartesian line: reach, joint speeds, the floor; the joints at the
    /// sample checked last.
    Line { previous: [f64; 6] },
    /// A joint-space move: the floor.
    Floor,
}

/// Samples (cycles) of a Cartesian move checked before it starts on a
/// paced target: 1 s at 2 ms, more than any halt from a speed within the
/// limits takes (v_max / a_max: 0.125 s on the r2).
const CHECK_FIRST: usize = 500;

/// Samples checked each cycle after that: the check runs 8 times as fast
/// as the motion (about 7 us a cycle on the r2).
const CHECK_PER_CYCLE: usize = 8;

/// The stop of a contact too stiff for the simulated arm, naming the
/// object as the program does.
fn too_stiff_stop(
    m: &mut crate::runtime::Lockstep<Box<dyn crate::target::Target>>,
    fault: TargetFault,
    span: Span,
) -> Stop {
    let TargetFault::ContactTooStiff {
        object,
        stiffness,
        limit,
        sub_step,
        rotational,
    } = fault
    else {
        return Stop::internal(span, "not a contact's fault");
    };
    let time = m.time();
    let name = m
        .target
        .simulation()
        .and_then(|s| s.world().objects.get(object)?.name.clone())
        .map_or_else(
            || format!("the world's object {}", object + 1),
            |n| format!("`{n}`"),
        );
    let text = crate::target::too_stiff_text(&name, stiffness, limit, sub_step, rotational);
    let unit = if rotational { "Nm/rad" } else { "N/m" };
    Stop::error(span, format!("the robot stopped at t = {time:.3} s: {text}")).with_help(&format!(
        "declare {name} with a stiffness of at most {limit:.1e} {unit}: the simulated arm cannot follow a stiffer contact at this pose"
    ))
}
