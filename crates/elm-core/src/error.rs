//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in `elm-core`.
///
/// Wrong slice lengths on the hot paths (`predict_into`) are bugs and panic instead; data that
/// enters through [`crate::Elm::fit`], the accumulator or a model file is checked and lands here.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ElmError {
    /// A matrix or vector has the wrong size.
    #[error("dimension mismatch in {what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// Which quantity was checked, e.g. "targets rows".
        what: &'static str,
        /// The size that was required.
        expected: usize,
        /// The size that was given.
        found: usize,
    },
    /// A NaN or infinite value in the data.
    #[error("non-finite value in {what} at row {row}, column {col}")]
    NonFinite {
        /// Which matrix, e.g. "inputs".
        what: &'static str,
        /// Row of the offending entry (global row index for streamed data).
        row: usize,
        /// Column of the offending entry.
        col: usize,
    },
    /// A row weight of the weighted ridge sums is negative.
    #[error("negative row weight {weight} at row {row} (weights must be >= 0)")]
    NegativeWeight {
        /// Global row index of the offending weight.
        row: usize,
        /// The weight that was given.
        weight: f64,
    },
    /// No training rows were given.
    #[error("the training set is empty")]
    EmptyTrainingSet,
    /// `H^T H + alpha I` is not (numerically) positive definite.
    #[error(
        "H^T H + alpha I is not positive definite (alpha = {alpha:e}, failed at pivot {pivot}, \
         pivot/largest diagonal = {ratio:e}): increase alpha (the ridge parameter of Eq. 3)"
    )]
    NotPositiveDefinite {
        /// The ridge parameter that was used.
        alpha: f64,
        /// Index of the first pivot that was not positive enough.
        pivot: usize,
        /// That pivot divided by the largest diagonal entry (0 if it was not positive at all).
        ratio: f64,
    },
    /// A configuration value is out of range.
    #[error("invalid configuration: {field}: {reason}")]
    InvalidConfig {
        /// The field, e.g. "n_hidden".
        field: &'static str,
        /// Why the value was rejected.
        reason: String,
    },
    /// A model file is not valid JSON or not a model of this crate.
    #[error("malformed model file: {reason}")]
    ModelFormat {
        /// What the parser or the shape check reported.
        reason: String,
    },
    /// A model file has a format version this build does not read.
    #[error("unsupported model format version {found} (this build reads version {supported})")]
    UnsupportedVersion {
        /// The version in the file.
        found: u32,
        /// The version this build writes and reads.
        supported: u32,
    },
    /// Reading or writing a model file failed.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}
