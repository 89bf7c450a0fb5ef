//! URDF loading and its errors.

use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::{Chain, JointKind, KinematicsError};

use crate::max_abs_diff;

/// A small robot with one of each supported joint kind, a non-z axis and rotated origins.
fn toy(joint_a: &str, joint_b_extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="toy">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="tip"/>
  <link name="side"/>
  <joint name="a" type="revolute">
    {joint_a}
    <parent link="base"/>
    <child link="l1"/>
  </joint>
  <joint name="b" type="prismatic">
    <origin xyz="0.3 0 0" rpy="0 0 0.5"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" effort="1" velocity="1"/>
    {joint_b_extra}
    <parent link="l1"/>
    <child link="l2"/>
  </joint>
  <joint name="fixed_mid" type="fixed">
    <origin xyz="0 0.05 0" rpy="0.2 0 0"/>
    <parent link="l2"/>
    <child link="l3"/>
  </joint>
  <joint name="c" type="continuous">
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 -2"/>
    <parent link="l3"/>
    <child link="tip"/>
  </joint>
  <joint name="s" type="floating">
    <parent link="base"/>
    <child link="side"/>
  </joint>
</robot>"#
    )
}

const GOOD_A: &str = r#"<origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/>
    <axis xyz="0 1 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>"#;

fn rpy(r: f64, p: f64, y: f64) -> DMat3 {
    DMat3::from_rotation_z(y) * DMat3::from_rotation_y(p) * DMat3::from_rotation_x(r)
}

/// The toy's FK written directly from the URDF semantics (origin, then motion about the axis).
fn toy_forward(q: &[f64]) -> DAffine3 {
    let a = DAffine3::from_mat3_translation(rpy(0.3, -0.2, 0.1), DVec3::new(0.1, 0.2, 0.3))
        * DAffine3::from_axis_angle(DVec3::new(0.0, 1.0, 1.0).normalize(), q[0]);
    let b = DAffine3::from_mat3_translation(rpy(0.0, 0.0, 0.5), DVec3::new(0.3, 0.0, 0.0))
        * DAffine3::from_translation(DVec3::X * q[1]);
    let mid = DAffine3::from_mat3_translation(rpy(0.2, 0.0, 0.0), DVec3::new(0.0, 0.05, 0.0));
    let c = DAffine3::from_translation(DVec3::new(0.0, 0.0, 0.1))
        * DAffine3::from_axis_angle(-DVec3::Z, q[2]);
    a * b * mid * c
}

#[test]
fn toy_chain_follows_urdf_semantics_for_every_joint_kind() {
    let chain = Chain::from_urdf_str(&toy(GOOD_A, ""), "base", "tip").unwrap();
    assert_eq!(chain.joint_names(), ["a", "b", "c"]);
    assert_eq!(
        chain.joint_kinds(),
        [
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Revolute
        ]
    );
    assert_eq!(chain.limits()[1].lower, -0.1);
    assert_eq!(chain.limits()[2].lower, f64::NEG_INFINITY, "continuous");
    assert_eq!(
        chain.link_names().collect::<Vec<_>>(),
        ["l1", "l2", "l3", "tip"]
    );
    let cases: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [0.7, 0.1, -2.0],
        [-1.0, -0.1, 4.0],
        [0.3, 0.2, 0.5],
    ];
    let mut jac = [[0.0; 6]; 3];
    for q in cases {
        let expected = toy_forward(&q);
        assert!(
            max_abs_diff(&chain.forward(&q).unwrap(), &expected) < 1e-14,
            "{q:?}"
        );
        // Jacobian by finite differences, including the prismatic column.
        chain.jacobian(&q, &mut jac).unwrap();
        for j in 0..3 {
            let h = 1e-6;
            let (mut plus, mut minus) = (q, q);
            plus[j] += h;
            minus[j] -= h;
            let v = (toy_forward(&plus).translation - toy_forward(&minus).translation) / (2.0 * h);
            let linear = DVec3::new(jac[j][0], jac[j][1], jac[j][2]);
            assert!((linear - v).length() < 1e-8, "joint {j}: {linear} vs {v}");
        }
        assert_eq!(
            &jac[1][3..],
            &[0.0, 0.0, 0.0],
            "prismatic: no angular velocity"
        );
    }
}

