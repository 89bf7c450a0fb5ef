//! The dynamic ELM of Eq. 2: `x^(k+1) = x^k + dt y(p, x^k)`.

use std::ops::Range;

use elm_core::{Elm, ElmScratch, PartialInput};

use crate::SpError;

/// A trained ELM run as a discrete dynamical system (Eq. 2).
///
/// The ELM's input is `u = (p, x)`: P parameters, then X state components; its output has X
/// components. Optional unit blocks are renormalised after every step (e.g. a direction
/// vector in the state, Eq. 7-8).
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicElm {
    pub(crate) elm: Elm,
    pub(crate) n_params: usize,
    pub(crate) dt: f64,
    pub(crate) unit_blocks: Vec<Range<usize>>,
}

/// Work space of [`DynamicElm::step`].
#[derive(Clone, Debug)]
pub struct StepScratch {
    elm: ElmScratch,
    input: Vec<f64>,
    velocity: Vec<f64>,
    previous: Vec<f64>,
}

/// Outcome of [`Trial::run`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunReport {
    /// Steps taken.
    pub steps: usize,
    /// Whether the step norm fell below the tolerance (never together with `diverged`).
    pub converged: bool,
    /// Euclidean norm of the state change over the last step (after projection and imposed
    /// components); infinite if no step was taken, possibly NaN if the run diverged.
    pub final_step_norm: f64,
    /// Whether the run stopped because the state left the trial's bound: a component became
    /// NaN or infinite, or its magnitude exceeded [`Trial::set_state_bound`] (infinite by
    /// default, so only non-finite states count). The state is left as it was at that step.
    pub diverged: bool,
}

impl DynamicElm {
    /// Wraps a trained ELM with `n_params` leading parameter inputs and time step `dt`.
    pub fn new(elm: Elm, n_params: usize, dt: f64) -> Result<Self, SpError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SpError::InvalidConfig {
                field: "dt",
                reason: format!("must be finite and > 0, got {dt}"),
            });
        }
        if n_params >= elm.n_inputs() {
            return Err(SpError::DimensionMismatch {
                what: "parameters (P must be below the ELM's input count)",
                expected: elm.n_inputs().saturating_sub(1),
                found: n_params,
            });
        }
        let n_state = elm.n_inputs() - n_params;
        if elm.n_outputs() != n_state {
            return Err(SpError::DimensionMismatch {
                what: "ELM outputs (must equal the state size X)",
                expected: n_state,
                found: elm.n_outputs(),
            });
        }
        Ok(Self {
            elm,
            n_params,
            dt,
            unit_blocks: Vec::new(),
        })
    }

    /// Builder-lite: renormalise state components `block` to unit Euclidean norm after every
    /// step (a zero block is left as is). Adding a block that is already present changes
    /// nothing (so a block set by [`SpConfig::unit_blocks`](crate::SpConfig::unit_blocks) in
    /// training can be added again safely).
    pub fn with_unit_block(mut self, block: Range<usize>) -> Result<Self, SpError> {
        if block.start >= block.end || block.end > self.n_state() {
            return Err(SpError::InvalidConfig {
                field: "unit_blocks",
                reason: format!("block {block:?} is empty or outside 0..{}", self.n_state()),
            });
        }
        if !self.unit_blocks.contains(&block) {
            self.unit_blocks.push(block);
        }
        Ok(self)
    }

    /// The underlying ELM.
    pub fn elm(&self) -> &Elm {
        &self.elm
    }

    /// P, the number of parameters.
    pub fn n_params(&self) -> usize {
        self.n_params
    }

    /// X, the state size.
    pub fn n_state(&self) -> usize {
        self.elm.n_outputs()
    }

    /// Δt of Eq. 2.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The blocks renormalised after each step.
    pub fn unit_blocks(&self) -> &[Range<usize>] {
        &self.unit_blocks
    }

    /// A work space for [`DynamicElm::step`].
    pub fn scratch(&self) -> StepScratch {
        StepScratch {
            elm: self.elm.scratch(),
            input: vec![0.0; self.elm.n_inputs()],
            velocity: vec![0.0; self.n_state()],
            previous: vec![0.0; self.n_state()],
        }
    }

    /// One step of Eq. 2 followed by the projection, without allocating. It evaluates the
    /// full input each time; for many steps with the same `p` use [`DynamicElm::trial`].
    ///
    /// # Panics
    /// If `p.len() != P` or `x.len() != X`.
    #[track_caller]
    pub fn step(&self, p: &[f64], x: &mut [f64], scratch: &mut StepScratch) {
        assert_eq!(p.len(), self.n_params, "step: parameter length");
        assert_eq!(x.len(), self.n_state(), "step: state length");
        scratch.input[..self.n_params].copy_from_slice(p);
        scratch.input[self.n_params..].copy_from_slice(x);
        self.elm
            .predict_into(&scratch.input, &mut scratch.velocity, &mut scratch.elm);
        for (xi, v) in x.iter_mut().zip(&scratch.velocity) {
            *xi += self.dt * v;
        }
        self.project(x);
    }

    /// Renormalises the unit blocks of `x`.
    pub fn project(&self, x: &mut [f64]) {
        project_unit_blocks(&self.unit_blocks, x);
    }

    /// A trial with parameters `p`: the parameter part of the hidden pre-activations is
    /// computed here, once.
    ///
    /// # Panics
    /// If `p.len() != P`.
    #[track_caller]
    pub fn trial(&self, p: &[f64]) -> Trial<'_> {
        Trial::of(self, &[], p)
    }

    /// Runs a trial with parameters `p` from state `x` (updated in place); see [`Trial::run`].
    ///
    /// # Panics
    /// If `p.len() != P` or `x.len() != X`.
    #[track_caller]
    pub fn run(&self, p: &[f64], x: &mut [f64], max_steps: usize, tol: f64) -> RunReport {
        self.trial(p).run(x, max_steps, tol)
    }
}

