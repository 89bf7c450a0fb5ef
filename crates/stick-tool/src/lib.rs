//! `stick-tool`: the geometry of a hand-held tool, and the paper's 1 m stick.
//!
//! A tool is a rigid body placed by a *tool configuration* p = (s, θ) (paper Sect. 3.1): a
//! translation `s` and a roll-pitch-yaw rotation `θ` about the *nominal tool frame's* x, y, z
//! axes. A tool defines which hand configurations e = (position, grasp axis) are valid grasps
//! (the constraint C(p) of Eq. 6), how to sample one, and how far a hand configuration is from
//! the nearest valid one. The [`Tool`] trait holds exactly that, so that another tool (a steering
//! wheel, a hammer) needs no change elsewhere.
//!
//! [`Stick`] is the paper's tool (Sect. 4.1): a segment of length 1 m on the tool frame's x axis,
//! from -0.5 m (its *left end*) to +0.5 m (its *right end*), with the grasp *morphology* of the
//! paper: at the left end the thumb must point toward the right end (grasp axis d = +x), at the
//! right end toward the left end (d = -x), and in the *range of indifference* in between both
//! directions are valid.
//!
//! [`BimanualStick`] is a stick held with both hands: a zone per hand and the thumb of each
//! pointing away from the other hand; each hand's view ([`HandOnStick`]) is a [`Tool`].
//!
//! [`Wheel`] is the paper's other example tool (its introduction): a steering wheel's rim,
//! grasped with the axis tangent to it and the thumb up along the rim on either side
//! ([`wheel`]).
//!
//! [`Polyline`] is a general tool read from a file: a polyline of grasp segments, open or
//! closed, the grasp axis along each segment and a thumb rule per segment ([`polyline`]), so
//! that a hook or an L-shaped handle needs no code.
//!
//! [`sample_dataset`] draws D1 for any [`Tool`]: tool configurations uniform in a range, one
//! valid grasp each.
//!
//! Deliberately ignored: robots, joint angles, neural networks, the robot's root frame. Pairing
//! a grasp with an arm happens where tool and robot meet (`hysteresis-experiments`).
//!
//! # Example
//! ```
//! use glam::DVec3;
//! use rand::SeedableRng;
//! use rand_chacha::ChaCha8Rng;
//! use stick_tool::{Grasp, Solution, Stick, Tool, ToolConfig};
//!
//! let stick = Stick::paper();
//! let mut rng = ChaCha8Rng::seed_from_u64(7);
//! // Move the stick 5 cm to the left and roll it by 20 degrees about its own axis.
//! let p = ToolConfig::new(DVec3::new(-0.05, 0.0, 0.0), DVec3::new(20f64.to_radians(), 0.0, 0.0));
//! let grasp = stick.sample_grasp(&p, &mut rng);
//! assert!(stick.position_error(&p, &grasp) < 1e-12);
//! assert!(stick.orientation_error(&p, &grasp) < 1e-12);
//!
//! // A hand 2 cm above the stick centre, thumb toward the left end.
//! let hand = Grasp::new(DVec3::new(-0.05, 0.0, 0.02), DVec3::NEG_X);
//! assert!((stick.position_error(&p, &hand) - 0.02).abs() < 1e-12);
//! assert_eq!(stick.solution_of(&p, &hand), Solution::Left);
//! ```
//!
//! # Features
//! None. Every type that a config or a result record holds is `serde`-serialisable.

mod bimanual;
mod config;
pub mod polyline;
mod stick;
pub mod wheel;

pub use bimanual::{BimanualStick, Hand, HandOnStick};
pub use config::{ToolConfig, ToolConfigRange};
pub use polyline::{Polyline, Segment, ThumbRule};
pub use stick::{Allowed, EndThumbs, GraspMorphology, Solution, Stick};
pub use wheel::{RimAllowed, RimDirection, Wheel, WheelMorphology};

use glam::DVec3;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A hand configuration e = (p, d) of one hand (paper Eq. 5): the hand's centre point and the
/// unit grasp axis (its sign is the thumb's direction).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Hand centre point p^L (m).
    pub position: DVec3,
    /// Unit grasp axis d^L (thumb direction).
    pub axis: DVec3,
}

impl Grasp {
    /// A grasp from a position and an axis; the axis is used as given (not normalised).
    pub fn new(position: DVec3, axis: DVec3) -> Self {
        Self { position, axis }
    }

    /// The six numbers (p1, p2, p3, d1, d2, d3), the layout of the tool ELM's state.
    pub fn to_array(&self) -> [f64; 6] {
        let (p, d) = (self.position, self.axis);
        [p.x, p.y, p.z, d.x, d.y, d.z]
    }

    /// A tool ELM's state as a grasp, as it is: a diverged run's NaN stays NaN, for the error
    /// functions to judge (see [`Grasp::from_slice`] for checked input).
    pub fn from_array(e: [f64; 6]) -> Self {
        Self::new(DVec3::new(e[0], e[1], e[2]), DVec3::new(e[3], e[4], e[5]))
    }

