//! Training data for the coupled model, drawn from what the tool asks for and checked by the
//! arm's ground-truth solver.
//!
//! Each sample draws a tool pose p from the tool-pose range, a valid grasp from the tool (a
//! point and a thumb direction its morphology allows there, [`Tool::sample_grasp`]) and one of
//! the arm's solution families. The cartesian solver then looks for a posture that puts the
//! hand on the grasp point with its grasp axis along the grasp direction (the roll about it is
//! free), starting from the family's typical posture and pulled toward it in the null space, so
//! that neighbouring grasps get neighbouring postures. A draw is kept only if the solver
//! reaches the grasp within the tolerances *and* the posture is of the drawn family (a restart
//! that jumps to another branch is rejected, and counted). Every kept sample is both
//!
//! - a D1 sample (p, e) for the tool ELM (paper Sect. 3.2: "a set of tool configurations and a
//!   set of corresponding end effector configurations when grasping the tool"; its grasps are
//!   ones the arm can make), and
//! - a D2 sample (e = FK(q), q) for the IK ELM (Sect. 4.2), with the reached pose recorded.
//!
//! Sample `i` uses ChaCha8 stream `i` of the seed, so the data do not depend on the thread
//! count.

use glam::DVec3;
use icub_kinematics::{IkTarget, Orientation, Priority, SolverConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stick_tool::{Grasp, Tool, ToolConfig, ToolConfigRange};

use crate::{ArmDescription, Placement, ToolUseError};

/// How the grasp data are drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspDataConfig {
    /// Samples (N_tool = N_robot; the paper's is 1000 each).
    pub n_samples: usize,
    /// Seed of the generator (sample i on stream i).
    pub seed: u64,
    /// The tool-pose range p is drawn from (uniform).
    pub tool_range: ToolConfigRange,
    /// A draw is kept when the hand is this close to the grasp point (m).
    pub position_tolerance_m: f64,
    /// ... and its grasp axis this close to the grasp direction (rad).
    pub axis_tolerance_rad: f64,
    /// Gain of the null-space pull toward the family's typical posture (0..=1).
    pub rest_gain: f64,
    /// Draws per sample before generation fails.
    pub max_draws_per_sample: usize,
    /// The solver (its mode is set to weighted; the arm's constraints and the rest posture are
    /// added).
    pub solver: SolverConfig,
}

