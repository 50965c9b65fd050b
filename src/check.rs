//! The checker: everything that can be known before the robot moves.
//!
//! It resolves `use` modules (the standard library is built in), then checks
//! names, kinds of values, the physical dimension of every quantity, task
//! axes (each given one controller), required parameters and their ranges. It
//! reports every error of a program in one run, sorted by position, and warns
//! about parameters that have no effect. A [`Checked`] program is guaranteed
//! to be free of such errors: the interpreter may treat a violation of these
//! guarantees as an internal error. Besides its statements it carries their
//! declarations, places and names resolved ([`typed`]): what the interpreter
//! runs them with instead of looking anything up by name.
//!
//! [`Session`] keeps the checked context (names, robot, sensors, world,
//! tasks) so that a REPL can check one input at a time; [`check_source`] and
//! [`check_path`] are one-input sessions. The parameter tables the interpreter
//! needs are in [`builtins`].

pub mod builtins;
mod calls;
pub mod context;
pub mod decls;
pub mod exprs;
mod flow;
pub mod modules;
mod motion;
pub mod places;
pub mod query;
pub mod stdlib;
pub mod stmts;
pub mod typed;
pub mod types;

use crate::diag::code;
use std::path::{Path, PathBuf};

use crate::diag::{self, Diag, Kind};
use crate::syntax::ast::Stmt;
use crate::syntax::parse;
use crate::syntax::span::{SourceMap, Span};

pub use builtins::SensorKind;
pub use context::{
    Active, AxisInfo, Ctx, RobotInfo, SensorInfo, TaskInfo, WorldInfo, WorldObjectInfo,
};
pub use stdlib::Stdlib;
pub use types::Ty;

/// Where to find modules and what to check against.
#[derive(Clone, Debug)]
pub struct Options {
    /// Where `use std.NAME` loads `NAME` from.
    pub stdlib: Stdlib,
}

impl Default for Options {
    /// The standard library compiled into the binary, or the directory
    /// `$FPROG_STDLIB` when that is set.
    fn default() -> Options {
        Options {
            stdlib: Stdlib::from_env(),
        }
    }
}

/// A program that passed the checker: its statements, with those of the
/// modules it uses first (each module once, in the order first used), their
/// typed declarations, and the warnings found.
#[derive(Clone, Debug)]
pub struct Checked {
    /// All source files: the program's and its modules'.
    pub sources: SourceMap,
    /// The statements to run, modules first. `use` statements are left out.
    pub stmts: Vec<Stmt>,
    /// The declarations, typed, by the span of their statements.
    pub decls: typed::Decls,
    /// Warnings (the program runs despite them).
    pub warnings: Vec<Diag>,
    /// The module files read from disk (canonical paths), in first-use
    /// order; the embedded standard library's are not files.
    pub module_files: Vec<std::path::PathBuf>,
}

/// A program that did not pass: the sources (for rendering) and every
/// diagnostic, errors and warnings, sorted by position.
#[derive(Clone, Debug)]
pub struct Rejected {
    /// All source files read.
    pub sources: SourceMap,
    /// The diagnostics.
    pub diags: Vec<Diag>,
}

/// A checking session: the context of every input accepted so far. Each
/// [`Session::check_more`] checks one more text in that context; a rejected
/// input leaves the context as it was.
#[derive(Clone, Debug)]
pub struct Session {
    ctx: Ctx,
    warnings: Vec<Diag>,
    decls: typed::Decls,
}

impl Session {
    /// A session with nothing declared.
    pub fn new(options: Options) -> Session {
        Session {
            ctx: Ctx::new(options),
            warnings: Vec::new(),
            decls: typed::Decls::default(),
        }
    }

    /// Parses and checks one more input named `name` (modules it uses are
    /// looked up beside `name` when it is a path); returns the statements to
    /// run: those of newly loaded modules first, then the input's.
    pub fn check_more(&mut self, name: &str, text: &str) -> Result<Vec<Stmt>, Rejected> {
        let dir = Path::new(name).parent().map(Path::to_path_buf);
        self.check_input(name, text, dir)
    }

    fn check_input(
        &mut self,
        name: &str,
        text: &str,
        dir: Option<PathBuf>,
    ) -> Result<Vec<Stmt>, Rejected> {
        let saved = self.ctx.clone();
        loop {
            self.ctx.task_vars_widened = false;
            let result = self.check_once(name, text, dir.clone());
            if !self.ctx.task_vars_widened {
                let (out, warnings, decls) = result.map_err(|r| self.rejected(&saved, r))?;
                self.warnings.extend(warnings);
                self.decls.extend(decls);
                return Ok(out);
            }
            // a variable holds more tasks than its uses were checked with,
            // or a loop's body ends with its axes under controllers its
            // start was not checked with: again from the start, with all
            // that was found (each pass adds a task to a variable or a
            // controller to an axis at a loop, so the passes end)
            let task_vars = std::mem::take(&mut self.ctx.task_vars);
            let loop_ends = std::mem::take(&mut self.ctx.loop_ends);
            self.ctx = saved.clone();
            self.ctx.widen_task_vars(&task_vars);
            self.ctx.task_vars = task_vars;
            self.ctx.loop_ends = loop_ends;
        }
    }

