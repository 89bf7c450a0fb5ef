//! The Fermi function `f(x) = 1 / (1 + e^(-x))` of Eq. 1, with a polynomial `exp` that LLVM
//! vectorises.
//!
//! `exp(x)` is reduced to `2^k e^r` with `k = round(x / ln 2)` and `|r| <= ln(2) / 2`
//! (Cody-Waite split of ln 2), `e^r` is the [6/6] Padé approximant `P(r) / P(-r)` (truncation
//! error below 2e-19 relative), and `2^k` is assembled from its exponent bits. Measured against the
//! platform's libm over [-700, 700], the relative error of [`exp_fast`] and of [`fermi`] stays
//! below 1e-15 (see the unit tests), with and without fused multiply-adds. The Fermi function
//! evaluates `e^(-|x|)` only, so it never overflows; NaN propagates.

use faer::traits::pulp::{Arch, Simd, WithSimd};

const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// High part of ln 2 (fdlibm's `ln2_hi`): its low 32 bits are zero, so `k * LN2_HI` is exact.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
/// Low part of ln 2 (fdlibm's `ln2_lo`).
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// Arguments below -708 are clamped (e^-708 is within a factor 4 of the smallest normal).
const CLAMP: f64 = 708.0;

/// Multiply-add `a * b + c`: fused (one rounding) where the CPU has FMA, else two roundings.
pub(crate) trait Arith: Copy {
    /// `a * b + c`.
    fn mla(a: f64, b: f64, c: f64) -> f64;
}

/// Separate multiply and add (portable, also what the scalar [`fermi`] uses).
#[derive(Clone, Copy)]
pub(crate) struct Plain;

