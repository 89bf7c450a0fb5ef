//! `hysteresis-experiments`: the paper's experiments, composed from the other crates.
//!
//! Work in progress.

pub mod config;
pub mod dataset;
mod error;
pub mod fig7;
pub mod io;
pub mod model;
pub mod placement;
pub mod report;
pub mod reproduce;
pub mod robot_data;
pub mod stats;
pub mod table1;

pub use error::ExperimentError;
