//! API tests of `stick-tool`.

use std::f64::consts::FRAC_PI_2;

use glam::DVec3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use stick_tool::{
    Allowed, EndThumbs, Grasp, GraspMorphology, Solution, Stick, Tool, ToolConfig, ToolConfigRange,
    ToolError,
};

mod polyline;
mod wheel;

fn deg(x: f64) -> f64 {
    x.to_radians()
}

#[test]
fn rotation_is_fixed_axis_roll_pitch_yaw() {
    // Yaw of 90 degrees turns the stick axis from x to y.
    let p = ToolConfig::new(DVec3::ZERO, DVec3::new(0.0, 0.0, deg(90.0)));
    assert!(Stick::paper().axis(&p).distance(DVec3::Y) < 1e-15);
    // Pitch of 90 degrees about y turns x to -z.
    let p = ToolConfig::new(DVec3::ZERO, DVec3::new(0.0, deg(90.0), 0.0));
    assert!(Stick::paper().axis(&p).distance(DVec3::NEG_Z) < 1e-15);
    // Roll about the stick's own axis leaves the axis unchanged.
    let p = ToolConfig::new(DVec3::ZERO, DVec3::new(deg(25.0), 0.0, 0.0));
    assert!(Stick::paper().axis(&p).distance(DVec3::X) < 1e-15);
    // Rz(c) Ry(b) Rx(a) order: compare with an explicit product of the three rotations.
    let (a, b, c) = (0.3, -0.2, 0.4);
    let p = ToolConfig::new(DVec3::ZERO, DVec3::new(a, b, c));
    let v = DVec3::new(0.1, 0.2, 0.3);
    let expect = glam::DQuat::from_rotation_z(c)
        * (glam::DQuat::from_rotation_y(b) * (glam::DQuat::from_rotation_x(a) * v));
    assert!((p.rotation() * v).distance(expect) < 1e-15);
}

#[test]
fn morphology_zones() {
    let m = GraspMorphology::paper();
    let table = [
        (-0.5, Allowed::TowardRight),
        (-0.2501, Allowed::TowardRight),
        (-0.25, Allowed::Both),
        (0.0, Allowed::Both),
        (0.25, Allowed::Both),
        (0.2501, Allowed::TowardLeft),
        (0.5, Allowed::TowardLeft),
    ];
    for (t, want) in table {
        assert_eq!(m.allowed_at(t), want, "t = {t}");
    }
}

#[test]
fn outward_morphology_mirrors_the_end_zones() {
    let m = GraspMorphology {
        indifference_half_width_m: 0.05,
        end_thumbs: EndThumbs::Outward,
    };
    let table = [
        (-0.15, Allowed::TowardLeft),
        (-0.0501, Allowed::TowardLeft),
        (-0.05, Allowed::Both),
        (0.05, Allowed::Both),
        (0.0501, Allowed::TowardRight),
        (0.15, Allowed::TowardRight),
    ];
    for (t, want) in table {
        assert_eq!(m.allowed_at(t), want, "t = {t}");
    }
    // A config that omits the field reads as the paper's inward morphology.
    let read: GraspMorphology =
        serde_json::from_str(r#"{"indifference_half_width_m": 0.25}"#).unwrap();
    assert_eq!(read, GraspMorphology::paper());
    // Sampled grasps respect it.
    let stick = Stick {
        length_m: 0.3,
        morphology: m,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let g = stick.sample_grasp(&ToolConfig::NOMINAL, &mut rng);
        assert!(stick.allows(&ToolConfig::NOMINAL, &g));
        let t = g.position.x;
        if t.abs() > 0.05 {
            assert_eq!(g.axis.x.signum(), t.signum(), "outward thumb at t = {t}");
        }
    }
}

#[test]
fn metrics_table() {
    let stick = Stick::paper();
    let p = ToolConfig::NOMINAL;
    // (position, axis, position error, orientation error, solution)
    let table = [
        (
            DVec3::new(0.1, 0.0, 0.0),
            DVec3::X,
            0.0,
            0.0,
            Solution::Right,
        ),
        (
            DVec3::new(0.1, 0.03, 0.04),
            DVec3::NEG_X,
            0.05,
            0.0,
            Solution::Left,
        ),
        (
            DVec3::new(0.8, 0.0, 0.0),
            DVec3::X,
            0.3,
            0.0,
            Solution::Right,
        ),
        (
            DVec3::new(-0.5, 0.0, 0.2),
            DVec3::Z,
            0.2,
            FRAC_PI_2,
            Solution::Right,
        ),
        (
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 0.0),
            0.0,
            deg(45.0),
            Solution::Right,
        ),
        (
            DVec3::ZERO,
            DVec3::new(-1.0, 0.0, 1.0),
            0.0,
            deg(45.0),
            Solution::Left,
        ),
    ];
    for (pos, axis, e_pos, e_ori, sol) in table {
        let g = Grasp::new(pos, axis);
        assert!(
            (stick.position_error(&p, &g) - e_pos).abs() < 1e-12,
            "{g:?}"
        );
        assert!(
            (stick.orientation_error(&p, &g) - e_ori).abs() < 1e-12,
            "{g:?}"
        );
        assert_eq!(stick.solution_of(&p, &g), sol, "{g:?}");
    }
}

