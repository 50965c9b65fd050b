//! The Manutec r2 as a plant of the simulated target: its joint servos take
//! the joint set points of the controller side's joint-space interface
//! (`crate::runtime::joint`, the paper's Fig. 1), the joint dynamics of
//! [`crate::sim::manutec`], and the tool tip's contact with the world: a
//! point or a sphere tip, whose contact wrench (forces and the torques of
//! the contact forces about the tool tip, plus rotational springs) acts on
//! the arm and is what the wrist sensor measures.
//!
//! Nothing here allocates per cycle.

use nalgebra::{Isometry3, Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::control::Six;
use crate::robot::load::ToolLoad;
use crate::robot::manutec::Kinematics;
use crate::robot::six_of;
use crate::sim::manutec::{Arm, ArmFault, ArmParams, ContactWrench, JointCommand};
use crate::sim::world::{Tool, World};
use crate::target::{SetPoints, TargetFault};

/// The simulated arm and its tool.
#[derive(Clone, Debug)]
pub struct ArmPlant {
    arm: Arm,
    kinematics: Kinematics,
    cycle: f64,
    /// The joint set points of the last cycle.
    q_des: Vector6<f64>,
    /// Wrench the tool exerts on the world now: force and torque about
    /// the tool tip, in base.
    contact: Vector6<f64>,
    /// Radius of a sphere tip (m), 0 for a point.
    tip_radius: f64,
    /// The tool's orientation at the start, from which rotational springs
    /// measure the tool's rotation.
    start_rotation: UnitQuaternion<f64>,
    /// The true load, as the wrist sensor feels it (flange frame).
    load: ToolLoad,
    /// An injected drive fault: joint (0-based) whose drive holds this
    /// angle instead of following its set point.
    stuck: Option<(usize, f64)>,
    /// The arm's kinematic state as the last cycle left it.
    now: Now,
    /// A contact too stiff for the sub-step was reported: not again.
    too_stiff_reported: bool,
    /// Where the arm's contacts were last found within its sub-step's
    /// limit, and their stiffnesses' signature (`ArmPlant::too_stiff`).
    stiffness_checked: Option<(Vector6<f64>, f64)>,
}

pub use crate::target::FOLLOWED;

/// What the cycle, the sensors and the trace read of the arm between two
/// cycles, computed once when a cycle ends: the Jacobian and the tool's
/// pose at the link angles, and the tool as the world sees it.
#[derive(Clone, Copy, Debug)]
struct Now {
    jacobian: Matrix6<f64>,
    pose: Isometry3<f64>,
    tool: Tool,
}

/// The tool's contact within a cycle: the tool moved from its pose at the
/// cycle's start (`start`, the links at `q_start`) by the Jacobian times
/// the joints' motion since, and the world's wrench on it there.
struct ToolContact<'a> {
    jacobian: Matrix6<f64>,
    q_start: Vector6<f64>,
    start: Tool,
    world: &'a World,
    time: f64,
}

impl ContactWrench for ToolContact<'_> {
    #[inline(always)]
    fn wrench_at(&mut self, q: &Vector6<f64>, qd: &Vector6<f64>) -> Vector6<f64> {
        let (jacobian, start) = (&self.jacobian, &self.start);
        let moved = jacobian * (q - self.q_start);
        // the rows of the tip's linear velocity only
        let velocity = jacobian.fixed_rows::<3>(0) * qd;
        let turned = Vector3::new(moved[3], moved[4], moved[5]);
        let tool = Tool {
            tip: start.tip + Vector3::new(moved[0], moved[1], moved[2]),
            z_axis: (start.z_axis + turned.cross(&start.z_axis)).normalize(),
            rotation: start.rotation + turned,
            velocity: Vector3::new(velocity[0], velocity[1], velocity[2]),
            radius: start.radius,
        };
        -Vector6::from_column_slice(&self.world.tool_wrench(&tool, self.time))
    }
}

fn six(v: &Vector6<f64>) -> [f64; 6] {
    core::array::from_fn(|i| v[i])
}

