//! The host side's link monitor: every state frame the robot sends is
//! classified and counted, and past a threshold the link counts as lost.
//!
//! The robot sends one [`State`](super::State) a cycle with its counter.
//! For each cycle the host calls [`Monitor::state`] with the counter of the
//! frame it received, or [`Monitor::nothing`] when none arrived in time, and
//! [`Monitor::damaged`] for every frame that failed its CRC or its message
//! check. A frame with the expected counter is taken; a duplicate or an
//! older frame is dropped and counted; a jump forward counts the frames
//! missed. The link is lost ([`LinkLoss`]) when more than
//! [`MonitorLimits::missing`] cycles in a row bring no usable frame, or more
//! than [`MonitorLimits::damaged_per_second`] damaged frames arrive within a
//! second. The thresholds are documented in `docs/link.md`.

use crate::target::{LinkLoss, LossReason};

/// The monitor's thresholds.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct MonitorLimits {
    /// Cycles in a row without a usable state frame that are tolerated.
    pub missing: u32,
    /// Damaged frames within a second that are tolerated.
    pub damaged_per_second: u32,
}

impl Default for MonitorLimits {
    fn default() -> Self {
        MonitorLimits {
            missing: 5,
            damaged_per_second: 10,
        }
    }
}

/// What became of one received state frame.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Received {
    /// The frame of the expected cycle: use it.
    Next,
    /// The frame of a later cycle, after `missed` lost ones: use it.
    After {
        /// Frames lost before it.
        missed: u32,
    },
    /// A frame seen already: dropped.
    Duplicate,
    /// A frame older than the last one taken: dropped.
    OutOfOrder,
}

/// The counters of a link's life, for the trace and the end of a run.
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default)]
pub struct LinkStats {
    /// State frames taken.
    pub taken: u64,
    /// Cycles in which no usable frame arrived in time.
    pub late: u64,
    /// Frames lost (counter jumps).
    pub missed: u64,
    /// Frames that failed their CRC or message check.
    pub damaged: u64,
    /// Frames received twice.
    pub duplicates: u64,
    /// Frames older than the last one taken.
    pub out_of_order: u64,
}

/// The host side's monitor; see the module documentation.
#[derive(Clone, Debug)]
pub struct Monitor {
    limits: MonitorLimits,
    /// Cycles in a second, for the damaged-frame window.
    per_second: u64,
    cycle_ns: u64,
    cycle: u64,
    last: Option<u32>,
    silent: u32,
    /// Host cycles of the damaged frames in the last second, oldest first.
    damaged_at: [u64; Self::WINDOW],
    damaged_len: usize,
    stats: LinkStats,
    got_this_cycle: bool,
}

impl Monitor {
    const WINDOW: usize = 64;

