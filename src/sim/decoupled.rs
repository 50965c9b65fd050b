//! The decoupled plant of the paper's simulations (section 2, Fig. 2): six
//! independent task-space coordinates, each following the position-loop model
//! G_r(s) = omega² / (s² + 2 zeta omega s + omega²) from its held set point,
//! discretised exactly (zero-order hold), not by forward Euler.

use nalgebra::Vector2;

use crate::control::model::SecondOrder;
use crate::control::Six;

/// Six decoupled position loops.
#[derive(Clone, Debug)]
pub struct Decoupled {
    loop_model: SecondOrder,
    /// (position, velocity) of each coordinate.
    state: [Vector2<f64>; 6],
}

impl Decoupled {
    /// Six loops with `omega` (1/s) and `zeta`, advanced in ticks of `tick`
    /// seconds, at rest at 0.
    pub fn new(omega: f64, zeta: f64, tick: f64) -> Decoupled {
        Decoupled {
            loop_model: SecondOrder::new(omega, zeta, tick),
            state: [Vector2::zeros(); 6],
        }
    }

    /// Advances one tick with the set point `p_des` held.
    #[inline]
    pub fn tick(&mut self, p_des: &Six) {
        for (x, &u) in self.state.iter_mut().zip(p_des) {
            self.loop_model.step(x, u);
        }
    }

    /// Actual positions.
    pub fn position(&self) -> Six {
        core::array::from_fn(|i| self.state[i][0])
    }

    /// Actual velocities.
    pub fn velocity(&self) -> Six {
        core::array::from_fn(|i| self.state[i][1])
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
}
