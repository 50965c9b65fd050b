//! The soak (ignored by default; under a minute of wall time):
//! one simulated hour of grinding on the r2, `programs/soak/r2_grinding_hour.fprog`,
//! recorded to a trace by the command line as a user runs it. Memory must
//! stay flat (the resident set sampled while it runs), the controller's
//! state bounded by the physics, and the trace complete and readable.
//! Run: `cargo test --test suite -- --ignored soak:: --nocapture`.

use std::time::{Duration, Instant};

fn rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
#[ignore]
fn one_simulated_hour_of_grinding_on_the_r2() {
    let program = crate::common::source("programs/soak/r2_grinding_hour.fprog");
    let trace = std::env::temp_dir().join(format!("fprog-soak-{}.mcap", std::process::id()));
    let start = Instant::now();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_fprog"))
        .args([
            "run",
            program.to_str().unwrap(),
            // 1.8 million cycles of messages: beyond the default 1 GB
            "--max-trace-size",
            "2GB",
            "--trace",
            trace.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut samples = Vec::new();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{status}");
            break;
        }
        if let Some(kb) = rss_kb(child.id()) {
            samples.push((start.elapsed().as_secs_f64(), kb));
        }
        // a tenth of a second: the hour takes about 10 s of wall time now
        std::thread::sleep(Duration::from_millis(100));
    }
    let wall = start.elapsed();
    let output = child.wait_with_output().unwrap();
    println!("{}", String::from_utf8_lossy(&output.stdout));
    // memory: the resident set of the last tenth of the run against that
    // of its first tenth (after the start-up)
    let n = samples.len();
    assert!(n >= 20, "{n} samples");
    let early = samples[n / 20..n / 10].iter().map(|s| s.1).max().unwrap();
    let late = samples[n * 9 / 10..].iter().map(|s| s.1).max().unwrap();
    let size = std::fs::metadata(&trace).unwrap().len();
    println!(
        "soak: wall {:.0} s, RSS early {early} kB, late {late} kB, trace {:.1} MB",
        wall.as_secs_f64(),
        size as f64 / 1e6
    );
    // the run's own state is flat (6.4 MB without a trace, start to end);
    // with one, the writer keeps a chunk index per chunk for the MCAP
    // summary: a growth of a fraction of a percent of the trace's size
    assert!(
        (late.saturating_sub(early) as f64) * 1e3 < 0.01 * size as f64,
        "memory grew from {early} kB to {late} kB for a trace of {size} bytes"
    );
    // the trace: complete and readable, the controller's state bounded
    let t = fprog::trace::read(&trace).expect("readable");
    assert!(t.axes.len() >= 1_800_000, "{} cycles", t.axes.len());
    assert!(t.axes.last().unwrap().t >= 3600.0);
    assert!(fprog::fuzzing::non_finite(&t).is_none());
    let in_contact = t.axes.iter().filter(|a| a.mode[2].name() == "force");
    let (mut f_max, mut cor_min, mut cor_max) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for a in in_contact {
        f_max = f_max.max(a.f_act[2].abs());
        cor_min = cor_min.min(a.p_cor[2]);
        cor_max = cor_max.max(a.p_cor[2]);
    }
    println!(
        "soak: |f_act.z| up to {f_max:.1} N, p_cor.z from {:.3} mm to {:.3} mm",
        cor_min * 1e3,
        cor_max * 1e3
    );
    // 30 N on 12000 N/m is 2.5 mm of press; noise of 1.5 N on top
    assert!(f_max < 45.0, "{f_max} N");
    let (lo, hi) = t
        .axes
        .iter()
        .filter(|a| a.mode[2].name() == "force")
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), a| {
            (l.min(a.p_act[2]), h.max(a.p_act[2]))
        });
    println!(
        "soak: p_act.z from {:.3} mm to {:.3} mm",
        lo * 1e3,
        hi * 1e3
    );
    assert!(
        lo > -0.001 && hi < 0.004,
        "the tool left the contact: {lo} .. {hi} m"
    );
    // the correction is bounded by the physics: within the press into the
    // table (2.5 mm, 30 N on 12000 N/m, with the noise on top), and on the
    // mean the same in the hour's last six minutes as in its second six (the
    // means of six-minute windows scatter by a few um with the noise of the
    // force; summed in joint space the correction crept by about 15 um/s,
    // 54 mm over the hour, while the tool stayed where the contact put it)
    assert!(
        cor_min > -0.004 && cor_max < 0.004,
        "p_cor.z from {cor_min} m to {cor_max} m"
    );
    let in_force = || t.axes.iter().filter(|a| a.mode[2].name() == "force");
    let lag = in_force()
        .map(|a| (a.p_des[2] - a.p_act[2]).abs())
        .fold(0.0f64, f64::max);
    let mean = |from: f64, to: f64| {
        let window: Vec<f64> = in_force()
            .filter(|a| a.t >= from && a.t < to)
            .map(|a| a.p_cor[2])
            .collect();
        window.iter().sum::<f64>() / window.len() as f64
    };
    let (early, late) = (mean(360.0, 720.0), mean(3240.0, 3600.0));
    println!(
        "soak: |p_des.z - p_act.z| up to {:.3} mm; mean p_cor.z {:.4} mm (t 360-720 s), {:.4} mm (t 3240-3600 s)",
        lag * 1e3,
        early * 1e3,
        late * 1e3
    );
    assert!(
        (late - early).abs() < 20e-6,
        "p_cor.z crept from {early} m to {late} m"
    );
    let _ = std::fs::remove_file(&trace);
}
