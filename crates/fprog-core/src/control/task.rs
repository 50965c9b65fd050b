//! The six axes of a task frame, and the transformation of measurements
//! into the frame and of corrections out of it (paper, Fig. 1 and 2).
//!
//! Inputs come in base coordinates with the rotation R from the task frame to
//! base; outputs are per-axis task-frame values plus the increment rotated
//! into base (translational and rotational parts each multiplied by R).

use nalgebra::{Matrix3, Vector3};

use super::axis::{AxisDefaults, Fault, Settings};
use super::bank::Bank;
use super::params::{ControllerSpec, ParamError};
use super::ModeKind;

/// A 6-vector x y z rx ry rz.
pub type Six = [f64; 6];

/// The axes' names in order.
pub const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The index of an axis name in [`AXES`].
pub fn axis_index(name: &str) -> Option<usize> {
    AXES.iter().position(|a| *a == name)
}

/// True for the rotational axes rx, ry, rz.
pub const fn is_rotational(axis: usize) -> bool {
    axis >= 3
}

/// Measurements for one cycle.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct TaskInput {
    /// Rotation from the task frame to base.
    pub rotation: Matrix3<f64>,
    /// Measured wrench the robot exerts on the world, in base (N, Nm).
    pub wrench: Six,
    /// For each axis in distance control, its sensor's reading (m); `None`
    /// for an axis that reads no distance sensor.
    pub distance: [Option<f64>; 6],
    /// Position loop error p_des - p_act in base (m, rad).
    pub servo_error: Six,
}

/// What a cycle of the task produces.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub struct TaskOutput {
    /// Per axis, in the task frame: the change of p_cor in this cycle,
    /// (δp_k + δp_{k-1}) / 2.
    pub increment: Six,
    /// p_cor after this cycle (task frame).
    pub p_cor: Six,
    /// The corrective velocity δp_k / T (eq. 3, task frame).
    pub v_cor: Six,
    /// The corrective acceleration (δp_k - δp_{k-1}) / T² (eq. 4, task frame).
    pub a_cor: Six,
    /// The increment of p_cor rotated into base (what the joint interface
    /// adds to the set point). The velocity and acceleration in base, which
    /// nothing in the cycle reads, are `rotate(rotation, &v_cor)` and
    /// `rotate(rotation, &a_cor)`.
    pub increment_base: Six,
    /// The measured force or distance each axis used, in the task frame.
    pub f_act: Six,
    /// The first fault of this cycle, with its axis.
    pub fault: Option<(usize, Fault)>,
}

/// Six axes with their controllers.
#[derive(Clone, Debug)]
pub struct TaskCore {
    axes: Bank<6>,
}

/// Rotates a 6-vector's translational and rotational parts by `r`.
pub fn rotate(r: &Matrix3<f64>, v: &Six) -> Six {
    let t = r * Vector3::new(v[0], v[1], v[2]);
    let w = r * Vector3::new(v[3], v[4], v[5]);
    [t[0], t[1], t[2], w[0], w[1], w[2]]
}

impl TaskCore {
    /// Six axes at rest in position control; `defaults(i)` gives axis i's.
    pub fn new(cycle: f64, defaults: impl Fn(usize) -> AxisDefaults) -> TaskCore {
        TaskCore {
            axes: Bank::new(cycle, core::array::from_fn(defaults)),
        }
    }

    /// Switches axis `i` (bumpless).
    pub fn switch(&mut self, i: usize, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.axes.switch(i, spec).map_err(|e| on_axis(e, i))
    }

    /// Changes axis `i`'s parameters on line.
    pub fn retune(&mut self, i: usize, spec: &ControllerSpec) -> Result<(), ParamError> {
        self.axes.retune(i, spec).map_err(|e| on_axis(e, i))
    }

    /// Axis `i`'s settings.
    pub fn settings(&self, i: usize) -> &Settings {
        self.axes.settings(i)
    }

    /// Axis `i`'s defaults.
    pub fn defaults(&self, i: usize) -> &AxisDefaults {
        self.axes.defaults(i)
    }

    /// Axis `i`'s latched fault.
    pub fn fault(&self, i: usize) -> Option<Fault> {
        self.axes.fault(i)
    }

    /// Every axis's controller kind.
    pub fn modes(&self) -> [ModeKind; 6] {
        self.axes.kinds()
    }

    /// Every axis's set point (`Mode::setpoint`).
    pub fn set_points(&self) -> Six {
        self.axes.set_points()
    }

    /// Every axis's speed limit ([`Settings::v_max`]).
    pub fn v_max(&self) -> Six {
        self.axes.v_max()
    }

    /// Advances all six axes by one cycle.
    pub fn step(&mut self, input: &TaskInput) -> TaskOutput {
        let mut out = TaskOutput::default();
        let TaskInput {
            rotation,
            wrench,
            distance,
            servo_error,
        } = input;
        self.step_parts(rotation, wrench, distance, servo_error, &mut out);
        out
    }

