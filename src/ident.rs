//! Identification from a test movement (paper, section 10 and Fig. 15): a
//! position-controlled move of a known distance into a contact and back,
//! recorded in a trace, gives the contact stiffness k_s, the force sensor's
//! dead time and first-order bandwidth (eq. 6) and the position loop's
//! omega_r and zeta_r (eq. 5), each with its uncertainty.
//!
//! The axis is one of base (a test movement runs without a task, as
//! `std.test_movement` does): the force along it is read from the sensor's
//! samples (`/fprog/wrench`), the positions from `/fprog/axes`.
//!
//! - **Sensor and stiffness** ([`fit_sensor`]): the force the measured
//!   position implies, `f0 + k_s (p_act - p_ref)`, held over each cycle,
//!   passes a dead time τ and a lag a_s/(s + a_s) and is compared with every
//!   sensor sample at its sampling instant (the sensor's period and phase
//!   are read off the samples' arrival times). For each (τ, a_s) the model
//!   is linear in (f0, k_s), solved in closed form; (τ, a_s) are found on
//!   zooming grids.
//! - **Position loop** ([`fit_servo`]): G_r with a zero-order hold, driven
//!   by p_des per cycle, against p_act, plus a constant offset (the static
//!   deflection under the contact force).
//!
//! Uncertainties are one standard deviation from the Gauss-Newton
//! covariance s² (JᵀJ)⁻¹ at the optimum, s² the residual variance. Samples
//! are not independent (the sensor's noise is held and low-passed), so they
//! are a lower bound; a bias (friction, elasticity of an arm) is not in them.

use nalgebra::{DMatrix, Vector2};

use crate::check::builtins::Range;
use crate::control::model::SecondOrder;
use crate::trace::{Trace, AXIS_NAMES};

/// An estimate and its standard deviation, in SI units.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// One standard deviation.
    pub uncertainty: f64,
}

/// What a test movement gives.
#[derive(Clone, PartialEq, Debug)]
pub struct Identification {
    /// The axis (0..6, x y z rx ry rz).
    pub axis: usize,
    /// Contact stiffness k_s (N/m, Nm/rad).
    pub stiffness: Estimate,
    /// The sensor's dead time (s).
    pub sensor_delay: Estimate,
    /// The sensor's first-order bandwidth a_s (1/s).
    pub sensor_bandwidth: Estimate,
    /// The position loop's omega_r (1/s).
    pub servo_omega: Estimate,
    /// The position loop's zeta_r.
    pub servo_zeta: Estimate,
    /// RMS residual of the sensor model against the samples (N, Nm).
    pub residual: f64,
    /// RMS residual of the position loop model against p_act (m, rad).
    pub servo_residual: f64,
    /// The control cycle (s).
    pub cycle: f64,
    /// The sensor's sample period (s).
    pub sensor_period: f64,
    /// The time span fitted (s).
    pub window: (f64, f64),
}

/// Why a trace holds no usable test movement.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum IdentError {
    /// Too few per-cycle records.
    #[error("the trace has {0} /fprog/axes messages; a test movement needs at least 100 cycles")]
    TooShort(usize),
    /// No force sensor samples.
    #[error("the trace has no force sensor samples (/fprog/wrench is empty): a test movement needs a force_torque sensor")]
    NoSensor,
    /// The force never changed: no contact.
    #[error("the force on {axis} never changes by more than {change:.3} N/Nm: the trace holds no contact (move into the contact, e.g. with std.test_movement)")]
    NoContact {
        /// The axis' name.
        axis: &'static str,
        /// The largest change seen.
        change: f64,
    },
    /// In contact, but the position set point did not move.
    #[error("on {axis} the position set point moves only {moved_mm:.3} mm while in contact ({t0:.3} s to {t1:.3} s): a test movement must press a known distance into the contact and rest")]
    NoMovement {
        /// The axis' name.
        axis: &'static str,
        /// How far p_des moved in contact (mm or mrad).
        moved_mm: f64,
        /// The contact's start (s).
        t0: f64,
        /// Its end (s).
        t1: f64,
    },
    /// The contact is too short to fit.
    #[error("the contact on {axis} lasts {seconds:.3} s with {samples} sensor samples; a test movement needs at least 0.4 s in contact and 20 samples")]
    ShortContact {
        /// The axis' name.
        axis: &'static str,
        /// Its length (s).
        seconds: f64,
        /// Samples in it.
        samples: usize,
    },
    /// Only base is supported.
    #[error("the trace was recorded in a task frame on {0}; run the test movement without a task (in base), as std.test_movement does")]
    InTaskFrame(&'static str),
}

