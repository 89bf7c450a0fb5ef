//! Fig. 9 right (paper Sect. 5.2): the motor hysteresis of the IK ELM along a path through
//! the workspace.
//!
//! The hand target moves piecewise linearly through e^{L,0} = (-0.11, -0.2, -0.1),
//! e^{L,50} = (-0.225, -0.2, 0.025) and e^{L,100} = (-0.29, -0.2, 0.29) m (root frame): from
//! low and close to the body up and forward. The grasp axis stays fixed. At every path point
//! the IK ELM's parameters are set to the point's e = (p, d) and the net runs
//! `steps_per_point` steps (Eq. 2) *from the posture it already has*: the state carries over,
//! which is what lets the current solution family persist. The arm's family classifier
//! ([`ArmDescription`], through the ground-truth FK) tells the family; for the iCub it is the
//! sign of the z component of the hand's point axis (root frame), the "z-value of the hand
//! orientation" of the paper, which is recorded as the point axis' component along the arm's
//! up direction. The path is swept forward (0 to 100) and back (100 to 0),
//! `repeats` times in a row, continuing from the last posture.
//!
//! Whether a switch *can* happen at a step depends on the arm: [`path_support`] counts, per
//! path point, the D2 samples of each family near it, and asks the cartesian solver (as D2 was
//! generated) whether it reaches the point with each family's orientation sign.
//!
//! No random draws: the protocol is deterministic given the net; the solver of
//! [`path_support`] uses its own seeded restarts (`SolverConfig::rng_seed`).

use glam::DVec3;
use icub_kinematics::icub::Family;
use icub_kinematics::{IkTarget, Orientation};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::Dynamics;
use tool_use::ArmDescription;

use crate::ExperimentError;
use crate::model::FineStage;
use crate::robot_data::{RobotDataConfig, RobotSample, paper_family, up_of};
use crate::start::StartPosture;

/// The paper's three path points e^{L,0}, e^{L,50}, e^{L,100} (root frame) (m) (Sect. 5.2).
pub const PAPER_WAYPOINTS_M: [[f64; 3]; 3] = [
    [-0.11, -0.2, -0.1],
    [-0.225, -0.2, 0.025],
    [-0.29, -0.2, 0.29],
];

/// The protocol of Fig. 9 right.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "Fig9RightConfig::paper", deny_unknown_fields)]
pub struct Fig9RightConfig {
    /// The hand positions at path steps 0, `n_path_steps / 2` and `n_path_steps`
    /// (root frame) (m); the paper's are [`PAPER_WAYPOINTS_M`].
    pub waypoints_m: [[f64; 3]; 3],
    /// The last path step (the paper's 100): the path has `n_path_steps + 1` points, linear
    /// between the waypoints. Must be even.
    pub n_path_steps: usize,
    /// The fixed grasp axis d of every path point (root frame; normalised on use).
    pub grasp_axis_root: DVec3,
    /// The posture before settling.
    pub start: StartPosture,
    /// Steps at path point 0 before the first forward sweep.
    pub settle_steps: usize,
    /// Steps of Eq. 2 at every path point, from the posture reached at the previous one.
    pub steps_per_point: usize,
    /// Forward-and-back sweeps in a row (persistence, Sect. 5.1), each continuing from the
    /// posture the previous one ended in.
    pub repeats: usize,
    /// A D2 sample counts as "near" a path point if its hand position is within this distance
    /// (m) ...
    pub data_radius_m: f64,
    /// ... and its grasp axis within this angle of `grasp_axis_root` (rad).
    pub data_axis_angle_rad: f64,
    /// A family "exists in the data" at a path point with at least this many near samples.
    pub data_min_samples: usize,
    /// A solver pose counts as exact if its orientation error is below this (rad).
    pub exact_orientation_tolerance_rad: f64,
}

