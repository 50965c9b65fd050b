//! The golden-trace machinery on synthetic traces: identical runs pass, a
//! perturbed value fails naming channel, signal, time and both values,
//! tolerance edges, counts, modes, events, and bless-then-compare.

use std::path::PathBuf;

use fprog::control::ModeKind;
use fprog::trace::golden::{self, compare, GoldenError, Tolerance};
use fprog::trace::{synthetic, Outcome};

/// A fresh path for `name` (each test uses its own): a file left there by
/// an earlier test process with the same id is removed, or a test that
/// needs the golden file missing would find it blessed.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fprog-trace-golden-{}", std::process::id()));
    let path = dir.join(name);
    std::fs::create_dir_all(path.parent().expect("a file in the directory")).expect("temp dir");
    match std::fs::remove_file(&path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => panic!("cannot clear {}: {e}", path.display()),
    }
    path
}

#[test]
fn identical_traces_pass() {
    let a = synthetic::trace(1500);
    assert_eq!(
        compare(&a, &synthetic::trace(1500), &Tolerance::default()),
        Ok(())
    );
}

#[test]
fn a_perturbed_value_names_signal_time_and_values() {
    let golden = synthetic::trace(1500);
    let mut actual = golden.clone();
    actual.axes[617].p_act[2] += 1e-3;
    let m = compare(&actual, &golden, &Tolerance::default()).expect_err("differs");
    let first = m.first.as_ref().expect("a value mismatch");
    assert_eq!(
        (first.channel, first.signal.as_str(), first.index),
        ("/fprog/axes", "p_act.z", 617)
    );
    assert_eq!(m.values, 1);
    let text = m.to_string();
    let g = golden.axes[617].p_act[2];
    let expected = format!(
        "/fprog/axes p_act.z at t = 1.234 s (message 617): actual {}, golden {}",
        ryu::Buffer::new().format(g + 1e-3),
        ryu::Buffer::new().format(g)
    );
    assert!(
        text.starts_with(&expected),
        "{text}\nexpected to start with\n{expected}"
    );
    assert!(text.contains("> tolerance"), "{text}");
}

#[test]
fn the_earliest_difference_is_reported_first() {
    let golden = synthetic::trace(1500);
    let mut actual = golden.clone();
    actual.joints[1000].q_act[0] += 1.0;
    actual.wrench[400].torque[1] -= 1.0;
    actual.axes[900].f_act[2] += 1.0;
    let m = compare(&actual, &golden, &Tolerance::default()).expect_err("differs");
    let first = m.first.expect("first");
    assert_eq!(
        (first.channel, first.signal.as_str(), first.t),
        ("/fprog/wrench", "torque.y", 0.8)
    );
    assert_eq!(m.values, 3);
}

#[test]
fn tolerance_edges() {
    let tol = Tolerance::default();
    let golden = synthetic::trace(600);
    let k = 550;
    let g = golden.axes[k].f_act[2];
    assert!(
        g.abs() > 1.0,
        "the test wants a large golden value, got {g}"
    );
    let bound = tol.bound(g);
    assert_eq!(bound, 1e-9 + 1e-6 * g.abs());
    for (scale, passes) in [(0.5, true), (0.99, true), (1.01, false), (2.0, false)] {
        let mut actual = golden.clone();
        actual.axes[k].f_act[2] = g + scale * bound;
        assert_eq!(
            compare(&actual, &golden, &tol).is_ok(),
            passes,
            "difference {scale} x bound"
        );
    }
    // Near zero only the absolute part counts.
    let mut actual = golden.clone();
    assert_eq!(golden.axes[k].p_cor[1], 0.0);
    actual.axes[k].p_cor[1] = 0.9e-9;
    assert!(compare(&actual, &golden, &tol).is_ok());
    actual.axes[k].p_cor[1] = 1.1e-9;
    let m = compare(&actual, &golden, &tol).expect_err("beyond abs");
    assert_eq!(m.first.expect("first").signal, "p_cor.y");
    // A looser tolerance accepts what the default refuses.
    let loose = Tolerance {
        abs: 1e-6,
        rel: 0.0,
    };
    assert!(compare(&actual, &golden, &loose).is_ok());
}

