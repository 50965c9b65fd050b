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

use super::{JointRange, Kinematics, Singularity};
use crate::math::{self, PI, TAU};
use nalgebra::{Isometry3, Matrix3, Vector3, Vector6};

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
    ///
    /// The four arm solutions (shoulder, elbow) are ranked by the distance
    /// of joints 1-3 alone; the wrist angles are solved only for those that
    /// can still beat the best complete candidate. Ties go to the earlier of
    /// the eight in the order shoulder forward/backward, elbow up/down, wrist
    /// flip +/-.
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
        let rotation = pose.rotation.to_rotation_matrix().into_inner();
        let wrist = pose.translation.vector - g.wrist_to_tip() * rotation.column(2);
        let (wx, wy, wz) = (wrist.x, wrist.y, wrist.z - g.shoulder_height);
        let (a, b) = (g.upper_arm, g.forearm);

        let radial = math::hypot(wx, wy);
        if radial < IK_SINGULAR_TOLERANCE * (a + b) {
            return Err(IkError::Singular(Singularity::Shoulder));
        }
        let cos_q3 = (radial * radial + wz * wz - a * a - b * b) / (2.0 * a * b);
        if !(-1.0..=1.0).contains(&cos_q3) {
            return Err(IkError::Unreachable);
        }
        let sin_q3_abs = math::sqrt(1.0 - cos_q3 * cos_q3);
        if sin_q3_abs < IK_SINGULAR_TOLERANCE {
            return Err(IkError::Singular(Singularity::Elbow));
        }
        let arms = self.arm_solutions(wx, wy, wz, radial, cos_q3, sin_q3_abs, q_near);
        let mut order = [0, 1, 2, 3];
        // By distance, ties by index: the order of a stable sort, without its buffer.
        order.sort_unstable_by(|&i, &j| {
            let by_distance = arm_distance(&arms[i]).total_cmp(&arm_distance(&arms[j]));
            by_distance.then(i.cmp(&j))
        });
        // The closest candidate so far: distance, index, joints, whether at the wrist singularity.
        let mut best: Option<(f64, usize, Vector6<f64>, bool)> = None;
        for i in order {
            let Some(arm) = &arms[i] else { continue };
            if best.is_some_and(|(d, _, _, _)| arm.distance > d) {
                continue;
            }
            let (wrists, singular) = wrist_solutions(&arm.frame, &rotation, q_near[3]);
            let flips = if singular { 1 } else { 2 };
            for (flip, raw) in wrists.iter().enumerate().take(flips) {
                let Some((distance, q)) = self.complete(arm, raw, q_near) else {
                    continue;
                };
                let index = 2 * i + flip;
                let better =
                    best.is_none_or(|(d, k, _, _)| distance < d || (distance == d && index < k));
                if better {
                    best = Some((distance, index, q, singular));
                }
            }
        }
        match best {
            Some((_, _, _, true)) => Err(IkError::Singular(Singularity::Wrist)),
            Some((_, _, q, false)) => Ok(q),
            None => Err(IkError::OutOfLimits),
        }
    }

    /// Joints 1-3 of the four arm solutions (shoulder forward, backward;
    /// elbow up, down), each moved within its range nearest to `q_near`
    /// (`None` where one has no angle in range), with the orientation of
    /// link 3 and the squared distance of joints 1-3 from `q_near`.
    ///
    /// Four `atan2` for all four: q1 backward is q1 forward turned by half a
    /// turn, and atan2 is odd in its first argument, so the shoulder's sign
    /// only flips the angle of the wrist centre seen from the shoulder.
    /// With the elbow angle ψ = atan2(b sin q3, a + b cos q3) and the reach
    /// ρ, the law of cosines ρ² = a² + b² + 2ab cos q3 gives the sine and
    /// cosine of δ = q3 − ψ (the forearm's direction from the upper arm's)
    /// without one: sin δ = a sin q3 / ρ, cos δ = (a cos q3 + b) / ρ.
    #[allow(clippy::too_many_arguments)]
    fn arm_solutions(
        &self,
        wx: f64,
        wy: f64,
        wz: f64,
        radial: f64,
        cos_q3: f64,
        sin_q3_abs: f64,
        q_near: &Vector6<f64>,
    ) -> [Option<ArmSolution>; 4] {
        let (a, b) = (self.geometry.upper_arm, self.geometry.forearm);
        let reach = math::sqrt(radial * radial + wz * wz);
        let q3_up = math::atan2(sin_q3_abs, cos_q3);
        // q2 = atan2(r, wz) - elbow psi, and q2 + q3 = atan2(r, wz) + elbow delta.
        let psi = math::atan2(b * sin_q3_abs, a + b * cos_q3);
        let (sin_delta, cos_delta) = (a * sin_q3_abs / reach, (a * cos_q3 + b) / reach);
        let q1_forward = math::atan2(wy, wx);
        let q1_backward = if q1_forward > 0.0 {
            q1_forward - PI
        } else {
            q1_forward + PI
        };
        let phi_forward = math::atan2(radial, wz);
        let limits = &self.geometry.limits;
        // q1 is the shoulder's, q3 the elbow's: each of the two values is
        // placed near the reference once for the two arms that share it
        let q1 = [q1_forward, q1_backward].map(|q| nearest_angle(q, q_near[0], &limits[0]));
        let q3 = [q3_up, -q3_up].map(|q| nearest_angle(q, q_near[2], &limits[2]));
        core::array::from_fn(|k| {
            let (shoulder, elbow) = ([1.0, -1.0][k / 2], [1.0, -1.0][k % 2]);
            let r = shoulder * radial;
            let q2 = shoulder * phi_forward - elbow * psi;
            let joints = [
                q1[k / 2]?,
                nearest_angle(q2, q_near[1], &limits[1])?,
                q3[k % 2]?,
            ];
            let mut distance = 0.0;
            for i in 0..3 {
                distance += math::powi(joints[i] - q_near[i], 2);
            }
            let (c1, s1) = (shoulder * wx / radial, shoulder * wy / radial);
            let (s_phi, c_phi) = (r / reach, wz / reach);
            let s_theta = s_phi * cos_delta + elbow * c_phi * sin_delta;
            let c_theta = c_phi * cos_delta - elbow * s_phi * sin_delta;
            // Rz(q1) Ry(q2 + q3), column by column.
            let frame = [
                Vector3::new(c1 * c_theta, s1 * c_theta, -s_theta),
                Vector3::new(-s1, c1, 0.0),
                Vector3::new(c1 * s_theta, s1 * s_theta, c_theta),
            ];
            Some(ArmSolution {
                joints,
                frame,
                distance,
            })
        })
    }

    /// The candidate of an arm solution and raw wrist angles: joints 4-6
    /// moved within range nearest to `q_near`, and the squared distance.
    fn complete(
        &self,
        arm: &ArmSolution,
        wrist: &[f64; 3],
        q_near: &Vector6<f64>,
    ) -> Option<(f64, Vector6<f64>)> {
        let mut q = Vector6::zeros();
        let mut distance = arm.distance;
        for i in 0..3 {
            q[i] = arm.joints[i];
            let angle = nearest_angle(wrist[i], q_near[i + 3], &self.geometry.limits[i + 3])?;
            q[i + 3] = angle;
            distance += math::powi(angle - q_near[i + 3], 2);
        }
        Some((distance, q))
    }
}

