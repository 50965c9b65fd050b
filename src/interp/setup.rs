//! Declarations as the program makes them (robot, sensors, world, tasks) and
//! their translation into the target's configuration and the core's
//! controller specs.

use std::rc::Rc;

use nalgebra::Vector3;

use super::value::{Frame, Value};
use super::{Exec, Interpreter, Stop};
use crate::check::builtins::{
    ARM_A_MAX, ARM_ROT_A_MAX, ARM_ROT_V_MAX, ARM_V_MAX, MAX_LOAD, MAX_TIP_RADIUS,
};
use crate::control::task::is_rotational;
use crate::control::{
    AxisDefaults, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, ModeKind, Six, TaskCore,
    AXES,
};
use crate::robot::load::ToolLoad;
use crate::runtime::lockstep::Compensation;
use crate::runtime::supervise::{Bounds, Supervisor};
use crate::spec::world::{ContactLaw, Object, Shape, Vibration, World, DEFAULT_REFERENCE_DEPTH};
use crate::spec::{DistanceSensorSpec, ForceSensorSpec, RobotConfig, Setup, MAX_DISTANCE_SENSORS};
use crate::syntax::ast::{Arg, Call, Expr, ExprKind, Ident};
use crate::syntax::span::Span;
use crate::target::{BuildError, RobotModel};

/// The robot as declared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct RobotDecl {
    pub config: RobotConfig,
    pub cycle: f64,
    pub v_max: f64,
    pub a_max: f64,
    /// The longest wait on a condition (s): see [`super::pacing`].
    pub max_wait: f64,
    pub seed: Option<u64>,
    pub span: Span,
    /// Declared bound on the tool's following error (m).
    pub following_error: Option<f64>,
    /// Declared bound on a joint's following error (rad).
    pub joint_following_error: Option<f64>,
    /// Lowest height of the tool tip (m), for the arm.
    pub floor: f64,
}

/// The following error bound every robot has at the least (m), and every
/// joint (rad): well above what the simulated robots show following their
/// fastest moves (under 6 mm and 0.1 deg).
pub(super) const FOLLOWING_ERROR: f64 = 0.020;
pub(super) const JOINT_FOLLOWING_ERROR: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// How long a force or impedance axis may bang at its speed limit back and
/// forth before it halts (s).
pub(super) const OSCILLATION_TIME: f64 = 0.5;

/// Joint reference limits for path planning (MANUTEC.md): speed (rad/s)
/// and acceleration (rad/s²) of joints 1-6.
pub(super) use crate::check::builtins::{JOINT_ACCEL, JOINT_SPEED};

/// A declared sensor.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum SensorDecl {
    Force(ForceSensorSpec),
    /// With its index among the distance sensors.
    Distance(DistanceSensorSpec, usize),
}

/// A declared task: its frame and every axis's controller.
#[derive(Clone, Debug)]
pub(super) struct TaskDecl {
    pub name: String,
    pub frame: Frame,
    pub specs: [ControllerSpec; 6],
    /// The distance sensor each distance axis reads.
    pub distance_sensor: [Option<usize>; 6],
    /// Where each declared axis's controller is written: what a parameter
    /// error at the task's activation points at.
    pub controller_spans: [Option<Span>; 6],
}

/// Everything declared so far.
#[derive(Clone, Debug, Default)]
pub(super) struct Declarations {
    pub robot: Option<RobotDecl>,
    pub sensors: Vec<(String, SensorDecl)>,
    pub world: World,
    pub tasks: Vec<TaskDecl>,
    /// The tool load the force-torque sensor's compensation subtracts.
    pub tool_load: ToolLoad,
    /// The force above which `zero` finds the tool in contact (N), if the
    /// sensor's declaration sets it ([`CONTACT_THRESHOLD`] otherwise).
    pub contact_threshold: Option<f64>,
    /// The force-torque sensor's declared timeout (s).
    pub sensor_timeout: Option<f64>,
}

/// The force above which `zero` finds the tool in contact, by default (N):
/// above the residual of a tool load declared within 10 % of 2 kg, below
/// the smallest set point a force-controlled task usually presses with.
pub(super) const CONTACT_THRESHOLD: f64 = 2.0;

/// The force-torque sensor's timeout by default, in sample periods (at
/// least a period and two control cycles).
pub(super) const SENSOR_TIMEOUT_PERIODS: f64 = 4.0;

impl Declarations {
    pub fn force_sensor(&self) -> Option<ForceSensorSpec> {
        self.sensors.iter().find_map(|(_, s)| match s {
            SensorDecl::Force(f) => Some(*f),
            SensorDecl::Distance(..) => None,
        })
    }
}

