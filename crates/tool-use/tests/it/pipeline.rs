//! The arm-and-tool pipeline: its presets, configs patched at any depth, and a reduced run
//! judged through FK.

use tool_use::ArmDescription;
use tool_use::pipeline::{self, PipelineConfig, ToolSpec};
use tool_use::stick_tool::Tool;

#[test]
fn every_arm_and_tool_has_a_valid_preset_and_unknown_names_are_errors() {
    for arm in ArmDescription::PRESETS {
        let description = ArmDescription::preset(arm).unwrap();
        for tool in ToolSpec::NAMES {
            let cfg = PipelineConfig::preset(arm, tool).unwrap();
            cfg.validate(&description).unwrap();
            assert_eq!(cfg.tool.name(), tool);
            // The wheel stands upright, its top (tool y) up, its axis (tool z) toward the
            // robot: against the front of the body frame.
            if tool == "wheel" {
                let p = cfg.placement;
                let y = p.tool_z_in_root.cross(p.tool_x_in_root);
                assert!(y.distance(glam::DVec3::Z) < 1e-12, "{arm}: top {y}");
                let front = description.body_frame().unwrap().front;
                assert!((p.tool_z_in_root + front).length() < 1e-12, "{arm}: axis");
            }
        }
    }
    let e = PipelineConfig::preset("nao", "stick")
        .unwrap_err()
        .to_string();
    assert!(e.contains("arm") && e.contains("panda"), "{e}");
    let e = PipelineConfig::preset("panda", "hammer")
        .unwrap_err()
        .to_string();
    assert!(e.contains("tool") && e.contains("wheel"), "{e}");
}

#[test]
fn a_patch_changes_only_what_it_names_at_any_depth() {
    let preset = PipelineConfig::preset("panda", "wheel").unwrap();
    assert_eq!(preset.patched(serde_json::json!({})).unwrap(), preset);
    let cfg = preset
        .patched(serde_json::json!({
            "trials": {"n_trials": 7},
            "tool": {"kind": "wheel", "radius_m": 0.15},
            "tool_net": {"elm": {"n_hidden": 300}},
        }))
        .unwrap();
    assert_eq!(cfg.trials.n_trials, 7);
    assert_eq!(cfg.trials.seed, preset.trials.seed);
    assert_eq!(cfg.tool_net.elm.n_hidden, 300);
    assert_eq!(
        cfg.tool_net.elm.ridge_alpha,
        preset.tool_net.elm.ridge_alpha
    );
    assert_eq!(
        cfg.tool_net.elm.input_weight_scale,
        preset.tool_net.elm.input_weight_scale
    );
    assert_eq!(cfg.tool_net.dt, preset.tool_net.dt);
    let ToolSpec::Wheel(w) = cfg.tool else {
        panic!("still a wheel")
    };
    assert_eq!(w.radius_m, 0.15);
    // Unknown fields and wrong types are errors naming what is wrong.
    let e = preset
        .patched(serde_json::json!({"trials": {"n_trails": 7}}))
        .unwrap_err()
        .to_string();
    assert!(e.contains("n_trails"), "{e}");
    assert!(preset.patched(serde_json::json!({"seeds": "one"})).is_err());
    // A one-key object naming another enum variant replaces the preset's variant instead of
    // merging into a two-key object no enum reads.
    assert_eq!(
        preset.tool_net.perturbation.variance,
        state_prediction::Variance::Isotropic(0.001)
    );
    let wide = vec![0.001, 0.001, 0.001, 0.5, 0.5, 0.5];
    let cfg = preset
        .patched(serde_json::json!({
            "tool_net": {"perturbation": {"variance": {"per_component": wide.clone()}}}
        }))
        .unwrap();
    assert_eq!(
        cfg.tool_net.perturbation.variance,
        state_prediction::Variance::PerComponent(wide)
    );
    assert_eq!(
        cfg.tool_net.perturbation.space,
        preset.tool_net.perturbation.space
    );
    // A bad W_in scale is refused by validate, before any grasp is drawn.
    let cfg = preset
        .patched(serde_json::json!({"tool_input_scales": {"axis": 0.0}}))
        .unwrap();
    let arm = pipeline::arm(&cfg).unwrap();
    let e = cfg.validate(&arm).unwrap_err().to_string();
    assert!(e.contains("tool_input_scales"), "{e}");
    assert!(pipeline::generate_data(&cfg, &arm).is_err());
    // The fine IK stage: on in the preset, `null` turns it off, a bad run value is named.
    assert!(preset.ik_refinement.is_some());
    let off = preset
        .patched(serde_json::json!({"ik_refinement": null}))
        .unwrap();
    assert_eq!(off.ik_refinement, None);
    let cfg = preset
        .patched(serde_json::json!({"ik_refinement": {"run": {"max_steps": 0}}}))
        .unwrap();
    let e = cfg.validate(&arm).unwrap_err().to_string();
    assert!(e.contains("ik_refinement.run"), "{e}");
    // Another rest posture: taken when the arm allows it, refused outside its limits.
    let q = vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 2.3];
    let cfg = preset
        .patched(serde_json::json!({ "rest_posture": q }))
        .unwrap();
    assert_eq!(pipeline::arm(&cfg).unwrap().rest_posture(), q.as_slice());
    let cfg = preset
        .patched(serde_json::json!({"rest_posture": [0.0, 0.0, 0.0, 0.5, 0.0, 1.5, 0.0]}))
        .unwrap();
    let e = pipeline::arm(&cfg).unwrap_err().to_string();
    assert!(e.contains("rest_posture") && e.contains("joint 3"), "{e}");
}

