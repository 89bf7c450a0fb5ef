//! Arms as data files: an [`ArmSpec`] is what a JSON arm file holds (`docs/arms.md` documents
//! it key by key), [`ArmSpec::build`] turns it and its URDF into an [`ArmDescription`]. Every
//! preset of [`ArmDescription::preset`] is such a file under `fixtures/arms/`, embedded at
//! compile time.
//!
//! Joints whose limits span more than one turn (a URDF's `continuous` joints, the +-2 pi of
//! many industrial arms) are narrowed to one turn centred on the rest posture
//! ([`one_turn_limits`]): a grasp then has exactly one representative posture, so the solver's
//! restarts cannot land the same grasp at q and q + 2 pi, and the data never split between +pi
//! and -pi far from where the arm works.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use icub_kinematics::{Chain, JointKind, JointLimits, LinearConstraints};
use serde::{Deserialize, Serialize};

use crate::ToolUseError;
use crate::arm::{ArmDescription, BodyFrame, FamilyClassifier, HandAxes};

/// An arm as a file describes it (JSON, `deny_unknown_fields`; `docs/arms.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// A short name, used in file names, reports and model files (e.g. `ur5`).
    pub name: String,
    /// The URDF file, relative to the arm file's directory (or absolute).
    pub urdf: String,
    /// The chain's root link: the frame every position and axis is in.
    pub root_link: String,
    /// The chain's tip link: the hand frame (its origin is the point that holds the tool).
    pub tip_link: String,
    /// The hand's grasp axis (the tool lies along it in the closed hand, its sign the thumb)
    /// and point axis (the finger or approach direction) in the tip frame.
    pub hand: HandAxes,
    /// The rest posture (deg, chain order): where runs from rest start, and the centre of the
    /// one-turn window of wide joints. Absent (and `rest_posture_rad` absent): the pipeline
    /// chooses one (`pipeline::choose_rest_posture`), the middle of the limits until then.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_posture_deg: Option<Vec<f64>>,
    /// The rest posture in rad instead (at most one of the two; model files use this one, so
    /// that a chosen posture is kept to the bit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_posture_rad: Option<Vec<f64>>,
    /// The centre of each wide joint's one-turn window (rad, chain order; the entries of joints
    /// that span at most one turn are ignored); absent: the rest posture. The pipeline sets it
    /// for an arm whose file gives no rest posture (`choose::choose_turn_centres`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_centres_rad: Option<Vec<f64>>,
    /// How postures are told apart into solution families, with one typical posture per
    /// family; absent: one family, `any`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub families: Option<FamiliesSpec>,
    /// Linear joint constraints `A q <= b` beyond the limits (rows of coefficients, rad, and
    /// their bound); absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constraints: Option<LinearConstraints>,
    /// The body's up and front directions in the root frame (needed where a hand orientation
    /// is described relative to the body, and by the placement scan); absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_frame: Option<BodyFrame>,
}

/// The solution families of an arm file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamiliesSpec {
    /// The rule ([`FamilyClassifier`], tag `kind`).
    pub classifier: FamilyClassifier,
    /// One typical posture per family (deg, chain order): the solver's seed when a grasp of
    /// that family is looked for. Each must classify as its family.
    pub postures_deg: Vec<Vec<f64>>,
}

/// An arm file read from disk with the text of its URDF: everything a model file needs to
/// serve the arm again ([`ArmSource::build`]).
///
/// Two sources are equal when their contents are; where they were read from is not compared.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSource {
    /// The file's contents.
    pub spec: ArmSpec,
    /// The URDF's text.
    pub urdf_text: String,
    /// The arm file it was read from ([`ArmSource::load`]); [`ArmSource::build`]'s refusals
    /// then name it. Not written to model files.
    #[serde(skip)]
    pub origin: Option<PathBuf>,
}

impl PartialEq for ArmSource {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec && self.urdf_text == other.urdf_text
    }
}

