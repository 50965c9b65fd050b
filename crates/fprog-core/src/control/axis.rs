//! One axis of a task frame: its controller, the predictor's models, the
//! filter states x1 = δp and x2 = p_cor, the limiter and the supervision.
//!
//! Invariants: [`Axis::step`] allocates nothing and never panics; x2 (and so
//! p_des) never jumps, whatever is switched; every increment respects the
//! axis's velocity and acceleration limits; a fault halts the axis within its
//! acceleration limit (raised, up to the robot's, when it is too small to stop
//! the axis within another `max_correction`) and is latched until
//! [`Axis::clear_fault`].

use nalgebra::Vector2;

use crate::math;

use super::filter::{eq18_velocity_limit, first_order_gain, second_order_gains, Limiter};
use super::model::{SecondOrder, SensorModel};
use super::params::{Contact, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, ParamError};
use super::ModeKind;

/// What an axis falls back to when a controller does not say: the robot's
/// limits, the predictor's default models and the supervision bounds.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct AxisDefaults {
    /// The robot's corrective velocity limit on this axis (m/s or rad/s).
    pub v_max: f64,
    /// The robot's corrective acceleration limit (m/s² or rad/s²).
    pub a_max: f64,
    /// Default bound on |p_cor| (m or rad).
    pub max_correction: f64,
    /// Default bound on |f_act| (N or Nm).
    pub max_force: f64,
    /// The position loop's omega_r for the predictor's model (1/s).
    pub servo_omega: f64,
    /// The position loop's zeta_r for the predictor's model.
    pub servo_zeta: f64,
    /// The declared force sensor's dead time (s), 0 without one.
    pub sensor_delay: f64,
    /// The declared force sensor's bandwidth (1/s), `None` without one.
    pub sensor_bandwidth: Option<f64>,
}

/// A supervision fault of one axis, acted on inside the cycle.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Fault {
    /// |p_cor| exceeded `max_correction` (the value is p_cor).
    MaxCorrection {
        /// The correction when it was detected.
        value: f64,
        /// The bound.
        limit: f64,
    },
    /// |f_act| exceeded `max_force` (the value is f_act).
    ForceLimit {
        /// The force when it was detected.
        value: f64,
        /// The bound.
        limit: f64,
    },
    /// A measurement was NaN or infinite.
    BadMeasurement,
    /// The control law computed no number (NaN): gains whose products
    /// overflow, such as k_rel · k_s beyond 1e308.
    BadIncrement,
}

/// The resolved settings of an axis: the mode with its limits and the gains
/// derived from them, computed when the controller is set, not per cycle.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Settings {
    /// The controller.
    pub mode: Mode,
    /// Velocity limit in use (per second).
    pub v_max: f64,
    /// Acceleration limit in use (per second squared).
    pub a_max: f64,
    /// Bound on |p_cor|.
    pub max_correction: f64,
    /// Bound on |f_act|.
    pub max_force: f64,
    limiter: Limiter,
    /// (k1, k2) of eq. 16, or (0, g) for the first-order filter.
    gains: (f64, f64),
    /// e^{-pole T} for the low-pass baseline.
    lowpass_pole: f64,
}

/// Measurements of one axis for one cycle, in the task frame.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct AxisInput {
    /// Measured force (N, Nm), or the measured distance (m) on a distance axis.
    pub f_act: f64,
    /// Position loop error Δp = p_des - p_act (eq. 20), for the set point
    /// held during the cycle that just ended.
    pub servo_error: f64,
}

/// What one cycle of an axis produces (eq. 2-4).
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct AxisOutput {
    /// Change of p_cor in this cycle, (δp_k + δp_{k-1}) / 2.
    pub increment: f64,
    /// p_cor after this cycle.
    pub p_cor: f64,
    /// Corrective velocity δp_k / T (eq. 3).
    pub v_cor: f64,
    /// Corrective acceleration (δp_k - δp_{k-1}) / T² (eq. 4).
    pub a_cor: f64,
    /// A fault detected in this cycle.
    pub fault: Option<Fault>,
}

