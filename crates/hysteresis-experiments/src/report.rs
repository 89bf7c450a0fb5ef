//! The published numbers, and the side-by-side tables of the report.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::stats::MeanStd;

/// A published "mean ± std".
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Published {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

const fn p(mean: f64, std: f64) -> Published {
    Published { mean, std }
}

/// One row of a side-by-side table: a quantity, the paper's value, ours.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// What the row measures, e.g. "Fig. 7 left, position (cm)".
    pub quantity: String,
    /// The published value.
    pub paper: Published,
    /// This run's single network (the first seed).
    pub ours: MeanStd,
    /// Mean and std across network seeds of the per-seed mean.
    pub across_seeds: MeanStd,
}

/// Fig. 7 as published: (left position cm, left orientation deg, right position, right
/// orientation).
pub const PAPER_FIG7: [(&str, Published); 4] = [
    ("Fig. 7 left solution, position [cm]", p(0.47, 0.18)),
    ("Fig. 7 left solution, orientation [deg]", p(0.45, 0.17)),
    ("Fig. 7 right solution, position [cm]", p(0.46, 0.19)),
    ("Fig. 7 right solution, orientation [deg]", p(0.45, 0.18)),
];

/// Table 1 as published, in the order (upper train, upper test, lower train, lower test) for
/// position (cm), then the same for orientation (deg).
pub const PAPER_TABLE1: [(&str, Published); 8] = [
    ("Table 1 upper, train, position [cm]", p(0.11, 0.13)),
    ("Table 1 upper, test, position [cm]", p(0.23, 0.27)),
    ("Table 1 lower, train, position [cm]", p(0.67, 1.18)),
    ("Table 1 lower, test, position [cm]", p(0.83, 1.34)),
    ("Table 1 upper, train, orientation [deg]", p(0.27, 0.37)),
    ("Table 1 upper, test, orientation [deg]", p(0.45, 0.67)),
    ("Table 1 lower, train, orientation [deg]", p(1.63, 3.01)),
    ("Table 1 lower, test, orientation [deg]", p(2.01, 3.23)),
];

/// Renders rows as a fixed-width text table (for the terminal).
pub fn text_table(rows: &[Row], n_seeds: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<42} {:>15} {:>15} {:>22}",
        "quantity",
        "paper",
        "ours (seed 1)",
        format!("{n_seeds} seeds: mean of means")
    );
    for r in rows {
        let _ = writeln!(
            out,
            "{:<42} {:>15} {:>15} {:>22}",
            r.quantity,
            format!("{:.2} ± {:.2}", r.paper.mean, r.paper.std),
            r.ours.display(2),
            r.across_seeds.display(2),
        );
    }
    out
}

/// Renders rows as a Markdown table.
pub fn markdown_table(rows: &[Row], n_seeds: usize) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "| quantity | paper | ours (first seed) | {n_seeds} seeds: mean ± std of the means |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|");
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {:.2} ± {:.2} | {} | {} |",
            r.quantity,
            r.paper.mean,
            r.paper.std,
            r.ours.display(2),
            r.across_seeds.display(2)
        );
    }
    out
}

/// Fails unless every number of the side-by-side table is finite (a config that diverges, such
/// as `dt = 1e300`, must not end as a run with NaN results and exit 0). `results.json` is
/// written first, for inspection.
///
/// # Errors
/// [`ExperimentError::Generation`] naming every quantity with a non-finite number.
pub fn check_finite(rows: &[Row], results_path: &std::path::Path) -> Result<(), ExperimentError> {
    let bad: Vec<&str> = rows
        .iter()
        .filter(|r| {
            ![
                r.ours.mean,
                r.ours.std,
                r.across_seeds.mean,
                r.across_seeds.std,
            ]
            .iter()
            .all(|v| v.is_finite())
        })
        .map(|r| r.quantity.as_str())
        .collect();
    if bad.is_empty() {
        Ok(())
    } else {
        Err(ExperimentError::Generation {
            what: "the headline numbers".into(),
            reason: format!(
                "not finite: {} (see {}; a diverging config?)",
                bad.join("; "),
                results_path.display()
            ),
        })
    }
}
