//! Runs of a tool ELM from random starts, shared by Fig. 5 (the attractor at p = 0) and Fig. 6
//! (the flow fields): the run loop with its landing test against the placed stick, the span of
//! points along the stick, the recorded steps and the rounding of stored plot data.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::Dynamics;
use stick_tool::{Stick, ToolConfig};

use crate::ExperimentError;

/// The extent of a set of points along the stick: a continuous attractor covers the stick's
/// length without gaps; a few fixpoints cover a few bins with wide gaps between them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StickSpan {
    /// Points counted.
    pub points: usize,
    /// Smallest stick coordinate (m) (NaN without points).
    pub min_m: f64,
    /// Largest stick coordinate (m) (NaN without points).
    pub max_m: f64,
    /// Bins of width `bin_m` over the stick, from its left end, that hold at least one point.
    pub bins_covered: usize,
    /// Bins over the whole stick (its length over `bin_m`, rounded up).
    pub bins_total: usize,
    /// The bin width (m).
    pub bin_m: f64,
    /// Largest gap between neighbouring points, sorted along the stick (m) (0 for one point, NaN
    /// without points).
    pub largest_gap_m: f64,
}

impl StickSpan {
    /// The span of stick coordinates `coords` (m, each in `[-half_length_m, half_length_m]`;
    /// values outside are clamped into the end bins, non-finite ones skipped).
    ///
    /// ```
    /// use hysteresis_experiments::fig5::StickSpan;
    /// let s = StickSpan::of(&[-0.48, 0.0, 0.01, 0.3], 0.5, 0.05);
    /// assert_eq!((s.points, s.min_m, s.max_m), (4, -0.48, 0.3));
    /// assert_eq!((s.bins_covered, s.bins_total), (3, 20));
    /// assert!((s.largest_gap_m - 0.48).abs() < 1e-12);
    /// ```
    pub fn of(coords: &[f64], half_length_m: f64, bin_m: f64) -> Self {
        let mut sorted: Vec<f64> = coords.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let bins_total = ((2.0 * half_length_m / bin_m).ceil() as usize).max(1);
        let mut covered = vec![false; bins_total];
        for &t in &sorted {
            let b = ((t + half_length_m) / bin_m).floor().max(0.0) as usize;
            covered[b.min(bins_total - 1)] = true;
        }
        let (min_m, max_m, largest_gap_m) = match (sorted.first(), sorted.last()) {
            (Some(&a), Some(&b)) => {
                let gap = sorted.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
                (a, b, gap)
            }
            _ => (f64::NAN, f64::NAN, f64::NAN),
        };
        Self {
            points: sorted.len(),
            min_m,
            max_m,
            bins_covered: covered.iter().filter(|&&c| c).count(),
            bins_total,
            bin_m,
            largest_gap_m,
        }
    }
}

/// `v` rounded to 4 decimals: 0.1 mm for positions (m), 1e-4 for grasp-axis components (for
/// stored plot data only).
pub(crate) fn round4(v: f64) -> f64 {
    if !v.is_finite() {
        return v;
    }
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 { 0.0 } else { r }
}

/// `v` rounded to 5 significant digits (for stored plot data only).
pub(crate) fn round5(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.4e}").parse().unwrap_or(v)
}

/// The steps at which `points` trajectory points are stored over `steps` steps: 0, then
/// `round(steps^(j / (points - 1)))` for j = 1..points-1 with duplicates removed (so fewer than
/// `points` when `steps` is small); always ends with `steps`.
///
/// ```
/// let s = hysteresis_experiments::tool_runs::recorded_steps(1000, 4);
/// assert_eq!(s, vec![0, 10, 100, 1000]);
/// ```
pub fn recorded_steps(steps: usize, points: usize) -> Vec<usize> {
    let mut out = vec![0];
    let n = points.max(2) - 1;
    for j in 1..=n {
        let k = (steps as f64).powf(j as f64 / n as f64).round() as usize;
        let k = k.clamp(1, steps.max(1));
        if out.last() != Some(&k) {
            out.push(k);
        }
    }
    if steps == 0 {
        out.truncate(1);
    }
    out
}

