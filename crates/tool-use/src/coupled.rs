//! The coupled model T(p) = F^-1(C(p)) (paper Eq. 6), iterated as Eq. 7-8: the tool ELM's
//! state e (a grasp in the nominal tool frame) and the IK ELM's state q (joint angles), the IK
//! ELM parametrised at every step by e mapped to the root frame by the [`Placement`].

use std::path::Path;

use faer::Mat;
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use state_prediction::{
    Cascade, DynamicElm, RefineReport, Refinement, SequenceFamily, SpConfig, train_families,
};
use stick_tool::{Grasp, ToolConfig};

use crate::domain::ModelDomain;
use crate::error::finite_vec;
use crate::pipeline::ToolSpec;
use crate::{ArmDescription, Placement, ToolUseError};

/// The largest `max_steps` a model's config may have: 100 000 (a model file that asks for more
/// would keep a served grasp running for minutes).
pub const MAX_STEPS_LIMIT: usize = 100_000;

/// How the coupled model is iterated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "CoupledConfig::standard", deny_unknown_fields)]
pub struct CoupledConfig {
    /// At most this many steps of Eq. 7-8; 2000.
    pub max_steps: usize,
    /// Converged when, in one step, both state changes ||e^(k+1) - e^k|| (m and unit axis)
    /// and ||q^(k+1) - q^k|| (rad) are below this; 1e-6.
    pub tolerance: f64,
    /// Keep the IK ELM's state inside the arm's joint limits (a box after every step) and its
    /// linear constraints (a projection after every step); true.
    pub clamp_to_limits: bool,
}

impl CoupledConfig {
    /// 2000 steps, tolerance 1e-6, joints clamped to their limits.
    pub fn standard() -> Self {
        Self {
            max_steps: 2000,
            tolerance: 1e-6,
            clamp_to_limits: true,
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        if !(1..=MAX_STEPS_LIMIT).contains(&self.max_steps) {
            return Err(ToolUseError::config(
                format!("{prefix}.max_steps"),
                format!(
                    "must be at least 1 and at most {MAX_STEPS_LIMIT}, got {}",
                    self.max_steps
                ),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(ToolUseError::config(
                format!("{prefix}.tolerance"),
                format!("must be finite and > 0, got {}", self.tolerance),
            ));
        }
        Ok(())
    }
}

/// What one call of [`CoupledModel::grasp`] returns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspOutcome {
    /// The tool ELM's final state: the grasp it selected, in the nominal tool frame.
    pub grasp_tool: Grasp,
    /// The same grasp in the root frame (the IK ELM's last parameters).
    pub grasp_root: Grasp,
    /// The IK ELM's final state: the joint angles (rad), chain order.
    pub q: Vec<f64>,
    /// Steps taken.
    pub steps: usize,
    /// Both nets' state changes fell below the tolerance in the same step.
    pub converged: bool,
    /// The last state change of the tool ELM.
    pub tool_step_norm: f64,
    /// The last state change of the IK ELM.
    pub ik_step_norm: f64,
    /// A state became non-finite (the run stopped; `q` is then the last finite state's
    /// successor and must not be sent to a robot).
    pub diverged: bool,
    /// What the fine IK stage did after Eq. 7-8 (`q` is its result), if the model has one
    /// ([`CoupledModel::fine_ik`]) and the run did not diverge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinement: Option<RefineReport>,
}

/// The two nets of Eq. 7-8 and the placement between them.
#[derive(Clone, Debug)]
pub struct CoupledModel {
    /// The tool ELM: parameters p (6), state e = (position, grasp axis) (6), nominal tool frame.
    pub tool_net: DynamicElm,
    /// The IK ELM: parameters e in the root frame (6), state q (the arm's joints).
    pub ik_net: DynamicElm,
    /// The nominal tool frame in the root frame.
    pub placement: Placement,
    /// How the model is iterated.
    pub config: CoupledConfig,
    /// The tool's outline at p = 0 in the nominal tool frame ([`stick_tool::Tool::outline`],
    /// e.g. a stick's two ends), kept with the model so that a user of a model file can place
    /// the tool ([`CoupledModel::placed_outline`]); empty if unknown.
    pub tool_outline: Vec<DVec3>,
    /// A fine IK stage run after Eq. 7-8 end, unless the run diverged ([`FineIk`]); `None`:
    /// the IK ELM's posture is the answer. [`CoupledModel::with_fine_ik`] checks it.
    pub fine_ik: Option<FineIk>,
    /// What the model was trained for (tool, tool-pose range, the judge's tolerances), from
    /// which every answer of the `grasp` command is judged; `None` for a model built without
    /// it or read from a file of format version 1 or 2 ([`CoupledModel::with_domain`]).
    pub domain: Option<ModelDomain<ToolSpec>>,
}

/// Which part of [`CoupledModel::grasp_observed`] a step belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspStage {
    /// A step of Eq. 7-8 (tool ELM and IK ELM together).
    Coupled,
    /// A step of the fine IK stage ([`FineIk`]); the tool ELM's state is its final one.
    Fine,
}

/// One step of a grasp as [`CoupledModel::grasp_observed`] reports it.
#[derive(Clone, Copy, Debug)]
pub struct GraspStep<'a> {
    /// The stage.
    pub stage: GraspStage,
    /// The step's number within its stage, from 1.
    pub step: usize,
    /// The tool ELM's state after the step: the grasp (position m, unit axis), nominal tool
    /// frame.
    pub e: &'a [f64],
    /// The joint angles after the step (rad, chain order; boxed and projected as the model
    /// does). A fine step the trust radius discards is followed by the answer's `q`, the
    /// posture before the fine stage.
    pub q: &'a [f64],
}

