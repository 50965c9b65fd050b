//! The simulated Manutec r2's six joints: drives, gears, links and the joint
//! position servos that fprog's target drives every control cycle.
//!
//! Built on the DFVLR figures of the Manutec r3 (see [`params`] and
//! `docs/manutec.md`); the r2's own are not public. Per joint:
//! the axis cascade of MSL's RobotR3 in motor coordinates (position P, velocity
//! PI, with velocity and acceleration feed-forward), an exactly discretised
//! current loop with the current limited to 9 A, a motor of torque constant k,
//! Coulomb and viscous friction with stiction (Karnopp-style projection), and
//! for axes 1-3 an elastic, damped gear (motor -> friction -> spring-damper ->
//! gear -> link), for axes 4-6 a rigid one (motor -> gear -> friction -> link).
//! The links move by the full rigid-body dynamics `M(q) qdd + b(q, qd) = tau`
//! (mass matrix, gravity, Coriolis; see `rigid_body`), with the rigid drives'
//! rotor inertias reflected onto the diagonal and the external wrench mapped
//! through `J^T`.
//!
//! Timing: one [`Arm::step`] is one control cycle (`ArmParams::cycle`, 2 ms)
//! of `ArmParams::substeps` equal sub-steps (0.25 ms), semi-implicit Euler for
//! the mechanics. The servo runs every sub-step (a drive's velocity loop is
//! faster than the 2 ms path cycle), its position reference interpolated
//! linearly from the previous cycle's `q_des` to this one's, which it reaches at
//! the end of the cycle. `M`, `b` and `J^T w` are evaluated once per cycle at its
//! start; the gear springs, friction, currents and servos every sub-step.
//! That is [`Integrator::SemiImplicitEuler`], the default; `ArmParams::integrator`
//! selects instead Heun's second-order scheme ([`Integrator::Heun`], module
//! `heun`), as accurate at two sub-steps as the default at eight, or the
//! diagnostic [`Integrator::Split`] (module `split`).
//!
//! Invariants: `step` allocates nothing and is deterministic; every state stays
//! finite for any input (non-finite inputs are replaced and reported); a joint
//! reaching its range is stopped there and reported as [`ArmFault::JointLimit`].
//! The servo sees only the motor angles (as the r2's encoders do), so the link
//! angles `q()` differ from the measured ones by the gear deflection.

pub mod params;

mod drive;
mod finite;
mod heun;
mod rigid_body;
mod split;

pub use params::{
    ArmParams, Body, DriveParams, Friction, GearSpring, Integrator, ServoGains, SplitParts,
};

use crate::robot::manutec::{jacobian_of, tip_pose, Chain, Kinematics};
use drive::{friction_torque, CurrentLoop, CurrentRamp};
use fprog_core::math::clamp_abs;
use nalgebra::{Isometry3, Matrix6, Vector2, Vector6};

/// The joint-space set point of one control cycle (paper, Fig. 1: `q_des`
/// with its feed-forward terms). Radians, rad/s, rad/s², link side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCommand {
    /// Position set point, reached at the end of the cycle.
    pub q_des: Vector6<f64>,
    /// Velocity feed-forward.
    pub qd_des: Vector6<f64>,
    /// Acceleration feed-forward.
    pub qdd_des: Vector6<f64>,
}

impl JointCommand {
    /// Hold still at `q_des` (no feed-forward).
    pub fn hold(q_des: Vector6<f64>) -> Self {
        Self {
            q_des,
            qd_des: Vector6::zeros(),
            qdd_des: Vector6::zeros(),
        }
    }

    fn is_finite(&self) -> bool {
        finite::all_finite([&self.q_des, &self.qd_des, &self.qdd_des])
    }
}

/// Something that went wrong in a cycle; the cycle was still simulated.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ArmFault {
    /// Joint `joint` (0-based) hit the end of its range at `q` (rad) and was stopped there.
    #[error("joint {} reached its limit at {q} rad", joint + 1)]
    JointLimit {
        /// Index of the joint, 0 to 5.
        joint: usize,
        /// Its angle, at the limit (rad).
        q: f64,
    },
    /// The command or the wrench held a NaN or infinity; the previous set point
    /// (without feed-forward) and a zero wrench were used instead.
    #[error("command or external wrench not finite")]
    NonFiniteInput,
    /// The state would have become non-finite; the cycle was undone.
    #[error("simulation diverged; cycle undone")]
    Diverged,
}

