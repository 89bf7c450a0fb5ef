//! The official CAD-derived iCub URDF (robotology/icub-models `iCubGenova02`, v2.5.5, vendored
//! unmodified under `fixtures/robots/icub-models/`) against iKin's DH model of the v2 arms.

use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::{Chain, JointLimits, icub};

use crate::{max_abs_diff, random_q, rng, rotation_angle, workspace_root};

/// The vendored model, relative to the workspace root.
const MODEL: &str = "fixtures/robots/icub-models/iCubGenova02/model.urdf";

/// One DH row: (joint, a m, d m, alpha deg, offset deg, min deg, max deg).
type Row = (&'static str, f64, f64, f64, f64, f64, f64);

/// iKin's `iCubArm("left_v2")` (iKinFwd.cpp), torso first.
const LEFT_V2: [Row; 10] = [
    ("torso_pitch", 0.032, 0.0, 90.0, 0.0, -22.0, 84.0),
    ("torso_roll", 0.0, -0.0055, 90.0, -90.0, -39.0, 39.0),
    ("torso_yaw", 0.0233647, -0.1433, -90.0, 105.0, -59.0, 59.0),
    ("l_shoulder_pitch", 0.0, 0.10774, -90.0, 90.0, -95.5, 5.0),
    ("l_shoulder_roll", 0.0, 0.0, 90.0, -90.0, 0.0, 160.8),
    ("l_shoulder_yaw", 0.015, 0.15228, -90.0, 75.0, -37.0, 100.0),
    ("l_elbow", -0.015, 0.0, 90.0, 0.0, 5.5, 106.0),
    ("l_wrist_prosup", 0.0, 0.1413, 90.0, -90.0, -50.0, 50.0),
    ("l_wrist_pitch", 0.0, 0.0, 90.0, 90.0, -65.0, 10.0),
    ("l_wrist_yaw", 0.0625, -0.02598, 0.0, 0.0, -25.0, 25.0),
];

/// iKin's `iCubArm("right_v2")` (iKinFwd.cpp), torso first.
const RIGHT_V2: [Row; 10] = [
    ("torso_pitch", 0.032, 0.0, 90.0, 0.0, -22.0, 84.0),
    ("torso_roll", 0.0, -0.0055, 90.0, -90.0, -39.0, 39.0),
    ("torso_yaw", -0.0233647, -0.1433, 90.0, -105.0, -59.0, 59.0),
    ("r_shoulder_pitch", 0.0, -0.10774, 90.0, -90.0, -95.5, 5.0),
    ("r_shoulder_roll", 0.0, 0.0, -90.0, -90.0, 0.0, 160.8),
    (
        "r_shoulder_yaw",
        -0.015,
        -0.15228,
        -90.0,
        -105.0,
        -37.0,
        100.0,
    ),
    ("r_elbow", 0.015, 0.0, 90.0, 0.0, 5.5, 106.0),
    ("r_wrist_prosup", 0.0, -0.1413, 90.0, -90.0, -50.0, 50.0),
    ("r_wrist_pitch", 0.0, 0.0, 90.0, 90.0, -65.0, 10.0),
    ("r_wrist_yaw", 0.0625, 0.02598, 0.0, 180.0, -25.0, 25.0),
];

/// The official model's limits (deg) on both sides, in chain order: the robot's configured
/// limits, not iKin's.
const OFFICIAL_LIMITS_DEG: [(f64, f64); 10] = [
    (-20.0, 70.0),
    (-30.0, 30.0),
    (-50.0, 50.0),
    (-95.5, 10.0),
    (0.0, 160.8),
    (-37.0, 80.0),
    (15.0, 106.0),
    (-60.0, 60.0),
    (-80.0, 25.0),
    (-20.0, 25.0),
];

/// A point on a joint axis and the axis (unit, in the direction of positive rotation), root frame.
type AxisLine = (DVec3, DVec3);

fn model_path() -> std::path::PathBuf {
    workspace_root().join(MODEL)
}

fn official(tip: &str) -> Chain {
    Chain::from_urdf_file(model_path(), "root_link", tip).unwrap()
}

fn names(table: &[Row; 10]) -> Vec<&'static str> {
    table.iter().map(|r| r.0).collect()
}