#[test]
fn a_reduced_panda_run_is_judged_through_fk() {
    // The preset with 300 samples, R = 300 / 400 and 20 trials on one seed (about 1 s).
    let cfg = PipelineConfig::preset("panda", "stick")
        .unwrap()
        .patched(serde_json::json!({
            "data": {"n_samples": 300},
            "tool_net": {"elm": {"n_hidden": 300}},
            "ik_net": {"elm": {"n_hidden": 400}},
            "trials": {"n_trials": 20},
            "seeds": [1],
        }))
        .unwrap();
    let arm = ArmDescription::preset(&cfg.arm).unwrap();
    let (samples, stats) = pipeline::generate_data(&cfg, &arm).unwrap();
    assert_eq!(samples.len(), 300);
    assert!(stats.acceptance_rate > 0.5);
    let model = pipeline::train(&cfg, &arm, &samples, 1).unwrap();
    let run = pipeline::run_trials(&cfg, &arm, &model, 1).unwrap();
    assert_eq!(run.trials.len(), 20);
    for t in &run.trials {
        // The hand is the FK of the output joint angles, and the errors are the tool's own
        // distances of that hand.
        let (g, _) = arm.grasp_of(&t.q).unwrap();
        assert_eq!(g.position.to_array(), t.hand.position);
        let p = tool_use::stick_tool::ToolConfig::from_slice(&t.tool_pose).unwrap();
        let in_tool = cfg.placement.grasp_to_tool(&g);
        let err = cfg.tool.position_error(&p, &in_tool);
        assert!((100.0 * err - t.position_cm).abs() < 1e-9);
    }
    // These small nets are not accurate (median 2.6 cm, measured): this test is about the
    // judging; the preset's accuracy is measured by `cargo xtask tool-use`.
    let m = &run.summary;
    assert!(m.median_position_cm.is_finite() && m.mean_axis_deg.is_finite());
    assert_eq!(m.n_trials, 20);
    // The tool ELM alone: one set of runs per configured tool pose, each judged by the tool.
    let runs = pipeline::attractor_runs(&cfg, &arm, &model.tool_net).unwrap();
    assert_eq!(runs.len(), cfg.attractor.tool_poses.len());
    for r in &runs {
        assert_eq!(r.trajectories.len(), cfg.attractor.starts);
        let on = r.ended_on_tool.iter().filter(|e| **e).count();
        assert_eq!(r.on_tool_rate, on as f64 / cfg.attractor.starts as f64);
        let p = tool_use::stick_tool::ToolConfig::from_slice(&r.tool_pose).unwrap();
        for (t, ended) in r.trajectories.iter().zip(&r.ended_on_tool) {
            assert_eq!(t.len(), 1 + cfg.attractor.steps / 4);
            // The flag is the tool's distance of the last point (the axis does not count).
            let end = t.last().unwrap();
            let g = tool_use::stick_tool::Grasp::new((*end).into(), glam::DVec3::X);
            let d = cfg.tool.position_error(&p, &g);
            assert_eq!(*ended, d <= cfg.attractor.within_m);
        }
        // The flow field: a regular grid in the tool frame's x-y plane, each arrow one step of
        // the tool ELM from a valid grasp axis at its point.
        let spacing = cfg.attractor.flow_spacing_m;
        assert!(r.flow.len() > 100);
        for f in &r.flow {
            assert!(f.iter().all(|v| v.is_finite()));
            let k = f[0] / spacing;
            assert!((k - k.round()).abs() < 1e-9 || ((k - 0.5) - (k - 0.5).round()).abs() < 1e-9);
        }
        assert!((0.0..=1.0).contains(&r.flow_toward_rate));
    }
}

