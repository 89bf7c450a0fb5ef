//! Tool use on the arm: the coupled model (Eq. 6-8) on an embodied stick, a stick pose, length
//! and morphology the iCub left arm can actually grasp, judged through the ground-truth FK.
//!
//! The paper's 1 m stick at the nominal pose is mostly out of the left arm's reach, and where it
//! is in reach the arm holds only one thumb direction (`docs/frames.md`, "Where the left arm
//! can grasp a stick"). The embodied stick is chosen by a rule over measured graspability
//! ([`crate::graspability_report::choose_embodied`]): the line with the longest span where the
//! arm holds both thumb directions, with one direction only near each end. The preset is that
//! choice: the arm with the torso released (10 joints), a 0.525 m stick tilted down toward the
//! robot's right, which the arm can hold with both thumb directions over its middle +-0.2125 m
//! and near each end only with the thumb pointing away from the middle (`EndThumbs::Outward`,
//! the mirror of the paper's handle). Its morphology allows both directions over +-0.13125 m
//! (the paper's proportion; shorter end zones do not flip) and only the outward thumb beyond.
//!
//! The grasp data ([`tool_use::data`], once per run): D1 for the tool ELM from the stick's
//! morphology, D2 for the IK ELM from the same stick with its zone of indifference widened by
//! [`EmbodiedConfig::d2_margin_m`] (the tool ELM, converging from the hand's grasp, ends at and
//! just beyond the zone edges, and an IK ELM fitted on data that stop at an edge misses there by
//! 1-2 cm; measured in `docs/REPRODUCTION.md`). Both are solved by the ground-truth solver.
//! Per network seed: the tool ELM (the paper's local sequences, approach sequences from the
//! robot's rest grasp, the grasp-axis family that teaches the end morphology), the IK ELM (local
//! sequences, wide ones with a small row weight, approach sequences from the rest posture), grasp
//! trials from the rest posture and from D2's postures, and Fig. 9 left on the arm (the imposed
//! sweep of e_1 through Eq. 7-8, the arm's grasp axis read by FK).

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::{GaussianFamily, SequenceFamily, SpConfig, Variance};
use stick_tool::{EndThumbs, GraspMorphology, Stick, ToolConfigRange};
pub use tool_use::ApproachConfig;
use tool_use::data::{GraspDataConfig, GraspDataStats, GraspSample};
use tool_use::trials::{GraspTrial, GraspTrialConfig, GraspTrialSummary, StartPostures};
use tool_use::{
    ArmDescription, CoupledConfig, CoupledModel, FineIkConfig, GraspAxisSequences, Placement,
};

use crate::ExperimentError;
use crate::fig9::{Driven, Schedule, Switches, first_crossing, max_drift};

/// Which arm description the embodied experiment uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EmbodiedArm {
    /// iKin's left arm v2, torso blocked (7 joints).
    IcubLeft,
    /// iKin's left arm v2 with the torso released (10 joints).
    IcubLeftTorso,
}

impl EmbodiedArm {
    /// The arm description.
    ///
    /// # Errors
    /// The preset's loader errors (none in practice).
    pub fn description(self) -> Result<ArmDescription, ExperimentError> {
        Ok(match self {
            Self::IcubLeft => ArmDescription::icub_left_v2()?,
            Self::IcubLeftTorso => ArmDescription::icub_left_v2_torso()?,
        })
    }
}

/// Fig. 9 left on the arm: the sweep of e_1 over the embodied stick through Eq. 7-8.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSweepConfig {
    /// Steps at the left end before the ramp, from the rest posture; 300.
    pub settle_steps: usize,
    /// Ramp points each way; 100.
    pub ramp_points: usize,
    /// Steps per ramp point; 30.
    pub steps_per_point: usize,
    /// Sweeps right and back, each from the state the previous one left; 3.
    pub repeats: usize,
    /// The sweeps trace the same loop when no switch moves by more than this (m); 1e-6.
    pub persistence_tolerance_m: f64,
}

