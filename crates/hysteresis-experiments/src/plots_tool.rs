//! SVG figures of the tool ELM's dynamics, Fig. 5 and Fig. 6 (plotters, SVG back-end; written
//! atomically).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use stick_tool::Solution;

use crate::ExperimentError;
use crate::fig5::{Fig5Result, Fig5Trajectory};
use crate::fig6::{Fig6Panel, Fig6Result};
use crate::figures::plot_error;
use crate::io::write_atomic;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

const STICK: RGBColor = RGBColor(215, 25, 28);
const LEFT: RGBColor = RGBColor(44, 123, 182);
const RIGHT: RGBColor = RGBColor(26, 150, 65);
const STRAY: RGBColor = RGBColor(150, 150, 150);
const FLOW: RGBColor = RGBColor(120, 120, 120);
const LANDING: RGBColor = RGBColor(230, 120, 0);

fn trajectory_color(t: &Fig5Trajectory) -> RGBColor {
    match (t.converged, t.solution) {
        (false, _) => STRAY,
        (true, Solution::Left) => LEFT,
        (true, Solution::Right) => RIGHT,
    }
}

fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), ExperimentError>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.85))
        .label_font(("sans-serif", 12))
        .position(position)
        .draw()
        .map_err(plot_error)
}

/// The sample mark of one legend entry.
#[derive(Clone, Copy)]
enum Mark {
    Line(RGBColor, u32),
    Hollow,
    Filled,
    Landing,
    Cross,
}

/// Draws a legend row by row in `area` (pixel coordinates), `per_row` entries a row.
fn legend_strip(
    area: &Area<'_>,
    entries: &[(&str, Mark)],
    per_row: usize,
) -> Result<(), ExperimentError> {
    let (w, _) = area.dim_in_pixel();
    let col = i32::try_from(w).unwrap_or(1000) / i32::try_from(per_row.max(1)).unwrap_or(1);
    for (i, (label, mark)) in entries.iter().enumerate() {
        let x = 20 + col * i32::try_from(i % per_row).unwrap_or(0);
        let y = 14 + 22 * i32::try_from(i / per_row).unwrap_or(0);
        let centre = (x + 10, y);
        match *mark {
            Mark::Line(color, width) => area.draw(&PathElement::new(
                [(x, y), (x + 20, y)],
                color.stroke_width(width),
            )),
            Mark::Hollow => area.draw(&Circle::new(centre, 3, BLACK.stroke_width(1))),
            Mark::Filled => area.draw(&Circle::new(centre, 3, BLACK.filled())),
            Mark::Landing => area.draw(&TriangleMarker::new(centre, 4, LANDING.stroke_width(2))),
            Mark::Cross => area.draw(&Cross::new(centre, 5, STICK.stroke_width(3))),
        }
        .map_err(plot_error)?;
        area.draw(&Text::new(
            *label,
            (x + 26, y - 7),
            ("sans-serif", 13).into_font(),
        ))
        .map_err(plot_error)?;
    }
    Ok(())
}

