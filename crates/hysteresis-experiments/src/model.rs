//! The coupled model of Eq. 7-8: the tool ELM and the inverse-kinematics ELM, both trained by
//! state prediction, and the map between them.
//!
//! - Tool ELM: parameters p = (s, θ) (6), state e = (position, grasp axis) (6) in the nominal
//!   tool frame; the grasp axis (state components 3..6) is renormalised after every step.
//! - IK ELM: parameters e in the root frame (6), state q (the arm's joint angles, 7 for the
//!   iCub left arm).
//! - Between them: the nominal stick pose ([`tool_use::Placement`]) maps the tool ELM's state to the IK
//!   ELM's parameters.

use faer::Mat;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use state_prediction::{
    Committee, DynamicElm, OpenFit, SequenceFamily, SpConfig, SpError, train_families,
};
use stick_tool::Stick;
use tool_use::ExtraFamily;

use crate::ExperimentError;
use crate::dataset::ToolSample;
use crate::robot_data::RobotSample;
use crate::table1::StartPostures;

pub use tool_use::coupled::{IK_NET_STREAM, TOOL_NET_STREAM, rng_for, tool_to_root_map};

fn matrix<const N: usize>(rows: impl ExactSizeIterator<Item = [f64; N]>) -> Mat<f64> {
    let rows: Vec<[f64; N]> = rows.collect();
    Mat::from_fn(rows.len(), N, |i, j| rows[i][j])
}

/// Trains the tool ELM on D1 (grasps on `stick`) with network seed `seed`: the standard
/// sequences of `cfg` plus the extra sequence `families` (each with its own K and row weight).
///
/// # Errors
/// The state-prediction errors (config, non-finite data, a singular system).
pub fn train_tool_net(
    cfg: &SpConfig,
    families: &[ExtraFamily],
    stick: &Stick,
    data: &[ToolSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    let families: Vec<_> = families.iter().map(|f| f.on(stick)).collect();
    let families: Vec<&dyn SequenceFamily> = families.iter().map(AsRef::as_ref).collect();
    train_tool_net_with(cfg, &families, data, seed)
}

/// [`train_tool_net`] with any sequence families, as trait objects (e.g. a
/// [`tool_use::grasp_axis::GraspAxisFamily`] on another tool).
///
/// # Errors
/// As [`train_tool_net`].
pub fn train_tool_net_with(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    data: &[ToolSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    let p = matrix(data.iter().map(|s| s.config.to_array()));
    let e = matrix(data.iter().map(|s| s.grasp.to_array()));
    let mut rng = rng_for(seed, TOOL_NET_STREAM);
    let net = train_families(cfg, p.as_ref(), e.as_ref(), families, &mut rng)?;
    Ok(net.with_unit_block(3..6)?)
}

/// M ELMs run as one closed loop on the mean of their velocities
/// ([`state_prediction::Committee`]; not in the paper, whose nets are one each): the tool ELMs
/// ([`train_tool_committee`]) or the IK ELMs ([`train_ik_committee`]). Member `j` of network
/// seed `s` is trained as the single net with seed `s + j * seed_stride`, so member 0 is the
/// seed's single net and `size = 1` gives the single net's numbers bit for bit. The members
/// share the data and every hyperparameter; they differ only in their draws (hidden layer,
/// sequences). Fixpoints the data put there are common to all of them, the spurious ones
/// (beyond the stick ends, at strongly turned poses; another family's basin) differ from net
/// to net and the mean weakens them, and the mean of M fits is nearer the data than one
/// (`docs/REPRODUCTION.md`, Fig. 7 and Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default = "CommitteeConfig::preset", deny_unknown_fields)]
pub struct CommitteeConfig {
    /// M, the number of nets (1: the single net; preset 5 for the tool ELMs, 2 for the IK
    /// ELMs).
    pub size: usize,
    /// Offset between the members' seeds (preset 100). Network seeds closer than
    /// `size * seed_stride` share members.
    pub seed_stride: u64,
}

impl CommitteeConfig {
    /// The tool ELMs' preset: M = 5 nets (of R = 500 each in the preset), seeds `s`,
    /// `s + 100`, ..., `s + 400`.
    pub fn preset() -> Self {
        Self {
            size: 5,
            seed_stride: 100,
        }
    }

    /// The IK ELMs' preset: M = 2 nets (of the paper's R = 1000 each), seeds `s`, `s + 100`.
    pub fn ik_preset() -> Self {
        Self {
            size: 2,
            ..Self::preset()
        }
    }

    /// One net: the paper's setting.
    pub fn single() -> Self {
        Self {
            size: 1,
            ..Self::preset()
        }
    }

    /// The seeds of network seed `seed`'s members, in the committee's order.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] if a member's seed overflows `u64`.
    pub fn member_seeds(&self, seed: u64) -> Result<Vec<u64>, ExperimentError> {
        (0..self.size as u64)
            .map(|j| {
                j.checked_mul(self.seed_stride)
                    .and_then(|o| seed.checked_add(o))
                    .ok_or_else(|| {
                        ExperimentError::config(
                            "committee.seed_stride",
                            format!("member {j} of seed {seed} has no u64 seed"),
                        )
                    })
            })
            .collect()
    }

    /// The committee of network seed `seed`: member `j` is `train(seed + j * seed_stride)`,
    /// trained in parallel (each from its own seed, so the result does not depend on the
    /// thread count).
    ///
    /// # Errors
    /// [`CommitteeConfig::member_seeds`]'s, the first member's training error, and
    /// [`Committee::new`]'s for nets that do not fit together.
    pub fn train(
        &self,
        seed: u64,
        train: impl Fn(u64) -> Result<DynamicElm, ExperimentError> + Sync,
    ) -> Result<Committee, ExperimentError> {
        let nets = self
            .member_seeds(seed)?
            .into_par_iter()
            .map(&train)
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Committee::new(nets)?)
    }

    /// Checks the fields; the error names the first bad one.
    ///
    /// # Errors
    /// [`ExperimentError::Config`].
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.size == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.size"),
                "M must be at least 1",
            ));
        }
        if self.size > 1 && self.seed_stride == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.seed_stride"),
                "must be > 0 for more than one net (else the members are one net M times)",
            ));
        }
        Ok(())
    }
}

