//! Both hands on one tool (paper Sect. 3.1): the end-effector state e = (p^L, d^L, p^R, d^R) in
//! R^12 and the joints q = (q^L, q^R) in R^14 on the iCub.
//!
//! - a bimanual tool ELM (p in R^6 to e in R^12), trained by state prediction on D1 samples
//!   whose two grasps the two arms reach together, both grasp-axis blocks kept on the unit
//!   sphere;
//! - one IK ELM per arm, each parametrised by its hand's part of e mapped to the root frame
//!   ([`BimanualModel`]). One IK ELM per arm rather than one 14-joint net: with the torso
//!   blocked the arms share no joint, so each arm's q depends only on its own hand's
//!   (p, d), and a joint net would have to learn that independence from data (and pay for 14
//!   outputs per step);
//! - [`generate`]: the data, each sample a tool pose p and one grasp per hand drawn from the
//!   tool ([`BimanualStick::hand`]), kept only when both arms' cartesian solvers reach their
//!   hand's grasp in the drawn families;
//! - [`run_trials`]: both hands judged through FK as [`crate::trials`] judges one, plus the
//!   hands' separation, beside the oracle for each hand's final grasp.

use std::path::Path;

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::{DynamicElm, SequenceFamily, SpConfig, train_families};
use stick_tool::{BimanualStick, Grasp, Hand, Tool, ToolConfig};

use crate::coupled::{IK_NET_STREAM, TOOL_NET_STREAM, matrix, rng_for, tool_to_root_map};
use crate::data::{GraspDataConfig, GraspSample, family_solvers, solve_draw};
use crate::domain::ModelDomain;
use crate::error::finite_vec;
use crate::trials::{
    GraspTrial, GraspTrialConfig, GraspTrialSummary, HandOnTool, StartPostures, SuccessRule,
    TrialPoses, judge_outcome, oracle_solver,
};
use crate::{ArmDescription, CoupledConfig, GraspOutcome, Placement, ToolUseError};

/// The two arms, left first.
#[derive(Clone, Debug)]
pub struct BimanualArms {
    /// The left arm.
    pub left: ArmDescription,
    /// The right arm.
    pub right: ArmDescription,
}

impl BimanualArms {
    /// The iCub's arms v2 with the torso blocked ([`ArmDescription::icub_v2`]): 7 + 7 joints,
    /// the paper's q in R^14.
    ///
    /// # Errors
    /// None in practice (the presets are tested).
    pub fn icub_v2() -> Result<Self, ToolUseError> {
        use icub_kinematics::icub::{Side, Torso};
        Ok(Self {
            left: ArmDescription::icub_v2(Side::Left, Torso::Blocked)?,
            right: ArmDescription::icub_v2(Side::Right, Torso::Blocked)?,
        })
    }

    /// The arm of one hand.
    pub fn arm(&self, hand: Hand) -> &ArmDescription {
        match hand {
            Hand::Left => &self.left,
            Hand::Right => &self.right,
        }
    }

    /// Joints of both arms (left then right).
    pub fn dof(&self) -> usize {
        self.left.dof() + self.right.dof()
    }

    /// One hand's part of a bimanual posture (left joints first).
    ///
    /// # Panics
    /// If `q` is shorter than [`BimanualArms::dof`].
    pub fn part<'a>(&self, hand: Hand, q: &'a [f64]) -> &'a [f64] {
        let n = self.left.dof();
        match hand {
            Hand::Left => &q[..n],
            Hand::Right => &q[n..n + self.right.dof()],
        }
    }

    /// Both rest postures, left then right.
    pub fn rest_posture(&self) -> Vec<f64> {
        [self.left.rest_posture(), self.right.rest_posture()].concat()
    }

    /// `"<left>+<right>"`, e.g. `icub-left+icub-right`.
    pub fn name(&self) -> String {
        format!("{}+{}", self.left.name(), self.right.name())
    }

    /// Checks a bimanual posture given as input: the right length and finite (as
    /// [`ArmDescription::check_input`] for each arm; a posture outside the limits is clamped by
    /// the first step, as for one arm).
    ///
    /// # Errors
    /// [`ToolUseError::Input`] naming the hand.
    pub fn check_input(&self, what: &str, q: &[f64]) -> Result<(), ToolUseError> {
        finite_vec(what, q, self.dof())?;
        for hand in Hand::BOTH {
            self.arm(hand)
                .check_input(&format!("{what} ({} arm)", hand.name()), self.part(hand, q))?;
        }
        Ok(())
    }
}

