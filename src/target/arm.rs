//! The Manutec r2 as a plant of the simulated target: the control signal
//! interface in joint space of the paper's Fig. 1 (task-space increments,
//! already rotated into base by the core, through the inverse Jacobian into
//! joint increments that are summed into q_cor; q_des = q_pln + q_cor with
//! velocity and acceleration feed-forward), the joint dynamics of
//! [`crate::sim::manutec`], and the tool tip's contact with the world.
//!
//! Nothing here allocates per cycle.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::TargetFault;
use crate::control::Six;
use crate::robot::load::ToolLoad;
use crate::robot::manutec::{IkError, Kinematics, Singularity};
use crate::robot::{pose_of, six_of};
use crate::sim::manutec::{Arm, ArmFault, ArmParams, JointCommand};
use crate::sim::world::World;

/// The arm with its joint-space summation of corrections.
#[derive(Clone, Debug)]
pub struct ArmPlant {
    arm: Arm,
    kinematics: Kinematics,
    cycle: f64,
    q_pln: Vector6<f64>,
    q_cor: Vector6<f64>,
    q_des: Vector6<f64>,
    qd_des: Vector6<f64>,
    /// Force the tool tip exerts on the world now (base).
    tip_force: Vector3<f64>,
    /// The true load, as the wrist sensor feels it (flange frame).
    load: ToolLoad,
}

fn six(v: &Vector6<f64>) -> [f64; 6] {
    core::array::from_fn(|i| v[i])
}

impl ArmPlant {
    /// The arm at its home pose with a load of `load` kg, its centre of
    /// mass at `load_com` in the flange frame (m; `None`: where the r3
    /// models put it, 0.25 m beyond the wrist centre on the axis of joint 6).
    pub fn new(cycle: f64, load: f64, load_com: Option<[f64; 3]>) -> ArmPlant {
        let flange = Kinematics::manutec_r2().geometry.flange;
        let mut params = match load_com {
            None => ArmParams::r3().with_load(load),
            Some([x, y, z]) => ArmParams::r3().with_load_at(load, Vector3::new(x, y, z + flange)),
        };
        params.cycle = cycle;
        let com = params.load_centre - Vector3::new(0.0, 0.0, params.kinematics.geometry.flange);
        let arm = Arm::new(&params);
        let q = params.q_initial;
        ArmPlant {
            kinematics: params.kinematics,
            arm,
            cycle,
            q_pln: q,
            q_cor: Vector6::zeros(),
            q_des: q,
            qd_des: Vector6::zeros(),
            tip_force: Vector3::zeros(),
            load: ToolLoad {
                mass: params.load_mass,
                com,
            },
        }
    }

    /// The tool tip in the flange frame (m): where the wrist sensor's
    /// readings are referred to.
    pub fn tip_in_flange(&self) -> [f64; 3] {
        [0.0, 0.0, self.kinematics.geometry.tool]
    }

    /// The weight of the true load as the wrist sensor reads it (base, at
    /// the tool tip) and the rotation of the flange frame into base, from
    /// the link angles.
    pub fn load_on_sensor(&self) -> ([f64; 6], Matrix3<f64>) {
        let rotation = self
            .arm
            .tool_pose()
            .rotation
            .to_rotation_matrix()
            .into_inner();
        if self.load.is_none() {
            return ([0.0; 6], rotation);
        }
        let tip = Vector3::from(self.tip_in_flange());
        (self.load.wrench_in_base(&rotation, &tip), rotation)
    }

