//! One axis of a task frame: what it falls back to, its resolved
//! settings, its faults; and [`Axis`], a lone axis (a bank of one, see
//! [`super::bank`]).

use crate::math;

use super::bank::Bank;
use super::filter::{eq18_velocity_limit, first_order_gain, second_order_gains, Limiter};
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
    pub(super) limiter: Limiter,
    /// (k1, k2) of eq. 16, or (0, g) for the first-order filter.
    pub(super) gains: (f64, f64),
    /// e^{-pole T} for the low-pass baseline.
    pub(super) lowpass_pole: f64,
}

impl Settings {
    /// Position control within the robot's limits: what an axis starts
    /// from before its first controller is resolved.
    pub(super) fn at_rest(defaults: &AxisDefaults, cycle: f64) -> Settings {
        Settings {
            mode: Mode::Position,
            v_max: defaults.v_max,
            a_max: defaults.a_max,
            max_correction: defaults.max_correction,
            max_force: defaults.max_force,
            limiter: Limiter::new(defaults.v_max, defaults.a_max, cycle),
            gains: (0.0, 0.0),
            lowpass_pole: 0.0,
        }
    }

    /// The same with the acceleration limit `a_max`.
    pub(super) fn with_a_max(self, a_max: f64, cycle: f64) -> Settings {
        Settings {
            a_max,
            limiter: Limiter::new(self.v_max, a_max, cycle),
            ..self
        }
    }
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

/// A lone axis: a bank of one.
#[derive(Clone, Debug)]
pub struct Axis {
    bank: Bank<1>,
}

impl Axis {
    /// An axis at rest in position control, with no correction.
    pub fn new(cycle: f64, defaults: AxisDefaults) -> Axis {
        Axis {
            bank: Bank::new(cycle, [defaults]),
        }
    }

    /// The loop parameters a controller gets when it names none: the robot's
    /// model and the declared sensor, c = 50/s, second order, eq. 20.
    pub fn default_loop(&self, contact: Contact) -> LoopParams {
        let d = self.defaults();
        LoopParams {
            contact,
            c: 50.0,
            filter: Filter::Second,
            feedback: Feedback::ServoError,
            servo_omega: d.servo_omega,
            servo_zeta: d.servo_zeta,
            sensor_delay: d.sensor_delay,
            sensor_bandwidth: d.sensor_bandwidth,
            law: Law::Predictive,
        }
    }

    /// The axis's defaults.
    pub fn defaults(&self) -> &AxisDefaults {
        self.bank.defaults(0)
    }

    /// Switches the controller bumplessly (see [`Bank::switch`]).
    pub fn switch(&mut self, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.bank.switch(0, spec)
    }

    /// Changes parameters of the current controller on line (see
    /// [`Bank::retune`]).
    pub fn retune(&mut self, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.bank.retune(0, spec)
    }

    /// Advances the axis by one cycle.
    pub fn step(&mut self, input: &AxisInput) -> AxisOutput {
        let out = self.bank.step(&[input.f_act], &[input.servo_error]);
        AxisOutput {
            increment: out.increment[0],
            p_cor: out.p_cor[0],
            v_cor: out.v_cor[0],
            a_cor: out.a_cor[0],
            fault: out.fault.map(|(_, f)| f),
        }
    }

    /// Halts the axis (position control, stopping within its acceleration
    /// limit) because of a fault elsewhere.
    pub fn halt(&mut self) {
        self.bank.halt(0);
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<Fault> {
        self.bank.fault(0)
    }

    /// Clears a latched fault (the axis stays halted).
    pub fn clear_fault(&mut self) {
        self.bank.clear_fault(0);
    }

    /// Takes the correction into the plan (see [`Bank::rebase`]).
    pub fn rebase(&mut self) -> f64 {
        self.bank.rebase(0)
    }

    /// The current settings.
    pub fn settings(&self) -> &Settings {
        self.bank.settings(0)
    }

    /// The controller kind.
    pub fn kind(&self) -> ModeKind {
        self.bank.kinds()[0]
    }

    /// p_cor = x2.
    pub fn p_cor(&self) -> f64 {
        self.bank.p_cor()[0]
    }

    /// The corrective velocity δp / T of the last cycle.
    pub fn v_cor(&self) -> f64 {
        self.bank.v_cor(0)
    }

    /// True when the correction is at rest.
    pub fn at_rest(&self) -> bool {
        self.bank.at_rest()
    }
}

/// Settings for `spec` on an axis with `defaults` now set to `current`:
/// limits it does not set are kept (acceleration) or follow eq. 18
/// (velocity, for filtered loops), never above the robot's own limits.
pub(super) fn resolve(
    cycle: f64,
    defaults: &AxisDefaults,
    current: &Settings,
    spec: &ControllerSpec,
) -> Settings {
    let robot_v = defaults.v_max;
    let a_max = spec.a_max.map_or(current.a_max, |a| a.min(defaults.a_max));
    let v_max = match (spec.v_max, &spec.mode) {
        (Some(v), _) => v.min(robot_v),
        (None, Mode::Velocity { v }) => current.v_max.max(v.abs()).min(robot_v),
        (None, mode) => match mode.loop_params() {
            Some(p) if p.law == Law::Predictive => eq18_velocity_limit(a_max, p.c).min(robot_v),
            _ => current.v_max,
        },
    };
    let (gains, lowpass_pole) = match spec.mode.loop_params() {
        Some(p) => {
            let gains = match p.filter {
                Filter::Second => second_order_gains(p.c, cycle),
                Filter::First => (0.0, first_order_gain(p.c, cycle)),
            };
            let pole = match p.law {
                Law::Lowpass { pole, .. } => math::exp(-pole * cycle),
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
        max_correction: spec.max_correction.unwrap_or(current.max_correction),
        max_force: spec.max_force.unwrap_or(current.max_force),
        limiter: Limiter::new(v_max, a_max, cycle),
        gains,
        lowpass_pole,
    }
}

/// What the PD baseline remembers of the last cycle's error, for its
/// derivative term k_D (e_k - e_{k-1}) (section 3).
#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) enum PdMemory {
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

pub(super) fn delay_cycles(delay: f64, cycle: f64) -> usize {
    math::round(delay / cycle).max(0.0) as usize
}

pub(super) fn same_law(a: &Settings, b: &Settings) -> bool {
    match (a.mode.loop_params(), b.mode.loop_params()) {
        (Some(x), Some(y)) => core::mem::discriminant(&x.law) == core::mem::discriminant(&y.law),
        _ => false,
    }
}