/// How a coupled model's fine IK stage is trained and run ([`FineIk`]; beyond the paper).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default = "FineIkConfig::standard", deny_unknown_fields)]
pub struct FineIkConfig {
    /// The fine IK ELM's state prediction, with none of the IK ELM's extra families (the
    /// preset: the paper's local sequences, S = 7, K = 5, Sigma = 0.001 I, W_in U(-0.2, 0.2),
    /// dt = 1, R = 800, the arms' IK ELM's R).
    pub net: SpConfig,
    /// The fine run: at most 20 steps, to a step below 1e-6 rad, kept within 0.2 rad of the IK
    /// ELM's posture (the median fine run moves 0.03 rad; 1 rad, the reproduction's radius,
    /// let a few runs move a hand off the tool, `docs/REPRODUCTION.md`).
    pub run: Refinement,
}

impl FineIkConfig {
    /// The values of the field docs (the reproduction's fine stage, `docs/REPRODUCTION.md`,
    /// with one net of the arms' R).
    pub fn standard() -> Self {
        let mut net = SpConfig::paper().with_dt(1.0);
        net.elm = net.elm.with_n_hidden(800);
        Self {
            net,
            run: Refinement {
                max_steps: 20,
                tolerance: 1e-6,
                trust_radius: 0.2,
            },
        }
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        self.net
            .validate()
            .map_err(|e| ToolUseError::config(format!("{prefix}.net"), e.to_string()))?;
        self.run
            .validate()
            .map_err(|e| ToolUseError::config(format!("{prefix}.run"), e.to_string()))
    }
}

/// A coupled model's fine IK stage (beyond the paper): a second IK ELM, trained on the same
/// (e, q) pairs by the paper's local sequences alone, settles from where Eq. 7-8 left the
/// posture, with the tool ELM's final grasp as its parameters
/// ([`state_prediction::Refinement::refine_with`]). The IK ELM's wide and approach sequences give it the
/// basins a run from the rest posture needs but cost accuracy (its fixpoints lie about 0.2 cm
/// from the targets); the fine net's fixpoints lie within about 0.05 cm, and its trust radius
/// keeps it from choosing another basin. Where the model clamps, the joint box and the arm's
/// linear constraints hold after every fine step as after every step of Eq. 7-8.
#[derive(Clone, Debug)]
pub struct FineIk {
    /// The fine IK ELM: parameters e in the root frame (6), state q.
    pub net: DynamicElm,
    /// How it settles.
    pub run: Refinement,
}

/// The ChaCha8 stream of a network seed that draws the tool ELM.
pub const TOOL_NET_STREAM: u64 = 1;
/// The ChaCha8 stream of a network seed that draws the IK ELM.
pub const IK_NET_STREAM: u64 = 2;
/// The ChaCha8 stream of a network seed that draws the fine IK ELM ([`FineIk`]). The
/// bimanual model draws its IK ELMs from `IK_NET_STREAM + hand` (2 and 3), so the fine
/// stream lies apart from those.
pub const FINE_IK_NET_STREAM: u64 = 30;

/// The generator of one purpose (`stream`) of one seed.
pub fn rng_for(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

/// The tool ELM's base preset: the paper's S = 7, K = 5, Sigma = 0.001 I (Sect. 2.2), dt = 1
/// (the increments replayed), the grasp axis (state 3..6) renormalised in every training point
/// as the closed loop keeps it, R = 1000, alpha = 1e-6, W_in ~ U(-0.2, 0.2)
/// (`docs/REPRODUCTION.md`, "The sweep"). The tool ELMs on the arms build on it; the
/// reproduction's Fig. 7 tool ELM adds W_in 0.06 on the pose inputs and two extra families
/// (`hysteresis_experiments::config::tool_net_preset`).
pub fn tool_net_preset() -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0).with_unit_block(3..6);
    sp.elm = sp.elm.with_input_weight_scale(0.2);
    sp
}

