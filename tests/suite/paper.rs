//! The controller core on the decoupled plant, held to the paper's closed
//! forms (eq. 16, 17, 18, 25) and cross-checked against the figures of an
//! independent implementation (listed in `docs/paper.md`).
//!
//! Every closed form here is computed independently of the core: the
//! position loop's response from the continuous step response sampled at the
//! cycle instants (not from the matrix exponential the plant uses), the
//! filters from their transfer functions.

use fprog::control::{
    AxisDefaults, Contact, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, TaskCore,
};
use fprog::runtime::Lockstep;
use fprog::sim::target::Sim;
use fprog::sim::world::{ContactLaw, Object, Shape, World};
use fprog::spec::{self, ForceSensorSpec, RobotConfig};
use fprog::target::Simulation;
use fprog::trace::AxesRecord;

const T: f64 = 0.002;
const Z: usize = 2;

/// One z axis against a spring at 0, on the decoupled plant.
struct Setup {
    omega: f64,
    zeta: f64,
    stiffness: f64,
    sensor: Option<ForceSensorSpec>,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            omega: 50.0,
            zeta: 0.75,
            stiffness: 1000.0,
            sensor: None,
        }
    }
}

fn defaults(setup: &Setup) -> AxisDefaults {
    AxisDefaults {
        // the decoupled robot's defaults: the paper's ideal plant, whose
        // limits lie beyond what its figures reach (the PD kick of Fig. 3
        // is 1.1 mm in one cycle)
        v_max: 1.0,
        a_max: 1000.0,
        max_correction: 0.05,
        max_force: 1000.0,
        servo_omega: setup.omega,
        servo_zeta: setup.zeta,
        sensor_delay: setup.sensor.map_or(0.0, |s| s.delay),
        sensor_bandwidth: setup.sensor.and_then(|s| s.bandwidth),
    }
}

fn lockstep(setup: &Setup) -> Lockstep<Sim> {
    let config = spec::Setup {
        robot: RobotConfig::Decoupled {
            omega: setup.omega,
            zeta: setup.zeta,
        },
        cycle: T,
        force_sensor: setup.sensor,
        distance_sensors: vec![],
        world: World {
            objects: vec![Object {
                name: None,
                shape: Shape::Spring {
                    axis: Z,
                    at: 0.0,
                    stiffness: setup.stiffness,
                    law: ContactLaw::LINEAR,
                },
            }],
        },
        seed: 1,
    };
    let d = defaults(setup);
    Lockstep::new(TaskCore::new(T, |_| d), Sim::new(&config).unwrap())
}

fn loop_params(stiffness: f64, c: f64) -> LoopParams {
    LoopParams {
        contact: Contact::Stiffness(stiffness),
        c,
        filter: Filter::Second,
        feedback: Feedback::ServoError,
        servo_omega: 50.0,
        servo_zeta: 0.75,
        sensor_delay: 0.0,
        sensor_bandwidth: None,
        law: Law::Predictive,
    }
}

fn force(f_des: f64, params: LoopParams) -> ControllerSpec {
    ControllerSpec::new(Mode::Force { f_des, params })
}

/// Runs `n` cycles with `spec` on z from rest and returns a record per cycle.
fn run(setup: &Setup, spec: ControllerSpec, n: usize) -> Vec<AxesRecord> {
    let mut ls = lockstep(setup);
    ls.core.switch(Z, &spec).unwrap();
    (0..n)
        .map(|_| {
            ls.cycle().unwrap();
            ls.record()
        })
        .collect()
}

/// Runs `spec` with its set point at 0 for a cycle, then steps the set
/// point to the spec's own, as a program does (`press.z.setpoint = 1 N`),
/// and returns a record per cycle from the step on.
fn run_step(setup: &Setup, spec: ControllerSpec, n: usize) -> Vec<AxesRecord> {
    let mut ls = lockstep(setup);
    let mut at_rest = spec;
    if let Mode::Force { f_des, .. } = &mut at_rest.mode {
        *f_des = 0.0;
    }
    ls.core.switch(Z, &at_rest).unwrap();
    ls.cycle().unwrap();
    ls.core.retune(Z, &spec).unwrap();
    (0..n)
        .map(|_| {
            ls.cycle().unwrap();
            ls.record()
        })
        .collect()
}

