//! Trials at the corners of the tool-pose range: one per corner, judged as the drawn ones.

use std::collections::BTreeSet;

use stick_tool::ToolConfigRange;
use tool_use::pipeline::{self, PipelineConfig};
use tool_use::trials::{StartPostures, run_corner_trials, run_grasp_trials};

#[test]
fn corner_trials_visit_every_corner_once_and_leave_the_drawn_trials_alone() {
    // A small Panda run: enough to judge trials, not to grasp well.
    let cfg = PipelineConfig::preset("panda", "stick")
        .unwrap()
        .patched(serde_json::json!({
            "data": {"n_samples": 80},
            "tool_net": {"elm": {"n_hidden": 40}},
            "ik_net": {"elm": {"n_hidden": 40}},
            "ik_refinement": null,
            "trials": {"n_trials": 10},
            "seeds": [1]
        }))
        .unwrap();
    let arm = pipeline::arm(&cfg).unwrap();
    let (samples, _) = pipeline::generate_data(&cfg, &arm).unwrap();
    let model = pipeline::train(&cfg, &arm, &samples, 1).unwrap();
    let corners =
        run_corner_trials(&model, &arm, &cfg.tool, &cfg.trials, &StartPostures::Rest).unwrap();
    assert_eq!(corners.len(), ToolConfigRange::N_CORNERS);
    let r = cfg.trials.tool_range;
    let seen: BTreeSet<Vec<i8>> = corners
        .iter()
        .map(|t| {
            // Every component at one of its bounds, to the bit.
            let bounds = [
                r.max_translation_m,
                r.max_translation_m,
                r.max_translation_m,
            ]
            .into_iter()
            .chain([r.max_angle_rad; 3]);
            t.tool_pose
                .iter()
                .zip(bounds)
                .map(|(v, b)| {
                    assert!(v.abs() == b, "{v} is not +-{b}");
                    v.signum() as i8
                })
                .collect()
        })
        .collect();
    assert_eq!(seen.len(), 64, "every corner once");
    // Judged as the drawn trials: success is the rule applied to the hand's FK errors.
    for t in &corners {
        assert_eq!(
            t.success,
            t.hand.position_cm <= 100.0 * cfg.trials.success_position_m
                && t.hand.axis_deg <= cfg.trials.success_axis_rad.to_degrees()
        );
    }
    // The pipeline's run holds them apart from the drawn trials, which are the ones
    // run_grasp_trials gives without corners.
    let run = pipeline::run_trials(&cfg, &arm, &model, 1).unwrap();
    let mut cfg_seeded = cfg.trials.clone();
    cfg_seeded.seed = cfg.trials.seed + 1;
    let drawn =
        run_grasp_trials(&model, &arm, &cfg.tool, &cfg_seeded, &StartPostures::Rest).unwrap();
    assert_eq!(run.trials, drawn);
    assert_eq!(run.corners.as_ref().unwrap().trials.len(), 64);
    assert_eq!(run.summary.n_trials, 10);
}
