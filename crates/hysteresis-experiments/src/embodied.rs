//! Tool use on the arm, the paper side: the reproduction's `tool_use` runs the tool-use pipeline
//! ([`tool_use::pipeline`]) on its embodied iCub stick preset
//! ([`PipelineConfig::embodied_icub`]: the stick, the data with D2 widened, both nets, the grasp
//! trials from rest and from D2, Fig. 9 left in the arm); this module holds what the paper's
//! report makes of it: the per-seed record of `results.json` ([`EmbodiedSeed`]) and the
//! pictures ([`scenes`], drawn from FK by [`crate::plots_arm::draw_scenes`]).

use glam::DVec3;
use serde::{Deserialize, Serialize};
use stick_tool::Stick;
use tool_use::ArmDescription;
pub use tool_use::arm_sweep::ArmSweepResult;
pub use tool_use::pipeline::GraspTrials;
use tool_use::pipeline::{PipelineConfig, RunData, SeedTrials, ToolSpec};
use tool_use::trials::GraspTrial;

use crate::ExperimentError;

/// The grasp data of one run and the arm they were drawn for.
#[derive(Clone, Debug)]
pub struct EmbodiedData {
    /// The arm.
    pub arm: ArmDescription,
    /// D1 and D2 ([`tool_use::pipeline::generate_run_data`]).
    pub data: RunData,
}

/// One network seed's tool use on the arm, as `results.json` holds it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EmbodiedSeed {
    /// Grasp trials from the rest posture.
    pub grasp_trials: GraspTrials,
    /// Grasp trials from postures of D2 (drawn uniformly).
    pub grasp_trials_from_d2: GraspTrials,
    /// Fig. 9 left on the arm.
    pub fig9_left_arm: ArmSweepResult,
    /// Grasp trials from the rest posture at the 64 corners of the tool-pose range (absent
    /// where `tool_use.trials.corners` is off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp_trials_corners: Option<GraspTrials>,
}

impl EmbodiedSeed {
    /// The record of one seed's [`tool_use::pipeline::run_seed`].
    ///
    /// # Errors
    /// [`ExperimentError::Config`] for `tool_use.trials_from_d2` or `tool_use.sweep` off (the
    /// report needs both; [`crate::config::ExperimentConfig::validate`] refuses them first).
    pub fn of(run: SeedTrials) -> Result<Self, ExperimentError> {
        Ok(Self {
            grasp_trials: run.grasp_trials,
            grasp_trials_from_d2: run.grasp_trials_from_d2.ok_or_else(|| {
                ExperimentError::config("tool_use.trials_from_d2", "the report needs them: true")
            })?,
            fig9_left_arm: run.fig9_left_arm.ok_or_else(|| {
                ExperimentError::config("tool_use.sweep", "the report needs Fig. 9 left on the arm")
            })?,
            grasp_trials_corners: run.grasp_trials_corners,
        })
    }
}

/// The stick of a tool-use config.
///
/// # Errors
/// [`ExperimentError::Config`] for `tool_use.tool` not a stick.
pub fn stick_of(cfg: &PipelineConfig) -> Result<&Stick, ExperimentError> {
    match &cfg.tool {
        ToolSpec::Stick(s) => Ok(s),
        other => Err(ExperimentError::config(
            "tool_use.tool",
            format!(
                "the reproduction's tool use is on a stick (Fig. 9 left on the arm), got a {}",
                other.name()
            ),
        )),
    }
}

