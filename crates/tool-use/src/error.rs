//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong when coupling a tool and an arm.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ToolUseError {
    /// An arm description does not match its chain (axes, constraints, postures, families).
    #[error("arm description `{field}`: {reason}")]
    Arm {
        /// The offending field, e.g. `grasp_axis` or `constraints`.
        field: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A config or placement field has an invalid value.
    #[error("config field `{field}`: {reason}")]
    Config {
        /// The dotted path of the field, e.g. `placement.tool_x_in_root`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// An input (tool pose, posture) has the wrong length or a non-finite entry.
    #[error("{what}: {reason}")]
    Input {
        /// What was being read, e.g. `tool pose`.
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// Data generation found too few acceptable draws.
    #[error("generating {what}: {reason}")]
    Generation {
        /// What was being generated.
        what: String,
        /// Why it failed.
        reason: String,
    },
    /// An arm file could not be read or understood (`docs/arms.md`).
    #[error("{}: `{field}`: {reason}", path.display())]
    ArmFile {
        /// The file.
        path: PathBuf,
        /// The dotted path of the offending key (empty for the whole file).
        field: String,
        /// What went wrong.
        reason: String,
    },
    /// A model file could not be read, written or understood.
    #[error("{}: {reason}", path.display())]
    ModelFile {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A tool file could not be read, or a field of it is refused.
    #[error("{}: field `{field}`: {reason}", path.display())]
    ToolFile {
        /// The file.
        path: PathBuf,
        /// The path of the refused field inside it, e.g. `segments[1].thumb` (`.` for the
        /// whole file).
        field: String,
        /// Why it was refused.
        reason: String,
    },
    /// The kinematics (loader, FK or solver) rejected its input.
    #[error(transparent)]
    Kinematics(#[from] icub_kinematics::KinematicsError),
    /// Training or running a state-prediction network failed.
    #[error(transparent)]
    StatePrediction(#[from] state_prediction::SpError),
    /// The tool geometry rejected its input.
    #[error(transparent)]
    Tool(#[from] stick_tool::ToolError),
}

impl ToolUseError {
    /// A config error for `field`.
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// An arm-description error for `field`.
    pub fn arm(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Arm {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// An input error.
    pub fn input(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Input {
            what: what.into(),
            reason: reason.into(),
        }
    }
}

/// Checks that `v` has `n` finite entries.
pub(crate) fn finite_vec(what: &str, v: &[f64], n: usize) -> Result<(), ToolUseError> {
    if v.len() != n {
        return Err(ToolUseError::input(
            what,
            format!("expected {n} numbers, found {}", v.len()),
        ));
    }
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(ToolUseError::input(
            what,
            format!("entry {i} is not finite ({x})"),
        ));
    }
    Ok(())
}