/// One axis of a task frame.
#[derive(Clone, Debug)]
pub struct Axis {
    cycle: f64,
    defaults: AxisDefaults,
    settings: Settings,
    /// x1 = δp of the last cycle.
    x1: f64,
    /// x2 = p_cor.
    x2: f64,
    /// x2 stored when switched to impedance (section 9).
    x2_switch: f64,
    servo: SecondOrder,
    servo_params: (f64, f64),
    servo_state: Vector2<f64>,
    sensor: SensorModel,
    sensor_params: (usize, Option<f64>),
    /// The PD baseline's previous error: see [`PdMemory`].
    e_prev: PdMemory,
    /// Low-pass baseline's state (a velocity).
    lowpass_y: f64,
    fault: Option<Fault>,
}

impl Axis {
    /// An axis at rest in position control, with no correction.
    pub fn new(cycle: f64, defaults: AxisDefaults) -> Axis {
        let sensor_params = (
            delay_cycles(defaults.sensor_delay, cycle),
            defaults.sensor_bandwidth,
        );
        let mut axis = Axis {
            cycle,
            defaults,
            settings: Settings {
                mode: Mode::Position,
                v_max: defaults.v_max,
                a_max: defaults.a_max,
                max_correction: defaults.max_correction,
                max_force: defaults.max_force,
                limiter: Limiter::new(defaults.v_max, defaults.a_max, cycle),
                gains: (0.0, 0.0),
                lowpass_pole: 0.0,
            },
            x1: 0.0,
            x2: 0.0,
            x2_switch: 0.0,
            servo: SecondOrder::new(defaults.servo_omega, defaults.servo_zeta, cycle),
            servo_params: (defaults.servo_omega, defaults.servo_zeta),
            servo_state: Vector2::zeros(),
            sensor: SensorModel::new(sensor_params.0, sensor_params.1, cycle, 0.0),
            sensor_params,
            e_prev: PdMemory::Switched { set_point: 0.0 },
            lowpass_y: 0.0,
            fault: None,
        };
        axis.settings = axis.resolve(&ControllerSpec::new(Mode::Position));
        axis
    }

    /// The loop parameters a controller gets when it names none: the robot's
    /// model and the declared sensor, c = 50/s, second order, eq. 20.
    pub fn default_loop(&self, contact: Contact) -> LoopParams {
        LoopParams {
            contact,
            c: 50.0,
            filter: Filter::Second,
            feedback: Feedback::ServoError,
            servo_omega: self.defaults.servo_omega,
            servo_zeta: self.defaults.servo_zeta,
            sensor_delay: self.defaults.sensor_delay,
            sensor_bandwidth: self.defaults.sensor_bandwidth,
            law: Law::Predictive,
        }
    }

    /// The axis's defaults.
    pub fn defaults(&self) -> &AxisDefaults {
        &self.defaults
    }

    /// Settings for `spec` on this axis: limits it does not set are kept
    /// (acceleration) or follow eq. 18 (velocity, for filtered loops), never
    /// above the robot's own limits.
    fn resolve(&self, spec: &ControllerSpec) -> Settings {
        let robot_v = self.defaults.v_max;
        let a_max = spec
            .a_max
            .map_or(self.settings.a_max, |a| a.min(self.defaults.a_max));
        let v_max = match (spec.v_max, &spec.mode) {
            (Some(v), _) => v.min(robot_v),
            (None, Mode::Velocity { v }) => self.settings.v_max.max(v.abs()).min(robot_v),
            (None, mode) => match mode.loop_params() {
                Some(p) if p.law == Law::Predictive => eq18_velocity_limit(a_max, p.c).min(robot_v),
                _ => self.settings.v_max,
            },
        };
        let (gains, lowpass_pole) = match spec.mode.loop_params() {
            Some(p) => {
                let gains = match p.filter {
                    Filter::Second => second_order_gains(p.c, self.cycle),
                    Filter::First => (0.0, first_order_gain(p.c, self.cycle)),
                };
                let pole = match p.law {
                    Law::Lowpass { pole, .. } => math::exp(-pole * self.cycle),
                    _ => 0.0,
                };
                (gains, pole)
            }
            None => ((0.0, 0.0), 0.0),
        };
        Settings {
            mode: spec.mode,
            v_max,
            a_max,
            max_correction: spec.max_correction.unwrap_or(self.settings.max_correction),
            max_force: spec.max_force.unwrap_or(self.settings.max_force),
            limiter: Limiter::new(v_max, a_max, self.cycle),
            gains,
            lowpass_pole,
        }
    }

