//! Forward kinematics and the Jacobian.

use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::icub;

use crate::{max_abs_diff, random_q, rng};

/// [`dh_forward_with_torso`] with the torso at zero (the 7-joint preset).
fn dh_forward(q_arm: &[f64]) -> DAffine3 {
    dh_forward_with_torso([0.0; 3], q_arm)
}

/// Independent iKin-style DH forward kinematics, written from the reading notes' table (not
/// from the crate's table): T = H0 * prod Rz(q_i + off_i) Tz(d_i) Tx(a_i) Rx(alpha_i), with the
/// torso pitch, roll, yaw angles `q_torso` and the 7 arm angles `q_arm`.
pub(crate) fn dh_forward_with_torso(q_torso: [f64; 3], q_arm: &[f64]) -> DAffine3 {
    // (a, d, alpha deg, offset deg)
    let table = [
        (0.032, 0.0, 90.0, 0.0),
        (0.0, -0.0055, 90.0, -90.0),
        (0.0233647, -0.1433, -90.0, 105.0),
        (0.0, 0.10774, -90.0, 90.0),
        (0.0, 0.0, 90.0, -90.0),
        (0.015, 0.15228, -90.0, 75.0),
        (-0.015, 0.0, 90.0, 0.0),
        (0.0, 0.1413, 90.0, -90.0),
        (0.0, 0.0, 90.0, 90.0),
        (0.0625, -0.02598, 0.0, 0.0),
    ];
    let h0 = DAffine3::from_mat3(DMat3::from_cols(
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
    ));
    let mut t = h0;
    for (i, (a, d, alpha, offset)) in table.into_iter().enumerate() {
        let q = if i < 3 { q_torso[i] } else { q_arm[i - 3] };
        let theta = q + f64::to_radians(offset);
        let (st, ct) = theta.sin_cos();
        let (sa, ca) = f64::to_radians(alpha).sin_cos();
        // The classic DH matrix, written out.
        let h = DAffine3::from_cols(
            DVec3::new(ct, st, 0.0),
            DVec3::new(-st * ca, ct * ca, sa),
            DVec3::new(st * sa, -ct * sa, ca),
            DVec3::new(a * ct, a * st, d),
        );
        t *= h;
    }
    t
}

#[test]
fn fixture_fk_equals_independent_dh_at_random_configurations() {
    let arm = icub::left_arm_v2().unwrap();
    let mut r = rng(11);
    let mut worst_position = 0.0_f64;
    let mut worst_rotation = 0.0_f64;
    for _ in 0..200 {
        let q = random_q(&mut r, arm.limits(), None);
        let ours = arm.forward(&q).unwrap();
        let reference = dh_forward(&q);
        worst_position = worst_position.max((ours.translation - reference.translation).length());
        worst_rotation = worst_rotation.max(max_abs_diff(
            &DAffine3::from_mat3(ours.matrix3),
            &DAffine3::from_mat3(reference.matrix3),
        ));
    }
    assert!(worst_position < 1e-12, "position {worst_position:e} m");
    assert!(worst_rotation < 1e-12, "rotation {worst_rotation:e}");
}

#[test]
fn forward_all_ends_at_the_tip_and_passes_through_every_link() {
    let arm = icub::left_arm_v2().unwrap();
    let names: Vec<&str> = arm.link_names().collect();
    assert_eq!(
        names,
        [
            "torso_1",
            "torso_2",
            "chest",
            "l_shoulder_1",
            "l_shoulder_2",
            "l_upper_arm",
            "l_elbow_1",
            "l_forearm",
            "l_wrist_1",
            "l_hand",
            "l_hand_dh_frame"
        ]
    );
    let mut frames = vec![DAffine3::IDENTITY; arm.n_links()];
    let q = [-0.4, 0.9, 0.3, 1.1, -0.2, -0.5, 0.2];
    let tip = arm.forward_all(&q, &mut frames).unwrap();
    assert_eq!(*frames.last().unwrap(), tip);
    assert!(max_abs_diff(&tip, &arm.forward(&q).unwrap()) < 1e-15);
    // The shoulder-pitch link frame's z axis is the shoulder-roll axis, which does not depend
    // on the arm joints: compare with the same frame at q = 0.
    let mut frames0 = vec![DAffine3::IDENTITY; arm.n_links()];
    arm.forward_all(&[0.0; 7], &mut frames0).unwrap();
    for link in 0..3 {
        assert!(
            max_abs_diff(&frames[link], &frames0[link]) < 1e-15,
            "torso link {link}"
        );
    }
    // Wrong buffer length is an error.
    let mut short = vec![DAffine3::IDENTITY; 3];
    assert!(arm.forward_all(&q, &mut short).is_err());
}

#[test]
fn jacobian_matches_finite_differences() {
    let arm = icub::left_arm_v2().unwrap();
    let mut r = rng(5);
    for _ in 0..50 {
        let q = random_q(&mut r, arm.limits(), None);
        crate::assert_jacobian_matches_finite_differences(&arm, &q, "left arm");
    }
}

#[test]
fn bad_joint_vectors_are_errors() {
    use icub_kinematics::KinematicsError as E;
    let arm = icub::left_arm_v2().unwrap();
    let mut jac = [[0.0; 6]; 7];
    let check = |result: Result<DAffine3, E>, expect: &str| {
        let err = result.unwrap_err();
        let matches = match &err {
            E::WrongJointCount { .. } => expect == "count",
            E::NonFinite { .. } => expect == "finite",
            _ => false,
        };
        assert!(matches, "expected {expect}, got {err:?}");
    };
    check(arm.forward(&[0.0; 6]), "count");
    check(arm.forward(&[0.0; 8]), "count");
    check(
        arm.forward(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]),
        "finite",
    );
    check(arm.jacobian(&[0.0; 6], &mut jac), "count");
    check(arm.jacobian(&[0.0; 7], &mut jac[..6]), "count");
    check(arm.jacobian(&[f64::INFINITY; 7], &mut jac), "finite");
}
