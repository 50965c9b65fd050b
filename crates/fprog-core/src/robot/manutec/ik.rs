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
use nalgebra::{Isometry3, Vector6};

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
        let (t, u) = (&pose.translation.vector, &pose.rotation.coords);
        let values = [t.x, t.y, t.z, u.x, u.y, u.z, u.w];
        let finite = values.iter().chain(q_near.iter()).all(|x| x.is_finite());
        if !finite {
            return Err(IkError::NotFinite);
        }
        let near: [f64; 6] = (*q_near).into();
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
        let arms = self.arm_solutions([wx, wy, wz], radial, cos_q3, sin_q3_abs, &near);
        let columns: [[f64; 3]; 3] =
            core::array::from_fn(|j| [rotation[(0, j)], rotation[(1, j)], rotation[(2, j)]]);
        match self.closest(&arms, &columns, &near) {
            Some(Candidate { singular: true, .. }) => Err(IkError::Singular(Singularity::Wrist)),
            Some(Candidate { joints, .. }) => Ok(Vector6::from(joints)),
            None => Err(IkError::OutOfLimits),
        }
    }

    /// The closest of the (up to) eight candidates of the arm solutions
    /// `arms` and the tool's orientation (`columns` of its rotation): the
    /// least distance, ties to the least index.
    ///
    /// The arm solutions are taken by the distance of joints 1-3, and one
    /// farther than the best candidate so far is passed over, as is the rest
    /// of a candidate once farther: the distance only grows with joints 4-6
    /// (sums of squares, rounded up or not at all), so neither could win or
    /// tie. The choice is thus the least (distance, index) of all eight
    /// whatever the order; the order only saves wrists.
    fn closest(
        &self,
        arms: &ArmSolutions,
        columns: &[[f64; 3]; 3],
        near: &[f64; 6],
    ) -> Option<Candidate> {
        let rank = |k: usize| arms.joints[k].map_or(f64::INFINITY, |_| arms.distance[k]);
        let mut order = [0, 1, 2, 3];
        // Insertion sort by distance, ties by index (it is stable).
        for i in 1..4 {
            let mut j = i;
            while j > 0 && rank(order[j - 1]) > rank(order[j]) {
                order.swap(j - 1, j);
                j -= 1;
            }
        }
        let mut best: Option<Candidate> = None;
        for k in order {
            let Some(joints) = arms.joints[k] else {
                continue;
            };
            if best.is_some_and(|c| arms.distance[k] > c.distance) {
                continue;
            }
            let frame = arms.frame(k);
            let (wrists, singular) = wrist_solutions(&frame, columns, near[3]);
            let flips = if singular { 1 } else { 2 };
            for (flip, raw) in wrists.iter().enumerate().take(flips) {
                let bound = best.map_or(f64::INFINITY, |c| c.distance);
                let arm = (joints, arms.distance[k]);
                let Some((distance, q)) = self.complete(arm, raw, near, bound) else {
                    continue;
                };
                let index = 2 * k + flip;
                let better = best.is_none_or(|c| {
                    distance < c.distance || (distance == c.distance && index < c.index)
                });
                if better {
                    best = Some(Candidate {
                        distance,
                        index,
                        joints: q,
                        singular,
                    });
                }
            }
        }
        best
    }

    /// Joints 1-3 of the four arm solutions (shoulder forward, backward;
    /// elbow up, down), each moved within its range nearest to `near`
    /// (`None` where one has no angle in range), with the squared distance
    /// of joints 1-3 from `near` and what [`ArmSolutions::frame`] needs.
    ///
    /// Four `atan2` for all four: q1 backward is q1 forward turned by half a
    /// turn, and atan2 is odd in its first argument, so the shoulder's sign
    /// only flips the angle of the wrist centre seen from the shoulder.
    /// With the elbow angle ψ = atan2(b sin q3, a + b cos q3) and the reach
    /// ρ, the law of cosines ρ² = a² + b² + 2ab cos q3 gives the sine and
    /// cosine of δ = q3 − ψ (the forearm's direction from the upper arm's)
    /// without one: sin δ = a sin q3 / ρ, cos δ = (a cos q3 + b) / ρ.
    fn arm_solutions(
        &self,
        [wx, wy, wz]: [f64; 3],
        radial: f64,
        cos_q3: f64,
        sin_q3_abs: f64,
        near: &[f64; 6],
    ) -> ArmSolutions {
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
        let q1 = [q1_forward, q1_backward].map(|q| nearest_angle(q, near[0], &limits[0]));
        let q3 = [q3_up, -q3_up].map(|q| nearest_angle(q, near[2], &limits[2]));
        let mut joints = [None; 4];
        let mut distance = [0.0; 4];
        for k in 0..4 {
            let Some(q1) = q1[k / 2] else { continue };
            let (shoulder, elbow) = (SIGNS[k / 2], SIGNS[k % 2]);
            let q2 = shoulder * phi_forward - elbow * psi;
            let Some(q2) = nearest_angle(q2, near[1], &limits[1]) else {
                continue;
            };
            let Some(q3) = q3[k % 2] else { continue };
            let mut d = 0.0;
            for (q, n) in [q1, q2, q3].into_iter().zip(near) {
                d += math::powi(q - n, 2);
            }
            joints[k] = Some([q1, q2, q3]);
            distance[k] = d;
        }
        ArmSolutions {
            joints,
            distance,
            wrist: [wx, wy, wz],
            radial,
            reach,
            sin_delta,
            cos_delta,
        }
    }

    /// The candidate of an arm solution (joints 1-3 and their squared
    /// distance) and raw wrist angles: joints 4-6 moved within range
    /// nearest to `near`, and the squared distance; `None` also once the
    /// distance exceeds `bound` (the best so far: it could then neither win
    /// nor tie, and the rest of its joints is not placed).
    fn complete(
        &self,
        (arm, arm_distance): ([f64; 3], f64),
        wrist: &[f64; 3],
        near: &[f64; 6],
        bound: f64,
    ) -> Option<(f64, [f64; 6])> {
        let limits = &self.geometry.limits;
        let mut q = [arm[0], arm[1], arm[2], 0.0, 0.0, 0.0];
        let mut distance = arm_distance;
        for i in 0..3 {
            let angle = nearest_angle(wrist[i], near[i + 3], &limits[i + 3])?;
            q[i + 3] = angle;
            distance += math::powi(angle - near[i + 3], 2);
            if distance > bound {
                return None;
            }
        }
        Some((distance, q))
    }
}

