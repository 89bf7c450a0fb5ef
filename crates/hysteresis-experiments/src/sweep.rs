//! `cargo xtask sweep`: one-at-a-time sweeps of the hyperparameters the paper leaves open, around
//! the preset, on the committed datasets. Each point retrains one network (a committee of
//! `tool_committee.size` or `ik_committee.size` nets) and re-runs its protocols (Fig. 7 and
//! Fig. 9 left for the tool ELM, Table 1 and Fig. 9 right for the IK ELM) for each sweep seed.
//! A point may add any extra sequence family ([`ExtraFamily`]), the grasp-axis one included.

use elm_core::BipConfig;
use serde::{Deserialize, Serialize};
use state_prediction::{GaussianFamily, PerturbationSpace, SpConfig, Variance, WideMixture};
use stick_tool::Stick;
use tool_use::{AlongAxisSequences, ExtraFamily, GraspAxisSequences};

use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::dataset::ToolSample;
use crate::model::{CommitteeConfig, CrossFamilySequences, StartSequences};
use crate::reproduce::{Event, table1_result};
use crate::robot_data::RobotSample;
use crate::stats::MeanStd;
use crate::{fig7, fig9, fig9_right, model, table1};

/// Which network a sweep point varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Net {
    /// The tool ELM, scored by Fig. 7.
    Tool,
    /// The IK ELM, scored by Table 1.
    Ik,
}

/// One point of a sweep: a network config differing from the preset in one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// The network.
    pub net: Net,
    /// The parameter varied (paper symbol and field).
    pub parameter: String,
    /// Its value at this point.
    pub value: String,
    /// The full network config.
    pub config: SpConfig,
    /// Its extra sequence families.
    pub families: Vec<ExtraFamily>,
    /// The IK ELM's start sequences (`ExperimentConfig::ik_start_sequences`; none on a tool
    /// ELM).
    pub start_sequences: Option<StartSequences>,
    /// The IK ELM's cross-family sequences (`ExperimentConfig::ik_cross_sequences`; none on a
    /// tool ELM).
    pub cross_sequences: Option<CrossFamilySequences>,
    /// The network's committee (`ExperimentConfig::tool_committee` or `ik_committee`; `None`:
    /// the config's).
    pub committee: Option<CommitteeConfig>,
}

/// The scores of one sweep point (means over the sweep seeds of the per-seed means).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The point.
    pub point: SweepPoint,
    /// Per score name, the mean ± std across seeds.
    pub scores: Vec<(String, MeanStd)>,
}

fn vary(base: &SpConfig, f: impl FnOnce(&mut SpConfig)) -> SpConfig {
    let mut c = base.clone();
    f(&mut c);
    c
}

