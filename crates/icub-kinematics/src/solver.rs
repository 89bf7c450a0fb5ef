//! The cartesian solver: damped least squares with adaptive damping, joint limits, linear
//! constraints, a null-space rest posture, deterministic restarts and a position-priority mode.

// Dense small linear algebra reads best with explicit indices.
#![allow(clippy::needless_range_loop)]

use glam::{DAffine3, DMat3, DVec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{JointLimits, Kinematics, KinematicsError, LinearConstraints};

/// What the tip's orientation must be.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// Position only (3 constraints).
    None,
    /// The full tip rotation (tip-frame vectors to base-frame vectors): 3 + 3 constraints.
    Full(DMat3),
    /// Only the direction of one tip-frame axis: 3 + 2 constraints, the paper's e = (p, d).
    Axis {
        /// The axis in the tip frame (normalised internally), e.g. the hand's grasp axis.
        tip_axis: DVec3,
        /// The direction it must take in the base frame (normalised internally).
        target: DVec3,
    },
}

/// A cartesian target for the tip link, in the base frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IkTarget {
    /// Tip origin in the base frame (m).
    pub position: DVec3,
    /// Orientation requirement.
    pub orientation: Orientation,
}

impl IkTarget {
    /// A position-only target.
    #[must_use]
    pub fn position(position: DVec3) -> Self {
        Self {
            position,
            orientation: Orientation::None,
        }
    }

    /// A full-pose target.
    #[must_use]
    pub fn pose(pose: &DAffine3) -> Self {
        Self {
            position: pose.translation,
            orientation: Orientation::Full(pose.matrix3),
        }
    }

    /// A position plus the direction of one tip-frame axis.
    #[must_use]
    pub fn axis(position: DVec3, tip_axis: DVec3, target: DVec3) -> Self {
        Self {
            position,
            orientation: Orientation::Axis { tip_axis, target },
        }
    }
}

/// How position and orientation are traded off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Priority {
    /// One weighted least-squares task: position (m) and orientation (rad scaled by
    /// [`SolverConfig::orientation_weight_m`]). Best for targets that are reachable exactly.
    #[default]
    Weighted,
    /// Position is the primary task and the orientation error is minimised in its null space
    /// (as the iCub's own cartesian solver does): an orientation the arm cannot reach still
    /// yields the exact position with the closest orientation found.
    PositionFirst,
}

/// A rest posture pulled toward in the null space of the cartesian task(s).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestPosture {
    /// The rest joint vector (chain order).
    pub q: Vec<f64>,
    /// Gain per iteration (dimensionless, 0..=1): the fraction of `q_rest - q` requested each
    /// step before null-space projection.
    pub gain: f64,
}

