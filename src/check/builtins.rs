//! The table of every built-in name fprog knows: axes, readings, functions,
//! and the signatures of robots, sensors, world objects and controllers with
//! the dimension rule of each parameter.
//!
//! The checker enforces these tables and the interpreter reads them, so a
//! parameter means the same thing before and while a program runs. The tables
//! are plain data built once ([`controllers`], [`robots`], [`sensors`],
//! [`world_objects`]); their order is fixed (no hash order anywhere).

use std::sync::OnceLock;

use crate::spec::world::DEFAULT_REFERENCE_DEPTH;
use crate::spec::MANUTEC_R2;
use crate::units::Dim;

/// The six axes of a task frame and their classification: the core's own.
pub use crate::control::task::{axis_index, is_rotational, AXES};

/// Names that are built in and cannot be declared again.
pub const RESERVED: &[&str] = &[
    "base",
    "tool",
    "time",
    "until_fired",
    "force",
    "pos",
    "world",
    "robot",
];

/// The built-in names that stand for a value or a reading (all of
/// [`RESERVED`] but `robot`, which only declares).
pub fn builtin_values() -> impl Iterator<Item = &'static str> {
    RESERVED.iter().copied().filter(|n| *n != "robot")
}

/// Built-in functions with their signature as documentation. The checker
/// knows the rule of each by name.
pub const FUNCTIONS: &[(&str, &str)] = &[
    ("abs", "abs(x) -> x's dimension"),
    ("min", "min(a, b, ...) -> the common dimension"),
    ("max", "max(a, b, ...) -> the common dimension"),
    (
        "sqrt",
        "sqrt(x) -> half x's dimension (every exponent even)",
    ),
    ("sin", "sin(angle or number) -> number"),
    ("cos", "cos(angle or number) -> number"),
    ("tan", "tan(angle or number) -> number"),
    ("atan2", "atan2(y, x) with equal dimensions -> angle"),
    ("floor", "floor(x) -> x's dimension"),
    ("round", "round(x) -> x's dimension"),
    (
        "clamp",
        "clamp(x, lo, hi) with equal dimensions -> that dimension",
    ),
    ("print", "print(any, ...) -> no value"),
    ("assert", "assert(condition[, \"message\"]) -> no value"),
    ("trans", "trans(x, y, z) lengths -> frame"),
    ("rot_x", "rot_x(angle) -> frame"),
    ("rot_y", "rot_y(angle) -> frame"),
    ("rot_z", "rot_z(angle) -> frame"),
    ("rpy", "rpy(roll, pitch, yaw) angles -> frame"),
    ("joints", "joints(q1, ..., q6) angles -> joint vector"),
];

/// The kinds of sensors.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum SensorKind {
    /// `force_torque(...)`: the wrist sensor; read through `force.x ... force.rz`.
    ForceTorque,
    /// `distance(...)`: distance along the tool's z axis; read through `S.value`.
    Distance,
}

impl SensorKind {
    /// The constructor's name.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::ForceTorque => "force_torque",
            SensorKind::Distance => "distance",
        }
    }
}

/// What kind of value a parameter takes.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum ValueRule {
    /// A quantity; the dimension depends on whether the axis is rotational
    /// (for robots, sensors and planes both are the same).
    Quantity {
        /// Dimension on `x y z` (and for declarations without an axis).
        translational: Dim,
        /// Dimension on `rx ry rz`.
        rotational: Dim,
    },
    /// One of these bare words.
    Choice(&'static [&'static str]),
    /// The name of a declared sensor of this kind.
    Sensor(SensorKind),
    /// A bare axis name (`x y z rx ry rz`).
    Axis,
    /// A vector `(a, b, c)` of three quantities of this dimension.
    Vector3(Dim),
}

/// Whether a parameter must be given.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Need {
    /// Always.
    Required,
    /// Never; a default applies.
    Optional,
    /// When `law:` is one of these.
    ByLaw(&'static [&'static str]),
    /// Exactly one of this group of parameters must be given.
    OneOf(&'static [&'static str]),
}

