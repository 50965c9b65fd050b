//! The serial link to a robot controller: framing and messages, both ends.
//!
//! On the wire every frame is the COBS encoding of `payload ‖ crc32`, ended
//! by a zero byte (see [`frame`]), so a reader resynchronises at the next
//! zero after any garbage, and a damaged frame fails its 32-bit CRC. The
//! payload starts with the protocol version, the message kind and the
//! robot's cycle counter; [`message`] defines the messages (the handshake,
//! the robot's per-cycle state, the host's joint command) with a fixed size
//! each, so a frame of the wrong length for its kind is refused too.
//!
//! Everything here works in fixed buffers, with no allocation, so that both
//! ends can call it inside their cycle. The protocol is documented in
//! `docs/link.md`.

pub mod frame;
pub mod host;
pub mod io;
pub mod message;
pub mod monitor;
pub mod robot;
pub mod watchdog;

pub use frame::{encode_frame, FrameError, FrameReader, MAX_PAYLOAD, MAX_WIRE};
pub use message::{
    Clock, Command, Hello, Message, MessageError, RobotMode, SensorTiming, State, MAX_DISTANCES,
    MODEL_DECOUPLED, MODEL_MANUTEC_R2, PROTOCOL_VERSION,
};

use crate::spec::{RobotConfig, Setup, MANUTEC_R2};
use crate::target::RobotModel;
use watchdog::JointLimits;

/// The robot side bounds set points at this multiple of the robot's
/// planning limits (speed and acceleration), so that no set point the host
/// plans within them is ever changed by the bound.
pub const LIMIT_MARGIN: f64 = 1.5;

/// The decoupled plant's coordinates have no limits of their own: the
/// robot side bounds them by this range (m, rad), speed (m/s, rad/s) and
/// acceleration (m/s², rad/s²); only its hold and ramp rules act.
const DECOUPLED_LIMITS: (f64, f64, f64) = (1.0e3, 1.0e3, 1.0e5);

/// The handshake a robot built from `setup` sends (and a host running the
/// program of `setup` expects), and the bounds its watchdog holds the set
/// points to. `clock`: whose clock runs the cycles.
pub fn hello_of(setup: &Setup, model: &RobotModel, clock: Clock) -> (Hello, JointLimits) {
    let (ranges, speeds, accels) = match (setup.robot, model.joint_ranges()) {
        (RobotConfig::ManutecR2 { .. }, Some(ranges)) => (
            ranges.map(|(lo, hi)| [lo, hi]),
            MANUTEC_R2.joint_speed.map(|v| v * LIMIT_MARGIN),
            MANUTEC_R2.joint_accel.map(|a| a * LIMIT_MARGIN),
        ),
        _ => {
            let (range, speed, accel) = DECOUPLED_LIMITS;
            ([[-range, range]; 6], [speed; 6], [accel; 6])
        }
    };
    let hello = Hello {
        model: if setup.robot.is_arm() {
            MODEL_MANUTEC_R2
        } else {
            MODEL_DECOUPLED
        },
        joints: 6,
        sensor: setup.force_sensor.map(|s| SensorTiming {
            period: s.period,
            delay: s.delay,
        }),
        distances: setup.distance_sensors.len().min(MAX_DISTANCES) as u8,
        delay_cycles: 1,
        clock,
        cycle: setup.cycle,
        ranges,
        speeds,
    };
    (
        hello,
        JointLimits {
            ranges,
            speeds,
            accels,
        },
    )
}
