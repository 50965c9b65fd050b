//! The interpreter's side of the supervision ([`crate::runtime::supervise`]):
//! an alarm becomes a diagnostic that says what happened, where and when;
//! a tolerated dropout and an injected fault become events of the trace.

use crate::diag::code;
use crate::runtime::supervise::{Alarm, Note};

impl super::Interpreter<'_> {
    /// The diagnostic of a supervision alarm at `span`.
    pub(super) fn alarm_error(&self, alarm: Alarm, span: crate::syntax::span::Span) -> super::Stop {
        use crate::units::{Dim, Quantity};
        let t = self.time();
        let show = |v: f64, d: Dim| Quantity::new(v, d).to_string();
        let (message, help) = match alarm {
            Alarm::SensorTimeout { gap, timeout } => (
                format!("the force-torque sensor timed out at t = {t:.3} s: no new sample for {}, beyond its timeout of {}", show(gap, Dim::TIME), show(timeout, Dim::TIME)),
                "the sensor or its link failed; if its samples may come so late, declare a longer `timeout:` on the sensor".to_string(),
            ),
            Alarm::SensorNan { channel } => (
                format!("the force-torque sensor's sample at t = {t:.3} s has a {} that is not a number; it never reached the controller", CHANNELS[channel]),
                "the sensor or its link failed".to_string(),
            ),
            Alarm::SensorStuck { duration, force } => (
                format!("the force-torque sensor's reading froze at t = {t:.3} s: the same sample ({}) for {}, beyond its timeout; a noisy sensor in contact never repeats a sample", show(force, Dim::FORCE), show(duration, Dim::TIME)),
                "the sensor or its link failed; a sensor declared with `noise:` is watched for this".to_string(),
            ),
            Alarm::FollowingError { joint, value, limit } => {
                let arm = self.machine.as_ref().is_some_and(|m| m.true_rotations);
                let (what, dim) = match joint {
                    None => ("the tool's position".to_string(), Dim::LENGTH),
                    Some(j) if arm => (format!("joint {j}"), Dim::ANGLE),
                    Some(j) => (format!("coordinate {}", crate::control::AXES[j - 1]), Dim::ANGLE),
                };
                let param = if joint.is_some() { "joint_following_error" } else { "following_error" };
                (
                    format!("the following error of {what} reached {} at t = {t:.3} s, beyond its bound of {}", show(value, dim), show(limit, dim)),
                    format!("a drive, a brake or a collision holds the robot back, or it was asked to move faster than it follows; declare `{param}:` on the robot to change the bound"),
                )
            }
            Alarm::Floor { z, floor } => (
                format!("the tool tip went down to z = {} at t = {t:.3} s, below the workspace floor at {}", show(z, Dim::LENGTH), show(floor, Dim::LENGTH)),
                "the floor is the robot's mounting surface unless `manutec_r2(floor: ...)` declares another".to_string(),
            ),
            Alarm::Oscillation { axis, reversals, duration } => self.oscillation_text(axis, reversals, duration),
        };
        super::Stop::Error(Box::new(
            crate::diag::Diag::error(crate::diag::Kind::Runtime, code::FAULT, span, message)
                .with_label("the robot was halted here")
                .with_help(help),
        ))
    }

    fn oscillation_text(&self, axis: usize, reversals: u32, duration: f64) -> (String, String) {
        use crate::units::{Dim, Quantity};
        let t = self.time();
        let rot = axis >= 3;
        let task = self
            .active_task()
            .map_or(String::new(), |n| format!(" of task `{n}`"));
        // only a force or impedance axis oscillates: it has a stiffness
        let settings = self.machine.as_ref().map(|m| m.core.settings(axis));
        let v_max = settings.map(|s| s.v_max);
        let stiffness = settings
            .and_then(|s| s.mode.loop_params())
            .and_then(|p| p.contact.stiffness());
        let v_dim = if rot {
            Dim::ANGULAR_VELOCITY
        } else {
            Dim::VELOCITY
        };
        let k_unit = if rot { "Nm/rad" } else { "N/m" };
        let limit = v_max.map_or(String::new(), |v| {
            format!(" of {}", Quantity::new(v, v_dim))
        });
        let assumed = stiffness.map_or(String::new(), |k| format!(" ({k:e} {k_unit})"));
        (
            format!(
                "axis {}{task} oscillates at t = {t:.3} s: its correction hit the speed limit{limit} back and forth {reversals} times in {}",
                crate::control::AXES[axis],
                Quantity::new(duration, Dim::TIME)
            ),
            format!(
                "the assumed contact stiffness{assumed} is likely far from the real one: identify the contact's stiffness and declare it in `stiffness:`"
            ),
        )
    }

    /// The event of a tolerated anomaly.
    pub(super) fn note_event(&mut self, note: Note) {
        let Note::DropoutTolerated { gap } = note;
        let text = format!(
            "force-torque sensor: samples resumed after {:.1} ms without (tolerated, timeout {:.1} ms)",
            gap * 1e3,
            self.machine.as_ref().map_or(0.0, |m| m.supervisor.bounds.sensor_timeout) * 1e3
        );
        let span = self.current;
        self.event(span, &text);
    }

    /// The events of what happened on the target's side in the last cycle
    /// (an injected fault starting), as the target tells them.
    pub(super) fn target_notices(&mut self) {
        let Some(m) = self.machine.as_mut() else {
            return;
        };
        let t = m.time();
        let (observer, sources, span) = (&mut self.observer, &self.sources, self.current);
        // the line only when there is a notice: this runs every cycle
        m.target
            .notices(&mut |text| observer.event(t, super::line_of(sources, span), text));
    }
}

/// The channels of a wrench sample, for messages.
const CHANNELS: [&str; 6] = [
    "x force", "y force", "z force", "x torque", "y torque", "z torque",
];
