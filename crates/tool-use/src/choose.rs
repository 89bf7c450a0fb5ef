//! Choices the pipeline makes for an arm whose file names no placement or no rest posture:
//! where the tool goes ([`choose_placement`]) and where the arm rests
//! ([`choose_rest_posture`]). Both ask the ground-truth solver, never a network, and both
//! return the numbers that made the choice, for the report.
//!
//! The placement rule: candidate tool centres are hand positions of random postures in front
//! of the arm (positive along the body's front), each tried with the tool's x axis at four
//! yaws about the body's up (0, 45, 90 and 135 deg from the body's right), lying level (tool z
//! up) and standing facing the arm (tool z toward the body; not at 90 deg, where the tool's x
//! would point along the front). A candidate's score is the share
//! of grasps, drawn as the training data draw them (tool poses uniform in the tool-pose range,
//! one valid grasp each, thumb included), that the solver reaches within 1 mm and 1 deg. A
//! first pass scores every candidate on a few grasps, a second the best few on more; the
//! highest second-pass score wins, ties going to the earlier candidate (the order is the
//! draw's, so the choice is deterministic).
//!
//! The rest-posture rule: a ready pose near the tool, the hand `retreat_m` back from the
//! placed tool's grasp nearest to its centre (toward the body, against its front) with the
//! grasp axis already along the tool there; the first of the retreats the solver reaches.

use glam::{DQuat, DVec3};
use icub_kinematics::{IkTarget, Orientation, Priority, SolverConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use stick_tool::{Grasp, Tool, ToolConfig, ToolConfigRange};

use crate::{ArmDescription, BodyFrame, Placement, ToolUseError};

/// How [`choose_placement`] scans.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacementScanConfig {
    /// Candidate tool centres (hand positions of random postures in front of the arm); 24.
    pub n_centres: usize,
    /// Grasps per candidate in the first pass; 12.
    pub first_pass_grasps: usize,
    /// Candidates kept for the second pass; 6.
    pub second_pass_candidates: usize,
    /// Grasps per candidate in the second pass; 60.
    pub second_pass_grasps: usize,
    /// A grasp counts as reached within this distance (m); 1 mm, the data's tolerance.
    pub position_tolerance_m: f64,
    /// ... and this axis angle (rad); 1 deg.
    pub axis_tolerance_rad: f64,
    /// The solver (weighted; the arm's constraints are added); 8 restarts.
    pub solver: SolverConfig,
    /// Candidates whose second-pass share is within this of the best compete on the spread
    /// of their postures (the most compact wins: the IK ELM learns it more easily); 0.05.
    pub score_margin: f64,
    /// Seed of the centres and grasps; 5.
    pub seed: u64,
}

