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

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::{
    DynamicElm, GaussianFamily, SequenceFamily, SpConfig, Variance, WideMixture,
};
use stick_tool::Stick;
use tool_use::GraspAxisSequences;

use crate::ExperimentError;
use crate::fig7::Fig7Result;
use crate::stats::MeanStd;

/// One extra sequence family of a tool-ELM variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolFamily {
    /// Gaussian sequences with their own S, K, Sigma and row weight.
    Gaussian(GaussianFamily),
    /// The great-circle sequences of [`GraspAxisSequences`], on the run's stick.
    GraspAxis(GraspAxisSequences),
}

impl ToolFamily {
    /// Its row weight.
    pub fn weight(&self) -> f64 {
        match self {
            ToolFamily::Gaussian(f) => f.weight,
            ToolFamily::GraspAxis(f) => f.weight,
        }
    }

    /// The same family with another row weight.
    pub fn with_weight(&self, weight: f64) -> Self {
        let mut f = self.clone();
        match &mut f {
            ToolFamily::Gaussian(g) => g.weight = weight,
            ToolFamily::GraspAxis(g) => g.weight = weight,
        }
        f
    }

    /// The family on `stick` as the trait object the trainer takes.
    pub fn on<'a>(&'a self, stick: &'a Stick) -> Box<dyn SequenceFamily + 'a> {
        match self {
            ToolFamily::Gaussian(f) => Box::new(f.clone()),
            ToolFamily::GraspAxis(f) => Box::new(f.on(stick)),
        }
    }
}

/// A tool-ELM training scheme compared in Fig. 9 left: its state prediction and ELM, and the
/// extra sequence families beside the standard ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolNetVariant {
    /// Short name, used in the report and to choose it.
    pub name: String,
    /// What it changes against the paper's scheme, and why it is tried.
    pub description: String,
    /// S, K, Sigma, dt, unit blocks and the ELM.
    pub tool_net: SpConfig,
    /// Extra sequence families (own K, own row weight).
    #[serde(default)]
    pub families: Vec<ToolFamily>,
}

impl ToolNetVariant {
    /// Whether `other` differs from this variant at most in its name, description and the
    /// families' row weights: then both train from the same sequences
    /// ([`model::train_tool_net_weights`](crate::model::train_tool_net_weights)).
    pub fn same_but_weights(&self, other: &ToolNetVariant) -> bool {
        self.tool_net == other.tool_net
            && self.families.len() == other.families.len()
            && self
                .families
                .iter()
                .zip(&other.families)
                .all(|(a, b)| a.with_weight(1.0) == b.with_weight(1.0))
    }

    /// The families' row weights.
    pub fn weights(&self) -> Vec<f64> {
        self.families.iter().map(ToolFamily::weight).collect()
    }

    /// The extra families on `stick` as trait objects.
    pub fn families_on<'a>(&'a self, stick: &'a Stick) -> Vec<Box<dyn SequenceFamily + 'a>> {
        self.families.iter().map(|f| f.on(stick)).collect()
    }

    /// Checks the state prediction and every family for a tool ELM (p and e of size 6).
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming `prefix` and the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.name.is_empty() {
            return Err(ExperimentError::config(
                format!("{prefix}.name"),
                "must not be empty",
            ));
        }
        self.tool_net
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.tool_net"), e.to_string()))?;
        for (i, f) in self.families.iter().enumerate() {
            f.on(&Stick::paper()).validate(6, 6).map_err(|e| {
                ExperimentError::config(format!("{prefix}.families[{i}]"), e.to_string())
            })?;
        }
        Ok(())
    }
}

/// The name under which the Fig. 7 tool ELM enters the Fig. 9 left comparison; no variant may
/// use it.
pub const RESERVED_VARIANT_NAME: &str = "Fig. 7 preset";

/// How `reproduce` picks the variant it reports as Fig. 9 left.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VariantChoice {
    /// By the rule of [`select_variant`]: among the variants whose loop is open and persistent
    /// on every compared seed, the one with the most Fig. 7 trials within 1 cm and 1 deg.
    Rule,
    /// The variant of this name, whatever the rule says.
    Named(String),
}