pub(super) use crate::control::task::axis_index;

impl Interpreter<'_> {
    /// Named and positional arguments of a declaration call, evaluated.
    pub(super) fn eval_args(&mut self, call: &Call) -> Exec<Vec<(Option<String>, Value, Span)>> {
        let mut out = Vec::with_capacity(call.args.len());
        for Arg { name, value, span } in &call.args {
            let v = match (&value.kind, name.as_ref().map(|n| n.name.as_str())) {
                // bare words of enum-valued parameters and axis names
                (ExprKind::Name(id), Some("filter" | "feedback" | "law" | "axis")) => {
                    Value::Word(Rc::from(id.name.as_str()))
                }
                _ => self.eval(value)?,
            };
            out.push((name.as_ref().map(|n| n.name.clone()), v, *span));
        }
        Ok(out)
    }

    /// `robot = decoupled(...)` or `robot = manutec_r2(...)`.
    pub(super) fn declare_robot(&mut self, call: &Call, span: Span) -> Exec<()> {
        if self.decls.robot.is_some() {
            return Err(Stop::error(span, "a program has exactly one robot"));
        }
        let args = self.eval_args(call)?;
        let given = Given { args: &args, call };
        let cycle = given.num("cycle", Some(0.002))?;
        let seed = given.num("seed", Some(f64::NAN))?;
        let max_wait = given.num("max_wait", Some(super::pacing::DEFAULT_MAX_WAIT))?;
        if !(max_wait > 0.0 && max_wait <= super::pacing::MAX_DURATION) {
            return Err(Stop::error(
                call.span,
                format!("`max_wait` must be greater than 0 and at most 1 h, not {max_wait} s"),
            ));
        }
        let (config, v_max, a_max) = robot_config(&given)?;
        let optional = |name: &str| {
            given
                .num(name, Some(f64::NAN))
                .map(|v| (!v.is_nan()).then_some(v))
        };
        let following_error = optional("following_error")?;
        let joint_following_error = optional("joint_following_error")?;
        let floor = given.num("floor", Some(0.0))?;
        let positive = |v: Option<f64>| v.is_none_or(|v| v > 0.0 && v.is_finite());
        if !(positive(following_error) && positive(joint_following_error) && floor.is_finite()) {
            return Err(Stop::error(
                call.span,
                "the following error bounds must be positive and the floor finite",
            ));
        }
        self.decls.robot = Some(RobotDecl {
            config,
            cycle,
            v_max,
            a_max,
            max_wait,
            seed: seed.is_finite().then_some(seed as u64),
            span,
            following_error,
            joint_following_error,
            floor,
        });
        Ok(())
    }

    /// `sensor NAME = force_torque(...)` or `distance(...)`.
    pub(super) fn declare_sensor(&mut self, name: &str, call: &Call) -> Exec<()> {
        let args = self.eval_args(call)?;
        let given = Given { args: &args, call };
        let decl = match call.callee.name.as_str() {
            "force_torque" => self.declare_force_torque(&given)?,
            "distance" => self.declare_distance(&given)?,
            other => {
                return Err(Stop::internal(
                    call.callee.span,
                    format!("unknown sensor `{other}`"),
                ))
            }
        };
        self.decls.sensors.push((name.to_string(), decl));
        Ok(())
    }

    /// `force_torque(...)`: the sensor, the tool load on it, its contact
    /// threshold and timeout.
    fn declare_force_torque(&mut self, given: &Given) -> Exec<SensorDecl> {
        let (args, call) = (given.args, given.call);
        let num = |key: &str, default: f64| given.num_or(key, default);
        if self.decls.force_sensor().is_some() {
            return Err(Stop::error(
                call.span,
                "only one force-torque sensor can be simulated",
            ));
        }
        let bandwidth = num("bandwidth", f64::INFINITY);
        let range = num("range", 1e4);
        let pair = |force: &str, torque: &str| -> Exec<Six> {
            let mut out = [0.0; 6];
            for (key, at) in [(force, 0), (torque, 3)] {
                if let Some((_, v, s)) = args.iter().find(|(n, ..)| n.as_deref() == Some(key)) {
                    out[at..at + 3].copy_from_slice(&vector3(v, *s)?);
                }
            }
            Ok(out)
        };
        let com = match args.iter().find(|(n, ..)| n.as_deref() == Some("tool_com")) {
            Some((_, v, s)) => vector3(v, *s)?,
            None => [0.0; 3],
        };
        self.decls.tool_load = ToolLoad {
            mass: num("tool_mass", 0.0),
            com: Vector3::from(com),
        };
        let threshold = num("contact_threshold", CONTACT_THRESHOLD);
        let spec = ForceSensorSpec {
            period: num("period", 0.0),
            delay: num("delay", 0.0),
            bandwidth: bandwidth.is_finite().then_some(bandwidth),
            noise: num("noise", 0.0),
            range,
            // a tenth of a metre of lever at full force, if not given
            torque_range: num("torque_range", range * 0.1),
            bias: pair("bias", "torque_bias")?,
            drift: pair("drift", "torque_drift")?,
        };
        // the checker's ranges again, for computed values: no NaN
        // may reach the sensor or the compensation
        let load = &self.decls.tool_load;
        let finite = spec.bias.iter().chain(&spec.drift).chain(load.com.iter());
        if !(finite.into_iter().all(|v| v.is_finite())
            && load.mass >= 0.0
            && load.mass.is_finite()
            && threshold > 0.0
            && threshold.is_finite()
            && spec.torque_range > 0.0
            && spec.torque_range.is_finite())
        {
            return Err(Stop::error(
                call.span,
                "the sensor's bias, drift, tool load, contact threshold and torque range must be finite, the mass 0 or more, the threshold and range positive",
            ));
        }
        self.decls.contact_threshold = Some(threshold);
        let timeout = num("timeout", f64::NAN);
        if !timeout.is_nan() {
            if !(timeout > 0.0 && timeout.is_finite()) {
                return Err(Stop::error(
                    call.span,
                    "the sensor's timeout must be positive",
                ));
            }
            self.decls.sensor_timeout = Some(timeout);
        }
        Ok(SensorDecl::Force(spec))
    }

    /// `distance(...)`: the next of the distance sensors.
    fn declare_distance(&self, given: &Given) -> Exec<SensorDecl> {
        let call = given.call;
        let num = |key: &str, default: f64| given.num_or(key, default);
        let index = self
            .decls
            .sensors
            .iter()
            .filter(|(_, s)| matches!(s, SensorDecl::Distance(..)))
            .count();
        if index >= MAX_DISTANCE_SENSORS {
            return Err(Stop::error(
                call.span,
                format!("at most {MAX_DISTANCE_SENSORS} distance sensors are supported"),
            ));
        }
        Ok(SensorDecl::Distance(
            DistanceSensorSpec {
                period: num("period", 0.0),
                delay: num("delay", 0.0),
                range: num("range", 0.1),
                noise: num("noise", 0.0),
            },
            index,
        ))
    }

    /// `S.tool_mass = M`, `S.tool_com = (x, y, z)`, `S.contact_threshold =
    /// F`: the program's belief about its tool changes (it picked a part
    /// up); the compensation uses it from the next cycle on.
    pub(super) fn assign_sensor(
        &mut self,
        sensor: &Ident,
        param: &Ident,
        v: &Value,
        span: Span,
    ) -> Exec<()> {
        let is_force = self
            .sensor_value(&sensor.name)
            .is_some_and(|i| matches!(self.decls.sensors[i].1, SensorDecl::Force(_)));
        if !is_force {
            return Err(Stop::internal(
                sensor.span,
                format!("`{}` is no force-torque sensor", sensor.name),
            ));
        }
        let bad = |what: &str| {
            Stop::error(
                span,
                format!("`{}.{}` {what}, not {v}", sensor.name, param.name),
            )
        };
        match (param.name.as_str(), v) {
            ("tool_mass", Value::Num(q)) => {
                if !(q.value >= 0.0 && q.value.is_finite()) {
                    return Err(bad("must be 0 kg or more"));
                }
                self.decls.tool_load.mass = q.value;
            }
            ("tool_com", _) => {
                let com = vector3(v, span)?;
                if !com.iter().all(|c| c.is_finite()) {
                    return Err(bad("must be finite"));
                }
                self.decls.tool_load.com = Vector3::from(com);
            }
            ("contact_threshold", Value::Num(q)) => {
                if !(q.value > 0.0 && q.value.is_finite()) {
                    return Err(bad("must be positive"));
                }
                self.decls.contact_threshold = Some(q.value);
            }
            _ => {
                return Err(Stop::internal(
                    param.span,
                    format!("a force-torque sensor has no assignable `{}`", param.name),
                ))
            }
        }
        if let Some(m) = &mut self.machine {
            m.compensation.load = self.decls.tool_load;
        }
        let text = format!("{}.{} = {v}", sensor.name, param.name);
        self.event(span, &text);
        Ok(())
    }

    /// One object of `world { }`.
    pub(super) fn declare_world_object(&mut self, name: Option<&str>, call: &Call) -> Exec<()> {
        let args = self.eval_args(call)?;
        let find = |key: &str| {
            args.iter()
                .find(|(n, ..)| n.as_deref() == Some(key))
                .map(|(_, v, _)| v.clone())
        };
        let num = |key: &str, default: f64| match find(key) {
            Some(Value::Num(q)) => q.value,
            _ => default,
        };
        let vector = |key: &str| -> Exec<Vector3<f64>> {
            match find(key) {
                Some(Value::Vector(v)) if v.len() == 3 => {
                    Ok(Vector3::new(v[0].value, v[1].value, v[2].value))
                }
                _ => Err(Stop::internal(
                    call.span,
                    format!("`{key}` must be a vector of three"),
                )),
            }
        };
        let shape = match call.callee.name.as_str() {
            "spring" => {
                let axis = match find("axis") {
                    Some(Value::Word(w)) => axis_index(&w),
                    _ => None,
                }
                .ok_or_else(|| Stop::internal(call.span, "spring without an axis"))?;
                Shape::Spring {
                    axis,
                    at: num("at", 0.0),
                    stiffness: num("stiffness", 0.0),
                    law: contact_law(&num),
                }
            }
            "plane" => {
                let normal = vector("normal")?;
                let norm = normal.norm();
                if !(norm > 0.0) {
                    return Err(Stop::error(
                        call.span,
                        "the plane's normal must not be zero",
                    ));
                }
                Shape::Plane {
                    point: vector("point")?,
                    normal: normal / norm,
                    stiffness: num("stiffness", 0.0),
                    friction: num("friction", 0.0),
                    law: contact_law(&num),
                    vibration: Vibration {
                        amplitude: num("vibration", 0.0),
                        frequency: num("frequency", 0.0),
                    },
                }
            }
            other => {
                return Err(Stop::internal(
                    call.callee.span,
                    format!("unknown world object `{other}`"),
                ))
            }
        };
        validate_shape(&shape).map_err(|e| Stop::error(call.span, e))?;
        self.decls.world.objects.push(Object {
            name: name.map(str::to_string),
            shape,
        });
        Ok(())
    }

    /// The defaults axis `i` starts with on this robot.
    pub(super) fn axis_defaults(&self, i: usize) -> AxisDefaults {
        let robot = self.decls.robot.expect("robot declared");
        let (omega, zeta) = robot.config.servo();
        let sensor = self.decls.force_sensor();
        let rot = is_rotational(i);
        let arm = robot.config.is_arm();
        AxisDefaults {
            v_max: if arm && rot {
                ARM_ROT_V_MAX
            } else {
                robot.v_max
            },
            a_max: if arm && rot {
                ARM_ROT_A_MAX
            } else {
                robot.a_max
            },
            max_correction: if rot { 0.5 } else { 0.05 },
            max_force: if rot { 100.0 } else { 1000.0 },
            servo_omega: omega,
            servo_zeta: zeta,
            sensor_delay: sensor.map_or(0.0, |s| s.delay),
            sensor_bandwidth: sensor.and_then(|s| s.bandwidth),
        }
    }

    /// Builds the target and the core when the robot is first needed.
    pub(super) fn ensure_machine(&mut self, span: Span) -> Exec<()> {
        if self.machine.is_some() {
            return Ok(());
        }
        let Some(robot) = self.decls.robot else {
            return Err(Stop::error(span, "no robot is declared").with_help(
                "declare one first: `robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)`",
            ));
        };
        let setup = Setup {
            robot: robot.config,
            cycle: robot.cycle,
            force_sensor: self.decls.force_sensor(),
            distance_sensors: self
                .decls
                .sensors
                .iter()
                .filter_map(|(_, s)| match s {
                    SensorDecl::Distance(d, _) => Some(*d),
                    SensorDecl::Force(_) => None,
                })
                .collect(),
            world: self.decls.world.clone(),
            seed: robot.seed.unwrap_or(self.seed),
        };
        let target = self.builder.build(&setup).map_err(|e| match e {
            BuildError::Declaration(e) => Stop::error(robot.span, e),
            BuildError::Target(e) => Stop::error(span, e),
        })?;
        let defaults: Vec<AxisDefaults> = (0..6).map(|i| self.axis_defaults(i)).collect();
        let mut machine = super::Lockstep::new(TaskCore::new(robot.cycle, |i| defaults[i]), target);
        machine.compensation = Compensation {
            load: self.decls.tool_load,
            // the point the wrist sensor's readings are referred to
            tip: match machine.model() {
                RobotModel::Decoupled => Vector3::zeros(),
                RobotModel::Arm(k) => Vector3::new(0.0, 0.0, k.geometry.tool),
            },
            tare: [0.0; 6],
        };
        let wrench = machine.target.measurement().wrench;
        machine.supervisor = Supervisor::new(self.bounds(&robot), wrench);
        self.machine = Some(machine);
        Ok(())
    }

    /// The supervision's bounds for this robot and its sensors: the
    /// declared ones, else the defaults (see `docs/reliability.md`).
    fn bounds(&self, robot: &RobotDecl) -> Bounds {
        let sensor = self.decls.force_sensor();
        let (omega, zeta) = robot.config.servo();
        let arm = robot.config.is_arm();
        // twice the lag 2 zeta v / omega of a position loop at the robot's
        // speed limit, above the floor of the bound
        let lag = 4.0 * zeta * robot.v_max / omega;
        Bounds {
            cycle: robot.cycle,
            sensor_period: sensor.map(|s| s.period),
            sensor_timeout: self.decls.sensor_timeout.unwrap_or_else(|| {
                sensor.map_or(f64::INFINITY, |s| {
                    (SENSOR_TIMEOUT_PERIODS * s.period).max(s.period + 2.0 * robot.cycle)
                })
            }),
            stuck_watch: sensor.is_some_and(|s| s.noise > 0.0),
            contact_threshold: self.decls.contact_threshold.unwrap_or(CONTACT_THRESHOLD),
            following_error: robot.following_error.unwrap_or(FOLLOWING_ERROR + lag),
            joint_following_error: robot.joint_following_error.unwrap_or(if arm {
                JOINT_FOLLOWING_ERROR
            } else {
                JOINT_FOLLOWING_ERROR + lag
            }),
            floor: arm.then_some(robot.floor),
            oscillation_time: OSCILLATION_TIME,
        }
    }

    /// The controller an expression names for axis `i`: a bare `position`
    /// or a call `force(...)`, `impedance(...)`, ...
    pub(super) fn controller_spec(
        &mut self,
        expr: &Expr,
        axis: usize,
    ) -> Exec<(ControllerSpec, Option<usize>)> {
        let (name, call) = match &expr.kind {
            ExprKind::Name(id) => (id.name.as_str(), None),
            ExprKind::Call(call) => (call.callee.name.as_str(), Some(call)),
            _ => {
                return Err(Stop::internal(
                    expr.span,
                    "a controller must be a name or a call",
                ))
            }
        };
        let kind = ModeKind::from_name(name)
            .ok_or_else(|| Stop::internal(expr.span, format!("unknown controller `{name}`")))?;
        let args = match call {
            Some(c) => self.eval_args(c)?,
            None => Vec::new(),
        };
        let mut spec = ControllerSpec::new(initial_mode(kind, &self.axis_defaults(axis)));
        let sensor = self.apply_controller_args(&mut spec, &args)?;
        let robot = self.decls.robot.expect("robot declared");
        spec.validate(robot.cycle).map_err(|e| {
            Stop::error(
                expr.span,
                format!("axis {}: {}", AXES[axis], crate::units::ParamMessage(&e)),
            )
        })?;
        Ok((spec, sensor))
    }

    /// Sets a controller's parameters from its call's arguments (`law`
    /// first, so that the gains after it find their law; `k_r` last, as a
    /// ratio to the stiffness); the distance sensor it reads, if any.
    fn apply_controller_args(
        &self,
        spec: &mut ControllerSpec,
        args: &[(Option<String>, Value, Span)],
    ) -> Exec<Option<usize>> {
        let mut sensor = None;
        let mut k_r = None;
        // `law` first, so that the gains after it find their law
        let law_first = args.iter().filter(|(n, ..)| n.as_deref() == Some("law"));
        let others = args.iter().filter(|(n, ..)| n.as_deref() != Some("law"));
        for (name, value, span) in law_first.chain(others) {
            match name.as_deref() {
                None => set_param(spec, "setpoint", value, *span)?,
                Some("sensor") => {
                    let Value::Sensor(s) = value else {
                        return Err(Stop::internal(*span, "`sensor` must name a sensor"));
                    };
                    match &self.decls.sensors[*s].1 {
                        SensorDecl::Distance(d, index) => {
                            sensor = Some(*index);
                            if let Mode::Distance { params, .. } = &mut spec.mode {
                                params.sensor_delay = d.delay;
                            }
                        }
                        SensorDecl::Force(_) => {
                            return Err(Stop::internal(
                                *span,
                                "distance control needs a distance sensor",
                            ))
                        }
                    }
                }
                Some("k_r") => k_r = Some((value.clone(), *span)),
                Some(other) => set_param(spec, other, value, *span)?,
            }
        }
        if let (Some((value, span)), Mode::Impedance { k_rel, params, .. }) = (k_r, &mut spec.mode)
        {
            *k_rel = num(&value, span)? / params.stiffness;
        }
        Ok(sensor)
    }
}

