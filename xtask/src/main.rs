//! Project automation: `cargo xtask <command>` (the alias in `.cargo/config.toml` builds this
//! binary in release, so the numerics run optimised).
//!
//! - `reproduce`: regenerate the datasets, train, evaluate every figure and table of the paper,
//!   print them side by side with the published numbers, write `target/reproduce/`.
//! - `gen-urdf`: write `fixtures/icub/icub_left_arm_v2.urdf` from the DH table in
//!   `icub-kinematics`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use hysteresis_experiments::reproduce::{self, Event, ReproduceOptions};
use indicatif::{ProgressBar, ProgressStyle};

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
    },
    /// Write the iCub left-arm URDF fixture from the DH table held in icub-kinematics.
    GenUrdf {
        /// Fail if the committed fixture differs from the generated text (write nothing).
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
        Command::Reproduce { check, config, out } => {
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
            println!(
                "report: {}\nresults: {}",
                summary.report_path.display(),
                summary.results_path.display()
            );
        }
        Command::GenUrdf { check } => {
            let path = root.join("fixtures/icub/icub_left_arm_v2.urdf");
            let text = icub_kinematics::icub::left_arm_v2_urdf();
            if check {
                let old = std::fs::read_to_string(&path)
                    .with_context(|| format!("reading {}", path.display()))?;
                if old != text {
                    bail!(
                        "{} differs from the DH table: run `cargo xtask gen-urdf`",
                        path.display()
                    );
                }
                println!("{} is up to date", path.display());
            } else {
                hysteresis_experiments::io::write_atomic(&path, text.as_bytes())?;
                println!("wrote {}", path.display());
            }
        }
    }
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