impl GraspDataConfig {
    /// 1000 samples, the given range, 1 mm and 1 degree, rest gain 0.05, 200 draws per sample,
    /// the weighted solver with 3 restarts.
    pub fn standard(tool_range: ToolConfigRange, seed: u64) -> Self {
        Self {
            n_samples: 1000,
            seed,
            tool_range,
            position_tolerance_m: 1e-3,
            axis_tolerance_rad: 1f64.to_radians(),
            rest_gain: 0.05,
            max_draws_per_sample: 200,
            solver: SolverConfig {
                max_restarts: 3,
                ..SolverConfig::default()
            },
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field (`prefix.field`).
    pub fn validate(&self, prefix: &str, dof: usize) -> Result<(), ToolUseError> {
        let field = |f: &str| format!("{prefix}.{f}");
        if self.n_samples == 0 {
            return Err(ToolUseError::config(
                field("n_samples"),
                "must be at least 1",
            ));
        }
        if self.max_draws_per_sample == 0 {
            return Err(ToolUseError::config(
                field("max_draws_per_sample"),
                "must be at least 1",
            ));
        }
        crate::trials::check_tool_range(&field("tool_range"), &self.tool_range)?;
        for (f, v) in [
            ("position_tolerance_m", self.position_tolerance_m),
            ("axis_tolerance_rad", self.axis_tolerance_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ToolUseError::config(
                    field(f),
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        if !(self.rest_gain.is_finite() && (0.0..=1.0).contains(&self.rest_gain)) {
            return Err(ToolUseError::config(
                field("rest_gain"),
                "must lie in [0, 1]",
            ));
        }
        self.solver
            .validate(dof)
            .map_err(|e| ToolUseError::config(field("solver"), e.to_string()))
    }
}

/// One kept draw: a D1 and a D2 sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspSample {
    /// The tool pose p.
    pub tool_pose: ToolConfig,
    /// The grasp the tool asked for, nominal tool frame (exactly on the tool).
    pub grasp: Grasp,
    /// The hand position FK(q), root frame (m).
    pub position: DVec3,
    /// The hand's unit grasp axis FK(q), root frame.
    pub axis: DVec3,
    /// The posture (rad), chain order.
    pub q: Vec<f64>,
    /// The posture's solution family (index into the arm's family names).
    pub family: usize,
}

impl GraspSample {
    /// The tool ELM's training input p as six numbers.
    pub fn p(&self) -> Vec<f64> {
        self.tool_pose.to_array().to_vec()
    }

    /// The tool ELM's training state e (nominal tool frame).
    pub fn e_tool(&self) -> Vec<f64> {
        self.grasp.to_array().to_vec()
    }

    /// The IK ELM's training input e = FK(q) (root frame).
    pub fn e_root(&self) -> Vec<f64> {
        let (p, d) = (self.position, self.axis);
        vec![p.x, p.y, p.z, d.x, d.y, d.z]
    }
}

/// How the draws went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraspDataStats {
    /// Draws made.
    pub draws: usize,
    /// Draws whose grasp the solver reached within the tolerances.
    pub reached: usize,
    /// Reached draws rejected because the posture was of another family than drawn.
    pub other_family: usize,
    /// Kept samples per family.
    pub kept_by_family: Vec<usize>,
    /// `kept / draws`.
    pub acceptance_rate: f64,
}

/// One draw's outcome: whether the solver reached the grasp, and the sample if it was also in
/// the drawn family.
pub(crate) struct Draw {
    pub(crate) reached: bool,
    pub(crate) sample: Option<GraspSample>,
}

fn one_draw<T: Tool>(
    arm: &ArmDescription,
    tool: &T,
    placement: &Placement,
    cfg: &GraspDataConfig,
    solvers: &[SolverConfig],
    rng: &mut ChaCha8Rng,
) -> Result<Draw, ToolUseError> {
    let tool_pose = cfg.tool_range.sample(rng);
    let grasp = tool.sample_grasp(&tool_pose, rng);
    let family = rng.random_range(0..solvers.len());
    solve_draw(
        arm,
        placement,
        cfg,
        &solvers[family],
        tool_pose,
        grasp,
        family,
    )
}

/// Solves for one drawn grasp (nominal tool frame) in the drawn family from the family's
/// typical posture; a sample only if the solver reaches it within the tolerances in that
/// family.
pub(crate) fn solve_draw(
    arm: &ArmDescription,
    placement: &Placement,
    cfg: &GraspDataConfig,
    solver: &SolverConfig,
    tool_pose: ToolConfig,
    grasp: Grasp,
    family: usize,
) -> Result<Draw, ToolUseError> {
    let root = placement.grasp_to_root(&grasp);
    let target = IkTarget {
        position: root.position,
        orientation: Orientation::Axis {
            tip_axis: arm.hand().grasp_axis,
            target: root.axis,
        },
    };
    let sol = icub_kinematics::solve(arm.chain(), &target, arm.family_posture(family), solver)?;
    let reached = sol.position_error_m <= cfg.position_tolerance_m
        && sol.orientation_error_rad <= cfg.axis_tolerance_rad;
    if !reached {
        return Ok(Draw {
            reached,
            sample: None,
        });
    }
    let (hand, pose) = arm.grasp_of(&sol.q)?;
    let sample = (arm.families().classify(&pose, &sol.q) == Some(family)).then(|| GraspSample {
        tool_pose,
        grasp,
        position: hand.position,
        axis: hand.axis.normalize(),
        q: sol.q.clone(),
        family,
    });
    Ok(Draw { reached, sample })
}

/// The solver of each family: weighted, the arm's constraints, pulled toward the family's
/// typical posture with `cfg.rest_gain`.
pub(crate) fn family_solvers(arm: &ArmDescription, cfg: &GraspDataConfig) -> Vec<SolverConfig> {
    let base = SolverConfig {
        priority: Priority::Weighted,
        ..arm.solver_config(&cfg.solver)
    };
    (0..arm.families().n_families())
        .map(|f| {
            if cfg.rest_gain > 0.0 {
                base.clone()
                    .with_rest_posture(arm.family_posture(f).to_vec(), cfg.rest_gain)
            } else {
                base.clone()
            }
        })
        .collect()
}

/// Generates the grasp data (in parallel; sample `i` on stream `i` of `cfg.seed`).
///
/// # Errors
/// [`ToolUseError::Config`] for a bad config or placement, [`ToolUseError::Generation`] if a
/// sample finds no acceptable draw (the tool is out of the arm's reach), a kinematics error of
/// the solver.
pub fn generate<T: Tool + Sync>(
    arm: &ArmDescription,
    tool: &T,
    placement: &Placement,
    cfg: &GraspDataConfig,
) -> Result<(Vec<GraspSample>, GraspDataStats), ToolUseError> {
    cfg.validate("grasp_data", arm.dof())?;
    placement.validate("placement")?;
    let solvers = family_solvers(arm, cfg);
    let per_sample: Vec<Result<(GraspSample, usize, usize, usize), ToolUseError>> = (0..cfg
        .n_samples)
        .into_par_iter()
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
            rng.set_stream(i as u64);
            let (mut draws, mut reached, mut other) = (0, 0, 0);
            for _ in 0..cfg.max_draws_per_sample {
                let d = one_draw(arm, tool, placement, cfg, &solvers, &mut rng)?;
                draws += 1;
                reached += usize::from(d.reached);
                match d.sample {
                    Some(s) => return Ok((s, draws, reached, other)),
                    None => other += usize::from(d.reached),
                }
            }
            Err(ToolUseError::Generation {
                what: format!("grasp sample {i} (seed {})", cfg.seed),
                reason: format!(
                    "no grasp of {} draws was reached by the arm `{}`: is the tool within its reach?",
                    cfg.max_draws_per_sample,
                    arm.name()
                ),
            })
        })
        .collect();
    let mut stats = GraspDataStats {
        kept_by_family: vec![0; arm.families().n_families()],
        ..GraspDataStats::default()
    };
    let mut samples = Vec::with_capacity(cfg.n_samples);
    for r in per_sample {
        let (s, draws, reached, other) = r?;
        stats.draws += draws;
        stats.reached += reached;
        stats.other_family += other;
        stats.kept_by_family[s.family] += 1;
        samples.push(s);
    }
    stats.acceptance_rate = samples.len() as f64 / stats.draws as f64;
    Ok((samples, stats))
}
