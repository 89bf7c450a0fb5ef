//! Fig. 5 and Fig. 6 for the reproduction's tool ELM: trains it on the committed D1 with network
//! seed 1 (or the first argument), runs both protocols, prints the numbers and run times and
//! writes `fig5.svg`, `fig6.svg` and `fig56.json` to the folder given as the second argument
//! (default `target/fig56`).
//!
//! `cargo run --release -p hysteresis-experiments --example fig5_fig6 -- 1 target/fig56`

use std::path::{Path, PathBuf};
use std::time::Instant;

use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::{dataset, fig5, fig6, model, plots_tool};
use stick_tool::Stick;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1);
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/fig56"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = dataset::read_tool_csv(&root.join("fixtures/datasets/tool_train.csv"))?;
    let cfg = ExperimentConfig::paper();
    let t = Instant::now();
    let net = model::train_tool_net(
        &cfg.tool_net,
        &cfg.tool_families,
        &cfg.tool_data.stick,
        &data,
        seed,
    )?;
    println!(
        "trained the tool ELM (seed {seed}) in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let stick = Stick::paper();

    let t = Instant::now();
    let r5 = fig5::run(&fig5::Fig5Config::paper(), &net, &stick)?;
    println!("Fig. 5 in {:.2} s", t.elapsed().as_secs_f64());
    println!(
        "  converged {:.3} (left {}, right {}), median straightness {:.3} (p90 {:.3}), \
         median errors {:.3} cm / {:.3} deg",
        r5.converged_fraction,
        r5.converged_left,
        r5.converged_right,
        r5.median_straightness,
        r5.p90_straightness,
        r5.median_position_error_cm,
        r5.median_orientation_error_deg
    );
    println!("  span {:?}", r5.span);
    println!(
        "  landing span {:?}, median landing step {}",
        r5.landing_span, r5.median_landing_step
    );

    let t = Instant::now();
    let r6 = fig6::run(&fig6::Fig6Config::paper(), &net, &stick)?;
    println!("Fig. 6 in {:.2} s", t.elapsed().as_secs_f64());
    for p in &r6.panels {
        println!(
            "  s = {:?}, theta = {:?}: mean {:.3} cm, median {:.3} cm, attractor angle {:.1} deg \
             (stick {:.1}), flow toward the stick {:.3}, span {:.3}..{:.3} m ({} of {} bins), landing span \
             {:.3}..{:.3} m ({} bins)",
            p.tool_config.s,
            p.tool_config.theta,
            p.mean_distance_cm,
            p.median_distance_cm,
            p.attractor_angle_deg,
            p.stick_angle_deg,
            p.flow_toward_stick,
            p.span.min_m,
            p.span.max_m,
            p.span.bins_covered,
            p.span.bins_total,
            p.landing_span.min_m,
            p.landing_span.max_m,
            p.landing_span.bins_covered
        );
    }

    std::fs::create_dir_all(&out)?;
    let json = serde_json::to_string(&serde_json::json!({ "fig5": r5, "fig6": r6 }))?;
    println!("results JSON: {} bytes", json.len());
    hysteresis_experiments::io::write_atomic(&out.join("fig56.json"), json.as_bytes())?;
    plots_tool::fig5_svg(
        &r5,
        &format!(
            "Fig. 5: the tool ELM at p = 0, {} starts (network seed {seed})",
            r5.trajectories.len()
        ),
        &out.join("fig5.svg"),
    )?;
    plots_tool::fig6_svg(
        &r6,
        &format!("Fig. 6: flow fields of the tool ELM in the x-z plane (network seed {seed})"),
        &out.join("fig6.svg"),
    )?;
    println!("wrote {}", out.display());
    Ok(())
}
