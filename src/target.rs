//! What the runtime drives, split by role:
//!
//! - [`Target`], the per-cycle I/O: joint set points in, measurements out,
//!   with an explicit [`Cycle`] outcome. The target owns the clock: a
//!   simulation runs as fast as it can (or [`Paced`] to the wall clock), a
//!   robot over a serial line is paced by its frames.
//! - [`RobotModel`], the robot's model as the controller side knows it:
//!   kinematics, joint ranges, singularities. The joint-space interface of
//!   the paper's Fig. 1 (`crate::runtime::joint`) runs on it, once, for
//!   every target.
//! - [`Simulation`], the hooks only a simulator has: the world the tool
//!   touches and its changes.
//! - [`Builder`], how the caller (command line, REPL, test) turns what a
//!   program declares ([`crate::spec::Setup`]) into a target. The
//!   interpreter is given one and never knows which kind of target it drives.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::Vector6;

use crate::control::Six;
use crate::robot::manutec::{IkError, Kinematics, Singularity};
use crate::robot::{pose_of, six_of};
pub use crate::spec::MAX_DISTANCE_SENSORS;

/// One cycle's set points for the joint servos, as a real robot's position
/// loops take them: q_des = q_pln + q_cor and its feed-forward (paper
/// Fig. 1). The decoupled plant's "joints" are its six coordinates.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct SetPoints {
    /// Joint set points q_des (rad; m and rad for the decoupled plant).
    pub q_des: Vector6<f64>,
    /// Their velocity, for feed-forward (0 for the decoupled plant, whose
    /// position loops take none).
    pub qd_des: Vector6<f64>,
    /// Their acceleration, for feed-forward (0 for the decoupled plant).
    pub qdd_des: Vector6<f64>,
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
    /// runtime compensates them); without a sensor the true contact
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
    /// Actual joint angles (rad): the motor encoders over the gear ratio.
    pub q_act: [f64; 6],
    /// The link-side joint angles (rad), from which the actual tool pose
    /// is computed (the elastic gears twist between them and `q_act`); the
    /// decoupled plant reports its coordinates.
    pub q_link: [f64; 6],
}

/// The plan after the correction was taken into it.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Folded {
    /// The planned pose (base).
    pub plan: Six,
    /// The planned joints, for a robot with joints.
    pub joints: Option<[f64; 6]>,
}

/// How one cycle of a target went.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Cycle {
    /// The cycle ran.
    Done,
    /// The cycle ran, and something in it failed: the measurements are
    /// those at its end.
    Fault(TargetFault),
    /// The target refused the cycle before anything moved.
    Refused(TargetFault),
}

/// Why a target could not complete a cycle.
#[derive(Clone, Copy, PartialEq, Debug, thiserror::Error)]
pub enum TargetFault {
    /// A joint reached its limit.
    #[error("joint {joint} reached its limit at {:.2}° ({value:.4} rad)", value.to_degrees())]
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
    #[error("the arm is singular ({})", singularity_name(*.0))]
    Singular(Singularity),
    /// A value in the simulation became non-finite.
    #[error("the simulation diverged")]
    Diverged,
    /// The simulated arm met (or was about to meet) a contact stiffer than
    /// its sub-steps resolve: its oscillation against the arm's inertia
    /// there, `sqrt(stiffness / inertia)`, would be faster than
    /// [`FOLLOWED`] radians a sub-step, where the simulated
    /// motion is no longer the physics.
    #[error("{}", too_stiff_text(&format!("the world's object {}", object + 1), *stiffness, *limit, *sub_step, *rotational))]
    ContactTooStiff {
        /// The object's index in the world (`World::objects`).
        object: usize,
        /// Its local stiffness (N/m, or Nm/rad on a rotational spring).
        stiffness: f64,
        /// The stiffest contact the sub-step resolves at this pose, along
        /// the same direction.
        limit: f64,
        /// The arm's sub-step (s).
        sub_step: f64,
        /// A rotational spring (stiffness in Nm/rad).
        rotational: bool,
    },
    /// The link to the robot is lost: what happened, when, and the last
    /// good frame.
    #[error("the link to the robot is lost: {0}")]
    LinkLost(LinkLoss),
    /// The robot's answer came too late for its cycle.
    #[error("the robot's answer came too late")]
    Late,
    /// The robot reports an emergency stop.
    #[error("the robot is at an emergency stop")]
    EStop,
}

