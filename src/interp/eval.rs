//! Expression evaluation: arithmetic with units, comparisons, built-in
//! functions, frames, and the readings of the robot's sensors.

use crate::diag::code;
use std::rc::Rc;

use nalgebra::Vector3;

use super::setup::SensorDecl;
use super::value::{Anchor, Frame, Value};
use super::{Exec, Interpreter, Stop};
use crate::check::typed::{
    Builtin, BuiltinValue, CtrlParam, GeometryFn, MathFn, Place, Reading, Var,
};
use crate::control::task::rotate;
use crate::control::ControllerSpec;
use crate::syntax::ast::{BinaryOp, Call, Expr, ExprKind, Ident, UnaryOp};
use crate::syntax::span::Span;
use crate::units::{Dim, Quantity};

impl Interpreter<'_> {
    /// The value of the variable `id` names, where the checker resolved it
    /// to live: `None` when `id` names no variable, or one whose
    /// declaration did not run.
    pub(super) fn var(&self, id: &Ident) -> Option<&Value> {
        match *self.typed.vars.get(&id.span)? {
            Var::Global(i) => self.globals.get(i)?.as_ref(),
            Var::Local(i) => self.locals.get(self.frame_base + i),
        }
    }

    /// The variable `id` names, for assignment, found as [`Self::var`]
    /// finds it.
    pub(super) fn var_mut(&mut self, id: &Ident) -> Exec<Option<&mut Value>> {
        let var = *self
            .typed
            .vars
            .get(&id.span)
            .ok_or_else(|| Stop::unresolved(id.span, "variable"))?;
        Ok(match var {
            Var::Global(i) => self.globals.get_mut(i).and_then(Option::as_mut),
            Var::Local(i) => self.locals.get_mut(self.frame_base + i),
        })
    }

    /// What a name stands for: the declaration the checker resolved it to,
    /// else the variable or parameter of that name (by value).
    fn value_of(&self, id: &Ident) -> Exec<Option<Value>> {
        match self.declared(id)? {
            Some(v) => Ok(Some(v)),
            None => Ok(self.var(id).cloned()),
        }
    }

    /// The task a name stands for: a declared task, or a variable or
    /// parameter holding one.
    pub(super) fn task_value(&self, id: &Ident) -> Exec<Option<usize>> {
        Ok(match self.value_of(id)? {
            Some(Value::Task(i)) => Some(i),
            _ => None,
        })
    }

    /// The sensor a name stands for, as [`Self::task_value`] finds a task.
    pub(super) fn sensor_value(&self, id: &Ident) -> Exec<Option<usize>> {
        Ok(match self.value_of(id)? {
            Some(Value::Sensor(i)) => Some(i),
            _ => None,
        })
    }

    /// Evaluates an expression.
    pub(super) fn eval(&mut self, expr: &Expr) -> Exec<Value> {
        match &expr.kind {
            ExprKind::Quantity { value, unit } => match unit {
                Some(_) => match self.typed.literals.get(&expr.span) {
                    Some(q) => Ok(Value::Num(*q)),
                    None => Err(Stop::unresolved(expr.span, "unit")),
                },
                None => Ok(Value::num(*value, Dim::NONE)),
            },
            ExprKind::Bool(b) => Ok(Value::Bool(*b)),
            ExprKind::Str(s) => Ok(Value::Str(Rc::from(s.as_str()))),
            ExprKind::Name(id) => self.name(id),
            ExprKind::Field { base, field } => self.field(base, &field.name, expr.span),
            ExprKind::Call(call) => self.call(call),
            ExprKind::Unary { op, operand } => {
                let v = self.eval(operand)?;
                match (op, v) {
                    (UnaryOp::Neg, Value::Num(q)) => Ok(Value::num(-q.value, q.dim)),
                    (UnaryOp::Neg, Value::Vector(v)) => Ok(Value::Vector(
                        v.iter()
                            .map(|q| Quantity::new(-q.value, q.dim))
                            .collect::<Vec<_>>()
                            .into(),
                    )),
                    (UnaryOp::Not, Value::Bool(b)) => Ok(Value::Bool(!b)),
                    (_, v) => Err(Stop::internal(
                        expr.span,
                        format!("cannot apply the operator to a {}", v.kind()),
                    )),
                }
            }
            ExprKind::Binary { op, lhs, rhs, .. } => {
                // `and` / `or` short-circuit
                if matches!(op, BinaryOp::And | BinaryOp::Or) {
                    let l = self.truth(lhs)?;
                    return match (op, l) {
                        (BinaryOp::And, false) => Ok(Value::Bool(false)),
                        (BinaryOp::Or, true) => Ok(Value::Bool(true)),
                        _ => Ok(Value::Bool(self.truth(rhs)?)),
                    };
                }
                let l = self.eval(lhs)?;
                let r = self.eval(rhs)?;
                finite(binary(*op, l, r, expr.span)?, expr.span)
            }
            ExprKind::Tuple(items) => {
                let mut v = Vec::with_capacity(items.len());
                for e in items {
                    match self.eval(e)? {
                        Value::Num(q) => v.push(q),
                        other => {
                            return Err(Stop::internal(
                                e.span,
                                format!("a vector holds quantities, not a {}", other.kind()),
                            ))
                        }
                    }
                }
                Ok(Value::Vector(v.into()))
            }
        }
    }

    /// Evaluates a condition.
    pub(super) fn truth(&mut self, expr: &Expr) -> Exec<bool> {
        match self.eval(expr)? {
            Value::Bool(b) => Ok(b),
            other => Err(Stop::internal(
                expr.span,
                format!("a condition must be true or false, not a {}", other.kind()),
            )),
        }
    }

    /// A quantity-valued expression in SI units.
    pub(super) fn quantity(&mut self, expr: &Expr) -> Exec<Quantity> {
        match self.eval(expr)? {
            Value::Num(q) => Ok(q),
            other => Err(Stop::internal(
                expr.span,
                format!("expected a quantity, found a {}", other.kind()),
            )),
        }
    }

    fn name(&mut self, id: &Ident) -> Exec<Value> {
        if let Some(v) = self.value_of(id)? {
            return Ok(v);
        }
        match self.typed.values.get(&id.span) {
            Some(BuiltinValue::Base) => Ok(Value::Frame(Frame::identity(Anchor::Base))),
            Some(BuiltinValue::Tool) => Ok(Value::Frame(Frame::identity(Anchor::Tool))),
            Some(BuiltinValue::Time) => Ok(Value::num(self.time(), Dim::TIME)),
            Some(BuiltinValue::UntilFired) => Ok(Value::Bool(self.last_until.is_some())),
            None if self.typed.vars.contains_key(&id.span) => Err(not_run(id)),
            None => Err(Stop::unresolved(id.span, "name")),
        }
    }

    fn field(&mut self, base: &Expr, field: &str, span: Span) -> Exec<Value> {
        if let ExprKind::Field {
            base: inner,
            field: axis,
        } = &base.kind
        {
            if let ExprKind::Name(root) = &inner.kind {
                if let Some(t) = self.task_value(root)? {
                    return self.task_param(t, &axis.name, field, span);
                }
            }
        }
        match self.typed.readings.get(&span) {
            Some(&Reading::Force(i)) => return self.force_reading(i, span),
            Some(&Reading::Pos(i)) => return self.pos_reading(i, span),
            None => {}
        }
        match self.eval(base)? {
            Value::Sensor(s) => match (&self.decls.sensors[s].1, field) {
                (SensorDecl::Distance(_, index), "value") => {
                    let index = *index;
                    self.ensure_machine(span)?;
                    let m = self.machine.as_ref().expect("machine built");
                    Ok(Value::num(
                        m.target.measurement().distances[index],
                        Dim::LENGTH,
                    ))
                }
                (SensorDecl::Force(_), "value") => Err(Stop::error(
                    span,
                    "a force sensor is read with `force.x` ... `force.rz`",
                )),
                _ => Err(Stop::internal(
                    span,
                    format!("a sensor has no field `{field}`"),
                )),
            },
            Value::Vector(v) => {
                let i = ["x", "y", "z"].iter().position(|a| *a == field);
                match i.and_then(|i| v.get(i)) {
                    Some(q) => Ok(Value::Num(*q)),
                    None => Err(Stop::internal(
                        span,
                        format!("a vector has no field `{field}`"),
                    )),
                }
            }
            other => Err(Stop::internal(
                span,
                format!("a {} has no field `{field}`", other.kind()),
            )),
        }
    }

    /// `T.AXIS.PARAM` read in an expression: the active task's value as
    /// changed in its `with`, else the declaration's.
    fn task_param(&mut self, t: usize, axis: &str, param: &str, span: Span) -> Exec<Value> {
        let Some(&Place::Axis {
            axis: i,
            param: which,
        }) = self.typed.places.get(&span)
        else {
            return Err(Stop::unresolved(span, "place"));
        };
        let spec = if self.active == Some(t) {
            self.live[i]
        } else {
            self.decls.tasks[t].specs[i]
        };
        let Some(dim) = param_dim(&spec, i, which) else {
            // a task the checker could not resolve (one of several)
            let sig = crate::check::builtins::controller_of(spec.mode.kind());
            return Err(Stop::error(
                span,
                format!(
                    "`{}.{axis}` is under {} control, which has no quantity `{param}`",
                    self.decls.tasks[t].name, sig.name
                ),
            ));
        };
        match super::setup::get_param(&spec, which) {
            Some(v) => Ok(Value::num(v, dim)),
            None => Err(Stop::error(
                span,
                format!(
                    "`{}.{axis}.{param}` has no value the program gave: its controller computes a default",
                    self.decls.tasks[t].name
                ),
            )
            .with_help("give the parameter in the task's declaration to read it")),
        }
    }

    /// `force.x` ... `force.rz`: the measured wrench in the active task frame.
    fn force_reading(&mut self, i: usize, span: Span) -> Exec<Value> {
        self.ensure_machine(span)?;
        let m = self.machine.as_ref().expect("machine built");
        let wrench = rotate(&m.rotation.transpose(), &m.wrench());
        let dim = if i < 3 { Dim::FORCE } else { Dim::TORQUE };
        Ok(Value::num(wrench[i], dim))
    }

    /// `pos.x` ... `pos.rz`: the actual pose in the active task frame.
    fn pos_reading(&mut self, i: usize, span: Span) -> Exec<Value> {
        self.ensure_machine(span)?;
        let m = self.machine.as_ref().expect("machine built");
        let p = m.record().p_act;
        let dim = if i < 3 { Dim::LENGTH } else { Dim::ANGLE };
        Ok(Value::num(p[i], dim))
    }

    fn call(&mut self, call: &Call) -> Exec<Value> {
        if let Some(Value::Func(f)) = self.value_of(&call.callee)? {
            return self.call_fn(f, call);
        }
        // the argument lists come from a pool: a condition evaluated every
        // cycle (`until abs(force.z) > 5 N`) allocates nothing once warm
        let mut args = self.arg_pool.pop().unwrap_or_default();
        let mut evaluated = Ok(());
        for a in &call.args {
            match self.eval(&a.value) {
                Ok(v) => args.push(v),
                Err(stop) => {
                    evaluated = Err(stop);
                    break;
                }
            }
        }
        let result = evaluated.and_then(|()| self.builtin(call, &args));
        args.clear();
        self.arg_pool.push(args);
        result
    }

    /// A call of a built-in function with its evaluated arguments.
    fn builtin(&mut self, call: &Call, args: &[Value]) -> Exec<Value> {
        let Some(&function) = self.typed.builtins.get(&call.callee.span) else {
            return Err(Stop::unresolved(call.callee.span, "function"));
        };
        let args = Args {
            name: call.callee.name.as_str(),
            span: call.span,
            values: args,
        };
        match function {
            Builtin::Print => Ok(self.print(&args)),
            Builtin::Assert => self.assert(call, &args),
            Builtin::Math(f) => math(f, &args),
            Builtin::Geometry(f) => geometry(f, &args),
        }
    }

    /// `print(...)`: the values on a line of the output and in the trace.
    fn print(&mut self, args: &Args) -> Value {
        let text: Vec<String> = args.values.iter().map(|v| v.to_string()).collect();
        let line = text.join(" ");
        self.out.line(&line);
        self.event(args.span, &format!("print: {line}"));
        Value::Unit
    }

    /// `assert(COND [, MESSAGE])`: an error showing the condition's values
    /// when it is false.
    fn assert(&mut self, call: &Call, args: &Args) -> Exec<Value> {
        let Some(Value::Bool(ok)) = args.values.first() else {
            return Err(Stop::internal(args.span, "assert takes a condition"));
        };
        if *ok {
            return Ok(Value::Unit);
        }
        let message = match args.values.get(1) {
            Some(Value::Str(s)) => format!("assertion failed: {s}"),
            _ => "assertion failed".to_string(),
        };
        let detail = self.describe_condition(&call.args[0].value);
        Err(Stop::Error(Box::new(
            crate::diag::Diag::error(
                crate::diag::Kind::Runtime,
                code::ASSERT,
                call.args[0].value.span,
                format!("{message} (at t = {:.3} s)", self.time()),
            )
            .with_label(detail),
        )))
    }

    fn call_fn(&mut self, f: usize, call: &Call) -> Exec<Value> {
        // computing without a cycle between (a recursion, say) ends on
        // Ctrl-C or SIGTERM as a motion does
        self.check_interrupt()?;
        let body = std::rc::Rc::clone(&self.fns[f]);
        // the arguments, evaluated in the caller's frame, are the first
        // locals of the function's, one for each parameter (the checker
        // held the call to the declaration); a call among them ends before
        // the next is evaluated
        let base = self.locals.len();
        for a in &call.args {
            match self.eval(&a.value) {
                Ok(v) => self.locals.push(v),
                Err(stop) => {
                    self.locals.truncate(base);
                    return Err(stop);
                }
            }
        }
        if self.depth > 200 {
            self.locals.truncate(base);
            return Err(Stop::error(
                call.span,
                "functions nest too deeply (more than 200 calls)",
            ));
        }
        self.depth += 1;
        let caller_base = std::mem::replace(&mut self.frame_base, base);
        let result = self.exec_block_in_scope(&body.stmts);
        self.frame_base = caller_base;
        self.depth -= 1;
        self.locals.truncate(base);
        match result {
            Ok(()) => Ok(Value::Unit),
            Err(Stop::Return(v)) => Ok(v),
            Err(e) => Err(e),
        }
    }

    /// For a failed condition `a < b`, the values of both sides.
    pub(super) fn describe_condition(&mut self, expr: &Expr) -> String {
        match &expr.kind {
            ExprKind::Binary { op, lhs, rhs, .. }
                if !matches!(op, BinaryOp::And | BinaryOp::Or) =>
            {
                match (self.eval(lhs), self.eval(rhs)) {
                    (Ok(l), Ok(r)) => format!("{l} {} {r} is false", op.symbol()),
                    _ => "this is false".to_string(),
                }
            }
            _ => "this is false".to_string(),
        }
    }
}

