//! `fprog::tune` on the decoupled plant: the suggested controller, pasted
//! into a program and run on each margin case (a contact K× as stiff, a
//! servo S× as fast), meets the overshoot and rise time it predicted; its
//! nominal rise time is within 10 % of the best a brute-force sweep of c
//! and a_max finds among the controllers that keep every margin (with the
//! tuner's reserve for the sensor's phase, [`tune::RESERVE`]).

use crate::common;

use fprog::tune::{self, Case, Goal, Plant, Request, NOMINAL};

/// A plant other than the paper's: omega_r 40/s, zeta_r 0.8, a 5 ms sensor
/// with 8 ms dead time and 150/s bandwidth, a 3000 N/m contact.
fn request() -> Request {
    Request {
        plant: Plant {
            stiffness: 3000.0,
            sensor_delay: 0.008,
            sensor_bandwidth: Some(150.0),
            sensor_period: 0.005,
            servo_omega: 40.0,
            servo_zeta: 0.8,
            cycle: 0.002,
        },
        goal: Goal::Force,
        step: 5.0,
        margin_stiffness: 2.0,
        margin_servo: 0.5,
        max_overshoot: 0.02,
    }
}

/// Runs the pasted line on `case` as a program: z at rest on the spring at
/// 0 N, then the set point steps to 5 N; the force per cycle from the step.
fn run_case(line: &str, case: Case, seconds: f64) -> Vec<f64> {
    let p = request().plant;
    let at_rest = line.replacen("force(5 N", "force(0 N", 1);
    let program = format!(
        "robot = decoupled(omega: {omega}/s, zeta: {zeta}, cycle: 2 ms)\n\
         sensor ft = force_torque(period: 5 ms, delay: 8 ms, bandwidth: 150/s)\n\
         world {{ spring(axis: z, at: 0 mm, stiffness: {k} N/m) }}\n\
         task press in base {{ z: {at_rest} }}\n\
         with press {{\n    press.z.setpoint = 5 N\n    wait {ms} ms\n}}\n",
        omega = p.servo_omega * case.servo_factor,
        zeta = p.servo_zeta,
        k = p.stiffness * case.stiffness_factor,
        ms = (seconds * 1e3).round(),
    );
    let (trace, _) = common::run_ok(&program);
    trace
        .axes
        .iter()
        .skip_while(|r| r.f_des[2] != 5.0)
        .map(|r| r.f_act[2])
        .collect()
}

#[test]
fn the_suggested_controller_meets_its_margins_run_as_a_program() {
    let r = request();
    let t = tune::tune(&r).expect("a controller");
    let line = tune::line(&r.plant, r.goal, r.step, &t);
    println!("{line}\n{t:?}");
    assert!(
        line.starts_with("force(5 N, stiffness: 3000 N/m, c: "),
        "{line}"
    );
    let mut all = vec![(NOMINAL, t.nominal)];
    all.extend(t.margins.iter().copied());
    assert_eq!(all.len(), 4);
    for (case, predicted) in all {
        let y = run_case(&line, case, 9.0);
        let got = tune::figures(&y, 0.002, Some(5.0));
        println!("{case:?}: predicted {predicted:?}, ran {got:?}");
        assert!(got.overshoot <= 0.02 + 1e-9, "{case:?}: {got:?}");
        assert!(
            (got.overshoot - predicted.overshoot).abs() < 2e-3,
            "{case:?}: ran {got:?}, predicted {predicted:?}"
        );
        let (rise, predicted_rise) = (got.rise_time.unwrap(), predicted.rise_time.unwrap());
        assert!(
            (rise - predicted_rise).abs() <= 0.01 * predicted_rise + 0.005,
            "{case:?}: rise {rise} s, predicted {predicted_rise} s"
        );
    }
}

#[test]
fn the_nominal_rise_is_within_10_percent_of_a_brute_force_sweep() {
    let r = request();
    let t = tune::tune(&r).expect("a controller");
    let cases = tune::cases(&r);
    let mut best = f64::INFINITY;
    let geometric =
        |lo: f64, hi: f64, n: usize, i: usize| lo * (hi / lo).powf(i as f64 / (n - 1) as f64);
    for i in 0..24 {
        let c = geometric(2.0, 340.0, 24, i);
        for j in 0..24 {
            let a = geometric(0.01, 100.0, 24, j);
            let keeps = cases.iter().all(|case| {
                let m = tune::simulate(&r, *case, c, a).unwrap();
                m.overshoot <= 0.02 * tune::RESERVE && m.rise_time.is_some()
            });
            if !keeps {
                continue;
            }
            let n = tune::simulate(&r, NOMINAL, c, a).unwrap();
            if n.overshoot <= 0.02 * tune::RESERVE {
                if let Some(rise) = n.rise_time {
                    best = best.min(rise);
                }
            }
        }
    }
    let rise = t.nominal.rise_time.unwrap();
    println!(
        "tuned c {} a_max {}: rise {rise} s; sweep's best {best} s",
        t.c, t.a_max
    );
    assert!(best.is_finite(), "the sweep found no controller");
    assert!(rise <= 1.10 * best, "tuned {rise} s, sweep {best} s");
}

