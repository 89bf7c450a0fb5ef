//! Unit tests of `trig`.

use rand::{RngExt, SeedableRng};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `sin_cos` of every value, through the batch path (in chunks of `BATCH`) and the scalar path;
/// asserts both agree bit for bit.
fn both_paths(xs: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(xs.len());
    for chunk in xs.chunks(super::BATCH) {
        let mut batch = [0.0; super::BATCH];
        batch[..chunk.len()].copy_from_slice(chunk);
        let (sin, cos) = super::sin_cos_batch(&batch);
        for (i, x) in chunk.iter().enumerate() {
            let scalar = super::sin_cos(*x);
            assert_eq!(
                (sin[i].to_bits(), cos[i].to_bits()),
                (scalar.0.to_bits(), scalar.1.to_bits()),
                "x = {x:e}"
            );
            out.push(scalar);
        }
    }
    out
}

/// Error of `value` against the libm `reference`, in ulp of 1 (2^-52): the documented bound's
/// unit, since joint angles feed rotation matrices whose entries are compared absolutely.
fn ulp_of_one(value: f64, reference: f64) -> f64 {
    (value - reference).abs() / f64::EPSILON
}

/// The worst error against libm over `xs`: `(ulp of 1, ulp of the result)`.
fn worst_error(xs: &[f64]) -> (f64, f64) {
    let mut worst = (0.0_f64, 0.0_f64);
    for (x, (s, c)) in xs.iter().zip(both_paths(xs)) {
        let (s_ref, c_ref) = x.sin_cos();
        for (value, reference) in [(s, s_ref), (c, c_ref)] {
            worst.0 = worst.0.max(ulp_of_one(value, reference));
            // ulp of the result: the spacing of doubles at |reference|.
            let spacing = f64::from_bits(reference.abs().to_bits() + 1) - reference.abs();
            if reference != 0.0 {
                worst.1 = worst.1.max((value - reference).abs() / spacing);
            }
        }
    }
    worst
}

#[test]
fn agrees_with_libm_on_a_dense_grid() {
    // Every 2^-14 rad over [-4 pi, 4 pi] (412k points), plus the neighbours of the multiples of
    // pi/4, where the reduction switches quadrant or cancels.
    let step = 2.0_f64.powi(-14);
    let n = (4.0 * PI / step) as i64;
    let mut xs: Vec<f64> = (-n..=n).map(|i| i as f64 * step).collect();
    for k in -16..=16 {
        let m = f64::from(k) * FRAC_PI_4;
        let mut below = m;
        let mut above = m;
        for _ in 0..64 {
            xs.extend([below, above]);
            below = below.next_down();
            above = above.next_up();
        }
    }
    let (of_one, of_result) = worst_error(&xs);
    eprintln!("dense grid: {of_one} ulp of 1, {of_result} ulp of the result");
    // The documented bound: 1 ulp of 1 (absolute 2.2e-16), 2 ulp of the result away from the
    // zeros of sin and cos.
    assert!(of_one <= 1.0, "worst {of_one} ulp of 1");
    let away_from_zeros: Vec<f64> = xs
        .iter()
        .copied()
        .filter(|x| {
            let to_zero = (x / FRAC_PI_2 - (x / FRAC_PI_2).round()).abs();
            to_zero > 1e-3
        })
        .collect();
    let (_, of_result_away) = worst_error(&away_from_zeros);
    eprintln!("away from zeros: {of_result_away} ulp of the result");
    assert!(
        of_result_away <= 2.0,
        "worst {of_result_away} ulp of the result (all points: {of_result})"
    );
}

#[test]
fn agrees_with_libm_far_out_and_at_special_values() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut xs: Vec<f64> = (0..200_000).map(|_| rng.random_range(-1e5..1e5)).collect();
    xs.extend([
        0.0, -0.0, 1e-300, 5e-324, 0.785, 3.0, 99_999.0, 1e5, 1e6, 1e300,
    ]);
    let (of_one, _) = worst_error(&xs);
    eprintln!("far out: {of_one} ulp of 1");
    assert!(of_one <= 2.0, "worst {of_one} ulp of 1");
    // Beyond the fast range (and for NaN) the result is libm's, bit for bit.
    for x in [1e5, -1e5, 123_456.7, 1e9, f64::MAX, f64::INFINITY] {
        let (s, c) = super::sin_cos(x);
        let (s_ref, c_ref) = x.sin_cos();
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (s_ref.to_bits(), c_ref.to_bits())
        );
    }
    assert!(super::sin_cos(f64::NAN).0.is_nan());
    assert!(super::sin_cos(f64::NEG_INFINITY).1.is_nan());
    // Exact at 0 (the sign of a zero sine is not kept: -0.0 gives +0.0).
    assert_eq!(super::sin_cos(0.0), (0.0, 1.0));
    assert_eq!(super::sin_cos(-0.0), (0.0, 1.0));
    let mut odd = [0.5; super::BATCH];
    odd[1] = f64::NAN;
    odd[2] = 1e9;
    odd[3] = f64::INFINITY;
    let (sin, cos) = super::sin_cos_batch(&odd);
    assert!(sin[1].is_nan() && cos[3].is_nan());
    assert_eq!((sin[2], cos[2]), 1e9_f64.sin_cos());
    assert_eq!((sin[0], cos[0]), super::sin_cos(0.5));
}

#[test]
fn pythagoras_and_symmetries() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100_000 {
        let x: f64 = rng.random_range(-4.0 * PI..4.0 * PI);
        let (s, c) = super::sin_cos(x);
        assert!((s * s + c * c - 1.0).abs() <= 4.0 * f64::EPSILON, "x = {x}");
        // Odd sine, even cosine: exact, since the reduction and the polynomials are odd/even.
        let (s_neg, c_neg) = super::sin_cos(-x);
        assert_eq!((s_neg, c_neg), (-s, c), "x = {x}");
        // A quarter turn swaps them (up to the rounding of x + pi/2 and of the results).
        let (s_q, c_q) = super::sin_cos(x + FRAC_PI_2);
        assert!((s_q - c).abs() <= 4.0 * f64::EPSILON && (c_q + s).abs() <= 4.0 * f64::EPSILON);
        assert!(s.abs() <= 1.0 && c.abs() <= 1.0);
    }
}