impl ArmPlant {
    /// The arm at its home pose with a load of `load` kg, its centre of
    /// mass at `load_com` in the flange frame (m; `None`: where the r3
    /// models put it, 0.25 m beyond the wrist centre on the axis of joint 6),
    /// its joints' friction scaled by `friction` (1: the r3's figures).
    pub fn new(cycle: f64, load: f64, load_com: Option<[f64; 3]>, friction: f64) -> ArmPlant {
        let flange = Kinematics::manutec_r2().geometry.flange;
        let mut params = match load_com {
            None => ArmParams::r3().with_load(load),
            Some([x, y, z]) => ArmParams::r3().with_load_at(load, Vector3::new(x, y, z + flange)),
        };
        params.cycle = cycle;
        let params = params.with_friction_scaled(friction);
        let com = params.load_centre - Vector3::new(0.0, 0.0, params.kinematics.geometry.flange);
        let arm = Arm::new(&params);
        let q = params.q_initial;
        let start_rotation = params.kinematics.fk(&q).rotation;
        ArmPlant {
            kinematics: params.kinematics,
            arm,
            cycle,
            q_des: q,
            contact: Vector6::zeros(),
            tip_radius: 0.0,
            start_rotation,
            load: ToolLoad {
                mass: params.load_mass,
                com,
            },
            stuck: None,
            too_stiff_reported: false,
            stiffness_checked: None,
            now: Now {
                jacobian: Matrix6::zeros(),
                pose: Isometry3::identity(),
                tool: Tool {
                    tip: Vector3::zeros(),
                    z_axis: Vector3::z(),
                    rotation: Vector3::zeros(),
                    velocity: Vector3::zeros(),
                    radius: 0.0,
                },
            },
        }
        .with_now()
    }

    /// The same with [`Now`] computed from the arm as it is.
    fn with_now(mut self) -> ArmPlant {
        self.now = self.measure_now();
        self
    }