/// The allowed range of a parameter's value (checked when it is a constant).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Range {
    /// Any finite value.
    Any,
    /// Greater than 0.
    Positive,
    /// 0 or more.
    NonNegative,
    /// A whole number, 0 or more.
    Whole,
    /// A control cycle: a whole number of microseconds from 100 us to 100 ms.
    Cycle,
    /// The exponent of a stiffness law: from 1 (linear) to 4.
    Exponent,
    /// The simulated arm's load: from 0 to [`MAX_LOAD`] kg, the r3's rated load.
    Payload,
    /// A sphere tip's radius: from 0 to the tool's length [`MAX_TIP_RADIUS`]
    /// (a larger sphere would enclose the flange).
    TipRadius,
    /// A duration: from 0 to [`MAX_DURATION`] (one hour).
    Duration,
    /// A duration greater than 0 and at most [`MAX_DURATION`].
    PositiveDuration,
    /// A speed of a move or a robot's velocity limit: greater than 0, and
    /// at least [`MIN_SPEED`], so that a move of 1 um takes at most an hour.
    Speed,
    /// A move's acceleration or a robot's acceleration limit: at least
    /// [`MIN_ACCEL`], so that a move of 1 um takes at most an hour.
    Acceleration,
    /// A bound of a `for` range: at most [`MAX_COUNT`] in magnitude, where
    /// a step of 1 is exact in a float.
    Count,
    /// A surface's friction coefficient: from 0 to [`MAX_FRICTION`].
    Friction,
    /// A surface's vibration amplitude: from 0 to [`MAX_VIBRATION`] N.
    Vibration,
    /// A surface's vibration frequency: from 0 to [`MAX_VIBRATION_FREQUENCY`] Hz.
    VibrationFrequency,
}

/// The largest friction coefficient of a surface: real pairs stay below
/// about 1.5, and 10 still simulates (a tool that sticks); 1e300 once sent
/// the simulated arm into a joint limit in one step.
pub const MAX_FRICTION: f64 = 10.0;

/// The largest vibration amplitude of a surface (N): ten times the force
/// that already drives the arm past its following-error bound (1e5 N did,
/// 1e300 N threw it into a joint limit).
pub const MAX_VIBRATION: f64 = 1e4;

/// The highest vibration frequency of a surface (Hz): the simulated arm
/// samples it at its 4 kHz sub-steps, so past 2 kHz it would alias.
pub const MAX_VIBRATION_FREQUENCY: f64 = 1e3;

/// The slowest speed a move may ask for, or a robot's velocity limit be
/// (m/s, rad/s): 1 um (1 urad) an hour. A move that takes longer than an
/// hour ([`MAX_DURATION`]) is a runtime error; below this every move of
/// a micrometre or more would be one.
pub const MIN_SPEED: f64 = 1e-6 / MAX_DURATION;

/// The least acceleration a move may ask for, or a robot's acceleration
/// limit be (m/s², rad/s²): with it a move of 1 um (1 urad) from rest to
/// rest takes an hour (2 sqrt(d / a)).
pub const MIN_ACCEL: f64 = 4e-6 / (MAX_DURATION * MAX_DURATION);

/// The largest bound of a `for` range in magnitude: 2^53, beyond which a
/// float no longer holds every whole number (there `i + 1 == i`).
pub const MAX_COUNT: f64 = 9_007_199_254_740_992.0;

/// The longest duration a `wait`, a `timeout` or the robot's `max_wait`
/// may ask for (s): one hour. The checker refuses a constant beyond it, the
/// interpreter a computed one.
pub const MAX_DURATION: f64 = 3600.0;

/// How long a `wait until` without `timeout`, or a loop whose passes let no
/// time pass, waits by default before it is a runtime error (s): the
/// robot's `max_wait` by default.
pub const DEFAULT_MAX_WAIT: f64 = 60.0;

/// The force above which `zero` finds the tool in contact, by default (N):
/// above the residual of a tool load declared within 10 % of 2 kg, below
/// the smallest set point a force-controlled task usually presses with.
pub const CONTACT_THRESHOLD: f64 = 2.0;

/// The largest load of the simulated Manutec r2 (kg): the r3's rated 15 kg
/// (`docs/manutec.md`); 500 kg drops the wrist into joint 5's limit.
pub const MAX_LOAD: f64 = MANUTEC_R2.max_load;

/// The Manutec r2's corrective limits in task space: translational (m/s,
/// m/s²) and rotational (rad/s, rad/s²), well inside the r3's joint
/// reference limits at the arm's usual reach of about 1 m. A `move lin` and
/// every controller of a task on the arm keep within them; the checker
/// refuses a constant beyond them.
pub const ARM_V_MAX: f64 = MANUTEC_R2.v_max;
/// See [`ARM_V_MAX`].
pub const ARM_A_MAX: f64 = MANUTEC_R2.a_max;
/// See [`ARM_V_MAX`].
pub const ARM_ROT_V_MAX: f64 = MANUTEC_R2.rot_v_max;
/// See [`ARM_V_MAX`].
pub const ARM_ROT_A_MAX: f64 = MANUTEC_R2.rot_a_max;

/// The Manutec r2's joint reference limits for path planning (MANUTEC.md):
/// speed (rad/s) and acceleration (rad/s²) of joints 1-6. A `move ptp` in
/// rad/s moves each joint at most at its own; the checker refuses a
/// constant beyond the fastest joint's.
pub const JOINT_SPEED: [f64; 6] = MANUTEC_R2.joint_speed;
/// See [`JOINT_SPEED`].
pub const JOINT_ACCEL: [f64; 6] = MANUTEC_R2.joint_accel;

