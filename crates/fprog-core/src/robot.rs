//! Robot kinematics (nalgebra only): the Manutec r2's forward and inverse
//! kinematics, Jacobian and singularities, and tool loads.
//!
//! Pure functions of joint vectors and poses: no I/O, no clock, no
//! allocation (the crate is `no_std` without `alloc`), so the controller core
//! may call them every cycle. The elementary functions are [`crate::math`]'s.

pub mod load;
pub mod manutec;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// A pose as six coordinates: translation (m) and rotation vector (rad).
pub type Pose6 = [f64; 6];

/// The isometry of six pose coordinates.
pub fn pose_of(p: &Pose6) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(p[3], p[4], p[5])),
    )
}

/// The six coordinates of an isometry.
pub fn six_of(iso: &Isometry3<f64>) -> Pose6 {
    let t = iso.translation.vector;
    let r = iso.rotation.scaled_axis();
    [t[0], t[1], t[2], r[0], r[1], r[2]]
}
