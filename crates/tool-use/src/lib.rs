//! `tool-use`: tool use on a robot arm. A tool ELM and an inverse-kinematics ELM, both trained
//! by state prediction, are coupled (paper Eq. 6-8): given a tool pose p, the tool ELM's state
//! converges to a valid grasp e = (position, grasp axis) on the tool, and the IK ELM,
//! parametrised by that state, converges to joint angles q that put the hand there.
//!
//! The crate knows arms only as [`ArmDescription`] values (a URDF chain, optional linear joint
//! constraints, the hand's grasp and point axes, an optional body frame, a classifier of the
//! solution families, rest and typical postures) and tools only through the [`stick_tool::Tool`] trait, so another arm or
//! another tool is a new value, not a code change:
//!
//! - [`CoupledModel::grasp`]: a tool pose p and the robot's current posture q0 in, the grasp,
//!   the joint angles, the steps and whether both nets converged out (Eq. 7-8 through
//!   [`state_prediction::Cascade`], the IK state held inside the joint limits), then, for a
//!   model with one, its [`FineIk`] stage: a second IK ELM of the paper's local sequences that
//!   polishes the posture toward the chosen grasp within a trust radius (beyond the paper);
//! - [`data::generate`]: training data drawn from what the tool asks for and solved by the
//!   ground-truth cartesian solver in the drawn solution family (D1 and D2 in one pass);
//! - [`trials::run_grasp_trials`]: the model judged only through the FK of the joint angles it
//!   returns, beside an oracle (the solver asked for the same final grasp);
//! - [`graspability::scan_line`]: where an arm can hold a placed stick, per thumb direction;
//! - [`bimanual`]: both hands on one tool, a bimanual tool ELM (e in R^12) and one IK ELM per
//!   arm ([`bimanual::BimanualModel::grasp`]), its data and its trials;
//! - [`pipeline`]: one arm preset and one tool ([`pipeline::ToolSpec`]: a stick, a wheel or a
//!   polyline, by name or from a tool file) end to end, the library side of `cargo xtask
//!   tool-use`; [`ApproachConfig`]: the approach sequences from the rest posture that both nets
//!   train with; [`GraspAxisSequences`]: the sequences that teach a tool ELM the tool's thumb
//!   morphology, for any tool; [`ExtraFamily`]: an extra sequence family as a config names it
//!   (Gaussian or grasp-axis).
//! - [`serve`]: a model file answering grasp requests (the `grasp` binary, `docs/grasp.md`),
//!   every answer judged through FK against the tool the file records ([`ModelDomain`]);
//! - [`pipeline`]: one arm preset and one tool ([`pipeline::ToolSpec`]: a stick or a wheel)
//!   end to end, the library side of `cargo xtask tool-use`; [`ApproachConfig`]: the approach
//!   sequences from the rest posture that both nets train with; [`GraspAxisSequences`]: the
//!   sequences that teach a tool ELM the tool's thumb morphology, for any tool;
//!   [`ExtraFamily`]: an extra sequence family as a config names it (Gaussian or grasp-axis).
//!
//! Deliberately ignored: the paper's protocols (they live in `hysteresis-experiments`),
//! dynamics and contact (a grasp is a hand pose), plotting.
//!
//! # Example
//! Grasp data for the iCub left arm on a short stick, two small nets, one grasp:
//! ```
//! use tool_use::glam::DVec3;
//! use tool_use::stick_tool::{GraspMorphology, Stick, ToolConfigRange};
//! use tool_use::state_prediction::SpConfig;
//! use tool_use::{ArmDescription, CoupledConfig, CoupledModel, Placement};
//!
//! let arm = ArmDescription::icub_left_v2()?;
//! let axis = DVec3::new(-0.13, 0.48, -0.87).normalize();
//! let placement = Placement::through(DVec3::new(-0.191, -0.378, 0.065), axis, DVec3::X)?;
//! let stick = Stick { length_m: 0.1, morphology: GraspMorphology { indifference_half_width_m: 0.05, ..GraspMorphology::paper() } };
//! let range = ToolConfigRange { max_translation_m: 0.01, max_angle_rad: 0.05 };
//! let mut cfg = tool_use::data::GraspDataConfig::standard(range, 1);
//! cfg.n_samples = 40;
//! let (samples, _stats) = tool_use::data::generate(&arm, &stick, &placement, &cfg)?;
//!
//! let mut sp = SpConfig::paper().with_dt(1.0);
//! sp.elm = sp.elm.with_n_hidden(40);
//! let rows = |f: &dyn Fn(&tool_use::data::GraspSample) -> Vec<f64>| samples.iter().map(f).collect::<Vec<_>>();
//! let tool_net = tool_use::coupled::train_tool_net(&sp.clone().with_unit_block(3..6), &[], &rows(&|s| s.p()), &rows(&|s| s.e_tool()), 1)?;
//! let ik_net = tool_use::coupled::train_ik_net(&sp, &[], &rows(&|s| s.e_root()), &rows(&|s| s.q.clone()), 1)?;
//! let model = CoupledModel::new(tool_net, ik_net, placement, CoupledConfig::standard(), &arm)?;
//!
//! // Start from a posture of the data; the joints come back inside the limits and constraints.
//! let out = model.grasp(&arm, &[0.0; 6], &samples[0].q)?;
//! assert_eq!(out.q.len(), 7);
//! assert!(arm.contains(&out.q));
//! let (hand, _) = arm.grasp_of(&out.q)?; // judge the arm through FK, not the net's state
//! assert!(hand.position.is_finite());
//! # Ok::<(), tool_use::ToolUseError>(())
//! ```
//!
//! # Features
//! `cli` (default): the `grasp` binary (`cargo run --release -p tool-use --bin grasp -- --model
//! FILE`), with its command-line dependencies clap and anyhow; a library user that needs no
//! binary turns default features off and compiles neither. The crates whose types appear in the API are re-exported (`faer`, `glam`, `rand`,
//! `rand_chacha`, `icub_kinematics`, `state_prediction`, `stick_tool`).

pub mod along_axis;
pub mod approach;
pub mod arm;
pub mod arm_file;
pub mod arm_sweep;
pub mod bimanual;
pub mod choose;
pub mod coupled;
pub mod data;
pub mod domain;
mod error;
pub mod families;
pub mod grasp_axis;
pub mod graspability;
pub mod patch;
pub mod pipeline;
pub mod placement;
pub mod serve;
pub mod trials;

pub use along_axis::AlongAxisSequences;
pub use approach::ApproachConfig;
pub use arm::{ArmDescription, BodyFrame, FamilyClassifier, HandAxes};
pub use arm_file::{ArmSource, ArmSpec, FamiliesSpec};
pub use coupled::{
    CoupledConfig, CoupledModel, FineIk, FineIkConfig, GraspOutcome, GraspStage, GraspStep,
};
pub use domain::ModelDomain;
pub use error::ToolUseError;
pub use families::ExtraFamily;
pub use grasp_axis::GraspAxisSequences;
pub use placement::Placement;

// The crates whose types appear in this API, re-exported so a user need not guess versions.
pub use faer;
pub use glam;
pub use icub_kinematics;
pub use rand;
pub use rand_chacha;
pub use state_prediction;
pub use stick_tool;
