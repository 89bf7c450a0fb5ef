//! Both arms on one stick (paper Sect. 3.1, Fig. 3): the bimanual coupled model on the iCub's
//! two arms v2 with the torso blocked (q in R^14, as the paper's), judged through the
//! ground-truth FK of each arm.
//!
//! The stick lies across the body, along root +y, centred on the sagittal plane, so the right
//! arm's reach is the mirror image of the left's (`docs/frames.md`, "The right arm"). Its line
//! was chosen from the left arm's measured graspability (`docs/REPRODUCTION.md`, "Both arms"):
//! the line with the longest run of points where the left hand holds the stick with its thumb
//! pointing away from the middle, which the mirror gives the right hand too. Each hand's zone is
//! that run; the morphology is [`stick_tool::BimanualStick`]'s (each thumb away from the other
//! hand).
//!
//! The data ([`tool_use::bimanual::generate`], once per run): each sample a tool pose and a grasp
//! per hand, both reached by their arm's solver. Per network seed: the bimanual tool ELM (the
//! paper's local sequences, approach sequences from both hands' rest grasps), one IK ELM per arm
//! (local sequences, wide ones with a small row weight, approach sequences from the rest
//! posture), and the bimanual grasp trials from both rest postures.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::{GaussianFamily, SequenceFamily, SpConfig};
use stick_tool::{BimanualStick, Hand, ToolConfigRange};
use tool_use::bimanual::{
    AXIS_BLOCKS, BimanualArms, BimanualDataStats, BimanualModel, BimanualSample, BimanualSummary,
    BimanualTrial,
};
use tool_use::data::GraspDataConfig;
use tool_use::trials::{GraspTrialConfig, StartPostures};
use tool_use::{CoupledConfig, Placement};

use crate::ExperimentError;
use tool_use::ApproachConfig;

/// Everything the bimanual experiment uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "BimanualConfig::preset", deny_unknown_fields)]
pub struct BimanualConfig {
    /// The stick's nominal pose in the root frame.
    pub placement: Placement,
    /// The stick, the hands' zones and their minimum separation.
    pub tool: BimanualStick,
    /// The tool-pose range of the data and the trials.
    pub tool_range: ToolConfigRange,
    /// The grasp data (D1 of the tool ELM, and per hand D2 of its IK ELM).
    pub data: GraspDataConfig,
    /// The bimanual tool ELM (S, K, Sigma, dt, R, alpha, ...).
    pub tool_net: SpConfig,
    /// Each arm's IK ELM.
    pub ik_net: SpConfig,
    /// Wide sequences of the IK ELMs with their own row weight (None: none).
    pub ik_wide_family: Option<GaussianFamily>,
    /// Approach sequences of all nets.
    pub approach: ApproachConfig,
    /// How the coupled model is iterated.
    pub coupled: CoupledConfig,
    /// The bimanual grasp trials (from both rest postures).
    pub trials: GraspTrialConfig,
}

/// The preset's stick line: through (-0.35, 0, 0.175) m along root +y, tool z up.
pub fn preset_placement() -> Placement {
    Placement::through(DVec3::new(-0.35, 0.0, 0.175), DVec3::Y, DVec3::Z)
        .expect("the preset's axes are valid")
}

/// The preset's stick: 0.5 m, the left hand on [-0.225, -0.075] m, the right on
/// [0.075, 0.225] m (the measured runs), at least 0.10 m apart.
pub fn preset_tool() -> BimanualStick {
    BimanualStick {
        length_m: 0.5,
        left_zone_m: [-0.225, -0.075],
        right_zone_m: [0.075, 0.225],
        min_separation_m: 0.10,
    }
}

/// The bimanual tool ELM: the one-hand tool ELM preset ([`tool_use::coupled::tool_net_preset`]:
/// the paper's S = 7, K = 5, Sigma = 0.001 I, dt = 1, W_in ~ U(-0.2, 0.2)) with both grasp
/// axes renormalised in every training point, R = 300: on this range it reaches the grasps as
/// R = 500 and 700 do (5 seeds, with R = 300 IK ELMs: success 98.9-100% of the
/// oracle-reachable trials, medians 0.05-0.07 cm) for less training (`docs/REPRODUCTION.md`,
/// "Both arms").
pub fn bimanual_tool_net() -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    for block in AXIS_BLOCKS {
        sp = sp.with_unit_block(block);
    }
    sp.elm = sp.elm.with_input_weight_scale(0.2).with_n_hidden(300);
    sp
}