impl PlacementScanConfig {
    /// The values of the field docs.
    pub fn standard() -> Self {
        Self {
            n_centres: 24,
            first_pass_grasps: 12,
            second_pass_candidates: 6,
            second_pass_grasps: 60,
            position_tolerance_m: 1e-3,
            axis_tolerance_rad: 1f64.to_radians(),
            solver: SolverConfig {
                priority: Priority::Weighted,
                max_restarts: 8,
                ..SolverConfig::default()
            },
            score_margin: 0.05,
            seed: 5,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field (`prefix.field`).
    pub fn validate(&self, prefix: &str, dof: usize) -> Result<(), ToolUseError> {
        let field = |f: &str| format!("{prefix}.{f}");
        for (f, v) in [
            ("n_centres", self.n_centres),
            ("first_pass_grasps", self.first_pass_grasps),
            ("second_pass_candidates", self.second_pass_candidates),
            ("second_pass_grasps", self.second_pass_grasps),
        ] {
            if v == 0 || v > 10_000 {
                return Err(ToolUseError::config(
                    field(f),
                    format!("must lie in 1..=10000, got {v}"),
                ));
            }
        }
        for (f, v, max) in [
            ("position_tolerance_m", self.position_tolerance_m, 0.05),
            ("axis_tolerance_rad", self.axis_tolerance_rad, 0.5),
            ("score_margin", self.score_margin, 1.0),
        ] {
            if !(v.is_finite() && v >= 0.0 && v <= max) || (v == 0.0 && f != "score_margin") {
                return Err(ToolUseError::config(
                    field(f),
                    format!("must be finite, > 0 and at most {max}, got {v}"),
                ));
            }
        }
        self.solver
            .validate(dof)
            .map_err(|e| ToolUseError::config(field("solver"), e.to_string()))
    }
}

/// One scanned placement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacementCandidate {
    /// The placement.
    pub placement: Placement,
    /// Its name: `centre <i>, yaw <deg>, level|facing`.
    pub name: String,
    /// Share of the first pass's grasps reached.
    pub first_pass_score: f64,
    /// The first pass's reached postures' spread (as `posture_spread_rad`).
    pub first_pass_spread_rad: f64,
    /// Share of the second pass's grasps reached (`None`: not in the second pass).
    pub second_pass_score: Option<f64>,
    /// The second pass's reached postures' spread: the sum over joints of their standard
    /// deviation (rad; `None`: not in the second pass).
    pub posture_spread_rad: Option<f64>,
}

/// What [`choose_placement`] chose, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacementChoice {
    /// The chosen placement.
    pub placement: Placement,
    /// Its candidate's name.
    pub name: String,
    /// Its second-pass score (share of grasps the solver reached).
    pub score: f64,
    /// The rule, in words.
    pub rule: String,
    /// Every candidate, in scan order.
    pub candidates: Vec<PlacementCandidate>,
    /// The second pass's candidates (indices into `candidates`) by the rule, best first.
    pub ranking: Vec<usize>,
}

/// The body frame of `arm`, or z up and +x in front where the arm file gives none.
pub fn body_or_default(arm: &ArmDescription) -> BodyFrame {
    arm.body_frame().unwrap_or(BodyFrame {
        up: DVec3::Z,
        front: DVec3::X,
    })
}

/// How well the solver reaches `grasps` (tool pose, grasp in the nominal tool frame) with the
/// tool placed by `placement`, each solved from every family's typical posture: the share
/// reached, and the spread of the reached postures (the sum over joints of their standard
/// deviation, rad).
fn score(
    arm: &ArmDescription,
    placement: &Placement,
    grasps: &[(ToolConfig, Grasp)],
    cfg: &PlacementScanConfig,
) -> Result<(f64, f64), ToolUseError> {
    let solver = arm.solver_config(&cfg.solver);
    let mut postures: Vec<Vec<f64>> = Vec::new();
    for (_, g) in grasps {
        let root = placement.grasp_to_root(g);
        let target = IkTarget {
            position: root.position,
            orientation: Orientation::Axis {
                tip_axis: arm.hand().grasp_axis,
                target: root.axis,
            },
        };
        for f in 0..arm.families().n_families() {
            let sol = icub_kinematics::solve(arm.chain(), &target, arm.family_posture(f), &solver)?;
            if sol.position_error_m <= cfg.position_tolerance_m
                && sol.orientation_error_rad <= cfg.axis_tolerance_rad
            {
                postures.push(sol.q);
                break;
            }
        }
    }
    let n = postures.len();
    let spread = if n == 0 {
        f64::INFINITY
    } else {
        (0..arm.dof())
            .map(|j| {
                let mean = postures.iter().map(|q| q[j]).sum::<f64>() / n as f64;
                (postures.iter().map(|q| (q[j] - mean).powi(2)).sum::<f64>() / n as f64).sqrt()
            })
            .sum()
    };
    Ok((n as f64 / grasps.len().max(1) as f64, spread))
}