/// What [`Trial::run_with`] applies after every step.
type StepHook<'h> = &'h mut dyn FnMut(&mut [f64]);

/// One trial of a [`DynamicElm`] or of a [`Committee`](crate::Committee): fixed (or explicitly
/// updated) parameters, optional imposed state components, and its own work space. Steps do
/// not allocate.
#[derive(Clone, Debug)]
pub struct Trial<'a> {
    net: &'a DynamicElm,
    partial: PartialInput,
    scratch: StepScratch,
    /// A committee's further nets (empty for one net), each with its parameter part and work
    /// space.
    members: Vec<Member<'a>>,
    /// One member's velocity (empty for one net).
    member_velocity: Vec<f64>,
    imposed: Vec<(usize, f64)>,
    state_bound: f64,
    state_box: Option<(Vec<f64>, Vec<f64>)>,
}

/// A committee's net after the first, inside a [`Trial`].
#[derive(Clone, Debug)]
struct Member<'a> {
    net: &'a DynamicElm,
    partial: PartialInput,
    scratch: ElmScratch,
}

/// What runs as Eq. 2 and hands out [`Trial`]s: one [`DynamicElm`] or a
/// [`Committee`](crate::Committee) of them. The protocols that run trials take any of them.
pub trait Dynamics {
    /// P, the parameter size.
    fn n_params(&self) -> usize;
    /// X, the state size.
    fn n_state(&self) -> usize;
    /// A trial with parameters `p`.
    ///
    /// # Panics
    /// If `p.len() != P`.
    fn trial(&self, p: &[f64]) -> Trial<'_>;
}

impl Dynamics for DynamicElm {
    fn n_params(&self) -> usize {
        self.n_params
    }
    fn n_state(&self) -> usize {
        DynamicElm::n_state(self)
    }
    #[track_caller]
    fn trial(&self, p: &[f64]) -> Trial<'_> {
        DynamicElm::trial(self, p)
    }
}

/// Renormalises each block of `x` to unit Euclidean norm (a zero block is left as is): the
/// projection of [`DynamicElm::project`], also applied to synthesised training points
/// ([`SpConfig::unit_blocks`](crate::SpConfig::unit_blocks)).
///
/// # Panics
/// If a block reaches beyond `x`.
#[track_caller]
pub fn project_unit_blocks(blocks: &[Range<usize>], x: &mut [f64]) {
    for b in blocks {
        let block = &mut x[b.clone()];
        let norm = block.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 0.0 {
            for v in block {
                *v /= norm;
            }
        }
    }
}

impl<'a> Trial<'a> {
    /// The trial of `first` and the further committee nets `others` (checked to fit together
    /// by [`Committee::new`](crate::Committee::new)) with parameters `p`.
    #[track_caller]
    pub(crate) fn of(first: &'a DynamicElm, others: &'a [DynamicElm], p: &[f64]) -> Self {
        assert_eq!(p.len(), first.n_params, "trial: parameter length");
        Trial {
            net: first,
            partial: first.elm.partial_input(p),
            scratch: first.scratch(),
            members: others
                .iter()
                .map(|net| Member {
                    net,
                    partial: net.elm.partial_input(p),
                    scratch: net.elm.scratch(),
                })
                .collect(),
            member_velocity: if others.is_empty() {
                Vec::new()
            } else {
                vec![0.0; first.n_state()]
            },
            imposed: Vec::new(),
            state_bound: f64::INFINITY,
            state_box: None,
        }
    }
}

