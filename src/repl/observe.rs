//! What the REPL's interpreter reports its cycles to: a window of the most
//! recent seconds kept in memory (for `:plot`) and, between `:trace start`
//! and `:trace stop`, an MCAP recorder.
//!
//! Invariants: the window never holds records older than [`Recent::window`]
//! seconds before the newest one; its buffers are reserved when it is made and
//! stop growing once the window is full, so a cycle does not allocate after
//! that; it never blocks (the REPL's real-time mode paces the simulated
//! target itself: `target::Paced`). The observer and the REPL share the
//! state through an `Rc<RefCell>`;
//! the interpreter only borrows it inside a cycle, the REPL only between
//! inputs.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;

use crate::interp::Observer;
use crate::trace::{self, AxesRecord, EventRecord, JointsRecord, Recorder, WrenchRecord};

/// The recent cycles and the trace being recorded, if any.
#[derive(Debug)]
pub struct Recent {
    /// How many seconds of cycles are kept for `:plot`.
    pub window: f64,
    axes: VecDeque<AxesRecord>,
    joints: VecDeque<JointsRecord>,
    wrench: VecDeque<WrenchRecord>,
    events: VecDeque<EventRecord>,
    /// The recorder of `:trace start`, until `:trace stop`.
    pub recorder: Option<Recorder>,
    /// The first error the recorder reported since it started.
    pub trace_error: Option<String>,
}

/// The shared handle the REPL keeps and the observer writes through.
pub type Shared = Rc<RefCell<Recent>>;

/// Records reserved up front: ten seconds at a 2 ms cycle.
const RESERVED: usize = 5_000;

impl Recent {
    /// An empty window of `window` seconds, no trace.
    pub fn new(window: f64) -> Recent {
        Recent {
            window,
            axes: VecDeque::with_capacity(RESERVED),
            joints: VecDeque::with_capacity(RESERVED),
            wrench: VecDeque::with_capacity(RESERVED),
            events: VecDeque::with_capacity(64),
            recorder: None,
            trace_error: None,
        }
    }

    /// The window as a [`trace::Trace`] (for [`trace::plot`]); `None` when
    /// nothing has moved yet.
    pub fn snapshot(&self) -> Option<trace::Trace> {
        if self.axes.is_empty() {
            return None;
        }
        Some(trace::Trace {
            axes: self.axes.iter().copied().collect(),
            joints: self.joints.iter().copied().collect(),
            wrench: self.wrench.iter().copied().collect(),
            events: self.events.iter().cloned().collect(),
            ..Default::default()
        })
    }

    fn forget_before(&mut self, t: f64) {
        let old = t - self.window;
        while self.axes.front().is_some_and(|r| r.t < old) {
            self.axes.pop_front();
        }
        while self.joints.front().is_some_and(|r| r.t < old) {
            self.joints.pop_front();
        }
        while self.wrench.front().is_some_and(|r| r.t < old) {
            self.wrench.pop_front();
        }
        while self.events.front().is_some_and(|r| r.t < old) {
            self.events.pop_front();
        }
    }

    fn record(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), trace::TraceError> {
        match &mut self.recorder {
            Some(r) => r.cycle(axes, joints, wrench),
            None => Ok(()),
        }
    }
}

/// The observer handed to the interpreter: writes into the shared state.
pub struct ReplObserver(pub Shared);

impl Observer for ReplObserver {
    fn cycle(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        let mut recent = self.0.borrow_mut();
        recent.forget_before(axes.t);
        recent.axes.push_back(*axes);
        recent.joints.push_back(*joints);
        if let Some(w) = wrench {
            recent.wrench.push_back(*w);
        }
        if let Err(e) = recent.record(axes, joints, wrench) {
            // a trace that cannot keep up stops recording; the robot goes on
            recent.recorder = None;
            recent.trace_error.get_or_insert_with(|| e.to_string());
        }
        Ok(())
    }

    fn event(&mut self, t: f64, line: u32, text: &str) {
        let mut recent = self.0.borrow_mut();
        recent.events.push_back(EventRecord {
            t,
            line,
            text: text.to_string(),
        });
        if let Some(r) = &mut recent.recorder {
            // an event that cannot be queued shows up as an error at the next cycle
            let _ = r.event(t, line, text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes_at(t: f64) -> AxesRecord {
        AxesRecord {
            t,
            ..Default::default()
        }
    }

    #[test]
    fn keeps_only_the_window() {
        let shared: Shared = Rc::new(RefCell::new(Recent::new(1.0)));
        let mut obs = ReplObserver(shared.clone());
        for i in 0..2000 {
            let t = i as f64 * 0.002;
            obs.cycle(
                &axes_at(t),
                &JointsRecord {
                    t,
                    ..Default::default()
                },
                None,
            )
            .unwrap();
        }
        let trace = shared.borrow().snapshot().unwrap();
        let first = trace.axes.first().unwrap().t;
        let last = trace.axes.last().unwrap().t;
        assert!((last - 3.998).abs() < 1e-9);
        assert!(last - first <= 1.0 + 1e-9, "kept {first}..{last}");
        assert!(last - first > 0.99, "kept {first}..{last}");
    }

    #[test]
    fn nothing_moved_no_snapshot() {
        assert!(Recent::new(5.0).snapshot().is_none());
    }
}
