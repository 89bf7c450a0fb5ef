//! Fig. 9 left through the whole model (Eq. 7-8): the tool ELM swept as in the protocol, the IK
//! ELM following it, the arm read back through the ground-truth FK.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use state_prediction::{Cascade, Dynamics, ParamMap};

use super::{Driven, Fig9LeftConfig, first_crossing, range_of};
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
/// IK ELM of `arm` from `start_q` following it, one sweep right and back; the arm (its FK and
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
    let [lo, hi] = cfg.e1_range_m;
    let map = crate::model::tool_to_root_map(*placement);
    let mut driven = CoupledLoop {
        cascade: Cascade::new(tool_net, ik_net, &[0.0; 6], map)?,
        e: [lo, 0.0, 0.0, 1.0, 0.0, 0.0],
        q: start_q.to_vec(),
        placement,
        arm,
    };
    let schedule = cfg.schedule();
    schedule.settle(lo, &mut driven);
    let n = cfg.ramp_points;
    let (e1f, tool_f, arm_f, err_f) = columns(schedule.sweep(lo, hi, &mut driven)?);
    let (e1b, tool_b, arm_b, err_b) = columns(schedule.sweep(hi, lo, &mut driven)?);
    // Ramp point i going right and point n-1-i going left are the same e_1.
    let follow_range_m = range_of((0..n).map(|i| {
        (err_f[i] <= follow_tolerance_m && err_b[n - 1 - i] <= follow_tolerance_m).then_some(e1f[i])
    }));
    Ok(Fig9CoupledResult {
        arm_switch_forward_m: first_crossing(&e1f, &arm_f, true),
        arm_switch_backward_m: first_crossing(&e1b, &arm_b, false),
        e1_forward_m: e1f,
        tool_d1_forward: tool_f,
        arm_d1_forward: arm_f,
        arm_error_forward_m: err_f,
        e1_backward_m: e1b,
        tool_d1_backward: tool_b,
        arm_d1_backward: arm_b,
        arm_error_backward_m: err_b,
        follow_tolerance_m,
        follow_range_m,
    })
}

/// The tool ELM and the IK ELM in cascade, read as (e_1, the tool ELM's d_1, the arm's d_1 in
/// the nominal tool frame, the hand's distance from the tool ELM's grasp position).
struct CoupledLoop<'a, 'b, M: ParamMap> {
    cascade: Cascade<'a, M>,
    e: [f64; 6],
    q: Vec<f64>,
    placement: &'b Placement,
    arm: &'b tool_use::ArmDescription,
}

impl<M: ParamMap> Driven for CoupledLoop<'_, '_, M> {
    type Reading = [f64; 4];
    fn impose_e1(&mut self, e1: f64) {
        self.cascade.first_mut().impose(0, e1);
    }
    fn step(&mut self) {
        self.cascade.step(&mut self.e, &mut self.q);
    }
    fn read(&mut self, _: usize, e1: f64) -> Result<[f64; 4], ExperimentError> {
        let pose = self.arm.chain().forward(&self.q)?;
        let grasp = self.placement.grasp_to_tool(&stick_tool::Grasp::new(
            pose.translation,
            pose.matrix3 * self.arm.hand().grasp_axis,
        ));
        let e = &self.e;
        Ok([
            e1,
            e[3],
            grasp.axis.x,
            grasp.position.distance(DVec3::new(e[0], e[1], e[2])),
        ])
    }
}

/// The readings of one sweep as four columns.
fn columns(readings: Vec<[f64; 4]>) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let column = |j: usize| readings.iter().map(|r| r[j]).collect();
    (column(0), column(1), column(2), column(3))
}
