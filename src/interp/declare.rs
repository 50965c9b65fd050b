//! Declarations as they run: the typed declarations the checker resolved
//! ([`crate::check::typed`]), their expressions evaluated, into the robot,
//! the sensors, the world and the tasks with each axis's controller spec.
//! Every default is the checker's table's; what is checked here is only
//! what a computed value can break.

use std::rc::Rc;

use nalgebra::Vector3;

use super::setup::{RobotDecl, SensorDecl, TaskDecl};
use super::value::Value;
use super::{Exec, Interpreter, Stop};
use crate::check::builtins::Param;
use crate::check::typed::Slot;
use crate::check::typed::{
    self, Arg, ControllerDecl, Decl, Decls, DistanceSensorDecl, ForceSensorDecl, LawDecl, LoopDecl,
    ModeDecl, Num, RobotParams, ShapeDecl, Stiffness, WorldObjectDecl,
};
use crate::control::{AxisDefaults, Contact, ControllerSpec, Law, LoopParams, Mode, AXES};
use crate::robot::load::ToolLoad;
use crate::spec::world::{ContactLaw, Object, Shape, Vibration};
use crate::spec::{DistanceSensorSpec, ForceSensorSpec, RobotConfig, MAX_DISTANCE_SENSORS};
use crate::syntax::ast::{Expr, Ident};
use crate::syntax::span::Span;
use crate::units::Quantity;

/// Where each task, sensor and function the checker numbered (its
/// [`Slot`]) is among those declared while running: the same, unless a
/// module's declarations ran before the program's that were checked
/// first, or (in the REPL) an input stopped before a declaration it holds.
#[derive(Clone, Debug, Default)]
pub(super) struct Slots {
    tasks: Vec<Option<usize>>,
    sensors: Vec<Option<usize>>,
    fns: Vec<Option<usize>>,
}

impl Slots {
    fn table(&mut self, slot: Slot) -> (&mut Vec<Option<usize>>, usize) {
        match slot {
            Slot::Task(s) => (&mut self.tasks, s),
            Slot::Sensor(s) => (&mut self.sensors, s),
            Slot::Function(s) => (&mut self.fns, s),
        }
    }

    fn set(&mut self, slot: Slot, index: usize) {
        let (table, s) = self.table(slot);
        if table.len() <= s {
            table.resize(s + 1, None);
        }
        table[s] = Some(index);
    }

    fn get(&self, slot: Slot) -> Option<usize> {
        let (table, s) = match slot {
            Slot::Task(s) => (&self.tasks, s),
            Slot::Sensor(s) => (&self.sensors, s),
            Slot::Function(s) => (&self.fns, s),
        };
        table.get(s).copied().flatten()
    }
}

/// `q` in SI units if it is within the range of `param` of the table (the
/// rule the checker holds a constant to), else the error at `span` in the
/// checker's words.
pub(super) fn within(param: &Param, q: Quantity, span: Span) -> Exec<f64> {
    let range = param.range;
    if !range.contains(q.value) {
        return Err(Stop::error(
            span,
            format!("`{}` must be {}, not {q}", param.name, range.describe()),
        ));
    }
    Ok(q.value)
}

/// A declaration the checker did not resolve: a bug of the checker.
fn unresolved(span: Span) -> Stop {
    Stop::unresolved(span, "declaration")
}