    /// Restores the context to `saved` after a rejected input, keeping
    /// what editors record.
    fn rejected(&mut self, saved: &Ctx, rejected: Rejected) -> Rejected {
        let recorded = self.ctx.recorded.take();
        self.ctx = saved.clone();
        self.ctx.recorded = recorded;
        rejected
    }

    /// One pass of the checker over an input (see [`Session::check_input`]):
    /// the statements to run, the warnings and the typed declarations.
    fn check_once(
        &mut self,
        name: &str,
        text: &str,
        dir: Option<PathBuf>,
    ) -> Result<(Vec<Stmt>, Vec<Diag>, typed::Decls), Rejected> {
        let ctx = &mut self.ctx;
        ctx.diags.clear();
        ctx.top_kinds.clear();
        ctx.module_stmts.clear();
        ctx.typed = typed::Decls::default();
        ctx.resolved = typed::Resolved::default();
        ctx.robotless = None;
        // The robot must come before its users within one input; a REPL may
        // declare it after earlier inputs declared tasks.
        ctx.first_robot_user = None;
        ctx.file = context::FileState {
            dir,
            in_module: false,
            embedded_folder: None,
        };
        let id = ctx.sources.add(name, text);
        let text = ctx.sources.file(id).text.clone();
        let mut stmts = match parse(id, &text) {
            Ok(program) => ctx.file_stmts(program.stmts),
            Err(diags) => {
                ctx.diags.extend(diags);
                Vec::new()
            }
        };
        if let (None, Some(span)) = (&ctx.robot, ctx.robotless) {
            let d = ctx.error(
                code::ROBOT,
                span,
                "this program moves the robot but declares none",
            );
            d.label = "needs a robot".into();
            d.help = Some(
                "declare one first, e.g. `robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)`"
                    .into(),
            );
        }
        let mut diags = std::mem::take(&mut ctx.diags);
        diags.iter_mut().for_each(clamp_span(&ctx.sources));
        diag::sort(&mut diags);
        diags.dedup_by(|a, b| a.span == b.span && a.message == b.message);
        if diags.iter().any(Diag::is_error) {
            let sources = ctx.sources.clone();
            return Err(Rejected { sources, diags });
        }
        let mut out = std::mem::take(&mut ctx.module_stmts);
        out.append(&mut stmts);
        let mut decls = std::mem::take(&mut ctx.typed);
        std::mem::take(&mut ctx.resolved).into_decls(&mut decls);
        Ok((out, diags, decls))
    }

    /// Every source file read so far.
    pub fn sources(&self) -> &SourceMap {
        &self.ctx.sources
    }

    /// Takes the typed declarations of the inputs accepted since the last
    /// call: what the interpreter runs their statements with.
    pub fn take_decls(&mut self) -> typed::Decls {
        std::mem::take(&mut self.decls)
    }

    /// The module files read from disk so far (canonical paths), in
    /// first-use order.
    pub fn module_files(&self) -> Vec<std::path::PathBuf> {
        let modules = self.ctx.modules.iter();
        // An embedded module's key is `<std>/NAME`, never an absolute path.
        modules
            .filter(|m| m.path.is_absolute())
            .map(|m| m.path.clone())
            .collect()
    }

    /// Takes the warnings of the inputs accepted since the last call.
    pub fn take_warnings(&mut self) -> Vec<Diag> {
        std::mem::take(&mut self.warnings)
    }

    /// The kinds of the top-level expression statements of the last accepted
    /// input, with their spans (a REPL prints a bare expression's value with
    /// its unit: `Ty::Quantity(dim)`).
    pub fn expr_kinds(&self) -> &[(Span, Ty)] {
        &self.ctx.top_kinds
    }

    /// Tells the checker which task is active before the next input (the
    /// REPL's `:with`), by name; `None` when none is.
    pub fn set_active_task(&mut self, name: Option<&str>) {
        let ctx = &mut self.ctx;
        let task = name.and_then(|n| ctx.tasks.iter().position(|t| t.name == n));
        let active = match task {
            Some(t) => context::Active::Task(t),
            None if name.is_some() => context::Active::Unknown,
            None => context::Active::Nothing,
        };
        if ctx.active == active {
            return;
        }
        // the task left: its axes are as declared again
        if let Some((t, axes)) = ctx.repl_with.take() {
            ctx.tasks[t].axes = axes;
        }
        if let Some(t) = task {
            ctx.repl_with = Some((t, ctx.tasks[t].axes.clone()));
        }
        ctx.active = active;
    }

