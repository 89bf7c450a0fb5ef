//! The Fermi function `f(x) = 1 / (1 + e^(-x))` of Eq. 1, with a polynomial `exp` that LLVM
//! vectorises.
//!
//! # The algorithm
//!
//! 1. Range reduction (Cody-Waite): `x = k ln 2 + r` with `k = round(x / ln 2)` and
//!    `|r| <= ln(2) / 2`. `k` is rounded by adding and subtracting 1.5 * 2^52, and `k ln 2` is
//!    subtracted in two parts: `k * LN2_HI` is exact (the low 32 bits of `LN2_HI` are zero and
//!    |k| <= 1022), so `r` carries only the rounding of the `LN2_LO` term.
//! 2. `e^r` is the [6/6] Padé approximant `P(r) / P(-r)`, `P(r) = E(r^2) + r O(r^2)`: the even and
//!    odd parts give numerator and denominator from one set of products. Its truncation error for
//!    `|r| <= ln(2) / 2` is below 2e-19 relative, far below the rounding of the arithmetic.
//! 3. `2^k` is assembled from its exponent bits (k + 1023 shifted into place).
//!
//! The Fermi function evaluates `e^(-|x|) = 2^k P / Q` only (k <= 0, so nothing overflows) and
//! folds the Padé division into its own: `f(x) = Q / (Q + 2^k P)` for `x >= 0`, `2^k P / (Q +
//! 2^k P)` for `x < 0`. The denominator lies in [0.7, 2.5], so one division per value suffices
//! and the relative accuracy holds for large negative x too. Arguments below -708 are clamped (e^-708
//! is within a factor 4 of the smallest normal number): `f(-inf)` is about 3e-308, `f(+inf)` is
//! exactly 1, and NaN propagates.
//!
//! # Error bound
//!
//! Measured against the platform's libm over [-700, 700] (and densely over [-1, 1]), the relative
//! error of [`exp_fast`] and of [`fermi`] stays below 1e-15, about 4.5 ulp (see the unit tests).
//! The output lies in [0, 1]; 1 is reached exactly from about x = 37 on. It is monotone on a
//! dense test grid for x <= 0; for x > 0, where `f` is within 1e-14 of 1, rounding can make it
//! step back by one ulp (`f(x) = 1 - f(-x)` would be monotone there, but its extra dependent
//! operation after the division cost 9% of the closed-loop step).
//!
//! # Determinism
//!
//! Only IEEE additions, multiplications and one division are used, each in a fixed order, and no
//! fused multiply-adds: Rust never contracts `a * b + c` on its own. The slice functions are
//! compiled for AVX2 when the CPU has it (chosen at run time through faer's `pulp`), but they
//! compute the same operations on every element, so every code path gives the same bits as the
//! scalar [`fermi`].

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

/// `-|x|`: sets the sign bit (one bitwise OR).
#[inline(always)]
fn neg_abs(x: f64) -> f64 {
    f64::from_bits(x.to_bits() | (1 << 63))
}

/// Range reduction `x = k ln 2 + r`, `|r| <= ln(2) / 2`, for `x <= 0`; returns `(r, 2^k)`.
#[inline(always)]
fn reduce(x: f64) -> (f64, f64) {
    // `f64::max` would swallow NaN; this comparison lets it through (and compiles to `maxpd`).
    let x = if -CLAMP > x { -CLAMP } else { x };
    let shifted = x * LOG2_E + SHIFT;
    let k = shifted - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // k is in [-1022, 0]: the biased exponent k + 1023 is a normal number's.
    let k_bits = shifted.to_bits().wrapping_sub(SHIFT.to_bits());
    let two_k = f64::from_bits(k_bits.wrapping_add(1023) << 52);
    (r, two_k)
}

/// The [6/6] Padé approximant of `e^r`: returns `(P(r), P(-r))` with `e^r ~ P(r) / P(-r)`.
/// Its truncation error for `|r| <= ln(2) / 2` is below 2e-19 relative.
#[inline(always)]
fn pade(r: f64) -> (f64, f64) {
    let s = r * r;
    let even = ((s * (1.0 / 665_280.0) + 1.0 / 792.0) * s + 5.0 / 44.0) * s + 1.0;
    let odd = r * ((s * (1.0 / 15_840.0) + 1.0 / 66.0) * s + 0.5);
    (even + odd, even - odd)
}