/// One bimanual D1 sample (and, per hand, a D2 sample of that hand's arm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualSample {
    /// The tool pose p.
    pub tool_pose: ToolConfig,
    /// Each hand's sample (left, right): the grasp the tool asked for and the posture reaching
    /// it.
    pub hands: [GraspSample; 2],
}

impl BimanualSample {
    /// The tool ELM's input p.
    pub fn p(&self) -> Vec<f64> {
        self.tool_pose.to_array().to_vec()
    }

    /// The bimanual tool ELM's state e = (p^L, d^L, p^R, d^R), nominal tool frame.
    pub fn e_tool(&self) -> Vec<f64> {
        [self.hands[0].e_tool(), self.hands[1].e_tool()].concat()
    }
}

/// How the bimanual draws went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BimanualDataStats {
    /// Draws of (p, both grasps, both families).
    pub draws: usize,
    /// Per hand: draws whose grasp the arm reached in the drawn family (the right hand is only
    /// solved when the left one was).
    pub kept_by_hand: [usize; 2],
    /// Kept samples per family, per hand.
    pub kept_by_family: [Vec<usize>; 2],
    /// `kept / draws`.
    pub acceptance_rate: f64,
}

/// Generates bimanual grasp data in parallel (sample `i` on stream `i` of `cfg.seed`): per
/// draw a tool pose, one grasp per hand from the tool and one family per arm; kept when both
/// arms reach their grasp in their drawn family. The tool's zones are checked to keep the
/// hands apart, so every sample respects the separation.
///
/// # Errors
/// A bad config, placement or tool, [`ToolUseError::Generation`] if a sample finds no draw
/// both arms reach, a kinematics error of the solver.
pub fn generate(
    arms: &BimanualArms,
    tool: &BimanualStick,
    placement: &Placement,
    cfg: &GraspDataConfig,
) -> Result<(Vec<BimanualSample>, BimanualDataStats), ToolUseError> {
    for hand in Hand::BOTH {
        cfg.validate("grasp_data", arms.arm(hand).dof())?;
    }
    placement.validate("placement")?;
    tool.validate()
        .map_err(|e| ToolUseError::config("tool", e.to_string()))?;
    let solvers = [
        family_solvers(&arms.left, cfg),
        family_solvers(&arms.right, cfg),
    ];
    let views = [tool.hand(Hand::Left), tool.hand(Hand::Right)];
    type Kept = (BimanualSample, usize, [usize; 2]);
    let per_sample: Vec<Result<Kept, ToolUseError>> = (0..cfg.n_samples)
        .into_par_iter()
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
            rng.set_stream(i as u64);
            let mut kept = [0, 0];
            for draw in 1..=cfg.max_draws_per_sample {
                let p = cfg.tool_range.sample(&mut rng);
                let grasps = views.map(|v| v.sample_grasp(&p, &mut rng));
                let families = solvers.each_ref().map(|s| rng.random_range(0..s.len()));
                let mut hands = Vec::with_capacity(2);
                for hand in Hand::BOTH {
                    let h = hand.index();
                    let d = solve_draw(
                        arms.arm(hand),
                        placement,
                        cfg,
                        &solvers[h][families[h]],
                        p,
                        grasps[h],
                        families[h],
                    )?;
                    match d.sample {
                        Some(s) => {
                            kept[h] += 1;
                            hands.push(s);
                        }
                        None => break,
                    }
                }
                if let Ok(hands) = <[GraspSample; 2]>::try_from(hands) {
                    let sample = BimanualSample {
                        tool_pose: p,
                        hands,
                    };
                    return Ok((sample, draw, kept));
                }
            }
            Err(ToolUseError::Generation {
                what: format!("bimanual grasp sample {i} (seed {})", cfg.seed),
                reason: format!(
                    "no draw of {} was reached by both arms `{}`: is the tool within both arms' reach?",
                    cfg.max_draws_per_sample,
                    arms.name()
                ),
            })
        })
        .collect();
    let mut stats = BimanualDataStats {
        kept_by_family: [
            vec![0; arms.left.families().n_families()],
            vec![0; arms.right.families().n_families()],
        ],
        ..BimanualDataStats::default()
    };
    let mut samples = Vec::with_capacity(cfg.n_samples);
    for r in per_sample {
        let (s, draws, kept) = r?;
        stats.draws += draws;
        for (h, k) in kept.into_iter().enumerate() {
            stats.kept_by_hand[h] += k;
            stats.kept_by_family[h][s.hands[h].family] += 1;
        }
        samples.push(s);
    }
    stats.acceptance_rate = samples.len() as f64 / stats.draws as f64;
    Ok((samples, stats))
}

