//! The declarations of a checked program, typed: what the checker hands the
//! interpreter besides the statements. Each robot, sensor, world and task
//! declaration, and each controller a task or a `switch` names, is resolved
//! once here: its constructor is a variant, each parameter a field, every
//! word of a choice an enum, every parameter not given its default from the
//! one table of [`builtins`]. A value is kept as the expression the program
//! wrote (it may be computed while running); the interpreter evaluates it
//! and looks nothing up by name.
//!
//! [`Decls`] holds them by the span of their statement (a controller by the
//! span of its expression), the identity of a statement in the sources.

use std::collections::BTreeMap;

use super::builtins::{self, Fallback, Param, Signature};
use super::decls::Given;
use crate::control::{Feedback, Filter};
use crate::spec::RobotKind;
use crate::syntax::ast::Expr;
use crate::syntax::span::Span;
use crate::units::Quantity;

/// A declaration's argument: the expression the program wrote and the
/// parameter of the table it is given for, whose range a computed value is
/// held to when it runs (the checker holds a constant to it).
#[derive(Clone, PartialEq, Debug)]
pub struct Arg {
    /// The value as written.
    pub expr: Expr,
    /// Its parameter.
    pub param: &'static Param,
}

/// A quantity parameter that has a default.
#[derive(Clone, PartialEq, Debug)]
pub enum Num {
    /// As the program gives it: evaluated when the declaration runs.
    Given(Arg),
    /// Not given: the table's default, in SI units.
    Default(f64),
}

/// `robot = ...`.
#[derive(Clone, PartialEq, Debug)]
pub struct RobotDecl {
    /// The robot and its own parameters.
    pub model: RobotParams,
    /// The control cycle.
    pub cycle: Arg,
    /// The seed of the random generator, if given.
    pub seed: Option<Arg>,
    /// The longest wait on a condition.
    pub max_wait: Num,
    /// The bound on the tool's following error, if given.
    pub following_error: Option<Arg>,
    /// The bound on a joint's following error, if given.
    pub joint_following_error: Option<Arg>,
    /// The constructor's call.
    pub span: Span,
}

/// The parameters of one kind of robot.
#[derive(Clone, PartialEq, Debug)]
pub enum RobotParams {
    /// `decoupled(...)`.
    Decoupled {
        /// omega_r.
        omega: Arg,
        /// zeta_r.
        zeta: Arg,
        /// The velocity limit.
        v_max: Num,
        /// The acceleration limit.
        a_max: Num,
    },
    /// `manutec_r2(...)`.
    ManutecR2 {
        /// The simulated load's mass.
        load: Num,
        /// Its centre of mass, if given.
        load_com: Option<Arg>,
        /// The sphere tip's radius.
        tip_radius: Num,
        /// The scale of the joints' friction.
        friction: Num,
        /// The lowest height of the tool tip.
        floor: Num,
    },
}

impl RobotParams {
    /// Which robot.
    pub fn kind(&self) -> RobotKind {
        match self {
            RobotParams::Decoupled { .. } => RobotKind::Decoupled,
            RobotParams::ManutecR2 { .. } => RobotKind::ManutecR2,
        }
    }
}

/// `sensor NAME = ...`.
#[derive(Clone, PartialEq, Debug)]
pub enum SensorDecl {
    /// `force_torque(...)`.
    Force(ForceSensorDecl),
    /// `distance(...)`.
    Distance(DistanceSensorDecl),
}

/// `force_torque(...)`.
#[derive(Clone, PartialEq, Debug)]
pub struct ForceSensorDecl {
    /// Sample period.
    pub period: Arg,
    /// Dead time.
    pub delay: Num,
    /// Bandwidth a_s.
    pub bandwidth: Arg,
    /// Noise standard deviation.
    pub noise: Num,
    /// Range of the forces.
    pub range: Num,
    /// Range of the torques, if given (else a tenth of a metre of lever).
    pub torque_range: Option<Arg>,
    /// Force bias, torque bias, force drift and torque drift, if given:
    /// vectors of three.
    pub bias: [Option<Arg>; 4],
    /// The declared tool load's mass.
    pub tool_mass: Num,
    /// Its centre of mass, if given.
    pub tool_com: Option<Arg>,
    /// The contact threshold of `zero`.
    pub contact_threshold: Num,
    /// The timeout, if given.
    pub timeout: Option<Arg>,
    /// The constructor's call.
    pub span: Span,
}

/// `distance(...)`.
#[derive(Clone, PartialEq, Debug)]
pub struct DistanceSensorDecl {
    /// Sample period.
    pub period: Arg,
    /// Dead time.
    pub delay: Num,
    /// Range.
    pub range: Num,
    /// Noise standard deviation.
    pub noise: Num,
    /// Its index among the distance sensors, in declaration order.
    pub index: usize,
    /// The constructor's call.
    pub span: Span,
}

/// One object of `world { }`.
#[derive(Clone, PartialEq, Debug)]
pub struct WorldObjectDecl {
    /// Its name, if it has one.
    pub name: Option<String>,
    /// What it is.
    pub shape: ShapeDecl,
    /// The constructor's call.
    pub span: Span,
}

