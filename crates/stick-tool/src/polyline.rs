//! A general tool: a polyline of grasp segments, open or closed, read from a file.
//!
//! The tool's body is the polyline through `points` (m, in the tool's own frame, which the tool
//! pose p places: `s + R(θ) x`, as for every tool). Segment `i` runs from `points[i]` to
//! `points[i + 1]`; a closed polyline has one more segment, from the last point back to the
//! first. A hand holds a segment with the grasp axis along it; `segments[i]` says which thumb
//! direction that segment allows ([`ThumbRule`]) and whether a hand may hold it at all
//! ([`Segment::graspable`], e.g. a hook's tip).
//!
//! ```text
//!   points[0] ────────► points[1] ────────► points[2]      direction of travel: 0 -> 1 -> 2
//!          thumb ──►  forward                (d along the travel)
//!          ◄── thumb  backward               (d against it)
//!          ◄──►       either                 (both: a zone of indifference)
//! ```
//!
//! # The nearest grasp, and vertices
//! A hand is judged against the graspable segment nearest to its position: the position error
//! is the distance to that segment, the orientation error the angle between the grasp axis and
//! the segment's line (either sign), and [`Tool::allows`] applies that segment's thumb rule.
//! Where several segments are equally near (a hand whose nearest point is a vertex shared by
//! two segments, the region outside a bend), the one whose line is nearer to the grasp axis
//! governs: the orientation error is the angle to the nearer of the two directions, and that
//! segment's thumb rule applies. Where the two lines are equally near too (collinear segments),
//! a segment whose rule allows the thumb governs, so that a vertex between `forward` and
//! `either` allows both, as a stick's zone boundaries belong to its range of indifference. On a
//! full tie the lower segment index governs. In short: the segment with the smallest (distance,
//! axis angle, thumb not allowed), in that order.
//!
//! A one-segment polyline with the rule `either` is a [`crate::Stick`] whose range of
//! indifference covers it; three collinear segments `forward`, `either`, `backward` are the
//! paper's stick with inward thumbs at the ends (`backward`, `either`, `forward`: outward). The
//! tests check both against [`crate::Stick`] on random hands.

use glam::DVec3;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::{Grasp, Tool, ToolConfig, ToolError};

/// Which thumb directions a segment allows, relative to its direction of travel (from
/// `points[i]` to `points[i + 1]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThumbRule {
    /// The thumb along the direction of travel (d · (b - a) >= 0).
    Forward,
    /// The thumb against it (d · (b - a) < 0).
    Backward,
    /// Either (a zone of indifference).
    Either,
}

impl ThumbRule {
    /// Whether a grasp axis `axis` is allowed on a segment of unit direction `direction`. As
    /// [`crate::Stick::solution_of`], an axis with d · direction = 0 counts as forward.
    pub fn allows(&self, axis: DVec3, direction: DVec3) -> bool {
        let backward = axis.dot(direction) < 0.0;
        match self {
            Self::Forward => !backward,
            Self::Backward => backward,
            Self::Either => true,
        }
    }

    /// The allowed unit grasp axis on a segment of unit direction `direction` nearest to
    /// `axis`: `direction` or its opposite.
    pub fn nearest_axis(&self, axis: DVec3, direction: DVec3) -> DVec3 {
        match self {
            Self::Forward => direction,
            Self::Backward => -direction,
            Self::Either => {
                if axis.dot(direction) < 0.0 {
                    -direction
                } else {
                    direction
                }
            }
        }
    }
}

/// One segment's grasp rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Which thumb directions the segment allows.
    pub thumb: ThumbRule,
    /// Whether a hand may hold the segment; default true. A segment that is not graspable is
    /// part of the tool's outline only: it is never sampled, and a hand near it is judged
    /// against the nearest graspable segment.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub graspable: bool,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Segment {
    /// A graspable segment with thumb rule `thumb`.
    pub fn new(thumb: ThumbRule) -> Self {
        Self {
            thumb,
            graspable: true,
        }
    }
}

/// A tool given as a polyline of grasp segments ([module docs](self)).
///
/// ```
/// use glam::DVec3;
/// use stick_tool::{Grasp, Polyline, Segment, ThumbRule, Tool, ToolConfig};
///
/// // An L: 0.3 m along x, then 0.1 m up along z, the thumb up on the short leg.
/// let l = Polyline {
///     points: vec![DVec3::ZERO, DVec3::new(0.3, 0.0, 0.0), DVec3::new(0.3, 0.0, 0.1)],
///     closed: false,
///     segments: vec![Segment::new(ThumbRule::Either), Segment::new(ThumbRule::Forward)],
/// };
/// l.validate()?;
/// let p = ToolConfig::NOMINAL;
/// let hand = Grasp::new(DVec3::new(0.32, 0.0, 0.05), DVec3::NEG_Z);
/// assert!((l.position_error(&p, &hand) - 0.02).abs() < 1e-12);
/// assert!(l.orientation_error(&p, &hand) < 1e-12);
/// assert!(!l.allows(&p, &hand)); // thumb down on the leg whose thumb points up
/// # Ok::<(), stick_tool::ToolError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Polyline {
    /// The vertices (m), in the tool's own frame (the nominal tool frame at p = 0); at least 2,
    /// at least 3 for a closed polyline.
    pub points: Vec<DVec3>,
    /// Whether a last segment runs from the last point back to the first; default false.
    #[serde(default)]
    pub closed: bool,
    /// The grasp rules of each segment, in order: `points.len() - 1` entries for an open
    /// polyline, `points.len()` for a closed one.
    pub segments: Vec<Segment>,
}

