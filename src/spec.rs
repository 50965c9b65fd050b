//! What a program declares a target to be built from: the robot, its
//! sensors and, for a simulation, the world ([`world`]). The checker and
//! the interpreter produce these; whoever chooses the target (the command
//! line, the REPL, a test) builds one from them: the simulator
//! ([`crate::sim::target::Sim`]) or, later, a robot over a serial line.

pub mod world;

use crate::control::Six;
pub use world::World;

/// The longest dead time a sensor may have (s): a simulated sensor's delay
/// line holds one sample per tick.
pub const MAX_SENSOR_DELAY: f64 = 1.0;

/// The finest tick the simulation runs on (ns): a cycle and sensor times
/// whose common divisor is finer are refused.
pub const MIN_TICK_NS: u64 = 10_000;

/// Distance sensors a target serves at most.
pub const MAX_DISTANCE_SENSORS: usize = 4;

/// The kinds of robot a program can declare.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum RobotKind {
    /// `decoupled(...)`: the paper's decoupled plant.
    Decoupled,
    /// `manutec_r2(...)`: the six-joint arm.
    ManutecR2,
}

impl RobotKind {
    /// The kind a declaration's constructor names, if it names one.
    pub fn from_name(name: &str) -> Option<RobotKind> {
        match name {
            "decoupled" => Some(RobotKind::Decoupled),
            "manutec_r2" => Some(RobotKind::ManutecR2),
            _ => None,
        }
    }

    /// The constructor's name.
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::Decoupled => "decoupled",
            RobotKind::ManutecR2 => "manutec_r2",
        }
    }
}

/// The robot as declared, with its parameters.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum RobotConfig {
    /// `decoupled(omega, zeta)`.
    Decoupled {
        /// omega_r (1/s).
        omega: f64,
        /// zeta_r.
        zeta: f64,
    },
    /// `manutec_r2(load, load_com, tip_radius, friction)`: the six-joint arm.
    ManutecR2 {
        /// Load mass (kg).
        load: f64,
        /// The load's centre of mass in the flange frame (m); `None` for
        /// the r3's 0.25 m beyond the wrist centre on the axis of joint 6.
        load_com: Option<[f64; 3]>,
        /// Radius of a sphere tip (m); 0 for a point tip.
        tip_radius: f64,
        /// Scale of every joint's friction (1: the r3's figures).
        friction: f64,
    },
}

/// A robot fprog knows, as the checker, the interpreter and a serial
/// target's handshake see it: its limits and the position loop of its
/// joint servos. The simulator has its own, physical, model of it.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct RobotDescription {
    /// Which robot it describes (its name: [`RobotKind::name`]).
    pub kind: RobotKind,
    /// Corrective limits in task space, translational (m/s, m/s²) and
    /// rotational (rad/s, rad/s²): a `move lin` and every controller of a
    /// task keep within them; the checker refuses a constant beyond them.
    pub v_max: f64,
    /// See [`RobotDescription::v_max`].
    pub a_max: f64,
    /// See [`RobotDescription::v_max`].
    pub rot_v_max: f64,
    /// See [`RobotDescription::v_max`].
    pub rot_a_max: f64,
    /// Joint reference limits for path planning: speed (rad/s) and
    /// acceleration (rad/s²) of joints 1-6.
    pub joint_speed: [f64; 6],
    /// See [`RobotDescription::joint_speed`].
    pub joint_accel: [f64; 6],
    /// The largest load (kg).
    pub max_load: f64,
    /// The largest sphere tip (m): the tool's length from flange to tip.
    pub max_tip_radius: f64,
    /// The joint servos' position loop as the paper's model of it sees it
    /// (omega_r in 1/s, zeta_r): what the controller's defaults predict.
    pub servo: (f64, f64),
}

/// The Manutec r2 (docs/manutec.md): the limits sit well inside the r3's
/// joint reference limits at the arm's usual reach of about 1 m; the load
/// is the r3's rated 15 kg (500 kg drops the wrist into joint 5's limit);
/// its tuned joint servos resemble the paper's model with omega_r 50/s and
/// zeta_r 0.75.
pub const MANUTEC_R2: RobotDescription = RobotDescription {
    kind: RobotKind::ManutecR2,
    v_max: 0.25,
    a_max: 2.0,
    rot_v_max: 0.5,
    rot_a_max: 5.0,
    joint_speed: [3.0, 1.5, 5.0, 3.1, 3.1, 4.1],
    joint_accel: [15.0, 15.0, 15.0, 60.0, 60.0, 60.0],
    max_load: 15.0,
    max_tip_radius: 0.2,
    servo: (50.0, 0.75),
};

impl RobotConfig {
    /// The joint servos' position loop (omega_r, zeta_r) as the
    /// controller's model sees it: the declared one of the decoupled plant,
    /// the described one of an arm.
    pub fn servo(&self) -> (f64, f64) {
        match *self {
            RobotConfig::Decoupled { omega, zeta } => (omega, zeta),
            RobotConfig::ManutecR2 { .. } => MANUTEC_R2.servo,
        }
    }

    /// True for the six-joint arm.
    pub fn is_arm(&self) -> bool {
        matches!(self, RobotConfig::ManutecR2 { .. })
    }
}

/// A force-torque sensor as declared, in seconds.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct ForceSensorSpec {
    /// Sample period (s).
    pub period: f64,
    /// Dead time (s).
    pub delay: f64,
    /// Bandwidth a_s (1/s).
    pub bandwidth: Option<f64>,
    /// Noise standard deviation (N).
    pub noise: f64,
    /// Range (N).
    pub range: f64,
    /// Range of the torques (Nm).
    pub torque_range: f64,
    /// Bias `[force; torque]` (N, Nm) at the sensor's origin, in its axes.
    pub bias: Six,
    /// Linear drift (N/s, Nm/s), same frame.
    pub drift: Six,
}

impl ForceSensorSpec {
    /// A sensor with the given timing, no noise, no bias, no drift and a
    /// range no contact reaches (1e4 N, 1e3 Nm).
    pub fn new(period: f64, delay: f64, bandwidth: Option<f64>) -> ForceSensorSpec {
        ForceSensorSpec {
            period,
            delay,
            bandwidth,
            noise: 0.0,
            range: 1e4,
            torque_range: 1e3,
            bias: [0.0; 6],
            drift: [0.0; 6],
        }
    }
}

/// A distance sensor as declared, in seconds and metres.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct DistanceSensorSpec {
    /// Sample period (s).
    pub period: f64,
    /// Dead time (s).
    pub delay: f64,
    /// Range (m).
    pub range: f64,
    /// Noise standard deviation (m).
    pub noise: f64,
}

/// Everything a target is built from.
#[derive(Clone, PartialEq, Debug)]
pub struct Setup {
    /// The robot.
    pub robot: RobotConfig,
    /// Control cycle (s).
    pub cycle: f64,
    /// The wrist sensor, if declared.
    pub force_sensor: Option<ForceSensorSpec>,
    /// Distance sensors in declaration order.
    pub distance_sensors: Vec<DistanceSensorSpec>,
    /// The world.
    pub world: World,
    /// Seed of every noise generator.
    pub seed: u64,
}
