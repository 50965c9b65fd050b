//! Parser tests: the example programs parse, spans are exact on tricky
//! inputs, wrong programs give the diagnostics in `tests/suite/snapshots/` (review a
//! changed snapshot, then regenerate with `INSTA_UPDATE=always cargo test
//! --test suite parse::`), and no input makes the parser panic.

use std::fmt::Write as _;

use fprog::diag::{self, Kind, Style};
use fprog::syntax::ast::*;
use fprog::syntax::parse;
use fprog::syntax::span::{FileId, SourceMap, Span};
use proptest::prelude::*;

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/programs/examples");

fn examples() -> Vec<(String, String)> {
    fprog_files(EXAMPLES)
}

/// The `.fprog` files of a directory, sorted by name.
fn fprog_files(dir: &str) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "fprog"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("a readable example");
            (p.display().to_string(), text)
        })
        .collect();
    files.sort();
    files
}

/// The rendered diagnostics of a program that must not parse.
fn report(src: &str) -> String {
    let mut sources = SourceMap::new();
    let file = sources.add("test.fprog", src);
    let diags = parse(file, src).expect_err("the program should not parse");
    for d in &diags {
        assert_eq!(d.kind, Kind::Parse);
    }
    let rendered = diag::render(&diags, &sources, Style::PLAIN);
    format!("{src}\n---\n{rendered}")
}

fn parse_ok(src: &str) -> Program {
    let mut sources = SourceMap::new();
    let file = sources.add("test.fprog", src);
    parse(file, src)
        .unwrap_or_else(|diags| panic!("{}", diag::render(&diags, &sources, Style::PLAIN)))
}

fn text(src: &str, span: Span) -> &str {
    &src[span.start as usize..span.end as usize]
}

/// An expression as a compact S-expression: `(/ (* 0.5 omega) ks)`.
fn sexpr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Quantity { value, unit } => match unit {
            None => format!("{value}"),
            Some(u) => {
                let mut s = format!("{value}[");
                for (i, f) in u.factors.iter().enumerate() {
                    if i > 0 {
                        s.push(' ');
                    }
                    let _ = write!(s, "{}^{}", f.name.name, f.power);
                }
                s + "]"
            }
        },
        ExprKind::Bool(b) => format!("{b}"),
        ExprKind::Str(s) => format!("{s:?}"),
        ExprKind::Name(n) => n.name.clone(),
        ExprKind::Field { base, field } => format!("{}.{}", sexpr(base), field.name),
        ExprKind::Call(c) => call_sexpr(c),
        ExprKind::Unary { op, operand } => {
            let op = if *op == UnaryOp::Neg { "neg" } else { "not" };
            format!("({op} {})", sexpr(operand))
        }
        ExprKind::Binary { op, lhs, rhs, .. } => {
            format!("({} {} {})", op.symbol(), sexpr(lhs), sexpr(rhs))
        }
        ExprKind::Tuple(items) => {
            let items: Vec<String> = items.iter().map(sexpr).collect();
            format!("[{}]", items.join(" "))
        }
    }
}

fn call_sexpr(c: &Call) -> String {
    let args: Vec<String> = c
        .args
        .iter()
        .map(|a| match &a.name {
            Some(n) => format!("{}: {}", n.name, sexpr(&a.value)),
            None => sexpr(&a.value),
        })
        .collect();
    format!("{}({})", c.callee.name, args.join(", "))
}

/// The value of the one statement `x = ...` of a program.
fn assigned(src: &str) -> Expr {
    let p = parse_ok(src);
    match p.stmts.into_iter().next().map(|s| s.kind) {
        Some(StmtKind::Assign { value, .. }) => value,
        other => panic!("not an assignment: {other:?}"),
    }
}

// ------------------------------------------------------------------ examples

#[test]
fn every_example_program_parses() {
    let files = examples();
    assert!(files.len() >= 10, "examples not found in {EXAMPLES}");
    let ours = ["programs", "stdlib"]
        .iter()
        .map(|d| format!("{}/{d}", env!("CARGO_MANIFEST_DIR")))
        .filter(|d| std::path::Path::new(d).is_dir())
        .flat_map(|d| fprog_files(&d));
    for (name, src) in files.into_iter().chain(ours) {
        // Windows line ends parse the same.
        assert!(
            parse(FileId(0), &src.replace('\n', "\r\n")).is_ok(),
            "{name} with CRLF"
        );
        let mut sources = SourceMap::new();
        let file = sources.add(name.clone(), src.as_str());
        if let Err(diags) = parse(file, &src) {
            panic!("{name}:\n{}", diag::render(&diags, &sources, Style::PLAIN));
        }
    }
}

