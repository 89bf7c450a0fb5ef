//! Synthesis of the state-prediction sequences (Sect. 2.2) and training (Eq. 3-4).

use std::ops::Range;

use elm_core::{Elm, HiddenLayer, InputScaling, NormalEquations, RidgeAccumulator};
use faer::{Mat, MatRef};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use rand_distr::StandardNormal;

use crate::dynamic::project_unit_blocks;
use crate::{DynamicElm, PerturbationConfig, PerturbationSpace, SpConfig, SpError, Variance};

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

/// A family of training sequences beyond the S standard ones of Sect. 2.2, with its own
/// number of sequences, its own K, its own row weight and its own points.
///
/// For every training sample n (parameters `p_n`, state `x_n`) and each sequence
/// s = 0..[`n_sequences`](SequenceFamily::n_sequences), [`sequence`](SequenceFamily::sequence)
/// writes the K points `x^(1), ..., x^(K)` (K = [`n_steps`](SequenceFamily::n_steps)). They
/// become K - 1 training rows: input `(p_n, x^(k))`, target `x^(k+1) - x^(k)`, k = 1..K-1,
/// each with weight [`weight`](SequenceFamily::weight) in the ridge sums
/// ([`elm_core::RidgeAccumulator::push_weighted`]). The points are used as written: a
/// family projects its own points if it needs to ([`SpConfig::unit_blocks`] applies to the
/// standard sequences only).
///
/// The trait is dyn-compatible: families are passed as `&[&dyn SequenceFamily]` to
/// [`train_families`] and [`synthesize_families`]. [`GaussianFamily`] is the standard
/// scheme with its own K, weight and variance.
pub trait SequenceFamily {
    /// Sequences per training sample (0 adds nothing).
    fn n_sequences(&self) -> usize;
    /// K, points per sequence (at least 2): K - 1 rows per sequence.
    fn n_steps(&self) -> usize;
    /// The weight of each of the family's rows in the ridge sums (finite, `>= 0`).
    fn weight(&self) -> f64;
    /// Checks the family against the data's P parameters and X state components before
    /// anything is drawn; the default accepts everything.
    fn validate(&self, n_params: usize, n_state: usize) -> Result<(), SpError> {
        let _ = (n_params, n_state);
        Ok(())
    }
    /// Writes the K points of sequence `s` of sample `n` (parameters `p`, state `x`) into
    /// `points` (length K X, point `x^(k)` at `points[(k - 1) X..k X]`, raw state units),
    /// drawing any randomness from `rng`.
    fn sequence(
        &self,
        n: usize,
        s: usize,
        p: &[f64],
        x: &[f64],
        rng: &mut dyn Rng,
        points: &mut [f64],
    );
}

/// The standard sequences as a [`SequenceFamily`] with their own S, K, weight and variance:
/// `x^(k) = x_n + (1 - k/K)^2 nu`, `nu_i = sigma_i z_i`, `z_i ~ N(0, 1)` drawn in component
/// order (X draws per sequence), then the unit blocks of every point renormalised.
///
/// E.g. a few wide sequences with a small weight teach the net to return from far starts
/// without pulling much on the accuracy near the samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianFamily {
    /// Sequences per training sample.
    pub n_sequences: usize,
    /// K, points per sequence (at least 2).
    pub n_steps: usize,
    /// Row weight in the ridge sums (finite, `>= 0`; the standard sequences have weight 1).
    pub weight: f64,
    /// Diagonal covariance of `nu`, raw state units.
    pub variance: Variance,
    /// State blocks renormalised to unit length in every point (default none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unit_blocks: Vec<Range<usize>>,
}

impl SequenceFamily for GaussianFamily {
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
        self.variance.validate("families.variance")?;
        self.variance.std_devs(n_state)?;
        check_unit_blocks(&self.unit_blocks, n_state)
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
        // nu is drawn into the first point ([`decay_onto`]).
        for (i, v) in points[..dim].iter_mut().enumerate() {
            let var = match &self.variance {
                Variance::Isotropic(v) => *v,
                Variance::PerComponent(v) => v[i],
            };
            let z: f64 = rng.sample(StandardNormal);
            *v = var.sqrt() * z;
        }
        decay_onto(x, points);
        for point in points.chunks_exact_mut(dim) {
            project_unit_blocks(&self.unit_blocks, point);
        }
    }
}

