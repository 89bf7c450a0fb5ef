//! Eq. 3 by normal equations, accumulated over fixed-size row blocks.
//!
//! # Determinism
//! Rows are regrouped into blocks of a fixed size (`block_rows`, default
//! [`DEFAULT_BLOCK_ROWS`]) whatever the sizes of the pieces a caller pushes. Each block's
//! partial sums `H_b^T H_b` and `H_b^T Y_b` are computed sequentially (`Par::Seq`), blocks run in
//! parallel on rayon, and the partials are merged by a binary-counter pairwise reduction whose
//! tree depends only on the block index. The bits of the result therefore depend on the data
//! and `block_rows`, never on the number of threads or on how the rows were pushed.
//!
//! # Row weights
//! [`RidgeAccumulator::push_weighted`] gives each row a weight `w_r >= 0`: the sums become
//! `sum_r w_r h_r h_r^T` and `sum_r w_r h_r y_r^T` (α is added unweighted when solving). The
//! weight is stored with the row in its block; a block whose rows all have weight 1 is
//! processed exactly as before (so unweighted pushes keep their bits), any other block has
//! its rows of `[H Y]` multiplied by `sqrt(w_r)` before the one triangular product. Weighted
//! and unweighted pushes can be mixed; the regrouping into blocks, and hence the bits, stay
//! independent of the push granularity and the thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::cholesky::llt::solve::solve_in_place;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::{Accum, Mat, MatRef, Par};
use rayon::prelude::*;
use std::sync::Mutex;

use crate::hidden::check_finite;
use crate::{ElmError, HiddenLayer};

/// Rows per block of the accumulation (a power of two that keeps a block of H, 1024 x R,
/// within a few MB for R <= 1000).
pub const DEFAULT_BLOCK_ROWS: usize = 1024;

/// Partial sums of one or more blocks: the lower triangle of `[H Y]^T [H Y]`, an
/// (R + O) x (R + O) matrix whose leading R x R block is `H^T H` and whose trailing O x R block
/// is `Y^T H`. One triangular product gives both halves of the normal equations.
struct Partial {
    gram: Mat<f64>,
}

impl Partial {
    fn add(&mut self, other: &Partial) {
        let n = self.gram.nrows();
        for j in 0..n {
            let dst = &mut self.gram.col_as_slice_mut(j)[j..];
            let src = &other.gram.col_as_slice(j)[j..];
            for (d, s) in dst.iter_mut().zip(src) {
                *d += s;
            }
        }
    }
}

/// One block of raw rows waiting to be processed.
struct Block {
    inputs: Mat<f64>,
    targets: Mat<f64>,
    /// Row weights (1 for unweighted rows).
    weights: Vec<f64>,
    /// Whether some row of the block has a weight other than 1.
    weighted: bool,
    rows: usize,
}

/// Streams training rows into the normal equations `H^T H` and `H^T Y` of Eq. 3 without
/// ever holding H: memory is O(R^2 + R O) plus a few blocks of raw rows, whatever the number
/// of rows.
///
/// ```
/// use elm_core::{ElmConfig, HiddenLayer, InputScaling, RidgeAccumulator};
/// use faer::Mat;
/// use rand::SeedableRng;
///
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
/// let cfg = ElmConfig::paper().with_n_hidden(20);
/// let hidden = HiddenLayer::random(&cfg, InputScaling::identity(1), &mut rng).unwrap();
/// let mut acc = RidgeAccumulator::new(&hidden, 1);
/// for block in 0..10 {
///     let x = Mat::from_fn(50, 1, |i, _| (block * 50 + i) as f64 / 500.0);
///     let y = Mat::from_fn(50, 1, |i, _| x[(i, 0)].sin());
///     acc.push(x.as_ref(), y.as_ref()).unwrap();
/// }
/// let normal = acc.finish().unwrap();
/// assert_eq!(normal.n_rows(), 500);
/// let w_out = normal.solve(1e-8).unwrap(); // R x O
/// assert_eq!((w_out.nrows(), w_out.ncols()), (20, 1));
/// ```
pub struct RidgeAccumulator<'h> {
    hidden: &'h HiddenLayer,
    n_outputs: usize,
    block_rows: usize,
    /// The block being filled.
    current: Block,
    /// Full blocks not processed yet.
    pending: Vec<Block>,
    /// Binary-counter stack of (level, partial sums of 2^level blocks).
    stack: Vec<(u32, Partial)>,
    /// Buffers of finished blocks for the next ones (no allocation, page faults or zeroing
    /// per block).
    spare: Spare,
    n_rows: usize,
}