/// The [`median`](crate::stats::median) of the finite values (a run that diverged has no
/// distance; NaN if there are none).
pub(crate) fn finite_median(values: impl IntoIterator<Item = f64>) -> f64 {
    let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    crate::stats::median(&v)
}

/// The `q` quantile by nearest rank of the finite values (NaN if there are none).
pub(crate) fn nearest_rank_quantile(values: impl IntoIterator<Item = f64>, q: f64) -> f64 {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    v[rank - 1]
}

/// The placed stick as a segment, for a distance test in the step loop without trigonometry.
pub(crate) struct Segment {
    centre: DVec3,
    axis: DVec3,
    half_length_m: f64,
    within_m: f64,
}

impl Segment {
    /// The stick placed by `config`; a point has landed within `within_m` (m) of it.
    pub(crate) fn new(stick: &Stick, config: &ToolConfig, within_m: f64) -> Self {
        Self {
            centre: config.s,
            axis: stick.axis(config),
            half_length_m: stick.half_length(),
            within_m,
        }
    }

    fn has_landed(&self, p: DVec3) -> bool {
        let d = p - self.centre;
        let t = d
            .dot(self.axis)
            .clamp(-self.half_length_m, self.half_length_m);
        d.distance(t * self.axis) <= self.within_m
    }
}

/// Result of one closed-loop run from one start: the stored points, the every-step path length
/// and where the run first came within the segment's distance.
pub(crate) struct Run {
    pub positions: Vec<[f64; 3]>,
    pub axes: Vec<[f64; 3]>,
    pub end: [f64; 6],
    pub path_length_m: f64,
    /// The first step (0 = the start) whose position is within the distance, and the position.
    pub landing: Option<(usize, [f64; 3])>,
}

/// Runs `steps` steps of `net` at `config` from `start`, storing the state at `recorded` (sorted
/// step indices), summing the position path length and noting the first step within `segment`'s
/// distance (no allocation in the loop).
pub(crate) fn run_from(
    net: &impl Dynamics,
    config: &ToolConfig,
    start: [f64; 6],
    steps: usize,
    recorded: &[usize],
    segment: &Segment,
) -> Run {
    let mut trial = net.trial(&config.to_array());
    let mut x = start;
    trial.net().project(&mut x);
    let mut positions = Vec::with_capacity(recorded.len());
    let mut axes = Vec::with_capacity(recorded.len());
    let mut next = 0;
    let mut record = |k: usize, x: &[f64; 6], next: &mut usize| {
        if recorded.get(*next) == Some(&k) {
            positions.push([round4(x[0]), round4(x[1]), round4(x[2])]);
            axes.push([round4(x[3]), round4(x[4]), round4(x[5])]);
            *next += 1;
        }
    };
    record(0, &x, &mut next);
    let position = |x: &[f64; 6]| DVec3::new(x[0], x[1], x[2]);
    let mut landing = segment
        .has_landed(position(&x))
        .then(|| (0, position(&x).to_array()));
    let mut path_length_m = 0.0;
    for k in 1..=steps {
        let before = position(&x);
        trial.step(&mut x);
        let now = position(&x);
        path_length_m += now.distance(before);
        if landing.is_none() && segment.has_landed(now) {
            landing = Some((k, now.to_array()));
        }
        record(k, &x, &mut next);
    }
    Run {
        positions,
        axes,
        end: x,
        path_length_m,
        landing,
    }
}

/// A config error unless `net` is a tool ELM (6 parameters, 6 state components).
pub(crate) fn check_tool_net(net: &impl Dynamics, prefix: &str) -> Result<(), ExperimentError> {
    if net.n_params() != 6 || net.n_state() != 6 {
        return Err(ExperimentError::config(
            format!("{prefix}.net"),
            format!(
                "needs a tool ELM with p = (s, theta) and e = (position, grasp axis), got {} \
                 parameters and {} state components",
                net.n_params(),
                net.n_state()
            ),
        ));
    }
    Ok(())
}
