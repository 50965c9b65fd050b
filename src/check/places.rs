//! Places: assignments to variables, `T.AXIS.PARAM` (the parameters of the
//! controller an axis has at that point of the program, `setpoint` naming
//! its set point) and `world.NAME.PARAM` (a world object's parameters, the
//! single unnamed spring as `world.spring`).

use super::builtins::{self, Param, Signature, ValueRule};
use super::context::{Ctx, Item, TaskRef, WorldInfo, WorldObjectInfo};
use super::types::{TaskSet, Ty};
use crate::diag::code;
use crate::diag::suggest;
use crate::syntax::ast::{Expr, Ident};
use crate::syntax::span::Span;
use crate::units::Dim;

/// A parameter reached through a dotted place.
pub struct PlaceParam {
    /// The parameter.
    pub param: &'static Param,
    /// True on a rotational axis.
    pub rot: bool,
}

impl Ctx {
    /// Checks `target = value`: a variable (same kind as declared), or a
    /// parameter place `T.AXIS.PARAM` / `world.NAME.PARAM`.
    pub fn assign(&mut self, target: &[Ident], value: &Expr, span: Span) {
        if let Some(place) = super::typed::place(target) {
            self.typed.places.insert(span, place);
        }
        match target {
            [var] => self.assign_var(var, value),
            [root, field] => self.assign_field(root, field, value, span),
            [_, _, _] => self.assign_param(target, value, span),
            _ => {
                self.expr(value);
                self.error(code::ASSIGN, span, "this place cannot be assigned")
                    .label = "not assignable".into();
            }
        }
    }

    /// `var = value`: a declared variable, given a value of its kind (any
    /// task for a variable that holds a task).
    fn assign_var(&mut self, var: &Ident, value: &Expr) {
        let v = self.expr(value);
        self.note_slot(var);
        let Some(b) = self.lookup(&var.name).map(|b| (b.item.clone(), b.span)) else {
            self.assign_undeclared(var);
            return;
        };
        match b.0 {
            Item::Var(ty) => {
                let tasks = matches!((&ty, &v.ty), (Ty::Task(_), Ty::Task(_)));
                if ty != v.ty && !ty.is_unknown() && !v.ty.is_unknown() && !tasks {
                    let d = self.error(
                        code::UNIT,
                        value.span,
                        format!("`{}` holds {ty}, but this is {}", var.name, v.ty),
                    );
                    d.label = format!("this is {}", v.ty);
                    d.related.push((b.1, "declared here".into()));
                }
                if let (Ty::Task(held), Ty::Task(given)) = (&ty, &v.ty) {
                    self.widen_task_var(&var.name, b.1, held, given);
                }
                self.forget_konst(&var.name);
            }
            item => {
                let d = self.error(
                    code::ASSIGN,
                    var.span,
                    format!("`{}` is a {} and cannot be assigned", var.name, item.word()),
                );
                d.label = "not a variable".into();
                d.related.push((b.1, "declared here".into()));
            }
        }
    }

    /// A variable `name` declared at `decl` that holds one of the tasks
    /// `held` is assigned one of `given`: if that is a task it was not
    /// known to hold, it holds both from now on, and the input is checked
    /// again with it holding both from its declaration on (its uses before
    /// this assignment, in a loop, were checked with too few).
    fn widen_task_var(&mut self, name: &str, decl: Span, held: &TaskSet, given: &TaskSet) {
        if held.holds(given) {
            return;
        }
        let all = held.union(given);
        let known = self
            .task_vars
            .get(&decl)
            .map_or(all.clone(), |k| k.union(&all));
        // a pass again only if this widens what the next one assumes (so
        // the passes end: each adds a task to a variable)
        if self.task_vars.get(&decl) != Some(&known) {
            self.task_vars.insert(decl, known);
            self.task_vars_widened = true;
        }
        self.set_var_ty(name, Ty::Task(all));
    }

