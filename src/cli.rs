//! The command line front end (clap): `fprog check`, `run`, `trace`, `plot`,
//! `repl`, `fmt`, `lsp`. Exit codes are part of the interface (see [`Exit`]).

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::Ordering;

use clap::{Parser, Subcommand};

use crate::check::{self, Checked};

/// True once a write to standard error (or, from [`to_stdout`], standard
/// output) failed for a cause other than a reader that went away: the
/// command's success becomes [`Exit::Io`].
static STDERR_FAILED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Writes to standard error without panicking when it cannot be written
/// (`2>/dev/full`, a closed pipe); a failure is remembered in
/// [`STDERR_FAILED`].
pub(crate) fn to_stderr(args: std::fmt::Arguments<'_>) {
    let mut err = std::io::stderr().lock();
    if let Err(e) = err.write_fmt(args).and_then(|()| err.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            STDERR_FAILED.store(true, Ordering::Relaxed);
        }
    }
}

/// Writes to standard output without panicking, as [`to_stderr`] does.
pub(crate) fn to_stdout(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            STDERR_FAILED.store(true, Ordering::Relaxed);
        }
    }
}

/// `eprintln!` that cannot panic: see [`to_stderr`].
macro_rules! say {
    ($($t:tt)*) => { $crate::cli::to_stderr(format_args!("{}\n", format_args!($($t)*))) };
}

/// `println!` that cannot panic: see [`to_stdout`].
macro_rules! say_out {
    ($($t:tt)*) => { $crate::cli::to_stdout(format_args!("{}\n", format_args!($($t)*))) };
}

/// `eprint!` that cannot panic: see [`to_stderr`].
macro_rules! say_raw {
    ($($t:tt)*) => { $crate::cli::to_stderr(format_args!($($t)*)) };
}
use crate::diag::{self, Diag, Style};
use crate::interp::{Interpreter, Observer, Stop};
use crate::trace::{self, AxesRecord, JointsRecord, WrenchRecord};

mod progress;
mod serial;
mod test;
mod tuning;

/// Exit statuses of `fprog`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
pub enum Exit {
    /// Success.
    Ok = 0,
    /// The program was rejected before running (parse or check errors);
    /// nothing moved.
    Rejected = 1,
    /// The command line was wrong (clap's own status; also an unknown
    /// `--csv` channel or a `--last` that is not a positive number).
    Usage = 2,
    /// A runtime error (failed assert, timeout, fault) stopped the program;
    /// the robot was halted.
    Runtime = 3,
    /// A file could not be read or written (program, trace, plot).
    Io = 4,
    /// Interrupted (Ctrl-C, SIGTERM or SIGHUP); the robot was halted and the
    /// trace finished.
    Interrupted = 130,
}

impl From<Exit> for ExitCode {
    fn from(e: Exit) -> ExitCode {
        ExitCode::from(e as u8)
    }
}

const AFTER_HELP: &str = "\
Exit status:
  0    success
  1    the program was rejected before it ran (nothing moved)
  2    wrong command line
  3    runtime error: a failed assert, a timeout or a fault halted the robot
  4    a file could not be read or written
  130  interrupted by Ctrl-C, SIGTERM or SIGHUP (the robot was halted, the trace
       finished)";

/// fprog: sensor-guided robot programs with force, impedance, distance,
/// position and velocity control per task axis.
#[derive(Parser, Debug)]
#[command(name = "fprog", version, about, after_help = AFTER_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The directory of the standard library (`use std.NAME`); default `$FPROG_STDLIB`, else the one built into fprog.
    #[arg(long, global = true, value_name = "DIR")]
    stdlib: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
