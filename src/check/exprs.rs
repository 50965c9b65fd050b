//! Expressions: names, readings, operators and calls (in `calls`), with
//! the kind and dimension of every value and constant folding.
//!
//! Every expression gives a [`Val`]: its kind, and its value in SI units when
//! it is a compile-time constant (literals, arithmetic on them, `let` of
//! constants). A non-finite constant is reported where it first arises.

use super::builtins::{self, SensorKind};
use super::context::Ctx;
use super::types::{describe_dim, dim_div, dim_mul, dim_pow, Ty};
use crate::diag::code;
use crate::diag::suggest;
use crate::syntax::ast::{BinaryOp, Expr, ExprKind, Ident, UnaryOp, UnitExpr};
use crate::syntax::span::Span;
use crate::units::{self, Dim};

/// The kind of an expression and its constant value, if known.
#[derive(Clone, Debug, PartialEq)]
pub struct Val {
    /// The kind.
    pub ty: Ty,
    /// The value in SI units of a constant quantity.
    pub konst: Option<f64>,
}

impl Val {
    /// A value of kind `ty`, not a constant.
    pub fn of(ty: Ty) -> Val {
        Val { ty, konst: None }
    }

    /// An unknown value (an error was reported).
    pub fn unknown() -> Val {
        Val::of(Ty::Unknown)
    }

    /// A quantity of dimension `d`.
    pub fn quantity(d: Dim) -> Val {
        Val::of(Ty::Quantity(d))
    }
}

const READING_AXES: &str = "x, y, z, rx, ry, rz";

impl Ctx {
    /// Checks an expression (and records its kind when asked to, for
    /// [`super::query`]).
    pub fn expr(&mut self, e: &Expr) -> Val {
        let v = self.expr_kind(e);
        if let Some(recorded) = &mut self.recorded {
            recorded.push((e.span, v.ty.clone()));
        }
        v
    }

    fn expr_kind(&mut self, e: &Expr) -> Val {
        match &e.kind {
            ExprKind::Quantity { value, unit } => self.literal(*value, unit.as_ref(), e.span),
            ExprKind::Bool(_) => Val::of(Ty::Bool),
            ExprKind::Str(_) => Val::of(Ty::Str),
            ExprKind::Name(id) => self.name(id),
            ExprKind::Field { base, field } => self.field(base, field, e.span),
            ExprKind::Call(call) => self.call(call),
            ExprKind::Unary { op, operand } => self.unary(*op, operand, e.span),
            ExprKind::Binary {
                op,
                op_span,
                lhs,
                rhs,
            } => self.binary(*op, *op_span, lhs, rhs, e.span),
            ExprKind::Tuple(items) => {
                let mut dims = Vec::new();
                let mut konsts = Vec::new();
                let mut unknown = false;
                for item in items {
                    let v = self.expr(item);
                    konsts.push(v.konst);
                    match v.ty {
                        Ty::Quantity(d) => dims.push(d),
                        Ty::Unknown => unknown = true,
                        other => {
                            self.error(code::KIND, item.span, "a vector holds quantities only")
                                .label = format!("this is {other}");
                            unknown = true;
                        }
                    }
                }
                if let Some(xs) = konsts.into_iter().collect::<Option<Vec<f64>>>() {
                    self.tuple_konsts.insert(e.span, xs);
                }
                if unknown {
                    Val::unknown()
                } else {
                    Val::of(Ty::Vector(dims))
                }
            }
        }
    }