/// Solver settings. All fields are public; `SolverConfig::default()` gives the values documented
/// on each field, which are neutral for any arm-sized robot (tolerances far below the 0.1 mm /
/// 0.1 deg acceptance of the benchmarks).
///
/// ```
/// let cfg = icub_kinematics::SolverConfig::default();
/// assert_eq!(cfg.max_iterations, 100);
/// assert_eq!(cfg.max_restarts, 50);
/// assert_eq!(cfg.position_tolerance_m, 1e-5);
/// assert_eq!(cfg.orientation_tolerance_rad, 1e-4);
/// assert_eq!(cfg.orientation_weight_m, 0.2);
/// assert_eq!(cfg.rng_seed, 0);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverConfig {
    /// Weighted or position-first; default [`Priority::Weighted`].
    pub priority: Priority,
    /// Iterations (damped steps, accepted or not) per attempt; default 100.
    pub max_iterations: usize,
    /// Attempts from random seeds after the first one from the caller's seed; default 50.
    pub max_restarts: usize,
    /// Converged when the position error is at most this (m); default 1e-5 (0.01 mm).
    pub position_tolerance_m: f64,
    /// Converged when the orientation error is at most this (rad); default 1e-4 (0.0057 deg).
    pub orientation_tolerance_rad: f64,
    /// Weighted mode: metres of position error worth one radian of orientation error;
    /// default 0.2 m/rad (about an arm's reach).
    pub orientation_weight_m: f64,
    /// λ̄ of the adaptive damping μ = s (E + λ̄), E the half squared task error; default 1e-9.
    pub damping_bias: f64,
    /// Position-first mode: once the position holds, an accepted step that improves the
    /// orientation error by less than this (rad) counts as a stall; default 1e-9.
    pub stall_tolerance_rad: f64,
    /// Weighted mode: an accepted step that lowers the merit (half the weighted squared error)
    /// by less than this fraction of it counts as a stall; default 1e-4, the usual
    /// sufficient-decrease constant of line searches (Nocedal & Wright, Sect. 3.1).
    pub min_relative_decrease: f64,
    /// An attempt ends after this many stalls in a row (accepted steps that barely improve);
    /// default 5: a restart from another seed is then cheaper than creeping on.
    pub stall_steps: usize,
    /// The damping schedule of the scale s in μ = s (E + λ̄): after an accepted step s is
    /// multiplied by this (Levenberg-Marquardt: trust the Gauss-Newton step more); default 0.3.
    pub damping_decrease: f64,
    /// ... but not below this; default 1e-3 (with E -> 0 near a solution the step stays
    /// damped by s λ̄ alone).
    pub damping_scale_min: f64,
    /// After a rejected step s is multiplied by this; default 10 (Marquardt's factor).
    pub damping_increase: f64,
    /// An attempt ends once s exceeds this (no step along the damped direction helps);
    /// default 1e8.
    pub damping_scale_max: f64,
    /// Passes of the active set per step: after a pass, the joints on a limit and the
    /// constraint rows on their bound that its step pushes through are projected out of the
    /// task and the step is solved again on that face; the last pass's step is taken as it
    /// is; default 4 (a step rarely meets more than 2-3 bounds at once).
    pub active_set_passes: usize,
    /// A constraint row counts as on its bound when `a q - b >= -bound_tolerance`; default
    /// 1e-10 (the projection onto the constraints leaves rows within rounding of the bound).
    pub bound_tolerance: f64,
    /// Seed of the ChaCha8 generator drawing restart seeds; default 0. A solve is a pure
    /// function of its inputs and this seed.
    pub rng_seed: u64,
    /// Optional linear joint-space inequalities `A q <= b`, kept throughout; default none.
    pub constraints: Option<LinearConstraints>,
    /// Optional null-space rest posture; default none.
    pub rest_posture: Option<RestPosture>,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            priority: Priority::Weighted,
            max_iterations: 100,
            max_restarts: 50,
            position_tolerance_m: 1e-5,
            orientation_tolerance_rad: 1e-4,
            orientation_weight_m: 0.2,
            damping_bias: 1e-9,
            stall_tolerance_rad: 1e-9,
            min_relative_decrease: 1e-4,
            stall_steps: 5,
            damping_decrease: 0.3,
            damping_scale_min: 1e-3,
            damping_increase: 10.0,
            damping_scale_max: 1e8,
            active_set_passes: 4,
            bound_tolerance: 1e-10,
            rng_seed: 0,
            constraints: None,
            rest_posture: None,
        }
    }
}

impl SolverConfig {
    /// This config with another priority (builder-lite).
    #[must_use]
    pub fn with_priority(mut self, priority: Priority) -> Self {
        self.priority = priority;
        self
    }

    /// This config with linear constraints (builder-lite).
    #[must_use]
    pub fn with_constraints(mut self, constraints: LinearConstraints) -> Self {
        self.constraints = Some(constraints);
        self
    }

    /// This config with a rest posture (builder-lite).
    #[must_use]
    pub fn with_rest_posture(mut self, q: Vec<f64>, gain: f64) -> Self {
        self.rest_posture = Some(RestPosture { q, gain });
        self
    }

    /// This config with another restart seed (builder-lite).
    #[must_use]
    pub fn with_rng_seed(mut self, rng_seed: u64) -> Self {
        self.rng_seed = rng_seed;
        self
    }

