//! Where the iCub left arm can grasp a stick, and the rule that picks the embodied stick.
//!
//! [`candidate_lines`] are the stick lines measured in `docs/frames.md`; [`scan_candidates`]
//! scans each of them for each arm with [`tool_use::graspability::scan_line`] (both thumb
//! directions at every coordinate); [`choose_embodied`] reads off the line whose reachable
//! pattern looks most like the paper's stick morphology (a middle where both thumb directions
//! are reachable, an end zone on each side with only one) and builds that stick;
//! [`graspability_svg`] draws the scans.
//!
//! A solver miss does not prove a grasp impossible, so every span is a lower bound of what the
//! arm can do (see [`tool_use::graspability`]).

use std::path::Path;

use glam::DVec3;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use stick_tool::{EndThumbs, GraspMorphology, Stick};
use tool_use::graspability::{GraspabilityConfig, LineScan, Span, scan_line};
use tool_use::{ArmDescription, Placement};

use crate::ExperimentError;
use crate::figures::plot_error;
use crate::io::write_atomic;

/// The smallest end zone (scan points) [`choose_embodied`] accepts in the published choice:
/// two points, so that one stray solver success is not an end zone.
pub const MIN_ZONE_POINTS: usize = 2;

/// A stick line to scan: a point and a direction in the root frame (x backward, y right, z up).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CandidateLine {
    /// A short name, e.g. `nominal +y`.
    pub name: String,
    /// The line's centre, t = 0 (root frame, m).
    pub centre_m: DVec3,
    /// The line's direction (root frame; not necessarily unit: the scan normalises it). Its
    /// positive end is the stick's right end.
    pub axis: DVec3,
}

impl CandidateLine {
    /// A line named `name` through `centre_m` along `axis`.
    pub fn new(name: impl Into<String>, centre_m: [f64; 3], axis: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            centre_m: DVec3::from(centre_m),
            axis: DVec3::from(axis),
        }
    }
}

/// The six lines of `docs/frames.md`: the nominal stick of the paper's reading (in front of the
/// left shoulder along root +y), three lines tilted down toward the left, one vertical and one
/// sagittal (front to back) line beside the arm.
pub fn candidate_lines() -> Vec<CandidateLine> {
    vec![
        CandidateLine::new("nominal +y", [-0.225, -0.2, 0.125], [0.0, 1.0, 0.0]),
        CandidateLine::new(
            "tilted (-0.13, 0.48, -0.87)",
            [-0.191, -0.378, 0.065],
            [-0.13, 0.48, -0.87],
        ),
        CandidateLine::new(
            "tilted (0, 0.5, -0.87)",
            [-0.220, -0.331, 0.055],
            [0.0, 0.5, -0.87],
        ),
        CandidateLine::new(
            "tilted (-0.35, 0.61, -0.71)",
            [-0.215, -0.350, 0.070],
            [-0.35, 0.61, -0.71],
        ),
        CandidateLine::new("vertical +z", [-0.140, -0.420, 0.138], [0.0, 0.0, 1.0]),
        CandidateLine::new("sagittal +x", [-0.112, -0.460, 0.180], [1.0, 0.0, 0.0]),
    ]
}

/// A thumb direction along a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Thumb {
    /// The grasp axis along +axis (thumb toward the line's positive, right end).
    Plus,
    /// The grasp axis along -axis (thumb toward the line's negative, left end).
    Minus,
}

/// An end zone: consecutive scan points next to the both-directions run where exactly one
/// thumb direction is reachable, the same one at every point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// The one reachable direction.
    pub thumb: Thumb,
    /// Number of scan points.
    pub points: usize,
    /// The first and last coordinate along the line, lower first (m).
    pub span_m: Span,
}

