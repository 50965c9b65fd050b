//! The control cycle allocates nothing: core, decoupled plant, sensors and
//! the lockstep glue, counted by a global allocator.

#[path = "suite/common/mod.rs"]
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations made by this thread (tests run on threads of their own).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_six_axis_cycle_allocates_nothing() {
    let mut ls = common::six_axis_force_task();
    // switch-overs happen outside the cycle, but must not allocate either
    let before = allocations();
    for k in 0..2000 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none());
        let _ = ls.record();
        if k == 1000 {
            ls.core.switch(2, &common::force_spec(4.0)).expect("switch");
        }
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 2000 cycles",
        after - before
    );
    // and the loop did something
    let f = ls.task_measurement();
    assert!((f[0] - 1.0).abs() < 0.05, "{f:?}");
}

#[test]
fn the_r2_hybrid_task_holds_its_force_and_allocates_nothing() {
    let mut ls = common::r2_hybrid_task();
    let before = allocations();
    for _ in 0..1500 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none(), "{:?}", out.fault);
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 1500 cycles",
        after - before
    );
    let f = ls.task_measurement();
    assert!((f[2] + 5.0).abs() < 0.05, "{f:?}");
}

#[test]
fn the_gravity_compensation_and_the_tare_allocate_nothing() {
    let mut ls = common::r2_hybrid_task();
    // a declared 2 kg tool the simulated arm does not carry, cancelled by a
    // tare of the opposite wrench: both paths run, the force stays held
    let load = fprog::robot::load::ToolLoad {
        mass: 2.0,
        com: nalgebra::Vector3::new(0.0, 0.0, 0.08),
    };
    let tip = nalgebra::Vector3::new(0.0, 0.0, 0.2);
    let weight = load.wrench_in_sensor(&ls.sensor_rotation(), &tip);
    ls.compensation.load = load;
    ls.compensation.tip = tip;
    ls.compensation.tare = weight.map(|v| -v);
    assert!(ls.compensation.is_active());
    let before = allocations();
    for _ in 0..500 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none(), "{:?}", out.fault);
        let _ = ls.record();
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 500 cycles",
        after - before
    );
    let f = ls.task_measurement();
    assert!((f[2] + 5.0).abs() < 0.05, "{f:?}");
}

/// Recording every cycle (axes, joints and a wrench sample) to a live trace
/// allocates nothing on the control thread; the writer thread does the rest.
#[test]
fn recording_a_cycle_allocates_nothing_on_the_control_thread() {
    use fprog::trace::{synthetic, JointsRecord, OnFull, Recorder, RecorderOptions, WrenchRecord};
    let path = std::env::temp_dir().join(format!("fprog-alloc-{}.mcap", std::process::id()));
    let options = RecorderOptions {
        on_full: OnFull::Wait,
        ..RecorderOptions::default()
    };
    let mut recorder =
        Recorder::create_with(&path, &synthetic::metadata(), options).expect("create");
    let mut ls = common::six_axis_force_task();
    let before = allocations();
    for _ in 0..2000 {
        ls.cycle().expect("cycle");
        let axes = ls.record();
        let joints = JointsRecord {
            t: axes.t,
            ..JointsRecord::default()
        };
        let wrench = WrenchRecord {
            t: axes.t,
            force: [axes.f_act[0], axes.f_act[1], axes.f_act[2]],
            torque: [0.0; 3],
        };
        recorder
            .cycle(&axes, &joints, Some(&wrench))
            .expect("record");
    }
    let after = allocations();
    let stats = recorder
        .finish(&synthetic::final_state(2000))
        .expect("finish");
    assert_eq!(stats.axes, 2000);
    assert_eq!(stats.wrench, 2000);
    assert_eq!(
        after - before,
        0,
        "{} allocations in 2000 recorded cycles",
        after - before
    );
    let _ = std::fs::remove_file(&path);
}

