//! The host side of the link: a [`Target`] whose cycles are the robot's.
//!
//! [`connect`] opens the port, exchanges the handshake, refuses a robot
//! that does not match what the program declares, and listens for
//! [`ENGAGE_STATES`] good states before it hands out the target. Each
//! [`Target::step`] then sends the set points as the answer to the last
//! state and waits for the next one: the robot applies them at its next
//! cycle (a link delay of one cycle, the same as the in-process
//! simulation's lock step). The [`Monitor`] counts every missing, damaged,
//! duplicated or out-of-sequence frame; past its thresholds, on a port
//! that fails, or when the robot side latches a fault, the link is lost
//! and every later cycle is refused at once (the robot side holds, ramps
//! down and latches by itself).
//!
//! A step allocates nothing: fixed buffers, the histogram of the link's
//! times allocated when connecting.

use std::time::{Duration, Instant};

use nalgebra::Vector6;
use std::sync::{Arc, Mutex};

use std::io::Write;

use serialport::TTYPort;

use super::io::{send, Incoming, Receiver};
use super::message::{Clock, Command, Hello, Message, RobotMode, State, JOINTS};
use super::monitor::{Monitor, MonitorLimits};
use super::robot::{SERVO_DIVERGED, SERVO_LIMIT};
use crate::control::Six;
use crate::robot::six_of;
use crate::target::{
    Cycle, LinkLoss, LinkSample, LossReason, Measurement, RobotModel, SetPoints, Target,
    TargetFault,
};

/// Good states in a row the host listens to before it commands.
pub const ENGAGE_STATES: u32 = 10;

/// How far (rad, per joint) the first command may lie from the measured
/// joints: farther is refused, nothing moves.
pub const ENGAGE_TOLERANCE: f64 = 1e-3;

/// How long the host waits for the robot's handshake.
const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(3);

/// The longest a robot that waits for the host (its [`Clock::Host`]) may
/// take for a cycle.
const HOST_CLOCK_TIMEOUT: Duration = Duration::from_secs(2);

/// A histogram of durations at 1 µs up to 65.535 ms (beyond: the last
/// bin), for the quantiles at the end of a run.
#[derive(Clone, Debug)]
pub struct Histogram {
    bins: Vec<u64>,
    count: u64,
    max: Duration,
}

impl Histogram {
    fn new() -> Histogram {
        Histogram {
            bins: vec![0; 1 << 16],
            count: 0,
            max: Duration::ZERO,
        }
    }

    fn add(&mut self, d: Duration) {
        let us = d.as_micros().min((self.bins.len() - 1) as u128) as usize;
        self.bins[us] += 1;
        self.count += 1;
        self.max = self.max.max(d);
    }

    /// The quantile `q` (0..1) to the microsecond; `None` when empty.
    pub fn quantile(&self, q: f64) -> Option<Duration> {
        if self.count == 0 {
            return None;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (us, n) in self.bins.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return Some(Duration::from_micros(us as u64));
            }
        }
        Some(self.max)
    }

    /// The largest duration added.
    pub fn max(&self) -> Duration {
        self.max
    }

    /// How many were added.
    pub fn count(&self) -> u64 {
        self.count
    }
}

/// The link's figures over a run: round trips as the robot measured them,
/// the host's compute per cycle, the interval between states.
#[derive(Clone, Debug)]
pub struct LinkReport {
    /// Round trip, state sent to command received (robot's clock).
    pub round_trip: Histogram,
    /// The host's compute, state received to command sent.
    pub compute: Histogram,
    /// Time between two states' arrivals.
    pub interval: Histogram,
    /// The last cycle's counters.
    pub last: LinkSample,
}

/// The serial target: the robot behind the port.
pub struct SerialTarget {
    port: TTYPort,
    receiver: Receiver,
    monitor: Monitor,
    model: RobotModel,
    hello: Hello,
    measurement: Measurement,
    /// The counter of the last state taken.
    counter: u32,
    /// When the last state taken arrived.
    arrived: Instant,
    /// Whether the last state taken still waits for its answer (a cycle
    /// without a new state has none to answer: a command echoing an old
    /// counter would only be dropped by the robot as late).
    unanswered: bool,
    /// When the next state is due: a cycle after the last one taken, one
    /// more for every cycle that brought none.
    due: Instant,
    /// When the last wait for a state ended: the host's compute starts.
    woke: Instant,
    engaged: bool,
    lost: Option<LinkLoss>,
    sample: LinkSample,
    report: LinkReport,
    /// A notice for the trace, at most one a cycle.
    notice: Option<&'static str>,
    last_mode: RobotMode,
    /// Where the link's figures go when the target is dropped.
    report_to: Option<Arc<Mutex<Option<LinkReport>>>>,
}

