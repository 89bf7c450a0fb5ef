//! Fig. 9 left in the arm, for any arm: at p = 0 the tool ELM's e_1 (the hand's position along a
//! stick) is imposed and ramped from one end to the other and back while the tool ELM and the IK
//! ELM run coupled (Eq. 7-8); the arm's grasp axis is read through the ground-truth FK. With the
//! stick's end morphology learned, the arm's grasp direction stays on its sign through the zone
//! of indifference and flips only where the current direction is forbidden: the paper's motor
//! hysteresis, in the arm.
//!
//! One sweep ([`run_arm_sweep`], [`ArmSweepResult`]) serves every caller: the coupled model on
//! its own stick ([`run_model_sweep`], the tool-use pipeline's `sweep`) and the reproduction's
//! tool-level Fig. 9 left through Eq. 7-8 at the paper's nominal stick. Directions are named by
//! where e_1 goes: *right* (toward the stick's +x end, the nominal tool frame's) and *left*.
//! The settle-and-ramp [`Schedule`] and its [`Driven`] loops are also the tool ELM's own Fig. 9
//! left (`hysteresis_experiments::fig9`).

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::{Cascade, Dynamics, ParamMap};
use stick_tool::{Stick, Tool, ToolConfig};

use crate::{ArmDescription, CoupledModel, Placement, ToolUseError};

/// Where one sweep right and back switched. The JSON keys keep the tool ELM's protocol names:
/// `forward_m` is going right, `backward_m` going left.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Switches {
    /// e_1 where d_1 first leaves its starting sign going right (m) (linear interpolation);
    /// `None`: no flip.
    pub forward_m: Option<f64>,
    /// e_1 where d_1 first leaves its starting sign going left (m); `None`: no flip.
    pub backward_m: Option<f64>,
}

impl Switches {
    /// `forward - backward` when both flips happen (m).
    pub fn loop_width_m(&self) -> Option<f64> {
        self.forward_m.zip(self.backward_m).map(|(f, b)| f - b)
    }

    /// Whether the loop is open beyond the range of indifference: a flip each way, going right
    /// beyond `+half_width`, going left beyond `-half_width`.
    pub fn open_beyond(&self, half_width: f64) -> bool {
        matches!((self.forward_m, self.backward_m), (Some(f), Some(b)) if f > half_width && b < -half_width)
    }
}

/// The `n` imposed values of e_1 of one ramp, with their index: evenly spaced from `from` to
/// `to`, both ends included (`n >= 2`, checked by the configs' `validate`).
pub fn ramp(from: f64, to: f64, n: usize) -> impl Iterator<Item = (usize, f64)> {
    (0..n).map(move |i| (i, from + (to - from) * i as f64 / (n - 1).max(1) as f64))
}

/// e_1 where `d1` first leaves the sign it starts with (positive if `from_positive`), linearly
/// interpolated between the two ramp points; `None` if it never does.
pub fn first_crossing(e1: &[f64], d1: &[f64], from_positive: bool) -> Option<f64> {
    let sign_ok = |v: f64| if from_positive { v > 0.0 } else { v < 0.0 };
    (1..d1.len().min(e1.len())).find_map(|i| {
        (sign_ok(d1[i - 1]) && !sign_ok(d1[i])).then(|| {
            let (a, b) = (d1[i - 1], d1[i]);
            let f = if a != b { a / (a - b) } else { 0.0 };
            e1[i - 1] + f * (e1[i] - e1[i - 1])
        })
    })
}

/// The largest change of a switch from the first sweep's to any later one's (m), `None` if a
/// later sweep gains or loses a flip; `Some(0.0)` for no sweeps or one.
///
/// ```
/// use tool_use::arm_sweep::{Switches, max_drift};
/// let s = |f, b| Switches { forward_m: f, backward_m: b };
/// let d = max_drift(&[s(Some(0.4), Some(-0.4)), s(Some(0.41), Some(-0.38))]).unwrap();
/// assert!((d - 0.02).abs() < 1e-12);
/// assert_eq!(max_drift(&[s(Some(0.4), None), s(Some(0.4), Some(-0.4))]), None);
/// ```
pub fn max_drift(repeats: &[Switches]) -> Option<f64> {
    let Some(first) = repeats.first() else {
        return Some(0.0);
    };
    let change = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some((a - b).abs()),
        (None, None) => Some(0.0),
        _ => None,
    };
    repeats.iter().try_fold(0.0_f64, |acc, r| {
        let f = change(first.forward_m, r.forward_m)?;
        let b = change(first.backward_m, r.backward_m)?;
        Some(acc.max(f).max(b))
    })
}

