//! Checker tests: every example program passes except `bad_units.fprog`;
//! wrong programs are snapshot-tested with their rendered diagnostics
//! (program and report in one `.snap`, regenerate with
//! `INSTA_UPDATE=always cargo test --test suite check::` after review); a few key
//! messages and spans are asserted directly.

use std::path::{Path, PathBuf};

use fprog::check::{check_path, check_source, Options, Rejected, Session, Ty};
use fprog::diag::{render, Severity, Style};
use fprog::units::Dim;

const EXAMPLES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/programs/examples");

fn options() -> Options {
    Options {
        stdlib: Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib").into(),
    }
}

fn reject(program: &str) -> Rejected {
    match check_source("test.fprog", program, &options()) {
        Ok(_) => panic!("the program was accepted:\n{program}"),
        Err(r) => r,
    }
}

/// The program and its rendered diagnostics, as stored in a snapshot.
fn report(program: &str, rejected: &Rejected) -> String {
    let rendered = render(&rejected.diags, &rejected.sources, Style::PLAIN);
    format!("{program}\n---- diagnostics ----\n{rendered}")
}

macro_rules! snap {
    ($name:ident, $program:expr) => {
        #[test]
        fn $name() {
            let program: &str = $program;
            let rejected = reject(program);
            insta::assert_snapshot!(stringify!($name), report(program, &rejected));
        }
    };
}

const ROBOT: &str = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n";

