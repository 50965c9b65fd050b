//! The simulated target: a plant (the paper's decoupled axes or the
//! Manutec r2), the world it touches and its sensors, advanced cycle by
//! cycle on a fine tick that divides the cycle and every sensor period and
//! delay, with the faults `fprog run --inject` asks for.
//!
//! Everything is sized in [`Sim::new`]; [`Target::step`] allocates nothing.

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use super::arm::ArmPlant;
use crate::control::model::SecondOrder;
use crate::control::Six;
use crate::sim::decoupled::Decoupled;
use crate::sim::fault::{FaultKind, Injection};
use crate::sim::sensor::{
    DistanceSensor, DistanceSensorConfig, ForceSensor, ForceSensorConfig, BASE_AXES,
};
use crate::sim::world::{Springs, World};
use crate::spec::{RobotConfig, Setup, MAX_DISTANCE_SENSORS, MAX_SENSOR_DELAY, MIN_TICK_NS};
use crate::target::{
    all_finite, BuildError, Builder, Cycle, Measurement, Paced, Pacing, RobotModel, SetPoints,
    Simulation, Target, TargetFault,
};

/// The simulated robot's dynamics.
#[derive(Clone, Debug)]
enum Plant {
    Decoupled(Decoupled),
    Arm(Box<ArmPlant>),
}

/// Why a simulation cannot be built.
#[derive(Clone, PartialEq, Debug, thiserror::Error)]
pub enum SimError {
    /// Times that share no tick of at least 10 µs.
    #[error("{what} of {value_ms} ms and the cycle of {cycle_ms} ms share no common tick of at least 10 us; use multiples of a common step")]
    NoCommonTick {
        /// Which time.
        what: &'static str,
        /// Its value (ms).
        value_ms: f64,
        /// The cycle (ms).
        cycle_ms: f64,
    },
    /// A sensor dead time beyond [`MAX_SENSOR_DELAY`] (its delay line would
    /// hold one sample per tick).
    #[error("{what} of {value_ms} ms is longer than the {max_ms} ms a sensor may lag", max_ms = MAX_SENSOR_DELAY * 1e3)]
    DelayTooLong {
        /// Which time.
        what: &'static str,
        /// Its value (ms).
        value_ms: f64,
    },
    /// The decoupled plant's omega or zeta overflows its discretisation.
    #[error("the robot's omega of {omega:?} /s and zeta of {zeta:?} overflow the position loop's discretisation")]
    PlantOverflow {
        /// omega.
        omega: f64,
        /// zeta.
        zeta: f64,
    },
    /// Too many distance sensors.
    #[error("at most {MAX_DISTANCE_SENSORS} distance sensors are supported")]
    TooManySensors,
}

