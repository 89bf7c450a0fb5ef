//! `tool-use`: tool use on a robot arm. A tool ELM and an inverse-kinematics ELM, both trained
//! by state prediction, are coupled (paper Eq. 6-8): given a tool pose p, the tool ELM's state
//! converges to a valid grasp e = (position, grasp axis) on the tool, and the IK ELM,
//! parametrised by that state, converges to joint angles q that put the hand there.
//!
//! WORK IN PROGRESS.

pub mod arm;
pub mod coupled;
pub mod data;
mod error;
pub mod graspability;
pub mod placement;
pub mod trials;

pub use arm::{ArmDescription, FamilyClassifier, HandAxes};
pub use coupled::{CoupledConfig, CoupledModel, GraspOutcome};
pub use error::ToolUseError;
pub use placement::Placement;

// The crates whose types appear in this API, re-exported so a user need not guess versions.
pub use faer;
pub use glam;
pub use icub_kinematics;
pub use rand;
pub use rand_chacha;
pub use state_prediction;
pub use stick_tool;
