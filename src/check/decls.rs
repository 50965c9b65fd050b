//! Calls of signatures from the [`builtins`] tables: robots, sensors, world
//! objects and controllers, with named and positional arguments, the
//! dimension rule per axis kind, required parameters, ranges of constants,
//! and warnings for parameters that have no effect.

use super::builtins::{self, Effect, Fallback, Need, Param, Range, Signature, ValueRule};
use super::context::{Ctx, Item};
use super::exprs::{unit_help, Val};
use super::types::{describe_dim, Ty};
use crate::diag::code;
use crate::diag::{suggest, Diag};
use crate::syntax::ast::{Arg, Expr, ExprKind, Ident};
use crate::syntax::span::Span;
use crate::units::{Dim, Quantity};

/// One argument matched to its parameter.
#[derive(Clone, Debug)]
pub struct Given {
    /// The parameter.
    pub param: &'static Param,
    /// The checked value.
    pub val: Val,
    /// The bare word, for a choice.
    pub word: Option<String>,
    /// The whole argument.
    pub span: Span,
    /// The value.
    pub value_span: Span,
    /// The value as written: what the interpreter evaluates.
    pub expr: Expr,
}

impl Ctx {
    /// Checks a call of `sig`: matches the arguments to parameters and checks
    /// each; `rot` selects the rotational dimensions.
    pub fn signature_call(
        &mut self,
        sig: &'static Signature,
        callee: &Ident,
        args: &[Arg],
        rot: bool,
    ) -> Vec<Given> {
        let mut given: Vec<Given> = Vec::new();
        let mut misspelled: Vec<&'static str> = Vec::new();
        let mut positional = sig.positional();
        for arg in args {
            let param = match &arg.name {
                None => match positional.next() {
                    Some(p) => p,
                    None => {
                        self.extra_positional(sig, arg);
                        continue;
                    }
                },
                Some(name) => match sig.param(&name.name) {
                    Some(p) => p,
                    None => {
                        if let Some(s) = suggest(&name.name, sig.params.iter().map(|p| p.name)) {
                            misspelled.push(s);
                        }
                        self.unknown_param(sig, name);
                        self.expr(&arg.value);
                        continue;
                    }
                },
            };
            if let Some(first) = given.iter().find(|g| g.param.name == param.name) {
                let first = first.span;
                let d = self.error(
                    code::ARG,
                    arg.span,
                    format!("`{}` is given twice", param.name),
                );
                d.label = "given again".into();
                d.related.push((first, "first given here".into()));
                self.expr(&arg.value);
                continue;
            }
            let (val, word) = self.arg_value(param, &arg.value, rot);
            given.push(Given {
                param,
                val,
                word,
                span: arg.span,
                value_span: arg.value.span,
                expr: arg.value.clone(),
            });
        }
        self.required(sig, callee, &given, &misspelled);
        if sig.group == builtins::Group::Controller {
            self.effects(sig, &given);
        }
        given
    }

    /// An unnamed argument beyond the signature's positional ones.
    fn extra_positional(&mut self, sig: &Signature, arg: &Arg) {
        let names: Vec<&str> = sig.positional().map(|p| p.name).collect();
        let d = self.error(
            code::ARG,
            arg.span,
            match names.len() {
                0 => format!("`{}` takes only named arguments", sig.name),
                n => format!(
                    "`{}` takes {n} unnamed argument(s) ({})",
                    sig.name,
                    names.join(", ")
                ),
            },
        );
        d.label = "name this argument".into();
        let named: Vec<&str> = sig
            .params
            .iter()
            .filter(|p| !p.positional)
            .map(|p| p.name)
            .collect();
        d.help = Some(format!(
            "write `NAME: value`; `{}` takes {}",
            sig.name,
            named.join(", ")
        ));
        self.expr(&arg.value);
    }

    fn unknown_param(&mut self, sig: &Signature, name: &Ident) {
        let names: Vec<&str> = sig.params.iter().map(|p| p.name).collect();
        let elsewhere = builtins::controllers()
            .iter()
            .any(|c| c.param(&name.name).is_some());
        let d = self.error(
            code::PARAM,
            name.span,
            if elsewhere && sig.group == builtins::Group::Controller {
                format!("`{}` does not apply to `{}` control", name.name, sig.name)
            } else {
                format!("`{}` has no parameter `{}`", sig.name, name.name)
            },
        );
        d.label = "unknown parameter".into();
        d.help = Some(match suggest(&name.name, names.iter().copied()) {
            Some(s) => format!("did you mean `{s}`?"),
            None if names.is_empty() => format!("`{}` takes no parameters", sig.name),
            None => format!("`{}` takes {}", sig.name, names.join(", ")),
        });
    }