    /// [`TaskCore::step`] with the input's parts by reference and the
    /// output written in place: the cycle's caller keeps both, and a
    /// [`TaskInput`] or a returned output would copy them. The rotation is
    /// task to base, the wrench and the servo error are in base.
    pub fn step_parts(
        &mut self,
        rotation: &Matrix3<f64>,
        wrench: &Six,
        distance: &[Option<f64>; 6],
        servo_error: &Six,
        output: &mut TaskOutput,
    ) {
        // a task in base (the usual frame of the decoupled plant) skips
        // the rotations: turned by the identity a finite value is itself,
        // but for the sign of a zero
        let identity = *rotation == Matrix3::identity();
        let (wrench, servo_error) = if identity {
            (*wrench, *servo_error)
        } else {
            let rt = rotation.transpose();
            (rotate(&rt, wrench), rotate(&rt, servo_error))
        };
        let kinds = self.axes.kinds();
        // a distance axis without a reading has a bad measurement, as one
        // with a sample that is not a number: it halts
        let f_act: Six = core::array::from_fn(|i| {
            if kinds[i] == ModeKind::Distance {
                distance[i].unwrap_or(f64::NAN)
            } else {
                wrench[i]
            }
        });
        let TaskOutput {
            increment,
            p_cor,
            v_cor,
            a_cor,
            ..
        } = output;
        let fault = self
            .axes
            .step_to(&f_act, &servo_error, [increment, p_cor, v_cor, a_cor]);
        if fault.is_some() {
            self.halt();
        }
        output.increment_base = if identity {
            output.increment
        } else {
            rotate(rotation, &output.increment)
        };
        output.f_act = f_act;
        output.fault = fault;
    }

    /// Halts every axis within its acceleration limit.
    pub fn halt(&mut self) {
        for i in 0..6 {
            self.axes.halt(i);
        }
    }

    /// True when no axis has a corrective velocity.
    pub fn at_rest(&self) -> bool {
        self.axes.at_rest()
    }

    /// Takes every axis's correction into the plan; returns the corrections
    /// (task frame) that the caller adds to the plan.
    pub fn rebase(&mut self) -> Six {
        core::array::from_fn(|i| self.axes.rebase(i))
    }

    /// p_cor of every axis (task frame).
    pub fn p_cor(&self) -> Six {
        self.axes.p_cor()
    }

    /// Axis `i`'s corrective velocity of the last cycle.
    pub fn v_cor(&self, i: usize) -> f64 {
        self.axes.v_cor(i)
    }
}

/// An axis's error told which axis it is on (rotational from index 3).
fn on_axis(e: ParamError, i: usize) -> ParamError {
    match e {
        ParamError::VelocityAboveLimit { value, limit, .. } => ParamError::VelocityAboveLimit {
            value,
            limit,
            rotational: i >= 3,
        },
        e => e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::params::{Contact, Feedback, Filter, Law, LoopParams, Mode};

    fn params(k_s: f64, feedback: Feedback) -> LoopParams {
        LoopParams {
            contact: Contact::Stiffness(k_s),
            c: 50.0,
            filter: Filter::Second,
            feedback,
            servo_omega: 50.0,
            servo_zeta: 0.75,
            sensor_delay: 0.01,
            sensor_bandwidth: Some(120.0),
            law: Law::Predictive,
        }
    }

    fn core() -> TaskCore {
        let defaults = AxisDefaults {
            v_max: 0.5,
            a_max: 5.0,
            max_correction: 1.0,
            max_force: 1e4,
            servo_omega: 50.0,
            servo_zeta: 0.75,
            sensor_delay: 0.01,
            sensor_bandwidth: Some(120.0),
        };
        let mut core = TaskCore::new(0.002, |_| defaults);
        let modes = [
            Mode::Force {
                f_des: 3.0,
                params: params(2000.0, Feedback::ServoError),
            },
            Mode::Impedance {
                k_rel: 1.0,
                f_des: -2.0,
                params: params(1500.0, Feedback::Model),
            },
            Mode::Force {
                f_des: 6.0,
                params: params(2260.0, Feedback::ServoError),
            },
            Mode::Velocity { v: 0.01 },
            Mode::Position,
            Mode::Force {
                f_des: 0.5,
                params: params(40.0, Feedback::Model),
            },
        ];
        for (i, mode) in modes.into_iter().enumerate() {
            core.switch(i, &ControllerSpec::new(mode)).unwrap();
        }
        core
    }

    /// A task in base skips the rotations (`step_parts`): it computes what
    /// a task turned by a rotation of exact entries (0, 1, -1) computes
    /// from the same wrench and servo error seen in its own axes, which
    /// takes the rotations.
    #[test]
    fn a_task_in_base_is_a_turned_task_seen_in_its_axes() {
        // 90 degrees about z: the task's x is base's y, its y base's -x
        let r = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let (mut base, mut turned) = (core(), core());
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for k in 0..3000 {
            let wrench: Six = [3.0, -2.0, 6.0, 1.0, 1.0, 0.5].map(|f| f + next());
            let servo_error: Six = core::array::from_fn(|_| 1e-4 * next());
            let input = |rotation: Matrix3<f64>| TaskInput {
                rotation,
                wrench: rotate(&rotation, &wrench),
                distance: [None; 6],
                servo_error: rotate(&rotation, &servo_error),
            };
            let a = base.step(&input(Matrix3::identity()));
            let b = turned.step(&input(r));
            for (x, y) in [
                (a.increment, b.increment),
                (a.p_cor, b.p_cor),
                (a.v_cor, b.v_cor),
                (a.a_cor, b.a_cor),
                (a.f_act, b.f_act),
                (rotate(&r, &a.increment_base), b.increment_base),
            ] {
                // (== takes a zero of either sign for the other: a turned
                // zero may change its sign)
                assert_eq!(x, y, "cycle {k}");
            }
            assert_eq!(a.fault, None, "cycle {k}");
            assert_eq!(b.fault, None, "cycle {k}");
        }
        assert!(
            base.p_cor().iter().any(|p| p.abs() > 1e-4),
            "{:?}",
            base.p_cor()
        );
    }
}
