//! Tasks and sensors as values, and the life cycle of a task (issue 11,
//! sections 1 and 4): a task passed to a function, held by `let` or returned
//! is the task itself, whatever the names; each `with` starts from the
//! declaration; only the active task can be changed; a move inside a force
//! task leaves the force axes to their controllers; an error leaves no task
//! active.

use crate::common::run_ok;
use fprog::check::{check_source, Options};

const D: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n";

/// The program's text after the robot line.
fn program(body: &str) -> String {
    format!("{D}{body}")
}

/// The last line printed, as newtons.
fn printed_newtons(printed: &str) -> f64 {
    let line = printed.lines().last().expect("a printed line");
    line.trim()
        .strip_suffix(" N")
        .unwrap_or_else(|| panic!("not a force: {line}"))
        .parse()
        .unwrap_or_else(|_| panic!("not a number: {line}"))
}

use crate::common::rejected_messages as check_errors;

const TWO_TASKS: &str = "world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }
task a in base { z: force(1 N, stiffness: 2000 N/m) }
task t in base { z: force(5 N, stiffness: 2000 N/m) }
";

/// The program: the parameter `t` holds task `a`; task `t` must not run.
#[test]
fn a_task_parameter_is_the_callers_task_not_the_task_of_its_name() {
    let text = program(&format!(
        "{TWO_TASKS}fn hold(t) {{ with t {{ wait 300 ms }} }}\nhold(a)\nprint(force.z)\n"
    ));
    let (_, printed) = run_ok(&text);
    let f = printed_newtons(&printed);
    assert!((f - 1.0).abs() < 0.01, "force {f} N: task `t` ran, not `a`");
}

#[test]
fn a_task_parameter_of_any_name_runs() {
    let text = program(&format!(
        "{TWO_TASKS}fn hold(x) {{ with x {{ wait 300 ms }} }}\nhold(t)\nprint(force.z)\n"
    ));
    let (_, printed) = run_ok(&text);
    let f = printed_newtons(&printed);
    assert!((f - 5.0).abs() < 0.02, "force {f} N");
}

#[test]
fn a_task_held_by_let_and_returned_by_a_function_runs() {
    let text = program(&format!(
        "{TWO_TASKS}fn pick(first) {{
 if first {{ return a }}
 return t
}}
let b = pick(true)
with b {{ wait 300 ms }}
print(force.z)
let c = pick(false)
with c {{ wait 300 ms }}
print(force.z)
"
    ));
    let (_, printed) = run_ok(&text);
    let lines: Vec<&str> = printed.lines().collect();
    assert_eq!(lines.len(), 2, "{printed}");
    let (fa, ft) = (printed_newtons(lines[0]), printed_newtons(lines[1]));
    assert!((fa - 1.0).abs() < 0.01, "b = a: {fa} N");
    assert!((ft - 5.0).abs() < 0.02, "c = t: {ft} N");
}

/// A parameter changes the task it holds: the set point goes to `a`.
#[test]
fn a_change_through_a_parameter_changes_the_callers_task() {
    let text = program(&format!(
        "{TWO_TASKS}fn press_with(x, f) {{ with x {{ x.z.setpoint = f\n wait 400 ms }} }}
press_with(a, 3 N)
print(force.z)
"
    ));
    let (_, printed) = run_ok(&text);
    let f = printed_newtons(&printed);
    assert!((f - 3.0).abs() < 0.02, "force {f} N");
}

/// `std.force`'s `press` and `follow` whatever the caller's task is called.
#[test]
fn std_force_press_and_follow_take_any_task() {
    let text = program(
        "use std.force
world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }
task p in base { z: force(1 N, stiffness: 2000 N/m) }
task t in base { z: force(9 N, stiffness: 2000 N/m) }
press(p, 2 N, 400 ms)
print(force.z)
follow(p, 3 N, trans(10 mm, 0 mm, 0 mm), 20 mm/s)
print(force.z)
wait 300 ms
print(pos.x)
",
    );
    let (_, printed) = run_ok(&text);
    let lines: Vec<&str> = printed.lines().collect();
    assert!((printed_newtons(lines[0]) - 2.0).abs() < 0.02, "{printed}");
    assert!((printed_newtons(lines[1]) - 3.0).abs() < 0.05, "{printed}");
    let x: f64 = lines[2].trim_end_matches(" mm").parse().expect("mm");
    assert!((x - 10.0).abs() < 0.1, "follow ended at x = {x} mm");
}

