//! The library side of the `grasp` command (`src/bin/grasp.rs`, `docs/grasp.md`): a model
//! file served ([`ServedModel`]), one JSON request in, JSON lines out ([`ServedModel::respond`]):
//! the trajectory's steps if asked, then the answer with its verdict, or one error line
//! ([`error_line`]). Every answer is judged through FK against the model's tool by the trials'
//! own rule ([`crate::trials::judge_posture`], [`SuccessRule::accepts`],
//! [`crate::bimanual::bimanual_success`]).

use std::path::Path;

use serde::{Deserialize, Serialize};
use state_prediction::RefineReport;
use stick_tool::{Hand, ToolConfig};

use crate::bimanual::{BimanualArms, BimanualModel, bimanual_success, separation_of};
use crate::domain::{RangeCheck, RangeExcess, check_tool_pose};
use crate::trials::{HandOnTool, SuccessRule, judge_posture};
use crate::{ArmDescription, CoupledModel, ToolUseError};

/// A model file ready to answer: one arm or both, with the arms its file names.
#[derive(Clone, Debug)]
pub enum ServedModel {
    /// A one-arm [`CoupledModel`] (format [`crate::coupled::FORMAT`]).
    OneArm {
        /// The arm: the file's `arm_description` (an arm file and its URDF), else the preset the
        /// file names ([`ArmDescription::preset`]).
        arm: Box<ArmDescription>,
        /// The model.
        model: Box<CoupledModel>,
    },
    /// A [`BimanualModel`] (format [`crate::bimanual::FORMAT`]).
    Bimanual {
        /// The arms the file names.
        arms: Box<BimanualArms>,
        /// The model.
        model: Box<BimanualModel>,
    },
}

/// How requests are answered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServeOptions {
    /// Refuse a tool pose outside the trained range (it is otherwise answered, the range's
    /// excess said in the verdict).
    pub strict: bool,
    /// Emit one line per step of Eq. 7-8 and of the fine IK stage before the answer.
    pub trajectory: bool,
}

/// One request: `{"tool_pose": [s1, s2, s3, theta1, theta2, theta3], "q0": [..]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Request {
    /// The tool pose p (m, rad) relative to the model's nominal tool frame.
    pub tool_pose: Vec<f64>,
    /// The robot's current posture (rad, chain order; both arms left first for a bimanual
    /// model); absent: the rest posture.
    #[serde(default)]
    pub q0: Option<Vec<f64>>,
}

/// What a line of output is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineKind {
    /// One step of the trajectory (`--trajectory`).
    Step,
    /// The answer to a request.
    Answer,
    /// A refused request.
    Error,
}

/// One hand judged through FK against the model's tool (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandVerdict {
    /// Within the judge's tolerances ([`SuccessRule::accepts`]).
    pub within_tolerances: bool,
    /// Distance from the hand (FK) to the placed tool (m).
    pub position_error_m: f64,
    /// Angle between the hand's grasp axis (FK) and the tool's axis there (rad).
    pub axis_error_rad: f64,
    /// The tool's thumb morphology allows the hand's thumb direction there.
    pub thumb_allowed: bool,
    /// The posture's solution family (`None`: on the boundary).
    pub family: Option<usize>,
}

impl HandVerdict {
    fn of(rule: &SuccessRule, hand: &HandOnTool) -> Self {
        Self {
            within_tolerances: rule.accepts(hand),
            position_error_m: hand.position_cm / 100.0,
            axis_error_rad: hand.axis_deg.to_radians(),
            thumb_allowed: hand.thumb_allowed,
            family: hand.family,
        }
    }
}

/// The verdict on a one-arm answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The trials' rule: the hand within the tolerances (the thumb reported apart).
    pub success: bool,
    /// The hand, judged.
    #[serde(flatten)]
    pub hand: HandVerdict,
    /// The tool pose lies inside the trained range.
    pub in_trained_range: bool,
    /// The components of the tool pose outside it.
    pub outside_range: Vec<RangeExcess>,
    /// The judge's tolerances (the model file's).
    pub rule: SuccessRule,
}

/// The verdict on a bimanual answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualVerdict {
    /// The bimanual trials' rule: both hands within the tolerances with their thumbs allowed,
    /// and separated.
    pub success: bool,
    /// The left hand, judged.
    pub left: HandVerdict,
    /// The right hand, judged.
    pub right: HandVerdict,
    /// Distance from the left hand to the right one along the placed stick (m, positive when
    /// the left hand is on the left).
    pub separation_m: f64,
    /// The tool's minimum separation (m).
    pub min_separation_m: f64,
    /// `separation_m >= min_separation_m`.
    pub separated: bool,
    /// The tool pose lies inside the trained range.
    pub in_trained_range: bool,
    /// The components of the tool pose outside it.
    pub outside_range: Vec<RangeExcess>,
    /// The judge's tolerances.
    pub rule: SuccessRule,
}

