//! Kinematics of the simulated Manutec r2: FK/IK round trips, the Jacobian
//! against finite differences of FK, singularities and unreachable poses.

use crate::common::SplitMix64;
use fprog::robot::manutec::{home, IkError, Kinematics, Singularity};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// A joint vector within the ranges (shrunk by 1°), at least `margin` away
/// from every singularity (in the sense of `Kinematics::singularity`).
fn random_joints(kin: &Kinematics, rng: &mut SplitMix64, margin: f64) -> Vector6<f64> {
    loop {
        let mut q = Vector6::zeros();
        for (i, range) in kin.geometry.limits.iter().enumerate() {
            let shrink = 1f64.to_radians();
            q[i] = rng.uniform(range.min + shrink, range.max - shrink);
        }
        if kin.singularity(&q, margin).is_none() {
            return q;
        }
    }
}

fn rotation_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    a.rotation.angle_to(&b.rotation)
}

#[test]
fn fk_ik_round_trip_over_random_joints() {
    let kin = Kinematics::manutec_r2();
    let mut rng = SplitMix64(0x5EED_2026);
    let mut worst_position = 0.0f64;
    let mut worst_orientation = 0.0f64;
    for _ in 0..6000 {
        let q = random_joints(&kin, &mut rng, 0.05);
        let pose = kin.fk(&q);
        let solved = kin
            .ik(&pose, &q)
            .expect("pose of a regular joint vector within range");
        let back = kin.fk(&solved);
        worst_position =
            worst_position.max((back.translation.vector - pose.translation.vector).norm());
        worst_orientation = worst_orientation.max(rotation_error(&back, &pose));
        assert!(
            (solved - q).amax() < 1e-9,
            "ik(fk(q)) = {solved} differs from q = {q}"
        );
    }
    assert!(worst_position < 1e-9, "position error {worst_position} m");
    assert!(
        worst_orientation < 1e-9,
        "orientation error {worst_orientation} rad"
    );
}

#[test]
fn ik_from_a_distant_reference_still_reaches_the_pose() {
    let kin = Kinematics::manutec_r2();
    let mut rng = SplitMix64(7);
    for _ in 0..2000 {
        let q = random_joints(&kin, &mut rng, 0.05);
        let q_near = random_joints(&kin, &mut rng, 0.05);
        let pose = kin.fk(&q);
        match kin.ik(&pose, &q_near) {
            Ok(solved) => {
                assert!(kin.geometry.within_limits(&solved));
                let back = kin.fk(&solved);
                assert!((back.translation.vector - pose.translation.vector).norm() < 1e-9);
                assert!(rotation_error(&back, &pose) < 1e-9);
                // The chosen solution is at least as near as the one we started from.
                assert!((solved - q_near).norm() <= (q - q_near).norm() + 1e-9);
            }
            Err(error) => panic!("pose of {q} refused: {error}"),
        }
    }
}

#[test]
fn jacobian_matches_central_differences_of_fk() {
    let kin = Kinematics::manutec_r2();
    let mut rng = SplitMix64(42);
    let h = 1e-6;
    for _ in 0..500 {
        let q = random_joints(&kin, &mut rng, 0.01);
        let jacobian = kin.jacobian(&q);
        for i in 0..6 {
            let mut plus = q;
            let mut minus = q;
            plus[i] += h;
            minus[i] -= h;
            let (p, m) = (kin.fk(&plus), kin.fk(&minus));
            let v = (p.translation.vector - m.translation.vector) / (2.0 * h);
            let w = (p.rotation * m.rotation.inverse()).scaled_axis() / (2.0 * h);
            let column = jacobian.column(i);
            assert!(
                (column.fixed_rows::<3>(0) - v).amax() < 1e-6,
                "linear column {i} at {q}"
            );
            assert!(
                (column.fixed_rows::<3>(3) - w).amax() < 1e-6,
                "angular column {i} at {q}"
            );
        }
    }
}

fn tool_down_at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    let rot_x = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Isometry3::from_parts(Translation3::new(x, y, z), rot_x)
}

#[test]
fn grinding_poses_are_reachable_and_regular() {
    let kin = Kinematics::manutec_r2();
    for y in [-0.1, 0.0, 0.05, 0.1] {
        let pose = tool_down_at(0.6, y, 0.4);
        let q = kin.ik(&pose, &home()).expect("grinding pose reachable");
        assert!(
            kin.singularity(&q, 0.3).is_none(),
            "grinding pose near a singularity: {q}"
        );
        let tool_z = kin.fk(&q).rotation * Vector3::z();
        assert!(
            (tool_z + Vector3::z()).norm() < 1e-9,
            "tool not pointing down"
        );
        println!(
            "grinding pose y = {y}: q = {q}, min singular value {}",
            kin.min_singular_value(&q)
        );
        assert!(kin.min_singular_value(&q) > 0.05);
    }
}