    /// Checks every field's domain for a chain with `dof` joints.
    ///
    /// # Errors
    /// [`KinematicsError::InvalidConfig`] naming the first bad field.
    pub fn validate(&self, dof: usize) -> Result<(), KinematicsError> {
        let positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(KinematicsError::InvalidConfig {
                    field,
                    message: format!("must be finite and > 0, got {value}"),
                })
            }
        };
        positive("position_tolerance_m", self.position_tolerance_m)?;
        positive("orientation_tolerance_rad", self.orientation_tolerance_rad)?;
        positive("orientation_weight_m", self.orientation_weight_m)?;
        positive("damping_bias", self.damping_bias)?;
        positive("stall_tolerance_rad", self.stall_tolerance_rad)?;
        positive("min_relative_decrease", self.min_relative_decrease)?;
        positive("damping_scale_min", self.damping_scale_min)?;
        positive("bound_tolerance", self.bound_tolerance)?;
        let in_range = |field: &'static str, value: f64, ok: bool, what: &str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(KinematicsError::InvalidConfig {
                    field,
                    message: format!("must be {what}, got {value}"),
                })
            }
        };
        let d = self.damping_decrease;
        in_range("damping_decrease", d, d > 0.0 && d < 1.0, "in (0, 1)")?;
        let u = self.damping_increase;
        in_range("damping_increase", u, u > 1.0, "finite and > 1")?;
        let m = self.damping_scale_max;
        in_range(
            "damping_scale_max",
            m,
            m > self.damping_scale_min && m >= 1.0,
            "finite, >= 1 and above damping_scale_min",
        )?;
        for (field, value) in [
            ("max_iterations", self.max_iterations),
            ("stall_steps", self.stall_steps),
            ("active_set_passes", self.active_set_passes),
        ] {
            if value == 0 {
                return Err(KinematicsError::InvalidConfig {
                    field,
                    message: "must be at least 1".to_owned(),
                });
            }
        }
        if let Some(constraints) = &self.constraints {
            constraints.validate(dof)?;
        }
        if let Some(rest) = &self.rest_posture {
            if rest.q.len() != dof || rest.q.iter().any(|v| !v.is_finite()) {
                return Err(KinematicsError::InvalidConfig {
                    field: "rest_posture",
                    message: format!("needs {dof} finite values, got {:?}", rest.q),
                });
            }
            if !(rest.gain.is_finite() && (0.0..=1.0).contains(&rest.gain)) {
                return Err(KinematicsError::InvalidConfig {
                    field: "rest_posture.gain",
                    message: format!("must be in 0..=1, got {}", rest.gain),
                });
            }
        }
        Ok(())
    }
}

/// The solver's answer: always the best joint vector found, and whether it meets the
/// tolerances.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IkSolution {
    /// Joint vector (chain order), inside the limits and the linear constraints.
    pub q: Vec<f64>,
    /// Whether position and orientation errors are within the configured tolerances.
    pub converged: bool,
    /// Damped steps taken over all attempts.
    pub iterations: usize,
    /// Attempts started from random seeds (0: the caller's seed sufficed).
    pub restarts: usize,
    /// Distance between the reached and the target tip position (m).
    pub position_error_m: f64,
    /// Angle between the reached and the target orientation (rad): the rotation angle for
    /// [`Orientation::Full`], the angle between the axes for [`Orientation::Axis`], 0 for
    /// [`Orientation::None`].
    pub orientation_error_rad: f64,
}

/// The target after validation.
#[derive(Clone, Copy)]
enum OrientationTask {
    None,
    Full(DMat3),
    Axis { tip_axis: DVec3, target: DVec3 },
}

impl OrientationTask {
    fn n_rows(&self) -> usize {
        match self {
            Self::None => 0,
            Self::Full(_) => 3,
            Self::Axis { .. } => 2,
        }
    }
}

fn finite3(what: &str, v: DVec3) -> Result<(), KinematicsError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::InvalidTarget {
            message: format!("{what} is not finite: {v}"),
        })
    }
}

fn validate_target(target: &IkTarget) -> Result<OrientationTask, KinematicsError> {
    finite3("position", target.position)?;
    match target.orientation {
        Orientation::None => Ok(OrientationTask::None),
        Orientation::Full(rotation) => {
            if !rotation.is_finite() {
                return Err(KinematicsError::InvalidTarget {
                    message: "rotation is not finite".to_owned(),
                });
            }
            let gram = rotation.transpose() * rotation;
            let off = (gram - DMat3::IDENTITY).to_cols_array();
            let max_off = off.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if max_off > 1e-6 || rotation.determinant() <= 0.0 {
                return Err(KinematicsError::InvalidTarget {
                    message: format!(
                        "rotation is not a proper rotation (|R^T R - I| = {max_off:e}, det = {})",
                        rotation.determinant()
                    ),
                });
            }
            Ok(OrientationTask::Full(rotation))
        }
        Orientation::Axis { tip_axis, target } => {
            finite3("tip_axis", tip_axis)?;
            finite3("axis target", target)?;
            let (Some(tip_axis), Some(target)) = (tip_axis.try_normalize(), target.try_normalize())
            else {
                return Err(KinematicsError::InvalidTarget {
                    message: "tip_axis and axis target must be non-zero".to_owned(),
                });
            };
            Ok(OrientationTask::Axis { tip_axis, target })
        }
    }
}

