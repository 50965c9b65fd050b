//! [`Integrator::Heun`]: the arm's sub-steps by Heun's predictor-corrector
//! (the explicit trapezoidal rule), second order where the motion is smooth.
//!
//! A sub-step evaluates the servo, the gear springs and the contact wrench
//! at its start (stage a); predicts the state at its end from them (the
//! servo's reference held, friction projected); evaluates the same at the
//! prediction (stage b); and takes the step again from its start with the
//! mean of the two stages: the servo's integrator, the spring torques, the
//! wrench and the link accelerations by the trapezoidal rule, the current
//! loop exactly under the reference ramp from stage a's to stage b's, its
//! mean over the step driving the motor. Friction is projected on that
//! step as in the first-order scheme (sticking if the torque that stops the
//! element within the step is within breakaway; sliding friction never
//! reverses a motion by itself), its viscous part at the mean of the
//! start's and the prediction's speeds.
//!
//! [`Integrator::Heun`]: super::Integrator::Heun

use super::drive::friction_over_step;
use super::{finite, hold_link, servo, Arm, ArmFault, ContactWrench, CycleTerms, Frozen, State};
use fprog_core::math::clamp_abs;
use nalgebra::Vector6;

/// What a stage evaluates at a state.
struct Stage {
    /// The servo's current reference (A).
    reference: [f64; 6],
    /// The rate of its integrator (0 where it is wound up).
    rate: [f64; 6],
    /// The elastic gears' spring-damper torques (Nm, motor side; 0 for rigid axes).
    spring: [f64; 6],
    /// The external wrench on the joints, `J^T w`.
    external: Vector6<f64>,
}

impl Arm {
    /// The sub-steps of one cycle by Heun's scheme.
    pub(super) fn advance_heun<F>(
        &mut self,
        frozen: &Frozen,
        terms: &CycleTerms,
        wrench_at: &mut F,
        fault: &mut Option<ArmFault>,
        wrench_finite: &mut bool,
    ) where
        F: ContactWrench,
    {
        let n = self.params.substeps;
        let mut ignored = None;
        for s in 0..n {
            let start = self.state;
            let a = self.stage(
                &start,
                frozen,
                terms,
                s as f64 / n as f64,
                wrench_at,
                wrench_finite,
            );
            let predicted = self.combine(&start, &start, &a, &a, frozen, terms, &mut ignored);
            let fraction = (s + 1) as f64 / n as f64;
            let b = self.stage(
                &predicted,
                frozen,
                terms,
                fraction,
                wrench_at,
                wrench_finite,
            );
            self.state = self.combine(&start, &predicted, &a, &b, frozen, terms, fault);
        }
    }

    /// The servo, the springs and the wrench at `state`, the reference
    /// `fraction` of the way through the cycle.
    fn stage<F>(
        &self,
        state: &State,
        frozen: &Frozen,
        terms: &CycleTerms,
        fraction: f64,
        wrench_at: &mut F,
        wrench_finite: &mut bool,
    ) -> Stage
    where
        F: ContactWrench,
    {
        let p = &self.params;
        let wrench = wrench_at.wrench_at(&state.q, &state.qd);
        let external = if finite::all_finite([&wrench]) {
            frozen.jacobian_transpose * wrench
        } else {
            *wrench_finite = false;
            Vector6::zeros()
        };
        let mut stage = Stage {
            reference: [0.0; 6],
            rate: [0.0; 6],
            spring: [0.0; 6],
            external,
        };
        for (j, d) in p.drives.iter().enumerate() {
            let (reference, rate) = servo(p, j, terms, state, fraction);
            stage.reference[j] = reference;
            stage.rate[j] = rate.unwrap_or(0.0);
            if let Some(spring) = d.spring {
                let ratio = d.gear_ratio;
                stage.spring[j] = spring.stiffness * (state.motor_angle[j] - ratio * state.q[j])
                    + spring.damping * (state.motor_speed[j] - ratio * state.qd[j]);
            }
        }
        stage
    }

