//! The iCub preset: iKin's arms, hardware version 2 (`iCubArm("left_v2")` and
//! `iCubArm("right_v2")`), with the torso blocked at zero (7 joints: [`left_arm_v2`],
//! [`right_arm_v2`]) or released (10 joints, torso pitch, roll, yaw first: [`left_arm_v2_torso`],
//! [`right_arm_v2_torso`]), as URDF fixtures plus link names, constraints, hand axes and the two
//! solution families of Sect. 4.2. iCub is a preset, not a code path: everything here is data fed
//! to the generic [`Chain`] and [`crate::solve`].
//!
//! Frames (see `docs/frames.md`): the root frame has x backward, y to the robot's right, z up;
//! the hand frame is iKin's end-effector frame (`l_hand_dh_frame`, `r_hand_dh_frame`), with
//! [`POINT_AXIS`] = hand x, [`GRASP_AXIS`] = hand y and [`PALM_NORMAL`] = hand z on both hands.
//! The right arm is the left arm mirrored in the root x-z plane: the fingers are +x and the
//! thumb +y on both hands, and the palm faces +z on the left hand, -z on the right
//! ([`Side::palm_normal`]).

use std::fmt::Write as _;

use glam::{DMat3, DVec3};

use crate::{Chain, KinematicsError, LinearConstraints, SolverConfig};

/// The base link of the preset.
pub const BASE_LINK: &str = "root_link";
/// The tip link of the left-arm preset: iKin's left hand frame.
pub const TIP_LINK: &str = "l_hand_dh_frame";
/// The tip link of the right-arm preset: iKin's right hand frame.
pub const RIGHT_TIP_LINK: &str = "r_hand_dh_frame";
/// Path of the fixture relative to the workspace root (written by `cargo xtask gen-urdf`).
pub const LEFT_ARM_V2_FIXTURE_PATH: &str = "fixtures/icub/icub_left_arm_v2.urdf";
/// The fixture's text, embedded at compile time; equal to [`left_arm_v2_urdf`] (tested).
pub const LEFT_ARM_V2_URDF: &str = include_str!("../../../fixtures/icub/icub_left_arm_v2.urdf");
/// The 7 movable joints in chain order (names as in the official iCub URDFs).
pub const LEFT_ARM_JOINTS: [&str; 7] = [
    "l_shoulder_pitch",
    "l_shoulder_roll",
    "l_shoulder_yaw",
    "l_elbow",
    "l_wrist_prosup",
    "l_wrist_pitch",
    "l_wrist_yaw",
];
/// Path of the torso-released fixture relative to the workspace root (written by
/// `cargo xtask gen-urdf`).
pub const LEFT_ARM_V2_TORSO_FIXTURE_PATH: &str = "fixtures/icub/icub_left_arm_v2_torso.urdf";
/// The torso-released fixture's text, embedded at compile time; equal to
/// [`left_arm_v2_torso_urdf`] (tested).
pub const LEFT_ARM_V2_TORSO_URDF: &str =
    include_str!("../../../fixtures/icub/icub_left_arm_v2_torso.urdf");
/// The 10 movable joints of the torso-released chain in chain order: `torso_pitch`,
/// `torso_roll`, `torso_yaw`, then [`LEFT_ARM_JOINTS`] (the joint names of [`LEFT_ARM_V2_DH`]).
pub const LEFT_ARM_TORSO_JOINTS: [&str; 10] = {
    let mut names = [""; 10];
    let mut i = 0;
    while i < names.len() {
        names[i] = LEFT_ARM_V2_DH[i].joint;
        i += 1;
    }
    names
};
/// Number of torso joints at the head of [`LEFT_ARM_V2_DH`] (pitch, roll, yaw).
pub const TORSO_DOF: usize = 3;

/// Path of the right-arm fixture (torso blocked) relative to the workspace root (written by
/// `cargo xtask gen-urdf`).
pub const RIGHT_ARM_V2_FIXTURE_PATH: &str = "fixtures/icub/icub_right_arm_v2.urdf";
/// The right-arm fixture's text, embedded at compile time; equal to
/// [`arm_v2_urdf`]`(Side::Right, Torso::Blocked)` (tested).
pub const RIGHT_ARM_V2_URDF: &str = include_str!("../../../fixtures/icub/icub_right_arm_v2.urdf");
/// Path of the torso-released right-arm fixture relative to the workspace root.
pub const RIGHT_ARM_V2_TORSO_FIXTURE_PATH: &str = "fixtures/icub/icub_right_arm_v2_torso.urdf";
/// The torso-released right-arm fixture's text, embedded at compile time.
pub const RIGHT_ARM_V2_TORSO_URDF: &str =
    include_str!("../../../fixtures/icub/icub_right_arm_v2_torso.urdf");