#[test]
fn a_sphere_tip_on_a_progressive_vibrating_table_allocates_nothing() {
    use fprog::sim::world::{ContactLaw, Shape, Vibration};
    use fprog::target::Simulation;
    let mut ls = common::r2_hybrid_task_with_tip(0.005);
    // Hertz-like, about 1100 N/m tangent stiffness at 5 N (the controller
    // assumes 1000 N/m): 700 N/m * 5 mm * (d / 5 mm)^1.5
    if let Some(Shape::Plane {
        law,
        vibration,
        stiffness,
        ..
    }) = Some(&mut ls.target.world_mut().objects[0].shape)
    {
        *stiffness = 700.0;
        *law = ContactLaw {
            exponent: 1.5,
            reference: 0.005,
        };
        *vibration = Vibration {
            amplitude: 1.0,
            frequency: 40.0,
        };
    }
    let before = allocations();
    for _ in 0..1500 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none(), "{:?}", out.fault);
    }
    let after = allocations();
    assert_eq!(after - before, 0, "{} allocations", after - before);
    let f = ls.task_measurement();
    assert!(f.iter().all(|v| v.is_finite()), "{f:?}");
    assert!((f[2] + 5.0).abs() < 1.0, "{f:?}");
}

/// Counts the allocations between the observer's calls at two cycles.
struct Window {
    cycle: usize,
    from: usize,
    to: usize,
    start: usize,
    counted: Option<usize>,
}

impl Window {
    /// Counting from the observer's call at cycle `from` to that at `to`.
    fn between(from: usize, to: usize) -> Window {
        Window {
            cycle: 0,
            from,
            to,
            start: 0,
            counted: None,
        }
    }
}

impl fprog::interp::Observer for Window {
    fn cycle(
        &mut self,
        _: &fprog::trace::AxesRecord,
        _: &fprog::trace::JointsRecord,
        _: Option<&fprog::trace::WrenchRecord>,
    ) -> Result<(), String> {
        self.cycle += 1;
        if self.cycle == self.from {
            self.start = allocations();
        } else if self.cycle == self.to {
            self.counted = Some(allocations() - self.start);
        }
        Ok(())
    }
    fn event(&mut self, _: f64, _: u32, _: &str) {}
}

/// The interpreter's cycle allocates nothing either: a force task held
/// while a `wait until` evaluates its condition every cycle (a reading, a
/// comparison with units, `and`), then a guarded `move lin ... until`
/// planning and evaluating its own each cycle. Counted between the
/// observer's calls at cycles 200 and 700 (the wait) and 800 and 1300
/// (the move), so that what a statement does once when it starts is not.
#[test]
fn the_interpreter_cycle_with_until_conditions_allocates_nothing() {
    let program = "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n\
        sensor ft = force_torque(period: 2 ms, delay: 4 ms, bandwidth: 120/s)\n\
        world {\n    spring(axis: z, at: 0 mm, stiffness: 2000 N/m)\n}\n\
        task press in base {\n    z: force(2 N, stiffness: 2000 N/m, c: 50/s)\n}\n\
        let limit = 50 N\n\
        with press {\n\
            wait until force.z > limit and pos.z < 1 m timeout 1.5 s else {}\n\
            move lin to trans(20 mm, 0 mm, 0 mm) speed 10 mm/s until abs(force.z) > 2 * limit\n\
        }\n";
    let checked = fprog::check::check_source("alloc.fprog", program, &Default::default())
        .expect("the program checks");
    for (from, to) in [(200, 700), (800, 1300)] {
        let mut window = Window::between(from, to);
        let outcome = fprog::run::run_checked(
            &checked,
            &Default::default(),
            &mut window,
            &mut std::io::sink(),
        )
        .map_err(|_| "the program fails")
        .expect("runs");
        assert!(outcome.cycles > 1300, "{} cycles", outcome.cycles);
        assert_eq!(
            window.counted,
            Some(0),
            "allocations from cycle {from} to {to}"
        );
    }
}