/// The IK ELM's preset (the reproduction's Table 1 IK ELM): the paper's 7 local sequences plus
/// 3 wide ones (variance 0.3 rad^2 per joint) so that runs from a family's typical posture fall
/// into the sample's basin, dt = 1, R = 1000, alpha = 1e-6.
pub fn ik_net_preset() -> SpConfig {
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.n_sequences = 10;
    sp.perturbation.wide = Some(state_prediction::WideMixture {
        n_sequences: 3,
        variance: state_prediction::Variance::Isotropic(0.3),
    });
    sp
}

/// Rows of equal length as a matrix.
///
/// # Errors
/// [`ToolUseError::Input`] for ragged rows or no rows.
pub fn matrix(what: &str, rows: &[Vec<f64>]) -> Result<Mat<f64>, ToolUseError> {
    let n = rows.first().map_or(0, Vec::len);
    if rows.is_empty() || n == 0 {
        return Err(ToolUseError::input(what, "no data"));
    }
    if let Some(i) = rows.iter().position(|r| r.len() != n) {
        return Err(ToolUseError::input(
            what,
            format!("row {i} has {} entries, row 0 has {n}", rows[i].len()),
        ));
    }
    Ok(Mat::from_fn(rows.len(), n, |i, j| rows[i][j]))
}

/// The extra sequence families of a coupled model's two nets, as the one-arm tool-use configs
/// name them: approach sequences from the arm's rest posture for both nets (first), then the IK
/// ELM's wide family and the tool ELM's grasp-axis family on the tool, where given.
pub struct CoupledFamilies<'a, T> {
    tool_approach: state_prediction::ApproachFamily,
    ik_approach: state_prediction::ApproachFamily,
    ik_wide: Option<&'a state_prediction::GaussianFamily>,
    morphology: Option<crate::grasp_axis::GraspAxisFamily<'a, T>>,
}

impl<'a, T: stick_tool::Tool> CoupledFamilies<'a, T> {
    /// The families for `arm` holding `tool` placed at `placement`: the tool ELM's approach
    /// starts at the rest posture's grasp in the nominal tool frame, the IK ELM's at the rest
    /// posture.
    ///
    /// # Errors
    /// A kinematics error for a rest posture the arm's FK refuses.
    pub fn new(
        approach: &crate::ApproachConfig,
        arm: &ArmDescription,
        placement: &Placement,
        ik_wide: Option<&'a state_prediction::GaussianFamily>,
        morphology: Option<crate::GraspAxisSequences>,
        tool: &'a T,
    ) -> Result<Self, ToolUseError> {
        let (rest, _) = arm.grasp_of(arm.rest_posture())?;
        Ok(Self {
            tool_approach: approach.grasp_family(&[placement.grasp_to_tool(&rest)]),
            ik_approach: approach.posture_family(arm.rest_posture()),
            ik_wide,
            morphology: morphology.map(|m| m.on(tool)),
        })
    }

    /// The tool ELM's families, in training order.
    pub fn tool(&self) -> Vec<&dyn SequenceFamily> {
        let mut out: Vec<&dyn SequenceFamily> = vec![&self.tool_approach];
        if let Some(m) = &self.morphology {
            out.push(m);
        }
        out
    }

    /// The IK ELM's families, in training order.
    pub fn ik(&self) -> Vec<&dyn SequenceFamily> {
        let mut out: Vec<&dyn SequenceFamily> = vec![&self.ik_approach];
        if let Some(w) = self.ik_wide {
            out.push(w);
        }
        out
    }
}

/// Trains a tool ELM by state prediction on pairs (p, e) (e in the nominal tool frame): the
/// standard sequences of `cfg` plus `families`, network seed `seed` (stream
/// [`TOOL_NET_STREAM`]); the grasp axis (state 3..6) is renormalised after every step.
///
/// # Errors
/// [`ToolUseError::Input`] for inconsistent rows, the state-prediction errors otherwise.
pub fn train_tool_net(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    tool_poses: &[Vec<f64>],
    grasps: &[Vec<f64>],
    seed: u64,
) -> Result<DynamicElm, ToolUseError> {
    let p = matrix("tool poses", tool_poses)?;
    let e = matrix("grasps", grasps)?;
    let net = train_families(
        cfg,
        p.as_ref(),
        e.as_ref(),
        families,
        &mut rng_for(seed, TOOL_NET_STREAM),
    )?;
    Ok(net.with_unit_block(3..6)?)
}

