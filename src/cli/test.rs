//! `fprog test`: golden-trace tests of a user's own programs.
//!
//! Every program under the given paths is checked, run on the simulator and
//! compared with its golden trace by [`crate::trace::golden`], with the
//! reduction and tolerances of the repository's own golden tests. Programs
//! run in parallel; their result lines come out in the sorted order of the
//! programs whatever order they finish in. A golden trace is
//! `NAME.golden.mcap` beside `NAME.fprog`, or `DIR/NAME.mcap` with
//! `--golden DIR` (one flat folder, so two programs of one name are refused).
//!
//! Exit statuses are their own: 0 all passed, 1 any differed or failed (or
//! nothing was found to test), 2 a wrong command line, 4 a file could not be
//! read or written.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crate::check;
use crate::diag::{self, Style};
use crate::interp::Failure;
use crate::run::{self, RunOptions};
use crate::syntax::span::SourceMap;
use crate::trace::golden::{self, GoldenError, Tolerance};
use crate::trace::{meta, FinalState, Trace};

/// The first line that makes `fprog test` skip a program.
pub const SKIP_MARKER: &str = "// fprog test: skip";

/// The help text of `fprog test`'s exit statuses.
pub const AFTER_HELP: &str = "\
Golden traces: NAME.golden.mcap beside NAME.fprog, or DIR/NAME.mcap with --golden DIR.
A program whose first line is `// fprog test: skip` is skipped.

Exit status:
  0    every program passed (skipped ones aside)
  1    a program differed from its golden trace, failed (rejected, failed
       assert, fault), had no golden trace, or no program was found
  2    wrong command line
  4    a file could not be read or written (program, golden trace, report)";

/// The options of `fprog test`.
#[derive(clap::Args, Debug)]
pub struct TestArgs {
    /// Programs, or folders searched for `.fprog` files (default: the current folder).
    paths: Vec<PathBuf>,
    /// Write or rewrite golden traces (only those that changed).
    #[arg(long)]
    bless: bool,
    /// Write a JUnit XML report (GitHub Actions, GitLab).
    #[arg(long, value_name = "OUT.xml")]
    junit: Option<PathBuf>,
    /// Seed of the simulated sensor noise (default 1, as `fprog run`).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Run at most N programs at once (default: one per core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    jobs: Option<u64>,
    /// Keep golden traces in DIR, as DIR/NAME.mcap, instead of beside the programs.
    #[arg(long, value_name = "DIR")]
    golden: Option<PathBuf>,
    /// Absolute tolerance, in SI units (default 1e-9).
    #[arg(long, value_name = "A")]
    abs: Option<f64>,
    /// Relative tolerance, a fraction of the golden value (default 1e-6).
    #[arg(long, value_name = "R")]
    rel: Option<f64>,
}

/// How `fprog test` ended.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
#[repr(u8)]
enum TestExit {
    Passed = 0,
    Failed = 1,
    Usage = 2,
    Io = 4,
}

impl From<TestExit> for ExitCode {
    fn from(e: TestExit) -> ExitCode {
        ExitCode::from(e as u8)
    }
}

/// The result of one program.
#[derive(Clone, Debug)]
enum Verdict {
    /// It matched its golden trace.
    Ok,
    /// `--bless`: the golden trace was written; `None` when it is new, else
    /// how the run differed from the old one.
    Blessed(Option<String>),
    /// `--bless`: the run matched the golden trace, which was left as it was.
    Unchanged,
    /// It differed from its golden trace: the report of the difference.
    Differs(String),
    /// It was rejected, or stopped at run time: the first error's message
    /// and the rendered diagnostics.
    Failed { message: String, report: String },
    /// It has no golden trace (at this path).
    NoGolden(PathBuf),
    /// Its first line is [`SKIP_MARKER`].
    Skipped,
    /// A file could not be read or written.
    Io(String),
}

impl Verdict {
    fn passed(&self) -> bool {
        matches!(self, Verdict::Ok | Verdict::Blessed(_) | Verdict::Unchanged)
    }

    /// The word of the result line and the detail after it.
    fn line(&self) -> (&'static str, Option<String>) {
        match self {
            Verdict::Ok => ("ok", None),
            Verdict::Blessed(None) => ("blessed (new golden trace)", None),
            Verdict::Blessed(Some(how)) => ("blessed (changed)", Some(how.clone())),
            Verdict::Unchanged => ("ok (golden trace unchanged)", None),
            Verdict::Differs(how) => ("differs", Some(how.clone())),
            Verdict::Failed { report, .. } => ("failed", Some(report.clone())),
            Verdict::NoGolden(path) => (
                "no golden",
                Some(format!("{} (create it with --bless)", path.display())),
            ),
            Verdict::Skipped => ("skipped", None),
            Verdict::Io(why) => ("failed", Some(why.clone())),
        }
    }
}

