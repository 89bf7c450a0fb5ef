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

#[test]
fn fig7_summary_of_hand_built_trials() {
    use glam::DVec3;
    use hysteresis_experiments::fig7::{GraspTrial, summarize};
    use stick_tool::{Grasp, Solution, ToolConfig};
    // (solution, position error m, orientation error deg, thumb allowed, beyond an end m)
    let table = [
        (Solution::Left, 0.004, 0.5, true, 0.0),
        (Solution::Left, 0.020, 0.5, true, 0.02),
        (Solution::Right, 0.006, 2.0, false, 0.0),
        (Solution::Right, 0.008, 0.2, true, 0.008),
        (Solution::Right, 0.001, 0.8, true, 0.0),
    ];
    let g = Grasp::new(DVec3::ZERO, DVec3::X);
    let trials: Vec<GraspTrial> = table
        .iter()
        .map(|&(solution, p, o, ok, beyond)| GraspTrial {
            config: ToolConfig::NOMINAL,
            start: g,
            end: g,
            position_error_m: p,
            orientation_error_rad: f64::to_radians(o),
            solution,
            respects_morphology: ok,
            beyond_end_m: beyond,
        })
        .collect();
    let r = summarize(&trials);
    assert_eq!((r.left.trials, r.right.trials), (2, 3));
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(
        close(r.left.position_cm.mean, 1.2) && close(r.left.position_cm.std, 0.8 * 2f64.sqrt())
    );
    assert!(close(r.right.position_cm.mean, 0.5));
    assert!(close(r.right.orientation_deg.mean, 1.0));
    // Within 1 cm and 1 deg: trials 1, 4 and 5; the morphology is violated once.
    assert!(close(r.within_1cm_1deg, 0.6));
    assert!(close(r.morphology_violations, 0.2));
    // Beyond an end by more than 1 cm: trial 2 only (trial 4 ends 8 mm past, within the 1 cm).
    assert!(close(r.beyond_ends, 0.2));
    // No trials: no numbers, not zeros.
    let empty = summarize(&[]);
    assert_eq!(empty.left.trials, 0);
    assert!(empty.within_1cm_1deg.is_nan() && empty.left.position_cm.mean.is_nan());
}

#[test]
fn table1_cell_of_hand_built_runs() {
    use hysteresis_experiments::table1::{IkRun, summarize};
    use icub_kinematics::icub::Family;
    // (family, position error m, reached family, steps, converged)
    let table = [
        (Family::Upper, 0.002, Some(Family::Upper), 100, true),
        (Family::Upper, 0.030, Some(Family::Lower), 2000, false),
        (Family::Upper, 0.004, Some(Family::Upper), 300, true),
        (Family::Upper, 0.008, None, 200, true),
        (Family::Lower, 0.5, Some(Family::Lower), 50, true),
    ];
    let runs: Vec<IkRun> = table
        .iter()
        .map(|&(family, p, reached, steps, converged)| IkRun {
            family,
            position_error_m: p,
            orientation_error_rad: 0.01,
            reached_family: reached,
            steps,
            converged,
            coarse_position_error_m: p,
            refinement: None,
        })
        .collect();
    let c = summarize(&runs, Family::Upper);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert_eq!(c.samples, 4);
    // Positions 0.2, 3.0, 0.4, 0.8 cm: mean 1.1, median (0.4 + 0.8) / 2, 3 of 4 within 1 cm.
    assert!(close(c.position_cm.mean, 1.1));
    assert!(close(c.position_median_cm, 0.6));
    assert!(close(c.within_1cm, 0.75));
    // The family is kept by 2 runs (the unclassified one counts as lost), 3 converge.
    assert!(close(c.same_family, 0.5));
    assert!(close(c.converged, 0.75));
    assert!(close(c.median_steps, 250.0));
    // No fine stage: the coarse errors are the errors, and no refinement statistics.
    assert!(close(c.coarse_position_cm.mean, 1.1) && close(c.coarse_position_median_cm, 0.6));
    assert_eq!((c.refinement_kept, c.refinement_median_steps), (None, None));
    let lower = summarize(&runs, Family::Lower);
    assert_eq!(lower.samples, 1);
    assert!(close(lower.position_median_cm, 50.0) && close(lower.within_1cm, 0.0));
}
