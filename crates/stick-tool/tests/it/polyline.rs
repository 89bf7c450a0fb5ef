//! The polyline tool: against `Stick` where it is one, at its vertices by hand, its sampling
//! and its validation.

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use stick_tool::{
    EndThumbs, Grasp, GraspMorphology, Polyline, Segment, Stick, ThumbRule, Tool, ToolConfig,
    ToolConfigRange, ToolError,
};

fn x(t: f64) -> DVec3 {
    DVec3::new(t, 0.0, 0.0)
}

fn open(points: Vec<DVec3>, rules: &[ThumbRule]) -> Polyline {
    Polyline {
        points,
        closed: false,
        segments: rules.iter().map(|r| Segment::new(*r)).collect(),
    }
}

/// Random hands around a stick of half-length `h` placed by random tool poses: positions in a
/// box 10 cm beyond its ends and 10 cm around it, axes uniform in a cube (some near the
/// perpendicular, some short).
fn hands(h: f64, n: usize, seed: u64) -> Vec<(ToolConfig, Grasp)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let range = ToolConfigRange::paper();
    (0..n)
        .map(|_| {
            let p = range.sample(&mut rng);
            let mut u = |a: f64| rng.random_range(-a..=a);
            let local = DVec3::new(u(h + 0.1), u(0.1), u(0.1));
            let axis = DVec3::new(u(1.0), u(1.0), u(1.0));
            (p, Grasp::new(p.s + p.rotation() * local, axis))
        })
        .collect()
}

/// `poly` judges every hand as `stick` does: the same errors (to rounding: the two compute the
/// nearest point along different sums), the same thumb verdict, the same nearest grasp.
fn check_same_as_stick(poly: &Polyline, stick: &Stick, seed: u64) {
    poly.validate().unwrap();
    stick.validate().unwrap();
    let mut allowed = [0usize; 2];
    for (p, g) in hands(stick.half_length(), 4000, seed) {
        let (pe, se) = (poly.position_error(&p, &g), stick.position_error(&p, &g));
        assert!((pe - se).abs() < 1e-12, "position {pe} vs {se} at {g:?}");
        let (po, so) = (
            poly.orientation_error(&p, &g),
            stick.orientation_error(&p, &g),
        );
        assert!((po - so).abs() < 1e-12, "orientation {po} vs {so} at {g:?}");
        let a = poly.allows(&p, &g);
        assert_eq!(a, stick.allows(&p, &g), "allows at {g:?}");
        allowed[usize::from(a)] += 1;
        let (pn, sn) = (poly.nearest_grasp(&p, &g), stick.nearest_grasp(&p, &g));
        assert!(
            pn.position.distance(sn.position) < 1e-12,
            "{pn:?} vs {sn:?}"
        );
        assert!(pn.axis.distance(sn.axis) < 1e-12, "{pn:?} vs {sn:?}");
    }
    // Not a vacuous comparison: both verdicts occur (unless the stick allows everything).
    let everything = stick.morphology.indifference_half_width_m >= stick.half_length();
    assert!(
        allowed[1] > 0 && (everything || allowed[0] > 500),
        "{allowed:?}"
    );
}

#[test]
fn a_one_segment_polyline_is_a_stick_indifferent_over_its_length() {
    let stick = Stick {
        length_m: 0.5,
        morphology: GraspMorphology {
            indifference_half_width_m: 0.25,
            end_thumbs: EndThumbs::Inward,
        },
    };
    check_same_as_stick(
        &open(vec![x(-0.25), x(0.25)], &[ThumbRule::Either]),
        &stick,
        1,
    );
}

#[test]
fn three_collinear_segments_are_the_presets_stick_inward_and_outward() {
    let points = vec![x(-0.25), x(-0.125), x(0.125), x(0.25)];
    let (f, e, b) = (ThumbRule::Forward, ThumbRule::Either, ThumbRule::Backward);
    for (rules, end_thumbs, seed) in [
        ([f, e, b], EndThumbs::Inward, 2),
        ([b, e, f], EndThumbs::Outward, 3),
    ] {
        let stick = Stick {
            length_m: 0.5,
            morphology: GraspMorphology {
                indifference_half_width_m: 0.125,
                end_thumbs,
            },
        };
        check_same_as_stick(&open(points.clone(), &rules), &stick, seed);
        // At a zone boundary, a vertex between `forward` (or `backward`) and `either`: both
        // thumbs are allowed, as the stick's boundaries belong to its range of indifference.
        let poly = open(points.clone(), &rules);
        for thumb in [DVec3::X, DVec3::NEG_X] {
            for t in [-0.125, 0.125] {
                let hand = Grasp::new(DVec3::new(t, 0.0, 0.02), thumb);
                let p = ToolConfig::NOMINAL;
                assert!(
                    poly.allows(&p, &hand) && stick.allows(&p, &hand),
                    "{hand:?}"
                );
                assert_eq!(poly.position_error(&p, &hand), 0.02);
                assert_eq!(poly.nearest_grasp(&p, &hand).axis, thumb);
            }
        }
    }
}

