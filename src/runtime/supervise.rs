//! Supervision that always watches, in every mode, with or without a task:
//! the force-torque sensor's samples (a timeout, a NaN, a frozen reading),
//! the following error of the tool and of every joint, the arm's workspace
//! floor, and force or impedance axes that bang at their speed limit back
//! and forth (a contact stiffness assumed far from the real one).
//!
//! [`Supervisor::watch`] runs in the control cycle, after the target's step
//! and before the next controller step: it allocates nothing and does no
//! I/O; an [`Alarm`] is turned into a diagnostic by the interpreter, which
//! then halts the robot bumplessly.

use crate::control::{ModeKind, Six, TaskOutput};
use crate::target::Measurement;

/// The bounds the supervision holds the robot to.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Bounds {
    /// Control cycle (s).
    pub cycle: f64,
    /// The force-torque sensor's period (s), if one is declared.
    pub sensor_period: Option<f64>,
    /// Longest time without a new sample (s).
    pub sensor_timeout: f64,
    /// Watch for a frozen reading (the sensor is declared noisy: its
    /// gauges never repeat a sample exactly while in contact).
    pub stuck_watch: bool,
    /// Force above which the tool is in contact (N).
    pub contact_threshold: f64,
    /// Largest distance between the commanded and the actual tool
    /// position (m).
    pub following_error: f64,
    /// Largest difference between a joint's set point and its angle (rad);
    /// on the decoupled plant, of a rotational coordinate.
    pub joint_following_error: f64,
    /// Lowest height of the tool tip in base (m), for the arm.
    pub floor: Option<f64>,
    /// How long a force or impedance axis may bang at its speed limit back
    /// and forth before it halts (s).
    pub oscillation_time: f64,
}

impl Bounds {
    /// Bounds that never trip (a bare lockstep built in a test).
    pub const NONE: Bounds = Bounds {
        cycle: 0.0,
        sensor_period: None,
        sensor_timeout: f64::INFINITY,
        stuck_watch: false,
        contact_threshold: f64::INFINITY,
        following_error: f64::INFINITY,
        joint_following_error: f64::INFINITY,
        floor: None,
        oscillation_time: f64::INFINITY,
    };
}

/// Reversals at the speed limit that make an oscillation, at the least
/// (with a swing of the force of half its set point or more, and at least
/// the contact threshold).
pub const OSCILLATION_REVERSALS: u32 = 4;
/// Longest time between two reversals of one oscillation (s).
const OSCILLATION_GAP: f64 = 0.5;

/// What the supervision found.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Alarm {
    /// No new force-torque sample for `gap` (s), beyond `timeout`.
    SensorTimeout {
        /// Time since the last sample (s).
        gap: f64,
        /// The timeout (s).
        timeout: f64,
    },
    /// A sample with a channel that is not a number (0..6: fx .. tz, base).
    SensorNan {
        /// The channel.
        channel: usize,
    },
    /// The same sample, bit for bit, for `duration` (s) in contact.
    SensorStuck {
        /// How long (s).
        duration: f64,
        /// The force it froze at (N, magnitude).
        force: f64,
    },
    /// A following error beyond its bound: the tool's (`joint` None) or a
    /// joint's (1-based; a coordinate of the decoupled plant).
    FollowingError {
        /// The joint, or `None` for the tool position.
        joint: Option<usize>,
        /// The error (m or rad).
        value: f64,
        /// The bound.
        limit: f64,
    },
    /// The tool tip below the workspace floor.
    Floor {
        /// The tip's height (m).
        z: f64,
        /// The floor (m).
        floor: f64,
    },
    /// A force or impedance axis banging at its speed limit.
    Oscillation {
        /// The axis (0..6).
        axis: usize,
        /// Reversals at the limit.
        reversals: u32,
        /// Since the first (s).
        duration: f64,
    },
}

/// Something tolerated that the trace should show.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Note {
    /// Samples resumed after a gap (s) shorter than the timeout.
    DropoutTolerated {
        /// The gap (s).
        gap: f64,
    },
}

/// One axis's watch for banging at its speed limit.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
struct Bang {
    /// The sign of the last stretch at the limit.
    sign: f64,
    /// Reversals in the present run, and the times of the first and last.
    reversals: u32,
    first: f64,
    last: f64,
    /// The force's range since the run's first reversal.
    f_lo: f64,
    f_hi: f64,
    /// The set point the run is about: a new one starts a new run.
    f_des: f64,
}

/// The supervision's state.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Supervisor {
    /// The bounds.
    pub bounds: Bounds,
    since_sample: f64,
    last_sample: Six,
    same_for: f64,
    bang: [Bang; 6],
    /// The last finite wrench reading: what the controller and the trace
    /// see when a sample is not a number.
    pub good_wrench: Six,
}

impl Supervisor {
    /// A supervisor holding `bounds`, the sensor reading `wrench` at the start.
    pub fn new(bounds: Bounds, wrench: Six) -> Supervisor {
        Supervisor {
            bounds,
            since_sample: 0.0,
            last_sample: wrench,
            same_for: 0.0,
            bang: [Bang::default(); 6],
            good_wrench: if wrench.iter().all(|v| v.is_finite()) {
                wrench
            } else {
                [0.0; 6]
            },
        }
    }

