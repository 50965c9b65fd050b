//! The checker's context: every name declared so far with its kind, the
//! robot, sensors, world and tasks, and the state of the walk (scopes, the
//! active `with`, the function being instantiated).
//!
//! Invariants: the context only grows by declarations in source order; a
//! [`Ctx`] is cloned before a REPL input and restored if it is rejected, so it
//! holds nothing that cannot be cloned. Lookup order is fixed (innermost
//! scope first) and nothing is iterated in hash order.

use crate::diag::code;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::PathBuf;
use std::sync::Arc;

use super::builtins::{self, SensorKind, Signature};
use super::types::{TaskSet, Ty};
use super::Options;
use crate::diag::{Diag, Kind};
use crate::syntax::ast::{Block, Ident, Stmt};
use crate::syntax::span::{SourceMap, Span};

/// What a name stands for.
#[derive(Clone, PartialEq, Debug)]
pub enum Item {
    /// A variable (`let`, a `for` variable, a function parameter) of this kind.
    Var(Ty),
    /// A named frame.
    Frame,
    /// A task: index into [`Ctx::tasks`].
    Task(usize),
    /// A sensor: index into [`Ctx::sensors`].
    Sensor(usize),
    /// A function: index into [`Ctx::fns`].
    Function(usize),
}

impl Item {
    /// The kind of value the name gives in an expression.
    pub fn ty(&self, ctx: &Ctx) -> Ty {
        match self {
            Item::Var(t) => t.clone(),
            Item::Frame => Ty::Frame,
            Item::Task(i) => Ty::Task(TaskSet::one(*i)),
            Item::Sensor(i) => Ty::Sensor(ctx.sensors[*i].kind),
            Item::Function(_) => Ty::Function,
        }
    }

    /// A word for the kind of declaration, for messages.
    pub fn word(&self) -> &'static str {
        match self {
            Item::Var(_) => "variable",
            Item::Frame => "frame",
            Item::Task(_) => "task",
            Item::Sensor(_) => "sensor",
            Item::Function(_) => "function",
        }
    }
}

/// What a name is, looked up as a task.
#[derive(Clone, Debug)]
pub enum TaskRef {
    /// A task: index into [`Ctx::tasks`].
    Task(usize),
    /// A variable that holds one of several tasks, which one known only
    /// when the program runs.
    Several(TaskSet),
    /// A function parameter of unknown kind (no error to report).
    Unknown,
    /// Something else, declared there.
    Other(Item, Span),
    /// Not declared.
    Missing,
}

/// Which task is active at a point of the program, as far as the checker
/// knows: a task can be changed (`switch`, `T.AXIS.PARAM = v`) only while
/// it is the active one.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Active {
    /// No `with` is running.
    Nothing,
    /// This task (index into [`Ctx::tasks`]) is active.
    Task(usize),
    /// Not known here (a function body checked for any caller, a `with` of
    /// a parameter of unknown kind): the interpreter checks at run time.
    Unknown,
}

/// A declared name.
#[derive(Clone, Debug)]
pub struct Binding {
    /// The name.
    pub name: String,
    /// Where it was declared.
    pub span: Span,
    /// What it is.
    pub item: Item,
    /// Its value in SI units when it is a constant quantity.
    pub konst: Option<f64>,
    /// Where its value lives, for a variable or a frame.
    pub var: Option<super::typed::Var>,
}

/// The declared robot.
#[derive(Clone, Debug)]
pub struct RobotInfo {
    /// Which robot; `None` for a constructor the checker does not know
    /// (already reported).
    pub model: Option<crate::spec::RobotKind>,
    /// The declaration.
    pub span: Span,
    /// The control cycle in seconds, when constant.
    pub cycle: Option<f64>,
    /// The robot's corrective limits, when constant: `limits[accel][rot]`,
    /// velocity (m/s, rad/s) then acceleration (m/s², rad/s²), each for
    /// translational then rotational axes.
    pub limits: [[Option<f64>; 2]; 2],
    /// The position loop (omega in 1/s, zeta) when constant: the
    /// decoupled robot's as declared, the arm's as described; the
    /// predictor's model of it by default.
    pub servo: Option<(f64, f64)>,
}