fn nanos(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

/// The greatest common divisor of `a` and `b`.
pub(crate) fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// The fine tick (ns): the greatest common divisor of the cycle and every
/// sensor period and delay, at least [`MIN_TICK_NS`]; a sensor delay at
/// most [`MAX_SENSOR_DELAY`].
fn common_tick(config: &Setup, cycle_ns: u64) -> Result<u64, SimError> {
    let mut tick_ns = cycle_ns;
    let mut times: Vec<(&'static str, f64)> = Vec::new();
    if let Some(s) = &config.force_sensor {
        times.push(("the force sensor's period", s.period));
        times.push(("the force sensor's delay", s.delay));
    }
    for s in &config.distance_sensors {
        times.push(("the distance sensor's period", s.period));
        times.push(("the distance sensor's delay", s.delay));
    }
    for (what, value) in times {
        if what.ends_with("delay") && value > MAX_SENSOR_DELAY {
            return Err(SimError::DelayTooLong {
                what,
                value_ms: value * 1e3,
            });
        }
        let g = gcd(tick_ns, nanos(value));
        if g < MIN_TICK_NS {
            return Err(SimError::NoCommonTick {
                what,
                value_ms: value * 1e3,
                cycle_ms: config.cycle * 1e3,
            });
        }
        tick_ns = g;
    }
    Ok(tick_ns)
}

/// The robot's dynamics as declared, the decoupled plant on the fine tick.
fn plant(config: &Setup, tick: f64) -> Result<Plant, SimError> {
    Ok(match config.robot {
        RobotConfig::Decoupled { omega, zeta } => {
            if !SecondOrder::new(omega, zeta, tick).is_finite() {
                return Err(SimError::PlantOverflow { omega, zeta });
            }
            Plant::Decoupled(Decoupled::new(omega, zeta, tick))
        }
        RobotConfig::ManutecR2 {
            load,
            load_com,
            tip_radius,
            friction,
        } => Plant::Arm(Box::new(
            ArmPlant::new(config.cycle, load, load_com, friction).with_tip_radius(tip_radius),
        )),
    })
}

/// The simulated target.
#[derive(Clone, Debug)]
pub struct Sim {
    cycle: f64,
    ticks_per_cycle: u32,
    plant: Plant,
    world: World,
    /// The world's linear springs for the decoupled plant's tick, and
    /// whether the world changed since they were taken: every change of
    /// `world` ([`Simulation::world_mut`], `contact-away`) sets it.
    springs: Springs,
    world_changed: bool,
    force_sensor: Option<ForceSensor>,
    distance_sensors: Vec<DistanceSensor>,
    measurement: Measurement,
    /// Fine ticks run, and their length (s): the world's clock.
    ticks: u64,
    tick: f64,
    /// Injected faults acting on the world and the drives (`contact-away`,
    /// `joint-stuck`); the sensor's own are in the sensor.
    faults: Vec<Injection>,
    /// The value a stuck coordinate of the decoupled plant holds.
    stuck_at: Option<(usize, f64)>,
    /// Every injected fault, with whether its start has been announced
    /// (see [`Target::notices`]).
    announced: Vec<(Injection, bool)>,
}

/// Why faults cannot be injected into a simulation.
#[derive(Clone, Copy, PartialEq, Eq, Debug, thiserror::Error)]
pub enum InjectError {
    /// A sensor fault without a force-torque sensor.
    #[error("cannot inject `{0}`: the program declares no force-torque sensor")]
    NoForceSensor(&'static str),
}

impl Sim {
    /// Builds the simulation at rest, every coordinate 0.
    pub fn new(config: &Setup) -> Result<Sim, SimError> {
        if config.distance_sensors.len() > MAX_DISTANCE_SENSORS {
            return Err(SimError::TooManySensors);
        }
        let cycle_ns = nanos(config.cycle);
        let tick_ns = common_tick(config, cycle_ns)?;
        let tick = tick_ns as f64 * 1e-9;
        let ticks = |s: f64| (nanos(s) / tick_ns) as u32;
        let plant = plant(config, tick)?;
        let tip = match &plant {
            Plant::Decoupled(_) => [0.0; 3],
            Plant::Arm(a) => a.tip_in_flange(),
        };
        let force_sensor = config.force_sensor.map(|s| {
            ForceSensor::new(ForceSensorConfig {
                period_ticks: ticks(s.period),
                delay_ticks: ticks(s.delay),
                tick,
                bandwidth: s.bandwidth,
                noise: s.noise,
                torque_noise_ratio: 0.05,
                range: s.range,
                torque_range: s.torque_range,
                bias: s.bias,
                drift: s.drift,
                tip,
                seed: config.seed,
            })
        });
        let distance_sensors = config
            .distance_sensors
            .iter()
            .enumerate()
            .map(|(i, s)| {
                DistanceSensor::new(DistanceSensorConfig {
                    period_ticks: ticks(s.period),
                    delay_ticks: ticks(s.delay),
                    range: s.range,
                    noise: s.noise,
                    seed: config.seed.wrapping_add(1 + i as u64),
                })
            })
            .collect();
        let mut sim = Sim {
            cycle: config.cycle,
            ticks_per_cycle: (cycle_ns / tick_ns) as u32,
            plant,
            world: config.world.clone(),
            springs: Springs::new(&config.world),
            world_changed: false,
            force_sensor,
            distance_sensors,
            measurement: Measurement::default(),
            ticks: 0,
            tick,
            faults: Vec::new(),
            stuck_at: None,
            announced: Vec::new(),
        };
        let (load, rotation) = sim.sensor_load();
        if let Some(s) = &mut sim.force_sensor {
            s.settle(&load, &rotation);
        }
        let truth = sim.true_wrench();
        sim.measure(&[0.0; 6], &truth);
        Ok(sim)
    }

    /// Injects faults (`fprog run --inject`): the sensor's go to the
    /// sensor, the others act in [`Target::step`].
    pub fn inject(&mut self, faults: &[Injection]) -> Result<(), InjectError> {
        if let Some(f) = faults.iter().find(|f| f.kind.is_sensor()) {
            match &mut self.force_sensor {
                Some(s) => s.inject(faults),
                None => return Err(InjectError::NoForceSensor(f.kind.name())),
            }
        }
        self.faults = faults
            .iter()
            .filter(|f| !f.kind.is_sensor())
            .copied()
            .collect();
        self.announced = faults.iter().map(|f| (*f, false)).collect();
        Ok(())
    }

    /// Hands the injected faults that start now to `notice`, each once.
    #[inline(never)]
    fn announce(&mut self, notice: &mut dyn FnMut(&str)) {
        let t = self.measurement.cycles as f64 * self.cycle;
        for (f, done) in &mut self.announced {
            if !*done && t >= f.at - 1e-12 {
                *done = true;
                notice(&format!("injected fault: {f}"));
            }
        }
    }

    /// Applies the world's and the drives' injected faults for the cycle
    /// starting now: objects moved away from the tool, a joint held.
    fn apply_faults(&mut self) {
        let t = self.time();
        let mut stuck = None;
        for f in &self.faults {
            match f.kind {
                FaultKind::ContactAway if f.active(t) => {
                    let step = f.value * self.cycle;
                    self.world_changed = true;
                    for o in &mut self.world.objects {
                        o.shape.retreat(step);
                    }
                }
                FaultKind::JointStuck if f.active(t) => stuck = Some(f.value as usize - 1),
                _ => {}
            }
        }
        match &mut self.plant {
            Plant::Arm(a) => a.set_stuck(stuck),
            Plant::Decoupled(p) => {
                self.stuck_at = match (stuck, self.stuck_at) {
                    (Some(j), Some((k, v))) if j == k => Some((k, v)),
                    (Some(j), _) => Some((j, p.position()[j])),
                    (None, _) => None,
                };
            }
        }
    }

    /// The true wrench the tool exerts on the world now, at the tool tip.
    fn true_wrench(&self) -> Six {
        match &self.plant {
            Plant::Decoupled(p) => self.world.wrench(&p.position(), &p.velocity(), self.time()),
            Plant::Arm(a) => a.wrench(),
        }
    }

    /// The world's clock: the time of the last fine tick (s).
    fn time(&self) -> f64 {
        self.ticks as f64 * self.tick
    }

    /// The weight of the load as the wrist sensor reads it (base, at the
    /// tool tip), and the rotation of the sensor's axes into base. The
    /// decoupled robot is the paper's idealised plant: no gravity, its tool
    /// frame parallel to base.
    fn sensor_load(&self) -> (Six, Matrix3<f64>) {
        match &self.plant {
            Plant::Decoupled(_) => ([0.0; 6], BASE_AXES),
            Plant::Arm(a) => a.load_on_sensor(),
        }
    }

    /// Runs the decoupled plant's fine ticks of a cycle with its set point
    /// `held`, the sensors ticking after each; returns the true wrench of
    /// the last tick when the force sensor needed it.
    ///
    /// Which sensors there are is looked at once a cycle, not every tick,
    /// and the clock is counted in a local.
    fn tick_decoupled(&mut self, held: &Six) -> Option<Six> {
        let Plant::Decoupled(plant) = &mut self.plant else {
            return None;
        };
        if self.world_changed {
            self.springs.refresh(&self.world);
            self.world_changed = false;
        }
        let (world, springs, tick) = (&self.world, &self.springs, self.tick);
        let distance = !self.distance_sensors.is_empty();
        let sensors = &mut self.distance_sensors;
        let mut ticks = self.ticks;
        let mut w = [0.0; 6];
        let input = plant.input(held);
        for _ in 0..self.ticks_per_cycle {
            plant.tick_held(&input);
            ticks += 1;
            if let Some(s) = &mut self.force_sensor {
                let (p, v) = (plant.position_ref(), plant.velocity_ref());
                springs.wrench_into(&mut w, world, p, v, || ticks as f64 * tick);
                s.tick_in_base(&w);
            }
            if distance {
                let x = plant.position_ref();
                let tip = Vector3::new(x[0], x[1], x[2]);
                tick_distance(world, sensors, &tip, &Vector3::z());
            }
        }
        self.ticks = ticks;
        (self.ticks_per_cycle > 0 && self.force_sensor.is_some()).then_some(w)
    }

    /// Ticks the arm's sensors once with the arm as it is; returns the true
    /// wrench when it was needed for the force sensor.
    fn tick_arm_sensors(&mut self) -> Option<Six> {
        let Plant::Arm(a) = &self.plant else {
            return None;
        };
        let mut truth = None;
        if let Some(s) = &mut self.force_sensor {
            let w = a.wrench();
            let (load, rotation) = a.load_on_sensor();
            s.tick(&w, &load, &rotation);
            truth = Some(w);
        }
        if !self.distance_sensors.is_empty() {
            let (tip, dir) = a.tool_ray();
            tick_distance(&self.world, &mut self.distance_sensors, &tip, &dir);
        }
        truth
    }

    /// Takes the measurements of the cycle just run; `truth` is the true
    /// wrench now.
    fn measure(&mut self, p_des: &Six, truth: &Six) {
        let m = &mut self.measurement;
        match &self.plant {
            Plant::Decoupled(p) => {
                let p_act = p.position();
                m.p_act = p_act;
                m.p_des = *p_des;
                m.servo_error = core::array::from_fn(|i| p_des[i] - p_act[i]);
                m.q_des = *p_des;
                m.q_act = p_act;
                m.q_link = p_act;
            }
            Plant::Arm(a) => {
                (m.p_act, m.p_des, m.servo_error) = a.poses();
                (m.q_des, m.q_act) = a.joints();
                m.q_link = a.link_angles();
            }
        }
        m.wrench_sample = None;
        match &mut self.force_sensor {
            Some(s) => {
                m.wrench = s.reading();
                m.wrench_saturated = s.saturated();
                if s.take_fresh() {
                    m.wrench_sample = Some(m.wrench);
                }
            }
            // without a sensor the controller reads the true wrench
            None => m.wrench = *truth,
        }
        for (slot, s) in m.distances.iter_mut().zip(&self.distance_sensors) {
            *slot = s.reading();
        }
    }
}

/// Ticks the distance sensors once with the tool tip at `tip` pointing
/// along `dir`.
fn tick_distance(
    world: &World,
    sensors: &mut [DistanceSensor],
    tip: &Vector3<f64>,
    dir: &Vector3<f64>,
) {
    let d = world.distance(tip, dir);
    for s in sensors {
        s.tick(d);
    }
}

impl Target for Sim {
    fn cycle(&self) -> f64 {
        self.cycle
    }

    fn step(&mut self, set_points: &SetPoints) -> Cycle {
        let mut fault = Ok(());
        // the true wrench as the last tick left the plant, if it was needed
        let mut truth = None;
        if !self.faults.is_empty() {
            self.apply_faults();
        }
        let p_des: Six = if let Plant::Arm(arm) = &mut self.plant {
            let before = arm.cycles();
            fault = arm.step(set_points, &self.world);
            if arm.cycles() == before {
                // refused before the arm moved: the cycle did not happen
                return match fault {
                    Ok(()) => Cycle::Done,
                    Err(f) => Cycle::Refused(f),
                };
            }
            // the arm moved (a fault says what was clamped): the cycle is
            // completed, sensors and measurements included
            for _ in 0..self.ticks_per_cycle {
                truth = self.tick_arm_sensors();
                self.ticks += 1;
            }
            [0.0; 6]
        } else {
            let p_des: Six = core::array::from_fn(|i| set_points.q_des[i]);
            let mut held = p_des;
            if let Some((j, v)) = self.stuck_at {
                // an injected drive fault: the coordinate holds
                held[j] = v;
            }
            truth = self.tick_decoupled(&held);
            if let Plant::Decoupled(p) = &self.plant {
                if !all_finite(p.position_ref()) {
                    return Cycle::Fault(TargetFault::Diverged);
                }
            }
            p_des
        };
        self.measurement.cycles += 1;
        let truth = truth.unwrap_or_else(|| self.true_wrench());
        self.measure(&p_des, &truth);
        // a finite world can still overflow its force (1e10 N/m pressed
        // 1e300 m deep): stop before an infinite reading reaches the core
        // or the trace
        // (the true wrench: a sensor's NaN sample is the supervision's to
        // find, see `runtime::supervise`)
        let m = &self.measurement;
        // (all finite, the usual case, is one test; else the two parts)
        let finite = all_finite(&truth) & all_finite(&m.distances);
        if !(finite & all_finite(&m.wrench))
            && (!finite || m.wrench.iter().any(|v| v.is_infinite()))
        {
            return Cycle::Fault(TargetFault::Diverged);
        }
        match fault {
            Ok(()) => Cycle::Done,
            Err(f) => Cycle::Fault(f),
        }
    }

    fn measurement(&self) -> &Measurement {
        &self.measurement
    }

    fn model(&self) -> RobotModel {
        match &self.plant {
            Plant::Decoupled(_) => RobotModel::Decoupled,
            Plant::Arm(a) => RobotModel::Arm(*a.kinematics()),
        }
    }

    fn simulation(&mut self) -> Option<&mut dyn Simulation> {
        Some(self)
    }

    fn notices(&mut self, notice: &mut dyn FnMut(&str)) {
        if !self.announced.is_empty() {
            self.announce(notice);
        }
    }
}

impl Simulation for Sim {
    fn world_mut(&mut self) -> &mut World {
        self.world_changed = true;
        &mut self.world
    }

    fn world(&self) -> &World {
        &self.world
    }
}

/// Builds simulated targets, with the faults to inject into each.
#[derive(Clone, Debug, Default)]
pub struct Simulator {
    /// Faults injected into the simulation (`fprog run --inject`).
    pub inject: Vec<Injection>,
    /// Paces the simulation to the wall clock while it says so (the
    /// REPL); `None`: as fast as it goes.
    pub pacing: Option<Arc<Pacing>>,
}

impl Builder for Simulator {
    fn build(&mut self, setup: &Setup) -> Result<Box<dyn Target>, BuildError> {
        let mut sim = Sim::new(setup).map_err(|e| BuildError::Declaration(e.to_string()))?;
        sim.inject(&self.inject)
            .map_err(|e| BuildError::Target(e.to_string()))?;
        Ok(match &self.pacing {
            Some(pacing) => Box::new(Paced::new(sim, pacing.clone())),
            None => Box::new(sim),
        })
    }
}
