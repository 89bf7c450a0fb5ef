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
//! so they cannot teach the flip. [`GraspAxisFamily`] adds, per sample, sequences that start from
//! a random grasp direction and run along the great circle to the sample's one, with a small row
//! weight (a NumPy prototype's finding, `docs/research/fig9-left-prototype`).

use glam::DVec3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use state_prediction::{DynamicElm, SequenceFamily, SpError};
use stick_tool::{Stick, ToolConfig};

use crate::ExperimentError;

/// Extra state-prediction sequences for the tool ELM: the position decays as in the paper, the
/// grasp axis travels along the great circle from a random start direction to the sample's.
///
/// For samples in the range of indifference the start direction is mirrored into the sample's
/// hemisphere (both directions are valid there, so neither may repel the other); at the ends any
/// start is kept, so the forbidden direction is shown flowing into the allowed one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspAxisFamily {
    /// Sequences per sample.
    pub n_sequences: usize,
    /// K, points per sequence.
    pub n_steps: usize,
    /// Row weight in the ridge sums (the paper's sequences have 1).
    pub weight: f64,
    /// Variance of the position perturbation (m^2), as the paper's Sigma.
    pub position_variance: f64,
    /// The tool whose morphology decides where the mirroring applies.
    pub stick: Stick,
}

impl GraspAxisFamily {
    /// The prototype's recommendation: 3 sequences, K = 10, weight 0.05, Sigma = 0.001.
    pub fn prototype() -> Self {
        Self {
            n_sequences: 3,
            n_steps: 10,
            weight: 0.05,
            position_variance: 0.001,
            stick: Stick::paper(),
        }
    }
}

fn normal3(rng: &mut dyn Rng) -> DVec3 {
    DVec3::new(
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
    )
}

impl SequenceFamily for GraspAxisFamily {
    fn n_sequences(&self) -> usize {
        self.n_sequences
    }

    fn n_steps(&self) -> usize {
        self.n_steps
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn validate(&self, n_params: usize, n_state: usize) -> Result<(), SpError> {
        if n_params != 6 || n_state != 6 {
            return Err(SpError::DimensionMismatch {
                what: "GraspAxisFamily needs p = (s, theta) and e = (position, grasp axis)",
                expected: 6,
                found: if n_params != 6 { n_params } else { n_state },
            });
        }
        if !(self.position_variance.is_finite() && self.position_variance >= 0.0) {
            return Err(SpError::InvalidConfig {
                field: "position_variance",
                reason: format!("must be finite and >= 0, got {}", self.position_variance),
            });
        }
        Ok(())
    }

    /// Draws: the start direction (3 normals, normalised), then the position perturbation
    /// (3 normals).
    fn sequence(
        &self,
        _n: usize,
        _s: usize,
        p: &[f64],
        x: &[f64],
        rng: &mut dyn Rng,
        points: &mut [f64],
    ) {
        let pos_n = DVec3::new(x[0], x[1], x[2]);
        let d_n = DVec3::new(x[3], x[4], x[5]).normalize_or_zero();
        let mut d0 = normal3(rng).normalize_or(DVec3::X);
        let nu = normal3(rng) * self.position_variance.sqrt();
        let config = ToolConfig::from_slice(p).unwrap_or_default();
        let t = self.stick.coordinate_of(&config, pos_n);
        if t.abs() <= self.stick.morphology.indifference_half_width_m && d0.dot(d_n) < 0.0 {
            d0 -= 2.0 * d0.dot(d_n) * d_n;
        }
        let angle = d_n.angle_between(d0);
        let towards = (d0 - d0.dot(d_n) * d_n).normalize_or(d_n.any_orthonormal_vector());
        let k_max = self.n_steps as f64;
        for (k, point) in points.chunks_exact_mut(6).enumerate() {
            let c = (1.0 - (k + 1) as f64 / k_max).powi(2);
            let pos = pos_n + c * nu;
            let a = c * angle;
            let d = d_n * a.cos() + towards * a.sin();
            point.copy_from_slice(&[pos.x, pos.y, pos.z, d.x, d.y, d.z]);
        }
    }
}

/// The tool-ELM variant trained for Fig. 9 left, beside the paper-local one of Fig. 7.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "HysteresisConfig::prototype", deny_unknown_fields)]
pub struct HysteresisConfig {
    /// Its state prediction and ELM: the paper's local sequences with the grasp-axis points
    /// renormalised (`unit_blocks` = [3..6]), W_in scale 0.15 on the p columns and 0.2 on the
    /// state columns.
    pub tool_net: state_prediction::SpConfig,
    /// The extra great-circle sequences that teach the end morphology.
    pub grasp_axis_family: GraspAxisFamily,
    /// The protocol.
    pub fig9_left: Fig9LeftConfig,
}

impl HysteresisConfig {
    /// The NumPy prototype's recommendation, re-measured in Rust (`docs/REPRODUCTION.md`).
    pub fn prototype() -> Self {
        let mut tool_net = state_prediction::SpConfig::paper()
            .with_dt(1.0)
            .with_unit_block(3..6);
        tool_net.elm = tool_net
            .elm
            .with_input_weight_scales([[0.15; 6], [0.2; 6]].concat());
        Self {
            tool_net,
            grasp_axis_family: GraspAxisFamily::prototype(),
            fig9_left: Fig9LeftConfig::paper(),
        }
    }
}

/// The protocol of Fig. 9 left.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fig9LeftConfig {
    /// Steps at the start end before the ramp, from a grasp with the allowed direction.
    pub settle_steps: usize,
    /// Ramp points each way (e_1 linear from one end to the other).
    pub ramp_points: usize,
    /// Closed-loop steps per ramp point.
    pub steps_per_point: usize,
    /// The ramp's ends (m) (the paper's: -0.5 to 0.5).
    pub e1_range_m: [f64; 2],
}

