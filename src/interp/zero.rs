//! `zero S [over T] [forced]`: the tare of the wrist sensor.
//!
//! The robot goes on doing what it does (the active task's controllers run,
//! the plan holds) while the sensor's samples over the window are averaged:
//! the compensated reading, turned into the sensor's axes with the measured
//! orientation at each sample. The mean is added to the tare, which later
//! readings lose (in the sensor's axes, so it turns with the wrist as a
//! gauge offset does).
//!
//! Whether the tool is in contact is decided only from what a controller
//! knows, the measured and compensated force: the zeroing is refused when
//! the mean force over the window, or the spread of any of its components
//! (largest less smallest sample: a contact that is not steady), exceeds the
//! sensor's `contact_threshold` (default 2 N). `forced` tares anyway. A
//! refusal is a runtime error: the robot is halted bumplessly.

use super::{Exec, Interpreter, Stop};
use crate::control::Six;
use crate::diag::code;
use crate::diag::{Diag, Kind};
use crate::syntax::ast::{Expr, Ident};
use crate::syntax::span::Span;
use crate::units::{Dim, Quantity};

/// The window of `zero` without `over` (s): fourteen samples of the
/// SCHUNK sensor at its 7 ms.
pub(super) const DEFAULT_WINDOW: f64 = 0.1;

/// The longest averaging window (s): a tare taken over more than a minute
/// would average the sensor's drift, not its offset.
pub(super) const MAX_WINDOW: f64 = 60.0;

/// What the window saw.
struct Window {
    /// Sum of the samples in the sensor's axes (N, Nm).
    sum: Six,
    /// Smallest and largest force component, sensor axes (N).
    low: [f64; 3],
    high: [f64; 3],
    samples: u32,
}

impl Window {
    fn new() -> Window {
        Window {
            sum: [0.0; 6],
            low: [f64::INFINITY; 3],
            high: [f64::NEG_INFINITY; 3],
            samples: 0,
        }
    }

    fn add(&mut self, w: &Six) {
        for (s, v) in self.sum.iter_mut().zip(w) {
            *s += v;
        }
        for ((low, high), v) in self.low.iter_mut().zip(&mut self.high).zip(w) {
            *low = low.min(*v);
            *high = high.max(*v);
        }
        self.samples += 1;
    }

    fn mean(&self) -> Six {
        let n = f64::from(self.samples.max(1));
        self.sum.map(|s| s / n)
    }

    /// Largest spread of a force component (N).
    fn spread(&self) -> f64 {
        (0..3)
            .map(|i| self.high[i] - self.low[i])
            .fold(0.0, f64::max)
    }
}

impl Interpreter<'_> {
    /// Runs `zero`; see the module's documentation.
    pub(super) fn zero(
        &mut self,
        sensor: &Ident,
        window: Option<&Expr>,
        forced: bool,
        span: Span,
    ) -> Exec<()> {
        self.ensure_machine(span)?;
        let window = match window {
            Some(e) => self.quantity(e)?.value,
            None => DEFAULT_WINDOW,
        };
        if !(window > 0.0 && window <= MAX_WINDOW) {
            return Err(Stop::error(
                span,
                format!(
                    "the window of `zero` must be positive and at most {MAX_WINDOW} s, not {window} s"
                ),
            ));
        }
        let seen = self.sample_window(sensor, window, span)?;
        let mean = seen.mean();
        let force = (mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]).sqrt();
        let spread = seen.spread();
        let threshold = self
            .decls
            .contact_threshold
            .unwrap_or(super::setup::CONTACT_THRESHOLD);
        if !forced && (force > threshold || spread > threshold) {
            return Err(in_contact(sensor, &seen, force, spread, threshold, span));
        }
        let m = self.machine.as_mut().expect("machine built");
        for (t, v) in m.compensation.tare.iter_mut().zip(&mean) {
            *t += v;
        }
        let text = format!(
            "zero {}: tare ({:.3}, {:.3}, {:.3}) N, ({:.4}, {:.4}, {:.4}) Nm from {} samples over {}{}",
            sensor.name,
            mean[0],
            mean[1],
            mean[2],
            mean[3],
            mean[4],
            mean[5],
            seen.samples,
            Quantity::new(window, Dim::TIME),
            if forced { ", forced" } else { "" }
        );
        self.event(span, &text);
        Ok(())
    }

    /// Runs the window's cycles (and more, up to 1 s, until a first
    /// sample), gathering the sensor's samples in its axes.
    fn sample_window(&mut self, sensor: &Ident, window: f64, span: Span) -> Exec<Window> {
        let cycle = self.machine.as_ref().expect("machine built").target.cycle();
        let cycles = (window / cycle - 1e-9).ceil().max(1.0) as u64;
        // a window shorter than the sensor's period waits for one sample
        let most = cycles.saturating_add((1.0 / cycle) as u64);
        let mut seen = Window::new();
        let mut run = 0;
        while run < cycles || seen.samples == 0 {
            if run >= most {
                return Err(Stop::error(
                    span,
                    format!("`{}` gave no sample within 1 s", sensor.name),
                ));
            }
            self.cycle_once()?;
            run += 1;
            let m = self.machine.as_ref().expect("machine built");
            if m.target.measurement().wrench_sample.is_some() {
                seen.add(&to_sensor_axes(&m.wrench(), &m.sensor_rotation()));
            }
        }
        Ok(seen)
    }
}

/// A `zero` refused: the mean force or the spread of the window's samples
/// is above the contact threshold.
fn in_contact(
    sensor: &Ident,
    seen: &Window,
    force: f64,
    spread: f64,
    threshold: f64,
    span: Span,
) -> Stop {
    let newtons = |v: f64| Quantity::new(v, Dim::FORCE).to_string();
    let why = if force > threshold {
        format!("the mean force is {}", newtons(force))
    } else {
        format!("the force varies by {}", newtons(spread))
    };
    let message = format!(
        "`zero {}` refused: the tool seems to be in contact ({why} over {} samples, above the contact threshold of {})",
        sensor.name,
        seen.samples,
        newtons(threshold)
    );
    let help = format!(
        "move the tool clear of contact and hold it still first; declare the tool's weight on the sensor (`tool_mass`, `tool_com`) so it is not taken for a contact; or write `zero {} forced` to tare anyway",
        sensor.name
    );
    Stop::Error(Box::new(
        Diag::error(Kind::Runtime, code::ZERO, span, message)
            .with_label("refused here; the robot was halted")
            .with_help(help),
    ))
}

/// A wrench in base turned into the sensor's axes.
fn to_sensor_axes(w: &Six, rotation: &nalgebra::Matrix3<f64>) -> Six {
    let rt = rotation.transpose();
    let f = rt * nalgebra::Vector3::new(w[0], w[1], w[2]);
    let t = rt * nalgebra::Vector3::new(w[3], w[4], w[5]);
    [f[0], f[1], f[2], t[0], t[1], t[2]]
}