#[test]
fn home_is_clear_of_singularities_and_points_forward() {
    let kin = Kinematics::manutec_r2();
    let q = home();
    // The wrist centre is 115 mm off axis 1, 0.093 of the reach.
    assert!(kin.singularity(&q, 0.05).is_none());
    println!("home: min singular value {}", kin.min_singular_value(&q));
    assert!(kin.min_singular_value(&q) > 0.02);
    let tool_z = kin.fk(&q).rotation * Vector3::z();
    assert!(
        (tool_z - Vector3::x()).norm() < 1e-12,
        "home tool axis {tool_z}"
    );
}

#[test]
fn singular_poses_are_detected() {
    let kin = Kinematics::manutec_r2();
    let mut wrist = home();
    wrist[4] = 0.0;
    assert_eq!(kin.singularity(&wrist, 1e-3), Some(Singularity::Wrist));
    assert!(kin.manipulability(&wrist) < 1e-12);

    let mut elbow = home();
    elbow[2] = 0.0;
    assert_eq!(kin.singularity(&elbow, 1e-3), Some(Singularity::Elbow));
    assert!(kin.min_singular_value(&elbow) < 1e-12);

    // Wrist centre on axis 1: upper arm tilted back, forearm forward, equal horizontal reach.
    let (a, b) = (kin.geometry.upper_arm, kin.geometry.forearm);
    let q2 = -0.4f64;
    let q3 = (-a * q2.sin() / b).asin() - q2;
    let shoulder = Vector6::new(0.3, q2, q3, 0.2, 0.7, 0.1);
    assert_eq!(
        kin.singularity(&shoulder, 1e-6),
        Some(Singularity::Shoulder)
    );
    assert!(kin.min_singular_value(&shoulder) < 1e-9);
    assert_eq!(
        kin.twist_to_joint(&shoulder, &Vector6::x()),
        Err(Singularity::Shoulder)
    );

    // IK refuses the singular poses instead of returning NaN.
    assert_eq!(
        kin.ik(&kin.fk(&wrist), &wrist),
        Err(IkError::Singular(Singularity::Wrist))
    );
    assert_eq!(
        kin.ik(&kin.fk(&elbow), &elbow),
        Err(IkError::Singular(Singularity::Elbow))
    );
    assert_eq!(
        kin.ik(&kin.fk(&shoulder), &shoulder),
        Err(IkError::Singular(Singularity::Shoulder))
    );
}

#[test]
fn unreachable_and_non_finite_poses_are_refused() {
    let kin = Kinematics::manutec_r2();
    assert_eq!(
        kin.ik(&tool_down_at(3.0, 0.0, 0.4), &home()),
        Err(IkError::Unreachable)
    );
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert_eq!(kin.ik(&nan, &home()), Err(IkError::NotFinite));
    // Too close to the shoulder: only a fold beyond joint 3's range reaches it.
    let near = Isometry3::from_parts(
        Translation3::new(0.26, 0.0, 0.7),
        UnitQuaternion::identity(),
    );
    let near = near * Isometry3::translation(0.0, 0.0, 0.3);
    assert_eq!(kin.ik(&near, &home()), Err(IkError::OutOfLimits));
}

#[test]
fn twist_to_joint_inverts_the_jacobian_and_dls_stays_bounded() {
    let kin = Kinematics::manutec_r2();
    let q = home();
    let twist = Vector6::new(1e-3, -2e-3, 0.5e-3, 1e-3, 0.0, -2e-3);
    let dq = kin.twist_to_joint(&q, &twist).expect("home is regular");
    assert!((kin.jacobian(&q) * dq - twist).amax() < 1e-12);
    // Far from singularities a small damping barely changes the step.
    let dls = kin.dls_step(&q, &twist, 1e-4);
    assert!((dls - dq).amax() < 1e-6 * dq.amax().max(1.0));
    // At the wrist singularity the damped step is bounded by |twist| / (2 lambda).
    let mut wrist = home();
    wrist[4] = 1e-9;
    let lambda = 0.01;
    let step = kin.dls_step(&wrist, &twist, lambda);
    assert!(step.iter().all(|x| x.is_finite()));
    assert!(step.norm() <= twist.norm() / (2.0 * lambda) + 1e-12);
    assert_eq!(kin.twist_to_joint(&wrist, &twist), Err(Singularity::Wrist));
}
