//! `fprog identify`, `fprog tune` and `fprog trace diff`: from a test
//! movement's trace to a tuned controller line, and the comparison of two
//! traces.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use super::Exit;
use crate::ident::{self, Estimate, Identification};
use crate::trace::{self, AXIS_NAMES};
use crate::tune::{self, Goal, Plant, Request};

/// The axis named `name` (x y z rx ry rz).
pub fn parse_axis(name: &str) -> Result<usize, String> {
    AXIS_NAMES
        .iter()
        .position(|n| *n == name)
        .ok_or_else(|| format!("`{name}` is no axis; give one of x, y, z, rx, ry, rz"))
}

fn read_trace(file: &Path) -> Result<trace::Trace, Exit> {
    trace::read(file).map_err(|e| {
        say!("error: cannot read {}: {e}", file.display());
        Exit::Io
    })
}

fn identify_trace(file: &Path, axis: Option<&str>) -> Result<Identification, Exit> {
    let axis = match axis.map(parse_axis).transpose() {
        Ok(a) => a,
        Err(e) => {
            say!("error: {e}");
            return Err(Exit::Usage);
        }
    };
    let t = read_trace(file)?;
    ident::identify(&t, axis).map_err(|e| {
        say!("error: {}: no usable test movement: {e}", file.display());
        Exit::Rejected
    })
}

fn print_out(text: &str) -> Exit {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Exit::Ok,
        Err(e) => super::output_failed(&e),
    }
}

fn pm(e: &Estimate, scale: f64, unit: &str) -> String {
    let (v, u) = (e.value * scale, e.uncertainty * scale);
    // as many decimals as the uncertainty's second digit asks for
    let decimals = if u > 0.0 && u.is_finite() {
        (1 - u.log10().floor() as i32).clamp(0, 6) as usize
    } else {
        3
    };
    format!("{v:.decimals$} ± {u:.decimals$} {unit}")
}

/// The text report of an identification.
pub fn report(id: &Identification) -> String {
    let name = AXIS_NAMES[id.axis];
    let (lin, ang) = (id.axis < 3, id.axis >= 3);
    let (k_unit, f_unit) = if ang { ("Nm/rad", "Nm") } else { ("N/m", "N") };
    let p_unit = if lin { "mm" } else { "mrad" };
    format!(
        "test movement on {name}, fitted from {:.3} s to {:.3} s (cycle {} ms, sensor sampled every {:.2} ms)\n\
         stiffness         {}\n\
         sensor_delay      {}\n\
         sensor_bandwidth  {}\n\
         servo_omega       {}\n\
         servo_zeta        {}\n\
         residual          {:.4} {f_unit} rms (sensor model), {:.4} {p_unit} rms (position loop)\n",
        id.window.0,
        id.window.1,
        id.cycle * 1e3,
        id.sensor_period * 1e3,
        pm(&id.stiffness, 1.0, k_unit),
        pm(&id.sensor_delay, 1e3, "ms"),
        pm(&id.sensor_bandwidth, 1.0, "/s"),
        pm(&id.servo_omega, 1.0, "/s"),
        pm(&id.servo_zeta, 1.0, ""),
        id.residual,
        id.servo_residual * 1e3,
    )
}

/// `fprog identify`.
pub fn identify(file: &Path, axis: Option<&str>, json: bool, plot: Option<&Path>) -> Exit {
    let id = match identify_trace(file, axis) {
        Ok(id) => id,
        Err(exit) => return exit,
    };
    if let Some(out) = plot {
        let t = match read_trace(file) {
            Ok(t) => t,
            Err(exit) => return exit,
        };
        if let Err(e) = plot_identification(&t, &id, out, &file.display().to_string()) {
            say!("error: {e}");
            return Exit::Io;
        }
        say!("wrote {}", out.display());
    }
    if json {
        print_out(&format!("{}\n", id.to_json()))
    } else {
        print_out(&report(&id))
    }
}