/// The 7 movable joints of the right arm in chain order (names as in the official iCub URDFs).
pub const RIGHT_ARM_JOINTS: [&str; 7] = [
    "r_shoulder_pitch",
    "r_shoulder_roll",
    "r_shoulder_yaw",
    "r_elbow",
    "r_wrist_prosup",
    "r_wrist_pitch",
    "r_wrist_yaw",
];
/// The 10 movable joints of the torso-released right chain: the torso, then
/// [`RIGHT_ARM_JOINTS`].
pub const RIGHT_ARM_TORSO_JOINTS: [&str; 10] = {
    let mut names = [""; 10];
    let mut i = 0;
    while i < names.len() {
        names[i] = RIGHT_ARM_V2_DH[i].joint;
        i += 1;
    }
    names
};

/// Which of the iCub's two arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The left arm, `iCubArm("left_v2")`, the paper's arm.
    Left,
    /// The right arm, `iCubArm("right_v2")`.
    Right,
}

impl Side {
    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The DH table of this arm (torso rows first).
    #[must_use]
    pub fn dh(self) -> &'static [DhRow; 10] {
        match self {
            Self::Left => &LEFT_ARM_V2_DH,
            Self::Right => &RIGHT_ARM_V2_DH,
        }
    }

    /// The hand frame's link: `l_hand_dh_frame` or `r_hand_dh_frame`.
    #[must_use]
    pub fn tip_link(self) -> &'static str {
        match self {
            Self::Left => TIP_LINK,
            Self::Right => RIGHT_TIP_LINK,
        }
    }

    /// The movable joints of the chain with the torso blocked or released.
    #[must_use]
    pub fn joints(self, torso: Torso) -> &'static [&'static str] {
        match (self, torso) {
            (Self::Left, Torso::Blocked) => &LEFT_ARM_JOINTS,
            (Self::Left, Torso::Free) => &LEFT_ARM_TORSO_JOINTS,
            (Self::Right, Torso::Blocked) => &RIGHT_ARM_JOINTS,
            (Self::Right, Torso::Free) => &RIGHT_ARM_TORSO_JOINTS,
        }
    }

    /// The fixture's path relative to the workspace root.
    #[must_use]
    pub fn fixture_path(self, torso: Torso) -> &'static str {
        match (self, torso) {
            (Self::Left, Torso::Blocked) => LEFT_ARM_V2_FIXTURE_PATH,
            (Self::Left, Torso::Free) => LEFT_ARM_V2_TORSO_FIXTURE_PATH,
            (Self::Right, Torso::Blocked) => RIGHT_ARM_V2_FIXTURE_PATH,
            (Self::Right, Torso::Free) => RIGHT_ARM_V2_TORSO_FIXTURE_PATH,
        }
    }

    /// The embedded fixture text.
    #[must_use]
    pub fn embedded_urdf(self, torso: Torso) -> &'static str {
        match (self, torso) {
            (Self::Left, Torso::Blocked) => LEFT_ARM_V2_URDF,
            (Self::Left, Torso::Free) => LEFT_ARM_V2_TORSO_URDF,
            (Self::Right, Torso::Blocked) => RIGHT_ARM_V2_URDF,
            (Self::Right, Torso::Free) => RIGHT_ARM_V2_TORSO_URDF,
        }
    }

    /// The direction out of the palm in the hand frame: +[`PALM_NORMAL`] on the left hand,
    /// -[`PALM_NORMAL`] on the right. The right arm is the left arm mirrored in the root x-z
    /// plane (y -> -y): with the same arm angles and the torso roll and yaw negated, the right
    /// hand's x and y axes are the mirrored left ones and its z axis the negated mirrored one
    /// (tested). So the fingers are +x and the thumb +y ([`GRASP_AXIS`]) on both hands, and the
    /// palm faces opposite ways along hand z.
    #[must_use]
    pub fn palm_normal(self) -> DVec3 {
        match self {
            Self::Left => PALM_NORMAL,
            Self::Right => -PALM_NORMAL,
        }
    }

    /// `"left"` or `"right"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Left => "left",
            Self::Right => "right",
        }
    }
}

