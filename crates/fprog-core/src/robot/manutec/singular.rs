//! Singularities, manipulability and the task-space to joint-space mapping of
//! the control signal interface (paper, Fig. 1: `delta_q = J^-1 delta_p`).
//!
//! The arm has three singularities: the wrist (q5 = 0, axes 4 and 6 aligned),
//! the elbow (sin q3 = 0: arm stretched or folded) and the shoulder (wrist
//! centre on axis 1). Near them `J^-1` grows without bound; a damped
//! least-squares step bounds the joint increment instead.

use super::{Chain, Kinematics};
use crate::math;
use nalgebra::{Isometry3, Matrix6, Point3, Vector3, Vector6};

/// Default tolerance of [`Kinematics::twist_to_joint`] (see [`Kinematics::singularity`]).
pub const SINGULAR_TOLERANCE: f64 = 1e-3;

/// A kinematic singularity of the arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Singularity {
    /// q5 = 0: axes 4 and 6 aligned.
    Wrist,
    /// sin q3 = 0: the elbow stretched (or folded).
    Elbow,
    /// The wrist centre on the axis of joint 1.
    Shoulder,
}

impl core::fmt::Display for Singularity {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Singularity::Wrist => "wrist",
            Singularity::Elbow => "elbow",
            Singularity::Shoulder => "shoulder",
        })
    }
}

impl Kinematics {
    /// The singularity `q` lies at, if any: wrist if |sin q5| < `tolerance`,
    /// elbow if |sin q3| < `tolerance`, shoulder if the wrist centre is nearer
    /// to axis 1 than `tolerance` times the arm's reach (upper arm + forearm).
    /// Checked in that order; a non-finite `q` counts as a wrist singularity.
    pub fn singularity(&self, q: &Vector6<f64>, tolerance: f64) -> Option<Singularity> {
        self.singularity_of(q, &self.chain(q), tolerance)
    }

    /// [`Kinematics::singularity`] with the chain of `q` already computed.
    fn singularity_of(
        &self,
        q: &Vector6<f64>,
        chain: &Chain,
        tolerance: f64,
    ) -> Option<Singularity> {
        if !q.iter().all(|x| x.is_finite()) || math::sin(q[4]).abs() < tolerance {
            return Some(Singularity::Wrist);
        }
        if math::sin(q[2]).abs() < tolerance {
            return Some(Singularity::Elbow);
        }
        let g = &self.geometry;
        let wrist = chain.wrist_centre;
        if math::hypot(wrist.x, wrist.y) < tolerance * (g.upper_arm + g.forearm) {
            return Some(Singularity::Shoulder);
        }
        None
    }

    /// Yoshikawa's manipulability `sqrt(det(J J^T)) = |det J|` of the tool tip.
    pub fn manipulability(&self, q: &Vector6<f64>) -> f64 {
        self.jacobian(q).determinant().abs()
    }

    /// Smallest singular value of the tool tip's Jacobian (mixed m and rad).
    pub fn min_singular_value(&self, q: &Vector6<f64>) -> f64 {
        self.jacobian(q).singular_values().min()
    }

    /// Joint increment (rad) that moves the tool tip by the small `twist`
    /// `[dp; dphi]` (m, rad, in base): `J^-1 twist`. Refused within
    /// [`SINGULAR_TOLERANCE`] of a singularity.
    ///
    /// Solved by the wrist's structure instead of a 6x6 factorisation: axes
    /// 4-6 pass through the wrist centre, so about it the Jacobian is block
    /// lower triangular, `[A 0; B C]` (A: the wrist centre's velocity per
    /// joint 1-3, B and C: axes 1-3 and 4-6). The tool tip moves as the
    /// wrist centre plus `dphi x (tip - wrist centre)`, so `A dq123 = dp -
    /// dphi x (tip - wrist centre)` and then `C dq456 = dphi - B dq123`:
    /// two 3x3 solves.
    pub fn twist_to_joint(
        &self,
        q: &Vector6<f64>,
        twist: &Vector6<f64>,
    ) -> Result<Vector6<f64>, Singularity> {
        let sin_cos: [(f64, f64); 5] = core::array::from_fn(|i| math::sin_cos(q[i]));
        self.twist_to_joint_of(q, &sin_cos, twist)
    }

    /// [`Kinematics::fk`] at `q`, then [`Kinematics::twist_to_joint`] at `q`
    /// of the twist `twist_at` makes of that pose: the twist and the joint
    /// increment, bit for bit those of the two calls, with the joint
    /// angles' sines and cosines computed once.
    pub fn fk_then_twist_to_joint(
        &self,
        q: &Vector6<f64>,
        twist_at: impl FnOnce(&Isometry3<f64>) -> Vector6<f64>,
    ) -> (Vector6<f64>, Result<Vector6<f64>, Singularity>) {
        let sin_cos = super::sin_cos(q);
        let twist = twist_at(&super::tip_pose(&self.chain_of(&sin_cos)));
        let first: [(f64, f64); 5] = core::array::from_fn(|i| sin_cos[i]);
        let dq = self.twist_to_joint_of(q, &first, &twist);
        (twist, dq)
    }