    /// A monitor for a link of `cycle` seconds a cycle.
    pub fn new(limits: MonitorLimits, cycle: f64) -> Monitor {
        assert!(
            (limits.damaged_per_second as usize) < Self::WINDOW,
            "at most {} damaged frames a second can be counted",
            Self::WINDOW - 1
        );
        Monitor {
            limits,
            per_second: (1.0 / cycle).round().max(1.0) as u64,
            cycle_ns: (cycle * 1e9).round() as u64,
            cycle: 0,
            last: None,
            silent: 0,
            damaged_at: [0; Self::WINDOW],
            damaged_len: 0,
            stats: LinkStats::default(),
            got_this_cycle: false,
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// A state frame with robot counter `counter` arrived in this cycle.
    pub fn state(&mut self, counter: u32) -> Received {
        let received = match self.last {
            None => Received::Next,
            Some(last) if counter == last => Received::Duplicate,
            Some(last) if counter.wrapping_sub(last) > u32::MAX / 2 => Received::OutOfOrder,
            Some(last) if counter == last.wrapping_add(1) => Received::Next,
            Some(last) => Received::After {
                missed: counter.wrapping_sub(last) - 1,
            },
        };
        match received {
            Received::Duplicate => self.stats.duplicates += 1,
            Received::OutOfOrder => self.stats.out_of_order += 1,
            Received::Next | Received::After { .. } => {
                if let Received::After { missed } = received {
                    self.stats.missed += u64::from(missed);
                }
                self.stats.taken += 1;
                self.last = Some(counter);
                self.got_this_cycle = true;
            }
        }
        received
    }

    /// A frame failed its CRC or its message check in this cycle.
    pub fn damaged(&mut self) -> Result<(), LinkLoss> {
        self.stats.damaged += 1;
        let since = self.cycle.saturating_sub(self.per_second);
        let kept = self.damaged_at[..self.damaged_len]
            .iter()
            .position(|&c| c > since)
            .unwrap_or(self.damaged_len);
        self.damaged_at.copy_within(kept..self.damaged_len, 0);
        self.damaged_len -= kept;
        self.damaged_at[self.damaged_len] = self.cycle;
        self.damaged_len += 1;
        if self.damaged_len as u32 > self.limits.damaged_per_second {
            return Err(self.lost(LossReason::Damaged(self.damaged_len as u32)));
        }
        Ok(())
    }

    /// The cycle ends: whether a usable frame came decides if the link is
    /// still up.
    pub fn end_cycle(&mut self) -> Result<(), LinkLoss> {
        let got = std::mem::take(&mut self.got_this_cycle);
        self.cycle += 1;
        if got {
            self.silent = 0;
            return Ok(());
        }
        self.stats.late += 1;
        self.silent += 1;
        if self.silent > self.limits.missing {
            return Err(self.lost(LossReason::Silent(self.silent)));
        }
        Ok(())
    }

    /// No frame at all arrived in this cycle: the same as ending it.
    pub fn nothing(&mut self) -> Result<(), LinkLoss> {
        self.end_cycle()
    }

    /// The link is lost for `reason` now.
    pub fn lost(&self, reason: LossReason) -> LinkLoss {
        LinkLoss {
            reason,
            cycle: self.cycle,
            cycle_ns: self.cycle_ns,
            last_good: self.last,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monitor() -> Monitor {
        Monitor::new(MonitorLimits::default(), 0.002)
    }

    #[test]
    fn frames_are_classified_and_counted() {
        let mut m = monitor();
        assert_eq!(m.state(100), Received::Next);
        m.end_cycle().unwrap();
        assert_eq!(m.state(101), Received::Next);
        assert_eq!(m.state(101), Received::Duplicate);
        m.end_cycle().unwrap();
        assert_eq!(m.state(104), Received::After { missed: 2 });
        assert_eq!(m.state(103), Received::OutOfOrder);
        m.end_cycle().unwrap();
        let s = m.stats();
        assert_eq!(
            (s.taken, s.missed, s.duplicates, s.out_of_order, s.late),
            (3, 2, 1, 1, 0)
        );
        // The counter wraps around without a false alarm.
        let mut m = monitor();
        m.state(u32::MAX);
        assert_eq!(m.state(0), Received::Next);
    }

    #[test]
    fn five_silent_cycles_are_tolerated_and_the_sixth_loses_the_link() {
        let mut m = monitor();
        m.state(7);
        m.end_cycle().unwrap();
        for _ in 0..5 {
            m.nothing().unwrap();
        }
        let lost = m.nothing().unwrap_err();
        assert_eq!(lost.reason, LossReason::Silent(6));
        assert_eq!(lost.last_good, Some(7));
        assert_eq!(
            lost.to_string(),
            "no usable state frame for 6 cycles in a row (host cycle 7, t = 0.014 s; last good frame: robot cycle 7)"
        );
        // A duplicate is no usable frame: it does not keep the link up.
        let mut m = monitor();
        m.state(1);
        m.end_cycle().unwrap();
        for _ in 0..5 {
            m.state(1);
            m.end_cycle().unwrap();
        }
        assert!(m.end_cycle().is_err());
    }

    #[test]
    fn damaged_frames_beyond_ten_a_second_lose_the_link() {
        let mut m = monitor();
        let mut counter = 0;
        // One damaged frame every 120 ms: at most 9 within any second,
        // tolerated for ever; then a second without any.
        for k in 0..5500u32 {
            counter += 1;
            m.state(counter);
            if k % 60 == 0 && k < 5000 {
                m.damaged().unwrap();
            }
            m.end_cycle().unwrap();
        }
        // Eleven within 0.2 s: lost.
        let result = (0..11).try_for_each(|_| {
            counter += 1;
            m.state(counter);
            m.end_cycle()?;
            m.damaged()
        });
        assert!(
            matches!(
                result,
                Err(LinkLoss {
                    reason: LossReason::Damaged(11),
                    ..
                })
            ),
            "{result:?}"
        );
    }
}
