//! Dynamic-model files: JSON with a format name and version, written atomically.

use std::path::Path;

use elm_core::{Elm, ElmRecord};
use serde::{Deserialize, Serialize};

use crate::{DynamicElm, SpError};

/// The `format` field of a dynamic-model file.
pub const FORMAT_NAME: &str = "state-prediction/dynamic-elm";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicRecord {
    format: String,
    version: u32,
    n_params: usize,
    dt: f64,
    unit_blocks: Vec<[usize; 2]>,
    elm: ElmRecord,
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

impl DynamicElm {
    /// The model as a JSON string.
    ///
    /// # Errors
    /// [`SpError::ModelFormat`] for a non-finite number in the model (it would be written as
    /// `null` and the file would not load).
    pub fn to_json(&self) -> Result<String, SpError> {
        if !self.dt.is_finite() {
            return Err(SpError::ModelFormat {
                reason: format!("dt is {}: a model must be finite", self.dt),
            });
        }
        let rec = DynamicRecord {
            format: FORMAT_NAME.to_owned(),
            version: FORMAT_VERSION,
            n_params: self.n_params,
            dt: self.dt,
            unit_blocks: self.unit_blocks.iter().map(|b| [b.start, b.end]).collect(),
            elm: self.elm.to_record(),
        };
        rec.elm.check_finite()?;
        serde_json::to_string(&rec).map_err(|e| SpError::ModelFormat {
            reason: e.to_string(),
        })
    }

    /// Parses a model written by [`DynamicElm::to_json`].
    pub fn from_json(json: &str) -> Result<Self, SpError> {
        let bad = |e: serde_json::Error| SpError::ModelFormat {
            reason: e.to_string(),
        };
        let header: Header = serde_json::from_str(json).map_err(bad)?;
        if header.format.as_deref() != Some(FORMAT_NAME) {
            return Err(SpError::ModelFormat {
                reason: format!("format is {:?}, expected {FORMAT_NAME:?}", header.format),
            });
        }
        match header.version {
            Some(FORMAT_VERSION) => {}
            Some(found) => {
                return Err(SpError::UnsupportedVersion {
                    found,
                    supported: FORMAT_VERSION,
                });
            }
            None => {
                return Err(SpError::ModelFormat {
                    reason: "missing field `version`".to_owned(),
                });
            }
        }
        let rec: DynamicRecord = serde_json::from_str(json).map_err(bad)?;
        let mut net = DynamicElm::new(Elm::from_record(rec.elm)?, rec.n_params, rec.dt)?;
        for [a, b] in rec.unit_blocks {
            net = net.with_unit_block(a..b)?;
        }
        Ok(net)
    }

    /// Writes the model to `path` atomically.
    pub fn save(&self, path: &Path) -> Result<(), SpError> {
        Ok(elm_core::io::write_atomic(
            path,
            self.to_json()?.as_bytes(),
        )?)
    }

    /// Reads a model written by [`DynamicElm::save`].
    pub fn load(path: &Path) -> Result<Self, SpError> {
        let text = std::fs::read_to_string(path).map_err(|source| SpError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_json(&text)
    }
}
