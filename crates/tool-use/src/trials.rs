//! Grasp trials: the coupled model asked for a grasp, judged only through the ground-truth FK
//! of the joint angles it returns, beside an oracle (the cartesian solver's best reach of the
//! same final grasp from the same start posture).

use glam::DVec3;
use icub_kinematics::{IkTarget, Orientation, Priority, SolverConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stick_tool::{Tool, ToolConfig, ToolConfigRange};

use crate::{ArmDescription, CoupledModel, GraspOutcome, Placement, ToolUseError};

/// The oracle: the cartesian solver, asked for the coupled model's final grasp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OracleConfig {
    /// The oracle reaches a grasp when its hand is this close to it (m); 1 mm.
    pub position_tolerance_m: f64,
    /// ... and its grasp axis this close (rad); 1 degree.
    pub axis_tolerance_rad: f64,
    /// The solver (weighted; the arm's constraints are added); 20 restarts.
    pub solver: SolverConfig,
}

impl OracleConfig {
    /// 1 mm, 1 degree, the weighted solver with 20 restarts.
    pub fn standard() -> Self {
        Self {
            position_tolerance_m: 1e-3,
            axis_tolerance_rad: 1f64.to_radians(),
            solver: SolverConfig {
                priority: Priority::Weighted,
                max_restarts: 20,
                ..SolverConfig::default()
            },
        }
    }
}

/// Where each trial's robot starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum StartPostures {
    /// The arm's rest posture.
    Rest,
    /// One of these postures, drawn uniformly per trial (e.g. D2's).
    OneOf(Vec<Vec<f64>>),
}

impl StartPostures {
    /// Checks the postures with `check_posture` (given `starts[i]` and the posture).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for an empty list, else the first error of `check_posture`.
    pub fn check(
        &self,
        check_posture: impl Fn(&str, &[f64]) -> Result<(), ToolUseError>,
    ) -> Result<(), ToolUseError> {
        if let Self::OneOf(qs) = self {
            if qs.is_empty() {
                return Err(ToolUseError::config("starts", "needs at least one posture"));
            }
            for (i, q) in qs.iter().enumerate() {
                check_posture(&format!("starts[{i}]"), q)?;
            }
        }
        Ok(())
    }
}

/// A set of grasp trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspTrialConfig {
    /// Trials; 100.
    pub n_trials: usize,
    /// Seed (trial i on stream i).
    pub seed: u64,
    /// The tool-pose range p is drawn from (uniform).
    pub tool_range: ToolConfigRange,
    /// A trial succeeds when the hand (FK) is this close to the tool (m); 1 cm.
    pub success_position_m: f64,
    /// ... and its grasp axis this close to the tool's axis (rad); 5 degrees.
    pub success_axis_rad: f64,
    /// The oracle.
    pub oracle: OracleConfig,
    /// Also run one trial at each of the 64 corners of `tool_range` ([`run_corner_trials`],
    /// reported apart from the uniform draws); true in the presets, false where a config file
    /// written before the field omits it.
    #[serde(default)]
    pub corners: bool,
}

impl GraspTrialConfig {
    /// 100 trials over `tool_range`, success within 1 cm and 5 degrees, the standard oracle, and
    /// the 64 corner trials.
    pub fn standard(tool_range: ToolConfigRange, seed: u64) -> Self {
        Self {
            n_trials: 100,
            seed,
            tool_range,
            success_position_m: 0.01,
            success_axis_rad: 5f64.to_radians(),
            oracle: OracleConfig::standard(),
            corners: true,
        }
    }

    /// The rule that tells a success: [`GraspTrialConfig::success_position_m`] and
    /// [`GraspTrialConfig::success_axis_rad`].
    pub fn rule(&self) -> SuccessRule {
        SuccessRule {
            success_position_m: self.success_position_m,
            success_axis_rad: self.success_axis_rad,
        }
    }