impl ArmSweepConfig {
    /// The tool-level Fig. 9 left protocol scaled to the embodied stick.
    pub fn standard() -> Self {
        Self {
            settle_steps: 300,
            ramp_points: 100,
            steps_per_point: 30,
            repeats: 3,
            persistence_tolerance_m: 1e-6,
        }
    }
}

/// Everything the embodied experiment uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "EmbodiedConfig::preset", deny_unknown_fields)]
pub struct EmbodiedConfig {
    /// The arm.
    pub arm: EmbodiedArm,
    /// The embodied stick's nominal pose in the root frame.
    pub placement: Placement,
    /// The embodied stick (length, morphology).
    pub stick: Stick,
    /// The tool-pose range of the data and the trials.
    pub tool_range: ToolConfigRange,
    /// The grasp data (D1 and D2 of the coupled model; the same draws config, D2 on the widened
    /// stick).
    pub data: GraspDataConfig,
    /// D2 (the IK ELM's data) is drawn from the stick with its zone of indifference this much
    /// wider on each side (m); 0.08. 0 gives D2 = D1.
    pub d2_margin_m: f64,
    /// The tool ELM (S, K, Sigma, dt, R, alpha, ...).
    pub tool_net: SpConfig,
    /// The IK ELM.
    pub ik_net: SpConfig,
    /// Wide sequences of the IK ELM with their own row weight, which widen its basins (the arm
    /// follows the tool ELM's flip) without pulling much on the fit at the samples (None: none).
    pub ik_wide_family: Option<GaussianFamily>,
    /// Approach sequences of both nets.
    pub approach: ApproachConfig,
    /// The grasp-axis sequences that teach the end morphology, on [`EmbodiedConfig::stick`]
    /// (None: the paper's local sequences only, no flip).
    pub morphology_family: Option<GraspAxisSequences>,
    /// How the coupled model is iterated.
    pub coupled: CoupledConfig,
    /// The fine IK stage after Eq. 7-8 (beyond the paper; [`tool_use::FineIk`]): a second IK
    /// ELM of the paper's local sequences, trained on D2, polishes the posture toward the tool
    /// ELM's final grasp (preset [`FineIkConfig::standard`]; None: the IK ELM's posture is the
    /// answer, as in the paper).
    pub ik_refinement: Option<FineIkConfig>,
    /// The grasp trials (run from the rest posture and from D2's postures).
    pub trials: GraspTrialConfig,
    /// Fig. 9 left on the arm.
    pub sweep: ArmSweepConfig,
}

/// The preset's stick line: through (-0.220, -0.331, 0.055) m along (0, 0.5, -0.87), the stick
/// centred 0.1 m along it (the middle of the span where both thumb directions are reachable).
pub fn preset_placement() -> Placement {
    let axis = DVec3::new(0.0, 0.5, -0.87).normalize();
    let centre = DVec3::new(-0.220, -0.331, 0.055) + 0.1 * axis;
    Placement::through(centre, axis, DVec3::X).expect("the preset's axes are valid")
}

/// The embodied tool ELM: the Fig. 7 preset with per-input W_in scales that undo the input
/// scaling of the small tool-pose range. With theta within +-10 deg the data's e_2, e_3 and
/// d_2, d_3 span a third of what they span at +-30 deg, so the scaling to [-1, 1] multiplies
/// them about 3x more, and the grasp-axis family's rows near the forbidden thumb direction land
/// far outside the data, where they no longer shape the flow: no flip. W_in 0.15 on p, 0.2 on
/// e_1 and d_1, 0.064 on e_2, e_3 and 0.07 on d_2, d_3 (0.2 x the ratio of the two ranges)
/// restore it (measured, `docs/REPRODUCTION.md`). R = 700: on this small tool-pose range it
/// reaches the grasp as well as R = 1000 (grasp trials from rest 97-99% against 96-98% on 5
/// seeds, the same loop) at half the cost of the ridge sums.
pub fn embodied_tool_net() -> SpConfig {
    let mut sp = tool_use::coupled::tool_net_preset();
    sp.elm = sp.elm.with_n_hidden(700);
    sp.elm = sp.elm.with_input_weight_scales(vec![
        0.15, 0.15, 0.15, 0.15, 0.15, 0.15, // p = (s, theta)
        0.2, 0.064, 0.064, // e_1, e_2, e_3
        0.2, 0.07, 0.07, // d_1, d_2, d_3
    ]);
    sp
}

