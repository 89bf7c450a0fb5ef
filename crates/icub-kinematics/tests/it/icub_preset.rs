//! The iCub preset: fixture, DH model, hand axes, families, constraints.

use glam::{DMat3, DVec3};
use icub_kinematics::icub::{self, Family, Side, Torso};

use crate::{fixture_path, random_q, rng, workspace_root};

#[test]
fn every_fixture_equals_its_generator_byte_for_byte() {
    for side in Side::BOTH {
        for torso in [Torso::Blocked, Torso::Free] {
            let generated = icub::arm_v2_urdf(side, torso);
            let path = workspace_root().join(side.fixture_path(torso));
            if std::env::var_os("UPDATE_EXPECT").is_some() {
                std::fs::write(&path, &generated).unwrap();
            }
            let committed = std::fs::read_to_string(&path).unwrap();
            assert_eq!(
                committed,
                generated,
                "{} is stale: run `cargo xtask gen-urdf`",
                path.display()
            );
            assert_eq!(
                side.embedded_urdf(torso),
                generated,
                "embedded copy is stale"
            );
        }
    }
}

#[test]
fn preset_has_the_seven_arm_joints_with_ikin_limits() {
    let arm = icub::left_arm_v2().unwrap();
    assert_eq!(arm.dof(), 7);
    assert_eq!(arm.joint_names(), icub::LEFT_ARM_JOINTS);
    assert_eq!(arm.base_link(), "root_link");
    assert_eq!(arm.tip_link(), "l_hand_dh_frame");
    let expected_deg = [
        (-95.5, 5.0),
        (0.0, 160.8),
        (-37.0, 100.0),
        (5.5, 106.0),
        (-50.0, 50.0),
        (-65.0, 10.0),
        (-25.0, 25.0),
    ];
    for (limit, (lo, hi)) in arm.limits().iter().zip(expected_deg) {
        assert!((limit.lower - f64::to_radians(lo)).abs() < 1e-15);
        assert!((limit.upper - f64::to_radians(hi)).abs() < 1e-15);
    }
    // Loading the file from disk gives the same chain.
    let from_file =
        icub_kinematics::Chain::from_urdf_file(fixture_path(), icub::BASE_LINK, icub::TIP_LINK)
            .unwrap();
    let q = [-0.3, 0.8, 0.2, 1.2, 0.3, -0.4, 0.1];
    assert_eq!(from_file.forward(&q).unwrap(), arm.forward(&q).unwrap());
}

#[test]
fn hand_axes_at_zero_hang_down_as_the_reading_notes_say() {
    // At q = 0 the arm hangs: fingers (hand x) down, grasp axis (hand y) backward (+x),
    // palm normal (hand z) to the robot's left (-y).
    let arm = icub::left_arm_v2().unwrap();
    let pose = arm.forward(&[0.0; 7]).unwrap();
    let cases = [
        ("point axis", icub::POINT_AXIS, -DVec3::Z),
        ("grasp axis", icub::GRASP_AXIS, DVec3::X),
        ("palm normal", icub::PALM_NORMAL, -DVec3::Y),
    ];
    for (name, hand_axis, root_direction) in cases {
        let got = pose.matrix3 * hand_axis;
        assert!(
            (got - root_direction).length() < 1e-12,
            "{name}: {got} != {root_direction}"
        );
    }
    // The hand hangs below the waist-level root origin, on the left (negative y).
    assert!(
        pose.translation.z < -0.15 && pose.translation.y < -0.05,
        "{}",
        pose.translation
    );
}

#[test]
fn point_axis_runs_from_wrist_to_hand_along_the_last_link() {
    // The last DH translation a_9 = 0.0625 m is along hand x: the wrist centre (frame of the
    // l_hand link, before the tip offset) lies at hand x = -a_9, hand z = -d_9.
    let arm = icub::left_arm_v2().unwrap();
    let mut frames = vec![glam::DAffine3::IDENTITY; arm.n_links()];
    let mut r = rng(7);
    for _ in 0..10 {
        let q = random_q(&mut r, arm.limits(), None);
        let tip = arm.forward_all(&q, &mut frames).unwrap();
        let names: Vec<&str> = arm.link_names().collect();
        let wrist = frames[names.iter().position(|n| *n == "l_hand").unwrap()];
        let local = tip.inverse().transform_point3(wrist.translation);
        assert!(
            (local - DVec3::new(-0.0625, 0.0, 0.02598)).length() < 1e-12,
            "{local}"
        );
    }
}

