//! API tests of `tool-use`: a small non-iCub arm built for the tests, end to end, and the
//! typed errors of bad input.

mod arm_files;
mod bimanual;
mod corners;
mod families;
mod grasp_command;
mod grasp_verdict;
mod panda;
mod pipeline;
mod tools;

use glam::DVec3;
use icub_kinematics::{Chain, LinearConstraints};
use state_prediction::{ApproachFamily, SpConfig, Variance};
use stick_tool::{GraspMorphology, Stick, ToolConfigRange};
use tool_use::data::{GraspDataConfig, generate};
use tool_use::trials::{GraspTrialConfig, GraspTrialSummary, StartPostures, run_grasp_trials};
use tool_use::{
    ArmDescription, CoupledConfig, CoupledModel, FamilyClassifier, FineIkConfig, HandAxes,
    Placement, ToolUseError,
};

/// A 5-joint arm written for the tests: base yaw, shoulder pitch, elbow pitch, wrist pitch,
/// wrist roll; links 0.3, 0.25 and 0.08 m; the tool frame's y axis is the grasp axis, its x
/// axis the finger direction.
const TEST_ARM: &str = r#"<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  <link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="l5"/>
  <link name="hand"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="l4"/><child link="l5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="1" velocity="1"/>
  </joint>
  <joint name="tip" type="fixed">
    <parent link="l5"/><child link="hand"/>
    <origin xyz="0 0 0.08" rpy="0 1.5707963267948966 0"/>
  </joint>
</robot>"#;

fn chain() -> Chain {
    Chain::from_urdf_str(TEST_ARM, "base", "hand").unwrap()
}

fn hand() -> HandAxes {
    HandAxes {
        grasp_axis: DVec3::Y,
        point_axis: DVec3::X,
    }
}

fn test_arm() -> ArmDescription {
    ArmDescription::new("test-arm", chain(), hand(), vec![0.0, 0.3, 1.2, 0.6, 0.0])
        .unwrap()
        .with_families(
            FamilyClassifier::JointSign {
                joint: 2,
                threshold_rad: 0.0,
                names: ["elbow-up".into(), "elbow-down".into()],
            },
            vec![
                vec![0.0, 0.3, 1.2, 0.6, 0.0],
                vec![0.0, 1.2, -1.2, 1.0, 0.0],
            ],
        )
        .unwrap()
}

/// A short horizontal stick in front of the test arm.
fn placement() -> Placement {
    Placement::through(DVec3::new(0.35, 0.0, 0.35), DVec3::Y, DVec3::Z).unwrap()
}

fn stick() -> Stick {
    Stick {
        length_m: 0.2,
        morphology: GraspMorphology {
            indifference_half_width_m: 0.1,
            ..GraspMorphology::paper()
        },
    }
}

fn small_sp(n_hidden: usize, unit: bool) -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    if unit {
        sp = sp.with_unit_block(3..6);
    }
    sp.elm = sp.elm.with_n_hidden(n_hidden).with_input_weight_scale(0.2);
    sp
}

/// The IK ELM as the iCub preset: the paper's local sequences plus 3 wide ones.
fn ik_sp() -> SpConfig {
    let mut sp = small_sp(1000, false);
    sp.n_sequences = 10;
    sp.perturbation.wide = Some(state_prediction::WideMixture {
        n_sequences: 3,
        variance: Variance::Isotropic(0.3),
    });
    sp
}