/// Point axis (finger direction) in the hand frame: hand x, along the last DH link a_9 from the
/// wrist to the palm.
pub const POINT_AXIS: DVec3 = DVec3::X;
/// Grasp axis d (across the palm, the axis a stick lies along in a power grasp; its sign is
/// the thumb's direction) in the hand frame: hand y, on both hands.
pub const GRASP_AXIS: DVec3 = DVec3::Y;
/// Palm normal in the hand frame: hand z, the wrist-yaw axis (out of the left palm; the right
/// palm faces -z, [`Side::palm_normal`]).
pub const PALM_NORMAL: DVec3 = DVec3::Z;

/// One row of a standard DH table, `H = Rz(q + offset) Tz(d) Tx(a) Rx(alpha)`, with iKin's
/// joint limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Joint name (official iCub URDF name).
    pub joint: &'static str,
    /// Name of the link this joint moves (its child).
    pub child_link: &'static str,
    /// a (m).
    pub a_m: f64,
    /// d (m).
    pub d_m: f64,
    /// alpha (deg).
    pub alpha_deg: f64,
    /// offset added to q (deg).
    pub offset_deg: f64,
    /// Lower limit of q (deg).
    pub min_deg: f64,
    /// Upper limit of q (deg).
    pub max_deg: f64,
    /// False for the torso joints, which the 7-joint preset blocks at q = 0 ([`Torso::Blocked`]);
    /// [`Torso::Free`] makes them movable too.
    pub movable: bool,
}

/// The fixed transform before the first DH row: `H0 = [[0,-1,0],[0,0,-1],[1,0,0]]` (rows), no
/// translation.
pub const LEFT_ARM_V2_H0: [[f64; 3]; 3] = [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]];

/// The torso pitch row, the first of both arms' tables (iKin's `iCubArm`, both types).
const TORSO_PITCH_ROW: DhRow = dh(
    "torso_pitch",
    "torso_1",
    0.032,
    0.0,
    90.0,
    0.0,
    -22.0,
    84.0,
    false,
);
/// The torso roll row, the second of both arms' tables.
const TORSO_ROLL_ROW: DhRow = dh(
    "torso_roll",
    "torso_2",
    0.0,
    -0.0055,
    90.0,
    -90.0,
    -39.0,
    39.0,
    false,
);

/// iKin's `iCubArm("left_v2")` DH table (`robotology/icub-main`, `iKinFwd.cpp`): torso pitch,
/// roll, yaw (blocked by `iCubArm::allocate`, `blockLink(0..2, 0.0)`; released by
/// [`Torso::Free`]), then the 7 arm joints. The single copy of these numbers in the code.
pub const LEFT_ARM_V2_DH: [DhRow; 10] = [
    TORSO_PITCH_ROW,
    TORSO_ROLL_ROW,
    dh(
        "torso_yaw",
        "chest",
        0.0233647,
        -0.1433,
        -90.0,
        105.0,
        -59.0,
        59.0,
        false,
    ),
    dh(
        "l_shoulder_pitch",
        "l_shoulder_1",
        0.0,
        0.10774,
        -90.0,
        90.0,
        -95.5,
        5.0,
        true,
    ),
    dh(
        "l_shoulder_roll",
        "l_shoulder_2",
        0.0,
        0.0,
        90.0,
        -90.0,
        0.0,
        160.8,
        true,
    ),
    dh(
        "l_shoulder_yaw",
        "l_upper_arm",
        0.015,
        0.15228,
        -90.0,
        75.0,
        -37.0,
        100.0,
        true,
    ),
    dh(
        "l_elbow",
        "l_elbow_1",
        -0.015,
        0.0,
        90.0,
        0.0,
        5.5,
        106.0,
        true,
    ),
    dh(
        "l_wrist_prosup",
        "l_forearm",
        0.0,
        0.1413,
        90.0,
        -90.0,
        -50.0,
        50.0,
        true,
    ),
    dh(
        "l_wrist_pitch",
        "l_wrist_1",
        0.0,
        0.0,
        90.0,
        90.0,
        -65.0,
        10.0,
        true,
    ),
    dh(
        "l_wrist_yaw",
        "l_hand",
        0.0625,
        -0.02598,
        0.0,
        0.0,
        -25.0,
        25.0,
        true,
    ),
];

