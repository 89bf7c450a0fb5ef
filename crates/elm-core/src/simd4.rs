//! Four-lane `f64` arithmetic for the element-wise kernels, on plain arrays (any CPU) or on
//! AVX2 + FMA registers (x86-64, through `pulp`'s safe `V3` token), and the Fermi function
//! written once over it.
//!
//! Every operation is one IEEE operation per lane (a fused multiply-add counts as one, with
//! one rounding: `f64::mul_add` on arrays), so both implementations give the bits of the
//! scalar [`crate::fermi`] and of each other. The explicit registers exist because LLVM, left
//! to vectorise array code inside a larger loop, sometimes builds its vectors across the wrong
//! dimension (scalar or shuffled code); their type is `__m256d` itself, since with a struct of
//! four `f64` (pulp's `f64x4`) LLVM split the values into scalars and regrouped them.

#[cfg(target_arch = "x86_64")]
use core::arch::x86_64::__m256d;

#[cfg(target_arch = "x86_64")]
use faer::traits::pulp::{Simd, WithSimd, cast, x86::V3};

use crate::activation::{C_EVEN, C_ODD, CLAMP, Kernel, LN2_HI, LN2_LO, LOG2_E, SHIFT, dispatch};

/// A computation generic over the four-lane operations, run by [`dispatch_ops`].
pub(crate) trait OpsKernel {
    /// Its result.
    type Output;
    /// Runs it with `o`; everything it calls must be `#[inline(always)]`.
    fn run<O: Ops4>(self, o: O) -> Self::Output;
}

/// Runs `kernel` with AVX2 registers ([`V3`]) when the CPU has AVX2 and FMA, else with
/// [`Portable`] arrays compiled for the best instruction set `pulp` finds. Same bits on
/// every path.
#[inline(always)]
pub(crate) fn dispatch_ops<K: OpsKernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = V3::try_new() {
        struct Op<K>(V3, K);
        impl<K: OpsKernel> WithSimd for Op<K> {
            type Output = K::Output;
            #[inline(always)]
            fn with_simd<S: Simd>(self, _simd: S) -> K::Output {
                self.1.run(self.0)
            }
        }
        return Simd::vectorize(v3, Op(v3, kernel));
    }
    struct P<K>(K);
    impl<K: OpsKernel> Kernel for P<K> {
        type Output = K::Output;
        #[inline(always)]
        fn run(self) -> K::Output {
            self.0.run(Portable)
        }
    }
    dispatch(P(kernel))
}