#[test]
fn the_whole_tools_d1_covers_the_rim_the_arm_does_not_reach() {
    use tool_use::stick_tool::{Grasp, Tool, ToolConfig};
    let cfg = PipelineConfig::preset("icub-left", "wheel")
        .unwrap()
        .patched(serde_json::json!({"data": {"n_samples": 400}}))
        .unwrap();
    let (p, e) = pipeline::whole_tool_data(&cfg);
    assert_eq!((p.len(), e.len()), (400, 400));
    assert_eq!(pipeline::whole_tool_data(&cfg), (p.clone(), e.clone()));
    let tool_use::pipeline::ToolSpec::Wheel(wheel) = cfg.tool else {
        panic!("the wheel preset holds a wheel")
    };
    let mut sectors = [0usize; 8];
    for (p, e) in p.iter().zip(&e) {
        let pose = ToolConfig::from_slice(p).unwrap();
        let g = Grasp::from_slice(e).unwrap();
        assert!(cfg.tool.position_error(&pose, &g) < 1e-12);
        assert!(cfg.tool.orientation_error(&pose, &g) < 1e-9);
        assert!(cfg.tool.allows(&pose, &g));
        let phi = wheel.angle_of(&pose, g.position).to_degrees() + 180.0;
        sectors[((phi / 45.0) as usize).min(7)] += 1;
    }
    // The whole rim, where the left arm reaches only the lower left arc (-178 to -58 deg).
    assert!(sectors.iter().all(|n| *n > 25), "{sectors:?}");
}

