//! Simulated plants: the decoupled axes of the paper, the Manutec r2, the
//! world they touch and their sensors.
pub mod manutec;