    /// Checks one argument's value against its parameter's rule; returns the
    /// value and, for a choice, the word.
    pub fn arg_value(&mut self, param: &Param, e: &Expr, rot: bool) -> (Val, Option<String>) {
        match param.rule {
            ValueRule::Quantity {
                translational,
                rotational,
            } => {
                let want = if rot { rotational } else { translational };
                self.quantity_arg(param, e, want, (translational, rotational), rot)
            }
            ValueRule::Choice(words) => self.choice_arg(param, e, words),
            ValueRule::Sensor(kind) => self.sensor_arg(param, e, kind),
            ValueRule::Axis => self.axis_arg(param, e),
            ValueRule::Vector3(dim) => self.vector3_arg(param, e, dim),
        }
    }

    /// A quantity argument of dimension `want` (`dims`: the parameter's
    /// translational and rotational dimensions).
    fn quantity_arg(
        &mut self,
        param: &Param,
        e: &Expr,
        want: Dim,
        (translational, rotational): (Dim, Dim),
        rot: bool,
    ) -> (Val, Option<String>) {
        let v = self.expr(e);
        match &v.ty {
            Ty::Quantity(d) if *d == want => {
                self.range(&format!("`{}`", param.name), param.range, &v, e.span);
                if let Some(x) = v.konst.filter(|x| param.range.contains(*x)) {
                    match param.name {
                        "c" => self.pole_for_cycle(x, e.span, false),
                        "sensor_delay" => self.delay_for_cycle(x, e.span, None),
                        _ => {}
                    }
                }
            }
            Ty::Unknown => {}
            found => {
                let found = found.clone();
                let what = if param.positional {
                    format!("the set point of `{}`", sig_name(param))
                } else {
                    format!("`{}`", param.name)
                };
                let d = self.error(
                    code::UNIT,
                    e.span,
                    format!("{what} expects {}, found {found}", describe_dim(want)),
                );
                d.label = format!("this is {found}");
                let mut help = unit_help(want);
                if let Ty::Quantity(fd) = found {
                    if fd == translational && rot {
                        help.push_str(" (a rotational axis takes angles and torques)");
                    } else if fd == rotational && !rot {
                        help.push_str(" (a translational axis takes lengths and forces)");
                    }
                }
                d.help = Some(help);
            }
        }
        (v, None)
    }

    /// A word argument, one of `words`.
    fn choice_arg(&mut self, param: &Param, e: &Expr, words: &[&str]) -> (Val, Option<String>) {
        match &e.kind {
            ExprKind::Name(id) if words.contains(&id.name.as_str()) => {
                (Val::unknown(), Some(id.name.clone()))
            }
            _ => {
                let written = match &e.kind {
                    ExprKind::Name(id) => Some(id.name.clone()),
                    _ => None,
                };
                let d = self.error(
                    code::CHOICE,
                    e.span,
                    format!("`{}` is one of {}", param.name, words.join(", ")),
                );
                d.label = "not one of these".into();
                d.help = Some(
                    match written
                        .as_deref()
                        .and_then(|w| suggest(w, words.iter().copied()))
                    {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => format!(
                            "write one of these words bare, e.g. `{}: {}`",
                            param.name, words[0]
                        ),
                    },
                );
                (Val::unknown(), None)
            }
        }
    }