/// The presets: (name, arm file, URDF), embedded at compile time.
const PRESETS: [(&str, &str, &str); 5] = [
    (
        "icub-left",
        include_str!("../../../fixtures/arms/icub-left.json"),
        icub_kinematics::icub::LEFT_ARM_V2_URDF,
    ),
    (
        "icub-left-torso",
        include_str!("../../../fixtures/arms/icub-left-torso.json"),
        icub_kinematics::icub::LEFT_ARM_V2_TORSO_URDF,
    ),
    (
        "icub-right",
        include_str!("../../../fixtures/arms/icub-right.json"),
        icub_kinematics::icub::RIGHT_ARM_V2_URDF,
    ),
    (
        "icub-right-torso",
        include_str!("../../../fixtures/arms/icub-right-torso.json"),
        icub_kinematics::icub::RIGHT_ARM_V2_TORSO_URDF,
    ),
    (
        "panda",
        include_str!("../../../fixtures/arms/panda.json"),
        crate::arm::PANDA_URDF,
    ),
];

/// Where the preset arm files lie, relative to the workspace root.
pub const PRESET_DIR: &str = "fixtures/arms";

fn file_error(path: &Path, field: impl Into<String>, reason: impl Into<String>) -> ToolUseError {
    ToolUseError::ArmFile {
        path: path.to_path_buf(),
        field: field.into(),
        reason: reason.into(),
    }
}

impl ArmSource {
    /// A preset by name ([`ArmDescription::PRESETS`]): its embedded arm file and URDF.
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] for an unknown name, listing the known ones;
    /// [`ToolUseError::ArmFile`] if an embedded file does not parse (a build defect).
    pub fn preset(name: &str) -> Result<Self, ToolUseError> {
        let Some((_, json, urdf)) = PRESETS.iter().find(|(n, _, _)| *n == name) else {
            return Err(ToolUseError::arm(
                "name",
                format!(
                    "unknown arm `{name}` (known: {})",
                    ArmDescription::PRESETS.join(", ")
                ),
            ));
        };
        let path = PathBuf::from(format!("{PRESET_DIR}/{name}.json"));
        Ok(Self {
            spec: ArmSpec::from_json(json, &path)?,
            urdf_text: (*urdf).to_owned(),
            origin: None,
        })
    }

    /// Reads an arm file and the URDF it names (relative to the file's directory).
    ///
    /// # Errors
    /// [`ToolUseError::ArmFile`] naming the file and the field: unreadable, not JSON, an
    /// unknown or missing key, a wrong type, an unreadable URDF.
    pub fn load(path: &Path) -> Result<Self, ToolUseError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| file_error(path, "", format!("cannot read: {e}")))?;
        let spec = ArmSpec::from_json(&text, path)?;
        let urdf_path = path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(&spec.urdf);
        let urdf_text = std::fs::read_to_string(&urdf_path).map_err(|e| {
            file_error(
                path,
                "urdf",
                format!("cannot read {}: {e}", urdf_path.display()),
            )
        })?;
        Ok(Self {
            spec,
            urdf_text,
            origin: Some(path.to_path_buf()),
        })
    }

    /// A preset name or a path to an arm file: a string naming an existing file, or ending in
    /// `.json`, is a file; anything else a preset.
    ///
    /// # Errors
    /// As [`ArmSource::preset`] and [`ArmSource::load`].
    pub fn resolve(name_or_path: &str) -> Result<Self, ToolUseError> {
        let path = Path::new(name_or_path);
        if name_or_path.ends_with(".json") || path.is_file() {
            Self::load(path)
        } else {
            Self::preset(name_or_path)
        }
    }

    /// The arm: [`ArmSpec::build`] on the URDF text.
    ///
    /// # Errors
    /// As [`ArmSpec::build`]; for a source read from a file ([`ArmSource::origin`]) its
    /// refusals are [`ToolUseError::ArmFile`] naming the file and the key (the URDF's under
    /// `urdf`).
    pub fn build(&self) -> Result<ArmDescription, ToolUseError> {
        let built = self.spec.build(&self.urdf_text).map_err(|e| {
            let Some(path) = &self.origin else {
                return e;
            };
            match e {
                ToolUseError::Arm { field, reason } => file_error(path, field, reason),
                ToolUseError::Kinematics(k) => file_error(
                    path,
                    "urdf",
                    format!("{} (with `root_link` and `tip_link`): {k}", self.spec.urdf),
                ),
                other => other,
            }
        })?;
        Ok(built.with_source(self.clone()))
    }

    /// This source with the rest posture `q` (rad), as the pipeline records a posture it chose.
    #[must_use]
    pub fn with_rest_posture_rad(mut self, q: Vec<f64>) -> Self {
        self.spec.rest_posture_deg = None;
        self.spec.rest_posture_rad = Some(q);
        self
    }

    /// Which joints of the URDF as shipped span more than one turn (the ones
    /// [`one_turn_limits`] narrows), chain order.
    ///
    /// # Errors
    /// The loader's errors.
    pub fn wide_joints(&self) -> Result<Vec<bool>, ToolUseError> {
        let chain = self.urdf_chain()?;
        Ok(chain
            .limits()
            .iter()
            .zip(chain.joint_kinds())
            .map(|(l, k)| *k == JointKind::Revolute && l.upper - l.lower > 2.0 * PI + 1e-9)
            .collect())
    }

    /// The joint limits of the URDF as shipped (before [`one_turn_limits`]), chain order.
    ///
    /// # Errors
    /// The loader's errors.
    pub fn urdf_limits(&self) -> Result<Vec<JointLimits>, ToolUseError> {
        Ok(self.urdf_chain()?.limits().to_vec())
    }

    fn urdf_chain(&self) -> Result<Chain, ToolUseError> {
        Ok(Chain::from_urdf_str(
            &self.urdf_text,
            &self.spec.root_link,
            &self.spec.tip_link,
        )?)
    }

    /// This source with the wide joints' window centres `c` (rad, [`ArmSpec::turn_centres_rad`]).
    #[must_use]
    pub fn with_turn_centres_rad(mut self, c: Vec<f64>) -> Self {
        self.spec.turn_centres_rad = Some(c);
        self
    }
}

