//! The iCub right arm preset: fixtures, an independent DH product, the mirror of the left arm,
//! the Jacobian and the solver.

use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::icub::{self, Side, Torso};
use icub_kinematics::{IkTarget, solve};

use crate::{max_abs_diff, random_q, rng, rotation_angle, workspace_root};

/// Independent iKin-style DH forward kinematics of `iCubArm("right_v2")`, written from iKin's
/// table (`iKinFwd.cpp`, not from the crate's table): T = H0 * prod Rz(q_i + off_i) Tz(d_i)
/// Tx(a_i) Rx(alpha_i), torso pitch, roll, yaw first.
fn right_dh_forward(q: &[f64; 10]) -> DAffine3 {
    // (a, d, alpha deg, offset deg)
    let table = [
        (0.032, 0.0, 90.0, 0.0),
        (0.0, -0.0055, 90.0, -90.0),
        (-0.0233647, -0.1433, 90.0, -105.0),
        (0.0, -0.10774, 90.0, -90.0),
        (0.0, 0.0, -90.0, -90.0),
        (-0.015, -0.15228, -90.0, -105.0),
        (0.015, 0.0, 90.0, 0.0),
        (0.0, -0.1413, 90.0, -90.0),
        (0.0, 0.0, 90.0, 90.0),
        (0.0625, 0.02598, 0.0, 180.0),
    ];
    let mut t = DAffine3::from_mat3(DMat3::from_cols(
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
    ));
    for ((a, d, alpha, offset), qi) in table.into_iter().zip(q) {
        let (st, ct) = (qi + f64::to_radians(offset)).sin_cos();
        let (sa, ca) = f64::to_radians(alpha).sin_cos();
        t *= DAffine3::from_cols(
            DVec3::new(ct, st, 0.0),
            DVec3::new(-st * ca, ct * ca, sa),
            DVec3::new(st * sa, -ct * sa, ca),
            DVec3::new(a * ct, a * st, d),
        );
    }
    t
}

#[test]
fn right_preset_has_the_seven_arm_joints_with_the_left_arms_limits() {
    let right = icub::right_arm_v2().unwrap();
    let left = icub::left_arm_v2().unwrap();
    assert_eq!(right.joint_names(), icub::RIGHT_ARM_JOINTS);
    assert_eq!(right.base_link(), "root_link");
    assert_eq!(right.tip_link(), "r_hand_dh_frame");
    assert_eq!(right.limits(), left.limits());
    let torso = icub::right_arm_v2_torso().unwrap();
    assert_eq!(torso.joint_names(), icub::RIGHT_ARM_TORSO_JOINTS);
    assert_eq!(torso.joint_names(), Side::Right.joints(Torso::Free));
    assert_eq!(
        &torso.joint_names()[..3],
        ["torso_pitch", "torso_roll", "torso_yaw"]
    );
    // Loading the file from disk gives the same chain.
    let path = workspace_root().join(icub::RIGHT_ARM_V2_FIXTURE_PATH);
    let from_file =
        icub_kinematics::Chain::from_urdf_file(path, icub::BASE_LINK, icub::RIGHT_TIP_LINK)
            .unwrap();
    let q = [-0.3, 0.8, 0.2, 1.2, 0.3, -0.4, 0.1];
    assert_eq!(from_file.forward(&q).unwrap(), right.forward(&q).unwrap());
}

#[test]
fn right_fk_equals_the_independent_dh_product_at_200_configurations() {
    let blocked = icub::right_arm_v2().unwrap();
    let free = icub::right_arm_v2_torso().unwrap();
    let mut r = rng(21);
    let (mut worst_position, mut worst_rotation) = (0.0_f64, 0.0_f64);
    for _ in 0..200 {
        let q = random_q(&mut r, free.limits(), None);
        let q10: [f64; 10] = q.clone().try_into().unwrap();
        let reference = right_dh_forward(&q10);
        let ours = free.forward(&q).unwrap();
        // The torso-blocked chain at the same arm angles is the DH product with torso = 0.
        let mut q_arm_only = q10;
        q_arm_only[..3].fill(0.0);
        let ours_blocked = blocked.forward(&q[3..]).unwrap();
        for (got, want) in [
            (ours, reference),
            (ours_blocked, right_dh_forward(&q_arm_only)),
        ] {
            worst_position = worst_position.max((got.translation - want.translation).length());
            worst_rotation = worst_rotation.max(max_abs_diff(
                &DAffine3::from_mat3(got.matrix3),
                &DAffine3::from_mat3(want.matrix3),
            ));
        }
    }
    assert!(worst_position < 1e-12, "position {worst_position:e} m");
    assert!(worst_rotation < 1e-12, "rotation {worst_rotation:e}");
}

