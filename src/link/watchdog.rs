//! The robot side's watchdog: what the joint set points do when the host's
//! answer is missing, late or out of bounds.
//!
//! Every cycle the robot side calls [`Watchdog::cycle`] with the host's
//! command for this cycle, if one arrived in time, and sends the set points
//! it returns to the joint servos. The rules (thresholds in
//! [`WatchdogLimits`], documented in `docs/link.md`):
//!
//! - **A command** is applied, each joint's step bounded by its speed limit
//!   and its change of velocity by its acceleration limit, and kept inside the
//!   joint's range: a wild command moves the arm no faster than it may move.
//! - **One or two missing in a row** ([`WatchdogLimits::hold`]): the set
//!   points go on with a velocity that decays by half each cycle (or by
//!   a·T, where halving would brake harder than the joint may): never
//!   extrapolated at speed.
//! - **More, up to [`WatchdogLimits::latch`] in a row:** the joints ramp to a
//!   stop at their acceleration limits, within their ranges. A command
//!   arriving again resumes from where the ramp is, bounded as above.
//! - **[`WatchdogLimits::latch`] in a row, or more than
//!   [`WatchdogLimits::per_second`] missing within the last second:** a
//!   latched fault. The joints ramp to a stop and stay there; commands are
//!   ignored until [`Watchdog::reset`] (a new handshake).
//!
//! The set point never jumps: not to zero, not to a command.

use super::message::{Command, JOINTS};

/// The watchdog's thresholds.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct WatchdogLimits {
    /// Missing commands in a row that are bridged by a decaying hold.
    pub hold: u32,
    /// Missing commands in a row that latch a fault.
    pub latch: u32,
    /// Missing commands within the last second that latch a fault.
    pub per_second: u32,
}

impl Default for WatchdogLimits {
    fn default() -> Self {
        WatchdogLimits {
            hold: 2,
            latch: 10,
            per_second: 25,
        }
    }
}

/// The robot's figures the watchdog bounds set points by.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct JointLimits {
    /// The joint ranges (rad), lower and upper.
    pub ranges: [[f64; 2]; JOINTS],
    /// The joint speed limits (rad/s).
    pub speeds: [f64; JOINTS],
    /// The joint acceleration limits (rad/s²).
    pub accels: [f64; JOINTS],
}

/// What the watchdog is doing.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Mode {
    /// Following the host's commands.
    Following,
    /// Bridging missing commands with a decaying velocity.
    Holding,
    /// Ramping to a stop; a command resumes following.
    Stopping,
    /// A latched fault: stopping, then still, until a new handshake.
    Latched,
}

/// Missing commands within the last second, one bit a cycle.
#[derive(Clone, Debug)]
struct MissWindow {
    bits: [u64; Self::WORDS],
    len: usize,
    at: usize,
    count: u32,
}

impl MissWindow {
    /// Enough for a second at the shortest cycle, 100 µs.
    const WORDS: usize = 10_000 / 64 + 1;

    fn new(cycles: usize) -> MissWindow {
        MissWindow {
            bits: [0; Self::WORDS],
            len: cycles.clamp(1, Self::WORDS * 64),
            at: 0,
            count: 0,
        }
    }

    fn push(&mut self, missed: bool) {
        let (word, bit) = (self.at / 64, self.at % 64);
        let old = self.bits[word] >> bit & 1 == 1;
        self.count = self.count + u32::from(missed) - u32::from(old);
        self.bits[word] = self.bits[word] & !(1 << bit) | u64::from(missed) << bit;
        self.at = (self.at + 1) % self.len;
    }
}

/// The robot side's watchdog; see the module documentation.
#[derive(Clone, Debug)]
pub struct Watchdog {
    limits: WatchdogLimits,
    joints: JointLimits,
    cycle: f64,
    q: [f64; JOINTS],
    v: [f64; JOINTS],
    missing: u32,
    window: MissWindow,
    mode: Mode,
}

impl Watchdog {
    /// A watchdog holding the joints at `q` (the measured pose at the
    /// handshake).
    pub fn new(limits: WatchdogLimits, joints: JointLimits, cycle: f64, q: [f64; JOINTS]) -> Self {
        Watchdog {
            limits,
            joints,
            cycle,
            q,
            v: [0.0; JOINTS],
            missing: 0,
            window: MissWindow::new((1.0 / cycle).round() as usize),
            mode: Mode::Following,
        }
    }

    /// A new handshake: following again, from the present set points, at
    /// rest.
    pub fn reset(&mut self) {
        self.v = [0.0; JOINTS];
        self.missing = 0;
        self.window = MissWindow::new(self.window.len);
        self.mode = Mode::Following;
    }

    /// What the watchdog is doing.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The joint velocities of the last cycle's set points (rad/s).
    pub fn velocity(&self) -> [f64; JOINTS] {
        self.v
    }

    /// Missing commands in a row.
    pub fn missing_in_a_row(&self) -> u32 {
        self.missing
    }