/// Writes the K points of a sequence that decays onto the sample `x` as the paper's Eq. 4,
/// `x^(k) = x + (1 - k/K)^2 nu` for k = 1..K (K = `points.len() / x.len()`, the last point `x`
/// itself), where `points` holds the offset `nu` in its first `x.len()` entries on entry. The
/// points are written from the last one back, so no work space is needed; a family's
/// [`SequenceFamily::sequence`] draws `nu` into the first point and calls it.
///
/// ```
/// let mut points = vec![0.0; 4 * 2];
/// points[..2].copy_from_slice(&[1.0, -2.0]); // nu
/// state_prediction::decay_onto(&[0.5, 0.5], &mut points);
/// assert_eq!(&points[..2], &[0.5 + 0.5625, 0.5 - 1.125]); // (1 - 1/4)^2 = 0.5625
/// assert_eq!(&points[6..], &[0.5, 0.5]);
/// ```
pub fn decay_onto(x: &[f64], points: &mut [f64]) {
    let dim = x.len();
    if dim == 0 {
        return;
    }
    let k_max = points.len() / dim;
    for k in (1..=k_max).rev() {
        let c = 1.0 - k as f64 / k_max as f64;
        let c = c * c;
        for i in 0..dim {
            let nu = points[i];
            points[(k - 1) * dim + i] = x[i] + c * nu;
        }
    }
}

/// The synthesised training set: inputs `(p_n, x^(k))`, targets `x^(k+1) - x^(k)` and row
/// weights.
///
/// Rows are ordered: first the S standard sequences (by sample n, then sequence s, then step
/// k = 1..K-1; weight 1), then each extra [`SequenceFamily`] in the order given (again by n,
/// s, k; the family's weight).
#[derive(Clone, Debug)]
pub struct SpDataset {
    /// Rows x (P + X): N S (K - 1) standard rows plus those of the families.
    pub inputs: Mat<f64>,
    /// Rows x X.
    pub targets: Mat<f64>,
    /// One weight per row (1 for the standard sequences).
    pub weights: Vec<f64>,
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

/// Unit blocks must be non-empty and lie within `0..n_state`.
pub(crate) fn check_unit_blocks(blocks: &[Range<usize>], n_state: usize) -> Result<(), SpError> {
    if let Some(b) = blocks.iter().find(|b| b.start >= b.end || b.end > n_state) {
        return Err(SpError::InvalidConfig {
            field: "unit_blocks",
            reason: format!("block {b:?} is empty or outside 0..{n_state}"),
        });
    }
    Ok(())
}

/// Checks the configuration, the data and every family before anything is drawn.
fn check_all(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    families: &[&dyn SequenceFamily],
) -> Result<(), SpError> {
    cfg.validate()?;
    check_data(params, states)?;
    let (p, x) = (params.ncols(), states.ncols());
    check_unit_blocks(&cfg.unit_blocks, x)?;
    check_families(p, x, families)
}

/// Checks each family's K, row weight and own validation against P and X.
fn check_families(p: usize, x: usize, families: &[&dyn SequenceFamily]) -> Result<(), SpError> {
    for f in families {
        if f.n_steps() < 2 {
            return Err(SpError::InvalidConfig {
                field: "families.n_steps",
                reason: format!("must be at least 2, got {}", f.n_steps()),
            });
        }
        let w = f.weight();
        if !(w.is_finite() && w >= 0.0) {
            return Err(SpError::InvalidConfig {
                field: "families.weight",
                reason: format!("must be finite and >= 0, got {w}"),
            });
        }
        f.validate(p, x)?;
    }
    Ok(())
}

/// Copies the rows of one sequence (points `x^(1..=K)`, K X values) into the data set.
fn write_rows(data: &mut SpDataset, row: &mut usize, p_n: &[f64], points: &[f64], weight: f64) {
    let (p, x) = (p_n.len(), data.targets.ncols());
    for pair in points.windows(2 * x).step_by(x) {
        let (now, next) = pair.split_at(x);
        for (i, v) in p_n.iter().enumerate() {
            data.inputs[(*row, i)] = *v;
        }
        for i in 0..x {
            data.inputs[(*row, p + i)] = now[i];
            data.targets[(*row, i)] = next[i] - now[i];
        }
        data.weights[*row] = weight;
        *row += 1;
    }
}

/// Synthesises the sequences of Sect. 2.2 for samples `(params_n, states_n)` (rows), with
/// perturbations from `sampler`, drawn sample by sample, sequence by sequence. Equals
/// [`synthesize_families`] without families.
pub fn synthesize<S: PerturbationSampler, R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    sampler: &S,
    rng: &mut R,
) -> Result<SpDataset, SpError> {
    synthesize_families(cfg, params, states, sampler, &[], rng)
}

