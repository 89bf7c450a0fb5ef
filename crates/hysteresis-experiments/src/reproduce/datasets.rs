//! The committed datasets (D1, D2 and the test set): regenerated from their configs, written or
//! compared byte for byte with the fixture files, then read back so that what trains is exactly
//! what is committed.

use serde::Serialize;

use super::{DatasetStats, ReproduceOptions};
use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::dataset::{self, Sidecar, ToolSample};
use crate::robot_data::{self, RobotSample};

/// Writes (or, with `check`, compares) one dataset and its sidecar.
fn emit_dataset(
    opts: &ReproduceOptions,
    name: &str,
    csv: &str,
    sidecar: &Sidecar,
) -> Result<(), ExperimentError> {
    if !opts.check {
        return dataset::write_dataset(&opts.fixtures_dir, name, csv, sidecar);
    }
    let mut json = serde_json::to_string_pretty(sidecar).expect("a sidecar always serialises");
    json.push('\n');
    for (file, fresh) in [
        (format!("{name}.csv"), csv),
        (format!("{name}.json"), &json),
    ] {
        let path = opts.fixtures_dir.join(&file);
        let old = crate::io::read_text(&path)?;
        if old != fresh {
            let line = old
                .lines()
                .zip(fresh.lines())
                .position(|(a, b)| a != b)
                .unwrap_or_else(|| old.lines().count().min(fresh.lines().count()));
            return Err(ExperimentError::Dataset {
                path,
                line: line + 1,
                reason: "differs from the regenerated dataset (run `cargo xtask reproduce` to \
                         refresh it, and say why in the commit)"
                    .into(),
            });
        }
    }
    Ok(())
}

fn sidecar(
    name: &str,
    generator: &str,
    seed: u64,
    rows: usize,
    config: serde_json::Value,
    stats: serde_json::Value,
) -> Sidecar {
    Sidecar {
        dataset: name.to_owned(),
        generator: format!(
            "hysteresis-experiments {} {generator}",
            env!("CARGO_PKG_VERSION")
        ),
        seed,
        rows,
        config,
        stats,
    }
}

fn to_json<T: Serialize>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).expect("configs and stats serialise")
}

/// D1, D2, the test set and their generation statistics.
pub(super) struct Datasets {
    pub(super) tool: Vec<ToolSample>,
    pub(super) train: Vec<RobotSample>,
    pub(super) test: Vec<RobotSample>,
    pub(super) stats: DatasetStats,
}

/// The datasets, regenerated (and written or checked), then read back from the fixture files
/// so that what trains is exactly what is committed.
pub(super) fn datasets(
    cfg: &ExperimentConfig,
    opts: &ReproduceOptions,
    arm: &tool_use::ArmDescription,
) -> Result<Datasets, ExperimentError> {
    let tool = dataset::generate_tool_dataset(&cfg.tool_data);
    emit_dataset(
        opts,
        "tool_train",
        &dataset::tool_csv(&tool),
        &sidecar(
            "tool_train",
            "dataset::generate_tool_dataset",
            cfg.tool_data.seed,
            tool.len(),
            to_json(&cfg.tool_data),
            serde_json::Value::Null,
        ),
    )?;
    let rd = &cfg.robot_data;
    let (train, train_stats) =
        robot_data::generate_robot_dataset(rd, arm, rd.n_train, rd.seed_train)?;
    let (test, test_stats) = robot_data::generate_robot_dataset(rd, arm, rd.n_test, rd.seed_test)?;
    for (name, set, seed, stats) in [
        ("robot_train", &train, rd.seed_train, &train_stats),
        ("robot_test", &test, rd.seed_test, &test_stats),
    ] {
        emit_dataset(
            opts,
            name,
            &robot_data::robot_csv(arm, set)?,
            &sidecar(
                name,
                "robot_data::generate_robot_dataset",
                seed,
                set.len(),
                to_json(rd),
                to_json(stats),
            ),
        )?;
    }
    let dir = &opts.fixtures_dir;
    let tool = dataset::read_tool_csv(&dir.join("tool_train.csv"))?;
    let train = robot_data::read_robot_csv(&dir.join("robot_train.csv"), arm)?;
    let test = robot_data::read_robot_csv(&dir.join("robot_test.csv"), arm)?;
    Ok(Datasets {
        tool,
        train,
        test,
        stats: DatasetStats {
            tool_train_rows: cfg.tool_data.n_samples,
            robot_train: train_stats,
            robot_test: test_stats,
        },
    })
}