/// A declared sensor.
#[derive(Clone, Debug)]
pub struct SensorInfo {
    /// Its name.
    pub name: String,
    /// Its kind.
    pub kind: SensorKind,
    /// The declaration's name.
    pub span: Span,
    /// The dead time in seconds and where it is given, when constant.
    pub delay: Option<(f64, Span)>,
}

/// One object of the world.
#[derive(Clone, Debug)]
pub struct WorldObjectInfo {
    /// Its name, if it has one.
    pub name: Option<String>,
    /// The constructor, `spring` or `plane`.
    pub signature: &'static Signature,
    /// For a spring, the axis it acts along.
    pub axis: Option<usize>,
    /// The entry.
    pub span: Span,
}

/// The world block.
#[derive(Clone, Debug)]
pub struct WorldInfo {
    /// The `world { }` statement.
    pub span: Span,
    /// The objects in order.
    pub objects: Vec<WorldObjectInfo>,
}

/// One axis of a task.
#[derive(Clone, Debug)]
pub struct AxisInfo {
    /// The controller at this point of the program (declared or switched to).
    pub controller: &'static Signature,
    /// The other controllers the axis may be under at this point: those of
    /// a `switch` that may or may not have run (in a branch, in a loop's
    /// body, through a variable that holds one of several tasks), or of the
    /// controller it replaced.
    pub alternatives: Vec<&'static Signature>,
    /// Where the axis was declared (`None` for an unlisted axis).
    pub declared: Option<Span>,
}

impl AxisInfo {
    /// Every controller the axis may be under here, `controller` first.
    pub fn possible(&self) -> impl Iterator<Item = &'static Signature> + '_ {
        std::iter::once(self.controller).chain(self.alternatives.iter().copied())
    }

    /// The same controllers, in the same order, declared at the same place.
    pub fn same_as(&self, other: &AxisInfo) -> bool {
        self.declared == other.declared
            && self.alternatives.len() == other.alternatives.len()
            && self
                .possible()
                .zip(other.possible())
                .all(|(a, b)| std::ptr::eq(a, b))
    }

    /// Adds the controllers `other` may be under; true if one was new.
    pub fn widen(&mut self, other: &AxisInfo) -> bool {
        let mut widened = false;
        for sig in other.possible() {
            if !self.possible().any(|s| std::ptr::eq(s, sig)) {
                self.alternatives.push(sig);
                widened = true;
            }
        }
        widened
    }
}

/// A function instantiation: the function, its arguments' kinds, the task
/// active and `Ctx::axes_hash` at the call.
pub type MemoKey = (usize, Vec<Ty>, Active, u64);
/// An instantiation's result and the axes it changed, as it left them.
pub type MemoEntry = (Ty, Vec<AxisChange>);

/// Axis `axis` of task `task` and what it is (or was) under.
#[derive(Clone, Debug)]
pub struct AxisChange {
    /// The task's index.
    pub task: usize,
    /// The axis, 0..6.
    pub axis: usize,
    /// Its controllers.
    pub info: AxisInfo,
}

/// A declared task.
#[derive(Clone, Debug)]
pub struct TaskInfo {
    /// Its name.
    pub name: String,
    /// Where it was declared.
    pub span: Span,
    /// The six axes, `x y z rx ry rz`.
    pub axes: Vec<AxisInfo>,
}

/// A declared function.
#[derive(Clone, Debug)]
pub struct FnInfo {
    /// Its name.
    pub name: Ident,
    /// Its parameters.
    pub params: Vec<Ident>,
    /// Its body.
    pub body: Arc<Block>,
    /// The number of global bindings visible in its body.
    pub visible: usize,
}