/// One position panel of Fig. 5: the coordinates `(a, b)` (indices into x, y, z) of every
/// trajectory, the stick, the starts, landing points and ends.
fn fig5_position_panel(
    area: &Area<'_>,
    result: &Fig5Result,
    (a, b): (usize, usize),
    caption: &str,
) -> Result<(), ExperimentError> {
    const NAMES: [&str; 3] = ["x", "y", "z"];
    let r = 1.05;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(48)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .x_desc(format!("{}, tool frame (m)", NAMES[a]))
        .y_desc(format!("{}, tool frame (m)", NAMES[b]))
        .draw()
        .map_err(plot_error)?;
    for t in &result.trajectories {
        let color = trajectory_color(t);
        chart
            .draw_series(LineSeries::new(
                t.positions_m.iter().map(|p| (p[a], p[b])),
                color.mix(0.8).stroke_width(1),
            ))
            .map_err(plot_error)?;
    }
    chart
        .draw_series(result.trajectories.iter().filter_map(|t| {
            t.positions_m
                .first()
                .map(|p| Circle::new((p[a], p[b]), 2, BLACK.stroke_width(1)))
        }))
        .map_err(plot_error)?;
    let [l, rr] = result.stick_ends_m;
    chart
        .draw_series(LineSeries::new(
            [(l[a], l[b]), (rr[a], rr[b])],
            STICK.stroke_width(3),
        ))
        .map_err(plot_error)?;
    chart
        .draw_series(result.trajectories.iter().filter_map(|t| {
            t.landing_position_m
                .map(|p| TriangleMarker::new((p[a], p[b]), 4, LANDING.stroke_width(2)))
        }))
        .map_err(plot_error)?;
    chart
        .draw_series(result.trajectories.iter().map(|t| {
            let p = t.end_position_m;
            Circle::new((p[a], p[b]), 3, BLACK.filled())
        }))
        .map_err(plot_error)?;
    Ok(())
}

/// One grasp-axis panel of Fig. 5: the components `(a, b)` of the unit grasp axis, with the unit
/// circle (the sphere's outline) and the two stick directions.
fn fig5_axis_panel(
    area: &Area<'_>,
    result: &Fig5Result,
    (a, b): (usize, usize),
    caption: &str,
) -> Result<(), ExperimentError> {
    let r = 1.15;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(48)
        .build_cartesian_2d(-r..r, -r..r)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .x_desc(format!("d_{}, grasp axis component (unit vector)", a + 1))
        .y_desc(format!("d_{} (unit vector)", b + 1))
        .draw()
        .map_err(plot_error)?;
    let circle = (0..=180).map(|i| {
        let phi = i as f64 / 180.0 * std::f64::consts::TAU;
        (phi.cos(), phi.sin())
    });
    chart
        .draw_series(LineSeries::new(circle, BLACK.mix(0.5).stroke_width(1)))
        .map_err(plot_error)?;
    for t in &result.trajectories {
        let color = trajectory_color(t);
        chart
            .draw_series(LineSeries::new(
                t.axes.iter().map(|d| (d[a], d[b])),
                color.mix(0.8).stroke_width(1),
            ))
            .map_err(plot_error)?;
    }
    chart
        .draw_series(result.trajectories.iter().filter_map(|t| {
            t.axes
                .first()
                .map(|d| Circle::new((d[a], d[b]), 2, BLACK.stroke_width(1)))
        }))
        .map_err(plot_error)?;
    // The two valid grasp axes: plus and minus the stick direction.
    let [l, rr] = result.stick_ends_m;
    let dir: Vec<f64> = (0..3).map(|i| rr[i] - l[i]).collect();
    let n = dir
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let (u, v) = (dir[a] / n, dir[b] / n);
    chart
        .draw_series([(u, v), (-u, -v)].map(|p| Cross::new(p, 6, STICK.stroke_width(3))))
        .map_err(plot_error)?;
    chart
        .draw_series(result.trajectories.iter().map(|t| {
            let d = t.end_axis;
            Circle::new((d[a], d[b]), 3, BLACK.filled())
        }))
        .map_err(plot_error)?;
    Ok(())
}

