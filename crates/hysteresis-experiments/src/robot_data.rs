//! D2 (paper Sect. 4.2): hand configurations e = (p, d) in the root frame and the iCub left-arm
//! joint angles q that reach them, produced by the cartesian solver as ground truth.
//!
//! Each sample draws a target: a family (upper or lower, 1/2 each), a hand position uniform in a
//! box in front of the left shoulder and a grasp axis uniform in a cone around plus or minus the
//! nominal stick axis. The target orientation is built from the grasp axis and the family
//! (`icub_kinematics::icub::grasp_orientation`); the solver holds the position as its primary
//! task and minimises the orientation error in the null space, within iKin's joint limits and
//! linear constraints, as the iCub's own solver does. What is recorded is the pose actually
//! reached, e = FK(q): its position and grasp axis. A draw is kept only if the position is
//! within `position_tolerance_m` of the target and the reached point axis tilts the family's way;
//! otherwise it is drawn again. So where each family survives is set by the arm's morphology
//! (Sect. 5.2), and the acceptance statistics say where.
//!
//! Sample `i` uses its own ChaCha8 stream (`seed`, stream `i`), so the dataset is the same on any
//! number of threads.

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;
use icub_kinematics::icub::{self, Family};
use icub_kinematics::{Chain, IkTarget, Orientation, Priority, SolverConfig};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::dataset::check_unit;
use crate::io::{CsvTable, format_csv, read_text};

/// Column names of `robot_train.csv` and `robot_test.csv`.
pub const ROBOT_HEADER: [&str; 14] = [
    "px", "py", "pz", "dx", "dy", "dz", "q1", "q2", "q3", "q4", "q5", "q6", "q7", "family",
];

