//! The interpreter: runs checked programs on a target.

pub mod lockstep;
