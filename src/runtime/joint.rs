//! The control signal interface in joint space of the paper's Fig. 1, on
//! the controller side, shared by every target: the plan (a pose solved by
//! inverse kinematics near the last plan, or joints) gives q_pln, and
//! q_des = q_pln + q_cor, with its velocity and acceleration as
//! feed-forward. A target receives only these joint set points, as a real
//! robot's joint servos do.
//!
//! For an arm the interface sums the core's correction increments (base
//! coordinates) in task space, p_cor, as the core does, and closes the loop
//! on the pose: each cycle q_cor takes one Newton step, through the inverse
//! Jacobian at the last correction carried onto this cycle's plan, towards
//! the pose `p_pln ⊕ p_cor` (translation added, rotation vector turning the
//! plan's orientation in base). Summing the increments in joint space
//! instead (q_cor += J⁻¹(q) Δp) is not the task-space sum: a q_cor held
//! while the plan moves is a different pose offset at every plan, and over
//! a path back and forth the difference accumulates, the core's correction
//! drifting away from the set point's (docs/reliability.md, the soak). The
//! invariant: fk(q_des) = p_pln ⊕ p_cor up to the second-order residual of
//! one Newton step on one cycle's error; without a correction, q_des is
//! q_pln exactly. Within the tolerance of a singularity the step is damped,
//! and p_cor becomes the pose the damped step reached (what it could not
//! reach is dropped, as it would be open loop, never made up later at
//! speed).
//!
//! The decoupled plant's "joints" are its six coordinates: the identity,
//! the increments summed; its position loops, the paper's G(s), take no
//! feed-forward.
//!
//! A plan's pose is solved near the last plan's joints, and the same pose
//! solved near the same joints gives the same joints, bit for bit: the
//! interface does not solve again a pose it solved last (a plan at rest),
//! nor one whose joints it was handed for this cycle ([`Solved`], the path
//! check's of a `move lin`), as long as the pose and the joints it is
//! solved near are bit for bit its own; otherwise it solves. The same holds
//! for the pose of a plan of joints, which it computes only under a
//! correction.
//!
//! Nothing here allocates.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

use crate::control::Six;
use crate::robot::manutec::Kinematics;
use crate::robot::{pose_of, six_of};
use crate::target::{ik_fault, Folded, RobotModel, SetPoints, TargetFault};

/// Damping (mixed m and rad) of the joint increment within the tolerance of
/// a singularity: an increment of |dp| maps to at most |dp| / 0.1 rad, so a
/// correction at 0.3 rad/s (or m/s) turns no joint faster than 3 rad/s.
const SINGULAR_DAMPING: f64 = 0.05;

/// A plan's pose solved by inverse kinematics: the joints nearest `near`
/// that put the tool at `pose`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solved {
    /// The pose (base: translation, rotation vector), as the plan gives it.
    pub pose: Six,
    /// The joints it was solved near.
    pub near: [f64; 6],
    /// The solution.
    pub joints: [f64; 6],
}

impl Solved {
    /// Whether this is the solution of `pose` near `near`: both bit for
    /// bit the same (+0 and -0 differ, as they may for the solver).
    fn solves(&self, pose: &Six, near: &[f64; 6]) -> bool {
        same_bits(&self.pose, pose) && same_bits(&self.near, near)
    }
}

/// The mapping of the plan and the summed correction to joint set points.
#[derive(Clone, Debug)]
pub struct JointInterface {
    model: RobotModel,
    cycle: f64,
    q_pln: Vector6<f64>,
    q_cor: Vector6<f64>,
    /// For an arm, the correction increments summed in task space (base:
    /// translation, rotation vector), the pose offset q_cor realises.
    p_cor: Vector6<f64>,
    /// The last cycle's set points (q_des, and its feed-forward).
    set: SetPoints,
    /// Whether the last correction was mapped within the tolerance of a
    /// singularity (damped); the fault is reported on entering only.
    in_singularity: bool,
    /// A solution of this cycle's plan known before it ([`JointInterface::offer`]),
    /// for the next step only.
    offered: Option<Solved>,
    /// The last pose solved.
    last_solved: Option<Solved>,
    /// The last plan of joints whose pose was computed, with that pose.
    last_pose: Option<([f64; 6], Isometry3<f64>)>,
    /// Poses solved by inverse kinematics so far.
    ik_solves: u64,
}