/// The kinds of world objects.
#[derive(Clone, PartialEq, Debug)]
pub enum ShapeDecl {
    /// `spring(...)`.
    Spring {
        /// The axis it acts along (index into `AXES`).
        axis: usize,
        /// Where contact begins.
        at: Arg,
        /// Its stiffness.
        stiffness: Arg,
        /// The stiffness law's exponent and reference depth.
        law: [Num; 2],
    },
    /// `plane(...)`.
    Plane {
        /// A point of the surface.
        point: Arg,
        /// The outward normal.
        normal: Arg,
        /// Its stiffness.
        stiffness: Arg,
        /// Friction coefficient.
        friction: Num,
        /// The stiffness law's exponent and reference depth.
        law: [Num; 2],
        /// The vibration's amplitude and frequency.
        vibration: [Num; 2],
    },
}

/// `task NAME in FRAME { ... }`.
#[derive(Clone, PartialEq, Debug)]
pub struct TaskDecl {
    /// The task's name, for messages.
    pub name: String,
    /// The frame expression.
    pub frame: Expr,
    /// Each declared axis (index into `AXES`) with its controller, in the
    /// order written (the order they are evaluated in); the others are
    /// under position control.
    pub axes: Vec<(usize, ControllerDecl)>,
}

/// A controller of one axis.
#[derive(Clone, PartialEq, Debug)]
pub struct ControllerDecl {
    /// The controller and its own parameters.
    pub mode: ModeDecl,
    /// Corrective acceleration limit, if given.
    pub a_max: Option<Expr>,
    /// Corrective velocity limit, if given.
    pub v_max: Option<Expr>,
    /// Largest correction, if given.
    pub max_correction: Option<Expr>,
    /// Largest force, if given.
    pub max_force: Option<Expr>,
    /// The controller's expression.
    pub span: Span,
}

/// The kinds of controllers with the parameters of each.
#[derive(Clone, PartialEq, Debug)]
pub enum ModeDecl {
    /// `position`.
    Position,
    /// `velocity(v)`.
    Velocity {
        /// The velocity.
        v: Expr,
    },
    /// `force(f, stiffness: ...)`.
    Force {
        /// The force set point.
        f: Expr,
        /// The assumed contact stiffness.
        stiffness: Expr,
        /// The loop.
        params: LoopDecl,
    },
    /// `impedance(k_rel or k_r, stiffness: ..., bias: ...)`.
    Impedance {
        /// The robot's stiffness, relative or absolute.
        k: Stiffness,
        /// The assumed contact stiffness.
        stiffness: Expr,
        /// The bias force.
        bias: Num,
        /// The loop.
        params: LoopDecl,
    },
    /// `distance(d, sensor: ...)`.
    Distance {
        /// The distance set point.
        d: Expr,
        /// The distance sensor it reads.
        sensor: Expr,
        /// The loop.
        params: LoopDecl,
    },
}

/// An impedance controller's robot stiffness.
#[derive(Clone, PartialEq, Debug)]
pub enum Stiffness {
    /// `k_rel`: k_r' itself.
    Relative(Expr),
    /// `k_r`: k_r' = k_r / k_s.
    Absolute(Expr),
}

/// The loop of a force, impedance or distance controller.
#[derive(Clone, PartialEq, Debug)]
pub struct LoopDecl {
    /// Double pole c.
    pub c: Num,
    /// First- or second-order filter.
    pub filter: Filter,
    /// Eq. 20 or eq. 19.
    pub feedback: Feedback,
    /// The predictor's position-loop model, if given (else the robot's).
    pub servo_omega: Option<Expr>,
    /// See [`LoopDecl::servo_omega`].
    pub servo_zeta: Option<Expr>,
    /// The predictor's sensor dead time, if given (else the sensor's).
    pub sensor_delay: Option<Expr>,
    /// The predictor's sensor bandwidth, if given (else the sensor's).
    pub sensor_bandwidth: Option<Expr>,
    /// The control law with its gains.
    pub law: LawDecl,
}

/// A control law with its gains.
#[derive(Clone, PartialEq, Debug)]
pub enum LawDecl {
    /// The paper's predictive controller.
    Predictive,
    /// Proportional.
    P {
        /// k_p.
        kp: Expr,
    },
    /// Proportional plus derivative.
    Pd {
        /// k_p.
        kp: Expr,
        /// k_D.
        kd: Expr,
    },
    /// Proportional behind a low-pass.
    Lowpass {
        /// k_p.
        kp: Expr,
        /// The pole.
        pole: Expr,
    },
}

