//! The rule that picks the embodied stick, on hand-made scans (the real scan takes seconds per
//! line and is run by `examples/graspability.rs`).

use glam::DVec3;
use hysteresis_experiments::graspability_report::{
    CandidateLine, LineReport, MIN_ZONE_POINTS, Thumb, candidate_lines, choose_embodied,
    graspability_svg,
};
use stick_tool::EndThumbs;
use tool_use::graspability::{LineScan, PointReach};

const STEP: f64 = 0.025;

/// A single-line case: what, pattern, expected (end thumbs, left zone points, right zone points).
type SingleCase = (
    &'static str,
    &'static str,
    Option<(EndThumbs, usize, usize)>,
);

/// A multi-line case: what, lines as (name, joints, pattern), the name expected.
type MultiCase = (
    &'static str,
    Vec<(&'static str, usize, &'static str)>,
    Option<&'static str>,
);

fn point(reached: bool) -> PointReach {
    PointReach {
        reached,
        families: vec![reached, false],
        position_error_m: if reached { 1e-6 } else { 0.05 },
        axis_error_rad: 0.0,
    }
}

/// A scan along `axis` through `centre` from a pattern, one character per point: `B` both
/// directions, `+` only the thumb along +axis, `-` only along -axis, `.` neither; the points
/// are `STEP` apart and centred on t = 0.
fn scan(pattern: &str, centre: DVec3, axis: DVec3) -> LineScan {
    let n = pattern.len();
    let t_m = (0..n)
        .map(|i| (i as f64 - 0.5 * (n as f64 - 1.0)) * STEP)
        .collect();
    let (plus, minus) = pattern
        .chars()
        .map(|c| match c {
            'B' => (point(true), point(true)),
            '+' => (point(true), point(false)),
            '-' => (point(false), point(true)),
            '.' => (point(false), point(false)),
            other => panic!("bad pattern character {other:?}"),
        })
        .unzip();
    LineScan {
        centre_m: centre,
        axis,
        t_m,
        plus,
        minus,
    }
}

fn report(name: &str, dof: usize, pattern: &str) -> LineReport {
    let centre = DVec3::new(-0.2, -0.3, 0.1);
    let line = CandidateLine {
        name: name.into(),
        centre_m: centre,
        axis: DVec3::Y,
    };
    LineReport::new("arm", dof, line, scan(pattern, centre, DVec3::Y)).unwrap()
}

/// One line at a time: which patterns qualify, and with which end thumbs and zone sizes.
#[test]
fn choose_embodied_reads_the_end_thumbs_off_single_lines() {
    let cases: [SingleCase; 9] = [
        (
            "outward: minus below, plus above",
            "..--BBBB+++.",
            Some((EndThumbs::Outward, 2, 3)),
        ),
        (
            "inward (the paper's): plus below, minus above",
            "+++BBB--..",
            Some((EndThumbs::Inward, 3, 2)),
        ),
        ("no zones", "..BBBB..", None),
        ("both everywhere", "BBBBBB", None),
        ("nothing reachable", "......", None),
        ("same direction at both ends (minus)", ".--BBB--.", None),
        ("same direction at both ends (plus)", "++BBB++", None),
        ("a one-point zone is too short", ".-BBBB++.", None),
        (
            "a zone stops where the direction changes",
            "+--BBB-++",
            None,
        ),
    ];
    for (what, pattern, expected) in cases {
        let r = report(what, 7, pattern);
        let got = choose_embodied(std::slice::from_ref(&r), MIN_ZONE_POINTS);
        assert_eq!(
            got.as_ref().map(|c| (
                c.stick.morphology.end_thumbs,
                c.left_zone.points,
                c.right_zone.points
            )),
            expected,
            "{what}: {pattern}"
        );
    }
    // A zone that changes direction ends there: "+--BBB-++" has left zone minus x2, right
    // minus x1.
    let r = report("", 7, "+--BBB-++");
    assert_eq!(
        r.left_zone.map(|z| (z.thumb, z.points)),
        Some((Thumb::Minus, 2))
    );
    assert_eq!(
        r.right_zone.map(|z| (z.thumb, z.points)),
        Some((Thumb::Minus, 1))
    );
    // With one-point zones allowed, ".-BBBB++." qualifies.
    let r = report("", 7, ".-BBBB++.");
    let c = choose_embodied(&[r], 1).unwrap();
    assert_eq!(c.stick.morphology.end_thumbs, EndThumbs::Outward);
}

