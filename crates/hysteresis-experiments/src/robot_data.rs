//! D2 (paper Sect. 4.2): hand configurations e = (p, d) in the root frame and the joint angles q
//! of an arm ([`ArmDescription`]; the paper's is the iCub left arm,
//! [`ArmDescription::icub_left_v2`]) that reach them, produced by the cartesian solver as ground
//! truth.
//!
//! Each sample draws a target: a family (upper or lower, 1/2 each), a hand position uniform in a
//! box in front of the left shoulder and a grasp axis uniform in a cone around plus or minus the
//! nominal stick axis. The target orientation is built from the grasp axis and the family's
//! point-axis tilt ([`ArmDescription::grasp_orientation`]); the solver holds the position as its
//! primary task and minimises the orientation error in the null space, within the arm's joint
//! limits and linear constraints (iKin's for the iCub), as the iCub's own solver does. What is
//! recorded is the pose actually reached, e = FK(q): its position and grasp axis. A draw is kept
//! only if the position is within `position_tolerance_m` of the target and the arm's family
//! classifier puts the reached posture in the target's family; otherwise it is drawn again.
//!
//! The arm needs two solution families and a body frame ([`check_arm`]); its family 0 is the
//! paper's upper family (targets tilted by +psi), family 1 the lower ([`paper_family`]). So where each family survives is set by the arm's morphology
//! (Sect. 5.2), and the acceptance statistics say where.
//!
//! Sample `i` uses its own ChaCha8 stream (`seed`, stream `i`), so the dataset is the same on any
//! number of threads.

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;
use icub_kinematics::icub::Family;
use icub_kinematics::{IkTarget, Orientation, Priority, SolverConfig};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tool_use::ArmDescription;

use crate::ExperimentError;
use crate::dataset::check_unit;
use crate::io::{CsvTable, format_csv, read_text};

/// Column names of `robot_train.csv` and `robot_test.csv` for an arm of `dof` joints: `px`,
/// `py`, `pz`, `dx`, `dy`, `dz`, `q1` to `q{dof}`, `family`.
///
/// ```
/// let h = hysteresis_experiments::robot_data::robot_header(7);
/// assert_eq!(h.join(","), "px,py,pz,dx,dy,dz,q1,q2,q3,q4,q5,q6,q7,family");
/// ```
pub fn robot_header(dof: usize) -> Vec<String> {
    ["px", "py", "pz", "dx", "dy", "dz"]
        .into_iter()
        .map(str::to_owned)
        .chain((1..=dof).map(|j| format!("q{j}")))
        .chain(std::iter::once("family".to_owned()))
        .collect()
}

/// The paper's family of the arm's family index `index`: 0 is [`Family::Upper`], 1 is
/// [`Family::Lower`] (the iCub preset's classifier names them so: point axis up, down), other
/// indices none. The paper's pipeline keeps the paper's names in its files and results.
pub fn paper_family(index: usize) -> Option<Family> {
    match index {
        0 => Some(Family::Upper),
        1 => Some(Family::Lower),
        _ => None,
    }
}

/// The up direction of the arm's body frame, after checking that the arm fits the paper's
/// pipeline.
pub(crate) fn up_of(arm: &ArmDescription) -> Result<DVec3, ExperimentError> {
    check_arm(arm)?;
    Ok(arm.body_frame().expect("checked by check_arm").up)
}

/// Checks that `arm` fits the paper's pipeline (D2, Table 1, Fig. 9 right): two solution
/// families (upper and lower, [`paper_family`]) and a body frame (the targets' point-axis tilt
/// and the recorded point-axis heights are read along its up direction).
///
/// # Errors
/// [`ExperimentError::ToolUse`] with a [`tool_use::ToolUseError::Arm`] naming what is missing.
pub fn check_arm(arm: &ArmDescription) -> Result<(), ExperimentError> {
    let n = arm.families().n_families();
    if n != 2 {
        return Err(tool_use::ToolUseError::arm(
            "families",
            format!(
                "the paper's pipeline needs two solution families (upper, lower); arm `{}` has {n}",
                arm.name()
            ),
        )
        .into());
    }
    if arm.body_frame().is_none() {
        return Err(tool_use::ToolUseError::arm(
            "body_frame",
            format!(
                "the paper's pipeline needs a body frame (up, front); arm `{}` has none",
                arm.name()
            ),
        )
        .into());
    }
    Ok(())
}