/// The signs of the shoulder (forward, backward) and the elbow (up, down).
const SIGNS: [f64; 2] = [1.0, -1.0];

/// The four arm solutions of one wrist centre.
struct ArmSolutions {
    /// Joints 1-3 of each, within range; `None` where one has no angle in range.
    joints: [Option<[f64; 3]>; 4],
    /// Squared distance of joints 1-3 from the reference (where `Some`).
    distance: [f64; 4],
    /// The wrist centre relative to the shoulder.
    wrist: [f64; 3],
    /// Its distance from axis 1.
    radial: f64,
    /// Its distance from the shoulder.
    reach: f64,
    /// sin δ, δ the forearm's direction from the upper arm's.
    sin_delta: f64,
    /// cos δ.
    cos_delta: f64,
}

impl ArmSolutions {
    /// Columns of link 3's orientation `Rz(q1) Ry(q2 + q3)` in base for
    /// arm solution `k`, by the angle-sum identities: computed only for the
    /// arm solutions whose wrist is solved.
    fn frame(&self, k: usize) -> [[f64; 3]; 3] {
        let [wx, wy, wz] = self.wrist;
        let (shoulder, elbow) = (SIGNS[k / 2], SIGNS[k % 2]);
        let r = shoulder * self.radial;
        let (c1, s1) = (shoulder * wx / self.radial, shoulder * wy / self.radial);
        let (s_phi, c_phi) = (r / self.reach, wz / self.reach);
        let s_theta = s_phi * self.cos_delta + elbow * c_phi * self.sin_delta;
        let c_theta = c_phi * self.cos_delta - elbow * s_phi * self.sin_delta;
        [
            [c1 * c_theta, s1 * c_theta, -s_theta],
            [-s1, c1, 0.0],
            [c1 * s_theta, s1 * s_theta, c_theta],
        ]
    }
}