/// A place a program assigns to (or, for a controller's parameter, reads),
/// resolved.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Place {
    /// `NAME = V`: a variable.
    Var,
    /// `S.PARAM = V`: a parameter of a force-torque sensor, with its
    /// parameter of the table (whose range the value is held to).
    Sensor(SensorParam, &'static Param),
    /// `world.OBJECT.PARAM = V`: a parameter of a world object, with its
    /// parameter of the table.
    World(ShapeParam, &'static Param),
    /// `T.AXIS.PARAM`: a parameter of an axis's controller.
    Axis {
        /// The axis (index into `AXES`).
        axis: usize,
        /// The parameter.
        param: CtrlParam,
    },
}

/// The parameters of a force-torque sensor a program may change.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum SensorParam {
    /// `tool_mass`.
    ToolMass,
    /// `tool_com`.
    ToolCom,
    /// `contact_threshold`.
    ContactThreshold,
}

/// The parameters of a world object a program may change.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum ShapeParam {
    /// A spring's `at`.
    At,
    /// `stiffness`.
    Stiffness,
    /// A plane's `friction`.
    Friction,
    /// The stiffness law's `exponent`.
    Exponent,
    /// The stiffness law's `reference_depth`.
    ReferenceDepth,
    /// A plane's `vibration` amplitude.
    Vibration,
    /// A plane's vibration `frequency`.
    Frequency,
    /// A plane's `point`.
    Point,
    /// A plane's `normal`.
    Normal,
}

/// The parameters of a controller a program may change and read (the
/// choices `filter`, `feedback`, `law` and the distance `sensor` are
/// fixed by the declaration).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum CtrlParam {
    /// `setpoint`, or the set point by its own name (`v`, `f`, `d`,
    /// `bias`).
    SetPoint,
    /// `k_rel`.
    KRel,
    /// `k_r`: k_rel times the stiffness.
    KR,
    /// `stiffness`.
    Stiffness,
    /// `c`.
    C,
    /// `a_max`.
    AMax,
    /// `v_max`.
    VMax,
    /// `max_correction`.
    MaxCorrection,
    /// `max_force`.
    MaxForce,
    /// `servo_omega`.
    ServoOmega,
    /// `servo_zeta`.
    ServoZeta,
    /// `sensor_delay`.
    SensorDelay,
    /// `sensor_bandwidth`.
    SensorBandwidth,
    /// `kp`.
    Kp,
    /// `kd`.
    Kd,
    /// `pole`.
    Pole,
}

impl CtrlParam {
    const NAMES: [(CtrlParam, &'static str); 16] = [
        (CtrlParam::SetPoint, "setpoint"),
        (CtrlParam::KRel, "k_rel"),
        (CtrlParam::KR, "k_r"),
        (CtrlParam::Stiffness, "stiffness"),
        (CtrlParam::C, "c"),
        (CtrlParam::AMax, "a_max"),
        (CtrlParam::VMax, "v_max"),
        (CtrlParam::MaxCorrection, "max_correction"),
        (CtrlParam::MaxForce, "max_force"),
        (CtrlParam::ServoOmega, "servo_omega"),
        (CtrlParam::ServoZeta, "servo_zeta"),
        (CtrlParam::SensorDelay, "sensor_delay"),
        (CtrlParam::SensorBandwidth, "sensor_bandwidth"),
        (CtrlParam::Kp, "kp"),
        (CtrlParam::Kd, "kd"),
        (CtrlParam::Pole, "pole"),
    ];

    /// The parameter a name in the language stands for.
    pub fn from_name(name: &str) -> Option<CtrlParam> {
        match name {
            "v" | "f" | "d" | "bias" => Some(CtrlParam::SetPoint),
            _ => Self::NAMES
                .iter()
                .find(|(_, n)| *n == name)
                .map(|(p, _)| *p),
        }
    }

    /// Its name in the language, as the controller tables have it
    /// (`setpoint` for the set point, whatever the controller calls it).
    pub fn name(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(p, _)| *p == self)
            .map_or("setpoint", |(_, n)| n)
    }
}

/// The place `target` names, if its names are those of one.
pub fn place(target: &[crate::syntax::ast::Ident]) -> Option<Place> {
    Some(match target {
        [_] => Place::Var,
        [_, param] => {
            let sensor = builtins::find(builtins::sensors(), "force_torque")?;
            let which = match param.name.as_str() {
                "tool_mass" => SensorParam::ToolMass,
                "tool_com" => SensorParam::ToolCom,
                "contact_threshold" => SensorParam::ContactThreshold,
                _ => return None,
            };
            Place::Sensor(which, sensor.param(&param.name)?)
        }
        [world, _, param] if world.name == "world" => {
            // the parameters of a name mean the same for every object
            let rule = builtins::world_objects()
                .iter()
                .find_map(|o| o.param(&param.name))?;
            Place::World(world_param(&param.name)?, rule)
        }
        [_, axis, param] => Place::Axis {
            axis: builtins::axis_index(&axis.name)?,
            param: CtrlParam::from_name(&param.name)?,
        },
        _ => return None,
    })
}

/// A world object's parameter by its name.
fn world_param(name: &str) -> Option<ShapeParam> {
    Some(match name {
        "at" => ShapeParam::At,
        "stiffness" => ShapeParam::Stiffness,
        "friction" => ShapeParam::Friction,
        "exponent" => ShapeParam::Exponent,
        "reference_depth" => ShapeParam::ReferenceDepth,
        "vibration" => ShapeParam::Vibration,
        "frequency" => ShapeParam::Frequency,
        "point" => ShapeParam::Point,
        "normal" => ShapeParam::Normal,
        _ => return None,
    })
}