    /// A sensor argument: the name of a declared sensor of `kind`.
    fn sensor_arg(
        &mut self,
        param: &Param,
        e: &Expr,
        kind: super::SensorKind,
    ) -> (Val, Option<String>) {
        let ExprKind::Name(id) = &e.kind else {
            self.error(
                code::KIND,
                e.span,
                format!(
                    "`{}` takes the name of a {} sensor",
                    param.name,
                    kind.name()
                ),
            )
            .label = "not a sensor name".into();
            return (Val::unknown(), None);
        };
        self.note_slot(id);
        match self.lookup(&id.name).map(|b| (b.item.clone(), b.span)) {
            Some((Item::Sensor(i), _)) if self.sensors[i].kind == kind => {
                (Val::of(Ty::Sensor(kind)), None)
            }
            Some((Item::Var(Ty::Sensor(k)), _)) if k == kind => (Val::of(Ty::Sensor(kind)), None),
            Some((Item::Var(Ty::Unknown), _)) => (Val::unknown(), None),
            Some((Item::Sensor(i), decl)) => {
                let other = self.sensors[i].kind;
                let d = self.error(
                    code::KIND,
                    e.span,
                    format!(
                        "`{}` is a {} sensor, but `{}` needs a {} sensor",
                        id.name,
                        other.name(),
                        param.name,
                        kind.name()
                    ),
                );
                d.label = format!("a {} sensor", other.name());
                d.related.push((decl, "declared here".into()));
                d.help = Some(format!(
                    "declare one: `sensor gap = {}(period: 2 ms)`",
                    kind.name()
                ));
                (Val::unknown(), None)
            }
            Some((item, decl)) => {
                let d = self.error(
                    code::KIND,
                    e.span,
                    format!("`{}` is a {}, not a sensor", id.name, item.word()),
                );
                d.label = "not a sensor".into();
                d.related.push((decl, "declared here".into()));
                (Val::unknown(), None)
            }
            None => {
                self.unknown_sensor(id, e.span, kind);
                (Val::unknown(), None)
            }
        }
    }

    /// Reports `id` as no declared sensor of `kind`, suggesting a near name.
    fn unknown_sensor(&mut self, id: &Ident, span: Span, kind: super::SensorKind) {
        let names: Vec<&str> = self
            .sensors
            .iter()
            .filter(|s| s.kind == kind)
            .map(|s| s.name.as_str())
            .collect();
        let s = suggest(&id.name, names.iter().copied()).map(str::to_string);
        let d = self.error(code::NAME, span, format!("unknown sensor `{}`", id.name));
        d.label = "not declared".into();
        d.help = Some(match s {
            Some(s) => format!("did you mean `{s}`?"),
            None => format!(
                "declare it first: `sensor {} = {}(period: 2 ms)`",
                id.name,
                kind.name()
            ),
        });
    }

    /// An axis argument: a bare axis name.
    fn axis_arg(&mut self, param: &Param, e: &Expr) -> (Val, Option<String>) {
        match &e.kind {
            ExprKind::Name(id) if builtins::axis_index(&id.name).is_some() => {
                (Val::unknown(), Some(id.name.clone()))
            }
            ExprKind::Name(id) => {
                self.bad_axis(id);
                (Val::unknown(), None)
            }
            _ => {
                self.error(
                    code::KIND,
                    e.span,
                    format!("`{}` takes a bare axis name", param.name),
                )
                .help = Some("write one of x, y, z, rx, ry, rz".into());
                (Val::unknown(), None)
            }
        }
    }

    /// A vector of three quantities of dimension `dim`.
    fn vector3_arg(&mut self, param: &Param, e: &Expr, dim: Dim) -> (Val, Option<String>) {
        let v = self.expr(e);
        match &v.ty {
            Ty::Vector(dims) if dims.len() == 3 && dims.iter().all(|d| *d == dim) => {
                if param.name == "normal" {
                    self.normal_not_zero(e);
                }
            }
            Ty::Unknown => {}
            found => {
                let found = found.clone();
                let unit = if dim.is_none() {
                    String::new()
                } else {
                    format!(" {dim}")
                };
                let d = self.error(
                    code::KIND,
                    e.span,
                    format!(
                        "`{}` expects a vector of three, each {}, found {found}",
                        param.name,
                        describe_dim(dim)
                    ),
                );
                d.label = format!("this is {found}");
                d.help = Some(format!("write `(0{unit}, 0{unit}, 1{unit})`"));
            }
        }
        (v, None)
    }

    /// Refuses a plane's normal written as a constant vector of length zero
    /// (or not a number): it has no direction.
    fn normal_not_zero(&mut self, e: &Expr) {
        let Some(xs) = self.tuple_konsts.get(&e.span) else {
            return;
        };
        let norm = xs.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 0.0 {
            return;
        }
        let d = self.error(code::RANGE, e.span, "the plane's normal must not be zero");
        d.label = "no direction".into();
        d.help = Some(
            "the normal points out of the surface, e.g. `normal: (0, 0, 1)` for a table".into(),
        );
    }

