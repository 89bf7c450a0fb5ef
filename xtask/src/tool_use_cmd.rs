//! `cargo xtask tool-use --arm A --tool T`: one arm and one tool end to end
//! ([`tool_use::pipeline`]), written to `target/tool-use/<arm>-<tool>/`: `results.json`,
//! `report.md`, `figures/arm_on_tool.svg` and the models. `T` is a tool name or a tool file
//! ([`tool_use::pipeline::ToolSpec::resolve`], `docs/tools.md`); a file's stem names the
//! directory.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use hysteresis_experiments::io::write_atomic;
use hysteresis_experiments::plots_arm::{ArmPose, Scene, draw_scenes};
use serde::Serialize;
use tool_use::ArmDescription;
use tool_use::data::GraspDataStats;
use tool_use::pipeline::{self, PipelineConfig, SeedRun};

/// What `results.json` holds (keys documented in `docs/RESULTS.md`, "tool-use").
#[derive(Serialize)]
struct Results<'a> {
    /// The arm preset's name.
    arm: &'a str,
    /// Its chain's base link: the root frame every position and axis is in.
    base_link: &'a str,
    /// Its chain's tip link (the hand frame FK gives).
    tip_link: &'a str,
    /// The movable joints, in the order of every `q`.
    joints: &'a [String],
    /// The tool's name: a preset's (`stick`, `wheel`) or a tool file's stem (`hook`); its
    /// geometry is `config.tool`.
    tool: &'a str,
    /// The whole config of the run (preset or defaults, file and choices merged).
    config: &'a PipelineConfig,
    /// What the pipeline chose for an arm file that leaves the placement or the rest posture
    /// open, with its reasons (every entry null for a preset).
    choices: &'a pipeline::Choices,
    /// The grasp data's statistics.
    data: &'a GraspDataStats,
    /// Per network seed: the summary (`success_rate`, ...) and every trial.
    grasp_trials: &'a [SeedRun],
    /// Per network seed, where the config asks for them: the trials from D2's postures
    /// (`trials_from_d2`) and Fig. 9 left in the arm (`sweep`); empty otherwise.
    #[serde(skip_serializing_if = "<[SeedExtra]>::is_empty")]
    extra: &'a [SeedExtra],
    /// How D2 was drawn, where it was drawn apart from D1 (`d2_margin_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    data_d2: Option<&'a GraspDataStats>,
    /// The first seed's tool ELM run alone from random starts, per tool pose: the share of
    /// runs that end on the tool and the flow field (`figures/attractor.svg` draws them).
    attractor: Vec<AttractorSummary<'a>>,
    /// The same for a tool ELM of the first seed trained on the whole tool's D1, reachable or
    /// not (`figures/whole_tool_attractor.svg`).
    whole_tool_attractor: Vec<AttractorSummary<'a>>,
    /// Wall time per phase (s).
    timing_s: &'a [(String, f64)],
}

/// Where the coupled model of network seed `seed` is saved, relative to the output directory.
fn model_file(seed: u64) -> String {
    format!("models/seed{seed}.json")
}

/// The attractor runs without their trajectories.
fn summary(runs: &[pipeline::AttractorRun]) -> Vec<AttractorSummary<'_>> {
    runs.iter()
        .map(|a| AttractorSummary {
            tool_pose: a.tool_pose,
            n_runs: a.ended_on_tool.len(),
            on_tool_rate: a.on_tool_rate,
            flow_toward_rate: a.flow_toward_rate,
            flow: &a.flow,
        })
        .collect()
}

/// What a run's config adds to a seed's trials from rest.
#[derive(Serialize)]
struct SeedExtra {
    seed: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    grasp_trials_from_d2: Option<pipeline::GraspTrials>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fig9_left_arm: Option<tool_use::arm_sweep::ArmSweepResult>,
}

/// One tool pose of the attractor runs, without the trajectories.
#[derive(Serialize)]
struct AttractorSummary<'a> {
    tool_pose: [f64; 6],
    n_runs: usize,
    on_tool_rate: f64,
    flow_toward_rate: f64,
    flow: &'a [[f64; 4]],
}

/// The name a tool argument gives the output directory: a name as it is, a file's stem
/// (`fixtures/tools/hook.json` -> `hook`).
pub fn tool_stem(tool: &str) -> String {
    if tool_use::pipeline::ToolSpec::NAMES.contains(&tool) {
        return tool.to_owned();
    }
    Path::new(tool)
        .file_stem()
        .map_or_else(|| tool.to_owned(), |s| s.to_string_lossy().into_owned())
}