impl Arith for Plain {
    #[inline(always)]
    fn mla(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// Fused multiply-add; only used inside an FMA-enabled [`dispatch`].
#[derive(Clone, Copy)]
pub(crate) struct Fused;

impl Arith for Fused {
    #[inline(always)]
    fn mla(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// Range reduction `x = k ln 2 + r`, `|r| <= ln(2) / 2`, for `x <= 0`; returns `(r, 2^k)`.
#[inline(always)]
fn reduce<A: Arith>(x: f64) -> (f64, f64) {
    // `f64::max` would swallow NaN; a comparison lets it through.
    let x = if x < -CLAMP { -CLAMP } else { x };
    let shifted = A::mla(x, LOG2_E, SHIFT);
    let k = shifted - SHIFT;
    let r = A::mla(-k, LN2_LO, A::mla(-k, LN2_HI, x));
    // k is in [-1022, 0]: the biased exponent k + 1023 is a normal number's.
    let k_bits = shifted.to_bits().wrapping_sub(SHIFT.to_bits());
    let two_k = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    (r, two_k)
}

/// The [6/6] Padé approximant of `e^r`: returns `(P(r), P(-r))` with `e^r ~ P(r) / P(-r)`.
/// Its truncation error for `|r| <= ln(2) / 2` is below 2e-19 relative.
#[inline(always)]
fn pade<A: Arith>(r: f64) -> (f64, f64) {
    let s = r * r;
    let even = A::mla(
        A::mla(A::mla(s, 1.0 / 665_280.0, 1.0 / 792.0), s, 5.0 / 44.0),
        s,
        1.0,
    );
    let odd = r * A::mla(A::mla(s, 1.0 / 15_840.0, 1.0 / 66.0), s, 0.5);
    (even + odd, even - odd)
}

/// `e^x` to within about 1e-15 relative for |x| <= 708; inputs below -708 are clamped, and
/// above 708 it overflows to infinity.
#[inline(always)]
pub fn exp_fast(x: f64) -> f64 {
    let (r, two_k) = reduce::<Plain>(-x.abs());
    let (p, q) = pade::<Plain>(r);
    // e^(-|x|) = 2^k p / q.
    if x >= 0.0 {
        q / (two_k * p)
    } else {
        two_k * p / q
    }
}

/// The Fermi function with a chosen multiply-add.
///
/// With `e^(-|x|) = 2^k P / Q` (k <= 0), `f(x) = Q / (Q + 2^k P)` for `x >= 0` and
/// `2^k P / (Q + 2^k P)` for `x < 0`: the denominator lies in [0.7, 2.5] for every x, so
/// nothing overflows and the relative accuracy holds for large negative x too.
#[inline(always)]
pub(crate) fn fermi_with<A: Arith>(x: f64) -> f64 {
    let (r, two_k) = reduce::<A>(-x.abs());
    let (p, q) = pade::<A>(r);
    let small = two_k * p;
    let num = if x >= 0.0 { q } else { small };
    num / (q + small)
}

/// The Fermi (logistic) function `1 / (1 + e^(-x))` of Eq. 1 (one division per value).
#[inline(always)]
pub fn fermi(x: f64) -> f64 {
    fermi_with::<Plain>(x)
}

/// Applies [`fermi`] to every element. The loop is compiled for the best instruction set the
/// CPU offers (AVX2 + FMA on x86-64 when present, chosen at run time through faer's `pulp`);
/// with FMA the multiply-adds are fused, so the bits can differ from the scalar [`fermi`] in
/// the last place (the accuracy bound is the same).
#[inline]
pub fn fermi_in_place(values: &mut [f64]) {
    struct K<'a>(&'a mut [f64]);
    impl Kernel for K<'_> {
        type Output = ();
        #[inline(always)]
        fn run<A: Arith>(self) {
            fermi_slice::<A>(self.0);
        }
    }
    dispatch(K(values));
}

/// `values[j] = fermi(values[j] + offset[j])`, the bias-and-squash step of a hidden layer
/// (same instruction-set choice as [`fermi_in_place`]).
///
/// # Panics
/// If the slices differ in length.
#[inline]
#[track_caller]
pub fn fermi_with_offset_in_place(values: &mut [f64], offset: &[f64]) {
    assert_eq!(
        values.len(),
        offset.len(),
        "fermi_with_offset_in_place: lengths differ"
    );
    struct K<'a>(&'a mut [f64], &'a [f64]);
    impl Kernel for K<'_> {
        type Output = ();
        #[inline(always)]
        fn run<A: Arith>(self) {
            for (v, o) in self.0.iter_mut().zip(self.1) {
                *v += *o;
            }
            fermi_slice::<A>(self.0);
        }
    }
    dispatch(K(values, offset));
}

/// [`fermi`] over a slice, for use inside [`dispatch`].
#[inline(always)]
pub(crate) fn fermi_slice<A: Arith>(values: &mut [f64]) {
    // Sixteen independent lanes per iteration: four AVX2 vectors in flight hide the latency
    // of the dependent chain.
    let mut chunks = values.chunks_exact_mut(LANES);
    for chunk in &mut chunks {
        for v in chunk.iter_mut() {
            *v = fermi_with::<A>(*v);
        }
    }
    for v in chunks.into_remainder() {
        *v = fermi_with::<A>(*v);
    }
}

/// Elements processed together by the slice loops.
const LANES: usize = 16;

/// A computation compiled once per multiply-add flavour.
pub(crate) trait Kernel {
    /// Its result.
    type Output;
    /// Runs it; everything it calls must be `#[inline(always)]` to get the SIMD features.
    fn run<A: Arith>(self) -> Self::Output;
}

/// Runs `kernel` compiled for the best SIMD instruction set available at run time: on
/// x86-64 with AVX2 + FMA (pulp's `V3`) with fused multiply-adds, else portably.
#[inline(always)]
pub(crate) fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    struct Op<K, A>(K, A);
    impl<K: Kernel, A: Arith> WithSimd for Op<K, A> {
        type Output = K::Output;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _simd: S) -> K::Output {
            self.0.run::<A>()
        }
    }
    let arch = Arch::new();
    if has_fma(arch) {
        arch.dispatch(Op(kernel, Fused))
    } else {
        arch.dispatch(Op(kernel, Plain))
    }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_fma(arch: Arch) -> bool {
    // pulp's V3 (and V4) levels require FMA.
    !matches!(arch, Arch::Scalar)
}

#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn has_fma(_arch: Arch) -> bool {
    false
}

#[cfg(test)]
mod tests;