/// Why a link to a robot counts as lost, when, and the last good frame.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct LinkLoss {
    /// What happened.
    pub reason: LossReason,
    /// The host's cycle at which it happened.
    pub cycle: u64,
    /// The control cycle (ns), for the time in the message.
    pub cycle_ns: u64,
    /// The robot's counter of the last state frame taken, if any.
    pub last_good: Option<u32>,
}

/// What ended a link.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum LossReason {
    /// Cycles in a row without a usable state frame.
    Silent(u32),
    /// Damaged frames within the last second.
    Damaged(u32),
    /// The port failed (the cable pulled, the robot side gone).
    Port,
    /// The robot side ended the session.
    Bye,
    /// The robot side's watchdog latched a fault.
    Latched,
}

impl std::fmt::Display for LinkLoss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.reason {
            LossReason::Silent(n) => write!(f, "no usable state frame for {n} cycles in a row")?,
            LossReason::Damaged(n) => write!(f, "{n} damaged frames within a second")?,
            LossReason::Port => f.write_str("the port failed")?,
            LossReason::Bye => f.write_str("the robot side ended the session")?,
            LossReason::Latched => f.write_str("the robot side's watchdog latched a fault")?,
        }
        let t = self.cycle as f64 * self.cycle_ns as f64 * 1e-9;
        write!(f, " (host cycle {}, t = {t:.3} s", self.cycle)?;
        match self.last_good {
            Some(c) => write!(f, "; last good frame: robot cycle {c})"),
            None => write!(f, "; no good frame yet)"),
        }
    }
}

/// One cycle of a link's statistics, for the trace's `/fprog/link`.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct LinkSample {
    /// Round trip as the robot side measured it: from sending a state to
    /// receiving its answer (s); 0 before the first answer.
    pub round_trip: f64,
    /// The host's compute: from the state's arrival to the command's
    /// writing (s).
    pub compute: f64,
    /// Time between this state's arrival and the last one's (s).
    pub interval: f64,
    /// Cycles without a usable state frame, so far.
    pub late: u64,
    /// State frames lost (counter jumps), so far.
    pub missed: u64,
    /// Frames that failed their CRC or message check, so far.
    pub damaged: u64,
    /// Frames received twice or out of order, so far.
    pub duplicates: u64,
}

/// The fastest contact oscillation the arm's sub-steps follow, in radians a
/// sub-step: without friction the eight sub-steps of a cycle hold a
/// contact as 64 do up to about 0.7 to 0.85 (the suite's
/// `a_contact_past_the_sub_steps_limit_is_refused_where_it_stops_being_followed`, in `sim::arm`),
/// and bounce on one past it.
pub const FOLLOWED: f64 = 0.7;

/// What [`TargetFault::ContactTooStiff`] says, its object called `object`.
pub fn too_stiff_text(
    object: &str,
    stiffness: f64,
    limit: f64,
    sub_step: f64,
    rotational: bool,
) -> String {
    let unit = if rotational { "Nm/rad" } else { "N/m" };
    let followed = FOLLOWED / (std::f64::consts::TAU * sub_step);
    // in the stiffness's notation past 100 kHz (not 150 digits for 1e308 N/m)
    let hertz = |k: f64| match (k / limit).sqrt() * followed {
        f if f < 1e5 => format!("{f:.0}"),
        f => format!("{f:.3e}"),
    };
    format!(
        "the contact with {object} is too stiff for the simulated arm: {stiffness:.3e} {unit}, \
         where its {:.3} ms sub-step resolves at most {limit:.3e} {unit} at this pose \
         (a contact oscillating at {} Hz against the arm, above the {} Hz it follows)",
        sub_step * 1e3,
        hertz(stiffness),
        hertz(limit)
    )
}