/// A variable of a REPL's earlier input whose declaration did not run (an
/// error stopped the input before it), like a declaration's in
/// `declare::declared`.
pub(super) fn not_run(id: &Ident) -> Stop {
    Stop::error(
        id.span,
        format!("`{}` is not declared: its declaration did not run", id.name),
    )
}

/// Refuses an arithmetic result that overflowed: the checker rejects
/// non-finite constants, and a value computed while the program runs (from a
/// reading, `time`, a loop) must not bring an infinity into the robot, the
/// world or a trace either.
fn finite(v: Value, span: Span) -> Exec<Value> {
    let ok = match &v {
        Value::Num(q) => q.value.is_finite(),
        Value::Vector(items) => items.iter().all(|q| q.value.is_finite()),
        // a composed frame: `trans(0 m, 0 m, 1e308 m) * trans(0 m, 0 m,
        // 1e308 m)` was printed with `inf mm` and moved to
        Value::Frame(f) => {
            f.iso.translation.vector.iter().all(|x| x.is_finite())
                && f.iso.rotation.coords.iter().all(|x| x.is_finite())
        }
        _ => true,
    };
    if ok {
        Ok(v)
    } else {
        Err(Stop::error(
            span,
            format!("this value is not a finite number ({v}): the arithmetic overflowed"),
        ))
    }
}

