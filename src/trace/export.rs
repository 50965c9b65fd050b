//! Text views of a trace for `fprog trace FILE.mcap [--csv CHANNEL]`: a
//! human summary and CSV export of one channel.
//!
//! CSV has a header row naming each column with its unit in brackets; 6-arrays
//! are expanded as `f_des.x [N]` ... `p_act.rz [rad]` (joints `q_des.1 [rad]`
//! ... `q_act.6 [rad]`), modes are their names, floats are written
//! so that they read back exactly, events' text is quoted as RFC 4180 wants.

use std::fmt::Write as _;
use std::io::Write;

use super::channels::{self, AXES, EVENTS, JOINTS, LINK, WRENCH};
use super::meta::{FINAL, PARAMETERS, PROGRAM, RUN};
use super::reader::Trace;
use super::TraceError;
use crate::control::ModeKind;

/// A multi-line human summary: program, parameters, seed, channels with
/// message counts and time spans, events, final state, truncation.
pub fn summary(trace: &Trace) -> String {
    let mut s = String::new();
    summary_run(&mut s, trace);
    summary_channels(&mut s, trace);
    summary_events(&mut s, trace);
    summary_final(&mut s, trace);
    if let Some(why) = &trace.truncated {
        let _ = writeln!(s, "TRUNCATED:  {why}");
    }
    s
}

/// The summary's program, run, parameters and duration.
fn summary_run(s: &mut String, trace: &Trace) {
    let meta = |name: &str, key: &str| trace.meta(name, key).unwrap_or("?").to_owned();
    let _ = writeln!(s, "program:    {}", meta(PROGRAM, "path"));
    let _ = writeln!(
        s,
        "run:        seed {}, fprog {}",
        meta(RUN, "seed"),
        meta(RUN, "fprog_version")
    );
    match trace.metadata.get(PARAMETERS) {
        Some(p) if !p.is_empty() => {
            let list: Vec<String> = p.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            let _ = writeln!(s, "parameters: {}", list.join(", "));
        }
        _ => {
            let _ = writeln!(s, "parameters: none");
        }
    }
    if let Some((first, last)) = trace.time_span() {
        let _ = writeln!(
            s,
            "duration:   {:.3} s ({first:.3} s to {last:.3} s)",
            last - first
        );
    }
}

/// The summary's channels: messages and time span of each.
fn summary_channels(s: &mut String, trace: &Trace) {
    let _ = writeln!(s, "channels:");
    let spans = [
        (
            AXES,
            trace.axes.len(),
            trace.axes.first().map(|r| r.t),
            trace.axes.last().map(|r| r.t),
        ),
        (
            JOINTS,
            trace.joints.len(),
            trace.joints.first().map(|r| r.t),
            trace.joints.last().map(|r| r.t),
        ),
        (
            WRENCH,
            trace.wrench.len(),
            trace.wrench.first().map(|r| r.t),
            trace.wrench.last().map(|r| r.t),
        ),
        (
            EVENTS,
            trace.events.len(),
            trace.events.first().map(|r| r.t),
            trace.events.last().map(|r| r.t),
        ),
    ];
    let link = (
        LINK,
        trace.link.len(),
        trace.link.first().map(|r| r.t),
        trace.link.last().map(|r| r.t),
    );
    let link = (!trace.link.is_empty()).then_some(link);
    for (name, count, first, last) in spans.into_iter().chain(link) {
        let span = match (first, last) {
            (Some(a), Some(b)) => format!("  {a:.3} s .. {b:.3} s"),
            _ => String::new(),
        };
        let _ = writeln!(s, "  {name:<14} {count:>8} messages{span}");
    }
}

/// The summary's active axes and its first events.
fn summary_events(s: &mut String, trace: &Trace) {
    let active: Vec<&str> = super::plot::active_axes(&trace.axes)
        .into_iter()
        .map(|i| super::AXIS_NAMES[i])
        .collect();
    if !active.is_empty() {
        let _ = writeln!(s, "active axes: {}", active.join(" "));
    }
    if !trace.events.is_empty() {
        let _ = writeln!(s, "events:");
        for e in trace.events.iter().take(20) {
            let _ = writeln!(s, "  {:>9.3} s  line {:>4}  {}", e.t, e.line, e.text);
        }
        if trace.events.len() > 20 {
            let _ = writeln!(s, "  ... {} more", trace.events.len() - 20);
        }
    }
}

/// The summary's final state, as the run recorded it.
fn summary_final(s: &mut String, trace: &Trace) {
    match trace.metadata.get(FINAL) {
        Some(f) => {
            let get = |k: &str| f.get(k).map(String::as_str).unwrap_or("?");
            let _ = write!(s, "final:      {}", get("outcome"));
            if let Some(t) = f.get("t") {
                let _ = write!(s, " at t = {t} s, p_act = {} (m, rad)", get("p_act"));
            }
            match f.get("message") {
                Some(m) if !m.is_empty() => {
                    let _ = writeln!(s, "\n            {m}");
                }
                _ => s.push('\n'),
            }
        }
        None => {
            let _ = writeln!(s, "final:      none recorded (the run did not finish)");
        }
    }
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_owned()
    }
}