/// Synthesises the S standard sequences of Sect. 2.2 (perturbations from `sampler`, points
/// projected onto [`SpConfig::unit_blocks`]) and then the sequences of each extra family.
///
/// Order of the random draws from `rng`: the standard perturbations sample by sample,
/// sequence by sequence (as in [`synthesize`]); then family 0 sample by sample, sequence by
/// sequence, then family 1, and so on. Adding a family therefore leaves the standard rows
/// unchanged. Memory: the inputs, targets and weights of all rows (no hidden activations).
pub fn synthesize_families<S: PerturbationSampler, R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    sampler: &S,
    families: &[&dyn SequenceFamily],
    rng: &mut R,
) -> Result<SpDataset, SpError> {
    check_all(cfg, params, states, families)?;
    Ok(write_sequences(
        Some((cfg, sampler)),
        params,
        states,
        families,
        rng,
    ))
}

/// The rows of `families` alone (no standard sequences), drawn as [`synthesize_families`]
/// draws them after the standard ones: what [`OpenFit::add`] accumulates.
///
/// # Errors
/// [`SpError::DimensionMismatch`] or an empty set ([`SpError::Elm`]) for bad data, a family's own
/// validation error, [`SpError::InvalidConfig`] for a family with K < 2 or a bad weight.
pub fn synthesize_family_rows<R: Rng + ?Sized>(
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    families: &[&dyn SequenceFamily],
    rng: &mut R,
) -> Result<SpDataset, SpError> {
    check_data(params, states)?;
    check_families(params.ncols(), states.ncols(), families)?;
    Ok(write_sequences(
        None::<(&SpConfig, &GaussianPerturbation)>,
        params,
        states,
        families,
        rng,
    ))
}

/// Writes the standard sequences of `standard` (if given) and then those of each family, in
/// the documented draw order; the inputs are checked.
fn write_sequences<S: PerturbationSampler, R: Rng + ?Sized>(
    standard: Option<(&SpConfig, &S)>,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    families: &[&dyn SequenceFamily],
    rng: &mut R,
) -> SpDataset {
    let (n, p, x) = (states.nrows(), params.ncols(), states.ncols());
    let k_max = standard.map_or(0, |(cfg, _)| cfg.n_steps);
    let rows = n * standard.map_or(0, |(cfg, _)| cfg.rows_per_sample())
        + families
            .iter()
            .map(|f| n * f.n_sequences() * (f.n_steps() - 1))
            .sum::<usize>();
    let mut data = SpDataset {
        inputs: Mat::<f64>::zeros(rows, p + x),
        targets: Mat::<f64>::zeros(rows, x),
        weights: vec![1.0; rows],
    };
    let longest = families.iter().map(|f| f.n_steps()).fold(k_max, usize::max);
    let mut points = vec![0.0; longest * x];
    let mut nu = vec![0.0; x];
    let mut p_n = vec![0.0; p];
    let mut x_n = vec![0.0; x];
    let load = |sample: usize, p_n: &mut [f64], x_n: &mut [f64]| {
        for (i, v) in p_n.iter_mut().enumerate() {
            *v = params[(sample, i)];
        }
        for (i, v) in x_n.iter_mut().enumerate() {
            *v = states[(sample, i)];
        }
    };
    let mut row = 0;
    if let Some((cfg, sampler)) = standard {
        // (1 - k/K)^2 for k = 0..=K.
        let decay: Vec<f64> = (0..=k_max)
            .map(|k| {
                let c = 1.0 - k as f64 / k_max as f64;
                c * c
            })
            .collect();
        for sample in 0..n {
            load(sample, &mut p_n, &mut x_n);
            for s in 0..cfg.n_sequences {
                sampler.sample(sample, s, &p_n, &x_n, rng, &mut nu);
                let pts = &mut points[..k_max * x];
                for (k, point) in (1..=k_max).zip(pts.chunks_exact_mut(x)) {
                    for i in 0..x {
                        point[i] = x_n[i] + decay[k] * nu[i];
                    }
                    project_unit_blocks(&cfg.unit_blocks, point);
                }
                write_rows(&mut data, &mut row, &p_n, pts, 1.0);
            }
        }
    }
    let mut rng_ref: &mut R = rng;
    let dyn_rng: &mut dyn Rng = &mut rng_ref;
    for family in families {
        let (k_f, w_f) = (family.n_steps(), family.weight());
        for sample in 0..n {
            load(sample, &mut p_n, &mut x_n);
            for s in 0..family.n_sequences() {
                let pts = &mut points[..k_f * x];
                family.sequence(sample, s, &p_n, &x_n, dyn_rng, pts);
                write_rows(&mut data, &mut row, &p_n, pts, w_f);
            }
        }
    }
    debug_assert_eq!(row, rows);
    data
}

