//! Serial chains loaded from URDF: forward kinematics and the geometric Jacobian.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DAffine3, DMat3, DQuat, DVec3};

use crate::KinematicsError;

mod frame;
use frame::{Frame, Lanes};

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
    /// The same transforms factored for the fast path: `head` = joint 0's `pre` without its
    /// trailing z rotation, `steps[i]` (i >= 1) = `pre[i]`, `tip_step` = `tip_offset`.
    head: Frame,
    head_gamma: f64,
    steps: Vec<Step>,
    tip_step: Step,
    /// `None` when the tip step's trailing z rotation is exactly zero.
    tip_gamma_sin_cos: Option<(f64, f64)>,
    /// The same steps laid out for the fast path; `None` for more than `trig::BATCH` joints.
    batched: Option<Batched>,
}

/// The steps of a chain with 1 to `trig::BATCH` movable joints, laid out for one batched
/// `sin_cos` and a loop without bounds checks. The angle of the step after joint j is
/// `(gamma_before[j] + q_j) + theta_after[j]` (without `q_j` for a prismatic joint): the same
/// sums in the same order as the general path, so both give the same bits. Unused lanes are 0.
#[derive(Debug, Clone)]
struct Batched {
    gamma_before: [f64; BATCH],
    theta_after: [f64; BATCH],
    revolute: [bool; BATCH],
    any_prismatic: bool,
    /// `steps[j]`: the step after joint j (the tip step last).
    steps: Vec<StepLanes>,
}

/// The constant part of a [`Step`], `Tr(translation) Rx(alpha)` after the z rotation: every
/// constant repeated over the four lanes, so that the products read it straight from memory
/// (no broadcast instruction), and the zero tests done once. Both sweeps (batched and general)
/// apply steps through [`StepLanes::apply_sin_cos`], so they give the same bits.
#[derive(Debug, Clone, Copy)]
struct StepLanes {
    translation: [Lanes; 3],
    cos_alpha: Lanes,
    sin_alpha: Lanes,
    neg_sin_alpha: Lanes,
    has_y_offset: bool,
    quarter_turn: bool,
    no_twist: bool,
}

impl StepLanes {
    fn new(t: DVec3, cos_alpha: f64, sin_alpha: f64) -> Self {
        Self {
            translation: [[t.x; 4], [t.y; 4], [t.z; 4]],
            cos_alpha: [cos_alpha; 4],
            sin_alpha: [sin_alpha; 4],
            neg_sin_alpha: [-sin_alpha; 4],
            has_y_offset: t.y != 0.0,
            quarter_turn: cos_alpha == 0.0,
            no_twist: sin_alpha == 0.0,
        }
    }

    /// `frame * Rz(angle) Tr(translation) Rx(alpha)` for `s = sin(angle)`, `c = cos(angle)`.
    /// Terms that are exactly zero (common: DH-like joints have no y offset and a twist of 0
    /// or +-90 deg) are skipped; the branches are the same at every call.
    #[inline(always)]
    fn apply_sin_cos(&self, frame: &mut Frame, s: f64, c: f64) {
        use frame::{add, mul, mul_add, neg};
        frame.rotate_z(s, c);
        let (x1, y1, z) = (frame.x, frame.y, frame.z);
        let [tx, ty, tz] = &self.translation;
        let mut offset = mul_add(x1, tx, mul(z, tz));
        if self.has_y_offset {
            offset = mul_add(y1, ty, offset);
        }
        frame.translation = add(frame.translation, offset);
        if self.quarter_turn {
            // alpha = +-90 deg: sin alpha = +-1.
            frame.y = mul(z, &self.sin_alpha);
            frame.z = mul(y1, &self.neg_sin_alpha);
        } else if self.no_twist {
            frame.y = mul(y1, &self.cos_alpha);
            frame.z = mul(z, &self.cos_alpha);
        } else {
            frame.y = mul_add(y1, &self.cos_alpha, mul(z, &self.sin_alpha));
            frame.z = mul_add(z, &self.cos_alpha, neg(mul(y1, &self.sin_alpha)));
        }
    }
}

use crate::trig::BATCH;

/// A rigid transform factored as `Rz(theta) Tr(translation) Rx(alpha) Rz(gamma)` (ZXZ Euler
/// angles, the translation expressed after the first z rotation). Between two joints whose axes
/// are local z, the leading `Rz(theta)` merges with the previous joint's rotation and the
/// trailing `Rz(gamma)` with the next one's, so a joint costs one z rotation, one translation and
/// one x rotation of the running frame: a generalised DH step, exact for any URDF transform.
#[derive(Debug, Clone, Copy)]
struct Step {
    theta: f64,
    /// `Tr(translation) Rx(alpha)`.
    lanes: StepLanes,
    gamma: f64,
}

