//! The link's messages, little-endian, each of a size its kind (and for a
//! state, its flags byte) fixes.
//!
//! Every payload begins with a header of six bytes: the protocol version
//! ([`PROTOCOL_VERSION`]), the kind, and the robot's cycle counter (u32).
//! The robot side is the clock master: it sends [`State`] every cycle with
//! its counter; the host answers with a [`Command`] that echoes it. The
//! handshake is [`Hello`] from the robot and the host's [`Hello`] back, with
//! the figures the host checks against the program's declaration. Values are
//! f64 in SI units (rad, rad/s, N, Nm, s): f32 would round joint angles to
//! 1e-7 rad and the host's trace could no longer equal the in-process
//! simulation's to 1e-9.

/// The protocol version in every frame; a frame of another version is
/// refused.
pub const PROTOCOL_VERSION: u8 = 2;

/// The number of joints a message carries.
pub const JOINTS: usize = 6;

const HEADER: usize = 6;

/// What kind of message a payload holds.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
enum Kind {
    Hello = 1,
    State = 2,
    Command = 3,
    Bye = 4,
}

/// Why a checked frame's payload is no message.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum MessageError {
    /// Another protocol version.
    Version(u8),
    /// An unknown kind.
    Kind(u8),
    /// The wrong length for its kind.
    Length {
        /// What the kind has.
        expected: usize,
        /// What arrived.
        found: usize,
    },
    /// A value that is not finite, or a flag that is neither 0 nor 1.
    Value,
}

impl std::fmt::Display for MessageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MessageError::Version(v) => {
                write!(
                    f,
                    "protocol version {v}, this fprog speaks {PROTOCOL_VERSION}"
                )
            }
            MessageError::Kind(k) => write!(f, "unknown message kind {k}"),
            MessageError::Length { expected, found } => {
                write!(
                    f,
                    "a message of {found} bytes where its kind has {expected}"
                )
            }
            MessageError::Value => f.write_str("a value that is not finite, or a bad flag"),
        }
    }
}

/// The handshake: what the robot side is, or what the host expects.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Hello {
    /// The robot model: [`MODEL_DECOUPLED`] or [`MODEL_MANUTEC_R2`].
    pub model: u8,
    /// The number of joints.
    pub joints: u8,
    /// The force-torque sensor, if one is present: its sample period and
    /// its dead time (s), which the host's predictor models.
    pub sensor: Option<SensorTiming>,
    /// The number of distance sensors (at most [`MAX_DISTANCES`]).
    pub distances: u8,
    /// The link delay in cycles: a command answering state k is applied at
    /// the start of cycle k + delay.
    pub delay_cycles: u8,
    /// Whose clock runs the cycles: the robot's own (real time), or the
    /// host's answers (the robot waits for each; for tests on a loaded
    /// machine).
    pub clock: Clock,
    /// The control cycle (s).
    pub cycle: f64,
    /// The joint ranges (rad): lower and upper bound of each joint.
    pub ranges: [[f64; 2]; JOINTS],
    /// The joint speed limits (rad/s).
    pub speeds: [f64; JOINTS],
}

/// Whose clock runs the robot side's cycles.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
pub enum Clock {
    /// The robot's own: a state every cycle, answered or not.
    Robot = 0,
    /// The host's answers: the robot waits for each before its next cycle.
    Host = 1,
}

/// A force-torque sensor's timing, as the handshake states it.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct SensorTiming {
    /// Sample period (s).
    pub period: f64,
    /// Dead time (s).
    pub delay: f64,
}

/// [`Hello::model`] of the paper's decoupled plant.
pub const MODEL_DECOUPLED: u8 = 1;
/// [`Hello::model`] of the Manutec r2.
pub const MODEL_MANUTEC_R2: u8 = 2;

/// The most distance sensors a state carries.
pub const MAX_DISTANCES: usize = 4;

/// What the robot side's watchdog is doing, in every state.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
pub enum RobotMode {
    /// Holding still, waiting for the host's first command after the
    /// handshake (the simulation does not run yet).
    Waiting = 0,
    /// Following the host's commands.
    Following = 1,
    /// Bridging missing commands with a decaying velocity.
    Holding = 2,
    /// Ramping to a stop.
    Stopping = 3,
    /// A latched fault: still until a new handshake.
    Latched = 4,
}