    /// One cycle: `command` is the host's set points and feed-forward for
    /// this cycle, if they arrived in time. Returns the joint set points to
    /// send to the servos.
    pub fn cycle(&mut self, command: Option<&Command>) -> [f64; JOINTS] {
        self.window
            .push(command.is_none() && self.mode != Mode::Latched);
        match command {
            Some(command) if self.mode != Mode::Latched => {
                self.missing = 0;
                self.mode = Mode::Following;
                self.follow(command);
            }
            _ => {
                self.missing = self.missing.saturating_add(1);
                if self.mode != Mode::Latched
                    && (self.missing >= self.limits.latch
                        || self.window.count > self.limits.per_second)
                {
                    self.mode = Mode::Latched;
                }
                if self.mode != Mode::Latched {
                    self.mode = if self.missing <= self.limits.hold {
                        Mode::Holding
                    } else {
                        Mode::Stopping
                    };
                }
                match self.mode {
                    Mode::Holding => self.decay(),
                    _ => self.ramp_down(),
                }
            }
        }
        self.q
    }

    /// Moves towards the command, within the speed and acceleration
    /// limits: at its feed-forward velocity plus a correction of the error
    /// no faster than it can be braked to rest within the error. A command
    /// within every limit is taken as it is, to the bit.
    fn follow(&mut self, command: &Command) {
        for j in 0..JOINTS {
            let error = command.q_des[j] - self.q[j];
            let asked = error / self.cycle - command.qd_ff[j];
            let correction = if error >= 0.0 {
                asked.min(self.brake(j, error))
            } else {
                asked.max(-self.brake(j, -error))
            };
            let velocity = command.qd_ff[j] + correction;
            let wanted = velocity.clamp(-self.joints.speeds[j], self.joints.speeds[j]);
            let within = correction == asked && wanted == velocity;
            self.step(j, wanted, within.then_some(command.q_des[j]));
        }
    }

    /// The highest speed from which joint `j` brakes to rest within `d`
    /// ahead (0 for a distance behind), braking by a·T a cycle: from v in
    /// ((n-1)·a·T, n·a·T] it covers T·(n·v - a·T·n(n-1)/2). Each cycle at
    /// this bound is a·T slower than the last and the last lands on `d`.
    fn brake(&self, j: usize, d: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        let (t, dv) = (self.cycle, self.joints.accels[j] * self.cycle);
        let half = 0.5 * dv;
        let estimate = -half + (half * half + 2.0 * self.joints.accels[j] * d).sqrt();
        let n0 = (estimate / dv).ceil().max(1.0);
        [n0 - 1.0, n0, n0 + 1.0]
            .into_iter()
            .filter(|&n| n >= 1.0)
            .map(|n| (n, ((d / t + dv * n * (n - 1.0) / 2.0) / n).min(n * dv)))
            .filter(|&(n, v)| v > (n - 1.0) * dv)
            .map(|(_, v)| v)
            .fold(0.0, f64::max)
    }

    /// Halves the velocity each cycle (within the acceleration limit).
    fn decay(&mut self) {
        for j in 0..JOINTS {
            self.step(j, 0.5 * self.v[j], None);
        }
    }

    /// Brakes at the acceleration limit.
    fn ramp_down(&mut self) {
        for j in 0..JOINTS {
            let dv = self.joints.accels[j] * self.cycle;
            let v = self.v[j] - self.v[j].clamp(-dv, dv);
            self.step(j, v, None);
        }
    }

