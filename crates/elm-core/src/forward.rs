//! The single-sample forward pass `y = W_out f(a (W_in u') + b)` (Eq. 1), the hot path of
//! every closed-loop step.
//!
//! # Structure
//! One sweep over the neurons in groups of [`GROUP`] = 8 (two 4-lane vectors). Each group gets
//! its pre-activations, its Fermi function and its share of the readout while in registers:
//! the weights are read once and the activations are never stored. The sweep is software
//! pipelined: while the Fermi function of group `k` runs (a long chain of dependent
//! operations), the same loop iteration computes the pre-activations of group `k + 1` and the
//! readout of group `k - 1`, which do not depend on it. Written group after group, a CPU whose
//! floating-point scheduler holds few operations (AMD Zen 1 splits each AVX2 instruction in
//! two) cannot look past the chain. Two vectors per group measured best while this was
//! written (one vector 15% slower, four 5%, eight 29%; `elm_step/500`).
//!
//! # Bits
//! Every value is computed by a fixed sequence of IEEE operations, whatever the instruction
//! set (AVX2 registers or arrays, see [`crate::simd4`]); `fma(a, b, c)` is `a b + c` with one
//! rounding:
//! - pre-activation `j`: `start_j`, then `fma(w_eff[j, i], u_i, .)` for the inputs in order
//!   (as in [`crate::HiddenLayer::preactivation_into`]);
//! - activation: [`crate::fermi`];
//! - readout `y_o`: the neurons in groups of 8, the last one padded with zero weights; lane
//!   `l` of vector `c` of group `g` is neuron `8 g + 4 c + l`. Four lane sums start at zero
//!   and group by group add `fma(w_1, h_1, w_0 h_0)` (`w_c h_c` the lane products of vector
//!   `c`); `y_o = (a_0 + a_1) + (a_2 + a_3)`.
//!
//! More than [`MAX_FUSED`] outputs: the activations are stored first and the readout runs
//! over them in blocks of [`STORED_BLOCK`] outputs, in the same order (each output's sum is
//! independent of the others, so both paths give the same bits).

use faer::traits::pulp::{as_arrays, as_arrays_mut};

use crate::Elm;
use crate::simd4::{
    FermiConsts, Ops4, OpsKernel, dispatch_ops, fermi_finish, fermi_pade, fermi_reduce,
};

/// Neurons per group: [`NV`] vectors of four.
const GROUP: usize = 4 * NV;

/// Vectors per group.
const NV: usize = 2;

/// Outputs accumulated in registers in one sweep (up to 12, which covers an arm with its torso:
/// `coupled_step/icub_left_torso`, whose IK ELM has 10 outputs, took 9.2 us fused against
/// 9.9 us stored).
const MAX_FUSED: usize = 12;

/// More outputs than [`MAX_FUSED`]: one sweep per block of this many over the stored
/// activations.
const STORED_BLOCK: usize = 8;

/// The single-sample forward pass: adds inputs `first..` to the pre-activations `start`,
/// squashes them and applies the readout. `h` is work space of length R (used only for more
/// than [`MAX_FUSED`] outputs).
pub(crate) struct Forward<'a> {
    pub(crate) elm: &'a Elm,
    pub(crate) start: &'a [f64],
    pub(crate) first: usize,
    pub(crate) rest: &'a [f64],
    pub(crate) out: &'a mut [f64],
    pub(crate) h: &'a mut [f64],
}