/// One arm on one line: the scan and what the rule reads from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineReport {
    /// The arm's name ([`ArmDescription::name`]).
    pub arm: String,
    /// The arm's number of joints.
    pub dof: usize,
    /// The scanned line.
    pub line: CandidateLine,
    /// The scan.
    pub scan: LineScan,
    /// Longest run with the thumb along +axis reachable (m).
    pub plus_span_m: Option<Span>,
    /// Longest run with the thumb along -axis reachable (m).
    pub minus_span_m: Option<Span>,
    /// B: the longest run with both directions reachable (m; the first of equally long runs).
    pub both_span_m: Option<Span>,
    /// Number of scan points in B (0 without one).
    pub both_points: usize,
    /// The end zone immediately below B, if its first point holds exactly one direction.
    pub left_zone: Option<Zone>,
    /// The end zone immediately above B, likewise.
    pub right_zone: Option<Zone>,
}

/// The exactly-one reachable direction at point `i`, if any.
fn single(scan: &LineScan, i: usize) -> Option<Thumb> {
    match (scan.plus[i].reached, scan.minus[i].reached) {
        (true, false) => Some(Thumb::Plus),
        (false, true) => Some(Thumb::Minus),
        _ => None,
    }
}

/// The zone walked from B outward over `indices` (nearest first).
fn walk_zone(scan: &LineScan, mut indices: impl Iterator<Item = usize>) -> Option<Zone> {
    let first = indices.next()?;
    let thumb = single(scan, first)?;
    let mut last = first;
    let mut points = 1;
    for i in indices {
        if single(scan, i) != Some(thumb) {
            break;
        }
        last = i;
        points += 1;
    }
    let (a, b) = (scan.t_m[first], scan.t_m[last]);
    Some(Zone {
        thumb,
        points,
        span_m: [a.min(b), a.max(b)],
    })
}

