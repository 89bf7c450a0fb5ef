//! One arm, one tool, end to end: the grasp data (D1 and D2 in one pass, solved by the arm's
//! cartesian solver), the tool ELM and the IK ELM trained by SP with approach sequences from
//! the rest posture, the coupled model (Eq. 7-8) and grasp trials judged through FK beside the
//! oracle. Any [`ArmDescription`] preset and any tool of [`ToolSpec`]; `cargo xtask tool-use
//! --arm A --tool T` runs [`PipelineConfig::preset`] and writes the files.

use serde::{Deserialize, Serialize};
use state_prediction::{GaussianFamily, SequenceFamily, SpConfig, Variance};
use stick_tool::{GraspMorphology, Polyline, Stick, Tool, ToolConfig, ToolConfigRange, Wheel};

mod bimanual;
mod embodied;
mod setup;
pub use bimanual::{
    BimanualPipelineConfig, BimanualTrials, bimanual_ik_net, bimanual_placement, bimanual_tool,
    bimanual_tool_net, generate_bimanual, run_bimanual_trials, train_bimanual,
};
pub use embodied::{embodied_ik_net, embodied_placement, embodied_tool_net, ik_wide_family};
pub use setup::{
    Choices, FILE_ARM_REST_GAIN, PILOT_CANDIDATES, PILOT_SEED, PILOT_TRIALS, PilotRun, Setup,
    TURN_CENTRE_DRAWS, setup,
};

use crate::arm_sweep::{ArmSweepConfig, ArmSweepResult};
use crate::data::{GraspDataConfig, GraspDataStats, GraspSample, generate};
use crate::trials::{GraspTrial, GraspTrialConfig, GraspTrialSummary, StartPostures};
use crate::{
    ApproachConfig, ArmDescription, CoupledConfig, CoupledModel, FineIkConfig, GraspAxisSequences,
    Placement, ToolUseError,
};

/// The tools the pipeline knows, by name (a config's `"kind"`). Each is a [`Tool`]; this enum
/// is [`Tool`] too, by delegation, so the pipeline is written once. A tool file
/// ([`ToolSpec::from_file`], `docs/tools.md`) is this enum in JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ToolSpec {
    /// A stick ([`Stick`]).
    Stick(Stick),
    /// A steering wheel ([`Wheel`]).
    Wheel(Wheel),
    /// A polyline of grasp segments ([`Polyline`]): a hook, an L-shaped handle, ...
    Polyline(Polyline),
}

impl ToolSpec {
    /// The names [`PipelineConfig::preset`] and [`ToolSpec::resolve`] take.
    pub const NAMES: [&'static str; 2] = ["stick", "wheel"];

    /// The tool's kind (`stick`, `wheel`, `polyline`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Stick(_) => "stick",
            Self::Wheel(_) => "wheel",
            Self::Polyline(_) => "polyline",
        }
    }

    /// The named tool of the presets for `arm` (`stick` or `wheel`): the Panda's stick is
    /// 0.4 m long with indifference over its middle half, an iCub's (and any other arm's) the
    /// paper's nominal stick, 0.5 m, indifference over [-0.125, 0.125] m; the wheel is
    /// [`Wheel::standard`] on every arm.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for `tool` if `name` is none of [`ToolSpec::NAMES`].
    pub fn named(name: &str, arm: &str) -> Result<Self, ToolUseError> {
        let panda = arm == "panda";
        match name {
            "stick" => Ok(Self::Stick(Stick {
                length_m: if panda { 0.4 } else { 0.5 },
                morphology: GraspMorphology {
                    indifference_half_width_m: if panda { 0.1 } else { 0.125 },
                    ..GraspMorphology::paper()
                },
            })),
            "wheel" => Ok(Self::Wheel(Wheel::standard())),
            other => Err(ToolUseError::config(
                "tool",
                format!(
                    "unknown tool `{other}` (known: {}, or a tool file such as \
                     fixtures/tools/hook.json)",
                    ToolSpec::NAMES.join(", ")
                ),
            )),
        }
    }

    /// A tool by name or file, arm-free: one of [`ToolSpec::NAMES`] gives the iCub presets'
    /// tool of that name ([`ToolSpec::named`], the tools of `fixtures/tools/stick.json` and
    /// `wheel.json`), anything else is read as a tool file ([`ToolSpec::from_file`]). A name
    /// wins over a file of the same name in the working directory (write `./stick`).
    ///
    /// # Errors
    /// [`ToolUseError::ToolFile`] for a file that cannot be read, parsed or validated.
    pub fn resolve(name_or_path: &str) -> Result<Self, ToolUseError> {
        Self::resolve_for(name_or_path, "icub-left")
    }

    /// [`ToolSpec::resolve`] with the names of `arm`'s presets: a string that names no file,
    /// has no extension and no path separator is a name, and an unknown one is a
    /// [`ToolUseError::Config`] for `tool`.
    fn resolve_for(name_or_path: &str, arm: &str) -> Result<Self, ToolUseError> {
        let path = std::path::Path::new(name_or_path);
        let file_like = path.exists()
            || path.extension().is_some()
            || name_or_path.contains(std::path::MAIN_SEPARATOR)
            || name_or_path.contains('/');
        if Self::NAMES.contains(&name_or_path) || !file_like {
            Self::named(name_or_path, arm)
        } else {
            Self::from_file(path)
        }
    }

    /// Reads a tool file: a JSON object whose `"kind"` is `stick`, `wheel` or `polyline` and
    /// whose other keys are that tool's fields (`docs/tools.md`), checked
    /// ([`ToolSpec::validate`]).
    ///
    /// # Errors
    /// [`ToolUseError::ToolFile`] naming the file and the field: a file that cannot be read,
    /// is not JSON, has no known `kind`, an unknown or ill-typed field (`segments[1].thumb`),
    /// or a value the tool's validation refuses (`points[3]`).
    pub fn from_file(path: &std::path::Path) -> Result<Self, ToolUseError> {
        let fail = |field: &str, reason: String| ToolUseError::ToolFile {
            path: path.to_owned(),
            field: field.to_owned(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| {
            fail(
                ".",
                format!("cannot read it ({e}); not a tool name either (known: stick, wheel)"),
            )
        })?;
        let mut value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| fail(".", format!("not JSON: {e}")))?;
        let kinds = "`stick`, `wheel` or `polyline`";
        let Some(object) = value.as_object_mut() else {
            return Err(fail(
                ".",
                format!("must be an object with a `kind` ({kinds})"),
            ));
        };
        let kind = match object.remove("kind") {
            Some(serde_json::Value::String(k)) => k,
            Some(other) => return Err(fail("kind", format!("must be {kinds}, got {other}"))),
            None => return Err(fail("kind", format!("missing (one of {kinds})"))),
        };
        // Each kind's fields read on their own, so that a refused field is named by its path
        // (serde's internally tagged enums lose it).
        fn read<T: serde::de::DeserializeOwned>(
            value: serde_json::Value,
        ) -> Result<T, (String, String)> {
            serde_path_to_error::deserialize(value)
                .map_err(|e| (e.path().to_string(), e.into_inner().to_string()))
        }
        let tool = match kind.as_str() {
            "stick" => read(value).map(Self::Stick),
            "wheel" => read(value).map(Self::Wheel),
            "polyline" => read(value).map(Self::Polyline),
            other => return Err(fail("kind", format!("unknown `{other}` (one of {kinds})"))),
        }
        .map_err(|(field, reason)| fail(&field, reason))?;
        tool.tool_error().map_err(|e| match e {
            stick_tool::ToolError::Invalid { field, reason } => fail(field, reason),
            stick_tool::ToolError::InvalidField { field, reason } => fail(&field, reason),
            other => fail(".", other.to_string()),
        })?;
        Ok(tool)
    }

    /// The tool's own validation.
    fn tool_error(&self) -> Result<(), stick_tool::ToolError> {
        match self {
            Self::Stick(s) => s.validate(),
            Self::Wheel(w) => w.validate(),
            Self::Polyline(p) => p.validate(),
        }
    }

    /// Checks the geometry.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        self.tool_error().map_err(|e| match e {
            stick_tool::ToolError::InvalidField { field, reason } => {
                ToolUseError::config(format!("{prefix}.{field}"), reason)
            }
            other => ToolUseError::config(prefix, other.to_string()),
        })
    }
}

