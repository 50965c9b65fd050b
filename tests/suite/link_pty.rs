//! The serial target through a real pseudo-terminal pair: `fprog robot-sim
//! --pty PROGRAM` on one end, `fprog run PROGRAM --target serial:PTY` on
//! the other, each its own process.
//!
//! With the robot waiting for each answer (`--wait-for-host`: no frame lost
//! or late, whatever the load on the machine), the trace over the link
//! equals the in-process simulation's to the last bit, every channel: the
//! link's delay of one cycle is the lock step's, the watchdog takes every
//! command as it is, and the host computes the poses and the servo error
//! from the joint angles sent exactly as the simulation does. That is
//! stronger than the 1e-9 the issue asks for; `fprog trace diff --exact`
//! is the comparison.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use fprog::trace::{self, diff::diff};

fn fprog() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fprog"))
}

fn program(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("programs")
        .join(name)
}

/// A `fprog robot-sim --pty` serving until dropped.
pub struct RobotSim {
    child: Child,
    /// The pseudo-terminal it serves.
    pub pty: String,
}

impl RobotSim {
    /// Starts it on `program` with `args`, and waits for its `pty:` line.
    pub fn start(program: &Path, args: &[&str]) -> RobotSim {
        let mut child = fprog()
            .arg("robot-sim")
            .arg("--pty")
            .arg(program)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("robot-sim starts");
        let stdout = child.stdout.take().expect("piped");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = rx
            .recv_timeout(Duration::from_secs(30))
            .expect("robot-sim prints its pty within 30 s");
        let pty = line
            .strip_prefix("pty: ")
            .unwrap_or_else(|| panic!("first line `{line}`"))
            .trim()
            .to_string();
        assert!(pty.starts_with("/dev/"), "{pty}");
        RobotSim { child, pty }
    }
}

impl Drop for RobotSim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `command` to its end, at most `limit`: a hang fails the test.
pub fn run_bounded(command: &mut Command, limit: Duration) -> Output {
    let child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("fprog starts");
    let id = child.id();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(limit) {
        Ok(output) => output.expect("waited"),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(id.to_string()).status();
            panic!("fprog did not end within {limit:?}");
        }
    }
}

