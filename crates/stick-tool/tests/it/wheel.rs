//! The steering wheel: its rim, tangents, morphology and errors.

use std::f64::consts::{FRAC_PI_2, PI};

use glam::DVec3;
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use stick_tool::{
    Grasp, RimAllowed, RimDirection, Tool, ToolConfig, ToolConfigRange, ToolError, Wheel,
    WheelMorphology, sample_dataset,
};

fn deg(x: f64) -> f64 {
    x.to_radians()
}

#[test]
fn d1_samples_lie_on_the_rim_with_a_tangent_axis_and_an_allowed_thumb() {
    let wheel = Wheel::standard();
    let range = ToolConfigRange {
        max_translation_m: 0.05,
        max_angle_rad: deg(30.0),
    };
    let d1 = sample_dataset(&wheel, &range, 500, &mut ChaCha8Rng::seed_from_u64(5));
    let mut forward = 0;
    for (p, g) in &d1 {
        // On the rim: at the radius from the centre, in the rim's plane (computed here from the
        // placed frame, not through the wheel's own error functions).
        let r = p.rotation();
        let v = g.position - p.s;
        assert!((v.length() - 0.18).abs() < 1e-12, "radius {}", v.length());
        assert!(v.dot(r.z_axis).abs() < 1e-12, "off the plane");
        // Tangent: a unit axis normal to the radius and to the wheel's axis.
        assert!((g.axis.length() - 1.0).abs() < 1e-12);
        assert!(g.axis.dot(v).abs() < 1e-12 && g.axis.dot(r.z_axis).abs() < 1e-12);
        assert!(wheel.position_error(p, g) < 1e-12);
        assert!(wheel.orientation_error(p, g) < 1e-12);
        assert!(wheel.allows(p, g));
        // Outside the indifference sectors the thumb points up (tool y) along the rim.
        let up = g.axis.dot(r.y_axis);
        let side = v.dot(r.x_axis) / 0.18;
        if side.abs() > deg(30.0).sin() + 1e-9 {
            assert!(up > 0.0, "thumb down at x = {side}");
        }
        forward += usize::from(wheel.direction_of(p, g) == RimDirection::Forward);
    }
    // Both directions occur, about half each (the morphology is symmetric).
    assert!((200..300).contains(&forward), "forward {forward} of 500");
}

#[test]
fn morphology_sides_and_sectors() {
    let m = WheelMorphology::default();
    // 3 o'clock: the tangent points up, so forward; 9 o'clock: backward.
    assert_eq!(m.allowed_at(0.0), RimAllowed::Only(RimDirection::Forward));
    assert_eq!(m.allowed_at(PI), RimAllowed::Only(RimDirection::Backward));
    // Top and bottom, and just inside the sectors (30 deg from the vertical).
    for phi in [
        FRAC_PI_2,
        -FRAC_PI_2,
        deg(61.0),
        deg(119.0),
        deg(-61.0),
        deg(-119.0),
    ] {
        assert_eq!(m.allowed_at(phi), RimAllowed::Both, "phi {phi}");
    }
    assert_eq!(
        m.allowed_at(deg(59.0)),
        RimAllowed::Only(RimDirection::Forward)
    );
    assert_eq!(
        m.allowed_at(deg(121.0)),
        RimAllowed::Only(RimDirection::Backward)
    );
    // At 3 o'clock a thumb pointing down is refused, pointing up accepted.
    let wheel = Wheel::standard();
    let p = ToolConfig::NOMINAL;
    let at3 = DVec3::new(0.18, 0.0, 0.0);
    assert!(wheel.allows(&p, &Grasp::new(at3, DVec3::Y)));
    assert!(!wheel.allows(&p, &Grasp::new(at3, DVec3::NEG_Y)));
}

#[test]
fn errors_are_distances_and_angles_to_the_nearest_rim_point() {
    let wheel = Wheel::standard();
    // Turned and moved: the wheel's axis along x, centre at (0.1, 0, 0.2).
    let p = ToolConfig::new(DVec3::new(0.1, 0.0, 0.2), DVec3::new(0.0, FRAC_PI_2, 0.0));
    assert!(wheel.axis(&p).distance(DVec3::X) < 1e-15);
    let rim = wheel.rim_point(&p, deg(40.0));
    let t = wheel.tangent(&p, deg(40.0));
    let radial = (rim - p.s).normalize();
    // 3 cm outward and 4 cm along the axis: 5 cm from the rim.
    let hand = rim + 0.03 * radial + 0.04 * wheel.axis(&p);
    let g = Grasp::new(hand, t);
    assert!((wheel.position_error(&p, &g) - 0.05).abs() < 1e-12);
    assert!(wheel.orientation_error(&p, &g) < 1e-12);
    // The axis tilted 20 deg toward the radius; the thumb's sign does not count.
    let tilted = (deg(20.0).cos() * t + deg(20.0).sin() * radial) * 2.0;
    for axis in [tilted, -tilted] {
        let e = wheel.orientation_error(&p, &Grasp::new(rim, axis));
        assert!((e - deg(20.0)).abs() < 1e-12, "{e}");
    }
    assert_eq!(
        wheel.orientation_error(&p, &Grasp::new(rim, DVec3::ZERO)),
        FRAC_PI_2
    );
    // The centre is r from every rim point.
    let centre = Grasp::new(p.s, t);
    assert!((wheel.position_error(&p, &centre) - 0.18).abs() < 1e-12);
}

