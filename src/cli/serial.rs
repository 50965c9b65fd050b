//! The serial target's front end: `fprog run --target serial:PATH[,baud=B]`
//! (the host) and `fprog robot-sim` (the robot side), docs/link.md.
//!
//! Before the host sends its first frame it knows what the program
//! declares (the `spec::Setup` the interpreter builds its target from):
//! the preflight runs the whole program in-process on the simulation, with
//! the same seed, and keeps that setup; `--no-preflight` only has the
//! interpreter declare it. Then the host connects, refuses a robot that
//! does not match, and runs the program on it.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serialport::SerialPort;

use crate::check::{self, Checked};
use crate::interp::{run_with, Failure, NoObserver};
use crate::link::host::{connect_port, LinkReport, SerialTarget};
use crate::link::io::Receiver;
use crate::link::robot::{RobotOptions, RobotSide, SessionEnd};
use crate::link::{hello_of, Clock};
use crate::sim::fault::Injection;
use crate::sim::target::Simulator;
use crate::spec::Setup;
use crate::target::{BuildError, Builder, Target};

use super::{report, Exit};

/// `serial:PATH[,baud=B]`.
#[derive(Clone, PartialEq, Debug)]
pub struct SerialSpec {
    /// The port.
    pub path: String,
    /// Its baud rate (ignored by a pseudo-terminal).
    pub baud: u32,
}

/// The baud rate when none is given: enough for a 2 ms cycle
/// (docs/link.md).
pub const DEFAULT_BAUD: u32 = 2_000_000;

/// Reads `--target`: `Ok(None)` for `sim`.
pub fn parse_target(text: &str) -> Result<Option<SerialSpec>, String> {
    if text == "sim" {
        return Ok(None);
    }
    let Some(rest) = text.strip_prefix("serial:") else {
        return Err(format!(
            "unknown target `{text}`: use `sim` or `serial:PATH[,baud=B]`"
        ));
    };
    let mut parts = rest.split(',');
    let path = parts.next().unwrap_or_default().to_string();
    if path.is_empty() {
        return Err("`serial:` needs the port's path, e.g. serial:/dev/ttyUSB0".into());
    }
    let mut baud = DEFAULT_BAUD;
    for part in parts {
        match part.split_once('=') {
            Some(("baud", b)) => {
                baud = b
                    .parse()
                    .ok()
                    .filter(|b| *b > 0)
                    .ok_or_else(|| format!("`baud={b}` is not a baud rate"))?;
            }
            _ => {
                return Err(format!(
                    "unknown option `{part}` of the serial target: baud=B"
                ))
            }
        }
    }
    Ok(Some(SerialSpec { path, baud }))
}

/// A builder that keeps the setup the program declares, and builds the
/// simulation for it (the preflight) or nothing.
struct Capture {
    setup: Arc<Mutex<Option<Setup>>>,
    simulate: Option<Simulator>,
}

impl Builder for Capture {
    fn build(&mut self, setup: &Setup) -> Result<Box<dyn Target>, BuildError> {
        *self.setup.lock().unwrap_or_else(|e| e.into_inner()) = Some(setup.clone());
        match &mut self.simulate {
            Some(sim) => sim.build(setup),
            None => Err(BuildError::Target("declared".into())),
        }
    }
}

/// What the program declares its robot to be, and, with `preflight`, the
/// whole program run in-process first. `Err`: the exit of a preflight that
/// failed (reported), or of a program that never needs the robot.
fn declared(checked: &Checked, seed: u64, preflight: bool) -> Result<Option<Setup>, Exit> {
    let setup = Arc::new(Mutex::new(None));
    let capture = Capture {
        setup: setup.clone(),
        simulate: preflight.then(Simulator::default),
    };
    let result = run_with(
        checked,
        Box::new(capture),
        Some(seed),
        None,
        &mut NoObserver,
        &mut std::io::sink(),
    );
    let setup = setup.lock().unwrap_or_else(|e| e.into_inner()).take();
    match result {
        Err(Failure::Runtime { sources, diag, .. }) if preflight => {
            report(std::slice::from_ref(&diag), &sources);
            say!(
                "preflight: the program fails in the in-process simulation (same seed); the arm never moved. `--no-preflight` skips this check"
            );
            Err(Exit::Rejected)
        }
        _ => Ok(setup),
    }
}

/// Hands out the connected target when the interpreter first needs the
/// robot.
struct Connected {
    target: Option<SerialTarget>,
    setup: Setup,
}

impl Builder for Connected {
    fn build(&mut self, setup: &Setup) -> Result<Box<dyn Target>, BuildError> {
        if *setup != self.setup {
            return Err(BuildError::Target(
                "the program declared another robot than it did before connecting".into(),
            ));
        }
        self.target
            .take()
            .map(|t| Box::new(t) as Box<dyn Target>)
            .ok_or_else(|| BuildError::Target("the robot is connected once".into()))
    }
}