/// The pictures of the arm on the embodied stick (drawn from FK by
/// [`crate::plots_arm::draw_scenes`]): one grasp with both solution families (where the data
/// hold one: the same grasp solved from the other family's typical posture), two trials that
/// end with opposite thumb directions, and the arm along Fig. 9 left on the arm.
///
/// # Errors
/// A kinematics error of the solver.
pub fn scenes(
    cfg: &PipelineConfig,
    data: &EmbodiedData,
    seed: &EmbodiedSeed,
) -> Result<Vec<crate::plots_arm::Scene>, ExperimentError> {
    use crate::plots_arm::{ArmPose, Scene};
    let arm = &data.arm;
    let stick = stick_of(cfg)?;
    let (d2, d2_stats) = (data.data.ik_samples(), data.data.ik_stats());
    let names = arm.families().names();
    let stick_of = |outline: &[[f64; 3]]| -> Vec<[DVec3; 2]> {
        match outline {
            [a, b] => vec![[DVec3::from(*a), DVec3::from(*b)]],
            _ => Vec::new(),
        }
    };
    let nominal = {
        let (a, b) = stick.ends(&stick_tool::ToolConfig::NOMINAL);
        vec![[
            cfg.placement.point_to_root(a),
            cfg.placement.point_to_root(b),
        ]]
    };
    let colors = [(214, 39, 40), (31, 119, 180)];
    let mut out = Vec::new();
    // (a) One grasp, both families: a sample of the rarer family, solved again from the other
    // family's typical posture.
    if arm.families().n_families() == 2 {
        let rare = usize::from(d2_stats.kept_by_family[1] < d2_stats.kept_by_family[0]);
        let solver = icub_kinematics::SolverConfig {
            max_restarts: 0,
            ..arm.solver_config(&cfg.data.solver)
        };
        for s in d2.iter().filter(|s| s.family == rare).take(50) {
            let target = icub_kinematics::IkTarget {
                position: s.position,
                orientation: icub_kinematics::Orientation::Axis {
                    tip_axis: arm.hand().grasp_axis,
                    target: s.axis,
                },
            };
            let other = 1 - rare;
            let sol =
                icub_kinematics::solve(arm.chain(), &target, arm.family_posture(other), &solver)?;
            if sol.converged && arm.family_of(&sol.q)? == Some(other) {
                let ends = stick.ends(&s.tool_pose);
                out.push(Scene {
                    title: format!(
                        "one grasp, two solutions: `{}` and `{}` (the same hand pose)",
                        names[rare], names[other]
                    ),
                    poses: vec![
                        ArmPose {
                            arm: 0,
                            q: s.q.clone(),
                            label: names[rare].to_owned(),
                            color: colors[0],
                        },
                        ArmPose {
                            arm: 0,
                            q: sol.q,
                            label: names[other].to_owned(),
                            color: colors[1],
                        },
                    ],
                    sticks: vec![[
                        cfg.placement.point_to_root(ends.0),
                        cfg.placement.point_to_root(ends.1),
                    ]],
                    axis_length_m: 0.05,
                });
                break;
            }
        }
    }
    // (b) Two trials from the rest posture that end with opposite thumb directions.
    let trials = &seed.grasp_trials.trials;
    let thumb = |t: &GraspTrial| {
        let d = DVec3::from(t.hand.axis);
        let (a, b) = (DVec3::from(t.stick[0]), DVec3::from(t.stick[1]));
        d.dot(b - a) > 0.0
    };
    let pick = |right: bool| {
        trials
            .iter()
            .filter(|t| t.success && t.stick.len() == 2 && thumb(t) == right)
            .min_by(|a, b| a.position_cm.total_cmp(&b.position_cm))
    };
    if let (Some(r), Some(l)) = (pick(true), pick(false)) {
        out.push(Scene {
            title: "two grasps from the rest posture: thumb toward the right end / the left end"
                .into(),
            poses: vec![
                ArmPose {
                    arm: 0,
                    q: r.q.clone(),
                    label: format!("thumb to the right end ({:.2} cm)", r.position_cm),
                    color: colors[0],
                },
                ArmPose {
                    arm: 0,
                    q: l.q.clone(),
                    label: format!("thumb to the left end ({:.2} cm)", l.position_cm),
                    color: colors[1],
                },
            ],
            sticks: stick_of(&r.stick)
                .into_iter()
                .chain(stick_of(&l.stick))
                .collect(),
            axis_length_m: 0.05,
        });
    }
    // (c) The arm along Fig. 9 left on the arm, going right.
    let strip = &seed.fig9_left_arm.strip_q;
    let n = strip.len() / 2;
    out.push(Scene {
        title: "Fig. 9 left on the arm: postures along the sweep going right".into(),
        poses: strip[..n]
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let f = i as f64 / (n.max(2) - 1) as f64;
                ArmPose {
                    arm: 0,
                    q: q.clone(),
                    label: format!("{:.0}% of the way", 100.0 * f),
                    color: (
                        (31.0 + f * (214.0 - 31.0)) as u8,
                        (119.0 - f * 80.0) as u8,
                        (180.0 - f * 140.0) as u8,
                    ),
                }
            })
            .collect(),
        sticks: nominal,
        axis_length_m: 0.04,
    });
    Ok(out)
}