/// Fig. 9 left: the tool-ELM variants compared, how one is chosen, and the protocol.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "HysteresisConfig::paper", deny_unknown_fields)]
pub struct HysteresisConfig {
    /// The training schemes compared (the paper-local Fig. 7 net is always compared too).
    pub variants: Vec<ToolNetVariant>,
    /// How the reported variant is chosen.
    pub choice: VariantChoice,
    /// The comparison runs on the first this many network seeds; the chosen variant on all.
    /// 0: no comparison, the variant named by `choice` only (the default: the comparison costs
    /// about 25 s; `fixtures/configs/fig9_variants.json` runs it on 3 seeds).
    pub compare_seeds: usize,
    /// The protocol.
    pub fig9_left: Fig9LeftConfig,
    /// In the run through Eq. 7-8, the arm follows the tool ELM where its hand is within this
    /// distance of the tool ELM's grasp position (m).
    pub coupled_follow_tolerance_m: f64,
}

fn tool_sp(scales_p: f64, scales_x: f64) -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0).with_unit_block(3..6);
    sp.elm = sp
        .elm
        .with_input_weight_scales([[scales_p; 6], [scales_x; 6]].concat());
    sp
}

fn grasp_axis_variant(weight: f64) -> ToolNetVariant {
    ToolNetVariant {
        name: format!("grasp-axis family w {weight}"),
        description: format!(
            "local sequences on the sphere, W_in 0.15 on p, plus 3 great-circle sequences per \
             sample from a random direction (K = 10, row weight {weight}; mirrored into the \
             sample's hemisphere in the range of indifference)"
        ),
        tool_net: tool_sp(0.15, 0.2),
        families: vec![ToolFamily::GraspAxis(GraspAxisSequences {
            weight,
            ..GraspAxisSequences::standard()
        })],
    }
}

impl HysteresisConfig {
    /// The compared variants, and the one the rule chose over them on 3 seeds (`grasp-axis
    /// family w 0.05`), named so that `reproduce` trains only that one.
    ///
    /// - `paper-local, raw`: the paper's sequences with the grasp-axis points left off the sphere.
    /// - `per-block Sigma`: Sigma = diag(0.001 I_3, 0.5 I_3), wide on the grasp axis only.
    /// - `local + wide mix`: 7 local and 3 wide sequences (grasp-axis variance 2).
    /// - `grasp-axis family w 0.1` .. `w 0.02`: [`GraspAxisSequences`] at four row weights (the
    ///   dial between the loop and the accuracy; trained from one set of sequences).
    pub fn paper() -> Self {
        let mut raw = SpConfig::paper().with_dt(1.0);
        raw.elm = raw.elm.with_input_weight_scale(0.2);
        let mut per_block = tool_sp(0.2, 0.2);
        per_block.perturbation.variance =
            Variance::PerComponent(vec![0.001, 0.001, 0.001, 0.5, 0.5, 0.5]);
        let mut mix = tool_sp(0.2, 0.2);
        mix.n_sequences = 10;
        mix.perturbation.wide = Some(WideMixture {
            n_sequences: 3,
            variance: Variance::PerComponent(vec![0.001, 0.001, 0.001, 2.0, 2.0, 2.0]),
        });
        Self {
            variants: vec![
                ToolNetVariant {
                    name: "paper-local, raw".into(),
                    description: "the paper's 7 local sequences exactly: perturbed grasp axes \
                                  left off the unit sphere"
                        .into(),
                    tool_net: raw,
                    families: Vec::new(),
                },
                ToolNetVariant {
                    name: "per-block Sigma".into(),
                    description: "one Sigma per state block: 0.001 on the position, 0.5 on the \
                                  grasp axis, so sequences start far from the sample's direction"
                        .into(),
                    tool_net: per_block,
                    families: Vec::new(),
                },
                ToolNetVariant {
                    name: "local + wide mix".into(),
                    description: "7 local sequences plus 3 per sample with grasp-axis variance 2 \
                                  (row weight 1)"
                        .into(),
                    tool_net: mix,
                    families: Vec::new(),
                },
                grasp_axis_variant(0.1),
                grasp_axis_variant(0.05),
                grasp_axis_variant(0.03),
                grasp_axis_variant(0.02),
            ],
            choice: VariantChoice::Named(grasp_axis_variant(0.05).name),
            compare_seeds: 0,
            fig9_left: Fig9LeftConfig::paper(),
            coupled_follow_tolerance_m: 0.02,
        }
    }

