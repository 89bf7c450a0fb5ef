//! Synthesis of the state-prediction sequences (Sect. 2.2) and training (Eq. 3-4).

use elm_core::{Elm, HiddenLayer, InputScaling, RidgeAccumulator};
use faer::{Mat, MatRef};
use rand::{Rng, RngExt};

use rand_distr::StandardNormal;

use crate::{DynamicElm, PerturbationConfig, PerturbationSpace, SpConfig, SpError};

/// Draws the perturbation `nu^s` of sequence `s` for training sample `n`.
///
/// Implement it for perturbation schemes the configuration cannot express; the Gaussian
/// scheme of the paper (and its mixture variants) is [`GaussianPerturbation`].
pub trait PerturbationSampler {
    /// Writes `nu` (length X, raw state units) for sample `n` (parameters `p`, state `x`)
    /// and sequence `s`, drawing from `rng`.
    fn sample<R: Rng + ?Sized>(
        &self,
        n: usize,
        s: usize,
        p: &[f64],
        x: &[f64],
        rng: &mut R,
        nu: &mut [f64],
    );
}

/// Independent Gaussian components, `nu_i = sigma_i z_i` with `z_i ~ N(0, 1)`, drawn in
/// component order; the last `n_wide` of the S sequences use the wide deviations instead.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussianPerturbation {
    /// Standard deviations per state component, raw units.
    pub std_devs: Vec<f64>,
    /// Standard deviations of the wide component, raw units (empty if none).
    pub wide_std_devs: Vec<f64>,
    /// Sequences `s >= first_wide` use `wide_std_devs`.
    pub first_wide: usize,
}

impl GaussianPerturbation {
    /// The sampler described by `cfg` for S = `n_sequences` sequences; `state_scale` holds the
    /// ELM input scaling factors of the state components (used for
    /// [`PerturbationSpace::Normalised`]).
    pub fn from_config(
        cfg: &PerturbationConfig,
        n_sequences: usize,
        state_scale: &[f64],
    ) -> Result<Self, SpError> {
        let n_state = state_scale.len();
        let to_raw = |mut sd: Vec<f64>| {
            if cfg.space == PerturbationSpace::Normalised {
                for (v, s) in sd.iter_mut().zip(state_scale) {
                    *v /= s.abs();
                }
            }
            sd
        };
        let std_devs = to_raw(cfg.variance.std_devs(n_state)?);
        let (wide_std_devs, first_wide) = match &cfg.wide {
            Some(w) => (
                to_raw(w.variance.std_devs(n_state)?),
                n_sequences - w.n_sequences.min(n_sequences),
            ),
            None => (Vec::new(), n_sequences),
        };
        Ok(Self {
            std_devs,
            wide_std_devs,
            first_wide,
        })
    }
}

impl PerturbationSampler for GaussianPerturbation {
    fn sample<R: Rng + ?Sized>(
        &self,
        _n: usize,
        s: usize,
        _p: &[f64],
        _x: &[f64],
        rng: &mut R,
        nu: &mut [f64],
    ) {
        let sd = if s >= self.first_wide {
            &self.wide_std_devs
        } else {
            &self.std_devs
        };
        for (v, sigma) in nu.iter_mut().zip(sd) {
            let z: f64 = rng.sample(StandardNormal);
            *v = sigma * z;
        }
    }
}

/// The synthesised training set: inputs `(p_n, x^(k))` and targets `x^(k+1) - x^(k)`.
///
/// Rows are ordered by sample n, then sequence s, then step k = 1..K-1.
#[derive(Clone, Debug)]
pub struct SpDataset {
    /// N S (K - 1) x (P + X).
    pub inputs: Mat<f64>,
    /// N S (K - 1) x X.
    pub targets: Mat<f64>,
}

/// Checks the shapes of a training set of parameters and states.
fn check_data(params: MatRef<'_, f64>, states: MatRef<'_, f64>) -> Result<(), SpError> {
    if params.nrows() != states.nrows() {
        return Err(SpError::DimensionMismatch {
            what: "parameter rows (must equal state rows)",
            expected: states.nrows(),
            found: params.nrows(),
        });
    }
    if states.ncols() == 0 {
        return Err(SpError::DimensionMismatch {
            what: "state columns (must be >= 1)",
            expected: 1,
            found: 0,
        });
    }
    if states.nrows() == 0 {
        return Err(elm_core::ElmError::EmptyTrainingSet.into());
    }
    Ok(())
}

