//! Unit tests of `trig`.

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
    for x in &xs {
        let (s, c) = super::sin_cos(*x);
        let (s_ref, c_ref) = x.sin_cos();
        worst = worst.max((s - s_ref).abs()).max((c - c_ref).abs());
    }
    for chunk in xs.chunks_exact(super::BATCH) {
        let batch: [f64; super::BATCH] = chunk.try_into().unwrap();
        let (sin, cos) = super::sin_cos_batch(&batch);
        for i in 0..super::BATCH {
            let (s_ref, c_ref) = batch[i].sin_cos();
            worst = worst
                .max((sin[i] - s_ref).abs())
                .max((cos[i] - c_ref).abs());
        }
    }
    assert!(worst <= 2.0 * f64::EPSILON, "worst {worst:e}");
    assert!(super::sin_cos(f64::NAN).0.is_nan());
    let mut odd = [0.5; super::BATCH];
    odd[1] = f64::NAN;
    odd[2] = 1e9;
    odd[3] = f64::INFINITY;
    let (sin, cos) = super::sin_cos_batch(&odd);
    assert!(sin[1].is_nan() && cos[3].is_nan());
    assert_eq!((sin[2], cos[2]), 1e9_f64.sin_cos());
    assert_eq!((sin[0], cos[0]), super::sin_cos(0.5));
}