impl Tool for ToolSpec {
    fn sample_grasp<R: rand::Rng + ?Sized>(
        &self,
        config: &ToolConfig,
        rng: &mut R,
    ) -> stick_tool::Grasp {
        match self {
            Self::Stick(t) => t.sample_grasp(config, rng),
            Self::Wheel(t) => t.sample_grasp(config, rng),
            Self::Polyline(t) => t.sample_grasp(config, rng),
        }
    }

    fn position_error(&self, config: &ToolConfig, grasp: &stick_tool::Grasp) -> f64 {
        match self {
            Self::Stick(t) => t.position_error(config, grasp),
            Self::Wheel(t) => t.position_error(config, grasp),
            Self::Polyline(t) => t.position_error(config, grasp),
        }
    }

    fn orientation_error(&self, config: &ToolConfig, grasp: &stick_tool::Grasp) -> f64 {
        match self {
            Self::Stick(t) => t.orientation_error(config, grasp),
            Self::Wheel(t) => t.orientation_error(config, grasp),
            Self::Polyline(t) => t.orientation_error(config, grasp),
        }
    }

    fn allows(&self, config: &ToolConfig, grasp: &stick_tool::Grasp) -> bool {
        match self {
            Self::Stick(t) => t.allows(config, grasp),
            Self::Wheel(t) => t.allows(config, grasp),
            Self::Polyline(t) => t.allows(config, grasp),
        }
    }

    fn nearest_grasp(&self, config: &ToolConfig, grasp: &stick_tool::Grasp) -> stick_tool::Grasp {
        match self {
            Self::Stick(t) => t.nearest_grasp(config, grasp),
            Self::Wheel(t) => t.nearest_grasp(config, grasp),
            Self::Polyline(t) => t.nearest_grasp(config, grasp),
        }
    }

    fn outline(&self, config: &ToolConfig) -> Vec<glam::DVec3> {
        match self {
            Self::Stick(t) => t.outline(config),
            Self::Wheel(t) => t.outline(config),
            Self::Polyline(t) => t.outline(config),
        }
    }
}

/// Everything one arm-and-tool run needs; every field has the preset's value when a config
/// file omits it ([`PipelineConfig::preset`] first, then the file's fields on top).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineConfig {
    /// The arm, an [`ArmDescription::preset`] name.
    pub arm: String,
    /// Another rest posture for the arm (rad, chain order); `None`: the arm file's (for an
    /// arm file without one, [`setup`] chooses one and records it here).
    pub rest_posture: Option<Vec<f64>>,
    /// The centres of the arm's wide joints' one-turn windows (rad, chain order;
    /// [`crate::ArmSpec::turn_centres_rad`]); `None`: the arm file's, else the rest posture
    /// ([`setup`] chooses them for an arm file without a rest posture).
    #[serde(default)]
    pub turn_centres_rad: Option<Vec<f64>>,
    /// The tool.
    pub tool: ToolSpec,
    /// Where the nominal tool frame lies in the arm's root frame.
    pub placement: Placement,
    /// The grasp data (its `tool_range` is the tool ELM's training range).
    pub data: GraspDataConfig,
    /// The tool ELM.
    pub tool_net: SpConfig,
    /// The tool ELM's W_in scales per input block, made isotropic within each block from the
    /// data ([`ToolInputScales`]; replaces `tool_net.elm.input_weight_scales`). None: the
    /// scales of `tool_net.elm` as they are.
    pub tool_input_scales: Option<ToolInputScales>,
    /// The IK ELM.
    pub ik_net: SpConfig,
    /// Wide sequences of the IK ELM with their own row weight.
    pub ik_wide_family: Option<GaussianFamily>,
    /// Approach sequences of both nets.
    pub approach: ApproachConfig,
    /// Grasp-axis sequences of the tool ELM on [`PipelineConfig::tool`], which teach it the
    /// tool's thumb morphology (None: none).
    pub morphology_family: Option<GraspAxisSequences>,
    /// How the coupled model is iterated.
    pub coupled: CoupledConfig,
    /// The fine IK stage after Eq. 7-8 (beyond the paper; [`crate::FineIk`]); None: the IK
    /// ELM's posture is the answer. A config file without the field gets the preset's.
    #[serde(default = "fine_ik_preset")]
    pub ik_refinement: Option<FineIkConfig>,
    /// The grasp trials (from the rest posture).
    pub trials: GraspTrialConfig,
    /// Network seeds, one coupled model and one set of trials each.
    pub seeds: Vec<u64>,
    /// The tool ELM's runs onto the tool (Fig. 5- and 6-style) of the first seed's model.
    pub attractor: AttractorConfig,
    /// D2 (the IK ELM's and the fine IK stage's data) drawn apart from D1, from the stick with
    /// its zone of indifference this much wider on each side (m; at most the whole stick): the
    /// tool ELM, converging from the hand's grasp, ends at and just beyond the zone's edges,
    /// and an IK ELM fitted on data that stop at an edge misses there by 1-2 cm
    /// (`docs/REPRODUCTION.md`). A stick only (another tool has no one zone to widen: a typed
    /// error). None or 0 (the presets but [`PipelineConfig::embodied_icub`]'s 0.08): one set
    /// of grasp data for both nets.
    #[serde(default)]
    pub d2_margin_m: Option<f64>,
    /// Also run the trials from postures of D2 drawn uniformly, besides those from rest
    /// ([`run_seed`]); false in the presets but [`PipelineConfig::embodied_icub`].
    #[serde(default)]
    pub trials_from_d2: bool,
    /// Fig. 9 left in the arm after the trials ([`crate::arm_sweep::run_model_sweep`]: the
    /// tool ELM's e_1 ramped over the stick and back at p = 0); a stick only. None (the
    /// presets but [`PipelineConfig::embodied_icub`]): no sweep.
    #[serde(default)]
    pub sweep: Option<ArmSweepConfig>,
}

