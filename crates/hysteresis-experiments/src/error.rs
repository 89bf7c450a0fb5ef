//! The error type of the experiments.

use std::path::PathBuf;

/// Everything that can go wrong in an experiment: bad files, bad configs, and the errors of the
/// crates it composes.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A dataset file is malformed.
    #[error("{}:{line}: {reason}", path.display())]
    Dataset {
        /// The file.
        path: PathBuf,
        /// The 1-based line (1 is the header).
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A JSON file (config, sidecar, model) is malformed.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A config field has an invalid value.
    #[error("config field `{field}`: {reason}")]
    Config {
        /// The dotted path of the field, e.g. `robot_data.n_train`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
    /// A joint vector (a start posture, a sample's angles) does not have the arm's joint count.
    #[error("{what}: {found} joint angles, but arm `{arm}` has {expected} joints")]
    Posture {
        /// Which joint vector, e.g. `table1.start`.
        what: String,
        /// The arm's name.
        arm: String,
        /// The arm's joint count.
        expected: usize,
        /// The vector's length.
        found: usize,
    },
    /// Data generation failed.
    #[error("generating {what}: {reason}")]
    Generation {
        /// What was being generated.
        what: String,
        /// Why it failed.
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
    /// Coupling the tool and an arm (arm description, placement, graspability scan) failed.
    #[error(transparent)]
    ToolUse(#[from] tool_use::ToolUseError),
}

impl ExperimentError {
    /// A config error for `field`.
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Checks that the joint vector `q` (named `what`) has one entry per joint of `arm`.
    ///
    /// # Errors
    /// [`ExperimentError::Posture`] otherwise.
    pub fn check_dof(
        arm: &tool_use::ArmDescription,
        what: impl Into<String>,
        q: &[f64],
    ) -> Result<(), Self> {
        if q.len() == arm.dof() {
            Ok(())
        } else {
            Err(Self::Posture {
                what: what.into(),
                arm: arm.name().to_owned(),
                expected: arm.dof(),
                found: q.len(),
            })
        }
    }
}
