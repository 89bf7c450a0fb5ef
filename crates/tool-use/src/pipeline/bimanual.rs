//! Both arms on one stick (paper Sect. 3.1, Fig. 3) as a pipeline: the config of the same shape
//! as [`super::PipelineConfig`] for the two arms ([`BimanualPipelineConfig`], preset
//! [`BimanualPipelineConfig::icub_v2`]), its data, the bimanual coupled model and its trials,
//! each a call of [`crate::bimanual`].
//!
//! The preset's stick lies across the body, along root +y, centred on the sagittal plane, so the
//! right arm's reach is the mirror image of the left's (`docs/frames.md`, "The right arm"). Its
//! line was chosen from the left arm's measured graspability (`docs/REPRODUCTION.md`, "Both
//! arms"): the line with the longest run of points where the left hand holds the stick with its
//! thumb pointing away from the middle, which the mirror gives the right hand too. Each hand's
//! zone is that run; the morphology is [`BimanualStick`]'s (each thumb away from the other hand).

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::{GaussianFamily, SequenceFamily, SpConfig};
use stick_tool::{BimanualStick, Hand, ToolConfigRange};

use crate::bimanual::{
    AXIS_BLOCKS, BimanualArms, BimanualDataStats, BimanualModel, BimanualSample, BimanualSummary,
    BimanualTrial,
};
use crate::data::GraspDataConfig;
use crate::trials::{GraspTrialConfig, StartPostures};
use crate::{ApproachConfig, CoupledConfig, Placement, ToolUseError};

/// Everything a run of both arms on one stick needs (the one-arm [`super::PipelineConfig`]'s
/// fields for a [`BimanualStick`] and two arms).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BimanualPipelineConfig {
    /// The stick's nominal pose in the root frame.
    pub placement: Placement,
    /// The stick, the hands' zones and their minimum separation.
    pub tool: BimanualStick,
    /// The grasp data (D1 of the tool ELM, and per hand D2 of its IK ELM; its `tool_range` is
    /// the tool ELM's training range).
    pub data: GraspDataConfig,
    /// The bimanual tool ELM (6 -> 12).
    pub tool_net: SpConfig,
    /// Each arm's IK ELM.
    pub ik_net: SpConfig,
    /// Wide sequences of the IK ELMs with their own row weight (None: none).
    pub ik_wide_family: Option<GaussianFamily>,
    /// Approach sequences of all nets.
    pub approach: ApproachConfig,
    /// How the coupled model is iterated.
    pub coupled: CoupledConfig,
    /// The bimanual grasp trials (from both rest postures).
    pub trials: GraspTrialConfig,
    /// Network seeds, one model and one set of trials each.
    pub seeds: Vec<u64>,
}

/// The preset's stick line: through (-0.35, 0, 0.175) m along root +y, tool z up.
pub fn bimanual_placement() -> Placement {
    // Constant unit axes (the doctest of `BimanualPipelineConfig::icub_v2` runs it).
    Placement::through(DVec3::new(-0.35, 0.0, 0.175), DVec3::Y, DVec3::Z)
        .expect("the preset's axes are valid")
}

/// The preset's stick: 0.5 m, the left hand on [-0.225, -0.075] m, the right on
/// [0.075, 0.225] m (the measured runs), at least 0.10 m apart.
pub fn bimanual_tool() -> BimanualStick {
    BimanualStick {
        length_m: 0.5,
        left_zone_m: [-0.225, -0.075],
        right_zone_m: [0.075, 0.225],
        min_separation_m: 0.10,
    }
}

/// The bimanual tool ELM: the paper's S = 7, K = 5, Sigma = 0.001 I, dt = 1, W_in ~
/// U(-0.2, 0.2), both grasp axes renormalised in every training point, R = 300: on this range it
/// reaches the grasps as R = 500 and 700 do (5 seeds, with R = 300 IK ELMs: success 98.9-100% of
/// the oracle-reachable trials, medians 0.05-0.07 cm) for less training (`docs/REPRODUCTION.md`,
/// "Both arms").
pub fn bimanual_tool_net() -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    for block in AXIS_BLOCKS {
        sp = sp.with_unit_block(block);
    }
    sp.elm = sp.elm.with_input_weight_scale(0.2).with_n_hidden(300);
    sp
}