#[test]
fn grasp_trial_summary_of_hand_built_trials() {
    use tool_use::trials::{GraspTrial, GraspTrialSummary, HandOnTool, OracleReach};
    let hand = |cm: f64, deg: f64, thumb: bool| HandOnTool {
        position: [0.0; 3],
        axis: [1.0, 0.0, 0.0],
        position_cm: cm,
        axis_deg: deg,
        thumb_allowed: thumb,
        family: Some(0),
    };
    // (position cm, axis deg, thumb allowed, oracle reached, oracle cm, steps)
    let table = [
        (0.2, 1.0, true, true, 0.1, 100),
        (0.4, 6.0, true, true, 0.1, 300),
        (3.0, 2.0, false, true, 0.5, 200),
        (0.3, 0.5, true, false, 4.0, 400),
    ];
    let trials: Vec<GraspTrial> = table
        .iter()
        .map(|&(cm, deg, thumb, reached, oracle_cm, steps)| GraspTrial {
            tool_pose: [0.0; 6],
            q0: vec![0.0; 7],
            q: vec![0.0; 7],
            stick: vec![[0.0; 3]; 2],
            hand: hand(cm, deg, thumb),
            position_cm: cm,
            axis_deg: deg,
            success: cm <= 1.0 && deg <= 5.0,
            target: [0.0; 6],
            steps,
            converged: true,
            diverged: false,
            refinement: None,
            oracle: OracleReach {
                reached,
                q: vec![0.0; 7],
                hand: hand(oracle_cm, 0.0, true),
            },
        })
        .collect();
    let s = GraspTrialSummary::of(&trials);
    assert_eq!(s.refinement_kept_rate, None, "no trial ran a fine stage");
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert_eq!((s.n_trials, s.oracle_unreachable), (4, 1));
    assert!(close(s.oracle_reach_rate, 0.75));
    // Success among the 3 the oracle reaches: only the first (the second misses the axis, the
    // third the position); among all 4, the unreachable one succeeds too.
    assert!(close(s.success_rate, 1.0 / 3.0));
    assert!(close(s.success_rate_all, 0.5));
    assert!(close(s.median_position_cm, 0.35));
    assert!(close(s.mean_position_cm, 0.975));
    assert!(close(s.thumb_allowed_rate, 0.75));
    assert!(close(s.median_steps, 250.0));
    assert!(close(s.oracle_median_position_cm, 0.1));
    // The gap to the oracle over the reachable trials: (0.1 + 0.3 + 2.5) / 3.
    assert!(close(s.gap_to_oracle_cm, 2.9 / 3.0));
    // The kept share counts the trials that ran a fine stage only: 2 of 3 here.
    let mut trials = trials;
    for (t, kept) in trials.iter_mut().zip([true, false, true]) {
        t.refinement = Some(state_prediction::RefineReport {
            steps: 20,
            converged: false,
            moved: if kept { 0.01 } else { 2.0 },
            kept,
        });
    }
    let s = GraspTrialSummary::of(&trials);
    assert!(close(s.refinement_kept_rate.unwrap(), 2.0 / 3.0));
}

#[test]
fn every_committed_tool_use_config_patches_its_preset_and_validates() {
    // fixtures/configs/tool-use/ARM-TOOL-what.json is a `--config` for `--arm ARM --tool TOOL`.
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/configs/tool-use");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let (arm, tool) = [
            "icub-left-torso",
            "icub-left",
            "icub-right-torso",
            "icub-right",
            "panda",
        ]
        .iter()
        .flat_map(|a| ["stick", "wheel"].map(|t| (*a, t)))
        .find(|(a, t)| name.starts_with(&format!("{a}-{t}-")))
        .unwrap_or_else(|| panic!("{name}: no ARM-TOOL- prefix"));
        let text = std::fs::read_to_string(&path).unwrap();
        let patch: serde_json::Value = serde_json::from_str(&text).unwrap();
        let cfg = PipelineConfig::preset(arm, tool)
            .unwrap()
            .patched(patch)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        cfg.validate(&ArmDescription::preset(arm).unwrap())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        n += 1;
    }
    assert!(n >= 8, "{n} files");
}

/// A file of `fixtures/tools/`.
fn tool_file(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/tools")
        .join(name)
}

#[test]
fn the_stick_and_wheel_files_are_the_presets_tools() {
    let stick = ToolSpec::from_file(&tool_file("stick.json")).unwrap();
    let wheel = ToolSpec::from_file(&tool_file("wheel.json")).unwrap();
    assert_eq!(ToolSpec::resolve("stick").unwrap(), stick);
    assert_eq!(ToolSpec::resolve("wheel").unwrap(), wheel);
    for arm in ArmDescription::PRESETS {
        let by_name = PipelineConfig::preset(arm, "wheel").unwrap();
        assert_eq!(by_name.tool, wheel, "{arm}");
        // The whole preset, given the file: the same config.
        let path = tool_file("wheel.json");
        assert_eq!(
            PipelineConfig::preset(arm, path.to_str().unwrap()).unwrap(),
            by_name
        );
        if arm.starts_with("icub") {
            let by_name = PipelineConfig::preset(arm, "stick").unwrap();
            assert_eq!(by_name.tool, stick, "{arm}");
            let path = tool_file("stick.json");
            assert_eq!(
                PipelineConfig::preset(arm, path.to_str().unwrap()).unwrap(),
                by_name
            );
        }
    }
    // The Panda's named stick is its own (0.4 m); the file's is used as it is.
    let panda = PipelineConfig::preset("panda", "stick").unwrap();
    assert_ne!(panda.tool, stick);
    let with_file = PipelineConfig::preset_with_tool("panda", stick.clone()).unwrap();
    assert_eq!(with_file.tool, stick);
    assert_eq!(with_file.placement, panda.placement);
}

