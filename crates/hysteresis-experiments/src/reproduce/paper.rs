//! The paper's protocols on one network seed: the tool ELM (Fig. 5-7, Fig. 9 left), the IK ELM
//! (Table 1, Fig. 9 right) and, on the compared seeds, the Fig. 9 left variants.

use state_prediction::Committee;
use tool_use::ArmDescription;

use super::datasets::Datasets;
use super::variants::{self, VariantOutcome};
use super::{Clock, EmbodiedSeed, SeedResult, Table1Result, schema};
use crate::ExperimentError;
use crate::bimanual::BimanualTrials;
use crate::config::ExperimentConfig;
use crate::fig5::{self, Fig5Result};
use crate::fig6::{self, Fig6Result};
use crate::fig7::{self, Fig7Result};
use crate::fig8::{self, Fig8Result};
use crate::fig9::{self, Fig9CoupledResult, Fig9LeftResult};
use crate::fig9_right::{self, Fig9RightResult, PathSupport};
use crate::model;
use crate::start::StartPosture;
use crate::table1::{self, StartPostures};

/// What every seed's protocols share: the datasets and what is derived from them alone.
pub(super) struct PaperInputs {
    /// D1, D2, the test set.
    pub(super) data: Datasets,
    /// Table 1's start postures.
    pub(super) start: StartPostures,
    /// The coupled Fig. 9 left run's start: the mean posture of D2's upper family.
    pub(super) coupled_start: Vec<f64>,
    /// Fig. 8 (D2 alone; no network).
    pub(super) fig8: Fig8Result,
    /// Where along the Fig. 9 right path each family exists.
    pub(super) support: PathSupport,
}

impl PaperInputs {
    /// Derives the start postures, Fig. 8 and the Fig. 9 right path support from `data`.
    pub(super) fn new(
        cfg: &ExperimentConfig,
        arm: &ArmDescription,
        data: Datasets,
        clock: &mut Clock<'_, '_>,
    ) -> Result<Self, ExperimentError> {
        let start = table1::start_postures(&cfg.table1, arm, &data.train)?;
        let coupled_start = StartPosture::TrainingMean.resolve(
            "the start of Fig. 9 left through Eq. 7-8",
            arm,
            &data.train,
            None,
        )?;
        let fig8 = fig8::run(&cfg.fig8, &data.train);
        let support = clock.phase(
            "Fig. 9 right: where the families exist along the path",
            || fig9_right::path_support(&cfg.fig9_right, &cfg.robot_data, arm, &data.train),
        )?;
        Ok(Self {
            data,
            start,
            coupled_start,
            fig8,
            support,
        })
    }
}

/// One seed through the paper's protocols, with the nets the later phases reuse.
pub(super) struct PaperRun {
    /// The seed's numbers.
    pub(super) paper: PaperSeed,
    /// The Fig. 7 tool ELM (a committee of `tool_committee.size` nets).
    pub(super) tool_net: Committee,
    /// The Table 1 IK ELM (a committee of `ik_committee.size` nets).
    pub(super) ik_net: Committee,
    /// Fig. 5 and 6 (first seed only).
    pub(super) figures: Option<(Fig5Result, Fig6Result)>,
    /// Every Fig. 9 left variant on this seed, in the config's order (compared seeds only).
    pub(super) variants: Option<Vec<VariantOutcome>>,
}

