//! A deterministic synthetic run (no controller, closed-form signals) for
//! tests, benchmarks and trying out `fprog trace`: an approach in position
//! control, contact and force control on z with a first-order force rise, a
//! velocity-controlled slide on x, and a small rotation about z.
//!
//! Every value is a function of the cycle number only, so two calls give
//! bit-identical traces.

use std::collections::BTreeMap;

use super::meta::META_KEYS;
use super::reader::Trace;
use super::record::{AxesRecord, EventRecord, JointsRecord, WrenchRecord};
use crate::control::ModeKind;

/// The control cycle of the synthetic run (s).
pub const CYCLE: f64 = 0.002;

/// The axes record of cycle `k`.
pub fn axes_at(k: u64) -> AxesRecord {
    let t = k as f64 * CYCLE;
    let contact = 1.0;
    let slide = 2.0;
    let mut r = AxesRecord {
        t,
        ..AxesRecord::default()
    };
    let approach = (t.min(contact)) * 0.02;
    r.p_pln = [0.4, 0.0, 0.3 - approach, 0.0, 0.0, 0.1 * (0.5 * t).sin()];
    if t >= contact {
        r.mode[2] = ModeKind::Force;
        r.f_des[2] = -10.0;
        let rise = 1.0 - (-(t - contact) / 0.05).exp();
        r.f_act[2] = -10.0 * rise + 0.05 * (37.0 * t).sin();
        r.p_cor[2] = -0.0005 * rise;
    }
    if t >= slide {
        r.mode[0] = ModeKind::Velocity;
        r.p_cor[0] = 0.01 * (t - slide);
        r.f_act[0] = 0.8 + 0.01 * (11.0 * t).cos();
    }
    for i in 0..6 {
        r.p_des[i] = r.p_pln[i] + r.p_cor[i];
        r.p_act[i] = r.p_des[i] - 1e-5 * (3.0 * t + i as f64).sin();
    }
    r
}

/// The joints record of cycle `k`.
pub fn joints_at(k: u64) -> JointsRecord {
    let t = k as f64 * CYCLE;
    let mut r = JointsRecord {
        t,
        ..JointsRecord::default()
    };
    for i in 0..6 {
        r.q_des[i] = 0.1 * i as f64 + 0.05 * (0.7 * t + i as f64).sin();
        r.q_act[i] = r.q_des[i] - 1e-4 * (0.7 * t).cos();
    }
    r
}

/// The wrench record of cycle `k` (one sensor sample per cycle).
pub fn wrench_at(k: u64) -> WrenchRecord {
    let a = axes_at(k);
    WrenchRecord {
        t: a.t,
        force: [a.f_act[0], a.f_act[1], a.f_act[2]],
        torque: [0.01 * (5.0 * a.t).sin(), 0.0, -0.002],
    }
}

/// The events of a run of `cycles` cycles (statements started, switch-overs).
pub fn events(cycles: u64) -> Vec<EventRecord> {
    let end = cycles as f64 * CYCLE;
    let all = [
        (0.0, 3, "move approach"),
        (1.0, 4, "switch z: position -> force \"contact\""),
        (2.0, 6, "switch x: position -> velocity"),
    ];
    all.iter()
        .filter(|(t, _, _)| *t < end)
        .map(|(t, line, text)| EventRecord {
            t: *t,
            line: *line,
            text: (*text).to_owned(),
        })
        .collect()
}

/// The start metadata of the synthetic run.
pub fn metadata() -> super::Metadata {
    let mut meta = super::Metadata::new(
        "programs/synthetic.fprog",
        "// synthetic\nmove approach\n",
        42,
    );
    meta.parameters = BTreeMap::from([
        ("force".to_owned(), "10 N".to_owned()),
        ("speed".to_owned(), "10 mm/s".to_owned()),
    ]);
    meta
}

/// The whole synthetic run of `cycles` cycles as a [`Trace`] (as read back
/// from a file the recorder wrote and finished with `final_state(cycles)`).
pub fn trace(cycles: u64) -> Trace {
    let mut metadata: BTreeMap<String, BTreeMap<String, String>> = metadata()
        .records()
        .into_iter()
        .map(|(name, map)| (name.to_owned(), map))
        .collect();
    metadata.insert(super::meta::FINAL.to_owned(), final_state(cycles).record());
    debug_assert!(META_KEYS.iter().all(|k| metadata.contains_key(*k)));
    Trace {
        metadata,
        axes: (0..cycles).map(axes_at).collect(),
        joints: (0..cycles).map(joints_at).collect(),
        wrench: (0..cycles).map(wrench_at).collect(),
        events: events(cycles),
        link: Vec::new(),
        truncated: None,
    }
}

/// The final state of a synthetic run of `cycles` cycles.
pub fn final_state(cycles: u64) -> super::FinalState {
    let last = axes_at(cycles.saturating_sub(1));
    super::FinalState {
        t: last.t,
        p_act: last.p_act,
        outcome: super::Outcome::Ok,
    }
}