#[test]
fn polyline_files_get_the_presets_by_their_graspable_length() {
    use tool_use::stick_tool::Polyline;
    let icub = PipelineConfig::preset("icub-left", "stick").unwrap();
    let arm = ArmDescription::preset("icub-left").unwrap();
    for name in ["hook.json", "l_handle.json"] {
        let tool = ToolSpec::from_file(&tool_file(name)).unwrap();
        assert_eq!(tool.name(), "polyline");
        let ToolSpec::Polyline(p) = &tool else {
            panic!("{name} is a polyline")
        };
        assert!(p.graspable_length_m() <= pipeline::LARGE_TOOL_M, "{name}");
        let cfg = PipelineConfig::preset("icub-left", tool_file(name).to_str().unwrap()).unwrap();
        cfg.validate(&arm).unwrap();
        assert_eq!(cfg.tool, tool);
        // Everything but the tool is the stick's preset: where it goes, R = 700, 1000 samples.
        assert_eq!(
            PipelineConfig {
                tool: icub.tool.clone(),
                ..cfg
            },
            icub
        );
    }
    // Twice the hook: 0.74 m graspable, the wheel's R = 1000 and 1500 samples.
    let ToolSpec::Polyline(hook) = ToolSpec::from_file(&tool_file("hook.json")).unwrap() else {
        panic!("a polyline")
    };
    let big = Polyline {
        points: hook.points.iter().map(|p| 2.0 * *p).collect(),
        ..hook
    };
    assert!((big.graspable_length_m() - 0.7414).abs() < 1e-4);
    let cfg = PipelineConfig::preset_with_tool("icub-left", ToolSpec::Polyline(big)).unwrap();
    let wheel = PipelineConfig::preset("icub-left", "wheel").unwrap();
    assert_eq!(cfg.tool_net.elm.n_hidden, wheel.tool_net.elm.n_hidden);
    assert_eq!(cfg.data.n_samples, wheel.data.n_samples);
    assert_eq!(cfg.placement, icub.placement);
    assert_eq!(cfg.attractor, icub.attractor);
}

