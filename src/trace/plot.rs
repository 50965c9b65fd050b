//! Plots of a trace in the style of the paper's figures: for each active axis
//! (one that was ever not in position control, or that moved) a panel of the
//! force set point and the measured force, and a panel of p_des and p_act,
//! against time, with a marked and labelled line where the axis' mode changed.
//!
//! Units on the panels: N or Nm for forces, mm for a distance-controlled
//! axis' distance, mm for translations and degrees for rotations; time in s.
//! A velocity-controlled axis' set point (m/s in `f_des`) is no force: the
//! set point line leaves it out.
//! PNG or SVG by the output's extension. Text is drawn with DejaVu Sans,
//! embedded in the binary ([`EMBEDDED_FONT`], its licence in
//! `src/trace/font/LICENSE`), so a machine with no fonts installed plots too;
//! `FPROG_FONT` names another TrueType file, and one that cannot be read is
//! [`TraceError::FontMissing`].

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::reader::Trace;
use super::record::{AxesRecord, AXIS_NAMES};
use super::TraceError;
use crate::control::ModeKind;

/// The font used for text when `FPROG_FONT` is not set: DejaVu Sans 2.37
/// (Bitstream Vera licence, `src/trace/font/LICENSE`).
pub const EMBEDDED_FONT: &[u8] = include_bytes!("font/DejaVuSans.ttf");

/// A kind of panel of an axis.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Signal {
    /// The force set point and the measured force (or distance).
    Force,
    /// The correction p_cor, what the paper judges a force controller by.
    Correction,
    /// p_des and p_act.
    Position,
}

impl Signal {
    /// Every kind, in the order of the panels.
    pub const ALL: [Signal; 3] = [Signal::Force, Signal::Correction, Signal::Position];

    /// The kind named `name` (`force`, `correction` or `p_cor`, `position`).
    pub fn from_name(name: &str) -> Option<Signal> {
        match name {
            "force" => Some(Signal::Force),
            "correction" | "p_cor" => Some(Signal::Correction),
            "position" => Some(Signal::Position),
            _ => None,
        }
    }
}

/// What to plot and how large.
#[derive(Clone, PartialEq, Debug)]
pub struct PlotOptions {
    /// Plot only the last this many seconds of the run.
    pub last_seconds: Option<f64>,
    /// Width of one panel in pixels.
    pub width: u32,
    /// Height of one axis' row of panels in pixels.
    pub row_height: u32,
    /// A title over the panels (default: the program's path).
    pub title: Option<String>,
    /// The axes to draw (default: [`default_axes`]).
    pub axes: Option<Vec<usize>>,
    /// The panels of each axis, in this order.
    pub signals: Vec<Signal>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            last_seconds: None,
            width: 600,
            row_height: 320,
            title: None,
            axes: None,
            signals: Signal::ALL.to_vec(),
        }
    }
}

/// The most points drawn per line (longer series are thinned evenly).
const MAX_POINTS: usize = 4000;
/// Below this range of p_act (0.1 mm, 0.06 deg) an axis in position control counts as still.
const STILL: [f64; 2] = [1e-4, 1e-3];
/// A second difference of p_pln beyond this in one cycle (1 mm, 1 deg: an
/// acceleration no plan has) is a change of frame.
const FRAME_JUMP: [f64; 2] = [1e-3, 0.0175];

fn font_error(path: PathBuf, reason: String) -> TraceError {
    TraceError::FontMissing { path, reason }
}

/// Registers the TrueType font as `sans-serif`, once per process.
fn load_font() -> Result<(), TraceError> {
    static FONT: OnceLock<Result<(), (PathBuf, String)>> = OnceLock::new();
    let result = FONT.get_or_init(|| {
        let (path, bytes): (PathBuf, &'static [u8]) = match std::env::var_os("FPROG_FONT") {
            None => (PathBuf::from("<embedded DejaVu Sans>"), EMBEDDED_FONT),
            Some(path) => {
                let path = PathBuf::from(path);
                let bytes = std::fs::read(&path).map_err(|e| (path.clone(), e.to_string()))?;
                // Registered fonts live as long as the process; this happens once.
                (path, Box::leak(bytes.into_boxed_slice()))
            }
        };
        plotters::style::register_font("sans-serif", FontStyle::Normal, bytes)
            .map_err(|_| (path, "not a TrueType/OpenType font".to_owned()))
    });
    result
        .clone()
        .map_err(|(path, reason)| font_error(path, reason))
}

