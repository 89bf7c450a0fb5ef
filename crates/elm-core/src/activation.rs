//! The Fermi function `f(x) = 1 / (1 + e^(-x))` of Eq. 1, with a polynomial `exp` that LLVM
//! vectorises.
//!
//! `exp(x)` is reduced to `2^k e^r` with `k = round(x / ln 2)` and `|r| <= ln(2) / 2`
//! (Cody-Waite split of ln 2), `e^r` is the [6/6] Padé approximant `P(r) / P(-r)` (truncation
//! error below 2e-19 relative), and `2^k` is assembled from its exponent bits. Measured against the
//! platform's libm over [-700, 700], the relative error of [`exp_fast`] and of [`fermi`] stays
//! below 1e-15 (see the unit tests). Arguments are clamped to [-708, 708], which only matters
//! where the Fermi function is within 1e-307 of 0 or 1; NaN propagates.

use faer::traits::pulp::{Arch, Simd, WithSimd};

const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// High part of ln 2 (fdlibm's `ln2_hi`): its low 32 bits are zero, so `k * LN2_HI` is exact.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
/// Low part of ln 2 (fdlibm's `ln2_lo`).
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
/// 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;
const CLAMP: f64 = 708.0;

/// Range reduction `x = k ln 2 + r`, `|r| <= ln(2) / 2`; returns `(r, 2^k)`.
#[inline(always)]
fn reduce(x: f64) -> (f64, f64) {
    // `f64::clamp` lets NaN through (unlike `max`/`min`).
    let x = x.clamp(-CLAMP, CLAMP);
    let shifted = x * LOG2_E + SHIFT;
    let k = shifted - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // k is in [-1022, 1022]: the biased exponent k + 1023 is a normal number's.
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

/// `e^x` to within about 1e-15 relative for |x| <= 708; inputs outside are clamped.
#[inline(always)]
pub fn exp_fast(x: f64) -> f64 {
    let (r, two_k) = reduce(x);
    let (p, q) = pade(r);
    two_k * (p / q)
}

/// The Fermi (logistic) function `1 / (1 + e^(-x))` of Eq. 1, evaluated as
/// `Q / (Q + 2^k P)` with the Padé pair of `e^(-x)`: one division per value.
#[inline(always)]
pub fn fermi(x: f64) -> f64 {
    let (r, two_k) = reduce(-x);
    let (p, q) = pade(r);
    q / (q + two_k * p)
}

/// Applies [`fermi`] to every element. The loop is compiled for the best instruction set the
/// CPU offers (AVX2 on x86-64 when present, chosen at run time through faer's `pulp`); the
/// arithmetic is the same plain multiply-add sequence on every path, so the bits do not depend
/// on the instruction set.
#[inline]
pub fn fermi_in_place(values: &mut [f64]) {
    dispatch(
        #[inline(always)]
        || fermi_slice(values),
    );
}

/// `values[j] = fermi(values[j] + offset[j])`, the bias-and-squash step of a hidden layer.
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
    dispatch(
        #[inline(always)]
        || {
            for (v, o) in values.iter_mut().zip(offset) {
                *v += *o;
            }
            fermi_slice(values);
        },
    );
}

/// [`fermi`] over a slice, for use inside [`dispatch`].
#[inline(always)]
pub(crate) fn fermi_slice(values: &mut [f64]) {
    // Sixteen independent lanes per iteration: four AVX2 vectors in flight hide the latency
    // of the Horner chain.
    let mut chunks = values.chunks_exact_mut(LANES);
    for chunk in &mut chunks {
        for v in chunk.iter_mut() {
            *v = fermi(*v);
        }
    }
    for v in chunks.into_remainder() {
        *v = fermi(*v);
    }
}

/// Elements processed together by the slice loops.
pub(crate) const LANES: usize = 16;

/// Runs `op` compiled for the best SIMD instruction set available at run time. Everything
/// `op` calls must be `#[inline(always)]` to benefit.
#[inline(always)]
pub(crate) fn dispatch<R>(op: impl FnOnce() -> R) -> R {
    struct Op<F>(F);
    impl<R, F: FnOnce() -> R> WithSimd for Op<F> {
        type Output = R;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _simd: S) -> R {
            (self.0)()
        }
    }
    Arch::new().dispatch(Op(op))
}

#[cfg(test)]
mod tests;