/// True when `gap` holds only spaces, newlines, `;` and comments.
fn is_filler(gap: &str) -> bool {
    let mut rest = gap;
    loop {
        rest = rest.trim_start_matches(|c: char| c.is_whitespace() || c == ';');
        if rest.is_empty() {
            return true;
        }
        if let Some(after) = rest.strip_prefix("//") {
            rest = after.find('\n').map_or("", |k| &after[k..]);
        } else if let Some(after) = rest.strip_prefix("/*") {
            match after.find("*/") {
                Some(k) => rest = &after[k + 2..],
                None => return false,
            }
        } else {
            return false;
        }
    }
}

/// Statement spans neither stop short nor run on: between two statements,
/// and between the last one and the end of its block, there is only filler.
fn check_statement_spans(src: &str, stmts: &[Stmt], from: usize, to: usize) {
    let mut at = from;
    for s in stmts {
        let (start, end) = (s.span.start as usize, s.span.end as usize);
        assert!(
            is_filler(&src[at..start]),
            "before {:?}: {:?}",
            &src[start..end],
            &src[at..start]
        );
        let t = &src[start..end];
        assert_eq!(t, t.trim(), "statement span has spaces: {t:?}");
        for block in blocks(s) {
            let (b0, b1) = (block.span.start as usize, block.span.end as usize);
            if let [Stmt {
                kind: StmtKind::If { .. },
                span,
            }] = block.stmts.as_slice()
            {
                if *span == block.span {
                    // `else if`: the block is the inner `if`
                    check_statement_spans(src, &block.stmts, b0, b1);
                    continue;
                }
            }
            assert!(
                src[b0..].starts_with('{') && src[..b1].ends_with('}'),
                "{:?}",
                &src[b0..b1]
            );
            check_statement_spans(src, &block.stmts, b0 + 1, b1 - 1);
        }
        at = end;
    }
    assert!(
        is_filler(&src[at..to]),
        "after the last statement: {:?}",
        &src[at..to]
    );
}

fn blocks(s: &Stmt) -> Vec<&Block> {
    match &s.kind {
        StmtKind::Fn { body, .. }
        | StmtKind::While { body, .. }
        | StmtKind::Repeat { body, .. }
        | StmtKind::For { body, .. }
        | StmtKind::With { body, .. } => vec![body],
        StmtKind::If {
            then, otherwise, ..
        } => std::iter::once(then).chain(otherwise).collect(),
        StmtKind::WaitUntil { otherwise, .. } => otherwise.iter().collect(),
        _ => vec![],
    }
}

#[test]
fn statement_spans_of_the_examples_are_exact() {
    for (name, src) in examples() {
        let p = parse_ok(&src);
        assert_eq!(p.span, Span::new(FileId(0), 0, src.len()), "{name}");
        check_statement_spans(&src, &p.stmts, 0, src.len());
    }
    let src = "let a = b * c // end\nif a { wait 1 s; x = f(1) }\nelse if b { return } else { move lin to p speed 2 * v }\nwhile a < 3 N {\n  a = a + 1 N   \n}\nwait until x > 1 timeout 3 s\nreturn\n";
    let p = parse_ok(src);
    check_statement_spans(src, &p.stmts, 0, src.len());
    let ends: Vec<&str> = p.stmts.iter().map(|s| text(src, s.span)).collect();
    assert_eq!(ends[0], "let a = b * c");
    assert!(ends[1].ends_with("speed 2 * v }"));
    assert_eq!(ends[3], "wait until x > 1 timeout 3 s");
    assert_eq!(ends[4], "return");
}

// ------------------------------------------------------------------ units