    /// Reports an assignment to a name not declared (yet): a built-in value,
    /// a name declared later, or an unknown one.
    fn assign_undeclared(&mut self, var: &Ident) {
        if builtins::builtin_values().any(|n| n == var.name) {
            let d = self.error(
                code::ASSIGN,
                var.span,
                format!("`{}` is built in and cannot be assigned", var.name),
            );
            d.label = "built in".into();
        } else if self
            .later
            .get(&var.name)
            .is_some_and(|s| s.file == var.span.file && s.start > var.span.start)
        {
            self.unknown_name(var);
        } else {
            let s = suggest(&var.name, self.visible_names()).map(str::to_string);
            let d = self.error(
                code::ASSIGN,
                var.span,
                format!("assignment to undeclared variable `{}`", var.name),
            );
            d.label = "not declared".into();
            d.help = Some(match s {
                Some(s) => format!(
                    "did you mean `{s}`? To declare a new variable write `let {} = ...`",
                    var.name
                ),
                None => format!("declare it first: `let {} = ...`", var.name),
            });
        }
    }

    /// `root.field = value`: a sensor's parameter; anything else (a task
    /// axis, a field, a reading) cannot be assigned.
    fn assign_field(&mut self, root: &Ident, field: &Ident, value: &Expr, span: Span) {
        if self.sensor_place(root, field, value) {
            return;
        }
        self.expr(value);
        let what = match self.lookup(&root.name).map(|b| b.item.clone()) {
            Some(Item::Task(_) | Item::Var(Ty::Task(_))) => {
                let d = self.error(
                    code::ASSIGN,
                    span,
                    "a task axis is given a controller with `switch`",
                );
                d.label = "cannot assign".into();
                d.help = Some(format!("write `switch {}.{} to force(...)`, or assign a parameter: `{}.{}.setpoint = ...`", root.name, field.name, root.name, field.name));
                return;
            }
            Some(_) => "a field",
            None if matches!(root.name.as_str(), "force" | "pos") => "a reading",
            None => {
                self.unknown_name(root);
                return;
            }
        };
        let d = self.error(code::ASSIGN, span, format!("{what} cannot be assigned"));
        d.label = format!("`{}.{}` is read only", root.name, field.name);
    }

    /// `T.AXIS.PARAM = value` or `world.NAME.PARAM = value`.
    fn assign_param(&mut self, target: &[Ident], value: &Expr, span: Span) {
        let v = self.expr(value);
        let Some(found) = self.place(target, true) else {
            // neither a task nor the world: nothing to assign
            let root = &target[0];
            match self.lookup(&root.name).map(|b| (b.item.word(), b.span)) {
                // a misspelt task is named as one (found by the fuzzer: it
                // ran and failed with an internal error)
                None => self.unknown_task(root),
                Some((word, decl)) => {
                    let d = self.error(
                        code::ASSIGN,
                        span,
                        format!("`{}` is a {word}; only a task's or the world's parameters can be assigned", root.name),
                    );
                    d.label = "not assignable".into();
                    d.related.push((decl, "declared here".into()));
                }
            }
            return;
        };
        let Some(PlaceParam { param, rot }) = found else {
            return;
        };
        match self.task_ref(&target[0].name) {
            TaskRef::Task(t) => {
                self.param_within_robot_limit(param.name, &v, rot, value.span);
                self.only_active(t, span, "a change of task");
            }
            TaskRef::Several(_) => self.param_within_robot_limit(param.name, &v, rot, value.span),
            _ => {}
        }
        self.arg_value(param, value, rot);
    }