/// The unit blocks of the bimanual state: both grasp axes.
pub const AXIS_BLOCKS: [std::ops::Range<usize>; 2] = [3..6, 9..12];

/// Trains the bimanual tool ELM by state prediction on pairs (p, e) with e in R^12 (nominal
/// tool frame): the standard sequences of `cfg` plus `families`, network seed `seed` (stream
/// [`TOOL_NET_STREAM`]); both grasp axes ([`AXIS_BLOCKS`]) are renormalised after every step
/// of the trained net (give `cfg` the same blocks to renormalise the training points).
///
/// # Errors
/// [`ToolUseError::Input`] for inconsistent rows, the state-prediction errors otherwise.
pub fn train_tool_net(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    samples: &[BimanualSample],
    seed: u64,
) -> Result<DynamicElm, ToolUseError> {
    let p = matrix(
        "tool poses",
        &samples.iter().map(BimanualSample::p).collect::<Vec<_>>(),
    )?;
    let e = matrix(
        "bimanual grasps",
        &samples
            .iter()
            .map(BimanualSample::e_tool)
            .collect::<Vec<_>>(),
    )?;
    let net = train_families(
        cfg,
        p.as_ref(),
        e.as_ref(),
        families,
        &mut rng_for(seed, TOOL_NET_STREAM),
    )?;
    let [a, b] = AXIS_BLOCKS;
    Ok(net.with_unit_block(a)?.with_unit_block(b)?)
}

/// Trains one hand's IK ELM on its arm's part of the samples, (e root frame, q), network seed
/// `seed`: stream [`IK_NET_STREAM`] for the left hand, [`IK_NET_STREAM`] + 1 for the right.
///
/// # Errors
/// As [`train_tool_net`].
pub fn train_ik_net(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    samples: &[BimanualSample],
    hand: Hand,
    seed: u64,
) -> Result<DynamicElm, ToolUseError> {
    let h = hand.index();
    let e = matrix(
        "hand configurations",
        &samples
            .iter()
            .map(|s| s.hands[h].e_root())
            .collect::<Vec<_>>(),
    )?;
    let q = matrix(
        "postures",
        &samples
            .iter()
            .map(|s| s.hands[h].q.clone())
            .collect::<Vec<_>>(),
    )?;
    Ok(train_families(
        cfg,
        e.as_ref(),
        q.as_ref(),
        families,
        &mut rng_for(seed, IK_NET_STREAM + h as u64),
    )?)
}

/// What one call of [`BimanualModel::grasp`] returns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualOutcome {
    /// Per hand (left, right): its part of the tool ELM's final state, its joint angles and
    /// step norms (the steps and flags there are the run's).
    pub hands: [GraspOutcome; 2],
    /// Both arms' joint angles, left then right (rad).
    pub q: Vec<f64>,
    /// Steps taken.
    pub steps: usize,
    /// The three nets' state changes fell below the tolerance in the same step.
    pub converged: bool,
    /// A state became non-finite.
    pub diverged: bool,
}

/// The bimanual coupled model: the tool ELM (6 -> 12), one IK ELM per arm (6 -> its joints),
/// the placement between them. Eq. 7-8 with the second net split by hand: every IK ELM is
/// parametrised by its hand's block of e, mapped to the root frame.
#[derive(Clone, Debug)]
pub struct BimanualModel {
    /// The bimanual tool ELM.
    pub tool_net: DynamicElm,
    /// The IK ELMs, left then right.
    pub ik_nets: [DynamicElm; 2],
    /// The nominal tool frame in the root frame.
    pub placement: Placement,
    /// How the model is iterated.
    pub config: CoupledConfig,
    /// The tool's outline at p = 0 in the nominal tool frame (the stick's ends).
    pub tool_outline: Vec<DVec3>,
    /// What the model was trained for (the bimanual stick with its zones and separation, the
    /// tool-pose range, the judge's tolerances); `None` for a model built without it or read
    /// from a file of format version 1 ([`BimanualModel::with_domain`]).
    pub domain: Option<ModelDomain<BimanualStick>>,
}

