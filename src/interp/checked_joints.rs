//! The joints the path check of a `move lin` solved, kept for the joint
//! interface: the check solves each sample's pose near the joints of the
//! sample before (the first near the plan's joints at the start), which is
//! what the joint interface's plan solves at that sample, so it takes them
//! instead of solving the same pose near the same joints again.
//!
//! Kept are the first samples of the move, at most the bound (by default
//! [`DEFAULT_BOUND`]), in a buffer sized when the move starts and reused by
//! the next, never grown while the move runs: a longer move is solved
//! beyond the bound as before. The joint interface takes a sample's joints
//! only where the pose and the joints it is solved near are bit for bit its
//! own plan's and last joints ([`crate::runtime::joint::Solved`]), so a
//! motion that leaves the checked path (an `until` that stops it, a halt)
//! or a plan whose joints are not those the check started from is solved
//! as before: the set points are bit for bit the same either way.

use crate::control::Six;
use crate::runtime::joint::Solved;

/// Samples kept of one move by default: 8.192 s at a 2 ms cycle; 96 bytes
/// each.
pub const DEFAULT_BOUND: usize = 4096;

/// One checked sample: its pose and the joints solved for it.
#[derive(Clone, Copy, Debug)]
struct Sample {
    pose: Six,
    joints: [f64; 6],
}

/// The joints the running move's check solved, from its first sample on.
#[derive(Clone, Debug)]
pub(super) struct CheckedJoints {
    /// Where the check started: the joints its first sample is solved near.
    start: [f64; 6],
    /// Sample k of the move (1-based) at index k - 1.
    samples: Vec<Sample>,
    /// How many samples this move keeps.
    room: usize,
    /// The most any move keeps.
    bound: usize,
}

impl Default for CheckedJoints {
    fn default() -> CheckedJoints {
        CheckedJoints {
            start: [0.0; 6],
            samples: Vec::new(),
            room: 0,
            bound: DEFAULT_BOUND,
        }
    }
}

impl CheckedJoints {
    /// Keeps at most `bound` samples of a move (0: none, every sample is
    /// solved by the joint interface); from the next move on.
    pub(super) fn set_bound(&mut self, bound: usize) {
        self.bound = bound;
    }

    /// A move whose check starts at the joints `start` and has `samples`
    /// samples: room for them up to the bound, made now (the only
    /// allocation, and none once a move as long has run).
    pub(super) fn begin(&mut self, start: [f64; 6], samples: usize) {
        self.samples.clear();
        self.room = samples.min(self.bound);
        self.samples.reserve(self.room);
        self.start = start;
    }

    /// No move's joints (a move the check does not solve).
    pub(super) fn clear(&mut self) {
        self.samples.clear();
        self.room = 0;
    }

    /// The check solved sample `step` (1-based) of the move's pose `pose`
    /// as `joints`: kept if it is the next sample and there is room.
    pub(super) fn push(&mut self, step: u64, pose: &Six, joints: &[f64; 6]) {
        let next = self.samples.len();
        if next < self.room && step == next as u64 + 1 {
            self.samples.push(Sample {
                pose: *pose,
                joints: *joints,
            });
        }
    }

    /// What the check solved for sample `step` (1-based), if kept.
    pub(super) fn at(&self, step: u64) -> Option<Solved> {
        let k = usize::try_from(step.checked_sub(1)?).ok()?;
        let sample = self.samples.get(k)?;
        let near = match k {
            0 => self.start,
            _ => self.samples[k - 1].joints,
        };
        Some(Solved {
            pose: sample.pose,
            near,
            joints: sample.joints,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(k: u64) -> Six {
        [k as f64, 0.0, 0.0, 0.0, 0.0, 0.0]
    }

    fn joints(k: u64) -> [f64; 6] {
        [0.0, k as f64, 0.0, 0.0, 0.0, 0.0]
    }

    /// Each sample is solved near the one before, the first near the start;
    /// beyond the room, out of order or before a move, nothing is kept.
    #[test]
    fn samples_are_kept_in_order_up_to_the_bound() {
        let mut checked = CheckedJoints::default();
        checked.set_bound(3);
        assert_eq!(checked.at(1), None);
        checked.begin([9.0; 6], 10);
        checked.push(2, &pose(2), &joints(2));
        assert_eq!(checked.at(2), None, "sample 2 before sample 1");
        for k in 1..=5 {
            checked.push(k, &pose(k), &joints(k));
        }
        let first = checked.at(1).expect("kept");
        assert_eq!(
            (first.pose, first.near, first.joints),
            (pose(1), [9.0; 6], joints(1))
        );
        let third = checked.at(3).expect("kept");
        assert_eq!(
            (third.pose, third.near, third.joints),
            (pose(3), joints(2), joints(3))
        );
        assert_eq!(checked.at(4), None, "beyond the bound");
        assert_eq!(checked.at(0), None);
        // the next move starts afresh, with no more room than it has samples
        checked.begin([1.0; 6], 1);
        checked.push(1, &pose(7), &joints(7));
        checked.push(2, &pose(8), &joints(8));
        assert_eq!(checked.at(1).map(|s| s.near), Some([1.0; 6]));
        assert_eq!(checked.at(2), None);
        checked.clear();
        assert_eq!(checked.at(1), None);
    }
}
