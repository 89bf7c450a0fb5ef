//! Sequences that start at given states: the net learns to come to each sample from where a
//! run will begin (a robot's rest posture, say), not only from a few perturbations around it.

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::{SequenceFamily, SpError, Variance, project_unit_blocks};

/// A [`SequenceFamily`] whose sequences run from a start state to the sample:
/// `x^(k) = x_n + (1 - k/K)^2 (x_0 - x_n)`, k = 1..K, where `x_0` is one of `starts` (drawn
/// uniformly per sequence) plus a Gaussian perturbation `nu_i = sigma_i z_i`; the unit blocks of
/// every point are renormalised.
///
/// Draws per sequence: the start index (one uniform integer), then X normals in component
/// order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachFamily {
    /// The start states (each of length X).
    pub starts: Vec<Vec<f64>>,
    /// Sequences per training sample.
    pub n_sequences: usize,
    /// K, points per sequence (at least 2).
    pub n_steps: usize,
    /// Row weight in the ridge sums.
    pub weight: f64,
    /// Diagonal covariance of the perturbation of the start, raw state units.
    pub variance: Variance,
    /// State blocks renormalised to unit length in every point.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unit_blocks: Vec<std::ops::Range<usize>>,
}

impl SequenceFamily for ApproachFamily {
    fn n_sequences(&self) -> usize {
        self.n_sequences
    }

    fn n_steps(&self) -> usize {
        self.n_steps
    }

    fn weight(&self) -> f64 {
        self.weight
    }

    fn validate(&self, _n_params: usize, n_state: usize) -> Result<(), SpError> {
        if self.starts.is_empty() && self.n_sequences > 0 {
            return Err(SpError::InvalidConfig {
                field: "approach.starts",
                reason: "needs at least one start state".into(),
            });
        }
        for s in &self.starts {
            if s.len() != n_state {
                return Err(SpError::DimensionMismatch {
                    what: "approach start state (X)",
                    expected: n_state,
                    found: s.len(),
                });
            }
            if s.iter().any(|v| !v.is_finite()) {
                return Err(SpError::InvalidConfig {
                    field: "approach.starts",
                    reason: format!("a start state is not finite: {s:?}"),
                });
            }
        }
        self.variance.validate("approach.variance")?;
        self.variance.std_devs(n_state)?;
        crate::synth::check_unit_blocks(&self.unit_blocks, n_state)
    }

    fn sequence(
        &self,
        _n: usize,
        _s: usize,
        _p: &[f64],
        x: &[f64],
        rng: &mut dyn Rng,
        points: &mut [f64],
    ) {
        let dim = x.len();
        let start = &self.starts[rng.random_range(0..self.starts.len())];
        // The start's (perturbed) offset from the sample goes into the first point
        // ([`crate::decay_onto`]).
        for i in 0..dim {
            let var = match &self.variance {
                Variance::Isotropic(v) => *v,
                Variance::PerComponent(v) => v[i],
            };
            let z: f64 = rng.sample(StandardNormal);
            points[i] = start[i] + var.sqrt() * z - x[i];
        }
        crate::decay_onto(x, points);
        for point in points.chunks_exact_mut(dim) {
            project_unit_blocks(&self.unit_blocks, point);
        }
    }
}
