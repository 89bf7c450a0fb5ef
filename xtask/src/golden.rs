//! `cargo xtask golden`: the headline numbers of a reduced reproduction (network seed 1 only,
//! `fixtures/golden/config.json`) against the committed `fixtures/golden/headline.json`, so that
//! a change that moves a result fails CI instead of passing unnoticed.
//!
//! `--bless --why "..."` rewrites the file from the current run, with the reason and the commit
//! it was blessed on; a commit that re-blesses says why in its message too. `--same-as FILE`
//! also requires the run's `results.json` to equal another run's bit for bit (wall times
//! aside): CI runs it again on one thread (`RAYON_NUM_THREADS=1`) against the run on two.

use std::path::Path;

use anyhow::{Context, Result, bail};
use hysteresis_experiments::reproduce::{self, ReproduceOptions};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The headline numbers, as JSON pointers into `results.json`: the side-by-side table
/// (`comparison`, expanded per row), then the figures' and the arm's headline results.
const POINTERS: &[&str] = &[
    "/fig9_left/switch_forward_m",
    "/fig9_left/switch_backward_m",
    "/fig9_left/persistent",
    "/fig9_left_coupled/arm_switch_forward_m",
    "/fig9_left_coupled/arm_switch_backward_m",
    "/fig9_right/forward_switch_step",
    "/fig9_right/backward_switch_step",
    "/fig9_right/persistent",
    "/fig9_right/median_position_error_m",
    "/table1/upper/train/position_median_cm",
    "/table1/upper/test/position_median_cm",
    "/table1/lower/train/position_median_cm",
    "/table1/lower/test/position_median_cm",
    "/per_seed/0/fig7/within_1cm_1deg",
    "/per_seed/0/fig7/beyond_ends",
    "/per_seed/0/grasp_trials/success_rate",
    "/per_seed/0/grasp_trials/median_position_cm",
    "/per_seed/0/grasp_trials_from_d2/success_rate",
    "/per_seed/0/fig9_left_arm/switch_right_m",
    "/per_seed/0/fig9_left_arm/switch_left_m",
    "/per_seed/0/fig9_left_arm/open_loop",
    "/per_seed/0/bimanual_trials/success_rate",
    "/per_seed/0/bimanual_trials/left/median_position_cm",
    "/per_seed/0/bimanual_trials/right/median_position_cm",
];

/// Where the golden file and its config live, relative to the workspace.
const GOLDEN: &str = "fixtures/golden/headline.json";
const CONFIG: &str = "fixtures/golden/config.json";

/// The committed file.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Golden {
    /// How the numbers were made and why they were last blessed.
    provenance: Provenance,
    /// Two numbers agree when they differ by at most this, relative to the golden one's size
    /// (or absolutely below 1).
    relative_tolerance: f64,
    /// Headline number -> value (module docs of [`headline`]).
    numbers: serde_json::Map<String, Value>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Provenance {
    command: String,
    config: String,
    blessed_on_commit: String,
    why: String,
}

/// The headline numbers of `results`: each side-by-side row's `ours` mean and std (keyed
/// `comparison: <quantity>, mean`), then [`POINTERS`] (keyed by the pointer).
fn headline(results: &Value) -> Result<serde_json::Map<String, Value>> {
    let mut out = serde_json::Map::new();
    let rows = results
        .pointer("/comparison")
        .and_then(Value::as_array)
        .context("results.json has no comparison table")?;
    for row in rows {
        let quantity = row
            .pointer("/quantity")
            .and_then(Value::as_str)
            .context("a comparison row without its quantity")?;
        for stat in ["mean", "std"] {
            let v = row
                .pointer(&format!("/ours/{stat}"))
                .with_context(|| format!("comparison row {quantity} has no ours.{stat}"))?;
            out.insert(format!("comparison: {quantity}, {stat}"), v.clone());
        }
    }
    for p in POINTERS {
        let v = results
            .pointer(p)
            .with_context(|| format!("results.json has no {p}"))?;
        out.insert((*p).to_owned(), v.clone());
    }
    Ok(out)
}

/// Whether `now` agrees with `golden` (numbers within the tolerance, anything else equal).
fn agrees(golden: &Value, now: &Value, tol: f64) -> bool {
    match (golden.as_f64(), now.as_f64()) {
        (Some(g), Some(n)) => (g - n).abs() <= tol * g.abs().max(1.0),
        _ => golden == now,
    }
}