impl RobotMode {
    fn of(b: u8) -> Result<RobotMode, MessageError> {
        Ok(match b {
            0 => RobotMode::Waiting,
            1 => RobotMode::Following,
            2 => RobotMode::Holding,
            3 => RobotMode::Stopping,
            4 => RobotMode::Latched,
            _ => return Err(MessageError::Value),
        })
    }
}

/// The robot's state at the end of one cycle.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct State {
    /// The measured joint positions (rad; the motor encoders over the
    /// gear ratio).
    pub q: [f64; JOINTS],
    /// The link-side joint angles where the robot measures them (the
    /// simulation knows them; a robot without link-side encoders sends
    /// `q`): the actual tool pose and the servo error in base are computed
    /// from them.
    pub q_link: [f64; JOINTS],
    /// The joint set points the servos followed in this cycle (rad): the
    /// host's command, or what the watchdog made of a missing one.
    pub q_des: [f64; JOINTS],
    /// Each joint servo's status: 0 following, else a fault code.
    pub servo: [u8; JOINTS],
    /// What the watchdog is doing.
    pub mode: RobotMode,
    /// The force-torque sensor's reading, sent with every new sample and
    /// in every state before the host's first command: the wrench the tool
    /// exerts, force (N) and torque (Nm) about the tool tip, in base (as
    /// UR's RTDE reports its TCP force).
    pub wrench: Option<[f64; 6]>,
    /// Whether `wrench` is a new sample (else the held one).
    pub fresh: bool,
    /// The round trip of the last answer, as the robot measured it: from
    /// sending its state to receiving the command (µs, saturating; 0
    /// before the first).
    pub round_trip_us: u16,
    /// Whether the force-torque sensor's held sample is clipped at its
    /// range.
    pub saturated: bool,
    /// The distance sensors' readings (m), the first `distances_len` valid.
    pub distances: [f64; MAX_DISTANCES],
    /// How many distance readings the state carries.
    pub distances_len: u8,
}

/// The host's answer to one state: joint set points and feed-forward.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Command {
    /// The joint position set points (rad).
    pub q_des: [f64; JOINTS],
    /// The joint velocity feed-forward (rad/s).
    pub qd_ff: [f64; JOINTS],
}

/// A message with the robot cycle counter of its header.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Message {
    /// The handshake.
    Hello(Hello),
    /// The robot's state of cycle `counter`.
    State(State),
    /// The host's answer to the state of cycle `counter`.
    Command(Command),
    /// The session ends.
    Bye,
}

const HELLO_LEN: usize = HEADER + 6 + 8 * 3 + 8 * 2 * JOINTS + 8 * JOINTS;
/// A state without a sample or distances; the flags byte says what follows.
const STATE_BASE: usize = HEADER + 8 * 3 * JOINTS + JOINTS + 2 + 2;
const STATE_MAX: usize = STATE_BASE + 8 * 6 + 8 * MAX_DISTANCES;
const COMMAND_LEN: usize = HEADER + 8 * JOINTS * 2;

/// The flags byte of a state, its last before the values that follow: bit
/// 0 a reading follows, bit 1 the sensor is saturated, bits 2-4 the number
/// of distance readings that follow, bit 5 the reading is a new sample,
/// bit 6 the sensor reported a value that is not a number in it (passed on
/// as it is, for the host's supervision to halt on: the one NaN a frame may
/// carry).
const SAMPLE: u8 = 1;
const SATURATED: u8 = 2;
const DISTANCES_SHIFT: u32 = 2;
const FRESH: u8 = 32;
const SENSOR_NAN: u8 = 64;
const FLAGS: u8 = SAMPLE | SATURATED | 7 << DISTANCES_SHIFT | FRESH | SENSOR_NAN;

/// The largest message payload (bytes).
pub const MAX_MESSAGE: usize = max(max(HELLO_LEN, STATE_MAX), COMMAND_LEN);

const fn max(a: usize, b: usize) -> usize {
    if a > b {
        a
    } else {
        b
    }
}

/// The length of a state with these flags, or why there is none.
fn state_len(flags: u8) -> Result<usize, MessageError> {
    let distances = usize::from(flags >> DISTANCES_SHIFT & 7);
    if distances > MAX_DISTANCES {
        return Err(MessageError::Value);
    }
    Ok(STATE_BASE + if flags & SAMPLE != 0 { 48 } else { 0 } + 8 * distances)
}

