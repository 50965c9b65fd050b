//! Parameters of the simulated Manutec r2: the drive trains, links and servo
//! gains, from the DFVLR figures of its sibling, the Manutec r3 (MSL RobotR3,
//! see `docs/manutec.md`), plus the choices documented here.
//!
//! Units: SI throughout; motor-side quantities (motor angle, motor torque,
//! spring of axes 1-3, friction of axes 1-3) are on the motor shaft, link-side
//! ones (friction of axes 4-6, masses) on the joint. Link angle
//! q = motor angle / gear ratio, link torque = gear ratio * motor torque.

use crate::robot::manutec::{home, Kinematics};
use nalgebra::{Matrix3, Vector3, Vector6};

/// A gear's elasticity on the motor side (axes 1-3 of the r3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearSpring {
    /// Stiffness c (Nm/rad, motor side).
    pub stiffness: f64,
    /// Damping d (Nm·s/rad, motor side).
    pub damping: f64,
}

/// Coulomb plus viscous friction with stiction (MANUTEC.md's table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// Sliding friction at zero speed Rv0 (Nm).
    pub coulomb: f64,
    /// Viscous coefficient Rv1 (Nm·s/rad).
    pub viscous: f64,
    /// Breakaway torque, the most that sticking can hold (Nm).
    pub breakaway: f64,
}

impl Friction {
    /// Friction from Rv0, Rv1 and the ratio of breakaway peak to Rv0.
    pub fn new(coulomb: f64, viscous: f64, peak_ratio: f64) -> Self {
        Self {
            coulomb,
            viscous,
            breakaway: coulomb * peak_ratio,
        }
    }
}

/// One joint's drive train: motor, current loop, gear, friction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Motor torque constant k (Nm/A).
    pub torque_constant: f64,
    /// Natural frequency of the current loop I/I_ref = w²/(s² + 2Dws + w²) (rad/s).
    pub current_omega: f64,
    /// Damping ratio D of the current loop.
    pub current_damping: f64,
    /// Largest current magnitude (A).
    pub max_current: f64,
    /// Rotor inertia (kg·m², motor side).
    pub motor_inertia: f64,
    /// Gear ratio i: motor angle = i * link angle (sign included).
    pub gear_ratio: f64,
    /// Motor-side elasticity between friction and gear (axes 1-3), `None` if rigid.
    pub spring: Option<GearSpring>,
    /// Friction: motor side for elastic axes, joint side for rigid ones.
    pub friction: Friction,
}

/// Gains of the MSL axis cascade in motor coordinates:
/// `e = i q_ref - phi_m; v = kp e + i qd_ref - w_m; i_ref = ks (v + (1/Ts) ∫ v dt)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoGains {
    /// Position gain kp (1/s).
    pub kp: f64,
    /// Velocity gain ks (A·s/rad).
    pub ks: f64,
    /// Integral time Ts of the velocity PI (s).
    pub ts: f64,
}

impl ServoGains {
    /// The MSL RobotR3 gains on every axis: kp = 5, ks = 0.5, Ts = 0.05 s
    /// (a position bandwidth near 5/s, much slower than the paper's servo).
    pub const MSL: ServoGains = ServoGains {
        kp: 5.0,
        ks: 0.5,
        ts: 0.05,
    };

    /// Gains for an axis of motor-side inertia `inertia` (kg·m²) and torque
    /// constant `torque_constant` (Nm/A): velocity loop of bandwidth
    /// `velocity_bandwidth` (1/s, `ks = bandwidth J / k`), position gain `kp`
    /// (1/s), integral time `ts` (s). For a rigid axis the loop is
    /// `J s³ + K s² + K (kp + 1/Ts) s + K kp / Ts`, `K = k ks`.
    pub fn for_inertia(
        velocity_bandwidth: f64,
        kp: f64,
        ts: f64,
        inertia: f64,
        torque_constant: f64,
    ) -> Self {
        Self {
            kp,
            ks: velocity_bandwidth * inertia / torque_constant,
            ts,
        }
    }
}

/// One rigid body moved by a joint, in that link's frame (see
/// [`crate::robot::manutec::Chain::rotations`], origin at the joint's point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (m, link frame).
    pub centre: Vector3<f64>,
    /// Inertia tensor at the centre of mass (kg·m², link frame axes).
    pub inertia: Matrix3<f64>,
}

impl Body {
    /// A body from the r3 table, given in the Modelica frame (x, y, z):
    /// fprog's link frames take Modelica x, y, z as their y, z, x.
    fn modelica(mass: f64, centre: [f64; 3], i11: f64, i22: f64, i33: f64, i21: f64) -> Self {
        let [x, y, z] = centre;
        Self {
            mass,
            centre: Vector3::new(z, x, y),
            inertia: Matrix3::new(i33, 0.0, 0.0, 0.0, i11, i21, 0.0, i21, i22),
        }
    }
}

