//! `cargo xtask reproduce`: regenerate the datasets, train the networks for every seed,
//! evaluate Fig. 7 and Table 1, and write `results.json` and `report.md`.

use std::path::PathBuf;
use std::time::Instant;

use icub_kinematics::icub::Family;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::{DynamicElm, SequenceFamily};
use stick_tool::Stick;
use tool_use::data::GraspDataStats;

use crate::ExperimentError;
use crate::bimanual::{self as bimanual_exp, BimanualTrials};
use crate::config::ExperimentConfig;
use crate::dataset::{self, Sidecar, ToolSample};
use crate::embodied::{self, EmbodiedSeed};
use crate::fig5::{self, Fig5Result};
use crate::fig6::{self, Fig6Result};
use crate::fig7::{self, Fig7Result};
use crate::fig8::{self, Fig8Result};
use crate::fig9::{
    self, Fig9CoupledResult, Fig9LeftResult, ToolNetVariant, VariantChoice, VariantRun,
    VariantSummary,
};
use crate::fig9_right::{self, Fig9RightResult, PathSupport};
use crate::io::write_atomic;
use crate::model;
use crate::report::{self, PAPER_FIG7, PAPER_TABLE1, Row};
use crate::robot_data::{self, RobotDataStats, RobotSample};
use crate::stats::MeanStd;
use crate::table1::{self, CellStats};
use tool_use::bimanual::BimanualDataStats;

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
    /// Fig. 7 (paper-local tool ELM).
    pub fig7: Fig7Result,
    /// Table 1.
    pub table1: Table1Result,
    /// Fig. 9 left with the paper-local tool ELM.
    pub fig9_left_paper_local: Fig9LeftResult,
    /// Fig. 9 left with the chosen variant.
    pub fig9_left: Fig9LeftResult,
    /// Fig. 7 of the chosen variant (its accuracy cost).
    pub fig7_hysteresis: Fig7Result,
    /// Fig. 9 left of the chosen variant through Eq. 7-8, the arm read back by FK.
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
    /// Fig. 9 left of the first network seed, chosen variant.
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

/// Writes (or, with `check`, compares) one dataset and its sidecar.
fn emit_dataset(
    opts: &ReproduceOptions,
    name: &str,
    csv: &str,
    sidecar: &Sidecar,
) -> Result<(), ExperimentError> {
    if !opts.check {
        return dataset::write_dataset(&opts.fixtures_dir, name, csv, sidecar);
    }
    let mut json = serde_json::to_string_pretty(sidecar).expect("a sidecar always serialises");
    json.push('\n');
    for (file, fresh) in [
        (format!("{name}.csv"), csv),
        (format!("{name}.json"), &json),
    ] {
        let path = opts.fixtures_dir.join(&file);
        let old = crate::io::read_text(&path)?;
        if old != fresh {
            let line = old
                .lines()
                .zip(fresh.lines())
                .position(|(a, b)| a != b)
                .unwrap_or_else(|| old.lines().count().min(fresh.lines().count()));
            return Err(ExperimentError::Dataset {
                path,
                line: line + 1,
                reason: "differs from the regenerated dataset (run `cargo xtask reproduce` to \
                         refresh it, and say why in the commit)"
                    .into(),
            });
        }
    }
    Ok(())
}

fn sidecar(
    name: &str,
    generator: &str,
    seed: u64,
    rows: usize,
    config: serde_json::Value,
    stats: serde_json::Value,
) -> Sidecar {
    Sidecar {
        dataset: name.to_owned(),
        generator: format!(
            "hysteresis-experiments {} {generator}",
            env!("CARGO_PKG_VERSION")
        ),
        seed,
        rows,
        config,
        stats,
    }
}

fn to_json<T: Serialize>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).expect("configs and stats serialise")
}

/// D1, D2, the test set and their generation statistics.
struct Datasets {
    tool: Vec<ToolSample>,
    train: Vec<RobotSample>,
    test: Vec<RobotSample>,
    stats: DatasetStats,
}

