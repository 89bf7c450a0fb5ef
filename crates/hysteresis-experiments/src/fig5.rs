//! Fig. 5: the tool ELM's continuous attractor at p = 0 (paper Sect. 4.1).
//!
//! From `starts` random hand configurations (position uniform in `[-start_box_m, start_box_m]^3`
//! of the nominal tool frame, grasp axis uniform on the unit sphere) the tool ELM is iterated for
//! `steps` steps at a fixed tool configuration (the paper's: p = 0), the grasp axis renormalised
//! after each step by the net's unit block. The paper shows the position trajectories running "on
//! an almost straight trajectory" onto a "continuous attractor with finite length" (Fig. 5 left)
//! and the grasp axes running on the unit sphere to one of the two stick directions (right).
//!
//! The numbers: the fraction of starts that end within `within_m` of the stick and `within_rad`
//! of its axis, the median straightness of the position paths (path length over start-to-end
//! distance, 1 for a straight line), and the span of the converged end points along the stick
//! ([`StickSpan`]: their extent, the 5 cm bins they cover and the largest gap between them), which
//! tells a continuous attractor from a few fixpoints. The same span of the *landing points* (where
//! each trajectory first comes within `within_m` of the stick) shows where the trajectories reach
//! the attractor before any slow drift along it: a line of slow points that drift to a few
//! fixpoints over 1000 steps has a wide landing span and a narrow end span.
//!
//! The trajectories are stored for plotting ([`crate::plots_tool::fig5_svg`]) at `recorded_points`
//! quasi-geometrically spaced steps ([`recorded_steps`]: dense early, where the motion is fast),
//! rounded to 4 decimals (0.1 mm) so that `results.json` stays small; every number is computed
//! from the full-precision, every-step trajectory.

use glam::DVec3;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::Dynamics;
use stick_tool::{Grasp, Solution, Stick, Tool, ToolConfig};

use crate::ExperimentError;
use crate::fig7::uniform_on_sphere;
use crate::model::rng_for;
use crate::tool_runs::{Segment, check_tool_net, finite_median, nearest_rank_quantile, run_from};
pub use crate::tool_runs::{StickSpan, recorded_steps};

/// ChaCha8 stream base of Fig. 5: start `i` draws from stream `FIG5_STREAM + i` of `seed`.
pub const FIG5_STREAM: u64 = 5 << 32;

/// The protocol of Fig. 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "Fig5Config::paper", deny_unknown_fields)]
pub struct Fig5Config {
    /// Number of random starts (the paper shows "various"; 60, enough to cover the stick's
    /// length).
    pub starts: usize,
    /// Closed-loop steps per start; as Fig. 7's "1000 convergence steps".
    pub steps: usize,
    /// Half-width of the start-position box (m); as Fig. 7's [-1, 1]^3.
    pub start_box_m: f64,
    /// The tool configuration; the paper's Fig. 5 is at s = θ = 0.
    pub tool_config: ToolConfig,
    /// A start counts as converged within this distance of the stick (m); 1 cm as Fig. 7.
    pub within_m: f64,
    /// ... and within this angle of the stick axis (rad); 1 degree as Fig. 7.
    pub within_rad: f64,
    /// Bin width (m) of [`StickSpan::bins_covered`].
    pub span_bin_m: f64,
    /// Points stored per trajectory for the plot (at least 2: the start and the end).
    pub recorded_points: usize,
    /// Seed of the starts' generator.
    pub seed: u64,
}

