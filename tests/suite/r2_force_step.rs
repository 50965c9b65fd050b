//! Paper, sections 7 and 9 on the simulated Manutec r2: the force step of
//! Fig. 16 (2 N -> 6 N on a 2260 N/m table) with the position loop's
//! measured error fed back (eq. 20) against its model (eq. 19), read from
//! the programs' traces.
//!
//! - At the paper's bandwidth (c = 50/s) eq. 20 overshoots the step by less
//!   than 2 %; eq. 19 is spoilt into a slower creep.
//! - At c = 150/s eq. 19 ends in a limit cycle while eq. 20 settles.

use crate::common;

use fprog::control::ModeKind;
use fprog::trace::Trace;

const Z: usize = 2;
const FROM: f64 = 2.0;
const TO: f64 = 6.0;

/// The force on z after the step: (time since the step, force).
fn after_step(trace: &Trace) -> Vec<(f64, f64)> {
    let step = trace
        .axes
        .iter()
        .find(|r| r.mode[Z] == ModeKind::Force && r.f_des[Z] == TO)
        .expect("the step to 6 N")
        .t;
    trace
        .axes
        .iter()
        .filter(|r| r.t >= step && r.mode[Z] == ModeKind::Force)
        .map(|r| (r.t - step, r.f_act[Z]))
        .collect()
}

fn run(program: &str) -> Vec<(f64, f64)> {
    after_step(&common::run_program(&common::source(&format!(
        "programs/{program}.fprog"
    ))))
}

/// Overshoot in % of the step.
fn overshoot(samples: &[(f64, f64)]) -> f64 {
    let peak = samples.iter().map(|s| s.1).fold(f64::MIN, f64::max);
    (peak - TO) / (TO - FROM) * 100.0
}

/// First time the force reaches 95 % of the step.
fn reach_95(samples: &[(f64, f64)]) -> f64 {
    samples
        .iter()
        .find(|s| s.1 >= FROM + 0.95 * (TO - FROM))
        .map_or(f64::INFINITY, |s| s.0)
}

/// Peak-to-peak force over `[from, to]` s after the step.
fn band(samples: &[(f64, f64)], from: f64, to: f64) -> f64 {
    let window: Vec<f64> = samples
        .iter()
        .filter(|s| s.0 >= from && s.0 <= to)
        .map(|s| s.1)
        .collect();
    assert!(window.len() > 100, "{} samples in the window", window.len());
    let high = window.iter().copied().fold(f64::MIN, f64::max);
    let low = window.iter().copied().fold(f64::MAX, f64::min);
    high - low
}

#[test]
fn eq20_does_not_overshoot_at_the_papers_bandwidth_and_eq19_creeps() {
    let servo = run("r2_force_step");
    let model = run("r2_force_step_model");
    let (o20, o19) = (overshoot(&servo), overshoot(&model));
    let (t20, t19) = (reach_95(&servo), reach_95(&model));
    eprintln!("c = 50/s: eq. 20 {o20:.2} % in {t20:.3} s, eq. 19 {o19:.2} % in {t19:.3} s");
    assert!(o20 <= 2.0, "eq. 20 overshoots {o20:.2} %");
    assert!(t20 < 0.2, "eq. 20 reaches 95 % after {t20} s");
    assert!(
        t19 > 1.5 * t20,
        "eq. 19 ({t19} s) should be slower than eq. 20 ({t20} s)"
    );
}

#[test]
fn at_high_bandwidth_eq19_limit_cycles_and_eq20_settles() {
    let servo = run("r2_high_bandwidth");
    let model = run("r2_high_bandwidth_model");
    let (b20, b19) = (band(&servo, 1.5, 2.5), band(&model, 1.5, 2.5));
    let (o20, o19) = (overshoot(&servo), overshoot(&model));
    eprintln!(
        "c = 150/s: eq. 20 overshoot {o20:.1} %, band {b20:.4} N; \
         eq. 19 overshoot {o19:.1} %, band {b19:.3} N"
    );
    assert!(b19 > 1.0, "eq. 19 should limit-cycle: band {b19} N");
    assert!(b20 < 0.05, "eq. 20 should settle: band {b20} N");
    assert!(o19 > o20, "eq. 19 overshoots {o19:.1} %, eq. 20 {o20:.1} %");
}

/// The limit cycle of eq. 19 comes from the arm's dynamics, not from its
/// friction: at c = 100/s, scaling the joints' friction down tenfold
/// (`manutec_r2(friction: 0.1)`) makes it larger, not smaller.
#[test]
fn the_eq19_limit_cycle_is_not_caused_by_friction() {
    let source = std::fs::read_to_string(common::source("programs/r2_high_bandwidth_model.fprog"))
        .expect("program");
    let band_with = |friction: &str| {
        let text: String = source
            .replace("c: 150/s", "c: 100/s")
            .replace(
                "manutec_r2(cycle: 2 ms)",
                &format!("manutec_r2(cycle: 2 ms, friction: {friction})"),
            )
            .lines()
            .filter(|l| !l.trim_start().starts_with("assert("))
            .collect::<Vec<_>>()
            .join("\n");
        let dir = std::env::temp_dir().join(format!("fprog-r2-step-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join(format!("friction-{friction}.fprog"));
        std::fs::write(&path, text).expect("write");
        band(&after_step(&common::run_program(&path)), 1.5, 2.5)
    };
    let (full, tenth) = (band_with("1"), band_with("0.1"));
    eprintln!(
        "c = 100/s, eq. 19: band {full:.3} N with the r3's friction, {tenth:.3} N with a tenth"
    );
    assert!(
        tenth > 5.0 * full,
        "a tenth of the friction: {tenth} N against {full} N"
    );
}
