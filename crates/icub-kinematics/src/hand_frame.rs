//! A hand orientation described relative to the body: a grasp axis and the tilt of the point
//! axis out of the horizontal, for any arm whose body has an up and a front direction.

use glam::{DMat3, DVec3};

use crate::KinematicsError;

/// The frame (columns: point axis a, grasp axis d, a x d, all in the base frame) whose grasp
/// axis is `grasp_axis` (normalised here) and whose point axis is tilted by `psi_rad` out of the
/// horizontal: with v = `up` projected onto the plane normal to d (normalised) and h the unit
/// vector normal to d and v on the side of `front` (away from the body), a = cos(psi) h +
/// sin(psi) v. `up` and `front` are unit and orthogonal (not checked here).
///
/// ```
/// use glam::DVec3;
/// let r = icub_kinematics::tilted_grasp_frame(-DVec3::Y, 0.0, DVec3::Z, DVec3::NEG_X)?;
/// assert_eq!(r.y_axis, -DVec3::Y); // the grasp axis
/// assert!((r.x_axis - DVec3::NEG_X).length() < 1e-15); // point axis level, to the front
/// # Ok::<(), icub_kinematics::KinematicsError>(())
/// ```
///
/// # Errors
/// [`KinematicsError::InvalidTarget`] if `grasp_axis` is zero, not finite or along `up` (v is
/// then undefined), if `psi_rad` is not finite, or if h is orthogonal to `front` ("away from
/// the body" is then undefined).
pub fn tilted_grasp_frame(
    grasp_axis: DVec3,
    psi_rad: f64,
    up: DVec3,
    front: DVec3,
) -> Result<DMat3, KinematicsError> {
    let invalid = |message: String| KinematicsError::InvalidTarget { message };
    if !grasp_axis.is_finite() || !psi_rad.is_finite() {
        return Err(invalid(format!(
            "grasp axis {grasp_axis} or psi {psi_rad} not finite"
        )));
    }
    let d = grasp_axis
        .try_normalize()
        .ok_or_else(|| invalid("grasp axis is zero".to_owned()))?;
    let vertical = up - d * d.dot(up);
    if vertical.length() < 1e-9 {
        return Err(invalid(format!("grasp axis {d} is vertical")));
    }
    let v = vertical.normalize();
    let mut h = d.cross(v);
    let ahead = h.dot(front);
    if ahead.abs() < 1e-12 {
        return Err(invalid(format!(
            "grasp axis {d}: the horizontal normal is orthogonal to the front, so 'away from the body' is undefined"
        )));
    }
    if ahead < 0.0 {
        h = -h;
    }
    let a = h * psi_rad.cos() + v * psi_rad.sin();
    Ok(DMat3::from_cols(a, d, a.cross(d)))
}