/// iKin's `iCubArm("right_v2")` DH table (`robotology/icub-main`, `iKinFwd.cpp`, the
/// `arm=="right"`, version 2 branch of `iCubArm::allocate`): the same torso pitch and roll as
/// [`LEFT_ARM_V2_DH`], the torso yaw row mirrored, then the 7 right-arm joints. The joint
/// limits equal the left arm's. The single copy of these numbers in the code.
pub const RIGHT_ARM_V2_DH: [DhRow; 10] = [
    TORSO_PITCH_ROW,
    TORSO_ROLL_ROW,
    dh(
        "torso_yaw",
        "chest",
        -0.0233647,
        -0.1433,
        90.0,
        -105.0,
        -59.0,
        59.0,
        false,
    ),
    dh(
        "r_shoulder_pitch",
        "r_shoulder_1",
        0.0,
        -0.10774,
        90.0,
        -90.0,
        -95.5,
        5.0,
        true,
    ),
    dh(
        "r_shoulder_roll",
        "r_shoulder_2",
        0.0,
        0.0,
        -90.0,
        -90.0,
        0.0,
        160.8,
        true,
    ),
    dh(
        "r_shoulder_yaw",
        "r_upper_arm",
        -0.015,
        -0.15228,
        -90.0,
        -105.0,
        -37.0,
        100.0,
        true,
    ),
    dh(
        "r_elbow",
        "r_elbow_1",
        0.015,
        0.0,
        90.0,
        0.0,
        5.5,
        106.0,
        true,
    ),
    dh(
        "r_wrist_prosup",
        "r_forearm",
        0.0,
        -0.1413,
        90.0,
        -90.0,
        -50.0,
        50.0,
        true,
    ),
    dh(
        "r_wrist_pitch",
        "r_wrist_1",
        0.0,
        0.0,
        90.0,
        90.0,
        -65.0,
        10.0,
        true,
    ),
    dh(
        "r_wrist_yaw",
        "r_hand",
        0.0625,
        0.02598,
        0.0,
        180.0,
        -25.0,
        25.0,
        true,
    ),
];

#[allow(clippy::too_many_arguments)]
const fn dh(
    joint: &'static str,
    child_link: &'static str,
    a_m: f64,
    d_m: f64,
    alpha_deg: f64,
    offset_deg: f64,
    min_deg: f64,
    max_deg: f64,
    movable: bool,
) -> DhRow {
    DhRow {
        joint,
        child_link,
        a_m,
        d_m,
        alpha_deg,
        offset_deg,
        min_deg,
        max_deg,
        movable,
    }
}

/// URDF roll, pitch, yaw of a rotation given by rows (`R = Rz(yaw) Ry(pitch) Rx(roll)`); at the
/// gimbal lock (pitch = +-pi/2) the yaw is set to 0.
fn rpy_of(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let cos_pitch = r[0][0].hypot(r[1][0]);
    let pitch = (-r[2][0]).atan2(cos_pitch);
    if cos_pitch > 1e-12 {
        [r[2][1].atan2(r[2][2]), pitch, r[1][0].atan2(r[0][0])]
    } else if pitch < 0.0 {
        [(-r[0][1]).atan2(r[1][1]), pitch, 0.0]
    } else {
        [r[0][1].atan2(r[1][1]), pitch, 0.0]
    }
}

fn number(value: f64) -> String {
    // Snap rounding noise such as cos(90 deg) * a to an exact zero; keep all other digits.
    let value = if value.abs() < 1e-15 { 0.0 } else { value };
    format!("{value}")
}

fn triple(v: [f64; 3]) -> String {
    format!("{} {} {}", number(v[0]), number(v[1]), number(v[2]))
}

/// Whether the three torso joints (rows 0-2 of [`LEFT_ARM_V2_DH`]) move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Torso {
    /// Torso blocked at q = 0, iKin's default for `iCubArm`: the 7-joint chain
    /// ([`left_arm_v2`], [`LEFT_ARM_JOINTS`]).
    Blocked,
    /// Torso pitch, roll and yaw released with iKin's limits: the 10-joint chain
    /// ([`left_arm_v2_torso`], [`LEFT_ARM_TORSO_JOINTS`]).
    Free,
}

