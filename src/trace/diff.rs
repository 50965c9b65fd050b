//! Two traces compared message by message, signal by signal: for every
//! signal that differs, the first and the largest difference (`fprog trace
//! diff`). Within the golden tests' [`Tolerance`] (the same acceptance
//! test, the second trace taking the golden trace's place), or exactly: every
//! float to the last bit (so 0.0 and -0.0 differ), every mode, event and the
//! final outcome, which is what proves that a restructuring changed nothing.

use std::fmt;

use super::channels::{self, AXES, EVENTS, JOINTS, WRENCH};
use super::golden::Tolerance;
use super::meta::FINAL;
use super::reader::Trace;

/// One value that differs.
#[derive(Clone, PartialEq, Debug)]
pub struct Point {
    /// Message number (0-based).
    pub index: usize,
    /// The second trace's time of the message (s).
    pub t: f64,
    /// The first trace's value, as text.
    pub a: String,
    /// The second trace's value, as text.
    pub b: String,
    /// |a - b| for floats.
    pub size: Option<f64>,
}

/// The differences of one signal.
#[derive(Clone, PartialEq, Debug)]
pub struct SignalDiff {
    /// The channel.
    pub channel: &'static str,
    /// The signal (`p_act.z`, `mode.x`, `t`, `text`...).
    pub signal: String,
    /// The first difference.
    pub first: Point,
    /// The largest difference (the first for text).
    pub largest: Point,
    /// How many messages differ in this signal.
    pub count: usize,
}

/// How two traces differ.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Diff {
    /// Channels whose message counts differ: (channel, a, b).
    pub counts: Vec<(&'static str, usize, usize)>,
    /// Signals that differ, in channel and signal order.
    pub signals: Vec<SignalDiff>,
    /// Final-state entries that differ: (key, a, b).
    pub outcome: Vec<(String, String, String)>,
    /// Exact comparison (else within a tolerance).
    pub exact: bool,
    /// Messages compared.
    pub messages: usize,
}

impl Diff {
    /// True when nothing differs.
    pub fn is_same(&self) -> bool {
        self.counts.is_empty() && self.signals.is_empty() && self.outcome.is_empty()
    }
}

fn float_text(v: f64) -> String {
    format!("{v:e}")
}

/// Collects the differences of one signal.
struct Collector {
    channel: &'static str,
    signal: String,
    found: Option<SignalDiff>,
}

impl Collector {
    fn new(channel: &'static str, signal: &str) -> Self {
        Collector {
            channel,
            signal: signal.to_owned(),
            found: None,
        }
    }

    fn add(&mut self, p: Point) {
        match &mut self.found {
            None => {
                self.found = Some(SignalDiff {
                    channel: self.channel,
                    signal: self.signal.clone(),
                    first: p.clone(),
                    largest: p,
                    count: 1,
                })
            }
            Some(d) => {
                d.count += 1;
                if p.size.unwrap_or(0.0) > d.largest.size.unwrap_or(0.0) {
                    d.largest = p;
                }
            }
        }
    }
}

/// Compares the floats of two record sequences signal by signal.
fn floats<R>(
    out: &mut Diff,
    channel: &'static str,
    names: &[&str],
    a: &[R],
    b: &[R],
    values: impl Fn(&R) -> Vec<f64>,
    time: impl Fn(&R) -> f64,
    tol: Option<Tolerance>,
) {
    let mut all: Vec<&str> = vec!["t"];
    all.extend_from_slice(names);
    let mut collectors: Vec<Collector> = all.iter().map(|n| Collector::new(channel, n)).collect();
    for (index, (ra, rb)) in a.iter().zip(b).enumerate() {
        let mut va = vec![time(ra)];
        va.extend(values(ra));
        let mut vb = vec![time(rb)];
        vb.extend(values(rb));
        for (k, (x, y)) in va.iter().zip(&vb).enumerate() {
            let same = match tol {
                None => x.to_bits() == y.to_bits(),
                Some(t) => t.accepts(*x, *y),
            };
            if !same {
                collectors[k].add(Point {
                    index,
                    t: time(rb),
                    a: float_text(*x),
                    b: float_text(*y),
                    size: Some((x - y).abs()),
                });
            }
        }
    }
    out.messages += a.len().min(b.len());
    out.signals
        .extend(collectors.into_iter().filter_map(|c| c.found));
}