/// The default sweep: each open parameter of each network, one at a time around the preset.
pub fn default_points(base: &ExperimentConfig) -> Vec<SweepPoint> {
    let mut points = Vec::new();
    for (net, sp, fams, starts) in [
        (Net::Tool, &base.tool_net, &base.tool_families, None),
        (
            Net::Ik,
            &base.ik_net,
            &base.ik_families,
            base.ik_start_sequences,
        ),
    ] {
        let mut add_full = |parameter: &str,
                            value: String,
                            config: SpConfig,
                            families: Vec<ExtraFamily>,
                            start_sequences: Option<StartSequences>| {
            points.push(SweepPoint {
                net,
                parameter: parameter.to_owned(),
                value,
                config,
                families,
                start_sequences,
                cross_sequences: (net == Net::Ik)
                    .then_some(base.ik_cross_sequences)
                    .flatten(),
                committee: Some(match net {
                    Net::Tool => base.tool_committee,
                    Net::Ik => base.ik_committee,
                }),
            });
        };
        let mut add_with =
            |parameter: &str, value: String, config: SpConfig, families: Vec<ExtraFamily>| {
                add_full(parameter, value, config, families, starts);
            };
        let mut add = |parameter: &str, value: String, config: SpConfig| {
            add_with(parameter, value, config, fams.clone());
        };
        add("preset", "-".into(), sp.clone());
        // Every scale but the preset's own (a net with per-input scales has none).
        let own = sp
            .elm
            .input_weight_scales
            .is_none()
            .then_some(sp.elm.input_weight_scale);
        for w in [0.1, 0.2, 0.5, 1.0].into_iter().filter(|&w| Some(w) != own) {
            add(
                "input weight scale w (W_in ~ U(-w, w) on every input)",
                format!("{w}"),
                vary(sp, |c| {
                    c.elm.input_weight_scale = w;
                    c.elm.input_weight_scales = None;
                }),
            );
        }
        for r in [500, 1000, 1500]
            .into_iter()
            .filter(|&r| r != sp.elm.n_hidden)
        {
            add(
                "R (hidden neurons)",
                format!("{r}"),
                vary(sp, |c| c.elm.n_hidden = r),
            );
        }
        for a in [1e-8, 1e-4] {
            add(
                "alpha (ridge, Eq. 3)",
                format!("{a:e}"),
                vary(sp, |c| c.elm.ridge_alpha = a),
            );
        }
        add("dt (Eq. 2)", "0.5".into(), vary(sp, |c| c.dt = 0.5));
        add(
            "BIP (mu = 0.2)",
            "on".into(),
            vary(sp, |c| c.elm.bip = Some(BipConfig::neumann_steil())),
        );
        // The other units than the preset's.
        let (units, name) = match sp.perturbation.space {
            PerturbationSpace::Raw => (PerturbationSpace::Normalised, "normalised"),
            PerturbationSpace::Normalised => (PerturbationSpace::Raw, "raw"),
        };
        add(
            "perturbation units",
            name.into(),
            vary(sp, |c| c.perturbation.space = units),
        );
        match net {
            Net::Tool => {
                for v in [0.0001, 0.01] {
                    add(
                        "Sigma (variance)",
                        format!("{v}"),
                        vary(sp, |c| c.perturbation.variance = Variance::Isotropic(v)),
                    );
                }
                // Fig. 7 starts anywhere in [-1, 1]^3, far outside the paper's local sequences:
                // wide sequences in the position block only keep the grasp-axis training local.
                for v in [0.03, 0.1, 0.3] {
                    add(
                        "wide sequences (position only)",
                        format!("3 x variance {v}"),
                        vary(sp, |c| {
                            c.n_sequences = 10;
                            c.perturbation.wide = Some(WideMixture {
                                n_sequences: 3,
                                variance: Variance::PerComponent(vec![
                                    v, v, v, 0.001, 0.001, 0.001,
                                ]),
                            });
                        }),
                    );
                }
            }
            Net::Ik => {
                add(
                    "wide sequences",
                    "none (paper: S = 7 local)".into(),
                    vary(sp, |c| {
                        c.n_sequences = 7;
                        c.perturbation.wide = None;
                    }),
                );
                for v in [0.1, 1.0] {
                    add(
                        "wide sequences",
                        format!("3 x variance {v}"),
                        vary(sp, |c| {
                            c.n_sequences = 10;
                            c.perturbation.wide = Some(WideMixture {
                                n_sequences: 3,
                                variance: Variance::Isotropic(v),
                            });
                        }),
                    );
                }
            }
        }
        if net == Net::Tool {
            // The input weights on the tool pose p alone (the state's stay): how fast the flow
            // may change with the pose.
            for scale in [0.03, 0.1, 0.2] {
                add(
                    "W_in scale on p (W_in ~ U(-w, w) on the 6 pose inputs)",
                    format!("{scale}"),
                    vary(sp, |c| {
                        let e = c
                            .elm
                            .input_weight_scales
                            .as_ref()
                            .and_then(|s| s.get(6).copied())
                            .unwrap_or(c.elm.input_weight_scale);
                        c.elm.input_weight_scales = Some([[scale; 6], [e; 6]].concat());
                    }),
                );
            }
            // The great-circle grasp-axis sequences that teach the stick's end morphology
            // (Fig. 9 left): what their row weight costs in Fig. 7 and whether the loop opens.
            // The preset's family is varied where it has one, else one is added.
            for weight in [0.0, 0.02, 0.05, 0.1] {
                let family = |w| {
                    ExtraFamily::GraspAxis(GraspAxisSequences {
                        weight: w,
                        ..GraspAxisSequences::standard()
                    })
                };
                add_with(
                    "grasp-axis family (3 seq., K = 10, row weight)",
                    format!("w = {weight}"),
                    sp.clone(),
                    with_family(fams, family(weight), |f| {
                        matches!(f, ExtraFamily::GraspAxis(_)).then(|| f.with_weight(weight))
                    }),
                );
            }
            // The along-axis sequences that run back from past the stick ends: their reach.
            for along_variance in [0.005, 0.01, 0.04] {
                let with = |f: AlongAxisSequences| {
                    ExtraFamily::AlongAxis(AlongAxisSequences {
                        along_variance,
                        ..f
                    })
                };
                add_with(
                    "along-axis family (3 seq., K = 10, variance along the axis)",
                    format!("{along_variance} m^2"),
                    sp.clone(),
                    with_family(fams, with(AlongAxisSequences::standard()), |f| match f {
                        ExtraFamily::AlongAxis(a) => Some(with(*a)),
                        _ => None,
                    }),
                );
            }
        }
        if net == Net::Ik {
            // The paper's 7 local sequences at full weight plus a down-weighted wide family:
            // basins grow without the wide rows pulling the attractors.
            let paper_local = vary(sp, |c| {
                c.n_sequences = 7;
                c.perturbation.wide = None;
            });
            for (k, weight) in [(5, 0.05), (5, 0.2), (10, 0.05), (10, 0.2)] {
                add_with(
                    "wide family (3 seq., variance 0.3, K, row weight)",
                    format!("K = {k}, w = {weight}"),
                    paper_local.clone(),
                    vec![ExtraFamily::Gaussian(GaussianFamily {
                        n_sequences: 3,
                        n_steps: k,
                        weight,
                        variance: Variance::Isotropic(0.3),
                        unit_blocks: Vec::new(),
                    })],
                );
            }
            // The sequences from each family's start posture: their row weight (0: none).
            for weight in [0.0, 0.1, 1.0] {
                add_full(
                    "start sequences (3 seq., K = 10, from the family's start posture, row weight)",
                    format!("w = {weight}"),
                    sp.clone(),
                    fams.clone(),
                    (weight > 0.0).then(|| StartSequences {
                        weight,
                        ..starts.unwrap_or_else(StartSequences::preset)
                    }),
                );
            }
        }
    }
    // The committee's size M, after each network's other points: what each further net buys.
    for (net, committee, sizes) in [
        (Net::Tool, base.tool_committee, [1, 2, 5]),
        (Net::Ik, base.ik_committee, [1, 2, 3]),
    ] {
        let Some(preset) = points
            .iter()
            .find(|p| p.net == net && p.parameter == "preset")
            .cloned()
        else {
            continue;
        };
        let at = points
            .iter()
            .rposition(|p| p.net == net)
            .map_or(points.len(), |i| i + 1);
        let added: Vec<SweepPoint> = sizes
            .into_iter()
            .filter(|&m| m != committee.size)
            .map(|size| SweepPoint {
                parameter: format!(
                    "committee size M (nets run as one, seeds s + {} j)",
                    committee.seed_stride
                ),
                value: format!("{size}"),
                committee: Some(CommitteeConfig { size, ..committee }),
                ..preset.clone()
            })
            .collect();
        points.splice(at..at, added);
    }
    // The IK ELM's cross-family sequences: their row weight (0: none).
    if let Some(preset) = points
        .iter()
        .find(|p| p.net == Net::Ik && p.parameter == "preset")
        .cloned()
    {
        let cross = base
            .ik_cross_sequences
            .unwrap_or_else(CrossFamilySequences::preset);
        for weight in [0.0, 0.3, 3.0] {
            points.push(SweepPoint {
                parameter:
                    "cross-family sequences (1 seq., K = 10, where one family only, row weight)"
                        .into(),
                value: format!("w = {weight}"),
                cross_sequences: (weight > 0.0).then_some(CrossFamilySequences { weight, ..cross }),
                ..preset.clone()
            });
        }
    }
    points
}

