//! The robot side of the link (`fprog robot-sim`): the clock master. It
//! serves sessions on a port, one after the other; in each it answers the
//! host's [`Hello`] with its own, then sends a [`State`] every cycle and
//! applies the host's [`Command`] answering state k at cycle k + 1, through
//! the [`Watchdog`], to the target it drives (the simulation).
//!
//! Before the host's first command the robot holds still and the target
//! does not run: the states repeat the pose at rest (mode
//! [`RobotMode::Waiting`]). The watchdog is armed from the first command
//! on; a host that sends none within [`RobotOptions::engage_timeout`]
//! ends the session. A session ends on the host's `Bye`, a new `Hello`, or
//! the host silent for [`RobotOptions::silence`] after a latched fault.
//!
//! Within a session nothing allocates.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serialport::TTYPort;

use super::io::{send, Incoming, Receiver};
use super::message::{Clock, Command, Hello, Message, RobotMode, State, JOINTS, MAX_DISTANCES};
use super::watchdog::{JointLimits, Mode, Watchdog, WatchdogLimits};
use crate::target::{Cycle, Measurement, SetPoints, Target, TargetFault};

/// How long a robot side that stops keeps the line up after its goodbye.
const BYE_LINGER: Duration = Duration::from_millis(50);

/// How the robot side runs.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct RobotOptions {
    /// Whose clock runs the cycles.
    pub clock: Clock,
    /// How long the robot waits for the host's first command after the
    /// handshake.
    pub engage_timeout: Duration,
    /// How long a latched robot waits for the host before the session
    /// ends.
    pub silence: Duration,
    /// The watchdog's thresholds.
    pub watchdog: WatchdogLimits,
}

impl Default for RobotOptions {
    fn default() -> Self {
        RobotOptions {
            clock: Clock::Robot,
            engage_timeout: Duration::from_secs(5),
            silence: Duration::from_secs(1),
            watchdog: WatchdogLimits::default(),
        }
    }
}

/// How a session ended.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum SessionEnd {
    /// The host said goodbye.
    Bye,
    /// The host started a new handshake.
    NewHello,
    /// The host sent no command within the engage timeout.
    NotEngaged,
    /// The watchdog latched and the host stayed silent.
    Silent,
    /// Asked to stop.
    Stopped,
}

/// What a session did.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct SessionStats {
    /// Cycles the target ran.
    pub cycles: u64,
    /// Commands applied.
    pub commands: u64,
    /// Cycles without a command in time.
    pub missing: u64,
    /// Commands that came after their cycle, dropped.
    pub late: u64,
    /// Frames damaged.
    pub damaged: u64,
    /// Cycles that started more than half a cycle after their time (the
    /// clock then starts again from there).
    pub overruns: u64,
    /// Whether the watchdog latched a fault.
    pub latched: bool,
}

/// The robot side: its handshake figures, its limits and options.
#[derive(Clone, Debug)]
pub struct RobotSide {
    /// What the robot says it is.
    pub hello: Hello,
    /// The bounds of its set points.
    pub joints: JointLimits,
    /// How it runs.
    pub options: RobotOptions,
}

/// The state of one session between cycles.
struct Session<'a> {
    side: &'a RobotSide,
    port: &'a mut TTYPort,
    receiver: &'a mut Receiver,
    target: &'a mut dyn Target,
    counter: u32,
    watchdog: Watchdog,
    mode: RobotMode,
    servo: [u8; JOINTS],
    /// The velocity feed-forward of the last set points.
    qd: [f64; JOINTS],
    /// The reading last sent.
    sent_reading: Option<[f64; 6]>,
    /// When the last state was sent.
    sent_at: Instant,
    round_trip_us: u16,
    stats: SessionStats,
    /// When a command last arrived.
    heard: Instant,
    /// The measurement the states report: the target's, as long as it is
    /// finite.
    shown: Measurement,
}