/// Trains an IK ELM by state prediction on pairs (e, q) (e in the root frame), network seed
/// `seed` (stream [`IK_NET_STREAM`]).
///
/// # Errors
/// As [`train_tool_net`].
pub fn train_ik_net(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    hands: &[Vec<f64>],
    postures: &[Vec<f64>],
    seed: u64,
) -> Result<DynamicElm, ToolUseError> {
    let e = matrix("hand configurations", hands)?;
    let q = matrix("postures", postures)?;
    Ok(train_families(
        cfg,
        e.as_ref(),
        q.as_ref(),
        families,
        &mut rng_for(seed, IK_NET_STREAM),
    )?)
}

/// Trains the fine IK stage of network seed `seed` (stream [`FINE_IK_NET_STREAM`]) on the IK
/// ELM's pairs (e, q) (e in the root frame), with the paper's local sequences of `cfg.net`
/// only.
///
/// # Errors
/// As [`train_tool_net`], and [`ToolUseError::Config`] for an invalid `cfg`.
pub fn train_fine_ik(
    cfg: &FineIkConfig,
    hands: &[Vec<f64>],
    postures: &[Vec<f64>],
    seed: u64,
) -> Result<FineIk, ToolUseError> {
    cfg.validate("fine_ik")?;
    let e = matrix("hand configurations", hands)?;
    let q = matrix("postures", postures)?;
    let net = train_families(
        &cfg.net,
        e.as_ref(),
        q.as_ref(),
        &[],
        &mut rng_for(seed, FINE_IK_NET_STREAM),
    )?;
    Ok(FineIk {
        net,
        run: cfg.run.clone(),
    })
}

/// The parameter map of Eq. 7-8: the tool ELM's state (nominal tool frame) to the IK ELM's
/// parameters (root frame).
pub fn tool_to_root_map(placement: Placement) -> impl Fn(&[f64], &mut [f64]) {
    let r = placement.rotation();
    let c = placement.stick_centre_m;
    move |e: &[f64], out: &mut [f64]| {
        let p = c + r * DVec3::new(e[0], e[1], e[2]);
        let d = r * DVec3::new(e[3], e[4], e[5]);
        out.copy_from_slice(&[p.x, p.y, p.z, d.x, d.y, d.z]);
    }
}

/// Boxes `trial` (of an IK ELM of `arm`) in the arm's joint limits.
///
/// # Errors
/// A state-prediction error for a trial of another state size than the arm's joints.
pub(crate) fn box_trial(
    arm: &ArmDescription,
    trial: &mut state_prediction::Trial<'_>,
) -> Result<(), ToolUseError> {
    let (lo, hi) = arm.joint_box();
    trial.set_state_box(&lo, &hi)?;
    Ok(())
}

/// Projects a finite posture onto the arm's linear constraints (within the joint limits), if
/// the arm has any.
pub(crate) fn project_onto_constraints(arm: &ArmDescription, q: &mut [f64]) {
    if let Some(c) = arm.constraints()
        && q.iter().all(|v| v.is_finite())
    {
        c.project(q, arm.limits());
    }
}

/// Reads a model file and parses it with `parse`; every error becomes a
/// [`ToolUseError::ModelFile`] naming `path`.
pub(crate) fn read_model<T>(
    path: &Path,
    parse: impl FnOnce(&str) -> Result<T, ToolUseError>,
) -> Result<T, ToolUseError> {
    let fail = |reason: String| ToolUseError::ModelFile {
        path: path.to_path_buf(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
    parse(&text).map_err(|e| match e {
        ToolUseError::ModelFile { reason, .. } => fail(reason),
        other => fail(other.to_string()),
    })
}

/// Checks that a model file of format version `version` holds `key` exactly when the format
/// has it, from version `since` on (`present`: whether the file holds it).
///
/// # Errors
/// The reason, for a [`ToolUseError::ModelFile`].
pub(crate) fn key_of_version(
    version: u32,
    since: u32,
    key: &str,
    present: bool,
) -> Result<(), String> {
    if (version >= since) == present {
        return Ok(());
    }
    Err(format!(
        "version {version} {} `{key}` (version {since} on have it, older versions not)",
        if present { "has" } else { "lacks" }
    ))
}

/// Writes a model file atomically (a temporary file in the same directory, then a rename),
/// creating the directory.
pub(crate) fn write_model(path: &Path, text: &str) -> Result<(), ToolUseError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| ToolUseError::ModelFile {
            path: path.to_path_buf(),
            reason: format!("cannot create {}: {e}", dir.display()),
        })?;
    }
    elm_core::io::write_atomic(path, text.as_bytes()).map_err(|e| ToolUseError::ModelFile {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// The on-disk form of a [`CoupledModel`] (JSON, versioned).
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    arm: String,
    dof: usize,
    placement: Placement,
    config: CoupledConfig,
    #[serde(default)]
    tool_outline: Vec<DVec3>,
    tool_net: serde_json::Value,
    ik_net: serde_json::Value,
    /// Absent in files without a fine IK stage (and in those written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fine_ik: Option<FineIkFile>,
    /// The model's domain (version 3 on; absent before).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    domain: Option<ModelDomain<ToolSpec>>,
    /// The arm's own description (version 4 on, where the arm has one): its arm file's contents
    /// and URDF text ([`crate::ArmSource`]), read in preference to the name `arm`, so that an
    /// arm from a file is served without the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    arm_description: Option<crate::ArmSource>,
}

/// The on-disk form of a [`FineIk`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FineIkFile {
    net: serde_json::Value,
    run: Refinement,
}

