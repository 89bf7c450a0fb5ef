//! `cargo xtask reproduce`: regenerate the datasets, train the networks for every seed, run
//! every protocol of the paper and the tool use on the arms, and write `results.json`, the
//! figures and `report.md`.
//!
//! [`run`] is a pipeline of phases, each a module:
//! 1. `side`: tool use on one arm and on both arms, on their own threads from the start;
//! 2. `datasets`: D1, D2 and the test set, regenerated and written or compared;
//! 3. `paper`: each network seed through the paper's protocols (a typed per-seed result), and
//!    the Fig. 9 left variants on the compared seeds;
//! 4. `variants`: the Fig. 9 left comparison, its choice, and the chosen variant on every seed,
//!    then through Eq. 7-8 on the arm;
//! 5. `schema`: the seeds' results joined into [`Results`], the schema of `results.json`;
//! 6. `outputs`: `results.json`, the figures and `report.md` (rendered by
//!    [`report_md`](crate::report_md) from the results and the config alone).

mod datasets;
mod outputs;
mod paper;
mod schema;
mod side;
mod variants;

use std::path::PathBuf;
use std::time::Instant;

use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::embodied::EmbodiedSeed;
use crate::fig9;

pub use schema::{
    ArmInfo, BimanualRun, DatasetStats, Results, SeedResult, Seeds, Table1Family, Table1Result,
    ToolUseRun, table1_result,
};
pub use variants::COMPARE_CONFIG;

/// What to do.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// Where the committed datasets live (`fixtures/datasets`).
    pub fixtures_dir: PathBuf,
    /// Where the report goes (`target/reproduce`).
    pub out_dir: PathBuf,
    /// A config file replacing [`ExperimentConfig::paper`].
    pub config_path: Option<PathBuf>,
    /// Compare the regenerated datasets with the committed ones byte for byte instead of
    /// writing them; any difference is an error.
    pub check: bool,
}

/// Progress events, for a caller's display.
#[derive(Clone, Copy, Debug)]
pub enum Event<'a> {
    /// A phase starts.
    Start {
        /// Its name.
        phase: &'a str,
    },
    /// A phase ended.
    Done {
        /// Its name.
        phase: &'a str,
        /// Its wall time (s).
        seconds: f64,
    },
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The side-by-side table, as text.
    pub table: String,
    /// `results.json`.
    pub results_path: PathBuf,
    /// `report.md`.
    pub report_path: PathBuf,
    /// Everything measured.
    pub results: Results,
}

struct Clock<'a, 'b> {
    observer: &'a mut dyn FnMut(Event<'_>),
    timing: &'b mut Vec<(String, f64)>,
}

impl Clock<'_, '_> {
    fn phase<T>(
        &mut self,
        name: &str,
        f: impl FnOnce() -> Result<T, ExperimentError>,
    ) -> Result<T, ExperimentError> {
        (self.observer)(Event::Start { phase: name });
        let t = Instant::now();
        let out = f()?;
        let seconds = t.elapsed().as_secs_f64();
        (self.observer)(Event::Done {
            phase: name,
            seconds,
        });
        self.timing.push((name.to_owned(), seconds));
        Ok(out)
    }
}

/// Runs the whole reproduction.
///
/// # Errors
/// Any error of the pipeline, naming the file or config field concerned.
pub fn run(
    opts: &ReproduceOptions,
    observer: &mut dyn FnMut(Event<'_>),
) -> Result<Summary, ExperimentError> {
    let total = Instant::now();
    let arm = ExperimentConfig::paper_arm()?;
    let cfg = match &opts.config_path {
        Some(path) => ExperimentConfig::from_file(path)?,
        None => {
            let cfg = ExperimentConfig::paper();
            cfg.validate()?;
            cfg
        }
    };
    let mut timing = Vec::new();
    let mut clock = Clock {
        observer,
        timing: &mut timing,
    };
    let side = side::SideRuns::spawn(&cfg, &opts.out_dir);
    let data = clock.phase("datasets (generate, write or check, read back)", || {
        datasets::datasets(&cfg, opts, &arm)
    })?;
    let inputs = paper::PaperInputs::new(&cfg, &arm, data, &mut clock)?;
    let n_compare = cfg.hysteresis.compare_seeds.min(cfg.network_seeds.len());
    let mut paper_runs = Vec::with_capacity(cfg.network_seeds.len());
    for (i, &seed) in cfg.network_seeds.iter().enumerate() {
        paper_runs.push(paper::run_seed(
            &cfg,
            &arm,
            &inputs,
            seed,
            i == 0,
            i < n_compare,
            &mut clock,
        )?);
    }
    let selection = variants::Selection::new(&cfg, &paper_runs)?;
    let hyst = &cfg.hysteresis;
    let mut outcomes = Vec::with_capacity(paper_runs.len());
    let mut coupled = Vec::with_capacity(paper_runs.len());
    for run in &mut paper_runs {
        let outcome = selection.outcome(&cfg, &inputs.data.tool, run, &mut clock)?;
        coupled.push(clock.phase(
            &format!("seed {}: Fig. 9 left through Eq. 7-8", run.paper.seed),
            || {
                fig9::run_coupled(
                    &hyst.fig9_left,
                    &outcome.net,
                    &run.ik_net,
                    &inputs.coupled_start,
                    &cfg.placement,
                    &arm,
                    hyst.coupled_follow_tolerance_m,
                )
            },
        )?);
        outcomes.push(outcome);
    }
    let side = side.join(&mut clock)?;
    let reported = selection.report(&cfg, &outcomes);
    let mut figures = None;
    let mut per_seed = Vec::with_capacity(paper_runs.len());
    let seeds = paper_runs
        .into_iter()
        .zip(outcomes)
        .zip(coupled)
        .zip(side.tool_use.seeds)
        .zip(side.bimanual.seeds);
    for ((((run, outcome), coupled), tool_use), bimanual) in seeds {
        figures = figures.or(run.figures);
        per_seed.push(run.paper.finish(outcome, coupled, tool_use, bimanual));
    }
    let (fig5, fig6) = figures.expect("the first seed runs Fig. 5 and 6");
    let comparison = schema::comparison(&per_seed);
    timing.push(("total".to_owned(), total.elapsed().as_secs_f64()));
    let results = Results {
        fig5,
        fig6,
        fig8: inputs.fig8,
        fig9_right: per_seed[0].fig9_right.clone(),
        fig9_right_support: inputs.support,
        fig7: per_seed[0].fig7.clone(),
        fig9_left: per_seed[0].fig9_left.clone(),
        fig9_left_coupled: per_seed[0].fig9_left_coupled.clone(),
        fig9_chosen: reported.chosen,
        fig9_choice_reason: reported.reason,
        fig9_variants: reported.summaries,
        table1: per_seed[0].table1.clone(),
        comparison,
        per_seed,
        tool_use: schema::tool_use_run(&side.tool_use.data, side.tool_use.models),
        bimanual: BimanualRun {
            left: ArmInfo::of(&side.bimanual.data.arms.left),
            right: ArmInfo::of(&side.bimanual.data.arms.right),
            data: side.bimanual.data.stats.clone(),
            models: side.bimanual.models,
        },
        datasets: inputs.data.stats,
        seeds: Seeds {
            tool_data: cfg.tool_data.seed,
            robot_train: cfg.robot_data.seed_train,
            robot_test: cfg.robot_data.seed_test,
            fig7: cfg.fig7.seed,
            networks: cfg.network_seeds.clone(),
        },
        timing_s: timing,
        config: cfg,
    };
    outputs::write(results, &side.tool_use.data, &side.bimanual.data, opts)
}