/// One step of Eq. 7-8 with both hands, as [`BimanualModel::grasp_observed`] reports it.
#[derive(Clone, Copy, Debug)]
pub struct BimanualStep<'a> {
    /// The step's number, from 1.
    pub step: usize,
    /// The tool ELM's state after the step, e = (p^L, d^L, p^R, d^R), nominal tool frame.
    pub e: &'a [f64],
    /// The left arm's joint angles after the step (rad).
    pub left: &'a [f64],
    /// The right arm's.
    pub right: &'a [f64],
}

/// The separation of two hands judged through FK ([`HandOnTool`], root frame) along the
/// bimanual stick placed by `p` (m): positive when the left hand is on the left
/// ([`BimanualStick::separation`]); NaN for a hand without a finite position.
pub fn separation_of(
    placement: &Placement,
    tool: &BimanualStick,
    p: &ToolConfig,
    left: &HandOnTool,
    right: &HandOnTool,
) -> f64 {
    let in_tool = |h: &HandOnTool| {
        placement.grasp_to_tool(&Grasp::new(DVec3::from(h.position), DVec3::from(h.axis)))
    };
    tool.separation(p, &in_tool(left), &in_tool(right))
}

/// The bimanual success rule of the trials and the `grasp` command: each hand within the
/// rule's tolerances with its thumb allowed, and the hands separated by at least the tool's
/// minimum (`separated`).
pub fn bimanual_success(
    rule: &SuccessRule,
    left: &HandOnTool,
    right: &HandOnTool,
    separated: bool,
) -> bool {
    let ok = |h: &HandOnTool| rule.accepts(h) && h.thumb_allowed;
    ok(left) && ok(right) && separated
}

impl BimanualModel {
    /// The model from its parts.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] unless the tool net maps 6 parameters to 12 states and each IK
    /// net 6 parameters to its arm's joints, and the placement and config are valid.
    pub fn new(
        tool_net: DynamicElm,
        ik_nets: [DynamicElm; 2],
        placement: Placement,
        config: CoupledConfig,
        arms: &BimanualArms,
    ) -> Result<Self, ToolUseError> {
        placement.validate("placement")?;
        config.validate("config")?;
        let model = Self {
            tool_net,
            ik_nets,
            placement,
            config,
            tool_outline: Vec::new(),
            domain: None,
        };
        model.check_arms(arms)?;
        Ok(model)
    }

    /// This model with the tool's outline (nominal tool frame).
    #[must_use]
    pub fn with_tool_outline(mut self, outline: Vec<DVec3>) -> Self {
        self.tool_outline = outline;
        self
    }

    /// This model with its domain, saved with it (format version 2).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field of `domain` that is invalid.
    pub fn with_domain(mut self, domain: ModelDomain<BimanualStick>) -> Result<Self, ToolUseError> {
        domain.validate("domain")?;
        domain
            .tool
            .validate()
            .map_err(|e| ToolUseError::config("domain.tool", e.to_string()))?;
        self.domain = Some(domain);
        Ok(self)
    }

    /// The tool's outline placed by `tool_pose`, in the root frame.
    pub fn placed_outline(&self, tool_pose: &ToolConfig) -> Vec<DVec3> {
        self.placement.place_outline(&self.tool_outline, tool_pose)
    }

    fn check_arms(&self, arms: &BimanualArms) -> Result<(), ToolUseError> {
        let shapes = [
            (self.tool_net.n_params(), self.tool_net.n_state()),
            (self.ik_nets[0].n_params(), self.ik_nets[0].n_state()),
            (self.ik_nets[1].n_params(), self.ik_nets[1].n_state()),
        ];
        let want = [(6, 12), (6, arms.left.dof()), (6, arms.right.dof())];
        if shapes != want {
            return Err(ToolUseError::config(
                "nets",
                format!(
                    "need a tool ELM 6 -> 12 and IK ELMs 6 -> {} and 6 -> {} (the arms `{}`), got {shapes:?}",
                    arms.left.dof(),
                    arms.right.dof(),
                    arms.name()
                ),
            ));
        }
        Ok(())
    }