impl Fig9RightConfig {
    /// The project's protocol (the paper gives the path only):
    ///
    /// - grasp axis d = root -y: the nominal stick line of [`crate::placement::Placement::paper`]
    ///   (root y, horizontal, left to right), with the sign the left arm can reach in front of
    ///   the shoulder: with d = +y the solver misses the orientation by about 40 degrees or more
    ///   everywhere, and D2 holds almost no sample with a reached grasp axis near +y along this
    ///   path, while near -y it holds both families (reading notes; `docs/frames.md`). It is the
    ///   thumb toward the stick's left end.
    /// - start: the mean posture of D2's *lower* family, settled 500 steps at path point 0:
    ///   point 0 (z = -0.1 m) lies where D2 holds lower samples only, so a robot arriving there
    ///   holds the lower solution;
    /// - 30 steps per path point (as Fig. 9 left), 3 repeats;
    /// - "near" in D2: within 5 cm and 30 degrees (the half-angle of D2's target cones), at
    ///   least 2 samples;
    /// - exact poses: orientation error below 1 degree.
    ///
    /// ```
    /// let cfg = hysteresis_experiments::fig9_right::Fig9RightConfig::paper();
    /// assert_eq!(cfg.waypoints_m[1], [-0.225, -0.2, 0.025]);
    /// assert_eq!((cfg.n_path_steps, cfg.steps_per_point, cfg.repeats), (100, 30, 3));
    /// assert_eq!(cfg.grasp_axis_root, glam::DVec3::NEG_Y);
    /// ```
    pub fn paper() -> Self {
        Self {
            waypoints_m: PAPER_WAYPOINTS_M,
            n_path_steps: 100,
            grasp_axis_root: DVec3::NEG_Y,
            start: StartPosture::FamilyMean(Family::Lower),
            settle_steps: 500,
            steps_per_point: 30,
            repeats: 3,
            data_radius_m: 0.05,
            data_axis_angle_rad: 30f64.to_radians(),
            data_min_samples: 2,
            exact_orientation_tolerance_rad: 1f64.to_radians(),
        }
    }

    /// Checks the values that do not depend on the arm (see [`Fig9RightConfig::validate_for`]).
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let err =
            |f: &str, reason: &str| Err(ExperimentError::config(format!("{prefix}.{f}"), reason));
        if self.waypoints_m.iter().flatten().any(|v| !v.is_finite()) {
            return err("waypoints_m", "must be finite");
        }
        if self.n_path_steps < 2 || !self.n_path_steps.is_multiple_of(2) {
            return err("n_path_steps", "must be even and at least 2");
        }
        if !(self.grasp_axis_root.is_finite() && self.grasp_axis_root.length() > 1e-9) {
            return err("grasp_axis_root", "must be finite and non-zero");
        }
        if let StartPosture::Posture(q) = &self.start
            && q.iter().any(|v| !v.is_finite())
        {
            return err("start", "must be finite");
        }
        if self.start == StartPosture::OwnFamilyMean {
            return err(
                "start",
                "a path has no family of its own: name one, e.g. {\"family_mean\": \"lower\"}",
            );
        }
        if self.steps_per_point == 0 {
            return err("steps_per_point", "must be at least 1");
        }
        if self.repeats == 0 {
            return err("repeats", "must be at least 1");
        }
        if !(self.data_radius_m.is_finite() && self.data_radius_m > 0.0) {
            return err("data_radius_m", "must be finite and > 0");
        }
        if !(0.0..=std::f64::consts::PI).contains(&self.data_axis_angle_rad) {
            return err("data_axis_angle_rad", "must lie in [0, pi]");
        }
        if !(self.exact_orientation_tolerance_rad.is_finite()
            && self.exact_orientation_tolerance_rad > 0.0)
        {
            return err("exact_orientation_tolerance_rad", "must be finite and > 0");
        }
        Ok(())
    }

    /// [`Fig9RightConfig::validate`], then the values against `arm`: a hand orientation must
    /// exist around the grasp axis ([`ArmDescription::grasp_orientation`]: not vertical, not
    /// orthogonal to the front; for the iCub not in the root x-z plane), and a given start
    /// posture must have the arm's length.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field, [`ExperimentError::Posture`].
    pub fn validate_for(&self, prefix: &str, arm: &ArmDescription) -> Result<(), ExperimentError> {
        self.validate(prefix)?;
        up_of(arm)?;
        if let Err(e) = arm.grasp_orientation(self.grasp_axis_root, std::f64::consts::FRAC_PI_4) {
            return Err(ExperimentError::config(
                format!("{prefix}.grasp_axis_root"),
                format!("no hand orientation of arm `{}` around it: {e}", arm.name()),
            ));
        }
        if let StartPosture::Posture(q) = &self.start {
            ExperimentError::check_dof(arm, format!("{prefix}.start"), q)?;
        }
        Ok(())
    }

    /// The unit grasp axis.
    pub fn grasp_axis(&self) -> DVec3 {
        self.grasp_axis_root.normalize_or_zero()
    }

    /// The hand position of path step `k` (m): linear between the waypoints, clamped to the
    /// path's ends.
    pub fn path_point(&self, k: usize) -> DVec3 {
        let n = self.n_path_steps.max(2);
        let half = n / 2;
        let [a, b, c] = self.waypoints_m.map(DVec3::from);
        let k = k.min(n);
        if k <= half {
            a.lerp(b, k as f64 / half as f64)
        } else {
            b.lerp(c, (k - half) as f64 / (n - half) as f64)
        }
    }

    /// Every path point, steps 0 to `n_path_steps` (m).
    pub fn path(&self) -> Vec<DVec3> {
        (0..=self.n_path_steps)
            .map(|k| self.path_point(k))
            .collect()
    }

    /// The IK ELM's parameters at path step `k`: e = (p, d).
    pub fn params(&self, k: usize) -> [f64; 6] {
        let (p, d) = (self.path_point(k), self.grasp_axis());
        [p.x, p.y, p.z, d.x, d.y, d.z]
    }
}

