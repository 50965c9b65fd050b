//! Forward kinematics and the geometric Jacobian of the simulated Manutec r2.
//!
//! No kinematic data of the r2 is public; the figures are those of its
//! documented sibling, the Manutec r3 (DFVLR model, Otter & Türk 1988, as in
//! the RobotR3 example of the Modelica Standard Library), see
//! `docs/manutec.md`. In the Modelica frame (+y up) the chain is
//! `Ry(q1) Rx(q2) Ty(0.5) Rx(q3) Ry(q4) Ty(0.73) Rx(q5) Ry(q6) Ty(tool)`.
//!
//! fprog's base frame has z up and x forward: Modelica (x, y, z) become base
//! (y, z, x), so the chain reads
//! `Tz(h) Rz(q1) Ry(q2) Tz(0.5) Ry(q3) Rz(q4) Tz(0.73) Ry(q5) Rz(q6) Tz(f + t)`.
//! At q = 0 the arm points straight up and the tool frame is parallel to base;
//! a positive q2, q3 or q5 tilts the arm forward (towards +x).
//!
//! Figures of the r3: upper arm 0.5 m, elbow to wrist centre 0.73 m, the
//! spherical wrist, the ranges of joints 1-3. Chosen here (not published):
//! shoulder height h = 0.7 m above the base origin on the floor, flange
//! f = 0.1 m beyond the wrist centre, tool length t = 0.2 m from flange to tool
//! tip, ranges of joints 4-6 (±270°, ±120°, ±270°). With these, the tool
//! pointing straight down at (600 mm, -100..+100 mm, 400 mm) is reached with
//! the elbow bent by about 124° and q5 about 48°, far from every singularity,
//! and the stdlib's home `joints(0, -30, 60, 0, 60, 0) deg` (tool horizontal,
//! pointing forward) is clear of them too.
//!
//! Invariants: the tool frame's z axis is the axis of joint 6, pointing out of
//! the flange; all poses are of the tool tip (or flange) in base, metres and
//! radians; twists and Jacobian rows are `[v; w]` in base.

mod ik;
mod singular;

pub use ik::{IkError, IK_SINGULAR_TOLERANCE};
pub use singular::{Singularity, SINGULAR_TOLERANCE};

use crate::math;
use nalgebra::{
    Isometry3, Matrix3, Matrix6, Point3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6,
};

/// The range of one joint, radians, `min < max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRange {
    /// Lower limit (rad).
    pub min: f64,
    /// Upper limit (rad).
    pub max: f64,
}

impl JointRange {
    /// A symmetric range `±limit` given in degrees.
    pub fn symmetric_deg(limit: f64) -> Self {
        let limit = limit.to_radians();
        Self {
            min: -limit,
            max: limit,
        }
    }

    /// Whether `q` (rad) lies within the range, bounds included.
    pub fn contains(&self, q: f64) -> bool {
        q >= self.min && q <= self.max
    }
}

/// Lengths and joint ranges of the arm (metres, radians).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    /// Height of the shoulder (intersection of axes 1 and 2) above the base origin.
    pub shoulder_height: f64,
    /// Shoulder to elbow, along the upper arm (r3: 0.5 m).
    pub upper_arm: f64,
    /// Elbow to wrist centre, along the forearm (r3: 0.73 m).
    pub forearm: f64,
    /// Wrist centre to flange, along axis 6 (chosen: 0.1 m).
    pub flange: f64,
    /// Flange to tool tip, along axis 6 (chosen: 0.2 m).
    pub tool: f64,
    /// Ranges of joints 1-6.
    pub limits: [JointRange; 6],
}

impl Geometry {
    /// The r2 as simulated: the r3's lengths and ranges of joints 1-3, and the
    /// choices documented in the module header.
    pub fn manutec_r2() -> Self {
        Self {
            shoulder_height: 0.7,
            upper_arm: 0.5,
            forearm: 0.73,
            flange: 0.1,
            tool: 0.2,
            limits: [
                JointRange::symmetric_deg(170.0),
                JointRange::symmetric_deg(115.0),
                JointRange::symmetric_deg(164.0),
                JointRange::symmetric_deg(270.0),
                JointRange::symmetric_deg(120.0),
                JointRange::symmetric_deg(270.0),
            ],
        }
    }

    /// Whether every joint of `q` lies within its range.
    pub fn within_limits(&self, q: &Vector6<f64>) -> bool {
        self.limits
            .iter()
            .zip(q.iter())
            .all(|(range, &qi)| range.contains(qi))
    }

    /// Wrist centre to tool tip (m).
    pub fn wrist_to_tip(&self) -> f64 {
        self.flange + self.tool
    }
}