/// One program to test.
struct Case {
    program: PathBuf,
    golden: PathBuf,
}

/// What every run shares.
struct Settings {
    check: check::Options,
    seed: Option<u64>,
    tolerance: Tolerance,
    bless: bool,
    color: bool,
}

/// Runs `fprog test`.
pub fn run(args: TestArgs, options: &check::Options) -> ExitCode {
    let tolerance = match tolerance(args.abs, args.rel) {
        Ok(t) => t,
        Err(why) => {
            say!("error: {why}");
            return TestExit::Usage.into();
        }
    };
    let paths = if args.paths.is_empty() {
        vec![PathBuf::from(".")]
    } else {
        args.paths.clone()
    };
    let programs = match collect(&paths) {
        Ok(p) => p,
        Err(why) => {
            say!("error: {why}");
            return TestExit::Io.into();
        }
    };
    let cases = match cases(programs, args.golden.as_deref()) {
        Ok(c) => c,
        Err(why) => {
            say!("error: {why}");
            return TestExit::Usage.into();
        }
    };
    if let Some(why) = args.junit.as_deref().and_then(|j| clobbers(j, &cases)) {
        say!("error: --junit {why}; give the report a file of its own");
        return TestExit::Usage.into();
    }
    let settings = Settings {
        check: options.clone(),
        seed: args.seed,
        tolerance,
        bless: args.bless,
        color: std::io::stdout().is_terminal(),
    };
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |n| usize::try_from(n).unwrap_or(usize::MAX),
    );
    let results = run_all(&cases, &settings, jobs);
    finish(&cases, &results, args.junit.as_deref()).into()
}

/// The tolerance from `--abs` and `--rel`, each defaulting to the golden tests'.
fn tolerance(abs: Option<f64>, rel: Option<f64>) -> Result<Tolerance, String> {
    let default = Tolerance::default();
    let t = Tolerance {
        abs: abs.unwrap_or(default.abs),
        rel: rel.unwrap_or(default.rel),
    };
    for (name, v) in [("--abs", t.abs), ("--rel", t.rel)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("{name} takes a number >= 0, not {v}"));
        }
    }
    Ok(t)
}

/// The programs under `paths`: files as given, folders searched (without
/// hidden folders and `target/`) for `.fprog` files; sorted, each once.
fn collect(paths: &[PathBuf]) -> Result<Vec<PathBuf>, String> {
    let mut found = Vec::new();
    for path in paths {
        let meta =
            std::fs::metadata(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if meta.is_dir() {
            walk(path, &mut found)?;
        } else {
            found.push(path.clone());
        }
    }
    found.sort();
    let mut seen = std::collections::BTreeSet::new();
    found.retain(|p| seen.insert(std::fs::canonicalize(p).unwrap_or_else(|_| p.clone())));
    Ok(found)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            if !name.starts_with('.') && name != "target" {
                walk(&path, out)?;
            }
        } else if path.extension().is_some_and(|x| x == "fprog") {
            out.push(path);
        }
    }
    Ok(())
}

/// Pairs each program with its golden trace's path.
fn cases(programs: Vec<PathBuf>, golden_dir: Option<&Path>) -> Result<Vec<Case>, String> {
    let mut by_name: std::collections::BTreeMap<PathBuf, &Path> = Default::default();
    let mut cases = Vec::new();
    for program in &programs {
        let stem = program
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let golden = match golden_dir {
            Some(dir) => dir.join(format!("{stem}.mcap")),
            None => program.with_file_name(format!("{stem}.golden.mcap")),
        };
        if let Some(other) = by_name.insert(golden.clone(), program) {
            return Err(format!(
                "{} and {} would share the golden trace {}; rename one, or leave out --golden",
                other.display(),
                program.display(),
                golden.display()
            ));
        }
        cases.push(Case {
            program: program.clone(),
            golden,
        });
    }
    for case in &cases {
        if let Some(program) = programs.iter().find(|p| super::same_file(&case.golden, p)) {
            return Err(format!(
                "the golden trace of {} would be {}, the program {}; rename one",
                case.program.display(),
                case.golden.display(),
                program.display()
            ));
        }
    }
    Ok(cases)
}

/// Why `path` is no file to write a report to: it is a program or a golden
/// trace of `cases`.
fn clobbers(path: &Path, cases: &[Case]) -> Option<String> {
    cases.iter().find_map(|case| {
        if super::same_file(path, &case.program) {
            Some(format!(
                "{} is the program {}",
                path.display(),
                case.program.display()
            ))
        } else if super::same_file(path, &case.golden) {
            Some(format!(
                "{} is the golden trace {}",
                path.display(),
                case.golden.display()
            ))
        } else {
            None
        }
    })
}