enum TraceCommand {
    /// Print the first and the largest difference per signal of two traces (exit 1 if they differ).
    Diff {
        /// The trace to check.
        a: PathBuf,
        /// The trace to compare it with (in the golden trace's place).
        b: PathBuf,
        /// Every message to the last bit (no tolerance).
        #[arg(long, conflicts_with_all = ["abs", "rel"])]
        exact: bool,
        /// Absolute tolerance, SI units (the golden tests': 1e-9).
        #[arg(long, default_value_t = 1e-9)]
        abs: f64,
        /// Relative tolerance (the golden tests': 1e-6).
        #[arg(long, default_value_t = 1e-6)]
        rel: f64,
    },
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Parse and check programs: every error, with its place, before anything moves.
    Check {
        /// Programs to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Check a program, then run it on the simulated robot.
    Run {
        /// The program.
        file: PathBuf,
        /// Record the run as an MCAP trace.
        #[arg(long, value_name = "OUT.mcap")]
        trace: Option<PathBuf>,
        /// Where to run: `sim` (the simulation; the default) or `serial:PATH[,baud=B]` (a robot behind a serial line, docs/link.md).
        #[arg(long, default_value = "sim")]
        target: String,
        /// On a serial target, skip the preflight (the whole program run in-process on the robot's model first).
        #[arg(long)]
        no_preflight: bool,
        /// Seed of the simulated sensor noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Stop the run (a runtime error, the robot halted, the trace kept)
        /// when the trace's messages reach this size before compression:
        /// bytes, or with kB, MB or GB (decimal).
        #[arg(long, value_name = "SIZE", default_value = "1GB", value_parser = parse_size)]
        max_trace_size: u64,
        /// Inject a fault into the simulation: KIND@TIME[+DURATION][=VALUE] (repeatable), e.g. ft-dropout@1.2s+40ms; kinds ft-dropout, ft-stuck, ft-nan, ft-spike, ft-bias, contact-away, joint-stuck.
        #[arg(long, value_name = "SPEC", value_parser = parse_injection)]
        inject: Vec<crate::sim::fault::Injection>,
    },
    /// Summarise a trace, or export one channel as CSV; `trace diff A B` compares two.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Trace {
        #[command(subcommand)]
        diff: Option<TraceCommand>,
        /// The trace.
        #[arg(required = true)]
        file: Option<PathBuf>,
        /// Export this channel (`/fprog/axes`, `/fprog/joints`, `/fprog/wrench`, `/fprog/events`) as CSV to standard output.
        #[arg(long, value_name = "CHANNEL")]
        csv: Option<String>,
    },
    /// Plot a trace (or overlay two): force, correction p_cor and position per controlled axis.
    Plot {
        /// The trace; a second one is drawn over the first.
        #[arg(required = true, num_args = 1..=2)]
        files: Vec<PathBuf>,
        /// Output file, `.png` or `.svg`.
        #[arg(short, long, value_name = "OUT.png|OUT.svg")]
        output: PathBuf,
        /// Plot only the last seconds of the run.
        #[arg(long, value_name = "SECONDS")]
        last: Option<f64>,
        /// The axes to draw, e.g. `x,z` (default: those a task controlled, else those that moved).
        #[arg(long, value_delimiter = ',', value_name = "AXES")]
        axes: Vec<String>,
        /// The panels of each axis: `force`, `correction` (p_cor), `position` (default: all three).
        #[arg(long, value_delimiter = ',', value_name = "SIGNALS")]
        signals: Vec<String>,
    },
    /// Identify contact stiffness, sensor dead time and bandwidth, and the position loop from a test movement's trace.
    Identify {
        /// The trace of a test movement (e.g. of `std.identify`'s `test_movement`).
        file: PathBuf,
        /// The axis (default: the one whose force changed most).
        #[arg(long, value_name = "A")]
        axis: Option<String>,
        /// Print one JSON object, in SI units.
        #[arg(long)]
        json: bool,
        /// Draw the measurement beside the fitted model.
        #[arg(long, value_name = "OUT.png")]
        plot: Option<PathBuf>,
    },
    /// Suggest c and a_max of a predictive force (or impedance) controller with robustness margins.
    Tune {
        /// The trace of a test movement (or give --from).
        #[arg(required_unless_present = "from", conflicts_with = "from")]
        trace: Option<PathBuf>,
        /// An identification, as `fprog identify --json` prints it.
        #[arg(long, value_name = "IDENT.json")]
        from: Option<PathBuf>,
        /// The axis.
        #[arg(long, value_name = "A")]
        axis: Option<String>,
        /// Keep the overshoot within 2 % when the contact is K times as stiff.
        #[arg(long, value_name = "K", default_value_t = 2.0)]
        margin_stiffness: f64,
        /// Keep the overshoot within 2 % when the servo is S times as fast.
        #[arg(long, value_name = "S", default_value_t = 0.5)]
        margin_servo: f64,
        /// Print one JSON object, in SI units.
        #[arg(long)]
        json: bool,
        /// Tune an impedance controller with this relative stiffness k_rel (eq. 22).
        #[arg(long, value_name = "K_REL")]
        impedance: Option<f64>,
        /// The set point step to tune for (N), from 0 in contact.
        #[arg(long, value_name = "N", default_value_t = crate::tune::GRID_STEP)]
        step: f64,
    },
    /// Run programs and compare their traces with golden traces (`--bless` writes them).
    #[command(after_help = test::AFTER_HELP)]
    Test(test::TestArgs),
    /// Format programs in place in fprog's one style (docs/editors.md).
    Fmt {
        /// Programs to format.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Write nothing; name the files that would change and exit with 1 if any.
        #[arg(long)]
        check: bool,
    },
    /// Serve the language server protocol over standard input and output.
    Lsp,
    /// Serve a simulated robot over a serial line or a pseudo-terminal, for `fprog run --target serial:...`.
    RobotSim(serial::RobotSimArgs),
    /// Try statements out one at a time on the simulated robot.
    Repl {
        /// A program whose declarations and statements are run first.
        file: Option<PathBuf>,
    },
}