    /// Checks `S.PARAM = v` for a force-torque sensor `S` and one of its
    /// parameters that a program may change while it runs (the declared
    /// tool load, the contact threshold of `zero`); false if `root` is not a
    /// force-torque sensor.
    fn sensor_place(&mut self, root: &Ident, field: &Ident, value: &Expr) -> bool {
        self.note_slot(root);
        let kind = match self.lookup(&root.name).map(|b| b.item.clone()) {
            Some(Item::Sensor(i)) => self.sensors[i].kind,
            // a sensor passed to a function or held by a variable
            Some(Item::Var(Ty::Sensor(kind))) => kind,
            // a parameter of unknown kind: checked again for each call
            Some(Item::Var(Ty::Unknown)) => {
                self.expr(value);
                return true;
            }
            _ => return false,
        };
        if kind != builtins::SensorKind::ForceTorque {
            return false;
        }
        let sig = builtins::find(builtins::sensors(), "force_torque")
            .expect("force_torque is in the sensor table");
        match sig.param(&field.name).filter(|p| p.assignable) {
            Some(param) => {
                self.arg_value(param, value, false);
            }
            None => {
                self.expr(value);
                let names: Vec<&str> = sig
                    .params
                    .iter()
                    .filter(|p| p.assignable)
                    .map(|p| p.name)
                    .collect();
                let d = self.error(
                    code::ASSIGN,
                    field.span,
                    format!(
                        "`{}.{}` cannot be assigned while the program runs",
                        root.name, field.name
                    ),
                );
                d.label = "not assignable".into();
                d.help = Some(format!(
                    "a force-torque sensor's assignable parameters are {}",
                    names.join(", ")
                ));
            }
        }
        true
    }

    /// Reads the dimension of `T.AXIS.PARAM` or `world.NAME.PARAM` in an
    /// expression: `None` if the root is neither a task nor `world`.
    pub fn param_place(&mut self, path: &[Ident; 3]) -> Option<Option<Dim>> {
        let found = self.place(path, false)?;
        Some(
            found.and_then(|PlaceParam { param, rot }| match param.rule {
                ValueRule::Quantity {
                    translational,
                    rotational,
                } => Some(if rot { rotational } else { translational }),
                _ => {
                    let d = self.error(
                        code::KIND,
                        path[2].span,
                        format!("`{}` is not a quantity and cannot be read", param.name),
                    );
                    d.label = "not a quantity".into();
                    None
                }
            }),
        )
    }

    /// Resolves a three-part place. `None`: not a task or world place;
    /// `Some(None)`: an error was reported.
    fn place(&mut self, path: &[Ident], assign: bool) -> Option<Option<PlaceParam>> {
        let [root, middle, name] = path else {
            return None;
        };
        // a variable holding some task: where it lives, for the interpreter
        self.note_slot(root);
        let task = self.task_ref(&root.name);
        if let TaskRef::Unknown = task {
            return Some(None);
        }
        if let TaskRef::Task(_) | TaskRef::Several(_) = task {
            return self.axis_place(root, middle, name, assign);
        }
        self.world_place(root, middle, name, assign)
    }

    /// `T.AXIS.PARAM`: a parameter of the controller the axis has here, or
    /// its set point; `assign` if it is to be changed.
    fn axis_place(
        &mut self,
        root: &Ident,
        middle: &Ident,
        name: &Ident,
        assign: bool,
    ) -> Option<Option<PlaceParam>> {
        let (tasks, a) = self.task_axis(root, middle)?;
        let t = tasks[0];
        if !self.one_param(&tasks, a, [root, middle, name]) {
            return Some(None);
        }
        let sig = self.tasks[t].axes[a].controller;
        let rot = builtins::is_rotational(a);
        let param = if name.name == "setpoint" {
            self.set_point_param(t, a, [root, middle, name])
        } else {
            self.controller_param(sig, [root, middle, name])
        };
        let Some(param) = param else {
            return Some(None);
        };
        if assign && !param.assignable {
            let d = self.error(
                code::ASSIGN,
                name.span,
                format!("`{}` cannot be changed while the program runs", param.name),
            );
            d.label = "fixed".into();
            d.help = Some(format!(
                "switch to a new controller: `switch {}.{} to {}(...)`",
                root.name, middle.name, sig.name
            ));
            return Some(None);
        }
        Some(Some(PlaceParam { param, rot }))
    }

