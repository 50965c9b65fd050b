//! Bumpless switch-over (paper, section 9), supervision and parameter
//! validation of the controller core on the decoupled plant.

use crate::common;
use crate::common::SplitMix64;

use fprog::control::{
    Contact, ControllerSpec, Fault, Filter, LoopParams, Mode, ModeKind, ParamError,
};
use fprog::sim::world::Shape;
use fprog::target::Simulation;

const T: f64 = 0.002;
const Z: usize = 2;

fn params(c: f64) -> LoopParams {
    match common::force_spec(0.0).mode {
        Mode::Force { params, .. } => LoopParams { c, ..params },
        _ => unreachable!("force_spec is a force controller"),
    }
}

fn random_spec(rng: &mut SplitMix64) -> ControllerSpec {
    let a_max = [None, Some(0.2), Some(0.5), Some(2.0)][(rng.next_u64() % 4) as usize];
    let c = 10.0 + 60.0 * rng.unit();
    let mode = match rng.next_u64() % 5 {
        0 => Mode::Position,
        1 => Mode::Velocity {
            v: 0.004 * (rng.unit() - 0.5),
        },
        2 => Mode::Force {
            f_des: 5.0 * rng.unit(),
            params: params(c),
        },
        3 => Mode::Impedance {
            k_rel: 3.0 * rng.unit(),
            f_des: 2.0 * rng.unit(),
            params: params(c),
        },
        _ => Mode::Force {
            f_des: 4.0 * rng.unit(),
            params: LoopParams {
                filter: Filter::First,
                ..params(c)
            },
        },
    };
    ControllerSpec {
        a_max,
        ..ControllerSpec::new(mode)
    }
}

#[test]
fn random_switch_sequences_never_jump_and_hold_the_limits() {
    let mut rng = SplitMix64(2024);
    let mut switches = 0;
    let mut kinds = std::collections::BTreeSet::new();
    for _run in 0..20 {
        let mut ls = common::six_axis_force_task();
        let mut previous_v = 0.0f64;
        let mut previous_p = 0.0f64;
        for k in 0..3000 {
            if k % 97 == 0 || rng.unit() < 0.01 {
                let spec = random_spec(&mut rng);
                kinds.insert(format!("{:?}", spec.mode.kind()));
                ls.core.switch(Z, &spec).unwrap();
                switches += 1;
            }
            let settings = *ls.core.settings(Z);
            let task = ls.cycle().unwrap();
            assert!(task.fault.is_none(), "cycle {k}: {:?}", task.fault);
            let out = fprog::control::AxisOutput {
                increment: task.increment[Z],
                p_cor: task.p_cor[Z],
                v_cor: task.v_cor[Z],
                a_cor: task.a_cor[Z],
                fault: None,
            };
            // eq. 4: acceleration within the limit in force, always
            assert!(
                out.a_cor.abs() <= settings.a_max * (1.0 + 1e-9),
                "cycle {k}: acceleration {} beyond {}",
                out.a_cor,
                settings.a_max
            );
            // eq. 3: velocity within the limit, or decelerating towards it
            let v = out.v_cor;
            assert!(
                v.abs() <= settings.v_max * (1.0 + 1e-9) || v.abs() < previous_v.abs(),
                "cycle {k}: velocity {v} beyond {} and not decelerating",
                settings.v_max
            );
            // no jump of p_des: the change per cycle is the trapezoid of eq. 2
            let step = out.p_cor - previous_p;
            assert!((step - 0.5 * (previous_v + v) * T).abs() < 1e-15);
            previous_v = v;
            previous_p = out.p_cor;
        }
    }
    assert!(switches > 500, "{switches}");
    assert_eq!(kinds.len(), 4, "{kinds:?}"); // position, velocity, force, impedance
}

