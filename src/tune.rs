//! Tuning a force (or impedance) controller from an identification, with
//! robustness margins (paper, sections 6 and 7, Figs. 9 to 11): the
//! predictive controller with servo-error feedback (eq. 20), its sensor
//! model set from the identification, is simulated on the decoupled plant
//! (the identified G_r, sensor and spring) for a grid of the double pole c
//! and the acceleration limit a_max, nominally and with a contact K× as
//! stiff and a servo S× as fast (each alone and both together). Of the
//! controllers whose overshoot stays within the bound in every case, the
//! one with the fastest nominal 10-90 % rise wins. The variants run in
//! parallel on every core, on the in-process lock-step runtime
//! ([`crate::interp::lockstep`]), without the interpreter.
//!
//! Every value the tuner simulates is a rounded one that prints exactly
//! (the identified plant too), so that the line it prints, pasted into a
//! program, runs the controller it simulated.

use std::sync::atomic::{AtomicUsize, Ordering};

use crate::control::{
    AxisDefaults, Contact, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, TaskCore,
};
use crate::ident::Identification;
use crate::runtime::Lockstep;
use crate::sim::target::{gcd, Sim};
use crate::spec::world::{ContactLaw, Object, Shape, World};
use crate::spec::{ForceSensorSpec, RobotConfig, Setup};

/// The plant a controller is tuned for, rounded to what prints exactly.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Plant {
    /// Contact stiffness k_s (N/m), whole.
    pub stiffness: f64,
    /// Sensor dead time (s), a multiple of 0.5 ms.
    pub sensor_delay: f64,
    /// Sensor bandwidth (1/s), whole; `None` for an ideal sensor.
    pub sensor_bandwidth: Option<f64>,
    /// Sensor sample period (s), a multiple of 0.5 ms.
    pub sensor_period: f64,
    /// omega_r (1/s), to 0.1.
    pub servo_omega: f64,
    /// zeta_r, to 0.01.
    pub servo_zeta: f64,
    /// Control cycle (s), a multiple of 0.5 ms.
    pub cycle: f64,
}

/// The steps the tuner rounds an identification's figures to, and the
/// least it takes of each: stiffness (N/m), sensor bandwidth (1/s), servo
/// omega (1/s), servo zeta.
const LEAST_STIFFNESS: f64 = 1.0;
/// See [`LEAST_STIFFNESS`].
const LEAST_BANDWIDTH: f64 = 1.0;
/// See [`LEAST_STIFFNESS`].
const LEAST_OMEGA: f64 = 0.1;
/// See [`LEAST_STIFFNESS`].
const LEAST_ZETA: f64 = 0.01;

/// `x` to a multiple of `step`; `x` itself where the multiple overflows
/// (1e308 to 0.1 is no infinity).
fn round_to(x: f64, step: f64) -> f64 {
    let r = (x / step).round() * step;
    if r.is_finite() {
        r
    } else {
        x
    }
}

/// Rounds to three significant digits.
pub fn round3(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = 10f64.powi(x.abs().log10().floor() as i32 - 2);
    let r = (x / e).round();
    // through three digits of decimal text, so that the value is the one
    // that prints
    format!("{:.2e}", r * e).parse().unwrap_or(r * e)
}

impl Plant {
    /// The plant of an identification, rounded: the dead time to 0.5 ms;
    /// the cycle and the sensor period as identified (whole microseconds)
    /// where the three share a tick of [`FINEST_TICK`] or more, the
    /// simulations' step, else to 0.5 ms too ([`Plant::rounding_notes`]
    /// says what changed).
    pub fn from_identification(id: &Identification) -> Plant {
        let ms = |s: f64| round_to(s * 1e3, 0.5).max(0.5) * 1e-3;
        let sensor_delay = round_to(id.sensor_delay.value * 1e3, 0.5) * 1e-3;
        let micros = |s: f64| (s * 1e6).round() as u64;
        let tick = gcd(
            gcd(micros(id.cycle), micros(id.sensor_period)),
            micros(sensor_delay),
        );
        let (cycle, sensor_period) = if tick as f64 * 1e-6 >= FINEST_TICK {
            (
                micros(id.cycle) as f64 / 1e6,
                micros(id.sensor_period) as f64 / 1e6,
            )
        } else {
            (ms(id.cycle), ms(id.sensor_period))
        };
        Plant {
            stiffness: round_to(id.stiffness.value, LEAST_STIFFNESS).max(LEAST_STIFFNESS),
            sensor_delay,
            sensor_bandwidth: (id.sensor_bandwidth.value < 4000.0)
                .then(|| round_to(id.sensor_bandwidth.value, LEAST_BANDWIDTH).max(LEAST_BANDWIDTH)),
            sensor_period,
            servo_omega: round_to(id.servo_omega.value, LEAST_OMEGA).max(LEAST_OMEGA),
            servo_zeta: round_to(id.servo_zeta.value, LEAST_ZETA).max(LEAST_ZETA),
            cycle,
        }
    }

