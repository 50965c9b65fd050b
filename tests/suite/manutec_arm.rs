//! The simulated Manutec r2's joint dynamics under its position servos:
//! holding against gravity, following steps, friction's slowing of small
//! moves, the tool tip's response against the paper's model (eq. 5),
//! deflection under an external force, faults, and no allocation per cycle.

use fprog::robot::manutec::home;
use fprog::sim::manutec::{
    Arm, ArmFault, ArmParams, Friction, Integrator, JointCommand, SplitParts,
};
use nalgebra::{Matrix6, Vector6};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts the allocations made by the current thread.
struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get() + 1));
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

const CYCLE: f64 = 0.002;

fn cycles(seconds: f64) -> usize {
    (seconds / CYCLE).round() as usize
}

/// Step-response figures of a signal normalised to 0 before and 1 at the target.
#[derive(Debug)]
struct Response {
    /// 10 % to 90 % (s).
    rise_time: f64,
    /// Peak above 1.
    overshoot: f64,
}

fn figures(samples: &[f64]) -> Response {
    let first = |level: f64| {
        samples
            .iter()
            .position(|&x| x >= level)
            .unwrap_or(samples.len()) as f64
            * CYCLE
    };
    let peak = samples.iter().cloned().fold(f64::MIN, f64::max);
    Response {
        rise_time: first(0.9) - first(0.1),
        overshoot: (peak - 1.0).max(0.0),
    }
}

/// The paper's position-loop model G_r (eq. 5, omega 50/s, zeta 0.75) sampled every cycle.
fn paper_model(seconds: f64) -> Vec<f64> {
    let (omega, zeta, h) = (50.0f64, 0.75f64, 1e-5);
    let (mut x, mut v) = (0.0, 0.0);
    let per_cycle = (CYCLE / h).round() as usize;
    (0..cycles(seconds))
        .map(|_| {
            for _ in 0..per_cycle {
                v += h * (omega * omega * (1.0 - x) - 2.0 * zeta * omega * v);
                x += h * v;
            }
            x
        })
        .collect()
}

/// Normalised response of the measured angle of `joint` to a step of `size` rad from home.
fn joint_step(params: &ArmParams, joint: usize, size: f64, seconds: f64) -> (Vec<f64>, Arm) {
    let mut arm = Arm::new(params);
    let start = arm.q_measured();
    let mut target = start;
    target[joint] += size;
    let cmd = JointCommand::hold(target);
    let mut out = Vec::new();
    for _ in 0..cycles(seconds) {
        arm.step(&cmd, &Vector6::zeros()).expect("no fault");
        out.push((arm.q_measured()[joint] - start[joint]) / size);
    }
    (out, arm)
}

#[test]
fn holds_still_at_home_under_gravity() {
    for load in [0.0, 15.0] {
        let params = ArmParams::r3().with_load(load);
        let mut arm = Arm::new(&params);
        let (q0, measured0) = (arm.q(), arm.q_measured());
        assert!((measured0 - home()).amax() < 1e-12);
        // The gear springs of axes 1-3 carry gravity: the links sag below the encoders' reading.
        assert!(
            (q0 - measured0).amax() > 1e-5,
            "no gravity deflection with load {load}"
        );
        let hold = JointCommand::hold(home());
        for _ in 0..cycles(2.0) {
            arm.step(&hold, &Vector6::zeros()).expect("no fault");
        }
        let drift = (arm.q() - q0).amax();
        assert!(drift < 1e-5, "drift {drift} rad with load {load} kg");
        assert!(
            arm.currents().amax() > 0.1,
            "gravity must be held by motor current"
        );
    }
}

#[test]
fn follows_a_joint_step_with_no_steady_state_error() {
    let params = ArmParams::r3();
    for joint in 0..6 {
        let (response, arm) = joint_step(&params, joint, 0.05, 3.0);
        let r = figures(&response);
        println!(
            "joint {} 0.05 rad step: {r:?}, servo error at 3 s {:e} rad",
            joint + 1,
            arm.servo_error()[joint]
        );
        assert!(
            arm.servo_error().amax() < 1e-4,
            "joint {}: steady-state error {}",
            joint + 1,
            arm.servo_error()
        );
        assert!(
            r.rise_time > 0.02 && r.rise_time < 0.12,
            "joint {}: rise time {}",
            joint + 1,
            r.rise_time
        );
        assert!(
            r.overshoot < 0.1,
            "joint {}: overshoot {}",
            joint + 1,
            r.overshoot
        );
    }
}