/// The committee of tool ELMs of network seed `seed` ([`CommitteeConfig::train`]): its members
/// trained as [`train_tool_net`].
///
/// # Errors
/// As [`train_tool_net`] and [`CommitteeConfig::train`].
pub fn train_tool_committee(
    cfg: &SpConfig,
    families: &[ExtraFamily],
    committee: &CommitteeConfig,
    stick: &Stick,
    data: &[ToolSample],
    seed: u64,
) -> Result<Committee, ExperimentError> {
    committee.train(seed, |s| train_tool_net(cfg, families, stick, data, s))
}

/// [`train_tool_net_with`] for several settings of the families' row weights (one net per
/// entry of `weights`), sharing the hidden layer and the sequences
/// ([`state_prediction::train_family_weights`]). A setting's net does not depend on the
/// others trained beside it.
///
/// # Errors
/// As [`train_tool_net`], and a setting of the wrong length.
pub fn train_tool_net_weights(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    weights: &[Vec<f64>],
    data: &[ToolSample],
    seed: u64,
) -> Result<Vec<DynamicElm>, ExperimentError> {
    let p = matrix(data.iter().map(|s| s.config.to_array()));
    let e = matrix(data.iter().map(|s| s.grasp.to_array()));
    let mut rng = rng_for(seed, TOOL_NET_STREAM);
    let nets = state_prediction::train_family_weights(
        cfg,
        p.as_ref(),
        e.as_ref(),
        families,
        weights,
        &mut rng,
    )?;
    nets.into_iter()
        .map(|net| Ok(net.with_unit_block(3..6)?))
        .collect()
}

/// Extra sequences for the IK ELM that start where the protocols start: at the start posture of
/// each sample's family (`table1.start`, the family's mean posture in the preset), perturbed by
/// `N(0, variance I)`, and run to the sample as the standard sequences do,
/// `q^(k) = q_n + (1 - k/K)^2 (q_0 - q_n)`. Not in the paper: Table 1's runs start there, far
/// from the paper's local perturbations, and 5-18% of them fell into another family's basin
/// without these (`docs/REPRODUCTION.md`, "Table 1").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSequences {
    /// S, sequences per sample (preset 3).
    pub n_sequences: usize,
    /// K, points per sequence (at least 2; preset 10).
    pub n_steps: usize,
    /// Row weight in the ridge sums (the standard sequences have 1; preset 0.3).
    pub weight: f64,
    /// Sigma, the variance of the start's perturbation (rad^2, every joint; preset 0.05).
    pub variance: f64,
}