/// The series one axis' fit works on.
#[derive(Clone, Debug)]
pub struct Series {
    /// Cycle times (end of each cycle).
    pub t: Vec<f64>,
    /// p_des per cycle.
    pub p_des: Vec<f64>,
    /// p_act per cycle.
    pub p_act: Vec<f64>,
    /// Sensor samples: (sampling instant, arrival, value).
    pub samples: Vec<(f64, f64, f64)>,
    /// The control cycle (s).
    pub cycle: f64,
    /// The sensor period (s).
    pub period: f64,
}

/// Seconds left out after the contact begins and before it ends, so that
/// every fitted sample's history lies in the contact.
const GUARD: f64 = 0.15;

/// Identifies the test movement on `axis` (default: the axis whose force
/// changed most).
pub fn identify(trace: &Trace, axis: Option<usize>) -> Result<Identification, IdentError> {
    if trace.axes.len() < 100 {
        return Err(IdentError::TooShort(trace.axes.len()));
    }
    if trace.wrench.len() < 2 {
        return Err(IdentError::NoSensor);
    }
    let axis = axis.unwrap_or_else(|| loudest_axis(trace));
    let name = AXIS_NAMES[axis];
    let series = series(trace, axis);
    let (c0, c1) = contact(&series, name)?;
    let in_task = trace
        .axes
        .iter()
        .filter(|r| r.t >= c0 && r.t <= c1)
        .any(|r| {
            r.mode
                .iter()
                .any(|m| *m != crate::control::ModeKind::Position)
        });
    if in_task {
        return Err(IdentError::InTaskFrame(name));
    }
    let window = (c0 + GUARD, c1 - GUARD.min(0.05));
    let moved = range(
        series
            .t
            .iter()
            .zip(&series.p_des)
            .filter(|(t, _)| **t >= window.0 && **t <= window.1)
            .map(|(_, p)| *p),
    );
    if moved < 1e-5 {
        return Err(IdentError::NoMovement {
            axis: name,
            moved_mm: moved * 1e3,
            t0: c0,
            t1: c1,
        });
    }
    let window = (
        first_rest_end(&series, window).unwrap_or(window.0),
        window.1,
    );
    let sensor = fit_sensor(&series, window);
    let servo = fit_servo(&series, window);
    Ok(Identification {
        axis,
        stiffness: sensor.stiffness,
        sensor_delay: sensor.delay,
        sensor_bandwidth: sensor.bandwidth,
        servo_omega: servo.omega,
        servo_zeta: servo.zeta,
        residual: sensor.rms,
        servo_residual: servo.rms,
        cycle: series.cycle,
        sensor_period: series.period,
        window,
    })
}

/// The end of the first rest in `window` (p_des still for at least 0.2 s,
/// then moving), less 50 ms: where the informative part of a test movement
/// starts. Before it the tool only went into the contact, slowly (where
/// an arm's friction and gear play matter most).
fn first_rest_end(s: &Series, window: (f64, f64)) -> Option<f64> {
    let i0 = s.t.partition_point(|t| *t < window.0).max(1);
    let i1 = s.t.partition_point(|t| *t <= window.1);
    let mut still_since = s.t[i0];
    for k in i0..i1 {
        if s.p_des[k] != s.p_des[k - 1] {
            if s.t[k] - still_since >= 0.2 {
                return Some((s.t[k] - 0.05).max(window.0));
            }
            still_since = s.t[k];
        }
    }
    None
}

fn range(values: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo.is_finite() {
        hi - lo
    } else {
        0.0
    }
}

