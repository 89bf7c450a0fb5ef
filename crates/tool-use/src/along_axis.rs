//! Along-axis sequences: extra state-prediction sequences for a tool ELM that start displaced
//! along the sample's grasp axis and run back onto the sample.
//!
//! A valid grasp axis lies along the tool where the hand holds it (the stick's axis, the wheel
//! rim's tangent), so an offset along it moves the start along the tool, and past its end for a
//! sample near an end. The paper's local perturbations (Sigma = 0.001) start a few centimetres
//! from the sample in every direction; a tool ELM trained on them alone forms fixpoints a few
//! centimetres beyond the stick's ends, where no sequence runs. These sequences start up to a
//! few decimetres along the tool and past its ends, and teach the way back. The state layout
//! e = (position, grasp axis) is all they need: no tool is asked.
//!
//! ```
//! use tool_use::along_axis::AlongAxisSequences;
//! use tool_use::rand::SeedableRng;
//! use tool_use::state_prediction::SequenceFamily;
//!
//! let family = AlongAxisSequences::standard();
//! family.validate(6, 6)?;
//! let k = family.n_steps();
//! let mut points = vec![0.0; k * 6];
//! let mut rng = tool_use::rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! // A grasp at the stick's right end, thumb toward -x.
//! let x = [0.45, 0.0, 0.0, -1.0, 0.0, 0.0];
//! family.sequence(0, 0, &[0.0; 6], &x, &mut rng, &mut points);
//! assert_eq!(&points[(k - 1) * 6..], &x); // the last point is the sample
//! # Ok::<(), tool_use::state_prediction::SpError>(())
//! ```

use glam::DVec3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use state_prediction::{SequenceFamily, SpError};

/// The along-axis sequences of a tool ELM whose state is e = (position, grasp axis): the start
/// is the sample displaced by `u d + nu` in position (`d` the sample's grasp axis,
/// `u ~ N(0, along_variance)`, `nu ~ N(0, variance I)`) and by `N(0, variance I)` in the axis;
/// point k is the sample plus `(1 - k/K)^2` of that displacement, as in the paper's Eq. 4, with
/// the axis put back on the unit sphere.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlongAxisSequences {
    /// S, sequences per sample.
    pub n_sequences: usize,
    /// K, points per sequence (at least 2).
    pub n_steps: usize,
    /// Row weight in the ridge sums (the paper's sequences have 1).
    pub weight: f64,
    /// Variance (m^2) of the start's offset along the sample's grasp axis.
    pub along_variance: f64,
    /// Sigma, the variance of the rest of the displacement (every position and axis
    /// component), as the paper's.
    pub variance: f64,
}

impl AlongAxisSequences {
    /// 3 sequences per sample, K = 10, row weight 0.1, along-axis variance 0.01 m^2 (starts
    /// about 10 cm along the tool, up to 30 cm), Sigma = 0.001 (the paper's).
    pub fn standard() -> Self {
        Self {
            n_sequences: 3,
            n_steps: 10,
            weight: 0.1,
            along_variance: 0.01,
            variance: 0.001,
        }
    }
}

impl SequenceFamily for AlongAxisSequences {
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
        if n_state != 6 {
            return Err(SpError::DimensionMismatch {
                what: "along-axis sequences need e = (position, grasp axis)",
                expected: 6,
                found: n_state,
            });
        }
        for (field, v) in [
            ("along_variance", self.along_variance),
            ("variance", self.variance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SpError::InvalidConfig {
                    field,
                    reason: format!("must be finite and >= 0, got {v}"),
                });
            }
        }
        Ok(())
    }

    /// Draws: the along-axis offset (1 normal), then the rest of the displacement (6 normals,
    /// position first).
    fn sequence(
        &self,
        _n: usize,
        _s: usize,
        _p: &[f64],
        x: &[f64],
        rng: &mut dyn Rng,
        points: &mut [f64],
    ) {
        let pos_n = DVec3::new(x[0], x[1], x[2]);
        let d_n = DVec3::new(x[3], x[4], x[5]);
        let z: f64 = StandardNormal.sample(rng);
        let u = z * self.along_variance.sqrt();
        let sigma = self.variance.sqrt();
        let mut normal3 = || {
            DVec3::new(
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
            ) * sigma
        };
        let nu_pos = u * d_n.normalize_or_zero() + normal3();
        let nu_axis = normal3();
        let k_max = self.n_steps as f64;
        for (k, point) in points.chunks_exact_mut(6).enumerate() {
            let c = (1.0 - (k + 1) as f64 / k_max).powi(2);
            let pos = pos_n + c * nu_pos;
            // The sample's own axis at c = 0 (exactly, not renormalised).
            let d = if c == 0.0 {
                d_n
            } else {
                (d_n + c * nu_axis).normalize_or(d_n)
            };
            point.copy_from_slice(&[pos.x, pos.y, pos.z, d.x, d.y, d.z]);
        }
    }
}