impl Forward<'_> {
    /// Runs the pass with the best instruction set of this CPU (explicit AVX2 registers on
    /// x86-64 when present, else arrays); same bits either way.
    #[inline]
    pub(crate) fn run(self) {
        struct K<'a>(Forward<'a>);
        impl OpsKernel for K<'_> {
            type Output = ();
            #[inline(always)]
            fn run<O: Ops4>(self, o: O) {
                self.0.sweep(o);
            }
        }
        dispatch_ops(K(self));
    }

    #[inline(always)]
    fn sweep<O: Ops4>(self, o: O) {
        let Forward {
            elm,
            start,
            first,
            rest,
            out,
            h,
        } = self;
        let layer = &elm.hidden;
        let r = layer.n_hidden();
        let net = Net {
            start,
            cols: &layer.w_eff[first * r..(first + rest.len()) * r],
            rest,
            r,
            groups: r / GROUP,
        };
        let w_out = &elm.w_out_t;
        match out.len() {
            1 => pipelined::<O, 1>(o, &net, w_out, out),
            2 => pipelined::<O, 2>(o, &net, w_out, out),
            3 => pipelined::<O, 3>(o, &net, w_out, out),
            4 => pipelined::<O, 4>(o, &net, w_out, out),
            5 => pipelined::<O, 5>(o, &net, w_out, out),
            6 => pipelined::<O, 6>(o, &net, w_out, out),
            7 => pipelined::<O, 7>(o, &net, w_out, out),
            8 => pipelined::<O, 8>(o, &net, w_out, out),
            9 => pipelined::<O, 9>(o, &net, w_out, out),
            10 => pipelined::<O, 10>(o, &net, w_out, out),
            11 => pipelined::<O, 11>(o, &net, w_out, out),
            12 => pipelined::<O, 12>(o, &net, w_out, out),
            _ => {
                debug_assert!(
                    out.len() > MAX_FUSED,
                    "every fused output count has its arm"
                );
                net.activations(o, h);
                for (b, block) in out.chunks_mut(STORED_BLOCK).enumerate() {
                    let w = &w_out[b * STORED_BLOCK * r..];
                    match block.len() {
                        1 => readout_stored::<O, 1>(o, h, w, block),
                        2 => readout_stored::<O, 2>(o, h, w, block),
                        3 => readout_stored::<O, 3>(o, h, w, block),
                        4 => readout_stored::<O, 4>(o, h, w, block),
                        5 => readout_stored::<O, 5>(o, h, w, block),
                        6 => readout_stored::<O, 6>(o, h, w, block),
                        7 => readout_stored::<O, 7>(o, h, w, block),
                        _ => readout_stored::<O, 8>(o, h, w, block),
                    }
                }
            }
        }
    }
}

/// The hidden layer as seen by one pass.
struct Net<'a> {
    /// Pre-activations before the inputs `rest` (length R).
    start: &'a [f64],
    /// The effective input weights of the inputs `rest`, one column of R per input.
    cols: &'a [f64],
    rest: &'a [f64],
    r: usize,
    /// Full groups, `R / GROUP`.
    groups: usize,
}

/// The full groups of a slice of length R: exactly `groups` arrays, so that indexing them
/// with a group number below `groups` needs no check in the loop.
#[inline(always)]
fn grouped(s: &[f64], groups: usize) -> &[[f64; GROUP]] {
    &as_arrays::<GROUP, f64>(s).0[..groups]
}

/// Loads the (at most [`GROUP`]) values of `s` as a group padded with zeros.
#[inline(always)]
fn load_padded<O: Ops4>(o: O, s: &[f64]) -> [O::V; NV] {
    let mut v = [o.splat(0.0); NV];
    for (c, vc) in v.iter_mut().enumerate() {
        *vc = o.load_partial(
            s.get(4 * c..)
                .map_or(&[][..], |rest| &rest[..rest.len().min(4)]),
        );
    }
    v
}

/// Loads a group as [`NV`] vectors.
#[inline(always)]
fn load_group<O: Ops4>(o: O, g: &[f64; GROUP]) -> [O::V; NV] {
    let (v, _) = as_arrays::<4, f64>(g);
    let mut out = [o.splat(0.0); NV];
    for (d, s) in out.iter_mut().zip(v) {
        *d = o.load(s);
    }
    out
}