#[test]
fn bad_tool_files_are_errors_naming_the_file_and_the_field() {
    let dir = std::env::temp_dir().join(format!("tool-use-tool-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let line = r#""points": [[0, 0, 0], [0.3, 0, 0], [0.3, 0, 0.1]]"#;
    // file contents, the field named
    let table = [
        ("not json", "."),
        ("[1, 2]", "."),
        (r#"{"length_m": 0.5}"#, "kind"),
        (r#"{"kind": "hammer"}"#, "kind"),
        (r#"{"kind": 3}"#, "kind"),
        (
            r#"{"kind": "stick", "length_m": -1, "morphology": {"indifference_half_width_m": 0}}"#,
            "length_m",
        ),
        (
            r#"{"kind": "stick", "length_m": 0.5, "morphology": {"indifference_half_width_m": 0.3}}"#,
            "morphology.indifference_half_width_m",
        ),
        (
            r#"{"kind": "stick", "length_m": "long", "morphology": {"indifference_half_width_m": 0}}"#,
            "length_m",
        ),
        (
            r#"{"kind": "wheel", "radius_m": 0.2, "morphology": {"indifference_half_angle_rad": 2}}"#,
            "morphology.indifference_half_angle_rad",
        ),
        (
            &format!(
                r#"{{"kind": "polyline", {line}, "segments": [{{"thumb": "either"}}, {{"thumb": "up"}}]}}"#
            ),
            "segments[1].thumb",
        ),
        (
            &format!(r#"{{"kind": "polyline", {line}, "segments": [{{"thumb": "either"}}]}}"#),
            "segments",
        ),
        (
            r#"{"kind": "polyline", "points": [[0, 0, 0], [0.3, 0, 0], [0.3, 0, 0]], "segments": [{"thumb": "either"}, {"thumb": "either"}]}"#,
            "points[2]",
        ),
        (
            r#"{"kind": "polyline", "points": [[0, 0, 0], [0.3, 0]], "segments": [{"thumb": "either"}]}"#,
            "points[1]",
        ),
        (
            &format!(
                r#"{{"kind": "polyline", {line}, "closed": true, "segments": [{{"thumb": "either"}}, {{"thumb": "either"}}]}}"#
            ),
            "segments",
        ),
    ];
    for (k, (text, field)) in table.iter().enumerate() {
        let path = dir.join(format!("tool{k}.json"));
        std::fs::write(&path, text).unwrap();
        match ToolSpec::from_file(&path) {
            Err(tool_use::ToolUseError::ToolFile {
                path: p,
                field: f,
                reason,
            }) => {
                assert_eq!(p, path);
                assert_eq!(&f, field, "{text}: {reason}");
                let message = ToolSpec::from_file(&path).unwrap_err().to_string();
                assert!(message.contains(&format!("tool{k}.json")), "{message}");
            }
            other => panic!("{text}: {other:?}"),
        }
        // The preset names the file too.
        let e = PipelineConfig::preset("icub-left", path.to_str().unwrap()).unwrap_err();
        assert!(e.to_string().contains(&format!("tool{k}.json")), "{e}");
    }
    // An unknown field, named in the reason.
    let path = dir.join("unknown.json");
    std::fs::write(
        &path,
        format!(r#"{{"kind": "polyline", {line}, "segments": [], "open": 1}}"#),
    )
    .unwrap();
    let e = ToolSpec::from_file(&path).unwrap_err().to_string();
    assert!(e.contains("unknown.json") && e.contains("open"), "{e}");
    // A missing file, and a name that is neither a tool nor a file.
    let e = ToolSpec::resolve(dir.join("missing.json").to_str().unwrap()).unwrap_err();
    assert!(e.to_string().contains("missing.json"), "{e}");
    let e = ToolSpec::resolve("hammer").unwrap_err().to_string();
    assert!(e.contains("tool") && e.contains("stick, wheel"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn config_values_that_make_a_judge_meaningless_are_refused_with_the_field_named() {
    let preset = PipelineConfig::preset("panda", "stick").unwrap();
    let arm = pipeline::arm(&preset).unwrap();
    preset.validate(&arm).unwrap();
    let check = |patch: serde_json::Value, field: &str| {
        let cfg = preset.patched(patch.clone()).unwrap();
        let e = cfg.validate(&arm).unwrap_err();
        match &e {
            tool_use::ToolUseError::Config { field: f, .. } => assert_eq!(f, field, "{patch}: {e}"),
            other => panic!("{patch}: {other}"),
        }
    };
    // The W_in scale of issue 26 (null success rates), and the tolerances.
    check(
        serde_json::json!({"tool_input_scales": {"rotation": 1e300}}),
        "tool_input_scales.rotation",
    );
    check(
        serde_json::json!({"trials": {"oracle": {"position_tolerance_m": 1e300}}}),
        "trials.oracle.position_tolerance_m",
    );
    check(
        serde_json::json!({"trials": {"oracle": {"position_tolerance_m": 0.02}}}),
        "trials.oracle.position_tolerance_m",
    );
    check(
        serde_json::json!({"trials": {"oracle": {"axis_tolerance_rad": 0.1}}}),
        "trials.oracle.axis_tolerance_rad",
    );
    check(
        serde_json::json!({"trials": {"success_position_m": 0.2}}),
        "trials.success_position_m",
    );
    check(
        serde_json::json!({"trials": {"success_axis_rad": 1.0}}),
        "trials.success_axis_rad",
    );
    check(
        serde_json::json!({"trials": {"success_axis_rad": -0.0}}),
        "trials.success_axis_rad",
    );
    // Tool ranges: bounded translation, angles at most pi.
    check(
        serde_json::json!({"data": {"tool_range": {"max_translation_m": 5.0}}}),
        "data.tool_range.max_translation_m",
    );
    check(
        serde_json::json!({"trials": {"tool_range": {"max_angle_rad": 4.0}}}),
        "trials.tool_range.max_angle_rad",
    );
    check(
        serde_json::json!({"trials": {"tool_range": {"max_translation_m": 1e300}}}),
        "trials.tool_range.max_translation_m",
    );
    // At the bounds: taken.
    let edge = preset
        .patched(serde_json::json!({"trials": {"success_position_m": 0.1, "success_axis_rad": std::f64::consts::FRAC_PI_4,
            "tool_range": {"max_translation_m": 1.0, "max_angle_rad": std::f64::consts::PI}},
            "tool_input_scales": {"rotation": 100.0}}))
        .unwrap();
    edge.validate(&arm).unwrap();
}

#[test]
fn the_embodied_fields_default_off_so_every_existing_config_reads_as_before() {
    for arm in ArmDescription::PRESETS {
        for tool in ToolSpec::NAMES {
            let cfg = PipelineConfig::preset(arm, tool).unwrap();
            assert_eq!(
                (cfg.d2_margin_m, cfg.trials_from_d2, cfg.sweep.is_none()),
                (None, false, true)
            );
            // A config written before the fields existed reads back to the same preset.
            let mut json = serde_json::to_value(&cfg).unwrap();
            for key in ["d2_margin_m", "trials_from_d2", "sweep"] {
                json.as_object_mut().unwrap().remove(key);
            }
            let back: PipelineConfig = serde_json::from_value(json).unwrap();
            assert_eq!(back, cfg, "{arm} {tool}");
        }
    }
}

#[test]
fn d2_is_the_stick_with_its_zone_widened_and_other_tools_refuse_a_margin() {
    let mut cfg = PipelineConfig::embodied_icub();
    let ToolSpec::Stick(stick) = cfg.tool else {
        panic!("the embodied preset holds a stick")
    };
    let Some(ToolSpec::Stick(wide)) = cfg.d2_tool().unwrap() else {
        panic!("a margin of 0.08 m widens the stick")
    };
    let w = stick.morphology.indifference_half_width_m;
    assert_eq!(wide.morphology.indifference_half_width_m, w + 0.08);
    // Only the zone changes: length and end thumbs stay.
    assert_eq!(wide.length_m, stick.length_m);
    assert_eq!(wide.morphology.end_thumbs, stick.morphology.end_thumbs);
    // The zone never grows past the stick's ends.
    cfg.d2_margin_m = Some(10.0);
    let Some(ToolSpec::Stick(whole)) = cfg.d2_tool().unwrap() else {
        panic!("a stick")
    };
    assert_eq!(
        whole.morphology.indifference_half_width_m,
        0.5 * stick.length_m
    );
    // No margin, or 0: D2 is D1.
    for m in [None, Some(0.0)] {
        cfg.d2_margin_m = m;
        assert_eq!(cfg.d2_tool().unwrap(), None);
    }
    let arm = pipeline::arm(&cfg).unwrap();
    for bad in [-0.01, f64::NAN, f64::INFINITY] {
        cfg.d2_margin_m = Some(bad);
        let e = cfg.validate(&arm).unwrap_err().to_string();
        assert!(e.contains("`d2_margin_m`"), "{e}");
    }
    // The wheel has two indifference sectors, not one zone to widen: refused, named.
    let mut wheel = PipelineConfig::preset("icub-left", "wheel").unwrap();
    wheel.d2_margin_m = Some(0.05);
    let e = wheel
        .validate(&ArmDescription::preset("icub-left").unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`d2_margin_m`") && e.contains("wheel"), "{e}");
    // So is a sweep along a tool that is not a stick, and a sweep of one ramp point.
    wheel.d2_margin_m = None;
    wheel.sweep = Some(tool_use::arm_sweep::ArmSweepConfig::standard());
    let e = wheel
        .validate(&ArmDescription::preset("icub-left").unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`sweep`") && e.contains("wheel"), "{e}");
    let mut one_point = PipelineConfig::embodied_icub();
    one_point.sweep.as_mut().unwrap().ramp_points = 1;
    let e = one_point.validate(&arm).unwrap_err().to_string();
    assert!(e.contains("`sweep.ramp_points`"), "{e}");
}

#[test]
fn tool_range_in_a_patch_sets_the_data_and_the_trials_and_conflicts_are_named() {
    let preset = PipelineConfig::embodied_icub();
    let range = serde_json::json!({"max_translation_m": 0.01, "max_angle_rad": 0.1});
    let cfg = preset
        .patched(serde_json::json!({"tool_range": range}))
        .unwrap();
    // The trials serve the range, the data reach 1.5 times as far.
    let r = cfg.trials.tool_range;
    assert_eq!((r.max_translation_m, r.max_angle_rad), (0.01, 0.1));
    let r = cfg.data.tool_range;
    assert_eq!(
        (r.max_translation_m, r.max_angle_rad),
        (1.5 * 0.01, 1.5 * 0.1)
    );
    // The same value twice is fine; another one is a conflict naming the key.
    preset
        .patched(serde_json::json!({"tool_range": range, "trials": {"tool_range": range}}))
        .unwrap();
    let e = preset
        .patched(serde_json::json!({
            "tool_range": range,
            "trials": {"tool_range": {"max_translation_m": 0.02, "max_angle_rad": 0.1}}
        }))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`tool_range`") && e.contains("trials.tool_range"),
        "{e}"
    );
}

#[test]
fn the_arm_sweep_refuses_nets_of_the_wrong_shape_and_a_wrong_start_posture() {
    use tool_use::arm_sweep::{ArmSweepConfig, ArmSweepSetup, run_arm_sweep};
    let arm = ArmDescription::icub_left_v2().unwrap();
    let mut sp = tool_use::state_prediction::SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(10);
    let rows = |n: usize, k: usize| -> Vec<Vec<f64>> {
        (0..n)
            .map(|i| (0..k).map(|j| 0.01 * (i * k + j) as f64).collect())
            .collect()
    };
    let tool = tool_use::coupled::train_tool_net(&sp, &[], &rows(20, 6), &rows(20, 6), 1).unwrap();
    let ik = tool_use::coupled::train_ik_net(&sp, &[], &rows(20, 6), &rows(20, 7), 1).unwrap();
    let stick = tool_use::stick_tool::Stick::paper();
    let rest = arm.rest_posture().to_vec();
    let setup = ArmSweepSetup::on_stick(tool_use::Placement::paper(), &stick, &rest);
    let cfg = ArmSweepConfig {
        settle_steps: 2,
        ramp_points: 5,
        steps_per_point: 2,
        repeats: 2,
        ..ArmSweepConfig::standard()
    };
    let r = run_arm_sweep(&cfg, &tool, &ik, &arm, &setup).unwrap();
    assert_eq!(r.e1_right_m.first(), Some(&-0.5));
    assert_eq!(r.e1_left_m.first(), Some(&0.5));
    assert_eq!(r.repeats.len(), 2);
    for d in r.arm_d1_right.iter().chain(&r.arm_d1_left) {
        assert!(d.abs() <= 1.0 + 1e-12);
    }
    assert!(run_arm_sweep(&cfg, &ik, &tool, &arm, &setup).is_err());
    let short = ArmSweepSetup {
        start_q: &rest[..6],
        ..setup
    };
    assert!(run_arm_sweep(&cfg, &tool, &ik, &arm, &short).is_err());
    let reversed = ArmSweepSetup {
        e1_range_m: [0.5, -0.5],
        ..setup
    };
    let e = run_arm_sweep(&cfg, &tool, &ik, &arm, &reversed)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sweep.e1_range_m"), "{e}");
}
