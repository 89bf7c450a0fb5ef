//! An arm description: the kinematic chain, its extra joint constraints, the hand's axes, the
//! body's up and front directions and a classifier of the inverse kinematics' solution
//! families. Another arm is a new value of
//! [`ArmDescription`], not a code change.

use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::{Chain, JointLimits, LinearConstraints, SolverConfig, icub};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use stick_tool::Grasp;

use crate::ToolUseError;
use crate::error::finite_vec;

/// The hand's axes in the tip frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandAxes {
    /// The grasp axis d (tip frame): the axis a stick lies along when held; its sign is the
    /// thumb's direction.
    pub grasp_axis: DVec3,
    /// The point axis (tip frame): the finger direction, orthogonal to the grasp axis.
    pub point_axis: DVec3,
}

/// Two directions of the body in the root frame, for hand orientations that are described
/// relative to the body (a point axis tilted up or down, facing away from the body).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyFrame {
    /// Up (against gravity).
    pub up: DVec3,
    /// Away from the body, orthogonal to `up` (in front of the robot).
    pub front: DVec3,
}

impl BodyFrame {
    /// The iCub's root frame: z up, x pointing backward, so the front is -x.
    pub fn icub() -> Self {
        Self {
            up: DVec3::Z,
            front: DVec3::NEG_X,
        }
    }
}

/// How a posture is assigned to one of the inverse kinematics' solution families (the upper
/// and lower solutions of the paper's Sect. 4.2 on the iCub).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FamilyClassifier {
    /// One family only.
    Single {
        /// Its name.
        name: String,
    },
    /// By the sign of a tip-frame axis along a base-frame direction: family 0 where
    /// `(R tip_axis) . base_direction > 0`, family 1 where it is negative, none where it is 0.
    TipAxisSign {
        /// The axis in the tip frame (e.g. the iCub's point axis, hand x).
        tip_axis: DVec3,
        /// The base-frame direction it is read along (e.g. root +z, up).
        base_direction: DVec3,
        /// The names of family 0 (positive) and family 1 (negative).
        names: [String; 2],
    },
    /// By the sign of one joint angle relative to a threshold (e.g. an elbow or wrist flip):
    /// family 0 where `q[joint] > threshold_rad`, family 1 where it is below.
    JointSign {
        /// Index of the joint (chain order).
        joint: usize,
        /// The angle separating the families (rad).
        threshold_rad: f64,
        /// The names of family 0 (above) and family 1 (below).
        names: [String; 2],
    },
}

impl FamilyClassifier {
    /// The iCub's: the point axis (hand x) tilted up is `upper`, down is `lower` (the sign of
    /// the "z-value of the hand orientation" of the paper's Fig. 9 right).
    pub fn icub() -> Self {
        Self::TipAxisSign {
            tip_axis: icub::POINT_AXIS,
            base_direction: DVec3::Z,
            names: ["upper".into(), "lower".into()],
        }
    }

    /// The family names, index order.
    pub fn names(&self) -> Vec<&str> {
        match self {
            Self::Single { name } => vec![name.as_str()],
            Self::TipAxisSign { names, .. } | Self::JointSign { names, .. } => {
                names.iter().map(String::as_str).collect()
            }
        }
    }

    /// Number of families.
    pub fn n_families(&self) -> usize {
        match self {
            Self::Single { .. } => 1,
            _ => 2,
        }
    }

    /// The family of a posture `q` whose tip pose is `pose`; `None` on the boundary or for
    /// non-finite values.
    pub fn classify(&self, pose: &DAffine3, q: &[f64]) -> Option<usize> {
        let sign = |v: f64| {
            if v > 0.0 {
                Some(0)
            } else if v < 0.0 {
                Some(1)
            } else {
                None
            }
        };
        match self {
            Self::Single { .. } => Some(0),
            Self::TipAxisSign {
                tip_axis,
                base_direction,
                ..
            } => sign((pose.matrix3 * *tip_axis).dot(*base_direction)),
            Self::JointSign {
                joint,
                threshold_rad,
                ..
            } => q.get(*joint).and_then(|v| sign(v - threshold_rad)),
        }
    }