/// `a ^ b` as the checker's `power` folds it: a whole exponent up to 64
/// by `powi`, with the dimension's powers; any other of a plain number by
/// `powf`.
fn power(a: Quantity, b: Quantity, span: Span) -> Exec<Value> {
    let k = b.value;
    if !b.dim.is_none() {
        return Err(Stop::internal(span, "an exponent with a unit"));
    }
    if k.fract() == 0.0 && k.abs() <= 64.0 {
        Ok(Value::num(a.value.powi(k as i32), a.dim.powi(k as i8)))
    } else if a.dim.is_none() {
        Ok(Value::num(a.value.powf(k), a.dim))
    } else {
        Err(Stop::internal(
            span,
            "a quantity with a unit to a power not a constant whole number",
        ))
    }
}

fn binary(op: BinaryOp, l: Value, r: Value, span: Span) -> Exec<Value> {
    use BinaryOp as B;
    match (l, r) {
        (Value::Num(a), Value::Num(b)) => {
            let need_same = || -> Exec<()> {
                if a.dim == b.dim {
                    Ok(())
                } else {
                    Err(Stop::internal(
                        span,
                        format!("`{}` of {} and {}", op.symbol(), a.dim, b.dim),
                    ))
                }
            };
            let cmp = |x: bool| Ok(Value::Bool(x));
            match op {
                B::Add => need_same().map(|_| Value::num(a.value + b.value, a.dim)),
                B::Sub => need_same().map(|_| Value::num(a.value - b.value, a.dim)),
                B::Mul => Ok(Value::num(a.value * b.value, a.dim.mul(b.dim))),
                B::Div => {
                    if b.value == 0.0 {
                        return Err(Stop::error(span, "division by zero"));
                    }
                    Ok(Value::num(a.value / b.value, a.dim.div(b.dim)))
                }
                B::Rem => {
                    need_same()?;
                    if b.value == 0.0 {
                        return Err(Stop::error(span, "the remainder of a division by zero"));
                    }
                    Ok(Value::num(
                        crate::check::exprs::floored_rem(a.value, b.value),
                        a.dim,
                    ))
                }
                B::Pow => power(a, b, span),
                B::Lt => need_same().and_then(|_| cmp(a.value < b.value)),
                B::Le => need_same().and_then(|_| cmp(a.value <= b.value)),
                B::Gt => need_same().and_then(|_| cmp(a.value > b.value)),
                B::Ge => need_same().and_then(|_| cmp(a.value >= b.value)),
                B::Eq => need_same().and_then(|_| cmp(a.value == b.value)),
                B::Ne => need_same().and_then(|_| cmp(a.value != b.value)),
                B::And | B::Or => Err(Stop::internal(span, "`and`/`or` of quantities")),
            }
        }
        (l, r) => compound(op, l, r, span),
    }
}