    /// The tool ELM's start state for the bimanual posture `q0`: both hands' current grasps
    /// (FK) in the nominal tool frame, grasp axes normalised.
    ///
    /// # Errors
    /// As [`ArmDescription::grasp_of`].
    pub fn start_state(&self, arms: &BimanualArms, q0: &[f64]) -> Result<[f64; 12], ToolUseError> {
        let mut e = [0.0; 12];
        for hand in Hand::BOTH {
            let (g, _) = arms.arm(hand).grasp_of(arms.part(hand, q0))?;
            let mut g = self.placement.grasp_to_tool(&g);
            g.axis = g.axis.normalize();
            let h = hand.index();
            e[6 * h..6 * h + 6].copy_from_slice(&g.to_array());
        }
        Ok(e)
    }

    /// Given the tool pose p and both arms' current posture `q0` (left then right, 14 angles on
    /// the iCub), iterates Eq. 7-8 with both IK ELMs until all three nets converge or
    /// `config.max_steps` pass. Each arm's posture is kept inside its joint limits and
    /// constraints as in [`crate::CoupledModel::grasp`].
    ///
    /// # Errors
    /// [`ToolUseError::Input`] for a tool pose or posture of the wrong length or with a
    /// non-finite entry, [`ToolUseError::Config`] for arms the nets do not fit.
    pub fn grasp(
        &self,
        arms: &BimanualArms,
        tool_pose: &[f64],
        q0: &[f64],
    ) -> Result<BimanualOutcome, ToolUseError> {
        self.grasp_observed(arms, tool_pose, q0, |_| {})
    }