    /// The Jacobian, the tool pose and the tool at the arm's link angles.
    fn measure_now(&self) -> Now {
        // the arm's chain at its link angles: the same values as
        // `self.kinematics.jacobian(&q)` and `fk(&q)`
        let jacobian = *self.arm.jacobian();
        let pose = self.arm.tool_pose();
        // the rows of the tip's linear velocity only
        let v = jacobian.fixed_rows::<3>(0) * self.arm.qd();
        let tool = Tool {
            tip: pose.translation.vector,
            z_axis: pose.rotation * Vector3::z(),
            rotation: (pose.rotation * self.start_rotation.inverse()).scaled_axis(),
            velocity: Vector3::new(v[0], v[1], v[2]),
            radius: self.tip_radius,
        };
        Now {
            jacobian,
            pose,
            tool,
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
        let rotation = self.now.pose.rotation.to_rotation_matrix().into_inner();
        if self.load.is_none() {
            return ([0.0; 6], rotation);
        }
        let tip = Vector3::from(self.tip_in_flange());
        (self.load.wrench_in_base(&rotation, &tip), rotation)
    }

    /// The same arm with a sphere tip of radius `radius` (m) ending at the
    /// tool tip (see [`Tool`]).
    pub fn with_tip_radius(mut self, radius: f64) -> ArmPlant {
        self.tip_radius = radius;
        self.with_now()
    }

    /// The arm's kinematics.
    pub fn kinematics(&self) -> &Kinematics {
        &self.kinematics
    }

    /// Cycles the arm has simulated.
    pub fn cycles(&self) -> u64 {
        self.arm.cycles()
    }

    /// Advances one cycle towards the joint set points.
    pub fn step(&mut self, set_points: &SetPoints, world: &World) -> Result<(), TargetFault> {
        let SetPoints {
            q_des,
            qd_des,
            qdd_des,
        } = *set_points;
        if !world.objects.is_empty() && !self.too_stiff_reported {
            if let Some(fault) = self.too_stiff(world) {
                // refused before the arm moves into it
                self.too_stiff_reported = true;
                return Err(fault);
            }
        }
        self.q_des = q_des;
        // The contact follows the tool within the cycle: at every sub-step
        // the tool is moved from its pose at the cycle's start by the
        // Jacobian times the joints' motion since (exact to first order over
        // 2 ms), and the world's wrench taken there. Held over the cycle
        // instead, a plane of 3e5 N/m rippled and one of 1e6 N/m bounced
        // between 28 and 255 N on the arm holding position.
        let q_start = self.arm.q();
        let Now {
            jacobian,
            tool: start,
            ..
        } = self.now;
        let time = (self.arm.cycles() + 1) as f64 * self.cycle;
        let contact_at = ToolContact {
            jacobian,
            q_start,
            start,
            world,
            time,
        };
        let mut command = JointCommand {
            q_des,
            qd_des,
            qdd_des,
        };
        if let Some((j, held)) = self.stuck {
            // a brake or drive fault: the joint holds, whatever its set point
            command.q_des[j] = held;
            command.qd_des[j] = 0.0;
            command.qdd_des[j] = 0.0;
        }
        let stepped = self.arm.step_in_contact(&command, contact_at);
        self.now = self.measure_now();
        stepped.map_err(|f| match f {
            ArmFault::JointLimit { joint, q } => TargetFault::JointLimit {
                joint: joint + 1,
                value: q,
            },
            ArmFault::NonFiniteInput | ArmFault::Diverged => TargetFault::Diverged,
        })?;
        let time = self.arm.cycles() as f64 * self.cycle;
        self.contact = Vector6::from_column_slice(&world.tool_wrench(&self.now.tool, time));
        Ok(())
    }

    /// A contact the tool touches, or will within about two cycles at its
    /// speed (a rotational spring: within 0.02 rad), that is stiffer than the arm's sub-step resolves: one that
    /// would oscillate against the arm's inertia along it faster than
    /// [`FOLLOWED`] radians a sub-step (`sqrt(k g^T M^-1 g) h`, `g` the
    /// joint torques of its unit force), past which the sub-steps bounce
    /// on it, and then diverge. The r2 resolves about 2e8 N/m along the
    /// tool pointing down onto a table at (600, 0, 400) mm.
    fn too_stiff(&mut self, world: &World) -> Option<TargetFault> {
        let tool = &self.now.tool;
        // (a rotational spring: within 0.02 rad, two cycles at 5 rad/s)
        let gaps = [2.0 * tool.velocity.norm() * self.cycle + 1e-4, 0.02];
        let (mut near, mut signature) = (false, 0.0);
        world.stiffness_near(tool, gaps, |s| {
            near = true;
            signature += (s.object + 1) as f64 * s.stiffness;
        });
        if !near {
            self.stiffness_checked = None;
            return None;
        }
        let q = self.arm.q();
        if let Some((at, checked)) = self.stiffness_checked {
            // the same contacts, the arm within 0.005 rad of where they
            // were found within the limit: its inertia along them the same
            // to within a per cent
            if checked == signature && (q - at).amax() < 0.005 {
                return None;
            }
        }
        let jacobian = &self.now.jacobian;
        let h = self.arm.sub_step();
        let mut fault = None;
        world.stiffness_near(tool, gaps, |s| {
            let unit = if s.rotational {
                Vector6::new(
                    0.0,
                    0.0,
                    0.0,
                    s.direction[0],
                    s.direction[1],
                    s.direction[2],
                )
            } else {
                let moment = s.lever.cross(&s.direction);
                let d = s.direction;
                Vector6::new(d[0], d[1], d[2], moment[0], moment[1], moment[2])
            };
            let mobility = self.arm.mobility(&(jacobian.transpose() * unit));
            let limit = FOLLOWED * FOLLOWED / (h * h * mobility);
            if s.stiffness > limit && fault.is_none() {
                fault = Some(TargetFault::ContactTooStiff {
                    object: s.object,
                    stiffness: s.stiffness,
                    limit,
                    sub_step: h,
                    rotational: s.rotational,
                });
            }
        });
        self.stiffness_checked = fault.is_none().then_some((q, signature));
        fault
    }

    /// The wrench the tool exerts on the world, in base, the torque about
    /// the tool tip: what the wrist sensor's reading becomes once it is
    /// transformed to the tool centre point, as the controller uses it.
    pub fn wrench(&self) -> Six {
        six(&self.contact)
    }

    /// The same wrench as the wrist sensor itself sees it: about the
    /// flange (the sensor's origin), in the flange's frame (parallel to the
    /// tool's): force R^T f, torque R^T (tau_tip + (tip - flange) x f).
    pub fn sensor_wrench(&self) -> Six {
        let q = self.arm.q();
        let tip = self.now.pose;
        let flange = self.kinematics.flange(&q);
        let force = self.contact.fixed_rows::<3>(0).into_owned();
        let torque = self.contact.fixed_rows::<3>(3).into_owned()
            + (tip.translation.vector - flange.translation.vector).cross(&force);
        let back = flange.rotation.inverse();
        let (f, t) = (back * force, back * torque);
        [f[0], f[1], f[2], t[0], t[1], t[2]]
    }

    /// The tool tip and its z axis, for the distance sensor.
    pub fn tool_ray(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.now.tool.tip, self.now.tool.z_axis)
    }