/// The format name of a one-arm coupled model file.
pub const FORMAT: &str = "tool-use coupled model";
/// The newest format version: 4 holds the arm's description (`arm_description`), 3 the
/// model's domain (tool, trained tool-pose range, the judge's tolerances), 2 a fine IK stage
/// without a domain, 1 neither. A model is written in the oldest version that holds it, so
/// that older builds read what they can; every version is read.
pub const VERSION: u32 = 4;

impl CoupledModel {
    /// The model from its parts.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] unless the tool net maps 6 parameters to 6 states, the IK net 6
    /// parameters to `arm`'s joints, and the placement and config are valid.
    pub fn new(
        tool_net: DynamicElm,
        ik_net: DynamicElm,
        placement: Placement,
        config: CoupledConfig,
        arm: &ArmDescription,
    ) -> Result<Self, ToolUseError> {
        placement.validate("placement")?;
        config.validate("config")?;
        let model = Self {
            tool_net,
            ik_net,
            placement,
            config,
            tool_outline: Vec::new(),
            fine_ik: None,
            domain: None,
        };
        model.check_arm(arm)?;
        Ok(model)
    }

    /// This model with a fine IK stage after Eq. 7-8.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] unless the fine net has the IK ELM's shape and its run is
    /// valid with a finite trust radius.
    pub fn with_fine_ik(mut self, fine: FineIk) -> Result<Self, ToolUseError> {
        let (want, got) = (
            (self.ik_net.n_params(), self.ik_net.n_state()),
            (fine.net.n_params(), fine.net.n_state()),
        );
        if want != got {
            return Err(ToolUseError::config(
                "fine_ik.net",
                format!(
                    "needs the IK ELM's shape {} -> {}, got {} -> {}",
                    want.0, want.1, got.0, got.1
                ),
            ));
        }
        fine.run
            .validate()
            .map_err(|e| ToolUseError::config("fine_ik.run", e.to_string()))?;
        if fine.run.max_steps > MAX_STEPS_LIMIT {
            return Err(ToolUseError::config(
                "fine_ik.run.max_steps",
                format!(
                    "must be at most {MAX_STEPS_LIMIT}, got {}",
                    fine.run.max_steps
                ),
            ));
        }
        if !fine.run.trust_radius.is_finite() {
            return Err(ToolUseError::config(
                "fine_ik.run.trust_radius",
                "must be finite (a model file holds finite numbers)",
            ));
        }
        self.fine_ik = Some(fine);
        Ok(self)
    }

    /// This model with a fine IK stage trained by [`train_fine_ik`] on the IK ELM's pairs
    /// (e, q), if `cfg` is given; unchanged otherwise.
    ///
    /// # Errors
    /// As [`train_fine_ik`] and [`CoupledModel::with_fine_ik`].
    pub fn with_trained_fine_ik(
        self,
        cfg: Option<&FineIkConfig>,
        hands: &[Vec<f64>],
        postures: &[Vec<f64>],
        seed: u64,
    ) -> Result<Self, ToolUseError> {
        match cfg {
            Some(c) => self.with_fine_ik(train_fine_ik(c, hands, postures, seed)?),
            None => Ok(self),
        }
    }

    /// Boxes `trial` (of the IK ELM or the fine IK ELM) in the arm's joint limits when
    /// [`CoupledConfig::clamp_to_limits`] is set.
    ///
    /// # Errors
    /// A state-prediction error for a trial of another state size than the arm's joints.
    pub fn limit_trial(
        &self,
        arm: &ArmDescription,
        trial: &mut state_prediction::Trial<'_>,
    ) -> Result<(), ToolUseError> {
        if self.config.clamp_to_limits {
            box_trial(arm, trial)?;
        }
        Ok(())
    }