    /// What the plant tuned for takes differently from the identification
    /// `id` it came from, in its times (by more than their rounding to
    /// whole microseconds): one line each, for the user.
    pub fn rounding_notes(&self, id: &Identification) -> Vec<String> {
        let mut notes = Vec::new();
        let mut note = |what: &str, used: f64, identified: f64| {
            if (used - identified).abs() > 0.5e-6 {
                notes.push(format!(
                    "note: tuned for {what} of {} ms, the identification's {:.3} ms rounded to 0.5 ms",
                    used * 1e3,
                    identified * 1e3
                ));
                true
            } else {
                false
            }
        };
        note(
            "a sensor dead time",
            self.sensor_delay,
            id.sensor_delay.value,
        );
        let cycle = note("a cycle", self.cycle, id.cycle);
        let period = note("a sensor period", self.sensor_period, id.sensor_period);
        if cycle || period {
            notes.push(format!(
                "note: the identification's cycle, sensor period and rounded dead time share no step of {} us, the finest the tuning simulates on",
                FINEST_TICK * 1e6
            ));
        }
        // the figures raised to the least the tuning takes (a bandwidth of
        // 1e-300/s was tuned as 1/s without a word)
        let floors = [
            (
                "stiffness",
                self.stiffness,
                id.stiffness.value,
                LEAST_STIFFNESS,
                "N/m",
            ),
            (
                "sensor bandwidth",
                self.sensor_bandwidth.unwrap_or(f64::INFINITY),
                id.sensor_bandwidth.value,
                LEAST_BANDWIDTH,
                "/s",
            ),
            (
                "servo omega",
                self.servo_omega,
                id.servo_omega.value,
                LEAST_OMEGA,
                "/s",
            ),
            (
                "servo zeta",
                self.servo_zeta,
                id.servo_zeta.value,
                LEAST_ZETA,
                "",
            ),
        ];
        for (what, used, identified, least, unit) in floors {
            if used == least && identified < least / 2.0 {
                notes.push(format!(
                    "note: tuned for a {what} of {least}{unit}, the least the tuning takes; the identification's is {identified:e}{unit}"
                ));
            }
        }
        notes
    }
}

/// The finest simulation step tuning takes (s): 50 us, 40 to a 2 ms cycle.
pub const FINEST_TICK: f64 = 50e-6;

/// Force control, or impedance control with k_r' = `k_rel` (eq. 22).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Goal {
    /// A force step.
    Force,
    /// A bias step under impedance control.
    Impedance {
        /// k_r'.
        k_rel: f64,
    },
}

/// A margin case: the real contact `stiffness_factor`× as stiff and the
/// servo `servo_factor`× as fast as identified.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Case {
    /// Factor on k_s.
    pub stiffness_factor: f64,
    /// Factor on omega_r.
    pub servo_factor: f64,
}

/// The nominal case.
pub const NOMINAL: Case = Case {
    stiffness_factor: 1.0,
    servo_factor: 1.0,
};

/// A step response's figures.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Response {
    /// 10-90 % rise time (s); `None` if 90 % is never reached.
    pub rise_time: Option<f64>,
    /// Overshoot over the final value, as a fraction of the step.
    pub overshoot: f64,
}