impl ArmSpec {
    /// Parses an arm file's text; errors name `path` and the field.
    ///
    /// # Errors
    /// [`ToolUseError::ArmFile`] for malformed JSON, an unknown or missing key or a wrong type.
    pub fn from_json(text: &str, path: &Path) -> Result<Self, ToolUseError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let field = e.path().to_string();
            let field = if field == "." { String::new() } else { field };
            file_error(path, field, e.into_inner().to_string())
        })
    }

    /// The rest posture the file gives (rad), if any.
    ///
    /// # Errors
    /// [`ToolUseError::Arm`] (`rest_posture_rad`) if both keys are given.
    pub fn rest_posture(&self) -> Result<Option<Vec<f64>>, ToolUseError> {
        match (&self.rest_posture_deg, &self.rest_posture_rad) {
            (Some(_), Some(_)) => Err(ToolUseError::arm(
                "rest_posture_rad",
                "give the rest posture once, in deg or in rad",
            )),
            (Some(d), None) => Ok(Some(d.iter().map(|x| x.to_radians()).collect())),
            (None, Some(r)) => Ok(Some(r.clone())),
            (None, None) => Ok(None),
        }
    }

    /// Whether the file gives a rest posture.
    pub fn has_rest_posture(&self) -> bool {
        self.rest_posture_deg.is_some() || self.rest_posture_rad.is_some()
    }

    /// The arm: the chain from `root_link` to `tip_link` of `urdf_text`, wide joints narrowed to
    /// one turn about `turn_centres_rad`, else the rest posture, else the middle of the limits
    /// ([`one_turn_limits`]; the rest posture then wrapped into the window, [`wrap_into`]), then the hand, rest posture (the middle of the limits if none), body frame,
    /// constraints and families, each checked against the chain.
    ///
    /// # Errors
    /// The loader's [`ToolUseError::Kinematics`] (a malformed URDF, a missing link), and
    /// [`ToolUseError::Arm`] naming the field for an axis, posture, constraint or family the
    /// chain refuses (a middle-of-limits rest posture that breaks the constraints asks for a
    /// rest posture in the file).
    pub fn build(&self, urdf_text: &str) -> Result<ArmDescription, ToolUseError> {
        if self.name.trim().is_empty() {
            return Err(ToolUseError::arm("name", "must not be empty"));
        }
        let chain = Chain::from_urdf_str(urdf_text, &self.root_link, &self.tip_link)?;
        let given = self.rest_posture()?;
        if let Some(q) = &given {
            crate::error::finite_vec("rest_posture", q, chain.dof())
                .map_err(|e| ToolUseError::arm("rest_posture", e.to_string()))?;
        }
        if let Some(c) = &self.turn_centres_rad {
            crate::error::finite_vec("turn_centres_rad", c, chain.dof())
                .map_err(|e| ToolUseError::arm("turn_centres_rad", e.to_string()))?;
        }
        let centre: Vec<f64> = match (&self.turn_centres_rad, &given) {
            (Some(c), _) => c.clone(),
            (None, Some(q)) => q.clone(),
            (None, None) => chain.limits().iter().map(middle).collect(),
        };
        let limits = one_turn_limits(chain.limits(), chain.joint_kinds(), &centre);
        let chain = chain.with_limits(limits)?;
        // A rest posture outside a wide joint's window is the same posture a turn away.
        let rest = match given {
            Some(q) => wrap_into(&q, chain.limits(), chain.joint_kinds()),
            None => chain.limits().iter().map(middle).collect(),
        };
        let mut arm = ArmDescription::new(self.name.clone(), chain, self.hand, rest)?;
        if let Some(body) = self.body_frame {
            arm = arm.with_body_frame(body)?;
        }
        if let Some(c) = &self.constraints {
            arm = arm.with_constraints(c.clone())?;
        }
        if let Some(f) = &self.families {
            // Into the wide joints' windows, as the rest posture.
            let postures = f
                .postures_deg
                .iter()
                .map(|q| {
                    let rad: Vec<f64> = q.iter().map(|x| x.to_radians()).collect();
                    if rad.len() == arm.dof() {
                        wrap_into(&rad, arm.limits(), arm.chain().joint_kinds())
                    } else {
                        rad
                    }
                })
                .collect();
            arm = arm
                .with_families(f.classifier.clone(), postures)
                .map_err(|e| match e {
                    ToolUseError::Arm { field, reason } => ToolUseError::Arm {
                        field: field.replace("family_postures", "families.postures_deg"),
                        reason,
                    },
                    other => other,
                })?;
        }
        Ok(arm)
    }
}