impl Torso {
    /// Number of movable joints of the chain: 7 or 10.
    #[must_use]
    pub fn dof(self) -> usize {
        match self {
            Self::Blocked => LEFT_ARM_JOINTS.len(),
            Self::Free => LEFT_ARM_TORSO_JOINTS.len(),
        }
    }
}

/// The URDF text of the left arm v2 with the torso blocked, generated from [`LEFT_ARM_V2_DH`]:
/// the content of `fixtures/icub/icub_left_arm_v2.urdf` byte for byte (`cargo xtask gen-urdf`
/// writes it). [`left_arm_v2_urdf_with`] with [`Torso::Blocked`].
#[must_use]
pub fn left_arm_v2_urdf() -> String {
    left_arm_v2_urdf_with(Torso::Blocked)
}

/// The URDF text of the left arm v2 with the torso released: the content of
/// `fixtures/icub/icub_left_arm_v2_torso.urdf` byte for byte. [`left_arm_v2_urdf_with`] with
/// [`Torso::Free`].
#[must_use]
pub fn left_arm_v2_torso_urdf() -> String {
    left_arm_v2_urdf_with(Torso::Free)
}

/// The URDF text of the left arm v2, generated from [`LEFT_ARM_V2_DH`], with the torso blocked
/// or released: [`arm_v2_urdf`] for [`Side::Left`].
#[must_use]
pub fn left_arm_v2_urdf_with(torso: Torso) -> String {
    arm_v2_urdf(Side::Left, torso)
}

/// The URDF text of one arm v2, generated from its DH table ([`Side::dh`]), with the torso
/// blocked or released: the content of [`Side::fixture_path`] byte for byte
/// (`cargo xtask gen-urdf` writes every fixture).
///
/// Each DH row becomes a joint whose origin is the *previous* row's fixed part
/// `Rz(offset) Tz(d) Tx(a) Rx(alpha)` (URDF xyz = (a cos offset, a sin offset, d),
/// rpy = (alpha, 0, offset)) and whose axis is z, so the URDF joint angle is iKin's q; the first
/// origin is `H0` (rpy = (pi/2, -pi/2, 0), the same for both arms) and the last row's fixed part
/// becomes the fixed joint to the hand frame ([`Side::tip_link`]). With [`Torso::Blocked`] the
/// torso joints are `fixed` (blocked at 0); with [`Torso::Free`] they are `revolute` with
/// iKin's limits like the arm joints. No inertia or geometry.
#[must_use]
pub fn arm_v2_urdf(side: Side, torso: Torso) -> String {
    let side_name = side.name();
    let (robot, torso_note) = match torso {
        Torso::Blocked => (format!("icub_{side_name}_arm_v2"), "torso blocked at 0"),
        Torso::Free => (
            format!("icub_{side_name}_arm_v2_torso"),
            "torso pitch, roll, yaw released",
        ),
    };
    let torso_arg = match torso {
        Torso::Blocked => "Blocked",
        Torso::Free => "Free",
    };
    let side_arg = match side {
        Side::Left => "Left",
        Side::Right => "Right",
    };
    let tip = side.tip_link();
    let mut out = String::new();
    let w = &mut out;
    // Writing to a String cannot fail.
    let _ = writeln!(w, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        w,
        "<!-- iCub {side_name} arm, hardware v2: iKin's iCubArm(\"{side_name}_v2\") DH model, {torso_note}."
    );
    let _ = writeln!(
        w,
        "     Generated by icub_kinematics::icub::arm_v2_urdf(Side::{side_arg}, Torso::{torso_arg}); do not edit, run `cargo xtask gen-urdf`. -->"
    );
    let _ = writeln!(w, "<robot name=\"{robot}\">");
    let _ = writeln!(w, "  <link name=\"{BASE_LINK}\"/>");
    for row in side.dh() {
        let _ = writeln!(w, "  <link name=\"{}\"/>", row.child_link);
    }
    let _ = writeln!(w, "  <link name=\"{tip}\"/>");
    let mut parent = BASE_LINK;
    // Origin of the next joint: H0 first, then each row's fixed part.
    let mut origin_xyz = [0.0, 0.0, 0.0];
    let mut origin_rpy = rpy_of(&LEFT_ARM_V2_H0);
    for row in side.dh() {
        let movable = row.movable || torso == Torso::Free;
        let kind = if movable { "revolute" } else { "fixed" };
        let _ = writeln!(w, "  <joint name=\"{}\" type=\"{kind}\">", row.joint);
        let _ = writeln!(
            w,
            "    <origin xyz=\"{}\" rpy=\"{}\"/>",
            triple(origin_xyz),
            triple(origin_rpy)
        );
        let _ = writeln!(w, "    <parent link=\"{parent}\"/>");
        let _ = writeln!(w, "    <child link=\"{}\"/>", row.child_link);
        if movable {
            let _ = writeln!(w, "    <axis xyz=\"0 0 1\"/>");
            let _ = writeln!(
                w,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>",
                number(row.min_deg.to_radians()),
                number(row.max_deg.to_radians())
            );
        }
        let _ = writeln!(w, "  </joint>");
        let offset = row.offset_deg.to_radians();
        origin_xyz = [row.a_m * offset.cos(), row.a_m * offset.sin(), row.d_m];
        origin_rpy = [row.alpha_deg.to_radians(), 0.0, offset];
        parent = row.child_link;
    }
    let _ = writeln!(w, "  <joint name=\"{tip}_fixed_joint\" type=\"fixed\">");
    let _ = writeln!(
        w,
        "    <origin xyz=\"{}\" rpy=\"{}\"/>",
        triple(origin_xyz),
        triple(origin_rpy)
    );
    let _ = writeln!(w, "    <parent link=\"{parent}\"/>");
    let _ = writeln!(w, "    <child link=\"{tip}\"/>");
    let _ = writeln!(w, "  </joint>");
    let _ = writeln!(w, "</robot>");
    out
}

