//! Table 1: accuracy of the IK ELM on its training and test sets (paper Sect. 4.2).
//!
//! For every sample e = (p, d) the IK ELM runs (Eq. 2) with e as its parameters from a fixed
//! start posture until its state changes by less than `tolerance` in a step (or `max_steps`).
//! The reached joint angles go through the ground-truth FK of the arm ([`ArmDescription`]): the
//! position error is the distance between FK(q) and p, the orientation error the angle between
//! FK(q)'s grasp axis (the arm's hand axes) and d. Errors are split by the sample's solution
//! family; the reached family is the arm's classifier's ([`crate::robot_data::paper_family`]).

use icub_kinematics::icub::Family;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::{Dynamics, RefineReport};
use tool_use::ArmDescription;

use crate::ExperimentError;
use crate::model::FineStage;
use crate::robot_data::{RobotSample, paper_family};
use crate::start::StartPosture;
use crate::stats::MeanStd;

/// The protocol of Table 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table1Config {
    /// The start posture of every run.
    pub start: StartPosture,
    /// A run stops after this many steps at the latest.
    pub max_steps: usize,
    /// A run has converged once a step changes q by less than this (Euclidean norm) (rad).
    pub tolerance_rad: f64,
}

impl Table1Config {
    /// The project's protocol: from the mean posture of the sample's family, to a step change
    /// below 1e-6 rad (0.06 mdeg, far below the errors measured), at most 2000 steps.
    pub fn paper() -> Self {
        Self {
            start: StartPosture::OwnFamilyMean,
            max_steps: 2000,
            tolerance_rad: 1e-6,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.max_steps == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.max_steps"),
                "must be at least 1",
            ));
        }
        if !(self.tolerance_rad.is_finite() && self.tolerance_rad > 0.0) {
            return Err(ExperimentError::config(
                format!("{prefix}.tolerance_rad"),
                "must be > 0",
            ));
        }
        if let StartPosture::Posture(q) = &self.start
            && q.iter().any(|v| !v.is_finite())
        {
            return Err(ExperimentError::config(
                format!("{prefix}.start"),
                "must be finite",
            ));
        }
        Ok(())
    }

    /// [`Table1Config::validate`], then a given start posture's length against `arm`.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field, [`ExperimentError::Posture`].
    pub fn validate_for(&self, prefix: &str, arm: &ArmDescription) -> Result<(), ExperimentError> {
        self.validate(prefix)?;
        if let StartPosture::Posture(q) = &self.start {
            ExperimentError::check_dof(arm, format!("{prefix}.start"), q)?;
        }
        Ok(())
    }
}

/// One IK ELM run on one sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkRun {
    /// The sample's family.
    pub family: Family,
    /// ||FK(q) - p|| (m).
    pub position_error_m: f64,
    /// Angle between FK(q)'s grasp axis and d (rad).
    pub orientation_error_rad: f64,
    /// The family of the reached posture (the arm's classifier; for the iCub the sign of its
    /// point axis z).
    pub reached_family: Option<Family>,
    /// Steps taken.
    pub steps: usize,
    /// Whether the run converged within `max_steps` (the IK ELM's run).
    pub converged: bool,
    /// ||FK(q) - p|| where the IK ELM converged, before a fine stage (m; `position_error_m`
    /// without one).
    pub coarse_position_error_m: f64,
    /// What the fine stage did, if there is one ([`crate::model::IkRefinement`]).
    pub refinement: Option<RefineReport>,
}

/// The start posture of each family's runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StartPostures {
    /// For samples of the upper family (rad).
    pub upper: Vec<f64>,
    /// For samples of the lower family (rad).
    pub lower: Vec<f64>,
}

impl StartPostures {
    /// The start of a sample of `family`.
    pub fn of(&self, family: Family) -> &[f64] {
        match family {
            Family::Upper => &self.upper,
            Family::Lower => &self.lower,
        }
    }
}

/// The start postures of a protocol for a training set of `arm`.
///
/// # Errors
/// As [`StartPosture::resolve`]: a given posture or a training sample of the wrong length, a
/// mean over no sample.
pub fn start_postures(
    cfg: &Table1Config,
    arm: &ArmDescription,
    train: &[RobotSample],
) -> Result<StartPostures, ExperimentError> {
    Ok(StartPostures {
        upper: cfg
            .start
            .resolve("table1.start", arm, train, Some(Family::Upper))?,
        lower: cfg
            .start
            .resolve("table1.start", arm, train, Some(Family::Lower))?,
    })
}

/// Runs the IK ELM on every sample (in parallel, deterministic), judged through the FK of
/// `arm`.
///
/// # Errors
/// [`ExperimentError::Posture`] for start postures of the wrong length,
/// [`ExperimentError::Generation`] for a net that is not an IK ELM of the arm (6 parameters,
/// one state per joint), the errors of [`crate::robot_data::check_arm`], a kinematics error if
/// a run ends with non-finite joint angles.
pub fn run_samples(
    cfg: &Table1Config,
    net: &(impl Dynamics + Sync),
    arm: &ArmDescription,
    start: &StartPostures,
    samples: &[RobotSample],
) -> Result<Vec<IkRun>, ExperimentError> {
    run_samples_with(cfg, net, None, arm, start, samples)
}

