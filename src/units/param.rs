//! The wording of the controller core's [`ParamError`] with units: the core
//! reports which parameter broke which bound in SI values, and this is the
//! message a user reads (`velocity 3000 mm/s exceeds the axis's limit of
//! 500 mm/s`), written with [`Quantity`] as every other quantity fprog prints.

use std::fmt;

use super::{format_number, Dim, Quantity};
use crate::control::ParamError;

/// A [`ParamError`] as a message: `format!("axis z: {}", ParamMessage(&e))`.
#[derive(Clone, Copy, Debug)]
pub struct ParamMessage<'a>(pub &'a ParamError);

impl fmt::Display for ParamMessage<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self.0 {
            ParamError::NotFinite { name } => {
                write!(f, "parameter `{name}` is not a finite number")
            }
            ParamError::NotPositive { name, value } => {
                write!(f, "parameter `{name}` must be positive, but is {value:?}")
            }
            ParamError::Negative { name, value } => {
                write!(f, "parameter `{name}` must not be negative, but is {value:?}")
            }
            ParamError::DelayTooLong { cycles, max } => write!(
                f,
                "the sensor dead time of {cycles} cycles exceeds the {max} cycles the predictor models"
            ),
            ParamError::VelocityAboveLimit {
                value,
                limit,
                rotational,
            } => write!(
                f,
                "velocity {} exceeds the axis's limit of {}",
                speed(value, rotational),
                speed(limit, rotational)
            ),
            ParamError::ModelOverflow { omega, zeta } => write!(
                f,
                "the position-loop model with servo_omega = {} and servo_zeta = {} overflows when discretised",
                Quantity::new(omega, Dim::RATE),
                format_number(zeta)
            ),
            ParamError::PoleTooFast { c, cycle } => write!(
                f,
                "c = {} is too fast for a cycle of {} (c * cycle must be below 1)",
                Quantity::new(c, Dim::RATE),
                Quantity::new(cycle, Dim::TIME)
            ),
        }
    }
}

/// A velocity as a user reads it: mm/s on a translational axis, rad/s on a
/// rotational one.
fn speed(v: f64, rotational: bool) -> Quantity {
    let dim = if rotational {
        Dim::ANGULAR_VELOCITY
    } else {
        Dim::VELOCITY
    };
    Quantity::new(v, dim)
}
