//! The experiment config: every hyperparameter and seed of a reproduction, in one serde struct.

use std::path::Path;

use serde::{Deserialize, Serialize};
use state_prediction::SpConfig;
use tool_use::ArmDescription;
use tool_use::pipeline::{BimanualPipelineConfig, PipelineConfig};
use tool_use::{AlongAxisSequences, ExtraFamily, GraspAxisSequences};

use crate::ExperimentError;
use crate::dataset::ToolDataConfig;
use crate::fig5::Fig5Config;
use crate::fig6::Fig6Config;
use crate::fig7::Fig7Config;
use crate::fig8::Fig8Config;
use crate::fig9::HysteresisConfig;
use crate::fig9_right::Fig9RightConfig;
use crate::io::read_text;
use crate::model::{CommitteeConfig, CrossFamilySequences, IkRefinement, StartSequences};
use crate::placement::Placement;
use crate::robot_data::RobotDataConfig;
use crate::table1::Table1Config;

/// Everything `cargo xtask reproduce` uses. [`ExperimentConfig::paper`] is the paper's setting
/// where the paper states it and the project's documented reading where it does not
/// (`docs/REPRODUCTION.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "ExperimentConfig::paper", deny_unknown_fields)]
pub struct ExperimentConfig {
    /// D1, the tool dataset (Sect. 4.1).
    pub tool_data: ToolDataConfig,
    /// D2, the robot dataset and its test set (Sect. 4.2).
    pub robot_data: RobotDataConfig,
    /// The nominal stick pose in the root frame (where the two ELMs meet).
    pub placement: Placement,
    /// The tool ELM: state prediction and ELM hyperparameters (S, K, Sigma, dt, R, alpha, ...).
    pub tool_net: SpConfig,
    /// Extra sequence families of the tool ELM (own K, own row weight; not in the paper):
    /// Gaussian, along-axis or grasp-axis ([`ExtraFamily`]); the preset's are
    /// [`tool_families_preset`].
    #[serde(default)]
    pub tool_families: Vec<ExtraFamily>,
    /// How many tool ELMs run as one (M) and their seeds ([`CommitteeConfig`]; not in the
    /// paper, whose tool ELM is one net: `{"size": 1}`). Every tool-ELM protocol (Fig. 5-7,
    /// Fig. 9 left and its Eq. 7-8 run, the variants) runs on the committee.
    pub tool_committee: CommitteeConfig,
    /// The IK ELM: state prediction and ELM hyperparameters.
    pub ik_net: SpConfig,
    /// How many IK ELMs run as one (M) and their seeds ([`CommitteeConfig`]; not in the paper,
    /// whose IK ELM is one net: `{"size": 1}`). Table 1, Fig. 9 right and the Eq. 7-8 run of
    /// Fig. 9 left run on the committee. The preset's M = 2 lowers Table 1's means; without the
    /// cross-family sequences it would lose Fig. 9 right's loop (`docs/REPRODUCTION.md`,
    /// Table 1).
    pub ik_committee: CommitteeConfig,
    /// Extra sequence families of the IK ELM (own K, own row weight; not in the paper):
    /// Gaussian only (the along-axis and grasp-axis families need a tool ELM).
    #[serde(default)]
    pub ik_families: Vec<ExtraFamily>,
    /// Extra sequences of the IK ELM from each sample's family's start posture (`table1.start`)
    /// to the sample (not in the paper; `null`: none).
    pub ik_start_sequences: Option<StartSequences>,
    /// Extra sequences of the IK ELM where D2 holds one family only, from the nearest
    /// other-family posture to the sample (not in the paper; `null`: none).
    pub ik_cross_sequences: Option<CrossFamilySequences>,
    /// Revisit sequences of the IK ELM (beyond the paper; a second pass of its training,
    /// `model::train_ik_committee`): the committee trained on everything above runs from each
    /// D2 sample's family start posture as Table 1 runs it, and each member's fit then gains,
    /// per sample, sequences from where that run ended to the sample, drawn after the
    /// member's own (`StartSequences` fields; preset [`StartSequences::revisit_preset`]: one
    /// sequence, K = 10, row weight 0.3, the end itself); for a run that left the data (ended
    /// farther from its sample than D2's postures lie apart, `model::revisit_start`) the
    /// sequences start at the sample instead. The classic correction of a learned policy
    /// where its own runs go (DAgger-style); it costs the new rows and a solve per member
    /// (`state_prediction::OpenFit`). None (the preset): one pass. Off in the preset: it
    /// adds 4-14 s of wall to `reproduce` on 2 cores (against the 60 s target), and on the
    /// held-out network seeds 6-10 it loses Fig. 9 right's loop on one;
    /// `fixtures/configs/ik_revisits.json` turns it on (`docs/REPRODUCTION.md`, Table 1).
    #[serde(default)]
    pub ik_revisits: Option<StartSequences>,
    /// A fine IK ELM that settles from where the IK ELM converged, in Table 1 and Fig. 9 right
    /// (not in the paper; `null`: the IK ELM's posture is the answer).
    pub ik_refinement: Option<IkRefinement>,
    /// Network seeds: the first is "the single network" of the paper's tables, all of them
    /// give the statistics across seeds.
    pub network_seeds: Vec<u64>,
    /// The protocol of Fig. 5 (the tool ELM's attractor at p = 0).
    pub fig5: Fig5Config,
    /// The protocol of Fig. 6 (flow fields for two tool configurations).
    pub fig6: Fig6Config,
    /// The protocol of Fig. 7.
    pub fig7: Fig7Config,
    /// Fig. 8: D2 by family and height.
    pub fig8: Fig8Config,
    /// The protocol of Fig. 9 right (the IK ELM along the paper's path and back).
    pub fig9_right: Fig9RightConfig,
    /// The protocol of Table 1.
    pub table1: Table1Config,
    /// Fig. 9 left: the tool-ELM training variants compared, how one is chosen, the protocol.
    pub hysteresis: HysteresisConfig,
    /// Tool use on the arm: the tool-use pipeline's config ([`PipelineConfig`], preset
    /// [`PipelineConfig::embodied_icub`]: the embodied stick, the coupled model's data and nets,
    /// the grasp trials and Fig. 9 left on the arm; not in the paper's protocols,
    /// `docs/REPRODUCTION.md`). Its `seeds` are the network seeds (a file that sets only
    /// `network_seeds` gets them here too); its `attractor` runs are not part of the
    /// reproduction. A file's `tool_use.tool_range` sets `data.tool_range` and
    /// `trials.tool_range` ([`tool_use::pipeline::expand_tool_range`]).
    pub tool_use: PipelineConfig,
    /// Both arms on one stick: the tool-use pipeline's bimanual config
    /// ([`BimanualPipelineConfig`], preset [`BimanualPipelineConfig::icub_v2`]: the bimanual
    /// stick, its data and nets, the bimanual grasp trials; not in the paper's protocols,
    /// `docs/REPRODUCTION.md`, "Both arms"). Its `seeds` are the network seeds, and a file's
    /// `bimanual.tool_range` sets `data.tool_range` and `trials.tool_range`, as for `tool_use`.
    pub bimanual: BimanualPipelineConfig,
}