/// Why no serial target could be connected.
#[derive(Clone, PartialEq, Debug)]
pub enum ConnectError {
    /// The port could not be opened or failed.
    Port(String),
    /// The robot did not answer the handshake, or sent no states.
    Silent(String),
    /// The robot is not what the program declares.
    Mismatch(Vec<String>),
}

impl std::fmt::Display for ConnectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConnectError::Port(e) | ConnectError::Silent(e) => f.write_str(e),
            ConnectError::Mismatch(m) => write!(
                f,
                "the robot does not match the program's declaration: {}",
                m.join("; ")
            ),
        }
    }
}

/// Exchanges the handshake with `expected` (what the program declares) on
/// `port` and listens until the link is steady; the target is at rest, its
/// first command still to come.
pub fn connect_port(
    mut port: TTYPort,
    expected: &Hello,
    model: RobotModel,
) -> Result<SerialTarget, ConnectError> {
    let failed = |e: std::io::Error| ConnectError::Port(format!("the port failed: {e}"));
    let mut receiver = Receiver::default();
    let start = Instant::now();
    let mut robot = None;
    while robot.is_none() {
        if start.elapsed() > HANDSHAKE_TIMEOUT {
            return Err(ConnectError::Silent(format!(
                "the robot did not answer the handshake within {} s",
                HANDSHAKE_TIMEOUT.as_secs()
            )));
        }
        send(&mut port, 0, &Message::Hello(*expected)).map_err(failed)?;
        receiver
            .read_until(
                &mut port,
                Instant::now() + Duration::from_millis(250),
                &mut |m| match m {
                    Incoming::Message(_, Message::Hello(h)) => {
                        robot = Some(h);
                        true
                    }
                    _ => false,
                },
            )
            .map_err(failed)?;
    }
    let robot = robot.expect("the loop ends with a hello");
    let mismatches = mismatches(expected, &robot);
    if !mismatches.is_empty() {
        let _ = send(&mut port, 0, &Message::Bye);
        return Err(ConnectError::Mismatch(mismatches));
    }
    let mut target = SerialTarget {
        port,
        receiver,
        monitor: Monitor::new(MonitorLimits::default(), robot.cycle),
        model,
        hello: robot,
        measurement: Measurement::default(),
        counter: 0,
        arrived: Instant::now(),
        unanswered: false,
        due: Instant::now(),
        woke: Instant::now(),
        engaged: false,
        lost: None,
        sample: LinkSample::default(),
        report: LinkReport {
            round_trip: Histogram::new(),
            compute: Histogram::new(),
            interval: Histogram::new(),
            last: LinkSample::default(),
        },
        notice: None,
        last_mode: RobotMode::Waiting,
        report_to: None,
    };
    target.listen()?;
    Ok(target)
}