/// One sample of D2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotSample {
    /// Hand position p^L = FK(q) in the root frame (m).
    pub position: DVec3,
    /// Unit grasp axis d^L = FK(q) * hand y in the root frame.
    pub axis: DVec3,
    /// Joint angles (rad), chain order (shoulder pitch, roll, yaw, elbow, wrist
    /// pronosupination, pitch, yaw).
    pub q: [f64; 7],
    /// The solution family whose target produced the sample (and whose sign the reached point
    /// axis has).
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
    /// The solver's start posture (rad) (also its null-space rest posture).
    pub start_posture_rad: [f64; 7],
    /// Gain of the null-space pull toward the start posture (0 disables it).
    pub rest_gain: f64,
    /// The cartesian solver (position-first; iKin's constraints are added by the generator).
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
            start_posture_rad: [deg(-30.0), deg(30.0), 0.0, deg(50.0), 0.0, 0.0, 0.0],
            rest_gain: 0.0,
            solver: SolverConfig {
                priority: Priority::PositionFirst,
                max_restarts: 5,
                ..SolverConfig::default()
            },
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let field = |f: &str| format!("{prefix}.{f}");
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
        self.solver_config()
            .validate(7)
            .map_err(|e| ExperimentError::config(field("solver"), e.to_string()))
    }

    /// The solver config actually used: this one's, plus iKin's constraints and the rest posture.
    pub fn solver_config(&self) -> SolverConfig {
        let mut cfg = self.solver.clone();
        cfg.constraints = Some(icub::left_arm_v2_constraints());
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
    chain: &Chain,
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
    let rotation = icub::grasp_orientation_with_psi(d, psi)
        .map_err(|e| ExperimentError::config("robot_data.stick_axis_root", e.to_string()))?;
    let target = IkTarget {
        position: target_pos,
        orientation: Orientation::Full(rotation),
    };
    let sol = icub_kinematics::solve(chain, &target, &cfg.start_posture_rad, solver)?;
    let reached = sol.position_error_m <= cfg.position_tolerance_m;
    let pose = chain.forward(&sol.q)?;
    let reached_axis = (pose.matrix3 * icub::GRASP_AXIS).normalize();
    let axis_deviation = reached_axis.angle_between(d);
    let point_tilt = (pose.matrix3 * icub::POINT_AXIS)
        .z
        .clamp(-1.0, 1.0)
        .asin()
        .abs();
    let sample = (reached && icub::family_of(&pose.matrix3) == Some(family)).then(|| {
        let mut q = [0.0; 7];
        q.copy_from_slice(&sol.q);
        RobotSample {
            position: pose.translation,
            axis: reached_axis,
            q,
            family,
        }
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

/// Generates `n` samples with generator seed `seed` (sample `i` on stream `i`), in parallel.
///
/// # Errors
/// [`ExperimentError::Generation`] if a sample needs more than `max_draws_per_sample` draws, or
/// a kinematics error of the solver.
pub fn generate_robot_dataset(
    cfg: &RobotDataConfig,
    chain: &Chain,
    n: usize,
    seed: u64,
) -> Result<(Vec<RobotSample>, RobotDataStats), ExperimentError> {
    let solver = cfg.solver_config();
    let per_sample: Vec<Result<(RobotSample, Vec<Draw>), ExperimentError>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            let mut draws = Vec::new();
            for _ in 0..cfg.max_draws_per_sample {
                let mut draw = one_draw(cfg, &solver, chain, &mut rng)?;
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
                .get_mut(family_name(d.family))
                .expect("both families");
            st.draws += 1;
            st.position_reached += usize::from(d.reached);
        }
        let last = draws.last().expect("an accepted sample has a draw");
        let st = stats
            .families
            .get_mut(family_name(sample.family))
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

/// The lower-case name of a family, as written in the CSV files.
pub fn family_name(family: Family) -> &'static str {
    match family {
        Family::Upper => "upper",
        Family::Lower => "lower",
    }
}

/// Formats D2 as CSV.
pub fn robot_csv(samples: &[RobotSample]) -> String {
    let rows: Vec<[f64; 13]> = samples
        .iter()
        .map(|s| {
            let mut r = [0.0; 13];
            r[..6].copy_from_slice(&s.e());
            r[6..].copy_from_slice(&s.q);
            r
        })
        .collect();
    format_csv(
        &ROBOT_HEADER,
        rows.iter()
            .zip(samples)
            .map(|(r, s)| (&r[..], Some(family_name(s.family)))),
    )
}

/// Parses D2 from CSV text (`path` names the source in errors).
///
/// # Errors
/// [`ExperimentError::Dataset`] naming the line of a wrong header, a non-finite number, a
/// non-unit grasp axis or an unknown family.
pub fn parse_robot_csv(path: &Path, text: &str) -> Result<Vec<RobotSample>, ExperimentError> {
    let table = CsvTable::parse(path, text, &ROBOT_HEADER)?;
    (0..table.rows.len())
        .map(|i| {
            let v: [f64; 13] = table.numbers(i, 0..13)?;
            let axis = DVec3::new(v[3], v[4], v[5]);
            check_unit(&table, i, axis.length())?;
            let family = match table.rows[i].1[13].as_str() {
                "upper" => Family::Upper,
                "lower" => Family::Lower,
                other => {
                    return Err(ExperimentError::Dataset {
                        path: table.path.clone(),
                        line: table.rows[i].0,
                        reason: format!("family `{other}`, expected `upper` or `lower`"),
                    });
                }
            };
            let mut q = [0.0; 7];
            q.copy_from_slice(&v[6..]);
            Ok(RobotSample {
                position: DVec3::new(v[0], v[1], v[2]),
                axis,
                q,
                family,
            })
        })
        .collect()
}

/// Reads D2 from a file.
///
/// # Errors
/// As [`parse_robot_csv`], plus [`ExperimentError::Io`].
pub fn read_robot_csv(path: &Path) -> Result<Vec<RobotSample>, ExperimentError> {
    parse_robot_csv(path, &read_text(path)?)
}
