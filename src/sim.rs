//! The simulator: the decoupled axes of the paper and the Manutec r2
//! ([`arm`], [`manutec`]), the world they touch, their sensors, injected
//! faults, and the simulated target built of them ([`target::Sim`], built
//! by [`target::Simulator`]). Only the caller that chooses the target (the
//! command line, the REPL, tests) uses this module: the interpreter and the
//! checker do not.

pub mod arm;
pub mod decoupled;
pub mod fault;
pub mod manutec;
pub mod sensor;
pub mod target;
pub mod world;
