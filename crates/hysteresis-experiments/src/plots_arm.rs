//! SVG drawings of an arm from its forward kinematics, in the manner of the paper's Fig. 3 and
//! Fig. 8 right (the iCub holding a stick): for any [`ArmDescription`] (the iCub preset has 7
//! joints, the torso-released one 10).
//!
//! Each link is a segment between the origins of consecutive link frames
//! ([`arm_polyline`]); the hand carries its point axis (red), grasp axis (green) and their
//! normal point x grasp (blue; the iCub's hand z) ([`hand_axes`]). [`draw_scenes`] draws one row per [`Scene`], two views per row on one
//! metric scale (equal aspect, the same pixels per metre in both views of a row):
//!
//! - **view along +x**: the camera on the root frame's -x side looking along +x, z up. The
//!   horizontal axis is root y, increasing to the *left* (a true view, not a mirror image). For
//!   the iCub (root x points backward) this is the front view, its left arm (-y) on the
//!   viewer's right; for the Panda (x forward) it is seen from behind.
//! - **view along +y**: the camera on the -y side looking along +y, z up. The horizontal axis
//!   is root x, increasing to the right: the iCub seen from its left side, its front (-x) on
//!   the left; the Panda from its right side.
//!
//! The captions name the views by the root frame only, so they hold for any arm.
//!
//! Plotters, SVG back-end, written atomically, in the style of [`crate::plots_ik`].

use std::path::Path;

use glam::{DAffine3, DVec3};
use plotters::coord::Shift;
use plotters::prelude::*;
use tool_use::ArmDescription;

use crate::ExperimentError;
use crate::figures::plot_error;
use crate::io::write_atomic;

/// One posture of the arm in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmPose {
    /// Which arm of the drawing (index into [`draw_scenes_of`]'s arms; 0 for
    /// [`draw_scenes`]).
    pub arm: usize,
    /// The joint angles (chain order, the arm's `dof` of them; rad).
    pub q: Vec<f64>,
    /// The legend entry.
    pub label: String,
    /// The colour of the links and joint dots (RGB).
    pub color: (u8, u8, u8),
}

/// One row of a drawing: some postures of the arm and some sticks, seen from the front and from
/// the side.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The row's title.
    pub title: String,
    /// The postures, drawn in order (later ones on top).
    pub poses: Vec<ArmPose>,
    /// Sticks as segments (end points in the root frame, m).
    pub sticks: Vec<[DVec3; 2]>,
    /// The length of the drawn hand axes (m), e.g. 0.05.
    pub axis_length_m: f64,
}

/// Colour of the point axis.
const POINT: RGBColor = RGBColor(214, 39, 40);
/// Colour of the grasp axis.
const GRASP: RGBColor = RGBColor(44, 160, 44);
/// Colour of the palm normal.
const NORMAL: RGBColor = RGBColor(31, 119, 180);
/// Colour of the sticks.
const STICK: RGBColor = RGBColor(140, 90, 45);

/// Two link origins closer than this (m) are one point of the polyline.
const SAME_POINT_M: f64 = 1e-12;

/// The origins of the link frames from the base to the tip (root frame, m): the base origin
/// first, then every link frame of [`icub_kinematics::Chain::forward_all`] in
/// [`icub_kinematics::Chain::link_names`] order, the tip last; a point within 1e-12 m of the
/// previous one (a fixed joint without translation, or joints whose frames share an origin) is
/// skipped. The links are the segments between consecutive points.
///
/// # Errors
/// [`ExperimentError::Kinematics`] for a `q` of the wrong length or with non-finite values.
pub fn arm_polyline(arm: &ArmDescription, q: &[f64]) -> Result<Vec<DVec3>, ExperimentError> {
    let chain = arm.chain();
    let mut frames = vec![DAffine3::IDENTITY; chain.n_links()];
    chain.forward_all(q, &mut frames)?;
    let mut points = vec![DVec3::ZERO];
    for frame in &frames {
        let p = frame.translation;
        if points
            .last()
            .is_some_and(|last| last.distance(p) > SAME_POINT_M)
        {
            points.push(p);
        }
    }
    Ok(points)
}

