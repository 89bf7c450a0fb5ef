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

#[test]
fn a_side_by_side_table_with_a_non_finite_number_fails_naming_the_quantity() {
    use hysteresis_experiments::report::{Published, Row, check_finite};
    let row = |q: &str, mean: f64, seeds_std: f64| Row {
        quantity: q.into(),
        paper: Published {
            mean: 0.5,
            std: 0.1,
        },
        ours: MeanStd { mean, std: 0.2 },
        across_seeds: MeanStd {
            mean: 0.4,
            std: seeds_std,
        },
    };
    let path = std::path::Path::new("results.json");
    assert!(check_finite(&[row("a", 0.3, 0.1), row("b", 1.0, 0.0)], path).is_ok());
    for (rows, named) in [
        (vec![row("a", f64::NAN, 0.1), row("b", 1.0, 0.0)], "a"),
        (vec![row("a", 0.3, 0.1), row("b", 1.0, f64::INFINITY)], "b"),
    ] {
        let e = check_finite(&rows, path).unwrap_err().to_string();
        assert!(e.contains(named) && e.contains("results.json"), "{e}");
    }
}