/// The axes (0..6) worth plotting: ever not in position control, or moved.
pub fn active_axes(axes: &[AxesRecord]) -> Vec<usize> {
    (0..6)
        .filter(|&i| controlled(axes, i) || moved(axes, i))
        .collect()
}

fn controlled(records: &[AxesRecord], axis: usize) -> bool {
    records.iter().any(|r| r.mode[axis] != ModeKind::Position)
}

fn moved(records: &[AxesRecord], axis: usize) -> bool {
    let (lo, hi) = records
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
            (lo.min(r.p_act[axis]), hi.max(r.p_act[axis]))
        });
    hi - lo > STILL[usize::from(axis >= 3)]
}

/// The axes drawn by default: those a task controlled (not in position
/// control throughout), as the paper's figures show; if none was, those
/// that moved; if none moved, z.
pub fn default_axes(records: &[AxesRecord]) -> Vec<usize> {
    let mut axes: Vec<usize> = (0..6).filter(|&i| controlled(records, i)).collect();
    if axes.is_empty() {
        axes = (0..6).filter(|&i| moved(records, i)).collect();
    }
    if axes.is_empty() {
        axes.push(2);
    }
    axes
}

/// Where the records change frame: the indices that start a new frame (a
/// task made active or left), found as a jump of the plan that no motion
/// makes in one cycle.
pub fn frame_starts(records: &[AxesRecord]) -> Vec<usize> {
    (2..records.len())
        .filter(|&k| {
            (0..6).any(|i| {
                let d =
                    records[k].p_pln[i] - 2.0 * records[k - 1].p_pln[i] + records[k - 2].p_pln[i];
                d.abs() > FRAME_JUMP[usize::from(i >= 3)]
            })
        })
        .collect()
}

/// The frame segments (index ranges) an axis' panels show: those where the
/// axis was controlled by a task, if any (a panel stays in one frame);
/// otherwise every segment, drawn apart.
fn segments_of(records: &[AxesRecord], axis: usize) -> Vec<std::ops::Range<usize>> {
    let mut bounds = vec![0];
    bounds.extend(frame_starts(records));
    bounds.push(records.len());
    bounds.dedup();
    let all: Vec<_> = bounds.windows(2).map(|w| w[0]..w[1]).collect();
    let mine: Vec<_> = all
        .iter()
        .filter(|r| controlled(&records[(*r).clone()], axis))
        .cloned()
        .collect();
    if mine.is_empty() {
        all
    } else {
        mine
    }
}

/// The program's path for a title: as given, or made relative to the
/// working directory when it was recorded absolute below it.
fn program_title(trace: &Trace) -> String {
    let path = trace
        .meta(super::meta::PROGRAM, "path")
        .unwrap_or("fprog trace");
    let p = Path::new(path);
    if p.is_absolute() {
        if let Some(rel) = std::env::current_dir()
            .ok()
            .and_then(|cwd| p.strip_prefix(cwd).ok().map(Path::to_path_buf))
        {
            return rel.display().to_string();
        }
    }
    path.to_owned()
}

/// Plots `trace` to `out` (`.png` or `.svg`); see the module doc.
pub fn plot(trace: &Trace, out: &Path, options: &PlotOptions) -> Result<(), TraceError> {
    plot_traces(&[(trace, String::new())], out, options)
}