    /// This model with the tool's outline at p = 0 (nominal tool frame).
    #[must_use]
    pub fn with_tool_outline(mut self, outline: Vec<DVec3>) -> Self {
        self.tool_outline = outline;
        self
    }

    /// This model with its domain (the tool, the trained tool-pose range, the judge's
    /// tolerances), saved with it (format version 3).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field of `domain` that is invalid.
    pub fn with_domain(mut self, domain: ModelDomain<ToolSpec>) -> Result<Self, ToolUseError> {
        domain.validate("domain")?;
        domain.tool.validate("domain.tool")?;
        self.domain = Some(domain);
        Ok(self)
    }

    /// The tool's outline placed by the tool pose `tool_pose`, in the root frame (a rigid tool:
    /// the nominal outline moved by p's pose, then by the placement).
    pub fn placed_outline(&self, tool_pose: &ToolConfig) -> Vec<DVec3> {
        self.placement.place_outline(&self.tool_outline, tool_pose)
    }

    fn check_arm(&self, arm: &ArmDescription) -> Result<(), ToolUseError> {
        let shapes = (
            self.tool_net.n_params(),
            self.tool_net.n_state(),
            self.ik_net.n_params(),
            self.ik_net.n_state(),
        );
        let fine = self
            .fine_ik
            .as_ref()
            .map(|f| (f.net.n_params(), f.net.n_state()));
        if shapes != (6, 6, 6, arm.dof()) {
            return Err(ToolUseError::config(
                "nets",
                format!(
                    "need a tool ELM 6 -> 6 and an IK ELM 6 -> {} (the arm `{}`), got {} -> {} and {} -> {}",
                    arm.dof(),
                    arm.name(),
                    shapes.0,
                    shapes.1,
                    shapes.2,
                    shapes.3
                ),
            ));
        }
        if let Some(f) = fine.filter(|f| *f != (6, arm.dof())) {
            return Err(ToolUseError::config(
                "fine_ik.net",
                format!(
                    "needs the IK ELM's shape 6 -> {} (the arm `{}`), got {} -> {}",
                    arm.dof(),
                    arm.name(),
                    f.0,
                    f.1
                ),
            ));
        }
        Ok(())
    }

    /// Projects a posture of the IK ELM onto the arm's linear constraints (within the joint
    /// limits) when [`CoupledConfig::clamp_to_limits`] is set; the step of every run of
    /// [`CoupledModel::grasp`].
    pub fn project_posture(&self, arm: &ArmDescription, q: &mut [f64]) {
        if self.config.clamp_to_limits {
            project_onto_constraints(arm, q);
        }
    }

    /// The tool ELM's start state for posture `q0`: the hand's current grasp (FK) in the
    /// nominal tool frame, grasp axis normalised.
    ///
    /// # Errors
    /// As [`ArmDescription::grasp_of`].
    pub fn start_state(&self, arm: &ArmDescription, q0: &[f64]) -> Result<[f64; 6], ToolUseError> {
        let (g, _) = arm.grasp_of(q0)?;
        let mut g = self.placement.grasp_to_tool(&g);
        g.axis = g.axis.normalize();
        Ok(g.to_array())
    }

    /// Given the tool pose `tool_pose` = (s1, s2, s3, theta1, theta2, theta3) (m, rad) and the
    /// robot's current posture `q0`, iterates Eq. 7-8 from the tool ELM at the hand's current
    /// grasp and the IK ELM at `q0` until both converge or `config.max_steps` pass.
    ///
    /// # Errors
    /// [`ToolUseError::Input`] for a tool pose or posture of the wrong length or with a
    /// non-finite entry, [`ToolUseError::Config`] for an arm the nets do not fit.
    pub fn grasp(
        &self,
        arm: &ArmDescription,
        tool_pose: &[f64],
        q0: &[f64],
    ) -> Result<GraspOutcome, ToolUseError> {
        self.grasp_observed(arm, tool_pose, q0, |_| {})
    }