    fn validate(&self, dof: usize) -> Result<(), ToolUseError> {
        let names = self.names();
        if names.iter().any(|n| n.is_empty()) || (names.len() == 2 && names[0] == names[1]) {
            return Err(ToolUseError::arm(
                "families.names",
                format!("need distinct, non-empty names, got {names:?}"),
            ));
        }
        match self {
            Self::Single { .. } => Ok(()),
            Self::TipAxisSign {
                tip_axis,
                base_direction,
                ..
            } => {
                for (field, v) in [("tip_axis", tip_axis), ("base_direction", base_direction)] {
                    if !(v.is_finite() && v.length() > 1e-9) {
                        return Err(ToolUseError::arm(
                            format!("families.{field}"),
                            format!("must be finite and non-zero, got {v}"),
                        ));
                    }
                }
                Ok(())
            }
            Self::JointSign {
                joint,
                threshold_rad,
                ..
            } => {
                if *joint >= dof {
                    return Err(ToolUseError::arm(
                        "families.joint",
                        format!("joint {joint} does not exist in a {dof}-joint chain"),
                    ));
                }
                if !threshold_rad.is_finite() {
                    return Err(ToolUseError::arm(
                        "families.threshold_rad",
                        "must be finite",
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Everything the coupled model needs to know about an arm.
///
/// Built with [`ArmDescription::new`] and the builder-lite `with_*` methods, each of which
/// checks the new part against the chain; [`ArmDescription::icub_left_v2`] is the iCub preset.
#[derive(Clone, Debug)]
pub struct ArmDescription {
    name: String,
    chain: Chain,
    constraints: Option<LinearConstraints>,
    hand: HandAxes,
    body: Option<BodyFrame>,
    families: FamilyClassifier,
    rest_posture: Vec<f64>,
    family_postures: Vec<Vec<f64>>,
    /// The arm file and URDF it was built from, if any (model files embed it).
    source: Option<Box<crate::ArmSource>>,
}

fn unit(field: &str, v: DVec3) -> Result<DVec3, ToolUseError> {
    if !v.is_finite() {
        return Err(ToolUseError::arm(field, format!("{v} is not finite")));
    }
    v.try_normalize()
        .filter(|_| v.length() > 1e-9)
        .ok_or_else(|| ToolUseError::arm(field, "must be non-zero"))
}

impl ArmDescription {
    /// An arm from its chain, hand axes and rest posture (the posture a run starts from when
    /// nothing else is known); one solution family until [`ArmDescription::with_families`].
    /// The axes are normalised.
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] for zero, non-finite or non-orthogonal axes, or a rest posture of
    /// the wrong length or outside the joint limits.
    pub fn new(
        name: impl Into<String>,
        chain: Chain,
        hand: HandAxes,
        rest_posture: Vec<f64>,
    ) -> Result<Self, ToolUseError> {
        let grasp_axis = unit("hand.grasp_axis", hand.grasp_axis)?;
        let point_axis = unit("hand.point_axis", hand.point_axis)?;
        if grasp_axis.dot(point_axis).abs() > 1e-6 {
            return Err(ToolUseError::arm(
                "hand.point_axis",
                format!(
                    "must be orthogonal to the grasp axis (dot {})",
                    grasp_axis.dot(point_axis)
                ),
            ));
        }
        let arm = Self {
            name: name.into(),
            chain,
            constraints: None,
            hand: HandAxes {
                grasp_axis,
                point_axis,
            },
            body: None,
            families: FamilyClassifier::Single { name: "any".into() },
            rest_posture: Vec::new(),
            family_postures: Vec::new(),
            source: None,
        };
        arm.check_posture("rest_posture", &rest_posture)?;
        Ok(Self {
            family_postures: vec![rest_posture.clone()],
            rest_posture,
            ..arm
        })
    }

    /// This arm with another rest posture (the start of every run from rest, and of the IK
    /// ELM's approach sequences).
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] for a posture of the wrong length, not finite, outside the joint
    /// limits or violating the constraints.
    pub fn with_rest_posture(mut self, q: Vec<f64>) -> Result<Self, ToolUseError> {
        self.check_posture("rest_posture", &q)?;
        if let Some(s) = self.source.take() {
            self.source = Some(Box::new(s.with_rest_posture_rad(q.clone())));
        }
        self.rest_posture = q;
        Ok(self)
    }

    /// This arm recording the arm file and URDF it was built from ([`ArmDescription::source`]).
    pub(crate) fn with_source(mut self, source: crate::ArmSource) -> Self {
        self.source = Some(Box::new(source));
        self
    }

    /// The arm file and URDF this arm was built from ([`crate::ArmSource::build`]), with the
    /// rest posture in use; `None` for an arm built in code.
    pub fn source(&self) -> Option<&crate::ArmSource> {
        self.source.as_deref()
    }

    /// This arm with linear joint constraints `A q <= b` (kept by the solver and by
    /// [`ArmDescription::random_posture`]).
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] if the constraints have the wrong width or bad values, or the rest
    /// posture violates them.
    pub fn with_constraints(
        mut self,
        constraints: LinearConstraints,
    ) -> Result<Self, ToolUseError> {
        constraints
            .validate(self.chain.dof())
            .map_err(|e| ToolUseError::arm("constraints", e.to_string()))?;
        self.constraints = Some(constraints);
        let rest = self.rest_posture.clone();
        self.check_posture("rest_posture", &rest)?;
        for (i, q) in self.family_postures.clone().iter().enumerate() {
            self.check_posture(&format!("family_postures[{i}]"), q)?;
        }
        Ok(self)
    }

    /// This arm with a family classifier and one typical posture per family (the solver's seed
    /// and null-space rest posture when a family's solution is looked for).
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] for a classifier that does not fit the chain, a wrong number of
    /// postures, or a posture outside the limits or constraints or not of its family.
    pub fn with_families(
        mut self,
        families: FamilyClassifier,
        family_postures: Vec<Vec<f64>>,
    ) -> Result<Self, ToolUseError> {
        families.validate(self.chain.dof())?;
        if family_postures.len() != families.n_families() {
            return Err(ToolUseError::arm(
                "family_postures",
                format!(
                    "need one posture per family ({}), got {}",
                    families.n_families(),
                    family_postures.len()
                ),
            ));
        }
        for (i, q) in family_postures.iter().enumerate() {
            self.check_posture(&format!("family_postures[{i}]"), q)?;
            let pose = self.chain.forward(q)?;
            if families.classify(&pose, q) != Some(i) {
                return Err(ToolUseError::arm(
                    format!("family_postures[{i}]"),
                    format!("is not of family `{}`", families.names()[i]),
                ));
            }
        }
        self.families = families;
        self.family_postures = family_postures;
        Ok(self)
    }

    /// This arm with a body frame (needed by [`ArmDescription::grasp_orientation`]); the
    /// directions are normalised.
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] for zero, non-finite or non-orthogonal directions.
    pub fn with_body_frame(mut self, body: BodyFrame) -> Result<Self, ToolUseError> {
        let up = unit("body.up", body.up)?;
        let front = unit("body.front", body.front)?;
        if up.dot(front).abs() > 1e-6 {
            return Err(ToolUseError::arm(
                "body.front",
                format!("must be orthogonal to up (dot {})", up.dot(front)),
            ));
        }
        self.body = Some(BodyFrame { up, front });
        Ok(self)
    }

    /// The iCub left arm, hardware version 2 (iKin's `iCubArm("left_v2")`, torso blocked):
    /// [`ArmDescription::icub_v2`] for the left side.
    ///
    /// # Errors
    /// None in practice (the preset is tested); the `Result` is the loader's.
    pub fn icub_left_v2() -> Result<Self, ToolUseError> {
        Self::icub_v2(icub::Side::Left, icub::Torso::Blocked)
    }

    /// The iCub left arm v2 with the torso released (iKin's 10-joint arm chain: torso pitch,
    /// roll, yaw, then the 7 arm joints): [`ArmDescription::icub_v2`].
    ///
    /// # Errors
    /// None in practice (the preset is tested); the `Result` is the loader's.
    pub fn icub_left_v2_torso() -> Result<Self, ToolUseError> {
        Self::icub_v2(icub::Side::Left, icub::Torso::Free)
    }

    /// The names [`ArmDescription::preset`] knows.
    pub const PRESETS: [&'static str; 5] = [
        "icub-left",
        "icub-left-torso",
        "icub-right",
        "icub-right-torso",
        "panda",
    ];

    /// The Franka Emika Panda (7 joints) from its published URDF ([`PANDA_URDF`]), base
    /// `panda_link0`, tip `panda_hand_tcp` (the point between the fingertips, 0.1034 m beyond
    /// the hand along its z).
    ///
    /// - Hand axes: the fingers close along the hand's y axis and approach along its z axis,
    ///   so a stick held between the closed fingers lies along the hand's x axis, the grasp
    ///   axis; the point axis is z. The gripper is symmetric under a half turn about z and
    ///   has no thumb: the grasp axis' sign is only the name of the hand's +x side, which the
    ///   stick's morphology then assigns like a thumb (a gripper with a marked jaw).
    /// - Solution families: the approach axis (hand z) pointing down (`above`) or up (`below`),
    ///   a [`FamilyClassifier::TipAxisSign`]. Measured (`examples/panda_families.rs`): for 40
    ///   grasps on a stick 0.5 m in front of the base and 0.3 m up, solved from 40 random
    ///   starts each, the solver found both at every grasp (691 and 472 of 1163 solutions);
    ///   every single joint also takes both signs at every grasp, so no joint sign separates
    ///   postures the way the approach does (the 7-joint arm has a 2-dimensional manifold of
    ///   solutions for a 5-dimensional grasp).
    /// - Rest posture [`PANDA_REST_POSTURE_DEG`], family postures [`PANDA_ABOVE_POSTURE_DEG`]
    ///   and [`PANDA_BELOW_POSTURE_DEG`]; no linear constraints beyond the joint limits; body
    ///   frame z up, front +x.
    ///
    /// # Errors
    /// None in practice (the preset is tested); the `Result` is the loader's.
    pub fn panda() -> Result<Self, ToolUseError> {
        Self::preset("panda")
    }

    /// A preset by its name ([`ArmDescription::PRESETS`], the names [`ArmDescription::name`]
    /// gives): `icub-left`, `icub-left-torso`, `icub-right`, `icub-right-torso` or `panda`,
    /// read from its arm file `fixtures/arms/<name>.json` (embedded at compile time,
    /// [`crate::ArmSource::preset`]), like any arm file.
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] for an unknown name, listing the known ones.
    pub fn preset(name: &str) -> Result<Self, ToolUseError> {
        crate::ArmSource::preset(name)?.build()
    }

    /// One iCub arm, hardware version 2 (iKin's `iCubArm("left_v2")` or `("right_v2")`), with
    /// the torso blocked (7 joints) or released (10 joints, torso first): the
    /// `icub_kinematics::icub` chain and constraints, hand x as the point axis and hand y as the
    /// grasp axis (the thumb's side on both hands), the iCub's body frame
    /// ([`BodyFrame::icub`]), the upper/lower families by the point axis' tilt, rest posture
    /// (-30, 30, 0, 50, 0, 0, 0) deg ([`ICUB_REST_POSTURE_DEG`]), family postures
    /// [`ICUB_UPPER_POSTURE_DEG`] and [`ICUB_LOWER_POSTURE_DEG`] (near the means of the
    /// paper-reading D2's families, checked to classify as their family), the torso at 0.
    /// The right arm mirrors the left, so the same arm angles are the mirrored postures.
    /// Names: `icub-left`, `icub-left-torso`, `icub-right`, `icub-right-torso`.
    ///
    /// # Errors
    /// None in practice (the presets are tested); the `Result` is the loader's.
    pub fn icub_v2(side: icub::Side, torso: icub::Torso) -> Result<Self, ToolUseError> {
        Self::preset(&match torso {
            icub::Torso::Blocked => format!("icub-{}", side.name()),
            icub::Torso::Free => format!("icub-{}-torso", side.name()),
        })
    }

    fn check_posture(&self, field: &str, q: &[f64]) -> Result<(), ToolUseError> {
        finite_vec(field, q, self.chain.dof())
            .map_err(|e| ToolUseError::arm(field, e.to_string()))?;
        if let Some((j, l)) = self
            .chain
            .limits()
            .iter()
            .enumerate()
            .find(|(j, l)| !l.contains(q[*j]))
        {
            return Err(ToolUseError::arm(
                field,
                format!(
                    "joint {j} = {} rad is outside its limits [{}, {}]",
                    q[j], l.lower, l.upper
                ),
            ));
        }
        if let Some(c) = &self.constraints
            && !c.is_satisfied(q, 1e-9)
        {
            return Err(ToolUseError::arm(
                field,
                format!("violates the linear constraints by {}", c.max_violation(q)),
            ));
        }
        Ok(())
    }

    /// A short name (used in file names and reports), e.g. `icub-left`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The kinematic chain (ground-truth FK and Jacobian).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The joint limits (chain order).
    pub fn limits(&self) -> &[JointLimits] {
        self.chain.limits()
    }

    /// The extra linear joint constraints, if any.
    pub fn constraints(&self) -> Option<&LinearConstraints> {
        self.constraints.as_ref()
    }

    /// The hand's axes (unit, tip frame).
    pub fn hand(&self) -> HandAxes {
        self.hand
    }

    /// The body frame, if set.
    pub fn body_frame(&self) -> Option<BodyFrame> {
        self.body
    }

    /// The hand orientation (tip-frame vectors to root-frame vectors) that puts the grasp axis
    /// along `grasp_axis` (root frame, normalised here) and tilts the point axis by `psi_rad`
    /// out of the horizontal: with v = up projected onto the plane normal to d (normalised) and
    /// h the unit vector normal to d and v on the front side, the point axis goes to
    /// a = cos(psi) h + sin(psi) v. Positive psi tilts the point axis up. This is
    /// [`icub_kinematics::tilted_grasp_frame`] with the arm's body frame, mapped onto the hand's
    /// tip axes: for the iCub presets (point and grasp axes the tip x and y axes) the same bits
    /// as `icub_kinematics::icub::grasp_orientation_with_psi`.
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] (`body_frame`) if the arm has no body frame;
    /// [`ToolUseError::Input`] if `grasp_axis` is zero, not finite or vertical (v is then
    /// undefined), if `psi_rad` is not finite, or if h is orthogonal to the front (the front
    /// side is then undefined).
    pub fn grasp_orientation(
        &self,
        grasp_axis: DVec3,
        psi_rad: f64,
    ) -> Result<DMat3, ToolUseError> {
        let body = self.body.ok_or_else(|| {
            ToolUseError::arm(
                "body_frame",
                format!(
                    "arm `{}` has no body frame (ArmDescription::with_body_frame)",
                    self.name
                ),
            )
        })?;
        let root = icub_kinematics::tilted_grasp_frame(grasp_axis, psi_rad, body.up, body.front)
            .map_err(|e| ToolUseError::input("grasp orientation", e.to_string()))?;
        // Root images of (point axis, grasp axis, point x grasp), times the inverse of the same
        // frame in the tip; skipped where the tip frame is the identity (exactly, no rounding).
        let (p, g) = (self.hand.point_axis, self.hand.grasp_axis);
        let tip = DMat3::from_cols(p, g, p.cross(g));
        Ok(if tip == DMat3::IDENTITY {
            root
        } else {
            root * tip.transpose()
        })
    }

