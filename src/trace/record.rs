//! The records of a trace, one type per channel.

use crate::control::ModeKind;

/// The six axes of a task frame, in the order of every 6-array in a trace.
pub const AXIS_NAMES: [&str; 6] = crate::control::AXES;

/// `/fprog/axes`: one per control cycle, in the active task frame (in base
/// without one). Lengths in m, angles in rad, forces in N, torques in Nm.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct AxesRecord {
    /// Seconds since the start of the run.
    pub t: f64,
    /// The controller of each axis.
    pub mode: [ModeKind; 6],
    /// Force set point (N, Nm); for distance control the distance set point (m).
    pub f_des: [f64; 6],
    /// Measured force (N, Nm); for distance control the measured distance (m).
    pub f_act: [f64; 6],
    /// Planned position p_pln.
    pub p_pln: [f64; 6],
    /// Correction p_cor (eq. 2).
    pub p_cor: [f64; 6],
    /// Set point of position p_des = p_pln + p_cor.
    pub p_des: [f64; 6],
    /// Actual position p_act.
    pub p_act: [f64; 6],
}

/// `/fprog/joints`: one per control cycle (rad).
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct JointsRecord {
    /// Seconds since the start of the run.
    pub t: f64,
    /// Joint set points q_des = q_pln + q_cor.
    pub q_des: [f64; 6],
    /// Actual joint angles.
    pub q_act: [f64; 6],
}

/// `/fprog/wrench`: one per force sensor sample: the wrench the robot exerts,
/// at the tool tip, in base, compensated for the declared load and the tare.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct WrenchRecord {
    /// Seconds since the start of the run.
    pub t: f64,
    /// Force (N).
    pub force: [f64; 3],
    /// Torque (Nm).
    pub torque: [f64; 3],
}

/// `/fprog/link`: one per control cycle of a run on a robot behind a
/// serial link (docs/link.md); times in s, counters since the start.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct LinkRecord {
    /// Seconds since the start of the run.
    pub t: f64,
    /// Round trip as the robot measured it: its state sent to the answer
    /// received.
    pub round_trip: f64,
    /// The host's compute: the state received to the answer sent.
    pub compute: f64,
    /// Time between this state's arrival and the last one's.
    pub interval: f64,
    /// Cycles without a usable state frame.
    pub late: u32,
    /// State frames lost (counter jumps).
    pub missed: u32,
    /// Frames that failed their CRC or message check.
    pub crc_errors: u32,
    /// Frames received twice or out of order.
    pub duplicates: u32,
}

/// `/fprog/events`: a program event (a statement started, a switch-over, a
/// print, an error).
#[derive(Clone, PartialEq, Debug, Default)]
pub struct EventRecord {
    /// Seconds since the start of the run.
    pub t: f64,
    /// The 1-based source line of the statement.
    pub line: u32,
    /// What happened.
    pub text: String,
}