/// `families` with every family that `change` maps replaced by its image, or `added` appended
/// when `change` maps none.
fn with_family(
    families: &[ExtraFamily],
    added: ExtraFamily,
    change: impl Fn(&ExtraFamily) -> Option<ExtraFamily>,
) -> Vec<ExtraFamily> {
    let mut changed = false;
    let mut out: Vec<ExtraFamily> = families
        .iter()
        .map(|f| {
            change(f).map_or_else(
                || f.clone(),
                |g| {
                    changed = true;
                    g
                },
            )
        })
        .collect();
    if !changed {
        out.push(added);
    }
    out
}

/// The data a sweep runs on.
pub struct SweepData<'a> {
    /// D1.
    pub tool: &'a [ToolSample],
    /// D2.
    pub train: &'a [RobotSample],
    /// The test set.
    pub test: &'a [RobotSample],
    /// The arm D2 belongs to (the paper's: [`ExperimentConfig::paper_arm`]).
    pub arm: &'a tool_use::ArmDescription,
}

/// What the IK ELM's protocols take from D2 alone, derived once per sweep: Table 1's start
/// postures, where the families exist along Fig. 9 right's path, and the preset's fine IK ELM
/// of every seed (`ik_refinement`; the same for every point, which vary the IK ELM only).
struct IkInputs {
    start: table1::StartPostures,
    support: fig9_right::PathSupport,
    fine: Vec<(u64, state_prediction::Committee)>,
}

