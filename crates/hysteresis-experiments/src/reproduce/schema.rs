//! The schema of `results.json`: what one run measured, seed by seed, and what it ran on.
//! Field names are the file's keys (docs/RESULTS.md documents each); keep them stable.

use icub_kinematics::icub::Family;
use serde::{Deserialize, Serialize};
use tool_use::bimanual::BimanualDataStats;
use tool_use::data::GraspDataStats;

use crate::bimanual::BimanualTrials;
use crate::config::ExperimentConfig;
use crate::embodied::{self, EmbodiedSeed};
use crate::fig5::Fig5Result;
use crate::fig6::Fig6Result;
use crate::fig7::Fig7Result;
use crate::fig8::Fig8Result;
use crate::fig9::{Fig9CoupledResult, Fig9LeftResult, VariantSummary};
use crate::fig9_right::{Fig9RightResult, PathSupport};
use crate::report::{self, PAPER_FIG7, PAPER_TABLE1, Row};
use crate::robot_data::RobotDataStats;
use crate::stats::MeanStd;
use crate::table1::{self, CellStats};

/// Table 1 for one family: training and test set.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Table1Family {
    /// On D2.
    pub train: CellStats,
    /// On the test set.
    pub test: CellStats,
}

/// Table 1.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Table1Result {
    /// Upper solution family.
    pub upper: Table1Family,
    /// Lower solution family.
    pub lower: Table1Family,
}

/// The results of one network seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedResult {
    /// The network seed.
    pub seed: u64,
    /// Fig. 7 (the Fig. 7 tool ELM).
    pub fig7: Fig7Result,
    /// Table 1.
    pub table1: Table1Result,
    /// Fig. 9 left with the Fig. 7 tool ELM (the key keeps its first name).
    pub fig9_left_paper_local: Fig9LeftResult,
    /// Fig. 9 left with the reported net (`fig9_chosen`; the preset's: the Fig. 7 net).
    pub fig9_left: Fig9LeftResult,
    /// Fig. 7 of the reported Fig. 9 left net (equal to `fig7` when that is the Fig. 7 net).
    pub fig7_hysteresis: Fig7Result,
    /// Fig. 9 left of the reported net through Eq. 7-8, the arm read back by FK.
    pub fig9_left_coupled: Fig9CoupledResult,
    /// Fig. 9 right: the IK ELM along the path and back.
    pub fig9_right: Fig9RightResult,
    /// Tool use on the arm: `grasp_trials` (from the rest posture), `grasp_trials_from_d2`
    /// and `fig9_left_arm` (the coupled model on the embodied stick, judged through FK).
    #[serde(flatten)]
    pub tool_use: EmbodiedSeed,
    /// Both arms on one stick: the bimanual grasp trials from both rest postures, each trial
    /// with the same fields per hand (`left`, `right`) as `grasp_trials`.
    pub bimanual_trials: BimanualTrials,
}

/// An arm as `results.json` names it, so its numbers can be checked with another FK.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmInfo {
    /// The arm description's name.
    pub arm: String,
    /// The chain's base link (the root frame every position is in).
    pub base_link: String,
    /// The chain's tip link (the hand frame).
    pub tip_link: String,
    /// The movable joints, in the order of every `q`.
    pub joints: Vec<String>,
    /// The hand's grasp axis in the tip frame.
    pub grasp_axis_in_tip: [f64; 3],
    /// The rest posture (rad).
    pub rest_posture: Vec<f64>,
    /// The family names (index order of `family`).
    pub families: Vec<String>,
}

impl ArmInfo {
    /// The names of `arm`.
    pub fn of(arm: &tool_use::ArmDescription) -> Self {
        Self {
            arm: arm.name().to_owned(),
            base_link: arm.chain().base_link().to_owned(),
            tip_link: arm.chain().tip_link().to_owned(),
            joints: arm.chain().joint_names().to_vec(),
            grasp_axis_in_tip: arm.hand().grasp_axis.to_array(),
            rest_posture: arm.rest_posture().to_vec(),
            families: arm
                .families()
                .names()
                .iter()
                .map(|s| (*s).to_owned())
                .collect(),
        }
    }
}

/// What the tool-use experiment ran on (the per-seed numbers are in [`SeedResult`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToolUseRun {
    /// The arm (`arm`, `base_link`, `tip_link`, `joints`, ... at this level).
    #[serde(flatten)]
    pub arm: ArmInfo,
    /// How the draws of D1 (the tool ELM's grasp data) went.
    pub data: GraspDataStats,
    /// How the draws of D2 (the IK ELM's data, on the stick with the widened zone) went.
    pub d2_data: GraspDataStats,
    /// The saved coupled models, relative to the output folder.
    pub models: Vec<String>,
}

/// What the bimanual experiment ran on (the per-seed trials are in [`SeedResult`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualRun {
    /// The left arm (the first part of every bimanual q).
    pub left: ArmInfo,
    /// The right arm.
    pub right: ArmInfo,
    /// How the draws went (the stick's placement, the hands' zones and their separation are in
    /// `config.bimanual`).
    pub data: BimanualDataStats,
    /// The saved bimanual models, relative to the output folder.
    pub models: Vec<String>,
}

