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
}

impl ExtraFamily {
    /// Its row weight.
    pub fn weight(&self) -> f64 {
        match self {
            Self::Gaussian(f) => f.weight,
            Self::GraspAxis(f) => f.weight,
        }
    }

    /// The same family with another row weight.
    #[must_use]
    pub fn with_weight(&self, weight: f64) -> Self {
        let mut f = self.clone();
        match &mut f {
            Self::Gaussian(g) => g.weight = weight,
            Self::GraspAxis(g) => g.weight = weight,
        }
        f
    }

    /// Whether the family only makes sense on a tool ELM of a tool ([`ExtraFamily::on`]).
    pub fn needs_tool(&self) -> bool {
        matches!(self, Self::GraspAxis(_))
    }

    /// The family for a tool ELM of `tool`, as the trait object the trainer takes.
    pub fn on<'a, T: Tool>(&'a self, tool: &'a T) -> Box<dyn SequenceFamily + 'a> {
        match self {
            Self::Gaussian(f) => Box::new(f.clone()),
            Self::GraspAxis(f) => Box::new(f.on(tool)),
        }
    }

    /// The family for a net whose state is no grasp (an IK ELM): `None` for a family that
    /// [needs a tool](ExtraFamily::needs_tool).
    pub fn without_tool(&self) -> Option<&dyn SequenceFamily> {
        match self {
            Self::Gaussian(f) => Some(f),
            Self::GraspAxis(_) => None,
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
            Self::GraspAxis(_) if !tool => Err(SpError::InvalidConfig {
                field: "grasp_axis",
                reason: "the grasp-axis family needs a tool ELM (its state is a grasp on the tool)"
                    .into(),
            }),
            // The grasp-axis checks (dimensions, variance) do not depend on the tool: any tool
            // stands in for the one the family will run on.
            Self::GraspAxis(f) => f
                .on(&stick_tool::Stick::paper())
                .validate(n_params, n_state),
        }
    }
}