/// Rotation vector (axis times angle, angle in [0, pi]) of a rotation matrix.
fn rotation_vector(rotation: DMat3) -> DVec3 {
    let mut quat = glam::DQuat::from_mat3(&rotation);
    if quat.w < 0.0 {
        quat = -quat;
    }
    let v = DVec3::new(quat.x, quat.y, quat.z);
    let s = v.length();
    if s < 1e-300 {
        return DVec3::ZERO;
    }
    v * (2.0 * s.atan2(quat.w) / s)
}

/// The cartesian errors at a pose.
#[derive(Debug, Clone, Copy)]
struct Residual {
    position: DVec3,
    /// Rotation vector (base frame) that would bring the tip onto the target orientation.
    rotation: DVec3,
    position_error_m: f64,
    orientation_error_rad: f64,
}

fn residual(task: &OrientationTask, target_position: DVec3, pose: &DAffine3) -> Residual {
    let position = target_position - pose.translation;
    let (rotation, angle) = match *task {
        OrientationTask::None => (DVec3::ZERO, 0.0),
        OrientationTask::Full(target) => {
            let r = rotation_vector(target * pose.matrix3.transpose());
            (r, r.length())
        }
        OrientationTask::Axis { tip_axis, target } => {
            let current = pose.matrix3 * tip_axis;
            let cross = current.cross(target);
            let s = cross.length();
            let c = current.dot(target);
            let angle = s.atan2(c);
            let r = if s > 1e-300 {
                cross * (angle / s)
            } else if c > 0.0 {
                DVec3::ZERO
            } else {
                current.any_orthonormal_vector() * std::f64::consts::PI
            };
            (r, angle)
        }
    };
    Residual {
        position,
        rotation,
        position_error_m: position.length(),
        orientation_error_rad: angle,
    }
}

/// In-place Cholesky of a symmetric positive definite `m x m` matrix (row-major, lower part
/// used), then solves for each right-hand side. Returns false if not positive definite.
fn cholesky(a: &mut [f64], m: usize) -> bool {
    for j in 0..m {
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= a[j * m + k] * a[j * m + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let mut s = a[i * m + j];
            for k in 0..j {
                s -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = s / d;
        }
    }
    true
}

fn cholesky_solve(l: &[f64], m: usize, b: &mut [f64]) {
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * m + k] * b[k];
        }
        b[i] = s / l[i * m + i];
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= l[k * m + i] * b[k];
        }
        b[i] = s / l[i * m + i];
    }
}

/// Buffers for one solve, allocated once.
struct Work {
    n: usize,
    jac: Vec<[f64; 6]>,
    jac_trial: Vec<[f64; 6]>,
    /// Task rows, row-major `6 x n` (only the first rows used).
    rows: Vec<f64>,
    err: [f64; 6],
    /// Null-space projector of the position task, `n x n`.
    null: Vec<f64>,
    /// Orientation rows projected into that null space, `3 x n`.
    rows2: Vec<f64>,
    /// Orthonormal normals (row-major, `n_normals x n`) of the joint limits and linear
    /// constraints the current step pushes against; the step is confined to their complement.
    normals: Vec<f64>,
    n_normals: usize,
    dq: Vec<f64>,
    q_trial: Vec<f64>,
    /// Position-first scratch: `A1^-1 J1` per joint, the projected rest pull, the secondary step.
    inv_j1: Vec<[f64; 3]>,
    z_projected: Vec<f64>,
    dq2: Vec<f64>,
}

/// Builds the task rows at the current pose: rows 0..3 position, then 0, 2 or 3 orientation
/// rows (scaled by `ori_scale`). Returns the number of rows.
fn build_rows(
    work: &mut Work,
    task: &OrientationTask,
    pose: &DAffine3,
    res: &Residual,
    ori_scale: f64,
) -> usize {
    let n = work.n;
    for j in 0..n {
        let col = work.jac[j];
        for r in 0..3 {
            work.rows[r * n + j] = col[r];
        }
    }
    work.err[0] = res.position.x;
    work.err[1] = res.position.y;
    work.err[2] = res.position.z;
    let basis: [DVec3; 3];
    let m2 = match *task {
        OrientationTask::None => return 3,
        OrientationTask::Full(_) => {
            basis = [DVec3::X, DVec3::Y, DVec3::Z];
            3
        }
        OrientationTask::Axis { tip_axis, .. } => {
            let (b1, b2) = (pose.matrix3 * tip_axis).any_orthonormal_pair();
            basis = [b1, b2, DVec3::ZERO];
            2
        }
    };
    for (k, b) in basis.iter().take(m2).enumerate() {
        for j in 0..n {
            let col = work.jac[j];
            work.rows[(3 + k) * n + j] = ori_scale * (b.x * col[3] + b.y * col[4] + b.z * col[5]);
        }
        work.err[3 + k] = ori_scale * b.dot(res.rotation);
    }
    3 + m2
}

