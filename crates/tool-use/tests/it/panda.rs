//! The Franka Emika Panda preset: its URDF as shipped, its hand axes and families, and grasp
//! data on a stick in front of it.

use glam::DVec3;
use stick_tool::{GraspMorphology, Stick, ToolConfigRange};
use tool_use::data::{GraspDataConfig, generate};
use tool_use::{ArmDescription, Placement};

#[test]
fn the_panda_preset_loads_with_its_hand_and_families() {
    let arm = ArmDescription::preset("panda").unwrap();
    assert_eq!(arm.name(), "panda");
    assert_eq!(arm.dof(), 7);
    let names: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    assert_eq!(arm.chain().joint_names(), names.as_slice());
    assert_eq!(arm.families().names(), ["above", "below"]);
    // The rest (`ready`) pose: the fingers point straight down, the jaws' closing axis (hand y)
    // and the grasp axis (hand x) horizontal.
    let (_, pose) = arm.grasp_of(arm.rest_posture()).unwrap();
    assert!((pose.matrix3 * DVec3::Z).dot(DVec3::NEG_Z) > 0.999);
    assert!((pose.matrix3 * DVec3::X).z.abs() < 1e-9);
    assert_eq!(arm.family_of(arm.rest_posture()).unwrap(), Some(0));
    // Each family's typical posture classifies as that family.
    for f in 0..2 {
        assert_eq!(arm.family_of(arm.family_posture(f)).unwrap(), Some(f));
    }
}

#[test]
fn the_panda_reaches_a_stick_in_front_of_it_in_both_families() {
    let arm = ArmDescription::panda().unwrap();
    // A 0.4 m stick 0.5 m in front of the base, 0.3 m up, across (along +y), the tool's z up;
    // thumbs (the jaw named +x) by the paper's rule scaled to the length.
    let placement = Placement::through(DVec3::new(0.5, 0.0, 0.3), DVec3::Y, DVec3::Z).unwrap();
    let stick = Stick {
        length_m: 0.4,
        morphology: GraspMorphology {
            indifference_half_width_m: 0.1,
            ..GraspMorphology::paper()
        },
    };
    let range = ToolConfigRange {
        max_translation_m: 0.03,
        max_angle_rad: 10f64.to_radians(),
    };
    let cfg = GraspDataConfig {
        n_samples: 200,
        ..GraspDataConfig::standard(range, 4)
    };
    let (samples, stats) = generate(&arm, &stick, &placement, &cfg).unwrap();
    assert_eq!(samples.len(), 200);
    let mut per_family = [0usize; 2];
    for s in &samples {
        let (g, _) = arm.grasp_of(&s.q).unwrap();
        let want = placement.grasp_to_root(&s.grasp);
        assert!(g.position.distance(want.position) <= 1e-3 + 1e-12);
        assert!(g.axis.angle_between(want.axis) <= 1f64.to_radians() + 1e-9);
        assert!(arm.contains(&s.q));
        assert_eq!(arm.family_of(&s.q).unwrap(), Some(s.family));
        per_family[s.family] += 1;
    }
    assert!(per_family.iter().all(|&n| n > 0), "families {per_family:?}");
    eprintln!(
        "panda stick data: {per_family:?}, acceptance {}",
        stats.acceptance_rate
    );
}