/// `q` with every revolute joint outside its limits moved by whole turns into them where a
/// turn does it (the same pose); other entries unchanged.
pub fn wrap_into(q: &[f64], limits: &[JointLimits], kinds: &[JointKind]) -> Vec<f64> {
    q.iter()
        .zip(limits)
        .zip(kinds)
        .map(|((&v, l), k)| {
            if *k != JointKind::Revolute || l.contains(v) || !v.is_finite() {
                return v;
            }
            let turns = ((l.lower - v) / (2.0 * PI)).ceil();
            let w = v + turns * 2.0 * PI;
            if l.contains(w) { w } else { v }
        })
        .collect()
}

/// The middle of a joint's limits, 0 where a bound is infinite.
fn middle(l: &JointLimits) -> f64 {
    if l.lower.is_finite() && l.upper.is_finite() {
        0.5 * (l.lower + l.upper)
    } else {
        0.0
    }
}

/// The limits with every revolute joint whose range is wider than one turn (2 pi, or
/// unbounded) narrowed to one turn, [c - pi, c + pi] about its entry c of `centre`, shifted
/// inside the original limits where c lies nearer than pi to one of them (so the window is
/// always a whole turn); every other joint unchanged.
pub fn one_turn_limits(
    limits: &[JointLimits],
    kinds: &[JointKind],
    centre: &[f64],
) -> Vec<JointLimits> {
    limits
        .iter()
        .zip(kinds)
        .zip(centre)
        .map(|((l, k), &c)| {
            if *k == JointKind::Revolute && l.upper - l.lower > 2.0 * PI + 1e-9 {
                let lower = (c - PI).max(l.lower).min(l.upper - 2.0 * PI);
                JointLimits {
                    lower,
                    upper: lower + 2.0 * PI,
                }
            } else {
                *l
            }
        })
        .collect()
}