impl RobotSide {
    /// Waits for a host's `Hello` on `port` (until `stop`), answers it and
    /// serves the session on `target`, fresh at rest.
    pub fn serve(
        &self,
        port: &mut TTYPort,
        receiver: &mut Receiver,
        target: &mut dyn Target,
        stop: &AtomicBool,
    ) -> io::Result<(SessionEnd, SessionStats)> {
        loop {
            if stop.load(Ordering::Relaxed) {
                return Ok((SessionEnd::Stopped, SessionStats::default()));
            }
            let mut hello = false;
            receiver.read_until(
                port,
                Instant::now() + Duration::from_millis(100),
                &mut |m| {
                    hello = matches!(m, Incoming::Message(_, Message::Hello(_)));
                    hello
                },
            )?;
            if hello {
                break;
            }
        }
        send(port, 0, &Message::Hello(self.hello))?;
        let q_des = target.measurement().q_des;
        let shown = *target.measurement();
        let mut session = Session {
            side: self,
            port,
            receiver,
            target,
            counter: 0,
            watchdog: Watchdog::new(self.options.watchdog, self.joints, self.hello.cycle, q_des),
            mode: RobotMode::Waiting,
            servo: [0; JOINTS],
            qd: [0.0; JOINTS],
            sent_reading: None,
            sent_at: Instant::now(),
            round_trip_us: 0,
            stats: SessionStats::default(),
            heard: Instant::now(),
            shown,
        };
        let end = session.run(stop)?;
        Ok((end, session.stats))
    }
}

/// What the read of one cycle brought.
enum Answer {
    Command(Command),
    Nothing,
    End(SessionEnd),
}