/// How a move's `speed` or `accel` is given, as the checker found its unit.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum LimitUnit {
    /// A plain number: a fraction of the maxima.
    Fraction,
    /// A speed or an acceleration.
    Absolute,
    /// Either, as the value's unit says when it runs (a function's
    /// parameter, called with both or checked without a kind).
    ByValue,
}

impl LimitUnit {
    /// The unit of a limit of kind `ty`.
    pub fn of(ty: &super::Ty) -> LimitUnit {
        match ty {
            super::Ty::Quantity(d) if d.is_none() => LimitUnit::Fraction,
            super::Ty::Quantity(_) => LimitUnit::Absolute,
            _ => LimitUnit::ByValue,
        }
    }

    /// One unit for a statement checked more than once (in a function).
    fn merge(self, other: LimitUnit) -> LimitUnit {
        if self == other {
            self
        } else {
            LimitUnit::ByValue
        }
    }
}

/// A move's `speed` and `accel`, typed (its target and `until` are the
/// statement's expressions).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct MoveDecl {
    /// The unit of `speed`, if given.
    pub speed: Option<LimitUnit>,
    /// The unit of `accel`, if given.
    pub accel: Option<LimitUnit>,
}

impl MoveDecl {
    /// The move as checked once more (a function's body, for other kinds).
    pub fn merge(self, other: MoveDecl) -> MoveDecl {
        let one = |a: Option<LimitUnit>, b: Option<LimitUnit>| match (a, b) {
            (Some(a), Some(b)) => Some(a.merge(b)),
            (a, b) => a.or(b),
        };
        MoveDecl {
            speed: one(self.speed, other.speed),
            accel: one(self.accel, other.accel),
        }
    }
}

/// What a name stands for when it is a declaration's: the task, sensor or
/// function the checker numbered so (index into the checker's tables, in
/// the order of their declarations as checked).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Slot {
    /// A task.
    Task(usize),
    /// A sensor.
    Sensor(usize),
    /// A function.
    Function(usize),
}

/// Where a variable lives (a `let`, a `frame`, a `for` variable, a
/// function's parameter), as the checker resolved its every declaration
/// and use: the interpreter keeps its value there and finds it by no name.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Var {
    /// A global of the program (or of a REPL session): index into the
    /// checker's global declarations, in the order they were checked (a
    /// module's where its `use` is), across a session's inputs.
    Global(usize),
    /// A local of the running function, or of the top level's blocks: the
    /// number of the frame's variables declared before it in the scopes
    /// that enclose it (a function's parameters first, from 0). A block's
    /// variables end with it, so the next block numbers its own from the
    /// same place, and a loop's `let` is declared again at each pass.
    Local(usize),
}

/// A built-in function, as the checker resolved a call's name.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Builtin {
    /// `print(...)`.
    Print,
    /// `assert(COND [, MESSAGE])`.
    Assert,
    /// A function of quantities.
    Math(MathFn),
    /// A function making a frame or a joint vector.
    Geometry(GeometryFn),
}

/// The built-in functions of quantities.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum MathFn {
    /// `abs(x)`.
    Abs,
    /// `sqrt(x)`.
    Sqrt,
    /// `min(a, b)`.
    Min,
    /// `max(a, b)`.
    Max,
    /// `clamp(x, lo, hi)`.
    Clamp,
    /// `sin(a)`.
    Sin,
    /// `cos(a)`.
    Cos,
    /// `tan(a)`.
    Tan,
    /// `atan2(y, x)`.
    Atan2,
    /// `floor(x)`.
    Floor,
    /// `round(x)`.
    Round,
}

/// The built-in functions of frames and joints.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum GeometryFn {
    /// `trans(x, y, z)`.
    Trans,
    /// `rot_x(a)`.
    RotX,
    /// `rot_y(a)`.
    RotY,
    /// `rot_z(a)`.
    RotZ,
    /// `rpy(roll, pitch, yaw)`.
    Rpy,
    /// `joints(q1, ..., q6)`.
    Joints,
}

impl Builtin {
    /// The built-in function of a name of [`builtins::FUNCTIONS`].
    pub fn from_name(name: &str) -> Option<Builtin> {
        use GeometryFn as G;
        use MathFn as M;
        Some(match name {
            "print" => Builtin::Print,
            "assert" => Builtin::Assert,
            "abs" => Builtin::Math(M::Abs),
            "sqrt" => Builtin::Math(M::Sqrt),
            "min" => Builtin::Math(M::Min),
            "max" => Builtin::Math(M::Max),
            "clamp" => Builtin::Math(M::Clamp),
            "sin" => Builtin::Math(M::Sin),
            "cos" => Builtin::Math(M::Cos),
            "tan" => Builtin::Math(M::Tan),
            "atan2" => Builtin::Math(M::Atan2),
            "floor" => Builtin::Math(M::Floor),
            "round" => Builtin::Math(M::Round),
            "trans" => Builtin::Geometry(G::Trans),
            "rot_x" => Builtin::Geometry(G::RotX),
            "rot_y" => Builtin::Geometry(G::RotY),
            "rot_z" => Builtin::Geometry(G::RotZ),
            "rpy" => Builtin::Geometry(G::Rpy),
            "joints" => Builtin::Geometry(G::Joints),
            _ => return None,
        })
    }
}