#[test]
fn units_with_slash_and_power() {
    let src = "a = 1000 N/m\nb = 1 m/s^2\nc = 50/s\nd = 50 /s\ne = 3 N*m\nf = 2 s^-2\n";
    let p = parse_ok(src);
    let values: Vec<(String, &str, &str)> = p
        .stmts
        .iter()
        .map(|s| match &s.kind {
            StmtKind::Assign { value, .. } => {
                let ExprKind::Quantity { unit: Some(u), .. } = &value.kind else {
                    panic!("no unit in {:?}", text(src, s.span))
                };
                (sexpr(value), text(src, value.span), text(src, u.span))
            }
            k => panic!("{k:?}"),
        })
        .collect();
    assert_eq!(
        values,
        vec![
            ("1000[N^1 m^-1]".to_string(), "1000 N/m", "N/m"),
            ("1[m^1 s^-2]".to_string(), "1 m/s^2", "m/s^2"),
            ("50[s^-1]".to_string(), "50/s", "/s"),
            ("50[s^-1]".to_string(), "50 /s", "/s"),
            ("3[N^1 m^1]".to_string(), "3 N*m", "N*m"),
            ("2[s^-2]".to_string(), "2 s^-2", "s^-2"),
        ]
    );
    let StmtKind::Assign { value, .. } = &p.stmts[1].kind else {
        unreachable!()
    };
    let ExprKind::Quantity { unit: Some(u), .. } = &value.kind else {
        unreachable!()
    };
    let names: Vec<&str> = u.factors.iter().map(|f| text(src, f.name.span)).collect();
    assert_eq!(names, ["m", "s"]);
}

#[test]
fn a_division_by_a_name_is_not_a_unit() {
    assert_eq!(
        sexpr(&assigned("kp = 0.5 * omega / ks")),
        "(/ (* 0.5 omega) ks)"
    );
    assert_eq!(sexpr(&assigned("x = 2 / ks")), "(/ 2 ks)");
    assert_eq!(sexpr(&assigned("x = 2/ks")), "(/ 2 ks)");
    assert_eq!(sexpr(&assigned("x = 2 * s")), "(* 2 s)");
    // a unit name after `/` is a unit: `2 / s` is a rate
    assert_eq!(sexpr(&assigned("x = 2 / s")), "2[s^-1]");
    assert_eq!(sexpr(&assigned("x = 10 N / k")), "(/ 10[N^1] k)");
    assert_eq!(sexpr(&assigned("x = 2 ^ 3")), "(^ 2 3)");
}

#[test]
fn unary_minus_applies_to_the_quantity() {
    let src = "x = -5 mm";
    let e = assigned(src);
    assert_eq!(sexpr(&e), "(neg 5[mm^1])");
    assert_eq!(text(src, e.span), "-5 mm");
    let ExprKind::Unary { operand, .. } = &e.kind else {
        unreachable!()
    };
    assert_eq!(text(src, operand.span), "5 mm");
}

// ------------------------------------------------------------------ expressions

#[test]
fn precedence_and_associativity() {
    assert_eq!(
        sexpr(&assigned("x = not a < b and c or d")),
        "(or (and (not (< a b)) c) d)"
    );
    assert_eq!(sexpr(&assigned("x = -2^2")), "(neg (^ 2 2))");
    assert_eq!(sexpr(&assigned("x = 2^3^2")), "(^ 2 (^ 3 2))");
    assert_eq!(sexpr(&assigned("x = a - b - c")), "(- (- a b) c)");
    assert_eq!(sexpr(&assigned("x = a + b * c")), "(+ a (* b c))");
    assert_eq!(sexpr(&assigned("x = (a + b) * c")), "(* (+ a b) c)");
    assert_eq!(sexpr(&assigned("x = -force.z")), "(neg force.z)");
    assert_eq!(
        sexpr(&assigned("x = true == not false")),
        "(== true (not false))"
    );
    assert_eq!(
        sexpr(&assigned("x = (600 mm, 0 mm, 400 mm)")),
        "[600[mm^1] 0[mm^1] 400[mm^1]]"
    );
}

#[test]
fn binary_spans_cover_operands_and_parentheses() {
    let src = "x = (a + b) * c";
    let e = assigned(src);
    assert_eq!(text(src, e.span), "(a + b) * c");
    let ExprKind::Binary { lhs, op_span, .. } = &e.kind else {
        unreachable!()
    };
    assert_eq!(text(src, lhs.span), "(a + b)");
    assert_eq!(text(src, *op_span), "*");
}