/// One arm v2 chain from `root_link` to its hand frame, loaded from the embedded fixture:
/// 7 joints with the torso blocked, 10 with it released ([`Side::joints`]).
///
/// # Errors
/// None in practice (the fixtures are tested); the `Result` is the loader's.
pub fn arm_v2(side: Side, torso: Torso) -> Result<Chain, KinematicsError> {
    Chain::from_urdf_str(side.embedded_urdf(torso), BASE_LINK, side.tip_link())
}

/// The right arm v2 chain from `root_link` to `r_hand_dh_frame`, torso blocked: 7 joints,
/// [`RIGHT_ARM_JOINTS`].
///
/// # Errors
/// None in practice (the fixture is tested); the `Result` is the loader's.
pub fn right_arm_v2() -> Result<Chain, KinematicsError> {
    arm_v2(Side::Right, Torso::Blocked)
}

/// The right arm v2 chain with the torso released: 10 joints, [`RIGHT_ARM_TORSO_JOINTS`].
///
/// # Errors
/// None in practice (the fixture is tested); the `Result` is the loader's.
pub fn right_arm_v2_torso() -> Result<Chain, KinematicsError> {
    arm_v2(Side::Right, Torso::Free)
}

/// The left arm v2 chain from `root_link` to `l_hand_dh_frame`, loaded from the embedded
/// fixture: 7 joints, [`LEFT_ARM_JOINTS`].
///
/// # Errors
/// None in practice (the fixture is tested); the `Result` is the loader's.
pub fn left_arm_v2() -> Result<Chain, KinematicsError> {
    Chain::from_urdf_str(LEFT_ARM_V2_URDF, BASE_LINK, TIP_LINK)
}

/// The left arm v2 chain with the torso released (iKin's `iCubArm("left_v2")` with all three
/// torso links unblocked), from `root_link` to `l_hand_dh_frame`, loaded from the embedded
/// fixture: 10 joints, [`LEFT_ARM_TORSO_JOINTS`] (torso pitch, roll, yaw, then the arm). At
/// torso = 0 its FK equals [`left_arm_v2`]'s (tested).
///
/// # Errors
/// None in practice (the fixture is tested); the `Result` is the loader's.
pub fn left_arm_v2_torso() -> Result<Chain, KinematicsError> {
    Chain::from_urdf_str(LEFT_ARM_V2_TORSO_URDF, BASE_LINK, TIP_LINK)
}

