//! Lowering: pest pairs into the typed AST.
//!
//! Every node gets the exact byte range of its source. pest extends a pair
//! over trailing spaces (and comments) when the rule ends in an optional part,
//! so a node's end is never taken from such a pair: tokens are lowered in
//! source order and the end of the last one lowered is remembered
//! ([`Lower::so_far`]); only atomic pairs and pairs ending in `)` or `}` are
//! taken as pest gives them ([`Lower::exact`]). Expressions are flat in the grammar and put together here
//! by a Pratt parser (precedence as in LANGUAGE.md). The checks the grammar
//! cannot make are made here and reported as parse diagnostics: calls where
//! a declaration needs one, positional arguments after named ones, chained
//! comparisons, repeated `move` clauses, number and unit-power ranges, and
//! expression depth. Lowering never stops at an error; it records it and goes
//! on with a placeholder, so one run reports them all.

use std::cell::{Cell, RefCell};
use std::sync::LazyLock;

use pest::iterators::{Pair, Pairs};
use pest::pratt_parser::{Assoc, Op, PrattParser};

use super::errors;
use super::grammar::Rule;
use crate::diag::Diag;
use crate::syntax::ast::*;
use crate::syntax::span::{FileId, Span};

/// Deepest allowed expression tree (operators and brackets together).
const MAX_EXPR_DEPTH: u32 = 256;

/// Most prefix operators and `^` in one flat expression (each costs the
/// Pratt parser a level of recursion).
const MAX_CHAIN: usize = 64;

static PRATT: LazyLock<PrattParser<Rule>> = LazyLock::new(|| {
    PrattParser::new()
        .op(Op::infix(Rule::op_or, Assoc::Left))
        .op(Op::infix(Rule::op_and, Assoc::Left))
        .op(Op::prefix(Rule::op_not))
        .op(Op::infix(Rule::op_eq, Assoc::Left)
            | Op::infix(Rule::op_ne, Assoc::Left)
            | Op::infix(Rule::op_lt, Assoc::Left)
            | Op::infix(Rule::op_le, Assoc::Left)
            | Op::infix(Rule::op_gt, Assoc::Left)
            | Op::infix(Rule::op_ge, Assoc::Left))
        .op(Op::infix(Rule::op_add, Assoc::Left) | Op::infix(Rule::op_sub, Assoc::Left))
        .op(Op::infix(Rule::op_mul, Assoc::Left)
            | Op::infix(Rule::op_div, Assoc::Left)
            | Op::infix(Rule::op_rem, Assoc::Left))
        .op(Op::prefix(Rule::op_neg))
        .op(Op::infix(Rule::op_pow, Assoc::Right))
        .op(Op::postfix(Rule::field))
});

/// An expression while it is being built.
struct Built {
    expr: Expr,
    /// Height of the tree.
    depth: u32,
    /// A comparison not in parentheses (comparisons do not chain).
    bare_comparison: bool,
}

impl Built {
    fn leaf(expr: Expr) -> Built {
        Built {
            expr,
            depth: 1,
            bare_comparison: false,
        }
    }
}

/// Lowers the pairs of one parse of `text[base..]` in file `file`.
pub(super) struct Lower {
    file: FileId,
    base: usize,
    diags: RefCell<Vec<Diag>>,
    /// End of the last token lowered: where the statement being lowered ends
    /// so far.
    last_end: Cell<usize>,
}

/// Children of a pair that carry meaning (punctuation rules dropped).
fn parts(pair: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    meaningful(pair.into_inner())
}