/// A finished case: its verdict, what the program printed, how long it took.
struct Done {
    verdict: Verdict,
    printed: String,
    time: Duration,
}

/// Runs the cases on `jobs` threads, printing each result line as soon as
/// it and every case before it are done; returns the results in order.
fn run_all(cases: &[Case], settings: &Settings, jobs: usize) -> Vec<Done> {
    let next = AtomicUsize::new(0);
    let (send, receive) = std::sync::mpsc::channel::<(usize, Done)>();
    let mut results: Vec<Option<Done>> = (0..cases.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, cases.len().max(1)) {
            let send = send.clone();
            let next = &next;
            let worker = move || loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                if send.send((i, run_case(case, settings))).is_err() {
                    break;
                }
            };
            // The interpreter recurses with the program (function calls): the
            // main thread's stack size, not a spawned thread's 2 MB default.
            let spawned = std::thread::Builder::new()
                .stack_size(8 << 20)
                .spawn_scoped(scope, worker);
            if let Err(e) = spawned {
                say!("error: cannot start a test thread: {e}");
            }
        }
        drop(send);
        let stdout = std::io::stdout();
        let mut printed = 0;
        for (i, done) in receive {
            results[i] = Some(done);
            while let Some(Some(done)) = results.get(printed) {
                let _ = stdout
                    .lock()
                    .write_all(result_text(&cases[printed], done).as_bytes());
                printed += 1;
            }
        }
    });
    results
        .into_iter()
        .map(|r| {
            r.unwrap_or(Done {
                verdict: failed("not run: no test thread could be started".into()),
                printed: String::new(),
                time: Duration::ZERO,
            })
        })
        .collect()
}

/// The result line of a case, with its detail indented below it.
fn result_text(case: &Case, done: &Done) -> String {
    let (word, detail) = done.verdict.line();
    let mut text = format!("{}: {word}\n", case.program.display());
    for line in detail.iter().flat_map(|d| d.lines()) {
        text += format!("    {line}").trim_end();
        text.push('\n');
    }
    text
}

/// Checks, runs and compares one program (catching a panic as a failure).
fn run_case(case: &Case, settings: &Settings) -> Done {
    let start = Instant::now();
    let mut printed = Vec::new();
    let verdict = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        test_program(case, settings, &mut printed)
    }))
    .unwrap_or_else(|_| failed("internal error: fprog panicked (a bug)".into()));
    Done {
        verdict,
        printed: String::from_utf8_lossy(&printed).into_owned(),
        time: start.elapsed(),
    }
}

fn test_program(case: &Case, settings: &Settings, printed: &mut Vec<u8>) -> Verdict {
    let text = match std::fs::read_to_string(&case.program) {
        Ok(t) => t,
        Err(e) => return Verdict::Io(format!("cannot read {}: {e}", case.program.display())),
    };
    // the first line as the checker reads it (a byte-order mark, lone CRs)
    let read = crate::syntax::span::normalize(&text);
    if read.lines().next().map(str::trim_end) == Some(SKIP_MARKER) {
        return Verdict::Skipped;
    }
    let style = Style {
        color: settings.color,
        width: 100,
    };
    let name = case.program.display().to_string();
    let checked = match check::check_source(&name, &text, &settings.check) {
        Ok(c) => c,
        Err(rejected) => return rejected_verdict(&rejected.diags, &rejected.sources, style),
    };
    let options = RunOptions {
        check: settings.check.clone(),
        seed: settings.seed,
        ..RunOptions::default()
    };
    let mut trace = Trace::default();
    let outcome = match run::run_checked(&checked, &options, &mut trace, printed) {
        Ok(outcome) => outcome,
        Err(Failure::Rejected(r)) => return rejected_verdict(&r.diags, &r.sources, style),
        Err(Failure::Runtime { sources, diag, .. }) => {
            return rejected_verdict(std::slice::from_ref(&*diag), &sources, style)
        }
    };
    // The final state as `fprog run --trace` and the repository's golden
    // tests store it.
    let state = FinalState {
        t: outcome.time,
        p_act: trace.axes.last().map_or([0.0; 6], |r| r.p_act),
        outcome: meta::Outcome::Ok,
    };
    trace
        .metadata
        .insert(meta::FINAL.to_string(), state.record());
    if settings.bless {
        let mut modules = checked.module_files.iter();
        if let Some(module) = modules.find(|m| super::same_file(&case.golden, m)) {
            return Verdict::Io(format!(
                "the golden trace {} is the module {}, a source of the program; not written",
                case.golden.display(),
                module.display()
            ));
        }
    }
    compare(&trace, &case.golden, settings)
}

/// A failure without a diagnostic.
fn failed(message: String) -> Verdict {
    Verdict::Failed {
        report: message.clone(),
        message,
    }
}