/// A sensor is a value too: passed to a function that tares it and changes
/// its declared tool load.
#[test]
fn a_sensor_passed_to_a_function_is_the_callers() {
    let text = program(
        "sensor ft = force_torque(period: 2 ms, delay: 0 ms, bandwidth: 500/s)
fn tare(s) {
    zero s over 20 ms
    s.contact_threshold = 3 N
}
tare(ft)
let g = ft
tare(g)
print(\"done\")
",
    );
    let (_, printed) = run_ok(&text);
    assert_eq!(printed.trim(), "done");
}

/// Functions see their own variables and the globals, never their caller's
/// (lexical scope).
#[test]
fn a_function_does_not_see_its_callers_variables() {
    let text = program(
        "let y = 1
fn show() { print(y) }
fn caller() {
    let y = 2
    show()
}
caller()
if true {
    let y = 3
    show()
}
",
    );
    let (_, printed) = run_ok(&text);
    assert_eq!(printed, "1\n1\n");
}

/// A user's name that a module also declares: reported at the user's line,
/// with the module's declaration as related information.
#[test]
fn a_clash_with_a_module_name_is_reported_at_the_users_line() {
    let text = program(
        "use std.force
world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }
task press in base { z: force(1 N, stiffness: 2000 N/m) }
",
    );
    let rejected = check_source("test.fprog", &text, &Options::default()).expect_err("a clash");
    let errors: Vec<_> = rejected.diags.iter().filter(|d| d.is_error()).collect();
    assert_eq!(errors.len(), 1, "{errors:?}");
    let d = errors[0];
    assert_eq!(
        rejected.sources.file(d.span.file).name,
        "test.fprog",
        "reported in the module: {d:?}"
    );
    assert_eq!(rejected.sources.line_col(d.span).0, 4);
    assert!(d.message.contains("press"), "{}", d.message);
    let (related, _) = d.related.first().expect("the module's declaration");
    assert!(
        rejected
            .sources
            .file(related.file)
            .name
            .ends_with("force.fprog"),
        "{d:?}"
    );
}

/// Reading `T.AXIS.PARAM` gives the active task's value, or the declaration's.
#[test]
fn a_task_parameter_can_be_read() {
    let text = program(&format!(
        "{TWO_TASKS}print(a.z.setpoint)
with a {{
    a.z.setpoint = 2 N
    print(a.z.setpoint)
    print(t.z.stiffness)
}}
print(a.z.setpoint)
"
    ));
    let (_, printed) = run_ok(&text);
    assert_eq!(printed, "1 N\n2 N\n2000 N/m\n1 N\n");
}

// ---- the life cycle of a task --------------------------------------------

/// A set point changed inside one `with` does not carry into the next.
#[test]
fn each_with_starts_from_the_declaration() {
    let text = program(&format!(
        "{TWO_TASKS}with a {{
    a.z.setpoint = 4 N
    wait 400 ms
}}
print(force.z)
with a {{ wait 600 ms }}
print(force.z)
"
    ));
    let (_, printed) = run_ok(&text);
    let lines: Vec<&str> = printed.lines().collect();
    let (first, second) = (printed_newtons(lines[0]), printed_newtons(lines[1]));
    assert!((first - 4.0).abs() < 0.05, "{printed}");
    assert!((second - 1.0).abs() < 0.02, "the 4 N persisted: {printed}");
}

/// A switch inside one `with` does not carry into the next, and the checker
/// agrees: after the `with`, the axis is under force control again.
#[test]
fn a_switch_lasts_until_the_end_of_its_with() {
    let text = program(&format!(
        "{TWO_TASKS}with a {{
    switch a.z to position
    wait 100 ms
}}
with a {{
    a.z.setpoint = 2 N
    wait 500 ms
}}
print(force.z)
"
    ));
    let (_, printed) = run_ok(&text);
    let f = printed_newtons(&printed);
    assert!((f - 2.0).abs() < 0.03, "{printed}");
}