    /// Checks every variant, the choice and the protocol.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        for (i, v) in self.variants.iter().enumerate() {
            v.validate(&format!("{prefix}.variants[{i}]"))?;
            if v.name == RESERVED_VARIANT_NAME {
                return Err(ExperimentError::config(
                    format!("{prefix}.variants[{i}].name"),
                    format!("`{RESERVED_VARIANT_NAME}` names the Fig. 7 net in the comparison"),
                ));
            }
            if self.variants[..i].iter().any(|w| w.name == v.name) {
                return Err(ExperimentError::config(
                    format!("{prefix}.variants[{i}].name"),
                    format!("`{}` is used twice", v.name),
                ));
            }
        }
        if let VariantChoice::Named(name) = &self.choice
            && !self.variants.iter().any(|v| &v.name == name)
        {
            return Err(ExperimentError::config(
                format!("{prefix}.choice"),
                format!("no variant is named `{name}`"),
            ));
        }
        if self.variants.is_empty() {
            return Err(ExperimentError::config(
                format!("{prefix}.variants"),
                "needs at least one variant",
            ));
        }
        if self.compare_seeds == 0 && self.choice == VariantChoice::Rule {
            return Err(ExperimentError::config(
                format!("{prefix}.compare_seeds"),
                "the rule needs at least 1 compared seed (or name the variant in `choice`)",
            ));
        }
        if !(self.coupled_follow_tolerance_m.is_finite() && self.coupled_follow_tolerance_m > 0.0) {
            return Err(ExperimentError::config(
                format!("{prefix}.coupled_follow_tolerance_m"),
                "must be finite and > 0",
            ));
        }
        self.fig9_left.validate(&format!("{prefix}.fig9_left"))
    }
}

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
pub fn run(cfg: &Fig9LeftConfig, net: &DynamicElm) -> Result<Fig9LeftResult, ExperimentError> {
    cfg.validate("fig9_left")?;
    if (net.n_params(), net.n_state()) != (6, 6) {
        return Err(ExperimentError::Generation {
            what: "Fig. 9 left".into(),
            reason: "needs a tool ELM (6 parameters, 6 states)".into(),
        });
    }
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
        for (_, e1) in ramp(from, to, n) {
            trial.impose(0, e1);
            for _ in 0..cfg.steps_per_point {
                trial.step(x);
            }
            e1s.push(e1);
            d1s.push(x[3]);
        }
        (e1s, d1s)
    };
    let mut traces = None;
    let mut repeats = Vec::with_capacity(cfg.repeats);
    for _ in 0..cfg.repeats.max(1) {
        let (e1f, d1f) = sweep(lo, hi, &mut x);
        let (e1b, d1b) = sweep(hi, lo, &mut x);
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

/// One variant's numbers on one network seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantRun {
    /// The network seed.
    pub seed: u64,
    /// Fig. 7 of this tool ELM (its accuracy).
    pub fig7: Fig7Result,
    /// Fig. 9 left: the switches of every sweep.
    pub repeats: Vec<Switches>,
    /// Largest change of a switch between sweeps (m), `None` when a sweep gains or loses a flip.
    pub max_drift_m: Option<f64>,
    /// Every sweep traced the same loop.
    pub persistent: bool,
}

impl VariantRun {
    /// The numbers of one seed's Fig. 7 and Fig. 9 left.
    pub fn new(seed: u64, fig7: Fig7Result, fig9: &Fig9LeftResult) -> Self {
        Self {
            seed,
            fig7,
            repeats: fig9.repeats.clone(),
            max_drift_m: fig9.max_drift_m,
            persistent: fig9.persistent,
        }
    }
}

/// A variant compared over seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantSummary {
    /// Its name.
    pub name: String,
    /// What it changes.
    pub description: String,
    /// Per seed.
    pub runs: Vec<VariantRun>,
    /// Seeds with a flip each way, beyond the range of indifference (first sweep).
    pub open_loop_seeds: usize,
    /// Seeds on which every sweep traced the same loop.
    pub persistent_seeds: usize,
    /// Smallest and largest switch going right over the seeds (m), where it flipped.
    pub switch_forward_range_m: Option<[f64; 2]>,
    /// Smallest and largest switch going left (m).
    pub switch_backward_range_m: Option<[f64; 2]>,
    /// Fig. 7 position error over all trials, mean and std across seeds of the seed means (cm).
    pub fig7_position_cm: MeanStd,
    /// Fig. 7 orientation error, as the position (deg).
    pub fig7_orientation_deg: MeanStd,
    /// Fraction of Fig. 7 trials within 1 cm and 1 deg, across seeds.
    pub fig7_within: MeanStd,
}

fn range_of(values: impl Iterator<Item = Option<f64>>) -> Option<[f64; 2]> {
    values.flatten().fold(None, |acc, v| match acc {
        None => Some([v, v]),
        Some([a, b]) => Some([a.min(v), b.max(v)]),
    })
}