/// The largest sphere tip (m): the tool's length from flange to tip.
pub const MAX_TIP_RADIUS: f64 = MANUTEC_R2.max_tip_radius;

impl Range {
    /// The allowed range in words, for error messages.
    pub fn describe(self) -> &'static str {
        match self {
            Range::Any => "any finite value",
            Range::Positive => "greater than 0",
            Range::NonNegative => "0 or more",
            Range::Whole => "a whole number, 0 or more",
            Range::Cycle => "a whole number of microseconds from 100 us to 100 ms",
            Range::Exponent => "from 1 (linear) to 4",
            Range::Payload => "from 0 to 15 kg (the rated load)",
            Range::TipRadius => "from 0 to 200 mm (the tool's length)",
            Range::Duration => "from 0 to 1 h (3600 s)",
            Range::PositiveDuration => "greater than 0 and at most 1 h (3600 s)",
            Range::Speed => "at least 1 um (1 urad) an hour (2.8e-10 per second): a move of 1 um may take at most 1 h",
            Range::Acceleration => "at least 3.1e-13 per second squared: a move of 1 um (1 urad) from rest to rest may take at most 1 h",
            Range::Count => "from -2^53 to 2^53 (9007199254740992), where every whole number is exact",
            Range::Friction => "from 0 to 10",
            Range::Vibration => "from 0 to 10 kN",
            Range::VibrationFrequency => "from 0 to 1000 Hz (the simulated arm samples it at 4000 Hz)",
        }
    }

    /// True when `v` (in SI units) is in the range.
    pub fn contains(self, v: f64) -> bool {
        match self {
            Range::Any => v.is_finite(),
            Range::Positive => v > 0.0,
            Range::NonNegative => v >= 0.0,
            Range::Whole => v >= 0.0 && v.fract() == 0.0,
            Range::Cycle => {
                let us = v * 1e6;
                (us - us.round()).abs() < 1e-6 && (100.0..=100_000.0).contains(&us.round())
            }
            Range::Exponent => (1.0..=4.0).contains(&v),
            Range::Payload => (0.0..=MAX_LOAD).contains(&v),
            Range::TipRadius => (0.0..=MAX_TIP_RADIUS).contains(&v),
            Range::Duration => (0.0..=MAX_DURATION).contains(&v),
            Range::PositiveDuration => v > 0.0 && v <= MAX_DURATION,
            Range::Speed => v >= MIN_SPEED,
            Range::Acceleration => v >= MIN_ACCEL,
            Range::Count => v.abs() <= MAX_COUNT,
            Range::Friction => (0.0..=MAX_FRICTION).contains(&v),
            Range::Vibration => (0.0..=MAX_VIBRATION).contains(&v),
            Range::VibrationFrequency => (0.0..=MAX_VIBRATION_FREQUENCY).contains(&v),
        }
    }
}

/// When a controller parameter has an effect (otherwise giving it is warned about).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Effect {
    /// With every law.
    Always,
    /// Only with `law: predictive` (the default).
    Predictive,
    /// Only with `law: predictive` and `feedback: model` (eq. 19).
    ServoModel,
    /// Only with one of these baseline laws (paper, section 3).
    Laws(&'static [&'static str]),
}

/// One parameter of a signature.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Param {
    /// Its name, as written before `:`.
    pub name: &'static str,
    /// True if it may be given positionally (it is then the first argument).
    pub positional: bool,
    /// What it takes.
    pub rule: ValueRule,
    /// Whether it must be given.
    pub need: Need,
    /// Its allowed range.
    pub range: Range,
    /// When it has an effect.
    pub effect: Effect,
    /// True if it can be assigned while the program runs (`T.z.c = 30/s`,
    /// `world.table.stiffness = 2000 N/m`).
    pub assignable: bool,
    /// The value it has when not given: the one table of defaults the
    /// checker applies to the declarations it hands the interpreter.
    pub default: Fallback,
    /// What it means.
    pub doc: &'static str,
}

/// What a parameter that is not given stands for.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Fallback {
    /// Nothing: it is required, or leaving it out means something of its
    /// own (a default computed from the robot, the sensor or the axis).
    None,
    /// This quantity, in SI units.
    Num(f64),
    /// This word of a choice.
    Word(&'static str),
}

/// Which declaration a signature belongs to.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Group {
    /// `robot = NAME(...)`.
    Robot,
    /// `sensor S = NAME(...)`.
    Sensor,
    /// An entry of `world { }`.
    World,
    /// A task axis controller.
    Controller,
}

/// The signature of a constructor or controller.
#[derive(Clone, PartialEq, Debug)]
pub struct Signature {
    /// The name called.
    pub name: &'static str,
    /// Where it may appear.
    pub group: Group,
    /// Every parameter, positional ones first.
    pub params: Vec<Param>,
    /// True if only `x y z` may use it (distance control).
    pub translational_only: bool,
    /// The parameter `T.AXIS.setpoint` assigns, if any.
    pub set_point: Option<&'static str>,
    /// What it is.
    pub doc: &'static str,
}