    /// A number with an optional unit.
    fn literal(&mut self, value: f64, unit: Option<&UnitExpr>, span: Span) -> Val {
        let Some(unit) = unit else {
            return self.finite(
                Val {
                    ty: Ty::Quantity(Dim::NONE),
                    konst: Some(value),
                },
                span,
            );
        };
        let mut dim = Dim::NONE;
        let mut scale = 1.0;
        for factor in &unit.factors {
            let Some(u) = units::unit(&factor.name.name) else {
                let d = self.error(
                    code::UNIT,
                    factor.name.span,
                    format!("unknown unit `{}`", factor.name.name),
                );
                d.label = "not a unit".into();
                d.help = Some(match suggest(&factor.name.name, units::unit_names()) {
                    Some(s) => format!("did you mean `{s}`?"),
                    None => {
                        let names: Vec<&str> = units::unit_names().collect();
                        format!("known units: {}", names.join(" "))
                    }
                });
                return Val::unknown();
            };
            let Some(d) = dim_pow(u.dim, factor.power.into()).and_then(|p| dim_mul(dim, p)) else {
                self.error(code::UNIT, unit.span, "this unit's powers are too large")
                    .label = "too large".into();
                return Val::unknown();
            };
            dim = d;
            scale *= u.scale.powi(factor.power.into());
        }
        let si = crate::units::Quantity::new(value * scale, dim);
        self.resolved.literals.push((span, si));
        self.finite(
            Val {
                ty: Ty::Quantity(dim),
                konst: Some(value * scale),
            },
            span,
        )
    }

    /// A quantity of dimension `d` whose value, when both operands are
    /// constants, is `fold` of them (checked finite).
    fn folded(
        &mut self,
        d: Dim,
        a: Option<f64>,
        b: Option<f64>,
        fold: fn(f64, f64) -> f64,
        span: Span,
    ) -> Val {
        let konst = a.zip(b).map(|(x, y)| fold(x, y));
        self.finite(
            Val {
                ty: Ty::Quantity(d),
                konst,
            },
            span,
        )
    }

    /// Reports a constant that is NaN or infinite, and drops it.
    pub fn finite(&mut self, v: Val, span: Span) -> Val {
        match v.konst {
            Some(x) if !x.is_finite() => {
                let (what, help) = if x.is_nan() {
                    (
                        "not a number (NaN)",
                        "every value must be a finite number; is there a square root or a fractional power of a negative value, or 0 / 0?",
                    )
                } else {
                    (
                        "infinite",
                        "every value must be a finite number; is there a division by zero, or a product too large?",
                    )
                };
                let d = self.error(code::RANGE, span, format!("this value is {what}"));
                d.label = what.to_string();
                d.help = Some(help.into());
                Val { konst: None, ..v }
            }
            _ => v,
        }
    }

    fn name(&mut self, id: &Ident) -> Val {
        self.note_slot(id);
        if let Some(b) = self.lookup(&id.name) {
            let konst = b.konst;
            let ty = b.item.ty(self);
            return Val { ty, konst };
        }
        if let Some(v) = super::typed::BuiltinValue::from_name(&id.name) {
            self.resolved.values.push((id.span, v));
        }
        match id.name.as_str() {
            "base" | "tool" => Val::of(Ty::Frame),
            "time" => Val::quantity(Dim::TIME),
            "until_fired" => Val::of(Ty::Bool),
            "force" | "pos" => {
                let d = self.error(
                    code::KIND,
                    id.span,
                    format!("`{}` is a reading of six axes, not one value", id.name),
                );
                d.label = "pick an axis".into();
                d.help = Some(format!("write `{}.z` (axes {READING_AXES})", id.name));
                Val::unknown()
            }
            "world" => {
                self.error(code::KIND, id.span, "`world` is not a value")
                    .help = Some("write `world.NAME.PARAM` for a world object's parameter".into());
                Val::unknown()
            }
            _ => {
                self.unknown_name(id);
                Val::unknown()
            }
        }
    }

    /// Reports an unknown name, with a suggestion or the declaration that comes later.
    pub fn unknown_name(&mut self, id: &Ident) {
        if let Some(&later) = self.later.get(&id.name) {
            if later.file == id.span.file && later.start > id.span.start {
                let d = self.error(
                    code::NAME,
                    id.span,
                    format!("`{}` is used before it is declared", id.name),
                );
                d.label = "used here".into();
                d.related.push((later, "declared here, later".into()));
                d.help = Some("move the declaration above its first use".into());
                return;
            }
        }
        let suggestion = suggest(&id.name, self.visible_names()).map(str::to_string);
        let d = self.error(code::NAME, id.span, format!("unknown name `{}`", id.name));
        d.label = "not declared".into();
        d.help = if id.name == "home" {
            Some("`home` comes from the standard library: add `use std.manutec_r2`".into())
        } else {
            suggestion.map(|s| format!("did you mean `{s}`?"))
        };
    }