/// Each arm's IK ELM: the embodied IK ELM ([`tool_use::pipeline::embodied_ik_net`]: the paper's 7
/// local sequences, dt = 1, alpha = 1e-6) with R = 300. The 7-joint arm on a 15 cm zone needs
/// less than the 10-joint arm on the embodied stick: R = 300 reaches the grasps as R = 500 and
/// 800 do (5 seeds: success 98.9-100% of the oracle-reachable trials, medians 0.05-0.07 cm
/// against 0.04-0.06 cm at R = 500) for half the training (`docs/REPRODUCTION.md`, "Both
/// arms").
pub fn bimanual_ik_net() -> SpConfig {
    let mut sp = tool_use::pipeline::embodied_ik_net();
    sp.elm = sp.elm.with_n_hidden(300);
    sp
}

impl BimanualConfig {
    /// The measured choice (module docs).
    pub fn preset() -> Self {
        // The largest of the candidate ranges at which at least 95% of tool poses leave both
        // hands a reachable grasp in their zones (`examples/bimanual_range.rs`): +-2.5 cm and
        // +-10 deg leaves 85%, +-2 cm and +-5 deg 98%.
        let tool_range = ToolConfigRange {
            max_translation_m: 0.02,
            max_angle_rad: 5f64.to_radians(),
        };
        Self {
            placement: preset_placement(),
            tool: preset_tool(),
            tool_range,
            data: GraspDataConfig::standard(tool_range, 31),
            tool_net: bimanual_tool_net(),
            ik_net: bimanual_ik_net(),
            ik_wide_family: Some(tool_use::pipeline::ik_wide_family()),
            approach: ApproachConfig::standard(),
            coupled: CoupledConfig::standard(),
            trials: GraspTrialConfig::standard(tool_range, 41),
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let f = |s: &str| format!("{prefix}.{s}");
        self.placement.validate(&f("placement"))?;
        self.tool
            .validate()
            .map_err(|e| ExperimentError::config(f("tool"), e.to_string()))?;
        // Both iCub arms have 7 joints with the torso blocked.
        let dof = 7;
        self.data.validate(&f("data"), dof)?;
        self.trials.validate(&f("trials"), dof)?;
        self.coupled.validate(&f("coupled"))?;
        for (name, sp) in [("tool_net", &self.tool_net), ("ik_net", &self.ik_net)] {
            sp.validate()
                .map_err(|e| ExperimentError::config(f(name), e.to_string()))?;
        }
        if let Some(w) = &self.ik_wide_family {
            w.validate(6, dof)
                .map_err(|e| ExperimentError::config(f("ik_wide_family"), e.to_string()))?;
        }
        Ok(self.approach.validate(&f("approach"))?)
    }
}

/// The bimanual data of one run.
#[derive(Clone, Debug)]
pub struct BimanualData {
    /// The arms.
    pub arms: BimanualArms,
    /// The samples: D1 (p, e in R^12) and per hand D2 (e, q).
    pub samples: Vec<BimanualSample>,
    /// How the draws went.
    pub stats: BimanualDataStats,
}

/// Generates the data.
///
/// # Errors
/// A bad config, or a stick out of the arms' reach.
pub fn generate_data(cfg: &BimanualConfig) -> Result<BimanualData, ExperimentError> {
    cfg.validate("bimanual")?;
    let arms = BimanualArms::icub_v2()?;
    let (samples, stats) =
        tool_use::bimanual::generate(&arms, &cfg.tool, &cfg.placement, &cfg.data)?;
    Ok(BimanualData {
        arms,
        samples,
        stats,
    })
}

/// Trains the bimanual coupled model of network seed `seed`.
///
/// # Errors
/// The training errors.
pub fn train(
    cfg: &BimanualConfig,
    data: &BimanualData,
    seed: u64,
) -> Result<BimanualModel, ExperimentError> {
    let arms = &data.arms;
    let a = &cfg.approach;
    let mut rest = Vec::with_capacity(2);
    for hand in Hand::BOTH {
        let arm = arms.arm(hand);
        let (g, _) = arm.grasp_of(arm.rest_posture())?;
        rest.push(cfg.placement.grasp_to_tool(&g));
    }
    let tool_approach = a.grasp_family(&rest);
    let tool_net =
        tool_use::bimanual::train_tool_net(&cfg.tool_net, &[&tool_approach], &data.samples, seed)?;
    let mut ik_nets = Vec::with_capacity(2);
    for hand in Hand::BOTH {
        let ik_approach = a.posture_family(arms.arm(hand).rest_posture());
        let mut families: Vec<&dyn SequenceFamily> = vec![&ik_approach];
        if let Some(w) = &cfg.ik_wide_family {
            families.push(w);
        }
        ik_nets.push(tool_use::bimanual::train_ik_net(
            &cfg.ik_net,
            &families,
            &data.samples,
            hand,
            seed,
        )?);
    }
    let right = ik_nets.pop().expect("two nets");
    let left = ik_nets.pop().expect("two nets");
    let outline =
        stick_tool::Tool::outline(&cfg.tool.hand(Hand::Left), &stick_tool::ToolConfig::NOMINAL);
    Ok(
        BimanualModel::new(tool_net, [left, right], cfg.placement, cfg.coupled, arms)?
            .with_tool_outline(outline)
            .with_domain(tool_use::ModelDomain {
                tool: cfg.tool,
                tool_range: cfg.data.tool_range,
                judge: cfg.trials.rule(),
            })?,
    )
}

/// One network seed's bimanual trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualTrials {
    /// Where the robot started.
    pub start: String,
    /// The summary (both hands, each hand, the oracle).
    #[serde(flatten)]
    pub summary: BimanualSummary,
    /// Every trial.
    pub trials: Vec<BimanualTrial>,
}