/// The state that evolves: link, motor, current loop and servo integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
struct State {
    /// Link angles (rad).
    q: Vector6<f64>,
    /// Link speeds (rad/s).
    qd: Vector6<f64>,
    /// Motor angles (rad).
    motor_angle: Vector6<f64>,
    /// Motor speeds (rad/s).
    motor_speed: Vector6<f64>,
    /// Current loop states `[i, di/dt]` (A, A/s).
    current: [Vector2<f64>; 6],
    /// Integral of the velocity error v of each servo (rad, motor side).
    integral: Vector6<f64>,
}

/// The simulated arm: six joints under their position servos.
#[derive(Clone, Debug)]
pub struct Arm {
    params: ArmParams,
    current_loops: [CurrentLoop; 6],
    /// The current loops under a reference ramp ([`Integrator::Heun`]).
    current_ramps: [CurrentRamp; 6],
    /// Rotor inertia of the rigid drives reflected to the link (i² J_m), 0 for elastic ones.
    reflected: Vector6<f64>,
    /// Sub-step (s).
    h: f64,
    state: State,
    /// The last cycle's command (its `q_des` is where the next cycle's reference starts).
    command: JointCommand,
    cycles: u64,
    /// The chain at the link angles `state.q`, and its tool tip's Jacobian.
    chain: Chain,
    jacobian: Matrix6<f64>,
    /// `M^-1` of the last cycle's start (of the start, before the first).
    mass_inverse: Matrix6<f64>,
}

/// The wrench on the tool at the links' angles and speeds within a cycle
/// ([`Arm::step_in_contact`]): a closure, or a type of its own whose
/// `wrench_at` is inlined into every scheme's sub-steps (the simulated
/// arm's, `sim::arm`, which a closure shared by three schemes was not).
pub trait ContactWrench {
    /// The wrench (base, at the tool tip) at link angles `q` and speeds `qd`.
    fn wrench_at(&mut self, q: &Vector6<f64>, qd: &Vector6<f64>) -> Vector6<f64>;
}

impl<F> ContactWrench for F
where
    F: FnMut(&Vector6<f64>, &Vector6<f64>) -> Vector6<f64>,
{
    #[inline(always)]
    fn wrench_at(&mut self, q: &Vector6<f64>, qd: &Vector6<f64>) -> Vector6<f64> {
        self(q, qd)
    }
}

/// `M^-1`, or a diagonal inverse where `M` is not positive definite.
fn inverse_of(mass: &Matrix6<f64>) -> Matrix6<f64> {
    rigid_body::inverse_spd(mass)
        .unwrap_or_else(|| Matrix6::from_diagonal(&mass.diagonal().map(|m| 1.0 / m.max(1e-9))))
}

/// The dynamics of one cycle, frozen over its sub-steps: `M^-1`, the bias
/// `b(q, qd)` and `J^T`, at the cycle's start.
struct Frozen {
    mass_inverse: Matrix6<f64>,
    bias: Vector6<f64>,
    jacobian_transpose: Matrix6<f64>,
}

/// What the sub-steps of one cycle share: the servo's reference and
/// feed-forward terms, and the links' effective inertias.
struct CycleTerms {
    /// Where the position reference starts, and how far it moves over the cycle.
    q_from: [f64; 6],
    q_step: [f64; 6],
    /// The velocity feed-forward on the motor side, `ratio qd_des`.
    speed: [f64; 6],
    /// The current of the acceleration feed-forward.
    feed_forward: [f64; 6],
    /// The diagonal of `M^-1`, and its reciprocal (a rigid link's
    /// effective inertia).
    mobility: [f64; 6],
    effective: [f64; 6],
}