    fn field(&mut self, base: &Expr, field: &Ident, span: Span) -> Val {
        if let ExprKind::Name(id) = &base.kind {
            if self.lookup(&id.name).is_none() {
                use super::typed::Reading;
                match id.name.as_str() {
                    "force" => {
                        let dims = (Dim::FORCE, Dim::TORQUE);
                        return self.reading_axis(field, dims, Reading::Force, span);
                    }
                    "pos" => {
                        let dims = (Dim::LENGTH, Dim::ANGLE);
                        return self.reading_axis(field, dims, Reading::Pos, span);
                    }
                    _ => {}
                }
            }
        }
        if let Some(v) = self.param_read(base, field, span) {
            return v;
        }
        self.field_of_value(base, field, span)
    }

    /// `world.NAME.PARAM` and `T.AXIS.PARAM` read a parameter: its value, or
    /// `None` if `base.field` is not such a place.
    fn param_read(&mut self, base: &Expr, field: &Ident, span: Span) -> Option<Val> {
        let ExprKind::Field {
            base: inner,
            field: middle,
        } = &base.kind
        else {
            return None;
        };
        let ExprKind::Name(root) = &inner.kind else {
            return None;
        };
        let path = [root.clone(), middle.clone(), field.clone()];
        if root.name == "world" && self.lookup("world").is_none() {
            // the interpreter reads no world parameter
            let d = self.error(
                code::WORLD,
                span,
                "a world object's parameters can be assigned, not read",
            );
            d.label = "not readable".into();
            d.help = Some(
                "keep the value in a variable: `let at = 5 mm` and `world.NAME.at = at`".into(),
            );
            return Some(Val::unknown());
        }
        let rule = self.param_place(&path)?;
        if let Some(place) = super::typed::place(&path) {
            self.typed.places.insert(span, place);
        }
        Some(match rule {
            Some(d) => Val::quantity(d),
            None => Val::unknown(),
        })
    }

    /// `base.field` of a value: the distance of a distance sensor.
    fn field_of_value(&mut self, base: &Expr, field: &Ident, span: Span) -> Val {
        let b = self.expr(base);
        match b.ty {
            Ty::Unknown => Val::unknown(),
            Ty::Sensor(SensorKind::Distance) if field.name == "value" => Val::quantity(Dim::LENGTH),
            Ty::Sensor(SensorKind::Distance) => {
                let d = self.error(
                    code::FIELD,
                    field.span,
                    format!("a distance sensor has no `{}`", field.name),
                );
                d.label = "unknown field".into();
                d.help = Some("read the distance with `.value`".into());
                Val::unknown()
            }
            Ty::Sensor(SensorKind::ForceTorque) => {
                let d = self.error(
                    code::FIELD,
                    field.span,
                    "a force-torque sensor is read through `force`",
                );
                d.label = "not a reading of this sensor".into();
                d.help = Some(format!("write `force.z` (axes {READING_AXES})"));
                Val::unknown()
            }
            Ty::Task(_) => {
                let d = self.error(code::FIELD, span, "a task axis is not a value");
                d.label = "a task axis".into();
                d.help =
                    Some("read a parameter, e.g. `T.z.setpoint`, or the pose with `pos.z`".into());
                Val::unknown()
            }
            other => {
                let d = self.error(
                    code::FIELD,
                    field.span,
                    format!("{other} has no field `{}`", field.name),
                );
                d.label = "no such field".into();
                Val::unknown()
            }
        }
    }

