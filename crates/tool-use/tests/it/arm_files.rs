//! Arms as data files: the presets' files against the code that described them before, bad
//! files answered with the file and the field, wide joints narrowed to one turn, and the
//! placement and rest-posture choices for an arm that names neither.

use std::path::{Path, PathBuf};

use icub_kinematics::icub::{self, Side, Torso};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stick_tool::{GraspMorphology, Stick, Tool, ToolConfigRange};
use tool_use::arm::{
    ICUB_LOWER_POSTURE_DEG, ICUB_REST_POSTURE_DEG, ICUB_UPPER_POSTURE_DEG, PANDA_REST_POSTURE_DEG,
};
use tool_use::choose::{
    PlacementScanConfig, choose_placement, choose_rest_posture, choose_turn_centres,
};
use tool_use::{ArmDescription, ArmSource, ArmSpec, ToolUseError};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

/// FK of both arms at the same random postures, bit for bit.
fn same_fk(a: &ArmDescription, b: &ArmDescription, seed: u64) {
    assert_eq!(a.chain().joint_names(), b.chain().joint_names());
    assert_eq!(a.limits(), b.limits());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..50 {
        let q: Vec<f64> = a
            .limits()
            .iter()
            .map(|l| rng.random_range(l.lower..=l.upper))
            .collect();
        let (fa, fb) = (
            a.chain().forward(&q).unwrap(),
            b.chain().forward(&q).unwrap(),
        );
        assert_eq!(fa, fb);
    }
}

#[test]
fn every_preset_is_its_file_on_disk() {
    for name in ArmDescription::PRESETS {
        let path = fixtures().join(format!("arms/{name}.json"));
        let from_disk = ArmSource::load(&path).unwrap();
        let embedded = ArmSource::preset(name).unwrap();
        assert_eq!(
            from_disk, embedded,
            "{name}: the embedded files differ from disk"
        );
        let arm = from_disk.build().unwrap();
        assert_eq!(arm.name(), name);
        assert_eq!(arm.source(), Some(&embedded));
    }
}

#[test]
fn icub_files_describe_the_ikin_arms() {
    for (side, torso) in [
        (Side::Left, Torso::Blocked),
        (Side::Left, Torso::Free),
        (Side::Right, Torso::Blocked),
        (Side::Right, Torso::Free),
    ] {
        let arm = ArmDescription::icub_v2(side, torso).unwrap();
        let chain = icub::arm_v2(side, torso).unwrap();
        assert_eq!(arm.chain().base_link(), icub::BASE_LINK);
        assert_eq!(arm.chain().tip_link(), side.tip_link());
        assert_eq!(arm.chain().joint_names(), chain.joint_names());
        assert_eq!(arm.limits(), chain.limits());
        assert_eq!(
            arm.constraints(),
            Some(&icub::arm_v2_constraints(side, torso))
        );
        let zeros = match torso {
            Torso::Blocked => 0,
            Torso::Free => icub::TORSO_DOF,
        };
        let rad = |v: [f64; 7]| {
            std::iter::repeat_n(0.0, zeros)
                .chain(v.iter().map(|x| x.to_radians()))
                .collect::<Vec<_>>()
        };
        assert_eq!(arm.rest_posture(), rad(ICUB_REST_POSTURE_DEG));
        assert_eq!(arm.family_posture(0), rad(ICUB_UPPER_POSTURE_DEG));
        assert_eq!(arm.family_posture(1), rad(ICUB_LOWER_POSTURE_DEG));
        assert_eq!(arm.families().names(), ["upper", "lower"]);
        assert_eq!(arm.hand().grasp_axis, icub::GRASP_AXIS);
        assert_eq!(arm.hand().point_axis, icub::POINT_AXIS);
        let body = arm.body_frame().unwrap();
        assert_eq!((body.up, body.front), (glam::DVec3::Z, glam::DVec3::NEG_X));
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..50 {
            let q: Vec<f64> = chain
                .limits()
                .iter()
                .map(|l| rng.random_range(l.lower..=l.upper))
                .collect();
            assert_eq!(arm.chain().forward(&q).unwrap(), chain.forward(&q).unwrap());
        }
    }
}