/// Buffers kept between blocks. A spare Gram matrix has only ever been written in its lower
/// triangle (its strict upper triangle is still the zeros it was allocated with), and the
/// next block overwrites that whole lower triangle; a spare `[H Y]` is overwritten whole.
/// Reuse therefore changes no bits.
#[derive(Default)]
struct Spare {
    grams: Mutex<Vec<Mat<f64>>>,
    augs: Mutex<Vec<Mat<f64>>>,
}

impl Spare {
    /// A buffer of the given shape from `pool`, or a new one of zeros.
    fn take(pool: &Mutex<Vec<Mat<f64>>>, rows: usize, cols: usize) -> Mat<f64> {
        let mut pool = pool.lock().unwrap_or_else(|e| e.into_inner());
        match pool
            .iter()
            .position(|m| m.nrows() == rows && m.ncols() == cols)
        {
            Some(i) => pool.swap_remove(i),
            None => Mat::zeros(rows, cols),
        }
    }

    fn give(pool: &Mutex<Vec<Mat<f64>>>, m: Mat<f64>) {
        pool.lock().unwrap_or_else(|e| e.into_inner()).push(m);
    }
}

impl<'h> RidgeAccumulator<'h> {
    /// An empty accumulator for `hidden` and `n_outputs` target columns.
    pub fn new(hidden: &'h HiddenLayer, n_outputs: usize) -> Self {
        let block_rows = DEFAULT_BLOCK_ROWS;
        Self {
            hidden,
            n_outputs,
            block_rows,
            current: Block::new(block_rows, hidden.n_inputs(), n_outputs),
            pending: Vec::new(),
            stack: Vec::new(),
            spare: Spare::default(),
            n_rows: 0,
        }
    }

    /// Builder-lite: rows per block (the result's bits depend on it, the thread count does
    /// not matter). Must be called before the first push.
    ///
    /// # Panics
    /// If `block_rows == 0` or rows were already pushed.
    #[must_use]
    #[track_caller]
    pub fn with_block_rows(mut self, block_rows: usize) -> Self {
        assert!(block_rows > 0, "block_rows must be positive");
        assert_eq!(self.n_rows, 0, "with_block_rows after push");
        self.block_rows = block_rows;
        self.current = Block::new(block_rows, self.hidden.n_inputs(), self.n_outputs);
        self
    }

    /// Rows pushed so far.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// Adds rows (raw inputs, rows x I, and targets, rows x O), each with weight 1. Any split
    /// of the data into pushes gives the same bits.
    pub fn push(
        &mut self,
        inputs: MatRef<'_, f64>,
        targets: MatRef<'_, f64>,
    ) -> Result<(), ElmError> {
        self.push_rows(inputs, targets, None)
    }