impl Signature {
    /// The parameter with this name.
    pub fn param(&self, name: &str) -> Option<&Param> {
        self.params.iter().find(|p| p.name == name)
    }

    /// The parameters that may be given positionally, in order.
    pub fn positional(&self) -> impl Iterator<Item = &Param> {
        self.params.iter().filter(|p| p.positional)
    }
}

/// The values of `law:`; the first is the default.
pub const LAWS: &[&str] = &["predictive", "p", "pd", "lowpass"];
/// The values of `filter:`; the default is `second`.
pub const FILTERS: &[&str] = &["first", "second"];
/// The values of `feedback:`; the first is the default.
pub const FEEDBACKS: &[&str] = &["servo_error", "model"];

const fn q(translational: Dim, rotational: Dim) -> ValueRule {
    ValueRule::Quantity {
        translational,
        rotational,
    }
}

const fn same(d: Dim) -> ValueRule {
    q(d, d)
}

const fn param(
    name: &'static str,
    rule: ValueRule,
    need: Need,
    range: Range,
    doc: &'static str,
) -> Param {
    Param {
        name,
        positional: false,
        rule,
        need,
        range,
        effect: Effect::Always,
        assignable: true,
        default: Fallback::None,
        doc,
    }
}

/// `p` with the default `x` (SI units).
const fn or(p: Param, x: f64) -> Param {
    Param {
        default: Fallback::Num(x),
        ..p
    }
}

/// `p` (a choice) with the default word `w`.
const fn or_word(p: Param, w: &'static str) -> Param {
    Param {
        default: Fallback::Word(w),
        ..p
    }
}

const fn positional(p: Param) -> Param {
    Param {
        positional: true,
        ..p
    }
}

const fn fixed(p: Param) -> Param {
    Param {
        assignable: false,
        ..p
    }
}

const fn effect(p: Param, effect: Effect) -> Param {
    Param { effect, ..p }
}

use Need::{Optional, Required};

const LEN_PER_FORCE_TIME: Dim = Dim::LENGTH.div(Dim::FORCE.mul(Dim::TIME));
const ANGLE_PER_TORQUE_TIME: Dim = Dim::ANGLE.div(Dim::TORQUE.mul(Dim::TIME));

fn a_max() -> Param {
    param(
        "a_max",
        q(Dim::ACCELERATION, Dim::ANGULAR_ACCELERATION),
        Optional,
        Range::Positive,
        "limit of the corrective acceleration",
    )
}

fn max_force() -> Param {
    param(
        "max_force",
        q(Dim::FORCE, Dim::TORQUE),
        Optional,
        Range::Positive,
        "the axis faults when the measured force exceeds this (default 1000 N, 100 Nm; under position and velocity control too)",
    )
}

fn v_max() -> Param {
    param(
        "v_max",
        q(Dim::VELOCITY, Dim::ANGULAR_VELOCITY),
        Optional,
        Range::Positive,
        "limit of the corrective velocity (default e * a_max / c, eq. 18)",
    )
}

/// The parameters shared by force, impedance and distance control.
fn common(distance: bool) -> Vec<Param> {
    let mut params = predictive_params();
    params.extend(law_params(distance));
    params.push(param(
        "max_correction",
        q(Dim::LENGTH, Dim::ANGLE),
        Optional,
        Range::Positive,
        "how far the correction may leave the plan before the axis faults",
    ));
    if !distance {
        params.push(max_force());
    }
    params
}

/// The predictive controller's parameters: its pole, limits, filter and
/// its model of the servo and the sensor.
fn predictive_params() -> Vec<Param> {
    let mut params = vec![
        effect(
            or(
                param(
                    "c",
                    same(Dim::RATE),
                    Optional,
                    Range::Positive,
                    "double pole of the closed loop (default 50/s)",
                ),
                50.0,
            ),
            Effect::Predictive,
        ),
        a_max(),
        v_max(),
        effect(
            or_word(
                fixed(param(
                    "filter",
                    ValueRule::Choice(FILTERS),
                    Optional,
                    Range::Any,
                    "first or second order prediction (sections 4-5)",
                )),
                "second",
            ),
            Effect::Predictive,
        ),
        effect(
            or_word(
                fixed(param(
                    "feedback",
                    ValueRule::Choice(FEEDBACKS),
                    Optional,
                    Range::Any,
                    "feedback of the position loop error (eq. 20) or of its model (eq. 19)",
                )),
                FEEDBACKS[0],
            ),
            Effect::Predictive,
        ),
    ];
    params.extend(predictor_model());
    params
}

