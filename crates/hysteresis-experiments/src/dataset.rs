//! The datasets D = (D1, D2) of paper Sect. 3.2: CSV files with a JSON sidecar.
//!
//! - D1, [`ToolSample`]: tool configurations p and one valid grasp e each, in the nominal tool
//!   frame (`tool_train.csv`, N_tool = 1000).
//! - D2, [`crate::robot_data::RobotSample`]: hand configurations e in the root frame and joint angles q reaching
//!   them, with the solution family (`robot_train.csv`, N_robot = 1000; `robot_test.csv`, 300).
//!
//! Generation is deterministic per seed; the sidecar `<name>.json` records the seed, the
//! generator and the config. Reading checks the header, every number (finite) and the family
//! names, and names the file and line of the first problem.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use stick_tool::{Grasp, Stick, ToolConfig, ToolConfigRange};

use crate::ExperimentError;
use crate::io::{CsvTable, format_csv, read_text, write_atomic};

/// Column names of `tool_train.csv`.
pub const TOOL_HEADER: [&str; 12] = [
    "s1", "s2", "s3", "theta1", "theta2", "theta3", "px", "py", "pz", "dx", "dy", "dz",
];

/// One sample of D1: a tool configuration and a valid grasp for it (nominal tool frame).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToolSample {
    /// The tool configuration p.
    pub config: ToolConfig,
    /// A valid grasp e = (position, grasp axis).
    pub grasp: Grasp,
}

/// How D1 is generated (paper Sect. 4.1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolDataConfig {
    /// N_tool, the number of samples; the paper's is 1000.
    pub n_samples: usize,
    /// The box the tool configurations are drawn from uniformly.
    pub range: ToolConfigRange,
    /// The tool, with its grasp morphology.
    pub stick: Stick,
    /// Seed of the ChaCha8 generator that draws the samples.
    pub seed: u64,
}

impl ToolDataConfig {
    /// The paper's D1: 1000 samples, s in [-0.1, 0.1]^3 m, θ in [-30, 30]^3 deg, 1 m stick.
    pub fn paper() -> Self {
        Self {
            n_samples: 1000,
            range: ToolConfigRange::paper(),
            stick: Stick::paper(),
            seed: 1,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if self.n_samples == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.n_samples"),
                "must be at least 1",
            ));
        }
        self.range
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.range"), e.to_string()))?;
        self.stick
            .validate()
            .map_err(|e| ExperimentError::config(format!("{prefix}.stick"), e.to_string()))
    }
}

/// Draws D1: for each sample a configuration uniform in the range, then one valid grasp on the
/// stick it places (position uniform along the stick, thumb direction from the morphology).
pub fn generate_tool_dataset(cfg: &ToolDataConfig) -> Vec<ToolSample> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    stick_tool::sample_dataset(&cfg.stick, &cfg.range, cfg.n_samples, &mut rng)
        .into_iter()
        .map(|(config, grasp)| ToolSample { config, grasp })
        .collect()
}

/// Formats D1 as CSV.
pub fn tool_csv(samples: &[ToolSample]) -> String {
    let rows: Vec<[f64; 12]> = samples
        .iter()
        .map(|s| {
            let mut r = [0.0; 12];
            r[..6].copy_from_slice(&s.config.to_array());
            r[6..].copy_from_slice(&s.grasp.to_array());
            r
        })
        .collect();
    format_csv(&TOOL_HEADER, rows.iter().map(|r| (&r[..], None)))
}

/// Parses D1 from CSV text (`path` names the source in errors).
///
/// # Errors
/// [`ExperimentError::Dataset`] naming the line of a wrong header, a missing or non-finite
/// number, or a grasp axis that is not a unit vector.
pub fn parse_tool_csv(path: &Path, text: &str) -> Result<Vec<ToolSample>, ExperimentError> {
    let table = CsvTable::parse(path, text, &TOOL_HEADER)?;
    (0..table.rows.len())
        .map(|i| {
            let v: [f64; 12] = table.numbers(i, 0..12)?;
            let config = ToolConfig::from_slice(&v[..6])?;
            let grasp = Grasp::from_slice(&v[6..])?;
            check_unit(&table, i, grasp.axis.length())?;
            Ok(ToolSample { config, grasp })
        })
        .collect()
}

/// Reads D1 from a file.
///
/// # Errors
/// As [`parse_tool_csv`], plus [`ExperimentError::Io`].
pub fn read_tool_csv(path: &Path) -> Result<Vec<ToolSample>, ExperimentError> {
    parse_tool_csv(path, &read_text(path)?)
}

/// Rejects a grasp axis whose length is not 1 (to 1e-9).
pub(crate) fn check_unit(table: &CsvTable, row: usize, len: f64) -> Result<(), ExperimentError> {
    if (len - 1.0).abs() > 1e-9 {
        return Err(ExperimentError::Dataset {
            path: table.path.clone(),
            line: table.rows[row].0,
            reason: format!("grasp axis (dx, dy, dz) has length {len}, expected 1"),
        });
    }
    Ok(())
}

/// The JSON sidecar written next to every dataset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// The dataset's name, e.g. `tool_train`.
    pub dataset: String,
    /// The function and crate version that wrote it.
    pub generator: String,
    /// The seed of its generator.
    pub seed: u64,
    /// The number of data rows.
    pub rows: usize,
    /// The generating config.
    pub config: serde_json::Value,
    /// Generation statistics (acceptance rates and the like), if any.
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub stats: serde_json::Value,
}

/// Writes `csv` to `dir/<name>.csv` and its sidecar to `dir/<name>.json`, both atomically.
///
/// # Errors
/// [`ExperimentError::Io`] naming the file.
pub fn write_dataset(
    dir: &Path,
    name: &str,
    csv: &str,
    sidecar: &Sidecar,
) -> Result<(), ExperimentError> {
    write_atomic(&dir.join(format!("{name}.csv")), csv.as_bytes())?;
    let mut json = serde_json::to_string_pretty(sidecar).expect("a sidecar always serialises");
    json.push('\n');
    write_atomic(&dir.join(format!("{name}.json")), json.as_bytes())
}
