//! Singularities, manipulability and the task-space to joint-space mapping of
//! the control signal interface (paper, Fig. 1: `delta_q = J^-1 delta_p`).
//!
//! The arm has three singularities: the wrist (q5 = 0, axes 4 and 6 aligned),
//! the elbow (sin q3 = 0: arm stretched or folded) and the shoulder (wrist
//! centre on axis 1). Near them `J^-1` grows without bound; a damped
//! least-squares step bounds the joint increment instead.

use super::Kinematics;
use nalgebra::{Matrix6, Vector6};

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

impl std::fmt::Display for Singularity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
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
        if !q.iter().all(|x| x.is_finite()) || q[4].sin().abs() < tolerance {
            return Some(Singularity::Wrist);
        }
        if q[2].sin().abs() < tolerance {
            return Some(Singularity::Elbow);
        }
        let g = &self.geometry;
        let wrist = self.chain(q).wrist_centre;
        if wrist.x.hypot(wrist.y) < tolerance * (g.upper_arm + g.forearm) {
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
    pub fn twist_to_joint(
        &self,
        q: &Vector6<f64>,
        twist: &Vector6<f64>,
    ) -> Result<Vector6<f64>, Singularity> {
        if let Some(singularity) = self.singularity(q, SINGULAR_TOLERANCE) {
            return Err(singularity);
        }
        self.jacobian(q).lu().solve(twist).ok_or(Singularity::Wrist)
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