/// Trains a dynamic ELM by state prediction with the Gaussian perturbations of `cfg`.
///
/// Order of the random draws from `rng`: the hidden layer, then all perturbations, then the
/// BIP targets (if `cfg.elm.bip` is set; BIP sees the synthesised inputs). The input scaling
/// is fitted to the unperturbed samples. Same seed, same bits, on any thread count. Equals
/// [`train_families`] without families.
pub fn train<R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    rng: &mut R,
) -> Result<DynamicElm, SpError> {
    train_families(cfg, params, states, &[], rng)
}

/// [`train`] with extra sequence families (own K, own row weight, own points) next to the S
/// standard sequences, fitted by the weighted ridge sums of
/// [`elm_core::RidgeAccumulator::push_weighted`].
///
/// Order of the random draws from `rng`:
/// 1. the hidden layer (`W_in` input by input, then `b`; see [`elm_core::ElmConfig`]);
/// 2. the standard perturbations, sample by sample, sequence by sequence (X normals each);
/// 3. family 0 for all samples (sample by sample, sequence by sequence: whatever
///    [`SequenceFamily::sequence`] draws), then family 1, ...;
/// 4. the BIP targets, if `cfg.elm.bip` is set (BIP sees all synthesised inputs,
///    unweighted).
///
/// Without families the bits equal those of [`train`] before families existed. The input
/// scaling is fitted to the unperturbed samples; [`SpConfig::unit_blocks`] are applied to
/// the standard points and added to the returned net. Memory: the synthesised inputs and
/// targets (rows x (P + 2 X)); the hidden activations are only formed block by block.
///
/// ```
/// use faer::Mat;
/// use rand::SeedableRng;
/// use state_prediction::{GaussianFamily, SpConfig, Variance, train_families};
///
/// // Attractor x*(p) = p / 2; three extra wide sequences (std 1, K = 10) per sample, each
/// // row weighted 0.05, next to the paper's S = 7 narrow ones.
/// let p = Mat::from_fn(101, 1, |i, _| -1.0 + i as f64 / 50.0);
/// let x = Mat::from_fn(101, 1, |i, _| 0.5 * p[(i, 0)]);
/// let cfg = SpConfig::paper().with_elm(elm_core::ElmConfig::cor_lab(100));
/// let wide = GaussianFamily {
///     n_sequences: 3,
///     n_steps: 10,
///     weight: 0.05,
///     variance: Variance::Isotropic(1.0),
///     unit_blocks: Vec::new(),
/// };
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
/// let net = train_families(&cfg, p.as_ref(), x.as_ref(), &[&wide], &mut rng)?;
///
/// let mut state = [1.3]; // far from x*(0.6) = 0.3
/// let report = net.run(&[0.6], &mut state, 20_000, 1e-10);
/// assert!(report.converged && !report.diverged);
/// assert!((state[0] - 0.3).abs() < 0.02, "{}", state[0]);
/// # Ok::<(), state_prediction::SpError>(())
/// ```
pub fn train_families<R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    families: &[&dyn SequenceFamily],
    rng: &mut R,
) -> Result<DynamicElm, SpError> {
    OpenFit::new(cfg, params, states, families, rng)?.net()
}

