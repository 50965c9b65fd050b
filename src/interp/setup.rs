//! What the declarations made (robot, sensors, world, tasks: see
//! [`super::declare`]) and its translation into the target's configuration,
//! the supervision's bounds and the core's axis defaults; the parameters a
//! program assigns while running.

use nalgebra::Vector3;

use super::value::{Frame, Value};
use super::{Exec, Interpreter, Stop};
use crate::check::builtins::{Param, ARM_ROT_A_MAX, ARM_ROT_V_MAX};
use crate::check::typed::{CtrlParam, SensorParam};
use crate::control::task::is_rotational;
use crate::control::{AxisDefaults, Contact, ControllerSpec, Law, LoopParams, Mode, TaskCore};
use crate::robot::load::ToolLoad;
use crate::runtime::lockstep::Compensation;
use crate::runtime::supervise::{Bounds, Supervisor};
use crate::spec::world::World;
use crate::spec::{DistanceSensorSpec, ForceSensorSpec, RobotConfig, Setup};
use crate::syntax::ast::Ident;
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
    /// Where each task, sensor and function the checker numbered is among
    /// those declared so far.
    pub slots: super::declare::Slots,
}

/// The force above which `zero` finds the tool in contact, by default (N).
pub(super) use crate::check::builtins::CONTACT_THRESHOLD;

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

impl Interpreter<'_> {
    /// `S.tool_mass = M`, `S.tool_com = (x, y, z)`, `S.contact_threshold =
    /// F`: the program's belief about its tool changes (it picked a part
    /// up); the compensation uses it from the next cycle on.
    pub(super) fn assign_sensor(
        &mut self,
        [sensor, param]: [&Ident; 2],
        (which, rule): (SensorParam, &Param),
        v: &Value,
        span: Span,
    ) -> Exec<()> {
        let is_force = self
            .sensor_value(sensor)?
            .is_some_and(|i| matches!(self.decls.sensors[i].1, SensorDecl::Force(_)));
        if !is_force {
            return Err(Stop::internal(
                sensor.span,
                format!("`{}` is no force-torque sensor", sensor.name),
            ));
        }
        let num = || super::declare::within(rule, quantity(v, span)?, span);
        match which {
            SensorParam::ToolMass => self.decls.tool_load.mass = num()?,
            // every component is finite (see `eval`)
            SensorParam::ToolCom => self.decls.tool_load.com = Vector3::from(vector3(v, span)?),
            SensorParam::ContactThreshold => self.decls.contact_threshold = Some(num()?),
        }
        if let Some(m) = &mut self.machine {
            m.compensation.load = self.decls.tool_load;
        }
        let text = format!("{}.{} = {v}", sensor.name, param.name);
        self.event(span, &text);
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
}

/// A vector of three quantities, in SI units.
pub(super) fn vector3(value: &Value, span: Span) -> Exec<[f64; 3]> {
    match value {
        Value::Vector(v) if v.len() == 3 => Ok([v[0].value, v[1].value, v[2].value]),
        other => Err(Stop::internal(
            span,
            format!("expected a vector of three, found a {}", other.kind()),
        )),
    }
}

/// A quantity assigned (the checker knows its kind).
pub(super) fn quantity(value: &Value, span: Span) -> Exec<crate::units::Quantity> {
    match value {
        Value::Num(q) => Ok(*q),
        other => Err(Stop::internal(
            span,
            format!("expected a quantity, found a {}", other.kind()),
        )),
    }
}

fn num(value: &Value, span: Span) -> Exec<f64> {
    Ok(quantity(value, span)?.value)
}

/// Sets one parameter of a controller spec.
pub(super) fn set_param(
    spec: &mut ControllerSpec,
    param: CtrlParam,
    value: &Value,
    span: Span,
) -> Exec<()> {
    let v = num(value, span)?;
    let bad = || no_param(param.name(), span);
    match (param, &mut spec.mode) {
        (CtrlParam::AMax, _) => spec.a_max = Some(v),
        (CtrlParam::VMax, _) => spec.v_max = Some(v),
        (CtrlParam::MaxCorrection, _) => spec.max_correction = Some(v),
        (CtrlParam::MaxForce, _) => spec.max_force = Some(v),
        (CtrlParam::SetPoint, Mode::Velocity { v: target }) => *target = v,
        (CtrlParam::SetPoint, Mode::Force { f_des, .. } | Mode::Impedance { f_des, .. }) => {
            *f_des = v
        }
        (CtrlParam::SetPoint, Mode::Distance { d_des, .. }) => *d_des = v,
        (CtrlParam::KRel, Mode::Impedance { k_rel, .. }) => *k_rel = v,
        (CtrlParam::KR, Mode::Impedance { k_rel, params, .. }) => {
            *k_rel = v / params.contact.k_s();
        }
        (_, mode) => {
            let params = loop_params_mut(mode).ok_or_else(bad)?;
            set_loop_param(params, param, v).ok_or_else(bad)?;
        }
    }
    Ok(())
}