/// Chooses where `tool` goes for `arm` by the module's rule, with tool poses drawn from
/// `range` (the training range). Deterministic: candidates are scored in parallel, each a pure
/// function of its inputs.
///
/// # Errors
/// [`ToolUseError::Config`] for a bad `cfg`; [`ToolUseError::Generation`] if no candidate
/// reaches any grasp (the tool does not fit the arm's workspace); the solver's errors.
pub fn choose_placement<T: Tool + Sync>(
    arm: &ArmDescription,
    tool: &T,
    range: &ToolConfigRange,
    cfg: &PlacementScanConfig,
) -> Result<PlacementChoice, ToolUseError> {
    cfg.validate("placement_scan", arm.dof())?;
    let body = body_or_default(arm);
    let (up, front) = (body.up, body.front);
    let right = front.cross(up);
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    // Hand positions of random postures in front of the arm's base.
    let mut centres = Vec::with_capacity(cfg.n_centres);
    for _ in 0..200 * cfg.n_centres {
        if centres.len() == cfg.n_centres {
            break;
        }
        let q = arm.random_posture(&mut rng, 1000)?;
        let (g, _) = arm.grasp_of(&q)?;
        if g.position.dot(front) > 0.0 {
            centres.push(g.position);
        }
    }
    if centres.is_empty() {
        return Err(ToolUseError::Generation {
            what: format!("a placement for `{}`", arm.name()),
            reason: "no random posture puts the hand in front of the base (body_frame.front)"
                .into(),
        });
    }
    let mut candidates = Vec::new();
    for (i, c) in centres.iter().enumerate() {
        for yaw_deg in [0.0f64, 45.0, 90.0, 135.0] {
            let x = DQuat::from_axis_angle(up, yaw_deg.to_radians()) * right;
            for (kind, z) in [("level", up), ("facing", -front)] {
                // Facing: tool z toward the body (none where x is along the front).
                if let Ok(p) = Placement::through(*c, x, z) {
                    candidates.push((format!("centre {i}, yaw {yaw_deg} deg, {kind}"), p));
                }
            }
        }
    }
    let draw = |n: usize, stream: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
        rng.set_stream(stream);
        stick_tool::sample_dataset(tool, range, n, &mut rng)
    };
    let first = draw(cfg.first_pass_grasps, 1);
    let second = draw(cfg.second_pass_grasps, 2);
    let first_pass: Vec<(f64, f64)> = candidates
        .par_iter()
        .map(|(_, p)| score(arm, p, &first, cfg))
        .collect::<Result<_, _>>()?;
    let first_scores: Vec<f64> = first_pass.iter().map(|s| s.0).collect();
    let first_top = first_scores.iter().copied().fold(0.0, f64::max);
    // Those within the margin of the best share first, the most compact first among them, then
    // the rest by share; ties keep scan order (a stable sort).
    let near_top = |i: usize| first_scores[i] + cfg.score_margin >= first_top;
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| {
        near_top(b).cmp(&near_top(a)).then(if near_top(a) {
            first_pass[a].1.total_cmp(&first_pass[b].1)
        } else {
            first_scores[b].total_cmp(&first_scores[a])
        })
    });
    let kept: Vec<usize> = order
        .into_iter()
        .take(cfg.second_pass_candidates)
        .filter(|&i| first_scores[i] > 0.0)
        .collect();
    if kept.is_empty() {
        return Err(ToolUseError::Generation {
            what: format!("a placement for `{}`", arm.name()),
            reason: format!(
                "none of {} candidate placements lets the solver reach a grasp of the tool",
                candidates.len()
            ),
        });
    }
    let second: Vec<(f64, f64)> = kept
        .par_iter()
        .map(|&i| score(arm, &candidates[i].1, &second, cfg))
        .collect::<Result<_, _>>()?;
    let second_scores: Vec<f64> = second.iter().map(|s| s.0).collect();
    // Those within `score_margin` of the best share first, the most compact first among
    // them, then the rest by share; ties keep scan order (a stable sort).
    let top = second_scores.iter().copied().fold(0.0, f64::max);
    let near = |k: usize| second_scores[k] + cfg.score_margin >= top;
    let mut ranked: Vec<usize> = (0..kept.len()).collect();
    ranked.sort_by(|&a, &b| {
        near(b).cmp(&near(a)).then(if near(a) {
            second[a].1.total_cmp(&second[b].1)
        } else {
            second_scores[b].total_cmp(&second_scores[a])
        })
    });
    let best = ranked[0];
    let records = candidates
        .iter()
        .enumerate()
        .map(|(i, (name, p))| PlacementCandidate {
            placement: *p,
            name: name.clone(),
            first_pass_score: first_scores[i],
            first_pass_spread_rad: first_pass[i].1,
            second_pass_score: kept.iter().position(|&k| k == i).map(|k| second_scores[k]),
            posture_spread_rad: kept.iter().position(|&k| k == i).map(|k| second[k].1),
        })
        .collect();
    let (name, placement) = candidates[kept[best]].clone();
    Ok(PlacementChoice {
        placement,
        name,
        score: second_scores[best],
        rule: format!(
            "of {} candidates ({} hand positions of random postures in front of the base, 4 yaws, \
             level or facing), among those whose grasps the solver reaches within {} of the most \
             often, the one with the most compact postures: {} of {} grasps drawn from the \
             tool-pose range reached ({} mm, {} deg), a spread of {:.2} rad",
            candidates.len(),
            centres.len(),
            cfg.score_margin,
            (second_scores[best] * cfg.second_pass_grasps as f64).round(),
            cfg.second_pass_grasps,
            1e3 * cfg.position_tolerance_m,
            cfg.axis_tolerance_rad.to_degrees(),
            second[best].1
        ),
        candidates: records,
        ranking: ranked.iter().map(|&k| kept[k]).collect(),
    })
}