impl StartSequences {
    /// 3 sequences per sample, K = 10, row weight 0.3, variance 0.05 rad^2.
    pub fn preset() -> Self {
        Self {
            n_sequences: 3,
            n_steps: 10,
            weight: 0.3,
            variance: 0.05,
        }
    }

    /// The revisit sequences' values (`ExperimentConfig::ik_revisits`, off in the preset;
    /// `fixtures/configs/ik_revisits.json`): 1 sequence per sample, K = 10, row weight 0.3, no
    /// perturbation (the run's end itself).
    pub fn revisit_preset() -> Self {
        Self {
            n_sequences: 1,
            n_steps: 10,
            weight: 0.3,
            variance: 0.0,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming `prefix` and the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.n_steps < 2 {
            return Err(ExperimentError::config(
                format!("{prefix}.n_steps"),
                format!("K must be at least 2, got {}", self.n_steps),
            ));
        }
        for (field, v) in [("weight", self.weight), ("variance", self.variance)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ExperimentError::config(
                    format!("{prefix}.{field}"),
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Extra sequences for the IK ELM where only one solution family exists: for each sample with
/// no sample of another family within `radius_m` and `max_angle_rad` of its hand pose (the
/// criterion of Fig. 9 right's path support), a sequence from the posture of the nearest sample
/// of another family (by hand position; perturbed by `N(0, variance I)`) to the sample,
/// `q^(k) = q_n + (1 - k/K)^2 (q_0 - q_n)`; for the other samples the sequence stays at `q_n`
/// (zero increments, weighting the sample's own fixpoint). Not in the paper: they teach the
/// net that where D2 holds one family the other's postures flow into it, so a posture carried
/// along Fig. 9 right's path changes family where its family's data end instead of persisting
/// into a region without them (`docs/REPRODUCTION.md`, "Fig. 9 right").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossFamilySequences {
    /// Sequences per sample (preset 1).
    pub n_sequences: usize,
    /// K, points per sequence (at least 2; preset 10).
    pub n_steps: usize,
    /// Row weight in the ridge sums (the standard sequences have 1; preset 0.9).
    pub weight: f64,
    /// Variance of the start's perturbation (rad^2, every joint; preset 0: the nearest
    /// posture itself).
    pub variance: f64,
    /// Another family's sample within this distance of the hand position (m; preset 0.05)...
    pub radius_m: f64,
    /// ... and this angle between the grasp axes (rad; preset 30 deg) makes a sample's
    /// sequence stay at the sample.
    pub max_angle_rad: f64,
}

impl CrossFamilySequences {
    /// The preset (field docs).
    pub fn preset() -> Self {
        Self {
            n_sequences: 1,
            n_steps: 10,
            weight: 0.9,
            variance: 0.0,
            radius_m: 0.05,
            max_angle_rad: 30f64.to_radians(),
        }
    }

    /// Checks the fields; the error names the first bad one.
    ///
    /// # Errors
    /// [`ExperimentError::Config`].
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.n_steps < 2 {
            return Err(ExperimentError::config(
                format!("{prefix}.n_steps"),
                format!("K must be at least 2, got {}", self.n_steps),
            ));
        }
        for (field, v) in [
            ("weight", self.weight),
            ("variance", self.variance),
            ("radius_m", self.radius_m),
            ("max_angle_rad", self.max_angle_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ExperimentError::config(
                    format!("{prefix}.{field}"),
                    format!("must be finite and >= 0, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// The start posture of each sample of `data` (see the type's docs): the nearest
    /// other-family sample's posture where no other-family sample is near, else the sample's
    /// own. Quadratic in the samples (a million distance tests for D2).
    pub fn starts<'a>(&self, data: &'a [RobotSample]) -> Vec<&'a [f64]> {
        data.iter()
            .map(|s| {
                let others = data.iter().filter(|o| o.family != s.family);
                let near = others.clone().any(|o| {
                    o.position.distance(s.position) <= self.radius_m
                        && o.axis.angle_between(s.axis) <= self.max_angle_rad
                });
                let nearest = others.min_by(|a, b| {
                    a.position
                        .distance(s.position)
                        .total_cmp(&b.position.distance(s.position))
                });
                match nearest {
                    Some(o) if !near => o.q.as_slice(),
                    _ => s.q.as_slice(),
                }
            })
            .collect()
    }
}

/// The ChaCha8 stream of a network seed that draws the fine IK ELMs of an [`IkRefinement`]
/// (apart from the IK ELM's, so that the two nets of one seed do not share their draws).
pub const IK_FINE_NET_STREAM: u64 = 20;

/// Coarse-to-fine IK (beyond the paper; `ExperimentConfig::ik_refinement`): a fine IK ELM
/// settles from where the IK ELM converged ([`state_prediction::Refinement`]).
///
/// The IK ELM's wide, start and cross-family sequences give it the basins the protocols need
/// (each run in its family's basin) but compete with the local sequences in the fit, so its
/// fixpoints lie 0.3-0.5 cm (median) from the targets. A net trained on the paper's local
/// sequences alone (the paper's IK ELM) has fixpoints within 0.05-0.1 cm but small basins.
/// The fine net is such a net; it only ever moves the IK ELM's posture within the trust
/// radius, so the IK ELM still decides the basin (`docs/REPRODUCTION.md`, Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "IkRefinement::preset", deny_unknown_fields)]
pub struct IkRefinement {
    /// The fine net's state prediction (preset: the paper's, `SpConfig::paper()`: R = 1000,
    /// S = 7 local sequences of K = 5, Sigma = 0.001 I, W_in U(-0.2, 0.2), run at dt = 1 like
    /// the IK ELM); it gets none of the IK ELM's extra, start or cross-family sequences.
    pub net: SpConfig,
    /// Its committee (preset M = 2, seeds s + 100 j on [`IK_FINE_NET_STREAM`]).
    pub committee: CommitteeConfig,
    /// The fine run (preset: at most 20 steps, to a step below 1e-6 rad, kept within 1 rad
    /// of the IK ELM's posture). A few steps polish the posture; run to convergence
    /// (hundreds of steps) the fine net drifts along the arm's self-motion, where it has no
    /// data, and the means get worse (`docs/REPRODUCTION.md`).
    pub run: state_prediction::Refinement,
}

impl IkRefinement {
    /// The preset (see the fields).
    pub fn preset() -> Self {
        Self {
            net: SpConfig::paper().with_dt(1.0),
            committee: CommitteeConfig::ik_preset(),
            run: state_prediction::Refinement {
                max_steps: 20,
                tolerance: 1e-6,
                trust_radius: 1.0,
            },
        }
    }

    /// Checks the fields; the error names the first bad one.
    ///
    /// # Errors
    /// [`ExperimentError::Config`].
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        self.net
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.net"), e.to_string()))?;
        self.committee.validate(&format!("{prefix}.committee"))?;
        self.run
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.run"), e.to_string()))
    }

    /// The fine committee of network seed `seed`, trained on D2 (`data`) with the paper's
    /// local sequences of [`IkRefinement::net`] only.
    ///
    /// # Errors
    /// As [`train_ik_net_with`] and [`CommitteeConfig::train`].
    pub fn train(&self, data: &[RobotSample], seed: u64) -> Result<Committee, ExperimentError> {
        let none = IkSequences {
            families: &[],
            start: None,
            cross: None,
            revisits: None,
        };
        self.committee.train(seed, |s| {
            train_ik_net_on(&self.net, &none, data, s, IK_FINE_NET_STREAM)
        })
    }
}

/// An IK ELM's fine stage: the fine net and how it runs ([`IkRefinement`]).
#[derive(Clone, Copy, Debug)]
pub struct FineStage<'a> {
    /// The fine committee.
    pub net: &'a Committee,
    /// How it settles.
    pub run: &'a state_prediction::Refinement,
}

impl FineStage<'_> {
    /// Refines `q` (where the IK ELM converged for parameters `e`) in place.
    pub fn refine(&self, e: &[f64], q: &mut [f64]) -> state_prediction::RefineReport {
        let mut start = vec![0.0; q.len()];
        self.run.refine(self.net, e, q, &mut start)
    }
}

/// The IK ELM's sequences beyond the paper's local ones: its extra families
/// (`ExperimentConfig::ik_families`), the [`StartSequences`] with the start postures they run
/// from, and the [`CrossFamilySequences`].
#[derive(Clone, Copy, Debug)]
pub struct IkSequences<'a> {
    /// Extra families (Gaussian only for an IK ELM).
    pub families: &'a [ExtraFamily],
    /// Start sequences and each family's start posture.
    pub start: Option<(&'a StartSequences, &'a StartPostures)>,
    /// Cross-family sequences.
    pub cross: Option<&'a CrossFamilySequences>,
    /// Revisit sequences (a second pass from where the first pass's runs end).
    pub revisits: Option<Revisits<'a>>,
}

/// What a second pass of IK ELM training needs ([`IkSequences::revisits`]): the sequences, the
/// start posture of each family's runs, and how those runs go (Table 1's settings in the
/// preset).
#[derive(Clone, Copy, Debug)]
pub struct Revisits<'a> {
    /// The sequences from each run's end to its sample.
    pub sequences: &'a StartSequences,
    /// Where each sample's run starts (its family's).
    pub from: &'a StartPostures,
    /// At most this many steps per run.
    pub max_steps: usize,
    /// A run has converged at a step below this (rad).
    pub tolerance_rad: f64,
}

impl<'a> IkSequences<'a> {
    /// Those of `cfg`, the start sequences running from `start`.
    pub fn of(cfg: &'a crate::config::ExperimentConfig, start: &'a StartPostures) -> Self {
        Self {
            families: &cfg.ik_families,
            start: cfg.ik_start_sequences.as_ref().map(|s| (s, start)),
            cross: cfg.ik_cross_sequences.as_ref(),
            revisits: cfg.ik_revisits.as_ref().map(|sequences| Revisits {
                sequences,
                from: start,
                max_steps: cfg.table1.max_steps,
                tolerance_rad: cfg.table1.tolerance_rad,
            }),
        }
    }
}

/// Sequences from a start posture per sample, perturbed by `N(0, variance I)`, to the sample
/// (`q^(k) = q_n + (1 - k/K)^2 (q_0 - q_n)`): the [`StartSequences`] (from each sample's
/// family's start posture) and the [`CrossFamilySequences`] (from the nearest other-family
/// posture) on one training set.
struct FromPostures<'a> {
    n_sequences: usize,
    n_steps: usize,
    weight: f64,
    variance: f64,
    start_of: Vec<&'a [f64]>,
}

