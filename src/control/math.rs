//! Elementary functions for the core, taken through nalgebra's `ComplexField`
//! so that the core needs nothing of `std` beyond what `core` and nalgebra
//! (with `libm` on an embedded target) provide.

use nalgebra::ComplexField;

/// e^x.
pub fn exp(x: f64) -> f64 {
    ComplexField::exp(x)
}

/// Square root.
pub fn sqrt(x: f64) -> f64 {
    ComplexField::sqrt(x)
}

/// Euler's number, e (eq. 18).
pub const E: f64 = core::f64::consts::E;

/// Clamps `x` into `[-limit, limit]` (`limit >= 0`).
#[inline]
pub fn clamp_abs(x: f64, limit: f64) -> f64 {
    x.clamp(-limit, limit)
}