/// The start posture of a protocol for a training set of `arm` (rad).
///
/// # Errors
/// [`ExperimentError::Config`] (`fig9_right.start`) if the training set holds no sample to
/// average (no sample at all, or none of the chosen family); [`ExperimentError::Posture`] for a
/// given posture or a sample whose length is not the arm's joint count.
pub fn start_posture(
    cfg: &Fig9RightConfig,
    arm: &ArmDescription,
    train: &[RobotSample],
) -> Result<Vec<f64>, ExperimentError> {
    cfg.start.resolve("fig9_right.start", arm, train, None)
}

/// The inclusive step ranges `[first, last]` where `flags` holds, for steps `steps`
/// (consecutive in the slice, in increasing or decreasing order).
pub fn ranges(steps: &[usize], flags: &[bool]) -> Vec<[usize; 2]> {
    let mut out: Vec<[usize; 2]> = Vec::new();
    let mut open: Option<[usize; 2]> = None;
    for (&k, &f) in steps.iter().zip(flags) {
        match (&mut open, f) {
            (Some(r), true) => r[1] = k,
            (None, true) => open = Some([k, k]),
            (Some(_), false) => out.extend(open.take()),
            (None, false) => {}
        }
    }
    out.extend(open);
    for r in &mut out {
        if r[0] > r[1] {
            r.swap(0, 1);
        }
    }
    out
}

/// The first path step whose family differs from the sweep's first family (`None` entries,
/// an exactly horizontal point axis, are skipped); `None`: no switch.
pub fn switch_step(steps: &[usize], families: &[Option<Family>]) -> Option<usize> {
    let mut known = steps
        .iter()
        .zip(families)
        .filter_map(|(&k, f)| f.map(|f| (k, f)));
    let (_, first) = known.next()?;
    known.find(|&(_, f)| f != first).map(|(k, _)| k)
}

/// How often the family changes along a sweep (`None` entries skipped): 0 no switch, 1 a
/// clean switch, more a chattering one.
pub fn family_changes(families: &[Option<Family>]) -> usize {
    let known: Vec<Family> = families.iter().flatten().copied().collect();
    known.windows(2).filter(|w| w[0] != w[1]).count()
}

