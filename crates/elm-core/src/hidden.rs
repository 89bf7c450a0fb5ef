//! The random hidden layer of Eq. 1: `h_j(u) = f(a_j (W_in u')_j + b_j)` on scaled inputs `u'`.

use faer::linalg::matmul::matmul;
use faer::reborrow::ReborrowMut;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use rand::{Rng, RngExt};
use rayon::prelude::*;

use crate::activation::{Kernel, dispatch, fermi_slice, fermi4};
use crate::simd4::{FermiConsts, Ops4, OpsKernel, dispatch_ops};
use crate::{BipConfig, ElmConfig, ElmError, InputScaling};

/// The fixed random part of an ELM: input weights, slopes, biases and the input scaling.
///
/// Internally the scaling, `W_in` and the slopes are folded into effective weights
/// `w_eff[j, i] = a_j W_in[j, i] scale_i` and biases `b_eff_j = b_j + a_j sum_i W_in[j, i]
/// offset_i`, so a pre-activation costs one multiply-add per weight. They are recomputed
/// deterministically from the stored parameters, so a loaded model reproduces the bits.
#[derive(Clone, Debug, PartialEq)]
pub struct HiddenLayer {
    /// `W_in`, R x I, column-major (column i holds the weights of input i).
    pub(crate) w_in: Vec<f64>,
    pub(crate) slope: Vec<f64>,
    pub(crate) bias: Vec<f64>,
    pub(crate) scaling: InputScaling,
    pub(crate) w_eff: Vec<f64>,
    pub(crate) b_eff: Vec<f64>,
}

impl HiddenLayer {
    /// Draws `W_in ~ U(-s, s)` (column by column; per-input `U(-s_i, s_i)` if
    /// [`ElmConfig::input_weight_scales`] is set) and then `b ~ U(lo, hi)` from `rng`; all
    /// slopes are `cfg.slope`. A per-input list of the wrong length (not I) is an
    /// [`ElmError::DimensionMismatch`], checked before anything is drawn. `scaling` fixes the number of inputs. BIP is *not* applied here
    /// (see [`HiddenLayer::apply_bip`]); [`crate::Elm::fit`] does both.
    pub fn random(
        cfg: &ElmConfig,
        scaling: InputScaling,
        rng: &mut (impl Rng + ?Sized),
    ) -> Result<Self, ElmError> {
        cfg.validate()?;
        let n_in = scaling.n_inputs();
        if n_in == 0 {
            return Err(ElmError::DimensionMismatch {
                what: "number of inputs (must be >= 1)",
                expected: 1,
                found: 0,
            });
        }
        let r = cfg.n_hidden;
        let w_in: Vec<f64> = match &cfg.input_weight_scales {
            None => {
                let s = cfg.input_weight_scale;
                (0..r * n_in).map(|_| rng.random_range(-s..=s)).collect()
            }
            Some(_) => {
                // Same draw order as the scalar path: column by column (input i to all
                // neurons), one draw per weight.
                let scales = cfg.input_scales_for(n_in)?;
                let mut w = Vec::with_capacity(r * n_in);
                for s in scales {
                    w.extend((0..r).map(|_| rng.random_range(-s..=s)));
                }
                w
            }
        };
        let [lo, hi] = cfg.bias_range;
        let bias: Vec<f64> = (0..r)
            .map(|_| {
                if lo == hi {
                    lo
                } else {
                    rng.random_range(lo..=hi)
                }
            })
            .collect();
        Self::from_parts(w_in, vec![cfg.slope; r], bias, scaling)
    }

    /// Assembles a layer from explicit parameters (`w_in` is R x I column-major).
    pub fn from_parts(
        w_in: Vec<f64>,
        slope: Vec<f64>,
        bias: Vec<f64>,
        scaling: InputScaling,
    ) -> Result<Self, ElmError> {
        let r = slope.len();
        let n_in = scaling.n_inputs();
        for (what, len, want) in [
            ("input weights (R * I)", w_in.len(), r * n_in),
            ("biases (R)", bias.len(), r),
        ] {
            if len != want {
                return Err(ElmError::DimensionMismatch {
                    what,
                    expected: want,
                    found: len,
                });
            }
        }
        if r == 0 {
            return Err(ElmError::DimensionMismatch {
                what: "number of hidden neurons (must be >= 1)",
                expected: 1,
                found: 0,
            });
        }
        for (what, v) in [
            ("input weights", &w_in),
            ("slopes", &slope),
            ("biases", &bias),
        ] {
            if let Some(k) = v.iter().position(|x| !x.is_finite()) {
                return Err(ElmError::NonFinite {
                    what,
                    row: k % r,
                    col: k / r,
                });
            }
        }
        let mut layer = Self {
            w_in,
            slope,
            bias,
            scaling,
            w_eff: Vec::new(),
            b_eff: Vec::new(),
        };
        layer.refresh_effective();
        Ok(layer)
    }

