//! A stick held with both hands (paper Sect. 3.1: e = (p^L, d^L, p^R, d^R)).
//!
//! Each hand has a zone of the stick it grasps (the left hand's on the stick's left part, the
//! right hand's on its right part) and a thumb rule. The bimanual morphology: **each hand's
//! thumb points away from the other hand**, toward the end of the stick on its own side (the
//! left hand's toward the left end, d = -x; the right hand's toward the right end, d = +x). It
//! is mirror-symmetric, so one rule serves both hands, and it is the grip the iCub's arms can
//! make on a stick held across the body (`docs/frames.md`). The two hands must also stay at
//! least [`BimanualStick::min_separation_m`] apart along the stick, the left hand on the left.
//!
//! Each hand's view of the stick ([`BimanualStick::hand`]) is a [`Tool`], so the one-hand
//! machinery (sampling, errors, the thumb check) serves each hand unchanged.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::{Grasp, Solution, Stick, Tool, ToolConfig, ToolError};

/// Which hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hand {
    /// The left hand: the stick's left part, thumb toward the left end.
    Left,
    /// The right hand: the stick's right part, thumb toward the right end.
    Right,
}

impl Hand {
    /// Both hands, left first (the order of the bimanual state e = (p^L, d^L, p^R, d^R)).
    pub const BOTH: [Hand; 2] = [Hand::Left, Hand::Right];

    /// 0 for the left hand, 1 for the right: the hand's block of the bimanual state.
    pub fn index(self) -> usize {
        match self {
            Self::Left => 0,
            Self::Right => 1,
        }
    }

    /// The thumb direction the bimanual morphology allows this hand: away from the other hand.
    pub fn thumb(self) -> Solution {
        match self {
            Self::Left => Solution::Left,
            Self::Right => Solution::Right,
        }
    }

    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Left => "left",
            Self::Right => "right",
        }
    }
}

/// A stick held with both hands.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BimanualStick {
    /// Length of the stick (m), centred on the tool frame's origin along its x axis.
    pub length_m: f64,
    /// The left hand's zone [t_min, t_max] along the stick (m): where its grasps are drawn.
    pub left_zone_m: [f64; 2],
    /// The right hand's zone (m).
    pub right_zone_m: [f64; 2],
    /// The hands must be at least this far apart along the stick (m), measured between the two
    /// grasp points: two half hands and a margin.
    pub min_separation_m: f64,
}

impl BimanualStick {
    /// Checks the geometry: a positive finite length, each zone an interval on the stick, the
    /// left zone left of the right one, and the zones at least `min_separation_m` apart (so
    /// every pair of grasps drawn from them respects the separation).
    ///
    /// # Errors
    /// [`ToolError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), ToolError> {
        let invalid =
            |field: &'static str, reason: String| Err(ToolError::Invalid { field, reason });
        if !(self.length_m.is_finite() && self.length_m > 0.0) {
            return invalid(
                "length_m",
                format!("must be finite and > 0, got {}", self.length_m),
            );
        }
        let h = 0.5 * self.length_m;
        for (field, [a, b]) in [
            ("left_zone_m", self.left_zone_m),
            ("right_zone_m", self.right_zone_m),
        ] {
            if !(a.is_finite() && b.is_finite() && -h <= a && a <= b && b <= h) {
                return invalid(
                    field,
                    format!("[{a}, {b}] must be an interval on the stick [-{h}, {h}]"),
                );
            }
        }
        if !(self.min_separation_m.is_finite() && self.min_separation_m >= 0.0) {
            return invalid(
                "min_separation_m",
                format!("must be finite and >= 0, got {}", self.min_separation_m),
            );
        }
        let gap = self.right_zone_m[0] - self.left_zone_m[1];
        if gap < self.min_separation_m {
            return invalid(
                "right_zone_m",
                format!(
                    "the zones are {gap} m apart, less than min_separation_m = {}",
                    self.min_separation_m
                ),
            );
        }
        Ok(())
    }

    /// The stick's geometry, both thumb directions valid everywhere (the hands' views apply
    /// their own thumb rule).
    pub fn stick(&self) -> Stick {
        Stick {
            length_m: self.length_m,
            morphology: crate::GraspMorphology {
                indifference_half_width_m: 0.5 * self.length_m,
                end_thumbs: crate::EndThumbs::default(),
            },
        }
    }

    /// One hand's view of the stick: a [`Tool`] whose grasps lie in the hand's zone with the
    /// hand's thumb direction.
    pub fn hand(&self, hand: Hand) -> HandOnStick {
        HandOnStick {
            stick: self.stick(),
            zone_m: match hand {
                Hand::Left => self.left_zone_m,
                Hand::Right => self.right_zone_m,
            },
            hand,
        }
    }

    /// The signed distance from the left grasp to the right one along the stick placed by
    /// `config` (m): positive when the left hand is on the left.
    pub fn separation(&self, config: &ToolConfig, left: &Grasp, right: &Grasp) -> f64 {
        let stick = self.stick();
        let axis = stick.axis(config);
        (right.position - left.position).dot(axis)
    }

    /// Whether two grasps keep the hands apart as required: the left hand on the left and at
    /// least [`BimanualStick::min_separation_m`] from the right hand.
    pub fn separated(&self, config: &ToolConfig, left: &Grasp, right: &Grasp) -> bool {
        self.separation(config, left, right) >= self.min_separation_m
    }
}

/// One hand's view of a [`BimanualStick`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HandOnStick {
    /// The stick's geometry.
    pub stick: Stick,
    /// The zone grasps are drawn from (m).
    pub zone_m: [f64; 2],
    /// The hand.
    pub hand: Hand,
}

impl Tool for HandOnStick {
    /// t uniform in the hand's zone, the thumb away from the other hand.
    fn sample_grasp<R: Rng + ?Sized>(&self, config: &ToolConfig, rng: &mut R) -> Grasp {
        let [a, b] = self.zone_m;
        let t = if a < b { rng.random_range(a..=b) } else { a };
        self.stick.grasp_at(config, t, self.hand.thumb())
    }

    /// Distance to the stick segment (anywhere on it: the zone only says where grasps are
    /// drawn).
    fn position_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        self.stick.position_error(config, grasp)
    }

    /// Angle to the stick's axis line, either sign.
    fn orientation_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        self.stick.orientation_error(config, grasp)
    }

    /// The thumb points away from the other hand.
    fn allows(&self, config: &ToolConfig, grasp: &Grasp) -> bool {
        self.stick.solution_of(config, grasp) == self.hand.thumb()
    }

    /// The nearest point of the stick, the thumb away from the other hand.
    fn nearest_grasp(&self, config: &ToolConfig, grasp: &Grasp) -> Grasp {
        let t = self.stick.coordinate_of(config, grasp.position);
        self.stick.grasp_at(config, t, self.hand.thumb())
    }

    /// The stick's two ends.
    fn outline(&self, config: &ToolConfig) -> Vec<glam::DVec3> {
        self.stick.outline(config)
    }
}
