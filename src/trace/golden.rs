//! Golden traces: comparing a run against a stored trace, signal by signal,
//! within a stated tolerance, and (re)writing the stored trace on request.
//!
//! A golden file is an fprog MCAP trace itself (it opens in Foxglove and with
//! `fprog trace`), made small in two ways: the per-cycle channels keep every
//! Nth message (N chosen at bless time so that a channel keeps at most
//! [`GOLDEN_MESSAGES`] messages, plus always the last one), and every float is
//! rounded to [`GOLDEN_DIGITS`] significant digits, which zstd packs well. The
//! full message counts and N are stored in a `fprog.golden` metadata record,
//! so a change in the number of cycles is still caught exactly. Events are
//! kept whole.
//!
//! The default [`Tolerance`] is `abs 1e-9 + rel 1e-6 * |golden|` in SI units:
//! runs are deterministic, so it only has to absorb the golden rounding
//! (at most 5e-10 relative) and a different libm's last-bit differences in
//! `sin`/`exp`, grown by a closed loop over thousands of cycles. It is far
//! below anything with a physical meaning (1 nm / 1 nN absolute, 1 µm per m,
//! 10 µN at 10 N relative).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use super::channels::{self, AXES, EVENTS, JOINTS, WRENCH};
use super::reader::{read, Trace};
use super::recorder::{write_trace, RecorderOptions};
use super::TraceError;

/// The most messages a per-cycle channel keeps in a golden file (plus the last).
pub const GOLDEN_MESSAGES: usize = 250;
/// Significant digits of the floats in a golden file.
pub const GOLDEN_DIGITS: usize = 9;
/// The metadata record of a golden file.
pub const GOLDEN: &str = "fprog.golden";
/// The environment variable that makes [`check_golden`] rewrite golden files.
pub const BLESS_VAR: &str = "FPROG_BLESS";

/// How close a value must be to its golden value: `|a - g| <= abs + rel * |g|`.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Tolerance {
    /// Absolute part, in SI units (m, rad, N, Nm, s).
    pub abs: f64,
    /// Relative part, a fraction of the golden value's magnitude.
    pub rel: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            abs: 1e-9,
            rel: 1e-6,
        }
    }
}

impl Tolerance {
    /// Whether `actual` is within tolerance of `golden`.
    pub fn accepts(&self, actual: f64, golden: f64) -> bool {
        (actual - golden).abs() <= self.bound(golden)
    }

    /// The largest accepted difference from `golden`.
    pub fn bound(&self, golden: f64) -> f64 {
        self.abs + self.rel * golden.abs()
    }
}

/// The first value that differs between a run and its golden trace.
#[derive(Clone, PartialEq, Debug)]
pub struct ValueMismatch {
    /// The channel, e.g. `/fprog/axes`.
    pub channel: &'static str,
    /// The signal, e.g. `p_act.z`, `mode.x`, `text`.
    pub signal: String,
    /// The 0-based message number compared.
    pub index: usize,
    /// The golden message's time (s).
    pub t: f64,
    /// The run's value, as text.
    pub actual: String,
    /// The golden value, as text.
    pub golden: String,
    /// The accepted difference, for floats.
    pub bound: Option<f64>,
}

/// A channel whose message count differs from the golden trace's.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct CountMismatch {
    /// The channel.
    pub channel: &'static str,
    /// Messages in the run.
    pub actual: usize,
    /// Messages in the golden trace.
    pub golden: usize,
}

/// How a run differs from its golden trace.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct Mismatch {
    /// The earliest differing value (ties go to the channel order of the
    /// contract, then to the signal order of the message).
    pub first: Option<Box<ValueMismatch>>,
    /// How many values differ in all.
    pub values: usize,
    /// Channels whose message counts differ.
    pub counts: Vec<CountMismatch>,
    /// Differences of the final state (`fprog.final` entries other than `t`
    /// and `p_act`, which are compared as floats), as (key, actual, golden).
    pub outcome: Vec<(String, String, String)>,
}

