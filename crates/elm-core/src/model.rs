//! The trained ELM: hidden layer plus ridge readout (Eq. 1 and Eq. 3).

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use rand::Rng;

use crate::activation::{Kernel, dispatch};
use crate::forward::Forward;
use crate::{ElmConfig, ElmError, HiddenLayer, InputScaling, NormalEquations, RidgeAccumulator};

/// A trained extreme learning machine, `y(u) = W_out f(a (W_in u') + b)` (Eq. 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Elm {
    pub(crate) hidden: HiddenLayer,
    /// `W_out^T`, R x O, column-major: column o is row o of `W_out`.
    pub(crate) w_out_t: Vec<f64>,
    pub(crate) n_outputs: usize,
}

/// Work space for [`Elm::predict_into`]; create it once with [`Elm::scratch`].
#[derive(Clone, Debug)]
pub struct ElmScratch {
    hidden: Vec<f64>,
}

/// The part of the pre-activations contributed by the first `n_fixed` inputs and the bias.
///
/// In a dynamic ELM the input is `u = (p, x)`; the contribution of the parameters `p` to
/// `a_j (W_in u')_j + b_j` is constant during a trial. Compute it once with
/// [`Elm::partial_input`] and feed only `x` to [`Elm::predict_with_partial_into`].
#[derive(Clone, Debug, PartialEq)]
pub struct PartialInput {
    n_fixed: usize,
    preactivation: Vec<f64>,
}

impl PartialInput {
    /// Number of leading inputs already accounted for.
    pub fn n_fixed(&self) -> usize {
        self.n_fixed
    }

    /// The partial pre-activations (length R).
    pub fn preactivation(&self) -> &[f64] {
        &self.preactivation
    }
}

impl Elm {
    /// Fits an ELM in one call: the input scaling is fitted to `inputs` (rows are samples,
    /// raw units), the hidden layer drawn from `rng` (and adapted by BIP if configured), and
    /// the readout solved from the normal equations accumulated over blocks (Eq. 3).
    pub fn fit(
        cfg: &ElmConfig,
        inputs: MatRef<'_, f64>,
        targets: MatRef<'_, f64>,
        rng: &mut (impl Rng + ?Sized),
    ) -> Result<Self, ElmError> {
        cfg.validate()?;
        if inputs.nrows() == 0 {
            return Err(ElmError::EmptyTrainingSet);
        }
        if targets.nrows() != inputs.nrows() {
            return Err(ElmError::DimensionMismatch {
                what: "target rows (must equal input rows)",
                expected: inputs.nrows(),
                found: targets.nrows(),
            });
        }
        let scaling = InputScaling::fit(inputs)?;
        let mut hidden = HiddenLayer::random(cfg, scaling, rng)?;
        if let Some(bip) = &cfg.bip {
            hidden.apply_bip(bip, inputs, rng)?;
        }
        let mut acc = RidgeAccumulator::new(&hidden, targets.ncols());
        acc.push(inputs, targets)?;
        let normal = acc.finish()?;
        Self::from_normal_equations(hidden, &normal, cfg.ridge_alpha)
    }

    /// Fits the readout of a given hidden layer from row blocks produced by `blocks`
    /// (each `(inputs, targets)`, rows are samples). Memory is O(R^2 + R O) plus a few blocks;
    /// the bits equal those of [`Elm::fit`] on the concatenated rows with the same layer.
    pub fn fit_blocks<I>(
        hidden: HiddenLayer,
        n_outputs: usize,
        alpha: f64,
        blocks: I,
    ) -> Result<Self, ElmError>
    where
        I: IntoIterator<Item = (Mat<f64>, Mat<f64>)>,
    {
        let mut acc = RidgeAccumulator::new(&hidden, n_outputs);
        for (x, y) in blocks {
            acc.push(x.as_ref(), y.as_ref())?;
        }
        let normal = acc.finish()?;
        Self::from_normal_equations(hidden, &normal, alpha)
    }

    /// Solves Eq. 3 for accumulated normal equations and assembles the model.
    pub fn from_normal_equations(
        hidden: HiddenLayer,
        normal: &NormalEquations,
        alpha: f64,
    ) -> Result<Self, ElmError> {
        if normal.gram_lower().nrows() != hidden.n_hidden() {
            return Err(ElmError::DimensionMismatch {
                what: "normal equations size (R)",
                expected: hidden.n_hidden(),
                found: normal.gram_lower().nrows(),
            });
        }
        let w = normal.solve(alpha)?;
        Self::from_parts(hidden, w.as_ref())
    }

    /// Assembles a model from a hidden layer and `W_out^T` (R x O).
    pub fn from_parts(hidden: HiddenLayer, w_out_t: MatRef<'_, f64>) -> Result<Self, ElmError> {
        if w_out_t.nrows() != hidden.n_hidden() {
            return Err(ElmError::DimensionMismatch {
                what: "output weight rows (R)",
                expected: hidden.n_hidden(),
                found: w_out_t.nrows(),
            });
        }
        let n_outputs = w_out_t.ncols();
        if n_outputs == 0 {
            return Err(ElmError::DimensionMismatch {
                what: "number of outputs (must be >= 1)",
                expected: 1,
                found: 0,
            });
        }
        let mut flat = Vec::with_capacity(w_out_t.nrows() * n_outputs);
        for o in 0..n_outputs {
            for j in 0..w_out_t.nrows() {
                let v = w_out_t[(j, o)];
                if !v.is_finite() {
                    return Err(ElmError::NonFinite {
                        what: "output weights",
                        row: o,
                        col: j,
                    });
                }
                flat.push(v);
            }
        }
        Ok(Self {
            hidden,
            w_out_t: flat,
            n_outputs,
        })
    }