/// One sample of D2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSample {
    /// Hand position p^L = FK(q) in the root frame (m).
    pub position: DVec3,
    /// Unit grasp axis d^L = FK(q) * the hand's grasp axis, in the root frame.
    pub axis: DVec3,
    /// Joint angles (rad), chain order (for the iCub: shoulder pitch, roll, yaw, elbow, wrist
    /// pronosupination, pitch, yaw); one per joint of the arm.
    pub q: Vec<f64>,
    /// The solution family whose target produced the sample (and in which the arm's family
    /// classifier puts the reached posture).
    pub family: Family,
}

impl RobotSample {
    /// The hand configuration e = (p, d) as six numbers, the IK ELM's parameter input.
    pub fn e(&self) -> [f64; 6] {
        let (p, d) = (self.position, self.axis);
        [p.x, p.y, p.z, d.x, d.y, d.z]
    }
}

/// How D2 is generated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotDataConfig {
    /// N_robot, the training samples; the paper's is 1000.
    pub n_train: usize,
    /// Test samples "produced in the same way"; the paper's is 300.
    pub n_test: usize,
    /// Seed of the training set's generator.
    pub seed_train: u64,
    /// Seed of the test set's generator.
    pub seed_test: u64,
    /// Lower corner of the box target positions are drawn from (root frame) (m).
    pub box_min_m: [f64; 3],
    /// Upper corner of that box (m).
    pub box_max_m: [f64; 3],
    /// The nominal stick axis in the root frame; target grasp axes lie around plus or minus it.
    pub stick_axis_root: DVec3,
    /// Half-angle of the cone of target grasp axes around plus or minus the stick axis (rad);
    /// 30 degrees.
    pub axis_cone_rad: f64,
    /// |psi|, the point axis' tilt out of the horizontal of the family targets (rad); the
    /// paper's is pi/4 ("an angle of either pi/4 or -pi/4", Sect. 4.2).
    pub psi_rad: f64,
    /// A draw is kept only if the reached position is this close to the target (m); 0.1 mm.
    pub position_tolerance_m: f64,
    /// Draws per sample before generation gives up with an error.
    pub max_draws_per_sample: usize,
    /// The solver's start posture (rad), one angle per joint of the arm (also its null-space
    /// rest posture).
    pub start_posture_rad: Vec<f64>,
    /// Gain of the null-space pull toward the start posture (0 disables it).
    pub rest_gain: f64,
    /// The cartesian solver (position-first; the arm's constraints are added by the generator).
    pub solver: SolverConfig,
}

impl RobotDataConfig {
    /// The project's reading of Sect. 4.2 (see `docs/REPRODUCTION.md`).
    pub fn paper() -> Self {
        let deg = |v: f64| v.to_radians();
        Self {
            n_train: 1000,
            n_test: 300,
            seed_train: 2,
            seed_test: 3,
            box_min_m: [-0.35, -0.40, -0.15],
            box_max_m: [-0.08, 0.02, 0.33],
            stick_axis_root: DVec3::Y,
            axis_cone_rad: deg(30.0),
            psi_rad: std::f64::consts::FRAC_PI_4,
            position_tolerance_m: 1e-4,
            max_draws_per_sample: 10_000,
            // A relaxed arm in front of the body: shoulder pitch -30, roll 30, yaw 0, elbow 50,
            // wrist neutral.
            start_posture_rad: vec![deg(-30.0), deg(30.0), 0.0, deg(50.0), 0.0, 0.0, 0.0],
            rest_gain: 0.0,
            solver: SolverConfig {
                priority: Priority::PositionFirst,
                max_restarts: 5,
                ..SolverConfig::default()
            },
        }
    }