#[test]
fn nested_calls_and_named_arguments() {
    let src = "frame work = base * trans(600 mm, 0 mm, abs(-4 mm)) * rot_x(180 deg)";
    let p = parse_ok(src);
    let StmtKind::Frame { name, value } = &p.stmts[0].kind else {
        panic!()
    };
    assert_eq!(name.name, "work");
    assert_eq!(
        sexpr(value),
        "(* (* base trans(600[mm^1], 0[mm^1], abs((neg 4[mm^1])))) rot_x(180[deg^1]))"
    );
    let ExprKind::Binary { lhs, rhs, .. } = &value.kind else {
        panic!()
    };
    assert_eq!(text(src, rhs.span), "rot_x(180 deg)");
    let ExprKind::Binary { rhs: trans, .. } = &lhs.kind else {
        panic!()
    };
    let ExprKind::Call(call) = &trans.kind else {
        panic!()
    };
    assert_eq!(text(src, call.span), "trans(600 mm, 0 mm, abs(-4 mm))");
    assert_eq!(text(src, call.callee.span), "trans");
    assert_eq!(text(src, call.args[2].span), "abs(-4 mm)");
    assert_eq!(text(src, p.stmts[0].span), src);

    let src = "z = force(10 N, stiffness: 2260 N/m)";
    let e = assigned(src);
    let ExprKind::Call(call) = &e.kind else {
        panic!()
    };
    assert_eq!(call.args.len(), 2);
    assert!(call.args[0].name.is_none());
    let named = &call.args[1];
    assert_eq!(
        named.name.as_ref().map(|n| n.name.as_str()),
        Some("stiffness")
    );
    assert_eq!(text(src, named.span), "stiffness: 2260 N/m");
    assert_eq!(text(src, named.value.span), "2260 N/m");
}

#[test]
fn calls_break_over_lines() {
    let src = "robot = decoupled(\n    omega: 50/s,   // the loop\n    zeta: 0.75,\n    cycle: 2 ms,\n)\nwait 1 s\n";
    let p = parse_ok(src);
    assert_eq!(p.stmts.len(), 2);
    let StmtKind::Robot { call } = &p.stmts[0].kind else {
        panic!()
    };
    assert_eq!(
        call_sexpr(call),
        "decoupled(omega: 50[s^-1], zeta: 0.75, cycle: 2[ms^1])"
    );
    assert_eq!(
        text(src, p.stmts[0].span),
        &src[..src.find(")\n").unwrap() + 1]
    );
    let src = "x = a +\n    b\n";
    assert_eq!(sexpr(&assigned(src)), "(+ a b)");
}

#[test]
fn dotted_assignment_and_keywords_that_are_names() {
    let src = "world.table.stiffness = 2000 N/m";
    let p = parse_ok(src);
    let StmtKind::Assign { target, value } = &p.stmts[0].kind else {
        panic!()
    };
    let names: Vec<&str> = target.iter().map(|i| i.name.as_str()).collect();
    assert_eq!(names, ["world", "table", "stiffness"]);
    assert_eq!(text(src, target[2].span), "stiffness");
    assert_eq!(text(src, value.span), "2000 N/m");
    assert_eq!(p.stmts[0].span, Span::new(FileId(0), 0, src.len()));

    let src = "print(force.z, pos.x, gap.value, time, speed)\nrobot.x = 1";
    let p = parse_ok(src);
    let StmtKind::Expr { expr } = &p.stmts[0].kind else {
        panic!()
    };
    assert_eq!(sexpr(expr), "print(force.z, pos.x, gap.value, time, speed)");
    assert!(matches!(&p.stmts[1].kind, StmtKind::Assign { target, .. } if target.len() == 2));
}

#[test]
fn else_if_is_a_block_holding_one_if() {
    let src = "if a {\n  x = 1\n} else if b {\n  x = 2\n}\nelse {\n  x = 3\n}";
    let p = parse_ok(src);
    assert_eq!(p.stmts.len(), 1);
    assert_eq!(text(src, p.stmts[0].span), src);
    let StmtKind::If {
        then, otherwise, ..
    } = &p.stmts[0].kind
    else {
        panic!()
    };
    assert_eq!(text(src, then.span), "{\n  x = 1\n}");
    let otherwise = otherwise.as_ref().expect("an else");
    assert_eq!(otherwise.stmts.len(), 1);
    let inner = &otherwise.stmts[0];
    assert!(text(src, inner.span).starts_with("if b {"));
    assert!(text(src, inner.span).ends_with("x = 3\n}"));
    assert_eq!(otherwise.span, inner.span);
    let StmtKind::If {
        cond,
        otherwise: last,
        ..
    } = &inner.kind
    else {
        panic!()
    };
    assert_eq!(text(src, cond.span), "b");
    assert_eq!(text(src, last.as_ref().unwrap().span), "{\n  x = 3\n}");
}

