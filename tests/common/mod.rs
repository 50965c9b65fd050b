//! Shared test fixture: a six-axis task on the decoupled plant.

#![allow(dead_code)]

use fprog::control::{
    AxisDefaults, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, TaskCore,
};
use fprog::interp::lockstep::Lockstep;
use fprog::sim::world::{Object, Shape, World};
use fprog::target::sim::{ForceSensorSpec, RobotConfig, Sim, SimConfig};
use nalgebra::Matrix3;

/// The predictive second-order force controller with k_s = 1000 N/m.
pub fn force_spec(f_des: f64) -> ControllerSpec {
    ControllerSpec::new(Mode::Force {
        f_des,
        params: LoopParams {
            stiffness: 1000.0,
            c: 50.0,
            filter: Filter::Second,
            feedback: Feedback::ServoError,
            servo_omega: 50.0,
            servo_zeta: 0.75,
            sensor_delay: 0.010,
            sensor_bandwidth: Some(120.0),
            law: Law::Predictive,
        },
    })
}

/// Six axes, each against a spring at 0, every axis force-controlled with
/// the second-order predictive controller, a 7 ms / 10 ms / 120/s sensor.
pub fn six_axis_force_task() -> Lockstep<Sim> {
    let sensor = ForceSensorSpec {
        period: 0.007,
        delay: 0.010,
        bandwidth: Some(120.0),
        noise: 0.0,
        range: 1e4,
    };
    let config = SimConfig {
        robot: RobotConfig::Decoupled {
            omega: 50.0,
            zeta: 0.75,
        },
        cycle: 0.002,
        force_sensor: Some(sensor),
        distance_sensors: vec![],
        world: World {
            objects: (0..6)
                .map(|axis| Object {
                    name: None,
                    shape: Shape::Spring {
                        axis,
                        at: 0.0,
                        stiffness: 1000.0,
                    },
                })
                .collect(),
        },
        seed: 7,
    };
    let defaults = AxisDefaults {
        v_max: 1.0,
        a_max: 1000.0,
        max_correction: 0.05,
        max_force: 1000.0,
        servo_omega: 50.0,
        servo_zeta: 0.75,
        sensor_delay: 0.010,
        sensor_bandwidth: Some(120.0),
    };
    let mut ls = Lockstep {
        core: TaskCore::new(0.002, |_| defaults),
        target: Sim::new(&config).expect("valid config"),
        plan: [0.0; 6],
        plan_velocity: [0.0; 6],
        plan_joints: None,
        rotation: Matrix3::identity(),
        origin: [0.0; 6],
        distance_sensor: [None; 6],
        cycles: 0,
    };
    for i in 0..6 {
        ls.core
            .switch(i, &force_spec(1.0 + i as f64))
            .expect("valid spec");
    }
    ls
}
