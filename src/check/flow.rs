//! Control flow and local names: `let`, `if`, `while`, `repeat`, `for`,
//! `break`, `continue`, `return` and expression statements.

use super::builtins::Range;
use super::context::{Ctx, Item};
use super::decls::example_of;
use super::exprs::Val;
use super::types::{describe_dim, Ty};
use crate::diag::code;
use crate::syntax::ast::{Block, Expr, ExprKind, Ident, Stmt, StmtKind};
use crate::syntax::span::Span;
use crate::units::Dim;

impl Ctx {
    /// `let NAME = VALUE`: a variable assigned again elsewhere is not a
    /// constant, and holds, if it holds a task, any of the tasks it is
    /// assigned (found by checking the input again, `Ctx::task_vars`).
    pub(super) fn let_stmt(&mut self, name: &Ident, value: &Expr) {
        let v = self.expr(value);
        if v.ty == Ty::Nothing {
            self.error(code::KIND, value.span, "this gives no value")
                .label = "no value".into();
        }
        let konst = if self.reassigned.contains(&name.name) {
            None
        } else {
            v.konst
        };
        let ty = match v.ty {
            Ty::Nothing => Ty::Unknown,
            // a variable assigned again holds any task it is assigned
            Ty::Task(set) if self.reassigned.contains(&name.name) => {
                match self.task_vars.get(&name.span) {
                    Some(all) => Ty::Task(all.union(&set)),
                    None => Ty::Task(set),
                }
            }
            ty => ty,
        };
        self.declare(name, Item::Var(ty), konst);
    }

    /// `if C { THEN } else { OTHERWISE }`.
    pub(super) fn if_stmt(&mut self, cond: &Expr, then: &Block, otherwise: Option<&Block>) {
        let c = self.expr(cond);
        self.want_bool(&c, cond.span, "the condition of `if`");
        // either branch may run: a switch in one leaves its axis under
        // either controller after the `if`
        match otherwise {
            None => self.may_run(then),
            Some(b) => {
                let mark = self.axes_log.len();
                self.block(then);
                let after_then = self.changes_since(mark);
                self.undo_to(mark);
                self.block(b);
                self.widen_axes(&after_then);
            }
        }
    }

    /// A block that may or may not run: a switch in it leaves its axis
    /// under either controller after it.
    pub(super) fn may_run(&mut self, b: &Block) {
        let mark = self.axes_log.len();
        self.block(b);
        let after = self.changes_since(mark);
        self.undo_to(mark);
        self.widen_axes(&after);
    }

    /// `while C { BODY }`.
    pub(super) fn while_stmt(&mut self, cond: &Expr, body: &Block) {
        let c = self.expr(cond);
        self.want_bool(&c, cond.span, "the condition of `while`");
        self.loop_body(body);
    }

    /// `repeat N { BODY }`: N a whole number.
    pub(super) fn repeat_stmt(&mut self, count: &Expr, body: &Block) {
        let c = self.expr(count);
        self.want(&(&c, count.span), Dim::NONE, "the count of `repeat`");
        if c.ty == Ty::Quantity(Dim::NONE) {
            self.range("the count of `repeat`", Range::Whole, &c, count.span);
        }
        self.loop_body(body);
    }

    /// `for VAR in START..END { BODY }`: VAR local to the body.
    pub(super) fn for_stmt(&mut self, var: &Ident, start: &Expr, end: &Expr, body: &Block) {
        let a = self.expr(start);
        let b = self.expr(end);
        let ty = self.for_range(&a, start, &b, end);
        if ty == Ty::Quantity(Dim::NONE) {
            for (v, e) in [(&a, start), (&b, end)] {
                self.count_bound(v, e.span);
            }
        }
        self.locals.push(Vec::new());
        self.declare(var, Item::Var(ty), None);
        self.loop_body(body);
        self.locals.pop();
    }

    /// A constant bound `v` of a `for` range: within 2^53, where a step of 1
    /// is exact (beyond, `i + 1 == i` and the range would never end).
    fn count_bound(&mut self, v: &Val, at: Span) {
        let Some(x) = v.konst.filter(|x| !Range::Count.contains(*x)) else {
            return;
        };
        let d = self.error(
            code::RANGE,
            at,
            format!(
                "a bound of a `for` range must be {}",
                Range::Count.describe()
            ),
        );
        d.label = format!("this is {}", crate::units::format_exact(x));
        d.help = Some(
            "count the passes from 0 and offset them: `for k in 0..2 { let i = N + k }`".into(),
        );
    }