/// A module being or having been loaded.
#[derive(Clone, Debug)]
pub struct ModuleInfo {
    /// The canonical path.
    pub path: PathBuf,
    /// The dotted name as first written.
    pub name: String,
    /// False while its statements are being checked (a cycle if used again).
    pub done: bool,
}

/// Where a file came from.
#[derive(Clone, Debug)]
pub struct FileState {
    /// The directory `use NAME` looks in.
    pub dir: Option<PathBuf>,
    /// True for a module (no robot, world or motion at its top level).
    pub in_module: bool,
    /// For a module of the embedded standard library, its folder there
    /// (`""` at the top): its own `use NAME` looks there, not in `dir`.
    pub embedded_folder: Option<String>,
}

/// How deep function calls are checked before giving up (recursion).
pub const MAX_CALL_DEPTH: usize = 8;

/// How many function instantiations one program may need before the rest
/// are taken as unknown (a guard against recursion that fans out).
pub const MAX_INSTANTIATIONS: usize = 20_000;

/// The whole state of the checker.
#[derive(Clone, Debug)]
pub struct Ctx {
    /// Where modules are.
    pub options: Options,
    /// Every file read.
    pub sources: SourceMap,
    /// Diagnostics found so far.
    pub diags: Vec<Diag>,
    /// Top-level names in declaration order.
    pub globals: Vec<Binding>,
    /// Name to the newest global binding of that name.
    pub global_index: BTreeMap<String, usize>,
    /// Block scopes, innermost last.
    pub locals: Vec<Vec<Binding>>,
    /// How many globals are visible (all, except inside a function body).
    pub visible_globals: usize,
    /// The robot.
    pub robot: Option<RobotInfo>,
    /// The sensors in declaration order.
    pub sensors: Vec<SensorInfo>,
    /// The world.
    pub world: Option<WorldInfo>,
    /// The tasks in declaration order.
    pub tasks: Vec<TaskInfo>,
    /// The functions in declaration order.
    pub fns: Vec<FnInfo>,
    /// Top-level declarations of every file read, for "used before declared".
    pub later: BTreeMap<String, Span>,
    /// Names assigned anywhere: a `let` of such a name is no constant.
    pub reassigned: BTreeSet<String>,
    /// The tasks each variable assigned again was found to hold, by the
    /// span of its declaration: what it may hold from its `let` on (the
    /// input is checked again while an assignment widens one).
    pub task_vars: BTreeMap<Span, TaskSet>,
    /// True once an assignment gave a variable a task `task_vars` did not
    /// have for it: this pass's kinds of it were too narrow.
    pub task_vars_widened: bool,
    /// For each loop (its body's span), the controllers its tasks' axes may
    /// be under at the end of its body: a second pass starts from them,
    /// and a pass that widens one is checked again (`task_vars_widened`).
    pub loop_ends: BTreeMap<Span, Vec<AxisChange>>,
    /// For each loop being checked, innermost last: where its changes of
    /// axes start in `axes_log`, and the axes' controllers at its `break`s
    /// and `continue`s so far.
    pub loop_exits: Vec<(usize, Vec<AxisChange>)>,
    /// For each function being checked, innermost last: where its changes
    /// of axes start in `axes_log`, and the axes it changed as they were at
    /// each of its `return`s so far (a switch after a `return` that may be
    /// taken may not run).
    pub fn_exits: Vec<(usize, Vec<Vec<AxisChange>>)>,
    /// Every change of a task's axis, with the value it replaced, in order
    /// (`Ctx::set_axis`): a branch or a loop is undone and merged from it.
    pub axes_log: Vec<AxisChange>,
    /// A sum of a hash of every task's every axis as it is now: the state a
    /// function's call is checked in, for its memo.
    pub axes_hash: u64,
    /// The `with` being checked.
    pub active_with: Option<Span>,
    /// The task active at this point (a `with`, or the REPL's `:with`).
    pub active: Active,
    /// The REPL's `:with` task and its axes as declared, restored when it ends.
    pub repl_with: Option<(usize, Vec<AxisInfo>)>,
    /// One entry per function instantiation being checked: its return kind so far.
    pub returns: Vec<Option<(Ty, Span)>>,
    /// How many loops (`while`, `repeat`, `for`) enclose the statement being
    /// checked, within the function being checked: where `break` and
    /// `continue` may stand.
    pub loops: u32,
    /// Results of function instantiations by function, argument kinds and `with`.
    /// (The key also holds `axes_hash` at the call; the value, besides the
    /// result, the axes the call changed, as they are after it: a call's
    /// `switch` is its effect.)
    pub memo: HashMap<MemoKey, MemoEntry>,
    /// The first motion, `with` or `wait` seen without a robot.
    pub robotless: Option<Span>,
    /// The first sensor, world, task or motion statement of the main file.
    pub first_robot_user: Option<Span>,
    /// Modules loaded or loading, in first-use order.
    pub modules: Vec<ModuleInfo>,
    /// The modules' statements, each module once, in first-use order.
    pub module_stmts: Vec<Stmt>,
    /// The typed declarations of the current input (see [`super::typed`]).
    pub typed: super::typed::Decls,
    /// What the current input's names and expressions resolve to, as found.
    pub resolved: super::typed::Resolved,
    /// The file being checked.
    pub file: FileState,
    /// Kinds of top-level expression statements of the last input.
    pub top_kinds: Vec<(Span, Ty)>,
    /// The calls of user functions being checked, innermost last.
    pub call_sites: Vec<Span>,
    /// Function instantiations checked so far (bounded by [`MAX_INSTANTIATIONS`]).
    pub instantiations: usize,
    /// Calls that found their own instantiation still being checked (a
    /// recursion), so far: each took its value as unknown.
    pub recursion_hits: usize,
    /// When `Some`, the kind of every expression checked, with its span
    /// (for editors: [`super::query`]).
    pub recorded: Option<Vec<(Span, Ty)>>,
    /// The values of the vectors written as tuples of constants, and of
    /// `joints(...)` of constants, by span (a plane's constant normal and a
    /// constant joint target are checked).
    pub tuple_konsts: HashMap<Span, Vec<f64>>,
}