impl Session<'_> {
    fn cycle(&self) -> Duration {
        Duration::from_secs_f64(self.side.hello.cycle)
    }

    fn run(&mut self, stop: &AtomicBool) -> io::Result<SessionEnd> {
        let started = Instant::now();
        let mut tick = started;
        self.send_state()?;
        loop {
            if stop.load(Ordering::Relaxed) {
                // the host hears it at once, not by the silence; the line
                // stays up a moment, for a pty's hang-up would overtake it
                let _ = send(self.port, self.counter, &Message::Bye);
                std::thread::sleep(BYE_LINGER);
                return Ok(SessionEnd::Stopped);
            }
            tick += self.cycle();
            let answer = self.read_answer(tick)?;
            if self.side.options.clock == Clock::Robot || self.mode == RobotMode::Waiting {
                // the robot's clock: the next cycle starts on its tick
                let now = Instant::now();
                if tick > now {
                    std::thread::sleep(tick - now);
                } else if now - tick > self.cycle() / 2 {
                    // behind its clock (the robot side or the line stalled):
                    // the clock starts again from now, never a burst of
                    // cycles the host could not answer in time
                    tick = now;
                    self.stats.overruns += 1;
                }
            } else {
                tick = Instant::now();
            }
            let command = match answer {
                Answer::End(end) => return Ok(end),
                Answer::Command(c) => Some(c),
                Answer::Nothing => None,
            };
            if self.mode == RobotMode::Waiting {
                if command.is_none() {
                    if started.elapsed() > self.side.options.engage_timeout {
                        return Ok(SessionEnd::NotEngaged);
                    }
                    self.counter = self.counter.wrapping_add(1);
                    self.send_state()?;
                    continue;
                }
                self.mode = RobotMode::Following;
            }
            if self.mode == RobotMode::Latched && self.heard.elapsed() > self.side.options.silence {
                return Ok(SessionEnd::Silent);
            }
            self.apply(command.as_ref());
            self.counter = self.counter.wrapping_add(1);
            self.send_state()?;
        }
    }

    /// Reads until the answer to the last state arrives (and, on the
    /// robot's clock, no later than `tick`).
    fn read_answer(&mut self, tick: Instant) -> io::Result<Answer> {
        let deadline = match self.side.options.clock {
            // before the first command the robot keeps its own clock
            _ if self.mode == RobotMode::Waiting => tick,
            Clock::Robot => tick,
            // the host's clock: wait for it, but not for ever
            Clock::Host => Instant::now() + self.side.options.silence.max(Duration::from_secs(1)),
        };
        let counter = self.counter;
        // the first command may answer any state of the wait: they are all
        // the pose at rest
        let waiting = self.mode == RobotMode::Waiting;
        let answers = |c: u32| c == counter || waiting && counter.wrapping_sub(c) < u32::MAX / 2;
        let mut answer = Answer::Nothing;
        let mut late = 0;
        let mut damaged = 0;
        self.receiver
            .read_until(self.port, deadline, &mut |incoming| match incoming {
                Incoming::Message(c, Message::Command(command)) if answers(c) => {
                    answer = Answer::Command(command);
                    true
                }
                Incoming::Message(_, Message::Command(_)) => {
                    late += 1;
                    false
                }
                Incoming::Message(_, Message::Bye) => {
                    answer = Answer::End(SessionEnd::Bye);
                    true
                }
                Incoming::Message(_, Message::Hello(_)) => {
                    answer = Answer::End(SessionEnd::NewHello);
                    true
                }
                Incoming::Message(_, Message::State(_)) | Incoming::Damaged => {
                    damaged += 1;
                    false
                }
            })?;
        self.stats.late += late;
        self.stats.damaged += damaged;
        if let Answer::Command(_) = answer {
            self.heard = Instant::now();
            let us = self.sent_at.elapsed().as_micros();
            self.round_trip_us = us.min(u128::from(u16::MAX)) as u16;
        }
        Ok(answer)
    }

    /// One cycle of the target with the command (or what the watchdog makes
    /// of its absence).
    fn apply(&mut self, command: Option<&Command>) {
        let q_des = self.watchdog.cycle(command);
        let following = self.watchdog.mode() == Mode::Following;
        self.mode = match self.watchdog.mode() {
            Mode::Following => RobotMode::Following,
            Mode::Holding => RobotMode::Holding,
            Mode::Stopping => RobotMode::Stopping,
            Mode::Latched => RobotMode::Latched,
        };
        self.stats.latched |= self.mode == RobotMode::Latched;
        match command {
            Some(_) if following => self.stats.commands += 1,
            _ => self.stats.missing += 1,
        }
        let qd = match command {
            Some(c) if following => c.qd_ff,
            _ => self.watchdog.velocity(),
        };
        let t = self.side.hello.cycle;
        let mut set = SetPoints::default();
        for j in 0..JOINTS {
            set.q_des[j] = q_des[j];
            set.qd_des[j] = qd[j];
            set.qdd_des[j] = (qd[j] - self.qd[j]) / t;
        }
        self.qd = qd;
        if self.servo.iter().any(|&s| s == SERVO_DIVERGED) {
            return; // the simulation failed: it runs no more
        }
        match self.target.step(&set) {
            Cycle::Done => {}
            Cycle::Fault(TargetFault::JointLimit { joint, .. }) => {
                self.servo[(joint - 1).min(JOINTS - 1)] = SERVO_LIMIT;
            }
            Cycle::Fault(_) | Cycle::Refused(_) => self.servo = [SERVO_DIVERGED; JOINTS],
        }
        self.stats.cycles += 1;
        if finite(self.target.measurement()) {
            self.shown = *self.target.measurement();
        } else {
            // never a value that is not finite on the wire: the last good
            // state stays
            self.servo = [SERVO_DIVERGED; JOINTS];
        }
    }

    /// Sends the state of the cycle just ended.
    fn send_state(&mut self) -> io::Result<()> {
        let m = &self.shown;
        let mut distances = [0.0; MAX_DISTANCES];
        let n = self.side.hello.distances.min(MAX_DISTANCES as u8);
        distances[..usize::from(n)].copy_from_slice(&m.distances[..usize::from(n)]);
        // the reading: with every new sample, while waiting, and whenever
        // it changed (a robot without a sensor sends its estimate)
        let reading = (m.wrench_sample.is_some()
            || self.mode == RobotMode::Waiting
            || self.sent_reading != Some(m.wrench))
        .then_some(m.wrench);
        if reading.is_some() {
            self.sent_reading = reading;
        }
        let state = State {
            q: m.q_act,
            q_link: m.q_link,
            q_des: m.q_des,
            servo: self.servo,
            mode: self.mode,
            wrench: reading,
            fresh: m.wrench_sample.is_some(),
            round_trip_us: self.round_trip_us,
            saturated: m.wrench_saturated,
            distances,
            distances_len: n,
        };
        // the round trip starts before the write: a robot side swapped out
        // right after it must not hide the host's time
        self.sent_at = Instant::now();
        match send(self.port, self.counter, &Message::State(state)) {
            // the line is full, nobody reads it (a pty whose host is gone):
            // the state is lost, as on a wire, and the watchdog goes on
            Err(e) if e.kind() == io::ErrorKind::TimedOut => {}
            sent => sent?,
        }
        Ok(())
    }
}

/// [`State::servo`]: the joint reached its limit.
pub const SERVO_LIMIT: u8 = 1;
/// [`State::servo`]: the simulation diverged (every joint); it runs no more.
pub const SERVO_DIVERGED: u8 = 2;

/// Whether the simulation's values a state carries are finite (a NaN the
/// force-torque sensor reports is its fault, passed on for the host's
/// supervision).
fn finite(m: &Measurement) -> bool {
    m.q_act
        .iter()
        .chain(&m.q_link)
        .chain(&m.q_des)
        .chain(&m.distances)
        .all(|v| v.is_finite())
        && !m.wrench.iter().any(|v| v.is_infinite())
}
