//! What a run writes: `results.json` (before anything can fail on its numbers), the figures and
//! `report.md`.

use super::{ReproduceOptions, Results, Summary};
use crate::ExperimentError;
use crate::bimanual as bimanual_exp;
use crate::embodied;
use crate::io::write_atomic;
use crate::report;

/// Writes `results` as `results.json` under `opts.out_dir`, fails if a headline number is not
/// finite, then draws the figures and renders `report.md` from it.
pub(super) fn write(
    results: Results,
    embodied_data: &embodied::EmbodiedData,
    bimanual_data: &bimanual_exp::BimanualData,
    opts: &ReproduceOptions,
) -> Result<Summary, ExperimentError> {
    let rows = &results.comparison;
    let n_seeds = results.per_seed.len();
    let results_path = opts.out_dir.join("results.json");
    let mut json =
        serde_json::to_string_pretty(&results).map_err(|source| ExperimentError::Json {
            path: results_path.clone(),
            source,
        })?;
    json.push('\n');
    write_atomic(&results_path, json.as_bytes())?;
    report::check_finite(&results.comparison, &results_path)?;
    crate::figures::fig9_left_svg(
        &results.fig9_left,
        results
            .config
            .tool_data
            .stick
            .morphology
            .indifference_half_width_m,
        &format!(
            "Fig. 9 left: `{}`, network seed {}",
            results.fig9_chosen, results.seeds.networks[0]
        ),
        &opts.out_dir.join("figures/fig9_left.svg"),
    )?;
    let seed1 = results.seeds.networks[0];
    let fig_dir = opts.out_dir.join("figures");
    crate::plots_tool::fig5_svg(
        &results.fig5,
        &format!("Fig. 5: the tool ELM at p = 0, network seed {seed1}"),
        &fig_dir.join("fig5.svg"),
    )?;
    crate::plots_tool::fig6_svg(
        &results.fig6,
        &format!("Fig. 6: flow fields in the x-z plane, network seed {seed1}"),
        &fig_dir.join("fig6.svg"),
    )?;
    crate::plots_ik::fig8_svg(
        &results.fig8,
        "Fig. 8: D2, hand positions by solution family",
        &fig_dir.join("fig8.svg"),
    )?;
    crate::plots_ik::fig9_right_svg(
        &results.fig9_right,
        &format!("Fig. 9 right: the IK ELM along the path and back, network seed {seed1}"),
        &fig_dir.join("fig9_right.svg"),
    )?;
    crate::plots_arm::draw_scenes(
        &embodied_data.arm,
        &embodied::scenes(
            &results.config.tool_use,
            embodied_data,
            &results.per_seed[0].tool_use,
        )?,
        &fig_dir.join("tool_use_arm.svg"),
    )?;
    crate::plots_arm::draw_scenes_of(
        &[&bimanual_data.arms.left, &bimanual_data.arms.right],
        &bimanual_exp::scenes(
            &results.config.bimanual,
            bimanual_data,
            &results.per_seed[0].bimanual_trials,
        )?,
        &fig_dir.join("bimanual_fig3.svg"),
    )?;
    let report_path = opts.out_dir.join("report.md");
    write_atomic(
        &report_path,
        crate::report_md::render(&results, rows, n_seeds).as_bytes(),
    )?;
    Ok(Summary {
        table: report::text_table(rows, n_seeds),
        results_path,
        report_path,
        results,
    })
}