/// A one-arm answer (root frame, SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Answer {
    /// Always [`LineKind::Answer`].
    pub kind: LineKind,
    /// The request's line number (from 1).
    pub line: usize,
    /// The joint angles (rad, chain order).
    pub q: Vec<f64>,
    /// The hand position FK(q) (m).
    pub position: [f64; 3],
    /// The unit grasp axis FK(q).
    pub axis: [f64; 3],
    /// The placed tool's outline (a stick's two ends) (m).
    pub stick: Vec<[f64; 3]>,
    /// Steps of Eq. 7-8.
    pub steps: usize,
    /// Both nets' steps fell below the tolerance (a converged run may still miss the tool:
    /// `success` says whether it holds it).
    pub converged: bool,
    /// What the fine IK stage did, if the model has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine_ik: Option<RefineReport>,
    /// The verdict's `success`; `None` (null) when the model file records no domain.
    pub success: Option<bool>,
    /// The verdict; `None` (null) when the model file records no domain (format 1 or 2).
    pub verdict: Option<Verdict>,
}

/// One hand of a bimanual answer, through FK.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandPose {
    /// Hand position (m).
    pub position: [f64; 3],
    /// Unit grasp axis.
    pub axis: [f64; 3],
}

/// A bimanual answer (root frame, SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BimanualAnswer {
    /// Always [`LineKind::Answer`].
    pub kind: LineKind,
    /// The request's line number.
    pub line: usize,
    /// Both arms' joint angles, left first (rad).
    pub q: Vec<f64>,
    /// The left hand.
    pub left: HandPose,
    /// The right hand.
    pub right: HandPose,
    /// Distance from the left hand to the right one along the placed stick's outline (m).
    pub separation_m: f64,
    /// The placed stick's ends (m).
    pub stick: Vec<[f64; 3]>,
    /// Steps of Eq. 7-8.
    pub steps: usize,
    /// All three nets converged.
    pub converged: bool,
    /// The verdict's `success`; null without a domain.
    pub success: Option<bool>,
    /// The verdict; null when the file records no domain (format 1).
    pub verdict: Option<BimanualVerdict>,
}

/// One step of the trajectory (`--trajectory`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepLine {
    /// Always [`LineKind::Step`].
    pub kind: LineKind,
    /// The request's line number.
    pub line: usize,
    /// `coupled` (Eq. 7-8) or `fine` (the fine IK stage).
    pub stage: crate::coupled::GraspStage,
    /// The step within its stage, from 1.
    pub step: usize,
    /// The joint angles after it (rad; both arms left first for a bimanual model).
    pub q: Vec<f64>,
    /// The tool ELM's state after it (its grasp, nominal tool frame: position m, unit axis;
    /// 12 numbers for both hands).
    pub grasp_tool: Vec<f64>,
}

/// A refused request.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorLine {
    /// Always [`LineKind::Error`].
    pub kind: LineKind,
    /// The request's line number.
    pub line: usize,
    /// The offending field (`q0[3]`, `tool_pose[1]`, `request`), if one is to blame.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// The field a request error names: an input's `what` or a config's field.
pub fn field_of(e: &ToolUseError) -> Option<&str> {
    match e {
        ToolUseError::Input { what, .. } => Some(what),
        ToolUseError::Config { field, .. } => Some(field),
        _ => None,
    }
}

/// The error line of request `line` refused with `e` (JSON, no newline).
pub fn error_line(line: usize, e: &ToolUseError) -> String {
    let out = ErrorLine {
        kind: LineKind::Error,
        line,
        field: field_of(e).map(str::to_owned),
        message: e.to_string(),
    };
    // Only strings and integers: serialisation cannot fail.
    serde_json::to_string(&out).unwrap_or_default()
}

/// Parses one request line.
///
/// # Errors
/// [`ToolUseError::Input`] naming the field serde stopped at (`request` for the line as a
/// whole: not JSON, an unknown key).
pub fn parse_request(text: &str) -> Result<Request, ToolUseError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let req: Request = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { "request".into() } else { path };
        ToolUseError::input(field, e.into_inner().to_string())
    })?;
    de.end()
        .map_err(|e| ToolUseError::input("request", e.to_string()))?;
    Ok(req)
}

