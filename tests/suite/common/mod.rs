//! Shared test fixture: a six-axis task on the decoupled plant.

#![allow(dead_code)]

use fprog::control::{
    AxisDefaults, Contact, ControllerSpec, Feedback, Filter, Law, LoopParams, Mode, TaskCore,
};
use fprog::runtime::Lockstep;
use fprog::sim::target::Sim;
use fprog::sim::world::{ContactLaw, Object, Shape, Vibration, World};
use fprog::spec::{ForceSensorSpec, RobotConfig, Setup};

/// The decoupled robot's axis defaults (1 m/s, 1000 m/s², 50 mm, 1000 N,
/// the paper's 50/s and 0.75 servo) with an ideal sensor.
pub const BARE_AXIS: AxisDefaults = AxisDefaults {
    v_max: 1.0,
    a_max: 1000.0,
    max_correction: 0.05,
    max_force: 1000.0,
    servo_omega: 50.0,
    servo_zeta: 0.75,
    sensor_delay: 0.0,
    sensor_bandwidth: None,
};

/// The predictive second-order force controller with k_s = 1000 N/m.
pub fn force_spec(f_des: f64) -> ControllerSpec {
    ControllerSpec::new(Mode::Force {
        f_des,
        params: LoopParams {
            contact: Contact::Stiffness(1000.0),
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
    six_axis_force_task_on(Sim::new(&six_axis_setup()).expect("valid config"))
}

/// The decoupled plant of [`six_axis_force_task`] with its springs and
/// sensor.
pub fn six_axis_setup() -> Setup {
    let sensor = ForceSensorSpec {
        range: 1e4,
        ..ForceSensorSpec::new(0.007, 0.010, Some(120.0))
    };
    let config = Setup {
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
                        law: ContactLaw::LINEAR,
                    },
                })
                .collect(),
        },
        seed: 7,
    };
    config
}

/// The force task of [`six_axis_force_task`] on `target` (built from
/// [`six_axis_setup`]).
pub fn six_axis_force_task_on<T: fprog::target::Target>(target: T) -> Lockstep<T> {
    let defaults = AxisDefaults {
        sensor_delay: 0.010,
        sensor_bandwidth: Some(120.0),
        ..BARE_AXIS
    };
    let mut ls = Lockstep::new(TaskCore::new(0.002, |_| defaults), target);
    for i in 0..6 {
        ls.core
            .switch(i, &force_spec(1.0 + i as f64))
            .expect("valid spec");
    }
    ls
}

/// The simulated Manutec r2 with its tool pointing down onto a table
/// (2260 N/m) at the grinding pose (600 mm, 0 mm, 400 mm), reached from home
/// by a joint ramp, and a hybrid six-axis task in base: z in force control
/// (pressing down, -5 N in base), x and y in velocity control (at rest),
/// rx ry rz in impedance control.
pub fn r2_hybrid_task() -> Lockstep<Sim> {
    r2_hybrid_task_with_tip(0.0)
}

