//! Robot kinematics (nalgebra only): the Manutec r2's forward and inverse
//! kinematics, Jacobian and singularities.
//!
//! Pure functions of joint vectors and poses: no I/O, no clock, no
//! allocation, so the controller core may call them every cycle.

pub mod manutec;
