//! `state-prediction`: programming attractor dynamics into extreme learning machines by state
//! prediction (Sect. 2.2 of Reinhart & Steil's tool-use paper, Eq. 2-4, 7-8).
//!
//! Given samples `(p_n, x_n)` (parameters and a desired state), [`train`] synthesises S
//! perturbed sequences per sample that decay onto `x_n`, and fits an ELM (from `elm-core`)
//! to predict each sequence's next increment. Run as `x <- x + dt y(p, x)` (Eq. 2,
//! [`DynamicElm`]), the network then has the samples as fixpoint attractors; which one it
//! reaches depends on where it starts (multi-stability). A [`Cascade`] chains two such nets,
//! the second parametrised by the first's state (Eq. 7-8).
//!
//! What it deliberately ignores: what the vectors mean. States are plain `f64` vectors, not
//! joint angles or poses; robot and tool knowledge lives in other crates. Only a generic
//! projection (renormalising a block of the state to unit length) and imposed components
//! are offered.
//!
//! Beyond the paper (all optional, off by default): [`train_families`] adds further
//! [`SequenceFamily`]s of training sequences (own K, own row weight, own points, e.g. a few
//! wide [`GaussianFamily`] sequences with a small weight to widen the basins), fitted with
//! weighted ridge sums; [`SpConfig::unit_blocks`] renormalises blocks of every synthesised
//! point (and of the net's state); [`RunReport::diverged`] flags runs whose state became
//! non-finite or left a bound ([`Trial::set_state_bound`]); a [`Committee`] runs M nets as one
//! closed loop on the mean of their velocities, through the same [`Trial`] (any [`Dynamics`]).
//! A [`Refinement`] lets a second, fine net settle from where a coarse net converged, within a
//! trust radius (coarse-to-fine: the coarse net's basins, the fine net's accuracy).
//!
//! **Target convention**: targets are the increments `x^(k+1) - x^(k)` of Eq. 4, *not*
//! divided by `dt`. Eq. 2 then moves by `dt` times a training increment per step: `dt = 1`
//! replays the sequences, smaller `dt` integrates the learned field more finely (and more
//! slowly). Dividing the targets by `dt` would be the same as running with `dt = 1`.
//!
//! ```
//! use faer::Mat;
//! use rand::SeedableRng;
//! use state_prediction::{SpConfig, train};
//!
//! // One parameter p in [-1, 1], one state component whose attractor is x*(p) = p / 2.
//! let p = Mat::from_fn(101, 1, |i, _| -1.0 + i as f64 / 50.0);
//! let x = Mat::from_fn(101, 1, |i, _| 0.5 * p[(i, 0)]);
//! let cfg = SpConfig::paper().with_elm(elm_core::ElmConfig::paper().with_n_hidden(100));
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
//! let net = train(&cfg, p.as_ref(), x.as_ref(), &mut rng)?;
//!
//! let mut state = [0.3 + 0.02]; // perturbed start near x*(0.6) = 0.3
//! let report = net.run(&[0.6], &mut state, 5_000, 1e-10);
//! assert!(report.converged);
//! assert!((state[0] - 0.3).abs() < 5e-3);
//! # Ok::<(), state_prediction::SpError>(())
//! ```
//!
//! # Features
//! No optional features; serde is always on (configs and model files).

mod approach;
mod cascade;
mod committee;
mod config;
mod dynamic;
mod error;
pub mod io;
mod refine;
mod synth;

pub use approach::ApproachFamily;
pub use cascade::{Cascade, CascadeReport, Identity, ParamMap};
pub use committee::Committee;
pub use config::{PerturbationConfig, PerturbationSpace, SpConfig, Variance, WideMixture};
pub use dynamic::{DynamicElm, Dynamics, RunReport, StepScratch, Trial, project_unit_blocks};
pub use error::SpError;
pub use refine::{RefineReport, Refinement};
pub use synth::{
    GaussianFamily, GaussianPerturbation, OpenFit, PerturbationSampler, SequenceFamily, SpDataset,
    decay_onto, fit_scaling, synthesize, synthesize_families, synthesize_family_rows, train,
    train_families, train_families_with_sampler, train_family_weights, train_with_sampler,
};