#[test]
fn sampled_grasps_obey_the_morphology_and_cover_both_solutions_in_the_middle() {
    let stick = Stick::paper();
    let range = ToolConfigRange::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (mut left_mid, mut right_mid) = (0, 0);
    for _ in 0..2000 {
        let p = range.sample(&mut rng);
        assert!(range.contains(&p));
        let g = stick.sample_grasp(&p, &mut rng);
        assert!(stick.position_error(&p, &g) < 1e-12);
        assert!(stick.orientation_error(&p, &g) < 1e-7);
        assert!((g.axis.length() - 1.0).abs() < 1e-12);
        assert!(stick.respects_morphology(&p, &g));
        let t = stick.coordinate_of(&p, g.position);
        if t.abs() <= 0.25 {
            match stick.solution_of(&p, &g) {
                Solution::Left => left_mid += 1,
                Solution::Right => right_mid += 1,
            }
        }
    }
    // About 1000 grasps land in the middle, split about evenly.
    assert!(
        left_mid > 400 && right_mid > 400,
        "{left_mid} / {right_mid}"
    );
}

#[test]
fn wrong_thumb_at_an_end_breaks_the_morphology() {
    let stick = Stick::paper();
    let p = ToolConfig::NOMINAL;
    assert!(!stick.respects_morphology(&p, &stick.grasp_at(&p, -0.4, Solution::Left)));
    assert!(stick.respects_morphology(&p, &stick.grasp_at(&p, -0.4, Solution::Right)));
    assert!(!stick.respects_morphology(&p, &stick.grasp_at(&p, 0.4, Solution::Right)));
    assert!(stick.respects_morphology(&p, &stick.grasp_at(&p, 0.0, Solution::Right)));
}

#[test]
fn sampling_is_deterministic_per_seed() {
    let draw = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let p = ToolConfigRange::paper().sample(&mut rng);
        (p, Stick::paper().sample_grasp(&p, &mut rng))
    };
    assert_eq!(draw(3), draw(3));
    assert_ne!(draw(3), draw(4));
}

#[test]
fn errors_are_typed() {
    assert_eq!(
        ToolConfig::from_slice(&[0.0; 5]),
        Err(ToolError::WrongLength {
            what: "tool configuration",
            expected: 6,
            found: 5
        })
    );
    assert!(matches!(
        Grasp::from_slice(&[0.0, 0.0, f64::NAN, 1.0, 0.0, 0.0]),
        Err(ToolError::NonFinite { index: 2, .. })
    ));
    let mut bad = Stick::paper();
    bad.length_m = -1.0;
    assert!(matches!(
        bad.validate(),
        Err(ToolError::Invalid {
            field: "length_m",
            ..
        })
    ));
    let mut bad = Stick::paper();
    bad.morphology.indifference_half_width_m = 0.7;
    assert!(matches!(bad.validate(), Err(ToolError::Invalid { .. })));
    let bad = ToolConfigRange {
        max_translation_m: f64::NAN,
        max_angle_rad: 0.1,
    };
    assert!(matches!(
        bad.validate(),
        Err(ToolError::Invalid {
            field: "max_translation_m",
            ..
        })
    ));
    assert!(Stick::paper().validate().is_ok());
    assert!(ToolConfigRange::paper().validate().is_ok());
}

#[test]
fn serde_round_trip() {
    let stick = Stick::paper();
    let json = serde_json::to_string(&stick).unwrap();
    assert_eq!(serde_json::from_str::<Stick>(&json).unwrap(), stick);
    // Unknown fields are rejected, so a misspelt config key cannot pass silently.
    let bad = r#"{"length_m":1.0,"morphology":{"indifference_half_width_m":0.25},"lenght":2}"#;
    assert!(serde_json::from_str::<Stick>(bad).is_err());
    let p = ToolConfig::new(DVec3::new(0.1, -0.05, 0.02), DVec3::new(0.1, 0.2, -0.3));
    let back: ToolConfig = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The grasp point of any valid grasp lies on the stick, and any point's error is its
    /// distance to the nearest stick point.
    #[test]
    fn point_on_stick_law(s in prop::array::uniform3(-0.1f64..0.1), th in prop::array::uniform3(-0.5f64..0.5),
                          t in -0.5f64..0.5, off in prop::array::uniform3(-1.0f64..1.0)) {
        let stick = Stick::paper();
        let p = ToolConfig::new(DVec3::from(s), DVec3::from(th));
        let g = stick.grasp_at(&p, t, Solution::Left);
        prop_assert!(stick.position_error(&p, &g) < 1e-12);
        let q = Grasp::new(g.position + DVec3::from(off), g.axis);
        let e = stick.position_error(&p, &q);
        // No stick point is nearer than the reported error.
        for k in 0..=20 {
            let tk = -0.5 + 0.05 * k as f64;
            prop_assert!(q.position.distance(stick.point_at(&p, tk)) >= e - 1e-12);
        }
        prop_assert!(e <= DVec3::from(off).length() + 1e-12);
    }
}