/// How the robot's handshake differs from the program's declaration.
fn mismatches(expected: &Hello, robot: &Hello) -> Vec<String> {
    let name = |m: u8| match m {
        super::MODEL_DECOUPLED => "the decoupled plant".to_string(),
        super::MODEL_MANUTEC_R2 => "a manutec_r2".to_string(),
        m => format!("robot model {m}"),
    };
    let mut found = Vec::new();
    if robot.model != expected.model {
        found.push(format!(
            "the robot is {}, the program declares {}",
            name(robot.model),
            name(expected.model)
        ));
    }
    if robot.joints != expected.joints {
        found.push(format!(
            "the robot has {} joints, not {}",
            robot.joints, expected.joints
        ));
    }
    if (robot.cycle - expected.cycle).abs() > 1e-9 {
        found.push(format!(
            "the robot's cycle is {} ms, the program declares {} ms",
            robot.cycle * 1e3,
            expected.cycle * 1e3
        ));
    }
    match (robot.sensor, expected.sensor) {
        (None, Some(_)) => found.push("the robot has no force-torque sensor".into()),
        (Some(_), None) => {} // a sensor the program does not use
        (Some(r), Some(e)) => {
            if (r.period - e.period).abs() > 1e-9 || (r.delay - e.delay).abs() > 1e-9 {
                found.push(format!(
                    "the robot's force-torque sensor samples every {} ms with {} ms dead time, the program declares {} ms and {} ms",
                    r.period * 1e3, r.delay * 1e3, e.period * 1e3, e.delay * 1e3
                ));
            }
        }
        (None, None) => {}
    }
    if robot.distances < expected.distances {
        found.push(format!(
            "the robot has {} distance sensors, the program declares {}",
            robot.distances, expected.distances
        ));
    }
    if robot.delay_cycles != 1 {
        found.push(format!(
            "the robot applies an answer {} cycles after its state; this fprog supports 1",
            robot.delay_cycles
        ));
    }
    for j in 0..JOINTS {
        let (r, e) = (robot.ranges[j], expected.ranges[j]);
        if (r[0] - e[0]).abs() > 1e-9 || (r[1] - e[1]).abs() > 1e-9 {
            found.push(format!(
                "joint {}'s range is {:.4} .. {:.4} rad, the model's {:.4} .. {:.4} rad",
                j + 1,
                r[0],
                r[1],
                e[0],
                e[1]
            ));
        }
    }
    found
}

impl SerialTarget {
    /// Takes [`ENGAGE_STATES`] good states in a row, at rest.
    fn listen(&mut self) -> Result<(), ConnectError> {
        let start = Instant::now();
        let mut good = 0;
        while good < ENGAGE_STATES {
            if start.elapsed() > HANDSHAKE_TIMEOUT {
                return Err(ConnectError::Silent(format!(
                    "the robot sent {good} good states in {} s after the handshake, {ENGAGE_STATES} were needed",
                    HANDSHAKE_TIMEOUT.as_secs()
                )));
            }
            match self.next_state(Instant::now() + Duration::from_millis(100)) {
                Ok(Some(state)) if state.mode == RobotMode::Waiting => {
                    self.take(&state);
                    self.arrived = Instant::now();
                    good += 1;
                }
                Ok(_) if self.lost.is_some() => {
                    return Err(ConnectError::Silent(
                        "the robot side ended the session".into(),
                    ))
                }
                Ok(_) => good = 0,
                Err(e) => return Err(ConnectError::Port(format!("the port failed: {e}"))),
            }
        }
        self.measurement.cycles = 0;
        self.unanswered = true;
        self.woke = self.arrived;
        self.due = self.arrived + Duration::from_secs_f64(self.hello.cycle);
        Ok(())
    }

    /// The link's figures so far.
    pub fn report(&self) -> &LinkReport {
        &self.report
    }

    /// Hands the link's figures to `sink` when the target is dropped.
    pub fn report_to(&mut self, sink: Arc<Mutex<Option<LinkReport>>>) {
        self.report_to = Some(sink);
    }

    /// Ends the session: the robot side holds and is ready for the next;
    /// the port is left for the next host to open.
    pub fn close(&mut self) {
        let _ = send(&mut self.port, self.counter, &Message::Bye);
        let _ = self.port.flush();
        let _ = self.port.set_exclusive(false);
    }

