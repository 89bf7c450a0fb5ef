//! Fig. 9 left (paper Sect. 5.2): the motor hysteresis of the tool ELM, and the training family
//! that teaches the stick's end morphology.
//!
//! Protocol: at tool configuration p = 0 the hand's position along the stick, e_1, is imposed and
//! ramped from one end to the other and back while the other state components evolve (Eq. 7 with
//! e_1 overwritten after each step); the grasp axis' first component d_1 is recorded. With the
//! morphology learned, d_1 stays on its sign through the range of indifference and flips only
//! where the current direction is forbidden: a loop.
//!
//! The paper's local perturbations never start a sequence near the forbidden direction at an end,
//! so they cannot teach the flip. The variants compared here add, among others, the grasp-axis
//! sequences of [`tool_use::grasp_axis`]: per sample, sequences that start from a random grasp
//! direction and run along the great circle to the sample's one, with a small row weight.
//!
//! This module holds the protocol and its result ([`run`]); `variants` the training schemes
//! compared, how one is chosen and their summaries ([`HysteresisConfig`], [`select_variant`]);
//! `coupled` the run through Eq. 7-8, the arm following the tool ELM and read back by FK
//! ([`run_coupled`], a call of the one sweep in the arm, [`tool_use::arm_sweep`]). The tool ELM's
//! own sweep and the sweep in the arm drive their closed loops through one settle-and-ramp
//! schedule ([`tool_use::arm_sweep::Schedule`]).

mod coupled;
mod variants;

use serde::{Deserialize, Serialize};
use state_prediction::{Dynamics, Trial};

use crate::ExperimentError;

pub use coupled::{Fig9CoupledResult, run_coupled};
use tool_use::arm_sweep::{Driven, Schedule, first_crossing};
pub use tool_use::arm_sweep::{Switches, max_drift};
pub(crate) use variants::pooled;
pub use variants::{
    FIG7_NET, HysteresisConfig, ToolNetVariant, VariantChoice, VariantRun, VariantSummary,
    select_variant,
};

/// The protocol of Fig. 9 left.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "Fig9LeftConfig::paper", deny_unknown_fields)]
pub struct Fig9LeftConfig {
    /// Steps at the start end before the ramp, from a grasp with the allowed direction.
    pub settle_steps: usize,
    /// Ramp points each way (e_1 linear from one end to the other).
    pub ramp_points: usize,
    /// Closed-loop steps per ramp point.
    pub steps_per_point: usize,
    /// The ramp's ends (m) (the paper's: -0.5 to 0.5).
    pub e1_range_m: [f64; 2],
    /// Sweeps there and back, each continuing from the state the previous one left
    /// (persistence, Sect. 5.1); the traces are those of the first.
    pub repeats: usize,
    /// Largest change of a switch point between repeats that still counts as the same loop (m).
    pub persistence_tolerance_m: f64,
}

impl Fig9LeftConfig {
    /// Its settle-and-ramp schedule.
    pub fn schedule(&self) -> Schedule {
        Schedule {
            settle_steps: self.settle_steps,
            ramp_points: self.ramp_points,
            steps_per_point: self.steps_per_point,
        }
    }

    /// The protocol used: settle 300 steps, 200 points each way, 30 steps per point, -0.5..0.5,
    /// 3 repeats, the same loop within 1 cm (two ramp points).
    pub fn paper() -> Self {
        Self {
            settle_steps: 300,
            ramp_points: 200,
            steps_per_point: 30,
            e1_range_m: [-0.5, 0.5],
            repeats: 3,
            persistence_tolerance_m: 0.01,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.ramp_points < 2 {
            return Err(ExperimentError::config(
                format!("{prefix}.ramp_points"),
                "must be at least 2",
            ));
        }
        if self.steps_per_point == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.steps_per_point"),
                "must be at least 1",
            ));
        }
        if self.repeats == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.repeats"),
                "must be at least 1",
            ));
        }
        if !(self.persistence_tolerance_m.is_finite() && self.persistence_tolerance_m >= 0.0) {
            return Err(ExperimentError::config(
                format!("{prefix}.persistence_tolerance_m"),
                "must be finite and >= 0",
            ));
        }
        let [a, b] = self.e1_range_m;
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(ExperimentError::config(
                format!("{prefix}.e1_range_m"),
                "need finite min < max",
            ));
        }
        Ok(())
    }
}