/// Runs the `fprog` command line.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                Exit::Usage.into()
            } else {
                Exit::Ok.into()
            };
        }
    };
    let mut options = check::Options::default();
    if let Some(dir) = cli.stdlib {
        options.stdlib = check::Stdlib::Dir(dir);
    }
    let exit = match cli.command {
        Command::Test(args) => return test::run(args, &options),
        other => command(other, &options),
    };
    // A success whose messages were lost is no success; a rejection, a
    // runtime error or an interrupt says more than the lost message.
    if exit == Exit::Ok && STDERR_FAILED.load(Ordering::Relaxed) {
        return Exit::Io.into();
    }
    exit.into()
}

fn command(command: Command, options: &check::Options) -> Exit {
    match command {
        Command::Check { files } => check_files(&files, options),
        Command::Run {
            file,
            trace,
            target,
            seed,
            max_trace_size,
            inject,
            no_preflight,
        } => run(
            &file,
            (trace.as_deref(), max_trace_size),
            (&target, !no_preflight),
            seed,
            &inject,
            options,
        ),
        Command::RobotSim(args) => serial::robot_sim(&args, options),
        Command::Trace {
            diff:
                Some(TraceCommand::Diff {
                    a,
                    b,
                    exact,
                    abs,
                    rel,
                }),
            ..
        } => tuning::diff(&a, &b, exact, abs, rel),
        Command::Trace { file, csv, .. } => match file {
            Some(file) => trace_command(&file, csv.as_deref()),
            None => Exit::Usage,
        },
        Command::Plot {
            files,
            output,
            last,
            axes,
            signals,
        } => plot(&files, &output, last, &axes, &signals),
        Command::Identify {
            file,
            axis,
            json,
            plot,
        } => tuning::identify(&file, axis.as_deref(), json, plot.as_deref()),
        Command::Tune {
            trace,
            from,
            axis,
            margin_stiffness,
            margin_servo,
            json,
            impedance,
            step,
        } => tuning::tune(&tuning::TuneArgs {
            trace: trace.as_deref(),
            from: from.as_deref(),
            axis: axis.as_deref(),
            margin_stiffness,
            margin_servo,
            json,
            impedance,
            step,
        }),
        Command::Test(_) => unreachable!("`fprog test` has exit statuses of its own: see main"),
        Command::Fmt { files, check } => match crate::fmt::command::run(&files, check, style()) {
            crate::fmt::command::Outcome::Clean => Exit::Ok,
            crate::fmt::command::Outcome::Io => Exit::Io,
            _ => Exit::Rejected,
        },
        Command::Lsp => io_exit(crate::lsp::serve_stdio(options.clone())),
        Command::Repl { file } => io_exit(crate::repl::run(file.as_deref(), options)),
    }
}

/// The exit of a front end (the language server, the REPL) whose failures
/// are all of input or output.
fn io_exit(result: Result<(), impl std::fmt::Display>) -> Exit {
    match result {
        Ok(()) => Exit::Ok,
        Err(e) => {
            say!("error: {e}");
            Exit::Io
        }
    }
}