impl Arm {
    /// An arm at rest at `params.q_initial` (as measured by the motor
    /// encoders), balanced against gravity: gear springs pre-deflected,
    /// currents and servo integrators at their steady values.
    pub fn new(params: &ArmParams) -> Arm {
        let mut params = *params;
        params.substeps = params.substeps.max(1);
        if !(params.cycle > 0.0 && params.cycle.is_finite()) {
            params.cycle = 0.002;
        }
        let h = params.cycle / params.substeps as f64;
        let current_loops = params
            .drives
            .map(|d| CurrentLoop::new(d.current_omega, d.current_damping, h));
        let current_ramps = params
            .drives
            .map(|d| CurrentRamp::new(d.current_omega, d.current_damping, h));
        let reflected = Vector6::from_fn(|j, _| {
            let d = &params.drives[j];
            if d.spring.is_some() {
                0.0
            } else {
                d.gear_ratio * d.gear_ratio * d.motor_inertia
            }
        });
        let q0 = params.q_initial;
        let chain = params.kinematics.chain(&q0);
        let mut arm = Arm {
            params,
            current_loops,
            current_ramps,
            reflected,
            h,
            state: State {
                q: q0,
                qd: Vector6::zeros(),
                motor_angle: Vector6::from_fn(|j, _| params.drives[j].gear_ratio * q0[j]),
                motor_speed: Vector6::zeros(),
                current: [Vector2::zeros(); 6],
                integral: Vector6::zeros(),
            },
            command: JointCommand::hold(q0),
            cycles: 0,
            chain,
            jacobian: jacobian_of(&chain),
            mass_inverse: Matrix6::identity(),
        };
        arm.balance();
        arm.update_chain();
        arm.mass_inverse = arm.mass_inverse_now();
        arm
    }

    /// `M^-1` at the links' angles as they are, as a cycle takes it.
    fn mass_inverse_now(&self) -> Matrix6<f64> {
        let p = &self.params;
        let world = rigid_body::world_bodies(&self.chain, &p.bodies, p.load());
        inverse_of(&rigid_body::mass_matrix(
            &self.chain,
            &world,
            &self.reflected,
        ))
    }

    /// The inverse of the inertia that the generalised force `g` (joint
    /// torques per unit of a force or torque at the tool) meets: `g^T M^-1
    /// g`, with `M` of the last cycle's start. A contact of stiffness `k`
    /// along `g` then oscillates at `sqrt(k * g^T M^-1 g)` (rad/s).
    pub fn mobility(&self, g: &Vector6<f64>) -> f64 {
        g.dot(&(self.mass_inverse * g))
    }

    /// The sub-step (s).
    pub fn sub_step(&self) -> f64 {
        self.h
    }

    /// The chain and the Jacobian at the link angles as they are now.
    fn update_chain(&mut self) {
        self.chain = self.params.kinematics.chain(&self.state.q);
        self.jacobian = jacobian_of(&self.chain);
    }

    /// Put the links where gravity deflects the gear springs to, and the
    /// currents and integrators where they hold them, for the present motor angles.
    fn balance(&mut self) {
        let p = &self.params;
        let mut motor_torque = Vector6::zeros();
        for _ in 0..4 {
            let chain = p.kinematics.chain(&self.state.q);
            let world = rigid_body::world_bodies(&chain, &p.bodies, p.load());
            let gravity = rigid_body::bias(&chain, &world, &Vector6::zeros(), p.gravity);
            for (j, d) in p.drives.iter().enumerate() {
                motor_torque[j] = gravity[j] / d.gear_ratio;
                let measured = self.state.motor_angle[j] / d.gear_ratio;
                self.state.q[j] = match d.spring {
                    Some(spring) => measured - motor_torque[j] / (spring.stiffness * d.gear_ratio),
                    None => measured,
                };
            }
        }
        for (j, d) in p.drives.iter().enumerate() {
            let current =
                (motor_torque[j] / d.torque_constant).clamp(-d.max_current, d.max_current);
            self.state.current[j] = Vector2::new(current, 0.0);
            self.state.integral[j] = current * p.gains[j].ts / p.gains[j].ks;
        }
    }

    /// Advance one control cycle towards `cmd`, with `wrench_ext` `[force;
    /// torque]` (N, Nm, in base, at the tool tip) exerted by the world on the
    /// tool. The cycle is always simulated; a fault says what was clamped.
    pub fn step(&mut self, cmd: &JointCommand, wrench_ext: &Vector6<f64>) -> Result<(), ArmFault> {
        self.step_in_contact(cmd, |_: &Vector6<f64>, _: &Vector6<f64>| *wrench_ext)
    }

