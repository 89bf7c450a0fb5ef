//! Linear joint-space inequality constraints `A q <= b`.

use crate::{JointLimits, KinematicsError};

/// One linear inequality `coefficients · q <= bound` (q in rad or m, chain order).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearConstraint {
    /// One coefficient per movable joint.
    pub coefficients: Vec<f64>,
    /// Right-hand side.
    pub bound: f64,
}

/// A set of linear joint-space inequalities `A q <= b`, e.g. iKin's arm constraints
/// ([`crate::icub::left_arm_v2_constraints`]).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearConstraints {
    /// The rows of `A` with their bounds.
    pub rows: Vec<LinearConstraint>,
}

impl LinearConstraints {
    /// No constraints.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the row `coefficients · q <= bound` (builder-lite).
    #[must_use]
    pub fn with_row(mut self, coefficients: Vec<f64>, bound: f64) -> Self {
        self.rows.push(LinearConstraint {
            coefficients,
            bound,
        });
        self
    }

    /// Checks that every row has `dof` finite coefficients and a finite bound.
    ///
    /// # Errors
    /// [`KinematicsError::InvalidConfig`] naming the first bad row.
    pub fn validate(&self, dof: usize) -> Result<(), KinematicsError> {
        for (row_idx, row) in self.rows.iter().enumerate() {
            if row.coefficients.len() != dof {
                return Err(KinematicsError::InvalidConfig {
                    field: "constraints",
                    message: format!(
                        "row {row_idx} has {} coefficients, the chain has {dof} joints",
                        row.coefficients.len()
                    ),
                });
            }
            if !row.bound.is_finite() || row.coefficients.iter().any(|c| !c.is_finite()) {
                return Err(KinematicsError::InvalidConfig {
                    field: "constraints",
                    message: format!("row {row_idx} has a non-finite number"),
                });
            }
            if row.coefficients.iter().all(|c| *c == 0.0) {
                return Err(KinematicsError::InvalidConfig {
                    field: "constraints",
                    message: format!("row {row_idx} has only zero coefficients"),
                });
            }
        }
        Ok(())
    }

    /// The largest `a · q - b` over the rows (<= 0 when all hold; `-inf` with no rows).
    /// Rows whose length differs from `q` are skipped (see [`LinearConstraints::validate`]).
    #[must_use]
    pub fn max_violation(&self, q: &[f64]) -> f64 {
        self.rows
            .iter()
            .filter(|row| row.coefficients.len() == q.len())
            .map(|row| dot(&row.coefficients, q) - row.bound)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether every row holds within `tolerance`.
    #[must_use]
    pub fn is_satisfied(&self, q: &[f64], tolerance: f64) -> bool {
        self.max_violation(q) <= tolerance
    }

    /// Moves `q` into the joint box and (approximately) into the constraint set by cyclic
    /// projections onto the violated half-spaces and the box. Returns whether the result
    /// satisfies every row within `1e-12` (it may not when the set is empty or the projections
    /// did not converge within their sweep budget).
    pub fn project(&self, q: &mut [f64], limits: &[JointLimits]) -> bool {
        for (value, limit) in q.iter_mut().zip(limits) {
            *value = limit.clamp(*value);
        }
        for _ in 0..50 {
            let mut moved = false;
            for row in &self.rows {
                if row.coefficients.len() != q.len() {
                    continue;
                }
                let excess = dot(&row.coefficients, q) - row.bound;
                if excess > 0.0 {
                    let norm2 = dot(&row.coefficients, &row.coefficients);
                    // Step slightly past the plane so that rounding cannot leave it violated.
                    let step = (excess + 1e-14) / norm2;
                    for (value, c) in q.iter_mut().zip(&row.coefficients) {
                        *value -= step * c;
                    }
                    moved = true;
                }
            }
            for (value, limit) in q.iter_mut().zip(limits) {
                *value = limit.clamp(*value);
            }
            if !moved {
                break;
            }
        }
        self.is_satisfied(q, 1e-12)
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