#[test]
fn the_right_arm_is_the_left_arm_mirrored_with_the_palm_normal_reversed() {
    // Mirror in the root x-z plane (the robot's sagittal plane): y -> -y. With the same arm
    // angles and torso pitch, and the torso roll and yaw negated, the right hand is the mirrored
    // left hand: x (fingers) and y (thumb) mirrored, z negated (a mirror turns a right-handed
    // frame left-handed, and the hand frame keeps x and y).
    let left = icub::left_arm_v2_torso().unwrap();
    let right = icub::right_arm_v2_torso().unwrap();
    let mirror = |v: DVec3| DVec3::new(v.x, -v.y, v.z);
    let mut r = rng(22);
    for _ in 0..100 {
        let q_right = random_q(&mut r, right.limits(), None);
        let mut q_left = q_right.clone();
        // Roll and yaw limits are symmetric (+-39, +-59 deg), so the negated angles are valid.
        q_left[1] = -q_left[1];
        q_left[2] = -q_left[2];
        let l = left.forward(&q_left).unwrap();
        let rt = right.forward(&q_right).unwrap();
        let cases = [
            ("hand origin", rt.translation, mirror(l.translation)),
            ("point axis", rt.matrix3.x_axis, mirror(l.matrix3.x_axis)),
            ("grasp axis", rt.matrix3.y_axis, mirror(l.matrix3.y_axis)),
            ("hand z", rt.matrix3.z_axis, -mirror(l.matrix3.z_axis)),
        ];
        for (name, got, want) in cases {
            assert!((got - want).length() < 1e-12, "{name}: {got} != {want}");
        }
        // Out of the palm: mirrored left palm normal = right palm normal.
        let palm_left = l.matrix3 * Side::Left.palm_normal();
        let palm_right = rt.matrix3 * Side::Right.palm_normal();
        assert!((palm_right - mirror(palm_left)).length() < 1e-12);
    }
    // At q = 0 the right arm hangs on the robot's right (+y), fingers down.
    let hanging = right.forward(&[0.0; 10]).unwrap();
    assert!(hanging.translation.y > 0.05, "{}", hanging.translation);
    assert!((hanging.matrix3.x_axis - DVec3::NEG_Z).length() < 1e-12);
}

#[test]
fn right_jacobian_matches_finite_differences() {
    let arm = icub::right_arm_v2().unwrap();
    let mut r = rng(23);
    for _ in 0..50 {
        let q = random_q(&mut r, arm.limits(), None);
        crate::assert_jacobian_matches_finite_differences(&arm, &q, "right arm");
    }
}

#[test]
fn the_solver_reaches_right_arm_poses_inside_ikins_constraints() {
    let arm = icub::right_arm_v2().unwrap();
    let constraints = icub::right_arm_v2_constraints();
    let cfg = icub::arm_v2_solver_config(Side::Right, Torso::Blocked);
    let mut r = rng(24);
    let rest = [-0.5, 0.6, 0.3, 1.0, 0.0, -0.2, 0.0];
    assert!(constraints.is_satisfied(&rest, 0.0));
    let mut reached = 0;
    let n = 40;
    for _ in 0..n {
        let q_goal = random_q(&mut r, arm.limits(), Some(&constraints));
        let goal = arm.forward(&q_goal).unwrap();
        let solution = solve(&arm, &IkTarget::pose(&goal), &rest, &cfg).unwrap();
        assert!(constraints.is_satisfied(&solution.q, 1e-9));
        let pose = arm.forward(&solution.q).unwrap();
        if (pose.translation - goal.translation).length() < 1e-4
            && rotation_angle(&pose.matrix3, &goal.matrix3) < 1e-3
        {
            reached += 1;
        }
    }
    // The goals are reachable by construction (FK of admissible configurations), as in the left
    // arm's property test: the solver reaches every one from one rest posture.
    assert_eq!(reached, n);
}