    /// Checks the values: the success rule as [`SuccessRule::validate`], the oracle's
    /// tolerances finite, > 0 and no looser than the success rule (an oracle that accepts
    /// what the rule refuses would count unreachable grasps as reached), the tool range as
    /// [`check_tool_range`].
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, prefix: &str, dof: usize) -> Result<(), ToolUseError> {
        let field = |f: &str| format!("{prefix}.{f}");
        if self.n_trials == 0 {
            return Err(ToolUseError::config(
                field("n_trials"),
                "must be at least 1",
            ));
        }
        check_tool_range(&field("tool_range"), &self.tool_range)?;
        self.rule().validate(prefix)?;
        for (f, v, rule, name) in [
            (
                "oracle.position_tolerance_m",
                self.oracle.position_tolerance_m,
                self.success_position_m,
                "success_position_m",
            ),
            (
                "oracle.axis_tolerance_rad",
                self.oracle.axis_tolerance_rad,
                self.success_axis_rad,
                "success_axis_rad",
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ToolUseError::config(
                    field(f),
                    format!("must be finite and > 0, got {v}"),
                ));
            }
            if v > rule {
                return Err(ToolUseError::config(
                    field(f),
                    format!("must be no looser than the success rule ({name} = {rule}), got {v}"),
                ));
            }
        }
        self.oracle
            .solver
            .validate(dof)
            .map_err(|e| ToolUseError::config(field("oracle.solver"), e.to_string()))
    }
}

/// The loosest position tolerance a success rule may have (m): 10 cm. A hand farther from the
/// tool holds nothing.
pub const MAX_SUCCESS_POSITION_M: f64 = 0.1;
/// The loosest axis tolerance a success rule may have (rad): 45 degrees.
pub const MAX_SUCCESS_AXIS_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// The widest tool-pose translation range a config may ask for (m, half-width): 1 m, ten times
/// the paper's 0.1 m (Sect. 4.1).
pub const MAX_TOOL_TRANSLATION_M: f64 = 1.0;

/// Checks a tool-pose range given in a config: both half-widths finite and >= 0 (as
/// [`ToolConfigRange::validate`]), the translation at most [`MAX_TOOL_TRANSLATION_M`], the
/// angle at most pi.
///
/// # Errors
/// [`ToolUseError::Config`] naming `field.max_translation_m` or `field.max_angle_rad`.
pub fn check_tool_range(field: &str, range: &ToolConfigRange) -> Result<(), ToolUseError> {
    range
        .validate()
        .map_err(|e| ToolUseError::config(field, e.to_string()))?;
    if range.max_translation_m > MAX_TOOL_TRANSLATION_M {
        return Err(ToolUseError::config(
            format!("{field}.max_translation_m"),
            format!(
                "must be at most {MAX_TOOL_TRANSLATION_M} m, got {}",
                range.max_translation_m
            ),
        ));
    }
    if range.max_angle_rad > std::f64::consts::PI {
        return Err(ToolUseError::config(
            format!("{field}.max_angle_rad"),
            format!("must be at most pi, got {}", range.max_angle_rad),
        ));
    }
    Ok(())
}

/// The rule by which a hand holds the tool, the same for grasp trials and for every answer of
/// the `grasp` command: within `success_position_m` of the placed tool and within
/// `success_axis_rad` of its axis there (through FK; the thumb's direction is reported apart,
/// [`HandOnTool::thumb_allowed`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessRule {
    /// The hand is this close to the tool (m); 1 cm.
    pub success_position_m: f64,
    /// ... and its grasp axis this close to the tool's axis (rad); 5 degrees.
    pub success_axis_rad: f64,
}

impl SuccessRule {
    /// 1 cm and 5 degrees, the trials' preset ([`GraspTrialConfig::standard`]).
    pub fn standard() -> Self {
        Self {
            success_position_m: 0.01,
            success_axis_rad: 5f64.to_radians(),
        }
    }