/// Writes values little-endian into a fixed buffer.
struct Writer<'a> {
    out: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        self.out[self.at..self.at + b.len()].copy_from_slice(b);
        self.at += b.len();
    }
    fn f64s(&mut self, values: &[f64]) {
        for v in values {
            self.bytes(&v.to_le_bytes());
        }
    }
}

/// Reads values little-endian; the length was checked before.
struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn u8(&mut self) -> u8 {
        self.at += 1;
        self.data[self.at - 1]
    }
    fn f64(&mut self) -> Result<f64, MessageError> {
        let mut b = [0u8; 8];
        b.copy_from_slice(&self.data[self.at..self.at + 8]);
        self.at += 8;
        let v = f64::from_le_bytes(b);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(MessageError::Value)
        }
    }
    fn f64s<const N: usize>(&mut self) -> Result<[f64; N], MessageError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64()?;
        }
        Ok(out)
    }
    /// Six values, finite or, where `nan` allows it, NaN.
    fn reading(&mut self, nan: bool) -> Result<[f64; 6], MessageError> {
        let mut out = [0.0; 6];
        for v in &mut out {
            let mut b = [0u8; 8];
            b.copy_from_slice(&self.data[self.at..self.at + 8]);
            self.at += 8;
            *v = f64::from_le_bytes(b);
            if !(v.is_finite() || nan && v.is_nan()) {
                return Err(MessageError::Value);
            }
        }
        Ok(out)
    }
}

impl Message {
    fn kind(&self) -> Kind {
        match self {
            Message::Hello(_) => Kind::Hello,
            Message::State(_) => Kind::State,
            Message::Command(_) => Kind::Command,
            Message::Bye => Kind::Bye,
        }
    }

    /// Writes the message with its header into `out`; returns its length.
    pub fn encode(&self, counter: u32, out: &mut [u8; MAX_MESSAGE]) -> usize {
        let mut w = Writer { out, at: 0 };
        w.bytes(&[PROTOCOL_VERSION, self.kind() as u8]);
        w.bytes(&counter.to_le_bytes());
        match self {
            Message::Hello(h) => {
                let sensor = h.sensor.unwrap_or(SensorTiming {
                    period: 0.0,
                    delay: 0.0,
                });
                w.bytes(&[
                    h.model,
                    h.joints,
                    u8::from(h.sensor.is_some()),
                    h.distances,
                    h.delay_cycles,
                    h.clock as u8,
                ]);
                w.f64s(&[h.cycle, sensor.period, sensor.delay]);
                for r in &h.ranges {
                    w.f64s(r);
                }
                w.f64s(&h.speeds);
            }
            Message::State(s) => {
                let distances = usize::from(s.distances_len).min(MAX_DISTANCES);
                let flags = u8::from(s.wrench.is_some()) * SAMPLE
                    | u8::from(s.saturated) * SATURATED
                    | (distances as u8) << DISTANCES_SHIFT
                    | u8::from(s.fresh && s.wrench.is_some()) * FRESH
                    | u8::from(s.wrench.is_some_and(|w| w.iter().any(|v| v.is_nan()))) * SENSOR_NAN;
                w.f64s(&s.q);
                w.f64s(&s.q_link);
                w.f64s(&s.q_des);
                w.bytes(&s.servo);
                w.bytes(&s.round_trip_us.to_le_bytes());
                w.bytes(&[s.mode as u8, flags]);
                if let Some(wrench) = &s.wrench {
                    w.f64s(wrench);
                }
                w.f64s(&s.distances[..distances]);
            }
            Message::Command(c) => {
                w.f64s(&c.q_des);
                w.f64s(&c.qd_ff);
            }
            Message::Bye => {}
        }
        w.at
    }

