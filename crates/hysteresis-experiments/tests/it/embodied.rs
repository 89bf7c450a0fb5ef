//! The embodied experiment's config: D2's widened stick and the checks that name their field.

use hysteresis_experiments::embodied::{EmbodiedConfig, d2_stick};

#[test]
fn d2_is_drawn_on_the_stick_with_the_zone_widened_by_the_margin() {
    let mut cfg = EmbodiedConfig::preset();
    let w = cfg.stick.morphology.indifference_half_width_m;
    let wide = d2_stick(&cfg);
    assert_eq!(
        wide.morphology.indifference_half_width_m,
        w + cfg.d2_margin_m
    );
    // Only the zone changes: length and end thumbs stay.
    assert_eq!(wide.length_m, cfg.stick.length_m);
    assert_eq!(wide.morphology.end_thumbs, cfg.stick.morphology.end_thumbs);
    // The zone never grows past the stick's ends.
    cfg.d2_margin_m = 10.0;
    assert_eq!(
        d2_stick(&cfg).morphology.indifference_half_width_m,
        0.5 * cfg.stick.length_m
    );
    // No margin: D2's stick is D1's.
    cfg.d2_margin_m = 0.0;
    assert_eq!(d2_stick(&cfg), cfg.stick);
}

#[test]
fn bad_embodied_values_are_errors_that_name_the_field() {
    let err = |f: &dyn Fn(&mut EmbodiedConfig)| {
        let mut cfg = EmbodiedConfig::preset();
        f(&mut cfg);
        cfg.validate("tool_use").unwrap_err().to_string()
    };
    EmbodiedConfig::preset().validate("tool_use").unwrap();
    for bad in [-0.01, f64::NAN, f64::INFINITY] {
        assert!(err(&|c| c.d2_margin_m = bad).contains("tool_use.d2_margin_m"));
    }
    assert!(
        err(&|c| {
            if let Some(w) = &mut c.ik_wide_family {
                w.variance = state_prediction::Variance::Isotropic(-1.0);
            }
        })
        .contains("tool_use.ik_wide_family")
    );
    // A partial config takes the preset's values for what it leaves out.
    let cfg: EmbodiedConfig = serde_json::from_str(r#"{"d2_margin_m": 0.05}"#).unwrap();
    assert_eq!(cfg.d2_margin_m, 0.05);
    assert_eq!(cfg.ik_wide_family, EmbodiedConfig::preset().ik_wide_family);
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
    use hysteresis_experiments::bimanual::BimanualConfig;
    let err = |f: &dyn Fn(&mut BimanualConfig)| {
        let mut cfg = BimanualConfig::preset();
        f(&mut cfg);
        cfg.validate("bimanual").unwrap_err().to_string()
    };
    BimanualConfig::preset().validate("bimanual").unwrap();
    assert!(err(&|c| c.tool.min_separation_m = 0.2).contains("bimanual.tool"));
    assert!(err(&|c| c.tool.left_zone_m = [-0.3, -0.1]).contains("bimanual.tool"));
    assert!(err(&|c| c.approach.n_steps = 1).contains("bimanual.approach"));
    assert!(err(&|c| c.trials.n_trials = 0).contains("bimanual.trials.n_trials"));
    assert!(
        err(&|c| c.placement.tool_x_in_root = glam::DVec3::ZERO).contains("bimanual.placement")
    );
    // A partial config takes the preset's values for what it leaves out.
    let cfg: BimanualConfig = serde_json::from_str(
        r#"{"tool": {"length_m": 0.5, "left_zone_m": [-0.2, -0.1],
            "right_zone_m": [0.1, 0.2], "min_separation_m": 0.1}}"#,
    )
    .unwrap();
    assert_eq!(cfg.tool.left_zone_m, [-0.2, -0.1]);
    assert_eq!(cfg.tool_range, BimanualConfig::preset().tool_range);
}