/// Compares `a` with `b`: exactly with `tol` `None`, else within `tol`
/// (`b` in the golden trace's place).
pub fn diff(a: &Trace, b: &Trace, tol: Option<Tolerance>) -> Diff {
    let mut out = Diff {
        exact: tol.is_none(),
        ..Diff::default()
    };
    for (channel, na, nb) in [
        (AXES, a.axes.len(), b.axes.len()),
        (JOINTS, a.joints.len(), b.joints.len()),
        (WRENCH, a.wrench.len(), b.wrench.len()),
        (EVENTS, a.events.len(), b.events.len()),
    ] {
        if na != nb {
            out.counts.push((channel, na, nb));
        }
    }
    let mut modes: Vec<Collector> = channels::MODE_SIGNALS
        .iter()
        .map(|n| Collector::new(AXES, n))
        .collect();
    for (index, (ra, rb)) in a.axes.iter().zip(&b.axes).enumerate() {
        for (axis, c) in modes.iter_mut().enumerate() {
            if ra.mode[axis] != rb.mode[axis] {
                c.add(Point {
                    index,
                    t: rb.t,
                    a: ra.mode[axis].name().into(),
                    b: rb.mode[axis].name().into(),
                    size: None,
                });
            }
        }
    }
    out.signals
        .extend(modes.into_iter().filter_map(|c| c.found));
    let axes = |r: &super::AxesRecord| channels::axes_values(r).to_vec();
    floats(
        &mut out,
        AXES,
        &channels::AXES_SIGNALS,
        &a.axes,
        &b.axes,
        axes,
        |r| r.t,
        tol,
    );
    let joints = |r: &super::JointsRecord| channels::joints_values(r).to_vec();
    let names = &channels::JOINTS_SIGNALS;
    floats(
        &mut out,
        JOINTS,
        names,
        &a.joints,
        &b.joints,
        joints,
        |r| r.t,
        tol,
    );
    let wrench = |r: &super::WrenchRecord| channels::wrench_values(r).to_vec();
    let names = &channels::WRENCH_SIGNALS;
    floats(
        &mut out,
        WRENCH,
        names,
        &a.wrench,
        &b.wrench,
        wrench,
        |r| r.t,
        tol,
    );
    events(&mut out, a, b, tol);
    outcome(&mut out, a, b, tol);
    out
}

fn events(out: &mut Diff, a: &Trace, b: &Trace, tol: Option<Tolerance>) {
    let none = |_: &super::EventRecord| Vec::new();
    floats(out, EVENTS, &[], &a.events, &b.events, none, |r| r.t, tol);
    let mut lines = Collector::new(EVENTS, "line");
    let mut texts = Collector::new(EVENTS, "text");
    for (index, (ea, eb)) in a.events.iter().zip(&b.events).enumerate() {
        let point = |x: String, y: String| Point {
            index,
            t: eb.t,
            a: x,
            b: y,
            size: None,
        };
        if ea.line != eb.line {
            lines.add(point(ea.line.to_string(), eb.line.to_string()));
        }
        if ea.text != eb.text {
            texts.add(point(format!("{:?}", ea.text), format!("{:?}", eb.text)));
        }
    }
    out.signals
        .extend([lines, texts].into_iter().filter_map(|c| c.found));
}

/// The final state: its outcome always, its time and p_act as floats.
fn outcome(out: &mut Diff, a: &Trace, b: &Trace, tol: Option<Tolerance>) {
    let empty = Default::default();
    let fa = a.metadata.get(FINAL).unwrap_or(&empty);
    let fb = b.metadata.get(FINAL).unwrap_or(&empty);
    let keys: std::collections::BTreeSet<&String> = fa.keys().chain(fb.keys()).collect();
    for key in keys {
        let (x, y) = (fa.get(key), fb.get(key));
        let same = match (x, y, tol) {
            (Some(x), Some(y), Some(t)) => x == y || numbers_close(x, y, t),
            (x, y, _) => x == y,
        };
        if !same {
            let text = |v: Option<&String>| v.map_or("(none)".to_owned(), Clone::clone);
            out.outcome.push((key.clone(), text(x), text(y)));
        }
    }
}

/// Whether two texts hold the same count of numbers, each within `t`.
fn numbers_close(x: &str, y: &str, t: Tolerance) -> bool {
    let numbers = |s: &str| -> Option<Vec<f64>> {
        s.split(|c: char| c == ',' || c == '[' || c == ']' || c.is_whitespace())
            .filter(|p| !p.is_empty())
            .map(|p| p.parse().ok())
            .collect()
    };
    match (numbers(x), numbers(y)) {
        (Some(a), Some(b)) => {
            a.len() == b.len() && a.iter().zip(&b).all(|(a, b)| t.accepts(*a, *b))
        }
        _ => false,
    }
}

impl fmt::Display for Diff {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let how = if self.exact {
            "exactly (every bit)"
        } else {
            "within tolerance"
        };
        if self.is_same() {
            return writeln!(f, "same {how}: {} messages compared", self.messages);
        }
        for (channel, a, b) in &self.counts {
            writeln!(f, "{channel}: {a} messages against {b}")?;
        }
        for d in &self.signals {
            // the time to the nanosecond: a sum of cycles, not 0.10200000000000001
            let at = |p: &Point| {
                format!(
                    "t = {} s (message {}): {} against {}",
                    (p.t * 1e9).round() / 1e9,
                    p.index,
                    p.a,
                    p.b
                )
            };
            writeln!(f, "{} {}: {} messages differ", d.channel, d.signal, d.count)?;
            writeln!(f, "    first   at {}", at(&d.first))?;
            if let Some(size) = d.largest.size {
                writeln!(f, "    largest at {}, by {size:e}", at(&d.largest))?;
            }
        }
        for (key, a, b) in &self.outcome {
            writeln!(f, "final {key}: {a} against {b}")?;
        }
        let beyond = if self.exact {
            "compared bit for bit"
        } else {
            "beyond tolerance"
        };
        writeln!(
            f,
            "differ ({beyond}): {} signals, {} channels with other message counts, {} final entries",
            self.signals.len(),
            self.counts.len(),
            self.outcome.len()
        )
    }
}