/// [`train_families`] for several settings of the families' row weights at once: one net per
/// entry of `weights` (`weights[i][f]` replaces family f's [`SequenceFamily::weight`]),
/// sharing the hidden layer, the synthesised sequences and the passes over the data.
///
/// The standard rows and each family's rows are accumulated once into their own normal
/// equations; each setting is then a weighted sum and a Cholesky solve
/// ([`elm_core::NormalEquations::weighted_sum`]). The row weight is the knob between
/// competing goals (e.g. a wide family's basin against the accuracy near the samples), so
/// scanning it costs a few solves instead of a training per value. Draw order as
/// [`train_families`]; the nets equal those of [`train_families`] with the same weights up
/// to rounding (the sums are grouped by family), and each net's bits do not depend on
/// which other settings are trained beside it.
///
/// # Errors
/// As [`train_families`]; [`SpError::InvalidConfig`] (`family_weights`) if a setting has the
/// wrong length or a weight that is not finite and `>= 0`.
///
/// ```
/// use faer::Mat;
/// use rand::SeedableRng;
/// use state_prediction::{GaussianFamily, SpConfig, Variance, train_family_weights};
///
/// let p = Mat::from_fn(51, 1, |i, _| -1.0 + i as f64 / 25.0);
/// let x = Mat::from_fn(51, 1, |i, _| 0.5 * p[(i, 0)]);
/// let cfg = SpConfig::paper().with_elm(elm_core::ElmConfig::cor_lab(60));
/// let wide = GaussianFamily {
///     n_sequences: 3,
///     n_steps: 10,
///     weight: 1.0, // replaced by each setting
///     variance: Variance::Isotropic(1.0),
///     unit_blocks: Vec::new(),
/// };
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
/// let nets = train_family_weights(
///     &cfg, p.as_ref(), x.as_ref(), &[&wide], &[vec![0.0], vec![0.05], vec![0.2]], &mut rng,
/// )?;
/// assert_eq!(nets.len(), 3);
/// # Ok::<(), state_prediction::SpError>(())
/// ```
pub fn train_family_weights<R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    families: &[&dyn SequenceFamily],
    weights: &[Vec<f64>],
    rng: &mut R,
) -> Result<Vec<DynamicElm>, SpError> {
    check_all(cfg, params, states, families)?;
    for setting in weights {
        if setting.len() != families.len() {
            return Err(SpError::InvalidConfig {
                field: "family_weights",
                reason: format!(
                    "each setting needs one weight per family ({}), got {}",
                    families.len(),
                    setting.len()
                ),
            });
        }
        if let Some(w) = setting.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
            return Err(SpError::InvalidConfig {
                field: "family_weights",
                reason: format!("must be finite and >= 0, got {w}"),
            });
        }
    }
    let (scaling, sampler) = default_sampler(cfg, params, states)?;
    let (hidden, data) = hidden_and_rows(cfg, params, states, scaling, &sampler, families, rng)?;
    // Row ranges: the standard rows, then each family's (see `SpDataset`).
    let n = states.nrows();
    let mut lengths = vec![n * cfg.rows_per_sample()];
    lengths.extend(
        families
            .iter()
            .map(|f| n * f.n_sequences() * (f.n_steps() - 1)),
    );
    let mut parts = Vec::with_capacity(lengths.len());
    let mut start = 0;
    for len in lengths {
        let part = (len > 0)
            .then(|| {
                let mut acc = RidgeAccumulator::new(&hidden, states.ncols());
                acc.push(
                    data.inputs.as_ref().subrows(start, len),
                    data.targets.as_ref().subrows(start, len),
                )?;
                acc.finish()
            })
            .transpose()?;
        parts.push(part);
        start += len;
    }
    weights
        .iter()
        .map(|setting| {
            let terms: Vec<_> = std::iter::once(1.0)
                .chain(setting.iter().copied())
                .zip(&parts)
                .filter_map(|(w, part)| part.as_ref().map(|p| (p, w)))
                .collect();
            let normal = elm_core::NormalEquations::weighted_sum(&terms)?;
            let elm = Elm::from_normal_equations(hidden.clone(), &normal, cfg.elm.ridge_alpha)?;
            dynamic_net(cfg, elm, params.ncols())
        })
        .collect()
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
    train_families_with_sampler(cfg, params, states, scaling, sampler, &[], rng)
}

