//! A fast `sin_cos` for joint angles: Cody-Waite reduction by pi/2, then fdlibm's minimax
//! polynomials on [-pi/4, pi/4]. About a fifth of the cost of libm's `sin` plus
//! `cos`, which dominate forward kinematics otherwise. Agreement with `f64::sin_cos` is tested
//! to 2 ulp of 1.

use std::f64::consts::FRAC_PI_2;

/// pi/2 split into three parts: `P1` keeps the top 32 significant bits so that `k * P1` is exact
/// for |k| < 2^20; `P2` is the rest of the f64 `FRAC_PI_2`; `P3` = pi/2 - `FRAC_PI_2` (the f64
/// value of cos(`FRAC_PI_2`)).
const P1: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !((1_u64 << 21) - 1));
const P2: f64 = FRAC_PI_2 - P1;
const P3: f64 = 6.123_233_995_736_766e-17;

/// Minimax polynomial coefficients on [-pi/4, pi/4] from fdlibm's `__kernel_sin` and
/// `__kernel_cos` (Sun Microsystems, freely redistributable): sin r = r + r^3 (S1 + r^2 (S2 ..)),
/// cos r = 1 - r^2 / 2 + r^4 (C1 + r^2 (C2 ..)). Their error is below 1 ulp; the agreement with
/// libm is tested. (Written as the shortest decimals that round to the same f64 values.)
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

/// sin r and cos r for |r| <= pi/4 (about), with fdlibm's compensated `1 - r^2 / 2`.
#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let ps = S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])));
    let s = r + r * z * (S[0] + z * ps);
    let pc = z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c = w + (((1.0 - w) - hz) + z * pc);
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