/// Checks a posture given as input against `arm`: its length, finite entries and the joint
/// limits, naming the entry (`{what}[i]`, at index `offset + i` of the whole vector). The
/// arm's linear constraints are not checked: the first step projects onto them.
///
/// # Errors
/// [`ToolUseError::Input`] naming `{what}` (length) or `{what}[i]`.
pub fn check_posture_input(
    arm: &ArmDescription,
    what: &str,
    q: &[f64],
    offset: usize,
) -> Result<(), ToolUseError> {
    for (j, (v, l)) in q.iter().zip(arm.limits()).enumerate() {
        let field = format!("{what}[{}]", offset + j);
        if !v.is_finite() {
            return Err(ToolUseError::input(field, format!("{v} is not finite")));
        }
        // The same 1e-9 rad as the arm's own posture check.
        if *v < l.lower - 1e-9 || *v > l.upper + 1e-9 {
            return Err(ToolUseError::input(
                field,
                format!("{v} rad outside the limits [{}, {}]", l.lower, l.upper),
            ));
        }
    }
    Ok(())
}

fn check_length(what: &str, q: &[f64], n: usize) -> Result<(), ToolUseError> {
    if q.len() != n {
        return Err(ToolUseError::input(
            what,
            format!("expected {n} joint angles (rad), found {}", q.len()),
        ));
    }
    Ok(())
}

/// The range check of `pose`, refused under `strict` when outside.
fn range_of(
    pose: &[f64],
    range: Option<&stick_tool::ToolConfigRange>,
    strict: bool,
) -> Result<RangeCheck, ToolUseError> {
    let check = check_tool_pose(pose, range)?;
    if strict && let Some(x) = check.outside.first() {
        // Components 0-2 are the translation (m), 3-5 the angles (rad).
        let unit = if x.field.as_str() < "tool_pose[3]" {
            "m"
        } else {
            "rad"
        };
        return Err(ToolUseError::input(
            x.field.clone(),
            format!(
                "{} {unit} outside the trained range [-{}, {}] (refused under --strict)",
                x.value, x.limit, x.limit
            ),
        ));
    }
    Ok(check)
}

fn to_json<T: Serialize>(v: &T) -> Result<String, ToolUseError> {
    serde_json::to_string(v).map_err(|e| ToolUseError::input("answer", e.to_string()))
}