/// Trains seed `seed`'s tool and IK ELMs and runs the paper's protocols on them: Fig. 7,
/// Fig. 9 left, Table 1, Fig. 9 right; Fig. 5 and 6 if `first`, the Fig. 9 left variants if
/// `compared`.
pub(super) fn run_seed(
    cfg: &ExperimentConfig,
    arm: &ArmDescription,
    inputs: &PaperInputs,
    seed: u64,
    first: bool,
    compared: bool,
    clock: &mut Clock<'_, '_>,
) -> Result<PaperRun, ExperimentError> {
    let stick = &cfg.tool_data.stick;
    let hyst = &cfg.hysteresis;
    let Datasets {
        tool, train, test, ..
    } = &inputs.data;
    let what = training_phase(seed, "tool", cfg.tool_committee.size);
    let tool_net = clock.phase(&what, || {
        model::train_tool_committee(
            &cfg.tool_net,
            &cfg.tool_families,
            &cfg.tool_committee,
            stick,
            tool,
            seed,
        )
    })?;
    let fig7 = clock.phase(
        &format!("seed {seed}: Fig. 7 ({} trials)", cfg.fig7.trials),
        || {
            Ok(fig7::summarize(&fig7::run_trials(
                &cfg.fig7, &tool_net, stick,
            )))
        },
    )?;
    let fig9_left_paper_local = clock.phase(
        &format!("seed {seed}: Fig. 9 left, Fig. 7 tool ELM"),
        || fig9::run(&hyst.fig9_left, &tool_net),
    )?;
    let figures = if first {
        Some(clock.phase(&format!("seed {seed}: Fig. 5 and 6"), || {
            Ok((
                fig5::run(&cfg.fig5, &tool_net, stick)?,
                fig6::run(&cfg.fig6, &tool_net, stick)?,
            ))
        })?)
    } else {
        None
    };
    let what = training_phase(seed, "IK", cfg.ik_committee.size);
    let ik_net = clock.phase(&what, || {
        model::train_ik_committee(
            &cfg.ik_net,
            &model::IkSequences::of(cfg, &inputs.start),
            &cfg.ik_committee,
            train,
            seed,
        )
    })?;
    let fine_net = match &cfg.ik_refinement {
        Some(r) => Some(
            clock.phase(&training_phase(seed, "fine IK", r.committee.size), || {
                r.train(train, seed)
            })?,
        ),
        None => None,
    };
    let fine = cfg
        .ik_refinement
        .as_ref()
        .zip(fine_net.as_ref())
        .map(|(r, net)| model::FineStage { net, run: &r.run });
    let table1 = clock.phase(
        &format!("seed {seed}: Table 1 ({} runs)", train.len() + test.len()),
        || {
            let run =
                |set| table1::run_samples_with(&cfg.table1, &ik_net, fine, arm, &inputs.start, set);
            Ok(schema::table1_result(&run(train)?, &run(test)?))
        },
    )?;
    let fig9_right = clock.phase(&format!("seed {seed}: Fig. 9 right"), || {
        fig9_right::run_with(&cfg.fig9_right, &ik_net, fine, arm, train, &inputs.support)
    })?;
    let variants = if compared {
        Some(clock.phase(
            &format!(
                "seed {seed}: Fig. 9 left variants ({}: train, Fig. 7, sweeps)",
                hyst.variants.len()
            ),
            || variants::run_variants(cfg, tool, stick, seed),
        )?)
    } else {
        None
    };
    Ok(PaperRun {
        paper: PaperSeed {
            seed,
            fig7,
            table1,
            fig9_left_paper_local,
            fig9_right,
        },
        tool_net,
        ik_net,
        figures,
        variants,
    })
}

/// The name of the phase that trains seed `seed`'s `net` ELM(s), a committee of `m`.
fn training_phase(seed: u64, net: &str, m: usize) -> String {
    if m == 1 {
        format!("seed {seed}: train {net} ELM")
    } else {
        format!("seed {seed}: train {net} ELMs (a committee of {m})")
    }
}

/// One network seed's results of the paper's protocols, before the chosen Fig. 9 left variant
/// and the side pipelines (tool use, both arms) join them into a [`SeedResult`].
pub(super) struct PaperSeed {
    pub(super) seed: u64,
    pub(super) fig7: Fig7Result,
    pub(super) table1: Table1Result,
    pub(super) fig9_left_paper_local: Fig9LeftResult,
    pub(super) fig9_right: Fig9RightResult,
}

impl PaperSeed {
    /// The seed's whole result: these, the chosen variant's Fig. 7 and Fig. 9 left, its sweep
    /// through Eq. 7-8, and the seed's tool-use and bimanual results.
    pub(super) fn finish(
        self,
        chosen: VariantOutcome,
        fig9_left_coupled: Fig9CoupledResult,
        tool_use: EmbodiedSeed,
        bimanual_trials: BimanualTrials,
    ) -> SeedResult {
        SeedResult {
            seed: self.seed,
            fig7: self.fig7,
            table1: self.table1,
            fig9_left_paper_local: self.fig9_left_paper_local,
            fig9_left: chosen.fig9,
            fig7_hysteresis: chosen.fig7,
            fig9_left_coupled,
            fig9_right: self.fig9_right,
            tool_use,
            bimanual_trials,
        }
    }
}
