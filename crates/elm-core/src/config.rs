//! Hyper-parameters of the random hidden layer and the ridge readout.

use serde::{Deserialize, Serialize};

use crate::ElmError;

/// Hyper-parameters of an ELM (Eq. 1 and Eq. 3).
///
/// The random parts are drawn once, in this order, from the generator passed to
/// [`crate::HiddenLayer::random`]: `W_in` column by column (input `i` to all neurons, drawn
/// from `U(-s_i, s_i)` with `s_i` from [`ElmConfig::input_weight_scales`] if set, else
/// `s_i = s` of [`ElmConfig::input_weight_scale`]), then `b`. A per-input list with all
/// entries equal to `s` gives the same bits as the scalar `s`.
/// All neurons start with the same slope `a`; with [`ElmConfig::bip`] set, `a` and `b` are then
/// refitted by batch intrinsic plasticity.
///
/// ```
/// let cfg = elm_core::ElmConfig::paper();
/// assert_eq!(cfg.n_hidden, 1000);
/// assert_eq!(cfg.ridge_alpha, 1e-6);
/// assert_eq!(cfg.input_weight_scale, 0.2);
/// assert_eq!(cfg.bias_range, [-1.0, 1.0]);
/// assert_eq!(cfg.slope, 1.0);
/// assert!(cfg.bip.is_none());
/// assert!(cfg.input_weight_scales.is_none());
/// assert!(cfg.validate().is_ok());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "ElmConfig::paper", deny_unknown_fields)]
pub struct ElmConfig {
    /// R, the number of hidden neurons (Eq. 1). The paper does not state it; `paper()` uses
    /// 1000, with which the tool ELM reaches the paper's Fig. 7 accuracy
    /// (`docs/REPRODUCTION.md`).
    pub n_hidden: usize,
    /// α, the ridge parameter of Eq. 3 (dimensionless; it is added to the diagonal of `H^T H`).
    /// The paper does not state it; 1e-6 is the CoR-Lab default.
    pub ridge_alpha: f64,
    /// s, the input weights are drawn as `W_in ~ U(-s, s)` and act on inputs already scaled
    /// to [-1, 1]. CoR-Lab's default is 1.0; `paper()` uses 0.2, where the tool ELM
    /// generalises best over tool configurations (`docs/sweep.md`, 2 seeds: Fig. 7's share
    /// within 1 cm and 1 deg is 96.5% at 0.2, 90.5% at 0.1, 69% at 0.5, 49.5% at 1).
    pub input_weight_scale: f64,
    /// Optional per-input scales `s_i` (length I, each finite and > 0): input i's weights are
    /// drawn as `U(-s_i, s_i)`, and [`ElmConfig::input_weight_scale`] is then not used for
    /// the draw. `None` (the default, also when the field is missing from a JSON file) uses
    /// the scalar scale for every input. Not in the paper: the Fig. 9 left variants use 0.15
    /// on the parameter inputs and 0.2 on the state inputs of the tool ELM. The length is
    /// checked against I when the layer is drawn ([`crate::HiddenLayer::random`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_weight_scales: Option<Vec<f64>>,
    /// `[lo, hi]`: the biases are drawn as `b ~ U(lo, hi)` (Eq. 1). CoR-Lab default [-1, 1].
    pub bias_range: [f64; 2],
    /// a, the slope of every Fermi neuron before any plasticity (Eq. 1). CoR-Lab default 1.
    pub slope: f64,
    /// Batch intrinsic plasticity for `a` and `b`; `None` keeps the random initialisation.
    pub bip: Option<BipConfig>,
}

/// Batch intrinsic plasticity (Neumann & Steil 2011).
///
/// For each neuron j, the synaptic sums `s = (W_in u)_j` over (a subsample of) the training
/// inputs and as many targets drawn from an exponential distribution of mean `mu` truncated
/// to (0, 1) are both sorted; `a_j`, `b_j` are the least-squares fit of `a_j s + b_j` to
/// `logit(target)` in rank order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "BipConfig::neumann_steil", deny_unknown_fields)]
pub struct BipConfig {
    /// μ, the desired mean activation of each neuron (CoR-Lab default 0.2).
    pub mu: f64,
    /// At most this many training rows enter the fit, taken with a fixed stride.
    pub max_samples: usize,
}

impl BipConfig {
    /// The defaults of CoR-Lab's implementation: μ = 0.2, at most 10,000 samples.
    pub fn neumann_steil() -> Self {
        Self {
            mu: 0.2,
            max_samples: 10_000,
        }
    }