impl ServedModel {
    /// Reads a model file of either kind, with the arms it names.
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] naming `path` for an unreadable or malformed file, a
    /// foreign format, an unknown arm.
    pub fn load(path: &Path) -> Result<Self, ToolUseError> {
        crate::coupled::read_model(path, Self::from_json)
    }

    /// Parses a model file of either kind.
    ///
    /// # Errors
    /// As [`ServedModel::load`] (the path in the error is empty).
    pub fn from_json(text: &str) -> Result<Self, ToolUseError> {
        let fail = |reason: String| ToolUseError::ModelFile {
            path: Default::default(),
            reason,
        };
        #[derive(Deserialize)]
        struct Head {
            format: Option<String>,
            arm: Option<String>,
            arms: Option<[String; 2]>,
            arm_description: Option<crate::ArmSource>,
            arm_descriptions: Option<[crate::ArmSource; 2]>,
        }
        let head: Head =
            serde_json::from_str(text).map_err(|e| fail(format!("not a model file: {e}")))?;
        let preset = |name: &str| ArmDescription::preset(name).map_err(|e| fail(e.to_string()));
        let arm_description = head.arm_description;
        let arm_descriptions = head.arm_descriptions;
        // An arm from the file's description, which must be the arm it names.
        let described = |source: crate::ArmSource, name: &str, key: &str| {
            let built = source.build().map_err(|e| fail(format!("{key}: {e}")))?;
            if built.name() != name {
                return Err(fail(format!(
                    "{key} describes `{}`, the file's arm is `{name}`",
                    built.name()
                )));
            }
            Ok(built)
        };
        match (head.format.as_deref(), head.arm, head.arms) {
            (Some(crate::bimanual::FORMAT), _, Some([left, right])) => {
                let arms = match arm_descriptions {
                    Some([l, r]) => BimanualArms {
                        left: described(l, &left, "arm_descriptions[0]")?,
                        right: described(r, &right, "arm_descriptions[1]")?,
                    },
                    None => BimanualArms {
                        left: preset(&left)?,
                        right: preset(&right)?,
                    },
                };
                let model = BimanualModel::from_json(&arms, text)?;
                Ok(Self::Bimanual {
                    arms: Box::new(arms),
                    model: Box::new(model),
                })
            }
            (Some(crate::coupled::FORMAT), Some(arm), _) => {
                // The arm's own description where the file holds one (an arm file's), else the
                // preset of that name.
                let arm = match arm_description {
                    Some(source) => described(source, &arm, "arm_description")?,
                    None => preset(&arm)?,
                };
                let model = CoupledModel::from_json(&arm, text)?;
                Ok(Self::OneArm {
                    arm: Box::new(arm),
                    model: Box::new(model),
                })
            }
            (format, _, _) => Err(fail(format!(
                "not a model file: format {format:?}, expected `{}` with an `arm` or `{}` with \
                 `arms`",
                crate::coupled::FORMAT,
                crate::bimanual::FORMAT
            ))),
        }
    }

    /// Whether the file records the model's domain (tool, trained range, judge), so that
    /// answers carry a verdict.
    pub fn domain_known(&self) -> bool {
        match self {
            Self::OneArm { model, .. } => model.domain.is_some(),
            Self::Bimanual { model, .. } => model.domain.is_some(),
        }
    }

    /// Answers request line `line` (numbered from 1) with text `text`: under
    /// `opts.trajectory` one [`StepLine`] per step, then the [`Answer`] (or
    /// [`BimanualAnswer`]), each handed to `emit` as one JSON text without newline.
    ///
    /// # Errors
    /// [`ToolUseError::Input`] naming the field for a malformed request, a `q0` of the wrong
    /// length, non-finite or outside the joint limits, a non-finite or absurd tool pose
    /// ([`check_tool_pose`]), a tool pose outside the trained range under `opts.strict`, or a
    /// run that diverged; nothing but steps is emitted then.
    pub fn respond(
        &self,
        line: usize,
        text: &str,
        opts: &ServeOptions,
        emit: &mut dyn FnMut(String),
    ) -> Result<(), ToolUseError> {
        let req = parse_request(text)?;
        match self {
            Self::OneArm { arm, model } => {
                let answer = one_arm(arm, model, line, &req, opts, emit)?;
                emit(to_json(&answer)?);
            }
            Self::Bimanual { arms, model } => {
                let answer = bimanual(arms, model, line, &req, opts, emit)?;
                emit(to_json(&answer)?);
            }
        }
        Ok(())
    }
}

/// The answer of a one-arm model to `req`, its steps handed to `emit` under `opts.trajectory`.
///
/// # Errors
/// As [`ServedModel::respond`].
pub fn one_arm(
    arm: &ArmDescription,
    model: &CoupledModel,
    line: usize,
    req: &Request,
    opts: &ServeOptions,
    emit: &mut dyn FnMut(String),
) -> Result<Answer, ToolUseError> {
    let domain = model.domain.as_ref();
    let range = range_of(&req.tool_pose, domain.map(|d| &d.tool_range), opts.strict)?;
    // A wide joint's angle is the same posture a turn away: taken into its one-turn window
    // (`arm_file::one_turn_limits`) before the limits are checked.
    let wrapped;
    let q0 = match &req.q0 {
        Some(q) => {
            check_length("q0", q, arm.dof())?;
            wrapped = crate::arm_file::wrap_into(q, arm.limits(), arm.chain().joint_kinds());
            check_posture_input(arm, "q0", &wrapped, 0)?;
            wrapped.as_slice()
        }
        None => arm.rest_posture(),
    };
    let outcome = if opts.trajectory {
        model.grasp_observed(arm, &req.tool_pose, q0, |s| {
            let step = StepLine {
                kind: LineKind::Step,
                line,
                stage: s.stage,
                step: s.step,
                q: s.q.to_vec(),
                grasp_tool: s.e.to_vec(),
            };
            if let Ok(text) = serde_json::to_string(&step) {
                emit(text);
            }
        })?
    } else {
        model.grasp(arm, &req.tool_pose, q0)?
    };
    if outcome.diverged || outcome.q.iter().any(|v| !v.is_finite()) {
        return Err(ToolUseError::input(
            "model",
            "the coupled model diverged (a non-finite state): no posture to send",
        ));
    }
    let p = ToolConfig::from_slice(&req.tool_pose)?;
    let (hand, _) = arm.grasp_of(&outcome.q)?;
    let verdict = match domain {
        Some(d) => {
            let judged = judge_posture(arm, &model.placement, &d.tool, &p, &outcome.q)?;
            let hand = HandVerdict::of(&d.judge, &judged);
            Some(Verdict {
                success: hand.within_tolerances,
                hand,
                in_trained_range: range.inside,
                outside_range: range.outside,
                rule: d.judge,
            })
        }
        None => None,
    };
    Ok(Answer {
        kind: LineKind::Answer,
        line,
        position: hand.position.to_array(),
        axis: hand.axis.normalize().to_array(),
        stick: model
            .placed_outline(&p)
            .iter()
            .map(|v| v.to_array())
            .collect(),
        q: outcome.q,
        steps: outcome.steps,
        converged: outcome.converged,
        fine_ik: outcome.refinement,
        success: verdict.as_ref().map(|v| v.success),
        verdict,
    })
}

