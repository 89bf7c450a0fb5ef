//! The coupled model of Eq. 7-8: the tool ELM and the inverse-kinematics ELM, both trained by
//! state prediction, and the map between them.
//!
//! - Tool ELM: parameters p = (s, θ) (6), state e = (position, grasp axis) (6) in the nominal
//!   tool frame; the grasp axis (state components 3..6) is renormalised after every step.
//! - IK ELM: parameters e in the root frame (6), state q (the arm's joint angles, 7 for the
//!   iCub left arm).
//! - Between them: the nominal stick pose ([`tool_use::Placement`]) maps the tool ELM's state to the IK
//!   ELM's parameters.

use faer::Mat;
use state_prediction::{DynamicElm, SequenceFamily, SpConfig, train_families};
use stick_tool::Stick;
use tool_use::ExtraFamily;

use crate::ExperimentError;
use crate::dataset::ToolSample;
use crate::robot_data::RobotSample;

pub use tool_use::coupled::{IK_NET_STREAM, TOOL_NET_STREAM, rng_for, tool_to_root_map};

fn matrix<const N: usize>(rows: impl ExactSizeIterator<Item = [f64; N]>) -> Mat<f64> {
    let rows: Vec<[f64; N]> = rows.collect();
    Mat::from_fn(rows.len(), N, |i, j| rows[i][j])
}

/// Trains the tool ELM on D1 (grasps on `stick`) with network seed `seed`: the standard
/// sequences of `cfg` plus the extra sequence `families` (each with its own K and row weight).
///
/// # Errors
/// The state-prediction errors (config, non-finite data, a singular system).
pub fn train_tool_net(
    cfg: &SpConfig,
    families: &[ExtraFamily],
    stick: &Stick,
    data: &[ToolSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    let families: Vec<_> = families.iter().map(|f| f.on(stick)).collect();
    let families: Vec<&dyn SequenceFamily> = families.iter().map(AsRef::as_ref).collect();
    train_tool_net_with(cfg, &families, data, seed)
}

/// [`train_tool_net`] with any sequence families, as trait objects (e.g. a
/// [`tool_use::grasp_axis::GraspAxisFamily`] on another tool).
///
/// # Errors
/// As [`train_tool_net`].
pub fn train_tool_net_with(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    data: &[ToolSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    let p = matrix(data.iter().map(|s| s.config.to_array()));
    let e = matrix(data.iter().map(|s| s.grasp.to_array()));
    let mut rng = rng_for(seed, TOOL_NET_STREAM);
    let net = train_families(cfg, p.as_ref(), e.as_ref(), families, &mut rng)?;
    Ok(net.with_unit_block(3..6)?)
}

/// [`train_tool_net_with`] for several settings of the families' row weights (one net per
/// entry of `weights`), sharing the hidden layer and the sequences
/// ([`state_prediction::train_family_weights`]). A setting's net does not depend on the
/// others trained beside it.
///
/// # Errors
/// As [`train_tool_net`], and a setting of the wrong length.
pub fn train_tool_net_weights(
    cfg: &SpConfig,
    families: &[&dyn SequenceFamily],
    weights: &[Vec<f64>],
    data: &[ToolSample],
    seed: u64,
) -> Result<Vec<DynamicElm>, ExperimentError> {
    let p = matrix(data.iter().map(|s| s.config.to_array()));
    let e = matrix(data.iter().map(|s| s.grasp.to_array()));
    let mut rng = rng_for(seed, TOOL_NET_STREAM);
    let nets = state_prediction::train_family_weights(
        cfg,
        p.as_ref(),
        e.as_ref(),
        families,
        weights,
        &mut rng,
    )?;
    nets.into_iter()
        .map(|net| Ok(net.with_unit_block(3..6)?))
        .collect()
}

/// Trains the IK ELM on D2 with network seed `seed` (standard sequences plus `families`); its
/// state has as many components as the samples have joint angles.
///
/// # Errors
/// [`ExperimentError::Config`] for a family that needs a tool, [`ExperimentError::Generation`] if the samples' joint vectors differ in length; the
/// state-prediction errors (config, non-finite data, a singular system).
pub fn train_ik_net(
    cfg: &SpConfig,
    families: &[ExtraFamily],
    data: &[RobotSample],
    seed: u64,
) -> Result<DynamicElm, ExperimentError> {
    let families = families
        .iter()
        .enumerate()
        .map(|(i, f)| {
            f.without_tool().ok_or_else(|| {
                ExperimentError::config(
                    format!("ik_families[{i}]"),
                    format!(
                        "the {} family needs a tool ELM (the IK ELM's state is q)",
                        f.name()
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let e = matrix(data.iter().map(RobotSample::e));
    let dof = data.first().map_or(0, |s| s.q.len());
    if let Some((i, s)) = data.iter().enumerate().find(|(_, s)| s.q.len() != dof) {
        return Err(ExperimentError::Generation {
            what: "the IK ELM's training matrix".into(),
            reason: format!(
                "sample {i} has {} joint angles, sample 0 has {dof}",
                s.q.len()
            ),
        });
    }
    let q = Mat::from_fn(data.len(), dof, |i, j| data[i].q[j]);
    let mut rng = rng_for(seed, IK_NET_STREAM);
    Ok(train_families(
        cfg,
        e.as_ref(),
        q.as_ref(),
        &families,
        &mut rng,
    )?)
}