/// iKin's extra linear joint constraints of the arm (`iCubShoulderConstr` and the
/// elbow/pronosupination coupling), in radians over the 7 arm joints
/// (sp, sr, sy, el, wps, wp, wy). In degrees:
///
/// - cable lengths: `1.71 (sp - sr) >= -347`, `-366.57 <= 1.71 (sp - sr - sy) <= 112.42`,
///   `-66.6 <= sr + sy <= 213.3`;
/// - upper arm off the torso: `sr >= n + m sy` with the line through (sy, sr) = (-37, 28) and
///   (80, 23): m = -5/117 (-0.0427), n = 28 + 37 m (26.42);
/// - shoulder abduction: `sr <= 100`;
/// - forearm: `2.5 el + wps <= 302.5`, `-2.5 el + wps >= -302.5`.
///
/// Every row is homogeneous-linear in the angles, so the radian form divides each bound by
/// 180/pi.
#[must_use]
pub fn left_arm_v2_constraints() -> LinearConstraints {
    let slope = (23.0 - 28.0) / (80.0 - (-37.0));
    let intercept = 28.0 - slope * -37.0;
    let deg = |b: f64| b.to_radians();
    let row = |c: [f64; 7]| c.to_vec();
    LinearConstraints::new()
        .with_row(row([-1.71, 1.71, 0.0, 0.0, 0.0, 0.0, 0.0]), deg(347.0))
        .with_row(row([-1.71, 1.71, 1.71, 0.0, 0.0, 0.0, 0.0]), deg(366.57))
        .with_row(row([1.71, -1.71, -1.71, 0.0, 0.0, 0.0, 0.0]), deg(112.42))
        .with_row(row([0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0]), deg(66.6))
        .with_row(row([0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]), deg(213.3))
        .with_row(row([0.0, -1.0, slope, 0.0, 0.0, 0.0, 0.0]), deg(-intercept))
        .with_row(row([0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), deg(100.0))
        .with_row(row([0.0, 0.0, 0.0, 2.5, 1.0, 0.0, 0.0]), deg(302.5))
        .with_row(row([0.0, 0.0, 0.0, 2.5, -1.0, 0.0, 0.0]), deg(302.5))
}

/// iKin's linear joint constraints for the 10-joint chain ([`left_arm_v2_torso`]): the rows of
/// [`left_arm_v2_constraints`] with zero coefficients for the three leading torso columns
/// (pitch, roll, yaw).
///
/// iKin adds no torso-specific linear constraint for `iCubArm`: `iCubShoulderConstr::update`
/// (`robotology/icub-main`, `src/libraries/iKin/src/iKinIpOpt.cpp`; attached to the arm solver
/// by `iCubArmCartesianSolver::getPartDesc` in `iKinSlv.cpp`) only counts the released torso
/// links to find the offset of the shoulder columns (`offs`) and writes the same cable-length,
/// torso-clearance, abduction and elbow/pronosupination rows there; the torso columns stay zero.
/// The torso is bounded by its joint limits only.
#[must_use]
pub fn left_arm_v2_torso_constraints() -> LinearConstraints {
    with_leading_zero_columns(left_arm_v2_constraints(), TORSO_DOF)
}

/// `constraints` over `n` extra joints placed before its columns, with zero coefficients there.
fn with_leading_zero_columns(constraints: LinearConstraints, n: usize) -> LinearConstraints {
    constraints
        .rows
        .into_iter()
        .fold(LinearConstraints::new(), |padded, row| {
            let coefficients = std::iter::repeat_n(0.0, n)
                .chain(row.coefficients)
                .collect();
            padded.with_row(coefficients, row.bound)
        })
}

/// iKin's linear joint constraints of the right arm: the rows of [`left_arm_v2_constraints`]
/// unchanged. `iCubShoulderConstr` (`robotology/icub-main`, `src/libraries/iKin/src/iKinIpOpt.cpp`)
/// builds its rows from the joint indices of the chain alone and never reads the arm's type, and
/// the right arm's DH table keeps the left's joint senses and limits (each joint's range is the
/// same interval), so the same cable-length, torso-clearance, abduction and
/// elbow/pronosupination rows apply to (sp, sr, sy, el, wps, wp, wy) of either arm.
#[must_use]
pub fn right_arm_v2_constraints() -> LinearConstraints {
    left_arm_v2_constraints()
}

/// The constraints of one arm with the torso blocked (7 columns) or released (10 columns, the
/// torso columns zero).
#[must_use]
pub fn arm_v2_constraints(side: Side, torso: Torso) -> LinearConstraints {
    let arm = match side {
        Side::Left => left_arm_v2_constraints(),
        Side::Right => right_arm_v2_constraints(),
    };
    match torso {
        Torso::Blocked => arm,
        Torso::Free => with_leading_zero_columns(arm, TORSO_DOF),
    }
}

/// [`SolverConfig::default`] plus [`left_arm_v2_constraints`]: how the real iCub solver keeps
/// the arm.
#[must_use]
pub fn left_arm_v2_solver_config() -> SolverConfig {
    SolverConfig::default().with_constraints(left_arm_v2_constraints())
}

/// [`SolverConfig::default`] plus [`arm_v2_constraints`] for one arm, torso blocked or
/// released.
#[must_use]
pub fn arm_v2_solver_config(side: Side, torso: Torso) -> SolverConfig {
    SolverConfig::default().with_constraints(arm_v2_constraints(side, torso))
}

/// [`SolverConfig::default`] plus [`left_arm_v2_torso_constraints`], for the 10-joint chain
/// [`left_arm_v2_torso`].
#[must_use]
pub fn left_arm_v2_torso_solver_config() -> SolverConfig {
    SolverConfig::default().with_constraints(left_arm_v2_torso_constraints())
}

/// The two solution families of Sect. 4.2: the point axis tilted up or down by pi/4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// psi = +pi/4: fingers tilted up (point axis z > 0).
    Upper,
    /// psi = -pi/4: fingers tilted down (point axis z < 0).
    Lower,
}