    /// Watches the measurement `m` at time `t` (s) after a cycle whose
    /// controller output was `out` with the axis modes `modes` and speed
    /// limits `v_max`; `arm` is true for a robot with joints;
    /// `contact_force` is the magnitude of the compensated force of a new
    /// sample (N; 0 when not needed).
    #[allow(clippy::too_many_arguments)]
    pub fn watch(
        &mut self,
        m: &Measurement,
        contact_force: f64,
        t: f64,
        out: &TaskOutput,
        modes: &[ModeKind; 6],
        v_max: &Six,
        f_des: &Six,
        arm: bool,
    ) -> (Option<Alarm>, Option<Note>) {
        let (alarm, note) = self.watch_sensor(m, contact_force);
        let alarm = alarm
            .or_else(|| self.watch_following(m, arm))
            .or_else(|| self.watch_floor(m, arm))
            .or_else(|| self.watch_bang(t, out, modes, v_max, f_des));
        (alarm, note)
    }

    fn watch_sensor(&mut self, m: &Measurement, force: f64) -> (Option<Alarm>, Option<Note>) {
        if !crate::target::all_finite(&m.wrench) {
            let channel = m.wrench.iter().position(|v| !v.is_finite());
            return (channel.map(|channel| Alarm::SensorNan { channel }), None);
        }
        self.good_wrench = m.wrench;
        let Some(period) = self.bounds.sensor_period else {
            return (None, None);
        };
        let b = self.bounds;
        self.since_sample += b.cycle;
        let Some(sample) = m.wrench_sample else {
            let alarm =
                (self.since_sample > b.sensor_timeout + 1e-9).then_some(Alarm::SensorTimeout {
                    gap: self.since_sample,
                    timeout: b.sensor_timeout,
                });
            return (alarm, None);
        };
        let gap = self.since_sample;
        self.since_sample = 0.0;
        let note = (gap > 2.0 * period + b.cycle + 1e-9).then_some(Note::DropoutTolerated { gap });
        if b.stuck_watch && sample == self.last_sample && force > b.contact_threshold {
            self.same_for += gap;
        } else {
            self.same_for = 0.0;
        }
        self.last_sample = sample;
        let alarm = (self.same_for > b.sensor_timeout + 1e-9).then_some(Alarm::SensorStuck {
            duration: self.same_for,
            force,
        });
        (alarm, note)
    }

    fn watch_following(&self, m: &Measurement, arm: bool) -> Option<Alarm> {
        let b = &self.bounds;
        let e: f64 = (0..3)
            .map(|i| (m.p_des[i] - m.p_act[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        if e > b.following_error {
            return Some(Alarm::FollowingError {
                joint: None,
                value: e,
                limit: b.following_error,
            });
        }
        let joints = if arm { 0..6 } else { 3..6 };
        joints.into_iter().find_map(|j| {
            let e = (m.q_des[j] - m.q_act[j]).abs();
            (e > b.joint_following_error).then_some(Alarm::FollowingError {
                joint: Some(j + 1),
                value: e,
                limit: b.joint_following_error,
            })
        })
    }

    fn watch_floor(&self, m: &Measurement, arm: bool) -> Option<Alarm> {
        let floor = self.bounds.floor.filter(|_| arm)?;
        (m.p_act[2] < floor).then_some(Alarm::Floor {
            z: m.p_act[2],
            floor,
        })
    }

    fn watch_bang(
        &mut self,
        t: f64,
        out: &TaskOutput,
        modes: &[ModeKind; 6],
        v_max: &Six,
        f_des: &Six,
    ) -> Option<Alarm> {
        let limit = self.bounds.oscillation_time;
        let threshold = self.bounds.contact_threshold;
        for i in 0..6 {
            let bang = &mut self.bang[i];
            if !matches!(modes[i], ModeKind::Force | ModeKind::Impedance) {
                *bang = Bang::default();
                continue;
            }
            if bang.f_des != f_des[i] {
                // a step of the set point: its transient is no oscillation
                *bang = Bang {
                    f_des: f_des[i],
                    ..Bang::default()
                };
            }
            let v = out.v_cor[i];
            let below_limit = v.abs() < 0.99 * v_max[i];
            if below_limit && bang.reversals == 0 {
                // no run of reversals to watch: the range of the force is
                // taken afresh at the first reversal, the gap has nothing
                // to end
                continue;
            }
            if t - bang.last > OSCILLATION_GAP {
                bang.reversals = 0;
            }
            let f = out.f_act[i];
            bang.f_lo = bang.f_lo.min(f);
            bang.f_hi = bang.f_hi.max(f);
            if below_limit {
                continue;
            }
            let sign = v.signum();
            if bang.sign != 0.0 && sign != bang.sign {
                if bang.reversals == 0 {
                    (bang.first, bang.f_lo, bang.f_hi) = (t, f, f);
                }
                bang.reversals += 1;
                bang.last = t;
            }
            bang.sign = sign;
            // a limit cycle of a small part of the set point is the
            // controller's performance (the paper's section 7 shows one);
            // one that swings by half the set point or more bangs the tool
            let swing = bang.f_hi - bang.f_lo;
            let wide = swing > (0.5 * f_des[i].abs()).max(threshold);
            if bang.reversals >= OSCILLATION_REVERSALS && t - bang.first > limit && wide {
                return Some(Alarm::Oscillation {
                    axis: i,
                    reversals: bang.reversals,
                    duration: t - bang.first,
                });
            }
        }
        None
    }
}