fn fine_ik_preset() -> Option<FineIkConfig> {
    Some(FineIkConfig::standard())
}

/// W_in scales of a tool ELM, one per input block, spread over the block's components in
/// proportion to the data's range in each.
///
/// The ELM maps every input's data range onto [-1, 1] before W_in. For a tool whose data
/// spread much more along one axis than along the others (a stick along its length, a wheel
/// in its plane) that multiplies the narrow components several times more than the wide one,
/// so that W_in of one scale for all weighs 1 mm across the tool as much as several mm along
/// it, and the grasp axis' small components as much as its large one. Scales proportional to
/// the range give every component of a block the same weight per metre (or per unit of axis),
/// as in the tool's own frame: component i of a block with scale `s` gets
/// `s * range_i / max_j range_j`. The tool pose (s, theta) is one block per unit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolInputScales {
    /// The scale of the tool's translation s (m); 0.15.
    pub translation: f64,
    /// The scale of the tool's rotation theta (rad); 0.15.
    pub rotation: f64,
    /// The scale of the hand's position e_1..e_3 (m); 0.2.
    pub position: f64,
    /// The scale of the grasp axis d_1..d_3; 0.2.
    pub axis: f64,
}

impl ToolInputScales {
    /// The largest scale [`ToolInputScales::validate`] takes: 100, several hundred times the
    /// preset's; beyond it the hidden neurons saturate for the smallest move of the tool (a net
    /// of steps, not an attractor), the tool ELM's grasps land metres away, the oracle reaches
    /// none and the success rate is 0/0.
    pub const MAX_SCALE: f64 = 100.0;

    /// Checks that every scale is finite, > 0 and at most [`ToolInputScales::MAX_SCALE`].
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming `tool_input_scales.<field>`.
    pub fn validate(&self) -> Result<(), ToolUseError> {
        for (f, s) in [
            ("translation", self.translation),
            ("rotation", self.rotation),
            ("position", self.position),
            ("axis", self.axis),
        ] {
            if !(s.is_finite() && s > 0.0 && s <= Self::MAX_SCALE) {
                return Err(ToolUseError::config(
                    format!("tool_input_scales.{f}"),
                    format!(
                        "must be finite, > 0 and at most {}, got {s:?}",
                        Self::MAX_SCALE
                    ),
                ));
            }
        }
        Ok(())
    }

    /// 0.15 on the tool pose and 0.2 on the grasp, the scales of the embodied iCub stick's tool
    /// ELM (`hysteresis_experiments::embodied`) before its per-component ratios.
    pub fn standard() -> Self {
        Self {
            translation: 0.15,
            rotation: 0.15,
            position: 0.2,
            axis: 0.2,
        }
    }

    /// The 12 scales (p = (s, theta), then e = (position, axis)) for the tool poses `p` and
    /// grasps `e` of the samples.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for a scale that is not finite and positive, no samples, or a
    /// row that is not 6 long.
    pub fn for_data(&self, p: &[Vec<f64>], e: &[Vec<f64>]) -> Result<Vec<f64>, ToolUseError> {
        self.validate()?;
        if p.is_empty() || p.len() != e.len() || p.iter().chain(e).any(|r| r.len() != 6) {
            return Err(ToolUseError::config(
                "tool_input_scales",
                "needs samples with p and e of 6 components each",
            ));
        }
        let range = |rows: &[Vec<f64>], k: usize| {
            let (lo, hi) = rows
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
                    (l.min(r[k]), h.max(r[k]))
                });
            hi - lo
        };
        let mut out = Vec::with_capacity(12);
        for (rows, block, scale) in [
            (p, 0..3, self.translation),
            (p, 3..6, self.rotation),
            (e, 0..3, self.position),
            (e, 3..6, self.axis),
        ] {
            let ranges: Vec<f64> = block.map(|k| range(rows, k)).collect();
            let widest = ranges.iter().copied().fold(0.0, f64::max);
            // A block without spread keeps its scale on every component.
            out.extend(ranges.iter().map(|r| {
                if widest > 0.0 {
                    scale * r / widest
                } else {
                    scale
                }
            }));
        }
        Ok(out)
    }
}

/// The tool ELM alone, run from random hand configurations at a few tool poses
/// ([`attractor_runs`]): where it converges, the tool's shape in the net.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AttractorConfig {
    /// The tool poses p (s in m, theta in rad); the preset: p = 0 and the tool moved by
    /// (+-2, +-1, 0) cm and turned by +-10 deg about the tool frame's z (a stick) or y (the
    /// wheel, [`AttractorConfig::tilting`]).
    pub tool_poses: Vec<[f64; 6]>,
    /// Starts per tool pose: positions uniform in the tool's box grown by `margin_m` (z within
    /// +-`margin_m`), grasp axes uniform on the sphere; 40.
    pub starts: usize,
    /// Margin around the tool's outline for the starts (m); 0.05.
    pub margin_m: f64,
    /// Steps per run; 400.
    pub steps: usize,
    /// A run ends on the tool within this distance (m); 0.01.
    pub within_m: f64,
    /// Seed of the starts; 31.
    pub seed: u64,
    /// Spacing of the flow field's grid (m); 0.02. The grid covers the starts' box in the
    /// nominal tool frame's x-y plane (z = 0).
    pub flow_spacing_m: f64,
}

impl AttractorConfig {
    /// [`AttractorConfig::standard`] with the tool turned about the tool frame's y instead of
    /// z: a wheel (in the x-y plane) turned about its own axis z looks the same, turned about y
    /// it tilts, which its side view (x-z, edge-on) shows. The wheel's preset.
    pub fn tilting() -> Self {
        let mut c = Self::standard();
        for p in &mut c.tool_poses {
            p.swap(4, 5);
        }
        c
    }

    /// The preset (field docs).
    pub fn standard() -> Self {
        let turn = 10f64.to_radians();
        Self {
            tool_poses: vec![
                [0.0; 6],
                [0.02, 0.01, 0.0, 0.0, 0.0, turn],
                [-0.02, -0.01, 0.0, 0.0, 0.0, -turn],
            ],
            starts: 40,
            margin_m: 0.05,
            steps: 400,
            within_m: 0.01,
            seed: 31,
            flow_spacing_m: 0.02,
        }
    }
}