impl Ctx {
    /// An empty context.
    pub fn new(options: Options) -> Ctx {
        Ctx {
            options,
            sources: SourceMap::new(),
            diags: Vec::new(),
            globals: Vec::new(),
            global_index: BTreeMap::new(),
            locals: Vec::new(),
            visible_globals: usize::MAX,
            robot: None,
            sensors: Vec::new(),
            world: None,
            tasks: Vec::new(),
            fns: Vec::new(),
            later: BTreeMap::new(),
            reassigned: BTreeSet::new(),
            task_vars: BTreeMap::new(),
            task_vars_widened: false,
            loop_ends: BTreeMap::new(),
            loop_exits: Vec::new(),
            fn_exits: Vec::new(),
            axes_log: Vec::new(),
            axes_hash: 0,
            active_with: None,
            active: Active::Nothing,
            repl_with: None,
            returns: Vec::new(),
            loops: 0,
            memo: HashMap::new(),
            robotless: None,
            first_robot_user: None,
            modules: Vec::new(),
            module_stmts: Vec::new(),
            typed: super::typed::Decls::default(),
            resolved: super::typed::Resolved::default(),
            file: FileState {
                dir: None,
                in_module: false,
                embedded_folder: None,
            },
            top_kinds: Vec::new(),
            call_sites: Vec::new(),
            instantiations: 0,
            recursion_hits: 0,
            recorded: None,
            tuple_konsts: HashMap::new(),
        }
    }

    /// Records an error.
    pub fn error(
        &mut self,
        code: crate::diag::Code,
        span: Span,
        message: impl Into<String>,
    ) -> &mut Diag {
        let mut diag = Diag::error(Kind::Check, code, span, message);
        if let Some(&site) = self.call_sites.last() {
            if site.file == span.file {
                diag.related.push((site, "in this call".into()));
            }
        }
        self.diags.push(diag);
        let last = self.diags.len() - 1;
        &mut self.diags[last]
    }