/// A bimanual stick like the iCub preset's: 0.5 m, zones 15 cm wide, 0.15 m apart.
fn bimanual() -> stick_tool::BimanualStick {
    stick_tool::BimanualStick {
        length_m: 0.5,
        left_zone_m: [-0.225, -0.075],
        right_zone_m: [0.075, 0.225],
        min_separation_m: 0.10,
    }
}

#[test]
fn each_hand_draws_in_its_zone_with_its_thumb_away_from_the_other_hand() {
    use stick_tool::{Hand, Solution};
    let tool = bimanual();
    tool.validate().unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = ToolConfig::new(
        DVec3::new(0.01, -0.02, 0.0),
        DVec3::new(deg(5.0), deg(-3.0), deg(4.0)),
    );
    let stick = tool.stick();
    for _ in 0..200 {
        let [left, right] = Hand::BOTH.map(|h| tool.hand(h).sample_grasp(&p, &mut rng));
        for (hand, g, zone) in [
            (Hand::Left, left, tool.left_zone_m),
            (Hand::Right, right, tool.right_zone_m),
        ] {
            let view = tool.hand(hand);
            assert!(view.position_error(&p, &g) < 1e-12);
            assert!(view.orientation_error(&p, &g) < 1e-12);
            assert!(view.allows(&p, &g), "{hand:?}");
            let t = stick.coordinate_of(&p, g.position);
            assert!(
                zone[0] - 1e-12 <= t && t <= zone[1] + 1e-12,
                "{hand:?} at {t}"
            );
        }
        assert_eq!(stick.solution_of(&p, &left), Solution::Left);
        assert_eq!(stick.solution_of(&p, &right), Solution::Right);
        // The zones keep every pair apart.
        assert!(tool.separation(&p, &left, &right) >= 0.15 - 1e-12);
        assert!(tool.separated(&p, &left, &right));
        // Swapped hands are on the wrong sides.
        assert!(tool.separation(&p, &right, &left) < 0.0);
        assert!(!tool.separated(&p, &right, &left));
    }
}

#[test]
fn a_hand_with_the_other_hands_thumb_is_not_allowed() {
    use stick_tool::{Hand, Solution};
    let tool = bimanual();
    let p = ToolConfig::NOMINAL;
    let stick = tool.stick();
    let left_view = tool.hand(Hand::Left);
    let inward = stick.grasp_at(&p, -0.1, Solution::Right);
    assert!(!left_view.allows(&p, &inward));
    assert!(left_view.allows(&p, &stick.grasp_at(&p, -0.1, Solution::Left)));
    // Position and axis errors do not depend on the thumb or the zone: anywhere on the stick.
    let elsewhere = stick.grasp_at(&p, 0.2, Solution::Right);
    assert!(left_view.position_error(&p, &elsewhere) < 1e-12);
    assert!(left_view.orientation_error(&p, &elsewhere) < 1e-12);
}

#[test]
fn bad_bimanual_sticks_are_errors_naming_the_field() {
    type Spoil = fn(&mut stick_tool::BimanualStick);
    let cases: [(&str, Spoil); 6] = [
        ("length_m", |t| t.length_m = 0.0),
        ("length_m", |t| t.length_m = f64::NAN),
        ("left_zone_m", |t| t.left_zone_m = [-0.3, -0.1]),
        ("right_zone_m", |t| t.right_zone_m = [0.2, 0.1]),
        ("min_separation_m", |t| t.min_separation_m = -1.0),
        // Zones 0.15 m apart cannot keep 0.2 m.
        ("right_zone_m", |t| t.min_separation_m = 0.2),
    ];
    for (field, spoil) in cases {
        let mut tool = bimanual();
        spoil(&mut tool);
        match tool.validate() {
            Err(stick_tool::ToolError::Invalid { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

#[test]
fn distance_beyond_ends_along_a_turned_stick() {
    let stick = Stick::paper();
    let p = ToolConfig::new(DVec3::new(0.1, -0.2, 0.05), DVec3::new(0.3, -0.4, 0.7));
    let axis = stick.axis(&p);
    let normal = axis.any_orthonormal_vector();
    // (coordinate along the stick, offset across it, expected distance beyond an end)
    for (t, across, beyond) in [
        (0.0, 0.0, 0.0),
        (0.5, 0.3, 0.0),
        (-0.5, 0.0, 0.0),
        (0.53, 0.1, 0.03),
        (-0.62, -0.2, 0.12),
    ] {
        let point = p.s + t * axis + across * normal;
        let d = stick.distance_beyond_ends(&p, point);
        assert!((d - beyond).abs() < 1e-12, "t = {t}: {d}");
    }
}
