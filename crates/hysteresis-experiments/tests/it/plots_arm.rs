//! The arm drawings: the link polyline from FK, the hand axes, the SVG of a few scenes.

use glam::DVec3;
use hysteresis_experiments::ExperimentError;
use hysteresis_experiments::placement::Placement;
use hysteresis_experiments::plots_arm::{self, ArmPose, Scene};
use tool_use::ArmDescription;

use crate::scratch_dir;

/// The polyline starts at the root origin, ends at FK's tip, has no repeated points and
/// contains every link frame origin.
fn check_polyline(arm: &ArmDescription, q: &[f64]) -> Vec<DVec3> {
    let points = plots_arm::arm_polyline(arm, q).unwrap();
    assert_eq!(points[0], DVec3::ZERO, "starts at the base");
    let tip = arm.chain().forward(q).unwrap().translation;
    assert!(
        points.last().unwrap().distance(tip) < 1e-12,
        "ends at the tip {tip}, got {}",
        points.last().unwrap()
    );
    for w in points.windows(2) {
        assert!(w[0].distance(w[1]) > 1e-12, "repeated point {}", w[0]);
    }
    assert!(points.len() >= 3 && points.len() <= arm.chain().n_links() + 1);
    let mut frames = vec![glam::DAffine3::IDENTITY; arm.chain().n_links()];
    arm.chain().forward_all(q, &mut frames).unwrap();
    for f in &frames {
        let nearest = points
            .iter()
            .map(|p| p.distance(f.translation))
            .fold(f64::INFINITY, f64::min);
        assert!(nearest <= 1e-12, "link origin {} is drawn", f.translation);
    }
    points
}

#[test]
fn arm_polyline_runs_from_the_base_to_the_tip_for_both_icub_presets() {
    let arm = ArmDescription::icub_left_v2().unwrap();
    let points = check_polyline(&arm, arm.rest_posture());
    // The left arm hangs at negative y (docs/frames.md).
    assert!(points.last().unwrap().y < -0.1, "{points:?}");
    for family in 0..2 {
        check_polyline(&arm, arm.family_posture(family));
    }
    let torso = ArmDescription::icub_left_v2_torso().unwrap();
    assert_eq!(torso.dof(), 10);
    let torso_points = check_polyline(&torso, torso.rest_posture());
    // With the torso at 0 the hand is where the 7-joint arm puts it.
    assert!(
        torso_points
            .last()
            .unwrap()
            .distance(*points.last().unwrap())
            < 1e-12
    );
    // Leaning the torso forward (pitch > 0, about -y through the root origin) moves the
    // shoulder (the highest point) to the front (-x) and the hand, already in front, down.
    let mut q = torso.rest_posture().to_vec();
    q[0] = 0.3;
    let leaned = check_polyline(&torso, &q);
    assert_eq!(leaned.len(), torso_points.len());
    let top = (0..leaned.len())
        .max_by(|&i, &j| torso_points[i].z.total_cmp(&torso_points[j].z))
        .unwrap();
    assert!(leaned[top].x < torso_points[top].x - 0.03, "{leaned:?}");
    assert!(leaned.last().unwrap().z < torso_points.last().unwrap().z - 0.05);
}

#[test]
fn hand_axes_are_the_rotated_hand_axes_and_their_cross_product() {
    let arm = ArmDescription::icub_left_v2().unwrap();
    let q = arm.family_posture(0);
    let pose = arm.chain().forward(q).unwrap();
    let [(p0, point), (p1, grasp), (p2, normal)] = plots_arm::hand_axes(&arm, q).unwrap();
    assert_eq!(p0, pose.translation);
    assert_eq!((p1, p2), (p0, p0));
    assert!(point.distance(pose.matrix3.x_axis) < 1e-12);
    assert!(grasp.distance(pose.matrix3.y_axis) < 1e-12);
    assert!(normal.distance(pose.matrix3.z_axis) < 1e-12);
}