/// Where the link's figures of a run go when its target is dropped.
pub type ReportSink = Arc<Mutex<Option<LinkReport>>>;

/// The builder of a run on the serial robot `spec`: preflight, connect.
/// `Err`: the exit of a refusal, reported; nothing moved.
pub fn builder(
    checked: &Checked,
    spec: &SerialSpec,
    seed: u64,
    preflight: bool,
    report_to: ReportSink,
) -> Result<Box<dyn Builder>, Exit> {
    let Some(setup) = declared(checked, seed, preflight)? else {
        // the program never needs the robot: nothing to connect
        return Ok(Box::new(Capture {
            setup: Arc::new(Mutex::new(None)),
            simulate: None,
        }));
    };
    if preflight {
        say!("preflight: the program runs in the in-process simulation");
    }
    let model = match Simulator::default().build(&setup) {
        Ok(sim) => sim.model(),
        Err(BuildError::Declaration(e) | BuildError::Target(e)) => {
            say!("error: {e}");
            return Err(Exit::Rejected);
        }
    };
    let (expected, _) = hello_of(&setup, &model, Clock::Robot);
    let port = serialport::new(&spec.path, spec.baud)
        .timeout(Duration::from_millis(10))
        .open_native()
        .map_err(|e| {
            say!("error: cannot open {}: {e}; nothing moved", spec.path);
            Exit::Io
        })?;
    match connect_port(port, &expected, model) {
        Ok(mut target) => {
            target.report_to(report_to);
            real_time();
            Ok(Box::new(Connected {
                target: Some(target),
                setup,
            }))
        }
        Err(e) => {
            say!("error: {}: {e}; nothing moved", spec.path);
            Err(Exit::Runtime)
        }
    }
}

/// Locks the process's memory as it is (`MCL_CURRENT`: with `MCL_FUTURE`
/// an allocation between two statements could fail past the lock limit)
/// and puts the calling thread, the cycle's, under `SCHED_FIFO` where the
/// system permits it, with a warning for each that is refused: never a
/// silent fallback. Both ends call it: the host once connected, the robot
/// side before it serves.
fn real_time() {
    // SAFETY: mlockall takes flags only and touches no memory of ours.
    if unsafe { libc::mlockall(libc::MCL_CURRENT) } != 0 {
        say!(
            "warning: mlockall refused ({}): a page fault can delay a cycle",
            std::io::Error::last_os_error()
        );
    }
    let param = libc::sched_param {
        sched_priority: REAL_TIME_PRIORITY,
    };
    // SAFETY: `param` is a valid sched_param for the call's duration; 0 is
    // the calling thread.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        say!(
            "warning: SCHED_FIFO refused ({}): the cycle runs at normal priority and shares the machine's jitter (docs/link.md)",
            std::io::Error::last_os_error()
        );
    }
}

/// The cycle thread's `SCHED_FIFO` priority: above ordinary real-time
/// work, below the kernel's own threads (99).
const REAL_TIME_PRIORITY: i32 = 80;

/// Prints the link's figures at the end of a run.
pub fn print_report(report: &LinkReport) {
    let q = |h: &crate::link::host::Histogram| {
        let us = |d: Option<Duration>| d.map_or("-".to_string(), |d| d.as_micros().to_string());
        format!(
            "p50 {} us, p99 {} us, p99.9 {} us, max {} us",
            us(h.quantile(0.5)),
            us(h.quantile(0.99)),
            us(h.quantile(0.999)),
            h.max().as_micros()
        )
    };
    let s = &report.last;
    say!("link: {} cycles", report.interval.count());
    say!("link: round trip {}", q(&report.round_trip));
    say!("link: host compute {}", q(&report.compute));
    say!("link: cycle interval {}", q(&report.interval));
    say!(
        "link: late {}, missed {}, damaged {}, duplicates or out of order {}",
        s.late,
        s.missed,
        s.damaged,
        s.duplicates
    );
}

/// `fprog robot-sim`'s options.
#[derive(clap::Args, Debug)]
pub struct RobotSimArgs {
    /// The program whose robot, world and sensors are simulated.
    pub file: PathBuf,
    /// Serve on a new pseudo-terminal; its path is the first line printed.
    #[arg(long, conflicts_with = "serial", required_unless_present = "serial")]
    pub pty: bool,
    /// Serve on this serial port.
    #[arg(long, value_name = "PATH", requires = "baud")]
    pub serial: Option<String>,
    /// The serial port's baud rate.
    #[arg(long, value_name = "B")]
    pub baud: Option<u32>,
    /// Seed of the simulated sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Inject a fault into the simulation (as `fprog run --inject`).
    #[arg(long, value_name = "SPEC", value_parser = super::parse_injection)]
    pub inject: Vec<Injection>,
    /// Wait for each answer before the next cycle instead of keeping to
    /// the wall clock (tests on a loaded machine; docs/link.md).
    #[arg(long)]
    pub wait_for_host: bool,
}