/// Refuses a directory where a program is expected: it cannot be read as
/// one, which is exit status 4 as for any file that cannot be read.
fn readable(file: &Path) -> Result<(), Exit> {
    let cause = match std::fs::metadata(file) {
        Ok(m) if m.is_dir() => "it is a directory".to_string(),
        Ok(_) => return Ok(()),
        Err(e) => e.to_string(),
    };
    say!("error: cannot read {}: {cause}", file.display());
    Err(Exit::Io)
}

fn style() -> Style {
    Style {
        color: std::io::stderr().is_terminal(),
        width: 100,
    }
}

fn report(diags: &[Diag], sources: &crate::syntax::span::SourceMap) {
    if !diags.is_empty() {
        say_raw!("{}", diag::render(diags, sources, style()));
    }
}

fn check_files(files: &[PathBuf], options: &check::Options) -> Exit {
    let mut exit = Exit::Ok;
    for file in files {
        if let Err(e) = readable(file) {
            exit = e;
            continue;
        }
        match check::check_path(file, options) {
            Ok(checked) => {
                report(&checked.warnings, &checked.sources);
                say!("{}: ok", file.display());
            }
            Err(rejected) => {
                report(&rejected.diags, &rejected.sources);
                let errors = rejected.diags.iter().filter(|d| d.is_error()).count();
                say!(
                    "{}: {errors} error{}",
                    file.display(),
                    if errors == 1 { "" } else { "s" }
                );
                if exit == Exit::Ok {
                    exit = Exit::Rejected;
                }
            }
        }
    }
    exit
}

/// What a run reports each cycle to: the trace recorder and the progress
/// display.
struct RunObserver {
    recorder: Option<trace::Recorder>,
    progress: Option<indicatif::ProgressBar>,
    cycles: u64,
}

impl Observer for RunObserver {
    fn cycle(
        &mut self,
        axes: &AxesRecord,
        joints: &JointsRecord,
        wrench: Option<&WrenchRecord>,
    ) -> Result<(), String> {
        if let Some(r) = &mut self.recorder {
            Observer::cycle(r, axes, joints, wrench)?;
        }
        self.skipped(axes.t);
        Ok(())
    }

    fn wants_records(&self) -> bool {
        self.recorder.is_some()
    }

    fn skipped(&mut self, t: f64) {
        self.cycles += 1;
        if self.cycles % 500 == 0 {
            if let Some(p) = &self.progress {
                // A number, not a message: the cycle formats nothing.
                p.set_position((t * 1000.0) as u64);
            }
        }
    }

    fn event(&mut self, t: f64, line: u32, text: &str) {
        if let Some(r) = &mut self.recorder {
            Observer::event(r, t, line, text);
        }
    }

    fn link(&mut self, record: &trace::LinkRecord) -> Result<(), String> {
        match &mut self.recorder {
            Some(r) => Observer::link(r, record),
            None => Ok(()),
        }
    }
}

/// `--inject SPEC`, a usage error when malformed.
fn parse_injection(spec: &str) -> Result<crate::sim::fault::Injection, String> {
    crate::sim::fault::parse(spec)
}

/// Whether two paths name one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        // The same file under another name too: a hard link, a symbolic one.
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The source file of `checked` (the program `file` or one of its modules)
/// that `output` is, if any: a file fprog is to write must be none of them.
fn source_at<'a>(output: &Path, file: &'a Path, checked: &'a Checked) -> Option<&'a Path> {
    source_among(
        output,
        std::iter::once(file).chain(checked.module_files.iter().map(PathBuf::as_path)),
    )
}

/// The one of `sources` that `output` is (the same file, by any name).
pub(crate) fn source_among<P: AsRef<Path>>(
    output: &Path,
    sources: impl IntoIterator<Item = P>,
) -> Option<P> {
    sources
        .into_iter()
        .find(|source| same_file(output, source.as_ref()))
}

/// A size in bytes: `5000`, `200kB`, `500MB`, `1GB` (decimal units).
fn parse_size(text: &str) -> Result<u64, String> {
    let text = text.trim();
    let split = text
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(text.len());
    let (number, unit) = text.split_at(split);
    let scale = match unit.trim() {
        "" | "B" => 1.0,
        "kB" | "KB" => 1e3,
        "MB" => 1e6,
        "GB" => 1e9,
        other => return Err(format!("unknown size unit `{other}`: use B, kB, MB or GB")),
    };
    match number.parse::<f64>() {
        Ok(n) if n * scale >= 1.0 && (n * scale).is_finite() => Ok((n * scale) as u64),
        _ => Err(format!("`{text}` is not a size: write e.g. 500MB")),
    }
}