    /// True if `PARAM` of axis `a` (`path`: `T.AXIS.PARAM`) is one
    /// parameter, of one unit, in each of the `tasks` `T` may hold (always
    /// for one task); otherwise reports that which one the run will reach
    /// is not known, and so neither its unit.
    fn one_param(&mut self, tasks: &[usize], a: usize, path: [&Ident; 3]) -> bool {
        let [root, middle, name] = path;
        let param_of = |sig: &'static Signature| match name.name.as_str() {
            "setpoint" => sig.set_point.and_then(|p| sig.param(p)),
            other => sig.param(other),
        };
        // every controller each task may have the axis under here
        let pairs: Vec<(usize, &'static Signature)> = tasks
            .iter()
            .flat_map(|&t| self.tasks[t].axes[a].possible().map(move |sig| (t, sig)))
            .collect();
        let sigs: Vec<&'static Signature> = pairs.iter().map(|&(_, sig)| sig).collect();
        let first = param_of(sigs[0]);
        let same = sigs.iter().all(|&sig| {
            sig.name == sigs[0].name
                || matches!((param_of(sig), first), (Some(p), Some(f))
                    if p.rule == f.rule && p.assignable == f.assignable)
        });
        if same {
            return true;
        }
        // the controllers, each with the tasks that have it here
        let mut by_controller: Vec<(&str, Vec<String>)> = Vec::new();
        for &(t, sig) in &pairs {
            let task = format!("`{}`", self.tasks[t].name);
            match by_controller.iter_mut().find(|(c, _)| *c == sig.name) {
                Some((_, ts)) => ts.push(task),
                None => by_controller.push((sig.name, vec![task])),
            }
        }
        let modes: Vec<String> = by_controller
            .iter()
            .map(|(c, ts)| format!("{c} in {}", ts.join(", ")))
            .collect();
        let words: Vec<&str> = by_controller.iter().map(|(c, _)| *c).collect();
        if let [t] = tasks[..] {
            self.no_single_unit_here(t, a, path, &words);
            return false;
        }
        let related = self.axis_labels(&pairs, a, &middle.name);
        let place = format!("{}.{}.{}", root.name, middle.name, name.name);
        let named = format!(
            "{}.{}.{}",
            self.tasks[tasks[0]].name, middle.name, name.name
        );
        let d = self.error(
            code::UNIT,
            name.span,
            format!(
                "`{place}` has no single unit: `{}` may hold tasks whose axis {} is under different control ({})",
                root.name,
                middle.name,
                modes.join("; ")
            ),
        );
        d.label = format!("{} control", words.join(" or "));
        d.related = related;
        d.help = Some(format!(
            "which task `{}` holds is known only when the program runs; give axis {} the same controller in these tasks, or name the task: `{named}`",
            root.name, middle.name
        ));
        false
    }

