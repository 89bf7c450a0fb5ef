//! The embodied iCub stick: the reproduction's tool use on the arm (`cargo xtask reproduce`'s
//! `tool_use`) as a preset of the pipeline, [`PipelineConfig::embodied_icub`].
//!
//! The paper's 1 m stick at the nominal pose is mostly out of the left arm's reach, and where it
//! is in reach the arm holds only one thumb direction (`docs/frames.md`, "Where the left arm
//! can grasp a stick"). The embodied stick is chosen by a rule over measured graspability
//! (`hysteresis_experiments::graspability_report::choose_embodied`): the line with the longest
//! span where the arm holds both thumb directions, with one direction only near each end. The
//! preset is that choice: the arm with the torso released (10 joints), a 0.525 m stick tilted
//! down toward the robot's right, which the arm can hold with both thumb directions over its
//! middle +-0.2125 m and near each end only with the thumb pointing away from the middle
//! (`EndThumbs::Outward`, the mirror of the paper's handle). Its morphology allows both
//! directions over +-0.13125 m (the paper's proportion; shorter end zones do not flip) and only
//! the outward thumb beyond.

use glam::DVec3;
use state_prediction::{GaussianFamily, SpConfig, Variance};
use stick_tool::{EndThumbs, GraspMorphology, Stick, ToolConfigRange};

use super::{AttractorConfig, PipelineConfig, ToolSpec};
use crate::arm_sweep::ArmSweepConfig;
use crate::data::GraspDataConfig;
use crate::trials::GraspTrialConfig;
use crate::{ApproachConfig, CoupledConfig, FineIkConfig, GraspAxisSequences, Placement};

/// The embodied stick's line: through (-0.220, -0.331, 0.055) m along (0, 0.5, -0.87), the
/// stick centred 0.1 m along it (the middle of the span where both thumb directions are
/// reachable), tool z toward root +x.
pub fn embodied_placement() -> Placement {
    let axis = DVec3::new(0.0, 0.5, -0.87).normalize();
    let centre = DVec3::new(-0.220, -0.331, 0.055) + 0.1 * axis;
    // Constant axes, orthogonal to within 1e-3, which `through` accepts (the doctest of
    // `PipelineConfig::embodied_icub` runs it).
    Placement::through(centre, axis, DVec3::X).expect("the preset's axes are valid")
}

/// The embodied tool ELM: [`crate::coupled::tool_net_preset`] with per-input W_in scales that
/// undo the input scaling of the small tool-pose range. With theta within +-10 deg the data's
/// e_2, e_3 and d_2, d_3 span a third of what they span at +-30 deg, so the scaling to [-1, 1]
/// multiplies them about 3x more, and the grasp-axis family's rows near the forbidden thumb
/// direction land far outside the data, where they no longer shape the flow: no flip. W_in 0.15
/// on p, 0.2 on e_1 and d_1, 0.064 on e_2, e_3 and 0.07 on d_2, d_3 (0.2 x the ratio of the two
/// ranges) restore it (measured, `docs/REPRODUCTION.md`). R = 700: on this small tool-pose range
/// it reaches the grasp as well as R = 1000 (grasp trials from rest 97-99% against 96-98% on 5
/// seeds, the same loop) at half the cost of the ridge sums.
pub fn embodied_tool_net() -> SpConfig {
    let mut sp = crate::coupled::tool_net_preset();
    sp.elm = sp.elm.with_n_hidden(700);
    sp.elm = sp.elm.with_input_weight_scales(vec![
        0.15, 0.15, 0.15, 0.15, 0.15, 0.15, // p = (s, theta)
        0.2, 0.064, 0.064, // e_1, e_2, e_3
        0.2, 0.07, 0.07, // d_1, d_2, d_3
    ]);
    sp
}

/// The embodied IK ELM: the paper's 7 local sequences per sample (Sigma = 0.001 I, K = 5),
/// dt = 1 as the reproduction's IK preset, R = 800, alpha = 1e-6. The Table 1 preset's 3 wide
/// sequences have row weight 1 and cost accuracy at the samples (grasp trials from rest: median
/// 0.19 against 0.10 cm without them, measured); [`ik_wide_family`] brings them back with row
/// weight 0.3. R = 800 and 7 sequences reach the grasps as well as R = 1000 and 10 (98-99%
/// against 96-99% of trials from rest, 5 seeds) for 30% less training.
pub fn embodied_ik_net() -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(800);
    sp
}