fn run(
    file: &Path,
    (trace_path, max_trace_size): (Option<&Path>, u64),
    (target, preflight): (&str, bool),
    seed: u64,
    inject: &[crate::sim::fault::Injection],
    options: &check::Options,
) -> Exit {
    let serial = match run_target(target, inject) {
        Ok(s) => s,
        Err(exit) => return no_trace(trace_path, exit),
    };
    let checked = match accepted(file, trace_path, options) {
        Ok(checked) => checked,
        Err(exit) => return no_trace(trace_path, exit),
    };
    let link_report = std::sync::Arc::new(std::sync::Mutex::new(None));
    let on = (serial.as_ref(), preflight, link_report.clone());
    let builder = match target_builder(&checked, on, seed, inject) {
        Ok(b) => b,
        Err(exit) => return no_trace(trace_path, exit),
    };
    let recorder = match trace_path {
        Some(path) => match record(path, max_trace_size, file, &checked, target, seed, inject) {
            Ok(r) => Some(r),
            Err(exit) => return exit,
        },
        None => None,
    };
    let at_terminal = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let progress = at_terminal.then(progress::spinner);
    let mut observer = RunObserver {
        recorder,
        progress,
        cycles: 0,
    };
    let (result, outcome, sources, p_act, output_lost) =
        interpret(&checked, builder, seed, &mut observer);
    if let Some(report) = link_report
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .as_ref()
    {
        serial::print_report(report);
    }
    if let Some(p) = &observer.progress {
        p.finish_and_clear();
    }
    let wall = started.elapsed();
    let word = match &result {
        Ok(_) => "finished",
        Err(Stop::Interrupted { .. }) => "interrupted",
        Err(_) => "failed",
    };
    let (exit, final_outcome) = run_exit(result, &sources);
    if let Some(r) = observer.recorder.take() {
        let state = trace::meta::FinalState {
            t: outcome.time,
            p_act,
            outcome: final_outcome,
        };
        if let Err(e) = r.finish(&state) {
            say!("error: the trace could not be finished: {e}");
            return Exit::Io;
        }
    }
    if at_terminal {
        say!(
            "{}",
            progress::closing_line(word, outcome.time, wall, trace_path)
        );
    }
    let _ = std::io::stdout().flush();
    if exit == Exit::Ok && output_lost {
        return Exit::Io;
    }
    exit
}

/// `--target` of `fprog run`: `None` for the simulation; a usage error
/// (reported) for a malformed one, or faults to inject into a robot.
fn run_target(
    target: &str,
    inject: &[crate::sim::fault::Injection],
) -> Result<Option<serial::SerialSpec>, Exit> {
    let serial = serial::parse_target(target).map_err(|e| {
        say!("error: {e}");
        Exit::Usage
    })?;
    if serial.is_some() && !inject.is_empty() {
        say!("error: --inject acts on a simulation: give it to `fprog robot-sim`, not to a run on a serial target");
        return Err(Exit::Usage);
    }
    Ok(serial)
}

/// The builder of the target a run is on: the serial robot `spec` (with
/// or without the preflight, its link's figures into `report`), or the
/// simulation with the faults `inject`. `Err`: the exit of a refusal.
fn target_builder(
    checked: &Checked,
    (spec, preflight, report): (Option<&serial::SerialSpec>, bool, serial::ReportSink),
    seed: u64,
    inject: &[crate::sim::fault::Injection],
) -> Result<Box<dyn crate::target::Builder>, Exit> {
    match spec {
        Some(spec) => serial::builder(checked, spec, seed, preflight, report),
        None => Ok(Box::new(crate::sim::target::Simulator {
            inject: inject.to_vec(),
            pacing: None,
        })),
    }
}

/// What a run of the interpreter on the target `builder` builds left:
/// its result, how far it got, the sources to render with, the tool's pose
/// at the end, and whether the output of `print` was lost.
type Interpreted = (
    Result<crate::interp::Outcome, Stop>,
    crate::interp::Outcome,
    crate::syntax::span::SourceMap,
    [f64; 6],
    bool,
);