    /// One label a task of `pairs` (task, controller), at its axis `a`'s
    /// declaration: the controllers it may be under here (a switch may have
    /// left it under several).
    fn axis_labels(
        &self,
        pairs: &[(usize, &'static Signature)],
        a: usize,
        axis: &str,
    ) -> Vec<(Span, String)> {
        let mut per_task: Vec<(usize, Vec<&str>)> = Vec::new();
        for &(t, sig) in pairs {
            match per_task.iter_mut().find(|(k, _)| *k == t) {
                Some((_, sigs)) => sigs.push(sig.name),
                None => per_task.push((t, vec![sig.name])),
            }
        }
        per_task
            .iter()
            .map(|(t, sigs)| {
                let task = &self.tasks[*t];
                let at = task.axes[a].declared.unwrap_or(task.span);
                let here = if sigs.len() > 1 { " here" } else { "" };
                let text = format!(
                    "`{}.{axis}` under {} control{here}",
                    task.name,
                    sigs.join(" or ")
                );
                (at, text)
            })
            .collect()
    }

    /// Reports that `PARAM` of axis `a` of task `t` (`path`) has no single
    /// unit here: a `switch` may or may not have run, leaving the axis
    /// under any of the controllers `words`.
    fn no_single_unit_here(&mut self, t: usize, a: usize, path: [&Ident; 3], words: &[&str]) {
        let [root, middle, name] = path;
        let place = format!("{}.{}.{}", root.name, middle.name, name.name);
        let task = &self.tasks[t];
        let declared = task.axes[a].declared.unwrap_or(task.span);
        let d = self.error(
            code::UNIT,
            name.span,
            format!(
                "`{place}` has no single unit here: axis {} of `{}` may be under {} control, as a `switch` may or may not have run (in a branch, in a loop, or through a variable holding one of several tasks)",
                middle.name,
                task.name,
                words.join(" or ")
            ),
        );
        d.label = format!("{} control", words.join(" or "));
        d.related.push((declared, "declared here".into()));
        d.help = Some(format!(
            "switch axis {} on every path that reaches this (both branches of an `if`, before a loop), or read it where the switch has surely run",
            middle.name
        ));
    }

    /// The set point of axis `a` of task `t` (`path`: `T.AXIS.setpoint`);
    /// `None` if its controller has none (reported).
    fn set_point_param(&mut self, t: usize, a: usize, path: [&Ident; 3]) -> Option<&'static Param> {
        let [root, middle, name] = path;
        let sig = self.tasks[t].axes[a].controller;
        if let Some(p) = sig.set_point.and_then(|p| sig.param(p)) {
            return Some(p);
        }
        let declared = self.tasks[t].axes[a].declared;
        let d = self.error(
            code::SETPOINT,
            name.span,
            format!(
                "`{}.{}` is under `{}` control, which has no set point",
                root.name, middle.name, sig.name
            ),
        );
        d.label = "no set point".into();
        if let Some(decl) = declared {
            d.related.push((decl, "axis declared here".into()));
        }
        d.help = Some(format!(
            "switch the axis first, e.g. `switch {}.{} to force(10 N, stiffness: 1000 N/m)`",
            root.name, middle.name
        ));
        None
    }

    /// The parameter `PARAM` of an axis's controller `sig` (`path`:
    /// `T.AXIS.PARAM`); `None` if it has none of that name (reported).
    fn controller_param(
        &mut self,
        sig: &'static Signature,
        path: [&Ident; 3],
    ) -> Option<&'static Param> {
        let [root, middle, name] = path;
        if let Some(p) = sig.param(&name.name) {
            return Some(p);
        }
        let mut names: Vec<&str> = sig.params.iter().map(|p| p.name).collect();
        if sig.set_point.is_some() {
            names.push("setpoint");
        }
        let s = suggest(&name.name, names.iter().copied());
        let d = self.error(
            code::PARAM,
            name.span,
            format!(
                "`{}` control of `{}.{}` has no parameter `{}`",
                sig.name, root.name, middle.name, name.name
            ),
        );
        d.label = "unknown parameter".into();
        d.help = Some(match s {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!("its parameters are {}", names.join(", ")),
        });
        None
    }

    /// `world.NAME.PARAM`: `None` if `root` is not the world.
    fn world_place(
        &mut self,
        root: &Ident,
        middle: &Ident,
        name: &Ident,
        assign: bool,
    ) -> Option<Option<PlaceParam>> {
        if root.name != "world" || self.lookup("world").is_some() {
            return None;
        }
        let Some(world) = self.world.clone() else {
            let d = self.error(code::WORLD, root.span, "the program has no world");
            d.label = "no world declared".into();
            d.help = Some(
                "declare it: `world { spring(axis: z, at: 0 mm, stiffness: 1000 N/m) }`".into(),
            );
            return Some(None);
        };
        let Some(object) = self.world_object_of(&world, middle, name) else {
            return Some(None);
        };
        Some(self.world_param(&object, name, assign))
    }