/// The seeds of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Seeds {
    /// D1's generator.
    pub tool_data: u64,
    /// D2's generator.
    pub robot_train: u64,
    /// The test set's generator.
    pub robot_test: u64,
    /// Fig. 7's trials.
    pub fig7: u64,
    /// The networks (the first is the single network of the tables).
    pub networks: Vec<u64>,
}

/// Generation statistics of the datasets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetStats {
    /// D1 rows.
    pub tool_train_rows: usize,
    /// D2.
    pub robot_train: RobotDataStats,
    /// The test set.
    pub robot_test: RobotDataStats,
}

/// `results.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// Fig. 5 of the first network seed (Fig. 7 tool ELM at p = 0).
    pub fig5: Fig5Result,
    /// Fig. 6 of the first network seed.
    pub fig6: Fig6Result,
    /// Fig. 8 (D2; no network).
    pub fig8: Fig8Result,
    /// Fig. 9 right of the first network seed.
    pub fig9_right: Fig9RightResult,
    /// Where along the Fig. 9 right path each family exists in D2 and for the solver.
    pub fig9_right_support: PathSupport,
    /// Fig. 7 of the first network seed.
    pub fig7: Fig7Result,
    /// Fig. 9 left of the first network seed, the reported net (`fig9_chosen`).
    pub fig9_left: Fig9LeftResult,
    /// Fig. 9 left of the first network seed through Eq. 7-8 (the arm read back by FK).
    pub fig9_left_coupled: Fig9CoupledResult,
    /// The tool-ELM variants compared for Fig. 9 left (the paper-local net first).
    pub fig9_variants: Vec<VariantSummary>,
    /// The name of the variant reported as Fig. 9 left.
    pub fig9_chosen: String,
    /// Why it was chosen.
    pub fig9_choice_reason: String,
    /// Table 1 of the first network seed.
    pub table1: Table1Result,
    /// Every seed's results.
    pub per_seed: Vec<SeedResult>,
    /// The tool-use experiment's arm, data and model files.
    pub tool_use: ToolUseRun,
    /// The bimanual experiment's arms, data and model files.
    pub bimanual: BimanualRun,
    /// The side-by-side rows (paper, first seed, across seeds).
    pub comparison: Vec<Row>,
    /// Dataset generation statistics (acceptance per family, where each survives).
    pub datasets: DatasetStats,
    /// All seeds used.
    pub seeds: Seeds,
    /// Wall time of each phase (s): the paper's phases in order, then the tool-use phases (which
    /// run beside them on their own thread), then the total.
    pub timing_s: Vec<(String, f64)>,
    /// Every hyperparameter used.
    pub config: ExperimentConfig,
}

/// Table 1 from the runs on the training and the test set.
pub fn table1_result(runs_train: &[table1::IkRun], runs_test: &[table1::IkRun]) -> Table1Result {
    let fam = |f| Table1Family {
        train: table1::summarize(runs_train, f),
        test: table1::summarize(runs_test, f),
    };
    Table1Result {
        upper: fam(Family::Upper),
        lower: fam(Family::Lower),
    }
}

/// The per-seed means of one quantity, and the row comparing them with the paper.
fn row(quantity: &str, paper: report::Published, per_seed: &[MeanStd]) -> Row {
    let means: Vec<f64> = per_seed.iter().map(|m| m.mean).collect();
    Row {
        quantity: quantity.to_owned(),
        paper,
        ours: per_seed[0],
        across_seeds: MeanStd::of(&means),
    }
}

/// The side-by-side rows: each Fig. 7 and Table 1 quantity, the paper's value, the first seed's
/// and the mean and spread of the per-seed means.
pub(super) fn comparison(per_seed: &[SeedResult]) -> Vec<Row> {
    let f7 = |f: &dyn Fn(&Fig7Result) -> MeanStd| {
        per_seed.iter().map(|s| f(&s.fig7)).collect::<Vec<_>>()
    };
    let t1 = |f: &dyn Fn(&Table1Result) -> MeanStd| {
        per_seed.iter().map(|s| f(&s.table1)).collect::<Vec<_>>()
    };
    let fig7_values = [
        f7(&|r| r.left.position_cm),
        f7(&|r| r.left.orientation_deg),
        f7(&|r| r.right.position_cm),
        f7(&|r| r.right.orientation_deg),
    ];
    let table1_values = [
        t1(&|r| r.upper.train.position_cm),
        t1(&|r| r.upper.test.position_cm),
        t1(&|r| r.lower.train.position_cm),
        t1(&|r| r.lower.test.position_cm),
        t1(&|r| r.upper.train.orientation_deg),
        t1(&|r| r.upper.test.orientation_deg),
        t1(&|r| r.lower.train.orientation_deg),
        t1(&|r| r.lower.test.orientation_deg),
    ];
    PAPER_FIG7
        .iter()
        .zip(&fig7_values)
        .chain(PAPER_TABLE1.iter().zip(&table1_values))
        .map(|((q, paper), values)| row(q, *paper, values))
        .collect()
}

/// What the tool-use experiment ran on, for `results.json`.
pub(super) fn tool_use_run(data: &embodied::EmbodiedData, models: Vec<String>) -> ToolUseRun {
    ToolUseRun {
        arm: ArmInfo::of(&data.arm),
        data: data.data.d1_stats.clone(),
        d2_data: data.data.ik_stats().clone(),
        models,
    }
}