/// Runs `checked` on the target `builder` builds, Ctrl-C interrupting it.
fn interpret(
    checked: &Checked,
    builder: Box<dyn crate::target::Builder>,
    seed: u64,
    observer: &mut RunObserver,
) -> Interpreted {
    let stdout = std::io::stdout();
    let mut interp = Interpreter::new(
        checked.sources.clone(),
        builder,
        Box::new(observer),
        Box::new(stdout.lock()),
    );
    interp.set_seed(seed);
    let flag = interp.interrupt_flag();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let result = interp.run(checked);
    let p_act = interp.machine().map_or([0.0; 6], |m| m.record().p_act);
    let mut output_lost = false;
    if let Some(e) = interp.output_error() {
        say!("error: writing output: {e}; the output of `print` from then on was lost");
        output_lost = true;
    }
    let outcome = interp.outcome();
    (
        result,
        outcome,
        interp.sources().clone(),
        p_act,
        output_lost,
    )
}

/// `exit`, of a run refused before it started, after saying that no trace
/// was written to `trace_path` and, if a file is there, that it is older:
/// a refused run leaves every file as it was (docs/traces.md).
fn no_trace(trace_path: Option<&Path>, exit: Exit) -> Exit {
    if let Some(path) = trace_path {
        if path.exists() {
            say!(
                "no trace was written: {} is left as it was, from before this run (not a trace of it)",
                path.display()
            );
        } else {
            say!("no trace was written ({} was not created)", path.display());
        }
    }
    exit
}

/// The checked program `file` that `fprog run` is to run on `target`,
/// its warnings reported; or the exit of a run refused before it starts.
fn accepted(
    file: &Path,
    trace_path: Option<&Path>,
    options: &check::Options,
) -> Result<Checked, Exit> {
    readable(file)?;
    if let Some(path) = trace_path.filter(|t| same_file(t, file)) {
        say!(
            "error: --trace {} is the program itself; give the trace a file of its own (OUT.mcap)",
            path.display()
        );
        return Err(Exit::Usage);
    }
    let checked: Checked = match check::check_path(file, options) {
        Ok(c) => c,
        Err(rejected) => {
            report(&rejected.diags, &rejected.sources);
            say!("{}: rejected; nothing moved", file.display());
            return Err(Exit::Rejected);
        }
    };
    report(&checked.warnings, &checked.sources);
    let module = trace_path.and_then(|t| Some((t, source_at(t, file, &checked)?)));
    if let Some((path, source)) = module {
        say!(
            "error: --trace {} is {}, a source file of the program; give the trace a file of its own (OUT.mcap)",
            path.display(),
            source.display()
        );
        return Err(Exit::Usage);
    }
    Ok(checked)
}

/// Opens the trace of a run of `file` at `path`, at most `max_bytes`
/// long, with the run's settings as its parameters.
fn record(
    path: &Path,
    max_bytes: u64,
    file: &Path,
    checked: &Checked,
    target: &str,
    seed: u64,
    inject: &[crate::sim::fault::Injection],
) -> Result<trace::Recorder, Exit> {
    let source = checked
        .sources
        .file(crate::syntax::span::FileId(0))
        .text
        .to_string();
    let mut meta = trace::Metadata::new(&file.display().to_string(), &source, seed);
    meta.parameters.insert("target".into(), target.into());
    meta.parameters.insert("seed".into(), seed.to_string());
    if !inject.is_empty() {
        let specs: Vec<String> = inject.iter().map(|f| f.to_string()).collect();
        meta.parameters.insert("inject".into(), specs.join(" "));
    }
    trace::Recorder::create_with(
        path,
        &meta,
        trace::RecorderOptions {
            // a real robot's cycle never waits for the disk
            on_full: if target == "sim" {
                trace::OnFull::Wait
            } else {
                trace::OnFull::Error
            },
            max_bytes: Some(max_bytes),
            link: target != "sim",
            ..Default::default()
        },
    )
    .map_err(|e| {
        say!("error: cannot record the trace {}: {e}", path.display());
        Exit::Io
    })
}