/// What to tune for.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Request {
    /// The plant.
    pub plant: Plant,
    /// Force or impedance.
    pub goal: Goal,
    /// The step of the set point (N), from 0 in contact at rest.
    pub step: f64,
    /// K: the stiffer contact to allow for.
    pub margin_stiffness: f64,
    /// S: the slower servo to allow for.
    pub margin_servo: f64,
    /// The largest overshoot allowed in every case (fraction of the step).
    pub max_overshoot: f64,
}

/// The tuned controller and its predicted responses.
#[derive(Clone, PartialEq, Debug)]
pub struct Tuning {
    /// The double pole c (1/s).
    pub c: f64,
    /// The acceleration limit (m/s²).
    pub a_max: f64,
    /// The nominal response.
    pub nominal: Response,
    /// Each margin case's response.
    pub margins: Vec<(Case, Response)>,
    /// Controllers simulated.
    pub simulated: usize,
}

/// Why no controller was found.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum TuneError {
    /// The plant cannot be simulated.
    #[error("the identified plant cannot be simulated: {0}")]
    Plant(String),
    /// Bad request figures.
    #[error("{0}")]
    Request(String),
    /// No controller meets the margins.
    #[error("no controller of c in 2..{c_max}/s and a_max in {a_min}..{a_max} m/s^2 keeps the overshoot within {percent} % in every margin case")]
    Infeasible {
        /// Largest c tried.
        c_max: f64,
        /// Smallest a_max tried (m/s²).
        a_min: f64,
        /// Largest a_max tried (m/s²).
        a_max: f64,
        /// The bound (%).
        percent: f64,
    },
}

/// The margin cases of a request: K alone, S alone, both.
pub fn cases(request: &Request) -> Vec<Case> {
    let (k, s) = (request.margin_stiffness, request.margin_servo);
    let mut out = vec![];
    if k != 1.0 {
        out.push(Case {
            stiffness_factor: k,
            servo_factor: 1.0,
        });
    }
    if s != 1.0 {
        out.push(Case {
            stiffness_factor: 1.0,
            servo_factor: s,
        });
    }
    if k != 1.0 && s != 1.0 {
        out.push(Case {
            stiffness_factor: k,
            servo_factor: s,
        });
    }
    out
}

/// The controller the tuner suggests for `plant` with `c` and `a_max`.
pub fn controller(plant: &Plant, goal: Goal, setpoint: f64, c: f64, a_max: f64) -> ControllerSpec {
    let params = LoopParams {
        contact: Contact::Stiffness(plant.stiffness),
        c,
        filter: Filter::Second,
        feedback: Feedback::ServoError,
        servo_omega: plant.servo_omega,
        servo_zeta: plant.servo_zeta,
        sensor_delay: plant.sensor_delay,
        sensor_bandwidth: plant.sensor_bandwidth,
        law: Law::Predictive,
    };
    let mode = match goal {
        Goal::Force => Mode::Force {
            f_des: setpoint,
            params,
        },
        Goal::Impedance { k_rel } => Mode::Impedance {
            k_rel,
            f_des: setpoint,
            params,
        },
    };
    ControllerSpec {
        a_max: Some(a_max),
        ..ControllerSpec::new(mode)
    }
}

const Z: usize = 2;

/// The simulated z axis for `case`, at rest touching the spring at 0.
fn lockstep(plant: &Plant, case: Case, seed: u64) -> Result<Lockstep<Sim>, TuneError> {
    let config = Setup {
        robot: RobotConfig::Decoupled {
            omega: plant.servo_omega * case.servo_factor,
            zeta: plant.servo_zeta,
        },
        cycle: plant.cycle,
        force_sensor: Some(ForceSensorSpec::new(
            plant.sensor_period,
            plant.sensor_delay,
            plant.sensor_bandwidth,
        )),
        distance_sensors: vec![],
        world: World {
            objects: vec![Object {
                name: None,
                shape: Shape::Spring {
                    axis: Z,
                    at: 0.0,
                    stiffness: plant.stiffness * case.stiffness_factor,
                    law: ContactLaw::LINEAR,
                },
            }],
        },
        seed,
    };
    let sim = Sim::new(&config).map_err(|e| TuneError::Plant(e.to_string()))?;
    let defaults = AxisDefaults {
        // the decoupled robot's defaults (`decoupled(...)`)
        v_max: 1.0,
        a_max: 1000.0,
        max_correction: 0.05,
        max_force: 1000.0,
        servo_omega: plant.servo_omega,
        servo_zeta: plant.servo_zeta,
        sensor_delay: plant.sensor_delay,
        sensor_bandwidth: plant.sensor_bandwidth,
    };
    Ok(Lockstep::new(TaskCore::new(plant.cycle, |_| defaults), sim))
}

