//! Fig. 6: flow fields of the tool ELM in the x-z plane of the nominal tool frame, for two tool
//! configurations (paper Sect. 4.1): the attractor stroke moves and turns with p.
//!
//! The paper's parameters are s = (-0.05, 0, 0) m with a "roll angle" of 20 degrees (left) and
//! s = (0.1, 0, 0.15) m with -25 degrees (right). **Which angle:** the paper calls θ
//! "roll-pitch-yaw angles" without saying which one its "roll" is. In [`ToolConfig`]'s convention
//! (R = Rz(θ3) Ry(θ2) Rx(θ1), the stick along the tool x axis) θ1 turns the stick about its own
//! axis and leaves the stroke unchanged, and θ3 turns it out of the x-z plane; only θ2, the
//! rotation about the tool frame's y axis, keeps the stick in the x-z plane (y = 0) and turns the
//! stroke there, which is what the figure shows ("moved and rotated", projected onto the x-z
//! plane). So the paper's roll is read as **θ2** ([`Fig6Config::paper`]). With the right-hand rule
//! θ2 = +20 degrees tilts the stick's right end down (toward -z): its direction in the x-z plane is
//! (cos θ2, -sin θ2).
//!
//! Per configuration ([`Fig6Panel`]): the one-step increment (Δx, Δz) of Eq. 2 at the points of a
//! regular x-z grid at y = 0 (the flow field), with the grasp axis set to the placed stick's
//! direction (thumb to `grid_solution`'s side, a valid grasp axis, so the field is the slice of
//! the 6-D flow the converging trajectories run in); runs from `starts` random points of the
//! plotted rectangle (y = 0, the same grasp axis) for `steps` steps, of which the first
//! `trajectories` are stored for plotting; and the numbers: the mean and median distance of the
//! end points to the placed stick, the end points' span along it, the fraction of grid arrows
//! that point toward it, and the direction of the attractor stroke in the x-z plane next to the
//! placed stick's. The stroke's direction is the principal axis of the *landing points* (where
//! each run first comes within `landing_within_m` of the stick), because the end points may have
//! drifted along the stroke into one or two fixpoints.

use glam::DVec3;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::Dynamics;
use stick_tool::{Grasp, Solution, Stick, Tool, ToolConfig};

use crate::ExperimentError;
use crate::model::rng_for;
use crate::tool_runs::{
    Segment, StickSpan, check_tool_net, finite_median, recorded_steps, round5, run_from,
};

/// ChaCha8 stream base of Fig. 6: start `i` draws from stream `FIG6_STREAM + i` of `seed` (the
/// same starts for every configuration).
pub const FIG6_STREAM: u64 = 6 << 32;

/// Grid points per axis at most (a guard against a tiny spacing).
pub const MAX_GRID_POINTS_PER_AXIS: usize = 1001;

/// The protocol of Fig. 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "Fig6Config::paper", deny_unknown_fields)]
pub struct Fig6Config {
    /// The tool configurations, one panel each.
    pub configurations: Vec<ToolConfig>,
    /// The grid's and the starts' x range (m), nominal tool frame.
    pub x_range_m: [f64; 2],
    /// The grid's and the starts' z range (m).
    pub z_range_m: [f64; 2],
    /// Grid spacing (m), the same along x and z.
    pub spacing_m: f64,
    /// The grasp axis at the grid points and the starts: the placed stick's direction, thumb
    /// toward this side.
    pub grid_solution: Solution,
    /// Runs per configuration for the end points (start positions uniform in the rectangle,
    /// y = 0).
    pub starts: usize,
    /// How many of the runs are stored as trajectories for the plot.
    pub trajectories: usize,
    /// Closed-loop steps per run; as Fig. 7's 1000.
    pub steps: usize,
    /// Points stored per trajectory (see [`recorded_steps`]).
    pub recorded_points: usize,
    /// Bin width (m) of the end points' [`StickSpan`].
    pub span_bin_m: f64,
    /// A run has landed on the attractor when it first comes within this distance (m) of the
    /// placed stick; 1 cm as Fig. 7.
    pub landing_within_m: f64,
    /// Seed of the starts.
    pub seed: u64,
}

