//! The Fig. 9 left variants: trained and run on the compared seeds, summarised, one chosen by the
//! config's rule or name, and that one run on every seed.

use rayon::prelude::*;
use state_prediction::{Committee, SequenceFamily, Variance};
use stick_tool::Stick;

use super::Clock;
use super::paper::PaperRun;
use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::dataset::ToolSample;
use crate::fig7::{self, Fig7Result};
use crate::fig9::{
    self, Fig9LeftResult, ToolNetVariant, VariantChoice, VariantRun, VariantSummary,
};
use crate::model;

/// One variant on one seed: its numbers and its committee of tool ELMs (kept for the coupled
/// run).
#[derive(Clone)]
pub(super) struct VariantOutcome {
    pub(super) fig7: Fig7Result,
    pub(super) fig9: Fig9LeftResult,
    pub(super) net: Committee,
}

/// Trains the Fig. 9 left variants `group` (which differ at most in their families' row
/// weights) for one seed from one set of sequences per committee member
/// (`tool_committee`), and runs Fig. 7 and Fig. 9 left on each variant's committee.
fn run_variant_group(
    cfg: &ExperimentConfig,
    group: &[&ToolNetVariant],
    tool: &[ToolSample],
    stick: &Stick,
    seed: u64,
) -> Result<Vec<VariantOutcome>, ExperimentError> {
    let v = group[0];
    let weights: Vec<Vec<f64>> = group.iter().map(|v| v.weights()).collect();
    // Each member seed trains every setting at once; committee k takes setting k of each.
    let mut members = cfg
        .tool_committee
        .member_seeds(seed)?
        .into_par_iter()
        .map(|s| {
            let families = v.families_on(stick);
            let families: Vec<&dyn SequenceFamily> = families.iter().map(AsRef::as_ref).collect();
            model::train_tool_net_weights(&v.tool_net, &families, &weights, tool, s)
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .map(Vec::into_iter)
        .collect::<Vec<_>>();
    let committees = (0..group.len())
        .map(|_| {
            let nets = members
                .iter_mut()
                .map(|m| m.next().expect("one net per setting"));
            Committee::new(nets.collect())
        })
        .collect::<Result<Vec<_>, _>>()?;
    committees
        .into_par_iter()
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
pub(super) fn run_variants(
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

/// What the Fig. 7 net is, from the config: its standard sequences, input weights and extra
/// families.
fn fig7_net_description(cfg: &ExperimentConfig) -> String {
    let sp = &cfg.tool_net;
    let elm = &sp.elm;
    let scales = match elm.input_weight_scales.as_deref() {
        Some(s)
            if s.len() == 12
                && s[..6].iter().all(|&v| v == s[0])
                && s[6..].iter().all(|&v| v == s[6]) =>
        {
            format!("W_in {} on p, {} on e", s[0], s[6])
        }
        Some(_) => "per-input W_in scales".to_owned(),
        None => format!("W_in {} on every input", elm.input_weight_scale),
    };
    let sigma = match &sp.perturbation.variance {
        Variance::Isotropic(v) => format!("{v} I"),
        Variance::PerComponent(v) => format!("diag {v:?}"),
    };
    let mut d = format!(
        "the Fig. 7 tool ELM: the paper's {} local sequences (Sigma = {sigma}){}, {scales}",
        sp.n_sequences,
        if sp.unit_blocks.is_empty() {
            ""
        } else {
            " with the perturbed grasp axes put back on the unit sphere"
        }
    );
    for f in &cfg.tool_families {
        d.push_str(", plus ");
        d.push_str(&f.describe());
    }
    let m = cfg.tool_committee.size;
    if m > 1 {
        d.push_str(&format!(
            "; a committee of {m} such nets (R = {} each), the mean of their velocities",
            elm.n_hidden
        ));
    }
    d
}

/// The config file, relative to the repository, that runs the Fig. 9 left variant comparison.
pub const COMPARE_CONFIG: &str = "fixtures/configs/fig9_variants.json";

/// The Fig. 9 left comparison: each variant's summary over the compared seeds (the paper-local
/// net first), the one reported and why.
pub(super) struct Selection {
    summaries: Vec<VariantSummary>,
    /// The index into `summaries` of the reported variant (0: the paper-local net).
    chosen: usize,
    reason: String,
}

/// What the comparison reports once the chosen variant ran on every seed.
pub(super) struct Reported {
    /// The compared variants (every seed's run of the chosen one when none were compared).
    pub(super) summaries: Vec<VariantSummary>,
    /// The reported variant's name.
    pub(super) chosen: String,
    /// Why it was chosen.
    pub(super) reason: String,
}

impl Selection {
    /// Summarises the variants of the compared seeds in `runs` and chooses one by
    /// `cfg.hysteresis.choice`.
    pub(super) fn new(cfg: &ExperimentConfig, runs: &[PaperRun]) -> Result<Self, ExperimentError> {
        let hyst = &cfg.hysteresis;
        let half_width = cfg.tool_data.stick.morphology.indifference_half_width_m;
        let n_compare = hyst.compare_seeds.min(cfg.network_seeds.len());
        let paper_local_runs = runs
            .iter()
            .take(if n_compare == 0 {
                runs.len()
            } else {
                n_compare
            })
            .map(|r| {
                VariantRun::new(
                    r.paper.seed,
                    r.paper.fig7.clone(),
                    &r.paper.fig9_left_paper_local,
                )
            })
            .collect();
        let mut summaries = vec![VariantSummary::new(
            fig9::FIG7_NET,
            &fig7_net_description(cfg),
            paper_local_runs,
            half_width,
        )];
        for (k, v) in hyst.variants.iter().enumerate() {
            let compared = runs
                .iter()
                .filter_map(|r| {
                    let o = &r.variants.as_ref()?[k];
                    Some(VariantRun::new(r.paper.seed, o.fig7.clone(), &o.fig9))
                })
                .collect();
            summaries.push(VariantSummary::new(
                &v.name,
                &v.description,
                compared,
                half_width,
            ));
        }
        let (chosen, reason) = if n_compare == 0 {
            choose_uncompared(&hyst.choice, &summaries)?
        } else {
            choose(&hyst.choice, &summaries)?
        };
        Ok(Self {
            summaries,
            chosen,
            reason,
        })
    }

    /// The chosen variant, `None` for the Fig. 7 net.
    fn variant<'c>(&self, cfg: &'c ExperimentConfig) -> Option<&'c ToolNetVariant> {
        (self.chosen > 0).then(|| &cfg.hysteresis.variants[self.chosen - 1])
    }

    /// The chosen variant on the seed of `run`: the Fig. 7 net's own runs if that is the one,
    /// the compared run where the seed was compared (taken out of `run`), else trained now.
    pub(super) fn outcome(
        &self,
        cfg: &ExperimentConfig,
        tool: &[ToolSample],
        run: &mut PaperRun,
        clock: &mut Clock<'_, '_>,
    ) -> Result<VariantOutcome, ExperimentError> {
        let seed = run.paper.seed;
        let Some(v) = self.variant(cfg) else {
            return Ok(VariantOutcome {
                fig7: run.paper.fig7.clone(),
                fig9: run.paper.fig9_left_paper_local.clone(),
                net: run.tool_net.clone(),
            });
        };
        if let Some(mut compared) = run.variants.take() {
            return Ok(compared.swap_remove(self.chosen - 1));
        }
        let stick = &cfg.tool_data.stick;
        let trained = clock.phase(
            &format!("seed {seed}: Fig. 9 left, chosen variant `{}`", v.name),
            || run_variant_group(cfg, &[v], tool, stick, seed),
        )?;
        Ok(trained.into_iter().next().expect("one variant, one result"))
    }

    /// The comparison as reported, given the chosen variant's outcome on every seed. Without
    /// compared seeds the table holds the Fig. 7 net and the chosen variant, both on every seed.
    pub(super) fn report(self, cfg: &ExperimentConfig, outcomes: &[VariantOutcome]) -> Reported {
        let variant = self.variant(cfg);
        let mut summaries = self.summaries;
        let n_compare = cfg.hysteresis.compare_seeds.min(cfg.network_seeds.len());
        if n_compare == 0 {
            if let Some(v) = variant {
                let runs = cfg
                    .network_seeds
                    .iter()
                    .zip(outcomes)
                    .map(|(&seed, o)| VariantRun::new(seed, o.fig7.clone(), &o.fig9))
                    .collect();
                summaries[self.chosen] = VariantSummary::new(
                    &v.name,
                    &v.description,
                    runs,
                    cfg.tool_data.stick.morphology.indifference_half_width_m,
                );
            }
            summaries.retain(|v| !v.runs.is_empty());
        }
        Reported {
            summaries,
            chosen: variant.map_or_else(|| fig9::FIG7_NET.to_owned(), |v| v.name.clone()),
            reason: self.reason,
        }
    }
}
