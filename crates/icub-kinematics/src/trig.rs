//! A fast, deterministic `sin_cos` for joint angles, scalar and eight at a time.
//!
//! # The algorithm
//!
//! 1. Range reduction (Cody-Waite): `x = k pi/2 + r` with `k = round(x 2/pi)` and `|r| <= pi/4`
//!    (slightly more when `x 2/pi` rounds across a half). `k` is rounded by adding and
//!    subtracting 1.5 * 2^52, and `k pi/2` is subtracted in three parts `P1 + P2 + P3`: `k * P1`
//!    is exact (`P1` has 32 significant bits, |k| < 2^20), so `r` carries only the rounding of
//!    the two small terms, below 1e-21 absolute for |x| < 1e5.
//! 2. fdlibm's minimax polynomials on [-pi/4, pi/4] (`__kernel_sin`, `__kernel_cos`, truncation
//!    error below 2^-58): `sin r = r + r^3 S(r^2)`, `cos r = 1 - r^2/2 + r^4 C(r^2)`, with
//!    fdlibm's compensated `1 - r^2/2`. `S` and `C` (degree 5 in `r^2`) are evaluated in
//!    Estrin's scheme, `(a0 + z a1) + z^2 (a2 + z a3) + z^4 (a4 + z a5)`, each `a + z b` one
//!    fused multiply-add: three dependent levels instead of Horner's five, which matters because forward kinematics
//!    waits for these values (it is latency-bound, not throughput-bound).
//! 3. The quadrant `k mod 4` swaps and negates the pair with bit operations (no branches).
//!
//! # Error bound
//!
//! Against the platform's libm (which is correctly rounded or nearly so), measured on the unit
//! tests' grids (the tests assert twice these bounds, so that another platform's libm does not
//! fail them): at most 0.5 ulp of 1 (1.1e-16 absolute) and 1 ulp of the result over a dense grid
//! on [-4 pi, 4 pi] and next to every multiple of pi/4; at most 0.5 ulp of 1 for random
//! |x| < 1e5.
//! `sin(-x) = -sin(x)` and `cos(-x) = cos(x)` hold exactly, `sin^2 + cos^2` is within 4 ulp of
//! 1. For |x| >= 1e5 and for non-finite x, both functions return libm's `f64::sin_cos`.
//!
//! # Determinism
//!
//! Only IEEE additions, multiplications, fused multiply-adds where the code writes
//! `f64::mul_add` (the polynomials; hardware FMA or a correctly rounded software routine, the
//! same bits) and bit operations, each in a fixed order (Rust never contracts `a * b + c` on its
//! own). [`sin_cos_batch`] is compiled for AVX2 + FMA or SSE2 depending on the caller (see
//! `crate::simd`), and its lanes compute exactly what the scalar [`sin_cos`] computes, so every
//! path gives the same bits (tested).

use std::f64::consts::FRAC_PI_2;

/// pi/2 split into three parts: `P1` keeps the top 32 significant bits so that `k * P1` is exact
/// for |k| < 2^20; `P2` is the rest of the f64 `FRAC_PI_2`; `P3` = pi/2 - `FRAC_PI_2` (the f64
/// value of cos(`FRAC_PI_2`)).
const P1: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !((1_u64 << 21) - 1));
const P2: f64 = FRAC_PI_2 - P1;
const P3: f64 = 6.123_233_995_736_766e-17;

/// Minimax polynomial coefficients on [-pi/4, pi/4] from fdlibm's `__kernel_sin` and
/// `__kernel_cos` (Sun Microsystems, freely redistributable): sin r = r + r^3 (S0 + r^2 S1 + ..),
/// cos r = 1 - r^2 / 2 + r^4 (C0 + r^2 C1 + ..). Their truncation error is below 2^-58; the
/// agreement with libm is tested. (Written as the shortest decimals that round to the same f64
/// values.)
const S: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_006_8e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

/// sin r and cos r for |r| <= pi/4 (about): the polynomials in Estrin's scheme with fused
/// multiply-adds (`f64::mul_add`, the same bits with or without FMA hardware), with fdlibm's
/// compensated `1 - r^2 / 2`.
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = z4.mul_add(
        z.mul_add(S[5], S[4]),
        z2.mul_add(z.mul_add(S[3], S[2]), z.mul_add(S[1], S[0])),
    );
    let s = (r * z).mul_add(ps, r);
    let pc = z4.mul_add(
        z.mul_add(C[5], C[4]),
        z2.mul_add(z.mul_add(C[3], C[2]), z.mul_add(C[1], C[0])),
    );
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + z2.mul_add(pc, (1.0 - w) - hz);
    (s, c)
}

/// `(sin x, cos x)`; falls back to `f64::sin_cos` for |x| >= 1e5 and non-finite x.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    // Round to nearest by the 1.5 * 2^52 trick (no libm call without SSE4.1); the integer sits
    // in the low mantissa bits of `shifted`.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = x * std::f64::consts::FRAC_2_PI + SHIFT;
    let k = shifted - SHIFT;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let (s, c) = kernel(r);
    match shifted.to_bits() & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Number of angles [`sin_cos_batch`] takes at once.
pub(crate) const BATCH: usize = 8;

/// `sin_cos` of `BATCH` angles at once. Branch-free over the batch, so the compiler vectorises
/// it and the polynomial latencies of the angles overlap (a joint chain needs all its angles,
/// which do not depend on each other).
#[inline(always)]
pub(crate) fn sin_cos_batch(x: &[f64; BATCH]) -> ([f64; BATCH], [f64; BATCH]) {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let mut sin = [0.0; BATCH];
    let mut cos = [0.0; BATCH];
    for i in 0..BATCH {
        let shifted = x[i] * std::f64::consts::FRAC_2_PI + SHIFT;
        let k = shifted - SHIFT;
        let r = ((x[i] - k * P1) - k * P2) - k * P3;
        let (s, c) = kernel(r);
        // Quadrant k mod 4 without branches: odd k swaps sin and cos, k = 2, 3 negates sin,
        // k = 1, 2 negates cos.
        let bits = shifted.to_bits();
        let swap = 0_u64.wrapping_sub(bits & 1);
        let (s_bits, c_bits) = (s.to_bits(), c.to_bits());
        let sin_bits = (c_bits & swap) | (s_bits & !swap);
        let cos_bits = (s_bits & swap) | (c_bits & !swap);
        sin[i] = f64::from_bits(sin_bits ^ ((bits & 2) << 62));
        cos[i] = f64::from_bits(cos_bits ^ ((bits.wrapping_add(1) & 2) << 62));
    }
    // One branch-free test of the whole batch (`!(|x| < 1e5)` is also true for NaN), then the
    // rare libm fallback.
    if !x.iter().fold(true, |small, x| small & (x.abs() < 1e5)) {
        for i in 0..BATCH {
            if x[i].is_nan() || x[i].abs() >= 1e5 {
                (sin[i], cos[i]) = x[i].sin_cos();
            }
        }
    }
    (sin, cos)
}

#[cfg(test)]
mod tests;