/// The settle-and-ramp schedule every Fig. 9 left sweep follows (on the tool ELM, in the arm):
/// settle with e_1 held at one end, then ramps of evenly spaced points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// Steps with e_1 held at the start before the first ramp.
    pub settle_steps: usize,
    /// Ramp points each way (at least 2, checked by the configs).
    pub ramp_points: usize,
    /// Closed-loop steps per ramp point.
    pub steps_per_point: usize,
}

/// A closed loop a [`Schedule`] drives: e_1 imposed, stepped, and read after each ramp point.
pub trait Driven {
    /// What is recorded at each ramp point.
    type Reading;
    /// Imposes e_1 (m) until the next call.
    fn impose_e1(&mut self, e1: f64);
    /// One closed-loop step.
    fn step(&mut self);
    /// The reading after the steps at ramp point `i`, value `e1`.
    ///
    /// # Errors
    /// Whatever reading the loop's state fails with (e.g. FK of a non-finite posture).
    fn read(&mut self, i: usize, e1: f64) -> Result<Self::Reading, ToolUseError>;
}

impl Schedule {
    /// Holds e_1 at `at` for `settle_steps` steps.
    pub fn settle(&self, at: f64, driven: &mut impl Driven) {
        driven.impose_e1(at);
        for _ in 0..self.settle_steps {
            driven.step();
        }
    }

    /// One ramp from `from` to `to`: at each of the `ramp_points` values e_1 is imposed, the
    /// loop runs `steps_per_point` steps and is read.
    ///
    /// # Errors
    /// The first failed reading.
    pub fn sweep<D: Driven>(
        &self,
        from: f64,
        to: f64,
        driven: &mut D,
    ) -> Result<Vec<D::Reading>, ToolUseError> {
        ramp(from, to, self.ramp_points)
            .map(|(i, e1)| {
                driven.impose_e1(e1);
                for _ in 0..self.steps_per_point {
                    driven.step();
                }
                driven.read(i, e1)
            })
            .collect()
    }
}

/// Fig. 9 left in the arm: the schedule and how the sweeps are judged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSweepConfig {
    /// Steps at the left end before the ramp, from the start posture; 300.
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
    /// The tool-level Fig. 9 left protocol scaled to the embodied stick (field docs).
    pub fn standard() -> Self {
        Self {
            settle_steps: 300,
            ramp_points: 100,
            steps_per_point: 30,
            repeats: 3,
            persistence_tolerance_m: 1e-6,
        }
    }

    /// Its settle-and-ramp schedule.
    pub fn schedule(&self) -> Schedule {
        Schedule {
            settle_steps: self.settle_steps,
            ramp_points: self.ramp_points,
            steps_per_point: self.steps_per_point,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming `<prefix>.<field>`.
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        let field = |f: &str| format!("{prefix}.{f}");
        if self.ramp_points < 2 {
            return Err(ToolUseError::config(
                field("ramp_points"),
                format!("must be at least 2, got {}", self.ramp_points),
            ));
        }
        if self.steps_per_point == 0 {
            return Err(ToolUseError::config(
                field("steps_per_point"),
                "must be at least 1",
            ));
        }
        if self.repeats == 0 {
            return Err(ToolUseError::config(field("repeats"), "must be at least 1"));
        }
        if !(self.persistence_tolerance_m.is_finite() && self.persistence_tolerance_m >= 0.0) {
            return Err(ToolUseError::config(
                field("persistence_tolerance_m"),
                format!(
                    "must be finite and >= 0, got {}",
                    self.persistence_tolerance_m
                ),
            ));
        }
        Ok(())
    }
}

/// What one sweep runs on besides the nets and the arm.
#[derive(Clone, Copy, Debug)]
pub struct ArmSweepSetup<'a> {
    /// The nominal tool frame in the arm's root frame (the tool-to-root map of Eq. 7-8).
    pub placement: Placement,
    /// The stick at p = 0: the hand's error is measured against it, its morphology gives the
    /// thumb the tool ELM starts with at the left end and the zone of indifference a loop must
    /// flip beyond.
    pub stick: &'a Stick,
    /// The ramp's ends (m; [`ArmSweepSetup::on_stick`]: the stick's ends).
    pub e1_range_m: [f64; 2],
    /// The arm's posture at the start (rad, chain order).
    pub start_q: &'a [f64],
    /// Keep the IK state inside the joint limits and project it onto the arm's constraints
    /// after every step, as [`crate::CoupledConfig::clamp_to_limits`] does.
    pub clamp_to_limits: bool,
}

impl<'a> ArmSweepSetup<'a> {
    /// The ramp over the whole `stick`, from `start_q`, at `placement`, clamped.
    pub fn on_stick(placement: Placement, stick: &'a Stick, start_q: &'a [f64]) -> Self {
        let h = stick.half_length();
        Self {
            placement,
            stick,
            e1_range_m: [-h, h],
            start_q,
            clamp_to_limits: true,
        }
    }
}

