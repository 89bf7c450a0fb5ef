//! The coupled model as a command: tool poses in, joint angles out, on JSON lines.
//!
//! `cargo run --release -p tool-use --example grasp -- --model FILE` reads a coupled model
//! (written by `cargo xtask reproduce` as `target/reproduce/models/coupled_seed<N>.json`) and
//! then one request per line, `{"tool_pose":[s1,s2,s3,theta1,theta2,theta3],"q0":[..]}` (m and
//! rad; `q0` the robot's current posture, optional: the arm's rest posture), and prints one
//! line `{"q":[..],"position":[..],"axis":[..],"stick":[[..],[..]],"steps":n,
//! "converged":bool}`: the joint angles, the hand position and grasp axis of FK(q), and the
//! placed tool's outline (a stick's two ends), all in the root frame, SI units. The arm is the
//! one the model file names (`icub-left` or `icub-left-torso`). A bad line prints an error on
//! stderr and the command exits non-zero.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use tool_use::{ArmDescription, CoupledModel};

#[derive(clap::Parser)]
#[command(name = "grasp")]
struct Args {
    /// The coupled model file.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    tool_pose: Vec<f64>,
    q0: Option<Vec<f64>>,
}

#[derive(serde::Serialize)]
struct Reply {
    q: Vec<f64>,
    position: [f64; 3],
    axis: [f64; 3],
    stick: Vec<[f64; 3]>,
    steps: usize,
    converged: bool,
}

/// The arm a model file names.
fn arm_of(path: &PathBuf) -> Result<ArmDescription, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    #[derive(serde::Deserialize)]
    struct Head {
        arm: String,
    }
    let head: Head = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a coupled model: {e}", path.display()))?;
    ArmDescription::preset(&head.arm).map_err(|e| format!("{}: {e}", path.display()))
}

fn run(args: Args) -> Result<(), String> {
    let arm = arm_of(&args.model)?;
    let model = CoupledModel::load(&arm, &args.model).map_err(|e| e.to_string())?;
    let mut out = std::io::stdout().lock();
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let fail = |e: String| format!("line {}: {e}", i + 1);
        let line = line.map_err(|e| fail(e.to_string()))?;
        if line.trim().is_empty() {
            continue;
        }
        let req: Request = serde_json::from_str(&line).map_err(|e| fail(e.to_string()))?;
        let q0 = req.q0.unwrap_or_else(|| arm.rest_posture().to_vec());
        let outcome = model
            .grasp(&arm, &req.tool_pose, &q0)
            .map_err(|e| fail(e.to_string()))?;
        if outcome.diverged {
            return Err(fail(
                "the coupled model diverged (a non-finite state)".into(),
            ));
        }
        let (hand, _) = arm.grasp_of(&outcome.q).map_err(|e| fail(e.to_string()))?;
        let p =
            stick_tool::ToolConfig::from_slice(&req.tool_pose).map_err(|e| fail(e.to_string()))?;
        let reply = Reply {
            position: hand.position.to_array(),
            axis: hand.axis.normalize().to_array(),
            stick: model
                .placed_outline(&p)
                .iter()
                .map(|v| v.to_array())
                .collect(),
            q: outcome.q,
            steps: outcome.steps,
            converged: outcome.converged,
        };
        let text = serde_json::to_string(&reply).map_err(|e| e.to_string())?;
        writeln!(out, "{text}").map_err(|e| format!("cannot write output: {e}"))?;
    }
    Ok(())
}

fn main() -> ExitCode {
    use clap::Parser;
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("grasp: {e}");
            ExitCode::FAILURE
        }
    }
}
