//! The crate's one error type.

use std::path::PathBuf;

use elm_core::ElmError;

/// Everything that can go wrong in `state-prediction`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpError {
    /// An error of the underlying ELM (data, solve, model file).
    #[error(transparent)]
    Elm(#[from] ElmError),
    /// A configuration value is out of range.
    #[error("invalid configuration: {field}: {reason}")]
    InvalidConfig {
        /// The field, e.g. "n_steps".
        field: &'static str,
        /// Why the value was rejected.
        reason: String,
    },
    /// A matrix or vector has the wrong size.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which quantity was checked.
        what: &'static str,
        /// The size that was required.
        expected: usize,
        /// The size that was given.
        found: usize,
    },
    /// A dynamic-model file is not valid JSON or not a model of this crate.
    #[error("malformed dynamic model file: {reason}")]
    ModelFormat {
        /// What the parser reported.
        reason: String,
    },
    /// A dynamic-model file has a format version this build does not read.
    #[error("unsupported dynamic model format version {found} (this build reads {supported})")]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build writes and reads.
        supported: u32,
    },
    /// Reading a model file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}