/// Fig. 9 left in the arm: every ramp point's reading of the first sweep each way, and the
/// switches of every sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmSweepResult {
    /// e_1 of the ramp going right (m) (the tool ELM's imposed position along the stick).
    pub e1_right_m: Vec<f64>,
    /// The arm's unit grasp axis (FK) along the stick, d_1 in the nominal tool frame, going
    /// right.
    pub arm_d1_right: Vec<f64>,
    /// The tool ELM's d_1 going right.
    pub tool_d1_right: Vec<f64>,
    /// The hand's distance (FK) to the stick at p = 0 going right (m).
    pub arm_error_right_m: Vec<f64>,
    /// The hand's distance (FK) from the tool ELM's grasp position going right (m): whether the
    /// arm follows the tool ELM.
    #[serde(default)]
    pub follow_error_right_m: Vec<f64>,
    /// e_1 going left (m).
    pub e1_left_m: Vec<f64>,
    /// The arm's d_1 going left.
    pub arm_d1_left: Vec<f64>,
    /// The tool ELM's d_1 going left.
    pub tool_d1_left: Vec<f64>,
    /// The hand's distance to the stick going left (m).
    pub arm_error_left_m: Vec<f64>,
    /// The hand's distance from the tool ELM's grasp position going left (m).
    #[serde(default)]
    pub follow_error_left_m: Vec<f64>,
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

/// Runs Fig. 9 left in the arm: the tool ELM (6 -> 6) at p = 0 with e_1 imposed, ramped over
/// `setup.e1_range_m` and back `cfg.repeats` times while the IK ELM (6 -> the arm's joints)
/// follows through the tool-to-root map of `setup.placement` (Eq. 7-8); the robot starts at
/// `setup.start_q` and the tool ELM at the left end with the thumb the stick's morphology
/// allows there; the arm's grasp is read through FK after each ramp point.
///
/// # Errors
/// [`ToolUseError::Config`] for a bad `cfg` or range, [`ToolUseError::Input`] for nets of the
/// wrong shape or a start posture that is not one angle per joint, a kinematics error for a
/// non-finite posture.
pub fn run_arm_sweep(
    cfg: &ArmSweepConfig,
    tool_net: &impl Dynamics,
    ik_net: &impl Dynamics,
    arm: &ArmDescription,
    setup: &ArmSweepSetup<'_>,
) -> Result<ArmSweepResult, ToolUseError> {
    cfg.validate("sweep")?;
    let [lo, hi] = setup.e1_range_m;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(ToolUseError::config(
            "sweep.e1_range_m",
            format!("needs finite min < max, got [{lo}, {hi}]"),
        ));
    }
    let shapes = (
        tool_net.n_params(),
        tool_net.n_state(),
        ik_net.n_params(),
        ik_net.n_state(),
    );
    if shapes != (6, 6, 6, arm.dof()) {
        return Err(ToolUseError::Input {
            what: "Fig. 9 left in the arm".into(),
            reason: format!(
                "needs a tool ELM (6 -> 6) and an IK ELM (6 -> {}), got {shapes:?}",
                arm.dof()
            ),
        });
    }
    arm.check_input("the sweep's start posture", setup.start_q)?;
    // The allowed thumb at the left end: +x for the paper's inward morphology, -x for outward.
    let left_thumb = match setup.stick.morphology.allowed_at(lo) {
        stick_tool::Allowed::TowardLeft => -1.0,
        _ => 1.0,
    };
    let mut cascade = Cascade::new(
        tool_net,
        ik_net,
        &[0.0; 6],
        crate::coupled::tool_to_root_map(setup.placement),
    )?;
    if setup.clamp_to_limits {
        crate::coupled::box_trial(arm, cascade.second_mut())?;
    }
    let n = cfg.ramp_points;
    let mut driven = ArmLoop {
        cascade,
        e: [lo, 0.0, 0.0, left_thumb, 0.0, 0.0],
        q: setup.start_q.to_vec(),
        setup,
        arm,
        strip_at: (0..9).map(|k| k * (n - 1) / 8).collect(),
    };
    let schedule = cfg.schedule();
    schedule.settle(lo, &mut driven);
    let mut sweep = |from: f64, to: f64| -> Result<Trace, ToolUseError> {
        let mut t = Trace::default();
        for r in schedule.sweep(from, to, &mut driven)? {
            t.e1.push(r.e1);
            t.arm_d1.push(r.arm_d1);
            t.tool_d1.push(r.tool_d1);
            t.error.push(r.error_m);
            t.follow.push(r.follow_m);
            t.strip.extend(r.strip_q);
        }
        Ok(t)
    };
    let mut repeats = Vec::with_capacity(cfg.repeats);
    let mut first: Option<(Trace, Trace)> = None;
    // Going right the arm starts with the left end's thumb and flips away from it.
    let right_from_positive = left_thumb > 0.0;
    for _ in 0..cfg.repeats {
        let r = sweep(lo, hi)?;
        let l = sweep(hi, lo)?;
        repeats.push(Switches {
            forward_m: first_crossing(&r.e1, &r.arm_d1, right_from_positive),
            backward_m: first_crossing(&l.e1, &l.arm_d1, !right_from_positive),
        });
        first.get_or_insert((r, l));
    }
    let (r, l) =
        first.ok_or_else(|| ToolUseError::config("sweep.repeats", "must be at least 1"))?;
    let drift = max_drift(&repeats);
    let w = setup.stick.morphology.indifference_half_width_m;
    let sw = repeats[0];
    let mut errors: Vec<f64> = r.error.iter().chain(&l.error).copied().collect();
    errors.sort_by(f64::total_cmp);
    Ok(ArmSweepResult {
        switch_right_m: sw.forward_m,
        switch_left_m: sw.backward_m,
        same_every_sweep: drift.is_some_and(|d| d <= cfg.persistence_tolerance_m),
        open_loop: sw.open_beyond(w),
        median_arm_error_m: crate::trials::median(&errors),
        strip_q: r.strip.into_iter().chain(l.strip).collect(),
        repeats,
        e1_right_m: r.e1,
        arm_d1_right: r.arm_d1,
        tool_d1_right: r.tool_d1,
        arm_error_right_m: r.error,
        follow_error_right_m: r.follow,
        e1_left_m: l.e1,
        arm_d1_left: l.arm_d1,
        tool_d1_left: l.tool_d1,
        arm_error_left_m: l.error,
        follow_error_left_m: l.follow,
    })
}