#[test]
fn panda_file_describes_the_vendored_urdf() {
    let arm = ArmDescription::panda().unwrap();
    let chain = icub_kinematics::Chain::from_urdf_str(
        tool_use::arm::PANDA_URDF,
        "panda_link0",
        "panda_hand_tcp",
    )
    .unwrap();
    let reference = ArmDescription::new(
        "panda",
        chain,
        tool_use::HandAxes {
            grasp_axis: glam::DVec3::X,
            point_axis: glam::DVec3::Z,
        },
        PANDA_REST_POSTURE_DEG.map(f64::to_radians).to_vec(),
    )
    .unwrap();
    same_fk(&arm, &reference, 4);
    assert_eq!(arm.rest_posture(), reference.rest_posture());
    assert_eq!(arm.families().names(), ["above", "below"]);
    assert!(arm.constraints().is_none());
}

/// An arm file's text with `edit` applied to its JSON, written beside the UR5's file so that
/// its relative URDF path still resolves.
fn edited_ur5(edit: impl FnOnce(&mut serde_json::Value), tag: &str) -> PathBuf {
    let path = fixtures().join("arms/ur5.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut v);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("arm_files_{tag}"));
    std::fs::create_dir_all(&dir).unwrap();
    // The URDF path is made absolute, as a user's file elsewhere would name it.
    v["urdf"] = serde_json::Value::String(
        fixtures()
            .join("robots/ur5/ur5_robot.urdf")
            .to_string_lossy()
            .into_owned(),
    );
    let out = dir.join("arm.json");
    std::fs::write(&out, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    out
}

fn file_error(path: &Path) -> (String, String) {
    match ArmSource::load(path).and_then(|s| s.build()) {
        Err(ToolUseError::ArmFile {
            path: p,
            field,
            reason,
        }) => {
            assert_eq!(p, path);
            (field, reason)
        }
        other => panic!("expected an arm file error naming the file, got {other:?}"),
    }
}

#[test]
fn bad_arm_files_name_the_file_and_the_field() {
    type Edit = Box<dyn FnOnce(&mut serde_json::Value)>;
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "unknown",
            Box::new(|v| v["hand_axes"] = serde_json::json!(1)),
            "hand_axes",
        ),
        (
            "missing",
            Box::new(|v| {
                v.as_object_mut().unwrap().remove("tip_link");
            }),
            "",
        ),
        (
            "type",
            Box::new(|v| v["hand"]["grasp_axis"] = serde_json::json!("x")),
            "hand.grasp_axis",
        ),
        (
            "link",
            Box::new(|v| v["tip_link"] = serde_json::json!("gripper")),
            "urdf",
        ),
        (
            "rest_len",
            Box::new(|v| v["rest_posture_deg"] = serde_json::json!([0, 0])),
            "rest_posture",
        ),
        (
            "both_rests",
            Box::new(|v| {
                v["rest_posture_deg"] = serde_json::json!([0, 0, 0, 0, 0, 0]);
                v["rest_posture_rad"] = serde_json::json!([0, 0, 0, 0, 0, 0]);
            }),
            "rest_posture_rad",
        ),
        (
            "axes",
            Box::new(|v| v["hand"]["point_axis"] = serde_json::json!([1.0, 0.0, 0.0])),
            "hand.point_axis",
        ),
        (
            "family_joint",
            Box::new(|v| {
                v["families"] = serde_json::json!({
                    "classifier": {"kind": "joint_sign", "joint": 9, "threshold_rad": 0.0,
                                   "names": ["a", "b"]},
                    "postures_deg": [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]
                });
            }),
            "families.joint",
        ),
    ];
    for (tag, edit, field) in cases {
        let path = edited_ur5(edit, tag);
        let (got_field, reason) = file_error(&path);
        assert_eq!(got_field, field, "{tag}: {reason}");
        assert!(!reason.is_empty());
    }
    // A URDF path that does not exist names the `urdf` key and the path it tried.
    let path = edited_ur5(|_| {}, "urdf_missing");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["urdf"] = serde_json::json!("no/such.urdf");
    std::fs::write(&path, v.to_string()).unwrap();
    let (field, reason) = file_error(&path);
    assert_eq!(field, "urdf");
    assert!(reason.contains("no/such.urdf"), "{reason}");
    // Not JSON at all.
    std::fs::write(&path, "urdf = 'x'").unwrap();
    let (field, _) = file_error(&path);
    assert_eq!(field, "");
}

