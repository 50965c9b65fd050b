//! The decoupled plant of the paper's simulations (section 2, Fig. 2): six
//! independent task-space coordinates, each following the position-loop model
//! G_r(s) = omega² / (s² + 2 zeta omega s + omega²) from its held set point,
//! discretised exactly (zero-order hold), not by forward Euler.

use crate::control::model::SecondOrder;
use crate::control::Six;

/// A held set point's term `bd u` in the position and the velocity of
/// each loop ([`Decoupled::input`]).
#[derive(Clone, Copy, Debug)]
pub struct Held {
    position: Six,
    velocity: Six,
}

/// Six decoupled position loops.
#[derive(Clone, Debug)]
pub struct Decoupled {
    /// e^{A dt} by rows, and the held input's gain, of every loop.
    a: [[f64; 2]; 2],
    b: [f64; 2],
    /// Positions and velocities, each in an array of its own (the six
    /// loops then step together, two to an instruction).
    position: Six,
    velocity: Six,
}

impl Decoupled {
    /// Six loops with `omega` (1/s) and `zeta`, advanced in ticks of `tick`
    /// seconds, at rest at 0.
    pub fn new(omega: f64, zeta: f64, tick: f64) -> Decoupled {
        let m = SecondOrder::new(omega, zeta, tick);
        Decoupled {
            a: [[m.ad[(0, 0)], m.ad[(0, 1)]], [m.ad[(1, 0)], m.ad[(1, 1)]]],
            b: [m.bd[0], m.bd[1]],
            position: [0.0; 6],
            velocity: [0.0; 6],
        }
    }

    /// Advances one tick with the set point `p_des` held: for each loop
    /// `SecondOrder::step`'s `ad x + bd u`, the same operations in the same
    /// order.
    #[inline]
    pub fn tick(&mut self, p_des: &Six) {
        let input = self.input(p_des);
        self.tick_held(&input);
    }

    /// The set point `p_des`'s term `bd u` of every loop: the same on
    /// every tick it is held for, so computed once a cycle.
    #[inline]
    pub fn input(&self, p_des: &Six) -> Held {
        let [b0, b1] = self.b;
        Held {
            position: p_des.map(|u| b0 * u),
            velocity: p_des.map(|u| b1 * u),
        }
    }

    /// [`Decoupled::tick`] with the held set point's term computed.
    #[inline]
    pub fn tick_held(&mut self, input: &Held) {
        let [[a00, a01], [a10, a11]] = self.a;
        for i in 0..6 {
            let (x, v) = (self.position[i], self.velocity[i]);
            self.position[i] = (a00 * x + a01 * v) + input.position[i];
            self.velocity[i] = (a10 * x + a11 * v) + input.velocity[i];
        }
    }

    /// Actual positions.
    pub fn position(&self) -> Six {
        self.position
    }

    /// Actual positions, in place.
    #[inline]
    pub fn position_ref(&self) -> &Six {
        &self.position
    }

    /// Actual velocities, in place.
    #[inline]
    pub fn velocity_ref(&self) -> &Six {
        &self.velocity
    }

    /// Actual velocities.
    pub fn velocity(&self) -> Six {
        self.velocity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_compose_to_a_cycle() {
        // Two 1 ms ticks with the input held equal one exact 2 ms step.
        let mut fine = Decoupled::new(50.0, 0.75, 0.001);
        let mut coarse = Decoupled::new(50.0, 0.75, 0.002);
        let u = [0.001, 0.0, -0.002, 0.0, 0.0, 0.01];
        for _ in 0..100 {
            fine.tick(&u);
            fine.tick(&u);
            coarse.tick(&u);
        }
        for i in 0..6 {
            assert!((fine.position()[i] - coarse.position()[i]).abs() < 1e-15);
        }
    }

    #[test]
    fn a_tick_is_the_loop_models_step_to_the_bit() {
        let model = SecondOrder::new(50.0, 0.75, 0.001);
        let mut plant = Decoupled::new(50.0, 0.75, 0.001);
        let mut loops = [nalgebra::Vector2::zeros(); 6];
        let mut u = [0.0; 6];
        for k in 0..2000 {
            for (i, u) in u.iter_mut().enumerate() {
                // steps, ramps and a sine: every sign and many magnitudes
                *u = match (k / 250 + i) % 3 {
                    0 => 1e-3 * (i as f64 + 1.0),
                    1 => -2e-4 * k as f64,
                    _ => (0.01 * (k * (i + 1)) as f64).sin(),
                };
            }
            plant.tick(&u);
            for (x, &u) in loops.iter_mut().zip(&u) {
                model.step(x, u);
            }
            for (i, x) in loops.iter().enumerate() {
                assert_eq!(plant.position()[i].to_bits(), x[0].to_bits());
                assert_eq!(plant.velocity()[i].to_bits(), x[1].to_bits());
            }
        }
    }
}
