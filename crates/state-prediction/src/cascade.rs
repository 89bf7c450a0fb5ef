//! Two dynamic ELMs in series (Eq. 7-8): the second is parametrised by the first's state.

use crate::{Dynamics, SpError, Trial};

/// Maps the first net's state `e` to the second net's parameters.
pub trait ParamMap {
    /// Writes the second net's parameters (length P2) for the first net's state `e`.
    fn map(&self, e: &[f64], params: &mut [f64]);
}

/// The identity map: the second net's parameters are the first net's state (X1 = P2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Identity;

impl ParamMap for Identity {
    fn map(&self, e: &[f64], params: &mut [f64]) {
        params.copy_from_slice(e);
    }
}

impl<F: Fn(&[f64], &mut [f64])> ParamMap for F {
    fn map(&self, e: &[f64], params: &mut [f64]) {
        self(e, params)
    }
}

/// Outcome of [`Cascade::run`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadeReport {
    /// Steps taken.
    pub steps: usize,
    /// Whether both step norms fell below the tolerance in the same step.
    pub converged: bool,
    /// Last state change of the first net.
    pub final_step_norm_first: f64,
    /// Last state change of the second net.
    pub final_step_norm_second: f64,
    /// Whether the run stopped because a state left its trial's bound (a NaN or infinite
    /// component, or one above [`Trial::set_state_bound`]); see [`Trial::is_diverged`].
    pub diverged: bool,
}

/// A cascade of two [`DynamicElm`](crate::DynamicElm)s (or [`Committee`](crate::Committee)s:
/// any [`Dynamics`]), Eq. 7-8:
/// `e^(k+1) = e^k + dt v1(p^k, e^k)`, `q^(k+1) = q^k + dt v2(m(e^k), q^k)`, where `m` is the
/// parameter map. The second net sees the first's state at time k, before its update.
///
/// Each net keeps its own projection (unit blocks); imposed components are set on
/// [`Cascade::first_mut`] or [`Cascade::second_mut`].
pub struct Cascade<'a, M: ParamMap = Identity> {
    first: Trial<'a>,
    second: Trial<'a>,
    map: M,
    mapped: Vec<f64>,
}

impl<'a, M: ParamMap> Cascade<'a, M> {
    /// A cascade with parameters `p` for the first net. `map` sends the first net's state
    /// (length X1) to the second's parameters (length P2).
    pub fn new<A: Dynamics + ?Sized, B: Dynamics + ?Sized>(
        first: &'a A,
        second: &'a B,
        p: &[f64],
        map: M,
    ) -> Result<Self, SpError> {
        if p.len() != first.n_params() {
            return Err(SpError::DimensionMismatch {
                what: "cascade parameters (P1)",
                expected: first.n_params(),
                found: p.len(),
            });
        }
        let mapped = vec![0.0; second.n_params()];
        let second_trial = second.trial(&mapped);
        Ok(Self {
            first: first.trial(p),
            second: second_trial,
            map,
            mapped,
        })
    }

    /// The first net's trial (to set parameters or impose components).
    pub fn first_mut(&mut self) -> &mut Trial<'a> {
        &mut self.first
    }

    /// The second net's trial (to impose components; its parameters come from the map).
    pub fn second_mut(&mut self) -> &mut Trial<'a> {
        &mut self.second
    }

    /// One step of Eq. 7-8; returns the state changes of both nets.
    ///
    /// # Panics
    /// If `e.len() != X1` or `q.len() != X2`.
    #[track_caller]
    pub fn step(&mut self, e: &mut [f64], q: &mut [f64]) -> (f64, f64) {
        self.map.map(e, &mut self.mapped);
        self.second.set_params(&self.mapped);
        let de = self.first.step(e);
        let dq = self.second.step(q);
        (de, dq)
    }

    /// Iterates both nets for at most `max_steps` steps; converged when both state changes
    /// of a step are below `tol`. Imposed components are written before the first step.
    /// Stops as diverged (not converged) when either state is outside its trial's bound,
    /// checked before the first step and after every step.
    pub fn run(
        &mut self,
        e: &mut [f64],
        q: &mut [f64],
        max_steps: usize,
        tol: f64,
    ) -> CascadeReport {
        for &(i, v) in self.first.imposed() {
            e[i] = v;
        }
        for &(i, v) in self.second.imposed() {
            q[i] = v;
        }
        let mut report = CascadeReport {
            steps: 0,
            converged: false,
            final_step_norm_first: f64::INFINITY,
            final_step_norm_second: f64::INFINITY,
            diverged: self.first.is_diverged(e) || self.second.is_diverged(q),
        };
        if report.diverged {
            return report;
        }
        while report.steps < max_steps {
            let (de, dq) = self.step(e, q);
            report.steps += 1;
            report.final_step_norm_first = de;
            report.final_step_norm_second = dq;
            if self.first.is_diverged(e) || self.second.is_diverged(q) {
                report.diverged = true;
                break;
            }
            if de < tol && dq < tol {
                report.converged = true;
                break;
            }
        }
        report
    }
}