#[test]
fn friction_slows_small_steps() {
    let params = ArmParams::r3();
    let mut frictionless = params;
    for drive in frictionless.drives.iter_mut() {
        drive.friction = Friction::new(0.0, 0.0, 1.0);
    }
    for joint in [1, 2, 4] {
        let (small, _) = joint_step(&params, joint, 1e-4, 0.5);
        // 2 mrad: large against friction, small enough not to saturate the current.
        let (large, _) = joint_step(&params, joint, 2e-3, 0.5);
        let t = cycles(0.04);
        println!(
            "joint {}: at 40 ms small {:.3}, large {:.3}",
            joint + 1,
            small[t],
            large[t]
        );
        assert!(
            small[t] < 0.8 * large[t],
            "joint {}: small {} vs large {}",
            joint + 1,
            small[t],
            large[t]
        );
        // Without friction the servo is linear: both normalised responses coincide.
        let (small, _) = joint_step(&frictionless, joint, 1e-4, 0.1);
        let (large, _) = joint_step(&frictionless, joint, 2e-3, 0.1);
        assert!(
            (small[t] - large[t]).abs() < 0.02,
            "joint {}: frictionless {} vs {}",
            joint + 1,
            small[t],
            large[t]
        );
    }
}

/// Normalised z response of the tool tip to a Cartesian step of `size` m (through J^-1).
fn cartesian_z_step(size: f64, seconds: f64) -> Vec<f64> {
    let mut arm = Arm::new(&ArmParams::r3());
    let q0 = arm.q_measured();
    let z0 = arm.tool_pose().translation.z;
    let twist = Vector6::new(0.0, 0.0, size, 0.0, 0.0, 0.0);
    let dq = arm
        .kinematics()
        .twist_to_joint(&q0, &twist)
        .expect("home is regular");
    let cmd = JointCommand::hold(q0 + dq);
    (0..cycles(seconds))
        .map(|_| {
            arm.step(&cmd, &Vector6::zeros()).expect("no fault");
            (arm.tool_pose().translation.z - z0) / size
        })
        .collect()
}

#[test]
fn tool_z_step_resembles_the_papers_model() {
    let model = figures(&paper_model(0.5));
    let one_mm = cartesian_z_step(1e-3, 0.5);
    let arm = figures(&one_mm);
    let small = figures(&cartesian_z_step(1e-4, 0.5));
    println!("paper model: {model:?}\n1 mm z step: {arm:?}\n0.1 mm z step: {small:?}");
    assert!(
        (arm.rise_time / model.rise_time - 1.0).abs() < 0.6,
        "rise time {} vs {}",
        arm.rise_time,
        model.rise_time
    );
    assert!(arm.overshoot < 0.1, "overshoot {}", arm.overshoot);
    assert!(
        (one_mm[cycles(0.3)] - 1.0).abs() < 0.05,
        "at 300 ms {}",
        one_mm[cycles(0.3)]
    );
    assert!(
        small.rise_time > arm.rise_time,
        "friction must slow the 0.1 mm step"
    );
}

#[test]
fn external_force_deflects_the_tool_along_the_force() {
    let params = ArmParams::r3();
    let mut arm = Arm::new(&params);
    let hold = JointCommand::hold(home());
    let before = arm.tool_pose().translation.vector;
    let force = Vector6::new(30.0, -40.0, -200.0, 0.0, 0.0, 0.0);
    for _ in 0..cycles(3.0) {
        arm.step(&hold, &force).expect("no fault");
    }
    let deflection = arm.tool_pose().translation.vector - before;
    // Static prediction: the gears of axes 1-3 yield by (c i²)^-1 J^T F; the servos hold the motors.
    let kin = arm.kinematics();
    let jacobian = kin.jacobian(&arm.q());
    let compliance = Matrix6::from_diagonal(&Vector6::from_fn(|j, _| {
        params.drives[j].spring.map_or(0.0, |s| {
            1.0 / (s.stiffness * params.drives[j].gear_ratio.powi(2))
        })
    }));
    let predicted = (jacobian * compliance * jacobian.transpose() * force)
        .fixed_rows::<3>(0)
        .into_owned();
    println!(
        "deflection {deflection:?}, predicted {predicted:?}, servo error {:?}",
        arm.servo_error()
    );
    assert!(
        deflection.dot(&force.fixed_rows::<3>(0)) > 0.0,
        "the tool gives way against the force"
    );
    assert!(
        (deflection - predicted).norm() < 0.15 * predicted.norm(),
        "deflection {deflection} vs {predicted}"
    );
    assert!(
        arm.servo_error().fixed_rows::<3>(0).amax() < 1e-4,
        "integral action restores the motor angles"
    );
}

