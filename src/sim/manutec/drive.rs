//! The parts of a drive train that need care at a fixed step: the current
//! loop, discretised exactly, and stick-slip friction by projection.

use super::params::Friction;
use nalgebra::{Matrix2, Matrix3, Vector2};

/// The current loop `I/I_ref = w²/(s² + 2Dws + w²)` discretised exactly for a
/// current reference held over each step (zero-order hold), so it is stable
/// and exact for any `w h` (MANUTEC.md: w h is 1 to 2 at 0.25 ms).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CurrentLoop {
    /// State transition over one step.
    transition: Matrix2<f64>,
    /// Response over one step to a unit reference.
    input: Vector2<f64>,
}

impl CurrentLoop {
    /// The loop of natural frequency `omega` (rad/s) and damping `damping` at step `h` (s).
    pub(crate) fn new(omega: f64, damping: f64, h: f64) -> Self {
        // exp([[A, B], [0, 0]] h) holds exp(A h) and the integral of exp(A s) B.
        #[rustfmt::skip]
        let augmented = Matrix3::new(
            0.0, 1.0, 0.0,
            -omega * omega, -2.0 * damping * omega, omega * omega,
            0.0, 0.0, 0.0,
        ) * h;
        let exp = augmented.exp();
        Self {
            transition: exp.fixed_view::<2, 2>(0, 0).into_owned(),
            input: exp.fixed_view::<2, 1>(0, 2).into_owned(),
        }
    }

    /// The state `[i, di/dt]` after one step with reference `reference` (A).
    pub(crate) fn step(&self, state: &Vector2<f64>, reference: f64) -> Vector2<f64> {
        self.transition * state + self.input * reference
    }
}

/// Friction torque on an element of inertia `inertia` turning at `speed`,
/// with `driving` the sum of all other torques on it, over a step `h`
/// (MANUTEC.md's recipe): if the torque that would stop it within the step is
/// within breakaway, it sticks and friction is that torque (`true` returned);
/// otherwise it slides with `sign (Rv0 + Rv1 |w|)`.
pub(crate) fn friction_torque(
    friction: &Friction,
    inertia: f64,
    speed: f64,
    driving: f64,
    h: f64,
) -> (f64, bool) {
    let stop = inertia * speed / h + driving;
    if stop.abs() <= friction.breakaway {
        return (stop, true);
    }
    let direction = if speed != 0.0 {
        speed.signum()
    } else {
        stop.signum()
    };
    (
        direction * (friction.coulomb + friction.viscous * speed.abs()),
        false,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The discretised loop's step response matches the closed-form second-order response.
    #[test]
    fn current_loop_matches_the_continuous_step_response() {
        let (omega, damping, h) = (5500.0, 0.6, 0.25e-3);
        let current = CurrentLoop::new(omega, damping, h);
        let mut state = Vector2::zeros();
        let omega_d = omega * (1.0f64 - damping * damping).sqrt();
        for n in 1..=20 {
            state = current.step(&state, 1.0);
            let t = n as f64 * h;
            let exact = 1.0
                - (-damping * omega * t).exp()
                    * ((omega_d * t).cos() + damping * omega / omega_d * (omega_d * t).sin());
            assert!(
                (state[0] - exact).abs() < 1e-12,
                "step {n}: {} vs {exact}",
                state[0]
            );
        }
    }

    #[test]
    fn friction_sticks_below_breakaway_and_slides_above() {
        let friction = Friction::new(0.4, 0.01, 1.0);
        let (torque, stuck) = friction_torque(&friction, 1e-3, 0.0, 0.3, 1e-3);
        assert!(stuck && (torque - 0.3).abs() < 1e-15);
        let (torque, stuck) = friction_torque(&friction, 1e-3, 2.0, 0.0, 1e-3);
        assert!(!stuck && (torque - 0.42).abs() < 1e-15);
    }
}