/// [`r2_hybrid_task`] with a sphere tip of `tip_radius` (m).
pub fn r2_hybrid_task_with_tip(tip_radius: f64) -> Lockstep<Sim> {
    use fprog::target::Target;
    let table = Object {
        name: None,
        shape: Shape::Plane {
            point: nalgebra::Vector3::new(0.6, 0.0, 0.4),
            normal: nalgebra::Vector3::z(),
            stiffness: 2260.0,
            friction: 0.0,
            law: ContactLaw::LINEAR,
            vibration: Vibration::NONE,
        },
    };
    let config = Setup {
        robot: RobotConfig::ManutecR2 {
            load: 0.0,
            load_com: None,
            tip_radius,
            friction: 1.0,
        },
        cycle: 0.002,
        force_sensor: Some(ForceSensorSpec {
            range: 1e4,
            ..ForceSensorSpec::new(0.007, 0.010, Some(120.0))
        }),
        distance_sensors: vec![],
        world: World {
            objects: vec![table],
        },
        seed: 7,
    };
    let sim = Sim::new(&config).expect("valid config");
    let model = sim.model();
    let home = sim.measurement().q_des;
    let down = fprog::robot::six_of(&nalgebra::Isometry3::from_parts(
        nalgebra::Translation3::new(0.6, 0.0, 0.4),
        nalgebra::UnitQuaternion::from_axis_angle(
            &nalgebra::Vector3::x_axis(),
            std::f64::consts::PI,
        ),
    ));
    let target = model.pose_to_joints(&down, &home).expect("reachable");
    let defaults = |i: usize| AxisDefaults {
        v_max: if i < 3 { 0.25 } else { 0.5 },
        a_max: if i < 3 { 2.0 } else { 5.0 },
        max_correction: if i < 3 { 0.05 } else { 0.5 },
        max_force: 1000.0,
        servo_omega: 50.0,
        servo_zeta: 0.75,
        sensor_delay: 0.010,
        sensor_bandwidth: Some(120.0),
    };
    let mut ls = Lockstep::new(TaskCore::new(0.002, defaults), sim);
    ls.plan = down;
    // a smooth joint ramp from home down to the table, then a rest
    let n = 1500;
    for k in 0..=n + 250 {
        let s = (k.min(n) as f64 / n as f64 * std::f64::consts::PI).cos() * -0.5 + 0.5;
        ls.plan_joints = Some(core::array::from_fn(|i| {
            home[i] + s * (target[i] - home[i])
        }));
        ls.cycle().expect("reaching the table");
    }
    let velocity = ControllerSpec::new(Mode::Velocity { v: 0.0 });
    ls.core.switch(0, &velocity).expect("valid");
    ls.core.switch(1, &velocity).expect("valid");
    ls.core.switch(2, &force_spec(-5.0)).expect("valid");
    for i in 3..6 {
        let mut params = match force_spec(0.0).mode {
            Mode::Force { params, .. } => params,
            _ => unreachable!(),
        };
        params.contact = Contact::Stiffness(50.0);
        ls.core
            .switch(
                i,
                &ControllerSpec::new(Mode::Impedance {
                    k_rel: 1.0,
                    f_des: 0.0,
                    params,
                }),
            )
            .expect("valid");
    }
    ls
}

/// Checks and runs a program from this source tree (programs/, programs/examples/), and
/// returns its trace, with the final state as the recorder would store it.
pub fn run_program(path: &std::path::Path) -> fprog::trace::Trace {
    use fprog::trace::{FinalState, Outcome, Trace};
    let checked = fprog::check::check_path(path, &fprog::check::Options::default())
        .unwrap_or_else(|r| panic!("{} rejected: {:?}", path.display(), r.diags));
    let mut trace = Trace::default();
    let outcome = fprog::run::run_checked(
        &checked,
        &fprog::run::RunOptions::default(),
        &mut trace,
        &mut Vec::new(),
    )
    .unwrap_or_else(|_| panic!("{} failed at run time", path.display()));
    let last = trace.axes.last().map_or([0.0; 6], |r| r.p_act);
    let state = FinalState {
        t: outcome.time,
        p_act: last,
        outcome: Outcome::Ok,
    };
    trace
        .metadata
        .insert(fprog::trace::meta::FINAL.to_string(), state.record());
    trace
}

