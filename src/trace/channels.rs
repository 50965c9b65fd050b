//! The channels of the trace contract: topics, JSON schemas, the per-message
//! JSON encoding (written on the writer thread into a reused buffer) and
//! decoding, and the flat signal tables that CSV export, golden comparison and
//! plots share.
//!
//! Invariants: floats are written with `ryu` (shortest text that reads back to
//! the same `f64`) and read back with serde_json's `float_roundtrip`, so a
//! trace reads back bit-for-bit; no NaN or infinity is ever written
//! ([`check_axes`] and friends refuse them before a record is queued).

use serde::Deserialize;

use super::record::{AxesRecord, JointsRecord, WrenchRecord};
use super::TraceError;
use crate::control::ModeKind;

/// Topic of the per-cycle task-frame axes.
pub const AXES: &str = "/fprog/axes";
/// Topic of the per-cycle joint angles.
pub const JOINTS: &str = "/fprog/joints";
/// Topic of the force sensor samples.
pub const WRENCH: &str = "/fprog/wrench";
/// Topic of the program events.
pub const EVENTS: &str = "/fprog/events";
/// All topics, in the order of their channel ids (1..=4).
pub const ALL: [&str; 4] = [AXES, JOINTS, WRENCH, EVENTS];

/// The 6-array fields of an axes message, in message order.
pub const AXES_ARRAYS: [&str; 6] = ["f_des", "f_act", "p_pln", "p_cor", "p_des", "p_act"];

/// Names of the 36 float signals of an axes record, `field.axis`.
pub const AXES_SIGNALS: [&str; 36] = [
    "f_des.x", "f_des.y", "f_des.z", "f_des.rx", "f_des.ry", "f_des.rz", //
    "f_act.x", "f_act.y", "f_act.z", "f_act.rx", "f_act.ry", "f_act.rz", //
    "p_pln.x", "p_pln.y", "p_pln.z", "p_pln.rx", "p_pln.ry", "p_pln.rz", //
    "p_cor.x", "p_cor.y", "p_cor.z", "p_cor.rx", "p_cor.ry", "p_cor.rz", //
    "p_des.x", "p_des.y", "p_des.z", "p_des.rx", "p_des.ry", "p_des.rz", //
    "p_act.x", "p_act.y", "p_act.z", "p_act.rx", "p_act.ry", "p_act.rz", //
];

/// Names of the six mode signals of an axes record.
pub const MODE_SIGNALS: [&str; 6] = [
    "mode.x", "mode.y", "mode.z", "mode.rx", "mode.ry", "mode.rz",
];

/// Names of the 12 float signals of a joints record (joints numbered 1..6).
pub const JOINTS_SIGNALS: [&str; 12] = [
    "q_des.1", "q_des.2", "q_des.3", "q_des.4", "q_des.5", "q_des.6", //
    "q_act.1", "q_act.2", "q_act.3", "q_act.4", "q_act.5", "q_act.6", //
];

/// Names of the 6 float signals of a wrench record.
pub const WRENCH_SIGNALS: [&str; 6] = [
    "force.x", "force.y", "force.z", "torque.x", "torque.y", "torque.z",
];

/// The 36 float signals of an axes record, in [`AXES_SIGNALS`] order.
pub fn axes_values(r: &AxesRecord) -> [f64; 36] {
    let mut v = [0.0; 36];
    for (i, array) in [r.f_des, r.f_act, r.p_pln, r.p_cor, r.p_des, r.p_act]
        .iter()
        .enumerate()
    {
        v[i * 6..i * 6 + 6].copy_from_slice(array);
    }
    v
}

/// The 12 float signals of a joints record, in [`JOINTS_SIGNALS`] order.
pub fn joints_values(r: &JointsRecord) -> [f64; 12] {
    let mut v = [0.0; 12];
    v[..6].copy_from_slice(&r.q_des);
    v[6..].copy_from_slice(&r.q_act);
    v
}

/// The 6 float signals of a wrench record, in [`WRENCH_SIGNALS`] order.
pub fn wrench_values(r: &WrenchRecord) -> [f64; 6] {
    let mut v = [0.0; 6];
    v[..3].copy_from_slice(&r.force);
    v[3..].copy_from_slice(&r.torque);
    v
}

fn not_finite(channel: &'static str, field: &'static str, t: f64) -> TraceError {
    TraceError::NotFinite { channel, field, t }
}