/// A singularity's name in diagnostics: `wrist`, `elbow`, `shoulder`.
pub fn singularity_name(s: Singularity) -> &'static str {
    match s {
        Singularity::Wrist => "wrist",
        Singularity::Elbow => "elbow",
        Singularity::Shoulder => "shoulder",
    }
}

/// The robot's model as the controller side knows it.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum RobotModel {
    /// The paper's decoupled plant: six independent coordinates, no joints;
    /// its rotations are coordinates, not a true orientation.
    Decoupled,
    /// A six-joint arm with its kinematics (the Manutec r2).
    Arm(Kinematics),
}

impl RobotModel {
    /// The tool pose of a joint vector, for a robot with joints.
    pub fn joints_to_pose(&self, q: &[f64; 6]) -> Option<Six> {
        match self {
            RobotModel::Decoupled => None,
            RobotModel::Arm(k) => Some(six_of(&k.fk(&Vector6::from_column_slice(q)))),
        }
    }

    /// The joint vector that puts the tool at `pose`, closest to `near`.
    pub fn pose_to_joints(&self, pose: &Six, near: &[f64; 6]) -> Result<[f64; 6], TargetFault> {
        match self {
            RobotModel::Decoupled => Err(TargetFault::NoJoints),
            RobotModel::Arm(k) => k
                .ik(&pose_of(pose), &Vector6::from_column_slice(near))
                .map(|q| core::array::from_fn(|i| q[i]))
                .map_err(ik_fault),
        }
    }

    /// The ranges `(min, max)` of the joints (rad), `None` without joints.
    pub fn joint_ranges(&self) -> Option<[(f64, f64); 6]> {
        match self {
            RobotModel::Decoupled => None,
            RobotModel::Arm(k) => {
                let limits = k.geometry.limits;
                Some(core::array::from_fn(|i| (limits[i].min, limits[i].max)))
            }
        }
    }

    /// The singularity the joint vector `q` lies closest to, if it lies
    /// within `tolerance` of one (see `Kinematics::singularity`).
    pub fn singularity_near(&self, q: &[f64; 6], tolerance: f64) -> Option<Singularity> {
        match self {
            RobotModel::Decoupled => None,
            RobotModel::Arm(k) => k.singularity(&Vector6::from_column_slice(q), tolerance),
        }
    }

    /// True for a robot with joints, whose rotational coordinates are
    /// rotation vectors of a real orientation.
    pub fn has_joints(&self) -> bool {
        matches!(self, RobotModel::Arm(_))
    }
}

/// The fault of a pose the inverse kinematics cannot solve.
pub fn ik_fault(e: IkError) -> TargetFault {
    match e {
        IkError::Unreachable | IkError::NotFinite => TargetFault::Unreachable,
        IkError::OutOfLimits => TargetFault::OutOfRanges,
        IkError::Singular(s) => TargetFault::Singular(s),
    }
}

/// A robot the runtime drives cycle by cycle.
pub trait Target {
    /// The control cycle (s) of the target's clock; the clock itself is
    /// the count of completed cycles, [`Measurement::cycles`].
    fn cycle(&self) -> f64;
    /// Runs one cycle with these joint set points.
    fn step(&mut self, set_points: &SetPoints) -> Cycle;
    /// The measurements at the end of the last cycle.
    fn measurement(&self) -> &Measurement;
    /// The robot's model.
    fn model(&self) -> RobotModel;
    /// The hooks of a simulation; `None` on a real robot.
    fn simulation(&mut self) -> Option<&mut dyn Simulation> {
        None
    }
    /// Hands what happened on the target's side since the last call (an
    /// injected fault starting, a link's statistics) to `notice`, as text
    /// for the trace's events. Called once per cycle.
    fn notices(&mut self, _notice: &mut dyn FnMut(&str)) {}
    /// Whether the target's clock runs on its own, so that the work between
    /// two of its cycles must stay within one (a robot behind a link);
    /// `false` for a simulation, which waits.
    fn paced(&self) -> bool {
        false
    }
    /// This cycle's link statistics, for a target behind a link.
    fn link_sample(&self) -> Option<LinkSample> {
        None
    }
}

