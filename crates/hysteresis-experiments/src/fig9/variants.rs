//! The tool-ELM training schemes compared for Fig. 9 left, how `reproduce` chooses the one it
//! reports, and each scheme's summary over the compared seeds.

use serde::{Deserialize, Serialize};
use state_prediction::{SequenceFamily, SpConfig, Variance, WideMixture};
use stick_tool::Stick;
use tool_use::{ExtraFamily, GraspAxisSequences};

use super::{Fig9LeftConfig, Fig9LeftResult, Switches, range_of};
use crate::ExperimentError;
use crate::fig7::Fig7Result;
use crate::stats::MeanStd;

/// A tool-ELM training scheme compared in Fig. 9 left: its state prediction and ELM, and the
/// extra sequence families beside the standard ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolNetVariant {
    /// Short name, used in the report and to choose it.
    pub name: String,
    /// What it changes against the paper's scheme, and why it is tried.
    pub description: String,
    /// S, K, Sigma, dt, unit blocks and the ELM.
    pub tool_net: SpConfig,
    /// Extra sequence families (own K, own row weight).
    #[serde(default)]
    pub families: Vec<ExtraFamily>,
}

impl ToolNetVariant {
    /// Whether `other` differs from this variant at most in its name, description and the
    /// families' row weights: then both train from the same sequences
    /// ([`model::train_tool_net_weights`](crate::model::train_tool_net_weights)).
    pub fn same_but_weights(&self, other: &ToolNetVariant) -> bool {
        self.tool_net == other.tool_net
            && self.families.len() == other.families.len()
            && self
                .families
                .iter()
                .zip(&other.families)
                .all(|(a, b)| a.with_weight(1.0) == b.with_weight(1.0))
    }

    /// The families' row weights.
    pub fn weights(&self) -> Vec<f64> {
        self.families.iter().map(ExtraFamily::weight).collect()
    }

    /// The extra families on `stick` as trait objects.
    pub fn families_on<'a>(&'a self, stick: &'a Stick) -> Vec<Box<dyn SequenceFamily + 'a>> {
        self.families.iter().map(|f| f.on(stick)).collect()
    }

    /// Checks the state prediction and every family for a tool ELM (p and e of size 6).
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming `prefix` and the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.name.is_empty() {
            return Err(ExperimentError::config(
                format!("{prefix}.name"),
                "must not be empty",
            ));
        }
        self.tool_net
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.tool_net"), e.to_string()))?;
        for (i, f) in self.families.iter().enumerate() {
            f.validate(6, 6, true).map_err(|e| {
                ExperimentError::config(format!("{prefix}.families[{i}]"), e.to_string())
            })?;
        }
        Ok(())
    }
}

/// The one name of the Fig. 7 tool ELM (`ExperimentConfig::tool_net` and `tool_families`)
/// wherever it stands beside the variants: in the Fig. 9 left comparison, as the reported
/// choice (the preset's), in `report.md`. No variant may use it.
pub const FIG7_NET: &str = "Fig. 7 preset";

/// How `reproduce` picks the variant it reports as Fig. 9 left.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VariantChoice {
    /// By the rule of [`select_variant`]: among the variants whose loop is open and persistent
    /// on every compared seed, the one with the most Fig. 7 trials within 1 cm and 1 deg.
    Rule,
    /// The variant of this name (or [`FIG7_NET`], the Fig. 7 net itself), whatever the rule
    /// says.
    Named(String),
}

/// Fig. 9 left: the tool-ELM variants compared, how one is chosen, and the protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "HysteresisConfig::paper", deny_unknown_fields)]
pub struct HysteresisConfig {
    /// The training schemes compared (the Fig. 7 net, [`FIG7_NET`], is always compared too).
    pub variants: Vec<ToolNetVariant>,
    /// How the reported net is chosen; the preset names the Fig. 7 net, so that one tool ELM
    /// gives Fig. 5-7 and Fig. 9 left.
    pub choice: VariantChoice,
    /// The comparison runs on the first this many network seeds; the chosen variant on all.
    /// 0: no comparison, the net named by `choice` only (the default: the comparison costs
    /// about 70 s with committees of five; `fixtures/configs/fig9_variants.json` runs it on 3 seeds).
    pub compare_seeds: usize,
    /// The protocol.
    pub fig9_left: Fig9LeftConfig,
    /// In the run through Eq. 7-8, the arm follows the tool ELM where its hand is within this
    /// distance of the tool ELM's grasp position (m).
    pub coupled_follow_tolerance_m: f64,
}

fn tool_sp(scales_p: f64, scales_x: f64) -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0).with_unit_block(3..6);
    sp.elm = sp
        .elm
        .with_input_weight_scales([[scales_p; 6], [scales_x; 6]].concat());
    sp
}

