//! What a model file records about the world it was trained for ([`ModelDomain`]: the tool,
//! the tool-pose range it serves, the rule that judges a grasp), and the checks of a tool
//! pose against that range ([`check_tool_pose`]).

use serde::{Deserialize, Serialize};
use stick_tool::ToolConfigRange;

use crate::ToolUseError;
use crate::trials::{MAX_TOOL_TRANSLATION_M, SuccessRule, check_tool_range};

/// A model's domain: the tool it grasps, the tool poses it was trained on and the rule by
/// which an answer is a success. `T` is the tool's type: [`crate::pipeline::ToolSpec`] for a
/// one-arm [`crate::CoupledModel`], [`stick_tool::BimanualStick`] for a
/// [`crate::bimanual::BimanualModel`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelDomain<T> {
    /// The tool, its geometry and thumb morphology, in the nominal tool frame.
    pub tool: T,
    /// The tool-pose range the model serves: its trials' range within its data's (the
    /// pipeline's presets draw the data over 1.5 times it, `pipeline::DATA_RANGE_FACTOR`).
    pub tool_range: ToolConfigRange,
    /// The judge's tolerances (the trials' `success_position_m` and `success_axis_rad`).
    pub judge: SuccessRule,
}

impl<T> ModelDomain<T> {
    /// Checks the range ([`check_tool_range`]) and the judge ([`SuccessRule::validate`]);
    /// the tool's own geometry is its type's to check.
    ///
    /// # Errors
    /// [`ToolUseError::Config`] naming `prefix.tool_range...` or `prefix.judge...`.
    pub fn validate(&self, prefix: &str) -> Result<(), ToolUseError> {
        check_tool_range(&format!("{prefix}.tool_range"), &self.tool_range)?;
        self.judge.validate(&format!("{prefix}.judge"))
    }
}

/// How many half-widths of the trained translation range (at least 1 cm each) a tool pose may
/// move the tool before it is refused as absurd: 10.
pub const ABSURD_RANGE_FACTOR: f64 = 10.0;

/// One component of a tool pose outside the trained range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RangeExcess {
    /// The component, `tool_pose[i]` (0-2 translation s in m, 3-5 angles theta in rad).
    pub field: String,
    /// Its value.
    pub value: f64,
    /// The range's half-width for it (m or rad): the component lies outside [-limit, limit].
    pub limit: f64,
}

/// A tool pose measured against a trained range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RangeCheck {
    /// Every component lies within the range (closed).
    pub inside: bool,
    /// The components that do not, in order.
    pub outside: Vec<RangeExcess>,
}

/// Checks a tool pose p = (s1, s2, s3, theta1, theta2, theta3) (m, rad) given as input: six
/// finite numbers, no translation beyond [`ABSURD_RANGE_FACTOR`] times the trained half-width
/// (the half-width taken as at least 1 cm; [`MAX_TOOL_TRANSLATION_M`] when the range is
/// unknown) and no angle beyond pi; then which components leave the trained range, if known.
///
/// # Errors
/// [`ToolUseError::Input`] naming `tool_pose` (wrong length) or `tool_pose[i]`.
pub fn check_tool_pose(
    pose: &[f64],
    range: Option<&ToolConfigRange>,
) -> Result<RangeCheck, ToolUseError> {
    if pose.len() != 6 {
        return Err(ToolUseError::input(
            "tool_pose",
            format!(
                "expected 6 numbers (s in m, theta in rad), found {}",
                pose.len()
            ),
        ));
    }
    let absurd_m = range.map_or(MAX_TOOL_TRANSLATION_M, |r| {
        ABSURD_RANGE_FACTOR * r.max_translation_m.max(0.01)
    });
    let mut outside = Vec::new();
    for (i, &v) in pose.iter().enumerate() {
        let field = format!("tool_pose[{i}]");
        let (unit, absurd, limit) = if i < 3 {
            ("m", absurd_m, range.map(|r| r.max_translation_m))
        } else {
            ("rad", std::f64::consts::PI, range.map(|r| r.max_angle_rad))
        };
        if !v.is_finite() {
            return Err(ToolUseError::input(field, format!("{v} is not finite")));
        }
        if v.abs() > absurd {
            return Err(ToolUseError::input(
                field,
                format!("{v} {unit} is absurd (beyond +-{absurd} {unit})"),
            ));
        }
        if let Some(limit) = limit.filter(|l| v.abs() > *l) {
            outside.push(RangeExcess {
                field,
                value: v,
                limit,
            });
        }
    }
    Ok(RangeCheck {
        inside: outside.is_empty(),
        outside,
    })
}