/// The failure of a program stopped by `diags` (errors, with warnings).
fn rejected_verdict(diags: &[diag::Diag], sources: &SourceMap, style: Style) -> Verdict {
    let first = diags.iter().find(|d| d.is_error()).or(diags.first());
    Verdict::Failed {
        message: first.map_or_else(|| "rejected".into(), |d| d.message.clone()),
        report: diag::render(diags, sources, style),
    }
}

/// Compares a run with its golden trace, or blesses it.
fn compare(trace: &Trace, path: &Path, settings: &Settings) -> Verdict {
    let checked = golden::check_golden_with(trace, path, &settings.tolerance);
    if !settings.bless {
        return match checked {
            Ok(()) => Verdict::Ok,
            Err(GoldenError::Missing { path }) => Verdict::NoGolden(path),
            Err(GoldenError::Differs { mismatch, .. }) => Verdict::Differs(mismatch.to_string()),
            // the library's advice names its environment variable; here
            // the option does it
            Err(GoldenError::Damaged { path, why }) => Verdict::Io(format!(
                "golden trace {} is damaged ({why}); restore it (`git checkout -- {}`) or rewrite it with `fprog test --bless`",
                path.display(),
                path.display()
            )),
            Err(e @ GoldenError::Trace { .. }) => Verdict::Io(e.to_string()),
        };
    }
    let change = match checked {
        Ok(()) => return Verdict::Unchanged,
        Err(GoldenError::Differs { mismatch, .. }) => Some(mismatch.to_string()),
        Err(GoldenError::Damaged { why, .. }) => {
            Some(format!("the golden trace it replaces was damaged ({why})"))
        }
        Err(_) => None,
    };
    match golden::bless(trace, path) {
        Ok(()) => Verdict::Blessed(change),
        Err(e) => Verdict::Io(e.to_string()),
    }
}

/// Prints the summary, writes the JUnit report; the exit status.
fn finish(cases: &[Case], results: &[Done], junit: Option<&Path>) -> TestExit {
    let passed = results.iter().filter(|d| d.verdict.passed()).count();
    let skipped = results
        .iter()
        .filter(|d| matches!(d.verdict, Verdict::Skipped))
        .count();
    let failed = results.len() - passed - skipped;
    if cases.is_empty() {
        say_out!("no .fprog programs found");
    }
    let mut summary = format!("{passed} passed, {failed} failed");
    if skipped > 0 {
        summary += &format!(", {skipped} skipped");
    }
    say_out!("{summary}");
    let _ = std::io::stdout().flush();
    let mut io = results.iter().any(|d| matches!(d.verdict, Verdict::Io(_)));
    if let Some(path) = junit {
        if let Err(e) = write_junit(cases, results, path) {
            say!(
                "error: cannot write the JUnit report {}: {e}",
                path.display()
            );
            io = true;
        }
    }
    if io {
        TestExit::Io
    } else if failed > 0 || cases.is_empty() {
        TestExit::Failed
    } else {
        TestExit::Passed
    }
}

/// Writes a JUnit XML report: one suite `fprog test`, one case per program.
fn write_junit(cases: &[Case], results: &[Done], path: &Path) -> Result<(), String> {
    use quick_junit::{NonSuccessKind, Report, TestCase, TestCaseStatus, TestSuite};
    let mut suite = TestSuite::new("fprog test");
    let mut total = Duration::ZERO;
    for (case, done) in cases.iter().zip(results) {
        let (word, detail) = done.verdict.line();
        let mut status = match &done.verdict {
            v if v.passed() => TestCaseStatus::success(),
            Verdict::Skipped => TestCaseStatus::skipped(),
            Verdict::Io(_) => TestCaseStatus::non_success(NonSuccessKind::Error),
            _ => TestCaseStatus::non_success(NonSuccessKind::Failure),
        };
        if !done.verdict.passed() {
            status.set_message(match &done.verdict {
                Verdict::Failed { message, .. } => format!("{word}: {message}"),
                _ => match detail.as_deref().and_then(|d| d.lines().next()) {
                    Some(first) => format!("{word}: {first}"),
                    None => word.to_owned(),
                },
            });
            if let Some(detail) = detail {
                // Colour (at a terminal) is stripped by quick-junit's XmlString.
                status.set_description(detail);
            }
        }
        let mut test = TestCase::new(case.program.display().to_string(), status);
        test.set_classname("fprog");
        test.set_time(done.time);
        if !done.printed.is_empty() {
            test.set_system_out(done.printed.as_str());
        }
        total += done.time;
        suite.add_test_case(test);
    }
    suite.set_time(total);
    let mut report = Report::new("fprog test");
    report.add_test_suite(suite);
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut out = std::io::BufWriter::new(file);
    report.serialize(&mut out).map_err(|e| e.to_string())?;
    out.flush().map_err(|e| e.to_string())
}