/// `l op r` of values not both quantities: frames composed, truth values
/// and strings compared, strings joined, vectors scaled, added and
/// subtracted element by element.
fn compound(op: BinaryOp, l: Value, r: Value, span: Span) -> Exec<Value> {
    use BinaryOp as B;
    match (l, r) {
        (Value::Frame(a), Value::Frame(b)) if op == B::Mul => Ok(Value::Frame(a.compose(&b))),
        (Value::Bool(a), Value::Bool(b)) if matches!(op, B::Eq | B::Ne) => {
            Ok(Value::Bool((a == b) == (op == B::Eq)))
        }
        (Value::Str(a), Value::Str(b)) if op == B::Add => {
            Ok(Value::Str(Rc::from(format!("{a}{b}").as_str())))
        }
        (Value::Str(a), Value::Str(b)) if matches!(op, B::Eq | B::Ne) => {
            Ok(Value::Bool((a == b) == (op == B::Eq)))
        }
        (Value::Num(a), Value::Vector(v)) | (Value::Vector(v), Value::Num(a)) if op == B::Mul => {
            Ok(Value::Vector(
                v.iter()
                    .map(|q| Quantity::new(q.value * a.value, q.dim.mul(a.dim)))
                    .collect::<Vec<_>>()
                    .into(),
            ))
        }
        (Value::Vector(v), Value::Num(a)) if op == B::Div => {
            if a.value == 0.0 {
                return Err(Stop::error(span, "division by zero"));
            }
            Ok(Value::Vector(
                v.iter()
                    .map(|q| Quantity::new(q.value / a.value, q.dim.div(a.dim)))
                    .collect::<Vec<_>>()
                    .into(),
            ))
        }
        (Value::Vector(a), Value::Vector(b)) if matches!(op, B::Add | B::Sub) => {
            // element by element, as the checker gave both the same dimensions
            if a.len() != b.len() || a.iter().zip(b.iter()).any(|(x, y)| x.dim != y.dim) {
                return Err(Stop::internal(
                    span,
                    format!("`{}` of vectors of other dimensions", op.symbol()),
                ));
            }
            let sign = if op == B::Add { 1.0 } else { -1.0 };
            Ok(Value::Vector(
                a.iter()
                    .zip(b.iter())
                    .map(|(x, y)| Quantity::new(x.value + sign * y.value, x.dim))
                    .collect::<Vec<_>>()
                    .into(),
            ))
        }
        (l, r) => Err(Stop::internal(
            span,
            format!("`{}` of a {} and a {}", op.symbol(), l.kind(), r.kind()),
        )),
    }
}

