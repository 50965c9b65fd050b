//! One control cycle in lockstep: measurements from the target into the
//! controller core, the core's corrections and the plan back to the target.
//!
//! The wrist sensor's reading is compensated here, as a controller would do
//! it, from what a controller knows: the measured joint angles, the tool
//! load the program declares and the tare of the last `zero`. Everything
//! downstream (the core, `force.x`, the trace) sees the compensated wrench.
//!
//! The core's correction goes through the joint-space interface of Fig. 1
//! ([`JointInterface`]) to the target as joint set points.
//!
//! This is the whole real-time path; it allocates nothing and does no I/O
//! (the target's own I/O aside).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::joint::JointInterface;
use super::supervise::{Alarm, Bounds, Note, Supervisor};
use crate::control::task::rotate;
use crate::control::{ModeKind, Six, TaskCore, TaskOutput};
use crate::robot::load::ToolLoad;
use crate::robot::pose_of;
use crate::target::{Cycle, Folded, RobotModel, Target, TargetFault};
use crate::trace::AxesRecord;

/// The core and the target, with the plan and the active task frame.
#[derive(Clone, Debug)]
pub struct Lockstep<T> {
    /// The controller core of the active task (all `position` without one).
    pub core: TaskCore,
    /// The robot.
    pub target: T,
    /// The joint-space interface of Fig. 1: plan and correction to joint
    /// set points.
    pub joints: JointInterface,
    /// Planned pose p_pln in base, updated by the planner each cycle.
    pub plan: Six,
    /// Planned velocity in base.
    pub plan_velocity: Six,
    /// Planned joints for joint-space motion.
    pub plan_joints: Option<[f64; 6]>,
    /// Rotation from the task frame to base.
    pub rotation: Matrix3<f64>,
    /// Origin of the task frame in base (for positions in the trace).
    pub origin: Six,
    /// For each axis, the index of the distance sensor it reads.
    pub distance_sensor: [Option<usize>; 6],
    /// Cycles run, and the time they make (s): kept with the count, since
    /// the interpreter and the supervision read it several times a cycle.
    cycles: u64,
    time: f64,
    /// The plan's and the actual pose's rotation vectors (base) after the
    /// last cycle, each on the branch kept continuous since the start: see
    /// [`continuous`]. Each follows its own last value, so that neither
    /// jumps however far apart they turn (a velocity or force axis about
    /// rx may take the tool many turns from its plan); the actual pose
    /// starts on the plan's branch, and a plan that takes the correction
    /// in goes on from the actual pose's.
    pub rotation_anchors: [[f64; 3]; 2],
    /// The same for the plan's and the actual pose's rotation relative to
    /// a task frame that is not base (with true rotations); when a task
    /// becomes active, the plan's relative rotation and the actual pose's
    /// on its branch.
    pub task_anchors: [[f64; 3]; 2],
    /// True when the rotational coordinates of poses are rotation vectors
    /// of a real orientation (the arm): a rotation relative to a task frame
    /// is then that of `R_taskᵀ R`, not a difference of vectors. False for
    /// the decoupled plant, whose rx ry rz are independent coordinates.
    pub true_rotations: bool,
    /// Gravity compensation and tare of the wrist sensor's reading.
    pub compensation: Compensation,
    /// The supervision, watching every cycle.
    pub supervisor: Supervisor,
    /// What the supervision found in the last cycle (taken by the caller).
    pub alarm: Option<Alarm>,
    /// What it tolerated in the last cycle, for the trace's events.
    pub note: Option<Note>,
    /// The core's output of the last cycle ([`Lockstep::cycle`] lends it
    /// rather than copy its 456 bytes out every cycle).
    output: TaskOutput,
}

/// Of the rotation vectors that describe the same rotation as `v`,
/// (θ + 2πk)·n for its angle θ and unit axis n, the one nearest `near`: a
/// rotation passing through 180° is not cut into a jump of 2π in a trace or in
/// `pos.rx`. A null rotation has no axis: it becomes the whole number of
/// turns about `near`'s axis nearest `near`.
#[inline]
pub fn continuous(v: [f64; 3], near: [f64; 3]) -> [f64; 3] {
    // The equivalents lie 2π apart on a line through the origin: one within
    // π of `near` is the nearest (the usual case, without a square root).
    let gap: f64 = (0..3).map(|i| (v[i] - near[i]).powi(2)).sum();
    if gap < std::f64::consts::PI.powi(2) {
        return v;
    }
    continuous_far(v, near, gap)
}