    /// [`CoupledModel::grasp`], calling `observe` after every step of Eq. 7-8 and of the fine
    /// IK stage with the states after it (for a controller that follows the trajectory). The
    /// same numbers as [`CoupledModel::grasp`]; with a closure that does nothing it compiles
    /// to the same loop.
    ///
    /// # Errors
    /// As [`CoupledModel::grasp`].
    pub fn grasp_observed(
        &self,
        arm: &ArmDescription,
        tool_pose: &[f64],
        q0: &[f64],
        mut observe: impl FnMut(&GraspStep<'_>),
    ) -> Result<GraspOutcome, ToolUseError> {
        finite_vec("tool pose", tool_pose, 6)?;
        arm.check_input("q0", q0)?;
        self.check_arm(arm)?;
        let mut e = self.start_state(arm, q0)?;
        let mut q = q0.to_vec();
        let mut cascade = Cascade::new(
            &self.tool_net,
            &self.ik_net,
            tool_pose,
            tool_to_root_map(self.placement),
        )?;
        self.limit_trial(arm, cascade.second_mut())?;
        // Eq. 7-8 step by step: after each step the posture is projected onto the arm's
        // linear constraints (the box is the IK trial's), and its change is measured after
        // that projection, so a posture held at a constraint counts as converged.
        let mut prev = q.clone();
        let diverged = |c: &mut Cascade<'_, _>, e: &[f64], q: &[f64]| {
            c.first_mut().is_diverged(e) || c.second_mut().is_diverged(q)
        };
        let mut report = state_prediction::CascadeReport {
            steps: 0,
            converged: false,
            final_step_norm_first: f64::INFINITY,
            final_step_norm_second: f64::INFINITY,
            diverged: diverged(&mut cascade, &e, &q),
        };
        while !report.diverged && report.steps < self.config.max_steps {
            prev.copy_from_slice(&q);
            let (de, _) = cascade.step(&mut e, &mut q);
            self.project_posture(arm, &mut q);
            let dq = q
                .iter()
                .zip(&prev)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            report.steps += 1;
            report.final_step_norm_first = de;
            report.final_step_norm_second = dq;
            observe(&GraspStep {
                stage: GraspStage::Coupled,
                step: report.steps,
                e: &e,
                q: &q,
            });
            if diverged(&mut cascade, &e, &q) {
                report.diverged = true;
            } else if de < self.config.tolerance && dq < self.config.tolerance {
                report.converged = true;
                break;
            }
        }
        let grasp_tool = Grasp::from_slice(&e)
            .unwrap_or(Grasp::new(DVec3::splat(f64::NAN), DVec3::splat(f64::NAN)));
        let grasp_root = self.placement.grasp_to_root(&grasp_tool);
        let refinement = match &self.fine_ik {
            Some(fine) if !report.diverged => {
                let mut k = 0;
                Some(self.refine(fine, arm, &grasp_root, &mut q, |q| {
                    k += 1;
                    observe(&GraspStep {
                        stage: GraspStage::Fine,
                        step: k,
                        e: &e,
                        q,
                    });
                })?)
            }
            _ => None,
        };
        Ok(GraspOutcome {
            grasp_root,
            grasp_tool,
            q,
            steps: report.steps,
            converged: report.converged,
            tool_step_norm: report.final_step_norm_first,
            ik_step_norm: report.final_step_norm_second,
            diverged: report.diverged,
            refinement,
        })
    }

    /// The fine IK stage from `q` (where Eq. 7-8 left the posture) toward the grasp `target`
    /// (root frame); where the model clamps, every fine step is boxed in the joint limits and
    /// projected onto the arm's constraints, as the steps of Eq. 7-8 are.
    fn refine(
        &self,
        fine: &FineIk,
        arm: &ArmDescription,
        target: &Grasp,
        q: &mut [f64],
        mut observe: impl FnMut(&[f64]),
    ) -> Result<RefineReport, ToolUseError> {
        let mut trial = fine.net.trial(&target.to_array());
        self.limit_trial(arm, &mut trial)?;
        let mut start = q.to_vec();
        Ok(fine.run.refine_with(&mut trial, q, &mut start, |q| {
            self.project_posture(arm, q);
            observe(q);
        }))
    }

    /// [`CoupledModel::grasp`] for a [`ToolConfig`].
    ///
    /// # Errors
    /// As [`CoupledModel::grasp`].
    pub fn grasp_config(
        &self,
        arm: &ArmDescription,
        tool_pose: &ToolConfig,
        q0: &[f64],
    ) -> Result<GraspOutcome, ToolUseError> {
        self.grasp(arm, &tool_pose.to_array(), q0)
    }