    /// [`Kinematics::twist_to_joint`] with `sin_cos` of joints 1 to 5.
    fn twist_to_joint_of(
        &self,
        q: &Vector6<f64>,
        sin_cos: &[(f64, f64); 5],
        twist: &Vector6<f64>,
    ) -> Result<Vector6<f64>, Singularity> {
        let chain = self.wrist_chain_of(sin_cos);
        if let Some(singularity) = self.singularity_of_wrist_chain(q, &chain, SINGULAR_TOLERANCE) {
            return Err(singularity);
        }
        let dp = Vector3::new(twist[0], twist[1], twist[2]);
        let dphi = Vector3::new(twist[3], twist[4], twist[5]);
        let WristChain {
            axes,
            shoulder,
            elbow,
            wrist,
            tip,
            ..
        } = chain;
        let arm = [
            axes[0].cross(&(wrist - shoulder)),
            axes[1].cross(&(wrist - shoulder)),
            axes[1].cross(&(wrist - elbow)),
        ];
        let v_wrist = dp - dphi.cross(&(tip - wrist));
        let dq_arm = solve3(&arm, &v_wrist);
        let w_wrist = dphi - axes[0] * dq_arm[0] - axes[1] * (dq_arm[1] + dq_arm[2]);
        let dq_wrist = solve3(&[axes[2], axes[3], axes[4]], &w_wrist);
        let dq = Vector6::new(
            dq_arm[0],
            dq_arm[1],
            dq_arm[2],
            dq_wrist[0],
            dq_wrist[1],
            dq_wrist[2],
        );
        if dq.iter().all(|x| x.is_finite()) {
            Ok(dq)
        } else {
            Err(Singularity::Wrist)
        }
    }

    /// [`Kinematics::wrist_chain_of`] the joint vector `q`.
    #[cfg(test)]
    fn wrist_chain(&self, q: &Vector6<f64>) -> WristChain {
        self.wrist_chain_of(&core::array::from_fn(|i| math::sin_cos(q[i])))
    }

    /// What [`Kinematics::twist_to_joint`] needs of the chain, from `(sin,
    /// cos)` of joints 1 to 5: the chain of [`Kinematics::chain`] without
    /// joint 6 (its turn about the tool axis moves neither the tip nor any
    /// axis) and without the link orientations, written out for the
    /// layout, and the sines of q3 and q5 kept for the singularity check.
    fn wrist_chain_of(&self, sin_cos: &[(f64, f64); 5]) -> WristChain {
        let g = &self.geometry;
        let [(s1, c1), (s2, c2), (s3, c3), (s4, c4), (s5, c5)] = *sin_cos;
        let shoulder = Point3::new(0.0, 0.0, g.shoulder_height);
        // link 2: Rz(q1) Ry(q2); axes 2 and 3 are its y, that of link 1
        let y1 = Vector3::new(-s1, c1, 0.0);
        let x2 = Vector3::new(c1 * c2, s1 * c2, -s2);
        let z2 = Vector3::new(c1 * s2, s1 * s2, c2);
        let elbow = shoulder + z2 * g.upper_arm;
        // link 3: turned by q3 about y; axis 4 is its z
        let x3 = x2 * c3 - z2 * s3;
        let z3 = x2 * s3 + z2 * c3;
        let wrist = elbow + z3 * g.forearm;
        // link 4: turned by q4 about z; axis 5 is its y
        let x4 = x3 * c4 + y1 * s4;
        let y4 = y1 * c4 - x3 * s4;
        // link 5: turned by q5 about y; axis 6 is its z, along the tool
        let z5 = x4 * s5 + z3 * c5;
        WristChain {
            axes: [Vector3::z(), y1, z3, y4, z5],
            shoulder,
            elbow,
            wrist,
            tip: wrist + z5 * g.wrist_to_tip(),
            sin_q3: s3,
            sin_q5: s5,
        }
    }

    /// [`Kinematics::singularity`] on a [`WristChain`]: the same checks, in
    /// the same order, with the sines the chain computed.
    fn singularity_of_wrist_chain(
        &self,
        q: &Vector6<f64>,
        chain: &WristChain,
        tolerance: f64,
    ) -> Option<Singularity> {
        if !q.iter().all(|x| x.is_finite()) || chain.sin_q5.abs() < tolerance {
            return Some(Singularity::Wrist);
        }
        if chain.sin_q3.abs() < tolerance {
            return Some(Singularity::Elbow);
        }
        let g = &self.geometry;
        let (x, y) = (chain.wrist.x, chain.wrist.y);
        let reach = tolerance * (g.upper_arm + g.forearm);
        if x * x + y * y < reach * reach {
            return Some(Singularity::Shoulder);
        }
        None
    }