/// The sampled unit step response of the continuous G_r(s), eq. 5.
fn servo_step(omega: f64, zeta: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    1.0 - (-zeta * omega * t).exp() * ((wd * t).cos() + zeta * omega / wd * (wd * t).sin())
}

/// G_r(z) (zero-order hold) applied to a sequence, by superposition of
/// sampled step responses: y_n = sum_j (u_j - u_{j-1}) S((n - j) T).
fn servo_response(u: &[f64], omega: f64, zeta: f64) -> Vec<f64> {
    (0..u.len())
        .map(|n| {
            (0..n)
                .map(|j| {
                    let du = u[j] - if j > 0 { u[j - 1] } else { 0.0 };
                    du * servo_step(omega, zeta, (n - j) as f64 * T)
                })
                .sum()
        })
        .collect()
}

/// The filter part of eq. 17: ((1 - a) / (1 - a z^-1))^2 (1 + z^-1) / 2.
fn eq17_filter(r: &[f64], c: f64) -> Vec<f64> {
    let a = (-c * T).exp();
    let lowpass = |x: &[f64]| -> Vec<f64> {
        let mut y = 0.0;
        x.iter()
            .map(|v| {
                y = a * y + (1.0 - a) * v;
                y
            })
            .collect()
    };
    let w = lowpass(&lowpass(r));
    (0..w.len())
        .map(|k| 0.5 * (w[k] + if k > 0 { w[k - 1] } else { 0.0 }))
        .collect()
}

/// Force samples f_n of eq. 17 for a step of `step` N in f_des at n = 0.
fn eq17_force(step: f64, ks: f64, c: f64, n: usize) -> Vec<f64> {
    let p_star = vec![step / ks; n];
    servo_response(&eq17_filter(&p_star, c), 50.0, 0.75)
        .iter()
        .map(|p| ks * p)
        .collect()
}

fn f_act(records: &[AxesRecord]) -> Vec<f64> {
    records.iter().map(|r| r.f_act[Z]).collect()
}

/// (overshoot in %, 10-90 % rise time in s) of a response settling to `final_value`.
fn overshoot_and_rise(y: &[f64], final_value: f64, t0: f64) -> (f64, f64) {
    let peak = y.iter().cloned().fold(f64::MIN, f64::max);
    let first = |level: f64| y.iter().position(|v| *v >= level * final_value).unwrap();
    let rise = (first(0.9) as f64 - first(0.1) as f64) * T;
    let _ = t0;
    (100.0 * (peak - final_value) / final_value, rise)
}

/// Implementation delay: the set point changed before cycle 0 reaches the
/// record of cycle k (the state at t = (k+1) T) as sample k + 1 of eq. 17.
/// That is no pure delay beyond the one sample G_r(z) itself has: the
/// measurement read at the start of a cycle and the set point computed from it
/// are applied in that same cycle.
const DELAY_CYCLES: usize = 0;

#[test]
fn unlimited_second_order_force_response_is_eq_17() {
    let n = 400;
    let records = run(&Setup::default(), force(1.0, loop_params(1000.0, 50.0)), n);
    let expected = eq17_force(1.0, 1000.0, 50.0, n + 1 + DELAY_CYCLES);
    for (k, f) in f_act(&records).iter().enumerate() {
        let e = expected[k + 1 + DELAY_CYCLES];
        assert!(
            (f - e).abs() < 1e-9,
            "cycle {k}: simulated {f} N, eq. 17 {e} N"
        );
    }
    // The response is not trivially zero or one.
    assert!(expected[20] > 0.05 && expected[20] < 0.95);
}

#[test]
fn eq_17_holds_with_the_model_of_eq_19_when_the_model_is_right() {
    let mut p = loop_params(1000.0, 50.0);
    p.feedback = Feedback::Model;
    let records = run(&Setup::default(), force(1.0, p), 300);
    let expected = eq17_force(1.0, 1000.0, 50.0, 302);
    for (k, f) in f_act(&records).iter().enumerate() {
        assert!((f - expected[k + 1]).abs() < 1e-9, "cycle {k}");
    }
}

