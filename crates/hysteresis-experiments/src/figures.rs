//! SVG figures of the report (plotters, SVG back-end; written atomically): Fig. 9 left here,
//! Fig. 5 and 6 in [`crate::plots_tool`], Fig. 8 and 9 right in [`crate::plots_ik`].

use std::path::Path;

use plotters::prelude::*;

use crate::ExperimentError;
use crate::fig9::Fig9LeftResult;
use crate::io::write_atomic;

/// A plotting back-end error as the crate's error (shared by every figure module).
pub(crate) fn plot_error(e: impl std::fmt::Display) -> ExperimentError {
    ExperimentError::Generation {
        what: "an SVG figure".into(),
        reason: e.to_string(),
    }
}

/// Fig. 9 left: d_1 against the imposed e_1, going right and going left, with the range of
/// indifference marked.
///
/// # Errors
/// [`ExperimentError::Io`] if the file cannot be written.
pub fn fig9_left_svg(
    result: &Fig9LeftResult,
    indifference_half_width_m: f64,
    title: &str,
    path: &Path,
) -> Result<(), ExperimentError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.55f64..0.55f64, -1.15f64..1.15f64)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc("e_1, hand position along the stick (m)")
            .y_desc("d_1, grasp axis along the stick")
            .draw()
            .map_err(plot_error)?;
        let w = indifference_half_width_m;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(-w, -1.15), (w, 1.15)],
                RGBColor(235, 235, 235).filled(),
            )))
            .map_err(plot_error)?
            .label("range of indifference")
            .legend(|(x, y)| {
                Rectangle::new(
                    [(x, y - 5), (x + 16, y + 5)],
                    RGBColor(235, 235, 235).filled(),
                )
            });
        let series = [
            (
                "going right (e_1: -0.5 -> 0.5)",
                &result.e1_forward_m,
                &result.d1_forward,
                BLUE,
            ),
            (
                "going left (e_1: 0.5 -> -0.5)",
                &result.e1_backward_m,
                &result.d1_backward,
                RED,
            ),
        ];
        for (label, e1, d1, color) in series {
            chart
                .draw_series(LineSeries::new(
                    e1.iter().copied().zip(d1.iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(plot_error)?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .position(SeriesLabelPosition::MiddleMiddle)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    write_atomic(path, svg.as_bytes())
}