/// One sweep along the path (forward or backward).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// The path steps in sweep order (0..=100 forward, 100..=0 backward).
    pub steps: Vec<usize>,
    /// The hand's point axis' component along the arm's up direction (root-frame z for the
    /// iCub) after the steps at each path point.
    pub point_axis_z: Vec<f64>,
    /// The family at each path point (the arm's classifier; for the iCub the sign of
    /// `point_axis_z`; `None` on the boundary).
    pub family: Vec<Option<Family>>,
    /// ||FK(q) - path point|| at each path point (m).
    pub position_error_m: Vec<f64>,
    /// Angle between FK(q)'s grasp axis and the fixed one at each path point (rad).
    pub grasp_axis_error_rad: Vec<f64>,
    /// [`switch_step`] of this sweep.
    pub switch_step: Option<usize>,
    /// [`family_changes`] of this sweep.
    pub family_changes: usize,
}

/// The switches of one forward-and-back repeat.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RepeatSwitches {
    /// Switch step going forward.
    pub forward_switch_step: Option<usize>,
    /// Switch step going backward.
    pub backward_switch_step: Option<usize>,
    /// Family changes going forward.
    pub forward_changes: usize,
    /// Family changes going backward.
    pub backward_changes: usize,
}

/// The solver's best pose of one family at one path point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverCheck {
    /// Distance of the reached position to the path point (m).
    pub position_error_m: f64,
    /// Angle between the reached and the family's exact target orientation (rad).
    pub orientation_error_rad: f64,
    /// The reached point axis' component along the arm's up direction (root-frame z for the
    /// iCub).
    pub point_axis_z: f64,
    /// Position within D2's tolerance and the point axis on the family's side: the pose D2
    /// would have kept.
    pub reached: bool,
    /// `reached` and the orientation error below the exact tolerance.
    pub exact: bool,
}

/// Where along the path each family can exist: in D2, and for the cartesian solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathSupport {
    /// The path points (m), steps 0 to `n_path_steps`.
    pub path_m: Vec<[f64; 3]>,
    /// D2 samples of the upper family near each path point.
    pub data_upper: Vec<usize>,
    /// D2 samples of the lower family near each path point.
    pub data_lower: Vec<usize>,
    /// The solver's upper pose at each path point.
    pub solver_upper: Vec<SolverCheck>,
    /// The solver's lower pose at each path point.
    pub solver_lower: Vec<SolverCheck>,
    /// Step ranges where D2 holds both families (at least `data_min_samples` each).
    pub both_in_data: Vec<[usize; 2]>,
    /// Step ranges where D2 holds only upper samples (and enough of them).
    pub only_upper_in_data: Vec<[usize; 2]>,
    /// Step ranges where D2 holds only lower samples (and enough of them).
    pub only_lower_in_data: Vec<[usize; 2]>,
    /// Step ranges where the solver reaches both families (`reached`).
    pub both_by_solver: Vec<[usize; 2]>,
    /// Step ranges where an exact upper pose exists.
    pub exact_upper: Vec<[usize; 2]>,
    /// Step ranges where an exact lower pose exists.
    pub exact_lower: Vec<[usize; 2]>,
}