/// `dq = R^T (R R^T + mu I)^-1 e` for rows `r0..r0+m` of `rows` (row-major, `n` columns), with
/// optional null-space motion `z`: `dq += z - R^T (R R^T + mu I)^-1 R z`. Returns false when the
/// system is not positive definite.
fn damped_step(
    rows: &[f64],
    n: usize,
    m: usize,
    err: &[f64],
    mu: f64,
    z: Option<&[f64]>,
    dq: &mut [f64],
) -> bool {
    let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
    let row = |i: usize| &rows[i * n..(i + 1) * n];
    let mut a = [0.0; 36];
    for i in 0..m {
        for k in 0..=i {
            let s = dot(row(i), row(k));
            a[i * m + k] = s;
            a[k * m + i] = s;
        }
        a[i * m + i] += mu;
    }
    if !cholesky(&mut a[..m * m], m) {
        return false;
    }
    let mut y = [0.0; 6];
    y[..m].copy_from_slice(&err[..m]);
    if let Some(z) = z {
        for (i, yi) in y.iter_mut().enumerate().take(m) {
            *yi -= dot(row(i), z);
        }
    }
    cholesky_solve(&a[..m * m], m, &mut y[..m]);
    match z {
        Some(z) => dq.copy_from_slice(z),
        None => dq.iter_mut().for_each(|d| *d = 0.0),
    }
    for (i, yi) in y.iter().enumerate().take(m) {
        for (d, r) in dq.iter_mut().zip(row(i)) {
            *d += r * yi;
        }
    }
    true
}

/// Position-first step: `dq1` from the position rows, then the orientation rows solved in the
/// position task's (damped) null space, then the rest posture in what is left.
fn priority_step(work: &mut Work, m: usize, mu1: f64, mu2: f64, z: Option<&[f64]>) -> bool {
    let n = work.n;
    let m2 = m - 3;
    // A1^-1 via Cholesky of the 3 x 3 system.
    let mut a1 = [0.0; 9];
    for i in 0..3 {
        for k in 0..=i {
            let s: f64 = (0..n)
                .map(|j| work.rows[i * n + j] * work.rows[k * n + j])
                .sum();
            a1[i * 3 + k] = s;
            a1[k * 3 + i] = s;
        }
        a1[i * 3 + i] += mu1;
    }
    if !cholesky(&mut a1, 3) {
        return false;
    }
    // dq1 = J1^T A1^-1 e1
    let mut y1 = [work.err[0], work.err[1], work.err[2]];
    cholesky_solve(&a1, 3, &mut y1);
    for j in 0..n {
        work.dq[j] = (0..3).map(|i| work.rows[i * n + j] * y1[i]).sum();
    }
    // N1 = I - J1^T A1^-1 J1: column c of A1^-1 J1 solved per joint.
    let inv_j1 = &mut work.inv_j1;
    for (j, col) in inv_j1.iter_mut().enumerate() {
        let mut c = [work.rows[j], work.rows[n + j], work.rows[2 * n + j]];
        cholesky_solve(&a1, 3, &mut c);
        *col = c;
    }
    for r in 0..n {
        for c in 0..n {
            let s: f64 = (0..3).map(|i| work.rows[i * n + r] * inv_j1[c][i]).sum();
            work.null[r * n + c] = if r == c { 1.0 - s } else { -s };
        }
    }
    let mut z_projected = std::mem::take(&mut work.z_projected);
    if let Some(z) = z {
        for (r, zp) in z_projected.iter_mut().enumerate() {
            *zp = (0..n).map(|c| work.null[r * n + c] * z[c]).sum();
        }
    }
    if m2 == 0 {
        if z.is_some() {
            for (d, zp) in work.dq.iter_mut().zip(&z_projected) {
                *d += zp;
            }
        }
        work.z_projected = z_projected;
        return true;
    }
    // J2N = J2 N1 and r2 = e2 - J2 dq1.
    let mut r2 = [0.0; 3];
    for k in 0..m2 {
        let row = &work.rows[(3 + k) * n..(4 + k) * n];
        r2[k] = work.err[3 + k] - (0..n).map(|j| row[j] * work.dq[j]).sum::<f64>();
        for c in 0..n {
            work.rows2[k * n + c] = (0..n).map(|j| row[j] * work.null[j * n + c]).sum();
        }
    }
    let mut dq2 = std::mem::take(&mut work.dq2);
    let z_opt = z.map(|_| z_projected.as_slice());
    let ok = damped_step(&work.rows2, n, m2, &r2, mu2, z_opt, &mut dq2);
    if ok {
        for (d, d2) in work.dq.iter_mut().zip(&dq2) {
            *d += d2;
        }
    }
    work.z_projected = z_projected;
    work.dq2 = dq2;
    ok
}