    /// Checks the values that do not depend on the arm (see [`RobotDataConfig::validate_for`]).
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let field = |f: &str| format!("{prefix}.{f}");
        if self.start_posture_rad.iter().any(|v| !v.is_finite()) {
            return Err(ExperimentError::config(
                field("start_posture_rad"),
                "must be finite",
            ));
        }
        if self.n_train == 0 {
            return Err(ExperimentError::config(
                field("n_train"),
                "must be at least 1",
            ));
        }
        for i in 0..3 {
            let (lo, hi) = (self.box_min_m[i], self.box_max_m[i]);
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(ExperimentError::config(
                    field("box_min_m"),
                    format!("axis {i}: need finite min < max, got [{lo}, {hi}]"),
                ));
            }
        }
        if !(self.stick_axis_root.is_finite() && self.stick_axis_root.length() > 1e-9) {
            return Err(ExperimentError::config(
                field("stick_axis_root"),
                "must be a finite, non-zero vector",
            ));
        }
        if !(self.axis_cone_rad.is_finite()
            && (0.0..std::f64::consts::FRAC_PI_2).contains(&self.axis_cone_rad))
        {
            return Err(ExperimentError::config(
                field("axis_cone_rad"),
                "must lie in [0, pi/2)",
            ));
        }
        if !(self.psi_rad.is_finite()
            && self.psi_rad > 0.0
            && self.psi_rad < std::f64::consts::FRAC_PI_2)
        {
            return Err(ExperimentError::config(
                field("psi_rad"),
                "must lie in (0, pi/2)",
            ));
        }
        if !(self.position_tolerance_m.is_finite() && self.position_tolerance_m > 0.0) {
            return Err(ExperimentError::config(
                field("position_tolerance_m"),
                "must be > 0",
            ));
        }
        if self.max_draws_per_sample == 0 {
            return Err(ExperimentError::config(
                field("max_draws_per_sample"),
                "must be at least 1",
            ));
        }
        if !(self.rest_gain.is_finite() && (0.0..=1.0).contains(&self.rest_gain)) {
            return Err(ExperimentError::config(
                field("rest_gain"),
                "must lie in [0, 1]",
            ));
        }
        Ok(())
    }

    /// [`RobotDataConfig::validate`], then the values against `arm`: the start posture's
    /// length and the solver config with the arm's constraints.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field, [`ExperimentError::Posture`] for a start
    /// posture of the wrong length.
    pub fn validate_for(&self, prefix: &str, arm: &ArmDescription) -> Result<(), ExperimentError> {
        self.validate(prefix)?;
        ExperimentError::check_dof(
            arm,
            format!("{prefix}.start_posture_rad"),
            &self.start_posture_rad,
        )?;
        self.solver_config(arm)
            .validate(arm.dof())
            .map_err(|e| ExperimentError::config(format!("{prefix}.solver"), e.to_string()))
    }

    /// The solver config actually used: this one's, plus the arm's constraints (none if it has
    /// none) and the rest posture.
    pub fn solver_config(&self, arm: &ArmDescription) -> SolverConfig {
        let mut cfg = arm.solver_config(&self.solver);
        if self.rest_gain > 0.0 {
            cfg = cfg.with_rest_posture(self.start_posture_rad.to_vec(), self.rest_gain);
        }
        cfg
    }
}

/// Per-family generation statistics.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FamilyStats {
    /// Target draws of this family.
    pub draws: usize,
    /// Draws whose position was reached (within the tolerance).
    pub position_reached: usize,
    /// Draws kept (position reached and point axis on the family's side).
    pub accepted: usize,
    /// `accepted / draws`.
    pub acceptance_rate: f64,
    /// Kept samples by target grasp-axis sign: [+stick axis, -stick axis].
    pub accepted_by_axis_sign: [usize; 2],
    /// Kept samples per height bin (root z, bins of `HEIGHT_BIN_M` from the box's bottom).
    pub accepted_by_height: Vec<usize>,
    /// Lowest and highest kept hand height (m).
    pub height_range_m: [f64; 2],
    /// Mean angle between the target and the reached grasp axis of the kept samples (rad)
    /// (position-first solving trades orientation for position).
    pub mean_axis_deviation_rad: f64,
    /// Mean tilt of the reached point axis out of the horizontal of the kept samples (rad)
    /// (the targets ask for plus or minus `psi_rad`).
    pub mean_point_tilt_rad: f64,
}

/// Height bins of the statistics (m).
pub const HEIGHT_BIN_M: f64 = 0.05;

/// Statistics of one generated set.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotDataStats {
    /// By family name (`upper`, `lower`).
    pub families: BTreeMap<String, FamilyStats>,
    /// Bottom edges of the height bins (m).
    pub height_bins_m: Vec<f64>,
}

/// The outcome of one draw.
struct Draw {
    family: Family,
    /// Angle between target and reached grasp axis (rad).
    axis_deviation: f64,
    /// Tilt of the reached point axis out of the horizontal (rad).
    point_tilt: f64,
    axis_sign: usize,
    reached: bool,
    sample: Option<RobotSample>,
}