/// What [`choose_rest_posture`] chose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RestChoice {
    /// The rest posture (rad, chain order).
    pub q: Vec<f64>,
    /// How far back from the tool the hand rests (m).
    pub retreat_m: f64,
    /// The hand's target (root frame): position (m) and grasp axis.
    pub target: [f64; 6],
    /// The rule, in words.
    pub rule: String,
}

/// Chooses a rest posture for `arm` with `tool` placed by `placement`, by the module's rule:
/// retreats of 0.10, 0.05 and 0 m are tried in turn.
///
/// # Errors
/// [`ToolUseError::Generation`] if the solver reaches none of them; the solver's errors.
pub fn choose_rest_posture<T: Tool>(
    arm: &ArmDescription,
    tool: &T,
    placement: &Placement,
) -> Result<RestChoice, ToolUseError> {
    let body = body_or_default(arm);
    let nominal = ToolConfig::new(DVec3::ZERO, DVec3::ZERO);
    // The valid grasp nearest to the tool frame's origin, its axis nearest to the placed
    // tool's x.
    let g = tool.nearest_grasp(&nominal, &Grasp::new(DVec3::ZERO, DVec3::X));
    let root = placement.grasp_to_root(&g);
    let axis = root.axis.normalize();
    let solver = arm.solver_config(&SolverConfig {
        priority: Priority::Weighted,
        max_restarts: 30,
        ..SolverConfig::default()
    });
    for retreat_m in [0.10, 0.05, 0.0] {
        let position = root.position - retreat_m * body.front;
        let target = IkTarget {
            position,
            orientation: Orientation::Axis {
                tip_axis: arm.hand().grasp_axis,
                target: axis,
            },
        };
        let sol = icub_kinematics::solve(arm.chain(), &target, arm.family_posture(0), &solver)?;
        if sol.position_error_m <= 1e-3 && sol.orientation_error_rad <= 1f64.to_radians() {
            return Ok(RestChoice {
                q: sol.q,
                retreat_m,
                target: [position.x, position.y, position.z, axis.x, axis.y, axis.z],
                rule: format!(
                    "the hand {retreat_m} m back (against the body's front) from the tool's grasp \
                     nearest its centre, the grasp axis along the tool there (the first of \
                     0.10, 0.05, 0 m the solver reaches)"
                ),
            });
        }
    }
    Err(ToolUseError::Generation {
        what: format!("a rest posture for `{}`", arm.name()),
        reason: "the solver reaches no hand pose near the placed tool: give `rest_posture_deg`"
            .into(),
    })
}

