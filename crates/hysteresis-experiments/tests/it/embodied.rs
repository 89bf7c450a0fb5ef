//! The tool-use configs of the reproduction: the pipeline's config under `tool_use`, its
//! refusals named under `tool_use.`, and a file's `tool_use.tool_range` reaching the experiment.

use hysteresis_experiments::config::ExperimentConfig;

fn err(f: &dyn Fn(&mut ExperimentConfig)) -> String {
    let mut cfg = ExperimentConfig::paper();
    f(&mut cfg);
    cfg.validate().unwrap_err().to_string()
}

#[test]
fn bad_tool_use_values_are_errors_that_name_the_field() {
    ExperimentConfig::paper().validate().unwrap();
    for bad in [-0.01, f64::NAN, f64::INFINITY] {
        let e = err(&|c| c.tool_use.d2_margin_m = Some(bad));
        assert!(e.contains("`tool_use.d2_margin_m`"), "{e}");
    }
    let e = err(&|c| {
        if let Some(w) = &mut c.tool_use.ik_wide_family {
            w.variance = state_prediction::Variance::Isotropic(-1.0);
        }
    });
    assert!(e.contains("`tool_use.ik_wide_family`"), "{e}");
    let e = err(&|c| c.tool_use.trials.n_trials = 0);
    assert!(e.contains("`tool_use.trials.n_trials`"), "{e}");
    // The joint count comes from the arm the config names (no 7 or 10 written down): the
    // 7-joint arm validates, and an unknown arm is refused, named.
    let mut cfg = ExperimentConfig::paper();
    cfg.tool_use.arm = "icub-left".into();
    cfg.validate().unwrap();
    let e = err(&|c| c.tool_use.arm = "nao".into());
    assert!(e.contains("nao"), "{e}");
    // What the report needs of the pipeline.
    let e = err(&|c| c.tool_use.sweep = None);
    assert!(e.contains("`tool_use.sweep`"), "{e}");
    let e = err(&|c| c.tool_use.trials_from_d2 = false);
    assert!(e.contains("`tool_use.trials_from_d2`"), "{e}");
    let e = err(&|c| c.tool_use.seeds = vec![9]);
    assert!(e.contains("`tool_use.seeds`"), "{e}");
    let e = err(&|c| {
        c.tool_use.tool = tool_use::pipeline::ToolSpec::named("wheel", "icub-left").unwrap()
    });
    assert!(
        e.contains("`tool_use.tool`") || e.contains("tool_use."),
        "{e}"
    );
}

#[test]
fn the_reproductions_tool_use_is_the_pipelines_embodied_preset() {
    let cfg = ExperimentConfig::paper();
    let mut preset = tool_use::pipeline::PipelineConfig::embodied_icub();
    preset.seeds = cfg.network_seeds.clone();
    assert_eq!(cfg.tool_use, preset);
}