    fn reading_axis(
        &mut self,
        field: &Ident,
        (translational, rotational): (Dim, Dim),
        reading: fn(usize) -> super::typed::Reading,
        span: Span,
    ) -> Val {
        let axis = builtins::axis_index(&field.name);
        if let Some(a) = axis {
            self.resolved.readings.push((span, reading(a)));
        }
        match axis {
            Some(a) if builtins::is_rotational(a) => Val::quantity(rotational),
            Some(_) => Val::quantity(translational),
            None => {
                self.bad_axis(field);
                Val::unknown()
            }
        }
    }

    /// Reports a word that is not an axis name.
    pub fn bad_axis(&mut self, id: &Ident) {
        let s = suggest(&id.name, builtins::AXES);
        let d = self.error(code::AXIS, id.span, format!("unknown axis `{}`", id.name));
        d.label = "not an axis".into();
        d.help = Some(match s {
            Some(s) => format!("did you mean `{s}`? (axes are {READING_AXES})"),
            None => format!("axes are {READING_AXES}"),
        });
    }

    fn unary(&mut self, op: UnaryOp, operand: &Expr, span: Span) -> Val {
        let v = self.expr(operand);
        match (op, &v.ty) {
            (_, Ty::Unknown) => Val::unknown(),
            (UnaryOp::Neg, Ty::Quantity(_)) => Val {
                ty: v.ty,
                konst: v.konst.map(|x| -x),
            },
            (UnaryOp::Neg, Ty::Vector(_)) => Val::of(v.ty),
            (UnaryOp::Not, Ty::Bool) => Val::of(Ty::Bool),
            (UnaryOp::Neg, other) => {
                self.error(code::KIND, span, format!("cannot negate {other}"))
                    .label = "needs a quantity".into();
                Val::unknown()
            }
            (UnaryOp::Not, other) => {
                self.error(code::KIND, operand.span, "`not` needs a truth value")
                    .label = format!("this is {other}");
                Val::unknown()
            }
        }
    }

    fn binary(&mut self, op: BinaryOp, op_span: Span, lhs: &Expr, rhs: &Expr, span: Span) -> Val {
        let a = self.expr(lhs);
        let b = self.expr(rhs);
        if a.ty.is_unknown() || b.ty.is_unknown() {
            return Val::unknown();
        }
        use BinaryOp::*;
        match op {
            Or | And => {
                for (v, e) in [(&a, lhs), (&b, rhs)] {
                    if v.ty != Ty::Bool {
                        self.error(
                            code::KIND,
                            e.span,
                            format!("`{}` needs truth values", op.symbol()),
                        )
                        .label = format!("this is {}", v.ty);
                    }
                }
                Val::of(Ty::Bool)
            }
            Eq | Ne if a.ty == b.ty && matches!(a.ty, Ty::Bool | Ty::Str) => Val::of(Ty::Bool),
            Eq | Ne | Lt | Le | Gt | Ge => {
                self.same_dims(op, op_span, &a, lhs, &b, rhs);
                Val::of(Ty::Bool)
            }
            Add | Sub => match (&a.ty, &b.ty) {
                (Ty::Vector(x), Ty::Vector(y)) if x == y => Val::of(a.ty.clone()),
                _ => match self.same_dims(op, op_span, &a, lhs, &b, rhs) {
                    Some(d) => {
                        let fold = if op == Add {
                            |x, y| x + y
                        } else {
                            |x, y| x - y
                        };
                        self.folded(d, a.konst, b.konst, fold, span)
                    }
                    None => Val::unknown(),
                },
            },
            Mul | Div => self.product(op, op_span, &a, lhs, &b, rhs, span),
            Rem => match self.same_dims(op, op_span, &a, lhs, &b, rhs) {
                Some(d) => {
                    if b.konst == Some(0.0) {
                        self.error(code::RANGE, rhs.span, "the remainder of a division by zero")
                            .label = "zero".into();
                        return Val::unknown();
                    }
                    self.folded(d, a.konst, b.konst, floored_rem, span)
                }
                None => Val::unknown(),
            },
            Pow => self.power(&a, lhs, &b, rhs, span),
        }
    }