fn l_handle() -> Polyline {
    // 0.3 m along x, then 0.1 m up along z; either thumb on the long leg, thumb up on the short.
    open(
        vec![DVec3::ZERO, x(0.3), DVec3::new(0.3, 0.0, 0.1)],
        &[ThumbRule::Either, ThumbRule::Forward],
    )
}

#[test]
fn at_a_vertex_the_segment_nearer_to_the_grasp_axis_governs() {
    let l = l_handle();
    let p = ToolConfig::NOMINAL;
    let deg = |a: f64| a.to_radians();
    // Outside the bend: the vertex (0.3, 0, 0) is the nearest point of both legs, 5 cm away
    // (3 cm beyond the end, 4 cm below).
    let corner = DVec3::new(0.33, 0.0, -0.04);
    let vertex = x(0.3);
    // name, grasp axis, orientation error (deg), allowed, nearest grasp's axis.
    let table = [
        // 30 deg from x, 60 from z: the long leg (either) governs.
        (
            "up 30",
            DVec3::new(deg(30.0).cos(), 0.0, deg(30.0).sin()),
            30.0,
            true,
            DVec3::X,
        ),
        // The same line, thumb the other way: the long leg allows either.
        (
            "back 30",
            -DVec3::new(deg(30.0).cos(), 0.0, deg(30.0).sin()),
            30.0,
            true,
            DVec3::NEG_X,
        ),
        // 70 deg from x, 20 from z, thumb down: the short leg governs, its thumb must point up.
        (
            "down 70",
            DVec3::new(deg(70.0).cos(), 0.0, -deg(70.0).sin()),
            20.0,
            false,
            DVec3::Z,
        ),
        // 20 deg from z, thumb up: allowed.
        (
            "up 70",
            DVec3::new(deg(70.0).cos(), 0.0, deg(70.0).sin()),
            20.0,
            true,
            DVec3::Z,
        ),
        // Along y: 90 deg from both legs, and both allow it (d . z = 0 counts as forward): the
        // tie goes to the lower index, the long leg.
        ("across", DVec3::Y, 90.0, true, DVec3::X),
    ];
    for (name, axis, angle_deg, allowed, nearest_axis) in table {
        let hand = Grasp::new(corner, axis);
        assert!((l.position_error(&p, &hand) - 0.05).abs() < 1e-15, "{name}");
        let e = l.orientation_error(&p, &hand).to_degrees();
        assert!((e - angle_deg).abs() < 1e-9, "{name}: {e} deg");
        assert_eq!(l.allows(&p, &hand), allowed, "{name}");
        let n = l.nearest_grasp(&p, &hand);
        assert_eq!(n.position, vertex, "{name}");
        assert!(
            n.axis.distance(nearest_axis) < 1e-15,
            "{name}: {:?}",
            n.axis
        );
        // The nearest grasp is valid, and its own nearest grasp.
        assert!(l.position_error(&p, &n) == 0.0 && l.orientation_error(&p, &n) == 0.0);
        assert!(l.allows(&p, &n), "{name}");
    }
    // Inside the bend the nearer leg governs by distance alone: (0.28, 0, 0.03) is 3 cm from
    // the long leg and 2 cm from the short one, whose thumb must point up.
    let hand = Grasp::new(DVec3::new(0.28, 0.0, 0.03), DVec3::X);
    assert!((l.position_error(&p, &hand) - 0.02).abs() < 1e-15);
    assert!((l.orientation_error(&p, &hand).to_degrees() - 90.0).abs() < 1e-12);
    assert!(l.allows(&p, &hand)); // d . z = 0 counts as forward, as on a stick
    let down = Grasp::new(hand.position, DVec3::NEG_Z);
    assert!(!l.allows(&p, &down));
    let n = l.nearest_grasp(&p, &down);
    assert!(n.position.distance(DVec3::new(0.3, 0.0, 0.03)) < 1e-15);
    assert_eq!(n.axis, DVec3::Z);
    // The same judgments with the L moved and turned.
    let moved = ToolConfig::new(DVec3::new(0.02, -0.01, 0.03), DVec3::new(0.2, -0.3, 0.4));
    let place = |v: DVec3| moved.s + moved.rotation() * v;
    let turned = Grasp::new(place(corner), moved.rotation() * table[2].1);
    assert!((l.position_error(&moved, &turned) - 0.05).abs() < 1e-12);
    assert!((l.orientation_error(&moved, &turned).to_degrees() - 20.0).abs() < 1e-9);
    assert!(!l.allows(&moved, &turned));
    assert!(
        l.nearest_grasp(&moved, &turned)
            .position
            .distance(place(vertex))
            < 1e-12
    );
}