/// The hand's axes at `q` in the root frame, as (origin, unit direction) pairs, all three at
/// the hand position (the tip frame's origin): the point axis, the grasp axis (the arm's
/// [`tool_use::HandAxes`] rotated by FK) and their normal `point x grasp` (for the iCub,
/// hand x, y and z: out of the left palm, out of the back of the right hand).
///
/// # Errors
/// [`ExperimentError::Kinematics`] for a `q` of the wrong length or with non-finite values.
pub fn hand_axes(arm: &ArmDescription, q: &[f64]) -> Result<[(DVec3, DVec3); 3], ExperimentError> {
    let pose = arm.chain().forward(q)?;
    let hand = arm.hand();
    let p = pose.translation;
    let point = (pose.matrix3 * hand.point_axis).normalize();
    let grasp = (pose.matrix3 * hand.grasp_axis).normalize();
    let normal = point.cross(grasp).normalize();
    Ok([(p, point), (p, grasp), (p, normal)])
}

/// A pose with its geometry computed.
struct DrawnPose<'a> {
    pose: &'a ArmPose,
    points: Vec<DVec3>,
    axes: [(DVec3, DVec3); 3],
}

/// The two views: a 3-D point to (horizontal, vertical) plot coordinates. The plotted
/// horizontal coordinate of the front view is -y (y increasing to the left); its tick labels
/// show y.
#[derive(Clone, Copy, PartialEq, Eq)]
enum View {
    Front,
    Side,
}

impl View {
    fn project(self, p: DVec3) -> (f64, f64) {
        match self {
            Self::Front => (-p.y, p.z),
            Self::Side => (p.x, p.z),
        }
    }

    fn caption(self) -> &'static str {
        match self {
            Self::Front => "view along +x (from the root frame's -x side: on the iCub, its front)",
            Self::Side => "view along +y (from the root frame's -y side: on the iCub, its left)",
        }
    }

    fn x_desc(self) -> &'static str {
        match self {
            Self::Front => "y, root frame (m), increasing to the left (-y on the right)",
            Self::Side => "x, root frame (m)",
        }
    }

    /// The tick label of plot coordinate `u` (the root coordinate it stands for).
    fn tick(self, u: f64) -> String {
        let v = match self {
            Self::Front => -u,
            Self::Side => u,
        };
        let v = if v.abs() < 1e-9 { 0.0 } else { v };
        format!("{v:.2}")
    }
}

/// Plot ranges of the two views of one scene on one metric scale.
struct Ranges {
    front: (std::ops::Range<f64>, std::ops::Range<f64>),
    side: (std::ops::Range<f64>, std::ops::Range<f64>),
}

/// The padded bounding box (u range, v range) of the projected points.
fn bbox(view: View, points: &[DVec3]) -> ([f64; 2], [f64; 2]) {
    let mut u = [f64::INFINITY, f64::NEG_INFINITY];
    let mut v = [f64::INFINITY, f64::NEG_INFINITY];
    for p in points {
        let (a, b) = view.project(*p);
        u = [u[0].min(a), u[1].max(a)];
        v = [v[0].min(b), v[1].max(b)];
    }
    let extent = (u[1] - u[0]).max(v[1] - v[0]);
    let pad = (0.06 * extent).max(0.03);
    ([u[0] - pad, u[1] + pad], [v[0] - pad, v[1] + pad])
}

