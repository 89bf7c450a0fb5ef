//! The coupled model T(p) = F^-1(C(p)) (paper Eq. 6), iterated as Eq. 7-8: the tool ELM's
//! state e (a grasp in the nominal tool frame) and the IK ELM's state q (joint angles), the IK
//! ELM parametrised at every step by e mapped to the root frame by the [`Placement`].

use std::path::Path;

use faer::Mat;
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use state_prediction::{Cascade, DynamicElm, SequenceFamily, SpConfig, train_families};
use stick_tool::{Grasp, ToolConfig};

use crate::error::finite_vec;
use crate::{ArmDescription, Placement, ToolUseError};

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
        if self.max_steps == 0 {
            return Err(ToolUseError::config(
                format!("{prefix}.max_steps"),
                "must be at least 1",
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
}

/// The ChaCha8 stream of a network seed that draws the tool ELM.
pub const TOOL_NET_STREAM: u64 = 1;
/// The ChaCha8 stream of a network seed that draws the IK ELM.
pub const IK_NET_STREAM: u64 = 2;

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
}

const FORMAT: &str = "tool-use coupled model";
const VERSION: u32 = 1;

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
        };
        model.check_arm(arm)?;
        Ok(model)
    }

    /// This model with the tool's outline at p = 0 (nominal tool frame).
    #[must_use]
    pub fn with_tool_outline(mut self, outline: Vec<DVec3>) -> Self {
        self.tool_outline = outline;
        self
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
        Ok(())
    }

    /// Projects a posture of the IK ELM onto the arm's linear constraints (within the joint
    /// limits) when [`CoupledConfig::clamp_to_limits`] is set; the step of every run of
    /// [`CoupledModel::grasp`].
    pub fn project_posture(&self, arm: &ArmDescription, q: &mut [f64]) {
        if self.config.clamp_to_limits
            && let Some(c) = arm.constraints()
            && q.iter().all(|v| v.is_finite())
        {
            c.project(q, arm.limits());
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
        if self.config.clamp_to_limits {
            let (lo, hi) = arm.joint_box();
            cascade.second_mut().set_state_box(&lo, &hi)?;
        }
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
            if diverged(&mut cascade, &e, &q) {
                report.diverged = true;
            } else if de < self.config.tolerance && dq < self.config.tolerance {
                report.converged = true;
                break;
            }
        }
        let grasp_tool = Grasp::from_slice(&e)
            .unwrap_or(Grasp::new(DVec3::splat(f64::NAN), DVec3::splat(f64::NAN)));
        Ok(GraspOutcome {
            grasp_root: self.placement.grasp_to_root(&grasp_tool),
            grasp_tool,
            q,
            steps: report.steps,
            converged: report.converged,
            tool_step_norm: report.final_step_norm_first,
            ik_step_norm: report.final_step_norm_second,
            diverged: report.diverged,
        })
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
    /// config and both nets).
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] if a net does not serialise (a non-finite weight).
    pub fn to_json(&self, arm_name: &str, path_for_errors: &Path) -> Result<String, ToolUseError> {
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
            version: VERSION,
            arm: arm_name.into(),
            dof: self.ik_net.n_state(),
            placement: self.placement,
            config: self.config,
            tool_outline: self.tool_outline.clone(),
            tool_net: value(&self.tool_net)?,
            ik_net: value(&self.ik_net)?,
        };
        serde_json::to_string(&file).map_err(|e| fail(e.to_string()))
    }

    /// Writes the model atomically (a temporary file in the same directory, then a rename).
    ///
    /// # Errors
    /// [`ToolUseError::ModelFile`] for i/o or serialisation failures.
    pub fn save(&self, arm: &ArmDescription, path: &Path) -> Result<(), ToolUseError> {
        let text = self.to_json(arm.name(), path)?;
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
        if file.version != VERSION {
            return Err(fail(format!(
                "version {} (this build reads {VERSION})",
                file.version
            )));
        }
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
        Self::new(
            net(&file.tool_net, "tool_net")?,
            net(&file.ik_net, "ik_net")?,
            file.placement,
            file.config,
            arm,
        )
        .map(|m| m.with_tool_outline(file.tool_outline))
        .map_err(|e| fail(e.to_string()))
    }
}