/// What only a simulator has.
pub trait Simulation {
    /// The world the tool touches, to change it while a program runs.
    fn world_mut(&mut self) -> &mut crate::spec::World;
    /// The world the tool touches.
    fn world(&self) -> &crate::spec::World;
}

/// Builds the target a program runs on from what it declares.
pub trait Builder {
    /// The target for `setup`, or why there is none.
    fn build(&mut self, setup: &crate::spec::Setup) -> Result<Box<dyn Target>, BuildError>;
}

/// Why no target could be built.
#[derive(Clone, PartialEq, Debug)]
pub enum BuildError {
    /// What the program declares cannot be built (a diagnostic at the
    /// robot's declaration).
    Declaration(String),
    /// The target is not available as asked (a diagnostic where the robot
    /// was first needed): faults to inject that it cannot take, a robot
    /// that does not answer.
    Target(String),
}

impl<T: Target + ?Sized> Target for Box<T> {
    fn cycle(&self) -> f64 {
        (**self).cycle()
    }
    fn step(&mut self, set_points: &SetPoints) -> Cycle {
        (**self).step(set_points)
    }
    fn measurement(&self) -> &Measurement {
        (**self).measurement()
    }
    fn model(&self) -> RobotModel {
        (**self).model()
    }
    fn simulation(&mut self) -> Option<&mut dyn Simulation> {
        (**self).simulation()
    }
    fn notices(&mut self, notice: &mut dyn FnMut(&str)) {
        (**self).notices(notice)
    }
    fn link_sample(&self) -> Option<LinkSample> {
        (**self).link_sample()
    }
    fn paced(&self) -> bool {
        (**self).paced()
    }
}

/// Whether a [`Paced`] target keeps to the wall clock, shared with whoever
/// switches it (the REPL's `:realtime`).
#[derive(Debug, Default)]
pub struct Pacing {
    /// Run no faster than the wall clock.
    pub real_time: AtomicBool,
    /// Start pacing afresh at the next cycle (a new REPL input: nothing
    /// moved in between, so no time is to be caught up).
    pub restart: AtomicBool,
}

/// A target paced to the wall clock while [`Pacing::real_time`] is set: a
/// cycle that comes more than a few milliseconds ahead of its time waits
/// for it, in the target, as a real robot's cycle would. Otherwise it runs
/// as fast as it can.
pub struct Paced<T> {
    /// The target.
    pub inner: T,
    /// The switch.
    pub pacing: Arc<Pacing>,
    /// The wall clock and the cycle count when pacing started.
    anchor: Option<(Instant, u64)>,
}

impl<T> Paced<T> {
    /// `inner`, paced while `pacing` says so.
    pub fn new(inner: T, pacing: Arc<Pacing>) -> Paced<T> {
        Paced {
            inner,
            pacing,
            anchor: None,
        }
    }
}

/// How far ahead of the wall clock a paced target may run before it
/// sleeps (s): fewer, longer sleeps.
const PACING_SLACK: f64 = 0.005;