#[test]
fn a_change_of_an_inactive_task_is_refused_at_check_time() {
    let cases = [
        (
            "a.z.setpoint = 2 N\nwith a { wait 10 ms }\n",
            "outside its `with`",
        ),
        ("switch a.z to position\n", "outside its `with`"),
        (
            "with t { a.z.setpoint = 2 N }\n",
            "while task `t` is active",
        ),
        (
            "with t { switch a.z to position }\n",
            "while task `t` is active",
        ),
        (
            "fn set(x) { x.z.setpoint = 2 N }\nwith t { set(a) }\n",
            "while task `t` is active",
        ),
        (
            "fn set(x) { x.z.setpoint = 2 N }\nset(a)\n",
            "outside its `with`",
        ),
    ];
    for (body, want) in cases {
        let text = program(&format!("{TWO_TASKS}{body}"));
        let errors = check_errors(&text);
        assert!(
            errors.iter().any(|e| e.contains(want)),
            "{body}: {errors:?}"
        );
    }
    // the active task itself can be changed, also through a parameter
    let ok = program(&format!(
        "{TWO_TASKS}fn set(x) {{ x.z.setpoint = 2 N }}\nwith a {{ set(a)\n a.z.setpoint = 3 N }}\n"
    ));
    assert_eq!(check_errors(&ok), Vec::<String>::new());
}

/// `move lin` inside a force task: the force axis keeps its controller,
/// no correction winds up, and the position axes reach the target.
#[test]
fn a_move_inside_a_force_task_leaves_the_force_axis_to_its_controller() {
    let text = program(&format!(
        "{TWO_TASKS}with a {{
    wait 300 ms
    move lin to trans(20 mm, 0 mm, 15 mm) speed 20 mm/s
    wait 200 ms
    print(force.z)
}}
print(pos.x)
print(pos.z)
"
    ));
    let (trace, printed) = run_ok(&text);
    let lines: Vec<&str> = printed.lines().collect();
    let f = printed_newtons(lines[0]);
    assert!((f - 1.0).abs() < 0.02, "force {f} N");
    let x: f64 = lines[1].trim_end_matches(" mm").parse().expect("mm");
    let z: f64 = lines[2].trim_end_matches(" mm").parse().expect("mm");
    assert!((x - 20.0).abs() < 0.05, "x = {x} mm");
    // the force holds z at 1 N / 2000 N/m = 0.5 mm into the spring
    assert!((z - 0.5).abs() < 0.05, "z = {z} mm");
    let worst = trace
        .axes
        .iter()
        .map(|r| r.p_cor[2].abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.001, "the z correction wound up to {worst} m");
}

#[test]
fn a_ptp_move_inside_a_force_task_is_refused() {
    let text = program(&format!(
        "{TWO_TASKS}with a {{ move ptp to trans(0 mm, 0 mm, 15 mm) }}\n"
    ));
    let errors = check_errors(&text);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("`move ptp` while task `a` holds axis z")),
        "{errors:?}"
    );
    // through a parameter: the checker resolves the task of each call
    let text = program(&format!(
        "{TWO_TASKS}fn go(x) {{ with x {{ move ptp to trans(0 mm, 0 mm, 15 mm) }} }}\ngo(a)\n"
    ));
    let errors = check_errors(&text);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("`move ptp` while task `a`")),
        "{errors:?}"
    );
    // `move lin` is accepted, and so is `move ptp` in a task of position axes
    let text = program(&format!(
        "{TWO_TASKS}task p in base {{ x: velocity(1 mm/s) }}\nwith a {{ move lin to trans(0 mm, 0 mm, 15 mm) }}\nwith p {{ move ptp to trans(1 mm, 0 mm, 0 mm) }}\n"
    ));
    assert_eq!(check_errors(&text), Vec::<String>::new());
}

/// A `return` out of a `with` leaves the task as the block's end does.
#[test]
fn a_return_out_of_a_with_leaves_the_task() {
    let text = program(&format!(
        "{TWO_TASKS}fn f(x) {{ with x {{ wait 300 ms\n return 1 }} }}
f(t)
with a {{ wait 500 ms }}
print(force.z)
"
    ));
    let (_, printed) = run_ok(&text);
    let f = printed_newtons(&printed);
    assert!((f - 1.0).abs() < 0.02, "{printed}");
}

/// A world parameter read in an expression is refused at check time (it
/// reached the interpreter as an internal error before).
#[test]
fn a_world_parameter_read_is_refused_at_check_time() {
    let text = program(
        "world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }\nprint(world.spring.at)\n",
    );
    let errors = check_errors(&text);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("can be assigned, not read")),
        "{errors:?}"
    );
}