/// A unit vector uniform in the cone of half-angle `half_angle` around the unit vector `c`.
fn sample_cone<R: Rng + ?Sized>(c: DVec3, half_angle: f64, rng: &mut R) -> DVec3 {
    let cos_t = 1.0 - rng.random::<f64>() * (1.0 - half_angle.cos());
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * rng.random::<f64>();
    let (u, v) = c.any_orthonormal_pair();
    (c * cos_t + (u * phi.cos() + v * phi.sin()) * sin_t).normalize()
}

fn one_draw<R: Rng + ?Sized>(
    cfg: &RobotDataConfig,
    solver: &SolverConfig,
    arm: &ArmDescription,
    up: DVec3,
    rng: &mut R,
) -> Result<Draw, ExperimentError> {
    let family = if rng.random_bool(0.5) {
        Family::Upper
    } else {
        Family::Lower
    };
    let mut p = [0.0; 3];
    for (i, v) in p.iter_mut().enumerate() {
        *v = rng.random_range(cfg.box_min_m[i]..cfg.box_max_m[i]);
    }
    let target_pos = DVec3::from(p);
    let axis_sign = usize::from(rng.random_bool(0.5));
    let centre = cfg.stick_axis_root.normalize() * if axis_sign == 0 { 1.0 } else { -1.0 };
    let d = sample_cone(centre, cfg.axis_cone_rad, rng);
    let psi = match family {
        Family::Upper => cfg.psi_rad,
        Family::Lower => -cfg.psi_rad,
    };
    let rotation = arm
        .grasp_orientation(d, psi)
        .map_err(|e| ExperimentError::config("robot_data.stick_axis_root", e.to_string()))?;
    let target = IkTarget {
        position: target_pos,
        orientation: Orientation::Full(rotation),
    };
    let chain = arm.chain();
    let sol = icub_kinematics::solve(chain, &target, &cfg.start_posture_rad, solver)?;
    let reached = sol.position_error_m <= cfg.position_tolerance_m;
    let pose = chain.forward(&sol.q)?;
    let hand = arm.hand();
    let reached_axis = (pose.matrix3 * hand.grasp_axis).normalize();
    let axis_deviation = reached_axis.angle_between(d);
    let point_tilt = (pose.matrix3 * hand.point_axis)
        .dot(up)
        .clamp(-1.0, 1.0)
        .asin()
        .abs();
    let reached_family = arm
        .families()
        .classify(&pose, &sol.q)
        .and_then(paper_family);
    let sample = (reached && reached_family == Some(family)).then_some(RobotSample {
        position: pose.translation,
        axis: reached_axis,
        q: sol.q,
        family,
    });
    Ok(Draw {
        family,
        axis_deviation,
        point_tilt,
        axis_sign,
        reached,
        sample,
    })
}

/// Generates `n` samples of `arm` with generator seed `seed` (sample `i` on stream `i`), in
/// parallel.
///
/// # Errors
/// [`ExperimentError::Posture`] for a start posture of the wrong length, the errors of
/// [`check_arm`], [`ExperimentError::Generation`] if a
/// sample needs more than `max_draws_per_sample` draws, or a kinematics error of the solver.
pub fn generate_robot_dataset(
    cfg: &RobotDataConfig,
    arm: &ArmDescription,
    n: usize,
    seed: u64,
) -> Result<(Vec<RobotSample>, RobotDataStats), ExperimentError> {
    let up = up_of(arm)?;
    ExperimentError::check_dof(arm, "robot_data.start_posture_rad", &cfg.start_posture_rad)?;
    let solver = cfg.solver_config(arm);
    let per_sample: Vec<Result<(RobotSample, Vec<Draw>), ExperimentError>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            let mut draws = Vec::new();
            for _ in 0..cfg.max_draws_per_sample {
                let mut draw = one_draw(cfg, &solver, arm, up, &mut rng)?;
                if let Some(sample) = draw.sample.take() {
                    draws.push(draw);
                    return Ok((sample, draws));
                }
                draws.push(draw);
            }
            Err(ExperimentError::Generation {
                what: format!("robot sample {i} (seed {seed})"),
                reason: format!(
                    "no acceptable draw in {} tries: is the target box reachable?",
                    cfg.max_draws_per_sample
                ),
            })
        })
        .collect();
    let n_bins = ((cfg.box_max_m[2] - cfg.box_min_m[2]) / HEIGHT_BIN_M).ceil() as usize;
    let mut stats = RobotDataStats {
        height_bins_m: (0..n_bins)
            .map(|b| cfg.box_min_m[2] + b as f64 * HEIGHT_BIN_M)
            .collect(),
        ..RobotDataStats::default()
    };
    for fam in ["upper", "lower"] {
        stats.families.insert(
            fam.to_owned(),
            FamilyStats {
                accepted_by_height: vec![0; n_bins],
                height_range_m: [f64::INFINITY, f64::NEG_INFINITY],
                ..FamilyStats::default()
            },
        );
    }
    let mut samples = Vec::with_capacity(n);
    for result in per_sample {
        let (sample, draws) = result?;
        for d in &draws {
            let st = stats
                .families
                .get_mut(d.family.name())
                .expect("both families");
            st.draws += 1;
            st.position_reached += usize::from(d.reached);
        }
        let last = draws.last().expect("an accepted sample has a draw");
        let st = stats
            .families
            .get_mut(sample.family.name())
            .expect("both families");
        st.accepted += 1;
        st.accepted_by_axis_sign[last.axis_sign] += 1;
        let z = sample.position.z;
        let bin =
            (((z - cfg.box_min_m[2]) / HEIGHT_BIN_M).floor().max(0.0) as usize).min(n_bins - 1);
        st.accepted_by_height[bin] += 1;
        st.height_range_m = [st.height_range_m[0].min(z), st.height_range_m[1].max(z)];
        st.mean_axis_deviation_rad += last.axis_deviation;
        st.mean_point_tilt_rad += last.point_tilt;
        samples.push(sample);
    }
    for st in stats.families.values_mut() {
        if st.accepted > 0 {
            st.mean_axis_deviation_rad /= st.accepted as f64;
            st.mean_point_tilt_rad /= st.accepted as f64;
        }
        st.acceptance_rate = if st.draws > 0 {
            st.accepted as f64 / st.draws as f64
        } else {
            0.0
        };
    }
    Ok((samples, stats))
}

