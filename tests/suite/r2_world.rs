//! The simulated world on the Manutec r2: the grinding vibration of a plane
//! (`plane(..., vibration: A, frequency: f)`) shows in the spectrum of the
//! measured normal force in contact, on top of the sensor's random process
//! noise, and is absent without it; a progressive (Hertz-like) plane holds
//! the force set point.

use fprog::control::ModeKind;
use fprog::trace::Trace;

const Z: usize = 2;

/// Checks and runs a program; panics with its output on a failure.
fn run(program: &str) -> Trace {
    crate::common::run_ok(program).0
}

/// The grinding press of the spec's example on a plane with this extra text
/// in its declaration, held for 5 s in force control at 10 N.
fn grinding(plane_extra: &str) -> String {
    format!(
        "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, noise: 1.5 N)
world {{
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m{plane_extra})
}}
frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)
task grind in tool {{
    z: force(10 N, stiffness: 12000 N/m, c: 20/s, a_max: 1 m/s^2)
}}
move ptp to home
move ptp to surface * trans(0 mm, 0 mm, -5 mm)
move lin to surface * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s until force.z < -2 N
with grind {{
    wait 5 s
}}
"
    )
}

/// The measured normal force in force control after 1 s of settling: (t, f).
fn settled_force(trace: &Trace) -> Vec<(f64, f64)> {
    let first = trace
        .axes
        .iter()
        .find(|r| r.mode[Z] == ModeKind::Force)
        .expect("a force-controlled stretch")
        .t;
    trace
        .axes
        .iter()
        .filter(|r| r.mode[Z] == ModeKind::Force && r.t >= first + 1.0)
        .map(|r| (r.t, r.f_act[Z]))
        .collect()
}

/// Amplitude of the component at `frequency` (Hz) of the samples minus
/// their mean: 2/N |sum x_k exp(-i 2 pi f t_k)| (a single DFT bin).
fn amplitude(samples: &[(f64, f64)], frequency: f64) -> f64 {
    let n = samples.len() as f64;
    let mean = samples.iter().map(|(_, x)| x).sum::<f64>() / n;
    let w = std::f64::consts::TAU * frequency;
    let (re, im) = samples.iter().fold((0.0, 0.0), |(re, im), (t, x)| {
        (
            re + (x - mean) * (w * t).cos(),
            im - (x - mean) * (w * t).sin(),
        )
    });
    2.0 / n * (re * re + im * im).sqrt()
}

/// Off-frequency bins: every 0.5 Hz from 20 to 60 Hz at least 3 Hz from 40 Hz.
fn off_bins() -> Vec<f64> {
    (40..=120)
        .map(|k| k as f64 * 0.5)
        .filter(|f| (f - 40.0).abs() >= 3.0)
        .collect()
}

#[test]
fn grinding_vibration_shows_at_its_frequency_in_the_measured_force() {
    let with = settled_force(&run(&grinding(", vibration: 2 N, frequency: 40 Hz")));
    let without = settled_force(&run(&grinding("")));
    assert!(with.len() > 1900, "{} samples", with.len());
    let peak = amplitude(&with, 40.0);
    let quiet = amplitude(&without, 40.0);
    let off: Vec<f64> = off_bins().iter().map(|f| amplitude(&with, *f)).collect();
    let off_mean = off.iter().sum::<f64>() / off.len() as f64;
    let off_max = off.iter().cloned().fold(0.0, f64::max);
    // The closed form of what the sensor passes at 40 Hz: the first-order
    // bandwidth 1/|1 + j w / a_s| = 0.429, times the 7 ms hold's
    // sin(pi f T)/(pi f T) = 0.875: 2 N * 0.375 = 0.75 N; the slow force
    // loop (c = 20/s) and the stiff arm hardly respond at 40 Hz.
    let w = std::f64::consts::TAU * 40.0;
    let hold = (std::f64::consts::PI * 40.0 * 0.007).sin() / (std::f64::consts::PI * 40.0 * 0.007);
    let expected = 2.0 / (1.0 + (w / 120.0).powi(2)).sqrt() * hold;
    println!(
        "40 Hz: {peak:.3} N with vibration (closed form {expected:.3} N), {quiet:.3} N without; \
         off-frequency bins 20-60 Hz: mean {off_mean:.3} N, max {off_max:.3} N"
    );
    assert!(
        (peak - expected).abs() < 0.25 * expected,
        "peak {peak} N, closed form {expected} N"
    );
    // the random noise (1.5 N per sample) spreads over every bin; the
    // vibration stands out of it
    assert!(
        peak > 5.0 * off_mean,
        "peak {peak} N, off-frequency mean {off_mean} N"
    );
    assert!(
        peak > 2.0 * off_max,
        "peak {peak} N, off-frequency max {off_max} N"
    );
    assert!(quiet < 0.2 * peak, "without vibration {quiet} N at 40 Hz");
    // the vibration has a zero mean: the force loop still holds 10 N
    let mean = with.iter().map(|(_, f)| f).sum::<f64>() / with.len() as f64;
    assert!((mean - 10.0).abs() < 0.3, "mean {mean} N");
}