/// `e^x` to within about 1e-15 relative for |x| <= 708; inputs below -708 are clamped, and
/// above 708 it overflows to infinity.
#[inline(always)]
pub fn exp_fast(x: f64) -> f64 {
    let (r, two_k) = reduce(neg_abs(x));
    let (p, q) = pade(r);
    // e^(-|x|) = 2^k p / q.
    if x >= 0.0 {
        q / (two_k * p)
    } else {
        two_k * p / q
    }
}

/// The Fermi (logistic) function `1 / (1 + e^(-x))` of Eq. 1 (one division per value; see the
/// module docs for the algorithm and its error bound).
#[inline(always)]
pub fn fermi(x: f64) -> f64 {
    let (r, two_k) = reduce(neg_abs(x));
    let (p, q) = pade(r);
    let small = two_k * p;
    // Select on the sign bit (what `blendvpd` reads): -0.0 takes `small`, which equals `q`
    // there.
    let num = if (x.to_bits() as i64) < 0 { small } else { q };
    num / (q + small)
}

/// Applies [`fermi`] to every element, compiled for the best instruction set the CPU offers
/// (AVX2 on x86-64 when present, chosen at run time through faer's `pulp`); the bits equal
/// those of the scalar [`fermi`] on every path.
#[inline]
pub fn fermi_in_place(values: &mut [f64]) {
    struct K<'a>(&'a mut [f64]);
    impl Kernel for K<'_> {
        type Output = ();
        #[inline(always)]
        fn run(self) {
            fermi_slice(self.0);
        }
    }
    dispatch(K(values));
}

/// `values[j] = fermi(values[j] + offset[j])`, the bias-and-squash step of a hidden layer
/// (same instruction-set choice and bits as [`fermi_in_place`]).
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
        fn run(self) {
            for (v, o) in self.0.iter_mut().zip(self.1) {
                *v += *o;
            }
            fermi_slice(self.0);
        }
    }
    dispatch(K(values, offset));
}

/// [`fermi`] on [`LANES`] values at once, stage by stage.
///
/// One value's chain of dependent operations is long (about 75 cycles with the division). If
/// the code is written value by value, the compiler emits the vectors one after another, and the
/// out-of-order window of a CPU that splits each AVX2 instruction in two (128-bit units, e.g.
/// AMD Zen 1) only reaches about two vectors ahead: the chain's latency is not hidden. Running
/// each stage for all lanes before the next one interleaves the independent vectors (measured
/// here: 30% faster than value by value). The operations per value are those of [`fermi`], so
/// the bits are the same.
#[inline(always)]
pub(crate) fn fermi_lanes(values: &mut [f64; LANES]) {
    let mut r = [0.0; LANES];
    let mut two_k = [0.0; LANES];
    for i in 0..LANES {
        (r[i], two_k[i]) = reduce(neg_abs(values[i]));
    }
    let mut p = [0.0; LANES];
    let mut q = [0.0; LANES];
    for i in 0..LANES {
        (p[i], q[i]) = pade(r[i]);
    }
    for i in 0..LANES {
        let small = two_k[i] * p[i];
        let num = if (values[i].to_bits() as i64) < 0 {
            small
        } else {
            q[i]
        };
        values[i] = num / (q[i] + small);
    }
}

/// [`fermi`] over a slice, for use inside [`dispatch`].
#[inline(always)]
pub(crate) fn fermi_slice(values: &mut [f64]) {
    let mut chunks = values.chunks_exact_mut(LANES);
    for chunk in &mut chunks {
        fermi_lanes(
            chunk
                .try_into()
                .expect("chunks_exact_mut gives LANES elements"),
        );
    }
    // The last partial group goes through the same lane code, padded (a value's bits do not
    // depend on its lane): value by value, its latency would not be hidden.
    let rest = chunks.into_remainder();
    if !rest.is_empty() {
        let mut v = [0.0; LANES];
        v[..rest.len()].copy_from_slice(rest);
        fermi_lanes(&mut v);
        rest.copy_from_slice(&v[..rest.len()]);
    }
}

/// Values the slice loops process together: four AVX2 vectors.
pub(crate) const LANES: usize = 16;

/// A computation to be compiled for the best SIMD instruction set available at run time.
pub(crate) trait Kernel {
    /// Its result.
    type Output;
    /// Runs it; everything it calls must be `#[inline(always)]` to get the SIMD features.
    fn run(self) -> Self::Output;
}

/// Runs `kernel` compiled for the best SIMD instruction set available at run time (on x86-64:
/// AVX2, pulp's `V3`, when present, else SSE2). The instruction set only changes the vector
/// width: no fused multiply-adds are generated, so the bits are the same on every path.
#[inline(always)]
pub(crate) fn dispatch<K: Kernel>(kernel: K) -> K::Output {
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