/// Each arm's IK ELM: the embodied IK ELM ([`super::embodied_ik_net`]: the paper's 7 local
/// sequences, dt = 1, alpha = 1e-6) with R = 300. The 7-joint arm on a 15 cm zone needs less
/// than the 10-joint arm on the embodied stick: R = 300 reaches the grasps as R = 500 and 800 do
/// (5 seeds: success 98.9-100% of the oracle-reachable trials, medians 0.05-0.07 cm against
/// 0.04-0.06 cm at R = 500) for half the training (`docs/REPRODUCTION.md`, "Both arms").
pub fn bimanual_ik_net() -> SpConfig {
    let mut sp = super::embodied_ik_net();
    sp.elm = sp.elm.with_n_hidden(300);
    sp
}

impl BimanualPipelineConfig {
    /// The iCub's two arms v2, torso blocked ([`BimanualArms::icub_v2`]): the stick of
    /// [`bimanual_tool`] at [`bimanual_placement`], tool poses within +-2 cm and +-5 deg (the
    /// largest candidate range at which at least 95% of tool poses leave both hands a reachable
    /// grasp in their zones, `examples/bimanual_range.rs` of `hysteresis-experiments`), 1000
    /// samples (seed 31), [`bimanual_tool_net`], [`bimanual_ik_net`] with the embodied IK ELM's
    /// wide sequences ([`super::ik_wide_family`]), 2 approach sequences, 100 trials per seed
    /// (seed 41), network seeds 1-5.
    ///
    /// ```
    /// use tool_use::bimanual::BimanualArms;
    /// use tool_use::pipeline::BimanualPipelineConfig;
    /// let c = BimanualPipelineConfig::icub_v2();
    /// c.validate(&BimanualArms::icub_v2()?)?;
    /// // The data reach 1.5 times as far as the trials test (and the model serves).
    /// assert_eq!(c.data.tool_range.max_translation_m, 1.5 * c.trials.tool_range.max_translation_m);
    /// # Ok::<(), tool_use::ToolUseError>(())
    /// ```
    pub fn icub_v2() -> Self {
        let tool_range = ToolConfigRange {
            max_translation_m: 0.02,
            max_angle_rad: 5f64.to_radians(),
        };
        let data_range = super::data_range_for(tool_range);
        Self {
            placement: bimanual_placement(),
            tool: bimanual_tool(),
            data: GraspDataConfig::standard(data_range, 31),
            tool_net: bimanual_tool_net(),
            ik_net: bimanual_ik_net(),
            ik_wide_family: Some(super::ik_wide_family()),
            approach: ApproachConfig::standard(),
            coupled: CoupledConfig::standard(),
            trials: GraspTrialConfig::standard(tool_range, 41),
            seeds: vec![1, 2, 3, 4, 5],
        }
    }

    /// This config with the fields of `patch` on top at every depth (a `tool_range` sets the
    /// data's and the trials', [`super::expand_tool_range`]).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn patched(&self, mut patch: serde_json::Value) -> Result<Self, ToolUseError> {
        super::expand_tool_range(&mut patch, "")?;
        crate::patch::patched(self, patch).map_err(|e| ToolUseError::config(e.field, e.reason))
    }

    /// Checks every part against the arms (each hand's joint count from its arm).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, arms: &BimanualArms) -> Result<(), ToolUseError> {
        self.placement.validate("placement")?;
        self.tool
            .validate()
            .map_err(|e| ToolUseError::config("tool", e.to_string()))?;
        for hand in Hand::BOTH {
            let dof = arms.arm(hand).dof();
            self.data.validate("data", dof)?;
            self.trials.validate("trials", dof)?;
            if let Some(w) = &self.ik_wide_family {
                w.validate(6, dof)
                    .map_err(|e| ToolUseError::config("ik_wide_family", e.to_string()))?;
            }
        }
        self.coupled.validate("coupled")?;
        for (name, sp) in [("tool_net", &self.tool_net), ("ik_net", &self.ik_net)] {
            sp.validate()
                .map_err(|e| ToolUseError::config(name, e.to_string()))?;
        }
        self.approach.validate("approach")?;
        if self.seeds.is_empty() {
            return Err(ToolUseError::config("seeds", "needs at least one seed"));
        }
        Ok(())
    }
}