/// The runs of [`attractor_runs`] at one tool pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttractorRun {
    /// The tool pose p.
    pub tool_pose: [f64; 6],
    /// Each run's positions (nominal tool frame, m) at every 4th step and the last.
    pub trajectories: Vec<Vec<[f64; 3]>>,
    /// Whether each run ended within `within_m` of the tool.
    pub ended_on_tool: Vec<bool>,
    /// The share that did.
    pub on_tool_rate: f64,
    /// The flow field (Fig. 6-style): `[x, y, dx, dy]`, one step of Eq. 2 from each point of
    /// the grid (nominal tool frame, z = 0, m), the grasp axis there set to the valid one
    /// nearest to the hand's rest grasp axis ([`Tool::nearest_grasp`] of the placed tool).
    pub flow: Vec<[f64; 4]>,
    /// The share of the flow field's steps that bring the hand nearer to the tool (its
    /// position error falls), among the grid points not already on it (within `within_m`).
    pub flow_toward_rate: f64,
}

/// Runs `tool_net` (a coupled model's, or [`train_whole_tool_net`]'s) from
/// `cfg.attractor.starts` random hand configurations at each of its tool poses, judged by the
/// tool's own geometry, and takes its flow field there ([`AttractorRun::flow`]; `arm`'s rest
/// grasp gives the grid's grasp axes).
///
/// # Errors
/// [`ToolUseError::Config`] for a tool pose that is not finite; the arm's FK errors.
pub fn attractor_runs(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    tool_net: &state_prediction::DynamicElm,
) -> Result<Vec<AttractorRun>, ToolUseError> {
    use rand::{RngExt, SeedableRng};
    let a = &cfg.attractor;
    let outline = cfg.tool.outline(&ToolConfig::NOMINAL);
    let half = |k: usize| outline.iter().map(|v| v[k].abs()).fold(0.0, f64::max) + a.margin_m;
    let (hx, hy) = (half(0), half(1));
    let (rest, _) = arm.grasp_of(arm.rest_posture())?;
    let rest_axis = cfg.placement.grasp_to_tool(&rest).axis;
    let grid = |h: f64| {
        let n = (2.0 * h / a.flow_spacing_m).floor() as usize;
        let first = -0.5 * n as f64 * a.flow_spacing_m;
        (0..=n).map(move |i| first + i as f64 * a.flow_spacing_m)
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed);
    a.tool_poses
        .iter()
        .map(|p| {
            let pose = ToolConfig::from_slice(p)
                .map_err(|e| ToolUseError::config("attractor.tool_poses", e.to_string()))?;
            let mut trial = tool_net.trial(p);
            let mut trajectories = Vec::with_capacity(a.starts);
            let mut ended = Vec::with_capacity(a.starts);
            for _ in 0..a.starts {
                let axis = glam::DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize_or(glam::DVec3::X);
                let mut x = [
                    rng.random_range(-hx..hx),
                    rng.random_range(-hy..hy),
                    rng.random_range(-a.margin_m..a.margin_m),
                    axis.x,
                    axis.y,
                    axis.z,
                ];
                let mut path = vec![[x[0], x[1], x[2]]];
                for k in 1..=a.steps {
                    trial.step(&mut x);
                    if k % 4 == 0 || k == a.steps {
                        path.push([x[0], x[1], x[2]]);
                    }
                }
                let end = stick_tool::Grasp::from_slice(&x);
                ended.push(end.is_ok_and(|g| cfg.tool.position_error(&pose, &g) <= a.within_m));
                trajectories.push(path);
            }
            let on = ended.iter().filter(|e| **e).count();
            let mut flow = Vec::new();
            let (mut off_tool, mut toward) = (0usize, 0usize);
            for x in grid(hx) {
                for y in grid(hy) {
                    let at = glam::DVec3::new(x, y, 0.0);
                    let d = cfg
                        .tool
                        .nearest_grasp(&pose, &stick_tool::Grasp::new(at, rest_axis))
                        .axis;
                    let mut s = [x, y, 0.0, d.x, d.y, d.z];
                    trial.step(&mut s);
                    flow.push([x, y, s[0] - x, s[1] - y]);
                    let before = cfg
                        .tool
                        .position_error(&pose, &stick_tool::Grasp::new(at, d));
                    if before > a.within_m {
                        off_tool += 1;
                        let after = glam::DVec3::new(s[0], s[1], s[2]);
                        let after = cfg
                            .tool
                            .position_error(&pose, &stick_tool::Grasp::new(after, d));
                        toward += usize::from(after < before);
                    }
                }
            }
            Ok(AttractorRun {
                tool_pose: *p,
                on_tool_rate: on as f64 / ended.len().max(1) as f64,
                trajectories,
                ended_on_tool: ended,
                flow,
                flow_toward_rate: toward as f64 / off_tool.max(1) as f64,
            })
        })
        .collect()
}

/// The graspable length (m) above which a polyline gets the wheel's tool ELM and data size in
/// [`PipelineConfig::preset_with_tool`] (R = 1000, 1500 samples) instead of the stick's (700,
/// 1000): 0.6 m, between the presets' sticks (0.4-0.5 m) and the wheel's rim (1.13 m).
pub const LARGE_TOOL_M: f64 = 0.6;

/// The tool pose range the presets serve and test: +-3 cm, +-10 deg.
fn preset_range() -> ToolConfigRange {
    ToolConfigRange {
        max_translation_m: 0.03,
        max_angle_rad: 10f64.to_radians(),
    }
}

/// How much wider than the served range the presets' training data reach: 1.5 times each
/// half-width, so that the served range's corners (every component at its bound) lie inside
/// the data rather than at their edge. What it is worth is measured in `docs/REPRODUCTION.md`
/// (`fixtures/configs/data_on_tested_range.json` turns it off).
pub const DATA_RANGE_FACTOR: f64 = 1.5;

/// The tool-pose range a model of `cfg` serves, recorded in its file's domain: the trials'
/// range within the data's ([`narrower`]), so that a pose called inside it lies inside what the
/// model was trained on and tested over.
pub fn served_range(cfg: &PipelineConfig) -> ToolConfigRange {
    narrower(cfg.trials.tool_range, cfg.data.tool_range)
}

/// Each half-width the smaller of `a`'s and `b`'s.
pub fn narrower(a: ToolConfigRange, b: ToolConfigRange) -> ToolConfigRange {
    ToolConfigRange {
        max_translation_m: a.max_translation_m.min(b.max_translation_m),
        max_angle_rad: a.max_angle_rad.min(b.max_angle_rad),
    }
}

/// The presets' data range for a served range: each half-width times [`DATA_RANGE_FACTOR`].
pub fn data_range_for(served: ToolConfigRange) -> ToolConfigRange {
    ToolConfigRange {
        max_translation_m: DATA_RANGE_FACTOR * served.max_translation_m,
        max_angle_rad: DATA_RANGE_FACTOR * served.max_angle_rad,
    }
}