impl Step {
    fn of(transform: &DAffine3) -> Self {
        let r = transform.matrix3;
        // Row-major entries r_ij = row i, column j. With R = Rz(theta) Rx(alpha) Rz(gamma) the z
        // column is (sin theta sin alpha, -cos theta sin alpha, cos alpha), and
        // r00 + r11 = (1 + cos alpha) cos(theta + gamma), r10 - r01 = (1 + cos alpha) sin(..),
        // r00 - r11 = (1 - cos alpha) cos(theta - gamma), r10 + r01 = (1 - cos alpha) sin(..).
        // theta comes from the z column; gamma from whichever of the sum or the difference is
        // well conditioned. For a tiny sin alpha theta is poorly determined, but its error then
        // only moves R by sin alpha times that error.
        let (r00, r01, r02) = (r.x_axis.x, r.y_axis.x, r.z_axis.x);
        let (r10, r11, r12) = (r.x_axis.y, r.y_axis.y, r.z_axis.y);
        let r22 = r.z_axis.z;
        let theta = if r02 == 0.0 && r12 == 0.0 {
            0.0
        } else {
            r02.atan2(-r12)
        };
        let gamma = if r22 >= 0.0 {
            (r10 - r01).atan2(r00 + r11) - theta
        } else {
            theta - (r10 + r01).atan2(r00 - r11)
        };
        let (st, ct) = theta.sin_cos();
        let alpha = (st * r02 - ct * r12).atan2(r22);
        let (sin_theta, cos_theta) = theta.sin_cos();
        let t = transform.translation;
        let translation = DVec3::new(
            cos_theta * t.x + sin_theta * t.y,
            -sin_theta * t.x + cos_theta * t.y,
            t.z,
        );
        let (mut sin_alpha, mut cos_alpha) = alpha.sin_cos();
        // Snap rounding noise of quarter turns (cos(pi/2) = 6e-17) and of a zero y offset to
        // exact zeros, so that `apply_sin_cos` can skip those terms; this moves the frame by
        // less than 1e-15 (relative), far below any tolerance here.
        if cos_alpha.abs() < 1e-15 {
            cos_alpha = 0.0;
            sin_alpha = sin_alpha.signum();
        }
        if sin_alpha.abs() < 1e-15 {
            sin_alpha = 0.0;
            cos_alpha = cos_alpha.signum();
        }
        let translation = DVec3::new(
            translation.x,
            if translation.y.abs() < 1e-15 * (1.0 + translation.length()) {
                0.0
            } else {
                translation.y
            },
            translation.z,
        );
        Self {
            theta,
            lanes: StepLanes::new(translation, cos_alpha, sin_alpha),
            gamma,
        }
    }

    /// `frame * Rz(angle) Tr(translation) Rx(alpha)`, where `angle` includes `theta`.
    #[inline(always)]
    fn apply(&self, frame: &mut Frame, angle: f64) {
        let (s, c) = crate::trig::sin_cos(angle);
        self.apply_sin_cos(frame, s, c);
    }

    /// [`Step::apply`] with the sine and cosine of the angle given.
    #[inline(always)]
    fn apply_sin_cos(&self, frame: &mut Frame, s: f64, c: f64) {
        self.lanes.apply_sin_cos(frame, s, c);
    }
}