impl fmt::Display for Mismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut lines = Vec::new();
        if let Some(v) = &self.first {
            let mut line = format!(
                "{} {} at t = {} s (message {}): actual {}, golden {}",
                v.channel,
                v.signal,
                seconds(v.t),
                v.index,
                v.actual,
                v.golden
            );
            if let (Some(bound), Ok(a), Ok(g)) =
                (v.bound, v.actual.parse::<f64>(), v.golden.parse::<f64>())
            {
                line += &format!(" (difference {:e} > tolerance {:e})", (a - g).abs(), bound);
            }
            if self.values > 1 {
                line += &format!("; {} values differ in all", self.values);
            }
            lines.push(line);
        }
        for c in &self.counts {
            lines.push(format!(
                "{}: {} messages, golden has {}",
                c.channel, c.actual, c.golden
            ));
        }
        for (key, actual, golden) in &self.outcome {
            lines.push(format!("final {key}: actual `{actual}`, golden `{golden}`"));
        }
        if lines.is_empty() {
            lines.push("no difference".to_owned());
        }
        write!(f, "{}", lines.join("\n"))
    }
}

impl std::error::Error for Mismatch {}

/// A time for people: microsecond resolution, no trailing zeros.
fn seconds(t: f64) -> String {
    let text = format!("{t:.6}");
    let text = text.trim_end_matches('0');
    text.strip_suffix('.').unwrap_or(text).to_owned()
}

fn float_text(v: f64) -> String {
    ryu::Buffer::new().format(v).to_owned()
}

/// The float signals of one channel's records.
struct Signals<R> {
    channel: &'static str,
    names: &'static [&'static str],
    time: fn(&R) -> f64,
    values: fn(&R) -> Vec<f64>,
}

/// Compares the float signals of two lists of messages over their common
/// length, counting differences into `out`; returns the first.
fn compare_floats<R>(
    signals: &Signals<R>,
    actual: &[R],
    golden: &[R],
    tol: &Tolerance,
    out: &mut Mismatch,
) -> Option<ValueMismatch> {
    let mut found = None;
    for (index, (a, g)) in actual.iter().zip(golden).enumerate() {
        let (ta, tg) = ((signals.time)(a), (signals.time)(g));
        let values = (signals.values)(a).into_iter().zip((signals.values)(g));
        for (k, (va, vg)) in std::iter::once((ta, tg)).chain(values).enumerate() {
            if tol.accepts(va, vg) {
                continue;
            }
            out.values += 1;
            found.get_or_insert_with(|| ValueMismatch {
                channel: signals.channel,
                signal: match k {
                    0 => "t".to_owned(),
                    _ => signals.names[k - 1].to_owned(),
                },
                index,
                t: tg,
                actual: float_text(va),
                golden: float_text(vg),
                bound: Some(tol.bound(vg)),
            });
        }
    }
    found
}

fn count(out: &mut Mismatch, channel: &'static str, actual: usize, golden: usize) {
    if actual != golden {
        out.counts.push(CountMismatch {
            channel,
            actual,
            golden,
        });
    }
}

/// Compares a run with a golden trace channel by channel, signal by signal
/// (axes: time, mode and every float of every axis; joints; wrench; events'
/// time, line and text; the final outcome), each float within `tol`.
pub fn compare(actual: &Trace, golden: &Trace, tol: &Tolerance) -> Result<(), Mismatch> {
    let mut out = Mismatch::default();
    let mut first = Vec::new();
    count(&mut out, AXES, actual.axes.len(), golden.axes.len());
    count(&mut out, JOINTS, actual.joints.len(), golden.joints.len());
    count(&mut out, WRENCH, actual.wrench.len(), golden.wrench.len());
    count(&mut out, EVENTS, actual.events.len(), golden.events.len());
    first.extend(compare_modes(actual, golden, &mut out));
    first.extend(compare_all_floats(actual, golden, tol, &mut out));
    first.extend(compare_events(actual, golden, &mut out));
    compare_final(actual, golden, tol, &mut out);
    // Earliest in time; a stable sort keeps channel order for ties.
    first.sort_by(|a, b| a.t.total_cmp(&b.t));
    out.first = first.into_iter().next().map(Box::new);
    if out.first.is_none() && out.counts.is_empty() && out.outcome.is_empty() {
        Ok(())
    } else {
        Err(out)
    }
}

