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
//! ([`run_coupled`]). These two and the sweep on the arm (`embodied::run_sweep`) drive their
//! closed loops through one settle-and-ramp schedule.

mod coupled;
mod variants;

use serde::{Deserialize, Serialize};
use state_prediction::{Dynamics, Trial};

use crate::ExperimentError;

pub use coupled::{Fig9CoupledResult, run_coupled};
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
    pub(crate) fn schedule(&self) -> Schedule {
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

/// Where one sweep there and back switched.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Switches {
    /// e_1 where d_1 first turns negative going right (m) (linear interpolation); `None`: no
    /// flip.
    pub forward_m: Option<f64>,
    /// e_1 where d_1 first turns positive going left (m); `None`: no flip.
    pub backward_m: Option<f64>,
}

impl Switches {
    /// `forward - backward` when both flips happen (m).
    pub fn loop_width_m(&self) -> Option<f64> {
        self.forward_m.zip(self.backward_m).map(|(f, b)| f - b)
    }

    /// Whether the loop is open beyond the range of indifference: a flip each way, going right
    /// beyond `+half_width`, going left beyond `-half_width`.
    pub fn open_beyond(&self, half_width: f64) -> bool {
        matches!((self.forward_m, self.backward_m), (Some(f), Some(b)) if f > half_width && b < -half_width)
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

/// The `n` imposed values of e_1 of one ramp of Fig. 9 left, with their index: evenly spaced
/// from `from` to `to`, both ends included (`n >= 2`, checked by the configs' `validate`).
pub(crate) fn ramp(from: f64, to: f64, n: usize) -> impl Iterator<Item = (usize, f64)> {
    (0..n).map(move |i| (i, from + (to - from) * i as f64 / (n - 1) as f64))
}

pub(crate) fn first_crossing(e1: &[f64], d1: &[f64], from_positive: bool) -> Option<f64> {
    let sign_ok = |v: f64| if from_positive { v > 0.0 } else { v < 0.0 };
    (1..d1.len()).find_map(|i| {
        (sign_ok(d1[i - 1]) && !sign_ok(d1[i])).then(|| {
            let (a, b) = (d1[i - 1], d1[i]);
            let f = if a != b { a / (a - b) } else { 0.0 };
            e1[i - 1] + f * (e1[i] - e1[i - 1])
        })
    })
}

/// The largest change of a switch from the first sweep's to any later one's (m), `None` if a
/// later sweep gains or loses a flip; `Some(0.0)` for no sweeps or one.
///
/// ```
/// use hysteresis_experiments::fig9::{Switches, max_drift};
/// let s = |f, b| Switches { forward_m: f, backward_m: b };
/// let d = max_drift(&[s(Some(0.4), Some(-0.4)), s(Some(0.41), Some(-0.38))]).unwrap();
/// assert!((d - 0.02).abs() < 1e-12);
/// assert_eq!(max_drift(&[s(Some(0.4), None), s(Some(0.4), Some(-0.4))]), None);
/// ```
pub fn max_drift(repeats: &[Switches]) -> Option<f64> {
    if repeats.is_empty() {
        return Some(0.0);
    }
    let first = repeats.first()?;
    let change = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some((a - b).abs()),
        (None, None) => Some(0.0),
        _ => None,
    };
    repeats.iter().try_fold(0.0_f64, |acc, r| {
        let f = change(first.forward_m, r.forward_m)?;
        let b = change(first.backward_m, r.backward_m)?;
        Some(acc.max(f).max(b))
    })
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

/// The settle-and-ramp schedule every Fig. 9 left sweep follows (on the tool ELM, through
/// Eq. 7-8, on the arm): settle with e_1 held at one end, then ramps of evenly spaced points.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Schedule {
    /// Steps with e_1 held at the start before the first ramp.
    pub(crate) settle_steps: usize,
    /// Ramp points each way (at least 2, checked by the configs).
    pub(crate) ramp_points: usize,
    /// Closed-loop steps per ramp point.
    pub(crate) steps_per_point: usize,
}

/// A closed loop the schedule drives: e_1 imposed, stepped, and read after each ramp point.
pub(crate) trait Driven {
    /// What is recorded at each ramp point.
    type Reading;
    /// Imposes e_1 (m) until the next call.
    fn impose_e1(&mut self, e1: f64);
    /// One closed-loop step.
    fn step(&mut self);
    /// The reading after the steps at ramp point `i`, value `e1`.
    ///
    /// # Errors
    /// Whatever reading the loop's state fails with (e.g. FK of a non-finite posture).
    fn read(&mut self, i: usize, e1: f64) -> Result<Self::Reading, ExperimentError>;
}

impl Schedule {
    /// Holds e_1 at `at` for `settle_steps` steps.
    pub(crate) fn settle(&self, at: f64, driven: &mut impl Driven) {
        driven.impose_e1(at);
        for _ in 0..self.settle_steps {
            driven.step();
        }
    }

    /// One ramp from `from` to `to`: at each of the `ramp_points` values e_1 is imposed, the
    /// loop runs `steps_per_point` steps and is read.
    ///
    /// # Errors
    /// The first failed reading.
    pub(crate) fn sweep<D: Driven>(
        &self,
        from: f64,
        to: f64,
        driven: &mut D,
    ) -> Result<Vec<D::Reading>, ExperimentError> {
        ramp(from, to, self.ramp_points)
            .map(|(i, e1)| {
                driven.impose_e1(e1);
                for _ in 0..self.steps_per_point {
                    driven.step();
                }
                driven.read(i, e1)
            })
            .collect()
    }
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
    fn read(&mut self, _: usize, e1: f64) -> Result<(f64, f64), ExperimentError> {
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
