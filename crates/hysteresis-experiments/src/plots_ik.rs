//! SVG figures of the IK experiments: Fig. 8 (D2 by family) and Fig. 9 right (the point
//! axis along the path). Plotters, SVG back-end, written atomically, in the style of
//! [`crate::figures`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::ExperimentError;
use crate::fig8::Fig8Result;
use crate::fig9_right::Fig9RightResult;
use crate::figures::plot_error;
use crate::io::write_atomic;

/// Colour of the upper family.
const UPPER: RGBColor = RGBColor(214, 39, 40);
/// Colour of the lower family.
const LOWER: RGBColor = RGBColor(31, 119, 180);
/// Colour of the both-families band.
const BAND: RGBColor = RGBColor(225, 225, 225);

/// The range of `values` padded by 5 % (and at least 1 cm) on each side.
fn padded(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = (0.05 * (hi - lo)).max(0.01);
    (lo - pad)..(hi + pad)
}

/// One scatter panel of Fig. 8: axis `a` (0 x, 1 y) against z.
fn scatter_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    result: &Fig8Result,
    a: usize,
    x_desc: &str,
    z_range: std::ops::Range<f64>,
) -> Result<(), ExperimentError> {
    let all = || {
        result
            .upper_positions_m
            .iter()
            .chain(&result.lower_positions_m)
    };
    let x_range = padded(all().map(|p| p[a]));
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(x_range, z_range)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("z, hand height (m)")
        .draw()
        .map_err(plot_error)?;
    let families = [
        ("upper solution", &result.upper_positions_m, UPPER),
        ("lower solution", &result.lower_positions_m, LOWER),
    ];
    for (label, points, color) in families {
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p[a], p[2]), 2, color.mix(0.6).filled())),
            )
            .map_err(plot_error)?
            .label(format!("{label} ({})", points.len()))
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.9))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(plot_error)?;
    Ok(())
}

/// Fig. 8 left: the hand positions of D2 by family, seen from the side (x-z) and from the
/// front (y-z), and the fraction of each family per height bin.
///
/// # Errors
/// [`ExperimentError::Io`] if the file cannot be written.
pub fn fig8_svg(result: &Fig8Result, title: &str, path: &Path) -> Result<(), ExperimentError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 440)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(plot_error)?;
        let panels = root.split_evenly((1, 3));
        let z_range = padded(
            result
                .upper_positions_m
                .iter()
                .chain(&result.lower_positions_m)
                .map(|p| p[2])
                .chain(result.bins.iter().flat_map(|b| b.z_range_m)),
        );
        scatter_panel(
            &panels[0],
            result,
            0,
            "x, root frame (m) (front is negative)",
            z_range.clone(),
        )?;
        scatter_panel(
            &panels[1],
            result,
            1,
            "y, root frame (m) (left is negative)",
            z_range.clone(),
        )?;
        let mut chart = ChartBuilder::on(&panels[2])
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0f64..1f64, z_range)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("fraction of the samples in the bin")
            .y_desc("z, hand height (m)")
            .draw()
            .map_err(plot_error)?;
        // Stacked horizontal bars: upper from 0, lower from the upper fraction to 1.
        let bars = |upper: bool| {
            result.bins.iter().filter_map(move |b| {
                let fu = b.fraction_upper?;
                let [lo, hi] = b.z_range_m;
                let (x0, x1, c) = if upper {
                    (0.0, fu, UPPER)
                } else {
                    (fu, 1.0, LOWER)
                };
                Some(Rectangle::new([(x0, lo), (x1, hi)], c.mix(0.7).filled()))
            })
        };
        chart
            .draw_series(bars(true))
            .map_err(plot_error)?
            .label("fraction upper")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], UPPER.filled()));
        chart
            .draw_series(bars(false))
            .map_err(plot_error)?
            .label("fraction lower")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], LOWER.filled()));
        chart
            .draw_series(
                result
                    .bins
                    .iter()
                    .filter(|b| b.fraction_upper.is_some())
                    .map(|b| {
                        let n = b.upper + b.lower;
                        Text::new(
                            format!("n = {n}"),
                            (0.02, 0.5 * (b.z_range_m[0] + b.z_range_m[1])),
                            ("sans-serif", 11).into_font().color(&WHITE),
                        )
                    }),
            )
            .map_err(plot_error)?;
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}

/// Fig. 9 right: the root-frame z of the hand's point axis against the path step, going
/// forward (0 to 100, up) and backward (100 to 0, down), first repeat, with the steps where
/// D2 holds both families shaded and the switch steps marked.
///
/// # Errors
/// [`ExperimentError::Io`] if the file cannot be written.
pub fn fig9_right_svg(
    result: &Fig9RightResult,
    title: &str,
    path: &Path,
) -> Result<(), ExperimentError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let n = result.path_m.len().saturating_sub(1).max(1) as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(-0.5f64..n + 0.5, -1.05f64..1.05f64)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("path step (0: (-0.11, -0.2, -0.1) m, 50: (-0.225, -0.2, 0.025) m, 100: (-0.29, -0.2, 0.29) m)")
            .y_desc("point axis z, root frame (unit; > 0 upper, < 0 lower)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(plot_error)?;
        let mut first = true;
        for r in &result.both_in_data {
            let band = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(r[0] as f64 - 0.5, -1.05), (r[1] as f64 + 0.5, 1.05)],
                    BAND.filled(),
                )))
                .map_err(plot_error)?;
            if first {
                band.label("both families in D2 near the path")
                    .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], BAND.filled()));
                first = false;
            }
        }
        chart
            .draw_series(LineSeries::new(
                [(-0.5, 0.0), (n + 0.5, 0.0)],
                BLACK.mix(0.4).stroke_width(1),
            ))
            .map_err(plot_error)?;
        let sweeps = [
            (
                "forward (step 0 -> 100)",
                &result.forward,
                BLUE,
                result.forward_switch_step,
            ),
            (
                "backward (step 100 -> 0)",
                &result.backward,
                RED,
                result.backward_switch_step,
            ),
        ];
        for (label, sweep, color, switch) in sweeps {
            chart
                .draw_series(LineSeries::new(
                    sweep
                        .steps
                        .iter()
                        .map(|&k| k as f64)
                        .zip(sweep.point_axis_z.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
            if let Some(k) = switch {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(k as f64, -1.05), (k as f64, 1.05)],
                        4,
                        3,
                        color.mix(0.8).stroke_width(1),
                    ))
                    .map_err(plot_error)?
                    .label(format!("switch at step {k}"))
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 16, y)], color.mix(0.8).stroke_width(1))
                    });
            }
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}
