//! `hysteresis-experiments`: the paper's experiments, composed from the other crates.
//!
//! This is the only crate that knows the paper's protocols and the only place where tool
//! geometry (`stick-tool`), robot kinematics (`icub-kinematics`) and learning
//! (`elm-core`, `state-prediction`) meet:
//!
//! - [`dataset`] and [`robot_data`]: D1 (tool configurations and valid grasps) and D2 (hand
//!   configurations and the joint angles of an arm description reaching them; the paper's arm
//!   is the iCub left arm, [`config::ExperimentConfig::paper_arm`]), deterministic per seed, as
//!   CSV with a JSON sidecar;
//! - [`placement`]: the nominal stick pose in the robot's root frame;
//! - [`model`]: training the tool ELM and the IK ELM by state prediction, and the map between
//!   them (Eq. 7-8);
//! - [`fig7`], [`table1`]: the protocols of Fig. 7 and Table 1;
//! - [`fig5`], [`fig6`]: the tool ELM's attractor and flow fields (Fig. 5, 6), drawn by
//!   [`plots_tool`];
//! - [`fig8`], [`fig9_right`]: D2 by solution family and height (Fig. 8), the IK ELM swept
//!   along the paper's path and back (Fig. 9 right); [`plots_ik`]: their SVG figures;
//! - [`embodied`]: tool use on the arm (the coupled model on a stick the iCub left arm can
//!   grasp, grasp trials, Fig. 9 left on the arm), drawn by [`plots_arm`];
//! - [`bimanual`]: both arms on one stick (Sect. 3.1, Fig. 3): the bimanual preset, its trials
//!   and pictures;
//! - [`start`]: where an IK ELM run starts (Table 1, Fig. 9 right, Fig. 9 left through Eq. 7-8);
//! - [`config`], [`reproduce`], [`report`]: everything `cargo xtask reproduce` runs and writes.
//!
//! Deliberately ignored: plotting back-ends beyond SVG; the torso in the paper's pipeline and in
//! the bimanual experiment (the embodied one-arm experiment releases it).
//!
//! # Example
//! Train a small tool ELM on a small D1 and run one Fig. 7 trial set:
//! ```
//! use hysteresis_experiments::{dataset, fig7, model};
//! use state_prediction::SpConfig;
//!
//! let data = dataset::generate_tool_dataset(&dataset::ToolDataConfig {
//!     n_samples: 100,
//!     ..dataset::ToolDataConfig::paper()
//! });
//! let mut sp = SpConfig::paper().with_dt(1.0);
//! sp.elm = sp.elm.with_n_hidden(100);
//! let net = model::train_tool_net(&sp, &[], &stick_tool::Stick::paper(), &data, 1)?;
//! let cfg = fig7::Fig7Config { trials: 4, steps: 50, ..fig7::Fig7Config::paper() };
//! let trials = fig7::run_trials(&cfg, &net, &stick_tool::Stick::paper());
//! let result = fig7::summarize(&trials);
//! assert_eq!(result.left.trials + result.right.trials, 4);
//! # Ok::<(), hysteresis_experiments::ExperimentError>(())
//! ```
//!
//! # Features
//! None.

pub mod bimanual;
pub mod config;
pub mod dataset;
pub mod embodied;
mod error;
pub mod fig5;
pub mod fig6;
pub mod fig7;
pub mod fig8;
pub mod fig9;
pub mod fig9_right;
pub mod figures;
pub mod graspability_report;
pub mod io;
pub mod model;
pub mod placement;
pub mod plots_arm;
pub mod plots_ik;
pub mod plots_tool;
pub mod report;
pub mod report_md;
pub mod reproduce;
pub mod robot_data;
pub mod start;
pub mod stats;
pub mod sweep;
pub mod table1;
pub mod tool_runs;

pub use error::ExperimentError;