/// The mean over all trials of both solutions.
pub(crate) fn pooled(f: &Fig7Result, pick: impl Fn(&crate::fig7::SolutionStats) -> f64) -> f64 {
    let n = (f.left.trials + f.right.trials) as f64;
    let part = |s: &crate::fig7::SolutionStats| {
        if s.trials == 0 {
            0.0
        } else {
            pick(s) * s.trials as f64
        }
    };
    (part(&f.left) + part(&f.right)) / n
}

impl VariantSummary {
    /// Summarises the runs of one variant; a loop is open when both switches lie beyond
    /// `half_width` (the range of indifference, m).
    pub fn new(name: &str, description: &str, runs: Vec<VariantRun>, half_width: f64) -> Self {
        let first = |r: &VariantRun| r.repeats.first().copied().unwrap_or_default();
        let over =
            |f: &dyn Fn(&VariantRun) -> f64| MeanStd::of(&runs.iter().map(f).collect::<Vec<_>>());
        Self {
            name: name.to_owned(),
            description: description.to_owned(),
            open_loop_seeds: runs
                .iter()
                .filter(|r| first(r).open_beyond(half_width))
                .count(),
            persistent_seeds: runs.iter().filter(|r| r.persistent).count(),
            switch_forward_range_m: range_of(runs.iter().map(|r| first(r).forward_m)),
            switch_backward_range_m: range_of(runs.iter().map(|r| first(r).backward_m)),
            fig7_position_cm: over(&|r| pooled(&r.fig7, |s| s.position_cm.mean)),
            fig7_orientation_deg: over(&|r| pooled(&r.fig7, |s| s.orientation_deg.mean)),
            fig7_within: over(&|r| r.fig7.within_1cm_1deg),
            runs,
        }
    }

    /// Eligible under [`select_variant`]'s rule.
    pub fn eligible(&self) -> bool {
        !self.runs.is_empty()
            && self.open_loop_seeds == self.runs.len()
            && self.persistent_seeds == self.runs.len()
    }
}

/// The rule by which `reproduce` chooses the Fig. 9 left variant: among the variants whose loop
/// is open beyond the range of indifference and persistent on every compared seed, the one with
/// the largest fraction of Fig. 7 trials within 1 cm and 1 deg (ties: the lower orientation
/// error). `None` if no variant qualifies.
pub fn select_variant(summaries: &[VariantSummary]) -> Option<usize> {
    summaries
        .iter()
        .enumerate()
        .filter(|(_, s)| s.eligible())
        .max_by(|(_, a), (_, b)| {
            a.fig7_within.mean.total_cmp(&b.fig7_within.mean).then(
                b.fig7_orientation_deg
                    .mean
                    .total_cmp(&a.fig7_orientation_deg.mean),
            )
        })
        .map(|(i, _)| i)
}

/// Fig. 9 left through the whole model (Eq. 7-8): the same imposed sweep of the tool ELM,
/// with the IK ELM parametrised at every step by the tool ELM's state (mapped to the root
/// frame by the nominal stick pose), and the arm's grasp read back through the ground-truth FK.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig9CoupledResult {
    /// e_1 of the ramp going right (m) (the same ramp as [`Fig9LeftResult`]).
    pub e1_forward_m: Vec<f64>,
    /// The tool ELM's d_1 going right: the coupling runs one way, so it equals
    /// [`Fig9LeftResult::d1_forward`] bit for bit.
    pub tool_d1_forward: Vec<f64>,
    /// The arm's grasp axis through FK, in the nominal tool frame, first component, going right.
    pub arm_d1_forward: Vec<f64>,
    /// Distance of the arm's hand (FK) from the tool ELM's grasp position, going right (m).
    pub arm_error_forward_m: Vec<f64>,
    /// e_1 of the ramp going left (m).
    pub e1_backward_m: Vec<f64>,
    /// The tool ELM's d_1 going left.
    pub tool_d1_backward: Vec<f64>,
    /// The arm's d_1 going left.
    pub arm_d1_backward: Vec<f64>,
    /// The arm's hand error going left (m).
    pub arm_error_backward_m: Vec<f64>,
    /// e_1 where the arm's d_1 first turns negative going right (m); `None`: no flip.
    pub arm_switch_forward_m: Option<f64>,
    /// e_1 where the arm's d_1 first turns positive going left (m); `None`: no flip.
    pub arm_switch_backward_m: Option<f64>,
    /// The hand error counted as following the tool ELM (m).
    pub follow_tolerance_m: f64,
    /// Smallest and largest e_1 at which the arm follows within the tolerance on both sweeps
    /// (m); `None` if nowhere.
    pub follow_range_m: Option<[f64; 2]>,
}