    /// Moves joint `j` at `v` for one cycle: no faster than it can brake to
    /// rest at its range's end, its change of velocity within a·T, inside
    /// its range. `exact`: where `v` was meant to take it; if no bound
    /// changed `v`, the joint goes there to the bit.
    fn step(&mut self, j: usize, v: f64, exact: Option<f64>) {
        let [lo, hi] = self.joints.ranges[j];
        let dv = self.joints.accels[j] * self.cycle;
        let bounded = v
            .clamp(
                -self.brake(j, self.q[j] - lo),
                self.brake(j, hi - self.q[j]),
            )
            .clamp(self.v[j] - dv, self.v[j] + dv);
        let q = match exact {
            Some(target) if bounded == v && (lo..=hi).contains(&target) => target,
            _ => (self.q[j] + bounded * self.cycle).clamp(lo, hi),
        };
        self.v[j] = (q - self.q[j]) / self.cycle;
        self.q[j] = q;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CYCLE: f64 = 0.002;

    fn joints() -> JointLimits {
        JointLimits {
            ranges: [[-3.0, 3.0]; JOINTS],
            speeds: [3.0, 1.5, 5.0, 3.1, 3.1, 4.1],
            accels: [15.0, 15.0, 15.0, 60.0, 60.0, 60.0],
        }
    }

    fn command(q: f64, v: f64) -> Command {
        Command {
            q_des: [q; JOINTS],
            qd_ff: [v; JOINTS],
        }
    }

    /// A watchdog following a ramp of 1 rad/s on every joint, from rest, for
    /// 0.5 s.
    fn moving() -> (Watchdog, [f64; JOINTS]) {
        let mut w = Watchdog::new(WatchdogLimits::default(), joints(), CYCLE, [0.0; JOINTS]);
        let mut q = [0.0; JOINTS];
        for k in 1..=250 {
            // The plan accelerates at 10 rad/s² to 1 rad/s.
            let t = k as f64 * CYCLE;
            let (p, v) = if t < 0.1 {
                (5.0 * t * t, 10.0 * t)
            } else {
                (t - 0.05, 1.0)
            };
            q = w.cycle(Some(&command(p, v)));
        }
        (w, q)
    }

    #[test]
    fn one_or_two_missing_hold_with_a_decaying_velocity() {
        let (mut w, q0) = moving();
        assert!(q0.iter().all(|q| (q - 0.45).abs() < 1e-3), "{q0:?}");
        let q1 = w.cycle(None);
        let q2 = w.cycle(None);
        assert_eq!(w.mode(), Mode::Holding);
        // The speed halves each cycle, or falls by a·T where halving would
        // brake harder than the joint may: 1 rad/s goes to 0.97 and 0.94 on
        // joint 1 (15 rad/s²).
        for j in 0..JOINTS {
            let a_t = joints().accels[j] * CYCLE;
            let (s1, s2) = ((q1[j] - q0[j]) / CYCLE, (q2[j] - q1[j]) / CYCLE);
            let e1 = (0.5f64).max(1.0 - a_t);
            let e2 = (0.5 * e1).max(e1 - a_t);
            assert!(
                (s1 - e1).abs() < 1e-9 && (s2 - e2).abs() < 1e-9,
                "joint {j}: {s1} {s2}"
            );
        }
        // The host is back: following resumes without a jump.
        let s2 = (q2[0] - q1[0]) / CYCLE;
        let q3 = w.cycle(Some(&command(0.456, 1.0)));
        assert_eq!(w.mode(), Mode::Following);
        assert!(((q3[0] - q2[0]) / CYCLE - s2).abs() <= 15.0 * CYCLE + 1e-9);
    }

    #[test]
    fn a_longer_gap_ramps_to_a_stop_and_ten_latch() {
        let (mut w, _) = moving();
        let mut last = w.cycle(None);
        let mut speeds = Vec::new();
        for _ in 1..9 {
            let q = w.cycle(None);
            speeds.push((q[0] - last[0]) / CYCLE);
            last = q;
        }
        assert_eq!(w.mode(), Mode::Stopping);
        assert!(
            speeds.windows(2).all(|s| s[1] <= s[0] + 1e-12),
            "{speeds:?}"
        );
        w.cycle(None);
        assert_eq!(w.mode(), Mode::Latched);
        // Latched: the ramp goes on to rest, and a command is ignored.
        for _ in 0..100 {
            w.cycle(None);
        }
        let still = w.cycle(None);
        let after = w.cycle(Some(&command(1.0, 0.0)));
        assert_eq!(w.mode(), Mode::Latched);
        assert_eq!(after, still);
        w.reset();
        w.cycle(Some(&command(1.0, 0.0)));
        assert_eq!(w.mode(), Mode::Following);
    }

    #[test]
    fn scattered_misses_beyond_the_rate_latch() {
        let (mut w, _) = moving();
        let target = command(0.45, 0.0);
        // Every fourth answer lost: the 26th miss within a second latches,
        // with never more than one missing in a row.
        let latched = (0..500).find(|k| {
            w.cycle((k % 4 != 0).then_some(&target));
            w.mode() == Mode::Latched
        });
        assert_eq!(latched, Some(100));
        assert_eq!(w.missing_in_a_row(), 1);
    }

    #[test]
    fn a_wild_command_moves_no_faster_than_the_limits_and_stays_in_range() {
        let mut w = Watchdog::new(WatchdogLimits::default(), joints(), CYCLE, [0.0; JOINTS]);
        let mut last = [0.0; JOINTS];
        let mut last_v = [0.0; JOINTS];
        for _ in 0..2000 {
            let q = w.cycle(Some(&command(100.0, 50.0)));
            for j in 0..JOINTS {
                let v = (q[j] - last[j]) / CYCLE;
                assert!(v.abs() <= joints().speeds[j] + 1e-9, "joint {j}: {v} rad/s");
                let dv = (v - last_v[j]).abs();
                assert!(
                    dv <= joints().accels[j] * CYCLE + 1e-9,
                    "joint {j}: {dv} rad/s in a cycle"
                );
                assert!(q[j] <= 3.0);
                last_v[j] = v;
            }
            last = q;
        }
        assert_eq!(last, [3.0; JOINTS]);
    }

    #[test]
    fn a_command_within_the_limits_is_taken_to_the_bit() {
        let mut w = Watchdog::new(WatchdogLimits::default(), joints(), CYCLE, [0.0; JOINTS]);
        // A smooth path from rest, 0.2 rad/s at most: every set point as
        // commanded.
        for k in 1..=500 {
            let t = k as f64 * CYCLE;
            let c = Command {
                q_des: std::array::from_fn(|j| (0.1 + 0.02 * j as f64) * (1.0 - (2.0 * t).cos())),
                qd_ff: std::array::from_fn(|j| (0.2 + 0.04 * j as f64) * (2.0 * t).sin()),
            };
            assert_eq!(w.cycle(Some(&c)), c.q_des, "cycle {k}");
        }
    }
}