/// Each tool ELM of the committee of Fig. 5-7 and Fig. 9 left (one committee for all of them,
/// [`ExperimentConfig::tool_committee`]): the paper's 7 local sequences (Sigma = 0.001, K = 5)
/// with the perturbed grasp axes put back on the unit sphere, where the closed loop keeps them,
/// dt = 1, R = 500 (the paper's R = 1000 is split over the committee's nets), alpha = 1e-6, and
/// input weights drawn from U(-0.06, 0.06) on the tool pose p and U(-0.2, 0.2) on the state e.
/// The small scale on p makes the flow change slowly with the tool pose, so that the 1000
/// samples of D1 cover the poses between them: Fig. 7's errors and spread fall by half or more
/// against 0.2 on p (`docs/REPRODUCTION.md`, "How the tool ELM was chosen").
pub fn tool_net_preset() -> SpConfig {
    let mut sp = tool_use::coupled::tool_net_preset();
    sp.elm = sp
        .elm
        .with_n_hidden(TOOL_NET_HIDDEN)
        .with_input_weight_scales([[0.06; 6], [0.2; 6]].concat());
    sp
}

/// Each IK ELM of the committee of Table 1 and Fig. 9 right ([`ExperimentConfig::ik_committee`]):
/// the coupled model's IK ELM ([`tool_use::coupled::ik_net_preset`]: the paper's 7 local
/// sequences plus 3 wide ones of variance 0.3 rad^2, dt = 1, R = 1000) with input weights
/// W_in ~ U(-0.5, 0.5) instead of U(-0.2, 0.2): a flow that changes faster with the hand pose
/// e keeps each family's basin along Fig. 9 right's path, which gives a loop of the paper's
/// width on 5 of 5 seeds where 0.2 gave 4 (`docs/REPRODUCTION.md`, "Fig. 9 right").
pub fn ik_net_preset() -> SpConfig {
    let mut sp = tool_use::coupled::ik_net_preset();
    sp.elm = sp.elm.with_input_weight_scale(IK_NET_INPUT_WEIGHT_SCALE);
    sp
}