#[test]
fn a_force_axis_that_loses_contact_faults_and_stops() {
    let mut ls = common::six_axis_force_task();
    for _ in 0..500 {
        ls.cycle().unwrap();
    }
    // the spring on z goes away: nothing to press against
    for o in &mut ls.target.world_mut().objects {
        if let Shape::Spring { axis: Z, at, .. } = &mut o.shape {
            *at = 1.0;
        }
    }
    let mut fault = None;
    let mut cycles = 0;
    while fault.is_none() && cycles < 20_000 {
        let out = ls.cycle().unwrap();
        fault = out.fault;
        cycles += 1;
    }
    let (axis, fault) = fault.expect("the axis must fault, not run away");
    assert_eq!(axis, Z);
    let Fault::MaxCorrection { value, limit } = fault else {
        panic!("{fault:?}");
    };
    assert_eq!(limit, 0.05);
    assert!(value > 0.05 && value < 0.0501, "{value}");
    // every axis halts within its acceleration limit and comes to rest
    let a_max = ls.core.settings(Z).a_max;
    let v0 = ls.core.v_cor(Z);
    let mut n = 0;
    while !ls.core.at_rest() {
        let out = ls.cycle().unwrap();
        assert!(out.a_cor[Z].abs() <= a_max * (1.0 + 1e-9));
        n += 1;
        assert!(n < 10_000, "did not stop");
    }
    assert_eq!(ls.core.modes()[Z], ModeKind::Position);
    let stop = ls.core.p_cor()[Z];
    // the stopping distance is v0^2 / (2 a_max), at most one cycle more
    let bound = value + v0 * v0 / (2.0 * a_max) + v0.abs() * T;
    assert!(stop <= bound + 1e-12, "stopped at {stop}, bound {bound}");
}

#[test]
fn bad_parameters_are_refused_before_they_take_effect() {
    let mut ls = common::six_axis_force_task();
    let before = ls.core.settings(Z).mode;
    let cases: Vec<(ControllerSpec, &str)> = vec![
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: LoopParams {
                    contact: Contact::Stiffness(0.0),
                    ..params(50.0)
                },
            }),
            "stiffness",
        ),
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: LoopParams {
                    contact: Contact::Stiffness(-5.0),
                    ..params(50.0)
                },
            }),
            "stiffness",
        ),
        // a force loop must have a contact stiffness, a distance loop none
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: LoopParams {
                    contact: Contact::Distance,
                    ..params(50.0)
                },
            }),
            "stiffness",
        ),
        (
            ControllerSpec::new(Mode::Distance {
                d_des: 0.005,
                params: LoopParams {
                    contact: Contact::Stiffness(1000.0),
                    ..params(50.0)
                },
            }),
            "stiffness",
        ),
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: params(0.0),
            }),
            "c",
        ),
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: params(600.0),
            }),
            "c",
        ),
        (
            ControllerSpec::new(Mode::Force {
                f_des: f64::NAN,
                params: params(50.0),
            }),
            "setpoint",
        ),
        (
            ControllerSpec {
                a_max: Some(0.0),
                ..ControllerSpec::new(Mode::Position)
            },
            "a_max",
        ),
        (
            ControllerSpec {
                a_max: Some(-1.0),
                ..ControllerSpec::new(Mode::Velocity { v: 0.001 })
            },
            "a_max",
        ),
        (
            ControllerSpec::new(Mode::Impedance {
                k_rel: -1.0,
                f_des: 0.0,
                params: params(50.0),
            }),
            "k_rel",
        ),
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: LoopParams {
                    sensor_delay: 1.0,
                    ..params(50.0)
                },
            }),
            "dead time",
        ),
        (ControllerSpec::new(Mode::Velocity { v: 10.0 }), "exceeds"),
        // omega^2 overflows: the predictor's model would be NaN
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: LoopParams {
                    servo_omega: 1e200,
                    ..params(50.0)
                },
            }),
            "servo_omega = 1e200/s",
        ),
        (
            ControllerSpec::new(Mode::Force {
                f_des: 1.0,
                params: LoopParams {
                    servo_zeta: 1e300,
                    ..params(50.0)
                },
            }),
            "overflows",
        ),
    ];
    for (spec, word) in cases {
        let err: ParamError = ls.core.switch(Z, &spec).expect_err(word);
        let message = fprog::units::ParamMessage(&err).to_string();
        assert!(message.contains(word), "{message} should mention {word}");
        assert_eq!(
            ls.core.settings(Z).mode,
            before,
            "a refused spec took effect"
        );
    }
}

#[test]
fn a_controller_cannot_raise_the_acceleration_above_the_robots() {
    use fprog::control::{Axis, AxisDefaults, AxisInput};
    // a robot of 1 m/s^2 on the axis; the controller asks for 1000 m/s^2
    let defaults = AxisDefaults {
        a_max: 1.0,
        ..common::BARE_AXIS
    };
    let mut axis = Axis::new(T, defaults);
    axis.switch(&ControllerSpec {
        a_max: Some(1000.0),
        ..ControllerSpec::new(Mode::Velocity { v: 0.1 })
    })
    .expect("valid spec");
    assert_eq!(axis.settings().a_max, 1.0);
    // from rest the increment grows by a_max T^2 = 4e-6 m a cycle: 0.1 m/s
    // is reached after 25 cycles, not in the first
    for k in 1..=30 {
        let out = axis.step(&AxisInput::default());
        let v = (k as f64 * 1.0 * T).min(0.1);
        assert!(
            (out.v_cor - v).abs() < 1e-12,
            "cycle {k}: {} vs {v}",
            out.v_cor
        );
        assert!(
            out.a_cor.abs() <= 1.0 * (1.0 + 1e-9),
            "cycle {k}: {}",
            out.a_cor
        );
    }
}