impl PipelineConfig {
    /// The preset of one combination: `--arm` any [`ArmDescription::PRESETS`] name, `--tool`
    /// `stick` or `wheel` ([`ToolSpec::NAMES`], the arm's tool of that name:
    /// [`ToolSpec::named`]) or a tool file ([`ToolSpec::from_file`]), whose tool is used as it
    /// is; then [`PipelineConfig::preset_with_tool`].
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for an unknown arm or tool name, [`ToolUseError::ToolFile`] for
    /// a tool file refused.
    pub fn preset(arm: &str, tool: &str) -> Result<Self, ToolUseError> {
        Self::preset_with_tool(arm, ToolSpec::resolve_for(tool, arm)?)
    }

    /// The preset of one arm with `tool`:
    ///
    /// - Tools: the Panda's stick is 0.4 m long, 0.5 m in front of its base and 0.3 m up, level
    ///   and turned 45 deg from the base's x toward its y (where its solver keeps the two
    ///   approach families apart, `docs/frames.md`), the paper's inward thumbs with indifference
    ///   over the middle half; an iCub's stick is the paper's nominal one, 0.5 m long. The wheel
    ///   ([`Wheel::standard`], r = 0.18 m) stands upright facing the robot where the stick would
    ///   be: tool x (3 o'clock) to the robot's right (root +y on the iCub, whose front is -x; -y
    ///   on the Panda), tool y (12 o'clock) up, its axis toward the robot. A polyline is placed
    ///   as the stick: its tool frame is the stick's (on an iCub tool x along the robot's right,
    ///   z up).
    /// - Tool poses served and tested within +-3 cm and +-10 deg (the trials, the model file's
    ///   domain), the data drawn from [`DATA_RANGE_FACTOR`] (1.5) times that range, +-4.5 cm
    ///   and +-15 deg, so that the served range's corners lie inside the data; the trials also
    ///   at the range's 64 corners; 1000 samples for a stick, 1500 for the wheel
    ///   (seed 11).
    /// - The tool ELM: the preset of [`crate::coupled::tool_net_preset`] with R = 700 for a
    ///   stick and 1000 for the wheel (a rim of 1.13 m against a stick of 0.4-0.5 m), W_in
    ///   scales isotropic per block ([`ToolInputScales::standard`]), 2 approach sequences
    ///   ([`ApproachConfig::standard`]) and 3 grasp-axis sequences per sample (K = 20, row weight
    ///   0.1, [`GraspAxisSequences`]), the values of the embodied iCub stick's tool ELM. A
    ///   polyline gets the stick's R and samples if its graspable length is at most
    ///   [`LARGE_TOOL_M`] (0.6 m), the wheel's above; the stick's attractor poses.
    /// - The IK ELM: the paper's 7 local sequences, dt = 1, R = 800, 3 wide sequences with row
    ///   weight 0.3 and 2 approach sequences from the rest posture.
    /// - 100 trials per seed from rest (seed 21), seeds 1-3.
    ///
    /// What each choice is worth is measured in `docs/REPRODUCTION.md` ("Another arm and another
    /// tool"), each with a `--config` file under `fixtures/configs/tool-use/`; the polylines in
    /// `docs/tools.md`.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for an unknown arm.
    pub fn preset_with_tool(arm: &str, tool: ToolSpec) -> Result<Self, ToolUseError> {
        let panda = arm == "panda";
        if !ArmDescription::PRESETS.contains(&arm) {
            return Err(ToolUseError::config(
                "arm",
                format!(
                    "unknown arm `{arm}` (known: {})",
                    ArmDescription::PRESETS.join(", ")
                ),
            ));
        }
        // Where the tool goes, the robot's front and its right in the root frame.
        let (centre, front, right) = if panda {
            (
                glam::DVec3::new(0.5, 0.0, 0.3),
                glam::DVec3::X,
                glam::DVec3::NEG_Y,
            )
        } else {
            let nominal = Placement::paper();
            (nominal.stick_centre_m, glam::DVec3::NEG_X, glam::DVec3::Y)
        };
        let placement = match &tool {
            ToolSpec::Stick(_) | ToolSpec::Polyline(_) => Placement::through(
                centre,
                if panda {
                    glam::DVec3::new(1.0, 1.0, 0.0).normalize()
                } else {
                    glam::DVec3::Y
                },
                glam::DVec3::Z,
            )?,
            // Tool x (3 o'clock) to the robot's right and tool z toward the robot (against
            // its front), so tool y = z x x, the wheel's top, is up.
            ToolSpec::Wheel(_) => Placement::through(centre, right, -front)?,
        };
        Ok(Self {
            arm: arm.to_owned(),
            placement,
            ..Self::defaults(tool)
        })
    }

    /// The defaults for `tool` on any arm, every value but the arm's own (the `arm` field empty,
    /// the placement the paper's nominal stick pose, both to be set:
    /// [`setup`] sets them for an arm file and chooses a placement there): the values of the
    /// list in [`PipelineConfig::preset_with_tool`] (tool poses, data, both nets, trials, seeds,
    /// attractor runs), which hold for every arm.
    pub fn defaults(tool: ToolSpec) -> Self {
        let range = preset_range();
        let data_range = data_range_for(range);
        let mut tool_net = crate::coupled::tool_net_preset();
        let wheel = matches!(tool, ToolSpec::Wheel(_));
        let large = match &tool {
            ToolSpec::Stick(_) => false,
            ToolSpec::Wheel(_) => true,
            ToolSpec::Polyline(p) => p.graspable_length_m() > LARGE_TOOL_M,
        };
        tool_net.elm = tool_net.elm.with_n_hidden(if large { 1000 } else { 700 });
        let mut ik_net = SpConfig::paper().with_dt(1.0);
        ik_net.elm = ik_net.elm.with_n_hidden(800);
        Self {
            arm: String::new(),
            rest_posture: None,
            turn_centres_rad: None,
            tool,
            placement: Placement::paper(),
            data: GraspDataConfig {
                n_samples: if large { 1500 } else { 1000 },
                ..GraspDataConfig::standard(data_range, 11)
            },
            tool_net,
            tool_input_scales: Some(ToolInputScales::standard()),
            ik_net,
            ik_wide_family: Some(GaussianFamily {
                n_sequences: 3,
                n_steps: 5,
                weight: 0.3,
                variance: Variance::Isotropic(0.3),
                unit_blocks: Vec::new(),
            }),
            approach: ApproachConfig::standard(),
            morphology_family: Some(GraspAxisSequences {
                n_steps: 20,
                weight: 0.1,
                ..GraspAxisSequences::standard()
            }),
            coupled: CoupledConfig::standard(),
            ik_refinement: fine_ik_preset(),
            trials: GraspTrialConfig::standard(range, 21),
            seeds: vec![1, 2, 3],
            attractor: if wheel {
                AttractorConfig::tilting()
            } else {
                AttractorConfig::standard()
            },
            d2_margin_m: None,
            trials_from_d2: false,
            sweep: None,
        }
    }