#[test]
fn faults_are_typed_and_states_stay_finite() {
    let params = ArmParams::r3();
    let mut arm = Arm::new(&params);
    let mut bad = JointCommand::hold(home());
    bad.q_des[2] = f64::NAN;
    assert_eq!(
        arm.step(&bad, &Vector6::zeros()),
        Err(ArmFault::NonFiniteInput)
    );
    let infinite = Vector6::new(f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert_eq!(
        arm.step(&JointCommand::hold(home()), &infinite),
        Err(ArmFault::NonFiniteInput)
    );
    assert!(arm.q().iter().all(|x| x.is_finite()));

    // Joint 1 commanded beyond its 170° range is stopped at the range.
    let mut beyond = home();
    beyond[0] = 3.1;
    let mut fault = None;
    for _ in 0..cycles(3.0) {
        if let Err(f) = arm.step(&JointCommand::hold(beyond), &Vector6::zeros()) {
            fault = Some(f);
            break;
        }
    }
    match fault {
        Some(ArmFault::JointLimit { joint: 0, q }) => {
            assert!((q - 170f64.to_radians()).abs() < 1e-12)
        }
        other => panic!("expected a joint 1 limit, got {other:?}"),
    }
    // A huge finite command and wrench keep every state finite.
    let mut arm = Arm::new(&params);
    let wild = JointCommand {
        q_des: Vector6::repeat(1e6),
        qd_des: Vector6::repeat(-1e9),
        qdd_des: Vector6::repeat(1e12),
    };
    for _ in 0..cycles(0.5) {
        let _ = arm.step(&wild, &Vector6::repeat(1e7));
        assert!(arm
            .q()
            .iter()
            .chain(arm.qd().iter())
            .chain(arm.currents().iter())
            .all(|x| x.is_finite()));
    }
    assert!(
        arm.currents().amax() <= 9.0,
        "current beyond its limit: {}",
        arm.currents()
    );
}

#[test]
fn step_is_deterministic_and_allocates_nothing() {
    let params = ArmParams::r3().with_load(5.0);
    let mut a = Arm::new(&params);
    let mut b = Arm::new(&params);
    let mut target = home();
    target[1] += 0.01;
    let cmd = JointCommand {
        q_des: target,
        qd_des: Vector6::repeat(0.01),
        qdd_des: Vector6::repeat(0.1),
    };
    let wrench = Vector6::new(1.0, 2.0, -3.0, 0.1, 0.0, 0.2);
    let before = ALLOCATIONS.with(Cell::get);
    for _ in 0..500 {
        let _ = a.step(&cmd, &wrench);
        let _ = a.servo_error();
        let _ = a.tool_pose();
    }
    let allocations = ALLOCATIONS.with(Cell::get) - before;
    assert_eq!(allocations, 0, "step allocated {allocations} times");
    for _ in 0..500 {
        let _ = b.step(&cmd, &wrench);
    }
    assert_eq!(a.q(), b.q());
    assert_eq!(a.motor_angles(), b.motor_angles());
}

#[test]
fn pressing_a_stiff_surface_settles() {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
    let mut params = ArmParams::r3();
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let grinding = Isometry3::from_parts(Translation3::new(0.6, -0.1, 0.4), down);
    params.q_initial = params
        .kinematics
        .ik(&grinding, &home())
        .expect("grinding pose");
    params.tune();
    let mut arm = Arm::new(&params);
    let kin = *arm.kinematics();
    // Surface at the tool tip's start height; the set point 2 mm below it.
    let surface = arm.tool_pose().translation.z;
    let stiffness = 12_000.0;
    let pressed = grinding * Isometry3::translation(0.0, 0.0, 0.002);
    let target = kin.ik(&pressed, &params.q_initial).expect("2 mm below");
    let command = JointCommand::hold(target);
    let mut forces = Vec::new();
    for _ in 0..cycles(2.0) {
        let depth = (surface - arm.tool_pose().translation.z).max(0.0);
        let wrench = Vector6::new(0.0, 0.0, stiffness * depth, 0.0, 0.0, 0.0);
        arm.step(&command, &wrench).expect("no fault");
        forces.push(wrench[2]);
    }
    let last = &forces[forces.len() - cycles(0.2)..];
    let (low, high) = last
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &f| (l.min(f), h.max(f)));
    println!("contact force settles between {low:.3} and {high:.3} N");
    assert!(
        low > 0.5 * stiffness * 0.002 && high <= stiffness * 0.002,
        "force {low}..{high} N"
    );
    assert!(
        high - low < 0.01 * high,
        "force still varying: {low}..{high} N"
    );
}