#[test]
fn wide_joints_are_narrowed_to_one_turn_about_the_rest_posture() {
    use std::f64::consts::PI;
    // The URDF's bounds, as written in it (11 digits of 2 pi and pi).
    let (urdf_two_pi, urdf_pi) = (
        "6.28318530718".parse::<f64>().unwrap(),
        "3.14159265359".parse::<f64>().unwrap(),
    );
    let source = ArmSource::load(&fixtures().join("arms/ur5.json")).unwrap();
    // The URDF as shipped: +-2 pi on every joint but the elbow (+-pi).
    let raw =
        icub_kinematics::Chain::from_urdf_str(&source.urdf_text, "base_link", "tool0").unwrap();
    assert_eq!(raw.limits()[0].upper, urdf_two_pi);
    assert_eq!(raw.limits()[2].upper, urdf_pi);
    // No rest posture in the file: one turn about the middle of the limits (0).
    let arm = source.build().unwrap();
    for (j, l) in arm.limits().iter().enumerate() {
        if j == 2 {
            assert_eq!(*l, raw.limits()[2], "the elbow spans one turn already");
        } else {
            assert_eq!((l.lower, l.upper), (-PI, PI), "joint {j}");
        }
    }
    assert_eq!(arm.rest_posture(), [0.0; 6]);
    // A rest posture 1 rad from the URDF's upper limit of joint 0: the window shifts inside.
    let rest = vec![urdf_two_pi - 1.0, -1.0, 1.0, -1.0, 0.5, 0.0];
    let arm = source
        .clone()
        .with_rest_posture_rad(rest.clone())
        .build()
        .unwrap();
    let l0 = arm.limits()[0];
    assert_eq!(l0.upper, urdf_two_pi);
    assert!((l0.upper - l0.lower - 2.0 * PI).abs() < 1e-12);
    let l1 = arm.limits()[1];
    assert_eq!((l1.lower, l1.upper), (-1.0 - PI, -1.0 + PI));
    assert_eq!(arm.rest_posture(), rest);
    // The source records the posture in rad, so the arm is rebuilt to the bit.
    let again = arm.source().unwrap().build().unwrap();
    assert_eq!(again.limits(), arm.limits());
    assert_eq!(again.rest_posture(), arm.rest_posture());
}

#[test]
fn a_new_arm_gets_a_placement_and_rest_posture_the_solver_confirms() {
    let arm = ArmSource::load(&fixtures().join("arms/ur5.json"))
        .unwrap()
        .build()
        .unwrap();
    let stick = Stick {
        length_m: 0.3,
        morphology: GraspMorphology {
            indifference_half_width_m: 0.075,
            ..GraspMorphology::paper()
        },
    };
    let range = ToolConfigRange {
        max_translation_m: 0.03,
        max_angle_rad: 10f64.to_radians(),
    };
    let cfg = PlacementScanConfig {
        n_centres: 6,
        second_pass_candidates: 3,
        second_pass_grasps: 20,
        ..PlacementScanConfig::standard()
    };
    let choice = choose_placement(&arm, &stick, &range, &cfg).unwrap();
    // 4 yaws level, 3 facing (at yaw 90 deg the tool's x is along the front, which a tool
    // facing the arm cannot have).
    assert_eq!(choice.candidates.len(), 6 * 7);
    // The chosen candidate has the best second-pass score of all.
    let best = choice
        .candidates
        .iter()
        .filter_map(|c| c.second_pass_score)
        .fold(0.0, f64::max);
    assert_eq!(choice.score, best);
    assert!(choice.score >= 0.5, "{}: {}", choice.name, choice.score);
    // Deterministic.
    assert_eq!(
        choose_placement(&arm, &stick, &range, &cfg).unwrap(),
        choice
    );

    let rest = choose_rest_posture(&arm, &stick, &choice.placement).unwrap();
    assert!(arm.contains(&rest.q));
    // Through FK, the hand is where the rule put it, with the grasp axis along the stick.
    let (hand, _) = arm.grasp_of(&rest.q).unwrap();
    let target = glam::DVec3::from_slice(&rest.target[..3]);
    assert!((hand.position - target).length() < 1e-3);
    let axis = glam::DVec3::from_slice(&rest.target[3..]);
    assert!(hand.axis.normalize().dot(axis) > 1f64.to_radians().cos());
    let tool_axis = choice.placement.tool_x_in_root;
    assert!(axis.dot(tool_axis).abs() > 1.0 - 1e-9);
    // The stick's own geometry: the rest grasp lies retreat_m from the stick.
    let in_tool = choice.placement.grasp_to_tool(&hand);
    let d = stick.position_error(&stick_tool::ToolConfig::NOMINAL, &in_tool);
    assert!(
        (d - rest.retreat_m).abs() < 2e-3,
        "{d} vs {}",
        rest.retreat_m
    );
}