/// The embodied IK ELM: the paper's 7 local sequences per sample (Sigma = 0.001 I, K = 5),
/// dt = 1 as the reproduction's IK preset, R = 800, alpha = 1e-6. The Table 1 preset's 3 wide
/// sequences have row weight 1 and cost accuracy at the samples (grasp trials from rest: median
/// 0.19 against 0.10 cm without them, measured); [`EmbodiedConfig::ik_wide_family`] brings
/// them back with row weight 0.3. R = 800 and 7 sequences reach the grasps as well as R = 1000
/// and 10 (98-99% against 96-99% of trials from rest, 5 seeds) for 30% less training.
pub fn embodied_ik_net() -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(800);
    sp
}

/// The IK ELM's wide sequences ([`EmbodiedConfig::ik_wide_family`]): 3 per sample, K = 5,
/// variance 0.3 rad^2 per joint, row weight 0.3 (the Table 1 preset's wide sequences at a
/// third of their weight; `docs/REPRODUCTION.md`).
pub fn ik_wide_family() -> GaussianFamily {
    GaussianFamily {
        n_sequences: 3,
        n_steps: 5,
        weight: 0.3,
        variance: Variance::Isotropic(0.3),
        unit_blocks: Vec::new(),
    }
}

impl EmbodiedConfig {
    /// The measured choice (module docs).
    pub fn preset() -> Self {
        // The rule's stick (length 0.525 m, outward thumbs), its indifference narrowed from the
        // arm's both-thumb span (+-0.2125 m) to half the half-length, the paper's proportion
        // (0.25 of 0.5 m): with 5 cm end zones no training tried makes the tool ELM flip.
        let stick = Stick {
            length_m: 0.525,
            morphology: GraspMorphology {
                indifference_half_width_m: 0.13125,
                end_thumbs: EndThumbs::Outward,
            },
        };
        let tool_range = ToolConfigRange {
            max_translation_m: 0.025,
            max_angle_rad: 10f64.to_radians(),
        };
        Self {
            arm: EmbodiedArm::IcubLeftTorso,
            placement: preset_placement(),
            stick,
            tool_range,
            data: GraspDataConfig::standard(tool_range, 11),
            d2_margin_m: 0.08,
            tool_net: embodied_tool_net(),
            ik_net: embodied_ik_net(),
            ik_wide_family: Some(ik_wide_family()),
            approach: ApproachConfig::standard(),
            morphology_family: Some(GraspAxisSequences {
                n_steps: 20,
                weight: 0.1,
                ..GraspAxisSequences::standard()
            }),
            coupled: CoupledConfig::standard(),
            ik_refinement: Some(FineIkConfig::standard()),
            trials: GraspTrialConfig::standard(tool_range, 21),
            sweep: ArmSweepConfig::standard(),
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ExperimentError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ExperimentError> {
        let f = |s: &str| format!("{prefix}.{s}");
        self.placement.validate(&f("placement"))?;
        self.stick
            .validate()
            .map_err(|e| ExperimentError::config(f("stick"), e.to_string()))?;
        let dof = match self.arm {
            EmbodiedArm::IcubLeft => 7,
            EmbodiedArm::IcubLeftTorso => 10,
        };
        self.data.validate(&f("data"), dof)?;
        self.trials.validate(&f("trials"), dof)?;
        self.coupled.validate(&f("coupled"))?;
        for (name, sp) in [("tool_net", &self.tool_net), ("ik_net", &self.ik_net)] {
            sp.validate()
                .map_err(|e| ExperimentError::config(f(name), e.to_string()))?;
        }
        self.approach.validate(&f("approach"))?;
        if let Some(m) = &self.morphology_family {
            m.on(&self.stick)
                .validate(6, 6)
                .map_err(|e| ExperimentError::config(f("morphology_family"), e.to_string()))?;
        }
        if let Some(w) = &self.ik_wide_family {
            w.validate(6, dof)
                .map_err(|e| ExperimentError::config(f("ik_wide_family"), e.to_string()))?;
        }
        if let Some(r) = &self.ik_refinement {
            r.validate(&f("ik_refinement"))?;
        }
        if !(self.d2_margin_m.is_finite() && self.d2_margin_m >= 0.0) {
            return Err(ExperimentError::config(
                f("d2_margin_m"),
                format!("must be finite and >= 0, got {}", self.d2_margin_m),
            ));
        }
        let s = &self.sweep;
        if s.ramp_points < 2 || s.steps_per_point == 0 {
            return Err(ExperimentError::config(
                f("sweep"),
                "needs ramp_points >= 2 and steps_per_point >= 1",
            ));
        }
        Ok(())
    }
}

/// The grasp data of one run, with how they were drawn.
#[derive(Clone, Debug)]
pub struct EmbodiedData {
    /// The arm.
    pub arm: ArmDescription,
    /// D1: the tool ELM's pairs (p, e), grasps the morphology allows and the arm can make.
    pub d1: Vec<GraspSample>,
    /// How D1's draws went.
    pub d1_stats: GraspDataStats,
    /// D2: the IK ELM's pairs (e, q), drawn as D1 on the stick with the widened zone of
    /// indifference ([`EmbodiedConfig::d2_margin_m`]).
    pub d2: Vec<GraspSample>,
    /// How D2's draws went.
    pub d2_stats: GraspDataStats,
}

/// The stick D2 is drawn from: the embodied stick with its zone of indifference widened by
/// [`EmbodiedConfig::d2_margin_m`] on each side (at most to the whole stick).
pub fn d2_stick(cfg: &EmbodiedConfig) -> Stick {
    let mut s = cfg.stick;
    let m = &mut s.morphology;
    m.indifference_half_width_m =
        (m.indifference_half_width_m + cfg.d2_margin_m).min(0.5 * s.length_m);
    s
}

/// Generates the grasp data.
///
/// # Errors
/// A bad config, or a tool out of the arm's reach.
pub fn generate_data(cfg: &EmbodiedConfig) -> Result<EmbodiedData, ExperimentError> {
    cfg.validate("tool_use")?;
    let arm = cfg.arm.description()?;
    let (d1, d1_stats) = tool_use::data::generate(&arm, &cfg.stick, &cfg.placement, &cfg.data)?;
    let (d2, d2_stats) = if cfg.d2_margin_m > 0.0 {
        tool_use::data::generate(&arm, &d2_stick(cfg), &cfg.placement, &cfg.data)?
    } else {
        (d1.clone(), d1_stats.clone())
    };
    Ok(EmbodiedData {
        arm,
        d1,
        d1_stats,
        d2,
        d2_stats,
    })
}

/// Trains the coupled model of network seed `seed`.
///
/// # Errors
/// The training errors.
pub fn train(
    cfg: &EmbodiedConfig,
    data: &EmbodiedData,
    seed: u64,
) -> Result<CoupledModel, ExperimentError> {
    let arm = &data.arm;
    let families = tool_use::coupled::CoupledFamilies::new(
        &cfg.approach,
        arm,
        &cfg.placement,
        cfg.ik_wide_family.as_ref(),
        cfg.morphology_family,
        &cfg.stick,
    )?;
    let tool_net = tool_use::coupled::train_tool_net(
        &cfg.tool_net,
        &families.tool(),
        &data.d1.iter().map(GraspSample::p).collect::<Vec<_>>(),
        &data.d1.iter().map(GraspSample::e_tool).collect::<Vec<_>>(),
        seed,
    )?;
    let hands = data.d2.iter().map(GraspSample::e_root).collect::<Vec<_>>();
    let postures = data.d2.iter().map(|x| x.q.clone()).collect::<Vec<_>>();
    let ik_net =
        tool_use::coupled::train_ik_net(&cfg.ik_net, &families.ik(), &hands, &postures, seed)?;
    let model = CoupledModel::new(tool_net, ik_net, cfg.placement, cfg.coupled, arm)?
        .with_tool_outline(stick_tool::Tool::outline(
            &cfg.stick,
            &stick_tool::ToolConfig::NOMINAL,
        ))
        .with_domain(tool_use::ModelDomain {
            tool: tool_use::pipeline::ToolSpec::Stick(cfg.stick),
            tool_range: cfg.data.tool_range,
            judge: cfg.trials.rule(),
        })?;
    Ok(model.with_trained_fine_ik(cfg.ik_refinement.as_ref(), &hands, &postures, seed)?)
}

/// A set of grasp trials: the numbers and every trial.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspTrials {
    /// Where the robot started.
    pub start: String,
    /// The summary (success rate, errors, the oracle).
    #[serde(flatten)]
    pub summary: GraspTrialSummary,
    /// Every trial.
    pub trials: Vec<GraspTrial>,
}

/// Fig. 9 left on the arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmSweepResult {
    /// e_1 of the ramp going right (m) (the tool ELM's imposed position along the stick).
    pub e1_right_m: Vec<f64>,
    /// The arm's grasp axis (FK) along the stick, d_1 in the nominal tool frame, going right.
    pub arm_d1_right: Vec<f64>,
    /// The tool ELM's d_1 going right.
    pub tool_d1_right: Vec<f64>,
    /// The hand's distance (FK) to the stick going right (m).
    pub arm_error_right_m: Vec<f64>,
    /// e_1 going left (m).
    pub e1_left_m: Vec<f64>,
    /// The arm's d_1 going left.
    pub arm_d1_left: Vec<f64>,
    /// The tool ELM's d_1 going left.
    pub tool_d1_left: Vec<f64>,
    /// The hand's distance to the stick going left (m).
    pub arm_error_left_m: Vec<f64>,
    /// Where the arm's grasp direction flips going right (m), first sweep; `None`: no flip.
    pub switch_right_m: Option<f64>,
    /// Where it flips going left (m), first sweep.
    pub switch_left_m: Option<f64>,
    /// The switches of every sweep (`forward` = going right).
    pub repeats: Vec<Switches>,
    /// Every sweep switched at the same points (within the persistence tolerance).
    pub same_every_sweep: bool,
    /// Both switches lie in the end zones (beyond the range of indifference): a loop of the
    /// paper's kind, in the arm.
    pub open_loop: bool,
    /// Median hand distance to the stick over both sweeps of the first repeat (m).
    pub median_arm_error_m: f64,
    /// The arm's postures at 9 evenly spaced ramp points going right, then left (for the
    /// pictures).
    pub strip_q: Vec<Vec<f64>>,
}