/// Sets one parameter of a force, impedance or distance loop; `None` if
/// the loop has no such parameter.
fn set_loop_param(params: &mut LoopParams, param: CtrlParam, v: f64) -> Option<()> {
    match (param, &mut params.contact) {
        (CtrlParam::Stiffness, Contact::Stiffness(k)) => *k = v,
        (CtrlParam::C, _) => params.c = v,
        (CtrlParam::ServoOmega, _) => params.servo_omega = v,
        (CtrlParam::ServoZeta, _) => params.servo_zeta = v,
        (CtrlParam::SensorDelay, _) => params.sensor_delay = v,
        (CtrlParam::SensorBandwidth, _) => params.sensor_bandwidth = Some(v),
        (CtrlParam::Kp | CtrlParam::Kd | CtrlParam::Pole, _) => {
            // a gain the law does not have has no effect
            match (&mut params.law, param) {
                (Law::P { kp } | Law::Pd { kp, .. } | Law::Lowpass { kp, .. }, CtrlParam::Kp) => {
                    *kp = v
                }
                (Law::Pd { kd, .. }, CtrlParam::Kd) => *kd = v,
                (Law::Lowpass { pole, .. }, CtrlParam::Pole) => *pole = v,
                _ => {}
            }
        }
        _ => return None,
    }
    Some(())
}

fn no_param(name: &str, span: Span) -> Stop {
    Stop::error(span, format!("the controller has no parameter `{name}`"))
}

/// The value of parameter `param` of `spec` in SI units, for `T.AXIS.PARAM`
/// in an expression; `None` when the program gave it no value (a default
/// the controller computes) or the controller has no such parameter.
pub(super) fn get_param(spec: &ControllerSpec, param: CtrlParam) -> Option<f64> {
    let mut spec = *spec;
    match (param, &spec.mode) {
        (CtrlParam::AMax, _) => return spec.a_max,
        (CtrlParam::VMax, _) => return spec.v_max,
        (CtrlParam::MaxCorrection, _) => return spec.max_correction,
        (CtrlParam::MaxForce, _) => return spec.max_force,
        (CtrlParam::SetPoint, Mode::Position) => return None,
        (CtrlParam::SetPoint, mode) => return Some(mode.setpoint()),
        (CtrlParam::KRel, Mode::Impedance { k_rel, .. }) => return Some(*k_rel),
        (CtrlParam::KR, Mode::Impedance { k_rel, params, .. }) => {
            return Some(k_rel * params.contact.k_s())
        }
        _ => {}
    }
    let params = loop_params_mut(&mut spec.mode)?;
    let [kp, kd, pole] = law_gains(&params.law);
    match param {
        CtrlParam::Stiffness => params.contact.stiffness(),
        CtrlParam::C => Some(params.c),
        CtrlParam::ServoOmega => Some(params.servo_omega),
        CtrlParam::ServoZeta => Some(params.servo_zeta),
        CtrlParam::SensorDelay => Some(params.sensor_delay),
        CtrlParam::SensorBandwidth => params.sensor_bandwidth,
        CtrlParam::Kp => kp,
        CtrlParam::Kd => kd,
        CtrlParam::Pole => pole,
        _ => None,
    }
}

/// The gains kp, kd and pole of a law as `T.AXIS.PARAM` reads them: the
/// predictive law has no kp and no pole; kd is 0 and the pole 50/s where
/// the law has none of its own.
fn law_gains(law: &Law) -> [Option<f64>; 3] {
    match *law {
        Law::Predictive => [None, Some(0.0), None],
        Law::P { kp } => [Some(kp), Some(0.0), Some(50.0)],
        Law::Pd { kp, kd } => [Some(kp), Some(kd), Some(50.0)],
        Law::Lowpass { kp, pole } => [Some(kp), Some(0.0), Some(pole)],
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