impl Family {
    /// Both families, upper first.
    pub const BOTH: [Family; 2] = [Family::Upper, Family::Lower];

    /// The family's name as serde writes it: `upper` or `lower` (also in the CSV files).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Upper => "upper",
            Self::Lower => "lower",
        }
    }

    /// The tilt psi of the point axis out of the horizontal (rad): +pi/4 or -pi/4.
    #[must_use]
    pub fn psi_rad(self) -> f64 {
        match self {
            Self::Upper => std::f64::consts::FRAC_PI_4,
            Self::Lower => -std::f64::consts::FRAC_PI_4,
        }
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Family {
    type Err = KinematicsError;

    /// Reads [`Family::name`]'s names.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Family::BOTH
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| KinematicsError::InvalidConfig {
                field: "family",
                message: format!("`{s}`, expected `upper` or `lower`"),
            })
    }
}

/// The hand orientation (hand-frame vectors to root-frame vectors) whose grasp axis is
/// `grasp_axis` (root frame, normalised here) and whose point axis is tilted by `psi_rad`:
/// with v = root +z projected onto the plane normal to d (normalised) and h the unit vector
/// normal to d and v on the root -x side (away from the body), the point axis is
/// a = cos(psi) h + sin(psi) v; the columns are hand x = a, hand y = d, hand z = a x d.
///
/// # Errors
/// [`KinematicsError::InvalidTarget`] if `grasp_axis` is zero, not finite or vertical (v is
/// then undefined), or lies in the root x-z plane (h is then along y and "away from the body"
/// is undefined). The geometry is [`crate::tilted_grasp_frame`] with the iCub's up (+z) and
/// front (-x).
pub fn grasp_orientation_with_psi(
    grasp_axis: DVec3,
    psi_rad: f64,
) -> Result<DMat3, KinematicsError> {
    crate::tilted_grasp_frame(grasp_axis, psi_rad, DVec3::Z, DVec3::NEG_X)
}

/// [`grasp_orientation_with_psi`] with the family's psi.
///
/// ```
/// use glam::DVec3;
/// use icub_kinematics::icub::{family_of, grasp_orientation, Family};
/// let r = grasp_orientation(-DVec3::Y, Family::Upper)?;
/// assert_eq!(family_of(&r), Some(Family::Upper));
/// assert!((r.x_axis.z - (0.5_f64).sqrt()).abs() < 1e-12); // fingers 45 deg up
/// # Ok::<(), icub_kinematics::KinematicsError>(())
/// ```
///
/// # Errors
/// As [`grasp_orientation_with_psi`].
pub fn grasp_orientation(grasp_axis: DVec3, family: Family) -> Result<DMat3, KinematicsError> {
    grasp_orientation_with_psi(grasp_axis, family.psi_rad())
}

/// The family of a hand orientation from the sign of its point axis' root z component (the
/// "z-value of the hand orientation" of Fig. 9 right); `None` when it is exactly horizontal or
/// not finite.
#[must_use]
pub fn family_of(rotation: &DMat3) -> Option<Family> {
    let z = (*rotation * POINT_AXIS).z;
    if z > 0.0 {
        Some(Family::Upper)
    } else if z < 0.0 {
        Some(Family::Lower)
    } else {
        None
    }
}

#[cfg(test)]
mod tests;