/// Seconds simulated for a double pole `c` and a correction of `travel`
/// (m) at most `v_max` (m/s): long enough to settle, at most 8 s.
pub fn duration(c: f64, travel: f64, v_max: f64) -> f64 {
    (0.4 + 12.0 / c + 3.0 * travel / v_max).min(8.0)
}

/// The force on z per cycle after the set point steps from 0 to `step`
/// (the cycle of the step first), for [`duration`]; stops early once the
/// force passes `stop_above` (N).
pub fn step_response(
    request: &Request,
    case: Case,
    c: f64,
    a_max: f64,
    stop_above: f64,
) -> Result<Vec<f64>, TuneError> {
    let plant = &request.plant;
    let mut ls = lockstep(plant, case, 1)?;
    let at_rest = controller(plant, request.goal, 0.0, c, a_max);
    let spec = controller(plant, request.goal, request.step, c, a_max);
    let fault = |e: String| TuneError::Request(e);
    ls.core
        .switch(Z, &at_rest)
        .map_err(|e| fault(crate::units::ParamMessage(&e).to_string()))?;
    ls.cycle().map_err(|e| fault(e.to_string()))?;
    ls.core
        .retune(Z, &spec)
        .map_err(|e| fault(crate::units::ParamMessage(&e).to_string()))?;
    // eq. 18's velocity limit, the robot's at most
    let v_max = (std::f64::consts::E * a_max / c).min(1.0);
    let travel = request.step.abs() / (plant.stiffness * case.stiffness_factor);
    let n = (duration(c, travel, v_max) / plant.cycle).ceil() as usize;
    let mut out = Vec::with_capacity(n);
    // settled: the last 10/c (at least 0.1 s) within 0.1 % of a force step
    let settle = match request.goal {
        Goal::Force => ((10.0 / c).max(0.1) / plant.cycle) as usize,
        Goal::Impedance { .. } => usize::MAX,
    };
    for _ in 0..n {
        if ls.cycle().is_err() {
            // a supervision fault: as bad as it gets
            out.push(f64::INFINITY);
            break;
        }
        let f = ls.record().f_act[Z];
        out.push(f);
        if f > stop_above || settled(&out, request.step, settle) {
            break;
        }
    }
    Ok(out)
}

/// True when the last `n` samples of `y` lie within 0.1 % of `target`.
fn settled(y: &[f64], target: f64, n: usize) -> bool {
    y.len() > n
        && y[y.len() - n..]
            .iter()
            .all(|v| (v - target).abs() <= 1e-3 * target.abs())
}

/// Rise time and overshoot of a response whose final value is `target`
/// (its last sample when `None`).
pub fn figures(y: &[f64], cycle: f64, target: Option<f64>) -> Response {
    let last = y.last().copied().unwrap_or(0.0);
    let target = target.unwrap_or(last);
    let peak = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let overshoot = if target.abs() > 0.0 {
        ((peak - target) / target).max(0.0)
    } else {
        f64::INFINITY
    };
    // linear interpolation between cycles
    let crossing = |level: f64| -> Option<f64> {
        let l = level * target;
        let i = y.iter().position(|v| *v >= l)?;
        if i == 0 {
            return Some(0.0);
        }
        let (a, b) = (y[i - 1], y[i]);
        Some((i as f64 - 1.0 + (l - a) / (b - a)) * cycle)
    };
    let rise_time = match (crossing(0.1), crossing(0.9)) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    Response {
        rise_time,
        overshoot,
    }
}