/// Fig. 5: the tool ELM's position trajectories onto the stick (x-z and x-y views, top) and its
/// grasp-axis trajectories on the unit sphere (d_1-d_3 and d_1-d_2 views, bottom), coloured by
/// the thumb direction they converge to.
///
/// # Errors
/// [`ExperimentError::Io`] if the file cannot be written, [`ExperimentError::Generation`] if
/// plotters fails.
pub fn fig5_svg(result: &Fig5Result, title: &str, path: &Path) -> Result<(), ExperimentError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 1100)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_error)?;
        let (main, strip) = root.split_vertically(980);
        let panels = main.split_evenly((2, 2));
        let views = [
            ((0, 2), "hand position, x-z view (side)"),
            ((0, 1), "hand position, x-y view (top)"),
        ];
        for (area, (axes, caption)) in panels.iter().zip(views) {
            fig5_position_panel(area, result, axes, caption)?;
        }
        let views = [
            ((0, 2), "grasp axis on the unit sphere, d_1-d_3 view"),
            ((0, 1), "grasp axis on the unit sphere, d_1-d_2 view"),
        ];
        for (area, (axes, caption)) in panels[2..].iter().zip(views) {
            fig5_axis_panel(area, result, axes, caption)?;
        }
        let stray = format!(
            "not within {:.1} cm and {:.1} deg",
            100.0 * result.within_m,
            result.within_rad.to_degrees()
        );
        let landing = format!(
            "first within {:.1} cm of the stick",
            100.0 * result.within_m
        );
        legend_strip(
            &strip,
            &[
                ("converged, thumb to the left end", Mark::Line(LEFT, 2)),
                ("converged, thumb to the right end", Mark::Line(RIGHT, 2)),
                (&stray, Mark::Line(STRAY, 2)),
                ("stick", Mark::Line(STICK, 4)),
                ("stick directions (valid grasp axes)", Mark::Cross),
                ("start", Mark::Hollow),
                (&landing, Mark::Landing),
                ("end (after the last step)", Mark::Filled),
            ],
            3,
        )?;
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}

/// The arrows of one flow field: shaft and two head strokes each, length proportional to the
/// square root of the step (so that the slow flow near the attractor stays visible), the longest
/// `0.9 spacing`.
fn arrows(flow: &[[f64; 4]], spacing: f64) -> Vec<[(f64, f64); 2]> {
    let speed = |f: &[f64; 4]| f[2].hypot(f[3]);
    let max = flow.iter().map(speed).fold(0.0, f64::max);
    if max <= 0.0 || !max.is_finite() {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(3 * flow.len());
    for f in flow {
        let s = speed(f);
        if !(s > 0.0 && s.is_finite()) {
            continue;
        }
        let len = 0.9 * spacing * (s / max).sqrt();
        let (ux, uz) = (f[2] / s, f[3] / s);
        let (x0, z0) = (f[0], f[1]);
        let tip = (x0 + len * ux, z0 + len * uz);
        out.push([(x0, z0), tip]);
        let head = 0.35 * len;
        for side in [-1.0f64, 1.0] {
            let a = side * 0.45;
            let (c, sn) = (a.cos(), a.sin());
            let (bx, bz) = (-(ux * c - uz * sn), -(ux * sn + uz * c));
            out.push([tip, (tip.0 + head * bx, tip.1 + head * bz)]);
        }
    }
    out
}

/// The spacing of a regular grid of flow points: the smallest positive gap between two
/// distinct x (or y) values (0 for fewer than two).
fn grid_spacing(flow: &[[f64; 4]]) -> f64 {
    let mut gap = f64::INFINITY;
    for k in 0..2 {
        let mut v: Vec<f64> = flow
            .iter()
            .map(|f| f[k])
            .filter(|v| v.is_finite())
            .collect();
        v.sort_by(f64::total_cmp);
        for w in v.windows(2) {
            let d = w[1] - w[0];
            if d > 1e-12 {
                gap = gap.min(d);
            }
        }
    }
    if gap.is_finite() { gap } else { 0.0 }
}

fn fig6_panel(
    area: &Area<'_>,
    result: &Fig6Result,
    panel: &Fig6Panel,
) -> Result<(), ExperimentError> {
    let c = panel.tool_config;
    let caption = format!(
        "s = ({:.2}, {:.2}, {:.2}) m, theta_2 = {:.0} deg",
        c.s.x,
        c.s.y,
        c.s.z,
        c.theta.y.to_degrees()
    );
    let pad = 0.5 * result.spacing_m;
    let [x0, x1] = result.x_range_m;
    let [z0, z1] = result.z_range_m;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(48)
        .build_cartesian_2d(x0 - pad..x1 + pad, z0 - pad..z1 + pad)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE.mix(0.0))
        .x_desc("x, tool frame (m)")
        .y_desc("z, tool frame (m)")
        .draw()
        .map_err(plot_error)?;
    chart
        .draw_series(
            arrows(&panel.flow, result.spacing_m)
                .into_iter()
                .map(|seg| PathElement::new(seg, FLOW.stroke_width(1))),
        )
        .map_err(plot_error)?
        .label(format!(
            "one-step flow at y = 0, d = {}stick axis (length ~ sqrt of the step)",
            match result.grid_solution {
                Solution::Left => "-",
                Solution::Right => "+",
            }
        ))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], FLOW.stroke_width(1)));
    for (i, t) in panel.trajectories.iter().enumerate() {
        let s = chart
            .draw_series(LineSeries::new(
                t.iter().map(|p| (p[0], p[1])),
                LEFT.stroke_width(2),
            ))
            .map_err(plot_error)?;
        if i == 0 {
            s.label("trajectories")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], LEFT.stroke_width(2)));
        }
    }
    let [l, r] = panel.stick_ends_m;
    chart
        .draw_series(LineSeries::new(
            [(l[0], l[2]), (r[0], r[2])],
            STICK.stroke_width(4),
        ))
        .map_err(plot_error)?
        .label("placed stick")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], STICK.stroke_width(4)));
    chart
        .draw_series(
            panel
                .end_points_m
                .iter()
                .map(|p| Circle::new((p[0], p[2]), 3, BLACK.filled())),
        )
        .map_err(plot_error)?
        .label(format!(
            "end (mean {:.2} cm from the stick)",
            panel.mean_distance_cm
        ))
        .legend(|(x, y)| Circle::new((x + 8, y), 3, BLACK.filled()));
    chart
        .draw_series(
            panel
                .landing_points_m
                .iter()
                .map(|p| TriangleMarker::new((p[0], p[2]), 4, LANDING.stroke_width(2))),
        )
        .map_err(plot_error)?
        .label(format!(
            "first within {:.1} cm of the stick",
            100.0 * result.landing_within_m
        ))
        .legend(|(x, y)| TriangleMarker::new((x + 8, y), 4, LANDING.stroke_width(2)));
    draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)
}

