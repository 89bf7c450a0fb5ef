//! Fig. 5 and Fig. 6: the protocols on a small tool ELM, the span on synthetic points, the
//! configs' validation and the SVG figures.

use std::sync::OnceLock;

use hysteresis_experiments::ExperimentError;
use hysteresis_experiments::fig5::{self, Fig5Config, StickSpan};
use hysteresis_experiments::fig6::{self, Fig6Config};
use hysteresis_experiments::{dataset, model, plots_tool};
use state_prediction::{DynamicElm, SpConfig};
use stick_tool::{Solution, Stick};

use crate::scratch_dir;

/// A small paper-local tool ELM (N = 300, R = 200), trained once for all tests here.
fn net() -> &'static DynamicElm {
    static NET: OnceLock<DynamicElm> = OnceLock::new();
    NET.get_or_init(|| {
        let data = dataset::generate_tool_dataset(&dataset::ToolDataConfig {
            n_samples: 300,
            ..dataset::ToolDataConfig::paper()
        });
        let mut sp = SpConfig::paper().with_dt(1.0);
        sp.elm = sp.elm.with_n_hidden(200).with_input_weight_scale(0.2);
        model::train_tool_net(&sp, &[], &Stick::paper(), &data, 1).unwrap()
    })
}

fn small_fig5() -> Fig5Config {
    Fig5Config {
        starts: 16,
        steps: 300,
        ..Fig5Config::paper()
    }
}

fn small_fig6() -> Fig6Config {
    Fig6Config {
        spacing_m: 0.25,
        starts: 10,
        trajectories: 4,
        steps: 30,
        landing_within_m: 0.02,
        ..Fig6Config::paper()
    }
}