    /// Like [`ArmDynamics::step`], with the wrench the world exerts on the
    /// tool evaluated at every sub-step from the joints' position and
    /// velocity, `wrench_at(q, qd)`: a contact stiffer than the arm's
    /// dynamics over one cycle (above about 2e5 N/m) is integrated stably
    /// only if its force follows the tool within the cycle.
    pub fn step_in_contact<F>(&mut self, cmd: &JointCommand, wrench_at: F) -> Result<(), ArmFault>
    where
        F: ContactWrench,
    {
        let mut fault = None;
        let cmd = if cmd.is_finite() {
            *cmd
        } else {
            fault = Some(ArmFault::NonFiniteInput);
            JointCommand::hold(self.command.q_des)
        };
        let saved = self.state;
        let (limit, wrench_finite) = self.advance(&cmd, wrench_at);
        if !wrench_finite {
            fault = Some(ArmFault::NonFiniteInput);
        }
        let finite = finite::all_finite([&self.state.q, &self.state.qd, &self.state.motor_speed]);
        self.cycles += 1;
        if !finite {
            self.state = saved;
            return Err(ArmFault::Diverged);
        }
        self.update_chain();
        self.command = cmd;
        match limit.or(fault) {
            Some(fault) => Err(fault),
            None => Ok(()),
        }
    }

    /// The sub-steps of one cycle; the first joint-limit fault met, if any,
    /// and whether every wrench was finite (a non-finite one acts as zero).
    fn advance<F>(&mut self, cmd: &JointCommand, mut wrench_at: F) -> (Option<ArmFault>, bool)
    where
        F: ContactWrench,
    {
        let p = &self.params;
        let n = p.substeps;
        let integrator = p.integrator;
        let chain = &self.chain;
        let world = rigid_body::world_bodies(chain, &p.bodies, p.load());
        let mass = rigid_body::mass_matrix(chain, &world, &self.reflected);
        let mass_inverse = inverse_of(&mass);
        self.mass_inverse = mass_inverse;
        let frozen = Frozen {
            mass_inverse,
            bias: rigid_body::bias(chain, &world, &self.state.qd, p.gravity),
            jacobian_transpose: self.jacobian.transpose(),
        };
        let terms = self.cycle_terms(cmd, &mass, &frozen.mass_inverse);
        let mut fault = None;
        let mut wrench_finite = true;
        match integrator {
            Integrator::SemiImplicitEuler => {}
            Integrator::Heun => {
                self.advance_heun(
                    &frozen,
                    &terms,
                    &mut wrench_at,
                    &mut fault,
                    &mut wrench_finite,
                );
                return (fault, wrench_finite);
            }
            Integrator::Split { coarse, fine } => {
                let split = split::Split::new(n, coarse, fine);
                self.advance_split(&split, &frozen, &terms, &mut wrench_at, &mut fault);
                return (fault, true);
            }
        }
        let Frozen {
            mass_inverse,
            bias,
            jacobian_transpose,
        } = frozen;

        for s in 0..n {
            let fraction = (s + 1) as f64 / n as f64;
            let wrench = wrench_at.wrench_at(&self.state.q, &self.state.qd);
            let external = if finite::all_finite([&wrench]) {
                jacobian_transpose * wrench
            } else {
                wrench_finite = false;
                Vector6::zeros()
            };
            let link_torque = self.drive_torques(&terms, fraction);
            let free = mass_inverse * (link_torque - bias + external);
            let (friction, stuck) = self.link_friction(&terms, &free, self.h);
            let acceleration = free - mass_inverse * friction;
            self.integrate_links(&acceleration, &friction, &stuck, &terms, self.h, &mut fault);
        }
        (fault, wrench_finite)
    }

    /// The terms of the cycle towards `cmd` that stay the same over its
    /// sub-steps, at the mass matrix `mass` and its inverse.
    fn cycle_terms(
        &self,
        cmd: &JointCommand,
        mass: &Matrix6<f64>,
        mass_inverse: &Matrix6<f64>,
    ) -> CycleTerms {
        let p = &self.params;
        let q_from = self.command.q_des;
        let mut terms = CycleTerms {
            q_from: [0.0; 6],
            q_step: [0.0; 6],
            speed: [0.0; 6],
            feed_forward: [0.0; 6],
            mobility: [0.0; 6],
            effective: [0.0; 6],
        };
        for (j, d) in p.drives.iter().enumerate() {
            let ratio = d.gear_ratio;
            terms.q_from[j] = q_from[j];
            terms.q_step[j] = cmd.q_des[j] - q_from[j];
            terms.speed[j] = ratio * cmd.qd_des[j];
            let inertia = d.motor_inertia + (mass[(j, j)] - self.reflected[j]) / (ratio * ratio);
            terms.feed_forward[j] = inertia * ratio * cmd.qdd_des[j] / d.torque_constant;
            terms.mobility[j] = mass_inverse[(j, j)];
            terms.effective[j] = 1.0 / mass_inverse[(j, j)];
        }
        terms
    }