/// A reading of the robot's: `force.AXIS` or `pos.AXIS`, the axis an index
/// into `AXES`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Reading {
    /// `force.x` ... `force.rz`: the measured wrench in the task frame.
    Force(usize),
    /// `pos.x` ... `pos.rz`: the actual pose in the task frame.
    Pos(usize),
}

/// A built-in name that stands for a value.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum BuiltinValue {
    /// `base`: the robot's base frame.
    Base,
    /// `tool`: the tool frame.
    Tool,
    /// `time`: the time since the robot first moved.
    Time,
    /// `until_fired`: true when the last motion was ended by its `until`.
    UntilFired,
}

impl BuiltinValue {
    /// The value a name of [`builtins::builtin_values`] stands for, if it
    /// is one value (not a reading of six axes, not `world`).
    pub fn from_name(name: &str) -> Option<BuiltinValue> {
        Some(match name {
            "base" => BuiltinValue::Base,
            "tool" => BuiltinValue::Tool,
            "time" => BuiltinValue::Time,
            "until_fired" => BuiltinValue::UntilFired,
            _ => return None,
        })
    }
}

/// A declaration statement, typed.
#[derive(Clone, PartialEq, Debug)]
pub enum Decl {
    /// `robot = ...`.
    Robot(RobotDecl),
    /// `sensor NAME = ...`.
    Sensor(SensorDecl),
    /// `world { ... }`.
    World(Vec<WorldObjectDecl>),
    /// `task NAME in FRAME { ... }`.
    Task(TaskDecl),
}

/// The typed declarations of a checked program.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Decls {
    /// Every declaration statement, by its span.
    pub decls: BTreeMap<Span, Decl>,
    /// Every controller of a task or a `switch`, by its expression's span.
    pub controllers: BTreeMap<Span, ControllerDecl>,
    /// Every place assigned, by its statement's span, and every
    /// controller parameter read, by its expression's span.
    pub places: BTreeMap<Span, Place>,
    /// The axis of every `switch`, by its statement's span.
    pub switches: BTreeMap<Span, usize>,
    /// Every move, by its statement's span.
    pub moves: BTreeMap<Span, MoveDecl>,
    /// Every name that stands for a declared task, sensor or function, and
    /// the name of each such declaration, by the name's span.
    pub names: BTreeMap<Span, Slot>,
    /// Every variable declared and every name that stands for one (read,
    /// assigned, called, or named as a task or sensor), by the name's span.
    pub vars: BTreeMap<Span, Var>,
    /// Every call of a built-in function, by the function name's span.
    pub builtins: BTreeMap<Span, Builtin>,
    /// Every reading, by its expression's span.
    pub readings: BTreeMap<Span, Reading>,
    /// Every built-in name that stands for a value, by its span.
    pub values: BTreeMap<Span, BuiltinValue>,
    /// Every number written with a unit, in SI units, by its expression's
    /// span.
    pub literals: BTreeMap<Span, Quantity>,
}

impl Decls {
    /// Adds the declarations of another input (a REPL's).
    pub fn extend(&mut self, mut more: Decls) {
        // `append` merges two sorted maps in one pass (a key of both takes
        // `more`'s value, as `extend` would)
        self.decls.append(&mut more.decls);
        self.controllers.append(&mut more.controllers);
        self.places.append(&mut more.places);
        self.switches.append(&mut more.switches);
        // a function's move checked again in a later input, for other
        // kinds: its units as all its checks found them
        for (span, m) in more.moves {
            let merged = match self.moves.get(&span) {
                Some(before) => before.merge(m),
                None => m,
            };
            self.moves.insert(span, merged);
        }
        self.names.append(&mut more.names);
        self.vars.append(&mut more.vars);
        self.builtins.append(&mut more.builtins);
        self.readings.append(&mut more.readings);
        self.values.append(&mut more.values);
        self.literals.append(&mut more.literals);
    }
}

/// What the checker resolves by the span of a name or an expression while
/// it walks an input, in the order it found it (a function's body once for
/// each of its checks): made [`Decls`]' maps when the input is done, so
/// that the walk only appends.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Resolved {
    /// See [`Decls::vars`].
    pub vars: Vec<(Span, Var)>,
    /// See [`Decls::builtins`].
    pub builtins: Vec<(Span, Builtin)>,
    /// See [`Decls::readings`].
    pub readings: Vec<(Span, Reading)>,
    /// See [`Decls::values`].
    pub values: Vec<(Span, BuiltinValue)>,
    /// See [`Decls::literals`].
    pub literals: Vec<(Span, Quantity)>,
}