    /// Actual tool pose, set point pose, and the position loop error
    /// J (q_des - q_measured) of section 7, all in base.
    pub fn poses(&self) -> (Six, Six, Six) {
        let error = self.now.jacobian * self.arm.servo_error();
        (
            six_of(&self.now.pose),
            six_of(&self.kinematics.fk(&self.q_des)),
            six(&error),
        )
    }

    /// Joint set points and measured joint angles.
    pub fn joints(&self) -> ([f64; 6], [f64; 6]) {
        (six(&self.q_des), six(&self.arm.q_measured()))
    }

    /// The link-side joint angles (rad).
    pub fn link_angles(&self) -> [f64; 6] {
        six(&self.arm.q())
    }

    /// Makes joint `joint` (0-based) stop following its set point, holding
    /// its present angle (`Some`), or follow it again (`None`): an injected
    /// drive fault.
    pub fn set_stuck(&mut self, joint: Option<usize>) {
        self.stuck = match (joint, self.stuck) {
            (Some(j), Some((k, q))) if j == k => Some((k, q)),
            (Some(j), _) => Some((j, self.arm.q_measured()[j])),
            (None, _) => None,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::world::{ContactLaw, Object, Shape, Vibration};

    /// A frictionless linear table of `stiffness` at height `z`, facing up.
    fn table(z: f64, stiffness: f64) -> World {
        World {
            objects: vec![Object {
                name: None,
                shape: Shape::Plane {
                    point: Vector3::new(0.0, 0.0, z),
                    normal: Vector3::z(),
                    stiffness,
                    friction: 0.0,
                    law: ContactLaw::LINEAR,
                    vibration: Vibration::NONE,
                },
            }],
        }
    }

    /// The set points that hold `arm` where it is commanded.
    fn hold(arm: &ArmPlant) -> SetPoints {
        SetPoints {
            q_des: arm.q_des,
            ..SetPoints::default()
        }
    }

    /// The arm at home (tool horizontal along +x, so R = Ry(90 deg)) with a
    /// 1000 N/m table placed 1 mm above the lowest point of the tip, held
    /// for one cycle.
    fn pressed(radius: f64) -> ArmPlant {
        let mut arm = ArmPlant::new(0.002, 0.0, None, 1.0).with_tip_radius(radius);
        let (tip, z_axis) = arm.tool_ray();
        assert!((z_axis - Vector3::x()).amax() < 1e-3, "{z_axis}");
        let lowest = tip[2] - radius;
        arm.step(&hold(&arm), &table(lowest + 0.001, 1000.0))
            .expect("holds");
        arm
    }

    fn close(actual: &Six, expected: &Six) {
        for (a, e) in actual.iter().zip(expected) {
            assert!((a - e).abs() < 2e-3, "{actual:?} vs {expected:?}");
        }
    }

    /// Point tip: 1 N down on the table at the tip, no torque about the tip;
    /// at the flange 0.2 m behind it the torque is 0.2 m x (0, 0, -1 N) with
    /// the lever along +x: (0, 0.2, 0) Nm. In the sensor frame (R^T =
    /// Ry(-90 deg): base z -> sensor -x, base y -> sensor y) the force is
    /// (1, 0, 0) N and the torque (0, 0.2, 0) Nm.
    #[test]
    fn point_tip_torque_is_zero_at_the_tip_and_the_lever_at_the_sensor() {
        let arm = pressed(0.0);
        close(&arm.wrench(), &[0.0, 0.0, -1.0, 0.0, 0.0, 0.0]);
        assert_eq!(&arm.wrench()[3..], &[0.0; 3]);
        close(&arm.sensor_wrench(), &[1.0, 0.0, 0.0, 0.0, 0.2, 0.0]);
    }

    /// Sphere tip of 10 mm: the contact point is r behind the tip along the
    /// tool and r below it, lever (-0.01, 0, -0.01) m; with f = (0, 0, -1 N)
    /// the torque about the tip is (ly fz - lz fy, lz fx - lx fz, lx fy -
    /// ly fx) = (0, -0.01, 0) Nm; at the flange add 0.2 m x f = (0, 0.2, 0):
    /// (0, 0.19, 0) Nm, the same in the sensor frame.
    #[test]
    fn sphere_tip_torque_has_the_lever_to_the_contact_point() {
        let arm = pressed(0.010);
        close(&arm.wrench(), &[0.0, 0.0, -1.0, 0.0, -0.01, 0.0]);
        close(&arm.sensor_wrench(), &[1.0, 0.0, 0.0, 0.0, 0.19, 0.0]);
    }

    /// The arm at home, without friction, at `substeps` a cycle, held with
    /// its tip 0.1 mm into a plane of `stiffness` for 1.5 s, the guard on or
    /// off: the normal force's least and largest value over the last 0.5 s,
    /// or the guard's fault.
    fn held_into(stiffness: f64, guard: bool, substeps: usize) -> Result<(f64, f64), TargetFault> {
        let mut arm = ArmPlant::new(0.002, 0.0, None, 0.0);
        arm.arm = Arm::new(&ArmParams {
            substeps,
            ..*arm.arm.params()
        });
        arm.too_stiff_reported = !guard;
        let (tip, _) = arm.tool_ray();
        let (world, hold) = (table(tip[2] + 1e-4, stiffness), hold(&arm));
        let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 0..750 {
            arm.step(&hold, &world)?;
            if k >= 500 {
                let f = -arm.wrench()[2];
                (low, high) = (low.min(f), high.max(f));
            }
        }
        Ok((low, high))
    }

    /// The guard's limit is about where the sub-steps stop following a
    /// stiff contact: frictionless, held 0.1 mm into a plane, the arm at
    /// eight sub-steps a cycle holds the force of the arm at 64 (whose
    /// sub-step resolves contacts 64 times as stiff) below the limit, and
    /// bounces past it (the guard off); the guard stops the arm before the
    /// first cycle of a contact past its limit.
    #[test]
    fn a_contact_past_the_sub_steps_limit_is_refused_where_it_stops_being_followed() {
        let limit = match held_into(1e12, true, 8) {
            Err(TargetFault::ContactTooStiff {
                limit,
                stiffness,
                sub_step,
                ..
            }) => {
                assert_eq!((stiffness, sub_step), (1e12, 0.00025));
                limit
            }
            other => panic!("{other:?}"),
        };
        assert!((5e7..5e8).contains(&limit), "{limit}");
        let (low, high) = held_into(0.9 * limit, true, 8).unwrap();
        let (low_64, high_64) = held_into(0.9 * limit, false, 64).unwrap();
        println!(
            "limit {limit:.3e} N/m; at 0.9: {low:.3} .. {high:.3} N, at 64 sub-steps {low_64:.3} .. {high_64:.3} N"
        );
        assert!(low > 30.0, "{low} N");
        assert!((low - low_64).abs() < 0.05 && (high - high_64).abs() < 0.05);
        let (low, high) = held_into(1.5 * limit, false, 8).unwrap();
        let (low_64, high_64) = held_into(1.5 * limit, false, 64).unwrap();
        println!("at 1.5: {low:.3} .. {high:.3} N, at 64 sub-steps {low_64:.3} .. {high_64:.3} N");
        assert!(high_64 - low_64 < 0.2, "{low_64} .. {high_64} N");
        assert!(high - low > 10.0, "{low} .. {high} N");
        assert!(matches!(
            held_into(1.01 * limit, true, 8),
            Err(TargetFault::ContactTooStiff { .. })
        ));
    }
}