/// [`train_families`] with a caller's scaling and perturbation sampler (same draw order).
pub fn train_families_with_sampler<S: PerturbationSampler, R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    scaling: InputScaling,
    sampler: &S,
    families: &[&dyn SequenceFamily],
    rng: &mut R,
) -> Result<DynamicElm, SpError> {
    check_all(cfg, params, states, families)?;
    let n_in = params.ncols() + states.ncols();
    if scaling.n_inputs() != n_in {
        return Err(SpError::DimensionMismatch {
            what: "input scaling dimensions (P + X)",
            expected: n_in,
            found: scaling.n_inputs(),
        });
    }
    OpenFit::with_sampler(cfg, params, states, scaling, sampler, families, rng)?.net()
}

/// The normal equations of `data`'s weighted rows on `hidden`.
fn accumulate(hidden: &HiddenLayer, data: &SpDataset) -> Result<NormalEquations, SpError> {
    let mut acc = RidgeAccumulator::new(hidden, data.targets.ncols());
    // Standard rows have weight 1: blocks of only such rows keep the unweighted bits.
    acc.push_weighted(data.inputs.as_ref(), data.targets.as_ref(), &data.weights)?;
    Ok(acc.finish()?)
}

/// A state-prediction fit kept open: its hidden layer and its normal equations, so that
/// sequences drawn *after* the net exists (from where the net's own runs end, say) can be
/// added, and the net solved again, at the cost of the new rows and one Cholesky solve
/// instead of a second training. [`OpenFit::new`] then [`OpenFit::net`] is
/// [`train_families`], bit for bit.
///
/// ```
/// use faer::Mat;
/// use rand::SeedableRng;
/// use state_prediction::{GaussianFamily, OpenFit, SpConfig, Variance, train_families};
///
/// let p = Mat::from_fn(51, 1, |i, _| -1.0 + i as f64 / 25.0);
/// let x = Mat::from_fn(51, 1, |i, _| 0.5 * p[(i, 0)]);
/// let cfg = SpConfig::paper().with_elm(elm_core::ElmConfig::cor_lab(60));
/// let rng = || rand_chacha::ChaCha8Rng::seed_from_u64(3);
/// let mut fit = OpenFit::new(&cfg, p.as_ref(), x.as_ref(), &[], &mut rng())?;
/// assert_eq!(fit.net()?, train_families(&cfg, p.as_ref(), x.as_ref(), &[], &mut rng())?);
///
/// // More sequences later: here wider ones, from the net's own draws onward.
/// let wide = GaussianFamily {
///     n_sequences: 2,
///     n_steps: 10,
///     weight: 0.3,
///     variance: Variance::Isotropic(0.2),
///     unit_blocks: Vec::new(),
/// };
/// fit.add(p.as_ref(), x.as_ref(), &[&wide], &mut rng())?;
/// let net = fit.net()?;
/// assert_eq!(net.n_state(), 1);
/// # Ok::<(), state_prediction::SpError>(())
/// ```
#[derive(Clone)]
pub struct OpenFit {
    cfg: SpConfig,
    n_params: usize,
    hidden: HiddenLayer,
    normal: NormalEquations,
}

impl std::fmt::Debug for OpenFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OpenFit")
            .field("n_params", &self.n_params)
            .field("n_hidden", &self.hidden.n_hidden())
            .field("rows", &self.normal.n_rows())
            .finish_non_exhaustive()
    }
}

impl OpenFit {
    /// Draws and accumulates what [`train_families`] does (same checks, same draw order).
    ///
    /// # Errors
    /// As [`train_families`].
    pub fn new<R: Rng + ?Sized>(
        cfg: &SpConfig,
        params: MatRef<'_, f64>,
        states: MatRef<'_, f64>,
        families: &[&dyn SequenceFamily],
        rng: &mut R,
    ) -> Result<Self, SpError> {
        check_all(cfg, params, states, families)?;
        let (scaling, sampler) = default_sampler(cfg, params, states)?;
        Self::with_sampler(cfg, params, states, scaling, &sampler, families, rng)
    }