/// Compares the axes' modes, counting differences into `out`; returns the
/// first.
fn compare_modes(actual: &Trace, golden: &Trace, out: &mut Mismatch) -> Option<ValueMismatch> {
    let mut mode_found = None;
    for (index, (a, g)) in actual.axes.iter().zip(&golden.axes).enumerate() {
        for axis in 0..6 {
            if a.mode[axis] != g.mode[axis] {
                out.values += 1;
                mode_found.get_or_insert(ValueMismatch {
                    channel: AXES,
                    signal: channels::MODE_SIGNALS[axis].to_owned(),
                    index,
                    t: g.t,
                    actual: a.mode[axis].name().to_owned(),
                    golden: g.mode[axis].name().to_owned(),
                    bound: None,
                });
            }
        }
    }
    mode_found
}

/// Compares the float signals of every channel (the events' time),
/// counting differences into `out`; returns the first of each channel, in
/// channel order.
fn compare_all_floats(
    actual: &Trace,
    golden: &Trace,
    tol: &Tolerance,
    out: &mut Mismatch,
) -> Vec<ValueMismatch> {
    let mut first = Vec::new();
    let axes = Signals {
        channel: AXES,
        names: &channels::AXES_SIGNALS,
        time: |r: &super::AxesRecord| r.t,
        values: |r| channels::axes_values(r).to_vec(),
    };
    let joints = Signals {
        channel: JOINTS,
        names: &channels::JOINTS_SIGNALS,
        time: |r: &super::JointsRecord| r.t,
        values: |r| channels::joints_values(r).to_vec(),
    };
    let wrench = Signals {
        channel: WRENCH,
        names: &channels::WRENCH_SIGNALS,
        time: |r: &super::WrenchRecord| r.t,
        values: |r| channels::wrench_values(r).to_vec(),
    };
    let events = Signals {
        channel: EVENTS,
        names: &[],
        time: |r: &super::EventRecord| r.t,
        values: |_| Vec::new(),
    };
    first.extend(compare_floats(&axes, &actual.axes, &golden.axes, tol, out));
    first.extend(compare_floats(
        &joints,
        &actual.joints,
        &golden.joints,
        tol,
        out,
    ));
    first.extend(compare_floats(
        &wrench,
        &actual.wrench,
        &golden.wrench,
        tol,
        out,
    ));
    first.extend(compare_floats(
        &events,
        &actual.events,
        &golden.events,
        tol,
        out,
    ));
    first
}

/// Compares the events' line and text, counting differences into `out`;
/// returns the first.
fn compare_events(actual: &Trace, golden: &Trace, out: &mut Mismatch) -> Option<ValueMismatch> {
    let mut event_found = None;
    for (index, (a, g)) in actual.events.iter().zip(&golden.events).enumerate() {
        let differing = [
            ("line", a.line.to_string(), g.line.to_string()),
            ("text", a.text.clone(), g.text.clone()),
        ];
        for (signal, va, vg) in differing {
            if va != vg {
                out.values += 1;
                event_found.get_or_insert(ValueMismatch {
                    channel: EVENTS,
                    signal: signal.to_owned(),
                    index,
                    t: g.t,
                    actual: va,
                    golden: vg,
                    bound: None,
                });
            }
        }
    }
    event_found
}

fn compare_final(actual: &Trace, golden: &Trace, tol: &Tolerance, out: &mut Mismatch) {
    let empty = BTreeMap::new();
    let a = actual.metadata.get(super::meta::FINAL).unwrap_or(&empty);
    let g = golden.metadata.get(super::meta::FINAL).unwrap_or(&empty);
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(g.keys()).collect();
    for key in keys {
        let va = a.get(key).map(String::as_str).unwrap_or("");
        let vg = g.get(key).map(String::as_str).unwrap_or("");
        let same = match key.as_str() {
            "t" | "p_act" => floats_close(va, vg, tol),
            _ => va == vg,
        };
        if !same {
            out.outcome
                .push((key.clone(), va.to_owned(), vg.to_owned()));
        }
    }
}

