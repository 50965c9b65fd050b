//! The [`Target`] trait: what the interpreter drives, one control cycle at a
//! time, whether simulated ([`sim::Sim`]) or, later, a real controller over a
//! serial line. A target receives the planned set point and the controller
//! core's correction increments (base coordinates, paper Fig. 1) and returns
//! the measurements at the end of the cycle.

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
    /// world, in base (without a sensor: the true wrench, read ideally).
    pub wrench: Six,
    /// The force sensor's new sample in the sensor frame, if one came in.
    pub wrench_sample: Option<Six>,
    /// The readings of the distance sensors, in declaration order (m).
    pub distances: [f64; MAX_DISTANCE_SENSORS],
    /// Joint set points (rad); the decoupled plant reports its coordinates.
    pub q_des: [f64; 6],
    /// Actual joint angles (rad).
    pub q_act: [f64; 6],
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
    #[error("the commanded pose is out of reach")]
    Unreachable,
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
    /// Takes the correction summed so far out of the target and returns it
    /// (base): the caller adds it to the plan, so the set point stays put.
    fn fold_correction(&mut self) -> Six;
    /// The simulated world, for disturbances; `None` on a real robot.
    fn world_mut(&mut self) -> Option<&mut crate::sim::world::World>;
}