/// A drive of the r3 table, its current limited to 9 A.
fn drive(
    torque_constant: f64,
    current_omega: f64,
    current_damping: f64,
    motor_inertia: f64,
    gear_ratio: f64,
    spring: Option<GearSpring>,
    friction: Friction,
) -> DriveParams {
    DriveParams {
        torque_constant,
        current_omega,
        current_damping,
        max_current: 9.0,
        motor_inertia,
        gear_ratio,
        spring,
        friction,
    }
}

/// The scheme of the arm's sub-steps (see `docs/performance.md`, "The r2's
/// sub-steps: a cheaper scheme?").
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// First order: semi-implicit Euler for motors and links, the servo
    /// sampled at each sub-step's start with the reference of its end, the
    /// current loop exact under a held reference and the current of the
    /// sub-step's start driving the motor; friction by projection. The default.
    SemiImplicitEuler,
    /// Second order: Heun's predictor-corrector for the servo, the gear
    /// springs, the motors and the links, the current loop exact under a
    /// reference ramp between the two stages with its mean over the sub-step
    /// driving the motor; friction projected once, on the corrector.
    Heun,
    /// A diagnostic of where [`Integrator::SemiImplicitEuler`]'s error comes
    /// from: that scheme at `ArmParams::substeps` sub-steps, except that the
    /// parts not in `fine` are evaluated only every `substeps / coarse`
    /// of them (with that longer step) and held in between.
    Split {
        /// The coarse sub-step count (a divisor of `substeps`).
        coarse: usize,
        /// The parts run at the fine sub-step.
        fine: SplitParts,
    },
}

/// The parts of a sub-step of [`Integrator::Split`] that run at the fine step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SplitParts {
    /// The servo (its output current and its integrator).
    pub servo: bool,
    /// The position reference's interpolation (the end of the fine sub-step
    /// instead of the coarse one's).
    pub reference: bool,
    /// The current delivered to the motor (the current loop runs exactly either way).
    pub current: bool,
    /// The elastic gears: spring-damper torque, motor, motor friction.
    pub gear: bool,
    /// The links: their integration and friction.
    pub links: bool,
    /// The contact wrench.
    pub wrench: bool,
}

/// Everything needed to build an [`super::Arm`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmParams {
    /// Geometry and joint ranges.
    pub kinematics: Kinematics,
    /// Drive trains of joints 1-6.
    pub drives: [DriveParams; 6],
    /// Servo gains of joints 1-6.
    pub gains: [ServoGains; 6],
    /// Bodies moved by joints 1-6 (the last one without the load).
    pub bodies: [Body; 6],
    /// Point mass of the load, 0 to 15 kg for the r3 (kg).
    pub load_mass: f64,
    /// Centre of mass of the load in the frame of link 6 (origin at the
    /// wrist centre, z along axis 6; r3: 0.25 m along z).
    pub load_centre: Vector3<f64>,
    /// Gravitational acceleration, along -z of base (m/s²).
    pub gravity: f64,
    /// Control cycle: one call of [`super::Arm::step`] (s).
    pub cycle: f64,
    /// Integration sub-steps per cycle.
    pub substeps: usize,
    /// How a sub-step is integrated; [`Integrator::SemiImplicitEuler`] in [`ArmParams::r3`].
    pub integrator: Integrator,
    /// Joint vector the arm starts at, at rest and balanced (rad).
    pub q_initial: Vector6<f64>,
}

/// Bandwidth of the tuned velocity loops of the elastic axes 1-3 (1/s): near
/// MSL's ks = 0.5 on axis 1, fast enough to reject friction, slow enough not
/// to excite the gear modes (130-340 rad/s).
pub const VELOCITY_BANDWIDTH: f64 = 250.0;
/// Bandwidth of the tuned velocity loops of the rigid axes 4-6 (1/s): no gear
/// mode limits them, and their joint-side friction is large.
pub const VELOCITY_BANDWIDTH_RIGID: f64 = 1000.0;
/// Position gain of the tuned servos (1/s): with the velocity loops above and
/// [`INTEGRAL_TIME`] a joint step large against friction rises (10-90 %) in
/// 48-66 ms with under 1 % overshoot, near the paper's model (eq. 5,
/// omega_r = 50/s, zeta_r = 0.75: 44 ms, 2.8 %); see the test
/// `step_response_table` in `tests/suite/manutec_arm.rs`.
pub const POSITION_GAIN: f64 = 38.0;
/// Integral time of the tuned velocity PI (s).
pub const INTEGRAL_TIME: f64 = 1.0 / 15.0;