/// Plots one trace, or overlays several (each with its label) to `out`.
pub fn plot_traces(
    traces: &[(&Trace, String)],
    out: &Path,
    options: &PlotOptions,
) -> Result<(), TraceError> {
    if let Some(s) = options
        .last_seconds
        .filter(|s| !(s.is_finite() && *s > 0.0))
    {
        return Err(TraceError::Plot(format!(
            "the last seconds to plot must be a positive number, not {s}"
        )));
    }
    let sets = windows(traces, options.last_seconds)?;
    if sets.is_empty() {
        return Err(TraceError::Plot("no trace to plot".into()));
    }
    let axes = match &options.axes {
        Some(a) if !a.is_empty() => a.clone(),
        _ => default_axes(&sets[0].1),
    };
    let signals = match options.signals.is_empty() {
        true => Signal::ALL.to_vec(),
        false => options.signals.clone(),
    };
    load_font()?;
    let title = options.title.clone().unwrap_or_else(|| {
        let names: Vec<String> = traces.iter().map(|t| program_title(t.0)).collect();
        names.join("  against  ")
    });
    let size = (
        options.width * signals.len() as u32,
        60 + options.row_height * axes.len() as u32,
    );
    let extension = out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let plot_err = |e: String| TraceError::Plot(format!("{}: {e}", out.display()));
    if matches!(extension.as_deref(), Some("png" | "svg")) {
        // The backends would say only "backend error" after drawing.
        std::fs::File::create(out).map_err(|e| plot_err(format!("cannot write it: {e}")))?;
    }
    let layout = Layout {
        axes: &axes,
        signals: &signals,
    };
    match extension.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(out, size).into_drawing_area();
            draw(&root, &sets, &layout, &title).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(out, size).into_drawing_area();
            draw(&root, &sets, &layout, &title).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
        _ => Err(TraceError::Plot(format!(
            "{}: give a .png or .svg file name",
            out.display()
        ))),
    }
}

/// The axes messages of each trace to plot, with its label: its last
/// `last_seconds`, or all of it.
fn windows(
    traces: &[(&Trace, String)],
    last_seconds: Option<f64>,
) -> Result<Vec<(String, Vec<AxesRecord>)>, TraceError> {
    let mut sets = Vec::new();
    for (trace, label) in traces {
        let Some(last) = trace.axes.last() else {
            return Err(TraceError::Plot(
                "the trace has no /fprog/axes message to plot".into(),
            ));
        };
        let start = last_seconds.map_or(f64::NEG_INFINITY, |s| last.t - s);
        let window: Vec<AxesRecord> = trace
            .axes
            .iter()
            .filter(|r| r.t >= start)
            .copied()
            .collect();
        sets.push((label.clone(), window));
    }
    Ok(sets)
}

/// The rows and columns of a picture.
struct Layout<'a> {
    axes: &'a [usize],
    signals: &'a [Signal],
}

/// One line of a panel: its name, colour and pieces (split where units change).
struct Line {
    name: String,
    colour: RGBColor,
    pieces: Vec<Vec<(f64, f64)>>,
}

/// Builds a line of one value per record, thinned to [`MAX_POINTS`], in
/// pieces that break where `unit` changes (force to distance and back) and
/// where `value` has none.
fn line(
    name: &str,
    colour: RGBColor,
    records: &[AxesRecord],
    value: impl Fn(&AxesRecord) -> Option<f64>,
    unit: impl Fn(&AxesRecord) -> bool,
) -> Line {
    let stride = records.len().div_ceil(MAX_POINTS).max(1);
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut previous = None;
    for (k, r) in records.iter().enumerate() {
        let Some(v) = value(r) else {
            previous = None;
            continue;
        };
        let changed = previous != Some(unit(r));
        if !(changed || k % stride == 0 || k + 1 == records.len()) {
            continue;
        }
        if changed {
            pieces.push(Vec::new());
            previous = Some(unit(r));
        }
        if let Some(piece) = pieces.last_mut() {
            piece.push((r.t, v));
        }
    }
    Line {
        name: name.to_owned(),
        colour,
        pieces,
    }
}

/// `make` applied to each frame segment, the pieces joined into one line.
fn segmented(
    records: &[AxesRecord],
    segments: &[std::ops::Range<usize>],
    make: impl Fn(&[AxesRecord]) -> Line,
) -> Line {
    let mut lines = segments.iter().map(|r| make(&records[r.clone()]));
    let mut first = lines.next().unwrap_or(Line {
        name: String::new(),
        colour: BLACK,
        pieces: vec![],
    });
    for l in lines {
        first.pieces.extend(l.pieces);
    }
    first
}

fn y_range(lines: &[Line]) -> (f64, f64) {
    let values = lines
        .iter()
        .flat_map(|l| l.pieces.iter().flatten().map(|p| p.1));
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 1e-9 * hi.abs().max(lo.abs()).max(1e-12) {
        0.08 * span
    } else {
        // A constant: a band of one unit (1 N, 1 mm, 1 deg) or 10 % around it.
        0.1 * hi.abs().max(10.0)
    };
    (lo - pad, hi + pad)
}

