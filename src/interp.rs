//! The interpreter: runs checked programs on a target.