/// iKin's frames H0, H0 H_1, ..., H0 H_1 ... H_10 with H_i = Rz(q_i + offset_i) Tz(d_i)
/// Tx(a_i) Rx(alpha_i) and H0 rows [[0,-1,0],[0,0,-1],[1,0,0]]. Joint i turns about the z axis
/// of frame i; the last frame is the hand.
fn dh_frames(table: &[Row; 10], q: &[f64]) -> Vec<DAffine3> {
    let h0 = DAffine3::from_mat3(DMat3::from_cols(
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
    ));
    let mut frames = vec![h0];
    for (&(_, a, d, alpha, offset, _, _), &qi) in table.iter().zip(q) {
        let h = DAffine3::from_rotation_z(qi + offset.to_radians())
            * DAffine3::from_translation(DVec3::new(a, 0.0, d))
            * DAffine3::from_rotation_x(alpha.to_radians());
        frames.push(*frames.last().unwrap() * h);
    }
    frames
}

/// The DH hand pose and joint axes.
fn dh_hand_and_axes(table: &[Row; 10], q: &[f64]) -> (DAffine3, Vec<AxisLine>) {
    let frames = dh_frames(table, q);
    let axes = frames[..10]
        .iter()
        .map(|f| (f.translation, f.matrix3.z_axis))
        .collect();
    (frames[10], axes)
}

/// A chain's tip pose and joint axes from its Jacobian: a revolute column is
/// (w x (p_tip - c), w) for any point c on the axis, so p_tip + w x v lies on the axis.
fn chain_hand_and_axes(chain: &Chain, q: &[f64]) -> (DAffine3, Vec<AxisLine>) {
    let mut jac = vec![[0.0; 6]; chain.dof()];
    let tip = chain.jacobian(q, &mut jac).unwrap();
    let axes = jac
        .iter()
        .map(|c| {
            let v = DVec3::new(c[0], c[1], c[2]);
            let w = DVec3::new(c[3], c[4], c[5]);
            (tip.translation + w.cross(v), w)
        })
        .collect();
    (tip, axes)
}

fn dh_limits(table: &[Row; 10]) -> Vec<JointLimits> {
    table
        .iter()
        .map(|&(_, _, _, _, _, lo, hi)| JointLimits {
            lower: lo.to_radians(),
            upper: hi.to_radians(),
        })
        .collect()
}

/// For each of `names`, its index in `chain`.
fn index_by_name(chain: &Chain, names: &[&str]) -> Vec<usize> {
    names
        .iter()
        .map(|n| chain.joint_names().iter().position(|m| m == n).unwrap())
        .collect()
}

/// The reference joint vector `q` (reference order) as the official chain's, matched by name,
/// official angle = reference angle.
fn to_official(chain: &Chain, names: &[&str], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; chain.dof()];
    for (&i, &qi) in index_by_name(chain, names).iter().zip(q) {
        out[i] = qi;
    }
    out
}

/// Intersection of the reference limits and the official chain's, in reference order.
fn common_limits(chain: &Chain, names: &[&str], reference: &[JointLimits]) -> Vec<JointLimits> {
    index_by_name(chain, names)
        .iter()
        .zip(reference)
        .map(|(&i, r)| {
            let o = chain.limits()[i];
            JointLimits {
                lower: r.lower.max(o.lower),
                upper: r.upper.min(o.upper),
            }
        })
        .collect()
}

/// Official against reference over random configurations inside both models' limits.
#[derive(Debug)]
struct Agreement {
    /// Hand position difference (m).
    worst_position: f64,
    median_position: f64,
    /// Hand rotation difference (rad).
    worst_rotation: f64,
    median_rotation: f64,
    /// Largest angle between corresponding joint axes, signs included (rad).
    worst_axis_angle: f64,
    /// Per joint, the largest distance of the official axis line from the reference one (m).
    worst_axis_offset: Vec<f64>,
}