    /// Tells the checker the controllers the active task's axes are under
    /// after an input ran (the REPL's `:with`): a switch the checker took as
    /// one that may or may not have run (in an `if`, a loop) has run or not,
    /// and the axis is under the one controller the run left it with.
    pub fn narrow_active_axes(&mut self, modes: [crate::control::ModeKind; 6]) {
        let context::Active::Task(t) = self.ctx.active else {
            return;
        };
        for (a, kind) in modes.into_iter().enumerate() {
            let now = builtins::controller_of(kind);
            let axis = &self.ctx.tasks[t].axes[a];
            if axis.possible().any(|sig| std::ptr::eq(sig, now)) {
                let narrowed = context::AxisInfo {
                    controller: now,
                    alternatives: Vec::new(),
                    declared: axis.declared,
                };
                self.ctx.set_axis(t, a, narrowed);
            }
        }
    }

    /// The checked context: names, robot, sensors, world, tasks.
    pub fn context(&self) -> &Ctx {
        &self.ctx
    }
}

/// Keeps every span inside its file (a guard against an off-by-one in a stage
/// before; such a span is reported as an internal error).
fn clamp_span(sources: &SourceMap) -> impl Fn(&mut Diag) + '_ {
    move |d: &mut Diag| {
        let len = if (d.span.file.0 as usize) < sources.len() {
            sources.file(d.span.file).text.len() as u32
        } else {
            0
        };
        if d.span.end > len || d.span.start > d.span.end {
            d.kind = Kind::Internal;
            d.span = Span {
                start: len.min(d.span.start),
                end: len,
                ..d.span
            };
        }
    }
}

/// Why a source file could not be taken as a program's text.
pub(crate) enum SourceError {
    /// It could not be read.
    Io(std::io::Error),
    /// It was read, but it is not UTF-8 text: `message` says so ("is not
    /// UTF-8 text: byte 0xff at line 2"), `shown` is the text with the
    /// bad bytes replaced, and `at` the offset of the first replacement.
    NotText {
        message: String,
        shown: String,
        at: usize,
    },
}

/// The text of the source file `path`.
pub(crate) fn read_source(path: &Path) -> Result<String, SourceError> {
    let bytes = std::fs::read(path).map_err(SourceError::Io)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + bytes[..at].iter().filter(|b| **b == b'\n').count();
        SourceError::NotText {
            message: format!("is not UTF-8 text: byte {:#04x} at line {line}", bytes[at]),
            shown: String::from_utf8_lossy(bytes).into_owned(),
            at,
        }
    })
}

/// Reads, parses and checks the program in `path`.
pub fn check_path(path: &Path, options: &Options) -> Result<Checked, Rejected> {
    let name = path.display().to_string();
    let text = match read_source(path) {
        Ok(t) => t,
        Err(e) => {
            let mut sources = SourceMap::new();
            let (message, text, span) = match e {
                SourceError::Io(e) => (format!("cannot read {name}: {e}"), String::new(), 0..0),
                SourceError::NotText { message, shown, at } => (
                    format!("{name} {message}"),
                    shown,
                    at..at + char::REPLACEMENT_CHARACTER.len_utf8(),
                ),
            };
            let id = sources.add(name.clone(), text.as_str());
            let code = if text.is_empty() {
                code::IO
            } else {
                code::PARSE
            };
            let mut d = Diag::error(
                Kind::Check,
                code,
                Span::new(id, span.start, span.end),
                message,
            );
            if !text.is_empty() {
                d.label = "here".into();
                d.help = Some("a program is UTF-8 text: save it as UTF-8".into());
            }
            return Err(Rejected {
                sources,
                diags: vec![d],
            });
        }
    };
    let mut session = Session::new(options.clone());
    let dir = path.parent().map(Path::to_path_buf);
    let stmts = session.check_input(&name, &text, dir)?;
    Ok(Checked {
        sources: session.ctx.sources.clone(),
        stmts,
        decls: session.take_decls(),
        warnings: session.take_warnings(),
        module_files: session.module_files(),
    })
}

/// Parses and checks a program given as text, named `name` in diagnostics.
pub fn check_source(name: &str, text: &str, options: &Options) -> Result<Checked, Rejected> {
    let mut session = Session::new(options.clone());
    let stmts = session.check_more(name, text)?;
    Ok(Checked {
        sources: session.ctx.sources.clone(),
        stmts,
        decls: session.take_decls(),
        warnings: session.take_warnings(),
        module_files: session.module_files(),
    })
}
