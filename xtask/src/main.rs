//! Project automation: `cargo xtask <command>` (the alias in `.cargo/config.toml` builds this
//! binary in release, so the numerics run optimised).
//!
//! - `reproduce`: regenerate the datasets, train, evaluate every figure and table of the paper,
//!   print them side by side with the published numbers, write `target/reproduce/`.
//! - `tool-use --arm A --tool T`: one arm and one tool end to end (grasp data, the tool and IK
//!   ELMs, grasp trials through FK), written to `target/tool-use/<arm>-<tool>/`; the tool a name
//!   or a tool file (`docs/tools.md`), whose stem names the directory.
//! - `gen-urdf`: write `fixtures/icub/icub_{left,right}_arm_v2.urdf` (torso blocked, 7 joints)
//!   and `fixtures/icub/icub_{left,right}_arm_v2_torso.urdf` (torso released, 10 joints) from the
//!   DH tables in `icub-kinematics`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use hysteresis_experiments::reproduce::{self, Event, ReproduceOptions};
use indicatif::{ProgressBar, ProgressStyle};

mod golden;
mod tool_use_cmd;

#[derive(Parser)]
#[command(about = "Project automation for the neural tool-use workspace")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Regenerate datasets, train, evaluate Fig. 5-9 and Table 1, compare with the paper.
    Reproduce {
        /// Fail if a regenerated dataset differs by a byte from the committed one (nothing is
        /// written to fixtures/).
        #[arg(long)]
        check: bool,
        /// An experiment config (JSON) replacing the paper preset; unknown fields are errors.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where the report goes.
        #[arg(long, default_value = "target/reproduce")]
        out: PathBuf,
        /// Also copy the figures into docs/figures and the report to docs/report.md (the
        /// committed copies docs/REPRODUCTION.md shows).
        #[arg(long)]
        refresh_docs: bool,
    },
    /// Sweep the open hyperparameters one at a time around the preset, on the committed
    /// datasets; writes sweep.md and sweep.json next to the report.
    Sweep {
        /// Network seeds per point (1, 2, ...).
        #[arg(long, default_value_t = 2)]
        seeds: u64,
        /// An experiment config (JSON) replacing the paper preset as the sweep's centre.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where sweep.md and sweep.json go.
        #[arg(long, default_value = "target/reproduce")]
        out: PathBuf,
        /// Only points whose parameter contains this text (e.g. "wide").
        #[arg(long)]
        only: Option<String>,
        /// Only the points of one network: `tool` (Fig. 7 and Fig. 9 left) or `ik` (Table 1 and Fig. 9 right).
        #[arg(long, value_parser = ["tool", "ik"])]
        net: Option<String>,
    },
    /// One arm and one tool end to end: grasp data, the tool and IK ELMs, grasp trials through
    /// FK beside the oracle; writes target/tool-use/ARM-TOOL/.
    ToolUse {
        /// The arm: a preset (icub-left, icub-left-torso, icub-right, icub-right-torso, panda)
        /// or an arm file (JSON, docs/arms.md), e.g. fixtures/arms/ur5.json.
        #[arg(long)]
        arm: String,
        /// The tool: stick, wheel, or a tool file (JSON, docs/tools.md), e.g.
        /// fixtures/tools/hook.json.
        #[arg(long)]
        tool: String,
        /// A JSON file whose fields replace the preset's, at any depth.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Where the files go (default target/tool-use/ARM-TOOL, TOOL a file's stem).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The headline numbers of a reduced reproduction (network seed 1) against
    /// fixtures/golden/headline.json; fails naming every number that moved.
    Golden {
        /// Rewrite the golden file from this run instead of comparing.
        #[arg(long)]
        bless: bool,
        /// Why the numbers change (required with --bless; kept in the file).
        #[arg(long)]
        why: Option<String>,
        /// Where the reduced reproduction writes (relative to the workspace).
        #[arg(long, default_value = "target/golden")]
        out: PathBuf,
        /// Another run's results.json that this run's must equal bit for bit (wall times
        /// aside), e.g. one made with another RAYON_NUM_THREADS.
        #[arg(long)]
        same_as: Option<PathBuf>,
    },
    /// Write the iCub left- and right-arm URDF fixtures (torso blocked and torso released) from
    /// the DH tables held in icub-kinematics.
    GenUrdf {
        /// Fail if any committed fixture differs from the generated text (write nothing).
        #[arg(long)]
        check: bool,
    },
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace root")
        .to_path_buf()
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let root = workspace_root();
    match cli.command {
        Command::Reproduce {
            check,
            config,
            out,
            refresh_docs,
        } => {
            let opts = ReproduceOptions {
                fixtures_dir: root.join("fixtures/datasets"),
                out_dir: if out.is_absolute() {
                    out
                } else {
                    root.join(out)
                },
                config_path: config,
                check,
            };
            let mut progress = Progress::default();
            let summary = reproduce::run(&opts, &mut |e| progress.event(e))
                .context("cargo xtask reproduce failed")?;
            println!("{}", summary.table);
            if refresh_docs {
                let from = opts.out_dir.join("figures");
                let to = root.join("docs/figures");
                for entry in std::fs::read_dir(&from)
                    .with_context(|| format!("reading {}", from.display()))?
                {
                    let path = entry?.path();
                    let bytes = std::fs::read(&path)
                        .with_context(|| format!("reading {}", path.display()))?;
                    let name = path.file_name().expect("a file in a folder");
                    hysteresis_experiments::io::write_atomic(&to.join(name), &bytes)?;
                    println!("refreshed {}", to.join(name).display());
                }
                // The report links its figures as figures/*.svg: next to docs/figures it reads
                // the same in docs/.
                let report = std::fs::read(&summary.report_path)
                    .with_context(|| format!("reading {}", summary.report_path.display()))?;
                let to = root.join("docs/report.md");
                hysteresis_experiments::io::write_atomic(&to, &report)?;
                println!("refreshed {}", to.display());
            }
            println!(
                "report: {}\nresults: {}",
                summary.report_path.display(),
                summary.results_path.display()
            );
        }
        Command::Sweep {
            seeds,
            config,
            out,
            only,
            net,
        } => {
            let out = if out.is_absolute() {
                out
            } else {
                root.join(out)
            };
            let net = net.map(|n| match n.as_str() {
                "tool" => hysteresis_experiments::sweep::Net::Tool,
                _ => hysteresis_experiments::sweep::Net::Ik,
            });
            sweep(&root, seeds, config.as_deref(), &out, only.as_deref(), net)?;
        }
        Command::GenUrdf { check } => gen_urdf(&root, check)?,
        Command::Golden {
            bless,
            why,
            out,
            same_as,
        } => golden::run(
            &root,
            &golden::Options {
                bless,
                why: why.as_deref(),
                out: &out,
                same_as: same_as.as_deref(),
            },
        )?,
        Command::ToolUse {
            arm,
            tool,
            config,
            out,
        } => {
            let out = out.unwrap_or_else(|| {
                PathBuf::from(format!(
                    "target/tool-use/{}-{}",
                    tool_use_cmd::arm_stem(&arm),
                    tool_use_cmd::tool_stem(&tool)
                ))
            });
            let out = if out.is_absolute() {
                out
            } else {
                root.join(out)
            };
            tool_use_cmd::run(&arm, &tool, config.as_deref(), &out).with_context(|| {
                format!("cargo xtask tool-use --arm {arm} --tool {tool} failed")
            })?;
        }
    }
    Ok(())
}

