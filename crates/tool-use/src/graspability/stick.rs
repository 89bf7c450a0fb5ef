//! How a stick can be designed for an arm from graspability scans ([`super::scan_line`]): the
//! report of one scanned line ([`LineReport`]: where both thumb directions are reachable, the
//! end zones where only one is) and the rule that picks a line and builds the stick whose
//! morphology matches what the arm reaches there ([`choose_embodied`]; the reproduction's
//! embodied iCub stick is its choice on the iCub's candidate lines). For any arm.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use stick_tool::{EndThumbs, GraspMorphology, Stick};

use super::{LineScan, Span};
use crate::{Placement, ToolUseError};

/// The smallest end zone (scan points) [`choose_embodied`] accepts in the published choice:
/// two points, so that one stray solver success is not an end zone.
pub const MIN_ZONE_POINTS: usize = 2;

/// A stick line to scan: a point and a direction in the root frame (x backward, y right, z up).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CandidateLine {
    /// A short name, e.g. `nominal +y`.
    pub name: String,
    /// The line's centre, t = 0 (root frame, m).
    pub centre_m: DVec3,
    /// The line's direction (root frame; not necessarily unit: the scan normalises it). Its
    /// positive end is the stick's right end.
    pub axis: DVec3,
}

impl CandidateLine {
    /// A line named `name` through `centre_m` along `axis`.
    pub fn new(name: impl Into<String>, centre_m: [f64; 3], axis: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            centre_m: DVec3::from(centre_m),
            axis: DVec3::from(axis),
        }
    }
}

/// A thumb direction along a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Thumb {
    /// The grasp axis along +axis (thumb toward the line's positive, right end).
    Plus,
    /// The grasp axis along -axis (thumb toward the line's negative, left end).
    Minus,
}

/// An end zone: consecutive scan points next to the both-directions run where exactly one
/// thumb direction is reachable, the same one at every point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Zone {
    /// The one reachable direction.
    pub thumb: Thumb,
    /// Number of scan points.
    pub points: usize,
    /// The first and last coordinate along the line, lower first (m).
    pub span_m: Span,
}

/// One arm on one line: the scan and what the rule reads from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineReport {
    /// The arm's name ([`crate::ArmDescription::name`]).
    pub arm: String,
    /// The arm's number of joints.
    pub dof: usize,
    /// The scanned line.
    pub line: CandidateLine,
    /// The scan.
    pub scan: LineScan,
    /// Longest run with the thumb along +axis reachable (m).
    pub plus_span_m: Option<Span>,
    /// Longest run with the thumb along -axis reachable (m).
    pub minus_span_m: Option<Span>,
    /// B: the longest run with both directions reachable (m; the first of equally long runs).
    pub both_span_m: Option<Span>,
    /// Number of scan points in B (0 without one).
    pub both_points: usize,
    /// The end zone immediately below B, if its first point holds exactly one direction.
    pub left_zone: Option<Zone>,
    /// The end zone immediately above B, likewise.
    pub right_zone: Option<Zone>,
}

/// The exactly-one reachable direction at point `i`, if any.
fn single(scan: &LineScan, i: usize) -> Option<Thumb> {
    match (scan.plus[i].reached, scan.minus[i].reached) {
        (true, false) => Some(Thumb::Plus),
        (false, true) => Some(Thumb::Minus),
        _ => None,
    }
}

/// The zone walked from B outward over `indices` (nearest first).
fn walk_zone(scan: &LineScan, mut indices: impl Iterator<Item = usize>) -> Option<Zone> {
    let first = indices.next()?;
    let thumb = single(scan, first)?;
    let mut last = first;
    let mut points = 1;
    for i in indices {
        if single(scan, i) != Some(thumb) {
            break;
        }
        last = i;
        points += 1;
    }
    let (a, b) = (scan.t_m[first], scan.t_m[last]);
    Some(Zone {
        thumb,
        points,
        span_m: [a.min(b), a.max(b)],
    })
}

/// The longest run (first of equals) of points with both directions reachable, as indices.
fn both_run(scan: &LineScan) -> Option<(usize, usize)> {
    scan.longest_run_indices(|i| scan.plus[i].reached && scan.minus[i].reached)
}

/// The scan's step (m): the mean spacing of its coordinates; `None` for fewer than two.
pub fn scan_step(scan: &LineScan) -> Option<f64> {
    let n = scan.t_m.len();
    (n >= 2).then(|| (scan.t_m[n - 1] - scan.t_m[0]) / (n - 1) as f64)
}