    /// Switches the controller (section 9), bumplessly: x1 and x2 are kept,
    /// the predictor's models keep running, and on a switch to impedance the
    /// current x2 becomes the position the stiffness pulls back to.
    pub fn switch(&mut self, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.apply(spec)?;
        if let Mode::Impedance { .. } = spec.mode {
            self.x2_switch = self.x2;
        }
        Ok(())
    }

    /// Changes parameters of the current controller on line (a set point,
    /// c, a limit): like [`Axis::switch`] but keeping the impedance reference.
    pub fn retune(&mut self, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.apply(spec)
    }

    fn apply(&mut self, spec: &ControllerSpec) -> Result<(), ParamError> {
        spec.validate(self.cycle)?;
        let settings = self.resolve(spec);
        if let Mode::Velocity { v } = spec.mode {
            if v.abs() > settings.v_max * (1.0 + 1e-12) {
                return Err(ParamError::VelocityAboveLimit {
                    value: v,
                    limit: settings.v_max,
                    rotational: false,
                });
            }
        }
        if let Some(p) = spec.mode.loop_params() {
            if (p.servo_omega, p.servo_zeta) != self.servo_params {
                self.servo = SecondOrder::new(p.servo_omega, p.servo_zeta, self.cycle);
                self.servo_params = (p.servo_omega, p.servo_zeta);
            }
            let sensor_params = (delay_cycles(p.sensor_delay, self.cycle), p.sensor_bandwidth);
            if sensor_params != self.sensor_params {
                // Start the new model in its steady state at the current estimate.
                let now = self.sensor.output();
                self.sensor = SensorModel::new(sensor_params.0, sensor_params.1, self.cycle, now);
                self.sensor_params = sensor_params;
            }
        }
        if settings.mode.kind() != self.settings.mode.kind() || !same_law(&settings, &self.settings)
        {
            // a switch is bumpless: the derivative starts from the error at
            // the switched-to set point, so only later set-point steps kick
            self.e_prev = PdMemory::Switched {
                set_point: settings.mode.setpoint(),
            };
            self.lowpass_y = self.x1 / self.cycle;
        }
        self.settings = settings;
        Ok(())
    }

    /// Advances the axis by one cycle.
    pub fn step(&mut self, input: &AxisInput) -> AxisOutput {
        let t = self.cycle;
        let p_act_sensed = self.predict(input);
        let mut fault = None;
        if !input.f_act.is_finite() || !input.servo_error.is_finite() {
            fault = Some(Fault::BadMeasurement);
        }
        let f_act = if input.f_act.is_finite() {
            input.f_act
        } else {
            0.0
        };
        let mut wanted = self.wanted(f_act, p_act_sensed);
        if wanted.is_nan() {
            // the limiter cannot bound a NaN: stop the axis instead
            fault = fault.or(Some(Fault::BadIncrement));
            wanted = 0.0;
        }
        let x1 = self.settings.limiter.limit(self.x1, wanted);
        if matches!(self.settings.mode.loop_params(), Some(p) if matches!(p.law, Law::Lowpass { .. }))
        {
            // anti-windup: the filter holds what the limiter let through
            self.lowpass_y = x1 / t;
        }
        let increment = 0.5 * (self.x1 + x1);
        let out = AxisOutput {
            increment,
            p_cor: self.x2 + increment,
            v_cor: x1 / t,
            a_cor: (x1 - self.x1) / (t * t),
            fault: None,
        };
        self.x1 = x1;
        self.x2 = out.p_cor;
        let fault = fault.or_else(|| self.supervise(f_act));
        if let Some(f) = fault {
            self.halt_for(f);
        }
        AxisOutput { fault, ..out }
    }