/// [`continuous`] for `v` more than π from `near` (`gap`: the squared
/// distance), out of the cycle's line.
#[inline(never)]
fn continuous_far(v: [f64; 3], near: [f64; 3], gap: f64) -> [f64; 3] {
    let theta = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if theta < 1e-9 {
        let far = gap.sqrt(); // |near|, give or take |v|
        let turns = (far / std::f64::consts::TAU).round();
        return core::array::from_fn(|i| v[i] + near[i] / far * std::f64::consts::TAU * turns);
    }
    let n = v.map(|x| x / theta);
    let along = n[0] * near[0] + n[1] * near[1] + n[2] * near[2];
    let turns = ((along - theta) / std::f64::consts::TAU).round();
    let candidate = |k: f64| n.map(|x| x * (theta + std::f64::consts::TAU * k));
    let distance = |c: [f64; 3]| (0..3).map(|i| (c[i] - near[i]).powi(2)).sum::<f64>();
    [turns - 1.0, turns, turns + 1.0]
        .into_iter()
        .map(candidate)
        .min_by(|a, b| distance(*a).total_cmp(&distance(*b)))
        .unwrap_or(v)
}

/// The rotation vector of `task`ᵀ exp(`v`): the orientation `v` (base)
/// relative to a task frame, in the task frame's axes.
fn relative_rotation(task_transposed: &Matrix3<f64>, v: &Six) -> [f64; 3] {
    // by quaternions: the angle of a rotation matrix near 180 deg, from
    // acos((trace - 1) / 2), is NaN once rounding takes the trace below -1
    let task =
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*task_transposed));
    let r = task * UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5]));
    let w = r.scaled_axis();
    [w[0], w[1], w[2]]
}

/// `pose` with its rotational part replaced by the equivalent nearest `near`.
fn with_continuous_rotation(pose: &Six, near: [f64; 3]) -> Six {
    let r = continuous([pose[3], pose[4], pose[5]], near);
    [pose[0], pose[1], pose[2], r[0], r[1], r[2]]
}

/// The controller's compensation of the wrist sensor's reading: the weight
/// of the declared tool load in the present orientation, and the tare.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Compensation {
    /// The tool load the program declares (flange frame).
    pub load: ToolLoad,
    /// The tool tip in the flange frame (m): the point readings refer to.
    pub tip: Vector3<f64>,
    /// The tare taken by `zero`: a wrench at the tip in the sensor's axes
    /// (N, Nm), turning with the wrist as a gauge offset does.
    pub tare: Six,
}

impl Compensation {
    /// True if the compensation changes the reading.
    pub fn is_active(&self) -> bool {
        !self.load.is_none() || self.tare.iter().any(|v| *v != 0.0)
    }

    /// `raw` less the declared load's weight and the tare, with the sensor's
    /// axes turned into base by `rotation`.
    pub fn apply(&self, raw: &Six, rotation: &Matrix3<f64>) -> Six {
        let load = self.load.wrench_in_base(rotation, &self.tip);
        let tare = self.tare_in_base(rotation);
        core::array::from_fn(|i| raw[i] - load[i] - tare[i])
    }

    /// The tare in base.
    fn tare_in_base(&self, rotation: &Matrix3<f64>) -> Six {
        let t = &self.tare;
        let f = rotation * Vector3::new(t[0], t[1], t[2]);
        let m = rotation * Vector3::new(t[3], t[4], t[5]);
        [f[0], f[1], f[2], m[0], m[1], m[2]]
    }
}

