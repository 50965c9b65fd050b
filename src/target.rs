//! The [`Target`] trait: what the interpreter drives, one control cycle at a
//! time, whether simulated ([`sim::Sim`]) or, later, a real controller over a
//! serial line. A target receives the planned set point and the controller
//! core's correction increments (base coordinates, paper Fig. 1) and returns
//! the measurements at the end of the cycle.

pub mod arm;
pub mod sim;

use crate::control::Six;

/// Distance sensors a target serves at most.
pub const MAX_DISTANCE_SENSORS: usize = 4;

/// One cycle's command.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct Command {
    /// Planned tool pose p_pln in base: x y z (m) and a rotation vector (rad).
    pub plan: Six,
    /// Planned joint angles when the plan is in joint space (`move ptp`).
    pub plan_joints: Option<[f64; 6]>,
    /// Planned tool velocity (m/s, rad/s), for feed-forward.
    pub plan_velocity: Six,
    /// Increment of the correction p_cor in this cycle, in base (eq. 2).
    pub increment: Six,
    /// Corrective velocity in base (eq. 3), for feed-forward.
    pub v_cor: Six,
    /// Corrective acceleration in base (eq. 4), for feed-forward.
    pub a_cor: Six,
}

/// The measurements at the end of a cycle.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct Measurement {
    /// Cycles completed.
    pub cycles: u64,
    /// Actual tool pose in base (x y z, rotation vector).
    pub p_act: Six,
    /// Set point held during the cycle: plan plus correction, in base.
    pub p_des: Six,
    /// Position loop error p_des - p_act in base (eq. 20).
    pub servo_error: Six,
    /// The force sensor's reading as the wrench the robot exerts on the
    /// world, in base, referred to the tool tip, as the sensor gives it: the
    /// tool's weight and the gauges' bias and drift included (the
    /// interpreter compensates them); without a sensor the true contact
    /// wrench, read ideally.
    pub wrench: Six,
    /// The force sensor's new sample (as `wrench`), if one came in.
    pub wrench_sample: Option<Six>,
    /// Whether the force sensor's held sample was clipped at its range.
    pub wrench_saturated: bool,
    /// The readings of the distance sensors, in declaration order (m).
    pub distances: [f64; MAX_DISTANCE_SENSORS],
    /// Joint set points (rad); the decoupled plant reports its coordinates.
    pub q_des: [f64; 6],
    /// Actual joint angles (rad).
    pub q_act: [f64; 6],
}

/// The plan after the correction was taken into it.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Folded {
    /// The planned pose (base).
    pub plan: Six,
    /// The planned joints, for a robot with joints.
    pub joints: Option<[f64; 6]>,
}

/// Why a target could not complete a cycle.
#[derive(Clone, Copy, PartialEq, Debug, thiserror::Error)]
pub enum TargetFault {
    /// A joint reached its limit.
    #[error("joint {joint} reached its limit at {value} rad")]
    JointLimit {
        /// 1-based joint number.
        joint: usize,
        /// The angle.
        value: f64,
    },
    /// The commanded pose cannot be reached.
    #[error("the commanded pose is out of reach of the arm")]
    Unreachable,
    /// The commanded pose is reachable only with some joint outside its range.
    #[error("the commanded pose is reachable only with a joint outside its range")]
    OutOfRanges,
    /// Joint `joint` (1-based) would have to go to `value` (rad), outside
    /// its range `min..max`.
    #[error("joint {joint} would go to {:.1} deg, outside its range {:.0} deg .. {:.0} deg", value.to_degrees(), min.to_degrees(), max.to_degrees())]
    JointOutOfRange {
        /// 1-based joint number.
        joint: usize,
        /// The angle asked for (rad).
        value: f64,
        /// Lower end of the range (rad).
        min: f64,
        /// Upper end of the range (rad).
        max: f64,
    },
    /// The robot has no joints (the decoupled plant).
    #[error("the decoupled robot has no joints")]
    NoJoints,
    /// The arm is at a singular configuration.
    #[error("the arm is singular ({0})")]
    Singular(&'static str),
    /// A value in the simulation became non-finite.
    #[error("the simulation diverged")]
    Diverged,
}

/// A robot the interpreter drives cycle by cycle.
pub trait Target {
    /// The control cycle (s).
    fn cycle(&self) -> f64;
    /// Advances one cycle with `command`.
    fn step(&mut self, command: &Command) -> Result<(), TargetFault>;
    /// The measurements at the end of the last cycle.
    fn measurement(&self) -> &Measurement;
    /// Takes the correction summed so far into the plan and returns the new
    /// planned pose (and joints, for an arm): the set point stays put.
    fn fold_correction(&mut self) -> Folded;
    /// The tool pose of a joint vector, for a robot with joints.
    fn joints_to_pose(&self, q: &[f64; 6]) -> Option<Six>;
    /// The joint vector that puts the tool at `pose`, closest to `near`.
    fn pose_to_joints(&self, pose: &Six, near: &[f64; 6]) -> Result<[f64; 6], TargetFault>;
    /// The robot's joints now (its planned joints), `None` without joints.
    fn planned_joints(&self) -> Option<[f64; 6]>;
    /// The ranges `(min, max)` of the joints (rad), `None` without joints.
    fn joint_ranges(&self) -> Option<[(f64, f64); 6]> {
        None
    }
    /// The singularity (`wrist`, `elbow`, `shoulder`) the joint vector `q`
    /// lies closest to, if it lies within `tolerance` of one (see
    /// `Kinematics::singularity`); `None` without joints.
    fn singularity_near(&self, _q: &[f64; 6], _tolerance: f64) -> Option<&'static str> {
        None
    }
    /// The simulated world, for disturbances; `None` on a real robot.
    fn world_mut(&mut self) -> Option<&mut crate::sim::world::World>;
}