#[test]
fn arm_spec_parses_what_it_writes() {
    let spec = ArmSource::preset("icub-left-torso").unwrap().spec;
    let text = serde_json::to_string(&spec).unwrap();
    assert_eq!(
        ArmSpec::from_json(&text, Path::new("x.json")).unwrap(),
        spec
    );
}

#[test]
fn setup_of_a_preset_is_its_preset() {
    let s = tool_use::pipeline::setup("panda", "stick", None).unwrap();
    assert_eq!(
        s.cfg,
        tool_use::pipeline::PipelineConfig::preset("panda", "stick").unwrap()
    );
    assert_eq!(s.choices, tool_use::pipeline::Choices::default());
    assert_eq!(
        s.arm.rest_posture(),
        ArmDescription::panda().unwrap().rest_posture()
    );
}

#[test]
fn setup_of_an_arm_file_chooses_what_it_leaves_open_and_records_it() {
    use std::f64::consts::PI;
    let ur5 = fixtures().join("arms/ur5.json");
    let ur5 = ur5.to_str().unwrap();
    let placement = serde_json::json!({
        "stick_centre_m": [0.45, -0.2, 0.4],
        "tool_x_in_root": [0.0, -1.0, 0.0],
        "tool_z_in_root": [0.0, 0.0, 1.0]
    });
    let patch = serde_json::json!({"placement": placement.clone(), "seeds": [1]});
    let s = tool_use::pipeline::setup(ur5, "stick", Some(patch)).unwrap();
    // The config's placement is the patch's: no scan, no pilot.
    assert!(s.choices.placement.is_none() && s.choices.pilot.is_empty());
    assert_eq!(serde_json::to_value(s.cfg.placement).unwrap(), placement);
    // The defaults, not another arm's preset: the arm is the file, the pull the file arms'.
    assert_eq!(s.cfg.arm, ur5);
    assert_eq!(s.cfg.data.rest_gain, tool_use::pipeline::FILE_ARM_REST_GAIN);
    // A rest posture and the windows were chosen and written into the config.
    let rest = s.choices.rest_posture.as_ref().unwrap();
    let centres = s.choices.turn_centres_rad.as_ref().unwrap();
    assert_eq!(s.cfg.turn_centres_rad.as_ref(), Some(centres));
    assert_eq!(s.cfg.rest_posture.as_deref(), Some(s.arm.rest_posture()));
    // The chosen rest posture, wrapped into the windows, is the same pose.
    let (a, _) = s.arm.grasp_of(&rest.q).unwrap();
    let (b, _) = s.arm.grasp_of(s.arm.rest_posture()).unwrap();
    assert!((a.position - b.position).length() < 1e-9);
    assert!(s.arm.contains(s.arm.rest_posture()));
    // Wide joints (all but the elbow) span one turn about their centre.
    for (j, l) in s.arm.limits().iter().enumerate() {
        if j != 2 {
            assert!((l.upper - l.lower - 2.0 * PI).abs() < 1e-9, "joint {j}");
            assert!(
                (0.5 * (l.lower + l.upper) - centres[j]).abs() < 1e-9,
                "joint {j}"
            );
        }
    }
    // The config alone rebuilds the same arm.
    let again = tool_use::pipeline::arm(&s.cfg).unwrap();
    assert_eq!(again.limits(), s.arm.limits());
    assert_eq!(again.rest_posture(), s.arm.rest_posture());
    // And the arm records its source for model files.
    let src = s.arm.source().unwrap();
    assert_eq!(src.spec.name, "ur5");
    assert_eq!(src.spec.turn_centres_rad.as_ref(), Some(centres));
}