/// A declaration call's evaluated arguments, by name.
struct Given<'a> {
    args: &'a [(Option<String>, Value, Span)],
    call: &'a Call,
}

impl Given<'_> {
    /// The value of argument `name` and where it is written.
    fn get(&self, name: &str) -> Option<(Value, Span)> {
        self.args
            .iter()
            .find(|(n, ..)| n.as_deref() == Some(name))
            .map(|(_, v, s)| (v.clone(), *s))
    }

    /// The quantity argument `name` (SI units), else `default`.
    fn num(&self, name: &str, default: Option<f64>) -> Exec<f64> {
        match self.get(name) {
            Some((Value::Num(q), _)) => Ok(q.value),
            Some((_, s)) => Err(Stop::internal(s, format!("`{name}` is not a quantity"))),
            None => {
                default.ok_or_else(|| Stop::internal(self.call.span, format!("`{name}` missing")))
            }
        }
    }

    /// The quantity argument `key` (SI units), else `default`.
    fn num_or(&self, key: &str, default: f64) -> f64 {
        self.args
            .iter()
            .find(|(n, ..)| n.as_deref() == Some(key))
            .and_then(|(_, v, _)| match v {
                Value::Num(q) => Some(q.value),
                _ => None,
            })
            .unwrap_or(default)
    }

    /// A computed value the checker could not see: finite, 0 or more.
    fn non_negative(&self, name: &str, default: f64, what: &str, unit: &str) -> Exec<f64> {
        match self.num(name, Some(default))? {
            v if v >= 0.0 && v.is_finite() => Ok(v),
            v => Err(Stop::error(
                self.call.span,
                format!("{what} must be 0 or more, not {v}{unit}"),
            )),
        }
    }
}