    /// Reads a checked frame's payload: the message and its counter.
    pub fn decode(payload: &[u8]) -> Result<(u32, Message), MessageError> {
        let length = |expected: usize| {
            if payload.len() == expected {
                Ok(())
            } else {
                Err(MessageError::Length {
                    expected,
                    found: payload.len(),
                })
            }
        };
        if payload.len() < HEADER {
            length(HEADER)?;
        }
        if payload[0] != PROTOCOL_VERSION {
            return Err(MessageError::Version(payload[0]));
        }
        let expected = match payload[1] {
            k if k == Kind::Hello as u8 => HELLO_LEN,
            k if k == Kind::State as u8 => match payload.get(STATE_BASE - 1) {
                Some(&flags)
                    if flags & !FLAGS == 0
                        && (flags & (FRESH | SENSOR_NAN) == 0 || flags & SAMPLE != 0) =>
                {
                    state_len(flags)?
                }
                Some(_) => return Err(MessageError::Value),
                None => STATE_BASE,
            },
            k if k == Kind::Command as u8 => COMMAND_LEN,
            k if k == Kind::Bye as u8 => HEADER,
            k => return Err(MessageError::Kind(k)),
        };
        length(expected)?;
        let counter = u32::from_le_bytes([payload[2], payload[3], payload[4], payload[5]]);
        let mut r = Reader {
            data: payload,
            at: HEADER,
        };
        let message = match payload[1] {
            k if k == Kind::Hello as u8 => Message::Hello(decode_hello(&mut r)?),
            k if k == Kind::State as u8 => Message::State(decode_state(&mut r)?),
            k if k == Kind::Command as u8 => Message::Command(Command {
                q_des: r.f64s()?,
                qd_ff: r.f64s()?,
            }),
            _ => Message::Bye,
        };
        Ok((counter, message))
    }
}

fn decode_hello(r: &mut Reader) -> Result<Hello, MessageError> {
    let [model, joints, sensor, distances, delay_cycles, clock] =
        [r.u8(), r.u8(), r.u8(), r.u8(), r.u8(), r.u8()];
    let clock = match clock {
        0 => Clock::Robot,
        1 => Clock::Host,
        _ => return Err(MessageError::Value),
    };
    let [cycle, period, delay] = r.f64s()?;
    let sensor = match sensor {
        0 => None,
        1 => Some(SensorTiming { period, delay }),
        _ => return Err(MessageError::Value),
    };
    if usize::from(distances) > MAX_DISTANCES {
        return Err(MessageError::Value);
    }
    let mut ranges = [[0.0; 2]; JOINTS];
    for range in &mut ranges {
        *range = r.f64s()?;
    }
    Ok(Hello {
        model,
        joints,
        sensor,
        distances,
        delay_cycles,
        clock,
        cycle,
        ranges,
        speeds: r.f64s()?,
    })
}

