//! The coupled model as a command: tool poses in, joint angles out, on JSON lines.
//!
//! `cargo run --release -p tool-use --example grasp -- --model FILE` reads a coupled model
//! (written by `cargo xtask reproduce` as `target/reproduce/models/coupled_seed<N>.json`) and
//! then one request per line, `{"tool_pose":[s1,s2,s3,theta1,theta2,theta3],"q0":[..]}` (m and
//! rad; `q0` the robot's current posture, optional: the arm's rest posture), and prints one
//! line `{"q":[..],"position":[..],"axis":[..],"stick":[[..],[..]],"steps":n,
//! "converged":bool}`: the joint angles, the hand position and grasp axis of FK(q), and the
//! placed tool's outline (a stick's two ends), all in the root frame, SI units. The arm is the
//! one the model file names (`icub-left`, `icub-left-torso`, ...).
//!
//! A bimanual model (`models/bimanual_seed<N>.json`) takes `q0` with both arms' angles, the
//! left arm's first (14 on the iCub), and prints `{"q":[..14..],"left":{"position":[..],
//! "axis":[..]},"right":{..},"separation_m":s,"stick":[..],"steps":n,"converged":bool}`: each
//! hand through FK of its arm's part of `q`, and the distance from the left hand to the right
//! one along the placed stick.
//!
//! A bad line prints an error on stderr and the command exits non-zero.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use stick_tool::{Hand, ToolConfig};
use tool_use::bimanual::{BimanualArms, BimanualModel};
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

/// One hand through FK.
#[derive(serde::Serialize)]
struct HandReply {
    position: [f64; 3],
    axis: [f64; 3],
}

#[derive(serde::Serialize)]
struct BimanualReply {
    q: Vec<f64>,
    left: HandReply,
    right: HandReply,
    separation_m: f64,
    stick: Vec<[f64; 3]>,
    steps: usize,
    converged: bool,
}

/// A model file, one arm or both.
enum Model {
    OneArm(Box<ArmDescription>, Box<CoupledModel>),
    Bimanual(Box<BimanualArms>, Box<BimanualModel>),
}

/// Reads the model the file holds, with the arms it names.
fn load(path: &PathBuf) -> Result<Model, String> {
    let at = |e: String| format!("{}: {e}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| at(e.to_string()))?;
    #[derive(serde::Deserialize)]
    struct Head {
        format: Option<String>,
        arm: Option<String>,
        arms: Option<[String; 2]>,
    }
    let head: Head =
        serde_json::from_str(&text).map_err(|e| at(format!("not a coupled model: {e}")))?;
    let preset = |name: &str| ArmDescription::preset(name).map_err(|e| at(e.to_string()));
    match (head.format.as_deref(), head.arm, head.arms) {
        (Some(tool_use::bimanual::FORMAT), _, Some([left, right])) => {
            let arms = BimanualArms {
                left: preset(&left)?,
                right: preset(&right)?,
            };
            let model = BimanualModel::from_json(&arms, &text).map_err(|e| at(e.to_string()))?;
            Ok(Model::Bimanual(Box::new(arms), Box::new(model)))
        }
        (_, Some(arm), _) => {
            let arm = preset(&arm)?;
            let model = CoupledModel::from_json(&arm, &text).map_err(|e| at(e.to_string()))?;
            Ok(Model::OneArm(Box::new(arm), Box::new(model)))
        }
        _ => Err(at(
            "not a coupled model: it names no arm (`arm`) and is no bimanual model".into(),
        )),
    }
}

fn one_arm(arm: &ArmDescription, model: &CoupledModel, req: Request) -> Result<String, String> {
    let q0 = req.q0.unwrap_or_else(|| arm.rest_posture().to_vec());
    let outcome = model
        .grasp(arm, &req.tool_pose, &q0)
        .map_err(|e| e.to_string())?;
    if outcome.diverged {
        return Err("the coupled model diverged (a non-finite state)".into());
    }
    let (hand, _) = arm.grasp_of(&outcome.q).map_err(|e| e.to_string())?;
    let p = ToolConfig::from_slice(&req.tool_pose).map_err(|e| e.to_string())?;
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
    serde_json::to_string(&reply).map_err(|e| e.to_string())
}

fn bimanual(arms: &BimanualArms, model: &BimanualModel, req: Request) -> Result<String, String> {
    let q0 = req.q0.unwrap_or_else(|| arms.rest_posture());
    let outcome = model
        .grasp(arms, &req.tool_pose, &q0)
        .map_err(|e| e.to_string())?;
    if outcome.diverged {
        return Err("the bimanual model diverged (a non-finite state)".into());
    }
    let hand = |h: Hand| -> Result<(HandReply, stick_tool::Grasp), String> {
        let (g, _) = arms
            .arm(h)
            .grasp_of(arms.part(h, &outcome.q))
            .map_err(|e| e.to_string())?;
        let axis = g.axis.normalize();
        Ok((
            HandReply {
                position: g.position.to_array(),
                axis: axis.to_array(),
            },
            stick_tool::Grasp::new(g.position, axis),
        ))
    };
    let ((left, gl), (right, gr)) = (hand(Hand::Left)?, hand(Hand::Right)?);
    let p = ToolConfig::from_slice(&req.tool_pose).map_err(|e| e.to_string())?;
    let stick = model.placed_outline(&p);
    let separation_m = match stick.as_slice() {
        [a, b] => (gr.position - gl.position).dot((*b - *a).normalize()),
        _ => f64::NAN,
    };
    let reply = BimanualReply {
        left,
        right,
        separation_m,
        stick: stick.iter().map(|v| v.to_array()).collect(),
        q: outcome.q,
        steps: outcome.steps,
        converged: outcome.converged,
    };
    serde_json::to_string(&reply).map_err(|e| e.to_string())
}

fn run(args: Args) -> Result<(), String> {
    let model = load(&args.model)?;
    let mut out = std::io::stdout().lock();
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let fail = |e: String| format!("line {}: {e}", i + 1);
        let line = line.map_err(|e| fail(e.to_string()))?;
        if line.trim().is_empty() {
            continue;
        }
        let req: Request = serde_json::from_str(&line).map_err(|e| fail(e.to_string()))?;
        let text = match &model {
            Model::OneArm(arm, m) => one_arm(arm, m, req),
            Model::Bimanual(arms, m) => bimanual(arms, m, req),
        }
        .map_err(fail)?;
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