impl JointInterface {
    /// At rest at the joint set points `q_des` the robot holds now, with
    /// no correction.
    pub fn new(model: RobotModel, cycle: f64, q_des: &[f64; 6]) -> JointInterface {
        let q = Vector6::from_column_slice(q_des);
        JointInterface {
            model,
            cycle,
            q_pln: q,
            q_cor: Vector6::zeros(),
            p_cor: Vector6::zeros(),
            set: SetPoints {
                q_des: q,
                ..SetPoints::default()
            },
            in_singularity: false,
            offered: None,
            last_solved: None,
            last_pose: None,
            ik_solves: 0,
        }
    }

    /// Hands the interface a solution of the next cycle's plan, known
    /// before it (the path check's): the next [`JointInterface::step`]
    /// takes its joints if its plan is that pose and its last plan's joints
    /// are the joints it was solved near, both bit for bit, and solves
    /// otherwise. Only for the next step.
    pub fn offer(&mut self, solved: Solved) {
        self.offered = Some(solved);
    }

    /// How many plan poses [`JointInterface::step`] has solved by inverse
    /// kinematics (not counting those it knew the joints of).
    pub fn ik_solves(&self) -> u64 {
        self.ik_solves
    }

    /// Makes the set points of one cycle ([`JointInterface::set_points`])
    /// towards the plan (`plan_joints`, or the pose `plan` solved near the
    /// last plan) plus the summed correction with this cycle's
    /// `increment` (for an arm, the pose `plan ⊕ p_cor`, one Newton step a
    /// cycle). `Err`: the plan cannot be solved, and nothing changed.
    /// `Ok(Some(fault))`: a fault to report once the cycle ran (the
    /// increment was damped near a singularity).
    pub fn step(
        &mut self,
        plan: &Six,
        plan_joints: Option<&[f64; 6]>,
        increment: &Six,
    ) -> Result<Option<TargetFault>, TargetFault> {
        let mut singular = None;
        let offered = self.offered.take();
        match &self.model {
            RobotModel::Decoupled => {
                // The paper's decoupled position loops take no feed-forward:
                // their set points are the plan plus the correction.
                self.q_pln = Vector6::from_column_slice(plan);
                for (c, d) in self.q_cor.iter_mut().zip(increment) {
                    *c += d;
                }
                self.set.q_des = self.q_pln + self.q_cor;
                return Ok(None);
            }
            RobotModel::Arm(kinematics) => {
                let kinematics = *kinematics;
                self.q_pln = match plan_joints {
                    Some(q) => Vector6::from_column_slice(q),
                    None => self.solve(&kinematics, plan, offered)?,
                };
                for (c, d) in self.p_cor.iter_mut().zip(increment) {
                    *c += d;
                }
                let zero = Vector6::zeros();
                if self.p_cor != zero || self.q_cor != zero {
                    let plan_pose = match plan_joints {
                        Some(q) => self.pose_of_joints(&kinematics, q),
                        None => pose_of(plan),
                    };
                    singular = self.close_the_loop(&kinematics, &plan_pose);
                }
            }
        }
        let q_des = self.q_pln + self.q_cor;
        let qd_des = (q_des - self.set.q_des) / self.cycle;
        let qdd_des = (qd_des - self.set.qd_des) / self.cycle;
        self.set = SetPoints {
            q_des,
            qd_des,
            qdd_des,
        };
        Ok(singular)
    }