    /// The family classifier.
    pub fn families(&self) -> &FamilyClassifier {
        &self.families
    }

    /// The rest posture.
    pub fn rest_posture(&self) -> &[f64] {
        &self.rest_posture
    }

    /// The typical posture of family `family` (panics if out of range).
    #[track_caller]
    pub fn family_posture(&self, family: usize) -> &[f64] {
        &self.family_postures[family]
    }

    /// Whether `q` lies within the joint limits and the constraints (tolerance 1e-9).
    pub fn contains(&self, q: &[f64]) -> bool {
        self.check_posture("q", q).is_ok()
    }

    /// Checks a posture given as input.
    ///
    /// # Errors
    /// [`ToolUseError::Input`] for a wrong length or non-finite entry.
    pub fn check_input(&self, what: &str, q: &[f64]) -> Result<(), ToolUseError> {
        finite_vec(what, q, self.dof())
    }

    /// The hand configuration (root frame) and tip pose of posture `q`: FK position and grasp
    /// axis.
    ///
    /// # Errors
    /// A kinematics error for a `q` of the wrong length or with non-finite entries.
    pub fn grasp_of(&self, q: &[f64]) -> Result<(Grasp, DAffine3), ToolUseError> {
        let pose = self.chain.forward(q)?;
        Ok((
            Grasp::new(pose.translation, pose.matrix3 * self.hand.grasp_axis),
            pose,
        ))
    }

