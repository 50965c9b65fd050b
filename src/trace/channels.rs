//! The channels of the trace contract: topics, `ros2msg` schemas, the
//! per-message CDR encoding (written on the writer thread into a reused
//! buffer) and decoding, and the flat signal tables that CSV export, golden
//! comparison and plots share.
//!
//! Invariants: floats are stored as their IEEE bits, so a trace reads back
//! bit-for-bit; no NaN or infinity is ever written ([`check_axes`] and
//! friends refuse them before a record is queued). Traces written in JSON by
//! earlier versions are still read (serde_json with `float_roundtrip`).

use serde::Deserialize;

use super::cdr;
use super::record::{AxesRecord, JointsRecord, LinkRecord, WrenchRecord};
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
/// Topic of the serial link's per-cycle statistics (only in the traces of
/// runs on a serial target).
pub const LINK: &str = "/fprog/link";
/// All topics every trace has, in the order of their channel ids (1..=4);
/// [`LINK`] follows in the traces of a serial target.
pub const ALL: [&str; 4] = [AXES, JOINTS, WRENCH, EVENTS];

/// Names of the signals of a link record.
pub const LINK_SIGNALS: [&str; 7] = [
    "round_trip",
    "compute",
    "interval",
    "late",
    "missed",
    "crc_errors",
    "duplicates",
];

/// The signals of a link record, in [`LINK_SIGNALS`] order.
pub fn link_values(r: &LinkRecord) -> [f64; 7] {
    [
        r.round_trip,
        r.compute,
        r.interval,
        f64::from(r.late),
        f64::from(r.missed),
        f64::from(r.crc_errors),
        f64::from(r.duplicates),
    ]
}

/// Refuses a link record holding a NaN or an infinity.
pub fn check_link(r: &LinkRecord) -> Result<(), TraceError> {
    check_values(LINK, r.t, &link_values(r), &LINK_SIGNALS)
}

/// The `ros2msg` schema (name, text) of [`LINK`].
pub fn link_schema() -> (&'static str, String) {
    (
        "fprog/msg/Link",
        "# One control cycle of the serial link (docs/link.md).\n\
         float64 t  # seconds since the start of the run\n\
         float64 round_trip  # robot's state sent to its answer received (s)\n\
         float64 compute  # host: state received to answer sent (s)\n\
         float64 interval  # between this state's arrival and the last one's (s)\n\
         uint32 late  # cycles without a usable state frame, so far\n\
         uint32 missed  # state frames lost, so far\n\
         uint32 crc_errors  # frames that failed their CRC or check, so far\n\
         uint32 duplicates  # frames received twice or out of order, so far\n"
            .to_string(),
    )
}

/// Writes the CDR message of a link record into `out` (cleared first).
pub fn encode_link(r: &LinkRecord, out: &mut Vec<u8>) {
    out.clear();
    append_link(r, out);
}

/// Appends the CDR message of a link record to `out`.
pub fn append_link(r: &LinkRecord, out: &mut Vec<u8>) {
    let mut w = cdr::Writer::append(out);
    w.f64s(&[r.t, r.round_trip, r.compute, r.interval]);
    for v in [r.late, r.missed, r.crc_errors, r.duplicates] {
        w.u32(v);
    }
}

/// Reads a link message (CDR only: no JSON trace ever had one).
pub fn decode_link(data: &[u8]) -> Result<LinkRecord, String> {
    let mut r = cdr::Reader::new(data)?;
    let [t, round_trip, compute, interval] = r.f64s()?;
    Ok(LinkRecord {
        t,
        round_trip,
        compute,
        interval,
        late: r.u32()?,
        missed: r.u32()?,
        crc_errors: r.u32()?,
        duplicates: r.u32()?,
    })
}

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

