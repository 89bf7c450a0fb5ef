//! Serial chains loaded from URDF: forward kinematics and the geometric Jacobian.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DAffine3, DMat3, DQuat, DVec3};

use crate::KinematicsError;

/// Lower and upper bound of one movable joint, in rad (revolute, continuous) or m (prismatic).
/// A continuous joint has `-inf..inf`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLimits {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

impl JointLimits {
    /// `value` clamped into the limits.
    #[must_use]
    pub fn clamp(&self, value: f64) -> f64 {
        value.max(self.lower).min(self.upper)
    }

    /// Whether `value` lies within the limits (inclusive).
    #[must_use]
    pub fn contains(&self, value: f64) -> bool {
        value >= self.lower && value <= self.upper
    }
}

/// How a movable joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis (URDF `revolute` or `continuous`).
    Revolute,
    /// Translation along the joint axis (URDF `prismatic`).
    Prismatic,
}

/// A serial chain between a base link and a tip link. It holds no joint state: every query takes
/// the joint vector `q` (movable joints in chain order, base to tip).
///
/// Internally each movable joint's frame is rotated so that its axis is the local z axis, and all
/// fixed transforms between two movable joints are merged into one, so FK costs one affine
/// product and one `sin_cos` per movable joint.
#[derive(Debug, Clone)]
pub struct Chain {
    base: String,
    tip: String,
    names: Vec<String>,
    kinds: Vec<JointKind>,
    limits: Vec<JointLimits>,
    /// `pre[i]`: from the z-aligned frame of joint i-1 (the base for i = 0) to that of joint i at
    /// q_i = 0.
    pre: Vec<DAffine3>,
    /// From the z-aligned frame of the last movable joint (or the base) to the tip link.
    tip_offset: DAffine3,
    links: Vec<LinkFrame>,
}

/// Where a link on the path sits relative to the z-aligned frame of the last movable joint
/// before it.
#[derive(Debug, Clone)]
struct LinkFrame {
    name: String,
    /// Number of movable joints before this link (0: rigidly attached to the base).
    n_movable_before: usize,
    offset: DAffine3,
}

struct PathJoint<'a> {
    joint: &'a urdf_rs::Joint,
}

fn check_finite3(context: &str, field: &str, v: &[f64; 3]) -> Result<(), KinematicsError> {
    for value in v {
        if !value.is_finite() {
            return Err(KinematicsError::NonFinite {
                context: context.to_owned(),
                field: field.to_owned(),
                value: *value,
            });
        }
    }
    Ok(())
}

/// The URDF origin (xyz, rpy) as an affine transform: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub(crate) fn origin_transform(xyz: [f64; 3], rpy: [f64; 3]) -> DAffine3 {
    let rotation = DMat3::from_rotation_z(rpy[2])
        * DMat3::from_rotation_y(rpy[1])
        * DMat3::from_rotation_x(rpy[0]);
    DAffine3::from_mat3_translation(rotation, DVec3::from_array(xyz))
}

/// A rotation taking the local z axis to `axis` (unit); exactly the identity for `+z`.
fn align_z_to(axis: DVec3) -> DMat3 {
    if axis == DVec3::Z {
        DMat3::IDENTITY
    } else {
        DMat3::from_quat(DQuat::from_rotation_arc(DVec3::Z, axis))
    }
}

impl Chain {
    /// Loads the chain from `base` to `tip` out of URDF text.
    ///
    /// Any URDF urdf-rs parses is accepted; `<texture>` elements without a filename are removed
    /// first (urdf-rs rejects them). Gazebo, sensor and transmission blocks, meshes, inertia and
    /// mimic tags are ignored (a mimic joint counts as an independent joint).
    ///
    /// # Errors
    /// [`KinematicsError::MalformedUrdf`], [`KinematicsError::MissingLink`],
    /// [`KinematicsError::NoPath`], [`KinematicsError::NotATree`],
    /// [`KinematicsError::UnsupportedJoint`], [`KinematicsError::NonFinite`],
    /// [`KinematicsError::ZeroAxis`], [`KinematicsError::InvalidLimits`].
    pub fn from_urdf_str(xml: &str, base: &str, tip: &str) -> Result<Self, KinematicsError> {
        let cleaned = crate::urdf_text::strip_textures_without_filename(xml);
        let robot =
            urdf_rs::read_from_string(&cleaned).map_err(|e| KinematicsError::MalformedUrdf {
                message: e.to_string(),
            })?;
        Self::from_robot(&robot, base, tip)
    }