    /// Adds rows with weights `w_r` (one per row, finite and `>= 0`): they enter the normal
    /// equations as `w_r h_r h_r^T` and `w_r h_r y_r^T` (see the module docs). A weight of 0
    /// contributes nothing; all weights 1 give the same bits as [`RidgeAccumulator::push`].
    /// Any split of the data into pushes (weighted or not) gives the same bits.
    ///
    /// # Errors
    /// [`ElmError::DimensionMismatch`] for wrong shapes (also `weights.len()` != rows),
    /// [`ElmError::NonFinite`] for a NaN or infinite input, target or weight (`what` =
    /// "row weights", column 0), [`ElmError::NegativeWeight`] for a weight below 0. Nothing is
    /// added if an error is returned.
    pub fn push_weighted(
        &mut self,
        inputs: MatRef<'_, f64>,
        targets: MatRef<'_, f64>,
        weights: &[f64],
    ) -> Result<(), ElmError> {
        if weights.len() != inputs.nrows() {
            return Err(ElmError::DimensionMismatch {
                what: "row weights (must equal input rows)",
                expected: inputs.nrows(),
                found: weights.len(),
            });
        }
        for (k, &w) in weights.iter().enumerate() {
            if !w.is_finite() {
                return Err(ElmError::NonFinite {
                    what: "row weights",
                    row: self.n_rows + k,
                    col: 0,
                });
            }
            if w < 0.0 {
                return Err(ElmError::NegativeWeight {
                    row: self.n_rows + k,
                    weight: w,
                });
            }
        }
        self.push_rows(inputs, targets, Some(weights))
    }

    fn push_rows(
        &mut self,
        inputs: MatRef<'_, f64>,
        targets: MatRef<'_, f64>,
        weights: Option<&[f64]>,
    ) -> Result<(), ElmError> {
        let n_in = self.hidden.n_inputs();
        for (what, expected, found) in [
            ("input columns", n_in, inputs.ncols()),
            ("target columns", self.n_outputs, targets.ncols()),
            (
                "target rows (must equal input rows)",
                inputs.nrows(),
                targets.nrows(),
            ),
        ] {
            if expected != found {
                return Err(ElmError::DimensionMismatch {
                    what,
                    expected,
                    found,
                });
            }
        }
        check_finite("inputs", inputs, self.n_rows)?;
        check_finite("targets", targets, self.n_rows)?;
        let mut start = 0;
        while start < inputs.nrows() {
            let room = self.block_rows - self.current.rows;
            let take = room.min(inputs.nrows() - start);
            let at = self.current.rows;
            self.current
                .inputs
                .as_mut()
                .submatrix_mut(at, 0, take, n_in)
                .copy_from(inputs.submatrix(start, 0, take, n_in));
            self.current
                .targets
                .as_mut()
                .submatrix_mut(at, 0, take, self.n_outputs)
                .copy_from(targets.submatrix(start, 0, take, self.n_outputs));
            if let Some(w) = weights {
                let w = &w[start..start + take];
                self.current.weights[at..at + take].copy_from_slice(w);
                self.current.weighted |= w.iter().any(|&v| v != 1.0);
            }
            self.current.rows += take;
            start += take;
            self.n_rows += take;
            if self.current.rows == self.block_rows {
                let fresh = Block::new(self.block_rows, n_in, self.n_outputs);
                self.pending
                    .push(std::mem::replace(&mut self.current, fresh));
                if self.pending.len() >= wave_size() {
                    self.process_pending();
                }
            }
        }
        Ok(())
    }

    fn process_pending(&mut self) {
        let hidden = self.hidden;
        let blocks = std::mem::take(&mut self.pending);
        let spare = &self.spare;
        let partials: Vec<Partial> = blocks
            .par_iter()
            .map(|b| block_partial(hidden, b, spare))
            .collect();
        for p in partials {
            self.stack.push((0, p));
            while self.stack.len() >= 2
                && self.stack[self.stack.len() - 1].0 == self.stack[self.stack.len() - 2].0
            {
                let (level, right) = self.stack.pop().unwrap();
                let (_, left) = self.stack.last_mut().unwrap();
                left.add(&right);
                self.stack.last_mut().unwrap().0 = level + 1;
                Spare::give(&self.spare.grams, right.gram);
            }
        }
    }

