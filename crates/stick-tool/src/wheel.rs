//! A steering wheel: a ring held on its rim, the grasp axis tangent to the rim.
//!
//! The rim is a circle of radius `radius_m` about the tool frame's origin in its x-y plane
//! (the wheel's axis is the tool frame's z). A rim point is named by its angle φ about +z from
//! +x: `c(φ) = r (cos φ, sin φ, 0)`, and its tangent `t(φ) = (-sin φ, cos φ, 0)` points the way φ
//! grows. Tool frame +y is the wheel's *top* (12 o'clock, φ = 90°), -y its bottom, +x its
//! right side (3 o'clock) and -x its left side (9 o'clock), as a driver facing the wheel along
//! -z sees it.
//!
//! # Morphology
//! A driver's grip: on either side of the wheel the thumb lies along the rim pointing *up*,
//! toward 12 o'clock (d · y > 0); in a sector of half-angle `indifference_half_angle_rad` about
//! the top and about the bottom, where "up along the rim" turns into sideways, both thumb
//! directions are allowed. The two constrained sides are the wheel's counterpart of the stick's
//! end zones: going round the rim from the right side to the left over the top, the allowed
//! thumb turns from +t to -t, and a tool ELM trained on these grasps has to switch there. The
//! default (30°) leaves two thirds of each side constrained.

use glam::DVec3;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::{Grasp, Tool, ToolConfig, ToolError};

/// Default rim radius (m): 0.18, a wheel of 36 cm diameter, the size of a small car's
/// steering wheel.
pub const DEFAULT_RADIUS_M: f64 = 0.18;

/// Default half-angle of the two sectors (about 12 and 6 o'clock) where both thumb directions
/// are allowed: 30°.
pub const DEFAULT_INDIFFERENCE_HALF_ANGLE_DEG: f64 = 30.0;

/// Which thumb directions are allowed where on the rim ([module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelMorphology {
    /// Half-angle (rad) of the sectors about the top (φ = 90°) and the bottom (φ = -90°) where
    /// both thumb directions are allowed; elsewhere the thumb points up along the rim.
    pub indifference_half_angle_rad: f64,
}

impl Default for WheelMorphology {
    fn default() -> Self {
        Self {
            indifference_half_angle_rad: DEFAULT_INDIFFERENCE_HALF_ANGLE_DEG.to_radians(),
        }
    }
}

/// Which way the thumb points along the rim.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RimDirection {
    /// Along `t(φ)`, the way φ grows (counter-clockwise seen from +z).
    Forward,
    /// Along `-t(φ)`.
    Backward,
}

/// The thumb directions the morphology allows at one rim angle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RimAllowed {
    /// Only this one.
    Only(RimDirection),
    /// Either (the sectors about the top and the bottom).
    Both,
}

impl WheelMorphology {
    /// The thumb directions allowed at rim angle `phi` (rad). The sector boundaries belong to
    /// the indifference sectors.
    pub fn allowed_at(&self, phi: f64) -> RimAllowed {
        // |cos φ| is the sine of the angle from the vertical diameter: inside a sector of
        // half-angle w about the top or the bottom exactly when |cos φ| <= sin w.
        let c = phi.cos();
        if c.abs() <= self.indifference_half_angle_rad.sin() {
            RimAllowed::Both
        } else if c > 0.0 {
            // Right side: t(φ) has y = cos φ > 0, so "up" is forward.
            RimAllowed::Only(RimDirection::Forward)
        } else {
            RimAllowed::Only(RimDirection::Backward)
        }
    }
}

/// A steering wheel: a rim of radius `radius_m` in the tool frame's x-y plane
/// ([module docs](self)).
///
/// ```
/// use rand::SeedableRng;
/// use stick_tool::{Tool, ToolConfig, Wheel};
///
/// let wheel = Wheel::standard();
/// let p = ToolConfig::NOMINAL;
/// let g = wheel.sample_grasp(&p, &mut rand_chacha::ChaCha8Rng::seed_from_u64(3));
/// assert!(wheel.position_error(&p, &g) < 1e-12); // on the rim
/// assert!(wheel.orientation_error(&p, &g) < 1e-12); // along its tangent
/// assert!(wheel.allows(&p, &g));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheel {
    /// Rim radius r (m); default [`DEFAULT_RADIUS_M`].
    pub radius_m: f64,
    /// Which thumb direction is valid where.
    #[serde(default)]
    pub morphology: WheelMorphology,
}

impl Default for Wheel {
    fn default() -> Self {
        Self::standard()
    }
}

impl Wheel {
    /// The default wheel: r = 0.18 m, indifference sectors of ±30° about the top and bottom.
    pub fn standard() -> Self {
        Self {
            radius_m: DEFAULT_RADIUS_M,
            morphology: WheelMorphology::default(),
        }
    }