/// The robot a declaration names, with its speed and acceleration limits.
fn robot_config(given: &Given) -> Exec<(RobotConfig, f64, f64)> {
    let call = given.call;
    match call.callee.name.as_str() {
        "decoupled" => Ok((
            RobotConfig::Decoupled {
                omega: given.num("omega", Some(50.0))?,
                zeta: given.num("zeta", Some(0.75))?,
            },
            given.num("v_max", Some(1.0))?,
            given.num("a_max", Some(1000.0))?,
        )),
        "manutec_r2" => Ok((manutec_config(given)?, ARM_V_MAX, ARM_A_MAX)),
        other => Err(Stop::internal(
            call.callee.span,
            format!("unknown robot `{other}`"),
        )),
    }
}

/// `manutec_r2(load, load_com, tip_radius, friction)`.
fn manutec_config(given: &Given) -> Exec<RobotConfig> {
    let span = given.call.span;
    Ok(RobotConfig::ManutecR2 {
        load: match given.non_negative("load", 0.0, "the load", " kg")? {
            v if v <= MAX_LOAD => v,
            v => {
                return Err(Stop::error(
                    span,
                    format!("the load must be at most {MAX_LOAD} kg, not {v} kg"),
                ))
            }
        },
        load_com: match given.get("load_com") {
            Some((v, s)) => Some(vector3(&v, s)?),
            None => None,
        },
        tip_radius: match given.non_negative("tip_radius", 0.0, "the tip radius", " m")? {
            v if v <= MAX_TIP_RADIUS => v,
            v => {
                return Err(Stop::error(
                    span,
                    format!(
                        "the tip radius must be at most {} mm (the tool's length), not {} mm",
                        MAX_TIP_RADIUS * 1e3,
                        v * 1e3
                    ),
                ))
            }
        },
        friction: given.non_negative("friction", 1.0, "the friction scale", "")?,
    })
}