/// The predictor's model of the position loop and of the sensor.
fn predictor_model() -> Vec<Param> {
    vec![
        effect(
            param(
                "servo_omega",
                same(Dim::RATE),
                Optional,
                Range::Positive,
                "the predictor's position-loop model: omega",
            ),
            Effect::ServoModel,
        ),
        effect(
            param(
                "servo_zeta",
                same(Dim::NONE),
                Optional,
                Range::Positive,
                "the predictor's position-loop model: zeta",
            ),
            Effect::ServoModel,
        ),
        effect(
            param(
                "sensor_delay",
                same(Dim::TIME),
                Optional,
                Range::NonNegative,
                "the predictor's sensor model: dead time",
            ),
            Effect::Predictive,
        ),
        effect(
            param(
                "sensor_bandwidth",
                same(Dim::RATE),
                Optional,
                Range::Positive,
                "the predictor's sensor model: bandwidth a_s (eq. 6)",
            ),
            Effect::Predictive,
        ),
    ]
}

/// The law (predictive or a baseline of section 3) and the baselines'
/// gains, in the units of a force or (`distance`) a distance loop.
fn law_params(distance: bool) -> Vec<Param> {
    let (kp, kd) = if distance {
        (same(Dim::RATE), same(Dim::NONE))
    } else {
        (
            q(LEN_PER_FORCE_TIME, ANGLE_PER_TORQUE_TIME),
            q(Dim::LENGTH.div(Dim::FORCE), Dim::ANGLE.div(Dim::TORQUE)),
        )
    };
    vec![
        or_word(
            fixed(param(
                "law",
                ValueRule::Choice(LAWS),
                Optional,
                Range::Any,
                "predictive (default) or a baseline of section 3",
            )),
            LAWS[0],
        ),
        effect(
            param(
                "kp",
                kp,
                Need::ByLaw(&["p", "pd", "lowpass"]),
                Range::Positive,
                "proportional gain of a baseline law",
            ),
            Effect::Laws(&["p", "pd", "lowpass"]),
        ),
        effect(
            param(
                "kd",
                kd,
                Need::ByLaw(&["pd"]),
                Range::NonNegative,
                "derivative gain of the pd baseline",
            ),
            Effect::Laws(&["pd"]),
        ),
        effect(
            param(
                "pole",
                same(Dim::RATE),
                Need::ByLaw(&["lowpass"]),
                Range::Positive,
                "pole of the lowpass baseline",
            ),
            Effect::Laws(&["lowpass"]),
        ),
    ]
}

fn stiffness() -> Param {
    param(
        "stiffness",
        q(Dim::STIFFNESS, Dim::ROTATIONAL_STIFFNESS),
        Required,
        Range::Positive,
        "assumed contact stiffness k_s",
    )
}

fn build_controllers() -> Vec<Signature> {
    vec![
        position_controller(),
        velocity_controller(),
        force_controller(),
        impedance_controller(),
        distance_controller(),
    ]
}

fn position_controller() -> Signature {
    Signature {
        name: "position",
        group: Group::Controller,
        params: vec![a_max(), max_force()],
        translational_only: false,
        set_point: None,
        doc: "halt: the planned trajectory is not corrected",
    }
}

fn velocity_controller() -> Signature {
    Signature {
        name: "velocity",
        group: Group::Controller,
        params: vec![
            positional(param(
                "v",
                q(Dim::VELOCITY, Dim::ANGULAR_VELOCITY),
                Required,
                Range::Any,
                "corrective velocity",
            )),
            a_max(),
            param(
                "max_correction",
                q(Dim::LENGTH, Dim::ANGLE),
                Optional,
                Range::Positive,
                "how far the velocity may take the axis from the plan before it faults (default 50 mm / 0.5 rad): the travel it is allowed",
            ),
            max_force(),
        ],
        translational_only: false,
        set_point: Some("v"),
        doc: "corrective velocity along the axis",
    }
}

fn force_controller() -> Signature {
    let mut force = vec![
        positional(param(
            "f",
            q(Dim::FORCE, Dim::TORQUE),
            Required,
            Range::Any,
            "force set point f_des",
        )),
        stiffness(),
    ];
    force.extend(common(false));
    Signature {
        name: "force",
        group: Group::Controller,
        params: force,
        translational_only: false,
        set_point: Some("f"),
        doc: "explicit force control (sections 4-7)",
    }
}

fn impedance_controller() -> Signature {
    let mut impedance = vec![
        param(
            "k_rel",
            same(Dim::NONE),
            Need::OneOf(&["k_rel", "k_r"]),
            Range::NonNegative,
            "relative stiffness k_r' (section 8)",
        ),
        param(
            "k_r",
            q(Dim::STIFFNESS, Dim::ROTATIONAL_STIFFNESS),
            Need::OneOf(&["k_rel", "k_r"]),
            Range::NonNegative,
            "robot stiffness k_r (k_r' = k_r / k_s)",
        ),
        stiffness(),
        or(
            param(
                "bias",
                q(Dim::FORCE, Dim::TORQUE),
                Optional,
                Range::Any,
                "force offset f_des",
            ),
            0.0,
        ),
    ];
    impedance.extend(common(false));
    Signature {
        name: "impedance",
        group: Group::Controller,
        params: impedance,
        translational_only: false,
        set_point: Some("bias"),
        doc: "impedance control (section 8)",
    }
}