/// The answer of a bimanual model to `req`.
///
/// # Errors
/// As [`ServedModel::respond`].
pub fn bimanual(
    arms: &BimanualArms,
    model: &BimanualModel,
    line: usize,
    req: &Request,
    opts: &ServeOptions,
    emit: &mut dyn FnMut(String),
) -> Result<BimanualAnswer, ToolUseError> {
    let domain = model.domain.as_ref();
    let range = range_of(&req.tool_pose, domain.map(|d| &d.tool_range), opts.strict)?;
    let rest = arms.rest_posture();
    let q0 = match &req.q0 {
        Some(q) => {
            check_length("q0", q, arms.dof())?;
            check_posture_input(&arms.left, "q0", arms.part(Hand::Left, q), 0)?;
            check_posture_input(
                &arms.right,
                "q0",
                arms.part(Hand::Right, q),
                arms.left.dof(),
            )?;
            q.as_slice()
        }
        None => rest.as_slice(),
    };
    let outcome = if opts.trajectory {
        model.grasp_observed(arms, &req.tool_pose, q0, |s| {
            let step = StepLine {
                kind: LineKind::Step,
                line,
                stage: crate::coupled::GraspStage::Coupled,
                step: s.step,
                q: [s.left, s.right].concat(),
                grasp_tool: s.e.to_vec(),
            };
            if let Ok(text) = serde_json::to_string(&step) {
                emit(text);
            }
        })?
    } else {
        model.grasp(arms, &req.tool_pose, q0)?
    };
    if outcome.diverged || outcome.q.iter().any(|v| !v.is_finite()) {
        return Err(ToolUseError::input(
            "model",
            "the bimanual model diverged (a non-finite state): no posture to send",
        ));
    }
    let p = ToolConfig::from_slice(&req.tool_pose)?;
    let pose_of = |h: Hand| -> Result<HandPose, ToolUseError> {
        let (g, _) = arms.arm(h).grasp_of(arms.part(h, &outcome.q))?;
        Ok(HandPose {
            position: g.position.to_array(),
            axis: g.axis.normalize().to_array(),
        })
    };
    let (left, right) = (pose_of(Hand::Left)?, pose_of(Hand::Right)?);
    let stick = model.placed_outline(&p);
    let separation_m = match stick.as_slice() {
        [a, b] => (glam::DVec3::from(right.position) - glam::DVec3::from(left.position))
            .dot((*b - *a).normalize()),
        _ => f64::NAN,
    };
    let verdict = match domain {
        Some(d) => {
            let judge = |h: Hand| {
                judge_posture(
                    arms.arm(h),
                    &model.placement,
                    &d.tool.hand(h),
                    &p,
                    arms.part(h, &outcome.q),
                )
            };
            let (jl, jr) = (judge(Hand::Left)?, judge(Hand::Right)?);
            let separation = separation_of(&model.placement, &d.tool, &p, &jl, &jr);
            let separated = separation >= d.tool.min_separation_m;
            Some(BimanualVerdict {
                success: bimanual_success(&d.judge, &jl, &jr, separated),
                left: HandVerdict::of(&d.judge, &jl),
                right: HandVerdict::of(&d.judge, &jr),
                separation_m: separation,
                min_separation_m: d.tool.min_separation_m,
                separated,
                in_trained_range: range.inside,
                outside_range: range.outside,
                rule: d.judge,
            })
        }
        None => None,
    };
    Ok(BimanualAnswer {
        kind: LineKind::Answer,
        line,
        q: outcome.q,
        left,
        right,
        separation_m,
        stick: stick.iter().map(|v| v.to_array()).collect(),
        steps: outcome.steps,
        converged: outcome.converged,
        success: verdict.as_ref().map(|v| v.success),
        verdict,
    })
}