/// The controller of kind `kind` with the axis's defaults, before its
/// call's arguments: no set point, the stiffness not given.
fn initial_mode(kind: ModeKind, defaults: &AxisDefaults) -> Mode {
    let base_loop = |stiffness: f64, distance: bool| LoopParams {
        stiffness,
        c: 50.0,
        filter: Filter::Second,
        feedback: Feedback::ServoError,
        servo_omega: defaults.servo_omega,
        servo_zeta: defaults.servo_zeta,
        sensor_delay: if distance { 0.0 } else { defaults.sensor_delay },
        sensor_bandwidth: if distance {
            None
        } else {
            defaults.sensor_bandwidth
        },
        law: Law::Predictive,
    };
    match kind {
        ModeKind::Position => Mode::Position,
        ModeKind::Velocity => Mode::Velocity { v: 0.0 },
        ModeKind::Force => Mode::Force {
            f_des: 0.0,
            params: base_loop(f64::NAN, false),
        },
        ModeKind::Impedance => Mode::Impedance {
            k_rel: 0.0,
            f_des: 0.0,
            params: base_loop(f64::NAN, false),
        },
        ModeKind::Distance => Mode::Distance {
            d_des: 0.0,
            params: base_loop(-1.0, true),
        },
    }
}

/// A vector of three quantities, in SI units.
fn vector3(value: &Value, span: Span) -> Exec<[f64; 3]> {
    match value {
        Value::Vector(v) if v.len() == 3 => Ok([v[0].value, v[1].value, v[2].value]),
        other => Err(Stop::internal(
            span,
            format!("expected a vector of three, found a {}", other.kind()),
        )),
    }
}