const SET_POINT: RGBColor = RGBColor(214, 39, 40);
const ACTUAL: RGBColor = RGBColor(31, 119, 180);
const MARKER: RGBColor = RGBColor(120, 120, 120);
/// The colours of an overlaid trace's lines, (set point, actual) per trace.
const PALETTE: [(RGBColor, RGBColor); 3] = [
    (SET_POINT, ACTUAL),
    (RGBColor(255, 127, 14), RGBColor(44, 160, 44)),
    (RGBColor(148, 103, 189), RGBColor(140, 86, 75)),
];

/// The lines of one panel of one trace.
fn signal_lines(
    records: &[AxesRecord],
    segments: &[std::ops::Range<usize>],
    axis: usize,
    signal: Signal,
    colours: (RGBColor, RGBColor),
) -> Vec<Line> {
    let scale = if axis >= 3 {
        180.0 / std::f64::consts::PI
    } else {
        1e3
    };
    let field = |name: &'static str, colour, get: fn(&AxesRecord) -> &[f64; 6]| {
        segmented(records, segments, |r| {
            line(name, colour, r, |x| Some(get(x)[axis] * scale), |_| false)
        })
    };
    match signal {
        Signal::Force => {
            let [set, measured] = [0, 1].map(|k| {
                segmented(records, segments, |r| {
                    let [a, b] = force_lines(r, axis, colours);
                    if k == 0 {
                        a
                    } else {
                        b
                    }
                })
            });
            vec![set, measured]
        }
        Signal::Correction => vec![field("p_cor", colours.1, |r| &r.p_cor)],
        Signal::Position => vec![
            field("p_des", colours.0, |r| &r.p_des),
            field("p_act", colours.1, |r| &r.p_act),
        ],
    }
}

/// The y label and caption of a panel.
fn labels(records: &[AxesRecord], axis: usize, signal: Signal) -> (String, String) {
    let name = AXIS_NAMES[axis];
    let rotational = axis >= 3;
    let unit = if rotational { "deg" } else { "mm" };
    match signal {
        Signal::Force => {
            let distance = records.iter().any(|r| r.mode[axis] == ModeKind::Distance);
            let force_like = records.iter().any(|r| r.mode[axis] != ModeKind::Distance);
            let force_unit = if rotational {
                "torque (Nm)"
            } else {
                "force (N)"
            };
            let label = match (distance, force_like) {
                (true, false) => "distance (mm)".to_owned(),
                (true, true) => format!("{force_unit}; distance (mm)"),
                _ => force_unit.to_owned(),
            };
            (label.clone(), format!("axis {name}: {label}"))
        }
        Signal::Correction => (
            format!("p_cor {name} ({unit})"),
            format!("axis {name}: correction p_cor"),
        ),
        Signal::Position => (format!("{name} ({unit})"), format!("axis {name}: position")),
    }
}

/// Clears the picture, writes `title` in its 60-pixel head, and returns the
/// area below it.
fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (head, body) = root.split_vertically(60);
    head.draw(&Text::new(
        title.to_owned(),
        (20, 18),
        ("sans-serif", 22).into_font(),
    ))
    .map_err(e)?;
    Ok(body)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    sets: &[(String, Vec<AxesRecord>)],
    layout: &Layout,
    title: &str,
) -> Result<(), String> {
    let body = titled(root, title)?;
    let columns = layout.signals.len();
    let cells = body.split_evenly((layout.axes.len(), columns));
    for (row, &axis) in layout.axes.iter().enumerate() {
        let mut span = (f64::INFINITY, f64::NEG_INFINITY);
        let mut per_signal: Vec<Vec<Line>> = (0..columns).map(|_| Vec::new()).collect();
        let mut changes = Vec::new();
        for (j, (label, records)) in sets.iter().enumerate() {
            let segments = segments_of(records, axis);
            // From the extremes, not the ends: a point outside the range
            // overflows the backend's pixel arithmetic (a trace of another
            // tool may not be in time order).
            for r in &segments {
                for x in &records[r.clone()] {
                    span = (span.0.min(x.t), span.1.max(x.t));
                }
            }
            if j == 0 {
                changes = segments
                    .iter()
                    .flat_map(|r| mode_changes(&records[r.clone()], axis))
                    .collect();
            }
            for (c, &signal) in layout.signals.iter().enumerate() {
                let mut lines = signal_lines(records, &segments, axis, signal, PALETTE[j % 3]);
                if !label.is_empty() {
                    for l in &mut lines {
                        l.name = format!("{label}: {}", l.name);
                    }
                }
                per_signal[c].extend(lines);
            }
        }
        let records = &sets[0].1;
        for (c, &signal) in layout.signals.iter().enumerate() {
            let (y_label, caption) = labels(records, axis, signal);
            let lines = &per_signal[c];
            panel(
                &cells[row * columns + c],
                &caption,
                &y_label,
                lines,
                &changes,
                span,
            )?;
        }
    }
    Ok(())
}