#[test]
fn comments_between_tokens() {
    let src = "wait /* a */ 500 /* b */ ms // c\n/* whole\nlines */ let k = 1 // d";
    let p = parse_ok(src);
    assert_eq!(p.stmts.len(), 2);
    let StmtKind::Wait { duration } = &p.stmts[0].kind else {
        panic!()
    };
    assert_eq!(text(src, duration.span), "500 /* b */ ms");
    assert_eq!(text(src, p.stmts[0].span), "wait /* a */ 500 /* b */ ms");
    assert_eq!(text(src, p.stmts[1].span), "let k = 1");
}

#[test]
fn declarations() {
    let src = "use std.manutec_r2\nsensor ft = force_torque(period: 7 ms)\nworld {\n  spring(axis: z, at: 0 mm)\n  table = plane(normal: (0, 0, 1))\n}\ntask t in tool * trans(0 mm, 0 mm, 1 mm) { z: force(1 N); x: position, y: velocity(1 mm/s) }\nfn approach(depth, speed,) {\n  return depth\n}";
    let p = parse_ok(src);
    let kinds: Vec<String> = p
        .stmts
        .iter()
        .map(|s| format!("{:?}", std::mem::discriminant(&s.kind)))
        .collect();
    assert_eq!(kinds.len(), 5);
    let StmtKind::Use { path } = &p.stmts[0].kind else {
        panic!()
    };
    assert_eq!(
        path.iter().map(|i| i.name.as_str()).collect::<Vec<_>>(),
        ["std", "manutec_r2"]
    );
    let StmtKind::Sensor { name, call } = &p.stmts[1].kind else {
        panic!()
    };
    assert_eq!(
        (name.name.as_str(), call_sexpr(call).as_str()),
        ("ft", "force_torque(period: 7[ms^1])")
    );
    let StmtKind::World { objects } = &p.stmts[2].kind else {
        panic!()
    };
    assert_eq!(objects.len(), 2);
    assert!(objects[0].name.is_none());
    assert_eq!(
        text(src, objects[1].span),
        "table = plane(normal: (0, 0, 1))"
    );
    assert_eq!(objects[1].name.as_ref().unwrap().name, "table");
    let StmtKind::Task { name, frame, axes } = &p.stmts[3].kind else {
        panic!()
    };
    assert_eq!(name.name, "t");
    assert_eq!(text(src, frame.span), "tool * trans(0 mm, 0 mm, 1 mm)");
    let axes: Vec<(&str, String, &str)> = axes
        .iter()
        .map(|a| {
            (
                a.axis.name.as_str(),
                sexpr(&a.controller),
                text(src, a.span),
            )
        })
        .collect();
    assert_eq!(
        axes,
        vec![
            ("z", "force(1[N^1])".to_string(), "z: force(1 N)"),
            ("x", "position".to_string(), "x: position"),
            (
                "y",
                "velocity(1[mm^1 s^-1])".to_string(),
                "y: velocity(1 mm/s)"
            ),
        ]
    );
    let StmtKind::Fn { name, params, body } = &p.stmts[4].kind else {
        panic!()
    };
    assert_eq!(name.name, "approach");
    assert_eq!(
        params.iter().map(|i| i.name.as_str()).collect::<Vec<_>>(),
        ["depth", "speed"]
    );
    assert!(matches!(
        &body.stmts[0].kind,
        StmtKind::Return { value: Some(_) }
    ));
}