    /// Loads the chain from `base` to `tip` out of a URDF file; see [`Chain::from_urdf_str`].
    ///
    /// # Errors
    /// [`KinematicsError::Io`] if the file cannot be read, else as [`Chain::from_urdf_str`].
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base: &str,
        tip: &str,
    ) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|source| KinematicsError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&xml, base, tip)
    }

    /// Builds the chain from an already parsed urdf-rs robot.
    ///
    /// # Errors
    /// As [`Chain::from_urdf_str`], without the parse error.
    pub fn from_robot(
        robot: &urdf_rs::Robot,
        base: &str,
        tip: &str,
    ) -> Result<Self, KinematicsError> {
        for link in [base, tip] {
            if !robot.links.iter().any(|l| l.name == link) {
                return Err(KinematicsError::MissingLink {
                    link: link.to_owned(),
                    robot: robot.name.clone(),
                    n_links: robot.links.len(),
                });
            }
        }
        let mut parent_joint: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
        for joint in &robot.joints {
            if let Some(first) = parent_joint.insert(joint.child.link.as_str(), joint) {
                return Err(KinematicsError::NotATree {
                    link: joint.child.link.clone(),
                    first: first.name.clone(),
                    second: joint.name.clone(),
                });
            }
        }
        // Walk from the tip up to the base.
        let mut path: Vec<PathJoint<'_>> = Vec::new();
        let mut link = tip;
        while link != base {
            let Some(joint) = parent_joint.get(link) else {
                return Err(KinematicsError::NoPath {
                    base: base.to_owned(),
                    tip: tip.to_owned(),
                });
            };
            path.push(PathJoint { joint });
            if path.len() > robot.joints.len() {
                // A cycle: the walk can never reach the base.
                return Err(KinematicsError::NoPath {
                    base: base.to_owned(),
                    tip: tip.to_owned(),
                });
            }
            link = joint.parent.link.as_str();
        }
        path.reverse();

        let mut names = Vec::new();
        let mut kinds = Vec::new();
        let mut limits = Vec::new();
        let mut pre = Vec::new();
        let mut links = Vec::new();
        // Transform from the current z-aligned frame to the current link.
        let mut acc = DAffine3::IDENTITY;
        for PathJoint { joint } in &path {
            let name = joint.name.as_str();
            check_finite3(name, "origin xyz", &joint.origin.xyz)?;
            check_finite3(name, "origin rpy", &joint.origin.rpy)?;
            let origin = origin_transform(*joint.origin.xyz, *joint.origin.rpy);
            let kind = match joint.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                    Some(JointKind::Revolute)
                }
                urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
                ref other => {
                    return Err(KinematicsError::UnsupportedJoint {
                        joint: name.to_owned(),
                        joint_type: format!("{other:?}").to_lowercase(),
                    });
                }
            };
            let Some(kind) = kind else {
                acc *= origin;
                links.push(LinkFrame {
                    name: joint.child.link.clone(),
                    n_movable_before: names.len(),
                    offset: acc,
                });
                continue;
            };
            check_finite3(name, "axis", &joint.axis.xyz)?;
            let axis = DVec3::from_array(*joint.axis.xyz);
            let length = axis.length();
            if length == 0.0 {
                return Err(KinematicsError::ZeroAxis {
                    joint: name.to_owned(),
                });
            }
            let joint_limits = if joint.joint_type == urdf_rs::JointType::Continuous {
                JointLimits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                }
            } else {
                let (lower, upper) = (joint.limit.lower, joint.limit.upper);
                for (field, value) in [("limit lower", lower), ("limit upper", upper)] {
                    if value.is_nan() {
                        return Err(KinematicsError::NonFinite {
                            context: name.to_owned(),
                            field: field.to_owned(),
                            value,
                        });
                    }
                }
                if lower > upper {
                    return Err(KinematicsError::InvalidLimits {
                        joint: name.to_owned(),
                        lower,
                        upper,
                    });
                }
                JointLimits { lower, upper }
            };
            let align = align_z_to(axis / length);
            let align_affine = DAffine3::from_mat3(align);
            pre.push(acc * origin * align_affine);
            names.push(name.to_owned());
            kinds.push(kind);
            limits.push(joint_limits);
            // The child link is the z-aligned frame rotated back.
            acc = DAffine3::from_mat3(align.transpose());
            links.push(LinkFrame {
                name: joint.child.link.clone(),
                n_movable_before: names.len(),
                offset: acc,
            });
        }
        Ok(Self {
            base: base.to_owned(),
            tip: tip.to_owned(),
            names,
            kinds,
            limits,
            pre,
            tip_offset: acc,
            links,
        })
    }

    /// Number of movable joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.names.len()
    }

    /// The base link's name.
    #[must_use]
    pub fn base_link(&self) -> &str {
        &self.base
    }

    /// The tip link's name.
    #[must_use]
    pub fn tip_link(&self) -> &str {
        &self.tip
    }

    /// Movable joint names in chain order (base to tip): the order of `q`.
    #[must_use]
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// Joint kinds in chain order.
    #[must_use]
    pub fn joint_kinds(&self) -> &[JointKind] {
        &self.kinds
    }

    /// Limits of each movable joint in chain order.
    #[must_use]
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// Names of the links on the path, base excluded, tip last: the order of
    /// [`Chain::forward_all`]'s frames.
    pub fn link_names(&self) -> impl ExactSizeIterator<Item = &str> {
        self.links.iter().map(|l| l.name.as_str())
    }

    /// Number of links on the path, base excluded.
    #[must_use]
    pub fn n_links(&self) -> usize {
        self.links.len()
    }

    fn check_q(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.names.len() {
            return Err(KinematicsError::WrongJointCount {
                what: "q",
                expected: self.names.len(),
                got: q.len(),
            });
        }
        for (joint_idx, value) in q.iter().enumerate() {
            if !value.is_finite() {
                return Err(KinematicsError::NonFinite {
                    context: "q".to_owned(),
                    field: format!("q[{joint_idx}]"),
                    value: *value,
                });
            }
        }
        Ok(())
    }

    /// Pose of the tip link in the base frame: `rotation` maps tip-frame vectors to base-frame
    /// vectors, `translation` is the tip origin in the base frame (m). No allocation.
    ///
    /// # Errors
    /// [`KinematicsError::WrongJointCount`] or [`KinematicsError::NonFinite`] for a bad `q`.
    pub fn forward(&self, q: &[f64]) -> Result<DAffine3, KinematicsError> {
        self.check_q(q)?;
        // Pairs of joint transforms are multiplied first: the pair products do not depend on
        // the running frame, so they overlap with it (half the serial depth).
        let n = self.pre.len();
        let mut frame = DAffine3::IDENTITY;
        let mut joint_idx = 0;
        while joint_idx + 1 < n {
            let mut a = self.pre[joint_idx];
            apply_motion(&mut a, self.kinds[joint_idx], q[joint_idx]);
            let mut b = self.pre[joint_idx + 1];
            apply_motion(&mut b, self.kinds[joint_idx + 1], q[joint_idx + 1]);
            let pair = a * b;
            frame = if joint_idx == 0 { pair } else { frame * pair };
            joint_idx += 2;
        }
        if joint_idx < n {
            let mut a = self.pre[joint_idx];
            apply_motion(&mut a, self.kinds[joint_idx], q[joint_idx]);
            a *= self.tip_offset;
            return Ok(if joint_idx == 0 { a } else { frame * a });
        }
        Ok(frame * self.tip_offset)
    }

    /// Every link frame on the path into `frames` (in [`Chain::link_names`] order, tip last),
    /// and returns the tip pose. No allocation.
    ///
    /// # Errors
    /// [`KinematicsError::WrongJointCount`] for a bad `q` or a `frames` buffer whose length is not
    /// [`Chain::n_links`]; [`KinematicsError::NonFinite`] for a non-finite `q`.
    pub fn forward_all(
        &self,
        q: &[f64],
        frames: &mut [DAffine3],
    ) -> Result<DAffine3, KinematicsError> {
        self.check_q(q)?;
        if frames.len() != self.links.len() {
            return Err(KinematicsError::WrongJointCount {
                what: "frames buffer",
                expected: self.links.len(),
                got: frames.len(),
            });
        }
        let mut frame = DAffine3::IDENTITY;
        let mut link_idx = 0;
        let mut emit = |frame: &DAffine3, n_movable: usize, link_idx: &mut usize| {
            while *link_idx < self.links.len()
                && self.links[*link_idx].n_movable_before == n_movable
            {
                frames[*link_idx] = *frame * self.links[*link_idx].offset;
                *link_idx += 1;
            }
        };
        emit(&frame, 0, &mut link_idx);
        for (joint_idx, ((pre, kind), value)) in self.pre.iter().zip(&self.kinds).zip(q).enumerate()
        {
            frame *= *pre;
            apply_motion(&mut frame, *kind, *value);
            emit(&frame, joint_idx + 1, &mut link_idx);
        }
        Ok(frame * self.tip_offset)
    }

    /// The geometric Jacobian at `q` into `jacobian`, one column per movable joint:
    /// `jacobian[j][0..3]` is the tip's linear velocity and `jacobian[j][3..6]` its angular
    /// velocity, both in the base frame, per unit velocity of joint j. Returns the tip pose.
    /// Analytic (z_j x (p_tip - p_j), z_j for revolute joints; z_j, 0 for prismatic ones); no
    /// allocation.
    ///
    /// # Errors
    /// [`KinematicsError::WrongJointCount`] for a bad `q` or a buffer whose length is not
    /// [`Chain::dof`]; [`KinematicsError::NonFinite`] for a non-finite `q`.
    pub fn jacobian(
        &self,
        q: &[f64],
        jacobian: &mut [[f64; 6]],
    ) -> Result<DAffine3, KinematicsError> {
        self.check_q(q)?;
        if jacobian.len() != self.names.len() {
            return Err(KinematicsError::WrongJointCount {
                what: "jacobian buffer",
                expected: self.names.len(),
                got: jacobian.len(),
            });
        }
        let mut frame = DAffine3::IDENTITY;
        for (joint_idx, (((pre, kind), value), column)) in self
            .pre
            .iter()
            .zip(&self.kinds)
            .zip(q)
            .zip(jacobian.iter_mut())
            .enumerate()
        {
            frame = if joint_idx == 0 { *pre } else { frame * *pre };
            apply_motion(&mut frame, *kind, *value);
            let p = frame.translation;
            let z = frame.matrix3.z_axis;
            *column = [p.x, p.y, p.z, z.x, z.y, z.z];
        }
        let tip = frame * self.tip_offset;
        for (column, kind) in jacobian.iter_mut().zip(&self.kinds) {
            let z = DVec3::new(column[3], column[4], column[5]);
            match kind {
                JointKind::Revolute => {
                    let p = DVec3::new(column[0], column[1], column[2]);
                    let v = z.cross(tip.translation - p);
                    column[0] = v.x;
                    column[1] = v.y;
                    column[2] = v.z;
                }
                JointKind::Prismatic => {
                    *column = [z.x, z.y, z.z, 0.0, 0.0, 0.0];
                }
            }
        }
        Ok(tip)
    }
}

#[inline(always)]
fn apply_motion(frame: &mut DAffine3, kind: JointKind, value: f64) {
    match kind {
        JointKind::Revolute => {
            let (s, c) = crate::trig::sin_cos(value);
            let x = frame.matrix3.x_axis;
            let y = frame.matrix3.y_axis;
            frame.matrix3.x_axis = x * c + y * s;
            frame.matrix3.y_axis = y * c - x * s;
        }
        JointKind::Prismatic => {
            frame.translation += frame.matrix3.z_axis * value;
        }
    }
}

impl crate::Kinematics for Chain {
    fn dof(&self) -> usize {
        Chain::dof(self)
    }

    fn limits(&self) -> &[JointLimits] {
        Chain::limits(self)
    }

    fn forward(&self, q: &[f64]) -> Result<DAffine3, KinematicsError> {
        Chain::forward(self, q)
    }

    fn jacobian(&self, q: &[f64], jacobian: &mut [[f64; 6]]) -> Result<DAffine3, KinematicsError> {
        Chain::jacobian(self, q, jacobian)
    }
}
