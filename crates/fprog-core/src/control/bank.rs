//! N axes stored as arrays of each state (structure of arrays): the filter
//! states x1 = δp and x2 = p_cor, the predictor's models, the limiter, the
//! supervision. A task frame is a bank of six ([`super::TaskCore`]), a lone
//! axis a bank of one ([`super::Axis`]).
//!
//! The cycle runs every axis through the same arithmetic, one pass per
//! stage over arrays, so that the compiler can keep it in vector registers:
//! the predictor's models, the predictive law (force, impedance, distance),
//! the limiter and the outputs. What differs between axes is chosen per
//! axis by a select, not a branch; the settings are turned into the arrays
//! of [`Coefficients`] when a controller is set, never in the cycle. The
//! section 3 baselines (P, PD, low-pass), which remember errors of their
//! own, run as a scalar pass over just their axes. Each axis computes
//! exactly the operations, in the same order, that the paper's equations
//! give for it alone, so that a bank of six and six banks of one agree to
//! the last bit.
//!
//! Invariants: [`Bank::step`] allocates nothing and never panics; x2 (and
//! so p_des) never jumps, whatever is switched; every increment respects
//! the axis's velocity and acceleration limits; a fault halts the axis
//! within its acceleration limit (raised, up to the robot's, when it is too
//! small to stop the axis within another `max_correction`) and is latched
//! until cleared.

use super::axis::{delay_cycles, resolve, same_law, AxisDefaults, Fault, PdMemory, Settings};
use super::model::{SecondOrder, MAX_DELAY_CYCLES};
use super::params::{Contact, ControllerSpec, Feedback, Filter, Law, Mode, ParamError};
use super::ModeKind;
use crate::math::{clamp_abs, exp};

/// Length of the shared delay line: a power of two above the longest delay.
const RING: usize = 128;
const _: () = assert!(RING > MAX_DELAY_CYCLES && RING.is_power_of_two());

/// A [`select`] mask: every bit set for true.
const fn mask(b: bool) -> u64 {
    if b {
        u64::MAX
    } else {
        0
    }
}

