//! Extra state-prediction sequence families as a config names them: beside a net's standard
//! sequences (S per sample, Eq. 4), each family adds its own sequences with its own K and row
//! weight. One type for every net and every config: the paper's nets, the Fig. 9 left variants,
//! the sweep.
//!
//! ```
//! use tool_use::families::ExtraFamily;
//! use tool_use::stick_tool::Stick;
//! let f: ExtraFamily = serde_json::from_str(
//!     r#"{"grasp_axis": {"n_sequences": 3, "n_steps": 10, "weight": 0.05, "position_variance": 0.001}}"#,
//! )?;
//! assert!(f.needs_tool());
//! assert_eq!(f.with_weight(0.1).weight(), 0.1);
//! let stick = Stick::paper();
//! assert_eq!(f.on(&stick).n_steps(), 10);
//! # Ok::<(), serde_json::Error>(())
//! ```

use serde::{Deserialize, Serialize};
use state_prediction::{GaussianFamily, SequenceFamily, SpError};
use stick_tool::Tool;

use crate::AlongAxisSequences;

use crate::GraspAxisSequences;

/// One extra sequence family (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtraFamily {
    /// Gaussian sequences with their own S, K, Sigma and row weight (any net).
    Gaussian(GaussianFamily),
    /// The great-circle grasp-axis sequences of [`GraspAxisSequences`] (a tool ELM: its state
    /// is a grasp on the tool).
    GraspAxis(GraspAxisSequences),
    /// The sequences of [`AlongAxisSequences`] that start along the sample's grasp axis (a tool
    /// ELM: its state is a grasp).
    AlongAxis(AlongAxisSequences),
}

impl ExtraFamily {
    /// Its row weight.
    pub fn weight(&self) -> f64 {
        match self {
            Self::Gaussian(f) => f.weight,
            Self::GraspAxis(f) => f.weight,
            Self::AlongAxis(f) => f.weight,
        }
    }

    /// One line for a report: what the family adds, with its numbers.
    pub fn describe(&self) -> String {
        match self {
            Self::Gaussian(f) => format!(
                "{} Gaussian sequences per sample (K = {}, row weight {})",
                f.n_sequences, f.n_steps, f.weight
            ),
            Self::GraspAxis(f) => format!(
                "{} grasp-axis sequences per sample (great circles from a random direction, \
                 K = {}, row weight {})",
                f.n_sequences, f.n_steps, f.weight
            ),
            Self::AlongAxis(f) => format!(
                "{} along-axis sequences per sample (variance {} m^2 along the grasp axis, K = \
                 {}, row weight {})",
                f.n_sequences, f.along_variance, f.n_steps, f.weight
            ),
        }
    }

    /// Its name in a config (the serde tag).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Gaussian(_) => "gaussian",
            Self::GraspAxis(_) => "grasp_axis",
            Self::AlongAxis(_) => "along_axis",
        }
    }

    /// The same family with another row weight.
    #[must_use]
    pub fn with_weight(&self, weight: f64) -> Self {
        let mut f = self.clone();
        match &mut f {
            Self::Gaussian(g) => g.weight = weight,
            Self::GraspAxis(g) => g.weight = weight,
            Self::AlongAxis(g) => g.weight = weight,
        }
        f
    }

    /// Whether the family only makes sense on a tool ELM, whose state is a grasp
    /// ([`ExtraFamily::on`]).
    pub fn needs_tool(&self) -> bool {
        matches!(self, Self::GraspAxis(_) | Self::AlongAxis(_))
    }

    /// The family for a tool ELM of `tool`, as the trait object the trainer takes.
    pub fn on<'a, T: Tool>(&'a self, tool: &'a T) -> Box<dyn SequenceFamily + 'a> {
        match self {
            Self::Gaussian(f) => Box::new(f.clone()),
            Self::GraspAxis(f) => Box::new(f.on(tool)),
            Self::AlongAxis(f) => Box::new(*f),
        }
    }

    /// The family for a net whose state is no grasp (an IK ELM): `None` for a family that
    /// [needs a tool](ExtraFamily::needs_tool).
    pub fn without_tool(&self) -> Option<&dyn SequenceFamily> {
        match self {
            Self::Gaussian(f) => Some(f),
            Self::GraspAxis(_) | Self::AlongAxis(_) => None,
        }
    }

    /// Checks the family for a net with `n_params` parameters and `n_state` states; `tool` is
    /// whether the net is a tool ELM (a family that needs a tool is refused otherwise).
    ///
    /// # Errors
    /// [`SpError::InvalidConfig`] naming what is wrong.
    pub fn validate(&self, n_params: usize, n_state: usize, tool: bool) -> Result<(), SpError> {
        match self {
            Self::Gaussian(f) => f.validate(n_params, n_state),
            _ if !tool && self.needs_tool() => Err(SpError::InvalidConfig {
                field: self.name(),
                reason: format!(
                    "the {} family needs a tool ELM (its state is a grasp on the tool)",
                    self.name()
                ),
            }),
            // The grasp-axis checks (dimensions, variance) do not depend on the tool: any tool
            // stands in for the one the family will run on.
            Self::GraspAxis(f) => f
                .on(&stick_tool::Stick::paper())
                .validate(n_params, n_state),
            Self::AlongAxis(f) => f.validate(n_params, n_state),
        }
    }
}