fn with_robot(rest: &str) -> String {
    format!("{ROBOT}{rest}")
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

// ---------------------------------------------------------------- examples

fn example_paths() -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(EXAMPLES)
        .expect("the examples directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "fprog"))
        .collect();
    paths.sort();
    paths
}

#[test]
fn every_example_but_bad_units_passes() {
    let mut paths = example_paths();
    assert!(paths.len() >= 10, "examples found: {paths:?}");
    paths.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bad_units.fprog"));
    for path in paths {
        let result = check_path(&path, &options());
        let bad = path.file_name().is_some_and(|n| n == "bad_units.fprog");
        match (bad, result) {
            (false, Ok(checked)) => {
                assert!(!checked.stmts.is_empty(), "{}", path.display());
            }
            (false, Err(r)) => panic!(
                "{} was rejected:\n{}",
                path.display(),
                render(&r.diags, &r.sources, Style::PLAIN)
            ),
            (true, Ok(_)) => panic!("bad_units.fprog was accepted"),
            (true, Err(r)) => {
                let errors: Vec<_> = r.diags.iter().filter(|d| d.is_error()).collect();
                assert_eq!(errors.len(), 1, "{errors:?}");
                assert_eq!(r.sources.snippet(errors[0].span), "10 mm");
                assert!(
                    errors[0]
                        .message
                        .contains("expects a force (N), found a length (m)"),
                    "{}",
                    errors[0].message
                );
            }
        }
    }
}

#[test]
fn grinding_runs_the_module_statements_first() {
    let checked = check_path(&Path::new(EXAMPLES).join("grinding.fprog"), &options())
        .expect("grinding passes");
    assert_eq!(checked.sources.len(), 2);
    let first = &checked.stmts[0];
    assert_eq!(
        first.span.file,
        fprog::syntax::span::FileId(1),
        "module first"
    );
    assert!(checked.sources.snippet(first.span).contains("home"));
}

#[test]
fn the_standard_library_passes() {
    let program = "use std.manutec_r2\nuse std.force\nrobot = manutec_r2(cycle: 2 ms)\n\
        task t in tool { z: force(10 N, stiffness: 12000 N/m) }\n\
        move ptp to home\n\
        approach(base * trans(600 mm, 0 mm, 400 mm), 20 mm/s, 2 N)\n\
        press(t, 20 N, 1 s)\n\
        follow(t, 10 N, base * trans(600 mm, 100 mm, 400 mm), 50 mm/s)\n\
        wait_contact(1 N, 2 s)\n";
    if let Err(r) = check_source("lib.fprog", program, &options()) {
        panic!("{}", render(&r.diags, &r.sources, Style::PLAIN));
    }
}

// ---------------------------------------------------------------- units

snap!(
    force_set_point_in_mm,
    leak(with_robot(
        "task press in base {\n    z: force(10 mm, stiffness: 1000 N/m)\n}\n"
    ))
);
snap!(
    stiffness_in_newtons,
    leak(with_robot(
        "task press in base {\n    z: force(10 N, stiffness: 1000 N)\n}\n"
    ))
);
snap!(kp_with_wrong_dimension, leak(with_robot("let ks = 1000 N/m\ntask press in base {\n    z: force(0 N, stiffness: ks, law: p, kp: 0.5 / ks)\n}\n")));
snap!(adding_mm_and_newtons, "let x = 10 mm + 2 N\n");
snap!(
    comparing_force_with_a_bare_zero,
    leak(with_robot(
        "move lin to base * trans(0 mm, 0 mm, 5 mm) speed 10 mm/s until force.z > 0\n"
    ))
);
snap!(
    rotational_force_in_newtons,
    leak(with_robot(
        "task t in tool {\n    rz: force(2 N, stiffness: 10 Nm/rad)\n}\n"
    ))
);
snap!(unknown_unit, "let d = 10 nm\n");
snap!(odd_square_root, "let r = sqrt(4 mm)\n");
snap!(
    speed_of_lin_in_rad_per_s,
    leak(with_robot("move lin to base speed 1 rad/s\n"))
);

// ---------------------------------------------------------------- names

snap!(
    unknown_name_with_suggestion,
    "let stiffness_z = 1000 N/m\nlet k = stifness_z * 2\n"
);
snap!(used_before_declared, "let a = b + 1 mm\nlet b = 2 mm\n");
snap!(redeclared_name, "let k = 1 N/m\nlet k = 2 N/m\n");
snap!(
    home_needs_the_module,
    leak(with_robot("move ptp to home\n"))
);
snap!(assign_to_undeclared, "count = 1\n");
snap!(
    assign_to_a_reading,
    leak(with_robot("force.z = 3 N\ntime = 2 s\n"))
);
snap!(
    unknown_task_in_with,
    leak(with_robot(
        "task press in base { z: force(1 N, stiffness: 1000 N/m) }\nwith pres {\n    wait 1 s\n}\n"
    ))
);

// ---------------------------------------------------------------- controllers

snap!(
    unknown_controller,
    leak(with_robot(
        "task t in base { z: impedence(k_rel: 1, stiffness: 1000 N/m) }\n"
    ))
);
snap!(
    unknown_parameter,
    leak(with_robot(
        "task t in base { z: force(1 N, stifness: 1000 N/m) }\n"
    ))
);
snap!(
    unknown_axis,
    leak(with_robot(
        "task t in base { zz: force(1 N, stiffness: 1000 N/m) }\n"
    ))
);
snap!(
    duplicate_axis,
    leak(with_robot(
        "task t in base {\n    z: force(1 N, stiffness: 1000 N/m)\n    z: position\n}\n"
    ))
);
snap!(
    missing_stiffness,
    leak(with_robot("task t in base { z: force(1 N) }\n"))
);
snap!(
    impedance_with_both_k_rel_and_k_r,
    leak(with_robot(
        "task t in base { z: impedance(k_rel: 1, k_r: 1000 N/m, stiffness: 1000 N/m) }\n"
    ))
);
snap!(
    impedance_without_k_rel_or_k_r,
    leak(with_robot(
        "task t in base { z: impedance(stiffness: 1000 N/m) }\n"
    ))
);
snap!(
    law_pd_without_kd,
    leak(with_robot(
        "task t in base { z: force(0 N, stiffness: 1000 N/m, law: pd, kp: 0.00005 m/N/s) }\n"
    ))
);
snap!(
    bad_law_word,
    leak(with_robot(
        "task t in base { z: force(0 N, stiffness: 1000 N/m, law: predictve) }\n"
    ))
);
snap!(
    parameter_given_twice,
    leak(with_robot(
        "task t in base { z: force(0 N, stiffness: 1000 N/m, c: 20/s, c: 30/s) }\n"
    ))
);
snap!(distance_with_a_force_sensor, leak(with_robot("sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)\ntask t in base { z: distance(5 mm, sensor: ft) }\n")));
snap!(
    distance_on_a_rotational_axis,
    leak(with_robot(
        "sensor gap = distance(period: 2 ms)\ntask t in base { rz: distance(5 mm, sensor: gap) }\n"
    ))
);
snap!(setpoint_on_a_position_axis, leak(with_robot("task t in base {\n    z: force(1 N, stiffness: 1000 N/m)\n    x: position\n}\nwith t {\n    t.x.setpoint = 3 N\n}\n")));
snap!(setpoint_after_switch_to_velocity, leak(with_robot("task t in base { z: force(1 N, stiffness: 1000 N/m) }\nwith t {\n    switch t.z to velocity(2 mm/s)\n    t.z.setpoint = 3 N\n}\n")));

// ---------------------------------------------------------------- kinds

snap!(
    string_where_a_quantity_is_wanted,
    leak(with_robot(
        "task t in base { z: force(\"ten\", stiffness: 1000 N/m) }\n"
    ))
);
snap!(
    quantity_as_a_condition,
    leak(with_robot("if force.z {\n    print(\"contact\")\n}\n"))
);
snap!(
    move_lin_to_joints,
    leak(with_robot(
        "move lin to joints(0 deg, 0 deg, 0 deg, 0 deg, 0 deg, 0 deg)\n"
    ))
);
snap!(wait_in_millimetres, leak(with_robot("wait 5 mm\n")));

// ---------------------------------------------------------------- ranges

snap!(
    negative_stiffness,
    leak(with_robot(
        "task t in base { z: force(1 N, stiffness: -1000 N/m) }\n"
    ))
);
snap!(
    zero_pole,
    leak(with_robot(
        "task t in base { z: force(1 N, stiffness: 1000 N/m, c: 0/s) }\n"
    ))
);
snap!(non_positive_a_max, leak(with_robot("let a = 0.5 m/s^2\ntask t in base { z: force(1 N, stiffness: 1000 N/m, a_max: a - 1 m/s^2) }\n")));
snap!(
    period_shorter_than_cycle,
    leak(with_robot(
        "sensor ft = force_torque(period: 1 ms, delay: 10 ms, bandwidth: 120/s)\n"
    ))
);
snap!(
    nan_from_zero_over_zero,
    leak(with_robot(
        "let zero = 0\ntask t in base { z: force(1 N, stiffness: 1000 N/m * (zero / zero)) }\n"
    ))
);
snap!(clamp_bounds_reversed, "let t = clamp(1 s, 2 s, 0 s)\n");
snap!(
    cycle_not_whole_microseconds,
    "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2.5 us)\n"
);
snap!(
    ptp_speed_fraction_above_one,
    leak(with_robot(
        "move ptp to joints(0 deg, 0 deg, 0 deg, 0 deg, 0 deg, 0 deg) speed 1.5\n"
    ))
);
snap!(repeat_a_fraction, "repeat 2.5 {\n    print(\"x\")\n}\n");

// ---------------------------------------------------------------- robot, world, with

snap!(
    two_robots,
    leak(with_robot("robot = manutec_r2(cycle: 2 ms)\n"))
);
snap!(
    no_robot,
    "task t in base { z: force(1 N, stiffness: 1000 N/m) }\nwith t {\n    wait 1 s\n}\n"
);
snap!(nested_with, leak(with_robot("task a in base { z: force(1 N, stiffness: 1000 N/m) }\ntask b in tool { x: velocity(1 mm/s) }\nwith a {\n    with b {\n        wait 1 s\n    }\n}\n")));
snap!(nested_with_through_a_function, leak(with_robot("task a in base { z: force(1 N, stiffness: 1000 N/m) }\nfn hold(t) {\n    with t {\n        wait 1 s\n    }\n}\nwith a {\n    hold(a)\n}\n")));
snap!(several_unnamed_springs, leak(with_robot("world {\n    spring(axis: z, at: 0 mm, stiffness: 1000 N/m)\n    spring(axis: x, at: 0 mm, stiffness: 1000 N/m)\n}\nworld.spring.at = 1 mm\n")));
snap!(unknown_world_object, leak(with_robot("world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}\nworld.tabel.stiffness = 2000 N/m\n")));

snap!(robot_declared_after_a_task, "task t in base { z: force(1 N, stiffness: 1000 N/m) }\nrobot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n");
snap!(
    world_without_robot,
    "world {\n    spring(axis: z, at: 0 mm, stiffness: 1000 N/m)\n}\n"
);
snap!(
    task_in_a_length,
    leak(with_robot(
        "task t in 5 mm { z: force(1 N, stiffness: 1000 N/m) }\n"
    ))
);
snap!(
    with_a_frame,
    leak(with_robot(
        "frame work = base * trans(0 mm, 0 mm, 5 mm)\nwith work {\n    wait 1 s\n}\n"
    ))
);
snap!(switch_with_wrong_unit_on_rotational_axis, leak(with_robot("task t in tool { rz: velocity(0 rad/s) }\nwith t {\n    switch t.rz to force(1 N, stiffness: 10 Nm/rad)\n}\n")));
snap!(
    negative_timeout,
    leak(with_robot("wait until force.z > 1 N timeout -1 s\n"))
);
snap!(max_force_on_distance, leak(with_robot("sensor gap = distance(period: 2 ms)\ntask t in base { z: distance(5 mm, sensor: gap, max_force: 10 N) }\n")));

// ---------------------------------------------------------------- functions

snap!(
    wrong_arity,
    "fn twice(x) {\n    return 2 * x\n}\nlet y = twice(1 mm, 2 mm)\n"
);
snap!(
    function_body_checked_with_arguments,
    "fn push(f) {\n    return f + 1 N\n}\nlet ok = push(2 N)\nlet bad = push(2 mm)\n"
);

// ---------------------------------------------------------------- all at once

snap!(many_errors_in_one_program, leak(with_robot("sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)\ntask t in base {\n    z: force(10 mm, stiffness: 1000 N)\n    x: impedence(k_rel: 1, stiffness: 1000 N/m)\n}\nwith t {\n    wait 1 N\n    t.z.setpont = 2 N\n    assert(force.z > 0, 3)\n}\n")));

// ---------------------------------------------------------------- plain assertions

#[test]
fn unknown_controller_suggests_the_right_one() {
    let r = reject(&with_robot(
        "task t in base { z: impedence(k_rel: 1, stiffness: 1000 N/m) }\n",
    ));
    let d = &r.diags[0];
    assert_eq!(d.message, "unknown controller `impedence`");
    assert_eq!(r.sources.snippet(d.span), "impedence");
    assert_eq!(d.help.as_deref(), Some("did you mean `impedance`?"));
}

#[test]
fn nested_with_points_at_both_heads() {
    let r = reject(&with_robot(
        "task a in base { z: force(1 N, stiffness: 1000 N/m) }\nwith a {\n    with a {\n        wait 1 s\n    }\n}\n",
    ));
    let d = r
        .diags
        .iter()
        .find(|d| d.code == "fprog::with")
        .expect("nested with");
    assert_eq!(d.message, "a task is already active");
    assert_eq!(r.sources.snippet(d.span), "with a");
    assert_eq!(d.related.len(), 1);
    assert!(d.related[0].0.start < d.span.start);
}

#[test]
fn every_error_of_a_program_is_reported_in_order() {
    let r = reject(&with_robot(
        "let a = 1 mm + 1 N\nlet b = 1 s + 1 N\nlet c = undefined_name\n",
    ));
    let lines: Vec<usize> = r
        .diags
        .iter()
        .map(|d| r.sources.line_col(d.span).0)
        .collect();
    assert_eq!(lines, [2, 3, 4]);
}

#[test]
fn stiffness_in_newtons_names_both_dimensions() {
    let r = reject(&with_robot(
        "task t in base { z: force(1 N, stiffness: 1000 N) }\n",
    ));
    let d = &r.diags[0];
    assert_eq!(
        d.message,
        "`stiffness` expects a stiffness (N/m), found a force (N)"
    );
    assert_eq!(r.sources.snippet(d.span), "1000 N");
}

// ---------------------------------------------------------------- warnings

/// The warnings of a program that checks, as `message @ source snippet`.
fn warning_texts(program: &str) -> Vec<String> {
    let checked = check_source("w.fprog", program, &options()).expect("warnings only");
    checked
        .warnings
        .iter()
        .map(|w| format!("{} @ {}", w.message, checked.sources.snippet(w.span)))
        .collect()
}

#[test]
fn parameters_without_effect_are_warned_about() {
    let program = with_robot(
        "task t in base {\n    z: force(0 N, stiffness: 1000 N/m, kp: 0.001 m/N/s, servo_omega: 50/s)\n    x: force(0 N, stiffness: 1000 N/m, law: p, kp: 0.001 m/N/s, filter: first)\n}\n",
    );
    let texts = warning_texts(&program);
    assert_eq!(texts.len(), 3, "{texts:#?}");
    assert!(
        texts[0].starts_with("`kp` has no effect with `law: predictive`"),
        "{texts:#?}"
    );
    assert!(
        texts[1].contains("`servo_omega` has no effect with `feedback: servo_error`"),
        "{texts:#?}"
    );
    assert!(
        texts[2].starts_with("`filter` has no effect with `law: p` @ filter: first"),
        "{texts:#?}"
    );
    let checked = check_source("w.fprog", &program, &options()).expect("warnings only");
    assert!(checked
        .warnings
        .iter()
        .all(|w| w.severity == Severity::Warning));
}

/// A vibration needs both its amplitude and its frequency; either alone does
/// nothing, and says so.
#[test]
fn a_vibration_without_its_frequency_is_warned_about() {
    let program = "robot = manutec_r2(cycle: 2 ms)\nworld {\n    a = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m, vibration: 2 N)\n    b = plane(point: (0 mm, 0 mm, 100 mm), normal: (0, 0, 1), stiffness: 2260 N/m, frequency: 40 Hz)\n    c = plane(point: (0 mm, 0 mm, 0 mm), normal: (0, 0, 1), stiffness: 2260 N/m, vibration: 2 N, frequency: 40 Hz)\n}\n";
    let texts = warning_texts(program);
    assert_eq!(
        texts,
        [
            "`vibration` has no effect without `frequency` @ vibration: 2 N",
            "`frequency` has no effect without `vibration` @ frequency: 40 Hz",
        ]
    );
}

// ---------------------------------------------------------------- world laws, sphere tips

const R2: &str = "robot = manutec_r2(cycle: 2 ms, tip_radius: 5 mm)\n";

fn with_r2(rest: &str) -> String {
    format!("{R2}{rest}")
}

snap!(
    negative_tip_radius,
    "robot = manutec_r2(cycle: 2 ms, tip_radius: -5 mm)\n"
);
snap!(
    negative_friction_scale,
    "robot = manutec_r2(cycle: 2 ms, friction: -0.5)\n"
);
snap!(
    friction_scale_with_a_unit,
    "robot = manutec_r2(cycle: 2 ms, friction: 0.5 N)\n"
);
snap!(
    tip_radius_in_newtons,
    "robot = manutec_r2(cycle: 2 ms, tip_radius: 5 N)\n"
);
snap!(exponent_below_one, leak(with_r2("world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m, exponent: 0.5)\n}\n")));
snap!(
    exponent_with_a_unit,
    leak(with_r2(
        "world {\n    spring(axis: z, at: 0 mm, stiffness: 1000 N/m, exponent: 1.5 mm)\n}\n"
    ))
);
snap!(reference_depth_in_radians_on_a_translational_spring, leak(with_r2("world {\n    spring(axis: z, at: 0 mm, stiffness: 1000 N/m, exponent: 1.5, reference_depth: 2 mrad)\n}\n")));
snap!(reference_depth_in_millimetres_on_a_rotational_spring, leak(with_r2("world {\n    spring(axis: rz, at: 0 rad, stiffness: 10 Nm/rad, exponent: 1.5, reference_depth: 2 mm)\n}\n")));
snap!(vibration_in_millimetres, leak(with_r2("world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m, vibration: 2 mm, frequency: 40 Hz)\n}\n")));
snap!(vibration_frequency_in_seconds, leak(with_r2("world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m, vibration: 2 N, frequency: 40 s)\n}\n")));
snap!(assigned_exponent_below_one, leak(with_r2("world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}\nworld.table.exponent = 0.8\n")));
snap!(assigned_vibration_in_newton_metres, leak(with_r2("world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}\nworld.table.vibration = 2 Nm\n")));

#[test]
fn progressive_world_and_sphere_tip_pass() {
    let program = with_r2(
        "world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m, exponent: 1.5, reference_depth: 2 mm, vibration: 2 N, frequency: 40 Hz)\n    spring(axis: rz, at: 0 rad, stiffness: 10 Nm/rad, exponent: 2, reference_depth: 10 mrad)\n}\nworld.table.exponent = 2\nworld.table.reference_depth = 1 mm\nworld.table.vibration = 1 N\nworld.table.frequency = 25 Hz\nworld.spring.reference_depth = 5 mrad\n",
    );
    if let Err(r) = check_source("test.fprog", &program, &options()) {
        panic!("{}", report(&program, &r));
    }
}

// ---------------------------------------------------------------- modules

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-check-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn render_in(dir: &Path, r: &Rejected) -> String {
    render(&r.diags, &r.sources, Style::PLAIN).replace(&dir.display().to_string(), "<tmp>")
}

#[test]
fn missing_module() {
    let program = "use std.manutec\n";
    let rejected = reject(program);
    let d = &rejected.diags[0];
    assert_eq!(rejected.sources.snippet(d.span), "std.manutec");
    assert!(
        d.help.as_deref().unwrap_or("").contains("manutec_r2"),
        "{d:?}"
    );
    insta::assert_snapshot!("missing_module", report(program, &rejected));
}

#[test]
fn import_cycle() {
    let dir = temp_dir("cycle");
    std::fs::write(dir.join("a.fprog"), "use b\nlet x = 1 mm\n").expect("write");
    std::fs::write(dir.join("b.fprog"), "use a\nlet y = 2 mm\n").expect("write");
    let main = dir.join("main.fprog");
    std::fs::write(&main, "use a\nlet z = x + 1 mm\n").expect("write");
    let rejected = check_path(&main, &options()).expect_err("a cycle");
    let d = rejected
        .diags
        .iter()
        .find(|d| d.message.contains("cycle"))
        .expect("a cycle diagnostic");
    assert_eq!(d.message, "import cycle: a -> b -> a");
    insta::assert_snapshot!("import_cycle", render_in(&dir, &rejected));
}

#[test]
fn module_cannot_move_or_declare_a_robot() {
    let dir = temp_dir("module-robot");
    std::fs::write(
        dir.join("m.fprog"),
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\nwait 1 s\nlet ok = 1\n",
    )
    .expect("write");
    let main = dir.join("main.fprog");
    std::fs::write(&main, "use m\n").expect("write");
    let rejected = check_path(&main, &options()).expect_err("not allowed");
    let messages: Vec<&str> = rejected.diags.iter().map(|d| d.message.as_str()).collect();
    assert_eq!(
        messages,
        [
            "a module cannot contain a robot declaration",
            "a module cannot contain a wait"
        ]
    );
    insta::assert_snapshot!("module_cannot_move", render_in(&dir, &rejected));
}

#[test]
fn each_module_is_loaded_once_in_first_use_order() {
    let dir = temp_dir("once");
    std::fs::write(dir.join("a.fprog"), "use b\nlet x = y + 1 mm\n").expect("write");
    std::fs::write(dir.join("b.fprog"), "let y = 2 mm\n").expect("write");
    let main = dir.join("main.fprog");
    std::fs::write(&main, "use a\nuse b\nlet z = x + y\n").expect("write");
    let checked = check_path(&main, &options()).expect("passes");
    let texts: Vec<&str> = checked
        .stmts
        .iter()
        .map(|s| checked.sources.snippet(s.span))
        .collect();
    assert_eq!(texts, ["let y = 2 mm", "let x = y + 1 mm", "let z = x + y"]);
}

// ---------------------------------------------------------------- REPL session

#[test]
fn session_keeps_context_and_is_unchanged_by_a_rejected_input() {
    let mut s = Session::new(options());
    s.check_more("<1>", ROBOT).expect("robot");
    s.check_more("<2>", "let k = 1000 N/m").expect("let");
    let bad = s.check_more("<3>", "let j = k + 1 mm\nlet m = 2 N");
    assert!(bad.is_err());
    // `m` was not declared by the rejected input: declaring it now is fine.
    s.check_more("<4>", "let m = k * 1 mm").expect("m is free");
    s.check_more("<5>", "m / 2").expect("expression");
    assert_eq!(s.expr_kinds().len(), 1);
    assert_eq!(s.expr_kinds()[0].1, Ty::Quantity(Dim::FORCE));
    assert!(s
        .check_more("<6>", "robot = manutec_r2(cycle: 2 ms)")
        .is_err());
}

#[test]
fn session_loads_a_module_once_and_returns_its_statements() {
    let mut s = Session::new(options());
    let first = s.check_more("<1>", "use std.manutec_r2").expect("module");
    assert!(first
        .iter()
        .any(|st| s.sources().snippet(st.span).starts_with("let home")));
    let again = s.check_more("<2>", "use std.manutec_r2").expect("again");
    assert!(again.is_empty(), "loaded once");
    s.check_more("<3>", "robot = manutec_r2(cycle: 2 ms)")
        .expect("robot");
    s.check_more(
        "<4>",
        "task t in tool { z: force(5 N, stiffness: 1000 N/m) }",
    )
    .expect("task");
    s.check_more(
        "<5>",
        "with t {\n    t.z.setpoint = 10 N\n    wait 10 ms\n}",
    )
    .expect("with");
    s.check_more("<6>", "t.z.setpoint").expect("a reading");
    assert_eq!(s.expr_kinds()[0].1, Ty::Quantity(Dim::FORCE));
}

// ---------------------------------------------------------------- the wrist sensor

const FT: &str = "sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)\n";

snap!(
    zero_of_an_unknown_sensor,
    leak(with_robot(&format!("{FT}zero fts\n")))
);
snap!(
    zero_of_a_distance_sensor,
    leak(with_robot(
        "sensor gap = distance(period: 2 ms)\nzero gap\n"
    ))
);
snap!(
    zero_of_a_task,
    leak(with_robot(&format!(
        "{FT}task press in base {{ z: force(1 N, stiffness: 1000 N/m) }}\nzero press\n"
    )))
);
snap!(
    zero_over_a_force,
    leak(with_robot(&format!("{FT}zero ft over 5 N\n")))
);
snap!(
    zero_over_no_time,
    leak(with_robot(&format!("{FT}zero ft over 0 ms forced\n")))
);
const ARM: &str = "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms)\n";

snap!(
    tool_mass_in_newtons,
    leak(format!(
        "{ARM}sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, tool_mass: 20 N)\n"
    ))
);
snap!(
    tool_com_not_a_vector_of_lengths,
    leak(format!("{ARM}sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s,\n    tool_com: (0 mm, 0 mm, 80 kg), bias: 2 N)\n"))
);
snap!(
    drift_without_per_second,
    leak(with_robot("sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, drift: (0 N, 0 N, 0.1 N))\n"))
);
snap!(
    load_com_in_seconds,
    "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms, load: 2 kg, load_com: (0 s, 0 s, 80 ms))\n"
);

#[test]
fn a_program_with_a_tool_load_and_zero_passes() {
    let program = "use std.manutec_r2\nrobot = manutec_r2(cycle: 2 ms, load: 2 kg, load_com: (0 mm, 0 mm, 80 mm))\n\
        sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, bias: (1 N, 0 N, 0 N),\n    \
        drift: (0 N/s, 0 N/s, 0.01 N/s), torque_bias: (0 Nm, 0 Nm, 0.1 Nm), torque_range: 5 Nm,\n    \
        tool_mass: 2 kg, tool_com: (0 mm, 0 mm, 80 mm), contact_threshold: 1 N)\n\
        move ptp to home\nzero ft\nzero ft over 200 ms\nlet t = 50 ms\nzero ft over t forced\n";
    if let Err(r) = check_source("test.fprog", program, &options()) {
        panic!("{:?}", r.diags);
    }
}

#[test]
fn a_tool_load_on_the_decoupled_robot_is_warned_about() {
    let program = with_robot(
        "sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, tool_mass: 2 kg)\n",
    );
    let texts = warning_texts(&program);
    assert_eq!(
        texts,
        ["`tool_mass`: no gravity acts on the decoupled robot's sensor @ tool_mass: 2 kg"]
    );
}
snap!(
    assign_a_fixed_sensor_parameter,
    leak(with_robot(&format!(
        "{FT}ft.period = 5 ms\nft.tool_mass = 2 N\n"
    )))
);

// ------------------------------------------- the predictor against the cycle

snap!(
    c_too_fast_for_the_cycle,
    leak(with_robot(
        "task t in base { z: force(1 N, stiffness: 1000 N/m, c: 600/s) }\n"
    ))
);
snap!(
    assigned_c_too_fast_for_the_cycle,
    leak(with_robot(
        "task t in base { z: force(1 N, stiffness: 1000 N/m) }\nlet k = 20\nt.z.c = k * 50/s\n"
    ))
);
snap!(
    sensor_delay_beyond_the_model,
    leak(with_robot(
        "task t in base { z: force(1 N, stiffness: 1000 N/m, sensor_delay: 10 s) }\n"
    ))
);
snap!(declared_sensor_delay_beyond_the_model, leak(with_robot("sensor ft = force_torque(period: 2 ms, delay: 200 ms, bandwidth: 120/s)\ntask t in base { z: force(1 N, stiffness: 1000 N/m) }\n")));
snap!(distance_sensor_delay_beyond_the_model, leak(with_robot("sensor gap = distance(period: 2 ms, delay: 1 s)\ntask t in base { z: distance(5 mm, sensor: gap) }\n")));
snap!(second_force_torque_sensor, leak(with_robot("sensor ft = force_torque(period: 2 ms, delay: 0 ms, bandwidth: 120/s)\nsensor ft2 = force_torque(period: 2 ms, delay: 0 ms, bandwidth: 120/s)\n")));

#[test]
fn the_predictor_fits_the_cycle_at_its_limits() {
    // c T just below 1 and a dead time of exactly the 64 cycles modelled pass;
    // a long dead time that a controller overrides with its own passes
    for program in [
        "task t in base { z: force(1 N, stiffness: 1000 N/m, c: 499/s) }\n",
        "task t in base { z: force(1 N, stiffness: 1000 N/m, sensor_delay: 128 ms) }\n",
        "sensor ft = force_torque(period: 2 ms, delay: 200 ms, bandwidth: 120/s)\ntask t in base { z: force(1 N, stiffness: 1000 N/m, sensor_delay: 10 ms) }\n",
        "sensor ft = force_torque(period: 2 ms, delay: 200 ms, bandwidth: 120/s)\ntask t in base { z: velocity(1 mm/s) }\n",
    ] {
        let program = with_robot(program);
        if let Err(r) = check_source("test.fprog", &program, &options()) {
            panic!("{}", report(&program, &r));
        }
    }
}
snap!(sensor_dead_time_of_a_million_seconds, leak(with_robot("sensor ft = force_torque(period: 2 ms, delay: 1e6 s, bandwidth: 120/s)\nsensor gap = distance(period: 2 ms, delay: 2 s)\n")));

// ---------------------------------------------------------------- variables holding a task

snap!(reassigned_task_keeps_its_units, leak(with_robot("task q in base { x: velocity(1 mm/s), z: force(1 N, stiffness: 2260 N/m) }\nlet r = q\nif time < 1 s {\n    r = q\n}\nwith r {\n    r.x.setpoint = 0.5 N\n    r.z.stiffness = 5 mm\n    wait r.x.setpoint\n    switch r.rx to force(1 N, stiffness: 1 N/m)\n}\n")));
snap!(task_variable_over_axes_of_different_control, leak(with_robot("task q in base { x: velocity(1 mm/s) }\ntask p in base { x: force(1 N, stiffness: 1000 N/m) }\nlet r = q\nwhile time < 10 ms {\n    with r {\n        r.x.setpoint = 1 mm/s\n    }\n    r = p\n}\n")));

/// The first error of a program, as `message @ source snippet`.
fn first_error(program: &str) -> String {
    let r = reject(program);
    let d = &r.diags[0];
    format!("{} @ {}", d.message, r.sources.snippet(d.span))
}

#[test]
fn a_reassigned_task_variable_is_checked_with_every_task_it_may_hold() {
    // assigned after its use in a loop: the use is checked with both tasks
    let later = with_robot("task q in base { x: velocity(1 mm/s) }\ntask p in base { x: force(1 N, stiffness: 1000 N/m) }\nlet r = q\nrepeat 2 {\n    print(r.x.setpoint + 1 mm/s)\n    r = p\n}\n");
    assert_eq!(
        first_error(&later),
        "`r.x.setpoint` has no single unit: `r` may hold tasks whose axis x is under different control (velocity in `q`; force in `p`) @ setpoint"
    );
    // one of two tasks returned by a function
    let returned = with_robot("task q in base { x: velocity(1 mm/s) }\ntask p in base { x: force(1 N, stiffness: 1000 N/m) }\nfn pick(k) {\n    if k > 0 {\n        return q\n    }\n    return p\n}\nlet r = pick(1)\nwith r {\n    r.x.setpoint = 1 N\n}\n");
    assert_eq!(
        first_error(&returned),
        "`r.x.setpoint` has no single unit: `r` may hold tasks whose axis x is under different control (velocity in `q`; force in `p`) @ setpoint"
    );
    // a function's parameter assigned another task in a loop
    let param = with_robot("task q in base { x: velocity(1 mm/s) }\ntask p in base { x: force(1 N, stiffness: 1000 N/m) }\nfn f(t) {\n    repeat 2 {\n        print(t.x.setpoint + 1 mm/s)\n        t = p\n    }\n}\nf(q)\n");
    assert_eq!(
        first_error(&param),
        "`t.x.setpoint` has no single unit: `t` may hold tasks whose axis x is under different control (velocity in `q`; force in `p`) @ setpoint"
    );
    // tasks of the same mode: the unit is known, and checked
    let same = with_robot("task q in base { x: velocity(1 mm/s) }\ntask s in base { x: velocity(2 mm/s) }\nlet r = q\nif time < 1 s {\n    r = s\n}\nwith r {\n    r.x.setpoint = 1 N\n}\n");
    assert_eq!(
        first_error(&same),
        "the set point of `velocity` expects a velocity (m/s), found a force (N) @ 1 N"
    );
}

#[test]
fn a_task_variable_over_tasks_of_one_mode_passes() {
    let program = with_robot("task q in base { x: velocity(1 mm/s), z: force(1 N, stiffness: 2260 N/m) }\ntask s in base { x: velocity(2 mm/s), z: impedance(k_rel: 1, stiffness: 1000 N/m) }\nlet r = q\nif time < 1 s {\n    r = s\n}\nwith r {\n    r.x.setpoint = 3 mm/s\n    r.z.stiffness = 2000 N/m\n    switch r.z to force(2 N, stiffness: 2000 N/m)\n    r.z.setpoint = 1 N\n    wait 2 ms\n}\n");
    if let Err(r) = check_source("test.fprog", &program, &options()) {
        panic!("{}", report(&program, &r));
    }
}

#[test]
fn a_session_widens_a_task_variable_of_an_earlier_input() {
    let mut s = Session::new(options());
    s.check_more("1", &with_robot("task q in base { x: velocity(1 mm/s) }\ntask p in base { x: force(1 N, stiffness: 1000 N/m) }\nlet r = q\n"))
        .expect("declarations");
    let r = s
        .check_more(
            "2",
            "repeat 2 {\n    print(r.x.setpoint + 1 mm/s)\n    r = p\n}\n",
        )
        .expect_err("r may be p");
    assert!(r.diags[0]
        .message
        .starts_with("`r.x.setpoint` has no single unit"));
}

// ---------------------------------------------------------------- functions that return a value

snap!(
    function_falls_off_its_end,
    "fn f(x) {\n    if x > 0 {\n        return 1 N\n    }\n}\nprint(f(-1) + 1 N)\n"
);

#[test]
fn a_function_returning_a_value_returns_one_on_every_path() {
    let task = with_robot("task q in base { z: force(1 N, stiffness: 1000 N/m) }\nfn pick(x) {\n    if x > 0 {\n        return q\n    } else if x < -1 {\n        return q\n    }\n}\nlet t = pick(-1)\nwith t {\n    wait 2 ms\n}\n");
    let r = reject(&task);
    let d = &r.diags[0];
    assert_eq!(
        d.message,
        "`pick` can reach its end without `return`, but returns a task elsewhere"
    );
    // the closing brace of the body, and the `return` that gives a value
    let (line, _) = r.sources.line_col(d.span);
    assert_eq!((line, r.sources.snippet(d.span)), (9, "}"));
    assert_eq!(r.sources.snippet(d.related[0].0), "q");
    // a loop that may end is no `return`
    let looped = "fn f(n) {\n    while n > 0 {\n        return 1 s\n    }\n}\nwait f(1)\n";
    assert_eq!(
        reject(looped).diags[0].message,
        "`f` can reach its end without `return`, but returns a time (s) elsewhere"
    );
}

#[test]
fn functions_that_return_on_every_path_pass() {
    let program = with_robot("fn sign(x) {\n    if x > 0 {\n        return 1 N\n    } else {\n        return -1 N\n    }\n}\nfn first(n) {\n    while true {\n        if n > 0 {\n            return n * 1 s\n        }\n        n = n + 1\n    }\n}\nfn just(x) {\n    if x > 0 {\n        print(x)\n    }\n}\nfn early(x) {\n    if x > 0 {\n        return\n    }\n    print(x)\n}\nprint(sign(-1) + 1 N)\nwait first(-2) * 0.001\njust(1)\nearly(1)\n");
    if let Err(r) = check_source("test.fprog", &program, &options()) {
        panic!("{}", report(&program, &r));
    }
}

// ---------------------------------------------------------------- parameters the run would refuse

snap!(
    default_c_too_fast_for_the_cycle,
    "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 20 ms)\ntask press in base { z: force(2 N, stiffness: 2260 N/m) }\nwith press {\n    wait 300 ms\n}\n"
);

#[test]
fn the_default_pole_fits_the_cycle_of_every_predictive_controller() {
    let slow = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 20 ms)\n";
    let r = reject(&format!("{slow}sensor gap = distance(period: 20 ms)\ntask p in base {{ z: impedance(k_rel: 1, stiffness: 2260 N/m), x: distance(5 mm, sensor: gap) }}\nwith p {{\n    switch p.y to force(1 N, stiffness: 100 N/m)\n}}\n"));
    let found: Vec<(String, &str)> = r
        .diags
        .iter()
        .map(|d| (d.message.clone(), r.sources.snippet(d.span)))
        .collect();
    let too_fast = "`c` is too fast for the control cycle: c * cycle must be below 1".to_string();
    assert_eq!(
        found,
        [
            (too_fast.clone(), "impedance"),
            (too_fast.clone(), "distance"),
            (too_fast, "force")
        ]
    );
    assert_eq!(r.diags[0].label, "`c` is 50/s by default");
    // a slower pole given, or a shorter cycle: the run accepts them
    for program in [
        format!("{slow}task p in base {{ z: force(2 N, stiffness: 2260 N/m, c: 25/s) }}\n"),
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 19 ms)\ntask p in base { z: force(2 N, stiffness: 2260 N/m) }\n".to_string(),
    ] {
        if let Err(r) = check_source("test.fprog", &program, &options()) {
            panic!("{}", report(&program, &r));
        }
    }
}

