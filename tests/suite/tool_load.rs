//! The wrist sensor on the simulated arm: the weight of the tool load in the
//! sensor (rotated with the wrist), bias and drift, the declared tool load's
//! gravity compensation and `zero`. Programs run from source; figures are
//! read from the trace's `/fprog/wrench` samples (the wrench the program
//! sees, in base at the tool tip).

use fprog::trace::Trace;

use crate::common::run_source as run;

/// The last sensor sample: force and torque in base.
fn last_wrench(trace: &Trace) -> ([f64; 3], [f64; 3]) {
    let w = trace.wrench.last().expect("a sensor sample");
    (w.force, w.torque)
}

const ARM: &str = "use std.manutec_r2\n";
const SENSOR: &str = "sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s";

fn program(robot_args: &str, sensor_args: &str, body: &str) -> String {
    format!("{ARM}robot = manutec_r2(cycle: 2 ms{robot_args})\n{SENSOR}{sensor_args})\n{body}")
}

/// Home has the tool horizontal, pointing along +x of base; `down` points
/// it at the floor.
const DOWN: &str = "frame down = base * trans(600 mm, 0 mm, 500 mm) * rot_x(180 deg)\n";

#[test]
fn the_load_weighs_on_the_sensor_as_the_wrist_turns() {
    let load = ", load: 2 kg, load_com: (0 mm, 0 mm, 80 mm)";
    let at_home = run(&program(load, "", "move ptp to home\nwait 300 ms\n"));
    assert_eq!(at_home.error, None);
    let (f, t) = last_wrench(&at_home.trace);
    println!("home: force {f:?} N, torque {t:?} Nm");
    // the robot holds 2 kg up: +19.62 N along z of base; the centre of mass
    // is 120 mm behind the tip along the tool's z (+x of base), so the
    // torque at the tip is (-0.12, 0, 0) m x (0, 0, 19.62) N = (0, 2.354, 0) Nm
    assert!((f[2] - 19.62).abs() < 0.02 && f[0].abs() < 0.02 && f[1].abs() < 0.02);
    assert!((t[1] - 2.3544).abs() < 0.03 && t[0].abs() < 0.03 && t[2].abs() < 0.03);

    let body = format!("{DOWN}move ptp to home\nmove ptp to down\nwait 300 ms\n");
    let down = run(&program(load, "", &body));
    assert_eq!(down.error, None);
    let (f, t) = last_wrench(&down.trace);
    println!("down: force {f:?} N, torque {t:?} Nm");
    // pointing down the centre of mass is right above the tip: no torque
    assert!((f[2] - 19.62).abs() < 0.02 && f[0].abs() < 0.02 && f[1].abs() < 0.02);
    assert!(t.iter().all(|v| v.abs() < 0.01));
}

#[test]
fn without_a_load_the_sensor_reads_nothing() {
    let r = run(&program("", "", "move ptp to home\nwait 100 ms\n"));
    let (f, t) = last_wrench(&r.trace);
    assert!(f.iter().chain(&t).all(|v| *v == 0.0), "{f:?} {t:?}");
}

const TRUE_LOAD: &str = ", load: 2 kg, load_com: (0 mm, 0 mm, 80 mm)";

#[test]
fn a_correctly_declared_load_is_compensated() {
    let declared = ", tool_mass: 2 kg, tool_com: (0 mm, 0 mm, 80 mm)";
    for body in [
        "move ptp to home\nwait 300 ms\n".to_string(),
        format!("{DOWN}move ptp to home\nmove ptp to down\nwait 300 ms\n"),
    ] {
        let r = run(&program(TRUE_LOAD, declared, &body));
        assert_eq!(r.error, None);
        let (f, t) = last_wrench(&r.trace);
        println!("compensated: force {f:?} N, torque {t:?} Nm");
        let norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        assert!(norm < 0.05, "{f:?}");
        // the orientation from the measured joints misses the gears'
        // deflection: a small torque residual remains
        assert!(t.iter().all(|v| v.abs() < 0.01), "{t:?}");
    }
}

#[test]
fn a_wrongly_declared_load_leaves_the_difference() {
    let declared = ", tool_mass: 1.8 kg, tool_com: (0 mm, 0 mm, 100 mm)";
    let r = run(&program(
        TRUE_LOAD,
        declared,
        "move ptp to home\nwait 300 ms\n",
    ));
    let (f, t) = last_wrench(&r.trace);
    println!("residual: force {f:?} N, torque {t:?} Nm");
    // force: (2 - 1.8) kg * 9.81 m/s^2 up
    assert!((f[2] - 0.2 * 9.81).abs() < 1e-6, "{f:?}");
    // torque at home (tool z along +x of base): true 2 kg with its centre
    // 120 mm behind the tip, (0, 2.3544, 0) Nm, less the declared 1.8 kg
    // 100 mm behind it, (0, 1.8 * 9.81 * 0.1, 0) = (0, 1.7658, 0) Nm
    assert!((t[1] - (2.3544 - 1.7658)).abs() < 0.01, "{t:?}");
}