/// Ranges for both views such that one metre is the same number of pixels horizontally and
/// vertically in both, given the plotting areas' pixel spans (`pixels` = (width, height)).
fn equal_scale_ranges(points: &[DVec3], pixels: (f64, f64)) -> Ranges {
    let (pw, ph) = (pixels.0.max(1.0), pixels.1.max(1.0));
    let boxes = [bbox(View::Front, points), bbox(View::Side, points)];
    // Pixels per metre: the largest scale at which every box fits.
    let k = boxes
        .iter()
        .map(|(u, v)| (pw / (u[1] - u[0])).min(ph / (v[1] - v[0])))
        .fold(f64::INFINITY, f64::min);
    let centred = |(u, v): &([f64; 2], [f64; 2])| {
        let (cu, cv) = (0.5 * (u[0] + u[1]), 0.5 * (v[0] + v[1]));
        let (hu, hv) = (0.5 * pw / k, 0.5 * ph / k);
        ((cu - hu)..(cu + hu), (cv - hv)..(cv + hv))
    };
    Ranges {
        front: centred(&boxes[0]),
        side: centred(&boxes[1]),
    }
}

/// The chart builder of every view (the same margins, so the same plotting area).
fn builder<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut b = ChartBuilder::on(area);
    b.margin(12).x_label_area_size(42).y_label_area_size(55);
    b
}

/// Draws one view of one scene on `area` (already titled with [`View::caption`]).
fn draw_view(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    view: View,
    ranges: (std::ops::Range<f64>, std::ops::Range<f64>),
    scene: &Scene,
    poses: &[DrawnPose<'_>],
) -> Result<(), ExperimentError> {
    let mut chart = builder(area)
        .build_cartesian_2d(ranges.0, ranges.1)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(view.x_desc())
        .y_desc("z, root frame (m) (up)")
        .x_label_formatter(&|u| view.tick(*u))
        .y_label_formatter(&|v| View::Side.tick(*v))
        .light_line_style(BLACK.mix(0.05))
        .bold_line_style(BLACK.mix(0.12))
        .draw()
        .map_err(plot_error)?;
    let proj = |p: DVec3| view.project(p);
    // The root origin.
    chart
        .draw_series(std::iter::once(
            EmptyElement::at(proj(DVec3::ZERO))
                + Rectangle::new([(-5, -5), (5, 5)], BLACK.filled()),
        ))
        .map_err(plot_error)?;
    for stick in &scene.sticks {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![proj(stick[0]), proj(stick[1])],
                STICK.stroke_width(7),
            )))
            .map_err(plot_error)?;
        // Round ends, so that a stick along the line of sight still shows as a dot.
        chart
            .draw_series(
                stick
                    .iter()
                    .map(|p| Circle::new(proj(*p), 4, STICK.filled())),
            )
            .map_err(plot_error)?;
    }
    let len = scene.axis_length_m;
    for drawn in poses {
        let (r, g, b) = drawn.pose.color;
        let color = RGBColor(r, g, b);
        chart
            .draw_series(std::iter::once(PathElement::new(
                drawn.points.iter().map(|p| proj(*p)).collect::<Vec<_>>(),
                color.stroke_width(4),
            )))
            .map_err(plot_error)?;
        chart
            .draw_series(drawn.points.iter().map(|p| {
                EmptyElement::at(proj(*p))
                    + Circle::new((0, 0), 4, color.filled())
                    + Circle::new((0, 0), 4, BLACK.stroke_width(1))
            }))
            .map_err(plot_error)?;
        for ((origin, dir), axis_color) in drawn.axes.iter().zip([POINT, GRASP, NORMAL]) {
            chart
                .draw_series(arrow(
                    proj(*origin),
                    proj(*origin + len * *dir),
                    len,
                    axis_color,
                ))
                .map_err(plot_error)?;
        }
    }
    Ok(())
}