/// The paths (JSON pointers) where `a` and `b` differ, `timing_s` (wall times) aside; numbers
/// are compared bit for bit.
fn differences(a: &Value, b: &Value, at: &str, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                let path = format!("{at}/{k}");
                if path == "/timing_s" {
                    continue;
                }
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => differences(u, v, &path, out),
                    _ => out.push(format!("{path}: present in one file only")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (u, v)) in x.iter().zip(y).enumerate() {
                differences(u, v, &format!("{at}/{i}"), out);
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{at}: {a} vs {b}")),
    }
}

/// Where the reduced reproduction writes, what it is compared with.
pub struct Options<'a> {
    /// Rewrite the golden file instead of comparing.
    pub bless: bool,
    /// Why (required with `bless`).
    pub why: Option<&'a str>,
    /// The output folder (relative to the workspace).
    pub out: &'a Path,
    /// Another run's `results.json` that this run's must equal bit for bit (`timing_s` aside),
    /// e.g. one made with another thread count.
    pub same_as: Option<&'a Path>,
}

/// Runs the reduced reproduction and compares (or with `bless`, rewrites) the golden file.
pub fn run(root: &Path, o: &Options<'_>) -> Result<()> {
    let (bless, why) = (o.bless, o.why);
    if bless && why.is_none_or(|w| w.trim().is_empty()) {
        bail!("--bless needs --why \"...\": the reason is kept in {GOLDEN}");
    }
    let out = root.join(o.out);
    let opts = ReproduceOptions {
        fixtures_dir: root.join("fixtures/datasets"),
        out_dir: out.clone(),
        config_path: Some(root.join(CONFIG)),
        check: true,
    };
    eprintln!("golden: cargo xtask reproduce --check --config {CONFIG} (network seed 1)");
    let summary = reproduce::run(&opts, &mut |_| {}).context("the reduced reproduction failed")?;
    let text = std::fs::read_to_string(&summary.results_path)
        .with_context(|| format!("reading {}", summary.results_path.display()))?;
    let results: Value = serde_json::from_str(&text)?;
    if let Some(other) = o.same_as {
        let other = root.join(other);
        let text = std::fs::read_to_string(&other)
            .with_context(|| format!("reading {}", other.display()))?;
        let mut diff = Vec::new();
        differences(&serde_json::from_str(&text)?, &results, "", &mut diff);
        if !diff.is_empty() {
            bail!(
                "{} values differ from {} ({} threads here):\n  {}",
                diff.len(),
                other.display(),
                rayon::current_num_threads(),
                diff.iter()
                    .take(20)
                    .cloned()
                    .collect::<Vec<_>>()
                    .join("\n  ")
            );
        }
        println!(
            "golden: results.json is the same bit for bit as {} ({} threads here)",
            other.display(),
            rayon::current_num_threads()
        );
    }
    let now = headline(&results)?;
    let path = root.join(GOLDEN);
    if bless {
        let commit = std::process::Command::new("git")
            .args(["rev-parse", "--short", "HEAD"])
            .current_dir(root)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map_or_else(
                || "unknown".to_owned(),
                |o| String::from_utf8_lossy(&o.stdout).trim().to_owned(),
            );
        let golden = Golden {
            provenance: Provenance {
                command: "cargo xtask golden --bless --why \"...\"".into(),
                config: CONFIG.into(),
                blessed_on_commit: commit,
                why: why.unwrap_or_default().trim().to_owned(),
            },
            relative_tolerance: 1e-9,
            numbers: now,
        };
        let mut json = serde_json::to_string_pretty(&golden)?;
        json.push('\n');
        hysteresis_experiments::io::write_atomic(&path, json.as_bytes())?;
        println!(
            "blessed {} ({} numbers)",
            path.display(),
            golden.numbers.len()
        );
        return Ok(());
    }
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let golden: Golden =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let mut moved = Vec::new();
    for (p, g) in &golden.numbers {
        match now.get(p) {
            Some(n) if agrees(g, n, golden.relative_tolerance) => {}
            Some(n) => moved.push(format!("{p}: {g} -> {n}")),
            None => moved.push(format!("{p}: {g} -> (gone)")),
        }
    }
    moved.extend(
        now.keys()
            .filter(|p| !golden.numbers.contains_key(*p))
            .map(|p| format!("{p}: new, not in the golden file")),
    );
    if !moved.is_empty() {
        bail!(
            "{} headline numbers moved against {} (blessed on {}: {}):\n  {}\nIf the change is \
             meant, run `cargo xtask golden --bless --why \"...\"` and say why in the commit.",
            moved.len(),
            GOLDEN,
            golden.provenance.blessed_on_commit,
            golden.provenance.why,
            moved.join("\n  ")
        );
    }
    println!(
        "golden: {} headline numbers agree with {GOLDEN}",
        golden.numbers.len()
    );
    Ok(())
}