    fn refresh_effective(&mut self) {
        let r = self.n_hidden();
        let n_in = self.n_inputs();
        let mut w_eff = vec![0.0; r * n_in];
        let mut b_eff = self.bias.clone();
        for i in 0..n_in {
            let s = self.scaling.scale()[i];
            let o = self.scaling.offset()[i];
            let col = &self.w_in[i * r..(i + 1) * r];
            let dst = &mut w_eff[i * r..(i + 1) * r];
            for j in 0..r {
                dst[j] = self.slope[j] * col[j] * s;
                b_eff[j] += self.slope[j] * (col[j] * o);
            }
        }
        self.w_eff = w_eff;
        self.b_eff = b_eff;
    }

    /// R, the number of hidden neurons.
    pub fn n_hidden(&self) -> usize {
        self.slope.len()
    }

    /// I, the number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.scaling.n_inputs()
    }

    /// `W_in` (R x I), acting on scaled inputs.
    pub fn input_weights(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.w_in, self.n_hidden(), self.n_inputs())
    }

    /// The slopes `a_j`.
    pub fn slopes(&self) -> &[f64] {
        &self.slope
    }

    /// The biases `b_j`.
    pub fn biases(&self) -> &[f64] {
        &self.bias
    }

    /// The input scaling.
    pub fn scaling(&self) -> &InputScaling {
        &self.scaling
    }

    /// The effective weights `a_j W_in[j, i] scale_i` (R x I), acting on raw inputs.
    pub fn effective_weights(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.w_eff, self.n_hidden(), self.n_inputs())
    }

    /// The effective biases: the pre-activation of a raw input of all zeros.
    pub fn effective_biases(&self) -> &[f64] {
        &self.b_eff
    }

    /// The pre-activations `a_j (W_in u')_j + b_j` of one raw input, accumulated in input
    /// order into `out` (length R): from `b_eff_j`, one fused multiply-add
    /// `w_eff[j, i] u_i + .` per input. Allocation-free.
    ///
    /// # Panics
    /// If `u.len() != I` or `out.len() != R`.
    #[track_caller]
    pub fn preactivation_into(&self, u: &[f64], out: &mut [f64]) {
        assert_eq!(u.len(), self.n_inputs(), "preactivation_into: input length");
        assert_eq!(
            out.len(),
            self.n_hidden(),
            "preactivation_into: output length"
        );
        out.copy_from_slice(&self.b_eff);
        struct K<'a>(&'a HiddenLayer, &'a [f64], &'a mut [f64]);
        impl Kernel for K<'_> {
            type Output = ();
            #[inline(always)]
            fn run(self) {
                self.0.add_preactivation(0, self.1, self.2);
            }
        }
        dispatch(K(self, u, out));
    }

    /// Adds the contribution of inputs `first..first + u.len()` to the pre-activations `acc`.
    ///
    /// Inputs are taken four at a time in one pass over `acc` (fewer loads and stores); each
    /// element still receives its terms in input order, so the bits equal those of one pass
    /// per input.
    #[inline(always)]
    pub(crate) fn add_preactivation(&self, first: usize, u: &[f64], acc: &mut [f64]) {
        let r = self.n_hidden();
        let col = |i: usize| &self.w_eff[(first + i) * r..(first + i + 1) * r];
        let mut i = 0;
        while i + 4 <= u.len() {
            let (c0, c1, c2, c3) = (col(i), col(i + 1), col(i + 2), col(i + 3));
            let (u0, u1, u2, u3) = (u[i], u[i + 1], u[i + 2], u[i + 3]);
            for ((((a, w0), w1), w2), w3) in acc.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
                let mut v = *a;
                v = w0.mul_add(u0, v);
                v = w1.mul_add(u1, v);
                v = w2.mul_add(u2, v);
                v = w3.mul_add(u3, v);
                *a = v;
            }
            i += 4;
        }
        if i + 2 <= u.len() {
            let (c0, c1) = (col(i), col(i + 1));
            let (u0, u1) = (u[i], u[i + 1]);
            for ((a, w0), w1) in acc.iter_mut().zip(c0).zip(c1) {
                let mut v = *a;
                v = w0.mul_add(u0, v);
                v = w1.mul_add(u1, v);
                *a = v;
            }
            i += 2;
        }
        if i < u.len() {
            let (c0, u0) = (col(i), u[i]);
            for (a, w0) in acc.iter_mut().zip(c0) {
                *a = w0.mul_add(u0, *a);
            }
        }
    }

    /// The hidden activations of a batch of raw inputs (rows are samples) into `dst`
    /// (rows x R). Each activation is computed exactly as in
    /// [`HiddenLayer::preactivation_into`] followed by [`crate::fermi`], so batch and
    /// single-sample results have the same bits.
    ///
    /// # Panics
    /// If the shapes do not match.
    #[track_caller]
    pub fn activations_into(&self, inputs: MatRef<'_, f64>, mut dst: MatMut<'_, f64>) {
        assert_eq!(
            inputs.ncols(),
            self.n_inputs(),
            "activations_into: input columns"
        );
        assert_eq!(dst.nrows(), inputs.nrows(), "activations_into: rows");
        assert_eq!(dst.ncols(), self.n_hidden(), "activations_into: columns");
        let rows = inputs.nrows();
        // Contiguous input columns (copy if the caller's view is strided).
        let owned;
        let cols: Vec<&[f64]> =
            if (0..inputs.ncols()).all(|i| inputs.col(i).try_as_col_major().is_some()) {
                (0..inputs.ncols())
                    .map(|i| inputs.col(i).try_as_col_major().unwrap().as_slice())
                    .collect()
            } else {
                owned = inputs.to_owned();
                (0..inputs.ncols()).map(|i| owned.col_as_slice(i)).collect()
            };
        let mut tmp = Vec::new();
        for j in 0..self.n_hidden() {
            match dst.rb_mut().col_mut(j).try_as_col_major_mut() {
                Some(col) => self.neuron_column(j, &cols, col.as_slice_mut()),
                None => {
                    tmp.resize(rows, 0.0);
                    self.neuron_column(j, &cols, &mut tmp);
                    for (row, v) in tmp.iter().enumerate() {
                        dst[(row, j)] = *v;
                    }
                }
            }
        }
    }

    /// Activations of neuron `j` for all rows, given the input columns.
    ///
    /// Sixteen rows at a time, the pre-activations stay in four registers while the inputs
    /// are added in input order (`b + w_0 x_0`, then `+ w_1 x_1`, ... by fused multiply-adds)
    /// and go through the Fermi function before one store: the same operations, in the same
    /// order, as one pass per input over the column followed by [`crate::fermi_in_place`],
    /// so the bits are those of [`HiddenLayer::preactivation_into`] and [`crate::fermi`]. The
    /// last partial group takes the pass-per-input path.
    #[inline]
    fn neuron_column(&self, j: usize, cols: &[&[f64]], out: &mut [f64]) {
        struct K<'a>(&'a HiddenLayer, usize, &'a [&'a [f64]], &'a mut [f64]);
        impl OpsKernel for K<'_> {
            type Output = ();
            #[inline(always)]
            fn run<O: Ops4>(self, o: O) {
                let K(layer, j, cols, out) = self;
                let r = layer.n_hidden();
                let b = layer.b_eff[j];
                let consts = FermiConsts::get();
                let full = out.len() / 16 * 16;
                let (head, tail) = out.split_at_mut(full);
                for (g, chunk) in head.chunks_exact_mut(16).enumerate() {
                    let mut acc = [o.splat(b); 4];
                    for (i, x) in cols.iter().enumerate() {
                        let w = o.splat(layer.w_eff[i * r + j]);
                        let x = &x[16 * g..16 * g + 16];
                        for (v, a) in acc.iter_mut().enumerate() {
                            let xv = o.load(x[4 * v..4 * v + 4].try_into().expect("four values"));
                            *a = o.fma(w, xv, *a);
                        }
                    }
                    let f = fermi4(o, consts, acc);
                    for (dst, fv) in chunk.chunks_exact_mut(4).zip(f) {
                        dst.copy_from_slice(&o.store(fv));
                    }
                }
                if !tail.is_empty() {
                    tail.fill(b);
                    for (i, x) in cols.iter().enumerate() {
                        let w = layer.w_eff[i * r + j];
                        for (a, xv) in tail.iter_mut().zip(&x[full..]) {
                            *a = w.mul_add(*xv, *a);
                        }
                    }
                    fermi_slice(o, tail);
                }
            }
        }
        dispatch_ops(K(self, j, cols, out));
    }

    /// The hidden activations of a batch of raw inputs (rows x R).
    pub fn activations(&self, inputs: MatRef<'_, f64>) -> Mat<f64> {
        let mut h = Mat::zeros(inputs.nrows(), self.n_hidden());
        self.activations_into(inputs, h.as_mut());
        h
    }

    /// Batch intrinsic plasticity (Neumann & Steil 2011): refits every `a_j`, `b_j` so that
    /// the activation distribution of neuron j over `inputs` (raw, rows are samples)
    /// approximates an exponential distribution of mean `mu` truncated to (0, 1).
    ///
    /// At most `bip.max_samples` rows are used (a fixed stride). The targets are drawn from
    /// `rng`, neuron by neuron, before the parallel fit, so the result does not depend on the
    /// thread count. A neuron whose synaptic sums are all equal keeps its parameters.
    pub fn apply_bip(
        &mut self,
        bip: &BipConfig,
        inputs: MatRef<'_, f64>,
        rng: &mut (impl Rng + ?Sized),
    ) -> Result<(), ElmError> {
        if inputs.ncols() != self.n_inputs() {
            return Err(ElmError::DimensionMismatch {
                what: "BIP input columns",
                expected: self.n_inputs(),
                found: inputs.ncols(),
            });
        }
        if inputs.nrows() == 0 {
            return Err(ElmError::EmptyTrainingSet);
        }
        check_finite("BIP inputs", inputs, 0)?;
        let n = inputs.nrows().min(bip.max_samples);
        let stride = inputs.nrows() / n;
        let r = self.n_hidden();
        let n_in = self.n_inputs();
        // Synaptic sums s = W_in u' for the sampled rows: n x R.
        let mut scaled = Mat::<f64>::zeros(n, n_in);
        for row in 0..n {
            for col in 0..n_in {
                let sc = self.scaling.scale()[col];
                let of = self.scaling.offset()[col];
                scaled[(row, col)] = inputs[(row * stride, col)] * sc + of;
            }
        }
        let mut sums = Mat::<f64>::zeros(n, r);
        matmul(
            sums.as_mut(),
            Accum::Replace,
            scaled.as_ref(),
            self.input_weights().transpose(),
            1.0,
            Par::Seq,
        );
        // Targets: inverse CDF of the exponential truncated to (0, 1).
        let mu = bip.mu;
        let mass = -(-1.0 / mu).exp_m1();
        let targets: Vec<Vec<f64>> = (0..r)
            .map(|_| {
                let mut t: Vec<f64> = (0..n)
                    .map(|_| {
                        let u: f64 = rng.random_range(0.0..1.0);
                        let v = -mu * (-u * mass).ln_1p();
                        let v = v.clamp(1e-12, 1.0 - 1e-12);
                        (v / (1.0 - v)).ln()
                    })
                    .collect();
                t.sort_by(f64::total_cmp);
                t
            })
            .collect();
        let fitted: Vec<Option<(f64, f64)>> = (0..r)
            .into_par_iter()
            .map(|j| {
                let mut s: Vec<f64> = sums.col_as_slice(j).to_vec();
                s.sort_by(f64::total_cmp);
                least_squares_line(&s, &targets[j])
            })
            .collect();
        for (j, fit) in fitted.into_iter().enumerate() {
            if let Some((a, b)) = fit {
                self.slope[j] = a;
                self.bias[j] = b;
            }
        }
        self.refresh_effective();
        Ok(())
    }

    /// Mean activation of each neuron over `inputs` (raw, rows are samples).
    pub fn mean_activations(&self, inputs: MatRef<'_, f64>) -> Vec<f64> {
        let h = self.activations(inputs);
        let n = inputs.nrows().max(1) as f64;
        (0..self.n_hidden())
            .map(|j| h.col_as_slice(j).iter().sum::<f64>() / n)
            .collect()
    }
}

/// Least-squares `(a, b)` with `a x + b ~ y`; `None` if `x` has no spread.
fn least_squares_line(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let mut sxx = 0.0;
    let mut sxy = 0.0;
    for (xi, yi) in x.iter().zip(y) {
        sxx += (xi - mx) * (xi - mx);
        sxy += (xi - mx) * (yi - my);
    }
    let spread = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if sxx <= 1e-24 * n * spread.max(1e-300).powi(2) || sxx == 0.0 {
        return None;
    }
    let a = sxy / sxx;
    Some((a, my - a * mx))
}

/// Rejects NaN and infinities; `row_offset` is added to reported rows.
pub(crate) fn check_finite(
    what: &'static str,
    m: MatRef<'_, f64>,
    row_offset: usize,
) -> Result<(), ElmError> {
    for col in 0..m.ncols() {
        for row in 0..m.nrows() {
            if !m[(row, col)].is_finite() {
                return Err(ElmError::NonFinite {
                    what,
                    row: row + row_offset,
                    col,
                });
            }
        }
    }
    Ok(())
}