    /// The world object `middle` names: a named one, or the single unnamed
    /// object of that kind; `None` if there is none (reported). `name` is
    /// the parameter sought, for the help.
    fn world_object_of(
        &mut self,
        world: &WorldInfo,
        middle: &Ident,
        name: &Ident,
    ) -> Option<WorldObjectInfo> {
        let named = world
            .objects
            .iter()
            .find(|o| o.name.as_deref() == Some(middle.name.as_str()));
        if let Some(o) = named {
            return Some(o.clone());
        }
        if builtins::find(builtins::world_objects(), &middle.name).is_some() {
            return self.unnamed_world_object(world, middle, name);
        }
        let names: Vec<&str> = world
            .objects
            .iter()
            .filter_map(|o| o.name.as_deref())
            .collect();
        let s = suggest(&middle.name, names.iter().copied());
        let d = self.error(
            code::WORLD,
            middle.span,
            format!("the world has no object `{}`", middle.name),
        );
        d.label = "unknown".into();
        d.help = Some(match s {
            Some(s) => format!("did you mean `{s}`?"),
            None if names.is_empty() => "only named objects (`table = plane(...)`) and a single unnamed `spring` can be reached".into(),
            None => format!("its named objects are {}", names.join(", ")),
        });
        None
    }

    /// The single unnamed object of kind `middle` (`world.spring`); `None`
    /// if there is none or several (reported).
    fn unnamed_world_object(
        &mut self,
        world: &WorldInfo,
        middle: &Ident,
        name: &Ident,
    ) -> Option<WorldObjectInfo> {
        let unnamed: Vec<&WorldObjectInfo> = world
            .objects
            .iter()
            .filter(|o| o.name.is_none() && o.signature.name == middle.name)
            .collect();
        match unnamed.len() {
            1 => Some(unnamed[0].clone()),
            0 => {
                let d = self.error(
                    code::WORLD,
                    middle.span,
                    format!("the world has no unnamed {}", middle.name),
                );
                d.label = "none".into();
                d.related.push((world.span, "the world".into()));
                None
            }
            _ => {
                let spans: Vec<Span> = unnamed.iter().map(|o| o.span).collect();
                let d = self.error(
                    code::WORLD,
                    middle.span,
                    format!("the world has several unnamed {}s: which one?", middle.name),
                );
                d.label = "ambiguous".into();
                for s in spans {
                    d.related.push((s, "one of them".into()));
                }
                d.help = Some(format!(
                    "name them: `name = {}(...)`, then write `world.name.{}`",
                    middle.name, name.name
                ));
                None
            }
        }
    }

    /// The parameter `name` of world object `object`; `assign` if it is to
    /// be changed. `None`: an error was reported.
    fn world_param(
        &mut self,
        object: &WorldObjectInfo,
        name: &Ident,
        assign: bool,
    ) -> Option<PlaceParam> {
        let sig = object.signature;
        let Some(param) = sig.param(&name.name) else {
            let names: Vec<&str> = sig.params.iter().map(|p| p.name).collect();
            let s = suggest(&name.name, names.iter().copied());
            let d = self.error(
                code::PARAM,
                name.span,
                format!("a {} has no parameter `{}`", sig.name, name.name),
            );
            d.label = "unknown parameter".into();
            d.help = Some(match s {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("its parameters are {}", names.join(", ")),
            });
            return None;
        };
        if assign && !param.assignable {
            let d = self.error(
                code::ASSIGN,
                name.span,
                format!(
                    "the `{}` of a {} cannot be changed while the program runs",
                    param.name, sig.name
                ),
            );
            d.label = "fixed".into();
            return None;
        }
        let rot = object.axis.is_some_and(builtins::is_rotational);
        Some(PlaceParam { param, rot })
    }
}