fn agreement(
    chain: &Chain,
    names: &[&str],
    reference_limits: &[JointLimits],
    reference: impl Fn(&[f64]) -> (DAffine3, Vec<AxisLine>),
    seed: u64,
) -> Agreement {
    let n = 200;
    let limits = common_limits(chain, names, reference_limits);
    let order = index_by_name(chain, names);
    let mut r = rng(seed);
    let mut positions = Vec::with_capacity(n);
    let mut rotations = Vec::with_capacity(n);
    let mut worst_axis_angle = 0.0_f64;
    let mut worst_axis_offset = vec![0.0_f64; names.len()];
    for _ in 0..n {
        let q = random_q(&mut r, &limits, None);
        let (hand, axes) = reference(&q);
        let (ours, our_axes) = chain_hand_and_axes(chain, &to_official(chain, names, &q));
        positions.push((ours.translation - hand.translation).length());
        rotations.push(rotation_angle(&ours.matrix3, &hand.matrix3));
        for (j, &(point, axis)) in axes.iter().enumerate() {
            let (our_point, our_axis) = our_axes[order[j]];
            worst_axis_angle = worst_axis_angle.max(our_axis.angle_between(axis));
            let v = our_point - point;
            worst_axis_offset[j] = worst_axis_offset[j].max((v - axis * v.dot(axis)).length());
        }
    }
    positions.sort_by(f64::total_cmp);
    rotations.sort_by(f64::total_cmp);
    let a = Agreement {
        worst_position: positions[n - 1],
        median_position: positions[n / 2],
        worst_rotation: rotations[n - 1],
        median_rotation: rotations[n / 2],
        worst_axis_angle,
        worst_axis_offset,
    };
    eprintln!(
        "{}: hand position worst {:.2} mm, median {:.2} mm; rotation worst {:.1e} deg, median \
         {:.1e} deg; axis angle worst {:.1e} deg; axis offsets (mm) {:.2?}",
        chain.tip_link(),
        a.worst_position * 1e3,
        a.median_position * 1e3,
        a.worst_rotation.to_degrees(),
        a.median_rotation.to_degrees(),
        a.worst_axis_angle.to_degrees(),
        a.worst_axis_offset
            .iter()
            .map(|d| d * 1e3)
            .collect::<Vec<_>>()
    );
    a
}

/// The bounds both arms meet (measured: worst 9.7 mm left, 9.9 mm right; median 6.9 and
/// 7.1 mm; rotation and axes within 1e-5 deg, about the URDF's printed precision).
fn assert_within_a_centimetre_with_equal_orientation(a: &Agreement) {
    assert!(a.worst_position < 0.011, "{a:?}");
    assert!(a.median_position < 0.008, "{a:?}");
    // The models really differ: this is not the DH model again.
    assert!(a.worst_position > 0.005, "{a:?}");
    assert!(a.worst_rotation.to_degrees() < 1e-4, "{a:?}");
    assert!(a.worst_axis_angle.to_degrees() < 1e-4, "{a:?}");
}

#[test]
fn vendored_model_is_the_upstream_file_with_its_license() {
    let text = std::fs::read_to_string(model_path()).unwrap();
    assert_eq!(text.len(), 149_616);
    assert!(text.starts_with("<robot name=\"iCub\">"));
    let dir = model_path().parent().unwrap().to_path_buf();
    let license = std::fs::read_to_string(dir.join("LICENSE")).unwrap();
    assert!(license.starts_with("Attribution-ShareAlike 4.0 International"));
    let source = std::fs::read_to_string(dir.join("SOURCE.md")).unwrap();
    for needle in [
        "robotology/icub-models",
        "iCub/robots/iCubGenova02/model.urdf",
        "dca8c618c264be70ce285bad38040411725e3551",
        "CC BY-SA 4.0",
    ] {
        assert!(source.contains(needle), "SOURCE.md lacks {needle}");
    }
}

#[test]
fn official_hand_chains_have_torso_pitch_roll_yaw_then_the_seven_arm_joints() {
    for side in ["l", "r"] {
        let tip = format!("{side}_hand_dh_frame");
        let chain = official(&tip);
        assert_eq!(chain.base_link(), "root_link");
        assert_eq!(chain.tip_link(), tip);
        let arm = [
            "shoulder_pitch",
            "shoulder_roll",
            "shoulder_yaw",
            "elbow",
            "wrist_prosup",
            "wrist_pitch",
            "wrist_yaw",
        ]
        .map(|j| format!("{side}_{j}"));
        let expected: Vec<&str> = ["torso_pitch", "torso_roll", "torso_yaw"]
            .into_iter()
            .chain(arm.iter().map(String::as_str))
            .collect();
        assert_eq!(chain.joint_names(), expected);
    }
    assert_eq!(
        official(icub::TIP_LINK).joint_names(),
        icub::LEFT_ARM_TORSO_JOINTS
    );
}

#[test]
fn official_limits_are_the_robots_and_overlap_ikins() {
    for (tip, table) in [
        ("l_hand_dh_frame", &LEFT_V2),
        ("r_hand_dh_frame", &RIGHT_V2),
    ] {
        let chain = official(tip);
        for (limit, (lo, hi)) in chain.limits().iter().zip(OFFICIAL_LIMITS_DEG) {
            assert!((limit.lower.to_degrees() - lo).abs() < 1e-9, "{limit:?}");
            assert!((limit.upper.to_degrees() - hi).abs() < 1e-9, "{limit:?}");
        }
        // Every joint keeps at least 40 deg of common range to sample from.
        for (common, row) in common_limits(&chain, &names(table), &dh_limits(table))
            .iter()
            .zip(table)
        {
            assert!(
                common.upper - common.lower > 40_f64.to_radians(),
                "{}",
                row.0
            );
        }
    }
}