/// An arrow from `a` to `b` (plot coordinates): the shaft and, unless the projected arrow is
/// very short (the axis along the line of sight), a head of 30 % of `len`.
fn arrow(a: (f64, f64), b: (f64, f64), len: f64, color: RGBColor) -> Vec<PathElement<(f64, f64)>> {
    let style = color.stroke_width(3);
    let mut out = vec![PathElement::new(vec![a, b], style)];
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l = dx.hypot(dy);
    if l > 0.15 * len {
        let (ux, uy) = (dx / l, dy / l);
        let h = 0.3 * len.min(l);
        let (c, s) = (0.93969, 0.34202); // cos, sin of 20 deg
        let back = |sign: f64| {
            (
                b.0 - h * (c * ux - sign * s * uy),
                b.1 - h * (sign * s * ux + c * uy),
            )
        };
        out.push(PathElement::new(vec![back(1.0), b, back(-1.0)], style));
    }
    out
}

/// The legend column of one scene (pixel coordinates).
fn draw_legend(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    scene: &Scene,
) -> Result<(), ExperimentError> {
    let font = ("sans-serif", 13);
    let mut y = 60;
    let mut entry = |sample: &dyn Fn(i32) -> Result<(), ExperimentError>, text: &str| {
        sample(y)?;
        area.draw(&Text::new(text.to_owned(), (44, y - 7), font))
            .map_err(plot_error)?;
        y += 22;
        Ok::<(), ExperimentError>(())
    };
    let line = |color: RGBColor, width: u32| {
        move |y: i32| {
            area.draw(&PathElement::new(
                vec![(8, y), (36, y)],
                color.stroke_width(width),
            ))
            .map_err(plot_error)
        }
    };
    for pose in &scene.poses {
        let (r, g, b) = pose.color;
        entry(&line(RGBColor(r, g, b), 4), &pose.label)?;
    }
    if !scene.sticks.is_empty() {
        entry(&line(STICK, 7), "stick")?;
    }
    let len_mm = 1000.0 * scene.axis_length_m;
    entry(&line(POINT, 3), &format!("point axis ({len_mm:.0} mm)"))?;
    entry(&line(GRASP, 3), "grasp axis")?;
    entry(&line(NORMAL, 3), "point x grasp (hand z)")?;
    entry(
        &|y| {
            area.draw(&Rectangle::new([(17, y - 5), (27, y + 5)], BLACK.filled()))
                .map_err(plot_error)
        },
        "root origin",
    )?;
    entry(
        &|y| {
            area.draw(&Circle::new((22, y), 4, BLACK.stroke_width(1)))
                .map_err(plot_error)
        },
        "link frame origins",
    )?;
    Ok(())
}

/// Checks a scene's numbers and computes its poses' geometry.
fn prepare<'a>(
    arms: &[&ArmDescription],
    index: usize,
    scene: &'a Scene,
) -> Result<Vec<DrawnPose<'a>>, ExperimentError> {
    let field = format!("scenes[{index}]");
    if !(scene.axis_length_m.is_finite() && scene.axis_length_m > 0.0) {
        return Err(ExperimentError::config(
            format!("{field}.axis_length_m"),
            format!("must be finite and > 0, got {}", scene.axis_length_m),
        ));
    }
    if let Some(i) = scene
        .sticks
        .iter()
        .position(|s| !s.iter().all(|p| p.is_finite()))
    {
        return Err(ExperimentError::config(
            format!("{field}.sticks[{i}]"),
            "the end points must be finite",
        ));
    }
    scene
        .poses
        .iter()
        .enumerate()
        .map(|(i, pose)| {
            let arm = arms.get(pose.arm).ok_or_else(|| {
                ExperimentError::config(
                    format!("{field}.poses[{i}].arm"),
                    format!("arm {} of {}", pose.arm, arms.len()),
                )
            })?;
            let wrap = |e: ExperimentError| {
                ExperimentError::config(
                    format!("{field}.poses[{i}].q"),
                    format!("pose `{}` of arm `{}`: {e}", pose.label, arm.name()),
                )
            };
            Ok(DrawnPose {
                pose,
                points: arm_polyline(arm, &pose.q).map_err(wrap)?,
                axes: hand_axes(arm, &pose.q).map_err(wrap)?,
            })
        })
        .collect()
}

