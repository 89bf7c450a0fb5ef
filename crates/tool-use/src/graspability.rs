//! Where an arm can grasp a stick: along a placed stick line, for each thumb direction, whether
//! the cartesian solver finds a posture that puts the hand on the point with its grasp axis
//! along the stick (the roll about the axis is free), within the joint limits and constraints.
//!
//! A solver miss does not prove a grasp impossible (the solver is local, with random
//! restarts), so every span here is a lower bound of what the arm can do.

use glam::DVec3;
use icub_kinematics::{IkTarget, Orientation, Priority, SolverConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::{ArmDescription, ToolUseError};

pub mod stick;

/// How a line is scanned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "GraspabilityConfig::standard", deny_unknown_fields)]
pub struct GraspabilityConfig {
    /// Coordinates along the line, from `t_min_m` to `t_max_m` (m) ...
    pub t_min_m: f64,
    /// ... to this one (m) ...
    pub t_max_m: f64,
    /// ... in steps of this (m).
    pub t_step_m: f64,
    /// A grasp counts as made when the hand is this close to the point (m); 1 mm.
    pub position_tolerance_m: f64,
    /// ... and its grasp axis this close to the stick direction (rad); 1 degree.
    pub axis_tolerance_rad: f64,
    /// The solver (weighted mode, many restarts; the arm's constraints are added).
    pub solver: SolverConfig,
}

impl GraspabilityConfig {
    /// t from -0.35 to 0.35 m in 2.5 cm steps, 1 mm and 1 degree, the weighted solver with 60
    /// restarts (as the measurements in `docs/frames.md`).
    pub fn standard() -> Self {
        Self {
            t_min_m: -0.35,
            t_max_m: 0.35,
            t_step_m: 0.025,
            position_tolerance_m: 1e-3,
            axis_tolerance_rad: 1f64.to_radians(),
            solver: SolverConfig {
                priority: Priority::Weighted,
                max_restarts: 60,
                ..SolverConfig::default()
            },
        }
    }

    /// The scanned coordinates.
    pub fn coordinates(&self) -> Vec<f64> {
        let n = ((self.t_max_m - self.t_min_m) / self.t_step_m + 1e-9).floor() as usize + 1;
        (0..n)
            .map(|i| self.t_min_m + i as f64 * self.t_step_m)
            .collect()
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, dof: usize) -> Result<(), ToolUseError> {
        if !(self.t_min_m.is_finite() && self.t_max_m.is_finite() && self.t_min_m <= self.t_max_m) {
            return Err(ToolUseError::config(
                "t_min_m",
                "need finite t_min_m <= t_max_m",
            ));
        }
        for (f, v) in [
            ("t_step_m", self.t_step_m),
            ("position_tolerance_m", self.position_tolerance_m),
            ("axis_tolerance_rad", self.axis_tolerance_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ToolUseError::config(
                    f,
                    format!("must be finite and > 0, got {v}"),
                ));
            }
        }
        self.solver
            .validate(dof)
            .map_err(|e| ToolUseError::config("solver", e.to_string()))
    }
}

/// What the solver found for one point and one thumb direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointReach {
    /// A posture within both tolerances was found.
    pub reached: bool,
    /// Per family of the arm: a posture of that family within both tolerances was found.
    pub families: Vec<bool>,
    /// Smallest position error found (m).
    pub position_error_m: f64,
    /// Grasp-axis error of that posture (rad).
    pub axis_error_rad: f64,
}

/// A scanned line: for every coordinate, both thumb directions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineScan {
    /// The line's centre (root frame, m).
    pub centre_m: DVec3,
    /// The line's unit direction (root frame), the stick's "right" direction.
    pub axis: DVec3,
    /// Scanned coordinates along the axis (m).
    pub t_m: Vec<f64>,
    /// Grasp axis along +axis (thumb toward the line's positive end).
    pub plus: Vec<PointReach>,
    /// Grasp axis along -axis.
    pub minus: Vec<PointReach>,
}

/// A closed interval of coordinates (m).
pub type Span = [f64; 2];

impl LineScan {
    /// The longest run of consecutive scanned points where `pick` holds, as [first, last]
    /// coordinate; `None` if it holds nowhere.
    pub fn longest_run(&self, pick: impl Fn(usize) -> bool) -> Option<Span> {
        self.longest_run_indices(pick)
            .map(|(a, b)| [self.t_m[a], self.t_m[b]])
    }