#[test]
fn a_config_files_tool_range_changes_the_experiment_not_only_the_report() {
    let dir = std::env::temp_dir().join(format!("tool-range-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("range.json");
    std::fs::write(
        &path,
        r#"{"network_seeds": [1], "tool_use": {"tool_range": {"max_translation_m": 0.01, "max_angle_rad": 0.05}}}"#,
    )
    .unwrap();
    let cfg = ExperimentConfig::from_file(&path).unwrap();
    // The range the trials' tool poses are drawn in, and the data's, 1.5 times as wide: what
    // runs.
    let r = cfg.tool_use.trials.tool_range;
    assert_eq!((r.max_translation_m, r.max_angle_rad), (0.01, 0.05));
    let r = cfg.tool_use.data.tool_range;
    assert_eq!(
        (r.max_translation_m, r.max_angle_rad),
        (1.5 * 0.01, 1.5 * 0.05)
    );
    // The network seeds reach the tool use.
    assert_eq!(cfg.tool_use.seeds, vec![1]);
    // A range that says otherwise than the data's is refused, named, with the file.
    std::fs::write(
        &path,
        r#"{"tool_use": {"tool_range": {"max_translation_m": 0.01, "max_angle_rad": 0.05},
            "data": {"tool_range": {"max_translation_m": 0.02, "max_angle_rad": 0.05}}}}"#,
    )
    .unwrap();
    let e = ExperimentConfig::from_file(&path).unwrap_err().to_string();
    assert!(
        e.contains("`tool_use.tool_range`") && e.contains("range.json"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_set_of_grasp_trials_round_trips_through_json_with_one_key_per_field() {
    use hysteresis_experiments::embodied::GraspTrials;
    use tool_use::trials::{GraspTrial, GraspTrialSummary};
    let hand = r#"{"position":[-0.2,-0.3,0.05],"axis":[0.0,0.5,-0.866],"position_cm":0.2,
        "axis_deg":1.5,"thumb_allowed":true,"family":1}"#;
    let trial: GraspTrial = serde_json::from_str(&format!(
        r#"{{"tool_pose":[0.01,0,0,0,0.1,0],"q0":[0,0,0],"q":[0.1,0.2,0.3],
        "stick":[[-0.25,-0.45,0.15],[-0.17,-0.13,-0.25]],"hand":{hand},"position_cm":0.2,
        "axis_deg":1.5,"success":true,"target":[-0.2,-0.3,0.05,0,0.5,-0.866],"steps":300,
        "converged":true,"diverged":false,
        "oracle":{{"reached":true,"q":[0.1,0.2,0.3],"hand":{hand}}}}}"#
    ))
    .unwrap();
    let set = GraspTrials {
        start: "rest posture".into(),
        summary: GraspTrialSummary::of(std::slice::from_ref(&trial)),
        trials: vec![trial],
    };
    let json = serde_json::to_string(&set).unwrap();
    // The summary is flattened beside the list of trials: no key may appear twice.
    assert_eq!(json.matches("\"trials\":").count(), 1, "{json}");
    let back: GraspTrials = serde_json::from_str(&json).unwrap();
    assert_eq!(back, set);
    assert_eq!(back.summary.n_trials, 1);
}

#[test]
fn bad_bimanual_values_are_errors_that_name_the_field() {
    ExperimentConfig::paper().validate().unwrap();
    let e = err(&|c| c.bimanual.tool.min_separation_m = 0.2);
    assert!(e.contains("`bimanual.tool`"), "{e}");
    let e = err(&|c| c.bimanual.tool.left_zone_m = [-0.3, -0.1]);
    assert!(e.contains("`bimanual.tool`"), "{e}");
    let e = err(&|c| c.bimanual.approach.n_steps = 1);
    assert!(e.contains("`bimanual.approach"), "{e}");
    let e = err(&|c| c.bimanual.trials.n_trials = 0);
    assert!(e.contains("`bimanual.trials.n_trials`"), "{e}");
    let e = err(&|c| c.bimanual.placement.tool_x_in_root = glam::DVec3::ZERO);
    assert!(e.contains("`bimanual.placement"), "{e}");
    let e = err(&|c| c.bimanual.seeds = vec![7]);
    assert!(e.contains("`bimanual.seeds`"), "{e}");
    // The reproduction's bimanual config is the pipeline's preset.
    assert_eq!(
        ExperimentConfig::paper().bimanual,
        tool_use::pipeline::BimanualPipelineConfig::icub_v2()
    );
    // A partial patch takes the preset's values for what it leaves out, and its tool_range
    // reaches the trials and, 1.5 times as wide, the data.
    let cfg = tool_use::pipeline::BimanualPipelineConfig::icub_v2()
        .patched(serde_json::json!({
            "tool": {"left_zone_m": [-0.2, -0.1]},
            "tool_range": {"max_translation_m": 0.01, "max_angle_rad": 0.05}
        }))
        .unwrap();
    assert_eq!(cfg.tool.left_zone_m, [-0.2, -0.1]);
    assert_eq!(cfg.tool.right_zone_m, [0.075, 0.225]);
    assert_eq!(cfg.trials.tool_range.max_translation_m, 0.01);
    assert_eq!(cfg.data.tool_range.max_translation_m, 1.5 * 0.01);
}