fn sample_value(w: &crate::trace::WrenchRecord, axis: usize) -> f64 {
    if axis < 3 {
        w.force[axis]
    } else {
        w.torque[axis - 3]
    }
}

/// The translational axis whose force changed most.
fn loudest_axis(trace: &Trace) -> usize {
    (0..3)
        .max_by(|&a, &b| {
            let r = |i| range(trace.wrench.iter().map(|w| sample_value(w, i)));
            r(a).total_cmp(&r(b))
        })
        .unwrap_or(2)
}

/// The series of `axis`, with each sample's sampling instant.
pub fn series(trace: &Trace, axis: usize) -> Series {
    let t: Vec<f64> = trace.axes.iter().map(|r| r.t).collect();
    let n = t.len();
    let cycle = (t[n - 1] - t[0]) / (n - 1) as f64;
    let arrivals: Vec<f64> = trace.wrench.iter().map(|w| w.t).collect();
    let (period, instants) = sampling_instants(&arrivals, cycle);
    Series {
        p_des: trace.axes.iter().map(|r| r.p_des[axis]).collect(),
        p_act: trace.axes.iter().map(|r| r.p_act[axis]).collect(),
        samples: trace
            .wrench
            .iter()
            .zip(instants)
            .map(|(w, s)| (s, w.t, sample_value(w, axis)))
            .collect(),
        t,
        cycle,
        period,
    }
}

/// The sensor's period and the instant each sample was taken: samples are
/// taken every period at a fixed phase and arrive with the next cycle's
/// record, so the period is the slope of arrival against sample number and
/// the phase the earliest arrival relative to it. A sensor at least as fast
/// as the cycle is taken as sampled at arrival.
fn sampling_instants(arrivals: &[f64], cycle: f64) -> (f64, Vec<f64>) {
    let n = arrivals.len();
    let t0 = arrivals[0];
    let rough = (arrivals[n - 1] - t0) / (n - 1) as f64;
    if rough <= cycle * 1.01 {
        return (rough.min(cycle), arrivals.to_vec());
    }
    let k: Vec<f64> = arrivals
        .iter()
        .map(|a| ((a - t0) / rough).round())
        .collect();
    let (mk, ma) = (
        k.iter().sum::<f64>() / n as f64,
        arrivals.iter().sum::<f64>() / n as f64,
    );
    let sxy: f64 = k
        .iter()
        .zip(arrivals)
        .map(|(k, a)| (k - mk) * (a - ma))
        .sum();
    let sxx: f64 = k.iter().map(|k| (k - mk) * (k - mk)).sum();
    let period = sxy / sxx;
    let phase = k
        .iter()
        .zip(arrivals)
        .map(|(k, a)| a - k * period)
        .fold(f64::INFINITY, f64::min);
    (period, k.iter().map(|k| phase + k * period).collect())
}

