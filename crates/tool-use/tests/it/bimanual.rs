//! Both iCub arms on one stick: data, the bimanual model, its file, its trials and the typed
//! errors of bad input. Small nets on few samples: these tests check the wiring and the
//! judging through FK; the accuracy is measured by `cargo xtask reproduce`.

use glam::DVec3;
use state_prediction::SpConfig;
use stick_tool::{BimanualStick, Hand, Tool, ToolConfig, ToolConfigRange};
use tool_use::bimanual::{
    AXIS_BLOCKS, BimanualArms, BimanualModel, BimanualSummary, generate, run_trials, train_ik_net,
    train_tool_net,
};
use tool_use::data::GraspDataConfig;
use tool_use::trials::{GraspTrialConfig, StartPostures};
use tool_use::{CoupledConfig, Placement, ToolUseError};

fn placement() -> Placement {
    Placement::through(DVec3::new(-0.35, 0.0, 0.175), DVec3::Y, DVec3::Z).unwrap()
}

fn tool() -> BimanualStick {
    BimanualStick {
        length_m: 0.5,
        left_zone_m: [-0.2, -0.1],
        right_zone_m: [0.1, 0.2],
        min_separation_m: 0.1,
    }
}

fn range() -> ToolConfigRange {
    ToolConfigRange {
        max_translation_m: 0.01,
        max_angle_rad: 3f64.to_radians(),
    }
}

fn sp(n_hidden: usize) -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(n_hidden).with_input_weight_scale(0.2);
    sp
}

/// Data and a small model (the same for every test that calls it).
fn small_model() -> (
    BimanualArms,
    Vec<tool_use::bimanual::BimanualSample>,
    BimanualModel,
) {
    let arms = BimanualArms::icub_v2().unwrap();
    let mut cfg = GraspDataConfig::standard(range(), 5);
    cfg.n_samples = 80;
    let (samples, stats) = generate(&arms, &tool(), &placement(), &cfg).unwrap();
    assert_eq!(samples.len(), 80);
    assert_eq!(stats.kept_by_hand[1], 80, "every kept draw has both hands");
    let mut tool_sp = sp(120);
    for b in AXIS_BLOCKS {
        tool_sp = tool_sp.with_unit_block(b);
    }
    let tool_net = train_tool_net(&tool_sp, &[], &samples, 1).unwrap();
    let ik = Hand::BOTH.map(|h| train_ik_net(&sp(150), &[], &samples, h, 1).unwrap());
    let model = BimanualModel::new(tool_net, ik, placement(), CoupledConfig::standard(), &arms)
        .unwrap()
        .with_tool_outline(tool().hand(Hand::Left).outline(&ToolConfig::NOMINAL));
    (arms, samples, model)
}

#[test]
fn every_sample_puts_both_hands_on_the_stick_with_their_thumbs_apart() {
    let arms = BimanualArms::icub_v2().unwrap();
    assert_eq!(arms.dof(), 14);
    assert_eq!(arms.name(), "icub-left+icub-right");
    let mut cfg = GraspDataConfig::standard(range(), 5);
    cfg.n_samples = 30;
    let (samples, _) = generate(&arms, &tool(), &placement(), &cfg).unwrap();
    let (again, _) = generate(&arms, &tool(), &placement(), &cfg).unwrap();
    assert_eq!(samples, again, "the same seed gives the same data");
    let t = tool();
    for s in &samples {
        let p = &s.tool_pose;
        let mut held = Vec::new();
        for hand in Hand::BOTH {
            let h = &s.hands[hand.index()];
            // Judged through FK of the stored posture, in the nominal tool frame.
            let (g, _) = arms.arm(hand).grasp_of(&h.q).unwrap();
            let g = placement().grasp_to_tool(&stick_tool::Grasp::new(g.position, g.axis));
            let view = t.hand(hand);
            assert!(view.position_error(p, &g) <= cfg.position_tolerance_m + 1e-12);
            assert!(view.orientation_error(p, &g) <= cfg.axis_tolerance_rad + 1e-12);
            assert!(view.allows(p, &g), "{hand:?}");
            assert!(arms.arm(hand).contains(&h.q));
            held.push(g);
        }
        assert!(t.separated(p, &held[0], &held[1]));
        assert_eq!(s.e_tool().len(), 12);
    }
}