/// The stick of a chosen line: centred on the middle of B, w = (|B| + step) / 2,
/// h = w + step * min(zone points), tool z = root x made orthogonal to the axis.
#[test]
fn the_chosen_stick_is_centred_on_the_both_run() {
    // 12 points, t from -0.1375 to 0.1375 m; B = indices 4..=7, zones of 2 and 3 points.
    let r = report("outward", 10, "..--BBBB+++.");
    let c = choose_embodied(std::slice::from_ref(&r), MIN_ZONE_POINTS).unwrap();
    let t = &r.scan.t_m;
    let mid = 0.5 * (t[4] + t[7]);
    assert!((c.both_span_m[0] - t[4]).abs() < 1e-12 && (c.both_span_m[1] - t[7]).abs() < 1e-12);
    assert!((c.centre_t_m - mid).abs() < 1e-12);
    assert!((c.t_step_m - STEP).abs() < 1e-12);
    let w = c.stick.morphology.indifference_half_width_m;
    assert!((w - 0.5 * (3.0 * STEP + STEP)).abs() < 1e-12, "w = {w}");
    // The zones hold 2 and 3 points: the symmetric part is 2.
    assert!((c.half_length_m() - (w + 2.0 * STEP)).abs() < 1e-12);
    assert!((c.stick.length_m - 2.0 * (w + 2.0 * STEP)).abs() < 1e-12);
    c.stick.validate().unwrap();
    let p = &c.placement;
    assert!(p.stick_centre_m.distance(r.line.centre_m + mid * DVec3::Y) < 1e-12);
    assert!(p.tool_x_in_root.distance(DVec3::Y) < 1e-12);
    assert!(p.tool_z_in_root.distance(DVec3::X) < 1e-12);
    assert_eq!((c.arm.as_str(), c.dof), ("arm", 10));
    assert_eq!(c.line_name, "outward");
    // A line along root x takes root z as the tool z (root x is parallel to it).
    let centre = DVec3::new(-0.1, -0.4, 0.2);
    let line = CandidateLine {
        name: "sagittal".into(),
        centre_m: centre,
        axis: DVec3::X,
    };
    let r = LineReport::new("arm", 7, line, scan("--BB++", centre, DVec3::X)).unwrap();
    let c = choose_embodied(&[r], MIN_ZONE_POINTS).unwrap();
    assert!(c.placement.tool_z_in_root.distance(DVec3::Z) < 1e-12);
    assert!(c.placement.tool_x_in_root.distance(DVec3::X) < 1e-12);
}

/// Several lines: the longest B among the eligible wins, then fewer joints, then the first.
#[test]
fn among_eligible_lines_the_longest_both_run_wins() {
    let cases: [MultiCase; 5] = [
        (
            "longest B wins",
            vec![
                ("short", 7, "--BB++"),
                ("long", 10, "--BBBBB++"),
                ("middle", 7, "++BBB--"),
            ],
            Some("long"),
        ),
        (
            "a longer B without zones does not count",
            vec![("no zones", 7, "..BBBBBBBB.."), ("short", 10, "--BB++")],
            Some("short"),
        ),
        (
            "equal B: fewer joints",
            vec![("ten", 10, "--BBB++"), ("seven", 7, "++BBB--")],
            Some("seven"),
        ),
        (
            "equal B and joints: the first",
            vec![("first", 7, "--BBB++"), ("second", 7, "++BBB--")],
            Some("first"),
        ),
        (
            "none eligible",
            vec![("same", 7, "--BBB--"), ("none", 10, "BBBB")],
            None,
        ),
    ];
    for (what, lines, expected) in cases {
        let reports: Vec<LineReport> = lines
            .iter()
            .map(|&(name, dof, pattern)| report(name, dof, pattern))
            .collect();
        let got = choose_embodied(&reports, MIN_ZONE_POINTS);
        assert_eq!(
            got.as_ref().map(|c| c.line_name.as_str()),
            expected,
            "{what}"
        );
    }
}

#[test]
fn reports_check_their_scan_and_the_figure_marks_the_choice() {
    // A scan whose entries do not match its coordinates is an error naming the line.
    let mut s = scan("BB++", DVec3::ZERO, DVec3::Y);
    s.minus.pop();
    let line = CandidateLine {
        name: "broken".into(),
        centre_m: DVec3::ZERO,
        axis: DVec3::Y,
    };
    let err = LineReport::new("arm", 7, line, s).unwrap_err();
    assert!(err.to_string().contains("broken"), "{err}");
    // The six candidate lines have distinct names and unit-ish axes.
    let lines = candidate_lines();
    assert_eq!(lines.len(), 6);
    for (i, l) in lines.iter().enumerate() {
        assert!((l.axis.length() - 1.0).abs() < 0.01, "{}", l.name);
        assert!(lines[..i].iter().all(|o| o.name != l.name));
    }
    // The figure: an SVG with one row label per report and the choice marked.
    let reports = vec![
        report("plain", 7, "..BB.."),
        report("picked", 10, "--BBB++"),
    ];
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("graspability_svg");
    let path = dir.join("graspability.svg");
    graspability_svg(&reports, &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"));
    for needle in [
        "arm (7 joints): plain",
        "arm (10 joints): picked [chosen]",
        "both directions",
        "(m",
    ] {
        assert!(svg.contains(needle), "the SVG lacks {needle}");
    }
    assert!(graspability_svg(&[], &path).is_err());
}