/// Joints 1-3 of one arm solution, within range.
struct ArmSolution {
    joints: [f64; 3],
    /// Columns of link 3's orientation `Rz(q1) Ry(q2 + q3)` in base.
    frame: [Vector3<f64>; 3],
    /// Squared distance of joints 1-3 from the reference.
    distance: f64,
}

/// The distance by which arm solutions are ranked, infinite for none.
fn arm_distance(arm: &Option<ArmSolution>) -> f64 {
    arm.as_ref().map_or(f64::INFINITY, |a| a.distance)
}

/// Raw Z-Y-Z angles q4-q6 of both wrist flips for link 3's `frame` and the
/// tool's `rotation`, and whether the wrist is singular (then only the
/// first is meaningful: q4 kept at `q4_near`, q6 takes the rest).
fn wrist_solutions(
    frame: &[Vector3<f64>; 3],
    rotation: &Matrix3<f64>,
    q4_near: f64,
) -> ([[f64; 3]; 2], bool) {
    // m = frame^T rotation, the wrist's rotation Rz(q4) Ry(q5) Rz(q6).
    let m = |i: usize, j: usize| frame[i].dot(&rotation.column(j));
    let (m02, m12, m22) = (m(0, 2), m(1, 2), m(2, 2));
    let sin_q5_abs = math::sqrt(m02 * m02 + m12 * m12);
    if sin_q5_abs < IK_SINGULAR_TOLERANCE {
        // Axes 4 and 6 aligned: only q4 + q6 is determined; keep q4.
        let q5 = if m22 > 0.0 { 0.0 } else { PI };
        let q6 = math::atan2(m(1, 0), m(0, 0)) - q4_near;
        let raw = [q4_near, q5, q6];
        return ([raw, raw], true);
    }
    let q5 = math::atan2(sin_q5_abs, m22);
    let q4 = math::atan2(m12, m02);
    let q6 = math::atan2(m(2, 1), -m(2, 0));
    // The other flip: -q5, and q4, q6 turned by half a turn.
    let half_turn = |angle: f64| if angle > 0.0 { angle - PI } else { angle + PI };
    ([[q4, q5, q6], [half_turn(q4), -q5, half_turn(q6)]], false)
}