/// The bits of `t * 0` and of every `v * 0` ORed together, but the sign:
/// 0 only if `t` and every value are finite, without a branch per value
/// (the control thread's fast path before [`check_values`] names the
/// field). `v * 0` is ±0 for a finite `v` and a NaN for a NaN or an
/// infinity. The arrays are read where they are, not copied into one first.
#[inline]
fn non_finite_bits<const N: usize, const K: usize>(t: f64, arrays: [&[f64; N]; K]) -> u64 {
    const SIGN: u64 = 1 << 63;
    let bits = arrays.iter().fold((t * 0.0).to_bits(), |bits, values| {
        values
            .iter()
            .fold(bits, |bits, v| bits | (v * 0.0).to_bits())
    });
    bits & !SIGN
}

/// Whether `t` and every value are finite (see [`non_finite_bits`]).
fn all_finite<const N: usize, const K: usize>(t: f64, arrays: [&[f64; N]; K]) -> bool {
    non_finite_bits(t, arrays) == 0
}

/// Whether one cycle's records hold only finite values, for the control
/// thread, which calls [`check_axes`], [`check_joints`] and
/// [`check_wrench`] (for the error naming the record and the field) only
/// when this is false. By a sum of every value, in two lanes: a NaN or an
/// infinity makes every sum it enters a NaN or an infinity, so a finite
/// sum means finite values; a sum of finite values that overflows says
/// false, and the exact checks then pass. One addition a value, where
/// [`non_finite_bits`] takes a product and an OR.
#[inline]
pub fn cycle_finite(
    axes: &AxesRecord,
    joints: &JointsRecord,
    wrench: Option<&WrenchRecord>,
) -> bool {
    let mut lanes = [axes.t + joints.t, 0.0];
    let mut add = |values: &[f64]| {
        for pair in values.chunks_exact(2) {
            lanes[0] += pair[0];
            lanes[1] += pair[1];
        }
    };
    for values in [
        &axes.f_des,
        &axes.f_act,
        &axes.p_pln,
        &axes.p_cor,
        &axes.p_des,
        &axes.p_act,
        &joints.q_des,
        &joints.q_act,
    ] {
        add(values);
    }
    if let Some(w) = wrench {
        add(&[w.t, 0.0]);
        add(&w.force[..2]);
        add(&[w.force[2], w.torque[0]]);
        add(&w.torque[1..]);
    }
    (lanes[0] + lanes[1]).is_finite()
}

/// Refuses an axes record holding a NaN or an infinity.
pub fn check_axes(r: &AxesRecord) -> Result<(), TraceError> {
    let arrays = [&r.f_des, &r.f_act, &r.p_pln, &r.p_cor, &r.p_des, &r.p_act];
    if all_finite(r.t, arrays) {
        return Ok(());
    }
    check_values(AXES, r.t, &axes_values(r), &AXES_SIGNALS)
}

/// Refuses a joints record holding a NaN or an infinity.
pub fn check_joints(r: &JointsRecord) -> Result<(), TraceError> {
    if all_finite(r.t, [&r.q_des, &r.q_act]) {
        return Ok(());
    }
    check_values(JOINTS, r.t, &joints_values(r), &JOINTS_SIGNALS)
}

/// Refuses a wrench record holding a NaN or an infinity.
pub fn check_wrench(r: &WrenchRecord) -> Result<(), TraceError> {
    if all_finite(r.t, [&r.force, &r.torque]) {
        return Ok(());
    }
    check_values(WRENCH, r.t, &wrench_values(r), &WRENCH_SIGNALS)
}

/// The message encoding traces are written in (ROS 2 CDR, see [`super::cdr`]).
pub const MESSAGE_ENCODING: &str = "cdr";
/// The encoding of the schemas of [`schemas`].
pub const SCHEMA_ENCODING: &str = "ros2msg";

/// A message encoding the reader understands: `cdr` (what fprog writes) and
/// `json` (what fprog wrote before, so older traces stay readable).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Encoding {
    /// ROS 2 CDR with the `ros2msg` schemas of [`schemas`].
    Cdr,
    /// JSON with `jsonschema` schemas.
    Json,
}

impl Encoding {
    /// The encoding named by a channel's `message_encoding`, if supported.
    pub fn of(message_encoding: &str) -> Option<Encoding> {
        match message_encoding {
            "cdr" => Some(Encoding::Cdr),
            "json" => Some(Encoding::Json),
            _ => None,
        }
    }
}