impl IkInputs {
    fn fine<'a>(&'a self, base: &'a ExperimentConfig, seed: u64) -> Option<model::FineStage<'a>> {
        let run = &base.ik_refinement.as_ref()?.run;
        let (_, net) = self.fine.iter().find(|(s, _)| *s == seed)?;
        Some(model::FineStage { net, run })
    }
}

fn score_point(
    base: &ExperimentConfig,
    point: &SweepPoint,
    data: &SweepData<'_>,
    ik: Option<&IkInputs>,
    seed: u64,
) -> Result<Vec<(String, f64)>, ExperimentError> {
    Ok(match point.net {
        Net::Tool => {
            let stick: Stick = base.tool_data.stick;
            let net = model::train_tool_committee(
                &point.config,
                &point.families,
                &point.committee.unwrap_or(base.tool_committee),
                &stick,
                data.tool,
                seed,
            )?;
            let r = fig7::summarize(&fig7::run_trials(&base.fig7, &net, &stick));
            let f9 = fig9::run(&base.hysteresis.fig9_left, &net)?;
            let half_width = stick.morphology.indifference_half_width_m;
            let looped = f9.switches().open_beyond(half_width) && f9.persistent;
            // Fig. 7's four cells as the paper gives them: the mean and the std over trials.
            let mut scores = Vec::new();
            for (side, stats) in [("left", &r.left), ("right", &r.right)] {
                for (what, unit, m) in [
                    ("position", "cm", stats.position_cm),
                    ("orientation", "deg", stats.orientation_deg),
                ] {
                    scores.push((format!("{side} {what} [{unit}]"), m.mean));
                    scores.push((format!("{side} {what} std [{unit}]"), m.std));
                }
            }
            scores.extend([
                (
                    "within 1 cm and 1 deg [%]".into(),
                    100.0 * r.within_1cm_1deg,
                ),
                ("beyond a stick end [%]".into(), 100.0 * r.beyond_ends),
                (
                    "Fig. 9 left loop open and persistent [%]".into(),
                    if looped { 100.0 } else { 0.0 },
                ),
            ]);
            scores
        }
        Net::Ik => {
            let ik = ik.expect("derived when the sweep has IK points");
            let (start, support, fine) = (&ik.start, &ik.support, ik.fine(base, seed));
            let sequences = model::IkSequences {
                families: &point.families,
                start: point.start_sequences.as_ref().map(|s| (s, start)),
                cross: point.cross_sequences.as_ref(),
                // The base config's revisits, if set, for every point.
                revisits: base.ik_revisits.as_ref().map(|sequences| model::Revisits {
                    sequences,
                    from: start,
                    max_steps: base.table1.max_steps,
                    tolerance_rad: base.table1.tolerance_rad,
                }),
            };
            let net = model::train_ik_committee(
                &point.config,
                &sequences,
                &point.committee.unwrap_or(base.ik_committee),
                data.train,
                seed,
            )?;
            let run =
                |set| table1::run_samples_with(&base.table1, &net, fine, data.arm, start, set);
            let t = table1_result(&run(data.train)?, &run(data.test)?);
            // Fig. 9 right: a loop (the switch going up after the one going down), the same on
            // every repeated sweep.
            let f =
                fig9_right::run_with(&base.fig9_right, &net, fine, data.arm, data.train, support)?;
            let looped = f.hysteresis_steps.is_some_and(|h| h > 0) && f.persistent;
            vec![
                (
                    "upper train position [cm]".into(),
                    t.upper.train.position_cm.mean,
                ),
                (
                    "upper test position [cm]".into(),
                    t.upper.test.position_cm.mean,
                ),
                (
                    "lower train position [cm]".into(),
                    t.lower.train.position_cm.mean,
                ),
                (
                    "lower test position [cm]".into(),
                    t.lower.test.position_cm.mean,
                ),
                (
                    "test median position [cm]".into(),
                    0.5 * (t.upper.test.position_median_cm + t.lower.test.position_median_cm),
                ),
                (
                    "upper test orientation [deg]".into(),
                    t.upper.test.orientation_deg.mean,
                ),
                (
                    "lower test orientation [deg]".into(),
                    t.lower.test.orientation_deg.mean,
                ),
                (
                    "Fig. 9 right loop, the same every sweep [%]".into(),
                    if looped { 100.0 } else { 0.0 },
                ),
            ]
        }
    })
}