/// Fig. 6: one panel per tool configuration, the flow field in the x-z plane (arrows), a few
/// trajectories, the placed stick and the end points.
///
/// # Errors
/// [`ExperimentError::Io`] if the file cannot be written, [`ExperimentError::Generation`] if
/// plotters fails (or there is no panel).
pub fn fig6_svg(result: &Fig6Result, title: &str, path: &Path) -> Result<(), ExperimentError> {
    let n = result.panels.len();
    if n == 0 {
        return Err(plot_error("Fig. 6 has no panel"));
    }
    let mut svg = String::new();
    {
        let width = u32::try_from(n).unwrap_or(1).saturating_mul(560);
        let root = SVGBackend::with_string(&mut svg, (width, 610)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_error)?;
        for (area, panel) in root.split_evenly((1, n)).iter().zip(&result.panels) {
            fig6_panel(area, result, panel)?;
        }
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}

/// One panel of [`attractor_svg`]: a tool ELM's position trajectories at one tool pose,
/// projected on a plane of the nominal tool frame, with the tool's outline there.
#[derive(Clone, Debug, PartialEq)]
pub struct AttractorPanel {
    /// The panel's caption (e.g. the tool pose).
    pub caption: String,
    /// The placed tool's outline, projected (m).
    pub outline: Vec<[f64; 2]>,
    /// Each trajectory's projected positions (m) and whether it ended on the tool.
    pub trajectories: Vec<(Vec<[f64; 2]>, bool)>,
    /// The axis names of the projection (e.g. `["x", "y"]`).
    pub axes: [String; 2],
    /// A flow field in the same plane, `[x, y, dx, dy]` on a regular grid (m; empty: none),
    /// drawn as arrows whose length grows with the square root of the step.
    pub flow: Vec<[f64; 4]>,
}

/// Fig. 5- and 6-style trajectories of any tool's ELM: one panel per tool pose (and view), in
/// rows of `columns`, the runs onto the tool (those ending on it coloured, the others grey),
/// starts hollow, ends filled, the tool's outline in red, the flow field as arrows; all panels
/// on one square scale that holds the outlines and the starts (a run leaving it is drawn along
/// its border).
///
/// # Errors
/// [`ExperimentError::Config`] for no panels or no columns; [`ExperimentError::Io`] if the file
/// cannot be written.
pub fn attractor_svg(
    panels: &[AttractorPanel],
    columns: usize,
    title: &str,
    path: &Path,
) -> Result<(), ExperimentError> {
    if panels.is_empty() || columns == 0 {
        return Err(ExperimentError::config(
            "panels",
            "need at least one panel and one column",
        ));
    }
    let rows = panels.len().div_ceil(columns);
    // The scale holds the outlines and the starts; a run that leaves it is drawn to the
    // border (clamped), so one diverging run cannot shrink the others to a dot.
    let extent = panels
        .iter()
        .flat_map(|p| {
            p.outline
                .iter()
                .chain(p.trajectories.iter().filter_map(|t| t.0.first()))
        })
        .flat_map(|v| [v[0].abs(), v[1].abs()])
        .filter(|v| v.is_finite())
        .fold(0.05, f64::max)
        * 1.05;
    let clamp = |v: f64| {
        if v.is_finite() {
            v.clamp(-extent, extent)
        } else {
            0.0
        }
    };
    let cols = u32::try_from(columns.min(panels.len())).unwrap_or(1);
    let height = u32::try_from(rows).unwrap_or(1).saturating_mul(440) + 30;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (420 * cols, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(plot_error)?;
        let areas = root.split_evenly((rows, columns.min(panels.len())));
        for (area, panel) in areas.iter().zip(panels) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.caption, ("sans-serif", 14))
                .margin(8)
                .x_label_area_size(38)
                .y_label_area_size(48)
                .build_cartesian_2d(-extent..extent, -extent..extent)
                .map_err(plot_error)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE.mix(0.0))
                .x_desc(format!("{}, tool frame (m)", panel.axes[0]))
                .y_desc(format!("{}, tool frame (m)", panel.axes[1]))
                .draw()
                .map_err(plot_error)?;
            chart
                .draw_series(
                    arrows(&panel.flow, grid_spacing(&panel.flow))
                        .into_iter()
                        .map(|seg| PathElement::new(seg, FLOW.stroke_width(1))),
                )
                .map_err(plot_error)?;
            for (t, on) in &panel.trajectories {
                let color = if *on { LEFT } else { STRAY };
                chart
                    .draw_series(LineSeries::new(
                        t.iter().map(|p| (clamp(p[0]), clamp(p[1]))),
                        color.mix(0.8).stroke_width(1),
                    ))
                    .map_err(plot_error)?;
            }
            chart
                .draw_series(LineSeries::new(
                    panel.outline.iter().map(|p| (p[0], p[1])),
                    STICK.stroke_width(3),
                ))
                .map_err(plot_error)?;
            chart
                .draw_series(panel.trajectories.iter().filter_map(|(t, _)| {
                    t.first()
                        .map(|p| Circle::new((p[0], p[1]), 2, BLACK.stroke_width(1)))
                }))
                .map_err(plot_error)?;
            chart
                .draw_series(panel.trajectories.iter().filter_map(|(t, _)| {
                    t.last()
                        .map(|p| Circle::new((clamp(p[0]), clamp(p[1])), 3, BLACK.filled()))
                }))
                .map_err(plot_error)?;
        }
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}