/// What a loader error should be, by variant.
#[derive(Debug)]
enum Expect {
    Io,
    Malformed,
    MissingLink(&'static str),
    NoPath,
    NotATree,
    Unsupported(&'static str),
    NonFinite(&'static str),
    ZeroAxis(&'static str),
    InvalidLimits,
}

fn check(result: Result<Chain, KinematicsError>, expect: Expect) {
    let err = result.expect_err("loading should fail");
    let ok = match (&err, &expect) {
        (KinematicsError::Io { .. }, Expect::Io) => true,
        (KinematicsError::MalformedUrdf { .. }, Expect::Malformed) => true,
        (KinematicsError::MissingLink { link, .. }, Expect::MissingLink(l)) => link == l,
        (KinematicsError::NoPath { .. }, Expect::NoPath) => true,
        (KinematicsError::NotATree { .. }, Expect::NotATree) => true,
        (KinematicsError::UnsupportedJoint { joint_type, .. }, Expect::Unsupported(t)) => {
            joint_type == t
        }
        (KinematicsError::NonFinite { field, .. }, Expect::NonFinite(f)) => field == f,
        (KinematicsError::ZeroAxis { joint }, Expect::ZeroAxis(j)) => joint == j,
        (KinematicsError::InvalidLimits { .. }, Expect::InvalidLimits) => true,
        _ => false,
    };
    assert!(ok, "expected {expect:?}, got {err:?}");
    // Every error renders a message.
    assert!(!err.to_string().is_empty());
}

#[test]
fn every_loader_error_is_typed() {
    let s = |xml: String, base: &str, tip: &str| Chain::from_urdf_str(&xml, base, tip);
    check(
        Chain::from_urdf_file("/nonexistent/robot.urdf", "base", "tip"),
        Expect::Io,
    );
    check(
        s("<robot name=\"x\"><link".into(), "a", "b"),
        Expect::Malformed,
    );
    check(s("not xml at all".into(), "a", "b"), Expect::Malformed);
    check(
        s(toy(GOOD_A, ""), "nope", "tip"),
        Expect::MissingLink("nope"),
    );
    check(
        s(toy(GOOD_A, ""), "base", "nope"),
        Expect::MissingLink("nope"),
    );
    check(s(toy(GOOD_A, ""), "tip", "base"), Expect::NoPath);
    check(s(toy(GOOD_A, ""), "side", "tip"), Expect::NoPath);
    check(
        s(toy(GOOD_A, ""), "base", "side"),
        Expect::Unsupported("floating"),
    );
    let planar = toy(GOOD_A, "").replace("type=\"prismatic\"", "type=\"planar\"");
    check(s(planar, "base", "tip"), Expect::Unsupported("planar"));
    let nan_origin = GOOD_A.replace("0.1 0.2 0.3", "nan 0.2 0.3");
    check(
        s(toy(&nan_origin, ""), "base", "tip"),
        Expect::NonFinite("origin xyz"),
    );
    let inf_rpy = GOOD_A.replace("0.3 -0.2 0.1", "0.3 inf 0.1");
    check(
        s(toy(&inf_rpy, ""), "base", "tip"),
        Expect::NonFinite("origin rpy"),
    );
    let nan_axis = GOOD_A.replace("0 1 1", "0 NaN 1");
    check(
        s(toy(&nan_axis, ""), "base", "tip"),
        Expect::NonFinite("axis"),
    );
    let nan_limit = GOOD_A.replace("lower=\"-1\"", "lower=\"nan\"");
    check(
        s(toy(&nan_limit, ""), "base", "tip"),
        Expect::NonFinite("limit lower"),
    );
    let zero_axis = GOOD_A.replace("0 1 1", "0 0 0");
    check(s(toy(&zero_axis, ""), "base", "tip"), Expect::ZeroAxis("a"));
    let inverted = GOOD_A.replace("lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\"");
    check(s(toy(&inverted, ""), "base", "tip"), Expect::InvalidLimits);
    let two_parents = toy(GOOD_A, "").replace(
        "</robot>",
        r#"<joint name="again" type="fixed"><parent link="base"/><child link="l2"/></joint></robot>"#,
    );
    check(s(two_parents, "base", "tip"), Expect::NotATree);
}

#[test]
fn base_equal_to_tip_is_an_empty_chain() {
    let chain = Chain::from_urdf_str(&toy(GOOD_A, ""), "l1", "l1").unwrap();
    assert_eq!(chain.dof(), 0);
    assert_eq!(chain.forward(&[]).unwrap(), DAffine3::IDENTITY);
    // A sub-chain from an inner link: only joints b and c.
    let sub = Chain::from_urdf_str(&toy(GOOD_A, ""), "l1", "tip").unwrap();
    assert_eq!(sub.joint_names(), ["b", "c"]);
}

#[test]
fn textures_without_filename_are_accepted() {
    let material = r#"<material name="skin"><color rgba="1 0.8 0.6 1"/><texture/></material>"#;
    let cases = [
        material.to_owned(),
        material.replace("<texture/>", "<texture />"),
        material.replace("<texture/>", "<texture></texture>"),
        material.replace("<texture/>", r#"<texture filename="package://skin.png"/>"#),
    ];
    for material in cases {
        let xml = toy(GOOD_A, "").replace(
            r#"<link name="l1"/>"#,
            &format!(
                r#"<link name="l1"><visual><geometry><box size="1 1 1"/></geometry>{material}</visual></link>"#
            ),
        );
        let chain = Chain::from_urdf_str(&xml, "base", "tip");
        assert!(chain.is_ok(), "{material}: {chain:?}");
    }
}

/// A full-body humanoid in the style of vendor URDFs: `n_links` links in a tree (torso, head,
/// two arms with five fingers each, two legs), inertia, `package://` meshes, materials with an
/// empty texture, gazebo blocks with sensors and plugins, transmissions, a mimic joint.
fn full_body_urdf() -> String {
    let mut links = Vec::new();
    let mut joints = Vec::new();
    let mut extras = Vec::new();
    let link = |name: &str| {
        format!(
            r#"  <link name="{name}">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://humanoid/meshes/{name}.dae" scale="0.001 0.001 0.001"/></geometry>
      <material name="{name}_skin"><color rgba="0.9 0.9 0.9 1"/><texture/></material>
    </visual>
    <collision>
      <geometry><mesh filename="package://humanoid/meshes/collision/{name}.stl"/></geometry>
    </collision>
  </link>"#
        )
    };
    let add = |name: &str,
               parent: &str,
               kind: &str,
               xyz: &str,
               axis: &str,
               links: &mut Vec<String>,
               joints: &mut Vec<String>| {
        links.push(link(name));
        let limit = if kind == "revolute" || kind == "prismatic" {
            r#"<limit lower="-1.2" upper="1.2" effort="20" velocity="3"/>"#
        } else {
            ""
        };
        joints.push(format!(
            r#"  <joint name="{name}_joint" type="{kind}">
    <origin xyz="{xyz}" rpy="0.1 -0.05 0.2"/>
    <axis xyz="{axis}"/>
    <parent link="{parent}"/>
    <child link="{name}"/>
    {limit}
    <dynamics damping="0.1" friction="0.01"/>
  </joint>"#
        ));
    };
    links.push(link("root_link"));
    add(
        "torso",
        "root_link",
        "revolute",
        "0 0 0.1",
        "0 1 0",
        &mut links,
        &mut joints,
    );
    add(
        "chest",
        "torso",
        "revolute",
        "0 0 0.1",
        "1 0 0",
        &mut links,
        &mut joints,
    );
    add(
        "neck",
        "chest",
        "revolute",
        "0 0 0.2",
        "0 0 1",
        &mut links,
        &mut joints,
    );
    add(
        "head",
        "neck",
        "revolute",
        "0 0 0.05",
        "0 1 0",
        &mut links,
        &mut joints,
    );
    add(
        "head_camera",
        "head",
        "fixed",
        "0.05 0 0.05",
        "1 0 0",
        &mut links,
        &mut joints,
    );
    for side in ["l", "r"] {
        let y = if side == "l" { "-0.15" } else { "0.15" };
        let mut parent = "chest".to_owned();
        for (i, axis) in [
            "0 1 0", "1 0 0", "0 0 1", "0 1 0", "0 0 1", "1 0 0", "0 1 0",
        ]
        .iter()
        .enumerate()
        {
            let name = format!("{side}_arm_{i}");
            let xyz = if i == 0 {
                format!("0 {y} 0.15")
            } else {
                "0 0 -0.08".to_owned()
            };
            add(
                &name,
                &parent,
                "revolute",
                &xyz,
                axis,
                &mut links,
                &mut joints,
            );
            // Skin patches: fixed frames hanging off each arm link, as tactile-skin models have.
            for patch in 0..8 {
                let skin = format!("{name}_skin_{patch}");
                add(
                    &skin,
                    &name,
                    "fixed",
                    "0.02 0 -0.03",
                    "1 0 0",
                    &mut links,
                    &mut joints,
                );
            }
            parent = name;
        }
        add(
            &format!("{side}_hand"),
            &parent,
            "fixed",
            "0 0 -0.05",
            "1 0 0",
            &mut links,
            &mut joints,
        );
        for finger in 0..5 {
            let mut fparent = format!("{side}_hand");
            for phalanx in 0..3 {
                let name = format!("{side}_finger{finger}_{phalanx}");
                add(
                    &name,
                    &fparent,
                    "revolute",
                    "0.01 0 -0.02",
                    "0 1 0",
                    &mut links,
                    &mut joints,
                );
                fparent = name;
            }
        }
        let mut lparent = "root_link".to_owned();
        for i in 0..6 {
            let name = format!("{side}_leg_{i}");
            let xyz = if i == 0 {
                format!("0 {y} -0.1")
            } else {
                "0 0 -0.12".to_owned()
            };
            add(
                &name,
                &lparent,
                "revolute",
                &xyz,
                "0 1 0",
                &mut links,
                &mut joints,
            );
            lparent = name;
        }
        add(
            &format!("{side}_sole"),
            &lparent,
            "fixed",
            "0 0 -0.04",
            "1 0 0",
            &mut links,
            &mut joints,
        );
        extras.push(format!(
            r#"  <transmission name="{side}_arm_0_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="{side}_arm_0_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="{side}_arm_0_motor"><mechanicalReduction>100</mechanicalReduction></actuator>
  </transmission>
  <gazebo reference="{side}_sole">
    <sensor name="{side}_foot_ft" type="force_torque">
      <always_on>1</always_on>
      <update_rate>100</update_rate>
      <force_torque><frame>child</frame><measure_direction>child_to_parent</measure_direction></force_torque>
      <plugin name="{side}_ft_plugin" filename="libgazebo_yarp_forcetorque.so"><yarpConfigurationFile>model://humanoid/conf/{side}_ft.ini</yarpConfigurationFile></plugin>
    </sensor>
  </gazebo>"#
        ));
    }
    // A mimic joint and a prismatic joint, off the arm path.
    joints.push(
        r#"  <joint name="l_finger0_2_mimic" type="revolute">
    <origin xyz="0 0 -0.01"/>
    <axis xyz="0 1 0"/>
    <parent link="l_finger0_2"/>
    <child link="l_finger0_tip"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
    <mimic joint="l_finger0_1_joint" multiplier="1" offset="0"/>
  </joint>"#
            .to_owned(),
    );
    links.push(link("l_finger0_tip"));
    extras.push(
        r#"  <gazebo>
    <plugin name="controlboard" filename="libgazebo_yarp_controlboard.so"><yarpConfigurationFile>model://humanoid/conf/gazebo_controlboard.ini</yarpConfigurationFile></plugin>
  </gazebo>
  <gazebo reference="head_camera">
    <sensor type="camera" name="left_eye">
      <camera><horizontal_fov>1.2</horizontal_fov><image><width>320</width><height>240</height><format>R8G8B8</format></image><clip><near>0.01</near><far>100</far></clip></camera>
    </sensor>
    <sensor type="imu" name="head_imu"><always_on>1</always_on><update_rate>100</update_rate></sensor>
  </gazebo>"#
            .to_owned(),
    );
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"full_body_humanoid\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n{}\n{}\n{}\n</robot>\n",
        links.join("\n"),
        joints.join("\n"),
        extras.join("\n")
    )
}

#[test]
fn a_full_body_vendor_style_urdf_loads_any_sub_chain() {
    let xml = full_body_urdf();
    assert!(xml.matches("<link ").count() >= 150, "a big tree");
    assert!(xml.contains("<texture/>") && xml.contains("<gazebo") && xml.contains("<sensor"));
    let cases: [(&str, &str, usize); 6] = [
        ("root_link", "l_hand", 9),
        ("root_link", "r_arm_3_skin_5", 6),
        ("chest", "r_finger4_2", 10),
        ("root_link", "head_camera", 4),
        ("root_link", "r_sole", 6),
        ("l_hand", "l_finger0_tip", 4),
    ];
    for (base, tip, dof) in cases {
        let chain = Chain::from_urdf_str(&xml, base, tip).unwrap();
        assert_eq!(chain.dof(), dof, "{base} -> {tip}");
        let q = vec![0.3; dof];
        let pose = chain.forward(&q).unwrap();
        assert!(pose.is_finite());
    }
    // The same through a file.
    let dir = std::env::temp_dir().join(format!("icub-kinematics-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("full_body.urdf");
    std::fs::write(&path, &xml).unwrap();
    let chain = Chain::from_urdf_file(&path, "root_link", "l_hand").unwrap();
    assert_eq!(chain.joint_names()[0], "torso_joint");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A non-finite `q` (revolute or prismatic, any position) is an error naming it, from `forward`
/// and from `jacobian` (whose fast path tests finiteness on the way, not up front).
#[test]
fn non_finite_q_is_reported_with_its_index() {
    let chain = Chain::from_urdf_str(&toy(GOOD_A, ""), "base", "tip").unwrap();
    let mut jac = [[0.0; 6]; 3];
    for joint_idx in 0..3 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut q = [0.1, 0.05, -0.3];
            q[joint_idx] = bad;
            let field = format!("q[{joint_idx}]");
            for result in [chain.forward(&q), chain.jacobian(&q, &mut jac)] {
                match result {
                    Err(KinematicsError::NonFinite { field: f, .. }) => assert_eq!(f, field),
                    other => panic!("{q:?}: {other:?}"),
                }
            }
        }
    }
    // Finite but beyond the fast sin/cos range: a valid pose.
    let far = chain.forward(&[1e6, 0.0, -1e7]).unwrap();
    assert!(far.translation.is_finite());
}
