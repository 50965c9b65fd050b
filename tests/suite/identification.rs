//! Paper, section 10 and Fig. 15: from the trace of a position-controlled
//! test movement against a spring (programs/fig15_test_movement.fprog),
//! identify the contact stiffness and the force sensor's dead time and
//! bandwidth, as the paper did by hand, and find the simulated values
//! (2260 N/m, 10 ms, 120/s) within 5 %.
//!
//! The stiffness comes from the change of force over the change of the
//! actual tool position between two rests. The sensor model of eq. 6 (dead
//! time and first-order lag) is then fitted by least squares on a grid: its
//! input is the force that the measured position implies, held over each
//! 2 ms cycle, and its output is compared with every sensor sample at the
//! sensor's own sampling instants (every 7 ms).

use crate::common;

use fprog::trace::Trace;

const Z: usize = 2;
const CYCLE: f64 = 0.002;
const PERIOD: f64 = 0.007;
const TICK: f64 = 0.001;

/// Mean of (z, f_z) over [t0, t1).
fn rest(trace: &Trace, t0: f64, t1: f64) -> (f64, f64) {
    let rows: Vec<_> = trace
        .axes
        .iter()
        .filter(|r| r.t >= t0 && r.t < t1)
        .collect();
    let n = rows.len() as f64;
    (
        rows.iter().map(|r| r.p_act[Z]).sum::<f64>() / n,
        rows.iter().map(|r| r.f_act[Z]).sum::<f64>() / n,
    )
}

/// Squared error of the sensor model (dead time `tau`, bandwidth `a`) on the
/// samples in [t0, t1), with the force implied by position `z` (held per
/// cycle): `force(z) = f_ref + k (z - z_ref)` in base, where pressing down
/// (z falling) makes the force more negative.
fn error(trace: &Trace, k: f64, reference: (f64, f64), tau: f64, a: f64, t0: f64, t1: f64) -> f64 {
    let dt = 1e-4;
    let implied = |t: f64| -> f64 {
        // the simulation steps the arm first, then its sensor through the
        // cycle: during [t_k, t_k+1) the sensor sees the contact at t_k+1,
        // the record of cycle k
        let i = ((t / CYCLE).floor() as usize).min(trace.axes.len() - 1);
        let z = trace.axes[i].p_act[Z];
        reference.1 + k * (z - reference.0)
    };
    // simulate the lag from well before the window
    let start = t0 - 0.2;
    let mut y = implied(start - tau);
    let mut t = start;
    let mut sum = 0.0;
    let mut samples = trace
        .wrench
        .iter()
        .filter(|w| w.t >= t0 && w.t < t1)
        .peekable();
    while let Some(w) = samples.peek() {
        // the sample taken at the last sampling instant before it arrived;
        // the sensor samples at the end of its 1 ms ticks 0, 7, 14, ... ms
        let taken = ((w.t - TICK + 1e-9) / PERIOD).floor() * PERIOD + TICK;
        if t + dt <= taken {
            y += (1.0 - (-a * dt).exp()) * (implied(t - tau) - y);
            t += dt;
            continue;
        }
        let e = w.force[Z] - y;
        sum += e * e;
        samples.next();
    }
    sum
}

#[test]
fn stiffness_dead_time_and_bandwidth_are_identified_within_5_percent() {
    let trace = common::run_program(&common::source("programs/fig15_test_movement.fprog"));
    // the second, 1.7 mm move starts after the 500 ms rest
    let moves: Vec<f64> = trace
        .events
        .iter()
        .filter(|e| e.text.starts_with("move lin"))
        .map(|e| e.t)
        .collect();
    assert_eq!(moves.len(), 2, "{:?}", trace.events);
    let t_move = moves[1];
    let before = rest(&trace, t_move - 0.3, t_move);
    let end = trace.axes.last().unwrap().t;
    let after = rest(&trace, end - 0.2, end);
    // pressing 1.7 mm deeper (z falls) makes the base force more negative
    let k = (after.1 - before.1) / (after.0 - before.0);
    let dz = (before.0 - after.0) * 1e3;
    println!(
        "stiffness: {:.3} N over {dz:.3} mm = {k:.0} N/m",
        after.1 - before.1
    );
    assert!((k - 2260.0).abs() < 0.05 * 2260.0, "stiffness {k}");

    let (t0, t1) = (t_move - 0.05, t_move + 0.4);
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for i in 0..=80 {
        let tau = 0.004 + 0.0002 * i as f64;
        for j in 0..=70 {
            let a = 50.0 + 3.0 * j as f64;
            let e = error(&trace, k, before, tau, a, t0, t1);
            if e < best.0 {
                best = (e, tau, a);
            }
        }
    }
    let (e, tau, a) = best;
    println!(
        "sensor: dead time {:.1} ms, bandwidth {a:.0}/s (residual {e:.2e} N^2)",
        tau * 1e3
    );
    assert!((tau - 0.010).abs() < 0.05 * 0.010, "dead time {tau}");
    assert!((a - 120.0).abs() < 0.05 * 120.0, "bandwidth {a}");
}