    /// The model as JSON (format name, version, the arm's name and joint count, placement,
    /// config, both nets, the fine IK stage and the domain if there are).
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] if a net does not serialise (a non-finite weight).
    pub fn to_json(&self, arm_name: &str, path_for_errors: &Path) -> Result<String, ToolUseError> {
        self.file_json(arm_name, None, path_for_errors)
    }

    /// [`CoupledModel::to_json`] with the arm's description (`arm_description`, version 4) if
    /// `arm` has one ([`ArmDescription::source`]).
    ///
    /// # Errors
    /// As [`CoupledModel::to_json`].
    pub fn to_json_with_arm(
        &self,
        arm: &ArmDescription,
        path_for_errors: &Path,
    ) -> Result<String, ToolUseError> {
        self.file_json(arm.name(), arm.source(), path_for_errors)
    }

    fn file_json(
        &self,
        arm_name: &str,
        source: Option<&crate::ArmSource>,
        path_for_errors: &Path,
    ) -> Result<String, ToolUseError> {
        let fail = |reason: String| ToolUseError::ModelFile {
            path: path_for_errors.to_path_buf(),
            reason,
        };
        let value = |net: &DynamicElm| -> Result<serde_json::Value, ToolUseError> {
            let json = net
                .to_json()
                .map_err(|e| fail(format!("a net does not serialise: {e}")))?;
            serde_json::from_str(&json).map_err(|e| fail(format!("a net does not serialise: {e}")))
        };
        let file = ModelFile {
            format: FORMAT.into(),
            version: match (source, &self.domain, &self.fine_ik) {
                (Some(_), _, _) => 4,
                (None, Some(_), _) => 3,
                (None, None, Some(_)) => 2,
                (None, None, None) => 1,
            },
            arm: arm_name.into(),
            dof: self.ik_net.n_state(),
            placement: self.placement,
            config: self.config,
            tool_outline: self.tool_outline.clone(),
            tool_net: value(&self.tool_net)?,
            ik_net: value(&self.ik_net)?,
            fine_ik: match &self.fine_ik {
                Some(f) => Some(FineIkFile {
                    net: value(&f.net)?,
                    run: f.run.clone(),
                }),
                None => None,
            },
            domain: self.domain.clone(),
            arm_description: source.cloned(),
        };
        serde_json::to_string(&file).map_err(|e| fail(e.to_string()))
    }

    /// Writes the model atomically (a temporary file in the same directory, then a rename).
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] for i/o or serialisation failures.
    pub fn save(&self, arm: &ArmDescription, path: &Path) -> Result<(), ToolUseError> {
        let text = self.to_json_with_arm(arm, path)?;
        write_model(path, &text)
    }

    /// Reads a model and checks it against `arm`.
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] for an unreadable, malformed or foreign file, a wrong
    /// version, or a model made for another arm (name or joint count).
    pub fn load(arm: &ArmDescription, path: &Path) -> Result<Self, ToolUseError> {
        read_model(path, |text| Self::from_json(arm, text))
    }

    /// Parses [`CoupledModel::to_json`]'s output and checks it against `arm`.
    ///
    /// # Errors
    /// As [`CoupledModel::load`] (the path in the error is empty).
    pub fn from_json(arm: &ArmDescription, text: &str) -> Result<Self, ToolUseError> {
        let fail = |reason: String| ToolUseError::ModelFile {
            path: Default::default(),
            reason,
        };
        let file: ModelFile =
            serde_json::from_str(text).map_err(|e| fail(format!("not a coupled model: {e}")))?;
        if file.format != FORMAT {
            return Err(fail(format!(
                "format `{}`, expected `{FORMAT}`",
                file.format
            )));
        }
        if !(1..=VERSION).contains(&file.version) {
            return Err(fail(format!(
                "version {} (this build reads 1 to {VERSION})",
                file.version
            )));
        }
        key_of_version(file.version, 3, "domain", file.domain.is_some()).map_err(fail)?;
        key_of_version(
            file.version,
            4,
            "arm_description",
            file.arm_description.is_some(),
        )
        .map_err(fail)?;
        if file.arm != arm.name() || file.dof != arm.dof() {
            return Err(fail(format!(
                "made for arm `{}` ({} joints), not `{}` ({} joints)",
                file.arm,
                file.dof,
                arm.name(),
                arm.dof()
            )));
        }
        let net = |v: &serde_json::Value, what: &str| {
            DynamicElm::from_json(&v.to_string()).map_err(|e| fail(format!("{what}: {e}")))
        };
        let model = Self::new(
            net(&file.tool_net, "tool_net")?,
            net(&file.ik_net, "ik_net")?,
            file.placement,
            file.config,
            arm,
        )
        .map(|m| m.with_tool_outline(file.tool_outline))
        .map_err(|e| fail(e.to_string()))?;
        let model = match file.fine_ik {
            Some(f) => model
                .with_fine_ik(FineIk {
                    net: net(&f.net, "fine_ik.net")?,
                    run: f.run,
                })
                .map_err(|e| fail(e.to_string()))?,
            None => model,
        };
        match file.domain {
            Some(d) => model.with_domain(d).map_err(|e| fail(e.to_string())),
            None => Ok(model),
        }
    }
}