/// The centre of every wide joint's one-turn window (`ArmSpec::turn_centres_rad`) for the
/// grasps `cfg` draws of `tool` placed by `placement`: `n_draws` grasps are solved as the data
/// solve them, and each joint marked in `wide` gets its window's boundary in the middle of the
/// widest gap between the angles of the reached postures (on the circle), its centre half a
/// turn from there, taken as the representative nearest the rest posture. Two postures that
/// differ only in the thumb's direction (a half turn of the hand) then both lie inside the
/// window, a quarter turn from its ends, instead of one of them on the boundary. Of the
/// centre's representatives a whole turn apart, the one whose window lies inside the joint's
/// limits in `urdf_limits` (the URDF's, before narrowing) is taken, the one nearest the rest
/// posture where several do. Other joints, and a wide joint with fewer than two reached
/// postures, keep the rest posture's angle.
///
/// # Errors
/// The solver's errors; [`ToolUseError::Config`] for a bad `cfg` or `wide` of the wrong length.
pub fn choose_turn_centres<T: Tool + Sync>(
    arm: &ArmDescription,
    tool: &T,
    placement: &Placement,
    cfg: &crate::data::GraspDataConfig,
    wide: &[bool],
    urdf_limits: &[icub_kinematics::JointLimits],
    n_draws: usize,
) -> Result<Vec<f64>, ToolUseError> {
    use std::f64::consts::{PI, TAU};
    cfg.validate("data", arm.dof())?;
    if wide.len() != arm.dof() || urdf_limits.len() != arm.dof() {
        return Err(ToolUseError::config(
            "wide",
            format!(
                "needs {} entries and limits, got {} and {}",
                arm.dof(),
                wide.len(),
                urdf_limits.len()
            ),
        ));
    }
    let solvers = crate::data::family_solvers(arm, cfg);
    // A stream of its own, after the data's 0..N and the whole tool's.
    let postures: Vec<Vec<f64>> = (0..n_draws)
        .into_par_iter()
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
            rng.set_stream(TURN_CENTRE_STREAM + i as u64);
            let p = cfg.tool_range.sample(&mut rng);
            let g = tool.sample_grasp(&p, &mut rng);
            let family = rand::RngExt::random_range(&mut rng, 0..solvers.len());
            crate::data::solve_draw(arm, placement, cfg, &solvers[family], p, g, family)
                .map(|d| d.sample.map(|s| s.q))
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
        .collect();
    let rest = arm.rest_posture();
    Ok((0..arm.dof())
        .map(|j| {
            if !wide[j] || postures.len() < 2 {
                return rest[j];
            }
            let mut a: Vec<f64> = postures.iter().map(|q| q[j].rem_euclid(TAU)).collect();
            a.sort_by(f64::total_cmp);
            let (mut gap, mut boundary) = (
                a[0] + TAU - a[a.len() - 1],
                0.5 * (a[0] + TAU + a[a.len() - 1]),
            );
            for w in a.windows(2) {
                if w[1] - w[0] > gap {
                    gap = w[1] - w[0];
                    boundary = 0.5 * (w[0] + w[1]);
                }
            }
            let centre = boundary + PI;
            let near_rest = centre + ((rest[j] - centre) / TAU).round() * TAU;
            // The representatives whose window fits the URDF's limits, the one nearest the
            // rest posture (closed form: a continuous joint's infinite limits fit any).
            let l = urdf_limits[j];
            let (lo, hi) = (l.lower + PI, l.upper - PI);
            if lo.is_finite() && hi.is_finite() && lo <= hi {
                if (lo..=hi).contains(&near_rest) {
                    return near_rest;
                }
                let first = centre + ((lo - centre) / TAU).ceil() * TAU;
                let last = centre + ((hi - centre) / TAU).floor() * TAU;
                if first <= hi {
                    return if (first - rest[j]).abs() <= (last - rest[j]).abs() {
                        first
                    } else {
                        last
                    };
                }
            }
            near_rest
        })
        .collect())
}

/// The ChaCha8 streams of [`choose_turn_centres`] start here.
pub const TURN_CENTRE_STREAM: u64 = 1 << 41;