impl Resolved {
    /// Adds what was resolved to `decls` (one entry for each span: the
    /// checks of one span resolve it alike).
    pub fn into_decls(self, decls: &mut Decls) {
        merge(&mut decls.vars, self.vars);
        merge(&mut decls.builtins, self.builtins);
        merge(&mut decls.readings, self.readings);
        merge(&mut decls.values, self.values);
        merge(&mut decls.literals, self.literals);
    }
}

/// Adds `found` to `map`: sorted once and built whole (a span found again
/// keeps its last entry).
fn merge<V>(map: &mut BTreeMap<Span, V>, found: Vec<(Span, V)>) {
    let mut more: BTreeMap<Span, V> = found.into_iter().collect();
    map.append(&mut more);
}

/// A call's checked arguments, read by the parameter names of its
/// signature; the defaults are the signature's.
struct Args<'a> {
    sig: &'static Signature,
    given: &'a [Given],
}

impl Args<'_> {
    /// The argument given for `name`.
    fn arg(&self, name: &str) -> Option<Arg> {
        self.given
            .iter()
            .find(|g| g.param.name == name)
            .map(|g| Arg {
                expr: g.expr.clone(),
                param: g.param,
            })
    }

    /// The expression given for `name`.
    fn expr(&self, name: &str) -> Option<Expr> {
        self.arg(name).map(|a| a.expr)
    }

    /// The quantity `name`, given or by default; `None` when neither (the
    /// checker has reported it missing).
    fn num(&self, name: &str) -> Option<Num> {
        if let Some(a) = self.arg(name) {
            return Some(Num::Given(a));
        }
        match self.sig.param(name)?.default {
            Fallback::Num(x) => Some(Num::Default(x)),
            Fallback::None | Fallback::Word(_) => None,
        }
    }

    /// The word of the choice `name`, given or by default.
    fn word(&self, name: &str) -> Option<&str> {
        if let Some(g) = self.given.iter().find(|g| g.param.name == name) {
            return g.word.as_deref();
        }
        match self.sig.param(name)?.default {
            Fallback::Word(w) => Some(w),
            Fallback::None | Fallback::Num(_) => None,
        }
    }
}

/// `robot = NAME(...)` from its checked arguments.
pub fn robot(sig: &'static Signature, given: &[Given], span: Span) -> Option<RobotDecl> {
    let a = Args { sig, given };
    let model = match RobotKind::from_name(sig.name)? {
        RobotKind::Decoupled => RobotParams::Decoupled {
            omega: a.arg("omega")?,
            zeta: a.arg("zeta")?,
            v_max: a.num("v_max")?,
            a_max: a.num("a_max")?,
        },
        RobotKind::ManutecR2 => RobotParams::ManutecR2 {
            load: a.num("load")?,
            load_com: a.arg("load_com"),
            tip_radius: a.num("tip_radius")?,
            friction: a.num("friction")?,
            floor: a.num("floor")?,
        },
    };
    Some(RobotDecl {
        model,
        cycle: a.arg("cycle")?,
        seed: a.arg("seed"),
        max_wait: a.num("max_wait")?,
        following_error: a.arg("following_error"),
        joint_following_error: a.arg("joint_following_error"),
        span,
    })
}

/// `sensor NAME = force_torque(...)` or `distance(...)` from its checked
/// arguments (`span`: the call); a distance sensor is the
/// `distance_index`th.
pub fn sensor(
    sig: &'static Signature,
    given: &[Given],
    distance_index: usize,
    span: Span,
) -> Option<SensorDecl> {
    let a = Args { sig, given };
    Some(match sig.name {
        "force_torque" => SensorDecl::Force(ForceSensorDecl {
            period: a.arg("period")?,
            delay: a.num("delay")?,
            bandwidth: a.arg("bandwidth")?,
            noise: a.num("noise")?,
            range: a.num("range")?,
            torque_range: a.arg("torque_range"),
            bias: ["bias", "torque_bias", "drift", "torque_drift"].map(|n| a.arg(n)),
            tool_mass: a.num("tool_mass")?,
            tool_com: a.arg("tool_com"),
            contact_threshold: a.num("contact_threshold")?,
            timeout: a.arg("timeout"),
            span,
        }),
        "distance" => SensorDecl::Distance(DistanceSensorDecl {
            period: a.arg("period")?,
            delay: a.num("delay")?,
            range: a.num("range")?,
            noise: a.num("noise")?,
            index: distance_index,
            span,
        }),
        _ => return None,
    })
}

/// One object of `world { }` from its checked arguments.
pub fn world_object(
    sig: &'static Signature,
    given: &[Given],
    name: Option<String>,
    span: Span,
) -> Option<WorldObjectDecl> {
    let a = Args { sig, given };
    let law = [a.num("exponent")?, a.num("reference_depth")?];
    let shape = match sig.name {
        "spring" => ShapeDecl::Spring {
            axis: builtins::axis_index(a.word("axis")?)?,
            at: a.arg("at")?,
            stiffness: a.arg("stiffness")?,
            law,
        },
        "plane" => ShapeDecl::Plane {
            point: a.arg("point")?,
            normal: a.arg("normal")?,
            stiffness: a.arg("stiffness")?,
            friction: a.num("friction")?,
            law,
            vibration: [a.num("vibration")?, a.num("frequency")?],
        },
        _ => return None,
    };
    Some(WorldObjectDecl { name, shape, span })
}

