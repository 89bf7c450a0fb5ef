//! A second robot: the Franka Emika Panda arm (Gepetto/example-robot-data `panda.urdf`, generated
//! by xacro from frankaemika/franka_ros, vendored unmodified under `fixtures/robots/franka_panda/`)
//! against Franka's published modified (Craig) DH parameters.

use glam::{DAffine3, DVec3};
use icub_kinematics::{Chain, JointLimits};

use crate::{max_abs_diff, random_q, rng, rotation_angle, workspace_root};

/// The vendored model, relative to the workspace root.
const MODEL: &str = "fixtures/robots/franka_panda/panda.urdf";

const BASE: &str = "panda_link0";
const FLANGE: &str = "panda_link8";
const HAND: &str = "panda_hand";
const TCP: &str = "panda_hand_tcp";

const JOINTS: [&str; 7] = [
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// Franka's datasheet joint limits (rad), "Robot and interface specifications" (Panda):
/// (q_min, q_max). The URDF carries the same decimals, so they compare exactly.
const DATASHEET_LIMITS: [(f64, f64); 7] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];

/// Franka's modified (Craig) DH rows, joints 1..7 then the flange: (a_{i-1} m, d_i m,
/// alpha_{i-1} rad); theta_i = q_i (0 for the flange).
const DH: [(f64, f64, f64); 8] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.316, std::f64::consts::FRAC_PI_2),
    (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
    (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.088, 0.0, std::f64::consts::FRAC_PI_2),
    (0.0, 0.107, 0.0),
];

fn model_path() -> std::path::PathBuf {
    workspace_root().join(MODEL)
}

fn panda(tip: &str) -> Chain {
    Chain::from_urdf_file(model_path(), BASE, tip).unwrap()
}

/// The flange pose by modified DH: the product of Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i)
/// Tz(d_i) over the 7 joints and the flange row.
fn dh_flange(q: &[f64]) -> DAffine3 {
    assert_eq!(q.len(), 7);
    let theta = q.iter().copied().chain(std::iter::once(0.0));
    DH.iter()
        .zip(theta)
        .fold(DAffine3::IDENTITY, |t, (&(a, d, alpha), th)| {
            t * DAffine3::from_rotation_x(alpha)
                * DAffine3::from_translation(DVec3::new(a, 0.0, 0.0))
                * DAffine3::from_rotation_z(th)
                * DAffine3::from_translation(DVec3::new(0.0, 0.0, d))
        })
}

/// Largest position and rotation-entry differences of two poses.
fn diffs(a: &DAffine3, b: &DAffine3) -> (f64, f64) {
    let pos = (a.translation - b.translation).abs().max_element();
    let rot = (a.matrix3 - b.matrix3)
        .to_cols_array()
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    (pos, rot)
}

#[test]
fn panda_loads_as_shipped_with_datasheet_joints_and_limits() {
    let limits: Vec<JointLimits> = DATASHEET_LIMITS
        .iter()
        .map(|&(lower, upper)| JointLimits { lower, upper })
        .collect();
    for tip in [FLANGE, HAND, TCP] {
        let chain = panda(tip);
        assert_eq!(chain.base_link(), BASE);
        assert_eq!(chain.tip_link(), tip);
        assert_eq!(chain.dof(), 7, "{tip}");
        assert_eq!(chain.joint_names(), JOINTS, "{tip}");
        assert_eq!(chain.limits(), &limits[..], "{tip}");
    }
    // Joint 4 never reaches 0: the elbow cannot stretch out straight.
    assert_eq!(panda(FLANGE).limits()[3].upper, -0.0698);
    // The string loader reads the same file to the same chain.
    let xml = std::fs::read_to_string(model_path()).unwrap();
    let from_str = Chain::from_urdf_str(&xml, BASE, FLANGE).unwrap();
    let q = [0.1, -0.2, 0.3, -1.5, 0.4, 1.6, -0.7];
    assert_eq!(
        from_str.forward(&q).unwrap(),
        panda(FLANGE).forward(&q).unwrap()
    );
}

#[test]
fn panda_flange_matches_franka_modified_dh() {
    // The URDF's link8 frame is the DH flange frame itself (joint origins rpy = +-pi/2 about x,
    // the same f64 as FRAC_PI_2, and panda_joint8 = Tz(0.107)): no fixed transform between them.
    let chain = panda(FLANGE);
    let mut r = rng(41);
    let (mut worst_pos, mut worst_rot, mut worst_angle) = (0.0_f64, 0.0_f64, 0.0_f64);
    for _ in 0..200 {
        let q = random_q(&mut r, chain.limits(), None);
        let ours = chain.forward(&q).unwrap();
        let dh = dh_flange(&q);
        let (pos, rot) = diffs(&ours, &dh);
        worst_pos = worst_pos.max(pos);
        worst_rot = worst_rot.max(rot);
        worst_angle = worst_angle.max(rotation_angle(&ours.matrix3, &dh.matrix3));
        assert!(pos < 1e-12 && rot < 1e-12, "q {q:?}: {ours:?} vs {dh:?}");
    }
    eprintln!(
        "panda flange vs DH over 200 q: position {worst_pos:e} m, rotation entry {worst_rot:e}, \
         angle {worst_angle:e} rad"
    );
    // At zero the flange is 0.088 m forward and 0.333 + 0.316 + 0.384 - 0.107 = 0.926 m up,
    // its z axis pointing down.
    let home = chain.forward(&[0.0; 7]).unwrap();
    assert!((home.translation - DVec3::new(0.088, 0.0, 0.926)).length() < 1e-12);
    assert!((home.matrix3.z_axis - DVec3::NEG_Z).length() < 1e-12);
}

#[test]
fn panda_hand_and_tcp_follow_the_urdf_fixed_joints() {
    // panda_hand_joint: rpy (0, 0, -pi/4), no offset; panda_hand_tcp_joint: Tz(0.1034) in the
    // hand frame.
    let hand_in_flange = DAffine3::from_rotation_z(-std::f64::consts::FRAC_PI_4);
    let tcp_in_flange = hand_in_flange * DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.1034));
    let (flange, hand, tcp) = (panda(FLANGE), panda(HAND), panda(TCP));
    let mut r = rng(42);
    let mut worst = 0.0_f64;
    for _ in 0..200 {
        let q = random_q(&mut r, flange.limits(), None);
        let f = flange.forward(&q).unwrap();
        let dh = dh_flange(&q);
        for (chain, fixed) in [(&hand, hand_in_flange), (&tcp, tcp_in_flange)] {
            let t = chain.forward(&q).unwrap();
            let rel = max_abs_diff(&(f.inverse() * t), &fixed);
            let abs = max_abs_diff(&t, &(dh * fixed));
            worst = worst.max(rel).max(abs);
            assert!(
                rel < 1e-12 && abs < 1e-12,
                "{}: {rel:e}, {abs:e}",
                chain.tip_link()
            );
        }
    }
    eprintln!("panda hand / tcp vs flange * fixed joint over 200 q: {worst:e}");
}

#[test]
fn panda_jacobian_matches_finite_differences() {
    for tip in [FLANGE, TCP] {
        let chain = panda(tip);
        let mut r = rng(43);
        for _ in 0..50 {
            let q = random_q(&mut r, chain.limits(), None);
            crate::assert_jacobian_matches_finite_differences(&chain, &q, tip);
        }
    }
}
