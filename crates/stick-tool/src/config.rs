//! The tool configuration p = (s, θ) and its sampling range.

use glam::{DAffine3, DMat3, DVec3};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::{ToolError, finite6};

/// The tool configuration p = (s1, s2, s3, θ1, θ2, θ3) of paper Sect. 3.1.
///
/// `s` translates the tool and `θ` rotates it: roll θ1 about the nominal x axis, pitch θ2 about
/// the nominal y axis, yaw θ3 about the nominal z axis, applied in that order about the *fixed*
/// nominal axes, so R(θ) = Rz(θ3) Ry(θ2) Rx(θ1). A point `x` of the tool's body goes to
/// `R(θ) x + s` in the nominal tool frame. For the stick, roll turns it about its own axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ToolConfig {
    /// Translation s (m).
    pub s: DVec3,
    /// Roll, pitch, yaw θ (rad) about the nominal x, y, z axes.
    pub theta: DVec3,
}

impl ToolConfig {
    /// A configuration from its translation `s` (m) and angles `theta` (rad).
    pub fn new(s: DVec3, theta: DVec3) -> Self {
        Self { s, theta }
    }

    /// The nominal configuration p = 0.
    pub const NOMINAL: Self = Self {
        s: DVec3::ZERO,
        theta: DVec3::ZERO,
    };

    /// The rotation R(θ) = Rz(θ3) Ry(θ2) Rx(θ1).
    pub fn rotation(&self) -> DMat3 {
        DMat3::from_rotation_z(self.theta.z)
            * DMat3::from_rotation_y(self.theta.y)
            * DMat3::from_rotation_x(self.theta.x)
    }

    /// The pose mapping tool-body coordinates to the nominal tool frame.
    pub fn pose(&self) -> DAffine3 {
        DAffine3::from_mat3_translation(self.rotation(), self.s)
    }

    /// The six numbers (s1, s2, s3, θ1, θ2, θ3), the layout of the tool ELM's parameter input.
    pub fn to_array(&self) -> [f64; 6] {
        let (s, t) = (self.s, self.theta);
        [s.x, s.y, s.z, t.x, t.y, t.z]
    }

    /// The inverse of [`ToolConfig::to_array`].
    ///
    /// # Errors
    /// [`ToolError::WrongLength`] unless `v` has six entries, [`ToolError::NonFinite`] if one is
    /// NaN or infinite.
    pub fn from_slice(v: &[f64]) -> Result<Self, ToolError> {
        let v = finite6(v, "tool configuration")?;
        Ok(Self::new(
            DVec3::new(v[0], v[1], v[2]),
            DVec3::new(v[3], v[4], v[5]),
        ))
    }
}

/// A box of tool configurations: s_i in [-max_translation_m, max_translation_m] and θ_i in
/// [-max_angle_rad, max_angle_rad], sampled uniformly.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolConfigRange {
    /// Half-width of the translation range (m); the paper's is 0.1 (Sect. 4.1).
    pub max_translation_m: f64,
    /// Half-width of the angle range (rad); the paper's is 30 degrees (Sect. 4.1).
    pub max_angle_rad: f64,
}

impl ToolConfigRange {
    /// The paper's training range: s in [-0.1, 0.1]^3 m, θ in [-30, 30]^3 degrees (Sect. 4.1).
    ///
    /// ```
    /// let r = stick_tool::ToolConfigRange::paper();
    /// assert_eq!(r.max_translation_m, 0.1);
    /// assert!((r.max_angle_rad.to_degrees() - 30.0).abs() < 1e-12);
    /// ```
    pub fn paper() -> Self {
        Self {
            max_translation_m: 0.1,
            max_angle_rad: 30f64.to_radians(),
        }
    }

    /// Checks that both half-widths are finite and non-negative.
    ///
    /// # Errors
    /// [`ToolError::Invalid`] naming the offending field.
    pub fn validate(&self) -> Result<(), ToolError> {
        for (field, v) in [
            ("max_translation_m", self.max_translation_m),
            ("max_angle_rad", self.max_angle_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ToolError::Invalid {
                    field,
                    reason: format!("must be finite and >= 0, got {v}"),
                });
            }
        }
        Ok(())
    }

    /// Draws a configuration uniformly from the box (s1, s2, s3, θ1, θ2, θ3 in that order).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> ToolConfig {
        let (t, a) = (self.max_translation_m, self.max_angle_rad);
        let mut u = |h: f64| {
            if h > 0.0 {
                rng.random_range(-h..=h)
            } else {
                0.0
            }
        };
        let s = DVec3::new(u(t), u(t), u(t));
        let theta = DVec3::new(u(a), u(a), u(a));
        ToolConfig { s, theta }
    }

    /// The number of corners of the box: 2^6 = 64.
    pub const N_CORNERS: usize = 64;

    /// Corner `index` of the box (0..[`ToolConfigRange::N_CORNERS`], taken modulo it): bit k
    /// of `index` gives component k (s1, s2, s3, θ1, θ2, θ3) its sign, 0 the lower bound, 1 the
    /// upper.
    ///
    /// ```
    /// let r = stick_tool::ToolConfigRange { max_translation_m: 0.03, max_angle_rad: 0.2 };
    /// assert_eq!(r.corner(0).to_array(), [-0.03, -0.03, -0.03, -0.2, -0.2, -0.2]);
    /// assert_eq!(r.corner(0b100001).to_array(), [0.03, -0.03, -0.03, -0.2, -0.2, 0.2]);
    /// assert!((0..64).all(|i| r.contains(&r.corner(i))));
    /// ```
    pub fn corner(&self, index: usize) -> ToolConfig {
        let i = index % Self::N_CORNERS;
        let v = |k: usize, h: f64| if (i >> k) & 1 == 1 { h } else { -h };
        let (t, a) = (self.max_translation_m, self.max_angle_rad);
        ToolConfig {
            s: DVec3::new(v(0, t), v(1, t), v(2, t)),
            theta: DVec3::new(v(3, a), v(4, a), v(5, a)),
        }
    }

    /// Whether `config` lies in the box (with a tolerance of 1e-12).
    pub fn contains(&self, config: &ToolConfig) -> bool {
        let tol = 1e-12;
        config.s.abs().max_element() <= self.max_translation_m + tol
            && config.theta.abs().max_element() <= self.max_angle_rad + tol
    }
}