impl Net<'_> {
    /// Pre-activations of group `k`.
    #[inline(always)]
    fn preact<O: Ops4>(&self, o: O, k: usize) -> [O::V; NV] {
        let mut v = load_group(o, &grouped(self.start, self.groups)[k]);
        for (col, &ui) in self.cols.chunks_exact(self.r).zip(self.rest) {
            let u = o.splat(ui);
            let w = load_group(o, &grouped(col, self.groups)[k]);
            for (vc, wc) in v.iter_mut().zip(w) {
                *vc = o.fma(wc, u, *vc);
            }
        }
        v
    }

    /// Whether the neurons end in a partial group.
    #[inline(always)]
    fn has_tail(&self) -> bool {
        !self.r.is_multiple_of(GROUP)
    }

    /// Pre-activations of the partial group after the full ones, padded with zeros.
    #[inline(always)]
    fn preact_tail<O: Ops4>(&self, o: O) -> [O::V; NV] {
        let full = self.groups * GROUP;
        let mut v = load_padded(o, &self.start[full..]);
        for (col, &ui) in self.cols.chunks_exact(self.r).zip(self.rest) {
            let u = o.splat(ui);
            let w = load_padded(o, &col[full..]);
            for (vc, wc) in v.iter_mut().zip(w) {
                *vc = o.fma(wc, u, *vc);
            }
        }
        v
    }

    /// All activations into `h`.
    #[inline(always)]
    fn activations<O: Ops4>(&self, o: O, h: &mut [f64]) {
        let c = FermiConsts::get();
        let full = self.groups * GROUP;
        let (hg, _) = as_arrays_mut::<GROUP, f64>(&mut h[..full]);
        for (k, hk) in hg.iter_mut().enumerate() {
            let f = sigmoid(o, c, self.preact(o, k));
            let (dst, _) = as_arrays_mut::<4, f64>(hk);
            for (d, v) in dst.iter_mut().zip(f) {
                *d = o.store(v);
            }
        }
        if self.has_tail() {
            let f = sigmoid(o, c, self.preact_tail(o));
            let mut padded = [0.0; GROUP];
            let (dst, _) = as_arrays_mut::<4, f64>(&mut padded);
            for (d, v) in dst.iter_mut().zip(f) {
                *d = o.store(v);
            }
            h[full..].copy_from_slice(&padded[..self.r - full]);
        }
    }
}

/// The readout rows of `G` outputs, `rows[g]` the full groups of row `g` of `W_out`.
struct Rows<'a, const G: usize> {
    rows: [&'a [[f64; GROUP]]; G],
    w_out: &'a [f64],
    r: usize,
}

impl<'a, const G: usize> Rows<'a, G> {
    /// `w_out` holds row `g` of `W_out` at `g * r..(g + 1) * r`.
    #[inline(always)]
    fn new(w_out: &'a [f64], r: usize) -> Self {
        let groups = r / GROUP;
        Self {
            rows: std::array::from_fn(|g| grouped(&w_out[g * r..(g + 1) * r], groups)),
            w_out,
            r,
        }
    }

    /// Adds group `k`'s share of the readout to the lane sums.
    #[inline(always)]
    fn add_group<O: Ops4>(&self, o: O, acc: &mut [O::V; G], k: usize, h: &[O::V; NV]) {
        for (a, row) in acc.iter_mut().zip(&self.rows) {
            add_products(o, a, load_group(o, &row[k]), h);
        }
    }

    /// Adds the share of the partial group after the full ones (its weights padded with
    /// zeros, so the padded lanes add exact zeros).
    #[inline(always)]
    fn add_tail<O: Ops4>(&self, o: O, acc: &mut [O::V; G], h: &[O::V; NV]) {
        let full = self.r / GROUP * GROUP;
        for (g, a) in acc.iter_mut().enumerate() {
            let w = load_padded(o, &self.w_out[g * self.r + full..(g + 1) * self.r]);
            add_products(o, a, w, h);
        }
    }

    /// `y_o = ((a_0 + a_1) + (a_2 + a_3))`.
    #[inline(always)]
    fn finish<O: Ops4>(&self, o: O, acc: [O::V; G], out: &mut [f64]) {
        for (y, a) in out.iter_mut().zip(acc) {
            let a = o.store(a);
            *y = (a[0] + a[1]) + (a[2] + a[3]);
        }
    }
}

