//! The control signal interface in joint space of the paper's Fig. 1, on
//! the controller side, shared by every target: the plan (a pose solved by
//! inverse kinematics near the last plan, or joints) gives q_pln; each
//! cycle's correction increment (base coordinates, from the core) goes
//! through the inverse Jacobian at the last set point into a joint
//! increment summed into q_cor; q_des = q_pln + q_cor, with its velocity
//! and acceleration as feed-forward. A target receives only these joint
//! set points, as a real robot's joint servos do.
//!
//! The decoupled plant's "joints" are its six coordinates: the identity;
//! its position loops, the paper's G(s), take no feed-forward.
//!
//! Nothing here allocates.

use nalgebra::Vector6;

use crate::control::Six;
use crate::robot::six_of;
use crate::target::{ik_fault, Folded, RobotModel, SetPoints, TargetFault};

/// Damping (mixed m and rad) of the joint increment within the tolerance of
/// a singularity: an increment of |dp| maps to at most |dp| / 0.1 rad, so a
/// correction at 0.3 rad/s (or m/s) turns no joint faster than 3 rad/s.
const SINGULAR_DAMPING: f64 = 0.05;

/// The joint-space summation of corrections.
#[derive(Clone, Debug)]
pub struct JointInterface {
    model: RobotModel,
    cycle: f64,
    q_pln: Vector6<f64>,
    q_cor: Vector6<f64>,
    /// The last cycle's set points (q_des, and its feed-forward).
    set: SetPoints,
    /// Whether the last correction was mapped within the tolerance of a
    /// singularity (damped); the fault is reported on entering only.
    in_singularity: bool,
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
            set: SetPoints {
                q_des: q,
                ..SetPoints::default()
            },
            in_singularity: false,
        }
    }

    /// Makes the set points of one cycle ([`JointInterface::set_points`])
    /// towards the plan (`plan_joints`, or the pose `plan` solved near the
    /// last plan) plus the summed correction with this cycle's
    /// `increment`. `Err`: the plan cannot be solved, and nothing changed.
    /// `Ok(Some(fault))`: a fault to report once the cycle ran (the
    /// increment was damped near a singularity).
    pub fn step(
        &mut self,
        plan: &Six,
        plan_joints: Option<&[f64; 6]>,
        increment: &Six,
    ) -> Result<Option<TargetFault>, TargetFault> {
        let mut singular = None;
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
                self.q_pln = match plan_joints {
                    Some(q) => Vector6::from_column_slice(q),
                    None => kinematics
                        .ik(&crate::robot::pose_of(plan), &self.q_pln)
                        .map_err(ik_fault)?,
                };
                let twist = Vector6::from_column_slice(increment);
                if twist.iter().any(|v| *v != 0.0) {
                    match kinematics.twist_to_joint(&self.set.q_des, &twist) {
                        Ok(dq) => {
                            self.q_cor += dq;
                            self.in_singularity = false;
                        }
                        Err(s) => {
                            // Within the tolerance of a singularity J^-1 is
                            // refused: a damped least-squares step bounds the
                            // joint increment, so that the arm goes on (and
                            // the halt that follows the fault brings the
                            // correction to rest along its ramp instead of
                            // freezing the set point at speed). The first
                            // cycle within the tolerance reports the fault.
                            self.q_cor +=
                                kinematics.dls_step(&self.set.q_des, &twist, SINGULAR_DAMPING);
                            if !self.in_singularity {
                                self.in_singularity = true;
                                singular = Some(TargetFault::Singular(s));
                            }
                        }
                    }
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

    /// The set points the last [`JointInterface::step`] made.
    pub fn set_points(&self) -> &SetPoints {
        &self.set
    }

    /// Takes the correction into the plan; returns the new planned pose
    /// (and joints, for an arm): the set point stays put.
    pub fn fold(&mut self) -> Folded {
        self.q_pln += self.q_cor;
        self.q_cor = Vector6::zeros();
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

fn six(v: &Vector6<f64>) -> [f64; 6] {
    core::array::from_fn(|i| v[i])
}