/// Counts D2's samples near each path point and solves each point for each family with the
/// generator of D2 (`robot_data`: its position-first solver, the arm's constraints, its start
/// posture, its psi and tolerance). In parallel, deterministic.
///
/// # Errors
/// [`ExperimentError::Config`] for an invalid `cfg`, [`ExperimentError::Posture`] for a D2
/// start posture of the wrong length, the errors of [`crate::robot_data::check_arm`], a
/// kinematics error of the solver.
pub fn path_support(
    cfg: &Fig9RightConfig,
    robot_data: &RobotDataConfig,
    arm: &ArmDescription,
    train: &[RobotSample],
) -> Result<PathSupport, ExperimentError> {
    cfg.validate_for("fig9_right", arm)?;
    let up = up_of(arm)?;
    ExperimentError::check_dof(
        arm,
        "robot_data.start_posture_rad",
        &robot_data.start_posture_rad,
    )?;
    let d = cfg.grasp_axis();
    let path = cfg.path();
    let cos_max = cfg.data_axis_angle_rad.cos();
    let count = |p: DVec3, family: Family| {
        train
            .iter()
            .filter(|s| {
                s.family == family
                    && s.position.distance(p) <= cfg.data_radius_m
                    && s.axis.dot(d) >= cos_max
            })
            .count()
    };
    let data_upper: Vec<usize> = path.iter().map(|&p| count(p, Family::Upper)).collect();
    let data_lower: Vec<usize> = path.iter().map(|&p| count(p, Family::Lower)).collect();
    let solver = robot_data.solver_config(arm);
    let chain = arm.chain();
    let point_axis = arm.hand().point_axis;
    let checks: Vec<Result<[SolverCheck; 2], ExperimentError>> = path
        .par_iter()
        .map(|&p| {
            let check = |family: Family| -> Result<SolverCheck, ExperimentError> {
                let psi = family.psi_rad().signum() * robot_data.psi_rad;
                let rotation = arm.grasp_orientation(d, psi)?;
                let target = IkTarget {
                    position: p,
                    orientation: Orientation::Full(rotation),
                };
                let sol =
                    icub_kinematics::solve(chain, &target, &robot_data.start_posture_rad, &solver)?;
                let pose = chain.forward(&sol.q)?;
                let reached = sol.position_error_m <= robot_data.position_tolerance_m
                    && arm
                        .families()
                        .classify(&pose, &sol.q)
                        .and_then(paper_family)
                        == Some(family);
                Ok(SolverCheck {
                    position_error_m: sol.position_error_m,
                    orientation_error_rad: sol.orientation_error_rad,
                    point_axis_z: (pose.matrix3 * point_axis).dot(up),
                    reached,
                    exact: reached
                        && sol.orientation_error_rad <= cfg.exact_orientation_tolerance_rad,
                })
            };
            Ok([check(Family::Upper)?, check(Family::Lower)?])
        })
        .collect();
    let mut solver_upper = Vec::with_capacity(path.len());
    let mut solver_lower = Vec::with_capacity(path.len());
    for c in checks {
        let [u, l] = c?;
        solver_upper.push(u);
        solver_lower.push(l);
    }
    let steps: Vec<usize> = (0..path.len()).collect();
    let enough = |n: usize| n >= cfg.data_min_samples.max(1);
    let flags = |f: &dyn Fn(usize) -> bool| -> Vec<bool> { steps.iter().map(|&k| f(k)).collect() };
    Ok(PathSupport {
        both_in_data: ranges(
            &steps,
            &flags(&|k| enough(data_upper[k]) && enough(data_lower[k])),
        ),
        only_upper_in_data: ranges(
            &steps,
            &flags(&|k| enough(data_upper[k]) && !enough(data_lower[k])),
        ),
        only_lower_in_data: ranges(
            &steps,
            &flags(&|k| !enough(data_upper[k]) && enough(data_lower[k])),
        ),
        both_by_solver: ranges(
            &steps,
            &flags(&|k| solver_upper[k].reached && solver_lower[k].reached),
        ),
        exact_upper: ranges(&steps, &flags(&|k| solver_upper[k].exact)),
        exact_lower: ranges(&steps, &flags(&|k| solver_lower[k].exact)),
        path_m: path.iter().map(|p| p.to_array()).collect(),
        data_upper,
        data_lower,
        solver_upper,
        solver_lower,
    })
}

