//! Loops take time: the pacing of `while`, `repeat` and `for`, the bound on
//! waiting for a condition (`wait until` without `timeout`, and loops that
//! only poll), and the longest duration a statement may ask for.
//!
//! The rule (docs/language.md): a pass of a loop body in which no
//! simulated time passed waits for the next control cycle before the loop
//! goes on, so that readings change between passes and a loop polling a
//! condition is a wait on it. Waiting on a condition, by `wait until` without
//! `timeout` or by such passes in a row, is bounded by the robot's
//! `max_wait` (default [`DEFAULT_MAX_WAIT`]): reaching it is a runtime
//! error at the statement. Without a robot there is no clock to wait on:
//! a loop then has at most [`MAX_PASSES_WITHOUT_ROBOT`] passes.

use super::{Exec, Interpreter, Stop};
use crate::check::builtins::Range;
use crate::diag::code;
use crate::diag::{Diag, Kind};
use crate::syntax::span::Span;
use crate::units::{Dim, Quantity};

/// How long a `wait until` without `timeout`, or a loop whose passes let no
/// time pass, waits by default before it is a runtime error (s): the
/// robot's `max_wait` sets it.
pub use crate::check::builtins::DEFAULT_MAX_WAIT;

pub use crate::check::builtins::MAX_DURATION;

/// The most passes a loop may make when no robot is declared (no clock to
/// wait on): beyond, the loop is a runtime error.
pub const MAX_PASSES_WITHOUT_ROBOT: u64 = 1_000_000;

/// The time-keeping of one running loop.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Pacer {
    /// Cycles run when the current pass began (`None`: no robot built yet).
    pass_began: Option<u64>,
    /// Cycles the loop has waited in a row for passes that let no time pass.
    idle_cycles: u64,
    /// Passes made without a robot.
    passes: u64,
}

impl Interpreter<'_> {
    /// A pacer for a loop about to begin its first pass.
    pub(super) fn pacer(&self) -> Pacer {
        Pacer::default()
    }

    /// Marks the beginning of a pass.
    pub(super) fn pass_begins(&self, pacer: &mut Pacer) {
        pacer.pass_began = self.machine.as_ref().map(|m| m.cycles());
    }

    /// Ends a pass of the loop at `span`: when the body let no simulated
    /// time pass, waits for the next cycle (building the robot if it is
    /// declared and has not moved yet), and refuses to go on once the loop
    /// has waited the robot's `max_wait` in a row.
    pub(super) fn pass_ends(&mut self, pacer: &mut Pacer, span: Span) -> Exec<()> {
        let now = self.machine.as_ref().map(|m| m.cycles());
        if now.is_some() && now != pacer.pass_began {
            pacer.idle_cycles = 0;
            return Ok(());
        }
        let Some(robot) = self.decls.robot else {
            pacer.passes += 1;
            if pacer.passes >= MAX_PASSES_WITHOUT_ROBOT {
                let text = self.statement_text(span);
                return Err(Stop::error(
                    span,
                    format!("the loop `{text}` made {MAX_PASSES_WITHOUT_ROBOT} passes with no robot declared, whose cycles would pace it"),
                )
                .with_help("declare the robot first, or end the loop sooner"));
            }
            return Ok(());
        };
        let waited = pacer.idle_cycles as f64 * robot.cycle;
        if waited >= robot.max_wait - 1e-9 {
            return Err(self.loop_wait_error(span, waited));
        }
        self.ensure_machine(span)?;
        self.current = span;
        self.cycle_once()?;
        pacer.idle_cycles += 1;
        Ok(())
    }

    fn loop_wait_error(&self, span: Span, waited: f64) -> Stop {
        let text = self.statement_text(span);
        Stop::Error(Box::new(
            Diag::error(
                Kind::Runtime,
                code::MAX_WAIT,
                span,
                format!(
                    "the loop `{text}` waited {} at t = {:.3} s with passes that let no time pass: the robot's `max_wait`",
                    Quantity::new(waited, Dim::TIME),
                    self.time()
                ),
            )
            .with_label("each pass of this loop waited one cycle for its readings to change")
            .with_help("a loop whose body lets no time pass waits on its condition: use `wait until ... timeout D else { }`, or raise the robot's `max_wait`"),
        ))
    }

    /// The bound of a `wait until` without `timeout`: the robot's `max_wait`.
    pub(super) fn max_wait(&self) -> f64 {
        self.decls.robot.map_or(DEFAULT_MAX_WAIT, |r| r.max_wait)
    }

    /// Refuses a computed duration outside `range` (a `wait`'s
    /// [`Range::Duration`], a `timeout`'s [`Range::PositiveDuration`]), as
    /// the checker refuses a constant one: a negative or zero one is never
    /// taken as another.
    pub(super) fn check_duration(
        &self,
        what: &str,
        range: Range,
        value: f64,
        span: Span,
    ) -> Exec<()> {
        if value > MAX_DURATION {
            return Err(Stop::error(
                span,
                format!(
                    "{what} of {} is beyond the longest allowed, {LONGEST}",
                    seconds(value),
                ),
            )
            .with_help(
                "split the run into shorter waits in a loop, or check how the duration is computed",
            ));
        }
        if !range.contains(value) {
            return Err(Stop::error(
                span,
                format!(
                    "{what} of {} is out of range: it must be {}",
                    seconds(value),
                    range.describe()
                ),
            )
            .with_help("check how the duration is computed; to wait for a time that may have passed, clamp it, e.g. `max(T - time, 2 ms)`"));
        }
        Ok(())
    }
}

/// [`MAX_DURATION`] in words, for messages.
pub(super) const LONGEST: &str = "1 h (3600 s)";

/// A duration in seconds for a message: `-1 s`, `7200 s`, `1e298 s` (not
/// a count of milliseconds three hundred digits long).
pub(super) fn seconds(value: f64) -> String {
    format!("{} s", crate::units::format_number(value))
}