impl<T: Target> Lockstep<T> {
    /// The core and the target at rest in base, planned where the target's
    /// set points are now (for a robot with joints, whose rotations are then
    /// true rotations, at its joints' set points; the decoupled plant at
    /// 0), no sensor compensation.
    pub fn new(core: TaskCore, target: T) -> Self {
        let model = target.model();
        let q_des = target.measurement().q_des;
        let joints = JointInterface::new(model, target.cycle(), &q_des);
        let plan_joints = joints.planned_joints();
        let plan = plan_joints
            .and_then(|q| model.joints_to_pose(&q))
            .unwrap_or([0.0; 6]);
        Lockstep {
            core,
            joints,
            plan,
            plan_velocity: [0.0; 6],
            plan_joints,
            rotation: Matrix3::identity(),
            origin: [0.0; 6],
            distance_sensor: [None; 6],
            cycles: 0,
            time: 0.0,
            rotation_anchors: [[0.0; 3]; 2],
            task_anchors: [[0.0; 3]; 2],
            true_rotations: plan_joints.is_some(),
            compensation: Compensation::default(),
            supervisor: Supervisor::new(Bounds::NONE, target.measurement().wrench),
            alarm: None,
            note: None,
            output: TaskOutput::default(),
            target,
        }
    }

    /// Runs one cycle; returns the core's output.
    pub fn cycle(&mut self) -> Result<&TaskOutput, TargetFault> {
        let (wrench, distance) = (self.wrench(), self.distances());
        let servo_error = &self.target.measurement().servo_error;
        self.core.step_parts(
            &self.rotation,
            &wrench,
            &distance,
            servo_error,
            &mut self.output,
        );
        let out = &self.output;
        let singular =
            self.joints
                .step(&self.plan, self.plan_joints.as_ref(), &out.increment_base)?;
        let stepped = match self.target.step(self.joints.set_points()) {
            // the target refused the cycle before moving
            Cycle::Refused(fault) => return Err(fault),
            Cycle::Fault(fault) => Err(fault),
            Cycle::Done => singular.map_or(Ok(()), Err),
        };
        self.cycles += 1;
        self.time = self.cycles as f64 * self.target.cycle();
        let act = self.target.measurement().p_act;
        if self.true_rotations {
            let [plan_anchor, act_anchor] = self.rotation_anchors;
            let plan = continuous([self.plan[3], self.plan[4], self.plan[5]], plan_anchor);
            // the first cycle puts the actual pose on the plan's branch
            let act_near = if self.cycles == 1 { plan } else { act_anchor };
            self.rotation_anchors = [plan, continuous([act[3], act[4], act[5]], act_near)];
        }
        if self.relative_rotations() {
            let rt = self.rotation.transpose();
            let [task_plan, task_act] = self.task_anchors;
            let plan = continuous(relative_rotation(&rt, &self.plan), task_plan);
            self.task_anchors = [plan, continuous(relative_rotation(&rt, &act), task_act)];
        }
        let modes = self.core.modes();
        let v_max = self.core.v_max();
        let f_des = self.core.set_points();
        let arm = self.true_rotations;
        let time = self.time();
        let contact_force = self.contact_force();
        (self.alarm, self.note) = self.supervisor.watch(
            self.target.measurement(),
            contact_force,
            time,
            &self.output,
            &modes,
            &v_max,
            &f_des,
            arm,
        );
        stepped.map(|_| &self.output)
    }