/// The numbers of Fig. 9 right for one IK ELM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig9RightResult {
    /// The path points (m), steps 0 to `n_path_steps`.
    pub path_m: Vec<[f64; 3]>,
    /// The fixed grasp axis (root frame, unit).
    pub grasp_axis_root: [f64; 3],
    /// The posture before settling (rad).
    pub start_posture_rad: Vec<f64>,
    /// The family after settling at path point 0.
    pub settled_family: Option<Family>,
    /// The family at each path step going forward (first repeat), steps 0 to 100.
    pub family_forward: Vec<Option<Family>>,
    /// The family at each path step going backward (first repeat), steps 100 down to 0.
    pub family_backward: Vec<Option<Family>>,
    /// The first forward step whose family differs from the family at step 0 (first repeat).
    pub forward_switch_step: Option<usize>,
    /// The first backward step whose family differs from the family at step 100 (first
    /// repeat).
    pub backward_switch_step: Option<usize>,
    /// `forward_switch_step - backward_switch_step` when both exist: positive when each sweep
    /// keeps its family past the step where the other one switches (a hysteresis loop),
    /// 0 for one switch point, negative for switching early.
    pub hysteresis_steps: Option<i64>,
    /// The forward sweep of the first repeat.
    pub forward: Sweep,
    /// The backward sweep of the first repeat.
    pub backward: Sweep,
    /// The switches of every repeat (the first is the one above).
    pub repeats: Vec<RepeatSwitches>,
    /// Whether every repeat switched at the same steps (no drift of the loop).
    pub persistent: bool,
    /// Largest |point-axis z of a later repeat - that of the first| over all steps.
    pub max_repeat_drift_point_axis_z: f64,
    /// Median position error over both sweeps of the first repeat (m).
    pub median_position_error_m: f64,
    /// Step ranges where D2 holds both families ([`PathSupport::both_in_data`]).
    pub both_in_data: Vec<[usize; 2]>,
    /// Step ranges where the solver reaches both families ([`PathSupport::both_by_solver`]).
    pub both_by_solver: Vec<[usize; 2]>,
}

fn sweep(
    cfg: &Fig9RightConfig,
    trial: &mut state_prediction::Trial<'_>,
    arm: &ArmDescription,
    up: DVec3,
    q: &mut [f64],
    fine: Option<&FineStage<'_>>,
    steps: Vec<usize>,
) -> Result<Sweep, ExperimentError> {
    let hand = arm.hand();
    let n = steps.len();
    let d = cfg.grasp_axis();
    let mut s = Sweep {
        point_axis_z: Vec::with_capacity(n),
        family: Vec::with_capacity(n),
        position_error_m: Vec::with_capacity(n),
        grasp_axis_error_rad: Vec::with_capacity(n),
        steps: Vec::new(),
        switch_step: None,
        family_changes: 0,
    };
    // The posture read out at a point: the IK ELM's, or the fine stage's from it (the sweep
    // goes on from the IK ELM's, whose dynamics carry the hysteresis).
    let mut out = q.to_vec();
    for &k in &steps {
        let e = cfg.params(k);
        trial.set_params(&e);
        for _ in 0..cfg.steps_per_point {
            trial.step(q);
        }
        out.copy_from_slice(q);
        if let Some(f) = fine {
            f.refine(&e, &mut out);
        }
        let q = &out[..];
        let pose = arm.chain().forward(q)?;
        s.point_axis_z
            .push((pose.matrix3 * hand.point_axis).dot(up));
        s.family
            .push(arm.families().classify(&pose, q).and_then(paper_family));
        s.position_error_m
            .push(pose.translation.distance(cfg.path_point(k)));
        s.grasp_axis_error_rad
            .push((pose.matrix3 * hand.grasp_axis).angle_between(d));
    }
    s.switch_step = switch_step(&steps, &s.family);
    s.family_changes = family_changes(&s.family);
    s.steps = steps;
    Ok(s)
}

/// Runs Fig. 9 right on an IK ELM of `arm` (parameters e, 6; state q, one per joint): settles
/// at path point 0 from the start posture, then `repeats` forward-and-back sweeps, and copies
/// the both-families ranges of `support` (from [`path_support`] with the same `cfg`) for the
/// figure.
///
/// # Errors
/// [`ExperimentError::Config`] for an invalid `cfg`; [`ExperimentError::Posture`] for a start
/// posture of the wrong length; [`ExperimentError::Generation`] for a net of the wrong shape;
/// the errors of [`crate::robot_data::check_arm`]; a kinematics error if the net's posture
/// becomes non-finite.
pub fn run(
    cfg: &Fig9RightConfig,
    net: &impl Dynamics,
    arm: &ArmDescription,
    train: &[RobotSample],
    support: &PathSupport,
) -> Result<Fig9RightResult, ExperimentError> {
    run_with(cfg, net, None, arm, train, support)
}