    /// The family of posture `q` (by FK), `None` on the boundary.
    ///
    /// # Errors
    /// As [`ArmDescription::grasp_of`].
    pub fn family_of(&self, q: &[f64]) -> Result<Option<usize>, ToolUseError> {
        let pose = self.chain.forward(q)?;
        Ok(self.families.classify(&pose, q))
    }

    /// The solver config `base` plus this arm's constraints.
    pub fn solver_config(&self, base: &SolverConfig) -> SolverConfig {
        let mut cfg = base.clone();
        cfg.constraints = self.constraints.clone();
        cfg
    }

    /// Lower and upper joint bounds (rad) as two vectors, for a box on the IK ELM's state;
    /// unbounded joints give infinite bounds.
    pub fn joint_box(&self) -> (Vec<f64>, Vec<f64>) {
        self.limits().iter().map(|l| (l.lower, l.upper)).unzip()
    }

    /// A posture drawn uniformly from the joint box (infinite limits read as [-pi, pi]) among
    /// those satisfying the constraints, by rejection (at most `max_tries` draws).
    ///
    /// # Errors
    /// [`ToolUseError::Generation`] if no draw satisfies the constraints.
    pub fn random_posture<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        max_tries: usize,
    ) -> Result<Vec<f64>, ToolUseError> {
        let mut q = vec![0.0; self.dof()];
        for _ in 0..max_tries {
            for (v, l) in q.iter_mut().zip(self.limits()) {
                let lo = if l.lower.is_finite() {
                    l.lower
                } else {
                    -std::f64::consts::PI
                };
                let hi = if l.upper.is_finite() {
                    l.upper
                } else {
                    std::f64::consts::PI
                };
                *v = if hi > lo {
                    rng.random_range(lo..hi)
                } else {
                    lo
                };
            }
            if self
                .constraints
                .as_ref()
                .is_none_or(|c| c.is_satisfied(&q, 0.0))
            {
                return Ok(q);
            }
        }
        Err(ToolUseError::Generation {
            what: format!("a random posture of `{}`", self.name),
            reason: format!("no draw of {max_tries} satisfied the constraints"),
        })
    }
}