/// The response of one case, stopping early past `max_overshoot`.
pub fn simulate(request: &Request, case: Case, c: f64, a_max: f64) -> Result<Response, TuneError> {
    let target = match request.goal {
        Goal::Force => Some(request.step),
        Goal::Impedance { .. } => None,
    };
    let stop = match target {
        Some(t) => t * (1.0 + request.max_overshoot) + 1e-9,
        None => f64::INFINITY,
    };
    let y = step_response(request, case, c, a_max, stop)?;
    Ok(figures(&y, request.plant.cycle, target))
}

/// The double poles tried first (1/s), E12 from 2/s to below the limit of
/// the cycle (c T < 0.7).
fn coarse_c(cycle: f64) -> Vec<f64> {
    let e12 = [1.0, 1.2, 1.5, 1.8, 2.2, 2.7, 3.3, 3.9, 4.7, 5.6, 6.8, 8.2];
    [1.0, 10.0, 100.0, 1000.0]
        .iter()
        .flat_map(|d| e12.iter().map(move |m| round3(m * d)))
        .filter(|c| *c >= 2.0 && c * cycle < 0.7)
        .collect()
}

/// The step the acceleration limits of [`coarse_a`] are for (N): the
/// default of `fprog tune --step`.
pub const GRID_STEP: f64 = 5.0;

/// The acceleration limits tried first (m/s²), E6 from 0.01 to 100 for a
/// step of [`GRID_STEP`], in proportion for another: the loop is linear but
/// for its limits, so the limit that shapes a step's response grows with
/// the step (a 1 N step took 0.015 m/s², a 100 N one 1.5; a 0.1 N step
/// found none from 0.01 up).
fn coarse_a(step: f64) -> Vec<f64> {
    let e6 = [1.0, 1.5, 2.2, 3.3, 4.7, 6.8];
    let grid = [0.01, 0.1, 1.0, 10.0]
        .iter()
        .flat_map(|d| e6.iter().map(move |m| round3(m * d)))
        .chain([100.0]);
    if step == GRID_STEP {
        return grid.collect();
    }
    grid.map(|a| round3(a * step / GRID_STEP)).collect()
}

/// `n` values from `lo` to `hi`, geometric, to three digits.
fn between(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let mut v: Vec<f64> = (0..n)
        .map(|i| round3(lo * (hi / lo).powf(i as f64 / (n - 1) as f64)))
        .collect();
    v.dedup();
    v
}

/// One controller evaluated on every case: the nominal response and the
/// margins', or `None` when a margin case overshoots.
type Evaluated = Option<(Response, Vec<(Case, Response)>)>;

/// The share of the overshoot bound the search uses: the rest is a reserve
/// for what the tuner cannot know, the sensor's sampling phase against the
/// step, which moves the overshoot by about 0.1 % of the step.
pub const RESERVE: f64 = 0.9;

fn evaluate(request: &Request, cases: &[Case], c: f64, a_max: f64) -> Result<Evaluated, TuneError> {
    let bound = request.max_overshoot * RESERVE;
    let mut margins = Vec::with_capacity(cases.len());
    for &case in cases {
        let r = simulate(request, case, c, a_max)?;
        if r.overshoot > bound || r.rise_time.is_none() {
            return Ok(None);
        }
        margins.push((case, r));
    }
    let nominal = simulate(request, NOMINAL, c, a_max)?;
    if nominal.overshoot > bound || nominal.rise_time.is_none() {
        return Ok(None);
    }
    Ok(Some((nominal, margins)))
}

/// Evaluates every (c, a_max) pair on all cores.
fn evaluate_all(
    request: &Request,
    cases: &[Case],
    pairs: &[(f64, f64)],
) -> Result<Vec<Evaluated>, TuneError> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = AtomicUsize::new(0);
    let results: Vec<Vec<(usize, Result<Evaluated, TuneError>)>> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(&(c, a)) = pairs.get(i) else { break };
                        mine.push((i, evaluate(request, cases, c, a)));
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().unwrap_or_default())
            .collect()
    });
    let mut out = vec![None; pairs.len()];
    for (i, r) in results.into_iter().flatten() {
        out[i] = r?;
    }
    Ok(out)
}