/// The input scaling fitted to the unperturbed samples `[params | states]`.
pub fn fit_scaling(
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
) -> Result<InputScaling, SpError> {
    check_data(params, states)?;
    let p = params.ncols();
    let joined = Mat::from_fn(states.nrows(), p + states.ncols(), |i, j| {
        if j < p {
            params[(i, j)]
        } else {
            states[(i, j - p)]
        }
    });
    Ok(InputScaling::fit(joined.as_ref())?)
}

/// Synthesises the sequences of Sect. 2.2 for samples `(params_n, states_n)` (rows), with
/// perturbations from `sampler`, drawn sample by sample, sequence by sequence.
pub fn synthesize<S: PerturbationSampler, R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    sampler: &S,
    rng: &mut R,
) -> Result<SpDataset, SpError> {
    cfg.validate()?;
    check_data(params, states)?;
    let (n, p, x) = (states.nrows(), params.ncols(), states.ncols());
    let k_max = cfg.n_steps;
    let rows = n * cfg.rows_per_sample();
    let mut inputs = Mat::<f64>::zeros(rows, p + x);
    let mut targets = Mat::<f64>::zeros(rows, x);
    let mut nu = vec![0.0; x];
    let mut p_n = vec![0.0; p];
    let mut x_n = vec![0.0; x];
    // (1 - k/K)^2 for k = 0..=K.
    let decay: Vec<f64> = (0..=k_max)
        .map(|k| {
            let c = 1.0 - k as f64 / k_max as f64;
            c * c
        })
        .collect();
    let mut row = 0;
    for sample in 0..n {
        for (i, v) in p_n.iter_mut().enumerate() {
            *v = params[(sample, i)];
        }
        for (i, v) in x_n.iter_mut().enumerate() {
            *v = states[(sample, i)];
        }
        for s in 0..cfg.n_sequences {
            sampler.sample(sample, s, &p_n, &x_n, rng, &mut nu);
            for k in 1..k_max {
                for i in 0..p {
                    inputs[(row, i)] = p_n[i];
                }
                for i in 0..x {
                    let now = x_n[i] + decay[k] * nu[i];
                    let next = x_n[i] + decay[k + 1] * nu[i];
                    inputs[(row, p + i)] = now;
                    targets[(row, i)] = next - now;
                }
                row += 1;
            }
        }
    }
    Ok(SpDataset { inputs, targets })
}

/// Trains a dynamic ELM by state prediction with the Gaussian perturbations of `cfg`.
///
/// Order of the random draws from `rng`: the hidden layer, then all perturbations, then the
/// BIP targets (if `cfg.elm.bip` is set; BIP sees the synthesised inputs). The input scaling
/// is fitted to the unperturbed samples. Same seed, same bits, on any thread count.
pub fn train<R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    rng: &mut R,
) -> Result<DynamicElm, SpError> {
    cfg.validate()?;
    let scaling = fit_scaling(params, states)?;
    let sampler = GaussianPerturbation::from_config(
        &cfg.perturbation,
        cfg.n_sequences,
        &scaling.scale()[params.ncols()..],
    )?;
    train_with_sampler(cfg, params, states, scaling, &sampler, rng)
}

/// [`train`] with a caller's scaling and perturbation sampler.
pub fn train_with_sampler<S: PerturbationSampler, R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    scaling: InputScaling,
    sampler: &S,
    rng: &mut R,
) -> Result<DynamicElm, SpError> {
    cfg.validate()?;
    check_data(params, states)?;
    let n_in = params.ncols() + states.ncols();
    if scaling.n_inputs() != n_in {
        return Err(SpError::DimensionMismatch {
            what: "input scaling dimensions (P + X)",
            expected: n_in,
            found: scaling.n_inputs(),
        });
    }
    let mut hidden = HiddenLayer::random(&cfg.elm, scaling, rng)?;
    let data = synthesize(cfg, params, states, sampler, rng)?;
    if let Some(bip) = &cfg.elm.bip {
        hidden.apply_bip(bip, data.inputs.as_ref(), rng)?;
    }
    let mut acc = RidgeAccumulator::new(&hidden, states.ncols());
    acc.push(data.inputs.as_ref(), data.targets.as_ref())?;
    let normal = acc.finish()?;
    let elm = Elm::from_normal_equations(hidden, &normal, cfg.elm.ridge_alpha)?;
    DynamicElm::new(elm, params.ncols(), cfg.dt)
}
