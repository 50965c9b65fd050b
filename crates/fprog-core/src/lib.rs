//! fprog's controller core and robot kinematics, apart from the language so
//! that the compiler holds them to what the rest of fprog relies on:
//! `#![no_std]` and without `alloc`, so no I/O, no clock, no heap; only
//! `core`, nalgebra and the elementary functions of [`math`].
//!
//! - [`control`]: the controller core of the paper "High-bandwidth force and
//!   impedance control for industrial robots": per axis of a task frame,
//!   force, impedance, distance, velocity and position control, limiters,
//!   bumpless switching and supervision.
//! - [`robot`]: the Manutec r2's forward and inverse kinematics, Jacobian,
//!   singularities and tool loads.
//! - [`math`]: every elementary float function the two call, from std with
//!   the feature `std` (what fprog's interpreter uses, so that its traces are
//!   bit for bit those of std's functions) and from the `libm` crate without.
//!
//! Errors are typed values (which parameter, which bound); the wording with
//! units a user reads is the interpreter's.

#![no_std]

pub mod control;
pub mod math;
pub mod robot;
