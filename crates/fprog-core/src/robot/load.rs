//! The static wrench a tool load exerts on a wrist force-torque sensor.
//!
//! The sensor sits at the flange with the axes of the tool frame; it reports
//! the wrench the robot exerts on the world, referred to the tool tip (the
//! point a tip contact acts at, so a tip contact reads no torque). Holding a
//! load of mass m at rest, the robot exerts `-m g` on it: the reading is
//! `+m·9.81 N` up in base, and the torque at the tip is `(c - t) × F` with
//! `c` the load's centre of mass and `t` the tip, both in the flange frame,
//! rotated into base. Inertial forces of an accelerated load are not modelled.
//!
//! Pure and allocation-free: the simulated sensor (the truth) and the
//! controller's gravity compensation (what the program declares) share it.

use nalgebra::{Matrix3, Vector3};

/// Gravitational acceleration along -z of base (m/s²), as in the arm's dynamics.
pub const GRAVITY: f64 = 9.81;

/// A tool load: its mass and its centre of mass in the flange frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ToolLoad {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the flange frame (m).
    pub com: Vector3<f64>,
}

impl ToolLoad {
    /// True for a load without mass (it exerts nothing).
    pub fn is_none(&self) -> bool {
        self.mass == 0.0
    }

    /// The wrench `[force; torque]` (N, Nm) the robot exerts holding the load
    /// at rest, in base, referred to the tool tip at `tip` (flange frame),
    /// with the flange frame turned by `rotation` (flange axes to base).
    pub fn wrench_in_base(&self, rotation: &Matrix3<f64>, tip: &Vector3<f64>) -> [f64; 6] {
        let force = Vector3::new(0.0, 0.0, self.mass * GRAVITY);
        let arm = rotation * (self.com - tip);
        let torque = arm.cross(&force);
        [
            force[0], force[1], force[2], torque[0], torque[1], torque[2],
        ]
    }

    /// The same wrench in the sensor's own axes (the flange frame).
    pub fn wrench_in_sensor(&self, rotation: &Matrix3<f64>, tip: &Vector3<f64>) -> [f64; 6] {
        let force = rotation.transpose() * Vector3::new(0.0, 0.0, self.mass * GRAVITY);
        let torque = (self.com - tip).cross(&force);
        [
            force[0], force[1], force[2], torque[0], torque[1], torque[2],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn close(a: &[f64; 6], b: &[f64; 6]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    /// 2 kg, centre of mass 80 mm out of the flange and 10 mm aside, tip
    /// 200 mm out: figures worked by hand.
    fn load() -> (ToolLoad, Vector3<f64>) {
        (
            ToolLoad {
                mass: 2.0,
                com: Vector3::new(0.01, 0.0, 0.08),
            },
            Vector3::new(0.0, 0.0, 0.2),
        )
    }

    #[test]
    fn tool_pointing_down() {
        // tool z along -z of base: rot_x(180 deg), tool y along -y of base
        let (l, tip) = load();
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), core::f64::consts::PI).into_inner();
        // in the sensor: the robot holds the load up, i.e. along -z of the tool;
        // force (0, 0, -19.62) N, arm c - t = (0.01, 0, -0.12) m,
        // torque = arm x force = (0*(-19.62) - (-0.12)*0, (-0.12)*0 - 0.01*(-19.62), 0)
        let s = l.wrench_in_sensor(&r, &tip);
        assert!(close(&s, &[0.0, 0.0, -19.62, 0.0, 0.1962, 0.0]), "{s:?}");
        // in base: force (0, 0, 19.62), arm R (c - t) = (0.01, 0, 0.12),
        // torque = (0*19.62 - 0.12*0, 0.12*0 - 0.01*19.62, 0)
        let b = l.wrench_in_base(&r, &tip);
        assert!(close(&b, &[0.0, 0.0, 19.62, 0.0, -0.1962, 0.0]), "{b:?}");
    }

    #[test]
    fn tool_pointing_forward() {
        // tool z along +x of base: rot_y(90 deg); tool x along -z of base
        let (l, tip) = load();
        let r = Rotation3::from_axis_angle(&Vector3::y_axis(), core::f64::consts::FRAC_PI_2)
            .into_inner();
        // in the sensor: up (+z of base) is -x of the tool: force (-19.62, 0, 0);
        // torque = (0.01, 0, -0.12) x (-19.62, 0, 0)
        //        = (0*0 - (-0.12)*0, (-0.12)*(-19.62) - 0.01*0, 0.01*0 - 0*(-19.62))
        //        = (0, 2.3544, 0)
        let s = l.wrench_in_sensor(&r, &tip);
        assert!(close(&s, &[-19.62, 0.0, 0.0, 0.0, 2.3544, 0.0]), "{s:?}");
        // in base: arm R (c - t) = (-0.12, 0, -0.01); torque = arm x (0, 0, 19.62)
        //        = (0*19.62 - (-0.01)*0, (-0.01)*0 - (-0.12)*19.62, 0) = (0, 2.3544, 0)
        let b = l.wrench_in_base(&r, &tip);
        assert!(close(&b, &[0.0, 0.0, 19.62, 0.0, 2.3544, 0.0]), "{b:?}");
    }

    #[test]
    fn no_mass_no_wrench() {
        let (mut l, tip) = load();
        l.mass = 0.0;
        assert!(l.is_none());
        assert_eq!(l.wrench_in_base(&Matrix3::identity(), &tip), [0.0; 6]);
    }
}