/// The IK ELM's wide sequences ([`PipelineConfig::ik_wide_family`]): 3 per sample, K = 5,
/// variance 0.3 rad^2 per joint, row weight 0.3 (the Table 1 preset's wide sequences at a third
/// of their weight; `docs/REPRODUCTION.md`), which widen its basins (the arm follows the tool
/// ELM's flip) without pulling much on the fit at the samples.
pub fn ik_wide_family() -> GaussianFamily {
    GaussianFamily {
        n_sequences: 3,
        n_steps: 5,
        weight: 0.3,
        variance: Variance::Isotropic(0.3),
        unit_blocks: Vec::new(),
    }
}

impl PipelineConfig {
    /// The embodied iCub stick (module docs): arm `icub-left-torso`, the 0.525 m stick with
    /// outward end thumbs at [`embodied_placement`], tool poses within +-2.5 cm and +-10 deg,
    /// 1000 samples (seed 11) with D2 from the zone widened by 0.08 m
    /// ([`PipelineConfig::d2_margin_m`]), the tool ELM [`embodied_tool_net`] with its explicit
    /// W_in scales (`tool_input_scales` null), the IK ELM [`embodied_ik_net`] with
    /// [`ik_wide_family`], 2 approach sequences, 3 grasp-axis sequences per sample (K = 20, row
    /// weight 0.1), the fine IK stage, 100 trials per seed from rest and from D2 (seed 21),
    /// Fig. 9 left in the arm ([`ArmSweepConfig::standard`]), network seeds 1-5.
    ///
    /// ```
    /// use tool_use::pipeline::{PipelineConfig, ToolSpec};
    /// let c = PipelineConfig::embodied_icub();
    /// assert_eq!(c.arm, "icub-left-torso");
    /// assert_eq!(c.d2_margin_m, Some(0.08));
    /// assert!(c.tool_input_scales.is_none() && c.trials_from_d2 && c.sweep.is_some());
    /// assert!(matches!(c.tool, ToolSpec::Stick(s) if s.length_m == 0.525));
    /// let arm = tool_use::pipeline::arm(&c)?;
    /// c.validate(&arm)?;
    /// # Ok::<(), tool_use::ToolUseError>(())
    /// ```
    pub fn embodied_icub() -> Self {
        // The rule's stick (length 0.525 m, outward thumbs), its indifference narrowed from the
        // arm's both-thumb span (+-0.2125 m) to half the half-length, the paper's proportion
        // (0.25 of 0.5 m): with 5 cm end zones no training tried makes the tool ELM flip.
        let stick = Stick {
            length_m: 0.525,
            morphology: GraspMorphology {
                indifference_half_width_m: 0.13125,
                end_thumbs: EndThumbs::Outward,
            },
        };
        let tool_range = ToolConfigRange {
            max_translation_m: 0.025,
            max_angle_rad: 10f64.to_radians(),
        };
        // The data reach 1.5 times as far as the trials test, so that the range's corners lie
        // inside them (DATA_RANGE_FACTOR).
        let data_range = super::data_range_for(tool_range);
        Self {
            arm: "icub-left-torso".to_owned(),
            rest_posture: None,
            turn_centres_rad: None,
            tool: ToolSpec::Stick(stick),
            placement: embodied_placement(),
            data: GraspDataConfig::standard(data_range, 11),
            tool_net: embodied_tool_net(),
            tool_input_scales: None,
            ik_net: embodied_ik_net(),
            ik_wide_family: Some(ik_wide_family()),
            approach: ApproachConfig::standard(),
            morphology_family: Some(GraspAxisSequences {
                n_steps: 20,
                weight: 0.1,
                ..GraspAxisSequences::standard()
            }),
            coupled: CoupledConfig::standard(),
            ik_refinement: Some(FineIkConfig::standard()),
            trials: GraspTrialConfig::standard(tool_range, 21),
            seeds: vec![1, 2, 3, 4, 5],
            attractor: AttractorConfig::standard(),
            d2_margin_m: Some(0.08),
            trials_from_d2: true,
            sweep: Some(ArmSweepConfig::standard()),
        }
    }
}