/// w of the IK ELMs' input weights, W_in ~ U(-w, w) ([`ik_net_preset`]).
pub const IK_NET_INPUT_WEIGHT_SCALE: f64 = 0.5;

/// R of each net of the tool-ELM committee ([`tool_net_preset`]).
pub const TOOL_NET_HIDDEN: usize = 500;

/// The tool ELM's extra families ([`tool_net_preset`]):
/// - 3 along-axis sequences per sample ([`AlongAxisSequences`]: variance 0.02 m^2 along the
///   grasp axis, i.e. along the stick, row weight 0.3): starts up to decimetres past the stick
///   ends run back, where the paper's sequences leave fixpoints beyond the ends;
/// - 3 grasp-axis sequences per sample ([`GraspAxisSequences`], row weight 0.03): the forbidden
///   thumb direction flows into the allowed one in the end zones, which opens Fig. 9 left's
///   loop.
pub fn tool_families_preset() -> Vec<ExtraFamily> {
    vec![
        ExtraFamily::AlongAxis(AlongAxisSequences {
            weight: 0.3,
            along_variance: 0.02,
            ..AlongAxisSequences::standard()
        }),
        ExtraFamily::GraspAxis(GraspAxisSequences {
            weight: 0.03,
            ..GraspAxisSequences::standard()
        }),
    ]
}

impl ExperimentConfig {
    /// The reproduction's preset.
    pub fn paper() -> Self {
        // The IK ELM: the paper's 7 local sequences plus 3 wide ones, so that runs from a
        // family's mean posture fall into the sample's basin (docs/REPRODUCTION.md for the
        // sweep), W_in 0.5: `ik_net_preset`. The tool ELM: `tool_net_preset`.
        let ik_net = ik_net_preset();
        Self {
            tool_data: ToolDataConfig::paper(),
            robot_data: RobotDataConfig::paper(),
            placement: Placement::paper(),
            tool_net: tool_net_preset(),
            tool_families: tool_families_preset(),
            tool_committee: CommitteeConfig::preset(),
            ik_net,
            ik_committee: CommitteeConfig::ik_preset(),
            ik_families: Vec::new(),
            ik_start_sequences: Some(StartSequences::preset()),
            ik_cross_sequences: Some(CrossFamilySequences::preset()),
            ik_revisits: None,
            ik_refinement: Some(IkRefinement::preset()),
            network_seeds: vec![1, 2, 3, 4, 5],
            fig5: Fig5Config::paper(),
            fig6: Fig6Config::paper(),
            fig7: Fig7Config::paper(),
            fig8: Fig8Config::paper(),
            fig9_right: Fig9RightConfig::paper(),
            table1: Table1Config::paper(),
            hysteresis: HysteresisConfig::paper(),
            tool_use: PipelineConfig::embodied_icub(),
            bimanual: BimanualPipelineConfig::icub_v2(),
        }
    }

