//! Calls in expressions: of a user function (checked in `stmts`), of a
//! built-in function (its arguments' number, kinds and dimensions, and its
//! value's kind and dimension), or of a name that is not a function.

use super::builtins;
use super::context::{Ctx, Item};
use super::exprs::Val;
use super::types::{describe_dim, Ty};
use crate::diag::code;
use crate::diag::suggest;
use crate::syntax::ast::Call;
use crate::syntax::span::Span;
use crate::units::Dim;

impl Ctx {
    /// A call in an expression: of a user function, or of a built-in one.
    pub(super) fn call(&mut self, call: &Call) -> Val {
        self.note_slot(&call.callee);
        let name = call.callee.name.as_str();
        if let Some((item, decl)) = self.lookup(name).map(|b| (b.item.clone(), b.span)) {
            return match item {
                Item::Function(f) => self.call_fn(f, call),
                _ => {
                    let what = item.word();
                    let d = self.error(
                        code::KIND,
                        call.callee.span,
                        format!("`{name}` is a {what}, not a function"),
                    );
                    d.label = "not callable".into();
                    d.related.push((decl, format!("declared here as a {what}")));
                    Val::unknown()
                }
            };
        }
        if let Some(b) = super::typed::Builtin::from_name(name) {
            self.resolved.builtins.push((call.callee.span, b));
            return self.builtin(call);
        }
        if builtins::controller(name).is_some()
            || builtins::find(builtins::sensors(), name).is_some()
            || builtins::find(builtins::robots(), name).is_some()
            || builtins::find(builtins::world_objects(), name).is_some()
        {
            let d = self.error(
                code::KIND,
                call.callee.span,
                format!("`{name}(...)` cannot be used as a value here"),
            );
            d.label = "not a value".into();
            d.help = Some(if builtins::controller(name).is_some() {
                format!("a controller is given to a task axis: `task T in F {{ z: {name}(...) }}` or `switch T.z to {name}(...)`")
            } else {
                "robots, sensors and world objects are declared: `robot = ...`, `sensor S = ...`, `world { ... }`".into()
            });
            return Val::unknown();
        }
        let mut candidates = self.visible_names();
        candidates.extend(builtins::FUNCTIONS.iter().map(|(f, _)| *f));
        let s = suggest(name, candidates).map(str::to_string);
        let d = self.error(
            code::NAME,
            call.callee.span,
            format!("unknown function `{name}`"),
        );
        d.label = "not declared".into();
        d.help = s.map(|s| format!("did you mean `{s}`?"));
        for arg in &call.args {
            self.expr(&arg.value);
        }
        Val::unknown()
    }

    /// Checks the arguments of a built-in function (positional only).
    fn builtin(&mut self, call: &Call) -> Val {
        let name = call.callee.name.as_str();
        let mut vals = Vec::new();
        for arg in &call.args {
            if let Some(n) = &arg.name {
                let d = self.error(
                    code::ARG,
                    n.span,
                    format!("`{name}` takes no named arguments"),
                );
                d.label = "named".into();
                d.help = Some(format!("write the value alone: {}", signature_of(name)));
            }
            vals.push(self.expr(&arg.value));
        }
        let args: Vec<(&Val, Span)> = vals
            .iter()
            .zip(call.args.iter().map(|a| a.value.span))
            .collect();
        if !self.builtin_arity(name, call, args.len())
            || args.iter().any(|(v, _)| v.ty.is_unknown())
        {
            return unchecked_builtin(name);
        }
        // a joint vector of constants, as a tuple of constants: a target
        // of `move ptp` is held to the joints' ranges
        if name == "joints" {
            if let Some(qs) = vals.iter().map(|v| v.konst).collect::<Option<Vec<f64>>>() {
                self.tuple_konsts.insert(call.span, qs);
            }
        }
        match name {
            "abs" | "floor" | "round" => self.rounding(name, &args),
            "sqrt" => self.sqrt(&args, call.span),
            "sin" | "cos" | "tan" => self.trigonometric(name, &args),
            "atan2" => {
                if let Some(d) = self.want_quantity(name, &args[0]) {
                    self.want(
                        &args[1],
                        d,
                        "`atan2(y, x)` takes two values of one dimension",
                    );
                }
                Val::quantity(Dim::ANGLE)
            }
            "min" | "max" | "clamp" => {
                let Some(d) = self.want_quantity(name, &args[0]) else {
                    return Val::unknown();
                };
                for a in &args[1..] {
                    self.want(a, d, &format!("`{name}` takes values of one dimension"));
                }
                if name == "clamp" {
                    self.clamp_bounds(&args);
                }
                Val::quantity(d)
            }
            "trans" => self.all_of(
                &args,
                Dim::LENGTH,
                "`trans(x, y, z)` takes lengths",
                Ty::Frame,
            ),
            "rot_x" | "rot_y" | "rot_z" | "rpy" => self.all_of(
                &args,
                Dim::ANGLE,
                &format!("`{name}` takes angles"),
                Ty::Frame,
            ),
            "joints" => self.all_of(
                &args,
                Dim::ANGLE,
                "`joints` takes six joint angles",
                Ty::Joints,
            ),
            "assert" => self.assert_args(&args),
            "print" => self.print_args(&args),
            _ => Val::unknown(),
        }
    }