#[test]
fn motion_and_waiting_statements() {
    let src = "move lin to p until force.z > 5 N speed 20 mm/s\nmove ptp to home\nswitch t.z to position\nwait until force.z > 9 N timeout 2 s else { print(\"no \\\"contact\\\"\\n\") }\nfor i in 0..n { with press { wait 1 ms } }\nrepeat 3 { return }";
    let p = parse_ok(src);
    let StmtKind::Move {
        kind,
        kind_span,
        target,
        speed,
        accel,
        until,
    } = &p.stmts[0].kind
    else {
        panic!()
    };
    assert_eq!(*kind, MoveKind::Lin);
    assert_eq!(text(src, *kind_span), "lin");
    assert_eq!(text(src, target.span), "p");
    assert_eq!(text(src, speed.as_ref().unwrap().span), "20 mm/s");
    assert!(accel.is_none());
    assert_eq!(sexpr(until.as_ref().unwrap()), "(> force.z 5[N^1])");
    assert_eq!(
        text(src, p.stmts[0].span),
        "move lin to p until force.z > 5 N speed 20 mm/s"
    );
    assert!(matches!(
        &p.stmts[1].kind,
        StmtKind::Move {
            kind: MoveKind::Ptp,
            ..
        }
    ));
    let StmtKind::Switch {
        task,
        axis,
        controller,
    } = &p.stmts[2].kind
    else {
        panic!()
    };
    assert_eq!(
        (
            task.name.as_str(),
            axis.name.as_str(),
            sexpr(controller).as_str()
        ),
        ("t", "z", "position")
    );
    let StmtKind::WaitUntil {
        cond,
        timeout,
        otherwise,
    } = &p.stmts[3].kind
    else {
        panic!()
    };
    assert_eq!(text(src, cond.span), "force.z > 9 N");
    assert_eq!(text(src, timeout.as_ref().unwrap().span), "2 s");
    let StmtKind::Expr { expr } = &otherwise.as_ref().unwrap().stmts[0].kind else {
        panic!()
    };
    assert_eq!(sexpr(expr), "print(\"no \\\"contact\\\"\\n\")");
    let StmtKind::For {
        var,
        start,
        end,
        body,
    } = &p.stmts[4].kind
    else {
        panic!()
    };
    assert_eq!(
        (
            var.name.as_str(),
            sexpr(start).as_str(),
            sexpr(end).as_str()
        ),
        ("i", "0", "n")
    );
    assert!(matches!(&body.stmts[0].kind, StmtKind::With { .. }));
    let StmtKind::Repeat { body, .. } = &p.stmts[5].kind else {
        panic!()
    };
    assert!(matches!(
        &body.stmts[0].kind,
        StmtKind::Return { value: None }
    ));
}

#[test]
fn semicolons_end_statements() {
    let p = parse_ok("let a = 1; let b = 2;; wait 1 s;");
    assert_eq!(p.stmts.len(), 3);
}

// ------------------------------------------------------------------ wrong programs

macro_rules! wrong {
    ($($name:ident: $src:expr;)*) => {
        $(
            #[test]
            fn $name() {
                insta::assert_snapshot!(stringify!($name), report($src));
            }
        )*
    };
}

wrong! {
    misspelt_wait: "with press {\n    wiat 1 s\n}\n";
    misspelt_move: "mvoe lin to home speed 20 mm/s\n";
    misspelt_lin: "move lni to home\n";
    task_without_brace: "task press in base\n    z: force(10 N)\n}\n";
    task_axis_not_a_name: "task press in base {\n    5: force(10 N)\n}\n";
    unknown_unit: "let d = 10 nm\n";
    unknown_unit_mn: "wait 5 mn\n";
    unclosed_brace: "with press {\n    wait 1 s\n    press.z.setpoint = 2 N\n";
    missing_value: "let x =\nwait 1 s\n";
    missing_comma: "print(\"f =\" force.z)\n";
    unclosed_paren: "robot = decoupled(omega: 50/s, zeta: 0.75\nwait 1 s\n";
    chained_comparison: "assert(0 N < force.z < 5 N, \"out of range\")\n";
    number_too_large: "let f = 1e999 N\n";
    keyword_as_name: "let in = 3\n";
    unclosed_string: "print(\"hello)\nwait 1 s\n";
    unclosed_comment: "wait 1 s /* pause\nwait 2 s\n";
    twice_speed: "move lin to home speed 1 mm/s speed 2 mm/s\n";
    positional_after_named: "z = force(stiffness: 2260 N/m, 10 N)\n";
    robot_not_a_call: "robot = 5\n";
    else_without_block: "if a { wait 1 s } else wait 2 s\n";
    for_without_range: "for i in 0 to 3 {\n}\n";
    switch_without_axis: "switch press to position\n";
    stray_closing_brace: "wait 1 s\n}\nwait 2 s\n";
    several_errors: "robot = decoupled(omega: 50/s)\nwiat 1 s\nlet x = 10 nm\nmove lin home\nlet = 3\n";
    bad_escape: "print(\"a\\qb\")\n";
    deep_nesting: &format!("x = {}1{}\n", "(".repeat(100), ")".repeat(100));
    unit_power_too_large: "x = 1 m^300\n";
    missing_operand: "x = 2 *\n";
    one_element_vector: "x = (1,)\n";
    assign_to_call: "f(x) = 3\n";
    move_without_to: "move ptp home\n";
    error_inside_task_then_more: "task t in base {\n    z force(1 N)\n    x: position\n}\nwiat 1 s\n";
    world_object_not_a_call: "world {\n    table = 5 mm\n}\n";
    let_without_equals: "let k 1000 N/m\n";
    with_without_brace: "with press\n    wait 1 s\n}\n";
    name_after_number: "repeat 3 times {\n    wait 1 s\n}\n";
    axis_in_a_statement: "z: force(10 N)\n";
    misspelt_until: "move lin to p speed 5 mm/s untl force.z > 1 N\n";
}

