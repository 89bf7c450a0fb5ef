//! The paper's stick (Sect. 4.1): a 1 m segment on the tool frame's x axis with a grasp
//! morphology at its ends.

use glam::DVec3;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::{Grasp, Tool, ToolConfig, ToolError};

/// Which thumb directions the morphology allows at a point of the stick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Allowed {
    /// Only d = +x (thumb toward the right end): the paper's left end zone.
    TowardRight,
    /// Only d = -x (thumb toward the left end): the paper's right end zone.
    TowardLeft,
    /// Both directions: the range of indifference.
    Both,
}

/// Which of the two grasp solutions a grasp axis is: the side its thumb points to
/// (the split of paper Fig. 7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Solution {
    /// Thumb toward the stick's left end (d · axis < 0), the solution of the right end zone.
    Left,
    /// Thumb toward the stick's right end (d · axis >= 0), the solution of the left end zone.
    Right,
}

/// Which way the thumb must point in the end zones of a stick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndThumbs {
    /// The paper's (Sect. 4.1): at the left end the thumb points toward the right end
    /// (d = +x), at the right end toward the left end (d = -x).
    #[default]
    Inward,
    /// The mirror image: at the left end the thumb points toward the left end (d = -x), at the
    /// right end toward the right end (d = +x). This is the pattern an arm shows where it can
    /// hold only the direction pointing away from the middle near each end.
    Outward,
}

impl EndThumbs {
    /// Whether this is [`EndThumbs::Inward`], the paper's.
    pub fn is_inward(&self) -> bool {
        *self == Self::Inward
    }
}

/// The grasp morphology of Sect. 4.1 (e.g. an ergonomic handle at each end).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspMorphology {
    /// Half-width (m) of the central range of indifference where both thumb directions are
    /// valid; the paper's is 0.25 (both axes in -0.25 m to 0.25 m). Beyond it only one
    /// direction is valid, as `end_thumbs` says.
    pub indifference_half_width_m: f64,
    /// The thumb direction of the end zones; the paper's is [`EndThumbs::Inward`] (the default
    /// when a config omits it, and not written when it has that value, so files written before
    /// the field existed read and write the same).
    #[serde(default, skip_serializing_if = "EndThumbs::is_inward")]
    pub end_thumbs: EndThumbs,
}

impl GraspMorphology {
    /// The paper's morphology: indifference in [-0.25, 0.25] m, thumbs pointing inward at the
    /// ends.
    pub fn paper() -> Self {
        Self {
            indifference_half_width_m: 0.25,
            end_thumbs: EndThumbs::Inward,
        }
    }

    /// The thumb directions allowed at coordinate `t` (m) along the stick (boundaries belong to
    /// the range of indifference).
    pub fn allowed_at(&self, t: f64) -> Allowed {
        let w = self.indifference_half_width_m;
        let (left_zone, right_zone) = match self.end_thumbs {
            EndThumbs::Inward => (Allowed::TowardRight, Allowed::TowardLeft),
            EndThumbs::Outward => (Allowed::TowardLeft, Allowed::TowardRight),
        };
        if t < -w {
            left_zone
        } else if t > w {
            right_zone
        } else {
            Allowed::Both
        }
    }
}

/// A straight stick of length `length_m` centred on the tool frame's origin, along its x axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stick {
    /// Length (m); the paper's is 1 m.
    pub length_m: f64,
    /// Which thumb direction is valid where.
    pub morphology: GraspMorphology,
}

impl Stick {
    /// The paper's 1 m stick with its end morphology (Sect. 4.1).
    ///
    /// ```
    /// let stick = stick_tool::Stick::paper();
    /// assert_eq!(stick.length_m, 1.0);
    /// assert_eq!(stick.morphology.indifference_half_width_m, 0.25);
    /// ```
    pub fn paper() -> Self {
        Self {
            length_m: 1.0,
            morphology: GraspMorphology::paper(),
        }
    }

    /// Checks that the length is positive and the range of indifference fits in the stick.
    ///
    /// # Errors
    /// [`ToolError::Invalid`] naming the offending field.
    pub fn validate(&self) -> Result<(), ToolError> {
        if !(self.length_m.is_finite() && self.length_m > 0.0) {
            return Err(ToolError::Invalid {
                field: "length_m",
                reason: format!("must be finite and > 0, got {}", self.length_m),
            });
        }
        let w = self.morphology.indifference_half_width_m;
        if !(w.is_finite() && (0.0..=self.half_length()).contains(&w)) {
            return Err(ToolError::Invalid {
                field: "morphology.indifference_half_width_m",
                reason: format!(
                    "must lie in [0, length/2 = {}], got {w}",
                    self.half_length()
                ),
            });
        }
        Ok(())
    }