/// The ranges of a world object's law and vibration that the checker
/// enforces on constants, again for computed values: a NaN or an infinite
/// force must never reach the simulation.
fn validate_shape(shape: &Shape) -> Result<(), String> {
    let law = match shape {
        Shape::Spring { law, .. } | Shape::Plane { law, .. } => law,
    };
    if !(1.0..=4.0).contains(&law.exponent) {
        return Err(format!(
            "the exponent must be from 1 to 4, not {}",
            law.exponent
        ));
    }
    if !(law.reference > 0.0 && law.reference.is_finite()) {
        return Err(format!(
            "the reference depth must be positive, not {}",
            law.reference
        ));
    }
    if let Shape::Plane { vibration, .. } = shape {
        let valid = |x: f64| x >= 0.0 && x.is_finite();
        if !valid(vibration.amplitude) || !valid(vibration.frequency) {
            return Err("the vibration and its frequency must be 0 or more".into());
        }
    }
    Ok(())
}

/// The stiffness law of a world object from its `exponent` and
/// `reference_depth` (default linear, 1 mm or 1 mrad).
fn contact_law(num: &dyn Fn(&str, f64) -> f64) -> ContactLaw {
    ContactLaw {
        exponent: num("exponent", 1.0),
        reference: num("reference_depth", DEFAULT_REFERENCE_DEPTH),
    }
}