/// The evaluated arguments of a call of a built-in function.
struct Args<'a> {
    /// The function's name, for messages.
    name: &'a str,
    /// The call's.
    span: Span,
    values: &'a [Value],
}

impl Args<'_> {
    /// Argument `i`, a quantity.
    fn q(&self, i: usize) -> Exec<Quantity> {
        match self.values.get(i) {
            Some(Value::Num(q)) => Ok(*q),
            _ => Err(Stop::internal(
                self.span,
                format!("`{}` takes quantities", self.name),
            )),
        }
    }

    /// Refuses two quantities of different dimensions.
    fn same(&self, a: Quantity, b: Quantity) -> Exec<()> {
        if a.dim == b.dim {
            Ok(())
        } else {
            Err(Stop::internal(
                self.span,
                format!("`{}` of {} and {}", self.name, a.dim, b.dim),
            ))
        }
    }
}

/// The built-in functions of quantities.
fn math(f: MathFn, args: &Args) -> Exec<Value> {
    let q = |i: usize| args.q(i);
    let number = |v: f64| Ok(Value::num(v, Dim::NONE));
    match f {
        MathFn::Abs => q(0).map(|a| Value::num(a.value.abs(), a.dim)),
        MathFn::Sqrt => {
            let a = q(0)?;
            let dim = a
                .dim
                .sqrt()
                .ok_or_else(|| Stop::internal(args.span, "sqrt of an odd dimension"))?;
            if a.value < 0.0 {
                return Err(Stop::error(
                    args.span,
                    format!("sqrt of a negative value ({a})"),
                ));
            }
            Ok(Value::num(a.value.sqrt(), dim))
        }
        MathFn::Min | MathFn::Max => {
            let (a, b) = (q(0)?, q(1)?);
            args.same(a, b)?;
            let v = if f == MathFn::Min {
                a.value.min(b.value)
            } else {
                a.value.max(b.value)
            };
            Ok(Value::num(v, a.dim))
        }
        MathFn::Clamp => {
            let (x, lo, hi) = (q(0)?, q(1)?, q(2)?);
            args.same(x, lo)?;
            args.same(x, hi)?;
            if lo.value > hi.value {
                return Err(Stop::error(
                    args.span,
                    format!("`clamp(x, lo, hi)` with lo = {lo} above hi = {hi}: no value is between them"),
                )
                .with_help("give the bounds low first, or check how they are computed"));
            }
            Ok(Value::num(x.value.max(lo.value).min(hi.value), x.dim))
        }
        MathFn::Sin => number(q(0)?.value.sin()),
        MathFn::Cos => number(q(0)?.value.cos()),
        MathFn::Tan => number(q(0)?.value.tan()),
        MathFn::Atan2 => {
            let (a, b) = (q(0)?, q(1)?);
            args.same(a, b)?;
            Ok(Value::num(a.value.atan2(b.value), Dim::ANGLE))
        }
        MathFn::Floor => q(0).map(|a| Value::num(a.value.floor(), a.dim)),
        MathFn::Round => q(0).map(|a| Value::num(a.value.round(), a.dim)),
    }
}