/// The stdlib's home pose `joints(0, -30, 60, 0, 60, 0) deg` in radians: tool
/// horizontal and pointing forward (+x), wrist centre 1.07 m above the shoulder.
pub fn home() -> Vector6<f64> {
    Vector6::new(0.0, -30.0, 60.0, 0.0, 60.0, 0.0).map(f64::to_radians)
}

/// `(sin, cos)` of each of the six joint angles: what a chain is computed
/// from.
pub type JointSinCos = [(f64, f64); 6];

/// The [`JointSinCos`] of the joint vector `q` (rad).
pub fn sin_cos(q: &Vector6<f64>) -> JointSinCos {
    core::array::from_fn(|i| math::sin_cos(q[i]))
}

/// Every joint's axis, a point on it, and each link's orientation, in base,
/// for one joint vector: the common ground of kinematics and dynamics.
#[derive(Clone, Copy, Debug)]
pub struct Chain {
    /// Unit axis of joint i in base.
    pub axes: [Vector3<f64>; 6],
    /// A point on the axis of joint i (shoulder, shoulder, elbow, elbow, wrist centre, wrist centre).
    pub origins: [Point3<f64>; 6],
    /// Orientation in base of link i (the body moved by joint i).
    pub rotations: [Rotation3<f64>; 6],
    /// Wrist centre (intersection of axes 4-6).
    pub wrist_centre: Point3<f64>,
    /// Tool tip.
    pub tip: Point3<f64>,
}

/// Kinematics of one arm: its geometry and the functions of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// The lengths and ranges used.
    pub geometry: Geometry,
}

impl Kinematics {
    /// Kinematics of the simulated Manutec r2 ([`Geometry::manutec_r2`]).
    pub fn manutec_r2() -> Self {
        Self::new(Geometry::manutec_r2())
    }

    /// Kinematics of an arm of this layout with the given geometry.
    pub fn new(geometry: Geometry) -> Self {
        Self { geometry }
    }

    /// Axes, points and link orientations for the joint vector `q` (rad).
    ///
    /// Each link's rotation is the previous one turned about its own y or z
    /// axis, written out for that axis: the same products as the general
    /// 3x3 ones with the terms that are exact zeros left out, so the result
    /// is bit for bit that of composing `Rotation3::from_axis_angle`s.
    pub fn chain(&self, q: &Vector6<f64>) -> Chain {
        self.chain_of(&sin_cos(q))
    }

    /// [`Kinematics::chain`] from the joint angles' [`sin_cos`].
    fn chain_of(&self, sin_cos: &JointSinCos) -> Chain {
        let g = &self.geometry;
        let [c1, c2, c3, c4, c5, c6] = *sin_cos;
        let shoulder = Point3::new(0.0, 0.0, g.shoulder_height);
        let r1 = Matrix3::new(c1.1, -c1.0, 0.0, c1.0, c1.1, 0.0, 0.0, 0.0, 1.0);
        let r2 = turn_y(&r1, c2);
        let elbow = shoulder + r2.column(2) * g.upper_arm;
        let r3 = turn_y(&r2, c3);
        let r4 = turn_z(&r3, c4);
        let wrist_centre = elbow + r4.column(2) * g.forearm;
        let r5 = turn_y(&r4, c5);
        let r6 = turn_z(&r5, c6);
        let tip = wrist_centre + r6.column(2) * g.wrist_to_tip();
        Chain {
            axes: [
                Vector3::z(),
                r1.column(1).into_owned(),
                r2.column(1).into_owned(),
                r3.column(2).into_owned(),
                r4.column(1).into_owned(),
                r5.column(2).into_owned(),
            ],
            origins: [shoulder, shoulder, elbow, elbow, wrist_centre, wrist_centre],
            rotations: [r1, r2, r3, r4, r5, r6].map(Rotation3::from_matrix_unchecked),
            wrist_centre,
            tip,
        }
    }

    /// Pose of the tool tip in base (tool z along axis 6, out of the flange).
    pub fn fk(&self, q: &Vector6<f64>) -> Isometry3<f64> {
        tip_pose(&self.chain(q))
    }

    /// Pose of the flange in base (same orientation as the tool).
    pub fn flange(&self, q: &Vector6<f64>) -> Isometry3<f64> {
        let chain = self.chain(q);
        let flange =
            chain.wrist_centre + chain.rotations[5] * Vector3::new(0.0, 0.0, self.geometry.flange);
        pose(flange, &chain.rotations[5])
    }

    /// Geometric Jacobian of the tool tip in base: rows `[v; w]` (m/s, rad/s)
    /// per unit joint velocity (rad/s); column i is `[z_i x (tip - o_i); z_i]`.
    pub fn jacobian(&self, q: &Vector6<f64>) -> Matrix6<f64> {
        jacobian_of(&self.chain(q))
    }
}