impl<'a> FromPostures<'a> {
    fn starts(s: &StartSequences, postures: &'a StartPostures, data: &[RobotSample]) -> Self {
        Self {
            n_sequences: s.n_sequences,
            n_steps: s.n_steps,
            weight: s.weight,
            variance: s.variance,
            start_of: data.iter().map(|d| postures.of(d.family)).collect(),
        }
    }

    fn cross(c: &CrossFamilySequences, data: &'a [RobotSample]) -> Self {
        Self {
            n_sequences: c.n_sequences,
            n_steps: c.n_steps,
            weight: c.weight,
            variance: c.variance,
            start_of: c.starts(data),
        }
    }
}

impl SequenceFamily for FromPostures<'_> {
    fn n_sequences(&self) -> usize {
        self.n_sequences
    }

    fn n_steps(&self) -> usize {
        self.n_steps
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn validate(&self, _n_params: usize, n_state: usize) -> Result<(), SpError> {
        match self.start_of.iter().find(|s| s.len() != n_state) {
            Some(s) => Err(SpError::DimensionMismatch {
                what: "start posture of the start or cross-family sequences (X)",
                expected: n_state,
                found: s.len(),
            }),
            None => Ok(()),
        }
    }

    /// Draws X normals (the start's perturbation, in joint order), none for a variance of 0.
    fn sequence(
        &self,
        n: usize,
        _s: usize,
        _p: &[f64],
        x: &[f64],
        rng: &mut dyn Rng,
        points: &mut [f64],
    ) {
        let dim = x.len();
        let sigma = self.variance.sqrt();
        // The start's offset from the sample goes into the first point (`decay_onto`).
        for (i, v) in points[..dim].iter_mut().enumerate() {
            let z: f64 = if sigma > 0.0 {
                StandardNormal.sample(rng)
            } else {
                0.0
            };
            *v = self.start_of[n][i] + sigma * z - x[i];
        }
        state_prediction::decay_onto(x, points);
    }
}