impl ArmParams {
    /// The r3's figures (MANUTEC.md), no load, a 2 ms cycle in eight 0.25 ms
    /// sub-steps, starting at home, the servos tuned (see [`ArmParams::tune`])
    /// towards the paper's model (omega 50/s, zeta 0.75).
    pub fn r3() -> Self {
        let spring = |stiffness, damping| Some(GearSpring { stiffness, damping });
        // k (Nm/A), current loop w (rad/s) and D, J_motor (kg m²), gear ratio,
        // gear spring (motor side), friction Rv0, Rv1, peak / Rv0.
        #[rustfmt::skip]
        let drives = [
            drive(1.1616, 4590.0, 0.6, 0.0013, -105.0, spring(43.0, 0.005), Friction::new(0.4, 0.13 / 160.0, 1.0)),
            drive(1.1616, 5500.0, 0.6, 0.0013, 210.0, spring(8.0, 0.01), Friction::new(0.5, 0.1 / 130.0, 1.0)),
            drive(1.1616, 5500.0, 0.6, 0.0013, 60.0, spring(58.0, 0.04), Friction::new(0.7, 0.2 / 130.0, 1.0)),
            drive(0.2365, 6250.0, 0.55, 1.6e-4, -99.0, None, Friction::new(21.8, 9.8, 26.7 / 21.8)),
            drive(0.2608, 6250.0, 0.55, 1.8e-4, 79.2, None, Friction::new(30.1, 0.03, 39.6 / 30.1)),
            drive(0.0842, 7400.0, 0.27, 4.3e-5, -99.0, None, Friction::new(10.9, 3.92, 16.8 / 10.9)),
        ];
        let bodies = [
            Body::modelica(0.0, [0.0, 0.0, 0.0], 0.0, 1.16, 0.0, 0.0),
            Body::modelica(56.5, [0.172, 0.205, 0.0], 2.58, 0.64, 2.73, -0.46),
            Body::modelica(26.4, [0.064, -0.034, 0.0], 0.279, 0.245, 0.413, -0.070),
            Body::modelica(28.7, [0.0, 0.32, 0.0], 1.67, 0.081, 1.67, 0.0),
            Body::modelica(5.2, [0.0, 0.023, 0.0], 1.25, 0.81, 1.53, 0.0),
            Body::modelica(0.0, [0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.0),
        ];
        let mut params = Self {
            kinematics: Kinematics::manutec_r2(),
            drives,
            gains: [ServoGains::MSL; 6],
            bodies,
            load_mass: 0.0,
            load_centre: Vector3::new(0.0, 0.0, 0.25),
            gravity: 9.81,
            cycle: 0.002,
            substeps: 8,
            integrator: Integrator::SemiImplicitEuler,
            q_initial: home(),
        };
        params.tune();
        params
    }

    /// The same with every joint's friction (Coulomb, viscous, breakaway)
    /// scaled by `scale`: 1 keeps the r3's figures, 0 removes friction. The
    /// servos keep their tuning, as a real controller would.
    pub fn with_friction_scaled(mut self, scale: f64) -> Self {
        for d in &mut self.drives {
            d.friction.coulomb *= scale;
            d.friction.viscous *= scale;
            d.friction.breakaway *= scale;
        }
        self
    }

    /// The same with a load of `mass` kg (a point mass at `load_centre`), re-tuned.
    pub fn with_load(mut self, mass: f64) -> Self {
        self.load_mass = mass.max(0.0);
        self.tune();
        self
    }

    /// The same with a load of `mass` kg at `centre` (link 6 frame), re-tuned.
    pub fn with_load_at(mut self, mass: f64, centre: Vector3<f64>) -> Self {
        self.load_centre = centre;
        self.with_load(mass)
    }

    /// Tune every axis by [`ServoGains::for_inertia`] with [`VELOCITY_BANDWIDTH`] (axes 1-3)
    /// or [`VELOCITY_BANDWIDTH_RIGID`] (axes 4-6), [`POSITION_GAIN`] and [`INTEGRAL_TIME`], its inertia the motor-side
    /// `J_m + M_jj(q_initial) / i²` (the link's share at the initial pose).
    pub fn tune(&mut self) {
        let chain = self.kinematics.chain(&self.q_initial);
        let mass = super::rigid_body::mass_matrix(
            &chain,
            &super::rigid_body::world_bodies(&chain, &self.bodies, self.load()),
            &Vector6::zeros(),
        );
        for (j, drive) in self.drives.iter().enumerate() {
            let inertia =
                drive.motor_inertia + mass[(j, j)] / (drive.gear_ratio * drive.gear_ratio);
            let bandwidth = if drive.spring.is_some() {
                VELOCITY_BANDWIDTH
            } else {
                VELOCITY_BANDWIDTH_RIGID
            };
            self.gains[j] = ServoGains::for_inertia(
                bandwidth,
                POSITION_GAIN,
                INTEGRAL_TIME,
                inertia,
                drive.torque_constant,
            );
        }
    }

    /// The load as a body of link 6.
    pub(crate) fn load(&self) -> Body {
        Body {
            mass: self.load_mass,
            centre: self.load_centre,
            inertia: Matrix3::zeros(),
        }
    }
}
