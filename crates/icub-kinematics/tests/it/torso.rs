//! The 10-joint preset: the left arm v2 with the torso released.

use glam::{DAffine3, DVec3};
use icub_kinematics::icub::{self, Torso};
use icub_kinematics::{IkTarget, solve};

use crate::fk::dh_forward_with_torso;
use crate::{max_abs_diff, random_q, rng, torso_fixture_path};

#[test]
fn torso_urdf_releases_the_three_torso_joints() {
    let generated = icub::left_arm_v2_torso_urdf();
    assert_eq!(generated, icub::left_arm_v2_urdf_with(Torso::Free));
    // Byte equality with the committed fixtures: `icub_preset::every_fixture_equals_its_generator`.
    // Ten revolute joints; the only fixed one is the hand frame's.
    assert_eq!(generated.matches("type=\"revolute\"").count(), 10);
    assert_eq!(generated.matches("type=\"fixed\"").count(), 1);
    assert!(generated.contains("<joint name=\"torso_pitch\" type=\"revolute\">"));
}

#[test]
fn torso_preset_has_ten_joints_with_ikin_limits() {
    let arm10 = icub::left_arm_v2_torso().unwrap();
    let arm7 = icub::left_arm_v2().unwrap();
    assert_eq!(arm10.dof(), 10);
    assert_eq!(Torso::Free.dof(), 10);
    assert_eq!(Torso::Blocked.dof(), 7);
    assert_eq!(arm10.joint_names(), icub::LEFT_ARM_TORSO_JOINTS);
    assert_eq!(
        icub::LEFT_ARM_TORSO_JOINTS[..3],
        ["torso_pitch", "torso_roll", "torso_yaw"]
    );
    assert_eq!(
        icub::LEFT_ARM_TORSO_JOINTS[icub::TORSO_DOF..],
        icub::LEFT_ARM_JOINTS
    );
    assert_eq!(arm10.base_link(), "root_link");
    assert_eq!(arm10.tip_link(), "l_hand_dh_frame");
    // iKin's iCubArm("left_v2") torso limits (deg), then the arm's, unchanged.
    let torso_deg = [(-22.0, 84.0), (-39.0, 39.0), (-59.0, 59.0)];
    for (limit, (lo, hi)) in arm10.limits().iter().zip(torso_deg) {
        assert!((limit.lower - f64::to_radians(lo)).abs() < 1e-15);
        assert!((limit.upper - f64::to_radians(hi)).abs() < 1e-15);
    }
    assert_eq!(arm10.limits()[icub::TORSO_DOF..], *arm7.limits());
    assert_eq!(
        arm10.link_names().collect::<Vec<_>>(),
        arm7.link_names().collect::<Vec<_>>()
    );
    // Loading the file from disk gives the same chain.
    let from_file = icub_kinematics::Chain::from_urdf_file(
        torso_fixture_path(),
        icub::BASE_LINK,
        icub::TIP_LINK,
    )
    .unwrap();
    let q = [0.2, -0.1, 0.3, -0.3, 0.8, 0.2, 1.2, 0.3, -0.4, 0.1];
    assert_eq!(from_file.forward(&q).unwrap(), arm10.forward(&q).unwrap());
}

#[test]
fn torso_at_zero_equals_the_seven_joint_chain() {
    let arm10 = icub::left_arm_v2_torso().unwrap();
    let arm7 = icub::left_arm_v2().unwrap();
    let mut r = rng(21);
    let mut worst = 0.0_f64;
    for _ in 0..200 {
        let q_arm = random_q(&mut r, arm7.limits(), None);
        let q: Vec<f64> = [0.0; 3].iter().chain(&q_arm).copied().collect();
        let seven = arm7.forward(&q_arm).unwrap();
        let ten = arm10.forward(&q).unwrap();
        worst = worst.max(max_abs_diff(&seven, &ten));
    }
    assert!(worst < 1e-12, "worst entry difference {worst:e}");
}

#[test]
fn torso_fk_equals_independent_dh_with_the_torso_moving() {
    let arm = icub::left_arm_v2_torso().unwrap();
    let arm7 = icub::left_arm_v2().unwrap();
    let mut r = rng(23);
    let mut worst_position = 0.0_f64;
    let mut worst_rotation = 0.0_f64;
    let mut smallest_torso_effect = f64::INFINITY;
    for _ in 0..200 {
        let q = random_q(&mut r, arm.limits(), None);
        let q_torso = [q[0], q[1], q[2]];
        assert!(q_torso.iter().all(|a| *a != 0.0));
        let ours = arm.forward(&q).unwrap();
        let reference = dh_forward_with_torso(q_torso, &q[3..]);
        worst_position = worst_position.max((ours.translation - reference.translation).length());
        worst_rotation = worst_rotation.max(max_abs_diff(
            &DAffine3::from_mat3(ours.matrix3),
            &DAffine3::from_mat3(reference.matrix3),
        ));
        // The torso really moves the hand (the comparison is not the 7-joint one again).
        let blocked = arm7.forward(&q[3..]).unwrap();
        smallest_torso_effect =
            smallest_torso_effect.min((ours.translation - blocked.translation).length());
    }
    assert!(worst_position < 1e-12, "position {worst_position:e} m");
    assert!(worst_rotation < 1e-12, "rotation {worst_rotation:e}");
    assert!(
        smallest_torso_effect > 1e-4,
        "torso effect {smallest_torso_effect:e} m"
    );
}