/// A set point is assigned and read by its own name (`f`, `v`, `d`,
/// `bias`) as by `setpoint`, and an impedance's `k_r` as `k_rel` times
/// the stiffness: the checker accepted these, and the interpreter refused
/// them with "no parameter" before it ran the checker's places.
#[test]
fn a_set_point_and_k_r_are_assigned_and_read_by_their_own_names() {
    let text = program(
        "world { spring(axis: z, at: 0 mm, stiffness: 1000 N/m) }
task press in base { z: force(2 N, stiffness: 1000 N/m) }
task soft in base { z: impedance(k_rel: 1, stiffness: 1000 N/m) }
with press {
    press.z.f = 3 N
    print(press.z.setpoint)
    press.z.setpoint = 4 N
    print(press.z.f)
}
with soft {
    soft.z.k_r = 500 N/m
    print(soft.z.k_rel)
    soft.z.bias = 1 N
    print(soft.z.setpoint)
    print(soft.z.k_r)
}
",
    );
    let (_, printed) = run_ok(&text);
    let lines: Vec<&str> = printed.lines().map(str::trim).collect();
    assert_eq!(lines, ["3 N", "4 N", "0.5", "1 N", "500 N/m"], "{printed}");
}

/// A plane's normal can be changed while running, as the checker allows:
/// made a unit vector like the declared one; a zero normal is refused.
#[test]
fn a_planes_normal_is_assigned_and_a_zero_one_refused() {
    let plane = "world { table = plane(point: (0 mm, 0 mm, -1 mm), normal: (0, 0, 1), stiffness: 1000 N/m) }\n";
    let ok = program(&format!(
        "{plane}world.table.normal = (0, 0, 2)\nwait 10 ms\n"
    ));
    run_ok(&ok);
    // a zero normal known only when the program runs (a constant one is
    // the checker's: tests/suite/check.rs)
    let zero = program(&format!(
        "{plane}let n = 0\nif time > 1 s {{\n    n = 1\n}}\nworld.table.normal = (0, 0, n)\n"
    ));
    let (_, message, line) = crate::common::run_failing(&zero);
    assert!(message.contains("normal must not be zero"), "{message}");
    assert_eq!(line, 7);
}

/// A module's declarations run before the program's, though a `use` after
/// the program's own is checked after them: each name still reaches its
/// own declaration.
#[test]
fn a_function_declared_before_a_use_is_its_own() {
    let text = program("fn mine(x) { return x * 2 }\nuse std.force\nprint(mine(21))\n");
    let (_, printed) = run_ok(&text);
    assert_eq!(printed.trim(), "42", "{printed}");
}

/// A computed declaration argument is held to its parameter's range in
/// the table, the rule the checker holds a constant to, in the same words;
/// the run stops before anything moves.
#[test]
fn a_computed_declaration_argument_is_held_to_the_tables_range() {
    let cases = [
        ("robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms, max_wait: k * 0 s)\n", "`max_wait` must be greater than 0 and at most 1 h (3600 s), not 0 ms"),
        ("robot = manutec_r2(cycle: 2 ms, load: k * 20 kg)\n", "`load` must be from 0 to 15 kg (the rated load), not 20 kg"),
        (
            "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nworld { spring(axis: z, at: 0 mm, stiffness: k * -1 N/m) }\nmove lin to trans(0 mm, 0 mm, 1 mm)\n",
            "`stiffness` must be greater than 0, not -1 N/m",
        ),
        (
            "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nsensor d = distance(period: 2 ms, range: k * -1 mm)\nmove lin to trans(0 mm, 0 mm, 1 mm)\n",
            "`range` must be greater than 0, not -1 mm",
        ),
    ];
    for (declarations, message) in cases {
        let text = format!("let k = 1 + time / 1 s\n{declarations}");
        let (trace, found, _) = crate::common::run_failing(&text);
        assert!(found.contains(message), "{found}\n{text}");
        assert!(trace.axes.is_empty(), "nothing moved: {text}");
    }
}

const VELOCITY_TASKS: &str = "world { spring(axis: z, at: 0 mm, stiffness: 2000 N/m) }
task a in base { z: velocity(1 mm/s) }
task b in base { z: velocity(2 mm/s) }
fn press(t) { switch t.z to force(2 N, stiffness: 2000 N/m) }
fn press_unless(t) {
 if time > 1 s { return }
 switch t.z to force(2 N, stiffness: 2000 N/m)
}
fn press_then_leave(t) {
 switch t.z to force(2 N, stiffness: 2000 N/m)
 if time > 1 s { return }
 wait 2 ms
}
";