/// The paper's two configurations: s = (-0.05, 0, 0) m, θ2 = 20 degrees and
/// s = (0.1, 0, 0.15) m, θ2 = -25 degrees (the paper's "roll", read as θ2: see the module docs).
pub fn paper_configurations() -> Vec<ToolConfig> {
    vec![
        ToolConfig::new(
            DVec3::new(-0.05, 0.0, 0.0),
            DVec3::new(0.0, 20f64.to_radians(), 0.0),
        ),
        ToolConfig::new(
            DVec3::new(0.1, 0.0, 0.15),
            DVec3::new(0.0, (-25f64).to_radians(), 0.0),
        ),
    ]
}

impl Fig6Config {
    /// The protocol used: the paper's two configurations, x and z in [-1, 1] m (Fig. 7's start
    /// box), 0.1 m spacing, thumb to the right, 40 runs of 1000 steps of which 12 are plotted, 30
    /// stored points, 5 cm span bins, seed 6.
    ///
    /// ```
    /// let cfg = hysteresis_experiments::fig6::Fig6Config::paper();
    /// assert_eq!(cfg.configurations.len(), 2);
    /// assert!((cfg.configurations[0].theta.y.to_degrees() - 20.0).abs() < 1e-12);
    /// assert_eq!(cfg.configurations[1].s, glam::DVec3::new(0.1, 0.0, 0.15));
    /// cfg.validate("fig6").unwrap();
    /// ```
    pub fn paper() -> Self {
        Self {
            configurations: paper_configurations(),
            x_range_m: [-1.0, 1.0],
            z_range_m: [-1.0, 1.0],
            spacing_m: 0.1,
            grid_solution: Solution::Right,
            starts: 40,
            trajectories: 12,
            steps: 1000,
            recorded_points: 30,
            span_bin_m: 0.05,
            landing_within_m: 0.01,
            seed: 6,
        }
    }

    /// Grid coordinates along one axis: `min, min + spacing, ...` up to `max` (inclusive within
    /// 1e-9 of a spacing).
    fn axis_points(&self, range: [f64; 2]) -> Vec<f64> {
        let n = ((range[1] - range[0]) / self.spacing_m + 1e-9).floor() as usize + 1;
        (0..n)
            .map(|i| range[0] + i as f64 * self.spacing_m)
            .collect()
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field (with `prefix`).
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let err = |field: &str, reason: &str| {
            Err(ExperimentError::config(format!("{prefix}.{field}"), reason))
        };
        if self.configurations.is_empty() {
            return err("configurations", "needs at least one tool configuration");
        }
        if let Some(i) = self
            .configurations
            .iter()
            .position(|c| !c.to_array().iter().all(|v| v.is_finite()))
        {
            return err(&format!("configurations[{i}]"), "must be finite");
        }
        if !(self.spacing_m.is_finite() && self.spacing_m > 0.0) {
            return err("spacing_m", "must be finite and > 0");
        }
        for (field, [a, b]) in [("x_range_m", self.x_range_m), ("z_range_m", self.z_range_m)] {
            if !(a.is_finite() && b.is_finite() && a < b) {
                return err(field, "needs finite min < max");
            }
            if (b - a) / self.spacing_m >= MAX_GRID_POINTS_PER_AXIS as f64 {
                return err(
                    field,
                    "holds too many grid points for spacing_m (at most 1001)",
                );
            }
        }
        if self.starts == 0 {
            return err("starts", "must be at least 1");
        }
        if self.steps == 0 {
            return err("steps", "must be at least 1");
        }
        if self.trajectories > self.starts {
            return err("trajectories", "must not exceed starts");
        }
        if !(2..=10_000).contains(&self.recorded_points) {
            return err("recorded_points", "must lie in 2..=10000");
        }
        for (field, v) in [
            ("span_bin_m", self.span_bin_m),
            ("landing_within_m", self.landing_within_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return err(field, "must be finite and > 0");
            }
        }
        // StickSpan allocates one flag per bin: keep the count sane.
        if self.span_bin_m < 1e-4 {
            return err("span_bin_m", "must be at least 1e-4 m (0.1 mm)");
        }
        Ok(())
    }
}

