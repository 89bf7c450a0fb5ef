//! From names and files to a run: the config of an arm (a preset name or an arm file) and a
//! tool (a name or a tool file) with a config file's fields on top, the arm, and what the
//! pipeline chose where the arm's file leaves the placement or the rest posture open
//! ([`crate::choose`]).

use serde::{Deserialize, Serialize};

use super::{PipelineConfig, ToolSpec};
use crate::choose::{
    PlacementChoice, PlacementScanConfig, RestChoice, choose_placement, choose_rest_posture,
    choose_turn_centres,
};
use crate::{ArmDescription, ArmSource, ToolUseError};

/// Draws of [`choose_turn_centres`] in [`setup`]: 200.
pub const TURN_CENTRE_DRAWS: usize = 200;

/// The data's null-space pull toward the family posture for an arm the pipeline configures
/// (an arm file, not a preset): 1, against the presets' 0.05. A redundant arm's grasps leave
/// the roll about the grasp axis (and more, with 7 joints) free; the strong pull resolves it
/// the same way for neighbouring grasps, so that the IK ELM learns one function q(e) instead of
/// the average of several solutions. Measured on the UR5 in `docs/arms.md`.
pub const FILE_ARM_REST_GAIN: f64 = 1.0;

/// What the pipeline chose for an arm whose file leaves it open (`results.json`'s
/// `choices`); each `None` where the arm file or the config gave the value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Choices {
    /// Where the tool goes ([`choose_placement`]).
    pub placement: Option<PlacementChoice>,
    /// Where the arm rests ([`choose_rest_posture`]).
    pub rest_posture: Option<RestChoice>,
    /// The one-turn windows of the wide joints ([`choose_turn_centres`]; rad, chain order).
    pub turn_centres_rad: Option<Vec<f64>>,
    /// The pilot runs that chose among the scan's best placements (empty where the config
    /// gave the placement).
    pub pilot: Vec<PilotRun>,
}

/// A run's config, arm and choices.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The config (the preset or the defaults, the file's fields on top, the choices in).
    pub cfg: PipelineConfig,
    /// The arm, built with the config's rest posture and window centres.
    pub arm: ArmDescription,
    /// What the pipeline chose.
    pub choices: Choices,
}

/// The config of `arm` (a preset name or an arm file, [`ArmSource::resolve`]) and `tool` (a
/// name or a tool file, [`ToolSpec::resolve`]) with `patch` on top ([`PipelineConfig::patched`])
/// and the arm:
///
/// - a preset arm: [`PipelineConfig::preset`];
/// - an arm file: [`PipelineConfig::defaults`] (documented defaults, nothing of another arm),
///   the data's null-space pull [`FILE_ARM_REST_GAIN`]; then, unless `patch` gives a
///   `placement`, the scan of [`choose_placement`] ranks candidate placements, and the
///   [`PILOT_CANDIDATES`] best each get (unless the arm file or `patch` gives a rest
///   posture) the rest posture [`choose_rest_posture`] finds there, the windows of the arm's
///   wide joints by [`choose_turn_centres`], and one pilot run (data, a coupled model of
///   network seed [`PILOT_SEED`], [`PILOT_TRIALS`] trials of their own); the best pilot wins. Each choice is recorded in the config
///   (`placement`, `rest_posture`, `turn_centres_rad`), so that the config alone repeats the
///   run, and in [`Choices`] with its reasons.
///
/// # Errors
/// The arm file's, the tool file's and the config's errors, and the choosers' (an arm that
/// reaches none of the tool).
pub fn setup(
    arm: &str,
    tool: &str,
    patch: Option<serde_json::Value>,
) -> Result<Setup, ToolUseError> {
    let has = |key: &str| patch.as_ref().is_some_and(|p| p.get(key).is_some());
    let (gives_placement, gives_rest) = (has("placement"), has("rest_posture"));
    if ArmDescription::PRESETS.contains(&arm) {
        let mut cfg = PipelineConfig::preset(arm, tool)?;
        if let Some(p) = patch {
            cfg = cfg.patched(p)?;
        }
        let arm = super::arm(&cfg)?;
        cfg.validate(&arm)?;
        return Ok(Setup {
            cfg,
            arm,
            choices: Choices::default(),
        });
    }
    let source = ArmSource::resolve(arm)?;
    let mut cfg = PipelineConfig::defaults(ToolSpec::resolve(tool)?);
    cfg.arm = arm.to_owned();
    cfg.data.rest_gain = FILE_ARM_REST_GAIN;
    if let Some(p) = patch {
        cfg = cfg.patched(p)?;
    }
    let provisional = super::arm(&cfg)?;
    cfg.validate(&provisional)?;
    let needs_rest = !gives_rest && !source.spec.has_rest_posture();
    let needs_centres = cfg.turn_centres_rad.is_none()
        && source.spec.turn_centres_rad.is_none()
        && source.wide_joints()?.iter().any(|w| *w);
    if gives_placement {
        let (cfg, arm, choices) = complete(cfg, &source, needs_rest, needs_centres)?;
        return Ok(Setup { cfg, arm, choices });
    }
    let scan = choose_placement(
        &provisional,
        &cfg.tool,
        &cfg.data.tool_range,
        &PlacementScanConfig::standard(),
    )?;
    // The pilot: the best-ranked candidates each run once, on a network seed and trials of
    // their own; the best success wins, ties going to the better-ranked.
    let mut best: Option<(f64, PipelineConfig, ArmDescription, Choices)> = None;
    let mut pilots = Vec::new();
    for &i in scan.ranking.iter().take(PILOT_CANDIDATES) {
        let mut c = cfg.clone();
        c.placement = scan.candidates[i].placement;
        let outcome = complete(c, &source, needs_rest, needs_centres).and_then(|(c, arm, ch)| {
            let rate = pilot(&c, &arm)?;
            Ok((rate, c, arm, ch))
        });
        let rate = match outcome {
            Ok((rate, c, arm, ch)) => {
                if best.as_ref().is_none_or(|b| rate > b.0) {
                    best = Some((rate, c, arm, ch));
                }
                Some(rate)
            }
            // A candidate whose rest posture or data the solver cannot make loses its turn.
            Err(ToolUseError::Generation { .. }) => None,
            Err(e) => return Err(e),
        };
        pilots.push(PilotRun {
            candidate: i,
            name: scan.candidates[i].name.clone(),
            success_rate: rate,
        });
    }
    let Some((_, cfg, _, mut choices)) = best else {
        return Err(ToolUseError::Generation {
            what: format!("a placement for `{}`", provisional.name()),
            reason: format!(
                "none of the {} best-ranked placements gave a rest posture and grasp data",
                pilots.len()
            ),
        });
    };
    let chosen = pilots
        .iter()
        .find(|p| scan.candidates[p.candidate].placement == cfg.placement)
        .map_or(scan.ranking[0], |p| p.candidate);
    choices.placement = Some(PlacementChoice {
        placement: cfg.placement,
        name: scan.candidates[chosen].name.clone(),
        score: scan.candidates[chosen].second_pass_score.unwrap_or(0.0),
        rule: format!(
            "{}; then the {} best-ranked each run once end to end (network seed {PILOT_SEED}, \
             {PILOT_TRIALS} trials of their own): the highest success among the trials the \
             oracle reaches",
            scan.rule,
            pilots.len()
        ),
        ..scan
    });
    choices.pilot = pilots;
    cfg.validate(&super::arm(&cfg)?)?;
    let arm = super::arm(&cfg)?;
    Ok(Setup { cfg, arm, choices })
}

