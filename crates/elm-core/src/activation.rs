//! The Fermi function `f(x) = 1 / (1 + e^(-x))` of Eq. 1, with a polynomial `exp`.
//!
//! # The algorithm
//!
//! 1. Range reduction (Cody-Waite): `-|x| = k ln 2 + r` with `k = round(-|x| / ln 2)` and
//!    `|r| <= ln(2) / 2`. `k` is rounded by adding and subtracting 1.5 * 2^52, and `k ln 2` is
//!    subtracted in two fused multiply-adds, with the high part `LN2_HI` (its low 32 bits are
//!    zero, so `k LN2_HI` is exact) and then the low part `LN2_LO`.
//! 2. `e^r = P(r) / P(-r)` with `P(r) = E(r^2) + r O(r^2)`, `E(s) = 1 + e_1 s + e_2 s^2`,
//!    `O(s) = 1/2 + o_1 s + o_2 s^2`: the symmetric form of the [5/5] Padé approximant
//!    (`P(r) P(-r)` then gives exactly `e^r e^-r = 1`), with the four coefficients fitted
//!    for the smallest maximum relative error on `|r| <= ln(2) / 2` (Lawson's iteration for
//!    the minimax rational `r O / E ~ tanh(r / 2)`, 1500 points, 50 digits; the fit is
//!    reproduced by `crates/elm-core/tools/fermi_minimax.py`). Its truncation error is
//!    1.7e-18 relative with the coefficients rounded to `f64` (the Padé coefficients give
//!    8.6e-16 at the same cost), far below the rounding of the arithmetic.
//! 3. `2^k P(r)` is formed by adding `k` to the exponent bits of `P(r)` (an integer addition
//!    of `k << 52`): exact, since `P(r)` lies in [0.8, 1.2] and the clamp keeps `k >= -1021`,
//!    so the product is a normal number.
//!
//! The Fermi function folds the division of the Padé form into its own: with `2^k p / q =
//! e^(-|x|)`, `f(x) = q / (q + 2^k p)` for `x >= 0` and `2^k p / (q + 2^k p)` for `x < 0`.
//! The denominator lies in [0.7, 2.5], so one division per value suffices and the relative
//! accuracy holds for large negative x too. Arguments below -708 are clamped (e^-708 is
//! within a factor 4 of the smallest normal number): `f(-inf)` is about 3e-308, `f(+inf)` is
//! exactly 1, and NaN propagates.
//!
//! # Error bound
//!
//! Measured against the platform's libm over [-700, 700] (and densely over [-1, 1]), the
//! relative error of [`exp_fast`] and of [`fermi`] stays below 1e-15, about 4.5 ulp (see the
//! unit tests). The output lies in [0, 1]; 1 is reached exactly from about x = 37 on. It is
//! monotone on a dense test grid for x <= 0; for x > 0, where `f` is within 1e-14 of 1,
//! rounding can make it step back by one ulp.
//!
//! # Determinism
//!
//! Every value is computed by the same sequence of IEEE operations: additions,
//! multiplications, fused multiply-adds (`f64::mul_add`, one rounding) and one division, in a
//! fixed order. The slice functions run that sequence on four lanes at a time, in AVX2
//! registers when the CPU has AVX2 and FMA (x86-64-v3, detected at run time through faer's
//! `pulp`), else on arrays; every path gives the bits of the scalar [`fermi`]. On a CPU
//! without FMA hardware `f64::mul_add` is computed in software (correctly rounded, slower),
//! so the bits are the same there too.

use crate::simd4::{
    FermiConsts, Ops4, OpsKernel, dispatch_ops, fermi_finish, fermi_pade, fermi_reduce,
};

