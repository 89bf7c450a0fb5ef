//! Fig. 7 and Fig. 9 left for a committee of M tool ELMs ([`state_prediction::Committee`]):
//! the preset's tool ELM (R = 500) trained with M network seeds (`seed + 100 j`, j = 0..M), run in one
//! closed loop whose velocity is the mean of the M nets' (the grasp axis put back on the unit
//! sphere after every step). The protocols are the library's own (`fig7::run_trials`,
//! `fig9::run`), which take one net or a committee alike.
//!
//! `cargo run --release -p hysteresis-experiments --example committee -- M` prints, per network
//! seed 1-5, Fig. 7's mean position and orientation errors (both solutions), the share of trials
//! within 1 cm and 1 deg and of those ending more than 1 cm past a stick end, and the Fig. 9 left
//! switches of the first sweep and whether the loop is open and persistent. M = 5 (the default) gives the
//! preset's numbers (`fig7`, `fig9_left_paper_local` of `results.json`), M = 1 one such net's.

use std::path::Path;

use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::model::CommitteeConfig;
use hysteresis_experiments::{dataset, fig7, fig9, model};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cfg = ExperimentConfig::paper();
    let size: usize = std::env::args()
        .nth(1)
        .map_or(Ok(cfg.tool_committee.size), |s| s.parse())?;
    let committee = CommitteeConfig {
        size,
        ..cfg.tool_committee
    };
    committee.validate("M")?;
    let data = dataset::read_tool_csv(Path::new("fixtures/datasets/tool_train.csv"))?;
    let stick = cfg.tool_data.stick;
    let half_width = stick.morphology.indifference_half_width_m;
    for seed in cfg.network_seeds.iter().copied() {
        let nets = model::train_tool_committee(
            &cfg.tool_net,
            &cfg.tool_families,
            &committee,
            &stick,
            &data,
            seed,
        )?;
        let f7 = fig7::summarize(&fig7::run_trials(&cfg.fig7, &nets, &stick));
        let f9 = fig9::run(&cfg.hysteresis.fig9_left, &nets)?;
        let switch = |s: Option<f64>| s.map_or("none".into(), |v| format!("{v:+.3} m"));
        println!(
            "M = {size}, seed {seed}: Fig. 7 left {:.2} cm / {:.2} deg, right {:.2} cm / {:.2} deg, \
             {:.0}% within 1 cm and 1 deg, {:.0}% past an end; Fig. 9 left switches {} / {}, \
             loop open and persistent: {}",
            f7.left.position_cm.mean,
            f7.left.orientation_deg.mean,
            f7.right.position_cm.mean,
            f7.right.orientation_deg.mean,
            100.0 * f7.within_1cm_1deg,
            100.0 * f7.beyond_ends,
            switch(f9.switch_forward_m),
            switch(f9.switch_backward_m),
            f9.switches().open_beyond(half_width) && f9.persistent,
        );
    }
    Ok(())
}
