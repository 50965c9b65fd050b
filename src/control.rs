//! The controller core of the paper (Hirzinger-style inner-loop force control
//! with a predictive, Smith-predictor-like force and impedance controller).
//!
//! Pure: no I/O, no clock, no heap allocation per cycle, no language types.
//! Time is the cycle count handed in; one call advances one cycle.

pub mod mode;

pub use mode::ModeKind;