    /// Records a finished diagnostic.
    pub fn push(&mut self, diag: Diag) {
        self.diags.push(diag);
    }

    /// Records the typed declaration of the statement at `span`; `None`
    /// (the call did not resolve) must follow an error already reported.
    pub fn record(&mut self, span: Span, decl: Option<super::typed::Decl>) {
        match decl {
            Some(d) => {
                self.typed.decls.insert(span, d);
            }
            None => self.unresolved(span),
        }
    }

    /// Records what `id` stands for when it names a declared task, sensor
    /// or function (not a variable holding one).
    /// or function (not a variable holding one); and where its value lives
    /// when it names a variable.
    pub fn note_slot(&mut self, id: &crate::syntax::ast::Ident) {
        use super::typed::Slot;
        let Some(b) = self.lookup(&id.name) else {
            return;
        };
        let slot = match (&b.item, b.var) {
            (_, Some(var)) => {
                self.resolved.vars.push((id.span, var));
                return;
            }
            (Item::Task(i), None) => Slot::Task(*i),
            (Item::Sensor(i), None) => Slot::Sensor(*i),
            (Item::Function(i), None) => Slot::Function(*i),
            (Item::Var(_) | Item::Frame, None) => return,
        };
        self.typed.names.insert(id.span, slot);
    }

    /// An internal error unless an error is reported: a declaration that
    /// passed the checks but did not resolve.
    pub fn unresolved(&mut self, span: Span) {
        if !self.diags.iter().any(Diag::is_error) {
            self.push(Diag::error(
                Kind::Internal,
                crate::diag::code::INTERNAL,
                span,
                "the checker did not resolve this declaration",
            ));
        }
    }

    /// The binding of a visible name: innermost scope first, then globals.
    pub fn lookup(&self, name: &str) -> Option<&Binding> {
        for scope in self.locals.iter().rev() {
            if let Some(b) = scope.iter().rev().find(|b| b.name == name) {
                return Some(b);
            }
        }
        let i = *self.global_index.get(name)?;
        if i < self.visible_globals {
            return Some(&self.globals[i]);
        }
        // Shadowed by a newer global invisible here: look for an older one.
        self.globals[..self.visible_globals.min(self.globals.len())]
            .iter()
            .rev()
            .find(|b| b.name == name)
    }

    /// Gives a visible variable a new kind (a task variable assigned another task).
    pub fn set_var_ty(&mut self, name: &str, ty: Ty) {
        for scope in self.locals.iter_mut().rev() {
            if let Some(b) = scope.iter_mut().rev().find(|b| b.name == name) {
                b.item = Item::Var(ty);
                return;
            }
        }
        if let Some(&i) = self.global_index.get(name) {
            self.globals[i].item = Item::Var(ty);
        }
    }

    /// Gives each variable of `task_vars` declared before this input all
    /// the tasks it was found to hold (an assignment in this input widened
    /// a variable of an earlier one).
    pub fn widen_task_vars(&mut self, task_vars: &BTreeMap<Span, TaskSet>) {
        for b in &mut self.globals {
            if let (Item::Var(Ty::Task(held)), Some(all)) = (&b.item, task_vars.get(&b.span)) {
                b.item = Item::Var(Ty::Task(held.union(all)));
            }
        }
    }

    /// Marks a visible variable as no longer constant.
    pub fn forget_konst(&mut self, name: &str) {
        for scope in self.locals.iter_mut().rev() {
            if let Some(b) = scope.iter_mut().rev().find(|b| b.name == name) {
                b.konst = None;
                return;
            }
        }
        if let Some(&i) = self.global_index.get(name) {
            self.globals[i].konst = None;
        }
    }