    /// Damped least-squares joint increment `J^T (J J^T + lambda^2 I)^-1 twist`:
    /// equal to `J^-1 twist` far from singularities (lambda small against the
    /// singular values), bounded by `|twist| / (2 lambda)` near them.
    /// `lambda` (mixed m and rad) should be positive; it is clamped to 1e-9 at least.
    pub fn dls_step(&self, q: &Vector6<f64>, twist: &Vector6<f64>, lambda: f64) -> Vector6<f64> {
        let lambda = if lambda.is_finite() {
            lambda.max(1e-9)
        } else {
            1e-9
        };
        let jacobian = self.jacobian(q);
        let damped = jacobian * jacobian.transpose() + Matrix6::identity() * (lambda * lambda);
        match damped.cholesky() {
            Some(cholesky) => jacobian.transpose() * cholesky.solve(twist),
            None => Vector6::zeros(),
        }
    }
}

/// The part of a chain [`Kinematics::twist_to_joint`] uses.
struct WristChain {
    /// Unit axes of joints 1, 2 (= 3), 4, 5 and 6 in base.
    axes: [Vector3<f64>; 5],
    /// The intersection of axes 1 and 2.
    shoulder: Point3<f64>,
    /// A point on axis 3.
    elbow: Point3<f64>,
    /// The wrist centre, where axes 4-6 meet.
    wrist: Point3<f64>,
    /// The tool tip.
    tip: Point3<f64>,
    /// sin q3 (the elbow singularity at 0).
    sin_q3: f64,
    /// sin q5 (the wrist singularity at 0).
    sin_q5: f64,
}