    /// The joints of the plan's pose `plan` nearest the last plan's: the
    /// offered solution's or the last one's if either is that of `plan`
    /// near these joints, else solved.
    fn solve(
        &mut self,
        kinematics: &Kinematics,
        plan: &Six,
        offered: Option<Solved>,
    ) -> Result<Vector6<f64>, TargetFault> {
        let near = six(&self.q_pln);
        let known = [offered, self.last_solved]
            .into_iter()
            .flatten()
            .find(|s| s.solves(plan, &near));
        let joints = match known {
            Some(s) => s.joints,
            None => {
                let q = kinematics
                    .ik(&pose_of(plan), &self.q_pln)
                    .map_err(ik_fault)?;
                self.ik_solves += 1;
                six(&q)
            }
        };
        self.last_solved = Some(Solved {
            pose: *plan,
            near,
            joints,
        });
        Ok(Vector6::from_column_slice(&joints))
    }

    /// The pose a plan of joints reaches: the last one's if `q` is bit for
    /// bit the last plan of joints, else computed.
    fn pose_of_joints(&mut self, kinematics: &Kinematics, q: &[f64; 6]) -> Isometry3<f64> {
        match self.last_pose {
            Some((last, pose)) if same_bits(&last, q) => pose,
            _ => {
                let pose = kinematics.fk(&Vector6::from_column_slice(q));
                self.last_pose = Some((*q, pose));
                pose
            }
        }
    }

    /// One Newton step of q_cor towards the pose `plan ⊕ p_cor`, from the
    /// last correction carried onto this cycle's plan; `Some`: the fault of
    /// entering the tolerance of a singularity.
    fn close_the_loop(
        &mut self,
        kinematics: &Kinematics,
        plan: &Isometry3<f64>,
    ) -> Option<TargetFault> {
        let q = self.q_pln + self.q_cor;
        let wanted = corrected(plan, &self.p_cor);
        let (error, step) = kinematics.fk_then_twist_to_joint(&q, |at| pose_error(&wanted, at));
        match step {
            Ok(dq) => {
                self.q_cor += dq;
                self.in_singularity = false;
                None
            }
            Err(s) => {
                // Within the tolerance of a singularity J^-1 is refused: a
                // damped least-squares step bounds the joint increment, so
                // that the arm goes on (and the halt that follows the fault
                // brings the correction to rest along its ramp instead of
                // freezing the set point at speed). What the damped step
                // did not reach is dropped: p_cor becomes the pose reached,
                // so that the closed loop never makes it up at speed later.
                // The first cycle within the tolerance reports the fault.
                self.q_cor += kinematics.dls_step(&q, &error, SINGULAR_DAMPING);
                let reached = kinematics.fk(&(self.q_pln + self.q_cor));
                self.p_cor = pose_error(&reached, plan);
                let entering = !self.in_singularity;
                self.in_singularity = true;
                entering.then_some(TargetFault::Singular(s))
            }
        }
    }

    /// The set points the last [`JointInterface::step`] made.
    pub fn set_points(&self) -> &SetPoints {
        &self.set
    }

    /// Takes the correction into the plan; returns the new planned pose
    /// (and joints, for an arm): the set point stays put.
    pub fn fold(&mut self) -> Folded {
        self.q_pln += self.q_cor;
        self.q_cor = Vector6::zeros();
        self.p_cor = Vector6::zeros();
        let q = six(&self.q_pln);
        match &self.model {
            RobotModel::Decoupled => Folded {
                plan: q,
                joints: None,
            },
            RobotModel::Arm(k) => Folded {
                plan: six_of(&k.fk(&self.q_pln)),
                joints: Some(q),
            },
        }
    }

    /// The robot's model it maps with.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The planned joints now, `None` without joints.
    pub fn planned_joints(&self) -> Option<[f64; 6]> {
        self.model.has_joints().then(|| six(&self.q_pln))
    }
}