/// Runs Fig. 9 left on the arm: at p = 0 the tool ELM's e_1 is imposed, ramped from the
/// stick's left end to its right end and back while both nets run (Eq. 7-8); the robot starts
/// at rest and the tool ELM at the left end with the thumb the morphology allows there.
///
/// # Errors
/// A kinematics error for a non-finite posture.
pub fn run_sweep(
    cfg: &ArmSweepConfig,
    model: &CoupledModel,
    arm: &ArmDescription,
    stick: &Stick,
) -> Result<ArmSweepResult, ExperimentError> {
    let h = stick.half_length();
    let (lo, hi) = (-h, h);
    // The allowed thumb at the left end: +x for the paper's inward morphology, -x for outward.
    let left_thumb = match stick.morphology.allowed_at(lo) {
        stick_tool::Allowed::TowardLeft => -1.0,
        _ => 1.0,
    };
    let mut cascade = state_prediction::Cascade::new(
        &model.tool_net,
        &model.ik_net,
        &[0.0; 6],
        tool_use::coupled::tool_to_root_map(model.placement),
    )?;
    model.limit_trial(arm, cascade.second_mut())?;
    let n = cfg.ramp_points;
    let mut driven = ArmLoop {
        cascade,
        e: [lo, 0.0, 0.0, left_thumb, 0.0, 0.0],
        q: arm.rest_posture().to_vec(),
        model,
        arm,
        stick,
        strip_at: (0..9).map(|k| k * (n - 1) / 8).collect(),
    };
    let schedule = Schedule {
        settle_steps: cfg.settle_steps,
        ramp_points: n,
        steps_per_point: cfg.steps_per_point,
    };
    schedule.settle(lo, &mut driven);
    let mut sweep = |from: f64, to: f64| -> Result<Trace, ExperimentError> {
        let mut t: Trace = Default::default();
        for r in schedule.sweep(from, to, &mut driven)? {
            t.0.push(r.e1);
            t.1.push(r.arm_d1);
            t.2.push(r.tool_d1);
            t.3.push(r.error_m);
            t.4.extend(r.strip_q);
        }
        Ok(t)
    };
    let mut repeats = Vec::new();
    let mut first: Option<(Trace, Trace)> = None;
    // Going right the arm starts with the left end's thumb and flips away from it.
    let right_from_positive = left_thumb > 0.0;
    for _ in 0..cfg.repeats.max(1) {
        let r = sweep(lo, hi)?;
        let l = sweep(hi, lo)?;
        repeats.push(Switches {
            forward_m: first_crossing(&r.0, &r.1, right_from_positive),
            backward_m: first_crossing(&l.0, &l.1, !right_from_positive),
        });
        first.get_or_insert((r, l));
    }
    let (r, l) = first.expect("one sweep runs");
    let drift = max_drift(&repeats);
    let w = stick.morphology.indifference_half_width_m;
    let sw = repeats[0];
    let mut errors: Vec<f64> = r.3.iter().chain(&l.3).copied().collect();
    errors.sort_by(f64::total_cmp);
    Ok(ArmSweepResult {
        switch_right_m: sw.forward_m,
        switch_left_m: sw.backward_m,
        same_every_sweep: drift.is_some_and(|d| d <= cfg.persistence_tolerance_m),
        open_loop: sw.open_beyond(w),
        median_arm_error_m: tool_use::trials::median(&errors),
        strip_q: r.4.into_iter().chain(l.4).collect(),
        repeats,
        e1_right_m: r.0,
        arm_d1_right: r.1,
        tool_d1_right: r.2,
        arm_error_right_m: r.3,
        e1_left_m: l.0,
        arm_d1_left: l.1,
        tool_d1_left: l.2,
        arm_error_left_m: l.3,
    })
}