fn floats_close(a: &str, b: &str, tol: &Tolerance) -> bool {
    let parse = |s: &str| -> Option<Vec<f64>> {
        s.trim_matches(['[', ']'])
            .split(',')
            .filter(|p| !p.is_empty())
            .map(|p| p.trim().parse().ok())
            .collect()
    };
    match (parse(a), parse(b)) {
        (Some(x), Some(y)) => {
            x.len() == y.len() && x.iter().zip(&y).all(|(p, q)| tol.accepts(*p, *q))
        }
        _ => a == b,
    }
}

/// An error of [`check_golden`].
#[derive(Debug, thiserror::Error)]
pub enum GoldenError {
    /// No golden file yet.
    #[error(
        "golden trace {path} does not exist; create it (after checking the run is right) \
         with {BLESS_VAR}=1, e.g. `{BLESS_VAR}=1 cargo test --test suite golden::`"
    )]
    Missing {
        /// The golden file.
        path: PathBuf,
    },
    /// The golden file could not be read or written.
    #[error("golden trace {path}: {source}")]
    Trace {
        /// The golden file.
        path: PathBuf,
        /// The cause.
        source: TraceError,
    },
    /// The golden file is cut short or damaged: comparing with what is left
    /// would test a part of the run only.
    #[error(
        "golden trace {path} is damaged ({why}); restore it (`git checkout -- {path}`) \
         or rewrite it with {BLESS_VAR}=1"
    )]
    Damaged {
        /// The golden file.
        path: PathBuf,
        /// What the reader found.
        why: String,
    },
    /// The run differs from the golden trace.
    #[error(
        "run differs from golden trace {path}:\n{mismatch}\n(if the change is intended, \
         rewrite it with {BLESS_VAR}=1 and review the diff)"
    )]
    Differs {
        /// The golden file.
        path: PathBuf,
        /// How.
        mismatch: Mismatch,
    },
}

/// Rounds to [`GOLDEN_DIGITS`] significant digits.
fn round(v: f64) -> f64 {
    format!("{:.*e}", GOLDEN_DIGITS - 1, v).parse().unwrap_or(v)
}

fn keep<R: Copy>(records: &[R], every: usize, map: impl Fn(&R) -> R) -> Vec<R> {
    let last = records.len().saturating_sub(1);
    records
        .iter()
        .enumerate()
        .filter(|(i, _)| i % every == 0 || *i == last)
        .map(|(_, r)| map(r))
        .collect()
}

fn round_all<const N: usize>(a: [f64; N]) -> [f64; N] {
    a.map(round)
}

/// The compact golden form of a run: every `every`th per-cycle message (and
/// the last), floats rounded unless `exact`, and a `fprog.golden` record.
pub fn reduce(trace: &Trace, every: usize, exact: bool) -> Trace {
    let every = every.max(1);
    let r = |v: f64| if exact { v } else { round(v) };
    let mut reduced = Trace {
        metadata: trace.metadata.clone(),
        axes: keep(&trace.axes, every, |a| super::AxesRecord {
            t: r(a.t),
            f_des: if exact { a.f_des } else { round_all(a.f_des) },
            f_act: if exact { a.f_act } else { round_all(a.f_act) },
            p_pln: if exact { a.p_pln } else { round_all(a.p_pln) },
            p_cor: if exact { a.p_cor } else { round_all(a.p_cor) },
            p_des: if exact { a.p_des } else { round_all(a.p_des) },
            p_act: if exact { a.p_act } else { round_all(a.p_act) },
            ..*a
        }),
        joints: keep(&trace.joints, every, |j| super::JointsRecord {
            t: r(j.t),
            q_des: if exact { j.q_des } else { round_all(j.q_des) },
            q_act: if exact { j.q_act } else { round_all(j.q_act) },
        }),
        wrench: keep(&trace.wrench, every, |w| super::WrenchRecord {
            t: r(w.t),
            force: if exact { w.force } else { round_all(w.force) },
            torque: if exact { w.torque } else { round_all(w.torque) },
        }),
        events: trace.events.clone(),
        link: Vec::new(),
        truncated: None,
    };
    reduced.metadata.insert(
        GOLDEN.to_owned(),
        BTreeMap::from([
            ("every".to_owned(), every.to_string()),
            ("axes".to_owned(), trace.axes.len().to_string()),
            ("joints".to_owned(), trace.joints.len().to_string()),
            ("wrench".to_owned(), trace.wrench.len().to_string()),
        ]),
    );
    reduced
}