/// The longest span where the force differs from its first value by more
/// than a fifth of its largest change.
fn contact(series: &Series, axis: &'static str) -> Result<(f64, f64), IdentError> {
    let f0 = series.samples[0].2;
    let change = series
        .samples
        .iter()
        .map(|s| (s.2 - f0).abs())
        .fold(0.0, f64::max);
    if change < 0.05 {
        return Err(IdentError::NoContact { axis, change });
    }
    let threshold = 0.2 * change;
    let mut best = (0.0, 0.0, 0usize);
    let mut start: Option<(f64, usize)> = None;
    for (i, s) in series.samples.iter().enumerate() {
        let inside = (s.2 - f0).abs() > threshold;
        match (inside, start) {
            (true, None) => start = Some((s.1, i)),
            (false, Some((t, j))) => {
                if s.1 - t > best.1 - best.0 {
                    best = (t, s.1, i - j);
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some((t, j)) = start {
        let last = series.samples[series.samples.len() - 1].1;
        if last - t > best.1 - best.0 {
            best = (t, last, series.samples.len() - j);
        }
    }
    let (t0, t1, samples) = best;
    if t1 - t0 < 0.4 || samples < 20 {
        return Err(IdentError::ShortContact {
            axis,
            seconds: t1 - t0,
            samples,
        });
    }
    Ok((t0, t1))
}

/// The sensor model's fit.
#[derive(Clone, Copy, Debug)]
pub struct SensorFit {
    /// k_s.
    pub stiffness: Estimate,
    /// Dead time.
    pub delay: Estimate,
    /// Bandwidth.
    pub bandwidth: Estimate,
    /// The force offset f0 at p_ref.
    pub offset: f64,
    /// The reference position p_ref.
    pub reference: f64,
    /// RMS residual.
    pub rms: f64,
}

/// The lagged, delayed position `p_act(t - tau) - reference` at each
/// sampling instant in `window`, through a_s/(s + a_s) from rest at its
/// input GUARD before the window; with the sample values.
fn lagged(s: &Series, reference: f64, tau: f64, a: f64, window: (f64, f64)) -> Vec<(f64, f64)> {
    // input at time x: p_act of the record of the cycle holding x - tau
    let index = |x: f64| s.t.partition_point(|t| *t <= x).min(s.t.len() - 1);
    let start = window.0 - GUARD;
    let mut i = index(start - tau);
    let mut now = start;
    let mut y = s.p_act[i] - reference;
    let mut out = Vec::new();
    for &(taken, _, value) in s.samples.iter() {
        if taken < window.0 || taken > window.1 {
            continue;
        }
        // advance to `taken` over the input's breakpoints t_i + tau
        while i + 1 < s.t.len() && s.t[i] + tau <= taken {
            let at = (s.t[i] + tau).max(now);
            y = relax(y, s.p_act[i] - reference, a, at - now);
            now = at;
            i += 1;
        }
        y = relax(y, s.p_act[i] - reference, a, taken - now);
        now = taken;
        out.push((y, value));
    }
    out
}

/// A first-order lag with bandwidth `a` after `dt` towards `u` from `y`.
fn relax(y: f64, u: f64, a: f64, dt: f64) -> f64 {
    u + (y - u) * (-a * dt.max(0.0)).exp()
}

/// Solves y = f0 + k w by least squares: (f0, k, sum of squares).
fn linear(pairs: &[(f64, f64)]) -> (f64, f64, f64) {
    let n = pairs.len() as f64;
    let (mw, my) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sww: f64 = pairs.iter().map(|p| (p.0 - mw).powi(2)).sum();
    let swy: f64 = pairs.iter().map(|p| (p.0 - mw) * (p.1 - my)).sum();
    let k = if sww > 0.0 { swy / sww } else { 0.0 };
    let f0 = my - k * mw;
    let sse = pairs.iter().map(|p| (p.1 - f0 - k * p.0).powi(2)).sum();
    (f0, k, sse)
}

/// Minimises `cost` over a box by zooming grids (`n`×`n`, five levels).
fn zoom(mut lo: [f64; 2], mut hi: [f64; 2], n: usize, cost: impl Fn(f64, f64) -> f64) -> [f64; 2] {
    let mut best = [lo[0], lo[1]];
    for _ in 0..5 {
        let mut best_cost = f64::INFINITY;
        let step = [
            (hi[0] - lo[0]) / (n - 1) as f64,
            (hi[1] - lo[1]) / (n - 1) as f64,
        ];
        for i in 0..n {
            for j in 0..n {
                let x = [lo[0] + step[0] * i as f64, lo[1] + step[1] * j as f64];
                let c = cost(x[0], x[1]);
                if c < best_cost {
                    (best_cost, best) = (c, x);
                }
            }
        }
        for d in 0..2 {
            let (l, h) = (lo[d], hi[d]);
            lo[d] = (best[d] - 2.0 * step[d]).max(l);
            hi[d] = (best[d] + 2.0 * step[d]).min(h);
        }
    }
    best
}

/// One standard deviation of each parameter from residuals `r(x)` at `x`
/// (numerical Jacobian with steps `h`).
fn uncertainties(x: &[f64], h: &[f64], r: impl Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let r0 = r(x);
    let (m, p) = (r0.len(), x.len());
    let mut j = DMatrix::zeros(m, p);
    for c in 0..p {
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[c] += h[c];
        xm[c] -= h[c];
        let (rp, rm) = (r(&xp), r(&xm));
        for row in 0..m.min(rp.len()).min(rm.len()) {
            j[(row, c)] = (rp[row] - rm[row]) / (2.0 * h[c]);
        }
    }
    let s2 = r0.iter().map(|v| v * v).sum::<f64>() / (m as f64 - p as f64).max(1.0);
    match (j.transpose() * &j).try_inverse() {
        Some(cov) => (0..p).map(|c| (s2 * cov[(c, c)]).max(0.0).sqrt()).collect(),
        None => vec![f64::INFINITY; p],
    }
}

/// Fits the sensor model and the stiffness on `window`.
pub fn fit_sensor(s: &Series, window: (f64, f64)) -> SensorFit {
    let reference = s.p_act[s.t.partition_point(|t| *t < window.0).min(s.t.len() - 1)];
    let sse = |tau: f64, log_a: f64| {
        let pairs = lagged(s, reference, tau, log_a.exp(), window);
        linear(&pairs).2
    };
    let [tau, log_a] = zoom([0.0, 10f64.ln()], [0.08, 5000f64.ln()], 33, sse);
    let a = log_a.exp();
    let pairs = lagged(s, reference, tau, a, window);
    let (f0, k, sse) = linear(&pairs);
    let residuals = |x: &[f64]| -> Vec<f64> {
        lagged(s, reference, x[2], x[3], window)
            .iter()
            .map(|(w, y)| y - x[0] - x[1] * w)
            .collect()
    };
    let h = [
        1e-3 * f0.abs().max(0.01),
        1e-3 * k.abs().max(1.0),
        1e-4,
        1e-3 * a,
    ];
    let u = uncertainties(&[f0, k, tau, a], &h, residuals);
    SensorFit {
        stiffness: Estimate {
            value: k.abs(),
            uncertainty: u[1],
        },
        delay: Estimate {
            value: tau,
            uncertainty: u[2],
        },
        bandwidth: Estimate {
            value: a,
            uncertainty: u[3],
        },
        offset: f0,
        reference,
        rms: (sse / pairs.len() as f64).sqrt(),
    }
}

/// The sensor model's output at each sample in `window`: (instant, measured, model).
pub fn sensor_model(s: &Series, fit: &SensorFit, window: (f64, f64)) -> Vec<(f64, f64, f64)> {
    let k = fit.stiffness.value * if fit_sign(s, fit, window) { 1.0 } else { -1.0 };
    let instants = s
        .samples
        .iter()
        .filter(|x| x.0 >= window.0 && x.0 <= window.1)
        .map(|x| x.0);
    lagged(
        s,
        fit.reference,
        fit.delay.value,
        fit.bandwidth.value,
        window,
    )
    .into_iter()
    .zip(instants)
    .map(|((w, y), t)| (t, y, fit.offset + k * w))
    .collect()
}

/// The sign of the fitted slope (the stiffness is reported as its size).
fn fit_sign(s: &Series, fit: &SensorFit, window: (f64, f64)) -> bool {
    let pairs = lagged(
        s,
        fit.reference,
        fit.delay.value,
        fit.bandwidth.value,
        window,
    );
    linear(&pairs).1 >= 0.0
}

/// The position loop's fit.
#[derive(Clone, Copy, Debug)]
pub struct ServoFit {
    /// omega_r.
    pub omega: Estimate,
    /// zeta_r.
    pub zeta: Estimate,
    /// The constant offset of p_act.
    pub offset: f64,
    /// RMS residual.
    pub rms: f64,
}

/// G_r(p_des) on `window`, from p_act's state before it: (t, p_act, model
/// without offset) per cycle.
fn servo_run(s: &Series, omega: f64, zeta: f64, window: (f64, f64)) -> Vec<(f64, f64, f64)> {
    let g = SecondOrder::new(omega, zeta, s.cycle);
    let i0 = s.t.partition_point(|t| *t < window.0).max(2);
    let i1 = s.t.partition_point(|t| *t <= window.1);
    let mut x = Vector2::new(
        s.p_act[i0 - 1],
        (s.p_act[i0 - 1] - s.p_act[i0 - 2]) / s.cycle,
    );
    (i0..i1)
        .map(|k| {
            g.step(&mut x, s.p_des[k]);
            (s.t[k], s.p_act[k], x[0])
        })
        .collect()
}

/// Fits G_r from p_des to p_act on `window` (which must hold a move).
pub fn fit_servo(s: &Series, window: (f64, f64)) -> ServoFit {
    let window = (window.0 - GUARD, window.1);
    let fit = |omega: f64, zeta: f64| -> (f64, f64, usize) {
        let run = servo_run(s, omega, zeta, window);
        let n = run.len();
        let b = run.iter().map(|r| r.1 - r.2).sum::<f64>() / n as f64;
        let sse = run.iter().map(|r| (r.1 - r.2 - b).powi(2)).sum();
        (b, sse, n)
    };
    let top = (0.45 / s.cycle).ln();
    let [log_w, zeta] = zoom([2f64.ln(), 0.1], [top, 3.0], 17, |lw, z| fit(lw.exp(), z).1);
    let omega = log_w.exp();
    let (b, sse, n) = fit(omega, zeta);
    let residuals = |x: &[f64]| -> Vec<f64> {
        servo_run(s, x[0], x[1], window)
            .iter()
            .map(|r| r.1 - r.2 - x[2])
            .collect()
    };
    let u = uncertainties(&[omega, zeta, b], &[1e-3 * omega, 1e-3, 1e-7], residuals);
    ServoFit {
        omega: Estimate {
            value: omega,
            uncertainty: u[0],
        },
        zeta: Estimate {
            value: zeta,
            uncertainty: u[1],
        },
        offset: b,
        rms: (sse / n as f64).sqrt(),
    }
}

/// The fitted position loop's response on the identification's window:
/// (t, p_act, model) per cycle.
pub fn servo_model(s: &Series, id: &Identification) -> Vec<(f64, f64, f64)> {
    let fit = fit_servo(s, id.window);
    servo_run(
        s,
        id.servo_omega.value,
        id.servo_zeta.value,
        (id.window.0 - GUARD, id.window.1),
    )
    .into_iter()
    .map(|(t, p, m)| (t, p, m + fit.offset))
    .collect()
}

impl Identification {
    /// The identification as the JSON object of `fprog identify --json`,
    /// in SI units: the estimates, the sensor model's RMS residual, and
    /// (beyond the keys scripts rely on) the uncertainties, the position
    /// loop's residual, the cycle and the sensor's period.
    pub fn to_json(&self) -> serde_json::Value {
        let u = |e: &Estimate| e.uncertainty;
        serde_json::json!({
            "axis": AXIS_NAMES[self.axis],
            "stiffness": self.stiffness.value,
            "sensor_delay": self.sensor_delay.value,
            "sensor_bandwidth": self.sensor_bandwidth.value,
            "servo_omega": self.servo_omega.value,
            "servo_zeta": self.servo_zeta.value,
            "residual": self.residual,
            "uncertainty": {
                "stiffness": u(&self.stiffness),
                "sensor_delay": u(&self.sensor_delay),
                "sensor_bandwidth": u(&self.sensor_bandwidth),
                "servo_omega": u(&self.servo_omega),
                "servo_zeta": u(&self.servo_zeta),
            },
            "servo_residual": self.servo_residual,
            "cycle": self.cycle,
            "sensor_period": self.sensor_period,
            "window": [self.window.0, self.window.1],
        })
    }

    /// Reads the object of [`Identification::to_json`]. The required keys
    /// are those of `fprog identify --json`; `cycle` defaults to 2 ms and
    /// `sensor_period` to the cycle, the uncertainties to 0.
    pub fn from_json(v: &serde_json::Value) -> Result<Identification, String> {
        let number = |key: &str| -> Result<f64, String> {
            v.get(key)
                .and_then(serde_json::Value::as_f64)
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("the identification has no number `{key}`"))
        };
        let uncertainty = |key: &str| {
            v.get("uncertainty")
                .and_then(|u| u.get(key))
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(0.0)
        };
        let estimate = |key: &str| -> Result<Estimate, String> {
            Ok(Estimate {
                value: number(key)?,
                uncertainty: uncertainty(key),
            })
        };
        let axis_name = v
            .get("axis")
            .and_then(serde_json::Value::as_str)
            .ok_or("the identification has no `axis` (x, y, z, rx, ry or rz)")?;
        let axis = AXIS_NAMES
            .iter()
            .position(|n| *n == axis_name)
            .ok_or_else(|| format!("`{axis_name}` is no axis (x, y, z, rx, ry or rz)"))?;
        let cycle = optional(v, "cycle", "s", Range::Cycle)?.unwrap_or(0.002);
        let sensor_period = optional(v, "sensor_period", "s", SENSOR_PERIOD)?.unwrap_or(cycle);
        let within = |key: &str, unit: &str, range: Figure| -> Result<Estimate, String> {
            let e = estimate(key)?;
            check_figure(key, e.value, unit, range)?;
            Ok(e)
        };
        let positive = Figure::Language(Range::Positive);
        Ok(Identification {
            axis,
            stiffness: within("stiffness", "N/m", positive)?,
            sensor_delay: within("sensor_delay", "s", SENSOR_DELAY)?,
            sensor_bandwidth: within("sensor_bandwidth", "/s", positive)?,
            servo_omega: within("servo_omega", "/s", positive)?,
            servo_zeta: within("servo_zeta", "", positive)?,
            residual: number("residual")?,
            servo_residual: number("servo_residual").unwrap_or(0.0),
            cycle,
            sensor_period,
            window: (0.0, 0.0),
        })
    }
}

/// The range of a figure of an identification file: the range the
/// language holds the same quantity to (a robot's `cycle`, a sensor's
/// `period` and `delay`, a spring's `stiffness`, a plant's `omega` and
/// `zeta`), or a sensor's time within what the simulator can lag.
#[derive(Clone, Copy)]
enum Figure {
    /// As the checker holds a parameter.
    Language(Range),
    /// From the first to the second (s).
    Between(f64, f64, &'static str),
}

/// A sensor's sample period: from the shortest cycle to the longest lag.
const SENSOR_PERIOD: Figure = Figure::Between(
    1e-4,
    crate::spec::MAX_SENSOR_DELAY,
    "from 100 us to 1 s (a sensor sampled at least once a second)",
);

/// A sensor's dead time: from 0 to the longest a sensor may lag.
const SENSOR_DELAY: Figure = Figure::Between(
    0.0,
    crate::spec::MAX_SENSOR_DELAY,
    "from 0 to 1 s (the longest a sensor may lag)",
);

impl From<Range> for Figure {
    fn from(r: Range) -> Figure {
        Figure::Language(r)
    }
}

/// Refuses a figure `key` of `value` (in `unit`) outside `range`, naming
/// the key and the value as other messages write numbers (`1e300`, not
/// three hundred digits).
fn check_figure(key: &str, value: f64, unit: &str, range: Figure) -> Result<(), String> {
    let (ok, allowed) = match range {
        Figure::Language(r) => (r.contains(value) && value.is_finite(), r.describe()),
        Figure::Between(lo, hi, words) => ((lo..=hi).contains(&value), words),
    };
    if ok {
        return Ok(());
    }
    let shown = crate::units::format_number_short(value);
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    Err(format!("`{key}` must be {allowed}, not {shown}{unit}"))
}

/// An optional figure `key` of `v`, held to `range` when given.
fn optional(
    v: &serde_json::Value,
    key: &str,
    unit: &str,
    range: impl Into<Figure>,
) -> Result<Option<f64>, String> {
    let Some(x) = v.get(key) else {
        return Ok(None);
    };
    let value = x
        .as_f64()
        .ok_or_else(|| format!("`{key}` of the identification must be a number, not {x}"))?;
    check_figure(key, value, unit, range.into())?;
    Ok(Some(value))
}