    /// Reports a constant double pole c too fast for the robot's constant
    /// cycle: the filter of eq. 14-16 needs c T < 1. `default`: c was not
    /// given, `span` is the controller that takes it by default.
    fn pole_for_cycle(&mut self, c: f64, span: Span, default: bool) {
        let Some((cycle, robot)) = self.robot.as_ref().and_then(|r| Some((r.cycle?, r.span)))
        else {
            return;
        };
        if c * cycle >= 1.0 {
            let d = self.error(
                code::RANGE,
                span,
                "`c` is too fast for the control cycle: c * cycle must be below 1",
            );
            d.related.push((robot, "the cycle is set here".into()));
            if default {
                d.label = format!("`c` is {} by default", show(c, Dim::RATE));
                d.help = Some(format!(
                    "allowed: below {}; give a slower pole, e.g. `c: {}`, or a shorter cycle",
                    show(1.0 / cycle, Dim::RATE),
                    show(0.5 / cycle, Dim::RATE)
                ));
            } else {
                d.label = format!("this is {}", show(c, Dim::RATE));
                d.help = Some(format!("allowed: below {}", show(1.0 / cycle, Dim::RATE)));
            }
        }
    }

    /// Reports a constant sensor dead time longer than the predictor's
    /// model holds (`MAX_DELAY_CYCLES` cycles of the robot's constant cycle).
    /// `declared` is the sensor's declaration when the delay is its default.
    fn delay_for_cycle(&mut self, delay: f64, span: Span, declared: Option<Span>) {
        use crate::control::model::MAX_DELAY_CYCLES;
        let Some((cycle, robot)) = self.robot.as_ref().and_then(|r| Some((r.cycle?, r.span)))
        else {
            return;
        };
        let cycles = (delay / cycle).round();
        if cycles > MAX_DELAY_CYCLES as f64 {
            let d = self.error(
                code::RANGE,
                span,
                format!(
                    "the sensor dead time of {cycles} cycles exceeds the {MAX_DELAY_CYCLES} cycles the predictor models"
                ),
            );
            d.label = match declared {
                Some(_) => "the sensor's dead time is this controller's model".into(),
                None => format!("this is {}", show(delay, Dim::TIME)),
            };
            if let Some(s) = declared {
                d.related.push((s, "the dead time is given here".into()));
            }
            d.help = Some(format!(
                "allowed: up to {}",
                show(MAX_DELAY_CYCLES as f64 * cycle, Dim::TIME)
            ));
            d.related.push((robot, "the cycle is set here".into()));
        }
    }

    /// Reports a constant outside a parameter's range.
    pub fn range(&mut self, name: &str, range: Range, v: &Val, span: Span) {
        let (Some(x), Ty::Quantity(dim)) = (v.konst, &v.ty) else {
            return;
        };
        if !range.contains(x) {
            let shown = show(x, *dim);
            let d = self.error(
                code::RANGE,
                span,
                format!("{name} must be {}", range.describe()),
            );
            d.label = format!("this is {shown}");
            d.help = Some(format!("allowed: {}", range.describe()));
        }
    }