    /// One sub-step of every drive: the servo (the MSL cascade in motor
    /// coordinates, its reference `fraction` of the way from the last
    /// command to this one), the current loop and, on an elastic axis, the
    /// motor; the torque each drive applies to its link.
    fn drive_torques(&mut self, terms: &CycleTerms, fraction: f64) -> Vector6<f64> {
        let p = &self.params;
        let h = self.h;
        let state = &mut self.state;
        let mut link_torque = Vector6::zeros();
        for (j, d) in p.drives.iter().enumerate() {
            let ratio = d.gear_ratio;
            let (reference, rate) = servo(p, j, terms, state, fraction);
            if let Some(v) = rate {
                state.integral[j] += v * h;
            }
            let current = clamp_abs(state.current[j][0], d.max_current);
            state.current[j] = self.current_loops[j].step(&state.current[j], reference);
            let motor_torque = d.torque_constant * current;
            link_torque[j] = match d.spring {
                Some(spring) => elastic_drive(d, &spring, state, j, motor_torque, h),
                None => ratio * motor_torque,
            };
        }
        link_torque
    }

    /// The friction of the rigid drives at their links, from the links'
    /// acceleration `free` without it; and whether each sticks.
    fn link_friction(
        &self,
        terms: &CycleTerms,
        free: &Vector6<f64>,
        h: f64,
    ) -> (Vector6<f64>, [bool; 6]) {
        let mut friction = Vector6::zeros();
        let mut stuck = [false; 6];
        for (j, d) in self.params.drives.iter().enumerate() {
            if d.spring.is_none() {
                let effective = terms.effective[j];
                let (torque, sticks) = friction_torque(
                    &d.friction,
                    effective,
                    self.state.qd[j],
                    effective * free[j],
                    h,
                );
                friction[j] = torque;
                stuck[j] = sticks;
            }
        }
        (friction, stuck)
    }

    /// Integrates the links over one sub-step, holding each in its range
    /// (the first joint-limit fault goes into `fault`); a rigid drive's
    /// motor follows its link.
    fn integrate_links(
        &mut self,
        acceleration: &Vector6<f64>,
        friction: &Vector6<f64>,
        stuck: &[bool; 6],
        terms: &CycleTerms,
        h: f64,
        fault: &mut Option<ArmFault>,
    ) {
        let p = &self.params;
        let state = &mut self.state;
        for (j, d) in p.drives.iter().enumerate() {
            let speed = state.qd[j];
            let new_speed = speed + h * acceleration[j];
            // As for the motors: sliding friction must not reverse the link by itself.
            let friction_stops = (h * friction[j] * terms.mobility[j]).abs() >= speed.abs();
            let reverses = friction[j] != 0.0 && new_speed * speed < 0.0 && friction_stops;
            state.qd[j] = if stuck[j] || reverses { 0.0 } else { new_speed };
            state.q[j] += h * state.qd[j];
            hold_link(p, j, d, state, fault);
        }
    }

    /// Link angles (rad), including the gear deflection of axes 1-3.
    pub fn q(&self) -> Vector6<f64> {
        self.state.q
    }

    /// Link speeds (rad/s).
    pub fn qd(&self) -> Vector6<f64> {
        self.state.qd
    }

    /// Joint angles as the servo measures them: motor angle / gear ratio (rad).
    pub fn q_measured(&self) -> Vector6<f64> {
        Vector6::from_fn(|j, _| self.state.motor_angle[j] / self.params.drives[j].gear_ratio)
    }

    /// Motor angles (rad, motor side; `gear_ratio * q` for rigid axes).
    pub fn motor_angles(&self) -> Vector6<f64> {
        self.state.motor_angle
    }

    /// Motor speeds (rad/s, motor side).
    pub fn motor_speeds(&self) -> Vector6<f64> {
        self.state.motor_speed
    }