/// The figures of the report: `cargo test --test suite manutec_arm:: -- --ignored --nocapture`.
#[test]
#[ignore = "prints the step-response table"]
fn step_response_table() {
    let params = ArmParams::r3();
    for (j, g) in params.gains.iter().enumerate() {
        println!(
            "joint {}: kp {:.1}/s, ks {:.4} A s/rad, Ts {:.4} s",
            j + 1,
            g.kp,
            g.ks,
            g.ts
        );
    }
    for joint in 0..6 {
        for size in [1e-2, 1e-3, 1e-4] {
            let (response, arm) = joint_step(&params, joint, size, 1.0);
            let r = figures(&response);
            println!(
                "joint {} step {size:e} rad: rise {:.0} ms, overshoot {:.1} %, error at 1 s {:.1} %",
                joint + 1,
                r.rise_time * 1e3,
                r.overshoot * 100.0,
                arm.servo_error()[joint] / size * 100.0
            );
        }
    }
    let model = figures(&paper_model(0.5));
    println!(
        "paper model: rise {:.0} ms, overshoot {:.1} %",
        model.rise_time * 1e3,
        model.overshoot * 100.0
    );
    for size in [1e-3, 1e-4] {
        let z = cartesian_z_step(size, 0.5);
        let r = figures(&z);
        println!(
            "tool z step {size:e} m: rise {:.0} ms, overshoot {:.1} %, at 100 ms {:.3}, at 300 ms {:.3}",
            r.rise_time * 1e3,
            r.overshoot * 100.0,
            z[cycles(0.1)],
            z[cycles(0.3)]
        );
    }
}

/// The arm pressing its tool onto a stiff plane (12,000 N/m, the table of
/// `grinding.fprog`) and sliding along it, with `substeps` sub-steps per
/// 2 ms cycle: the link angles and the contact force at every cycle, or
/// `None` if the simulation diverged.
fn pressing_run(substeps: usize) -> Option<Vec<(Vector6<f64>, f64)>> {
    pressing_run_with(substeps, Integrator::SemiImplicitEuler)
}

/// [`pressing_run`] with the sub-steps integrated by `integrator`.
fn pressing_run_with(substeps: usize, integrator: Integrator) -> Option<Vec<(Vector6<f64>, f64)>> {
    pressing_run_of(ArmParams {
        substeps,
        integrator,
        ..ArmParams::r3()
    })
}