#[test]
fn a_closed_square_has_a_segment_back_to_the_first_point() {
    let c = |x: f64, y: f64| DVec3::new(x, y, 0.0);
    let square = Polyline {
        points: vec![c(-0.1, -0.1), c(0.1, -0.1), c(0.1, 0.1), c(-0.1, 0.1)],
        closed: true,
        segments: vec![Segment::new(ThumbRule::Forward); 4],
    };
    square.validate().unwrap();
    assert_eq!(square.n_segments(), 4);
    assert!((square.graspable_length_m() - 0.8).abs() < 1e-15);
    let p = ToolConfig::NOMINAL;
    let outline = square.outline(&p);
    assert_eq!(outline.len(), 5);
    assert_eq!(outline[0], outline[4]);
    // Near the closing segment (x = -0.1, travelling -y): thumb -y is forward there.
    let hand = Grasp::new(c(-0.13, 0.02), DVec3::NEG_Y);
    assert!((square.position_error(&p, &hand) - 0.03).abs() < 1e-15);
    assert!(square.allows(&p, &hand));
    assert_eq!(square.governing_segment(&p, &hand), Some(3));
    assert!(!square.allows(&p, &Grasp::new(hand.position, DVec3::Y)));
    // The centre is 0.1 m from all four sides; the axis +x lies along the bottom (travelling
    // +x, allows it) and the top (travelling -x, does not): the bottom governs. Thumb -x: the
    // top.
    let centre = Grasp::new(DVec3::ZERO, DVec3::X);
    assert_eq!(square.governing_segment(&p, &centre), Some(0));
    assert!(square.allows(&p, &centre));
    assert_eq!(square.nearest_grasp(&p, &centre).position, c(0.0, -0.1));
    let back = Grasp::new(DVec3::ZERO, DVec3::NEG_X);
    assert_eq!(square.governing_segment(&p, &back), Some(2));
    assert!(square.allows(&p, &back));
    assert_eq!(square.nearest_grasp(&p, &back).position, c(0.0, 0.1));
}

fn hook() -> Polyline {
    // A 0.4 m handle, a 45 deg bend up of 0.1 m, then a tip of 5 cm nobody holds.
    let s = 0.1 / 2f64.sqrt();
    let mut h = open(
        vec![
            x(-0.2),
            x(0.2),
            DVec3::new(0.2 + s, 0.0, s),
            DVec3::new(0.2 + s, 0.0, s + 0.05),
        ],
        &[ThumbRule::Either, ThumbRule::Forward, ThumbRule::Either],
    );
    h.segments[2].graspable = false;
    h
}