    /// Checks that both tolerances are finite, > 0 and at most [`MAX_SUCCESS_POSITION_M`] and
    /// [`MAX_SUCCESS_AXIS_RAD`] (a judge that accepts anything is no judge).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming `prefix.success_position_m` or
    /// `prefix.success_axis_rad`.
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        for (f, v, max, unit) in [
            (
                "success_position_m",
                self.success_position_m,
                MAX_SUCCESS_POSITION_M,
                "m",
            ),
            (
                "success_axis_rad",
                self.success_axis_rad,
                MAX_SUCCESS_AXIS_RAD,
                "rad",
            ),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= max) {
                return Err(ToolUseError::config(
                    format!("{prefix}.{f}"),
                    format!("must be finite, > 0 and at most {max} {unit}, got {v:?}"),
                ));
            }
        }
        Ok(())
    }

    /// Whether `hand` holds the tool by this rule.
    pub fn accepts(&self, hand: &HandOnTool) -> bool {
        hand.position_cm <= 100.0 * self.success_position_m
            && hand.axis_deg <= self.success_axis_rad.to_degrees()
    }
}

/// A posture judged through FK against the placed tool.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandOnTool {
    /// Hand position FK(q), root frame (m).
    pub position: [f64; 3],
    /// Unit grasp axis FK(q), root frame.
    pub axis: [f64; 3],
    /// Distance from the hand to the placed tool (cm).
    pub position_cm: f64,
    /// Angle between the hand's grasp axis and the tool's axis there (deg).
    pub axis_deg: f64,
    /// The thumb direction is one the tool's morphology allows at the nearest point.
    pub thumb_allowed: bool,
    /// The solution family of the posture (`None` on the boundary).
    pub family: Option<usize>,
}

/// What the oracle did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OracleReach {
    /// The solver reached the coupled model's final grasp within the oracle's tolerances.
    pub reached: bool,
    /// Its posture (rad).
    pub q: Vec<f64>,
    /// Its hand judged against the tool.
    pub hand: HandOnTool,
}

/// One trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspTrial {
    /// The tool pose p = (s1, s2, s3, theta1, theta2, theta3) (m, rad).
    pub tool_pose: [f64; 6],
    /// The start posture (rad).
    pub q0: Vec<f64>,
    /// The coupled model's joint angles (rad).
    pub q: Vec<f64>,
    /// The placed tool's outline in the root frame (a stick's two ends) (m).
    pub stick: Vec<[f64; 3]>,
    /// The arm at `q`, judged through FK.
    pub hand: HandOnTool,
    /// Hand distance to the tool (cm) (= `hand.position_cm`, at the top level for readers).
    pub position_cm: f64,
    /// Grasp-axis angle to the tool (deg) (= `hand.axis_deg`).
    pub axis_deg: f64,
    /// Within the success tolerances.
    pub success: bool,
    /// The tool ELM's final grasp, root frame: position (m) and unit axis.
    pub target: [f64; 6],
    /// Steps of Eq. 7-8.
    pub steps: usize,
    /// Both nets converged.
    pub converged: bool,
    /// A state became non-finite.
    pub diverged: bool,
    /// What the model's fine IK stage did (`q` is its result); absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinement: Option<state_prediction::RefineReport>,
    /// The oracle on the same final grasp from the same start.
    pub oracle: OracleReach,
}

/// The hand at posture `q` judged through `arm`'s FK against `tool` placed by `p` and
/// `placement`: its distance to the tool, the angle of its grasp axis to the tool's, whether
/// the tool allows its thumb there, and its solution family. The one judge of every grasp
/// trial and every `grasp` answer.
///
/// # Errors
/// A kinematics error for a `q` of the wrong length or with non-finite entries.
pub fn judge_posture<T: Tool + ?Sized>(
    arm: &ArmDescription,
    placement: &Placement,
    tool: &T,
    p: &ToolConfig,
    q: &[f64],
) -> Result<HandOnTool, ToolUseError> {
    let (g, pose) = arm.grasp_of(q)?;
    let g = stick_tool::Grasp::new(g.position, g.axis.normalize());
    let in_tool = placement.grasp_to_tool(&g);
    Ok(HandOnTool {
        position: g.position.to_array(),
        axis: g.axis.to_array(),
        position_cm: 100.0 * tool.position_error(p, &in_tool),
        axis_deg: tool.orientation_error(p, &in_tool).to_degrees(),
        thumb_allowed: tool.allows(p, &in_tool),
        family: arm.families().classify(&pose, q),
    })
}