/// Trains the IK ELM on D2 with network seed `seed` (standard sequences plus `families`); its
/// state has as many components as the samples have joint angles.
///
/// # Errors
/// As [`train_ik_net_with`].
pub fn train_ik_net(
    cfg: &SpConfig,
    families: &[ExtraFamily],
    data: &[RobotSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    train_ik_net_from_starts(cfg, families, None, data, seed)
}

/// The committee of IK ELMs of network seed `seed` ([`CommitteeConfig::train`]): its members
/// trained as [`train_ik_net_with`].
///
/// # Errors
/// As [`train_ik_net_with`] and [`CommitteeConfig::train`].
pub fn train_ik_committee(
    cfg: &SpConfig,
    sequences: &IkSequences<'_>,
    committee: &CommitteeConfig,
    data: &[RobotSample],
    seed: u64,
) -> Result<Committee, ExperimentError> {
    let Some(r) = sequences.revisits else {
        return committee.train(seed, |s| train_ik_net_with(cfg, sequences, data, s));
    };
    // First pass: the committee of the other sequences, each member's fit kept open.
    let mut fits = committee
        .member_seeds(seed)?
        .into_par_iter()
        .map(|s| {
            let mut rng = rng_for(s, IK_NET_STREAM);
            let fit = open_ik_fit(cfg, sequences, data, &mut rng)?;
            Ok((fit, rng))
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    let first = Committee::new(
        fits.iter()
            .map(|(f, _)| f.net())
            .collect::<Result<Vec<_>, _>>()?,
    )?;
    // Where its runs on the training samples end, as Table 1 runs them.
    let ends: Vec<Vec<f64>> = data
        .par_iter()
        .map(|s| {
            let mut q = r.from.of(s.family).to_vec();
            first
                .trial(&s.e())
                .run(&mut q, r.max_steps, r.tolerance_rad);
            q
        })
        .collect();
    let limit = posture_diameter(data);
    let revisits = FromPostures {
        n_sequences: r.sequences.n_sequences,
        n_steps: r.sequences.n_steps,
        weight: r.sequences.weight,
        variance: r.sequences.variance,
        start_of: ends
            .iter()
            .zip(data)
            .map(|(end, s)| revisit_start(end, &s.q, limit))
            .collect(),
    };
    // Second pass: each member's fit gains the revisit rows, drawn from its own generator.
    let (e, q) = ik_matrices(data)?;
    fits.par_iter_mut()
        .try_for_each(|(fit, rng)| fit.add(e.as_ref(), q.as_ref(), &[&revisits], rng))?;
    Ok(Committee::new(
        fits.iter()
            .map(|(f, _)| f.net())
            .collect::<Result<Vec<_>, _>>()?,
    )?)
}

/// Where the revisit of a sample of posture `sample` starts when the first pass's run on it
/// ended at `end` ([`train_ik_committee`]): the end if it lies within `limit` of the sample (the
/// Euclidean norm over the joints), else the sample itself: its sequences then start there
/// (perturbed by the revisits' variance; with the preset's 0 they are zero increments that
/// weight the sample's own fixpoint). A run that ends farther from its sample than any two
/// training postures lie apart ([`posture_diameter`]) has left the data, as a diverged run does
/// (one ended 18,000 rad away on network seed 6), and sequences from there would put rows far
/// outside it. A non-finite end, or one with another number of joints, is no start either.
pub fn revisit_start<'a>(end: &'a [f64], sample: &'a [f64], limit: f64) -> &'a [f64] {
    let distance = end
        .iter()
        .zip(sample)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    // NaN compares false.
    if end.len() == sample.len() && distance <= limit {
        end
    } else {
        sample
    }
}

/// The largest distance between two postures of `data` (rad, the Euclidean norm over the
/// joints; 0 for fewer than two samples): the revisits' limit ([`revisit_start`]; 3.88 rad on
/// the committed D2, whose converged runs end at most 3.4 rad from their samples).
pub fn posture_diameter(data: &[RobotSample]) -> f64 {
    let mut largest = 0.0f64;
    for (i, a) in data.iter().enumerate() {
        for b in &data[i + 1..] {
            let d2: f64 = a.q.iter().zip(&b.q).map(|(x, y)| (x - y) * (x - y)).sum();
            largest = largest.max(d2);
        }
    }
    largest.sqrt()
}

/// [`train_ik_net`] with, where given, the [`StartSequences`] from each sample's family's start
/// posture in `start` (after the other families).
///
/// # Errors
/// As [`train_ik_net_with`].
pub fn train_ik_net_from_starts(
    cfg: &SpConfig,
    families: &[ExtraFamily],
    start: Option<(&StartSequences, &StartPostures)>,
    data: &[RobotSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    let sequences = IkSequences {
        families,
        start,
        cross: None,
        revisits: None,
    };
    train_ik_net_with(cfg, &sequences, data, seed)
}

/// The IK ELM on D2 with all of `sequences` (after the paper's: the extra families, then the
/// start sequences, then the cross-family sequences).
///
/// # Errors
/// [`ExperimentError::Config`] for a family that needs a tool or for revisits (they need a
/// committee's runs: [`train_ik_committee`]), [`ExperimentError::Generation`] if the samples'
/// joint vectors differ in length; the state-prediction errors (config, non-finite data, a
/// start posture of the wrong length, a singular system).
pub fn train_ik_net_with(
    cfg: &SpConfig,
    sequences: &IkSequences<'_>,
    data: &[RobotSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    if sequences.revisits.is_some() {
        return Err(ExperimentError::config(
            "ik_revisits",
            "revisit sequences start where a committee's runs end: train with train_ik_committee",
        ));
    }
    train_ik_net_on(cfg, sequences, data, seed, IK_NET_STREAM)
}

/// [`train_ik_net_with`] drawing from ChaCha8 stream `stream` of `seed`.
fn train_ik_net_on(
    cfg: &SpConfig,
    sequences: &IkSequences<'_>,
    data: &[RobotSample],
    seed: u64,
    stream: u64,
) -> Result<DynamicElm, ExperimentError> {
    Ok(open_ik_fit(cfg, sequences, data, &mut rng_for(seed, stream))?.net()?)
}

/// The IK ELM's fit on D2 with the sequences of `sequences` but its revisits (the standard
/// ones, then the extra families, the start and the cross-family sequences), kept open.
fn open_ik_fit(
    cfg: &SpConfig,
    sequences: &IkSequences<'_>,
    data: &[RobotSample],
    rng: &mut impl Rng,
) -> Result<OpenFit, ExperimentError> {
    let IkSequences {
        families,
        start,
        cross,
        revisits: _,
    } = *sequences;
    let families = families
        .iter()
        .enumerate()
        .map(|(i, f)| {
            f.without_tool().ok_or_else(|| {
                ExperimentError::config(
                    format!("ik_families[{i}]"),
                    format!(
                        "the {} family needs a tool ELM (the IK ELM's state is q)",
                        f.name()
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let from_starts =
        start.map(|(sequences, postures)| FromPostures::starts(sequences, postures, data));
    let cross = cross.map(|c| FromPostures::cross(c, data));
    let mut families = families;
    if let Some(f) = &from_starts {
        families.push(f);
    }
    if let Some(f) = &cross {
        families.push(f);
    }
    let (e, q) = ik_matrices(data)?;
    Ok(OpenFit::new(cfg, e.as_ref(), q.as_ref(), &families, rng)?)
}

/// D2 as the IK ELM's matrices: e (N x 6) and q (N x DOF).
///
/// # Errors
/// [`ExperimentError::Generation`] if the samples' joint vectors differ in length.
fn ik_matrices(data: &[RobotSample]) -> Result<(Mat<f64>, Mat<f64>), ExperimentError> {
    let e = matrix(data.iter().map(RobotSample::e));
    let dof = data.first().map_or(0, |s| s.q.len());
    if let Some((i, s)) = data.iter().enumerate().find(|(_, s)| s.q.len() != dof) {
        return Err(ExperimentError::Generation {
            what: "the IK ELM's training matrix".into(),
            reason: format!(
                "sample {i} has {} joint angles, sample 0 has {dof}",
                s.q.len()
            ),
        });
    }
    Ok((e, Mat::from_fn(data.len(), dof, |i, j| data[i].q[j])))
}