fn distance_controller() -> Signature {
    let mut distance = vec![
        positional(param(
            "d",
            same(Dim::LENGTH),
            Required,
            Range::Any,
            "distance set point",
        )),
        fixed(param(
            "sensor",
            ValueRule::Sensor(SensorKind::Distance),
            Required,
            Range::Any,
            "the distance sensor measuring it",
        )),
    ];
    distance.extend(common(true));
    Signature {
        name: "distance",
        group: Group::Controller,
        params: distance,
        translational_only: true,
        set_point: Some("d"),
        doc: "distance control (eq. 1 with k_s = -1)",
    }
}

fn cycle() -> Param {
    fixed(param(
        "cycle",
        same(Dim::TIME),
        Required,
        Range::Cycle,
        "control cycle",
    ))
}

fn seed() -> Param {
    fixed(param(
        "seed",
        same(Dim::NONE),
        Optional,
        Range::Whole,
        "seed of the random generator",
    ))
}

fn max_wait() -> Param {
    or(
        fixed(param(
            "max_wait",
            same(Dim::TIME),
            Optional,
            Range::PositiveDuration,
            "the longest wait on a condition: `wait until` without `timeout`, a loop whose passes let no time pass (default 60 s)",
        )),
        DEFAULT_MAX_WAIT,
    )
}

fn following_error() -> Param {
    fixed(param(
        "following_error",
        same(Dim::LENGTH),
        Optional,
        Range::Positive,
        "largest distance between the commanded and the actual tool position (default 20 mm + 4 zeta v_max / omega)",
    ))
}

fn joint_following_error() -> Param {
    fixed(param(
        "joint_following_error",
        same(Dim::ANGLE),
        Optional,
        Range::Positive,
        "largest following error of a joint, or of a rotational coordinate of the decoupled robot (default 2 deg on the arm)",
    ))
}

fn build_robots() -> Vec<Signature> {
    vec![
        Signature {
            name: "decoupled",
            group: Group::Robot,
            params: vec![
                fixed(param("omega", same(Dim::RATE), Required, Range::Positive, "position loop omega_r")),
                fixed(param("zeta", same(Dim::NONE), Required, Range::Positive, "position loop damping")),
                cycle(),
                or(fixed(param("a_max", same(Dim::ACCELERATION), Optional, Range::Acceleration, "acceleration limit")), 1000.0),
                or(fixed(param("v_max", same(Dim::VELOCITY), Optional, Range::Speed, "velocity limit")), 1.0),
                max_wait(),
                following_error(),
                joint_following_error(),
                seed(),
            ],
            translational_only: false,
            set_point: None,
            doc: "six decoupled task-space coordinates, each omega^2/(s^2 + 2 zeta omega s + omega^2)",
        },
        Signature {
            name: "manutec_r2",
            group: Group::Robot,
            params: vec![
                cycle(),
                or(fixed(param("load", same(Dim::MASS), Optional, Range::Payload, "mass of the simulated load (tool and payload)")), 0.0),
                fixed(param("load_com", ValueRule::Vector3(Dim::LENGTH), Optional, Range::Any, "the simulated load's centre of mass in the flange frame (default 150 mm along tool z)")),
                or(fixed(param("tip_radius", same(Dim::LENGTH), Optional, Range::TipRadius, "radius of a sphere tip ending at the tool tip (0: a point)")), 0.0),
                or(fixed(param("friction", same(Dim::NONE), Optional, Range::NonNegative, "scale of every joint's friction (1: the r3's figures, 0: none)")), 1.0),
                max_wait(),
                or(fixed(param("floor", same(Dim::LENGTH), Optional, Range::Any, "lowest height of the tool tip in base (default 0 mm: the mounting surface)")), 0.0),
                following_error(),
                joint_following_error(),
                seed(),
            ],
            translational_only: false,
            set_point: None,
            doc: "the simulated six-joint Manutec r2",
        },
    ]
}

fn build_sensors() -> Vec<Signature> {
    vec![force_torque_sensor(), distance_sensor()]
}

/// A sensor's sample period.
fn sample_period() -> Param {
    fixed(param(
        "period",
        same(Dim::TIME),
        Required,
        Range::Positive,
        "sample period",
    ))
}

/// A sensor's dead time, `need`ed or not.
fn dead_time(need: Need) -> Param {
    or(
        fixed(param(
            "delay",
            same(Dim::TIME),
            need,
            Range::NonNegative,
            "dead time",
        )),
        0.0,
    )
}