    fn required(
        &mut self,
        sig: &'static Signature,
        callee: &Ident,
        given: &[Given],
        misspelled: &[&str],
    ) {
        let law = given
            .iter()
            .find(|g| g.param.name == "law")
            .and_then(|g| g.word.clone())
            .unwrap_or_else(|| builtins::LAWS[0].to_string());
        let has = |n: &str| given.iter().any(|g| g.param.name == n);
        let mut groups_done: Vec<&'static [&'static str]> = Vec::new();
        for p in &sig.params {
            let missing = match p.need {
                Need::Required => !has(p.name),
                Need::ByLaw(laws) => laws.contains(&law.as_str()) && !has(p.name),
                Need::Optional => false,
                Need::OneOf(group) => {
                    if !groups_done.contains(&group) {
                        groups_done.push(group);
                        self.one_of(sig, callee, group, given);
                    }
                    false
                }
            };
            if missing && !misspelled.contains(&p.name) {
                let example = example_value(p, false);
                let why = match p.need {
                    Need::ByLaw(_) => format!(" with `law: {law}`"),
                    _ => String::new(),
                };
                let d = self.error(
                    code::MISSING,
                    callee.span,
                    format!("`{}` needs `{}`{why}", sig.name, p.name),
                );
                d.label = format!("`{}` missing", p.name);
                d.help = Some(format!("add `{}: {example}` ({})", p.name, p.doc));
            }
        }
    }

    fn one_of(&mut self, sig: &Signature, callee: &Ident, group: &[&str], given: &[Given]) {
        let present: Vec<&Given> = given
            .iter()
            .filter(|g| group.contains(&g.param.name))
            .collect();
        let list = group
            .iter()
            .map(|g| format!("`{g}`"))
            .collect::<Vec<_>>()
            .join(" or ");
        match present.len() {
            0 => {
                let d = self.error(
                    code::MISSING,
                    callee.span,
                    format!("`{}` needs {list}", sig.name),
                );
                d.label = "missing".into();
                d.help = Some(format!("add exactly one of {list}, e.g. `{}: 1`", group[0]));
            }
            1 => {}
            _ => {
                let d = self.error(
                    code::ARG,
                    present[1].span,
                    format!("`{}` takes {list}, not both", sig.name),
                );
                d.label = "given as well".into();
                d.related.push((present[0].span, "first given here".into()));
                d.help = Some("keep one of them".into());
            }
        }
    }

    /// Warns that `param`, when given without `partner`, has no effect.
    pub fn needs_partner(&mut self, given: &[Given], param: &str, partner: &str, example: &str) {
        let Some(g) = given.iter().find(|g| g.param.name == param) else {
            return;
        };
        if given.iter().any(|g| g.param.name == partner) {
            return;
        }
        self.push(
            Diag::warning(
                code::NO_EFFECT,
                g.span,
                format!("`{param}` has no effect without `{partner}`"),
            )
            .with_label("ignored")
            .with_help(format!("give `{partner}` as well, e.g. `{example}`")),
        );
    }

    /// Warns about controller parameters that have no effect with the chosen
    /// law and feedback.
    fn effects(&mut self, sig: &Signature, given: &[Given]) {
        let word = |n: &str, default: &str| {
            given
                .iter()
                .find(|g| g.param.name == n)
                .and_then(|g| g.word.clone())
                .unwrap_or_else(|| default.to_string())
        };
        let law = word("law", builtins::LAWS[0]);
        let feedback = word("feedback", builtins::FEEDBACKS[0]);
        let predictive = law == "predictive";
        for g in given {
            let why = match g.param.effect {
                Effect::Always => None,
                Effect::Predictive if !predictive => Some(format!("with `law: {law}`")),
                Effect::ServoModel if !predictive => Some(format!("with `law: {law}`")),
                Effect::ServoModel if feedback != "model" => {
                    Some(format!("with `feedback: {feedback}` (the position-loop model of eq. 19 is used only with `feedback: model`)"))
                }
                Effect::Laws(laws) if !laws.contains(&law.as_str()) => Some(format!("with `law: {law}`")),
                _ => None,
            };
            if let Some(why) = why {
                self.push(
                    Diag::warning(
                        code::NO_EFFECT,
                        g.span,
                        format!("`{}` has no effect {why}", g.param.name),
                    )
                    .with_label("ignored")
                    .with_help(format!(
                        "remove it, or change the law or feedback of this `{}` controller",
                        sig.name
                    )),
                );
            }
        }
    }

    /// Checks a controller expression for an axis; returns its signature.
    pub fn controller(
        &mut self,
        e: &Expr,
        axis: usize,
        axis_span: Span,
    ) -> Option<&'static Signature> {
        let (callee, args): (&Ident, &[Arg]) = match &e.kind {
            ExprKind::Name(id) => (id, &[]),
            ExprKind::Call(call) => (&call.callee, &call.args),
            _ => {
                let d = self.error(code::KIND, e.span, "expected a controller");
                d.label = "not a controller".into();
                d.help = Some(
                    "write position, velocity(...), force(...), impedance(...) or distance(...)"
                        .into(),
                );
                return None;
            }
        };
        let Some(sig) = builtins::controller(&callee.name) else {
            let names = builtins::controllers().iter().map(|c| c.name);
            let s = suggest(&callee.name, names.clone());
            let d = self.error(
                code::CONTROLLER,
                callee.span,
                format!("unknown controller `{}`", callee.name),
            );
            d.label = "not a controller".into();
            d.help = Some(match s {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("controllers are {}", names.collect::<Vec<_>>().join(", ")),
            });
            for a in args {
                self.expr(&a.value);
            }
            return None;
        };
        let rot = builtins::is_rotational(axis);
        if sig.translational_only && rot {
            let d = self.error(
                code::AXIS,
                callee.span,
                format!("`{}` control works on translational axes only", sig.name),
            );
            d.label = format!("on `{}`", builtins::AXES[axis]);
            d.related.push((axis_span, "a rotational axis".into()));
            d.help = Some("use it on x, y or z".into());
            return None;
        }
        let given = self.signature_call(sig, callee, args, rot);
        match super::typed::controller(sig, &given, e.span) {
            Some(c) => {
                self.typed.controllers.insert(e.span, c);
            }
            None => self.unresolved(e.span),
        }
        self.default_delay(sig, args, &given, callee.span);
        self.default_pole(sig, &given, callee.span);
        self.servo_model(sig, &given, callee.span);
        for g in &given {
            self.param_within_robot_limit(g.param.name, &g.val, rot, g.value_span);
        }
        Some(sig)
    }

    /// Refuses a constant velocity set point, `v_max` or `a_max` of a
    /// controller beyond the robot's corrective limit on the axis: the core
    /// would otherwise cap it (the limits are in `docs/language.md`).
    pub fn param_within_robot_limit(&mut self, param: &str, value: &Val, rot: bool, span: Span) {
        let (what, accel) = match param {
            "v" => ("a velocity set point", false),
            "v_max" => ("`v_max`", false),
            "a_max" => ("`a_max`", true),
            _ => return,
        };
        // a value of the wrong dimension is reported as such, not as a speed
        if value.ty == Ty::Quantity(limit_dim(accel, rot)) {
            self.within_robot_limit(what, value.konst, rot, accel, span);
        }
    }

    /// Refuses a constant speed (or, with `accel`, an acceleration) beyond
    /// the robot's constant limit on a translational or rotational axis.
    pub fn within_robot_limit(
        &mut self,
        what: &str,
        value: Option<f64>,
        rot: bool,
        accel: bool,
        span: Span,
    ) {
        let (Some(value), Some(robot)) = (value, self.robot.as_ref()) else {
            return;
        };
        let (Some(limit), Some(model), robot_span) = (
            robot.limits[accel as usize][rot as usize],
            robot.model,
            robot.span,
        ) else {
            return;
        };
        if value.abs() <= limit * (1.0 + 1e-12) {
            return;
        }
        let dim = limit_dim(accel, rot);
        let kind = if accel { "acceleration" } else { "velocity" };
        let d = self.error(
            code::LIMIT,
            span,
            format!(
                "{what} of {} is beyond the robot's {kind} limit of {}",
                show(value, dim),
                show(limit, dim)
            ),
        );
        d.label = format!("this is {}", show(value, dim));
        d.related.push((
            robot_span,
            format!("the {} robot's limit comes from here", model.name()),
        ));
        d.help = Some(match model {
            crate::spec::RobotKind::ManutecR2 => "the simulated Manutec r2's task-space limits are 0.25 m/s and 2 m/s^2 for translations, 0.5 rad/s and 5 rad/s^2 for rotations".to_string(),
            _ => format!("ask for {} or less, or raise the robot's `{}`", show(limit, dim), if accel { "a_max" } else { "v_max" }),
        });
    }
}

