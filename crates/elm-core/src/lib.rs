//! `elm-core`: extreme learning machines (ELMs) with a random Fermi hidden layer and a ridge
//! readout solved by Cholesky on the normal equations.
//!
//! An ELM maps an input `u` (length I) through R hidden neurons
//! `h_j = f(a_j (W_in u')_j + b_j)`, `f(x) = 1 / (1 + e^(-x))`, to a linear readout
//! `y = W_out h` (Eq. 1 of Reinhart & Steil's tool-use paper). `u'` is `u` scaled per
//! dimension to [-1, 1] ([`InputScaling`], stored in the model). `W_in`, `a`, `b` are drawn
//! from a caller's seeded generator ([`HiddenLayer::random`]) and optionally adapted by batch
//! intrinsic plasticity ([`BipConfig`]); `W_out = (H^T H + alpha I)^-1 H^T Y` (Eq. 3) is
//! accumulated over fixed-size row blocks ([`RidgeAccumulator`]), in parallel and with bits
//! independent of the thread count, so memory stays O(R^2 + R O) for any number of rows.
//! Rows can carry weights (`sum_r w_r h_r h_r^T`, [`RidgeAccumulator::push_weighted`]) and
//! each input its own weight scale ([`ElmConfig::input_weight_scales`]).
//!
//! What it deliberately ignores: anything about robots, tools, joints or the paper's
//! experiments (those live in `state-prediction` and `hysteresis-experiments`), output
//! scaling (the ridge solution is linear in the targets), other activation functions, and
//! `f32`.
//!
//! ```
//! use elm_core::{Elm, ElmConfig};
//! use faer::Mat;
//! use rand::SeedableRng;
//!
//! // Learn y = sin(3 u) on [-1, 1].
//! let x = Mat::from_fn(400, 1, |i, _| -1.0 + 2.0 * i as f64 / 399.0);
//! let y = Mat::from_fn(400, 1, |i, _| (3.0 * x[(i, 0)]).sin());
//! let cfg = ElmConfig::cor_lab(100).with_ridge_alpha(1e-10);
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
//! let elm = Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng)?;
//!
//! let mut scratch = elm.scratch();
//! let mut out = [0.0];
//! elm.predict_into(&[0.3], &mut out, &mut scratch);
//! assert!((out[0] - 0.9_f64.sin()).abs() < 1e-3);
//! # Ok::<(), elm_core::ElmError>(())
//! ```
//!
//! # Features
//! No optional features. serde (with serde_json's exact float parsing) is always on: model
//! files ([`Elm::save`], [`Elm::load`]) are part of the API.
//!
//! # Determinism
//! Every random draw comes from the `rng` argument (use `rand_chacha::ChaCha8Rng`). All faer
//! calls use `Par::Seq` inside a block; parallelism is over blocks with a fixed reduction tree,
//! so a fit gives the same bits on any number of rayon threads. The element-wise kernels
//! (pre-activations, Fermi function, single-sample readout) compute every value by one fixed
//! sequence of IEEE operations, fused multiply-adds included, whichever instruction set runs
//! them (AVX2 + FMA registers, chosen at run time; arrays elsewhere; a CPU without FMA
//! computes `f64::mul_add` in software): the same bits on every machine.
//!
//! # Performance
//! Single-sample prediction ([`Elm::predict_into`], [`Elm::predict_with_partial_into`]) does
//! not allocate and runs in one software-pipelined sweep over the neurons (about 1.9 us for
//! R = 500, 6 state inputs, 6 outputs on a 3 GHz AMD Zen 1 core; `docs/PERFORMANCE.md`).
//! Training costs one lower-triangular product `[H Y]^T [H Y]` per block of rows (H^T H and
//! H^T Y in one call), a vectorised hidden layer, and an R x R Cholesky.

mod activation;
mod config;
mod error;
mod forward;
mod hidden;
pub mod io;
mod model;
mod ridge;
mod scaling;
mod simd4;

pub use activation::{exp_fast, fermi, fermi_in_place, fermi_with_offset_in_place};
pub use config::{BipConfig, ElmConfig};
pub use error::ElmError;
pub use hidden::HiddenLayer;
pub use io::ElmRecord;
pub use model::{Elm, ElmScratch, PartialInput};
pub use ridge::{DEFAULT_BLOCK_ROWS, NormalEquations, RidgeAccumulator};
pub use scaling::InputScaling;