fn num(value: &Value, span: Span) -> Exec<f64> {
    match value {
        Value::Num(q) => Ok(q.value),
        other => Err(Stop::internal(
            span,
            format!("expected a quantity, found a {}", other.kind()),
        )),
    }
}

fn word(value: &Value, span: Span) -> Exec<&str> {
    match value {
        Value::Word(w) => Ok(w),
        other => Err(Stop::internal(
            span,
            format!("expected a word, found a {}", other.kind()),
        )),
    }
}

/// Sets one parameter of a controller spec by its name in the language.
pub(super) fn set_param(
    spec: &mut ControllerSpec,
    name: &str,
    value: &Value,
    span: Span,
) -> Exec<()> {
    let bad = || Stop::error(span, format!("the controller has no parameter `{name}`"));
    match name {
        "a_max" => spec.a_max = Some(num(value, span)?),
        "v_max" => spec.v_max = Some(num(value, span)?),
        "max_correction" => spec.max_correction = Some(num(value, span)?),
        "max_force" => spec.max_force = Some(num(value, span)?),
        "setpoint" | "bias" | "k_rel" => {
            let v = num(value, span)?;
            match (&mut spec.mode, name) {
                (Mode::Velocity { v: target }, "setpoint") => *target = v,
                (Mode::Force { f_des, .. }, "setpoint") => *f_des = v,
                (Mode::Impedance { f_des, .. }, "setpoint" | "bias") => *f_des = v,
                (Mode::Impedance { k_rel, .. }, "k_rel") => *k_rel = v,
                (Mode::Distance { d_des, .. }, "setpoint") => *d_des = v,
                _ => return Err(bad()),
            }
        }
        _ => {
            let Some(params) = loop_params_mut(&mut spec.mode) else {
                return Err(bad());
            };
            set_loop_param(params, name, value, span)?;
        }
    }
    Ok(())
}