/// [`pressing_run`] of an arm of `params`.
fn pressing_run_of(params: ArmParams) -> Option<Vec<(Vector6<f64>, f64)>> {
    let kinematics = params.kinematics;
    let mut arm = Arm::new(&params);
    let start = arm.q_measured();
    let tip = kinematics.fk(&arm.q()).translation.vector;
    let (plane, stiffness) = (tip.z - 0.002, 12_000.0);
    let inverse = kinematics.jacobian(&start).try_inverse().expect("regular");
    // The tip's path: 7 mm down in 0.4 s, 50 mm along y in 0.6 s, held 0.5 s.
    let smooth = |t: f64| -> (f64, f64, f64) {
        let s = t.clamp(0.0, 1.0);
        let pi = std::f64::consts::PI;
        let (x, v, a) = (
            0.5 - 0.5 * (pi * s).cos(),
            0.5 * pi * (pi * s).sin(),
            0.5 * pi * pi * (pi * s).cos(),
        );
        if (0.0..=1.0).contains(&t) {
            (x, v, a)
        } else {
            (x, 0.0, 0.0)
        }
    };
    let contact = |q: &Vector6<f64>, _: &Vector6<f64>| {
        let depth = plane - kinematics.fk(q).translation.vector.z;
        Vector6::new(0.0, 0.0, stiffness * depth.max(0.0), 0.0, 0.0, 0.0)
    };
    let mut out = Vec::new();
    for n in 0..cycles(1.5) {
        let t = (n + 1) as f64 * CYCLE;
        let (down, up) = (smooth(t / 0.4), smooth((t - 0.4) / 0.6));
        let path = |i: usize| {
            Vector6::new(
                0.0,
                0.05 * [up.0, up.1 / 0.6, up.2 / 0.36][i],
                -0.007 * [down.0, down.1 / 0.4, down.2 / 0.16][i],
                0.0,
                0.0,
                0.0,
            )
        };
        let cmd = JointCommand {
            q_des: start + inverse * path(0),
            qd_des: inverse * path(1),
            qdd_des: inverse * path(2),
        };
        if let Err(ArmFault::Diverged) = arm.step_in_contact(&cmd, contact) {
            return None;
        }
        out.push((arm.q(), contact(&arm.q(), &arm.qd())[2]));
    }
    Some(out)
}

/// The default eight sub-steps of 0.25 ms against 64: the link angles
/// and the contact force of a pressing and sliding tool converge about as
/// a first-order scheme does as the sub-step shrinks (each halving cuts the
/// largest difference from the 64-step run by 1.5 to 3.5 as measured;
/// asserted: by at least 1.4), and eight are within 0.4 mrad and 0.15 N
/// of it (measured: 0.29 mrad, 0.11 N at a 60 N press). Printed: the
/// differences with 2 to 32 sub-steps (none diverges).
#[test]
fn sub_steps_converge_and_eight_are_near_sixty_four() {
    let reference = pressing_run(64).expect("stable");
    let peak = reference.iter().map(|(_, f)| *f).fold(0.0, f64::max);
    assert!(peak > 50.0, "the tool presses: {peak} N");
    let mut differences = Vec::new();
    for substeps in [2, 4, 8, 16, 32] {
        let Some(run) = pressing_run(substeps) else {
            println!("{substeps} sub-steps: diverged");
            differences.push((f64::INFINITY, f64::INFINITY));
            continue;
        };
        let (mut angle, mut force) = (0.0f64, 0.0f64);
        for ((q, f), (q_ref, f_ref)) in run.iter().zip(&reference) {
            angle = angle.max((q - q_ref).amax());
            force = force.max((f - f_ref).abs());
        }
        println!("{substeps} sub-steps: link angles within {angle:.2e} rad, force within {force:.3e} N (peak {peak:.1} N)");
        differences.push((angle, force));
    }
    for pair in differences.windows(2) {
        assert!(
            pair[1].0 <= pair[0].0 / 1.4 && pair[1].1 <= pair[0].1 / 1.4,
            "{differences:?}"
        );
    }
    let (angle, force) = differences[2];
    assert!(angle < 4e-4 && force < 0.15, "{differences:?}");
}

/// The largest link-angle (rad) and contact-force (N) differences of two pressing runs.
fn run_difference(run: &[(Vector6<f64>, f64)], reference: &[(Vector6<f64>, f64)]) -> (f64, f64) {
    let (mut angle, mut force) = (0.0f64, 0.0f64);
    for ((q, f), (q_ref, f_ref)) in run.iter().zip(reference) {
        angle = angle.max((q - q_ref).amax());
        force = force.max((f - f_ref).abs());
    }
    (angle, force)
}