/// The pairs that carry meaning among some children, in source order.
type Children<'i> = std::iter::Filter<Pairs<'i, Rule>, fn(&Pair<'i, Rule>) -> bool>;

/// The pairs that carry meaning among `pairs` (punctuation rules dropped).
fn meaningful(pairs: Pairs<'_, Rule>) -> Children<'_> {
    pairs.filter(is_meaningful as fn(&Pair<'_, Rule>) -> bool)
}

/// Whether a pair carries meaning (is not punctuation).
fn is_meaningful(p: &Pair<'_, Rule>) -> bool {
    !matches!(
        p.as_rule(),
        Rule::dot
            | Rule::comma
            | Rule::colon
            | Rule::lparen
            | Rule::rparen
            | Rule::lbrace
            | Rule::rbrace
            | Rule::task_lbrace
            | Rule::switch_dot
            | Rule::assign_eq
            | Rule::range_dots
            | Rule::stmt_end
            | Rule::EOI
    )
}

fn is_comparison(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::op_eq | Rule::op_ne | Rule::op_lt | Rule::op_le | Rule::op_gt | Rule::op_ge
    )
}

impl Lower {
    /// A lowering of text that starts at byte `base` of file `file`.
    pub(super) fn new(file: FileId, base: usize) -> Lower {
        Lower {
            file,
            base,
            diags: RefCell::new(Vec::new()),
            last_end: Cell::new(base),
        }
    }

    /// The diagnostics found while lowering.
    pub(super) fn finish(self) -> Vec<Diag> {
        self.diags.into_inner()
    }

    fn report(&self, diag: Diag) {
        self.diags.borrow_mut().push(diag);
    }

    /// The span of a pair that ends in a token of its own (an atomic rule,
    /// or one ending in `)` or `}`), so that pest's span has no trailing
    /// space; it is the last token lowered so far.
    fn exact(&self, pair: &Pair<'_, Rule>) -> Span {
        let span = pair.as_span();
        // Operators are lowered after their operands: never move back.
        self.last_end
            .set(self.last_end.get().max(self.base + span.end()));
        Span::new(self.file, self.base + span.start(), self.base + span.end())
    }

    /// From the start of `pair` to the end of the last token lowered.
    fn so_far(&self, pair: &Pair<'_, Rule>) -> Span {
        let start = self.base + pair.as_span().start();
        Span::new(self.file, start, self.last_end.get().max(start))
    }

    /// A name (an atomic pair).
    fn ident(&self, pair: Pair<'_, Rule>) -> Ident {
        let span = self.exact(&pair);
        Ident {
            name: pair.as_str().to_string(),
            span,
        }
    }

    /// The statements of a `program` or `fragment` pair.
    pub(super) fn statements(&self, pairs: Pairs<'_, Rule>) -> Vec<Stmt> {
        pairs
            .flat_map(|p| p.into_inner())
            .filter_map(|p| self.stmt(p))
            .collect()
    }

    fn block(&self, pair: Pair<'_, Rule>) -> Block {
        let whole = pair.clone();
        let stmts = parts(pair).filter_map(|p| self.stmt(p)).collect();
        Block {
            stmts,
            span: self.exact(&whole),
        }
    }

    /// One statement, or `None` for a pair that is not one (or is too broken
    /// to build; the error is reported).
    fn stmt(&self, pair: Pair<'_, Rule>) -> Option<Stmt> {
        let whole = pair.clone();
        let children = pair.into_inner();
        let first = children.clone().next()?;
        self.exact(&first);
        let last = children.clone().next_back();
        let kind = self.stmt_kind(whole.as_rule(), &mut meaningful(children))?;
        // `task ... { }` and `world { }` end in their own `}`.
        if let Some(close) = last {
            if close.as_rule() == Rule::rbrace {
                self.exact(&close);
            }
        }
        Some(Stmt {
            kind,
            span: self.so_far(&whole),
        })
    }

    /// The statement of rule `rule` from its children, one function per
    /// kind; `None` for a rule that is not a statement or a pair too broken
    /// to build.
    fn stmt_kind(&self, rule: Rule, it: &mut Children<'_>) -> Option<StmtKind> {
        match rule {
            Rule::use_stmt => Some(self.use_stmt(it)),
            Rule::robot_decl => self.robot_decl(it),
            Rule::sensor_decl => self.sensor_decl(it),
            Rule::world_decl => self.world_decl(it),
            Rule::frame_decl => self.frame_decl(it),
            Rule::task_decl => self.task_decl(it),
            Rule::fn_decl => self.fn_decl(it),
            Rule::let_stmt => self.let_stmt(it),
            Rule::if_stmt => self.if_stmt(it),
            Rule::while_stmt => self.while_stmt(it),
            Rule::repeat_stmt => self.repeat_stmt(it),
            Rule::for_stmt => self.for_stmt(it),
            Rule::with_stmt => self.with_stmt(it),
            Rule::switch_stmt => self.switch_stmt(it),
            Rule::move_stmt => self.move_stmt(it),
            Rule::wait_until_stmt => self.wait_until_stmt(it),
            Rule::wait_stmt => self.wait_stmt(it),
            Rule::zero_stmt => self.zero_stmt(it),
            Rule::break_stmt => Some(StmtKind::Break),
            Rule::continue_stmt => Some(StmtKind::Continue),
            Rule::return_stmt => self.return_stmt(it),
            Rule::assign_stmt => self.assign_stmt(it),
            Rule::expr_stmt => Some(StmtKind::Expr {
                expr: self.expr(it.next()?),
            }),
            _ => None,
        }
    }

    /// `use a.b.c`.
    fn use_stmt(&self, it: &mut Children<'_>) -> StmtKind {
        StmtKind::Use {
            path: it
                .filter(|p| p.as_rule() == Rule::ident)
                .map(|p| self.ident(p))
                .collect(),
        }
    }

    /// `robot = decoupled(...)`.
    fn robot_decl(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let value = self.expr(it.next()?);
        Some(StmtKind::Robot {
            call: self.call_of(
                value,
                "a robot",
                "decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)",
            )?,
        })
    }

    /// `sensor name = force_torque(...)`.
    fn sensor_decl(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let name = self.ident(it.next()?);
        let value = self.expr(it.next()?);
        Some(StmtKind::Sensor {
            name,
            call: self.call_of(value, "a sensor", "force_torque(period: 7 ms)")?,
        })
    }

    /// `world { object, ... }`.
    fn world_decl(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::World {
            objects: it
                .filter(|p| p.as_rule() == Rule::world_obj)
                .filter_map(|p| self.world_object(p))
                .collect(),
        })
    }

    /// `frame name = value`.
    fn frame_decl(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::Frame {
            name: self.ident(it.next()?),
            value: self.expr(it.next()?),
        })
    }

    /// `task name in frame { axis: controller, ... }`.
    fn task_decl(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let name = self.ident(it.next()?);
        it.next()?;
        let frame = self.expr(it.next()?);
        let axes = it
            .filter(|p| p.as_rule() == Rule::axis_decl)
            .map(|p| self.axis(p))
            .collect();
        Some(StmtKind::Task { name, frame, axes })
    }

    /// `fn name(params) { body }`.
    fn fn_decl(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let name = self.ident(it.next()?);
        let mut params = Vec::new();
        let mut body = None;
        for p in it {
            match p.as_rule() {
                Rule::ident => params.push(self.ident(p)),
                Rule::block => body = Some(self.block(p)),
                _ => {}
            }
        }
        Some(StmtKind::Fn {
            name,
            params,
            body: body?,
        })
    }

    /// `let name = value`.
    fn let_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::Let {
            name: self.ident(it.next()?),
            value: self.expr(it.next()?),
        })
    }

    /// `if cond { } else { }`, the `else` branch a block or another `if`.
    fn if_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let cond = self.expr(it.next()?);
        let then = self.block(it.next()?);
        let otherwise = match (it.next(), it.next()) {
            (Some(_else), Some(p)) if p.as_rule() == Rule::block => Some(self.block(p)),
            (Some(_else), Some(p)) => {
                let inner = self.stmt(p)?;
                Some(Block {
                    span: inner.span,
                    stmts: vec![inner],
                })
            }
            _ => None,
        };
        Some(StmtKind::If {
            cond,
            then,
            otherwise,
        })
    }

    /// `while cond { body }`.
    fn while_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::While {
            cond: self.expr(it.next()?),
            body: self.block(it.next()?),
        })
    }

    /// `repeat count { body }`.
    fn repeat_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::Repeat {
            count: self.expr(it.next()?),
            body: self.block(it.next()?),
        })
    }

    /// `for var in start..end { body }`.
    fn for_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let var = self.ident(it.next()?);
        it.next()?;
        Some(StmtKind::For {
            var,
            start: self.expr(it.next()?),
            end: self.expr(it.next()?),
            body: self.block(it.next()?),
        })
    }

    /// `with task { body }`.
    fn with_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::With {
            task: self.ident(it.next()?),
            body: self.block(it.next()?),
        })
    }

    /// `switch task.axis to controller`.
    fn switch_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let task = self.ident(it.next()?);
        let axis = self.ident(it.next()?);
        it.next()?;
        Some(StmtKind::Switch {
            task,
            axis,
            controller: self.expr(it.next()?),
        })
    }

    /// `move ptp|lin to target` with optional `speed`, `accel`, `until`.
    fn move_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let kind_pair = it.next()?;
        let kind_span = self.exact(&kind_pair);
        let kind = if kind_pair.as_str() == "ptp" {
            MoveKind::Ptp
        } else {
            MoveKind::Lin
        };
        it.next()?;
        let target = self.expr(it.next()?);
        let mut clauses: [Option<(Span, Expr)>; 3] = [None, None, None];
        for clause in it {
            self.move_clause(clause, &mut clauses);
        }
        let [speed, accel, until] = clauses.map(|c| c.map(|(_, e)| e));
        Some(StmtKind::Move {
            kind,
            kind_span,
            target,
            speed,
            accel,
            until,
        })
    }

    /// `wait until cond` with optional `timeout t { otherwise }`.
    fn wait_until_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        it.next()?;
        let cond = self.expr(it.next()?);
        let mut timeout = None;
        let mut otherwise = None;
        while let Some(p) = it.next() {
            match p.as_rule() {
                Rule::kw_timeout => timeout = Some(self.expr(it.next()?)),
                Rule::block => otherwise = Some(self.block(p)),
                _ => {}
            }
        }
        Some(StmtKind::WaitUntil {
            cond,
            timeout,
            otherwise,
        })
    }

    /// `wait duration`.
    fn wait_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::Wait {
            duration: self.expr(it.next()?),
        })
    }

    /// `zero sensor` with optional `over window` and `forced`.
    fn zero_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        let sensor = self.ident(it.next()?);
        let mut window = None;
        let mut forced = false;
        while let Some(p) = it.next() {
            match p.as_rule() {
                Rule::kw_over => window = Some(self.expr(it.next()?)),
                Rule::kw_forced => {
                    self.exact(&p);
                    forced = true;
                }
                _ => {}
            }
        }
        Some(StmtKind::Zero {
            sensor,
            window,
            forced,
        })
    }

    /// `return` with an optional value.
    fn return_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        it.next()?;
        Some(StmtKind::Return {
            value: it.next().map(|p| self.expr(p)),
        })
    }

    /// `a.b.c = value`.
    fn assign_stmt(&self, it: &mut Children<'_>) -> Option<StmtKind> {
        let mut target = Vec::new();
        let mut value = None;
        for p in it {
            match p.as_rule() {
                Rule::ident => target.push(self.ident(p)),
                Rule::expr => value = Some(self.expr(p)),
                _ => {}
            }
        }
        Some(StmtKind::Assign {
            target,
            value: value?,
        })
    }

    /// Records one `speed`/`accel`/`until` clause, reporting a repeated one.
    fn move_clause(&self, clause: Pair<'_, Rule>, slots: &mut [Option<(Span, Expr)>; 3]) {
        let mut it = parts(clause);
        let (Some(word), Some(value)) = (it.next(), it.next()) else {
            return;
        };
        let word_span = self.exact(&word);
        let slot = match word.as_rule() {
            Rule::kw_speed => 0,
            Rule::kw_accel => 1,
            _ => 2,
        };
        let value = self.expr(value);
        match &slots[slot] {
            Some((first, _)) => self.report(
                errors::at(
                    word_span,
                    format!("`{}` is given twice", word.as_str()),
                    "given again here",
                )
                .with_related(*first, "first given here")
                .with_help("give each of `speed`, `accel` and `until` at most once"),
            ),
            None => slots[slot] = Some((word_span, value)),
        }
    }

    fn world_object(&self, pair: Pair<'_, Rule>) -> Option<WorldObject> {
        let whole = pair.clone();
        let mut name = None;
        let mut call = None;
        for p in parts(pair) {
            match p.as_rule() {
                Rule::ident => name = Some(self.ident(p)),
                Rule::expr => {
                    let value = self.expr(p);
                    call = self.call_of(
                        value,
                        "a world object",
                        "spring(axis: z, at: 0 mm, stiffness: 1000 N/m)",
                    );
                }
                _ => {}
            }
        }
        Some(WorldObject {
            name,
            call: call?,
            span: self.so_far(&whole),
        })
    }

    fn axis(&self, pair: Pair<'_, Rule>) -> AxisDecl {
        let whole = pair.clone();
        let mut it = parts(pair);
        let axis = it.next().map(|p| self.ident(p));
        let controller = it.next().map(|p| self.expr(p));
        let span = self.so_far(&whole);
        AxisDecl {
            axis: axis.unwrap_or_else(|| Ident {
                name: String::new(),
                span,
            }),
            controller: controller.unwrap_or_else(|| placeholder(span)),
            span,
        }
    }

    /// The call an expression must be, or a report that it is not.
    fn call_of(&self, value: Expr, what: &str, example: &str) -> Option<Call> {
        match value.kind {
            ExprKind::Call(call) => Some(call),
            _ => {
                self.report(
                    errors::at(
                        value.span,
                        format!("expected a call that makes {what}, such as `{example}`"),
                        "not a call",
                    )
                    .with_help(format!(
                        "{what} is made by calling its constructor, with named arguments"
                    )),
                );
                None
            }
        }
    }

    /// An `expr` pair as an expression.
    pub(super) fn expr(&self, pair: Pair<'_, Rule>) -> Expr {
        self.built(pair).expr
    }

    fn built(&self, pair: Pair<'_, Rule>) -> Built {
        let whole = pair.clone();
        let inner = pair.into_inner();
        if inner.len() == 1 {
            if let Some(only) = inner.clone().next() {
                // A lone value, the most common case: no operators to order.
                return self.primary(only);
            }
        }
        let chain = inner
            .clone()
            .filter(|p| matches!(p.as_rule(), Rule::op_neg | Rule::op_not | Rule::op_pow))
            .count();
        if chain > MAX_CHAIN {
            let span = self.so_far(&whole);
            self.report(errors::at(
                span,
                "this expression is too long",
                format!("more than {MAX_CHAIN} `-`, `not` or `^` in one expression"),
            ));
            return Built::leaf(placeholder(span));
        }
        let built = PRATT
            .map_primary(|p| self.primary(p))
            .map_prefix(|op, rhs| {
                let op_span = self.exact(&op);
                let op = if op.as_rule() == Rule::op_neg {
                    UnaryOp::Neg
                } else {
                    UnaryOp::Not
                };
                let span = op_span.to(rhs.expr.span);
                let depth = rhs.depth + 1;
                self.node(
                    ExprKind::Unary {
                        op,
                        operand: Box::new(rhs.expr),
                    },
                    span,
                    depth,
                    false,
                )
            })
            .map_postfix(|lhs, field| {
                let name = parts(field).next().map(|p| self.ident(p));
                let name = name.unwrap_or_else(|| Ident {
                    name: String::new(),
                    span: lhs.expr.span,
                });
                let span = lhs.expr.span.to(name.span);
                let depth = lhs.depth + 1;
                self.node(
                    ExprKind::Field {
                        base: Box::new(lhs.expr),
                        field: name,
                    },
                    span,
                    depth,
                    false,
                )
            })
            .map_infix(|lhs, op, rhs| self.binary(lhs, op, rhs))
            .parse(inner);
        built
    }

    fn node(&self, kind: ExprKind, span: Span, depth: u32, bare_comparison: bool) -> Built {
        if depth > MAX_EXPR_DEPTH {
            // Keep the tree flat from here on: a deep tree would cost stack
            // to build, to drop and in every later stage.
            if depth == MAX_EXPR_DEPTH + 1 {
                self.report(errors::at(
                    span,
                    "this expression is nested too deeply",
                    format!("more than {MAX_EXPR_DEPTH} levels of operators and brackets"),
                ));
            }
            return Built {
                expr: placeholder(span),
                depth,
                bare_comparison,
            };
        }
        Built {
            expr: Expr { kind, span },
            depth,
            bare_comparison,
        }
    }

    fn binary(&self, lhs: Built, op: Pair<'_, Rule>, rhs: Built) -> Built {
        let op_span = self.exact(&op);
        let rule = op.as_rule();
        let comparison = is_comparison(rule);
        if comparison && (lhs.bare_comparison || rhs.bare_comparison) {
            self.report(
                errors::at(
                    op_span,
                    "comparisons cannot be chained",
                    "a second comparison",
                )
                .with_related(lhs.expr.span, "this is already a comparison")
                .with_help("combine two comparisons with `and`, as in `a < b and b < c`"),
            );
        }
        let op = match rule {
            Rule::op_or => BinaryOp::Or,
            Rule::op_and => BinaryOp::And,
            Rule::op_eq => BinaryOp::Eq,
            Rule::op_ne => BinaryOp::Ne,
            Rule::op_lt => BinaryOp::Lt,
            Rule::op_le => BinaryOp::Le,
            Rule::op_gt => BinaryOp::Gt,
            Rule::op_ge => BinaryOp::Ge,
            Rule::op_add => BinaryOp::Add,
            Rule::op_sub => BinaryOp::Sub,
            Rule::op_mul => BinaryOp::Mul,
            Rule::op_div => BinaryOp::Div,
            Rule::op_rem => BinaryOp::Rem,
            _ => BinaryOp::Pow,
        };
        let span = lhs.expr.span.to(rhs.expr.span);
        let depth = lhs.depth.max(rhs.depth) + 1;
        self.node(
            ExprKind::Binary {
                op,
                op_span,
                lhs: Box::new(lhs.expr),
                rhs: Box::new(rhs.expr),
            },
            span,
            depth,
            comparison,
        )
    }

    fn primary(&self, pair: Pair<'_, Rule>) -> Built {
        match pair.as_rule() {
            Rule::quantity => Built::leaf(self.quantity(pair)),
            Rule::string => Built::leaf(Expr {
                span: self.exact(&pair),
                kind: ExprKind::Str(unescape(pair.as_str())),
            }),
            Rule::bool_lit => Built::leaf(Expr {
                span: self.exact(&pair),
                kind: ExprKind::Bool(pair.as_str() == "true"),
            }),
            Rule::call => self.call_or_name(pair),
            Rule::paren => self.paren(pair),
            _ => Built::leaf(placeholder(self.exact(&pair))),
        }
    }

    fn paren(&self, pair: Pair<'_, Rule>) -> Built {
        let whole = pair.clone();
        let children = pair.into_inner();
        let has_comma = children.clone().any(|p| p.as_rule() == Rule::comma);
        let mut items: Vec<Built> = meaningful(children).map(|p| self.built(p)).collect();
        let span = self.exact(&whole);
        if items.len() == 1 && !has_comma {
            let mut inner = items.remove(0);
            inner.expr.span = span;
            inner.bare_comparison = false;
            return inner;
        }
        if items.len() == 1 {
            self.report(
                errors::at(
                    span,
                    "a vector needs at least two elements",
                    "only one element",
                )
                .with_help("drop the `,` for a value in parentheses"),
            );
        }
        let depth = items.iter().map(|b| b.depth).max().unwrap_or(0) + 1;
        let items = items.into_iter().map(|b| b.expr).collect();
        self.node(ExprKind::Tuple(items), span, depth, false)
    }

    /// A `call` pair: a name alone, or a call when arguments follow.
    fn call_or_name(&self, pair: Pair<'_, Rule>) -> Built {
        let start = self.base + pair.as_span().start();
        let mut inner = pair.into_inner();
        let callee = match inner.next() {
            Some(p) => self.ident(p),
            None => Ident {
                name: String::new(),
                span: Span::new(self.file, start, start),
            },
        };
        let Some(close) = inner.next_back() else {
            return Built::leaf(Expr {
                span: callee.span,
                kind: ExprKind::Name(callee),
            });
        };
        let close_end = self.base + close.as_span().end();
        let span = Span::new(self.file, start, close_end);
        let mut args = Vec::new();
        let mut depth = 1;
        let mut first_named: Option<Span> = None;
        let arg_pairs = inner.filter(|p| matches!(p.as_rule(), Rule::named_arg | Rule::pos_arg));
        for arg in arg_pairs {
            let arg_start = self.base + arg.as_span().start();
            let named = arg.as_rule() == Rule::named_arg;
            let mut parts = parts(arg);
            let name = if named {
                parts.next().map(|p| self.ident(p))
            } else {
                None
            };
            let Some(value) = parts.next() else { continue };
            let value = self.built(value);
            let arg_span = Span::new(self.file, arg_start, value.expr.span.end as usize);
            depth = depth.max(value.depth + 1);
            match (named, first_named) {
                (true, None) => first_named = Some(arg_span),
                (false, Some(first)) => self.report(
                    errors::at(
                        arg_span,
                        "a positional argument after a named one",
                        "positional argument",
                    )
                    .with_related(first, "the first named argument")
                    .with_help("give the positional arguments first, then the named ones"),
                ),
                _ => {}
            }
            args.push(Arg {
                name,
                value: value.expr,
                span: arg_span,
            });
        }
        self.last_end.set(self.last_end.get().max(close_end));
        Built {
            expr: Expr {
                kind: ExprKind::Call(Call { callee, args, span }),
                span,
            },
            depth,
            bare_comparison: false,
        }
    }

    fn quantity(&self, pair: Pair<'_, Rule>) -> Expr {
        let start = self.base + pair.as_span().start();
        let mut end = start;
        let mut it = pair.into_inner();
        let mut value = 0.0;
        if let Some(number) = it.next() {
            end = self.base + number.as_span().end();
            match errors::number_value(number.as_str()) {
                Some(v) => value = v,
                None => {
                    let diag = errors::check_number(self.file, number.as_str(), start);
                    self.diags.borrow_mut().extend(diag);
                }
            }
        }
        let unit = match it.next() {
            Some(p) if p.as_rule() == Rule::unit => {
                let unit = self.unit(p);
                end = unit.span.end as usize;
                Some(unit)
            }
            Some(p) => {
                let start = self.base + p.as_span().start();
                if let Some(d) = errors::check_unit_word(self.file, p.as_str(), start) {
                    self.report(d);
                }
                None
            }
            None => None,
        };
        self.last_end.set(self.last_end.get().max(end));
        Expr {
            kind: ExprKind::Quantity { value, unit },
            span: Span::new(self.file, start, end),
        }
    }

    fn unit(&self, pair: Pair<'_, Rule>) -> UnitExpr {
        let start = self.base + pair.as_span().start();
        // the last token's end: the rule's own span takes in the spaces after
        let last = pair.clone().into_inner().last();
        let end = self.base + last.map_or(pair.as_span().end(), |p| p.as_span().end());
        let mut factors = Vec::new();
        self.unit_factors(pair, 1, &mut factors);
        UnitExpr {
            factors,
            span: Span::new(self.file, start, end),
        }
    }

    /// The factors of a unit or of a group in it, their powers multiplied by
    /// `outer` (-1 for a group after `/`).
    fn unit_factors(&self, pair: Pair<'_, Rule>, outer: i32, factors: &mut Vec<UnitFactor>) {
        let mut sign = outer;
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::unit_div => sign = -outer,
                Rule::unit_mul => sign = outer,
                Rule::unit_group => self.unit_factors(p, sign, factors),
                Rule::unit_factor => {
                    let mut inner = p.into_inner();
                    let Some(name) = inner.next() else { continue };
                    let name = self.ident(name);
                    let power = match inner.next() {
                        Some(k) => {
                            let k_span = self.exact(&k);
                            match k.as_str().parse::<i32>().ok().map(|k| k * sign) {
                                Some(k) if i8::try_from(k).is_ok() => k as i8,
                                _ => {
                                    self.report(errors::bad_power(k_span));
                                    1
                                }
                            }
                        }
                        None => sign as i8,
                    };
                    factors.push(UnitFactor { name, power });
                }
                _ => {}
            }
        }
    }
}

/// Stands in for an expression that could not be built (an error is reported).
fn placeholder(span: Span) -> Expr {
    Expr {
        kind: ExprKind::Bool(false),
        span,
    }
}

/// The text of a string literal (with its quotes) with escapes resolved.
fn unescape(quoted: &str) -> String {
    let body = quoted
        .strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(quoted);
    let mut out = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('t') => out.push('\t'),
            Some(other) => out.push(other),
            None => {}
        }
    }
    out
}
