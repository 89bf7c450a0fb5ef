//! The tool-use pipelines beside the paper's: the coupled model on one arm and on both arms,
//! every network seed each, on their own threads from the start.
//!
//! They are independent of the paper's nets, so they run beside them, all sharing the rayon pool:
//! one pipeline's sequential stretches (data generation, sweeps, file writes) leave the cores to
//! the others. Every result is the same bits either way. The bimanual seeds have a thread of
//! their own: measured against running them after the paper's nets (77 s median) and after the
//! one-arm seeds on their thread (83 s), this order is the fastest (70 s; docs/PERFORMANCE.md).

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::Instant;

use super::{Clock, Event};
use crate::ExperimentError;
use crate::bimanual::{self as bimanual_exp, BimanualTrials};
use crate::config::ExperimentConfig;
use crate::embodied::{self, EmbodiedSeed};
use tool_use::pipeline::{self, PipelineConfig};

/// The two side pipelines, running.
pub(super) struct SideRuns {
    tool_use: JoinHandle<Result<SideRun<embodied::EmbodiedData, EmbodiedSeed>, ExperimentError>>,
    bimanual:
        JoinHandle<Result<SideRun<bimanual_exp::BimanualData, BimanualTrials>, ExperimentError>>,
}

/// The two side pipelines, done.
pub(super) struct SideResults {
    pub(super) tool_use: SideRun<embodied::EmbodiedData, EmbodiedSeed>,
    pub(super) bimanual: SideRun<bimanual_exp::BimanualData, BimanualTrials>,
}

impl SideRuns {
    /// Starts both pipelines for every network seed of `cfg`; they write their models under
    /// `out_dir`.
    pub(super) fn spawn(cfg: &ExperimentConfig, out_dir: &Path) -> Self {
        let tool_use = {
            let (cfg, seeds) = (cfg.tool_use.clone(), cfg.network_seeds.clone());
            let out_dir: PathBuf = out_dir.to_owned();
            std::thread::spawn(move || tool_use_seeds(&cfg, &seeds, &out_dir))
        };
        let bimanual = {
            let (cfg, seeds) = (cfg.bimanual.clone(), cfg.network_seeds.clone());
            let out_dir: PathBuf = out_dir.to_owned();
            std::thread::spawn(move || bimanual_seeds(&cfg, &seeds, &out_dir))
        };
        Self { tool_use, bimanual }
    }

    /// Waits for both (a panic in either is resumed here), and reports their phase times after
    /// the paper's.
    pub(super) fn join(self, clock: &mut Clock<'_, '_>) -> Result<SideResults, ExperimentError> {
        let tool_use = self
            .tool_use
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        let bimanual = self
            .bimanual
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
        for (phase, seconds) in tool_use.timing.iter().chain(&bimanual.timing) {
            (clock.observer)(Event::Done {
                phase,
                seconds: *seconds,
            });
            clock.timing.push((phase.clone(), *seconds));
        }
        Ok(SideResults { tool_use, bimanual })
    }
}

/// What a tool-use pipeline beside the paper's returns: its data, every seed's results, the
/// saved model files (relative to the output folder) and the phase times.
pub(super) struct SideRun<D, S> {
    pub(super) data: D,
    pub(super) seeds: Vec<S>,
    pub(super) models: Vec<String>,
    timing: Vec<(String, f64)>,
}

/// Both arms on one stick for every network seed, each step a call of the tool-use pipeline:
/// generates the bimanual data, trains the bimanual model, saves it as `models/bimanual_seed<N>.json` under `out_dir`, runs the
/// bimanual grasp trials.
fn bimanual_seeds(
    cfg: &pipeline::BimanualPipelineConfig,
    seeds: &[u64],
    out_dir: &Path,
) -> Result<SideRun<bimanual_exp::BimanualData, BimanualTrials>, ExperimentError> {
    let mut timing = Vec::new();
    let mut out = Vec::new();
    let mut models = Vec::new();
    let t = Instant::now();
    let arms = tool_use::bimanual::BimanualArms::icub_v2()?;
    let (samples, stats) = pipeline::generate_bimanual(cfg, &arms)?;
    let data = bimanual_exp::BimanualData {
        arms,
        samples,
        stats,
    };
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
        let model = pipeline::train_bimanual(cfg, &data.arms, &data.samples, seed)?;
        timing.push((
            format!("seed {seed}: bimanual: train the tool ELM and both IK ELMs"),
            t.elapsed().as_secs_f64(),
        ));
        let model_name = format!("models/bimanual_seed{seed}.json");
        model.save(&data.arms, &out_dir.join(&model_name))?;
        models.push(model_name);
        let t = Instant::now();
        out.push(pipeline::run_bimanual_trials(
            cfg, &data.arms, &model, seed,
        )?);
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

/// Tool use on the arm for every network seed: the tool-use pipeline's grasp data, then per
/// seed its coupled model (saved as `models/coupled_seed<N>.json` under `out_dir`), grasp
/// trials and Fig. 9 left on the arm ([`tool_use::pipeline::run_seed`]).
fn tool_use_seeds(
    cfg: &PipelineConfig,
    seeds: &[u64],
    out_dir: &Path,
) -> Result<SideRun<embodied::EmbodiedData, embodied::EmbodiedSeed>, ExperimentError> {
    let mut timing = Vec::new();
    let mut timed = |name: String, t: Instant| timing.push((name, t.elapsed().as_secs_f64()));
    let mut out = Vec::new();
    let mut models = Vec::new();
    let t = Instant::now();
    let arm = pipeline::arm(cfg)?;
    let data = embodied::EmbodiedData {
        data: pipeline::generate_run_data(cfg, &arm)?,
        arm,
    };
    timed(
        format!(
            "tool use: grasp data on the embodied stick ({} samples)",
            cfg.data.n_samples
        ),
        t,
    );
    for &seed in seeds {
        let t = Instant::now();
        let coupled = pipeline::train_on(cfg, &data.arm, &data.data, seed)?;
        timed(format!("seed {seed}: tool use: train the coupled model"), t);
        let model_name = format!("models/coupled_seed{seed}.json");
        coupled.save(&data.arm, &out_dir.join(&model_name))?;
        models.push(model_name);
        let t = Instant::now();
        let run = pipeline::run_seed(cfg, &data.arm, &data.data, &coupled, seed)?;
        out.push(embodied::EmbodiedSeed::of(run)?);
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