    /// Whether built-in `name` is given `given` arguments, a number it
    /// takes; reports it if not.
    fn builtin_arity(&mut self, name: &str, call: &Call, given: usize) -> bool {
        let Some(&(_, fewest, most, words)) = ARITIES.iter().find(|(n, ..)| *n == name) else {
            return true;
        };
        if (fewest..=most).contains(&given) {
            return true;
        }
        let d = self.error(
            code::ARITY,
            call.span,
            format!(
                "`{name}` takes {words} {}, given {given}",
                if words == "1" {
                    "argument"
                } else {
                    "arguments"
                },
            ),
        );
        d.label = "wrong number of arguments".into();
        d.help = Some(signature_of(name).to_string());
        false
    }

    /// `abs`, `floor`, `round`: a quantity of the same dimension.
    /// Refuses constant bounds of `clamp(x, lo, hi)` with lo above hi,
    /// between which no value is (the run would give hi).
    fn clamp_bounds(&mut self, args: &[(&Val, Span)]) {
        let [_, (lo, lo_at), (hi, hi_at)] = args else {
            return;
        };
        let (Some(l), Some(h)) = (lo.konst, hi.konst) else {
            return;
        };
        if l > h {
            let d = self.error(
                code::RANGE,
                *lo_at,
                "the low bound of `clamp(x, lo, hi)` is above its high bound",
            );
            d.label = "the low bound".into();
            d.related.push((*hi_at, "the high bound, below it".into()));
            d.help = Some("give the bounds low first: `clamp(x, lo, hi)`".into());
        }
    }

    fn rounding(&mut self, name: &str, args: &[(&Val, Span)]) -> Val {
        let Some(d) = self.want_quantity(name, &args[0]) else {
            return Val::unknown();
        };
        let f: fn(f64) -> f64 = match name {
            "abs" => f64::abs,
            "floor" => f64::floor,
            _ => f64::round,
        };
        Val {
            ty: Ty::Quantity(d),
            konst: args[0].0.konst.map(f),
        }
    }

    /// `sqrt`: of a quantity whose unit has every power even.
    fn sqrt(&mut self, args: &[(&Val, Span)], span: Span) -> Val {
        let Some(d) = self.want_quantity("sqrt", &args[0]) else {
            return Val::unknown();
        };
        match d.sqrt() {
            Some(h) => self.finite(
                Val {
                    ty: Ty::Quantity(h),
                    konst: args[0].0.konst.map(f64::sqrt),
                },
                span,
            ),
            None => {
                let e = self.error(
                    code::UNIT,
                    args[0].1,
                    format!("the square root of {} has no dimension", describe_dim(d)),
                );
                e.label = "odd power".into();
                e.help = Some("`sqrt` needs every power of the unit even, e.g. m^2".into());
                Val::unknown()
            }
        }
    }

