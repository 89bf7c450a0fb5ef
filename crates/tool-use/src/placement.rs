//! Where tool and robot meet: the pose of the nominal tool frame in the robot's root frame.

use glam::{DAffine3, DMat3, DVec3};
use serde::{Deserialize, Serialize};
use stick_tool::{Grasp, ToolConfig};

use crate::ToolUseError;

/// The pose of the nominal tool frame in the robot's root frame: the rigid map between the tool
/// ELM (nominal tool frame) and the IK ELM (root frame) of Eq. 7-8.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// Origin of the nominal tool frame (the stick's centre) in the root frame (m).
    pub stick_centre_m: DVec3,
    /// The nominal tool frame's x axis (the stick axis, toward its right end) in the root frame.
    pub tool_x_in_root: DVec3,
    /// The nominal tool frame's z axis in the root frame (orthogonal to `tool_x_in_root`).
    pub tool_z_in_root: DVec3,
}

impl Placement {
    /// The project's reading of the paper (`docs/REPRODUCTION.md`): centre (-0.225, -0.20,
    /// 0.125) m, in front of the iCub's left shoulder, stick horizontal along root +y (left to
    /// right), tool z up.
    pub fn paper() -> Self {
        Self {
            stick_centre_m: DVec3::new(-0.225, -0.20, 0.125),
            tool_x_in_root: DVec3::Y,
            tool_z_in_root: DVec3::Z,
        }
    }

    /// A placement with the stick through `centre` along `axis` (normalised here); the tool z
    /// axis is `up` made orthogonal to the axis (Gram-Schmidt) and normalised.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] for non-finite values, a zero axis, or an `up` parallel to it.
    pub fn through(centre: DVec3, axis: DVec3, up: DVec3) -> Result<Self, ToolUseError> {
        let bad = |reason: String| ToolUseError::config("placement", reason);
        if !(centre.is_finite() && axis.is_finite() && up.is_finite()) {
            return Err(bad(format!(
                "non-finite centre {centre}, axis {axis} or up {up}"
            )));
        }
        let x = axis
            .try_normalize()
            .ok_or_else(|| bad("the stick axis is zero".into()))?;
        let z = (up - up.dot(x) * x)
            .try_normalize()
            .filter(|_| (up - up.dot(x) * x).length() > 1e-9 * up.length().max(1e-300))
            .ok_or_else(|| bad(format!("up {up} is parallel to the stick axis {x}")))?;
        Ok(Self {
            stick_centre_m: centre,
            tool_x_in_root: x,
            tool_z_in_root: z,
        })
    }

    /// Checks that the axes are finite, of unit length and orthogonal.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming the field (`prefix.field`).
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        for (name, v) in [
            ("stick_centre_m", self.stick_centre_m),
            ("tool_x_in_root", self.tool_x_in_root),
            ("tool_z_in_root", self.tool_z_in_root),
        ] {
            if !v.is_finite() {
                return Err(ToolUseError::config(
                    format!("{prefix}.{name}"),
                    format!("{v} is not finite"),
                ));
            }
        }
        for (name, v) in [
            ("tool_x_in_root", self.tool_x_in_root),
            ("tool_z_in_root", self.tool_z_in_root),
        ] {
            if (v.length() - 1.0).abs() > 1e-9 {
                return Err(ToolUseError::config(
                    format!("{prefix}.{name}"),
                    format!("must be a unit vector, has length {}", v.length()),
                ));
            }
        }
        if self.tool_x_in_root.dot(self.tool_z_in_root).abs() > 1e-9 {
            return Err(ToolUseError::config(
                format!("{prefix}.tool_z_in_root"),
                "must be orthogonal to tool_x_in_root",
            ));
        }
        Ok(())
    }

    /// The rotation taking nominal-tool-frame vectors to root-frame vectors.
    pub fn rotation(&self) -> DMat3 {
        let x = self.tool_x_in_root;
        let z = self.tool_z_in_root;
        DMat3::from_cols(x, z.cross(x), z)
    }

    /// The transform taking nominal-tool-frame points to root-frame points.
    pub fn tool_to_root(&self) -> DAffine3 {
        DAffine3::from_mat3_translation(self.rotation(), self.stick_centre_m)
    }

    /// A point of the nominal tool frame in the root frame.
    pub fn point_to_root(&self, point: DVec3) -> DVec3 {
        self.stick_centre_m + self.rotation() * point
    }

    /// A rigid tool's outline (points of the nominal tool frame at p = 0) placed by the tool
    /// pose `tool_pose`, in the root frame: moved by p's pose, then by the placement.
    pub fn place_outline(&self, outline: &[DVec3], tool_pose: &ToolConfig) -> Vec<DVec3> {
        let pose = tool_pose.pose();
        outline
            .iter()
            .map(|v| self.point_to_root(pose.transform_point3(*v)))
            .collect()
    }

    /// A hand configuration expressed in the root frame.
    pub fn grasp_to_root(&self, grasp: &Grasp) -> Grasp {
        let r = self.rotation();
        Grasp::new(self.stick_centre_m + r * grasp.position, r * grasp.axis)
    }

    /// A hand configuration expressed in the nominal tool frame.
    pub fn grasp_to_tool(&self, grasp: &Grasp) -> Grasp {
        let rt = self.rotation().transpose();
        Grasp::new(rt * (grasp.position - self.stick_centre_m), rt * grasp.axis)
    }
}