/// Draws the measured force beside the sensor model's, and p_act beside
/// the position loop model's.
fn plot_identification(
    t: &trace::Trace,
    id: &Identification,
    out: &Path,
    title: &str,
) -> Result<(), trace::TraceError> {
    use trace::plot::{Curve, Panel};
    let s = ident::series(t, id.axis);
    let fit = ident::fit_sensor(&s, id.window);
    let force = ident::sensor_model(&s, &fit, id.window);
    let servo = ident::servo_model(&s, id);
    let name = AXIS_NAMES[id.axis];
    let scale = if id.axis < 3 { 1e3 } else { 1e3 };
    let unit = if id.axis < 3 { "mm" } else { "mrad" };
    let panels = [
        Panel {
            caption: format!(
                "{name}: sensor samples and model (k_s {:.0}, dead time {:.1} ms, a_s {:.0}/s)",
                id.stiffness.value,
                id.sensor_delay.value * 1e3,
                id.sensor_bandwidth.value
            ),
            y_label: if id.axis < 3 {
                "force (N)"
            } else {
                "torque (Nm)"
            }
            .into(),
            curves: vec![
                Curve::new("measured", 0, force.iter().map(|p| (p.0, p.1)).collect()),
                Curve::new("model", 1, force.iter().map(|p| (p.0, p.2)).collect()),
            ],
        },
        Panel {
            caption: format!(
                "{name}: p_act and position loop model (omega_r {:.1}/s, zeta_r {:.2})",
                id.servo_omega.value, id.servo_zeta.value
            ),
            y_label: format!("{name} ({unit})"),
            curves: vec![
                Curve::new(
                    "measured p_act",
                    0,
                    servo.iter().map(|p| (p.0, p.1 * scale)).collect(),
                ),
                Curve::new(
                    "model",
                    1,
                    servo.iter().map(|p| (p.0, p.2 * scale)).collect(),
                ),
                Curve::new(
                    "p_des",
                    2,
                    s.t.iter()
                        .zip(&s.p_des)
                        .filter(|(t, _)| **t >= servo[0].0 && **t <= servo[servo.len() - 1].0)
                        .map(|(t, p)| (*t, p * scale))
                        .collect(),
                ),
            ],
        },
    ];
    trace::plot::plot_panels(out, &format!("{title}: identification"), &panels)
}

/// Options of `fprog tune`.
pub struct TuneArgs<'a> {
    /// The trace of a test movement.
    pub trace: Option<&'a Path>,
    /// An identification in JSON.
    pub from: Option<&'a Path>,
    /// The axis.
    pub axis: Option<&'a str>,
    /// K.
    pub margin_stiffness: f64,
    /// S.
    pub margin_servo: f64,
    /// JSON output.
    pub json: bool,
    /// Impedance with this k_r'.
    pub impedance: Option<f64>,
    /// The step (N).
    pub step: f64,
}

fn load_identification(args: &TuneArgs) -> Result<Identification, Exit> {
    match (args.from, args.trace) {
        (Some(path), None) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                say!("error: cannot read {}: {e}", path.display());
                Exit::Io
            })?;
            let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                say!("error: {} is not JSON: {e}", path.display());
                Exit::Usage
            })?;
            let id = Identification::from_json(&value).map_err(|e| {
                say!("error: {}: {e}", path.display());
                Exit::Usage
            })?;
            if let Some(a) = args.axis {
                let axis = parse_axis(a).map_err(|e| {
                    say!("error: --axis: {e}");
                    Exit::Usage
                })?;
                if axis != id.axis {
                    say!(
                        "error: {} identifies axis {}, not {a}",
                        path.display(),
                        AXIS_NAMES[id.axis]
                    );
                    return Err(Exit::Usage);
                }
            }
            Ok(id)
        }
        (None, Some(trace)) => identify_trace(trace, args.axis),
        _ => {
            say!("error: give either --from IDENT.json or a trace TRACE.mcap");
            Err(Exit::Usage)
        }
    }
}