/// The dimension of a velocity or (with `accel`) acceleration limit.
fn limit_dim(accel: bool, rot: bool) -> Dim {
    match (accel, rot) {
        (false, false) => Dim::VELOCITY,
        (false, true) => Dim::ANGULAR_VELOCITY,
        (true, false) => Dim::ACCELERATION,
        (true, true) => Dim::ANGULAR_ACCELERATION,
    }
}

impl Ctx {
    /// A loop controller without `sensor_delay` models its sensor's dead
    /// time: the declared force-torque sensor's, or for distance control the
    /// named distance sensor's; it must fit the predictor's model.
    fn default_delay(&mut self, sig: &Signature, args: &[Arg], given: &[Given], at: Span) {
        if given.iter().any(|g| g.param.name == "sensor_delay") {
            return;
        }
        let sensor = match sig.name {
            "force" | "impedance" => self
                .sensors
                .iter()
                .find(|s| s.kind == builtins::SensorKind::ForceTorque),
            "distance" => args
                .iter()
                .find(|a| a.name.as_ref().is_some_and(|n| n.name == "sensor"))
                .and_then(|a| match &a.value.kind {
                    ExprKind::Name(id) => self.sensors.iter().find(|s| s.name == id.name),
                    _ => None,
                }),
            _ => None,
        };
        if let Some((delay, span)) = sensor.and_then(|s| s.delay) {
            self.delay_for_cycle(delay, at, Some(span));
        }
    }
}