/// A controller from its checked arguments; `span` is its expression.
pub fn controller(sig: &'static Signature, given: &[Given], span: Span) -> Option<ControllerDecl> {
    let a = Args { sig, given };
    let mode = match sig.name {
        "position" => ModeDecl::Position,
        "velocity" => ModeDecl::Velocity { v: a.expr("v")? },
        "force" => ModeDecl::Force {
            f: a.expr("f")?,
            stiffness: a.expr("stiffness")?,
            params: loop_decl(&a)?,
        },
        "impedance" => ModeDecl::Impedance {
            k: match (a.expr("k_rel"), a.expr("k_r")) {
                (Some(k), None) => Stiffness::Relative(k),
                (None, Some(k)) => Stiffness::Absolute(k),
                _ => return None,
            },
            stiffness: a.expr("stiffness")?,
            bias: a.num("bias")?,
            params: loop_decl(&a)?,
        },
        "distance" => ModeDecl::Distance {
            d: a.expr("d")?,
            sensor: a.expr("sensor")?,
            params: loop_decl(&a)?,
        },
        _ => return None,
    };
    Some(ControllerDecl {
        mode,
        a_max: a.expr("a_max"),
        v_max: a.expr("v_max"),
        max_correction: a.expr("max_correction"),
        max_force: a.expr("max_force"),
        span,
    })
}