/// log2(e).
pub(crate) const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// High part of ln 2 (fdlibm's `ln2_hi`): its low 32 bits are zero, so `k * LN2_HI` is exact.
pub(crate) const LN2_HI: f64 = 6.931_471_803_691_238e-1;
/// Low part of ln 2 (fdlibm's `ln2_lo`).
pub(crate) const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
pub(crate) const SHIFT: f64 = 6_755_399_441_055_744.0;
/// Arguments below -708 are clamped (e^-708 is within a factor 4 of the smallest normal).
pub(crate) const CLAMP: f64 = 708.0;
/// `e_2, e_1` of `E(s) = 1 + e_1 s + e_2 s^2` (Horner order; Padé: 1/1008, 1/9).
pub(crate) const C_EVEN: [f64; 2] = [9.917_565_509_726_678e-4, 1.111_080_413_055_373e-1];
/// `o_2, o_1` of `O(s) = 1/2 + o_1 s + o_2 s^2` (Horner order; Padé: 1/30240, 1/72).
pub(crate) const C_ODD: [f64; 2] = [3.304_322_101_710_475e-5, 1.388_735_398_610_302_2e-2];

/// `-|x|`: sets the sign bit (one bitwise OR).
#[inline(always)]
fn neg_abs(x: f64) -> f64 {
    f64::from_bits(x.to_bits() | (1 << 63))
}

/// Range reduction `y = k ln 2 + r`, `|r| <= ln(2) / 2`, for `y <= 0`; returns `r` and
/// `k << 52` (the step of the exponent bits).
#[inline(always)]
fn reduce(y: f64) -> (f64, u64) {
    // `f64::max` would swallow NaN; this comparison lets it through (and compiles to `maxpd`).
    let y = if -CLAMP > y { -CLAMP } else { y };
    let shifted = y.mul_add(LOG2_E, SHIFT);
    let k = shifted - SHIFT;
    let r = k.mul_add(-LN2_HI, y);
    let r = k.mul_add(-LN2_LO, r);
    // The low 12 bits of SHIFT are zero, so `bits(shifted) << 52` is `k << 52`.
    (r, shifted.to_bits() << 52)
}

/// `(P(r), P(-r))` with `e^r ~ P(r) / P(-r)` (the fitted [5/5] form of the module docs).
#[inline(always)]
fn pade(r: f64) -> (f64, f64) {
    let s = r * r;
    let e = s.mul_add(C_EVEN[0], C_EVEN[1]).mul_add(s, 1.0);
    let d = s.mul_add(C_ODD[0], C_ODD[1]).mul_add(s, 0.5);
    (r.mul_add(d, e), (-r).mul_add(d, e))
}

/// `p 2^k` given `k52 = k << 52`, by adding k to the exponent bits of `p`: exact, as `p` lies
/// in [0.8, 1.2] and `k >= -1021` (the clamp), so the result stays a normal number.
#[inline(always)]
fn scale_pow2(p: f64, k52: u64) -> f64 {
    f64::from_bits(p.to_bits().wrapping_add(k52))
}

/// `e^x` to within about 1e-15 relative for |x| <= 708; inputs below -708 are clamped, and
/// above 708 it overflows to infinity.
#[inline(always)]
pub fn exp_fast(x: f64) -> f64 {
    let (r, k52) = reduce(neg_abs(x));
    let (p, q) = pade(r);
    // e^(-|x|) = 2^k p / q.
    let small = scale_pow2(p, k52);
    if x >= 0.0 { q / small } else { small / q }
}

/// The Fermi (logistic) function `1 / (1 + e^(-x))` of Eq. 1 (one division per value; see the
/// module docs for the algorithm and its error bound).
#[inline(always)]
pub fn fermi(x: f64) -> f64 {
    let (r, k52) = reduce(neg_abs(x));
    let (p, q) = pade(r);
    let small = scale_pow2(p, k52);
    // Select on the sign bit (what `blendvpd` reads): -0.0 takes `small`, which equals `q`
    // there.
    let num = if (x.to_bits() as i64) < 0 { small } else { q };
    num / (q + small)
}

