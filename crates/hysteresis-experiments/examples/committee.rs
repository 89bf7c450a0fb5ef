//! Fig. 7 and Fig. 9 left from a committee of M tool ELMs ([`state_prediction::Committee`]):
//! the preset's tool ELM trained with M network seeds (`seed + 100 j`, j = 0..M), run in one
//! closed loop whose velocity is the mean of the M nets' (the grasp axis put back on the unit
//! sphere after every step).
//!
//! `cargo run --release -p hysteresis-experiments --example committee -- M` prints, per network
//! seed 1-5, Fig. 7's mean position and orientation errors over all trials, the trials within
//! 1 cm and 1 deg and those ending more than 1 cm past a stick end, and the Fig. 9 left switches
//! of every sweep (going right, going left; the midpoint of the ramp step where d_1 changes
//! sign). M = 1 gives the preset's numbers (`fig7`, `fig9_left` of `results.json`; the switches
//! within half a ramp step, as `fig9::run` interpolates).

use std::path::Path;

use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::{dataset, fig7, model};
use state_prediction::{Committee, CommitteeTrial};
use stick_tool::{Grasp, Tool};

/// The Fig. 9 left protocol on the committee: the switches of every sweep.
fn fig9_left(cfg: &ExperimentConfig, committee: &Committee) -> Vec<Option<f64>> {
    let h = &cfg.hysteresis.fig9_left;
    let [lo, hi] = h.e1_range_m;
    let mut trial = committee.trial(&[0.0; 6]);
    let mut x = [lo, 0.0, 0.0, 1.0, 0.0, 0.0];
    let hold = |trial: &mut CommitteeTrial<'_>, x: &mut [f64; 6], e1: f64, steps: usize| {
        trial.impose(0, e1);
        for _ in 0..steps {
            trial.step(x);
        }
    };
    hold(&mut trial, &mut x, lo, h.settle_steps);
    let mut switches = Vec::new();
    for _ in 0..h.repeats {
        for (from, to) in [(lo, hi), (hi, lo)] {
            let mut last: Option<(f64, f64)> = None;
            let mut flip = None;
            for i in 0..h.ramp_points {
                let e1 = from + (to - from) * i as f64 / (h.ramp_points - 1) as f64;
                hold(&mut trial, &mut x, e1, h.steps_per_point);
                if let Some((e0, d0)) = last
                    && flip.is_none()
                    && d0.signum() != x[3].signum()
                {
                    flip = Some(0.5 * (e0 + e1));
                }
                last = Some((e1, x[3]));
            }
            switches.push(flip);
        }
    }
    switches
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let m: u64 = std::env::args().nth(1).map_or(Ok(3), |s| s.parse())?;
    let cfg = ExperimentConfig::paper();
    let data = dataset::read_tool_csv(Path::new("fixtures/datasets/tool_train.csv"))?;
    let stick = cfg.tool_data.stick;
    let f7 = &cfg.fig7;
    for seed in cfg.network_seeds.iter().copied() {
        let nets = (0..m.max(1))
            .map(|j| {
                model::train_tool_net(
                    &cfg.tool_net,
                    &cfg.tool_families,
                    &stick,
                    &data,
                    seed + 100 * j,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let committee = Committee::new(nets)?;
        // Fig. 7's trials, from the starts `fig7::run_trials` uses.
        let (mut position_cm, mut orientation_deg, mut within, mut beyond) = (0.0, 0.0, 0, 0);
        for i in 0..f7.trials {
            let (config, start) = fig7::trial_start(f7, i);
            let p = config.to_array();
            let mut trial = committee.trial(&p);
            let mut x = start.to_array();
            for _ in 0..f7.steps {
                trial.step(&mut x);
            }
            let end = Grasp::from_array(x);
            let pe = stick.position_error(&config, &end);
            let oe = stick.orientation_error(&config, &end).to_degrees();
            position_cm += 100.0 * pe / f7.trials as f64;
            orientation_deg += oe / f7.trials as f64;
            within += usize::from(pe <= 0.01 && oe <= 1.0);
            beyond += usize::from(stick.distance_beyond_ends(&config, end.position) > 0.01);
        }
        let switches: Vec<String> = fig9_left(&cfg, &committee)
            .iter()
            .map(|s| s.map_or("none".into(), |v| format!("{v:+.3}")))
            .collect();
        println!(
            "M = {m}, seed {seed}: Fig. 7 {position_cm:.2} cm, {orientation_deg:.2} deg, {within} of {} \
             within 1 cm and 1 deg, {beyond} past an end; Fig. 9 left switches {}",
            f7.trials,
            switches.join(" ")
        );
    }
    Ok(())
}