/// `a + (w_1 h_1 + w_0 h_0)`, the second product and its sum fused.
#[inline(always)]
fn add_products<O: Ops4>(o: O, a: &mut O::V, w: [O::V; NV], h: &[O::V; NV]) {
    *a = o.add(*a, o.fma(w[1], h[1], o.mul(w[0], h[0])));
}

/// The Fermi function of one group.
#[inline(always)]
fn sigmoid<O: Ops4>(o: O, c: &FermiConsts, x: [O::V; NV]) -> [O::V; NV] {
    let (red, k52) = fermi_reduce(o, c, x);
    let (p, q) = fermi_pade(o, c, red);
    fermi_finish(o, x, k52, p, q)
}

/// The software-pipelined sweep for `G <= MAX_FUSED` outputs (see the module docs).
#[inline(always)]
fn pipelined<O: Ops4, const G: usize>(o: O, net: &Net<'_>, w_out: &[f64], out: &mut [f64]) {
    let rows = Rows::<G>::new(w_out, net.r);
    let c = FermiConsts::get();
    let groups = net.groups;
    let mut acc = [o.splat(0.0); G];
    // The partial group, if any, runs beside the last full one.
    let tail = net.has_tail().then(|| net.preact_tail(o));
    if groups > 0 {
        let mut x = net.preact(o, 0);
        if groups > 1 {
            let mut h_prev = sigmoid(o, c, x);
            x = net.preact(o, 1);
            // The loop body is one block without branches: the ends are peeled.
            for k in 1..groups - 1 {
                let (red, k52) = fermi_reduce(o, c, x);
                let x_next = net.preact(o, k + 1);
                rows.add_group(o, &mut acc, k - 1, &h_prev);
                let (p, q) = fermi_pade(o, c, red);
                h_prev = fermi_finish(o, x, k52, p, q);
                x = x_next;
            }
            rows.add_group(o, &mut acc, groups - 2, &h_prev);
        }
        match tail {
            Some(t) => {
                let (h, ht) = sigmoid_pair(o, c, x, t);
                rows.add_group(o, &mut acc, groups - 1, &h);
                rows.add_tail(o, &mut acc, &ht);
            }
            None => rows.add_group(o, &mut acc, groups - 1, &sigmoid(o, c, x)),
        }
    } else if let Some(t) = tail {
        rows.add_tail(o, &mut acc, &sigmoid(o, c, t));
    }
    rows.finish(o, acc, out);
}

/// The Fermi function of two groups, stage by stage together.
#[inline(always)]
fn sigmoid_pair<O: Ops4>(
    o: O,
    c: &FermiConsts,
    a: [O::V; NV],
    b: [O::V; NV],
) -> ([O::V; NV], [O::V; NV]) {
    let mut x = [o.splat(0.0); 2 * NV];
    x[..NV].copy_from_slice(&a);
    x[NV..].copy_from_slice(&b);
    let (red, k52) = fermi_reduce(o, c, x);
    let (p, q) = fermi_pade(o, c, red);
    let f = fermi_finish(o, x, k52, p, q);
    let mut fa = a;
    let mut fb = b;
    fa.copy_from_slice(&f[..NV]);
    fb.copy_from_slice(&f[NV..]);
    (fa, fb)
}

/// The readout of `G` outputs from stored activations (same order as [`pipelined`]).
#[inline(always)]
fn readout_stored<O: Ops4, const G: usize>(o: O, h: &[f64], w_out: &[f64], out: &mut [f64]) {
    let r = h.len();
    let rows = Rows::<G>::new(w_out, r);
    let mut acc = [o.splat(0.0); G];
    for (k, hk) in grouped(h, r / GROUP).iter().enumerate() {
        rows.add_group(o, &mut acc, k, &load_group(o, hk));
    }
    if !r.is_multiple_of(GROUP) {
        rows.add_tail(o, &mut acc, &load_padded(o, &h[r / GROUP * GROUP..]));
    }
    rows.finish(o, acc, out);
}

#[cfg(test)]
mod tests;
