//! A committee of dynamic ELMs: M nets with the same parameters and states run as one closed
//! loop whose velocity is the mean of theirs, `x^(k+1) = x^k + dt (1/M) sum_m y_m(p, x^k)`
//! (Eq. 2 with the mean of the M outputs). Nets trained from the same data with different
//! seeds share the fixpoints the data put there and disagree on the spurious ones, which the
//! mean weakens. A committee's [`Trial`] is the one type every protocol runs, so anything that
//! takes a [`Dynamics`] takes a committee; with one net it gives that net's bits.

use crate::{DynamicElm, Dynamics, SpError, Trial};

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

    /// A trial with parameters `p`: a [`Trial`] whose steps move by the mean of the nets'
    /// velocities (each net's parameter part computed once, as [`DynamicElm::trial`]).
    ///
    /// # Panics
    /// If `p.len() != P`.
    #[track_caller]
    pub fn trial(&self, p: &[f64]) -> Trial<'_> {
        Trial::of(&self.nets[0], &self.nets[1..], p)
    }
}

impl From<DynamicElm> for Committee {
    /// The committee of one net, which steps with the net's own bits.
    fn from(net: DynamicElm) -> Self {
        Self { nets: vec![net] }
    }
}

impl Dynamics for Committee {
    fn n_params(&self) -> usize {
        Committee::n_params(self)
    }
    fn n_state(&self) -> usize {
        Committee::n_state(self)
    }
    #[track_caller]
    fn trial(&self, p: &[f64]) -> Trial<'_> {
        Committee::trial(self, p)
    }
}
