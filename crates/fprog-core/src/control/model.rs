//! Discrete models of the position loop G_r (eq. 5) and the sensor G_s (eq. 6),
//! discretised exactly with a zero-order hold on the input.
//!
//! The same discretisation drives the decoupled plant of `sim` and the
//! predictor of the force controller, so that a perfect model predicts the
//! plant to rounding error.

use nalgebra::{Matrix2, Matrix3, Vector2};

use crate::math::{self, exp};

/// G_r(s) = omega^2 / (s^2 + 2 zeta omega s + omega^2) in state space
/// (position, velocity), discretised with a zero-order hold over `dt`:
/// `x[k+1] = ad * x[k] + bd * u[k]`, output `x[k].0`.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct SecondOrder {
    /// State transition e^{A dt}.
    pub ad: Matrix2<f64>,
    /// Input gain of the held input.
    pub bd: Vector2<f64>,
}

impl SecondOrder {
    /// The exact ZOH discretisation of G_r with `omega` (1/s) and `zeta` over
    /// `dt` (s), from the matrix exponential of the augmented system.
    pub fn new(omega: f64, zeta: f64, dt: f64) -> SecondOrder {
        let w2 = omega * omega;
        #[rustfmt::skip]
        let augmented = Matrix3::new(
            0.0, 1.0, 0.0,
            -w2, -2.0 * zeta * omega, w2,
            0.0, 0.0, 0.0,
        ) * dt;
        let m = math::exp_matrix3(&augmented);
        SecondOrder {
            ad: Matrix2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]),
            bd: Vector2::new(m[(0, 2)], m[(1, 2)]),
        }
    }

    /// False when the discretisation overflowed (omega or zeta so large
    /// that the matrix exponential is not finite).
    pub fn is_finite(&self) -> bool {
        self.ad.iter().chain(self.bd.iter()).all(|x| x.is_finite())
    }

    /// Advances the state by one step with the held input `u`.
    #[inline]
    pub fn step(&self, x: &mut Vector2<f64>, u: f64) {
        *x = self.ad * *x + self.bd * u;
    }
}

/// The largest sensor dead time the predictor models, in cycles.
pub const MAX_DELAY_CYCLES: usize = 64;

/// The predictor's sensor model G_s(z) (eq. 6): a dead time of whole cycles
/// and a first-order lag a_s/(s + a_s), discretised with a zero-order hold.
/// A bandwidth of `None` is an ideal (instantaneous) sensor.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct SensorModel {
    delay: usize,
    /// e^{-a_s T}, or 0 for an ideal sensor.
    pole: f64,
    ring: [f64; MAX_DELAY_CYCLES],
    head: usize,
    lag: f64,
}

impl SensorModel {
    /// A sensor with `delay_cycles` of dead time (at most
    /// [`MAX_DELAY_CYCLES`]) and first-order bandwidth `bandwidth` (1/s),
    /// sampled every `cycle` seconds, starting at rest at `initial`.
    pub fn new(
        delay_cycles: usize,
        bandwidth: Option<f64>,
        cycle: f64,
        initial: f64,
    ) -> SensorModel {
        let delay = delay_cycles.min(MAX_DELAY_CYCLES);
        SensorModel {
            delay,
            pole: bandwidth.map_or(0.0, |a| exp(-a * cycle)),
            ring: [initial; MAX_DELAY_CYCLES],
            head: 0,
            lag: initial,
        }
    }

    /// Feeds the model's input for this cycle and returns its output: the
    /// input `delay` cycles ago, through the first-order lag.
    #[inline]
    pub fn step(&mut self, input: f64) -> f64 {
        let delayed = if self.delay == 0 {
            input
        } else {
            let out = self.ring[self.head];
            self.ring[self.head] = input;
            self.head = (self.head + 1) % self.delay;
            out
        };
        self.lag = self.pole * self.lag + (1.0 - self.pole) * delayed;
        self.lag
    }

    /// Shifts every stored value by `offset`: used when the correction is
    /// taken into the plan and the model's coordinates move with it.
    pub fn shift(&mut self, offset: f64) {
        for v in &mut self.ring[..self.delay] {
            *v += offset;
        }
        self.lag += offset;
    }

    /// The model's last output.
    pub fn output(&self) -> f64 {
        self.lag
    }

    /// The dead time in cycles.
    pub fn delay_cycles(&self) -> usize {
        self.delay
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed form of the ZOH step response of an underdamped second-order
    /// system, y(t) = 1 - e^{-zeta w t}(cos(wd t) + zeta w / wd sin(wd t)).
    fn step_response(omega: f64, zeta: f64, t: f64) -> f64 {
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        1.0 - (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
    }

    #[test]
    fn discretisation_matches_the_continuous_step_response_at_the_samples() {
        let g = SecondOrder::new(50.0, 0.75, 0.002);
        let mut x = Vector2::zeros();
        for k in 1..=200 {
            g.step(&mut x, 1.0);
            let exact = step_response(50.0, 0.75, k as f64 * 0.002);
            assert!((x[0] - exact).abs() < 1e-12, "k={k}: {} vs {exact}", x[0]);
        }
    }

    #[test]
    fn sensor_model_delays_by_whole_cycles() {
        let mut s = SensorModel::new(5, None, 0.002, 0.0);
        let out: [f64; 8] = core::array::from_fn(|k| s.step(if k >= 1 { 1.0 } else { 0.0 }));
        assert_eq!(out, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0]);
    }

    #[test]
    fn sensor_model_lag_has_unit_gain() {
        let mut s = SensorModel::new(0, Some(120.0), 0.002, 0.0);
        let mut y = 0.0;
        for _ in 0..1000 {
            y = s.step(2.0);
        }
        assert!((y - 2.0).abs() < 1e-12);
        let first = SensorModel::new(0, Some(120.0), 0.002, 0.0).step(1.0);
        assert!((first - (1.0 - (-0.24f64).exp())).abs() < 1e-15);
    }
}