fn force_torque_sensor() -> Signature {
    let mut params = vec![sample_period(), dead_time(Required)];
    params.extend(force_torque_signal());
    params.extend(force_torque_load());
    params.push(seed());
    Signature {
        name: "force_torque",
        group: Group::Sensor,
        params,
        translational_only: false,
        set_point: None,
        doc: "the wrist force-torque sensor",
    }
}

/// The force-torque sensor's signal: bandwidth, noise, ranges.
fn force_torque_signal() -> Vec<Param> {
    vec![
        fixed(param(
            "bandwidth",
            same(Dim::RATE),
            Required,
            Range::Positive,
            "first-order bandwidth a_s (eq. 6)",
        )),
        or(
            fixed(param(
                "noise",
                same(Dim::FORCE),
                Optional,
                Range::NonNegative,
                "noise standard deviation",
            )),
            0.0,
        ),
        or(
            fixed(param(
                "range",
                same(Dim::FORCE),
                Optional,
                Range::Positive,
                "measuring range of each force component",
            )),
            1e4,
        ),
        fixed(param(
            "torque_range",
            same(Dim::TORQUE),
            Optional,
            Range::Positive,
            "measuring range of each torque component (default range * 0.1 m)",
        )),
    ]
}

/// The force-torque sensor's simulated offsets, the declared tool load,
/// `zero`'s threshold and the timeout.
fn force_torque_load() -> Vec<Param> {
    vec![
        fixed(param(
            "bias",
            ValueRule::Vector3(Dim::FORCE),
            Optional,
            Range::Any,
            "simulated constant force offset, in the sensor frame",
        )),
        fixed(param(
            "torque_bias",
            ValueRule::Vector3(Dim::TORQUE),
            Optional,
            Range::Any,
            "simulated constant torque offset, in the sensor frame",
        )),
        fixed(param(
            "drift",
            ValueRule::Vector3(Dim::FORCE.div(Dim::TIME)),
            Optional,
            Range::Any,
            "simulated linear force drift from the start, in the sensor frame",
        )),
        fixed(param(
            "torque_drift",
            ValueRule::Vector3(Dim::TORQUE.div(Dim::TIME)),
            Optional,
            Range::Any,
            "simulated linear torque drift from the start, in the sensor frame",
        )),
        or(
            param(
                "tool_mass",
                same(Dim::MASS),
                Optional,
                Range::NonNegative,
                "the tool load the program declares: its weight is subtracted from the readings",
            ),
            0.0,
        ),
        param(
            "tool_com",
            ValueRule::Vector3(Dim::LENGTH),
            Optional,
            Range::Any,
            "the declared tool load's centre of mass in the flange frame",
        ),
        or(
            param(
                "contact_threshold",
                same(Dim::FORCE),
                Optional,
                Range::Positive,
                "`zero` refuses when the mean or the spread of the force over its window exceeds this (default 2 N)",
            ),
            CONTACT_THRESHOLD,
        ),
        fixed(param(
            "timeout",
            same(Dim::TIME),
            Optional,
            Range::Positive,
            "longest time without a new sample before the robot halts (default 4 periods, at least a period and two cycles)",
        )),
    ]
}

fn distance_sensor() -> Signature {
    let mut params = vec![sample_period(), dead_time(Optional)];
    params.extend(vec![
        or(
            fixed(param(
                "range",
                same(Dim::LENGTH),
                Optional,
                Range::Positive,
                "measuring range",
            )),
            0.1,
        ),
        or(
            fixed(param(
                "noise",
                same(Dim::LENGTH),
                Optional,
                Range::NonNegative,
                "noise standard deviation",
            )),
            0.0,
        ),
    ]);
    Signature {
        name: "distance",
        group: Group::Sensor,
        params,
        translational_only: false,
        set_point: None,
        doc: "distance from the tool tip along tool z to the nearest surface",
    }
}

/// The exponent n of a progressive stiffness law `k d0 (d / d0)^n`.
fn exponent() -> Param {
    or(
        param(
            "exponent",
            same(Dim::NONE),
            Optional,
            Range::Exponent,
            "exponent n of the stiffness law k * d0 * (d / d0)^n (1: linear, 1.5: Hertz)",
        ),
        1.0,
    )
}

/// The reference depth d0 of the stiffness law, where the force is k * d0.
fn reference_depth(rule: ValueRule) -> Param {
    or(
        param(
            "reference_depth",
            rule,
            Optional,
            Range::Positive,
            "depth d0 where the progressive law's force is stiffness * d0 (default 1 mm or 1 mrad)",
        ),
        DEFAULT_REFERENCE_DEPTH,
    )
}

fn build_world_objects() -> Vec<Signature> {
    vec![spring_object(), plane_object()]
}