/// The datasets, regenerated (and written or checked), then read back from the fixture files
/// so that what trains is exactly what is committed.
fn datasets(
    cfg: &ExperimentConfig,
    opts: &ReproduceOptions,
    arm: &tool_use::ArmDescription,
) -> Result<Datasets, ExperimentError> {
    let tool = dataset::generate_tool_dataset(&cfg.tool_data);
    emit_dataset(
        opts,
        "tool_train",
        &dataset::tool_csv(&tool),
        &sidecar(
            "tool_train",
            "dataset::generate_tool_dataset",
            cfg.tool_data.seed,
            tool.len(),
            to_json(&cfg.tool_data),
            serde_json::Value::Null,
        ),
    )?;
    let rd = &cfg.robot_data;
    let (train, train_stats) =
        robot_data::generate_robot_dataset(rd, arm, rd.n_train, rd.seed_train)?;
    let (test, test_stats) = robot_data::generate_robot_dataset(rd, arm, rd.n_test, rd.seed_test)?;
    for (name, set, seed, stats) in [
        ("robot_train", &train, rd.seed_train, &train_stats),
        ("robot_test", &test, rd.seed_test, &test_stats),
    ] {
        emit_dataset(
            opts,
            name,
            &robot_data::robot_csv(arm, set)?,
            &sidecar(
                name,
                "robot_data::generate_robot_dataset",
                seed,
                set.len(),
                to_json(rd),
                to_json(stats),
            ),
        )?;
    }
    let dir = &opts.fixtures_dir;
    let tool = dataset::read_tool_csv(&dir.join("tool_train.csv"))?;
    let train = robot_data::read_robot_csv(&dir.join("robot_train.csv"), arm)?;
    let test = robot_data::read_robot_csv(&dir.join("robot_test.csv"), arm)?;
    Ok(Datasets {
        tool,
        train,
        test,
        stats: DatasetStats {
            tool_train_rows: cfg.tool_data.n_samples,
            robot_train: train_stats,
            robot_test: test_stats,
        },
    })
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

fn comparison(per_seed: &[SeedResult]) -> Vec<Row> {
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

/// The name under which the paper-local Fig. 7 net enters the Fig. 9 left comparison.
pub const PAPER_LOCAL: &str = fig9::RESERVED_VARIANT_NAME;

/// One network seed's results of the paper's protocols, before the chosen Fig. 9 left variant
/// and the side pipelines (tool use, both arms) join them into a [`SeedResult`].
struct PaperSeed {
    seed: u64,
    fig7: Fig7Result,
    table1: Table1Result,
    fig9_left_paper_local: Fig9LeftResult,
    fig9_right: Fig9RightResult,
}

impl PaperSeed {
    /// The seed's whole result: these, the chosen variant's Fig. 7 and Fig. 9 left, its sweep
    /// through Eq. 7-8, and the seed's tool-use and bimanual results.
    fn finish(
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

/// One variant on one seed: its numbers and its net (kept for the coupled run).
#[derive(Clone)]
struct VariantOutcome {
    fig7: Fig7Result,
    fig9: Fig9LeftResult,
    net: DynamicElm,
}

/// Trains the Fig. 9 left variants `group` (which differ at most in their families' row
/// weights) for one seed from one set of sequences, and runs Fig. 7 and Fig. 9 left on each.
fn run_variant_group(
    cfg: &ExperimentConfig,
    group: &[&ToolNetVariant],
    tool: &[ToolSample],
    stick: &Stick,
    seed: u64,
) -> Result<Vec<VariantOutcome>, ExperimentError> {
    let v = group[0];
    let weights: Vec<Vec<f64>> = group.iter().map(|v| v.weights()).collect();
    let families = v.families_on(stick);
    let families: Vec<&dyn SequenceFamily> = families.iter().map(AsRef::as_ref).collect();
    let nets = model::train_tool_net_weights(&v.tool_net, &families, &weights, tool, seed)?;
    nets.into_par_iter()
        .map(|net| {
            Ok(VariantOutcome {
                fig7: fig7::summarize(&fig7::run_trials(&cfg.fig7, &net, stick)),
                fig9: fig9::run(&cfg.hysteresis.fig9_left, &net)?,
                net,
            })
        })
        .collect()
}

/// Runs every variant for one seed, those that differ only in row weights trained together;
/// the results in the variants' order.
fn run_variants(
    cfg: &ExperimentConfig,
    tool: &[ToolSample],
    stick: &Stick,
    seed: u64,
) -> Result<Vec<VariantOutcome>, ExperimentError> {
    let variants = &cfg.hysteresis.variants;
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, v) in variants.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|g| variants[g[0]].same_but_weights(v))
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    let results = groups
        .par_iter()
        .map(|g| {
            let members: Vec<&ToolNetVariant> = g.iter().map(|&i| &variants[i]).collect();
            run_variant_group(cfg, &members, tool, stick, seed)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut out: Vec<Option<VariantOutcome>> = vec![None; variants.len()];
    for (g, rs) in groups.iter().zip(results) {
        for (&i, r) in g.iter().zip(rs) {
            out[i] = Some(r);
        }
    }
    Ok(out
        .into_iter()
        .map(|r| r.expect("every variant is in a group"))
        .collect())
}

/// The index into `summaries` of the variant `name`.
fn named_variant(summaries: &[VariantSummary], name: &str) -> Result<usize, ExperimentError> {
    summaries
        .iter()
        .position(|s| s.name == name)
        .ok_or_else(|| ExperimentError::config("hysteresis.choice", format!("no variant `{name}`")))
}

/// The index into `summaries` of the reported variant, and why.
fn choose(
    choice: &VariantChoice,
    summaries: &[VariantSummary],
) -> Result<(usize, String), ExperimentError> {
    let by_rule = fig9::select_variant(summaries);
    match choice {
        VariantChoice::Named(name) => {
            let i = named_variant(summaries, name)?;
            let rule = by_rule.map_or("no variant".to_owned(), |j| {
                format!("`{}`", summaries[j].name)
            });
            Ok((
                i,
                format!("named in the config (the rule would choose {rule})"),
            ))
        }
        VariantChoice::Rule => match by_rule {
            Some(i) => Ok((
                i,
                "the rule: of the variants with an open, persistent loop on every compared seed, \
                 the one with the most Fig. 7 trials within 1 cm and 1 deg"
                    .to_owned(),
            )),
            None => Ok((
                0,
                "no variant has an open, persistent loop on every compared seed; the paper-local \
                 net is shown"
                    .to_owned(),
            )),
        },
    }
}

/// What a tool-use pipeline beside the paper's returns: its data, every seed's results, the
/// saved model files (relative to the output folder) and the phase times.
struct SideRun<D, S> {
    data: D,
    seeds: Vec<S>,
    models: Vec<String>,
    timing: Vec<(String, f64)>,
}

/// Both arms on one stick for every network seed: generates the bimanual data, trains the
/// bimanual model, saves it as `models/bimanual_seed<N>.json` under `out_dir`, runs the
/// bimanual grasp trials.
fn bimanual_seeds(
    cfg: &bimanual_exp::BimanualConfig,
    seeds: &[u64],
    out_dir: &std::path::Path,
) -> Result<SideRun<bimanual_exp::BimanualData, BimanualTrials>, ExperimentError> {
    let mut timing = Vec::new();
    let mut out = Vec::new();
    let mut models = Vec::new();
    let t = Instant::now();
    let data = bimanual_exp::generate_data(cfg)?;
    timing.push((
        format!(
            "bimanual: grasp data for both arms ({} samples)",
            cfg.data.n_samples
        ),
        t.elapsed().as_secs_f64(),
    ));
    let data_ref = &data;
    for &seed in seeds {
        let data = data_ref;
        let t = Instant::now();
        let model = bimanual_exp::train(cfg, data, seed)?;
        timing.push((
            format!("seed {seed}: bimanual: train the tool ELM and both IK ELMs"),
            t.elapsed().as_secs_f64(),
        ));
        let model_name = format!("models/bimanual_seed{seed}.json");
        model.save(&data.arms, &out_dir.join(&model_name))?;
        models.push(model_name);
        let t = Instant::now();
        out.push(bimanual_exp::run_seed(cfg, data, &model, seed)?);
        timing.push((
            format!(
                "seed {seed}: bimanual: grasp trials ({})",
                cfg.trials.n_trials
            ),
            t.elapsed().as_secs_f64(),
        ));
    }
    Ok(SideRun {
        data,
        seeds: out,
        models,
        timing,
    })
}

/// Tool use on the arm for every network seed: generates the grasp data, trains the coupled
/// model, saves it as `models/coupled_seed<N>.json` under `out_dir`, runs the grasp trials and
/// Fig. 9 left on the arm.
fn tool_use_seeds(
    cfg: &embodied::EmbodiedConfig,
    seeds: &[u64],
    out_dir: &std::path::Path,
) -> Result<SideRun<embodied::EmbodiedData, embodied::EmbodiedSeed>, ExperimentError> {
    let mut timing = Vec::new();
    let mut timed = |name: String, t: Instant| timing.push((name, t.elapsed().as_secs_f64()));
    let mut out = Vec::new();
    let mut models = Vec::new();
    let t = Instant::now();
    let data = embodied::generate_data(cfg)?;
    timed(
        format!(
            "tool use: grasp data on the embodied stick ({} samples)",
            cfg.data.n_samples
        ),
        t,
    );
    let data_ref = &data;
    for &seed in seeds {
        let data = data_ref;
        let t = Instant::now();
        let coupled = embodied::train(cfg, data, seed)?;
        timed(format!("seed {seed}: tool use: train the coupled model"), t);
        let model_name = format!("models/coupled_seed{seed}.json");
        coupled.save(&data.arm, &out_dir.join(&model_name))?;
        models.push(model_name);
        let t = Instant::now();
        out.push(embodied::run_seed(cfg, data, &coupled, seed)?);
        timed(
            format!(
                "seed {seed}: tool use: grasp trials (2 x {}) and Fig. 9 left on the arm",
                cfg.trials.n_trials
            ),
            t,
        );
    }
    Ok(SideRun {
        data,
        seeds: out,
        models,
        timing,
    })
}

/// The reported variant when no comparison ran (`hysteresis.compare_seeds = 0`): the one the
/// config names (validation makes the choice a name then).
fn choose_uncompared(
    choice: &VariantChoice,
    summaries: &[VariantSummary],
) -> Result<(usize, String), ExperimentError> {
    let VariantChoice::Named(name) = choice else {
        return Err(ExperimentError::config(
            "hysteresis.choice",
            "the rule needs compared seeds (hysteresis.compare_seeds >= 1)",
        ));
    };
    Ok((
        named_variant(summaries, name)?,
        format!(
            "name in the config, without a comparison in this run (the rule chose it over the \
             variants on 3 seeds: `cargo xtask reproduce --config {COMPARE_CONFIG}` runs that \
             comparison again)"
        ),
    ))
}

/// The config file, relative to the repository, that runs the Fig. 9 left variant comparison.
pub const COMPARE_CONFIG: &str = "fixtures/configs/fig9_variants.json";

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
    // Tool use on the arms is independent of the paper's nets: the one-arm seeds and the
    // bimanual ones (each with its own data) run on their own threads beside the paper's
    // pipeline from the start, all sharing the rayon pool, so that one pipeline's sequential
    // stretches (data generation, sweeps, file writes) leave the cores to the others. Every
    // result is the same bits either way.
    let tool_use_thread = {
        let (cfg, seeds) = (cfg.tool_use.clone(), cfg.network_seeds.clone());
        let out_dir = opts.out_dir.clone();
        std::thread::spawn(move || tool_use_seeds(&cfg, &seeds, &out_dir))
    };
    // The bimanual seeds on a third thread: measured against running them after the paper's
    // nets (77 s median) and after the one-arm seeds on their thread (83 s), this order is the
    // fastest (70 s; docs/PERFORMANCE.md).
    let bimanual_thread = {
        let (cfg, seeds) = (cfg.bimanual.clone(), cfg.network_seeds.clone());
        let out_dir = opts.out_dir.clone();
        std::thread::spawn(move || bimanual_seeds(&cfg, &seeds, &out_dir))
    };
    let stick: Stick = cfg.tool_data.stick;
    let Datasets {
        tool,
        train,
        test,
        stats: dataset_stats,
    } = clock.phase("datasets (generate, write or check, read back)", || {
        datasets(&cfg, opts, &arm)
    })?;
    let start = table1::start_postures(&cfg.table1, &arm, &train)?;
    let fig8 = fig8::run(&cfg.fig8, &train);
    let support = clock.phase(
        "Fig. 9 right: where the families exist along the path",
        || fig9_right::path_support(&cfg.fig9_right, &cfg.robot_data, &arm, &train),
    )?;
    let mut tool_figures = None;
    let hyst = &cfg.hysteresis;
    let half_width = stick.morphology.indifference_half_width_m;
    let n_compare = hyst.compare_seeds.min(cfg.network_seeds.len());
    let mut per_seed = Vec::new();
    let mut paper_local_runs = Vec::new();
    // variant_runs[v][i]: variant v on compared seed i, with its full Fig. 9 left traces.
    let mut variant_runs: Vec<Vec<VariantOutcome>> = vec![Vec::new(); hyst.variants.len()];
    for (i, &seed) in cfg.network_seeds.iter().enumerate() {
        let tool_net = clock.phase(&format!("seed {seed}: train tool ELM"), || {
            model::train_tool_net(&cfg.tool_net, &cfg.tool_families, &tool, seed)
        })?;
        let fig7 = clock.phase(
            &format!("seed {seed}: Fig. 7 ({} trials)", cfg.fig7.trials),
            || {
                Ok(fig7::summarize(&fig7::run_trials(
                    &cfg.fig7, &tool_net, &stick,
                )))
            },
        )?;
        let fig9_left_paper_local = clock.phase(
            &format!("seed {seed}: Fig. 9 left, Fig. 7 tool ELM"),
            || fig9::run(&hyst.fig9_left, &tool_net),
        )?;
        if i == 0 {
            tool_figures = Some(clock.phase(&format!("seed {seed}: Fig. 5 and 6"), || {
                Ok((
                    fig5::run(&cfg.fig5, &tool_net, &stick)?,
                    fig6::run(&cfg.fig6, &tool_net, &stick)?,
                ))
            })?);
        }
        let ik_net = clock.phase(&format!("seed {seed}: train IK ELM"), || {
            model::train_ik_net(&cfg.ik_net, &cfg.ik_families, &train, seed)
        })?;
        let table1 = clock.phase(
            &format!("seed {seed}: Table 1 ({} runs)", train.len() + test.len()),
            || {
                let a = table1::run_samples(&cfg.table1, &ik_net, &arm, &start, &train)?;
                let b = table1::run_samples(&cfg.table1, &ik_net, &arm, &start, &test)?;
                Ok(table1_result(&a, &b))
            },
        )?;
        let fig9_right = clock.phase(&format!("seed {seed}: Fig. 9 right"), || {
            fig9_right::run(&cfg.fig9_right, &ik_net, &arm, &train, &support)
        })?;
        if i < n_compare || n_compare == 0 {
            paper_local_runs.push(VariantRun::new(seed, fig7.clone(), &fig9_left_paper_local));
        }
        if i < n_compare {
            let runs = clock.phase(
                &format!(
                    "seed {seed}: Fig. 9 left variants ({}: train, Fig. 7, sweeps)",
                    hyst.variants.len()
                ),
                || run_variants(&cfg, &tool, &stick, seed),
            )?;
            for (slot, run) in variant_runs.iter_mut().zip(runs) {
                slot.push(run);
            }
        }
        let paper = PaperSeed {
            seed,
            fig7,
            table1,
            fig9_left_paper_local,
            fig9_right,
        };
        per_seed.push((paper, tool_net, ik_net));
    }
    let mut summaries = vec![VariantSummary::new(
        PAPER_LOCAL,
        "the Fig. 7 tool ELM: the paper's 7 local sequences (Sigma = 0.001 I), perturbed grasp \
         axes put back on the unit sphere (as the closed loop keeps them)",
        paper_local_runs,
        half_width,
    )];
    for (v, runs) in hyst.variants.iter().zip(&variant_runs) {
        let runs = cfg
            .network_seeds
            .iter()
            .zip(runs)
            .map(|(&seed, o)| VariantRun::new(seed, o.fig7.clone(), &o.fig9))
            .collect();
        summaries.push(VariantSummary::new(
            &v.name,
            &v.description,
            runs,
            half_width,
        ));
    }
    let (chosen, choice_reason) = if n_compare == 0 {
        choose_uncompared(&hyst.choice, &summaries)?
    } else {
        choose(&hyst.choice, &summaries)?
    };
    // The chosen variant on every seed: reuse the compared seeds' runs, train the rest.
    let chosen_variant = (chosen > 0).then(|| &hyst.variants[chosen - 1]);
    let mut chosen_runs: Vec<VariantOutcome> = match chosen_variant {
        Some(_) => std::mem::take(&mut variant_runs[chosen - 1]),
        None => Vec::new(),
    };
    let start_q = table1::start_postures(
        &table1::Table1Config {
            start: table1::IkStart::TrainingMean,
            ..cfg.table1.clone()
        },
        &arm,
        &train,
    )?
    .upper;
    let mut seeds_out = Vec::new();
    for (i, (paper, tool_net, ik_net)) in per_seed.into_iter().enumerate() {
        let seed = paper.seed;
        let outcome = match chosen_variant {
            None => VariantOutcome {
                fig7: paper.fig7.clone(),
                fig9: paper.fig9_left_paper_local.clone(),
                net: tool_net,
            },
            Some(v) if i >= chosen_runs.len() => {
                let run = clock.phase(
                    &format!("seed {seed}: Fig. 9 left, chosen variant `{}`", v.name),
                    || run_variant_group(&cfg, &[v], &tool, &stick, seed),
                )?;
                run.into_iter().next().expect("one variant, one result")
            }
            Some(_) => chosen_runs[i].clone(),
        };
        let fig9_left_coupled =
            clock.phase(&format!("seed {seed}: Fig. 9 left through Eq. 7-8"), || {
                fig9::run_coupled(
                    &hyst.fig9_left,
                    &outcome.net,
                    &ik_net,
                    &start_q,
                    &cfg.placement,
                    &arm,
                    hyst.coupled_follow_tolerance_m,
                )
            })?;
        if i >= chosen_runs.len() {
            chosen_runs.push(outcome.clone());
        }
        seeds_out.push((paper, outcome, fig9_left_coupled));
    }
    let SideRun {
        data: embodied_data,
        seeds: tool_use_out,
        models: model_files,
        timing: tool_use_timing,
    } = tool_use_thread
        .join()
        .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
    let SideRun {
        data: bimanual_data,
        seeds: bimanual_out,
        models: bimanual_models,
        timing: bimanual_timing,
    } = bimanual_thread
        .join()
        .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
    for (phase, seconds) in tool_use_timing.into_iter().chain(bimanual_timing) {
        (clock.observer)(Event::Done {
            phase: &phase,
            seconds,
        });
        clock.timing.push((phase, seconds));
    }
    let per_seed: Vec<SeedResult> = seeds_out
        .into_iter()
        .zip(tool_use_out)
        .zip(bimanual_out)
        .map(|(((paper, outcome, coupled), tool_use), bimanual)| {
            paper.finish(outcome, coupled, tool_use, bimanual)
        })
        .collect();
    if n_compare == 0 {
        // No comparison ran: the table holds the Fig. 7 net and the chosen variant, both on
        // every seed.
        if let Some(v) = chosen_variant {
            let runs = cfg
                .network_seeds
                .iter()
                .zip(&chosen_runs)
                .map(|(&seed, o)| VariantRun::new(seed, o.fig7.clone(), &o.fig9))
                .collect();
            summaries[chosen] = VariantSummary::new(&v.name, &v.description, runs, half_width);
        }
        summaries.retain(|v| !v.runs.is_empty());
    }
    let chosen_name = match chosen_variant {
        Some(v) => v.name.clone(),
        None => PAPER_LOCAL.to_owned(),
    };
    let (fig5, fig6) = tool_figures.expect("the first seed runs Fig. 5 and 6");
    let rows = comparison(&per_seed);
    timing.push(("total".to_owned(), total.elapsed().as_secs_f64()));
    let n_seeds = per_seed.len();
    let results = Results {
        fig5,
        fig6,
        fig8,
        fig9_right: per_seed[0].fig9_right.clone(),
        fig9_right_support: support,
        fig7: per_seed[0].fig7.clone(),
        fig9_left: per_seed[0].fig9_left.clone(),
        fig9_left_coupled: per_seed[0].fig9_left_coupled.clone(),
        fig9_chosen: chosen_name,
        fig9_choice_reason: choice_reason,
        fig9_variants: summaries,
        table1: per_seed[0].table1.clone(),
        comparison: rows.clone(),
        per_seed,
        tool_use: tool_use_run(&embodied_data, model_files),
        bimanual: BimanualRun {
            left: ArmInfo::of(&bimanual_data.arms.left),
            right: ArmInfo::of(&bimanual_data.arms.right),
            data: bimanual_data.stats.clone(),
            models: bimanual_models,
        },
        datasets: dataset_stats,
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
    let results_path = opts.out_dir.join("results.json");
    let mut json =
        serde_json::to_string_pretty(&results).map_err(|source| ExperimentError::Json {
            path: results_path.clone(),
            source,
        })?;
    json.push('\n');
    write_atomic(&results_path, json.as_bytes())?;
    report::check_finite(&results.comparison, &results_path)?;
    crate::figures::fig9_left_svg(
        &results.fig9_left,
        results
            .config
            .tool_data
            .stick
            .morphology
            .indifference_half_width_m,
        &format!(
            "Fig. 9 left: `{}`, network seed {}",
            results.fig9_chosen, results.seeds.networks[0]
        ),
        &opts.out_dir.join("figures/fig9_left.svg"),
    )?;
    let seed1 = results.seeds.networks[0];
    let fig_dir = opts.out_dir.join("figures");
    crate::plots_tool::fig5_svg(
        &results.fig5,
        &format!("Fig. 5: the tool ELM at p = 0, network seed {seed1}"),
        &fig_dir.join("fig5.svg"),
    )?;
    crate::plots_tool::fig6_svg(
        &results.fig6,
        &format!("Fig. 6: flow fields in the x-z plane, network seed {seed1}"),
        &fig_dir.join("fig6.svg"),
    )?;
    crate::plots_ik::fig8_svg(
        &results.fig8,
        "Fig. 8: D2, hand positions by solution family",
        &fig_dir.join("fig8.svg"),
    )?;
    crate::plots_ik::fig9_right_svg(
        &results.fig9_right,
        &format!("Fig. 9 right: the IK ELM along the path and back, network seed {seed1}"),
        &fig_dir.join("fig9_right.svg"),
    )?;
    crate::plots_arm::draw_scenes(
        &embodied_data.arm,
        &embodied::scenes(
            &results.config.tool_use,
            &embodied_data,
            &results.per_seed[0].tool_use,
        )?,
        &fig_dir.join("tool_use_arm.svg"),
    )?;
    crate::plots_arm::draw_scenes_of(
        &[&bimanual_data.arms.left, &bimanual_data.arms.right],
        &bimanual_exp::scenes(
            &results.config.bimanual,
            &bimanual_data,
            &results.per_seed[0].bimanual_trials,
        )?,
        &fig_dir.join("bimanual_fig3.svg"),
    )?;
    let report_path = opts.out_dir.join("report.md");
    write_atomic(
        &report_path,
        crate::report_md::render(&results, &rows, n_seeds).as_bytes(),
    )?;
    Ok(Summary {
        table: report::text_table(&rows, n_seeds),
        results_path,
        report_path,
        results,
    })
}

fn tool_use_run(data: &embodied::EmbodiedData, models: Vec<String>) -> ToolUseRun {
    ToolUseRun {
        arm: ArmInfo::of(&data.arm),
        data: data.d1_stats.clone(),
        d2_data: data.d2_stats.clone(),
        models,
    }
}