#[test]
fn predictive_set_point_never_overshoots_and_force_settles_exactly() {
    for filter in [Filter::First, Filter::Second] {
        let mut p = loop_params(1000.0, 50.0);
        p.filter = filter;
        let records = run(&Setup::default(), force(1.0, p), 1000);
        let final_cor = 1.0 / 1000.0;
        let peak = records.iter().map(|r| r.p_des[Z]).fold(f64::MIN, f64::max);
        assert!(
            peak <= final_cor * (1.0 + 1e-9),
            "{filter:?}: p_des peaks at {peak}"
        );
        // monotone: never moves back
        for w in records.windows(2) {
            assert!(
                w[1].p_des[Z] >= w[0].p_des[Z] - 1e-15,
                "{filter:?} at t={}",
                w[1].t
            );
        }
        let last = records.last().unwrap();
        assert!(
            (last.f_act[Z] - 1.0).abs() < 1e-9,
            "{filter:?}: {}",
            last.f_act[Z]
        );
    }
}

#[test]
fn acceleration_and_velocity_limits_hold_exactly_fig_8() {
    let a_max = 0.1;
    let spec = ControllerSpec {
        a_max: Some(a_max),
        ..force(1.0, loop_params(1000.0, 50.0))
    };
    let mut ls = lockstep(&Setup::default());
    ls.core.switch(Z, &spec).unwrap();
    let (mut v_peak, mut a_peak) = (0.0f64, 0.0f64);
    for _ in 0..600 {
        let out = ls.cycle().unwrap();
        v_peak = v_peak.max(out.v_cor[Z].abs());
        a_peak = a_peak.max(out.a_cor[Z].abs());
    }
    let v_max = std::f64::consts::E * a_max / 50.0; // eq. 18
    assert!(
        (v_peak - v_max).abs() < 1e-12,
        "velocity peaks at {v_peak}, v_max {v_max}"
    );
    assert!(
        (a_peak - a_max).abs() < 1e-9,
        "acceleration peaks at {a_peak}"
    );
    assert!((v_max - 0.005_436_563_656_918).abs() < 1e-12);
}

#[test]
fn impedance_steady_state_and_dynamics_follow_eq_25() {
    // k_r' = 1, the environment steps 1 mm towards the robot: the robot
    // yields 0.5 mm and presses with 0.5 N (eq. 25 at z = 1).
    let spec = ControllerSpec::new(Mode::Impedance {
        k_rel: 1.0,
        f_des: 0.0,
        params: loop_params(1000.0, 50.0),
    });
    let mut ls = lockstep(&Setup::default());
    ls.core.switch(Z, &spec).unwrap();
    ls.target.world_mut().objects[0].shape = Shape::Spring {
        axis: Z,
        at: -0.001,
        stiffness: 1000.0,
        law: ContactLaw::LINEAR,
    };
    let n = 600;
    let mut f = Vec::new();
    for _ in 0..n {
        ls.cycle().unwrap();
        f.push(ls.record().f_act[Z]);
    }
    // eq. 25: f = k_s (1 - G_f / (1 + k_r')) p_env, with p_env = 1 mm. The
    // spring moves after the measurement at t = 0 was taken, so the
    // controller first sees it one cycle later than a set point change.
    let g = eq17_force(1.0, 1.0, 50.0, n + 1);
    for (k, fk) in f.iter().enumerate() {
        let expected = 1000.0 * 0.001 * (1.0 - g[k] / 2.0);
        assert!(
            (fk - expected).abs() < 1e-9,
            "cycle {k}: {fk} vs {expected}"
        );
    }
    let last = ls.record();
    assert!(
        (last.p_act[Z] + 0.0005).abs() < 1e-9,
        "moved to {}",
        last.p_act[Z]
    );
    assert!((last.f_act[Z] - 0.5).abs() < 1e-9);
}

/// Cross-checks against EXPECTED.md: overshoot within half a percentage
/// point, rise time within two cycles (orderings may differ by a cycle).
fn cross_check(
    name: &str,
    setup: &Setup,
    spec: ControllerSpec,
    overshoot: f64,
    rise: f64,
    cor_overshoot: Option<f64>,
) {
    let records = run_step(setup, spec, 1500);
    let (os, r) = overshoot_and_rise(&f_act(&records), 1.0, 0.0);
    println!("{name}: force overshoot {os:.2} % (EXPECTED {overshoot} %), rise {:.0} ms (EXPECTED {:.0} ms)", r * 1e3, rise * 1e3);
    assert!(
        (os - overshoot).abs() < 0.5,
        "{name}: force overshoot {os:.2} %, expected {overshoot} %"
    );
    assert!(
        (r - rise).abs() <= 2.0 * T + 1e-9,
        "{name}: rise {:.0} ms, expected {:.0} ms",
        r * 1e3,
        rise * 1e3
    );
    if let Some(c) = cor_overshoot {
        let cor: Vec<f64> = records
            .iter()
            .map(|r| r.p_cor[Z] * setup.stiffness)
            .collect();
        let peak = cor.iter().cloned().fold(f64::MIN, f64::max);
        let os = 100.0 * (peak - 1.0);
        println!("{name}: p_cor overshoot {os:.2} % (EXPECTED {c} %)");
        assert!(
            (os - c).abs() < 0.5,
            "{name}: p_cor overshoot {os:.2} %, expected {c} %"
        );
    }
}