    /// This config with the fields of `patch` (a JSON object) on top, at every depth: objects
    /// are merged field by field, any other value replaces the preset's. Unknown fields are
    /// errors.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] if the merged config does not deserialise (the message names
    /// the field).
    pub fn patched(&self, mut patch: serde_json::Value) -> Result<Self, ToolUseError> {
        expand_tool_range(&mut patch, "")?;
        crate::patch::patched(self, patch).map_err(|e| ToolUseError::config(e.field, e.reason))
    }

    /// Checks every part against the arm.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field.
    pub fn validate(&self, arm: &ArmDescription) -> Result<(), ToolUseError> {
        self.tool.validate("tool")?;
        self.placement.validate("placement")?;
        self.data.validate("data", arm.dof())?;
        self.approach.validate("approach")?;
        if let Some(t) = &self.tool_input_scales {
            t.validate()?;
        }
        if let Some(m) = &self.morphology_family {
            m.on(&self.tool)
                .validate(6, 6)
                .map_err(|e| ToolUseError::config("morphology_family", e.to_string()))?;
        }
        self.coupled.validate("coupled")?;
        if let Some(r) = &self.ik_refinement {
            r.validate("ik_refinement")?;
        }
        if let Some(w) = &self.ik_wide_family {
            w.validate(6, arm.dof())
                .map_err(|e| ToolUseError::config("ik_wide_family", e.to_string()))?;
        }
        self.d2_tool()?;
        if let Some(s) = &self.sweep {
            s.validate("sweep")?;
            if !matches!(self.tool, ToolSpec::Stick(_)) {
                return Err(ToolUseError::config(
                    "sweep",
                    format!(
                        "Fig. 9 left ramps e_1 along a stick; the tool is a {} (set null)",
                        self.tool.name()
                    ),
                ));
            }
        }
        self.trials.validate("trials", arm.dof())?;
        for (name, sp) in [("tool_net", &self.tool_net), ("ik_net", &self.ik_net)] {
            sp.validate()
                .map_err(|e| ToolUseError::config(name, e.to_string()))?;
        }
        if self.seeds.is_empty() {
            return Err(ToolUseError::config("seeds", "needs at least one seed"));
        }
        let a = &self.attractor;
        if a.starts == 0
            || a.steps == 0
            || !(a.margin_m.is_finite() && a.margin_m >= 0.0)
            || !(a.within_m.is_finite() && a.within_m > 0.0)
        {
            return Err(ToolUseError::config(
                "attractor",
                "needs starts, steps >= 1, a finite margin >= 0 and within_m > 0",
            ));
        }
        // At most 201 grid points per axis: the outline's box over the spacing.
        let extent = self
            .tool
            .outline(&ToolConfig::NOMINAL)
            .iter()
            .flat_map(|v| [v.x.abs(), v.y.abs()])
            .fold(0.0, f64::max)
            + a.margin_m;
        if !(a.flow_spacing_m.is_finite() && a.flow_spacing_m >= extent / 100.0) {
            return Err(ToolUseError::config(
                "attractor.flow_spacing_m",
                format!(
                    "must be finite and at least {:.4} m (201 points per axis), got {}",
                    extent / 100.0,
                    a.flow_spacing_m
                ),
            ));
        }
        Ok(())
    }
}

/// The arm of `cfg`: `cfg.arm`, a preset name or an arm file ([`crate::ArmSource::resolve`]),
/// built with `rest_posture` and `turn_centres_rad` if given (wide joints narrowed to one turn
/// about the centres, else the rest posture, [`crate::arm_file::one_turn_limits`]).
///
/// # Errors
/// [`ToolUseError::Arm`] for an unknown preset or a rest posture the arm refuses,
/// [`ToolUseError::ArmFile`] naming the file and the field for a bad arm file (its URDF's
/// refusals under `urdf`).
pub fn arm(cfg: &PipelineConfig) -> Result<ArmDescription, ToolUseError> {
    let mut source = crate::ArmSource::resolve(&cfg.arm)?;
    if let Some(c) = &cfg.turn_centres_rad {
        source = source.with_turn_centres_rad(c.clone());
    }
    if let Some(q) = &cfg.rest_posture {
        source = source.with_rest_posture_rad(q.clone());
    }
    source.build()
}

/// Trains the coupled model of network seed `seed` on `samples`; the model records its domain:
/// the tool, the data's tool-pose range and the trials' success rule.
///
/// # Errors
/// The training errors.
pub fn train(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    samples: &[GraspSample],
    seed: u64,
) -> Result<CoupledModel, ToolUseError> {
    train_split(cfg, arm, samples, samples, seed)
}

/// Trains the coupled model of network seed `seed` on a run's data: the tool ELM on D1, the IK
/// ELM and the fine IK stage on D2 ([`RunData::ik_samples`]).
///
/// # Errors
/// The training errors.
pub fn train_on(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    data: &RunData,
    seed: u64,
) -> Result<CoupledModel, ToolUseError> {
    train_split(cfg, arm, &data.d1, data.ik_samples(), seed)
}

/// [`train`] with the tool ELM on `tool_samples` (p, e) and the IK ELMs on `ik_samples` (e, q).
fn train_split(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    tool_samples: &[GraspSample],
    ik_samples: &[GraspSample],
    seed: u64,
) -> Result<CoupledModel, ToolUseError> {
    let samples = tool_samples;
    let families = crate::coupled::CoupledFamilies::new(
        &cfg.approach,
        arm,
        &cfg.placement,
        cfg.ik_wide_family.as_ref(),
        cfg.morphology_family,
        &cfg.tool,
    )?;
    let p: Vec<Vec<f64>> = samples.iter().map(GraspSample::p).collect();
    let e: Vec<Vec<f64>> = samples.iter().map(GraspSample::e_tool).collect();
    let tool_net = train_tool(cfg, &families.tool(), &p, &e, seed)?;
    let hands = ik_samples
        .iter()
        .map(GraspSample::e_root)
        .collect::<Vec<_>>();
    let postures = ik_samples.iter().map(|s| s.q.clone()).collect::<Vec<_>>();
    let ik_net =
        crate::coupled::train_ik_net(&cfg.ik_net, &families.ik(), &hands, &postures, seed)?;
    let model = CoupledModel::new(tool_net, ik_net, cfg.placement, cfg.coupled, arm)?
        .with_tool_outline(cfg.tool.outline(&ToolConfig::NOMINAL))
        .with_domain(crate::ModelDomain {
            tool: cfg.tool.clone(),
            tool_range: served_range(cfg),
            judge: cfg.trials.rule(),
        })?;
    model.with_trained_fine_ik(cfg.ik_refinement.as_ref(), &hands, &postures, seed)
}

