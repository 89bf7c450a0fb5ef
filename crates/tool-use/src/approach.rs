//! Approach sequences: SP training sequences that start where a grasp starts on the robot (the
//! hand's rest grasp for the tool ELM, the rest posture for the IK ELM) and run to every
//! sample, so that runs from rest fall into the sample's basin.

use serde::{Deserialize, Serialize};
use state_prediction::{ApproachFamily, Variance};
use stick_tool::Grasp;

use crate::ToolUseError;

/// The approach sequences ([`ApproachFamily`]) of both nets: from the robot's rest posture
/// (IK ELM) and from the hands' rest grasps in the nominal tool frame (tool ELM) to every
/// sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachConfig {
    /// Sequences per sample (each net); 2 (3 cost 20% more rows and, with D2 widened, lost the
    /// left flip on one seed of the iCub's embodied stick; `docs/REPRODUCTION.md`).
    pub n_sequences: usize,
    /// K, points per sequence; 10.
    pub n_steps: usize,
    /// Row weight in the ridge sums; 0.1.
    pub weight: f64,
    /// Variance of the start's position perturbation, tool ELM (m^2); 0.003.
    pub position_variance: f64,
    /// Variance of the start's grasp-axis perturbation, tool ELM; 0.05.
    pub axis_variance: f64,
    /// Variance of the start posture's perturbation, IK ELM (rad^2); 0.01.
    pub posture_variance: f64,
}

impl ApproachConfig {
    /// The measured setting (`docs/REPRODUCTION.md`, "Tool use on the arm").
    pub fn standard() -> Self {
        Self {
            n_sequences: 2,
            n_steps: 10,
            weight: 0.1,
            position_variance: 0.003,
            axis_variance: 0.05,
            posture_variance: 0.01,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for `field` unless K >= 2 and the weight and variances are
    /// finite and non-negative.
    pub fn validate(&self, field: &str) -> Result<(), ToolUseError> {
        if self.n_steps < 2
            || [
                self.weight,
                self.position_variance,
                self.axis_variance,
                self.posture_variance,
            ]
            .iter()
            .any(|v| !(v.is_finite() && *v >= 0.0))
        {
            return Err(ToolUseError::config(
                field,
                "needs n_steps >= 2 and finite, non-negative weight and variances",
            ));
        }
        Ok(())
    }

    /// The IK ELM's approach sequences: from `start` (the rest posture) to every sample, the
    /// start perturbed with variance `posture_variance` per joint.
    pub fn posture_family(&self, start: &[f64]) -> ApproachFamily {
        ApproachFamily {
            starts: vec![start.to_vec()],
            n_sequences: self.n_sequences,
            n_steps: self.n_steps,
            weight: self.weight,
            variance: Variance::Isotropic(self.posture_variance),
            unit_blocks: vec![],
        }
    }

    /// The tool ELM's approach sequences: from the hands' rest grasps (nominal tool frame; one
    /// for an arm, both for two, their axes normalised here) to every sample, each hand's
    /// position perturbed with `position_variance` and its axis with `axis_variance`, each
    /// axis kept on the sphere.
    pub fn grasp_family(&self, rest_grasps: &[Grasp]) -> ApproachFamily {
        let mut start = Vec::with_capacity(6 * rest_grasps.len());
        let mut variance = Vec::with_capacity(6 * rest_grasps.len());
        for g in rest_grasps {
            start.extend(Grasp::new(g.position, g.axis.normalize()).to_array());
            variance.extend([self.position_variance; 3]);
            variance.extend([self.axis_variance; 3]);
        }
        ApproachFamily {
            starts: vec![start],
            n_sequences: self.n_sequences,
            n_steps: self.n_steps,
            weight: self.weight,
            variance: Variance::PerComponent(variance),
            unit_blocks: (0..rest_grasps.len())
                .map(|h| 6 * h + 3..6 * h + 6)
                .collect(),
        }
    }
}