/// `fprog robot-sim`: serves sessions until stopped.
pub fn robot_sim(args: &RobotSimArgs, options: &check::Options) -> Exit {
    let checked = match check::check_path(&args.file, options) {
        Ok(c) => c,
        Err(rejected) => {
            report(&rejected.diags, &rejected.sources);
            say!("{}: rejected", args.file.display());
            return Exit::Rejected;
        }
    };
    let setup = match declared(&checked, args.seed, false) {
        Ok(Some(setup)) => setup,
        Ok(None) => {
            say!(
                "error: {} never uses the robot: there is nothing to simulate",
                args.file.display()
            );
            return Exit::Rejected;
        }
        Err(exit) => return exit,
    };
    let simulator = Simulator {
        inject: args.inject.clone(),
        pacing: None,
    };
    let model = match simulator.clone().build(&setup) {
        Ok(sim) => sim.model(),
        Err(BuildError::Declaration(e) | BuildError::Target(e)) => {
            say!("error: {e}");
            return Exit::Rejected;
        }
    };
    let clock = if args.wait_for_host {
        Clock::Host
    } else {
        Clock::Robot
    };
    let (hello, joints) = hello_of(&setup, &model, clock);
    let side = RobotSide {
        hello,
        joints,
        options: RobotOptions {
            clock,
            ..RobotOptions::default()
        },
    };
    real_time();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    let opened = match &args.serial {
        Some(path) => serialport::new(path, args.baud.unwrap_or(DEFAULT_BAUD))
            .timeout(Duration::from_millis(100))
            .open_native()
            .map(|p| (p, None)),
        None => serialport::TTYPort::pair().map(|(master, slave)| (master, Some(slave))),
    };
    let (mut port, slave) = match opened {
        Ok(p) => p,
        Err(e) => {
            say!("error: cannot open the port: {e}");
            return Exit::Io;
        }
    };
    if let Some(slave) = &slave {
        // the slave stays open here, so that the master never reads EOF
        // between two hosts
        say_out!("pty: {}", slave.name().unwrap_or_default());
    } else {
        say_out!("serial: {}", args.serial.as_deref().unwrap_or_default());
    }
    let ends = Ends {
        slave: slave.as_ref(),
        stop: &stop,
    };
    serve(&side, &mut port, &simulator, &setup, ends)
}

/// What `robot-sim` keeps beside its end of the line.
struct Ends<'a> {
    /// The pseudo-terminal's slave end, kept open.
    slave: Option<&'a serialport::TTYPort>,
    /// Set when it is to stop.
    stop: &'a AtomicBool,
}

/// Takes the exclusive use a host's open set (`TIOCEXCL`) off the
/// pseudo-terminal: a host that was killed never released it, and the next
/// one, unless privileged, would find the line busy.
fn release_exclusive(slave: &serialport::TTYPort) {
    use std::os::fd::AsRawFd;
    // SAFETY: TIOCNXCL takes no argument; the descriptor is open.
    let _ = unsafe { libc::ioctl(slave.as_raw_fd(), libc::TIOCNXCL) };
}

/// Serves sessions on `port`, each on a fresh simulation, until `stop`.
fn serve(
    side: &RobotSide,
    port: &mut serialport::TTYPort,
    simulator: &Simulator,
    setup: &Setup,
    Ends { slave, stop }: Ends,
) -> Exit {
    let mut receiver = Receiver::default();
    let mut session = 0;
    while !stop.load(Ordering::Relaxed) {
        let mut target = match simulator.clone().build(setup) {
            Ok(t) => t,
            Err(BuildError::Declaration(e) | BuildError::Target(e)) => {
                say!("error: {e}");
                return Exit::Rejected;
            }
        };
        let served = side.serve(port, &mut receiver, target.as_mut(), stop);
        if let Some(slave) = slave {
            release_exclusive(slave);
        }
        match served {
            Ok((SessionEnd::Stopped, _)) => break,
            Ok((end, stats)) => {
                session += 1;
                say!(
                    "session {session}: {} cycles, {} commands, {} missing, {} late, {} damaged, {} overruns{}; {}",
                    stats.cycles,
                    stats.commands,
                    stats.missing,
                    stats.late,
                    stats.damaged,
                    stats.overruns,
                    if stats.latched { ", latched" } else { "" },
                    match end {
                        SessionEnd::Bye => "the host said goodbye",
                        SessionEnd::NewHello => "the host started anew",
                        SessionEnd::NotEngaged => "the host sent no command",
                        SessionEnd::Silent => "latched, the host silent",
                        SessionEnd::Stopped => "stopped",
                    }
                );
            }
            Err(e) => {
                // the port failed: wait for it to come back
                say!("robot-sim: the port failed: {e}");
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
    let _ = std::io::stdout().flush();
    Exit::Ok
}