snap!(
    robot_omega_overflows_the_discretisation,
    "robot = decoupled(omega: 1e300/s, zeta: 1e300, cycle: 2 ms)\nwait 2 ms\n"
);
snap!(
    constant_zero_plane_normal,
    leak(with_robot("world {\n    table = plane(point: (0 mm, 0 mm, 0 mm), normal: (0, 0, 0), stiffness: 2260 N/m)\n}\nwait 2 ms\n"))
);

#[test]
fn constant_parameters_the_run_would_refuse_are_refused() {
    // the predictor's model, given or the robot's by default
    let servo = with_robot("task t in base {\n    z: force(1 N, stiffness: 1000 N/m, feedback: model, servo_omega: 1e300/s, servo_zeta: 1e300)\n    x: force(1 N, stiffness: 1000 N/m, servo_zeta: 1e300)\n}\n");
    let r = reject(&servo);
    let found: Vec<(String, &str)> = r
        .diags
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| (d.message.clone(), r.sources.snippet(d.span)))
        .collect();
    assert_eq!(
        found,
        [
            ("the position-loop model with servo_omega = 1e300/s and servo_zeta = 1e300 overflows when discretised".to_string(), "1e300/s"),
            ("the position-loop model with servo_omega = 50/s and servo_zeta = 1e300 overflows when discretised".to_string(), "1e300"),
        ]
    );
    // a zero normal assigned while the program runs
    let assigned = with_robot("world {\n    table = plane(point: (0 mm, 0 mm, 0 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}\nworld.table.normal = (0, 0, 0 * 1)\n");
    assert_eq!(
        first_error(&assigned),
        "the plane's normal must not be zero @ (0, 0, 0 * 1)"
    );
    // large but finite values, and a normal known only when the program runs
    let fine = "robot = decoupled(omega: 1e6/s, zeta: 10, cycle: 2 ms)\nlet k = 0\nif time > 1 s {\n    k = 1\n}\nworld {\n    table = plane(point: (0 mm, 0 mm, 0 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}\nworld.table.normal = (0, 1, k)\ntask t in base { z: force(1 N, stiffness: 1000 N/m, feedback: model, servo_omega: 1000/s, servo_zeta: 2) }\n";
    if let Err(r) = check_source("test.fprog", fine, &options()) {
        panic!("{}", report(fine, &r));
    }
}