/// Writes (or with `check` compares) every iCub fixture generated from the DH table; with
/// `check`, fails naming each stale fixture.
fn gen_urdf(root: &Path, check: bool) -> Result<()> {
    use icub_kinematics::icub::{Side, Torso, arm_v2_urdf};
    let mut stale = Vec::new();
    let fixtures = Side::BOTH
        .into_iter()
        .flat_map(|side| [(side, Torso::Blocked), (side, Torso::Free)]);
    for (side, torso) in fixtures {
        let path = root.join(side.fixture_path(torso));
        let text = arm_v2_urdf(side, torso);
        if check {
            let old = std::fs::read_to_string(&path)
                .with_context(|| format!("reading {}", path.display()))?;
            if old == text {
                println!("{} is up to date", path.display());
            } else {
                stale.push(path.display().to_string());
            }
        } else {
            hysteresis_experiments::io::write_atomic(&path, text.as_bytes())?;
            println!("wrote {}", path.display());
        }
    }
    if !stale.is_empty() {
        bail!(
            "stale, not what the DH table generates: {}; run `cargo xtask gen-urdf`",
            stale.join(", ")
        );
    }
    Ok(())
}

fn sweep(
    root: &Path,
    seeds: u64,
    config: Option<&Path>,
    out: &Path,
    only: Option<&str>,
    net: Option<hysteresis_experiments::sweep::Net>,
) -> Result<()> {
    use hysteresis_experiments::{config::ExperimentConfig, dataset, robot_data, sweep};
    let cfg = match config {
        Some(p) => ExperimentConfig::from_file(p)?,
        None => ExperimentConfig::paper(),
    };
    let dir = root.join("fixtures/datasets");
    let tool = dataset::read_tool_csv(&dir.join("tool_train.csv"))?;
    let arm = ExperimentConfig::paper_arm()?;
    let train = robot_data::read_robot_csv(&dir.join("robot_train.csv"), &arm)?;
    let test = robot_data::read_robot_csv(&dir.join("robot_test.csv"), &arm)?;
    let data = sweep::SweepData {
        tool: &tool,
        train: &train,
        test: &test,
        arm: &arm,
    };
    let points: Vec<_> = sweep::default_points(&cfg)
        .into_iter()
        .filter(|p| only.is_none_or(|o| p.parameter.contains(o) || p.parameter == "preset"))
        .filter(|p| net.is_none_or(|n| p.net == n))
        .collect();
    let seed_list: Vec<u64> = (1..=seeds.max(1)).collect();
    let mut progress = Progress::default();
    let rows = sweep::run(&cfg, &points, &data, &seed_list, &mut |e| progress.event(e))?;
    let md = sweep::markdown(&rows, seed_list.len());
    hysteresis_experiments::io::write_atomic(&out.join("sweep.md"), md.as_bytes())?;
    let json = serde_json::to_string_pretty(&rows)?;
    hysteresis_experiments::io::write_atomic(&out.join("sweep.json"), json.as_bytes())?;
    println!("{md}");
    println!("sweep: {}", out.join("sweep.md").display());
    Ok(())
}

/// Shows one spinner per phase with its elapsed time.
#[derive(Default)]
struct Progress {
    bar: Option<(ProgressBar, Instant)>,
}

impl Progress {
    fn event(&mut self, event: Event<'_>) {
        match event {
            Event::Start { phase } => {
                let bar = ProgressBar::new_spinner();
                bar.set_style(
                    ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
                        .expect("a valid template"),
                );
                bar.set_message(phase.to_owned());
                bar.enable_steady_tick(Duration::from_millis(120));
                self.bar = Some((bar, Instant::now()));
            }
            Event::Done { phase, seconds } => {
                if let Some((bar, _)) = self.bar.take() {
                    bar.finish_and_clear();
                }
                eprintln!("  {phase:<40} {seconds:>7.2} s");
            }
        }
    }
}