/// Heun's scheme at two sub-steps of 1 ms against the default scheme's 64:
/// closer to it than the default eight sub-steps are (measured: 0.070 mrad
/// and 0.019 N, against 0.29 mrad and 0.11 N; asserted: under 0.1 mrad and
/// 0.03 N, which the first-order scheme at two sub-steps, 1.1 mrad and
/// 0.34 N, is far from). Without friction (whose stick-slip projection is
/// first order at its events) it converges as a second-order scheme: each
/// halving of the step cuts the largest differences from 128 sub-steps by
/// 3.9 to 11 as measured, asserted by at least 3 (the first-order scheme: 2).
#[test]
fn heun_at_two_sub_steps_is_nearer_sixty_four_than_eight_are() {
    let reference = pressing_run(64).expect("stable");
    let heun = pressing_run_with(2, Integrator::Heun).expect("stable");
    let (angle, force) = run_difference(&heun, &reference);
    println!(
        "heun 2 against euler 64: {:.3} mrad, {force:.4} N",
        angle * 1e3
    );
    assert!(angle < 1e-4 && force < 0.03, "{angle} rad, {force} N");

    let frictionless = |substeps| {
        pressing_run_of(ArmParams {
            substeps,
            integrator: Integrator::Heun,
            ..ArmParams::r3().with_friction_scaled(0.0)
        })
        .expect("stable")
    };
    let fine = frictionless(128);
    let differences: Vec<(f64, f64)> = [2, 4, 8, 16]
        .into_iter()
        .map(|n| run_difference(&frictionless(n), &fine))
        .collect();
    println!("frictionless heun 2, 4, 8, 16 against 128: {differences:?}");
    for pair in differences.windows(2) {
        assert!(
            pair[1].0 <= pair[0].0 / 3.0 && pair[1].1 <= pair[0].1 / 3.0,
            "{differences:?}"
        );
    }
}

/// The link angles and contact forces of a pressing run.
type Run = Vec<(Vector6<f64>, f64)>;

/// The three references of the study: the first-order scheme at 64 and 512
/// sub-steps, Heun's at 64.
struct References {
    euler_64: Run,
    euler_512: Run,
    heun_64: Run,
}

impl References {
    fn new() -> Self {
        Self {
            euler_64: pressing_run(64).expect("stable"),
            euler_512: pressing_run(512).expect("stable"),
            heun_64: pressing_run_with(64, Integrator::Heun).expect("stable"),
        }
    }

    /// Prints the differences of `run` from the three.
    fn show(&self, name: &str, run: Option<Run>) {
        let Some(run) = run else {
            println!("{name}: diverged");
            return;
        };
        let (a, f) = run_difference(&run, &self.euler_64);
        let (a5, f5) = run_difference(&run, &self.euler_512);
        let (ah, fh) = run_difference(&run, &self.heun_64);
        println!(
            "{name}: vs euler 64 {:.3} mrad {f:.4} N | vs euler 512 {:.3} mrad {f5:.4} N | vs heun 64 {:.4} mrad {fh:.5} N",
            a * 1e3,
            a5 * 1e3,
            ah * 1e3,
        );
    }
}

/// The largest link-angle difference of `run` from `against`: (rad, joint from 1, cycle).
fn worst_joint(
    run: &[(Vector6<f64>, f64)],
    against: &[(Vector6<f64>, f64)],
) -> (f64, usize, usize) {
    let mut worst = (0.0, 0, 0);
    for (n, ((q, _), (q_ref, _))) in run.iter().zip(against).enumerate() {
        let d = q - q_ref;
        let j = d.iamax();
        if d[j].abs() > worst.0 {
            worst = (d[j].abs(), j + 1, n);
        }
    }
    worst
}

/// Where the first-order scheme's error comes from, and what Heun's scheme
/// gives: `cargo test --release --test suite sub_step_study -- --ignored --nocapture`
/// (the figures of docs/performance.md, "The r2's sub-steps: a cheaper scheme?").
#[test]
#[ignore = "prints the sub-step study"]
fn sub_step_study() {
    let references = References::new();
    let euler = |n| pressing_run_with(n, Integrator::SemiImplicitEuler);
    let heun = |n| pressing_run_with(n, Integrator::Heun);
    references.show("euler 64", Some(references.euler_64.clone()));
    for n in [1, 2, 4, 8, 16, 32, 128] {
        references.show(&format!("euler {n}"), euler(n));
    }
    for n in [1, 2, 4, 8, 16, 32, 128] {
        references.show(&format!("heun {n}"), heun(n));
    }
    for n in [2, 4, 8, 16, 32] {
        println!(
            "{n}: heun worst vs heun 64 (rad, joint, cycle) {:?}, euler worst vs euler 512 {:?}",
            worst_joint(&heun(n).expect("stable"), &references.heun_64),
            worst_joint(&euler(n).expect("stable"), &references.euler_512)
        );
    }
    let (a, f) = run_difference(&euler(8).expect("stable"), &heun(2).expect("stable"));
    println!("euler 8 against heun 2: {:.3} mrad {f:.4} N", a * 1e3);
    frictionless_study();
    for coarse in [4, 8] {
        split_study(&references, coarse);
    }
}