impl<T: Target> Target for Paced<T> {
    fn cycle(&self) -> f64 {
        self.inner.cycle()
    }
    fn step(&mut self, set_points: &SetPoints) -> Cycle {
        let outcome = self.inner.step(set_points);
        let cycles = self.inner.measurement().cycles;
        let real_time = self.pacing.real_time.load(Ordering::Relaxed);
        if self.pacing.restart.swap(false, Ordering::Relaxed) || !real_time {
            self.anchor = None;
        }
        if real_time {
            let (wall, start) = *self.anchor.get_or_insert((Instant::now(), cycles));
            let ahead = (cycles - start) as f64 * self.inner.cycle() - wall.elapsed().as_secs_f64();
            if ahead > PACING_SLACK {
                std::thread::sleep(Duration::from_secs_f64(ahead));
            }
        }
        outcome
    }
    fn measurement(&self) -> &Measurement {
        self.inner.measurement()
    }
    fn model(&self) -> RobotModel {
        self.inner.model()
    }
    fn simulation(&mut self) -> Option<&mut dyn Simulation> {
        self.inner.simulation()
    }
    fn notices(&mut self, notice: &mut dyn FnMut(&str)) {
        self.inner.notices(notice)
    }
}

/// Whether every value is finite, by arithmetic rather than a branch per
/// value: `v * 0.0` is a zero for a finite `v` and NaN for an infinite or
/// NaN one, and a sum of them is a zero unless one is NaN, in whatever
/// order it is added up: here in two lanes, two values to a vector
/// instruction.
#[inline(always)]
pub(crate) fn all_finite(values: &[f64]) -> bool {
    let mut sums = [0.0; 2];
    let pairs = values.chunks_exact(2);
    for v in pairs.remainder() {
        sums[0] += v * 0.0;
    }
    for pair in pairs {
        sums[0] += pair[0] * 0.0;
        sums[1] += pair[1] * 0.0;
    }
    sums[0] + sums[1] == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_joint_limit_is_said_in_degrees_with_its_radians() {
        let fault = TargetFault::JointLimit {
            joint: 1,
            value: -2.9670597283903604,
        };
        assert_eq!(
            fault.to_string(),
            "joint 1 reached its limit at -170.00° (-2.9671 rad)"
        );
    }

    /// The frequencies of a too-stiff contact: whole Hz where they are
    /// readable, in the stiffness's notation where they are not (1e308 N/m
    /// once printed a figure of 150 digits). The limit oscillates at what
    /// the sub-step follows, 0.7 rad a sub-step: 445.6 Hz at 0.25 ms.
    #[test]
    fn a_too_stiff_contact_says_its_frequency_in_a_readable_figure() {
        let text = |k: f64| too_stiff_text("`table`", k, 2e8, 0.25e-3, false);
        assert!(
            text(8e8).ends_with(
                "(a contact oscillating at 891 Hz against the arm, above the 446 Hz it follows)"
            ),
            "{}",
            text(8e8)
        );
        assert!(
            text(1e308).ends_with("(a contact oscillating at 3.151e152 Hz against the arm, above the 446 Hz it follows)"),
            "{}",
            text(1e308)
        );
    }

    /// A target that only counts its cycles.
    struct Counter(Measurement);

    impl Target for Counter {
        fn cycle(&self) -> f64 {
            0.002
        }
        fn step(&mut self, _: &SetPoints) -> Cycle {
            self.0.cycles += 1;
            Cycle::Done
        }
        fn measurement(&self) -> &Measurement {
            &self.0
        }
        fn model(&self) -> RobotModel {
            RobotModel::Decoupled
        }
    }

    fn run(pacing: &Arc<Pacing>, cycles: usize) -> f64 {
        let mut target = Paced::new(Counter(Measurement::default()), pacing.clone());
        let start = Instant::now();
        for _ in 0..cycles {
            assert_eq!(target.step(&SetPoints::default()), Cycle::Done);
        }
        start.elapsed().as_secs_f64()
    }

    #[test]
    fn a_paced_target_keeps_to_the_wall_clock_only_while_asked() {
        let pacing = Arc::new(Pacing::default());
        // 100 cycles of 2 ms: 0.2 s paced (give or take the slack of 5 ms)
        let fast = run(&pacing, 100);
        assert!(fast < 0.05, "unpaced, 0.2 s simulated took {fast} s");
        pacing.real_time.store(true, Ordering::Relaxed);
        let paced = run(&pacing, 100);
        assert!(paced > 0.19, "paced, 0.2 s simulated took {paced} s");
    }
}