    /// [`BimanualModel::grasp`], calling `observe` after every step with the states after it.
    /// The same numbers; with a closure that does nothing it compiles to the same loop.
    ///
    /// # Errors
    /// As [`BimanualModel::grasp`].
    pub fn grasp_observed(
        &self,
        arms: &BimanualArms,
        tool_pose: &[f64],
        q0: &[f64],
        mut observe: impl FnMut(&BimanualStep<'_>),
    ) -> Result<BimanualOutcome, ToolUseError> {
        finite_vec("tool pose", tool_pose, 6)?;
        arms.check_input("q0", q0)?;
        self.check_arms(arms)?;
        let mut e = self.start_state(arms, q0)?;
        let mut qs = [
            arms.part(Hand::Left, q0).to_vec(),
            arms.part(Hand::Right, q0).to_vec(),
        ];
        let mut tool = self.tool_net.trial(tool_pose);
        let mut iks = [
            self.ik_nets[0].trial(&[0.0; 6]),
            self.ik_nets[1].trial(&[0.0; 6]),
        ];
        if self.config.clamp_to_limits {
            for hand in Hand::BOTH {
                let (lo, hi) = arms.arm(hand).joint_box();
                iks[hand.index()].set_state_box(&lo, &hi)?;
            }
        }
        let map = tool_to_root_map(self.placement);
        let mut params = [0.0; 6];
        let mut prev = qs.clone();
        let mut norms = [f64::INFINITY; 3];
        let (mut steps, mut converged) = (0, false);
        let is_diverged = |tool: &state_prediction::Trial<'_>,
                           iks: &[state_prediction::Trial<'_>; 2],
                           e: &[f64],
                           qs: &[Vec<f64>; 2]| {
            tool.is_diverged(e) || iks[0].is_diverged(&qs[0]) || iks[1].is_diverged(&qs[1])
        };
        let mut diverged = is_diverged(&tool, &iks, &e, &qs);
        while !diverged && steps < self.config.max_steps {
            // Each IK ELM sees its hand's block of e at time k, before the tool ELM's update.
            for h in 0..2 {
                map(&e[6 * h..6 * h + 6], &mut params);
                iks[h].set_params(&params);
            }
            norms[0] = tool.step(&mut e);
            for hand in Hand::BOTH {
                let h = hand.index();
                prev[h].copy_from_slice(&qs[h]);
                iks[h].step(&mut qs[h]);
                if self.config.clamp_to_limits
                    && let Some(c) = arms.arm(hand).constraints()
                    && qs[h].iter().all(|v| v.is_finite())
                {
                    c.project(&mut qs[h], arms.arm(hand).limits());
                }
                norms[1 + h] = qs[h]
                    .iter()
                    .zip(&prev[h])
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
            }
            steps += 1;
            observe(&BimanualStep {
                step: steps,
                e: &e,
                left: &qs[0],
                right: &qs[1],
            });
            if is_diverged(&tool, &iks, &e, &qs) {
                diverged = true;
            } else if norms.iter().all(|n| *n < self.config.tolerance) {
                converged = true;
                break;
            }
        }
        let hands = Hand::BOTH.map(|hand| {
            let h = hand.index();
            let grasp_tool = Grasp::from_slice(&e[6 * h..6 * h + 6])
                .unwrap_or(Grasp::new(DVec3::splat(f64::NAN), DVec3::splat(f64::NAN)));
            GraspOutcome {
                grasp_root: self.placement.grasp_to_root(&grasp_tool),
                grasp_tool,
                q: qs[h].clone(),
                steps,
                converged,
                tool_step_norm: norms[0],
                ik_step_norm: norms[1 + h],
                diverged,
                refinement: None,
            }
        });
        Ok(BimanualOutcome {
            q: [qs[0].as_slice(), qs[1].as_slice()].concat(),
            hands,
            steps,
            converged,
            diverged,
        })
    }

    /// The model as JSON (format name, version, both arms' names and joint counts, placement,
    /// config and the three nets).
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] if a net does not serialise.
    pub fn to_json(
        &self,
        arms: &BimanualArms,
        path_for_errors: &Path,
    ) -> Result<String, ToolUseError> {
        let fail = |reason: String| ToolUseError::ModelFile {
            path: path_for_errors.to_path_buf(),
            reason,
        };
        let value = |net: &DynamicElm| -> Result<serde_json::Value, ToolUseError> {
            let json = net
                .to_json()
                .map_err(|e| fail(format!("a net does not serialise: {e}")))?;
            serde_json::from_str(&json).map_err(|e| fail(format!("a net does not serialise: {e}")))
        };
        let descriptions = match (arms.left.source(), arms.right.source()) {
            (Some(l), Some(r)) if self.domain.is_some() => Some([l.clone(), r.clone()]),
            _ => None,
        };
        let file = ModelFile {
            format: FORMAT.into(),
            version: match (&descriptions, &self.domain) {
                (Some(_), _) => 3,
                (None, Some(_)) => 2,
                (None, None) => 1,
            },
            arms: [arms.left.name().into(), arms.right.name().into()],
            dof: [arms.left.dof(), arms.right.dof()],
            placement: self.placement,
            config: self.config,
            tool_outline: self.tool_outline.clone(),
            tool_net: value(&self.tool_net)?,
            ik_nets: [value(&self.ik_nets[0])?, value(&self.ik_nets[1])?],
            domain: self.domain.clone(),
            arm_descriptions: descriptions,
        };
        serde_json::to_string(&file).map_err(|e| fail(e.to_string()))
    }

    /// Writes the model atomically.
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] for i/o or serialisation failures.
    pub fn save(&self, arms: &BimanualArms, path: &Path) -> Result<(), ToolUseError> {
        let text = self.to_json(arms, path)?;
        crate::coupled::write_model(path, &text)
    }