/// The tool tip's pose from an already computed chain (what
/// [`Kinematics::fk`] gives at its joint angles).
pub fn tip_pose(chain: &Chain) -> Isometry3<f64> {
    pose(chain.tip, &chain.rotations[5])
}

/// The tool tip's geometric Jacobian from an already computed chain.
pub fn jacobian_of(chain: &Chain) -> Matrix6<f64> {
    let mut jacobian = Matrix6::zeros();
    for (i, (axis, origin)) in chain.axes.iter().zip(chain.origins.iter()).enumerate() {
        let v = axis.cross(&(chain.tip - origin));
        jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        jacobian.fixed_view_mut::<3, 1>(3, i).copy_from(axis);
    }
    jacobian
}

/// `r Ry(angle)` for `(sin, cos)` of the angle: columns `c0 cos - c2 sin`,
/// `c1`, `c0 sin + c2 cos`.
fn turn_y(r: &Matrix3<f64>, (sin, cos): (f64, f64)) -> Matrix3<f64> {
    let (c0, c1, c2) = (r.column(0), r.column(1), r.column(2));
    Matrix3::from_columns(&[c0 * cos + c2 * -sin, c1.into_owned(), c0 * sin + c2 * cos])
}

/// `r Rz(angle)` for `(sin, cos)` of the angle: columns `c0 cos + c1 sin`,
/// `c1 cos - c0 sin`, `c2`.
fn turn_z(r: &Matrix3<f64>, (sin, cos): (f64, f64)) -> Matrix3<f64> {
    let (c0, c1, c2) = (r.column(0), r.column(1), r.column(2));
    Matrix3::from_columns(&[c0 * cos + c1 * sin, c0 * -sin + c1 * cos, c2.into_owned()])
}

fn pose(position: Point3<f64>, rotation: &Rotation3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(position.coords),
        UnitQuaternion::from_rotation_matrix(rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chain as the general products of `Rotation3::from_axis_angle`s.
    fn composed(kin: &Kinematics, q: &Vector6<f64>) -> Chain {
        let g = &kin.geometry;
        let (y, z) = (Vector3::y_axis(), Vector3::z_axis());
        let shoulder = Point3::new(0.0, 0.0, g.shoulder_height);
        let r1 = Rotation3::from_axis_angle(&z, q[0]);
        let r2 = r1 * Rotation3::from_axis_angle(&y, q[1]);
        let elbow = shoulder + r2 * Vector3::new(0.0, 0.0, g.upper_arm);
        let r3 = r2 * Rotation3::from_axis_angle(&y, q[2]);
        let r4 = r3 * Rotation3::from_axis_angle(&z, q[3]);
        let wrist_centre = elbow + r4 * Vector3::new(0.0, 0.0, g.forearm);
        let r5 = r4 * Rotation3::from_axis_angle(&y, q[4]);
        let r6 = r5 * Rotation3::from_axis_angle(&z, q[5]);
        let tip = wrist_centre + r6 * Vector3::new(0.0, 0.0, g.wrist_to_tip());
        Chain {
            axes: [
                z.into_inner(),
                r1 * y.into_inner(),
                r2 * y.into_inner(),
                r3 * z.into_inner(),
                r4 * y.into_inner(),
                r5 * z.into_inner(),
            ],
            origins: [shoulder, shoulder, elbow, elbow, wrist_centre, wrist_centre],
            rotations: [r1, r2, r3, r4, r5, r6],
            wrist_centre,
            tip,
        }
    }

    /// The written-out chain equals the composed one bit for bit (up to the
    /// sign of zeros), so that nothing downstream moves by a last bit.
    #[test]
    fn chain_is_bit_for_bit_the_composed_rotations() {
        let kin = Kinematics::manutec_r2();
        let mut random = crate::math::Lcg(0x2026);
        for _ in 0..2000 {
            let q = Vector6::from_fn(|_, _| random.unit() * 8.0);
            let (fast, slow) = (kin.chain(&q), composed(&kin, &q));
            let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x == y);
            for i in 0..6 {
                assert!(
                    same(fast.axes[i].as_slice(), slow.axes[i].as_slice()),
                    "{q}"
                );
                assert!(same(
                    fast.origins[i].coords.as_slice(),
                    slow.origins[i].coords.as_slice()
                ));
                assert!(same(
                    fast.rotations[i].matrix().as_slice(),
                    slow.rotations[i].matrix().as_slice()
                ));
            }
            assert!(same(fast.tip.coords.as_slice(), slow.tip.coords.as_slice()));
        }
    }
}