/// The sweeps' columns: e_1, the arm's d_1, the tool ELM's d_1, the hand's error, the strip
/// postures.
type Trace = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<Vec<f64>>);

/// What the arm sweep records at one ramp point.
struct ArmReading {
    e1: f64,
    /// The arm's grasp axis (FK) in the nominal tool frame, first component of its direction.
    arm_d1: f64,
    tool_d1: f64,
    /// The arm's grasp error against the stick at the nominal pose (m).
    error_m: f64,
    /// The posture, at the strip's ramp points.
    strip_q: Option<Vec<f64>>,
}

/// The coupled model in the closed loop on the arm, its postures projected into the joint box
/// as the model's config says.
struct ArmLoop<'a, 'b, M: state_prediction::ParamMap> {
    cascade: state_prediction::Cascade<'a, M>,
    e: [f64; 6],
    q: Vec<f64>,
    model: &'b CoupledModel,
    arm: &'b ArmDescription,
    stick: &'b Stick,
    strip_at: Vec<usize>,
}

impl<M: state_prediction::ParamMap> Driven for ArmLoop<'_, '_, M> {
    type Reading = ArmReading;
    fn impose_e1(&mut self, e1: f64) {
        self.cascade.first_mut().impose(0, e1);
    }
    fn step(&mut self) {
        self.cascade.step(&mut self.e, &mut self.q);
        self.model.project_posture(self.arm, &mut self.q);
    }
    fn read(&mut self, i: usize, e1: f64) -> Result<ArmReading, ExperimentError> {
        let (g, _) = self.arm.grasp_of(&self.q)?;
        let g = self.model.placement.grasp_to_tool(&g);
        Ok(ArmReading {
            e1,
            arm_d1: g.axis.x / g.axis.length(),
            tool_d1: self.e[3],
            error_m: stick_tool::Tool::position_error(
                self.stick,
                &stick_tool::ToolConfig::NOMINAL,
                &g,
            ),
            strip_q: self.strip_at.contains(&i).then(|| self.q.clone()),
        })
    }
}