#[test]
fn a_progressive_plane_holds_the_set_point() {
    // Hertz-like: 1.5, 2260 N/m secant stiffness at 2 mm (4.52 N there);
    // at 10 N the depth is 2 mm * (10 / 4.52)^(1/1.5) = 3.39 mm and the
    // tangent stiffness n k (d / d0)^(n - 1) = 1.5 * 2260 * 1.30 = 4413 N/m.
    let program = grinding(", exponent: 1.5, reference_depth: 2 mm")
        .replace(
            "stiffness: 12000 N/m, c: 20/s",
            "stiffness: 4400 N/m, c: 20/s",
        )
        .replace(
            "stiffness: 12000 N/m, exponent",
            "stiffness: 2260 N/m, exponent",
        )
        + "print(\"tip_z_mm\", pos.z / 1 mm)\n";
    let (trace, text) = crate::common::run_ok(&program);
    let settled = settled_force(&trace);
    let mean = settled.iter().map(|(_, f)| f).sum::<f64>() / settled.len() as f64;
    let depth_mm = 2.0 * (10.0f64 / 4.52).powf(1.0 / 1.5);
    let tip_z_mm: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("tip_z_mm "))
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or_else(|| panic!("no tip height printed:\n{text}"));
    let depth = 400.0 - tip_z_mm;
    println!(
        "progressive plane: mean {mean:.3} N, depth {depth:.3} mm (closed form {depth_mm:.3} mm)"
    );
    assert!((mean - 10.0).abs() < 0.3, "mean {mean} N");
    // the pose is read once, after the task, with 1.5 N of sensor noise on
    // the force the loop holds: 0.4 N of the tangent stiffness 4413 N/m is
    // 0.09 mm
    assert!(
        (depth - depth_mm).abs() < 0.1,
        "depth {depth} mm, closed form {depth_mm} mm"
    );
}

/// Values the checker cannot see (computed while running) are checked when
/// they reach the world: the run stops with a diagnostic, no NaN is made.
#[test]
fn computed_law_parameters_out_of_range_stop_the_run() {
    let cases = [
        (
            "world.table.exponent = 0.5 + time / 1 s",
            "`exponent` must be from 1 (linear) to 4, not 0.5",
        ),
        (
            "world.table.reference_depth = time * 0 mm/s",
            "`reference_depth` must be greater than 0, not 0 mm",
        ),
        (
            "world.table.vibration = -1 N - time * 1 N/s",
            "`vibration` must be from 0 to 10 kN, not -1 N",
        ),
        (
            "world.table.friction = -0.5 - time / 1 s",
            "`friction` must be from 0 to 10, not -0.5",
        ),
        // past what the arm's simulation can take: 1e300 once threw the
        // arm into a joint limit in one step, the error blaming the joint
        (
            "world.table.friction = 1e300 + time / 1 s",
            "`friction` must be from 0 to 10, not 1e300",
        ),
        (
            "world.table.vibration = 2e4 N + time * 1 N/s",
            "`vibration` must be from 0 to 10 kN, not 20000 N",
        ),
        (
            "world.table.frequency = 5000 Hz + time / 1 s^2",
            "`frequency` must be from 0 to 1000 Hz (the simulated arm samples it at 4000 Hz), not 5000/s",
        ),
    ];
    for (line, message) in cases {
        let program = format!(
            "robot = manutec_r2(cycle: 2 ms)
world {{
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 2260 N/m)
}}
{line}
"
        );
        let (_, got, _) = crate::common::run_failing(&program);
        assert!(got.contains(message), "{line}: {got}");
    }
}