/// `fprog run PATH [ARGS] --target serial:PTY [--trace TRACE]` against
/// `robot`, to its end (at most 300 s): its exit status and standard error.
fn run_over(
    robot: &RobotSim,
    path: &Path,
    args: &[&str],
    trace: Option<&Path>,
) -> (Option<i32>, String) {
    let mut command = fprog();
    command
        .arg("run")
        .arg(path)
        .args(args)
        .arg("--target")
        .arg(format!("serial:{}", robot.pty));
    if let Some(trace) = trace {
        command.arg("--trace").arg(trace);
    }
    let out = run_bounded(&mut command, Duration::from_secs(300));
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// Runs `name` over the link against a robot-sim waiting for each answer,
/// and in-process; the two traces.
fn both(name: &str, dir: &Path) -> (trace::Trace, trace::Trace, String) {
    let path = program(name);
    let robot = RobotSim::start(&path, &["--wait-for-host"]);
    let serial = dir.join("serial.mcap");
    let started = Instant::now();
    let (status, stderr) = run_over(&robot, &path, &[], Some(&serial));
    assert_eq!(status, Some(0), "over the link: {stderr}");
    eprintln!("{name} over the link: {:?}", started.elapsed());
    let sim = dir.join("sim.mcap");
    let out = run_bounded(
        fprog().arg("run").arg(&path).arg("--trace").arg(&sim),
        Duration::from_secs(300),
    );
    assert!(out.status.success());
    let read = |p: &Path| trace::read(p).expect("a readable trace");
    (read(&sim), read(&serial), stderr)
}

fn equal_over_the_link(name: &str) {
    let dir = tempfile_dir(name);
    let (sim, serial, stderr) = both(name, &dir);
    let d = diff(&sim, &serial, None);
    assert!(d.is_same(), "{name}: {d:?}");
    assert!(d.messages > 100, "{name}: {} messages", d.messages);
    // the link's own channel: one record a cycle, nothing lost or damaged
    assert_eq!(serial.link.len(), serial.axes.len());
    let last = serial.link.last().expect("link records");
    assert_eq!(
        (last.late, last.missed, last.crc_errors, last.duplicates),
        (0, 0, 0, 0),
        "{name}"
    );
    assert!(sim.link.is_empty());
    // the figures at the end of the run
    for what in [
        "round trip p50",
        "host compute p50",
        "late 0, missed 0, damaged 0",
    ] {
        assert!(stderr.contains(what), "`{what}` in {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn tempfile_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "fprog-link-{}-{}",
        name.replace('/', "-"),
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

#[test]
fn a_decoupled_force_step_over_the_link_equals_the_simulation_bit_for_bit() {
    equal_over_the_link("press_and_comply.fprog");
}

#[test]
fn grinding_over_the_link_equals_the_simulation_bit_for_bit() {
    equal_over_the_link("examples/grinding.fprog");
}

#[test]
fn an_r2_force_step_over_the_link_equals_the_simulation_bit_for_bit() {
    equal_over_the_link("r2_force_step.fprog");
}

/// The preflight finds what fails in simulation before the first frame:
/// the arm never moves, and the robot side never sees a command.
#[test]
fn a_program_that_faults_in_preflight_never_moves_the_arm() {
    let dir = tempfile_dir("preflight");
    let path = dir.join("faults.fprog");
    std::fs::write(
        &path,
        "robot = decoupled(omega: 50/s, zeta: 0.75, cycle: 2 ms)\n\
         move lin to trans(0 mm, 0 mm, 10 mm) speed 10 mm/s\n\
         assert(false, \"fails after the move\")\n",
    )
    .expect("written");
    let robot = RobotSim::start(&path, &[]);
    let (status, stderr) = run_over(&robot, &path, &[], None);
    assert_eq!(status, Some(1), "{stderr}");
    assert!(stderr.contains("fails after the move"), "{stderr}");
    assert!(stderr.contains("the arm never moved"), "{stderr}");
    // without the preflight it runs, moves and fails at the assert: exit 3
    let (status, stderr) = run_over(&robot, &path, &["--no-preflight"], None);
    assert_eq!(status, Some(3), "{stderr}");
    assert!(stderr.contains("fails after the move"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_serial_target_is_a_usage_error() {
    for target in [
        "serial:",
        "serial:/dev/null,baud=fast",
        "serial:/dev/x,parity=odd",
        "tcp:1",
    ] {
        let out = run_bounded(
            fprog()
                .arg("run")
                .arg(program("press_and_comply.fprog"))
                .arg("--target")
                .arg(target),
            Duration::from_secs(30),
        );
        assert_eq!(out.status.code(), Some(2), "{target}");
    }
}

/// On the serial target a `move lin`'s path is checked ahead of the motion
/// (docs/link.md, "Work between two cycles"): a line that fails 12 s into
/// the move starts, and is halted as soon as the check gets there, more
/// than a metre before the arm would; in simulation the same line is
/// refused before it moves. Both with the same diagnostic.
#[test]
fn a_line_that_fails_ahead_halts_long_before_the_arm_gets_there() {
    let dir = tempfile_dir("ahead");
    let path = dir.join("far.fprog");
    std::fs::write(
        &path,
        "use std.manutec_r2\n\
         robot = manutec_r2(cycle: 2 ms)\n\
         frame start = base * trans(600 mm, -150 mm, 500 mm) * rot_x(180 deg)\n\
         move ptp to start\n\
         move lin to start * trans(0 mm, -1500 mm, 0 mm) speed 100 mm/s\n",
    )
    .expect("written");
    let why = "cannot move along this line: 12270 ms into the move";
    let sim = dir.join("sim.mcap");
    let out = run_bounded(
        fprog().arg("run").arg(&path).arg("--trace").arg(&sim),
        Duration::from_secs(120),
    );
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains(why));
    let robot = RobotSim::start(&path, &["--wait-for-host"]);
    let serial = dir.join("serial.mcap");
    let (status, stderr) = run_over(&robot, &path, &["--no-preflight"], Some(&serial));
    assert_eq!(status, Some(3), "{stderr}");
    assert!(stderr.contains(why), "{stderr}");
    let (sim, serial) = (
        trace::read(&sim).expect("readable"),
        trace::read(&serial).expect("readable"),
    );
    let y = |t: &trace::Trace| t.axes.last().expect("cycles").p_act[1];
    // in simulation nothing moved along the line; over the link the arm
    // went a little way, then halted: 0.15 m of the 1.5 m
    let start = y(&sim);
    let travelled = y(&serial) - start;
    assert!(
        (0.05..0.3).contains(&travelled),
        "travelled {travelled} m along the line"
    );
    let end = serial.axes.last().expect("cycles").t;
    let began = sim.axes.last().expect("cycles").t;
    assert!(end - began < 3.0, "halted {} s into the move", end - began);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `robot-sim --inject`: a NaN sample from the robot's sensor reaches the
/// host as the sensor reported it (the one NaN a state may carry, under its
/// flag), and the host's supervision halts on it as in simulation: the same
/// diagnostic, the same axes, joints and wrench to the bit (the events
/// differ only by the injection's notice, which robot-sim's side keeps).
#[test]
fn an_injected_nan_sample_halts_the_run_over_the_link_as_in_simulation() {
    let dir = tempfile_dir("nan");
    let path = program("press_and_comply.fprog");
    let why = "has a z force that is not a number; it never\n";
    let sim = dir.join("sim.mcap");
    let out = run_bounded(
        fprog()
            .arg("run")
            .arg(&path)
            .args(["--inject", "ft-nan@0.3s", "--trace"])
            .arg(&sim),
        Duration::from_secs(120),
    );
    assert_eq!(out.status.code(), Some(3));
    let in_process = String::from_utf8_lossy(&out.stderr).to_string();
    let robot = RobotSim::start(&path, &["--wait-for-host", "--inject", "ft-nan@0.3s"]);
    let serial = dir.join("serial.mcap");
    let (status, stderr) = run_over(&robot, &path, &[], Some(&serial));
    assert_eq!(status, Some(3), "{stderr}");
    for text in [&in_process, &stderr] {
        assert!(
            text.contains("the force-torque sensor's sample at t = 0.302 s"),
            "{text}"
        );
        assert!(
            text.contains(why) || text.contains("not a number"),
            "{text}"
        );
    }
    let (sim, serial) = (
        trace::read(&sim).expect("readable"),
        trace::read(&serial).expect("readable"),
    );
    assert!(sim.axes.len() > 100);
    assert_eq!(sim.axes, serial.axes);
    assert_eq!(sim.joints, serial.joints);
    assert_eq!(sim.wrench, serial.wrench);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Engaging is bumpless: the host listens to the robot at rest, and a first
/// command farther than 1e-3 rad from the measured joints is refused
/// before it is sent, the robot never moving; one at the measured joints
/// starts the robot's cycles.
#[test]
fn a_first_command_away_from_the_measured_pose_is_refused_and_nothing_moves() {
    use fprog::link::host::{connect_port, ENGAGE_TOLERANCE};
    use fprog::link::io::Receiver;
    use fprog::link::robot::{RobotOptions, RobotSide};
    use fprog::link::{hello_of, Clock};
    use fprog::target::{Cycle, SetPoints, Target, TargetFault};
    use std::sync::atomic::AtomicBool;

    let checked = fprog::check::check_path(
        &program("r2_force_step.fprog"),
        &fprog::check::Options::default(),
    )
    .expect("accepted");
    // the setup the program declares, as the simulation builds it
    type Kept = std::sync::Arc<std::sync::Mutex<Option<fprog::spec::Setup>>>;
    struct Keep(Kept);
    impl fprog::target::Builder for Keep {
        fn build(
            &mut self,
            setup: &fprog::spec::Setup,
        ) -> Result<Box<dyn Target>, fprog::target::BuildError> {
            *self.0.lock().expect("not poisoned") = Some(setup.clone());
            Err(fprog::target::BuildError::Target("kept".into()))
        }
    }
    let kept = Kept::default();
    let _ = fprog::interp::run_with(
        &checked,
        Box::new(Keep(kept.clone())),
        None,
        None,
        &mut fprog::interp::NoObserver,
        &mut std::io::sink(),
    );
    let setup = kept
        .lock()
        .expect("not poisoned")
        .take()
        .expect("the program declares its robot");
    let mut sim = fprog::sim::target::Sim::new(&setup).expect("a simulation");
    let model = sim.model();
    let (hello, joints) = hello_of(&setup, &model, Clock::Host);
    let (mut robot_port, host_port) = serialport::TTYPort::pair().expect("a pty pair");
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
        let stats = side
            .serve(
                &mut robot_port,
                &mut Receiver::default(),
                &mut sim,
                &AtomicBool::new(false),
            )
            .map(|(_, stats)| stats);
        (stats, sim.measurement().cycles)
    });
    let mut target = connect_port(host_port, &hello, model).expect("connected");
    let at = target.measurement().q_act;
    let mut away = SetPoints::default();
    for j in 0..6 {
        away.q_des[j] = at[j];
    }
    away.q_des[2] += 2.0 * ENGAGE_TOLERANCE;
    match target.step(&away) {
        Cycle::Refused(TargetFault::JointOutOfRange { joint: 3, .. }) => {}
        other => panic!("{other:?}"),
    }
    // at the measured joints: the robot's first cycle runs
    away.q_des[2] = at[2];
    assert_eq!(target.step(&away), Cycle::Done);
    assert_eq!(target.measurement().cycles, 1);
    drop(target);
    let (stats, cycles) = robot.join().expect("the robot side");
    let stats = stats.expect("the session ran");
    assert_eq!(
        (stats.cycles, stats.commands, cycles),
        (1, 1, 1),
        "{stats:?}"
    );
}

/// Real-time hygiene never falls back silently: robot-sim started without
/// the privilege for `SCHED_FIFO` and `mlockall` (as the unprivileged user
/// `nobody`, where this test runs as root and `setpriv` is at hand) says
/// so on standard error, and serves all the same.
#[test]
fn refused_real_time_priority_is_a_visible_warning() {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
    let setpriv = Path::new("/usr/bin/setpriv");
    if !root || !setpriv.exists() {
        eprintln!("skipped: needs root and setpriv to drop the privilege");
        return;
    }
    let dir = tempfile_dir("unprivileged");
    let path = dir.join("step.fprog");
    std::fs::copy(program("press_and_comply.fprog"), &path).expect("copied");
    let world_readable = |p: &Path, mode| {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).expect("chmod");
    };
    world_readable(&dir, 0o755);
    world_readable(&path, 0o644);
    let mut child = Command::new(setpriv)
        .args(["--reuid=65534", "--regid=65534", "--clear-groups"])
        .arg(env!("CARGO_BIN_EXE_fprog"))
        .arg("robot-sim")
        .arg("--pty")
        .arg(&path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("robot-sim starts");
    let stdout = child.stdout.take().expect("piped");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let line = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
    let _ = child.kill();
    let out = child.wait_with_output().expect("waited");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(line.starts_with("pty: /dev/"), "`{line}`, {stderr}");
    assert!(stderr.contains("warning: SCHED_FIFO refused"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