#[test]
fn outline_is_the_closed_rim() {
    let wheel = Wheel::standard();
    let p = ToolConfig::new(DVec3::new(0.0, 0.1, 0.0), DVec3::new(0.2, 0.0, 0.0));
    let o = wheel.outline(&p);
    assert_eq!(o.len(), 73);
    assert!(o[0].distance(o[72]) < 1e-12);
    for v in &o {
        assert!(((*v - p.s).length() - 0.18).abs() < 1e-12);
    }
}

#[test]
fn invalid_wheels_are_refused() {
    for (radius_m, w) in [(0.0, 0.3), (f64::NAN, 0.3), (0.18, -0.1), (0.18, 2.0)] {
        let wheel = Wheel {
            radius_m,
            morphology: WheelMorphology {
                indifference_half_angle_rad: w,
            },
        };
        assert!(matches!(wheel.validate(), Err(ToolError::Invalid { .. })));
    }
    assert!(Wheel::standard().validate().is_ok());
    // A config file may omit the morphology (the default sectors).
    let w: Wheel = serde_json::from_str(r#"{"radius_m": 0.2}"#).unwrap();
    assert_eq!(w.morphology, WheelMorphology::default());
}

proptest! {
    #[test]
    fn grasps_built_on_the_rim_are_valid_where_allowed(
        phi in -PI..PI,
        roll in -1.0..1.0f64,
        yaw in -1.0..1.0f64,
    ) {
        let wheel = Wheel::standard();
        let p = ToolConfig::new(DVec3::new(0.01, -0.02, 0.03), DVec3::new(roll, 0.2, yaw));
        for dir in [RimDirection::Forward, RimDirection::Backward] {
            let g = wheel.grasp_at(&p, phi, dir);
            prop_assert!(wheel.position_error(&p, &g) < 1e-12);
            prop_assert!(wheel.orientation_error(&p, &g) < 1e-9);
            prop_assert_eq!(wheel.direction_of(&p, &g), dir);
            let allowed = match wheel.morphology.allowed_at(phi) {
                RimAllowed::Both => true,
                RimAllowed::Only(d) => d == dir,
            };
            prop_assert_eq!(wheel.allows(&p, &g), allowed);
        }
    }
}

/// `nearest_grasp` lands where every tool's error functions are 0 and its morphology holds, and
/// leaves a valid grasp where it is: for the stick, the wheel and one hand of the bimanual stick.
fn nearest_grasp_is_a_valid_projection<T: Tool>(tool: &T, config: &ToolConfig, grasp: &Grasp) {
    let g = tool.nearest_grasp(config, grasp);
    assert!(tool.position_error(config, &g) < 1e-12);
    assert!(tool.orientation_error(config, &g) < 1e-9);
    assert!(tool.allows(config, &g));
    assert!((g.axis.length() - 1.0).abs() < 1e-12);
    let again = tool.nearest_grasp(config, &g);
    assert!(again.position.distance(g.position) < 1e-12);
    assert!(again.axis.distance(g.axis) < 1e-12);
    // No valid grasp at the same point has an axis nearer to the asked one.
    let flipped = Grasp::new(g.position, -g.axis);
    if tool.allows(config, &flipped) {
        assert!(g.axis.dot(grasp.axis) >= flipped.axis.dot(grasp.axis));
    }
}

proptest! {
    #[test]
    fn nearest_grasp_projects_onto_valid_grasps(
        s in prop::array::uniform3(-0.05f64..0.05),
        theta in prop::array::uniform3(-0.5f64..0.5),
        pos in prop::array::uniform3(-0.6f64..0.6),
        axis in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let axis = DVec3::from(axis);
        prop_assume!(axis.length() > 1e-3);
        let config = ToolConfig::new(DVec3::from(s), DVec3::from(theta));
        let grasp = Grasp::new(DVec3::from(pos), axis.normalize());
        nearest_grasp_is_a_valid_projection(&Wheel::standard(), &config, &grasp);
        nearest_grasp_is_a_valid_projection(&stick_tool::Stick::paper(), &config, &grasp);
        let bimanual = stick_tool::BimanualStick {
            length_m: 0.6,
            left_zone_m: [-0.3, -0.1],
            right_zone_m: [0.1, 0.3],
            min_separation_m: 0.1,
        };
        for hand in [stick_tool::Hand::Left, stick_tool::Hand::Right] {
            nearest_grasp_is_a_valid_projection(&bimanual.hand(hand), &config, &grasp);
        }
    }
}