/// The Franka Emika Panda URDF as vendored (`fixtures/robots/franka_panda/panda.urdf`, from
/// Gepetto/example-robot-data, Apache-2.0; `SOURCE.md` beside it), embedded at compile time.
pub const PANDA_URDF: &str = include_str!("../../../fixtures/robots/franka_panda/panda.urdf");
/// The Panda's rest posture (deg): the `ready` pose of Franka's ROS examples (franka_ros
/// `move_to_start`: 0, -45, 0, -135, 0, 90, 45), the gripper pointing down in front of the
/// base.
pub const PANDA_REST_POSTURE_DEG: [f64; 7] = [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0];
/// The Panda's typical posture of the `above` family (deg): the medoid of the cartesian
/// solver's solutions with the fingers pointing down, for 40 grasps on a stick 0.5 m in front
/// of the base, 0.3 m up, each solved from 40 random starts
/// (`cargo run --release -p tool-use --example panda_families`).
pub const PANDA_ABOVE_POSTURE_DEG: [f64; 7] = [1.0, 0.0, 4.0, -121.0, 1.0, 111.0, -40.0];
/// The Panda's typical posture of the `below` family (deg): the medoid of the solutions with
/// the fingers pointing up, from the same measurement.
pub const PANDA_BELOW_POSTURE_DEG: [f64; 7] = [21.0, 71.0, -34.0, -91.0, -85.0, 26.0, 30.0];

/// The iCub's rest posture (deg): shoulder pitch -30, roll 30, yaw 0, elbow 50, wrist neutral
/// (a relaxed arm in front of the body; D2's solver start).
pub const ICUB_REST_POSTURE_DEG: [f64; 7] = [-30.0, 30.0, 0.0, 50.0, 0.0, 0.0, 0.0];
/// The iCub's typical upper-family posture (deg), the seed of its upper solutions.
pub const ICUB_UPPER_POSTURE_DEG: [f64; 7] = [-40.0, 40.0, 30.0, 70.0, 0.0, -20.0, 0.0];
/// The iCub's typical lower-family posture (deg), the seed of its lower solutions.
pub const ICUB_LOWER_POSTURE_DEG: [f64; 7] = [-35.0, 50.0, 50.0, 70.0, -20.0, -20.0, 12.0];