// ------------------------------------------------------------------ robustness

#[test]
fn deep_and_long_inputs_are_errors_not_crashes() {
    let deep = format!("x = {}1{}", "(".repeat(20_000), ")".repeat(20_000));
    assert!(parse(FileId(0), &deep).is_err());
    let braces = format!("{}{}", "if a {\n".repeat(5_000), "}\n".repeat(5_000));
    assert!(parse(FileId(0), &braces).is_err());
    let minus = format!("x = {}1", "-".repeat(100_000));
    assert!(parse(FileId(0), &minus).is_err());
    let power = format!("x = 2{}", "^2".repeat(100_000));
    assert!(parse(FileId(0), &power).is_err());
    let sum = format!("x = 1{}", " + 1".repeat(100_000));
    assert!(parse(FileId(0), &sum).is_err());
    let long_number = format!("x = {}", "9".repeat(400));
    assert!(parse(FileId(0), &long_number).is_err());
    // moderately deep is fine
    let ok = format!("x = {}1{}", "(".repeat(40), ")".repeat(40));
    assert!(parse(FileId(0), &ok).is_ok());
}

#[test]
#[ignore = "timing: run with --ignored --nocapture in release"]
fn ten_thousand_lines_parse_quickly() {
    let (_, body) = examples()
        .into_iter()
        .find(|(n, _)| n.ends_with("grinding.fprog"))
        .expect("grinding.fprog");
    let mut src = String::new();
    while src.lines().count() < 10_000 {
        src.push_str(&body);
        src.push('\n');
    }
    let lines = src.lines().count();
    let start = std::time::Instant::now();
    let runs = 10;
    for _ in 0..runs {
        parse(FileId(0), &src).expect("parses");
    }
    let per = start.elapsed() / runs;
    println!("{lines} lines, {} bytes: {per:?} per parse", src.len());
}

/// Every diagnostic of a failed parse lies inside the text, on char boundaries.
fn check_no_panic(src: &str) -> Result<(), TestCaseError> {
    if let Err(diags) = parse(FileId(0), src) {
        prop_assert!(!diags.is_empty());
        for d in &diags {
            prop_assert_eq!(d.kind, Kind::Parse);
            let (s, e) = (d.span.start as usize, d.span.end as usize);
            prop_assert!(
                s <= e && e <= src.len(),
                "span {s}..{e} outside {}",
                src.len()
            );
            prop_assert!(src.is_char_boundary(s) && src.is_char_boundary(e));
            for (r, _) in &d.related {
                let (s, e) = (r.start as usize, r.end as usize);
                prop_assert!(s <= e && e <= src.len());
                prop_assert!(src.is_char_boundary(s) && src.is_char_boundary(e));
            }
        }
        let mut sources = SourceMap::new();
        sources.add("fuzz.fprog", src);
        let _ = diag::render(&diags, &sources, Style::PLAIN);
    }
    Ok(())
}

/// Cases per property: `PROPTEST_CASES`, else 300.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|c| c.parse().ok())
        .unwrap_or(300)
}

const TOKENS: &[&str] = &[
    "{", "}", "(", ")", ",", ":", ";", "=", "==", "\n", "/", "*", "^", "-", "+", "..", ".", "\"",
    "/*", "*/", "//", "\\", "move", "lin", "ptp", "to", "wait", "until", "timeout", "else", "if",
    "task", "world", "robot", "in", "N", "mm", "/s", "nm", "1e999", "0.5", "é", "\r\n", "\t",
];