/// The force at the sample nearest time `t` (s).
fn force_at(trace: &Trace, t: f64) -> [f64; 3] {
    trace
        .wrench
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .expect("samples")
        .force
}

#[test]
fn zero_removes_the_bias_in_the_sensor_frame() {
    let bias = ", bias: (0.8 N, -0.5 N, 1.2 N), torque_bias: (0.05 Nm, 0 Nm, -0.03 Nm)";
    let body = format!(
        "{DOWN}move ptp to home\nwait 200 ms\nprint(\"before\", force.x, force.y, force.z)\nzero ft\nwait 100 ms\nprint(\"after\", force.x, force.y, force.z)\nmove ptp to down\nwait 300 ms\n"
    );
    let r = run(&program("", bias, &body));
    assert_eq!(r.error, None, "{}", r.printed);
    print!("{}", r.printed);
    // before: the bias, in base (home: the tool's z along +x of base)
    // the sensor was on before the run: it reads the bias from the start,
    // the tool's z along +x of base, its x along -z
    let before = force_at(&r.trace, 0.0);
    let bias_in_base = [1.2, -0.5, -0.8];
    assert!(
        before
            .iter()
            .zip(&bias_in_base)
            .all(|(v, b)| (v - b).abs() < 1e-3),
        "{before:?}"
    );
    let zero = r
        .trace
        .events
        .iter()
        .find(|e| e.text.starts_with("zero ft: tare"))
        .expect("an event of the tare");
    println!("{} at t = {}", zero.text, zero.t);
    let after = force_at(&r.trace, zero.t + 0.05);
    assert!(after.iter().all(|v| v.abs() < 1e-9), "{after:?}");
    // the wrist turned: the tare turned with it, the bias is still gone but
    // for the difference between the measured orientation and the true one
    // (the gears' deflection), well under a millinewton per newton of bias
    let (f, t) = last_wrench(&r.trace);
    println!("pointing down after the tare: force {f:?} N, torque {t:?} Nm");
    assert!(f.iter().chain(&t).all(|v| v.abs() < 2e-3), "{f:?} {t:?}");
}

#[test]
fn drift_grows_at_its_rate() {
    let drift = ", drift: (0 N/s, 0 N/s, 0.05 N/s)";
    let r = run(&program("", drift, "move ptp to home\nwait 2 s\n"));
    // at home the sensor's z is +x of base; the samples come every 7 ms
    let sample = |t: f64| {
        let w = r
            .trace
            .wrench
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .expect("samples");
        (w.t, w.force)
    };
    let ((ta, a), (tb, b)) = (sample(1.0), sample(2.0));
    let rate = (b[0] - a[0]) / (tb - ta);
    println!("drift: {a:?} at {ta} s, {b:?} at {tb} s: {rate} N/s");
    assert!((rate - 0.05).abs() < 1e-6, "{rate}");
    assert!(a[1].abs() < 1e-9 && a[2].abs() < 1e-3);
}

fn pressing(zero: &str) -> String {
    let body = format!(
        "world {{\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}}\n\
         frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)\n\
         move ptp to home\nmove ptp to surface * trans(0 mm, 0 mm, -3 mm)\n\
         move lin to surface * trans(0 mm, 0 mm, 2 mm) speed 5 mm/s\nwait 200 ms\n\
         print(\"pressing\", force.z)\n{zero}\nwait 100 ms\nprint(\"after\", force.z)\n"
    );
    program("", "", &body)
}

#[test]
fn zero_is_refused_in_contact_unless_forced() {
    let refused = run(&pressing("zero ft over 200 ms"));
    print!("{}", refused.printed);
    let (message, _) = refused.error.expect("zero refused");
    println!("{message}");
    assert!(
        message.contains("refused") && message.contains("contact"),
        "{message}"
    );
    assert!(refused
        .trace
        .events
        .iter()
        .any(|e| e.text.starts_with("error: `zero ft` refused")));

    let forced = run(&pressing("zero ft over 200 ms forced"));
    print!("{}", forced.printed);
    assert_eq!(forced.error, None);
    let tare = forced
        .trace
        .events
        .iter()
        .find(|e| e.text.starts_with("zero ft: tare"))
        .expect("the tare's event");
    println!("{}", tare.text);
    assert!(tare.text.ends_with(", forced"));
    let (f, _) = last_wrench(&forced.trace);
    assert!(f.iter().all(|v| v.abs() < 0.05), "{f:?}");
}

