//! The statistics helpers on hand-computed cases.

use hysteresis_experiments::stats::{MeanStd, fraction_within, median};

#[test]
fn mean_std_median_and_fraction_match_hand_computed_values() {
    let cases: [(&[f64], f64, f64); 3] = [
        (&[1.0], 1.0, 0.0),
        (&[1.0, 3.0], 2.0, std::f64::consts::SQRT_2),
        (
            &[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0],
            5.0,
            (32.0f64 / 7.0).sqrt(),
        ),
    ];
    for (v, mean, std) in cases {
        let s = MeanStd::of(v);
        assert!(
            (s.mean - mean).abs() < 1e-12 && (s.std - std).abs() < 1e-12,
            "{v:?}"
        );
    }
    assert!(MeanStd::of(&[]).mean.is_nan());
    assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
    assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    assert_eq!(fraction_within(&[0.1, 0.5, 2.0, 1.0], 1.0), 0.75);
}
