//! Forward kinematics on JSON lines.
//!
//! `cargo run --release -p icub-kinematics --example fk -- --urdf FILE --base LINK --tip LINK`
//! reads one JSON array of joint angles (rad or m, chain order) per line and prints one line
//! `{"position":[x,y,z],"rotation":[[..],[..],[..]]}` (rows of the matrix mapping tip-frame
//! vectors to base-frame vectors). With `--joints` it prints
//! `{"joints":[{"name":..,"lower":..,"upper":..},..]}` and exits. Any error goes to stderr with a
//! non-zero exit status.

use std::io::{BufRead, Write};
use std::process::ExitCode;

mod common;

/// Forward kinematics on JSON lines (one array of joint angles per line).
#[derive(clap::Parser, Debug)]
#[command(name = "fk")]
struct Args {
    #[command(flatten)]
    chain: common::ChainArgs,
    /// Print the movable joints and their limits, then exit.
    #[arg(long)]
    joints: bool,
}

fn run(args: Args) -> Result<(), String> {
    let chain = args.chain.load()?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let write_err = |e: std::io::Error| format!("cannot write output: {e}");
    if args.joints {
        #[derive(serde::Serialize)]
        struct Joint<'a> {
            name: &'a str,
            lower: f64,
            upper: f64,
        }
        #[derive(serde::Serialize)]
        struct Joints<'a> {
            joints: Vec<Joint<'a>>,
        }
        let joints = Joints {
            joints: chain
                .joint_names()
                .iter()
                .zip(chain.limits())
                .map(|(name, l)| Joint {
                    name,
                    lower: l.lower,
                    upper: l.upper,
                })
                .collect(),
        };
        let text = serde_json::to_string(&joints).map_err(|e| e.to_string())?;
        writeln!(out, "{text}").map_err(write_err)?;
        return Ok(());
    }
    for (line_idx, line) in std::io::stdin().lock().lines().enumerate() {
        let line_no = line_idx + 1;
        let line = line.map_err(|e| format!("line {line_no}: cannot read input: {e}"))?;
        let q: Vec<f64> = serde_json::from_str(&line)
            .map_err(|e| format!("line {line_no}: expected a JSON array of numbers: {e}"))?;
        let pose = chain
            .forward(&q)
            .map_err(|e| format!("line {line_no}: {e}"))?;
        let r = pose.matrix3;
        let rows = [
            [r.x_axis.x, r.y_axis.x, r.z_axis.x],
            [r.x_axis.y, r.y_axis.y, r.z_axis.y],
            [r.x_axis.z, r.y_axis.z, r.z_axis.z],
        ];
        let p = pose.translation;
        writeln!(
            out,
            "{}",
            serde_json::json!({"position": [p.x, p.y, p.z], "rotation": rows})
        )
        .map_err(write_err)?;
    }
    out.flush().map_err(write_err)
}

fn main() -> ExitCode {
    common::main_with("fk", run)
}