    /// The inverse of [`Grasp::to_array`], checked.
    ///
    /// # Errors
    /// [`ToolError::WrongLength`] unless `v` has six entries, [`ToolError::NonFinite`] if one is
    /// NaN or infinite.
    pub fn from_slice(v: &[f64]) -> Result<Self, ToolError> {
        let v = finite6(v, "grasp")?;
        Ok(Self::new(
            DVec3::new(v[0], v[1], v[2]),
            DVec3::new(v[3], v[4], v[5]),
        ))
    }
}

/// A rigid tool whose valid grasps depend on its configuration p.
///
/// Implementors define the constraint set C(p) of the paper's Eq. 6 for one hand: how to draw a
/// valid grasp and how far a hand configuration is from being one.
pub trait Tool {
    /// Draws one valid grasp for configuration `config`, in the nominal tool frame.
    fn sample_grasp<R: Rng + ?Sized>(&self, config: &ToolConfig, rng: &mut R) -> Grasp;

    /// Distance (m) from the grasp's position to the nearest point a hand may hold.
    fn position_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64;

    /// Angle (rad) between the grasp axis and the nearest valid grasp direction, ignoring the
    /// thumb's sign where the tool allows both.
    fn orientation_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64;

    /// Whether the grasp's thumb direction is one the tool's morphology allows at the grasp's
    /// nearest point of the tool.
    fn allows(&self, config: &ToolConfig, grasp: &Grasp) -> bool;

    /// The valid grasp nearest to `grasp`: the tool's holdable point nearest to its position,
    /// with the grasp axis there that the morphology allows, of two allowed ones the one nearer
    /// to `grasp.axis` (where the tool's error functions give 0 and [`Tool::allows`] true).
    fn nearest_grasp(&self, config: &ToolConfig, grasp: &Grasp) -> Grasp;

    /// The tool's outline placed by `config`, a polyline through the part a hand may hold (for
    /// drawings and result files): a stick's two ends, a wheel's closed rim.
    fn outline(&self, config: &ToolConfig) -> Vec<DVec3>;
}

/// The angle (rad, in [0, π/2]) between `axis` and the line along the unit vector `line`,
/// either sign of `axis`; a zero or non-finite `axis` gives π/2. atan2 of (|cross|, |dot|) is
/// accurate near 0, unlike acos.
pub(crate) fn angle_to_line(axis: DVec3, line: DVec3) -> f64 {
    let n = axis.length();
    if n == 0.0 || !n.is_finite() {
        return std::f64::consts::FRAC_PI_2;
    }
    let c = (axis.dot(line).abs() / n).min(1.0);
    let s = axis.cross(line).length() / n;
    s.atan2(c)
}

/// Draws D1 (paper Sect. 4.1) for any tool: `n` tool configurations uniform in `range`, each
/// with one valid grasp from [`Tool::sample_grasp`], drawn in that order from `rng` (so the same
/// seed gives the same samples, whatever the tool's type).
///
/// ```
/// use rand::SeedableRng;
/// use stick_tool::{Stick, Tool, ToolConfigRange, sample_dataset};
///
/// let stick = Stick::paper();
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let d1 = sample_dataset(&stick, &ToolConfigRange::paper(), 100, &mut rng);
/// assert_eq!(d1.len(), 100);
/// assert!(d1.iter().all(|(p, g)| stick.position_error(p, g) < 1e-12));
/// ```
pub fn sample_dataset<T: Tool + ?Sized, R: Rng + ?Sized>(
    tool: &T,
    range: &ToolConfigRange,
    n: usize,
    rng: &mut R,
) -> Vec<(ToolConfig, Grasp)> {
    (0..n)
        .map(|_| {
            let config = range.sample(rng);
            let grasp = tool.sample_grasp(&config, rng);
            (config, grasp)
        })
        .collect()
}

/// Errors of this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ToolError {
    /// A slice had the wrong number of entries.
    #[error("{what}: expected {expected} numbers, found {found}")]
    WrongLength {
        /// What was being read.
        what: &'static str,
        /// The required length.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A number was NaN or infinite.
    #[error("{what}: entry {index} is not finite ({value})")]
    NonFinite {
        /// What was being read.
        what: &'static str,
        /// The index of the offending entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A geometric parameter is out of its valid domain.
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// The field's name.
        field: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// A parameter of a tool with lists (a [`Polyline`]) is out of its valid domain; the field
    /// is its path, e.g. `points[3]`.
    #[error("invalid {field}: {reason}")]
    InvalidField {
        /// The field's path, e.g. `points[3]` or `segments`.
        field: String,
        /// Why it is invalid.
        reason: String,
    },
}

/// Checks that `v` has six finite entries.
fn finite6<'a>(v: &'a [f64], what: &'static str) -> Result<&'a [f64], ToolError> {
    if v.len() != 6 {
        return Err(ToolError::WrongLength {
            what,
            expected: 6,
            found: v.len(),
        });
    }
    if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(ToolError::NonFinite { what, index, value });
    }
    Ok(v)
}
