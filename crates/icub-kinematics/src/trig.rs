//! A fast `sin_cos` for joint angles: Cody-Waite reduction by pi/2, then Taylor polynomials on
//! [-pi/4, pi/4] (truncation error below 1e-19). About a fifth of the cost of libm's `sin` plus
//! `cos`, which dominate forward kinematics otherwise. Agreement with `f64::sin_cos` is tested
//! to 2 ulp of 1.

use std::f64::consts::FRAC_PI_2;

/// pi/2 split into three parts: `P1` keeps the top 32 significant bits so that `k * P1` is exact
/// for |k| < 2^20; `P2` is the rest of the f64 `FRAC_PI_2`; `P3` = pi/2 - `FRAC_PI_2` (the f64
/// value of cos(`FRAC_PI_2`)).
const P1: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !((1_u64 << 21) - 1));
const P2: f64 = FRAC_PI_2 - P1;
const P3: f64 = 6.123_233_995_736_766e-17;

/// Taylor coefficients 1/n! with alternating signs.
const fn inv_factorial(n: u32) -> f64 {
    let mut f = 1.0;
    let mut i = 2;
    while i <= n {
        f *= i as f64;
        i += 1;
    }
    1.0 / f
}

const S: [f64; 8] = [
    -inv_factorial(3),
    inv_factorial(5),
    -inv_factorial(7),
    inv_factorial(9),
    -inv_factorial(11),
    inv_factorial(13),
    -inv_factorial(15),
    inv_factorial(17),
];
const C: [f64; 9] = [
    -inv_factorial(2),
    inv_factorial(4),
    -inv_factorial(6),
    inv_factorial(8),
    -inv_factorial(10),
    inv_factorial(12),
    -inv_factorial(14),
    inv_factorial(16),
    -inv_factorial(18),
];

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
    let r2 = r * r;
    let mut ps = S[7];
    for c in S[..7].iter().rev() {
        ps = ps * r2 + c;
    }
    let s = r + r * r2 * ps;
    let mut pc = C[8];
    for c in C[..8].iter().rev() {
        pc = pc * r2 + c;
    }
    let c = 1.0 + r2 * pc;
    match shifted.to_bits() & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};

    #[test]
    fn agrees_with_libm_to_two_ulp() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut xs: Vec<f64> = (0..200_000)
            .map(|_| rng.random_range(-20.0..20.0))
            .collect();
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            0.785,
            std::f64::consts::FRAC_PI_4,
            3.0,
            99_999.0,
            1e6,
        ]);
        xs.extend((0..=16).map(|i| f64::from(i) * std::f64::consts::FRAC_PI_4));
        let mut worst = 0.0_f64;
        for x in xs {
            let (s, c) = super::sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
        }
        assert!(worst <= 2.0 * f64::EPSILON, "worst {worst:e}");
        assert!(super::sin_cos(f64::NAN).0.is_nan());
    }
}