/// The built-in functions of frames and joints.
fn geometry(f: GeometryFn, args: &Args) -> Exec<Value> {
    let q = |i: usize| args.q(i);
    match f {
        GeometryFn::Trans => Ok(Value::Frame(Frame::trans(
            q(0)?.value,
            q(1)?.value,
            q(2)?.value,
        ))),
        GeometryFn::RotX => Ok(Value::Frame(Frame::rot(Vector3::x(), q(0)?.value))),
        GeometryFn::RotY => Ok(Value::Frame(Frame::rot(Vector3::y(), q(0)?.value))),
        GeometryFn::RotZ => Ok(Value::Frame(Frame::rot(Vector3::z(), q(0)?.value))),
        GeometryFn::Rpy => {
            let (r, p, y) = (q(0)?.value, q(1)?.value, q(2)?.value);
            let rot = Frame::rot(Vector3::z(), y)
                .compose(&Frame::rot(Vector3::y(), p))
                .compose(&Frame::rot(Vector3::x(), r));
            Ok(Value::Frame(rot))
        }
        GeometryFn::Joints => {
            let mut j = [0.0; 6];
            for (i, slot) in j.iter_mut().enumerate() {
                *slot = q(i)?.value;
            }
            Ok(Value::Joints(j))
        }
    }
}

/// The dimension of parameter `which` of axis `i` (x y z, then rx ry rz)
/// under the controller of `spec`; `None` if that controller has no such
/// quantity.
pub(super) fn param_dim(spec: &ControllerSpec, i: usize, which: CtrlParam) -> Option<Dim> {
    let sig = crate::check::builtins::controller_of(spec.mode.kind());
    let name = match which {
        CtrlParam::SetPoint => sig.set_point.unwrap_or("setpoint"),
        other => other.name(),
    };
    match sig.param(name).map(|p| &p.rule) {
        Some(crate::check::builtins::ValueRule::Quantity {
            translational,
            rotational,
        }) => Some(if i < 3 { *translational } else { *rotational }),
        _ => None,
    }
}