/// Both schemes without friction, against their own runs at many sub-steps.
fn frictionless_study() {
    let frictionless = |n, integrator| {
        pressing_run_of(ArmParams {
            substeps: n,
            integrator,
            ..ArmParams::r3().with_friction_scaled(0.0)
        })
        .expect("stable")
    };
    let smooth_heun = frictionless(128, Integrator::Heun);
    let smooth_euler = frictionless(512, Integrator::SemiImplicitEuler);
    for n in [1, 2, 4, 8, 16, 32] {
        let (ah, fh) = run_difference(&frictionless(n, Integrator::Heun), &smooth_heun);
        let (ae, fe) = run_difference(
            &frictionless(n, Integrator::SemiImplicitEuler),
            &smooth_euler,
        );
        println!(
            "frictionless {n}: heun vs heun 128 {:.4} mrad {fh:.5} N; euler vs euler 512 {:.4} mrad {fe:.5} N",
            ah * 1e3,
            ae * 1e3,
        );
    }
}

/// Sets one part of a split fine (`true`) or coarse.
type SetPart = fn(&mut SplitParts, bool);

/// The first-order scheme at 64 sub-steps with each part in turn at
/// `coarse` sub-steps (the rest at 64), and with each part alone at 64.
fn split_study(references: &References, coarse: usize) {
    let split = |fine| pressing_run_with(64, Integrator::Split { coarse, fine });
    let all = SplitParts {
        servo: true,
        reference: true,
        current: true,
        gear: true,
        links: true,
        wrench: true,
    };
    // The diagnostic's ends: the first-order scheme at the coarse step (to
    // rounding) and at the fine one (to the bit).
    let none = split(SplitParts::default()).expect("stable");
    let (a, f) = run_difference(&none, &pressing_run(coarse).expect("stable"));
    assert!(a < 1e-9 && f < 1e-6, "{a} {f}");
    assert_eq!(split(all).as_ref(), Some(&references.euler_64));
    println!("split {coarse}/64 with no part fine against euler {coarse}: {a:.1e} rad, {f:.1e} N");
    let parts: [(&str, SetPart); 6] = [
        ("servo", |p, on| p.servo = on),
        ("reference", |p, on| p.reference = on),
        ("current", |p, on| p.current = on),
        ("gear", |p, on| p.gear = on),
        ("links", |p, on| p.links = on),
        ("wrench", |p, on| p.wrench = on),
    ];
    for (name, set) in parts {
        let mut only = SplitParts::default();
        set(&mut only, true);
        references.show(&format!("split {coarse}/64, only {name} fine"), split(only));
        let mut but = all;
        set(&mut but, false);
        references.show(
            &format!("split {coarse}/64, only {name} coarse"),
            split(but),
        );
    }
}

/// One pressing run with the scheme and sub-step count of the environment
/// variable `SUB_STEP_SCHEME` (`euler 8`, `heun 2`, ...; `euler 8` if unset),
/// for an instruction count of `Arm::step_in_contact` under callgrind (see
/// docs/performance.md, "The r2's sub-steps: a cheaper scheme?").
#[test]
#[ignore = "a run to count the instructions of"]
fn sub_step_cost() {
    let scheme = std::env::var("SUB_STEP_SCHEME").unwrap_or_else(|_| "euler 8".into());
    let (name, count) = scheme.split_once(' ').expect("scheme and count");
    let integrator = match name {
        "heun" => Integrator::Heun,
        _ => Integrator::SemiImplicitEuler,
    };
    let run = pressing_run_with(count.parse().expect("a count"), integrator).expect("stable");
    println!("{scheme}: {} cycles", run.len());
}