#[test]
fn fig5_numbers_are_consistent_in_range_and_deterministic() {
    let stick = Stick::paper();
    let cfg = small_fig5();
    let r = fig5::run(&cfg, net(), &stick).unwrap();
    assert_eq!(
        r,
        fig5::run(&cfg, net(), &stick).unwrap(),
        "same seed, same bits"
    );
    let other = fig5::run(
        &Fig5Config {
            seed: 99,
            ..cfg.clone()
        },
        net(),
        &stick,
    )
    .unwrap();
    assert_ne!(
        r.trajectories[0].positions_m[0],
        other.trajectories[0].positions_m[0]
    );

    assert_eq!(r.trajectories.len(), 16);
    assert_eq!(r.recorded_steps.first(), Some(&0));
    assert_eq!(r.recorded_steps.last(), Some(&300));
    assert_eq!(r.stick_ends_m, [[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]);
    let mut converged = 0;
    for t in &r.trajectories {
        assert_eq!(t.positions_m.len(), r.recorded_steps.len());
        assert_eq!(t.axes.len(), r.recorded_steps.len());
        // Starts in the box, grasp axes on the unit sphere throughout.
        assert!(t.positions_m[0].iter().all(|v| v.abs() <= 1.0));
        for d in &t.axes {
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            assert!((n - 1.0).abs() < 2e-4, "|d| = {n} (rounded to 4 decimals)");
        }
        // A path is never shorter than its chord.
        assert!(t.straightness.is_nan() || t.straightness >= 1.0 - 1e-12);
        assert_eq!(
            t.converged,
            t.position_error_m <= 0.01 && t.orientation_error_rad <= 1f64.to_radians()
        );
        if let (Some(k), Some(p)) = (t.landing_step, t.landing_position_m) {
            assert!(k <= 300);
            let g = stick_tool::Grasp::new(glam::DVec3::from_array(p), glam::DVec3::X);
            assert!(stick_tool::Tool::position_error(&stick, &Default::default(), &g) <= 0.01);
        }
        converged += usize::from(t.converged);
    }
    assert_eq!(r.converged_left + r.converged_right, converged);
    assert_eq!(r.span.points, converged);
    assert_eq!(r.converged_fraction, converged as f64 / 16.0);
    // The small net's numbers: most starts reach the stick, on nearly straight paths, and they
    // land along a good part of it.
    assert!(r.converged_fraction >= 0.5, "{}", r.converged_fraction);
    assert!(
        (1.0..1.6).contains(&r.median_straightness),
        "{}",
        r.median_straightness
    );
    assert!(r.landing_span.bins_covered >= 5, "{:?}", r.landing_span);
    assert!(r.median_position_error_cm < 1.0);
    // The result goes into results.json.
    assert!(
        serde_json::to_string(&r)
            .unwrap()
            .contains("\"landing_span\"")
    );
}

/// One synthetic case: coordinates, expected (points, min, max, bins covered, largest gap).
fn check_span(coords: &[f64], expected: (usize, f64, f64, usize, f64)) {
    let s = StickSpan::of(coords, 0.5, 0.05);
    let (points, min, max, bins, gap) = expected;
    let same = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-12;
    assert_eq!(s.points, points, "{coords:?}");
    assert!(
        same(s.min_m, min) && same(s.max_m, max),
        "{coords:?}: {s:?}"
    );
    assert_eq!(s.bins_covered, bins, "{coords:?}: {s:?}");
    assert!(same(s.largest_gap_m, gap), "{coords:?}: {s:?}");
    assert_eq!(s.bins_total, 20);
}

#[test]
fn span_tells_a_continuous_line_from_a_few_points() {
    let line: Vec<f64> = (0..100).map(|i| -0.5 + i as f64 / 99.0).collect();
    check_span(&line, (100, -0.5, 0.5, 20, 1.0 / 99.0));
    check_span(&[-0.14, -0.137, 0.049, 0.06], (4, -0.14, 0.06, 3, 0.186));
    check_span(&[0.2], (1, 0.2, 0.2, 1, 0.0));
    check_span(&[], (0, f64::NAN, f64::NAN, 0, f64::NAN));
    // Bin edges: -0.5 is the first bin, 0.5 the last; NaN is skipped.
    check_span(&[-0.5, 0.5, f64::NAN], (2, -0.5, 0.5, 2, 1.0));
    check_span(&[-0.44, -0.439], (2, -0.44, -0.439, 1, 0.001));
}

#[test]
fn recorded_steps_are_dense_early_and_end_at_the_last_step() {
    for (steps, points, expected) in [
        (1000, 4, vec![0, 10, 100, 1000]),
        (1000, 2, vec![0, 1000]),
        (5, 30, vec![0, 1, 2, 3, 4, 5]),
        (1, 10, vec![0, 1]),
    ] {
        assert_eq!(
            fig5::recorded_steps(steps, points),
            expected,
            "{steps} {points}"
        );
    }
    let s = fig5::recorded_steps(1000, 30);
    assert!(s.len() <= 30 && s.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn fig6_flow_points_to_the_placed_stick_and_the_stroke_turns_with_p() {
    let stick = Stick::paper();
    let cfg = small_fig6();
    let r = fig6::run(&cfg, net(), &stick).unwrap();
    assert_eq!(r, fig6::run(&cfg, net(), &stick).unwrap());
    assert_eq!(r.panels.len(), 2);
    let expected_angles = [-20.0, 25.0];
    for (p, angle) in r.panels.iter().zip(expected_angles) {
        assert_eq!(p.flow.len(), 9 * 9, "a 9 x 9 grid over [-1, 1]^2 at 0.25 m");
        assert_eq!((p.flow[0][0], p.flow[0][1]), (-1.0, -1.0));
        assert_eq!((p.flow[80][0], p.flow[80][1]), (1.0, 1.0));
        assert_eq!(p.trajectories.len(), 4);
        assert_eq!(p.end_points_m.len(), 10);
        assert!(
            (p.stick_angle_deg - angle).abs() < 1e-9,
            "{}",
            p.stick_angle_deg
        );
        // Where the flow goes and where it ends. This small net reaches the stroke in a few
        // steps but then lets runs drift along it and off its ends (the reproduction's net keeps
        // them on the stick over 1000 steps), so the test runs 30 steps and checks the median.
        assert!(p.flow_toward_stick > 0.8, "{}", p.flow_toward_stick);
        assert!(p.median_distance_cm < 5.0, "{}", p.median_distance_cm);
        assert!(p.mean_distance_cm.is_finite());
        assert!(
            p.landing_points_m.len() >= 5,
            "{}",
            p.landing_points_m.len()
        );
        assert!(
            (p.attractor_angle_deg - angle).abs() < 10.0,
            "stroke {} vs stick {angle}",
            p.attractor_angle_deg
        );
    }
    // The stroke moved: the second stick is 0.15 m higher at its centre.
    let centre_z =
        |i: usize| 0.5 * (r.panels[i].stick_ends_m[0][2] + r.panels[i].stick_ends_m[1][2]);
    assert!((centre_z(1) - centre_z(0) - 0.15).abs() < 1e-12);
    // The thumb-left grasp axis gives a (possibly different) field, not an error.
    let left = Fig6Config {
        grid_solution: Solution::Left,
        ..cfg
    };
    assert!(fig6::run(&left, net(), &stick).is_ok());
}

#[test]
fn bad_configs_name_the_field() {
    let net = net();
    let stick = Stick::paper();
    let fig5_cases: Vec<(Fig5Config, &str)> = vec![
        (
            Fig5Config {
                starts: 0,
                ..Fig5Config::paper()
            },
            "fig5.starts",
        ),
        (
            Fig5Config {
                steps: 0,
                ..Fig5Config::paper()
            },
            "fig5.steps",
        ),
        (
            Fig5Config {
                start_box_m: f64::NAN,
                ..Fig5Config::paper()
            },
            "fig5.start_box_m",
        ),
        (
            Fig5Config {
                span_bin_m: 0.0,
                ..Fig5Config::paper()
            },
            "fig5.span_bin_m",
        ),
        (
            Fig5Config {
                within_rad: -1.0,
                ..Fig5Config::paper()
            },
            "fig5.within_rad",
        ),
        (
            Fig5Config {
                recorded_points: 1,
                ..Fig5Config::paper()
            },
            "fig5.recorded_points",
        ),
    ];
    for (cfg, field) in fig5_cases {
        let err = fig5::run(&cfg, net, &stick).unwrap_err();
        assert!(matches!(err, ExperimentError::Config { .. }), "{err}");
        assert!(err.to_string().contains(field), "{err} should name {field}");
    }
    let fig6_cases: Vec<(Fig6Config, &str)> = vec![
        (
            Fig6Config {
                configurations: vec![],
                ..Fig6Config::paper()
            },
            "fig6.configurations",
        ),
        (
            Fig6Config {
                spacing_m: 0.0,
                ..Fig6Config::paper()
            },
            "fig6.spacing_m",
        ),
        (
            Fig6Config {
                spacing_m: 1e-6,
                ..Fig6Config::paper()
            },
            "fig6.x_range_m",
        ),
        (
            Fig6Config {
                z_range_m: [1.0, -1.0],
                ..Fig6Config::paper()
            },
            "fig6.z_range_m",
        ),
        (
            Fig6Config {
                trajectories: 50,
                ..Fig6Config::paper()
            },
            "fig6.trajectories",
        ),
        (
            Fig6Config {
                landing_within_m: f64::INFINITY,
                ..Fig6Config::paper()
            },
            "fig6.landing_within_m",
        ),
    ];
    for (cfg, field) in fig6_cases {
        let err = fig6::run(&cfg, net, &stick).unwrap_err();
        assert!(err.to_string().contains(field), "{err} should name {field}");
    }
    // A config file with a typo is rejected by serde.
    let typo = serde_json::from_str::<Fig5Config>(r#"{"stats": 3}"#).unwrap_err();
    assert!(typo.to_string().contains("stats"), "{typo}");
    // A bad stick is a config error, not a panic.
    let short = Stick {
        length_m: 0.0,
        ..Stick::paper()
    };
    assert!(
        fig5::run(&small_fig5(), net, &short)
            .unwrap_err()
            .to_string()
            .contains("fig5.stick")
    );
}

#[test]
fn fig5_and_fig6_svgs_have_units_legends_and_data() {
    let stick = Stick::paper();
    let dir = scratch_dir("fig56_svg");
    let r5 = fig5::run(&small_fig5(), net(), &stick).unwrap();
    let path5 = dir.join("figures/fig5.svg");
    plots_tool::fig5_svg(&r5, "Fig. 5 test", &path5).unwrap();
    let svg = std::fs::read_to_string(&path5).unwrap();
    assert!(svg.starts_with("<svg"));
    // The legend states the configured tolerance, not a fixed one.
    let landing = format!("first within {:.1} cm", 100.0 * small_fig5().within_m);
    assert!(svg.contains(&landing), "the Fig. 5 SVG lacks {landing}");
    for needle in [
        "Fig. 5 test",
        "x, tool frame (m)",
        "z, tool frame (m)",
        "y, tool frame (m)",
        "d_1, grasp axis component",
        "thumb to the left end",
        "thumb to the right end",
        "<polyline",
    ] {
        assert!(svg.contains(needle), "the Fig. 5 SVG lacks {needle}");
    }
    let r6 = fig6::run(&small_fig6(), net(), &stick).unwrap();
    let path6 = dir.join("figures/fig6.svg");
    plots_tool::fig6_svg(&r6, "Fig. 6 test", &path6).unwrap();
    let svg = std::fs::read_to_string(&path6).unwrap();
    let landing = format!(
        "first within {:.1} cm",
        100.0 * small_fig6().landing_within_m
    );
    assert!(svg.contains(&landing), "the Fig. 6 SVG lacks {landing}");
    for needle in [
        "Fig. 6 test",
        "x, tool frame (m)",
        "z, tool frame (m)",
        "theta_2 = 20 deg",
        "theta_2 = -25 deg",
        "placed stick",
        "one-step flow at y = 0, d = +stick axis",
        "cm from the stick",
    ] {
        assert!(svg.contains(needle), "the Fig. 6 SVG lacks {needle}");
    }
    let empty = fig6::Fig6Result {
        panels: vec![],
        ..r6
    };
    assert!(plots_tool::fig6_svg(&empty, "x", &dir.join("empty.svg")).is_err());
    assert!(!dir.join("empty.svg").exists());
}
