//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in this crate. Numerical non-convergence of the solver is *not*
/// an error: [`crate::IkSolution::converged`] reports it together with the best `q` found.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file `{path}`: {source}")]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not a URDF document urdf-rs can parse.
    #[error("malformed URDF: {message}")]
    MalformedUrdf {
        /// The parser's message.
        message: String,
    },
    /// A link named as base or tip does not exist in the robot.
    #[error("link `{link}` not found in robot `{robot}` ({n_links} links)")]
    MissingLink {
        /// The missing link's name.
        link: String,
        /// The robot's name.
        robot: String,
        /// How many links the robot has.
        n_links: usize,
    },
    /// The tip link is not a descendant of the base link.
    #[error("no kinematic path from `{base}` down to `{tip}`")]
    NoPath {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// The URDF tree is not a tree (a link with two parents, or a cycle).
    #[error("link `{link}` is the child of more than one joint (`{first}`, `{second}`)")]
    NotATree {
        /// The link with two parents.
        link: String,
        /// One parent joint.
        first: String,
        /// The other parent joint.
        second: String,
    },
    /// A joint on the path has a type this crate does not model (floating, planar, spherical).
    #[error("joint `{joint}` has unsupported type `{joint_type}`")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// The URDF type, e.g. `floating`.
        joint_type: String,
    },
    /// A number in the URDF or in an input is NaN or infinite.
    #[error("`{context}`: {field} is not finite ({value})")]
    NonFinite {
        /// Joint name or input name.
        context: String,
        /// Which value (e.g. `origin xyz`, `axis`, `q[3]`).
        field: String,
        /// The offending value.
        value: f64,
    },
    /// A movable joint's axis has zero length.
    #[error("joint `{joint}` has a zero axis")]
    ZeroAxis {
        /// The joint's name.
        joint: String,
    },
    /// A movable joint's lower limit is above its upper limit.
    #[error("joint `{joint}`: lower limit {lower} is above upper limit {upper}")]
    InvalidLimits {
        /// The joint's name.
        joint: String,
        /// Lower limit (rad or m).
        lower: f64,
        /// Upper limit (rad or m).
        upper: f64,
    },
    /// A joint vector (or a buffer) has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    WrongJointCount {
        /// What was passed (`q`, `seed`, `jacobian buffer`, ...).
        what: &'static str,
        /// The chain's requirement.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A solver configuration value is out of its domain.
    #[error("invalid solver config: {field} {message}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A target is not usable (non-unit axis, non-orthonormal rotation, ...).
    #[error("invalid target: {message}")]
    InvalidTarget {
        /// What is wrong with it.
        message: String,
    },
}
