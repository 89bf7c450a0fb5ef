//! Unit tests of `chain`.

use super::*;

fn recompose(step: &Step) -> DAffine3 {
    let mut frame = DAffine3::from_rotation_z(0.0);
    step.apply(&mut frame, step.theta);
    rotate_z_sin_cos(&mut frame, Some(step.gamma.sin_cos()));
    frame
}

#[test]
fn steps_reproduce_any_rigid_transform() {
    let t = DVec3::new(0.1, -0.2, 0.3);
    let cases = [
        DAffine3::IDENTITY,
        DAffine3::from_translation(t),
        DAffine3::from_rotation_translation(glam::DQuat::from_rotation_z(2.0), t),
        DAffine3::from_rotation_translation(glam::DQuat::from_rotation_x(std::f64::consts::PI), t),
        DAffine3::from_mat3_translation(
            DMat3::from_rotation_z(0.4) * DMat3::from_rotation_x(std::f64::consts::PI),
            t,
        ),
        DAffine3::from_rotation_translation(glam::DQuat::from_rotation_y(1e-14), t),
        DAffine3::from_rotation_translation(
            glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 2.5),
            t,
        ),
        crate::chain::origin_transform(
            [0.0, 0.0, 0.0],
            [
                std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_2,
                0.0,
            ],
        ),
    ];
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let random = (0..2000).map(|_| {
        let axis = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let angle = rng.random_range(-4.0..4.0);
        DAffine3::from_rotation_translation(glam::DQuat::from_axis_angle(axis, angle), t)
    });
    for transform in cases.into_iter().chain(random) {
        let step = Step::of(&transform);
        let back = recompose(&step);
        let diff = (back.to_cols_array().iter())
            .zip(transform.to_cols_array().iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-14, "{transform:?}: {diff:e}");
    }
}