/// Width of the SVG (px).
const WIDTH: u32 = 1400;
/// Width of each row's legend column (px).
const LEGEND_WIDTH: u32 = 220;
/// Height of one row (px).
const ROW_HEIGHT: u32 = 560;

/// Draws `scenes` of `arm` into one SVG at `path`: one row per scene with its title, the front
/// and the side view (see the module documentation) on one metric scale, and a legend. Each
/// pose: its links as a thick polyline in its colour through dots at the link frame origins,
/// and the hand's point axis (red), grasp axis (green) and point x grasp (blue) as arrows of
/// `axis_length_m`; each stick a thick brown segment; a black square at the root origin.
///
/// # Errors
/// [`ExperimentError::Config`] for no scenes, a non-positive or non-finite axis length, a
/// non-finite stick end, or a pose whose `q` the arm's FK rejects (wrong length, non-finite;
/// the field names the scene and pose); [`ExperimentError::Io`] if the file cannot be written.
pub fn draw_scenes(
    arm: &ArmDescription,
    scenes: &[Scene],
    path: &Path,
) -> Result<(), ExperimentError> {
    draw_scenes_of(&[arm], scenes, path)
}

/// [`draw_scenes`] with several arms on one root frame (e.g. both arms of a humanoid): each
/// pose names its arm ([`ArmPose::arm`]).
///
/// # Errors
/// As [`draw_scenes`], and [`ExperimentError::Config`] for a pose naming no arm.
pub fn draw_scenes_of(
    arms: &[&ArmDescription],
    scenes: &[Scene],
    path: &Path,
) -> Result<(), ExperimentError> {
    if scenes.is_empty() {
        return Err(ExperimentError::config("scenes", "need at least one scene"));
    }
    let prepared = scenes
        .iter()
        .enumerate()
        .map(|(i, s)| prepare(arms, i, s))
        .collect::<Result<Vec<_>, _>>()?;
    let height = ROW_HEIGHT * u32::try_from(scenes.len()).unwrap_or(u32::MAX / ROW_HEIGHT);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let rows = root.split_evenly((scenes.len(), 1));
        for ((row, scene), poses) in rows.iter().zip(scenes).zip(&prepared) {
            let row = row
                .titled(&scene.title, ("sans-serif", 18))
                .map_err(plot_error)?;
            let (views, legend) = row.split_horizontally(WIDTH - LEGEND_WIDTH);
            let panels = views.split_evenly((1, 2));
            let front = panels[0]
                .titled(View::Front.caption(), ("sans-serif", 14))
                .map_err(plot_error)?;
            let side = panels[1]
                .titled(View::Side.caption(), ("sans-serif", 14))
                .map_err(plot_error)?;
            // The plotting area's pixel span, from a chart built (which draws nothing) on the
            // front panel; the side panel has the same size.
            let (xs, ys) = builder(&front)
                .build_cartesian_2d(0f64..1f64, 0f64..1f64)
                .map_err(plot_error)?
                .plotting_area()
                .get_pixel_range();
            let pixels = (
                f64::from((xs.end - xs.start - 1).max(1)),
                f64::from((ys.end - ys.start - 1).max(1)),
            );
            let mut points: Vec<DVec3> = vec![DVec3::ZERO];
            for d in poses {
                points.extend(&d.points);
                points.extend(d.axes.iter().map(|(o, a)| *o + scene.axis_length_m * *a));
            }
            points.extend(scene.sticks.iter().flatten());
            let ranges = equal_scale_ranges(&points, pixels);
            draw_view(&front, View::Front, ranges.front, scene, poses)?;
            draw_view(&side, View::Side, ranges.side, scene, poses)?;
            draw_legend(&legend, scene)?;
        }
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}