    /// The predictor: the actual position (relative to the plan) the sensor
    /// sees now, eq. 19 or 20 followed by G_s.
    fn predict(&mut self, input: &AxisInput) -> f64 {
        self.servo.step(&mut self.servo_state, self.x2);
        let feedback = self
            .settings
            .mode
            .loop_params()
            .map_or(Feedback::ServoError, |p| p.feedback);
        let p_act_hat = match feedback {
            Feedback::ServoError => self.x2 - input.servo_error,
            Feedback::Model => self.servo_state[0],
        };
        self.sensor.step(p_act_hat)
    }

    /// The increment the mode's law asks for this cycle, before the
    /// limiter.
    fn wanted(&mut self, f_act: f64, p_act_sensed: f64) -> f64 {
        let t = self.cycle;
        match self.settings.mode {
            Mode::Position => 0.0,
            Mode::Velocity { v } => v * t,
            Mode::Force { f_des, params } => {
                self.loop_increment(&params, 0.0, f_des - f_act, p_act_sensed)
            }
            Mode::Impedance {
                k_rel,
                f_des,
                params,
            } => self.loop_increment(&params, k_rel, f_des - f_act, p_act_sensed),
            // eq. 1 with forces replaced by distances and the stiffness by
            // -1: Δp = (d_des - d_act) / -1.
            Mode::Distance { d_des, params } => {
                self.loop_increment(&params, 0.0, d_des - f_act, p_act_sensed)
            }
        }
    }

    /// The supervision of the cycle just run: the correction and the force
    /// within their bounds.
    fn supervise(&self, f_act: f64) -> Option<Fault> {
        let s = &self.settings;
        if self.x2.abs() > s.max_correction {
            return Some(Fault::MaxCorrection {
                value: self.x2,
                limit: s.max_correction,
            });
        }
        if s.mode.kind() != ModeKind::Distance && f_act.abs() > s.max_force {
            return Some(Fault::ForceLimit {
                value: f_act,
                limit: s.max_force,
            });
        }
        None
    }

    /// The increment wanted by a force, impedance or distance loop.
    /// `force_error` is f_des - f_act, or d_des - d_act for distance, whose
    /// stiffness is -1, so that Δp_des = force_error / k_s (eq. 1) for all.
    fn loop_increment(
        &mut self,
        p: &LoopParams,
        k_rel: f64,
        force_error: f64,
        p_act_sensed: f64,
    ) -> f64 {
        let t = self.cycle;
        let (g1, g2) = self.settings.gains;
        match p.law {
            Law::Predictive => {
                // eq. 7 and, for impedance, the stiffness of section 8 acting
                // on the correction since the switch (eq. 22-25).
                let dp_des = force_error / p.contact.k_s();
                let p_star = p_act_sensed + dp_des;
                let e = p_star - self.x2 - k_rel * (self.x2 - self.x2_switch);
                match p.filter {
                    // eq. 15 with v = k2, k2 divided by (1 + k_r')
                    Filter::Second => self.x1 + g2 / (1.0 + k_rel) * e - g1 * self.x1,
                    Filter::First => g2 / (1.0 + k_rel) * e,
                }
            }
            Law::P { kp } => t * kp * self.baseline_error(p, k_rel, force_error),
            Law::Pd { kp, kd } => {
                let e = self.baseline_error(p, k_rel, force_error);
                let before = match self.e_prev {
                    PdMemory::Error(e_prev) => e_prev,
                    // the error the switch saw: the same measurement against
                    // the set point it switched to
                    PdMemory::Switched { set_point } => {
                        let now = self.settings.mode.setpoint();
                        let step = if p.contact == Contact::Distance {
                            set_point - now
                        } else {
                            now - set_point
                        };
                        e - step
                    }
                };
                self.e_prev = PdMemory::Error(e);
                t * kp * e + kd * (e - before)
            }
            Law::Lowpass { kp, .. } => {
                let e = self.baseline_error(p, k_rel, force_error);
                let a = self.settings.lowpass_pole;
                self.lowpass_y = a * self.lowpass_y + (1.0 - a) * kp * e;
                t * self.lowpass_y
            }
        }
    }