/// `a` where `mask` is all ones, `b` where it is zero, by the bits: a
/// select the compiler keeps in vector registers (and, and-not, or), where
/// a `bool` chosen per axis became a branch per axis.
#[inline(always)]
fn select(mask: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

/// What the cycle reads of each axis's settings, one array per quantity.
#[derive(Clone, Copy, Debug)]
struct Coefficients<const N: usize> {
    kind: [ModeKind; N],
    /// The increment of an axis without a loop: v T in velocity control,
    /// 0 in position control.
    open_step: [f64; N],
    /// The predictive law of sections 4-8 (force, impedance, distance), as
    /// a [`select`] mask.
    predictive: [u64; N],
    /// A section 3 baseline (P, PD, low-pass): the scalar pass.
    baseline: [bool; N],
    any_baseline: bool,
    /// The second-order filter (a [`select`] mask).
    second_order: [u64; N],
    /// eq. 19 (the model's prediction) instead of eq. 20 (the servo error),
    /// a [`select`] mask.
    model_feedback: [u64; N],
    set_point: [f64; N],
    k_s: [f64; N],
    k_rel: [f64; N],
    /// k2 / (1 + k_r') of eq. 15 (g / (1 + k_r') for the first-order filter).
    gain: [f64; N],
    /// k1 of eq. 15 (0 for the first-order filter).
    g1: [f64; N],
    max_step: [f64; N],
    max_step_change: [f64; N],
    max_correction: [f64; N],
    max_force: [f64; N],
    /// The bound on |f_act|: `max_force` where f_act is a force, infinity
    /// on a distance axis (f_act a distance, unbounded here).
    force_limit: [f64; N],
    /// The speed limit, for the supervision's watch on oscillation.
    v_max: [f64; N],
}

impl<const N: usize> Coefficients<N> {
    const EMPTY: Self = Coefficients {
        kind: [ModeKind::Position; N],
        open_step: [0.0; N],
        predictive: [0; N],
        baseline: [false; N],
        any_baseline: false,
        second_order: [0; N],
        model_feedback: [0; N],
        set_point: [0.0; N],
        k_s: [1.0; N],
        k_rel: [0.0; N],
        gain: [0.0; N],
        g1: [0.0; N],
        max_step: [0.0; N],
        max_step_change: [0.0; N],
        max_correction: [0.0; N],
        max_force: [0.0; N],
        force_limit: [0.0; N],
        v_max: [0.0; N],
    };

    /// Axis `i`'s coefficients from its settings.
    fn set(&mut self, i: usize, s: &Settings, cycle: f64) {
        let mode = &s.mode;
        self.kind[i] = mode.kind();
        self.open_step[i] = match *mode {
            Mode::Velocity { v } => v * cycle,
            _ => 0.0,
        };
        let params = mode.loop_params();
        self.predictive[i] = mask(params.is_some_and(|p| p.law == Law::Predictive));
        self.baseline[i] = params.is_some_and(|p| p.law != Law::Predictive);
        self.any_baseline = self.baseline.iter().any(|b| *b);
        self.second_order[i] = mask(params.is_some_and(|p| p.filter == Filter::Second));
        self.model_feedback[i] = mask(params.is_some_and(|p| p.feedback == Feedback::Model));
        self.set_point[i] = mode.setpoint();
        self.k_s[i] = params.map_or(1.0, |p| p.contact.k_s());
        self.k_rel[i] = match *mode {
            Mode::Impedance { k_rel, .. } => k_rel,
            _ => 0.0,
        };
        let (g1, g2) = s.gains;
        self.gain[i] = g2 / (1.0 + self.k_rel[i]);
        self.g1[i] = g1;
        self.max_step[i] = s.limiter.max_step;
        self.max_step_change[i] = s.limiter.max_step_change;
        self.max_correction[i] = s.max_correction;
        self.max_force[i] = s.max_force;
        self.force_limit[i] = if self.kind[i] == ModeKind::Distance {
            f64::INFINITY
        } else {
            s.max_force
        };
        self.v_max[i] = s.v_max;
    }
}

/// The predictor's models of every axis: the position loop G_r (eq. 5) and
/// the sensor G_s (eq. 6), as [`SecondOrder`] and
/// [`super::model::SensorModel`] compute them, with one delay line shared
/// by all axes.
#[derive(Clone, Debug)]
struct Models<const N: usize> {
    /// G_r's discrete matrices, element by element.
    ad: [[f64; N]; 4],
    bd: [[f64; N]; 2],
    state: [[f64; N]; 2],
    servo_params: [(f64, f64); N],
    /// The inputs of the last `RING` cycles; axis i reads the one
    /// `delay[i]` cycles old.
    ring: [[f64; N]; RING],
    head: usize,
    delay: [usize; N],
    pole: [f64; N],
    lag: [f64; N],
    sensor_params: [(usize, Option<f64>); N],
}

impl<const N: usize> Models<N> {
    fn new(cycle: f64, defaults: &[AxisDefaults; N]) -> Self {
        let mut models = Models {
            ad: [[0.0; N]; 4],
            bd: [[0.0; N]; 2],
            state: [[0.0; N]; 2],
            servo_params: [(f64::NAN, f64::NAN); N],
            ring: [[0.0; N]; RING],
            head: 0,
            delay: [0; N],
            pole: [0.0; N],
            lag: [0.0; N],
            sensor_params: [(0, None); N],
        };
        for (i, d) in defaults.iter().enumerate() {
            models.set_servo(i, d.servo_omega, d.servo_zeta, cycle);
            let delay = delay_cycles(d.sensor_delay, cycle);
            models.set_sensor(i, (delay, d.sensor_bandwidth), cycle, 0.0);
        }
        models
    }

    /// Axis `i`'s position loop model, when its parameters change.
    fn set_servo(&mut self, i: usize, omega: f64, zeta: f64, cycle: f64) {
        if (omega, zeta) == self.servo_params[i] {
            return;
        }
        let g = SecondOrder::new(omega, zeta, cycle);
        self.ad[0][i] = g.ad[(0, 0)];
        self.ad[1][i] = g.ad[(0, 1)];
        self.ad[2][i] = g.ad[(1, 0)];
        self.ad[3][i] = g.ad[(1, 1)];
        self.bd[0][i] = g.bd[0];
        self.bd[1][i] = g.bd[1];
        self.servo_params[i] = (omega, zeta);
    }

    /// Axis `i`'s sensor model (delay in cycles, bandwidth), started in its
    /// steady state at `initial`.
    fn set_sensor(&mut self, i: usize, params: (usize, Option<f64>), cycle: f64, initial: f64) {
        let (delay, bandwidth) = params;
        self.delay[i] = delay.min(MAX_DELAY_CYCLES);
        self.pole[i] = bandwidth.map_or(0.0, |a| exp(-a * cycle));
        for row in &mut self.ring {
            row[i] = initial;
        }
        self.lag[i] = initial;
        self.sensor_params[i] = params;
    }

    /// Axis `i`'s sensor model, restarted at its current estimate when its
    /// parameters change.
    fn retune_sensor(&mut self, i: usize, params: (usize, Option<f64>), cycle: f64) {
        if params != self.sensor_params[i] {
            let now = self.lag[i];
            self.set_sensor(i, params, cycle, now);
        }
    }

    /// One cycle of G_r driven by x2, then p_act as each axis's feedback
    /// estimates it (eq. 19 or 20), through G_s: the position the sensor
    /// sees now.
    #[inline]
    fn predict(
        &mut self,
        x2: &[f64; N],
        servo_error: &[f64; N],
        model_feedback: &[u64; N],
    ) -> [f64; N] {
        let [a00, a01, a10, a11] = &self.ad;
        let [b0, b1] = &self.bd;
        let [s0, s1] = &mut self.state;
        for i in 0..N {
            let (x, v) = (s0[i], s1[i]);
            s0[i] = a00[i] * x + a01[i] * v + b0[i] * x2[i];
            s1[i] = a10[i] * x + a11[i] * v + b1[i] * x2[i];
        }
        let p_act_hat: [f64; N] =
            core::array::from_fn(|i| select(model_feedback[i], s0[i], x2[i] - servo_error[i]));
        let head = self.head;
        self.ring[head] = p_act_hat;
        self.head = (head + 1) % RING;
        for i in 0..N {
            let delayed = self.ring[(head + RING - self.delay[i]) % RING][i];
            self.lag[i] = self.pole[i] * self.lag[i] + (1.0 - self.pole[i]) * delayed;
        }
        self.lag
    }

    /// Moves axis `i`'s model states by `offset` (see [`Bank::rebase`]).
    fn shift(&mut self, i: usize, offset: f64) {
        self.state[0][i] += offset;
        for row in &mut self.ring {
            row[i] += offset;
        }
        self.lag[i] += offset;
    }
}

/// What one cycle of a bank produces (eq. 2-4), per axis.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct BankOutput<const N: usize> {
    /// Change of p_cor in this cycle, (δp_k + δp_{k-1}) / 2.
    pub increment: [f64; N],
    /// p_cor after this cycle.
    pub p_cor: [f64; N],
    /// Corrective velocity δp_k / T (eq. 3).
    pub v_cor: [f64; N],
    /// Corrective acceleration (δp_k - δp_{k-1}) / T² (eq. 4).
    pub a_cor: [f64; N],
    /// The first fault of this cycle, with its axis.
    pub fault: Option<(usize, Fault)>,
}

