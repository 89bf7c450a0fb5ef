//! Coarse-to-fine settling: a second net polishes the fixpoint a first one converged to.
//!
//! A net trained with wide sequences has large basins but coarse fixpoints (the wide rows
//! compete with the local ones in the fit); a net trained on the local sequences alone has
//! accurate fixpoints but small basins, and from far away it may settle anywhere. Run one
//! after the other they keep the best of both: the coarse net finds the basin, the fine net
//! settles in it. The fine run is kept only if it ends within a trust radius of where the
//! coarse net converged; otherwise (or if it diverges) the coarse state stands, so the fine
//! net can only polish an answer, never replace it by one from another basin.

use serde::{Deserialize, Serialize};

use crate::{Dynamics, RunReport, SpError, Trial};

/// How the fine net settles after the coarse one ([`Refinement::refine`]).
///
/// ```
/// use faer::Mat;
/// use rand::SeedableRng;
/// use state_prediction::{Refinement, SpConfig, train};
///
/// // One parameter p, one state with the attractor x*(p) = p / 2.
/// let p = Mat::from_fn(101, 1, |i, _| -1.0 + i as f64 / 50.0);
/// let x = Mat::from_fn(101, 1, |i, _| 0.5 * p[(i, 0)]);
/// let cfg = SpConfig::paper().with_elm(elm_core::ElmConfig::paper().with_n_hidden(100));
/// let fine = train(&cfg, p.as_ref(), x.as_ref(), &mut rand_chacha::ChaCha8Rng::seed_from_u64(3))?;
///
/// // Where a coarse net converged for p = 0.6: 0.02 off the attractor at 0.3.
/// let (mut state, mut scratch) = ([0.32], [0.0]);
/// let run = Refinement { max_steps: 5_000, tolerance: 1e-10, trust_radius: 0.1 };
/// let report = run.refine(&fine, &[0.6], &mut state, &mut scratch);
/// assert!(report.kept && (state[0] - 0.3).abs() < 5e-3);
///
/// // A trust radius below the move keeps the coarse state.
/// let (mut state, tight) = ([0.32], Refinement { trust_radius: 1e-3, ..run });
/// assert!(!tight.refine(&fine, &[0.6], &mut state, &mut scratch).kept);
/// assert_eq!(state, [0.32]);
/// # Ok::<(), state_prediction::SpError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refinement {
    /// The fine run stops after this many steps at the latest.
    pub max_steps: usize,
    /// The fine run has converged once a step changes the state by less than this (Euclidean
    /// norm, state units).
    pub tolerance: f64,
    /// The fine run's end state is kept only if it lies within this Euclidean distance of its
    /// start (state units); otherwise the start is restored.
    pub trust_radius: f64,
}

/// What [`Refinement::refine`] did.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefineReport {
    /// Steps the fine net took.
    pub steps: usize,
    /// Whether the fine run converged within `max_steps`.
    pub converged: bool,
    /// Distance from the start to where the fine run ended (state units; NaN if it diverged,
    /// which JSON writes as `null`).
    pub moved: f64,
    /// Whether the fine run's end state was kept (finite and within the trust radius).
    pub kept: bool,
}

impl Refinement {
    /// Checks the values.
    ///
    /// # Errors
    /// [`SpError::InvalidConfig`] for no steps, a tolerance that is not positive and finite, or
    /// a trust radius that is not positive (it may be infinite: no trust region).
    pub fn validate(&self) -> Result<(), SpError> {
        let bad = |field, reason: &str| {
            Err(SpError::InvalidConfig {
                field,
                reason: reason.into(),
            })
        };
        if self.max_steps == 0 {
            return bad("refinement.max_steps", "needs at least one step");
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("refinement.tolerance", "must be positive and finite");
        }
        if self.trust_radius.is_nan() || self.trust_radius <= 0.0 {
            return bad("refinement.trust_radius", "must be positive");
        }
        Ok(())
    }

    /// Runs `fine` with parameters `p` from `x` (where the coarse net converged), updating `x`
    /// in place to the fine run's end state if it is finite and within the trust radius, and
    /// leaving it as it was otherwise. `start` is scratch of length X (the state kept for the
    /// fallback).
    ///
    /// # Panics
    /// If `p` or `x` do not fit `fine`, or `start.len() != x.len()`.
    #[track_caller]
    pub fn refine(
        &self,
        fine: &impl Dynamics,
        p: &[f64],
        x: &mut [f64],
        start: &mut [f64],
    ) -> RefineReport {
        self.refine_in(&mut fine.trial(p), x, start)
    }

    /// [`Refinement::refine`] on a prepared trial of the fine net (its parameters set, and a
    /// state box, bound or imposed components where the caller wants them: a robot's joint
    /// limits, say).
    ///
    /// # Panics
    /// If `x` does not fit the trial's net, or `start.len() != x.len()`.
    #[track_caller]
    pub fn refine_in(
        &self,
        trial: &mut Trial<'_>,
        x: &mut [f64],
        start: &mut [f64],
    ) -> RefineReport {
        start.copy_from_slice(x);
        let run = trial.run(x, self.max_steps, self.tolerance);
        self.keep_or_restore(x, start, run)
    }

    /// [`Refinement::refine_in`] with `after_step` applied after every step of the fine run
    /// ([`Trial::run_with`]: a projection onto a robot's constraints, say), so that the
    /// convergence test, the trust radius and [`RefineReport::moved`] see the state after it.
    ///
    /// # Panics
    /// As [`Refinement::refine_in`].
    #[track_caller]
    pub fn refine_with(
        &self,
        trial: &mut Trial<'_>,
        x: &mut [f64],
        start: &mut [f64],
        after_step: impl FnMut(&mut [f64]),
    ) -> RefineReport {
        start.copy_from_slice(x);
        let run = trial.run_with(x, self.max_steps, self.tolerance, after_step);
        self.keep_or_restore(x, start, run)
    }

    /// Keeps the fine run's end state `x` if it is finite and within the trust radius of
    /// `start`, else restores `start`.
    fn keep_or_restore(&self, x: &mut [f64], start: &[f64], run: RunReport) -> RefineReport {
        let moved = x
            .iter()
            .zip(start)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let kept = !run.diverged && moved <= self.trust_radius;
        if !kept {
            x.copy_from_slice(start);
        }
        RefineReport {
            steps: run.steps,
            converged: run.converged,
            moved: if run.diverged { f64::NAN } else { moved },
            kept,
        }
    }
}
