//! Unit tests of `chain`.

use super::*;

fn recompose(step: &Step) -> DAffine3 {
    let mut frame = Frame::from_affine(&DAffine3::IDENTITY);
    step.apply(&mut frame, step.theta);
    rotate_z_sin_cos(&mut frame, Some(step.gamma.sin_cos()));
    frame.to_affine()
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

/// The fast path (batched `sin_cos`, compiled for the CPU's best instruction set), the SSE2
/// baseline and the general per-step path give the same bits for FK and the Jacobian.
#[test]
fn every_code_path_gives_the_same_bits() {
    use rand::{RngExt, SeedableRng};
    let chain = crate::icub::left_arm_v2().unwrap();
    let batched = chain
        .batched
        .as_ref()
        .expect("7 joints use the batched layout");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let bits = |frame: Frame| frame.to_affine().to_cols_array().map(f64::to_bits);
    for case in 0..2000 {
        // Mostly within a few turns; some beyond the trig fast range (libm fallback).
        let span = if case % 10 == 0 { 2e5 } else { 15.0 };
        let q: Vec<f64> = (0..chain.dof())
            .map(|_| rng.random_range(-span..span))
            .collect();
        let mut jacobians = [[[0.0; 6]; 7]; 4];
        let [j_fast, j_base, j_batched, j_general] = &mut jacobians;
        let (fast, finite) = crate::simd::dispatch(Sweep {
            chain: &chain,
            q: &q,
            jacobian: Some(j_fast),
        });
        assert!(finite);
        let (base, _) = crate::simd::baseline(Sweep {
            chain: &chain,
            q: &q,
            jacobian: Some(j_base),
        });
        let (batched, _) = chain.sweep_batched(batched, &q, Some(j_batched));
        let general = chain.sweep_general(&q, Some(j_general));
        for frame in [base, batched, general] {
            assert_eq!(bits(fast), bits(frame), "q = {q:?}");
        }
        for jacobian in &jacobians[1..] {
            assert_eq!(&jacobians[0], jacobian, "q = {q:?}");
        }
        assert_eq!(chain.forward(&q).unwrap(), fast.to_affine());
    }
}