fn grasp_axis_variant(weight: f64) -> ToolNetVariant {
    let w_in_p = 0.15;
    let family = GraspAxisSequences {
        weight,
        ..GraspAxisSequences::standard()
    };
    ToolNetVariant {
        name: format!("grasp-axis family w {weight}"),
        description: format!(
            "local sequences on the sphere, W_in {w_in_p} on p, plus {} great-circle sequences \
             per sample from a random direction (K = {}, row weight {weight}; mirrored into the \
             sample's hemisphere in the range of indifference)",
            family.n_sequences, family.n_steps
        ),
        tool_net: tool_sp(w_in_p, 0.2),
        families: vec![ExtraFamily::GraspAxis(family)],
    }
}

impl HysteresisConfig {
    /// The compared variants, and the Fig. 7 net ([`FIG7_NET`]) as the reported one: with its
    /// along-axis and grasp-axis families it has the loop on every seed, so `reproduce` trains
    /// no variant.
    ///
    /// - `paper-local`: the paper's sequences on the unit sphere, W_in 0.2 on every input, no
    ///   extra family (the Fig. 7 net before the families; no loop).
    /// - `paper-local, raw`: the same with the grasp-axis points left off the sphere.
    /// - `per-block Sigma`: Sigma = diag(0.001 I_3, 0.5 I_3), wide on the grasp axis only.
    /// - `local + wide mix`: 7 local and 3 wide sequences (grasp-axis variance 2).
    /// - `grasp-axis family w 0.1` .. `w 0.02`: [`GraspAxisSequences`] at four row weights (the
    ///   dial between the loop and the accuracy; trained from one set of sequences).
    pub fn paper() -> Self {
        let mut raw = SpConfig::paper().with_dt(1.0);
        raw.elm = raw.elm.with_input_weight_scale(0.2);
        let (position, axis) = (0.001, 0.5);
        let mut per_block = tool_sp(0.2, 0.2);
        per_block.perturbation.variance =
            Variance::PerComponent([[position; 3], [axis; 3]].concat());
        let (local, wide, wide_axis) = (7, 3, 2.0);
        let mut mix = tool_sp(0.2, 0.2);
        mix.n_sequences = local + wide;
        mix.perturbation.wide = Some(WideMixture {
            n_sequences: wide,
            variance: Variance::PerComponent([[position; 3], [wide_axis; 3]].concat()),
        });
        Self {
            variants: vec![
                ToolNetVariant {
                    name: "paper-local".into(),
                    description: format!(
                        "the paper's {} local sequences with the perturbed grasp axes put back                          on the unit sphere, W_in 0.2 on every input, no extra family",
                        SpConfig::paper().n_sequences
                    ),
                    tool_net: tool_sp(0.2, 0.2),
                    families: Vec::new(),
                },
                ToolNetVariant {
                    name: "paper-local, raw".into(),
                    description: format!(
                        "the paper's {} local sequences exactly: perturbed grasp axes left off \
                         the unit sphere",
                        SpConfig::paper().n_sequences
                    ),
                    tool_net: raw,
                    families: Vec::new(),
                },
                ToolNetVariant {
                    name: "per-block Sigma".into(),
                    description: format!(
                        "one Sigma per state block: {position} on the position, {axis} on the \
                         grasp axis, so sequences start far from the sample's direction"
                    ),
                    tool_net: per_block,
                    families: Vec::new(),
                },
                ToolNetVariant {
                    name: "local + wide mix".into(),
                    description: format!(
                        "{local} local sequences plus {wide} per sample with grasp-axis variance \
                         {wide_axis} (row weight 1)"
                    ),
                    tool_net: mix,
                    families: Vec::new(),
                },
                grasp_axis_variant(0.1),
                grasp_axis_variant(0.05),
                grasp_axis_variant(0.03),
                grasp_axis_variant(0.02),
            ],
            choice: VariantChoice::Named(FIG7_NET.into()),
            compare_seeds: 0,
            fig9_left: Fig9LeftConfig::paper(),
            coupled_follow_tolerance_m: 0.02,
        }
    }

    /// Checks every variant, the choice and the protocol.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        for (i, v) in self.variants.iter().enumerate() {
            v.validate(&format!("{prefix}.variants[{i}]"))?;
            if v.name == FIG7_NET {
                return Err(ExperimentError::config(
                    format!("{prefix}.variants[{i}].name"),
                    format!("`{FIG7_NET}` names the Fig. 7 net in the comparison"),
                ));
            }
            if self.variants[..i].iter().any(|w| w.name == v.name) {
                return Err(ExperimentError::config(
                    format!("{prefix}.variants[{i}].name"),
                    format!("`{}` is used twice", v.name),
                ));
            }
        }
        if let VariantChoice::Named(name) = &self.choice
            && name != FIG7_NET
            && !self.variants.iter().any(|v| &v.name == name)
        {
            return Err(ExperimentError::config(
                format!("{prefix}.choice"),
                format!("no variant is named `{name}`"),
            ));
        }
        if self.variants.is_empty() {
            return Err(ExperimentError::config(
                format!("{prefix}.variants"),
                "needs at least one variant",
            ));
        }
        if self.compare_seeds == 0 && self.choice == VariantChoice::Rule {
            return Err(ExperimentError::config(
                format!("{prefix}.compare_seeds"),
                "the rule needs at least 1 compared seed (or name the variant in `choice`)",
            ));
        }
        if !(self.coupled_follow_tolerance_m.is_finite() && self.coupled_follow_tolerance_m > 0.0) {
            return Err(ExperimentError::config(
                format!("{prefix}.coupled_follow_tolerance_m"),
                "must be finite and > 0",
            ));
        }
        self.fig9_left.validate(&format!("{prefix}.fig9_left"))
    }
}