#[test]
fn sampling_is_uniform_in_arc_length_over_the_graspable_segments() {
    let hook = hook();
    hook.validate().unwrap();
    assert!((hook.graspable_length_m() - 0.5).abs() < 1e-15);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let range = ToolConfigRange::paper();
    let n = 8000;
    let mut on_bend = 0usize;
    let mut bins = [0usize; 5];
    for _ in 0..n {
        let p = range.sample(&mut rng);
        let g = hook.sample_grasp(&p, &mut rng);
        assert!(hook.position_error(&p, &g) < 1e-12);
        assert!(hook.orientation_error(&p, &g) < 1e-12);
        assert!(hook.allows(&p, &g));
        assert!((g.axis.length() - 1.0).abs() < 1e-12);
        // Back in the tool's own frame: on the handle or the bend, never the tip.
        let local = p.rotation().transpose() * (g.position - p.s);
        assert!(local.z < 0.1 / 2f64.sqrt() + 1e-9, "on the tip: {local}");
        if local.z > 1e-9 {
            on_bend += 1;
        } else {
            bins[(((local.x + 0.2) / 0.08) as usize).min(4)] += 1;
        }
    }
    // 0.1 m of 0.5 m: a fifth on the bend (sd 0.0045), the handle's fifths alike.
    let share = on_bend as f64 / n as f64;
    assert!((share - 0.2).abs() < 0.02, "{share}");
    for b in bins {
        let s = b as f64 / n as f64;
        assert!((s - 0.16).abs() < 0.02, "{bins:?}");
    }
    // A hand at the tip is judged against the bend's end, the nearest graspable point.
    let p = ToolConfig::NOMINAL;
    let top = 0.1 / 2f64.sqrt();
    let hand = Grasp::new(DVec3::new(0.2 + top, 0.0, top + 0.05), DVec3::Z);
    assert!((hook.position_error(&p, &hand) - 0.05).abs() < 1e-15);
    assert_eq!(hook.governing_segment(&p, &hand), Some(1));
    assert!((hook.orientation_error(&p, &hand).to_degrees() - 45.0).abs() < 1e-9);
}

#[test]
fn bad_polylines_are_errors_naming_the_field() {
    let rules = |n: usize| vec![Segment::new(ThumbRule::Either); n];
    let good = l_handle();
    let mut nan = good.clone();
    nan.points[1].y = f64::NAN;
    let mut repeated = good.clone();
    repeated.points[2] = repeated.points[1];
    let mut none = good.clone();
    for s in &mut none.segments {
        s.graspable = false;
    }
    let closed_two = Polyline {
        points: vec![x(0.0), x(0.1)],
        closed: true,
        segments: rules(2),
    };
    let closed_back = Polyline {
        points: vec![x(0.0), x(0.1), DVec3::new(0.1, 0.1, 0.0), x(0.0)],
        closed: true,
        segments: rules(4),
    };
    let table = [
        (open(vec![x(0.0)], &[]), "points"),
        (nan, "points[1]"),
        (closed_two, "closed"),
        (open(good.points.clone(), &[ThumbRule::Either]), "segments"),
        (
            Polyline {
                closed: true,
                ..good.clone()
            },
            "segments",
        ),
        (repeated, "points[2]"),
        (closed_back, "points[0]"),
        (none, "segments"),
    ];
    for (poly, field) in table {
        match poly.validate() {
            Err(ToolError::InvalidField { field: f, reason }) => {
                assert_eq!(f, field, "{reason}");
                assert!(!reason.is_empty());
            }
            other => panic!("{field}: {other:?}"),
        }
    }
    // A polyline the validation refuses still answers without a panic.
    let empty = open(vec![], &[]);
    let p = ToolConfig::NOMINAL;
    let g = empty.sample_grasp(&p, &mut ChaCha8Rng::seed_from_u64(1));
    assert!(g.position.is_nan());
    assert_eq!(empty.position_error(&p, &g), f64::INFINITY);
    assert!(!empty.allows(&p, &g));
}

#[test]
fn polyline_files_read_with_defaults_and_refuse_unknown_fields() {
    let read: Polyline = serde_json::from_str(
        r#"{"points": [[0, 0, 0], [0.3, 0, 0], [0.3, 0, 0.1]],
            "segments": [{"thumb": "either"}, {"thumb": "forward"}]}"#,
    )
    .unwrap();
    assert_eq!(read, l_handle());
    let json = serde_json::to_string(&hook()).unwrap();
    assert_eq!(serde_json::from_str::<Polyline>(&json).unwrap(), hook());
    // Only the tip, not graspable, writes the flag.
    assert_eq!(json.matches("graspable").count(), 1);
    for bad in [
        r#"{"points": [[0, 0, 0], [1, 0, 0]], "segments": [{"thumb": "up"}]}"#,
        r#"{"points": [[0, 0, 0], [1, 0, 0]], "segments": [{"thumb": "either", "grip": 1}]}"#,
        r#"{"points": [[0, 0, 0], [1, 0, 0]], "segments": [], "open": true}"#,
    ] {
        assert!(serde_json::from_str::<Polyline>(bad).is_err(), "{bad}");
    }
}