    /// [`OpenFit::new`] with a caller's scaling and sampler (checked by the caller).
    fn with_sampler<S: PerturbationSampler, R: Rng + ?Sized>(
        cfg: &SpConfig,
        params: MatRef<'_, f64>,
        states: MatRef<'_, f64>,
        scaling: InputScaling,
        sampler: &S,
        families: &[&dyn SequenceFamily],
        rng: &mut R,
    ) -> Result<Self, SpError> {
        let (hidden, data) = hidden_and_rows(cfg, params, states, scaling, sampler, families, rng)?;
        let normal = accumulate(&hidden, &data)?;
        Ok(Self {
            cfg: cfg.clone(),
            n_params: params.ncols(),
            hidden,
            normal,
        })
    }

    /// Adds the rows of `families` on (`params`, `states`) (the same P and X as the fit;
    /// no standard sequences; the hidden layer stays as drawn, also with BIP).
    ///
    /// # Errors
    /// [`SpError::DimensionMismatch`] for data of another P or X than the fit, and the errors
    /// of [`synthesize_family_rows`].
    pub fn add<R: Rng + ?Sized>(
        &mut self,
        params: MatRef<'_, f64>,
        states: MatRef<'_, f64>,
        families: &[&dyn SequenceFamily],
        rng: &mut R,
    ) -> Result<(), SpError> {
        let n_state = self.hidden.n_inputs() - self.n_params;
        for (what, expected, found) in [
            (
                "parameters of the added rows (P)",
                self.n_params,
                params.ncols(),
            ),
            ("states of the added rows (X)", n_state, states.ncols()),
        ] {
            if expected != found {
                return Err(SpError::DimensionMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        let data = synthesize_family_rows(params, states, families, rng)?;
        if data.weights.is_empty() {
            return Ok(());
        }
        let added = accumulate(&self.hidden, &data)?;
        self.normal = NormalEquations::weighted_sum(&[(&self.normal, 1.0), (&added, 1.0)])?;
        Ok(())
    }

    /// The net of everything accumulated so far (one ridge solve, alpha of the config).
    ///
    /// # Errors
    /// A singular system or a non-finite solution ([`SpError`] from `elm-core`).
    pub fn net(&self) -> Result<DynamicElm, SpError> {
        let elm = Elm::from_normal_equations(
            self.hidden.clone(),
            &self.normal,
            self.cfg.elm.ridge_alpha,
        )?;
        dynamic_net(&self.cfg, elm, self.n_params)
    }
}

/// The input scaling fitted to the unperturbed samples and the Gaussian sampler of `cfg`.
fn default_sampler(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
) -> Result<(InputScaling, GaussianPerturbation), SpError> {
    let scaling = fit_scaling(params, states)?;
    let sampler = GaussianPerturbation::from_config(
        &cfg.perturbation,
        cfg.n_sequences,
        &scaling.scale()[params.ncols()..],
    )?;
    Ok((scaling, sampler))
}

/// The draws every trainer shares, in their documented order: the hidden layer, the
/// sequences (standard, then each family), then the BIP targets if `cfg.elm.bip` is set.
fn hidden_and_rows<S: PerturbationSampler, R: Rng + ?Sized>(
    cfg: &SpConfig,
    params: MatRef<'_, f64>,
    states: MatRef<'_, f64>,
    scaling: InputScaling,
    sampler: &S,
    families: &[&dyn SequenceFamily],
    rng: &mut R,
) -> Result<(HiddenLayer, SpDataset), SpError> {
    let mut hidden = HiddenLayer::random(&cfg.elm, scaling, rng)?;
    let data = synthesize_families(cfg, params, states, sampler, families, rng)?;
    if let Some(bip) = &cfg.elm.bip {
        hidden.apply_bip(bip, data.inputs.as_ref(), rng)?;
    }
    Ok((hidden, data))
}

/// The dynamic ELM of a fitted ELM, with the unit blocks of `cfg`.
fn dynamic_net(cfg: &SpConfig, elm: Elm, n_params: usize) -> Result<DynamicElm, SpError> {
    let mut net = DynamicElm::new(elm, n_params, cfg.dt)?;
    for b in &cfg.unit_blocks {
        net = net.with_unit_block(b.clone())?;
    }
    Ok(net)
}