/// Formats D2 of `arm` as CSV ([`robot_header`] of the arm's joint count).
///
/// # Errors
/// [`ExperimentError::Posture`] for a sample whose joint vector does not fit the arm.
pub fn robot_csv(arm: &ArmDescription, samples: &[RobotSample]) -> Result<String, ExperimentError> {
    let dof = arm.dof();
    let mut rows: Vec<Vec<f64>> = Vec::with_capacity(samples.len());
    for (i, s) in samples.iter().enumerate() {
        ExperimentError::check_dof(arm, format!("robot sample {i}"), &s.q)?;
        let mut r = Vec::with_capacity(6 + dof);
        r.extend_from_slice(&s.e());
        r.extend_from_slice(&s.q);
        rows.push(r);
    }
    let header = robot_header(dof);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    Ok(format_csv(
        &header,
        rows.iter()
            .zip(samples)
            .map(|(r, s)| (&r[..], Some(s.family.name()))),
    ))
}

/// Parses D2 of `arm` from CSV text (`path` names the source in errors).
///
/// # Errors
/// [`ExperimentError::Dataset`] naming the line of a wrong header (one `q` column per joint of
/// the arm), a non-finite number, a non-unit grasp axis or an unknown family.
pub fn parse_robot_csv(
    path: &Path,
    text: &str,
    arm: &ArmDescription,
) -> Result<Vec<RobotSample>, ExperimentError> {
    let dof = arm.dof();
    let header = robot_header(dof);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let table = CsvTable::parse(path, text, &header)?;
    (0..table.rows.len())
        .map(|i| {
            let v = (0..6 + dof)
                .map(|c| table.number(i, c))
                .collect::<Result<Vec<f64>, _>>()?;
            let axis = DVec3::new(v[3], v[4], v[5]);
            check_unit(&table, i, axis.length())?;
            let family: Family = table.rows[i].1[6 + dof].parse().map_err(
                |e: icub_kinematics::KinematicsError| ExperimentError::Dataset {
                    path: table.path.clone(),
                    line: table.rows[i].0,
                    reason: e.to_string(),
                },
            )?;
            Ok(RobotSample {
                position: DVec3::new(v[0], v[1], v[2]),
                axis,
                q: v[6..].to_vec(),
                family,
            })
        })
        .collect()
}

/// Reads D2 of `arm` from a file.
///
/// # Errors
/// As [`parse_robot_csv`], plus [`ExperimentError::Io`].
pub fn read_robot_csv(
    path: &Path,
    arm: &ArmDescription,
) -> Result<Vec<RobotSample>, ExperimentError> {
    parse_robot_csv(path, &read_text(path)?, arm)
}