/// The `ros2msg` schema (name, text) of each topic in [`ALL`]; the field
/// order is the order of the encoders below.
pub fn schemas() -> [(&'static str, String); 4] {
    let t = "float64 t  # seconds since the start of the run";
    let modes: Vec<&str> = ModeKind::ALL.iter().map(|m| m.name()).collect();
    let axes = format!(
        "# One control cycle in the active task frame (in base without one);\n\
         # arrays are x y z rx ry rz.\n\
         {t}\n\
         string[6] mode  # controller: {}\n\
         float64[6] f_des  # force set point (N, Nm; distance set point m)\n\
         float64[6] f_act  # measured force (N, Nm; measured distance m)\n\
         float64[6] p_pln  # planned position (m, rad)\n\
         float64[6] p_cor  # correction (m, rad)\n\
         float64[6] p_des  # position set point p_pln + p_cor (m, rad)\n\
         float64[6] p_act  # actual position (m, rad)\n",
        modes.join(" ")
    );
    let joints = format!(
        "# One control cycle of the joints, 1 to 6.\n\
         {t}\n\
         float64[6] q_des  # joint set points (rad)\n\
         float64[6] q_act  # actual joint angles (rad)\n"
    );
    let wrench = format!(
        "# One force sensor sample: the wrench the robot exerts, at the tool tip, in\n\
         # base, after the declared load's weight and the tare are taken off.\n\
         {t}\n\
         float64[3] force  # N\n\
         float64[3] torque  # Nm\n"
    );
    let event = format!(
        "# A program event: a statement started, a switch-over, a print, an error.\n\
         {t}\n\
         uint32 line  # 1-based source line\n\
         string text\n"
    );
    [
        ("fprog/msg/Axes", axes),
        ("fprog/msg/Joints", joints),
        ("fprog/msg/Wrench", wrench),
        ("fprog/msg/Event", event),
    ]
}

/// Writes the CDR message of an axes record into `out` (cleared first).
pub fn encode_axes(r: &AxesRecord, out: &mut Vec<u8>) {
    let mut w = cdr::Writer::new(out);
    w.f64(r.t);
    for m in &r.mode {
        w.string(m.name());
    }
    for values in [&r.f_des, &r.f_act, &r.p_pln, &r.p_cor, &r.p_des, &r.p_act] {
        w.f64s(values);
    }
}

/// Appends axes messages as [`encode_axes`] writes them, bit for bit, with
/// the six mode strings encoded once per change of the modes (a
/// switch-over) instead of once per message: the writer thread's encoder.
#[derive(Debug, Default)]
pub struct AxesEncoder {
    /// The modes `strings` encode; `None` before the first record.
    modes: Option<[ModeKind; 6]>,
    /// Their six strings as they follow `t` in a message, padded to 8.
    strings: Vec<u8>,
}

impl AxesEncoder {
    /// The bytes of the encapsulation header and `t`, before the strings.
    const BEFORE_STRINGS: usize = 4 + 8;

    /// Appends the CDR message of `r` to `out`.
    pub fn append(&mut self, r: &AxesRecord, out: &mut Vec<u8>) {
        if self.modes != Some(r.mode) {
            self.encode_modes(r.mode);
        }
        let mut w = cdr::Writer::append(out);
        w.f64(r.t);
        // The strings start 8 bytes into every message and end padded to 8:
        // the same bytes, and the arrays after them need no padding.
        w.raw(&self.strings);
        w.f64_array::<36, 288>(&axes_values(r));
    }

    fn encode_modes(&mut self, modes: [ModeKind; 6]) {
        let mut w = cdr::Writer::new(&mut self.strings);
        w.f64(0.0);
        for m in &modes {
            w.string(m.name());
        }
        w.pad_to(8);
        self.strings.drain(..Self::BEFORE_STRINGS);
        self.modes = Some(modes);
    }
}

/// Writes the CDR message of a joints record into `out` (cleared first).
pub fn encode_joints(r: &JointsRecord, out: &mut Vec<u8>) {
    out.clear();
    append_joints(r, out);
}

/// Appends the CDR message of a joints record to `out`.
pub fn append_joints(r: &JointsRecord, out: &mut Vec<u8>) {
    let mut w = cdr::Writer::append(out);
    w.f64(r.t);
    w.f64_array::<12, 96>(&joints_values(r));
}

/// Writes the CDR message of a wrench record into `out` (cleared first).
pub fn encode_wrench(r: &WrenchRecord, out: &mut Vec<u8>) {
    out.clear();
    append_wrench(r, out);
}

/// Appends the CDR message of a wrench record to `out`.
pub fn append_wrench(r: &WrenchRecord, out: &mut Vec<u8>) {
    let mut w = cdr::Writer::append(out);
    w.f64(r.t);
    w.f64_array::<6, 48>(&wrench_values(r));
}

/// Writes the CDR message of an event into `out` (cleared first).
pub fn encode_event(t: f64, line: u32, text: &str, out: &mut Vec<u8>) {
    out.clear();
    append_event(t, line, text, out);
}

/// Appends the CDR message of an event to `out`.
pub fn append_event(t: f64, line: u32, text: &str, out: &mut Vec<u8>) {
    let mut w = cdr::Writer::append(out);
    w.f64(t);
    w.u32(line);
    w.string(text);
}

fn mode_named(name: &str) -> Result<ModeKind, String> {
    ModeKind::from_name(name).ok_or_else(|| format!("unknown mode `{name}`"))
}

fn decode_axes_cdr(data: &[u8]) -> Result<AxesRecord, String> {
    let mut r = cdr::Reader::new(data)?;
    let t = r.f64()?;
    let mut mode = [ModeKind::Position; 6];
    for m in &mut mode {
        *m = mode_named(r.string()?)?;
    }
    Ok(AxesRecord {
        t,
        mode,
        f_des: r.f64s()?,
        f_act: r.f64s()?,
        p_pln: r.f64s()?,
        p_cor: r.f64s()?,
        p_des: r.f64s()?,
        p_act: r.f64s()?,
    })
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
pub fn decode_axes(data: &[u8], encoding: Encoding) -> Result<AxesRecord, String> {
    if encoding == Encoding::Cdr {
        return decode_axes_cdr(data);
    }
    let j: AxesJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    let mut mode = [ModeKind::Position; 6];
    for (m, name) in mode.iter_mut().zip(&j.mode) {
        *m = mode_named(name)?;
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
pub fn decode_joints(data: &[u8], encoding: Encoding) -> Result<JointsRecord, String> {
    if encoding == Encoding::Cdr {
        let mut r = cdr::Reader::new(data)?;
        return Ok(JointsRecord {
            t: r.f64()?,
            q_des: r.f64s()?,
            q_act: r.f64s()?,
        });
    }
    let j: JointsJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(JointsRecord {
        t: j.t,
        q_des: j.q_des,
        q_act: j.q_act,
    })
}

/// Reads a wrench message.
pub fn decode_wrench(data: &[u8], encoding: Encoding) -> Result<WrenchRecord, String> {
    if encoding == Encoding::Cdr {
        let mut r = cdr::Reader::new(data)?;
        return Ok(WrenchRecord {
            t: r.f64()?,
            force: r.f64s()?,
            torque: r.f64s()?,
        });
    }
    let j: WrenchJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(WrenchRecord {
        t: j.t,
        force: j.force,
        torque: j.torque,
    })
}

/// Reads an event message.
pub fn decode_event(data: &[u8], encoding: Encoding) -> Result<super::EventRecord, String> {
    if encoding == Encoding::Cdr {
        let mut r = cdr::Reader::new(data)?;
        return Ok(super::EventRecord {
            t: r.f64()?,
            line: r.u32()?,
            text: r.string()?.to_owned(),
        });
    }
    let j: EventJson = serde_json::from_slice(data).map_err(|e| e.to_string())?;
    Ok(super::EventRecord {
        t: j.t,
        line: j.line,
        text: j.text,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axes_encoder_writes_what_encode_axes_writes() {
        let mut encoder = AxesEncoder::default();
        let mut chunk = vec![0xAA; 5];
        let mut expected = chunk.clone();
        let mut alone = Vec::new();
        let kinds = ModeKind::ALL;
        for k in 0..12usize {
            let mut r = AxesRecord {
                t: k as f64 * 0.002,
                ..AxesRecord::default()
            };
            // The modes change every third record, through every kind
            // (strings of different lengths, so different padding).
            for (i, m) in r.mode.iter_mut().enumerate() {
                *m = kinds[(i + k / 3) % kinds.len()];
            }
            r.p_act = [k as f64, -1.5, 2.25, 0.0, 1e-300, -0.0];
            encoder.append(&r, &mut chunk);
            encode_axes(&r, &mut alone);
            expected.extend_from_slice(&alone);
        }
        assert_eq!(chunk, expected);
    }

    #[test]
    fn every_non_finite_value_is_refused_by_name() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            for (i, name) in AXES_SIGNALS.iter().enumerate() {
                let mut r = AxesRecord::default();
                let arrays = [
                    &mut r.f_des,
                    &mut r.f_act,
                    &mut r.p_pln,
                    &mut r.p_cor,
                    &mut r.p_des,
                    &mut r.p_act,
                ];
                arrays.into_iter().nth(i / 6).expect("six arrays")[i % 6] = bad;
                let err = check_axes(&r).expect_err("refused");
                assert!(
                    matches!(err, TraceError::NotFinite { field, .. } if field == *name),
                    "{err:?}"
                );
            }
            let r = AxesRecord {
                t: bad,
                ..AxesRecord::default()
            };
            assert!(check_axes(&r).is_err());
        }
        let r = AxesRecord {
            p_act: [f64::MAX, f64::MIN, f64::MIN_POSITIVE, 5e-324, -0.0, 1.0],
            ..AxesRecord::default()
        };
        assert!(check_axes(&r).is_ok(), "extreme finite values pass");
        let j = JointsRecord {
            q_act: [0.0, 0.0, 0.0, 0.0, 0.0, f64::NAN],
            ..JointsRecord::default()
        };
        assert!(check_joints(&j).is_err());
        let w = WrenchRecord {
            torque: [f64::INFINITY, 0.0, 0.0],
            ..WrenchRecord::default()
        };
        assert!(check_wrench(&w).is_err());
    }

    #[test]
    fn a_cycle_with_any_non_finite_value_is_not_finite() {
        let wrench = WrenchRecord::default();
        assert!(cycle_finite(
            &AxesRecord::default(),
            &JointsRecord::default(),
            Some(&wrench)
        ));
        // every one of the 36 + 12 + 6 values and the three times
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            for i in 0..57 {
                let mut a = AxesRecord {
                    p_act: [1e300, -1e300, 1.0, 2.0, -3.0, 0.5],
                    ..AxesRecord::default()
                };
                let mut j = JointsRecord::default();
                let mut w = WrenchRecord::default();
                match i {
                    0..36 => {
                        let arrays = [
                            &mut a.f_des,
                            &mut a.f_act,
                            &mut a.p_pln,
                            &mut a.p_cor,
                            &mut a.p_des,
                            &mut a.p_act,
                        ];
                        arrays.into_iter().nth(i / 6).expect("six arrays")[i % 6] = bad;
                    }
                    36..42 => j.q_des[i - 36] = bad,
                    42..48 => j.q_act[i - 42] = bad,
                    48..51 => w.force[i - 48] = bad,
                    51..54 => w.torque[i - 51] = bad,
                    54 => a.t = bad,
                    55 => j.t = bad,
                    _ => w.t = bad,
                }
                assert!(!cycle_finite(&a, &j, Some(&w)), "value {i}: {bad}");
            }
        }
        // finite values whose sum overflows: not shown finite here, and
        // the exact checks pass them
        let a = AxesRecord {
            p_act: [f64::MAX, f64::MAX, 0.0, 0.0, 0.0, 0.0],
            ..AxesRecord::default()
        };
        assert!(!cycle_finite(&a, &JointsRecord::default(), None));
        assert!(check_axes(&a).is_ok());
    }
}