/// One panel of Fig. 6: one tool configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig6Panel {
    /// The tool configuration.
    pub tool_config: ToolConfig,
    /// The placed stick's left and right end (m).
    pub stick_ends_m: [[f64; 3]; 2],
    /// The placed stick's direction in the x-z plane (deg), from +x toward +z, in (-90, 90].
    pub stick_angle_deg: f64,
    /// The flow field: (x, z, Δx, Δz) (m) per grid point, x fastest (5 significant digits).
    pub flow: Vec<[f64; 4]>,
    /// Stored trajectories: (x, z) (m) at [`Fig6Result::recorded_steps`] (rounded to 0.1 mm).
    pub trajectories: Vec<Vec<[f64; 2]>>,
    /// End points of all runs: (x, y, z) (m).
    pub end_points_m: Vec<[f64; 3]>,
    /// Mean distance of the end points to the placed stick (cm).
    pub mean_distance_cm: f64,
    /// Median distance of the end points to the placed stick (cm).
    pub median_distance_cm: f64,
    /// Landing points of all runs that land: the first position within `landing_within_m` of
    /// the placed stick, (x, y, z) (m).
    pub landing_points_m: Vec<[f64; 3]>,
    /// Direction of the landing points' principal axis in the x-z plane (deg), as
    /// `stick_angle_deg` (NaN for fewer than 2 points): the attractor stroke's direction.
    pub attractor_angle_deg: f64,
    /// The end points' span along the placed stick.
    pub span: StickSpan,
    /// The landing points' span along the placed stick.
    pub landing_span: StickSpan,
    /// Fraction of the grid points more than 2 cm from the stick whose increment has a positive
    /// component toward the nearest stick point.
    pub flow_toward_stick: f64,
}

/// The numbers and plot data of Fig. 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig6Result {
    /// The steps at which trajectories were stored.
    pub recorded_steps: Vec<usize>,
    /// The distance from the stick that counts as a landing (m) (the config's).
    pub landing_within_m: f64,
    /// The grid spacing (m), for the plot's arrow scale.
    pub spacing_m: f64,
    /// The grasp axis at the grid points and starts: the stick's direction, thumb this side.
    pub grid_solution: Solution,
    /// The plotted x range (m).
    pub x_range_m: [f64; 2],
    /// The plotted z range (m).
    pub z_range_m: [f64; 2],
    /// One panel per configuration.
    pub panels: Vec<Fig6Panel>,
}

/// An x-z direction angle folded into (-90, 90] degrees (a line, not an arrow).
fn line_angle_deg(x: f64, z: f64) -> f64 {
    let mut a = z.atan2(x).to_degrees();
    if a > 90.0 {
        a -= 180.0;
    } else if a <= -90.0 {
        a += 180.0;
    }
    a
}

/// The principal axis of points in the x-z plane (deg, folded as [`line_angle_deg`]).
fn principal_angle_deg(points: &[[f64; 3]]) -> f64 {
    if points.len() < 2 {
        return f64::NAN;
    }
    let n = points.len() as f64;
    let (mx, mz) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p[0] / n, b + p[2] / n));
    let (mut cxx, mut czz, mut cxz) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dz) = (p[0] - mx, p[2] - mz);
        cxx += dx * dx;
        czz += dz * dz;
        cxz += dx * dz;
    }
    let phi = 0.5 * (2.0 * cxz).atan2(cxx - czz);
    line_angle_deg(phi.cos(), phi.sin())
}