/// A path below the crate's root.
pub fn source(relative: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// A program checked and run from its source: its trace, what it printed,
/// and the runtime error it stopped with (message, line), if any.
pub struct SourceRun {
    pub trace: fprog::trace::Trace,
    pub printed: String,
    pub error: Option<(String, usize)>,
}

/// Checks and runs `program` (panics if the checker rejects it).
pub fn run_source(program: &str) -> SourceRun {
    use fprog::interp::Failure;
    let checked = fprog::check::check_source("test.fprog", program, &Default::default())
        .unwrap_or_else(|r| panic!("rejected: {:?}", r.diags));
    let mut trace = fprog::trace::Trace::default();
    let mut out = Vec::new();
    let result = fprog::run::run_checked(&checked, &Default::default(), &mut trace, &mut out);
    let error = match result {
        Ok(_) => None,
        Err(Failure::Runtime { diag, sources, .. }) => {
            Some((diag.message.clone(), sources.line_col(diag.span).0))
        }
        Err(other) => panic!("{other:?}"),
    };
    SourceRun {
        trace,
        printed: String::from_utf8(out).expect("utf-8"),
        error,
    }
}

/// Runs a program that must finish: its trace and what it printed.
pub fn run_ok(program: &str) -> (fprog::trace::Trace, String) {
    let run = run_source(program);
    if let Some((message, line)) = &run.error {
        panic!("run failed at line {line}: {message}\n{}", run.printed);
    }
    (run.trace, run.printed)
}

/// Runs a program that must stop at run time: its trace, the message and
/// the line it stopped at.
pub fn run_failing(program: &str) -> (fprog::trace::Trace, String, usize) {
    let run = run_source(program);
    let (message, line) = run.error.expect("a runtime error");
    (run.trace, message, line)
}

/// A REPL engine writing into buffers (output, errors), plain and 100
/// columns wide, for tests that drive it input by input.
pub fn buffered_engine() -> (
    fprog::repl::engine::Engine,
    std::rc::Rc<std::cell::RefCell<Vec<u8>>>,
    std::rc::Rc<std::cell::RefCell<Vec<u8>>>,
) {
    use fprog::repl::engine::{Engine, Sink};
    use std::cell::RefCell;
    use std::rc::Rc;
    let out = Rc::new(RefCell::new(Vec::new()));
    let err = Rc::new(RefCell::new(Vec::new()));
    let style = fprog::diag::Style {
        color: false,
        width: 100,
    };
    let engine = Engine::new(
        Default::default(),
        style,
        Sink::Buffer(out.clone()),
        Sink::Buffer(err.clone()),
    );
    (engine, out, err)
}

/// The messages of the errors the checker reports for `program` (empty
/// if accepted).
pub fn rejected_messages(program: &str) -> Vec<String> {
    use fprog::check::{check_source, Options};
    match check_source("test.fprog", program, &Options::default()) {
        Ok(_) => Vec::new(),
        Err(r) => r
            .diags
            .iter()
            .filter(|d| d.is_error())
            .map(|d| d.message.clone())
            .collect(),
    }
}

/// The codes of the errors the checker reports for `program` (empty if
/// accepted).
pub fn rejected_codes(program: &str) -> Vec<String> {
    use fprog::check::{check_source, Options};
    match check_source("test.fprog", program, &Options::default()) {
        Ok(_) => Vec::new(),
        Err(r) => r
            .diags
            .iter()
            .filter(|d| d.is_error())
            .map(|d| d.code.to_string())
            .collect(),
    }
}

/// Builds the simulation as a target whose clock runs on its own
/// (`Target::paced`), as a robot's behind a link does: the interpreter checks
/// a line ahead of the motion, a few samples a cycle, instead of all before it.
pub struct PacedSimulator;

impl fprog::target::Builder for PacedSimulator {
    fn build(
        &mut self,
        setup: &fprog::spec::Setup,
    ) -> Result<Box<dyn fprog::target::Target>, fprog::target::BuildError> {
        let mut simulator = fprog::sim::target::Simulator::default();
        let inner = fprog::target::Builder::build(&mut simulator, setup)?;
        Ok(Box::new(PacedSim(inner)))
    }
}

/// A simulation that says its clock runs on its own.
pub struct PacedSim(Box<dyn fprog::target::Target>);

impl fprog::target::Target for PacedSim {
    fn cycle(&self) -> f64 {
        self.0.cycle()
    }
    fn step(&mut self, set_points: &fprog::target::SetPoints) -> fprog::target::Cycle {
        self.0.step(set_points)
    }
    fn measurement(&self) -> &fprog::target::Measurement {
        self.0.measurement()
    }
    fn model(&self) -> fprog::target::RobotModel {
        self.0.model()
    }
    fn simulation(&mut self) -> Option<&mut dyn fprog::target::Simulation> {
        self.0.simulation()
    }
    fn notices(&mut self, notice: &mut dyn FnMut(&str)) {
        self.0.notices(notice)
    }
    fn paced(&self) -> bool {
        true
    }
}

/// One lock for the cases that keep to the wall clock (the serial link's
/// fault cases, in real time over a pseudo-terminal) and the cases that
/// keep both cores busy for seconds (hundreds of child processes on
/// damaged traces, long path checks interrupted): neither runs beside
/// the other. The pty's bytes pass a kernel worker of no real-time
/// priority, which busy cores delay by milliseconds: with the heavy cases
/// beside them, every attempt of eleven link cases failed on their late
/// frames on a 2-core machine.
pub fn wall_clock() -> std::sync::MutexGuard<'static, ()> {
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// splitmix64: a small deterministic generator, the same numbers on every
/// run, for the suite's sampled cases.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}
