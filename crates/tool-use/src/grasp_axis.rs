//! Grasp-axis sequences: extra state-prediction sequences for a tool ELM that teach the tool's
//! morphology, i.e. which thumb direction flows into which where only one is allowed.
//!
//! The paper's local perturbations (Sigma = 0.001) never start a sequence near the forbidden
//! thumb direction, so a tool ELM trained on them alone has no reason to turn a forbidden grasp
//! into an allowed one. [`GraspAxisSequences`] adds, per sample, sequences whose grasp axis
//! starts at a random direction and travels along the great circle to the sample's, while the
//! position decays onto the sample as in the paper. Where the tool allows both thumb directions
//! (the stick's range of indifference, the wheel's sectors about 12 and 6 o'clock) the start is
//! mirrored into the sample's hemisphere, so that neither valid direction repels the other;
//! elsewhere every start is kept and the forbidden direction is shown flowing into the allowed
//! one. The tool only answers [`Tool::allows`], so the same sequences serve any tool.
//!
//! ```
//! use tool_use::grasp_axis::GraspAxisSequences;
//! use tool_use::rand::SeedableRng;
//! use tool_use::state_prediction::SequenceFamily;
//! use tool_use::stick_tool::Stick;
//!
//! let stick = Stick::paper();
//! let family = GraspAxisSequences::standard().on(&stick);
//! family.validate(6, 6)?;
//! let k = family.n_steps();
//! let mut points = vec![0.0; k * 6];
//! let mut rng = tool_use::rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! // A sample at the stick's right end, thumb toward -x (the paper's allowed direction there).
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
use stick_tool::{Grasp, Tool, ToolConfig};

/// The shape of the grasp-axis sequences (module docs); [`GraspAxisSequences::on`] puts them
/// on a tool, which gives the [`SequenceFamily`] the trainer takes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspAxisSequences {
    /// Sequences per sample.
    pub n_sequences: usize,
    /// K, points per sequence (at least 2).
    pub n_steps: usize,
    /// Row weight in the ridge sums (the paper's sequences have 1).
    pub weight: f64,
    /// Variance of the position perturbation (m^2), as the paper's Sigma.
    pub position_variance: f64,
}

impl GraspAxisSequences {
    /// 3 sequences per sample, K = 10, row weight 0.05, position variance 0.001 m^2 (the
    /// paper's Sigma): the setting Fig. 9 left compares at four row weights
    /// (`docs/REPRODUCTION.md`, "Fig. 9 left").
    pub fn standard() -> Self {
        Self {
            n_sequences: 3,
            n_steps: 10,
            weight: 0.05,
            position_variance: 0.001,
        }
    }

    /// These sequences on `tool`, whose morphology decides where start directions are
    /// mirrored.
    pub fn on<T: Tool>(self, tool: &T) -> GraspAxisFamily<'_, T> {
        GraspAxisFamily {
            sequences: self,
            tool,
        }
    }
}

/// [`GraspAxisSequences`] on one tool: a [`SequenceFamily`] for a tool ELM whose parameters are
/// the tool pose p = (s, theta) and whose state is e = (position, grasp axis), both in the
/// nominal tool frame.
#[derive(Clone, Copy, Debug)]
pub struct GraspAxisFamily<'a, T> {
    /// The sequences' shape.
    pub sequences: GraspAxisSequences,
    /// The tool.
    pub tool: &'a T,
}

fn normal3(rng: &mut dyn Rng) -> DVec3 {
    DVec3::new(
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
        StandardNormal.sample(rng),
    )
}

impl<T: Tool> SequenceFamily for GraspAxisFamily<'_, T> {
    fn n_sequences(&self) -> usize {
        self.sequences.n_sequences
    }

    fn n_steps(&self) -> usize {
        self.sequences.n_steps
    }

    fn weight(&self) -> f64 {
        self.sequences.weight
    }

    fn validate(&self, n_params: usize, n_state: usize) -> Result<(), SpError> {
        if n_params != 6 || n_state != 6 {
            return Err(SpError::DimensionMismatch {
                what: "grasp-axis sequences need p = (s, theta) and e = (position, grasp axis)",
                expected: 6,
                found: if n_params != 6 { n_params } else { n_state },
            });
        }
        let v = self.sequences.position_variance;
        if !(v.is_finite() && v >= 0.0) {
            return Err(SpError::InvalidConfig {
                field: "position_variance",
                reason: format!("must be finite and >= 0, got {v}"),
            });
        }
        Ok(())
    }

    /// Draws: the start direction (3 normals, normalised), then the position perturbation
    /// (3 normals). The tool pose is p as given: [`SequenceFamily::validate`] has checked its
    /// length, and the trainer refuses non-finite data before any sequence is drawn.
    fn sequence(
        &self,
        _n: usize,
        _s: usize,
        p: &[f64],
        x: &[f64],
        rng: &mut dyn Rng,
        points: &mut [f64],
    ) {
        let pos_n = DVec3::new(x[0], x[1], x[2]);
        let d_n = DVec3::new(x[3], x[4], x[5]).normalize_or_zero();
        let mut d0 = normal3(rng).normalize_or(DVec3::X);
        let nu = normal3(rng) * self.sequences.position_variance.sqrt();
        let config = ToolConfig::new(DVec3::new(p[0], p[1], p[2]), DVec3::new(p[3], p[4], p[5]));
        let both = self.tool.allows(&config, &Grasp::new(pos_n, d_n))
            && self.tool.allows(&config, &Grasp::new(pos_n, -d_n));
        if both && d0.dot(d_n) < 0.0 {
            d0 -= 2.0 * d0.dot(d_n) * d_n;
        }
        let angle = d_n.angle_between(d0);
        let towards = (d0 - d0.dot(d_n) * d_n).normalize_or(d_n.any_orthonormal_vector());
        let k_max = self.sequences.n_steps as f64;
        for (k, point) in points.chunks_exact_mut(6).enumerate() {
            let c = (1.0 - (k + 1) as f64 / k_max).powi(2);
            let pos = pos_n + c * nu;
            let a = c * angle;
            let d = d_n * a.cos() + towards * a.sin();
            point.copy_from_slice(&[pos.x, pos.y, pos.z, d.x, d.y, d.z]);
        }
    }
}
