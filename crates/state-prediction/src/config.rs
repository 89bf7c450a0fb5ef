//! Configuration of the state-prediction synthesis (Sect. 2.2).

use std::ops::Range;

use elm_core::ElmConfig;
use serde::{Deserialize, Serialize};

use crate::SpError;

/// Diagonal covariance of a Gaussian perturbation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variance {
    /// The same variance for every state component (`Sigma = v I`).
    Isotropic(f64),
    /// One variance per state component (length X).
    PerComponent(Vec<f64>),
}

impl Variance {
    /// The standard deviations for `n_state` components.
    pub fn std_devs(&self, n_state: usize) -> Result<Vec<f64>, SpError> {
        let v = match self {
            Variance::Isotropic(v) => vec![*v; n_state],
            Variance::PerComponent(v) => {
                if v.len() != n_state {
                    return Err(SpError::DimensionMismatch {
                        what: "per-component perturbation variances (X)",
                        expected: n_state,
                        found: v.len(),
                    });
                }
                v.clone()
            }
        };
        Ok(v.into_iter().map(f64::sqrt).collect())
    }

    pub(crate) fn validate(&self, field: &'static str) -> Result<(), SpError> {
        let values: &[f64] = match self {
            Variance::Isotropic(v) => std::slice::from_ref(v),
            Variance::PerComponent(v) => v,
        };
        if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(SpError::InvalidConfig {
                field,
                reason: format!("variances must be finite and >= 0, got {v}"),
            });
        }
        Ok(())
    }
}

/// Units in which the perturbation `nu` is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerturbationSpace {
    /// Raw state units (`nu ~ N(0, Sigma)` is added to `x_n` directly).
    Raw,
    /// Units of the ELM's scaled inputs in [-1, 1]: `nu_i` is divided by the input scaling
    /// factor of state component i before it is added.
    Normalised,
}

/// A second, wide perturbation distribution used by some of the S sequences.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WideMixture {
    /// How many of the S sequences of each sample (the last ones) use the wide distribution.
    pub n_sequences: usize,
    /// Their diagonal covariance.
    pub variance: Variance,
}

/// How the perturbations `nu^s` of the sequences are drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "PerturbationConfig::paper", deny_unknown_fields)]
pub struct PerturbationConfig {
    /// Sigma, the diagonal covariance of `nu^s ~ N(0, Sigma)` (Sect. 2.2: `0.001 I`, a
    /// variance, so the standard deviation is about 0.0316).
    pub variance: Variance,
    /// Units of `nu` (the paper does not say; `Raw`: the state's own units).
    pub space: PerturbationSpace,
    /// Optional wide component of a mixture (not in the paper; the IK ELM's wide sequences,
    /// `docs/REPRODUCTION.md`).
    pub wide: Option<WideMixture>,
}

impl PerturbationConfig {
    /// Sect. 2.2: `Sigma = 0.001 I` in raw units, no wide component.
    pub fn paper() -> Self {
        Self {
            variance: Variance::Isotropic(0.001),
            space: PerturbationSpace::Raw,
            wide: None,
        }
    }
}