/// One variant's numbers on one network seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantRun {
    /// The network seed.
    pub seed: u64,
    /// Fig. 7 of this tool ELM (its accuracy).
    pub fig7: Fig7Result,
    /// Fig. 9 left: the switches of every sweep.
    pub repeats: Vec<Switches>,
    /// Largest change of a switch between sweeps (m), `None` when a sweep gains or loses a flip.
    pub max_drift_m: Option<f64>,
    /// Every sweep traced the same loop.
    pub persistent: bool,
}

impl VariantRun {
    /// The numbers of one seed's Fig. 7 and Fig. 9 left.
    pub fn new(seed: u64, fig7: Fig7Result, fig9: &Fig9LeftResult) -> Self {
        Self {
            seed,
            fig7,
            repeats: fig9.repeats.clone(),
            max_drift_m: fig9.max_drift_m,
            persistent: fig9.persistent,
        }
    }
}

/// A variant compared over seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantSummary {
    /// Its name.
    pub name: String,
    /// What it changes.
    pub description: String,
    /// Per seed.
    pub runs: Vec<VariantRun>,
    /// Seeds with a flip each way, beyond the range of indifference (first sweep).
    pub open_loop_seeds: usize,
    /// Seeds on which every sweep traced the same loop.
    pub persistent_seeds: usize,
    /// Smallest and largest switch going right over the seeds (m), where it flipped.
    pub switch_forward_range_m: Option<[f64; 2]>,
    /// Smallest and largest switch going left (m).
    pub switch_backward_range_m: Option<[f64; 2]>,
    /// Fig. 7 position error over all trials, mean and std across seeds of the seed means (cm).
    pub fig7_position_cm: MeanStd,
    /// Fig. 7 orientation error, as the position (deg).
    pub fig7_orientation_deg: MeanStd,
    /// Fraction of Fig. 7 trials within 1 cm and 1 deg, across seeds.
    pub fig7_within: MeanStd,
}

/// The mean over all trials of both solutions.
pub(crate) fn pooled(f: &Fig7Result, pick: impl Fn(&crate::fig7::SolutionStats) -> f64) -> f64 {
    let n = (f.left.trials + f.right.trials) as f64;
    let part = |s: &crate::fig7::SolutionStats| {
        if s.trials == 0 {
            0.0
        } else {
            pick(s) * s.trials as f64
        }
    };
    (part(&f.left) + part(&f.right)) / n
}

impl VariantSummary {
    /// Summarises the runs of one variant; a loop is open when both switches lie beyond
    /// `half_width` (the range of indifference, m).
    pub fn new(name: &str, description: &str, runs: Vec<VariantRun>, half_width: f64) -> Self {
        let first = |r: &VariantRun| r.repeats.first().copied().unwrap_or_default();
        let over =
            |f: &dyn Fn(&VariantRun) -> f64| MeanStd::of(&runs.iter().map(f).collect::<Vec<_>>());
        Self {
            name: name.to_owned(),
            description: description.to_owned(),
            open_loop_seeds: runs
                .iter()
                .filter(|r| first(r).open_beyond(half_width))
                .count(),
            persistent_seeds: runs.iter().filter(|r| r.persistent).count(),
            switch_forward_range_m: range_of(runs.iter().map(|r| first(r).forward_m)),
            switch_backward_range_m: range_of(runs.iter().map(|r| first(r).backward_m)),
            fig7_position_cm: over(&|r| pooled(&r.fig7, |s| s.position_cm.mean)),
            fig7_orientation_deg: over(&|r| pooled(&r.fig7, |s| s.orientation_deg.mean)),
            fig7_within: over(&|r| r.fig7.within_1cm_1deg),
            runs,
        }
    }

    /// Eligible under [`select_variant`]'s rule.
    pub fn eligible(&self) -> bool {
        !self.runs.is_empty()
            && self.open_loop_seeds == self.runs.len()
            && self.persistent_seeds == self.runs.len()
    }
}

/// The rule by which `reproduce` chooses the Fig. 9 left variant: among the variants whose loop
/// is open beyond the range of indifference and persistent on every compared seed, the one with
/// the largest fraction of Fig. 7 trials within 1 cm and 1 deg (ties: the lower orientation
/// error). `None` if no variant qualifies.
pub fn select_variant(summaries: &[VariantSummary]) -> Option<usize> {
    summaries
        .iter()
        .enumerate()
        .filter(|(_, s)| s.eligible())
        .max_by(|(_, a), (_, b)| {
            a.fig7_within.mean.total_cmp(&b.fig7_within.mean).then(
                b.fig7_orientation_deg
                    .mean
                    .total_cmp(&a.fig7_orientation_deg.mean),
            )
        })
        .map(|(i, _)| i)
}