/// The name an arm argument gives the output directory: a preset's name as it is, an arm
/// file's stem (`fixtures/arms/ur5.json` -> `ur5`).
pub fn arm_stem(arm: &str) -> String {
    if ArmDescription::PRESETS.contains(&arm) {
        return arm.to_owned();
    }
    Path::new(arm)
        .file_stem()
        .map_or_else(|| arm.to_owned(), |s| s.to_string_lossy().into_owned())
}

/// The config's patch: the fields of `file` (if any).
fn patch(file: Option<&Path>) -> Result<Option<serde_json::Value>> {
    let Some(path) = file else {
        return Ok(None);
    };
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let patch: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    Ok(Some(patch))
}

/// Runs the combination and writes its files under `out`: the arm a preset name or an arm file,
/// the tool a name or a tool file ([`pipeline::setup`], which also chooses what an arm file
/// leaves open).
pub fn run(arm_name: &str, tool_name: &str, file: Option<&Path>, out: &Path) -> Result<()> {
    let t = Instant::now();
    let setup = pipeline::setup(arm_name, tool_name, patch(file)?).with_context(|| match file {
        Some(f) => format!(
            "{}: not a tool-use config for this arm and tool",
            f.display()
        ),
        None => "setting the run up".to_owned(),
    })?;
    let (cfg, arm, choices) = (setup.cfg, setup.arm, setup.choices);
    if let Some(c) = &choices.placement {
        eprintln!(
            "  placement chosen: {} at ({:.3}, {:.3}, {:.3}) m, {:.0}% of scan grasps reached ({:.2} s)",
            c.name,
            c.placement.stick_centre_m.x,
            c.placement.stick_centre_m.y,
            c.placement.stick_centre_m.z,
            100.0 * c.score,
            t.elapsed().as_secs_f64()
        );
    }
    if let Some(r) = &choices.rest_posture {
        eprintln!(
            "  rest posture chosen: {:?} deg, the hand {} m from the tool",
            r.q.iter()
                .map(|x| x.to_degrees().round())
                .collect::<Vec<_>>(),
            r.retreat_m
        );
    }
    let mut timing = vec![("setup (choices)".to_owned(), t.elapsed().as_secs_f64())];
    let mut phase = |name: String, t: Instant| {
        let s = t.elapsed().as_secs_f64();
        eprintln!("  {name:<44} {s:>7.2} s");
        timing.push((name, s));
    };
    let t = Instant::now();
    eprintln!(
        "tool-use: {} + {} ({} samples, seeds {:?})",
        cfg.arm,
        cfg.tool.name(),
        cfg.data.n_samples,
        cfg.seeds
    );
    // The whole run of the config: D1 and (where `d2_margin_m` asks) D2, the trials from rest,
    // from D2 (`trials_from_d2`), at the corners, and Fig. 9 left in the arm (`sweep`).
    let data = pipeline::generate_run_data(&cfg, &arm)?;
    let stats = data.d1_stats.clone();
    phase(format!("grasp data ({} samples)", data.d1.len()), t);
    let mut runs = Vec::new();
    let mut extra = Vec::new();
    let mut attractor = Vec::new();
    for &seed in &cfg.seeds {
        let t = Instant::now();
        let model = pipeline::train_on(&cfg, &arm, &data, seed)?;
        model.save(&arm, &out.join(model_file(seed)))?;
        phase(format!("seed {seed}: train the tool and IK ELMs"), t);
        let t = Instant::now();
        let st = pipeline::run_seed(&cfg, &arm, &data, &model, seed)?;
        phase(
            format!("seed {seed}: grasp trials ({})", cfg.trials.n_trials),
            t,
        );
        let run = SeedRun {
            seed,
            summary: st.grasp_trials.summary,
            trials: st.grasp_trials.trials,
            corners: st.grasp_trials_corners,
        };
        if st.grasp_trials_from_d2.is_some() || st.fig9_left_arm.is_some() {
            extra.push(SeedExtra {
                seed,
                grasp_trials_from_d2: st.grasp_trials_from_d2,
                fig9_left_arm: st.fig9_left_arm,
            });
        }
        runs.push(run);
        if attractor.is_empty() {
            let t = Instant::now();
            attractor = pipeline::attractor_runs(&cfg, &arm, &model.tool_net)?;
            phase(
                format!("seed {seed}: the tool ELM alone from random starts"),
                t,
            );
        }
    }
    let t = Instant::now();
    let first = runs[0].seed;
    let whole_net = pipeline::train_whole_tool_net(&cfg, first)?;
    let whole = pipeline::attractor_runs(&cfg, &arm, &whole_net)?;
    phase(
        format!("seed {first}: the tool ELM on the whole tool's D1"),
        t,
    );
    draw_attractor(
        &cfg,
        &attractor,
        &format!(
            "The {} ELM of the coupled model (seed {first}, its D1 the grasps the arm reaches): runs \
             from random starts and its flow, the tool frame from above (x-y) and the side (x-z)",
            tool_stem(tool_name)
        ),
        &out.join("figures/attractor.svg"),
    )?;
    draw_attractor(
        &cfg,
        &whole,
        &format!(
            "A {} ELM on the whole tool's D1 (seed {first}, no arm): runs from random starts and \
             its flow, the tool frame from above (x-y) and the side (x-z)",
            tool_stem(tool_name)
        ),
        &out.join("figures/whole_tool_attractor.svg"),
    )?;
    let figure = "figures/arm_on_tool.svg";
    draw(&arm, &tool_stem(tool_name), &runs[0], &out.join(figure))?;
    let results = Results {
        arm: arm.name(),
        base_link: arm.chain().base_link(),
        tip_link: arm.chain().tip_link(),
        joints: arm.chain().joint_names(),
        tool: &tool_stem(tool_name),
        config: &cfg,
        choices: &choices,
        data: &stats,
        grasp_trials: &runs,
        extra: &extra,
        data_d2: data.d2.as_ref().map(|(_, s)| s),
        attractor: summary(&attractor),
        whole_tool_attractor: summary(&whole),
        timing_s: &timing,
    };
    let json = serde_json::to_string_pretty(&results)?;
    write_atomic(&out.join("results.json"), json.as_bytes())?;
    check_headline(&runs, &out.join("results.json"))?;
    let report = report(
        &cfg, &arm, tool_name, &stats, &runs, figure, &attractor, &whole, &choices,
    );
    write_atomic(&out.join("report.md"), report.as_bytes())?;
    println!("{report}");
    println!(
        "results: {}\nreport: {}",
        out.join("results.json").display(),
        out.join("report.md").display()
    );
    Ok(())
}

