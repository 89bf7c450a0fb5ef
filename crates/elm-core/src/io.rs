//! Model files: JSON with a format name and version, written atomically.
//!
//! Floats are written in the shortest form that parses back to the same bits (serde_json's
//! `float_roundtrip` parser is enabled), so a save/load round trip is bitwise.

use std::io::Write;
use std::path::Path;

use faer::MatRef;
use serde::{Deserialize, Serialize};

use crate::{Elm, ElmError, HiddenLayer, InputScaling};

/// The `format` field of an ELM model file.
pub const FORMAT_NAME: &str = "elm-core/elm";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// The serialised form of an [`Elm`]: plain vectors, matrices column-major.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElmRecord {
    /// Always [`FORMAT_NAME`].
    pub format: String,
    /// [`FORMAT_VERSION`] of the writer.
    pub version: u32,
    /// I.
    pub n_inputs: usize,
    /// R.
    pub n_hidden: usize,
    /// O.
    pub n_outputs: usize,
    /// Input scaling factors (length I).
    pub scaling_scale: Vec<f64>,
    /// Input scaling offsets (length I).
    pub scaling_offset: Vec<f64>,
    /// `W_in`, R x I, column-major.
    pub input_weights: Vec<f64>,
    /// Slopes `a` (length R).
    pub slopes: Vec<f64>,
    /// Biases `b` (length R).
    pub biases: Vec<f64>,
    /// `W_out^T`, R x O, column-major (column o is row o of `W_out`).
    pub output_weights_t: Vec<f64>,
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

impl Elm {
    /// The serialisable record of this model.
    pub fn to_record(&self) -> ElmRecord {
        let h = &self.hidden;
        ElmRecord {
            format: FORMAT_NAME.to_owned(),
            version: FORMAT_VERSION,
            n_inputs: h.n_inputs(),
            n_hidden: h.n_hidden(),
            n_outputs: self.n_outputs,
            scaling_scale: h.scaling.scale().to_vec(),
            scaling_offset: h.scaling.offset().to_vec(),
            input_weights: h.w_in.clone(),
            slopes: h.slope.clone(),
            biases: h.bias.clone(),
            output_weights_t: self.w_out_t.clone(),
        }
    }

    /// Rebuilds a model from a record, checking version, shapes and finiteness.
    pub fn from_record(rec: ElmRecord) -> Result<Self, ElmError> {
        check_header(Some(&rec.format), Some(rec.version))?;
        let (i, r, o) = (rec.n_inputs, rec.n_hidden, rec.n_outputs);
        for (what, expected, found) in [
            ("model scaling_scale length (I)", i, rec.scaling_scale.len()),
            (
                "model scaling_offset length (I)",
                i,
                rec.scaling_offset.len(),
            ),
            (
                "model input_weights length (R * I)",
                r * i,
                rec.input_weights.len(),
            ),
            ("model slopes length (R)", r, rec.slopes.len()),
            ("model biases length (R)", r, rec.biases.len()),
            (
                "model output_weights_t length (R * O)",
                r * o,
                rec.output_weights_t.len(),
            ),
        ] {
            if expected != found {
                return Err(ElmError::DimensionMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        let scaling = InputScaling::from_parts(rec.scaling_scale, rec.scaling_offset)?;
        let hidden = HiddenLayer::from_parts(rec.input_weights, rec.slopes, rec.biases, scaling)?;
        let w = MatRef::from_column_major_slice(&rec.output_weights_t, r, o);
        Elm::from_parts(hidden, w)
    }

    /// The model as a JSON string.
    ///
    /// # Errors
    /// [`ElmError::ModelFormat`] for a non-finite number in the model (JSON has none: it would
    /// be written as `null` and the file would not load).
    pub fn to_json(&self) -> Result<String, ElmError> {
        let rec = self.to_record();
        rec.check_finite()?;
        serde_json::to_string(&rec).map_err(format_error)
    }

    /// Parses a model from a JSON string.
    pub fn from_json(json: &str) -> Result<Self, ElmError> {
        let header: Header = serde_json::from_str(json).map_err(format_error)?;
        check_header(header.format.as_deref(), header.version)?;
        let rec: ElmRecord = serde_json::from_str(json).map_err(format_error)?;
        Self::from_record(rec)
    }

    /// Writes the model to `path` atomically (temporary file in the same folder, then rename).
    pub fn save(&self, path: &Path) -> Result<(), ElmError> {
        write_atomic(path, self.to_json()?.as_bytes())
    }

    /// Reads a model written by [`Elm::save`].
    pub fn load(path: &Path) -> Result<Self, ElmError> {
        let text = std::fs::read_to_string(path).map_err(|source| ElmError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_json(&text)
    }
}

fn check_header(format: Option<&str>, version: Option<u32>) -> Result<(), ElmError> {
    match format {
        Some(FORMAT_NAME) => {}
        other => {
            return Err(ElmError::ModelFormat {
                reason: format!("format is {other:?}, expected {FORMAT_NAME:?}"),
            });
        }
    }
    match version {
        Some(FORMAT_VERSION) => Ok(()),
        Some(found) => Err(ElmError::UnsupportedVersion {
            found,
            supported: FORMAT_VERSION,
        }),
        None => Err(ElmError::ModelFormat {
            reason: "missing field `version`".to_owned(),
        }),
    }
}

impl ElmRecord {
    /// Checks that every number of the record is finite.
    ///
    /// # Errors
    /// [`ElmError::ModelFormat`] naming the first non-finite entry.
    pub fn check_finite(&self) -> Result<(), ElmError> {
        for (what, values) in [
            ("scaling_scale", &self.scaling_scale),
            ("scaling_offset", &self.scaling_offset),
            ("input_weights", &self.input_weights),
            ("slopes", &self.slopes),
            ("biases", &self.biases),
            ("output_weights_t", &self.output_weights_t),
        ] {
            if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ElmError::ModelFormat {
                    reason: format!("{what}[{i}] is {v}: a model must be finite"),
                });
            }
        }
        Ok(())
    }
}

fn format_error(e: serde_json::Error) -> ElmError {
    ElmError::ModelFormat {
        reason: e.to_string(),
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder is written,
/// synced and renamed over `path`, so readers see the old or the new file, never a torn one.
/// The folder is created if it does not exist. The one atomic write of the workspace.
///
/// # Errors
/// [`ElmError::Io`] naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ElmError> {
    let io_err = |source| ElmError::Io {
        path: path.to_owned(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
        _ => std::path::PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(io_err)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".to_owned());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}
