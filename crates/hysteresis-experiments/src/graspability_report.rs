//! Where the iCub left arm can grasp a stick, and the embodied stick the rule picks there.
//!
//! [`candidate_lines`] are the stick lines measured in `docs/frames.md`; [`scan_candidates`]
//! scans each of them for each arm with [`tool_use::graspability::scan_line`] (both thumb
//! directions at every coordinate); the rule, [`choose_embodied`] (in
//! `tool_use::graspability::stick`, for any arm, re-exported here), reads off the line whose
//! reachable pattern looks most like the paper's stick morphology (a middle where both thumb
//! directions are reachable, an end zone on each side with only one) and builds that stick;
//! [`graspability_svg`] draws the scans.
//!
//! A solver miss does not prove a grasp impossible, so every span is a lower bound of what the
//! arm can do (see [`tool_use::graspability`]).

use std::path::Path;

use plotters::prelude::*;
use tool_use::ArmDescription;
use tool_use::graspability::stick::scan_step;
pub use tool_use::graspability::stick::{
    CandidateLine, EmbodiedChoice, LineReport, MIN_ZONE_POINTS, Thumb, Zone, choose_embodied,
};
use tool_use::graspability::{GraspabilityConfig, scan_line};

use crate::ExperimentError;
use crate::figures::plot_error;
use crate::io::write_atomic;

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