#[test]
fn the_simulation_refuses_a_dead_time_beyond_a_second_and_an_overflowing_plant() {
    use fprog::sim::target::{Sim, SimError};
    use fprog::spec::{ForceSensorSpec, RobotConfig, Setup};
    // 1e6 s of delay line at a 2 ms tick would be 24 GB: refused up front
    let config = |delay: f64| Setup {
        robot: RobotConfig::Decoupled {
            omega: 50.0,
            zeta: 0.75,
        },
        cycle: T,
        force_sensor: Some(ForceSensorSpec::new(T, delay, None)),
        distance_sensors: vec![],
        world: fprog::spec::World { objects: vec![] },
        seed: 1,
    };
    assert!(matches!(
        Sim::new(&config(1e6)),
        Err(SimError::DelayTooLong { .. })
    ));
    assert!(Sim::new(&config(1.0)).is_ok());
    // a plant whose discretisation overflows is refused, not run into NaN
    let huge = Setup {
        robot: RobotConfig::Decoupled {
            omega: 1e200,
            zeta: 0.75,
        },
        ..config(0.0)
    };
    assert!(matches!(
        Sim::new(&huge),
        Err(SimError::PlantOverflow { .. })
    ));
}

#[test]
fn a_control_law_that_computes_nan_faults_instead_of_moving_by_nan() {
    use fprog::control::{Axis, AxisInput, Law};
    // k_rel k_s = 1e308 * 1e308 is infinite, times the correction 0 is NaN
    // (Fig. 12's stiffness term of the P baseline): every parameter alone is
    // valid, the increment is not a number
    let mut axis = Axis::new(T, common::BARE_AXIS);
    axis.switch(&ControllerSpec::new(Mode::Impedance {
        k_rel: 1e308,
        f_des: 0.0,
        params: LoopParams {
            contact: Contact::Stiffness(1e308),
            law: Law::P { kp: 1e308 },
            ..params(50.0)
        },
    }))
    .expect("each parameter is in range");
    let out = axis.step(&AxisInput::default());
    assert_eq!(out.fault, Some(Fault::BadIncrement));
    assert_eq!(axis.kind(), ModeKind::Position);
    for _ in 0..10 {
        let out = axis.step(&AxisInput::default());
        assert!(
            out.p_cor == 0.0 && out.v_cor == 0.0 && out.a_cor == 0.0,
            "{out:?}"
        );
    }
}

#[test]
fn a_fault_stops_the_axis_even_under_a_vanishing_a_max() {
    use fprog::control::{Axis, AxisInput};
    // at 0.1 m/s, a_max = 1e-300 m/s^2 is lost to rounding: a halt at that
    // rate never slows the axis, which ran 1 m past its 50 mm bound
    let mut axis = Axis::new(T, common::BARE_AXIS);
    let v0 = 0.1;
    axis.switch(&ControllerSpec::new(Mode::Velocity { v: v0 }))
        .expect("valid spec");
    for _ in 0..10 {
        axis.step(&AxisInput::default());
    }
    assert_eq!(axis.v_cor(), v0);
    axis.switch(&ControllerSpec {
        a_max: Some(1e-300),
        ..ControllerSpec::new(Mode::Velocity { v: v0 })
    })
    .expect("valid spec");
    let mut faulted_at = None;
    for k in 0..100_000 {
        let out = axis.step(&AxisInput::default());
        if faulted_at.is_none() && out.fault.is_some() {
            faulted_at = Some(out.p_cor);
        }
        if faulted_at.is_some() && axis.at_rest() {
            break;
        }
        assert!(out.a_cor.abs() <= 1000.0, "cycle {k}: {}", out.a_cor);
        assert!(k < 99_999, "still moving at {} m/s", axis.v_cor());
    }
    let at = faulted_at.expect("max_correction faults");
    // braking at v0^2 / (2 max_correction) = 0.1 m/s^2 stops within another
    // 50 mm, one cycle's travel more
    let stop = axis.p_cor();
    assert!(
        stop - at <= 0.05 + v0 * T + 1e-12,
        "faulted at {at}, stopped at {stop}"
    );
}
