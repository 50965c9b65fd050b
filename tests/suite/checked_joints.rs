//! A `move lin` on the r2 hands the joints its path check solved to the
//! joint interface's plan instead of solving every sample twice: the runs
//! here, each with the joints handed over and with the joint interface
//! solving every sample itself (`set_checked_joints_bound(0)`), give the
//! same trace to the last bit, and the handover really took the joints.

use crate::common::PacedSimulator;
use fprog::interp::Interpreter;
use fprog::sim::target::Simulator;
use fprog::target::Builder;
use fprog::trace::Trace;

/// The r2 approaching a table along a line until it touches, then moving
/// along the surface under force control and off it again.
const APPROACH_AND_GRIND: &str = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
sensor ft = force_torque(period: 7 ms, delay: 10 ms, bandwidth: 120/s, noise: 1.5 N)
world {
    table = plane(point: (600 mm, 0 mm, 400 mm), normal: (0, 0, 1), stiffness: 12000 N/m)
}
frame surface = base * trans(600 mm, -100 mm, 400 mm) * rot_x(180 deg)
task grind in tool {
    z: force(10 N, stiffness: 12000 N/m, c: 20/s, a_max: 1 m/s^2)
}
move ptp to surface * trans(0 mm, 0 mm, -5 mm)
move lin to surface * trans(0 mm, 0 mm, 5 mm) speed 20 mm/s until force.z < -2 N
with grind {
    wait 200 ms
    move lin to surface * trans(0 mm, 60 mm, 0 mm) * rot_z(10 deg) speed 50 mm/s
}
move lin to surface * trans(0 mm, 0 mm, -20 mm) speed 50 mm/s
";

/// What a run left: its records and events as text (`{:?}` of an f64 is
/// the shortest text that reads back as the same bits, -0 included), its
/// cycles, and the poses the joint interface solved itself.
struct Run {
    records: String,
    events: String,
    cycles: u64,
    ik_solves: u64,
}

/// Runs `program` on the simulation (paced like a robot behind a link if
/// `paced`), keeping at most `bound` samples of each line's checked joints.
fn run(program: &str, bound: usize, paced: bool) -> Run {
    let checked = fprog::check::check_source("handover.fprog", program, &Default::default())
        .unwrap_or_else(|r| panic!("rejected: {:?}", r.diags));
    let mut trace = Trace::default();
    let builder: Box<dyn Builder> = if paced {
        Box::new(PacedSimulator)
    } else {
        Box::new(Simulator::default())
    };
    let (outcome, ik_solves) = {
        let mut interp = Interpreter::new(
            checked.sources.clone(),
            builder,
            Box::new(&mut trace),
            Box::new(std::io::sink()),
        );
        interp.set_checked_joints_bound(bound);
        let outcome = interp.run(&checked).map_err(|_| "the run failed");
        (outcome.expect("runs"), interp.ik_solves())
    };
    Run {
        records: format!("{:?}\n{:?}\n{:?}", trace.axes, trace.joints, trace.wrench),
        events: format!("{:?}", trace.events),
        cycles: outcome.cycles,
        ik_solves,
    }
}

/// The two runs are the same to the last bit.
fn assert_same(handed: &Run, solved: &Run) {
    assert_eq!(handed.cycles, solved.cycles);
    assert!(handed.records == solved.records, "the records differ");
    assert_eq!(handed.events, solved.events);
}

/// The approach stops at contact (its `until`: the rest of the line, the
/// stop, is not the checked path and is solved), the line under the force
/// task and the one off the table take the checked joints.
#[test]
fn a_line_stopped_by_until_and_lines_under_a_task_move_as_if_solved() {
    let handed = run(APPROACH_AND_GRIND, checked_joints_default(), false);
    let solved = run(APPROACH_AND_GRIND, 0, false);
    assert_same(&handed, &solved);
    assert!(handed.events.contains("until fired"), "{}", handed.events);
    // every sample of the lines (about 1500) solved, against the stop's
    // few dozen
    assert!(solved.ik_solves > 1200, "{}", solved.ik_solves);
    assert!(
        handed.ik_solves > 0 && handed.ik_solves < 60,
        "{} of {}",
        handed.ik_solves,
        solved.ik_solves
    );
}

/// A line longer than the bound: its first samples take the checked
/// joints, the rest are solved.
#[test]
fn a_line_longer_than_the_bound_solves_the_samples_beyond_it() {
    let program = "use std.manutec_r2
robot = manutec_r2(cycle: 2 ms)
frame above = base * trans(600 mm, 0 mm, 450 mm) * rot_x(180 deg)
move ptp to above * trans(0 mm, -150 mm, 0 mm)
move lin to above * trans(0 mm, 150 mm, 0 mm) speed 100 mm/s
";
    let solved = run(program, 0, false);
    let bounded = run(program, 300, false);
    assert_same(&bounded, &solved);
    let beyond = solved.ik_solves - 300;
    assert!(solved.ik_solves > 1000, "{}", solved.ik_solves);
    // the samples beyond the bound, and the plan at rest at the end once
    assert!(
        bounded.ik_solves >= beyond && bounded.ik_solves <= beyond + 1,
        "{} solved, {beyond} beyond the bound",
        bounded.ik_solves
    );
}

/// On a target whose clock runs on its own the check runs ahead of the
/// motion a few samples a cycle; the joint interface takes its joints all
/// the same.
#[test]
fn a_paced_target_checked_ahead_takes_the_checked_joints() {
    let handed = run(APPROACH_AND_GRIND, checked_joints_default(), true);
    let solved = run(APPROACH_AND_GRIND, 0, true);
    assert_same(&handed, &solved);
    assert!(handed.ik_solves < 60, "{}", handed.ik_solves);
    // and the paced run is the unpaced one
    let unpaced = run(APPROACH_AND_GRIND, 0, false);
    assert_same(&solved, &unpaced);
}

fn checked_joints_default() -> usize {
    fprog::interp::CHECKED_JOINTS_BOUND
}