/// The fastest of the feasible: index and rise time.
fn fastest(evaluated: &[Evaluated]) -> Option<usize> {
    evaluated
        .iter()
        .enumerate()
        .filter_map(|(i, e)| Some((i, e.as_ref()?.0.rise_time?)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(i, _)| i)
}

/// Tunes c and a_max for `request`: a coarse grid, then a fine one around
/// its best.
pub fn tune(request: &Request) -> Result<Tuning, TuneError> {
    if !(request.step.is_finite() && request.step > 0.0) {
        return Err(TuneError::Request(format!(
            "the step must be a positive force, not {}",
            request.step
        )));
    }
    for (name, f) in [
        ("--margin-stiffness", request.margin_stiffness),
        ("--margin-servo", request.margin_servo),
    ] {
        if !(f.is_finite() && f > 0.0) {
            return Err(TuneError::Request(format!(
                "{name} must be a positive factor, not {f}"
            )));
        }
    }
    // the plant must simulate at all
    lockstep(&request.plant, NOMINAL, 1)?;
    let cases = cases(request);
    let cs = coarse_c(request.plant.cycle);
    let az = coarse_a(request.step);
    let grid: Vec<(f64, f64)> = cs
        .iter()
        .flat_map(|c| az.iter().map(move |a| (*c, *a)))
        .collect();
    let coarse = evaluate_all(request, &cases, &grid)?;
    let infeasible = || TuneError::Infeasible {
        c_max: cs.last().copied().unwrap_or(0.0),
        a_min: az.first().copied().unwrap_or(0.0),
        a_max: az.last().copied().unwrap_or(0.0),
        percent: request.max_overshoot * 100.0,
    };
    let best = fastest(&coarse).ok_or_else(infeasible)?;
    let (ci, ai) = (best / az.len(), best % az.len());
    let c_lo = cs[ci.saturating_sub(1)];
    let c_hi = cs[(ci + 1).min(cs.len() - 1)];
    let a_lo = az[ai.saturating_sub(1)];
    let a_hi = az[(ai + 1).min(az.len() - 1)];
    let fine: Vec<(f64, f64)> = between(c_lo, c_hi, 9)
        .into_iter()
        .flat_map(|c| between(a_lo, a_hi, 7).into_iter().map(move |a| (c, a)))
        .collect();
    let refined = evaluate_all(request, &cases, &fine)?;
    let mut all: Vec<((f64, f64), Evaluated)> = grid.into_iter().zip(coarse).collect();
    all.extend(fine.into_iter().zip(refined));
    let evaluated: Vec<Evaluated> = all.iter().map(|x| x.1.clone()).collect();
    let i = fastest(&evaluated).ok_or_else(infeasible)?;
    let ((c, a_max), Some((nominal, margins))) = all[i].clone() else {
        return Err(infeasible());
    };
    Ok(Tuning {
        c,
        a_max,
        nominal,
        margins,
        simulated: all.len() * (cases.len() + 1),
    })
}

/// Formats seconds as ms for the printed line (`10 ms`, `10.5 ms`).
fn ms(s: f64) -> String {
    format!("{} ms", round_to(s * 1e3, 0.01))
}

/// The controller as a line to paste into a program's task.
pub fn line(plant: &Plant, goal: Goal, step: f64, tuning: &Tuning) -> String {
    let bandwidth = plant
        .sensor_bandwidth
        .map_or(String::new(), |a| format!(", sensor_bandwidth: {a}/s"));
    let tail = format!(
        "stiffness: {} N/m, c: {}/s, a_max: {} m/s^2, sensor_delay: {}{bandwidth}",
        plant.stiffness,
        tuning.c,
        tuning.a_max,
        ms(plant.sensor_delay)
    );
    match goal {
        Goal::Force => format!("force({step} N, {tail})"),
        Goal::Impedance { k_rel } => {
            format!("impedance(k_rel: {k_rel}, bias: {step} N, {tail})")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identified(cycle: f64, period: f64, delay: f64) -> Identification {
        Identification::from_json(&serde_json::json!({
            "axis": "z", "stiffness": 2260.0, "sensor_delay": delay,
            "sensor_bandwidth": 120.0, "servo_omega": 50.0, "servo_zeta": 0.75,
            "residual": 0.02, "cycle": cycle, "sensor_period": period,
        }))
        .expect("a possible identification")
    }

    /// A cycle or a sensor period off the 0.5 ms grid is tuned for as it
    /// is when the times share a step of 50 us (1.25 ms was tuned as 1.5
    /// ms, silently); rounded, with notes, when they do not; the dead time,
    /// an estimate, to 0.5 ms, with a note when that changes it.
    #[test]
    fn times_off_the_half_millisecond_grid_are_kept_or_said_to_be_rounded() {
        let id = identified(0.00125, 0.007, 0.0100);
        let plant = Plant::from_identification(&id);
        assert_eq!(
            (plant.cycle, plant.sensor_period, plant.sensor_delay),
            (0.00125, 0.007, 0.010)
        );
        assert!(plant.rounding_notes(&id).is_empty());
        let id = identified(0.002, 0.007, 0.0103);
        let plant = Plant::from_identification(&id);
        assert_eq!(plant.sensor_delay, 0.0105);
        assert_eq!(
            plant.rounding_notes(&id),
            ["note: tuned for a sensor dead time of 10.5 ms, the identification's 10.300 ms rounded to 0.5 ms"]
        );
        // 7.013 ms and 1.25 ms share only 1 us
        let id = identified(0.00125, 0.007013, 0.010);
        let plant = Plant::from_identification(&id);
        assert_eq!((plant.cycle, plant.sensor_period), (0.0015, 0.007));
        let notes = plant.rounding_notes(&id);
        assert_eq!(notes.len(), 3, "{notes:?}");
        assert!(notes[0].contains("a cycle of 1.5 ms, the identification's 1.250 ms"));
        assert!(notes[2].contains("share no step of 50 us"));
    }

    fn paper() -> Request {
        Request {
            plant: Plant {
                stiffness: 2260.0,
                sensor_delay: 0.010,
                sensor_bandwidth: Some(120.0),
                sensor_period: 0.007,
                servo_omega: 50.0,
                servo_zeta: 0.75,
                cycle: 0.002,
            },
            goal: Goal::Force,
            step: 5.0,
            margin_stiffness: 2.0,
            margin_servo: 0.5,
            max_overshoot: 0.02,
        }
    }

    #[test]
    fn a_slow_controller_rises_without_overshoot() {
        let r = paper();
        let y = step_response(&r, NOMINAL, 10.0, 10.0, f64::INFINITY).unwrap();
        let f = figures(&y, 0.002, Some(5.0));
        assert!(f.overshoot < 0.02, "{f:?}");
        assert!(f.rise_time.is_some(), "{f:?}");
    }

    #[test]
    fn the_tuned_controller_keeps_every_margin() {
        let r = paper();
        let t = tune(&r).unwrap();
        assert_eq!(t.margins.len(), 3);
        for (_, m) in &t.margins {
            assert!(m.overshoot <= 0.02 && m.rise_time.is_some(), "{t:?}");
        }
        assert!(t.nominal.overshoot <= 0.02, "{t:?}");
    }

    /// The loop is linear but for its limits: a step 50 times smaller is
    /// tuned to the same c and a 50 times smaller a_max, and rises as fast.
    /// Before, the acceleration limits tried were 0.01 to 100 m/s² whatever
    /// the step, and a 0.1 N step found no controller at all.
    #[test]
    fn a_small_step_is_tuned_as_the_default_scaled() {
        let five = tune(&paper()).unwrap();
        let tenth = tune(&Request {
            step: 0.1,
            ..paper()
        })
        .unwrap();
        assert_eq!(tenth.c, five.c);
        assert_eq!(tenth.a_max, round3(five.a_max * 0.1 / GRID_STEP));
        let (a, b) = (tenth.nominal.rise_time, five.nominal.rise_time);
        assert!(
            a.zip(b).is_some_and(|(a, b)| (a - b).abs() < 1e-9),
            "{a:?} {b:?}"
        );
    }
}