/// Runs the trials (in parallel; trial `i` draws its tool pose and start on stream `i`).
///
/// # Errors
/// [`ToolUseError::Config`] for a bad config or start postures of the wrong length, the
/// errors of [`CoupledModel::grasp`] and of the solver.
pub fn run_grasp_trials<T: Tool + Sync>(
    model: &CoupledModel,
    arm: &ArmDescription,
    tool: &T,
    cfg: &GraspTrialConfig,
    starts: &StartPostures,
) -> Result<Vec<GraspTrial>, ToolUseError> {
    run_at(model, arm, tool, cfg, starts, TrialPoses::Drawn)
}

/// Trials at the 64 corners of `cfg.tool_range` (corner i as [`ToolConfigRange::corner`]),
/// the hardest poses of the trained range, each from a start drawn on stream
/// [`CORNER_STREAM`] + i (the rest posture for [`StartPostures::Rest`]); judged as
/// [`run_grasp_trials`]'s. `cfg.n_trials` and `cfg.corners` are not read.
///
/// # Errors
/// As [`run_grasp_trials`].
pub fn run_corner_trials<T: Tool + Sync>(
    model: &CoupledModel,
    arm: &ArmDescription,
    tool: &T,
    cfg: &GraspTrialConfig,
    starts: &StartPostures,
) -> Result<Vec<GraspTrial>, ToolUseError> {
    run_at(model, arm, tool, cfg, starts, TrialPoses::Corners)
}

/// The ChaCha8 streams of the corner trials start here (the drawn trials use 0..n).
pub const CORNER_STREAM: u64 = 1 << 32;

/// Where a set of trials takes its tool poses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TrialPoses {
    /// `n_trials` draws, uniform in the range, trial i on stream i.
    Drawn,
    /// The range's 64 corners, corner i on stream [`CORNER_STREAM`] + i.
    Corners,
}

impl TrialPoses {
    /// The number of trials.
    pub(crate) fn count(self, cfg: &GraspTrialConfig) -> usize {
        match self {
            Self::Drawn => cfg.n_trials,
            Self::Corners => ToolConfigRange::N_CORNERS,
        }
    }

    /// Trial `i`'s generator (seeded, on its stream) and tool pose (drawn from it first for
    /// [`TrialPoses::Drawn`], so the start posture is drawn after it).
    pub(crate) fn pose(self, cfg: &GraspTrialConfig, i: usize) -> (ChaCha8Rng, ToolConfig) {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        match self {
            Self::Drawn => {
                rng.set_stream(i as u64);
                let p = cfg.tool_range.sample(&mut rng);
                (rng, p)
            }
            Self::Corners => {
                rng.set_stream(CORNER_STREAM + i as u64);
                (rng, cfg.tool_range.corner(i))
            }
        }
    }
}

fn run_at<T: Tool + Sync>(
    model: &CoupledModel,
    arm: &ArmDescription,
    tool: &T,
    cfg: &GraspTrialConfig,
    starts: &StartPostures,
    poses: TrialPoses,
) -> Result<Vec<GraspTrial>, ToolUseError> {
    cfg.validate("grasp_trials", arm.dof())?;
    starts.check(|what, q| arm.check_input(what, q))?;
    let oracle_solver = oracle_solver(arm, cfg);
    (0..poses.count(cfg))
        .into_par_iter()
        .map(|i| {
            let (mut rng, p) = poses.pose(cfg, i);
            let q0 = match starts {
                StartPostures::Rest => arm.rest_posture().to_vec(),
                StartPostures::OneOf(qs) => qs[rng.random_range(0..qs.len())].clone(),
            };
            let out = model.grasp_config(arm, &p, &q0)?;
            judge_outcome(
                arm,
                &model.placement,
                tool,
                cfg,
                &oracle_solver,
                &p,
                q0,
                out,
            )
        })
        .collect()
}