/// `x` with `[c0 c1 c2] x = y` by Cramer's rule: `x = (c1 x c2, c2 x c0,
/// c0 x c1) . y / det`; not finite if the columns are dependent.
fn solve3(columns: &[Vector3<f64>; 3], y: &Vector3<f64>) -> Vector3<f64> {
    let [c0, c1, c2] = columns;
    let (r0, r1, r2) = (c1.cross(c2), c2.cross(c0), c0.cross(c1));
    let inverse_det = 1.0 / c0.dot(&r0);
    Vector3::new(r0.dot(y), r1.dot(y), r2.dot(y)) * inverse_det
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two 3x3 solves give the LU solution of the full Jacobian, also
    /// close to the tolerance of the wrist and elbow singularities.
    #[test]
    fn block_solve_matches_the_full_lu_solve() {
        let kin = Kinematics::manutec_r2();
        let twist = Vector6::new(1e-4, -2e-4, 3e-4, 2e-3, -1e-3, 5e-4);
        let mut worst = 0.0f64;
        for (i, q5) in [0.9, -0.4, 2e-3, -1.5e-3].into_iter().enumerate() {
            for q3 in [1.2, -2.0, 3e-3, 0.5] {
                let q = Vector6::new(0.3 * i as f64, -0.4, q3, 1.1, q5, -0.7);
                let jacobian = kin.jacobian(&q);
                let lu = jacobian.lu().solve(&twist).expect("regular");
                let block = kin.twist_to_joint(&q, &twist).expect("regular");
                // Backward error against the size of the step (|J| is about 1).
                let residual = (jacobian * block - twist).amax();
                let lu_residual = (jacobian * lu - twist).amax();
                assert!(
                    residual < 1e-13 * block.amax(),
                    "q3 {q3}, q5 {q5}: residual {residual:e} (LU {lu_residual:e})"
                );
                worst = worst.max((block - lu).amax() / lu.amax());
            }
        }
        assert!(worst < 1e-9, "worst relative difference from LU: {worst:e}");
    }

    /// The lean chain of the solve is the full chain's (axes, points, tip,
    /// to rounding), and its singularity check finds what
    /// [`Kinematics::singularity`] finds, also right at the tolerance.
    #[test]
    fn the_wrist_chain_is_the_chain_and_finds_the_same_singularities() {
        let kin = Kinematics::manutec_r2();
        let mut random = math::Lcg(0x5eed);
        let mut next = || random.unit();
        let close = |a: &Vector3<f64>, b: &Vector3<f64>| (a - b).amax() < 1e-14;
        for k in 0..4000 {
            let mut q = Vector6::from_fn(|_, _| next() * 8.0);
            // near and within the tolerance of each singularity, and on it
            let offset = [0.0, 2e-3, 1.0001e-3, 0.9999e-3, 1e-6][k % 5] * (next() + 0.5).signum();
            match k % 3 {
                0 => q[4] = offset,
                1 => q[2] = offset,
                _ => {}
            }
            let (lean, full) = (kin.wrist_chain(&q), kin.chain(&q));
            let axes = [0, 1, 3, 4, 5].map(|i| full.axes[i]);
            for (a, b) in lean.axes.iter().zip(&axes) {
                assert!(close(a, b), "{q}: axis {a} against {b}");
            }
            assert!(close(&full.axes[2], &lean.axes[1]));
            assert!(close(&lean.elbow.coords, &full.origins[2].coords));
            assert!(close(&lean.wrist.coords, &full.wrist_centre.coords));
            assert!(close(&lean.tip.coords, &full.tip.coords));
            assert_eq!(
                kin.singularity_of_wrist_chain(&q, &lean, SINGULAR_TOLERANCE),
                kin.singularity(&q, SINGULAR_TOLERANCE),
                "{q}"
            );
        }
        // the shoulder: the wrist centre on axis 1 (and a little off it)
        let g = &kin.geometry;
        let psi = math::atan2(
            g.forearm * math::sin(1.0),
            g.upper_arm + g.forearm * math::cos(1.0),
        );
        for off in [0.0, 1e-4, 2e-3] {
            let over_the_top = Vector6::new(0.3, off - psi, 1.0, 0.2, 1.0, 0.0);
            let lean = kin.wrist_chain(&over_the_top);
            let found = kin.singularity(&over_the_top, SINGULAR_TOLERANCE);
            assert_eq!(found.is_some(), off < 1e-3, "{off}: {found:?}");
            assert_eq!(
                kin.singularity_of_wrist_chain(&over_the_top, &lean, SINGULAR_TOLERANCE),
                found
            );
        }
        let nan = Vector6::new(f64::NAN, 0.1, 0.2, 0.3, 0.4, 0.5);
        let lean = kin.wrist_chain(&nan);
        assert_eq!(
            kin.singularity_of_wrist_chain(&nan, &lean, SINGULAR_TOLERANCE),
            Some(Singularity::Wrist)
        );
    }

    #[test]
    fn block_solve_refuses_within_the_tolerance() {
        let kin = Kinematics::manutec_r2();
        let twist = Vector6::repeat(1e-3);
        let at = |q3: f64, q5: f64| Vector6::new(0.1, 0.2, q3, 0.3, q5, 0.4);
        assert_eq!(
            kin.twist_to_joint(&at(1.0, 5e-4), &twist),
            Err(Singularity::Wrist)
        );
        assert_eq!(
            kin.twist_to_joint(&at(5e-4, 1.0), &twist),
            Err(Singularity::Elbow)
        );
        let over_the_top = Vector6::new(0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        assert_eq!(
            kin.twist_to_joint(&over_the_top, &twist),
            Err(Singularity::Elbow)
        );
    }

    /// The pose and the step of `fk_then_twist_to_joint` are those of `fk`
    /// and `twist_to_joint` to the bit, at random joints (also within the
    /// tolerance of a singularity, and not numbers).
    #[test]
    fn fk_then_twist_to_joint_is_the_two_calls() {
        let kin = Kinematics::manutec_r2();
        let mut random = math::Lcg(0x5eed);
        let mut next = || random.unit() * 6.0;
        let bits = |v: &Vector6<f64>| v.map(f64::to_bits);
        let mut refused = 0;
        for k in 0..3000 {
            let mut q = Vector6::from_fn(|_, _| next());
            match k % 10 {
                0 => q[4] = 1e-4 * next(),
                1 => q[2] = 1e-4 * next(),
                2 => q[k % 6] = f64::NAN,
                _ => {}
            }
            let wanted = Vector6::from_fn(|_, _| 1e-3 * next());
            let twist_at = |pose: &Isometry3<f64>| {
                let p = pose.translation.vector;
                let r = pose.rotation.scaled_axis();
                Vector6::new(p.x, p.y, p.z, r.x, r.y, r.z) * 1e-3 + wanted
            };
            let (twist, step) = kin.fk_then_twist_to_joint(&q, twist_at);
            let alone = twist_at(&kin.fk(&q));
            assert_eq!(bits(&twist), bits(&alone), "{q}");
            match (step, kin.twist_to_joint(&q, &alone)) {
                (Ok(a), Ok(b)) => assert_eq!(bits(&a), bits(&b), "{q}"),
                (a, b) => {
                    assert_eq!(a, b, "{q}");
                    refused += 1;
                }
            }
        }
        // the singular and not-a-number cases were among them
        assert!(refused >= 600, "{refused} refused");
    }
}
