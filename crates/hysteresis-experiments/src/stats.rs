//! Summary statistics as the paper reports them: mean ± standard deviation.

use serde::{Deserialize, Serialize};

/// Mean and standard deviation of a sample.
///
/// `std` is the sample standard deviation (divisor n - 1; 0 for a single value). The paper does
/// not say which it uses; for its 100 or more values the two differ by under 0.5%.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
}

impl MeanStd {
    /// The statistics of `values`; NaN for an empty sample.
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self {
                mean: f64::NAN,
                std: f64::NAN,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Self {
            mean,
            std: var.sqrt(),
        }
    }

    /// Formats as `mean ± std` with `digits` decimals.
    pub fn display(&self, digits: usize) -> String {
        format!("{:.*} ± {:.*}", digits, self.mean, digits, self.std)
    }
}

/// The fraction of `values` at most `limit`.
pub fn fraction_within(values: &[f64], limit: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().filter(|&&v| v <= limit).count() as f64 / values.len() as f64
}

/// The median ([`tool_use::trials::median`]: the mean of the two middle values for an even
/// count, NaN sorting last).
pub use tool_use::trials::median;