    /// Reads a model and checks it against `arms`.
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] for an unreadable, malformed or foreign file, a wrong
    /// version, or a model made for other arms.
    pub fn load(arms: &BimanualArms, path: &Path) -> Result<Self, ToolUseError> {
        crate::coupled::read_model(path, |text| Self::from_json(arms, text))
    }

    /// Parses [`BimanualModel::to_json`]'s output and checks it against `arms`.
    ///
    /// # Errors
    /// As [`BimanualModel::load`] (the path in the error is empty).
    pub fn from_json(arms: &BimanualArms, text: &str) -> Result<Self, ToolUseError> {
        let fail = |reason: String| ToolUseError::ModelFile {
            path: Default::default(),
            reason,
        };
        let file: ModelFile =
            serde_json::from_str(text).map_err(|e| fail(format!("not a bimanual model: {e}")))?;
        if file.format != FORMAT || !(1..=VERSION).contains(&file.version) {
            return Err(fail(format!(
                "format `{}` version {}, expected `{FORMAT}` version 1 to {VERSION}",
                file.format, file.version
            )));
        }
        use crate::coupled::key_of_version;
        key_of_version(file.version, 2, "domain", file.domain.is_some()).map_err(fail)?;
        key_of_version(
            file.version,
            3,
            "arm_descriptions",
            file.arm_descriptions.is_some(),
        )
        .map_err(fail)?;
        let names = [arms.left.name().to_owned(), arms.right.name().to_owned()];
        if file.arms != names || file.dof != [arms.left.dof(), arms.right.dof()] {
            return Err(fail(format!(
                "made for arms {:?} ({:?} joints), not {names:?}",
                file.arms, file.dof
            )));
        }
        let net = |v: &serde_json::Value, what: &str| {
            DynamicElm::from_json(&v.to_string()).map_err(|e| fail(format!("{what}: {e}")))
        };
        let [left, right] = &file.ik_nets;
        Self::new(
            net(&file.tool_net, "tool_net")?,
            [net(left, "ik_nets[0]")?, net(right, "ik_nets[1]")?],
            file.placement,
            file.config,
            arms,
        )
        .map(|m| m.with_tool_outline(file.tool_outline))
        .and_then(|m| match file.domain {
            Some(d) => m.with_domain(d),
            None => Ok(m),
        })
        .map_err(|e| fail(e.to_string()))
    }
}

/// The on-disk form of a [`BimanualModel`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    arms: [String; 2],
    dof: [usize; 2],
    placement: Placement,
    config: CoupledConfig,
    #[serde(default)]
    tool_outline: Vec<DVec3>,
    tool_net: serde_json::Value,
    ik_nets: [serde_json::Value; 2],
    /// The model's domain (version 2 on; absent in version 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    domain: Option<ModelDomain<BimanualStick>>,
    /// Both arms' own descriptions, left first (version 3 on, where both arms have one):
    /// their arm files and URDF texts ([`crate::ArmSource`]), read in preference to `arms`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    arm_descriptions: Option<[crate::ArmSource; 2]>,
}

/// The format name of a bimanual model file.
pub const FORMAT: &str = "tool-use bimanual model";
/// The newest format version: 3 holds both arms' descriptions (`arm_descriptions`), 2 the
/// model's domain, 1 neither (each still written for a model without what the next adds);
/// all are read.
pub const VERSION: u32 = 3;

/// One bimanual trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualTrial {
    /// The tool pose p (m, rad).
    pub tool_pose: [f64; 6],
    /// The left hand's trial, with the same fields as a one-hand grasp trial.
    pub left: GraspTrial,
    /// The right hand's trial.
    pub right: GraspTrial,
    /// Distance from the left hand to the right one along the placed stick, through FK (cm);
    /// positive when the left hand is on the left.
    pub separation_cm: f64,
    /// The separation is at least the tool's minimum.
    pub separated: bool,
    /// Both hands succeeded (within the tolerances, thumbs allowed) and are separated.
    pub success: bool,
    /// The oracle reached both hands' final grasps.
    pub oracle_reached_both: bool,
}

/// Runs the bimanual trials (in parallel; trial `i` draws its tool pose and start on stream
/// `i`). `starts` are bimanual postures (left then right).
///
/// # Errors
/// A bad config or start postures, the errors of [`BimanualModel::grasp`] and of the solver.
pub fn run_trials(
    model: &BimanualModel,
    arms: &BimanualArms,
    tool: &BimanualStick,
    cfg: &GraspTrialConfig,
    starts: &StartPostures,
) -> Result<Vec<BimanualTrial>, ToolUseError> {
    run_trials_at(model, arms, tool, cfg, starts, TrialPoses::Drawn)
}

/// Bimanual trials at the 64 corners of `cfg.tool_range`, as
/// [`crate::trials::run_corner_trials`] for one arm.
///
/// # Errors
/// As [`run_trials`].
pub fn run_corner_trials(
    model: &BimanualModel,
    arms: &BimanualArms,
    tool: &BimanualStick,
    cfg: &GraspTrialConfig,
    starts: &StartPostures,
) -> Result<Vec<BimanualTrial>, ToolUseError> {
    run_trials_at(model, arms, tool, cfg, starts, TrialPoses::Corners)
}

