//! Over which tool-pose range both iCub arms can hold the bimanual preset's stick.
//!
//! `cargo run --release -p hysteresis-experiments --example bimanual_range` draws 100 tool
//! poses per candidate range (translation within +-s, each angle within +-a) and asks, per
//! hand, whether the cartesian solver reaches any point of the hand's zone (every 1.25 cm) with
//! the hand's thumb rule, within 1 mm and 1 degree (joint limits and iKin's constraints held,
//! 20 restarts from each family's typical posture). A miss does not prove a grasp impossible,
//! so the shares are lower bounds. The preset takes the largest candidate at which at least 95%
//! of the poses leave both hands a grasp (`docs/REPRODUCTION.md`, "Both arms").

use rand::SeedableRng;
use rayon::prelude::*;
use stick_tool::{Hand, ToolConfig, ToolConfigRange};
use tool_use::bimanual::BimanualArms;
use tool_use::graspability::{GraspabilityConfig, reach};
use tool_use::pipeline::BimanualPipelineConfig;

/// Whether `hand` reaches some point of its zone on the stick placed by `p`.
fn hand_reaches(
    cfg: &BimanualPipelineConfig,
    arms: &BimanualArms,
    solver: &GraspabilityConfig,
    hand: Hand,
    p: &ToolConfig,
) -> Result<bool, String> {
    let view = cfg.tool.hand(hand);
    let [a, b] = view.zone_m;
    let n = ((b - a) / 0.0125).round() as usize;
    for i in 0..=n {
        let t = a + (b - a) * i as f64 / n.max(1) as f64;
        let grasp = cfg
            .placement
            .grasp_to_root(&view.stick.grasp_at(p, t, hand.thumb()));
        let r =
            reach(arms.arm(hand), grasp.position, grasp.axis, solver).map_err(|e| e.to_string())?;
        if r.reached {
            return Ok(true);
        }
    }
    Ok(false)
}

fn main() -> Result<(), String> {
    let cfg = BimanualPipelineConfig::icub_v2();
    let arms = BimanualArms::icub_v2().map_err(|e| e.to_string())?;
    let mut solver = GraspabilityConfig::standard();
    solver.solver.max_restarts = 20;
    let candidates = [
        (0.025, 10.0),
        (0.025, 5.0),
        (0.02, 10.0),
        (0.02, 7.5),
        (0.02, 5.0),
    ];
    println!("| translation (m) | angles (deg) | left | right | both (of 100) |");
    println!("|---:|---:|---:|---:|---:|");
    let mut chosen = None;
    for (s, a) in candidates {
        let range = ToolConfigRange {
            max_translation_m: s,
            max_angle_rad: f64::to_radians(a),
        };
        let per_pose: Vec<Result<[bool; 2], String>> = (0..100u64)
            .into_par_iter()
            .map(|i| {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
                rng.set_stream(i);
                let p = range.sample(&mut rng);
                Ok([
                    hand_reaches(&cfg, &arms, &solver, Hand::Left, &p)?,
                    hand_reaches(&cfg, &arms, &solver, Hand::Right, &p)?,
                ])
            })
            .collect();
        let per_pose = per_pose.into_iter().collect::<Result<Vec<_>, _>>()?;
        let count = |f: &dyn Fn(&[bool; 2]) -> bool| per_pose.iter().filter(|r| f(r)).count();
        let both = count(&|r| r[0] && r[1]);
        println!(
            "| {s} | {a} | {} | {} | {both} |",
            count(&|r| r[0]),
            count(&|r| r[1])
        );
        if both >= 95 && chosen.is_none() {
            chosen = Some((s, a));
        }
    }
    match chosen {
        Some((s, a)) => println!("largest candidate with both >= 95: +-{s} m, +-{a} deg"),
        None => println!("no candidate leaves both hands a grasp for 95 poses"),
    }
    Ok(())
}