    /// The error a section 3 baseline acts on: the force error, less the
    /// impedance stiffness term (Fig. 12); for distance (k_s = -1) the
    /// position error d_act - d_des, so that a positive gain closes the gap.
    fn baseline_error(&self, p: &LoopParams, k_rel: f64, force_error: f64) -> f64 {
        let e = force_error - k_rel * p.contact.k_s() * (self.x2 - self.x2_switch);
        if p.contact == Contact::Distance {
            -e
        } else {
            e
        }
    }

    fn halt_for(&mut self, fault: Fault) {
        self.fault = Some(fault);
        self.halt();
        // A fault must stop the axis even under a tiny a_max (1e-300 m/s² is
        // lost to rounding and the axis never slows): brake at least hard
        // enough to come to rest within another max_correction, never
        // harder than the robot's limit.
        let v = self.x1 / self.cycle;
        let needed = (v * v / (2.0 * self.settings.max_correction)).min(self.defaults.a_max);
        if needed > self.settings.a_max {
            self.settings.a_max = needed;
            self.settings.limiter = Limiter::new(self.settings.v_max, needed, self.cycle);
        }
    }

    /// Halts the axis (position control, stopping within its acceleration
    /// limit) because of a fault elsewhere.
    pub fn halt(&mut self) {
        let spec = ControllerSpec::new(Mode::Position);
        self.settings = self.resolve(&spec);
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// Clears a latched fault (the axis stays halted).
    pub fn clear_fault(&mut self) {
        self.fault = None;
    }

    /// Takes the correction into the plan: x2 becomes 0 and every model
    /// state moves with it, so nothing the axis does changes. Returns the
    /// correction that the caller must add to the plan.
    pub fn rebase(&mut self) -> f64 {
        let offset = self.x2;
        self.x2 = 0.0;
        self.x2_switch -= offset;
        self.servo_state[0] -= offset;
        self.sensor.shift(-offset);
        offset
    }

    /// The current settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The controller kind.
    pub fn kind(&self) -> ModeKind {
        self.settings.mode.kind()
    }

    /// p_cor = x2.
    pub fn p_cor(&self) -> f64 {
        self.x2
    }

    /// The corrective velocity δp / T of the last cycle.
    pub fn v_cor(&self) -> f64 {
        self.x1 / self.cycle
    }

    /// True when the correction is at rest.
    pub fn at_rest(&self) -> bool {
        self.x1 == 0.0
    }
}

/// What the PD baseline remembers of the last cycle's error, for its
/// derivative term k_D (e_k - e_{k-1}) (section 3).
#[derive(Clone, Copy, PartialEq, Debug)]
enum PdMemory {
    /// The error of the last cycle.
    Error(f64),
    /// No cycle since a switch to the law, made with this set point: the
    /// first cycle's previous error is its own error against that set
    /// point. A switch is bumpless, but a set-point step made after it,
    /// even before the first cycle, kicks the correction by k_D · Δf_des as
    /// it does at any other time (Fig. 3).
    Switched {
        /// f_des (or d_des) when the law was switched to.
        set_point: f64,
    },
}

fn delay_cycles(delay: f64, cycle: f64) -> usize {
    math::round(delay / cycle).max(0.0) as usize
}

fn same_law(a: &Settings, b: &Settings) -> bool {
    match (a.mode.loop_params(), b.mode.loop_params()) {
        (Some(x), Some(y)) => core::mem::discriminant(&x.law) == core::mem::discriminant(&y.law),
        _ => false,
    }
}