    /// [`LineScan::longest_run`] as the first and last index (the first of equally long runs).
    pub fn longest_run_indices(&self, pick: impl Fn(usize) -> bool) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize)> = None;
        let mut start = None;
        for i in 0..=self.t_m.len() {
            let on = i < self.t_m.len() && pick(i);
            match (on, start) {
                (true, None) => start = Some(i),
                (false, Some(s)) => {
                    if best.is_none_or(|(a, b)| i - 1 - s > b - a) {
                        best = Some((s, i - 1));
                    }
                    start = None;
                }
                _ => {}
            }
        }
        best
    }

    /// Longest run with the thumb along +axis reachable.
    pub fn plus_span(&self) -> Option<Span> {
        self.longest_run(|i| self.plus[i].reached)
    }

    /// Longest run with the thumb along -axis reachable.
    pub fn minus_span(&self) -> Option<Span> {
        self.longest_run(|i| self.minus[i].reached)
    }

    /// Longest run with both thumb directions reachable.
    pub fn both_span(&self) -> Option<Span> {
        self.longest_run(|i| self.plus[i].reached && self.minus[i].reached)
    }

    /// Longest run with at least one direction reachable.
    pub fn any_span(&self) -> Option<Span> {
        self.longest_run(|i| self.plus[i].reached || self.minus[i].reached)
    }

    /// Points (count) with each direction reachable: (plus, minus, both).
    pub fn counts(&self) -> (usize, usize, usize) {
        let n = self.t_m.len();
        (
            (0..n).filter(|&i| self.plus[i].reached).count(),
            (0..n).filter(|&i| self.minus[i].reached).count(),
            (0..n)
                .filter(|&i| self.plus[i].reached && self.minus[i].reached)
                .count(),
        )
    }
}

/// The length of a span (m), 0 for none.
pub fn span_length(span: Option<Span>) -> f64 {
    span.map_or(0.0, |[a, b]| b - a)
}

/// Whether the arm can hold `position` with its grasp axis along `direction` (root frame):
/// the solver runs from every family's typical posture (with `cfg.solver`'s restarts), and
/// the answer records the families found.
///
/// # Errors
/// A kinematics error for non-finite targets.
pub fn reach(
    arm: &ArmDescription,
    position: DVec3,
    direction: DVec3,
    cfg: &GraspabilityConfig,
) -> Result<PointReach, ToolUseError> {
    let solver = arm.solver_config(&cfg.solver);
    let target = IkTarget {
        position,
        orientation: Orientation::Axis {
            tip_axis: arm.hand().grasp_axis,
            target: direction,
        },
    };
    let n_fam = arm.families().n_families();
    let mut out = PointReach {
        reached: false,
        families: vec![false; n_fam],
        position_error_m: f64::INFINITY,
        axis_error_rad: f64::INFINITY,
    };
    for f in 0..n_fam {
        let sol = icub_kinematics::solve(arm.chain(), &target, arm.family_posture(f), &solver)?;
        let ok = sol.position_error_m <= cfg.position_tolerance_m
            && sol.orientation_error_rad <= cfg.axis_tolerance_rad;
        if ok {
            out.reached = true;
            if let Some(g) = arm.family_of(&sol.q)? {
                out.families[g] = true;
            }
        }
        if sol.position_error_m < out.position_error_m {
            out.position_error_m = sol.position_error_m;
            out.axis_error_rad = sol.orientation_error_rad;
        }
    }
    Ok(out)
}

/// Scans the line through `centre` along `axis` (root frame; normalised here), points in
/// parallel (each solve is a pure function of its inputs, so the result does not depend on the
/// thread count).
///
/// # Errors
/// [`ToolUseError::Config`] for a bad `cfg` or a zero or non-finite axis or centre.
pub fn scan_line(
    arm: &ArmDescription,
    centre: DVec3,
    axis: DVec3,
    cfg: &GraspabilityConfig,
) -> Result<LineScan, ToolUseError> {
    cfg.validate(arm.dof())?;
    if !centre.is_finite() {
        return Err(ToolUseError::config(
            "centre",
            format!("{centre} is not finite"),
        ));
    }
    let axis = axis
        .try_normalize()
        .ok_or_else(|| ToolUseError::config("axis", "must be finite and non-zero"))?;
    let t_m = cfg.coordinates();
    let pairs: Vec<Result<(PointReach, PointReach), ToolUseError>> = t_m
        .par_iter()
        .map(|&t| {
            let p = centre + t * axis;
            Ok((reach(arm, p, axis, cfg)?, reach(arm, p, -axis, cfg)?))
        })
        .collect();
    let mut plus = Vec::with_capacity(t_m.len());
    let mut minus = Vec::with_capacity(t_m.len());
    for r in pairs {
        let (a, b) = r?;
        plus.push(a);
        minus.push(b);
    }
    Ok(LineScan {
        centre_m: centre,
        axis,
        t_m,
        plus,
        minus,
    })
}