impl LineReport {
    /// The report of `scan` (arm `arm` with `dof` joints on `line`): the spans, B and its end
    /// zones.
    ///
    /// # Errors
    /// [`ToolUseError::Generation`] if the scan's `plus` or `minus` does not have one entry
    /// per coordinate, or the coordinates are not finite and increasing.
    pub fn new(
        arm: impl Into<String>,
        dof: usize,
        line: CandidateLine,
        scan: LineScan,
    ) -> Result<Self, ToolUseError> {
        let n = scan.t_m.len();
        let bad = |reason: String| ToolUseError::Generation {
            what: format!("the graspability report of `{}`", line.name),
            reason,
        };
        if scan.plus.len() != n || scan.minus.len() != n {
            return Err(bad(format!(
                "{n} coordinates but {} plus and {} minus entries",
                scan.plus.len(),
                scan.minus.len()
            )));
        }
        if scan.t_m.iter().any(|t| !t.is_finite()) || scan.t_m.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad("the coordinates are not finite and increasing".into()));
        }
        let run = both_run(&scan);
        let (left_zone, right_zone) = match run {
            Some((a, b)) => (walk_zone(&scan, (0..a).rev()), walk_zone(&scan, b + 1..n)),
            None => (None, None),
        };
        Ok(Self {
            arm: arm.into(),
            dof,
            plus_span_m: scan.plus_span(),
            minus_span_m: scan.minus_span(),
            both_span_m: run.map(|(a, b)| [scan.t_m[a], scan.t_m[b]]),
            both_points: run.map_or(0, |(a, b)| b - a + 1),
            left_zone,
            right_zone,
            line,
            scan,
        })
    }

    /// The end-thumb pattern of the zones, if both exist, hold at least `min_zone_points`
    /// points each and opposite directions: [`EndThumbs::Outward`] for minus below B and plus
    /// above, [`EndThumbs::Inward`] (the paper's) for plus below and minus above.
    pub fn end_thumbs(&self, min_zone_points: usize) -> Option<EndThumbs> {
        let (l, r) = (self.left_zone?, self.right_zone?);
        if l.points < min_zone_points.max(1) || r.points < min_zone_points.max(1) {
            return None;
        }
        match (l.thumb, r.thumb) {
            (Thumb::Minus, Thumb::Plus) => Some(EndThumbs::Outward),
            (Thumb::Plus, Thumb::Minus) => Some(EndThumbs::Inward),
            _ => None,
        }
    }
}

/// The embodied stick: where it lies and what its morphology is, read off one scanned line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmbodiedChoice {
    /// The arm whose scan was chosen.
    pub arm: String,
    /// Its number of joints.
    pub dof: usize,
    /// The chosen line's name.
    pub line_name: String,
    /// The stick's pose in the root frame: centred on the middle of B, tool x along the line's
    /// (unit) axis, tool z = root +x made orthogonal to it (root +z for a line along x).
    pub placement: Placement,
    /// The stick: half-length h = w + step * min(zone points), indifference half-width
    /// w = (|B| + step) / 2, the zones' end thumbs.
    pub stick: Stick,
    /// B, the both-directions run (line coordinates, m).
    pub both_span_m: Span,
    /// The coordinate of the stick centre along the line (m): the middle of B.
    pub centre_t_m: f64,
    /// The scan step (m).
    pub t_step_m: f64,
    /// The end zone below B.
    pub left_zone: Zone,
    /// The end zone above B.
    pub right_zone: Zone,
}

impl EmbodiedChoice {
    /// The stick's half-length (m).
    pub fn half_length_m(&self) -> f64 {
        0.5 * self.stick.length_m
    }
}

/// The embodied stick from `reports`, or `None` if no line qualifies.
///
/// For each report, B is the longest run of scan points where both thumb directions are
/// reachable; its left zone the run immediately below B where exactly one direction is
/// reachable (the same at every point), its right zone likewise above. A line is eligible when
/// both zones hold at least `min_zone_points` points (and at least one) and opposite
/// directions ([`LineReport::end_thumbs`]). Among the eligible lines the longest B wins; ties
/// go to fewer joints, then to the first report.
///
/// The stick is centred on the middle of B (centre = line centre + mid(B) along the unit
/// axis), with indifference half-width w = (|B| + step) / 2 (half a step of margin beyond each
/// edge of B) and half-length h = w + step * min(left points, right points) (the part of the
/// zones that is symmetric about the centre), length 2h.
pub fn choose_embodied(reports: &[LineReport], min_zone_points: usize) -> Option<EmbodiedChoice> {
    let mut best: Option<(&LineReport, EndThumbs, [f64; 2])> = None;
    for r in reports {
        let Some(end_thumbs) = r.end_thumbs(min_zone_points) else {
            continue;
        };
        let Some(both) = r.both_span_m else {
            continue;
        };
        let better = match best {
            None => true,
            Some((b, _, b_both)) => {
                let (len, b_len) = (both[1] - both[0], b_both[1] - b_both[0]);
                let tol = 1e-9 * len.abs().max(b_len.abs()).max(1e-3);
                len > b_len + tol || ((len - b_len).abs() <= tol && r.dof < b.dof)
            }
        };
        if better {
            best = Some((r, end_thumbs, both));
        }
    }
    let (r, end_thumbs, both) = best?;
    let step = scan_step(&r.scan)?;
    let (left, right) = (r.left_zone?, r.right_zone?);
    let axis = r.scan.axis.try_normalize()?;
    let mid = 0.5 * (both[0] + both[1]);
    let centre = r.scan.centre_m + mid * axis;
    let placement = Placement::through(centre, axis, DVec3::X)
        .or_else(|_| Placement::through(centre, axis, DVec3::Z))
        .ok()?;
    let w = 0.5 * (both[1] - both[0] + step);
    let h = w + step * left.points.min(right.points) as f64;
    Some(EmbodiedChoice {
        arm: r.arm.clone(),
        dof: r.dof,
        line_name: r.line.name.clone(),
        placement,
        stick: Stick {
            length_m: 2.0 * h,
            morphology: GraspMorphology {
                indifference_half_width_m: w,
                end_thumbs,
            },
        },
        both_span_m: both,
        centre_t_m: mid,
        t_step_m: step,
        left_zone: left,
        right_zone: right,
    })
}