#[test]
fn a_model_of_an_arm_file_is_served_from_the_model_file_alone() {
    let ur5 = fixtures().join("arms/ur5.json");
    let patch = serde_json::json!({
        "placement": {
            "stick_centre_m": [0.45, -0.2, 0.4],
            "tool_x_in_root": [0.0, -1.0, 0.0],
            "tool_z_in_root": [0.0, 0.0, 1.0]
        },
        "seeds": [1],
        "data": {"n_samples": 120},
        "tool_net": {"elm": {"n_hidden": 60}},
        "ik_net": {"elm": {"n_hidden": 60}},
        "ik_refinement": null
    });
    let s = tool_use::pipeline::setup(ur5.to_str().unwrap(), "stick", Some(patch)).unwrap();
    let (samples, _) = tool_use::pipeline::generate_data(&s.cfg, &s.arm).unwrap();
    let model = tool_use::pipeline::train(&s.cfg, &s.arm, &samples, 1).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("arm_files_served");
    let path = dir.join("ur5_model.json");
    model.save(&s.arm, &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["version"], 4);
    assert_eq!(v["arm"], "ur5");
    // The file holds the arm file's contents with the chosen rest posture and windows, and the
    // URDF's text: nothing on disk is needed to serve it.
    let described: ArmSource = serde_json::from_value(v["arm_description"].clone()).unwrap();
    assert_eq!(described, *s.arm.source().unwrap());
    assert!(described.urdf_text.contains("shoulder_pan_joint"));
    let served = tool_use::serve::ServedModel::from_json(&text).unwrap();
    let tool_use::serve::ServedModel::OneArm { arm, .. } = &served else {
        panic!("a one-arm model")
    };
    assert_eq!(arm.limits(), s.arm.limits());
    assert_eq!(arm.rest_posture(), s.arm.rest_posture());
    let mut lines = Vec::new();
    served
        .respond(
            1,
            r#"{"tool_pose": [0.01, 0, 0, 0, 0, 0.05]}"#,
            &tool_use::serve::ServeOptions::default(),
            &mut |l| lines.push(l),
        )
        .unwrap();
    let answer: serde_json::Value = serde_json::from_str(&lines[0]).unwrap();
    // The verdict is there, and it is the FK's: recompute the hand from q.
    assert!(answer["success"].is_boolean());
    let q: Vec<f64> = serde_json::from_value(answer["q"].clone()).unwrap();
    let (hand, _) = s.arm.grasp_of(&q).unwrap();
    let pos: [f64; 3] = serde_json::from_value(answer["position"].clone()).unwrap();
    assert!((hand.position - glam::DVec3::from_array(pos)).length() < 1e-12);
    // A q0 a turn away on a wide joint is the rest posture itself: the same answer.
    let mut q0 = s.arm.rest_posture().to_vec();
    q0[0] += std::f64::consts::TAU;
    let mut turned = Vec::new();
    served
        .respond(
            1,
            &format!(r#"{{"tool_pose": [0.01, 0, 0, 0, 0, 0.05], "q0": {q0:?}}}"#),
            &tool_use::serve::ServeOptions::default(),
            &mut |l| turned.push(l),
        )
        .unwrap();
    let turned: serde_json::Value = serde_json::from_str(&turned[0]).unwrap();
    // The same to the rounding of adding and taking away 2 pi.
    let turned_q: Vec<f64> = serde_json::from_value(turned["q"].clone()).unwrap();
    for (a, b) in turned_q.iter().zip(&q) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    assert_eq!(turned["success"], answer["success"]);
    // A description that names another arm than the file's `arm` is refused.
    let mut bad = v.clone();
    bad["arm"] = serde_json::json!("panda");
    assert!(tool_use::serve::ServedModel::from_json(&bad.to_string()).is_err());
}

#[test]
fn mutated_arm_files_and_urdfs_are_errors_not_panics() {
    use std::panic::{AssertUnwindSafe, catch_unwind};
    let source = ArmSource::load(&fixtures().join("arms/ur5.json")).unwrap();
    let spec = serde_json::to_value(&source.spec).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    let tokens = ["NaN", "-", "1e999", "<", "\"", "0", "inf", ""];
    let (mut built, mut panics) = (0, 0);
    let n = 2000;
    for i in 0..n {
        let mut s = source.clone();
        if i % 2 == 0 {
            // The URDF's text: a token at a random place, or cut short.
            let text = &mut s.urdf_text;
            let at = rng.random_range(0..text.len());
            let at = (0..=at).rev().find(|k| text.is_char_boundary(*k)).unwrap();
            if rng.random_range(0..4) == 0 {
                text.truncate(at);
            } else {
                text.insert_str(at, tokens[rng.random_range(0..tokens.len())]);
            }
        } else {
            // A key of the arm file replaced by another JSON value.
            let mut v = spec.clone();
            let keys: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
            let key = &keys[rng.random_range(0..keys.len())];
            v[key.as_str()] = [
                serde_json::json!(null),
                serde_json::json!(1e308),
                serde_json::json!("x"),
                serde_json::json!([f64::MAX, 0, 0]),
                serde_json::json!({"kind": "single", "name": ""}),
                serde_json::json!([
                    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    [1e6, 1e6, 1e6, 1e6, 1e6, 1e6]
                ]),
            ][rng.random_range(0..6)]
            .clone();
            match serde_json::from_value::<ArmSpec>(v) {
                Ok(spec) => s.spec = spec,
                Err(_) => continue,
            }
        }
        match catch_unwind(AssertUnwindSafe(|| s.build().map(|a| a.dof()))) {
            Ok(Ok(_)) => built += 1,
            Ok(Err(e)) => assert!(!e.to_string().is_empty()),
            Err(_) => panics += 1,
        }
    }
    assert_eq!(panics, 0, "{panics} of {n} mutated arms panicked");
    // Not vacuous: some mutations leave a valid arm (a comment's digit, an ignored key), most
    // do not.
    assert!(built > 0 && built < n, "{built} built");
}

#[test]
fn the_pipeline_names_the_arm_file_in_what_the_arm_refuses() {
    for (tag, edit, field) in [
        (
            "setup_axes",
            serde_json::json!({"point_axis": [1.0, 0.0, 1.0]}),
            "hand.point_axis",
        ),
        ("setup_link", serde_json::json!({"tip": "gripper"}), "urdf"),
    ] {
        let path = edited_ur5(
            |v| {
                if let Some(a) = edit.get("point_axis") {
                    v["hand"]["point_axis"] = a.clone();
                }
                if let Some(t) = edit.get("tip") {
                    v["tip_link"] = t.clone();
                }
            },
            tag,
        );
        match tool_use::pipeline::setup(path.to_str().unwrap(), "stick", None) {
            Err(ToolUseError::ArmFile {
                path: p,
                field: f,
                reason,
            }) => {
                assert_eq!(p, path);
                assert_eq!(f, field, "{reason}");
            }
            other => panic!("{tag}: expected an arm file error, got {other:?}"),
        }
    }
}

#[test]
fn a_continuous_joint_gets_a_window_and_a_served_q0_is_taken_modulo_a_turn() {
    use std::f64::consts::TAU;
    let mut source = ArmSource::load(&fixtures().join("arms/ur5.json")).unwrap();
    source.urdf_text = source.urdf_text.replace(
        r#"name="wrist_3_joint" type="revolute""#,
        r#"name="wrist_3_joint" type="continuous""#,
    );
    let limits = source.urdf_limits().unwrap();
    assert!(limits[5].lower.is_infinite() && limits[5].upper.is_infinite());
    let wide = source.wide_joints().unwrap();
    assert!(wide[5]);
    let arm = source.build().unwrap();
    let placement = tool_use::Placement::through(
        glam::DVec3::new(0.45, -0.2, 0.4),
        glam::DVec3::NEG_Y,
        glam::DVec3::Z,
    )
    .unwrap();
    let stick = Stick {
        length_m: 0.3,
        morphology: GraspMorphology {
            indifference_half_width_m: 0.075,
            ..GraspMorphology::paper()
        },
    };
    let mut data = tool_use::data::GraspDataConfig::standard(
        ToolConfigRange {
            max_translation_m: 0.02,
            max_angle_rad: 0.1,
        },
        3,
    );
    data.rest_gain = 1.0;
    // Finishes (a continuous joint's infinite limits once made this loop forever) and gives a
    // finite centre for every joint.
    let centres = choose_turn_centres(&arm, &stick, &placement, &data, &wide, &limits, 40).unwrap();
    assert!(centres.iter().all(|c| c.is_finite()), "{centres:?}");
    let arm = source
        .with_turn_centres_rad(centres.clone())
        .build()
        .unwrap();
    let l = arm.limits()[5];
    assert!(
        (l.upper - l.lower - TAU).abs() < 1e-9
            && (0.5 * (l.lower + l.upper) - centres[5]).abs() < 1e-9
    );
    // A posture a turn away on a wide joint is the same posture: wrapped into the window.
    let mut q = arm.rest_posture().to_vec();
    q[0] += TAU;
    let w = tool_use::arm_file::wrap_into(&q, arm.limits(), arm.chain().joint_kinds());
    assert!((w[0] - arm.rest_posture()[0]).abs() < 1e-9);
}