fn run_trials_at(
    model: &BimanualModel,
    arms: &BimanualArms,
    tool: &BimanualStick,
    cfg: &GraspTrialConfig,
    starts: &StartPostures,
    poses: TrialPoses,
) -> Result<Vec<BimanualTrial>, ToolUseError> {
    for hand in Hand::BOTH {
        cfg.validate("bimanual_trials", arms.arm(hand).dof())?;
    }
    starts.check(|what, q| arms.check_input(what, q))?;
    let solvers = [
        oracle_solver(&arms.left, cfg),
        oracle_solver(&arms.right, cfg),
    ];
    let views = [tool.hand(Hand::Left), tool.hand(Hand::Right)];
    (0..poses.count(cfg))
        .into_par_iter()
        .map(|i| {
            let (mut rng, p) = poses.pose(cfg, i);
            let q0 = match starts {
                StartPostures::Rest => arms.rest_posture(),
                StartPostures::OneOf(qs) => qs[rng.random_range(0..qs.len())].clone(),
            };
            let out = model.grasp(arms, &p.to_array(), &q0)?;
            let [left_out, right_out] = out.hands;
            let mut judged = Vec::with_capacity(2);
            for (hand, o) in Hand::BOTH.into_iter().zip([left_out, right_out]) {
                let h = hand.index();
                judged.push(judge_outcome(
                    arms.arm(hand),
                    &model.placement,
                    &views[h],
                    cfg,
                    &solvers[h],
                    &p,
                    arms.part(hand, &q0).to_vec(),
                    o,
                )?);
            }
            let right = judged.pop().expect("two hands");
            let left = judged.pop().expect("two hands");
            let separation = separation_of(&model.placement, tool, &p, &left.hand, &right.hand);
            let separated = separation >= tool.min_separation_m;
            Ok(BimanualTrial {
                tool_pose: p.to_array(),
                separation_cm: 100.0 * separation,
                separated,
                success: bimanual_success(&cfg.rule(), &left.hand, &right.hand, separated),
                oracle_reached_both: left.oracle.reached && right.oracle.reached,
                left,
                right,
            })
        })
        .collect()
}

/// The numbers of a set of bimanual trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualSummary {
    /// Trials run.
    pub n_trials: usize,
    /// Trials where the oracle reached both hands' final grasps.
    pub oracle_reached_both: usize,
    /// Share of those trials where both hands succeeded with allowed thumbs and the hands were
    /// separated: the headline number.
    pub success_rate: f64,
    /// The same share over all trials.
    pub success_rate_all: f64,
    /// Share of all trials with the hands separated as required.
    pub separated_rate: f64,
    /// Median separation (cm).
    pub median_separation_cm: f64,
    /// The left hand's trials summarised as one-hand trials.
    pub left: GraspTrialSummary,
    /// The right hand's.
    pub right: GraspTrialSummary,
}

impl BimanualSummary {
    /// The summary of `trials`.
    pub fn of(trials: &[BimanualTrial]) -> Self {
        let n = trials.len();
        let reached: Vec<&BimanualTrial> =
            trials.iter().filter(|t| t.oracle_reached_both).collect();
        let share = |k: usize, of: usize| {
            if of == 0 {
                f64::NAN
            } else {
                k as f64 / of as f64
            }
        };
        let lefts: Vec<GraspTrial> = trials.iter().map(|t| t.left.clone()).collect();
        let rights: Vec<GraspTrial> = trials.iter().map(|t| t.right.clone()).collect();
        let separations: Vec<f64> = trials.iter().map(|t| t.separation_cm).collect();
        Self {
            n_trials: n,
            oracle_reached_both: reached.len(),
            success_rate: share(reached.iter().filter(|t| t.success).count(), reached.len()),
            success_rate_all: share(trials.iter().filter(|t| t.success).count(), n),
            separated_rate: share(trials.iter().filter(|t| t.separated).count(), n),
            median_separation_cm: crate::trials::median(&separations),
            left: GraspTrialSummary::of(&lefts),
            right: GraspTrialSummary::of(&rights),
        }
    }
}