/// Runs the bimanual trials of one trained model from both rest postures.
///
/// # Errors
/// The errors of the trials.
pub fn run_seed(
    cfg: &BimanualConfig,
    data: &BimanualData,
    model: &BimanualModel,
    seed: u64,
) -> Result<BimanualTrials, ExperimentError> {
    let trials_cfg = GraspTrialConfig {
        seed: cfg.trials.seed.wrapping_add(seed),
        ..cfg.trials.clone()
    };
    let trials = tool_use::bimanual::run_trials(
        model,
        &data.arms,
        &cfg.tool,
        &trials_cfg,
        &StartPostures::Rest,
    )?;
    Ok(BimanualTrials {
        start: "rest postures".to_owned(),
        summary: BimanualSummary::of(&trials),
        trials,
    })
}

/// Another posture of `arm` for the grasp of `sample`: first one of the other solution family
/// (the solver from that family's typical posture, 20 restarts); where the arm has none there,
/// the most different posture of the same family that the solver finds from 30 random starts
/// (largest joint-space distance). `None` when neither exists. Returns the posture and whether
/// it is of the other family.
fn second_solution(
    cfg: &BimanualConfig,
    arm: &tool_use::ArmDescription,
    sample: &tool_use::data::GraspSample,
    seed: u64,
) -> Result<Option<(Vec<f64>, bool)>, ExperimentError> {
    use icub_kinematics::{IkTarget, Orientation, Priority, SolverConfig};
    let solver = SolverConfig {
        priority: Priority::Weighted,
        max_restarts: 20,
        ..arm.solver_config(&cfg.data.solver)
    };
    let target = IkTarget {
        position: sample.position,
        orientation: Orientation::Axis {
            tip_axis: arm.hand().grasp_axis,
            target: sample.axis,
        },
    };
    let reached = |s: &icub_kinematics::IkSolution| {
        s.position_error_m <= cfg.data.position_tolerance_m
            && s.orientation_error_rad <= cfg.data.axis_tolerance_rad
    };
    if arm.families().n_families() == 2 {
        let other = 1 - sample.family;
        let sol = icub_kinematics::solve(arm.chain(), &target, arm.family_posture(other), &solver)?;
        if reached(&sol) && arm.family_of(&sol.q)? == Some(other) {
            return Ok(Some((sol.q, true)));
        }
    }
    let mut rng = tool_use::coupled::rng_for(seed, 7);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for _ in 0..30 {
        let start = arm.random_posture(&mut rng, 1000)?;
        let sol = icub_kinematics::solve(arm.chain(), &target, &start, &solver)?;
        if !reached(&sol) || arm.family_of(&sol.q)? != Some(sample.family) {
            continue;
        }
        let d = sol
            .q
            .iter()
            .zip(&sample.q)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        if best.as_ref().is_none_or(|(bd, _)| d > *bd) {
            best = Some((d, sol.q));
        }
    }
    Ok(best.map(|(_, q)| (q, false)))
}