/// Removes from `v` its components along the first `n_normals` rows of `normals`.
fn remove_normals(normals: &[f64], n_normals: usize, v: &mut [f64]) {
    let n = v.len();
    for u in normals.chunks_exact(n).take(n_normals) {
        let d: f64 = u.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
        for (x, ui) in v.iter_mut().zip(u) {
            *x -= d * ui;
        }
    }
}

/// Adds the direction `v` to the orthonormal normals (Gram-Schmidt); false if it is already in
/// their span (or there is no room).
fn add_normal(work: &mut Work, v: &[f64]) -> bool {
    let n = work.n;
    if work.n_normals >= n {
        return false;
    }
    let norm0: f64 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let start = work.n_normals * n;
    let (done, rest) = work.normals.split_at_mut(start);
    let u = &mut rest[..n];
    u.copy_from_slice(v);
    remove_normals(done, work.n_normals, u);
    let norm: f64 = u.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm <= 1e-9 * norm0 {
        return false;
    }
    u.iter_mut().for_each(|x| *x /= norm);
    work.n_normals += 1;
    true
}

fn sample_seed(
    rng: &mut ChaCha8Rng,
    limits: &[JointLimits],
    constraints: Option<&LinearConstraints>,
    q: &mut [f64],
) {
    for _ in 0..1000 {
        for (value, limit) in q.iter_mut().zip(limits) {
            let lower = if limit.lower.is_finite() {
                limit.lower
            } else {
                -std::f64::consts::PI
            };
            let upper = if limit.upper.is_finite() {
                limit.upper
            } else {
                std::f64::consts::PI
            };
            let (mut lower, mut upper) = (lower.min(upper), upper.max(lower));
            if !(upper - lower).is_finite() {
                // A span too wide for the sampler (e.g. -1e308..1e308): sample one turn.
                (lower, upper) = (
                    (-std::f64::consts::PI).clamp(lower, upper),
                    std::f64::consts::PI.clamp(lower, upper),
                );
            }
            *value = if upper > lower {
                rng.random_range(lower..upper)
            } else {
                lower
            };
        }
        if constraints.is_none_or(|c| c.is_satisfied(q, 0.0)) {
            return;
        }
    }
    if let Some(c) = constraints {
        c.project(q, limits);
    }
}

fn project(q: &mut [f64], limits: &[JointLimits], constraints: Option<&LinearConstraints>) {
    match constraints {
        Some(c) if !c.rows.is_empty() => {
            c.project(q, limits);
        }
        _ => {
            for (value, limit) in q.iter_mut().zip(limits) {
                *value = limit.clamp(*value);
            }
        }
    }
}

/// The outcome of one attempt.
struct Attempt {
    converged: bool,
    position_error_m: f64,
    orientation_error_rad: f64,
}

