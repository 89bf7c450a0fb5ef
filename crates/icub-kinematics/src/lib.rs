//! Serial-chain kinematics from URDF, and the iCub's arms as presets.
//!
//! - [`Chain`]: a serial chain between two links of any URDF (revolute, continuous, prismatic
//!   and fixed joints), with allocation-free forward kinematics ([`Chain::forward`],
//!   [`Chain::forward_all`]) and the analytic geometric Jacobian ([`Chain::jacobian`]).
//! - [`Kinematics`]: the small trait the solver needs; [`Chain`] implements it.
//! - [`solve`]: a deterministic cartesian solver (damped least squares with adaptive damping,
//!   joint limits, [`LinearConstraints`], a null-space [`RestPosture`], seeded restarts, and a
//!   [`Priority::PositionFirst`] mode like the iCub's own solver) for full poses, one tip axis
//!   direction ([`Orientation::Axis`], the paper's e = (p, d)) or positions.
//! - [`icub`]: iKin's left and right arm v2 DH models as generated URDF fixtures (torso blocked,
//!   7 joints, or released, 10 joints), their extra constraints, the hands' axes and the
//!   upper/lower solution families of the paper's Sect. 4.2.
//!
//! Units are SI and radians. Poses are glam `DAffine3`: `matrix3` maps tip-frame vectors to
//! base-frame vectors, `translation` is the tip origin in the base frame.
//!
//! What it deliberately ignores: dynamics, inertia, geometry and collisions, mimic couplings
//! (a mimic joint is an independent joint), velocity and effort limits, gazebo, sensor and
//! transmission blocks. There is nothing about learning in this crate.
//!
//! ```
//! use icub_kinematics::{icub, solve, IkTarget, SolverConfig};
//!
//! let arm = icub::left_arm_v2()?;
//! assert_eq!(arm.joint_names(), icub::LEFT_ARM_JOINTS);
//! let hanging = arm.forward(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])?;
//! // With the arm hanging, the fingers (hand x) point down.
//! assert!((hanging.matrix3.x_axis.z + 1.0).abs() < 1e-9);
//!
//! // Reach a pose of another configuration, within iKin's joint constraints.
//! let goal = arm.forward(&[-0.6, 0.5, 0.2, 1.0, 0.0, -0.3, 0.1])?;
//! let cfg = icub::left_arm_v2_solver_config();
//! let solution = solve(&arm, &IkTarget::pose(&goal), &[0.0; 7], &cfg)?;
//! assert!(solution.converged);
//! assert!(icub::left_arm_v2_constraints().is_satisfied(&solution.q, 1e-9));
//! # Ok::<(), icub_kinematics::KinematicsError>(())
//! ```
//!
//! Features: none. Configs and results derive serde's `Serialize` and `Deserialize`.
//!
//! Examples: `cargo run --release -p icub-kinematics --example fk -- --urdf FILE --base LINK
//! --tip LINK` and `--example ik` read JSON lines and print one JSON line per input line.

#![warn(missing_docs)]

mod chain;
mod constraints;
mod error;
mod hand_frame;
pub mod icub;
mod simd;
mod solver;
mod trig;
mod urdf_text;

pub use chain::{Chain, JointKind, JointLimits};
pub use constraints::{LinearConstraint, LinearConstraints};
pub use error::KinematicsError;
pub use hand_frame::tilted_grasp_frame;
pub use solver::{IkSolution, IkTarget, Orientation, Priority, RestPosture, SolverConfig, solve};

use glam::DAffine3;

/// What the solver needs from a robot: any serial kinematics with box joint limits.
/// Implemented by [`Chain`]; tests implement it for an analytic arm.
pub trait Kinematics {
    /// Number of joints (the length of every `q`).
    fn dof(&self) -> usize;
    /// Per-joint box limits (length [`Kinematics::dof`]).
    fn limits(&self) -> &[JointLimits];
    /// Tip pose in the base frame.
    ///
    /// # Errors
    /// For a `q` of the wrong length or with non-finite values.
    fn forward(&self, q: &[f64]) -> Result<DAffine3, KinematicsError>;
    /// Geometric Jacobian into `jacobian` (one `[linear; angular]` column per joint, base frame)
    /// and the tip pose.
    ///
    /// # Errors
    /// For a `q` or buffer of the wrong length, or a non-finite `q`.
    fn jacobian(&self, q: &[f64], jacobian: &mut [[f64; 6]]) -> Result<DAffine3, KinematicsError>;
}