/// The pictures of both arms on the stick (the paper's Fig. 3, drawn from FK by
/// [`crate::plots_arm::draw_scenes_of`], arm 0 the left, arm 1 the right): (a) one bimanual
/// grasp of the data with two joint solutions per arm (the other solution family where the arm
/// has one for that grasp, else the most different posture of the same family), (b) two
/// trials from the rest postures that end on different grasps (the pair farthest apart along
/// the stick).
///
/// # Errors
/// A kinematics error of the solver.
pub fn scenes(
    cfg: &BimanualConfig,
    data: &BimanualData,
    trials: &BimanualTrials,
) -> Result<Vec<crate::plots_arm::Scene>, ExperimentError> {
    use crate::plots_arm::{ArmPose, Scene};
    let colors = [(214, 39, 40), (31, 119, 180)];
    let stick_at = |p: &stick_tool::ToolConfig| {
        let (a, b) = cfg.tool.stick().ends(p);
        [
            cfg.placement.point_to_root(a),
            cfg.placement.point_to_root(b),
        ]
    };
    let mut out = Vec::new();
    // (a) One grasp, two solutions per arm: the first sample where both arms have one.
    for (i, s) in data.samples.iter().enumerate().take(50) {
        let seconds = [
            second_solution(cfg, &data.arms.left, &s.hands[0], i as u64)?,
            second_solution(cfg, &data.arms.right, &s.hands[1], i as u64)?,
        ];
        let [Some((ql, fl)), Some((qr, fr))] = seconds else {
            continue;
        };
        let names = |arm: &tool_use::ArmDescription, family: usize| {
            arm.families().names()[family].to_owned()
        };
        let mut poses = Vec::new();
        for (arm_index, (hand_sample, arm)) in s
            .hands
            .iter()
            .zip([&data.arms.left, &data.arms.right])
            .enumerate()
        {
            poses.push(ArmPose {
                arm: arm_index,
                q: hand_sample.q.clone(),
                label: format!(
                    "{} arm, solution 1 ({})",
                    Hand::BOTH[arm_index].name(),
                    names(arm, hand_sample.family)
                ),
                color: colors[0],
            });
        }
        for (arm_index, (q, _)) in [(ql, fl), (qr, fr)].into_iter().enumerate() {
            let arm = data.arms.arm(Hand::BOTH[arm_index]);
            let family = arm
                .family_of(&q)?
                .map_or("none".to_owned(), |f| names(arm, f));
            poses.push(ArmPose {
                arm: arm_index,
                q,
                label: format!(
                    "{} arm, solution 2 ({family})",
                    Hand::BOTH[arm_index].name()
                ),
                color: colors[1],
            });
        }
        let title = if fl && fr {
            "(a) one bimanual grasp, both solution families of each arm".to_owned()
        } else {
            "(a) one bimanual grasp, two joint solutions of each arm (the other family does not \
             reach it: the most different posture of the same family)"
                .to_owned()
        };
        out.push(Scene {
            title,
            poses,
            sticks: vec![stick_at(&s.tool_pose)],
            axis_length_m: 0.05,
        });
        break;
    }
    // (b) Two different grasps: the successful trials farthest apart in where the hands hold.
    let ok: Vec<&BimanualTrial> = trials.trials.iter().filter(|t| t.success).collect();
    let where_held = |t: &BimanualTrial| {
        [&t.left, &t.right].map(|h| {
            cfg.placement
                .grasp_to_tool(&stick_tool::Grasp::new(
                    DVec3::from(h.hand.position),
                    DVec3::from(h.hand.axis),
                ))
                .position
        })
    };
    let mut pair: Option<(f64, &BimanualTrial, &BimanualTrial)> = None;
    for (i, a) in ok.iter().enumerate() {
        for b in &ok[i + 1..] {
            let (wa, wb) = (where_held(a), where_held(b));
            let d = wa[0].distance(wb[0]) + wa[1].distance(wb[1]);
            if pair.as_ref().is_none_or(|(bd, ..)| d > *bd) {
                pair = Some((d, a, b));
            }
        }
    }
    if let Some((_, a, b)) = pair {
        let mut poses = Vec::new();
        let mut sticks = Vec::new();
        for (k, t) in [a, b].into_iter().enumerate() {
            for (arm_index, h) in [&t.left, &t.right].into_iter().enumerate() {
                poses.push(ArmPose {
                    arm: arm_index,
                    q: h.q.clone(),
                    label: format!(
                        "grasp {}, {} hand ({:.2} cm)",
                        k + 1,
                        Hand::BOTH[arm_index].name(),
                        h.position_cm
                    ),
                    color: colors[k],
                });
            }
            if let [s0, s1] = t.left.stick.as_slice() {
                sticks.push([DVec3::from(*s0), DVec3::from(*s1)]);
            }
        }
        out.push(Scene {
            title: "(b) two different grasps, both reached from the rest postures".into(),
            poses,
            sticks,
            axis_length_m: 0.05,
        });
    }
    Ok(out)
}