/// [`run_samples`] with, where given, a fine stage settling from where the IK ELM converged
/// (`IkRun::refinement`); the errors are judged after it.
///
/// # Errors
/// As [`run_samples`], and a fine net of another shape than the IK ELM.
pub fn run_samples_with(
    cfg: &Table1Config,
    net: &(impl Dynamics + Sync),
    fine: Option<FineStage<'_>>,
    arm: &ArmDescription,
    start: &StartPostures,
    samples: &[RobotSample],
) -> Result<Vec<IkRun>, ExperimentError> {
    crate::robot_data::check_arm(arm)?;
    ExperimentError::check_dof(arm, "table1 start posture (upper)", &start.upper)?;
    ExperimentError::check_dof(arm, "table1 start posture (lower)", &start.lower)?;
    if net.n_params() != 6 || net.n_state() != arm.dof() {
        return Err(ExperimentError::Generation {
            what: "Table 1".into(),
            reason: format!(
                "needs an IK ELM with 6 parameters and {} states, got {} and {}",
                arm.dof(),
                net.n_params(),
                net.n_state()
            ),
        });
    }
    if let Some(f) = &fine
        && (f.net.n_params() != net.n_params() || f.net.n_state() != net.n_state())
    {
        return Err(ExperimentError::Generation {
            what: "Table 1".into(),
            reason: format!(
                "the fine IK ELM has {} parameters and {} states, the IK ELM {} and {}",
                f.net.n_params(),
                f.net.n_state(),
                net.n_params(),
                net.n_state()
            ),
        });
    }
    let grasp_axis = arm.hand().grasp_axis;
    samples
        .par_iter()
        .map(|s| {
            let mut q = start.of(s.family).to_vec();
            let e = s.e();
            let report = net.trial(&e).run(&mut q, cfg.max_steps, cfg.tolerance_rad);
            // The IK ELM's own error, before a fine stage moves q (FK again only if it did).
            let mut pose = arm.chain().forward(&q)?;
            let coarse_position_error_m = pose.translation.distance(s.position);
            let refinement = fine.as_ref().map(|f| f.refine(&e, &mut q));
            if refinement.is_some() {
                pose = arm.chain().forward(&q)?;
            }
            let axis = pose.matrix3 * grasp_axis;
            Ok(IkRun {
                family: s.family,
                position_error_m: pose.translation.distance(s.position),
                orientation_error_rad: axis.angle_between(s.axis),
                reached_family: arm.families().classify(&pose, &q).and_then(paper_family),
                steps: report.steps,
                converged: report.converged,
                coarse_position_error_m,
                refinement,
            })
        })
        .collect()
}

/// Errors of one family on one set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CellStats {
    /// Samples of the family.
    pub samples: usize,
    /// Position error (cm).
    pub position_cm: MeanStd,
    /// Orientation error (deg).
    pub orientation_deg: MeanStd,
    /// Median position error (cm) (the mean is dominated by a few far-off runs).
    pub position_median_cm: f64,
    /// Fraction of runs within 1 cm.
    pub within_1cm: f64,
    /// Fraction of runs that reached a posture of the sample's own family.
    pub same_family: f64,
    /// Fraction of runs that converged.
    pub converged: f64,
    /// Median steps (of the IK ELM's runs).
    pub median_steps: f64,
    /// Position error where the IK ELM converged, before the fine stage (cm; the position
    /// error without one).
    pub coarse_position_cm: MeanStd,
    /// Its median (cm).
    pub coarse_position_median_cm: f64,
    /// Fraction of runs whose fine stage was kept (within the trust radius); `None` without a
    /// fine stage.
    pub refinement_kept: Option<f64>,
    /// Median steps of the fine stage; `None` without one.
    pub refinement_median_steps: Option<f64>,
}

/// Summarises the runs of one family.
pub fn summarize(runs: &[IkRun], family: Family) -> CellStats {
    let of: Vec<&IkRun> = runs.iter().filter(|r| r.family == family).collect();
    let n = of.len();
    let pos: Vec<f64> = of.iter().map(|r| 100.0 * r.position_error_m).collect();
    let ori: Vec<f64> = of
        .iter()
        .map(|r| r.orientation_error_rad.to_degrees())
        .collect();
    let steps: Vec<f64> = of.iter().map(|r| r.steps as f64).collect();
    let coarse: Vec<f64> = of
        .iter()
        .map(|r| 100.0 * r.coarse_position_error_m)
        .collect();
    let frac = |f: &dyn Fn(&IkRun) -> bool| {
        if n == 0 {
            f64::NAN
        } else {
            of.iter().filter(|r| f(r)).count() as f64 / n as f64
        }
    };
    CellStats {
        samples: n,
        position_cm: MeanStd::of(&pos),
        orientation_deg: MeanStd::of(&ori),
        position_median_cm: crate::stats::median(&pos),
        within_1cm: crate::stats::fraction_within(&pos, 1.0),
        same_family: frac(&|r| r.reached_family == Some(r.family)),
        converged: frac(&|r| r.converged),
        median_steps: crate::stats::median(&steps),
        coarse_position_cm: MeanStd::of(&coarse),
        coarse_position_median_cm: crate::stats::median(&coarse),
        refinement_kept: of
            .iter()
            .any(|r| r.refinement.is_some())
            .then(|| frac(&|r| r.refinement.is_some_and(|f| f.kept))),
        refinement_median_steps: of.iter().any(|r| r.refinement.is_some()).then(|| {
            let steps: Vec<f64> = of
                .iter()
                .filter_map(|r| r.refinement.map(|f| f.steps as f64))
                .collect();
            crate::stats::median(&steps)
        }),
    }
}
