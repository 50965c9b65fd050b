//! The low-pass filters of the predictive controller (sections 4-5, Fig. 7)
//! and the limiter of corrective velocity and acceleration.
//!
//! State variables follow the paper: `x1 = δp` (the positional increment of
//! one cycle) and `x2 = p_cor` (their sum, eq. 2).

use crate::math::{clamp_abs, exp, E};

/// Feedback gains of the second-order filter, eq. 16: both poles of the
/// closed loop of eq. 14-15 at z = e^{-cT}. Returns `(k1, k2)`.
pub fn second_order_gains(c: f64, cycle: f64) -> (f64, f64) {
    let a = exp(-c * cycle);
    (1.5 - a - 0.5 * a * a, 1.0 - 2.0 * a + a * a)
}

/// Gain g of the first-order filter `δp = g (p*_des - x2)` of Fig. 4: the
/// P-unit c in front of the plant model's integrator, so g = c T (a first-order
/// system with its pole at s = -c, section 4).
pub fn first_order_gain(c: f64, cycle: f64) -> f64 {
    c * cycle
}

/// The velocity limit that keeps the acceleration-limited second-order
/// filter stable, eq. 18: v_max = e · a_max / c.
pub fn eq18_velocity_limit(a_max: f64, c: f64) -> f64 {
    E * a_max / c
}

/// Corrective velocity and acceleration limits of one axis, stored per
/// cycle as the largest increment and the largest change of increment.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Limiter {
    /// Largest |δp| = v_max · T.
    pub max_step: f64,
    /// Largest |δp_k - δp_{k-1}| = a_max · T².
    pub max_step_change: f64,
}

impl Limiter {
    /// Limits for `v_max` (per second) and `a_max` (per second squared).
    pub fn new(v_max: f64, a_max: f64, cycle: f64) -> Limiter {
        Limiter {
            max_step: v_max * cycle,
            max_step_change: a_max * cycle * cycle,
        }
    }

    /// The increment that comes closest to `wanted` from `previous` within
    /// the limits: the velocity limit first, then the acceleration limit,
    /// which always holds. For |previous| within the velocity limit this is
    /// Fig. 7's limiter of u followed by the limiter of x1; above it (after a
    /// switch to a lower limit) the axis decelerates at a_max.
    #[inline]
    pub fn limit(&self, previous: f64, wanted: f64) -> f64 {
        let target = clamp_abs(wanted, self.max_step);
        previous + clamp_abs(target - previous, self.max_step_change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_place_a_double_pole_at_e_to_the_minus_c_t() {
        // Characteristic polynomial of eq. 14 closed with eq. 15:
        // z^2 - (2 - k1 - k2/2) z + (1 - k1 + k2/2) must equal (z - a)^2.
        for (c, t) in [(50.0, 0.002), (20.0, 0.002), (30.0, 0.001), (5.0, 0.01)] {
            let (k1, k2) = second_order_gains(c, t);
            let a = (-c * t as f64).exp();
            assert!((2.0 - k1 - k2 / 2.0 - 2.0 * a).abs() < 1e-15);
            assert!((1.0 - k1 + k2 / 2.0 - a * a).abs() < 1e-15);
        }
    }

    #[test]
    fn gains_for_c_50_and_2_ms() {
        let (k1, k2) = second_order_gains(50.0, 0.002);
        let a = (-0.1f64).exp();
        assert!((k1 - (1.5 - a - 0.5 * a * a)).abs() < 1e-15);
        // Figures computed by hand: a = 0.904837418, k1 = 0.185797205, k2 = 0.009055917
        assert!((k1 - 0.185_797_205).abs() < 1e-8, "{k1}");
        assert!((k2 - 0.009_055_917).abs() < 1e-8, "{k2}");
    }

    #[test]
    fn first_order_loop_has_its_slow_pole_near_e_to_the_minus_c_t() {
        // With the trapezoidal sum of eq. 2 the loop is
        // z^2 - (1 - g/2) z + g/2; its slow root approximates e^{-cT}.
        let (c, t) = (50.0, 0.002);
        let g = first_order_gain(c, t);
        let b = 1.0 - g / 2.0;
        let slow = 0.5 * (b + (b * b - 2.0 * g).sqrt());
        // 0.894 for c = 50/s, T = 2 ms: a continuous pole at -56/s.
        let pole = -slow.ln() / t;
        assert!((pole - c).abs() < 0.15 * c, "{pole}");
    }

    #[test]
    fn eq18() {
        assert!((eq18_velocity_limit(0.1, 50.0) - 0.005_436_563_656_918_09).abs() < 1e-15);
    }

    #[test]
    fn limiter_holds_both_limits() {
        let l = Limiter::new(0.01, 1.0, 0.002);
        assert_eq!(l.limit(0.0, 1.0), 4e-6);
        // above a lowered velocity limit: decelerate at a_max, no jump
        let fast = 0.1 * 0.002;
        assert!((l.limit(fast, 0.0) - (fast - 4e-6)).abs() < 1e-18);
        assert_eq!(l.limit(1.9e-5, 1.0), 2e-5);
    }
}
