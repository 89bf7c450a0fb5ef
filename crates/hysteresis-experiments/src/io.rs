//! Files: atomic writes and the numeric CSV tables of the datasets.
//!
//! Every file is written to a temporary sibling first and then renamed over the target, so an
//! interrupted run never leaves a half-written file behind. The CSV dialect is the simplest one
//! the datasets need: a header line, comma-separated fields, no quoting; numbers are written
//! with Rust's shortest round-trip formatting, so a regenerated file is byte-identical when its
//! numbers are bit-identical.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use crate::ExperimentError;

/// Writes `bytes` to `path` atomically ([`elm_core::io::write_atomic`]: a synced temporary
/// file in the same folder, then rename), creating the folder if needed.
///
/// # Errors
/// [`ExperimentError::Io`] naming the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExperimentError> {
    elm_core::io::write_atomic(path, bytes).map_err(|e| match e {
        elm_core::ElmError::Io { path, source } => ExperimentError::Io { path, source },
        other => ExperimentError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(other.to_string()),
        },
    })
}

/// Reads a whole file as UTF-8 text.
///
/// # Errors
/// [`ExperimentError::Io`] naming the path.
pub fn read_text(path: &Path) -> Result<String, ExperimentError> {
    fs::read_to_string(path).map_err(|source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// A CSV table: a header and rows of string fields, as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    /// Where the table came from (for error messages).
    pub path: PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of fields (already split, not yet parsed), with their 1-based line numbers.
    pub rows: Vec<(usize, Vec<String>)>,
}

impl CsvTable {
    /// Parses CSV text; `path` only names the source in errors.
    ///
    /// # Errors
    /// [`ExperimentError::Dataset`] for an empty file, an unexpected header or a row whose field
    /// count differs from the header's.
    pub fn parse(
        path: &Path,
        text: &str,
        expected_header: &[&str],
    ) -> Result<Self, ExperimentError> {
        let err = |line: usize, reason: String| ExperimentError::Dataset {
            path: path.to_path_buf(),
            line,
            reason,
        };
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        let (_, head) = lines
            .next()
            .ok_or_else(|| err(1, "empty file (no header)".into()))?;
        let header: Vec<String> = head.split(',').map(|s| s.trim().to_owned()).collect();
        if header != expected_header {
            return Err(err(
                1,
                format!(
                    "header is `{}`, expected `{}`",
                    header.join(","),
                    expected_header.join(",")
                ),
            ));
        }
        let mut rows = Vec::new();
        for (no, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<String> = line.split(',').map(|s| s.trim().to_owned()).collect();
            if fields.len() != header.len() {
                return Err(err(
                    no,
                    format!("{} fields, expected {}", fields.len(), header.len()),
                ));
            }
            rows.push((no, fields));
        }
        if rows.is_empty() {
            return Err(err(1, "no data rows".into()));
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    /// Parses field `col` of row `row` as a finite `f64`.
    ///
    /// # Errors
    /// [`ExperimentError::Dataset`] naming the line and column if it is not a finite number.
    pub fn number(&self, row: usize, col: usize) -> Result<f64, ExperimentError> {
        let (line, fields) = &self.rows[row];
        let field = &fields[col];
        match field.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(ExperimentError::Dataset {
                path: self.path.clone(),
                line: *line,
                reason: format!(
                    "column `{}`: `{field}` is not a finite number",
                    self.header[col]
                ),
            }),
        }
    }

    /// Parses the fields `cols` of row `row` as finite numbers.
    ///
    /// # Errors
    /// As [`CsvTable::number`].
    pub fn numbers<const N: usize>(
        &self,
        row: usize,
        cols: std::ops::Range<usize>,
    ) -> Result<[f64; N], ExperimentError> {
        debug_assert_eq!(cols.len(), N);
        let mut out = [0.0; N];
        for (o, c) in out.iter_mut().zip(cols) {
            *o = self.number(row, c)?;
        }
        Ok(out)
    }
}

/// Formats rows of numbers (and an optional trailing text field) as CSV with a header.
pub fn format_csv<'a>(
    header: &[&str],
    rows: impl IntoIterator<Item = (&'a [f64], Option<&'a str>)>,
) -> String {
    let mut out = header.join(",");
    out.push('\n');
    for (numbers, tail) in rows {
        for (i, v) in numbers.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            // Shortest representation that parses back to the same bits.
            let _ = write!(out, "{v}");
        }
        if let Some(t) = tail {
            out.push(',');
            out.push_str(t);
        }
        out.push('\n');
    }
    out
}
