//! `grasp`: a coupled model as a command, tool poses in, joint angles and a verdict out, on
//! JSON lines (`docs/grasp.md`).
//!
//! `cargo run --release -p tool-use --bin grasp -- --model FILE [--strict] [--trajectory]`
//! reads a model file (`models/seed<N>.json` of `cargo xtask tool-use`, `models/coupled_seed<N>.json`
//! or `models/bimanual_seed<N>.json` of `cargo xtask reproduce`), then one request per line on
//! stdin, `{"tool_pose":[s1,s2,s3,theta1,theta2,theta3],"q0":[..]}` (m and rad; `q0` optional,
//! the rest posture), and prints one JSON line per request on stdout: the answer
//! (`"kind":"answer"`, joint angles, the hand through FK, and the verdict judged through FK
//! against the tool the file records), or an error (`"kind":"error"`, the field and the
//! message, also on stderr). With `--trajectory` every step of Eq. 7-8 and of the fine IK stage
//! comes first (`"kind":"step"`). `--strict` refuses tool poses outside the trained range and
//! model files that record no domain.
//!
//! A refused request does not stop the command: it answers every line, then exits 0 if every
//! request was answered and 1 if any was refused. It exits 2 at once for an unusable model file
//! or arguments.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use tool_use::serve::{ServeOptions, ServedModel, error_line};

#[derive(clap::Parser)]
#[command(
    name = "grasp",
    about = "Serve a coupled model: tool poses in, joint angles and a verdict out (JSON lines)"
)]
struct Args {
    /// The model file (one arm or both).
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Refuse tool poses outside the trained range (answered with that said otherwise), and
    /// model files that record no domain.
    #[arg(long)]
    strict: bool,
    /// Print every step of Eq. 7-8 and of the fine IK stage before each answer.
    #[arg(long)]
    trajectory: bool,
}

/// Serves `args.model`; `Ok(true)` if every request was answered.
fn run(args: &Args) -> Result<Result<bool>> {
    let model = ServedModel::load(&args.model).context("loading the model")?;
    if !model.domain_known() {
        if args.strict {
            anyhow::bail!(
                "{}: the file records no domain (an older format; its answers cannot be judged): --strict \
                 refuses it",
                args.model.display()
            );
        }
        eprintln!(
            "grasp: {}: the file records no domain (tool, trained range, judge): answers carry \
             \"verdict\": null",
            args.model.display()
        );
    }
    let opts = ServeOptions {
        strict: args.strict,
        trajectory: args.trajectory,
    };
    Ok(serve(&model, &opts))
}

/// Answers stdin line by line; `Ok(true)` if every request was answered.
fn serve(model: &ServedModel, opts: &ServeOptions) -> Result<bool> {
    let mut out = std::io::stdout().lock();
    let mut all_answered = true;
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let mut write_err = None;
        let mut emit = |text: String| {
            if write_err.is_none()
                && let Err(e) = writeln!(out, "{text}").and_then(|()| out.flush())
            {
                write_err = Some(e);
            }
        };
        let answered = model.respond(i + 1, &line, opts, &mut emit);
        if let Err(e) = answered {
            all_answered = false;
            emit(error_line(i + 1, &e));
            eprintln!("grasp: line {}: {e}", i + 1);
        }
        if let Some(e) = write_err {
            return Err(e).context("writing stdout");
        }
    }
    Ok(all_answered)
}

fn main() -> ExitCode {
    use clap::Parser;
    let args = Args::parse();
    match run(&args) {
        Ok(Ok(true)) => ExitCode::SUCCESS,
        Ok(Ok(false)) => ExitCode::from(1),
        Ok(Err(e)) => {
            eprintln!("grasp: {e:#}");
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("grasp: {e:#}");
            ExitCode::from(2)
        }
    }
}