/// The arm on the tool: the rest posture and the first successful trials of the first seed,
/// each with its tool placed.
fn draw(arm: &ArmDescription, tool: &str, run: &SeedRun, path: &Path) -> Result<()> {
    let colors = [(31, 119, 180), (44, 160, 44), (214, 39, 40)];
    let mut poses = vec![ArmPose {
        arm: 0,
        q: arm.rest_posture().to_vec(),
        label: "rest".into(),
        color: (150, 150, 150),
    }];
    let mut tools = Vec::new();
    for (k, t) in run.trials.iter().filter(|t| t.success).take(3).enumerate() {
        poses.push(ArmPose {
            arm: 0,
            q: t.q.clone(),
            label: format!("trial, {:.2} cm", t.position_cm),
            color: colors[k],
        });
        tools.extend(
            t.stick
                .windows(2)
                .map(|w| [glam::DVec3::from_array(w[0]), glam::DVec3::from_array(w[1])]),
        );
    }
    let scene = Scene {
        title: format!(
            "{} holding the {} (network seed {}, FK)",
            arm.name(),
            tool,
            run.seed
        ),
        poses,
        sticks: tools,
        axis_length_m: 0.05,
    };
    draw_scenes(arm, &[scene], path)?;
    Ok(())
}

/// The attractor runs on the tool frame's x-y plane, one panel per tool pose.
fn draw_attractor(
    cfg: &PipelineConfig,
    runs: &[pipeline::AttractorRun],
    title: &str,
    path: &Path,
) -> Result<()> {
    use hysteresis_experiments::plots_tool::{AttractorPanel, attractor_svg};
    use tool_use::stick_tool::{Tool, ToolConfig};
    // Two views of every tool pose: the tool frame's x-y plane (with the flow field, taken
    // there) on top, its x-z plane (a wheel edge-on, which shows it tilting) below.
    let mut panels = Vec::with_capacity(2 * runs.len());
    for (view, [a, b]) in [("top", [0, 1]), ("side", [0, 2])] {
        for r in runs {
            let pose = ToolConfig::from_slice(&r.tool_pose)?;
            let t = r.tool_pose;
            panels.push(AttractorPanel {
                caption: format!(
                    "{view}: s ({:+.0}, {:+.0}, {:+.0}) cm, theta ({:+.0}, {:+.0}, {:+.0}) deg, \
                     {:.0}% on it",
                    100.0 * t[0],
                    100.0 * t[1],
                    100.0 * t[2],
                    t[3].to_degrees(),
                    t[4].to_degrees(),
                    t[5].to_degrees(),
                    100.0 * r.on_tool_rate,
                ),
                outline: cfg
                    .tool
                    .outline(&pose)
                    .iter()
                    .map(|v| [v[a], v[b]])
                    .collect(),
                trajectories: r
                    .trajectories
                    .iter()
                    .zip(&r.ended_on_tool)
                    .map(|(t, on)| (t.iter().map(|v| [v[a], v[b]]).collect(), *on))
                    .collect(),
                axes: [["x", "y", "z"][a].into(), ["x", "y", "z"][b].into()],
                flow: if b == 1 { r.flow.clone() } else { Vec::new() },
            });
        }
    }
    attractor_svg(&panels, runs.len(), title, path)?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn report(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    tool_arg: &str,
    stats: &GraspDataStats,
    runs: &[SeedRun],
    figure: &str,
    attractor: &[pipeline::AttractorRun],
    whole: &[pipeline::AttractorRun],
    choices: &pipeline::Choices,
) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Tool use: {} + {}\n\n`cargo xtask tool-use --arm {} --tool {}`. The arm `{}` \
         ({} joints, `{}` to `{}`); the tool placed at ({:.3}, {:.3}, {:.3}) m (root frame), \
         tool poses within +-{:.3} m and +-{:.0} deg. Data: {} samples, {:.0}% of draws kept. \
         Every number below is judged through the arm's FK of the joint angles the coupled \
         model outputs; success: within {:.1} cm and {:.0} deg of the tool (the thumb's \
         direction is counted apart), among the trials whose final grasp the cartesian solver (the oracle) reaches.\n",
        cfg.arm,
        tool_stem(tool_arg),
        cfg.arm,
        tool_arg,
        arm.name(),
        arm.dof(),
        arm.chain().base_link(),
        arm.chain().tip_link(),
        cfg.placement.stick_centre_m.x,
        cfg.placement.stick_centre_m.y,
        cfg.placement.stick_centre_m.z,
        cfg.data.tool_range.max_translation_m,
        cfg.data.tool_range.max_angle_rad.to_degrees(),
        stats.kept_by_family.iter().sum::<usize>(),
        100.0 * stats.acceptance_rate,
        100.0 * cfg.trials.success_position_m,
        cfg.trials.success_axis_rad.to_degrees(),
    );
    if let Some(c) = &choices.placement {
        let p = &c.placement;
        let _ = writeln!(
            s,
            "**Placement chosen by the pipeline** (the arm file names none): `{}`, the tool's \
             centre at ({:.3}, {:.3}, {:.3}) m, its x axis along ({:.2}, {:.2}, {:.2}) and its z \
             along ({:.2}, {:.2}, {:.2}). The rule: {}. All {} candidates are in `results.json` \
             (`choices.placement.candidates`).\n",
            c.name,
            p.stick_centre_m.x,
            p.stick_centre_m.y,
            p.stick_centre_m.z,
            p.tool_x_in_root.x,
            p.tool_x_in_root.y,
            p.tool_x_in_root.z,
            p.tool_z_in_root.x,
            p.tool_z_in_root.y,
            p.tool_z_in_root.z,
            c.rule,
            c.candidates.len(),
        );
    }
    if let Some(r) = &choices.rest_posture {
        let _ = writeln!(
            s,
            "**Rest posture chosen by the pipeline** (the arm file names none): ({}) deg. The \
             rule: {}.\n",
            r.q.iter()
                .map(|x| format!("{:.1}", x.to_degrees()))
                .collect::<Vec<_>>()
                .join(", "),
            r.rule,
        );
    }
    if let Some(c) = &choices.turn_centres_rad {
        let _ = writeln!(
            s,
            "**Wide joints** (more than one turn in the URDF) narrowed to one turn about ({}) deg, \
             each window's ends in the widest gap of the angles {} solved grasps take (a grasp \
             then has one posture, and the thumb's two directions lie inside the window).\n",
            c.iter()
                .map(|x| format!("{:.0}", x.to_degrees()))
                .collect::<Vec<_>>()
                .join(", "),
            pipeline::TURN_CENTRE_DRAWS,
        );
    }
    let _ = writeln!(
        s,
        "| seed | trials | oracle reaches | success (of those) | success (all) | median / mean (cm) | mean axis (deg) | thumb allowed | converged |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for r in runs {
        let m = &r.summary;
        let _ = writeln!(
            s,
            "| {} | {} | {:.0}% | {:.1}% | {:.1}% | {:.2} / {:.2} | {:.2} | {:.0}% | {:.0}% |",
            r.seed,
            m.n_trials,
            100.0 * m.oracle_reach_rate,
            100.0 * m.success_rate,
            100.0 * m.success_rate_all,
            m.median_position_cm,
            m.mean_position_cm,
            m.mean_axis_deg,
            100.0 * m.thumb_allowed_rate,
            100.0 * m.converged_rate,
        );
    }
    if runs.iter().any(|r| r.corners.is_some()) {
        let _ = writeln!(
            s,
            "\nAt the 64 corners of the tool-pose range (s and theta each at +- their bound), \
             from rest, judged the same way:\n\n| seed | oracle reaches | success (of those) | \
             success (all) | median / mean (cm) | mean axis (deg) |\n|---|---:|---:|---:|---:|---:|"
        );
        for r in runs {
            if let Some(c) = &r.corners {
                let m = &c.summary;
                let _ = writeln!(
                    s,
                    "| {} | {:.0}% | {:.1}% | {:.1}% | {:.2} / {:.2} | {:.2} |",
                    r.seed,
                    100.0 * m.oracle_reach_rate,
                    100.0 * m.success_rate,
                    100.0 * m.success_rate_all,
                    m.median_position_cm,
                    m.mean_position_cm,
                    m.mean_axis_deg,
                );
            }
        }
    }
    let rates = |runs: &[pipeline::AttractorRun], f: fn(&pipeline::AttractorRun) -> f64| {
        runs.iter()
            .map(|a| format!("{:.0}%", 100.0 * f(a)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "\nThe tool ELM alone (first seed), from {} random hand configurations per tool pose \
         ({} steps): {} end within {:.0} cm of the tool at the poses of the figure, and its \
         one-step flow points toward the tool at {} of the grid points off it.\n\n\
         ![the tool ELM's runs onto the tool](figures/attractor.svg)\n\n\
         Its D1 holds only the grasps the arm reaches. A tool ELM trained the same way on the \
         whole tool's D1 (no arm, as the paper's D1): {} of the runs end on the tool, the flow \
         points toward it at {} of the grid points.\n\n\
         ![a tool ELM on the whole tool](figures/whole_tool_attractor.svg)",
        cfg.attractor.starts,
        cfg.attractor.steps,
        rates(attractor, |a| a.on_tool_rate),
        100.0 * cfg.attractor.within_m,
        rates(attractor, |a| a.flow_toward_rate),
        rates(whole, |a| a.on_tool_rate),
        rates(whole, |a| a.flow_toward_rate),
    );
    let _ = writeln!(
        s,
        "\n![the arm on the tool]({figure})\n\nModels: {}.",
        runs.iter()
            .map(|r| format!("`{}`", model_file(r.seed)))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// Fails naming every headline number of `runs` that is not finite (written to `results` as
/// null): a diverging config, or trials none of whose final grasps the oracle reaches (the
/// success rate among those is then 0/0), must not end as a run that exits 0.
fn check_headline(runs: &[SeedRun], results: &Path) -> Result<()> {
    let bad: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            let m = &r.summary;
            [
                ("success_rate", m.success_rate),
                ("success_rate_all", m.success_rate_all),
                ("oracle_reach_rate", m.oracle_reach_rate),
                ("median_position_cm", m.median_position_cm),
                ("median_axis_deg", m.median_axis_deg),
            ]
            .into_iter()
            .filter(|(_, v)| !v.is_finite())
            .map(move |(name, v)| format!("seed {}: {name} = {v}", r.seed))
        })
        .collect();
    if !bad.is_empty() {
        anyhow::bail!(
            "headline numbers not finite ({}; see {}): a diverging config, or no trial the \
             oracle reaches?",
            bad.join(", "),
            results.display()
        );
    }
    Ok(())
}