/// Lane-wise operations on four `f64` values.
pub(crate) trait Ops4: Copy {
    /// Four values.
    type V: Copy;
    fn splat(self, x: f64) -> Self::V;
    fn load(self, a: &[f64; 4]) -> Self::V;
    /// The (at most four) values of `s`, padded with zeros.
    fn load_partial(self, s: &[f64]) -> Self::V;
    fn store(self, v: Self::V) -> [f64; 4];
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    fn sub(self, a: Self::V, b: Self::V) -> Self::V;
    fn mul(self, a: Self::V, b: Self::V) -> Self::V;
    fn div(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a * b + c` with one rounding.
    fn fma(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// `if lo > x { lo } else { x }`: a NaN in `x` passes through.
    fn max_lo(self, lo: Self::V, x: Self::V) -> Self::V;
    /// `-x`.
    fn neg(self, x: Self::V) -> Self::V;
    /// `-|x|`, given `sign` = four times `-0.0` (the sign bit set by a bitwise or).
    fn neg_abs(self, x: Self::V, sign: Self::V) -> Self::V;
    /// Lanes whose `sign_of` has the sign bit set take `neg`, the others `pos`.
    fn select_sign(self, sign_of: Self::V, neg: Self::V, pos: Self::V) -> Self::V;
    /// `k << 52` (as bits) from `shifted = SHIFT + k`: the low 12 bits of `SHIFT` are zero,
    /// so `bits(shifted) << 52` is `k << 52` modulo 2^64.
    fn exponent_step(self, shifted: Self::V) -> Self::V;
    /// `p 2^k` given `k52 = k << 52` (as bits), by an integer addition to the exponent bits:
    /// exact while the result is a normal number.
    fn scale_pow2(self, p: Self::V, k52: Self::V) -> Self::V;
}

/// `[f(0), f(1), f(2), f(3)]`, inlined.
#[inline(always)]
fn lanes(f: impl Fn(usize) -> f64) -> [f64; 4] {
    [f(0), f(1), f(2), f(3)]
}

/// [`Ops4`] on arrays.
#[derive(Clone, Copy)]
pub(crate) struct Portable;

impl Ops4 for Portable {
    type V = [f64; 4];
    #[inline(always)]
    fn splat(self, x: f64) -> [f64; 4] {
        [x; 4]
    }
    #[inline(always)]
    fn load(self, a: &[f64; 4]) -> [f64; 4] {
        *a
    }
    #[inline(always)]
    fn load_partial(self, s: &[f64]) -> [f64; 4] {
        lanes(|k| s.get(k).copied().unwrap_or(0.0))
    }
    #[inline(always)]
    fn store(self, v: [f64; 4]) -> [f64; 4] {
        v
    }
    #[inline(always)]
    fn add(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        lanes(|k| a[k] + b[k])
    }
    #[inline(always)]
    fn sub(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        lanes(|k| a[k] - b[k])
    }
    #[inline(always)]
    fn mul(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        lanes(|k| a[k] * b[k])
    }
    #[inline(always)]
    fn div(self, a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        lanes(|k| a[k] / b[k])
    }
    #[inline(always)]
    fn fma(self, a: [f64; 4], b: [f64; 4], c: [f64; 4]) -> [f64; 4] {
        lanes(|k| a[k].mul_add(b[k], c[k]))
    }
    #[inline(always)]
    fn max_lo(self, lo: [f64; 4], x: [f64; 4]) -> [f64; 4] {
        lanes(|k| if lo[k] > x[k] { lo[k] } else { x[k] })
    }
    #[inline(always)]
    fn neg(self, x: [f64; 4]) -> [f64; 4] {
        lanes(|k| -x[k])
    }
    #[inline(always)]
    fn neg_abs(self, x: [f64; 4], sign: [f64; 4]) -> [f64; 4] {
        lanes(|k| f64::from_bits(x[k].to_bits() | sign[k].to_bits()))
    }
    #[inline(always)]
    fn select_sign(self, sign_of: [f64; 4], neg: [f64; 4], pos: [f64; 4]) -> [f64; 4] {
        lanes(|k| {
            if (sign_of[k].to_bits() as i64) < 0 {
                neg[k]
            } else {
                pos[k]
            }
        })
    }
    #[inline(always)]
    fn exponent_step(self, shifted: [f64; 4]) -> [f64; 4] {
        lanes(|k| f64::from_bits(shifted[k].to_bits() << 52))
    }
    #[inline(always)]
    fn scale_pow2(self, p: [f64; 4], k52: [f64; 4]) -> [f64; 4] {
        lanes(|k| f64::from_bits(p[k].to_bits().wrapping_add(k52[k].to_bits())))
    }
}

#[cfg(target_arch = "x86_64")]
impl Ops4 for V3 {
    // The register type itself (LLVM's `<4 x double>`): with pulp's `f64x4`, a plain struct
    // of four `f64`, LLVM split the values into scalars and regrouped them across vectors
    // (shuffles on every stage).
    type V = __m256d;
    #[inline(always)]
    fn splat(self, x: f64) -> __m256d {
        self.avx._mm256_set1_pd(x)
    }
    #[inline(always)]
    fn load(self, a: &[f64; 4]) -> __m256d {
        cast(*a)
    }
    #[inline(always)]
    fn load_partial(self, s: &[f64]) -> __m256d {
        // A masked load (`vmaskmovpd`): a copy into a padded buffer would call `memcpy`.
        cast(Simd::partial_load_f64s(self, s))
    }
    #[inline(always)]
    fn store(self, v: __m256d) -> [f64; 4] {
        cast(v)
    }
    #[inline(always)]
    fn add(self, a: __m256d, b: __m256d) -> __m256d {
        self.avx._mm256_add_pd(a, b)
    }
    #[inline(always)]
    fn sub(self, a: __m256d, b: __m256d) -> __m256d {
        self.avx._mm256_sub_pd(a, b)
    }
    #[inline(always)]
    fn mul(self, a: __m256d, b: __m256d) -> __m256d {
        self.avx._mm256_mul_pd(a, b)
    }
    #[inline(always)]
    fn div(self, a: __m256d, b: __m256d) -> __m256d {
        self.avx._mm256_div_pd(a, b)
    }
    #[inline(always)]
    fn fma(self, a: __m256d, b: __m256d, c: __m256d) -> __m256d {
        self.fma._mm256_fmadd_pd(a, b, c)
    }
    #[inline(always)]
    fn max_lo(self, lo: __m256d, x: __m256d) -> __m256d {
        // `maxpd a, b` returns `a > b ? a : b`: the second operand when either is NaN.
        self.avx._mm256_max_pd(lo, x)
    }
    #[inline(always)]
    fn neg(self, x: __m256d) -> __m256d {
        self.avx._mm256_xor_pd(x, self.avx._mm256_set1_pd(-0.0))
    }
    #[inline(always)]
    fn neg_abs(self, x: __m256d, sign: __m256d) -> __m256d {
        self.avx._mm256_or_pd(x, sign)
    }
    #[inline(always)]
    fn select_sign(self, sign_of: __m256d, neg: __m256d, pos: __m256d) -> __m256d {
        // `blendvpd` reads the sign bit of each mask lane.
        self.avx._mm256_blendv_pd(pos, neg, sign_of)
    }
    #[inline(always)]
    fn exponent_step(self, shifted: __m256d) -> __m256d {
        cast(self.avx2._mm256_slli_epi64::<52>(cast(shifted)))
    }
    #[inline(always)]
    fn scale_pow2(self, p: __m256d, k52: __m256d) -> __m256d {
        cast(self.avx2._mm256_add_epi64(cast(p), cast(k52)))
    }
}

/// The constants of the Fermi function, each four times, aligned for full-width loads.
///
/// The stages read them from memory ([`FermiConsts::get`] hides the values from the
/// optimiser): a 256-bit memory operand folds into the arithmetic instruction, whereas a
/// known splat constant is materialised by a broadcast instruction before each use when the
/// registers are all taken (about fifteen per group of neurons).
#[repr(C, align(32))]
pub(crate) struct FermiConsts {
    sign: [f64; 4],
    neg_clamp: [f64; 4],
    log2_e: [f64; 4],
    shift: [f64; 4],
    neg_ln2_hi: [f64; 4],
    neg_ln2_lo: [f64; 4],
    even: [[f64; 4]; 2],
    odd: [[f64; 4]; 2],
    half: [f64; 4],
    one: [f64; 4],
}

static FERMI_CONSTS: FermiConsts = FermiConsts {
    sign: [-0.0; 4],
    neg_clamp: [-CLAMP; 4],
    log2_e: [LOG2_E; 4],
    shift: [SHIFT; 4],
    neg_ln2_hi: [-LN2_HI; 4],
    neg_ln2_lo: [-LN2_LO; 4],
    even: [[C_EVEN[0]; 4], [C_EVEN[1]; 4]],
    odd: [[C_ODD[0]; 4], [C_ODD[1]; 4]],
    half: [0.5; 4],
    one: [1.0; 4],
};

impl FermiConsts {
    /// The constants, behind a reference the optimiser cannot see through.
    #[inline(always)]
    pub(crate) fn get() -> &'static FermiConsts {
        std::hint::black_box(&FERMI_CONSTS)
    }
}

// The stages below use index loops, not `array::map` or `array::from_fn`: those are not
// inlined into the AVX2 context, and the intrinsics inside their closures become calls.

/// The first stage of the Fermi function on `N` vectors: `(r, k << 52)` with
/// `-|x| = k ln 2 + r` (see [`crate::activation`] for the algorithm). Operation by operation
/// over the vectors, so that independent operations follow each other (a CPU whose
/// floating-point scheduler holds few operations, as AMD Zen 1's, looks only a short way
/// ahead).
#[inline(always)]
pub(crate) fn fermi_reduce<O: Ops4, const N: usize>(
    o: O,
    c: &FermiConsts,
    x: [O::V; N],
) -> ([O::V; N], [O::V; N]) {
    let mut y = x;
    for v in &mut y {
        *v = o.max_lo(o.load(&c.neg_clamp), o.neg_abs(*v, o.load(&c.sign)));
    }
    let mut shifted = y;
    for v in &mut shifted {
        *v = o.fma(*v, o.load(&c.log2_e), o.load(&c.shift));
    }
    let mut k = shifted;
    for v in &mut k {
        *v = o.sub(*v, o.load(&c.shift));
    }
    let mut r = y;
    for i in 0..N {
        r[i] = o.fma(k[i], o.load(&c.neg_ln2_hi), y[i]);
    }
    for i in 0..N {
        r[i] = o.fma(k[i], o.load(&c.neg_ln2_lo), r[i]);
    }
    let mut k52 = shifted;
    for v in &mut k52 {
        *v = o.exponent_step(*v);
    }
    (r, k52)
}

/// The second stage: `(P(r), P(-r))` of the fitted [5/5] form, operation by operation over
/// the vectors.
#[inline(always)]
pub(crate) fn fermi_pade<O: Ops4, const N: usize>(
    o: O,
    c: &FermiConsts,
    r: [O::V; N],
) -> ([O::V; N], [O::V; N]) {
    let mut s = r;
    for v in &mut s {
        *v = o.mul(*v, *v);
    }
    let mut e = s;
    let mut d = s;
    for i in 0..N {
        e[i] = o.fma(s[i], o.load(&c.even[0]), o.load(&c.even[1]));
        d[i] = o.fma(s[i], o.load(&c.odd[0]), o.load(&c.odd[1]));
    }
    for i in 0..N {
        e[i] = o.fma(e[i], s[i], o.load(&c.one));
        d[i] = o.fma(d[i], s[i], o.load(&c.half));
    }
    let mut p = e;
    let mut q = e;
    for i in 0..N {
        p[i] = o.fma(r[i], d[i], e[i]);
        q[i] = o.fma(o.neg(r[i]), d[i], e[i]);
    }
    (p, q)
}

/// The last stage: `f(x) = num / (q + 2^k p)` with `num = 2^k p` for negative `x`, else `q`.
#[inline(always)]
pub(crate) fn fermi_finish<O: Ops4, const N: usize>(
    o: O,
    x: [O::V; N],
    k52: [O::V; N],
    p: [O::V; N],
    q: [O::V; N],
) -> [O::V; N] {
    let mut small = p;
    for i in 0..N {
        small[i] = o.scale_pow2(p[i], k52[i]);
    }
    let mut f = x;
    for i in 0..N {
        let num = o.select_sign(x[i], small[i], q[i]);
        f[i] = o.div(num, o.add(q[i], small[i]));
    }
    f
}