/// The set point and measured lines of an axis' force panel. A distance is
/// shown in mm; under velocity control (m/s in `f_des`) and position control
/// (no set point: 0 in `f_des`) there is no force set point to draw.
fn force_lines(records: &[AxesRecord], axis: usize, colours: (RGBColor, RGBColor)) -> [Line; 2] {
    let is_distance = |r: &AxesRecord| r.mode[axis] == ModeKind::Distance;
    let shown = |v: f64, r: &AxesRecord| if is_distance(r) { v * 1e3 } else { v };
    [
        line(
            "set point f_des",
            colours.0,
            records,
            |r| {
                matches!(
                    r.mode[axis],
                    ModeKind::Force | ModeKind::Impedance | ModeKind::Distance
                )
                .then(|| shown(r.f_des[axis], r))
            },
            is_distance,
        ),
        line(
            "measured f_act",
            colours.1,
            records,
            |r| Some(shown(r.f_act[axis], r)),
            is_distance,
        ),
    ]
}

/// A mode label: where, the mode's name, and whether a line marks a change
/// there (the mode a panel starts in is labelled without one).
type ModeMark = (f64, &'static str, bool);

/// The mode an axis starts in (labelled at the start), then every change.
fn mode_changes(records: &[AxesRecord], axis: usize) -> Vec<ModeMark> {
    let start = records.first().map(|r| (r.t, r.mode[axis].name(), false));
    start
        .into_iter()
        .chain(
            records
                .windows(2)
                .filter(|w| w[0].mode[axis] != w[1].mode[axis])
                .map(|w| (w[1].t, w[1].mode[axis].name(), true)),
        )
        .collect()
}

/// A tick label with as many decimals as the panel's span asks for, and
/// never "-0" or "-0.0".
fn tick(v: f64, span: f64) -> String {
    let step = (span / 6.0).abs().max(1e-12);
    let decimals = (1 - step.log10().floor() as i32).clamp(0, 6) as usize;
    let text = format!("{v:.decimals$}");
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return text.trim_start_matches('-').to_owned();
    }
    text
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_label: &str,
    lines: &[Line],
    changes: &[ModeMark],
    span: (f64, f64),
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (mut t0, mut t1) = span;
    if !(t0.is_finite() && t1.is_finite()) {
        (t0, t1) = (0.0, 1.0);
    }
    if t1 <= t0 {
        t1 = t0 + 1e-3;
    }
    let (y0, y1) = y_range(lines);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(e)?;
    let x_tick = |v: &f64| tick(*v, t1 - t0);
    let y_tick = |v: &f64| tick(*v, y1 - y0);
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(2)
        .draw()
        .map_err(e)?;
    for &(t, mode, marked) in changes {
        if marked {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(t, y0), (t, y1)],
                    MARKER.stroke_width(1),
                )))
                .map_err(e)?;
        }
        // Near the right edge the label goes left of its line, not off the panel.
        let near_end = t > t0 + 0.85 * (t1 - t0);
        let (anchor, label) = match near_end {
            true => (HPos::Right, format!("{mode} ")),
            false => (HPos::Left, format!(" {mode}")),
        };
        let style = TextStyle::from(("sans-serif", 13).into_font())
            .color(&MARKER)
            .pos(Pos::new(anchor, VPos::Top));
        chart
            .draw_series(std::iter::once(Text::new(label, (t, y1), style)))
            .map_err(e)?;
    }
    draw_lines(&mut chart, lines, e)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    Ok(())
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Draws the lines, the measured (drawn second of a pair) thicker under
/// the set point.
fn draw_lines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    lines: &[Line],
    e: impl Fn(DrawingAreaErrorKind<DB::ErrorType>) -> String,
) -> Result<(), String> {
    let widths: Vec<u32> = (0..lines.len())
        .map(|i| if i % 2 == 1 || lines.len() == 1 { 2 } else { 1 })
        .collect();
    let mut order: Vec<usize> = (0..lines.len()).collect();
    order.sort_by_key(|i| std::cmp::Reverse(widths[*i]));
    for i in order {
        let l = &lines[i];
        let width = widths[i];
        let colour = l.colour;
        let mut first = true;
        for piece in &l.pieces {
            // Segments, not one polyline: plotters' bitmap backend joins a
            // thick polyline's steep turns with spikes far out of the panel
            // (plotters issue 549), which read as force peaks.
            let style = colour.stroke_width(width);
            let segments = piece
                .windows(2)
                .map(|w| PathElement::new(vec![w[0], w[1]], style));
            let series = match piece.len() {
                1 => chart.draw_series(LineSeries::new(piece.iter().copied(), style)),
                _ => chart.draw_series(segments),
            }
            .map_err(&e)?;
            if first {
                series.label(l.name.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(width))
                });
                first = false;
            }
        }
    }
    Ok(())
}