/// The graspable segment that governs a hand ([module docs](self)), placed.
struct Nearest {
    /// The segment's index.
    index: usize,
    /// The nearest point of the segment.
    point: DVec3,
    /// The segment's unit direction of travel.
    direction: DVec3,
    /// Distance (m) from the hand to `point`.
    distance: f64,
    /// Angle (rad) between the hand's grasp axis and the segment's line.
    angle: f64,
    /// Whether the segment's rule allows the hand's thumb.
    allowed: bool,
}

impl Polyline {
    /// The number of segments: `points.len() - 1`, one more if closed.
    pub fn n_segments(&self) -> usize {
        if self.closed {
            self.points.len()
        } else {
            self.points.len().saturating_sub(1)
        }
    }

    /// The end points (a, b) of segment `i` in the tool's own frame.
    ///
    /// # Panics
    /// If `i >= n_segments()` (a bug of the caller).
    #[track_caller]
    pub fn segment_ends(&self, i: usize) -> (DVec3, DVec3) {
        assert!(
            i < self.n_segments(),
            "segment {i} of {}",
            self.n_segments()
        );
        (self.points[i], self.points[(i + 1) % self.points.len()])
    }

    /// The indices of the graspable segments (of those `segments` describes).
    fn graspable_segments(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.n_segments()).filter(|&i| self.segments.get(i).is_some_and(|s| s.graspable))
    }

    /// The total length (m) of the graspable segments.
    pub fn graspable_length_m(&self) -> f64 {
        self.graspable_segments()
            .map(|i| {
                let (a, b) = self.segment_ends(i);
                a.distance(b)
            })
            .sum()
    }

    /// Checks the polyline: at least 2 finite points (3 if closed), no segment of zero length,
    /// one entry of `segments` per segment, at least one graspable segment.
    ///
    /// # Errors
    /// [`ToolError::InvalidField`] naming the field (`points`, `points[3]`, `closed`,
    /// `segments`).
    pub fn validate(&self) -> Result<(), ToolError> {
        let bad = |field: String, reason: String| Err(ToolError::InvalidField { field, reason });
        if self.points.len() < 2 {
            return bad(
                "points".into(),
                format!("needs at least 2 points, has {}", self.points.len()),
            );
        }
        if let Some(i) = self.points.iter().position(|p| !p.is_finite()) {
            return bad(
                format!("points[{i}]"),
                format!("{} is not finite", self.points[i]),
            );
        }
        if self.closed && self.points.len() < 3 {
            return bad(
                "closed".into(),
                format!(
                    "a closed polyline needs at least 3 points, has {}",
                    self.points.len()
                ),
            );
        }
        let n = self.n_segments();
        if self.segments.len() != n {
            return bad(
                "segments".into(),
                format!(
                    "needs one entry per segment: {n} for {} {} points, has {}",
                    self.points.len(),
                    if self.closed { "closed" } else { "open" },
                    self.segments.len()
                ),
            );
        }
        for i in 0..n {
            let (a, b) = self.segment_ends(i);
            if a == b {
                let j = (i + 1) % self.points.len();
                return bad(
                    format!("points[{j}]"),
                    format!("equals points[{i}]: segment {i} has zero length"),
                );
            }
        }
        if !self.segments.iter().any(|s| s.graspable) {
            return bad("segments".into(), "no segment is graspable".into());
        }
        Ok(())
    }

    /// Segment `i`'s end points placed by `config`.
    fn placed_ends(&self, config: &ToolConfig, i: usize) -> (DVec3, DVec3) {
        let r = config.rotation();
        let (a, b) = self.segment_ends(i);
        (config.s + r * a, config.s + r * b)
    }

    /// The graspable segment that governs `grasp` ([module docs](self)).
    fn nearest(&self, config: &ToolConfig, grasp: &Grasp) -> Nearest {
        let mut best: Option<Nearest> = None;
        for i in self.graspable_segments() {
            let (a, b) = self.placed_ends(config, i);
            let ab = b - a;
            let t = (grasp.position - a).dot(ab) / ab.length_squared();
            // The ends exactly at a clamp, so that two segments meeting at a vertex give the
            // same point and distance there (a tie the rule below breaks).
            let point = if t <= 0.0 {
                a
            } else if t >= 1.0 {
                b
            } else {
                a + t * ab
            };
            let direction = ab.normalize();
            let candidate = Nearest {
                index: i,
                point,
                direction,
                distance: grasp.position.distance(point),
                angle: crate::angle_to_line(grasp.axis, direction),
                allowed: self.segments[i].thumb.allows(grasp.axis, direction),
            };
            let better = match &best {
                None => true,
                Some(b) => {
                    (candidate.distance, candidate.angle, !candidate.allowed)
                        .partial_cmp(&(b.distance, b.angle, !b.allowed))
                        == Some(std::cmp::Ordering::Less)
                }
            };
            if better {
                best = Some(candidate);
            }
        }
        // `validate` guarantees a graspable segment; a polyline that was not validated and has
        // none is judged against nothing: infinitely far, at no angle, not allowed.
        best.unwrap_or(Nearest {
            index: 0,
            point: DVec3::splat(f64::NAN),
            direction: DVec3::X,
            distance: f64::INFINITY,
            angle: std::f64::consts::FRAC_PI_2,
            allowed: false,
        })
    }

    /// The index of the graspable segment that governs `grasp` ([module docs](self)); None for
    /// a polyline without a graspable segment.
    pub fn governing_segment(&self, config: &ToolConfig, grasp: &Grasp) -> Option<usize> {
        let n = self.nearest(config, grasp);
        n.distance.is_finite().then_some(n.index)
    }
}

