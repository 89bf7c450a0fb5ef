//! Fig. 7: grasp accuracy of the tool ELM from random starts (paper Sect. 4.1).
//!
//! Each trial draws a tool configuration uniformly in the training range, a start position
//! uniformly in `[-start_box_m, start_box_m]^3` (nominal tool frame) and a start grasp axis
//! uniformly on the unit sphere, then iterates the tool ELM for `steps` steps (Eq. 2, grasp axis
//! renormalised after each). The position error is the distance from the final position to the
//! placed stick segment, the orientation error the angle between the final grasp axis and the
//! stick axis; both are split by solution (the side the thumb points to).

use glam::DVec3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::Dynamics;
use stick_tool::{Grasp, Solution, Stick, Tool, ToolConfig, ToolConfigRange};

use crate::ExperimentError;
use crate::model::rng_for;
use crate::stats::MeanStd;

/// The protocol of Fig. 7.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig7Config {
    /// Number of grasp trials; the paper's is 100.
    pub trials: usize,
    /// Closed-loop steps per trial; the paper's is 1000 ("after 1000 convergence steps").
    pub steps: usize,
    /// Half-width of the start-position box (m); the paper's box is [-1, 1]^3.
    pub start_box_m: f64,
    /// Tool configurations are drawn from this box ("in the range of the training data").
    pub range: ToolConfigRange,
    /// Seed of the trials' generator (trial `i` uses stream `i`).
    pub seed: u64,
}

impl Fig7Config {
    /// The paper's protocol: 100 trials, 1000 steps, starts in [-1, 1]^3, training range.
    pub fn paper() -> Self {
        Self {
            trials: 100,
            steps: 1000,
            start_box_m: 1.0,
            range: ToolConfigRange::paper(),
            seed: 7,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.trials == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.trials"),
                "must be at least 1",
            ));
        }
        if !(self.start_box_m.is_finite() && self.start_box_m >= 0.0) {
            return Err(ExperimentError::config(
                format!("{prefix}.start_box_m"),
                "must be finite and >= 0",
            ));
        }
        self.range
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.range"), e.to_string()))
    }
}

/// One trial of Fig. 7.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspTrial {
    /// The tool configuration.
    pub config: ToolConfig,
    /// The start hand configuration.
    pub start: Grasp,
    /// The hand configuration after the last step.
    pub end: Grasp,
    /// Distance from the end position to the stick (m).
    pub position_error_m: f64,
    /// Angle between the end grasp axis and the stick axis (rad).
    pub orientation_error_rad: f64,
    /// The side the thumb points to.
    pub solution: Solution,
    /// Whether the thumb direction is one the morphology allows where the hand ended.
    pub respects_morphology: bool,
    /// How far (m) the end lies beyond the nearer stick end along the stick's axis (0 on the
    /// stick; [`Stick::distance_beyond_ends`]).
    pub beyond_end_m: f64,
}

/// Statistics of one solution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolutionStats {
    /// Trials that ended in this solution.
    pub trials: usize,
    /// Position error (cm).
    pub position_cm: MeanStd,
    /// Orientation error (deg).
    pub orientation_deg: MeanStd,
}

/// The numbers of Fig. 7.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig7Result {
    /// Thumb toward the stick's left end.
    pub left: SolutionStats,
    /// Thumb toward the stick's right end.
    pub right: SolutionStats,
    /// Fraction of all trials within 1 cm and 1 degree.
    pub within_1cm_1deg: f64,
    /// Fraction of all trials whose end thumb direction the morphology forbids there.
    pub morphology_violations: f64,
    /// Fraction of all trials that end more than [`BEYOND_END_M`] beyond a stick end (on a
    /// fixpoint past the stick, where no training sample lies).
    pub beyond_ends: f64,
}

/// How far past a stick end (m) a trial's end must lie to count in [`Fig7Result::beyond_ends`]:
/// the 1 cm of the accuracy criterion, so that a grasp on the very end does not count.
pub const BEYOND_END_M: f64 = 0.01;

/// A direction uniform on the unit sphere (normalised standard normals; shared with Fig. 5).
pub(crate) fn uniform_on_sphere<R: Rng + ?Sized>(rng: &mut R) -> DVec3 {
    loop {
        let v = DVec3::new(
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
            StandardNormal.sample(rng),
        );
        if let Some(u) = v.try_normalize() {
            return u;
        }
    }
}

/// Trial `i`'s tool configuration and start grasp, drawn from stream `i` of `cfg.seed`: the
/// configuration from `cfg.range`, the position uniform in the start box, the grasp axis
/// uniform on the sphere.
pub fn trial_start(cfg: &Fig7Config, i: usize) -> (ToolConfig, Grasp) {
    let mut rng = rng_for(cfg.seed, i as u64);
    let config = cfg.range.sample(&mut rng);
    let b = cfg.start_box_m;
    let mut u = || {
        if b > 0.0 {
            rand::RngExt::random_range(&mut rng, -b..=b)
        } else {
            0.0
        }
    };
    let position = DVec3::new(u(), u(), u());
    (config, Grasp::new(position, uniform_on_sphere(&mut rng)))
}

/// Runs the trials (in parallel; trial `i` starts at [`trial_start`]).
pub fn run_trials(
    cfg: &Fig7Config,
    net: &(impl Dynamics + Sync),
    stick: &Stick,
) -> Vec<GraspTrial> {
    (0..cfg.trials)
        .into_par_iter()
        .map(|i| {
            let (config, start) = trial_start(cfg, i);
            let mut trial = net.trial(&config.to_array());
            let mut x = start.to_array();
            for _ in 0..cfg.steps {
                trial.step(&mut x);
            }
            let end = Grasp::from_array(x);
            GraspTrial {
                config,
                start,
                end,
                position_error_m: stick.position_error(&config, &end),
                orientation_error_rad: stick.orientation_error(&config, &end),
                solution: stick.solution_of(&config, &end),
                respects_morphology: stick.respects_morphology(&config, &end),
                beyond_end_m: stick.distance_beyond_ends(&config, end.position),
            }
        })
        .collect()
}

/// Summarises trials as Fig. 7 does.
pub fn summarize(trials: &[GraspTrial]) -> Fig7Result {
    let stats = |sol: Solution| {
        let of: Vec<&GraspTrial> = trials.iter().filter(|t| t.solution == sol).collect();
        let pos: Vec<f64> = of.iter().map(|t| 100.0 * t.position_error_m).collect();
        let ori: Vec<f64> = of
            .iter()
            .map(|t| t.orientation_error_rad.to_degrees())
            .collect();
        SolutionStats {
            trials: of.len(),
            position_cm: MeanStd::of(&pos),
            orientation_deg: MeanStd::of(&ori),
        }
    };
    let fraction = |keep: &dyn Fn(&GraspTrial) -> bool| {
        if trials.is_empty() {
            f64::NAN
        } else {
            trials.iter().filter(|t| keep(t)).count() as f64 / trials.len() as f64
        }
    };
    Fig7Result {
        left: stats(Solution::Left),
        right: stats(Solution::Right),
        within_1cm_1deg: fraction(&|t| {
            t.position_error_m <= 0.01 && t.orientation_error_rad.to_degrees() <= 1.0
        }),
        morphology_violations: fraction(&|t| !t.respects_morphology),
        beyond_ends: fraction(&|t| t.beyond_end_m > BEYOND_END_M),
    }
}