#[test]
fn grasp_orientation_builds_a_rotation_with_the_requested_axes() {
    let s = 0.5_f64.sqrt();
    let cases = [
        // (grasp axis, family, expected point axis)
        (-DVec3::Y, Family::Upper, DVec3::new(-s, 0.0, s)),
        (-DVec3::Y, Family::Lower, DVec3::new(-s, 0.0, -s)),
        (DVec3::Y, Family::Upper, DVec3::new(-s, 0.0, s)),
        (DVec3::Z.lerp(-DVec3::Y, 0.5), Family::Lower, DVec3::ZERO),
    ];
    for (d, family, expected_point) in cases {
        let r = icub::grasp_orientation(d, family).unwrap();
        let gram = r.transpose() * r;
        assert!((gram - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-12));
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        assert!((r * icub::GRASP_AXIS - d.normalize()).length() < 1e-12);
        let point = r * icub::POINT_AXIS;
        assert!(point.x < 0.0, "point axis away from the body: {point}");
        assert!((point.z.asin() - family.psi_rad()).abs() < 1e-12 || d.z != 0.0);
        if expected_point != DVec3::ZERO {
            assert!((point - expected_point).length() < 1e-12, "{point}");
        }
        assert_eq!(icub::family_of(&r), Some(family));
    }
    for bad in [DVec3::ZERO, DVec3::Z, DVec3::X, DVec3::NAN] {
        assert!(
            icub::grasp_orientation(bad, Family::Upper).is_err(),
            "{bad}"
        );
    }
}

#[test]
fn constraints_match_the_reading_notes_in_degrees() {
    // (q in degrees, satisfied?)
    let c = icub::left_arm_v2_constraints();
    let cases: [([f64; 7], bool); 7] = [
        ([0.0, 30.0, 0.0, 50.0, 0.0, 0.0, 0.0], true),
        ([0.0, 20.0, 0.0, 50.0, 0.0, 0.0, 0.0], false), // sr >= 26.42 - 0.0427 sy
        ([0.0, 110.0, 0.0, 50.0, 0.0, 0.0, 0.0], false), // sr <= 100
        ([-95.0, 100.0, 0.0, 50.0, 0.0, 0.0, 0.0], true), // 1.71 (sp - sr) = -333.5 >= -347
        ([-95.0, 100.0, 50.0, 50.0, 0.0, 0.0, 0.0], false), // 1.71 (sp-sr-sy) = -419 < -366.57
        ([0.0, 40.0, 0.0, 106.0, 40.0, 0.0, 0.0], false), // 2.5 el + wps = 305 > 302.5
        ([0.0, 40.0, 0.0, 106.0, -40.0, 0.0, 0.0], false), // -2.5 el + wps = -305 < -302.5
    ];
    for (q_deg, expected) in cases {
        let q: Vec<f64> = q_deg.iter().map(|d| d.to_radians()).collect();
        assert_eq!(c.is_satisfied(&q, 0.0), expected, "{q_deg:?}");
    }
    // About 44 % of the joint box satisfies them (reading notes).
    let arm = icub::left_arm_v2().unwrap();
    let mut r = rng(3);
    let n = 20_000;
    let inside = (0..n)
        .filter(|_| c.is_satisfied(&random_q(&mut r, arm.limits(), None), 0.0))
        .count();
    let fraction = inside as f64 / n as f64;
    assert!((0.40..0.48).contains(&fraction), "fraction {fraction}");
}

#[test]
fn family_names_are_serdes_and_parse_back() {
    use icub_kinematics::icub::Family;
    for f in Family::BOTH {
        assert_eq!(
            serde_json::to_string(&f).unwrap(),
            format!("\"{}\"", f.name())
        );
        assert_eq!(f.to_string().parse::<Family>().unwrap(), f);
    }
    let e = "sideways".parse::<Family>().unwrap_err().to_string();
    assert!(e.contains("sideways") && e.contains("upper"), "{e}");
}
