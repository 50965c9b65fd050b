//! Closed-form inverse kinematics of the spherical-wrist arm.
//!
//! The wrist centre fixes joints 1-3 (two shoulder, two elbow solutions), the
//! remaining orientation fixes joints 4-6 as Z-Y-Z angles (two wrist
//! solutions). Of the eight, and of every 2π-equivalent angle of each joint,
//! the solution within the joint ranges closest to `q_near` (Euclidean
//! distance in joint space) is returned. Poses within
//! [`IK_SINGULAR_TOLERANCE`] of a singularity are refused, since their joint
//! solution is undetermined or ill-conditioned there; for the wrist this holds
//! when the closest solution is the singular one (another configuration of
//! the same pose may be regular, but is a jump away).

use super::{Kinematics, Singularity};
use nalgebra::{Isometry3, Rotation3, Vector3, Vector6};
use std::f64::consts::TAU;

/// Tolerance of [`Kinematics::ik`]: |sin q5|, |sin q3| and the wrist centre's
/// distance from axis 1 relative to the arm's reach below it count as singular.
pub const IK_SINGULAR_TOLERANCE: f64 = 1e-6;

/// Why a pose has no joint solution.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The wrist centre lies beyond the arm's reach.
    #[error("pose out of reach of the arm")]
    Unreachable,
    /// Solutions exist, but none has every joint within its range.
    #[error("pose reachable only outside the joint ranges")]
    OutOfLimits,
    /// The pose lies at (within tolerance of) a singularity.
    #[error("pose at a {0} singularity")]
    Singular(Singularity),
    /// The pose or `q_near` holds a NaN or an infinity.
    #[error("pose or reference joint vector not finite")]
    NotFinite,
}

impl Kinematics {
    /// Joint vector (rad) that puts the tool tip at `pose` (in base), the one
    /// within the joint ranges closest to `q_near`.
    pub fn ik(
        &self,
        pose: &Isometry3<f64>,
        q_near: &Vector6<f64>,
    ) -> Result<Vector6<f64>, IkError> {
        let finite = pose
            .translation
            .vector
            .iter()
            .chain(pose.rotation.coords.iter())
            .all(|x| x.is_finite());
        if !finite || !q_near.iter().all(|x| x.is_finite()) {
            return Err(IkError::NotFinite);
        }
        let g = &self.geometry;
        let rotation = pose.rotation.to_rotation_matrix();
        let tool_axis = rotation * Vector3::z();
        let wrist = pose.translation.vector - g.wrist_to_tip() * tool_axis;
        let (wx, wy, wz) = (wrist.x, wrist.y, wrist.z - g.shoulder_height);
        let (a, b) = (g.upper_arm, g.forearm);

        let radial = wx.hypot(wy);
        if radial < IK_SINGULAR_TOLERANCE * (a + b) {
            return Err(IkError::Singular(Singularity::Shoulder));
        }
        let cos_q3 = (radial * radial + wz * wz - a * a - b * b) / (2.0 * a * b);
        if !(-1.0..=1.0).contains(&cos_q3) {
            return Err(IkError::Unreachable);
        }
        let sin_q3_abs = (1.0 - cos_q3 * cos_q3).sqrt();
        if sin_q3_abs < IK_SINGULAR_TOLERANCE {
            return Err(IkError::Singular(Singularity::Elbow));
        }

        // The closest candidate so far: distance, joints, whether at the wrist singularity.
        let mut best: Option<(f64, Vector6<f64>, bool)> = None;
        for shoulder in [1.0, -1.0] {
            // Reach forward (q1 towards the wrist centre) or backward over the top.
            let q1 = if shoulder > 0.0 {
                wy.atan2(wx)
            } else {
                (-wy).atan2(-wx)
            };
            let r = shoulder * radial;
            for elbow in [1.0, -1.0] {
                let q3 = elbow * sin_q3_abs.atan2(cos_q3);
                let q2 = r.atan2(wz) - (b * q3.sin()).atan2(a + b * cos_q3);
                let r03 = Rotation3::from_axis_angle(&Vector3::z_axis(), q1)
                    * Rotation3::from_axis_angle(&Vector3::y_axis(), q2 + q3);
                let r36 = r03.transpose() * rotation;
                let m = r36.matrix();
                let sin_q5_abs = m[(0, 2)].hypot(m[(1, 2)]);
                let singular = sin_q5_abs < IK_SINGULAR_TOLERANCE;
                for flip in [1.0, -1.0] {
                    let raw = if singular {
                        // Axes 4 and 6 aligned: only q4 + q6 is determined; keep q4.
                        let q5 = if m[(2, 2)] > 0.0 {
                            0.0
                        } else {
                            std::f64::consts::PI
                        };
                        let q4 = q_near[3];
                        let q6 = m[(1, 0)].atan2(m[(0, 0)]) - q4;
                        [q1, q2, q3, q4, q5, q6]
                    } else {
                        let q5 = (flip * sin_q5_abs).atan2(m[(2, 2)]);
                        let q4 = (flip * m[(1, 2)]).atan2(flip * m[(0, 2)]);
                        let q6 = (flip * m[(2, 1)]).atan2(-flip * m[(2, 0)]);
                        [q1, q2, q3, q4, q5, q6]
                    };
                    if let Some(candidate) = self.nearest_within_limits(&raw, q_near) {
                        let distance = (candidate - q_near).norm_squared();
                        if best.is_none_or(|(d, _, _)| distance < d) {
                            best = Some((distance, candidate, singular));
                        }
                    }
                }
            }
        }
        match best {
            Some((_, _, true)) => Err(IkError::Singular(Singularity::Wrist)),
            Some((_, q, false)) => Ok(q),
            None => Err(IkError::OutOfLimits),
        }
    }

    /// Each angle moved by whole turns to lie within its range and as close to
    /// `q_near` as possible; `None` if some joint has no such angle.
    fn nearest_within_limits(&self, raw: &[f64; 6], q_near: &Vector6<f64>) -> Option<Vector6<f64>> {
        let mut q = Vector6::zeros();
        for (i, range) in self.geometry.limits.iter().enumerate() {
            let turns = ((q_near[i] - raw[i]) / TAU).round();
            let mut chosen: Option<f64> = None;
            for k in [turns - 1.0, turns, turns + 1.0] {
                let angle = raw[i] + k * TAU;
                if range.contains(angle)
                    && chosen.is_none_or(|c| (angle - q_near[i]).abs() < (c - q_near[i]).abs())
                {
                    chosen = Some(angle);
                }
            }
            q[i] = chosen?;
        }
        Some(q)
    }
}
