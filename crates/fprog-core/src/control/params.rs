//! Controller parameters of one axis as a program gives them, and their
//! validation. Nothing here runs in the cycle: a [`ControllerSpec`] is checked
//! and resolved into an [`super::axis::Settings`] before it takes effect.

use crate::math;

/// The sensor-side shape of the loop an axis closes.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Filter {
    /// The first-order low-pass filter of Fig. 4/5.
    First,
    /// The second-order low-pass filter of eq. 14-16 and Fig. 7.
    Second,
}

/// Where the predictor takes the actual position from (section 7).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Feedback {
    /// p̂_act = p̂_des - Δp with the measured position loop error (eq. 20).
    ServoError,
    /// p̂_act = G_r(z) p̂_des with the model of the position loop (eq. 19).
    Model,
}

/// The control law of a force, impedance or distance axis.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Law {
    /// The paper's predictive controller (sections 4-8).
    Predictive,
    /// Section 3 baseline: proportional, δp = T k_p e.
    P {
        /// Gain k_p (m/(N·s) for force).
        kp: f64,
    },
    /// Section 3 baseline: proportional plus derivative, δp = T k_p e + k_D Δe.
    Pd {
        /// Gain k_p.
        kp: f64,
        /// Gain k_D (m/N for force).
        kd: f64,
    },
    /// Section 3 baseline: proportional gain behind a first-order low-pass
    /// with a pole at `-pole`.
    Lowpass {
        /// Gain k_p.
        kp: f64,
        /// Pole (1/s).
        pole: f64,
    },
}

/// What the loop's error is turned into a position by (eq. 1,
/// Δp_des = e / k_s).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Contact {
    /// A force or impedance loop: the assumed contact stiffness k_s (N/m or
    /// Nm/rad).
    Stiffness(f64),
    /// A distance loop: eq. 1 with distances for forces and k_s = -1.
    Distance,
}

impl Contact {
    /// k_s of eq. 1: the stiffness, or -1 for distance control.
    pub fn k_s(self) -> f64 {
        match self {
            Contact::Stiffness(k) => k,
            Contact::Distance => -1.0,
        }
    }

    /// The assumed contact stiffness of a force or impedance loop.
    pub fn stiffness(self) -> Option<f64> {
        match self {
            Contact::Stiffness(k) => Some(k),
            Contact::Distance => None,
        }
    }
}

/// What a force, impedance or distance axis closes its loop with.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct LoopParams {
    /// The contact stiffness k_s, or distance control.
    pub contact: Contact,
    /// Double pole c (1/s).
    pub c: f64,
    /// First- or second-order filter.
    pub filter: Filter,
    /// Eq. 20 or eq. 19.
    pub feedback: Feedback,
    /// The predictor's position-loop model omega_r (1/s), for eq. 19.
    pub servo_omega: f64,
    /// The predictor's position-loop model zeta_r, for eq. 19.
    pub servo_zeta: f64,
    /// The predictor's sensor dead time (s).
    pub sensor_delay: f64,
    /// The predictor's sensor bandwidth a_s (1/s); `None` for an ideal sensor.
    pub sensor_bandwidth: Option<f64>,
    /// The control law.
    pub law: Law,
}

/// The controller of one axis and its set point (section 9).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Mode {
    /// Halt: the plan is not corrected; a running correction stops.
    Position,
    /// Corrective velocity `v` (m/s or rad/s).
    Velocity {
        /// The velocity.
        v: f64,
    },
    /// Explicit force control to `f_des`.
    Force {
        /// Force set point (N or Nm).
        f_des: f64,
        /// Loop parameters.
        params: LoopParams,
    },
    /// Impedance control with relative stiffness k_r' (eq. 22) and bias f_des.
    Impedance {
        /// k_r' = k_r / k_s.
        k_rel: f64,
        /// Bias force f_des.
        f_des: f64,
        /// Loop parameters.
        params: LoopParams,
    },
    /// Distance control to `d_des` (eq. 1 with k_s = -1).
    Distance {
        /// Distance set point (m).
        d_des: f64,
        /// Loop parameters (`Contact::Distance`).
        params: LoopParams,
    },
}

impl Mode {
    /// The kind of controller.
    pub fn kind(&self) -> super::ModeKind {
        use super::ModeKind as K;
        match self {
            Mode::Position => K::Position,
            Mode::Velocity { .. } => K::Velocity,
            Mode::Force { .. } => K::Force,
            Mode::Impedance { .. } => K::Impedance,
            Mode::Distance { .. } => K::Distance,
        }
    }

    /// The loop parameters of a force, impedance or distance axis.
    pub fn loop_params(&self) -> Option<&LoopParams> {
        match self {
            Mode::Force { params, .. }
            | Mode::Impedance { params, .. }
            | Mode::Distance { params, .. } => Some(params),
            Mode::Position | Mode::Velocity { .. } => None,
        }
    }

    /// The set point as traced in `f_des`: force, bias, distance or velocity.
    pub fn setpoint(&self) -> f64 {
        match *self {
            Mode::Position => 0.0,
            Mode::Velocity { v } => v,
            Mode::Force { f_des, .. } | Mode::Impedance { f_des, .. } => f_des,
            Mode::Distance { d_des, .. } => d_des,
        }
    }
}

/// A controller as a program asks for it: the mode plus the limits and
/// supervision bounds it sets (`None`: keep the axis's own or the default).
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct ControllerSpec {
    /// The controller and its set point.
    pub mode: Mode,
    /// Corrective acceleration limit.
    pub a_max: Option<f64>,
    /// Corrective velocity limit (default: eq. 18 for filtered loops).
    pub v_max: Option<f64>,
    /// Largest allowed |p_cor| before the axis faults.
    pub max_correction: Option<f64>,
    /// Largest allowed |f_act| before the axis faults.
    pub max_force: Option<f64>,
}