    /// Reads until a state newer than the last one taken arrives, or
    /// `deadline`; the newest of those already there. Damaged frames,
    /// duplicates and older states are counted by the monitor.
    fn next_state(&mut self, deadline: Instant) -> std::io::Result<Option<State>> {
        // until the robot follows, the states of its wait are counted but
        // not taken: the first command's effect is in the first state after
        let skip_waiting = self.engaged && self.last_mode == RobotMode::Waiting;
        let mut newest: Option<(u32, State)> = None;
        let mut damaged = 0u32;
        let mut bye = false;
        let monitor = &mut self.monitor;
        let mut take = |incoming: Incoming, newest: &mut Option<(u32, State)>| match incoming {
            Incoming::Message(counter, Message::State(state)) => match monitor.state(counter) {
                super::monitor::Received::Next | super::monitor::Received::After { .. }
                    if !(skip_waiting && state.mode == RobotMode::Waiting) =>
                {
                    *newest = Some((counter, state));
                    true
                }
                _ => false,
            },
            Incoming::Message(_, Message::Bye) => {
                bye = true;
                true
            }
            Incoming::Message(..) => false,
            Incoming::Damaged => {
                damaged += 1;
                false
            }
        };
        self.receiver
            .read_until(&mut self.port, deadline, &mut |i| take(i, &mut newest))?;
        if newest.is_some() {
            // frames that came meanwhile: the newest counts
            self.receiver
                .read_until(&mut self.port, Instant::now(), &mut |i| {
                    take(i, &mut newest);
                    false
                })?;
        }
        for _ in 0..damaged {
            if let Err(loss) = self.monitor.damaged() {
                self.lost = Some(loss);
            }
        }
        if bye {
            self.lost = Some(self.monitor.lost(LossReason::Bye));
        }
        Ok(newest.map(|(counter, state)| {
            self.counter = counter;
            state
        }))
    }

    /// The measurement of a state: the joints as sent, the poses and the
    /// servo error computed with the robot's model, as the simulation
    /// computes them.
    fn take(&mut self, state: &State) {
        let m = &mut self.measurement;
        m.cycles += 1;
        m.q_act = state.q;
        m.q_link = state.q_link;
        m.q_des = state.q_des;
        let error = Vector6::from_column_slice(&state.q_des) - Vector6::from_column_slice(&state.q);
        match &self.model {
            RobotModel::Decoupled => {
                m.p_act = state.q_link;
                m.p_des = state.q_des;
                m.servo_error = core::array::from_fn(|i| state.q_des[i] - state.q_link[i]);
            }
            RobotModel::Arm(k) => {
                let link = Vector6::from_column_slice(&state.q_link);
                m.p_act = six_of(&k.fk(&link));
                m.p_des = six_of(&k.fk(&Vector6::from_column_slice(&state.q_des)));
                let e = k.jacobian(&link) * error;
                m.servo_error = six(&e);
            }
        }
        m.wrench_sample = None;
        if let Some(w) = state.wrench {
            m.wrench = w;
            if state.fresh {
                m.wrench_sample = Some(w);
            }
        }
        m.wrench_saturated = state.saturated;
        let n = usize::from(state.distances_len);
        m.distances[..n].copy_from_slice(&state.distances[..n]);
        if state.mode != self.last_mode {
            self.notice = match state.mode {
                RobotMode::Holding => Some("link: the robot holds (an answer missing)"),
                RobotMode::Stopping => Some("link: the robot ramps to a stop (answers missing)"),
                RobotMode::Latched => Some("link: the robot's watchdog latched a fault"),
                RobotMode::Following if self.last_mode != RobotMode::Waiting => {
                    Some("link: the robot follows again")
                }
                _ => None,
            };
            self.last_mode = state.mode;
        }
    }

    /// The monitor's counters into the cycle's sample and the report.
    fn count(&mut self) {
        let stats = self.monitor.stats();
        self.sample.late = stats.late;
        self.sample.missed = stats.missed;
        self.sample.damaged = stats.damaged;
        self.sample.duplicates = stats.duplicates + stats.out_of_order;
        self.report.last = self.sample;
    }

    fn lose(&mut self, reason: LossReason) -> Cycle {
        let loss = self.monitor.lost(reason);
        self.lost = Some(loss);
        Cycle::Fault(TargetFault::LinkLost(loss))
    }

    /// The first command: refused unless every joint lies within
    /// [`ENGAGE_TOLERANCE`] of the measured one (bumpless engaging).
    fn engage(&mut self, set_points: &SetPoints) -> Result<(), Cycle> {
        let m = &self.measurement;
        if let Some(j) =
            (0..JOINTS).find(|&j| (set_points.q_des[j] - m.q_act[j]).abs() > ENGAGE_TOLERANCE)
        {
            return Err(Cycle::Refused(TargetFault::JointOutOfRange {
                joint: j + 1,
                value: set_points.q_des[j],
                min: m.q_act[j] - ENGAGE_TOLERANCE,
                max: m.q_act[j] + ENGAGE_TOLERANCE,
            }));
        }
        self.engaged = true;
        Ok(())
    }