/// The oracle's solver for `arm`: weighted, the arm's constraints.
pub(crate) fn oracle_solver(arm: &ArmDescription, cfg: &GraspTrialConfig) -> SolverConfig {
    SolverConfig {
        priority: Priority::Weighted,
        ..arm.solver_config(&cfg.oracle.solver)
    }
}

/// One hand's trial from the coupled model's outcome: the hand at the returned joint angles
/// judged through FK against the placed tool, and the oracle asked for the same final grasp
/// from the same start.
#[allow(clippy::too_many_arguments)]
pub(crate) fn judge_outcome<T: Tool>(
    arm: &ArmDescription,
    placement: &Placement,
    tool: &T,
    cfg: &GraspTrialConfig,
    oracle_solver: &SolverConfig,
    p: &ToolConfig,
    q0: Vec<f64>,
    out: GraspOutcome,
) -> Result<GraspTrial, ToolUseError> {
    let outline = tool
        .outline(p)
        .into_iter()
        .map(|v| placement.point_to_root(v).to_array())
        .collect();
    let q_ok = out.q.iter().all(|v| v.is_finite());
    let hand = if q_ok {
        judge_posture(arm, placement, tool, p, &out.q)?
    } else {
        HandOnTool {
            position: [f64::NAN; 3],
            axis: [f64::NAN; 3],
            position_cm: f64::INFINITY,
            axis_deg: 90.0,
            thumb_allowed: false,
            family: None,
        }
    };
    let target_pos = out.grasp_root.position;
    let target_axis = out.grasp_root.axis.normalize_or_zero();
    let oracle_q = if target_pos.is_finite() && target_axis != DVec3::ZERO {
        let target = IkTarget {
            position: target_pos,
            orientation: Orientation::Axis {
                tip_axis: arm.hand().grasp_axis,
                target: target_axis,
            },
        };
        let sol = icub_kinematics::solve(arm.chain(), &target, &q0, oracle_solver)?;
        let reached = sol.position_error_m <= cfg.oracle.position_tolerance_m
            && sol.orientation_error_rad <= cfg.oracle.axis_tolerance_rad;
        Some((reached, sol.q))
    } else {
        None
    };
    let oracle = match oracle_q {
        Some((reached, q)) => OracleReach {
            reached,
            hand: judge_posture(arm, placement, tool, p, &q)?,
            q,
        },
        None => OracleReach {
            reached: false,
            hand: judge_posture(arm, placement, tool, p, &q0)?,
            q: q0.clone(),
        },
    };
    let success = cfg.rule().accepts(&hand);
    let mut target = [0.0; 6];
    target[..3].copy_from_slice(&target_pos.to_array());
    target[3..].copy_from_slice(&target_axis.to_array());
    Ok(GraspTrial {
        tool_pose: p.to_array(),
        q0,
        q: out.q,
        stick: outline,
        position_cm: hand.position_cm,
        axis_deg: hand.axis_deg,
        hand,
        success,
        target,
        steps: out.steps,
        converged: out.converged,
        diverged: out.diverged,
        refinement: out.refinement,
        oracle,
    })
}