#[derive(Clone, Debug)]
enum Edit {
    Delete(usize),
    Insert(usize, usize),
    Swap(usize),
    DeleteToken(usize),
}

fn apply(src: &str, edit: &Edit) -> String {
    let chars: Vec<char> = src.chars().collect();
    if chars.is_empty() {
        return String::new();
    }
    let n = chars.len();
    let mut out = chars.clone();
    match *edit {
        Edit::Delete(i) => {
            out.remove(i % n);
        }
        Edit::Insert(i, t) => {
            let at = i % (n + 1);
            let token: Vec<char> = TOKENS[t % TOKENS.len()].chars().collect();
            out.splice(at..at, token);
        }
        Edit::Swap(i) => {
            let i = i % n;
            if i + 1 < n {
                out.swap(i, i + 1);
            }
        }
        Edit::DeleteToken(i) => {
            let mut s = i % n;
            let word = |c: char| c.is_alphanumeric() || c == '_';
            while s > 0 && word(out[s - 1]) {
                s -= 1;
            }
            let mut e = s + 1;
            while e < n && word(out[e]) {
                e += 1;
            }
            out.drain(s..e.min(n));
        }
    }
    out.into_iter().collect()
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        any::<usize>().prop_map(Edit::Delete),
        (any::<usize>(), any::<usize>()).prop_map(|(i, t)| Edit::Insert(i, t)),
        any::<usize>().prop_map(Edit::Swap),
        any::<usize>().prop_map(Edit::DeleteToken),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn random_text_never_panics(src in "[ -~\\n\\té]{0,200}") {
        check_no_panic(&src)?;
    }

    #[test]
    fn random_tokens_never_panic(tokens in prop::collection::vec(0..TOKENS.len(), 0..60)) {
        let src: String = tokens.iter().map(|&t| TOKENS[t]).collect::<Vec<_>>().join(" ");
        check_no_panic(&src)?;
    }

    #[test]
    fn mutated_examples_never_panic(
        which in any::<usize>(),
        edits in prop::collection::vec(edit(), 1..5),
    ) {
        let files = examples();
        let mut src = files[which % files.len()].1.clone();
        for e in &edits {
            src = apply(&src, e);
        }
        check_no_panic(&src)?;
    }
}

/// `zero` is a statement only where a sensor name follows; `zero` as a
/// variable still works.
#[test]
fn zero_statement_and_zero_as_a_name() {
    let src =
        "zero ft\nzero ft over 200 ms forced\nzero ft forced\nlet zero = 0 N\nzero = zero + 1 N\n";
    let p = parse_ok(src);
    let StmtKind::Zero {
        sensor,
        window,
        forced,
    } = &p.stmts[0].kind
    else {
        panic!("{:?}", p.stmts[0].kind)
    };
    assert_eq!(
        (sensor.name.as_str(), window.is_none(), *forced),
        ("ft", true, false)
    );
    let StmtKind::Zero {
        sensor,
        window,
        forced,
    } = &p.stmts[1].kind
    else {
        panic!()
    };
    assert_eq!(text(src, sensor.span), "ft");
    assert_eq!(text(src, window.as_ref().unwrap().span), "200 ms");
    assert!(*forced);
    assert_eq!(text(src, p.stmts[1].span), "zero ft over 200 ms forced");
    assert!(matches!(
        &p.stmts[2].kind,
        StmtKind::Zero {
            window: None,
            forced: true,
            ..
        }
    ));
    assert!(matches!(&p.stmts[3].kind, StmtKind::Let { .. }));
    assert!(matches!(&p.stmts[4].kind, StmtKind::Assign { .. }));
}

#[test]
fn zero_with_a_misspelt_clause() {
    insta::assert_snapshot!(report("zero ft over 200 ms force\n"));
}

/// An invisible character where a value belongs is named by its code
/// point, not shown as an empty pair of backquotes.
#[test]
fn an_invisible_character_is_named_by_its_code_point() {
    for (c, name) in [
        ('\0', "the character U+0000"),
        ('\u{200b}', "the character U+200B"),
        ('\u{7}', "the character U+0007"),
    ] {
        let r = report(&format!("let a = {c}1\n"));
        assert!(r.contains(&format!("found {name}")), "{r}");
    }
}
