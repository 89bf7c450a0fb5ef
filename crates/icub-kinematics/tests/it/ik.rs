//! The cartesian solver.
