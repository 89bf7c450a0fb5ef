//! Per-dimension affine maps of the inputs onto [-1, 1].

use faer::MatRef;
use serde::{Deserialize, Serialize};

use crate::ElmError;

/// A per-dimension affine map `u'_i = scale_i * u_i + offset_i` that sends a range
/// `[lo_i, hi_i]` onto [-1, 1].
///
/// A degenerate range (`hi_i - lo_i` below `1e-12 * max(1, |lo_i|, |hi_i|)`, e.g. a constant
/// column) is only centred: `scale_i = 1`, `offset_i = -(lo_i + hi_i) / 2`. Deviations from the
/// constant then reach the network in raw units instead of being blown up (or giving NaN).
///
/// ```
/// use elm_core::InputScaling;
/// let s = InputScaling::from_ranges(&[(0.0, 2.0), (5.0, 5.0)]).unwrap();
/// let mut u = [2.0, 5.5];
/// s.apply(&mut u);
/// assert_eq!(u, [1.0, 0.5]);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputScaling {
    scale: Vec<f64>,
    offset: Vec<f64>,
}

impl InputScaling {
    /// The identity map on `n_inputs` dimensions.
    pub fn identity(n_inputs: usize) -> Self {
        Self {
            scale: vec![1.0; n_inputs],
            offset: vec![0.0; n_inputs],
        }
    }

    /// Maps each given `(lo, hi)` range onto [-1, 1].
    pub fn from_ranges(ranges: &[(f64, f64)]) -> Result<Self, ElmError> {
        let mut scale = Vec::with_capacity(ranges.len());
        let mut offset = Vec::with_capacity(ranges.len());
        for (col, &(lo, hi)) in ranges.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(ElmError::NonFinite {
                    what: "scaling ranges",
                    row: 0,
                    col,
                });
            }
            if lo > hi {
                return Err(ElmError::InvalidConfig {
                    field: "scaling ranges",
                    reason: format!("range {col} has lo {lo} > hi {hi}"),
                });
            }
            let (s, o) = affine(lo, hi);
            scale.push(s);
            offset.push(o);
        }
        Ok(Self { scale, offset })
    }

    /// Fits the map to the per-column minimum and maximum of `x` (rows are samples).
    pub fn fit(x: MatRef<'_, f64>) -> Result<Self, ElmError> {
        if x.nrows() == 0 {
            return Err(ElmError::EmptyTrainingSet);
        }
        let mut ranges = Vec::with_capacity(x.ncols());
        for col in 0..x.ncols() {
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for row in 0..x.nrows() {
                let v = x[(row, col)];
                if !v.is_finite() {
                    return Err(ElmError::NonFinite {
                        what: "scaling data",
                        row,
                        col,
                    });
                }
                lo = lo.min(v);
                hi = hi.max(v);
            }
            ranges.push((lo, hi));
        }
        Self::from_ranges(&ranges)
    }

    /// Builds a map from explicit factors; used when loading a model.
    pub fn from_parts(scale: Vec<f64>, offset: Vec<f64>) -> Result<Self, ElmError> {
        if scale.len() != offset.len() {
            return Err(ElmError::DimensionMismatch {
                what: "scaling offsets",
                expected: scale.len(),
                found: offset.len(),
            });
        }
        for (col, (s, o)) in scale.iter().zip(&offset).enumerate() {
            if !(s.is_finite() && o.is_finite() && *s != 0.0) {
                return Err(ElmError::NonFinite {
                    what: "scaling factors",
                    row: 0,
                    col,
                });
            }
        }
        Ok(Self { scale, offset })
    }

    /// Number of dimensions.
    pub fn n_inputs(&self) -> usize {
        self.scale.len()
    }

    /// The factors `scale_i`.
    pub fn scale(&self) -> &[f64] {
        &self.scale
    }

    /// The offsets `offset_i`.
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// Scales `u` in place.
    ///
    /// # Panics
    /// If `u.len() != self.n_inputs()`.
    #[track_caller]
    pub fn apply(&self, u: &mut [f64]) {
        assert_eq!(
            u.len(),
            self.scale.len(),
            "InputScaling::apply: wrong length"
        );
        for ((v, s), o) in u.iter_mut().zip(&self.scale).zip(&self.offset) {
            *v = *v * s + o;
        }
    }
}

fn affine(lo: f64, hi: f64) -> (f64, f64) {
    let mid = 0.5 * (lo + hi);
    let half = 0.5 * (hi - lo);
    let magnitude = 1.0_f64.max(lo.abs()).max(hi.abs());
    if half * 2.0 <= 1e-12 * magnitude {
        (1.0, -mid)
    } else {
        (1.0 / half, -mid / half)
    }
}