/// A `switch` that may or may not have run (in one branch of an `if`, in
/// a loop's body read again on its next pass, through a variable holding
/// one of two tasks, before a `break`, in the `else` of a `wait until`,
/// after a `return` a function may take) leaves its axis under either
/// controller: a set point read there has no single unit and is refused.
/// Before, the checker took the switch as run, and the program failed at
/// run time with an internal error (`+` of m/s and N) when it had not.
#[test]
fn a_switch_that_may_not_have_run_leaves_either_controller() {
    let no_single_unit = |body: &str| {
        let errors = check_errors(&program(&format!("{VELOCITY_TASKS}{body}")));
        assert!(
            errors
                .iter()
                .any(|e| e.contains("`a.z.setpoint` has no single unit here")
                    && (e.contains("velocity or force control")
                        || e.contains("force or velocity control"))),
            "{body}: {errors:?}"
        );
    };
    for read in ["a.z.setpoint + 1 N", "a.z.setpoint + 1 mm/s"] {
        no_single_unit(&format!(
            "with a {{\n if time > 1 s {{ press(a) }}\n wait 10 ms\n print({read})\n}}\n"
        ));
        no_single_unit(&format!(
            "with a {{\n repeat 2 {{\n print({read})\n press(a)\n wait 10 ms\n }}\n}}\n"
        ));
        no_single_unit(&format!(
            "with a {{\n while time < 1 s {{\n press(a)\n if time > 0.5 s {{ break }}\n switch a.z to velocity(3 mm/s)\n wait 10 ms\n }}\n print({read})\n}}\n"
        ));
        no_single_unit(&format!(
            "with a {{\n wait until time > 0 s timeout 10 ms else {{ press(a) }}\n print({read})\n}}\n"
        ));
        no_single_unit(&format!(
            "with a {{\n wait 10 ms\n press_unless(a)\n print({read})\n}}\n"
        ));
    }
    // one of two tasks: the other may still be under velocity control
    no_single_unit(
        "let r = a\nif time < 1 s { r = b }\nwith r {\n switch r.z to force(2 N, stiffness: 2000 N/m)\n wait 10 ms\n print(a.z.setpoint + 1 N)\n}\n",
    );
    // switched on every path, or read where it surely ran: one unit, and
    // the value the run reads
    for (body, expected) in [
        (
            "with a {\n if time > 1 s { press(a) } else { switch a.z to force(1 N, stiffness: 2000 N/m) }\n wait 10 ms\n print(a.z.setpoint + 1 N)\n}\n",
            vec!["2 N"],
        ),
        (
            "with a {\n repeat 2 {\n press(a)\n wait 10 ms\n print(a.z.setpoint + 1 N)\n }\n}\n",
            vec!["3 N", "3 N"],
        ),
        // switched before the `return` a function may take
        (
            "with a {\n press_then_leave(a)\n wait 10 ms\n print(a.z.setpoint + 1 N)\n}\n",
            vec!["3 N"],
        ),
        // the same call in two `with`s: each call switches (the second
        // was once taken from the first's memo without its switch)
        (
            "with a {\n press(a)\n wait 10 ms\n}\nwith a {\n press(a)\n wait 10 ms\n print(a.z.setpoint + 1 N)\n}\nwith a { print(a.z.setpoint + 1 mm/s) }\n",
            vec!["3 N", "2 mm/s"],
        ),
    ] {
        let (_, printed) = run_ok(&program(&format!("{VELOCITY_TASKS}{body}")));
        let lines: Vec<&str> = printed.lines().map(str::trim).collect();
        assert_eq!(lines, expected, "{body}");
    }
}

/// A set point read through a variable that may hold either of two tasks,
/// one of whose axis a switch may have changed, labels each task's axis
/// once, with every controller it may be under. Before, the axis switched
/// got two labels on its one declaration, "`b.z` under force control" on
/// `z: velocity(2 mm/s)` among them.
#[test]
fn a_read_through_a_variable_labels_each_tasks_axis_once() {
    let text = program(&format!(
        "{VELOCITY_TASKS}task f in base {{ z: force(3 N, stiffness: 2000 N/m) }}\nlet r = f\nif time < 1 s {{ r = b }}\nwith r {{\n switch r.z to force(2 N, stiffness: 2000 N/m)\n wait 10 ms\n print(r.z.setpoint + 1 N)\n}}\n"
    ));
    let Err(rejected) = check_source("test.fprog", &text, &Options::default()) else {
        panic!("accepted:\n{text}");
    };
    let d = rejected
        .diags
        .iter()
        .find(|d| d.message.starts_with("`r.z.setpoint` has no single unit"))
        .unwrap_or_else(|| panic!("{:?}", rejected.diags));
    let labels: Vec<&str> = d.related.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(
        labels,
        [
            "`b.z` under velocity or force control here",
            "`f.z` under force control"
        ],
        "{}",
        d.message
    );
}