fn spring_object() -> Signature {
    Signature {
        name: "spring",
        group: Group::World,
        params: vec![
            fixed(param(
                "axis",
                ValueRule::Axis,
                Required,
                Range::Any,
                "the axis it acts along",
            )),
            param(
                "at",
                q(Dim::LENGTH, Dim::ANGLE),
                Required,
                Range::Any,
                "where contact begins",
            ),
            param(
                "stiffness",
                q(Dim::STIFFNESS, Dim::ROTATIONAL_STIFFNESS),
                Required,
                Range::Positive,
                "its stiffness",
            ),
            exponent(),
            reference_depth(q(Dim::LENGTH, Dim::ANGLE)),
        ],
        translational_only: false,
        set_point: None,
        doc: "1-D contact along an axis: force stiffness * (p - at) beyond at (progressive with exponent)",
    }
}

fn plane_object() -> Signature {
    Signature {
        name: "plane",
        group: Group::World,
        params: vec![
            param(
                "point",
                ValueRule::Vector3(Dim::LENGTH),
                Required,
                Range::Any,
                "a point of the surface",
            ),
            param(
                "normal",
                ValueRule::Vector3(Dim::NONE),
                Required,
                Range::Any,
                "its outward normal",
            ),
            param(
                "stiffness",
                same(Dim::STIFFNESS),
                Required,
                Range::Positive,
                "its stiffness",
            ),
            or(
                param(
                    "friction",
                    same(Dim::NONE),
                    Optional,
                    Range::Friction,
                    "friction coefficient",
                ),
                0.0,
            ),
            exponent(),
            reference_depth(same(Dim::LENGTH)),
            or(
                param(
                    "vibration",
                    same(Dim::FORCE),
                    Optional,
                    Range::Vibration,
                    "amplitude of a vibration of the normal force in contact (grinding)",
                ),
                0.0,
            ),
            or(
                param(
                    "frequency",
                    same(Dim::RATE),
                    Optional,
                    Range::VibrationFrequency,
                    "frequency of the vibration",
                ),
                0.0,
            ),
        ],
        translational_only: false,
        set_point: None,
        doc: "a surface; contact where the tool tip is behind it",
    }
}

/// Every controller, in a fixed order: position, velocity, force, impedance, distance.
pub fn controllers() -> &'static [Signature] {
    static TABLE: OnceLock<Vec<Signature>> = OnceLock::new();
    TABLE.get_or_init(build_controllers)
}

/// The robot constructors: decoupled, manutec_r2.
pub fn robots() -> &'static [Signature] {
    static TABLE: OnceLock<Vec<Signature>> = OnceLock::new();
    TABLE.get_or_init(build_robots)
}

/// The sensor constructors: force_torque, distance.
pub fn sensors() -> &'static [Signature] {
    static TABLE: OnceLock<Vec<Signature>> = OnceLock::new();
    TABLE.get_or_init(build_sensors)
}

/// The world object constructors: spring, plane.
pub fn world_objects() -> &'static [Signature] {
    static TABLE: OnceLock<Vec<Signature>> = OnceLock::new();
    TABLE.get_or_init(build_world_objects)
}

/// The signature called `name` in a table.
pub fn find<'a>(table: &'a [Signature], name: &str) -> Option<&'a Signature> {
    table.iter().find(|s| s.name == name)
}

/// The controller called `name`.
pub fn controller(name: &str) -> Option<&'static Signature> {
    find(controllers(), name)
}

/// The signature of a kind of controller: the table lists every kind, in
/// the order of [`crate::control::ModeKind`].
pub fn controller_of(kind: crate::control::ModeKind) -> &'static Signature {
    use crate::control::ModeKind as K;
    let at = match kind {
        K::Position => 0,
        K::Velocity => 1,
        K::Force => 2,
        K::Impedance => 3,
        K::Distance => 4,
    };
    &controllers()[at]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_of_controller_has_its_signature() {
        use crate::control::ModeKind as K;
        for kind in [
            K::Position,
            K::Velocity,
            K::Force,
            K::Impedance,
            K::Distance,
        ] {
            assert_eq!(controller_of(kind).name, kind.name());
        }
    }

    #[test]
    fn kp_of_force_control_is_length_per_force_time() {
        let force = controller("force").unwrap();
        let kp = force.param("kp").unwrap();
        assert_eq!(kp.rule, q(LEN_PER_FORCE_TIME, ANGLE_PER_TORQUE_TIME));
        assert_eq!(LEN_PER_FORCE_TIME.to_string(), "m/(N*s)");
    }

    #[test]
    fn distance_has_no_max_force_and_is_translational() {
        let d = controller("distance").unwrap();
        assert!(d.param("max_force").is_none());
        assert!(d.translational_only);
        assert_eq!(d.param("kp").unwrap().rule, same(Dim::RATE));
    }

    #[test]
    fn cycle_range_is_whole_microseconds() {
        assert!(Range::Cycle.contains(0.002));
        assert!(!Range::Cycle.contains(0.0000505));
        assert!(!Range::Cycle.contains(0.00005));
        assert!(!Range::Cycle.contains(0.2));
    }
}