    /// The magnitude of the compensated force of a new finite sample, when
    /// the supervision watches for a frozen reading (N); 0 otherwise.
    fn contact_force(&self) -> f64 {
        let m = self.target.measurement();
        match m.wrench_sample {
            Some(raw)
                if self.supervisor.bounds.stuck_watch && raw.iter().all(|v| v.is_finite()) =>
            {
                let w = if self.compensation.is_active() {
                    self.compensation.apply(&raw, &self.sensor_rotation())
                } else {
                    raw
                };
                (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()
            }
            _ => 0.0,
        }
    }

    /// The rotation of the wrist sensor's axes (the tool frame) into base,
    /// from the measured joint angles; identity on the decoupled robot,
    /// whose tool frame is parallel to base.
    pub fn sensor_rotation(&self) -> Matrix3<f64> {
        let q = self.target.measurement().q_act;
        self.model()
            .joints_to_pose(&q)
            .map_or_else(Matrix3::identity, |p| {
                pose_of(&p).rotation.to_rotation_matrix().into_inner()
            })
    }

    /// The measured wrench the robot exerts on the world, in base at the
    /// tool tip, compensated for the declared load's weight and the tare.
    pub fn wrench(&self) -> Six {
        // the last finite reading: a NaN sample never reaches the core
        let raw = self.supervisor.good_wrench;
        if !self.compensation.is_active() {
            return raw;
        }
        self.compensation.apply(&raw, &self.sensor_rotation())
    }

    /// For each axis, the reading of the distance sensor it uses, if any.
    fn distances(&self) -> [Option<f64>; 6] {
        let m = self.target.measurement();
        core::array::from_fn(|i| self.distance_sensor[i].map(|s| m.distances[s]))
    }

    /// What each axis measures now, in the task frame: the wrench the robot
    /// exerts, or the distance on a distance axis (which reads a sensor).
    pub fn task_measurement(&self) -> Six {
        self.measurement_in(&self.rotation.transpose(), &self.core.modes())
    }

    /// [`Lockstep::task_measurement`] with the task frame's transpose `rt`
    /// and the axes' modes given.
    fn measurement_in(&self, rt: &Matrix3<f64>, modes: &[ModeKind; 6]) -> Six {
        let mut measured = rotate(rt, &self.wrench());
        let distances = &self.target.measurement().distances;
        // a sensor read only for an axis that uses it: as `distances()`
        // and a choice per axis, without building the array of options
        for (i, value) in measured.iter_mut().enumerate() {
            if let (ModeKind::Distance, Some(s)) = (modes[i], self.distance_sensor[i]) {
                *value = distances[s];
            }
        }
        measured
    }

    /// Makes a task frame active for the record: its rotation (task to
    /// base) and origin. With true rotations an origin that turns is put
    /// on the branch the plan is on, so that positions in the frame start
    /// near 0; one that does not stays 0, so that those in base go on
    /// where they were, however many turns the tool has made. Relative
    /// rotations start at the plan's.
    pub fn enter_frame(&mut self, rotation: Matrix3<f64>, origin: &Six) {
        self.rotation = rotation;
        self.origin = if self.true_rotations && origin[3..6] != [0.0; 3] {
            with_continuous_rotation(origin, self.rotation_anchors[0])
        } else {
            *origin
        };
        self.task_anchors = [[0.0; 3]; 2];
        if self.relative_rotations() {
            let rt = self.rotation.transpose();
            let plan = relative_rotation(&rt, &self.plan);
            let act = relative_rotation(&rt, &self.target.measurement().p_act);
            self.task_anchors = [plan, continuous(act, plan)];
        }
    }

    /// True when rotations in the record are relative rotations to a task
    /// frame (an arm, a frame other than base).
    fn relative_rotations(&self) -> bool {
        self.true_rotations
            && (self.rotation != Matrix3::identity() || self.origin[3..6] != [0.0; 3])
    }

    /// The robot's model, as the target gave it.
    pub fn model(&self) -> &RobotModel {
        self.joints.model()
    }

    /// Takes the correction summed so far into the plan and returns the
    /// new planned pose (and joints, for an arm): the set point stays put.
    pub fn fold_correction(&mut self) -> Folded {
        // the plan jumps to where the correction took it: on the actual
        // pose's branch, not its own last one a correction of more than π
        // (a velocity axis about rx) left behind
        self.rotation_anchors[0] = self.rotation_anchors[1];
        self.joints.fold()
    }

    /// Seconds since the start: the cycles run times the target's cycle.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Cycles run.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// The axes record at the end of the last cycle, in the task frame: set
    /// points, what each axis measures now, p_pln, p_cor and p_des held
    /// during the cycle, and p_act now.
    ///
    /// Called every cycle of a traced run: the measurement is fetched from
    /// the target once, and the wrench is turned into the frame here, by
    /// the same products as [`Lockstep::task_measurement`] (nalgebra's,
    /// inlined: `rotate` is another crate's function).
    pub fn record(&self) -> AxesRecord {
        let m = self.target.measurement();
        let rt = self.rotation.transpose();
        let [plan_anchor, act_anchor] = self.rotation_anchors;
        let [task_plan, task_act] = self.task_anchors;
        let relative = self.relative_rotations();
        let p_pln = self.in_frame(&rt, relative, &self.plan, [plan_anchor, task_plan]);
        let p_cor = self.core.p_cor();
        let modes = self.core.modes();
        let w = self.wrench();
        let force = rt * Vector3::new(w[0], w[1], w[2]);
        let torque = rt * Vector3::new(w[3], w[4], w[5]);
        let mut f_act = [
            force[0], force[1], force[2], torque[0], torque[1], torque[2],
        ];
        // as `measurement_in`: a distance axis reads its sensor
        for (i, value) in f_act.iter_mut().enumerate() {
            if let (ModeKind::Distance, Some(s)) = (modes[i], self.distance_sensor[i]) {
                *value = m.distances[s];
            }
        }
        AxesRecord {
            t: self.time(),
            mode: modes,
            // (a position axis's set point is 0)
            f_des: self.core.set_points(),
            f_act,
            p_pln,
            p_cor,
            p_des: core::array::from_fn(|i| p_pln[i] + p_cor[i]),
            p_act: self.in_frame(&rt, relative, &m.p_act, [act_anchor, task_act]),
        }
    }

    /// A pose (base) in the active task frame, whose transpose is `rt`: its
    /// rotation vector (with true rotations) put on the branch nearest
    /// `anchors[0]`, less the
    /// origin, turned into the frame's axes. With true rotations in a task
    /// frame (`relative`), the rotational part is instead the relative
    /// rotation nearest `anchors[1]` (a difference of rotation vectors is
    /// not one), and the rest is not computed only to be replaced.
    /// Inlined into [`Lockstep::record`], its only caller, twice a cycle.
    #[inline(always)]
    fn in_frame(
        &self,
        rt: &Matrix3<f64>,
        relative: bool,
        pose: &Six,
        anchors: [[f64; 3]; 2],
    ) -> Six {
        let o = &self.origin;
        let t = rt * Vector3::new(pose[0] - o[0], pose[1] - o[1], pose[2] - o[2]);
        let r = if relative {
            continuous(relative_rotation(rt, pose), anchors[1])
        } else {
            // the decoupled plant's rx ry rz are coordinates like x y z
            let r = if self.true_rotations {
                continuous([pose[3], pose[4], pose[5]], anchors[0])
            } else {
                [pose[3], pose[4], pose[5]]
            };
            let w = rt * Vector3::new(r[0] - o[3], r[1] - o[4], r[2] - o[5]);
            [w[0], w[1], w[2]]
        };
        [t[0], t[1], t[2], r[0], r[1], r[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::continuous;
    use std::f64::consts::{PI, TAU};

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn a_rotation_through_180_degrees_does_not_jump() {
        // 179° then 181° about x: the canonical vector flips to -179°.
        let before = [PI - 0.017, 0.0, 0.0];
        let after = continuous([-(PI - 0.017), 0.0, 0.0], before);
        assert!(close(after, [PI + 0.017, 0.0, 0.0]), "{after:?}");
        // about an oblique axis too
        let n = [0.6, 0.0, 0.8];
        let before = n.map(|x| x * (PI - 0.01));
        let after = continuous(n.map(|x| -x * (PI - 0.01)), before);
        assert!(close(after, n.map(|x| x * (PI + 0.01))), "{after:?}");
    }

    #[test]
    fn turns_accumulate_and_small_rotations_stay() {
        // a second turn about z, near 2π + 0.5
        let near = [0.0, 0.0, TAU + 0.49];
        assert!(close(
            continuous([0.0, 0.0, 0.5], near),
            [0.0, 0.0, TAU + 0.5]
        ));
        // nothing changes near the origin
        let v = [0.1, -0.2, 0.05];
        assert!(close(continuous(v, [0.0; 3]), v));
        assert!(close(continuous([0.0; 3], [3.0, 0.0, 0.0]), [0.0; 3]));
        // an exact identity after a full turn stays a full turn
        let turned = continuous([0.0; 3], [0.0, 0.0, TAU + 0.01]);
        assert!(close(turned, [0.0, 0.0, TAU]), "{turned:?}");
    }
}