/// Writes the golden file of a run (see the module doc for its form).
pub fn bless(actual: &Trace, golden_path: &Path) -> Result<(), GoldenError> {
    let longest = actual
        .axes
        .len()
        .max(actual.joints.len())
        .max(actual.wrench.len());
    let every = longest.div_ceil(GOLDEN_MESSAGES).max(1);
    let err = |source| GoldenError::Trace {
        path: golden_path.to_owned(),
        source,
    };
    if let Some(dir) = golden_path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| {
            err(TraceError::Io {
                path: dir.to_owned(),
                source,
            })
        })?;
    }
    // Checked in: compressed hard (zstd 19), once per bless.
    let options = RecorderOptions {
        compression: super::Compression::Zstd(19),
        ..RecorderOptions::default()
    };
    write_trace(&reduce(actual, every, false), golden_path, options).map_err(err)?;
    Ok(())
}

/// Compares a run with the golden file at `golden_path` using the default
/// [`Tolerance`]; with `FPROG_BLESS=1` in the environment, rewrites the
/// golden file from the run instead.
pub fn check_golden(actual: &Trace, golden_path: &Path) -> Result<(), GoldenError> {
    check_or_bless(actual, golden_path, bless_requested())
}

/// Whether the environment asks for golden files to be rewritten
/// (`FPROG_BLESS=1`).
pub fn bless_requested() -> bool {
    std::env::var(BLESS_VAR).is_ok_and(|v| v == "1")
}

/// Rewrites the golden file from the run if `bless`, otherwise compares with
/// it using the default [`Tolerance`].
pub fn check_or_bless(actual: &Trace, golden_path: &Path, bless: bool) -> Result<(), GoldenError> {
    if bless {
        return self::bless(actual, golden_path);
    }
    check_golden_with(actual, golden_path, &Tolerance::default())
}

/// Like [`check_golden`] without blessing, with a given tolerance.
pub fn check_golden_with(
    actual: &Trace,
    golden_path: &Path,
    tol: &Tolerance,
) -> Result<(), GoldenError> {
    if !golden_path.exists() {
        return Err(GoldenError::Missing {
            path: golden_path.to_owned(),
        });
    }
    let golden = read(golden_path).map_err(|source| GoldenError::Trace {
        path: golden_path.to_owned(),
        source,
    })?;
    if let Some(why) = &golden.truncated {
        return Err(GoldenError::Damaged {
            path: golden_path.to_owned(),
            why: why.clone(),
        });
    }
    let stored = golden.metadata.get(GOLDEN);
    let number = |key: &str| {
        stored
            .and_then(|m| m.get(key))
            .and_then(|v| v.parse::<usize>().ok())
    };
    let every = number("every").unwrap_or(1);
    let reduced = reduce(actual, every, true);
    let mut result = compare(&reduced, &golden, tol).err();
    if let Some(first) = result.as_mut().and_then(|m| m.first.as_mut()) {
        // Message numbers of the full run, not of its reduced form.
        let full_len = match first.channel {
            AXES => actual.axes.len(),
            JOINTS => actual.joints.len(),
            WRENCH => actual.wrench.len(),
            _ => usize::MAX,
        };
        if full_len != usize::MAX {
            first.index = (first.index * every).min(full_len.saturating_sub(1));
        }
    }
    // Full counts: the reduced lists can agree in length while the runs do not.
    let full = [
        (AXES, actual.axes.len(), number("axes")),
        (JOINTS, actual.joints.len(), number("joints")),
        (WRENCH, actual.wrench.len(), number("wrench")),
    ];
    for (channel, count, golden_count) in full {
        let Some(golden_count) = golden_count else {
            continue;
        };
        if count != golden_count {
            let mismatch = result.get_or_insert_with(Mismatch::default);
            mismatch.counts.retain(|c| c.channel != channel);
            mismatch.counts.push(CountMismatch {
                channel,
                actual: count,
                golden: golden_count,
            });
        }
    }
    match result {
        None => Ok(()),
        Some(mismatch) => Err(GoldenError::Differs {
            path: golden_path.to_owned(),
            mismatch,
        }),
    }
}