fn float_row(out: &mut String, t: f64, values: &[f64]) {
    let mut floats = ryu::Buffer::new();
    out.clear();
    out.push_str(floats.format(t));
    for v in values {
        out.push(',');
        out.push_str(floats.format(*v));
    }
    out.push('\n');
}

/// The header name of a float signal with its unit: `p_act.rz [rad]`.
/// `distance[i]` / `velocity[i]`: axis i was ever distance / velocity
/// controlled, when its f_des and f_act hold metres (distance) or its f_des
/// the velocity set point (m/s, rad/s).
fn with_unit(signal: &str, distance: &[bool; 6], velocity: &[bool; 6]) -> String {
    let (field, part) = signal.split_once('.').unwrap_or((signal, ""));
    let axis = super::AXIS_NAMES.iter().position(|a| *a == part);
    let rotational = axis.is_some_and(|i| i >= 3);
    let ever = |modes: &[bool; 6]| axis.is_some_and(|i| modes[i]);
    let unit = match field {
        "f_des" | "f_act" => {
            let mut unit = vec![if rotational { "Nm" } else { "N" }];
            if ever(distance) {
                unit.push("m in distance mode");
            }
            if field == "f_des" && ever(velocity) {
                unit.push(match rotational {
                    true => "rad/s in velocity mode",
                    false => "m/s in velocity mode",
                });
            }
            unit.join(" | ")
        }
        "p_pln" | "p_cor" | "p_des" | "p_act" if rotational => "rad".to_owned(),
        "p_pln" | "p_cor" | "p_des" | "p_act" => "m".to_owned(),
        "q_des" | "q_act" => "rad".to_owned(),
        "force" => "N".to_owned(),
        "torque" => "Nm".to_owned(),
        _ => return signal.to_owned(),
    };
    format!("{signal} [{unit}]")
}

/// Writes one channel (`/fprog/axes`, `axes`, ...) of `trace` as CSV, with a
/// header naming each column and its unit (`t [s]`, `p_act.z [m]`, ...).
pub fn write_csv(trace: &Trace, channel: &str, out: &mut dyn Write) -> Result<(), TraceError> {
    let asked = channel;
    let channel = channel.trim_start_matches("/fprog/");
    let put = |out: &mut dyn Write, line: &str| {
        out.write_all(line.as_bytes()).map_err(TraceError::Output)
    };
    let mut line = String::new();
    match channel {
        "axes" => {
            let ever = |mode: ModeKind| -> [bool; 6] {
                std::array::from_fn(|i| trace.axes.iter().any(|r| r.mode[i] == mode))
            };
            let (distance, velocity) = (ever(ModeKind::Distance), ever(ModeKind::Velocity));
            let header: Vec<String> = channels::MODE_SIGNALS
                .iter()
                .map(|m| m.to_string())
                .chain(
                    channels::AXES_SIGNALS
                        .iter()
                        .map(|s| with_unit(s, &distance, &velocity)),
                )
                .collect();
            put(out, &format!("t [s],{}\n", header.join(",")))?;
            for r in &trace.axes {
                float_row(&mut line, r.t, &channels::axes_values(r));
                let modes: Vec<&str> = r.mode.iter().map(|m| m.name()).collect();
                let (t, rest) = line.split_once(',').unwrap_or((line.as_str(), ""));
                put(out, &format!("{t},{},{rest}", modes.join(",")))?;
            }
        }
        "joints" => {
            let header: Vec<String> = channels::JOINTS_SIGNALS
                .iter()
                .map(|s| with_unit(s, &[false; 6], &[false; 6]))
                .collect();
            put(out, &format!("t [s],{}\n", header.join(",")))?;
            for r in &trace.joints {
                float_row(&mut line, r.t, &channels::joints_values(r));
                put(out, &line)?;
            }
        }
        "wrench" => {
            let header: Vec<String> = channels::WRENCH_SIGNALS
                .iter()
                .map(|s| with_unit(s, &[false; 6], &[false; 6]))
                .collect();
            put(out, &format!("t [s],{}\n", header.join(",")))?;
            for r in &trace.wrench {
                float_row(&mut line, r.t, &channels::wrench_values(r));
                put(out, &line)?;
            }
        }
        "link" => {
            put(
                out,
                "t [s],round_trip [s],compute [s],interval [s],late,missed,crc_errors,duplicates\n",
            )?;
            for r in &trace.link {
                float_row(&mut line, r.t, &channels::link_values(r));
                put(out, &line)?;
            }
        }
        "events" => {
            put(out, "t [s],line,text\n")?;
            for e in &trace.events {
                let t = ryu::Buffer::new().format(e.t).to_owned();
                put(out, &format!("{t},{},{}\n", e.line, csv_field(&e.text)))?;
            }
        }
        _ => return Err(TraceError::UnknownChannel(asked.to_owned())),
    }
    out.flush().map_err(TraceError::Output)
}