/// Solves the inverse kinematics of `kinematics` for `target`, starting from `seed`.
///
/// Deterministic: the result is a pure function of the arguments (restart seeds come from a
/// ChaCha8 generator seeded with [`SolverConfig::rng_seed`]). An unreachable target gives the
/// best joint vector found with `converged == false`.
///
/// ```
/// use icub_kinematics::{icub, solve, IkTarget, Kinematics, SolverConfig};
/// let arm = icub::left_arm_v2()?;
/// let goal = arm.forward(&[-0.5, 0.6, 0.3, 0.9, 0.1, -0.2, 0.1])?;
/// let solution = solve(&arm, &IkTarget::pose(&goal), &[0.0; 7], &icub::left_arm_v2_solver_config())?;
/// assert!(solution.converged && solution.position_error_m < 1e-5);
/// # Ok::<(), icub_kinematics::KinematicsError>(())
/// ```
///
/// # Errors
/// Only for invalid input: a `seed` of the wrong length or with non-finite values
/// ([`KinematicsError::WrongJointCount`], [`KinematicsError::NonFinite`]), a bad target
/// ([`KinematicsError::InvalidTarget`]) or config ([`KinematicsError::InvalidConfig`]).
pub fn solve<K: Kinematics + ?Sized>(
    kinematics: &K,
    target: &IkTarget,
    seed: &[f64],
    config: &SolverConfig,
) -> Result<IkSolution, KinematicsError> {
    let n = kinematics.dof();
    config.validate(n)?;
    let task = validate_target(target)?;
    if seed.len() != n {
        return Err(KinematicsError::WrongJointCount {
            what: "seed",
            expected: n,
            got: seed.len(),
        });
    }
    if let Some((idx, value)) = seed.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(KinematicsError::NonFinite {
            context: "seed".to_owned(),
            field: format!("seed[{idx}]"),
            value: *value,
        });
    }
    let limits = kinematics.limits();
    if limits.len() != n {
        return Err(KinematicsError::WrongJointCount {
            what: "limits of the kinematics",
            expected: n,
            got: limits.len(),
        });
    }
    if let Some(limit) = limits.iter().find(|l| l.lower.is_nan() || l.upper.is_nan()) {
        return Err(KinematicsError::InvalidLimits {
            joint: "(a joint of the kinematics)".to_owned(),
            lower: limit.lower,
            upper: limit.upper,
        });
    }
    let constraints = config.constraints.as_ref();
    let mut work = Work {
        n,
        jac: vec![[0.0; 6]; n],
        jac_trial: vec![[0.0; 6]; n],
        rows: vec![0.0; 6 * n],
        err: [0.0; 6],
        null: vec![0.0; n * n],
        rows2: vec![0.0; 3 * n],
        normals: vec![0.0; n * (n + 1)],
        n_normals: 0,
        dq: vec![0.0; n],
        q_trial: vec![0.0; n],
        inv_j1: vec![[0.0; 3]; n],
        z_projected: vec![0.0; n],
        dq2: vec![0.0; n],
    };
    let mut rng = ChaCha8Rng::seed_from_u64(config.rng_seed);
    let mut q = seed.to_vec();
    let mut best_q = q.clone();
    let mut best: Option<Attempt> = None;
    let mut iterations = 0;
    let mut restarts = 0;
    for attempt_idx in 0..=config.max_restarts {
        if attempt_idx > 0 {
            sample_seed(&mut rng, limits, constraints, &mut q);
            restarts += 1;
        }
        project(&mut q, limits, constraints);
        let attempt = run_attempt(
            kinematics,
            &task,
            target.position,
            config,
            &mut q,
            &mut work,
            &mut iterations,
        )?;
        let better = match &best {
            None => true,
            Some(b) => is_better(config, &attempt, b),
        };
        if better {
            best_q.copy_from_slice(&q);
            let done = attempt.converged;
            best = Some(attempt);
            if done {
                break;
            }
        }
    }
    let best = best.unwrap_or(Attempt {
        converged: false,
        position_error_m: f64::INFINITY,
        orientation_error_rad: f64::INFINITY,
    });
    Ok(IkSolution {
        q: best_q,
        converged: best.converged,
        iterations,
        restarts,
        position_error_m: best.position_error_m,
        orientation_error_rad: best.orientation_error_rad,
    })
}

fn is_better(config: &SolverConfig, a: &Attempt, b: &Attempt) -> bool {
    if a.converged != b.converged {
        return a.converged;
    }
    match config.priority {
        Priority::Weighted => {
            let w = config.orientation_weight_m;
            let ea = a.position_error_m.powi(2) + (w * a.orientation_error_rad).powi(2);
            let eb = b.position_error_m.powi(2) + (w * b.orientation_error_rad).powi(2);
            ea < eb
        }
        Priority::PositionFirst => {
            let tol = config.position_tolerance_m;
            let (a_ok, b_ok) = (a.position_error_m <= tol, b.position_error_m <= tol);
            if a_ok != b_ok {
                a_ok
            } else if a_ok {
                a.orientation_error_rad < b.orientation_error_rad
            } else {
                a.position_error_m < b.position_error_m
            }
        }
    }
}