    /// A state taken this cycle: its times into the link's figures.
    fn arrival(&mut self, state: &State) {
        let now = Instant::now();
        self.sample.interval = (now - self.arrived).as_secs_f64();
        if self.report.compute.count() > 0 {
            self.report.interval.add(now - self.arrived);
        }
        self.arrived = now;
        self.unanswered = true;
        self.sample.round_trip = f64::from(state.round_trip_us) * 1e-6;
        self.report
            .round_trip
            .add(Duration::from_micros(u64::from(state.round_trip_us)));
    }

    /// What the robot's servo status says of the cycle.
    fn outcome(&self, state: &State) -> Cycle {
        if let Some(j) = state.servo.iter().position(|&s| s == SERVO_LIMIT) {
            return Cycle::Fault(TargetFault::JointLimit {
                joint: j + 1,
                value: state.q[j],
            });
        }
        if state.servo.contains(&SERVO_DIVERGED) {
            return Cycle::Fault(TargetFault::Diverged);
        }
        Cycle::Done
    }
}

fn six(v: &Vector6<f64>) -> Six {
    core::array::from_fn(|i| v[i])
}

impl Target for SerialTarget {
    fn cycle(&self) -> f64 {
        self.hello.cycle
    }

    fn step(&mut self, set_points: &SetPoints) -> Cycle {
        if let Some(loss) = self.lost {
            return Cycle::Refused(TargetFault::LinkLost(loss));
        }
        if !self.engaged {
            if let Err(refused) = self.engage(set_points) {
                return refused;
            }
        }
        let command = Command {
            q_des: core::array::from_fn(|j| set_points.q_des[j]),
            qd_ff: core::array::from_fn(|j| set_points.qd_des[j]),
        };
        let answering = std::mem::take(&mut self.unanswered);
        if answering {
            self.sample.compute = self.woke.elapsed().as_secs_f64();
            if self.last_mode != RobotMode::Waiting {
                // (before the first command the robot waits: no cycle to keep)
                self.report.compute.add(self.woke.elapsed());
            }
            if send(&mut self.port, self.counter, &Message::Command(command)).is_err() {
                return self.lose(LossReason::Port);
            }
        }
        let cycle = Duration::from_secs_f64(self.hello.cycle);
        let deadline = match self.hello.clock {
            // half a cycle's grace after the state is due: a state missing
            // leaves the next one due a cycle later, not sooner
            Clock::Robot => (self.due + cycle / 2).max(Instant::now() + cycle / 4),
            Clock::Host => Instant::now() + HOST_CLOCK_TIMEOUT,
        };
        let state = match self.next_state(deadline) {
            Ok(state) => state,
            Err(_) => return self.lose(LossReason::Port),
        };
        self.woke = Instant::now();
        self.due = match state {
            Some(_) => self.woke + cycle,
            None => self.due + cycle,
        };
        if let Some(loss) = self.lost {
            return Cycle::Fault(TargetFault::LinkLost(loss));
        }
        let mut outcome = Cycle::Done;
        match &state {
            Some(state) => {
                self.arrival(state);
                self.take(state);
                outcome = self.outcome(state);
            }
            None => self.measurement.cycles += 1, // the robot's cycle ran without us
        }
        if let Err(loss) = self.monitor.end_cycle() {
            self.lost = Some(loss);
            return Cycle::Fault(TargetFault::LinkLost(loss));
        }
        if state.is_some_and(|s| s.mode == RobotMode::Latched) {
            return self.lose(LossReason::Latched);
        }
        self.count();
        outcome
    }

    fn measurement(&self) -> &Measurement {
        &self.measurement
    }

    fn model(&self) -> RobotModel {
        self.model
    }

    fn notices(&mut self, notice: &mut dyn FnMut(&str)) {
        if let Some(text) = self.notice.take() {
            notice(text);
        }
    }

    fn link_sample(&self) -> Option<LinkSample> {
        Some(self.sample)
    }

    fn paced(&self) -> bool {
        true
    }
}

impl Drop for SerialTarget {
    fn drop(&mut self) {
        self.close();
        // the counters of a cycle that lost the link count too
        self.count();
        if let Some(sink) = &self.report_to {
            *sink.lock().unwrap_or_else(|e| e.into_inner()) = Some(self.report.clone());
        }
    }
}
