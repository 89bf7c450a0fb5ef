//! Inverse kinematics on JSON lines.
//!
//! `cargo run --release -p icub-kinematics --example ik -- --urdf FILE --base LINK --tip LINK
//! [--config SOLVER_CONFIG.json]` reads one target per line,
//! `{"position":[..],"rotation":[[..],[..],[..]]}` (rows; tip-frame to base-frame) or
//! `{"position":[..],"axis":[..],"tip_axis":[..]}` (the tip-frame axis `tip_axis` must point
//! along `axis`), or `{"position":[..]}`, each with an optional `"seed":[..]` (default: all
//! zeros, moved into the limits), and prints one line
//! `{"q":[..],"converged":bool,"iterations":n,"position_error_m":..,"orientation_error_rad":..}`.
//! An unreachable target prints the best effort with `"converged":false`. `--config` reads a
//! `SolverConfig` as JSON (missing fields take their defaults). Any error goes to stderr with a
//! non-zero exit status.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use glam::{DMat3, DVec3};
use icub_kinematics::{IkTarget, Orientation, SolverConfig, solve};

mod common;

/// Inverse kinematics on JSON lines (one target per line).
#[derive(clap::Parser, Debug)]
#[command(name = "ik")]
struct Args {
    #[command(flatten)]
    chain: common::ChainArgs,
    /// A `SolverConfig` as JSON (missing fields take their defaults).
    #[arg(long, value_name = "SOLVER_CONFIG.json")]
    config: Option<String>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    position: [f64; 3],
    rotation: Option<[[f64; 3]; 3]>,
    axis: Option<[f64; 3]>,
    tip_axis: Option<[f64; 3]>,
    seed: Option<Vec<f64>>,
}

/// The output line, fields in the documented order.
#[derive(serde::Serialize)]
struct Reply<'a> {
    q: &'a [f64],
    converged: bool,
    iterations: usize,
    position_error_m: f64,
    orientation_error_rad: f64,
}

fn target_of(request: &Request) -> Result<IkTarget, String> {
    let orientation = match (request.rotation, request.axis, request.tip_axis) {
        (None, None, None) => Orientation::None,
        (Some(rows), None, None) => Orientation::Full(DMat3::from_cols_array_2d(&rows).transpose()),
        (None, Some(axis), Some(tip_axis)) => Orientation::Axis {
            tip_axis: DVec3::from_array(tip_axis),
            target: DVec3::from_array(axis),
        },
        (None, Some(_), None) | (None, None, Some(_)) => {
            return Err("`axis` and `tip_axis` go together".to_owned());
        }
        _ => return Err("give either `rotation` or `axis` with `tip_axis`, not both".to_owned()),
    };
    Ok(IkTarget {
        position: DVec3::from_array(request.position),
        orientation,
    })
}

fn run(args: Args) -> Result<(), String> {
    let chain = args.chain.load()?;
    let config: SolverConfig = match &args.config {
        None => SolverConfig::default(),
        Some(path) => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
            serde_json::from_str(&text).map_err(|e| format!("{path}: {e}"))?
        }
    };
    config.validate(chain.dof()).map_err(|e| e.to_string())?;
    let default_seed: Vec<f64> = chain.limits().iter().map(|l| l.clamp(0.0)).collect();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let write_err = |e: std::io::Error| format!("cannot write output: {e}");
    for (line_idx, line) in std::io::stdin().lock().lines().enumerate() {
        let line_no = line_idx + 1;
        let fail = |e: String| format!("line {line_no}: {e}");
        let line = line.map_err(|e| fail(format!("cannot read input: {e}")))?;
        let request: Request = serde_json::from_str(&line).map_err(|e| fail(e.to_string()))?;
        let target = target_of(&request).map_err(fail)?;
        let seed = request.seed.as_deref().unwrap_or(&default_seed);
        let solution = solve(&chain, &target, seed, &config).map_err(|e| fail(e.to_string()))?;
        let reply = Reply {
            q: &solution.q,
            converged: solution.converged,
            iterations: solution.iterations,
            position_error_m: solution.position_error_m,
            orientation_error_rad: solution.orientation_error_rad,
        };
        let text = serde_json::to_string(&reply).map_err(|e| e.to_string())?;
        writeln!(out, "{text}").map_err(write_err)?;
    }
    out.flush().map_err(write_err)
}

fn main() -> ExitCode {
    common::main_with("ik", run)
}