/// N axes with their controllers.
#[derive(Clone, Debug)]
pub struct Bank<const N: usize> {
    cycle: f64,
    defaults: [AxisDefaults; N],
    settings: [Settings; N],
    co: Coefficients<N>,
    /// x1 = δp of the last cycle.
    x1: [f64; N],
    /// x2 = p_cor.
    x2: [f64; N],
    /// x2 stored when switched to impedance (section 9).
    x2_switch: [f64; N],
    models: Models<N>,
    /// The PD baseline's previous error.
    e_prev: [PdMemory; N],
    /// The low-pass baseline's state (a velocity).
    lowpass_y: [f64; N],
    fault: [Option<Fault>; N],
}

impl<const N: usize> Bank<N> {
    /// Axes at rest in position control, with no correction.
    pub fn new(cycle: f64, defaults: [AxisDefaults; N]) -> Self {
        let settings = defaults.map(|d| Settings::at_rest(&d, cycle));
        let mut bank = Bank {
            cycle,
            defaults,
            settings,
            co: Coefficients::EMPTY,
            x1: [0.0; N],
            x2: [0.0; N],
            x2_switch: [0.0; N],
            models: Models::new(cycle, &defaults),
            e_prev: [PdMemory::Switched { set_point: 0.0 }; N],
            lowpass_y: [0.0; N],
            fault: [None; N],
        };
        for i in 0..N {
            bank.settings[i] = bank.resolve(i, &ControllerSpec::new(Mode::Position));
            bank.co.set(i, &bank.settings[i], cycle);
        }
        bank
    }

