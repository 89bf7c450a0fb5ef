//! Fig. 9 left through the whole model (Eq. 7-8): the tool ELM swept as in the protocol, the IK
//! ELM following it, the arm read back through the ground-truth FK; the sweep is
//! [`tool_use::arm_sweep::run_arm_sweep`], this module the paper-side record of it.

use serde::{Deserialize, Serialize};
use state_prediction::Dynamics;
use tool_use::arm_sweep::{ArmSweepConfig, ArmSweepSetup, run_arm_sweep};

use super::{Fig9LeftConfig, range_of};
use crate::ExperimentError;
use crate::placement::Placement;

/// Fig. 9 left through the whole model (Eq. 7-8): the same imposed sweep of the tool ELM,
/// with the IK ELM parametrised at every step by the tool ELM's state (mapped to the root
/// frame by the nominal stick pose), and the arm's grasp read back through the ground-truth FK.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig9CoupledResult {
    /// e_1 of the ramp going right (m) (the same ramp as [`Fig9LeftResult`](super::Fig9LeftResult)).
    pub e1_forward_m: Vec<f64>,
    /// The tool ELM's d_1 going right: the coupling runs one way, so it equals
    /// [`Fig9LeftResult::d1_forward`](super::Fig9LeftResult::d1_forward) bit for bit.
    pub tool_d1_forward: Vec<f64>,
    /// The arm's grasp axis through FK, in the nominal tool frame, first component, going right.
    pub arm_d1_forward: Vec<f64>,
    /// Distance of the arm's hand (FK) from the tool ELM's grasp position, going right (m).
    pub arm_error_forward_m: Vec<f64>,
    /// e_1 of the ramp going left (m).
    pub e1_backward_m: Vec<f64>,
    /// The tool ELM's d_1 going left.
    pub tool_d1_backward: Vec<f64>,
    /// The arm's d_1 going left.
    pub arm_d1_backward: Vec<f64>,
    /// The arm's hand error going left (m).
    pub arm_error_backward_m: Vec<f64>,
    /// e_1 where the arm's d_1 first turns negative going right (m); `None`: no flip.
    pub arm_switch_forward_m: Option<f64>,
    /// e_1 where the arm's d_1 first turns positive going left (m); `None`: no flip.
    pub arm_switch_backward_m: Option<f64>,
    /// The hand error counted as following the tool ELM (m).
    pub follow_tolerance_m: f64,
    /// Smallest and largest e_1 at which the arm follows within the tolerance on both sweeps
    /// (m); `None` if nowhere.
    pub follow_range_m: Option<[f64; 2]>,
}

/// Runs Fig. 9 left through Eq. 7-8: the tool ELM at p = 0 with e_1 imposed as in [`run`](super::run), the
/// IK ELM of `arm` from `start_q` following it, one sweep right and back (`forward` is going
/// right: the keys of [`Fig9LeftResult`](super::Fig9LeftResult)); the arm (its FK and
/// grasp axis) counts as following where its hand is within `follow_tolerance_m` of the tool
/// ELM's grasp position.
///
/// # Errors
/// [`ExperimentError::Posture`] for a start posture that is not one angle per joint of `arm`,
/// [`ExperimentError::Generation`] for nets of the wrong shape, a kinematics error if the
/// posture becomes non-finite.
pub fn run_coupled(
    cfg: &Fig9LeftConfig,
    tool_net: &impl Dynamics,
    ik_net: &impl Dynamics,
    start_q: &[f64],
    placement: &Placement,
    arm: &tool_use::ArmDescription,
    follow_tolerance_m: f64,
) -> Result<Fig9CoupledResult, ExperimentError> {
    cfg.validate("fig9_left")?;
    if !(follow_tolerance_m.is_finite() && follow_tolerance_m > 0.0) {
        return Err(ExperimentError::config(
            "hysteresis.coupled_follow_tolerance_m",
            "must be finite and > 0",
        ));
    }
    ExperimentError::check_dof(
        arm,
        "the start posture of Fig. 9 left through Eq. 7-8",
        start_q,
    )?;
    if (
        tool_net.n_params(),
        tool_net.n_state(),
        ik_net.n_params(),
        ik_net.n_state(),
    ) != (6, 6, 6, arm.dof())
    {
        return Err(ExperimentError::Generation {
            what: "Fig. 9 left through Eq. 7-8".into(),
            reason: format!(
                "needs a tool ELM (6 -> 6) and an IK ELM (6 -> {})",
                arm.dof()
            ),
        });
    }
    // The one sweep in the arm, once right and back, unclamped as the paper's Eq. 7-8, on the
    // paper's stick (whose inward end thumbs start the tool ELM with d = +x at the left end).
    let stick = stick_tool::Stick::paper();
    let sweep = ArmSweepConfig {
        settle_steps: cfg.settle_steps,
        ramp_points: cfg.ramp_points,
        steps_per_point: cfg.steps_per_point,
        repeats: 1,
        persistence_tolerance_m: cfg.persistence_tolerance_m,
    };
    let setup = ArmSweepSetup {
        placement: *placement,
        stick: &stick,
        e1_range_m: cfg.e1_range_m,
        start_q,
        clamp_to_limits: false,
    };
    let r = run_arm_sweep(&sweep, tool_net, ik_net, arm, &setup)?;
    let n = r.e1_right_m.len();
    let (err_f, err_b) = (&r.follow_error_right_m, &r.follow_error_left_m);
    // Ramp point i going right and point n-1-i going left are the same e_1.
    let follow_range_m = range_of((0..n).map(|i| {
        (err_f[i] <= follow_tolerance_m && err_b[n - 1 - i] <= follow_tolerance_m)
            .then_some(r.e1_right_m[i])
    }));
    Ok(Fig9CoupledResult {
        arm_switch_forward_m: r.switch_right_m,
        arm_switch_backward_m: r.switch_left_m,
        e1_forward_m: r.e1_right_m,
        tool_d1_forward: r.tool_d1_right,
        arm_d1_forward: r.arm_d1_right,
        arm_error_forward_m: r.follow_error_right_m,
        e1_backward_m: r.e1_left_m,
        tool_d1_backward: r.tool_d1_left,
        arm_d1_backward: r.arm_d1_left,
        arm_error_backward_m: r.follow_error_left_m,
        follow_tolerance_m,
        follow_range_m,
    })
}