impl Fig5Config {
    /// The protocol used: 60 starts, 1000 steps, [-1, 1]^3, p = 0, 1 cm and 1 degree, 5 cm bins,
    /// 30 stored points per trajectory, seed 5.
    ///
    /// ```
    /// let cfg = hysteresis_experiments::fig5::Fig5Config::paper();
    /// assert!(cfg.starts >= 50);
    /// assert_eq!((cfg.steps, cfg.start_box_m, cfg.within_m), (1000, 1.0, 0.01));
    /// assert_eq!(cfg.tool_config, stick_tool::ToolConfig::NOMINAL);
    /// cfg.validate("fig5").unwrap();
    /// ```
    pub fn paper() -> Self {
        Self {
            starts: 60,
            steps: 1000,
            start_box_m: 1.0,
            tool_config: ToolConfig::NOMINAL,
            within_m: 0.01,
            within_rad: 1f64.to_radians(),
            span_bin_m: 0.05,
            recorded_points: 30,
            seed: 5,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field (with `prefix`).
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let err = |field: &str, reason: &str| {
            Err(ExperimentError::config(format!("{prefix}.{field}"), reason))
        };
        if self.starts == 0 {
            return err("starts", "must be at least 1");
        }
        if self.steps == 0 {
            return err("steps", "must be at least 1");
        }
        if !(self.start_box_m.is_finite() && self.start_box_m >= 0.0) {
            return err("start_box_m", "must be finite and >= 0");
        }
        if !self.tool_config.to_array().iter().all(|v| v.is_finite()) {
            return err("tool_config", "must be finite");
        }
        for (field, v) in [
            ("within_m", self.within_m),
            ("within_rad", self.within_rad),
            ("span_bin_m", self.span_bin_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return err(field, "must be finite and > 0");
            }
        }
        // StickSpan allocates one flag per bin: keep the count sane.
        if self.span_bin_m < 1e-4 {
            return err("span_bin_m", "must be at least 1e-4 m (0.1 mm)");
        }
        if !(2..=10_000).contains(&self.recorded_points) {
            return err("recorded_points", "must lie in 2..=10000");
        }
        Ok(())
    }
}

/// One start of Fig. 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig5Trajectory {
    /// Positions (m) at [`Fig5Result::recorded_steps`] (rounded to 0.1 mm).
    pub positions_m: Vec<[f64; 3]>,
    /// Grasp axes at [`Fig5Result::recorded_steps`] (rounded to 4 decimals).
    pub axes: Vec<[f64; 3]>,
    /// The end position (m) at full precision.
    pub end_position_m: [f64; 3],
    /// The end grasp axis at full precision.
    pub end_axis: [f64; 3],
    /// Distance from the end position to the stick (m).
    pub position_error_m: f64,
    /// Angle between the end grasp axis and the stick axis (rad).
    pub orientation_error_rad: f64,
    /// Within both tolerances of the config.
    pub converged: bool,
    /// The side the end thumb points to.
    pub solution: Solution,
    /// Stick coordinate of the end position's nearest stick point (m).
    pub stick_coordinate_m: f64,
    /// Path length of the every-step position trajectory over its start-to-end distance (NaN if
    /// the position did not move).
    pub straightness: f64,
    /// The first step whose position is within `within_m` of the stick (0 = the start), if any.
    pub landing_step: Option<usize>,
    /// The position at `landing_step` (m).
    pub landing_position_m: Option<[f64; 3]>,
    /// Its stick coordinate (m).
    pub landing_coordinate_m: Option<f64>,
}

/// The numbers and trajectories of Fig. 5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig5Result {
    /// The tool configuration.
    pub tool_config: ToolConfig,
    /// The position tolerance of "converged" and of a landing (m) (the config's).
    pub within_m: f64,
    /// The orientation tolerance of "converged" (rad) (the config's).
    pub within_rad: f64,
    /// The placed stick's left and right end (m), for plotting.
    pub stick_ends_m: [[f64; 3]; 2],
    /// The steps at which trajectories were stored (0 is the start, the last is `steps`).
    pub recorded_steps: Vec<usize>,
    /// One entry per start.
    pub trajectories: Vec<Fig5Trajectory>,
    /// Fraction of starts within 1 cm of the stick and 1 degree of its axis (the config's
    /// tolerances).
    pub converged_fraction: f64,
    /// Median [`Fig5Trajectory::straightness`] over all starts (finite values only).
    pub median_straightness: f64,
    /// 90th percentile of the straightness (nearest rank).
    pub p90_straightness: f64,
    /// The span of the converged end points along the stick.
    pub span: StickSpan,
    /// The span of the landing points (the first point within `within_m` of the stick, of every
    /// start that gets there): where the trajectories reach the attractor, before any slow drift
    /// along it.
    pub landing_span: StickSpan,
    /// Median [`Fig5Trajectory::landing_step`] of the starts that land.
    pub median_landing_step: f64,
    /// Converged starts ending with the thumb toward the left end.
    pub converged_left: usize,
    /// Converged starts ending with the thumb toward the right end.
    pub converged_right: usize,
    /// Median distance of the end positions to the stick (cm), over all starts.
    pub median_position_error_cm: f64,
    /// Median angle of the end grasp axes to the stick axis (deg), over all starts.
    pub median_orientation_error_deg: f64,
}