    /// Motor currents delivered (A): the current loop's output within the limit.
    pub fn currents(&self) -> Vector6<f64> {
        Vector6::from_fn(|j, _| {
            let limit = self.params.drives[j].max_current;
            self.state.current[j][0].clamp(-limit, limit)
        })
    }

    /// The position loop error the servo sees, `q_des - q_measured` per joint
    /// (rad), with the last cycle's `q_des` (paper, section 7: Δp in joint space).
    pub fn servo_error(&self) -> Vector6<f64> {
        self.command.q_des - self.q_measured()
    }

    /// Pose of the tool tip in base, from the link angles.
    pub fn tool_pose(&self) -> Isometry3<f64> {
        tip_pose(&self.chain)
    }

    /// The tool tip's geometric Jacobian at the link angles (see
    /// [`Kinematics::jacobian`]).
    pub fn jacobian(&self) -> &Matrix6<f64> {
        &self.jacobian
    }

    /// The arm's kinematics.
    pub fn kinematics(&self) -> &Kinematics {
        &self.params.kinematics
    }

    /// The parameters the arm was built with (sub-steps at least 1).
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// Cycles simulated since `new`.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }
}

/// The servo of joint `j` (the MSL cascade in motor coordinates) at `state`,
/// its reference `fraction` of the way from the last command to this one:
/// the current it asks for and, if its integrator runs (it is not wound up
/// against the current limit), the rate `v` at which it integrates.
fn servo(
    p: &ArmParams,
    j: usize,
    terms: &CycleTerms,
    state: &State,
    fraction: f64,
) -> (f64, Option<f64>) {
    let (d, gains) = (&p.drives[j], &p.gains[j]);
    let q_ref = terms.q_from[j] + terms.q_step[j] * fraction;
    let error = d.gear_ratio * q_ref - state.motor_angle[j];
    let v = gains.kp * error + terms.speed[j] - state.motor_speed[j];
    let unlimited = gains.ks * (v + state.integral[j] / gains.ts) + terms.feed_forward[j];
    let reference = clamp_abs(unlimited, d.max_current);
    let runs = reference == unlimited || reference.signum() != v.signum();
    (reference, runs.then_some(v))
}

/// Link `j` of `state` just integrated: held in its range (stopped there,
/// the first joint-limit fault into `fault`), and a rigid drive's motor
/// following it.
fn hold_link(
    p: &ArmParams,
    j: usize,
    d: &DriveParams,
    state: &mut State,
    fault: &mut Option<ArmFault>,
) {
    let range = p.kinematics.geometry.limits[j];
    if !range.contains(state.q[j]) {
        state.q[j] = state.q[j].clamp(range.min, range.max);
        state.qd[j] = 0.0;
        fault.get_or_insert(ArmFault::JointLimit {
            joint: j,
            q: state.q[j],
        });
    }
    if d.spring.is_none() {
        state.motor_angle[j] = d.gear_ratio * state.q[j];
        state.motor_speed[j] = d.gear_ratio * state.qd[j];
    }
}

/// One sub-step of an elastic drive's motor: motor -> friction ->
/// spring-damper -> gear -> link. The torque the spring applies to the
/// link.
fn elastic_drive(
    d: &DriveParams,
    spring: &GearSpring,
    state: &mut State,
    j: usize,
    motor_torque: f64,
    h: f64,
) -> f64 {
    let ratio = d.gear_ratio;
    let spring_torque = spring.stiffness * (state.motor_angle[j] - ratio * state.q[j])
        + spring.damping * (state.motor_speed[j] - ratio * state.qd[j]);
    let driving = motor_torque - spring_torque;
    let speed = state.motor_speed[j];
    let (friction, stuck) = friction_torque(&d.friction, d.motor_inertia, speed, driving, h);
    let new_speed = if stuck {
        0.0
    } else {
        speed + h * (driving - friction) / d.motor_inertia
    };
    // Sliding friction that alone would stop the motor within the step stops it.
    let friction_stops = (h * friction / d.motor_inertia).abs() >= speed.abs();
    state.motor_speed[j] = if new_speed * speed < 0.0 && friction_stops {
        0.0
    } else {
        new_speed
    };
    state.motor_angle[j] += h * state.motor_speed[j];
    ratio * spring_torque
}
