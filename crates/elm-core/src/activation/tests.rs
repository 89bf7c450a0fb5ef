use super::*;

fn rel_err(approx: f64, exact: f64) -> f64 {
    ((approx - exact) / exact).abs()
}

#[test]
fn exp_matches_libm_to_1e_15_relative() {
    let mut worst = 0.0_f64;
    let n = 2_000_001;
    for i in 0..n {
        let x = -700.0 + 1400.0 * (i as f64) / ((n - 1) as f64);
        worst = worst.max(rel_err(exp_fast(x), x.exp()));
    }
    // Dense near zero, where the reduction does nothing.
    for i in 0..200_001 {
        let x = -1.0 + 2.0 * (i as f64) / 200_000.0;
        worst = worst.max(rel_err(exp_fast(x), x.exp()));
    }
    assert!(worst < 1e-15, "worst relative error {worst:e}");
}

#[test]
fn fermi_matches_libm_to_1e_15_relative() {
    let mut worst = 0.0_f64;
    for i in 0..2_000_001 {
        let x = -700.0 + 1400.0 * (i as f64) / 2_000_000.0;
        let exact = 1.0 / (1.0 + (-x).exp());
        worst = worst.max(rel_err(fermi(x), exact));
    }
    assert!(worst < 1e-15, "worst relative error {worst:e}");
}

#[test]
fn dispatched_slices_match_libm_to_1e_15_relative() {
    // The slice functions run on the widest SIMD path the CPU has; check that path too.
    let xs: Vec<f64> = (0..2_000_001)
        .map(|i| -700.0 + 1400.0 * (i as f64) / 2_000_000.0)
        .collect();
    let mut v = xs.clone();
    fermi_in_place(&mut v);
    let mut worst = 0.0_f64;
    for (x, f) in xs.iter().zip(&v) {
        worst = worst.max(rel_err(*f, 1.0 / (1.0 + (-x).exp())));
    }
    assert!(worst < 1e-15, "worst relative error {worst:e}");
}

#[test]
fn special_values() {
    let cases: &[(f64, f64)] = &[
        (0.0, 0.5),
        (f64::INFINITY, 1.0),
        (f64::NEG_INFINITY, 0.0),
        (800.0, 1.0),
    ];
    for &(x, want) in cases {
        let got = fermi(x);
        assert!(
            (got - want).abs() <= 1e-300,
            "fermi({x}) = {got}, want {want}"
        );
    }
    assert!(fermi(f64::NAN).is_nan());
    assert!(exp_fast(f64::NAN).is_nan());
    assert_eq!(exp_fast(0.0), 1.0);
    // Deep negative arguments stay tiny and non-negative, never NaN.
    let tiny = fermi(-1000.0);
    assert!((0.0..1e-300).contains(&tiny), "fermi(-1000) = {tiny:e}");
}

#[test]
fn slice_versions_agree_with_scalar() {
    let xs: Vec<f64> = (0..1037).map(|i| (i as f64) * 0.037 - 19.0).collect();
    let offs: Vec<f64> = (0..1037).map(|i| (i as f64) * -0.001).collect();
    let mut a = xs.clone();
    fermi_in_place(&mut a);
    let mut b = xs.clone();
    fermi_with_offset_in_place(&mut b, &offs);
    // The array path too (whatever instruction set this test is compiled for).
    let mut c = xs.clone();
    fermi_slice(crate::simd4::Portable, &mut c);
    // The same operations on every path: the bits are the scalar function's.
    for i in 0..xs.len() {
        assert_eq!(c[i].to_bits(), fermi(xs[i]).to_bits(), "x = {}", xs[i]);
        assert_eq!(a[i].to_bits(), fermi(xs[i]).to_bits(), "x = {}", xs[i]);
        assert_eq!(
            b[i].to_bits(),
            fermi(xs[i] + offs[i]).to_bits(),
            "x = {}",
            xs[i] + offs[i]
        );
    }
}

#[test]
fn fermi_is_monotone_up_to_an_ulp_and_within_0_1() {
    // Dense grid around the interesting range, coarser out to saturation and beyond.
    let mut xs: Vec<f64> = (0..400_001)
        .map(|i| -40.0 + 80.0 * (i as f64) / 400_000.0)
        .collect();
    xs.extend((0..20_001).map(|i| -1000.0 + 2000.0 * (i as f64) / 20_000.0));
    xs.sort_by(f64::total_cmp);
    let mut v = xs.clone();
    fermi_in_place(&mut v);
    for (w, x) in v.windows(2).zip(xs.windows(2)) {
        // Strictly monotone on the negative side; above 0 (f within 1e-14 of 1 where it
        // happens) a step back of one ulp is allowed.
        let slack = if x[1] <= 0.0 { 0.0 } else { f64::EPSILON };
        assert!(
            w[0] <= w[1] + slack,
            "f({}) = {} > f({}) = {}",
            x[0],
            w[0],
            x[1],
            w[1]
        );
    }
    assert!(v.iter().all(|f| (0.0..=1.0).contains(f)));
    // Saturation: exactly 1 from about 37 up.
    assert_eq!(fermi(40.0), 1.0);
    assert_eq!(fermi(1e300), 1.0);
}