impl Fig9LeftConfig {
    /// The protocol used: settle 300 steps, 200 points each way, 30 steps per point, -0.5..0.5.
    pub fn paper() -> Self {
        Self {
            settle_steps: 300,
            ramp_points: 200,
            steps_per_point: 30,
            e1_range_m: [-0.5, 0.5],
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
    /// e_1 where d_1 first turns negative going right (m) (linear interpolation); `None`: no
    /// flip.
    pub switch_forward_m: Option<f64>,
    /// e_1 where d_1 first turns positive going left (m); `None`: no flip.
    pub switch_backward_m: Option<f64>,
    /// `switch_forward_m - switch_backward_m` when both flips happen (m).
    pub loop_width_m: Option<f64>,
}

fn first_crossing(e1: &[f64], d1: &[f64], from_positive: bool) -> Option<f64> {
    let sign_ok = |v: f64| if from_positive { v > 0.0 } else { v < 0.0 };
    (1..d1.len()).find_map(|i| {
        (sign_ok(d1[i - 1]) && !sign_ok(d1[i])).then(|| {
            let (a, b) = (d1[i - 1], d1[i]);
            let f = if a != b { a / (a - b) } else { 0.0 };
            e1[i - 1] + f * (e1[i] - e1[i - 1])
        })
    })
}

/// Runs Fig. 9 left on a tool ELM at p = 0.
pub fn run(cfg: &Fig9LeftConfig, net: &DynamicElm) -> Fig9LeftResult {
    let [lo, hi] = cfg.e1_range_m;
    let mut trial = net.trial(&[0.0; 6]);
    let mut x = [lo, 0.0, 0.0, 1.0, 0.0, 0.0];
    trial.impose(0, lo);
    for _ in 0..cfg.settle_steps {
        trial.step(&mut x);
    }
    let n = cfg.ramp_points;
    let mut sweep = |from: f64, to: f64, x: &mut [f64; 6]| {
        let mut e1s = Vec::with_capacity(n);
        let mut d1s = Vec::with_capacity(n);
        for i in 0..n {
            let e1 = from + (to - from) * i as f64 / (n - 1) as f64;
            trial.impose(0, e1);
            for _ in 0..cfg.steps_per_point {
                trial.step(x);
            }
            e1s.push(e1);
            d1s.push(x[3]);
        }
        (e1s, d1s)
    };
    let (e1_forward_m, d1_forward) = sweep(lo, hi, &mut x);
    let (e1_backward_m, d1_backward) = sweep(hi, lo, &mut x);
    let switch_forward_m = first_crossing(&e1_forward_m, &d1_forward, true);
    let switch_backward_m = first_crossing(&e1_backward_m, &d1_backward, false);
    let loop_width_m = switch_forward_m.zip(switch_backward_m).map(|(f, b)| f - b);
    Fig9LeftResult {
        e1_forward_m,
        d1_forward,
        e1_backward_m,
        d1_backward,
        switch_forward_m,
        switch_backward_m,
        loop_width_m,
    }
}
