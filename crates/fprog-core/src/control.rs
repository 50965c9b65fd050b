//! The controller core of the paper: per axis of a task frame it turns set
//! points and measurements into increments of the correction p_cor of the
//! planned path (eq. 2-4), with the predictive force and impedance
//! controller (sections 4-8), distance, velocity and position control
//! (section 9), limiters (Fig. 7, eq. 18), bumpless switch-over and
//! supervision.
//!
//! Pure: no I/O, no clock, no heap allocation, no language types; the crate
//! is `no_std` without `alloc`, so the compiler holds it to that. The
//! elementary functions are [`crate::math`]'s. Errors are typed
//! ([`ParamError`]: which parameter, which value); their wording is the
//! interpreter's. Time is the cycle handed in; one call to
//! [`TaskCore::step`] advances one cycle, deterministically.

pub mod axis;
pub mod bank;
pub mod filter;
pub mod mode;
pub mod model;
pub mod params;
pub mod task;

pub use axis::{Axis, AxisDefaults, AxisInput, AxisOutput, Fault};
pub use mode::ModeKind;
pub use params::{Contact, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, ParamError};
pub use task::{Six, TaskCore, TaskInput, TaskOutput, AXES};