/// One network seed's tool use on the arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EmbodiedSeed {
    /// Grasp trials from the rest posture.
    pub grasp_trials: GraspTrials,
    /// Grasp trials from postures of D2 (drawn uniformly).
    pub grasp_trials_from_d2: GraspTrials,
    /// Fig. 9 left on the arm.
    pub fig9_left_arm: ArmSweepResult,
}

/// Runs the trials and the sweep of one trained model.
///
/// # Errors
/// The errors of the trials and the sweep.
pub fn run_seed(
    cfg: &EmbodiedConfig,
    data: &EmbodiedData,
    model: &CoupledModel,
    seed: u64,
) -> Result<EmbodiedSeed, ExperimentError> {
    let arm = &data.arm;
    let trials_cfg = GraspTrialConfig {
        seed: cfg.trials.seed.wrapping_add(seed),
        ..cfg.trials.clone()
    };
    let run = |name: &str, starts: &StartPostures| -> Result<GraspTrials, ExperimentError> {
        let trials =
            tool_use::trials::run_grasp_trials(model, arm, &cfg.stick, &trials_cfg, starts)?;
        Ok(GraspTrials {
            start: name.to_owned(),
            summary: GraspTrialSummary::of(&trials),
            trials,
        })
    };
    let d2 = StartPostures::OneOf(data.d2.iter().map(|s| s.q.clone()).collect());
    Ok(EmbodiedSeed {
        grasp_trials: run("rest posture", &StartPostures::Rest)?,
        grasp_trials_from_d2: run("random postures of D2", &d2)?,
        fig9_left_arm: run_sweep(&cfg.sweep, model, arm, &cfg.stick)?,
    })
}