/// The numbers of a set of trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspTrialSummary {
    /// Trials run.
    pub n_trials: usize,
    /// Trials whose final grasp the oracle could not reach.
    pub oracle_unreachable: usize,
    /// Share of trials the oracle reached.
    pub oracle_reach_rate: f64,
    /// Share of the oracle-reachable trials that succeeded (within the tolerances): the
    /// headline number.
    pub success_rate: f64,
    /// Share of all trials that succeeded.
    pub success_rate_all: f64,
    /// Median hand distance to the tool over all trials (cm).
    pub median_position_cm: f64,
    /// Mean hand distance to the tool over all trials (cm).
    pub mean_position_cm: f64,
    /// 90th percentile of the hand distance (cm).
    pub p90_position_cm: f64,
    /// Mean grasp-axis angle to the tool (deg).
    pub mean_axis_deg: f64,
    /// Median grasp-axis angle (deg).
    pub median_axis_deg: f64,
    /// Share of trials whose thumb direction the morphology allows where the hand is.
    pub thumb_allowed_rate: f64,
    /// Share of trials in which both nets converged.
    pub converged_rate: f64,
    /// Median steps of Eq. 7-8.
    pub median_steps: f64,
    /// The oracle's median hand distance to the tool over the trials it reached (cm).
    pub oracle_median_position_cm: f64,
    /// Mean over the oracle-reachable trials of (model error - oracle error) (cm): the gap to
    /// the oracle.
    pub gap_to_oracle_cm: f64,
    /// Share of the trials with a fine IK stage whose fine run was kept (within its trust
    /// radius); `None` (null) if no trial ran one.
    #[serde(default)]
    pub refinement_kept_rate: Option<f64>,
}

/// The median: the middle value, or the mean of the two middle ones for an even count, in
/// the total order of `f64::total_cmp` (infinities at the ends, NaN after +inf, so a NaN
/// counts as a large value); NaN for none. Every median of the workspace's results is this
/// one; filter the values first to leave some out.
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The q-quantile (linear interpolation between order statistics); NaN for none.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    if lo == hi {
        v[lo]
    } else {
        v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
    }
}

fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        f64::NAN
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

impl GraspTrialSummary {
    /// Summarises `trials`.
    pub fn of(trials: &[GraspTrial]) -> Self {
        let n = trials.len().max(1) as f64;
        let share =
            |f: &dyn Fn(&GraspTrial) -> bool| trials.iter().filter(|t| f(t)).count() as f64 / n;
        let reachable: Vec<&GraspTrial> = trials.iter().filter(|t| t.oracle.reached).collect();
        let pos: Vec<f64> = trials.iter().map(|t| t.position_cm).collect();
        let axis: Vec<f64> = trials.iter().map(|t| t.axis_deg).collect();
        Self {
            n_trials: trials.len(),
            oracle_unreachable: trials.len() - reachable.len(),
            oracle_reach_rate: reachable.len() as f64 / n,
            success_rate: if reachable.is_empty() {
                f64::NAN
            } else {
                reachable.iter().filter(|t| t.success).count() as f64 / reachable.len() as f64
            },
            success_rate_all: share(&|t| t.success),
            median_position_cm: median(&pos),
            mean_position_cm: mean(&pos),
            p90_position_cm: quantile(&pos, 0.9),
            mean_axis_deg: mean(&axis),
            median_axis_deg: median(&axis),
            thumb_allowed_rate: share(&|t| t.hand.thumb_allowed),
            converged_rate: share(&|t| t.converged),
            median_steps: median(&trials.iter().map(|t| t.steps as f64).collect::<Vec<_>>()),
            oracle_median_position_cm: median(
                &reachable
                    .iter()
                    .map(|t| t.oracle.hand.position_cm)
                    .collect::<Vec<_>>(),
            ),
            gap_to_oracle_cm: mean(
                &reachable
                    .iter()
                    .map(|t| t.position_cm - t.oracle.hand.position_cm)
                    .collect::<Vec<_>>(),
            ),
            refinement_kept_rate: {
                let refined: Vec<bool> = trials
                    .iter()
                    .filter_map(|t| t.refinement.map(|r| r.kept))
                    .collect();
                (!refined.is_empty())
                    .then(|| refined.iter().filter(|k| **k).count() as f64 / refined.len() as f64)
            },
        }
    }
}