    /// The arm of the paper's pipeline (D2, Table 1, Fig. 9 right, Fig. 9 left through
    /// Eq. 7-8): the iCub left arm v2, torso blocked ([`ArmDescription::icub_left_v2`]). The
    /// tool-use experiment names its own (`tool_use.arm`).
    ///
    /// # Errors
    /// The preset's loader errors (none in practice).
    pub fn paper_arm() -> Result<ArmDescription, ExperimentError> {
        Ok(ArmDescription::icub_left_v2()?)
    }

    /// Checks every field against the paper's arm ([`ExperimentConfig::paper_arm`]); the error
    /// names the first bad one.
    ///
    /// # Errors
    /// [`ExperimentError::Config`], [`ExperimentError::Posture`].
    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.validate_for(&Self::paper_arm()?)
    }

    /// Checks every field, the joint vectors and the IK ELM's families against `arm`; the error
    /// names the first bad one.
    ///
    /// # Errors
    /// [`ExperimentError::Config`], [`ExperimentError::Posture`].
    pub fn validate_for(&self, arm: &ArmDescription) -> Result<(), ExperimentError> {
        self.tool_data.validate("tool_data")?;
        self.robot_data.validate_for("robot_data", arm)?;
        self.placement.validate("placement")?;
        for (name, sp) in [("tool_net", &self.tool_net), ("ik_net", &self.ik_net)] {
            sp.validate()
                .map_err(|e| ExperimentError::config(name, e.to_string()))?;
        }
        for (name, families, n_params, n_state, tool) in [
            ("tool_families", &self.tool_families, 6, 6, true),
            ("ik_families", &self.ik_families, 6, arm.dof(), false),
        ] {
            for (i, f) in families.iter().enumerate() {
                f.validate(n_params, n_state, tool)
                    .map_err(|e| ExperimentError::config(format!("{name}[{i}]"), e.to_string()))?;
            }
        }
        self.tool_committee.validate("tool_committee")?;
        self.ik_committee.validate("ik_committee")?;
        if let Some(s) = &self.ik_revisits {
            s.validate("ik_revisits")?;
        }
        if let Some(s) = &self.ik_cross_sequences {
            s.validate("ik_cross_sequences")?;
        }
        if let Some(r) = &self.ik_refinement {
            r.validate("ik_refinement")?;
        }
        if let Some(s) = &self.ik_start_sequences {
            s.validate("ik_start_sequences")?;
        }
        if self.network_seeds.is_empty() {
            return Err(ExperimentError::config(
                "network_seeds",
                "needs at least one seed",
            ));
        }
        self.fig5.validate("fig5")?;
        self.fig6.validate("fig6")?;
        self.fig7.validate("fig7")?;
        self.fig8.validate("fig8")?;
        self.fig9_right.validate_for("fig9_right", arm)?;
        self.hysteresis.validate("hysteresis")?;
        self.validate_tool_use()?;
        let arms = tool_use::bimanual::BimanualArms::icub_v2()?;
        self.bimanual
            .validate(&arms)
            .map_err(|e| prefixed("bimanual", e))?;
        if self.bimanual.seeds != self.network_seeds {
            return Err(ExperimentError::config(
                "bimanual.seeds",
                format!(
                    "both arms run on the network seeds {:?}, got {:?} (set network_seeds)",
                    self.network_seeds, self.bimanual.seeds
                ),
            ));
        }
        self.table1.validate_for("table1", arm)
    }

    /// Checks `tool_use` against its own arm, as the pipeline does, each refused field named
    /// under `tool_use.`; and what the reproduction needs of it: a stick, the trials from D2,
    /// Fig. 9 left on the arm, the network seeds.
    fn validate_tool_use(&self) -> Result<(), ExperimentError> {
        let t = &self.tool_use;
        let arm = tool_use::pipeline::arm(t).map_err(|e| prefixed("tool_use", e))?;
        t.validate(&arm).map_err(|e| prefixed("tool_use", e))?;
        crate::embodied::stick_of(t)?;
        if !t.trials_from_d2 {
            return Err(ExperimentError::config(
                "tool_use.trials_from_d2",
                "the report holds the trials from D2's postures: must be true",
            ));
        }
        if t.sweep.is_none() {
            return Err(ExperimentError::config(
                "tool_use.sweep",
                "the report holds Fig. 9 left on the arm: must be set",
            ));
        }
        if t.seeds != self.network_seeds {
            return Err(ExperimentError::config(
                "tool_use.seeds",
                format!(
                    "the tool use runs on the network seeds {:?}, got {:?} (set network_seeds)",
                    self.network_seeds, t.seeds
                ),
            ));
        }
        Ok(())
    }

    /// Reads and validates a config file: JSON whose fields replace the paper preset's at
    /// every depth ([`tool_use::patch`]), so a file names only what it changes (e.g.
    /// `{"table1": {"max_steps": 20000}}`); unknown fields are errors.
    ///
    /// # Errors
    /// [`ExperimentError::Io`]; [`ExperimentError::Json`] naming the file, line and column for
    /// text that is not JSON; [`ExperimentError::Config`] naming the field the config refuses
    /// (unknown, wrong type) or that [`ExperimentConfig::validate`] rejects;
    /// [`ExperimentError::Posture`] (checked against [`ExperimentConfig::paper_arm`]).
    pub fn from_file(path: &Path) -> Result<Self, ExperimentError> {
        let text = read_text(path)?;
        let patch: serde_json::Value =
            serde_json::from_str(&text).map_err(|source| ExperimentError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        let mut patch = patch;
        for part in ["tool_use", "bimanual"] {
            if let Some(t) = patch.get_mut(part) {
                tool_use::pipeline::expand_tool_range(t, &format!("{part}."))
                    .map_err(|e| prefixed_in(e, path))?;
            }
        }
        // The tool use runs on the network seeds unless the file says otherwise (and then
        // `validate` holds it to them).
        let seeds = patch.get("network_seeds").cloned();
        if let (Some(seeds), Some(object)) = (seeds, patch.as_object_mut()) {
            let tool_use = object
                .entry("tool_use")
                .or_insert_with(|| serde_json::Value::Object(serde_json::Map::new()));
            if let Some(t) = tool_use.as_object_mut() {
                t.entry("seeds").or_insert(seeds.clone());
            }
            let bimanual = object
                .entry("bimanual")
                .or_insert_with(|| serde_json::Value::Object(serde_json::Map::new()));
            if let Some(b) = bimanual.as_object_mut() {
                b.entry("seeds").or_insert(seeds);
            }
        }
        let cfg = tool_use::patch::patched(&Self::paper(), patch).map_err(|e| {
            ExperimentError::config(e.field, format!("{} (in {})", e.reason, path.display()))
        })?;
        cfg.validate()?;
        Ok(cfg)
    }
}

/// A tool-use config error with its field under `prefix` (`tool_use.data.n_samples`).
fn prefixed(prefix: &str, e: tool_use::ToolUseError) -> ExperimentError {
    match e {
        tool_use::ToolUseError::Config { field, reason } => {
            ExperimentError::config(format!("{prefix}.{field}"), reason)
        }
        other => other.into(),
    }
}

/// A config error of a file's patch, naming the file.
fn prefixed_in(e: tool_use::ToolUseError, path: &Path) -> ExperimentError {
    match e {
        tool_use::ToolUseError::Config { field, reason } => {
            ExperimentError::config(field, format!("{reason} (in {})", path.display()))
        }
        other => other.into(),
    }
}