fn check_values(
    channel: &'static str,
    t: f64,
    values: &[f64],
    names: &[&'static str],
) -> Result<(), TraceError> {
    if !t.is_finite() {
        return Err(not_finite(channel, "t", t));
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(not_finite(channel, names[i], t)),
    }
}

/// Refuses an axes record holding a NaN or an infinity.
pub fn check_axes(r: &AxesRecord) -> Result<(), TraceError> {
    check_values(AXES, r.t, &axes_values(r), &AXES_SIGNALS)
}

/// Refuses a joints record holding a NaN or an infinity.
pub fn check_joints(r: &JointsRecord) -> Result<(), TraceError> {
    check_values(JOINTS, r.t, &joints_values(r), &JOINTS_SIGNALS)
}

/// Refuses a wrench record holding a NaN or an infinity.
pub fn check_wrench(r: &WrenchRecord) -> Result<(), TraceError> {
    check_values(WRENCH, r.t, &wrench_values(r), &WRENCH_SIGNALS)
}

fn array_schema(description: &str, len: usize, item: &str) -> String {
    format!(
        r#"{{"type":"array","description":"{description}","items":{item},"minItems":{len},"maxItems":{len}}}"#
    )
}

const NUMBER: &str = r#"{"type":"number"}"#;

fn object_schema(title: &str, properties: &[(&str, String)]) -> String {
    let props: Vec<String> = properties
        .iter()
        .map(|(name, schema)| format!(r#""{name}":{schema}"#))
        .collect();
    let required: Vec<String> = properties
        .iter()
        .map(|(n, _)| format!(r#""{n}""#))
        .collect();
    format!(
        r#"{{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"{title}","type":"object","properties":{{{}}},"required":[{}]}}"#,
        props.join(","),
        required.join(",")
    )
}

/// The `jsonschema` schema (name, text) of each topic in [`ALL`].
pub fn schemas() -> [(&'static str, String); 4] {
    let t = (
        "t",
        r#"{"type":"number","description":"seconds since the start of the run"}"#.to_owned(),
    );
    let modes: Vec<String> = ModeKind::ALL
        .iter()
        .map(|m| format!(r#""{}""#, m.name()))
        .collect();
    let mode_item = format!(r#"{{"type":"string","enum":[{}]}}"#, modes.join(","));
    let mut axes = vec![
        t.clone(),
        (
            "mode",
            array_schema("controller of x y z rx ry rz", 6, &mode_item),
        ),
    ];
    let axes_doc = [
        "force set point (N, Nm; distance set point m)",
        "measured force (N, Nm; measured distance m)",
        "planned position p_pln (m, rad)",
        "correction p_cor (m, rad)",
        "position set point p_des (m, rad)",
        "actual position p_act (m, rad)",
    ];
    for (name, doc) in AXES_ARRAYS.iter().zip(axes_doc) {
        axes.push((name, array_schema(doc, 6, NUMBER)));
    }
    let joints = [
        t.clone(),
        ("q_des", array_schema("joint set points (rad)", 6, NUMBER)),
        (
            "q_act",
            array_schema("actual joint angles (rad)", 6, NUMBER),
        ),
    ];
    let wrench = [
        t.clone(),
        (
            "force",
            array_schema("force in the sensor frame (N)", 3, NUMBER),
        ),
        (
            "torque",
            array_schema("torque in the sensor frame (Nm)", 3, NUMBER),
        ),
    ];
    let events = [
        t,
        (
            "line",
            r#"{"type":"integer","minimum":0,"description":"1-based source line"}"#.to_owned(),
        ),
        ("text", r#"{"type":"string"}"#.to_owned()),
    ];
    [
        ("fprog.Axes", object_schema("fprog.Axes", &axes)),
        ("fprog.Joints", object_schema("fprog.Joints", &joints)),
        ("fprog.Wrench", object_schema("fprog.Wrench", &wrench)),
        ("fprog.Event", object_schema("fprog.Event", &events)),
    ]
}

/// Appends JSON text to a reused buffer; floats must be finite (checked at push).
struct Json<'a> {
    out: &'a mut Vec<u8>,
    floats: ryu::Buffer,
}

impl Json<'_> {
    fn raw(&mut self, s: &str) {
        self.out.extend_from_slice(s.as_bytes());
    }

    fn float(&mut self, v: f64) {
        // Finite by the push-side check; `null` keeps the JSON valid regardless.
        if v.is_finite() {
            let text = self.floats.format_finite(v);
            self.out.extend_from_slice(text.as_bytes());
        } else {
            self.raw("null");
        }
    }

    fn floats(&mut self, key: &str, values: &[f64]) {
        self.raw(",\"");
        self.raw(key);
        self.raw("\":[");
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                self.raw(",");
            }
            self.float(*v);
        }
        self.raw("]");
    }

    fn time(&mut self, t: f64) {
        self.raw("{\"t\":");
        self.float(t);
    }
}

/// Writes the JSON message of an axes record into `out` (cleared first).
pub fn encode_axes(r: &AxesRecord, out: &mut Vec<u8>) {
    out.clear();
    let mut j = Json {
        out,
        floats: ryu::Buffer::new(),
    };
    j.time(r.t);
    j.raw(",\"mode\":[");
    for (i, m) in r.mode.iter().enumerate() {
        j.raw(if i > 0 { ",\"" } else { "\"" });
        j.raw(m.name());
        j.raw("\"");
    }
    j.raw("]");
    for (name, values) in AXES_ARRAYS
        .iter()
        .zip([&r.f_des, &r.f_act, &r.p_pln, &r.p_cor, &r.p_des, &r.p_act])
    {
        j.floats(name, values);
    }
    j.raw("}");
}

/// Writes the JSON message of a joints record into `out` (cleared first).
pub fn encode_joints(r: &JointsRecord, out: &mut Vec<u8>) {
    out.clear();
    let mut j = Json {
        out,
        floats: ryu::Buffer::new(),
    };
    j.time(r.t);
    j.floats("q_des", &r.q_des);
    j.floats("q_act", &r.q_act);
    j.raw("}");
}

/// Writes the JSON message of a wrench record into `out` (cleared first).
pub fn encode_wrench(r: &WrenchRecord, out: &mut Vec<u8>) {
    out.clear();
    let mut j = Json {
        out,
        floats: ryu::Buffer::new(),
    };
    j.time(r.t);
    j.floats("force", &r.force);
    j.floats("torque", &r.torque);
    j.raw("}");
}

/// Writes the JSON message of an event into `out` (cleared first).
pub fn encode_event(t: f64, line: u32, text: &str, out: &mut Vec<u8>) {
    out.clear();
    let mut j = Json {
        out,
        floats: ryu::Buffer::new(),
    };
    j.time(t);
    j.raw(",\"line\":");
    j.raw(&line.to_string());
    j.raw(",\"text\":");
    // serde_json escapes the string; writing a &str into a Vec cannot fail.
    let _ = serde_json::to_writer(&mut *j.out, text);
    j.raw("}");
}

#[derive(Deserialize)]
struct AxesJson {
    t: f64,
    mode: [String; 6],
    f_des: [f64; 6],
    f_act: [f64; 6],
    p_pln: [f64; 6],
    p_cor: [f64; 6],
    p_des: [f64; 6],
    p_act: [f64; 6],
}

#[derive(Deserialize)]
struct JointsJson {
    t: f64,
    q_des: [f64; 6],
    q_act: [f64; 6],
}

#[derive(Deserialize)]
struct WrenchJson {
    t: f64,
    force: [f64; 3],
    torque: [f64; 3],
}

#[derive(Deserialize)]
struct EventJson {
    t: f64,
    line: u32,
    text: String,
}

/// Reads an axes message.
pub fn decode_axes(data: &[u8]) -> Result<AxesRecord, String> {
    let j: AxesJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    let mut mode = [ModeKind::Position; 6];
    for (m, name) in mode.iter_mut().zip(&j.mode) {
        *m = ModeKind::from_name(name).ok_or_else(|| format!("unknown mode `{name}`"))?;
    }
    Ok(AxesRecord {
        t: j.t,
        mode,
        f_des: j.f_des,
        f_act: j.f_act,
        p_pln: j.p_pln,
        p_cor: j.p_cor,
        p_des: j.p_des,
        p_act: j.p_act,
    })
}

/// Reads a joints message.
pub fn decode_joints(data: &[u8]) -> Result<JointsRecord, String> {
    let j: JointsJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(JointsRecord {
        t: j.t,
        q_des: j.q_des,
        q_act: j.q_act,
    })
}

/// Reads a wrench message.
pub fn decode_wrench(data: &[u8]) -> Result<WrenchRecord, String> {
    let j: WrenchJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(WrenchRecord {
        t: j.t,
        force: j.force,
        torque: j.torque,
    })
}

/// Reads an event message.
pub fn decode_event(data: &[u8]) -> Result<super::EventRecord, String> {
    let j: EventJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(super::EventRecord {
        t: j.t,
        line: j.line,
        text: j.text,
    })
}
