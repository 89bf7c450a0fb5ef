//! Fig. 8 left (paper Sect. 4.2): the IK data set D2, hand positions by solution family, and
//! how the families share the height of the workspace.
//!
//! The paper shows the samples of D2 coloured by family and says "the upper solution is mainly
//! present in the upper part of iCub's working space and the lower solution in the lower part".
//! This module gives the positions per family (for the plot, [`crate::plots_ik::fig8_svg`]) and
//! the number: for each height bin (root-frame z of the hand position), how many samples of
//! each family fall in it and the fraction upper / lower.

use icub_kinematics::icub::Family;
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::robot_data::RobotSample;

/// The height bins of Fig. 8.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "Fig8Config::paper", deny_unknown_fields)]
pub struct Fig8Config {
    /// Lower edge of the first bin, root-frame z (m).
    pub z_min_m: f64,
    /// Width of each bin (m).
    pub bin_width_m: f64,
    /// Number of bins. The first bin also takes every sample below `z_min_m`, the last every
    /// sample above its upper edge, so each sample is counted exactly once.
    pub n_bins: usize,
}

impl Fig8Config {
    /// The bins of D2's own statistics (`robot_data::HEIGHT_BIN_M`): 10 bins of 5 cm from
    /// the bottom of D2's target box, z = -0.15 m, to its top, 0.35 m (the box ends at 0.33 m).
    /// The paper gives no bins; these are the project's.
    ///
    /// ```
    /// let cfg = hysteresis_experiments::fig8::Fig8Config::paper();
    /// assert_eq!((cfg.z_min_m, cfg.bin_width_m, cfg.n_bins), (-0.15, 0.05, 10));
    /// ```
    pub fn paper() -> Self {
        Self {
            z_min_m: -0.15,
            bin_width_m: crate::robot_data::HEIGHT_BIN_M,
            n_bins: 10,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        if !self.z_min_m.is_finite() {
            return Err(ExperimentError::config(
                format!("{prefix}.z_min_m"),
                "must be finite",
            ));
        }
        if !(self.bin_width_m.is_finite() && self.bin_width_m > 0.0) {
            return Err(ExperimentError::config(
                format!("{prefix}.bin_width_m"),
                "must be finite and > 0",
            ));
        }
        if self.n_bins == 0 {
            return Err(ExperimentError::config(
                format!("{prefix}.n_bins"),
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// The bin of height `z` (m): clamped into `0..n_bins`. `None` only for an invalid config
    /// (no bins) or a non-finite `z`.
    pub fn bin_of(&self, z: f64) -> Option<usize> {
        if self.n_bins == 0 || !z.is_finite() {
            return None;
        }
        let b = ((z - self.z_min_m) / self.bin_width_m).floor();
        Some(if b.is_nan() || b < 0.0 {
            0
        } else {
            (b as usize).min(self.n_bins - 1)
        })
    }
}

/// One height bin of Fig. 8.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeightBin {
    /// Lower and upper edge (m) (the first and the last bin are open beyond them).
    pub z_range_m: [f64; 2],
    /// Samples of the upper family in the bin.
    pub upper: usize,
    /// Samples of the lower family in the bin.
    pub lower: usize,
    /// `upper / (upper + lower)`; `None` for an empty bin.
    pub fraction_upper: Option<f64>,
    /// `lower / (upper + lower)`; `None` for an empty bin.
    pub fraction_lower: Option<f64>,
}

/// The numbers and the point sets of Fig. 8.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig8Result {
    /// Samples in the data set.
    pub n_samples: usize,
    /// Samples of the upper family.
    pub n_upper: usize,
    /// Samples of the lower family.
    pub n_lower: usize,
    /// Hand positions (root frame) of the upper family (m), in data-set order.
    pub upper_positions_m: Vec<[f64; 3]>,
    /// Hand positions (root frame) of the lower family (m), in data-set order.
    pub lower_positions_m: Vec<[f64; 3]>,
    /// Mean hand height of the upper family (m); `None` if it has no sample.
    pub upper_mean_z_m: Option<f64>,
    /// Mean hand height of the lower family (m); `None` if it has no sample.
    pub lower_mean_z_m: Option<f64>,
    /// The height bins, bottom to top.
    pub bins: Vec<HeightBin>,
}

/// Sorts D2 by family and bins it by height. `cfg` should be validated
/// ([`Fig8Config::validate`]); with an invalid one the bins are empty or hold samples at the
/// clamped ends, nothing panics.
pub fn run(cfg: &Fig8Config, data: &[RobotSample]) -> Fig8Result {
    let mut bins: Vec<HeightBin> = (0..cfg.n_bins)
        .map(|b| {
            let lo = cfg.z_min_m + b as f64 * cfg.bin_width_m;
            HeightBin {
                z_range_m: [lo, lo + cfg.bin_width_m],
                upper: 0,
                lower: 0,
                fraction_upper: None,
                fraction_lower: None,
            }
        })
        .collect();
    let mut upper_positions_m = Vec::new();
    let mut lower_positions_m = Vec::new();
    for s in data {
        let p = s.position.to_array();
        let bin = cfg.bin_of(p[2]).and_then(|b| bins.get_mut(b));
        match s.family {
            Family::Upper => {
                upper_positions_m.push(p);
                if let Some(bin) = bin {
                    bin.upper += 1;
                }
            }
            Family::Lower => {
                lower_positions_m.push(p);
                if let Some(bin) = bin {
                    bin.lower += 1;
                }
            }
        }
    }
    for bin in &mut bins {
        let n = bin.upper + bin.lower;
        if n > 0 {
            bin.fraction_upper = Some(bin.upper as f64 / n as f64);
            bin.fraction_lower = Some(bin.lower as f64 / n as f64);
        }
    }
    let mean_z = |ps: &[[f64; 3]]| {
        (!ps.is_empty()).then(|| ps.iter().map(|p| p[2]).sum::<f64>() / ps.len() as f64)
    };
    Fig8Result {
        n_samples: data.len(),
        n_upper: upper_positions_m.len(),
        n_lower: lower_positions_m.len(),
        upper_mean_z_m: mean_z(&upper_positions_m),
        lower_mean_z_m: mean_z(&lower_positions_m),
        upper_positions_m,
        lower_positions_m,
        bins,
    }
}
