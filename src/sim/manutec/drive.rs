//! The parts of a drive train that need care at a fixed step: the current
//! loop, discretised exactly, and stick-slip friction by projection.

use super::params::Friction;
use nalgebra::{Matrix2, Matrix3, Matrix5, RowVector2, Vector2};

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

/// The current loop of [`CurrentLoop`] discretised exactly for a reference
/// that moves linearly from `r0` to `r1` over the step (first-order hold), with
/// the mean current over the step: what a second-order scheme needs of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CurrentRamp {
    transition: Matrix2<f64>,
    /// Response to a held unit reference, and to a unit rise over the step.
    held: Vector2<f64>,
    rise: Vector2<f64>,
    /// The mean current over the step: from the state, the held reference and the rise.
    mean_state: RowVector2<f64>,
    mean_held: f64,
    mean_rise: f64,
}

impl CurrentRamp {
    /// The loop of natural frequency `omega` (rad/s) and damping `damping` at step `h` (s).
    pub(crate) fn new(omega: f64, damping: f64, h: f64) -> Self {
        // States i, di/dt, the integral of i, the reference r and its slope.
        #[rustfmt::skip]
        let augmented = Matrix5::new(
            0.0, 1.0, 0.0, 0.0, 0.0,
            -omega * omega, -2.0 * damping * omega, 0.0, omega * omega, 0.0,
            1.0, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, 0.0, 0.0, 0.0,
        ) * h;
        let exp = augmented.exp();
        Self {
            transition: exp.fixed_view::<2, 2>(0, 0).into_owned(),
            held: exp.fixed_view::<2, 1>(0, 3).into_owned(),
            rise: exp.fixed_view::<2, 1>(0, 4).into_owned() / h,
            mean_state: exp.fixed_view::<1, 2>(2, 0).into_owned() / h,
            mean_held: exp[(2, 3)] / h,
            mean_rise: exp[(2, 4)] / (h * h),
        }
    }

    /// The state after one step with the reference moving from `r0` to `r1`,
    /// and the mean current over it.
    pub(crate) fn step(&self, state: &Vector2<f64>, r0: f64, r1: f64) -> (Vector2<f64>, f64) {
        let rise = r1 - r0;
        let next = self.transition * state + self.held * r0 + self.rise * rise;
        let mean = (self.mean_state * state)[0] + self.mean_held * r0 + self.mean_rise * rise;
        (next, mean)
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
    friction_over_step(friction, inertia, speed, speed, driving, h)
}

/// [`friction_torque`] with the viscous part at `mean_speed` (the speed
/// over the step, of the same sign as `speed` when sliding) instead of at `speed`.
pub(crate) fn friction_over_step(
    friction: &Friction,
    inertia: f64,
    speed: f64,
    mean_speed: f64,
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
    let viscous = if mean_speed * direction > 0.0 {
        mean_speed.abs()
    } else {
        speed.abs()
    };
    (
        direction * (friction.coulomb + friction.viscous * viscous),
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

    /// The ramp discretisation against a fine simulation of the continuous loop.
    #[test]
    fn current_ramp_matches_a_fine_integration() {
        let (omega, damping, h) = (5500.0, 0.6, 1e-3);
        let ramp = CurrentRamp::new(omega, damping, h);
        let start = Vector2::new(0.3, -200.0);
        let (r0, r1) = (1.0, 2.5);
        let (next, mean) = ramp.step(&start, r0, r1);
        let steps = 200_000;
        let dt = h / steps as f64;
        let (mut x, mut integral) = (start, 0.0);
        for k in 0..steps {
            // Midpoint rule on the continuous loop.
            let t = (k as f64 + 0.5) * dt;
            let r = r0 + (r1 - r0) * t / h;
            let f = |x: Vector2<f64>| {
                Vector2::new(
                    x[1],
                    omega * omega * (r - x[0]) - 2.0 * damping * omega * x[1],
                )
            };
            let half = x + f(x) * (dt / 2.0);
            integral += half[0] * dt;
            x += f(half) * dt;
        }
        assert!((next - x).amax() < 1e-6 * x.amax(), "{next} vs {x}");
        assert!(
            (mean - integral / h).abs() < 1e-8,
            "{mean} vs {}",
            integral / h
        );
        // A held reference: the same state as the zero-order-hold loop.
        let held = CurrentLoop::new(omega, damping, h).step(&start, r0);
        assert!((ramp.step(&start, r0, r0).0 - held).amax() < 1e-9);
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
