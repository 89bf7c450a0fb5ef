//! Both arms on one stick (paper Sect. 3.1, Fig. 3), the paper side: the reproduction's
//! `bimanual` runs the tool-use pipeline's bimanual preset
//! ([`tool_use::pipeline::BimanualPipelineConfig::icub_v2`]: the iCub's two arms v2 with the
//! torso blocked, q in R^14 as the paper's, judged through the ground-truth FK of each arm);
//! this module holds its data as the report uses them and the Fig. 3 pictures ([`scenes`]).

use glam::DVec3;
use stick_tool::Hand;
use tool_use::bimanual::{BimanualArms, BimanualDataStats, BimanualSample, BimanualTrial};
use tool_use::pipeline::BimanualPipelineConfig;
pub use tool_use::pipeline::BimanualTrials;

use crate::ExperimentError;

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

/// Another posture of `arm` for the grasp of `sample`: first one of the other solution family
/// (the solver from that family's typical posture, 20 restarts); where the arm has none there,
/// the most different posture of the same family that the solver finds from 30 random starts
/// (largest joint-space distance). `None` when neither exists. Returns the posture and whether
/// it is of the other family.
fn second_solution(
    cfg: &BimanualPipelineConfig,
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
    cfg: &BimanualPipelineConfig,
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