/// The bimanual data of a run: each sample a tool pose and a grasp per hand, both reached by
/// their arm's solver ([`crate::bimanual::generate`]).
///
/// # Errors
/// The config's errors; [`ToolUseError::Generation`] for a stick out of the arms' reach.
pub fn generate_bimanual(
    cfg: &BimanualPipelineConfig,
    arms: &BimanualArms,
) -> Result<(Vec<BimanualSample>, BimanualDataStats), ToolUseError> {
    cfg.validate(arms)?;
    crate::bimanual::generate(arms, &cfg.tool, &cfg.placement, &cfg.data)
}

/// Trains the bimanual coupled model of network seed `seed`: the tool ELM with approach
/// sequences from both hands' rest grasps, then the left arm's IK ELM and the right's, each with
/// approach sequences from its rest posture and the wide sequences.
///
/// # Errors
/// The training errors.
pub fn train_bimanual(
    cfg: &BimanualPipelineConfig,
    arms: &BimanualArms,
    samples: &[BimanualSample],
    seed: u64,
) -> Result<BimanualModel, ToolUseError> {
    let a = &cfg.approach;
    let mut rest = Vec::with_capacity(2);
    for hand in Hand::BOTH {
        let arm = arms.arm(hand);
        let (g, _) = arm.grasp_of(arm.rest_posture())?;
        rest.push(cfg.placement.grasp_to_tool(&g));
    }
    let tool_approach = a.grasp_family(&rest);
    let tool_net =
        crate::bimanual::train_tool_net(&cfg.tool_net, &[&tool_approach], samples, seed)?;
    let train_ik = |hand: Hand| {
        let ik_approach = a.posture_family(arms.arm(hand).rest_posture());
        let mut families: Vec<&dyn SequenceFamily> = vec![&ik_approach];
        if let Some(w) = &cfg.ik_wide_family {
            families.push(w);
        }
        crate::bimanual::train_ik_net(&cfg.ik_net, &families, samples, hand, seed)
    };
    let left = train_ik(Hand::Left)?;
    let right = train_ik(Hand::Right)?;
    let outline =
        stick_tool::Tool::outline(&cfg.tool.hand(Hand::Left), &stick_tool::ToolConfig::NOMINAL);
    BimanualModel::new(tool_net, [left, right], cfg.placement, cfg.coupled, arms)?
        .with_tool_outline(outline)
        .with_domain(crate::ModelDomain {
            tool: cfg.tool,
            // The served range: the trials' within the data's (as the one-arm model's).
            tool_range: super::narrower(cfg.trials.tool_range, cfg.data.tool_range),
            judge: cfg.trials.rule(),
        })
}

/// One network seed's bimanual trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualTrials {
    /// Where the robot started.
    pub start: String,
    /// The summary (both hands, each hand, the oracle).
    #[serde(flatten)]
    pub summary: BimanualSummary,
    /// Every trial.
    pub trials: Vec<BimanualTrial>,
    /// The same from both rest postures at the 64 corners of the trials' range
    /// ([`crate::bimanual::run_corner_trials`]), if `trials.corners` (itself without
    /// `corners`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corners: Option<Box<BimanualTrials>>,
}

/// The bimanual trials of one trained model from both rest postures (trial seed
/// `trials.seed + seed`), and at the range's corners if `trials.corners`.
///
/// # Errors
/// The trials' errors.
pub fn run_bimanual_trials(
    cfg: &BimanualPipelineConfig,
    arms: &BimanualArms,
    model: &BimanualModel,
    seed: u64,
) -> Result<BimanualTrials, ToolUseError> {
    let trials_cfg = GraspTrialConfig {
        seed: cfg.trials.seed.wrapping_add(seed),
        ..cfg.trials.clone()
    };
    let trials =
        crate::bimanual::run_trials(model, arms, &cfg.tool, &trials_cfg, &StartPostures::Rest)?;
    let corners = if cfg.trials.corners {
        let trials = crate::bimanual::run_corner_trials(
            model,
            arms,
            &cfg.tool,
            &trials_cfg,
            &StartPostures::Rest,
        )?;
        Some(Box::new(BimanualTrials {
            start: "rest postures, the 64 corners of the tool-pose range".to_owned(),
            summary: BimanualSummary::of(&trials),
            trials,
            corners: None,
        }))
    } else {
        None
    };
    Ok(BimanualTrials {
        start: "rest postures".to_owned(),
        summary: BimanualSummary::of(&trials),
        trials,
        corners,
    })
}