    fn resolve(&self, i: usize, spec: &ControllerSpec) -> Settings {
        resolve(self.cycle, &self.defaults[i], &self.settings[i], spec)
    }

    /// Switches axis `i`'s controller (section 9), bumplessly: x1 and x2
    /// are kept, the predictor's models keep running, and on a switch to
    /// impedance the current x2 becomes the position the stiffness pulls
    /// back to.
    pub fn switch(&mut self, i: usize, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.apply(i, spec)?;
        if let Mode::Impedance { .. } = spec.mode {
            self.x2_switch[i] = self.x2[i];
        }
        Ok(())
    }

    /// Changes axis `i`'s parameters on line (a set point, c, a limit): like
    /// [`Bank::switch`] but keeping the impedance reference.
    pub fn retune(&mut self, i: usize, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.apply(i, spec)
    }

    fn apply(&mut self, i: usize, spec: &ControllerSpec) -> Result<(), ParamError> {
        let cycle = self.cycle;
        spec.validate(cycle)?;
        let settings = self.resolve(i, spec);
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
            self.models.set_servo(i, p.servo_omega, p.servo_zeta, cycle);
            let sensor = (delay_cycles(p.sensor_delay, cycle), p.sensor_bandwidth);
            self.models.retune_sensor(i, sensor, cycle);
        }
        let old = &self.settings[i];
        if settings.mode.kind() != old.mode.kind() || !same_law(&settings, old) {
            // a switch is bumpless: the derivative starts from the error at
            // the switched-to set point, so only later set-point steps kick
            self.e_prev[i] = PdMemory::Switched {
                set_point: settings.mode.setpoint(),
            };
            self.lowpass_y[i] = self.x1[i] / cycle;
        }
        self.set_settings(i, settings);
        Ok(())
    }

    fn set_settings(&mut self, i: usize, settings: Settings) {
        self.settings[i] = settings;
        self.co.set(i, &settings, self.cycle);
    }

    /// Advances every axis by one cycle. `f_act` is each axis's measured
    /// force (N, Nm) or, on a distance axis, distance (m); `servo_error`
    /// the position loop error Δp = p_des - p_act (eq. 20) for the set
    /// point held during the cycle that just ended. Both in the task frame.
    pub fn step(&mut self, f_act: &[f64; N], servo_error: &[f64; N]) -> BankOutput<N> {
        let mut out = BankOutput {
            increment: [0.0; N],
            p_cor: [0.0; N],
            v_cor: [0.0; N],
            a_cor: [0.0; N],
            fault: None,
        };
        let BankOutput {
            increment,
            p_cor,
            v_cor,
            a_cor,
            fault,
        } = &mut out;
        *fault = self.step_to(f_act, servo_error, [increment, p_cor, v_cor, a_cor]);
        out
    }

    /// [`Bank::step`] writing the increment, p_cor, v_cor and a_cor into
    /// `out` (in that order) where the caller keeps them; returns the
    /// fault.
    #[inline(always)]
    pub fn step_to(
        &mut self,
        f_act: &[f64; N],
        servo_error: &[f64; N],
        out: [&mut [f64; N]; 4],
    ) -> Option<(usize, Fault)> {
        let t = self.cycle;
        let p_act_sensed = self
            .models
            .predict(&self.x2, servo_error, &self.co.model_feedback);
        let [out_increment, out_p_cor, out_v_cor, out_a_cor] = out;
        let f: [f64; N] =
            core::array::from_fn(|i| if f_act[i].is_finite() { f_act[i] } else { 0.0 });
        let mut wanted = self.predictive_increments(&f, &p_act_sensed);
        if self.co.any_baseline {
            for (i, w) in wanted.iter_mut().enumerate() {
                if self.co.baseline[i] {
                    *w = self.baseline_increment(i, f[i]);
                }
            }
        }
        // any axis with a bad measurement, a bad increment, or over
        // max_correction or max_force (which, [`Bank::fault_all`] says)
        let mut any = false;
        let co = &self.co;
        for i in 0..N {
            // the limiter cannot bound a NaN: the axis stops instead
            let bad_increment = wanted[i].is_nan();
            let wanted = select(mask(bad_increment), 0.0, wanted[i]);
            let x1_old = self.x1[i];
            let target = clamp_abs(wanted, co.max_step[i]);
            let x1 = x1_old + clamp_abs(target - x1_old, co.max_step_change[i]);
            let increment = 0.5 * (x1_old + x1);
            let x2 = self.x2[i] + increment;
            out_increment[i] = increment;
            out_p_cor[i] = x2;
            out_v_cor[i] = x1 / t;
            out_a_cor[i] = (x1 - x1_old) / (t * t);
            self.x1[i] = x1;
            self.x2[i] = x2;
            let bad_measurement = !f_act[i].is_finite() | !servo_error[i].is_finite();
            let over_correction = x2.abs() > co.max_correction[i];
            let over_force = f[i].abs() > co.force_limit[i];
            any |= bad_measurement | bad_increment | over_correction | over_force;
        }
        if self.co.any_baseline {
            self.lowpass_anti_windup();
        }
        if any {
            return self.fault_all(f_act, servo_error, &wanted);
        }
        None
    }

    /// Halts every axis with a bad measurement (`f_act` or `servo_error`
    /// not a number), a bad increment (`wanted`, the law's, not a number),
    /// x2 over max_correction or the force over max_force, the first of
    /// these in that order; the first axis's fault. Called by
    /// [`Bank::step`] after the cycle's update, with its inputs.
    fn fault_all(
        &mut self,
        f_act: &[f64; N],
        servo_error: &[f64; N],
        wanted: &[f64; N],
    ) -> Option<(usize, Fault)> {
        let mut first = None;
        for i in 0..N {
            // axis i's coefficients, before its halt changes them
            let co = &self.co;
            let force = if f_act[i].is_finite() { f_act[i] } else { 0.0 };
            let fault = if !f_act[i].is_finite() | !servo_error[i].is_finite() {
                Fault::BadMeasurement
            } else if wanted[i].is_nan() {
                Fault::BadIncrement
            } else if self.x2[i].abs() > co.max_correction[i] {
                Fault::MaxCorrection {
                    value: self.x2[i],
                    limit: co.max_correction[i],
                }
            } else if force.abs() > co.force_limit[i] {
                Fault::ForceLimit {
                    value: f_act[i],
                    limit: co.max_force[i],
                }
            } else {
                continue;
            };
            self.halt_for(i, fault);
            first = first.or(Some((i, fault)));
        }
        first
    }

    /// The increment the predictive law asks for on each axis (eq. 7 and,
    /// for impedance, the stiffness of section 8 acting on the correction
    /// since the switch, eq. 22-25; eq. 15 with v = k2, k2 divided by
    /// 1 + k_r'), v T on a velocity axis, 0 in position control; before the
    /// limiter. `f_act` is the force (or, with k_s = -1, the distance), so
    /// that Δp_des = (f_des - f_act) / k_s (eq. 1) for all. Both filters
    /// are computed on every axis and the axis's own selected.
    #[inline(always)]
    fn predictive_increments(&self, f_act: &[f64; N], p_act_sensed: &[f64; N]) -> [f64; N] {
        let co = &self.co;
        let mut wanted = [0.0; N];
        for i in 0..N {
            let (x1, x2) = (self.x1[i], self.x2[i]);
            let dp_des = (co.set_point[i] - f_act[i]) / co.k_s[i];
            let p_star = p_act_sensed[i] + dp_des;
            let e = p_star - x2 - co.k_rel[i] * (x2 - self.x2_switch[i]);
            let second = x1 + co.gain[i] * e - co.g1[i] * x1;
            let first = co.gain[i] * e;
            let law = select(co.second_order[i], second, first);
            wanted[i] = select(co.predictive[i], law, co.open_step[i]);
        }
        wanted
    }

    /// The increment of axis `i`'s section 3 baseline (P, PD or low-pass),
    /// before the limiter.
    fn baseline_increment(&mut self, i: usize, f_act: f64) -> f64 {
        let t = self.cycle;
        let mode = self.settings[i].mode;
        let Some(p) = mode.loop_params() else {
            return 0.0;
        };
        let force_error = mode.setpoint() - f_act;
        let e = self.baseline_error(i, p.contact, force_error);
        match p.law {
            Law::Predictive => 0.0,
            Law::P { kp } => t * kp * e,
            Law::Pd { kp, kd } => {
                let before = match self.e_prev[i] {
                    PdMemory::Error(e_prev) => e_prev,
                    // the error the switch saw: the same measurement against
                    // the set point it switched to
                    PdMemory::Switched { set_point } => {
                        let now = mode.setpoint();
                        let step = if p.contact == Contact::Distance {
                            set_point - now
                        } else {
                            now - set_point
                        };
                        e - step
                    }
                };
                self.e_prev[i] = PdMemory::Error(e);
                t * kp * e + kd * (e - before)
            }
            Law::Lowpass { kp, .. } => {
                let a = self.settings[i].lowpass_pole;
                self.lowpass_y[i] = a * self.lowpass_y[i] + (1.0 - a) * kp * e;
                t * self.lowpass_y[i]
            }
        }
    }

    /// The error a section 3 baseline acts on: the force error, less the
    /// impedance stiffness term (Fig. 12); for distance (k_s = -1) the
    /// position error d_act - d_des, so that a positive gain closes the gap.
    fn baseline_error(&self, i: usize, contact: Contact, force_error: f64) -> f64 {
        let k_rel = self.co.k_rel[i];
        let e = force_error - k_rel * contact.k_s() * (self.x2[i] - self.x2_switch[i]);
        if contact == Contact::Distance {
            -e
        } else {
            e
        }
    }

    /// A low-pass baseline's filter holds what the limiter let through.
    fn lowpass_anti_windup(&mut self) {
        for i in 0..N {
            let lowpass = self.settings[i]
                .mode
                .loop_params()
                .is_some_and(|p| matches!(p.law, Law::Lowpass { .. }));
            if lowpass {
                self.lowpass_y[i] = self.x1[i] / self.cycle;
            }
        }
    }

    fn halt_for(&mut self, i: usize, fault: Fault) {
        self.fault[i] = Some(fault);
        self.halt(i);
        // A fault must stop the axis even under a tiny a_max (1e-300 m/s² is
        // lost to rounding and the axis never slows): brake at least hard
        // enough to come to rest within another max_correction, never
        // harder than the robot's limit.
        let v = self.x1[i] / self.cycle;
        let s = self.settings[i];
        let needed = (v * v / (2.0 * s.max_correction)).min(self.defaults[i].a_max);
        if needed > s.a_max {
            self.set_settings(i, s.with_a_max(needed, self.cycle));
        }
    }

    /// Halts axis `i` (position control, stopping within its acceleration
    /// limit).
    pub fn halt(&mut self, i: usize) {
        let settings = self.resolve(i, &ControllerSpec::new(Mode::Position));
        self.set_settings(i, settings);
    }

    /// Axis `i`'s latched fault, if any.
    pub fn fault(&self, i: usize) -> Option<Fault> {
        self.fault[i]
    }

    /// Clears axis `i`'s latched fault (the axis stays halted).
    pub fn clear_fault(&mut self, i: usize) {
        self.fault[i] = None;
    }

    /// Takes axis `i`'s correction into the plan: x2 becomes 0 and every
    /// model state moves with it, so nothing the axis does changes. Returns
    /// the correction that the caller must add to the plan.
    pub fn rebase(&mut self, i: usize) -> f64 {
        let offset = self.x2[i];
        self.x2[i] = 0.0;
        self.x2_switch[i] -= offset;
        self.models.shift(i, -offset);
        offset
    }

    /// Axis `i`'s settings.
    pub fn settings(&self, i: usize) -> &Settings {
        &self.settings[i]
    }

    /// Axis `i`'s defaults.
    pub fn defaults(&self, i: usize) -> &AxisDefaults {
        &self.defaults[i]
    }

    /// Every axis's controller kind.
    pub fn kinds(&self) -> [ModeKind; N] {
        self.co.kind
    }

    /// Every axis's set point ([`Mode::setpoint`]).
    pub fn set_points(&self) -> [f64; N] {
        self.co.set_point
    }

    /// Every axis's speed limit ([`Settings::v_max`]).
    pub fn v_max(&self) -> [f64; N] {
        self.co.v_max
    }

    /// p_cor = x2 of every axis.
    pub fn p_cor(&self) -> [f64; N] {
        self.x2
    }

    /// Axis `i`'s corrective velocity δp / T of the last cycle.
    pub fn v_cor(&self, i: usize) -> f64 {
        self.x1[i] / self.cycle
    }

    /// True when no axis has a corrective velocity.
    pub fn at_rest(&self) -> bool {
        self.x1.iter().all(|x| *x == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::model::SensorModel;
    use crate::control::params::LoopParams;

    const T: f64 = 0.002;

    /// xorshift64*: a few random numbers without a dependency.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }

        fn pick(&mut self, n: usize) -> usize {
            ((self.next() * n as f64) as usize).min(n - 1)
        }
    }

    fn defaults(i: usize) -> AxisDefaults {
        AxisDefaults {
            v_max: 0.5,
            a_max: 5.0,
            max_correction: 0.05 + 0.01 * i as f64,
            max_force: 200.0,
            servo_omega: 40.0 + 5.0 * i as f64,
            servo_zeta: 0.7,
            sensor_delay: [0.0, 0.002, 0.004, 0.010, 0.034, 0.128][i],
            sensor_bandwidth: [None, Some(120.0)][i % 2],
        }
    }

    #[test]
    fn select_takes_every_bit_of_the_chosen_value() {
        let values = [
            0.0,
            -0.0,
            1.5,
            -2.25,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
            5e-324,
        ];
        for a in values {
            for b in values {
                assert_eq!(select(mask(true), a, b).to_bits(), a.to_bits());
                assert_eq!(select(mask(false), a, b).to_bits(), b.to_bits());
            }
        }
    }

    #[test]
    fn the_models_are_the_scalar_models_to_the_bit() {
        // one delay line shared by six axes of different delays, up to the
        // longest, against six SensorModels and SecondOrders of their own
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let defaults: [AxisDefaults; 6] = core::array::from_fn(defaults);
        let mut models = Models::new(T, &defaults);
        let servo: [SecondOrder; 6] =
            core::array::from_fn(|i| SecondOrder::new(defaults[i].servo_omega, 0.7, T));
        let mut servo_state = [nalgebra::Vector2::zeros(); 6];
        let mut sensors: [SensorModel; 6] = core::array::from_fn(|i| {
            let d = &defaults[i];
            SensorModel::new(delay_cycles(d.sensor_delay, T), d.sensor_bandwidth, T, 0.0)
        });
        assert_eq!(sensors[5].delay_cycles(), MAX_DELAY_CYCLES);
        let feedback = [false, true, false, true, true, false];
        for k in 0..3000 {
            let x2: [f64; 6] = core::array::from_fn(|_| rng.range(-0.01, 0.01));
            let error: [f64; 6] = core::array::from_fn(|_| rng.range(-1e-3, 1e-3));
            let seen = models.predict(&x2, &error, &feedback.map(mask));
            for i in 0..6 {
                servo[i].step(&mut servo_state[i], x2[i]);
                let hat = if feedback[i] {
                    servo_state[i][0]
                } else {
                    x2[i] - error[i]
                };
                let expected = sensors[i].step(hat);
                assert_eq!(seen[i].to_bits(), expected.to_bits(), "cycle {k}, axis {i}");
                assert_eq!(models.state[0][i].to_bits(), servo_state[i][0].to_bits());
                assert_eq!(models.state[1][i].to_bits(), servo_state[i][1].to_bits());
            }
            if k % 700 == 350 {
                // a rebase of axis k % 6
                let (i, offset) = (k % 6, rng.range(-0.01, 0.01));
                models.shift(i, offset);
                servo_state[i][0] += offset;
                sensors[i].shift(offset);
            }
            if k == 1900 {
                // a new sensor model on axis 2, started at its estimate
                let now = sensors[2].output();
                sensors[2] = SensorModel::new(9, Some(60.0), T, now);
                models.retune_sensor(2, (9, Some(60.0)), T);
            }
        }
    }

    fn random_params(rng: &mut Rng, distance: bool) -> LoopParams {
        let law = match rng.pick(5) {
            0 => Law::P {
                kp: rng.range(1e-4, 1e-2),
            },
            1 => Law::Pd {
                kp: rng.range(1e-4, 1e-2),
                kd: rng.range(1e-7, 1e-5),
            },
            2 => Law::Lowpass {
                kp: rng.range(1e-4, 1e-2),
                pole: rng.range(5.0, 50.0),
            },
            _ => Law::Predictive,
        };
        LoopParams {
            contact: if distance {
                Contact::Distance
            } else {
                Contact::Stiffness(rng.range(500.0, 5000.0))
            },
            c: rng.range(10.0, 80.0),
            filter: [Filter::Second, Filter::First][rng.pick(2)],
            feedback: [Feedback::ServoError, Feedback::Model][rng.pick(2)],
            servo_omega: rng.range(30.0, 60.0),
            servo_zeta: rng.range(0.6, 1.0),
            sensor_delay: T * rng.pick(8) as f64,
            sensor_bandwidth: [None, Some(rng.range(50.0, 200.0))][rng.pick(2)],
            law,
        }
    }

    fn random_spec(rng: &mut Rng) -> ControllerSpec {
        let mode = match rng.pick(5) {
            0 => Mode::Position,
            1 => Mode::Velocity {
                v: rng.range(-0.05, 0.05),
            },
            2 => Mode::Force {
                f_des: rng.range(-20.0, 20.0),
                params: random_params(rng, false),
            },
            3 => Mode::Impedance {
                k_rel: rng.range(0.0, 3.0),
                f_des: rng.range(-20.0, 20.0),
                params: random_params(rng, false),
            },
            _ => Mode::Distance {
                d_des: rng.range(0.001, 0.01),
                params: random_params(rng, true),
            },
        };
        ControllerSpec {
            a_max: [None, Some(rng.range(0.5, 10.0))][rng.pick(2)],
            ..ControllerSpec::new(mode)
        }
    }

    fn bits<const N: usize>(v: &[f64; N]) -> [u64; N] {
        v.map(f64::to_bits)
    }

    #[test]
    fn a_bank_of_six_is_six_banks_of_one_to_the_bit() {
        // every controller, law, filter and feedback, switched and retuned at
        // random, with measurements that are sometimes not numbers and
        // corrections that run into their bounds: the six axes of one bank
        // compute exactly what each would alone
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let mut six = Bank::<6>::new(T, core::array::from_fn(defaults));
        let mut ones: [Bank<1>; 6] = core::array::from_fn(|i| Bank::new(T, [defaults(i)]));
        let (mut faults, mut laws) = (0, [false; 4]);
        for k in 0..20_000 {
            if k % 50 == 0 {
                let i = rng.pick(6);
                let spec = random_spec(&mut rng);
                let retune = rng.next() < 0.3;
                let (a, b) = if retune {
                    (six.retune(i, &spec), ones[i].retune(0, &spec))
                } else {
                    (six.switch(i, &spec), ones[i].switch(0, &spec))
                };
                assert_eq!(a, b);
                if let Some(p) = spec.mode.loop_params().filter(|_| a.is_ok()) {
                    laws[match p.law {
                        Law::Predictive => 0,
                        Law::P { .. } => 1,
                        Law::Pd { .. } => 2,
                        Law::Lowpass { .. } => 3,
                    }] = true;
                }
            }
            if k % 997 == 0 {
                let i = rng.pick(6);
                assert_eq!(six.rebase(i).to_bits(), ones[i].rebase(0).to_bits());
            }
            let f_act: [f64; 6] = core::array::from_fn(|_| match rng.pick(400) {
                0 => f64::NAN,
                _ => rng.range(-30.0, 30.0),
            });
            let error: [f64; 6] = core::array::from_fn(|_| rng.range(-1e-4, 1e-4));
            let out = six.step(&f_act, &error);
            let mut first = None;
            for i in 0..6 {
                let one = ones[i].step(&[f_act[i]], &[error[i]]);
                let lane = [out.increment[i], out.p_cor[i], out.v_cor[i], out.a_cor[i]];
                let alone = [one.increment[0], one.p_cor[0], one.v_cor[0], one.a_cor[0]];
                assert_eq!(bits(&lane), bits(&alone), "cycle {k} axis {i}");
                assert_eq!(six.settings(i), ones[i].settings(0), "cycle {k} axis {i}");
                first = first.or(one.fault.map(|(_, f)| (i, f)));
                if six.fault(i).is_some() {
                    faults += 1;
                    six.clear_fault(i);
                    ones[i].clear_fault(0);
                }
            }
            assert_eq!(out.fault, first, "cycle {k}");
        }
        assert!(faults > 20, "{faults} faults");
        assert_eq!(laws, [true; 4]);
    }
}