    /// Half the length (m).
    pub fn half_length(&self) -> f64 {
        0.5 * self.length_m
    }

    /// The unit stick axis (from the left end to the right end) placed by `config`.
    pub fn axis(&self, config: &ToolConfig) -> DVec3 {
        config.rotation().x_axis
    }

    /// The point at coordinate `t` (m) along the stick placed by `config`.
    pub fn point_at(&self, config: &ToolConfig, t: f64) -> DVec3 {
        config.s + t * self.axis(config)
    }

    /// The end points (left, right) of the stick placed by `config`.
    pub fn ends(&self, config: &ToolConfig) -> (DVec3, DVec3) {
        let h = self.half_length();
        (self.point_at(config, -h), self.point_at(config, h))
    }

    /// The coordinate along the stick of the point nearest to `point`, clamped to the stick.
    pub fn coordinate_of(&self, config: &ToolConfig, point: DVec3) -> f64 {
        let h = self.half_length();
        (point - config.s).dot(self.axis(config)).clamp(-h, h)
    }

    /// How far (m) `point` lies beyond the nearer end of the stick placed by `config`, measured
    /// along the stick's axis: 0 for a point whose projection falls on the stick.
    pub fn distance_beyond_ends(&self, config: &ToolConfig, point: DVec3) -> f64 {
        let t = (point - config.s).dot(self.axis(config));
        (t.abs() - self.half_length()).max(0.0)
    }

    /// Which solution a grasp axis is: the side its thumb points to.
    pub fn solution_of(&self, config: &ToolConfig, grasp: &Grasp) -> Solution {
        if grasp.axis.dot(self.axis(config)) < 0.0 {
            Solution::Left
        } else {
            Solution::Right
        }
    }

    /// Whether the grasp's thumb direction is allowed by the morphology at the grasp's nearest
    /// point of the stick.
    pub fn respects_morphology(&self, config: &ToolConfig, grasp: &Grasp) -> bool {
        let t = self.coordinate_of(config, grasp.position);
        match (
            self.morphology.allowed_at(t),
            self.solution_of(config, grasp),
        ) {
            (Allowed::Both, _) => true,
            (Allowed::TowardRight, s) => s == Solution::Right,
            (Allowed::TowardLeft, s) => s == Solution::Left,
        }
    }

    /// A valid grasp at coordinate `t` (m) with the given solution, placed by `config`.
    pub fn grasp_at(&self, config: &ToolConfig, t: f64, solution: Solution) -> Grasp {
        let axis = self.axis(config);
        let d = match solution {
            Solution::Right => axis,
            Solution::Left => -axis,
        };
        Grasp::new(self.point_at(config, t), d)
    }
}

impl Tool for Stick {
    /// The coordinate along the stick is uniform over its length; the thumb direction is the one
    /// the morphology allows there, or either with probability 1/2 in the range of indifference.
    fn sample_grasp<R: Rng + ?Sized>(&self, config: &ToolConfig, rng: &mut R) -> Grasp {
        let h = self.half_length();
        let t = rng.random_range(-h..=h);
        let solution = match self.morphology.allowed_at(t) {
            Allowed::TowardRight => Solution::Right,
            Allowed::TowardLeft => Solution::Left,
            Allowed::Both => {
                if rng.random_bool(0.5) {
                    Solution::Right
                } else {
                    Solution::Left
                }
            }
        };
        self.grasp_at(config, t, solution)
    }

    /// Distance from the grasp's position to the stick segment.
    fn position_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        let t = self.coordinate_of(config, grasp.position);
        grasp.position.distance(self.point_at(config, t))
    }

    /// Angle between the grasp axis and the stick's axis line (either sign), in [0, π/2].
    /// A zero grasp axis gives π/2.
    fn orientation_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        crate::angle_to_line(grasp.axis, self.axis(config))
    }

    /// [`Stick::respects_morphology`].
    fn allows(&self, config: &ToolConfig, grasp: &Grasp) -> bool {
        self.respects_morphology(config, grasp)
    }

    /// The nearest point of the segment, the allowed thumb there (in the range of
    /// indifference, the grasp's own side).
    fn nearest_grasp(&self, config: &ToolConfig, grasp: &Grasp) -> Grasp {
        let t = self.coordinate_of(config, grasp.position);
        let solution = match self.morphology.allowed_at(t) {
            Allowed::TowardRight => Solution::Right,
            Allowed::TowardLeft => Solution::Left,
            Allowed::Both => self.solution_of(config, grasp),
        };
        self.grasp_at(config, t, solution)
    }

    /// The left and the right end.
    fn outline(&self, config: &ToolConfig) -> Vec<DVec3> {
        let (a, b) = self.ends(config);
        vec![a, b]
    }
}