/// The longest run (first of equals) of points with both directions reachable, as indices.
fn both_run(scan: &LineScan) -> Option<(usize, usize)> {
    let mut best: Option<(usize, usize)> = None;
    let mut start = None;
    let n = scan.t_m.len();
    for i in 0..=n {
        let on = i < n && scan.plus[i].reached && scan.minus[i].reached;
        match (on, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if best.is_none_or(|(a, b)| i - 1 - s > b - a) {
                    best = Some((s, i - 1));
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// The scan's step (m): the mean spacing of its coordinates; `None` for fewer than two.
fn scan_step(scan: &LineScan) -> Option<f64> {
    let n = scan.t_m.len();
    (n >= 2).then(|| (scan.t_m[n - 1] - scan.t_m[0]) / (n - 1) as f64)
}

impl LineReport {
    /// The report of `scan` (arm `arm` with `dof` joints on `line`): the spans, B and its end
    /// zones.
    ///
    /// # Errors
    /// [`ExperimentError::Generation`] if the scan's `plus` or `minus` does not have one entry
    /// per coordinate, or the coordinates are not finite and increasing.
    pub fn new(
        arm: impl Into<String>,
        dof: usize,
        line: CandidateLine,
        scan: LineScan,
    ) -> Result<Self, ExperimentError> {
        let n = scan.t_m.len();
        let bad = |reason: String| ExperimentError::Generation {
            what: format!("the graspability report of `{}`", line.name),
            reason,
        };
        if scan.plus.len() != n || scan.minus.len() != n {
            return Err(bad(format!(
                "{n} coordinates but {} plus and {} minus entries",
                scan.plus.len(),
                scan.minus.len()
            )));
        }
        if scan.t_m.iter().any(|t| !t.is_finite()) || scan.t_m.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad("the coordinates are not finite and increasing".into()));
        }
        let run = both_run(&scan);
        let (left_zone, right_zone) = match run {
            Some((a, b)) => (walk_zone(&scan, (0..a).rev()), walk_zone(&scan, b + 1..n)),
            None => (None, None),
        };
        Ok(Self {
            arm: arm.into(),
            dof,
            plus_span_m: scan.plus_span(),
            minus_span_m: scan.minus_span(),
            both_span_m: run.map(|(a, b)| [scan.t_m[a], scan.t_m[b]]),
            both_points: run.map_or(0, |(a, b)| b - a + 1),
            left_zone,
            right_zone,
            line,
            scan,
        })
    }

    /// The end-thumb pattern of the zones, if both exist, hold at least `min_zone_points`
    /// points each and opposite directions: [`EndThumbs::Outward`] for minus below B and plus
    /// above, [`EndThumbs::Inward`] (the paper's) for plus below and minus above.
    pub fn end_thumbs(&self, min_zone_points: usize) -> Option<EndThumbs> {
        let (l, r) = (self.left_zone?, self.right_zone?);
        if l.points < min_zone_points.max(1) || r.points < min_zone_points.max(1) {
            return None;
        }
        match (l.thumb, r.thumb) {
            (Thumb::Minus, Thumb::Plus) => Some(EndThumbs::Outward),
            (Thumb::Plus, Thumb::Minus) => Some(EndThumbs::Inward),
            _ => None,
        }
    }
}

/// Scans every candidate line for every arm (arm-major order: all lines of `arms[0]` first).
///
/// # Errors
/// [`ExperimentError::ToolUse`] for a bad `cfg` or a kinematics failure.
pub fn scan_candidates(
    arms: &[&ArmDescription],
    cfg: &GraspabilityConfig,
) -> Result<Vec<LineReport>, ExperimentError> {
    let mut out = Vec::new();
    for arm in arms {
        for line in candidate_lines() {
            let scan = scan_line(arm, line.centre_m, line.axis, cfg)?;
            out.push(LineReport::new(arm.name(), arm.dof(), line, scan)?);
        }
    }
    Ok(out)
}

/// The embodied stick: where it lies and what its morphology is, read off one scanned line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmbodiedChoice {
    /// The arm whose scan was chosen.
    pub arm: String,
    /// Its number of joints.
    pub dof: usize,
    /// The chosen line's name.
    pub line_name: String,
    /// The stick's pose in the root frame: centred on the middle of B, tool x along the line's
    /// (unit) axis, tool z = root +x made orthogonal to it (root +z for a line along x).
    pub placement: Placement,
    /// The stick: half-length h = w + step * min(zone points), indifference half-width
    /// w = (|B| + step) / 2, the zones' end thumbs.
    pub stick: Stick,
    /// B, the both-directions run (line coordinates, m).
    pub both_span_m: Span,
    /// The coordinate of the stick centre along the line (m): the middle of B.
    pub centre_t_m: f64,
    /// The scan step (m).
    pub t_step_m: f64,
    /// The end zone below B.
    pub left_zone: Zone,
    /// The end zone above B.
    pub right_zone: Zone,
}

impl EmbodiedChoice {
    /// The stick's half-length (m).
    pub fn half_length_m(&self) -> f64 {
        0.5 * self.stick.length_m
    }
}

/// The embodied stick from `reports`, or `None` if no line qualifies.
///
/// For each report, B is the longest run of scan points where both thumb directions are
/// reachable; its left zone the run immediately below B where exactly one direction is
/// reachable (the same at every point), its right zone likewise above. A line is eligible when
/// both zones hold at least `min_zone_points` points (and at least one) and opposite
/// directions ([`LineReport::end_thumbs`]). Among the eligible lines the longest B wins; ties
/// go to fewer joints, then to the first report.
///
/// The stick is centred on the middle of B (centre = line centre + mid(B) along the unit
/// axis), with indifference half-width w = (|B| + step) / 2 (half a step of margin beyond each
/// edge of B) and half-length h = w + step * min(left points, right points) (the part of the
/// zones that is symmetric about the centre), length 2h.
pub fn choose_embodied(reports: &[LineReport], min_zone_points: usize) -> Option<EmbodiedChoice> {
    let mut best: Option<(&LineReport, EndThumbs, [f64; 2])> = None;
    for r in reports {
        let Some(end_thumbs) = r.end_thumbs(min_zone_points) else {
            continue;
        };
        let Some(both) = r.both_span_m else {
            continue;
        };
        let better = match best {
            None => true,
            Some((b, _, b_both)) => {
                let (len, b_len) = (both[1] - both[0], b_both[1] - b_both[0]);
                let tol = 1e-9 * len.abs().max(b_len.abs()).max(1e-3);
                len > b_len + tol || ((len - b_len).abs() <= tol && r.dof < b.dof)
            }
        };
        if better {
            best = Some((r, end_thumbs, both));
        }
    }
    let (r, end_thumbs, both) = best?;
    let step = scan_step(&r.scan)?;
    let (left, right) = (r.left_zone?, r.right_zone?);
    let axis = r.scan.axis.try_normalize()?;
    let mid = 0.5 * (both[0] + both[1]);
    let centre = r.scan.centre_m + mid * axis;
    let placement = Placement::through(centre, axis, DVec3::X)
        .or_else(|_| Placement::through(centre, axis, DVec3::Z))
        .ok()?;
    let w = 0.5 * (both[1] - both[0] + step);
    let h = w + step * left.points.min(right.points) as f64;
    Some(EmbodiedChoice {
        arm: r.arm.clone(),
        dof: r.dof,
        line_name: r.line.name.clone(),
        placement,
        stick: Stick {
            length_m: 2.0 * h,
            morphology: GraspMorphology {
                indifference_half_width_m: w,
                end_thumbs,
            },
        },
        both_span_m: both,
        centre_t_m: mid,
        t_step_m: step,
        left_zone: left,
        right_zone: right,
    })
}

/// Colour of a point where both directions are reachable.
const BOTH: RGBColor = RGBColor(44, 160, 44);
/// Colour of a point where only the thumb along +axis is reachable.
const PLUS_ONLY: RGBColor = RGBColor(255, 127, 14);
/// Colour of a point where only the thumb along -axis is reachable.
const MINUS_ONLY: RGBColor = RGBColor(31, 119, 180);
/// Colour of a point where neither is reachable.
const NONE: RGBColor = RGBColor(230, 230, 230);

/// The figure: one row per (arm, line) in the order of `reports` (first at the top), the
/// coordinate t along the line on the x axis, one cell per scan point coloured by the reachable
/// thumb directions; the line [`choose_embodied`] picks (with [`MIN_ZONE_POINTS`]) is framed,
/// with the chosen stick's ends (solid) and range of indifference (dashed) drawn over it.
///
/// # Errors
/// [`ExperimentError::Io`] if the file cannot be written; [`ExperimentError::Config`] for no
/// reports.
pub fn graspability_svg(reports: &[LineReport], path: &Path) -> Result<(), ExperimentError> {
    if reports.is_empty() {
        return Err(ExperimentError::config("reports", "nothing to draw"));
    }
    let choice = choose_embodied(reports, MIN_ZONE_POINTS);
    let chosen_row = choice.as_ref().and_then(|c| {
        reports
            .iter()
            .position(|r| r.arm == c.arm && r.line.name == c.line_name)
    });
    let step = reports
        .iter()
        .filter_map(|r| scan_step(&r.scan))
        .fold(f64::INFINITY, f64::min);
    let step = if step.is_finite() { step } else { 0.025 };
    let (t_lo, t_hi) = reports
        .iter()
        .flat_map(|r| r.scan.t_m.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    let (t_lo, t_hi) = if t_lo <= t_hi {
        (t_lo - 0.5 * step, t_hi + 0.5 * step)
    } else {
        (-1.0, 1.0)
    };
    let n = reports.len();
    // Row k (report k) sits at y = n - 1 - k, so the first report is on top.
    let y_of = |k: usize| (n - 1 - k) as f64;
    let labels: Vec<String> = reports
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let mark = if Some(k) == chosen_row {
                " [chosen]"
            } else {
                ""
            };
            format!("{} ({} joints): {}{mark}", r.arm, r.dof, r.line.name)
        })
        .collect();
    let mut svg = String::new();
    {
        let height = 150 + 34 * n as u32;
        let root = SVGBackend::with_string(&mut svg, (1150, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root
            .titled(
                "Where the iCub left arm can grasp a stick: thumb directions reached along each line (1 mm, 1 deg)",
                ("sans-serif", 17),
            )
            .map_err(plot_error)?;
        let (legend, main) = root.split_vertically(34);
        let font = ("sans-serif", 13).into_font();
        let entries = [
            (BOTH, "both directions".to_string()),
            (PLUS_ONLY, "only the thumb along +axis".to_string()),
            (MINUS_ONLY, "only the thumb along -axis".to_string()),
            (NONE, "neither".to_string()),
        ];
        let mut x = 90;
        for (color, text) in &entries {
            legend
                .draw(&Rectangle::new([(x, 10), (x + 18, 24)], color.filled()))
                .map_err(plot_error)?;
            legend
                .draw(&Text::new(text.as_str(), (x + 24, 11), font.clone()))
                .map_err(plot_error)?;
            x += 40 + 6 * text.len() as i32;
        }
        if choice.is_some() {
            legend
                .draw(&PathElement::new(
                    [(x, 17), (x + 18, 17)],
                    BLACK.stroke_width(2),
                ))
                .map_err(plot_error)?;
            legend
                .draw(&Text::new(
                    "chosen stick: ends (solid), indifference (dashed)",
                    (x + 24, 11),
                    font.clone(),
                ))
                .map_err(plot_error)?;
        }
        let mut chart = ChartBuilder::on(&main)
            .margin(12)
            .margin_right(24)
            .x_label_area_size(40)
            .y_label_area_size(320)
            .build_cartesian_2d(t_lo..t_hi, -0.5f64..n as f64 - 0.5)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("t, coordinate along the line from its centre (m; + is the axis direction)")
            .y_labels(n)
            .y_label_formatter(&|v| {
                let k = v.round();
                if (v - k).abs() > 1e-6 || k < 0.0 || k as usize >= n {
                    return String::new();
                }
                labels[n - 1 - k as usize].clone()
            })
            .draw()
            .map_err(plot_error)?;
        for (k, r) in reports.iter().enumerate() {
            let y = y_of(k);
            let half = scan_step(&r.scan).unwrap_or(step) * 0.5;
            chart
                .draw_series(r.scan.t_m.iter().enumerate().map(|(i, &t)| {
                    let color = match (r.scan.plus[i].reached, r.scan.minus[i].reached) {
                        (true, true) => BOTH,
                        (true, false) => PLUS_ONLY,
                        (false, true) => MINUS_ONLY,
                        (false, false) => NONE,
                    };
                    Rectangle::new([(t - half, y - 0.38), (t + half, y + 0.38)], color.filled())
                }))
                .map_err(plot_error)?;
        }
        if let (Some(c), Some(k)) = (&choice, chosen_row) {
            let y = y_of(k);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(t_lo, y - 0.48), (t_hi, y + 0.48)],
                    BLACK.stroke_width(2),
                )))
                .map_err(plot_error)?;
            let h = c.half_length_m();
            let w = c.stick.morphology.indifference_half_width_m;
            for s in [-1.0, 1.0] {
                chart
                    .draw_series(LineSeries::new(
                        [
                            (c.centre_t_m + s * h, y - 0.48),
                            (c.centre_t_m + s * h, y + 0.48),
                        ],
                        BLACK.stroke_width(3),
                    ))
                    .map_err(plot_error)?;
                chart
                    .draw_series(DashedLineSeries::new(
                        [
                            (c.centre_t_m + s * w, y - 0.48),
                            (c.centre_t_m + s * w, y + 0.48),
                        ],
                        4,
                        3,
                        BLACK.stroke_width(2),
                    ))
                    .map_err(plot_error)?;
            }
        }
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}