/// A surface's friction, vibration and frequency past what the simulated
/// arm can take are refused before the run, in the table's words: a
/// friction of 1e300 or a vibration of 1e300 N once passed the checker and
/// threw the arm into joint 1's limit in one step ("joint 1 reached its
/// limit"), naming neither the contact nor the value.
#[test]
fn a_surface_past_what_the_arm_can_take_is_refused_before_the_run() {
    use fprog::check::{check_source, Options};
    let cases = [
        ("friction: 1e300", "`friction` must be from 0 to 10"),
        ("friction: 10.5", "`friction` must be from 0 to 10"),
        (
            "vibration: 1e300 N, frequency: 40 Hz",
            "`vibration` must be from 0 to 10 kN",
        ),
        (
            "vibration: 2 N, frequency: 1e300 Hz",
            "`frequency` must be from 0 to 1000 Hz",
        ),
    ];
    for (extra, message) in cases {
        let program = format!(
            "robot = manutec_r2(cycle: 2 ms)
world {{
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m, {extra})
}}
"
        );
        let errors = crate::common::rejected_messages(&program);
        assert!(
            errors.iter().any(|e| e.starts_with(message)),
            "{extra}: {errors:?}"
        );
    }
    // the edges are allowed
    let edges = "robot = manutec_r2(cycle: 2 ms)
world {
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m, friction: 10, vibration: 10000 N, frequency: 1000 Hz)
}
";
    assert!(check_source("test.fprog", edges, &Options::default()).is_ok());
}

/// A plane as stiff as steel on steel (1e7 N/m), the tool held in position
/// 0.01 mm inside it. The contact force follows the tool within each 2 ms
/// cycle (it is taken at every 0.25 ms sub-step of the arm's dynamics), so
/// the contact holds; held over the cycle instead, the tool bounced off and
/// back, the force swinging between 0 and 5387 N.
#[test]
fn a_stiff_plane_held_in_position_keeps_contact() {
    let trace = run("use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
world { table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 1e7 N/m) }
frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)
// position control, its max_force above the transients of 1e7 N/m
task hold in base { z: position(max_force: 5000 N) }
move ptp to home
with hold {
    move ptp to surface * trans(0 mm, 0 mm, -1 mm)
    move lin to surface * trans(0 mm, 0 mm, 0.01 mm) speed 1 mm/s
    wait 1 s
}
");
    let end = trace.axes.last().expect("cycles").t;
    // the tool presses down: the force on the world is -z in base
    let pressing = |from: f64| -> Vec<f64> {
        trace
            .axes
            .iter()
            .filter(|a| a.t >= end - from)
            .map(|a| -a.f_act[Z])
            .collect()
    };
    let last_second = pressing(1.0);
    let least = last_second.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(least > 50.0, "contact lost or nearly: {least} N");
    let last_half = pressing(0.5);
    let (low, high) = last_half
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), f| {
            (l.min(*f), h.max(*f))
        });
    let mean = last_half.iter().sum::<f64>() / last_half.len() as f64;
    println!(
        "1e7 N/m held: {low:.1} .. {high:.1} N over the last 0.5 s, at least {least:.1} N over 1 s"
    );
    assert!(
        high - low < 0.1 * mean,
        "the force swings {low} .. {high} N around {mean} N"
    );
}

/// A contact stiffer than the r2's sub-steps resolve (a 1e11 N/m table,
/// where they follow about 2e8 N/m) stops the arm before it touches, with
/// a message naming the object and the figures, instead of the following
/// error or joint limit its diverging simulation used to report; an
/// unnamed object is named by its place in the world.
#[test]
fn a_contact_too_stiff_to_simulate_stops_the_arm_before_it_touches() {
    let program = |world: &str| {
        format!(
            "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
world {{ {world} }}
frame surface = base * trans(600 mm, 0 mm, 400 mm) * rot_x(180 deg)
move ptp to home
move ptp to surface * trans(0 mm, 0 mm, -5 mm)
move lin to surface * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s
"
        )
    };
    let table =
        "table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 1e11 N/m)";
    let (trace, message, line) = crate::common::run_failing(&program(table));
    assert_eq!(line, 7, "{message}");
    assert!(
        message
            .contains("the contact with `table` is too stiff for the simulated arm: 1.000e11 N/m"),
        "{message}"
    );
    let limit: f64 = message
        .split("resolves at most ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|figure| figure.parse().ok())
        .unwrap_or_else(|| panic!("{message}"));
    assert!((1e8..4e8).contains(&limit), "{message}");
    // it never pressed: the stop came before the contact
    let pressed = trace
        .axes
        .iter()
        .map(|a| a.f_act[Z].abs())
        .fold(0.0, f64::max);
    assert!(pressed < 1.0, "{pressed} N");
    let spring = "spring(axis: z, at: 400 mm, stiffness: 1e12 N/m)";
    let (_, message, _) = crate::common::run_failing(&program(spring));
    assert!(
        message.contains("the contact with the world's object 1 is too stiff"),
        "{message}"
    );
}