    /// The hidden layer.
    pub fn hidden(&self) -> &HiddenLayer {
        &self.hidden
    }

    /// I, the number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.hidden.n_inputs()
    }

    /// R, the number of hidden neurons.
    pub fn n_hidden(&self) -> usize {
        self.hidden.n_hidden()
    }

    /// O, the number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.n_outputs
    }

    /// `W_out` (O x R).
    pub fn output_weights(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.w_out_t, self.n_hidden(), self.n_outputs).transpose()
    }

    /// A work space for the allocation-free predictions.
    pub fn scratch(&self) -> ElmScratch {
        ElmScratch {
            hidden: vec![0.0; self.n_hidden()],
        }
    }

    /// `y(u)` for one raw input, written to `out`, without allocating.
    ///
    /// # Panics
    /// If `u.len() != I`, `out.len() != O`, or `scratch` belongs to a model of another size.
    #[track_caller]
    pub fn predict_into(&self, u: &[f64], out: &mut [f64], scratch: &mut ElmScratch) {
        assert_eq!(u.len(), self.n_inputs(), "predict_into: input length");
        let h = scratch_slice(scratch, self.n_hidden());
        assert_eq!(out.len(), self.n_outputs, "predict_into: output length");
        Forward {
            elm: self,
            start: &self.hidden.b_eff,
            first: 0,
            rest: u,
            out,
            h,
        }
        .run();
    }

    /// The pre-activation part of the first `fixed.len()` inputs (and the bias), to be reused
    /// for many calls of [`Elm::predict_with_partial_into`].
    ///
    /// # Panics
    /// If `fixed.len() > I`.
    #[track_caller]
    pub fn partial_input(&self, fixed: &[f64]) -> PartialInput {
        let mut p = PartialInput {
            n_fixed: fixed.len(),
            preactivation: vec![0.0; self.n_hidden()],
        };
        self.partial_input_into(fixed, &mut p);
        p
    }

    /// [`Elm::partial_input`] into an existing value, without allocating.
    ///
    /// # Panics
    /// If `fixed.len() > I` or `partial` belongs to a model of another size.
    #[track_caller]
    pub fn partial_input_into(&self, fixed: &[f64], partial: &mut PartialInput) {
        assert!(
            fixed.len() <= self.n_inputs(),
            "partial_input: too many inputs"
        );
        assert_eq!(
            partial.preactivation.len(),
            self.n_hidden(),
            "partial_input: wrong model"
        );
        partial.n_fixed = fixed.len();
        partial.preactivation.copy_from_slice(&self.hidden.b_eff);
        struct K<'a>(&'a HiddenLayer, &'a [f64], &'a mut [f64]);
        impl Kernel for K<'_> {
            type Output = ();
            #[inline(always)]
            fn run(self) {
                self.0.add_preactivation(0, self.1, self.2);
            }
        }
        dispatch(K(&self.hidden, fixed, &mut partial.preactivation));
    }

    /// `y(u)` for `u = (fixed, rest)` where `fixed` is already in `partial`. The result has the
    /// same bits as [`Elm::predict_into`] on the concatenated input.
    ///
    /// # Panics
    /// If `partial.n_fixed() + rest.len() != I`, `out.len() != O`, or sizes do not match.
    #[track_caller]
    pub fn predict_with_partial_into(
        &self,
        partial: &PartialInput,
        rest: &[f64],
        out: &mut [f64],
        scratch: &mut ElmScratch,
    ) {
        assert_eq!(
            partial.n_fixed + rest.len(),
            self.n_inputs(),
            "predict_with_partial_into: input length"
        );
        let h = scratch_slice(scratch, self.n_hidden());
        assert_eq!(
            out.len(),
            self.n_outputs,
            "predict_with_partial_into: output length"
        );
        assert_eq!(
            partial.preactivation.len(),
            self.n_hidden(),
            "predict_with_partial_into: partial input of another model"
        );
        Forward {
            elm: self,
            start: &partial.preactivation,
            first: partial.n_fixed,
            rest,
            out,
            h,
        }
        .run();
    }

    /// `y(u)` for a batch of raw inputs (rows are samples); returns rows x O. The hidden
    /// activations have the same bits as in [`Elm::predict_into`]; the readout is a faer
    /// product, so the outputs can differ from it in the last place.
    ///
    /// # Panics
    /// If `inputs.ncols() != I`.
    #[track_caller]
    pub fn predict(&self, inputs: MatRef<'_, f64>) -> Mat<f64> {
        assert_eq!(inputs.ncols(), self.n_inputs(), "predict: input columns");
        let mut out = Mat::zeros(inputs.nrows(), self.n_outputs);
        let block = crate::DEFAULT_BLOCK_ROWS;
        let mut start = 0;
        let w = MatRef::from_column_major_slice(&self.w_out_t, self.n_hidden(), self.n_outputs);
        let mut h = Mat::<f64>::zeros(block.min(inputs.nrows()), self.n_hidden());
        while start < inputs.nrows() {
            let rows = block.min(inputs.nrows() - start);
            let mut hb = h.as_mut().subrows_mut(0, rows);
            self.hidden
                .activations_into(inputs.subrows(start, rows), hb.as_mut());
            matmul(
                out.as_mut().subrows_mut(start, rows),
                Accum::Replace,
                hb.as_ref(),
                w,
                1.0,
                Par::Seq,
            );
            start += rows;
        }
        out
    }
}

#[track_caller]
fn scratch_slice(scratch: &mut ElmScratch, r: usize) -> &mut [f64] {
    assert_eq!(
        scratch.hidden.len(),
        r,
        "ElmScratch belongs to a model of another size"
    );
    &mut scratch.hidden
}