#[test]
fn a_wrong_length_q_is_an_error_not_a_panic() {
    let arm = ArmDescription::icub_left_v2().unwrap();
    assert!(matches!(
        plots_arm::arm_polyline(&arm, &[0.0; 3]),
        Err(ExperimentError::Kinematics(_))
    ));
    assert!(plots_arm::hand_axes(&arm, &[0.0; 10]).is_err());
    assert!(plots_arm::arm_polyline(&arm, &[f64::NAN; 7]).is_err());
    let scene = Scene {
        title: "bad".into(),
        poses: vec![ArmPose {
            arm: 0,
            q: vec![0.0; 3],
            label: "short".into(),
            color: (0, 0, 0),
        }],
        sticks: vec![],
        axis_length_m: 0.05,
    };
    let dir = scratch_dir("plots_arm_bad");
    let path = dir.join("bad.svg");
    let msg = plots_arm::draw_scenes(&arm, &[scene], &path)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("scenes[0].poses[0].q") && msg.contains("short"),
        "{msg}"
    );
    assert!(!path.exists());
    assert!(plots_arm::draw_scenes(&arm, &[], &path).is_err());
    // A pose of an arm the drawing does not have.
    let right = ArmDescription::preset("icub-right").unwrap();
    let scene = Scene {
        title: "two arms".into(),
        poses: vec![ArmPose {
            arm: 2,
            q: right.rest_posture().to_vec(),
            label: "third arm".into(),
            color: (0, 0, 0),
        }],
        sticks: vec![],
        axis_length_m: 0.05,
    };
    let msg = plots_arm::draw_scenes_of(&[&arm, &right], &[scene], &path)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("scenes[0].poses[0].arm"), "{msg}");
    assert!(!path.exists());
}

/// The nominal stick (1 m along the root's y axis in front of the left shoulder).
fn nominal_stick() -> [DVec3; 2] {
    let tool = Placement::paper().tool_to_root();
    [
        tool.transform_point3(DVec3::new(-0.5, 0.0, 0.0)),
        tool.transform_point3(DVec3::new(0.5, 0.0, 0.0)),
    ]
}

#[test]
fn scenes_with_poses_and_a_stick_are_written_as_one_svg() {
    let arm = ArmDescription::icub_left_v2().unwrap();
    let scenes = [
        Scene {
            title: "iCub left arm, upper and lower family postures".into(),
            poses: vec![
                ArmPose {
                    arm: 0,
                    q: arm.family_posture(0).to_vec(),
                    label: "upper posture".into(),
                    color: (214, 39, 40),
                },
                ArmPose {
                    arm: 0,
                    q: arm.family_posture(1).to_vec(),
                    label: "lower posture".into(),
                    color: (31, 119, 180),
                },
            ],
            sticks: vec![nominal_stick()],
            axis_length_m: 0.05,
        },
        Scene {
            title: "rest posture".into(),
            poses: vec![ArmPose {
                arm: 0,
                q: arm.rest_posture().to_vec(),
                label: "rest posture".into(),
                color: (60, 60, 60),
            }],
            sticks: vec![],
            axis_length_m: 0.04,
        },
    ];
    let dir = scratch_dir("plots_arm_svg");
    let path = dir.join("figures/arm.svg");
    plots_arm::draw_scenes(&arm, &scenes, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"));
    for needle in [
        "upper posture",
        "lower posture",
        "rest posture",
        "stick",
        "view along +x",
        "view along +y",
        "grasp axis",
        "iCub left arm, upper and lower family postures",
    ] {
        assert!(svg.contains(needle), "the SVG lacks {needle}");
    }
    // The 10-joint arm with the torso leaning forward and turned.
    let torso = ArmDescription::icub_left_v2_torso().unwrap();
    let mut q = torso.rest_posture().to_vec();
    q[0] = 0.3;
    q[2] = -0.4;
    let scene = Scene {
        title: "iCub left arm with the torso released".into(),
        poses: vec![
            ArmPose {
                arm: 0,
                q: torso.rest_posture().to_vec(),
                label: "torso at 0".into(),
                color: (60, 60, 60),
            },
            ArmPose {
                arm: 0,
                q,
                label: "torso pitch 0.3, yaw -0.4 rad".into(),
                color: (148, 103, 189),
            },
        ],
        sticks: vec![nominal_stick()],
        axis_length_m: 0.05,
    };
    let path = dir.join("arm_torso.svg");
    plots_arm::draw_scenes(&torso, &[scene], &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("torso pitch 0.3"));
}
