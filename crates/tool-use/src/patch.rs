//! Config files as patches: a preset's fields with a file's fields on top, at every depth, so
//! that a file names only what it changes.
//!
//! Objects are merged field by field; any other value (a number, a list, `null`) replaces the
//! preset's, so `null` sets an optional field to none (unlike RFC 7386, where it deletes the
//! field). An enum's variant with data is written as a one-key object (`{"posture": [..]}`), so
//! a one-key object whose key differs from the preset's one key replaces it: the file chose
//! another variant. The merged value is then read back into the config's type, and a field the
//! type refuses is named by its dotted path.
//!
//! ```
//! use tool_use::patch::patched;
//!
//! #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
//! #[serde(deny_unknown_fields)]
//! struct Net { n_hidden: usize, alpha: f64 }
//! #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
//! #[serde(deny_unknown_fields)]
//! struct Config { seeds: Vec<u64>, net: Net }
//!
//! let preset = Config { seeds: vec![1, 2], net: Net { n_hidden: 700, alpha: 1e-6 } };
//! let cfg = patched(&preset, serde_json::json!({"net": {"n_hidden": 1000}}))?;
//! assert_eq!(cfg, Config { seeds: vec![1, 2], net: Net { n_hidden: 1000, alpha: 1e-6 } });
//!
//! let e = patched(&preset, serde_json::json!({"net": {"alpha": "small"}})).unwrap_err();
//! assert_eq!(e.field, "net.alpha");
//! # Ok::<(), tool_use::patch::PatchError>(())
//! ```

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

/// A patched config that its type refuses.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("config field `{field}`: {reason}")]
pub struct PatchError {
    /// The dotted path of the field (`.` for the whole config).
    pub field: String,
    /// Why it was refused (serde's message: an unknown field, a wrong type, ...).
    pub reason: String,
}

/// Merges `patch` into `base` (module docs).
///
/// ```
/// use serde_json::json;
/// let mut base = json!({"start": {"family_mean": "lower"}, "steps": 10});
/// tool_use::patch::merge(&mut base, json!({"start": {"posture": [0.0, 0.1]}}));
/// assert_eq!(base, json!({"start": {"posture": [0.0, 0.1]}, "steps": 10}));
/// ```
pub fn merge(base: &mut Value, patch: Value) {
    match (base, patch) {
        (Value::Object(b), Value::Object(p))
            if b.len() == 1 && p.len() == 1 && b.keys().ne(p.keys()) =>
        {
            *b = p;
        }
        (Value::Object(b), Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// `preset` with the fields of `patch` on top at every depth, read back into `T`.
///
/// # Errors
/// [`PatchError`] naming the field the merged config's type refuses (an unknown field, a wrong
/// type), or `.` if `preset` does not serialise.
pub fn patched<T: Serialize + DeserializeOwned>(preset: &T, patch: Value) -> Result<T, PatchError> {
    let mut merged = serde_json::to_value(preset).map_err(|e| PatchError {
        field: ".".into(),
        reason: e.to_string(),
    })?;
    merge(&mut merged, patch);
    serde_path_to_error::deserialize(merged).map_err(|e| PatchError {
        field: e.path().to_string(),
        reason: e.into_inner().to_string(),
    })
}