impl Ctx {
    /// The predictor's model of the position loop (eq. 19), `servo_omega`
    /// and `servo_zeta` given or the robot's, when constant: refused, as
    /// the run would refuse it, if its discretisation over the cycle
    /// overflows. `at` is the controller, for values taken by default.
    fn servo_model(&mut self, sig: &Signature, given: &[Given], at: Span) {
        if sig.param("servo_omega").is_none() {
            return;
        }
        let Some(robot) = self.robot.as_ref() else {
            return;
        };
        let (Some(cycle), robot_span) = (robot.cycle, robot.span) else {
            return;
        };
        let find = |name: &str| given.iter().find(|g| g.param.name == name);
        let value = |name: &str, default: Option<f64>| match find(name) {
            Some(g) => g.val.konst.map(|x| (x, g.value_span, true)),
            None => default.map(|x| (x, at, false)),
        };
        let servo = robot.servo;
        let omega = value("servo_omega", servo.map(|s| s.0));
        let zeta = value("servo_zeta", servo.map(|s| s.1));
        let (Some((omega, omega_at, omega_given)), Some((zeta, zeta_at, zeta_given))) =
            (omega, zeta)
        else {
            return;
        };
        if crate::control::model::SecondOrder::new(omega, zeta, cycle).is_finite() {
            return;
        }
        let primary = if omega_given || !zeta_given {
            omega_at
        } else {
            zeta_at
        };
        let d = self.error(
            code::RANGE,
            primary,
            format!(
                "the position-loop model with servo_omega = {} and servo_zeta = {} overflows when discretised",
                show(omega, Dim::RATE),
                crate::units::format_number(zeta)
            ),
        );
        d.label = match (omega_given, zeta_given) {
            (true, _) => format!("this is {}", show(omega, Dim::RATE)),
            (false, true) => format!("this is {}", crate::units::format_number(zeta)),
            (false, false) => "the robot's position loop by default".into(),
        };
        if omega_given && zeta_given {
            d.related.push((zeta_at, "with this servo_zeta".into()));
        } else {
            d.related
                .push((robot_span, "the robot's position loop".into()));
        }
        d.help = Some("the model is of the robot's position loop; the paper's has omega = 50/s and zeta = 0.75".into());
    }

    /// A controller without `c` (at `at`) takes its default pole, which
    /// must fit the cycle as a given one must (the runtime refuses it
    /// whatever the law).
    fn default_pole(&mut self, sig: &Signature, given: &[Given], at: Span) {
        if given.iter().any(|g| g.param.name == "c") {
            return;
        }
        if let Some(Fallback::Num(c)) = sig.param("c").map(|p| p.default) {
            self.pole_for_cycle(c, at, true);
        }
    }
}

/// A value in SI units with its unit, as a person reads it: `10 mm`, `0/s`.
pub fn show(x: f64, d: Dim) -> String {
    let text = Quantity::new(x, d).to_string();
    match text.split_once(" 1/") {
        Some((num, rest)) => format!("{num}/{rest}"),
        None => text,
    }
}

/// An example value for a parameter, for help lines.
pub fn example_value(p: &Param, rot: bool) -> String {
    match p.rule {
        ValueRule::Quantity {
            translational,
            rotational,
        } => {
            let d = if rot { rotational } else { translational };
            example_of(d)
        }
        ValueRule::Choice(words) => words[0].to_string(),
        ValueRule::Sensor(_) => "NAME".into(),
        ValueRule::Axis => "z".into(),
        ValueRule::Vector3(d) => {
            let u = if d.is_none() {
                String::new()
            } else {
                format!(" {d}")
            };
            format!("(0{u}, 0{u}, 1{u})")
        }
    }
}

/// The name of the controller a positional parameter belongs to.
fn sig_name(param: &Param) -> &'static str {
    builtins::controllers()
        .iter()
        .find(|c| c.params.iter().any(|p| std::ptr::eq(p, param)))
        .map_or("the", |c| c.name)
}

/// `1 N`, `50/s`, `1` for a dimension.
pub fn example_of(d: Dim) -> String {
    let text = d.to_string();
    if d.is_none() {
        "1".into()
    } else if let Some(rest) = text.strip_prefix("1/") {
        format!("1/{rest}")
    } else {
        format!("1 {text}")
    }
}