/// A `move lin` on the r2 allocates nothing while it runs either: the
/// joints its path check solved are kept in a buffer sized when the move
/// starts, and the joint interface takes them from it. Counted between the
/// observer's calls at cycles 500 and 1300, within the 1.9 s line (cycles
/// 407 to 1356; the move ptp before it takes 0.81 s), and again in a run
/// whose buffer holds only the line's first 100 samples (the joint
/// interface solves the rest), and on a target whose clock runs on its own,
/// where the check runs ahead of the motion in the cycles and fills the
/// buffer then.
#[test]
fn a_line_on_the_r2_allocates_nothing_while_it_runs() {
    let program = "use std.manutec_r2\n\
        robot = manutec_r2(cycle: 2 ms)\n\
        frame above = base * trans(600 mm, 0 mm, 450 mm) * rot_x(180 deg)\n\
        move ptp to above * trans(0 mm, -150 mm, 0 mm)\n\
        move lin to above * trans(0 mm, 150 mm, 0 mm) speed 200 mm/s\n";
    let checked = fprog::check::check_source("alloc.fprog", program, &Default::default())
        .expect("the program checks");
    let all = fprog::interp::CHECKED_JOINTS_BOUND;
    for (bound, paced) in [(all, false), (100, false), (all, true)] {
        let (from, to) = (500, 1300);
        let mut window = Window::between(from, to);
        let builder: Box<dyn fprog::target::Builder> = if paced {
            Box::new(common::PacedSimulator)
        } else {
            Box::new(fprog::sim::target::Simulator::default())
        };
        let mut interp = fprog::interp::Interpreter::new(
            checked.sources.clone(),
            builder,
            Box::new(&mut window),
            Box::new(std::io::sink()),
        );
        interp.set_checked_joints_bound(bound);
        let outcome = interp
            .run(&checked)
            .map_err(|_| "the program fails")
            .expect("runs");
        let solved = interp.ik_solves();
        drop(interp);
        assert!(outcome.cycles > to as u64, "{} cycles", outcome.cycles);
        assert_eq!(
            window.counted,
            Some(0),
            "allocations from cycle {from} to {to}, bound {bound}, paced {paced}"
        );
        // the line's 950 samples were taken from the check up to the bound,
        // and solved beyond it
        match bound {
            100 => assert!((840..=860).contains(&solved), "{solved} solved"),
            _ => assert!(solved < 5, "{solved} solved"),
        }
    }
}

/// Both ends of the serial link over a pseudo-terminal: the robot side's
/// session (watchdog, simulation, frames) on its thread, the host's cycle
/// (the runtime on the serial target) on this one, 2000 cycles each,
/// allocate nothing; and the force over the link is the simulation's.
#[test]
fn both_ends_of_the_serial_link_allocate_nothing() {
    use fprog::link::host::connect_port;
    use fprog::link::io::Receiver;
    use fprog::link::robot::{RobotOptions, RobotSide};
    use fprog::link::{hello_of, Clock};
    use fprog::target::Target;
    use std::sync::atomic::AtomicBool;

    let setup = common::six_axis_setup();
    let mut sim = fprog::sim::target::Sim::new(&setup).expect("valid setup");
    let model = sim.model();
    let (hello, joints) = hello_of(&setup, &model, Clock::Host);
    let (mut robot_port, host_port) = serialport::TTYPort::pair().expect("a pty pair");
    // the slave stays open until the robot side is done, as robot-sim keeps
    // it: the host's leaving is no broken pipe
    let _slave = host_port.try_clone_native().expect("a second descriptor");
    let robot = std::thread::spawn(move || {
        let side = RobotSide {
            hello,
            joints,
            options: RobotOptions {
                clock: Clock::Host,
                ..RobotOptions::default()
            },
        };
        let stop = AtomicBool::new(false);
        let mut receiver = Receiver::default();
        let before = allocations();
        let (_, stats) = side
            .serve(&mut robot_port, &mut receiver, &mut sim, &stop)
            .expect("the session runs");
        (allocations() - before, stats)
    });
    let target = connect_port(host_port, &hello, model).expect("connected");
    let mut ls = common::six_axis_force_task_on(target);
    let before = allocations();
    for _ in 0..2000 {
        let out = ls.cycle().expect("cycle");
        assert!(out.fault.is_none());
    }
    let after = allocations();
    let over_the_link = ls.task_measurement();
    drop(ls); // the host says goodbye: the session ends
    let (robot_allocations, stats) = robot.join().expect("the robot side");
    assert_eq!(
        after - before,
        0,
        "{} allocations on the host",
        after - before
    );
    assert_eq!(
        robot_allocations, 0,
        "{robot_allocations} on the robot side"
    );
    assert_eq!((stats.cycles, stats.missing), (2000, 0), "{stats:?}");
    // the same cycles in process: the same forces, to the bit
    let mut ls = common::six_axis_force_task();
    for _ in 0..2000 {
        ls.cycle().expect("cycle");
    }
    assert_eq!(over_the_link, ls.task_measurement());
}