    /// Processes the remaining rows and returns the normal equations.
    pub fn finish(mut self) -> Result<NormalEquations, ElmError> {
        if self.n_rows == 0 {
            return Err(ElmError::EmptyTrainingSet);
        }
        if self.current.rows > 0 {
            let last = std::mem::replace(&mut self.current, Block::new(0, 0, 0));
            self.pending.push(last);
        }
        self.process_pending();
        // Fold the stack from the smallest (most recent) partial down, in a fixed order.
        let (_, mut acc) = self.stack.pop().unwrap();
        while let Some((_, mut left)) = self.stack.pop() {
            left.add(&acc);
            acc = left;
        }
        Ok(NormalEquations {
            aug: acc.gram,
            n_hidden: self.hidden.n_hidden(),
            n_rows: self.n_rows,
        })
    }
}

/// Blocks processed per parallel wave. It only affects scheduling, never the bits.
fn wave_size() -> usize {
    2 * rayon::current_num_threads().max(1)
}

impl Block {
    fn new(rows: usize, n_in: usize, n_out: usize) -> Self {
        Self {
            inputs: Mat::zeros(rows, n_in),
            targets: Mat::zeros(rows, n_out),
            weights: vec![1.0; rows],
            weighted: false,
            rows: 0,
        }
    }
}

fn block_partial(hidden: &HiddenLayer, block: &Block, spare: &Spare) -> Partial {
    let r = hidden.n_hidden();
    let o = block.targets.ncols();
    let rows = block.rows;
    let inputs = block.inputs.as_ref().subrows(0, rows);
    let mut aug = Spare::take(&spare.augs, rows, r + o);
    hidden.activations_into(inputs, aug.as_mut().subcols_mut(0, r));
    aug.as_mut()
        .subcols_mut(r, o)
        .copy_from(block.targets.as_ref().subrows(0, rows));
    if block.weighted {
        // Row r of [H Y] times sqrt(w_r): the product then carries w_r.
        let roots: Vec<f64> = block.weights[..rows].iter().map(|w| w.sqrt()).collect();
        for c in 0..r + o {
            for (v, s) in aug.col_as_slice_mut(c).iter_mut().zip(&roots) {
                *v *= s;
            }
        }
    }
    let mut gram = Spare::take(&spare.grams, r + o, r + o);
    tri_matmul(
        gram.as_mut(),
        BlockStructure::TriangularLower,
        Accum::Replace,
        aug.as_ref().transpose(),
        BlockStructure::Rectangular,
        aug.as_ref(),
        BlockStructure::Rectangular,
        1.0,
        Par::Seq,
    );
    Spare::give(&spare.augs, aug);
    Partial { gram }
}

/// The normal equations of Eq. 3: `H^T H` (lower triangle) and `H^T Y`; with row weights
/// `H^T W H` and `H^T W Y`.
#[derive(Clone)]
pub struct NormalEquations {
    /// Lower triangle of `[H Y]^T [H Y]`.
    aug: Mat<f64>,
    n_hidden: usize,
    n_rows: usize,
}