    /// The step from `start` with the means of stages `a` (at `start`) and
    /// `b` (at `predicted`); with `b` = `a` and `predicted` = `start`, the
    /// predictor. Joint-limit faults go into `fault`.
    #[allow(clippy::too_many_arguments)]
    fn combine(
        &self,
        start: &State,
        predicted: &State,
        a: &Stage,
        b: &Stage,
        frozen: &Frozen,
        terms: &CycleTerms,
        fault: &mut Option<ArmFault>,
    ) -> State {
        let p = &self.params;
        let h = self.h;
        let mut next = *start;
        let mut link_torque = Vector6::zeros();
        for (j, d) in p.drives.iter().enumerate() {
            next.integral[j] += 0.5 * h * (a.rate[j] + b.rate[j]);
            let (current, mean) =
                self.current_ramps[j].step(&start.current[j], a.reference[j], b.reference[j]);
            next.current[j] = current;
            let motor_torque = d.torque_constant * clamp_abs(mean, d.max_current);
            if d.spring.is_none() {
                link_torque[j] = d.gear_ratio * motor_torque;
                continue;
            }
            let spring = 0.5 * (a.spring[j] + b.spring[j]);
            let driving = motor_torque - spring;
            let (speed, inertia) = (start.motor_speed[j], d.motor_inertia);
            let mean_speed = 0.5 * (speed + predicted.motor_speed[j]);
            let (friction, stuck) =
                friction_over_step(&d.friction, inertia, speed, mean_speed, driving, h);
            let new_speed = if stuck {
                0.0
            } else {
                speed + h * (driving - friction) / inertia
            };
            let friction_stops = (h * friction / inertia).abs() >= speed.abs();
            next.motor_speed[j] = if new_speed * speed < 0.0 && friction_stops {
                0.0
            } else {
                new_speed
            };
            next.motor_angle[j] += 0.5 * h * (speed + next.motor_speed[j]);
            link_torque[j] = d.gear_ratio * spring;
        }
        let external = 0.5 * (a.external + b.external);
        let free = frozen.mass_inverse * (link_torque - frozen.bias + external);
        self.links(start, predicted, &free, frozen, terms, &mut next, fault);
        next
    }

    /// The links' friction and step from `start` under the accelerations
    /// `free` without friction, into `next`; a rigid drive's motor follows its link.
    #[allow(clippy::too_many_arguments)]
    fn links(
        &self,
        start: &State,
        predicted: &State,
        free: &Vector6<f64>,
        frozen: &Frozen,
        terms: &CycleTerms,
        next: &mut State,
        fault: &mut Option<ArmFault>,
    ) {
        let (p, h) = (&self.params, self.h);
        let mut friction = Vector6::zeros();
        let mut stuck = [false; 6];
        for (j, d) in p.drives.iter().enumerate() {
            if d.spring.is_none() {
                let (speed, effective) = (start.qd[j], terms.effective[j]);
                let mean_speed = 0.5 * (speed + predicted.qd[j]);
                (friction[j], stuck[j]) = friction_over_step(
                    &d.friction,
                    effective,
                    speed,
                    mean_speed,
                    effective * free[j],
                    h,
                );
            }
        }
        let acceleration = free - frozen.mass_inverse * friction;
        for (j, d) in p.drives.iter().enumerate() {
            let speed = start.qd[j];
            let new_speed = speed + h * acceleration[j];
            let friction_stops = (h * friction[j] * terms.mobility[j]).abs() >= speed.abs();
            let reverses = friction[j] != 0.0 && new_speed * speed < 0.0 && friction_stops;
            next.qd[j] = if stuck[j] || reverses { 0.0 } else { new_speed };
            next.q[j] = start.q[j] + 0.5 * h * (speed + next.qd[j]);
            hold_link(p, j, d, next, fault);
        }
    }
}