/// The numbers of Fig. 9 left.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig9LeftResult {
    /// e_1 of the ramp going right (m).
    pub e1_forward_m: Vec<f64>,
    /// d_1 after each point going right.
    pub d1_forward: Vec<f64>,
    /// e_1 of the ramp going left (m).
    pub e1_backward_m: Vec<f64>,
    /// d_1 after each point going left.
    pub d1_backward: Vec<f64>,
    /// e_1 where d_1 first turns negative going right (m) (first sweep); `None`: no flip.
    pub switch_forward_m: Option<f64>,
    /// e_1 where d_1 first turns positive going left (m) (first sweep); `None`: no flip.
    pub switch_backward_m: Option<f64>,
    /// `switch_forward_m - switch_backward_m` when both flips happen (m).
    pub loop_width_m: Option<f64>,
    /// The switches of every sweep, the first included.
    pub repeats: Vec<Switches>,
    /// Largest change of a switch point from the first sweep to a later one (m); `None` when
    /// a later sweep gains or loses a flip.
    pub max_drift_m: Option<f64>,
    /// Every sweep traces the same loop: the same flips, each within the tolerance.
    pub persistent: bool,
}

impl Fig9LeftResult {
    /// The first sweep's switches.
    pub fn switches(&self) -> Switches {
        Switches {
            forward_m: self.switch_forward_m,
            backward_m: self.switch_backward_m,
        }
    }
}

/// Runs Fig. 9 left on a tool ELM at p = 0: settle at the left end with d = +x, then
/// `repeats` sweeps right and back, each from the state the previous one left.
///
/// # Errors
/// [`ExperimentError::Config`] for an invalid `cfg`, [`ExperimentError::Generation`] for a
/// net that is not a tool ELM (6 parameters, 6 states).
pub fn run(cfg: &Fig9LeftConfig, net: &impl Dynamics) -> Result<Fig9LeftResult, ExperimentError> {
    cfg.validate("fig9_left")?;
    if (net.n_params(), net.n_state()) != (6, 6) {
        return Err(ExperimentError::Generation {
            what: "Fig. 9 left".into(),
            reason: "needs a tool ELM (6 parameters, 6 states)".into(),
        });
    }
    let [lo, hi] = cfg.e1_range_m;
    let mut tool = ToolLoop {
        trial: net.trial(&[0.0; 6]),
        x: [lo, 0.0, 0.0, 1.0, 0.0, 0.0],
    };
    let schedule = cfg.schedule();
    schedule.settle(lo, &mut tool);
    let mut traces = None;
    let mut repeats = Vec::with_capacity(cfg.repeats);
    for _ in 0..cfg.repeats.max(1) {
        let (e1f, d1f): (Vec<f64>, Vec<f64>) =
            schedule.sweep(lo, hi, &mut tool)?.into_iter().unzip();
        let (e1b, d1b): (Vec<f64>, Vec<f64>) =
            schedule.sweep(hi, lo, &mut tool)?.into_iter().unzip();
        repeats.push(Switches {
            forward_m: first_crossing(&e1f, &d1f, true),
            backward_m: first_crossing(&e1b, &d1b, false),
        });
        traces.get_or_insert((e1f, d1f, e1b, d1b));
    }
    let (e1_forward_m, d1_forward, e1_backward_m, d1_backward) =
        traces.expect("at least one sweep runs");
    let first = repeats[0];
    let max_drift_m = max_drift(&repeats);
    Ok(Fig9LeftResult {
        e1_forward_m,
        d1_forward,
        e1_backward_m,
        d1_backward,
        switch_forward_m: first.forward_m,
        switch_backward_m: first.backward_m,
        loop_width_m: first.loop_width_m(),
        persistent: max_drift_m.is_some_and(|d| d <= cfg.persistence_tolerance_m),
        max_drift_m,
        repeats,
    })
}

/// The tool ELM alone at p = 0, read as (e_1, d_1).
struct ToolLoop<'a> {
    trial: Trial<'a>,
    x: [f64; 6],
}

impl Driven for ToolLoop<'_> {
    type Reading = (f64, f64);
    fn impose_e1(&mut self, e1: f64) {
        self.trial.impose(0, e1);
    }
    fn step(&mut self) {
        self.trial.step(&mut self.x);
    }
    fn read(&mut self, _: usize, e1: f64) -> Result<(f64, f64), tool_use::ToolUseError> {
        Ok((e1, self.x[3]))
    }
}

/// The smallest and largest of the values present.
pub(crate) fn range_of(values: impl Iterator<Item = Option<f64>>) -> Option<[f64; 2]> {
    values.flatten().fold(None, |acc, v| match acc {
        None => Some([v, v]),
        Some([a, b]) => Some([a.min(v), b.max(v)]),
    })
}