/// Runs Fig. 6: per configuration the flow field, the runs (in parallel; start `i` draws x
/// then z uniformly from stream [`FIG6_STREAM`]` + i` of `cfg.seed`) and the numbers.
///
/// # Errors
/// [`ExperimentError::Config`] if `cfg` or `stick` is invalid or `net` is not a tool ELM.
pub fn run(
    cfg: &Fig6Config,
    net: &(impl Dynamics + Sync),
    stick: &Stick,
) -> Result<Fig6Result, ExperimentError> {
    cfg.validate("fig6")?;
    check_tool_net(net, "fig6")?;
    stick
        .validate()
        .map_err(|e| ExperimentError::config("fig6.stick", e.to_string()))?;
    let xs = cfg.axis_points(cfg.x_range_m);
    let zs = cfg.axis_points(cfg.z_range_m);
    let recorded = recorded_steps(cfg.steps, cfg.recorded_points);
    let starts: Vec<(f64, f64)> = (0..cfg.starts)
        .map(|i| {
            let mut rng = rng_for(cfg.seed, FIG6_STREAM + i as u64);
            let [x0, x1] = cfg.x_range_m;
            let [z0, z1] = cfg.z_range_m;
            (rng.random_range(x0..=x1), rng.random_range(z0..=z1))
        })
        .collect();
    let panels = cfg
        .configurations
        .iter()
        .map(|config| {
            let axis = stick.grasp_at(config, 0.0, cfg.grid_solution).axis;
            let segment = Segment::new(stick, config, cfg.landing_within_m);
            let state = |x: f64, z: f64| [x, 0.0, z, axis.x, axis.y, axis.z];
            // The flow field: one step from each grid point.
            let mut trial = net.trial(&config.to_array());
            let mut flow = Vec::with_capacity(xs.len() * zs.len());
            let (mut toward, mut counted) = (0usize, 0usize);
            for &z in &zs {
                for &x in &xs {
                    let mut s = state(x, z);
                    trial.net().project(&mut s);
                    trial.step(&mut s);
                    let (dx, dz) = (s[0] - x, s[2] - z);
                    flow.push([round5(x), round5(z), round5(dx), round5(dz)]);
                    let here = DVec3::new(x, 0.0, z);
                    let t = stick.coordinate_of(config, here);
                    let to_stick = stick.point_at(config, t) - here;
                    if to_stick.length() > 0.02 {
                        counted += 1;
                        let step = DVec3::new(s[0] - x, s[1], s[2] - z);
                        if step.dot(to_stick) > 0.0 {
                            toward += 1;
                        }
                    }
                }
            }
            // The runs.
            let runs: Vec<_> = starts
                .par_iter()
                .map(|&(x, z)| run_from(net, config, state(x, z), cfg.steps, &recorded, &segment))
                .collect();
            let end_points_m: Vec<[f64; 3]> = runs
                .iter()
                .map(|r| [r.end[0], r.end[1], r.end[2]])
                .collect();
            let distances_cm: Vec<f64> = runs
                .iter()
                .map(|r| 100.0 * stick.position_error(config, &Grasp::from_array(r.end)))
                .collect();
            let coordinates = |points: &[[f64; 3]]| -> Vec<f64> {
                points
                    .iter()
                    .map(|p| stick.coordinate_of(config, DVec3::from_array(*p)))
                    .collect()
            };
            let landing_points_m: Vec<[f64; 3]> = runs
                .iter()
                .filter_map(|r| r.landing.map(|(_, p)| p))
                .collect();
            let trajectories = runs
                .iter()
                .take(cfg.trajectories)
                .map(|r| r.positions.iter().map(|p| [p[0], p[2]]).collect())
                .collect();
            let (left, right) = stick.ends(config);
            let dir = stick.axis(config);
            Fig6Panel {
                tool_config: *config,
                stick_ends_m: [left.to_array(), right.to_array()],
                stick_angle_deg: line_angle_deg(dir.x, dir.z),
                flow,
                trajectories,
                mean_distance_cm: if distances_cm.is_empty() {
                    f64::NAN
                } else {
                    distances_cm.iter().sum::<f64>() / distances_cm.len() as f64
                },
                median_distance_cm: finite_median(distances_cm.iter().copied()),
                attractor_angle_deg: principal_angle_deg(&landing_points_m),
                span: StickSpan::of(
                    &coordinates(&end_points_m),
                    stick.half_length(),
                    cfg.span_bin_m,
                ),
                landing_span: StickSpan::of(
                    &coordinates(&landing_points_m),
                    stick.half_length(),
                    cfg.span_bin_m,
                ),
                landing_points_m,
                flow_toward_stick: if counted == 0 {
                    f64::NAN
                } else {
                    toward as f64 / counted as f64
                },
                end_points_m,
            }
        })
        .collect();
    Ok(Fig6Result {
        recorded_steps: recorded,
        landing_within_m: cfg.landing_within_m,
        spacing_m: cfg.spacing_m,
        grid_solution: cfg.grid_solution,
        x_range_m: cfg.x_range_m,
        z_range_m: cfg.z_range_m,
        panels,
    })
}