/// The tool ELM of `cfg` (its input scales from the data) with `families` on (p, e).
fn train_tool(
    cfg: &PipelineConfig,
    families: &[&dyn SequenceFamily],
    p: &[Vec<f64>],
    e: &[Vec<f64>],
    seed: u64,
) -> Result<state_prediction::DynamicElm, ToolUseError> {
    let mut tool_cfg = cfg.tool_net.clone();
    if let Some(scales) = &cfg.tool_input_scales {
        tool_cfg.elm = tool_cfg
            .elm
            .with_input_weight_scales(scales.for_data(p, e)?);
    }
    crate::coupled::train_tool_net(&tool_cfg, families, p, e, seed)
}

/// The ChaCha8 stream of [`whole_tool_data`] (the arm's grasp data use streams 0..N).
pub const WHOLE_TOOL_STREAM: u64 = 1 << 40;

/// D1 of the tool alone, as the paper draws it (Sect. 4.1): `data.n_samples` tool poses uniform
/// in `data.tool_range`, each with a valid grasp anywhere on the tool, reachable by the arm or
/// not (seed `data.seed`, stream [`WHOLE_TOOL_STREAM`]); rows p and e, nominal tool frame.
pub fn whole_tool_data(cfg: &PipelineConfig) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(cfg.data.seed);
    rng.set_stream(WHOLE_TOOL_STREAM);
    stick_tool::sample_dataset(
        &cfg.tool,
        &cfg.data.tool_range,
        cfg.data.n_samples,
        &mut rng,
    )
    .into_iter()
    .map(|(p, g)| (p.to_array().to_vec(), g.to_array().to_vec()))
    .unzip()
}

/// The tool ELM of network seed `seed` trained on [`whole_tool_data`]: the tool's own shape in
/// a net, the closed rim of a wheel where the arm's data hold only the arc it reaches. The
/// coupled model's tool ELM with the grasp-axis sequences but no approach sequences (those
/// start at the arm's rest grasp).
///
/// # Errors
/// The training errors.
pub fn train_whole_tool_net(
    cfg: &PipelineConfig,
    seed: u64,
) -> Result<state_prediction::DynamicElm, ToolUseError> {
    let (p, e) = whole_tool_data(cfg);
    let morphology = cfg.morphology_family.map(|m| m.on(&cfg.tool));
    let families: Vec<&dyn SequenceFamily> = match &morphology {
        Some(m) => vec![m],
        None => Vec::new(),
    };
    train_tool(cfg, &families, &p, &e, seed)
}

/// One network seed's model and trials.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    /// The network seed.
    pub seed: u64,
    /// The trials' summary (success among the trials the oracle reaches, errors through FK).
    #[serde(flatten)]
    pub summary: GraspTrialSummary,
    /// Every trial, with the hand's FK position and axis in the root frame.
    pub trials: Vec<GraspTrial>,
    /// The trials at the 64 corners of the served range ([`corner_trials`], from rest), if
    /// `trials.corners`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corners: Option<GraspTrials>,
}

/// The grasp data of a run.
///
/// # Errors
/// [`ToolUseError::Generation`] if the arm reaches no grasp of the tool, the config errors.
pub fn generate_data(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
) -> Result<(Vec<GraspSample>, GraspDataStats), ToolUseError> {
    cfg.validate(arm)?;
    generate(arm, &cfg.tool, &cfg.placement, &cfg.data)
}

/// The grasp trials of one trained model from the rest posture (trial seed `trials.seed +
/// seed`), and at the range's corners if `trials.corners`.
///
/// # Errors
/// The trials' errors.
pub fn run_trials(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    model: &CoupledModel,
    seed: u64,
) -> Result<SeedRun, ToolUseError> {
    let trials_cfg = GraspTrialConfig {
        seed: cfg.trials.seed.wrapping_add(seed),
        ..cfg.trials.clone()
    };
    let trials =
        crate::trials::run_grasp_trials(model, arm, &cfg.tool, &trials_cfg, &StartPostures::Rest)?;
    let corners = corner_trials(cfg, arm, model, seed)?;
    Ok(SeedRun {
        seed,
        summary: GraspTrialSummary::of(&trials),
        trials,
        corners,
    })
}

/// The grasp data of a run: D1 for the tool ELM and, where [`PipelineConfig::d2_margin_m`]
/// widens the stick's zone, a D2 of its own for the IK ELMs.
#[derive(Clone, Debug)]
pub struct RunData {
    /// D1: the tool ELM's pairs (p, e), grasps the tool allows and the arm makes.
    pub d1: Vec<GraspSample>,
    /// How D1's draws went.
    pub d1_stats: GraspDataStats,
    /// D2 and how its draws went, when drawn apart from D1; `None`: D2 is D1.
    pub d2: Option<(Vec<GraspSample>, GraspDataStats)>,
}

impl RunData {
    /// The IK ELMs' samples: D2, or D1 where none was drawn apart.
    pub fn ik_samples(&self) -> &[GraspSample] {
        self.d2.as_ref().map_or(&self.d1, |(d, _)| d)
    }

    /// How the IK ELMs' samples were drawn.
    pub fn ik_stats(&self) -> &GraspDataStats {
        self.d2.as_ref().map_or(&self.d1_stats, |(_, s)| s)
    }
}

impl PipelineConfig {
    /// The tool D2 is drawn from when [`PipelineConfig::d2_margin_m`] is above 0: the stick with
    /// its zone of indifference that much wider on each side (at most the whole stick).
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for `d2_margin_m` not finite or negative, or set above 0 for a
    /// tool other than a stick.
    pub fn d2_tool(&self) -> Result<Option<ToolSpec>, ToolUseError> {
        let Some(margin) = self.d2_margin_m else {
            return Ok(None);
        };
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(ToolUseError::config(
                "d2_margin_m",
                format!("must be finite and >= 0, got {margin}"),
            ));
        }
        if margin == 0.0 {
            return Ok(None);
        }
        match &self.tool {
            ToolSpec::Stick(stick) => {
                let mut s = *stick;
                let m = &mut s.morphology;
                m.indifference_half_width_m =
                    (m.indifference_half_width_m + margin).min(0.5 * s.length_m);
                Ok(Some(ToolSpec::Stick(s)))
            }
            other => Err(ToolUseError::config(
                "d2_margin_m",
                format!(
                    "widens a stick's zone of indifference; a {} has no one zone to widen (set \
                     null)",
                    other.name()
                ),
            )),
        }
    }
}

