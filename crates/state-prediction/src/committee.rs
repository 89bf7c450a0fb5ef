//! A committee of dynamic ELMs: M nets with the same parameters and states run as one closed
//! loop whose velocity is the mean of theirs, `x^(k+1) = x^k + dt (1/M) sum_m y_m(p, x^k)`
//! (Eq. 2 with the mean of the M outputs). Nets trained from the same data with different
//! seeds share the fixpoints the data put there and disagree on the spurious ones, which the
//! mean weakens.

use elm_core::{ElmScratch, PartialInput};

use crate::{DynamicElm, SpError};

/// M dynamic ELMs run as one (module docs).
///
/// ```
/// use state_prediction::{Committee, DynamicElm};
/// # fn net(seed: u64) -> DynamicElm {
/// #     use state_prediction::{SpConfig, train};
/// #     let mut cfg = SpConfig::paper();
/// #     cfg.elm = cfg.elm.with_n_hidden(20);
/// #     let p = faer::Mat::from_fn(30, 1, |i, _| i as f64 / 30.0);
/// #     let x = faer::Mat::from_fn(30, 1, |i, _| (i as f64 / 30.0).sin());
/// #     let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(seed);
/// #     train(&cfg, p.as_ref(), x.as_ref(), &mut rng).unwrap()
/// # }
/// let committee = Committee::new(vec![net(1), net(2), net(3)])?;
/// let mut trial = committee.trial(&[0.5]);
/// let mut x = [0.0];
/// for _ in 0..200 {
///     trial.step(&mut x);
/// }
/// assert!(x[0].is_finite());
/// # Ok::<(), state_prediction::SpError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Committee {
    nets: Vec<DynamicElm>,
}

impl Committee {
    /// The committee of `nets`.
    ///
    /// # Errors
    /// [`SpError::InvalidConfig`] for no net, or nets that differ in their dt or unit blocks;
    /// [`SpError::DimensionMismatch`] for nets that differ in P or X.
    pub fn new(nets: Vec<DynamicElm>) -> Result<Self, SpError> {
        let Some(first) = nets.first() else {
            return Err(SpError::InvalidConfig {
                field: "committee",
                reason: "needs at least one net".into(),
            });
        };
        for net in &nets[1..] {
            for (what, expected, found) in [
                (
                    "committee: parameters (P)",
                    first.n_params(),
                    net.n_params(),
                ),
                ("committee: states (X)", first.n_state(), net.n_state()),
            ] {
                if expected != found {
                    return Err(SpError::DimensionMismatch {
                        what,
                        expected,
                        found,
                    });
                }
            }
            if net.dt() != first.dt() || net.unit_blocks() != first.unit_blocks() {
                return Err(SpError::InvalidConfig {
                    field: "committee",
                    reason: "the nets differ in dt or in their unit blocks".into(),
                });
            }
        }
        Ok(Self { nets })
    }

    /// The nets.
    pub fn nets(&self) -> &[DynamicElm] {
        &self.nets
    }

    /// P, the parameter size.
    pub fn n_params(&self) -> usize {
        self.nets[0].n_params()
    }

    /// X, the state size.
    pub fn n_state(&self) -> usize {
        self.nets[0].n_state()
    }

    /// A trial with parameters `p` (each net's parameter part computed once, as
    /// [`DynamicElm::trial`]).
    ///
    /// # Panics
    /// If `p.len() != P`.
    #[track_caller]
    pub fn trial(&self, p: &[f64]) -> CommitteeTrial<'_> {
        assert_eq!(p.len(), self.n_params(), "trial: parameter length");
        CommitteeTrial {
            committee: self,
            partials: self.nets.iter().map(|n| n.elm.partial_input(p)).collect(),
            scratch: self.nets.iter().map(|n| n.elm.scratch()).collect(),
            velocity: vec![0.0; self.n_state()],
            sum: vec![0.0; self.n_state()],
            previous: vec![0.0; self.n_state()],
            imposed: Vec::new(),
        }
    }
}

/// A run of a [`Committee`] with fixed (or reset) parameters; allocation-free steps.
#[derive(Clone, Debug)]
pub struct CommitteeTrial<'a> {
    committee: &'a Committee,
    partials: Vec<PartialInput>,
    scratch: Vec<ElmScratch>,
    velocity: Vec<f64>,
    sum: Vec<f64>,
    previous: Vec<f64>,
    imposed: Vec<(usize, f64)>,
}

impl CommitteeTrial<'_> {
    /// New parameters (a time-dependent `p^k`).
    ///
    /// # Panics
    /// If `p.len() != P`.
    #[track_caller]
    pub fn set_params(&mut self, p: &[f64]) {
        assert_eq!(
            p.len(),
            self.committee.n_params(),
            "set_params: parameter length"
        );
        for (net, partial) in self.committee.nets.iter().zip(&mut self.partials) {
            net.elm.partial_input_into(p, partial);
        }
    }

    /// Imposes `x[index] = value` after every step; imposing an index again replaces its
    /// value.
    ///
    /// # Panics
    /// If `index >= X`.
    #[track_caller]
    pub fn impose(&mut self, index: usize, value: f64) {
        assert!(
            index < self.committee.n_state(),
            "impose: index out of range"
        );
        match self.imposed.iter_mut().find(|(i, _)| *i == index) {
            Some(slot) => slot.1 = value,
            None => self.imposed.push((index, value)),
        }
    }

    /// One step: `x += dt` times the mean of the nets' velocities, then the unit-block
    /// projection, then the imposed components. Returns the Euclidean norm of the change of
    /// `x`. With one net, the same bits as [`Trial::step`](crate::Trial::step).
    ///
    /// # Panics
    /// If `x.len() != X`.
    #[track_caller]
    pub fn step(&mut self, x: &mut [f64]) -> f64 {
        let c = self.committee;
        assert_eq!(x.len(), c.n_state(), "step: state length");
        self.previous.copy_from_slice(x);
        // The first net's velocity is the sum's start, so one net gives its own bits.
        let nets = c.nets.iter().zip(&self.partials).zip(&mut self.scratch);
        for (m, ((net, partial), scratch)) in nets.enumerate() {
            if m == 0 {
                net.elm
                    .predict_with_partial_into(partial, x, &mut self.sum, scratch);
            } else {
                net.elm
                    .predict_with_partial_into(partial, x, &mut self.velocity, scratch);
                for (s, v) in self.sum.iter_mut().zip(&self.velocity) {
                    *s += v;
                }
            }
        }
        let first = &c.nets[0];
        let m = c.nets.len() as f64;
        for (xi, s) in x.iter_mut().zip(&self.sum) {
            *xi += first.dt * (s / m);
        }
        first.project(x);
        for &(i, v) in &self.imposed {
            x[i] = v;
        }
        x.iter()
            .zip(&self.previous)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    }
}