/// The pictures of the arm on the embodied stick (drawn from FK by
/// [`crate::plots_arm::draw_scenes`]): one grasp with both solution families (where the data
/// hold one: the same grasp solved from the other family's typical posture), two trials that
/// end with opposite thumb directions, and the arm along Fig. 9 left on the arm.
///
/// # Errors
/// A kinematics error of the solver.
pub fn scenes(
    cfg: &EmbodiedConfig,
    data: &EmbodiedData,
    seed: &EmbodiedSeed,
) -> Result<Vec<crate::plots_arm::Scene>, ExperimentError> {
    use crate::plots_arm::{ArmPose, Scene};
    let arm = &data.arm;
    let names = arm.families().names();
    let stick_of = |outline: &[[f64; 3]]| -> Vec<[DVec3; 2]> {
        match outline {
            [a, b] => vec![[DVec3::from(*a), DVec3::from(*b)]],
            _ => Vec::new(),
        }
    };
    let nominal = {
        let (a, b) = cfg.stick.ends(&stick_tool::ToolConfig::NOMINAL);
        vec![[
            cfg.placement.point_to_root(a),
            cfg.placement.point_to_root(b),
        ]]
    };
    let colors = [(214, 39, 40), (31, 119, 180)];
    let mut out = Vec::new();
    // (a) One grasp, both families: a sample of the rarer family, solved again from the other
    // family's typical posture.
    if arm.families().n_families() == 2 {
        let rare = usize::from(data.d2_stats.kept_by_family[1] < data.d2_stats.kept_by_family[0]);
        let solver = icub_kinematics::SolverConfig {
            max_restarts: 0,
            ..arm.solver_config(&cfg.data.solver)
        };
        for s in data.d2.iter().filter(|s| s.family == rare).take(50) {
            let target = icub_kinematics::IkTarget {
                position: s.position,
                orientation: icub_kinematics::Orientation::Axis {
                    tip_axis: arm.hand().grasp_axis,
                    target: s.axis,
                },
            };
            let other = 1 - rare;
            let sol =
                icub_kinematics::solve(arm.chain(), &target, arm.family_posture(other), &solver)?;
            if sol.converged && arm.family_of(&sol.q)? == Some(other) {
                let ends = cfg.stick.ends(&s.tool_pose);
                out.push(Scene {
                    title: format!(
                        "one grasp, two solutions: `{}` and `{}` (the same hand pose)",
                        names[rare], names[other]
                    ),
                    poses: vec![
                        ArmPose {
                            arm: 0,
                            q: s.q.clone(),
                            label: names[rare].to_owned(),
                            color: colors[0],
                        },
                        ArmPose {
                            arm: 0,
                            q: sol.q,
                            label: names[other].to_owned(),
                            color: colors[1],
                        },
                    ],
                    sticks: vec![[
                        cfg.placement.point_to_root(ends.0),
                        cfg.placement.point_to_root(ends.1),
                    ]],
                    axis_length_m: 0.05,
                });
                break;
            }
        }
    }
    // (b) Two trials from the rest posture that end with opposite thumb directions.
    let trials = &seed.grasp_trials.trials;
    let thumb = |t: &GraspTrial| {
        let d = DVec3::from(t.hand.axis);
        let (a, b) = (DVec3::from(t.stick[0]), DVec3::from(t.stick[1]));
        d.dot(b - a) > 0.0
    };
    let pick = |right: bool| {
        trials
            .iter()
            .filter(|t| t.success && t.stick.len() == 2 && thumb(t) == right)
            .min_by(|a, b| a.position_cm.total_cmp(&b.position_cm))
    };
    if let (Some(r), Some(l)) = (pick(true), pick(false)) {
        out.push(Scene {
            title: "two grasps from the rest posture: thumb toward the right end / the left end"
                .into(),
            poses: vec![
                ArmPose {
                    arm: 0,
                    q: r.q.clone(),
                    label: format!("thumb to the right end ({:.2} cm)", r.position_cm),
                    color: colors[0],
                },
                ArmPose {
                    arm: 0,
                    q: l.q.clone(),
                    label: format!("thumb to the left end ({:.2} cm)", l.position_cm),
                    color: colors[1],
                },
            ],
            sticks: stick_of(&r.stick)
                .into_iter()
                .chain(stick_of(&l.stick))
                .collect(),
            axis_length_m: 0.05,
        });
    }
    // (c) The arm along Fig. 9 left on the arm, going right.
    let strip = &seed.fig9_left_arm.strip_q;
    let n = strip.len() / 2;
    out.push(Scene {
        title: "Fig. 9 left on the arm: postures along the sweep going right".into(),
        poses: strip[..n]
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let f = i as f64 / (n.max(2) - 1) as f64;
                ArmPose {
                    arm: 0,
                    q: q.clone(),
                    label: format!("{:.0}% of the way", 100.0 * f),
                    color: (
                        (31.0 + f * (214.0 - 31.0)) as u8,
                        (119.0 - f * 80.0) as u8,
                        (180.0 - f * 140.0) as u8,
                    ),
                }
            })
            .collect(),
        sticks: nominal,
        axis_length_m: 0.04,
    });
    Ok(out)
}