    fn validate(&self) -> Result<(), ElmError> {
        if !(self.mu > 0.0 && self.mu < 1.0) {
            return Err(invalid(
                "bip.mu",
                format!("must lie in (0, 1), got {}", self.mu),
            ));
        }
        if self.max_samples < 2 {
            return Err(invalid(
                "bip.max_samples",
                format!("must be at least 2, got {}", self.max_samples),
            ));
        }
        Ok(())
    }
}

impl ElmConfig {
    /// The project's reading of the paper (Sect. 2 leaves R, α and the initialisation open;
    /// see each field for the source of its value).
    pub fn paper() -> Self {
        Self {
            n_hidden: 1000,
            ridge_alpha: 1e-6,
            input_weight_scale: 0.2,
            input_weight_scales: None,
            bias_range: [-1.0, 1.0],
            slope: 1.0,
            bip: None,
        }
    }

    /// CoR-Lab's conventions (R. F. Reinhart's code): `W_in, b ~ U(-1, 1)`, a = 1, α = 1e-6,
    /// with `n_hidden` neurons.
    pub fn cor_lab(n_hidden: usize) -> Self {
        Self {
            n_hidden,
            input_weight_scale: 1.0,
            ..Self::paper()
        }
    }

    /// Builder-lite: set R.
    #[must_use]
    pub fn with_n_hidden(mut self, n_hidden: usize) -> Self {
        self.n_hidden = n_hidden;
        self
    }

    /// Builder-lite: set α (Eq. 3).
    #[must_use]
    pub fn with_ridge_alpha(mut self, ridge_alpha: f64) -> Self {
        self.ridge_alpha = ridge_alpha;
        self
    }

    /// Builder-lite: set the input weight scale.
    #[must_use]
    pub fn with_input_weight_scale(mut self, scale: f64) -> Self {
        self.input_weight_scale = scale;
        self
    }

    /// Builder-lite: per-input weight scales `s_i` (length I), overriding the scalar scale;
    /// see [`ElmConfig::input_weight_scales`].
    #[must_use]
    pub fn with_input_weight_scales(mut self, scales: Vec<f64>) -> Self {
        self.input_weight_scales = Some(scales);
        self
    }

    /// The weight scale of each of `n_inputs` inputs: the per-input list if set, else the
    /// scalar scale repeated.
    ///
    /// # Errors
    /// [`ElmError::DimensionMismatch`] if the per-input list does not have `n_inputs` entries.
    pub fn input_scales_for(&self, n_inputs: usize) -> Result<Vec<f64>, ElmError> {
        match &self.input_weight_scales {
            None => Ok(vec![self.input_weight_scale; n_inputs]),
            Some(v) if v.len() == n_inputs => Ok(v.clone()),
            Some(v) => Err(ElmError::DimensionMismatch {
                what: "input_weight_scales (one per input, I)",
                expected: n_inputs,
                found: v.len(),
            }),
        }
    }

    /// Builder-lite: enable or disable batch intrinsic plasticity.
    #[must_use]
    pub fn with_bip(mut self, bip: Option<BipConfig>) -> Self {
        self.bip = bip;
        self
    }

    /// Checks every field; the first offending one is reported.
    pub fn validate(&self) -> Result<(), ElmError> {
        if self.n_hidden == 0 {
            return Err(invalid("n_hidden", "must be at least 1".to_owned()));
        }
        if !(self.ridge_alpha.is_finite() && self.ridge_alpha >= 0.0) {
            return Err(invalid(
                "ridge_alpha",
                format!("must be finite and >= 0, got {}", self.ridge_alpha),
            ));
        }
        if !(self.input_weight_scale.is_finite() && self.input_weight_scale > 0.0) {
            return Err(invalid(
                "input_weight_scale",
                format!("must be finite and > 0, got {}", self.input_weight_scale),
            ));
        }
        let scales = self.input_weight_scales.iter().flatten();
        if let Some(s) = scales.into_iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            return Err(invalid(
                "input_weight_scales",
                format!("every scale must be finite and > 0, got {s}"),
            ));
        }
        let [lo, hi] = self.bias_range;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(invalid(
                "bias_range",
                format!("must be finite with lo <= hi, got [{lo}, {hi}]"),
            ));
        }
        if !(self.slope.is_finite() && self.slope != 0.0) {
            return Err(invalid(
                "slope",
                format!("must be finite and non-zero, got {}", self.slope),
            ));
        }
        if let Some(bip) = &self.bip {
            bip.validate()?;
        }
        Ok(())
    }
}

fn invalid(field: &'static str, reason: String) -> ElmError {
    ElmError::InvalidConfig { field, reason }
}