impl ControllerSpec {
    /// A spec with no limits of its own.
    pub fn new(mode: Mode) -> ControllerSpec {
        ControllerSpec {
            mode,
            a_max: None,
            v_max: None,
            max_correction: None,
            max_force: None,
        }
    }
}

/// A parameter that cannot be used, found before it takes effect: which
/// parameter, its value and the bound it broke, in SI units. The core words
/// no message; fprog words these with units (`fprog::units::ParamMessage`).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum ParamError {
    /// A parameter is NaN or infinite.
    NotFinite {
        /// The parameter's name in the language.
        name: &'static str,
    },
    /// A parameter that must be positive is not.
    NotPositive {
        /// The parameter's name in the language.
        name: &'static str,
        /// Its value in SI units.
        value: f64,
    },
    /// A parameter that must not be negative is.
    Negative {
        /// The parameter's name in the language.
        name: &'static str,
        /// Its value in SI units.
        value: f64,
    },
    /// The sensor dead time is longer than the predictor can model.
    DelayTooLong {
        /// The delay in cycles.
        cycles: usize,
        /// The most the model holds.
        max: usize,
    },
    /// A velocity set point beyond the axis's velocity limit.
    VelocityAboveLimit {
        /// The asked velocity (m/s or rad/s).
        value: f64,
        /// The robot's limit (m/s or rad/s).
        limit: f64,
        /// A rotational axis (rad/s), not a translational one (m/s).
        rotational: bool,
    },
    /// The predictor's position-loop model cannot be discretised: omega or
    /// zeta is so large that its matrix exponential overflows.
    ModelOverflow {
        /// omega_r.
        omega: f64,
        /// zeta_r.
        zeta: f64,
    },
    /// The predictor's filter pole is too fast for the cycle (cT >= 1 gives an
    /// oscillating or unstable filter).
    PoleTooFast {
        /// The pole.
        c: f64,
        /// The cycle.
        cycle: f64,
    },
}

pub(crate) fn finite(name: &'static str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError::NotFinite { name })
    }
}

pub(crate) fn positive(name: &'static str, v: f64) -> Result<f64, ParamError> {
    if finite(name, v)? > 0.0 {
        Ok(v)
    } else {
        Err(ParamError::NotPositive { name, value: v })
    }
}

pub(crate) fn non_negative(name: &'static str, v: f64) -> Result<f64, ParamError> {
    if finite(name, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(ParamError::Negative { name, value: v })
    }
}

impl LoopParams {
    /// Checks every parameter's range; `distance` for a distance loop,
    /// which has no contact stiffness (a loop of the other kind is refused
    /// as a stiffness that is not finite).
    pub fn validate(&self, distance: bool, cycle: f64) -> Result<(), ParamError> {
        match (self.contact, distance) {
            (Contact::Distance, true) => {}
            (Contact::Stiffness(k), false) => {
                positive("stiffness", k)?;
            }
            _ => return Err(ParamError::NotFinite { name: "stiffness" }),
        }
        positive("c", self.c)?;
        if self.c * cycle >= 1.0 {
            return Err(ParamError::PoleTooFast { c: self.c, cycle });
        }
        positive("servo_omega", self.servo_omega)?;
        positive("servo_zeta", self.servo_zeta)?;
        if !super::model::SecondOrder::new(self.servo_omega, self.servo_zeta, cycle).is_finite() {
            return Err(ParamError::ModelOverflow {
                omega: self.servo_omega,
                zeta: self.servo_zeta,
            });
        }
        non_negative("sensor_delay", self.sensor_delay)?;
        if let Some(a) = self.sensor_bandwidth {
            positive("sensor_bandwidth", a)?;
        }
        let cycles = math::round(self.sensor_delay / cycle) as usize;
        if cycles > super::model::MAX_DELAY_CYCLES {
            return Err(ParamError::DelayTooLong {
                cycles,
                max: super::model::MAX_DELAY_CYCLES,
            });
        }
        match self.law {
            Law::Predictive => {}
            Law::P { kp } => {
                positive("kp", kp)?;
            }
            Law::Pd { kp, kd } => {
                positive("kp", kp)?;
                non_negative("kd", kd)?;
            }
            Law::Lowpass { kp, pole } => {
                positive("kp", kp)?;
                positive("pole", pole)?;
            }
        }
        Ok(())
    }
}

impl ControllerSpec {
    /// Checks the ranges of every parameter of the spec.
    pub fn validate(&self, cycle: f64) -> Result<(), ParamError> {
        for (name, v) in [
            ("a_max", self.a_max),
            ("v_max", self.v_max),
            ("max_correction", self.max_correction),
            ("max_force", self.max_force),
        ] {
            if let Some(v) = v {
                positive(name, v)?;
            }
        }
        match self.mode {
            Mode::Position => Ok(()),
            Mode::Velocity { v } => finite("velocity", v).map(|_| ()),
            Mode::Force { f_des, params } => {
                finite("setpoint", f_des)?;
                params.validate(false, cycle)
            }
            Mode::Impedance {
                k_rel,
                f_des,
                params,
            } => {
                non_negative("k_rel", k_rel)?;
                finite("bias", f_des)?;
                params.validate(false, cycle)
            }
            Mode::Distance { d_des, params } => {
                finite("setpoint", d_des)?;
                params.validate(true, cycle)
            }
        }
    }
}