    /// Checks that the radius is positive and the sectors' half-angle lies in [0, 90°].
    ///
    /// # Errors
    /// [`ToolError::Invalid`] naming the offending field.
    pub fn validate(&self) -> Result<(), ToolError> {
        if !(self.radius_m.is_finite() && self.radius_m > 0.0) {
            return Err(ToolError::Invalid {
                field: "radius_m",
                reason: format!("must be finite and > 0, got {}", self.radius_m),
            });
        }
        let w = self.morphology.indifference_half_angle_rad;
        if !(w.is_finite() && (0.0..=std::f64::consts::FRAC_PI_2).contains(&w)) {
            return Err(ToolError::Invalid {
                field: "morphology.indifference_half_angle_rad",
                reason: format!("must lie in [0, pi/2], got {w}"),
            });
        }
        Ok(())
    }

    /// The wheel's axis (the rim plane's normal) placed by `config`.
    pub fn axis(&self, config: &ToolConfig) -> DVec3 {
        config.rotation().z_axis
    }

    /// The rim point at angle `phi` (rad) placed by `config`.
    pub fn rim_point(&self, config: &ToolConfig, phi: f64) -> DVec3 {
        let r = config.rotation();
        config.s + self.radius_m * (phi.cos() * r.x_axis + phi.sin() * r.y_axis)
    }

    /// The unit tangent `t(phi)` (the way φ grows) placed by `config`.
    pub fn tangent(&self, config: &ToolConfig, phi: f64) -> DVec3 {
        let r = config.rotation();
        -phi.sin() * r.x_axis + phi.cos() * r.y_axis
    }

    /// The rim angle (rad, in (-π, π]) of the rim point nearest to `point`; a point on the
    /// wheel's axis (all rim points equally near) gets 0.
    pub fn angle_of(&self, config: &ToolConfig, point: DVec3) -> f64 {
        let r = config.rotation();
        let v = point - config.s;
        let (x, y) = (v.dot(r.x_axis), v.dot(r.y_axis));
        if x == 0.0 && y == 0.0 {
            0.0
        } else {
            y.atan2(x)
        }
    }

    /// Which way along the rim a grasp's thumb points at its nearest rim point.
    pub fn direction_of(&self, config: &ToolConfig, grasp: &Grasp) -> RimDirection {
        let phi = self.angle_of(config, grasp.position);
        if grasp.axis.dot(self.tangent(config, phi)) < 0.0 {
            RimDirection::Backward
        } else {
            RimDirection::Forward
        }
    }

    /// A valid grasp at rim angle `phi` (rad) with the thumb along `direction`, placed by
    /// `config`.
    pub fn grasp_at(&self, config: &ToolConfig, phi: f64, direction: RimDirection) -> Grasp {
        let t = self.tangent(config, phi);
        let d = match direction {
            RimDirection::Forward => t,
            RimDirection::Backward => -t,
        };
        Grasp::new(self.rim_point(config, phi), d)
    }
}

impl Tool for Wheel {
    /// The rim angle is uniform on the circle; the thumb direction is the one the morphology
    /// allows there, or either with probability 1/2 in the indifference sectors.
    fn sample_grasp<R: Rng + ?Sized>(&self, config: &ToolConfig, rng: &mut R) -> Grasp {
        let phi = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let direction = match self.morphology.allowed_at(phi) {
            RimAllowed::Only(d) => d,
            RimAllowed::Both => {
                if rng.random_bool(0.5) {
                    RimDirection::Forward
                } else {
                    RimDirection::Backward
                }
            }
        };
        self.grasp_at(config, phi, direction)
    }

    /// Distance from the grasp's position to the rim circle.
    fn position_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        let phi = self.angle_of(config, grasp.position);
        grasp.position.distance(self.rim_point(config, phi))
    }

    /// Angle between the grasp axis and the rim's tangent line at the nearest rim point
    /// (either sign), in [0, π/2]. A zero grasp axis gives π/2.
    fn orientation_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        let t = self.tangent(config, self.angle_of(config, grasp.position));
        crate::angle_to_line(grasp.axis, t)
    }

    /// Whether the thumb direction at the nearest rim point is one the morphology allows.
    fn allows(&self, config: &ToolConfig, grasp: &Grasp) -> bool {
        let phi = self.angle_of(config, grasp.position);
        match self.morphology.allowed_at(phi) {
            RimAllowed::Both => true,
            RimAllowed::Only(d) => d == self.direction_of(config, grasp),
        }
    }

    /// The nearest rim point, the allowed direction there (in the indifference sectors, the
    /// grasp's own).
    fn nearest_grasp(&self, config: &ToolConfig, grasp: &Grasp) -> Grasp {
        let phi = self.angle_of(config, grasp.position);
        let direction = match self.morphology.allowed_at(phi) {
            RimAllowed::Only(d) => d,
            RimAllowed::Both => self.direction_of(config, grasp),
        };
        self.grasp_at(config, phi, direction)
    }

    /// The rim as a closed polyline of 73 points (every 5°, the first repeated at the end).
    fn outline(&self, config: &ToolConfig) -> Vec<DVec3> {
        (0..=72)
            .map(|k| self.rim_point(config, (k as f64 * 5.0).to_radians()))
            .collect()
    }
}