    /// The arm's kinematics.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kinematics
    }

    /// The planned joints now.
    pub fn q_pln(&self) -> [f64; 6] {
        six(&self.q_pln)
    }

    /// Advances one cycle towards the plan (joints, or a pose solved by
    /// inverse kinematics near the last plan) plus the summed correction.
    pub fn step(
        &mut self,
        plan: &Six,
        plan_joints: Option<&[f64; 6]>,
        increment: &Six,
        world: &World,
    ) -> Result<(), TargetFault> {
        self.q_pln = match plan_joints {
            Some(q) => Vector6::from_column_slice(q),
            None => self
                .kinematics
                .ik(&pose_of(plan), &self.q_pln)
                .map_err(ik_fault)?,
        };
        let twist = Vector6::from_column_slice(increment);
        if twist.iter().any(|v| *v != 0.0) {
            let dq = self
                .kinematics
                .twist_to_joint(&self.q_des, &twist)
                .map_err(|s| TargetFault::Singular(singular_name(s)))?;
            self.q_cor += dq;
        }
        let q_des = self.q_pln + self.q_cor;
        let qd_des = (q_des - self.q_des) / self.cycle;
        let qdd_des = (qd_des - self.qd_des) / self.cycle;
        self.q_des = q_des;
        self.qd_des = qd_des;
        let wrench_on_tool = Vector6::new(
            -self.tip_force[0],
            -self.tip_force[1],
            -self.tip_force[2],
            0.0,
            0.0,
            0.0,
        );
        self.arm
            .step(
                &JointCommand {
                    q_des,
                    qd_des,
                    qdd_des,
                },
                &wrench_on_tool,
            )
            .map_err(|f| match f {
                ArmFault::JointLimit { joint, q } => TargetFault::JointLimit {
                    joint: joint + 1,
                    value: q,
                },
                ArmFault::NonFiniteInput | ArmFault::Diverged => TargetFault::Diverged,
            })?;
        let tip = self.arm.tool_pose().translation.vector;
        let velocity = self.tip_velocity();
        self.tip_force = world.tip_force(&tip, &velocity);
        Ok(())
    }

    fn tip_velocity(&self) -> Vector3<f64> {
        let v = self.kinematics.jacobian(&self.arm.q()) * self.arm.qd();
        Vector3::new(v[0], v[1], v[2])
    }

    /// The wrench the tool exerts on the world, at the tool tip, in base.
    pub fn wrench(&self) -> Six {
        [
            self.tip_force[0],
            self.tip_force[1],
            self.tip_force[2],
            0.0,
            0.0,
            0.0,
        ]
    }

    /// The tool tip and its z axis, for the distance sensor.
    pub fn tool_ray(&self) -> (Vector3<f64>, Vector3<f64>) {
        let pose = self.arm.tool_pose();
        (pose.translation.vector, pose.rotation * Vector3::z())
    }

    /// Actual tool pose, set point pose, and the position loop error
    /// J (q_des - q_measured) of section 7, all in base.
    pub fn poses(&self) -> (Six, Six, Six) {
        let q = self.arm.q();
        let error = self.kinematics.jacobian(&q) * self.arm.servo_error();
        (
            six_of(&self.arm.tool_pose()),
            six_of(&self.kinematics.fk(&self.q_des)),
            six(&error),
        )
    }

    /// Joint set points and measured joint angles.
    pub fn joints(&self) -> ([f64; 6], [f64; 6]) {
        (six(&self.q_des), six(&self.arm.q_measured()))
    }

    /// Takes the correction into the plan; returns the new planned pose and joints.
    pub fn fold(&mut self) -> (Six, [f64; 6]) {
        self.q_pln += self.q_cor;
        self.q_cor = Vector6::zeros();
        (six_of(&self.kinematics.fk(&self.q_pln)), six(&self.q_pln))
    }
}

fn ik_fault(e: IkError) -> TargetFault {
    match e {
        IkError::Unreachable | IkError::OutOfLimits | IkError::NotFinite => {
            TargetFault::Unreachable
        }
        IkError::Singular(s) => TargetFault::Singular(singular_name(s)),
    }
}

fn singular_name(s: Singularity) -> &'static str {
    match s {
        Singularity::Wrist => "wrist",
        Singularity::Elbow => "elbow",
        Singularity::Shoulder => "shoulder",
    }
}