/// Applies [`fermi`] to every element, four lanes at a time with the best instruction set of
/// the CPU (see the module docs); the bits equal those of the scalar [`fermi`] on every path.
pub fn fermi_in_place(values: &mut [f64]) {
    struct K<'a>(&'a mut [f64]);
    impl OpsKernel for K<'_> {
        type Output = ();
        #[inline(always)]
        fn run<O: Ops4>(self, o: O) {
            fermi_slice(o, self.0);
        }
    }
    dispatch_ops(K(values));
}

/// `values[j] = fermi(values[j] + offset[j])`, the bias-and-squash step of a hidden layer
/// (same paths and bits as [`fermi_in_place`]).
///
/// # Panics
/// If the slices differ in length.
#[track_caller]
pub fn fermi_with_offset_in_place(values: &mut [f64], offset: &[f64]) {
    assert_eq!(
        values.len(),
        offset.len(),
        "fermi_with_offset_in_place: lengths differ"
    );
    struct K<'a>(&'a mut [f64], &'a [f64]);
    impl OpsKernel for K<'_> {
        type Output = ();
        #[inline(always)]
        fn run<O: Ops4>(self, o: O) {
            for (v, off) in self.0.iter_mut().zip(self.1) {
                *v += *off;
            }
            fermi_slice(o, self.0);
        }
    }
    dispatch_ops(K(values, offset));
}

/// [`fermi`] over a slice, sixteen values (four vectors) at a time, operation by operation
/// over the four vectors (the chain of one value is long; interleaving four hides part of
/// its latency). The last partial group is padded; a value's bits do not depend on its lane.
#[inline(always)]
pub(crate) fn fermi_slice<O: Ops4>(o: O, values: &mut [f64]) {
    let c = FermiConsts::get();
    let mut chunks = values.chunks_exact_mut(16);
    for chunk in &mut chunks {
        let mut x = [o.splat(0.0); 4];
        for (xv, src) in x.iter_mut().zip(chunk.chunks_exact(4)) {
            *xv = o.load(src.try_into().expect("four values"));
        }
        let f = fermi4(o, c, x);
        for (dst, fv) in chunk.chunks_exact_mut(4).zip(f) {
            dst.copy_from_slice(&o.store(fv));
        }
    }
    let rest = chunks.into_remainder();
    if !rest.is_empty() {
        let mut x = [o.splat(0.0); 4];
        for (i, xv) in x.iter_mut().enumerate() {
            *xv = o.load_partial(rest.get(4 * i..).map_or(&[][..], |s| &s[..s.len().min(4)]));
        }
        let f = fermi4(o, c, x);
        for (i, v) in rest.iter_mut().enumerate() {
            *v = o.store(f[i / 4])[i % 4];
        }
    }
}

/// The three stages on four vectors.
#[inline(always)]
pub(crate) fn fermi4<O: Ops4>(o: O, c: &FermiConsts, x: [O::V; 4]) -> [O::V; 4] {
    let (r, k52) = fermi_reduce(o, c, x);
    let (p, q) = fermi_pade(o, c, r);
    fermi_finish(o, x, k52, p, q)
}

/// A computation to be compiled for the best SIMD instruction set available at run time.
pub(crate) trait Kernel {
    /// Its result.
    type Output;
    /// Runs it; everything it calls must be `#[inline(always)]` to get the SIMD features.
    fn run(self) -> Self::Output;
}

/// Runs `kernel` compiled for the best SIMD instruction set available at run time (on x86-64:
/// AVX2 + FMA, pulp's `V3`, when present, else SSE2). LLVM never contracts a separate
/// product and sum into a fused multiply-add on its own, so the instruction set changes the
/// vector width only, never the bits.
#[inline(always)]
pub(crate) fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    use faer::traits::pulp::{Arch, Simd, WithSimd};
    struct Op<K>(K);
    impl<K: Kernel> WithSimd for Op<K> {
        type Output = K::Output;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _simd: S) -> K::Output {
            self.0.run()
        }
    }
    Arch::new().dispatch(Op(kernel))
}

#[cfg(test)]
mod tests;