    /// `sin`, `cos`, `tan`: of an angle (or a plain number, in radians).
    fn trigonometric(&mut self, name: &str, args: &[(&Val, Span)]) -> Val {
        match args[0].0.ty {
            Ty::Quantity(d) if d == Dim::ANGLE || d.is_none() => {}
            _ => self.want(&args[0], Dim::ANGLE, &format!("`{name}` takes an angle")),
        }
        let f: fn(f64) -> f64 = match name {
            "sin" => f64::sin,
            "cos" => f64::cos,
            _ => f64::tan,
        };
        Val {
            ty: Ty::Quantity(Dim::NONE),
            konst: args[0].0.konst.map(f),
        }
    }

    /// A built-in whose arguments all have dimension `dim` (`message`
    /// otherwise) and that gives a value of kind `ty`.
    fn all_of(&mut self, args: &[(&Val, Span)], dim: Dim, message: &str, ty: Ty) -> Val {
        for a in args {
            self.want(a, dim, message);
        }
        Val::of(ty)
    }

    /// `assert(condition)` or `assert(condition, "message")`.
    fn assert_args(&mut self, args: &[(&Val, Span)]) -> Val {
        self.want_bool(args[0].0, args[0].1, "the condition of `assert`");
        if let Some(m) = args.get(1) {
            if m.0.ty != Ty::Str {
                let d = self.error(code::KIND, m.1, "the message of `assert` must be a string");
                d.label = format!("this is {}", m.0.ty);
            }
        }
        Val::of(Ty::Nothing)
    }

    /// `print(...)`: of values.
    fn print_args(&mut self, args: &[(&Val, Span)]) -> Val {
        for a in args {
            if a.0.ty == Ty::Nothing {
                self.error(code::KIND, a.1, "this gives no value to print")
                    .label = "no value".into();
            }
        }
        Val::of(Ty::Nothing)
    }

    fn want_quantity(&mut self, name: &str, arg: &(&Val, Span)) -> Option<Dim> {
        match arg.0.ty {
            Ty::Quantity(d) => Some(d),
            Ty::Unknown => None,
            ref other => {
                let d = self.error(code::KIND, arg.1, format!("`{name}` takes a quantity"));
                d.label = format!("this is {other}");
                None
            }
        }
    }
}

fn signature_of(name: &str) -> &'static str {
    builtins::FUNCTIONS
        .iter()
        .find(|(f, _)| *f == name)
        .map_or("", |(_, s)| s)
}

/// The built-in functions that take a fixed number of arguments: the
/// fewest, the most, and that number in words (`print` takes any).
const ARITIES: &[(&str, usize, usize, &str)] = &[
    ("abs", 1, 1, "1"),
    ("sqrt", 1, 1, "1"),
    ("sin", 1, 1, "1"),
    ("cos", 1, 1, "1"),
    ("tan", 1, 1, "1"),
    ("floor", 1, 1, "1"),
    ("round", 1, 1, "1"),
    ("rot_x", 1, 1, "1"),
    ("rot_y", 1, 1, "1"),
    ("rot_z", 1, 1, "1"),
    ("atan2", 2, 2, "2"),
    ("min", 2, usize::MAX, "2 or more"),
    ("max", 2, usize::MAX, "2 or more"),
    ("clamp", 3, 3, "3"),
    ("trans", 3, 3, "3"),
    ("rpy", 3, 3, "3"),
    ("joints", 6, 6, "6"),
    ("assert", 1, 2, "1 or 2"),
];

/// The value of a built-in call whose arguments could not be checked (a
/// wrong number, or one of unknown kind): its kind where it has one.
fn unchecked_builtin(name: &str) -> Val {
    match name {
        "trans" | "rot_x" | "rot_y" | "rot_z" | "rpy" => Val::of(Ty::Frame),
        "joints" => Val::of(Ty::Joints),
        "print" | "assert" => Val::of(Ty::Nothing),
        _ => Val::unknown(),
    }
}