    /// Declares a name in the current scope; an error if the scope has it
    /// already or it is built in.
    pub fn declare(&mut self, name: &Ident, item: Item, konst: Option<f64>) {
        if builtins::RESERVED.contains(&name.name.as_str())
            || builtins::FUNCTIONS.iter().any(|(f, _)| *f == name.name)
        {
            self.error(
                code::NAME,
                name.span,
                format!("`{}` is a built-in name and cannot be declared", name.name),
            )
            .label = "built in".into();
            return;
        }
        let existing = match self.locals.last() {
            Some(scope) => scope.iter().find(|b| b.name == name.name).map(|b| b.span),
            None => self
                .global_index
                .get(&name.name)
                .map(|&i| self.globals[i].span),
        };
        if let Some(first) = existing {
            let d = self.error(
                code::REDECLARED,
                name.span,
                format!("`{}` is declared twice", name.name),
            );
            d.label = "declared again here".into();
            d.related.push((first, "first declared here".into()));
            d.help = Some("choose another name, or assign with `name = value`".into());
            return;
        }
        let var = matches!(item, Item::Var(_) | Item::Frame).then(|| self.next_var());
        if let Some(var) = var {
            self.resolved.vars.push((name.span, var));
        }
        let binding = Binding {
            name: name.name.clone(),
            span: name.span,
            item,
            konst,
            var,
        };
        match self.locals.last_mut() {
            Some(scope) => scope.push(binding),
            None => {
                self.global_index
                    .insert(name.name.clone(), self.globals.len());
                self.globals.push(binding);
            }
        }
    }

    /// Where a variable declared now lives: the next global, or the next
    /// local of the frame (counting the variables of every enclosing scope
    /// of the function, or of the top level's blocks).
    fn next_var(&self) -> super::typed::Var {
        use super::typed::Var;
        if self.locals.is_empty() {
            return Var::Global(self.globals.len());
        }
        let declared = self.locals.iter().flatten();
        Var::Local(declared.filter(|b| b.var.is_some()).count())
    }

    /// Every name visible now, for suggestions.
    pub fn visible_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self
            .locals
            .iter()
            .flatten()
            .map(|b| b.name.as_str())
            .collect();
        names.extend(
            self.globals[..self.visible_globals.min(self.globals.len())]
                .iter()
                .map(|b| b.name.as_str()),
        );
        for name in builtins::builtin_values() {
            names.push(name);
        }
        names.extend(builtins::FUNCTIONS.iter().map(|(f, _)| *f));
        names
    }

    /// Refuses a change of task `t` (`what` is the change, for the message)
    /// unless `t` is the active task; `span` is the change.
    pub fn only_active(&mut self, t: usize, span: Span, what: &str) {
        let name = self.tasks[t].name.clone();
        let decl = self.tasks[t].span;
        let active = match self.active {
            Active::Task(a) if a == t => return,
            Active::Unknown => return,
            Active::Task(a) => Some(self.tasks[a].name.clone()),
            Active::Nothing => None,
        };
        let message = match &active {
            Some(a) => format!("{what} `{name}` while task `{a}` is active"),
            None => format!("{what} `{name}` outside its `with`"),
        };
        let d = self.error(code::INACTIVE, span, message);
        d.label = format!("`{name}` is not active here");
        d.related.push((decl, "declared here".into()));
        d.help = Some(format!(
            "only the active task can be changed, and the change lasts until the end of its `with`: write it inside `with {name} {{ ... }}`, or change the declaration"
        ));
    }

    /// What `name` is as a task: a task declared or passed to a function.
    pub fn task_ref(&self, name: &str) -> TaskRef {
        match self.lookup(name) {
            Some(b) => match &b.item {
                Item::Task(i) => TaskRef::Task(*i),
                Item::Var(Ty::Task(set)) => match set.single() {
                    Some(i) => TaskRef::Task(i),
                    None => TaskRef::Several(set.clone()),
                },
                Item::Var(Ty::Unknown) => TaskRef::Unknown,
                other => TaskRef::Other(other.clone(), b.span),
            },
            None => TaskRef::Missing,
        }
    }
}