/// Sets one parameter of a force, impedance or distance loop by its name
/// in the language.
fn set_loop_param(params: &mut LoopParams, name: &str, value: &Value, span: Span) -> Exec<()> {
    match name {
        "stiffness" => params.stiffness = num(value, span)?,
        "c" => params.c = num(value, span)?,
        "servo_omega" => params.servo_omega = num(value, span)?,
        "servo_zeta" => params.servo_zeta = num(value, span)?,
        "sensor_delay" => params.sensor_delay = num(value, span)?,
        "sensor_bandwidth" => params.sensor_bandwidth = Some(num(value, span)?),
        "filter" => {
            params.filter = match word(value, span)? {
                "first" => Filter::First,
                "second" => Filter::Second,
                w => return Err(Stop::internal(span, format!("unknown filter `{w}`"))),
            }
        }
        "feedback" => {
            params.feedback = match word(value, span)? {
                "servo_error" => Feedback::ServoError,
                "model" => Feedback::Model,
                w => return Err(Stop::internal(span, format!("unknown feedback `{w}`"))),
            }
        }
        "law" => {
            let (kp, kd, pole) = law_gains(&params.law);
            params.law = match word(value, span)? {
                "predictive" => Law::Predictive,
                "p" => Law::P { kp },
                "pd" => Law::Pd { kp, kd },
                "lowpass" => Law::Lowpass { kp, pole },
                w => return Err(Stop::internal(span, format!("unknown law `{w}`"))),
            }
        }
        "kp" | "kd" | "pole" => {
            let v = num(value, span)?;
            let (mut kp, mut kd, mut pole) = law_gains(&params.law);
            match name {
                "kp" => kp = v,
                "kd" => kd = v,
                _ => pole = v,
            }
            params.law = match params.law {
                // gains have no effect on the predictive law
                Law::Predictive => Law::Predictive,
                Law::P { .. } => Law::P { kp },
                Law::Pd { .. } => Law::Pd { kp, kd },
                Law::Lowpass { .. } => Law::Lowpass { kp, pole },
            };
        }
        _ => {
            return Err(Stop::error(
                span,
                format!("the controller has no parameter `{name}`"),
            ))
        }
    }
    Ok(())
}

/// The value of parameter `name` of `spec` in SI units, for `T.AXIS.PARAM`
/// in an expression; `None` when the program gave it no value (a default
/// the controller computes) or the controller has no such parameter.
pub(super) fn get_param(spec: &ControllerSpec, name: &str) -> Option<f64> {
    let mut spec = *spec;
    match name {
        "a_max" => return spec.a_max,
        "v_max" => return spec.v_max,
        "max_correction" => return spec.max_correction,
        "max_force" => return spec.max_force,
        _ => {}
    }
    match (&spec.mode, name) {
        (Mode::Velocity { v }, "setpoint") => return Some(*v),
        (Mode::Force { f_des, .. }, "setpoint") => return Some(*f_des),
        (Mode::Impedance { f_des, .. }, "setpoint" | "bias") => return Some(*f_des),
        (Mode::Impedance { k_rel, .. }, "k_rel") => return Some(*k_rel),
        (Mode::Distance { d_des, .. }, "setpoint") => return Some(*d_des),
        _ => {}
    }
    let params = loop_params_mut(&mut spec.mode)?;
    let (kp, kd, pole) = law_gains(&params.law);
    let v = match name {
        "stiffness" => params.stiffness,
        "c" => params.c,
        "servo_omega" => params.servo_omega,
        "servo_zeta" => params.servo_zeta,
        "sensor_delay" => params.sensor_delay,
        "sensor_bandwidth" => params.sensor_bandwidth?,
        "kp" => kp,
        "kd" => kd,
        "pole" => pole,
        _ => return None,
    };
    v.is_finite().then_some(v)
}

fn law_gains(law: &Law) -> (f64, f64, f64) {
    match *law {
        Law::Predictive => (f64::NAN, 0.0, f64::NAN),
        Law::P { kp } => (kp, 0.0, 50.0),
        Law::Pd { kp, kd } => (kp, kd, 50.0),
        Law::Lowpass { kp, pole } => (kp, 0.0, pole),
    }
}

fn loop_params_mut(mode: &mut Mode) -> Option<&mut LoopParams> {
    match mode {
        Mode::Force { params, .. }
        | Mode::Impedance { params, .. }
        | Mode::Distance { params, .. } => Some(params),
        Mode::Position | Mode::Velocity { .. } => None,
    }
}