    /// Checks that both operands are quantities of one dimension; returns it.
    fn same_dims(
        &mut self,
        op: BinaryOp,
        op_span: Span,
        a: &Val,
        lhs: &Expr,
        b: &Val,
        rhs: &Expr,
    ) -> Option<Dim> {
        match (&a.ty, &b.ty) {
            (Ty::Quantity(x), Ty::Quantity(y)) if x == y => Some(*x),
            (Ty::Quantity(x), Ty::Quantity(y)) => {
                let verb = match op {
                    BinaryOp::Add => "add",
                    BinaryOp::Sub => "subtract",
                    BinaryOp::Rem => "take the remainder of",
                    _ => "compare",
                };
                let d = self.error(
                    code::UNIT,
                    op_span,
                    format!(
                        "cannot {verb} {} and {}",
                        describe_dim(*x),
                        describe_dim(*y)
                    ),
                );
                d.label = format!("`{}` needs equal dimensions", op.symbol());
                d.related.push((lhs.span, describe_dim(*x)));
                d.related.push((rhs.span, describe_dim(*y)));
                if y.is_none() && is_bare_number(rhs) {
                    d.help = Some(format!(
                        "a bare number has no unit: write it in {x}, e.g. `0 {x}`"
                    ));
                } else if x.is_none() && is_bare_number(lhs) {
                    d.help = Some(format!(
                        "a bare number has no unit: write it in {y}, e.g. `0 {y}`"
                    ));
                }
                None
            }
            _ => {
                let bad = if a.ty.dim().is_none() {
                    (a, lhs)
                } else {
                    (b, rhs)
                };
                self.error(
                    code::KIND,
                    bad.1.span,
                    format!("`{}` needs quantities", op.symbol()),
                )
                .label = format!("this is {}", bad.0.ty);
                None
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn product(
        &mut self,
        op: BinaryOp,
        op_span: Span,
        a: &Val,
        lhs: &Expr,
        b: &Val,
        rhs: &Expr,
        span: Span,
    ) -> Val {
        match (&a.ty, &b.ty) {
            (Ty::Frame, Ty::Frame) if op == BinaryOp::Mul => Val::of(Ty::Frame),
            (Ty::Quantity(x), Ty::Quantity(y)) => {
                let d = if op == BinaryOp::Mul {
                    dim_mul(*x, *y)
                } else {
                    dim_div(*x, *y)
                };
                let Some(d) = d else {
                    self.error(code::UNIT, span, "this dimension's powers are too large")
                        .label = "too large".into();
                    return Val::unknown();
                };
                let konst = match (a.konst, b.konst) {
                    (Some(x), Some(y)) if op == BinaryOp::Mul => Some(x * y),
                    (Some(x), Some(y)) => Some(x / y),
                    _ => None,
                };
                self.finite(
                    Val {
                        ty: Ty::Quantity(d),
                        konst,
                    },
                    span,
                )
            }
            (Ty::Quantity(s), Ty::Vector(v)) if op == BinaryOp::Mul => {
                self.scale_vector(*s, v, false, span)
            }
            (Ty::Vector(v), Ty::Quantity(s)) => self.scale_vector(*s, v, op == BinaryOp::Div, span),
            _ => {
                let d = self.error(
                    code::KIND,
                    op_span,
                    format!("cannot apply `{}` to {} and {}", op.symbol(), a.ty, b.ty),
                );
                d.label = "wrong kinds".into();
                d.related.push((lhs.span, a.ty.to_string()));
                d.related.push((rhs.span, b.ty.to_string()));
                if a.ty == Ty::Frame || b.ty == Ty::Frame {
                    d.help = Some(
                        "`*` composes two frames, e.g. `base * trans(0 mm, 0 mm, 5 mm)`".into(),
                    );
                }
                Val::unknown()
            }
        }
    }

    fn scale_vector(&mut self, s: Dim, v: &[Dim], divide: bool, span: Span) -> Val {
        let dims: Option<Vec<Dim>> = v
            .iter()
            .map(|d| {
                if divide {
                    dim_div(*d, s)
                } else {
                    dim_mul(*d, s)
                }
            })
            .collect();
        match dims {
            Some(dims) => Val::of(Ty::Vector(dims)),
            None => {
                self.error(code::UNIT, span, "this dimension's powers are too large");
                Val::unknown()
            }
        }
    }

    fn power(&mut self, a: &Val, lhs: &Expr, b: &Val, rhs: &Expr, span: Span) -> Val {
        let Ty::Quantity(base) = a.ty else {
            self.error(code::KIND, lhs.span, "`^` needs a quantity")
                .label = format!("this is {}", a.ty);
            return Val::unknown();
        };
        if b.ty != Ty::Quantity(Dim::NONE) {
            self.error(
                code::UNIT,
                rhs.span,
                "an exponent must be a number without unit",
            )
            .label = format!("this is {}", b.ty);
            return Val::unknown();
        }
        match b.konst {
            Some(k) if k.fract() == 0.0 && k.abs() <= 64.0 => {
                let Some(d) = dim_pow(base, k as i64) else {
                    self.error(code::UNIT, span, "this dimension's powers are too large");
                    return Val::unknown();
                };
                let konst = a.konst.map(|x| x.powi(k as i32));
                self.finite(
                    Val {
                        ty: Ty::Quantity(d),
                        konst,
                    },
                    span,
                )
            }
            _ if base.is_none() => {
                let konst = match (a.konst, b.konst) {
                    (Some(x), Some(y)) => Some(x.powf(y)),
                    _ => None,
                };
                self.finite(
                    Val {
                        ty: Ty::Quantity(base),
                        konst,
                    },
                    span,
                )
            }
            _ => {
                let d = self.error(
                    code::UNIT,
                    rhs.span,
                    format!(
                        "{} can only be raised to a constant whole power",
                        describe_dim(base)
                    ),
                );
                d.label = "not a constant whole number".into();
                d.help = Some("write a whole number such as `2`".into());
                Val::unknown()
            }
        }
    }

    /// Checks that a value is a quantity of dimension `want`.
    pub fn want(&mut self, arg: &(&Val, Span), want: Dim, message: &str) {
        match &arg.0.ty {
            Ty::Quantity(d) if *d == want => {}
            Ty::Unknown => {}
            found => {
                let d = self.error(
                    code::UNIT,
                    arg.1,
                    format!("{message}: expected {}, found {found}", describe_dim(want)),
                );
                d.label = format!("this is {found}");
                d.help = Some(unit_help(want));
            }
        }
    }

    /// Checks that a value is a truth value.
    pub fn want_bool(&mut self, v: &Val, span: Span, what: &str) {
        if !matches!(v.ty, Ty::Bool | Ty::Unknown) {
            let d = self.error(code::KIND, span, format!("{what} must be a truth value"));
            d.label = format!("this is {}", v.ty);
            if matches!(v.ty, Ty::Quantity(_)) {
                d.help = Some("compare it, e.g. `force.z > 5 N`".into());
            }
        }
    }
}

/// A help line saying how to write a value of dimension `d`.
pub fn unit_help(d: Dim) -> String {
    if d.is_none() {
        "write a bare number without unit".into()
    } else {
        format!(
            "write the value in {d}, e.g. `{}`",
            super::decls::example_of(d)
        )
    }
}

fn is_bare_number(e: &Expr) -> bool {
    match &e.kind {
        ExprKind::Quantity { unit: None, .. } => true,
        ExprKind::Unary { operand, .. } => is_bare_number(operand),
        _ => false,
    }
}

/// `a % b`: the remainder of the floored division, `a - b * floor(a / b)`,
/// which has the sign of `b` (`-30 deg % 360 deg` is 330 deg).
pub(crate) fn floored_rem(a: f64, b: f64) -> f64 {
    let r = a % b;
    if r != 0.0 && (r < 0.0) != (b < 0.0) {
        r + b
    } else {
        r
    }
}