/// One damped-least-squares descent from `q` (already feasible); leaves the attempt's best `q`
/// in `q`.
fn run_attempt<K: Kinematics + ?Sized>(
    kinematics: &K,
    task: &OrientationTask,
    target_position: DVec3,
    config: &SolverConfig,
    q: &mut [f64],
    work: &mut Work,
    iterations: &mut usize,
) -> Result<Attempt, KinematicsError> {
    let n = work.n;
    let limits = kinematics.limits();
    let constraints = config.constraints.as_ref();
    let tol_p = config.position_tolerance_m;
    let tol_o = config.orientation_tolerance_rad;
    let weighted = config.priority == Priority::Weighted || task.n_rows() == 0;
    let w = if weighted {
        config.orientation_weight_m
    } else {
        1.0
    };
    let merit =
        |r: &Residual| 0.5 * (r.position_error_m.powi(2) + (w * r.orientation_error_rad).powi(2));
    let mut pose = kinematics.jacobian(q, &mut work.jac)?;
    let mut res = residual(task, target_position, &pose);
    let mut scale = 1.0;
    let mut stalls = 0;
    let mut rest_pull = vec![0.0; n];
    let mut unit = vec![0.0; n];
    let converged = |r: &Residual| r.position_error_m <= tol_p && r.orientation_error_rad <= tol_o;
    for _ in 0..config.max_iterations {
        if converged(&res) {
            break;
        }
        *iterations += 1;
        // Active set: joints on a limit and linear constraints on their bound that the step
        // pushes against are removed from the step's space (their normals are projected out of
        // the task rows), and the step is solved again on that face; at most a few passes.
        work.n_normals = 0;
        let last_pass = config.active_set_passes - 1;
        for pass in 0..config.active_set_passes {
            let m = build_rows(work, task, &pose, &res, w);
            for r in 0..m {
                let (normals, rows) = (&work.normals, &mut work.rows);
                remove_normals(normals, work.n_normals, &mut rows[r * n..(r + 1) * n]);
            }
            if let Some(rest) = &config.rest_posture {
                for j in 0..n {
                    rest_pull[j] = rest.gain * (rest.q[j] - q[j]);
                }
                remove_normals(&work.normals, work.n_normals, &mut rest_pull);
            }
            let z = config.rest_posture.as_ref().map(|_| rest_pull.as_slice());
            let ok = if weighted {
                let e = merit(&res);
                let mu = scale * (e + config.damping_bias);
                damped_step(&work.rows, n, m, &work.err, mu, z, &mut work.dq)
            } else {
                let e1 = 0.5 * res.position_error_m.powi(2);
                let e2 = 0.5 * res.orientation_error_rad.powi(2);
                let mu1 = scale * (e1 + config.damping_bias);
                let mu2 = scale * (e2 + config.damping_bias);
                priority_step(work, m, mu1, mu2, z)
            };
            if !ok {
                work.dq.iter_mut().for_each(|d| *d = 0.0);
                break;
            }
            if pass == last_pass {
                break;
            }
            let mut any = false;
            for j in 0..n {
                let l = limits[j];
                let pushes_out =
                    (q[j] <= l.lower && work.dq[j] < 0.0) || (q[j] >= l.upper && work.dq[j] > 0.0);
                if pushes_out {
                    unit.iter_mut().for_each(|u| *u = 0.0);
                    unit[j] = 1.0;
                    any |= add_normal(work, &unit);
                }
            }
            if let Some(c) = constraints {
                for row in &c.rows {
                    let a = &row.coefficients;
                    let on_bound =
                        crate::constraints::dot(a, q) - row.bound >= -config.bound_tolerance;
                    if on_bound && crate::constraints::dot(a, &work.dq) > 0.0 {
                        any |= add_normal(work, a);
                    }
                }
            }
            if !any {
                break;
            }
        }
        for j in 0..n {
            work.q_trial[j] = q[j] + work.dq[j];
        }
        project(&mut work.q_trial, limits, constraints);
        let trial_pose = kinematics.jacobian(&work.q_trial, &mut work.jac_trial)?;
        let trial = residual(task, target_position, &trial_pose);
        let accept = if weighted {
            merit(&trial) < merit(&res)
        } else if res.position_error_m > tol_p {
            trial.position_error_m < res.position_error_m
        } else {
            trial.position_error_m <= tol_p
                && trial.orientation_error_rad < res.orientation_error_rad
        };
        if accept {
            let progress = if weighted {
                merit(&res) - merit(&trial) > config.min_relative_decrease * merit(&res)
            } else if res.position_error_m > tol_p {
                true
            } else {
                res.orientation_error_rad - trial.orientation_error_rad > config.stall_tolerance_rad
            };
            stalls = if progress { 0 } else { stalls + 1 };
            q.copy_from_slice(&work.q_trial);
            std::mem::swap(&mut work.jac, &mut work.jac_trial);
            pose = trial_pose;
            res = trial;
            scale = (scale * config.damping_decrease).max(config.damping_scale_min);
        } else {
            scale *= config.damping_increase;
        }
        if stalls >= config.stall_steps || scale > config.damping_scale_max {
            break;
        }
    }
    Ok(Attempt {
        converged: converged(&res),
        position_error_m: res.position_error_m,
        orientation_error_rad: res.orientation_error_rad,
    })
}

#[cfg(test)]
mod tests;