impl Trial<'_> {
    /// The network of this trial (a committee's first net).
    pub fn net(&self) -> &DynamicElm {
        self.net
    }

    /// M, the number of nets whose mean velocity steps this trial (1 for one net).
    pub fn committee_size(&self) -> usize {
        1 + self.members.len()
    }

    /// New parameters (for a time-dependent `p^k`): recomputes the parameter part (of every
    /// net of a committee).
    ///
    /// # Panics
    /// If `p.len() != P`.
    #[track_caller]
    pub fn set_params(&mut self, p: &[f64]) {
        assert_eq!(p.len(), self.net.n_params, "set_params: parameter length");
        self.net.elm.partial_input_into(p, &mut self.partial);
        for m in &mut self.members {
            m.net.elm.partial_input_into(p, &mut m.partial);
        }
    }

    /// Imposes `x[index] = value` after every step (and at the start of [`Trial::run`]);
    /// imposing an index again replaces its value.
    ///
    /// # Panics
    /// If `index >= X`.
    #[track_caller]
    pub fn impose(&mut self, index: usize, value: f64) {
        assert!(index < self.net.n_state(), "impose: index out of range");
        match self.imposed.iter_mut().find(|(i, _)| *i == index) {
            Some(slot) => slot.1 = value,
            None => self.imposed.push((index, value)),
        }
    }

    /// [`Trial::run`] stops with [`RunReport::diverged`] as soon as a state component's
    /// magnitude exceeds `bound` (in state units). The default, `f64::INFINITY`, only catches
    /// NaN and infinite states, which are always caught. A NaN `bound` is taken as infinite.
    pub fn set_state_bound(&mut self, bound: f64) {
        self.state_bound = if bound.is_nan() { f64::INFINITY } else { bound };
    }

    /// The bound of [`Trial::set_state_bound`].
    pub fn state_bound(&self) -> f64 {
        self.state_bound
    }

    /// Whether `x` is outside this trial's bound (some component non-finite or above the
    /// bound in magnitude): the divergence test of [`Trial::run`].
    pub fn is_diverged(&self, x: &[f64]) -> bool {
        x.iter()
            .any(|v| !(v.is_finite() && v.abs() <= self.state_bound))
    }

    /// Keeps the state inside the box `lower <= x <= upper` (per component): after every step,
    /// after the unit-block projection and before the imposed components, each component is
    /// clamped into its interval (e.g. a robot's joint limits on an IK net's state). Infinite
    /// bounds leave a side open.
    ///
    /// # Errors
    /// [`SpError::DimensionMismatch`] unless both have length X, [`SpError::InvalidConfig`] for
    /// a NaN bound or a lower bound above its upper one.
    pub fn set_state_box(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), SpError> {
        let n = self.net.n_state();
        for v in [lower, upper] {
            if v.len() != n {
                return Err(SpError::DimensionMismatch {
                    what: "state box",
                    expected: n,
                    found: v.len(),
                });
            }
        }
        if let Some(i) =
            (0..n).find(|&i| lower[i].is_nan() || upper[i].is_nan() || lower[i] > upper[i])
        {
            return Err(SpError::InvalidConfig {
                field: "state box",
                reason: format!(
                    "component {i}: need lower <= upper, got [{}, {}]",
                    lower[i], upper[i]
                ),
            });
        }
        self.state_box = Some((lower.to_vec(), upper.to_vec()));
        Ok(())
    }

    /// The box of [`Trial::set_state_box`], if any.
    pub fn state_box(&self) -> Option<(&[f64], &[f64])> {
        self.state_box
            .as_ref()
            .map(|(l, u)| (l.as_slice(), u.as_slice()))
    }

    /// Lets component `index` evolve freely again.
    pub fn release(&mut self, index: usize) {
        self.imposed.retain(|(i, _)| *i != index);
    }

    /// The imposed components and their values.
    pub fn imposed(&self) -> &[(usize, f64)] {
        &self.imposed
    }

    fn apply_imposed(&self, x: &mut [f64]) {
        for &(i, v) in &self.imposed {
            x[i] = v;
        }
    }

    /// One step: `x += dt y(p, x)` (Eq. 2; for a committee of M nets `y` is the mean
    /// `(1/M) sum_m y_m`, summed in the committee's order), then the unit-block projection,
    /// the state box (if set), then the imposed components. Returns the Euclidean norm of the
    /// change of `x`. Same bits as [`DynamicElm::step`] for one net when nothing is imposed.
    ///
    /// # Panics
    /// If `x.len() != X`.
    #[track_caller]
    pub fn step(&mut self, x: &mut [f64]) -> f64 {
        assert_eq!(x.len(), self.net.n_state(), "step: state length");
        let s = &mut self.scratch;
        s.previous.copy_from_slice(x);
        self.net
            .elm
            .predict_with_partial_into(&self.partial, x, &mut s.velocity, &mut s.elm);
        for m in &mut self.members {
            m.net.elm.predict_with_partial_into(
                &m.partial,
                x,
                &mut self.member_velocity,
                &mut m.scratch,
            );
            for (v, w) in s.velocity.iter_mut().zip(&self.member_velocity) {
                *v += w;
            }
        }
        // Dividing by M = 1 is exact, so one net keeps its own bits.
        let (dt, m) = (self.net.dt, (1 + self.members.len()) as f64);
        for (xi, v) in x.iter_mut().zip(&s.velocity) {
            *xi += dt * (v / m);
        }
        self.net.project(x);
        if let Some((lower, upper)) = &self.state_box {
            for ((xi, lo), hi) in x.iter_mut().zip(lower).zip(upper) {
                *xi = xi.clamp(*lo, *hi);
            }
        }
        self.apply_imposed(x);
        self.change_from_previous(x)
    }

    /// `||x - x_before||_2` with the state before the last [`Trial::step`] (kept in the
    /// scratch).
    fn change_from_previous(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(&self.scratch.previous)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    }

    /// [`Trial::run`] with `after_step` applied to the state after every step, before the
    /// imposed components are written again (a projection onto a robot's constraints, say):
    /// the step change, the convergence test and the divergence test see the state after it.
    ///
    /// # Panics
    /// If `x.len() != X`.
    #[track_caller]
    pub fn run_with(
        &mut self,
        x: &mut [f64],
        max_steps: usize,
        tol: f64,
        mut after_step: impl FnMut(&mut [f64]),
    ) -> RunReport {
        self.run_hooked(x, max_steps, tol, Some(&mut after_step))
    }

    /// Iterates from `x` (updated in place) for at most `max_steps` steps.
    ///
    /// Convergence criterion: the run stops as converged after the first step whose state
    /// change `||x^(k+1) - x^k||_2` (after projection and imposed components) is below `tol`.
    /// Imposed components are written into `x` before the first step.
    ///
    /// Divergence: the run stops as diverged (not converged) as soon as the state is outside
    /// the bound ([`Trial::is_diverged`]: a NaN or infinite component, or one above
    /// [`Trial::set_state_bound`]), checked after imposing at the start (no step is then
    /// taken) and after every step. A NaN state is never reported as converged.
    ///
    /// # Panics
    /// If `x.len() != X`.
    #[track_caller]
    pub fn run(&mut self, x: &mut [f64], max_steps: usize, tol: f64) -> RunReport {
        self.run_hooked(x, max_steps, tol, None)
    }

    /// [`Trial::run`], with `hook` applied after every step (then the imposed components
    /// again, and the step change measured against the state before the step, which
    /// [`Trial::step`] leaves in the scratch).
    #[track_caller]
    fn run_hooked(
        &mut self,
        x: &mut [f64],
        max_steps: usize,
        tol: f64,
        mut hook: Option<StepHook<'_>>,
    ) -> RunReport {
        assert_eq!(x.len(), self.net.n_state(), "run: state length");
        self.apply_imposed(x);
        let mut report = RunReport {
            steps: 0,
            converged: false,
            final_step_norm: f64::INFINITY,
            diverged: self.is_diverged(x),
        };
        if report.diverged {
            return report;
        }
        while report.steps < max_steps {
            let norm = self.step(x);
            report.final_step_norm = match hook.as_mut() {
                None => norm,
                Some(h) => {
                    h(x);
                    self.apply_imposed(x);
                    self.change_from_previous(x)
                }
            };
            report.steps += 1;
            if self.is_diverged(x) {
                report.diverged = true;
                break;
            }
            if report.final_step_norm < tol {
                report.converged = true;
                break;
            }
        }
        report
    }
}