#[test]
fn left_dh_table_here_equals_the_preset() {
    let preset = icub::left_arm_v2_torso().unwrap();
    let mut r = rng(41);
    for _ in 0..200 {
        let q = random_q(&mut r, preset.limits(), None);
        let ours = preset.forward(&q).unwrap();
        let (dh, _) = dh_hand_and_axes(&LEFT_V2, &q);
        assert!(max_abs_diff(&ours, &dh) < 1e-12);
    }
}

#[test]
fn official_left_hand_is_within_a_centimetre_of_the_dh_preset_with_equal_orientation() {
    let chain = official(icub::TIP_LINK);
    let preset = icub::left_arm_v2_torso().unwrap();
    let a = agreement(
        &chain,
        &icub::LEFT_ARM_TORSO_JOINTS,
        preset.limits(),
        |q| chain_hand_and_axes(&preset, q),
        43,
    );
    assert_within_a_centimetre_with_equal_orientation(&a);
}

#[test]
fn official_right_hand_is_within_a_centimetre_of_ikin_right_v2_with_equal_orientation() {
    let chain = official("r_hand_dh_frame");
    let a = agreement(
        &chain,
        &names(&RIGHT_V2),
        &dh_limits(&RIGHT_V2),
        |q| dh_hand_and_axes(&RIGHT_V2, q),
        47,
    );
    assert_within_a_centimetre_with_equal_orientation(&a);
}

#[test]
fn official_axes_lie_on_ikins_through_the_shoulder_and_move_off_from_the_elbow() {
    // Measured: torso axes within 0.003 mm of iKin's, shoulder axes 0.5-0.9 mm, elbow and wrist
    // axes 7.1-8.2 mm: the hand difference enters at the elbow.
    for (tip, table, seed) in [
        ("l_hand_dh_frame", &LEFT_V2, 59),
        ("r_hand_dh_frame", &RIGHT_V2, 61),
    ] {
        let chain = official(tip);
        let a = agreement(
            &chain,
            &names(table),
            &dh_limits(table),
            |q| dh_hand_and_axes(table, q),
            seed,
        );
        let offset = &a.worst_axis_offset;
        assert!(offset[..3].iter().all(|d| *d < 1e-5), "{offset:?}");
        assert!(offset[3..6].iter().all(|d| *d < 0.0011), "{offset:?}");
        assert!(offset[6..].iter().all(|d| *d > 0.003), "{offset:?}");
        assert!(offset[6..].iter().all(|d| *d < 0.011), "{offset:?}");
    }
}

#[test]
fn official_joint_zeros_and_signs_equal_ikins() {
    // Signs: the axis angles above include the direction of positive rotation. Zeros: for each
    // joint, the shift (0.01 deg grid, +-5 deg) of the official angle that best matches the hand
    // rotation over 40 random configurations is 0.
    let grid: Vec<f64> = (-500..=500)
        .map(|k| f64::from(k) * 0.01_f64.to_radians())
        .collect();
    for (tip, table) in [
        ("l_hand_dh_frame", &LEFT_V2),
        ("r_hand_dh_frame", &RIGHT_V2),
    ] {
        let chain = official(tip);
        let names = names(table);
        let order = index_by_name(&chain, &names);
        let limits = common_limits(&chain, &names, &dh_limits(table));
        let mut r = rng(53);
        let samples: Vec<(Vec<f64>, DMat3)> = (0..40)
            .map(|_| {
                let q = random_q(&mut r, &limits, None);
                let hand = dh_hand_and_axes(table, &q).0.matrix3;
                (q, hand)
            })
            .collect();
        for (j, name) in names.iter().enumerate() {
            let cost = |shift: f64| -> f64 {
                samples
                    .iter()
                    .map(|(q, hand)| {
                        let mut shifted = to_official(&chain, &names, q);
                        shifted[order[j]] += shift;
                        rotation_angle(&chain.forward(&shifted).unwrap().matrix3, hand)
                    })
                    .sum()
            };
            let (best, _) = grid
                .iter()
                .map(|&shift| (shift, cost(shift)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert_eq!(
                best,
                0.0,
                "{tip} {name}: best shift {} deg",
                best.to_degrees()
            );
        }
    }
}