impl Interpreter<'_> {
    /// Records that the declaration named `name` is the `index`th of its
    /// kind declared while running.
    pub(super) fn bind_slot(&mut self, name: &Ident, index: usize) -> Exec<()> {
        let slot = *self
            .typed
            .names
            .get(&name.span)
            .ok_or_else(|| unresolved(name.span))?;
        self.decls.slots.set(slot, index);
        Ok(())
    }

    /// The declared task, sensor or function the name `id` stands for, as
    /// the checker resolved it; `None` for any other name (a variable, a
    /// built-in).
    pub(super) fn declared(&self, id: &Ident) -> Exec<Option<Value>> {
        let Some(&slot) = self.typed.names.get(&id.span) else {
            return Ok(None);
        };
        let Some(i) = self.decls.slots.get(slot) else {
            return Err(Stop::error(
                id.span,
                format!("`{}` is not declared: its declaration did not run", id.name),
            ));
        };
        Ok(Some(match slot {
            Slot::Task(_) => Value::Task(i),
            Slot::Sensor(_) => Value::Sensor(i),
            Slot::Function(_) => Value::Func(i),
        }))
    }

    /// The typed declarations, shared so that one can be read while its
    /// expressions are evaluated.
    fn typed(&self) -> Rc<Decls> {
        Rc::clone(&self.typed)
    }

    /// A quantity in SI units.
    fn value(&mut self, e: &Expr) -> Exec<f64> {
        Ok(self.quantity(e)?.value)
    }

    /// A declaration's argument in SI units, within its parameter's range:
    /// the table's rule, which the checker holds a constant to, held to a
    /// computed value (every computed value is finite: see `eval`).
    fn checked(&mut self, a: &Arg) -> Exec<f64> {
        let q = self.quantity(&a.expr)?;
        within(a.param, q, a.expr.span)
    }

    /// A declaration's parameter with a default: given (within its range)
    /// or the table's.
    fn num(&mut self, n: &Num) -> Exec<f64> {
        match n {
            Num::Given(a) => self.checked(a),
            Num::Default(x) => Ok(*x),
        }
    }

    /// A controller's parameter with a default: given or the table's (the
    /// core validates the controller as a whole).
    fn loop_num(&mut self, n: &Num) -> Exec<f64> {
        match n {
            Num::Given(a) => self.value(&a.expr),
            Num::Default(x) => Ok(*x),
        }
    }

    /// A declaration's parameter without a default, if given.
    fn given(&mut self, a: &Option<Arg>) -> Exec<Option<f64>> {
        a.as_ref().map(|a| self.checked(a)).transpose()
    }

    /// A controller's parameter without a default, if given.
    fn given_expr(&mut self, e: &Option<Expr>) -> Exec<Option<f64>> {
        e.as_ref().map(|e| self.value(e)).transpose()
    }

    /// A vector of three quantities, in SI units.
    fn vector3(&mut self, a: &Arg) -> Exec<[f64; 3]> {
        let v = self.eval(&a.expr)?;
        super::setup::vector3(&v, a.expr.span)
    }

    /// `robot = decoupled(...)` or `robot = manutec_r2(...)`.
    pub(super) fn declare_robot(&mut self, span: Span) -> Exec<()> {
        let typed = self.typed();
        let Some(Decl::Robot(r)) = typed.decls.get(&span) else {
            return Err(unresolved(span));
        };
        let cycle = self.checked(&r.cycle)?;
        let seed = self.given(&r.seed)?;
        let max_wait = self.num(&r.max_wait)?;
        let (config, v_max, a_max, floor) = self.robot_config(&r.model)?;
        self.decls.robot = Some(RobotDecl {
            config,
            cycle,
            v_max,
            a_max,
            max_wait,
            seed: seed.map(|s| s as u64),
            span,
            following_error: self.given(&r.following_error)?,
            joint_following_error: self.given(&r.joint_following_error)?,
            floor,
        });
        Ok(())
    }

    /// The robot a declaration names, with its speed and acceleration
    /// limits and its floor.
    fn robot_config(&mut self, model: &RobotParams) -> Exec<(RobotConfig, f64, f64, f64)> {
        match model {
            RobotParams::Decoupled {
                omega,
                zeta,
                v_max,
                a_max,
            } => Ok((
                RobotConfig::Decoupled {
                    omega: self.checked(omega)?,
                    zeta: self.checked(zeta)?,
                },
                self.num(v_max)?,
                self.num(a_max)?,
                0.0,
            )),
            RobotParams::ManutecR2 {
                load,
                load_com,
                tip_radius,
                friction,
                floor,
            } => {
                let config = RobotConfig::ManutecR2 {
                    load: self.num(load)?,
                    load_com: match load_com {
                        Some(a) => Some(self.vector3(a)?),
                        None => None,
                    },
                    tip_radius: self.num(tip_radius)?,
                    friction: self.num(friction)?,
                };
                let limits = crate::spec::MANUTEC_R2;
                Ok((config, limits.v_max, limits.a_max, self.num(floor)?))
            }
        }
    }

    /// `sensor NAME = force_torque(...)` or `distance(...)`.
    pub(super) fn declare_sensor(&mut self, name: &Ident, span: Span) -> Exec<()> {
        let typed = self.typed();
        let decl = match typed.decls.get(&span) {
            Some(Decl::Sensor(typed::SensorDecl::Force(f))) => self.declare_force_torque(f)?,
            Some(Decl::Sensor(typed::SensorDecl::Distance(d))) => self.declare_distance(d)?,
            _ => return Err(unresolved(span)),
        };
        self.bind_slot(name, self.decls.sensors.len())?;
        self.decls.sensors.push((name.name.clone(), decl));
        Ok(())
    }

    /// `force_torque(...)`: the sensor, the tool load on it, its contact
    /// threshold and timeout.
    fn declare_force_torque(&mut self, d: &ForceSensorDecl) -> Exec<SensorDecl> {
        let bandwidth = self.checked(&d.bandwidth)?;
        let range = self.num(&d.range)?;
        let mut offsets = [[0.0; 6]; 2];
        for (k, a) in d.bias.iter().enumerate() {
            if let Some(a) = a {
                // bias, torque bias, drift, torque drift
                let at = 3 * (k % 2);
                offsets[k / 2][at..at + 3].copy_from_slice(&self.vector3(a)?);
            }
        }
        let com = match &d.tool_com {
            Some(a) => self.vector3(a)?,
            None => [0.0; 3],
        };
        self.decls.tool_load = ToolLoad {
            mass: self.num(&d.tool_mass)?,
            com: Vector3::from(com),
        };
        let spec = ForceSensorSpec {
            period: self.checked(&d.period)?,
            delay: self.num(&d.delay)?,
            bandwidth: Some(bandwidth),
            noise: self.num(&d.noise)?,
            range,
            // a tenth of a metre of lever at full force, if not given
            torque_range: self.given(&d.torque_range)?.unwrap_or(range * 0.1),
            bias: offsets[0],
            drift: offsets[1],
        };
        self.decls.contact_threshold = Some(self.num(&d.contact_threshold)?);
        self.decls.sensor_timeout = self.given(&d.timeout)?;
        Ok(SensorDecl::Force(spec))
    }

    /// `distance(...)`: the next of the distance sensors.
    fn declare_distance(&mut self, d: &DistanceSensorDecl) -> Exec<SensorDecl> {
        if d.index >= MAX_DISTANCE_SENSORS {
            return Err(Stop::error(
                d.span,
                format!("at most {MAX_DISTANCE_SENSORS} distance sensors are supported"),
            ));
        }
        let spec = DistanceSensorSpec {
            period: self.checked(&d.period)?,
            delay: self.num(&d.delay)?,
            range: self.num(&d.range)?,
            noise: self.num(&d.noise)?,
        };
        Ok(SensorDecl::Distance(spec, d.index))
    }

    /// `world { ... }`: every object, before the robot first moves.
    pub(super) fn declare_world(&mut self, span: Span) -> Exec<()> {
        if self.machine.is_some() {
            return Err(Stop::error(
                span,
                "the world must be declared before the robot first moves",
            ));
        }
        let typed = self.typed();
        let Some(Decl::World(objects)) = typed.decls.get(&span) else {
            return Err(unresolved(span));
        };
        for o in objects {
            self.declare_world_object(o)?;
        }
        Ok(())
    }

    /// One object of `world { }`.
    fn declare_world_object(&mut self, o: &WorldObjectDecl) -> Exec<()> {
        let shape = match &o.shape {
            ShapeDecl::Spring {
                axis,
                at,
                stiffness,
                law,
            } => Shape::Spring {
                axis: *axis,
                at: self.checked(at)?,
                stiffness: self.checked(stiffness)?,
                law: self.contact_law(law)?,
            },
            ShapeDecl::Plane {
                point,
                normal,
                stiffness,
                friction,
                law,
                vibration,
            } => {
                let normal = Vector3::from(self.vector3(normal)?);
                let norm = normal.norm();
                if !(norm > 0.0) {
                    return Err(Stop::error(o.span, "the plane's normal must not be zero"));
                }
                Shape::Plane {
                    point: Vector3::from(self.vector3(point)?),
                    normal: normal / norm,
                    stiffness: self.checked(stiffness)?,
                    friction: self.num(friction)?,
                    law: self.contact_law(law)?,
                    vibration: Vibration {
                        amplitude: self.num(&vibration[0])?,
                        frequency: self.num(&vibration[1])?,
                    },
                }
            }
        };
        self.decls.world.objects.push(Object {
            name: o.name.clone(),
            shape,
        });
        Ok(())
    }

    /// The stiffness law of a world object from its exponent and reference
    /// depth.
    fn contact_law(&mut self, [exponent, reference]: &[Num; 2]) -> Exec<ContactLaw> {
        Ok(ContactLaw {
            exponent: self.num(exponent)?,
            reference: self.num(reference)?,
        })
    }

    /// `task NAME in FRAME { ... }`.
    pub(super) fn declare_task(&mut self, name: &Ident, span: Span) -> Exec<()> {
        let typed = self.typed();
        let Some(Decl::Task(task)) = typed.decls.get(&span) else {
            return Err(unresolved(span));
        };
        let frame = match self.eval(&task.frame)? {
            Value::Frame(f) => f,
            other => {
                return Err(Stop::internal(
                    span,
                    format!("a task frame must be a frame, not a {}", other.kind()),
                ))
            }
        };
        if self.decls.robot.is_none() {
            return Err(Stop::error(span, "declare the robot before its tasks"));
        }
        let mut specs = [ControllerSpec::new(Mode::Position); 6];
        let mut distance_sensor = [None; 6];
        let mut controller_spans = [None; 6];
        for &(i, ref c) in &task.axes {
            let (spec, sensor) = self.controller_spec(c, i)?;
            specs[i] = spec;
            distance_sensor[i] = sensor;
            controller_spans[i] = Some(c.span);
        }
        self.bind_slot(name, self.decls.tasks.len())?;
        self.decls.tasks.push(TaskDecl {
            name: task.name.clone(),
            frame,
            specs,
            distance_sensor,
            controller_spans,
        });
        Ok(())
    }

    /// The controller the checker resolved at `span` (a `switch`'s).
    pub(super) fn controller_at(
        &mut self,
        span: Span,
        axis: usize,
    ) -> Exec<(ControllerSpec, Option<usize>)> {
        let typed = self.typed();
        let c = typed
            .controllers
            .get(&span)
            .ok_or_else(|| unresolved(span))?;
        self.controller_spec(c, axis)
    }

    /// The controller spec of axis `axis` and the distance sensor it reads.
    fn controller_spec(
        &mut self,
        c: &ControllerDecl,
        axis: usize,
    ) -> Exec<(ControllerSpec, Option<usize>)> {
        let defaults = self.axis_defaults(axis);
        let (mode, sensor) = self.mode(&c.mode, &defaults)?;
        let mut spec = ControllerSpec::new(mode);
        spec.a_max = self.given_expr(&c.a_max)?;
        spec.v_max = self.given_expr(&c.v_max)?;
        spec.max_correction = self.given_expr(&c.max_correction)?;
        spec.max_force = self.given_expr(&c.max_force)?;
        let robot = self.decls.robot.expect("robot declared");
        spec.validate(robot.cycle).map_err(|e| {
            Stop::error(
                c.span,
                format!("axis {}: {}", AXES[axis], crate::units::ParamMessage(&e)),
            )
        })?;
        Ok((spec, sensor))
    }

    /// A controller's mode with its set point and loop, and the distance
    /// sensor it reads.
    fn mode(&mut self, m: &ModeDecl, defaults: &AxisDefaults) -> Exec<(Mode, Option<usize>)> {
        let sensor = (defaults.sensor_delay, defaults.sensor_bandwidth);
        Ok(match m {
            ModeDecl::Position => (Mode::Position, None),
            ModeDecl::Velocity { v } => (Mode::Velocity { v: self.value(v)? }, None),
            ModeDecl::Force {
                f,
                stiffness,
                params,
            } => {
                let f_des = self.value(f)?;
                let k = self.value(stiffness)?;
                let params = self.loop_params(params, Contact::Stiffness(k), sensor, defaults)?;
                (Mode::Force { f_des, params }, None)
            }
            ModeDecl::Impedance {
                k,
                stiffness,
                bias,
                params,
            } => {
                let k_s = self.value(stiffness)?;
                let k_rel = match k {
                    Stiffness::Relative(e) => self.value(e)?,
                    Stiffness::Absolute(e) => self.value(e)? / k_s,
                };
                let f_des = self.loop_num(bias)?;
                let params = self.loop_params(params, Contact::Stiffness(k_s), sensor, defaults)?;
                let mode = Mode::Impedance {
                    k_rel,
                    f_des,
                    params,
                };
                (mode, None)
            }
            ModeDecl::Distance { d, sensor, params } => {
                let d_des = self.value(d)?;
                let (delay, index) = self.distance_sensor(sensor)?;
                let contact = Contact::Distance;
                let params = self.loop_params(params, contact, (delay, None), defaults)?;
                (Mode::Distance { d_des, params }, Some(index))
            }
        })
    }

    /// The dead time and index of the distance sensor `e` names.
    fn distance_sensor(&mut self, e: &Expr) -> Exec<(f64, usize)> {
        let Value::Sensor(s) = self.eval(e)? else {
            return Err(Stop::internal(e.span, "`sensor` must name a sensor"));
        };
        match &self.decls.sensors[s].1 {
            SensorDecl::Distance(d, index) => Ok((d.delay, *index)),
            SensorDecl::Force(_) => Err(Stop::internal(
                e.span,
                "distance control needs a distance sensor",
            )),
        }
    }

    /// The loop of a force, impedance or distance controller on `contact`;
    /// `(delay, bandwidth)` is the model of
    /// the sensor it reads, unless the controller gives one.
    fn loop_params(
        &mut self,
        l: &LoopDecl,
        contact: Contact,
        (delay, bandwidth): (f64, Option<f64>),
        defaults: &AxisDefaults,
    ) -> Exec<LoopParams> {
        Ok(LoopParams {
            contact,
            c: self.loop_num(&l.c)?,
            filter: l.filter,
            feedback: l.feedback,
            servo_omega: self
                .given_expr(&l.servo_omega)?
                .unwrap_or(defaults.servo_omega),
            servo_zeta: self
                .given_expr(&l.servo_zeta)?
                .unwrap_or(defaults.servo_zeta),
            sensor_delay: self.given_expr(&l.sensor_delay)?.unwrap_or(delay),
            sensor_bandwidth: self.given_expr(&l.sensor_bandwidth)?.or(bandwidth),
            law: match &l.law {
                LawDecl::Predictive => Law::Predictive,
                LawDecl::P { kp } => Law::P {
                    kp: self.value(kp)?,
                },
                LawDecl::Pd { kp, kd } => Law::Pd {
                    kp: self.value(kp)?,
                    kd: self.value(kd)?,
                },
                LawDecl::Lowpass { kp, pole } => Law::Lowpass {
                    kp: self.value(kp)?,
                    pole: self.value(pole)?,
                },
            },
        })
    }
}