/// One complete candidate.
#[derive(Clone, Copy)]
struct Candidate {
    /// Squared distance of the six joints from the reference.
    distance: f64,
    /// Its place among the eight (shoulder, elbow, flip), for ties.
    index: usize,
    joints: [f64; 6],
    /// Whether it lies at the wrist singularity.
    singular: bool,
}

/// Raw Z-Y-Z angles q4-q6 of both wrist flips for link 3's `frame` and the
/// `columns` of the tool's rotation, and whether the wrist is singular (then
/// only the first is meaningful: q4 kept at `q4_near`, q6 takes the rest).
fn wrist_solutions(
    frame: &[[f64; 3]; 3],
    columns: &[[f64; 3]; 3],
    q4_near: f64,
) -> ([[f64; 3]; 2], bool) {
    // m = frame^T rotation, the wrist's rotation Rz(q4) Ry(q5) Rz(q6); each
    // entry summed as nalgebra's dot product of 3-vectors, (x + y) + z.
    let m = |i: usize, j: usize| {
        let (f, c) = (&frame[i], &columns[j]);
        f[0] * c[0] + f[1] * c[1] + f[2] * c[2]
    };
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
///
/// Mostly `raw` lies within half a turn of `near` already: then the count
/// of turns [`nearest_by_turns`] rounds is a zero of the sign of
/// `near - raw`, its angle `raw` plus that zero (the same to the bit,
/// the sign of a zero included), and it is the answer if in range.
#[inline]
fn nearest_angle(raw: f64, near: f64, range: &JointRange) -> Option<f64> {
    let offset = near - raw;
    if offset.abs() < PI - 1e-9 {
        let nearest = raw + offset * 0.0;
        if range.contains(nearest) {
            return Some(nearest);
        }
    }
    nearest_by_turns(raw, near, range)
}

/// [`nearest_angle`] by the count of turns between `raw` and `near`.
fn nearest_by_turns(raw: f64, near: f64, range: &JointRange) -> Option<f64> {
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
        let mut random = math::Lcg(0x7e57);
        for _ in 0..20000 {
            let unit = random.unit();
            same(unit * 8.0);
            same(unit * 1e6);
        }
        assert!(round_turns(f64::NAN).is_nan());
    }

    /// The short cut of `nearest_angle` is `nearest_by_turns` to the bit,
    /// `None` included: angles within, at and beyond half a turn of the
    /// reference, zeros of both signs, ranges of ±120° and ±270°.
    #[test]
    fn nearest_angle_is_nearest_by_turns() {
        let ranges = [
            JointRange::symmetric_deg(120.0),
            JointRange::symmetric_deg(270.0),
        ];
        let same = |raw: f64, near: f64| {
            for range in &ranges {
                let (fast, slow) = (
                    nearest_angle(raw, near, range),
                    nearest_by_turns(raw, near, range),
                );
                assert_eq!(
                    fast.map(f64::to_bits),
                    slow.map(f64::to_bits),
                    "{raw} near {near}: {fast:?} against {slow:?}"
                );
            }
        };
        let edges = [0.0, -0.0, 1e-300, -1e-300, PI, -PI, PI - 1e-9, 1.0, -2.0];
        for raw in edges {
            for near in edges {
                same(raw, near);
                same(raw, near + PI - 1e-9);
                same(raw, near - PI + 1e-9);
            }
        }
        let mut random = math::Lcg(0x1c);
        let mut unit = || random.unit();
        let mut near_cases = 0;
        for _ in 0..40000 {
            let (raw, near) = (unit() * TAU, unit() * 3.0 * PI);
            near_cases += usize::from((near - raw).abs() < PI - 1e-9);
            same(raw, near);
            // just inside and outside the short cut's bound
            let edge = raw + (PI - 1e-9) * unit().signum();
            same(raw, edge);
            same(raw, edge + 1e-12);
            same(raw, edge - 1e-12);
        }
        // both ways are taken often
        assert!((10000..30000).contains(&near_cases), "{near_cases}");
    }
}