/// A window beyond a minute (here one that would overflow a cycle count) is
/// a clear runtime error, not a panic or a false "no sample".
#[test]
fn zero_over_an_absurd_window_is_refused() {
    let r = run(&program(
        "",
        "",
        "let w = 1e20 s\nmove ptp to home\nzero ft over w\n",
    ));
    let (message, _) = r.error.expect("refused");
    assert!(
        message.contains("must be positive and at most 60 s"),
        "{message}"
    );
}

#[test]
fn zero_is_refused_when_the_force_is_not_steady() {
    // the tool runs into the table during the window: the mean stays under
    // the threshold of 4 N, the spread does not
    let body = "world {\n    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m)\n}\n\
        frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)\n\
        task approach in surface { z: velocity(20 mm/s) }\n\
        move ptp to home\nmove ptp to surface * trans(0 mm, 0 mm, -1 mm)\n\
        with approach {\n    zero ft over 200 ms\n}\n";
    let r = run(&program("", ", contact_threshold: 4 N", body));
    let (message, _) = r.error.expect("refused");
    println!("{message}");
    assert!(message.contains("the force varies by"), "{message}");
    // the robot was halted: the correction ends at rest
    let last = r.trace.axes.last().expect("cycles");
    let before = &r.trace.axes[r.trace.axes.len() - 2];
    assert!((last.p_cor[2] - before.p_cor[2]).abs() < 1e-12, "{last:?}");
}

#[test]
fn a_turning_wrist_shows_the_sensors_lag_against_the_compensation() {
    let declared = ", tool_mass: 2 kg, tool_com: (0 mm, 0 mm, 80 mm)";
    let body = format!("{DOWN}move ptp to home\nwait 100 ms\nmove ptp to down\nwait 300 ms\n");
    let r = run(&program(TRUE_LOAD, declared, &body));
    assert_eq!(r.error, None);
    let norm = |f: &[f64; 3]| (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    let peak = r
        .trace
        .wrench
        .iter()
        .map(|w| norm(&w.force))
        .fold(0.0, f64::max);
    let (f, _) = last_wrench(&r.trace);
    println!(
        "peak residual while the wrist turns {peak} N, at rest {} N",
        norm(&f)
    );
    // the weight read 18 ms late (10 ms dead time, 1/120 s lag) against the
    // orientation now: about omega * 18 ms * 19.6 N while it turns
    assert!(peak > 0.05 && peak < 2.0, "{peak}");
    assert!(norm(&f) < 0.05, "{f:?}");
}

#[test]
fn a_computed_negative_tool_mass_stops_the_run() {
    let program = format!(
        "{ARM}robot = manutec_r2(cycle: 2 ms)\nlet m = 1 kg\nm = m - 3 kg\n{SENSOR}, tool_mass: m)\nmove ptp to home\n"
    );
    let r = run(&program);
    let (message, _) = r.error.expect("refused");
    // the table's rule, in the words the checker gives a constant
    assert!(
        message.contains("`tool_mass` must be 0 or more, not -2 kg"),
        "{message}"
    );
    assert!(r.trace.axes.is_empty(), "the robot never moved");
}

#[test]
fn the_declared_tool_load_can_change_while_the_program_runs() {
    let declared = ", tool_mass: 2 kg, tool_com: (0 mm, 0 mm, 80 mm)";
    let body = "move ptp to home\nwait 100 ms\nassert(abs(force.z) < 0.01 N)\n\
        ft.tool_mass = 1.8 kg\nwait 50 ms\nprint(force.z)\nassert(abs(force.z - 1.962 N) < 0.001 N)\n\
        ft.tool_com = (0 mm, 0 mm, 100 mm)\nft.contact_threshold = 3 N\nzero ft\n";
    let r = run(&program(TRUE_LOAD, declared, body));
    assert_eq!(r.error, None, "{}", r.printed);
    let events: Vec<&str> = r.trace.events.iter().map(|e| e.text.as_str()).collect();
    assert!(events.contains(&"ft.tool_mass = 1.8 kg"), "{events:?}");
    assert!(
        events.iter().any(|e| e.starts_with("ft.tool_com = ")),
        "{events:?}"
    );
    // the residual of 1.96 N is under the raised threshold: the tare takes it
    assert!(
        events.iter().any(|e| e.starts_with("zero ft: tare")),
        "{events:?}"
    );
}
