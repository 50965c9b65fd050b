//! [`Integrator::Split`]: the first-order scheme at the fine sub-step with
//! some of its parts evaluated only at a coarse one, to find which part's
//! step its error comes from. With no part fine it is that scheme at the
//! coarse step (to rounding: the current loop takes the coarse step in
//! several exact ones); with every part fine, at the fine step.
//!
//! A coarse part is evaluated at the first fine sub-step of each coarse one,
//! with the coarse step where it integrates, and what it delivers is held
//! until its next evaluation: the servo's current reference, the current
//! driving the motors, the spring torques on the links (the gear part also
//! moves the elastic motors), the wrench; coarse links stand still between
//! their steps. A coarse reference is that of the coarse sub-step's end.
//!
//! [`Integrator::Split`]: super::Integrator::Split

use super::params::SplitParts;
use super::{elastic_drive, finite, servo, Arm, ArmFault, ContactWrench, CycleTerms, Frozen};
use fprog_core::math::clamp_abs;
use nalgebra::Vector6;

/// The fine sub-step count, the fine sub-steps per coarse one, and the fine parts.
pub(super) struct Split {
    fine_steps: usize,
    per_coarse: usize,
    fine: SplitParts,
}

impl Split {
    pub(super) fn new(fine_steps: usize, coarse: usize, fine: SplitParts) -> Self {
        Self {
            fine_steps,
            per_coarse: (fine_steps / coarse.max(1)).max(1),
            fine,
        }
    }
}

/// What the coarse parts hold between their evaluations.
struct Held {
    external: Vector6<f64>,
    reference: [f64; 6],
    delivered: [f64; 6],
    link_torque: Vector6<f64>,
}

impl Arm {
    /// The sub-steps of one cycle split into coarse and fine parts.
    pub(super) fn advance_split<F>(
        &mut self,
        split: &Split,
        frozen: &Frozen,
        terms: &CycleTerms,
        wrench_at: &mut F,
        fault: &mut Option<ArmFault>,
    ) where
        F: ContactWrench,
    {
        let (n, m, fine) = (split.fine_steps, split.per_coarse, split.fine);
        let (h, coarse_h) = (self.h, self.h * m as f64);
        let step = |fine_part: bool| if fine_part { h } else { coarse_h };
        let mut held = Held {
            external: Vector6::zeros(),
            reference: [0.0; 6],
            delivered: [0.0; 6],
            link_torque: Vector6::zeros(),
        };
        for k in 0..n {
            let due = |fine_part: bool| fine_part || k % m == 0;
            if due(fine.wrench) {
                let wrench = wrench_at.wrench_at(&self.state.q, &self.state.qd);
                held.external = if finite::all_finite([&wrench]) {
                    frozen.jacobian_transpose * wrench
                } else {
                    Vector6::zeros()
                };
            }
            let end = if fine.reference {
                k + 1
            } else {
                (k / m + 1) * m
            };
            let fraction = end as f64 / n as f64;
            let (servo_due, current_due) = (due(fine.servo), due(fine.current));
            self.split_drives(
                &mut held,
                terms,
                fraction,
                servo_due,
                step(fine.servo),
                current_due,
            );
            if due(fine.gear) {
                self.split_gears(&mut held, step(fine.gear));
            }
            if due(fine.links) {
                let h_links = step(fine.links);
                let link_torque = held.link_torque;
                let free = frozen.mass_inverse * (link_torque - frozen.bias + held.external);
                let (friction, stuck) = self.link_friction(terms, &free, h_links);
                let acceleration = free - frozen.mass_inverse * friction;
                self.integrate_links(&acceleration, &friction, &stuck, terms, h_links, fault);
            }
        }
    }

    /// The servos (if `servo_due`, integrating over `h_servo`), the current
    /// delivered (if `current_due`; a rigid drive's link torque with it) and
    /// the current loops over one fine sub-step.
    fn split_drives(
        &mut self,
        held: &mut Held,
        terms: &CycleTerms,
        fraction: f64,
        servo_due: bool,
        h_servo: f64,
        current_due: bool,
    ) {
        let p = &self.params;
        let state = &mut self.state;
        for (j, d) in p.drives.iter().enumerate() {
            if servo_due {
                let (reference, rate) = servo(p, j, terms, state, fraction);
                held.reference[j] = reference;
                if let Some(v) = rate {
                    state.integral[j] += v * h_servo;
                }
            }
            if current_due {
                held.delivered[j] = clamp_abs(state.current[j][0], d.max_current);
                if d.spring.is_none() {
                    held.link_torque[j] = d.gear_ratio * (d.torque_constant * held.delivered[j]);
                }
            }
            state.current[j] = self.current_loops[j].step(&state.current[j], held.reference[j]);
        }
    }

    /// The elastic drives' motors over `h_gear` under the held current; the
    /// spring torques on their links.
    fn split_gears(&mut self, held: &mut Held, h_gear: f64) {
        let p = &self.params;
        for (j, d) in p.drives.iter().enumerate() {
            if let Some(spring) = d.spring {
                let motor_torque = d.torque_constant * held.delivered[j];
                held.link_torque[j] =
                    elastic_drive(d, &spring, &mut self.state, j, motor_torque, h_gear);
            }
        }
    }
}
