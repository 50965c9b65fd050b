//! `fprog trace` text views: the summary and CSV export of each channel.

use fprog::trace::{summary, synthetic, write_csv, TraceError};

#[test]
fn summary_names_program_parameters_channels_and_final_state() {
    let trace = synthetic::trace(1500);
    let text = summary(&trace);
    for expected in [
        "program:    programs/synthetic.fprog",
        "seed 42",
        "parameters: force = 10 N, speed = 10 mm/s",
        "duration:   2.998 s",
        "/fprog/axes        1500 messages",
        "/fprog/events         3 messages",
        "active axes: x z rz",
        "line    4  switch z: position -> force \"contact\"",
        "final:      ok at t = 2.998 s",
    ] {
        assert!(
            text.contains(expected),
            "summary lacks {expected:?}:\n{text}"
        );
    }
    assert!(!text.contains("TRUNCATED"));
    let mut cut = trace.clone();
    cut.metadata.remove("fprog.final");
    cut.truncated = Some("the file ends early".into());
    let text = summary(&cut);
    assert!(
        text.contains("none recorded") && text.contains("TRUNCATED:  the file ends early"),
        "{text}"
    );
}

fn csv(channel: &str) -> Vec<String> {
    let mut out = Vec::new();
    write_csv(&synthetic::trace(1500), channel, &mut out).expect("csv");
    String::from_utf8(out)
        .expect("utf-8")
        .lines()
        .map(str::to_owned)
        .collect()
}

#[test]
fn axes_csv_expands_arrays_and_names_modes() {
    let lines = csv("/fprog/axes");
    assert_eq!(lines.len(), 1501);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), 1 + 6 + 36);
    assert_eq!(&header[..3], ["t", "mode.x", "mode.y"]);
    assert_eq!(header[7], "f_des.x");
    assert_eq!(header[42], "p_act.rz");
    let row: Vec<&str> = lines[1 + 600].split(',').collect();
    assert_eq!(row.len(), header.len());
    assert_eq!(&row[..4], ["1.2", "position", "position", "force"]);
    let a = synthetic::axes_at(600);
    let p_act_z: f64 = row[header.iter().position(|h| *h == "p_act.z").expect("col")]
        .parse()
        .expect("float");
    assert_eq!(
        p_act_z.to_bits(),
        a.p_act[2].to_bits(),
        "CSV floats read back exactly"
    );
}

#[test]
fn other_channels_and_unknown_names() {
    assert_eq!(csv("joints")[0], "t,q_des.1,q_des.2,q_des.3,q_des.4,q_des.5,q_des.6,q_act.1,q_act.2,q_act.3,q_act.4,q_act.5,q_act.6");
    assert_eq!(
        csv("wrench")[0],
        "t,force.x,force.y,force.z,torque.x,torque.y,torque.z"
    );
    let events = csv("events");
    assert_eq!(events[0], "t,line,text");
    assert_eq!(
        events[2],
        "1.0,4,\"switch z: position -> force \"\"contact\"\"\""
    );
    let mut sink = Vec::new();
    let err = write_csv(&synthetic::trace(5), "/fprog/controller", &mut sink).expect_err("unknown");
    assert!(matches!(err, TraceError::UnknownChannel(_)), "{err:?}");
}