#[test]
fn a_second_arm_needs_no_code_change_and_grasps_the_stick() {
    // One solution family (the elbow-up branch the rest posture seeds).
    let arm =
        ArmDescription::new("test-arm", chain(), hand(), vec![0.0, 0.3, 1.2, 0.6, 0.0]).unwrap();
    let range = ToolConfigRange {
        max_translation_m: 0.02,
        max_angle_rad: 5f64.to_radians(),
    };
    let data_cfg = GraspDataConfig::standard(range, 3);
    let (samples, stats) = generate(&arm, &stick(), &placement(), &data_cfg).unwrap();
    assert_eq!(samples.len(), 1000);
    assert!(stats.acceptance_rate > 0.0);
    // Every sample is a reached grasp of the arm: FK of q is on the stick, axis along it.
    for s in &samples {
        let (g, _) = arm.grasp_of(&s.q).unwrap();
        let want = placement().grasp_to_root(&s.grasp);
        assert!(g.position.distance(want.position) <= 1e-3 + 1e-12);
        assert!(g.axis.angle_between(want.axis) <= 1f64.to_radians() + 1e-9);
        assert!(arm.contains(&s.q));
        assert_eq!(arm.family_of(&s.q).unwrap(), Some(s.family));
    }
    let (rest, _) = arm.grasp_of(arm.rest_posture()).unwrap();
    let rest_e = placement().grasp_to_tool(&rest);
    let tool_approach = ApproachFamily {
        starts: vec![rest_e.to_array().to_vec()],
        n_sequences: 3,
        n_steps: 10,
        weight: 0.1,
        variance: Variance::Isotropic(0.003),
        unit_blocks: std::iter::once(3..6).collect(),
    };
    let ik_approach = ApproachFamily {
        starts: vec![arm.rest_posture().to_vec()],
        n_sequences: 3,
        n_steps: 10,
        weight: 0.1,
        variance: Variance::Isotropic(0.01),
        unit_blocks: vec![],
    };
    let tool_net = tool_use::coupled::train_tool_net(
        &small_sp(1000, true),
        &[&tool_approach],
        &samples.iter().map(|s| s.p()).collect::<Vec<_>>(),
        &samples.iter().map(|s| s.e_tool()).collect::<Vec<_>>(),
        1,
    )
    .unwrap();
    let ik_net = tool_use::coupled::train_ik_net(
        &ik_sp(),
        &[&ik_approach],
        &samples.iter().map(|s| s.e_root()).collect::<Vec<_>>(),
        &samples.iter().map(|s| s.q.clone()).collect::<Vec<_>>(),
        1,
    )
    .unwrap();
    let model = CoupledModel::new(
        tool_net,
        ik_net,
        placement(),
        CoupledConfig::standard(),
        &arm,
    )
    .unwrap()
    .with_tool_outline(stick_tool::Tool::outline(
        &stick(),
        &stick_tool::ToolConfig::NOMINAL,
    ));
    let mut cfg = GraspTrialConfig::standard(range, 5);
    cfg.n_trials = 30;
    let trials = run_grasp_trials(&model, &arm, &stick(), &cfg, &StartPostures::Rest).unwrap();
    let summary = GraspTrialSummary::of(&trials);
    // Judged through FK only: the hand ends on the stick.
    assert!(summary.median_position_cm < 1.0, "{summary:#?}");
    assert!(summary.success_rate_all >= 0.8, "{summary:#?}");
    for t in &trials {
        let (g, _) = arm.grasp_of(&t.q).unwrap();
        assert_eq!(g.position.to_array(), t.hand.position);
        assert!(arm.contains(&t.q), "the joint box holds: {:?}", t.q);
    }
    // The model file round-trips, bit for bit in its answers.
    let path = std::env::temp_dir().join(format!("tool-use-test-{}.json", std::process::id()));
    model.save(&arm, &path).unwrap();
    let back = CoupledModel::load(&arm, &path).unwrap();
    let a = model
        .grasp(&arm, &[0.01, 0.0, 0.0, 0.0, 0.05, 0.0], arm.rest_posture())
        .unwrap();
    let b = back
        .grasp(&arm, &[0.01, 0.0, 0.0, 0.0, 0.05, 0.0], arm.rest_posture())
        .unwrap();
    assert_eq!(a, b);
    assert_eq!(back.tool_outline, model.tool_outline);
    // ... but not for another arm.
    let other =
        ArmDescription::new("other-arm", chain(), hand(), arm.rest_posture().to_vec()).unwrap();
    assert!(matches!(
        CoupledModel::load(&other, &path),
        Err(ToolUseError::ModelFile { .. })
    ));
    std::fs::remove_file(&path).unwrap();

    // A fine IK stage: it settles from where Eq. 7-8 left the posture, inside the joint box,
    // never further than its trust radius, and brings the hand (FK) closer to the grasp the
    // tool ELM chose.
    let fine_cfg = FineIkConfig {
        net: small_sp(1000, false),
        ..FineIkConfig::standard()
    };
    let hands: Vec<Vec<f64>> = samples.iter().map(|s| s.e_root()).collect();
    let postures: Vec<Vec<f64>> = samples.iter().map(|s| s.q.clone()).collect();
    let fine = tool_use::coupled::train_fine_ik(&fine_cfg, &hands, &postures, 1).unwrap();
    let refined = model.clone().with_fine_ik(fine.clone()).unwrap();
    let fine_trials =
        run_grasp_trials(&refined, &arm, &stick(), &cfg, &StartPostures::Rest).unwrap();
    let to_target = |t: &tool_use::trials::GraspTrial| {
        let (g, _) = arm.grasp_of(&t.q).unwrap();
        g.position.distance(DVec3::from_slice(&t.target[..3]))
    };
    for (coarse, t) in trials.iter().zip(&fine_trials) {
        let r = t.refinement.expect("every trial runs the fine stage");
        let moved = coarse
            .q
            .iter()
            .zip(&t.q)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        assert!(moved <= fine_cfg.run.trust_radius + 1e-12, "{moved}");
        if !r.kept {
            assert_eq!(t.q, coarse.q, "a fine run beyond the radius is undone");
        }
        assert!(arm.contains(&t.q), "the joint box holds: {:?}", t.q);
    }
    let median = |v: Vec<f64>| tool_use::trials::median(&v);
    let before = median(trials.iter().map(to_target).collect());
    let after = median(fine_trials.iter().map(to_target).collect());
    assert!(
        after < before,
        "median hand-to-target {after} m, before {before} m"
    );
    assert!(
        GraspTrialSummary::of(&fine_trials)
            .refinement_kept_rate
            .unwrap()
            > 0.5
    );
    // Its file keeps the fine stage; a file without one (and every file written before it
    // existed) loads without.
    let text = refined.to_json(arm.name(), &path).unwrap();
    let back = CoupledModel::from_json(&arm, &text).unwrap();
    let pose = [0.01, 0.0, 0.0, 0.0, 0.05, 0.0];
    assert_eq!(
        back.grasp(&arm, &pose, arm.rest_posture()).unwrap(),
        refined.grasp(&arm, &pose, arm.rest_posture()).unwrap()
    );
    assert_eq!(back.fine_ik.as_ref().map(|f| &f.run), Some(&fine_cfg.run));
    let plain = model.to_json(arm.name(), &path).unwrap();
    assert!(!plain.contains("fine_ik"));
    assert!(
        CoupledModel::from_json(&arm, &plain)
            .unwrap()
            .fine_ik
            .is_none()
    );
    // A fine net of another shape, or a bad run, is a config error.
    let wrong = tool_use::FineIk {
        net: model.tool_net.clone(),
        run: fine.run.clone(),
    };
    assert!(matches!(
        model.clone().with_fine_ik(wrong),
        Err(ToolUseError::Config { .. })
    ));
    let mut unbounded = fine.clone();
    unbounded.run.trust_radius = f64::INFINITY;
    assert!(matches!(
        model.clone().with_fine_ik(unbounded),
        Err(ToolUseError::Config { .. })
    ));
    // ... and one put into the public field by hand is caught before it runs.
    let mut swapped = refined.clone();
    swapped.fine_ik.as_mut().unwrap().net = model.tool_net.clone();
    assert!(matches!(
        swapped.grasp(&arm, &pose, arm.rest_posture()),
        Err(ToolUseError::Config { .. })
    ));
    // A radius below any move undoes every fine run: the posture Eq. 7-8 left stands.
    let mut tight = fine.clone();
    tight.run.trust_radius = 1e-12;
    let tight = model.clone().with_fine_ik(tight).unwrap();
    for t in trials.iter().take(10) {
        let out = tight.grasp(&arm, &t.tool_pose, &t.q0).unwrap();
        assert!(!out.refinement.unwrap().kept);
        assert_eq!(out.q, t.q);
    }
    // Files: version 1 without a fine stage (older builds read them), 2 with one; a newer
    // version is refused.
    assert!(plain.contains("\"version\":1") && text.contains("\"version\":2"));
    let newer = text.replace("\"version\":2", "\"version\":3");
    assert!(matches!(
        CoupledModel::from_json(&arm, &newer),
        Err(ToolUseError::ModelFile { .. })
    ));
    let mut no_steps = fine;
    no_steps.run.max_steps = 0;
    assert!(matches!(
        model.clone().with_fine_ik(no_steps),
        Err(ToolUseError::Config { .. })
    ));

    // Bad input is a typed error, not a panic.
    let bad_pose = [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    assert!(matches!(
        model.grasp(&arm, &bad_pose, arm.rest_posture()),
        Err(ToolUseError::Input { .. })
    ));
    assert!(matches!(
        model.grasp(&arm, &[0.0; 5], arm.rest_posture()),
        Err(ToolUseError::Input { .. })
    ));
    assert!(matches!(
        model.grasp(&arm, &[0.0; 6], &[0.0; 4]),
        Err(ToolUseError::Input { .. })
    ));
    assert!(matches!(
        CoupledModel::new(
            model.ik_net.clone(),
            model.ik_net.clone(),
            placement(),
            CoupledConfig::standard(),
            &arm
        ),
        Err(ToolUseError::Config { .. })
    ));
}

#[test]
fn a_stick_out_of_reach_is_a_generation_error() {
    let arm = test_arm();
    let far = Placement::through(DVec3::new(3.0, 0.0, 0.3), DVec3::Y, DVec3::Z).unwrap();
    let mut cfg = GraspDataConfig::standard(ToolConfigRange::paper(), 1);
    cfg.n_samples = 2;
    cfg.max_draws_per_sample = 5;
    assert!(matches!(
        generate(&arm, &stick(), &far, &cfg),
        Err(ToolUseError::Generation { .. })
    ));
}

#[test]
fn arm_descriptions_that_do_not_match_their_chain_are_rejected() {
    let rest = vec![0.0, 0.3, 1.2, 0.6, 0.0];
    let check = |r: Result<ArmDescription, ToolUseError>, field: &str| match r {
        Err(ToolUseError::Arm { field: f, .. }) => assert!(f.contains(field), "{f} vs {field}"),
        other => panic!("{field}: expected an arm error, got {other:?}"),
    };
    let axes = |g: DVec3, p: DVec3| HandAxes {
        grasp_axis: g,
        point_axis: p,
    };
    check(
        ArmDescription::new("a", chain(), axes(DVec3::ZERO, DVec3::X), rest.clone()),
        "grasp_axis",
    );
    check(
        ArmDescription::new(
            "a",
            chain(),
            axes(DVec3::Y, DVec3::splat(f64::NAN)),
            rest.clone(),
        ),
        "point_axis",
    );
    check(
        ArmDescription::new(
            "a",
            chain(),
            axes(DVec3::Y, DVec3::new(1.0, 1.0, 0.0)),
            rest.clone(),
        ),
        "point_axis",
    );
    check(
        ArmDescription::new("a", chain(), hand(), vec![0.0; 3]),
        "rest_posture",
    );
    check(
        ArmDescription::new("a", chain(), hand(), vec![9.0, 0.0, 0.0, 0.0, 0.0]),
        "rest_posture",
    );
    let arm = || ArmDescription::new("a", chain(), hand(), rest.clone()).unwrap();
    check(
        arm().with_constraints(LinearConstraints::new().with_row(vec![1.0; 3], 0.0)),
        "constraints",
    );
    // A constraint the rest posture violates.
    check(
        arm().with_constraints(
            LinearConstraints::new().with_row(vec![0.0, 0.0, 1.0, 0.0, 0.0], 0.5),
        ),
        "rest_posture",
    );
    check(
        arm().with_families(
            FamilyClassifier::JointSign {
                joint: 7,
                threshold_rad: 0.0,
                names: ["a".into(), "b".into()],
            },
            vec![rest.clone(), rest.clone()],
        ),
        "families.joint",
    );
    check(
        arm().with_families(
            FamilyClassifier::JointSign {
                joint: 2,
                threshold_rad: 0.0,
                names: ["a".into(), "b".into()],
            },
            vec![rest.clone()],
        ),
        "family_postures",
    );
    // A posture that is not of its family.
    check(
        arm().with_families(
            FamilyClassifier::JointSign {
                joint: 2,
                threshold_rad: 0.0,
                names: ["a".into(), "b".into()],
            },
            vec![rest.clone(), rest.clone()],
        ),
        "family_postures[1]",
    );
}

#[test]
fn the_icub_presets_hold_together() {
    use icub_kinematics::icub::{Side, Torso};
    let mut names = Vec::new();
    for (side, torso) in Side::BOTH
        .into_iter()
        .flat_map(|side| [(side, Torso::Blocked), (side, Torso::Free)])
    {
        let arm = ArmDescription::icub_v2(side, torso).unwrap();
        assert_eq!(arm.dof(), side.joints(torso).len());
        names.push(arm.name().to_owned());
        assert!(arm.contains(arm.rest_posture()));
        for f in 0..2 {
            assert_eq!(arm.family_of(arm.family_posture(f)).unwrap(), Some(f));
        }
        let mut rng = tool_use::coupled::rng_for(1, 9);
        for _ in 0..50 {
            let q = arm.random_posture(&mut rng, 1000).unwrap();
            assert!(arm.contains(&q));
        }
    }
    assert_eq!(
        names,
        [
            "icub-left",
            "icub-left-torso",
            "icub-right",
            "icub-right-torso"
        ]
    );
    let (left, general) = (
        ArmDescription::icub_left_v2().unwrap(),
        ArmDescription::icub_v2(Side::Left, Torso::Blocked).unwrap(),
    );
    assert_eq!(left.name(), general.name());
    assert_eq!(left.rest_posture(), general.rest_posture());
}

#[test]
fn grasp_orientation_generalises_the_icub_construction_bit_for_bit() {
    use icub_kinematics::icub;
    let arm = ArmDescription::icub_left_v2().unwrap();
    assert_eq!(arm.body_frame(), Some(tool_use::BodyFrame::icub()));
    let mut rng = tool_use::coupled::rng_for(3, 0);
    use tool_use::rand::RngExt;
    for _ in 0..200 {
        let d = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let psi = rng.random_range(-1.5..1.5);
        let ours = arm.grasp_orientation(d, psi).unwrap();
        let theirs = icub::grasp_orientation_with_psi(d, psi).unwrap();
        assert_eq!(ours.to_cols_array(), theirs.to_cols_array());
    }
    for bad in [DVec3::ZERO, DVec3::Z, DVec3::new(1.0, 0.0, 1.0)] {
        assert!(matches!(
            arm.grasp_orientation(bad, 0.3),
            Err(ToolUseError::Input { .. })
        ));
        assert!(icub::grasp_orientation_with_psi(bad, 0.3).is_err());
    }
}

#[test]
fn grasp_orientation_follows_the_hand_axes_and_needs_a_body_frame() {
    // A hand whose grasp axis is the tip z and whose point axis is the tip -x.
    let hand = HandAxes {
        grasp_axis: DVec3::Z,
        point_axis: DVec3::NEG_X,
    };
    let arm = ArmDescription::new("a", chain(), hand, vec![0.0, 0.3, 1.2, 0.6, 0.0]).unwrap();
    let err = arm.grasp_orientation(DVec3::Y, 0.2).unwrap_err();
    assert!(
        matches!(err, ToolUseError::Arm { ref field, .. } if field == "body_frame"),
        "{err}"
    );
    // Up is +z, the front is +x.
    let body = tool_use::BodyFrame {
        up: DVec3::Z,
        front: DVec3::X,
    };
    let arm = arm.with_body_frame(body).unwrap();
    let psi = 0.4;
    let d = DVec3::new(0.2, 1.0, 0.1).normalize();
    let r = arm.grasp_orientation(d, psi).unwrap();
    assert!((r * hand.grasp_axis).distance(d) < 1e-12);
    let a = r * hand.point_axis;
    assert!(a.dot(d).abs() < 1e-12);
    assert!(a.x > 0.0, "the point axis faces the front: {a}");
    assert!((a.z.asin() - psi).abs() < 0.2, "tilted up: {a}");
    // A proper rotation.
    assert!((r.determinant() - 1.0).abs() < 1e-12);
    assert!((r * r.transpose()).abs_diff_eq(glam::DMat3::IDENTITY, 1e-12));
    // Non-orthogonal body directions are rejected.
    let skew = tool_use::BodyFrame {
        up: DVec3::Z,
        front: DVec3::new(1.0, 0.0, 1.0),
    };
    assert!(arm.with_body_frame(skew).is_err());
}