/// Runs Fig. 9 left through Eq. 7-8: the tool ELM at p = 0 with e_1 imposed as in [`run`], the
/// IK ELM of `arm` from `start_q` following it, one sweep right and back; the arm (its FK and
/// grasp axis) counts as following where its hand is within `follow_tolerance_m` of the tool
/// ELM's grasp position.
///
/// # Errors
/// [`ExperimentError::Posture`] for a start posture that is not one angle per joint of `arm`,
/// [`ExperimentError::Generation`] for nets of the wrong shape, a kinematics error if the
/// posture becomes non-finite.
pub fn run_coupled(
    cfg: &Fig9LeftConfig,
    tool_net: &DynamicElm,
    ik_net: &DynamicElm,
    start_q: &[f64],
    placement: &crate::placement::Placement,
    arm: &tool_use::ArmDescription,
    follow_tolerance_m: f64,
) -> Result<Fig9CoupledResult, ExperimentError> {
    cfg.validate("fig9_left")?;
    if !(follow_tolerance_m.is_finite() && follow_tolerance_m > 0.0) {
        return Err(ExperimentError::config(
            "hysteresis.coupled_follow_tolerance_m",
            "must be finite and > 0",
        ));
    }
    ExperimentError::check_dof(
        arm,
        "the start posture of Fig. 9 left through Eq. 7-8",
        start_q,
    )?;
    if (
        tool_net.n_params(),
        tool_net.n_state(),
        ik_net.n_params(),
        ik_net.n_state(),
    ) != (6, 6, 6, arm.dof())
    {
        return Err(ExperimentError::Generation {
            what: "Fig. 9 left through Eq. 7-8".into(),
            reason: format!(
                "needs a tool ELM (6 -> 6) and an IK ELM (6 -> {})",
                arm.dof()
            ),
        });
    }
    let (chain, grasp_axis) = (arm.chain(), arm.hand().grasp_axis);
    let [lo, hi] = cfg.e1_range_m;
    let map = crate::model::tool_to_root_map(*placement);
    let mut cascade = state_prediction::Cascade::new(tool_net, ik_net, &[0.0; 6], map)?;
    let mut e = [lo, 0.0, 0.0, 1.0, 0.0, 0.0];
    let mut q = start_q.to_vec();
    cascade.first_mut().impose(0, lo);
    for _ in 0..cfg.settle_steps {
        cascade.step(&mut e, &mut q);
    }
    let n = cfg.ramp_points;
    let mut sweep = |from: f64, to: f64, e: &mut [f64; 6], q: &mut [f64]| {
        let mut out = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (_, e1) in ramp(from, to, n) {
            cascade.first_mut().impose(0, e1);
            for _ in 0..cfg.steps_per_point {
                cascade.step(e, q);
            }
            let pose = chain.forward(q)?;
            let arm = placement.grasp_to_tool(&stick_tool::Grasp::new(
                pose.translation,
                pose.matrix3 * grasp_axis,
            ));
            out.0.push(e1);
            out.1.push(e[3]);
            out.2.push(arm.axis.x);
            out.3
                .push(arm.position.distance(DVec3::new(e[0], e[1], e[2])));
        }
        Ok::<_, ExperimentError>(out)
    };
    let (e1f, tool_f, arm_f, err_f) = sweep(lo, hi, &mut e, &mut q)?;
    let (e1b, tool_b, arm_b, err_b) = sweep(hi, lo, &mut e, &mut q)?;
    // Ramp point i going right and point n-1-i going left are the same e_1.
    let follow_range_m = range_of((0..n).map(|i| {
        (err_f[i] <= follow_tolerance_m && err_b[n - 1 - i] <= follow_tolerance_m).then_some(e1f[i])
    }));
    Ok(Fig9CoupledResult {
        arm_switch_forward_m: first_crossing(&e1f, &arm_f, true),
        arm_switch_backward_m: first_crossing(&e1b, &arm_b, false),
        e1_forward_m: e1f,
        tool_d1_forward: tool_f,
        arm_d1_forward: arm_f,
        arm_error_forward_m: err_f,
        e1_backward_m: e1b,
        tool_d1_backward: tool_b,
        arm_d1_backward: arm_b,
        arm_error_backward_m: err_b,
        follow_tolerance_m,
        follow_range_m,
    })
}