#[test]
fn the_bimanual_model_returns_both_arms_inside_their_limits_and_round_trips_its_file() {
    let (arms, samples, model) = small_model();
    let q0 = arms.rest_posture();
    let out = model.grasp(&arms, &[0.0; 6], &q0).unwrap();
    assert_eq!(out.q.len(), 14);
    assert_eq!(out.hands[0].q, out.q[..7]);
    assert_eq!(out.hands[1].q, out.q[7..]);
    for hand in Hand::BOTH {
        assert!(arms.arm(hand).contains(arms.part(hand, &out.q)));
        let axis = out.hands[hand.index()].grasp_tool.axis;
        assert!(
            (axis.length() - 1.0).abs() < 1e-9,
            "grasp axis on the sphere"
        );
    }
    // The file gives the same model, bit for bit.
    let dir = std::env::temp_dir().join(format!("tool-use-bimanual-{}", std::process::id()));
    let path = dir.join("bimanual.json");
    model.save(&arms, &path).unwrap();
    let back = BimanualModel::load(&arms, &path).unwrap();
    let q_start = [samples[3].hands[0].q.clone(), samples[3].hands[1].q.clone()].concat();
    assert_eq!(
        back.grasp(&arms, &[0.005, 0.0, 0.0, 0.0, 0.02, 0.0], &q_start)
            .unwrap(),
        model
            .grasp(&arms, &[0.005, 0.0, 0.0, 0.0, 0.02, 0.0], &q_start)
            .unwrap()
    );
    // A model file is tied to its arms.
    let swapped = BimanualArms {
        left: arms.right.clone(),
        right: arms.left.clone(),
    };
    assert!(matches!(
        BimanualModel::load(&swapped, &path),
        Err(ToolUseError::ModelFile { .. })
    ));
    std::fs::write(dir.join("one_arm.json"), "{\"arm\": \"icub-left\"}").unwrap();
    assert!(matches!(
        BimanualModel::load(&arms, &dir.join("one_arm.json")),
        Err(ToolUseError::ModelFile { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn trials_judge_each_hand_through_fk_and_the_summary_counts_them() {
    let (arms, _, model) = small_model();
    let mut cfg = GraspTrialConfig::standard(range(), 9);
    cfg.n_trials = 12;
    cfg.oracle.solver.max_restarts = 2;
    let trials = run_trials(&model, &arms, &tool(), &cfg, &StartPostures::Rest).unwrap();
    assert_eq!(trials.len(), 12);
    for t in &trials {
        for (hand, h) in [(Hand::Left, &t.left), (Hand::Right, &t.right)] {
            assert_eq!(h.q0, arms.part(hand, &arms.rest_posture()));
            // The hand fields are FK of the returned joint angles.
            let (g, _) = arms.arm(hand).grasp_of(&h.q).unwrap();
            assert!((DVec3::from(h.hand.position) - g.position).length() < 1e-12);
            assert_eq!(h.position_cm, h.hand.position_cm);
            assert_eq!(
                h.success,
                h.position_cm <= 1.0 && h.axis_deg <= 5.0,
                "{hand:?}"
            );
        }
        assert_eq!(
            t.success,
            t.left.success
                && t.right.success
                && t.left.hand.thumb_allowed
                && t.right.hand.thumb_allowed
                && t.separated
        );
        assert_eq!(t.separated, t.separation_cm >= 10.0);
        assert_eq!(
            t.oracle_reached_both,
            t.left.oracle.reached && t.right.oracle.reached
        );
    }
    let s = BimanualSummary::of(&trials);
    assert_eq!(s.n_trials, 12);
    assert_eq!(
        s.oracle_reached_both,
        trials.iter().filter(|t| t.oracle_reached_both).count()
    );
    assert_eq!(s.left.n_trials, 12);
    let json = serde_json::to_value(&trials[0]).unwrap();
    for key in ["left", "right", "separation_cm", "separated", "success"] {
        assert!(json.get(key).is_some(), "{key}");
    }
    for key in [
        "q",
        "q0",
        "position_cm",
        "axis_deg",
        "oracle",
        "hand",
        "target",
    ] {
        assert!(json["left"].get(key).is_some(), "left.{key}");
    }
}

#[test]
fn bad_bimanual_input_is_a_typed_error() {
    let (arms, _, model) = small_model();
    let rest = arms.rest_posture();
    let mut nan_q = rest.clone();
    nan_q[9] = f64::NAN;
    let cases: [(&str, Vec<f64>, Vec<f64>); 5] = [
        ("q0 of 13 angles", vec![0.0; 6], rest[..13].to_vec()),
        (
            "q0 of 15 angles",
            vec![0.0; 6],
            [rest.as_slice(), &[0.0]].concat(),
        ),
        ("q0 with NaN in the right arm", vec![0.0; 6], nan_q),
        (
            "tool pose with NaN",
            vec![0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
            rest.clone(),
        ),
        ("tool pose of 5 numbers", vec![0.0; 5], rest.clone()),
    ];
    for (name, p, q0) in cases {
        match model.grasp(&arms, &p, &q0) {
            Err(ToolUseError::Input { .. }) => {}
            other => panic!("{name}: {other:?}"),
        }
    }
    // Nets that do not fit the arms.
    let one_hand_net = train_ik_net(&sp(20), &[], &small_samples(&arms), Hand::Left, 1).unwrap();
    assert!(matches!(
        BimanualModel::new(
            one_hand_net.clone(),
            [one_hand_net.clone(), one_hand_net],
            placement(),
            CoupledConfig::standard(),
            &arms
        ),
        Err(ToolUseError::Config { .. })
    ));
    // A stick out of both arms' reach, and a stick whose zones overlap.
    let mut cfg = GraspDataConfig::standard(range(), 5);
    cfg.n_samples = 2;
    cfg.max_draws_per_sample = 5;
    let far = Placement::through(DVec3::new(-1.5, 0.0, 0.2), DVec3::Y, DVec3::Z).unwrap();
    assert!(matches!(
        generate(&arms, &tool(), &far, &cfg),
        Err(ToolUseError::Generation { .. })
    ));
    let overlapping = BimanualStick {
        right_zone_m: [-0.15, 0.2],
        ..tool()
    };
    assert!(matches!(
        generate(&arms, &overlapping, &placement(), &cfg),
        Err(ToolUseError::Config { .. })
    ));
}

fn small_samples(arms: &BimanualArms) -> Vec<tool_use::bimanual::BimanualSample> {
    let mut cfg = GraspDataConfig::standard(range(), 6);
    cfg.n_samples = 10;
    generate(arms, &tool(), &placement(), &cfg).unwrap().0
}

#[test]
fn the_grasp_command_reads_a_bimanual_model_and_prints_both_hands() {
    let (arms, _, model) = small_model();
    let model = model
        .with_domain(tool_use::ModelDomain {
            tool: tool(),
            tool_range: range(),
            judge: tool_use::trials::SuccessRule::standard(),
        })
        .unwrap();
    let dir = std::env::temp_dir().join(format!("tool-use-bimanual-cmd-{}", std::process::id()));
    let path = dir.join("bimanual.json");
    model.save(&arms, &path).unwrap();
    // The file holds both arms' descriptions (their arm files and URDFs), version 3.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["version"], 3);
    for (k, arm) in [&arms.left, &arms.right].into_iter().enumerate() {
        let d: tool_use::ArmSource =
            serde_json::from_value(v["arm_descriptions"][k].clone()).unwrap();
        assert_eq!(Some(&d), arm.source());
    }
    let q0 = arms.rest_posture();
    let pose = [0.005, 0.0, 0.0, 0.0, 0.02, 0.0];
    let input = format!("{{\"tool_pose\":{pose:?},\"q0\":{q0:?}}}\n{{\"tool_pose\":{pose:?}}}\n");
    let (ok, stdout, stderr) = crate::grasp_command::run(&path, &input);
    assert!(ok, "{stderr}");
    let want = model.grasp(&arms, &pose, &q0).unwrap();
    for line in stdout.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let q: Vec<f64> = serde_json::from_value(v["q"].clone()).unwrap();
        assert_eq!(q, want.q, "rest posture is the default q0");
        for hand in Hand::BOTH {
            let (g, _) = arms.arm(hand).grasp_of(arms.part(hand, &q)).unwrap();
            let got: [f64; 3] = serde_json::from_value(v[hand.name()]["position"].clone()).unwrap();
            assert_eq!(got, g.position.to_array());
        }
        assert!(v["separation_m"].as_f64().unwrap().is_finite());
        assert_eq!(v["stick"].as_array().unwrap().len(), 2);
        // The verdict: each hand's errors re-measured against the placed stick by hand, and
        // the bimanual rule (both within 1 cm and 5 deg, thumbs allowed, 0.1 m apart).
        let verdict = &v["verdict"];
        let ends: Vec<[f64; 3]> = serde_json::from_value(v["stick"].clone()).unwrap();
        let (a, b) = (DVec3::from(ends[0]), DVec3::from(ends[1]));
        let mut hands_ok = true;
        for hand in Hand::BOTH {
            let (g, _) = arms.arm(hand).grasp_of(arms.part(hand, &q)).unwrap();
            let t = ((g.position - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            let dist = g.position.distance(a + t * (b - a));
            let h = &verdict[hand.name()];
            let got = h["position_error_m"].as_f64().unwrap();
            assert!((got - dist).abs() < 1e-9, "{got} vs {dist}");
            let within = dist <= 0.01 && h["axis_error_rad"].as_f64().unwrap() <= 5f64.to_radians();
            assert_eq!(h["within_tolerances"], within);
            hands_ok &= within && h["thumb_allowed"] == true;
        }
        let separation = verdict["separation_m"].as_f64().unwrap();
        assert!((separation - v["separation_m"].as_f64().unwrap()).abs() < 1e-9);
        assert_eq!(verdict["separated"], separation >= 0.1);
        assert_eq!(verdict["success"], hands_ok && separation >= 0.1, "{v}");
        assert_eq!(v["success"], verdict["success"]);
    }
    // --trajectory through the library the binary calls: one line per step of Eq. 7-8 with
    // both arms' 14 angles and the 12 states, then the same answer as without.
    let served = tool_use::serve::ServedModel::Bimanual {
        arms: Box::new(arms.clone()),
        model: Box::new(model.clone()),
    };
    let request = format!("{{\"tool_pose\":{pose:?}}}");
    let mut lines = Vec::new();
    let opts = tool_use::serve::ServeOptions {
        strict: true,
        trajectory: true,
    };
    served
        .respond(1, &request, &opts, &mut |l| lines.push(l))
        .unwrap();
    let answer: serde_json::Value = serde_json::from_str(lines.last().unwrap()).unwrap();
    let first: serde_json::Value = serde_json::from_str(stdout.lines().next().unwrap()).unwrap();
    assert_eq!(
        answer, first,
        "the same answer with and without the trajectory"
    );
    assert_eq!(lines.len() as u64 - 1, answer["steps"].as_u64().unwrap());
    let last: serde_json::Value = serde_json::from_str(&lines[lines.len() - 2]).unwrap();
    assert_eq!(last["q"], answer["q"]);
    assert_eq!(last["grasp_tool"].as_array().unwrap().len(), 12);
    // 7 angles for a bimanual model: an error naming the line.
    let (ok, _, stderr) = crate::grasp_command::run(
        &path,
        &format!("{{\"tool_pose\":{pose:?},\"q0\":{:?}}}\n", &q0[..7]),
    );
    assert!(
        !ok && stderr.contains("line 1") && !stderr.contains("panicked"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
