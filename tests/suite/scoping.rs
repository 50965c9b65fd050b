//! Variables resolved to slots (issue 12): the checker resolves every
//! variable's declaration and use to where its value lives, a global or a
//! local of the running frame, and the interpreter finds none by name.
//! Each program here reads a name that some other variable of the same
//! name would answer wrongly: shadowing in nested blocks, a function
//! reading a global while its caller has a local of that name, a loop
//! body's `let` declared again at each pass, blocks of different sizes
//! before a later `let`, recursion, and a REPL whose globals persist
//! across inputs.

use crate::common::{buffered_engine, run_failing, run_ok};

/// The lines a program printed.
fn printed(program: &str) -> Vec<String> {
    let (_, out) = run_ok(program);
    out.lines().map(str::to_string).collect()
}

#[test]
fn nested_blocks_shadow_and_end_with_their_block() {
    let out = printed(
        "let x = 1
if x == 1 {
    let x = 2
    if true {
        let x = 3
        print(\"inner\", x)
        x = 4
        print(\"inner assigned\", x)
    }
    print(\"middle\", x)
    x = 20
}
print(\"outer\", x)
",
    );
    assert_eq!(out, ["inner 3", "inner assigned 4", "middle 2", "outer 1"]);
}

#[test]
fn a_function_reads_the_global_never_its_callers_local() {
    let out = printed(
        "let g = 10
let count = 0
fn reads() { return g }
fn bump() { count = count + 1 }
fn shadows() {
    let g = 5
    return g + reads()
}
if true {
    let g = 99
    let count = 1000
    bump()
    print(g, reads(), shadows(), count)
}
bump()
print(g, count)
",
    );
    // the caller's `g` is 99 and `count` 1000; the functions see the globals
    assert_eq!(out, ["99 10 15 1000", "10 2"]);
}

#[test]
fn a_loop_bodys_let_is_declared_again_at_each_pass() {
    let out = printed(
        "let total = 0
repeat 3 {
    let k = 0
    k = k + 1
    total = total + k
    print(\"k\", k)
}
for i in 0..3 {
    let i = i * 10
    print(\"for\", i)
}
let n = 0
while n < 4 {
    if n % 2 == 0 {
        let a = 1
        let b = 2
        print(\"even\", a + b)
    } else {
        let c = 7
        print(\"odd\", c)
    }
    let after = n * 100
    print(\"after\", after)
    n = n + 1
}
print(\"total\", total)
",
    );
    assert_eq!(
        out,
        [
            "k 1",
            "k 1",
            "k 1",
            "for 0",
            "for 10",
            "for 20",
            "even 3",
            "after 0",
            "odd 7",
            "after 100",
            "even 3",
            "after 200",
            "odd 7",
            "after 300",
            "total 3"
        ]
    );
}

#[test]
fn each_call_has_its_own_frame() {
    let out = printed(
        "fn fib(n) {
    if n < 2 { return n }
    let a = fib(n - 1)
    let b = fib(n - 2)
    return a + b
}
fn add(a, b) {
    let s = a + b
    return s
}
if true {
    let a = 1000
    let s = 2000
    print(fib(10), add(fib(3), add(1, 2)), a, s)
}
",
    );
    // arguments that are calls are evaluated in the caller's frame
    assert_eq!(out, ["55 5 1000 2000"]);
}

#[test]
fn calls_nest_to_200_scopes_counting_blocks() {
    const DEEP: &str = "fn deep(n) {
    if n == 0 { return 0 }
    return deep(n - 1) + 1
}
";
    // 200 nested calls from the top level run; from inside a block, the
    // block counts and 200 do not
    let out = printed(&format!(
        "{DEEP}print(deep(199))\nif true {{ print(deep(198)) }}\n"
    ));
    assert_eq!(out, ["199", "198"]);
    let (_, message, line) = run_failing(&format!("{DEEP}if true {{ print(deep(199)) }}\n"));
    assert!(message.contains("functions nest too deeply"), "{message}");
    assert_eq!(line, 3);
}

use crate::common::rejected_codes;

#[test]
fn names_out_of_scope_are_refused_before_anything_runs() {
    for (program, code) in [
        // a block's local after the block
        ("if true { let b = 1 }\nprint(b)\n", "fprog::name"),
        // a loop body's local after the loop
        ("repeat 2 { let k = 1 }\nk = 2\n", "fprog::assign"),
        // the caller's local inside a function
        (
            "fn f() { return hidden }\nif true {\n    let hidden = 1\n    print(f())\n}\n",
            "fprog::name",
        ),
        // a global declared after the function
        (
            "fn f() { return later }\nlet later = 1\nprint(f())\n",
            "fprog::name",
        ),
        // one scope, one name
        (
            "if true {\n    let a = 1\n    let a = 2\n}\n",
            "fprog::redeclared",
        ),
    ] {
        let codes = rejected_codes(program);
        assert!(
            codes.iter().any(|c| c == code),
            "expected {code}, got {codes:?} for\n{program}"
        );
    }
}

#[test]
fn a_repl_keeps_its_globals_across_inputs() {
    let (mut e, out, err) = buffered_engine();
    let mut say = |input: &str| {
        e.input(input);
        let o = String::from_utf8_lossy(&std::mem::take(&mut *out.borrow_mut())).into_owned();
        let x = String::from_utf8_lossy(&std::mem::take(&mut *err.borrow_mut())).into_owned();
        (o.trim().to_string(), x)
    };
    say("let a = 1");
    let (_, diag) = say("let a = 2");
    assert!(diag.contains("`a` is declared twice"), "{diag}");
    assert_eq!(say("a").0, "1");
    // a rejected input declares nothing: the next global takes its place
    let (_, diag) = say("let z = 1 + true");
    assert!(diag.contains("needs quantities"), "{diag}");
    say("let b = 5");
    say("fn f(x) {\n    let a = x * 2\n    return a + b\n}");
    assert_eq!(say("f(10)").0, "25");
    assert_eq!(say("a").0, "1");
    say("b = 7");
    assert_eq!(say("f(1)").0, "9");
    // an input stopped by an error before a declaration: that variable
    // never got a value, the ones before and after it have theirs
    say("fn fail(v) {\n    assert(v > 100)\n    return v\n}");
    say("let c = 1");
    let (_, diag) = say("let e = fail(c)");
    assert!(diag.contains("assertion failed"), "{diag}");
    say("let d = 2");
    let (_, diag) = say("e");
    assert!(
        diag.contains("`e` is not declared: its declaration did not run"),
        "{diag}"
    );
    assert!(!diag.contains("internal"), "{diag}");
    let (_, diag) = say("e = 3");
    assert!(diag.contains("did not run"), "{diag}");
    assert_eq!(say("c + d + b").0, "10");
    // several declarations in one input, one of them in a block
    say("let p = 100\nif true {\n    let p = 1\n    b = p\n}\nlet q = p + b");
    assert_eq!(say("q").0, "101");
}

#[test]
fn a_variable_holding_a_task_names_its_parameters() {
    // found by `run_props`: a variable holding some task as the root of
    // `T.AXIS.PARAM`, assigned and read, resolved to where it lives
    let out = printed(
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)
world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }
task a in base { z: force(1 N, stiffness: 2000 N/m) }
task t in base { z: force(2 N, stiffness: 2000 N/m) }
fn pick(k) {
    if k { return a }
    return t
}
fn retune(x) {
    x.z.c = 30/s
    return x.z.c
}
let b = pick(false)
with b {
    b.z.c = 40/s
    print(b.z.c, b.z.setpoint)
    print(retune(b))
}
",
    );
    assert_eq!(out, ["40/s 2 N", "30/s"]);
}

/// A recursive call's value is checked as what the function returns: the
/// body is checked again with it. `1 m + mix(n - 1)`, mix returning a
/// force, passed the checker (the recursive call was taken as unknown) and
/// failed at run time with an internal error after `print("before")` ran.
/// Recursions of one dimension still run.
#[test]
fn a_recursive_call_is_checked_as_what_the_function_returns() {
    let mix = "fn mix(n) {\n if n <= 0 { return 0 N }\n return 1 m + mix(n - 1)\n}\nprint(\"before\")\nprint(mix(3))\n";
    let codes = crate::common::rejected_codes(mix);
    assert_eq!(codes, ["fprog::unit"], "{mix}");
    let ok = "fn fact(n) {\n if n <= 1 { return 1 N }\n return n * fact(n - 1)\n}\nfn sum(n) {\n if n <= 0 { return 0 N }\n return 1 N + sum(n - 1)\n}\nprint(fact(5), sum(4))\n";
    assert_eq!(printed(ok), ["120 N 4 N"]);
}