/// The pose `plan ⊕ p_cor`: the plan moved by the translation of `p_cor`
/// and turned (in base) by its rotation vector.
fn corrected(plan: &Isometry3<f64>, p_cor: &Vector6<f64>) -> Isometry3<f64> {
    let turn = UnitQuaternion::from_scaled_axis(Vector3::new(p_cor[3], p_cor[4], p_cor[5]));
    Isometry3::from_parts(
        Translation3::new(
            plan.translation.x + p_cor[0],
            plan.translation.y + p_cor[1],
            plan.translation.z + p_cor[2],
        ),
        turn * plan.rotation,
    )
}

/// The twist `[dp; dphi]` (base) that takes pose `from` to pose `to`: the
/// difference of the positions and the rotation vector of `to · from⁻¹`,
/// so that `to = from ⊕ twist` ([`corrected`]).
fn pose_error(to: &Isometry3<f64>, from: &Isometry3<f64>) -> Vector6<f64> {
    let dp = to.translation.vector - from.translation.vector;
    let dphi = (to.rotation * from.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dphi.x, dphi.y, dphi.z)
}

fn six(v: &Vector6<f64>) -> [f64; 6] {
    core::array::from_fn(|i| v[i])
}

/// Whether `a` and `b` are the same numbers bit for bit.
fn same_bits(a: &[f64; 6], b: &[f64; 6]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::manutec::Singularity;

    fn arm() -> Kinematics {
        Kinematics::manutec_r2()
    }

    fn at(q: &Vector6<f64>) -> JointInterface {
        JointInterface::new(RobotModel::Arm(arm()), 0.002, &six(q))
    }

    /// The pose of the set points against `plan ⊕ p_cor`: (m, rad).
    fn gap(ji: &JointInterface, plan: &Isometry3<f64>) -> (f64, f64) {
        let set = arm().fk(&ji.set_points().q_des);
        let wanted = corrected(plan, &ji.p_cor);
        (
            (set.translation.vector - wanted.translation.vector).norm(),
            set.rotation.angle_to(&wanted.rotation),
        )
    }

    /// Without a correction the set points are the plan's joints, bit for
    /// bit; with one, fk(q_des) is the plan plus the summed correction after
    /// every cycle, also while the plan moves (joints 1 and 2 sweeping back
    /// and forth) and the correction turns the tool.
    #[test]
    fn the_set_point_pose_is_the_plan_plus_the_summed_correction() {
        let q0 = Vector6::new(0.1, 0.4, 1.9, 0.2, 0.8, -0.3);
        let mut ji = at(&q0);
        let plan_of = |k: usize| {
            let s = (k as f64 * 0.01).sin();
            Vector6::new(0.1 + 0.2 * s, 0.4 - 0.1 * s, 1.9, 0.2, 0.8, -0.3)
        };
        for k in 0..100 {
            let q = six(&plan_of(k));
            ji.step(&[0.0; 6], Some(&q), &[0.0; 6]).expect("regular");
            assert_eq!(six(&ji.set_points().q_des), q);
        }
        let mut worst = (0.0f64, 0.0f64);
        for k in 100..3000 {
            let q = six(&plan_of(k));
            let increment = [2e-6, -1e-6, 3e-6, 1e-5, 0.0, -2e-5];
            assert_eq!(ji.step(&[0.0; 6], Some(&q), &increment), Ok(None));
            let (dp, dphi) = gap(&ji, &arm().fk(&plan_of(k)));
            worst = (worst.0.max(dp), worst.1.max(dphi));
        }
        // one Newton step on a cycle's error leaves a residual of the
        // order of its square: the error is about the plan's step (2 mrad
        // of joint 1) times the correction carried over (up to 60 mrad of
        // rz), 1e-4, so a few 1e-9 (m, rad)
        assert!(worst.0 < 2e-8 && worst.1 < 2e-8, "{worst:?}");
        // the correction summed: 2900 increments
        assert!(
            (ji.p_cor[2] - 2900.0 * 3e-6).abs() < 1e-12,
            "{}",
            ji.p_cor[2]
        );
    }

    /// Within the tolerance of the wrist singularity the step is damped,
    /// the fault reported on entering only, and p_cor becomes the pose the
    /// damped step reached: once the increments stop, the set points stay
    /// where they are instead of making up the rest.
    #[test]
    fn a_damped_step_drops_what_it_did_not_reach() {
        let q0 = Vector6::new(0.1, 0.4, 1.9, 0.2, 5e-4, -0.3);
        let mut ji = at(&q0);
        let plan = six(&q0);
        // along the twist the arm loses at q5 = 0: the singular vector of
        // the Jacobian's smallest singular value
        let svd = arm().jacobian(&q0).svd(true, false);
        let (weakest, _) = svd.singular_values.argmin();
        let lost = svd.u.expect("computed").column(weakest).into_owned();
        let increment: [f64; 6] = core::array::from_fn(|i| 1e-5 * lost[i]);
        let first = ji.step(&[0.0; 6], Some(&plan), &increment);
        assert_eq!(first, Ok(Some(TargetFault::Singular(Singularity::Wrist))));
        for _ in 0..20 {
            assert_eq!(ji.step(&[0.0; 6], Some(&plan), &increment), Ok(None));
            assert!(ji.in_singularity, "q5 = {}", ji.set_points().q_des[4]);
            let (dp, dphi) = gap(&ji, &arm().fk(&q0));
            assert!(dp < 1e-12 && dphi < 1e-12, "{dp:e} {dphi:e}");
        }
        // the damped steps reached only a small part of the 21 increments
        let reached = ji.p_cor.dot(&lost);
        assert!(reached.abs() < 0.1 * 21.0 * 1e-5, "{reached}");
        let held = ji.set_points().q_des;
        for _ in 0..20 {
            ji.step(&[0.0; 6], Some(&plan), &[0.0; 6]).expect("plan");
            let moved = (ji.set_points().q_des - held).amax();
            assert!(moved < 1e-12, "the set points moved by {moved:e} rad");
        }
    }

    /// An offered solution is taken only for its pose near its joints, bit
    /// for bit (a -0 for a +0 is another pose), and for the next step only;
    /// a plan at rest is solved until the joints it is solved near are its
    /// solution.
    #[test]
    fn an_offered_solution_is_taken_only_for_its_own_pose_and_joints() {
        let q0 = Vector6::new(0.1, 0.4, 1.9, 0.2, 0.8, -0.3);
        let mut plan = six_of(&arm().fk(&Vector6::new(0.12, 0.41, 1.88, 0.2, 0.8, -0.3)));
        plan[1] = 0.0;
        let solution = RobotModel::Arm(arm())
            .pose_to_joints(&plan, &six(&q0))
            .expect("reachable");
        // a marker instead of the solution shows which joints were taken
        let marker = [0.5; 6];
        let offer = |pose: Six, near: [f64; 6]| Solved {
            pose,
            near,
            joints: marker,
        };
        let mut signed = plan;
        signed[1] = -0.0;
        let mut other_near = six(&q0);
        other_near[0] = f64::from_bits(other_near[0].to_bits() + 1);
        for wrong in [offer(signed, six(&q0)), offer(plan, other_near)] {
            let mut ji = at(&q0);
            ji.offer(wrong);
            ji.step(&plan, None, &[0.0; 6]).expect("reachable");
            assert_eq!(six(&ji.set_points().q_des), solution);
            assert_eq!(ji.ik_solves(), 1);
        }
        let mut ji = at(&q0);
        ji.offer(offer(plan, six(&q0)));
        ji.step(&plan, None, &[0.0; 6]).expect("reachable");
        assert_eq!(six(&ji.set_points().q_des), marker);
        assert_eq!(ji.ik_solves(), 0);
        // the offer is spent: the plan is solved near the marker, then near
        // that solution, which gives it again; from then on it is known
        for _ in 0..5 {
            ji.step(&plan, None, &[0.0; 6]).expect("reachable");
        }
        assert_eq!(six(&ji.set_points().q_des), solution);
        assert_eq!(ji.ik_solves(), 2);
    }
}
