//! Where an arm can grasp a stick, on JSON lines.
//!
//! `cargo run --release -p tool-use --example graspability -- [--arm icub-left|icub-right|..]` reads one
//! stick line per line, `{"centre":[x,y,z],"axis":[x,y,z]}` (root frame, m), and prints
//! `{"centre":..,"axis":..,"plus_span_m":[a,b]|null,"minus_span_m":..,"both_span_m":..,
//! "t_m":[..],"plus":[bool..],"minus":[bool..]}`: for coordinates t along the axis (from -0.35
//! to 0.35 m in 2.5 cm steps; `--t-max`, `--t-step`), whether the hand reaches the point with its grasp axis along
//! +axis or -axis within 1 mm and 1 degree (joint limits and constraints held). Errors go to
//! stderr with a non-zero exit status.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use glam::DVec3;
use tool_use::ArmDescription;
use tool_use::graspability::{GraspabilityConfig, scan_line};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    centre: [f64; 3],
    axis: [f64; 3],
}

#[derive(serde::Serialize)]
struct Reply {
    centre: [f64; 3],
    axis: [f64; 3],
    plus_span_m: Option<[f64; 2]>,
    minus_span_m: Option<[f64; 2]>,
    both_span_m: Option<[f64; 2]>,
    t_m: Vec<f64>,
    plus: Vec<bool>,
    minus: Vec<bool>,
}

#[derive(clap::Parser)]
#[command(name = "graspability")]
struct Args {
    /// The arm: `icub-left` or `icub-right` (iKin's arms v2, torso blocked), `icub-left-torso`
    /// or `icub-right-torso` (torso released, 10 joints).
    #[arg(long, default_value = "icub-left")]
    arm: String,
    /// Scan t from -T to T along the line (m).
    #[arg(long, value_name = "T", default_value_t = 0.35)]
    t_max: f64,
    /// Step of t (m).
    #[arg(long, default_value_t = 0.025)]
    t_step: f64,
    /// Solver restarts per family seed.
    #[arg(long, default_value_t = 60)]
    restarts: usize,
}

fn run(args: Args) -> Result<(), String> {
    let arm = ArmDescription::preset(&args.arm).map_err(|e| e.to_string())?;
    let mut cfg = GraspabilityConfig::standard();
    cfg.t_min_m = -args.t_max;
    cfg.t_max_m = args.t_max;
    cfg.t_step_m = args.t_step;
    cfg.solver.max_restarts = args.restarts;
    let mut out = std::io::stdout().lock();
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let fail = |e: String| format!("line {}: {e}", i + 1);
        let line = line.map_err(|e| fail(e.to_string()))?;
        if line.trim().is_empty() {
            continue;
        }
        let req: Request = serde_json::from_str(&line).map_err(|e| fail(e.to_string()))?;
        let scan = scan_line(&arm, DVec3::from(req.centre), DVec3::from(req.axis), &cfg)
            .map_err(|e| fail(e.to_string()))?;
        let reply = Reply {
            centre: req.centre,
            axis: scan.axis.to_array(),
            plus_span_m: scan.plus_span(),
            minus_span_m: scan.minus_span(),
            both_span_m: scan.both_span(),
            plus: scan.plus.iter().map(|r| r.reached).collect(),
            minus: scan.minus.iter().map(|r| r.reached).collect(),
            t_m: scan.t_m,
        };
        let text = serde_json::to_string(&reply).map_err(|e| e.to_string())?;
        writeln!(out, "{text}").map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn main() -> ExitCode {
    use clap::Parser;
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("graspability: {e}");
            ExitCode::FAILURE
        }
    }
}