fn fprog(args: &[&std::ffi::OsStr]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args(args)
        .output()
        .expect("fprog runs")
}

/// `fprog identify --json`, `fprog tune --from --json` and `fprog trace
/// diff` on the command line, with their keys and exit statuses.
#[test]
fn identify_tune_and_diff_on_the_command_line() {
    let dir = std::env::temp_dir().join(format!("fprog-tuning-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("test_movement.fprog");
    std::fs::write(
        &program,
        "use std.identify\n\
         robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n\
         sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, noise: 0.02 N)\n\
         world { spring(axis: z, at: 3 mm, stiffness: 2260 N/m) }\n\
         move lin to trans(0 mm, 0 mm, 2 mm) speed 10 mm/s\n\
         test_movement(trans(0 mm, 0 mm, 3 mm), 1 mm, 10 mm/s)\n",
    )
    .unwrap();
    let trace = dir.join("test_movement.mcap");
    let run = fprog(&[
        "run".as_ref(),
        program.as_os_str(),
        "--trace".as_ref(),
        trace.as_os_str(),
    ]);
    assert!(run.status.success(), "{run:?}");
    let id = fprog(&["identify".as_ref(), trace.as_os_str(), "--json".as_ref()]);
    assert!(id.status.success(), "{id:?}");
    let json: serde_json::Value = serde_json::from_slice(&id.stdout).expect("json");
    for key in [
        "axis",
        "stiffness",
        "sensor_delay",
        "sensor_bandwidth",
        "servo_omega",
        "servo_zeta",
        "residual",
    ] {
        assert!(json.get(key).is_some(), "no {key} in {json}");
    }
    assert_eq!(json["axis"], "z");
    let ident = dir.join("ident.json");
    std::fs::write(&ident, &id.stdout).unwrap();
    let tuned = fprog(&[
        "tune".as_ref(),
        "--from".as_ref(),
        ident.as_os_str(),
        "--json".as_ref(),
    ]);
    assert!(tuned.status.success(), "{tuned:?}");
    let t: serde_json::Value = serde_json::from_slice(&tuned.stdout).expect("json");
    for key in ["c", "a_max", "rise_time", "overshoot", "margins"] {
        assert!(t.get(key).is_some(), "no {key} in {t}");
    }
    let margins = t["margins"].as_array().expect("margins");
    assert_eq!(margins.len(), 3);
    for m in margins {
        assert!(m["overshoot"].as_f64().unwrap() <= 0.02, "{m}");
        assert!(m.get("stiffness_factor").is_some() && m.get("servo_factor").is_some());
    }
    let text = fprog(&["tune".as_ref(), trace.as_os_str()]);
    let out = String::from_utf8_lossy(&text.stdout);
    assert!(out.starts_with("force(5 N, stiffness: "), "{out}");
    assert!(
        out.contains("sensor_delay: ") && out.contains("contact 2x as stiff"),
        "{out}"
    );
    // a trace with no contact is refused, saying so
    let still = dir.join("still.fprog");
    std::fs::write(
        &still,
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n\
         sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s)\n\
         move lin to trans(0 mm, 0 mm, 5 mm) speed 10 mm/s\n",
    )
    .unwrap();
    let still_trace = dir.join("still.mcap");
    let run = fprog(&[
        "run".as_ref(),
        still.as_os_str(),
        "--trace".as_ref(),
        still_trace.as_os_str(),
    ]);
    assert!(run.status.success());
    let refused = fprog(&["identify".as_ref(), still_trace.as_os_str()]);
    assert_eq!(refused.status.code(), Some(1));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        err.contains("no usable test movement") && err.contains("no contact"),
        "{err}"
    );
    // diff: a trace against itself is the same to the bit; against another
    // seed of the noise it differs, first and largest per signal
    let same = fprog(&[
        "trace".as_ref(),
        "diff".as_ref(),
        trace.as_os_str(),
        trace.as_os_str(),
        "--exact".as_ref(),
    ]);
    assert!(same.status.success(), "{same:?}");
    assert!(String::from_utf8_lossy(&same.stdout).starts_with("same exactly"));
    let other = dir.join("other.mcap");
    let run = fprog(&[
        "run".as_ref(),
        program.as_os_str(),
        "--trace".as_ref(),
        other.as_os_str(),
        "--seed".as_ref(),
        "2".as_ref(),
    ]);
    assert!(run.status.success());
    let differ = fprog(&[
        "trace".as_ref(),
        "diff".as_ref(),
        other.as_os_str(),
        trace.as_os_str(),
    ]);
    assert_eq!(differ.status.code(), Some(1), "{differ:?}");
    let out = String::from_utf8_lossy(&differ.stdout);
    assert!(
        out.contains("/fprog/wrench force.z") && out.contains("first") && out.contains("largest"),
        "{out}"
    );
    assert!(
        !out.contains("/fprog/axes p_pln.z"),
        "the plan does not depend on the noise: {out}"
    );
    // the summary says what differs, and times are to the nanosecond
    // (they read "differ within tolerance" and "t = 0.10200000000000001 s")
    assert!(out.contains("\ndiffer (beyond tolerance): "), "{out}");
    let times = out
        .split("t = ")
        .skip(1)
        .filter_map(|rest| rest.split(' ').next());
    for t in times {
        assert!(t.len() <= 11, "{t} in {out}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The identification of the paper's plant, as `fprog identify --json`
/// writes it.
fn identification() -> serde_json::Value {
    serde_json::json!({
        "axis": "z", "stiffness": 2260.0, "sensor_delay": 0.01,
        "sensor_bandwidth": 120.0, "servo_omega": 50.0, "servo_zeta": 0.75,
        "residual": 0.02, "cycle": 0.002, "sensor_period": 0.007,
    })
}

/// `tune --from` holds each figure of the identification to the range the
/// language holds the same quantity to, naming the key and its value in
/// short; before, a cycle of 0 or 1e-300 s or a sensor period of 0 was
/// taken (and rounded to 0.5 ms), and 1e300 s was printed in 301 digits.
#[test]
fn tune_from_refuses_an_impossible_identification() {
    use fprog::ident::Identification;
    let base = identification();
    let id = Identification::from_json(&base).expect("a possible identification");
    assert_eq!((id.cycle, id.sensor_period), (0.002, 0.007));
    let with = |key: &str, value: serde_json::Value| {
        let mut v = base.clone();
        v[key] = value;
        Identification::from_json(&v).map(|_| ()).unwrap_err()
    };
    let cycle = "`cycle` must be a whole number of microseconds from 100 us to 100 ms";
    assert_eq!(with("cycle", 0.into()), format!("{cycle}, not 0 s"));
    assert_eq!(
        with("cycle", 1e-300.into()),
        format!("{cycle}, not 1e-300 s")
    );
    assert_eq!(with("cycle", 1e300.into()), format!("{cycle}, not 1e300 s"));
    assert_eq!(
        with("cycle", 0.0020005.into()),
        format!("{cycle}, not 0.0020005 s")
    );
    assert_eq!(
        with("sensor_period", 0.into()),
        "`sensor_period` must be from 100 us to 1 s (a sensor sampled at least once a second), not 0 s"
    );
    assert_eq!(
        with("sensor_delay", 5.into()),
        "`sensor_delay` must be from 0 to 1 s (the longest a sensor may lag), not 5 s"
    );
    assert_eq!(
        with("stiffness", (-1e300).into()),
        "`stiffness` must be greater than 0, not -1e300 N/m"
    );
    assert_eq!(
        with("servo_zeta", 0.into()),
        "`servo_zeta` must be greater than 0, not 0"
    );
    assert!(with("cycle", "2 ms".into()).contains("`cycle` of the identification must be a number"));
    // on the command line: refused, no controller suggested
    let dir = std::env::temp_dir().join(format!("fprog-tuning-from-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("zero-cycle.json");
    let mut zero = base.clone();
    zero["cycle"] = 0.into();
    std::fs::write(&file, zero.to_string()).unwrap();
    let out = fprog(&["tune".as_ref(), "--from".as_ref(), file.as_os_str()]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    assert!(out.stdout.is_empty(), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(&format!("{cycle}, not 0 s")), "{stderr}");
}

/// `tune --from` says what it raised to the least it takes, refuses a
/// plant that overflows as bad input (exit 2, its figure as given), and an
/// `--axis` that is no axis as such. Before: a bandwidth of 1e-300/s was
/// tuned as 1/s without a word, a servo omega of 1e308/s was reported as
/// "omega of inf" with the exit of a runtime error (3), and `--axis q`
/// said the file "identifies axis z, not q".
#[test]
fn tune_from_says_what_it_raised_and_refuses_what_overflows() {
    let base = identification();
    let dir = std::env::temp_dir().join(format!("fprog-tuning-floors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tune = |key: &str, value: f64, extra: &[&str]| {
        let mut v = base.clone();
        v[key] = value.into();
        let file = dir.join(format!("{key}.json"));
        std::fs::write(&file, v.to_string()).unwrap();
        let mut args: Vec<&std::ffi::OsStr> =
            vec!["tune".as_ref(), "--from".as_ref(), file.as_os_str()];
        args.extend(extra.iter().map(std::ffi::OsStr::new));
        let out = fprog(&args);
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
            String::from_utf8_lossy(&out.stdout).to_string(),
        )
    };
    let (code, stderr, stdout) = tune("sensor_bandwidth", 1e-300, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("note: tuned for a sensor bandwidth of 1/s, the least the tuning takes; the identification's is 1e-300/s"), "{stderr}");
    assert!(stdout.contains("sensor_bandwidth: 1/s"), "{stdout}");
    let (code, stderr, stdout) = tune("servo_omega", 1e308, &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("the robot's omega of 1e308 /s"), "{stderr}");
    assert!(stdout.is_empty(), "{stdout}");
    let (code, stderr, _) = tune("stiffness", 2260.0, &["--axis", "q"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("--axis: `q` is no axis; give one of x, y, z, rx, ry, rz"),
        "{stderr}"
    );
}