/// `cfg` (its placement set) with the rest posture and the wide joints' windows chosen where
/// asked, the arm built with them.
fn complete(
    mut cfg: PipelineConfig,
    source: &ArmSource,
    needs_rest: bool,
    needs_centres: bool,
) -> Result<(PipelineConfig, ArmDescription, Choices), ToolUseError> {
    let mut choices = Choices::default();
    if needs_rest {
        let provisional = super::arm(&cfg)?;
        let rest = choose_rest_posture(&provisional, &cfg.tool, &cfg.placement)?;
        cfg.rest_posture = Some(rest.q.clone());
        choices.rest_posture = Some(rest);
    }
    if needs_centres {
        let at_rest = super::arm(&cfg)?;
        let centres = choose_turn_centres(
            &at_rest,
            &cfg.tool,
            &cfg.placement,
            &cfg.data,
            &source.wide_joints()?,
            &source.urdf_limits()?,
            TURN_CENTRE_DRAWS,
        )?;
        cfg.turn_centres_rad = Some(centres.clone());
        choices.turn_centres_rad = Some(centres);
    }
    let arm = super::arm(&cfg)?;
    // The rest posture as the windows hold it (a wide joint's angle may move by a turn).
    if needs_rest || needs_centres {
        cfg.rest_posture = Some(arm.rest_posture().to_vec());
    }
    cfg.validate(&arm)?;
    Ok((cfg, arm, choices))
}

/// The pilot run of one candidate: data, a coupled model of network seed [`PILOT_SEED`] and
/// [`PILOT_TRIALS`] trials from rest (trial seed `trials.seed + PILOT_SEED`, not one of the
/// run's); the success rate among the trials the oracle reaches (0 where it reaches none).
fn pilot(cfg: &PipelineConfig, arm: &ArmDescription) -> Result<f64, ToolUseError> {
    let mut c = cfg.clone();
    c.trials.n_trials = PILOT_TRIALS;
    let (samples, _) = super::generate_data(&c, arm)?;
    let model = super::train(&c, arm, &samples, PILOT_SEED)?;
    // From rest only: the corners do not enter the choice.
    let run = super::run_trials_from(
        &c,
        arm,
        &model,
        PILOT_SEED,
        super::TRIAL_STARTS[0],
        &crate::trials::StartPostures::Rest,
    )?;
    let rate = run.summary.success_rate;
    Ok(if rate.is_finite() { rate } else { 0.0 })
}

/// Placements the pilot runs: the 4 best-ranked of the scan.
pub const PILOT_CANDIDATES: usize = 4;
/// The pilot's network seed: 1000, none of a run's.
pub const PILOT_SEED: u64 = 1000;
/// The pilot's trials per candidate: 50.
pub const PILOT_TRIALS: usize = 50;

/// One candidate's pilot run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PilotRun {
    /// The candidate (index into `choices.placement.candidates`).
    pub candidate: usize,
    /// Its name.
    pub name: String,
    /// Success among the pilot trials the oracle reaches; `None`: no rest posture or data.
    pub success_rate: Option<f64>,
}
