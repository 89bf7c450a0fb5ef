//! API tests of `icub-kinematics`.

mod examples;
mod fk;
mod icub_preset;
mod ik;
mod loader;
mod official;
mod panda;
mod right_arm;
mod torso;

use glam::{DAffine3, DMat3, DVec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The workspace root (two levels above this crate's manifest).
pub fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The committed iCub fixture.
pub fn fixture_path() -> std::path::PathBuf {
    workspace_root().join(icub_kinematics::icub::LEFT_ARM_V2_FIXTURE_PATH)
}

/// The committed torso-released iCub fixture.
pub fn torso_fixture_path() -> std::path::PathBuf {
    workspace_root().join(icub_kinematics::icub::LEFT_ARM_V2_TORSO_FIXTURE_PATH)
}

/// A uniformly random q inside the chain's limits and, if given, the constraints.
pub fn random_q(
    rng: &mut ChaCha8Rng,
    limits: &[icub_kinematics::JointLimits],
    constraints: Option<&icub_kinematics::LinearConstraints>,
) -> Vec<f64> {
    loop {
        let q: Vec<f64> = limits
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        if constraints.is_none_or(|c| c.is_satisfied(&q, 0.0)) {
            return q;
        }
    }
}

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Angle of the rotation between two rotation matrices (rad).
pub fn rotation_angle(a: &DMat3, b: &DMat3) -> f64 {
    let r = *a * b.transpose();
    let cos = ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0);
    let sin = 0.5
        * DVec3::new(
            r.y_axis.z - r.z_axis.y,
            r.z_axis.x - r.x_axis.z,
            r.x_axis.y - r.y_axis.x,
        )
        .length();
    sin.atan2(cos)
}

/// Largest absolute difference of the 12 affine entries.
pub fn max_abs_diff(a: &DAffine3, b: &DAffine3) -> f64 {
    let da = a.to_cols_array();
    let db = b.to_cols_array();
    da.iter()
        .zip(&db)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Checks `chain.jacobian` at `q` against central finite differences of `chain.forward` (step
/// 1e-6; each column within 1e-8, linear and angular), and its pose against `forward`.
/// `what` names the chain in failure messages.
pub fn assert_jacobian_matches_finite_differences(
    chain: &icub_kinematics::Chain,
    q: &[f64],
    what: &str,
) {
    let h = 1e-6;
    let mut jac = vec![[0.0; 6]; chain.dof()];
    let pose = chain.jacobian(q, &mut jac).unwrap();
    assert!(max_abs_diff(&pose, &chain.forward(q).unwrap()) < 1e-15);
    for (j, column) in jac.iter().enumerate() {
        let mut plus = q.to_vec();
        let mut minus = q.to_vec();
        plus[j] += h;
        minus[j] -= h;
        let tp = chain.forward(&plus).unwrap();
        let tm = chain.forward(&minus).unwrap();
        let linear = (tp.translation - tm.translation) / (2.0 * h);
        // Angular velocity from dR/dq R^T = [w]x.
        let dr = (tp.matrix3 - tm.matrix3) * (1.0 / (2.0 * h));
        let w = dr * pose.matrix3.transpose();
        let angular = DVec3::new(
            0.5 * (w.y_axis.z - w.z_axis.y),
            0.5 * (w.z_axis.x - w.x_axis.z),
            0.5 * (w.x_axis.y - w.y_axis.x),
        );
        let ours_linear = DVec3::new(column[0], column[1], column[2]);
        let ours_angular = DVec3::new(column[3], column[4], column[5]);
        assert!(
            (ours_linear - linear).length() < 1e-8,
            "{what} joint {j}: {ours_linear} vs {linear}"
        );
        assert!(
            (ours_angular - angular).length() < 1e-8,
            "{what} joint {j}: {ours_angular} vs {angular}"
        );
    }
}