#[test]
fn counts_modes_events_and_outcome_are_compared() {
    let golden = synthetic::trace(1500);
    let mut actual = synthetic::trace(1490);
    actual.metadata = golden.metadata.clone();
    let m = compare(&actual, &golden, &Tolerance::default()).expect_err("shorter");
    assert!(m.first.is_none());
    assert!(
        m.to_string()
            .contains("/fprog/axes: 1490 messages, golden has 1500"),
        "{m}"
    );

    let mut actual = golden.clone();
    actual.axes[700].mode[1] = ModeKind::Impedance;
    let m = compare(&actual, &golden, &Tolerance::default()).expect_err("mode");
    assert!(
        m.to_string().starts_with(
            "/fprog/axes mode.y at t = 1.4 s (message 700): actual impedance, golden position"
        ),
        "{m}"
    );

    let mut actual = golden.clone();
    actual.events[1].text = "switch z: position -> impedance".to_owned();
    let m = compare(&actual, &golden, &Tolerance::default()).expect_err("event");
    let first = m.first.expect("first");
    assert_eq!(
        (first.channel, first.signal.as_str(), first.t),
        ("/fprog/events", "text", 1.0)
    );

    let mut actual = golden.clone();
    let mut failed = synthetic::final_state(1500);
    failed.outcome = Outcome::Error("force limit on z".to_owned());
    actual
        .metadata
        .insert("fprog.final".to_owned(), failed.record());
    let m = compare(&actual, &golden, &Tolerance::default()).expect_err("outcome");
    assert!(
        m.to_string()
            .contains("final outcome: actual `error`, golden `ok`"),
        "{m}"
    );
}

#[test]
fn bless_writes_a_small_file_that_then_compares() {
    let run = synthetic::trace(2500); // 5 s of 2 ms cycles
    let path = temp("blessed/synthetic.mcap");
    golden::bless(&run, &path).expect("bless");
    let size = std::fs::metadata(&path).expect("golden exists").len();
    // 250 kept messages per channel, binary CDR, zstd 19: about 64 kB.
    assert!(size < 80_000, "golden file is {size} bytes");
    eprintln!("golden file of a 5 s run: {size} bytes");
    golden::check_golden_with(&run, &path, &Tolerance::default()).expect("the blessed run passes");

    // A changed run fails, with the message number of the full run (every
    // 10th message is kept: 2500 cycles / 250).
    let mut changed = run.clone();
    changed.axes[1190].p_des[2] += 1e-4;
    let err =
        golden::check_golden_with(&changed, &path, &Tolerance::default()).expect_err("differs");
    let text = err.to_string();
    assert!(
        text.contains("/fprog/axes p_des.z at t = 2.38 s (message 1190)"),
        "{text}"
    );
    assert!(text.contains("FPROG_BLESS=1"), "{text}");

    // A change between kept messages is invisible in values but not in counts.
    let longer = synthetic::trace(2501);
    let err = golden::check_golden_with(&longer, &path, &Tolerance::default()).expect_err("count");
    assert!(
        err.to_string()
            .contains("/fprog/axes: 2501 messages, golden has 2500"),
        "{err}"
    );
}

/// Blessing writes the golden file and comparing then passes; the
/// environment is read by `check_golden` only and never changed here (the
/// tests share one process).
#[test]
fn check_golden_blesses_only_when_asked() {
    let run = synthetic::trace(800);
    let path = temp("env/run.mcap");
    let err = golden::check_or_bless(&run, &path, false).expect_err("missing");
    assert!(matches!(err, GoldenError::Missing { .. }));
    assert!(err.to_string().contains("FPROG_BLESS=1"), "{err}");
    golden::check_or_bless(&run, &path, true).expect("bless");
    golden::check_or_bless(&run, &path, false).expect("compare passes after bless");
    let mut changed = run.clone();
    changed.joints[12].q_des[3] = 5.0; // kept: every 4th of 800
    assert!(matches!(
        golden::check_or_bless(&changed, &path, false),
        Err(GoldenError::Differs { .. })
    ));
}

#[test]
fn a_damaged_golden_file_is_an_error_not_a_partial_comparison() {
    let run = synthetic::trace(800);
    let path = temp("damaged/run.mcap");
    golden::bless(&run, &path).expect("bless");
    let bytes = std::fs::read(&path).expect("read");
    // Cut inside the summary, after all data: every message is still there,
    // but the file is not what was blessed.
    std::fs::write(&path, &bytes[..bytes.len() - 20]).expect("cut");
    let err = golden::check_golden_with(&run, &path, &Tolerance::default()).expect_err("damaged");
    assert!(matches!(err, GoldenError::Damaged { .. }), "{err:?}");
    assert!(err.to_string().contains("is damaged"), "{err}");
}