/// `fprog tune`.
pub fn tune(args: &TuneArgs) -> Exit {
    let id = match load_identification(args) {
        Ok(id) => id,
        Err(exit) => return exit,
    };
    if id.axis >= 3 {
        say!(
            "error: tuning is for translational axes (x, y, z); the identification is of {}",
            AXIS_NAMES[id.axis]
        );
        return Exit::Usage;
    }
    let goal = match args.impedance {
        None => Goal::Force,
        Some(k) if k.is_finite() && k > 0.0 => Goal::Impedance { k_rel: k },
        Some(k) => {
            say!("error: --impedance takes a positive k_rel, not {k}");
            return Exit::Usage;
        }
    };
    let plant = Plant::from_identification(&id);
    for note in plant.rounding_notes(&id) {
        say!("{note}");
    }
    let request = Request {
        plant,
        goal,
        step: args.step,
        margin_stiffness: args.margin_stiffness,
        margin_servo: args.margin_servo,
        max_overshoot: 0.02,
    };
    let started = Instant::now();
    let tuning = match tune::tune(&request) {
        Ok(t) => t,
        // figures of the request or of the identification it was given
        Err(e @ (tune::TuneError::Request(_) | tune::TuneError::Plant(_))) => {
            say!("error: {e}");
            return Exit::Usage;
        }
        Err(e) => {
            say!("error: {e}");
            return Exit::Runtime;
        }
    };
    let elapsed = started.elapsed().as_secs_f64();
    if args.json {
        return print_out(&format!("{}\n", tuning_json(&tuning)));
    }
    print_out(&tuning_report(
        &request,
        &tuning,
        AXIS_NAMES[id.axis],
        elapsed,
    ))
}

/// The JSON object of `fprog tune --json`.
pub fn tuning_json(t: &tune::Tuning) -> serde_json::Value {
    let margins: Vec<serde_json::Value> = t
        .margins
        .iter()
        .map(|(case, r)| {
            serde_json::json!({
                "stiffness_factor": case.stiffness_factor,
                "servo_factor": case.servo_factor,
                "overshoot": r.overshoot,
                "rise_time": r.rise_time,
            })
        })
        .collect();
    serde_json::json!({
        "c": t.c,
        "a_max": t.a_max,
        "rise_time": t.nominal.rise_time,
        "overshoot": t.nominal.overshoot,
        "margins": margins,
    })
}

fn tuning_report(request: &Request, t: &tune::Tuning, axis: &str, elapsed: f64) -> String {
    let row = |what: String, r: &tune::Response| {
        let rise = r.rise_time.map_or("never reaches 90 %".into(), |s| {
            format!("{:.1} ms", s * 1e3)
        });
        format!(
            "  {what:<34} rise {rise:>10}   overshoot {:.2} %\n",
            r.overshoot * 100.0
        )
    };
    let mut s = format!(
        "{}\n\n  {axis} axis, step {} N; predicted 10-90 % rise and overshoot:\n",
        tune::line(&request.plant, request.goal, request.step, t),
        request.step
    );
    s += &row("nominal".into(), &t.nominal);
    for (case, r) in &t.margins {
        let what = match (case.stiffness_factor != 1.0, case.servo_factor != 1.0) {
            (true, false) => format!("contact {}x as stiff", case.stiffness_factor),
            (false, true) => format!("servo {}x as fast", case.servo_factor),
            _ => format!(
                "contact {}x as stiff, servo {}x as fast",
                case.stiffness_factor, case.servo_factor
            ),
        };
        s += &row(what, r);
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    s += &format!(
        "  ({} simulations in {:.2} s on {cores} core{})\n",
        t.simulated,
        elapsed,
        if cores == 1 { "" } else { "s" }
    );
    s
}

/// `fprog trace diff`.
pub fn diff(a: &Path, b: &Path, exact: bool, abs: f64, rel: f64) -> Exit {
    if !(abs >= 0.0 && rel >= 0.0) {
        say!("error: --abs and --rel take tolerances of at least 0");
        return Exit::Usage;
    }
    let (ta, tb) = match (read_trace(a), read_trace(b)) {
        (Ok(ta), Ok(tb)) => (ta, tb),
        (Err(e), _) | (_, Err(e)) => return e,
    };
    let tolerance = match exact {
        true => None,
        false => Some(trace::golden::Tolerance { abs, rel }),
    };
    let d = trace::diff::diff(&ta, &tb, tolerance);
    let exit = print_out(&d.to_string());
    match (exit, d.is_same()) {
        (Exit::Ok, false) => Exit::Rejected,
        (exit, _) => exit,
    }
}