impl NormalEquations {
    /// Number of rows that were accumulated (rows of weight 0 included).
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// `H^T H`, R x R; only the lower triangle (with the diagonal) is filled.
    pub fn gram_lower(&self) -> MatRef<'_, f64> {
        self.aug
            .as_ref()
            .submatrix(0, 0, self.n_hidden, self.n_hidden)
    }

    /// `H^T Y`, R x O (a transposed view).
    pub fn cross(&self) -> MatRef<'_, f64> {
        let o = self.aug.nrows() - self.n_hidden;
        self.aug
            .as_ref()
            .submatrix(self.n_hidden, 0, o, self.n_hidden)
            .transpose()
    }

    /// `sum_i w_i N_i`: the normal equations of the union of the parts' rows, the rows of
    /// part i weighted by `w_i` (finite, `>= 0`). With the parts accumulated once, any number
    /// of row-weight settings is then a sum and a solve, not a new pass over the data. Equals
    /// accumulating the weighted rows directly up to rounding (the sums are grouped by part).
    ///
    /// # Errors
    /// [`ElmError::EmptyTrainingSet`] without parts, [`ElmError::DimensionMismatch`] if the
    /// parts differ in R or O, [`ElmError::NonFinite`] (`what` = "part weights") or
    /// [`ElmError::NegativeWeight`] for a bad weight.
    pub fn weighted_sum(parts: &[(&NormalEquations, f64)]) -> Result<NormalEquations, ElmError> {
        let Some(((first, _), rest)) = parts.split_first() else {
            return Err(ElmError::EmptyTrainingSet);
        };
        for (k, (part, w)) in parts.iter().enumerate() {
            if !w.is_finite() {
                return Err(ElmError::NonFinite {
                    what: "part weights",
                    row: k,
                    col: 0,
                });
            }
            if *w < 0.0 {
                return Err(ElmError::NegativeWeight { row: k, weight: *w });
            }
            if part.n_hidden != first.n_hidden || part.aug.nrows() != first.aug.nrows() {
                return Err(ElmError::DimensionMismatch {
                    what: "normal equations of the parts (R + O)",
                    expected: first.aug.nrows(),
                    found: part.aug.nrows(),
                });
            }
        }
        let n = first.aug.nrows();
        let w0 = parts[0].1;
        let mut aug = Mat::from_fn(
            n,
            n,
            |i, j| if j <= i { w0 * first.aug[(i, j)] } else { 0.0 },
        );
        for (part, w) in rest {
            for j in 0..n {
                for i in j..n {
                    aug[(i, j)] += w * part.aug[(i, j)];
                }
            }
        }
        Ok(NormalEquations {
            aug,
            n_hidden: first.n_hidden,
            n_rows: parts.iter().map(|(p, _)| p.n_rows).sum(),
        })
    }

    /// Solves `(H^T H + alpha I) W = H^T Y` by a sequential Cholesky factorisation (the
    /// lower-triangular `llt` of faer) and returns `W = W_out^T` (R x O).
    ///
    /// The system counts as not positive definite if a pivot is not positive or if a squared
    /// pivot of the factor falls below `R * eps` times the largest diagonal entry (the system
    /// is then numerically singular and the solution would be noise).
    pub fn solve(&self, alpha: f64) -> Result<Mat<f64>, ElmError> {
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(ElmError::InvalidConfig {
                field: "ridge_alpha",
                reason: format!("must be finite and >= 0, got {alpha}"),
            });
        }
        let r = self.n_hidden;
        let mut l = self.gram_lower().to_owned();
        let mut max_diag = 0.0_f64;
        for j in 0..r {
            l[(j, j)] += alpha;
            max_diag = max_diag.max(l[(j, j)]);
        }
        let par = Par::Seq;
        let mut mem = MemBuffer::new(cholesky_in_place_scratch::<f64>(r, par, Default::default()));
        let factored = cholesky_in_place(
            l.as_mut(),
            Default::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        if let Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) =
            factored
        {
            return Err(ElmError::NotPositiveDefinite {
                alpha,
                pivot: index,
                ratio: 0.0,
            });
        }
        let threshold = (r as f64) * f64::EPSILON * max_diag;
        for j in 0..r {
            let p = l[(j, j)] * l[(j, j)];
            if p.is_nan() || p <= threshold {
                return Err(ElmError::NotPositiveDefinite {
                    alpha,
                    pivot: j,
                    ratio: if max_diag > 0.0 { p / max_diag } else { 0.0 },
                });
            }
        }
        let mut w = self.cross().to_owned();
        solve_in_place(
            l.as_ref(),
            w.as_mut(),
            par,
            MemStack::new(&mut MemBuffer::new(faer::dyn_stack::StackReq::EMPTY)),
        );
        if let Some(k) = (0..w.ncols()).find(|&c| w.col_as_slice(c).iter().any(|v| !v.is_finite()))
        {
            return Err(ElmError::NonFinite {
                what: "output weights (solution of Eq. 3)",
                row: 0,
                col: k,
            });
        }
        Ok(w)
    }
}