fn decode_state(r: &mut Reader) -> Result<State, MessageError> {
    let q = r.f64s()?;
    let q_link = r.f64s()?;
    let q_des = r.f64s()?;
    let mut servo = [0u8; JOINTS];
    for s in &mut servo {
        *s = r.u8();
    }
    let round_trip_us = u16::from_le_bytes([r.u8(), r.u8()]);
    let mode = RobotMode::of(r.u8())?;
    let flags = r.u8();
    let wrench = if flags & SAMPLE != 0 {
        let reading = r.reading(flags & SENSOR_NAN != 0)?;
        if flags & SENSOR_NAN != 0 && !reading.iter().any(|v| v.is_nan()) {
            return Err(MessageError::Value);
        }
        Some(reading)
    } else {
        None
    };
    let distances_len = flags >> DISTANCES_SHIFT & 7;
    let mut distances = [0.0; MAX_DISTANCES];
    for d in &mut distances[..usize::from(distances_len)] {
        *d = r.f64()?;
    }
    Ok(State {
        q,
        q_link,
        q_des,
        servo,
        mode,
        wrench,
        fresh: flags & FRESH != 0,
        round_trip_us,
        saturated: flags & SATURATED != 0,
        distances,
        distances_len,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state with a sample and `distances` distance readings.
    pub(crate) fn state(sample: bool, distances: u8) -> State {
        State {
            q: [0.1, -0.5, 1.0, 0.0, 1.0, -0.25],
            q_link: [0.1001, -0.5002, 1.0, 0.0, 1.0, -0.25],
            q_des: [0.1, -0.5, 1.01, 0.0, 1.0, -0.25],
            servo: [0, 0, 0, 0, 3, 0],
            mode: RobotMode::Following,
            wrench: sample.then_some([1.0, -2.0, 5.5, 0.01, 0.0, -0.2]),
            fresh: sample,
            round_trip_us: 1234,
            saturated: sample,
            distances: [0.1, 0.2, 0.3, 0.4],
            distances_len: distances,
        }
    }

    fn examples() -> Vec<Message> {
        vec![
            Message::Hello(Hello {
                model: MODEL_MANUTEC_R2,
                joints: 6,
                sensor: Some(SensorTiming {
                    period: 0.007,
                    delay: 0.01,
                }),
                distances: 1,
                delay_cycles: 1,
                clock: Clock::Host,
                cycle: 0.002,
                ranges: [
                    [-2.96, 2.96],
                    [-2.0, 2.0],
                    [-2.86, 2.86],
                    [-4.7, 4.7],
                    [-2.1, 2.1],
                    [-4.7, 4.7],
                ],
                speeds: [3.0, 1.5, 5.0, 3.1, 3.1, 4.1],
            }),
            Message::State(state(true, 0)),
            Message::State(state(false, 0)),
            Message::State(state(true, 4)),
            Message::State(state(false, 2)),
            Message::Command(Command {
                q_des: [0.1, -0.5, 1.0, 0.0, 1.0, -0.25],
                qd_ff: [1e-3, 0.0, -2e-3, 0.0, 0.0, 0.0],
            }),
            Message::Bye,
        ]
    }

    #[test]
    fn every_message_round_trips_bit_for_bit() {
        for (i, m) in examples().into_iter().enumerate() {
            let mut buf = [0u8; MAX_MESSAGE];
            let n = m.encode(4_000_000_000 + i as u32, &mut buf);
            let mut expected = m;
            if let Message::State(s) = &mut expected {
                // readings beyond the count are not sent
                for d in &mut s.distances[usize::from(s.distances_len)..] {
                    *d = 0.0;
                }
            }
            assert_eq!(
                Message::decode(&buf[..n]),
                Ok((4_000_000_000 + i as u32, expected))
            );
        }
    }

    #[test]
    fn wrong_version_kind_length_and_values_are_refused() {
        let mut buf = [0u8; MAX_MESSAGE];
        let n = Message::State(state(true, 1)).encode(7, &mut buf);
        let mut bad = buf;
        bad[0] = 1;
        assert_eq!(Message::decode(&bad[..n]), Err(MessageError::Version(1)));
        bad = buf;
        bad[1] = 9;
        assert_eq!(Message::decode(&bad[..n]), Err(MessageError::Kind(9)));
        assert!(matches!(
            Message::decode(&buf[..n - 1]),
            Err(MessageError::Length { .. })
        ));
        bad = buf;
        bad[HEADER..HEADER + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        assert_eq!(Message::decode(&bad[..n]), Err(MessageError::Value));
        // the flags: an unknown bit, more distances than there may be, or
        // a sample flag the length does not match
        for flags in [1 << 7, 5 << DISTANCES_SHIFT, 1 << DISTANCES_SHIFT, FRESH] {
            bad = buf;
            bad[STATE_BASE - 1] = flags;
            assert!(Message::decode(&bad[..n]).is_err(), "flags {flags:#b}");
        }
        bad = buf;
        bad[STATE_BASE - 2] = 5; // the mode
        assert_eq!(Message::decode(&bad[..n]), Err(MessageError::Value));
    }

    #[test]
    fn a_sensor_nan_passes_only_with_its_flag() {
        let mut s = state(true, 0);
        s.wrench = Some([0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]);
        let mut buf = [0u8; MAX_MESSAGE];
        let n = Message::State(s).encode(3, &mut buf);
        match Message::decode(&buf[..n]) {
            Ok((3, Message::State(got))) => {
                let w = got.wrench.expect("the reading");
                assert!(w[2].is_nan() && w[0] == 0.0);
            }
            other => panic!("{other:?}"),
        }
        // without the flag a NaN is refused; the flag without a NaN too
        let mut bad = buf;
        bad[STATE_BASE - 1] &= !SENSOR_NAN;
        assert_eq!(Message::decode(&bad[..n]), Err(MessageError::Value));
        let n = Message::State(state(true, 0)).encode(3, &mut buf);
        let mut bad = buf;
        bad[STATE_BASE - 1] |= SENSOR_NAN;
        assert_eq!(Message::decode(&bad[..n]), Err(MessageError::Value));
        // a NaN in the joints is refused whatever the flags
        let mut s = state(true, 0);
        s.q[0] = f64::NAN;
        s.wrench = Some([f64::NAN; 6]);
        let n = Message::State(s).encode(3, &mut buf);
        assert_eq!(Message::decode(&buf[..n]), Err(MessageError::Value));
    }

    #[test]
    fn the_frames_fit_the_framing() {
        assert!(MAX_MESSAGE <= super::super::frame::MAX_PAYLOAD);
        assert_eq!(STATE_BASE, 160);
        assert_eq!(STATE_MAX, 240);
        assert_eq!(HELLO_LEN, 180);
        assert_eq!(COMMAND_LEN, 102);
    }
}
