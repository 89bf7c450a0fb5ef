//! Fig. 8 and Fig. 9 right at full size: the reproduce IK ELM for each network seed.
//!
//! `cargo run --release -p hysteresis-experiments --example fig9_right_seeds -- [OUT_DIR]
//! [steps_per_point] [start]` with `start` one of `lower` (the preset), `upper`, `mean`.
//! Prints the numbers and the timings, writes `fig8.svg` and `fig9_right_seed<N>.svg` to
//! `OUT_DIR` (default `target/fig9_right`).

use std::path::{Path, PathBuf};
use std::time::Instant;

use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::fig8::{self, Fig8Config};
use hysteresis_experiments::fig9_right::{self, Fig9RightConfig};
use hysteresis_experiments::start::StartPosture;
use hysteresis_experiments::{model, plots_ik, robot_data};
use icub_kinematics::icub::Family;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = PathBuf::from(args.first().map_or("target/fig9_right", |s| s.as_str()));
    let mut cfg = Fig9RightConfig::paper();
    if let Some(s) = args.get(1) {
        cfg.steps_per_point = s.parse()?;
    }
    match args.get(2).map(String::as_str) {
        None | Some("lower") => {}
        Some("upper") => cfg.start = StartPosture::FamilyMean(Family::Upper),
        Some("mean") => cfg.start = StartPosture::TrainingMean,
        Some(other) => return Err(format!("unknown start {other}").into()),
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let arm = ExperimentConfig::paper_arm()?;
    let train = robot_data::read_robot_csv(&root.join("fixtures/datasets/robot_train.csv"), &arm)?;
    let exp = ExperimentConfig::paper();

    let t = Instant::now();
    let f8 = fig8::run(&Fig8Config::paper(), &train);
    plots_ik::fig8_svg(&f8, "Fig. 8: D2 by solution family", &out.join("fig8.svg"))?;
    println!("fig8: {:.3} s (with the SVG)", t.elapsed().as_secs_f64());
    println!("  upper {} lower {}", f8.n_upper, f8.n_lower);
    for b in &f8.bins {
        println!(
            "  z [{:+.2}, {:+.2}) upper {:3} lower {:3} fraction upper {:?}",
            b.z_range_m[0],
            b.z_range_m[1],
            b.upper,
            b.lower,
            b.fraction_upper.map(|f| (f * 100.0).round() / 100.0)
        );
    }

    let t = Instant::now();
    let support = fig9_right::path_support(&cfg, &exp.robot_data, &arm, &train)?;
    println!("path_support: {:.3} s", t.elapsed().as_secs_f64());
    println!("  both in data {:?}", support.both_in_data);
    println!("  only upper in data {:?}", support.only_upper_in_data);
    println!("  only lower in data {:?}", support.only_lower_in_data);
    println!("  both by solver {:?}", support.both_by_solver);
    println!(
        "  exact upper {:?} exact lower {:?}",
        support.exact_upper, support.exact_lower
    );
    let counts: Vec<String> = (0..=cfg.n_path_steps)
        .step_by(10)
        .map(|k| format!("{k}:{}u/{}l", support.data_upper[k], support.data_lower[k]))
        .collect();
    println!("  D2 near: {}", counts.join(" "));

    for seed in 1..=5u64 {
        let t = Instant::now();
        let net = model::train_ik_net(&exp.ik_net, &[], &train, seed)?;
        let train_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let r = fig9_right::run(&cfg, &net, &arm, &train, &support)?;
        let run_s = t.elapsed().as_secs_f64();
        plots_ik::fig9_right_svg(
            &r,
            &format!("Fig. 9 right, IK ELM seed {seed}"),
            &out.join(format!("fig9_right_seed{seed}.svg")),
        )?;
        println!(
            "seed {seed}: train {train_s:.2} s, run {run_s:.3} s; settled {:?}; forward switch {:?} backward {:?} hysteresis {:?}; repeats {:?}; persistent {} drift {:.2e}; median pos err {:.2} cm",
            r.settled_family,
            r.forward_switch_step,
            r.backward_switch_step,
            r.hysteresis_steps,
            r.repeats
                .iter()
                .map(|x| (
                    x.forward_switch_step,
                    x.backward_switch_step,
                    x.forward_changes,
                    x.backward_changes
                ))
                .collect::<Vec<_>>(),
            r.persistent,
            r.max_repeat_drift_point_axis_z,
            100.0 * r.median_position_error_m
        );
        let z: Vec<String> = r
            .forward
            .point_axis_z
            .iter()
            .step_by(10)
            .map(|v| format!("{v:+.2}"))
            .collect();
        let zb: Vec<String> = r
            .backward
            .point_axis_z
            .iter()
            .step_by(10)
            .map(|v| format!("{v:+.2}"))
            .collect();
        let e: Vec<String> = r
            .forward
            .position_error_m
            .iter()
            .step_by(10)
            .map(|v| format!("{:.1}", 100.0 * v))
            .collect();
        let eb: Vec<String> = r
            .backward
            .position_error_m
            .iter()
            .step_by(10)
            .map(|v| format!("{:.1}", 100.0 * v))
            .collect();
        println!("  pos err bwd (cm)    {}", eb.join(" "));
        let fam = |f: &[Option<Family>]| -> String {
            f.iter()
                .map(|x| match x {
                    Some(Family::Upper) => 'U',
                    Some(Family::Lower) => 'L',
                    None => '0',
                })
                .collect()
        };
        println!(
            "  fam fwd {}\n  fam bwd {}",
            fam(&r.family_forward),
            fam(&r.family_backward)
        );
        println!(
            "  z fwd (every 10th) {}\n  z bwd (100 down)    {}\n  pos err fwd (cm)    {}",
            z.join(" "),
            zb.join(" "),
            e.join(" ")
        );
    }
    Ok(())
}