/// A line of a free-form panel ([`plot_panels`]).
#[derive(Clone, PartialEq, Debug)]
pub struct Curve {
    /// Its name in the legend.
    pub name: String,
    /// Its colour: 0 measured, 1 model, 2 and on others.
    pub colour: usize,
    /// Its points (time, value).
    pub points: Vec<(f64, f64)>,
}

impl Curve {
    /// A curve.
    pub fn new(name: &str, colour: usize, points: Vec<(f64, f64)>) -> Curve {
        Curve {
            name: name.to_owned(),
            colour,
            points,
        }
    }
}

/// A free-form panel against time.
#[derive(Clone, PartialEq, Debug)]
pub struct Panel {
    /// Its caption.
    pub caption: String,
    /// Its y axis label.
    pub y_label: String,
    /// Its curves.
    pub curves: Vec<Curve>,
}

/// Draws `panels` side by side to `out` (`.png` or `.svg`), e.g. a
/// measurement beside its fitted model.
pub fn plot_panels(out: &Path, title: &str, panels: &[Panel]) -> Result<(), TraceError> {
    load_font()?;
    let size = (700 * panels.len().max(1) as u32, 60 + 420);
    let plot_err = |e: String| TraceError::Plot(format!("{}: {e}", out.display()));
    std::fs::File::create(out).map_err(|e| plot_err(format!("cannot write it: {e}")))?;
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("png") => {
            let root = BitMapBackend::new(out, size).into_drawing_area();
            draw_panels(&root, title, panels).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
        Some("svg") => {
            let root = SVGBackend::new(out, size).into_drawing_area();
            draw_panels(&root, title, panels).map_err(plot_err)?;
            root.present().map_err(|e| plot_err(e.to_string()))
        }
        _ => Err(TraceError::Plot(format!(
            "{}: give a .png or .svg file name",
            out.display()
        ))),
    }
}

fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
) -> Result<(), String> {
    let colours = [ACTUAL, SET_POINT, MARKER, PALETTE[1].1];
    let body = titled(root, title)?;
    let cells = body.split_evenly((1, panels.len().max(1)));
    for (p, cell) in panels.iter().zip(&cells) {
        let lines: Vec<Line> = p
            .curves
            .iter()
            .map(|c| Line {
                name: c.name.clone(),
                colour: colours[c.colour.min(3)],
                pieces: vec![c.points.clone()],
            })
            .collect();
        let span = p
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
                (a.min(t), b.max(t))
            });
        panel(cell, &p.caption, &p.y_label, &lines, &[], span)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The embedded font draws text with no font installed: the title band
    /// of a picture has dark pixels where the title's glyphs are, and as many
    /// more for a title twice as long.
    #[test]
    fn the_embedded_font_draws_the_title() {
        load_font().expect("the embedded font registers");
        let records = vec![AxesRecord::default(); 10];
        let dark_in_title = |title: &str| {
            let (w, h) = (600u32, 60 + 200);
            let mut pixels = vec![0u8; (w * h * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                draw(
                    &root,
                    &[(String::new(), records.clone())],
                    &Layout {
                        axes: &[2],
                        signals: &Signal::ALL,
                    },
                    title,
                )
                .expect("draw");
                root.present().expect("present");
            }
            pixels[..(60 * w * 3) as usize]
                .chunks(3)
                .filter(|p| p.iter().all(|&c| c < 128))
                .count()
        };
        assert_eq!(dark_in_title(""), 0, "an empty title draws nothing");
        let one = dark_in_title("Fig. 8");
        assert!(one > 100, "{one} dark pixels for 'Fig. 8'");
        let two = dark_in_title("Fig. 8 Fig. 8");
        assert!(
            (1.8..2.2).contains(&(two as f64 / one as f64)),
            "{one} and {two} dark pixels"
        );
    }

    #[test]
    fn a_velocity_set_point_is_not_drawn_as_a_force() {
        // x: force 3 N, then velocity 5 mm/s (f_des holds 0.005 m/s), then
        // force 2 N, then position (f_des 0: no set point).
        let records: Vec<AxesRecord> = (0..40)
            .map(|k| {
                let mut r = AxesRecord {
                    t: k as f64 * 2e-3,
                    ..AxesRecord::default()
                };
                (r.mode[0], r.f_des[0]) = match k {
                    0..10 => (ModeKind::Force, 3.0),
                    10..20 => (ModeKind::Velocity, 0.005),
                    20..30 => (ModeKind::Force, 2.0),
                    _ => (ModeKind::Position, 0.0),
                };
                r.f_act[0] = 1.0;
                r
            })
            .collect();
        let [set_point, measured] = force_lines(&records, 0, (SET_POINT, ACTUAL));
        let points: Vec<(f64, f64)> = set_point.pieces.concat();
        assert_eq!(set_point.pieces.len(), 2, "broken where the velocity is");
        assert_eq!(points.len(), 20);
        assert!(
            points.iter().all(|p| p.1 == 3.0 || p.1 == 2.0),
            "{points:?}"
        );
        assert_eq!(measured.pieces.concat().len(), 40);
    }

    /// A force axis whose measurement jumps by ±1 N every cycle: steep
    /// zigzags, where a thick polyline's joins used to shoot out of the panel.
    #[test]
    fn a_noisy_line_stays_inside_its_panel() {
        load_font().expect("the embedded font");
        let records: Vec<AxesRecord> = (0..3000)
            .map(|k| {
                let mut r = AxesRecord {
                    t: k as f64 * 2e-3,
                    ..AxesRecord::default()
                };
                r.mode[2] = ModeKind::Force;
                r.f_des[2] = 5.0;
                r.f_act[2] = 5.0 + if k % 2 == 0 { 1.0 } else { -1.0 } * (1.0 + (k % 7) as f64);
                r
            })
            .collect();
        let (w, h) = (600u32, 60 + 320);
        let mut pixels = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
            draw(
                &root,
                &[(String::new(), records.clone())],
                &Layout {
                    axes: &[2],
                    signals: &[Signal::Force],
                },
                "zigzag",
            )
            .expect("draw");
            root.present().expect("present");
        }
        // The measured line's colour above the top of the force panel's
        // plotting area (the title, the caption, the margin: 60 + 10 + 17 px)
        // or below its time axis labels (the last 30 px).
        let actual = [ACTUAL.0, ACTUAL.1, ACTUAL.2];
        let stray: Vec<(u32, u32)> = (0..h)
            .filter(|&y| y < 60 + 27 || y >= h - 30)
            .flat_map(|y| (0..w / 2).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let i = ((y * w + x) * 3) as usize;
                pixels[i..i + 3] == actual
            })
            .collect();
        assert!(
            stray.is_empty(),
            "{} stray pixels, e.g. {:?}",
            stray.len(),
            &stray[..stray.len().min(5)]
        );
    }
}