/// Runs Fig. 5 (starts in parallel; start `i` draws from stream [`FIG5_STREAM`]` + i` of
/// `cfg.seed`: three uniform position coordinates, then three normals for the axis).
///
/// # Errors
/// [`ExperimentError::Config`] if `cfg` or `stick` is invalid or `net` is not a tool ELM (6
/// parameters, 6 state components).
pub fn run(
    cfg: &Fig5Config,
    net: &(impl Dynamics + Sync),
    stick: &Stick,
) -> Result<Fig5Result, ExperimentError> {
    cfg.validate("fig5")?;
    check_tool_net(net, "fig5")?;
    stick
        .validate()
        .map_err(|e| ExperimentError::config("fig5.stick", e.to_string()))?;
    let config = cfg.tool_config;
    let recorded = recorded_steps(cfg.steps, cfg.recorded_points);
    let segment = Segment::new(stick, &config, cfg.within_m);
    let trajectories: Vec<Fig5Trajectory> = (0..cfg.starts)
        .into_par_iter()
        .map(|i| {
            let mut rng = rng_for(cfg.seed, FIG5_STREAM + i as u64);
            let b = cfg.start_box_m;
            let mut u = || {
                if b > 0.0 {
                    rng.random_range(-b..=b)
                } else {
                    0.0
                }
            };
            let position = DVec3::new(u(), u(), u());
            let axis = uniform_on_sphere(&mut rng);
            let start = Grasp::new(position, axis).to_array();
            let run = run_from(net, &config, start, cfg.steps, &recorded, &segment);
            let end = Grasp::from_array(run.end);
            let position_error_m = stick.position_error(&config, &end);
            let orientation_error_rad = stick.orientation_error(&config, &end);
            let chord = end.position.distance(position);
            Fig5Trajectory {
                positions_m: run.positions,
                axes: run.axes,
                end_position_m: end.position.to_array(),
                end_axis: end.axis.to_array(),
                position_error_m,
                orientation_error_rad,
                converged: position_error_m <= cfg.within_m
                    && orientation_error_rad <= cfg.within_rad,
                solution: stick.solution_of(&config, &end),
                stick_coordinate_m: stick.coordinate_of(&config, end.position),
                straightness: if chord > 0.0 {
                    run.path_length_m / chord
                } else {
                    f64::NAN
                },
                landing_step: run.landing.map(|(k, _)| k),
                landing_position_m: run.landing.map(|(_, p)| p),
                landing_coordinate_m: run
                    .landing
                    .map(|(_, p)| stick.coordinate_of(&config, DVec3::from_array(p))),
            }
        })
        .collect();
    let converged: Vec<&Fig5Trajectory> = trajectories.iter().filter(|t| t.converged).collect();
    let coords: Vec<f64> = converged.iter().map(|t| t.stick_coordinate_m).collect();
    let landing_coords: Vec<f64> = trajectories
        .iter()
        .filter_map(|t| t.landing_coordinate_m)
        .collect();
    let (left, right) = stick.ends(&config);
    Ok(Fig5Result {
        tool_config: config,
        within_m: cfg.within_m,
        within_rad: cfg.within_rad,
        stick_ends_m: [left.to_array(), right.to_array()],
        recorded_steps: recorded,
        converged_fraction: converged.len() as f64 / trajectories.len() as f64,
        median_straightness: finite_median(trajectories.iter().map(|t| t.straightness)),
        p90_straightness: nearest_rank_quantile(trajectories.iter().map(|t| t.straightness), 0.9),
        span: StickSpan::of(&coords, stick.half_length(), cfg.span_bin_m),
        landing_span: StickSpan::of(&landing_coords, stick.half_length(), cfg.span_bin_m),
        median_landing_step: finite_median(
            trajectories
                .iter()
                .filter_map(|t| t.landing_step.map(|k| k as f64)),
        ),
        converged_left: converged
            .iter()
            .filter(|t| t.solution == Solution::Left)
            .count(),
        converged_right: converged
            .iter()
            .filter(|t| t.solution == Solution::Right)
            .count(),
        median_position_error_cm: finite_median(
            trajectories.iter().map(|t| 100.0 * t.position_error_m),
        ),
        median_orientation_error_deg: finite_median(
            trajectories
                .iter()
                .map(|t| t.orientation_error_rad.to_degrees()),
        ),
        trajectories,
    })
}