/// The exit status and the trace's outcome of a run that ended with
/// `result`; a runtime error is reported.
fn run_exit(
    result: Result<crate::interp::Outcome, Stop>,
    sources: &crate::syntax::span::SourceMap,
) -> (Exit, trace::meta::Outcome) {
    match result {
        Ok(_) => (Exit::Ok, trace::meta::Outcome::Ok),
        Err(Stop::Error(d)) => {
            report(std::slice::from_ref(&d), sources);
            (
                Exit::Runtime,
                trace::meta::Outcome::Error(d.message.clone()),
            )
        }
        Err(Stop::Interrupted { t, .. }) => {
            say!("interrupted at t = {t:.3} s; the robot was halted");
            (Exit::Interrupted, trace::meta::Outcome::Interrupted)
        }
        Err(Stop::Return(_)) => (
            Exit::Runtime,
            trace::meta::Outcome::Error("return outside a function".into()),
        ),
        Err(Stop::Jump(_)) => (
            Exit::Runtime,
            trace::meta::Outcome::Error("break or continue outside a loop".into()),
        ),
    }
}

/// The exit of a command whose output failed: a reader that went away
/// (`fprog trace FILE | head`) is no error; anything else is.
fn output_failed(e: &std::io::Error) -> Exit {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        return Exit::Ok;
    }
    say!("error: writing output: {e}");
    Exit::Io
}

fn trace_command(file: &Path, csv: Option<&str>) -> Exit {
    let t = match trace::read(file) {
        Ok(t) => t,
        Err(e) => {
            say!("error: cannot read {}: {e}", file.display());
            return Exit::Io;
        }
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match csv {
        None => match out
            .write_all(trace::summary(&t).as_bytes())
            .and_then(|()| out.flush())
        {
            Ok(()) => Exit::Ok,
            Err(e) => output_failed(&e),
        },
        Some(channel) => match trace::write_csv(&t, channel, &mut out) {
            Ok(()) => {
                // what is exported is whole, but not the run's end
                if let Some(why) = &t.truncated {
                    say!(
                        "warning: {} is cut short ({why}): the CSV holds what is left",
                        file.display()
                    );
                }
                Exit::Ok
            }
            Err(trace::TraceError::Output(e)) => output_failed(&e),
            Err(e) => {
                say!("error: {e}");
                Exit::Usage
            }
        },
    }
}

fn plot(
    files: &[PathBuf],
    output: &Path,
    last: Option<f64>,
    axes: &[String],
    signals: &[String],
) -> Exit {
    if let Some(s) = last.filter(|s| !(s.is_finite() && *s > 0.0)) {
        say!("error: --last takes a positive number of seconds, not {s}");
        return Exit::Usage;
    }
    let axes: Result<Vec<usize>, String> = axes.iter().map(|a| tuning::parse_axis(a)).collect();
    let signals: Result<Vec<trace::plot::Signal>, String> = signals
        .iter()
        .map(|s| {
            trace::plot::Signal::from_name(s)
                .ok_or_else(|| format!("`{s}` is no signal; give force, correction or position"))
        })
        .collect();
    let (axes, signals) = match (axes, signals) {
        (Ok(a), Ok(s)) => (a, s),
        (Err(e), _) | (_, Err(e)) => {
            say!("error: {e}");
            return Exit::Usage;
        }
    };
    if let Some(file) = files.iter().find(|f| same_file(f, output)) {
        say!(
            "error: -o {} is the trace {} itself; give the plot a file of its own (OUT.png or OUT.svg)",
            output.display(),
            file.display()
        );
        return Exit::Usage;
    }
    let mut traces = Vec::new();
    for file in files {
        match trace::read(file) {
            Ok(t) => traces.push(t),
            Err(e) => {
                say!("error: cannot read {}: {e}", file.display());
                return Exit::Io;
            }
        }
    }
    let labelled: Vec<(&trace::Trace, String)> = traces
        .iter()
        .zip(files)
        .map(|(t, f)| {
            (
                t,
                if files.len() > 1 {
                    f.display().to_string()
                } else {
                    String::new()
                },
            )
        })
        .collect();
    let options = trace::PlotOptions {
        last_seconds: last,
        axes: (!axes.is_empty()).then_some(axes),
        signals: if signals.is_empty() {
            trace::plot::Signal::ALL.to_vec()
        } else {
            signals
        },
        ..Default::default()
    };
    match trace::plot::plot_traces(&labelled, output, &options) {
        Ok(()) => {
            say!("wrote {}", output.display());
            Exit::Ok
        }
        Err(e) => {
            say!("error: {e}");
            Exit::Io
        }
    }
}