/// Runs every point for every seed.
///
/// # Errors
/// A training error (e.g. a singular system at a tiny alpha) stops the sweep.
pub fn run(
    base: &ExperimentConfig,
    points: &[SweepPoint],
    data: &SweepData<'_>,
    seeds: &[u64],
    observer: &mut dyn FnMut(Event<'_>),
) -> Result<Vec<SweepRow>, ExperimentError> {
    let ik = if points.iter().any(|p| p.net == Net::Ik) {
        Some(IkInputs {
            start: table1::start_postures(&base.table1, data.arm, data.train)?,
            support: fig9_right::path_support(
                &base.fig9_right,
                &base.robot_data,
                data.arm,
                data.train,
            )?,
            fine: match &base.ik_refinement {
                Some(r) => seeds
                    .iter()
                    .map(|&seed| Ok((seed, r.train(data.train, seed)?)))
                    .collect::<Result<_, ExperimentError>>()?,
                None => Vec::new(),
            },
        })
    } else {
        None
    };
    let mut rows = Vec::new();
    for point in points {
        let name = format!("{:?}: {} = {}", point.net, point.parameter, point.value);
        observer(Event::Start { phase: &name });
        let t = std::time::Instant::now();
        let mut per_seed: Vec<Vec<(String, f64)>> = Vec::new();
        for &seed in seeds {
            per_seed.push(score_point(base, point, data, ik.as_ref(), seed)?);
        }
        observer(Event::Done {
            phase: &name,
            seconds: t.elapsed().as_secs_f64(),
        });
        let scores = per_seed[0]
            .iter()
            .enumerate()
            .map(|(i, (label, _))| {
                let v: Vec<f64> = per_seed.iter().map(|s| s[i].1).collect();
                (label.clone(), MeanStd::of(&v))
            })
            .collect();
        rows.push(SweepRow {
            point: point.clone(),
            scores,
        });
    }
    Ok(rows)
}

/// Renders the sweep as Markdown, one table per network.
pub fn markdown(rows: &[SweepRow], n_seeds: usize) -> String {
    use std::fmt::Write as _;
    let mut md = format!(
        "# Hyperparameter sweep\n\nGenerated by `cargo xtask sweep`: one parameter at a time \
         around the preset, {n_seeds} network seed(s) per point (mean ± std across seeds of the \
         per-seed means).\n"
    );
    for net in [Net::Tool, Net::Ik] {
        let of: Vec<&SweepRow> = rows.iter().filter(|r| r.point.net == net).collect();
        let Some(first) = of.first() else { continue };
        let title = match net {
            Net::Tool => "Tool ELM (Fig. 7 and Fig. 9 left protocols)",
            Net::Ik => "IK ELM (Table 1 and Fig. 9 right protocols)",
        };
        let _ = writeln!(md, "\n## {title}\n");
        let _ = write!(md, "| parameter | value |");
        for (label, _) in &first.scores {
            let _ = write!(md, " {label} |");
        }
        let _ = write!(md, "\n|---|---|");
        for _ in &first.scores {
            let _ = write!(md, "---:|");
        }
        md.push('\n');
        for r in of {
            let _ = write!(md, "| {} | {} |", r.point.parameter, r.point.value);
            for (_, s) in &r.scores {
                let _ = write!(md, " {} |", s.display(2));
            }
            md.push('\n');
        }
    }
    md
}