/// [`run`] with, where given, a fine stage: at every path point (and after settling) the
/// posture read out is the fine stage's from the IK ELM's, and the sweep goes on from the IK
/// ELM's.
///
/// # Errors
/// As [`run`], and a fine net of another shape than the IK ELM.
pub fn run_with(
    cfg: &Fig9RightConfig,
    net: &impl Dynamics,
    fine: Option<FineStage<'_>>,
    arm: &ArmDescription,
    train: &[RobotSample],
    support: &PathSupport,
) -> Result<Fig9RightResult, ExperimentError> {
    cfg.validate_for("fig9_right", arm)?;
    if let Some(f) = &fine
        && (f.net.n_params() != net.n_params() || f.net.n_state() != net.n_state())
    {
        return Err(ExperimentError::Generation {
            what: "Fig. 9 right".into(),
            reason: "the fine IK ELM has another shape than the IK ELM".into(),
        });
    }
    let up = up_of(arm)?;
    if net.n_params() != 6 || net.n_state() != arm.dof() {
        return Err(ExperimentError::Generation {
            what: "Fig. 9 right".into(),
            reason: format!(
                "needs an IK ELM with 6 parameters and {} states, got {} and {}",
                arm.dof(),
                net.n_params(),
                net.n_state()
            ),
        });
    }
    let start_posture_rad = start_posture(cfg, arm, train)?;
    let mut q = start_posture_rad.clone();
    let mut trial = net.trial(&cfg.params(0));
    for _ in 0..cfg.settle_steps {
        trial.step(&mut q);
    }
    let mut settled = q.clone();
    if let Some(f) = &fine {
        f.refine(&cfg.params(0), &mut settled);
    }
    let settled_family = arm
        .families()
        .classify(&arm.chain().forward(&settled)?, &settled)
        .and_then(paper_family);
    let n = cfg.n_path_steps;
    let mut sweeps: Vec<(Sweep, Sweep)> = Vec::with_capacity(cfg.repeats);
    let fine = fine.as_ref();
    for _ in 0..cfg.repeats {
        let fwd = sweep(cfg, &mut trial, arm, up, &mut q, fine, (0..=n).collect())?;
        let bwd = sweep(
            cfg,
            &mut trial,
            arm,
            up,
            &mut q,
            fine,
            (0..=n).rev().collect(),
        )?;
        sweeps.push((fwd, bwd));
    }
    let repeats: Vec<RepeatSwitches> = sweeps
        .iter()
        .map(|(f, b)| RepeatSwitches {
            forward_switch_step: f.switch_step,
            backward_switch_step: b.switch_step,
            forward_changes: f.family_changes,
            backward_changes: b.family_changes,
        })
        .collect();
    // The same loop: the same switch steps and the same number of family changes each way.
    let persistent = repeats.iter().all(|r| *r == repeats[0]);
    let (first_f, first_b) = &sweeps[0];
    let mut drift = 0.0f64;
    for (f, b) in &sweeps[1..] {
        for (x, y) in f
            .point_axis_z
            .iter()
            .zip(&first_f.point_axis_z)
            .chain(b.point_axis_z.iter().zip(&first_b.point_axis_z))
        {
            drift = drift.max((x - y).abs());
        }
    }
    let errors: Vec<f64> = first_f
        .position_error_m
        .iter()
        .chain(&first_b.position_error_m)
        .copied()
        .collect();
    let median_position_error_m = crate::stats::median(&errors);
    let (forward, backward) = sweeps.swap_remove(0);
    let hysteresis_steps = forward
        .switch_step
        .zip(backward.switch_step)
        .map(|(f, b)| f as i64 - b as i64);
    let d = cfg.grasp_axis();
    Ok(Fig9RightResult {
        path_m: cfg.path().iter().map(|p| p.to_array()).collect(),
        grasp_axis_root: d.to_array(),
        start_posture_rad,
        settled_family,
        family_forward: forward.family.clone(),
        family_backward: backward.family.clone(),
        forward_switch_step: forward.switch_step,
        backward_switch_step: backward.switch_step,
        hysteresis_steps,
        forward,
        backward,
        repeats,
        persistent,
        max_repeat_drift_point_axis_z: drift,
        median_position_error_m,
        both_in_data: support.both_in_data.clone(),
        both_by_solver: support.both_by_solver.clone(),
    })
}