    /// The kind of a `for` variable from its range's bounds `a` and `b`:
    /// plain numbers, of one kind.
    fn for_range(&mut self, a: &Val, start: &Expr, b: &Val, end: &Expr) -> Ty {
        match (&a.ty, &b.ty) {
            (Ty::Quantity(x), _) | (_, Ty::Quantity(x)) if !x.is_none() => {
                let x = *x;
                let at = if matches!(a.ty, Ty::Quantity(d) if !d.is_none()) {
                    start.span
                } else {
                    end.span
                };
                let d = self.error(
                    code::UNIT,
                    at,
                    "a `for` range counts in steps of 1: its bounds are plain numbers",
                );
                d.label = format!("this is {}", describe_dim(x));
                d.help = Some(format!(
                    "count the passes and scale them: `for i in 0..4 {{ let x = i * {} }}`",
                    example_of(x)
                ));
                Ty::Unknown
            }
            (Ty::Quantity(x), Ty::Quantity(y)) if x == y => a.ty.clone(),
            (Ty::Unknown, _) | (_, Ty::Unknown) => Ty::Unknown,
            (Ty::Quantity(x), _) => {
                let x = *x;
                self.want(&(b, end.span), x, "the end of a `for` range");
                Ty::Unknown
            }
            _ => {
                self.error(code::KIND, start.span, "a `for` range runs over numbers")
                    .label = format!("this is {}", a.ty);
                Ty::Unknown
            }
        }
    }

    /// `break` or `continue` (`s`): inside a loop of the same function.
    pub(super) fn break_or_continue(&mut self, s: &Stmt) {
        // the axes as they leave the body here: the loop's end state
        // takes them in (`loop_body`)
        if let Some(&(mark, _)) = self.loop_exits.last() {
            let here = self.changes_since(mark);
            if let Some((_, exits)) = self.loop_exits.last_mut() {
                super::stmts::merge_changes(exits, &here);
            }
        }
        if self.loops == 0 {
            let in_fn = !self.returns.is_empty();
            let word = if matches!(s.kind, StmtKind::Break) {
                "break"
            } else {
                "continue"
            };
            let d = self.error(code::PLACE, s.span, format!("`{word}` outside a loop"));
            d.label = "not in a `while`, `repeat` or `for`".into();
            if in_fn {
                d.help = Some(
                    "a loop around a call does not count: `break` leaves only a loop in the same function"
                        .into(),
                );
            }
        }
    }

    /// `return [VALUE]` at `span`: inside a function, whose every `return`
    /// gives one kind of value (or one of several tasks).
    pub(super) fn return_stmt(&mut self, span: Span, value: Option<&Expr>) {
        let v = value.map(|e| (self.expr(e), e.span));
        // the axes as the function leaves here: its effect takes them in
        // (`Ctx::instantiate`)
        if let Some(&(mark, _)) = self.fn_exits.last() {
            let here = self.changes_since(mark);
            if let Some((_, exits)) = self.fn_exits.last_mut() {
                exits.push(here);
            }
        }
        let Some(slot) = self.returns.last_mut() else {
            self.error(code::PLACE, span, "`return` outside a function")
                .label = "not in a function".into();
            return;
        };
        let (ty, span) = match v {
            Some((v, span)) => (v.ty, span),
            None => (Ty::Nothing, span),
        };
        match slot {
            None => *slot = Some((ty, span)),
            Some((first, first_span)) => {
                if first.is_unknown() {
                    *slot = Some((ty, span));
                } else if let (Ty::Task(a), Ty::Task(b)) = (&*first, &ty) {
                    // one of several tasks: which one, the run decides
                    *first = Ty::Task(a.union(b));
                } else if *first != ty && !ty.is_unknown() {
                    let (first, first_span) = (first.clone(), *first_span);
                    let d = self.error(
                        code::KIND,
                        span,
                        format!("this function returns {ty} here but {first} elsewhere"),
                    );
                    d.label = format!("{ty}");
                    d.related.push((first_span, format!("{first}")));
                }
            }
        }
    }

    /// An expression standing as a statement; at the top level of a file
    /// its kind is kept (a REPL shows the value).
    pub(super) fn expr_stmt(&mut self, expr: &Expr, top: bool) {
        let v = self.expr(expr);
        if top && self.locals.is_empty() && self.returns.is_empty() {
            self.top_kinds.push((expr.span, v.ty));
        }
    }
}

/// True if running `stmts` can reach their end: no statement among them
/// returns on every path (`return`; an `if` whose both branches return; a
/// `with` whose body returns; a `while true` without `break`).
pub(super) fn falls_through(stmts: &[Stmt]) -> bool {
    !stmts.iter().any(always_returns)
}

/// True if statement `s` returns on every path through it.
fn always_returns(s: &Stmt) -> bool {
    match &s.kind {
        StmtKind::Return { .. } => true,
        StmtKind::If {
            then,
            otherwise: Some(otherwise),
            ..
        } => !falls_through(&then.stmts) && !falls_through(&otherwise.stmts),
        StmtKind::With { body, .. } => !falls_through(&body.stmts),
        StmtKind::While { cond, body } => {
            matches!(cond.kind, ExprKind::Bool(true)) && !breaks(&body.stmts)
        }
        _ => false,
    }
}

/// True if a `break` among `stmts` leaves the loop they are the body of
/// (one in a nested loop leaves only that).
fn breaks(stmts: &[Stmt]) -> bool {
    stmts.iter().any(|s| match &s.kind {
        StmtKind::Break => true,
        StmtKind::If {
            then, otherwise, ..
        } => breaks(&then.stmts) || otherwise.as_ref().is_some_and(|o| breaks(&o.stmts)),
        StmtKind::With { body, .. } => breaks(&body.stmts),
        StmtKind::WaitUntil {
            otherwise: Some(o), ..
        } => breaks(&o.stmts),
        _ => false,
    })
}