/// [`run_arm_sweep`] of a coupled model on `stick` (its own tool, at p = 0): the ramp over the
/// whole stick, from the arm's rest posture, clamped as the model's config says.
///
/// # Errors
/// As [`run_arm_sweep`].
pub fn run_model_sweep(
    cfg: &ArmSweepConfig,
    model: &CoupledModel,
    arm: &ArmDescription,
    stick: &Stick,
) -> Result<ArmSweepResult, ToolUseError> {
    let setup = ArmSweepSetup {
        clamp_to_limits: model.config.clamp_to_limits,
        ..ArmSweepSetup::on_stick(model.placement, stick, arm.rest_posture())
    };
    run_arm_sweep(cfg, &model.tool_net, &model.ik_net, arm, &setup)
}

/// One sweep's columns.
#[derive(Default)]
struct Trace {
    e1: Vec<f64>,
    arm_d1: Vec<f64>,
    tool_d1: Vec<f64>,
    error: Vec<f64>,
    follow: Vec<f64>,
    strip: Vec<Vec<f64>>,
}

/// What the sweep records at one ramp point.
struct ArmReading {
    e1: f64,
    /// The arm's unit grasp axis (FK) in the nominal tool frame, first component.
    arm_d1: f64,
    tool_d1: f64,
    /// The hand's distance to the stick at p = 0 (m).
    error_m: f64,
    /// The hand's distance from the tool ELM's grasp position (m).
    follow_m: f64,
    /// The posture, at the strip's ramp points.
    strip_q: Option<Vec<f64>>,
}

/// The two nets in the closed loop on the arm.
struct ArmLoop<'a, 'b, M: ParamMap> {
    cascade: Cascade<'a, M>,
    e: [f64; 6],
    q: Vec<f64>,
    setup: &'b ArmSweepSetup<'b>,
    arm: &'b ArmDescription,
    strip_at: Vec<usize>,
}

impl<M: ParamMap> Driven for ArmLoop<'_, '_, M> {
    type Reading = ArmReading;
    fn impose_e1(&mut self, e1: f64) {
        self.cascade.first_mut().impose(0, e1);
    }
    fn step(&mut self) {
        self.cascade.step(&mut self.e, &mut self.q);
        if self.setup.clamp_to_limits {
            crate::coupled::project_onto_constraints(self.arm, &mut self.q);
        }
    }
    fn read(&mut self, i: usize, e1: f64) -> Result<ArmReading, ToolUseError> {
        let (g, _) = self.arm.grasp_of(&self.q)?;
        let g = self.setup.placement.grasp_to_tool(&g);
        let e = &self.e;
        Ok(ArmReading {
            e1,
            arm_d1: g.axis.x / g.axis.length(),
            tool_d1: e[3],
            error_m: self.setup.stick.position_error(&ToolConfig::NOMINAL, &g),
            follow_m: g.position.distance(DVec3::new(e[0], e[1], e[2])),
            strip_q: self.strip_at.contains(&i).then(|| self.q.clone()),
        })
    }
}