/// `raw` moved by whole turns into `range`, as close to `near` as possible;
/// `None` if no such angle lies in the range.
fn nearest_angle(raw: f64, near: f64, range: &JointRange) -> Option<f64> {
    let turns = round_turns((near - raw) / TAU);
    // Within half a turn of `near`; the others are a turn further less
    // that, so this one is the nearest unless it (almost) ties with one.
    let nearest = raw + turns * TAU;
    if range.contains(nearest) && (nearest - near).abs() < PI - 1e-9 {
        return Some(nearest);
    }
    let mut chosen: Option<f64> = None;
    for k in [turns - 1.0, turns, turns + 1.0] {
        let angle = raw + k * TAU;
        if range.contains(angle) && chosen.is_none_or(|c| (angle - near).abs() < (c - near).abs()) {
            chosen = Some(angle);
        }
    }
    chosen
}

/// `x` rounded to a whole number, halves away from zero: [`math::round`]
/// to the bit (the sign of a zero included), by the conversion to an
/// integer that truncates (one instruction, where `round` is a call
/// without SSE4.1) for the counts of turns this module rounds.
fn round_turns(x: f64) -> f64 {
    const EXACT: f64 = 4_503_599_627_370_496.0; // 2^52: beyond, x is whole
    if x.is_nan() || x.abs() >= EXACT {
        return math::round(x);
    }
    let whole = (x as i64 as f64).copysign(x);
    // exact: the fraction of a double is a double
    let fraction = x - whole;
    if fraction >= 0.5 {
        whole + 1.0
    } else if fraction <= -0.5 {
        whole - 1.0
    } else {
        whole
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The truncating round is `math::round` to the bit, halves, zeros and
    /// large values included.
    #[test]
    fn round_turns_is_round() {
        let fixed = [
            0.0,
            -0.0,
            0.3,
            -0.3,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            1e15 + 0.5,
            -(1e15 + 0.5),
            4_503_599_627_370_495.5,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::MIN_POSITIVE,
        ];
        let same = |x: f64| {
            let (fast, slow) = (round_turns(x), math::round(x));
            assert_eq!(fast.to_bits(), slow.to_bits(), "{x}: {fast} against {slow}");
        };
        fixed.into_iter().for_each(same);
        let mut state = 0x7e57_u64;
        for _ in 0..20000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            same(unit * 8.0);
            same(unit * 1e6);
        }
        assert!(round_turns(f64::NAN).is_nan());
    }
}