/// Configuration of state-prediction training (Sect. 2.2, Eq. 2-4).
///
/// For each sample `(p_n, x_n)` and each of S perturbations `nu^s`, the sequence
/// `x^(k) = x_n + (1 - k/K)^2 nu^s`, k = 1..K, gives K - 1 training rows: input
/// `(p_n, x^(k))`, target `x^(k+1) - x^(k)`, k = 1..K-1 (Eq. 4). Targets are these
/// *increments*, not divided by `dt`: the network then runs as `x <- x + dt y` (Eq. 2), so
/// `dt = 1` replays the training increments and `dt < 1` takes that fraction of each.
///
/// With [`SpConfig::unit_blocks`] set, every point `x^(k)` of these sequences is renormalised
/// block-wise before the rows are formed (the targets are differences of projected points),
/// and the trained net applies the same projection after every step.
///
/// Further sequence families (own K, own row weight, own points) are passed to
/// [`crate::train_families`]; they are not part of this configuration.
///
/// ```
/// let cfg = state_prediction::SpConfig::paper();
/// assert_eq!((cfg.n_sequences, cfg.n_steps), (7, 5));
/// assert_eq!(cfg.perturbation.variance, state_prediction::Variance::Isotropic(0.001));
/// assert_eq!(cfg.dt, 0.1);
/// assert_eq!(cfg.elm, elm_core::ElmConfig::paper());
/// assert_eq!(cfg.rows_per_sample(), 28);
/// assert!(cfg.unit_blocks.is_empty());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "SpConfig::paper", deny_unknown_fields)]
pub struct SpConfig {
    /// S, sequences per training sample (Sect. 2.2: 7).
    pub n_sequences: usize,
    /// K, time steps per sequence (Sect. 2.2: 5); at least 2.
    pub n_steps: usize,
    /// The perturbations `nu^s`.
    pub perturbation: PerturbationConfig,
    /// Δt of Eq. 2, dimensionless (the paper is silent; [`SpConfig::paper`] uses 0.1).
    pub dt: f64,
    /// The ELM (R, α, initialisation).
    pub elm: ElmConfig,
    /// State blocks that are unit vectors (ranges of state indices, `0..X`). Not in the
    /// paper; default empty (also when the field is missing from a JSON file), which keeps
    /// the paper's sequences. Each block of every synthesised point of the S standard
    /// sequences is renormalised to unit Euclidean norm ([`crate::project_unit_blocks`]),
    /// and [`crate::train`] adds the blocks to the returned net
    /// ([`crate::DynamicElm::with_unit_block`]). Blocks are checked against X in training.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unit_blocks: Vec<Range<usize>>,
}

impl SpConfig {
    /// The project's reading of Sect. 2.2: S = 7, K = 5, Sigma = 0.001 I (raw units),
    /// dt = 0.1, [`ElmConfig::paper`].
    pub fn paper() -> Self {
        Self {
            n_sequences: 7,
            n_steps: 5,
            perturbation: PerturbationConfig::paper(),
            dt: 0.1,
            elm: ElmConfig::paper(),
            unit_blocks: Vec::new(),
        }
    }

    /// Builder-lite: replace the ELM configuration.
    #[must_use]
    pub fn with_elm(mut self, elm: ElmConfig) -> Self {
        self.elm = elm;
        self
    }

    /// Builder-lite: replace the perturbation configuration.
    #[must_use]
    pub fn with_perturbation(mut self, perturbation: PerturbationConfig) -> Self {
        self.perturbation = perturbation;
        self
    }

    /// Builder-lite: add a unit block of the state (see [`SpConfig::unit_blocks`]).
    #[must_use]
    pub fn with_unit_block(mut self, block: Range<usize>) -> Self {
        self.unit_blocks.push(block);
        self
    }

    /// Builder-lite: set Δt.
    #[must_use]
    pub fn with_dt(mut self, dt: f64) -> Self {
        self.dt = dt;
        self
    }

    /// Training rows per sample, S (K - 1).
    pub fn rows_per_sample(&self) -> usize {
        self.n_sequences * self.n_steps.saturating_sub(1)
    }

    /// Checks every field; the first offending one is reported.
    pub fn validate(&self) -> Result<(), SpError> {
        if self.n_sequences == 0 {
            return Err(SpError::InvalidConfig {
                field: "n_sequences",
                reason: "must be at least 1".to_owned(),
            });
        }
        if self.n_steps < 2 {
            return Err(SpError::InvalidConfig {
                field: "n_steps",
                reason: format!("must be at least 2, got {}", self.n_steps),
            });
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SpError::InvalidConfig {
                field: "dt",
                reason: format!("must be finite and > 0, got {}", self.dt),
            });
        }
        self.perturbation
            .variance
            .validate("perturbation.variance")?;
        if let Some(w) = &self.perturbation.wide {
            w.variance.validate("perturbation.wide.variance")?;
            if w.n_sequences > self.n_sequences {
                return Err(SpError::InvalidConfig {
                    field: "perturbation.wide.n_sequences",
                    reason: format!(
                        "{} wide sequences but only {} sequences",
                        w.n_sequences, self.n_sequences
                    ),
                });
            }
        }
        if let Some(b) = self.unit_blocks.iter().find(|b| b.start >= b.end) {
            return Err(SpError::InvalidConfig {
                field: "unit_blocks",
                reason: format!("block {b:?} is empty"),
            });
        }
        self.elm.validate()?;
        Ok(())
    }
}