fn baseline(law: Law) -> ControllerSpec {
    let mut p = loop_params(1000.0, 50.0);
    p.law = law;
    force(1.0, p)
}

#[test]
fn figures_of_fig_3_5_8() {
    let s = Setup::default();
    let wr = 50.0 / 1000.0;
    cross_check(
        "second order",
        &s,
        force(1.0, loop_params(1000.0, 50.0)),
        0.1,
        0.078,
        Some(0.0),
    );
    let mut first = loop_params(1000.0, 50.0);
    first.filter = Filter::First;
    cross_check("first order", &s, force(1.0, first), 1.1, 0.060, Some(0.0));
    let limited = ControllerSpec {
        a_max: Some(0.1),
        ..force(1.0, loop_params(1000.0, 50.0))
    };
    cross_check("a_max 0.1", &s, limited, 0.0, 0.158, Some(0.0));
    cross_check(
        "P",
        &s,
        baseline(Law::P { kp: 0.5 * wr }),
        24.8,
        0.048,
        Some(27.4),
    );
    cross_check(
        "PD",
        &s,
        baseline(Law::Pd {
            kp: wr,
            kd: 1.0 / 1000.0,
        }),
        23.9,
        0.026,
        Some(58.3),
    );
    cross_check(
        "low-pass",
        &s,
        baseline(Law::Lowpass {
            kp: 0.32 * wr,
            pole: 50.0,
        }),
        24.1,
        0.070,
        Some(24.5),
    );
}

#[test]
fn figures_of_fig_10_and_11() {
    let slow = Setup {
        omega: 25.0,
        ..Setup::default()
    };
    let mut model = loop_params(1000.0, 20.0);
    model.feedback = Feedback::Model;
    cross_check(
        "eq. 19, servo 25/s",
        &slow,
        force(1.0, model),
        11.5,
        0.142,
        Some(11.3),
    );
    cross_check(
        "eq. 20, servo 25/s",
        &slow,
        force(1.0, loop_params(1000.0, 20.0)),
        0.0,
        0.184,
        Some(0.0),
    );
    let stiff = Setup {
        stiffness: 2000.0,
        ..Setup::default()
    };
    cross_check(
        "2000 N/m",
        &stiff,
        force(1.0, loop_params(1000.0, 20.0)),
        19.2,
        0.070,
        None,
    );
}

#[test]
fn practical_step_of_fig_16() {
    let sensor = ForceSensorSpec {
        range: 1e6,
        ..ForceSensorSpec::new(0.007, 0.010, Some(120.0))
    };
    let setup = Setup {
        stiffness: 2260.0,
        sensor: Some(sensor),
        ..Setup::default()
    };
    let mut p = loop_params(2260.0, 50.0);
    p.sensor_delay = 0.010;
    p.sensor_bandwidth = Some(120.0);
    let spec = ControllerSpec {
        a_max: Some(1.0),
        ..force(2.0, p)
    };
    let mut ls = lockstep(&setup);
    ls.core.switch(Z, &spec).unwrap();
    for _ in 0..300 {
        ls.cycle().unwrap();
    }
    let before = ls.record().f_act[Z];
    assert!((before - 2.0).abs() < 0.01, "{before}");
    ls.core
        .retune(
            Z,
            &ControllerSpec {
                a_max: Some(1.0),
                ..force(6.0, p)
            },
        )
        .unwrap();
    let mut peak = 0.0f64;
    for _ in 0..400 {
        ls.cycle().unwrap();
        peak = peak.max(ls.record().f_act[Z]);
    }
    let overshoot = 100.0 * (peak - 6.0) / 4.0;
    assert!(
        overshoot > 0.5 && overshoot < 4.0,
        "overshoot {overshoot:.2} % of the step"
    );
    assert!((ls.record().f_act[Z] - 6.0).abs() < 0.01);
}