impl Tool for Polyline {
    /// Uniform in arc length over the graspable segments; the thumb direction is the one the
    /// segment's rule allows, or either with probability 1/2 where the rule is `either`. A
    /// polyline without a graspable length (one [`Polyline::validate`] refuses) gives a grasp
    /// of NaNs, which every error function judges as no grasp.
    fn sample_grasp<R: Rng + ?Sized>(&self, config: &ToolConfig, rng: &mut R) -> Grasp {
        let graspable: Vec<(usize, f64)> = self
            .graspable_segments()
            .map(|i| {
                let (a, b) = self.segment_ends(i);
                (i, a.distance(b))
            })
            .collect();
        let total: f64 = graspable.iter().map(|(_, l)| l).sum();
        let (Some(&last), true) = (graspable.last(), total.is_finite() && total > 0.0) else {
            return Grasp::new(DVec3::splat(f64::NAN), DVec3::splat(f64::NAN));
        };
        let mut u = rng.random_range(0.0..=total);
        let mut chosen = last;
        let mut along = chosen.1;
        for &(i, length) in &graspable {
            if u <= length {
                chosen = (i, length);
                along = u;
                break;
            }
            u -= length;
        }
        let (i, length) = chosen;
        let (a, b) = self.placed_ends(config, i);
        let direction = (b - a).normalize();
        let axis = match self.segments[i].thumb {
            ThumbRule::Forward => direction,
            ThumbRule::Backward => -direction,
            ThumbRule::Either => {
                if rng.random_bool(0.5) {
                    direction
                } else {
                    -direction
                }
            }
        };
        Grasp::new(a + (along / length).clamp(0.0, 1.0) * (b - a), axis)
    }

    /// Distance from the grasp's position to the nearest graspable segment.
    fn position_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        self.nearest(config, grasp).distance
    }

    /// Angle between the grasp axis and the governing segment's line (either sign), in
    /// [0, π/2]: at a vertex, the nearer of the two segments' lines. A zero grasp axis gives
    /// π/2.
    fn orientation_error(&self, config: &ToolConfig, grasp: &Grasp) -> f64 {
        self.nearest(config, grasp).angle
    }

    /// The governing segment's thumb rule.
    fn allows(&self, config: &ToolConfig, grasp: &Grasp) -> bool {
        self.nearest(config, grasp).allowed
    }

    /// The nearest point of the governing segment, the axis along it that its rule allows (for
    /// `either`, the grasp's own side).
    fn nearest_grasp(&self, config: &ToolConfig, grasp: &Grasp) -> Grasp {
        let n = self.nearest(config, grasp);
        let axis = self.segments.get(n.index).map_or(n.direction, |s| {
            s.thumb.nearest_axis(grasp.axis, n.direction)
        });
        Grasp::new(n.point, axis)
    }

    /// The whole polyline placed by `config`, graspable or not (a closed one with its first
    /// point repeated at the end).
    fn outline(&self, config: &ToolConfig) -> Vec<DVec3> {
        let r = config.rotation();
        let mut out: Vec<DVec3> = self.points.iter().map(|p| config.s + r * *p).collect();
        if self.closed
            && let Some(first) = out.first().copied()
        {
            out.push(first);
        }
        out
    }
}