#[test]
fn torso_axes_in_the_root_frame() {
    // Jacobian columns at q = 0 (the torso upright): torso pitch turns about root -y (so
    // positive pitch leans the chest forward, toward -x), torso roll about root +x and torso yaw
    // about root -z.
    let arm = icub::left_arm_v2_torso().unwrap();
    let mut jac = [[0.0; 6]; 10];
    arm.jacobian(&[0.0; 10], &mut jac).unwrap();
    let axis = |j: usize| DVec3::new(jac[j][3], jac[j][4], jac[j][5]);
    let expected = [-DVec3::Y, DVec3::X, -DVec3::Z];
    for (j, e) in expected.into_iter().enumerate() {
        assert!((axis(j) - e).length() < 1e-12, "joint {j}: {}", axis(j));
    }
    // Positive pitch brings the shoulder forward (root -x).
    let mut frames = vec![DAffine3::IDENTITY; arm.n_links()];
    let names: Vec<&str> = arm.link_names().collect();
    let shoulder = names.iter().position(|n| *n == "l_shoulder_1").unwrap();
    arm.forward_all(&[0.0; 10], &mut frames).unwrap();
    let upright = frames[shoulder].translation;
    let mut leaning = [0.0; 10];
    leaning[0] = 0.3;
    arm.forward_all(&leaning, &mut frames).unwrap();
    assert!(
        frames[shoulder].translation.x < upright.x - 0.03,
        "{upright} -> {}",
        frames[shoulder].translation
    );
}

#[test]
fn torso_jacobian_matches_finite_differences() {
    let arm = icub::left_arm_v2_torso().unwrap();
    let mut r = rng(25);
    let h = 1e-6;
    let mut jac = [[0.0; 6]; 10];
    for _ in 0..20 {
        let q = random_q(&mut r, arm.limits(), None);
        let pose = arm.jacobian(&q, &mut jac).unwrap();
        assert!(max_abs_diff(&pose, &arm.forward(&q).unwrap()) < 1e-15);
        for (j, column) in jac.iter().enumerate() {
            let mut plus = q.clone();
            let mut minus = q.clone();
            plus[j] += h;
            minus[j] -= h;
            let tp = arm.forward(&plus).unwrap();
            let tm = arm.forward(&minus).unwrap();
            let linear = (tp.translation - tm.translation) / (2.0 * h);
            let w = (tp.matrix3 - tm.matrix3) * (1.0 / (2.0 * h)) * pose.matrix3.transpose();
            let angular = DVec3::new(
                0.5 * (w.y_axis.z - w.z_axis.y),
                0.5 * (w.z_axis.x - w.x_axis.z),
                0.5 * (w.x_axis.y - w.y_axis.x),
            );
            assert!(
                (DVec3::new(column[0], column[1], column[2]) - linear).length() < 1e-8,
                "joint {j}"
            );
            assert!(
                (DVec3::new(column[3], column[4], column[5]) - angular).length() < 1e-8,
                "joint {j}"
            );
        }
    }
}

#[test]
fn torso_constraints_pad_the_arm_rows_with_zero_torso_columns() {
    let c7 = icub::left_arm_v2_constraints();
    let c10 = icub::left_arm_v2_torso_constraints();
    assert_eq!(c10.rows.len(), c7.rows.len());
    c10.validate(10).unwrap();
    for (row10, row7) in c10.rows.iter().zip(&c7.rows) {
        assert_eq!(row10.coefficients.len(), 10);
        assert_eq!(row10.coefficients[..icub::TORSO_DOF], [0.0; 3]);
        assert_eq!(row10.coefficients[icub::TORSO_DOF..], row7.coefficients[..]);
        assert_eq!(row10.bound, row7.bound);
    }
    // So the torso never changes whether a configuration is admissible.
    let arm = icub::left_arm_v2_torso().unwrap();
    let mut r = rng(27);
    for _ in 0..1000 {
        let q = random_q(&mut r, arm.limits(), None);
        assert_eq!(c10.is_satisfied(&q, 0.0), c7.is_satisfied(&q[3..], 0.0));
    }
    assert_eq!(
        icub::left_arm_v2_torso_solver_config().constraints,
        Some(c10)
    );
}

#[test]
fn torso_chain_solves_a_pose_inside_the_constraints() {
    let arm = icub::left_arm_v2_torso().unwrap();
    let cfg = icub::left_arm_v2_torso_solver_config();
    let constraints = icub::left_arm_v2_torso_constraints();
    let mut r = rng(29);
    for _ in 0..5 {
        let goal_q = random_q(&mut r, arm.limits(), Some(&constraints));
        let goal = arm.forward(&goal_q).unwrap();
        let solution = solve(&arm, &IkTarget::pose(&goal), &[0.0; 10], &cfg).unwrap();
        assert!(solution.converged, "{goal_q:?}");
        assert!(constraints.is_satisfied(&solution.q, 1e-9));
        let reached = arm.forward(&solution.q).unwrap();
        assert!((reached.translation - goal.translation).length() < 1e-4);
    }
}
