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
        "(m, rad)",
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
    assert_eq!(&header[..3], ["t [s]", "mode.x", "mode.y"]);
    // x is velocity-controlled from 2 s: its f_des holds m/s then.
    assert_eq!(header[7], "f_des.x [N | m/s in velocity mode]");
    assert_eq!(header[13], "f_act.x [N]");
    assert_eq!(header[10], "f_des.rx [Nm]");
    assert_eq!(header[15], "f_act.z [N]");
    assert_eq!(header[21], "p_pln.z [m]");
    assert_eq!(header[42], "p_act.rz [rad]");
    let row: Vec<&str> = lines[1 + 600].split(',').collect();
    assert_eq!(row.len(), header.len());
    assert_eq!(&row[..4], ["1.2", "position", "position", "force"]);
    let a = synthetic::axes_at(600);
    let p_act_z: f64 = row[header
        .iter()
        .position(|h| *h == "p_act.z [m]")
        .expect("col")]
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
    assert_eq!(csv("joints")[0], "t [s],q_des.1 [rad],q_des.2 [rad],q_des.3 [rad],q_des.4 [rad],q_des.5 [rad],q_des.6 [rad],q_act.1 [rad],q_act.2 [rad],q_act.3 [rad],q_act.4 [rad],q_act.5 [rad],q_act.6 [rad]");
    assert_eq!(
        csv("wrench")[0],
        "t [s],force.x [N],force.y [N],force.z [N],torque.x [Nm],torque.y [Nm],torque.z [Nm]"
    );
    let events = csv("events");
    assert_eq!(events[0], "t [s],line,text");
    assert_eq!(
        events[2],
        "1.0,4,\"switch z: position -> force \"\"contact\"\"\""
    );
    let mut sink = Vec::new();
    let err = write_csv(&synthetic::trace(5), "/fprog/controller", &mut sink).expect_err("unknown");
    assert!(matches!(err, TraceError::UnknownChannel(_)), "{err:?}");
}

#[test]
fn a_distance_controlled_axis_says_its_force_columns_hold_metres() {
    use fprog::control::ModeKind;
    let mut trace = synthetic::trace(10);
    trace.axes[5].mode[2] = ModeKind::Distance;
    let mut out = Vec::new();
    write_csv(&trace, "axes", &mut out).expect("csv");
    let text = String::from_utf8(out).expect("utf-8");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    assert_eq!(header[9], "f_des.z [N | m in distance mode]");
    assert_eq!(header[15], "f_act.z [N | m in distance mode]");
    assert_eq!(header[8], "f_des.y [N]");
    trace.axes[6].mode[4] = ModeKind::Velocity;
    let mut out = Vec::new();
    write_csv(&trace, "axes", &mut out).expect("csv");
    let text = String::from_utf8(out).expect("utf-8");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    assert_eq!(header[11], "f_des.ry [Nm | rad/s in velocity mode]");
    assert_eq!(header[17], "f_act.ry [Nm]");
}