snap!(
    sensor_timeout_below_the_sample_gap,
    leak(with_robot("sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, timeout: 1 ms)\nwait 100 ms\n"))
);

#[test]
fn a_sensor_timeout_covers_the_gap_between_samples_less_a_cycle() {
    // period 7 ms on a 2 ms cycle: a new sample every 6 or 8 ms; the
    // supervision looks at most 6 ms after one
    let sensor = |timeout: &str| {
        with_robot(&format!("sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, timeout: {timeout})\n"))
    };
    assert_eq!(
        first_error(&sensor("5.9 ms")),
        "a sensor timeout of 5.9 ms can never be met: the cycle sees a new sample only every 8 ms @ 5.9 ms"
    );
    assert_eq!(
        reject(&sensor("5.9 ms")).diags[0].help.as_deref(),
        Some("allowed: at least 6 ms (the period rounded up to whole cycles, less one cycle); leave it out for the default, four periods")
    );
    for fine in ["6 ms", "7 ms", "100 ms"] {
        let program = sensor(fine);
        if let Err(r) = check_source("test.fprog", &program, &options()) {
            panic!("{}", report(&program, &r));
        }
    }
    // a sample every cycle: any timeout is met
    let every_cycle = with_robot(
        "sensor ft = force_torque(period: 2 ms, delay: 10 ms, bandwidth: 120/s, timeout: 0.1 ms)\n",
    );
    assert!(check_source("test.fprog", &every_cycle, &options()).is_ok());
}