/// `frame * Rz(angle)` for a precomputed `(sin, cos)`; nothing for `None` (angle 0).
#[inline(always)]
fn rotate_z_sin_cos(frame: &mut Frame, sin_cos: Option<(f64, f64)>) {
    if let Some((s, c)) = sin_cos {
        frame.rotate_z(s, c);
    }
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
        let (head, head_gamma, steps) = match pre.first() {
            None => (Frame::from_affine(&DAffine3::IDENTITY), 0.0, Vec::new()),
            Some(first) => {
                let s0 = Step::of(first);
                let mut head = Frame::from_affine(&DAffine3::from_rotation_z(s0.theta));
                s0.apply(&mut head, 0.0);
                let steps = pre.iter().map(Step::of).collect();
                (head, s0.gamma, steps)
            }
        };
        let tip_step = Step::of(&acc);
        let batched = (1..=BATCH).contains(&steps.len()).then(|| {
            let n = steps.len();
            let after: Vec<Step> = steps[1..].iter().copied().chain([tip_step]).collect();
            let mut b = Batched {
                gamma_before: [0.0; BATCH],
                theta_after: [0.0; BATCH],
                revolute: [false; BATCH],
                any_prismatic: kinds.contains(&JointKind::Prismatic),
                steps: after.iter().map(|step| step.lanes).collect(),
            };
            for joint_idx in 0..n {
                b.gamma_before[joint_idx] = if joint_idx == 0 {
                    head_gamma
                } else {
                    steps[joint_idx].gamma
                };
                b.theta_after[joint_idx] = after[joint_idx].theta;
                b.revolute[joint_idx] = kinds[joint_idx] == JointKind::Revolute;
            }
            b
        });
        Ok(Self {
            base: base.to_owned(),
            tip: tip.to_owned(),
            names,
            kinds,
            limits,
            pre,
            tip_offset: acc,
            links,
            head,
            head_gamma,
            steps,
            tip_step,
            batched,
            tip_gamma_sin_cos: {
                let gamma = Step::of(&acc).gamma;
                (gamma != 0.0).then(|| gamma.sin_cos())
            },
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

    /// This chain with other joint limits (chain order), e.g. a URDF's +-2 pi narrowed to one
    /// turn; FK and Jacobians are unchanged.
    ///
    /// # Errors
    /// [`KinematicsError::WrongJointCount`] for a wrong number of limits,
    /// [`KinematicsError::InvalidLimits`] for a NaN bound or `lower > upper`.
    pub fn with_limits(mut self, limits: Vec<JointLimits>) -> Result<Self, KinematicsError> {
        if limits.len() != self.names.len() {
            return Err(KinematicsError::WrongJointCount {
                what: "limits",
                expected: self.names.len(),
                got: limits.len(),
            });
        }
        for (name, l) in self.names.iter().zip(&limits) {
            if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
                return Err(KinematicsError::InvalidLimits {
                    joint: name.clone(),
                    lower: l.lower,
                    upper: l.upper,
                });
            }
        }
        self.limits = limits;
        Ok(self)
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

    fn check_q_len(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.names.len() {
            return Err(KinematicsError::WrongJointCount {
                what: "q",
                expected: self.names.len(),
                got: q.len(),
            });
        }
        Ok(())
    }

    fn check_q(&self, q: &[f64]) -> Result<(), KinematicsError> {
        self.check_q_len(q)?;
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
        self.check_q_len(q)?;
        let (frame, finite) = crate::simd::dispatch(Forward { chain: self, q });
        // The sweep tests finiteness on the way (branch-free); only if it could not tell is `q`
        // checked element by element (which also names a culprit).
        if !finite {
            self.check_q(q)?;
        }
        Ok(frame.to_affine())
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
    /// [`Chain::dof`]; [`KinematicsError::NonFinite`] for a non-finite `q` (then the buffer's
    /// contents are unspecified).
    pub fn jacobian(
        &self,
        q: &[f64],
        jacobian: &mut [[f64; 6]],
    ) -> Result<DAffine3, KinematicsError> {
        self.check_q_len(q)?;
        if jacobian.len() != self.names.len() {
            return Err(KinematicsError::WrongJointCount {
                what: "jacobian buffer",
                expected: self.names.len(),
                got: jacobian.len(),
            });
        }
        let (frame, finite) = crate::simd::dispatch(Sweep {
            chain: self,
            q,
            jacobian: Some(jacobian),
        });
        if !finite {
            self.check_q(q)?;
        }
        Ok(frame.to_affine())
    }

    /// The tip frame at `q`, and with `jacobian` the Jacobian columns: one sweep from the base
    /// to the tip through the z-aligned joint frames. Every function it calls is
    /// `#[inline(always)]`, so that [`crate::simd::dispatch`] compiles all of it for the CPU's
    /// best instruction set. The flag is true when every `q` is known to be finite; when it is
    /// false the caller checks `q` (the results are then meaningful only for a finite `q`).
    #[inline(always)]
    fn sweep(&self, q: &[f64], jacobian: Option<&mut [[f64; 6]]>) -> (Frame, bool) {
        match &self.batched {
            Some(batched) => self.sweep_batched(batched, q, jacobian),
            None => (self.sweep_general(q, jacobian), false),
        }
    }

    /// [`Chain::sweep`] for chains without a [`Batched`] layout (no movable joint, or more than
    /// `trig::BATCH`): one `sin_cos` per step. Not inlined: it is not the common case.
    #[inline(never)]
    fn sweep_general(&self, q: &[f64], mut jacobian: Option<&mut [[f64; 6]]>) -> Frame {
        let n = self.steps.len();
        if n == 0 {
            return Frame::from_affine(&self.tip_offset);
        }
        let mut frame = self.head;
        // The running frame carries a pending rotation about its z axis, applied together with
        // the next step's leading rotation.
        let mut pending = self.head_gamma;
        for joint_idx in 0..n {
            let value = q[joint_idx];
            if joint_idx > 0 {
                let step = &self.steps[joint_idx];
                step.apply(&mut frame, pending + step.theta);
                pending = step.gamma;
            }
            if let Some(jacobian) = jacobian.as_deref_mut() {
                // The joint axis and origin do not depend on the pending z rotation.
                let (p, z) = (frame.translation, frame.z);
                jacobian[joint_idx] = [p[0], p[1], p[2], z[0], z[1], z[2]];
            }
            match self.kinds[joint_idx] {
                JointKind::Revolute => pending += value,
                JointKind::Prismatic => {
                    frame.translation = frame::add(frame.translation, frame::scale(frame.z, value));
                }
            }
        }
        let tip_step = &self.tip_step;
        tip_step.apply(&mut frame, pending + tip_step.theta);
        rotate_z_sin_cos(&mut frame, self.tip_gamma_sin_cos);
        if let Some(jacobian) = jacobian {
            self.finish_jacobian(jacobian, &frame);
        }
        frame
    }

    /// [`Chain::sweep`] for a chain with a [`Batched`] layout.
    #[inline(always)]
    fn sweep_batched(
        &self,
        b: &Batched,
        q: &[f64],
        mut jacobian: Option<&mut [[f64; 6]]>,
    ) -> (Frame, bool) {
        // A scalar loop on purpose: LLVM vectorises simpler forms of it (a conditional update,
        // or this one without the `revolute` select) with AVX masked loads and stores, which
        // are slow on AMD Zen and block store forwarding (measured: +20 ns per FK). `-0.0` is
        // the exact identity of addition (`x + -0.0 == x` bit for bit, also for `x = +-0.0`).
        let mut angles = [0.0; BATCH];
        for joint_idx in 0..q.len().min(BATCH) {
            let motion = if b.revolute[joint_idx] {
                q[joint_idx]
            } else {
                -0.0
            };
            angles[joint_idx] = (b.gamma_before[joint_idx] + motion) + b.theta_after[joint_idx];
        }
        // A non-finite revolute q makes its angle non-finite (unused lanes are 0).
        let mut finite = angles
            .iter()
            .fold(true, |finite, angle| finite & angle.is_finite());
        if b.any_prismatic {
            finite &= q.iter().all(|value| value.is_finite());
        }
        let (sin, cos) = crate::trig::sin_cos_batch(&angles);
        let mut frame = self.head;
        for (joint_idx, (step, (s, c))) in b.steps.iter().zip(sin.iter().zip(&cos)).enumerate() {
            if let Some(jacobian) = jacobian.as_deref_mut() {
                let (p, z) = (frame.translation, frame.z);
                jacobian[joint_idx] = [p[0], p[1], p[2], z[0], z[1], z[2]];
            }
            if b.any_prismatic && !b.revolute[joint_idx] {
                frame.translation =
                    frame::add(frame.translation, frame::scale(frame.z, q[joint_idx]));
            }
            step.apply_sin_cos(&mut frame, *s, *c);
        }
        rotate_z_sin_cos(&mut frame, self.tip_gamma_sin_cos);
        if let Some(jacobian) = jacobian {
            self.finish_jacobian(jacobian, &frame);
        }
        (frame, finite)
    }

    /// Turns the Jacobian columns `[p_j, z_j]` (joint origin and axis) into velocities, given
    /// the tip frame.
    #[inline(always)]
    fn finish_jacobian(&self, jacobian: &mut [[f64; 6]], tip: &Frame) {
        let tip = DVec3::new(tip.translation[0], tip.translation[1], tip.translation[2]);
        for (column, kind) in jacobian.iter_mut().zip(&self.kinds) {
            let z = DVec3::new(column[3], column[4], column[5]);
            match kind {
                JointKind::Revolute => {
                    let p = DVec3::new(column[0], column[1], column[2]);
                    let v = z.cross(tip - p);
                    column[0] = v.x;
                    column[1] = v.y;
                    column[2] = v.z;
                }
                JointKind::Prismatic => {
                    *column = [z.x, z.y, z.z, 0.0, 0.0, 0.0];
                }
            }
        }
    }
}

/// [`Chain::sweep`] with a Jacobian as a [`crate::simd::dispatch`] kernel.
struct Sweep<'a> {
    chain: &'a Chain,
    q: &'a [f64],
    jacobian: Option<&'a mut [[f64; 6]]>,
}

/// [`Chain::sweep`] without a Jacobian as a [`crate::simd::dispatch`] kernel (a type of its own,
/// so that the Jacobian's branches compile away).
struct Forward<'a> {
    chain: &'a Chain,
    q: &'a [f64],
}

impl crate::simd::Kernel for Forward<'_> {
    type Output = (Frame, bool);
    #[inline(always)]
    fn run(self) -> (Frame, bool) {
        self.chain.sweep(self.q, None)
    }
}

impl crate::simd::Kernel for Sweep<'_> {
    type Output = (Frame, bool);
    #[inline(always)]
    fn run(self) -> (Frame, bool) {
        self.chain.sweep(self.q, self.jacobian)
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

#[cfg(test)]
mod tests;