/// The loop parameters of a force, impedance or distance controller.
fn loop_decl(a: &Args) -> Option<LoopDecl> {
    Some(LoopDecl {
        c: a.num("c")?,
        filter: match a.word("filter")? {
            "first" => Filter::First,
            "second" => Filter::Second,
            _ => return None,
        },
        feedback: match a.word("feedback")? {
            "servo_error" => Feedback::ServoError,
            "model" => Feedback::Model,
            _ => return None,
        },
        servo_omega: a.expr("servo_omega"),
        servo_zeta: a.expr("servo_zeta"),
        sensor_delay: a.expr("sensor_delay"),
        sensor_bandwidth: a.expr("sensor_bandwidth"),
        law: match a.word("law")? {
            "predictive" => LawDecl::Predictive,
            "p" => LawDecl::P { kp: a.expr("kp")? },
            "pd" => LawDecl::Pd {
                kp: a.expr("kp")?,
                kd: a.expr("kd")?,
            },
            "lowpass" => LawDecl::Lowpass {
                kp: a.expr("kp")?,
                pole: a.expr("pole")?,
            },
            _ => return None,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::{check_source, Options, Session};

    const PROGRAM: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
sensor ft = force_torque(period: 2 ms, delay: 0 ms, bandwidth: 200/s)
sensor near = distance(period: 2 ms)
sensor far = distance(period: 2 ms, range: 50 mm)
world { table = spring(axis: z, at: 0 mm, stiffness: 1000 N/m) }
task press in base {
    z: force(2 N, stiffness: 1000 N/m, law: pd, kp: 0.01 m/(N*s), kd: 0 m/N)
    x: distance(5 mm, sensor: far)
}
";

    fn decls() -> Vec<Decl> {
        let checked = check_source("<t>", PROGRAM, &Options::default()).expect("checks");
        checked.decls.decls.into_values().collect()
    }

    #[test]
    fn variables_resolve_to_globals_and_the_locals_of_their_frame() {
        const TEXT: &str = "let a = 1
fn f(x) {
    let y = x
    return y + a
}
if true {
    let b = 2
    let c = b
}
if true { let d = a }
for i in 0..2 { let e = i }
";
        let checked = check_source("<t>", TEXT, &Options::default()).expect("checks");
        let found: Vec<(&str, Var)> = checked
            .decls
            .vars
            .iter()
            .map(|(s, v)| (&TEXT[s.start as usize..s.end as usize], *v))
            .collect();
        let (g, l) = (Var::Global, Var::Local);
        // `f` is global 1; a function's locals count from its parameters,
        // a block's from the variables of the blocks around it
        let expected = [
            ("a", g(0)),
            ("x", l(0)),
            ("y", l(1)),
            ("x", l(0)),
            ("y", l(1)),
            ("a", g(0)),
            ("b", l(0)),
            ("c", l(1)),
            ("b", l(0)),
            ("d", l(0)),
            ("a", g(0)),
            ("i", l(0)),
            ("e", l(1)),
            ("i", l(0)),
        ];
        assert_eq!(found, expected);
    }

    #[test]
    fn every_built_in_function_resolves() {
        for (name, _) in builtins::FUNCTIONS {
            assert!(Builtin::from_name(name).is_some(), "`{name}`");
        }
        assert_eq!(Builtin::from_name("force"), None);
    }

    #[test]
    fn the_defaults_come_from_the_table() {
        let decls = decls();
        let Some(Decl::Robot(r)) = decls.first() else {
            panic!("the robot first: {decls:?}");
        };
        let RobotParams::Decoupled { v_max, a_max, .. } = &r.model else {
            panic!("decoupled");
        };
        assert_eq!((v_max, a_max), (&Num::Default(1.0), &Num::Default(1000.0)));
        assert_eq!(r.max_wait, Num::Default(60.0));
        assert!(r.seed.is_none() && r.following_error.is_none());
        let Some(Decl::Sensor(SensorDecl::Force(f))) = decls.get(1) else {
            panic!("the force-torque sensor second");
        };
        assert_eq!(f.range, Num::Default(1e4));
        assert_eq!(f.contact_threshold, Num::Default(2.0));
        assert!(f.torque_range.is_none() && f.timeout.is_none());
    }

    #[test]
    fn distance_sensors_are_numbered_and_controllers_resolved() {
        let decls = decls();
        let index = |d: &Decl| match d {
            Decl::Sensor(SensorDecl::Distance(d)) => Some((d.index, d.range.clone())),
            _ => None,
        };
        let found: Vec<_> = decls.iter().filter_map(index).collect();
        assert_eq!(found.len(), 2);
        assert_eq!((found[0].0, &found[0].1), (0, &Num::Default(0.1)));
        assert_eq!(found[1].0, 1);
        assert!(matches!(found[1].1, Num::Given(_)));
        let Some(Decl::Task(t)) = decls.last() else {
            panic!("the task last");
        };
        let axis = |i: usize| t.axes.iter().find(|(a, _)| *a == i).map(|(_, c)| c);
        let z = axis(2).expect("z declared");
        let ModeDecl::Force { params, .. } = &z.mode else {
            panic!("force on z");
        };
        assert_eq!(params.c, Num::Default(50.0));
        assert_eq!(
            (params.filter, params.feedback),
            (Filter::Second, Feedback::ServoError)
        );
        assert!(matches!(params.law, LawDecl::Pd { .. }));
        assert!(params.sensor_delay.is_none() && params.servo_omega.is_none());
        let x = axis(0).expect("x declared");
        assert!(matches!(x.mode, ModeDecl::Distance { .. }));
        let written: Vec<usize> = t.axes.iter().map(|(a, _)| *a).collect();
        assert_eq!(written, [2, 0], "in the order written");
    }

    #[test]
    fn a_session_hands_each_accepted_input_its_own() {
        let mut s = Session::new(Options::default());
        s.check_more(
            "<1>",
            "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)",
        )
        .expect("robot");
        assert_eq!(s.take_decls().decls.len(), 1);
        assert!(s
            .check_more("<2>", "sensor d = distance(period: 1 ms, range: -1 mm)")
            .is_err());
        assert!(s.take_decls().decls.is_empty(), "a rejected input has none");
        s.check_more(
            "<3>",
            "sensor d = distance(period: 2 ms)\nsensor e = distance(period: 2 ms)",
        )
        .expect("sensors");
        let more = s.take_decls();
        let indices: Vec<usize> = more
            .decls
            .values()
            .filter_map(|d| match d {
                Decl::Sensor(SensorDecl::Distance(d)) => Some(d.index),
                _ => None,
            })
            .collect();
        assert_eq!(indices, [0, 1]);
    }

    #[test]
    fn a_moves_units_are_the_checkers_or_by_value_where_a_function_takes_both() {
        const ARM: &str = "robot = manutec_r2(cycle: 2 ms)\nlet home = joints(0 deg, 0 deg, 0 deg, 0 deg, 0 deg, 0 deg)\n";
        let units = |text: &str| -> Vec<MoveDecl> {
            let program = format!("{ARM}{text}");
            let checked = check_source("<t>", &program, &Options::default()).expect("checks");
            checked.decls.moves.into_values().collect()
        };
        let fixed = units("move ptp to home speed 0.5 accel 1 rad/s^2\n");
        assert_eq!(
            fixed,
            [MoveDecl {
                speed: Some(LimitUnit::Fraction),
                accel: Some(LimitUnit::Absolute)
            }]
        );
        let both = units("fn go(s) { move ptp to home speed s }\ngo(0.5)\ngo(1 rad/s)\n");
        assert_eq!(both[0].speed, Some(LimitUnit::ByValue));
        assert_eq!(both[0].accel, None);
        // across a session's inputs: a later call's check does not narrow it
        let mut session = Session::new(Options::default());
        session
            .check_more(
                "<1>",
                &format!("{ARM}fn go(s) {{ move ptp to home speed s }}"),
            )
            .expect("declared");
        let mut decls = session.take_decls();
        session.check_more("<2>", "go(0.5)").expect("called");
        decls.extend(session.take_decls());
        let unit = decls.moves.values().next().and_then(|m| m.speed);
        assert_eq!(unit, Some(LimitUnit::ByValue));
    }
}