/// Moves a config patch's `tool_range` (the tool-pose range a model serves) into the fields the
/// pipeline reads: `trials.tool_range` gets it, `data.tool_range` it widened by
/// [`DATA_RANGE_FACTOR`] (each half-width times 1.5, so that the served range's corners lie
/// inside the data, as in the presets), so that one key sets both and neither can drift from
/// it; `prefix` names the patch's place in a larger config (`"tool_use."`) for the error.
///
/// # Errors
/// [`ToolUseError::Config`] for a `tool_range` that is not a range (`max_translation_m`,
/// `max_angle_rad`), or next to a `data.tool_range` or `trials.tool_range` that differs from
/// what it sets there.
pub fn expand_tool_range(patch: &mut serde_json::Value, prefix: &str) -> Result<(), ToolUseError> {
    let Some(object) = patch.as_object_mut() else {
        return Ok(());
    };
    let Some(range) = object.remove("tool_range") else {
        return Ok(());
    };
    let served: ToolConfigRange = serde_json::from_value(range.clone()).map_err(|e| {
        ToolUseError::config(
            format!("{prefix}tool_range"),
            format!("not a range (`max_translation_m`, `max_angle_rad`): {e}"),
        )
    })?;
    let widened = serde_json::to_value(data_range_for(served))
        .map_err(|e| ToolUseError::config(format!("{prefix}tool_range"), e.to_string()))?;
    for (part, value) in [("data", widened), ("trials", range)] {
        let entry = object
            .entry(part)
            .or_insert_with(|| serde_json::Value::Object(serde_json::Map::new()));
        let Some(inner) = entry.as_object_mut() else {
            continue;
        };
        match inner.get("tool_range") {
            Some(v) if *v != value => {
                return Err(ToolUseError::config(
                    format!("{prefix}tool_range"),
                    format!(
                        "sets `{prefix}{part}.tool_range` to {value}; the file says otherwise \
                         ({v})"
                    ),
                ));
            }
            _ => {
                inner.insert("tool_range".to_owned(), value);
            }
        }
    }
    Ok(())
}

/// The grasp data of a run: D1 and, where [`PipelineConfig::d2_margin_m`] asks, D2 from the
/// widened stick, both with the same draws config (D2's solved after D1's).
///
/// # Errors
/// [`ToolUseError::Generation`] if the arm reaches no grasp of the tool, the config errors.
pub fn generate_run_data(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
) -> Result<RunData, ToolUseError> {
    let (d1, d1_stats) = generate_data(cfg, arm)?;
    let d2 = match cfg.d2_tool()? {
        Some(tool) => Some(generate(arm, &tool, &cfg.placement, &cfg.data)?),
        None => None,
    };
    Ok(RunData { d1, d1_stats, d2 })
}

/// A set of grasp trials: where they started, the numbers and every trial.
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

/// The grasp trials of one trained model from `starts` (trial seed `trials.seed + seed`),
/// named `start`.
///
/// # Errors
/// The trials' errors.
pub fn run_trials_from(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    model: &CoupledModel,
    seed: u64,
    start: &str,
    starts: &StartPostures,
) -> Result<GraspTrials, ToolUseError> {
    let trials_cfg = GraspTrialConfig {
        seed: cfg.trials.seed.wrapping_add(seed),
        ..cfg.trials.clone()
    };
    let trials = crate::trials::run_grasp_trials(model, arm, &cfg.tool, &trials_cfg, starts)?;
    Ok(GraspTrials {
        start: start.to_owned(),
        summary: GraspTrialSummary::of(&trials),
        trials,
    })
}

/// The trials from rest at the 64 corners of `trials.tool_range`
/// ([`crate::trials::run_corner_trials`], trial seed `trials.seed + seed`), if
/// `trials.corners`; named [`TRIAL_STARTS`]`[2]`.
///
/// # Errors
/// The trials' errors.
pub fn corner_trials(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    model: &CoupledModel,
    seed: u64,
) -> Result<Option<GraspTrials>, ToolUseError> {
    if !cfg.trials.corners {
        return Ok(None);
    }
    let trials_cfg = GraspTrialConfig {
        seed: cfg.trials.seed.wrapping_add(seed),
        ..cfg.trials.clone()
    };
    let trials =
        crate::trials::run_corner_trials(model, arm, &cfg.tool, &trials_cfg, &StartPostures::Rest)?;
    Ok(Some(GraspTrials {
        start: TRIAL_STARTS[2].to_owned(),
        summary: GraspTrialSummary::of(&trials),
        trials,
    }))
}

/// What [`run_seed`] runs for one trained model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedTrials {
    /// Grasp trials from the rest posture.
    pub grasp_trials: GraspTrials,
    /// Grasp trials from postures of D2 (drawn uniformly), if [`PipelineConfig::trials_from_d2`].
    pub grasp_trials_from_d2: Option<GraspTrials>,
    /// Fig. 9 left in the arm, if [`PipelineConfig::sweep`].
    pub fig9_left_arm: Option<ArmSweepResult>,
    /// Grasp trials from the rest posture at the 64 corners of the trials' range
    /// ([`crate::trials::run_corner_trials`]), if `trials.corners`.
    pub grasp_trials_corners: Option<GraspTrials>,
}

/// The start names of [`run_seed`]'s trials: from rest, from D2, from rest at the range's
/// corners.
pub const TRIAL_STARTS: [&str; 3] = [
    "rest posture",
    "random postures of D2",
    "rest posture, the 64 corners of the tool-pose range",
];

/// Everything a run asks of one trained model, in this order: the grasp trials from rest, from
/// D2's postures ([`PipelineConfig::trials_from_d2`]), Fig. 9 left in the arm
/// ([`PipelineConfig::sweep`], on the stick at p = 0), the trials at the range's corners
/// (`trials.corners`).
///
/// # Errors
/// The errors of the trials and the sweep.
pub fn run_seed(
    cfg: &PipelineConfig,
    arm: &ArmDescription,
    data: &RunData,
    model: &CoupledModel,
    seed: u64,
) -> Result<SeedTrials, ToolUseError> {
    let grasp_trials =
        run_trials_from(cfg, arm, model, seed, TRIAL_STARTS[0], &StartPostures::Rest)?;
    let grasp_trials_from_d2 = if cfg.trials_from_d2 {
        let d2 = StartPostures::OneOf(data.ik_samples().iter().map(|s| s.q.clone()).collect());
        Some(run_trials_from(
            cfg,
            arm,
            model,
            seed,
            TRIAL_STARTS[1],
            &d2,
        )?)
    } else {
        None
    };
    let fig9_left_arm = match (&cfg.sweep, &cfg.tool) {
        (Some(sweep), ToolSpec::Stick(stick)) => {
            Some(crate::arm_sweep::run_model_sweep(sweep, model, arm, stick)?)
        }
        (Some(_), other) => {
            return Err(ToolUseError::config(
                "sweep",
                format!(
                    "Fig. 9 left ramps e_1 along a stick; the tool is a {}",
                    other.name()
                ),
            ));
        }
        (None, _) => None,
    };
    let grasp_trials_corners = corner_trials(cfg, arm, model, seed)?;
    Ok(SeedTrials {
        grasp_trials,
        grasp_trials_from_d2,
        fig9_left_arm,
        grasp_trials_corners,
    })
}
